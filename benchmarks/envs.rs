//! Environment throughput (docs/env-api.md): steps/s of each env alone and in a `VecEnv` of N = 1,
//! 2, 8, 32, 64, 128 on 1 and 2 threads (physics envs: smaller N); serial vs parallel stepping of
//! large batches (where rayon starts to pay off); physics envs' step time next to the same world
//! calls made directly (env-layer overhead). Figures and commands: benchmarks/RESULTS.md,
//! "Environments".
//!
//! Run: `cargo bench --bench envs` (add a filter, e.g. `-- transfer_model`, to run one group).

#![allow(missing_docs)] // criterion_group! generates an undocumented fn

mod common;

use std::hint::black_box;

use criterion::measurement::WallTime;
use criterion::{
    BenchmarkGroup, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main,
};
use mogt_envs::api::{Env, EnvResult};
use mogt_envs::envs::{
    GraspConfig, GraspEnv, LiftConfig, LiftEnv, TransferConfig, TransferEnv, TransferModelConfig,
    TransferModelEnv,
};
use mogt_envs::grasp::trial::drive_routine;
use mogt_envs::grasp::{GraspRoutine, GraspTypes, RoutineStep};
use mogt_envs::vec_env::{Parallelism, SeedSpec};
use mogt_envs::world::{GraspWorld, SceneConfig};
use mogt_envs::{VecEnv, VecEnvConfig};
use mogt_mdp::seed::rng_from_seed;
use rand::RngCore;

use common::{group, pool};

fn quick(c: &mut Criterion) -> &mut Criterion {
    c
}

fn model_env() -> TransferModelEnv {
    TransferModelEnv::new(TransferModelConfig::default()).expect("default model")
}

/// `n` envs of `make` stepped by `par`, reset from the same seed in every benchmark.
fn reset_vec<E: Env>(n: usize, par: Parallelism, make: impl Fn() -> EnvResult<E>) -> VecEnv<E> {
    let cfg = VecEnvConfig {
        parallelism: par,
        ..VecEnvConfig::default()
    };
    let mut v = VecEnv::from_fn(n, cfg, |_| make()).expect("vec env");
    v.reset(SeedSpec::Hash(1), None, None).expect("reset");
    v
}

fn vec_of(n: usize, par: Parallelism) -> VecEnv<TransferModelEnv> {
    reset_vec(n, par, || Ok(model_env()))
}

/// One vector-env step benchmark: the env is built outside the timing and stepped inside the
/// pool `p` (the group's throughput, set per batch size by the caller, counts envs).
fn bench_vec_step<E: Env>(
    g: &mut BenchmarkGroup<'_, WallTime>,
    p: &rayon::ThreadPool,
    id: BenchmarkId,
    make: impl Fn() -> VecEnv<E>,
    actions: &[E::Action],
) {
    g.bench_function(id, |b| {
        let mut v = make();
        p.install(|| b.iter(|| v.step(black_box(actions)).expect("step")));
    });
}

fn transfer_model(c: &mut Criterion) {
    let c = quick(c);
    // 2 s per figure: with 1 s, runs on this shared 2-core machine scattered by +-25 %.
    let mut g = group(c, "transfer_model", 30, 500, 2000);

    // A single env with its own reset at the end of each episode.
    g.throughput(Throughput::Elements(1));
    g.bench_function("single", |b| {
        let mut env = model_env();
        env.reset(Some(1), None).expect("reset");
        let mut a = 0usize;
        b.iter(|| {
            a = (a + 1) & 3;
            match env.step(&a) {
                Ok(s) if s.done() => {
                    env.reset(None, None).expect("reset");
                    s.reward
                }
                Ok(s) => black_box(s.reward),
                Err(_) => 0.0,
            }
        });
    });

    for threads in [1usize, 2] {
        let p = pool(threads);
        for n in [1usize, 2, 8, 32, 64, 128] {
            let actions: Vec<usize> = (0..n).map(|i| i % 4).collect();
            g.throughput(Throughput::Elements(n as u64));
            let id = BenchmarkId::new(format!("vec_auto_{threads}t"), n);
            bench_vec_step(&mut g, &p, id, || vec_of(n, Parallelism::Auto), &actions);
        }
    }
    g.finish();
}

/// Where rayon pays off for a cheap env: serial vs parallel stepping of big batches, 2 threads.
fn break_even(c: &mut Criterion) {
    let c = quick(c);
    let mut g = group(c, "transfer_model_break_even", 15, 300, 1000);
    let p = pool(2);
    for n in [256usize, 1024, 4096, 16384] {
        let actions: Vec<usize> = (0..n).map(|i| i % 4).collect();
        g.throughput(Throughput::Elements(n as u64));
        for (name, par) in [
            ("serial", Parallelism::Serial),
            ("parallel", Parallelism::Parallel),
        ] {
            let id = BenchmarkId::new(name, n);
            bench_vec_step(&mut g, &p, id, || vec_of(n, par), &actions);
        }
    }
    g.finish();
}

/// Physics-backed envs: steps/s alone and in vector envs (1 and 2 threads), and the env layer's
/// overhead over the same world calls made directly from the same state (same run).
fn physics_envs(c: &mut Criterion) {
    let c = quick(c);
    let mut g = group(c, "physics_envs", 10, 500, 3000);
    g.throughput(Throughput::Elements(1));

    // Transfer-v0 on the default scene (30 balls, n = 10): one step = one MOGT action.
    let tcfg = TransferConfig {
        max_steps: 1_000_000,
        ..TransferConfig::default()
    };
    let mut env = TransferEnv::new(tcfg.clone()).expect("transfer env");
    env.reset(Some(1), None).expect("reset");
    let s0 = env.world().total_steps();
    let mut probe_steps = 0;
    for a in 0..8 {
        if env.step(&(a % 5)).expect("step").done() {
            env.reset(None, None).expect("reset");
        }
        probe_steps += 1;
    }
    let per_action = (env.world().total_steps() - s0) as f64 / f64::from(probe_steps);
    eprintln!("transfer_v0: {per_action:.0} rapier steps per env step (mean of 8)");
    env.reset(Some(1), None).expect("reset");
    g.bench_function("transfer_v0_step", |b| {
        let mut a = 0usize;
        b.iter(|| {
            a = (a + 1) % 5;
            if env.step(&a).expect("step").done() {
                env.reset(None, None).expect("reset");
            }
        });
    });
    // The same MOGT actions made directly on a GraspWorld (approach, synergy, lift, carry or
    // drop back): the env layer's overhead is transfer_v0_step / world_action - 1.
    let types = GraspTypes::default();
    let hand = SceneConfig::default().hand;
    let ready: Vec<_> = types
        .grasps
        .iter()
        .map(|g| (g.pre_grasp(), g.synergy(&hand).expect("synergy")))
        .collect();
    // Same world and pile as the env's `reset(Some(1))`, same action sequence.
    let mut w = GraspWorld::new(SceneConfig::default(), 0).expect("world");
    w.reset(rng_from_seed(1).next_u64()).expect("reset");
    g.bench_function("world_action_direct", |b| {
        let mut a = 0usize;
        b.iter(|| {
            a = (a + 1) % 5;
            let (pre, syn) = &ready[a];
            w.approach(pre, None).expect("approach");
            let mut syn = syn.clone();
            drive_routine(&mut w, &mut syn, &mut |_| {}).expect("synergy");
            let k = w.lift().expect("lift").in_hand;
            let t = w.counts().destination;
            if t + k > 10 {
                w.drop_back().expect("drop");
            } else {
                w.carry_and_release().expect("carry");
            }
            if w.counts().destination >= 10 || w.counts().source < 10 {
                w.reset(a as u64).expect("reset");
            }
        });
    });

    // Lift-v0 (one tick per step) alone, and its bare ticks.
    let mut lift = LiftEnv::new(LiftConfig {
        max_steps: 1_000_000,
        ..LiftConfig::default()
    })
    .expect("lift env");
    lift.reset(Some(1), None).expect("reset");
    let s0 = lift.world().total_steps();
    for _ in 0..20 {
        lift.step(&0).expect("step");
    }
    eprintln!(
        "lift_v0: {:.1} rapier steps per env step (mean of 20)",
        (lift.world().total_steps() - s0) as f64 / 20.0
    );
    lift.reset(Some(1), None).expect("reset");
    // The same ticks made directly on a GraspWorld (synergy waypoint -> command_joints; re-open
    // every 31 ticks): the env layer's overhead is lift_v0_step / world_tick_direct - 1.
    // Same world, pile and approach as the env's `reset(Some(1))`, so both follow the same
    // trajectory (continue x30, re-open).
    let mut w2 = GraspWorld::new(SceneConfig::default(), 0).expect("world");
    w2.reset(rng_from_seed(1).next_u64()).expect("reset");
    let cppg2 = types.get("cppg2").expect("cppg2");
    let hand = SceneConfig::default().hand;
    let pre2 = cppg2.pre_grasp();
    let syn2 = cppg2.synergy(&hand).expect("synergy");
    w2.approach(&pre2, None).expect("approach");
    g.bench_function("world_tick_direct", |b| {
        let mut syn = syn2.clone();
        let mut progressed = [true; 3];
        let mut t = 0u32;
        b.iter(|| {
            t += 1;
            if t % 31 == 0 {
                w2.reopen().expect("reopen");
                syn = syn2.clone();
                progressed = [true; 3];
                return;
            }
            let measured = w2.hand_config().map(f64::from);
            let q = match syn.next_step(&measured, progressed) {
                RoutineStep::Command(q) => q,
                _ => measured,
            };
            let r = w2.command_joints(&q.map(|v| v as f32)).expect("tick");
            progressed = r.progress.map(|m| m > 1e-4);
            black_box(w2.sensors().features());
        });
    });
    g.bench_function("lift_v0_step", |b| {
        let mut t = 0u32;
        b.iter(|| {
            t += 1;
            // Continue 30 ticks, then re-open, so the hand stays in the pile.
            let a = if t % 31 == 0 { 2 } else { 0 };
            if lift.step(&a).expect("step").done() {
                lift.reset(None, None).expect("reset");
            }
        });
    });
    // Grasp-v0: pick cppg2 then flex; lift every 40 steps.
    let mut grasp = GraspEnv::new(GraspConfig {
        max_steps: 1_000_000,
        ..GraspConfig::default()
    })
    .expect("grasp env");
    grasp.reset(Some(1), None).expect("reset");
    g.bench_function("grasp_v0_step", |b| {
        let mut t = 0u32;
        b.iter(|| {
            t += 1;
            let a = if t % 40 == 0 {
                [1.0, 0.0, 0.0, 0.0]
            } else {
                [0.0, -0.2, 0.3, 0.3]
            };
            if grasp.step(&a).expect("step").done() {
                grasp.reset(None, None).expect("reset");
            }
        });
    });

    // Vector envs of Lift-v0 on 1 and 2 threads (2-thread scaling).
    for threads in [1usize, 2] {
        let p = pool(threads);
        for n in [1usize, 2, 8, 32] {
            g.throughput(Throughput::Elements(n as u64));
            let id = BenchmarkId::new(format!("lift_v0_vec_{threads}t"), n);
            let lift = || LiftEnv::new(LiftConfig::default());
            let make = || reset_vec(n, Parallelism::Auto, lift);
            bench_vec_step(&mut g, &p, id, make, &vec![0; n]);
        }
        for n in [2usize, 8] {
            g.throughput(Throughput::Elements(n as u64));
            let actions: Vec<usize> = (0..n).map(|i| i % 5).collect();
            let id = BenchmarkId::new(format!("transfer_v0_vec_{threads}t"), n);
            let transfer = || TransferEnv::new(tcfg.clone());
            let make = || reset_vec(n, Parallelism::Auto, transfer);
            bench_vec_step(&mut g, &p, id, make, &actions);
        }
    }
    g.finish();
}

criterion_group!(benches, transfer_model, break_even, physics_envs);
criterion_main!(benches);
