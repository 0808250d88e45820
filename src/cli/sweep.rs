//! `mogt sweep`: SFR trials from every pre-grasp of a grid (paper section III-B), and
//! `mogt sweep merge` to join shards run on several machines.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use clap::{Args, Subcommand, ValueEnum};
use mogt_agents::sweep::{RunOptions, Shard, SweepConfig, WorldRunner, merge_shards, run_sweep};
use mogt_envs::grasp::PreGraspGrid;

use super::common_args::ThreadsArg;

/// Which pre-grasp grid to sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum GridName {
    /// The paper's 9,000 pre-grasps (10 spreads x 20 F1=F2 x 45 F3 angles).
    Paper,
    /// 480 pre-grasps, a subset of the paper grid (4 spreads x 10 x 12).
    Small,
}

/// Arguments of `mogt sweep`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    /// `merge`: join shards.
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// Pre-grasp grid.
    #[arg(long, value_enum, default_value = "paper")]
    pub grid: GridName,
    /// `--trials`, `--objects` and `--seed`, over the defaults or the --config file.
    #[command(flatten)]
    pub overrides: SweepOverrides,
    /// Run only shard I of N (`I/N`); merge the shards with `mogt sweep merge`.
    #[arg(long)]
    pub shard: Option<String>,
    /// Output directory (resumed if it holds the same sweep).
    #[arg(long, default_value = "sweep")]
    pub out: PathBuf,
    /// A JSON `SweepConfig` (grid, sfr, scene, ...) used instead of the defaults (and of
    /// --grid); --trials, --objects and --seed override it when given.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The worker pool the trials run in.
    #[command(flatten)]
    pub threads: ThreadsArg,
    /// Do not write per-step sensor traces.
    #[arg(long)]
    pub no_traces: bool,
    /// Trials per write (a kill loses at most one chunk of work). Does not change the records.
    #[arg(long, default_value_t = 64)]
    pub chunk: usize,
    /// Stop after this many new trials (the run is resumable).
    #[arg(long)]
    pub max_trials: Option<usize>,
    /// Continue an --out directory that holds trial data but no sweep.json, taking the data
    /// as this configuration's (it is still checked against the work list and checksums).
    #[arg(long)]
    pub force: bool,
}

/// The flags that override single fields of the sweep configuration when given.
#[derive(Debug, Clone, Copy, Args)]
pub struct SweepOverrides {
    /// SFR trials per pre-grasp [default: 10, or the --config file's].
    #[arg(long)]
    pub trials: Option<u32>,
    /// Objects in the pile [default: 30, or the --config file's].
    #[arg(long)]
    pub objects: Option<usize>,
    /// Root seed [default: 0, or the --config file's].
    #[arg(long)]
    pub seed: Option<u64>,
}

impl SweepOverrides {
    /// Sets the fields of `c` that were given on the command line.
    pub fn apply(self, c: &mut SweepConfig) {
        if let Some(t) = self.trials {
            c.trials = t;
        }
        if let Some(n) = self.objects {
            c.scene.pile.count = n;
        }
        if let Some(seed) = self.seed {
            c.seed = seed;
        }
    }
}

/// Subcommands of `mogt sweep`.
#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Merge complete shards (`sweep.shard-I-of-N.json` + files) into one sweep.
    Merge {
        /// Directories holding the shards.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Output directory for the merged sweep.
        #[arg(long)]
        out: PathBuf,
    },
}

/// CPU time (user + system) this process has used, seconds, from `/proc/self/stat` (Linux;
/// `None` elsewhere). Reported beside wall time because the machine may be shared.
#[must_use]
pub fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// The config a command line asks for.
///
/// # Errors
/// An unreadable or invalid `--config` file.
pub fn config_of(args: &SweepArgs) -> anyhow::Result<SweepConfig> {
    let mut c = match &args.config {
        Some(p) => crate::output::read_json_config(p, "sweep config")?,
        None => SweepConfig {
            grid: match args.grid {
                GridName::Paper => PreGraspGrid::paper(),
                GridName::Small => PreGraspGrid::small(),
            },
            ..SweepConfig::default()
        },
    };
    args.overrides.apply(&mut c);
    if args.no_traces {
        c.traces = false;
    }
    Ok(c)
}

/// Runs `mogt sweep`.
///
/// # Errors
/// Invalid arguments, I/O errors, or a failed trial.
pub fn run(args: &SweepArgs) -> anyhow::Result<()> {
    if let Some(SweepCommand::Merge { inputs, out }) = &args.command {
        let n = merge_shards(inputs, out)?;
        emitln!(
            "{}",
            serde_json::json!({"merged_trials": n, "out": out.display().to_string()})
        );
        return Ok(());
    }
    let config = config_of(args)?;
    let shard = args
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()?
        .unwrap_or(Shard::WHOLE);
    let runner = WorldRunner::of(&config);
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} trials ({per_sec}, {eta} left)",
        )
        .context("progress template")?,
    );
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let opts = RunOptions {
        chunk: args.chunk,
        max_new_trials: args.max_trials,
        progress: Some(&progress),
        force: args.force,
        ..RunOptions::default()
    };
    let start = Instant::now();
    let cpu0 = cpu_seconds();
    let result = args
        .threads
        .install(|| run_sweep(&args.out, &config, shard, &runner, &opts))?;
    bar.finish_and_clear();
    let secs = start.elapsed().as_secs_f64();
    let cpu = cpu_seconds().zip(cpu0).map(|(a, b)| a - b);
    let summary = result?;
    let threads = args.threads.count();
    let new = summary.done.saturating_sub(summary.resumed);
    emitln!(
        "{}",
        serde_json::json!({
            "out": args.out.display().to_string(),
            "shard": format!("{}/{}", shard.index, shard.count),
            "trials_total": summary.total,
            "trials_done": summary.done,
            "trials_resumed": summary.resumed,
            "complete": summary.is_complete(),
            "seconds": secs,
            "trials_per_second": if secs > 0.0 { new as f64 / secs } else { 0.0 },
            "threads": threads,
            "cpu_seconds": cpu,
            "trials_per_cpu_second": cpu.filter(|c| *c > 0.0).map(|c| new as f64 / c),
        })
    );
    Ok(())
}
