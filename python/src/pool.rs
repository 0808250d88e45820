//! The worker pool of the long-running stages (sweep, select, reproduce): the GIL is released
//! while they run, so other Python threads (and Ray's) go on.
use pyo3::prelude::*;

use crate::errors::{env_err, invalid_config};

/// Runs `f` with the GIL released on a rayon pool of `threads` workers (`None`: rayon's global
/// pool, all cores; results of the stages do not depend on it).
///
/// # Errors
/// `threads == Some(0)` (`InvalidConfig`), or a pool that cannot be built.
pub fn in_pool<T: Send>(
    py: Python<'_>,
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    if threads == Some(0) {
        return Err(invalid_config("threads: must be at least 1 (or None)"));
    }
    // Errors become Python exceptions after the GIL is back.
    py.detach(|| mogt_envs::threads::with_threads(threads, f))
        .map_err(env_err)
}
