//! Batched inference of the five models for many envs at once (the voting lift rule's per-tick
//! call), behind `mogt_envs::grasp::estimator::QuantityEstimator`.
//!
//! The models run in their inference form ([`crate::dense`]: the convolutions as dense
//! matrices). Host-side buffers are reused between calls; burn itself allocates the input
//! tensor's storage and each layer's activations per forward pass (its API takes the input by
//! value). benchmarks/RESULTS.md has the measured cost.

use std::path::Path;

use burn::tensor::activation::sigmoid;
use burn::tensor::{Device, Tensor, TensorData};
use mogt_envs::grasp::estimator::{
    EstimatorModel, NUM_ESTIMATORS, QuantityEstimator, check_batch, check_features,
    set_estimator_loader,
};
use mogt_envs::world::FEATURE_LEN;

use crate::dense::DenseClassifier;
use crate::error::{Error, Result, invalid};
use crate::model::MODEL_INPUT;
use crate::models::{ModelsFile, load_model};
use crate::normalise::RowPlan;

/// The five trained models of a models directory, ready for inference.
#[derive(Debug)]
pub struct Estimators {
    models: Vec<DenseClassifier>,
    thresholds: [f32; NUM_ESTIMATORS],
    plan: RowPlan,
    device: Device,
    rows: Vec<f32>,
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
            models.push(DenseClassifier::new(&model, &device)?);
            thresholds[m.column()] = e.threshold;
        }
        Ok(Self {
            models,
            thresholds,
            plan: file.normalisation.plan(),
            device,
            rows: Vec::new(),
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
        let x = self.input(n);
        copy_probs(&self.models[model.column()], x, out, 1, 0);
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

    fn input(&self, n: usize) -> Tensor<2> {
        Tensor::from_data(
            TensorData::new(self.rows[..n * MODEL_INPUT].to_vec(), [n, MODEL_INPUT]),
            &self.device,
        )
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

fn copy_probs(model: &DenseClassifier, x: Tensor<2>, out: &mut [f32], stride: usize, col: usize) {
    let p = sigmoid(model.forward(x)).into_data();
    if let Ok(s) = p.as_slice::<f32>() {
        for (i, &v) in s.iter().enumerate() {
            out[i * stride + col] = v;
        }
    }
}

impl QuantityEstimator for Estimators {
    fn predict_batch(&mut self, features: &[f32], out: &mut [f32]) -> mogt_envs::Result<()> {
        check_batch(features, out)?;
        let n = self.prepare(features)?;
        let x = self.input(n);
        for (col, model) in self.models.iter().enumerate() {
            copy_probs(model, x.clone(), out, NUM_ESTIMATORS, col);
        }
        Ok(())
    }

    fn threshold(&self, model: EstimatorModel) -> f32 {
        self.thresholds[model.column()]
    }
}
