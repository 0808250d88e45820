//! The error type of mogt-agents.

/// Errors of the selection pipeline, the sweep and the plots.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A configuration or input value is invalid; `field` names it.
    #[error("invalid value for `{field}`: {reason}")]
    Invalid {
        /// The offending field or input.
        field: String,
        /// Why it is invalid.
        reason: String,
    },
    /// Reading or writing a file failed.
    // Not a `#[source]`: the message already holds the OS error, and `{:#}` would print it twice.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        error: std::io::Error,
    },
    /// Writing an output file or locking an output directory failed (mogt-mdp's `io`).
    #[error(transparent)]
    Output(#[from] mogt_mdp::MdpError),
    /// A record or config file is malformed.
    #[error("{path}: {reason}")]
    Format {
        /// The file.
        path: String,
        /// What is wrong (with a line or byte position where known).
        reason: String,
    },
    /// A sweep directory holds results of a different configuration.
    #[error("{path} was written by a different sweep configuration ({reason}); use another --out")]
    ConfigMismatch {
        /// The config file found.
        path: String,
        /// The first differing part.
        reason: String,
    },
    /// An environment-crate error (pre-grasp set, SFR, grasps.json, the physics world).
    #[error(transparent)]
    Grasp(#[from] mogt_envs::Error),
    /// The physics world failed during a trial.
    #[error("trial failed: {0}")]
    Trial(String),
    /// k-means failed.
    #[error("k-means: {0}")]
    KMeans(String),
}

/// Result type of mogt-agents.
pub type Result<T> = std::result::Result<T, Error>;

pub(crate) fn invalid(field: &str, reason: impl Into<String>) -> Error {
    Error::Invalid {
        field: field.to_string(),
        reason: reason.into(),
    }
}

pub(crate) fn io(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |error| Error::Io {
        path: path.display().to_string(),
        error,
    }
}

pub(crate) fn format_err(path: &std::path::Path, reason: impl Into<String>) -> Error {
    Error::Format {
        path: path.display().to_string(),
        reason: reason.into(),
    }
}
