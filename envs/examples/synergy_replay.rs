//! Synergy vs SFR from the same pre-grasps on the same piles (a measurement aid for the finger
//! flexion synergy, docs/selection.md "Synergy replay").
//!
//! `cargo run --release -p mogt-envs --example synergy_replay -- GRASPS.json [TRIALS] [SEED]
//! [VARIANT ...]`: for every grasp type in the file, trial `i` of both routines runs on the pile
//! and approach of `TrialSeeds::derive(SEED, key, i)`; prints the mean held and the 0..5 counts.
//! Variants: `sfr`, `synergy` (the file's `SynergyConfig`), `default`
//! (`SynergyConfig::default()`), `short` (the old 3-tick hold
//! : `SynergyConfig::short_hold`), `old` (the first
//! synergy, ended by stalls on its path, 3-tick hold), `flex` (deterministic coupled flex at 3.5 deg until
//! stall, no end-grasp), or a `SynergyConfig` as inline JSON.
use std::path::Path;

use mogt_envs::grasp::trial::drive_routine;
use mogt_envs::grasp::{
    GraspRoutine, GraspTypes, RoutineStep, SfrConfig, Synergy, SynergyConfig, TrialSeeds,
    run_sfr_trial,
};
use mogt_envs::world::{GraspWorld, HandConfig, HandSpec, SceneConfig};

/// Ticks commanded and ticks in a row without progress: the end condition of both hand-written
/// routines below.
#[derive(Default)]
struct Stalls {
    steps: usize,
    stalled: usize,
}

impl Stalls {
    /// Takes in the progress of the last tick (there is none before the first command) and
    /// returns how many ticks in a row made none.
    fn observe(&mut self, progressed: [bool; 3]) -> usize {
        if self.steps > 0 {
            self.stalled = if progressed.iter().any(|&p| p) {
                0
            } else {
                self.stalled + 1
            };
        }
        self.stalled
    }
}

/// Deterministic coupled flex of all fingers until `stall` steps without progress.
struct Flex {
    step: f64,
    ticks: Stalls,
}

impl GraspRoutine for Flex {
    fn next_step(&mut self, _m: &HandConfig<f64>, progressed: [bool; 3]) -> RoutineStep {
        if self.ticks.observe(progressed) >= 3 || self.ticks.steps >= 60 {
            return RoutineStep::Done;
        }
        self.ticks.steps += 1;
        RoutineStep::Flex([self.step; 3])
    }
    fn steps(&self) -> usize {
        self.ticks.steps
    }
}

/// The first synergy (before 2026-12-14): straight path, end-grasp held 3 ticks, ended after 3
/// ticks without closing counted from the first tick (so an opening path ended it early).
struct Old {
    syn: Synergy,
    ticks: Stalls,
}

impl GraspRoutine for Old {
    fn next_step(&mut self, _m: &HandConfig<f64>, progressed: [bool; 3]) -> RoutineStep {
        if self.ticks.observe(progressed) >= 3 || self.ticks.steps >= self.syn.waypoints() + 3 {
            return RoutineStep::Done;
        }
        self.ticks.steps += 1;
        RoutineStep::Command(self.syn.waypoint(self.ticks.steps))
    }
    fn steps(&self) -> usize {
        self.ticks.steps
    }
}

enum Variant {
    Sfr,
    Flex,
    Old,
    Synergy(Option<SynergyConfig>),
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args.first().ok_or_else(|| {
        anyhow::anyhow!("usage: synergy_replay GRASPS.json [TRIALS] [SEED] [VARIANT ...]")
    })?;
    let trials: u64 = args.get(1).map_or(Ok(40), |s| s.parse())?;
    let seed: u64 = args.get(2).map_or(Ok(7), |s| s.parse())?;
    let mut variants = Vec::new();
    for v in args.iter().skip(3) {
        variants.push(match v.as_str() {
            "sfr" => (v.clone(), Variant::Sfr),
            "flex" => (v.clone(), Variant::Flex),
            "old" => (v.clone(), Variant::Old),
            "synergy" => (v.clone(), Variant::Synergy(None)),
            "default" => (v.clone(), Variant::Synergy(Some(SynergyConfig::default()))),
            "short" => (
                v.clone(),
                Variant::Synergy(Some(SynergyConfig::short_hold())),
            ),
            json => (
                v.clone(),
                Variant::Synergy(Some(serde_json::from_str(json)?)),
            ),
        });
    }
    if variants.is_empty() {
        variants.push(("sfr".into(), Variant::Sfr));
        variants.push(("synergy".into(), Variant::Synergy(None)));
    }
    let types = GraspTypes::load(Path::new(path))?;
    let mut scene = SceneConfig::default();
    scene.pile.count = types.objects as usize;
    let threads = std::env::var("THREADS").map_or(Ok(2), |s| s.parse())?;
    for g in &types.grasps {
        let pre = g.pre_grasp();
        for (name, var) in &variants {
            let syn = match var {
                Variant::Synergy(Some(c)) => Some(Synergy::new(
                    *c,
                    &pre.joints(),
                    &g.end_grasp(),
                    &scene.hand,
                )?),
                Variant::Synergy(None) => Some(g.synergy(&scene.hand)?),
                Variant::Old => Some(Synergy::new(
                    SynergyConfig::default(),
                    &pre.joints(),
                    &g.end_grasp(),
                    &scene.hand,
                )?),
                _ => None,
            };
            let held: Vec<(usize, u32)> = std::thread::scope(|s| {
                let hs: Vec<_> = (0..threads)
                    .map(|t| {
                        let (scene, syn) = (scene.clone(), syn.clone());
                        s.spawn(move || -> anyhow::Result<Vec<(usize, u32)>> {
                            let mut w = GraspWorld::new(scene, 0)?;
                            let mut out = Vec::new();
                            for i in (t..trials).step_by(threads as usize) {
                                let seeds = TrialSeeds::derive(seed, pre.key(), i);
                                let r = match (var, &syn) {
                                    (Variant::Sfr, _) => run_sfr_trial(
                                        &mut w,
                                        &pre,
                                        &SfrConfig::default(),
                                        seeds,
                                        &mut |_| {},
                                    )?,
                                    (Variant::Flex | Variant::Old, _) => {
                                        w.reset(seeds.pile)?;
                                        w.approach(&pre, None)?;
                                        let mut f = Flex {
                                            step: 3.5f64.to_radians(),
                                            ticks: Stalls::default(),
                                        };
                                        let mut o = Old {
                                            syn: match &syn {
                                                Some(s) => s.clone(),
                                                None => Synergy::new(
                                                    SynergyConfig::default(),
                                                    &pre.joints(),
                                                    &pre.joints(),
                                                    &HandSpec::default(),
                                                )?,
                                            },
                                            ticks: Stalls::default(),
                                        };
                                        let r: &mut dyn GraspRoutine = match var {
                                            Variant::Old => &mut o,
                                            _ => &mut f,
                                        };
                                        let (steps, _) = drive_routine(&mut w, r, &mut |_| {})?;
                                        let l = w.lift()?;
                                        out.push((l.in_hand, steps));
                                        continue;
                                    }
                                    (_, Some(sy)) => mogt_envs::grasp::run_synergy_trial(
                                        &mut w,
                                        &pre,
                                        sy,
                                        seeds.pile,
                                        &mut |_| {},
                                    )?,
                                    _ => unreachable!(),
                                };
                                out.push((r.held, r.steps));
                            }
                            Ok(out)
                        })
                    })
                    .collect();
                let mut all = Vec::new();
                for h in hs {
                    all.extend(h.join().map_err(|_| anyhow::anyhow!("thread panicked"))??);
                }
                anyhow::Ok(all)
            })?;
            let mut counts = [0u32; 6];
            for (h, _) in &held {
                counts[(*h).min(5)] += 1;
            }
            let n = held.len().max(1) as f64;
            let mean = held.iter().map(|(h, _)| *h as f64).sum::<f64>() / n;
            let steps = held.iter().map(|(_, s)| f64::from(*s)).sum::<f64>() / n;
            let short: String = name.chars().take(60).collect();
            println!(
                "{:6} {:60} mean {:.2}  P1 {:.2}  counts {:?}  steps {:.1}",
                g.name,
                short,
                mean,
                f64::from(counts[1]) / n,
                counts,
                steps
            );
        }
    }
    Ok(())
}
