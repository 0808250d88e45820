//! `DynVecEnv`: an object-safe vector env with type-erased actions (what `registry::make_vec`
//! returns and the Python `VectorEnv` wraps). One virtual call steps all envs; the inner loop is
//! monomorphised.

use super::{AutoresetMode, BatchMut, SeedSpec, VecBuffers, VecEnv, VecEnvConfig};
use crate::api::{Env, EnvError, EnvMetadata, EnvResult, RgbImage, Space};

/// A type-erased vector env writing into caller-visible struct-of-arrays buffers.
pub trait DynVecEnv: Send {
    /// Number of envs N.
    fn num_envs(&self) -> usize;
    /// Flat observation length D of one env.
    fn obs_dim(&self) -> usize;
    /// The observation space of one env.
    fn single_observation_space(&self) -> &Space;
    /// The action space of one env.
    fn single_action_space(&self) -> &Space;
    /// The info schema (K keys).
    fn info_keys(&self) -> &'static [&'static str];
    /// The autoreset mode.
    fn autoreset_mode(&self) -> AutoresetMode;
    /// Metadata of the sub-envs.
    fn metadata(&self) -> EnvMetadata;
    /// The env config (shared by all sub-envs), to rebuild it.
    fn env_config_json(&self) -> serde_json::Value;
    /// The vector-env settings.
    fn vec_config(&self) -> &VecEnvConfig;
    /// Switches serial / parallel stepping (a forked child must use `Serial`: rayon's pool
    /// threads do not survive `fork`).
    fn set_parallelism(&mut self, parallelism: super::Parallelism);
    /// Resets the masked envs (all if `None`) into `out`; unmasked rows are untouched.
    fn reset_into(
        &mut self,
        seeds: SeedSpec<'_>,
        mask: Option<&[bool]>,
        options: Option<&serde_json::Value>,
        out: BatchMut<'_>,
    ) -> EnvResult<()>;
    /// Steps all envs with type-erased actions into `out`; on any invalid action nothing moves.
    fn step_into(&mut self, actions: super::ActionBatch<'_>, out: BatchMut<'_>) -> EnvResult<()>;
    /// Resets into the owned buffers (see [`DynVecEnv::buffers`]).
    fn reset_owned(
        &mut self,
        seeds: SeedSpec<'_>,
        mask: Option<&[bool]>,
        options: Option<&serde_json::Value>,
    ) -> EnvResult<()>;
    /// Steps into the owned buffers.
    fn step_owned(&mut self, actions: super::ActionBatch<'_>) -> EnvResult<()>;
    /// The owned buffers.
    fn buffers(&self) -> &VecBuffers;
    /// Renders sub-env `index`.
    fn render_rgb(&mut self, index: usize) -> EnvResult<RgbImage>;
}

impl<E: Env + 'static> VecEnv<E> {
    /// Decodes a type-erased batch into the reusable action scratch buffer.
    fn decode_batch(&mut self, actions: super::ActionBatch<'_>) -> EnvResult<Vec<E::Action>> {
        let n = self.slots.len();
        if actions.len() != Some(n) {
            return Err(EnvError::BufferSize {
                name: "actions",
                expected: n,
                got: actions.len().unwrap_or(usize::MAX),
            });
        }
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.clear();
        for (i, slot) in self.slots.iter().enumerate() {
            match slot.env.decode_action(actions.get(i)) {
                Ok(a) => scratch.push(a),
                Err(e) => {
                    self.scratch = scratch;
                    return Err(e.in_env(i));
                }
            }
        }
        Ok(scratch)
    }
}

impl<E: Env + 'static> DynVecEnv for VecEnv<E> {
    fn num_envs(&self) -> usize {
        VecEnv::num_envs(self)
    }

    fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    fn single_observation_space(&self) -> &Space {
        self.slots[0].env.observation_space()
    }

    fn single_action_space(&self) -> &Space {
        self.slots[0].env.action_space()
    }

    fn info_keys(&self) -> &'static [&'static str] {
        self.info_keys
    }

    fn autoreset_mode(&self) -> AutoresetMode {
        self.cfg.autoreset
    }

    fn metadata(&self) -> EnvMetadata {
        self.slots[0].env.metadata()
    }

    fn env_config_json(&self) -> serde_json::Value {
        self.slots[0].env.config_json()
    }

    fn vec_config(&self) -> &VecEnvConfig {
        &self.cfg
    }

    fn set_parallelism(&mut self, parallelism: super::Parallelism) {
        VecEnv::set_parallelism(self, parallelism);
    }

    fn reset_into(
        &mut self,
        seeds: SeedSpec<'_>,
        mask: Option<&[bool]>,
        options: Option<&serde_json::Value>,
        out: BatchMut<'_>,
    ) -> EnvResult<()> {
        VecEnv::reset_into(self, seeds, mask, options, out)
    }

    fn step_into(&mut self, actions: super::ActionBatch<'_>, out: BatchMut<'_>) -> EnvResult<()> {
        let scratch = self.decode_batch(actions)?;
        let r = self.step_decoded(&scratch, Some(out));
        self.scratch = scratch;
        r
    }

    fn reset_owned(
        &mut self,
        seeds: SeedSpec<'_>,
        mask: Option<&[bool]>,
        options: Option<&serde_json::Value>,
    ) -> EnvResult<()> {
        VecEnv::reset(self, seeds, mask, options)
    }

    fn step_owned(&mut self, actions: super::ActionBatch<'_>) -> EnvResult<()> {
        let scratch = self.decode_batch(actions)?;
        let r = self.step_decoded(&scratch, None);
        self.scratch = scratch;
        r
    }

    fn buffers(&self) -> &VecBuffers {
        &self.bufs
    }

    fn render_rgb(&mut self, index: usize) -> EnvResult<RgbImage> {
        let n = self.slots.len();
        self.env_mut(index)
            .ok_or_else(|| {
                EnvError::config("index", format!("render index {index} >= num_envs {n}"))
            })?
            .render_rgb()
    }
}

/// Boxes a vector env over `envs` as a [`DynVecEnv`].
pub fn make_vec_from_envs<E: Env + 'static>(
    envs: Vec<E>,
    cfg: VecEnvConfig,
) -> EnvResult<Box<dyn DynVecEnv>> {
    Ok(Box::new(VecEnv::new(envs, cfg)?))
}
