//! The dataset, train and fine-tune stages of `mogt reproduce`, on the estimator crate's
//! library calls: the sim dataset from the sweep's best pre-grasps, the Real sweep (three
//! pre-grasps around the BEPG's, Real domain) and its dataset, the five sim models, and the Real
//! models fine-tuned from them (docs/estimators.md).

use super::grasps::{sweep, top_pregrasps};
use super::progress::bar;
use super::scale::ReproduceConfig;
use crate::error::{Error, Result};
use crate::pipeline::train_progress::ModelsBar;
use mogt_agents::sweep::{SweepConfig, SweepData};
use mogt_envs::grasp::{AngleRange, GraspRole, GraspTypes, PreGraspGrid};
use mogt_envs::world::Domain;
use mogt_estimators::dataset::{DatasetConfig, LabelKind, from_sweep};
use mogt_estimators::{Dataset, ModelsFile, TrainConfig, train_models};
use std::path::Path;

/// An estimator-crate error as the facade's.
pub(crate) fn est(e: mogt_estimators::Error) -> Error {
    Error::Invalid {
        field: "estimators".into(),
        reason: e.to_string(),
    }
}

/// The Real sweep: the BEPG's spread and F1/F2, three F3 values `step` apart around the BEPG's
/// (inside the grid's 0..=132 deg), `trials` each, Real domain.
///
/// # Errors
/// No BEPG among `types`.
pub fn real_sweep_config(cfg: &ReproduceConfig, types: &GraspTypes) -> Result<SweepConfig> {
    let bepg = types
        .grasps
        .iter()
        .find(|g| g.role == GraspRole::Bepg)
        .ok_or_else(|| Error::Invalid {
            field: "select".into(),
            reason: "the selection has no BEPG".into(),
        })?;
    let p = bepg.pre_grasp;
    let step = cfg.dataset.real_f3_step_deg;
    let start = (p.f3_deg - step).clamp(0.0, (132.0 - 2.0 * step).max(0.0));
    let mut c = cfg.sweep.clone();
    c.grid = PreGraspGrid {
        spread: AngleRange::new(p.spread_deg, p.spread_deg, 1.0),
        f12: AngleRange::new(p.f12_deg, p.f12_deg, 1.0),
        f3: AngleRange::new(start, start + 2.0 * step + 1e-6, step),
    };
    c.trials = cfg.dataset.real_trials;
    c.seed = cfg.seed.wrapping_add(101);
    c.scene.domain = Domain::Real;
    Ok(c)
}

/// The dataset stage: `dir/sim` (top pre-grasps of the sim sweep plus synergy trials of the
/// selected types, `dir/grasps.json`) and, when Real is reproduced, `dir/real_sweep` +
/// `dir/real` (the Real sweep plus Real synergy trials).
///
/// # Errors
/// Sweep, dataset or I/O failures.
pub fn datasets(
    cfg: &ReproduceConfig,
    sweep_dir: &Path,
    types: &GraspTypes,
    dir: &Path,
) -> Result<()> {
    let data = SweepData::load(sweep_dir)?;
    std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
    let grasps = dir.join("grasps.json");
    types.save(&grasps)?;
    // Synergy trials of the selected types, labelled both ways (Table II shows both).
    let synergy = |trials: u32| DatasetConfig {
        labels: LabelKind::Both,
        synergy_trials: trials,
        grasps: (trials > 0).then(|| grasps.display().to_string()),
        ..DatasetConfig::default()
    };
    let dcfg = DatasetConfig {
        seed: cfg.seed,
        pregrasps: top_pregrasps(&data, cfg.dataset.top_pregrasps),
        ..synergy(cfg.dataset.synergy_trials)
    };
    build_dataset(sweep_dir, &dcfg, Domain::Sim, &dir.join("sim"))?;
    if cfg.has(Domain::Real) {
        let rs = real_sweep_config(cfg, types)?;
        let rdir = dir.join("real_sweep");
        sweep(&rs, &rdir, "dataset: real sweep")?;
        let rcfg = DatasetConfig {
            seed: cfg.seed.wrapping_add(1),
            ..synergy(cfg.dataset.real_synergy_trials)
        };
        build_dataset(&rdir, &rcfg, Domain::Real, &dir.join("real"))?;
    }
    Ok(())
}

/// Builds the `domain` dataset of the sweep in `sweep_dir` with `dcfg` and saves it to `out`.
fn build_dataset(sweep_dir: &Path, dcfg: &DatasetConfig, domain: Domain, out: &Path) -> Result<()> {
    let (d, domain) = from_sweep(sweep_dir, dcfg, Some(domain)).map_err(est)?;
    d.save(out, dcfg, &sweep_dir.display().to_string(), domain)
        .map_err(est)?;
    Ok(())
}

/// Trains (or resumes, model by model) the five models on the dataset in `data_dir` into
/// `out` (from `base`'s weights when fine-tuning), with their learning-curve charts.
///
/// # Errors
/// Training, chart or I/O failures.
pub fn train(
    data_dir: &Path,
    tcfg: &TrainConfig,
    out: &Path,
    base: Option<&Path>,
    label: &str,
) -> Result<ModelsFile> {
    let (data, manifest): (Dataset, _) = Dataset::load(data_dir).map_err(est)?;
    let pb = bar(label, tcfg.fit.epochs as u64, "epochs");
    let file = train_models(
        &data,
        &manifest,
        data_dir,
        tcfg,
        out,
        base,
        &mut ModelsBar::new(pb.clone(), tcfg.fit.epochs as u64),
    )
    .map_err(est)?;
    pb.finish_and_clear();
    crate::pipeline::train_plots::write_all(&file, out)?;
    Ok(file)
}

/// The sim -> "real" transfer comparison (`finetune/transfer.json` and `transfer.md`): the
/// sim-only, Real-only and fine-tuned models (final labels), each at its own thresholds, on
/// the Real test split; per set, the `models.json` names with their test metrics.
pub type TransferComparison = std::collections::BTreeMap<
    String,
    std::collections::BTreeMap<String, mogt_estimators::metrics::Metrics>,
>;

/// The names of the three sets in [`TransferComparison`], in report order.
pub const TRANSFER_SETS: [&str; 3] = ["sim_only", "real_only", "fine_tuned"];

/// Scores `sets` (name, models directory) on the test split of the dataset in `data_dir` on
/// `label`'s column and writes `transfer.json` / `transfer.md` (final labels) or
/// `transfer_counterfactual.json` / `.md` into `out`.
///
/// # Errors
/// Missing or corrupt models or dataset, I/O failures.
pub fn transfer(
    data_dir: &Path,
    sets: &[(&str, &Path)],
    out: &Path,
    label: LabelKind,
) -> Result<()> {
    use mogt_estimators::Split;
    use mogt_estimators::transfer::{evaluate_dir_on, transfer_table};
    let (data, _): (Dataset, _) = Dataset::load(data_dir).map_err(est)?;
    let mut all = TransferComparison::new();
    for (name, dir) in sets {
        all.insert(
            (*name).to_string(),
            evaluate_dir_on(dir, &data, Split::Test, label).map_err(est)?,
        );
    }
    let refs: Vec<(&str, _)> = sets
        .iter()
        .filter_map(|(n, _)| all.get(*n).map(|m| (*n, m)))
        .collect();
    let (title, stem) = match label {
        LabelKind::Counterfactual => (
            "Sim -> real transfer on the Real test split (counterfactual labels)",
            "transfer_counterfactual",
        ),
        _ => ("Sim -> real transfer on the Real test split", "transfer"),
    };
    let md = transfer_table(title, &refs);
    crate::report::write_atomic(&out.join(format!("{stem}.md")), md.as_bytes())?;
    super::cache::write_json(&out.join(format!("{stem}.json")), &all)
}
