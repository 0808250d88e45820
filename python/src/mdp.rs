//! The MDP solver: MODEL.json text in (either form: the paper's model or the pile-aware one),
//! SOLUTION.json text out (the `mogt solve` schema).
use mogt_mdp::{DEFAULT_SOLVER, SolverKind, solve_model_json};
use pyo3::prelude::*;

use crate::errors::{MogtError, invalid_config, mdp_err};

/// Solves the model (MODEL.json text) with `solver` (`vi`, `pi` or `exact`; `None`: the
/// default of `mogt solve`); returns the SOLUTION.json text `mogt solve` writes. The GIL is
/// released while solving.
#[pyfunction]
#[pyo3(signature = (model_json, solver=None))]
pub fn mdp_solve(py: Python<'_>, model_json: &str, solver: Option<&str>) -> PyResult<String> {
    let kind: SolverKind = match solver {
        Some(s) => s.parse().map_err(|e| invalid_config(format!("{e}")))?,
        None => DEFAULT_SOLVER,
    };
    let report = py
        .detach(|| solve_model_json(model_json, kind))
        .map_err(mdp_err)?;
    serde_json::to_string(&report)
        .map_err(|e| MogtError::new_err(format!("cannot encode the solution: {e}")))
}

/// The solver `mdp_solve` uses when none is named (that of `mogt solve`).
#[pyfunction]
pub fn mdp_default_solver() -> &'static str {
    DEFAULT_SOLVER.as_str()
}

/// Adds the solver's functions to the native module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(mdp_solve, m)?)?;
    m.add_function(wrap_pyfunction!(mdp_default_solver, m)?)?;
    Ok(())
}
