//! PPO's hyper-parameters (`--hyper` names and defaults).

use serde::{Deserialize, Serialize};

/// Hyper-parameters of PPO.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Hidden layer widths of the actor and of the critic. Default [64, 64].
    pub hidden: Vec<usize>,
    /// Vector steps per rollout. Default 64.
    pub n_steps: usize,
    /// Passes over each rollout. Default 4.
    pub epochs: usize,
    /// Minibatch size (transitions). Default 256.
    pub minibatch: usize,
    /// Adam learning rate at the start (linear decay to 0). Default 1e-3.
    pub lr: f64,
    /// GAE lambda. Default 0.95.
    pub gae_lambda: f64,
    /// Clipping range of the probability ratio. Default 0.2.
    pub clip: f64,
    /// Value-loss weight. Default 0.5.
    pub vf_coef: f64,
    /// Entropy bonus weight. Default 0.0.
    pub ent_coef: f64,
    /// Gradient-norm clip. Default 0.5.
    pub max_grad_norm: f64,
    /// Normalise observations with running statistics. Default true.
    pub normalise_obs: bool,
    /// Scale rewards by the running std of the discounted return. Default true.
    pub normalise_reward: bool,
    /// Clip of normalised observations and rewards. Default 10.
    pub norm_clip: f64,
    /// Seed of the weight initialisation stream. Default 0.
    pub init_seed: u64,
    /// Initial log standard deviation of the Gaussian head (Box envs). Default 0.
    pub log_std_init: f64,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            hidden: vec![64, 64],
            n_steps: 64,
            epochs: 4,
            minibatch: 256,
            lr: 1e-3,
            gae_lambda: 0.95,
            clip: 0.2,
            vf_coef: 0.5,
            ent_coef: 0.0,
            max_grad_norm: 0.5,
            normalise_obs: true,
            normalise_reward: true,
            norm_clip: 10.0,
            init_seed: 0,
            log_std_init: 0.0,
        }
    }
}
