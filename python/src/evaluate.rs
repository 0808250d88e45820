//! `mogt.mdp.evaluate`: exact statistics (and optionally a Monte Carlo cross-check) of a policy
//! on a MOGT model, the `mogt evaluate` report.
use mogt_mdp::report::{EvaluateOptions, EvaluationReport, evaluate_json};
use mogt_mdp::{MogtMdp, PolicyChoice, TablePolicy, policy_stats, policy_values, simulate};
use pyo3::prelude::*;

use crate::errors::{MogtError, mdp_err};

/// Evaluates `policy_json` (a JSON string naming `optimal` / `naive` / `single` or a policy
/// file path, or a `{"policy": [action names]}` table) on MODEL.json text; returns the report
/// of `mogt evaluate` as JSON text. The GIL is released while evaluating.
#[pyfunction]
#[pyo3(signature = (model_json, policy_json, episodes=0, seed=0, max_steps=100_000))]
pub fn mdp_evaluate(
    py: Python<'_>,
    model_json: &str,
    policy_json: &str,
    episodes: u64,
    seed: u64,
    max_steps: u64,
) -> PyResult<String> {
    let opts = EvaluateOptions {
        episodes,
        seed,
        max_steps,
    };
    let report = py
        .detach(|| -> mogt_mdp::Result<EvaluationReport> {
            match serde_json::from_str::<String>(policy_json) {
                Ok(name) => evaluate_json(model_json, &name.parse::<PolicyChoice>()?, &opts),
                Err(_) => evaluate_table(model_json, policy_json, &opts),
            }
        })
        .map_err(mdp_err)?;
    serde_json::to_string(&report)
        .map_err(|e| MogtError::new_err(format!("cannot encode the evaluation: {e}")))
}

/// [`mogt_mdp::report::evaluate`] for a policy table given as policy-file text.
fn evaluate_table(
    model_json: &str,
    table_json: &str,
    opts: &EvaluateOptions,
) -> mogt_mdp::Result<EvaluationReport> {
    let model = MogtMdp::from_json_str(model_json)?;
    let policy = TablePolicy::from_json_str(table_json, "table", model.actions())?;
    let table = mogt_mdp::policy::tabulate(&model, &policy)?;
    let stats = policy_stats(&model, &table)?;
    let values = policy_values(&model, &table)?;
    let monte_carlo = if opts.episodes == 0 {
        None
    } else {
        Some(simulate(
            &model,
            &table,
            opts.episodes,
            opts.seed,
            opts.max_steps,
        )?)
    };
    let n = model.n() as usize;
    Ok(EvaluationReport {
        policy: "table".to_string(),
        actions: table[..n]
            .iter()
            .map(|&a| model.action_name_or_err(a))
            .collect::<mogt_mdp::Result<_>>()?,
        expected_lifts: stats.expected_lifts[0],
        expected_transfers: stats.expected_transfers[0],
        success_probability: stats.success_probability[0],
        value: values[0],
        monte_carlo,
    })
}
