//! Solve time of the MOGT model with 4 actions and q = 5, for n = 10, 1e3 and 1e6, per solver.
//! `cargo bench --bench solve` (figures in benchmarks/RESULTS.md).

// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use mogt_mdp::{MogtMdp, SolveOptions, SolverKind, solve};
use std::hint::black_box;
use std::time::Duration;

/// The benchmark model: n objects, 4 grasp actions over 0..=5 objects (q = 5).
pub fn bench_model(n: u32) -> MogtMdp {
    let text = format!(
        r#"{{"n": {n}, "actions": {}, "discount": 0.95}}"#,
        include_str!("bench_actions.json")
    );
    MogtMdp::from_json_str(&text).expect("benchmark model is valid")
}

fn solvers(c: &mut Criterion) {
    let mut g = c.benchmark_group("solve");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for n in [10u32, 1_000, 1_000_000] {
        let m = bench_model(n);
        for kind in [SolverKind::Exact, SolverKind::Vi, SolverKind::Pi] {
            g.bench_with_input(BenchmarkId::new(kind.as_str(), n), &m, |b, m| {
                b.iter(|| solve(black_box(m), kind, &SolveOptions::default()).expect("solves"));
            });
        }
    }
    g.finish();
}

criterion_group!(benches, solvers);
criterion_main!(benches);
