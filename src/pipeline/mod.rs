//! The paper pipeline as library stages (docs/architecture.md): the run configuration, the
//! grasp stages (sweep -> select) and the MDP stage (solve -> compare policies), and [`run`],
//! which chains them and writes a run's artifacts. The CLI, the Python package and scripts call
//! these; none of them holds pipeline logic of its own.

mod config;
mod grasp_stage;
mod mdp_stage;
pub mod reproduce;
pub mod select_plots;
pub mod train_plots;
pub mod train_progress;

pub use config::{DEFAULT_CONFIG, GraspStage, MdpStage, PAPER_MODEL, RunConfig, paper_model_spec};
pub use grasp_stage::{Progress, SelectInput, run_grasp_stage, select_and_write, table1};
pub use mdp_stage::{MdpRunReport, chart, run_mdp, table};

use crate::chart::Chart as _;
use crate::error::Result;
use crate::report::write_atomic;
use std::path::Path;

/// The files [`run`] writes under its output directory.
pub const RUN_ARTIFACTS: [&str; 4] = ["report.json", "config.json", "policies.svg", "policies.png"];

/// Runs the whole pipeline of `config` into `out`: the grasp stage when configured (its
/// measured actions replace the model's when `use_for_mdp`), then the MDP stage; writes
/// [`RUN_ARTIFACTS`] and returns the configuration as run and the report.
///
/// # Errors
/// Any stage's failure, or I/O errors.
pub fn run(
    mut config: RunConfig,
    out: &Path,
    progress: Option<Progress<'_>>,
) -> Result<(RunConfig, MdpRunReport)> {
    // Every output is checked before any stage runs, and one process owns `out` for the whole
    // run (docs/reliability.md).
    crate::output::check_run_outputs(out)?;
    let _lock = mogt_mdp::io::DirLock::acquire(out)?;
    if let Some(stage) = config.grasps.clone() {
        let actions = run_grasp_stage(&stage, out, config.mdp.model.n, progress)?;
        if stage.use_for_mdp {
            config.mdp.model.actions = actions;
        }
    }
    let report = run_mdp(&config.mdp)?;
    let config_json = grasp_stage::pretty("config.json", &config)?;
    write_atomic(&out.join("config.json"), config_json.as_bytes())?;
    let report_json = grasp_stage::pretty("report.json", &report)?;
    write_atomic(&out.join("report.json"), report_json.as_bytes())?;
    chart(&report, config.mdp.model.n).write(&out.join("policies"))?;
    Ok((config, report))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn run_writes_all_artifacts_and_the_config_it_used() {
        let dir = tempfile::tempdir().unwrap();
        let mut cfg = RunConfig::default();
        cfg.mdp.episodes = 200;
        let out = dir.path().join("out");
        let (used, report) = run(cfg.clone(), &out, None).unwrap();
        assert_eq!(used, cfg);
        for f in RUN_ARTIFACTS {
            assert!(out.join(f).metadata().unwrap().len() > 100, "{f}");
        }
        let text = std::fs::read_to_string(out.join("report.json")).unwrap();
        let back: MdpRunReport = serde_json::from_str(&text).unwrap();
        assert_eq!(back, report);
        let text = std::fs::read_to_string(out.join("config.json")).unwrap();
        assert_eq!(RunConfig::from_json_str(&text).unwrap(), cfg);
    }
}
