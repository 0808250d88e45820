//! The error type of mogt-mdp.

/// Everything that can go wrong in mogt-mdp. Every variant names the offending field or input.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MdpError {
    /// The JSON text is not valid JSON or does not match the schema (unknown field, wrong type).
    #[error("invalid JSON: {0}")]
    Json(String),
    /// A field has an invalid value; `field` is its JSON path (e.g. `actions[1].probs[2]`).
    #[error("invalid value for `{field}`: {reason}")]
    Invalid {
        /// JSON path of the offending field.
        field: String,
        /// Why the value was rejected.
        reason: String,
    },
    /// A solver that needs a monotone model (the state never decreases) got another one.
    #[error("the exact solver needs a monotone model (state never decreases): {0}")]
    NotMonotone(String),
    /// A state index outside the model.
    #[error("state out of range: {0}")]
    StateOutOfRange(String),
    /// An action index or name the model does not have.
    #[error("unknown action: {0}")]
    UnknownAction(String),
    /// A policy has no finite value or cannot be evaluated (e.g. improper at discount 1).
    #[error("cannot evaluate policy: {0}")]
    Evaluation(String),
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error.
        message: String,
    },
    /// An output directory is locked by another writer (see [`crate::io::DirLock`]).
    #[error("{path} is in use by {holder} (lock file {lock}); wait for it to finish or use another directory", lock = crate::io::LOCK_FILE)]
    Locked {
        /// The directory.
        path: String,
        /// Who holds the lock, e.g. `process 1234`.
        holder: String,
    },
}

impl MdpError {
    /// Shorthand for [`MdpError::Invalid`].
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// Result with [`MdpError`].
pub type Result<T> = std::result::Result<T, MdpError>;
