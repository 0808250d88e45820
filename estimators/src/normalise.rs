//! Feature normalisation with training-split statistics (stored in `models.json`) and the
//! rearrangement of a 113-D feature row into the classifier's input row (docs/estimators.md).

use mogt_envs::world::sensors::palm_cell_index;
use mogt_envs::world::{FEATURE_LEN, FINGER_GRID, NUM_TAXELS, PALM_GRID};
use serde::{Deserialize, Serialize};

use crate::error::{Result, invalid};
use crate::model::MODEL_INPUT;

/// Standard deviations below this are treated as 1 (constant features, e.g. taxels no training
/// trial touched), so they pass through centred instead of blowing up.
pub const MIN_STD: f32 = 1e-6;

/// Per-feature mean and standard deviation over the training rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normaliser {
    /// Mean of each of the 113 features.
    pub mean: Vec<f32>,
    /// Standard deviation of each feature (already floored: 1 where below [`MIN_STD`]).
    pub std: Vec<f32>,
}

/// For each model-input position, the feature index it reads (`None`: a padded palm corner).
fn layout() -> [Option<usize>; MODEL_INPUT] {
    let mut l = [None; MODEL_INPUT];
    let dense = (0..14).chain(110..113);
    for (slot, f) in l.iter_mut().zip(dense) {
        *slot = Some(f);
    }
    let mut at = 17;
    for r in 0..PALM_GRID.0 {
        for c in 0..PALM_GRID.1 {
            l[at] = palm_cell_index(r, c).map(|i| 14 + i);
            at += 1;
        }
    }
    for t in 24..NUM_TAXELS {
        l[at] = Some(14 + t);
        at += 1;
    }
    debug_assert_eq!(
        at,
        17 + PALM_GRID.0 * PALM_GRID.1 + 3 * FINGER_GRID.0 * FINGER_GRID.1
    );
    l
}

impl Normaliser {
    /// Statistics of `rows` of `features` (row-major 113-D), in f64 for accuracy.
    ///
    /// # Errors
    /// No rows.
    pub fn fit(features: &[f32], rows: &[usize]) -> Result<Self> {
        if rows.is_empty() {
            return Err(invalid("train split", "no training rows to normalise with"));
        }
        let mut sum = [0.0f64; FEATURE_LEN];
        let mut sq = [0.0f64; FEATURE_LEN];
        for &r in rows {
            let row = &features[r * FEATURE_LEN..(r + 1) * FEATURE_LEN];
            for (j, &v) in row.iter().enumerate() {
                sum[j] += f64::from(v);
                sq[j] += f64::from(v) * f64::from(v);
            }
        }
        let n = rows.len() as f64;
        let mean: Vec<f32> = sum.iter().map(|s| (s / n) as f32).collect();
        let std = sum
            .iter()
            .zip(&sq)
            .map(|(s, q)| {
                let m = s / n;
                let sd = (q / n - m * m).max(0.0).sqrt() as f32;
                if sd < MIN_STD { 1.0 } else { sd }
            })
            .collect();
        Ok(Self { mean, std })
    }

    /// Checks the lengths and values (after loading from JSON).
    ///
    /// # Errors
    /// Wrong lengths, non-finite values or non-positive deviations.
    pub fn validate(&self) -> Result<()> {
        if self.mean.len() != FEATURE_LEN || self.std.len() != FEATURE_LEN {
            return Err(invalid(
                "normalisation",
                format!("mean/std must have {FEATURE_LEN} values"),
            ));
        }
        if self.mean.iter().any(|v| !v.is_finite())
            || self.std.iter().any(|v| !(v.is_finite() && *v > 0.0))
        {
            return Err(invalid(
                "normalisation",
                "mean must be finite and std finite and > 0",
            ));
        }
        Ok(())
    }

    /// The precomputed per-position source index and scale for [`Self::write_model_row`].
    #[must_use]
    pub fn plan(&self) -> RowPlan {
        let mut p = RowPlan {
            src: [0; MODEL_INPUT],
            mean: [0.0; MODEL_INPUT],
            inv_std: [0.0; MODEL_INPUT],
        };
        for (k, s) in layout().iter().enumerate() {
            if let Some(f) = *s {
                p.src[k] = f;
                p.mean[k] = self.mean[f];
                p.inv_std[k] = 1.0 / self.std[f];
            }
        }
        p
    }
}

/// How to build a model row from a feature row (a padded cell has `inv_std` 0, so it is 0).
#[derive(Debug, Clone)]
pub struct RowPlan {
    src: [usize; MODEL_INPUT],
    mean: [f32; MODEL_INPUT],
    inv_std: [f32; MODEL_INPUT],
}

impl RowPlan {
    /// Writes the normalised, rearranged model row of `features` (113) into `out`
    /// ([`MODEL_INPUT`]); allocation-free.
    pub fn write(&self, features: &[f32], out: &mut [f32]) {
        for k in 0..MODEL_INPUT {
            out[k] = (features[self.src[k]] - self.mean[k]) * self.inv_std[k];
        }
    }

    /// Model rows of `rows` of `features`, appended to `out`.
    pub fn extend(&self, features: &[f32], rows: &[usize], out: &mut Vec<f32>) {
        let mut buf = [0.0f32; MODEL_INPUT];
        out.reserve(rows.len() * MODEL_INPUT);
        for &r in rows {
            self.write(&features[r * FEATURE_LEN..(r + 1) * FEATURE_LEN], &mut buf);
            out.extend_from_slice(&buf);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_and_layout() {
        let mut f = vec![0.0f32; 2 * FEATURE_LEN];
        f[7] = 1.0; // joint 0: values 1 and 3
        f[FEATURE_LEN + 7] = 3.0;
        f[14] = 2.0; // palm taxel 0 (row 0, col 1): 2 and 2
        f[FEATURE_LEN + 14] = 2.0;
        f[112] = -1.0; // strain 2: -1 and 1
        f[FEATURE_LEN + 112] = 1.0;
        f[14 + 24] = 5.0; // F1 taxel 0
        let n = Normaliser::fit(&f, &[0, 1]).unwrap();
        assert_eq!((n.mean[7], n.std[7]), (2.0, 1.0));
        assert_eq!(
            (n.mean[14], n.std[14]),
            (2.0, 1.0),
            "constant: std floored to 1"
        );
        let plan = n.plan();
        let mut out = [9.0f32; MODEL_INPUT];
        plan.write(&f[..FEATURE_LEN], &mut out);
        assert_eq!(out[7], -1.0, "joint 0 is dense position 7");
        assert_eq!(out[16], -1.0, "strain 2 is the last dense position");
        assert_eq!(out[17], 0.0, "palm corner (0, 0) is padding");
        assert_eq!(out[18], 0.0, "palm (0, 1) is taxel 0, centred");
        assert_eq!(
            out[17 + 28],
            1.0,
            "F1 taxel 0 starts the finger grids: (5 - 2.5) / 2.5"
        );
        assert!(Normaliser::fit(&f, &[]).is_err());
        assert!(
            Normaliser {
                mean: vec![0.0; 3],
                std: vec![1.0; 3]
            }
            .validate()
            .is_err()
        );
    }
}
