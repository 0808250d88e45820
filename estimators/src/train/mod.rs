//! `mogt train`: the five classifiers on a dataset, with SMOTE on the training split,
//! thresholds on validation and metrics on test; the five in parallel (one per core), each
//! written as soon as it is done, so an interrupted run resumes with the unfinished ones.

mod fit;

pub use fit::{Curve, FitConfig, Fitted, Rows, fit, logits, renumber};

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

use burn::tensor::Device;
use mogt_envs::grasp::estimator::EstimatorModel;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dataset::{Dataset, DatasetManifest, LabelKind, Split};
use crate::error::{Result, format_err, invalid, io, write_atomic};
use crate::metrics::{choose_threshold, evaluate, pr_curve};
use crate::model::{ClassifierConfig, MODEL_INPUT};
use crate::models::{FORMAT_VERSION, ModelEntry, ModelsFile, load_model, read_record, save_model};
use crate::normalise::Normaliser;
use crate::smote::{SmoteConfig, oversample};

/// Everything that determines the trained models.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Label to train on: `final` (default) or `counterfactual`.
    pub label: LabelKind,
    /// Root seed; model `m` uses `seed + column(m)`. Default 0.
    pub seed: u64,
    /// Optimisation.
    pub fit: FitConfig,
    /// Class balancing of the training split.
    pub smote: SmoteConfig,
    /// Lowest validation recall a chosen threshold may have. Default 0.5, the recall Table II
    /// asks of the test split: the threshold of highest precision that still finds half of
    /// the positives (the voting rule re-grasps where a model says no, so it wants precision).
    pub min_recall: f64,
    /// Layer sizes (ignored when fine-tuning: the base models' are used).
    pub arch: ClassifierConfig,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            label: LabelKind::Final,
            seed: 0,
            fit: FitConfig::default(),
            smote: SmoteConfig::default(),
            min_recall: 0.5,
            arch: ClassifierConfig::default(),
        }
    }
}

impl TrainConfig {
    /// The defaults but at most `epochs` epochs per model: the quick trainings of tests,
    /// benchmarks and smoke runs, where only the files matter, not the models' quality.
    #[must_use]
    pub fn with_epochs(epochs: usize) -> Self {
        Self {
            fit: FitConfig {
                epochs,
                ..FitConfig::default()
            },
            ..Self::default()
        }
    }
}

/// Model rows, labels and counts of one split.
struct SplitRows {
    x: Vec<f32>,
    counts: Vec<u8>,
}

impl SplitRows {
    fn new(d: &Dataset, split: Split, norm: &Normaliser, label: LabelKind) -> Result<Self> {
        let column = d.labels(label);
        let rows = d.labelled_rows(split, label)?;
        let mut x = Vec::new();
        norm.plan().extend(&d.features, &rows, &mut x);
        Ok(Self {
            x,
            counts: rows.iter().map(|&r| column[r]).collect(),
        })
    }

    fn labels(&self, m: EstimatorModel) -> Vec<bool> {
        self.counts
            .iter()
            .map(|&c| m.is_positive(u32::from(c)))
            .collect()
    }
}

/// What a partly finished run leaves per model (`NAME.json` beside `NAME.bpk`) to be resumed.
#[derive(Serialize, Deserialize)]
struct Done {
    fingerprint: String,
    entry: ModelEntry,
}

/// Progress callbacks of [`train_models`].
pub trait TrainProgress {
    /// Model `model` starts (`resumed`: taken from a previous run).
    fn model(&mut self, model: EstimatorModel, resumed: bool);
    /// An epoch of `model` finished (models train in parallel: calls of several interleave).
    fn epoch(&mut self, model: EstimatorModel, epoch: usize, curve: &Curve);
    /// `model` is finished and written (or was resumed).
    fn done(&mut self, _model: EstimatorModel) {}
}

/// No progress reports, for callers that only want the models.
impl TrainProgress for () {
    fn model(&mut self, _: EstimatorModel, _: bool) {}
    fn epoch(&mut self, _: EstimatorModel, _: usize, _: &Curve) {}
}

/// Trains (or resumes) the five models on `data` into `out`, and writes `models.json`.
/// `finetune` names a models directory whose weights and normalisation start the training.
///
/// # Errors
/// An unsupported label, empty splits, a bad base models directory, I/O errors.
pub fn train_models(
    data: &Dataset,
    manifest: &DatasetManifest,
    dataset_dir: &Path,
    cfg: &TrainConfig,
    out: &Path,
    finetune: Option<&Path>,
    progress: &mut (dyn TrainProgress + Send),
) -> Result<ModelsFile> {
    if cfg.label == LabelKind::Both {
        return Err(invalid("label", "train on `final` or `counterfactual`"));
    }
    if !(0.0..=1.0).contains(&cfg.min_recall) {
        return Err(invalid("min_recall", "must be in [0, 1]"));
    }
    data.validate()?;
    let base = finetune.map(ModelsFile::load).transpose()?;
    let (norm, arch) = match &base {
        Some(b) => (b.normalisation.clone(), b.arch),
        None => (
            Normaliser::fit(&data.features, &data.rows_of(Split::Train))?,
            cfg.arch,
        ),
    };
    let train = SplitRows::new(data, Split::Train, &norm, cfg.label)?;
    let val = SplitRows::new(data, Split::Val, &norm, cfg.label)?;
    let test = SplitRows::new(data, Split::Test, &norm, cfg.label)?;
    std::fs::create_dir_all(out).map_err(io(out))?;
    let fingerprint = serde_json::to_string(&(cfg, manifest, &norm, finetune))
        .map_err(|e| invalid("config", e.to_string()))?;
    let plain = Device::flex();
    let mut models = BTreeMap::new();
    let mut todo = Vec::new();
    for m in EstimatorModel::ALL {
        let done_path = out.join(done_file(m));
        match resumable(&done_path, &out.join(model_file(m)), &fingerprint) {
            Some(entry) => {
                progress.model(m, true);
                progress.done(m);
                models.insert(m.name().to_string(), entry);
            }
            None => todo.push(m),
        }
    }
    // The models are independent and each is seeded by its own column, so they train in
    // parallel (one per core) and give the same files as one after the other.
    let job = ModelJob {
        train: &train,
        val: &val,
        test: &test,
        cfg,
        arch: &arch,
        finetune,
        out,
        fingerprint: &fingerprint,
        progress: Mutex::new(progress),
    };
    let trained = todo
        .par_iter()
        .map(|&m| job.run(m).map(|e| (m, e)))
        .collect::<Result<Vec<_>>>()?;
    for (m, entry) in trained {
        models.insert(m.name().to_string(), entry);
    }
    let file = ModelsFile {
        format: FORMAT_VERSION,
        label: cfg.label,
        domain: manifest.domain,
        dataset: dataset_dir.display().to_string(),
        dataset_samples: manifest
            .counts
            .iter()
            .map(|(k, v)| (k.clone(), v.samples))
            .collect(),
        finetuned_from: finetune.map(|p| p.display().to_string()),
        config: cfg.clone(),
        arch,
        normalisation: norm,
        models,
    };
    file.save(out)?;
    // Every model file must load back into the recorded architecture.
    for m in EstimatorModel::ALL {
        load_model(&out.join(&file.entry(m)?.file), &arch, &plain)?;
    }
    Ok(file)
}

/// A model's weights file in a models directory.
fn model_file(m: EstimatorModel) -> String {
    format!("{}.bpk", m.name())
}

/// A finished model's resumption record ([`Done`]) in a models directory.
fn done_file(m: EstimatorModel) -> String {
    format!("{}.json", m.name())
}

/// What every model of one [`train_models`] call shares.
struct ModelJob<'a, 'p> {
    train: &'a SplitRows,
    val: &'a SplitRows,
    test: &'a SplitRows,
    cfg: &'a TrainConfig,
    arch: &'a ClassifierConfig,
    finetune: Option<&'a Path>,
    out: &'a Path,
    fingerprint: &'a str,
    progress: Mutex<&'p mut (dyn TrainProgress + Send)>,
}

impl ModelJob<'_, '_> {
    fn report(&self, f: impl FnOnce(&mut dyn TrainProgress)) {
        let mut p = self
            .progress
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        f(&mut **p);
    }

    /// Trains, scores and writes model `m` (its weights, then its resumable entry).
    fn run(&self, m: EstimatorModel) -> Result<ModelEntry> {
        let (cfg, out) = (self.cfg, self.out);
        self.report(|p| p.model(m, false));
        let file = model_file(m);
        let seed = cfg.seed.wrapping_add(m.column() as u64);
        let mut x = self.train.x.clone();
        let mut y = self.train.labels(m);
        let added = oversample(&mut x, &mut y, MODEL_INPUT, &cfg.smote, seed);
        let start = match self.finetune {
            Some(dir) => Some(read_record(&dir.join(&file))?),
            None => None,
        };
        let (val, test) = (self.val, self.test);
        let (yv, yt) = (val.labels(m), test.labels(m));
        let t0 = Instant::now();
        let fitted = fit(
            self.arch,
            start,
            Rows { x: &x, y: &y },
            Rows { x: &val.x, y: &yv },
            &cfg.fit,
            seed,
            &mut |e, c| self.report(|p| p.epoch(m, e, c)),
        )?;
        let secs = t0.elapsed().as_secs_f64();
        drop(x);
        let sig = |z: Vec<f32>| -> Vec<f32> { z.into_iter().map(crate::kernel::sigmoid).collect() };
        let pv = sig(logits(&fitted.model, &val.x)?);
        let pt = sig(logits(&fitted.model, &test.x)?);
        let threshold = choose_threshold(&pv, &yv, cfg.min_recall);
        let k = m.exact_count();
        let entry = ModelEntry {
            file: file.clone(),
            threshold,
            test: evaluate(&pt, &yt, &test.counts, k, threshold),
            validation: evaluate(&pv, &yv, &val.counts, k, threshold),
            best_epoch: fitted.best_epoch,
            curve: fitted.curve,
            train_samples: y.len(),
            smote_added: added,
            train_seconds: secs,
            samples_per_second: fitted.rows_seen as f64 / secs.max(1e-9),
            pr_curve: pr_curve(&pt, &yt, 50),
        };
        save_model(fitted.model, &out.join(&file))?;
        let done_path = out.join(done_file(m));
        let done = serde_json::to_string(&Done {
            fingerprint: self.fingerprint.to_string(),
            entry: entry.clone(),
        })
        .map_err(|e| format_err(&done_path, e.to_string()))?;
        write_atomic(&done_path, done.as_bytes())?;
        self.report(|p| p.done(m));
        Ok(entry)
    }
}

/// The finished entry of a previous run with the same inputs, if its model file is there.
fn resumable(done: &Path, model: &Path, fingerprint: &str) -> Option<ModelEntry> {
    let text = std::fs::read_to_string(done).ok()?;
    let d: Done = serde_json::from_str(&text).ok()?;
    (d.fingerprint == fingerprint && model.exists()).then_some(d.entry)
}
