//! `mogt select SWEEP_DIR --out grasps.json`: CPPG (1, 2, 3), BEPG, MCPG and their end-grasps
//! from a sweep (paper section III-B), with the MDP model of the measured outcomes, the paper's
//! Table I in simulation, and the pictures.

mod plots;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::Args;
use mogt_agents::select::{SelectConfig, SelectionReport, agp_maps, model_json, select};
use mogt_agents::sweep::{SweepData, WorldRunner};
use mogt_envs::grasp::{GraspOutcome, GraspTypes};

use crate::report::write_atomic;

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
    /// Worker threads (default: all cores). Does not change the results.
    #[arg(long)]
    pub threads: Option<usize>,
}

/// The optional `grasps` stage of `mogt run`: a sweep, the selection, and (when
/// `use_for_mdp`) the measured outcome distributions as the MDP's actions.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraspStage {
    /// The sweep. Default: the small grid (480 pre-grasps) with 2 trials each.
    pub sweep: mogt_agents::sweep::SweepConfig,
    /// The selection. Default: `SelectConfig` with 20 evaluation trials per pre-grasp.
    pub select: SelectConfig,
    /// Replace the MDP model's actions by the measured BEPG and CPPG distributions. Default true.
    pub use_for_mdp: bool,
}

impl Default for GraspStage {
    fn default() -> Self {
        Self {
            sweep: mogt_agents::sweep::SweepConfig {
                grid: mogt_envs::grasp::PreGraspGrid::small(),
                trials: 2,
                ..mogt_agents::sweep::SweepConfig::default()
            },
            select: SelectConfig {
                eval_trials: 20,
                ..SelectConfig::default()
            },
            use_for_mdp: true,
        }
    }
}

/// Runs the grasp stage into `out/sweep` (resumable) and `out/grasps/`; returns the measured
/// MDP actions (BEPG, CPPG1..) for a target of `n`.
///
/// # Errors
/// Sweep, selection or I/O failures.
pub fn run_grasp_stage(
    stage: &GraspStage,
    out: &Path,
    n: u32,
) -> anyhow::Result<Vec<mogt_mdp::GraspAction>> {
    let sweep_dir = out.join("sweep");
    // Validated before the sweep runs, so a bad selection config costs no trials.
    stage.sweep.validate()?;
    stage
        .select
        .validate_for_pile(stage.sweep.scene.pile.count)?;
    crate::output::check_select_outputs(&out.join("grasps").join("grasps.json"))?;
    let runner = WorldRunner::of(&stage.sweep);
    let bar = indicatif::ProgressBar::new(0);
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let opts = mogt_agents::sweep::RunOptions {
        progress: Some(&progress),
        ..Default::default()
    };
    let shard = mogt_agents::sweep::Shard::WHOLE;
    mogt_agents::sweep::run_sweep(&sweep_dir, &stage.sweep, shard, &runner, &opts)?;
    bar.finish_and_clear();
    let data = SweepData::load(&sweep_dir)?;
    let (types, report) = select(&data, &runner, &stage.select)?;
    write_outputs(
        &out.join("grasps").join("grasps.json"),
        &types,
        &report,
        &data,
        n,
    )?;
    let model = model_json(&types, n);
    let mdp = mogt_mdp::MogtMdp::from_json_str(&model.to_string()).context("measured model")?;
    Ok(mdp.spec().actions.clone())
}

/// Table I (BEPG vs MCPG) as Markdown.
#[must_use]
pub fn table1(bepg: &GraspOutcome, mcpg: &GraspOutcome) -> String {
    let mut s = String::from("| Number of spheres | BEPG | MCPG |\n|---|---|---|\n");
    let len = bepg.probs.len().max(mcpg.probs.len());
    let pct = |o: &GraspOutcome, i: usize| 100.0 * o.probs.get(i).copied().unwrap_or(0.0);
    for i in 0..len {
        let _ = writeln!(s, "| {i} | {:.0}% | {:.0}% |", pct(bepg, i), pct(mcpg, i));
    }
    let _ = writeln!(s, "| mean | {:.2} | {:.2} |", bepg.mean, mcpg.mean);
    let _ = writeln!(s, "| trials | {} | {} |", bepg.trials, mcpg.trials);
    s
}

fn write_outputs(
    out: &Path,
    types: &GraspTypes,
    report: &SelectionReport,
    data: &SweepData,
    n: u32,
) -> anyhow::Result<()> {
    let dir = out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    write_atomic(
        out,
        (serde_json::to_string_pretty(types)? + "\n").as_bytes(),
    )?;
    write_atomic(
        &dir.join("selection.json"),
        serde_json::to_string_pretty(report)?.as_bytes(),
    )?;
    write_atomic(
        &dir.join("model.json"),
        serde_json::to_string_pretty(&model_json(types, n))?.as_bytes(),
    )?;
    let get = |name: &str| {
        types
            .get(name)
            .map(|g| g.sfr_outcome.clone())
            .unwrap_or_default()
    };
    let (b, m) = (get("bepg"), get("mcpg"));
    write_atomic(&dir.join("table1.md"), table1(&b, &m).as_bytes())?;
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).with_context(|| format!("creating {}", plots.display()))?;
    let maps = agp_maps(data)?;
    let vmax = maps
        .iter()
        .flat_map(|m| m.values.iter().flatten())
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    for m in &maps {
        plots::write_png(
            &plots.join(format!("agp_spread_{:03.0}.png", m.spread_deg)),
            &plots::heat_map(m, vmax),
        )?;
    }
    for c in report.cppg.iter().chain(std::iter::once(&report.bepg)) {
        let title = format!("{} PRE-GRASP CLUSTERS", c.name.to_uppercase());
        plots::write_png(
            &plots.join(format!("elbow_{}.png", c.name)),
            &plots::elbow_chart(&title, &c.curves),
        )?;
    }
    for e in &report.end_grasps {
        let title = format!("{} END-GRASP CLUSTERS", e.name.to_uppercase());
        plots::write_png(
            &plots.join(format!("elbow_end_{}.png", e.name)),
            &plots::elbow_chart(&title, &e.curves),
        )?;
    }
    let mut series = vec![crate::report::plot::Series {
        name: "mean AGP".into(),
        values: report.spread_mean_agp.clone(),
        errors: None,
    }];
    for c in &report.cppg {
        series.push(crate::report::plot::Series {
            name: format!("mean {}", c.criterion.to_uppercase()),
            values: c.spread_means.clone(),
            errors: None,
        });
    }
    crate::report::plot::BarChart {
        title: "PER-SPREAD MEANS OVER THE SWEEP".into(),
        y_label: "mean over the spread's pre-grasps".into(),
        categories: report
            .spreads_deg
            .iter()
            .map(|s| format!("{s:.0} deg"))
            .collect(),
        series,
    }
    .write(&plots.join("spreads"))?;
    let all: Vec<(String, &GraspOutcome)> = types
        .grasps
        .iter()
        .map(|g| (g.name.to_uppercase(), &g.sfr_outcome))
        .collect();
    plots::outcome_chart("SFR OUTCOMES (LEGEND: MEAN HELD)", &all)
        .write(&plots.join("outcomes"))?;
    let t1 = [("BEPG".to_string(), &b), ("MCPG".to_string(), &m)];
    plots::outcome_chart("TABLE I IN SIMULATION (LEGEND: MEAN HELD)", &t1)
        .write(&plots.join("table1"))?;
    Ok(())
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
    let runner = WorldRunner::of(&data.manifest.config);
    let go = || select(&data, &runner, &cfg);
    let (types, report) = match args.threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .context("thread pool")?
            .install(go)?,
        None => go()?,
    };
    write_outputs(&args.out, &types, &report, &data, cfg.model_n)?;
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
