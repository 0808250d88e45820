//! `mogt/TransferModel-v0`: the model-backed transfer env. One step = one MOGT action whose
//! outcome (objects lifted) is sampled from the transfer model that value iteration solves, so
//! learned policies can be compared with the optimal one exactly.
//!
//! - Observation: `Box(3,) f32` = [objects in the receiving bin t, target n, objects left in
//!   the source bin m]; bounds [0, 0, 0] .. [n, n, source].
//! - Action: `Discrete(A)`, the index of a grasp type of the model (`BEPG`, `CPPG1`, ...).
//! - Transition (Algorithm 1): k ~ pmf(a, m), clipped to m. If t + k > n the lift overshoots:
//!   the objects go back to the source (`return` semantics, state unchanged) or the episode ends
//!   (`terminal`). Otherwise each lifted object is kept with probability 1 - drop (pile models),
//!   t += kept, m -= k (m -= kept with `drops_return`: the dropped ones fall back).
//! - Reward: eq. 1 on the new state (-(n - t'), goal reward at n, overshoot reward from the
//!   model's `overshoot_reward` rule), minus the action's cost; pile models also end with
//!   `exhausted_penalty` when fewer than n - t objects are left.
//! - Terminated: t = n (goal), an overshoot under `terminal` semantics, or an exhausted pile.
//! - Truncated: after `max_steps` steps (default 100) without termination.
//! - Info keys: `lifted` (k), `kept`, `overshoot` (0/1), `lifts` (steps so far), `transfers`
//!   (steps that moved at least one object into the receiving bin), `success` (0/1).
//! - Reset options: `{"transferred": t0}` starts with t0 < n objects already transferred.

use std::sync::Arc;

use mogt_mdp::seed::{Rng, rng_from_seed};
use mogt_mdp::{MogtMdp, PileMdp, TransferState};
use rand::RngCore;
use serde::{Deserialize, Serialize};

use super::alias;
use super::model_tables::{CompiledModel, GOAL_SHIFT, OVERSHOOT_SHIFT, TERMINATED, TRANSFER_SHIFT};
use super::registry::RegisteredEnv;
use crate::api::{
    ActionRef, BoxSpace, Discrete, Env, EnvError, EnvMetadata, EnvResult, Episode, Info, Space,
    Step,
};

/// The built-in default model (used when the config names none): target 10 and four grasp
/// types. BEPG's pmf is the paper's Table I (real system); the CPPG pmfs are illustrative
/// values of the same shape (mostly the named quantity), not measurements.
pub const DEFAULT_MODEL_JSON: &str = r#"{
  "n": 10,
  "actions": [
    {"name": "BEPG",  "probs": [0.06, 0.16, 0.16, 0.42, 0.20]},
    {"name": "CPPG1", "probs": [0.20, 0.70, 0.10]},
    {"name": "CPPG2", "probs": [0.15, 0.25, 0.50, 0.10]},
    {"name": "CPPG3", "probs": [0.10, 0.20, 0.25, 0.35, 0.10]}
  ]
}"#;

/// Config of `mogt/TransferModel-v0`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TransferModelConfig {
    /// The model document inline: MODEL.json (the `mogt solve` schema) or the pile-aware form
    /// (an object with `source`). Default: none (then `model_path`, then [`DEFAULT_MODEL_JSON`]).
    pub model: Option<serde_json::Value>,
    /// Path of a model JSON file, used when `model` is none. Default: none.
    pub model_path: Option<String>,
    /// Objects in the source bin at reset for plain models (objects); 0 = n + the largest
    /// possible lift, so the pile never limits a lift and the env is exactly the MDP. Must be 0
    /// for pile-aware models (they carry `source`). Default: 0.
    pub pile_size: u32,
    /// Steps after which an episode is truncated (steps, >= 1); 0 = 100. Default: 0.
    pub max_steps: u32,
}

/// Default truncation limit (steps).
pub const DEFAULT_MAX_STEPS: u32 = 100;

/// Transfer-v0's keys that the MDP knows (lifts, transfers, success ...), in the same order.
const INFO_KEYS: &[&str] = super::transfer::INFO_KEYS
    .split_at(super::transfer::MODEL_INFO_KEYS)
    .0;

/// Either kind of model, parsed.
#[derive(Clone, Debug)]
pub enum LoadedModel {
    /// A plain MOGT model.
    Plain(MogtMdp),
    /// A pile-aware model.
    Pile(PileMdp),
}

impl LoadedModel {
    /// Parses a model document; an object with `source` is pile-aware.
    pub fn from_json_str(text: &str) -> EnvResult<Self> {
        Ok(match mogt_mdp::ModelKind::detect(text) {
            mogt_mdp::ModelKind::Pile => Self::Pile(PileMdp::from_json_str(text)?),
            mogt_mdp::ModelKind::Mogt => Self::Plain(MogtMdp::from_json_str(text)?),
        })
    }

    /// Loads the model a config names.
    pub fn from_config(cfg: &TransferModelConfig) -> EnvResult<Self> {
        match (&cfg.model, &cfg.model_path) {
            (Some(v), _) => Self::from_json_str(&v.to_string()),
            (None, Some(p)) => {
                let text = std::fs::read_to_string(p).map_err(|source| EnvError::ReadFile {
                    path: p.clone(),
                    source,
                })?;
                Self::from_json_str(&text)
            }
            (None, None) => Self::from_json_str(DEFAULT_MODEL_JSON),
        }
    }

    /// Target n.
    #[must_use]
    pub fn n(&self) -> u32 {
        match self {
            Self::Plain(m) => m.n(),
            Self::Pile(m) => m.n(),
        }
    }
}

/// What a step never touches, kept out of line so the per-env state of a vector env stays
/// about one cache line (the config and spaces are ~250 bytes).
#[derive(Debug)]
struct Cold {
    cfg: TransferModelConfig,
    obs_space: Space,
    act_space: Space,
}

/// The model-backed transfer env (`mogt/TransferModel-v0`).
#[derive(Clone, Debug)]
pub struct TransferModelEnv {
    model: Arc<CompiledModel>,
    cold: Arc<Cold>,
    episode: Episode,
    rng: Rng,
    t: u32,
    m: u32,
    transfers: u32,
}

impl TransferModelEnv {
    /// Builds the env (validates the config and the model).
    pub fn new(cfg: TransferModelConfig) -> EnvResult<Self> {
        let loaded = LoadedModel::from_config(&cfg)?;
        let compiled = match &loaded {
            LoadedModel::Plain(m) => {
                let k_max = m
                    .actions()
                    .iter()
                    .map(|a| a.probs.len().saturating_sub(1))
                    .max()
                    .unwrap_or(0);
                let pile = if cfg.pile_size == 0 {
                    m.n().saturating_add(k_max as u32)
                } else {
                    cfg.pile_size
                };
                CompiledModel::from_mogt(m, pile)?
            }
            LoadedModel::Pile(m) => {
                if cfg.pile_size != 0 {
                    return Err(EnvError::config(
                        "pile_size",
                        "must be 0 for a pile-aware model (its `source` sets the pile)",
                    ));
                }
                CompiledModel::from_pile(m)?
            }
        };
        compiled.validate()?;
        Self::from_compiled(cfg, Arc::new(compiled))
    }

    fn from_compiled(cfg: TransferModelConfig, model: Arc<CompiledModel>) -> EnvResult<Self> {
        let max_steps = if cfg.max_steps == 0 {
            DEFAULT_MAX_STEPS
        } else {
            cfg.max_steps
        };
        let n = model.n as f32;
        let obs_space = Space::Box(BoxSpace::new(
            // The target's bound is [0, n], not [n, n]: Gymnasium's checker warns on low == high.
            vec![0.0, 0.0, 0.0],
            vec![n, n, model.source as f32],
            vec![3],
        )?);
        let act_space = Space::Discrete(Discrete::new(model.num_actions() as u64)?);
        Ok(Self {
            model,
            cold: Arc::new(Cold {
                cfg,
                obs_space,
                act_space,
            }),
            episode: Episode::new(max_steps),
            rng: rng_from_seed(0),
            t: 0,
            m: 0,
            transfers: 0,
        })
    }

    /// The grasp-type names, in action order.
    #[must_use]
    pub fn action_names(&self) -> &[String] {
        &self.model.names
    }

    /// The current state as a policy sees it.
    #[must_use]
    pub fn transfer_state(&self) -> TransferState {
        TransferState {
            transferred: self.t,
            target: self.model.n,
            source_left: self.m,
        }
    }

    #[inline]
    fn obs(&self) -> [f32; 3] {
        [self.t as f32, self.model.n as f32, self.m as f32]
    }

    #[inline(never)]
    fn parse_options(&self, options: Option<&serde_json::Value>) -> EnvResult<u32> {
        let Some(opts) = options else { return Ok(0) };
        let map = opts.as_object().ok_or_else(|| EnvError::InvalidOptions {
            key: String::new(),
            reason: "options must be a JSON object".into(),
        })?;
        let mut t0 = 0;
        for (k, v) in map {
            match k.as_str() {
                "transferred" => {
                    t0 = v
                        .as_u64()
                        .and_then(|x| u32::try_from(x).ok())
                        .filter(|&x| x < self.model.n)
                        .ok_or_else(|| EnvError::InvalidOptions {
                            key: k.clone(),
                            reason: format!("must be an integer in 0..{}", self.model.n),
                        })?;
                }
                _ => {
                    return Err(EnvError::InvalidOptions {
                        key: k.clone(),
                        reason: "unknown option (known: transferred)".into(),
                    });
                }
            }
        }
        Ok(t0)
    }
}

/// A policy's view of an observation of this env (or of `mogt/Transfer-v0`).
#[must_use]
pub fn transfer_state_of(obs: &[f32; 3]) -> TransferState {
    TransferState {
        transferred: obs[0] as u32,
        target: obs[1] as u32,
        source_left: obs[2] as u32,
    }
}

impl Env for TransferModelEnv {
    type Obs = [f32; 3];
    type Action = usize;

    // Inlined too: a vector env's autoreset calls it on ~1 row in 5.
    #[inline]
    fn reset(
        &mut self,
        seed: Option<u64>,
        options: Option<&serde_json::Value>,
    ) -> EnvResult<([f32; 3], Info)> {
        let t0 = match options {
            None => 0,
            Some(_) => self.parse_options(options)?,
        };
        if let Some(s) = seed {
            self.rng = rng_from_seed(s);
        }
        self.t = t0;
        self.m = self.model.source - t0;
        self.transfers = 0;
        self.episode.begin();
        let mut info = Info::new(INFO_KEYS);
        info.set(3, 0.0);
        info.set(4, 0.0);
        Ok((self.obs(), info))
    }

    // Inlined into the vector env's loop so the step's outputs go straight to the buffers.
    #[inline(always)]
    fn step(&mut self, action: &usize) -> EnvResult<Step<[f32; 3]>> {
        self.episode.ensure_running()?;
        let md = &*self.model;
        let a = *action;
        if a >= md.num_actions() {
            return Err(EnvError::invalid_action(format!(
                "grasp type {a} is out of range 0..{}",
                md.num_actions()
            )));
        }
        let (n, t, m) = (md.n, self.t, self.m);
        let tab = md.lift[a * md.a_stride + m as usize * md.m_stride];
        let k = alias::sample(&md.slots, tab, self.rng.next_u64()).min(m);
        // Everything that follows from the outcome is read from the outcome tables and picked
        // bitwise, never branched on (outcomes are random, so branches on them would
        // mispredict). Indices are in range by construction: t < n while an episode runs,
        // k < the largest alias table, t2 <= n.
        let (t2, m2, reward, flags) = if md.has_drops {
            let kept = alias::sample(
                &md.slots,
                md.keep[a * md.keep_stride + k as usize],
                self.rng.next_u64(),
            );
            md.out.with_drops(t, m, k, kept)
        } else {
            // t + m is constant without drops, so (t, k) determines the outcome: one load.
            let e = md.out.step[t as usize * md.out.k_len + k as usize];
            (t + e.moved, m - e.moved, e.reward, e.flags)
        };
        let reward = reward - md.cost[a];
        let terminated = flags & TERMINATED != 0;
        let truncated = self.episode.advance(terminated);
        self.transfers += (flags >> TRANSFER_SHIFT) & 1;
        self.t = t2;
        self.m = m2;
        let mut info = Info::new(INFO_KEYS);
        info.set(0, f64::from(k));
        info.set(1, f64::from(t2 - t));
        info.set(2, f64::from((flags >> OVERSHOOT_SHIFT) & 1));
        info.set(3, f64::from(self.episode.steps()));
        info.set(4, f64::from(self.transfers));
        info.set(5, f64::from((flags >> GOAL_SHIFT) & 1));
        Ok(Step {
            obs: [t2 as f32, n as f32, m2 as f32],
            reward,
            terminated,
            truncated,
            info,
        })
    }

    fn observation_space(&self) -> &Space {
        &self.cold.obs_space
    }

    fn action_space(&self) -> &Space {
        &self.cold.act_space
    }

    #[inline]
    fn check_action(&self, action: &usize) -> EnvResult<()> {
        EnvError::check_index("grasp type", *action, self.model.num_actions())
    }

    #[inline]
    fn decode_action(&self, action: ActionRef<'_>) -> EnvResult<usize> {
        let a = action.discrete()?;
        let na = self.model.num_actions();
        usize::try_from(a).ok().filter(|&x| x < na).ok_or_else(|| {
            EnvError::invalid_action(format!("grasp type {a} is out of range 0..{na}"))
        })
    }

    fn needs_reset(&self) -> bool {
        self.episode.is_done()
    }

    fn info_keys(&self) -> &'static [&'static str] {
        INFO_KEYS
    }

    fn metadata(&self) -> EnvMetadata {
        self.episode.metadata(<Self as RegisteredEnv>::ID, &[], 10)
    }

    fn config_json(&self) -> serde_json::Value {
        serde_json::to_value(&self.cold.cfg).unwrap_or(serde_json::Value::Null)
    }
}

registered_env!(
    TransferModelEnv,
    TransferModelConfig,
    "mogt/TransferModel-v0",
    "model-backed MOGT transfer: a step samples a grasp outcome from the transfer model"
);

#[cfg(test)]
mod tests {
    use super::*;

    fn env_with(model: &str) -> TransferModelEnv {
        TransferModelEnv::new(TransferModelConfig {
            model: Some(serde_json::from_str(model).unwrap()),
            ..TransferModelConfig::default()
        })
        .unwrap()
    }

    #[test]
    fn deterministic_single_outcome_model_follows_eq1() {
        // Always lifts exactly 3: 0 -> 3 -> 6 -> 9 -> overshoot (12 > 10, return) ...
        let mut env = env_with(
            r#"{"n": 10, "actions": [{"name": "three", "probs": [0, 0, 0, 1]},
                                   {"name": "one", "probs": [0, 1]}]}"#,
        );
        assert!(matches!(env.step(&0), Err(EnvError::NeedsReset)));
        let (obs, _) = env.reset(Some(1), None).unwrap();
        assert_eq!(obs, [0.0, 10.0, 13.0]);
        let rewards: Vec<f64> = (0..3).map(|_| env.step(&0).unwrap().reward).collect();
        assert_eq!(rewards, vec![-7.0, -4.0, -1.0]);
        let s = env.step(&0).unwrap();
        assert_eq!(
            (s.obs, s.reward, s.terminated),
            ([9.0, 10.0, 4.0], -1000.0, false)
        );
        assert_eq!(s.info.get("overshoot"), Some(1.0));
        let s = env.step(&1).unwrap();
        assert_eq!(
            (s.reward, s.terminated, s.truncated),
            (100_000.0, true, false)
        );
        assert_eq!(s.info.get("transfers"), Some(4.0));
        assert_eq!(s.info.get("lifts"), Some(5.0));
        assert!(matches!(env.step(&1), Err(EnvError::NeedsReset)));
    }

    #[test]
    fn invalid_action_changes_nothing() {
        let mut a = TransferModelEnv::new(TransferModelConfig::default()).unwrap();
        let mut b = a.clone();
        a.reset(Some(5), None).unwrap();
        b.reset(Some(5), None).unwrap();
        assert!(matches!(a.step(&4), Err(EnvError::InvalidAction { .. })));
        assert!(a.decode_action(ActionRef::Discrete(-1)).is_err());
        assert!(a.decode_action(ActionRef::Continuous(&[0.0])).is_err());
        assert_eq!(a.step(&0).unwrap(), b.step(&0).unwrap());
    }

    #[test]
    fn truncates_and_accepts_options() {
        let mut env = TransferModelEnv::new(TransferModelConfig {
            model: Some(serde_json::json!({"n": 5, "actions": [{"name": "none", "probs": [1.0]}]})),
            max_steps: 3,
            ..TransferModelConfig::default()
        })
        .unwrap();
        let (obs, _) = env
            .reset(Some(0), Some(&serde_json::json!({"transferred": 2})))
            .unwrap();
        assert_eq!(obs[0], 2.0);
        assert!(
            env.reset(None, Some(&serde_json::json!({"transferred": 5})))
                .is_err()
        );
        assert!(
            env.reset(None, Some(&serde_json::json!({"bogus": 1})))
                .is_err()
        );
        env.reset(None, None).unwrap();
        let flags: Vec<(bool, bool)> = (0..3)
            .map(|_| {
                let s = env.step(&0).unwrap();
                (s.terminated, s.truncated)
            })
            .collect();
        assert_eq!(flags, vec![(false, false), (false, false), (false, true)]);
    }

    #[test]
    fn pile_model_clips_and_exhausts() {
        // 4 objects, target 3, always lifts 2: 0 -> 2 (m 2) -> overshoot (4 > 3) ... with
        // terminal semantics the second lift ends the episode.
        let mut env = env_with(
            r#"{"n": 3, "source": 4, "semantics": "terminal",
                "actions": [{"name": "two", "probs": [0, 0, 1]}]}"#,
        );
        env.reset(Some(0), None).unwrap();
        let s = env.step(&0).unwrap();
        assert_eq!(
            (s.obs, s.reward, s.terminated),
            ([2.0, 3.0, 2.0], -1.0, false)
        );
        let s = env.step(&0).unwrap();
        assert_eq!((s.reward, s.terminated), (-1000.0, true));
        // Exhaustion: 3 objects, target 3, a lift of 2 that always drops everything.
        let mut env = env_with(
            r#"{"n": 3, "source": 3, "exhausted_penalty": -7,
                "actions": [{"name": "two", "probs": [0, 0, 1], "drop_probability": 1.0}]}"#,
        );
        env.reset(Some(0), None).unwrap();
        let s = env.step(&0).unwrap();
        assert_eq!(
            (s.obs, s.reward, s.terminated),
            ([0.0, 3.0, 1.0], -7.0, true)
        );
        // The same lift with `drops_return`: the dropped objects fall back, nothing is used up.
        let mut env = env_with(
            r#"{"n": 3, "source": 3, "exhausted_penalty": -7, "drops_return": true,
                "actions": [{"name": "two", "probs": [0, 0, 1], "drop_probability": 1.0}]}"#,
        );
        env.reset(Some(0), None).unwrap();
        let s = env.step(&0).unwrap();
        assert_eq!(
            (s.obs, s.reward, s.terminated),
            ([0.0, 3.0, 3.0], -3.0, false)
        );
    }

    #[test]
    fn config_errors_name_the_field() {
        let e = TransferModelEnv::new(TransferModelConfig {
            pile_size: 3,
            ..TransferModelConfig::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("pile_size"), "{e}");
        let e = TransferModelEnv::new(TransferModelConfig {
            model: Some(serde_json::json!({"n": 2, "actions": [{"name": "x", "probs": [0.5]}]})),
            ..TransferModelConfig::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("probs"), "{e}");
    }
}
