//! PPO's action heads: a categorical distribution over the actor's logits (Discrete envs) and a
//! diagonal Gaussian around the actor's outputs with a learned, state-independent log standard
//! deviation (Box envs, as SB3 and CleanRL do). Sampling happens on the host; the log-probability
//! and entropy of the update are burn tensors so they carry gradients.

use std::f64::consts::PI;

use burn::tensor::Tensor;
use burn::tensor::activation::log_softmax;
use rand::Rng as _;
use serde::{Deserialize, Serialize};

use mogt_mdp::seed::Rng;

/// 0.5 ln(2 pi): the Gaussian's normalising constant per dimension.
const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;

/// The bounds a Gaussian head's actions are clipped to before the env sees them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxBounds {
    /// Lower bound per action dimension (-inf: unbounded).
    pub low: Vec<f32>,
    /// Upper bound per action dimension (+inf: unbounded).
    pub high: Vec<f32>,
}

impl BoxBounds {
    /// Action width.
    #[must_use]
    pub fn width(&self) -> usize {
        self.low.len()
    }

    /// Rows of actions `raw` (a multiple of the width) clipped into the bounds, into `out`
    /// (same length).
    pub fn clip_into(&self, raw: &[f32], out: &mut [f32]) {
        let w = self.width().max(1);
        for (o_row, r_row) in out.chunks_mut(w).zip(raw.chunks(w)) {
            for (j, (o, &r)) in o_row.iter_mut().zip(r_row).enumerate() {
                *o = r.clamp(self.low[j], self.high[j]);
            }
        }
    }
}

/// A standard normal draw (Box-Muller; two uniforms per draw keep the stream position fixed).
fn std_normal(rng: &mut Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
}

/// Softmax of `logits` into `probs` (numerically stable).
pub fn softmax_into(logits: &[f32], probs: &mut [f32]) {
    let m = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut sum = 0.0;
    for (p, &z) in probs.iter_mut().zip(logits) {
        *p = (z - m).exp();
        sum += *p;
    }
    for p in probs.iter_mut() {
        *p /= sum;
    }
}

/// Draws an action from the categorical distribution of `logits` (scratch `probs`, same
/// length); returns the action and its log-probability.
pub fn sample_categorical(logits: &[f32], probs: &mut [f32], rng: &mut Rng) -> (usize, f32) {
    softmax_into(logits, probs);
    let u: f32 = rng.random();
    let mut acc = 0.0;
    let mut pick = probs.len() - 1;
    for (j, &p) in probs.iter().enumerate() {
        acc += p;
        if u < acc {
            pick = j;
            break;
        }
    }
    (pick, probs[pick].max(1e-30).ln())
}

/// Draws `raw = mean + exp(log_std) * eps` (the unclipped action PPO learns from); returns its
/// log-density.
pub fn sample_gaussian(mean: &[f32], log_std: &[f32], rng: &mut Rng, raw: &mut [f32]) -> f32 {
    let mut logp = 0.0f64;
    for ((r, &m), &ls) in raw.iter_mut().zip(mean).zip(log_std) {
        let eps = std_normal(rng);
        *r = (f64::from(m) + f64::from(ls).exp() * eps) as f32;
        logp += -0.5 * eps * eps - f64::from(ls) - HALF_LN_2PI;
    }
    logp as f32
}

/// Log-probabilities `[b, 1]` of the one-hot `mask` `[b, n]` actions under `logits` `[b, n]`,
/// and the mean entropy `[1]`.
#[must_use]
pub fn categorical_logp_entropy(logits: Tensor<2>, mask: Tensor<2>) -> (Tensor<2>, Tensor<1>) {
    let logp_all = log_softmax(logits, 1);
    let logp = (logp_all.clone() * mask).sum_dim(1);
    let entropy = (logp_all.clone().exp() * logp_all).sum_dim(1).neg().mean();
    (logp, entropy)
}

/// Log-densities `[b, 1]` of the raw actions `actions` `[b, a]` under N(`mean`, exp(`log_std`)^2)
/// per dimension, and the entropy `[1]` (state-independent: sum log_std + a/2 (1 + ln 2 pi)).
#[must_use]
pub fn gaussian_logp_entropy(
    mean: Tensor<2>,
    log_std: Tensor<1>,
    actions: Tensor<2>,
) -> (Tensor<2>, Tensor<1>) {
    let [b, a] = mean.dims();
    let ls = log_std.clone().unsqueeze::<2>().expand([b, a]);
    let z = (actions - mean) / ls.clone().exp();
    let logp = ((z.clone() * z).mul_scalar(-0.5) - ls).sum_dim(1) - (a as f64 * HALF_LN_2PI);
    let entropy = log_std.sum() + (a as f64 * (0.5 + HALF_LN_2PI));
    (logp, entropy)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::net::{host, tensor2};
    use burn::tensor::{Device, TensorData};
    use mogt_mdp::seed::rng_from_seed;

    #[test]
    fn gaussian_log_density_matches_the_closed_form_on_host_and_tensor() {
        let dev = Device::flex();
        let (mean, log_std) = ([0.5f32, -1.0], [0.0f32, (0.5f32).ln()]);
        let mut raw = [0f32; 2];
        let lp = sample_gaussian(&mean, &log_std, &mut rng_from_seed(3), &mut raw);
        // By hand: sum over dims of -((x - m) / s)^2 / 2 - ln s - ln(2 pi) / 2.
        let hand: f64 = (0..2)
            .map(|j| {
                let s = f64::from(log_std[j]).exp();
                let z = (f64::from(raw[j]) - f64::from(mean[j])) / s;
                -0.5 * z * z - s.ln() - HALF_LN_2PI
            })
            .sum();
        assert!((f64::from(lp) - hand).abs() < 1e-5, "{lp} vs {hand}");
        let ls = Tensor::<1>::from_data(TensorData::new(log_std.to_vec(), [2]), &dev);
        let (t, ent) = gaussian_logp_entropy(
            tensor2(mean.to_vec(), 1, 2, &dev),
            ls,
            tensor2(raw.to_vec(), 1, 2, &dev),
        );
        assert!((f64::from(host(t).unwrap()[0]) - hand).abs() < 1e-5);
        // Entropy of N(., 1) and N(., 0.25): ln(2 pi e) / 2 + ln(0.5) + ln(2 pi e) / 2.
        let want = (2.0 * PI * std::f64::consts::E).ln() + 0.5f64.ln();
        let got = f64::from(ent.into_scalar::<f32>());
        assert!((got - want).abs() < 1e-5, "{got} vs {want}");
    }

    #[test]
    fn gaussian_draws_have_the_asked_mean_and_spread() {
        let mut rng = rng_from_seed(9);
        let (n, mut sum, mut sq) = (20_000, 0.0f64, 0.0f64);
        let mut raw = [0f32; 1];
        for _ in 0..n {
            sample_gaussian(&[2.0], &[(0.5f32).ln()], &mut rng, &mut raw);
            sum += f64::from(raw[0]);
            sq += f64::from(raw[0]).powi(2);
        }
        let mean = sum / f64::from(n);
        let sd = (sq / f64::from(n) - mean * mean).sqrt();
        assert!(
            (mean - 2.0).abs() < 0.02 && (sd - 0.5).abs() < 0.02,
            "{mean} {sd}"
        );
    }

    #[test]
    fn categorical_draws_follow_the_softmax_and_clipping_respects_bounds() {
        let mut rng = rng_from_seed(1);
        let mut probs = [0f32; 3];
        let logits = [0.0f32, (3.0f32).ln(), f32::NEG_INFINITY];
        let mut counts = [0u32; 3];
        for _ in 0..8_000 {
            let (a, lp) = sample_categorical(&logits, &mut probs, &mut rng);
            counts[a] += 1;
            assert!((lp.exp() - probs[a]).abs() < 1e-6);
        }
        assert_eq!(counts[2], 0);
        let share = f64::from(counts[1]) / 8_000.0;
        assert!((share - 0.75).abs() < 0.02, "{share}");
        let b = BoxBounds {
            low: vec![-1.0, f32::NEG_INFINITY],
            high: vec![1.0, f32::INFINITY],
        };
        let mut out = [0f32; 4];
        b.clip_into(&[3.0, -7.5, -2.0, 0.25], &mut out);
        assert_eq!(out, [1.0, -7.5, -1.0, 0.25]);
    }
}
