//! Input and reward normalisation of the network learners.
//!
//! - [`BoundsScale`]: a fixed map of each observation component with finite Box bounds to
//!   [-1, 1] (DQN; the model env's counts 0..n become -1..1).
//! - [`RunningNorm`]: running mean and variance (Chan's parallel update, as SB3's
//!   `VecNormalize`), for PPO's observations and for its reward scale (the standard
//!   deviation of the discounted return). The +100,000 goal reward against -1 step rewards
//!   is what makes unscaled rewards fail: see docs/policies.md.

use mogt_envs::api::Space;
use serde::{Deserialize, Serialize};

/// Maps components with finite bounds to [-1, 1]; others pass unchanged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundsScale {
    /// Per component: offset.
    pub offset: Vec<f32>,
    /// Per component: factor.
    pub factor: Vec<f32>,
}

impl BoundsScale {
    /// The scale of an observation space of flat length `d`.
    #[must_use]
    pub fn of_space(space: &Space, d: usize) -> Self {
        let mut offset = vec![0.0; d];
        let mut factor = vec![1.0; d];
        if let Some(b) = space.as_box() {
            for (i, (&l, &h)) in b.low().iter().zip(b.high()).enumerate().take(d) {
                if l.is_finite() && h.is_finite() && h > l {
                    offset[i] = 0.5 * (l + h);
                    factor[i] = 2.0 / (h - l);
                }
            }
        }
        Self { offset, factor }
    }

    /// Appends the scaled rows of `obs` to `out`.
    pub fn apply_into(&self, obs: &[f32], out: &mut Vec<f32>) {
        let d = self.offset.len().max(1);
        for row in obs.chunks(d) {
            for ((&x, &o), &f) in row.iter().zip(&self.offset).zip(&self.factor) {
                out.push((x - o) * f);
            }
        }
    }
}

/// Running mean and variance of a vector quantity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunningNorm {
    /// Mean per component.
    pub mean: Vec<f64>,
    /// Variance per component.
    pub var: Vec<f64>,
    /// Samples seen (starts at a small epsilon, as SB3's `RunningMeanStd`).
    pub count: f64,
    /// Normalised values are clipped to [-clip, clip].
    pub clip: f64,
}

impl RunningNorm {
    /// A normaliser of `d` components (mean 0, variance 1).
    #[must_use]
    pub fn new(d: usize, clip: f64) -> Self {
        Self {
            mean: vec![0.0; d],
            var: vec![1.0; d],
            count: 1e-4,
            clip,
        }
    }

    /// Folds a batch of rows (`[B x d]`) into the statistics.
    pub fn update(&mut self, rows: &[f32]) {
        let d = self.mean.len();
        if d == 0 || rows.len() < d {
            return;
        }
        let b = (rows.len() / d) as f64;
        for j in 0..d {
            let col = rows.chunks(d).map(|r| f64::from(r[j]));
            let m: f64 = col.clone().sum::<f64>() / b;
            let v: f64 = col.map(|x| (x - m) * (x - m)).sum::<f64>() / b;
            let delta = m - self.mean[j];
            let total = self.count + b;
            self.mean[j] += delta * b / total;
            let m2 = self.var[j] * self.count + v * b + delta * delta * self.count * b / total;
            self.var[j] = m2 / total;
        }
        self.count += b;
    }

    /// Folds scalar samples into a one-component normaliser.
    pub fn update_scalars(&mut self, xs: &[f64]) {
        let rows: Vec<f32> = xs.iter().map(|&x| x as f32).collect();
        self.update(&rows);
    }

    /// Standard deviation of component `j` (at least 1e-8).
    #[must_use]
    pub fn std(&self, j: usize) -> f64 {
        (self.var[j] + 1e-8).sqrt()
    }

    /// Appends the normalised, clipped rows of `obs` to `out`.
    pub fn apply_into(&self, obs: &[f32], out: &mut Vec<f32>) {
        let d = self.mean.len().max(1);
        for row in obs.chunks(d) {
            for (j, &x) in row.iter().enumerate() {
                let z = (f64::from(x) - self.mean[j]) / self.std(j);
                out.push(z.clamp(-self.clip, self.clip) as f32);
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn running_norm_matches_the_batch_moments() {
        let mut n = RunningNorm::new(2, 10.0);
        let rows: Vec<f32> = (0..100).flat_map(|i| [i as f32, 5.0]).collect();
        n.update(&rows[..60]);
        n.update(&rows[60..]);
        assert!((n.mean[0] - 49.5).abs() < 1e-3, "{}", n.mean[0]);
        assert!((n.var[0] - 833.25).abs() < 0.1, "{}", n.var[0]);
        assert!((n.mean[1] - 5.0).abs() < 1e-3 && n.var[1] < 1e-3);
        let mut out = Vec::new();
        n.apply_into(&[49.5, 5.0], &mut out);
        assert!(out[0].abs() < 1e-3);
    }

    #[test]
    fn bounds_scale_maps_to_unit_interval() {
        let s = Space::Box(
            mogt_envs::api::BoxSpace::new(vec![0.0, 0.0], vec![10.0, 4.0], vec![2]).unwrap(),
        );
        let b = BoundsScale::of_space(&s, 2);
        let mut out = Vec::new();
        b.apply_into(&[0.0, 4.0, 5.0, 2.0], &mut out);
        assert_eq!(out, vec![-1.0, 1.0, 0.0, 0.0]);
    }
}
