//! Training one classifier: Adam, binary cross-entropy on logits, seeded shuffles, early
//! stopping on validation loss keeping the best epoch's weights.

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param, ParamId};
use burn::optim::{AdamConfig, GradientsParams};
use burn::store::ModuleRecord;
use burn::tensor::activation::log_sigmoid;
use burn::tensor::{Device, Tensor, TensorData};
use rand::SeedableRng as _;
use rand::seq::SliceRandom as _;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::dense::{DenseClassifier, Scratch};
use crate::error::{Result, invalid};
use crate::model::{Classifier, ClassifierConfig, MODEL_INPUT};

/// Serialises seeded initialisation (see [`fit`]).
static INIT_LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Rows per forward pass when evaluating.
const EVAL_BATCH: usize = 4096;

/// Optimisation settings of one classifier.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitConfig {
    /// Maximum epochs. Default 12.
    pub epochs: usize,
    /// Epochs without a lower validation loss before stopping. Default 3.
    pub patience: usize,
    /// Rows per optimiser step. Default 256.
    pub batch: usize,
    /// Adam learning rate. Default 1e-3 (the paper's).
    pub learning_rate: f64,
}

impl Default for FitConfig {
    fn default() -> Self {
        Self {
            epochs: 12,
            patience: 3,
            batch: 256,
            learning_rate: 1e-3,
        }
    }
}

/// Per-epoch mean losses.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Curve {
    /// Mean training loss of each epoch.
    pub train_loss: Vec<f64>,
    /// Validation loss after each epoch.
    pub val_loss: Vec<f64>,
}

/// Model rows and labels of one split.
#[derive(Debug, Clone, Copy)]
pub struct Rows<'a> {
    /// Row-major model rows, `len * MODEL_INPUT`.
    pub x: &'a [f32],
    /// Labels, one per row.
    pub y: &'a [bool],
}

/// A trained classifier (on the plain, non-autodiff device), its best epoch and curve.
#[derive(Debug)]
pub struct Fitted {
    /// The best epoch's weights.
    pub model: Classifier,
    /// 0-based epoch whose weights were kept.
    pub best_epoch: usize,
    /// Losses per epoch.
    pub curve: Curve,
    /// Rows seen in training, all epochs.
    pub rows_seen: usize,
}

fn tensor(x: Vec<f32>, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(x, [rows, cols]), device)
}

/// BCE with logits of one row, in f64 (`max(z, 0) - z y + ln(1 + e^-|z|)`).
fn bce(z: f32, y: bool) -> f64 {
    let z = f64::from(z);
    z.max(0.0) - if y { z } else { 0.0 } + (-z.abs()).exp().ln_1p()
}

/// Logits of every row of `x` with `model` on the plain device, through its inference form
/// (the numbers the voting rule will see: [`crate::dense`]).
///
/// # Errors
/// A model whose layers are not the classifier's.
pub fn logits(model: &Classifier, x: &[f32]) -> Result<Vec<f32>> {
    let model = DenseClassifier::new(model)?;
    let mut out = vec![0.0f32; x.len() / MODEL_INPUT];
    let mut scratch = Scratch::default();
    for (chunk, o) in x
        .chunks(EVAL_BATCH * MODEL_INPUT)
        .zip(out.chunks_mut(EVAL_BATCH))
    {
        model.logits(chunk, o, &mut scratch)?;
    }
    Ok(out)
}

fn mean_loss(z: &[f32], y: &[bool]) -> f64 {
    z.iter().zip(y).map(|(&z, &y)| bce(z, y)).sum::<f64>() / z.len().max(1) as f64
}

/// Trains an `arch` classifier seeded with `seed`, starting from the weights of `start` when
/// given (fine-tuning), on `train`, stopping early
/// on `val`'s loss.
///
/// # Errors
/// Empty splits or row / label lengths that disagree.
pub fn fit(
    arch: &ClassifierConfig,
    start: Option<ModuleRecord>,
    train: Rows<'_>,
    val: Rows<'_>,
    cfg: &FitConfig,
    seed: u64,
    on_epoch: &mut dyn FnMut(usize, &Curve),
) -> Result<Fitted> {
    for (name, r) in [("train", &train), ("val", &val)] {
        if r.y.is_empty() || r.x.len() != r.y.len() * MODEL_INPUT {
            return Err(invalid(
                format!("{name} split"),
                format!(
                    "{} labels for {} values: need >= 1 row",
                    r.y.len(),
                    r.x.len()
                ),
            ));
        }
    }
    if cfg.batch == 0 || cfg.epochs == 0 {
        return Err(invalid("epochs/batch", "must be >= 1"));
    }
    if !(cfg.learning_rate.is_finite() && cfg.learning_rate > 0.0) {
        return Err(invalid("learning_rate", "must be a finite number > 0"));
    }
    let plain = Device::flex();
    let device = plain.clone().autodiff();
    // burn's seed is process-wide and its parameters are drawn lazily, on their first use:
    // seed, then draw every weight (in forward order, as the first forward pass would), all
    // under one lock, so concurrent trainings (threads, tests) cannot interleave their draws.
    let mut model = {
        let _guard = INIT_LOCK
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        device.seed(seed);
        let model = arch.init(&device);
        model.visit(&mut Materialise);
        model
    };
    if let Some(record) = start {
        model = model
            .try_load_record(record)
            .map_err(|e| invalid("finetune", format!("the base model does not fit: {e}")))?;
    }
    let mut optim = AdamConfig::new().init();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5EED_0F_5111F7);
    let n = train.y.len();
    let mut order: Vec<usize> = (0..n).collect();
    let mut curve = Curve::default();
    let mut best: Option<(f64, usize, Classifier)> = None;
    let mut rows_seen = 0;
    for epoch in 0..cfg.epochs {
        order.shuffle(&mut rng);
        let mut sum = 0.0f64;
        for idx in order.chunks(cfg.batch) {
            let b = idx.len();
            let mut xb = Vec::with_capacity(b * MODEL_INPUT);
            let mut yb = Vec::with_capacity(b);
            for &i in idx {
                xb.extend_from_slice(&train.x[i * MODEL_INPUT..(i + 1) * MODEL_INPUT]);
                yb.push(if train.y[i] { 1.0f32 } else { 0.0 });
            }
            let z = model.forward(tensor(xb, b, MODEL_INPUT, &device));
            let y = tensor(yb, b, 1, &device);
            // BCE with logits: (1 - y) z - log sigmoid(z), averaged.
            let loss = (y.neg().add_scalar(1.0) * z.clone() - log_sigmoid(z)).mean();
            sum += f64::from(loss.clone().into_scalar::<f32>()) * b as f64;
            let grads = GradientsParams::from_grads(loss.backward(), &model);
            model = optim.step(cfg.learning_rate, model, grads);
            rows_seen += b;
        }
        let current = model.valid();
        let val_loss = mean_loss(&logits(&current, val.x)?, val.y);
        curve.train_loss.push(sum / n as f64);
        curve.val_loss.push(val_loss);
        on_epoch(epoch, &curve);
        if best.as_ref().is_none_or(|b| val_loss < b.0) {
            best = Some((val_loss, epoch, current));
        } else if best.as_ref().is_some_and(|b| epoch - b.1 >= cfg.patience) {
            break;
        }
    }
    let (_, best_epoch, model) = best.ok_or_else(|| invalid("epochs", "no epoch ran"))?;
    Ok(Fitted {
        model: renumber(model),
        best_epoch,
        curve,
        rows_seen,
    })
}

/// Draws every lazily initialised parameter now (burn initialises a parameter on its first
/// `val()`).
struct Materialise;

impl ModuleVisitor for Materialise {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        drop(param.val());
    }
}

/// Gives the parameters ids 0, 1, 2, ... in visiting order. burn draws parameter ids at random
/// and writes them into the model file; fixed ids make the same training give the same bytes.
#[must_use]
pub fn renumber(model: Classifier) -> Classifier {
    struct Renumber(u64);
    impl ModuleMapper for Renumber {
        fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
            let (_, value, _) = param.consume();
            self.0 += 1;
            Param::initialized(ParamId::from(self.0 - 1), value)
        }
    }
    model.map(&mut Renumber(0))
}
