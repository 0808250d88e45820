//! Physics world benchmarks (docs/physics.md): us per physics step for 10/30/60/100 objects, bare
//! pile vs hand + sensors; grasp trials per second at 30 objects; reset to a cached pile.
//!
//! `cargo bench --bench physics` (short criterion runs: the dev machine is shared).
#![allow(missing_docs)] // criterion_group! generates an undocumented fn

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use mogt_envs::grasp::{PreGrasp, run_close_lift_trial};
use mogt_envs::world::{GraspWorld, SceneConfig};

fn world(count: usize) -> GraspWorld {
    let mut cfg = SceneConfig::default();
    cfg.pile.count = count;
    cfg.pile.cache_size = 8;
    let mut w = GraspWorld::new(cfg, 1).expect("world");
    for i in 0..8 {
        w.prepare_pile(i).expect("pile");
    }
    w
}

fn pregrasp() -> PreGrasp {
    PreGrasp::from_degrees(0.0, 55.0, 75.0)
}

/// Time per physics step of the bare pile settling after a drop (hand parked, no sensors):
/// each sample re-drops a pile and times its first 120 steps (the busy part of the settle).
fn bare_step(w: &mut GraspWorld, iters: u64) -> Duration {
    let mut total = Duration::ZERO;
    let mut done = 0;
    let mut pile = 0;
    while done < iters {
        w.redrop(pile % 8, 0);
        pile += 1;
        let n = (iters - done).min(120) as u32;
        let t0 = Instant::now();
        w.step_idle(n);
        total += t0.elapsed();
        done += n as u64;
    }
    total
}

/// Time per physics step with the hand closing in the pile (FK, breakaway, sensors): each
/// sample resets, approaches (untimed) and times the closing ticks.
fn hand_step(w: &mut GraspWorld, iters: u64) -> Duration {
    let mut total = Duration::ZERO;
    let mut done = 0;
    let mut pile = 0;
    let per_tick = w.config().physics.steps_per_tick as u64;
    let full = w.config().hand.proximal_speed * w.dt() * per_tick as f32;
    while done < iters {
        w.reset(pile).expect("reset");
        pile += 1;
        w.approach(&pregrasp(), None).expect("approach");
        let t0 = Instant::now();
        for _ in 0..30 {
            black_box(w.command_flex([full; 3]).expect("tick"));
            done += per_tick;
            if done >= iters {
                break;
            }
        }
        total += t0.elapsed();
    }
    total
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("physics_step");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for n in [10usize, 30, 60, 100] {
        let mut w = world(n);
        g.bench_function(format!("bare_pile/{n}"), |b| {
            b.iter_custom(|it| bare_step(&mut w, it))
        });
        g.bench_function(format!("hand_sensors/{n}"), |b| {
            b.iter_custom(|it| hand_step(&mut w, it))
        });
    }
    g.finish();

    let mut g = c.benchmark_group("physics_trial");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(3));
    let mut w = world(30);
    let mut seed = 0u64;
    g.bench_function("grasp_trial/30", |b| {
        b.iter(|| {
            seed += 1;
            black_box(run_close_lift_trial(&mut w, &pregrasp(), seed, 60).expect("trial"))
        })
    });
    let mut seed = 0u64;
    g.bench_function("reset_cached/30", |b| {
        b.iter(|| {
            seed += 1;
            w.reset(black_box(seed)).expect("reset");
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
