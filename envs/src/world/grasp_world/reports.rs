//! What the phase calls of [`super::GraspWorld`] return: object counts and per-call reports.

use super::super::hand::HandConfig;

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
    /// Objects that had fallen outside both bins and were returned to the source bin.
    pub returned: usize,
    /// Physics steps taken.
    pub steps: u32,
}
