//! Stepping a vector env for a learner: `SameStep` autoreset (so a transition's next
//! observation is the final one when the episode ended), the finished episodes' return, lifts,
//! transfers and success, and the training curve.

use mogt_envs::registry;
use mogt_envs::vec_env::{ActionBatch, AutoresetMode, DynVecEnv, SeedSpec, VecEnvConfig};
use serde::{Deserialize, Serialize};

use crate::error::Result;

/// One vector step's transitions, borrowed from the rollout.
#[derive(Debug)]
pub struct Transitions<'a> {
    /// `[N x D]` observations the actions were taken in.
    pub obs: &'a [f32],
    /// `[N]` the actions (discrete) taken.
    pub actions: &'a [i64],
    /// `[N x A]` the continuous actions taken (empty for discrete envs).
    pub continuous: &'a [f32],
    /// `[N]` rewards.
    pub rewards: &'a [f64],
    /// `[N x D]` next observations (the final one where an episode ended).
    pub next_obs: &'a [f32],
    /// `[N]` terminated flags.
    pub terminated: &'a [bool],
    /// `[N]` truncated flags.
    pub truncated: &'a [bool],
}

/// A vector env being stepped for training, with per-env episode accumulators.
pub struct Rollout {
    venv: Box<dyn DynVecEnv>,
    obs: Vec<f32>,
    prev_obs: Vec<f32>,
    next_obs: Vec<f32>,
    ep_return: Vec<f64>,
    info_idx: [Option<usize>; 3],
    /// Episodes finished since the last [`Rollout::take_window`].
    window: EpisodeWindow,
    /// All episodes finished so far.
    pub episodes: u64,
}

/// Sums over the episodes finished in a window.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EpisodeWindow {
    /// Episodes.
    pub count: u64,
    /// Sum of undiscounted returns.
    pub ret: f64,
    /// Sum of lifts (the env's `lifts` info, else steps).
    pub lifts: f64,
    /// Sum of transfers (the env's `transfers` info; 0 without it).
    pub transfers: f64,
    /// Sum of successes (the env's `success` info; 0 without it).
    pub success: f64,
}

impl EpisodeWindow {
    /// Means (return, lifts, transfers, success), None without episodes.
    #[must_use]
    pub fn means(&self) -> Option<[f64; 4]> {
        (self.count > 0).then(|| {
            let n = self.count as f64;
            [
                self.ret / n,
                self.lifts / n,
                self.transfers / n,
                self.success / n,
            ]
        })
    }
}

impl std::fmt::Debug for Rollout {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rollout")
            .field("num_envs", &self.venv.num_envs())
            .finish_non_exhaustive()
    }
}

impl Rollout {
    /// `envs` envs of `id` with `config`, reset with `SeedSpec::Hash(seed)`.
    ///
    /// # Errors
    /// A bad id, config or env count.
    pub fn new(id: &str, config: &serde_json::Value, envs: usize, seed: u64) -> Result<Self> {
        let vc = VecEnvConfig {
            autoreset: AutoresetMode::SameStep,
            ..VecEnvConfig::default()
        };
        let mut venv = registry::make_vec(id, config, envs, &vc)?;
        venv.reset_owned(SeedSpec::Hash(seed), None, None)?;
        let keys = venv.info_keys();
        let find = |k: &str| keys.iter().position(|x| *x == k);
        let obs = venv.buffers().obs.clone();
        let n = venv.num_envs();
        Ok(Self {
            prev_obs: obs.clone(),
            next_obs: obs.clone(),
            obs,
            ep_return: vec![0.0; n],
            info_idx: [find("lifts"), find("transfers"), find("success")],
            venv,
            window: EpisodeWindow::default(),
            episodes: 0,
        })
    }

    /// Number of envs N.
    #[must_use]
    pub fn num_envs(&self) -> usize {
        self.venv.num_envs()
    }

    /// Flat observation length D.
    #[must_use]
    pub fn obs_dim(&self) -> usize {
        self.venv.obs_dim()
    }

    /// The current `[N x D]` observations.
    #[must_use]
    pub fn obs(&self) -> &[f32] {
        &self.obs
    }

    /// Steps every env with `actions` and returns the transitions.
    ///
    /// # Errors
    /// An invalid action or an env failure.
    pub fn step<'a>(
        &'a mut self,
        actions: &'a [i64],
        continuous: &'a [f32],
    ) -> Result<Transitions<'a>> {
        let batch = if continuous.is_empty() {
            ActionBatch::Discrete(actions)
        } else {
            ActionBatch::Continuous {
                data: continuous,
                width: continuous.len() / self.venv.num_envs().max(1),
            }
        };
        self.venv.step_owned(batch)?;
        std::mem::swap(&mut self.prev_obs, &mut self.obs);
        let b = self.venv.buffers();
        let (n, d) = (self.venv.num_envs(), self.venv.obs_dim());
        let k = self.venv.info_keys().len();
        self.obs.copy_from_slice(&b.obs);
        self.next_obs.copy_from_slice(&b.obs);
        for i in 0..n {
            self.ep_return[i] += b.rewards[i];
            if !b.has_final[i] {
                continue;
            }
            self.next_obs[i * d..(i + 1) * d].copy_from_slice(&b.final_obs[i * d..(i + 1) * d]);
            let info = |j: Option<usize>| j.map_or(0.0, |j| b.final_info_values[i * k + j]);
            let w = &mut self.window;
            w.count += 1;
            w.ret += self.ep_return[i];
            w.lifts += info(self.info_idx[0]);
            w.transfers += info(self.info_idx[1]);
            w.success += info(self.info_idx[2]);
            self.ep_return[i] = 0.0;
            self.episodes += 1;
        }
        Ok(Transitions {
            obs: &self.prev_obs,
            actions,
            continuous,
            rewards: &b.rewards,
            next_obs: &self.next_obs,
            terminated: &b.terminated,
            truncated: &b.truncated,
        })
    }

    /// The episodes finished since the last call (and starts a new window).
    pub fn take_window(&mut self) -> EpisodeWindow {
        std::mem::take(&mut self.window)
    }
}

/// The training curve: one point per logging interval.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Curve {
    /// Env steps at each point.
    pub steps: Vec<u64>,
    /// Mean undiscounted return of the episodes finished in the interval (null: none).
    pub ret: Vec<Option<f64>>,
    /// Mean lifts per episode.
    pub lifts: Vec<Option<f64>>,
    /// Mean transfers per episode.
    pub transfers: Vec<Option<f64>>,
    /// Success rate.
    pub success: Vec<Option<f64>>,
    /// Mean training loss of the interval (null: no update).
    pub loss: Vec<Option<f64>>,
}

impl Curve {
    /// Appends a point.
    pub fn push(&mut self, steps: u64, w: &EpisodeWindow, loss: Option<f64>) {
        let m = w.means();
        self.steps.push(steps);
        self.ret.push(m.map(|m| m[0]));
        self.lifts.push(m.map(|m| m[1]));
        self.transfers.push(m.map(|m| m[2]));
        self.success.push(m.map(|m| m[3]));
        self.loss.push(loss.filter(|l| l.is_finite()));
    }
}
