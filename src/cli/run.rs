//! `mogt run [--config FILE] [--out DIR]`: the main job. Loads a [`RunConfig`] (default: the
//! embedded `examples/run.json`), solves the model, compares the policies exactly and by Monte
//! Carlo, prints a table and writes `report.json`, `config.json` and a lifts/transfers chart
//! (`policies.svg`, `policies.png`) under the output directory.

use crate::report::plot::{BarChart, Series};
use crate::report::write_atomic;
use anyhow::Context as _;
use mogt_mdp::{
    EvaluateOptions, EvaluationReport, MogtMdp, MogtModelSpec, PolicyChoice, SolutionReport,
    SolveOptions, SolverKind,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The default configuration (`cargo run --release -- run` uses it).
pub const DEFAULT_CONFIG: &str = include_str!("../../examples/run.json");
/// The paper model shipped as `examples/paper.json`.
pub const PAPER_MODEL: &str = include_str!("../../examples/paper.json");

/// Arguments of `mogt run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Run configuration (JSON, unknown fields rejected); default: the embedded examples/run.json.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "runs/default")]
    pub out: PathBuf,
}

/// The whole run configuration; each pipeline stage has its own section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// The MDP stage: model, solver and policy comparison.
    pub mdp: MdpStage,
    /// Optional grasp stage (sweep -> select, docs/selection.md): when present it runs first
    /// and, if its `use_for_mdp` is true, its measured distributions replace `mdp.model.actions`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grasps: Option<super::select::GraspStage>,
}

/// The MDP stage of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MdpStage {
    /// The MOGT model, a MODEL.json document inline (default: examples/paper.json).
    pub model: MogtModelSpec,
    /// Solver for the optimal policy: vi, pi or exact (default exact).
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
            solver: SolverKind::Exact,
            policies: vec!["optimal".into(), "naive".into(), "single".into()],
            episodes: 20_000,
            seed: 0,
        }
    }
}

/// The paper model (examples/paper.json); a one-action stand-in if the embedded file were
/// ever broken (a unit test makes sure it is not).
#[must_use]
pub fn paper_model_spec() -> MogtModelSpec {
    MogtMdp::from_json_str(PAPER_MODEL).map_or_else(
        |_| MogtModelSpec {
            n: 10,
            actions: vec![mogt_mdp::GraspAction::new(
                "BEPG",
                vec![0.06, 0.16, 0.16, 0.42, 0.20],
            )],
            semantics: mogt_mdp::Semantics::Return,
            overshoot_reward: mogt_mdp::OvershootReward::Penalty,
            discount: 0.95,
            goal_reward: 100_000.0,
            overshoot_penalty: -1000.0,
        },
        |m| m.spec().clone(),
    )
}

impl RunConfig {
    /// Parses a configuration (unknown fields are errors).
    pub fn from_json_str(text: &str) -> anyhow::Result<Self> {
        serde_json::from_str(text).context("invalid run configuration")
    }
    /// Reads a configuration file, or the embedded default.
    pub fn load(path: Option<&Path>) -> anyhow::Result<Self> {
        match path {
            None => Self::from_json_str(DEFAULT_CONFIG).context("embedded examples/run.json"),
            Some(p) => crate::output::read_json_config(p, "run config"),
        }
    }
}

/// What `report.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MdpRunReport {
    /// The optimal solution (SOLUTION.json).
    pub solution: SolutionReport,
    /// One evaluation per compared policy.
    pub policies: Vec<EvaluationReport>,
}

/// Runs the MDP stage and returns its report.
pub fn run_mdp(stage: &MdpStage) -> anyhow::Result<MdpRunReport> {
    let model = MogtMdp::new(stage.model.clone()).context("mdp.model")?;
    let sol = mogt_mdp::solve(&model, stage.solver, &SolveOptions::default())?;
    let solution = SolutionReport::new(&model, &sol)?;
    let opts = EvaluateOptions {
        episodes: stage.episodes,
        seed: stage.seed,
        ..EvaluateOptions::default()
    };
    let mut policies = Vec::with_capacity(stage.policies.len());
    for (i, p) in stage.policies.iter().enumerate() {
        let choice: PolicyChoice = p.parse().with_context(|| format!("mdp.policies[{i}]"))?;
        policies.push(
            mogt_mdp::evaluate(&model, &choice, &opts)
                .with_context(|| format!("mdp.policies[{i}] = {p}"))?,
        );
    }
    Ok(MdpRunReport { solution, policies })
}

/// The policy comparison as a text table.
#[must_use]
pub fn table(report: &MdpRunReport) -> String {
    let mut s = format!(
        "{:<10} {:>9} {:>10} {:>8}   {:<24} {:<24}\n",
        "policy", "lifts", "transfers", "success", "MC lifts (95% CI)", "MC transfers (95% CI)"
    );
    for p in &report.policies {
        let (ml, mt) = p
            .monte_carlo
            .as_ref()
            .map_or((String::new(), String::new()), |m| {
                (
                    format!(
                        "{:.3} [{:.3}, {:.3}]",
                        m.lifts.mean, m.lifts.ci_low, m.lifts.ci_high
                    ),
                    format!(
                        "{:.3} [{:.3}, {:.3}]",
                        m.transfers.mean, m.transfers.ci_low, m.transfers.ci_high
                    ),
                )
            });
        s += &format!(
            "{:<10} {:>9.4} {:>10.4} {:>8.4}   {:<24} {:<24}\n",
            p.policy, p.expected_lifts, p.expected_transfers, p.success_probability, ml, mt
        );
    }
    s
}

/// The lifts/transfers chart of a report (exact values, Monte Carlo 95 % intervals as bars).
#[must_use]
pub fn chart(report: &MdpRunReport, n: u32) -> BarChart {
    let ci = |f: fn(&mogt_mdp::MonteCarloStats) -> mogt_mdp::Estimate| -> Option<Vec<(f64, f64)>> {
        report
            .policies
            .iter()
            .map(|p| p.monte_carlo.as_ref().map(|m| (f(m).ci_low, f(m).ci_high)))
            .collect()
    };
    BarChart {
        title: format!("MOGT policies, n = {n}: expected lifts and transfers"),
        y_label: "per episode (exact; whiskers: Monte Carlo 95% CI)".into(),
        categories: report.policies.iter().map(|p| p.policy.clone()).collect(),
        series: vec![
            Series {
                name: "lifts".into(),
                values: report.policies.iter().map(|p| p.expected_lifts).collect(),
                errors: ci(|m| m.lifts),
            },
            Series {
                name: "transfers".into(),
                values: report
                    .policies
                    .iter()
                    .map(|p| p.expected_transfers)
                    .collect(),
                errors: ci(|m| m.transfers),
            },
        ],
    }
}

/// Runs `mogt run`.
pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    let mut config = RunConfig::load(args.config.as_deref())?;
    crate::output::check_run_outputs(&args.out)?;
    let _lock = mogt_mdp::io::DirLock::acquire(&args.out)?;
    if let Some(stage) = config.grasps.clone() {
        let actions = super::select::run_grasp_stage(&stage, &args.out, config.mdp.model.n)?;
        if stage.use_for_mdp {
            config.mdp.model.actions = actions;
        }
    }
    let report = run_mdp(&config.mdp)?;
    crate::cli::emit(format_args!("{}", table(&report)))?;
    let out = &args.out;
    write_atomic(
        &out.join("config.json"),
        serde_json::to_string_pretty(&config)?.as_bytes(),
    )?;
    write_atomic(
        &out.join("report.json"),
        serde_json::to_string_pretty(&report)?.as_bytes(),
    )?;
    chart(&report, config.mdp.model.n).write(&out.join("policies"))?;
    emitln!(
        "wrote {}/{{report.json, config.json, policies.svg, policies.png}}",
        out.display()
    );
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn embedded_config_is_the_default_and_uses_the_paper_model() {
        let c = RunConfig::load(None).unwrap();
        // The embedded default runs the whole pipeline: the grasp stage with its defaults.
        assert_eq!(c.grasps, Some(super::super::select::GraspStage::default()));
        let without_grasps = RunConfig {
            grasps: None,
            ..c.clone()
        };
        assert_eq!(without_grasps, RunConfig::default());
        assert_eq!(
            c.mdp.model,
            MogtMdp::from_json_str(PAPER_MODEL).unwrap().spec().clone()
        );
    }

    #[test]
    fn unknown_config_fields_are_rejected() {
        assert!(RunConfig::from_json_str(r#"{"mdp": {"episode": 3}}"#).is_err());
        assert!(RunConfig::from_json_str(r#"{"mpd": {}}"#).is_err());
    }

    #[test]
    fn run_writes_all_artifacts() {
        let dir = tempfile::tempdir().unwrap();
        let mut cfg = RunConfig::default();
        cfg.mdp.episodes = 200;
        let path = dir.path().join("c.json");
        std::fs::write(&path, serde_json::to_string(&cfg).unwrap()).unwrap();
        let out = dir.path().join("out");
        run(&RunArgs {
            config: Some(path),
            out: out.clone(),
        })
        .unwrap();
        for f in ["report.json", "config.json", "policies.svg", "policies.png"] {
            assert!(out.join(f).metadata().unwrap().len() > 100, "{f}");
        }
        let rep: MdpRunReport =
            serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap())
                .unwrap();
        assert_eq!(rep.policies.len(), 3);
        // The optimal policy needs no more lifts... in expectation it maximises value, and on the
        // paper model that also means fewest expected lifts among the three.
        let lifts: Vec<f64> = rep.policies.iter().map(|p| p.expected_lifts).collect();
        assert!(lifts[0] <= lifts[1] && lifts[1] < lifts[2], "{lifts:?}");
    }
}
