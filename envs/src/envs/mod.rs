//! The registered environments (see `docs/env-api.md` for observation, action, reward,
//! termination and truncation of each).

/// Implements [`RegisteredEnv`] for an env with an inherent `new(Config) -> EnvResult<Self>`;
/// `test: { field: value, ... }` lists the fields of the small check config that differ from
/// the default.
macro_rules! registered_env {
    ($env:ty, $cfg:ident, $id:literal, $summary:literal $(, test: { $($f:ident: $v:expr),* $(,)? })?) => {
        impl $crate::envs::registry::RegisteredEnv for $env {
            type Config = $cfg;
            const ID: &'static str = $id;
            const SUMMARY: &'static str = $summary;

            fn from_config(config: &Self::Config) -> $crate::api::EnvResult<Self> {
                Self::new(config.clone())
            }

            $(fn test_config() -> Self::Config {
                $cfg { $($f: $v,)* ..$cfg::default() }
            })?
        }
    };
}

/// The associated items every physics env's [`crate::api::EnvDynamics`] impl spells the same
/// way: the types, the id (from its registration), its `INFO_KEYS` const, the `rgb_array`
/// render mode, the step-cost hint, and the accessors of its `core` field.
macro_rules! physics_dynamics {
    (obs: $obs:ty, action: $act:ty, config: $cfg:ty, step_cost_ns: $cost:expr) => {
        type Obs = $obs;
        type Action = $act;
        type Config = $cfg;
        const ENV_ID: &'static str = <Self as $crate::envs::registry::RegisteredEnv>::ID;
        const INFO_KEYS: &'static [&'static str] = INFO_KEYS;
        const RENDER_MODES: &'static [&'static str] = &["rgb_array"];
        const STEP_COST_NS: u64 = $cost;

        fn core(&self) -> &$crate::api::EnvCore<$cfg> {
            &self.core
        }

        fn core_mut(&mut self) -> &mut $crate::api::EnvCore<$cfg> {
            &mut self.core
        }
    };
}

/// `Debug` for a physics env: its config and step count (the world has no useful `Debug`).
macro_rules! env_debug {
    ($env:ident) => {
        impl std::fmt::Debug for $env {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.debug_struct(stringify!($env))
                    .field("cfg", &self.core.cfg)
                    .field("steps", &self.core.episode.steps())
                    .finish_non_exhaustive()
            }
        }
    };
}

pub mod algorithm1;
mod alias;
pub mod grasp_env;
pub mod lift;
pub mod lifter;
mod model_tables;
pub mod physics_common;
pub mod registry;
pub mod transfer;
pub mod transfer_model;

pub use algorithm1::{
    Algorithm1Summary, EndReason, EpisodeRecord, role_policy, run_algorithm1, synergy_model,
};
pub use grasp_env::{GraspConfig, GraspEnv};
pub use lift::{LiftConfig, LiftEnv, TickRewards};
pub use lifter::{Grasped, Lifter, RuleTrial};
pub use physics_common::{LiftRule, PhysicsEnvConfig, Regrasp, VoteFrom};
pub use registry::{EnvSpec, RegisteredEnv, make, make_vec, registered_ids};
pub use transfer::{TransferConfig, TransferEnv};
pub use transfer_model::{TransferModelConfig, TransferModelEnv, transfer_state_of};
