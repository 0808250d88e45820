//! A synthetic sweep for the tests: a stand-in trial runner whose held count is visible in the
//! sensors (so a classifier can separate the classes), written with the real sweep code.
#![allow(dead_code)]

use std::path::Path;

use mogt_agents::sweep::{RunOptions, Shard, SweepConfig, TraceScale, TrialRunner, run_sweep};
use mogt_envs::grasp::{AngleRange, PreGrasp, PreGraspGrid, SfrTrial, StopReason, TrialSeeds};
use mogt_envs::world::SensorFrame;

/// Held count is `pile seed`-derived in 0..=4; each step shows `held` pressed palm taxels and a
/// strain proportional to it, with step-dependent joints.
pub struct SeparableRunner;

fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl TrialRunner for SeparableRunner {
    type Worker = ();

    fn worker(&self) -> mogt_agents::Result<()> {
        Ok(())
    }

    fn run(
        &self,
        _: &mut (),
        p: &PreGrasp,
        s: TrialSeeds,
        on_step: &mut dyn FnMut(&SensorFrame),
    ) -> mogt_agents::Result<SfrTrial> {
        let h = mix(s.pile ^ s.routine.rotate_left(17));
        let held = (h % 5) as usize;
        let steps = 6 + (h >> 8) as u32 % 5;
        for k in 0..steps {
            let mut f = SensorFrame::default();
            f.joints[1] = (p.f12 as f32 + 0.02 * k as f32).min(3.0);
            for i in 0..held * 4 {
                f.taxels[i] = 2.0 + 0.1 * k as f32;
            }
            f.strain[0] = 0.15 * held as f32;
            on_step(&f);
        }
        Ok(SfrTrial {
            held,
            spilled: 0,
            steps,
            ticks: steps,
            stop: StopReason::Stalled,
            end_grasp: p.joints(),
            physics_steps: 0,
        })
    }

    fn trace_scale(&self) -> TraceScale {
        TraceScale {
            taxel_full_scale: 10.0,
            strain_full_scale: 1.0,
        }
    }
}

/// A sweep config of 8 pre-grasps x `trials`.
pub fn tiny_config(trials: u32) -> SweepConfig {
    SweepConfig {
        grid: PreGraspGrid {
            spread: AngleRange::new(0.0, 60.0, 60.0),
            f12: AngleRange::new(30.0, 36.0, 6.0),
            f3: AngleRange::new(0.0, 12.0, 12.0),
        },
        trials,
        seed: 11,
        ..SweepConfig::default()
    }
}

/// Writes the synthetic sweep into `dir`.
pub fn write_sweep(dir: &Path, trials: u32) {
    run_sweep(
        dir,
        &tiny_config(trials),
        Shard::WHOLE,
        &SeparableRunner,
        &RunOptions::default(),
    )
    .expect("synthetic sweep");
}
