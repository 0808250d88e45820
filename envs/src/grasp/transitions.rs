//! Transition models from physics, the paper's way (section IV): every grasp type of a set run
//! `trials` times by one routine on the world's piles, its outcome pmf with a 95 % Wilson
//! interval per count and a normal interval on the mean, and the MOGT model of those pmfs.
//! Trial `t` runs on pile `t` (`reset(t)`): with `pile.cache_size >= trials` every trial has its
//! own settled pile. Results do not depend on the thread count.

use mogt_mdp::Estimate;
use mogt_mdp::model::{GraspAction, MogtMdp, MogtModelSpec};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{
    GraspType, GraspTypes, SfrConfig, Synergy, TrialSeeds, run_sfr_trial, run_synergy_trial,
};
use crate::error::{Error, Result};
use crate::world::{GraspWorld, SceneConfig};

/// Which grasp routine a transition model is measured with.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Routine {
    /// The grasp type's synergy to its end-grasp (what `mogt/Transfer-v0` runs by default).
    Synergy,
    /// The stochastic flexing routine from the grasp type's pre-grasp.
    Sfr(SfrConfig),
}

/// One grasp type's measured outcome distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasuredOutcome {
    /// The grasp type's name.
    pub name: String,
    /// Trials run.
    pub trials: u32,
    /// `counts[k]` = trials that held k objects.
    pub counts: Vec<u32>,
    /// P(k) with its 95 % Wilson interval, per k.
    pub probs: Vec<Estimate>,
    /// Mean count held with its 95 % normal interval.
    pub mean: Estimate,
    /// Objects the trials carried to the receiving bin after the lift (0 when the trials
    /// did not carry).
    #[serde(default)]
    pub carried: u32,
    /// Of those, the objects that arrived (the rest fell out on the way).
    #[serde(default)]
    pub delivered: u32,
}

impl MeasuredOutcome {
    /// The share of carried objects that fell out on the way (0 when none were carried).
    #[must_use]
    pub fn drop_probability(&self) -> f64 {
        drop_share(u64::from(self.carried), u64::from(self.delivered))
    }
}

/// The share of `carried` objects that did not arrive (`delivered` of them did); 0 when none
/// were carried.
#[must_use]
pub fn drop_share(carried: u64, delivered: u64) -> f64 {
    if carried == 0 {
        return 0.0;
    }
    1.0 - delivered.min(carried) as f64 / carried as f64
}

/// What one measured trial gave.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TrialCount {
    /// Objects held after the lift.
    pub held: usize,
    /// Objects that arrived in the receiving bin when the trial carried them there.
    pub delivered: Option<usize>,
}

impl From<usize> for TrialCount {
    fn from(held: usize) -> Self {
        Self {
            held,
            delivered: None,
        }
    }
}

/// Runs every grasp type of `types` `trials` times with `routine` on worlds of `scene` (world
/// seed `seed`) and returns their outcome distributions in `types` order.
///
/// # Errors
/// `trials` = 0, an invalid scene or grasp type, or a failed trial.
pub fn measure_transitions(
    scene: &SceneConfig,
    types: &GraspTypes,
    routine: Routine,
    trials: u32,
    seed: u64,
) -> Result<Vec<MeasuredOutcome>> {
    measure_with(
        scene,
        types,
        trials,
        seed,
        || Ok(()),
        |w, (), g, synergy, pile| {
            let pre = &g.pre_grasp();
            let trial = match routine {
                Routine::Synergy => run_synergy_trial(w, pre, synergy, pile, &mut |_| {})?,
                Routine::Sfr(cfg) => {
                    let seeds = TrialSeeds {
                        pile,
                        routine: mogt_mdp::seed::substream(seed, pile),
                    };
                    run_sfr_trial(w, pre, &cfg, seeds, &mut |_| {})?
                }
            };
            Ok(trial.held.into())
        },
    )
}

/// Runs every grasp type of `types` `trials` times on worlds of `scene` (world seed `seed`):
/// trial `t` calls `run(world, state, pre_grasp, synergy, t)`, which returns the count held
/// (and what arrived if it carried them), with one `state` from `init` per worker (a lift
/// rule's estimator, say). Returns the outcome distributions in `types` order, independent of
/// the thread count.
///
/// # Errors
/// `trials` = 0, an invalid scene or grasp type, `init`'s or a trial's error.
pub fn measure_with<S>(
    scene: &SceneConfig,
    types: &GraspTypes,
    trials: u32,
    seed: u64,
    init: impl Fn() -> Result<S> + Sync + Send,
    run: impl Fn(&mut GraspWorld, &mut S, &GraspType, &Synergy, u64) -> Result<TrialCount> + Sync + Send,
) -> Result<Vec<MeasuredOutcome>> {
    if trials == 0 {
        return Err(Error::config("trials", "must be >= 1"));
    }
    types.validate()?;
    let mut out = Vec::with_capacity(types.grasps.len());
    for g in &types.grasps {
        let synergy = g.synergy(&scene.hand)?;
        let counts: Vec<TrialCount> = (0..trials)
            .into_par_iter()
            .map_init(
                || (GraspWorld::new(scene.clone(), seed), init()),
                |(w, state), t| -> Result<TrialCount> {
                    let w = w
                        .as_mut()
                        .map_err(|e| Error::config("scene", e.to_string()))?;
                    let state = state
                        .as_mut()
                        .map_err(|e| Error::config("init", e.to_string()))?;
                    run(w, state, g, &synergy, u64::from(t))
                },
            )
            .collect::<Result<_>>()?;
        out.push(outcome_of_trials(&g.name, &counts));
    }
    Ok(out)
}

/// The distribution of the counts held in `trials` of grasp type `name`, with what the
/// carried ones delivered.
#[must_use]
pub fn outcome_of_trials(name: &str, trials: &[TrialCount]) -> MeasuredOutcome {
    let held: Vec<usize> = trials.iter().map(|c| c.held).collect();
    let mut outcome = outcome_of(name, &held);
    for c in trials {
        if let Some(d) = c.delivered {
            outcome.carried += u32::try_from(c.held).unwrap_or(u32::MAX);
            outcome.delivered += u32::try_from(d.min(c.held)).unwrap_or(u32::MAX);
        }
    }
    outcome
}

/// The distribution of the counts `held` (one per trial) of grasp type `name`.
#[must_use]
pub fn outcome_of(name: &str, held: &[usize]) -> MeasuredOutcome {
    let max = held.iter().copied().max().unwrap_or(0);
    let mut counts = vec![0u32; max + 1];
    for &h in held {
        counts[h] += 1;
    }
    let n = held.len() as u64;
    let sum: f64 = held.iter().map(|&h| h as f64).sum();
    let sum_sq: f64 = held.iter().map(|&h| (h * h) as f64).sum();
    MeasuredOutcome {
        name: name.to_string(),
        trials: n as u32,
        probs: counts
            .iter()
            .map(|&c| Estimate::wilson(u64::from(c), n))
            .collect(),
        counts,
        mean: Estimate::from_moments(sum, sum_sq, n),
        carried: 0,
        delivered: 0,
    }
}

/// The MOGT model (target `n`, the documented defaults otherwise) whose actions are the
/// measured pmfs, in `outcomes` order.
///
/// # Errors
/// No outcomes or an invalid model.
pub fn model_of(outcomes: &[MeasuredOutcome], n: u32) -> Result<MogtMdp> {
    let actions = outcomes
        .iter()
        .map(|o| GraspAction::new(o.name.clone(), o.probs.iter().map(|p| p.mean).collect()))
        .collect();
    mogt_model(actions, n)
}

/// The MOGT model of `actions` at target `n` with the documented defaults (return semantics,
/// penalty, discount 0.95, goal 100000, overshoot -1000).
///
/// # Errors
/// An invalid model (no actions, a bad pmf).
pub fn mogt_model(actions: Vec<GraspAction>, n: u32) -> Result<MogtMdp> {
    let spec = MogtModelSpec {
        n,
        actions,
        semantics: Default::default(),
        overshoot_reward: Default::default(),
        discount: 0.95,
        goal_reward: 100_000.0,
        overshoot_penalty: -1000.0,
    };
    Ok(MogtMdp::new(spec)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outcome_of_counts_and_bounds_every_probability() {
        let o = outcome_of("x", &[0, 2, 2, 3]);
        assert_eq!(o.counts, vec![1, 0, 2, 1]);
        assert_eq!(o.trials, 4);
        assert!((o.mean.mean - 1.75).abs() < 1e-12);
        for (p, c) in o.probs.iter().zip(&o.counts) {
            assert!((p.mean - f64::from(*c) / 4.0).abs() < 1e-12);
            assert!(p.ci_low <= p.mean && p.mean <= p.ci_high);
        }
        let m = model_of(&[o], 3).unwrap();
        assert_eq!(m.actions().len(), 1);
        assert!((m.actions()[0].expectation() - 1.75).abs() < 1e-9);
    }

    #[test]
    fn measured_synergy_outcomes_are_thread_independent_and_sum_to_the_trials() {
        let mut scene = SceneConfig::default();
        scene.pile.count = 8;
        scene.pile.cache_size = 3;
        let mut types = GraspTypes::default();
        types.grasps.truncate(2);
        let run = |threads| {
            crate::threads::with_threads(Some(threads), || {
                measure_transitions(&scene, &types, Routine::Synergy, 3, 1).unwrap()
            })
            .unwrap()
        };
        let one = run(1);
        assert_eq!(one.len(), 2);
        for o in &one {
            assert_eq!(o.counts.iter().sum::<u32>(), 3);
        }
        assert_eq!(one, run(2));
        assert!(measure_transitions(&scene, &types, Routine::Synergy, 0, 1).is_err());
    }
}
