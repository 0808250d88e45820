//! Double DQN: an online Q-network trained on uniform replay minibatches against a periodically
//! copied target network, the target action chosen by the online network (van Hasselt et al.
//! 2016), epsilon-greedy behaviour with a linear schedule, Huber loss, Adam.
//!
//! Rewards are multiplied by `reward_scale` before they are stored (default: 1 / the model's
//! largest reward magnitude on the model-backed env, so the goal reward is 1 and a -1 step
//! reward 1e-5; 1 elsewhere): with raw rewards the +100,000 goal swamps the step rewards and
//! the regression's scale (docs/policies.md).

use burn::module::Module as _;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::Device;
use serde::{Deserialize, Serialize};

use crate::env_facts::EnvFacts;
use crate::error::{Result, invalid};
use crate::learned::Greedy;
use crate::net::{
    Activation, Mlp, MlpShape, argmax, greedy_rows, host, load_optim, save_optim, tensor2,
};
use crate::normalise::BoundsScale;
use crate::policy_dir::{PolicyDir, PolicyFile, parse_section, to_value};
use crate::qlearn::linear_epsilon;
use crate::replay::{Replay, ReplayBatch};
use crate::rollout::Transitions;
use crate::train::{ActionsOut, Learner};
use mogt_mdp::seed::{Rng, rng_from_seed, substream};
use rand::Rng as _;

/// Default env steps of `--algo dqn`.
pub const DEFAULT_STEPS: u64 = 300_000;
/// Default envs of `--algo dqn`.
pub const DEFAULT_ENVS: usize = 16;
const ONLINE_FILE: &str = "online.bpk";
const TARGET_FILE: &str = "target.bpk";
const OPTIM_FILE: &str = "dqn_adam.bpk";

/// Hyper-parameters of DQN.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DqnConfig {
    /// Hidden layer widths. Default [64, 64].
    pub hidden: Vec<usize>,
    /// Adam learning rate at the start. Default 1e-3.
    pub lr: f64,
    /// Learning rate at the end (linear decay). Default 1e-4.
    pub lr_end: f64,
    /// Minibatch size. Default 128.
    pub batch: usize,
    /// Replay capacity (transitions). Default 100000.
    pub buffer: usize,
    /// Env steps before the first update. Default 2000.
    pub learning_starts: u64,
    /// Gradient steps per vector step. Default 1.
    pub gradient_steps: usize,
    /// Gradient steps between target-network copies. Default 250.
    pub target_every: u64,
    /// Exploration rate at the start. Default 1.0.
    pub epsilon_start: f64,
    /// Exploration rate after `epsilon_fraction` of training. Default 0.05.
    pub epsilon_end: f64,
    /// Fraction of training over which epsilon falls linearly. Default 0.3.
    pub epsilon_fraction: f64,
    /// Reward multiplier; 0 = 1 / the model's largest reward magnitude on the model-backed env,
    /// 1 elsewhere. Default 0.
    pub reward_scale: f64,
    /// Huber loss threshold (on scaled values). Default 1.0.
    pub huber_delta: f64,
    /// Seed of the weight initialisation stream (added to the run's seed). Default 0.
    pub init_seed: u64,
}

impl Default for DqnConfig {
    fn default() -> Self {
        Self {
            hidden: vec![64, 64],
            lr: 1e-3,
            lr_end: 1e-4,
            batch: 128,
            buffer: 100_000,
            learning_starts: 2_000,
            gradient_steps: 1,
            target_every: 250,
            epsilon_start: 1.0,
            epsilon_end: 0.05,
            epsilon_fraction: 0.3,
            reward_scale: 0.0,
            huber_delta: 1.0,
            init_seed: 0,
        }
    }
}

/// DQN's counters kept in `policy.json`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct DqnState {
    updates: u64,
    env_steps: u64,
    reward_scale: f64,
    shape: Option<MlpShape>,
    scale: Option<BoundsScale>,
}

/// The DQN learner.
pub struct DqnLearner {
    cfg: DqnConfig,
    gamma: f64,
    shape: MlpShape,
    scale: BoundsScale,
    reward_scale: f64,
    device: Device,
    plain: Device,
    online: Mlp,
    target: Mlp,
    optim: burn::optim::ModuleOptimizer,
    replay: Replay,
    batch: ReplayBatch,
    epsilon: f64,
    updates: u64,
    env_steps: u64,
    input: Vec<f32>,
}

crate::train::learner_debug!(DqnLearner);

impl DqnLearner {
    /// A fresh learner, or one resumed from `dir`.
    ///
    /// # Errors
    /// A Box-action env, bad hyper-parameters, a corrupt checkpoint.
    pub fn new(
        facts: &EnvFacts,
        hyper: &serde_json::Value,
        gamma: f64,
        _envs: usize,
        resume: Option<(&serde_json::Value, &PolicyDir)>,
    ) -> Result<Self> {
        let cfg: DqnConfig = parse_section("hyper", hyper)?;
        if cfg.batch == 0 || cfg.buffer == 0 || cfg.gradient_steps == 0 || cfg.target_every == 0 {
            return Err(invalid(
                "hyper",
                "batch, buffer, gradient_steps and target_every must be >= 1",
            ));
        }
        if !(cfg.lr > 0.0 && cfg.lr_end > 0.0) {
            return Err(invalid("hyper.lr", "lr and lr_end must be > 0"));
        }
        let actions = facts.discrete_actions("dqn")?;
        let shape = MlpShape {
            inputs: facts.obs_dim,
            hidden: cfg.hidden.clone(),
            outputs: actions,
            activation: Activation::Relu,
        };
        let plain = Device::flex();
        let device = plain.clone().autodiff();
        let reward_scale = if cfg.reward_scale > 0.0 {
            cfg.reward_scale
        } else {
            1.0 / facts.reward_bound.unwrap_or(1.0)
        };
        let scale = BoundsScale::of_space(&facts.obs_space, facts.obs_dim);
        let mut me = Self {
            gamma,
            online: shape.init(
                1.0,
                0,
                &mut rng_from_seed(substream(cfg.init_seed, 1)),
                &device,
            )?,
            target: shape.init(1.0, 0, &mut rng_from_seed(0), &plain)?,
            optim: AdamConfig::new().init(),
            replay: Replay::new(cfg.buffer, facts.obs_dim),
            batch: ReplayBatch::default(),
            epsilon: cfg.epsilon_start,
            updates: 0,
            env_steps: 0,
            input: Vec::new(),
            shape,
            scale,
            reward_scale,
            device,
            plain,
            cfg,
        };
        if let Some((state, dir)) = resume {
            let st: DqnState = parse_section("state", state)?;
            me.updates = st.updates;
            me.env_steps = st.env_steps;
            me.reward_scale = st.reward_scale;
            me.online = Mlp::load(&me.shape, dir, ONLINE_FILE, &me.device)?;
            me.target = Mlp::load(&me.shape, dir, TARGET_FILE, &me.plain)?;
            me.optim = load_optim(dir, OPTIM_FILE, AdamConfig::new().init())?;
        } else {
            me.target = me.online.valid();
        }
        Ok(me)
    }

    fn q_values(&mut self, net: &Mlp, obs: &[f32], device: &Device) -> Result<Vec<f32>> {
        self.input.clear();
        self.scale.apply_into(obs, &mut self.input);
        let rows = obs.len() / self.shape.inputs.max(1);
        host(net.forward(
            tensor2(self.input.clone(), rows, self.shape.inputs, device),
            self.shape.activation,
        ))
    }

    /// Q-values `[N x A]` of raw observations by the online (`target` false) or target network.
    ///
    /// # Errors
    /// burn failures.
    pub fn q(&mut self, obs: &[f32], target: bool) -> Result<Vec<f32>> {
        let net = if target {
            self.target.clone()
        } else {
            self.online.valid()
        };
        self.q_values(&net, obs, &self.plain.clone())
    }

    /// Transitions in the replay buffer.
    #[must_use]
    pub fn replay_len(&self) -> usize {
        self.replay.len()
    }

    /// Gradient steps made.
    #[must_use]
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// One gradient step on a replay minibatch; returns the loss.
    fn update(&mut self, lr: f64, rng: &mut Rng) -> Result<f64> {
        let (b, a_n) = (self.cfg.batch, self.shape.outputs);
        self.replay.sample(b, rng, &mut self.batch);
        let b = self.batch.act.len();
        // Double DQN: the online net picks a', the target net values it.
        let online_now = self.online.valid();
        let next_batch = std::mem::take(&mut self.batch.next);
        let q_next_online = self.q_values(&online_now, &next_batch, &self.plain.clone())?;
        let target = self.target.clone();
        let q_next_target = self.q_values(&target, &next_batch, &self.plain.clone())?;
        self.batch.next = next_batch;
        let mut y = Vec::with_capacity(b);
        let mut mask = vec![0f32; b * a_n];
        for i in 0..b {
            let row = i * a_n..(i + 1) * a_n;
            let a2 = argmax(&q_next_online[row.clone()]);
            let boot = if self.batch.term[i] {
                0.0
            } else {
                q_next_target[i * a_n + a2]
            };
            y.push(self.batch.rew[i] + self.gamma as f32 * boot);
            mask[i * a_n + self.batch.act[i] as usize] = 1.0;
        }
        self.input.clear();
        self.scale.apply_into(&self.batch.obs, &mut self.input);
        let x = tensor2(self.input.clone(), b, self.shape.inputs, &self.device);
        let q = self.online.forward(x, self.shape.activation);
        let q_sa = (q * tensor2(mask, b, a_n, &self.device)).sum_dim(1);
        let diff = q_sa - tensor2(y, b, 1, &self.device);
        // Huber: quadratic within delta, linear beyond.
        let d = self.cfg.huber_delta as f32;
        let abs = diff.clone().abs();
        let quad = abs.clone().clamp_max(d);
        let loss = (quad.clone() * quad.clone() * 0.5 + (abs - quad) * d).mean();
        let value = f64::from(loss.clone().into_scalar::<f32>());
        let grads = GradientsParams::from_grads(loss.backward(), &self.online);
        let online = std::mem::replace(&mut self.online, online_now.clone());
        self.online = self.optim.step(lr, online, grads);
        self.updates += 1;
        if self.updates % self.cfg.target_every == 0 {
            self.target = self.online.valid();
        }
        Ok(value)
    }
}

impl Learner for DqnLearner {
    fn act(&mut self, obs: &[f32], rng: &mut Rng, out: ActionsOut<'_>) -> Result<()> {
        let actions = out.discrete;
        let a_n = self.shape.outputs;
        let net = self.online.valid();
        let q = self.q_values(&net, obs, &self.plain.clone())?;
        for (i, a) in actions.iter_mut().enumerate() {
            *a = if rng.random::<f64>() < self.epsilon {
                rng.random_range(0..a_n) as i64
            } else {
                argmax(&q[i * a_n..(i + 1) * a_n]) as i64
            };
        }
        Ok(())
    }

    fn learn(&mut self, t: &Transitions<'_>, progress: f64, rng: &mut Rng) -> Result<Option<f64>> {
        let d = self.shape.inputs;
        for i in 0..t.actions.len() {
            self.replay.push(
                &t.obs[i * d..(i + 1) * d],
                t.actions[i],
                (t.rewards[i] * self.reward_scale) as f32,
                &t.next_obs[i * d..(i + 1) * d],
                t.terminated[i],
            );
        }
        self.env_steps += t.actions.len() as u64;
        self.epsilon = linear_epsilon(
            self.cfg.epsilon_start,
            self.cfg.epsilon_end,
            self.cfg.epsilon_fraction,
            progress,
        );
        if self.env_steps < self.cfg.learning_starts {
            return Ok(None);
        }
        let lr = self.cfg.lr + (self.cfg.lr_end - self.cfg.lr) * progress.clamp(0.0, 1.0);
        let mut sum = 0.0;
        for _ in 0..self.cfg.gradient_steps {
            sum += self.update(lr, rng)?;
        }
        Ok(Some(sum / self.cfg.gradient_steps as f64))
    }

    fn save(&self, dir: &PolicyDir) -> Result<serde_json::Value> {
        dir.write_bytes(ONLINE_FILE, &self.online.valid().to_bytes()?)?;
        dir.write_bytes(TARGET_FILE, &self.target.to_bytes()?)?;
        save_optim(dir, OPTIM_FILE, &self.optim)?;
        Ok(to_value(&DqnState {
            updates: self.updates,
            env_steps: self.env_steps,
            reward_scale: self.reward_scale,
            shape: Some(self.shape.clone()),
            scale: Some(self.scale.clone()),
        }))
    }

    fn hyper(&self) -> serde_json::Value {
        to_value(&self.cfg)
    }
}

/// The greedy Q-network of a DQN POLICY_DIR.
struct DqnGreedy {
    net: Mlp,
    shape: MlpShape,
    scale: BoundsScale,
    device: Device,
}

impl Greedy for DqnGreedy {
    fn greedy(&self, obs: &[f32], out: &mut [i64]) -> Result<()> {
        let mut input = Vec::with_capacity(obs.len());
        self.scale.apply_into(obs, &mut input);
        greedy_rows(&self.net, &self.shape, input, &self.device, out)
    }
}

/// Loads the online network of a DQN POLICY_DIR for greedy acting.
///
/// # Errors
/// Missing files or a network of another shape.
pub fn load_greedy(file: &PolicyFile, dir: &PolicyDir) -> Result<Box<dyn Greedy>> {
    let st: DqnState = parse_section("state", &file.state)?;
    let (shape, scale) = st.shape.zip(st.scale).ok_or_else(|| {
        invalid(
            "state.shape",
            "missing: the directory holds no DQN checkpoint",
        )
    })?;
    let device = Device::flex();
    let net = Mlp::load(&shape, dir, ONLINE_FILE, &device)?;
    Ok(Box::new(DqnGreedy {
        net,
        shape,
        scale,
        device,
    }))
}
