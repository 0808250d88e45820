//! The training driver shared by every algorithm: steps a [`Rollout`], hands each vector step
//! to the learner, logs the curve, writes checkpoints and resumes from them.
//!
//! Randomness: the learner's draws at vector step j come from `rng_from_seed(substream(seed',
//! j))` (seed' a fixed function of the root seed), so they do not depend on what came before
//! and a resumed run needs no saved generator state. On resumption the envs are re-seeded
//! from (seed, steps done) and, for the network learners, the replay buffer and Adam's moments
//! start empty: a resumed run is reproducible but not bit-identical to an uninterrupted one.

use std::time::Instant;

use mogt_mdp::seed::{Rng, rng_from_seed, substream};

use crate::env_facts::EnvFacts;
use crate::error::{Result, invalid};
use crate::policy_dir::{Algo, FORMAT, PolicyDir, PolicyFile};
use crate::rollout::{Curve, EpisodeWindow, Rollout, Transitions};
use crate::{dqn, ppo, qlearn};

/// What every learner does during training.
pub trait Learner {
    /// Chooses the actions of `[N x D]` observations `obs` (exploring) into `out`.
    ///
    /// # Errors
    /// burn failures.
    fn act(&mut self, obs: &[f32], rng: &mut Rng, out: ActionsOut<'_>) -> Result<()>;
    /// Learns from one vector step; `progress` is the fraction of training done. Returns the
    /// mean loss of the updates it made, if any.
    ///
    /// # Errors
    /// burn failures.
    fn learn(&mut self, t: &Transitions<'_>, progress: f64, rng: &mut Rng) -> Result<Option<f64>>;
    /// Writes the parameter files into `dir` and returns the rest of the state for
    /// `policy.json`.
    ///
    /// # Errors
    /// I/O errors.
    fn save(&self, dir: &PolicyDir) -> Result<serde_json::Value>;
    /// The hyper-parameters (for `policy.json`).
    fn hyper(&self) -> serde_json::Value;
    /// Continuous action width (0 for discrete actions).
    fn action_width(&self) -> usize {
        0
    }
}

/// Where [`Learner::act`] writes the actions of one vector step.
#[derive(Debug)]
pub struct ActionsOut<'a> {
    /// `discrete[i]`: env i's action for a discrete env.
    pub discrete: &'a mut [i64],
    /// `continuous[i * A..(i + 1) * A]`: env i's action for a Box env of width A.
    pub continuous: &'a mut [f32],
}

/// `impl Debug` for a learner: its config and update count (its networks are not printable).
macro_rules! learner_debug {
    ($ty:ident) => {
        impl std::fmt::Debug for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.debug_struct(stringify!($ty))
                    .field("cfg", &self.cfg)
                    .field("updates", &self.updates)
                    .finish_non_exhaustive()
            }
        }
    };
}
pub(crate) use learner_debug;

/// Receives progress while training.
pub trait TrainProgress {
    /// After each logging interval: steps done, steps asked, the interval's episode means
    /// (return, lifts, transfers, success) and mean loss.
    fn update(&mut self, done: u64, total: u64, means: Option<[f64; 4]>, loss: Option<f64>);
}

impl TrainProgress for () {
    fn update(&mut self, _: u64, _: u64, _: Option<[f64; 4]>, _: Option<f64>) {}
}

/// What to train.
#[derive(Debug, Clone)]
pub struct TrainOptions {
    /// Env id.
    pub env: String,
    /// Env config (JSON; null = defaults).
    pub config: serde_json::Value,
    /// Algorithm.
    pub algo: Algo,
    /// Env steps (None: the algorithm's default).
    pub steps: Option<u64>,
    /// Envs stepped together (None: the algorithm's default).
    pub envs: Option<usize>,
    /// Root seed.
    pub seed: u64,
    /// Hyper-parameter overrides (JSON object of the algorithm's config; null = defaults).
    pub hyper: serde_json::Value,
    /// Env steps between curve points (0: steps / 200).
    pub log_every: u64,
    /// Env steps between checkpoints (0: steps / 10).
    pub checkpoint_every: u64,
}

impl TrainOptions {
    /// Defaults for `algo` on `env`.
    #[must_use]
    pub fn new(env: impl Into<String>, algo: Algo) -> Self {
        Self {
            env: env.into(),
            config: serde_json::Value::Null,
            algo,
            steps: None,
            envs: None,
            seed: 0,
            hyper: serde_json::Value::Null,
            log_every: 0,
            checkpoint_every: 0,
        }
    }
}

/// Default env steps and envs of `algo`.
#[must_use]
pub fn defaults(algo: Algo) -> (u64, usize) {
    match algo {
        Algo::Q => (qlearn::DEFAULT_STEPS, qlearn::DEFAULT_ENVS),
        Algo::Dqn => (dqn::DEFAULT_STEPS, dqn::DEFAULT_ENVS),
        Algo::Ppo => (ppo::DEFAULT_STEPS, ppo::DEFAULT_ENVS),
    }
}

fn build(
    algo: Algo,
    facts: &EnvFacts,
    hyper: &serde_json::Value,
    gamma: f64,
    envs: usize,
    resume: Option<(&serde_json::Value, &PolicyDir)>,
) -> Result<Box<dyn Learner>> {
    Ok(match algo {
        Algo::Q => Box::new(qlearn::QLearner::new(facts, hyper, gamma, resume)?),
        Algo::Dqn => Box::new(dqn::DqnLearner::new(facts, hyper, gamma, envs, resume)?),
        Algo::Ppo => Box::new(ppo::PpoLearner::new(facts, hyper, gamma, envs, resume)?),
    })
}

/// The discount of a run: the model's on the model-backed env, else `hyper.gamma` or 0.99.
fn gamma_of(facts: &EnvFacts, hyper: &serde_json::Value) -> Result<f64> {
    let given = hyper.get("gamma").map(|g| {
        g.as_f64()
            .filter(|g| (0.0..=1.0).contains(g))
            .ok_or_else(|| invalid("hyper.gamma", "must be a number in [0, 1]"))
    });
    match (given, facts.model_discount) {
        (Some(g), _) => g,
        (None, Some(g)) => Ok(g),
        (None, None) => Ok(0.99),
    }
}

/// Trains (or resumes training of) a policy into `out`; returns its `policy.json`.
///
/// A directory that already holds a `policy.json` of the same algorithm, env, config, seed
/// and env count resumes from it (and returns it unchanged when it is complete); another one
/// is an error.
///
/// # Errors
/// Bad options (naming the field), env failures, I/O errors.
pub fn train(
    opts: &TrainOptions,
    out: &PolicyDir,
    progress: &mut dyn TrainProgress,
) -> Result<PolicyFile> {
    let (def_steps, def_envs) = defaults(opts.algo);
    let steps = opts.steps.unwrap_or(def_steps);
    let envs = opts.envs.unwrap_or(def_envs);
    if steps == 0 || envs == 0 {
        return Err(invalid("steps/envs", "must be >= 1"));
    }
    let facts = EnvFacts::probe(&opts.env, &opts.config)?;
    let mut hyper = opts.hyper.clone();
    if let Some(obj) = hyper.as_object_mut() {
        obj.remove("gamma");
    }
    let gamma = gamma_of(&facts, &opts.hyper)?;
    let previous = if out.exists() {
        Some(out.read()?)
    } else {
        None
    };
    let (mut file, mut learner) = match previous {
        Some(prev) => {
            let same = prev.algo == opts.algo
                && prev.env == opts.env
                && prev.env_config == opts.config
                && prev.seed == opts.seed
                && prev.envs == envs;
            if !same {
                return Err(invalid(
                    "out",
                    format!(
                        "{} holds a {} run on {} (seed {}, {} envs, config {}): use another \
                         directory or the same options to resume",
                        out.root().display(),
                        prev.algo.as_str(),
                        prev.env,
                        prev.seed,
                        prev.envs,
                        prev.env_config
                    ),
                ));
            }
            if prev.steps_done >= steps {
                return Ok(prev);
            }
            let learner = build(
                opts.algo,
                &facts,
                &prev.hyper,
                prev.gamma,
                envs,
                Some((&prev.state, out)),
            )?;
            let mut prev = prev;
            prev.steps = steps;
            prev.complete = false;
            (prev, learner)
        }
        None => {
            let learner = build(opts.algo, &facts, &hyper, gamma, envs, None)?;
            let file = PolicyFile {
                format: FORMAT.into(),
                algo: opts.algo,
                env: opts.env.clone(),
                env_config: opts.config.clone(),
                seed: opts.seed,
                envs,
                steps,
                steps_done: 0,
                complete: false,
                gamma,
                hyper: learner.hyper(),
                state: serde_json::Value::Null,
                curve: Curve::default(),
                train_seconds: 0.0,
                steps_per_second: 0.0,
            };
            (file, learner)
        }
    };
    run_loop(&mut file, learner.as_mut(), opts, out, progress)?;
    Ok(file)
}

fn run_loop(
    file: &mut PolicyFile,
    learner: &mut dyn Learner,
    opts: &TrainOptions,
    out: &PolicyDir,
    progress: &mut dyn TrainProgress,
) -> Result<()> {
    let steps = file.steps;
    let log_every = if opts.log_every == 0 {
        (steps / 200).max(1)
    } else {
        opts.log_every
    };
    let ckpt_every = if opts.checkpoint_every == 0 {
        (steps / 10).max(1)
    } else {
        opts.checkpoint_every
    };
    let mut rollout = Rollout::new(
        &file.env,
        &file.env_config,
        file.envs,
        substream(file.seed, file.steps_done),
    )?;
    let n = rollout.num_envs();
    let width = learner.action_width();
    let mut actions = vec![0i64; n];
    let mut continuous = vec![0f32; n * width];
    let act_seed = substream(file.seed, 0xAC7);
    let start = Instant::now();
    let seconds_before = file.train_seconds;
    let steps_before = file.steps_done;
    let (mut next_log, mut next_ckpt) = (file.steps_done + log_every, file.steps_done + ckpt_every);
    let (mut loss_sum, mut loss_n) = (0.0, 0u64);
    let mut window = EpisodeWindow::default();
    while file.steps_done < steps {
        let j = file.steps_done / n as u64;
        let mut rng = rng_from_seed(substream(act_seed, j));
        learner.act(
            rollout.obs(),
            &mut rng,
            ActionsOut {
                discrete: &mut actions,
                continuous: &mut continuous,
            },
        )?;
        let progress_frac = file.steps_done as f64 / steps as f64;
        let t = rollout.step(&actions, &continuous)?;
        if let Some(l) = learner.learn(&t, progress_frac, &mut rng)? {
            loss_sum += l;
            loss_n += 1;
        }
        file.steps_done += n as u64;
        if file.steps_done >= next_log || file.steps_done >= steps {
            next_log += log_every;
            let w = rollout.take_window();
            // The progress shows the last interval that finished an episode.
            if w.count > 0 {
                window = w;
            }
            let loss = (loss_n > 0).then(|| loss_sum / loss_n as f64);
            file.curve.push(file.steps_done, &w, loss);
            progress.update(file.steps_done, steps, window.means(), loss);
            (loss_sum, loss_n) = (0.0, 0);
        }
        let done = file.steps_done >= steps;
        if done || file.steps_done >= next_ckpt {
            next_ckpt += ckpt_every;
            let secs = start.elapsed().as_secs_f64();
            file.train_seconds = seconds_before + secs;
            file.steps_per_second = (file.steps_done - steps_before) as f64 / secs.max(1e-9);
            file.complete = done;
            file.state = learner.save(out)?;
            out.write(file)?;
        }
    }
    Ok(())
}
