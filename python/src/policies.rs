//! Learned policies (`mogt train-policy`'s POLICY_DIRs) for Python: load a directory and act
//! greedily on observation batches, or train one with burn (the GIL released), so
//! `mogt.policies` runs exactly what `mogt compare` and `mogt evaluate --policy` run.
use std::path::PathBuf;

use mogt_mdp::seed::{rng_from_seed, substream};
use mogt_policies::train::ActionsOut;
use mogt_policies::{Algo, LearnedPolicy, PolicyDir, PolicyError, TrainOptions, train};
use numpy::{PyArray1, PyReadonlyArrayDyn};
use pyo3::prelude::*;

use crate::errors::{
    InvalidConfig, InvalidModel, MogtError, env_err, invalid_config, io_err, mdp_err,
};
use crate::pool::in_pool;

/// Maps an error of the learned-policy crate: bad options to `InvalidConfig`, malformed
/// directories and network files to `InvalidModel`, the env and MDP layers' errors as theirs.
pub fn policy_err(e: PolicyError) -> PyErr {
    let msg = e.to_string();
    match e {
        PolicyError::Invalid { .. } | PolicyError::Unsupported { .. } => {
            InvalidConfig::new_err(msg)
        }
        PolicyError::Format { .. } | PolicyError::Model { .. } => InvalidModel::new_err(msg),
        PolicyError::Env(e) => env_err(e),
        PolicyError::Mdp(e) => mdp_err(e),
        _ => MogtError::new_err(msg),
    }
}

/// JSON text (the value came from serde, so encoding it cannot fail; the message says what if
/// it did).
fn to_json<T: serde::Serialize>(v: &T, what: &str) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| MogtError::new_err(format!("cannot encode {what}: {e}")))
}

/// Parses optional JSON text (`None`: null).
fn parse_opt(text: Option<&str>, what: &str) -> PyResult<serde_json::Value> {
    text.map_or(Ok(serde_json::Value::Null), |t| {
        serde_json::from_str(t).map_err(|e| invalid_config(format!("{what}: {e}")))
    })
}

/// A loaded POLICY_DIR: its greedy actions on `[N x obs_dim]` float32 observations.
#[pyclass(name = "LearnedPolicy", module = "mogt._mogt", frozen)]
pub struct PyLearnedPolicy {
    inner: LearnedPolicy,
}

impl PyLearnedPolicy {
    /// The observations as a slice, their row count and the action width.
    fn rows<'a>(
        &self,
        obs: &'a PyReadonlyArrayDyn<'_, f32>,
    ) -> PyResult<(&'a [f32], usize, usize)> {
        let x = obs
            .as_slice()
            .map_err(|e| invalid_config(format!("obs: {e}")))?;
        Ok((x, x.len() / self.obs_dim().max(1), self.action_width()))
    }
}

#[pymethods]
impl PyLearnedPolicy {
    /// Loads the POLICY_DIR at `path`.
    #[new]
    fn new(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        if !path.join("policy.json").exists() {
            let msg = format!("{}: no policy.json (not a POLICY_DIR)", path.display());
            let source = std::io::Error::from(std::io::ErrorKind::NotFound);
            return Err(io_err(msg, &path.display().to_string(), &source));
        }
        let inner = py
            .detach(|| LearnedPolicy::load(&path))
            .map_err(policy_err)?;
        Ok(Self { inner })
    }

    /// The directory's `policy.json` as JSON text.
    fn policy_json(&self) -> PyResult<String> {
        to_json(self.inner.file(), "policy.json")
    }

    /// Flat observation length.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.inner.facts().obs_dim
    }

    /// Width of its Box actions (0: discrete actions).
    #[getter]
    fn action_width(&self) -> usize {
        self.inner.action_width()
    }

    /// Greedy actions of C-contiguous float32 observations: int64 per row (Discrete) or
    /// float32 `rows * action_width` row-major (Box, the Gaussian's mean clipped to the bounds).
    fn greedy<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArrayDyn<'py, f32>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (x, rows, width) = self.rows(&obs)?;
        Ok(if width == 0 {
            let mut out = vec![0i64; rows];
            self.inner.greedy(x, &mut out).map_err(policy_err)?;
            PyArray1::from_vec(py, out).into_any()
        } else {
            let mut out = vec![0f32; rows * width];
            self.inner.greedy_box(x, &mut out).map_err(policy_err)?;
            PyArray1::from_vec(py, out).into_any()
        })
    }

    /// Actions drawn from a PPO policy's distribution for C-contiguous float32 observations,
    /// from the stream `substream(seed, draw)`: int64 per row (Discrete) or float32
    /// `rows * action_width` row-major (Box, clipped to the bounds).
    fn sample<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArrayDyn<'py, f32>,
        seed: u64,
        draw: u64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (x, rows, width) = self.rows(&obs)?;
        let mut rng = rng_from_seed(substream(seed, draw));
        let (mut discrete, mut continuous) = if width == 0 {
            (vec![0i64; rows], Vec::new())
        } else {
            (Vec::new(), vec![0f32; rows * width])
        };
        let out = ActionsOut {
            discrete: &mut discrete,
            continuous: &mut continuous,
        };
        self.inner.sample(x, &mut rng, out).map_err(policy_err)?;
        Ok(if width == 0 {
            PyArray1::from_vec(py, discrete).into_any()
        } else {
            PyArray1::from_vec(py, continuous).into_any()
        })
    }
}

/// Trains (or resumes) `mogt train-policy --env ENV_ID --algo ALGO [--config JSON] [--steps N]
/// [--envs K] [--seed S] [--hyper JSON] --out OUT` with the GIL released on `threads` workers
/// (`None`: all cores); returns the finished `policy.json` as JSON text.
#[pyfunction]
#[pyo3(signature = (env_id, algo, out, config_json=None, steps=None, envs=None, seed=0,
    hyper_json=None, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn policies_train(
    py: Python<'_>,
    env_id: &str,
    algo: &str,
    out: PathBuf,
    config_json: Option<&str>,
    steps: Option<u64>,
    envs: Option<usize>,
    seed: u64,
    hyper_json: Option<&str>,
    threads: Option<usize>,
) -> PyResult<String> {
    let algo: Algo = algo.parse().map_err(policy_err)?;
    let mut opts = TrainOptions::new(env_id, algo);
    opts.config = parse_opt(config_json, "config")?;
    opts.hyper = parse_opt(hyper_json, "hyper")?;
    opts.steps = steps;
    opts.envs = envs;
    opts.seed = seed;
    let dir = PolicyDir::new(&out);
    let file = in_pool(py, threads, || train(&opts, &dir, &mut ()))?.map_err(policy_err)?;
    to_json(&file, "policy.json")
}

/// Adds the learned-policy class and functions to the native module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyLearnedPolicy>()?;
    m.add_function(wrap_pyfunction!(policies_train, m)?)?;
    Ok(())
}
