//! The registry of versioned env ids, next to the env list it serves (the generic `api` layer
//! does not know the envs) (`mogt/TransferModel-v0`, ...): `make(id, config)` and
//! `make_vec(id, config, n, vec_config)`. Configs are serde structs given as JSON (`null` or
//! `{}` = defaults; unknown fields are an error naming the field).

use serde::Serialize;
use serde::de::DeserializeOwned;

use super::{GraspEnv, LiftEnv, TransferEnv, TransferModelEnv};
use crate::api::{DynEnv, Env, EnvError, EnvResult};
use crate::vec_env::{DynVecEnv, VecEnv, VecEnvConfig};

/// An env type that can be built from a registered id and a serde config.
pub trait RegisteredEnv: Env + Sized + 'static {
    /// The config struct (`#[serde(default, deny_unknown_fields)]`).
    type Config: Serialize + DeserializeOwned + Default + Clone + Send + Sync;
    /// The versioned id, e.g. `mogt/TransferModel-v0`.
    const ID: &'static str;
    /// One line describing the env.
    const SUMMARY: &'static str;
    /// Builds the env (validates the config; errors name the field).
    fn from_config(config: &Self::Config) -> EnvResult<Self>;
    /// A small, fast config for `check_env` runs and tests.
    fn test_config() -> Self::Config {
        Self::Config::default()
    }
}

/// One registered id.
#[derive(Clone, Copy)]
pub struct EnvSpec {
    /// The versioned id.
    pub id: &'static str,
    /// One line describing the env.
    pub summary: &'static str,
    /// Builds one env from a JSON config.
    pub make: fn(&serde_json::Value) -> EnvResult<Box<dyn DynEnv>>,
    /// Builds a vector env of `n` envs from a JSON config.
    pub make_vec: fn(&serde_json::Value, usize, &VecEnvConfig) -> EnvResult<Box<dyn DynVecEnv>>,
    /// The default config as JSON.
    pub default_config: fn() -> serde_json::Value,
    /// A small, fast config for checks and tests, as JSON.
    pub test_config: fn() -> serde_json::Value,
}

impl std::fmt::Debug for EnvSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EnvSpec")
            .field("id", &self.id)
            .finish_non_exhaustive()
    }
}

/// Parses a JSON config (`null` = default).
pub fn parse_config<C: DeserializeOwned + Default>(
    id: &str,
    v: &serde_json::Value,
) -> EnvResult<C> {
    if v.is_null() {
        return Ok(C::default());
    }
    serde_path_to_error::deserialize(v).map_err(|e| EnvError::ConfigJson {
        id: id.to_string(),
        field: e.path().to_string(),
        source: e.into_inner(),
    })
}

fn make_one<E: RegisteredEnv>(v: &serde_json::Value) -> EnvResult<Box<dyn DynEnv>> {
    let cfg: E::Config = parse_config(E::ID, v)?;
    Ok(Box::new(E::from_config(&cfg)?))
}

fn make_many<E: RegisteredEnv>(
    v: &serde_json::Value,
    n: usize,
    vc: &VecEnvConfig,
) -> EnvResult<Box<dyn DynVecEnv>> {
    let cfg: E::Config = parse_config(E::ID, v)?;
    Ok(Box::new(VecEnv::from_fn(n, vc.clone(), |_| {
        E::from_config(&cfg)
    })?))
}

fn to_json<C: Serialize>(c: &C) -> serde_json::Value {
    serde_json::to_value(c).unwrap_or(serde_json::Value::Null)
}

fn default_json<E: RegisteredEnv>() -> serde_json::Value {
    to_json(&E::Config::default())
}

fn test_json<E: RegisteredEnv>() -> serde_json::Value {
    to_json(&E::test_config())
}

/// The registry entry of `E`.
#[must_use]
pub const fn spec_of<E: RegisteredEnv>() -> EnvSpec {
    EnvSpec {
        id: E::ID,
        summary: E::SUMMARY,
        make: make_one::<E>,
        make_vec: make_many::<E>,
        default_config: default_json::<E>,
        test_config: test_json::<E>,
    }
}

/// Every registered env, in a fixed order.
static REGISTRY: &[EnvSpec] = &[
    spec_of::<TransferModelEnv>(),
    spec_of::<TransferEnv>(),
    spec_of::<GraspEnv>(),
    spec_of::<LiftEnv>(),
];

/// Every registered env, in a fixed order.
#[must_use]
pub fn registry() -> &'static [EnvSpec] {
    REGISTRY
}

/// The registered ids.
pub fn registered_ids() -> impl Iterator<Item = &'static str> {
    registry().iter().map(|s| s.id)
}

/// The entry of `id` (exact, versioned), or `UnknownEnv` listing the registered ids.
pub fn spec(id: &str) -> EnvResult<&'static EnvSpec> {
    registry()
        .iter()
        .find(|s| s.id == id)
        .ok_or_else(|| EnvError::UnknownEnv {
            id: id.to_string(),
            known: registered_ids().collect::<Vec<_>>().join(", "),
        })
}

/// Builds the env registered as `id` from a JSON config (`null` / `{}` = defaults).
pub fn make(id: &str, config: &serde_json::Value) -> EnvResult<Box<dyn DynEnv>> {
    (spec(id)?.make)(config)
}

/// Builds a vector env of `n` envs registered as `id`.
pub fn make_vec(
    id: &str,
    config: &serde_json::Value,
    n: usize,
    vec_config: &VecEnvConfig,
) -> EnvResult<Box<dyn DynVecEnv>> {
    (spec(id)?.make_vec)(config, n, vec_config)
}
