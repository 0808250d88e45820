//! What the env configs leave implicit, made visible: the default model of
//! `mogt/TransferModel-v0` and the name of each discrete action of an env.
use mogt_envs::envs::transfer_model::DEFAULT_MODEL_JSON;
use mogt_envs::envs::{
    LiftEnv, TransferConfig, TransferEnv, TransferModelConfig, TransferModelEnv,
};
use mogt_envs::grasp::GraspTypes;
use mogt_envs::registry::{RegisteredEnv, parse_config};
use pyo3::prelude::*;

use crate::env::parse_json;
use crate::errors::env_err;

/// The model `mogt/TransferModel-v0` uses when its config names none (MODEL.json text).
#[pyfunction]
pub fn default_model_json() -> &'static str {
    DEFAULT_MODEL_JSON
}

/// `Lift-v0`'s actions, in index order (its module docs: 0 continue, 1 lift, 2 re-open).
const LIFT_ACTIONS: [&str; 3] = ["continue", "lift", "reopen"];

/// The name of each discrete action of the env `env_id` built from `config_json` (grasp types
/// for the transfer envs), or `None` for an env whose actions are not named (a Box space).
#[pyfunction]
#[pyo3(signature = (env_id, config_json=None))]
pub fn action_names(env_id: &str, config_json: Option<&str>) -> PyResult<Option<Vec<String>>> {
    let cfg = parse_json(config_json, "the env config")?;
    if env_id == TransferModelEnv::ID {
        let c: TransferModelConfig = parse_config(env_id, &cfg).map_err(env_err)?;
        let env = TransferModelEnv::new(c).map_err(env_err)?;
        return Ok(Some(env.action_names().to_vec()));
    }
    if env_id == TransferEnv::ID {
        // The grasp types alone (building the env would build a physics world).
        let c: TransferConfig = parse_config(env_id, &cfg).map_err(env_err)?;
        let types = match &c.physics.grasps_path {
            Some(p) => GraspTypes::load(std::path::Path::new(p)).map_err(env_err)?,
            None => GraspTypes::default(),
        };
        return Ok(Some(types.grasps.into_iter().map(|g| g.name).collect()));
    }
    if env_id == LiftEnv::ID {
        return Ok(Some(
            LIFT_ACTIONS.iter().map(|s| (*s).to_string()).collect(),
        ));
    }
    // Unknown ids raise `UnknownEnv`; the remaining ids have unnamed (Box) actions.
    mogt_envs::registry::spec(env_id).map_err(env_err)?;
    Ok(None)
}

/// Adds the model and action-name look-ups to the native module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(default_model_json, m)?)?;
    m.add_function(wrap_pyfunction!(action_names, m)?)?;
    Ok(())
}
