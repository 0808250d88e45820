//! The environment API: the [`Env`] trait, spaces, the object-safe [`DynEnv`], the registry of
//! versioned ids (`make`), and [`check_env`] (a port of Gymnasium's env checker).
//! See `docs/env-api.md`.

mod check;
mod dyn_env;
mod env;
mod error;
pub mod registry;
mod space;

pub use check::{CheckOptions, CheckReport, check_dyn_env, check_env};
pub use dyn_env::{DynEnv, StepOut};
pub use env::{ActionRef, Env, EnvMetadata, INFO_CAPACITY, Info, RgbImage, Step};
pub use error::{EnvError, EnvResult};
pub use registry::{EnvSpec, RegisteredEnv, make, make_vec, registered_ids};
pub use space::{BoxSpace, DictSpace, Discrete, MultiDiscrete, Space, SpaceValue};
