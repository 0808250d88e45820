//! `mogt.mdp.evaluate`: exact statistics (and optionally a Monte Carlo cross-check) of a policy
//! on a MOGT model, the `mogt evaluate` report.
use mogt_mdp::report::{EvaluateOptions, EvaluationReport, evaluate_json, evaluate_policy};
use mogt_mdp::{MogtMdp, PolicyChoice, TablePolicy};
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
    evaluate_policy(&model, &policy, opts)
}
