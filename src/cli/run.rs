//! `mogt run [--config FILE] [--out DIR]`: the main job ([`crate::pipeline::run`]). Prints the
//! policy table; writes `report.json`, `config.json` and the `policies.svg/png` chart.

use crate::pipeline::{self, RUN_ARTIFACTS, RunConfig};
use std::path::PathBuf;

/// Arguments of `mogt run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Run configuration (JSON, unknown fields rejected); default: the embedded examples/run.json.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "runs/default")]
    pub out: PathBuf,
}

/// Runs `mogt run`.
///
/// # Errors
/// An invalid configuration or any stage's failure.
pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    let config = RunConfig::load(args.config.as_deref())?;
    let bar = indicatif::ProgressBar::new(0);
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let (_, report) = pipeline::run(config, &args.out, Some(&progress))?;
    bar.finish_and_clear();
    crate::cli::emit(format_args!("{}", pipeline::table(&report)))?;
    emitln!(
        "wrote {}/{{{}}}",
        args.out.display(),
        RUN_ARTIFACTS.join(", ")
    );
    Ok(())
}
