//! Serde configuration of the grasp world: physics, bins, pile, hand, wrist motion and domain.
//!
//! SI units everywhere (metres, kilograms, seconds, radians, newtons) except fields whose name
//! ends in `_deg`, which are degrees because people type them.

use serde::{Deserialize, Serialize};

use crate::error::Error;

mod validate;

/// Everything needed to build a [`super::GraspWorld`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct SceneConfig {
    /// Physics integration settings.
    pub physics: PhysicsParams,
    /// Source and destination bins.
    pub bins: BinSpec,
    /// The pile of objects in the source bin.
    pub pile: PileSpec,
    /// Hand geometry, drive and sensors.
    pub hand: HandSpec,
    /// Wrist (arm) motion: approach, descent, lift, carry.
    pub motion: MotionSpec,
    /// Simulated or perturbed "real" domain. Default: `sim`.
    pub domain: Domain,
    /// Perturbations applied when `domain` is `real` (ignored for `sim`).
    pub real: RealPerturbation,
}

/// Physics integration settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsParams {
    /// Physics step rate, Hz. Default 120 (grasps held as well as at 240 Hz, see the notes).
    pub rate_hz: f32,
    /// Rapier `length_unit`, m. Default 0.1 (the scene's scale; halves the step cost vs 1.0).
    pub length_unit: f32,
    /// Physics steps per control tick. Default 4 (a 30 Hz control loop at 120 Hz).
    pub steps_per_tick: u32,
    /// Gravity along -z, m/s^2. Default 9.81.
    pub gravity: f32,
    /// Rapier solver iterations per step (`num_solver_iterations`). Default 4 (rapier's).
    pub solver_iterations: usize,
}

impl Default for PhysicsParams {
    fn default() -> Self {
        Self {
            rate_hz: 120.0,
            length_unit: 0.1,
            steps_per_tick: 4,
            gravity: 9.81,
            solver_iterations: 4,
        }
    }
}

/// The two bins (open boxes standing on the floor at z = 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BinSpec {
    /// Inner size of each bin [x, y, height], m. Default [0.30, 0.30, 0.15].
    pub inner: [f32; 3],
    /// Wall and floor thickness, m. Default 0.01.
    pub wall: f32,
    /// Centre of the destination bin relative to the source bin's (at the origin) [x, y], m.
    /// Default [0.45, 0.0].
    pub destination_offset: [f32; 2],
    /// Friction coefficient of bin walls and floor. Default 0.5.
    pub friction: f32,
}

impl Default for BinSpec {
    fn default() -> Self {
        Self {
            inner: [0.30, 0.30, 0.15],
            wall: 0.01,
            destination_offset: [0.45, 0.0],
            friction: 0.5,
        }
    }
}

/// Shape of the pile's objects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShapeKind {
    /// A sphere of radius `size`.
    Sphere,
    /// A cube of half-edge `size`.
    Cube,
    /// An upright cylinder of radius `size` and half-height `cylinder_half_height`.
    Cylinder,
}

/// The pile of objects in the source bin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PileSpec {
    /// Number of objects N. Default 30.
    pub count: usize,
    /// Shapes, cycled over the objects (object i has `shapes[i % len]`). Default [sphere].
    pub shapes: Vec<ShapeKind>,
    /// Sphere/cylinder radius or cube half-edge, m. Default 0.02 (a ping-pong ball).
    pub size: f32,
    /// Cylinder half-height, m. Default 0.02.
    pub cylinder_half_height: f32,
    /// Mass of each object, kg. Default 0.0027 (a ping-pong ball).
    pub mass: f32,
    /// Friction coefficient of the objects. Default 0.5.
    pub friction: f32,
    /// Restitution of the objects. Default 0.3.
    pub restitution: f32,
    /// Angular damping, 1/s. Default 1.0 (rapier has no rolling resistance; a lone ball would
    /// roll forever).
    pub angular_damping: f32,
    /// Linear damping, 1/s. Default 0.1.
    pub linear_damping: f32,
    /// Number of settled piles kept in the cache (built lazily); `reset(pile_seed)` uses pile
    /// `pile_seed % cache_size`. Default 32.
    pub cache_size: usize,
    /// Maximum settle steps after the drop. Default 900.
    pub max_settle_steps: u32,
}

impl Default for PileSpec {
    fn default() -> Self {
        Self {
            count: 30,
            shapes: vec![ShapeKind::Sphere],
            size: 0.02,
            cylinder_half_height: 0.02,
            mass: 0.0027,
            friction: 0.5,
            restitution: 0.3,
            angular_damping: 1.0,
            linear_damping: 0.1,
            cache_size: 32,
            max_settle_steps: 900,
        }
    }
}

/// Barrett BH8-282 geometry, drive limits and sensors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HandSpec {
    /// Palm half-extents [x, y, thickness/2], m. Default [0.045, 0.06, 0.012].
    pub palm_half: [f32; 3],
    /// Distance of the F1/F2 spread pivots from the palm centre (along x), m. Default 0.025.
    pub pivot_offset: f32,
    /// Distance of F3's proximal joint from the palm centre (along -y), m. Default 0.05.
    pub f3_offset: f32,
    /// Knuckle link A1 (spread pivot to proximal joint), m. Default 0.05.
    pub a1: f32,
    /// Proximal link A2, m. Default 0.07.
    pub a2: f32,
    /// Distal link A3 (tactile pad), m. Default 0.05.
    pub a3: f32,
    /// Finger link width, m. Default 0.025.
    pub finger_width: f32,
    /// Finger link thickness, m. Default 0.008 (thin links scoop spheres off the floor; see
    /// docs/physics.md for the measured effect).
    pub finger_thickness: f32,
    /// Fixed flexion of the distal link relative to the proximal at distal joint 0, degrees.
    /// Default 20 (a mild fingertip bend; 42, the BH8 figure, grasped fewer spheres, see
    /// docs/physics.md).
    pub distal_offset_deg: f32,
    /// Proximal joint upper limit, degrees. Default 140.
    pub proximal_max_deg: f32,
    /// Distal joint upper limit, degrees. Default 48.
    pub distal_max_deg: f32,
    /// Spread upper limit, degrees. Default 180.
    pub spread_max_deg: f32,
    /// Maximum proximal joint speed, rad/s. Default 1.6 (about 1.5 s for a full close).
    pub proximal_speed: f32,
    /// Maximum distal joint speed when driven alone (after breakaway), rad/s. Default 1.6.
    pub distal_speed: f32,
    /// Maximum spread speed, rad/s. Default 2.0.
    pub spread_speed: f32,
    /// TorqueSwitch breakaway: normal contact force on a proximal link above which it stops
    /// and the distal keeps closing, N. Default 1.5.
    pub breakaway_force: f32,
    /// Normal contact force on a distal link above which it stops closing, N. Default 1.5.
    pub distal_stop_force: f32,
    /// Friction coefficient of palm and finger links. Default 1.2 (friction is averaged with
    /// the object's; 1.0+ is needed to hold ping-pong balls, see the notes).
    pub friction: f32,
    /// Upper clamp of one taxel's normal force reading, N. Default 10.
    pub taxel_max_force: f32,
    /// Clamp of the strain gauge torque readings, N*m. Default 1.0.
    pub strain_max_torque: f32,
    /// How the finger links are driven. Default `kinematic` (measured to grasp as well at a
    /// higher trial rate, see docs/physics.md).
    pub drive: HandDrive,
    /// Mass of each proximal and distal link with `drive = motor`, kg. Default 0.03.
    pub link_mass: f32,
    /// Stiffness of each finger joint's position motor (`drive = motor`), N*m/rad. Default 10.
    pub motor_stiffness: f32,
    /// Damping of each finger joint's position motor (`drive = motor`), N*m*s/rad.
    /// Default 0.1.
    pub motor_damping: f32,
    /// Torque limit of each finger joint motor (`drive = motor`), N*m. Default 1.5 (about
    /// 12 N at the fingertip; the BH8 data sheet gives 15 N).
    pub motor_max_torque: f32,
    /// How far a motor set-point may run ahead of its measured joint angle (`drive = motor`),
    /// rad: a blocked link stalls its drive instead of winding up. Default 0.15.
    pub motor_lead: f32,
}

/// How the finger links move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum HandDrive {
    /// Kinematic links posed by forward kinematics of the commanded joints every step, with
    /// the contact-force stop rules (breakaway, distal stop).
    #[default]
    Kinematic,
    /// Dynamic links on revolute impulse joints, each driven by a torque-limited position
    /// motor towards the commanded joint (same stop rules on the set-points); the encoders read
    /// the links' actual angles.
    Motor,
}

impl Default for HandSpec {
    fn default() -> Self {
        Self {
            palm_half: [0.045, 0.06, 0.012],
            pivot_offset: 0.025,
            f3_offset: 0.05,
            a1: 0.05,
            a2: 0.07,
            a3: 0.05,
            finger_width: 0.025,
            finger_thickness: 0.008,
            distal_offset_deg: 20.0,
            proximal_max_deg: 140.0,
            distal_max_deg: 48.0,
            spread_max_deg: 180.0,
            proximal_speed: 1.6,
            distal_speed: 1.6,
            spread_speed: 2.0,
            breakaway_force: 1.5,
            distal_stop_force: 1.5,
            friction: 1.2,
            taxel_max_force: 10.0,
            strain_max_torque: 1.0,
            drive: HandDrive::default(),
            link_mass: 0.03,
            motor_stiffness: 10.0,
            motor_damping: 0.1,
            motor_max_torque: 1.5,
            motor_lead: 0.15,
        }
    }
}

/// Wrist (UR5e arm abstracted as a kinematic palm pose) motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotionSpec {
    /// Descent speed into the pile, m/s. Default 0.5.
    pub descend_speed: f32,
    /// Palm normal contact force that ends the descent (the palm presses the pile top), N.
    /// Default 0.4.
    pub press_force: f32,
    /// Lowest palm height above the bin floor during the descent, m. Default 0.03.
    pub min_palm_height: f32,
    /// Clearance kept between any finger link and the bin floor, m. Default 0.004.
    pub floor_clearance: f32,
    /// Lift height, m. Default 0.20.
    pub lift_height: f32,
    /// Lift and carry speed, m/s. Default 0.6.
    pub lift_speed: f32,
    /// Time held still after the lift before counting, s. Default 0.25.
    pub hold_time: f32,
    /// Time allowed for released objects to land after opening, s. Default 0.5.
    pub release_time: f32,
    /// Random offset of the approach point from the pile centre when no target is given, m
    /// (uniform in +-jitter per axis). Default 0.01.
    pub target_jitter: f32,
    /// When > 0, an approach without a target aims at the object with the most neighbours
    /// within this radius (a camera's pick of the densest spot) instead of the bin centre, m.
    /// Default 0.06.
    pub aim_radius: f32,
    /// How an approach without a target picks its point and yaw. Default `depth`.
    pub aim: AimMode,
    /// The planner's model of where the hand captures objects (used by `aim = depth`,
    /// `oracle` and `footprint`).
    pub footprint: FootprintSpec,
    /// Cell size of the overhead depth image of the source bin (`aim = depth`), m.
    /// Default 0.005.
    pub depth_cell: f32,
    /// What the robot does after a grasp that lifted nothing (docs/algorithm1.md).
    pub retry: RetrySpec,
    /// The approach point is clamped to stay this far inside the source bin's walls, m, so the
    /// fingers do not rake the walls. Default 0.07.
    pub wall_margin: f32,
    /// Random hand yaw range when approaching with `aim = densest`, degrees (uniform in +-yaw);
    /// with the footprint planners the yaw is planned and this is not used. Default 180.
    pub yaw_jitter_deg: f32,
    /// Control ticks without joint progress after which a close-to-stop ends. Default 3.
    pub stall_ticks: u32,
    /// Speed below which an object above the bin rim counts as held after the lift, m/s.
    /// Default 0.3.
    pub held_speed: f32,
    /// Keep pressing down while the fingers close: the wrist keeps descending at
    /// `descend_speed` (fingers no closer than `floor_clearance` to the floor, palm no lower
    /// than `min_palm_height`) until the palm force exceeds `press_force`, so the fingertips
    /// scoop along the floor. Default true.
    pub press_while_closing: bool,
    /// Put the finger motors in hold mode for the carry (after the lift's count): fingers
    /// that keep closing squeeze spheres out of the grasp. Default true (measured in
    /// docs/algorithm1.md).
    pub hold_while_carrying: bool,
    /// Keep the finger motors closing (under the breakaway and stop rules) while lifting and
    /// carrying, as the Barrett motors do unless put in hold mode. Default true.
    pub squeeze_while_lifting: bool,
}

impl Default for MotionSpec {
    fn default() -> Self {
        Self {
            descend_speed: 0.5,
            press_force: 0.4,
            min_palm_height: 0.03,
            floor_clearance: 0.004,
            lift_height: 0.20,
            lift_speed: 0.6,
            hold_time: 0.25,
            release_time: 0.5,
            target_jitter: 0.01,
            aim_radius: 0.06,
            aim: AimMode::default(),
            footprint: FootprintSpec::default(),
            depth_cell: 0.005,
            retry: RetrySpec::default(),
            wall_margin: 0.07,
            yaw_jitter_deg: 180.0,
            stall_ticks: 3,
            held_speed: 0.3,
            press_while_closing: true,
            hold_while_carrying: true,
            squeeze_while_lifting: true,
        }
    }
}

/// How [`super::GraspWorld::approach`] picks the approach point and hand yaw when no target
/// is given (a camera's view of the settled pile stands behind both).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum AimMode {
    /// The object with the most neighbours within `aim_radius` (the bin centre when
    /// `aim_radius` is 0), random yaw in +-`yaw_jitter_deg`.
    Densest,
    /// The ground-truth footprint planner under its first name: as `oracle`.
    Footprint,
    /// The object position and yaw (10 deg steps) that put the most settled objects inside the
    /// hand's capture footprint ([`FootprintSpec`]), planned on the objects' exact positions:
    /// ground truth no robot has, kept as the upper reference of the depth aim.
    Oracle,
    /// The footprint planner on the objects an overhead depth image of the source bin shows
    /// (height-map peaks, one object radius below each; noisy in the `real` domain): only
    /// what a robot's camera gives.
    #[default]
    Depth,
}

/// The robot's answer to a grasp that lifted nothing: it remembers the failed approach
/// points, plans away from them, and after repeated failures shakes the source bin (a
/// flexible feeder's re-presenting kick) so the pile regathers where the hand reaches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RetrySpec {
    /// Candidate approach points within this distance of a remembered failed one are not
    /// planned, m. Default 0.03.
    pub exclusion_radius: f32,
    /// Failed approach points remembered (0 = none; the memory clears after a lift that held
    /// something, or a shake). Default 3, at most 8.
    pub memory: usize,
    /// Consecutive empty lifts after which the bin is shaken (0 = never). Default 2.
    pub shake_after: u32,
    /// Speed of the shake's kick towards the bin centre, m/s. Default 0.4.
    pub shake_speed: f32,
}

impl Default for RetrySpec {
    fn default() -> Self {
        Self {
            exclusion_radius: 0.03,
            memory: 3,
            shake_after: 2,
            shake_speed: 0.4,
        }
    }
}

/// Where the hand captures objects, in the hand frame of the approach pose (x across, y from
/// F3's side (-) to the F1/F2 side (+)): a disc under the palm centre and a row in front of F3.
/// Defaults measured for the default hand with pre-grasp spread 0 / f12 55 / f3 85 deg (capture
/// map of `physics_search` with `MOGT_MAP=1`, docs/physics.md): objects there were held in
/// 70-100 % of trials, objects elsewhere in under 10 %.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FootprintSpec {
    /// Radius of the disc around the palm centre, m. Default 0.02.
    pub centre_radius: f32,
    /// Hand-frame x range of the row in front of F3 [min, max], m. Default [-0.035, 0.035].
    pub row_x: [f32; 2],
    /// Hand-frame y range of the row in front of F3 [min, max], m. Default [-0.065, -0.025].
    pub row_y: [f32; 2],
    /// Yaw candidates tried per object (evenly over 360 deg). Default 36.
    pub yaw_steps: u32,
    /// Placement error the plan is made robust to, m: a pose is scored by its mean count over
    /// the palm centre shifted by 0 and +-this value along hand x and y (3 x 3). Default 0.005.
    pub placement_error: f32,
}

impl Default for FootprintSpec {
    fn default() -> Self {
        Self {
            centre_radius: 0.02,
            row_x: [-0.035, 0.035],
            row_y: [-0.065, -0.025],
            yaw_steps: 36,
            placement_error: 0.005,
        }
    }
}

/// Which system the world stands in for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Domain {
    /// The nominal simulation.
    #[default]
    Sim,
    /// A perturbed stand-in for the paper's real system (see [`RealPerturbation`]).
    Real,
}

mogt_mdp::spelled_enum!(Domain, Error, Error::config, "domain", {
    Sim => "sim",
    Real => "real",
});

/// Perturbations of the `real` domain. All seeded: per trial (friction, mass, noise) from the
/// pile seed, per world (dead taxels) from the world seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RealPerturbation {
    /// Relative friction jitter of each object, uniform in +-value. Default 0.2.
    pub friction_jitter: f32,
    /// Relative mass jitter of each object, uniform in +-value. Default 0.1.
    pub mass_jitter: f32,
    /// Gaussian noise std of each taxel reading, N. Default 0.05.
    pub taxel_noise: f32,
    /// Probability that a taxel is dead (always reads 0), drawn once per world. Default 0.04.
    pub dead_taxel_prob: f32,
    /// Gaussian noise std of each joint encoder, rad. Default 0.004 (about 0.23 deg).
    pub encoder_noise: f32,
    /// Relative Gaussian noise std of each commanded joint increment. Default 0.1.
    pub actuation_noise: f32,
    /// Gaussian noise std of the approach point, m. Default 0.005.
    pub approach_noise: f32,
    /// Gaussian noise std of each depth-image height, m. Default 0.002.
    pub depth_noise: f32,
}

impl Default for RealPerturbation {
    fn default() -> Self {
        Self {
            friction_jitter: 0.2,
            mass_jitter: 0.1,
            taxel_noise: 0.05,
            dead_taxel_prob: 0.04,
            encoder_noise: 0.004,
            actuation_noise: 0.1,
            approach_noise: 0.005,
            depth_noise: 0.002,
        }
    }
}
