//! `mogt train`: the five estimators on a dataset (docs/estimators.md): model files,
//! `models.json`, `table2.md`.

use std::path::PathBuf;
use std::time::Instant;

use super::common_args::SeedArg;
use clap::Args;
use mogt_estimators::dataset::LabelKind;
use mogt_estimators::{Dataset, TrainConfig, table, train_models};

use crate::pipeline::train_progress::ModelsBar;

/// Arguments of `mogt train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// A dataset directory (`mogt dataset`).
    pub data: PathBuf,
    /// Output models directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Start from the models in this directory (their weights and normalisation).
    #[arg(long)]
    pub finetune: Option<PathBuf>,
    /// Label to train on: final or counterfactual.
    #[arg(long, default_value = "final")]
    pub label: LabelKind,
    /// Maximum epochs per model (early stopping may end sooner) [default: 12].
    #[arg(long)]
    pub epochs: Option<usize>,
    /// Adam learning rate [default: 1e-3, the paper's]; fine-tuning often wants less, so the
    /// Real set adjusts the sim weights instead of replacing them.
    #[arg(long)]
    pub learning_rate: Option<f64>,
    /// The root seed.
    #[command(flatten)]
    pub root: SeedArg,
    /// Also score these models directories on this dataset's test split (each at its own
    /// thresholds, against the `--label` column) and write `transfer.md` comparing them with
    /// the models trained here; the --finetune base is always included (the sim -> real
    /// report).
    #[arg(long)]
    pub compare: Vec<PathBuf>,
}

/// Scores the base, the compared and the new models on the test split into `transfer.md`.
fn write_transfer(args: &TrainArgs, data: &Dataset) -> anyhow::Result<()> {
    use mogt_estimators::Split;
    use mogt_estimators::transfer::{evaluate_dir_on, transfer_table};
    let mut sets = Vec::new();
    if let Some(base) = &args.finetune {
        sets.push((
            format!("base `{}`", base.display()),
            evaluate_dir_on(base, data, Split::Test, args.label)?,
        ));
    }
    for dir in &args.compare {
        sets.push((
            format!("`{}`", dir.display()),
            evaluate_dir_on(dir, data, Split::Test, args.label)?,
        ));
    }
    let here = if args.finetune.is_some() {
        "fine-tuned"
    } else {
        "trained here"
    };
    sets.push((
        format!("{here} `{}`", args.out.display()),
        evaluate_dir_on(&args.out, data, Split::Test, args.label)?,
    ));
    let refs: Vec<(&str, _)> = sets.iter().map(|(n, m)| (n.as_str(), m)).collect();
    let title = format!("Models on the test split of `{}`", args.data.display());
    let md = transfer_table(&title, &refs);
    mogt_estimators::error::write_atomic(&args.out.join("transfer.md"), md.as_bytes())?;
    Ok(())
}

/// Runs `mogt train`.
///
/// # Errors
/// A bad dataset or base models, I/O errors.
pub fn run(args: &TrainArgs) -> anyhow::Result<()> {
    let mut cfg = TrainConfig {
        label: args.label,
        seed: args.root.seed,
        ..TrainConfig::default()
    };
    if let Some(e) = args.epochs {
        cfg.fit.epochs = e;
    }
    if let Some(lr) = args.learning_rate {
        cfg.fit.learning_rate = lr;
    }
    let (data, manifest) = Dataset::load(&args.data)?;
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(indicatif::ProgressStyle::with_template(
        "[{elapsed_precise}] {wide_bar} epochs {pos}/{len} (five models) {msg}",
    )?);
    let start = Instant::now();
    let result = train_models(
        &data,
        &manifest,
        &args.data,
        &cfg,
        &args.out,
        args.finetune.as_deref(),
        &mut ModelsBar::new(bar.clone(), cfg.fit.epochs as u64),
    );
    bar.finish_and_clear();
    let file = result?;
    let title = format!(
        "Table II: {:?} labels, {:?} test split",
        file.label, file.domain
    );
    let md = match file.domain {
        mogt_envs::world::Domain::Sim => table::table2(&title, Some(&file), None),
        mogt_envs::world::Domain::Real => table::table2(&title, None, Some(&file)),
    };
    mogt_estimators::error::write_atomic(&args.out.join("table2.md"), md.as_bytes())?;
    crate::pipeline::train_plots::write_all(&file, &args.out)?;
    if args.finetune.is_some() || !args.compare.is_empty() {
        write_transfer(args, &data)?;
    }
    let summary: serde_json::Map<String, serde_json::Value> = file
        .models
        .iter()
        .map(|(k, e)| {
            (
                k.clone(),
                serde_json::json!({
                    "threshold": e.threshold,
                    "precision": e.test.precision,
                    "recall": e.test.recall,
                    "rmse": e.test.rmse,
                    "best_epoch": e.best_epoch,
                    "train_seconds": e.train_seconds,
                    "samples_per_second": e.samples_per_second,
                }),
            )
        })
        .collect();
    emitln!(
        "{}",
        serde_json::json!({
            "out": args.out.display().to_string(),
            "seconds": start.elapsed().as_secs_f64(),
            "models": summary,
        })
    );
    Ok(())
}
