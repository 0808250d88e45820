//! The grasp stages (paper section III-B, docs/selection.md): a sweep, then the selection of
//! CPPG (1, 2, 3), BEPG, MCPG and their end-grasps, with the MDP model of the measured
//! outcomes, the paper's Table I in simulation and the charts.

use super::config::GraspStage;
use super::select_plots;
use crate::error::{Error, Result};
use crate::report::write_atomic;
use mogt_agents::select::{SelectConfig, SelectionReport, model_json, select};
use mogt_agents::sweep::{RunOptions, Shard, SweepData, WorldRunner, run_sweep};
use mogt_envs::grasp::{GraspOutcome, GraspTypes};
use std::fmt::Write as _;
use std::path::Path;

/// Called with (trials done, trials in all) while the sweep runs.
pub type Progress<'a> = &'a (dyn Fn(usize, usize) + Sync);

/// Runs the grasp stage into `out/sweep` (resumable) and `out/grasps/`; returns the measured
/// MDP actions (BEPG, CPPG1, ...) for a target of `n`.
///
/// # Errors
/// Sweep, selection or I/O failures.
pub fn run_grasp_stage(
    stage: &GraspStage,
    out: &Path,
    n: u32,
    progress: Option<Progress<'_>>,
) -> Result<Vec<mogt_mdp::GraspAction>> {
    let sweep_dir = out.join("sweep");
    // Validated before the sweep runs, so a bad selection config or output costs no trials.
    stage.sweep.validate()?;
    stage
        .select
        .validate_for_pile(stage.sweep.scene.pile.count)?;
    crate::output::check_select_outputs(&out.join("grasps").join("grasps.json"))?;
    let runner = WorldRunner::of(&stage.sweep);
    let opts = RunOptions {
        progress,
        ..RunOptions::default()
    };
    run_sweep(&sweep_dir, &stage.sweep, Shard::WHOLE, &runner, &opts)?;
    let data = SweepData::load(&sweep_dir)?;
    let grasps = out.join("grasps").join("grasps.json");
    let types = select_and_write(&data, &stage.select, &grasps, n)?;
    let model = model_json(&types, n).to_string();
    let mdp = mogt_mdp::MogtMdp::from_json_str(&model).map_err(|e| Error::Invalid {
        field: "grasps (measured model)".into(),
        reason: e.to_string(),
    })?;
    Ok(mdp.spec().actions.clone())
}

/// Selects the grasp types of a loaded sweep (on the current rayon pool) and writes `out`
/// (grasps.json) with selection.json, model.json (target `n`), table1.md and plots/ beside
/// it; returns the grasp types.
///
/// # Errors
/// Failed trials, a malformed sweep, drawing or I/O errors.
pub fn select_and_write(
    data: &SweepData,
    cfg: &SelectConfig,
    out: &Path,
    n: u32,
) -> Result<GraspTypes> {
    let runner = WorldRunner::of(&data.manifest.config);
    let (types, report) = select(data, &runner, cfg)?;
    write_outputs(out, &types, &report, data, n)?;
    Ok(types)
}

/// A sweep loaded for `mogt select`, with the selection configuration it runs.
#[derive(Debug)]
pub struct SelectInput {
    /// The sweep.
    pub data: SweepData,
    /// The selection configuration, validated for the sweep's pile.
    pub cfg: SelectConfig,
}

impl SelectInput {
    /// Loads the sweep `sweep_dir` and the selection configuration (`config`: a JSON
    /// `SelectConfig` file, else the defaults; `eval_trials` overrides its field), and checks
    /// every output of `out` (grasps.json, its siblings, plots/) before any trial runs.
    ///
    /// # Errors
    /// An unreadable sweep or config, an invalid config, an unwritable output.
    pub fn load(
        sweep_dir: &Path,
        config: Option<&Path>,
        eval_trials: Option<u32>,
        out: &Path,
    ) -> Result<Self> {
        let data = SweepData::load(sweep_dir)?;
        let mut cfg: SelectConfig = match config {
            Some(p) => crate::output::read_json_config(p, "select config")?,
            None => SelectConfig::default(),
        };
        if let Some(t) = eval_trials {
            cfg.eval_trials = t;
        }
        cfg.validate_for_pile(data.manifest.config.scene.pile.count)?;
        crate::output::check_select_outputs(out)?;
        Ok(Self { data, cfg })
    }

    /// The trials the sweep holds and those of the complete sweep (selection uses what is
    /// there).
    #[must_use]
    pub fn trials(&self) -> (usize, usize) {
        let d = &self.data;
        (
            d.records.len(),
            d.set.len() * d.manifest.config.trials as usize,
        )
    }

    /// Runs the selection (on the current rayon pool) into `out` as [`select_and_write`] with
    /// the configuration's `model_n`; returns the summary `mogt select` prints.
    ///
    /// # Errors
    /// As [`select_and_write`].
    pub fn run(&self, out: &Path) -> Result<serde_json::Value> {
        let types = select_and_write(&self.data, &self.cfg, out, self.cfg.model_n)?;
        let grasps: Vec<serde_json::Value> = types
            .grasps
            .iter()
            .map(|g| {
                let p = &g.pre_grasp;
                serde_json::json!({
                    "name": g.name,
                    "pre_grasp_deg": [p.spread_deg, p.f12_deg, p.f3_deg],
                    "mean_held": g.sfr_outcome.mean,
                    "probs": g.sfr_outcome.probs,
                    "trials": g.sfr_outcome.trials,
                })
            })
            .collect();
        Ok(serde_json::json!({"out": out.display().to_string(), "grasps": grasps}))
    }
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
) -> Result<()> {
    let dir = out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
    types.save(out)?;
    write_atomic(
        &dir.join("selection.json"),
        pretty("selection.json", report)?.as_bytes(),
    )?;
    let model = model_json(types, n);
    write_atomic(
        &dir.join("model.json"),
        pretty("model.json", &model)?.as_bytes(),
    )?;
    let get = |name: &str| {
        types
            .get(name)
            .map(|g| g.sfr_outcome.clone())
            .unwrap_or_default()
    };
    write_atomic(
        &dir.join("table1.md"),
        table1(&get("bepg"), &get("mcpg")).as_bytes(),
    )?;
    select_plots::write_all(&dir.join("plots"), types, report, data)
}

/// Pretty JSON of a document, named `what` in errors.
pub(crate) fn pretty<T: serde::Serialize>(what: &str, v: &T) -> Result<String> {
    serde_json::to_string_pretty(v).map_err(|source| Error::Encode {
        what: what.into(),
        source,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn table1_lists_every_count_with_the_means() {
        let b = GraspOutcome::from_counts(vec![1, 1, 2]);
        let m = GraspOutcome::from_counts(vec![0, 4]);
        let t = table1(&b, &m);
        assert!(t.contains("| 0 | 25% | 0% |"), "{t}");
        assert!(t.contains("| 2 | 50% | 0% |"), "{t}");
        assert!(t.contains("| mean | 1.25 | 1.00 |"), "{t}");
        assert!(t.contains("| trials | 4 | 4 |"), "{t}");
    }
}
