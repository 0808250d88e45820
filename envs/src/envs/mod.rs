//! The registered environments (see `docs/env-api.md` for observation, action, reward,
//! termination and truncation of each).

mod alias;
pub mod grasp;
pub mod lift;
mod model_tables;
pub mod physics_common;
pub mod transfer;
pub mod transfer_model;

pub use grasp::{GraspConfig, GraspEnv};
pub use lift::{LiftConfig, LiftEnv, TickRewards};
pub use physics_common::{LiftRule, PhysicsEnvConfig};
pub use transfer::{TransferConfig, TransferEnv};
pub use transfer_model::{TransferModelConfig, TransferModelEnv, transfer_state_of};

use crate::api::registry::{EnvSpec, spec_of};

/// Every registered env, in a fixed order.
pub static REGISTRY: &[EnvSpec] = &[
    spec_of::<TransferModelEnv>(),
    spec_of::<TransferEnv>(),
    spec_of::<GraspEnv>(),
    spec_of::<LiftEnv>(),
];
