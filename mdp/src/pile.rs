//! The pile-aware MOGT model: the state is (objects transferred, objects left in the source bin).
//!
//! What the pile adds over [`crate::MogtMdp`]: the outcome pmf may depend on how many objects
//! are left (`by_source`), a lift can never take more than are left, objects can be dropped on
//! the way (`drop_probability`: lost from both bins, or back in the source bin with
//! `drops_return`), and the task fails once too few objects are left to reach n. JSON form
//! (unknown fields are errors; defaults as shown):
//!
//! ```json
//! {"n": 10, "source": 15,
//!  "actions": [{"name": "BEPG", "probs": [0.06, 0.16, 0.16, 0.42, 0.20],
//!               "by_source": [{"max_left": 3, "probs": [0.2, 0.5, 0.2, 0.1]}],
//!               "drop_probability": 0.0, "cost": 0}],
//!  "drops_return": false, "semantics": "return", "overshoot_reward": "penalty", "discount": 0.95,
//!  "goal_reward": 100000, "overshoot_penalty": -1000, "exhausted_penalty": -1000}
//! ```

use crate::error::{MdpError, Result};
use crate::json;
use crate::model::{OvershootReward, Semantics, validate_pmf};
use crate::view::{MdpView, RowSummary, StateKind};
use serde::{Deserialize, Serialize};

/// Largest accepted state count n * (source + 1).
pub const MAX_PILE_STATES: u64 = 10_000_000;

/// A pmf that replaces an action's default when few objects are left.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PileTable {
    /// Applies when at most this many objects are left (the smallest matching entry wins).
    #[serde(deserialize_with = "json::de_u32")]
    pub max_left: u32,
    /// `probs[k]` = P(k objects lifted).
    pub probs: Vec<f64>,
}

/// A grasp action of the pile-aware model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PileAction {
    /// Unique name.
    pub name: String,
    /// Default pmf: `probs[k]` = P(k objects lifted) (outcomes above the objects left are
    /// clipped to all that are left).
    pub probs: Vec<f64>,
    /// Overrides for small piles (default none).
    #[serde(default)]
    pub by_source: Vec<PileTable>,
    /// Probability that each lifted object falls during the transfer and is lost (default 0).
    #[serde(default)]
    pub drop_probability: f64,
    /// Time cost of one use in reward units (default 0).
    #[serde(default)]
    pub cost: f64,
}

/// The pile-aware model document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PileModelSpec {
    /// Target quantity n >= 1.
    #[serde(deserialize_with = "crate::model::de_count")]
    pub n: u32,
    /// Objects in the source bin at the start (>= n).
    #[serde(deserialize_with = "crate::model::de_count")]
    pub source: u32,
    /// Grasp actions.
    pub actions: Vec<PileAction>,
    /// Whether objects dropped on the way fall back into the source bin (a carry over the
    /// source bin, a spill tray) instead of being lost (default false).
    #[serde(default)]
    pub drops_return: bool,
    /// Overshoot rule (default `return`).
    #[serde(default)]
    pub semantics: Semantics,
    /// Overshoot reward (default `penalty`).
    #[serde(default)]
    pub overshoot_reward: OvershootReward,
    /// Discount in (0, 1] (default 0.95).
    #[serde(default = "crate::model::default_discount")]
    pub discount: f64,
    /// Goal reward (default 100000).
    #[serde(default = "crate::model::default_goal_reward")]
    pub goal_reward: f64,
    /// Overshoot penalty (default -1000).
    #[serde(default = "crate::model::default_overshoot_penalty")]
    pub overshoot_penalty: f64,
    /// Reward of the step that leaves fewer than n - transferred objects (default -1000).
    #[serde(default = "crate::model::default_overshoot_penalty")]
    pub exhausted_penalty: f64,
}

/// A validated pile-aware model. State (t, m) has index t (source + 1) + (source - m), so every
/// transition goes up in index (monotone); then goal, overshoot failure, exhausted failure.
#[derive(Debug, Clone, PartialEq)]
pub struct PileMdp {
    spec: PileModelSpec,
}

impl PileMdp {
    /// Parses and validates the pile-aware JSON form; errors name the field.
    pub fn from_json_str(text: &str) -> Result<Self> {
        Self::new(json::from_json(text, "pile model")?)
    }

    /// Validates a document.
    pub fn new(spec: PileModelSpec) -> Result<Self> {
        if spec.n == 0 {
            return Err(MdpError::invalid("n", "must be at least 1"));
        }
        if spec.source < spec.n {
            return Err(MdpError::invalid(
                "source",
                format!("{} objects cannot fill a target of {}", spec.source, spec.n),
            ));
        }
        if u64::from(spec.n) * (u64::from(spec.source) + 1) > MAX_PILE_STATES {
            return Err(MdpError::invalid(
                "source",
                format!("n (source + 1) exceeds {MAX_PILE_STATES} states"),
            ));
        }
        if spec.actions.is_empty() {
            return Err(MdpError::invalid(
                "actions",
                "at least one action is needed",
            ));
        }
        crate::model::check_action_count(spec.actions.len())?;
        crate::model::validate_names(spec.actions.iter().map(|a| a.name.as_str()))?;
        for (i, a) in spec.actions.iter().enumerate() {
            let p = format!("actions[{i}]");
            validate_pmf(&a.probs, &format!("{p}.probs"))?;
            for (j, t) in a.by_source.iter().enumerate() {
                validate_pmf(&t.probs, &format!("{p}.by_source[{j}].probs"))?;
            }
            if !(a.drop_probability.is_finite() && (0.0..=1.0).contains(&a.drop_probability)) {
                return Err(MdpError::invalid(
                    format!("{p}.drop_probability"),
                    "must be in [0, 1]",
                ));
            }
            if !(a.cost.is_finite() && a.cost >= 0.0) {
                return Err(MdpError::invalid(
                    format!("{p}.cost"),
                    "must be finite and >= 0",
                ));
            }
        }
        crate::model::validate_rewards(
            spec.discount,
            &[
                ("goal_reward", spec.goal_reward),
                ("overshoot_penalty", spec.overshoot_penalty),
                ("exhausted_penalty", spec.exhausted_penalty),
            ],
        )?;
        let d = spec.discount;
        if d == 1.0 && spec.semantics == Semantics::Return && spec.overshoot_reward.has_penalty() {
            return Err(MdpError::invalid(
                "discount",
                "discount 1 with semantics `return` and an overshoot penalty is rejected: the \
                 penalty can repeat forever, so values diverge; use a discount < 1",
            ));
        }
        if d == 1.0 {
            // Values must stay finite: a state must not be stuck with only certain self-loops.
            for (i, a) in spec.actions.iter().enumerate() {
                if a.probs.first().copied() == Some(1.0) && spec.actions.len() == 1 {
                    return Err(MdpError::invalid(
                        format!("actions[{i}].probs"),
                        "with discount 1 the only action never lifts anything (value -infinity)",
                    ));
                }
            }
        }
        Ok(Self { spec })
    }

    /// The document.
    #[must_use]
    pub fn spec(&self) -> &PileModelSpec {
        &self.spec
    }
    /// Target quantity n.
    #[must_use]
    pub fn n(&self) -> u32 {
        self.spec.n
    }
    /// Objects in the source bin at the start.
    #[must_use]
    pub fn source(&self) -> u32 {
        self.spec.source
    }
    /// The actions.
    #[must_use]
    pub fn actions(&self) -> &[PileAction] {
        &self.spec.actions
    }
    /// State index of (transferred t < n, left m <= source).
    #[must_use]
    pub fn index(&self, t: u32, m: u32) -> usize {
        let w = self.spec.source as usize + 1;
        t as usize * w + (self.spec.source - m.min(self.spec.source)) as usize
    }
    /// (transferred, left) of a transient state index.
    #[must_use]
    pub fn decode(&self, s: usize) -> (u32, u32) {
        let w = self.spec.source as usize + 1;
        let t = u32::try_from(s / w).unwrap_or(u32::MAX);
        let m = self.spec.source - u32::try_from(s % w).unwrap_or(0);
        (t, m)
    }
    /// Index of the goal state.
    #[must_use]
    pub fn goal_state(&self) -> usize {
        self.spec.n as usize * (self.spec.source as usize + 1)
    }
    /// The pmf action `a` uses when `m` objects are left.
    #[must_use]
    pub fn pmf(&self, a: usize, m: u32) -> &[f64] {
        let action = &self.spec.actions[a];
        action
            .by_source
            .iter()
            .filter(|t| m <= t.max_left)
            .min_by_key(|t| t.max_left)
            .map_or(action.probs.as_slice(), |t| t.probs.as_slice())
    }

    fn overshoot_value(&self, t: u32) -> f64 {
        let dist = f64::from(self.spec.n - t);
        match self.spec.overshoot_reward {
            OvershootReward::Penalty => self.spec.overshoot_penalty,
            OvershootReward::State => -dist,
            OvershootReward::StatePenalty => -dist + self.spec.overshoot_penalty,
        }
    }

    /// The same model stored as a [`crate::TabularMdp`].
    pub fn to_tabular(&self) -> Result<crate::TabularMdp> {
        crate::TabularMdp::from_view(self)
    }
}

/// C(k, j) p^j (1-p)^(k-j) without allocation.
fn binomial(k: usize, j: usize, p: f64) -> f64 {
    let mut c = 1.0;
    for i in 0..j {
        c = c * (k - i) as f64 / (i + 1) as f64;
    }
    #[allow(clippy::cast_possible_wrap, clippy::cast_possible_truncation)]
    let r = c * p.powi(j as i32) * (1.0 - p).powi((k - j) as i32);
    r
}

impl MdpView for PileMdp {
    fn num_states(&self) -> usize {
        self.goal_state() + 3
    }
    fn num_actions(&self) -> usize {
        self.spec.actions.len()
    }
    fn discount(&self) -> f64 {
        self.spec.discount
    }
    fn kind(&self, s: usize) -> StateKind {
        let g = self.goal_state();
        if s == g {
            StateKind::Goal
        } else if s > g {
            StateKind::Failure
        } else {
            let (t, m) = self.decode(s);
            if u64::from(t) + u64::from(m) < u64::from(self.spec.n) {
                StateKind::Failure
            } else {
                StateKind::Transient
            }
        }
    }
    fn start(&self) -> usize {
        self.index(0, self.spec.source)
    }
    fn is_monotone(&self) -> bool {
        true
    }
    fn action_name(&self, a: usize) -> &str {
        self.spec.actions.get(a).map_or("", |x| x.name.as_str())
    }
    fn row<F: FnMut(usize, f64, bool)>(&self, s: usize, a: usize, mut f: F) -> RowSummary {
        let (t, m) = self.decode(s);
        let n = self.spec.n;
        let action = &self.spec.actions[a];
        let pmf = self.pmf(a, m);
        let keep = 1.0 - action.drop_probability;
        let over = self.overshoot_value(t);
        let goal = self.goal_state();
        let mut sum = RowSummary::default();
        for k in 0..=(m as usize).min(pmf.len() - 1) {
            // Outcomes above the pile size all lift what is left.
            let p = if k == m as usize {
                pmf[k..].iter().sum()
            } else {
                pmf[k]
            };
            sum.mass += p;
            if p == 0.0 {
                continue;
            }
            let k32 = u32::try_from(k).unwrap_or(u32::MAX);
            if k == 0 {
                sum.p_self += p;
                sum.reward += p * -f64::from(n - t);
                continue;
            }
            if u64::from(t) + k as u64 > u64::from(n) {
                sum.reward += p * over;
                match self.spec.semantics {
                    Semantics::Return => sum.p_self += p,
                    Semantics::Terminal => f(goal + 1, p, false),
                }
                continue;
            }
            for j in 0..=k {
                let pj = p * binomial(k, j, keep);
                if pj == 0.0 {
                    continue;
                }
                if j == 0 && self.spec.drops_return {
                    // Everything fell back into the source bin: the state does not change.
                    sum.p_self += pj;
                    sum.reward += pj * -f64::from(n - t);
                    continue;
                }
                let t2 = t + u32::try_from(j).unwrap_or(0);
                let m2 = if self.spec.drops_return {
                    m - u32::try_from(j).unwrap_or(0)
                } else {
                    m - k32
                };
                let transfers = j > 0;
                if transfers {
                    sum.transfer_prob += pj;
                }
                if t2 == n {
                    sum.reward += pj * self.spec.goal_reward;
                    f(goal, pj, transfers);
                } else if u64::from(t2) + u64::from(m2) < u64::from(n) {
                    sum.reward += pj * self.spec.exhausted_penalty;
                    f(goal + 2, pj, transfers);
                } else {
                    sum.reward += pj * -f64::from(n - t2);
                    f(self.index(t2, m2), pj, transfers);
                }
            }
        }
        sum.reward -= action.cost * sum.mass;
        sum
    }
}

/// The solution document of a pile-aware model (`mogt solve` on a model with `source`): policy
/// and values per [transferred][left] (left = 0..=source), statistics from the start (0, source).
pub type PileSolutionReport = crate::report::SolutionDoc<Vec<Option<String>>, Vec<f64>>;

impl PileSolutionReport {
    /// Builds the report of a solved pile model.
    pub fn new(model: &PileMdp, sol: &crate::Solution) -> Result<Self> {
        let mut policy = Vec::new();
        let mut values = Vec::new();
        for t in 0..model.n() {
            let mut pr = Vec::new();
            let mut vr = Vec::new();
            for m in 0..=model.source() {
                let s = model.index(t, m);
                if model.kind(s) == StateKind::Transient {
                    pr.push(Some(model.action_name(sol.policy[s]).to_string()));
                    vr.push(sol.values[s]);
                } else {
                    pr.push(None);
                    vr.push(0.0);
                }
            }
            policy.push(pr);
            values.push(vr);
        }
        Self::assemble(model, sol, model.start(), policy, values)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::{MogtMdp, SolveOptions, SolverKind, solve};

    const PMF: &str = "[0.06, 0.16, 0.16, 0.42, 0.20]";

    #[test]
    fn large_pile_without_drops_equals_the_plain_model() {
        // A pile much larger than n (no drops, one pmf) never clips a lift before the goal, so
        // the two models are the same decision problem.
        let pile = PileMdp::from_json_str(&format!(
            r#"{{"n": 6, "source": 40, "actions": [{{"name": "B", "probs": {PMF}}}, {{"name": "C", "probs": [0.1, 0.9]}}]}}"#
        ))
        .unwrap();
        let plain = MogtMdp::from_json_str(&format!(
            r#"{{"n": 6, "actions": [{{"name": "B", "probs": {PMF}}}, {{"name": "C", "probs": [0.1, 0.9]}}]}}"#
        ))
        .unwrap();
        let o = SolveOptions::default();
        let a = solve(&pile, SolverKind::Exact, &o).unwrap();
        let b = solve(&plain, SolverKind::Exact, &o).unwrap();
        assert!((a.values[pile.start()] - b.values[0]).abs() < 1e-9);
        let v = solve(&pile, SolverKind::Vi, &o).unwrap();
        assert!((a.values[pile.start()] - v.values[pile.start()]).abs() < 1e-6);
    }

    #[test]
    fn drops_that_return_to_the_source_only_cost_lifts() {
        // Every lift takes one object and drops it with probability 1/2: back in the source
        // bin, the task always succeeds in 2 lifts per object on average.
        let text = |ret: bool| {
            format!(
                r#"{{"n": 2, "source": 3, "drops_return": {ret}, "actions": [{{"name": "one", "probs": [0.0, 1.0], "drop_probability": 0.5}}]}}"#
            )
        };
        let back = PileMdp::from_json_str(&text(true)).unwrap();
        let sol = solve(&back, SolverKind::Exact, &SolveOptions::default()).unwrap();
        let r = PileSolutionReport::new(&back, &sol).unwrap();
        assert!((r.success_probability - 1.0).abs() < 1e-12);
        let stats = crate::policy_stats(&back, &sol.policy).unwrap();
        assert!((stats.expected_lifts[back.start()] - 4.0).abs() < 1e-9);
        assert!((stats.expected_transfers[back.start()] - 2.0).abs() < 1e-9);
        // Lost instead, 3 objects may not be enough for 2.
        let lost = PileMdp::from_json_str(&text(false)).unwrap();
        let sol = solve(&lost, SolverKind::Exact, &SolveOptions::default()).unwrap();
        let r = PileSolutionReport::new(&lost, &sol).unwrap();
        assert!(r.success_probability < 0.9, "{}", r.success_probability);
    }

    #[test]
    fn drops_and_a_small_pile_lower_success() {
        let text = format!(
            r#"{{"n": 4, "source": 5, "semantics": "terminal", "actions": [{{"name": "B", "probs": {PMF}, "drop_probability": 0.2}}]}}"#
        );
        let pile = PileMdp::from_json_str(&text).unwrap();
        let sol = solve(&pile, SolverKind::Exact, &SolveOptions::default()).unwrap();
        let r = PileSolutionReport::new(&pile, &sol).unwrap();
        assert!(r.success_probability < 0.9 && r.success_probability > 0.0);
        // Stored and on-the-fly forms agree.
        let tab = pile.to_tabular().unwrap();
        let s2 = solve(&tab, SolverKind::Exact, &SolveOptions::default()).unwrap();
        assert!((s2.values[pile.start()] - sol.values[pile.start()]).abs() < 1e-9);
    }

    #[test]
    fn bad_pile_models_name_the_field() {
        let e = PileMdp::from_json_str(
            r#"{"n": 4, "source": 3, "actions": [{"name": "a", "probs": [1.0]}]}"#,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("source"), "{e}");
        let e = PileMdp::from_json_str(
            r#"{"n": 2, "source": 3, "actions": [{"name": "a", "probs": [0.5, 0.5], "by_source": [{"max_left": 1, "probs": [0.5]}]}]}"#,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("actions[0].by_source[0].probs"), "{e}");
        let e = PileMdp::from_json_str(
            r#"{"n": 2, "source": 3, "actions": [{"name": "a", "probs": [0.5, 0.5], "drop_probability": 2}]}"#,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("drop_probability"), "{e}");
    }
}
