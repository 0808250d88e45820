//! `mogt/Lift-v0`: the paper's lift decision alone. Pre-grasp and synergy are fixed (one grasp
//! type); each step the agent sees the 113-D sensor features and decides: continue the synergy
//! one step, lift, or re-open and re-grasp. A learned alternative to the voting rule.
//!
//! - Observation `Box(114,) f32` = [113 features (pre-grasp 7 | joints 7 | taxels 96 | strain
//!   3, see docs/physics.md) | synergy progress in [0, 1]].
//! - Action `Discrete(3)`: 0 continue, 1 lift, 2 re-open.
//! - Reward: `success_reward` when a lift holds exactly `target_count` objects, minus
//!   `lift_penalty` per lift and `tick_penalty` per step. A lift with another count drops the
//!   objects back and starts a new attempt (approach again).
//! - Terminated: a lift with exactly `target_count` objects. Truncated: after `max_steps`.
//! - Info: `lifted` (of the last lift, else absent), `lifts`, `regrasps`, `success`.

use mogt_mdp::seed::{Rng, rng_from_seed};
use rand::RngCore;
use serde::{Deserialize, Serialize};

use super::physics_common::{PhysicsEnvConfig, ReadyGrasp, build_world, load_grasps, render};
use crate::api::registry::RegisteredEnv;
use crate::api::{
    ActionRef, BoxSpace, Discrete, Env, EnvError, EnvMetadata, EnvResult, Info, RgbImage, Space,
    Step,
};
use crate::grasp::{GraspRoutine, RoutineStep, Synergy, from_hand_config, to_hand_config};
use crate::world::{FEATURE_LEN, GraspWorld};

/// Observation length: the features plus one phase value.
pub const GRASP_OBS_LEN: usize = FEATURE_LEN + 1;

/// Rewards of the tick-level envs (`Lift-v0`, `Grasp-v0`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TickRewards {
    /// Reward of a lift holding exactly the target count. Default 1.
    pub success_reward: f64,
    /// Subtracted per lift. Default 0.1.
    pub lift_penalty: f64,
    /// Subtracted per step (tick). Default 0.001.
    pub tick_penalty: f64,
}

impl Default for TickRewards {
    fn default() -> Self {
        Self {
            success_reward: 1.0,
            lift_penalty: 0.1,
            tick_penalty: 0.001,
        }
    }
}

impl TickRewards {
    /// Checks every field is finite.
    pub fn validate(&self) -> EnvResult<()> {
        for (f, v) in [
            ("rewards.success_reward", self.success_reward),
            ("rewards.lift_penalty", self.lift_penalty),
            ("rewards.tick_penalty", self.tick_penalty),
        ] {
            if !v.is_finite() {
                return Err(EnvError::config(f, "must be finite"));
            }
        }
        Ok(())
    }
}

/// Config of `mogt/Lift-v0`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LiftConfig {
    /// World and grasp types.
    pub physics: PhysicsEnvConfig,
    /// The grasp type (name in the grasp file) whose pre-grasp and synergy are used. Default
    /// `cppg2`.
    pub grasp: String,
    /// Objects a successful lift holds. Default 2.
    pub target_count: u32,
    /// Rewards.
    pub rewards: TickRewards,
    /// Steps after which the episode is truncated (>= 1). Default 200.
    pub max_steps: u32,
}

impl Default for LiftConfig {
    fn default() -> Self {
        Self {
            physics: PhysicsEnvConfig::default(),
            grasp: "cppg2".into(),
            target_count: 2,
            rewards: TickRewards::default(),
            max_steps: 200,
        }
    }
}

const INFO_KEYS: &[&str] = &["lifted", "lifts", "regrasps", "success"];

/// Rejects any reset option (these envs take none).
pub(crate) fn no_options(id: &str, options: Option<&serde_json::Value>) -> EnvResult<()> {
    match options {
        None => Ok(()),
        Some(serde_json::Value::Object(m)) => match m.keys().next() {
            None => Ok(()),
            Some(k) => Err(EnvError::InvalidOptions {
                key: k.clone(),
                reason: format!("{id} takes no reset options"),
            }),
        },
        Some(_) => Err(EnvError::InvalidOptions {
            key: String::new(),
            reason: "options must be a JSON object".into(),
        }),
    }
}

/// The lift-decision env (`mogt/Lift-v0`).
pub struct LiftEnv {
    cfg: LiftConfig,
    world: GraspWorld,
    grasp: ReadyGrasp,
    synergy: Synergy,
    progressed: [bool; 3],
    obs_space: Space,
    act_space: Space,
    rng: Rng,
    steps: u32,
    lifts: u32,
    regrasps: u32,
    done: bool,
}

impl std::fmt::Debug for LiftEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiftEnv")
            .field("cfg", &self.cfg)
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

/// The observation box of the tick-level envs: unbounded features, phase in [0, 1].
pub(crate) fn tick_obs_space() -> EnvResult<Space> {
    let mut low = vec![f32::NEG_INFINITY; GRASP_OBS_LEN];
    let mut high = vec![f32::INFINITY; GRASP_OBS_LEN];
    low[FEATURE_LEN] = 0.0;
    high[FEATURE_LEN] = 1.0;
    Ok(Space::Box(BoxSpace::new(low, high, vec![GRASP_OBS_LEN])?))
}

/// Features plus `phase`.
pub(crate) fn tick_obs(world: &GraspWorld, phase: f32) -> [f32; GRASP_OBS_LEN] {
    let mut o = [0.0; GRASP_OBS_LEN];
    o[..FEATURE_LEN].copy_from_slice(&world.sensors().features());
    o[FEATURE_LEN] = phase;
    o
}

impl LiftEnv {
    /// Builds the env.
    pub fn new(cfg: LiftConfig) -> EnvResult<Self> {
        if cfg.max_steps == 0 {
            return Err(EnvError::config("max_steps", "must be >= 1"));
        }
        if cfg.target_count == 0 || cfg.target_count as usize > cfg.physics.scene.pile.count {
            return Err(EnvError::config(
                "target_count",
                "must be in 1..=pile count",
            ));
        }
        cfg.rewards.validate()?;
        let grasp = load_grasps(&cfg.physics)?
            .into_iter()
            .find(|g| g.name == cfg.grasp)
            .ok_or_else(|| {
                EnvError::config("grasp", format!("no grasp type named `{}`", cfg.grasp))
            })?;
        let world = build_world(&cfg.physics)?;
        Ok(Self {
            synergy: grasp.synergy.clone(),
            grasp,
            world,
            progressed: [true; 3],
            obs_space: tick_obs_space()?,
            act_space: Space::Discrete(Discrete::new(3)?),
            rng: rng_from_seed(0),
            steps: 0,
            lifts: 0,
            regrasps: 0,
            done: true,
            cfg,
        })
    }

    /// The world (read-only).
    #[must_use]
    pub fn world(&self) -> &GraspWorld {
        &self.world
    }

    fn phase(&self) -> f32 {
        let w = self.synergy.waypoints().max(1);
        (self.synergy.steps().min(w) as f32) / w as f32
    }

    /// Approaches with the fixed pre-grasp and restarts the synergy.
    fn start_attempt(&mut self) -> EnvResult<()> {
        self.world.approach(&self.grasp.pre, None)?;
        self.synergy = self.grasp.synergy.clone();
        self.progressed = [true; 3];
        Ok(())
    }

    fn act(&mut self, a: usize, info: &mut Info) -> EnvResult<(f64, bool)> {
        let r = &self.cfg.rewards;
        let mut reward = -r.tick_penalty;
        match a {
            0 => {
                let measured = from_hand_config(&self.world.hand_config());
                let q = match self.synergy.next_step(&measured, self.progressed) {
                    RoutineStep::Command(q) => q,
                    // Past the end of the synergy: hold the current joints for a tick.
                    _ => measured,
                };
                let rep = self.world.command_joints(&to_hand_config(&q))?;
                self.progressed = rep.progress.map(|m| m > 1e-4);
                Ok((reward, false))
            }
            1 => {
                let lifted = self.world.lift()?.in_hand;
                self.lifts += 1;
                info.set(0, lifted as f64);
                reward -= r.lift_penalty;
                self.world.drop_back()?;
                if lifted == self.cfg.target_count as usize {
                    Ok((reward + r.success_reward, true))
                } else {
                    self.start_attempt()?;
                    Ok((reward, false))
                }
            }
            _ => {
                self.world.reopen()?;
                self.regrasps += 1;
                self.synergy = self.grasp.synergy.clone();
                self.progressed = [true; 3];
                Ok((reward, false))
            }
        }
    }
}

impl Env for LiftEnv {
    type Obs = [f32; GRASP_OBS_LEN];
    type Action = usize;

    fn reset(
        &mut self,
        seed: Option<u64>,
        options: Option<&serde_json::Value>,
    ) -> EnvResult<(Self::Obs, Info)> {
        no_options(Self::ID, options)?;
        if let Some(s) = seed {
            self.rng = rng_from_seed(s);
        }
        self.done = true;
        self.world.reset(self.rng.next_u64())?;
        self.start_attempt()?;
        self.steps = 0;
        self.lifts = 0;
        self.regrasps = 0;
        self.done = false;
        let mut info = Info::new(INFO_KEYS);
        info.set(1, 0.0);
        info.set(2, 0.0);
        Ok((tick_obs(&self.world, self.phase()), info))
    }

    fn step(&mut self, action: &usize) -> EnvResult<Step<Self::Obs>> {
        if self.done {
            return Err(EnvError::NeedsReset);
        }
        self.check_action(action)?;
        let mut info = Info::new(INFO_KEYS);
        let (reward, terminated) = match self.act(*action, &mut info) {
            Ok(r) => r,
            Err(e) => {
                self.done = true;
                return Err(e);
            }
        };
        self.steps += 1;
        let truncated = !terminated && self.steps >= self.cfg.max_steps;
        self.done = terminated || truncated;
        info.set(1, f64::from(self.lifts));
        info.set(2, f64::from(self.regrasps));
        info.set(3, f64::from(u8::from(terminated)));
        Ok(Step {
            obs: tick_obs(&self.world, self.phase()),
            reward,
            terminated,
            truncated,
            info,
        })
    }

    fn observation_space(&self) -> &Space {
        &self.obs_space
    }

    fn action_space(&self) -> &Space {
        &self.act_space
    }

    fn check_action(&self, action: &usize) -> EnvResult<()> {
        if *action < 3 {
            Ok(())
        } else {
            Err(EnvError::invalid_action(format!(
                "decision {action} is not 0 (continue), 1 (lift) or 2 (re-open)"
            )))
        }
    }

    fn decode_action(&self, action: ActionRef<'_>) -> EnvResult<usize> {
        let a = action.discrete()?;
        usize::try_from(a)
            .ok()
            .filter(|&x| x < 3)
            .ok_or_else(|| EnvError::invalid_action(format!("decision {a} is not in 0..3")))
    }

    fn needs_reset(&self) -> bool {
        self.done
    }

    fn info_keys(&self) -> &'static [&'static str] {
        INFO_KEYS
    }

    fn metadata(&self) -> EnvMetadata {
        EnvMetadata {
            id: Self::ID,
            render_modes: &["rgb_array"],
            max_episode_steps: Some(u64::from(self.cfg.max_steps)),
            // One control tick (a few physics steps).
            step_cost_ns: 300_000,
        }
    }

    fn config_json(&self) -> serde_json::Value {
        serde_json::to_value(&self.cfg).unwrap_or(serde_json::Value::Null)
    }

    fn render_rgb(&mut self) -> EnvResult<RgbImage> {
        render(&self.world, &self.cfg.physics)
    }
}

impl RegisteredEnv for LiftEnv {
    type Config = LiftConfig;
    const ID: &'static str = "mogt/Lift-v0";
    const SUMMARY: &'static str =
        "the lift decision alone: continue / lift / re-open each tick of a fixed synergy";

    fn from_config(config: &Self::Config) -> EnvResult<Self> {
        Self::new(config.clone())
    }

    fn test_config() -> Self::Config {
        LiftConfig {
            physics: PhysicsEnvConfig::small(),
            max_steps: 6,
            ..LiftConfig::default()
        }
    }
}
