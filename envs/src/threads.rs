//! Running work on a chosen number of rayon workers. Results never depend on the count (the
//! determinism tests run the same work on 1 and 2 workers through this), so the count is a
//! resource setting only: CLI `--threads`, Python `threads=`, tests and examples share it.

use crate::error::{Error, Result};

/// Runs `f` on `threads` rayon workers: `Some(n)` in a fresh pool of `n` (0: one per core),
/// `None` in the pool it is called from (rayon's global pool outside any other).
///
/// # Errors
/// The pool cannot be built (the OS refused the threads); `threads` is named.
pub fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T> {
    match threads {
        None => Ok(f()),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(|pool| pool.install(f))
            .map_err(|e| Error::config("threads", e.to_string())),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn runs_on_the_requested_worker_count() {
        assert_eq!(
            with_threads(Some(1), rayon::current_num_threads).unwrap(),
            1
        );
        assert_eq!(
            with_threads(Some(3), rayon::current_num_threads).unwrap(),
            3
        );
        let outer = rayon::current_num_threads();
        assert_eq!(
            with_threads(None, rayon::current_num_threads).unwrap(),
            outer
        );
    }
}
