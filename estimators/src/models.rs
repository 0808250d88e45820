//! `models.json` and the five model files of a models directory: the schema, saving a
//! classifier (burn's burnpack format, written atomically) and loading them back.

use std::collections::BTreeMap;
use std::path::Path;

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, Device};
use mogt_envs::grasp::estimator::EstimatorModel;
use mogt_envs::world::Domain;
use serde::{Deserialize, Serialize};

use crate::dataset::LabelKind;
use crate::error::{Error, Result, check_format, format_err, io, read_json, write_atomic};
use crate::metrics::Metrics;
use crate::model::{Classifier, ClassifierConfig};
use crate::normalise::Normaliser;
use crate::train::{Curve, TrainConfig};

/// `models.json` format version written by this code.
pub const FORMAT_VERSION: u32 = 1;

/// One model's entry in `models.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelEntry {
    /// Model file in the directory (burnpack).
    pub file: String,
    /// Decision threshold on the probability, chosen on validation.
    pub threshold: f32,
    /// Metrics on the held-out test split at `threshold`.
    pub test: Metrics,
    /// Metrics on the validation split at `threshold`.
    pub validation: Metrics,
    /// 0-based epoch whose weights were kept.
    pub best_epoch: usize,
    /// Losses per epoch.
    pub curve: Curve,
    /// Training rows after SMOTE.
    pub train_samples: usize,
    /// Synthetic rows SMOTE added.
    pub smote_added: usize,
    /// Wall time of the training loop, s (machine-dependent; not part of the model).
    pub train_seconds: f64,
    /// Training rows processed per second of wall time.
    pub samples_per_second: f64,
    /// Test precision-recall curve: (threshold, precision, recall).
    pub pr_curve: Vec<(f32, f64, f64)>,
}

/// `models.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelsFile {
    /// Format version (1).
    pub format: u32,
    /// Which label the models were trained on (`final` or `counterfactual`).
    pub label: LabelKind,
    /// Domain of the training data.
    pub domain: Domain,
    /// The dataset directory.
    pub dataset: String,
    /// Rows per split of the dataset (`train`, `val`, `test`).
    pub dataset_samples: BTreeMap<String, usize>,
    /// The models directory these were fine-tuned from, if any.
    pub finetuned_from: Option<String>,
    /// Training settings.
    pub config: TrainConfig,
    /// Layer sizes.
    pub arch: ClassifierConfig,
    /// Feature statistics of the training split the models read their inputs with.
    pub normalisation: Normaliser,
    /// The five models by name (`non_zero`, `one`, `two`, `three`, `at_least_two`).
    pub models: BTreeMap<String, ModelEntry>,
}

impl ModelsFile {
    /// Reads and checks `dir/models.json` (all five entries, a valid normalisation).
    ///
    /// # Errors
    /// A missing or malformed file, a missing model entry.
    pub fn load(dir: &Path) -> Result<Self> {
        let path = dir.join("models.json");
        let m: Self = read_json(
            &path,
            "no models.json here (train models with `mogt train`)",
        )?;
        check_format(&path, "format", m.format, FORMAT_VERSION)?;
        m.normalisation.validate()?;
        for model in EstimatorModel::ALL {
            if !m.models.contains_key(model.name()) {
                return Err(format_err(
                    &path,
                    format!("no entry for model `{}`", model.name()),
                ));
            }
        }
        Ok(m)
    }

    /// Writes `dir/models.json` atomically.
    ///
    /// # Errors
    /// I/O errors.
    pub fn save(&self, dir: &Path) -> Result<()> {
        let path = dir.join("models.json");
        let text =
            serde_json::to_string_pretty(self).map_err(|e| format_err(&path, e.to_string()))?;
        write_atomic(&path, (text + "\n").as_bytes())
    }

    /// The entry of `model`.
    ///
    /// # Errors
    /// No such entry (checked by [`Self::load`]).
    pub fn entry(&self, model: EstimatorModel) -> Result<&ModelEntry> {
        self.models.get(model.name()).ok_or_else(|| Error::Invalid {
            field: "models".into(),
            reason: format!("no entry for `{}`", model.name()),
        })
    }
}

/// Writes `model` to `path` (burnpack) atomically.
///
/// # Errors
/// burn's serialisation or I/O errors.
pub fn save_model(model: Classifier, path: &Path) -> Result<()> {
    let bytes = model.into_record().into_bytes().map_err(|e| Error::Model {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    write_atomic(path, &bytes)
}

/// Reads the record of a model file.
///
/// # Errors
/// A missing or corrupt file.
pub fn read_record(path: &Path) -> Result<ModuleRecord> {
    let bytes = std::fs::read(path).map_err(io(path))?;
    ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes)).map_err(|e| Error::Model {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}

/// Loads a model file into an `arch` classifier on `device`.
///
/// # Errors
/// A missing or corrupt file, or one of another architecture.
pub fn load_model(path: &Path, arch: &ClassifierConfig, device: &Device) -> Result<Classifier> {
    arch.init(device)
        .try_load_record(read_record(path)?)
        .map_err(|e| Error::Model {
            path: path.display().to_string(),
            reason: e.to_string(),
        })
}
