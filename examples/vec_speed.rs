//! Steps `mogt/TransferModel-v0` in a serial `VecEnv` of 64 (or single envs in a plain loop)
//! and prints env-steps per second of wall time. For CPU-time figures on a busy machine run it
//! under `perf stat -e task-clock`.
//!
//! Run: `cargo run --release --example vec_speed -- [vec|loop] [batches]` (defaults vec, 200000).

use std::hint::black_box;
use std::time::Instant;

use anyhow::Result;
use mogt_envs::api::Env;
use mogt_envs::envs::{TransferModelConfig, TransferModelEnv};
use mogt_envs::vec_env::{Parallelism, SeedSpec};
use mogt_envs::{VecEnv, VecEnvConfig};

const N: usize = 64;

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let which = args.next().unwrap_or_else(|| "vec".into());
    let batches: usize = args
        .next()
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(200_000);
    let actions: Vec<usize> = (0..N).map(|i| i % 4).collect();
    let t0 = Instant::now();
    let mut check = 0.0;
    match which.as_str() {
        "loop" => {
            let mut envs = (0..N)
                .map(|_| TransferModelEnv::new(TransferModelConfig::default()))
                .collect::<Result<Vec<_>, _>>()?;
            for (i, e) in envs.iter_mut().enumerate() {
                e.reset(Some(i as u64), None)?;
            }
            for _ in 0..batches {
                for (e, a) in envs.iter_mut().zip(&actions) {
                    let s = e.step(a)?;
                    check += s.reward;
                    if s.done() {
                        e.reset(None, None)?;
                    }
                }
            }
        }
        _ => {
            let cfg = VecEnvConfig {
                parallelism: Parallelism::Serial,
                ..VecEnvConfig::default()
            };
            let mut v = VecEnv::from_fn(N, cfg, |_| {
                TransferModelEnv::new(TransferModelConfig::default())
            })?;
            v.reset(SeedSpec::Hash(1), None, None)?;
            for _ in 0..batches {
                v.step(black_box(&actions))?;
                check += v.buffers().rewards[0];
            }
        }
    }
    let dt = t0.elapsed().as_secs_f64();
    let steps = (batches * N) as f64;
    println!(
        "{which}: {steps:.0} env-steps in {dt:.3} s = {:.1} M steps/s wall (checksum {check})",
        steps / dt / 1e6
    );
    Ok(())
}
