//! Thin pyo3 binding of mogt: argument conversion only; all logic lives in the Rust crates
//! (`mogt-envs` for environments, `mogt-mdp` for the solver, `mogt-agents` for the sweep, the
//! facade `mogt` for the select and reproduce stages, `mogt-policies` for learned policies). The Python package `mogt`
//! (python/py_src/mogt) builds the Gymnasium classes on top of this native module.
use pyo3::prelude::*;

mod actions;
mod bench;
mod env;
mod errors;
mod evaluate;
mod exceptions;
mod fork;
mod mdp;
mod pipeline;
mod policies;
mod pool;
mod resolve;
mod spaces;
mod sweep;
mod vec;

/// The value behind `m` even if a panic poisoned it: only a panic inside an env poisons these
/// mutexes (they exist to make the classes `Sync` for pyo3), and the env is still valid then.
pub(crate) fn unpoisoned<T>(m: &mut std::sync::Mutex<T>) -> &mut T {
    m.get_mut()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The native module `mogt._mogt`.
#[pymodule]
fn _mogt(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // Env configs with the voting lift rule (`lift={"kind": "voting", ...}`) load trained
    // models through this loader (docs/estimators.md).
    mogt_estimators::install_loader();
    errors::register(m)?;
    fork::register(m)?;
    env::register(m)?;
    m.add_class::<vec::PyVecEnv>()?;
    mdp::register(m)?;
    m.add_function(wrap_pyfunction!(evaluate::mdp_evaluate, m)?)?;
    sweep::register(m)?;
    pipeline::register(m)?;
    policies::register(m)?;
    resolve::register(m)?;
    m.add_function(wrap_pyfunction!(bench::bench_rust_vec_step, m)?)?;
    Ok(())
}
