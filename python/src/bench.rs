//! Timing of the same vector env stepped from Rust alone, for the Python benchmark
//! (`benchmarks/python_vector.py` compares it with stepping through the binding).
use std::time::Instant;

use mogt_envs::api::{Space, registry};
use mogt_envs::vec_env::{ActionBatch, SeedSpec, VecEnvConfig};
use mogt_mdp::seed::rng_from_seed;
use pyo3::prelude::*;

use crate::env::parse_json;
use crate::errors::{MogtError, env_err};

/// Batches of sampled actions the timed loop cycles through (the Python side does the same).
const RING: usize = 16;

/// Steps a `num_envs` vector env of `env_id` `steps` times from Rust (owned buffers, autoreset
/// next step, actions sampled once into a ring of 16 batches, GIL released) and returns the
/// elapsed seconds of the stepping loop alone.
#[pyfunction]
#[pyo3(signature = (env_id, config_json, num_envs, steps, seed=0))]
pub fn bench_rust_vec_step(
    py: Python<'_>,
    env_id: &str,
    config_json: Option<&str>,
    num_envs: usize,
    steps: usize,
    seed: u64,
) -> PyResult<f64> {
    let cfg = parse_json(config_json, "the env config")?;
    py.detach(|| {
        let mut env = registry::make_vec(env_id, &cfg, num_envs, &VecEnvConfig::default())?;
        let mut rng = rng_from_seed(seed);
        let space = env.single_action_space().clone();
        let mut ints: Vec<i64> = Vec::new();
        let mut floats: Vec<f32> = Vec::new();
        let width = match &space {
            Space::Discrete(d) => {
                ints = (0..RING * num_envs).map(|_| d.sample(&mut rng)).collect();
                1
            }
            Space::Box(b) => {
                let w = b.size();
                floats = vec![0.0; RING * num_envs * w];
                for chunk in floats.chunks_mut(w) {
                    b.sample_into(&mut rng, chunk);
                }
                w
            }
            _ => {
                return Ok(Err(MogtError::new_err(
                    "bench_rust_vec_step supports Discrete and Box action spaces",
                )));
            }
        };
        env.reset_owned(SeedSpec::Offset(seed), None, None)?;
        let start = Instant::now();
        for t in 0..steps {
            let r = t % RING;
            let batch = if ints.is_empty() {
                let span = num_envs * width;
                ActionBatch::Continuous {
                    data: &floats[r * span..(r + 1) * span],
                    width,
                }
            } else {
                ActionBatch::Discrete(&ints[r * num_envs..(r + 1) * num_envs])
            };
            env.step_owned(batch)?;
        }
        Ok(Ok(start.elapsed().as_secs_f64()))
    })
    .map_err(env_err)?
}
