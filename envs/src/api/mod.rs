//! The environment API: the [`Env`] trait, the [`Episode`] bookkeeping and [`EnvDynamics`]
//! blanket impl, spaces, the object-safe [`DynEnv`], and [`check_env`] (a port of Gymnasium's
//! env checker). It depends on nothing else in the crate; the registry of versioned ids
//! (`make`) lives next to the env list in [`crate::registry`].
//! See `docs/env-api.md`.

mod check;
mod dyn_env;
mod env;
mod episode;
mod error;
mod space;

pub use check::{CheckOptions, CheckReport, check_dyn_env, check_env};
pub use dyn_env::{DynEnv, StepOut};
pub use env::{ActionRef, Env, EnvMetadata, INFO_CAPACITY, Info, RgbImage, Step};
pub use episode::{EnvCore, EnvDynamics, Episode, reject_options};
pub use error::{EnvError, EnvResult};
pub use space::{BoxSpace, DictSpace, Discrete, MultiDiscrete, Space, SpaceValue};
