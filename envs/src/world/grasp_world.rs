//! [`GraspWorld`]: the pile, the kinematic Barrett hand and the tick-level grasp API.

use rand::Rng as _;
use rapier3d::prelude::*;

use super::config::{AimMode, Domain, SceneConfig};
use super::hand::{
    HandConfig, HandPoses, JointLimits, LinkId, NUM_FINGERS, PreGrasp, finger_poses,
    forward_kinematics,
};
use super::scene::{self, BinBox, HandBodies};
use super::sensors::{NUM_TAXELS, SensorFrame, TAXELS_PER_PAD, palm_cell_index};
use crate::error::{Error, Result};
use mogt_mdp::seed::{Rng, rng_from_seed, substream};

/// Where each object is. The four counts always sum to N.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct ObjectCounts {
    /// Objects over the source bin (resting in it or falling into it).
    pub source: usize,
    /// Objects above the rim near the hand.
    pub hand: usize,
    /// Objects over the destination bin.
    pub destination: usize,
    /// Objects anywhere else (on the ground outside the bins).
    pub spilled: usize,
}

impl ObjectCounts {
    /// source + hand + destination + spilled.
    pub fn total(&self) -> usize {
        self.source + self.hand + self.destination + self.spilled
    }
}

/// Phase of the grasp cycle; calls check it and return [`Error::InvalidPhase`] otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Hand parked above the bins, open: `approach` is allowed.
    Parked,
    /// Hand in the pile after `approach`: ticks, `reopen` and `lift` are allowed.
    InPile,
    /// Hand lifted above the source bin: `carry_and_release` / `drop_back` are allowed.
    Lifted,
}

/// Result of [`GraspWorld::approach`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachReport {
    /// Palm (hand frame origin) height above the bin floor at the end of the descent, m.
    pub palm_height: f32,
    /// True when the descent ended because the palm pressed the pile.
    pub pressed: bool,
    /// Physics steps taken.
    pub steps: u32,
    /// Approach point [x, y], m, and hand yaw, rad, actually used.
    pub target: [f32; 3],
}

/// Result of [`GraspWorld::plan_footprint_aim`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootprintAim {
    /// Approach point [x, y], m, and hand yaw, rad.
    pub target: [f32; 3],
    /// Settled objects inside the capture footprint at that pose, averaged over the 3 x 3
    /// placement offsets.
    pub count: f32,
}

/// Result of one control tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TickReport {
    /// Joint motion of each finger during the tick (|d proximal| + |d distal|), rad.
    pub progress: [f32; 3],
    /// Whether each finger's proximal link has broken away (TorqueSwitch engaged).
    pub broke_away: [bool; 3],
    /// Normal contact force on each proximal link at the end of the tick, N.
    pub proximal_force: [f32; 3],
    /// Normal contact force on each distal link at the end of the tick, N.
    pub distal_force: [f32; 3],
    /// Normal contact force on the palm at the end of the tick, N.
    pub palm_force: f32,
    /// True when no joint moved during the tick.
    pub stalled: bool,
}

/// Result of [`GraspWorld::close_to_stop`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CloseReport {
    /// Control ticks taken.
    pub ticks: u32,
    /// Final joint configuration, rad.
    pub final_config: HandConfig,
}

/// Result of [`GraspWorld::lift`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiftReport {
    /// Objects held after the lift and hold.
    pub in_hand: usize,
    /// Counts after the lift.
    pub counts: ObjectCounts,
    /// Physics steps taken.
    pub steps: u32,
}

/// Result of [`GraspWorld::carry_and_release`] / [`GraspWorld::drop_back`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReleaseReport {
    /// Counts after the released objects settled.
    pub counts: ObjectCounts,
    /// Objects that landed in the destination bin during this call.
    pub transferred: usize,
    /// Physics steps taken.
    pub steps: u32,
}

/// Contact forces on the hand links after the last physics step, N.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct LinkForces {
    palm: f32,
    proximal: [f32; 3],
    distal: [f32; 3],
}

#[derive(Clone)]
struct Snapshot {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    top: f32,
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
    dead: [bool; NUM_TAXELS],
    pile_top: f32,
    steps: u64,
}

impl std::fmt::Debug for GraspWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GraspWorld")
            .field("seed", &self.seed)
            .field("phase", &self.phase)
            .field("q", &self.q)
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
        let base = Snapshot {
            bodies: pw.bodies.clone(),
            colliders: pw.colliders.clone(),
            islands: pw.islands.clone(),
            broad_phase: pw.broad_phase.clone(),
            narrow_phase: pw.narrow_phase.clone(),
            impulse_joints: pw.impulse_joints.clone(),
            multibody_joints: pw.multibody_joints.clone(),
            top: 0.0,
        };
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
            phase: Phase::Parked,
            q: HandConfig::default(),
            qm: HandConfig::default(),
            pregrasp: HandConfig::default(),
            broke: [false; 3],
            hand_pose: Pose::IDENTITY,
            forces: LinkForces::default(),
            sensors: SensorFrame::default(),
            rng: rng_from_seed(substream(seed, 1)),
            dead,
            pile_top: 0.0,
            steps: 0,
        };
        if w.hand.motors.is_some() {
            // Dynamic links must start jointed, not heaped at the build position.
            w.hand_pose = w.park_pose(w.source.centre);
            w.teleport_hand();
            w.base = w.snapshot(0.0);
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
        self.phase
    }

    /// Physics step length, s.
    pub fn dt(&self) -> f32 {
        self.dt
    }

    /// Total physics steps since construction (for throughput figures).
    pub fn total_steps(&self) -> u64 {
        self.steps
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
        self.qm
    }

    /// World pose of the hand frame (palm face centre, +z out of the palm).
    pub fn hand_pose(&self) -> Pose {
        self.hand_pose
    }

    /// The latest sensor frame (updated after every tick and phase call; no allocation).
    pub fn sensors(&self) -> &SensorFrame {
        &self.sensors
    }

    /// Whether each finger's proximal link has broken away.
    pub fn broke_away(&self) -> [bool; 3] {
        self.broke
    }

    fn snapshot(&self, top: f32) -> Snapshot {
        Snapshot {
            bodies: self.pw.bodies.clone(),
            colliders: self.pw.colliders.clone(),
            islands: self.pw.islands.clone(),
            broad_phase: self.pw.broad_phase.clone(),
            narrow_phase: self.pw.narrow_phase.clone(),
            impulse_joints: self.pw.impulse_joints.clone(),
            multibody_joints: self.pw.multibody_joints.clone(),
            top,
        }
    }

    fn restore(pw: &mut PhysicsWorld, s: &Snapshot) {
        pw.bodies.clone_from(&s.bodies);
        pw.colliders.clone_from(&s.colliders);
        pw.islands.clone_from(&s.islands);
        pw.broad_phase.clone_from(&s.broad_phase);
        pw.narrow_phase.clone_from(&s.narrow_phase);
        pw.impulse_joints.clone_from(&s.impulse_joints);
        pw.multibody_joints.clone_from(&s.multibody_joints);
    }

    fn build_pile(&mut self, index: usize) -> Snapshot {
        self.redrop(index, 0);
        let max = self.cfg.pile.max_settle_steps;
        for i in 0..max {
            self.pw.step();
            if i > 30 && i % 10 == 0 {
                let all_asleep = self
                    .objects
                    .iter()
                    .all(|(b, _)| self.pw.bodies[*b].is_sleeping());
                if all_asleep {
                    break;
                }
            }
        }
        let top = self
            .objects
            .iter()
            .map(|(b, _)| self.pw.bodies[*b].translation().z)
            .fold(0.0, f32::max);
        let r = (0..self.objects.len())
            .map(|i| scene::bounding_radius(&self.cfg.pile, scene::shape_of(&self.cfg.pile, i)))
            .fold(0.0, f32::max);
        self.snapshot(top + r)
    }

    /// Re-drops pile `index` from its seeded poses and runs `steps` physics steps of the bare
    /// pile settling (hand parked, no sensors). Leaves the world parked on that unsettled pile;
    /// for benchmarks of the bare pile's step cost and for pictures of the drop.
    pub fn redrop(&mut self, index: usize, steps: u32) {
        Self::restore(&mut self.pw, &self.base);
        let mut rng = rng_from_seed(substream(substream(self.seed, 0), index as u64));
        let poses = scene::drop_poses(&self.cfg.pile, &self.source, &mut rng);
        for ((b, _), pose) in self.objects.iter().zip(poses) {
            let body = &mut self.pw.bodies[*b];
            body.set_position(pose, true);
            body.set_linvel(Vector::ZERO, true);
            body.set_angvel(Vector::ZERO, true);
        }
        for _ in 0..steps {
            self.pw.step();
            self.steps += 1;
        }
        self.phase = Phase::Parked;
    }

    /// Runs `steps` bare physics steps with the hand held where it is (no breakaway rule, no
    /// sensor update, no phase change); for benchmarks and for letting a scene settle.
    pub fn step_idle(&mut self, steps: u32) {
        for _ in 0..steps {
            self.pw.step();
            self.steps += 1;
        }
    }

    /// Makes sure pile `index` (0..cache_size) is settled and cached. Building a pile that is
    /// not cached yet discards the current scene: call [`Self::reset`] afterwards.
    pub fn prepare_pile(&mut self, index: usize) -> Result<()> {
        if index >= self.cache.len() {
            return Err(Error::config(
                "pile index",
                format!("{index} >= cache_size"),
            ));
        }
        if self.cache[index].is_none() {
            let s = self.build_pile(index);
            self.cache[index] = Some(s);
        }
        Ok(())
    }

    /// Starts a trial: restores settled pile `pile_seed % cache_size` exactly (cloning the
    /// cached sets; dropped and settled on first use), parks the hand open above the source bin
    /// and seeds the trial's random stream (approach jitter, "real" perturbations) from
    /// `pile_seed`. No allocation once the pile is cached.
    pub fn reset(&mut self, pile_seed: u64) -> Result<()> {
        let index = (pile_seed % self.cache.len() as u64) as usize;
        self.prepare_pile(index)?;
        if let Some(s) = &self.cache[index] {
            Self::restore(&mut self.pw, s);
            self.pile_top = s.top;
        }
        self.rng = rng_from_seed(substream(substream(self.seed, 1), pile_seed));
        self.q = HandConfig::default();
        self.pregrasp = HandConfig::default();
        self.broke = [false; 3];
        self.phase = Phase::Parked;
        self.hand_pose = self.park_pose(self.source.centre);
        self.teleport_hand();
        if self.cfg.domain == Domain::Real {
            self.perturb_objects();
        }
        self.forces = LinkForces::default();
        self.update_sensors();
        Ok(())
    }

    fn perturb_objects(&mut self) {
        let r = self.cfg.real.clone();
        let (f0, m0) = (self.cfg.pile.friction, self.cfg.pile.mass);
        for i in 0..self.objects.len() {
            let fj = 1.0 + r.friction_jitter * (2.0 * self.rng.random::<f32>() - 1.0);
            let mj = 1.0 + r.mass_jitter * (2.0 * self.rng.random::<f32>() - 1.0);
            let c = &mut self.pw.colliders[self.objects[i].1];
            c.set_friction(f0 * fj);
            c.set_mass(m0 * mj);
        }
    }

    /// Hand frame pose facing down (+z_h = world -z) at `xy`, palm height `z`, yaw `yaw`.
    fn down_pose(x: f32, y: f32, z: f32, yaw: f32) -> Pose {
        let rot = Rotation::from_rotation_z(yaw) * Rotation::from_rotation_x(std::f32::consts::PI);
        Pose::from_parts(Vector::new(x, y, z), rot)
    }

    fn park_pose(&self, xy: [f32; 2]) -> Pose {
        let z = self.source.height + 0.35;
        Self::down_pose(xy[0], xy[1], z, 0.0)
    }

    fn link_world_poses(&self, q: &HandConfig, hand_pose: &Pose) -> (Pose, HandPoses) {
        let p = forward_kinematics(&self.cfg.hand, q);
        (*hand_pose, p)
    }

    /// Sets every hand body exactly to its pose (no induced velocity).
    fn teleport_hand(&mut self) {
        let (h, p) = self.link_world_poses(&self.q, &self.hand_pose);
        let hb = self.hand;
        let mut set = |b: RigidBodyHandle, pose: Pose| {
            let body = &mut self.pw.bodies[b];
            body.set_position(pose, true);
            body.set_next_kinematic_position(pose);
        };
        set(hb.palm.0, h);
        for k in 0..2 {
            set(hb.knuckle[k], h * p.knuckle[k]);
        }
        for k in 0..NUM_FINGERS {
            set(hb.proximal[k].0, h * p.proximal[k]);
            set(hb.distal[k].0, h * p.distal[k]);
        }
        if hb.motors.is_some() {
            for k in 0..NUM_FINGERS {
                for b in [hb.proximal[k].0, hb.distal[k].0] {
                    let body = &mut self.pw.bodies[b];
                    body.set_linvel(Vector::ZERO, true);
                    body.set_angvel(Vector::ZERO, true);
                }
            }
            self.set_motor_targets(&self.q.clone());
        }
        self.qm = self.q;
    }

    /// Motor set-points of the finger joints (`drive = motor`; no-op otherwise).
    fn set_motor_targets(&mut self, q: &HandConfig) {
        let Some(motors) = self.hand.motors else {
            return;
        };
        let (stiff, damp) = (self.cfg.hand.motor_stiffness, self.cfg.hand.motor_damping);
        for (k, pair) in motors.iter().enumerate() {
            for (j, target) in pair.iter().zip([q.proximal[k], q.distal[k]]) {
                if let Some(joint) = self.pw.impulse_joints.get_mut(*j, true) {
                    joint
                        .data
                        .set_motor_position(JointAxis::AngX, -target, stiff, damp);
                }
            }
        }
    }

    /// Joint angles of the motor-driven links (the encoders); `q` for kinematic links.
    fn measured_joints(&self) -> HandConfig {
        let Some(motors) = self.hand.motors else {
            return self.q;
        };
        let mut m = self.q;
        for (k, pair) in motors.iter().enumerate() {
            let mut a = [0.0f32; 2];
            for (v, j) in a.iter_mut().zip(pair) {
                if let Some(joint) = self.pw.impulse_joints.get(*j) {
                    let r1 = *self.pw.bodies[joint.body1()].rotation();
                    let r2 = *self.pw.bodies[joint.body2()].rotation();
                    let rel = (r1 * joint.data.local_frame1.rotation).inverse()
                        * (r2 * joint.data.local_frame2.rotation);
                    let s = if rel.w < 0.0 { -1.0 } else { 1.0 };
                    *v = -2.0 * (s * rel.x).clamp(-1.0, 1.0).asin();
                }
            }
            m.proximal[k] = a[0];
            m.distal[k] = a[1];
        }
        m
    }

    /// Keeps motor set-points within `motor_lead` of the measured joints, so a blocked link
    /// stalls its drive (`drive = motor`; identity otherwise).
    fn lead_clamped(&self, mut q: HandConfig) -> HandConfig {
        if self.hand.motors.is_none() {
            return q;
        }
        let lead = self.cfg.hand.motor_lead;
        for k in 0..NUM_FINGERS {
            let (p, d) = (self.qm.proximal[k], self.qm.distal[k]);
            q.proximal[k] = q.proximal[k].clamp(p - lead, p + lead);
            q.distal[k] = q.distal[k].clamp(d - lead, d + lead);
        }
        q
    }

    /// One physics step moving the hand to (`q`, `hand_pose`) by the end of the step.
    fn step_to(&mut self, q: HandConfig, hand_pose: Pose) {
        self.q = q;
        self.hand_pose = hand_pose;
        let (h, p) = self.link_world_poses(&q, &hand_pose);
        let hb = self.hand;
        let bodies = &mut self.pw.bodies;
        bodies[hb.palm.0].set_next_kinematic_position(h);
        for k in 0..2 {
            bodies[hb.knuckle[k]].set_next_kinematic_position(h * p.knuckle[k]);
        }
        if hb.motors.is_some() {
            self.set_motor_targets(&q);
        } else {
            for k in 0..NUM_FINGERS {
                bodies[hb.proximal[k].0].set_next_kinematic_position(h * p.proximal[k]);
                bodies[hb.distal[k].0].set_next_kinematic_position(h * p.distal[k]);
            }
        }
        self.pw.step();
        self.steps += 1;
        self.qm = self.measured_joints();
        self.forces = self.measure_forces();
    }

    fn collider_force(&self, c: ColliderHandle) -> f32 {
        let mut impulse = 0.0;
        for pair in self.pw.narrow_phase.contact_pairs_with(c) {
            for m in pair.solver_manifolds() {
                for pt in &m.points {
                    impulse += pt.data.impulse;
                }
            }
        }
        impulse / self.dt
    }

    fn measure_forces(&self) -> LinkForces {
        let hb = &self.hand;
        LinkForces {
            palm: self.collider_force(hb.palm.1),
            proximal: [0, 1, 2].map(|k| self.collider_force(hb.proximal[k].1)),
            distal: [0, 1, 2].map(|k| self.collider_force(hb.distal[k].1)),
        }
    }

    /// Lowest world z of finger `k`'s links (box corners at the link ends) for `q`.
    fn finger_lowest_z(&self, q: &HandConfig, k: usize) -> f32 {
        let spec = &self.cfg.hand;
        let (prox, dist) = finger_poses(spec, q, k);
        let t = spec.finger_thickness;
        let mut low = f32::INFINITY;
        for (pose, len) in [(prox, spec.a2), (dist, spec.a3)] {
            for (y, z) in [(0.0, 0.0), (0.0, len), (-t, len), (-t, 0.0)] {
                let w = self
                    .hand_pose
                    .transform_point(pose.transform_point(Vector::new(0.0, y, z)));
                low = low.min(w.z);
            }
        }
        low
    }

    fn lowest_hand_z(&self, q: &HandConfig) -> f32 {
        (0..NUM_FINGERS)
            .map(|k| self.finger_lowest_z(q, k))
            .fold(self.hand_pose.translation.z, f32::min)
    }

    /// Approaches above `target_xy` (pile centre plus seeded jitter when `None`) with a seeded
    /// random yaw, sets the pre-grasp, and descends until the palm presses the pile top, a
    /// finger nears the floor, or the palm reaches `motion.min_palm_height`.
    pub fn approach(
        &mut self,
        pregrasp: &PreGrasp,
        target_xy: Option<[f32; 2]>,
    ) -> Result<ApproachReport> {
        let m = &self.cfg.motion;
        let xy = match target_xy {
            Some(xy) => {
                if !(xy[0].is_finite() && xy[1].is_finite()) {
                    return Err(Error::config("target_xy", "must be finite"));
                }
                xy
            }
            None => {
                let j = m.target_jitter;
                let (c, yaw) = match m.aim {
                    AimMode::Footprint => {
                        let [x, y, yaw] = self.plan_footprint_aim().target;
                        ([x, y], Some(yaw))
                    }
                    AimMode::Densest if m.aim_radius > 0.0 => {
                        (self.densest_point(m.aim_radius), None)
                    }
                    AimMode::Densest => (self.source.centre, None),
                };
                let xy = [
                    c[0] + j * (2.0 * self.rng.random::<f32>() - 1.0),
                    c[1] + j * (2.0 * self.rng.random::<f32>() - 1.0),
                ];
                if let Some(yaw) = yaw {
                    return self.approach_pose(pregrasp, xy, yaw);
                }
                xy
            }
        };
        let yaw = m.yaw_jitter_deg.to_radians() * (2.0 * self.rng.random::<f32>() - 1.0);
        self.approach_pose(pregrasp, xy, yaw)
    }

    /// The object position (x, y) in the source bin with the most other objects within
    /// `radius` (ties: lowest index), or the bin centre when the bin is empty. O(N^2), no
    /// allocation. Stands in for the paper's camera choosing where to insert the hand.
    pub fn densest_point(&self, radius: f32) -> [f32; 2] {
        let r2 = radius * radius;
        let margin = self.cfg.motion.wall_margin;
        let mut best = (0usize, self.source.centre);
        let mut found = false;
        for (i, (bi, _)) in self.objects.iter().enumerate() {
            let p = self.pw.bodies[*bi].translation();
            if !self.source.contains_xy(p.x, p.y, -margin) || p.z > self.source.height {
                continue;
            }
            let mut n = 0;
            for (j, (bj, _)) in self.objects.iter().enumerate() {
                if i == j {
                    continue;
                }
                let q = self.pw.bodies[*bj].translation();
                let (dx, dy) = (q.x - p.x, q.y - p.y);
                if dx * dx + dy * dy <= r2 && q.z <= self.source.height {
                    n += 1;
                }
            }
            if !found || n > best.0 {
                best = (n, [p.x, p.y]);
                found = true;
            }
        }
        best.1
    }

    /// The approach that puts the most settled objects inside the hand's capture footprint
    /// (`motion.footprint`): every object resting in the source bin (inside the wall margin) is
    /// tried as the palm centre with `yaw_steps` yaws; the first best wins. Falls back to the
    /// densest spot with yaw 0 (count 0) when no object qualifies. Reads only object positions
    /// (what a camera gives); O(N^2 * yaw_steps), no allocation.
    pub fn plan_footprint_aim(&self) -> FootprintAim {
        let m = &self.cfg.motion;
        let fp = &m.footprint;
        let rim = self.source.height;
        let margin = m.wall_margin;
        let r2 = fp.centre_radius * fp.centre_radius;
        let d = fp.placement_error;
        let mut best: Option<(u32, [f32; 3])> = None;
        for (bi, _) in &self.objects {
            let c = self.pw.bodies[*bi].translation();
            if !self.source.contains_xy(c.x, c.y, -margin) || c.z > rim {
                continue;
            }
            for k in 0..fp.yaw_steps {
                let yaw = std::f32::consts::TAU * k as f32 / fp.yaw_steps as f32;
                let (sn, cs) = yaw.sin_cos();
                let mut n = 0u32;
                for (bj, _) in &self.objects {
                    let p = self.pw.bodies[*bj].translation();
                    if p.z > rim {
                        continue;
                    }
                    let (dx, dy) = (p.x - c.x, p.y - c.y);
                    // Hand frame of `down_pose(.., yaw)`: world xy = Rz(yaw) (x_h, -y_h).
                    let (xh, yh) = (cs * dx + sn * dy, sn * dx - cs * dy);
                    // Robust to the placement error: the palm centre shifted by each of
                    // the 3 x 3 offsets in +-`placement_error` (hand frame).
                    for ox in [-d, 0.0, d] {
                        for oy in [-d, 0.0, d] {
                            let (x, y) = (xh - ox, yh - oy);
                            let in_centre = x * x + y * y <= r2;
                            let in_row = (fp.row_x[0]..=fp.row_x[1]).contains(&x)
                                && (fp.row_y[0]..=fp.row_y[1]).contains(&y);
                            n += u32::from(in_centre || in_row);
                        }
                    }
                }
                if best.is_none_or(|(b, _)| n > b) {
                    best = Some((n, [c.x, c.y, yaw]));
                }
            }
        }
        match best {
            Some((n, target)) => FootprintAim {
                target,
                count: n as f32 / 9.0,
            },
            None => {
                let c = self.densest_point(m.aim_radius.max(1e-3));
                FootprintAim {
                    target: [c[0], c[1], 0.0],
                    count: 0.0,
                }
            }
        }
    }

    /// [`Self::approach`] with an explicit point and yaw (rad).
    pub fn approach_pose(
        &mut self,
        pregrasp: &PreGrasp,
        xy: [f32; 2],
        yaw: f32,
    ) -> Result<ApproachReport> {
        if self.phase != Phase::Parked {
            return Err(Error::InvalidPhase(format!(
                "approach needs a parked hand, phase is {:?}",
                self.phase
            )));
        }
        let pg = HandConfig::from_pregrasp(pregrasp);
        if !pg.to_array().iter().all(|v| v.is_finite()) {
            return Err(Error::config("pregrasp", "must be finite"));
        }
        let pg = pg.clamped(&self.limits);
        let mut xy = xy;
        if self.cfg.domain == Domain::Real {
            let s = self.cfg.real.approach_noise;
            xy[0] += s * gauss(&mut self.rng);
            xy[1] += s * gauss(&mut self.rng);
        }
        // Keep the palm centre well inside the bin so fingers do not rake the walls.
        let margin = self.cfg.motion.wall_margin;
        for (a, v) in xy.iter_mut().enumerate() {
            let lo = self.source.centre[a] - (self.source.half[a] - margin).max(0.0);
            let hi = self.source.centre[a] + (self.source.half[a] - margin).max(0.0);
            *v = v.clamp(lo, hi);
        }
        self.pregrasp = pg;
        self.q = pg;
        self.broke = [false; 3];
        self.sensors.pregrasp = pg.to_array();
        // Start with the lowest hand point just above the pile top.
        self.hand_pose = Self::down_pose(xy[0], xy[1], 0.0, yaw);
        let low = self.lowest_hand_z(&pg);
        let z0 = self.pile_top + 0.01 - low;
        self.hand_pose = Self::down_pose(xy[0], xy[1], z0, yaw);
        self.teleport_hand();
        let m = self.cfg.motion.clone();
        let dz = m.descend_speed * self.dt;
        let mut steps = 0;
        let mut pressed = false;
        let max_steps = ((z0 / dz).ceil() as u32 + 10).min(2000);
        while steps < max_steps {
            let mut next = self.hand_pose;
            next.translation.z -= dz;
            // The lowest point moves with the palm.
            let low = self.lowest_hand_z(&pg) - dz;
            if next.translation.z < m.min_palm_height || low < m.floor_clearance {
                break;
            }
            self.step_to(pg, next);
            steps += 1;
            if self.forces.palm > m.press_force {
                pressed = true;
                break;
            }
            let fmax = self
                .forces
                .proximal
                .iter()
                .chain(&self.forces.distal)
                .copied()
                .fold(0.0, f32::max);
            if fmax > 3.0 * self.cfg.hand.breakaway_force {
                break;
            }
        }
        self.phase = Phase::InPile;
        self.update_sensors();
        Ok(ApproachReport {
            palm_height: self.hand_pose.translation.z,
            pressed,
            steps,
            target: [xy[0], xy[1], yaw],
        })
    }

    fn require(&self, phase: Phase, what: &str) -> Result<()> {
        if self.phase == phase {
            Ok(())
        } else {
            Err(Error::InvalidPhase(format!(
                "{what} needs phase {phase:?}, phase is {:?}",
                self.phase
            )))
        }
    }

    fn actuation_scale(&mut self) -> f32 {
        if self.cfg.domain == Domain::Real {
            (1.0 + self.cfg.real.actuation_noise * gauss(&mut self.rng)).max(0.0)
        } else {
            1.0
        }
    }

    /// One control tick towards a free 7-joint target (clamped to the limits): every joint
    /// moves towards its target at its maximum speed for `steps_per_tick` physics steps. A
    /// proximal link whose contact force exceeds `breakaway_force` breaks away and no longer
    /// closes (until it is commanded to open); a distal link stops closing above
    /// `distal_stop_force`; no link closes into the bin floor.
    pub fn command_joints(&mut self, target: &HandConfig) -> Result<TickReport> {
        self.require(Phase::InPile, "command_joints")?;
        if !target.to_array().iter().all(|v| v.is_finite()) {
            return Err(Error::config("target", "joint targets must be finite"));
        }
        let target = target.clamped(&self.limits);
        Ok(self.tick(Drive::Targets(target)))
    }

    /// One control tick of the Barrett coupled drive: each finger's motor is commanded by
    /// `proximal_delta[k]` rad (positive closes). Before breakaway the proximal moves by it and
    /// the distal by a third of it; after breakaway a closing command moves the distal alone
    /// (at most `distal_speed`); an opening command opens both (coupled) and clears the
    /// breakaway. Increments beyond `proximal_speed * tick` are cut. Spread is held.
    pub fn command_flex(&mut self, proximal_delta: [f32; 3]) -> Result<TickReport> {
        self.require(Phase::InPile, "command_flex")?;
        if !proximal_delta.iter().all(|v| v.is_finite()) {
            return Err(Error::config("proximal_delta", "must be finite"));
        }
        Ok(self.tick(Drive::Flex(proximal_delta)))
    }

    /// Closes all fingers at full speed until no joint moves for `motion.stall_ticks` ticks or
    /// `max_ticks` ticks pass.
    pub fn close_to_stop(&mut self, max_ticks: u32) -> Result<CloseReport> {
        self.require(Phase::InPile, "close_to_stop")?;
        let full = self.cfg.hand.proximal_speed * self.dt * self.cfg.physics.steps_per_tick as f32;
        let mut stall = 0;
        let mut ticks = 0;
        while ticks < max_ticks {
            let r = self.tick(Drive::Flex([full; 3]));
            ticks += 1;
            if r.stalled {
                stall += 1;
                if stall >= self.cfg.motion.stall_ticks {
                    break;
                }
            } else {
                stall = 0;
            }
        }
        Ok(CloseReport {
            ticks,
            final_config: self.qm,
        })
    }

    fn tick(&mut self, drive: Drive) -> TickReport {
        let spec = self.cfg.hand.clone();
        let n = self.cfg.physics.steps_per_tick;
        let vp = spec.proximal_speed * self.dt;
        let vd = spec.distal_speed * self.dt;
        let vs = spec.spread_speed * self.dt;
        let start = self.q;
        let mut remaining = match drive {
            Drive::Flex(d) => d.map(|v| v.clamp(-vp * n as f32, vp * n as f32)),
            Drive::Targets(_) => [0.0; 3],
        };
        let scale = [
            self.actuation_scale(),
            self.actuation_scale(),
            self.actuation_scale(),
        ];
        let floor = self.cfg.motion.floor_clearance;
        let m = &self.cfg.motion;
        let (press, press_force, descend, min_palm) = (
            m.press_while_closing && self.phase == Phase::InPile,
            m.press_force,
            m.descend_speed,
            m.min_palm_height,
        );
        for _ in 0..n {
            let mut q = self.q;
            let f = self.forces;
            if let Drive::Targets(t) = drive {
                q.spread += (t.spread - q.spread).clamp(-vs, vs);
            }
            for k in 0..NUM_FINGERS {
                let (mut dp, mut dd);
                match drive {
                    Drive::Targets(t) => {
                        dp = (t.proximal[k] - q.proximal[k]).clamp(-vp, vp);
                        dd = (t.distal[k] - q.distal[k]).clamp(-vd, vd);
                        if dp > 0.0 && (self.broke[k] || f.proximal[k] > spec.breakaway_force) {
                            self.broke[k] = true;
                            dp = 0.0;
                        }
                        if dp < 0.0 {
                            self.broke[k] = false;
                        }
                        if dd > 0.0 && f.distal[k] > spec.distal_stop_force {
                            dd = 0.0;
                        }
                    }
                    Drive::Flex(_) => {
                        let s = remaining[k].clamp(-vp, vp);
                        remaining[k] -= s;
                        if s > 0.0 {
                            if !self.broke[k] && f.proximal[k] > spec.breakaway_force {
                                self.broke[k] = true;
                            }
                            let distal_free = f.distal[k] <= spec.distal_stop_force;
                            if self.broke[k] {
                                dp = 0.0;
                                dd = if distal_free { s.min(vd) } else { 0.0 };
                            } else {
                                dp = s;
                                dd = if distal_free { s / 3.0 } else { 0.0 };
                            }
                        } else if s < 0.0 {
                            self.broke[k] = false;
                            dp = s;
                            dd = s / 3.0;
                        } else {
                            dp = 0.0;
                            dd = 0.0;
                        }
                    }
                }
                dp *= scale[k];
                dd *= scale[k];
                let mut cand = q;
                cand.proximal[k] = (q.proximal[k] + dp).clamp(0.0, self.limits.proximal_max);
                cand.distal[k] = (q.distal[k] + dd).clamp(0.0, self.limits.distal_max);
                let closing = dp > 0.0 || dd > 0.0;
                if closing && self.finger_lowest_z(&cand, k) < floor {
                    // Closing would drive the link into the bin floor: hold this finger.
                    if self.finger_lowest_z(&q, k) >= floor || dp <= 0.0 {
                        continue;
                    }
                }
                q = cand;
            }
            let mut pose = self.hand_pose;
            if press && f.palm < press_force {
                let low = self.lowest_hand_z(&q);
                let dz = (descend * self.dt)
                    .min(low - floor)
                    .min(pose.translation.z - min_palm)
                    .max(0.0);
                pose.translation.z -= dz;
            }
            let q = self.lead_clamped(q);
            self.step_to(q, pose);
        }
        self.update_sensors();
        let progress: [f32; 3] = std::array::from_fn(|k| {
            (self.q.proximal[k] - start.proximal[k]).abs()
                + (self.q.distal[k] - start.distal[k]).abs()
        });
        let stalled =
            progress.iter().all(|p| *p < 1e-6) && (self.q.spread - start.spread).abs() < 1e-6;
        TickReport {
            progress,
            broke_away: self.broke,
            proximal_force: self.forces.proximal,
            distal_force: self.forces.distal,
            palm_force: self.forces.palm,
            stalled,
        }
    }

    /// Re-grasp: opens the fingers back to the trial's pre-grasp in place (no lift), clearing
    /// the breakaway; returns the ticks taken.
    pub fn reopen(&mut self) -> Result<u32> {
        self.require(Phase::InPile, "reopen")?;
        let target = self.pregrasp;
        let mut ticks = 0;
        self.broke = [false; 3];
        while ticks < 200 {
            let r = self.tick(Drive::Targets(target));
            ticks += 1;
            let diff = self
                .q
                .to_array()
                .iter()
                .zip(target.to_array())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f32::max);
            if diff < 1e-5 || r.stalled {
                break;
            }
        }
        self.broke = [false; 3];
        Ok(ticks)
    }

    /// Moves the palm in a straight line to `goal` at `speed` (joints held), then holds still
    /// for up to `hold` s, ending early once every object above the rim moves slower than
    /// `motion.held_speed`. Returns physics steps taken.
    fn move_palm(&mut self, goal: Vector, speed: f32, hold: f32, squeeze: bool) -> u32 {
        let start = self.hand_pose.translation;
        let dist = (goal - start).length();
        let n = (dist / (speed * self.dt)).ceil().max(1.0) as u32;
        for i in 1..=n {
            let mut pose = self.hand_pose;
            pose.translation = start + (goal - start) * (i as f32 / n as f32);
            let q = if squeeze { self.squeeze_q() } else { self.q };
            self.step_to(q, pose);
        }
        let hold_steps = (hold / self.dt).ceil() as u32;
        let min_hold = (0.05 / self.dt).ceil() as u32;
        let mut steps = n;
        for i in 0..hold_steps {
            let pose = self.hand_pose;
            let q = if squeeze { self.squeeze_q() } else { self.q };
            self.step_to(q, pose);
            steps += 1;
            if i + 1 >= min_hold && i % 3 == 2 && self.airborne_settled() {
                break;
            }
        }
        steps
    }

    /// The motors stay on while the hand moves: one physics step of the coupled closing drive
    /// at full speed under the breakaway and distal stop rules (no floor check: the hand is
    /// leaving the bin).
    fn squeeze_q(&mut self) -> HandConfig {
        let spec = &self.cfg.hand;
        let vp = spec.proximal_speed * self.dt;
        let vd = spec.distal_speed * self.dt;
        let f = self.forces;
        let mut q = self.q;
        for k in 0..NUM_FINGERS {
            if !self.broke[k] && f.proximal[k] > spec.breakaway_force {
                self.broke[k] = true;
            }
            let distal_free = f.distal[k] <= spec.distal_stop_force;
            let (dp, dd) = if self.broke[k] {
                (0.0, if distal_free { vd.min(vp) } else { 0.0 })
            } else {
                (vp, if distal_free { vp / 3.0 } else { 0.0 })
            };
            q.proximal[k] = (q.proximal[k] + dp).min(self.limits.proximal_max);
            q.distal[k] = (q.distal[k] + dd).min(self.limits.distal_max);
        }
        self.lead_clamped(q)
    }

    /// True when every object above the rim moves slower than `held_speed`.
    fn airborne_settled(&self) -> bool {
        let rim = self.source.height;
        let v = self.cfg.motion.held_speed;
        self.objects.iter().all(|(b, _)| {
            let body = &self.pw.bodies[*b];
            body.translation().z <= rim || body.linvel().length() < v
        })
    }

    /// Lifts the hand `motion.lift_height` straight up, holds, and counts the objects held.
    pub fn lift(&mut self) -> Result<LiftReport> {
        self.require(Phase::InPile, "lift")?;
        let goal = self.hand_pose.translation + Vector::new(0.0, 0.0, self.cfg.motion.lift_height);
        let m = &self.cfg.motion;
        let (speed, hold) = (m.lift_speed, m.hold_time);
        let squeeze = self.cfg.motion.squeeze_while_lifting;
        let steps = self.move_palm(goal, speed, hold, squeeze);
        self.phase = Phase::Lifted;
        self.update_sensors();
        let counts = self.counts();
        Ok(LiftReport {
            in_hand: counts.hand,
            counts,
            steps,
        })
    }

    fn open_and_wait(&mut self) -> u32 {
        let target = HandConfig {
            spread: self.q.spread,
            ..HandConfig::default()
        };
        let n = self.cfg.physics.steps_per_tick;
        let mut steps = 0;
        self.broke = [false; 3];
        for _ in 0..100 {
            let before = self.q;
            self.tick(Drive::Targets(target));
            steps += n;
            if before == self.q {
                break;
            }
        }
        let hold = self.cfg.motion.release_time;
        let speed = self.cfg.motion.lift_speed;
        let here = self.hand_pose.translation;
        steps += self.move_palm(here, speed, hold, false);
        steps
    }

    /// Carries the lifted hand over the destination bin, opens it, waits for the objects to
    /// land, and parks the hand there (phase `Parked`).
    pub fn carry_and_release(&mut self) -> Result<ReleaseReport> {
        self.require(Phase::Lifted, "carry_and_release")?;
        let before = self.counts().destination;
        let rim = self.source.height;
        let mut goal = self.hand_pose.translation;
        goal.z = goal.z.max(rim + 0.2);
        let squeeze = self.cfg.motion.squeeze_while_lifting;
        let up = self.move_palm(goal, self.cfg.motion.lift_speed, 0.0, squeeze);
        let d = self.destination.centre;
        let goal = Vector::new(d[0], d[1], goal.z);
        let carry = self.move_palm(goal, self.cfg.motion.lift_speed, 0.0, squeeze);
        let open = self.open_and_wait();
        self.phase = Phase::Parked;
        self.hand_pose = self.park_pose(self.source.centre);
        self.q = HandConfig::default();
        self.teleport_hand();
        self.update_sensors();
        let counts = self.counts();
        Ok(ReleaseReport {
            counts,
            transferred: counts.destination.saturating_sub(before),
            steps: up + carry + open,
        })
    }

    /// Opens the lifted hand over the source bin (objects drop back), waits, parks the hand.
    pub fn drop_back(&mut self) -> Result<ReleaseReport> {
        self.require(Phase::Lifted, "drop_back")?;
        let before = self.counts().destination;
        let steps = self.open_and_wait();
        self.phase = Phase::Parked;
        self.hand_pose = self.park_pose(self.source.centre);
        self.q = HandConfig::default();
        self.teleport_hand();
        self.update_sensors();
        let counts = self.counts();
        Ok(ReleaseReport {
            counts,
            transferred: counts.destination.saturating_sub(before),
            steps,
        })
    }

    /// Where every object is now; the four counts always sum to N.
    pub fn counts(&self) -> ObjectCounts {
        let mut c = ObjectCounts::default();
        let rim = self.source.height;
        let palm = self.hand_pose.translation;
        let reach = self.cfg.hand.a1 + self.cfg.hand.a2 + self.cfg.hand.a3 + self.cfg.pile.size;
        for (b, _) in &self.objects {
            let t = self.pw.bodies[*b].translation();
            let near = (t - palm).length() <= reach;
            if self.phase == Phase::Lifted && near && t.z > rim {
                c.hand += 1;
            } else if self.source.contains_xy(t.x, t.y, 0.005) {
                c.source += 1;
            } else if self.destination.contains_xy(t.x, t.y, 0.005) {
                c.destination += 1;
            } else if near && t.z > rim {
                c.hand += 1;
            } else {
                c.spilled += 1;
            }
        }
        c
    }

    #[allow(clippy::needless_range_loop)] // k indexes three parallel per-finger arrays
    fn update_sensors(&mut self) {
        let spec = &self.cfg.hand;
        let mut taxels = [0.0f32; NUM_TAXELS];
        let mut strain = [0.0f32; 3];
        let hb = self.hand;
        let inv_dt = 1.0 / self.dt;
        let [px, py, pt] = spec.palm_half;
        let (w, t) = (spec.finger_width * 0.5, spec.finger_thickness * 0.5);
        // Palm: collider frame centred in the box; the contact face is local z = +pt.
        for pair in self.pw.narrow_phase.contact_pairs_with(hb.palm.1) {
            let first = pair.collider1 == hb.palm.1;
            for m in pair.solver_manifolds() {
                for p in &m.points {
                    let lp = if first { p.local_p1 } else { p.local_p2 };
                    if lp.z < pt - 0.004 {
                        continue;
                    }
                    let r = (((lp.x + px) / (2.0 * px)) * 4.0).floor().clamp(0.0, 3.0) as usize;
                    let c = (((lp.y + py) / (2.0 * py)) * 7.0).floor().clamp(0.0, 6.0) as usize;
                    if let Some(i) = palm_cell_index(r, c) {
                        taxels[i] += p.data.impulse * inv_dt;
                    }
                }
            }
        }
        for k in 0..NUM_FINGERS {
            let (body, col) = hb.distal[k];
            let pose = *self.pw.bodies[body].position();
            let axis = pose.rotation * Vector::X;
            let base = TAXELS_PER_PAD * (k + 1);
            let len = spec.a3 * 0.5;
            let mut torque = 0.0;
            for pair in self.pw.narrow_phase.contact_pairs_with(col) {
                let first = pair.collider1 == col;
                let cpos = match self.pw.colliders.get(col) {
                    Some(c) => *c.position(),
                    None => continue,
                };
                for m in pair.solver_manifolds() {
                    let n = m.data.normal;
                    for p in &m.points {
                        let lp = if first { p.local_p1 } else { p.local_p2 };
                        let fmag = p.data.impulse * inv_dt;
                        // Force on this link: the normal points from collider1 to collider2.
                        let f = if first { -n * fmag } else { n * fmag };
                        let wp = cpos.transform_point(lp);
                        torque += (wp - pose.translation).cross(f).dot(axis);
                        if lp.y < t - 0.004 {
                            continue;
                        }
                        let r = (((lp.x + w) / (2.0 * w)) * 3.0).floor().clamp(0.0, 2.0) as usize;
                        let c =
                            (((lp.z + len) / (2.0 * len)) * 8.0).floor().clamp(0.0, 7.0) as usize;
                        taxels[base + r * 8 + c] += fmag;
                    }
                }
            }
            strain[k] = torque;
        }
        let maxf = spec.taxel_max_force;
        let maxt = spec.strain_max_torque;
        let real = self.cfg.domain == Domain::Real;
        let noise = self.cfg.real.clone();
        for (i, v) in taxels.iter_mut().enumerate() {
            if real {
                *v += noise.taxel_noise * gauss(&mut self.rng);
                if self.dead[i] {
                    *v = 0.0;
                }
            }
            *v = v.clamp(0.0, maxf);
        }
        for s in strain.iter_mut() {
            *s = s.clamp(-maxt, maxt);
        }
        let mut joints = self.qm.to_array();
        if real {
            for j in joints.iter_mut() {
                *j += noise.encoder_noise * gauss(&mut self.rng);
            }
        }
        self.sensors.taxels = taxels;
        self.sensors.strain = strain;
        self.sensors.joints = joints;
        self.sensors.pregrasp = self.pregrasp.to_array();
    }

    /// Every active contact on the palm and finger links: (link, object index, normal force N,
    /// world point, penetration depth m). Allocates (diagnostics, not for hot loops).
    pub fn hand_contacts(&self) -> Vec<(LinkId, usize, f32, [f32; 3], f32)> {
        let hb = &self.hand;
        let mut links = vec![(LinkId::Palm, hb.palm.1)];
        for k in 0..NUM_FINGERS {
            links.push((LinkId::Proximal(k), hb.proximal[k].1));
            links.push((LinkId::Distal(k), hb.distal[k].1));
        }
        let mut out = Vec::new();
        for (id, col) in links {
            for pair in self.pw.narrow_phase.contact_pairs_with(col) {
                let first = pair.collider1 == col;
                let other = if first {
                    pair.collider2
                } else {
                    pair.collider1
                };
                let obj = self
                    .pw
                    .colliders
                    .get(other)
                    .map_or(usize::MAX, |c| (c.user_data >> 8) as usize);
                let Some(cpos) = self.pw.colliders.get(col).map(|c| *c.position()) else {
                    continue;
                };
                for m in pair.solver_manifolds() {
                    for p in &m.points {
                        let lp = if first { p.local_p1 } else { p.local_p2 };
                        let wp = cpos.transform_point(lp);
                        out.push((
                            id,
                            obj,
                            p.data.impulse / self.dt,
                            [wp.x, wp.y, wp.z],
                            -p.dist,
                        ));
                    }
                }
            }
        }
        out
    }

    /// A cheap hash of every object's pose bits (for determinism checks).
    pub fn state_hash(&self) -> u64 {
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        let mut mix = |v: f32| {
            h ^= v.to_bits() as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        };
        for (b, _) in &self.objects {
            let p = self.pw.bodies[*b].position();
            for v in [
                p.translation.x,
                p.translation.y,
                p.translation.z,
                p.rotation.x,
                p.rotation.y,
                p.rotation.z,
                p.rotation.w,
            ] {
                mix(v);
            }
        }
        for v in self.q.to_array().into_iter().chain(self.qm.to_array()) {
            mix(v);
        }
        h
    }
}

#[derive(Debug, Clone, Copy)]
enum Drive {
    Targets(HandConfig),
    Flex([f32; 3]),
}
