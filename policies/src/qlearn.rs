//! Tabular Q-learning for envs with integer observations in finite bounds (the model-backed
//! transfer env): epsilon-greedy behaviour, step size 1 / (1 + visits)^omega per (state,
//! action), and the one-step target r + gamma max_a' Q(s', a') (no bootstrap past a
//! terminal state; a truncated episode bootstraps from its final observation).

use serde::{Deserialize, Serialize};

use crate::env_facts::{EnvFacts, StateIndex};
use crate::error::{Result, invalid};
use crate::policy_dir::{PolicyDir, parse_section, to_value};
use crate::rollout::Transitions;
use crate::train::{ActionsOut, Learner};
use mogt_mdp::seed::Rng;
use rand::Rng as _;

/// Default env steps of `--algo q`.
pub const DEFAULT_STEPS: u64 = 2_000_000;
/// Default envs of `--algo q`.
pub const DEFAULT_ENVS: usize = 16;
/// The Q table's file in a POLICY_DIR.
pub const TABLE_FILE: &str = "q_table.json";

/// Hyper-parameters of tabular Q-learning.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct QConfig {
    /// Exploration rate at the start. Default 1.0.
    pub epsilon_start: f64,
    /// Exploration rate after `epsilon_fraction` of training. Default 0.2.
    pub epsilon_end: f64,
    /// Fraction of training over which epsilon falls linearly. Default 0.5.
    pub epsilon_fraction: f64,
    /// Step-size exponent omega in 1 / (1 + visits)^omega (in (0.5, 1] for convergence).
    /// Default 0.7.
    pub omega: f64,
}

impl Default for QConfig {
    fn default() -> Self {
        Self {
            epsilon_start: 1.0,
            epsilon_end: 0.2,
            epsilon_fraction: 0.5,
            omega: 0.7,
        }
    }
}

impl QConfig {
    fn validate(&self) -> Result<()> {
        for (f, v) in [
            ("epsilon_start", self.epsilon_start),
            ("epsilon_end", self.epsilon_end),
            ("epsilon_fraction", self.epsilon_fraction),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(invalid(format!("hyper.{f}"), "must be in [0, 1]"));
            }
        }
        if !(self.omega > 0.5 && self.omega <= 1.0) {
            return Err(invalid("hyper.omega", "must be in (0.5, 1]"));
        }
        Ok(())
    }
}

/// Linear epsilon schedule: `start` to `end` over the first `fraction` of training.
#[must_use]
pub fn linear_epsilon(start: f64, end: f64, fraction: f64, progress: f64) -> f64 {
    if fraction <= 0.0 || progress >= fraction {
        end
    } else {
        start + (end - start) * progress / fraction
    }
}

/// The learned table: Q values and visit counts per (state, action).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QTable {
    /// Observation -> state index.
    pub index: StateIndex,
    /// Actions per state.
    pub actions: usize,
    /// `[S x A]` Q values.
    pub q: Vec<f64>,
    /// `[S x A]` updates made.
    pub visits: Vec<u64>,
}

impl QTable {
    /// The greedy action of `obs` (first on ties).
    ///
    /// # Errors
    /// An observation outside the index.
    pub fn greedy(&self, obs: &[f32]) -> Result<usize> {
        let s = self.index.index(obs)?;
        Ok(self.best(s).0)
    }

    fn best(&self, s: usize) -> (usize, f64) {
        let row = &self.q[s * self.actions..(s + 1) * self.actions];
        let mut best = (0, row[0]);
        for (a, &v) in row.iter().enumerate().skip(1) {
            if v > best.1 {
                best = (a, v);
            }
        }
        best
    }

    /// Reads the table of a POLICY_DIR.
    ///
    /// # Errors
    /// A missing or inconsistent file.
    pub fn load(dir: &PolicyDir) -> Result<Self> {
        let t: Self = dir.read_json(TABLE_FILE)?;
        let size = t.index.num_states() * t.actions;
        if t.actions == 0 || t.q.len() != size || t.visits.len() != size {
            return Err(invalid(
                TABLE_FILE,
                format!("q / visits must have {size} entries"),
            ));
        }
        Ok(t)
    }
}

/// Tabular Q-learning.
#[derive(Debug)]
pub struct QLearner {
    cfg: QConfig,
    gamma: f64,
    table: QTable,
    epsilon: f64,
    /// State index of each env's current observation (from the last `act`).
    states: Vec<usize>,
}

impl QLearner {
    /// A fresh learner (or one resumed from `dir`).
    ///
    /// # Errors
    /// A non-discrete env or bad hyper-parameters.
    pub fn new(
        facts: &EnvFacts,
        hyper: &serde_json::Value,
        gamma: f64,
        resume: Option<(&serde_json::Value, &PolicyDir)>,
    ) -> Result<Self> {
        let cfg: QConfig = parse_section("hyper", hyper)?;
        cfg.validate()?;
        let actions = facts.discrete_actions("q")?;
        let table = match resume {
            Some((_, dir)) => QTable::load(dir)?,
            None => {
                let index = StateIndex::of_space(&facts.obs_space, actions)?;
                let size = index.num_states() * actions;
                QTable {
                    index,
                    actions,
                    q: vec![0.0; size],
                    visits: vec![0; size],
                }
            }
        };
        Ok(Self {
            cfg,
            gamma,
            table,
            epsilon: cfg.epsilon_start,
            states: Vec::new(),
        })
    }

    /// The table learned so far.
    #[must_use]
    pub fn table(&self) -> &QTable {
        &self.table
    }
}

impl Learner for QLearner {
    fn act(&mut self, obs: &[f32], rng: &mut Rng, out: ActionsOut<'_>) -> Result<()> {
        let actions = out.discrete;
        let d = self.table.index.sizes.len();
        self.states.clear();
        for (i, a) in actions.iter_mut().enumerate() {
            let s = self.table.index.index(&obs[i * d..(i + 1) * d])?;
            self.states.push(s);
            *a = if rng.random::<f64>() < self.epsilon {
                rng.random_range(0..self.table.actions) as i64
            } else {
                self.table.best(s).0 as i64
            };
        }
        Ok(())
    }

    fn learn(&mut self, t: &Transitions<'_>, progress: f64, _: &mut Rng) -> Result<Option<f64>> {
        let d = self.table.index.sizes.len();
        let na = self.table.actions;
        let mut sq = 0.0;
        for (i, &s) in self.states.iter().enumerate() {
            let next = if t.terminated[i] {
                0.0
            } else {
                let s2 = self.table.index.index(&t.next_obs[i * d..(i + 1) * d])?;
                self.table.best(s2).1
            };
            let k = s * na + t.actions[i] as usize;
            let target = t.rewards[i] + self.gamma * next;
            self.table.visits[k] += 1;
            let alpha = (1.0 + self.table.visits[k] as f64).powf(-self.cfg.omega);
            let err = target - self.table.q[k];
            self.table.q[k] += alpha * err;
            sq += err * err;
        }
        self.epsilon = linear_epsilon(
            self.cfg.epsilon_start,
            self.cfg.epsilon_end,
            self.cfg.epsilon_fraction,
            progress,
        );
        Ok(Some(sq / self.states.len().max(1) as f64))
    }

    fn save(&self, dir: &PolicyDir) -> Result<serde_json::Value> {
        dir.write_json(TABLE_FILE, &self.table)?;
        Ok(serde_json::json!({ "table": TABLE_FILE, "epsilon": self.epsilon }))
    }

    fn hyper(&self) -> serde_json::Value {
        to_value(&self.cfg)
    }
}
