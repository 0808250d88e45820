//! The sweep stage (`mogt sweep`, `mogt sweep --shard I/N`, `mogt sweep merge`) for Python:
//! the same `mogt-agents` functions the CLI calls, with the GIL released, so `mogt.sweep` and
//! `mogt.ray` write exactly the directories the CLI writes.
use std::path::PathBuf;

use mogt_agents::sweep::{RunOptions, Shard, SweepConfig, WorldRunner, merge_shards, run_sweep};
use mogt_envs::grasp::PreGraspGrid;
use pyo3::prelude::*;

use crate::errors::{MogtError, agents_err, invalid_config};
use crate::pool::in_pool;

/// The `SweepConfig` JSON `mogt sweep --grid G --trials T --objects K --seed S` runs
/// (`grid`: `paper` or `small`; `None` keeps the default of that field).
#[pyfunction]
#[pyo3(signature = (grid="paper", trials=None, objects=None, seed=None, traces=true))]
pub fn sweep_config_json(
    grid: &str,
    trials: Option<u32>,
    objects: Option<usize>,
    seed: Option<u64>,
    traces: bool,
) -> PyResult<String> {
    let grid = match grid {
        "paper" => PreGraspGrid::paper(),
        "small" => PreGraspGrid::small(),
        other => {
            return Err(invalid_config(format!(
                "grid: expected \"paper\" or \"small\", got {other:?}"
            )));
        }
    };
    let mut c = SweepConfig {
        grid,
        ..SweepConfig::default()
    };
    if let Some(t) = trials {
        c.trials = t;
    }
    if let Some(n) = objects {
        c.scene.pile.count = n;
    }
    if let Some(s) = seed {
        c.seed = s;
    }
    c.traces = traces;
    serde_json::to_string(&c)
        .map_err(|e| MogtError::new_err(format!("cannot encode the sweep config: {e}")))
}

/// Runs shard `shard_index` of `shard_count` of the sweep `config_json` into `out_dir`
/// (resumed if it holds the same sweep) on `threads` worker threads (`None`: all cores; the
/// records do not depend on it). Returns `{"total", "resumed", "done", "complete"}` as JSON.
#[pyfunction]
#[pyo3(signature = (out_dir, config_json, shard_index=0, shard_count=1, threads=None))]
pub fn sweep_run(
    py: Python<'_>,
    out_dir: PathBuf,
    config_json: &str,
    shard_index: u32,
    shard_count: u32,
    threads: Option<usize>,
) -> PyResult<String> {
    let config: SweepConfig = serde_json::from_str(config_json)
        .map_err(|e| invalid_config(format!("the sweep config: {e}")))?;
    let shard = Shard::parse(&format!("{shard_index}/{shard_count}")).map_err(agents_err)?;
    let runner = WorldRunner::of(&config);
    let opts = RunOptions::default();
    let summary = in_pool(py, threads, || {
        run_sweep(&out_dir, &config, shard, &runner, &opts)
    })?
    .map_err(agents_err)?;
    Ok(serde_json::json!({
        "total": summary.total,
        "resumed": summary.resumed,
        "done": summary.done,
        "complete": summary.is_complete(),
    })
    .to_string())
}

/// Merges the complete shards found in `inputs` into the sweep directory `out_dir` (what
/// `mogt sweep merge` writes); returns the number of trials merged.
#[pyfunction]
pub fn sweep_merge(py: Python<'_>, inputs: Vec<PathBuf>, out_dir: PathBuf) -> PyResult<usize> {
    py.detach(|| merge_shards(&inputs, &out_dir))
        .map_err(agents_err)
}

/// Adds the sweep functions to the native module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(sweep_config_json, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_merge, m)?)?;
    Ok(())
}
