//! Command-line interface: one module per subcommand, each with its clap `Args` and `run`.
use clap::{Parser, Subcommand};

/// `println!` for command output that returns an error instead of panicking, and treats a
/// reader that closed the pipe (`mogt evaluate ... | head`) as the end of the output.
macro_rules! emitln {
    ($($t:tt)*) => {
        $crate::cli::emit(format_args!("{}\n", format_args!($($t)*)))?
    };
}

pub mod common_args;
pub mod compare;
pub mod compare_lift;
pub mod dataset;
pub mod evaluate;
pub mod grasp;
pub mod grasp_rule;
pub mod reproduce;
pub mod run;
pub mod select;
pub mod solve;
pub mod sweep;
pub mod train;
pub mod train_policy;

/// The `mogt` command line.
#[derive(Debug, Parser)]
#[command(
    name = "mogt",
    version,
    about = "Multi-object grasping and transferring"
)]
pub struct Cli {
    /// The subcommand to run.
    #[command(subcommand)]
    pub command: Command,
}

/// All subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// The main job: solve the configured model and compare the policies (report + charts).
    Run(run::RunArgs),
    /// The paper's Tables I-III end to end: sweep -> ... -> physics evaluation (report.md).
    Reproduce(reproduce::ReproduceArgs),
    /// Solve a MOGT model (MODEL.json) and print or write SOLUTION.json.
    Solve(solve::SolveArgs),
    /// Evaluate a policy on a MOGT model: exact statistics and a Monte Carlo check (JSON).
    Evaluate(evaluate::EvaluateArgs),
    /// Run SFR trials from every pre-grasp of a grid (resumable, shardable); `sweep merge`.
    Sweep(sweep::SweepArgs),
    /// Select CPPG (1, 2, 3), BEPG, MCPG and their synergies from a sweep (grasps.json).
    Select(select::SelectArgs),
    /// Close-to-stop-and-lift grasp trials from one pre-grasp in the physics world (JSON).
    Grasp(grasp::GraspArgs),
    /// Per-tick estimator samples (113-D features + labels) from a sweep's traces (.npy).
    Dataset(dataset::DatasetArgs),
    /// Train the five tactile quantity estimators on a dataset (models.json, table2.md).
    Train(train::TrainArgs),
    /// Train a learned transfer policy (q, dqn, ppo) into a POLICY_DIR (resumable).
    TrainPolicy(train_policy::TrainPolicyArgs),
    /// Compare policies (optimal, naive, single, POLICY_DIRs) on the same seeded episodes.
    ///
    /// Episode i of every policy is reset with the same seed, derived from --seed. Without
    /// --config the env's config is the first POLICY_DIR's, else the env's default.
    Compare(compare::CompareArgs),
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    // Env configs with the voting lift rule load trained models through this loader.
    mogt_estimators::install_loader();
    match cli.command {
        Command::Run(args) => run::run(&args),
        Command::Reproduce(args) => reproduce::run(&args),
        Command::Solve(args) => solve::run(&args),
        Command::Evaluate(args) => evaluate::run(&args),
        Command::Sweep(args) => sweep::run(&args),
        Command::Select(args) => select::run(&args),
        Command::Grasp(args) => grasp::run(&args),
        Command::Dataset(args) => dataset::run(&args),
        Command::Train(args) => train::run(&args),
        Command::TrainPolicy(args) => train_policy::run(&args),
        Command::Compare(args) => compare::run(&args),
    }
}

/// Writes command output to stdout (see `emitln!`); a closed pipe is not an error.
pub(crate) fn emit(text: std::fmt::Arguments<'_>) -> std::io::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_fmt(text).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => other,
    }
}
