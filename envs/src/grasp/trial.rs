//! One grasp trial on the physics world: reset to a pile, approach with a pre-grasp, run a
//! [`GraspRoutine`] (SFR or synergy) tick by tick, record the end-grasp, lift and count; and
//! the scripted close-to-stop-and-lift trial (`mogt grasp`, tests, benches).

use serde::{Deserialize, Serialize};

use super::{GraspRoutine, PreGrasp, Result, RoutineStep, Sfr, SfrConfig, Synergy};
use crate::world::{GraspWorld, HandConfig, SensorFrame};
use mogt_mdp::seed::substream;

/// A finger "progressed" on a step when it closed (proximal + distal) by more than this, rad
/// (0.006 deg).
pub const PROGRESS_EPS: f32 = 1e-4;

/// Per finger, whether it closed between two configurations. Progress means closing: a finger
/// that only extends, or is held by objects (proximal broken away, distal stopped), does not
/// progress, so the routines stop once the grasp has closed on what it holds.
#[must_use]
pub fn closing_progress(before: &HandConfig, after: &HandConfig) -> [bool; 3] {
    let mut p = [false; 3];
    for (k, out) in p.iter_mut().enumerate() {
        let d = (after.proximal[k] - before.proximal[k]) + (after.distal[k] - before.distal[k]);
        *out = d > PROGRESS_EPS;
    }
    p
}

/// The random streams of one trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrialSeeds {
    /// Passed to `GraspWorld::reset`: picks the cached pile and seeds the approach jitter.
    pub pile: u64,
    /// Seeds the routine (the SFR's flex/extend draws).
    pub routine: u64,
}

impl TrialSeeds {
    /// The seeds of trial `trial` from the pre-grasp with [`PreGrasp::key`] `key` under run seed
    /// `root`: `t = substream(substream(root, key), trial)`, pile = `substream(t, 0)`,
    /// routine = `substream(t, 1)`. They depend on nothing else (not the grid, thread or shard).
    #[must_use]
    pub fn derive(root: u64, key: u64, trial: u64) -> Self {
        let t = substream(substream(root, key), trial);
        Self {
            pile: substream(t, 0),
            routine: substream(t, 1),
        }
    }
}

/// Why a routine ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// No finger progressed for the routine's `stall_steps` steps.
    Stalled,
    /// The routine ran its full length (SFR `max_steps`, synergy path + hold).
    Completed,
}

/// Result of one trial.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SfrTrial {
    /// Objects held after the lift.
    pub held: usize,
    /// Objects outside both bins after the lift.
    pub spilled: usize,
    /// Routine steps taken.
    pub steps: u32,
    /// Control ticks taken (a step larger than one tick's joint travel takes several).
    pub ticks: u32,
    /// Why the routine ended.
    pub stop: StopReason,
    /// The end-grasp: joints when the routine ended (before the lift), rad.
    pub end_grasp: HandConfig<f64>,
    /// Physics steps of the whole trial (reset to count).
    pub physics_steps: u64,
}

/// One tick's largest proximal travel, rad: larger routine steps are split over several ticks
/// so a step moves by what the routine drew (the world cuts increments beyond it).
#[must_use]
pub fn tick_travel(world: &GraspWorld) -> f64 {
    let cfg = world.config();
    f64::from(cfg.hand.proximal_speed * world.dt() * cfg.physics.steps_per_tick as f32)
}

/// Commands one routine step (`Done` commands nothing and gives `None`), splitting a flex over
/// ticks of at most `per_tick` travel. Returns the ticks taken and each finger's summed joint
/// motion.
///
/// # Errors
/// World errors (wrong phase, divergence).
pub fn command_step(
    world: &mut GraspWorld,
    step: RoutineStep,
    per_tick: f64,
) -> Result<Option<(u32, [f32; 3])>> {
    match step {
        RoutineStep::Done => Ok(None),
        RoutineStep::Flex(d) => {
            let big = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let k = ((big / per_tick) - 1e-9).ceil().max(1.0) as u32;
            let part = d.map(|v| (v / f64::from(k)) as f32);
            let mut moved = [0.0f32; 3];
            for _ in 0..k {
                let r = world.command_flex(part)?;
                for (m, p) in moved.iter_mut().zip(r.progress) {
                    *m += p;
                }
            }
            Ok(Some((k, moved)))
        }
        RoutineStep::Command(q) => {
            let r = world.command_joints(&q.map(|v| v as f32))?;
            Ok(Some((1, r.progress)))
        }
    }
}

/// Drives `routine` on a world whose hand is in the pile, calling `on_step` with the sensor
/// frame after every routine step. Returns (steps, ticks).
///
/// # Errors
/// World errors (wrong phase, divergence).
pub fn drive_routine(
    world: &mut GraspWorld,
    routine: &mut dyn GraspRoutine,
    on_step: &mut dyn FnMut(&SensorFrame),
) -> Result<(u32, u32)> {
    let per_tick = tick_travel(world);
    let mut progressed = [true; 3];
    let (mut steps, mut ticks) = (0u32, 0u32);
    loop {
        let before = world.hand_config();
        let step = routine.next_step(&before.map(f64::from), progressed);
        let Some((k, _)) = command_step(world, step, per_tick)? else {
            break;
        };
        ticks += k;
        steps += 1;
        progressed = closing_progress(&before, &world.hand_config());
        on_step(world.sensors());
    }
    Ok((steps, ticks))
}

fn finish(
    world: &mut GraspWorld,
    s0: u64,
    steps: u32,
    ticks: u32,
    stop: StopReason,
) -> Result<SfrTrial> {
    let end_grasp = world.hand_config().map(f64::from);
    let lift = world.lift()?;
    Ok(SfrTrial {
        held: lift.in_hand,
        spilled: lift.counts.spilled,
        steps,
        ticks,
        stop,
        end_grasp,
        physics_steps: world.total_steps() - s0,
    })
}

/// One SFR trial: reset to `seeds.pile`, approach with `pregrasp` (the world's seeded jitter),
/// run the SFR seeded with `seeds.routine`, lift and count. `on_step` sees every step's sensors.
///
/// # Errors
/// An invalid SFR config or a world error.
pub fn run_sfr_trial(
    world: &mut GraspWorld,
    pregrasp: &PreGrasp,
    config: &SfrConfig,
    seeds: TrialSeeds,
    on_step: &mut dyn FnMut(&SensorFrame),
) -> Result<SfrTrial> {
    let mut sfr = Sfr::new(*config, &pregrasp.joints(), seeds.routine)?;
    let (s0, steps, ticks) = run_on_pile(world, pregrasp, seeds.pile, &mut sfr, on_step)?;
    let stop = if sfr.steps() >= config.max_steps {
        StopReason::Completed
    } else {
        StopReason::Stalled
    };
    finish(world, s0, steps, ticks, stop)
}

/// Resets the world to pile `pile_seed`, approaches `pregrasp` and drives `routine` to its end;
/// returns the world's step count before, and the routine's steps and ticks.
fn run_on_pile(
    world: &mut GraspWorld,
    pregrasp: &PreGrasp,
    pile_seed: u64,
    routine: &mut dyn GraspRoutine,
    on_step: &mut dyn FnMut(&SensorFrame),
) -> Result<(u64, u32, u32)> {
    let s0 = world.total_steps();
    world.reset(pile_seed)?;
    world.approach(pregrasp, None)?;
    let (steps, ticks) = drive_routine(world, routine, on_step)?;
    Ok((s0, steps, ticks))
}

/// One synergy trial: as [`run_sfr_trial`] with the synergy from `pregrasp` to its end-grasp
/// (the same pile and approach as the SFR trial with `pile_seed`). `stop` is `Completed` when
/// the hold ran its `max_hold_steps`, else `Stalled`.
///
/// # Errors
/// A world error.
pub fn run_synergy_trial(
    world: &mut GraspWorld,
    pregrasp: &PreGrasp,
    synergy: &Synergy,
    pile_seed: u64,
    on_step: &mut dyn FnMut(&SensorFrame),
) -> Result<SfrTrial> {
    let mut syn = synergy.clone();
    let (s0, steps, ticks) = run_on_pile(world, pregrasp, pile_seed, &mut syn, on_step)?;
    let stop = if (steps as usize) < syn.waypoints() + syn.config().max_hold_steps {
        StopReason::Stalled
    } else {
        StopReason::Completed
    };
    finish(world, s0, steps, ticks, stop)
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::{SynergyConfig, clamp_to_limits};
    use crate::world::{HandSpec, SceneConfig};

    fn world() -> GraspWorld {
        let mut c = SceneConfig::default();
        c.pile.count = 12;
        c.pile.cache_size = 1;
        GraspWorld::new(c, 4).unwrap()
    }

    #[test]
    fn sfr_trial_is_deterministic_and_consistent() {
        let p = PreGrasp::from_degrees(0.0, 72.0, 90.0);
        let cfg = SfrConfig::default();
        let seeds = TrialSeeds::derive(1, p.key(), 0);
        let mut frames = Vec::new();
        let mut w = world();
        let a = run_sfr_trial(&mut w, &p, &cfg, seeds, &mut |f| frames.push(*f)).unwrap();
        assert!(a.steps >= 1 && a.steps as usize <= cfg.max_steps);
        assert!(a.ticks >= a.steps);
        assert_eq!(frames.len(), a.steps as usize);
        assert!(a.held + a.spilled <= 12);
        let c = clamp_to_limits(a.end_grasp, &HandSpec::default());
        assert!(
            c.iter()
                .zip(&a.end_grasp)
                .all(|(x, y)| (x - y).abs() < 1e-6),
            "{:?}",
            a.end_grasp
        );
        assert!((a.end_grasp[0] - p.spread).abs() < 1e-5, "spread is held");
        // Same seeds on a world with another history: the same trial, frame for frame.
        let other = TrialSeeds::derive(1, p.key(), 5);
        run_sfr_trial(&mut w, &p, &cfg, other, &mut |_| {}).unwrap();
        let mut frames2 = Vec::new();
        let b = run_sfr_trial(&mut w, &p, &cfg, seeds, &mut |f| frames2.push(*f)).unwrap();
        assert_eq!(a.held, b.held);
        assert_eq!(a.end_grasp, b.end_grasp);
        assert_eq!(frames, frames2);
    }

    #[test]
    fn synergy_trial_walks_to_the_end_grasp() {
        let p = PreGrasp::from_degrees(0.0, 40.0, 40.0);
        let mut end = p.joints();
        end[1] += 0.5;
        end[2] += 0.5;
        end[3] += 0.5;
        let syn = Synergy::new(
            SynergyConfig::default(),
            &p.joints(),
            &end,
            &HandSpec::default(),
        )
        .unwrap();
        let mut w = world();
        let t = run_synergy_trial(&mut w, &p, &syn, 7, &mut |_| {}).unwrap();
        let cfg = syn.config();
        let n = t.steps as usize;
        assert!(
            n >= syn.waypoints() + cfg.hold_steps,
            "path and hold run whole"
        );
        assert!(n <= syn.waypoints() + cfg.max_hold_steps);
        assert_eq!(
            t.stop == StopReason::Stalled,
            n < syn.waypoints() + cfg.max_hold_steps
        );
        // Fingers closed from the pre-grasp (unless objects stopped them at once).
        assert!(t.end_grasp[1] > p.f12 + 0.01, "{t:?}");
    }

    /// The selected synergies hold about what the SFR holds from the same pre-grasps on the
    /// same piles (docs/selection.md, "Synergy replay"); the first synergy, lifted 1-3 ticks
    /// after the path, held 0.09 on average from built-in CPPG2 (200 trials), and lifting at
    /// once after the path holds far less here too.
    #[test]
    fn synergy_holds_where_the_sfr_holds() {
        let mut c = SceneConfig::default();
        c.pile.cache_size = 3;
        let mut w = GraspWorld::new(c, 0).unwrap();
        let types = crate::grasp::GraspTypes::default();
        let trials = 6;
        let mut unheld = 0;
        let mut total = 0;
        for name in ["cppg2", "cppg3", "bepg"] {
            let g = types.get(name).unwrap();
            let (p, syn) = (g.pre_grasp(), g.synergy(&HandSpec::default()).unwrap());
            // Lifting as soon as the path ends (no hold) is what the fix removed.
            let no_hold = SynergyConfig {
                hold_steps: 0,
                max_hold_steps: 0,
                ..SynergyConfig::default()
            };
            let quick =
                Synergy::new(no_hold, &p.joints(), &g.end_grasp(), &HandSpec::default()).unwrap();
            let (mut sfr, mut synergy) = (0, 0);
            for i in 0..trials {
                let seeds = TrialSeeds::derive(3, p.key(), i);
                let cfg = SfrConfig::default();
                sfr += run_sfr_trial(&mut w, &p, &cfg, seeds, &mut |_| {})
                    .unwrap()
                    .held;
                synergy += run_synergy_trial(&mut w, &p, &syn, seeds.pile, &mut |_| {})
                    .unwrap()
                    .held;
                unheld += run_synergy_trial(&mut w, &p, &quick, seeds.pile, &mut |_| {})
                    .unwrap()
                    .held;
            }
            let n = trials as f64;
            let (a, b) = (sfr as f64 / n, synergy as f64 / n);
            assert!(a >= 1.0, "{name}: SFR mean {a}");
            assert!(b >= 1.0, "{name}: synergy mean {b} (SFR {a})");
            total += synergy;
        }
        assert!(
            unheld * 2 < total,
            "without the hold: {unheld} held, with: {total}"
        );
    }

    #[test]
    fn closing_progress_counts_only_closing() {
        let a = HandConfig::default();
        let mut b = a;
        b.proximal[0] = 0.01;
        b.distal[1] = -0.01;
        assert_eq!(closing_progress(&a, &b), [true, false, false]);
    }
}
