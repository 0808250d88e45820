//! `mogt select SWEEP_DIR --out grasps.json`: CPPG (1, 2, 3), BEPG, MCPG and their end-grasps
//! from a sweep ([`crate::pipeline::select_and_write`]), then a JSON summary on stdout.

use std::path::PathBuf;

use clap::Args;
use mogt_agents::select::SelectConfig;
use mogt_agents::sweep::SweepData;

use super::common_args::ThreadsArg;

/// Arguments of `mogt select`.
#[derive(Debug, Args)]
pub struct SelectArgs {
    /// A finished (or merged) sweep directory.
    pub sweep_dir: PathBuf,
    /// Where to write grasps.json; selection.json, model.json, table1.md and plots/ go beside it.
    #[arg(long, default_value = "grasps.json")]
    pub out: PathBuf,
    /// A JSON `SelectConfig` (targets, filter_quantile, k_max, eval_trials, ...).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// SFR trials per re-evaluated pre-grasp (overrides the config's `eval_trials`; paper: 100).
    #[arg(long)]
    pub eval_trials: Option<u32>,
    /// The worker pool the re-evaluations run in.
    #[command(flatten)]
    pub threads: ThreadsArg,
}

/// Runs `mogt select`.
///
/// # Errors
/// An unreadable sweep or config, failed trials, I/O errors.
pub fn run(args: &SelectArgs) -> anyhow::Result<()> {
    let data = SweepData::load(&args.sweep_dir)?;
    if !data.is_complete() {
        eprintln!(
            "warning: {} holds {} of {} trials; selecting from what is there",
            args.sweep_dir.display(),
            data.records.len(),
            data.set.len() * data.manifest.config.trials as usize
        );
    }
    let mut cfg: SelectConfig = match &args.config {
        Some(p) => crate::output::read_json_config(p, "select config")?,
        None => SelectConfig::default(),
    };
    if let Some(t) = args.eval_trials {
        cfg.eval_trials = t;
    }
    cfg.validate_for_pile(data.manifest.config.scene.pile.count)?;
    crate::output::check_select_outputs(&args.out)?;
    let types = args
        .threads
        .install(|| crate::pipeline::select_and_write(&data, &cfg, &args.out, cfg.model_n))??;
    let summary: Vec<serde_json::Value> = types
        .grasps
        .iter()
        .map(|g| {
            serde_json::json!({
                "name": g.name,
                "pre_grasp_deg": [g.pre_grasp.spread_deg, g.pre_grasp.f12_deg, g.pre_grasp.f3_deg],
                "mean_held": g.sfr_outcome.mean,
                "probs": g.sfr_outcome.probs,
                "trials": g.sfr_outcome.trials,
            })
        })
        .collect();
    emitln!(
        "{}",
        serde_json::json!({"out": args.out.display().to_string(), "grasps": summary})
    );
    Ok(())
}
