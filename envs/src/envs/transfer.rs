//! `mogt/Transfer-v0`: the physics-backed transfer env. One step = one whole MOGT action of
//! Algorithm 1 in rapier: the chosen grasp type's pre-grasp -> descend into the pile -> synergy
//! flexion tick by tick -> lift decision by the configured `lift_rule` (re-open and re-grasp
//! when the rule says so) -> lift -> count -> carry to the receiving bin if
//! `transferred + lifted <= n`, else drop back into the source bin.
//!
//! Same spaces and reward as `mogt/TransferModel-v0`:
//! - Observation `Box(3,) f32` = [objects in the receiving bin, target n, objects in the
//!   source bin] (counted by the world), bounds [0, 0, 0] .. [n, n, pile].
//! - Action `Discrete(K)`: grasp type index in `grasps.json` order (built-in default: cppg1,
//!   cppg2, cppg3, bepg, mcpg).
//! - Reward eq. 1 on the new count: -(n - t'), `goal_reward` at n, `overshoot_penalty` when the
//!   lift overshoots (objects dropped back) or stray objects push the count past n.
//! - Terminated: t' = n, t' > n (stray objects), or fewer objects left than still needed
//!   (`exhausted_penalty`). Truncated: after `max_steps` actions (default 30).
//! - Info: `lifted`, `kept` (objects that reached the receiving bin), `overshoot`, `lifts`,
//!   `transfers`, `success`, `ticks` (synergy ticks of this action), `regrasps`, `dropped`
//!   (lifted but fell out during the carry: back in the source bin), `returned` (objects
//!   that had fallen outside both bins, returned to the source bin), `exhausted` (1 when too
//!   few objects are left for n: the terminal reason), `shaken` (1 when the empty lifts in a
//!   row made the robot shake the source bin), `repeated_failures` (the same failed grasp in
//!   a row: empty lifts of this grasp type planned within 1 cm of each other),
//!   `failed_in_a_row` (empty lifts in a row, any grasp type and point).
//!
//! A failed grasp changes what happens next (docs/algorithm1.md): the aim plans away from
//! remembered failed approach points and the bin is shaken after repeated empty lifts.

use mogt_mdp::seed::{Rng, rng_from_seed};
use serde::{Deserialize, Serialize};

use super::lifter::Lifter;
use super::physics_common::{
    LiftRule, PhysicsEnvConfig, ReadyGrasp, build_world, load_grasps, render, reset_world,
};
use crate::api::{
    ActionRef, BoxSpace, Discrete, EnvCore, EnvDynamics, EnvError, EnvResult, Info, RgbImage, Space,
};
use crate::world::GraspWorld;

/// Config of `mogt/Transfer-v0`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TransferConfig {
    /// World and grasp types.
    pub physics: PhysicsEnvConfig,
    /// Target quantity n (objects, 1 ..= pile count). Default 10.
    pub target: u32,
    /// When to lift (also accepted as `lift`). Default `{"kind": "routine_end"}`.
    #[serde(alias = "lift")]
    pub lift_rule: LiftRule,
    /// Reward of reaching n. Default 100000 (eq. 1).
    pub goal_reward: f64,
    /// Reward of an overshooting lift. Default -1000 (eq. 1).
    pub overshoot_penalty: f64,
    /// Reward of a step that leaves too few objects to reach n. Default -1000.
    pub exhausted_penalty: f64,
    /// Actions after which the episode is truncated (>= 1). Default 30: the action budget of
    /// Algorithm 1 at the default target 10 (docs/algorithm1.md; the paper's naive rule by
    /// grasp roles was truncated in 12 of 100 episodes at 20, in 4 of 100 at 30).
    pub max_steps: u32,
}

impl Default for TransferConfig {
    fn default() -> Self {
        Self {
            physics: PhysicsEnvConfig::default(),
            target: 10,
            lift_rule: LiftRule::RoutineEnd,
            goal_reward: 100_000.0,
            overshoot_penalty: -1000.0,
            exhausted_penalty: -1000.0,
            max_steps: 30,
        }
    }
}

/// The info keys of Transfer-v0; TransferModel-v0 reports the first [`MODEL_INFO_KEYS`].
pub(crate) const INFO_KEYS: &[&str] = &[
    "lifted",
    "kept",
    "overshoot",
    "lifts",
    "transfers",
    "success",
    "ticks",
    "regrasps",
    "dropped",
    "returned",
    "exhausted",
    "shaken",
    "repeated_failures",
    "failed_in_a_row",
];

/// How many of [`INFO_KEYS`] the model env shares: what the MDP itself knows.
pub(crate) const MODEL_INFO_KEYS: usize = 6;

/// Two empty lifts of one grasp type planned this close together are the same failed grasp, m.
const SAME_SPOT: f32 = 0.01;

/// The physics-backed transfer env (`mogt/Transfer-v0`).
pub struct TransferEnv {
    core: EnvCore<TransferConfig>,
    world: GraspWorld,
    grasps: Vec<ReadyGrasp>,
    lifter: Lifter,
    rng: Rng,
    transfers: u32,
    /// The current run of the same failed grasp: grasp type, planned point, length.
    fail_run: (usize, Option<[f32; 2]>, u32),
}

env_debug!(TransferEnv);

impl TransferEnv {
    /// Builds the env (validates the config, loads the grasp types, builds the world).
    pub fn new(cfg: TransferConfig) -> EnvResult<Self> {
        let pile = cfg.physics.scene.pile.count as u32;
        if cfg.target == 0 || cfg.target > pile {
            return Err(EnvError::config(
                "target",
                format!("must be in 1..={pile} (the pile count)"),
            ));
        }
        if cfg.max_steps == 0 {
            return Err(EnvError::config("max_steps", "must be >= 1"));
        }
        if let Some(f) = mogt_mdp::validate::first_non_finite(&[
            ("goal_reward", cfg.goal_reward),
            ("overshoot_penalty", cfg.overshoot_penalty),
            ("exhausted_penalty", cfg.exhausted_penalty),
        ]) {
            return Err(EnvError::config(f, "must be finite"));
        }
        let lifter = Lifter::new(&cfg.lift_rule)?;
        let grasps = load_grasps(&cfg.physics)?;
        let world = build_world(&cfg.physics)?;
        let n = cfg.target as f32;
        let obs_space = Space::Box(BoxSpace::new(
            vec![0.0; 3],
            vec![n, n, pile as f32],
            vec![3],
        )?);
        let act_space = Space::Discrete(Discrete::new(grasps.len() as u64)?);
        let max_steps = cfg.max_steps;
        Ok(Self {
            core: EnvCore::new(cfg, obs_space, act_space, max_steps),
            world,
            grasps,
            lifter,
            rng: rng_from_seed(0),
            transfers: 0,
            fail_run: (0, None, 0),
        })
    }

    /// The grasp-type names, in action order.
    pub fn action_names(&self) -> impl Iterator<Item = &str> {
        self.grasps.iter().map(|g| g.name.as_str())
    }

    /// The target quantity n.
    #[must_use]
    pub fn target(&self) -> u32 {
        self.core.cfg.target
    }

    /// The world (read-only).
    #[must_use]
    pub fn world(&self) -> &GraspWorld {
        &self.world
    }

    fn obs(&self) -> [f32; 3] {
        let c = self.world.counts();
        [
            (c.destination as u32).min(self.core.cfg.target) as f32,
            self.core.cfg.target as f32,
            c.source as f32,
        ]
    }
}

impl EnvDynamics for TransferEnv {
    // One whole grasp-and-transfer action: ~1,000 physics steps.
    physics_dynamics!(obs: [f32; 3], action: usize, config: TransferConfig, step_cost_ns: 50_000_000);

    fn start(&mut self, seed: Option<u64>, info: &mut Info) -> EnvResult<[f32; 3]> {
        reset_world(&mut self.world, &mut self.rng, seed)?;
        self.transfers = 0;
        self.fail_run = (0, None, 0);
        info.set(3, 0.0);
        info.set(4, 0.0);
        Ok(self.obs())
    }

    fn validate(&self, action: &usize) -> EnvResult<()> {
        EnvError::check_index("grasp type", *action, self.grasps.len())
    }

    fn decode(&self, action: ActionRef<'_>) -> EnvResult<usize> {
        let a = action.discrete()?;
        let k = self.grasps.len();
        usize::try_from(a).ok().filter(|&x| x < k).ok_or_else(|| {
            EnvError::invalid_action(format!("grasp type {a} is out of range 0..{k}"))
        })
    }

    fn advance(&mut self, action: &usize, info: &mut Info) -> EnvResult<(f64, bool)> {
        let n = self.core.cfg.target as usize;
        let t = self.world.counts().destination;
        let g = &self.grasps[*action];
        self.world.approach(&g.pre, None)?;
        let grasped = self
            .lifter
            .grasp(&mut self.world, &g.synergy, Some(g.role))?;
        let (ticks, regrasps) = (grasped.ticks, grasped.regrasps);
        // The robot counts what it holds after the lift (Algorithm 1, line 206).
        let lifted = self.world.lift()?.in_hand;
        let over = t + lifted > n;
        let rel = if over {
            self.world.drop_back()?
        } else {
            self.world.carry_and_release()?
        };
        let kept = if over { 0 } else { rel.transferred };
        let dropped = if over { 0 } else { lifted.saturating_sub(kept) };
        // An empty lift moves the next plan away from this spot; repeated ones shake the bin.
        let shaken = self.world.shake_due();
        let streak = self.world.failed_streak();
        if shaken {
            self.world.shake()?;
        }
        let spot = self.world.last_plan();
        let same = |p: Option<[f32; 2]>| match (p, spot) {
            (Some(p), Some(q)) => {
                (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) <= SAME_SPOT.powi(2)
            }
            _ => p.is_none() && spot.is_none(),
        };
        self.fail_run = match (lifted, self.fail_run) {
            (0, (a, p, k)) if a == *action && same(p) => (a, p, k + 1),
            (0, _) => (*action, spot, 1),
            _ => (*action, spot, 0),
        };

        let c = self.world.counts();
        let t2 = c.destination;
        let goal = t2 == n;
        let stray_over = t2 > n;
        let exhausted = !goal && !stray_over && t2 + c.source + c.hand < n;
        let reward = if goal {
            self.core.cfg.goal_reward
        } else if over || stray_over {
            self.core.cfg.overshoot_penalty
        } else if exhausted {
            self.core.cfg.exhausted_penalty
        } else {
            -((n - t2) as f64)
        };
        let terminated = goal || stray_over || exhausted;
        self.transfers += u32::from(kept > 0);
        let flag = |b: bool| f64::from(u8::from(b));
        info.set(0, lifted as f64);
        info.set(1, kept as f64);
        info.set(2, flag(over));
        // This step is not yet counted by the episode.
        info.set(3, f64::from(self.core.episode.steps() + 1));
        info.set(4, f64::from(self.transfers));
        info.set(5, flag(goal));
        info.set(6, f64::from(ticks));
        info.set(7, f64::from(regrasps));
        info.set(8, dropped as f64);
        info.set(9, rel.returned as f64);
        info.set(10, flag(exhausted));
        info.set(11, flag(shaken));
        info.set(12, f64::from(self.fail_run.2));
        info.set(13, f64::from(streak));
        Ok((reward, terminated))
    }

    fn observe(&self) -> [f32; 3] {
        self.obs()
    }

    fn draw(&mut self) -> EnvResult<RgbImage> {
        render(&self.world, &self.core.cfg.physics)
    }
}

registered_env!(TransferEnv, TransferConfig, "mogt/Transfer-v0",
    "physics-backed MOGT transfer: one step is a whole grasp-lift-transfer action in rapier",
    test: { physics: PhysicsEnvConfig::small(), target: 2, max_steps: 2 });
