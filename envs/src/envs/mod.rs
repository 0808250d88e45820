//! The registered environments (see `docs/env-api.md` for observation, action, reward,
//! termination and truncation of each).

mod alias;
pub mod grasp_env;
pub mod lift;
pub mod lifter;
mod model_tables;
pub mod physics_common;
pub mod registry;
pub mod transfer;
pub mod transfer_model;

pub use grasp_env::{GraspConfig, GraspEnv};
pub use lift::{LiftConfig, LiftEnv, TickRewards};
pub use lifter::{Grasped, Lifter, RuleTrial};
pub use physics_common::{LiftRule, PhysicsEnvConfig};
pub use registry::{EnvSpec, RegisteredEnv, make, make_vec, registered_ids};
pub use transfer::{TransferConfig, TransferEnv};
pub use transfer_model::{TransferModelConfig, TransferModelEnv, transfer_state_of};
