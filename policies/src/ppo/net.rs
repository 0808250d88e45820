//! PPO's networks: the actor-critic module (with the Gaussian head's log standard deviation for
//! Box envs), what `policy.json` records of it, and building / loading it with fixed parameter
//! ids.

use burn::module::{Module, Param, ParamId};
use burn::tensor::{Bytes, Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use super::head::BoxBounds;
use crate::env_facts::EnvFacts;
use crate::error::{Result, invalid, model_err};
use crate::net::{Mlp, MlpShape};
use crate::normalise::RunningNorm;
use crate::policy_dir::{PolicyDir, parse_value};
use mogt_mdp::seed::rng_from_seed;

/// The network file of a PPO POLICY_DIR.
pub(super) const NET_FILE: &str = "actor_critic.bpk";
/// First parameter id of the critic (the actor's start at 0).
pub(super) const CRITIC_IDS: u64 = 1 << 20;
/// Parameter id of the Gaussian head's log standard deviation.
const LOG_STD_ID: u64 = 2 << 20;

/// The actor and critic, trained by one optimiser.
#[derive(Module, Debug)]
pub struct ActorCritic {
    pub(super) actor: Mlp,
    pub(super) critic: Mlp,
    /// The Gaussian head's log standard deviation per action dimension (Box envs only).
    pub(super) log_std: Option<Param<Tensor<1>>>,
}

/// What PPO keeps in `policy.json` besides the weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PpoState {
    pub(super) actor: MlpShape,
    pub(super) critic: MlpShape,
    pub(super) obs_norm: Option<RunningNorm>,
    pub(super) ret_norm: RunningNorm,
    pub(super) updates: u64,
    /// The action bounds of a Box env (absent: a Discrete env, the actor gives logits).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) gaussian: Option<BoxBounds>,
}

pub(super) fn parse_state(v: &serde_json::Value) -> Result<PpoState> {
    parse_value("state", v)
}

/// The Gaussian head's bounds for a Box action space, None for a Discrete one.
pub(super) fn action_head(facts: &EnvFacts) -> Result<Option<BoxBounds>> {
    match facts.action_space.as_box() {
        Some(b) if facts.num_actions.is_none() => {
            if b.size() == 0 {
                return Err(invalid("action_space", "a Box of no dimensions"));
            }
            Ok(Some(BoxBounds {
                low: b.low().to_vec(),
                high: b.high().to_vec(),
            }))
        }
        _ => Ok(None),
    }
}

/// The log-standard-deviation parameter (fixed id, trained).
pub(super) fn log_std_param(values: Vec<f32>, device: &Device) -> Param<Tensor<1>> {
    let n = values.len();
    let t = Tensor::from_data(TensorData::new(values, [n]), device);
    Param::initialized(ParamId::from(LOG_STD_ID), t).set_require_grad(true)
}

/// A network of the recorded shapes (weights to be overwritten by a loaded record).
pub(super) fn shaped(st: &PpoState, device: &Device) -> Result<ActorCritic> {
    let mut rng = rng_from_seed(0);
    Ok(ActorCritic {
        actor: st.actor.init(1.0, 0, &mut rng, device)?,
        critic: st.critic.init(1.0, CRITIC_IDS, &mut rng, device)?,
        log_std: st
            .gaussian
            .as_ref()
            .map(|b| log_std_param(vec![0.0; b.width()], device)),
    })
}

pub(super) fn load_net(st: &PpoState, dir: &PolicyDir, device: &Device) -> Result<ActorCritic> {
    let record =
        burn::store::ModuleRecord::from_bytes(Bytes::from_bytes_vec(dir.read_bytes(NET_FILE)?))
            .map_err(|e| model_err(NET_FILE, e))?;
    shaped(st, device)?
        .try_load_record(record)
        .map_err(|e| model_err(NET_FILE, e))
}
