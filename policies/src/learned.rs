//! A trained POLICY_DIR as a policy: its greedy action for an observation, and the
//! [`mogt_mdp::Policy`] trait on the transfer envs' observation `[t, n, m]`, so value
//! iteration, the baselines and learned policies are compared by one harness.

use mogt_mdp::{MdpError, Policy, TransferState, policy::UNKNOWN_SOURCE};

use crate::env_facts::EnvFacts;
use crate::error::{Result, invalid};
use crate::policy_dir::{Algo, PolicyDir, PolicyFile};
use crate::train::ActionsOut;
use crate::{dqn, ppo, qlearn};
use mogt_mdp::seed::Rng;

/// Greedy action selection of one trained learner.
pub trait Greedy: Send + Sync {
    /// The greedy actions of `[N x D]` observations (discrete envs).
    ///
    /// # Errors
    /// Observations outside the learner's domain, burn failures.
    fn greedy(&self, obs: &[f32], out: &mut [i64]) -> Result<()>;
    /// Width of its Box actions (0: it gives discrete actions).
    fn action_width(&self) -> usize {
        0
    }
    /// The deterministic Box actions `[N x A]` of `[N x D]` observations (Box envs).
    ///
    /// # Errors
    /// A learner of discrete actions, burn failures.
    fn greedy_box(&self, _obs: &[f32], _out: &mut [f32]) -> Result<()> {
        Err(invalid(
            "policy",
            "this policy gives discrete actions (greedy)",
        ))
    }
    /// Actions drawn from the learner's own distribution (PPO's categorical or Gaussian),
    /// into `out.discrete` (`[N]`) or `out.continuous` (`[N x A]`).
    ///
    /// # Errors
    /// A learner without an action distribution (Q-learning, DQN: greedy only), burn failures.
    fn sample(&self, _obs: &[f32], _rng: &mut Rng, _out: ActionsOut<'_>) -> Result<()> {
        Err(invalid(
            "policy",
            "this learner has no action distribution: it acts greedily only",
        ))
    }
}

impl Greedy for qlearn::QTable {
    fn greedy(&self, obs: &[f32], out: &mut [i64]) -> Result<()> {
        let d = self.index.sizes.len();
        for (i, a) in out.iter_mut().enumerate() {
            *a = qlearn::QTable::greedy(self, &obs[i * d..(i + 1) * d])? as i64;
        }
        Ok(())
    }
}

/// A loaded POLICY_DIR.
pub struct LearnedPolicy {
    name: String,
    file: PolicyFile,
    facts: EnvFacts,
    greedy: Box<dyn Greedy>,
}

impl std::fmt::Debug for LearnedPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LearnedPolicy")
            .field("name", &self.name)
            .field("algo", &self.file.algo)
            .field("env", &self.file.env)
            .finish_non_exhaustive()
    }
}

impl LearnedPolicy {
    /// Loads the POLICY_DIR at `dir` (named after the directory).
    ///
    /// # Errors
    /// A missing or malformed directory.
    pub fn load(dir: &std::path::Path) -> Result<Self> {
        let pd = PolicyDir::new(dir);
        let file = pd.read()?;
        let facts = EnvFacts::probe(&file.env, &file.env_config)?;
        let greedy: Box<dyn Greedy> = match file.algo {
            Algo::Q => Box::new(qlearn::QTable::load(&pd)?),
            Algo::Dqn => dqn::load_greedy(&file, &pd)?,
            Algo::Ppo => ppo::load_greedy(&file, &pd)?,
        };
        let name = dir.file_name().map_or_else(
            || "learned".to_string(),
            |f| f.to_string_lossy().into_owned(),
        );
        Ok(Self {
            name,
            file,
            facts,
            greedy,
        })
    }

    /// Its `policy.json`.
    #[must_use]
    pub fn file(&self) -> &PolicyFile {
        &self.file
    }

    /// The spaces of the env it was trained on.
    #[must_use]
    pub fn facts(&self) -> &EnvFacts {
        &self.facts
    }

    /// The greedy actions of `[N x D]` observations.
    ///
    /// # Errors
    /// See [`Greedy::greedy`].
    pub fn greedy(&self, obs: &[f32], out: &mut [i64]) -> Result<()> {
        if obs.len() != out.len() * self.facts.obs_dim {
            return Err(invalid(
                "obs",
                format!(
                    "{} values for {} rows of {}",
                    obs.len(),
                    out.len(),
                    self.facts.obs_dim
                ),
            ));
        }
        self.greedy.greedy(obs, out)
    }

    /// Width of its Box actions (0: discrete actions, [`LearnedPolicy::greedy`]).
    #[must_use]
    pub fn action_width(&self) -> usize {
        self.greedy.action_width()
    }

    /// The deterministic Box actions `[N x A]` (A = [`LearnedPolicy::action_width`]) of `[N x D]`
    /// observations, clipped to the env's bounds.
    ///
    /// # Errors
    /// A policy of discrete actions, lengths that do not match.
    pub fn greedy_box(&self, obs: &[f32], out: &mut [f32]) -> Result<()> {
        let a = self.action_width();
        let rows = obs.len() / self.facts.obs_dim.max(1);
        if a == 0 || obs.len() != rows * self.facts.obs_dim || out.len() != rows * a {
            return Err(invalid(
                "obs",
                format!(
                    "{} observation values (rows of {}) and {} action values (rows of {a})",
                    obs.len(),
                    self.facts.obs_dim,
                    out.len()
                ),
            ));
        }
        self.greedy.greedy_box(obs, out)
    }

    /// Actions drawn from the policy's distribution (PPO only) for `[N x D]` observations:
    /// `out.discrete` (`[N]`) for a Discrete env, `out.continuous` (`[N x A]`, clipped to the
    /// bounds) for a Box env.
    ///
    /// # Errors
    /// Q-learning and DQN policies (greedy only), lengths that do not match.
    pub fn sample(&self, obs: &[f32], rng: &mut Rng, out: ActionsOut<'_>) -> Result<()> {
        let (d, a) = (self.facts.obs_dim, self.action_width());
        let rows = obs.len() / d.max(1);
        let want = if a == 0 {
            out.discrete.len() == rows
        } else {
            out.continuous.len() == rows * a
        };
        if obs.len() != rows * d || !want {
            return Err(invalid(
                "obs",
                format!(
                    "{} observation values (rows of {d}) for the action buffer",
                    obs.len()
                ),
            ));
        }
        self.greedy.sample(obs, rng, out)
    }

    /// The observation `[t, n, m]` of a transfer state; a state that does not track the source
    /// bin gets the trained env's full pile less what was transferred (what the model-backed
    /// env shows for a plain model).
    ///
    /// # Errors
    /// A policy trained on an env whose observation is not the transfer state.
    pub fn transfer_obs(&self, s: &TransferState) -> Result<[f32; 3]> {
        let b = self
            .facts
            .obs_space
            .as_box()
            .filter(|b| b.size() == 3)
            .ok_or_else(|| {
                invalid(
                    "policy",
                    format!("{} does not observe the transfer state", self.file.env),
                )
            })?;
        let m = if s.source_left == UNKNOWN_SOURCE {
            (b.high()[2] - s.transferred as f32).max(0.0)
        } else {
            s.source_left as f32
        };
        Ok([s.transferred as f32, s.target as f32, m])
    }
}

impl Policy for LearnedPolicy {
    fn name(&self) -> &str {
        &self.name
    }

    fn act(&self, state: &TransferState) -> mogt_mdp::Result<usize> {
        let obs = self
            .transfer_obs(state)
            .map_err(|e| MdpError::Evaluation(e.to_string()))?;
        let mut a = [0i64];
        self.greedy(&obs, &mut a)
            .map_err(|e| MdpError::Evaluation(e.to_string()))?;
        Ok(a[0] as usize)
    }
}
