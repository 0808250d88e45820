//! PPO with the clipped surrogate objective (Schulman et al. 2017): an actor (logits of a
//! Discrete env, or the mean of a diagonal Gaussian with a learned log standard deviation for a
//! Box env: `head.rs`) and a critic (value), both tanh MLPs; rollouts of `n_steps` vector steps;
//! GAE; several epochs of shuffled minibatches with per-minibatch advantage normalisation;
//! running observation normalisation and reward scaling by the running standard deviation of
//! the discounted return (SB3's `VecNormalize`, which the goal reward makes necessary:
//! docs/policies.md). A truncated episode's final value is folded into its last reward.

use burn::module::Module;
use burn::optim::grad_clipping::GradientClippingConfig;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::Device;
use rand::seq::SliceRandom as _;

use crate::env_facts::EnvFacts;
use crate::error::{Result, invalid, model_err};
use crate::gae::gae;
use crate::net::{Activation, MlpShape, host, load_optim, save_optim, tensor2};
use crate::normalise::RunningNorm;
use crate::policy_dir::{PolicyDir, parse_section, to_value};
use crate::rollout::Transitions;
use crate::train::{ActionsOut, Learner};
use mogt_mdp::seed::{Rng, rng_from_seed, substream};

mod config;
mod greedy;
mod head;
mod net;
pub use config::PpoConfig;
pub use greedy::load_greedy;
pub use head::BoxBounds;
use head::{categorical_logp_entropy, gaussian_logp_entropy, sample_categorical, sample_gaussian};
pub use net::ActorCritic;
use net::{CRITIC_IDS, NET_FILE, PpoState, action_head, load_net, log_std_param, parse_state};

/// Default env steps of `--algo ppo`.
pub const DEFAULT_STEPS: u64 = 500_000;
/// Default envs of `--algo ppo`.
pub const DEFAULT_ENVS: usize = 16;
const OPTIM_FILE: &str = "ppo_adam.bpk";

/// One rollout's storage, `[T x N]` row-major by step (allocated once).
#[derive(Debug, Default)]
struct Buffer {
    obs: Vec<f32>,
    act: Vec<i64>,
    /// `[T x N x A]` raw (unclipped) Gaussian actions.
    act_c: Vec<f32>,
    logp: Vec<f32>,
    value: Vec<f32>,
    rew: Vec<f32>,
    done: Vec<bool>,
    adv: Vec<f32>,
    ret: Vec<f32>,
    steps: usize,
}

/// The PPO learner.
pub struct PpoLearner {
    cfg: PpoConfig,
    gamma: f64,
    n: usize,
    d: usize,
    /// Actor outputs: the number of actions, or the Box width.
    a_n: usize,
    device: Device,
    plain: Device,
    net: ActorCritic,
    optim: burn::optim::ModuleOptimizer,
    obs_norm: Option<RunningNorm>,
    ret_norm: RunningNorm,
    disc_ret: Vec<f64>,
    buf: Buffer,
    /// Normalised observations of the last `act` (`[N x D]`).
    last_obs: Vec<f32>,
    last_logp: Vec<f32>,
    last_value: Vec<f32>,
    /// Raw Gaussian actions of the last `act` (`[N x A]`).
    last_act_c: Vec<f32>,
    updates: u64,
    state: PpoState,
}

crate::train::learner_debug!(PpoLearner);

impl PpoLearner {
    /// A fresh learner, or one resumed from `dir`.
    ///
    /// # Errors
    /// An action space that is neither Discrete nor a Box, bad hyper-parameters, a corrupt
    /// checkpoint.
    pub fn new(
        facts: &EnvFacts,
        hyper: &serde_json::Value,
        gamma: f64,
        envs: usize,
        resume: Option<(&serde_json::Value, &PolicyDir)>,
    ) -> Result<Self> {
        let cfg: PpoConfig = parse_section("hyper", hyper)?;
        if cfg.n_steps == 0 || cfg.epochs == 0 || cfg.minibatch == 0 {
            return Err(invalid(
                "hyper",
                "n_steps, epochs and minibatch must be >= 1",
            ));
        }
        if !(cfg.lr > 0.0 && cfg.clip > 0.0 && (0.0..=1.0).contains(&cfg.gae_lambda)) {
            return Err(invalid(
                "hyper",
                "lr and clip must be > 0, gae_lambda in [0, 1]",
            ));
        }
        let gaussian = action_head(facts)?;
        let a_n = match &gaussian {
            Some(b) => b.width(),
            None => facts.discrete_actions("ppo")?,
        };
        if !cfg.log_std_init.is_finite() {
            return Err(invalid("hyper.log_std_init", "must be a finite number"));
        }
        let d = facts.obs_dim;
        let shape = |outputs| MlpShape {
            inputs: d,
            hidden: cfg.hidden.clone(),
            outputs,
            activation: Activation::Tanh,
        };
        let plain = Device::flex();
        let device = plain.clone().autodiff();
        let mut rng = rng_from_seed(substream(cfg.init_seed, 2));
        let (actor_shape, critic_shape) = (shape(a_n), shape(1));
        let net = ActorCritic {
            actor: actor_shape.init(0.01, 0, &mut rng, &device)?,
            critic: critic_shape.init(1.0, CRITIC_IDS, &mut rng, &device)?,
            log_std: gaussian
                .as_ref()
                .map(|b| log_std_param(vec![cfg.log_std_init as f32; b.width()], &device)),
        };
        let clip = cfg.norm_clip;
        let state = PpoState {
            actor: actor_shape,
            critic: critic_shape,
            obs_norm: cfg.normalise_obs.then(|| RunningNorm::new(d, clip)),
            ret_norm: RunningNorm::new(1, clip),
            updates: 0,
            gaussian,
        };
        let optim = AdamConfig::new()
            .with_epsilon(1e-5)
            .with_grad_clipping(Some(GradientClippingConfig::Norm(cfg.max_grad_norm as f32)))
            .init();
        let mut me = Self {
            gamma,
            n: envs,
            d,
            a_n,
            device,
            plain,
            net,
            optim,
            obs_norm: state.obs_norm.clone(),
            ret_norm: state.ret_norm.clone(),
            disc_ret: vec![0.0; envs],
            buf: Buffer::default(),
            last_obs: Vec::new(),
            last_logp: vec![0.0; envs],
            last_value: vec![0.0; envs],
            last_act_c: vec![0.0; envs * a_n],
            updates: 0,
            state,
            cfg,
        };
        if let Some((state, dir)) = resume {
            let st = parse_state(state)?;
            if st.gaussian != me.state.gaussian || st.actor.outputs != a_n {
                return Err(invalid(
                    "state",
                    "the checkpoint's action head does not match the env's action space",
                ));
            }
            me.net = load_net(&st, dir, &me.device)?;
            me.optim = load_optim(dir, OPTIM_FILE, me.optim)?;
            me.obs_norm = st.obs_norm.clone();
            me.ret_norm = st.ret_norm.clone();
            me.updates = st.updates;
            me.state = st;
        }
        Ok(me)
    }

    fn normalise(&self, obs: &[f32], out: &mut Vec<f32>) {
        out.clear();
        match &self.obs_norm {
            Some(n) => n.apply_into(obs, out),
            None => out.extend_from_slice(obs),
        }
    }

    /// Values of normalised observation rows (plain device).
    fn values(&self, net: &ActorCritic, x: &[f32]) -> Result<Vec<f32>> {
        let rows = x.len() / self.d;
        host(net.critic.forward(
            tensor2(x.to_vec(), rows, self.d, &self.plain),
            Activation::Tanh,
        ))
    }

    /// The PPO update on a full rollout; returns the mean loss.
    fn update(&mut self, rng: &mut Rng, progress: f64) -> Result<f64> {
        let total = self.buf.logp.len();
        let (d, a_n) = (self.d, self.a_n);
        let lr = self.cfg.lr * (1.0 - progress).max(0.02);
        let mut order: Vec<usize> = (0..total).collect();
        let (mut loss_sum, mut count) = (0.0, 0usize);
        let mb = self.cfg.minibatch.min(total).max(1);
        let (mut x, mut mask, mut old_logp, mut adv, mut ret) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for _ in 0..self.cfg.epochs {
            order.shuffle(rng);
            for idx in order.chunks(mb) {
                let b = idx.len();
                x.clear();
                mask.clear();
                old_logp.clear();
                adv.clear();
                ret.clear();
                for (r, &k) in idx.iter().enumerate() {
                    x.extend_from_slice(&self.buf.obs[k * d..(k + 1) * d]);
                    if self.state.gaussian.is_some() {
                        mask.extend_from_slice(&self.buf.act_c[k * a_n..(k + 1) * a_n]);
                    } else {
                        mask.resize((r + 1) * a_n, 0f32);
                        mask[r * a_n + self.buf.act[k] as usize] = 1.0;
                    }
                    old_logp.push(self.buf.logp[k]);
                    adv.push(self.buf.adv[k]);
                    ret.push(self.buf.ret[k]);
                }
                let mean = adv.iter().sum::<f32>() / b as f32;
                let std =
                    (adv.iter().map(|a| (a - mean) * (a - mean)).sum::<f32>() / b as f32).sqrt();
                for a in &mut adv {
                    *a = (*a - mean) / (std + 1e-8);
                }
                let dev = &self.device;
                let xt = tensor2(x.clone(), b, d, dev);
                let out = self.net.actor.forward(xt.clone(), Activation::Tanh);
                // `mask`: one-hot actions (Discrete) or the raw Gaussian actions (Box).
                let taken = tensor2(mask.clone(), b, a_n, dev);
                let (logp, entropy) = match &self.net.log_std {
                    Some(ls) => gaussian_logp_entropy(out, ls.val(), taken),
                    None => categorical_logp_entropy(out, taken),
                };
                let ratio = (logp - tensor2(old_logp.clone(), b, 1, dev)).exp();
                let advt = tensor2(adv.clone(), b, 1, dev);
                let c = self.cfg.clip as f32;
                let surr =
                    (ratio.clone() * advt.clone()).min_pair(ratio.clamp(1.0 - c, 1.0 + c) * advt);
                let v = self.net.critic.forward(xt, Activation::Tanh);
                let verr = v - tensor2(ret.clone(), b, 1, dev);
                let loss = surr.mean().neg()
                    + (verr.clone() * verr).mean() * self.cfg.vf_coef as f32
                    - entropy * self.cfg.ent_coef as f32;
                loss_sum += f64::from(loss.clone().into_scalar::<f32>());
                count += 1;
                let grads = GradientsParams::from_grads(loss.backward(), &self.net);
                self.net = self.optim.step(lr, self.net.clone(), grads);
            }
        }
        self.updates += 1;
        Ok(loss_sum / count.max(1) as f64)
    }
}

impl Learner for PpoLearner {
    fn act(&mut self, obs: &[f32], rng: &mut Rng, out: ActionsOut<'_>) -> Result<()> {
        if let Some(n) = &mut self.obs_norm {
            n.update(obs);
        }
        let mut x = std::mem::take(&mut self.last_obs);
        self.normalise(obs, &mut x);
        let net = self.net.valid();
        let (rows, a_n) = (obs.len() / self.d, self.a_n);
        let head = host(net.actor.forward(
            tensor2(x.clone(), rows, self.d, &self.plain),
            Activation::Tanh,
        ))?;
        let values = self.values(&net, &x)?;
        self.last_value[..rows].copy_from_slice(&values[..rows]);
        match (&net.log_std, &self.state.gaussian) {
            (Some(ls), Some(bounds)) => {
                let log_std = host(ls.val())?;
                for i in 0..rows {
                    let raw = &mut self.last_act_c[i * a_n..(i + 1) * a_n];
                    let mean = &head[i * a_n..(i + 1) * a_n];
                    self.last_logp[i] = sample_gaussian(mean, &log_std, rng, raw);
                    bounds.clip_into(raw, &mut out.continuous[i * a_n..(i + 1) * a_n]);
                }
            }
            _ => {
                let mut probs = vec![0f32; a_n];
                for (i, a) in out.discrete.iter_mut().enumerate().take(rows) {
                    let logits = &head[i * a_n..(i + 1) * a_n];
                    let (pick, logp) = sample_categorical(logits, &mut probs, rng);
                    *a = pick as i64;
                    self.last_logp[i] = logp;
                }
            }
        }
        self.last_obs = x;
        Ok(())
    }

    fn learn(&mut self, t: &Transitions<'_>, progress: f64, rng: &mut Rng) -> Result<Option<f64>> {
        let n = self.n;
        // Reward scale: the running std of the discounted return (reset at episode ends).
        for i in 0..n {
            self.disc_ret[i] = self.disc_ret[i] * self.gamma + t.rewards[i];
        }
        if self.cfg.normalise_reward {
            self.ret_norm.update_scalars(&self.disc_ret);
        }
        let scale = if self.cfg.normalise_reward {
            self.ret_norm.std(0)
        } else {
            1.0
        };
        let clip = self.cfg.norm_clip;
        // Truncated episodes: fold gamma V(final obs) into the last reward.
        let trunc: Vec<usize> = (0..n)
            .filter(|&i| t.truncated[i] && !t.terminated[i])
            .collect();
        let mut boot = vec![0f32; n];
        if !trunc.is_empty() {
            let mut raw = Vec::with_capacity(trunc.len() * self.d);
            for &i in &trunc {
                raw.extend_from_slice(&t.next_obs[i * self.d..(i + 1) * self.d]);
            }
            let mut x = Vec::new();
            self.normalise(&raw, &mut x);
            let v = self.values(&self.net.valid(), &x)?;
            for (j, &i) in trunc.iter().enumerate() {
                boot[i] = self.gamma as f32 * v[j];
            }
        }
        let b = &mut self.buf;
        b.obs.extend_from_slice(&self.last_obs);
        if self.state.gaussian.is_some() {
            b.act_c.extend_from_slice(&self.last_act_c);
        } else {
            b.act.extend_from_slice(t.actions);
        }
        b.logp.extend_from_slice(&self.last_logp);
        b.value.extend_from_slice(&self.last_value);
        for i in 0..n {
            let r = (t.rewards[i] / scale).clamp(-clip, clip) as f32;
            b.rew.push(r + boot[i]);
            let done = t.terminated[i] || t.truncated[i];
            b.done.push(done);
            if done {
                self.disc_ret[i] = 0.0;
            }
        }
        b.steps += 1;
        if b.steps < self.cfg.n_steps {
            return Ok(None);
        }
        // The value of each env's current observation bootstraps the rollout's end (unused,
        // through `done`, where the last step ended an episode).
        let mut x = Vec::new();
        self.normalise(t.next_obs, &mut x);
        let last = self.values(&self.net.valid(), &x)?;
        let len = self.buf.rew.len();
        self.buf.adv.resize(len, 0.0);
        self.buf.ret.resize(len, 0.0);
        gae(
            &self.buf.rew,
            &self.buf.value,
            &self.buf.done,
            &last,
            n,
            self.gamma as f32,
            self.cfg.gae_lambda as f32,
            &mut self.buf.adv,
            &mut self.buf.ret,
        );
        let loss = self.update(rng, progress)?;
        let b = &mut self.buf;
        for v in [
            &mut b.obs,
            &mut b.logp,
            &mut b.value,
            &mut b.rew,
            &mut b.adv,
            &mut b.ret,
        ] {
            v.clear();
        }
        b.act.clear();
        b.act_c.clear();
        b.done.clear();
        b.steps = 0;
        Ok(Some(loss))
    }

    fn save(&self, dir: &PolicyDir) -> Result<serde_json::Value> {
        let bytes = self
            .net
            .valid()
            .into_record()
            .into_bytes()
            .map_err(|e| model_err(NET_FILE, e))?;
        dir.write_bytes(NET_FILE, &bytes)?;
        save_optim(dir, OPTIM_FILE, &self.optim)?;
        let mut st = self.state.clone();
        st.obs_norm = self.obs_norm.clone();
        st.ret_norm = self.ret_norm.clone();
        st.updates = self.updates;
        Ok(to_value(&st))
    }

    fn hyper(&self) -> serde_json::Value {
        to_value(&self.cfg)
    }

    fn action_width(&self) -> usize {
        self.state.gaussian.as_ref().map_or(0, BoxBounds::width)
    }
}
