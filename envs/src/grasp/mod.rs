//! Grasp data shared by the environments and the selection pipeline: the pre-grasp set, the
//! stochastic flexing routine (SFR), the synergy routine and the `grasps.json` schema.
//!
//! The routines are pure state machines over joint vectors: each tick they read the measured
//! joints and the per-finger progress the physics world reported for the previous command, and
//! return the next joint target (or `Done`). This keeps them usable tick by tick from an env's
//! `step`, from the sweep's trial loop and from tests, without owning a world.

pub mod estimator;
pub mod grasp_types;
pub mod pregrasp;
pub mod sfr;
pub mod synergy;
pub mod trial;
pub mod voting;

pub use grasp_types::{GraspOutcome, GraspRole, GraspType, GraspTypes};
pub use pregrasp::{AngleRange, PreGrasp, PreGraspGrid, PreGraspSet};
pub use sfr::{Sfr, SfrConfig};
pub use synergy::{Synergy, SynergyConfig};
pub use trial::{SfrTrial, StopReason, TrialSeeds, run_sfr_trial, run_synergy_trial};

/// The 7 joint values of the hand in radians, in the order
/// `[spread, proximal F1, proximal F2, proximal F3, distal F1, distal F2, distal F3]`.
pub type JointVector = [f64; 7];

/// Index of the spread joint in a [`JointVector`].
pub const SPREAD: usize = 0;
/// Index of finger `i`'s proximal joint is `PROXIMAL + i` (F1, F2, F3 = 0, 1, 2).
pub const PROXIMAL: usize = 1;
/// Index of finger `i`'s distal joint is `DISTAL + i`.
pub const DISTAL: usize = 4;

/// Barrett BH8-282 joint limits in degrees: spread 0-180, proximal 0-140, distal 0-48.
pub const SPREAD_LIMIT_DEG: (f64, f64) = (0.0, 180.0);
/// Proximal joint limits in degrees.
pub const PROXIMAL_LIMIT_DEG: (f64, f64) = (0.0, 140.0);
/// Distal joint limits in degrees.
pub const DISTAL_LIMIT_DEG: (f64, f64) = (0.0, 48.0);
/// Distal-to-proximal coupling of the Barrett fingers before breakaway (1/3).
pub const DISTAL_RATIO: f64 = 1.0 / 3.0;

/// What a routine asks for on one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RoutineStep {
    /// Command these joint targets (radians): `GraspWorld::command_joints`.
    Command(JointVector),
    /// Drive each finger's coupled Barrett motor by this proximal increment (radians, positive
    /// closes; the distal follows at 1/3 until breakaway, then closes alone):
    /// `GraspWorld::command_flex`. The world clamps at the joint limits.
    Flex([f64; 3]),
    /// The routine has finished; the caller lifts (or hands control back).
    Done,
}

/// A grasp routine driven tick by tick (implemented by [`Sfr`] and [`Synergy`]).
pub trait GraspRoutine {
    /// The next command, given the joints measured after the previous command and, per finger,
    /// whether that finger progressed (moved) during it. On the first tick pass the pre-grasp
    /// joints and `[true; 3]`.
    fn next_step(&mut self, measured: &JointVector, progressed: [bool; 3]) -> RoutineStep;
    /// Number of commands issued so far.
    fn steps(&self) -> usize;
}

/// Errors of the grasp module: invalid configuration or malformed grasp files.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GraspError {
    /// A configuration field has a value outside its valid range.
    #[error("invalid value for `{field}`: {reason}")]
    InvalidConfig {
        /// The offending field (dotted path).
        field: String,
        /// Why it is invalid.
        reason: String,
    },
    /// A pre-grasp id that the set does not contain.
    #[error("unknown pre-grasp id {0}")]
    UnknownPreGrasp(u32),
    /// The physics world failed during a trial.
    #[error(transparent)]
    World(#[from] crate::error::Error),
    /// Reading or writing a grasp file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A grasp file is not valid JSON for the schema.
    #[error("{path}: {source}")]
    Json {
        /// The file.
        path: String,
        /// The parse error.
        source: serde_json::Error,
    },
}

/// Result type of the grasp module.
pub type Result<T> = std::result::Result<T, GraspError>;

pub(crate) fn invalid(field: &str, reason: impl Into<String>) -> GraspError {
    GraspError::InvalidConfig {
        field: field.to_string(),
        reason: reason.into(),
    }
}

/// Clamps a joint vector to the Barrett joint limits.
#[must_use]
pub fn clamp_to_limits(mut q: JointVector) -> JointVector {
    let lim = |v: f64, (lo, hi): (f64, f64)| v.clamp(lo.to_radians(), hi.to_radians());
    q[SPREAD] = lim(q[SPREAD], SPREAD_LIMIT_DEG);
    for i in 0..3 {
        q[PROXIMAL + i] = lim(q[PROXIMAL + i], PROXIMAL_LIMIT_DEG);
        q[DISTAL + i] = lim(q[DISTAL + i], DISTAL_LIMIT_DEG);
    }
    q
}

/// Converts a joint vector to degrees (for user-facing output).
#[must_use]
pub fn to_degrees(q: &JointVector) -> JointVector {
    q.map(f64::to_degrees)
}

/// Converts a joint vector given in degrees to radians.
#[must_use]
pub fn to_radians(q: &JointVector) -> JointVector {
    q.map(f64::to_radians)
}

/// The world's joint configuration type for a [`JointVector`] (f64 -> f32).
#[must_use]
pub fn to_hand_config(q: &JointVector) -> crate::world::HandConfig {
    crate::world::HandConfig::from_array(q.map(|v| v as f32))
}

/// The [`JointVector`] of a world joint configuration (f32 -> f64).
#[must_use]
pub fn from_hand_config(q: &crate::world::HandConfig) -> JointVector {
    q.to_array().map(f64::from)
}
