//! What the env layer sees of a tactile quantity estimator: 113-D feature rows in, one
//! probability per model out, batched. The burn implementation lives in `mogt-estimators`
//! (docs/estimators.md); this crate never depends on burn.

use std::path::Path;
use std::sync::RwLock;

use crate::error::{Error, Result};
use crate::world::FEATURE_LEN;

/// The paper's five binary estimators, in the column order of [`QuantityEstimator`] outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EstimatorModel {
    /// At least one object held.
    NonZero,
    /// Exactly one object.
    One,
    /// Exactly two objects.
    Two,
    /// Exactly three objects.
    Three,
    /// Two or more objects.
    AtLeastTwo,
}

impl EstimatorModel {
    /// All five, in output column order.
    pub const ALL: [Self; 5] = [
        Self::NonZero,
        Self::One,
        Self::Two,
        Self::Three,
        Self::AtLeastTwo,
    ];

    /// The name used in `models.json` and for the model files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::NonZero => "non_zero",
            Self::One => "one",
            Self::Two => "two",
            Self::Three => "three",
            Self::AtLeastTwo => "at_least_two",
        }
    }

    /// Parses a name of [`Self::name`].
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Output column of this model.
    #[must_use]
    pub fn column(self) -> usize {
        self as usize
    }

    /// Whether a trial that held `count` objects is a positive example for this model.
    #[must_use]
    pub fn is_positive(self, count: u32) -> bool {
        match self {
            Self::NonZero => count > 0,
            Self::One => count == 1,
            Self::Two => count == 2,
            Self::Three => count == 3,
            Self::AtLeastTwo => count >= 2,
        }
    }

    /// The exact count `k` of the 1/2/3 models (their RMSE is measured against it).
    #[must_use]
    pub fn exact_count(self) -> Option<u32> {
        match self {
            Self::One => Some(1),
            Self::Two => Some(2),
            Self::Three => Some(3),
            _ => None,
        }
    }
}

/// Number of models (output columns per row).
pub const NUM_ESTIMATORS: usize = EstimatorModel::ALL.len();

/// A batched estimator of the quantity in the grasp.
pub trait QuantityEstimator: Send {
    /// Writes, for each 113-D row of `features` (row-major, `n * FEATURE_LEN` values), the five
    /// models' probabilities into `out` (`n * NUM_ESTIMATORS`, columns in
    /// [`EstimatorModel::ALL`] order).
    ///
    /// # Errors
    /// Buffer lengths that do not match, non-finite features, or a backend failure.
    fn predict_batch(&mut self, features: &[f32], out: &mut [f32]) -> Result<()>;

    /// The decision threshold of `model` (chosen on validation when trained).
    fn threshold(&self, model: EstimatorModel) -> f32;

    /// One env's row: probabilities of all five models.
    ///
    /// # Errors
    /// As [`Self::predict_batch`].
    fn predict_one(&mut self, features: &[f32; FEATURE_LEN]) -> Result<[f32; NUM_ESTIMATORS]> {
        let mut out = [0.0; NUM_ESTIMATORS];
        self.predict_batch(features, &mut out)?;
        Ok(out)
    }
}

/// Builds an estimator from a models directory. This crate cannot load trained models (it does
/// not depend on burn): a crate that can installs its loader with [`set_estimator_loader`].
pub type EstimatorLoader = fn(&Path) -> Result<Box<dyn QuantityEstimator>>;

/// The process-wide loader (none until a front end installs one).
static LOADER: RwLock<Option<EstimatorLoader>> = RwLock::new(None);

/// Installs the loader [`load_estimator`] uses (the `mogt` CLI and the Python module install
/// `mogt_estimators::install_loader` at start-up); a second call replaces the first.
pub fn set_estimator_loader(loader: EstimatorLoader) {
    let mut slot = LOADER
        .write()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    *slot = Some(loader);
}

/// Whether a loader is installed.
#[must_use]
pub fn estimator_loader_installed() -> bool {
    LOADER
        .read()
        .map_or_else(|p| p.into_inner().is_some(), |s| s.is_some())
}

/// Loads the estimators of the models directory `dir` with the installed loader.
///
/// # Errors
/// [`Error::InvalidConfig`] naming `lift.models` when no loader is installed; else the
/// loader's error (a missing or corrupt model file).
pub fn load_estimator(dir: &Path) -> Result<Box<dyn QuantityEstimator>> {
    let loader = *LOADER
        .read()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let Some(load) = loader else {
        return Err(Error::config(
            "lift.models",
            "no estimator loader is installed in this process: the voting lift rule needs \
             trained models, which the `mogt` CLI and the `mogt` Python module load (from Rust, \
             call `mogt_estimators::install_loader()` first)",
        ));
    };
    load(dir)
}

/// Checks that `features` holds whole 113-D rows of finite values; returns the row count.
///
/// # Errors
/// [`Error::BufferSize`] for a partial row, [`Error::InvalidConfig`] naming the first
/// non-finite feature as `features[row][column]`.
pub fn check_features(features: &[f32]) -> Result<usize> {
    if features.len() % FEATURE_LEN != 0 {
        return Err(Error::BufferSize {
            name: "features",
            expected: features.len().div_ceil(FEATURE_LEN) * FEATURE_LEN,
            got: features.len(),
        });
    }
    if let Some(i) = features.iter().position(|v| !v.is_finite()) {
        return Err(Error::config(
            format!("features[{}][{}]", i / FEATURE_LEN, i % FEATURE_LEN),
            "feature is not finite (NaN or infinite)",
        ));
    }
    Ok(features.len() / FEATURE_LEN)
}

/// Checks the buffers of a [`QuantityEstimator::predict_batch`] call ([`check_features`], and
/// `out` of `rows * NUM_ESTIMATORS`); returns the row count.
///
/// # Errors
/// As [`check_features`], or [`Error::BufferSize`] naming `out`.
pub fn check_batch(features: &[f32], out: &[f32]) -> Result<usize> {
    let n = check_features(features)?;
    if out.len() != n * NUM_ESTIMATORS {
        return Err(Error::BufferSize {
            name: "out",
            expected: n * NUM_ESTIMATORS,
            got: out.len(),
        });
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_and_names() {
        let pos: Vec<Vec<u32>> = EstimatorModel::ALL
            .iter()
            .map(|m| (0..6).filter(|&c| m.is_positive(c)).collect())
            .collect();
        assert_eq!(
            pos,
            vec![
                vec![1, 2, 3, 4, 5],
                vec![1],
                vec![2],
                vec![3],
                vec![2, 3, 4, 5]
            ]
        );
        for m in EstimatorModel::ALL {
            assert_eq!(EstimatorModel::from_name(m.name()), Some(m));
        }
        assert_eq!(EstimatorModel::from_name("four"), None);
        assert_eq!(EstimatorModel::AtLeastTwo.column(), 4);
    }

    #[test]
    fn batch_checks_name_the_problem() {
        let f = vec![0.0; 2 * FEATURE_LEN];
        assert_eq!(check_batch(&f, &[0.0; 10]).unwrap(), 2);
        let e = check_batch(&f[..FEATURE_LEN + 1], &[0.0; 10]).unwrap_err();
        assert!(e.to_string().contains("features"), "{e}");
        let e = check_batch(&f, &[0.0; 5]).unwrap_err();
        assert!(e.to_string().contains("out"), "{e}");
        let mut g = f.clone();
        g[FEATURE_LEN + 3] = f32::NAN;
        let e = check_batch(&g, &[0.0; 10]).unwrap_err();
        assert!(e.to_string().contains("features[1][3]"), "{e}");
    }
}
