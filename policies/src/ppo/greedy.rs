//! The greedy (and sampling) actor of a loaded PPO POLICY_DIR.

use burn::tensor::Device;

use super::head::{BoxBounds, sample_categorical, sample_gaussian};
use super::net::{load_net, parse_state};
use crate::error::{Result, invalid};
use crate::learned::Greedy;
use crate::net::{Activation, Mlp, MlpShape, greedy_rows, host, tensor2};
use crate::normalise::RunningNorm;
use crate::policy_dir::{PolicyDir, PolicyFile};
use crate::train::ActionsOut;
use mogt_mdp::seed::Rng;

/// The greedy actor of a PPO POLICY_DIR: the argmax of the logits (Discrete) or the Gaussian's
/// mean clipped to the bounds (Box).
struct PpoGreedy {
    actor: Mlp,
    obs_norm: Option<RunningNorm>,
    shape: MlpShape,
    gaussian: Option<BoxBounds>,
    /// The Gaussian head's log standard deviations (empty for a Discrete env).
    log_std: Vec<f32>,
    device: Device,
}

impl PpoGreedy {
    fn normalised(&self, obs: &[f32]) -> Vec<f32> {
        let mut x = Vec::with_capacity(obs.len());
        match &self.obs_norm {
            Some(n) => n.apply_into(obs, &mut x),
            None => x.extend_from_slice(obs),
        }
        x
    }
}

impl Greedy for PpoGreedy {
    fn greedy(&self, obs: &[f32], out: &mut [i64]) -> Result<()> {
        if self.gaussian.is_some() {
            return Err(invalid(
                "policy",
                "a PPO policy of a Box env gives continuous actions (greedy_box)",
            ));
        }
        greedy_rows(
            &self.actor,
            &self.shape,
            self.normalised(obs),
            &self.device,
            out,
        )
    }

    fn action_width(&self) -> usize {
        self.gaussian.as_ref().map_or(0, BoxBounds::width)
    }

    fn greedy_box(&self, obs: &[f32], out: &mut [f32]) -> Result<()> {
        let Some(bounds) = &self.gaussian else {
            return Err(invalid(
                "policy",
                "a PPO policy of a Discrete env gives discrete actions (greedy)",
            ));
        };
        let rows = out.len() / bounds.width().max(1);
        let mean = host(self.actor.forward(
            tensor2(self.normalised(obs), rows, self.shape.inputs, &self.device),
            Activation::Tanh,
        ))?;
        bounds.clip_into(&mean, out);
        Ok(())
    }

    fn sample(&self, obs: &[f32], rng: &mut Rng, out: ActionsOut<'_>) -> Result<()> {
        let a_n = self.shape.outputs;
        let rows = obs.len() / self.shape.inputs.max(1);
        let head = host(self.actor.forward(
            tensor2(self.normalised(obs), rows, self.shape.inputs, &self.device),
            Activation::Tanh,
        ))?;
        match &self.gaussian {
            Some(bounds) => {
                let mut raw = vec![0f32; a_n];
                for (i, o) in out.continuous.chunks_mut(a_n).enumerate().take(rows) {
                    sample_gaussian(&head[i * a_n..(i + 1) * a_n], &self.log_std, rng, &mut raw);
                    bounds.clip_into(&raw, o);
                }
            }
            None => {
                let mut probs = vec![0f32; a_n];
                for (i, a) in out.discrete.iter_mut().enumerate().take(rows) {
                    *a =
                        sample_categorical(&head[i * a_n..(i + 1) * a_n], &mut probs, rng).0 as i64;
                }
            }
        }
        Ok(())
    }
}

/// Loads the actor of a PPO POLICY_DIR for greedy acting.
///
/// # Errors
/// Missing files or a network of another shape.
pub fn load_greedy(file: &PolicyFile, dir: &PolicyDir) -> Result<Box<dyn Greedy>> {
    let st = parse_state(&file.state)?;
    let device = Device::flex();
    let net = load_net(&st, dir, &device)?;
    let log_std = match &net.log_std {
        Some(ls) => host(ls.val())?,
        None => Vec::new(),
    };
    Ok(Box::new(PpoGreedy {
        actor: net.actor,
        obs_norm: st.obs_norm,
        shape: st.actor,
        gaussian: st.gaussian,
        log_std,
        device,
    }))
}
