//! Timing of the same vector env stepped from Rust alone, for the Python benchmark
//! (`benchmarks/python_vector.py` compares it with stepping through the binding).
use std::time::Instant;

use mogt_envs::api::Space;
use mogt_envs::registry;
use mogt_envs::vec_env::{ActionBatch, SeedSpec, VecEnvConfig};
use mogt_mdp::seed::rng_from_seed;
use pyo3::prelude::*;

use crate::actions::HeldBatch;
use crate::env::parse_json;
use crate::errors::{MogtError, env_err, invalid_action};
use crate::spaces::ActionKind;

/// Batches of sampled actions the timed loop cycles through (the Python side does the same).
const RING: usize = 16;

/// Steps a `num_envs` vector env of `env_id` `steps` times from Rust (owned buffers, autoreset
/// next step, GIL released) after `reset(seed + i)`, and returns the elapsed seconds of the
/// stepping loop alone. Actions cycle through a ring of batches: `actions` (the batches
/// concatenated: `[R * N]` ints or `[R * N, *shape]` float32, as the Python side steps them), or
/// 16 batches sampled from the action space.
#[pyfunction]
#[pyo3(signature = (env_id, config_json, num_envs, steps, seed=0, actions=None))]
pub fn bench_rust_vec_step(
    py: Python<'_>,
    env_id: &str,
    config_json: Option<&str>,
    num_envs: usize,
    steps: usize,
    seed: u64,
    actions: Option<&Bound<'_, PyAny>>,
) -> PyResult<f64> {
    let cfg = parse_json(config_json, "the env config")?;
    let given = match actions {
        None => None,
        Some(obj) => {
            let probe = registry::make(env_id, &cfg).map_err(env_err)?;
            let kind = ActionKind::of(probe.dyn_action_space())?;
            let len = obj.len()?;
            if num_envs == 0 || len % num_envs != 0 || len == 0 {
                return Err(invalid_action(format!(
                    "actions: {len} rows is not a whole number of batches of {num_envs}"
                )));
            }
            let held = HeldBatch::new(obj, &kind, len)?;
            Some(match held.as_batch()? {
                ActionBatch::Discrete(a) => (a.to_vec(), Vec::new(), 1, len / num_envs),
                ActionBatch::Continuous { data, width } => {
                    (Vec::new(), data.to_vec(), width, len / num_envs)
                }
                _ => {
                    return Err(invalid_action(
                        "actions: MultiDiscrete is not supported here",
                    ));
                }
            })
        }
    };
    py.detach(|| {
        let mut env = registry::make_vec(env_id, &cfg, num_envs, &VecEnvConfig::default())?;
        let mut rng = rng_from_seed(seed);
        let space = env.single_action_space().clone();
        let mut ints: Vec<i64> = Vec::new();
        let mut floats: Vec<f32> = Vec::new();
        let mut ring = RING;
        let width = match (given, &space) {
            (Some((i, f, w, r)), _) => {
                ints = i;
                floats = f;
                ring = r;
                w
            }
            (None, Space::Discrete(d)) => {
                ints = (0..RING * num_envs).map(|_| d.sample(&mut rng)).collect();
                1
            }
            (None, Space::Box(b)) => {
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
            let r = t % ring;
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
