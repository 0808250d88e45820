//! Environment throughput (issue 5): steps/s of each env alone and in a `VecEnv` of
//! N = 1, 2, 8, 32, 64, 128 on 1 and 2 threads; serial vs parallel stepping of large batches
//! (where rayon starts to pay off). Figures and commands: benchmarks/RESULTS.md, "Environments".
//!
//! Run: `cargo bench --bench envs` (add a filter, e.g. `-- transfer_model`, to run one group).

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use mogt_envs::api::Env;
use mogt_envs::envs::{TransferModelConfig, TransferModelEnv};
use mogt_envs::vec_env::{Parallelism, SeedSpec};
use mogt_envs::{VecEnv, VecEnvConfig};

fn quick(c: &mut Criterion) -> &mut Criterion {
    c
}

fn model_env() -> TransferModelEnv {
    TransferModelEnv::new(TransferModelConfig::default()).expect("default model")
}

fn vec_of(n: usize, par: Parallelism) -> VecEnv<TransferModelEnv> {
    let cfg = VecEnvConfig {
        parallelism: par,
        ..VecEnvConfig::default()
    };
    let mut v = VecEnv::from_fn(n, cfg, |_| Ok(model_env())).expect("vec env");
    v.reset(SeedSpec::Hash(1), None, None).expect("reset");
    v
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}

fn transfer_model(c: &mut Criterion) {
    let c = quick(c);
    let mut g = c.benchmark_group("transfer_model");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));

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
            g.bench_with_input(
                BenchmarkId::new(format!("vec_auto_{threads}t"), n),
                &n,
                |b, &n| {
                    let mut v = vec_of(n, Parallelism::Auto);
                    p.install(|| b.iter(|| v.step(black_box(&actions)).expect("step")));
                },
            );
        }
    }
    g.finish();
}

/// Where rayon pays off for a cheap env: serial vs parallel stepping of big batches, 2 threads.
fn break_even(c: &mut Criterion) {
    let c = quick(c);
    let mut g = c.benchmark_group("transfer_model_break_even");
    g.sample_size(15)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    let p = pool(2);
    for n in [256usize, 1024, 4096, 16384] {
        let actions: Vec<usize> = (0..n).map(|i| i % 4).collect();
        g.throughput(Throughput::Elements(n as u64));
        for (name, par) in [
            ("serial", Parallelism::Serial),
            ("parallel", Parallelism::Parallel),
        ] {
            g.bench_with_input(BenchmarkId::new(name, n), &n, |b, &n| {
                let mut v = vec_of(n, par);
                p.install(|| b.iter(|| v.step(black_box(&actions)).expect("step")));
            });
        }
    }
    g.finish();
}

criterion_group!(benches, transfer_model, break_even);
criterion_main!(benches);
