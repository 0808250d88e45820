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
pub mod transitions;
pub mod trial;
pub mod voting;

pub use grasp_types::{GraspOutcome, GraspRole, GraspType, GraspTypes};
pub use pregrasp::{AngleRange, PreGrasp, PreGraspGrid, PreGraspSet};
pub use sfr::{Sfr, SfrConfig};
pub use synergy::{Synergy, SynergyConfig};
pub use trial::{
    SfrTrial, StopReason, TrialOutcome, TrialSeeds, run_close_lift_trial, run_sfr_trial,
    run_synergy_trial,
};

/// Index of the spread joint in a [`HandConfig`] (encoder order).
pub const SPREAD: usize = 0;
/// Index of finger `i`'s proximal joint is `PROXIMAL + i` (F1, F2, F3 = 0, 1, 2).
pub const PROXIMAL: usize = 1;
/// Index of finger `i`'s distal joint is `DISTAL + i`.
pub const DISTAL: usize = 4;

/// Distal-to-proximal coupling of the Barrett fingers before breakaway (1/3).
pub const DISTAL_RATIO: f64 = 1.0 / 3.0;

/// What a routine asks for on one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RoutineStep {
    /// Command these joint targets (radians): `GraspWorld::command_joints`.
    Command(HandConfig<f64>),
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
    fn next_step(&mut self, measured: &HandConfig<f64>, progressed: [bool; 3]) -> RoutineStep;
    /// Number of commands issued so far.
    fn steps(&self) -> usize;
}

/// Runs `routine` against a world stand-in that reports `progress(k)` after command `k`, and
/// returns its commands up to `Done`, each taken out by `pick` (a unit-test harness).
#[cfg(test)]
#[allow(clippy::panic)]
pub(crate) fn drive_stub<T>(
    routine: &mut dyn GraspRoutine,
    progress: impl Fn(usize) -> [bool; 3],
    pick: fn(RoutineStep) -> Option<T>,
) -> Vec<T> {
    let q = HandConfig::<f64>::default();
    let mut out = Vec::new();
    let mut p = [true; 3];
    loop {
        match routine.next_step(&q, p) {
            RoutineStep::Done => return out,
            step => out.push(pick(step).unwrap_or_else(|| panic!("unexpected kind of step"))),
        }
        p = progress(out.len());
        assert!(out.len() < 1_000_000, "never ends");
    }
}

impl RoutineStep {
    /// The joint targets of a `Command` step.
    #[must_use]
    pub fn command(self) -> Option<HandConfig<f64>> {
        match self {
            Self::Command(t) => Some(t),
            _ => None,
        }
    }

    /// The proximal increments of a `Flex` step.
    #[must_use]
    pub fn flex(self) -> Option<[f64; 3]> {
        match self {
            Self::Flex(d) => Some(d),
            _ => None,
        }
    }
}

/// Result type of the grasp module: the crate's one error enum.
pub use crate::error::Result;
use crate::world::{HandConfig, HandSpec};

pub(crate) fn invalid(field: &str, reason: impl Into<String>) -> crate::Error {
    crate::Error::config(field, reason)
}

/// Clamps a joint vector to the joint limits of `hand` (lower limits 0). The limits are
/// converted from the spec's degrees in f64, so a routine clamps exactly where the spec says
/// rather than at the world's f32 radians.
#[must_use]
pub fn clamp_to_limits(mut q: HandConfig<f64>, hand: &HandSpec) -> HandConfig<f64> {
    let lim = |v: f64, hi_deg: f32| v.clamp(0.0, f64::from(hi_deg).to_radians());
    q[SPREAD] = lim(q[SPREAD], hand.spread_max_deg);
    for i in 0..3 {
        q[PROXIMAL + i] = lim(q[PROXIMAL + i], hand.proximal_max_deg);
        q[DISTAL + i] = lim(q[DISTAL + i], hand.distal_max_deg);
    }
    q
}
