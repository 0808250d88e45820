//! Fork safety: rayon's worker threads do not survive `fork()`, so a forked child must never
//! enter the rayon pool (it would wait forever). The Python package registers
//! `_after_fork_in_child` with `os.register_at_fork`; from then on every vector env in that
//! process steps its envs serially (same results: the Rust VecEnv is thread-count independent).
use std::sync::atomic::{AtomicBool, Ordering};

use pyo3::prelude::*;

static IN_FORKED_CHILD: AtomicBool = AtomicBool::new(false);

/// Whether this process is a fork of the process that loaded the module.
pub fn in_forked_child() -> bool {
    IN_FORKED_CHILD.load(Ordering::Relaxed)
}

/// Marks the process as a forked child (called by `os.register_at_fork(after_in_child=...)`).
#[pyfunction]
fn _after_fork_in_child() {
    IN_FORKED_CHILD.store(true, Ordering::Relaxed);
}

/// Whether rayon is disabled in this process because it is a forked child.
#[pyfunction]
fn _rayon_disabled() -> bool {
    in_forked_child()
}

/// Adds the fork functions to the native module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_after_fork_in_child, m)?)?;
    m.add_function(wrap_pyfunction!(_rayon_disabled, m)?)?;
    Ok(())
}
