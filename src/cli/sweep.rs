//! `mogt sweep`: SFR trials from every pre-grasp of a grid (paper section III-B), and
//! `mogt sweep merge` to join shards run on several machines.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use clap::{Args, Subcommand, ValueEnum};
use mogt_agents::sweep::{RunOptions, Shard, SweepConfig, WorldRunner, merge_shards, run_sweep};
use mogt_envs::grasp::PreGraspGrid;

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
    /// SFR trials per pre-grasp.
    #[arg(long, default_value_t = 10)]
    pub trials: u32,
    /// Objects in the pile.
    #[arg(long, default_value_t = 30)]
    pub objects: usize,
    /// Root seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Run only shard I of N (`I/N`); merge the shards with `mogt sweep merge`.
    #[arg(long)]
    pub shard: Option<String>,
    /// Output directory (resumed if it holds the same sweep).
    #[arg(long, default_value = "sweep")]
    pub out: PathBuf,
    /// A JSON `SweepConfig` (grid, sfr, scene, ...) used instead of the defaults; the flags
    /// above still override trials, objects and seed when given explicitly.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Worker threads (default: all cores). Does not change the records.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Do not write per-step sensor traces.
    #[arg(long)]
    pub no_traces: bool,
    /// Stop after this many new trials (the run is resumable).
    #[arg(long)]
    pub max_trials: Option<usize>,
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

/// The config a command line asks for.
///
/// # Errors
/// An unreadable or invalid `--config` file.
pub fn config_of(args: &SweepArgs) -> anyhow::Result<SweepConfig> {
    let mut c = match &args.config {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            serde_json::from_str(&text).with_context(|| format!("parsing {}", p.display()))?
        }
        None => SweepConfig {
            grid: match args.grid {
                GridName::Paper => PreGraspGrid::paper(),
                GridName::Small => PreGraspGrid::small(),
            },
            ..SweepConfig::default()
        },
    };
    if args.config.is_none() || args.trials != 10 {
        c.trials = args.trials;
    }
    if args.config.is_none() || args.objects != 30 {
        c.scene.pile.count = args.objects;
    }
    if args.config.is_none() || args.seed != 0 {
        c.seed = args.seed;
    }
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
        println!(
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
        max_new_trials: args.max_trials,
        progress: Some(&progress),
        ..RunOptions::default()
    };
    let start = Instant::now();
    let result = match args.threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .context("thread pool")?
            .install(|| run_sweep(&args.out, &config, shard, &runner, &opts)),
        None => run_sweep(&args.out, &config, shard, &runner, &opts),
    };
    bar.finish_and_clear();
    let secs = start.elapsed().as_secs_f64();
    let summary = result?;
    let new = summary.done.saturating_sub(summary.resumed);
    println!(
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
            "threads": rayon::current_num_threads(),
        })
    );
    Ok(())
}
