//! [`GraspWorld`]: the pile, the kinematic Barrett hand and the tick-level grasp API.
//!
//! One type, its impl split by concern the way rapier splits its pipeline (see
//! `docs/physics.md`, "Source layout"): `pile` (scene snapshots and the pile cache), `aim`
//! (approach and aim), `actuation` (placing the links, one physics step), `drive` (control
//! ticks and the breakaway rules), `transport` (lift, carry, release, counts) and `sensing`.

mod actuation;
mod aim;
mod depth;
mod drive;
mod fork;
mod pile;
mod reports;
mod retry;
mod sensing;
mod transport;

use rand::Rng as _;
use rapier3d::prelude::*;

use super::config::{Domain, SceneConfig};
use super::hand::{HandConfig, JointLimits};
use super::scene::{self, BinBox, HandBodies};
use super::sensors::{NUM_TAXELS, SensorFrame};
use crate::error::Result;
pub use depth::HeightMap;
pub use fork::WorldFork;
use mogt_mdp::seed::{Rng, rng_from_seed, substream};
use pile::Snapshot;
pub use reports::{
    ApproachReport, CloseReport, FootprintAim, LiftReport, ObjectCounts, Phase, ReleaseReport,
    TickReport,
};

/// The most failed approach points the planner remembers (`motion.retry.memory`).
pub const MAX_RETRY_MEMORY: usize = 8;

/// Contact forces on the hand links after the last physics step, N.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct LinkForces {
    palm: f32,
    proximal: [f32; 3],
    distal: [f32; 3],
}

/// The physics world of one grasp trial at a time: bins, pile, hand, sensors.
///
/// Single-threaded and deterministic: the same `(config, seed)` and the same call sequence give
/// a bit-identical trajectory on any thread. Run several worlds on several threads to scale.
pub struct GraspWorld {
    cfg: SceneConfig,
    seed: u64,
    pw: PhysicsWorld,
    limits: JointLimits,
    dt: f32,
    hand: HandBodies,
    objects: Vec<(RigidBodyHandle, ColliderHandle)>,
    source: BinBox,
    destination: BinBox,
    base: Snapshot,
    cache: Vec<Option<Snapshot>>,
    dead: [bool; NUM_TAXELS],
    /// The overhead depth image of the source bin and the objects seen in it (`aim = depth`).
    depth: HeightMap,
    trial: TrialState,
}

/// What a trial's future depends on besides the rapier sets: the hand and its controller, the
/// sensors, the world's random stream and the retry memory. One struct, so [`GraspWorld::fork`]
/// copies all of it and a field added here is forked too. (The depth image is left out: only
/// the next approach reads it, and it captures a new one.)
#[derive(Clone)]
struct TrialState {
    phase: Phase,
    q: HandConfig,
    /// Measured joints: `q` for kinematic links, the links' joint angles for motor links.
    qm: HandConfig,
    pregrasp: HandConfig,
    broke: [bool; 3],
    hand_pose: Pose,
    forces: LinkForces,
    sensors: SensorFrame,
    rng: Rng,
    pile_top: f32,
    steps: u64,
    /// The planned approach point of the last approach (none for an explicit target).
    last_plan: Option<[f32; 2]>,
    /// Remembered failed approach points (the first `failed_len` are valid).
    failed: [[f32; 2]; MAX_RETRY_MEMORY],
    failed_len: usize,
    /// Consecutive lifts that held nothing.
    fail_streak: u32,
}

impl std::fmt::Debug for GraspWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GraspWorld")
            .field("seed", &self.seed)
            .field("phase", &self.trial.phase)
            .field("q", &self.trial.q)
            .finish_non_exhaustive()
    }
}

/// Gaussian sample (Box-Muller), std 1.
fn gauss(rng: &mut Rng) -> f32 {
    let u1: f32 = rng.random::<f32>().max(1e-12);
    let u2: f32 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
}

impl GraspWorld {
    /// Builds the scene for `config` (validated first); piles are dropped lazily per index.
    pub fn new(config: SceneConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        let mut pw = PhysicsWorld::new();
        pw.gravity = Vector::new(0.0, 0.0, -config.physics.gravity);
        pw.integration_parameters.dt = 1.0 / config.physics.rate_hz;
        pw.integration_parameters.length_unit = config.physics.length_unit;
        pw.integration_parameters.num_solver_iterations = config.physics.solver_iterations;
        let (source, destination) = scene::build_static(&mut pw, &config.bins);
        let objects = scene::build_objects(&mut pw, &config.pile);
        let hand = scene::build_hand(&mut pw, &config.hand);
        let base = Snapshot::of(&pw, 0.0);
        let mut dead = [false; NUM_TAXELS];
        if config.domain == Domain::Real {
            let mut r = rng_from_seed(substream(seed, 2));
            for d in dead.iter_mut() {
                *d = r.random::<f32>() < config.real.dead_taxel_prob;
            }
        }
        let limits = JointLimits::of(&config.hand);
        let dt = pw.integration_parameters.dt;
        let cache = vec![None; config.pile.cache_size];
        let mut w = Self {
            cfg: config,
            seed,
            pw,
            limits,
            dt,
            hand,
            objects,
            source,
            destination,
            base,
            cache,
            dead,
            depth: HeightMap::default(),
            trial: TrialState {
                phase: Phase::Parked,
                q: HandConfig::default(),
                qm: HandConfig::default(),
                pregrasp: HandConfig::default(),
                broke: [false; 3],
                hand_pose: Pose::IDENTITY,
                forces: LinkForces::default(),
                sensors: SensorFrame::default(),
                rng: rng_from_seed(substream(seed, 1)),
                pile_top: 0.0,
                steps: 0,
                last_plan: None,
                failed: [[0.0; 2]; MAX_RETRY_MEMORY],
                failed_len: 0,
                fail_streak: 0,
            },
        };
        w.depth = HeightMap::over(&w.source, w.cfg.motion.depth_cell, w.cfg.pile.count);
        if w.hand.motors.is_some() {
            // Dynamic links must start jointed, not heaped at the build position.
            w.trial.hand_pose = w.park_pose(w.source.centre);
            w.teleport_hand();
            w.base = Snapshot::of(&w.pw, 0.0);
        }
        w.reset(0)?;
        Ok(w)
    }

    /// The configuration this world was built with.
    pub fn config(&self) -> &SceneConfig {
        &self.cfg
    }

    /// Joint limits of the hand, rad.
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// Current phase of the grasp cycle.
    pub fn phase(&self) -> Phase {
        self.trial.phase
    }

    /// Physics step length, s.
    pub fn dt(&self) -> f32 {
        self.dt
    }

    /// Total physics steps since construction (for throughput figures).
    pub fn total_steps(&self) -> u64 {
        self.trial.steps
    }

    /// Number of objects N.
    pub fn num_objects(&self) -> usize {
        self.objects.len()
    }

    /// Source and destination bin footprints.
    pub fn bins(&self) -> (BinBox, BinBox) {
        (self.source, self.destination)
    }

    /// Read access to the rapier world (bodies, colliders, contacts).
    pub fn physics(&self) -> &PhysicsWorld {
        &self.pw
    }

    /// Positions of all objects, m (allocates).
    pub fn object_positions(&self) -> Vec<[f32; 3]> {
        self.objects
            .iter()
            .map(|(b, _)| {
                let t = self.pw.bodies[*b].translation();
                [t.x, t.y, t.z]
            })
            .collect()
    }

    /// Current (true) joint configuration, rad. The noisy encoder read-out is in `sensors()`.
    pub fn hand_config(&self) -> HandConfig {
        self.trial.qm
    }

    /// World pose of the hand frame (palm face centre, +z out of the palm).
    pub fn hand_pose(&self) -> Pose {
        self.trial.hand_pose
    }

    /// The latest sensor frame (updated after every tick and phase call; no allocation).
    pub fn sensors(&self) -> &SensorFrame {
        &self.trial.sensors
    }

    /// Whether each finger's proximal link has broken away.
    pub fn broke_away(&self) -> [bool; 3] {
        self.trial.broke
    }
}

/// A small world for the unit tests beside each part of the impl: `count` objects, 2 cached
/// piles.
#[cfg(test)]
pub(super) fn test_world(count: usize) -> GraspWorld {
    let mut c = SceneConfig::default();
    c.pile.count = count;
    c.pile.cache_size = 2;
    GraspWorld::new(c, 3).expect("world")
}
