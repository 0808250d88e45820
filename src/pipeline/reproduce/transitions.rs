//! The transitions stage of `mogt reproduce` (paper section IV, "Data collection for
//! MDP-MOGT"): per domain, every MDP grasp type (BEPG, CPPG-1..3) run `trials` times under each
//! routine as `mogt/Transfer-v0` runs it - `sfr`: pre-grasp + synergy, lifted when the routine
//! ends; `models`: the same with the voting lift rule on the domain's estimators - and Table I's
//! BEPG and MCPG by SFR under the depth aim and the oracle aim. Trial `t` runs on settled pile
//! `t`; results do not depend on the thread count.

use super::in_episode::LiftSample;
use crate::error::Result;
use mogt_envs::envs::{LiftRule, Lifter, RuleTrial};
use mogt_envs::grasp::transitions::{
    MeasuredOutcome, Routine, TrialCount, measure_transitions, measure_with,
};
use mogt_envs::grasp::{GraspRole, GraspTypes};
use mogt_envs::world::{AimMode, GraspWorld, SceneConfig};
use serde::{Deserialize, Serialize};

/// What the stage measured in one domain (`DIR/transitions/<domain>.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DomainTransitions {
    /// `sim` or `real`.
    pub domain: String,
    /// The MDP grasp types under routine `sfr`, in `mdp_grasps.json` order.
    pub sfr: Vec<MeasuredOutcome>,
    /// The MDP grasp types under routine `models` (voting), same order.
    pub models: Vec<MeasuredOutcome>,
    /// BEPG and MCPG by SFR with the depth aim (Table I).
    pub table1_depth: Vec<MeasuredOutcome>,
    /// BEPG and MCPG by SFR with the oracle aim (Table I's reference).
    pub table1_oracle: Vec<MeasuredOutcome>,
    /// The MDP grasp types measured again on smaller fresh piles, largest pile first: the
    /// source bin shrinks as objects are transferred, and a grasp lifts less from a thin pile.
    #[serde(default)]
    pub by_pile: Vec<PileOutcomes>,
    /// Lifts sampled inside Algorithm 1 episodes with random grasp types, per routine.
    #[serde(default)]
    pub in_episodes: EpisodeLifts,
    /// CPPG-k under `routine_end` and under the voting rule, on the same piles.
    #[serde(default)]
    pub vote_check: Vec<super::vote_check::VoteCheck>,
}

/// Lifts sampled inside episodes ([`super::in_episode`]), per routine.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeLifts {
    /// Routine `sfr`.
    pub sfr: Vec<LiftSample>,
    /// Routine `models`.
    pub models: Vec<LiftSample>,
}

/// Both routines' outcomes of the MDP grasp types on fresh piles of `objects` objects.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PileOutcomes {
    /// Objects in the pile.
    pub objects: u32,
    /// Routine `sfr`, in `mdp_grasps.json` order.
    pub sfr: Vec<MeasuredOutcome>,
    /// Routine `models`, same order.
    pub models: Vec<MeasuredOutcome>,
}

/// (objects, outcomes) per smaller pile.
pub type PileSlices<'a> = Vec<(u32, &'a [MeasuredOutcome])>;

impl DomainTransitions {
    /// The lifts sampled inside episodes under `routine`.
    #[must_use]
    pub fn samples(&self, routine: &str) -> &[LiftSample] {
        if routine == "models" {
            &self.in_episodes.models
        } else {
            &self.in_episodes.sfr
        }
    }

    /// The outcomes of `routine` (`sfr` or `models`): on the full pile, then (objects,
    /// outcomes) per smaller pile, largest first.
    #[must_use]
    pub fn routine(&self, routine: &str) -> (&[MeasuredOutcome], PileSlices<'_>) {
        let models = routine == "models";
        let full = if models { &self.models } else { &self.sfr };
        let piles = self.by_pile.iter().map(|p| {
            let outcomes = if models { &p.models } else { &p.sfr };
            (p.objects, outcomes.as_slice())
        });
        (full, piles.collect())
    }
}

/// The smaller piles the MDP types are measured on besides the full one: `steps` sizes evenly
/// spaced from `objects` down to `objects - target` (what is left once the target is
/// transferred), largest first, at least 1 object each and without repeats.
#[must_use]
pub fn pile_sizes(objects: u32, target: u32, steps: u32) -> Vec<u32> {
    let mut out: Vec<u32> = Vec::new();
    for j in 1..=steps {
        let drop = (u64::from(target) * u64::from(j) / u64::from(steps)) as u32;
        let size = objects.saturating_sub(drop).max(1);
        if size < objects && out.last() != Some(&size) {
            out.push(size);
        }
    }
    out
}

/// The grasp types the MDP acts with, in the paper's order: BEPG, then CPPG-k by k (a
/// selection without some of them gives a shorter set; the solve stage rejects one without a
/// CPPG-1).
#[must_use]
pub fn mdp_types(types: &GraspTypes) -> GraspTypes {
    let mut out = types.clone();
    let rank = |r: &GraspRole| match r {
        GraspRole::Bepg => Some(0),
        GraspRole::Cppg { target } => Some(*target),
        GraspRole::Mcpg => None,
    };
    out.grasps.retain(|g| rank(&g.role).is_some());
    out.grasps.sort_by_key(|g| rank(&g.role));
    out
}

/// The BEPG and MCPG of a selection (Table I).
#[must_use]
pub fn table1_types(types: &GraspTypes) -> GraspTypes {
    let mut out = types.clone();
    out.grasps
        .retain(|g| matches!(g.role, GraspRole::Bepg | GraspRole::Mcpg));
    out.grasps.sort_by_key(|g| g.role != GraspRole::Bepg);
    out
}

/// `scene` with its pile cache holding one settled pile per trial, aiming by `aim`.
#[must_use]
pub fn trial_scene(scene: &SceneConfig, aim: AimMode, trials: u32) -> SceneConfig {
    let mut s = scene.clone();
    s.motion.aim = aim;
    s.pile.cache_size = s.pile.cache_size.max(trials as usize);
    s
}

/// Runs every type of `types` `trials` times under `rule` (one [`Lifter`] per worker: the
/// voting rule's estimators are loaded per worker) on worlds of `scene` (world seed `seed`);
/// with `carry`, each lift that held something is carried to the receiving bin as
/// `mogt/Transfer-v0` carries it, and what arrives is counted (the pmfs' drop probability).
///
/// # Errors
/// A bad rule or models directory, or a failed trial.
pub fn measure_rule(
    scene: &SceneConfig,
    types: &GraspTypes,
    rule: &LiftRule,
    (trials, carry): (u32, bool),
    seed: u64,
) -> Result<Vec<MeasuredOutcome>> {
    measure_rule_then(scene, types, rule, trials, seed, |w, t| {
        Ok(if carry && t.held > 0 {
            Some(w.carry_and_release()?.transferred)
        } else {
            None
        })
    })
}

/// [`measure_rule`] whose `after(world, trial)` sees each trial after its lift and returns what
/// a carry delivered (`None`: not carried).
///
/// # Errors
/// As [`measure_rule`], or `after`'s.
pub fn measure_rule_then(
    scene: &SceneConfig,
    types: &GraspTypes,
    rule: &LiftRule,
    trials: u32,
    seed: u64,
    after: impl Fn(&mut GraspWorld, &RuleTrial) -> mogt_envs::Result<Option<usize>> + Sync + Send,
) -> Result<Vec<MeasuredOutcome>> {
    // Checked (and the models loaded) once up front, so a bad directory fails before any trial.
    Lifter::new(rule)?;
    Ok(measure_with(
        scene,
        types,
        trials,
        seed,
        || Lifter::new(rule),
        |w, lifter, g, synergy, pile| {
            let t = lifter.run_trial(w, &g.pre_grasp(), synergy, Some(g.role), pile)?;
            let delivered = after(w, &t)?;
            Ok(TrialCount {
                held: t.held,
                delivered,
            })
        },
    )?)
}

/// How many trials a domain's measurement runs and on which smaller piles.
#[derive(Debug, Clone, PartialEq)]
pub struct DomainPlan {
    /// Trials per MDP grasp type, routine and pile.
    pub trials: u32,
    /// Trials of BEPG and MCPG per aim (Table I).
    pub table1_trials: u32,
    /// The smaller piles (objects) the MDP types are measured on as well, largest first.
    pub pile_sizes: Vec<u32>,
    /// Whether the MDP types' trials carry what they lift and count what arrives.
    pub carry: bool,
}

/// Measures one domain: both routines on `mdp` (on the full pile and on each of
/// `plan.pile_sizes`), Table I on `t1` under both aims.
///
/// # Errors
/// As [`measure_rule`] and `measure_transitions`.
pub fn measure_domain(
    domain: &str,
    scene: &SceneConfig,
    (mdp, t1): (&GraspTypes, &GraspTypes),
    voting: &LiftRule,
    plan: &DomainPlan,
    seed: u64,
) -> Result<DomainTransitions> {
    let (trials, table1_trials) = (plan.trials, plan.table1_trials);
    let run = (trials, plan.carry);
    let depth = trial_scene(scene, AimMode::Depth, trials.max(table1_trials));
    let oracle = trial_scene(scene, AimMode::Oracle, table1_trials);
    let sfr = mogt_envs::grasp::SfrConfig::default();
    let mut by_pile = Vec::with_capacity(plan.pile_sizes.len());
    for &objects in &plan.pile_sizes {
        let mut small = trial_scene(scene, AimMode::Depth, trials);
        small.pile.count = objects as usize;
        by_pile.push(PileOutcomes {
            objects,
            sfr: measure_rule(&small, mdp, &LiftRule::RoutineEnd, run, seed)?,
            models: measure_rule(&small, mdp, voting, run, seed)?,
        });
    }
    Ok(DomainTransitions {
        in_episodes: EpisodeLifts::default(),
        vote_check: Vec::new(),
        by_pile,
        domain: domain.into(),
        sfr: measure_rule(&depth, mdp, &LiftRule::RoutineEnd, run, seed)?,
        models: measure_rule(&depth, mdp, voting, run, seed)?,
        table1_depth: measure_transitions(&depth, t1, Routine::Sfr(sfr), table1_trials, seed)?,
        table1_oracle: measure_transitions(&oracle, t1, Routine::Sfr(sfr), table1_trials, seed)?,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use mogt_envs::threads::with_threads;

    #[test]
    fn mdp_types_are_bepg_then_cppg_by_k_and_table1_types_bepg_then_mcpg() {
        let types = GraspTypes::default();
        let m = mdp_types(&types);
        let roles: Vec<GraspRole> = m.grasps.iter().map(|g| g.role).collect();
        assert_eq!(roles[0], GraspRole::Bepg);
        assert!(roles.iter().all(|r| *r != GraspRole::Mcpg));
        let ks: Vec<u32> = roles
            .iter()
            .filter_map(|r| match r {
                GraspRole::Cppg { target } => Some(*target),
                _ => None,
            })
            .collect();
        assert!(ks.windows(2).all(|w| w[0] < w[1]), "{ks:?}");
        let t = table1_types(&types);
        assert!(t.grasps.len() <= 2 && t.grasps[0].role == GraspRole::Bepg);
    }

    #[test]
    fn pile_sizes_step_down_to_what_is_left_at_the_target() {
        assert_eq!(pile_sizes(30, 10, 2), vec![25, 20]);
        assert_eq!(pile_sizes(30, 10, 0), Vec::<u32>::new());
        assert_eq!(pile_sizes(10, 10, 2), vec![5, 1]);
        // More steps than objects to remove: no repeats, never the full pile.
        assert_eq!(pile_sizes(12, 2, 4), vec![11, 10]);
    }

    #[test]
    fn rule_measurements_do_not_depend_on_the_thread_count() {
        let mut scene = SceneConfig::default();
        scene.pile.count = 8;
        let scene = trial_scene(&scene, AimMode::Depth, 3);
        assert!(scene.pile.cache_size >= 3);
        let mut types = mdp_types(&GraspTypes::default());
        types.grasps.truncate(1);
        let run = |threads| {
            with_threads(Some(threads), || {
                measure_rule(&scene, &types, &LiftRule::RoutineEnd, (3, true), 5).unwrap()
            })
            .unwrap()
        };
        let one = run(1);
        assert_eq!(one[0].counts.iter().sum::<u32>(), 3);
        let held: u32 = one[0]
            .counts
            .iter()
            .enumerate()
            .map(|(k, c)| k as u32 * c)
            .sum();
        assert_eq!(one[0].carried, held, "every held object is carried");
        assert!(one[0].delivered <= one[0].carried);
        assert_eq!(one, run(2));
    }
}
