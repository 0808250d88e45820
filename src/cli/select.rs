//! `mogt select SWEEP_DIR --out grasps.json`: CPPG (1, 2, 3), BEPG, MCPG and their end-grasps
//! from a sweep ([`crate::pipeline::SelectInput`]), then a JSON summary on stdout.

use std::path::PathBuf;

use crate::pipeline::SelectInput;
use clap::Args;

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
    let input = SelectInput::load(
        &args.sweep_dir,
        args.config.as_deref(),
        args.eval_trials,
        &args.out,
    )?;
    let (held, complete) = input.trials();
    if held < complete {
        eprintln!(
            "warning: {} holds {held} of {complete} trials; selecting from what is there",
            args.sweep_dir.display(),
        );
    }
    let summary = args.threads.install(|| input.run(&args.out))??;
    emitln!("{summary}");
    Ok(())
}
