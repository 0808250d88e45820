//! MOGT environments: the rapier pile and Barrett-like hand, sensors, grasp routines, and the
//! `Env` / `Space` / `VecEnv` API with the physics-backed and model-backed environments.

pub mod api;
pub mod envs;
pub mod error;
pub mod grasp;
pub mod threads;
pub mod vec_env;
pub mod world;

pub use envs::registry;
pub use error::{Error, Result};
pub use vec_env::{AutoresetMode, VecEnv, VecEnvConfig};
