//! `mogt reproduce [--scale quick|paper] [--domain sim|real|both] [--out DIR] [--seed S]`: the
//! paper's Tables I-III end to end ([`crate::pipeline::reproduce`], docs/reproduce.md). This
//! module only parses arguments and prints what the library returns.

use super::common_args::{SeedArg, ThreadsArg};
use crate::pipeline::reproduce::{self, ReproduceConfig, Scale};
use std::path::PathBuf;

/// Which domains to reproduce.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DomainArg {
    /// Simulation only.
    Sim,
    /// The Real domain only (grasp types are still selected in sim).
    Real,
    /// Both.
    Both,
}

/// The scales on the command line (`test` is hidden: a tiny run for the tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ScaleArg {
    /// At most 10 minutes on 2 cores.
    Quick,
    /// The paper's counts.
    Paper,
    /// Seconds; not a measurement.
    #[value(hide = true)]
    Test,
}

/// Arguments of `mogt reproduce`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// How much to run.
    #[arg(long, value_enum, default_value = "quick")]
    pub scale: ScaleArg,
    /// Domains of Tables II-III.
    #[arg(long, value_enum, default_value = "both")]
    pub domain: DomainArg,
    /// Output directory (stages cached under it; rerun to resume).
    #[arg(long, default_value = "runs/reproduce")]
    pub out: PathBuf,
    /// The root seed.
    #[command(flatten)]
    pub root: SeedArg,
    /// Physics episodes per MDP-MOGT / naive cell (overrides the scale's).
    #[arg(long)]
    pub episodes: Option<u32>,
    /// A JSON file laid over the scale's configuration (unknown fields rejected).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The worker pool the stages run in (results do not depend on it).
    #[command(flatten)]
    pub threads: ThreadsArg,
}

/// Runs `mogt reproduce`.
///
/// # Errors
/// An invalid configuration or any stage's failure.
pub fn run(args: &ReproduceArgs) -> anyhow::Result<()> {
    let scale = match args.scale {
        ScaleArg::Quick => Scale::Quick,
        ScaleArg::Paper => Scale::Paper,
        ScaleArg::Test => Scale::Test,
    };
    let domain = match args.domain {
        DomainArg::Sim => "sim",
        DomainArg::Real => "real",
        DomainArg::Both => "both",
    };
    let domains = reproduce::parse_domains(domain)?;
    let cfg = ReproduceConfig::resolve(
        scale,
        args.root.seed,
        domains,
        args.config.as_deref(),
        args.episodes,
    )?;
    let t0 = std::time::Instant::now();
    let outcome = args
        .threads
        .install(|| reproduce::reproduce(&cfg, &args.out))??;
    crate::cli::emit(format_args!(
        "{}",
        reproduce::tables::markdown(&outcome.report)
    ))?;
    emitln!("\nstages (seconds; cached ones as when computed):");
    for (name, status, secs) in &outcome.stages {
        emitln!("  {name:<12} {status:?} {secs:.1}");
    }
    emitln!(
        "total {:.1} s; wrote {}/{{report.md, report.json, figures/}}",
        t0.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}
