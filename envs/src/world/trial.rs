//! The scripted close-to-stop-and-lift trial (used by `mogt grasp`, tests and benches).

use serde::{Deserialize, Serialize};

use super::grasp_world::GraspWorld;
use super::hand::PreGrasp;
use crate::error::Result;

/// Outcome of one close-to-stop-and-lift trial.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrialOutcome {
    /// Objects held after the lift.
    pub lifted: usize,
    /// Objects outside both bins after the lift.
    pub spilled: usize,
    /// Final joint values [spread, proximal F1..F3, distal F1..F3], rad.
    pub final_joints: [f32; 7],
    /// Largest taxel force seen at the end of the close, N.
    pub peak_taxel: f32,
    /// Physics steps the trial took.
    pub steps: u64,
}

/// Resets to `pile_seed`, approaches with `pregrasp` (seeded jitter), closes until the fingers
/// stop (at most `max_ticks` ticks), lifts and counts.
pub fn run_close_lift_trial(
    world: &mut GraspWorld,
    pregrasp: &PreGrasp,
    pile_seed: u64,
    max_ticks: u32,
) -> Result<TrialOutcome> {
    let s0 = world.total_steps();
    world.reset(pile_seed)?;
    world.approach(pregrasp, None)?;
    let close = world.close_to_stop(max_ticks)?;
    let peak = world.sensors().peak_taxel();
    let lift = world.lift()?;
    Ok(TrialOutcome {
        lifted: lift.in_hand,
        spilled: lift.counts.spilled,
        final_joints: close.final_config.to_array(),
        peak_taxel: peak,
        steps: world.total_steps() - s0,
    })
}
