//! `DynEnv`: an object-safe, type-erased view of any [`Env`], writing observations into a
//! caller's `&mut [f32]` (what the registry returns and the Python binding wraps).

use super::env::{ActionRef, Env, EnvMetadata, Info, RgbImage};
use super::error::{EnvError, EnvResult};
use super::space::Space;

/// Everything of a step except the observation (which went into the caller's buffer).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOut {
    /// The reward.
    pub reward: f64,
    /// Whether a terminal state was reached.
    pub terminated: bool,
    /// Whether the episode was cut short.
    pub truncated: bool,
    /// Diagnostics.
    pub info: Info,
}

/// An object-safe env with flat f32 observations; every `E: Env` is one.
pub trait DynEnv: Send {
    /// Starts an episode and writes the observation into `obs` (length `obs_dim()`).
    fn reset_into(
        &mut self,
        seed: Option<u64>,
        options: Option<&serde_json::Value>,
        obs: &mut [f32],
    ) -> EnvResult<Info>;

    /// Steps with a type-erased action and writes the observation into `obs`.
    fn step_into(&mut self, action: ActionRef<'_>, obs: &mut [f32]) -> EnvResult<StepOut>;

    /// Length of the flat observation.
    fn obs_dim(&self) -> usize;

    /// The observation space.
    fn dyn_observation_space(&self) -> &Space;

    /// The action space.
    fn dyn_action_space(&self) -> &Space;

    /// Whether `step_into` would fail with `NeedsReset`.
    fn dyn_needs_reset(&self) -> bool;

    /// The info schema.
    fn dyn_info_keys(&self) -> &'static [&'static str];

    /// Id, render modes, step limit, cost hint.
    fn dyn_metadata(&self) -> EnvMetadata;

    /// The config that rebuilds this env (`registry::make(id, config)`).
    fn dyn_config_json(&self) -> serde_json::Value;

    /// An RGB picture of the current state.
    fn dyn_render_rgb(&mut self) -> EnvResult<RgbImage>;
}

impl<E: Env> DynEnv for E {
    fn reset_into(
        &mut self,
        seed: Option<u64>,
        options: Option<&serde_json::Value>,
        obs: &mut [f32],
    ) -> EnvResult<Info> {
        EnvError::check_len("obs", self.obs_dim(), obs.len())?;
        let (o, info) = self.reset(seed, options)?;
        obs.copy_from_slice(o.as_ref());
        Ok(info)
    }

    fn step_into(&mut self, action: ActionRef<'_>, obs: &mut [f32]) -> EnvResult<StepOut> {
        EnvError::check_len("obs", self.obs_dim(), obs.len())?;
        let a = self.decode_action(action)?;
        let s = self.step(&a)?;
        obs.copy_from_slice(s.obs.as_ref());
        Ok(StepOut {
            reward: s.reward,
            terminated: s.terminated,
            truncated: s.truncated,
            info: s.info,
        })
    }

    fn obs_dim(&self) -> usize {
        self.observation_space().flat_dim()
    }

    fn dyn_observation_space(&self) -> &Space {
        self.observation_space()
    }

    fn dyn_action_space(&self) -> &Space {
        self.action_space()
    }

    fn dyn_needs_reset(&self) -> bool {
        self.needs_reset()
    }

    fn dyn_info_keys(&self) -> &'static [&'static str] {
        self.info_keys()
    }

    fn dyn_metadata(&self) -> EnvMetadata {
        self.metadata()
    }

    fn dyn_config_json(&self) -> serde_json::Value {
        self.config_json()
    }

    fn dyn_render_rgb(&mut self) -> EnvResult<RgbImage> {
        self.render_rgb()
    }
}
