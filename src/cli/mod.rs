//! Command-line interface: one module per subcommand, each with its clap `Args` and `run`.
use clap::{Parser, Subcommand};

/// The `mogt` command line.
#[derive(Debug, Parser)]
#[command(name = "mogt", version, about = "Multi-object grasping and transferring")]
pub struct Cli {
    /// The subcommand to run.
    #[command(subcommand)]
    pub command: Command,
}

/// All subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {}
}
