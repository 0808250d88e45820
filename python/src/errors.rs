//! The Python exception tree and the mapping of every Rust error onto it.
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    mogt,
    MogtError,
    PyException,
    "Base class of every error raised by mogt; the message is the Rust error's."
);
create_exception!(
    mogt,
    InvalidAction,
    MogtError,
    "The action is outside the action space (range, NaN, length, dtype or shape); the env is unchanged."
);
create_exception!(
    mogt,
    NeedsReset,
    MogtError,
    "step() was called on an episode that has terminated or been truncated, or before reset()."
);
create_exception!(
    mogt,
    InvalidModel,
    MogtError,
    "The MDP model (dict / JSON) is malformed or inconsistent."
);
create_exception!(
    mogt,
    InvalidConfig,
    MogtError,
    "An environment or solver configuration is malformed or out of range."
);
create_exception!(
    mogt,
    UnknownEnv,
    MogtError,
    "No environment is registered under this id."
);
create_exception!(
    mogt,
    SolverError,
    MogtError,
    "A solver failed (for example it did not converge within its iteration limit)."
);

/// Adds the exception classes to the native module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("MogtError", py.get_type::<MogtError>())?;
    m.add("InvalidAction", py.get_type::<InvalidAction>())?;
    m.add("NeedsReset", py.get_type::<NeedsReset>())?;
    m.add("InvalidModel", py.get_type::<InvalidModel>())?;
    m.add("InvalidConfig", py.get_type::<InvalidConfig>())?;
    m.add("UnknownEnv", py.get_type::<UnknownEnv>())?;
    m.add("SolverError", py.get_type::<SolverError>())?;
    Ok(())
}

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
        EnvError::InvalidConfig { .. }
        | EnvError::ConfigJson { .. }
        | EnvError::InvalidOptions { .. }
        | EnvError::InvalidSpace { .. }
        | EnvError::RenderUnsupported { .. } => InvalidConfig::new_err(msg),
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
    match e {
        MdpError::Json(_)
        | MdpError::Invalid { .. }
        | MdpError::NotMonotone(_)
        | MdpError::StateOutOfRange(_)
        | MdpError::UnknownAction(_) => InvalidModel::new_err(msg),
        MdpError::Evaluation(_) => SolverError::new_err(msg),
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
