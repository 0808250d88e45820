//! Transition estimation: outcome counts from grasp trials -> pmf with a 95 % interval per
//! probability, so physics data can feed the MOGT model.

use crate::error::{MdpError, Result};
use crate::model::GraspAction;
use crate::montecarlo::Estimate;
use serde::{Deserialize, Serialize};

/// An estimated outcome pmf.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EstimatedPmf {
    /// `counts[k]` = trials that lifted k objects.
    pub counts: Vec<u64>,
    /// Number of trials.
    pub trials: u64,
    /// Maximum-likelihood pmf counts[k] / trials.
    pub probs: Vec<f64>,
    /// Wilson 95 % interval of each probability (`[low, high]`).
    pub ci95: Vec<[f64; 2]>,
}

impl EstimatedPmf {
    /// Estimates a pmf from outcome counts (trailing zero counts are dropped, k = 0 is kept).
    pub fn from_counts(counts: &[u64]) -> Result<Self> {
        let trials: u64 = counts.iter().sum();
        if trials == 0 {
            return Err(MdpError::invalid("counts", "no trials"));
        }
        let len = counts.iter().rposition(|&c| c > 0).map_or(1, |k| k + 1);
        let counts = counts[..len].to_vec();
        let probs = counts.iter().map(|&c| c as f64 / trials as f64).collect();
        let ci95 = counts
            .iter()
            .map(|&c| {
                let e = Estimate::wilson(c, trials);
                [e.ci_low, e.ci_high]
            })
            .collect();
        Ok(Self {
            counts,
            trials,
            probs,
            ci95,
        })
    }

    /// Estimates a pmf from the objects lifted in each trial.
    pub fn from_outcomes(lifted: &[u32]) -> Result<Self> {
        let max = lifted.iter().copied().max().unwrap_or(0) as usize;
        if max >= crate::model::MAX_OUTCOMES {
            return Err(MdpError::invalid(
                "outcomes",
                format!("{max} objects in one lift is too many"),
            ));
        }
        let mut counts = vec![0u64; max + 1];
        for &k in lifted {
            counts[k as usize] += 1;
        }
        Self::from_counts(&counts)
    }

    /// A MOGT action with this pmf.
    #[must_use]
    pub fn to_action(&self, name: impl Into<String>) -> GraspAction {
        GraspAction::new(name, self.probs.clone())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn counts_give_mle_and_covering_intervals() {
        let e = EstimatedPmf::from_counts(&[3, 8, 8, 21, 10, 0, 0]).unwrap();
        assert_eq!(e.trials, 50);
        assert_eq!(e.probs, vec![0.06, 0.16, 0.16, 0.42, 0.20]);
        for (p, [lo, hi]) in e.probs.iter().zip(&e.ci95) {
            assert!(lo < p && p < hi);
        }
        assert!(EstimatedPmf::from_counts(&[0, 0]).is_err());
    }

    #[test]
    fn outcomes_are_counted() {
        let e = EstimatedPmf::from_outcomes(&[0, 1, 1, 3]).unwrap();
        assert_eq!(e.counts, vec![1, 2, 0, 1]);
        assert!(
            crate::MogtMdp::new(crate::MogtModelSpec {
                n: 3,
                actions: vec![e.to_action("x")],
                semantics: crate::Semantics::Return,
                overshoot_reward: crate::OvershootReward::Penalty,
                discount: 0.9,
                goal_reward: 1e5,
                overshoot_penalty: -1e3,
            })
            .is_ok()
        );
    }
}
