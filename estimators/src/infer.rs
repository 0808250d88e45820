//! Batched inference of the five models for many envs at once (the voting lift rule's per-tick
//! call), behind `mogt_envs::grasp::estimator::QuantityEstimator`.
//!
//! The models run in their inference form ([`crate::dense`]: the convolutions as dense
//! matrices, the products on the host, [`crate::kernel`]). Every buffer is reused between
//! calls: after the first call of a batch size, a call allocates nothing.
//! benchmarks/RESULTS.md has the measured cost.

use std::path::Path;

use burn::tensor::Device;
use mogt_envs::grasp::estimator::{
    EstimatorModel, NUM_ESTIMATORS, QuantityEstimator, check_batch, check_features,
    set_estimator_loader,
};
use mogt_envs::world::FEATURE_LEN;

use crate::dense::{DenseClassifier, Scratch};
use crate::error::{Error, Result, invalid};
use crate::kernel::sigmoid;
use crate::model::MODEL_INPUT;
use crate::models::{ModelsFile, load_model};
use crate::normalise::RowPlan;

/// The five trained models of a models directory, ready for inference.
#[derive(Debug)]
pub struct Estimators {
    models: Vec<DenseClassifier>,
    thresholds: [f32; NUM_ESTIMATORS],
    plan: RowPlan,
    rows: Vec<f32>,
    logits: Vec<f32>,
    scratch: Scratch,
    /// The loaded `models.json`.
    pub file: ModelsFile,
}

impl Estimators {
    /// Loads `dir/models.json` and the five model files.
    ///
    /// # Errors
    /// A missing or corrupt `models.json` or model file.
    pub fn load(dir: &Path) -> Result<Self> {
        let file = ModelsFile::load(dir)?;
        let device = Device::flex();
        let mut models = Vec::with_capacity(NUM_ESTIMATORS);
        let mut thresholds = [0.5; NUM_ESTIMATORS];
        for m in EstimatorModel::ALL {
            let e = file.entry(m)?;
            let model = load_model(&dir.join(&e.file), &file.arch, &device)?;
            models.push(DenseClassifier::new(&model)?);
            thresholds[m.column()] = e.threshold;
        }
        Ok(Self {
            models,
            thresholds,
            plan: file.normalisation.plan(),
            rows: Vec::new(),
            logits: Vec::new(),
            scratch: Scratch::default(),
            file,
        })
    }

    /// Probabilities of one model for `n` feature rows, into `out` (`n` values).
    ///
    /// # Errors
    /// As [`QuantityEstimator::predict_batch`].
    pub fn predict_model(
        &mut self,
        model: EstimatorModel,
        features: &[f32],
        out: &mut [f32],
    ) -> Result<()> {
        let n = self.prepare(features)?;
        if out.len() != n {
            return Err(invalid(
                "out",
                format!("length {}, expected {n}", out.len()),
            ));
        }
        self.score(model.column(), n, out, 1, 0)?;
        Ok(())
    }

    /// Validates `features` and writes their model rows into the reused buffer.
    fn prepare(&mut self, features: &[f32]) -> mogt_envs::Result<usize> {
        let n = check_features(features)?;
        self.rows.resize(n * MODEL_INPUT, 0.0);
        for (f, r) in features
            .chunks_exact(FEATURE_LEN)
            .zip(self.rows.chunks_exact_mut(MODEL_INPUT))
        {
            self.plan.write(f, r);
        }
        Ok(n)
    }

    /// Probabilities of model `col` for the `n` prepared rows into `out[i * stride + at]`.
    fn score(
        &mut self,
        col: usize,
        n: usize,
        out: &mut [f32],
        stride: usize,
        at: usize,
    ) -> Result<()> {
        self.logits.resize(n, 0.0);
        self.models[col].logits(
            &self.rows[..n * MODEL_INPUT],
            &mut self.logits,
            &mut self.scratch,
        )?;
        for (i, &z) in self.logits.iter().enumerate() {
            out[i * stride + at] = sigmoid(z);
        }
        Ok(())
    }
}

/// Installs [`Estimators::load`] as the process's estimator loader, so that env configs with
/// the voting lift rule (`mogt_envs::envs::LiftRule::Voting`) can be built from JSON. The `mogt`
/// CLI and the Python module call it at start-up; calling it again is harmless.
pub fn install_loader() {
    set_estimator_loader(load_boxed);
}

fn load_boxed(dir: &Path) -> mogt_envs::Result<Box<dyn QuantityEstimator>> {
    match Estimators::load(dir) {
        Ok(e) => Ok(Box::new(e)),
        Err(Error::Env(e)) => Err(e),
        Err(e) => Err(mogt_envs::Error::config("lift.models", e.to_string())),
    }
}

impl QuantityEstimator for Estimators {
    fn predict_batch(&mut self, features: &[f32], out: &mut [f32]) -> mogt_envs::Result<()> {
        check_batch(features, out)?;
        let n = self.prepare(features)?;
        for col in 0..self.models.len() {
            self.score(col, n, out, NUM_ESTIMATORS, col)
                .map_err(|e| mogt_envs::Error::config("estimators", e.to_string()))?;
        }
        Ok(())
    }

    fn threshold(&self, model: EstimatorModel) -> f32 {
        self.thresholds[model.column()]
    }
}
