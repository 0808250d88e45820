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
use serde::{Deserialize, Serialize};

use super::physics_common::{
    PhysicsEnvConfig, ReadyGrasp, build_world, load_grasps, render, reset_world,
};
use crate::api::{
    ActionRef, BoxSpace, Discrete, EnvCore, EnvDynamics, EnvError, EnvResult, Info, RgbImage, Space,
};
use crate::grasp::{GraspRoutine, RoutineStep, Synergy};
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
    /// Checks the episode settings the tick-level envs share: `max_steps` >= 1, a target
    /// count the pile can give, and finite rewards.
    pub fn check_episode(
        &self,
        physics: &PhysicsEnvConfig,
        max_steps: u32,
        target_count: u32,
    ) -> EnvResult<()> {
        if max_steps == 0 {
            return Err(EnvError::config("max_steps", "must be >= 1"));
        }
        if target_count == 0 || target_count as usize > physics.scene.pile.count {
            return Err(EnvError::config(
                "target_count",
                "must be in 1..=pile count",
            ));
        }
        self.validate()
    }

    /// Checks every field is finite.
    pub fn validate(&self) -> EnvResult<()> {
        if let Some(f) = mogt_mdp::validate::first_non_finite(&[
            ("rewards.success_reward", self.success_reward),
            ("rewards.lift_penalty", self.lift_penalty),
            ("rewards.tick_penalty", self.tick_penalty),
        ]) {
            return Err(EnvError::config(f, "must be finite"));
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

/// The lift-decision env (`mogt/Lift-v0`).
pub struct LiftEnv {
    core: EnvCore<LiftConfig>,
    world: GraspWorld,
    grasp: ReadyGrasp,
    synergy: Synergy,
    progressed: [bool; 3],
    /// Whether the synergy of this attempt has ended (the hand now only holds).
    routine_done: bool,
    rng: Rng,
    lifts: u32,
    regrasps: u32,
}

env_debug!(LiftEnv);

/// The observation box of the tick-level envs: unbounded features, phase in [0, 1].
pub(crate) fn tick_obs_space() -> EnvResult<Space> {
    let mut low = vec![f32::NEG_INFINITY; GRASP_OBS_LEN];
    let mut high = vec![f32::INFINITY; GRASP_OBS_LEN];
    low[FEATURE_LEN] = 0.0;
    high[FEATURE_LEN] = 1.0;
    Ok(Space::Box(BoxSpace::new(low, high, vec![GRASP_OBS_LEN])?))
}

/// The counters a tick-level step reports (`lifts`, `regrasps`, `success`).
pub(crate) fn tick_info(info: &mut Info, lifts: u32, regrasps: u32, success: bool) {
    info.set(1, f64::from(lifts));
    info.set(2, f64::from(regrasps));
    info.set(3, f64::from(u8::from(success)));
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
        cfg.rewards
            .check_episode(&cfg.physics, cfg.max_steps, cfg.target_count)?;
        let grasp = load_grasps(&cfg.physics)?
            .into_iter()
            .find(|g| g.name == cfg.grasp)
            .ok_or_else(|| {
                EnvError::config("grasp", format!("no grasp type named `{}`", cfg.grasp))
            })?;
        let world = build_world(&cfg.physics)?;
        let act_space = Space::Discrete(Discrete::new(3)?);
        let max_steps = cfg.max_steps;
        Ok(Self {
            core: EnvCore::new(cfg, tick_obs_space()?, act_space, max_steps),
            synergy: grasp.synergy.clone(),
            grasp,
            world,
            progressed: [true; 3],
            routine_done: false,
            rng: rng_from_seed(0),
            lifts: 0,
            regrasps: 0,
        })
    }

    /// The world (read-only).
    #[must_use]
    pub fn world(&self) -> &GraspWorld {
        &self.world
    }

    /// Whether this attempt's synergy has ended: the hand's own controller knows it, so the
    /// fixed `routine_end` rule and the voting rule read it where the learned policy sees the
    /// phase in its observation.
    #[must_use]
    pub fn routine_done(&self) -> bool {
        self.routine_done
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
        self.routine_done = false;
        Ok(())
    }

    fn act(&mut self, a: usize, info: &mut Info) -> EnvResult<(f64, bool)> {
        let r = &self.core.cfg.rewards;
        let mut reward = -r.tick_penalty;
        match a {
            0 => {
                let measured = self.world.hand_config().map(f64::from);
                let q = match self.synergy.next_step(&measured, self.progressed) {
                    RoutineStep::Command(q) => q,
                    // Past the end of the synergy: hold the current joints for a tick.
                    _ => {
                        self.routine_done = true;
                        measured
                    }
                };
                let rep = self.world.command_joints(&q.map(|v| v as f32))?;
                self.progressed = rep.progress.map(|m| m > 1e-4);
                Ok((reward, false))
            }
            1 => {
                let lifted = self.world.lift()?.in_hand;
                self.lifts += 1;
                info.set(0, lifted as f64);
                reward -= r.lift_penalty;
                self.world.drop_back()?;
                if lifted == self.core.cfg.target_count as usize {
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
                self.routine_done = false;
                Ok((reward, false))
            }
        }
    }
}

impl EnvDynamics for LiftEnv {
    // One control tick (a few physics steps).
    physics_dynamics!(obs: [f32; GRASP_OBS_LEN], action: usize, config: LiftConfig, step_cost_ns: 300_000);

    fn start(&mut self, seed: Option<u64>, info: &mut Info) -> EnvResult<Self::Obs> {
        reset_world(&mut self.world, &mut self.rng, seed)?;
        self.start_attempt()?;
        self.lifts = 0;
        self.regrasps = 0;
        info.set(1, 0.0);
        info.set(2, 0.0);
        Ok(self.observe())
    }

    fn validate(&self, action: &usize) -> EnvResult<()> {
        if *action < 3 {
            Ok(())
        } else {
            Err(EnvError::invalid_action(format!(
                "decision {action} is not 0 (continue), 1 (lift) or 2 (re-open)"
            )))
        }
    }

    fn decode(&self, action: ActionRef<'_>) -> EnvResult<usize> {
        let a = action.discrete()?;
        usize::try_from(a)
            .ok()
            .filter(|&x| x < 3)
            .ok_or_else(|| EnvError::invalid_action(format!("decision {a} is not in 0..3")))
    }

    fn advance(&mut self, action: &usize, info: &mut Info) -> EnvResult<(f64, bool)> {
        let (reward, terminated) = self.act(*action, info)?;
        tick_info(info, self.lifts, self.regrasps, terminated);
        Ok((reward, terminated))
    }

    fn observe(&self) -> Self::Obs {
        tick_obs(&self.world, self.phase())
    }

    fn draw(&mut self) -> EnvResult<RgbImage> {
        render(&self.world, &self.core.cfg.physics)
    }
}

registered_env!(LiftEnv, LiftConfig, "mogt/Lift-v0",
    "the lift decision alone: continue / lift / re-open each tick of a fixed synergy",
    test: { physics: PhysicsEnvConfig::small(), max_steps: 6 });
