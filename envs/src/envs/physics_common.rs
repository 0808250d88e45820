//! What the physics-backed envs share: the world config, the grasp types (`grasps.json` or the
//! built-in default), the lift-decision rules, and driving a synergy tick by tick.

use mogt_mdp::seed::{Rng, rng_from_seed};
use rand::RngCore;
use serde::{Deserialize, Serialize};

use crate::api::{EnvError, EnvResult, RgbImage};
use crate::grasp::trial::{command_step, tick_travel};
use crate::grasp::voting::{Vote, VoteTarget};
use crate::grasp::{GraspRole, GraspRoutine, GraspTypes, PreGrasp, Synergy};
use crate::world::{GraspWorld, SceneConfig, SensorFrame};

/// A finger progressed on a routine step when it moved more than this, rad (as `grasp::trial`).
const PROGRESS_EPS: f32 = 1e-4;

/// The world and grasp-type settings of a physics-backed env.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsEnvConfig {
    /// The scene (bins, pile, hand, physics, domain). Default: `SceneConfig::default()` (30
    /// ping-pong balls, see docs/physics.md).
    pub scene: SceneConfig,
    /// Seed of the world's pile cache (which settled piles exist; the episode seed picks one).
    /// Default 0.
    pub world_seed: u64,
    /// Path of the `grasps.json` written by `mogt select`; none = `GraspTypes::default()` (the
    /// documented built-in set). Default: none.
    pub grasps_path: Option<String>,
    /// Width of `render_rgb` images, pixels. Default 160.
    pub render_width: usize,
    /// Height of `render_rgb` images, pixels. Default 120.
    pub render_height: usize,
}

impl Default for PhysicsEnvConfig {
    fn default() -> Self {
        Self {
            scene: SceneConfig::default(),
            world_seed: 0,
            grasps_path: None,
            render_width: 160,
            render_height: 120,
        }
    }
}

impl PhysicsEnvConfig {
    /// A small, fast scene for tests and `check_env`: 10 objects, 2 cached piles.
    #[must_use]
    pub fn small() -> Self {
        let mut c = Self::default();
        c.scene.pile.count = 10;
        c.scene.pile.cache_size = 2;
        c
    }
}

/// A bad grasp file or grasp type is a config error of the env's `grasps` (whatever went
/// wrong reading it), so bindings report it as one.
pub(crate) fn grasp_err(e: EnvError) -> EnvError {
    EnvError::config("grasps", e.to_string())
}

/// One grasp type ready to run: its pre-grasp and synergy.
#[derive(Clone, Debug)]
pub(crate) struct ReadyGrasp {
    pub name: String,
    pub role: GraspRole,
    pub pre: PreGrasp,
    pub synergy: Synergy,
}

/// Loads and prepares the grasp types a config names.
pub(crate) fn load_grasps(cfg: &PhysicsEnvConfig) -> EnvResult<Vec<ReadyGrasp>> {
    let types = match &cfg.grasps_path {
        Some(p) => GraspTypes::load(std::path::Path::new(p)).map_err(grasp_err)?,
        None => GraspTypes::default(),
    };
    types.validate().map_err(grasp_err)?;
    if types.grasps.is_empty() {
        return Err(EnvError::config(
            "grasps_path",
            "the grasp file holds no grasp type",
        ));
    }
    types
        .grasps
        .iter()
        .map(|g| {
            Ok(ReadyGrasp {
                name: g.name.clone(),
                role: g.role,
                pre: g.pre_grasp(),
                synergy: g.synergy(&cfg.scene.hand).map_err(grasp_err)?,
            })
        })
        .collect()
}

/// Builds the world (validates the scene).
pub(crate) fn build_world(cfg: &PhysicsEnvConfig) -> EnvResult<GraspWorld> {
    if cfg.render_width == 0 || cfg.render_height == 0 {
        return Err(EnvError::config(
            "render_width",
            "render size must be at least 1 x 1",
        ));
    }
    cfg.scene.validate()?;
    GraspWorld::new(cfg.scene.clone(), cfg.world_seed)
}

/// Starts a physics episode: reseeds `rng` when `seed` is given (an env never seeded runs from
/// seed 0) and resets the world to the pile its next draw picks.
pub(crate) fn reset_world(
    world: &mut GraspWorld,
    rng: &mut Rng,
    seed: Option<u64>,
) -> EnvResult<()> {
    if let Some(s) = seed {
        *rng = rng_from_seed(s);
    }
    world.reset(rng.next_u64())
}

/// Renders the world as an [`RgbImage`].
pub(crate) fn render(world: &GraspWorld, cfg: &PhysicsEnvConfig) -> EnvResult<RgbImage> {
    let data = world.render_rgb(cfg.render_width, cfg.render_height)?;
    Ok(RgbImage {
        height: cfg.render_height,
        width: cfg.render_width,
        data,
    })
}

/// When to stop flexing and lift (the lift decision of Algorithm 1; `mogt/Lift-v0` learns this
/// decision instead). [`super::Lifter`] runs a rule.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum LiftRule {
    /// Lift when the synergy ends (end-grasp reached and held, or stalled).
    #[default]
    RoutineEnd,
    /// Lift after `ticks` synergy steps (or earlier when it ends).
    FixedTicks {
        /// Synergy steps before the lift.
        ticks: u32,
    },
    /// Lift once at least `min_taxels` taxels read more than `threshold_n` newtons for
    /// `consecutive` steps; if the synergy ends first, re-open and re-grasp (up to
    /// `max_regrasps` times, then lift anyway).
    ContactCount {
        /// Active taxels needed.
        min_taxels: u32,
        /// Force above which a taxel is active, N.
        threshold_n: f32,
        /// Consecutive steps the condition must hold.
        consecutive: u32,
        /// Re-grasps before lifting regardless.
        max_regrasps: u32,
    },
    /// The paper's voting rule: lift once the non-zero estimator says non-zero on
    /// `consecutive` steps in a row and the target's estimator says yes on one of them; if the
    /// synergy ends first, re-open and re-grasp (up to `max_regrasps` times, then lift anyway).
    /// Needs an estimator loader in the process (docs/estimators.md, "Voting lift rule").
    Voting {
        /// The models directory of `mogt train` (`models.json` and the five model files).
        models: String,
        /// 1, 2, 3 (the exact-count models) or `"at_least_2"`.
        target: VoteTarget,
        /// Consecutive non-zero steps needed. Default 3 (the paper's).
        #[serde(default = "default_consecutive")]
        consecutive: u32,
        /// Re-grasps before lifting regardless. Default 2.
        #[serde(default = "default_max_regrasps")]
        max_regrasps: u32,
        /// Where a re-grasp happens. Default `relocate`.
        #[serde(default)]
        regrasp: Regrasp,
        /// When a vote that holds lifts. Default `start` (the paper's: as soon as it holds).
        #[serde(default)]
        vote_from: VoteFrom,
    },
}

/// When the voting rule lets a vote that holds lift (every step is voted on either way).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VoteFrom {
    /// At the first step it holds, while the synergy runs (the paper's rule).
    #[default]
    Start,
    /// Only when the routine ends: a vote that holds on the last steps lifts, else the hand
    /// re-grasps. The grasp is judged once complete, so the synergy's hold is never cut short
    /// (docs/estimators.md, "When a vote lifts").
    RoutineEnd,
}

/// Where the voting rule re-grasps when the routine ends without a vote.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Regrasp {
    /// Withdraw, remember the spot as rejected, and approach the next aim (the default: in
    /// this simulation re-closing in place almost never changes the outcome, so a re-grasp
    /// must move; docs/estimators.md).
    #[default]
    Relocate,
    /// Re-open to the pre-grasp and close again where the hand is (the paper's "open and close
    /// the hand in the pile").
    InPlace,
}

fn default_consecutive() -> u32 {
    3
}

fn default_max_regrasps() -> u32 {
    2
}

impl LiftRule {
    /// Checks the rule's parameters.
    pub fn validate(&self) -> EnvResult<()> {
        match *self {
            LiftRule::Voting {
                ref models,
                target,
                consecutive,
                max_regrasps,
                ..
            } => {
                if models.is_empty() {
                    return Err(EnvError::config(
                        "lift_rule.models",
                        "must name a models directory",
                    ));
                }
                Vote::new(target, consecutive, max_regrasps).map(|_| ())
            }
            LiftRule::FixedTicks { ticks: 0 } => {
                Err(EnvError::config("lift_rule.ticks", "must be >= 1"))
            }
            LiftRule::ContactCount {
                threshold_n,
                consecutive,
                ..
            } if !(threshold_n.is_finite() && threshold_n >= 0.0) || consecutive == 0 => {
                Err(EnvError::config(
                    "lift_rule",
                    "threshold_n must be finite and >= 0, consecutive >= 1",
                ))
            }
            _ => Ok(()),
        }
    }
}

/// Number of taxels reading more than `threshold` N.
pub(crate) fn active_taxels(s: &SensorFrame, threshold: f32) -> u32 {
    s.taxels.iter().map(|&f| u32::from(f > threshold)).sum()
}

/// Drives a routine step by step on a world whose hand is in the pile (the same tick splitting
/// as `grasp::trial::drive_routine`), stopping early when `stop(step, sensors)` says so.
/// Returns (routine steps, ticks, whether it stopped early).
pub(crate) fn drive_until(
    world: &mut GraspWorld,
    routine: &mut dyn GraspRoutine,
    mut stop: impl FnMut(u32, &SensorFrame) -> bool,
) -> EnvResult<(u32, u32, bool)> {
    drive_with(world, routine, |step, w| Ok(stop(step, w.sensors())))
}

/// [`drive_until`] whose `stop(step, world)` sees the whole world after each routine step (to
/// record its sensors, or fork it and try a lift: [`GraspWorld::lift_if_now`]) and may fail.
///
/// # Errors
/// A world that is not in the pile, or `stop`'s error.
pub fn drive_with(
    world: &mut GraspWorld,
    routine: &mut dyn GraspRoutine,
    mut stop: impl FnMut(u32, &mut GraspWorld) -> EnvResult<bool>,
) -> EnvResult<(u32, u32, bool)> {
    let per_tick = tick_travel(world);
    let mut progressed = [true; 3];
    let (mut steps, mut ticks) = (0u32, 0u32);
    loop {
        let step = routine.next_step(&world.hand_config().map(f64::from), progressed);
        let Some((k, moved)) = command_step(world, step, per_tick)? else {
            return Ok((steps, ticks, false));
        };
        ticks += k;
        steps += 1;
        progressed = moved.map(|m| m > PROGRESS_EPS);
        if stop(steps, world)? {
            return Ok((steps, ticks, true));
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::grasp::GraspTypes;
    use crate::world::{FEATURE_LEN, SceneConfig};

    /// One synergy trial of CPPG-2 on a 12-sphere pile: the features of every step and the
    /// count of the final lift; with `try_lifts`, a lift is tried (and undone) at every step.
    fn trial(try_lifts: bool) -> (Vec<[f32; FEATURE_LEN]>, Vec<usize>, usize, u64) {
        let mut c = SceneConfig::default();
        c.pile.count = 12;
        c.pile.cache_size = 1;
        let hand = c.hand.clone();
        let g = GraspTypes::default().get("cppg2").cloned().unwrap();
        let mut w = GraspWorld::new(c, 3).unwrap();
        w.reset(1).unwrap();
        w.approach(&g.pre_grasp(), None).unwrap();
        let mut syn = g.synergy(&hand).unwrap();
        let (mut feats, mut tried) = (Vec::new(), Vec::new());
        drive_with(&mut w, &mut syn, |_, w| {
            feats.push(w.sensors().features());
            if try_lifts {
                tried.push(w.lift_if_now()?);
            }
            Ok(false)
        })
        .unwrap();
        let held = w.lift().unwrap().in_hand;
        (feats, tried, held, w.total_steps())
    }

    #[test]
    fn a_tried_and_undone_lift_leaves_the_trial_bit_identical() {
        let (plain, none, held, steps) = trial(false);
        let (forked, tried, held2, steps2) = trial(true);
        assert!(none.is_empty() && plain.len() > 3);
        assert_eq!(
            plain, forked,
            "every step's sensors are unchanged by the tried lifts"
        );
        assert_eq!((held, steps), (held2, steps2));
        assert_eq!(tried.len(), plain.len());
        // The lift tried after the last step is the trial's own lift: same state, same count.
        assert_eq!(tried.last().copied(), Some(held));
    }
}
