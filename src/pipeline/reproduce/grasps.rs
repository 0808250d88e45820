//! The sweep and select stages of `mogt reproduce`: the library's resumable sweep into
//! `DIR/sweep/`, then the selection (`select_and_write`) into `DIR/select/` (grasps.json,
//! selection.json, model.json, table1.md, plots/).

use super::progress::bar;
use crate::error::Result;
use crate::pipeline::select_and_write;
use mogt_agents::select::SelectConfig;
use mogt_agents::sweep::{RunOptions, Shard, SweepConfig, SweepData, WorldRunner, run_sweep};
use mogt_envs::grasp::GraspTypes;
use std::path::Path;

/// Runs (or resumes) the sweep of `cfg` into `dir`.
///
/// # Errors
/// Sweep failures.
pub fn sweep(cfg: &SweepConfig, dir: &Path, label: &str) -> Result<()> {
    let pb = bar(label, 0, "trials");
    let progress = |done: usize, total: usize| {
        pb.set_length(total as u64);
        pb.set_position(done as u64);
    };
    let opts = RunOptions {
        progress: Some(&progress),
        ..RunOptions::default()
    };
    run_sweep(dir, cfg, Shard::WHOLE, &WorldRunner::of(cfg), &opts)?;
    pb.finish_and_clear();
    Ok(())
}

/// Selects the grasp types from the sweep in `sweep_dir` into `dir/grasps.json` (and the
/// selection's other files beside it), for a target of `n`.
///
/// # Errors
/// Selection or I/O failures.
pub fn select(sweep_dir: &Path, cfg: &SelectConfig, dir: &Path, n: u32) -> Result<GraspTypes> {
    let pb = bar("select", 1, "stage");
    let data = SweepData::load(sweep_dir)?;
    let types = select_and_write(&data, cfg, &dir.join("grasps.json"), n)?;
    pb.finish_and_clear();
    Ok(types)
}

/// The ids of the `k` pre-grasps of a sweep with the highest mean count (ties: lower id
/// first), ascending.
#[must_use]
pub fn top_pregrasps(data: &SweepData, k: usize) -> Vec<u32> {
    let mut sums: std::collections::BTreeMap<u32, (u64, u64)> = Default::default();
    for r in &data.records {
        let e = sums.entry(r.pregrasp_id).or_default();
        e.0 += u64::from(r.held);
        e.1 += 1;
    }
    let mut means: Vec<(u32, f64)> = sums
        .into_iter()
        .map(|(id, (s, n))| (id, s as f64 / n as f64))
        .collect();
    means.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let mut ids: Vec<u32> = means.into_iter().take(k).map(|(id, _)| id).collect();
    ids.sort_unstable();
    ids
}
