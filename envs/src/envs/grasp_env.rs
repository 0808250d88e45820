//! `mogt/Grasp-v0`: tick-level control of one multi-object grasp. The first step of an attempt
//! picks the pre-grasp; then each step flexes the fingers and decides lift / keep flexing /
//! re-open.
//!
//! - Observation `Box(114,) f32` = [113 sensor features | phase] with phase 0 = choosing the
//!   pre-grasp (hand parked), 1 = in the pile.
//! - Action `Box(4,) f32` in [-1, 1]: `[decision, u1, u2, u3]`.
//!   - Choosing (phase 0): `pregrasp_mode = "set"` picks grasp type
//!     `floor((u1 + 1) / 2 * K)` of the grasp file; `"continuous"` sets spread, F1=F2 and F3 base
//!     angles to `(u + 1) / 2` of their joint ranges. The hand then descends into the pile.
//!   - In the pile (phase 1): `decision > 0.5` lifts, `decision < -0.5` re-opens to the
//!     pre-grasp; otherwise the fingers flex: `control = "fingers"` moves finger i's coupled
//!     drive by `u_i * max_step_deg`; `control = "synergy"` moves along the chosen grasp type's
//!     synergy by `u1` of a waypoint (continuous mode falls back to fingers).
//! - Reward: `success_reward` for a lift holding exactly `target_count`, minus `lift_penalty`
//!   per lift and `tick_penalty` per step. Other counts drop the objects back and start a new
//!   attempt (phase 0).
//! - Terminated: a successful lift. Truncated: after `max_steps` steps.
//! - Info: `lifted` (last lift), `lifts`, `regrasps`, `success`.

use mogt_mdp::seed::{Rng, rng_from_seed};
use serde::{Deserialize, Serialize};

use super::lift::{GRASP_OBS_LEN, TickRewards, tick_info, tick_obs, tick_obs_space};
use super::physics_common::{
    PhysicsEnvConfig, ReadyGrasp, build_world, load_grasps, render, reset_world,
};
use crate::api::{
    ActionRef, BoxSpace, EnvCore, EnvDynamics, EnvError, EnvResult, Info, RgbImage, Space,
};
use crate::grasp::PreGrasp;
use crate::world::GraspWorld;

/// How the pre-grasp is chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PreGraspMode {
    /// One of the grasp file's types.
    #[default]
    Set,
    /// Free spread / finger base angles.
    Continuous,
}

/// How the fingers are driven in the pile.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlexControl {
    /// Per-finger coupled-drive increments.
    #[default]
    Fingers,
    /// One scalar along the chosen grasp type's synergy.
    Synergy,
}

/// Config of `mogt/Grasp-v0`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraspConfig {
    /// World and grasp types.
    pub physics: PhysicsEnvConfig,
    /// Pre-grasp choice. Default `set`.
    pub pregrasp_mode: PreGraspMode,
    /// Finger control. Default `fingers`.
    pub control: FlexControl,
    /// Largest finger increment per step, degrees. Default 6.
    pub max_step_deg: f64,
    /// Objects a successful lift holds. Default 2.
    pub target_count: u32,
    /// Rewards.
    pub rewards: TickRewards,
    /// Steps after which the episode is truncated (>= 1). Default 300.
    pub max_steps: u32,
}

impl Default for GraspConfig {
    fn default() -> Self {
        Self {
            physics: PhysicsEnvConfig::default(),
            pregrasp_mode: PreGraspMode::Set,
            control: FlexControl::Fingers,
            max_step_deg: 6.0,
            target_count: 2,
            rewards: TickRewards::default(),
            max_steps: 300,
        }
    }
}

const INFO_KEYS: &[&str] = &["lifted", "lifts", "regrasps", "success"];

/// The tick-level grasp env (`mogt/Grasp-v0`).
pub struct GraspEnv {
    core: EnvCore<GraspConfig>,
    world: GraspWorld,
    grasps: Vec<ReadyGrasp>,
    rng: Rng,
    /// The grasp type chosen for this attempt (set mode), and the synergy position.
    chosen: Option<usize>,
    along: f64,
    in_pile: bool,
    lifts: u32,
    regrasps: u32,
}

env_debug!(GraspEnv);

/// `(u + 1) / 2` of `[0, max]`.
fn unit(u: f32, max: f32) -> f32 {
    ((u.clamp(-1.0, 1.0) + 1.0) * 0.5) * max
}

impl GraspEnv {
    /// Builds the env.
    pub fn new(cfg: GraspConfig) -> EnvResult<Self> {
        cfg.rewards
            .check_episode(&cfg.physics, cfg.max_steps, cfg.target_count)?;
        if !(cfg.max_step_deg.is_finite() && cfg.max_step_deg > 0.0) {
            return Err(EnvError::config("max_step_deg", "must be > 0"));
        }
        let grasps = load_grasps(&cfg.physics)?;
        let world = build_world(&cfg.physics)?;
        let act_space = Space::Box(BoxSpace::uniform(4, -1.0, 1.0)?);
        let max_steps = cfg.max_steps;
        Ok(Self {
            core: EnvCore::new(cfg, tick_obs_space()?, act_space, max_steps),
            world,
            grasps,
            rng: rng_from_seed(0),
            chosen: None,
            along: 0.0,
            in_pile: false,
            lifts: 0,
            regrasps: 0,
        })
    }

    /// The world (read-only).
    #[must_use]
    pub fn world(&self) -> &GraspWorld {
        &self.world
    }

    fn choose(&mut self, u: [f32; 3]) -> EnvResult<()> {
        let pre = match self.core.cfg.pregrasp_mode {
            PreGraspMode::Set => {
                let k = self.grasps.len();
                let i = ((unit(u[0], 1.0) * k as f32) as usize).min(k - 1);
                self.chosen = Some(i);
                self.grasps[i].pre
            }
            PreGraspMode::Continuous => {
                let l = self.world.limits();
                self.chosen = None;
                PreGrasp {
                    id: 0,
                    spread: f64::from(unit(u[0], l.spread_max)),
                    f12: f64::from(unit(u[1], l.proximal_max)),
                    f3: f64::from(unit(u[2], l.proximal_max)),
                }
            }
        };
        self.world.approach(&pre, None)?;
        self.along = 0.0;
        self.in_pile = true;
        Ok(())
    }

    fn flex(&mut self, u: [f32; 3]) -> EnvResult<()> {
        match (self.core.cfg.control, self.chosen) {
            (FlexControl::Synergy, Some(i)) => {
                let syn = &self.grasps[i].synergy;
                let w = syn.waypoints().max(1) as f64;
                self.along = (self.along + f64::from(u[0].clamp(-1.0, 1.0))).clamp(0.0, w);
                let k = self.along.floor() as usize;
                let (a, b) = (syn.waypoint(k), syn.waypoint((k + 1).min(w as usize)));
                let f = self.along - k as f64;
                let q = a.zip_map(&b, |p, r| p + (r - p) * f);
                self.world.command_joints(&q.map(|v| v as f32))?;
            }
            _ => {
                let step = self.core.cfg.max_step_deg.to_radians() as f32;
                self.world
                    .command_flex(u.map(|v| v.clamp(-1.0, 1.0) * step))?;
            }
        }
        Ok(())
    }

    fn act(&mut self, a: &[f32; 4], info: &mut Info) -> EnvResult<(f64, bool)> {
        let r = self.core.cfg.rewards;
        let mut reward = -r.tick_penalty;
        let u = [a[1], a[2], a[3]];
        if !self.in_pile {
            self.choose(u)?;
            return Ok((reward, false));
        }
        if a[0] > 0.5 {
            let lifted = self.world.lift()?.in_hand;
            self.lifts += 1;
            info.set(0, lifted as f64);
            reward -= r.lift_penalty;
            self.world.drop_back()?;
            self.in_pile = false;
            if lifted == self.core.cfg.target_count as usize {
                return Ok((reward + r.success_reward, true));
            }
        } else if a[0] < -0.5 {
            self.world.reopen()?;
            self.regrasps += 1;
            self.along = 0.0;
        } else {
            self.flex(u)?;
        }
        Ok((reward, false))
    }
}

impl EnvDynamics for GraspEnv {
    physics_dynamics!(obs: [f32; GRASP_OBS_LEN], action: [f32; 4], config: GraspConfig, step_cost_ns: 300_000);

    fn start(&mut self, seed: Option<u64>, info: &mut Info) -> EnvResult<Self::Obs> {
        reset_world(&mut self.world, &mut self.rng, seed)?;
        self.chosen = None;
        self.in_pile = false;
        self.along = 0.0;
        self.lifts = 0;
        self.regrasps = 0;
        info.set(1, 0.0);
        info.set(2, 0.0);
        Ok(tick_obs(&self.world, 0.0))
    }

    fn validate(&self, action: &[f32; 4]) -> EnvResult<()> {
        match action
            .iter()
            .position(|v| !(v.is_finite() && (-1.0..=1.0).contains(v)))
        {
            None => Ok(()),
            Some(i) => Err(EnvError::invalid_action(format!(
                "element {i} = {} is outside [-1, 1]",
                action[i]
            ))),
        }
    }

    fn decode(&self, action: ActionRef<'_>) -> EnvResult<[f32; 4]> {
        let x = action.continuous(4)?;
        let a = [x[0], x[1], x[2], x[3]];
        self.validate(&a)?;
        Ok(a)
    }

    fn advance(&mut self, action: &[f32; 4], info: &mut Info) -> EnvResult<(f64, bool)> {
        let (reward, terminated) = self.act(action, info)?;
        tick_info(info, self.lifts, self.regrasps, terminated);
        Ok((reward, terminated))
    }

    fn observe(&self) -> Self::Obs {
        tick_obs(&self.world, if self.in_pile { 1.0 } else { 0.0 })
    }

    fn draw(&mut self) -> EnvResult<RgbImage> {
        render(&self.world, &self.core.cfg.physics)
    }
}

registered_env!(GraspEnv, GraspConfig, "mogt/Grasp-v0",
    "tick-level grasp control: pick a pre-grasp, flex the fingers, lift or re-open",
    test: { physics: PhysicsEnvConfig::small(), max_steps: 6 });
