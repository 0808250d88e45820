//! Seeded Monte Carlo simulation of a policy, with 95 % confidence intervals.
//!
//! Episode i draws from its own stream `rng_from_seed(substream(seed, i))`, so results do not
//! depend on how episodes are scheduled.

use crate::error::{MdpError, Result};
use crate::seed::{rng_from_seed, substream};
use crate::view::{MdpView, StateKind};
use rand::Rng as _;
use serde::{Deserialize, Serialize};

/// z of the two-sided 95 % normal interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// A sample mean with its 95 % confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Sample mean.
    pub mean: f64,
    /// Lower end of the 95 % interval.
    pub ci_low: f64,
    /// Upper end of the 95 % interval.
    pub ci_high: f64,
}

impl Estimate {
    /// A share as `"12.3 % [10.1, 14.6]"` (percent, one decimal).
    #[must_use]
    pub fn percent(&self) -> String {
        format!(
            "{:.1} % [{:.1}, {:.1}]",
            100.0 * self.mean,
            100.0 * self.ci_low,
            100.0 * self.ci_high
        )
    }

    /// Normal-approximation interval mean +- z s / sqrt(N) from a sum and a sum of squares.
    #[must_use]
    pub fn from_moments(sum: f64, sum_sq: f64, count: u64) -> Self {
        if count == 0 {
            return Self {
                mean: f64::NAN,
                ci_low: f64::NAN,
                ci_high: f64::NAN,
            };
        }
        let n = count as f64;
        let mean = sum / n;
        let var = if count > 1 {
            ((sum_sq - n * mean * mean) / (n - 1.0)).max(0.0)
        } else {
            0.0
        };
        let half = Z95 * (var / n).sqrt();
        Self {
            mean,
            ci_low: mean - half,
            ci_high: mean + half,
        }
    }
    /// Wilson score interval for `successes` out of `count` (good near 0 and 1).
    #[must_use]
    pub fn wilson(successes: u64, count: u64) -> Self {
        if count == 0 {
            return Self {
                mean: f64::NAN,
                ci_low: 0.0,
                ci_high: 1.0,
            };
        }
        let n = count as f64;
        let p = successes as f64 / n;
        let z2 = Z95 * Z95;
        let denom = 1.0 + z2 / n;
        let centre = (p + z2 / (2.0 * n)) / denom;
        let half = Z95 * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
        Self {
            mean: p,
            ci_low: (centre - half).max(0.0),
            ci_high: (centre + half).min(1.0),
        }
    }
    /// Whether `x` lies in the interval.
    #[must_use]
    pub fn contains(&self, x: f64) -> bool {
        self.ci_low <= x && x <= self.ci_high
    }
}

/// Monte Carlo results from the start state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MonteCarloStats {
    /// Episodes simulated.
    pub episodes: u64,
    /// Root seed.
    pub seed: u64,
    /// Lifts per episode.
    pub lifts: Estimate,
    /// Transfers per episode.
    pub transfers: Estimate,
    /// Fraction of episodes that reached the goal (Wilson interval).
    pub success: Estimate,
    /// Episodes cut at `max_steps` (counted with their lifts so far, as failures).
    pub truncated: u64,
}

/// Simulates `episodes` episodes of `policy` (one action per model state) from the start state,
/// each at most `max_steps` lifts long.
pub fn simulate<M: MdpView>(
    m: &M,
    policy: &[usize],
    episodes: u64,
    seed: u64,
    max_steps: u64,
) -> Result<MonteCarloStats> {
    if policy.len() != m.num_states() {
        return Err(MdpError::invalid(
            "policy",
            "one action per state is needed",
        ));
    }
    if episodes == 0 {
        return Err(MdpError::invalid("episodes", "must be at least 1"));
    }
    let (mut sl, mut sl2, mut st, mut st2) = (0.0, 0.0, 0.0, 0.0);
    let (mut successes, mut truncated) = (0u64, 0u64);
    for ep in 0..episodes {
        let mut rng = rng_from_seed(substream(seed, ep));
        let mut s = m.start();
        let (mut lifts, mut transfers) = (0u64, 0u64);
        while m.kind(s) == StateKind::Transient {
            if lifts >= max_steps {
                truncated += 1;
                break;
            }
            let a = policy[s];
            if a >= m.num_actions() {
                return Err(MdpError::UnknownAction(format!("policy[{s}] = {a}")));
            }
            // Inverse CDF over the non-self transitions; the rest of the mass is the self-loop.
            let u: f64 = rng.random();
            let mut acc = 0.0;
            let mut chosen: Option<(usize, bool)> = None;
            m.row(s, a, |t, p, tr| {
                acc += p;
                if chosen.is_none() && u < acc {
                    chosen = Some((t, tr));
                }
            });
            lifts += 1;
            if let Some((t, tr)) = chosen {
                transfers += u64::from(tr);
                s = t;
            }
        }
        if m.kind(s) == StateKind::Goal {
            successes += 1;
        }
        let (l, t) = (lifts as f64, transfers as f64);
        sl += l;
        sl2 += l * l;
        st += t;
        st2 += t * t;
    }
    Ok(MonteCarloStats {
        episodes,
        seed,
        lifts: Estimate::from_moments(sl, sl2, episodes),
        transfers: Estimate::from_moments(st, st2, episodes),
        success: Estimate::wilson(successes, episodes),
        truncated,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn percent_writes_the_share_and_its_interval() {
        let e = Estimate::wilson(1, 4);
        assert_eq!(
            e.percent(),
            format!("25.0 % [{:.1}, {:.1}]", 100.0 * e.ci_low, 100.0 * e.ci_high)
        );
        assert!(
            e.percent().starts_with("25.0 % [4.6, 69."),
            "{}",
            e.percent()
        );
    }

    #[test]
    fn wilson_is_inside_unit_interval_and_contains_p() {
        let e = Estimate::wilson(0, 10);
        assert_eq!(e.ci_low, 0.0);
        assert!(e.ci_high > 0.1 && e.ci_high < 0.4);
        let e = Estimate::wilson(50, 100);
        assert!(e.contains(0.5) && (e.ci_high - 0.598).abs() < 0.01);
    }

    #[test]
    fn normal_interval_shrinks_with_n() {
        let a = Estimate::from_moments(10.0, 30.0, 10);
        let b = Estimate::from_moments(100.0, 300.0, 100);
        assert!((a.mean - 1.0).abs() < 1e-12 && (b.mean - 1.0).abs() < 1e-12);
        assert!(b.ci_high - b.ci_low < a.ci_high - a.ci_low);
    }
}
