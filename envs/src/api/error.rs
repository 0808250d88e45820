//! Error helpers of the environment API. The errors themselves are variants of the crate's one
//! error enum ([`crate::Error`]); `EnvError` / `EnvResult` are aliases so API code reads well.

/// The crate error, as the env API names it.
pub type EnvError = crate::Error;

/// Result alias of the environment API.
pub type EnvResult<T> = crate::Result<T>;

impl crate::Error {
    /// An [`crate::Error::InvalidAction`] with the given reason.
    pub fn invalid_action(reason: impl Into<String>) -> Self {
        Self::InvalidAction {
            reason: reason.into(),
        }
    }

    /// An `InvalidAction` unless `index` is in `0..len`; `what` names the action (`grasp type`).
    // Inlined: every env's `check_action` calls it once per env step (the vector envs' hot path).
    #[inline]
    pub fn check_index(what: &str, index: usize, len: usize) -> EnvResult<()> {
        if index < len {
            Ok(())
        } else {
            Err(Self::invalid_action(format!(
                "{what} {index} is out of range 0..{len}"
            )))
        }
    }

    /// Wraps `self` as the error of sub-environment `index`.
    #[must_use]
    pub fn in_env(self, index: usize) -> Self {
        Self::InEnv {
            index,
            source: Box::new(self),
        }
    }

    /// The innermost error (unwraps [`crate::Error::InEnv`]).
    #[must_use]
    pub fn root(&self) -> &Self {
        match self {
            Self::InEnv { source, .. } => source.root(),
            other => other,
        }
    }
}

impl EnvError {
    /// `Ok` when a caller's buffer `name` has the `expected` length, else [`EnvError::BufferSize`].
    pub(crate) fn check_len(name: &'static str, expected: usize, got: usize) -> EnvResult<()> {
        if expected == got {
            Ok(())
        } else {
            Err(EnvError::BufferSize {
                name,
                expected,
                got,
            })
        }
    }
}
