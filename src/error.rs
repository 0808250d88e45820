//! The error type of the facade crate: the pipeline stages and the charts.

/// Errors of the pipeline stages, the charts and the files they write.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A configuration value is invalid; `field` names it (e.g. `grasps.sweep.trials`).
    #[error("invalid value for `{field}`: {reason}")]
    Invalid {
        /// The offending field, as a path into the configuration.
        field: String,
        /// Why it is invalid.
        reason: String,
    },
    /// A file could not be parsed; the inner error names the field.
    #[error("parsing {path}: {source}")]
    Parse {
        /// The file.
        path: String,
        /// What was wrong in it.
        source: mogt_mdp::MdpError,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Encoding a document failed.
    #[error("encoding {what}: {source}")]
    Encode {
        /// The document.
        what: String,
        /// The serde error.
        source: serde_json::Error,
    },
    /// Drawing or encoding a chart failed.
    #[error("chart `{chart}`: {reason}")]
    Chart {
        /// The chart's title.
        chart: String,
        /// What failed.
        reason: String,
    },
    /// The MDP stage failed (model, solver, evaluation).
    #[error(transparent)]
    Mdp(#[from] mogt_mdp::MdpError),
    /// The sweep or the selection failed.
    #[error(transparent)]
    Agents(#[from] mogt_agents::Error),
    /// The physics layer failed (grasp types, world, envs).
    #[error(transparent)]
    Envs(#[from] mogt_envs::Error),
}

impl Error {
    /// An [`Error::Invalid`] naming `field`.
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// An [`Error::Io`] for `path`.
    pub(crate) fn io(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> Self + '_ {
        move |source| Self::Io {
            path: path.display().to_string(),
            source,
        }
    }
}

/// Result type of the facade crate.
pub type Result<T> = std::result::Result<T, Error>;
