//! Times one solver on the benchmark model (4 actions, q = 5) without criterion:
//! `cargo run --release -p mogt-mdp --example solve_timing -- exact 1000000 20`.
//! Run it under `/usr/bin/time -f %U` to get CPU time on a loaded machine.

use mogt_mdp::{MogtMdp, SolveOptions, SolverKind, solve};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let kind: SolverKind = args.get(1).map_or("exact", String::as_str).parse()?;
    let n: u32 = args.get(2).map_or(Ok(1_000_000), |s| s.parse())?;
    let reps: u32 = args.get(3).map_or(Ok(10), |s| s.parse())?;
    // The model of `benchmarks/solve.rs`, from the same action list.
    let m = MogtMdp::from_json_str(&format!(
        r#"{{"n": {n}, "actions": {}, "discount": 0.95}}"#,
        include_str!("../../benchmarks/bench_actions.json")
    ))?;
    let mut best = f64::INFINITY;
    let mut v0 = 0.0;
    for _ in 0..reps {
        let t = Instant::now();
        let sol = solve(&m, kind, &SolveOptions::default())?;
        best = best.min(t.elapsed().as_secs_f64());
        v0 = sol.values[0];
    }
    println!(
        "{kind} n={n}: best of {reps} = {:.3} ms (V(0) = {v0})",
        best * 1e3
    );
    Ok(())
}
