//! The crate's error type: one `thiserror` enum for every fallible call in mogt-envs.
//!
//! Other modules of this crate add their own variants here (small edits); keep it `#[non_exhaustive]`.

/// Every error mogt-envs returns (the physics world, the grasp routines and files, the env API).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A configuration field is out of range or inconsistent; `field` names it (dotted path).
    #[error("invalid config field `{field}`: {reason}")]
    InvalidConfig {
        /// Dotted path of the offending field, e.g. `pile.count`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A call was made in a phase of the grasp trial where it is not allowed.
    #[error("invalid phase: {0}")]
    InvalidPhase(String),
    /// The physics produced a non-finite state (NaN/inf pose); the world must be reset.
    #[error("physics diverged: {0}")]
    Diverged(String),
    /// Writing an image or other artifact failed.
    #[error("i/o error: {0}")]
    Io(#[from] std::io::Error),
    /// Encoding an image failed.
    #[error("image encoding error: {0}")]
    Image(String),
    // --- Environment API (envs/src/api, vec_env, envs; owner: envapi) ---
    /// The action is not an element of the action space (out of range, NaN, wrong length or kind).
    #[error("invalid action: {reason}")]
    InvalidAction {
        /// What is wrong with the action.
        reason: String,
    },
    /// `step` was called on an episode that already terminated or was truncated (or never reset).
    #[error(
        "the episode has ended (terminated or truncated) or was never reset: call reset before step"
    )]
    NeedsReset,
    /// An error raised by sub-environment `index` of a vector environment.
    #[error("sub-environment {index}: {source}")]
    InEnv {
        /// Index of the sub-environment.
        index: usize,
        /// The sub-environment's error.
        #[source]
        source: Box<Error>,
    },
    /// A config JSON does not match the config struct (unknown field, wrong type).
    #[error("invalid config for {id} at `{field}`: {source}")]
    ConfigJson {
        /// What was parsed (an env id or a file).
        id: String,
        /// JSON path of the offending field (`physics.scene.pile`; `.` for the top level).
        field: String,
        /// The serde error (names the offending field).
        #[source]
        source: serde_json::Error,
    },
    /// Reset options were rejected.
    #[error("invalid reset option `{key}`: {reason}")]
    InvalidOptions {
        /// The option key.
        key: String,
        /// Why it is rejected.
        reason: String,
    },
    /// No environment is registered under this id.
    #[error("unknown environment id `{id}`; registered ids: {known}")]
    UnknownEnv {
        /// The requested id.
        id: String,
        /// Comma-separated registered ids.
        known: String,
    },
    /// A caller-provided buffer has the wrong length.
    #[error("buffer `{name}` has length {got}, expected {expected}")]
    BufferSize {
        /// Which buffer.
        name: &'static str,
        /// Required length.
        expected: usize,
        /// Provided length.
        got: usize,
    },
    /// A space was built from inconsistent parameters (low > high, empty Discrete, ...).
    #[error("invalid space: {reason}")]
    InvalidSpace {
        /// What is inconsistent.
        reason: String,
    },
    /// The transfer model (MDP) behind an env is invalid.
    #[error("invalid model: {0}")]
    Model(#[from] mogt_mdp::MdpError),
    /// Reading a file (a model, `grasps.json`) failed.
    #[error("reading {path}: {source}")]
    ReadFile {
        /// The file.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// Writing a file (`grasps.json`) failed.
    #[error("writing {path}: {source}")]
    WriteFile {
        /// The file.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// Writing an output through the one atomic writer (`mogt_mdp::io`) failed or was refused
    /// (a symlink or special file at the path).
    #[error(transparent)]
    Output(mogt_mdp::MdpError),
    /// A file is not valid JSON for its schema (or could not be encoded as JSON).
    #[error("{path}: {source}")]
    FileJson {
        /// The file.
        path: String,
        /// The serde error (names the offending field).
        #[source]
        source: serde_json::Error,
    },
    /// A pre-grasp id that the set does not contain.
    #[error("unknown pre-grasp id {0}")]
    UnknownPreGrasp(u32),
    /// This environment cannot render in this mode.
    #[error("render mode `{mode}` is not supported by {id}")]
    RenderUnsupported {
        /// The env id.
        id: String,
        /// The requested mode.
        mode: String,
    },
    /// `check_env` found a contract breach.
    #[error("check_env({id}) failed in `{check}`: {detail}")]
    CheckFailed {
        /// The env id.
        id: String,
        /// The name of the failed check.
        check: &'static str,
        /// What differed.
        detail: String,
    },
}

/// Result alias of mogt-envs.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Builds an [`Error::InvalidConfig`] for `field`.
    pub fn config(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::InvalidConfig {
            field: field.into(),
            reason: reason.into(),
        }
    }
}
