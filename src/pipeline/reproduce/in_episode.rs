//! Transition samples from inside Algorithm 1 episodes: `mogt/Transfer-v0` run with a uniformly
//! random grasp type per action, each lift recorded with the objects left in the source bin
//! before it, the count held and (when it was carried) what arrived. Fresh-pile trials miss
//! what an episode does to its pile - the holes earlier grasps leave, the shakes after empty
//! lifts, the objects that fell back from the hand - and the physics evaluation meets exactly
//! those piles; the solve stage uses these samples where a grasp type has enough of them in a
//! pile-size bin (docs/reproduce.md, "Transition pmfs from inside episodes"). Episode `i` is
//! seeded by `substream(seed, i)`; samples do not depend on the thread count.

use crate::error::Result;
use mogt_envs::api::Env;
use mogt_envs::envs::{TransferConfig, TransferEnv};
use mogt_envs::grasp::transitions::{MeasuredOutcome, TrialCount, outcome_of_trials};
use mogt_mdp::seed::substream;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One lift inside an episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct LiftSample {
    /// Objects in the source bin before the action.
    pub left: u32,
    /// The grasp type (index into `mdp_grasps.json`).
    pub action: u32,
    /// Objects held after the lift.
    pub held: u32,
    /// Objects that arrived in the receiving bin when the lift was carried there (none when it
    /// overshot and was dropped back).
    pub delivered: Option<u32>,
}

/// Runs `episodes` episodes of `cfg` with uniformly random grasp types and returns every lift,
/// in episode order.
///
/// # Errors
/// An invalid env config or a physics error.
pub fn sample_lifts(cfg: &TransferConfig, episodes: u32, seed: u64) -> Result<Vec<LiftSample>> {
    // Validates the config once before spreading the work.
    TransferEnv::new(cfg.clone())?;
    let per: Vec<Vec<LiftSample>> = (0..episodes)
        .into_par_iter()
        .map_init(
            || TransferEnv::new(cfg.clone()),
            |env, i| -> Result<Vec<LiftSample>> {
                let env = env.as_mut().map_err(|e| crate::Error::Invalid {
                    field: "env".into(),
                    reason: e.to_string(),
                })?;
                episode(env, substream(seed, u64::from(i)))
            },
        )
        .collect::<Result<_>>()?;
    Ok(per.into_iter().flatten().collect())
}

fn episode(env: &mut TransferEnv, seed: u64) -> Result<Vec<LiftSample>> {
    let k = env.action_names().count().max(1) as u64;
    let choices = substream(seed, 1);
    let (mut obs, _) = env.reset(Some(seed), None)?;
    let mut out = Vec::new();
    for j in 0u64.. {
        // Uniform over k (a few types: the modulo bias is below 1e-18).
        let action = (substream(choices, j) % k) as u32;
        let step = env.step(&(action as usize))?;
        let get = |key: &str| step.info.get(key).unwrap_or(0.0) as u32;
        let carried = get("overshoot") == 0 && get("lifted") > 0;
        out.push(LiftSample {
            left: obs[2] as u32,
            action,
            held: get("lifted"),
            delivered: carried.then(|| get("kept")),
        });
        obs = step.obs;
        if step.terminated || step.truncated {
            break;
        }
    }
    Ok(out)
}

/// The outcome of grasp type `action` (named `name`) over the samples with `lo <= left <= hi`,
/// with its carry counts; none when fewer than `min` samples fall there.
#[must_use]
pub fn outcome_in(
    samples: &[LiftSample],
    (action, name): (u32, &str),
    (lo, hi): (u32, u32),
    min: u32,
) -> Option<MeasuredOutcome> {
    let mine: Vec<TrialCount> = samples
        .iter()
        .filter(|s| s.action == action && (lo..=hi).contains(&s.left))
        .map(|s| TrialCount {
            held: s.held as usize,
            delivered: s.delivered.map(|d| d as usize),
        })
        .collect();
    if mine.is_empty() || (mine.len() as u64) < u64::from(min) {
        return None;
    }
    Some(outcome_of_trials(name, &mine))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn s(left: u32, action: u32, held: u32, delivered: Option<u32>) -> LiftSample {
        LiftSample {
            left,
            action,
            held,
            delivered,
        }
    }

    #[test]
    fn outcomes_count_one_type_in_one_bin_with_its_carries() {
        let samples = [
            s(30, 0, 2, Some(2)),
            s(29, 0, 1, Some(0)),
            s(30, 1, 3, Some(3)),
            s(20, 0, 0, None),
            s(28, 0, 4, None),
        ];
        let o = outcome_in(&samples, (0, "bepg"), (28, 30), 3).unwrap();
        assert_eq!(o.counts, vec![0, 1, 1, 0, 1]);
        assert_eq!((o.carried, o.delivered), (3, 2));
        assert!(outcome_in(&samples, (0, "bepg"), (28, 30), 4).is_none());
        assert!(outcome_in(&samples, (2, "cppg2"), (0, 30), 0).is_none());
    }
}
