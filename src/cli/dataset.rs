//! `mogt dataset`: per-tick estimator samples from a sweep's traces (docs/estimators.md).

use std::path::PathBuf;
use std::time::Instant;

use super::common_args::SeedArg;
use clap::Args;
use mogt_envs::world::Domain;
use mogt_estimators::dataset::{DatasetConfig, LabelKind, from_sweep};

/// Arguments of `mogt dataset`.
#[derive(Debug, Args)]
pub struct DatasetArgs {
    /// A whole (or merged) sweep directory with traces (`mogt sweep`).
    #[arg(long)]
    pub sweep: PathBuf,
    /// grasps.json of `mogt select`: its types' synergies run the new synergy trials.
    #[arg(long)]
    pub grasps: Option<PathBuf>,
    /// New synergy trials per selected grasp type, on fresh piles of the sweep's scene (needs
    /// --grasps).
    #[arg(long, default_value_t = 0)]
    pub synergy_trials: u32,
    /// Counterfactual labels at every this many steps of a synergy trial (and its last).
    #[arg(long, default_value_t = 1)]
    pub counterfactual_every: u32,
    /// Domain the rows must come from (checked against the sweep's scene).
    #[arg(long)]
    pub domain: Option<Domain>,
    /// final (the count after the trial's lift), counterfactual (the count a lift at that step
    /// would hold: snapshot, lift, count, restore; synergy trials only) or both.
    #[arg(long, default_value = "final")]
    pub labels: LabelKind,
    /// The root seed.
    #[command(flatten)]
    pub root: SeedArg,
    /// Only these pre-grasp ids of the sweep (comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub pregrasps: Vec<u32>,
    /// Output directory (columns as .npy + manifest.json).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `mogt dataset`.
///
/// # Errors
/// Unsupported options, a bad sweep, I/O errors.
pub fn run(args: &DatasetArgs) -> anyhow::Result<()> {
    let cfg = DatasetConfig {
        labels: args.labels,
        seed: args.root.seed,
        synergy_trials: args.synergy_trials,
        pregrasps: args.pregrasps.clone(),
        grasps: args.grasps.as_ref().map(|p| p.display().to_string()),
        counterfactual_every: args.counterfactual_every,
        ..DatasetConfig::default()
    };
    let start = Instant::now();
    let (data, domain) = from_sweep(&args.sweep, &cfg, args.domain)?;
    let source = args.sweep.display().to_string();
    let m = data.save(&args.out, &cfg, &source, domain)?;
    emitln!(
        "{}",
        serde_json::json!({
            "out": args.out.display().to_string(),
            "samples": m.samples,
            "trials": m.trials,
            "domain": domain,
            "counts": m.counts,
            "seconds": start.elapsed().as_secs_f64(),
        })
    );
    Ok(())
}
