//! Thin pyo3 binding of mogt: argument conversion only; all logic lives in the Rust crates.
use pyo3::prelude::*;

/// The native module `mogt._mogt`.
#[pymodule]
fn _mogt(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
