//! Sweep throughput (docs/selection.md): one SFR trial (reset to a cached 30-sphere pile, approach,
//! SFR, lift, count) on one world, i.e. trials/s per core. Whole-sweep rates (files, traces, two
//! threads) are measured with `mogt sweep` itself: benchmarks/RESULTS.md, "Sweep and selection".
//!
//! Run: `cargo bench --bench sweep`.
#![allow(missing_docs)] // criterion_group! generates an undocumented fn

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use mogt_agents::sweep::{SweepConfig, TrialRunner, WorldRunner};
use mogt_envs::grasp::{PreGrasp, TrialSeeds};

fn pregrasps() -> Vec<PreGrasp> {
    // A spread of pre-grasps from the paper grid (closing wide and narrow).
    [
        (0.0, 45.0, 60.0),
        (60.0, 66.0, 96.0),
        (120.0, 36.0, 24.0),
        (180.0, 75.0, 120.0),
    ]
    .iter()
    .map(|&(s, a, b)| PreGrasp::from_degrees(s, a, b))
    .collect()
}

fn sfr_trial(c: &mut Criterion) {
    let runner = WorldRunner::of(&SweepConfig::default());
    let mut world = runner.worker().expect("world");
    for i in 0..world.config().pile.cache_size {
        world.prepare_pile(i).expect("pile");
    }
    let ps = pregrasps();
    let mut g = c.benchmark_group("sweep");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(2));
    g.throughput(Throughput::Elements(1));
    let mut k = 0u64;
    g.bench_function("sfr_trial_30_spheres", |b| {
        b.iter(|| {
            k += 1;
            let p = &ps[(k % ps.len() as u64) as usize];
            let t = runner
                .run(
                    &mut world,
                    p,
                    TrialSeeds::derive(0, p.key(), k),
                    &mut |_| {},
                )
                .expect("trial");
            black_box(t.held)
        });
    });
    g.finish();
}

criterion_group!(benches, sfr_trial);
criterion_main!(benches);
