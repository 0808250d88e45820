//! The run configuration (`mogt run --config`): one section per pipeline stage, each field's
//! default stated on it. A section given in part keeps the section's documented defaults for
//! the fields it leaves out (docs/architecture.md, "Configuration").

use crate::error::{Error, Result};
use mogt_agents::select::SelectConfig;
use mogt_agents::sweep::SweepConfig;
use mogt_mdp::{DEFAULT_SOLVER, MogtMdp, MogtModelSpec, SolverKind};
use serde::de::{DeserializeOwned, Error as _};
use serde::{Deserialize, Deserializer, Serialize};
use std::path::Path;

/// The default configuration (`cargo run --release -- run` uses it).
pub const DEFAULT_CONFIG: &str = include_str!("../../examples/run.json");
/// The paper model shipped as `examples/paper.json`.
pub const PAPER_MODEL: &str = include_str!("../../examples/paper.json");

/// The whole run configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// The MDP stage: model, solver and policy comparison.
    pub mdp: MdpStage,
    /// Optional grasp stage (sweep -> select, docs/selection.md): when present it runs first
    /// and, if its `use_for_mdp` is true, its measured distributions replace `mdp.model.actions`.
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "over_defaults"
    )]
    pub grasps: Option<GraspStage>,
}

/// The MDP stage of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MdpStage {
    /// The MOGT model, a MODEL.json document inline (default: examples/paper.json).
    pub model: MogtModelSpec,
    /// Solver for the optimal policy: vi, pi or exact (default [`DEFAULT_SOLVER`], exact).
    pub solver: SolverKind,
    /// Policies compared: optimal, naive, single or policy-file paths (default all three).
    pub policies: Vec<String>,
    /// Monte Carlo episodes per policy (default 20000).
    pub episodes: u64,
    /// Root seed of the Monte Carlo streams (default 0).
    pub seed: u64,
}

impl Default for MdpStage {
    fn default() -> Self {
        Self {
            model: paper_model_spec(),
            solver: DEFAULT_SOLVER,
            policies: vec!["optimal".into(), "naive".into(), "single".into()],
            episodes: 20_000,
            seed: 0,
        }
    }
}

/// The grasp stage of a run: a sweep, the selection, and (when `use_for_mdp`) the measured
/// outcome distributions as the MDP's actions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraspStage {
    /// The sweep. Default: the small grid (480 pre-grasps) with 2 trials each, other fields
    /// as `SweepConfig`'s.
    pub sweep: SweepConfig,
    /// The selection. Default: 20 evaluation trials per pre-grasp, other fields as
    /// `SelectConfig`'s.
    pub select: SelectConfig,
    /// Replace the MDP model's actions by the measured BEPG and CPPG distributions. Default true.
    pub use_for_mdp: bool,
}

impl Default for GraspStage {
    fn default() -> Self {
        Self {
            sweep: SweepConfig {
                grid: mogt_envs::grasp::PreGraspGrid::small(),
                trials: 2,
                ..SweepConfig::default()
            },
            select: SelectConfig {
                eval_trials: 20,
                ..SelectConfig::default()
            },
            use_for_mdp: true,
        }
    }
}

/// The paper model (examples/paper.json).
///
/// # Panics
/// Never: the embedded file is valid (a unit test parses it).
#[must_use]
#[allow(clippy::expect_used)]
pub fn paper_model_spec() -> MogtModelSpec {
    MogtMdp::from_json_str(PAPER_MODEL)
        .expect("examples/paper.json is a valid model")
        .spec()
        .clone()
}

impl RunConfig {
    /// Parses a configuration (unknown fields are errors).
    ///
    /// # Errors
    /// [`Error::Parse`] naming the field path (`grasps.sweep.trials`).
    pub fn from_json_str(text: &str) -> Result<Self> {
        mogt_mdp::json::from_json(text, "run configuration").map_err(|source| Error::Parse {
            path: "run configuration".into(),
            source,
        })
    }

    /// Reads a configuration file, or the embedded default.
    ///
    /// # Errors
    /// An unreadable file or an invalid configuration.
    pub fn load(path: Option<&Path>) -> Result<Self> {
        match path {
            None => Self::from_json_str(DEFAULT_CONFIG),
            Some(p) => crate::output::read_json_config(p, "run config"),
        }
    }
}

/// Deserialises an optional section as its JSON laid over `T::default()`, so fields the
/// section leaves out keep the section's defaults rather than those of their own types.
fn over_defaults<'de, D, T>(d: D) -> std::result::Result<Option<T>, D::Error>
where
    D: Deserializer<'de>,
    T: Default + Serialize + DeserializeOwned,
{
    let Some(patch) = Option::<serde_json::Value>::deserialize(d)? else {
        return Ok(None);
    };
    let mut base = serde_json::to_value(T::default()).map_err(D::Error::custom)?;
    overlay(&mut base, patch);
    serde_json::from_value(base)
        .map(Some)
        .map_err(D::Error::custom)
}

/// Writes `patch` over `base`: objects merge key by key (recursively), anything else replaces.
pub(crate) fn overlay(base: &mut serde_json::Value, patch: serde_json::Value) {
    match (base, patch) {
        (serde_json::Value::Object(b), serde_json::Value::Object(p)) => {
            for (k, v) in p {
                match b.get_mut(&k) {
                    Some(slot) => overlay(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use mogt_envs::grasp::PreGraspGrid;

    #[test]
    fn embedded_config_is_the_default_and_uses_the_paper_model() {
        let c = RunConfig::load(None).unwrap();
        // The embedded default runs the whole pipeline: the grasp stage with its defaults.
        assert_eq!(c.grasps, Some(GraspStage::default()));
        let without_grasps = RunConfig {
            grasps: None,
            ..c.clone()
        };
        assert_eq!(without_grasps, RunConfig::default());
        assert_eq!(
            c.mdp.model,
            MogtMdp::from_json_str(PAPER_MODEL).unwrap().spec().clone()
        );
        assert_eq!(c.mdp.solver, DEFAULT_SOLVER);
    }

    #[test]
    fn unknown_config_fields_are_rejected() {
        assert!(RunConfig::from_json_str(r#"{"mdp": {"episode": 3}}"#).is_err());
        assert!(RunConfig::from_json_str(r#"{"mpd": {}}"#).is_err());
        let e = RunConfig::from_json_str(r#"{"grasps": {"sweep": {"trialz": 3}}}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("trialz"), "{e}");
    }

    #[test]
    fn a_partial_sweep_section_keeps_the_stage_defaults() {
        let c = RunConfig::from_json_str(r#"{"grasps": {"sweep": {"trials": 3}}}"#).unwrap();
        let g = c.grasps.unwrap();
        assert_eq!(g.sweep.trials, 3);
        // The stage's small grid, not the paper's 9,000 pre-grasps (SweepConfig's own default).
        assert_eq!(g.sweep.grid, PreGraspGrid::small());
        assert_ne!(g.sweep.grid, PreGraspGrid::paper());
        assert_eq!(g.select, GraspStage::default().select);
    }

    #[test]
    fn a_partial_select_section_keeps_the_stage_defaults() {
        let c = RunConfig::from_json_str(r#"{"grasps": {"select": {"k_max": 4}}}"#).unwrap();
        let g = c.grasps.unwrap();
        assert_eq!(g.select.k_max, 4);
        assert_eq!(g.select.eval_trials, 20, "not SelectConfig's 100");
        assert_eq!(g.sweep, GraspStage::default().sweep);
        // Explicit values still win, and a null section means no grasp stage.
        let c = RunConfig::from_json_str(
            r#"{"grasps": {"select": {"eval_trials": 7}, "use_for_mdp": false}}"#,
        )
        .unwrap();
        let g = c.grasps.unwrap();
        assert_eq!((g.select.eval_trials, g.use_for_mdp), (7, false));
        assert_eq!(
            RunConfig::from_json_str(r#"{"grasps": null}"#)
                .unwrap()
                .grasps,
            None
        );
    }

    #[test]
    fn overlay_merges_objects_and_replaces_the_rest() {
        let mut base = serde_json::json!({"a": {"b": 1, "c": [1, 2]}, "d": 4});
        overlay(
            &mut base,
            serde_json::json!({"a": {"c": [3]}, "e": true, "d": {"x": 1}}),
        );
        assert_eq!(
            base,
            serde_json::json!({"a": {"b": 1, "c": [3]}, "d": {"x": 1}, "e": true})
        );
    }

    #[test]
    fn a_written_config_reads_back_equal() {
        let c = RunConfig::load(None).unwrap();
        let text = serde_json::to_string_pretty(&c).unwrap();
        assert_eq!(RunConfig::from_json_str(&text).unwrap(), c);
    }
}
