//! The solve stage of `mogt reproduce`: per (domain, routine) the pile-aware MOGT model of the
//! measured pmfs - each lift's pmf is the one measured on the pile size nearest the objects
//! left in the source bin, since a grasp lifts less from a thin pile - its exact optimum
//! (MDP-MOGT), the naive rule on the same pmfs and the single-object policy (CPPG-1 always), each tabulated
//! over the states and evaluated exactly on that model: the expectations Table III puts beside
//! the physics figures. Objects dropped in the carry fall back into the source bin, so the
//! pile holds `source - transferred` objects and a policy is a table over `transferred`.

use super::in_episode::{LiftSample, outcome_in};
use crate::error::{Error, Result};
use mogt_envs::grasp::transitions::{MeasuredOutcome, drop_share, model_of};
use mogt_mdp::{
    GraspAction, MdpView, NaivePolicy, PileAction, PileMdp, PileModelSpec, PileTable, Policy,
    StateKind, TransferState, policy_stats, policy_values, solve::exact,
};
use serde::{Deserialize, Serialize};

/// One approach's policy and its exact expectation on the measured model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolvedPolicy {
    /// `mdp`, `naive` or `single_measured`.
    pub approach: String,
    /// The action (index into `actions`) in each state `transferred` = 0 .. n-1.
    pub table: Vec<usize>,
    /// Exact expected lifts on the model.
    #[serde(with = "super::cache::inf_as_null")]
    pub expected_lifts: f64,
    /// Exact expected transfers on the model.
    #[serde(with = "super::cache::inf_as_null")]
    pub expected_transfers: f64,
    /// Probability of reaching the target on the model.
    pub success_probability: f64,
    /// The policy's value (expected discounted reward) in state 0.
    pub value: f64,
}

/// The solved models of one (domain, routine) (`DIR/solve/<domain>_<routine>.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolvedCell {
    /// `sim` or `real`.
    pub domain: String,
    /// `sfr` or `models`.
    pub routine: String,
    /// The grasp types (model actions) in order.
    pub actions: Vec<String>,
    /// Their pmfs as measured on the full pile.
    pub probs: Vec<Vec<f64>>,
    /// Per action, the share of carried objects that fell out on the way (back into the
    /// source bin), pooled over the measured piles.
    #[serde(default)]
    pub drop_probability: Vec<f64>,
    /// The pmfs measured on smaller piles and where the model uses them, largest pile first.
    #[serde(default)]
    pub by_pile: Vec<PileProbs>,
    /// Per pile-size bin (the full pile's first, then `by_pile`'s) and action, the in-episode
    /// samples its pmf came from (0: the fresh-pile trials).
    #[serde(default)]
    pub from_episodes: Vec<Vec<u32>>,
    /// MDP-MOGT, naive and single-object.
    pub policies: Vec<SolvedPolicy>,
}

/// The actions' pmfs on one smaller pile, as the pile-aware model uses them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PileProbs {
    /// Objects in the pile they were measured on.
    pub objects: u32,
    /// The model uses them while at most this many objects are left (and more than the next
    /// smaller pile's bound).
    pub max_left: u32,
    /// One pmf per action, in `actions` order.
    pub probs: Vec<Vec<f64>>,
}

impl SolvedCell {
    /// The policy of `approach`.
    #[must_use]
    pub fn policy(&self, approach: &str) -> Option<&SolvedPolicy> {
        self.policies.iter().find(|p| p.approach == approach)
    }
}

/// The policy over every state of `pile` that acts by `table` (an action per `transferred`
/// = 0 .. n-1) in each state (t, left); only (t, source - t) is reachable.
///
/// # Errors
/// A table that does not hold n actions, or an action `pile` does not have.
pub fn expand_table(pile: &PileMdp, table: &[usize]) -> Result<Vec<usize>> {
    if table.len() != pile.n() as usize || table.iter().any(|&a| a >= pile.num_actions()) {
        return Err(Error::Invalid {
            field: "table".into(),
            reason: format!(
                "needs {} actions below {}, got {table:?}",
                pile.n(),
                pile.num_actions()
            ),
        });
    }
    Ok((0..pile.num_states())
        .map(|s| match pile.kind(s) {
            StateKind::Transient => table[pile.decode(s).0 as usize],
            _ => 0,
        })
        .collect())
}

/// The exact expectations of `table` (an action per `transferred` = 0 .. n-1) on `pile`.
fn tabled(pile: &PileMdp, approach: &str, table: Vec<usize>) -> Result<SolvedPolicy> {
    let full = expand_table(pile, &table)?;
    let stats = policy_stats(pile, &full)?;
    let values = policy_values(pile, &full)?;
    let s0 = pile.start();
    Ok(SolvedPolicy {
        approach: approach.into(),
        table,
        expected_lifts: stats.expected_lifts[s0],
        expected_transfers: stats.expected_transfers[s0],
        success_probability: stats.success_probability[s0],
        value: values[s0],
    })
}

fn means(outcomes: &[MeasuredOutcome]) -> Vec<Vec<f64>> {
    outcomes
        .iter()
        .map(|o| o.probs.iter().map(|p| p.mean).collect())
        .collect()
}

/// The smaller piles of `by_pile` (largest first) and where their pmfs apply: up to the
/// midpoint between a pile's size and the next larger one (the full pile, `source`, first).
/// The pmfs are left empty for the caller.
fn pile_bins(
    names: &[String],
    source: u32,
    by_pile: &[(u32, &[MeasuredOutcome])],
) -> Result<Vec<PileProbs>> {
    let mut above = source;
    let mut out = Vec::with_capacity(by_pile.len());
    for (objects, outcomes) in by_pile {
        let same =
            outcomes.len() == names.len() && outcomes.iter().zip(names).all(|(o, n)| &o.name == n);
        if !same || *objects >= above {
            return Err(Error::Invalid {
                field: "transitions.by_pile".into(),
                reason: format!(
                    "the pile of {objects} objects must be smaller than {above} and measure the \
                     actions {names:?}"
                ),
            });
        }
        out.push(PileProbs {
            objects: *objects,
            max_left: (above + objects) / 2,
            probs: Vec::new(),
        });
        above = *objects;
    }
    Ok(out)
}

/// The paper's naive rule in each state (t, source - t) on the pmfs of the pile the robot
/// faces there: the max-quantity grasp while the remainder is at least its capacity, then the
/// grasp most likely to lift exactly the remainder. On a thin pile that can be another type
/// than on the full one (a 2-object grasp lifting one more often than the 1-object grasp).
fn naive_on_piles(pile: &PileMdp) -> Result<Vec<usize>> {
    let (n, source) = (pile.n(), pile.source());
    (0..n)
        .map(|t| {
            let actions: Vec<GraspAction> = pile
                .actions()
                .iter()
                .enumerate()
                .map(|(a, x)| GraspAction::new(x.name.clone(), pile.pmf(a, source - t).to_vec()))
                .collect();
            Ok(NaivePolicy::new(&actions)?.act(&TransferState::new(t, n))?)
        })
        .collect()
}

/// What one (domain, routine) cell is solved from.
#[derive(Debug, Clone, Copy)]
pub struct CellInputs<'a> {
    /// Outcomes on the full pile (fresh trials), one per action.
    pub full: &'a [MeasuredOutcome],
    /// (objects, outcomes) on smaller fresh piles, same actions.
    pub by_pile: &'a [(u32, &'a [MeasuredOutcome])],
    /// Lifts sampled inside episodes (may be empty).
    pub samples: &'a [LiftSample],
    /// Fewest samples of a grasp type in a pile-size bin for them to replace that bin's
    /// fresh-pile outcome.
    pub min_samples: u32,
}

impl<'a> CellInputs<'a> {
    /// Fresh-pile outcomes only.
    #[must_use]
    pub fn fresh(full: &'a [MeasuredOutcome], by_pile: &'a [(u32, &'a [MeasuredOutcome])]) -> Self {
        Self {
            full,
            by_pile,
            samples: &[],
            min_samples: 0,
        }
    }
}

/// Solves the pile-aware model (target `n`, `source` objects at the start) of `inputs`: each
/// pile-size bin's pmf from the in-episode samples where a type has `min_samples` of them, else
/// from the fresh-pile trials; the three approaches' tables and exact expectations. `single` is
/// the action index of CPPG-1.
///
/// # Errors
/// No outcomes, an invalid model, piles that do not match, or no 1-object action.
pub fn solve_cell(
    (domain, routine): (&str, &str),
    inputs: CellInputs<'_>,
    (n, source): (u32, u32),
    single: usize,
) -> Result<SolvedCell> {
    let outcomes = inputs.full;
    if single >= outcomes.len() {
        return Err(Error::Invalid {
            field: "solve".into(),
            reason: "the selection has no CPPG-1".into(),
        });
    }
    let plain = model_of(outcomes, n)?;
    let names: Vec<String> = outcomes.iter().map(|o| o.name.clone()).collect();
    let mut sorted: Vec<(u32, &[MeasuredOutcome])> = inputs.by_pile.to_vec();
    sorted.sort_by_key(|p| std::cmp::Reverse(p.0));
    let mut piles = pile_bins(&names, source, &sorted)?;
    // Bin b covers the objects left from `lo(b)` to `hi(b)`: bin 0 the full pile's.
    let hi = |b: usize| {
        if b == 0 {
            source
        } else {
            piles[b - 1].max_left
        }
    };
    let lo = |b: usize| piles.get(b).map_or(0, |p| p.max_left + 1);
    let mut chosen: Vec<Vec<MeasuredOutcome>> = Vec::with_capacity(piles.len() + 1);
    let mut from_episodes = Vec::with_capacity(piles.len() + 1);
    for b in 0..=piles.len() {
        let fresh = if b == 0 { outcomes } else { sorted[b - 1].1 };
        let mut row = Vec::with_capacity(names.len());
        let mut used = Vec::with_capacity(names.len());
        for (a, name) in names.iter().enumerate() {
            let key = (u32::try_from(a).unwrap_or(u32::MAX), name.as_str());
            match outcome_in(
                inputs.samples,
                key,
                (lo(b), hi(b)),
                inputs.min_samples.max(1),
            ) {
                Some(o) => {
                    used.push(o.trials);
                    row.push(o);
                }
                None => {
                    used.push(0);
                    row.push(fresh[a].clone());
                }
            }
        }
        chosen.push(row);
        from_episodes.push(used);
    }
    let probs = means(&chosen[0]);
    for (b, p) in piles.iter_mut().enumerate() {
        p.probs = means(&chosen[b + 1]);
    }
    // Carry drops per type, pooled over the bins (carried objects are few per bin).
    let drops: Vec<f64> = (0..names.len())
        .map(|a| {
            let (carried, delivered) = chosen.iter().fold((0u64, 0u64), |(c, d), row| {
                let o = &row[a];
                (
                    c + u64::from(o.carried),
                    d + u64::from(o.delivered.min(o.carried)),
                )
            });
            drop_share(carried, delivered)
        })
        .collect();
    let spec = plain.spec();
    let pile = PileMdp::new(PileModelSpec {
        n,
        source,
        actions: names
            .iter()
            .enumerate()
            .map(|(a, name)| PileAction {
                name: name.clone(),
                probs: probs[a].clone(),
                by_source: piles
                    .iter()
                    .map(|p| PileTable {
                        max_left: p.max_left,
                        probs: p.probs[a].clone(),
                    })
                    .collect(),
                drop_probability: drops[a],
                cost: 0.0,
            })
            .collect(),
        drops_return: true,
        semantics: spec.semantics,
        overshoot_reward: spec.overshoot_reward,
        discount: spec.discount,
        goal_reward: spec.goal_reward,
        overshoot_penalty: spec.overshoot_penalty,
        exhausted_penalty: spec.overshoot_penalty,
    })?;
    let sol = exact(&pile)?;
    let optimal: Vec<usize> = (0..n)
        .map(|t| sol.policy[pile.index(t, source - t)])
        .collect();
    let naive_table = naive_on_piles(&pile)?;
    Ok(SolvedCell {
        domain: domain.into(),
        routine: routine.into(),
        actions: names,
        probs,
        drop_probability: drops,
        by_pile: piles,
        from_episodes,
        policies: vec![
            tabled(&pile, "mdp", optimal)?,
            tabled(&pile, "naive", naive_table)?,
            tabled(&pile, "single_measured", vec![single; n as usize])?,
        ],
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn expand_table_needs_one_known_action_per_transferred_count() {
        let pile = PileMdp::new(PileModelSpec {
            n: 2,
            source: 4,
            actions: vec![PileAction {
                name: "a".into(),
                probs: vec![0.5, 0.5],
                by_source: Vec::new(),
                drop_probability: 0.0,
                cost: 0.0,
            }],
            drops_return: true,
            semantics: Default::default(),
            overshoot_reward: Default::default(),
            discount: 0.95,
            goal_reward: 100_000.0,
            overshoot_penalty: -1000.0,
            exhausted_penalty: -1000.0,
        })
        .unwrap();
        assert_eq!(
            expand_table(&pile, &[0, 0]).unwrap().len(),
            pile.num_states()
        );
        assert!(expand_table(&pile, &[0]).is_err(), "too short");
        let err = expand_table(&pile, &[0, 1]).unwrap_err().to_string();
        assert!(err.contains("table"), "{err}");
    }

    #[test]
    fn an_infinite_expectation_round_trips_through_json_as_null() {
        let p = SolvedPolicy {
            approach: "single_measured".into(),
            table: vec![0, 0],
            expected_lifts: f64::INFINITY,
            expected_transfers: 2.5,
            success_probability: 0.0,
            value: -3.0,
        };
        let text = serde_json::to_string(&p).unwrap();
        assert!(text.contains("\"expected_lifts\":null"), "{text}");
        let back: SolvedPolicy = serde_json::from_str(&text).unwrap();
        assert_eq!(back, p);
    }
    use mogt_envs::grasp::transitions::outcome_of;

    #[test]
    fn the_optimum_is_no_worse_than_naive_and_single_on_the_model() {
        let outcomes = vec![
            outcome_of("bepg", &[1, 2, 3, 3, 4, 2, 3, 0]),
            outcome_of("cppg1", &[1, 1, 1, 0, 2, 1, 1, 0]),
            outcome_of("cppg2", &[2, 2, 1, 3, 2, 2, 0, 2]),
        ];
        let c = solve_cell(
            ("sim", "sfr"),
            CellInputs::fresh(&outcomes, &[]),
            (10, 30),
            1,
        )
        .unwrap();
        let get = |a: &str| c.policy(a).unwrap();
        assert_eq!(get("mdp").table.len(), 10);
        assert!(get("single_measured").table.iter().all(|&a| a == 1));
        assert!(get("mdp").value >= get("naive").value - 1e-6);
        assert!(get("mdp").expected_lifts < get("single_measured").expected_lifts);
        assert!(
            solve_cell(
                ("sim", "sfr"),
                CellInputs::fresh(&outcomes, &[]),
                (10, 30),
                7
            )
            .is_err()
        );
    }

    #[test]
    fn a_large_pile_without_smaller_piles_solves_as_the_plain_model() {
        let outcomes = vec![
            outcome_of("bepg", &[1, 2, 3, 3, 4, 2, 3, 0]),
            outcome_of("cppg1", &[1, 1, 1, 0, 2, 1, 1, 0]),
        ];
        let c = solve_cell(
            ("sim", "sfr"),
            CellInputs::fresh(&outcomes, &[]),
            (6, 60),
            1,
        )
        .unwrap();
        let plain = model_of(&outcomes, 6).unwrap();
        let opts = mogt_mdp::EvaluateOptions {
            episodes: 0,
            ..mogt_mdp::EvaluateOptions::default()
        };
        let sol = exact(&plain).unwrap();
        let r =
            mogt_mdp::evaluate_policy(&plain, &mogt_mdp::TablePolicy::optimal(&plain, &sol), &opts)
                .unwrap();
        let mdp = c.policy("mdp").unwrap();
        assert!((mdp.expected_lifts - r.expected_lifts).abs() < 1e-9);
        assert!((mdp.expected_transfers - r.expected_transfers).abs() < 1e-9);
        assert!((mdp.value - r.value).abs() < 1e-6);
    }

    #[test]
    fn in_episode_samples_replace_a_bin_where_a_type_has_enough() {
        use super::super::in_episode::LiftSample;
        let full = vec![
            outcome_of("one", &[1, 1, 1, 1]),
            outcome_of("two", &[2, 2, 2, 2]),
        ];
        let thin = vec![
            outcome_of("one", &[1, 1, 1, 1]),
            outcome_of("two", &[2, 2, 2, 2]),
        ];
        let piles = [(8, thin.as_slice())];
        // Inside episodes, `one` lifts nothing half the time on the thin pile (left <= 9).
        let lift = |left, action, held| LiftSample {
            left,
            action,
            held,
            delivered: (held > 0).then_some(held),
        };
        let samples = [
            lift(9, 0, 0),
            lift(8, 0, 1),
            lift(7, 0, 0),
            lift(9, 0, 1),
            lift(10, 1, 2),
        ];
        let inputs = CellInputs {
            full: &full,
            by_pile: &piles,
            samples: &samples,
            min_samples: 4,
        };
        let c = solve_cell(("sim", "sfr"), inputs, (3, 10), 0).unwrap();
        assert_eq!(c.from_episodes, vec![vec![0, 0], vec![4, 0]]);
        assert_eq!(c.by_pile[0].probs[0], vec![0.5, 0.5]);
        assert_eq!(
            c.probs[0],
            vec![0.0, 1.0],
            "the full pile keeps its fresh trials"
        );
        let fresh = solve_cell(("sim", "sfr"), CellInputs::fresh(&full, &piles), (3, 10), 0);
        assert!(
            c.policy("single_measured").unwrap().expected_lifts
                > fresh
                    .unwrap()
                    .policy("single_measured")
                    .unwrap()
                    .expected_lifts
        );
    }

    #[test]
    fn carry_drops_are_pooled_over_piles_and_cost_lifts() {
        let mut full = vec![outcome_of("cppg1", &[1, 1, 1, 1])];
        let mut thin = vec![outcome_of("cppg1", &[1, 1, 1, 1])];
        let base = solve_cell(
            ("sim", "sfr"),
            CellInputs::fresh(&full, &[(8, &thin)]),
            (3, 10),
            0,
        )
        .unwrap();
        assert_eq!(base.drop_probability, vec![0.0]);
        // 4 of 8 carried objects fell out: each lift transfers with probability 1/2.
        (full[0].carried, full[0].delivered) = (4, 1);
        (thin[0].carried, thin[0].delivered) = (4, 3);
        let c = solve_cell(
            ("sim", "sfr"),
            CellInputs::fresh(&full, &[(8, &thin)]),
            (3, 10),
            0,
        )
        .unwrap();
        assert!((c.drop_probability[0] - 0.5).abs() < 1e-12);
        let lifts = |c: &SolvedCell| c.policy("mdp").unwrap().expected_lifts;
        assert!((lifts(&base) - 3.0).abs() < 1e-9);
        assert!((lifts(&c) - 6.0).abs() < 1e-9, "{}", lifts(&c));
        assert!((c.policy("mdp").unwrap().success_probability - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_optimum_switches_grasps_where_a_thin_pile_changes_them() {
        // On the full pile CPPG-1 lifts one object; on a thin pile it mostly lifts none while
        // CPPG-2 then lifts exactly one half the time.
        let full = vec![
            outcome_of("bepg", &[3, 3, 4, 2, 3, 3, 4, 3]),
            outcome_of("cppg1", &[1, 1, 1, 1, 1, 1, 1, 0]),
            outcome_of("cppg2", &[2, 2, 2, 1, 2, 3, 2, 2]),
        ];
        let thin = vec![
            outcome_of("bepg", &[2, 3, 3, 2, 1, 3, 2, 3]),
            outcome_of("cppg1", &[0, 0, 0, 0, 0, 0, 0, 1]),
            outcome_of("cppg2", &[1, 0, 1, 2, 1, 0, 1, 2]),
        ];
        let c = solve_cell(
            ("sim", "sfr"),
            CellInputs::fresh(&full, &[(10, &thin)]),
            (4, 12),
            1,
        )
        .unwrap();
        assert_eq!(c.by_pile.len(), 1);
        assert_eq!(c.by_pile[0].max_left, 11);
        let mdp = c.policy("mdp").unwrap();
        // Transferred 3 leaves 9 (thin): one more is needed and CPPG-2 is the better bet.
        assert_eq!(mdp.table[3], 2, "{:?}", mdp.table);
        // The naive rule, on the thin pile's pmfs, takes the grasp most likely to lift one
        // there; on the full pile (t = 0, 4 needed) the max-quantity grasp.
        let naive = c.policy("naive").unwrap();
        assert_eq!(
            (naive.table[0], naive.table[3]),
            (0, 2),
            "{:?}",
            naive.table
        );
        let single = c.policy("single_measured").unwrap();
        assert!(mdp.expected_lifts < single.expected_lifts);
        assert!(mdp.value >= naive.value - 1e-6);
        // Piles must be smaller than the full one and measure the same actions.
        assert!(
            solve_cell(
                ("sim", "sfr"),
                CellInputs::fresh(&full, &[(12, &thin)]),
                (4, 12),
                1
            )
            .is_err()
        );
        assert!(
            solve_cell(
                ("sim", "sfr"),
                CellInputs::fresh(&full, &[(10, &thin[..1])]),
                (4, 12),
                1
            )
            .is_err()
        );
    }
}
