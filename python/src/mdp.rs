//! The MDP solver: MODEL.json text in, SOLUTION.json text out (the `mogt solve` schema).
use mogt_mdp::report::solve_json;
use mogt_mdp::solve::SolverKind;
use pyo3::prelude::*;

use crate::errors::{MogtError, invalid_config, mdp_err};

/// Solves the model (MODEL.json text) with `solver` (`vi`, `pi` or `exact`); returns the
/// SOLUTION.json text `mogt solve` writes. The GIL is released while solving.
#[pyfunction]
pub fn mdp_solve(py: Python<'_>, model_json: &str, solver: &str) -> PyResult<String> {
    let kind: SolverKind = solver.parse().map_err(|e| invalid_config(format!("{e}")))?;
    let report = py
        .detach(|| solve_json(model_json, kind))
        .map_err(mdp_err)?;
    serde_json::to_string(&report)
        .map_err(|e| MogtError::new_err(format!("cannot encode the solution: {e}")))
}
