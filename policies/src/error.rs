//! The crate's error type: one `thiserror` enum for every fallible call in mogt-policies.

/// Every error mogt-policies returns.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PolicyError {
    /// A config field, flag or file entry is out of range or inconsistent.
    #[error("invalid `{field}`: {reason}")]
    Invalid {
        /// The offending field (JSON path or flag name).
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The env cannot be learned by this algorithm (e.g. a Box action space for DQN).
    #[error("`{algo}` cannot train on {env}: {reason}")]
    Unsupported {
        /// The algorithm.
        algo: String,
        /// The env id.
        env: String,
        /// Why, and what to use instead.
        reason: String,
    },
    /// A policy directory or checkpoint is malformed.
    #[error("{path}: {reason}")]
    Format {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// burn failed to save or load a network.
    #[error("network file {path}: {reason}")]
    Model {
        /// The file.
        path: String,
        /// burn's message.
        reason: String,
    },
    /// The env layer failed.
    #[error(transparent)]
    Env(#[from] mogt_envs::Error),
    #[error(transparent)]
    /// The MDP layer failed (model parsing, exact evaluation, file I/O).
    Mdp(#[from] mogt_mdp::MdpError),
    /// The run was interrupted; the last checkpoint is on disk.
    #[error("interrupted")]
    Interrupted,
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, PolicyError>;

/// An [`PolicyError::Invalid`] naming `field`.
pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> PolicyError {
    PolicyError::Invalid {
        field: field.into(),
        reason: reason.into(),
    }
}

/// A [`PolicyError::Model`]: burn failed on the network file `path`.
pub fn model_err(path: &str, e: impl std::fmt::Display) -> PolicyError {
    PolicyError::Model {
        path: path.into(),
        reason: e.to_string(),
    }
}
