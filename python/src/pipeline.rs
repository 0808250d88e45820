//! The select and reproduce stages (`mogt select`, `mogt reproduce`) for Python: the facade
//! crate's pipeline functions the CLI calls, with the GIL released, so `mogt.select`,
//! `mogt.reproduce` and `mogt.ray` write exactly the directories the CLI writes. The reproduce
//! functions take the run's configuration as JSON (what `reproduce_config_json` returns), so a
//! Ray task runs a unit of the very configuration its driver prepared.
use std::path::PathBuf;

use mogt::pipeline::SelectInput;
use mogt::pipeline::reproduce::{
    self, FanOut, ReproduceConfig, Scale, WorkUnit, parse_domains, prepare, run_unit,
};
use pyo3::prelude::*;

use crate::errors::{MogtError, invalid_config, pipeline_err};
use crate::pool::in_pool;

/// JSON text of `v` (encoding these documents cannot fail; the message says what if it did).
fn to_json<T: serde::Serialize>(v: &T, what: &str) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| MogtError::new_err(format!("cannot encode {what}: {e}")))
}

/// Runs `mogt select SWEEP_DIR --out OUT [--config FILE] [--eval-trials T]` on `threads`
/// workers (`None`: all cores). Returns the summary the CLI prints, with `"trials"` (held in
/// the sweep) and `"complete_trials"` (of the complete sweep) added, as JSON.
#[pyfunction]
#[pyo3(signature = (sweep_dir, out, config=None, eval_trials=None, threads=None))]
pub fn select_run(
    py: Python<'_>,
    sweep_dir: PathBuf,
    out: PathBuf,
    config: Option<PathBuf>,
    eval_trials: Option<u32>,
    threads: Option<usize>,
) -> PyResult<String> {
    let run = || -> mogt::Result<serde_json::Value> {
        let input = SelectInput::load(&sweep_dir, config.as_deref(), eval_trials, &out)?;
        let (held, complete) = input.trials();
        let mut summary = input.run(&out)?;
        summary["trials"] = held.into();
        summary["complete_trials"] = complete.into();
        Ok(summary)
    };
    let summary = in_pool(py, threads, run)?.map_err(pipeline_err)?;
    Ok(summary.to_string())
}

/// The `ReproduceConfig` JSON `mogt reproduce --scale S --domain D --seed N [--episodes E]
/// [--config FILE]` runs (`scale`: quick, paper or test; `domain`: sim, real or both).
#[pyfunction]
#[pyo3(signature = (scale="quick", domain="both", seed=0, episodes=None, config=None))]
pub fn reproduce_config_json(
    scale: &str,
    domain: &str,
    seed: u64,
    episodes: Option<u32>,
    config: Option<PathBuf>,
) -> PyResult<String> {
    let scale: Scale = scale.parse().map_err(pipeline_err)?;
    let domains = parse_domains(domain).map_err(pipeline_err)?;
    let cfg = ReproduceConfig::resolve(scale, seed, domains, config.as_deref(), episodes)
        .map_err(pipeline_err)?;
    to_json(&cfg, "the reproduce config")
}

/// Runs `f` on the validated configuration `config_json` with the GIL released, on `threads`
/// workers as the CLI's `--threads` means it (0: all cores): the body of every `reproduce_*`.
fn with_config<T: Send>(
    py: Python<'_>,
    config_json: &str,
    threads: usize,
    f: impl FnOnce(&ReproduceConfig) -> mogt::Result<T> + Send,
) -> PyResult<T> {
    let cfg: ReproduceConfig = serde_json::from_str(config_json)
        .map_err(|e| invalid_config(format!("the reproduce config: {e}")))?;
    cfg.validate().map_err(pipeline_err)?;
    let workers = (threads > 0).then_some(threads);
    in_pool(py, workers, || f(&cfg))?.map_err(pipeline_err)
}

/// Runs (or resumes) `mogt reproduce` of `config_json` into `out_dir` on `threads` workers
/// (0: all cores). Returns `{"out", "stages": [{"name", "status", "seconds"}], "report"}` (the
/// report as written to report.json) as JSON.
#[pyfunction]
#[pyo3(signature = (out_dir, config_json, threads=0))]
pub fn reproduce_run(
    py: Python<'_>,
    out_dir: PathBuf,
    config_json: &str,
    threads: usize,
) -> PyResult<String> {
    let outcome = with_config(py, config_json, threads, |cfg| {
        reproduce::reproduce(cfg, &out_dir)
    })?;
    let stages: Vec<serde_json::Value> = outcome
        .stages
        .iter()
        .map(|(name, status, secs)| {
            serde_json::json!({"name": name, "status": status, "seconds": secs})
        })
        .collect();
    let summary = serde_json::json!({
        "out": out_dir.display().to_string(),
        "stages": stages,
        "report": outcome.report,
    });
    Ok(summary.to_string())
}

/// Runs every stage of `config_json` before `stage` (`transitions` or `evaluate`) into
/// `out_dir`, opens `stage`, and returns its units still to run as a JSON list (empty when the
/// stage is complete).
#[pyfunction]
#[pyo3(signature = (out_dir, config_json, stage, threads=0))]
pub fn reproduce_prepare(
    py: Python<'_>,
    out_dir: PathBuf,
    config_json: &str,
    stage: &str,
    threads: usize,
) -> PyResult<String> {
    let stage: FanOut = stage.parse().map_err(pipeline_err)?;
    let units = with_config(py, config_json, threads, |cfg| {
        prepare(cfg, &out_dir, stage)
    })?;
    to_json(&units, "the units")
}

/// Runs one unit (an element of `reproduce_prepare`'s list, as JSON) of `config_json` in
/// `out_dir` into its file; returns the file's path.
#[pyfunction]
#[pyo3(signature = (out_dir, config_json, unit_json, threads=0))]
pub fn reproduce_unit(
    py: Python<'_>,
    out_dir: PathBuf,
    config_json: &str,
    unit_json: &str,
    threads: usize,
) -> PyResult<String> {
    let unit: WorkUnit =
        serde_json::from_str(unit_json).map_err(|e| invalid_config(format!("the unit: {e}")))?;
    let path = with_config(py, config_json, threads, |cfg| {
        run_unit(cfg, &out_dir, &unit)
    })?;
    Ok(path.display().to_string())
}

/// Adds the select and reproduce functions to the native module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(select_run, m)?)?;
    m.add_function(wrap_pyfunction!(reproduce_config_json, m)?)?;
    m.add_function(wrap_pyfunction!(reproduce_run, m)?)?;
    m.add_function(wrap_pyfunction!(reproduce_prepare, m)?)?;
    m.add_function(wrap_pyfunction!(reproduce_unit, m)?)?;
    Ok(())
}
