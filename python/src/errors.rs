//! The Python exception tree and the mapping of every Rust error onto it.
//! The classes themselves are made in `exceptions.rs` (each also subclasses the builtin its
//! error means); this file maps the Rust errors onto them.
use pyo3::prelude::*;

pub use crate::exceptions::{
    FileError, InvalidAction, InvalidConfig, InvalidModel, MissingFile, MogtError, NeedsReset,
    SolverError, UnknownEnv, UnsupportedRenderMode,
};

/// Adds the exception classes to the native module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    crate::exceptions::register(m)
}

use mogt::Error as PipelineError;
use mogt_agents::Error as AgentsError;
use mogt_envs::api::EnvError;
use mogt_mdp::MdpError;

/// Maps an environment error to the exception class of its root cause, keeping the full
/// message (which names the sub-environment for vector envs).
pub fn env_err(e: EnvError) -> PyErr {
    let msg = e.to_string();
    match e.root() {
        EnvError::InvalidAction { .. } => InvalidAction::new_err(msg),
        EnvError::BufferSize { name, .. } if *name == "actions" => InvalidAction::new_err(msg),
        EnvError::NeedsReset => NeedsReset::new_err(msg),
        EnvError::RenderUnsupported { .. } => UnsupportedRenderMode::new_err(msg),
        EnvError::ReadFile { path, source } => io_err(msg, path, source),
        EnvError::Io(source) => io_err(msg, "", source),
        EnvError::InvalidConfig { .. }
        | EnvError::ConfigJson { .. }
        | EnvError::InvalidOptions { .. }
        | EnvError::InvalidSpace { .. } => InvalidConfig::new_err(msg),
        EnvError::BufferSize { name, .. } if *name == "seeds" || *name == "reset_mask" => {
            InvalidConfig::new_err(msg)
        }
        EnvError::UnknownEnv { .. } => UnknownEnv::new_err(msg),
        EnvError::Model(_) => InvalidModel::new_err(msg),
        _ => MogtError::new_err(msg),
    }
}

/// Maps a solver-crate error: model problems to `InvalidModel`, evaluation failures to
/// `SolverError`.
pub fn mdp_err(e: MdpError) -> PyErr {
    let msg = e.to_string();
    match &e {
        MdpError::Json(_)
        | MdpError::Invalid { .. }
        | MdpError::NotMonotone(_)
        | MdpError::StateOutOfRange(_)
        | MdpError::UnknownAction(_) => InvalidModel::new_err(msg),
        MdpError::Evaluation(_) => SolverError::new_err(msg),
        // The solver crate keeps only the I/O message, so absence is checked on the path.
        MdpError::Io { path, .. } if !std::path::Path::new(path).exists() => {
            MissingFile::for_path(msg, path.as_str())
        }
        MdpError::Io { .. } => FileError::new_err(msg),
        _ => MogtError::new_err(msg),
    }
}

/// Maps an error of the sweep and selection crate: bad values and mismatched directories to
/// `InvalidConfig`, I/O to `MissingFile` / `FileError`, failed trials to `SolverError`.
pub fn agents_err(e: AgentsError) -> PyErr {
    let msg = e.to_string();
    match e {
        AgentsError::Invalid { .. }
        | AgentsError::ConfigMismatch { .. }
        | AgentsError::Format { .. } => InvalidConfig::new_err(msg),
        AgentsError::Io { path, error } => io_err(msg, &path, &error),
        AgentsError::Trial(_) | AgentsError::KMeans(_) => SolverError::new_err(msg),
        AgentsError::Output(e) => mdp_err(e),
        AgentsError::Grasp(e) => env_err(e),
        _ => MogtError::new_err(msg),
    }
}

/// Maps an error of the pipeline stages (`mogt select`, `mogt reproduce`): invalid values and
/// config files to `InvalidConfig`, I/O as [`io_err`], the member crates' errors as theirs.
pub fn pipeline_err(e: PipelineError) -> PyErr {
    let msg = e.to_string();
    match e {
        PipelineError::Invalid { .. } | PipelineError::Parse { .. } => InvalidConfig::new_err(msg),
        PipelineError::Io { path, source } => io_err(msg, &path, &source),
        PipelineError::Mdp(e) => mdp_err(e),
        PipelineError::Agents(e) => agents_err(e),
        PipelineError::Envs(e) => env_err(e),
        _ => MogtError::new_err(msg),
    }
}

/// An `InvalidAction` with `msg`.
pub fn invalid_action(msg: impl Into<String>) -> PyErr {
    InvalidAction::new_err(msg.into())
}

/// An `InvalidConfig` with `msg`.
pub fn invalid_config(msg: impl Into<String>) -> PyErr {
    InvalidConfig::new_err(msg.into())
}

/// An I/O failure: `MissingFile` (a `FileNotFoundError`) when the file is absent, else
/// `FileError` (an `OSError`).
pub fn io_err(msg: String, path: &str, source: &std::io::Error) -> PyErr {
    if source.kind() == std::io::ErrorKind::NotFound {
        MissingFile::for_path(msg, path)
    } else {
        FileError::new_err(msg)
    }
}
