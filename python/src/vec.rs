//! `_mogt.VecEnv`: a Rust `DynVecEnv` writing straight into numpy arrays this object owns.
//!
//! One flat uint8 numpy array holds every output, in three regions: f64 (rewards, info values,
//! final info values), f32 (obs, final obs) and bool (terminated, truncated, info masks, final
//! mask, final info masks). The Python side takes typed views of the regions once. A step makes
//! one checked borrow of it (plus one for the actions), casts the number regions with bytemuck
//! (no copy), releases the GIL and lets the Rust vector env write its results in place. The bool
//! flags go through a Rust-side `bool` scratch buffer copied into the bool region (a few hundred
//! bytes), since bytes cannot be borrowed as `bool` without `unsafe`. No allocation and no
//! Python object per step.
use std::sync::Mutex;

use mogt_envs::registry;
use mogt_envs::vec_env::{
    AutoresetMode, BatchMut, DynVecEnv, FinalMut, InfoMut, Parallelism, SeedSpec, VecEnvConfig,
};
use numpy::{PyArray1, PyArrayMethods, PyReadwriteArray1};

/// Byte lengths of the three regions of the output buffer for `n` envs, `d` obs, `k` info keys.
fn region_lens(n: usize, d: usize, k: usize) -> (usize, usize, usize) {
    (8 * (n + 2 * n * k), 4 * (2 * n * d), 3 * n + 2 * n * k)
}
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::actions::HeldBatch;
use crate::env::{DETACH_THRESHOLD_NS, image_array, parse_json};
use crate::errors::{MogtError, env_err, invalid_config};
use crate::fork::in_forked_child;
use crate::spaces::{ActionKind, describe_pair, metadata_dict};

/// Parses the autoreset mode name used by the Python package.
fn parse_mode(mode: &str) -> PyResult<AutoresetMode> {
    match mode {
        "next_step" => Ok(AutoresetMode::NextStep),
        "same_step" => Ok(AutoresetMode::SameStep),
        "disabled" => Ok(AutoresetMode::Disabled),
        other => Err(invalid_config(format!(
            "unknown autoreset mode {other:?}; expected next_step, same_step or disabled"
        ))),
    }
}

fn borrow_err(e: numpy::BorrowError) -> PyErr {
    MogtError::new_err(format!(
        "an output buffer of the vector env is borrowed elsewhere: {e}"
    ))
}

fn cast_err(e: bytemuck::PodCastError) -> PyErr {
    MogtError::new_err(format!(
        "an output buffer of the vector env is misaligned: {e:?}"
    ))
}

fn slice_err(e: numpy::AsSliceError) -> PyErr {
    MogtError::new_err(format!(
        "an output buffer of the vector env is not contiguous: {e}"
    ))
}

/// N Rust envs stepped together.
#[pyclass(module = "mogt._mogt", name = "VecEnv")]
pub struct PyVecEnv {
    // Mutex only makes the class `Sync` for pyo3; `&mut self` methods use `get_mut` (no lock).
    inner: Mutex<Box<dyn DynVecEnv>>,
    kind: ActionKind,
    n: usize,
    d: usize,
    k: usize,
    same_step: bool,
    detach: bool,
    /// Stepping is serial (built in, or switched for, a forked child).
    serial: bool,
    /// `f64 [rewards N | info N*K | final_info N*K]`, then `f32 [obs N*D | final_obs N*D]`,
    /// then `bool [terminated N | truncated N | info_present N*K | has_final N |
    /// final_present N*K]`, as bytes.
    bytes: Py<PyArray1<u8>>,
    /// Where the Rust env writes the bool region (copied into `bytes` after each call).
    flags: Vec<bool>,
}

/// The `BatchMut` over the three flat buffers.
fn batch<'a>(
    f32s: &'a mut [f32],
    f64s: &'a mut [f64],
    bools: &'a mut [bool],
    n: usize,
    d: usize,
    k: usize,
    with_final: bool,
) -> BatchMut<'a> {
    let (obs, final_obs) = f32s.split_at_mut(n * d);
    let (rewards, rest) = f64s.split_at_mut(n);
    let (info_values, final_values) = rest.split_at_mut(n * k);
    let (terminated, rest) = bools.split_at_mut(n);
    let (truncated, rest) = rest.split_at_mut(n);
    let (info_present, rest) = rest.split_at_mut(n * k);
    let (has_final, final_present) = rest.split_at_mut(n);
    BatchMut {
        obs,
        rewards,
        terminated,
        truncated,
        info: Some(InfoMut {
            values: info_values,
            present: info_present,
        }),
        final_obs: with_final.then_some(FinalMut {
            obs: final_obs,
            has_final,
            info: Some(InfoMut {
                values: final_values,
                present: final_present,
            }),
        }),
    }
}

impl PyVecEnv {
    fn env(&mut self) -> &mut Box<dyn DynVecEnv> {
        crate::unpoisoned(&mut self.inner)
    }

    /// Runs `f` on the env and the output buffers, the GIL released when stepping is costly.
    fn with_buffers<'py, R: Send>(
        &mut self,
        py: Python<'py>,
        f: impl FnOnce(&mut Box<dyn DynVecEnv>, BatchMut<'_>) -> R + Send,
    ) -> PyResult<R> {
        let mut bytes: PyReadwriteArray1<'py, u8> =
            self.bytes.bind(py).try_readwrite().map_err(borrow_err)?;
        let (n, d, k, same, detach) = (self.n, self.d, self.k, self.same_step, self.detach);
        let (l64, l32, _) = region_lens(n, d, k);
        let all = bytes.as_slice_mut().map_err(slice_err)?;
        let (b64, rest) = all.split_at_mut(l64);
        let (b32, region) = rest.split_at_mut(l32);
        let a: &mut [f32] = bytemuck::try_cast_slice_mut(b32).map_err(cast_err)?;
        let b: &mut [f64] = bytemuck::try_cast_slice_mut(b64).map_err(cast_err)?;
        let c = &mut self.flags;
        let forked = in_forked_child() && !self.serial;
        let env = match self.inner.get_mut() {
            Ok(e) => e,
            Err(p) => p.into_inner(),
        };
        if forked {
            // Built before a fork: rayon's pool died with the parent's threads.
            env.set_parallelism(Parallelism::Serial);
        }
        let out = batch(a, b, c, n, d, k, same);
        let r = if detach {
            py.detach(|| f(env, out))
        } else {
            f(env, out)
        };
        // The bool region mirrors the flags (written whole, so it never drifts from them).
        for (dst, &src) in region.iter_mut().zip(self.flags.iter()) {
            *dst = u8::from(src);
        }
        self.serial |= forked;
        Ok(r)
    }
}

#[pymethods]
impl PyVecEnv {
    /// `num_envs` envs registered as `env_id` (JSON config, shared), autoreset `mode`.
    #[new]
    #[pyo3(signature = (env_id, config_json, num_envs, mode="next_step"))]
    fn new(
        py: Python<'_>,
        env_id: &str,
        config_json: Option<&str>,
        num_envs: usize,
        mode: &str,
    ) -> PyResult<Self> {
        let cfg = parse_json(config_json, "the env config")?;
        let autoreset = parse_mode(mode)?;
        let mut vc = VecEnvConfig {
            autoreset,
            ..VecEnvConfig::default()
        };
        let serial = in_forked_child();
        if serial {
            vc.parallelism = Parallelism::Serial;
        }
        let env = py
            .detach(|| registry::make_vec(env_id, &cfg, num_envs, &vc))
            .map_err(env_err)?;
        let kind = ActionKind::of(env.single_action_space())?;
        let (n, d, k) = (env.num_envs(), env.obs_dim(), env.info_keys().len());
        let cost = env.metadata().step_cost_ns;
        let detach = cost.saturating_mul(n as u64) >= DETACH_THRESHOLD_NS;
        Ok(Self {
            inner: Mutex::new(env),
            kind,
            n,
            d,
            k,
            same_step: autoreset == AutoresetMode::SameStep,
            detach,
            serial,
            bytes: {
                let (l64, l32, lb) = region_lens(n, d, k);
                PyArray1::zeros(py, l64 + l32 + lb, false).unbind()
            },
            flags: vec![false; 3 * n + 2 * n * k],
        })
    }

    /// Number of envs.
    #[getter]
    fn num_envs(&self) -> usize {
        self.n
    }

    /// `(observation space, action space)` descriptions of one env.
    fn spaces<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let env = self.env();
        describe_pair(
            py,
            env.single_observation_space(),
            env.single_action_space(),
        )
    }

    /// `{"id", "render_modes", "max_episode_steps", "step_cost_ns", "info_keys", "releases_gil"}`.
    fn metadata<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let detach = self.detach;
        let env = self.env();
        let d = metadata_dict(py, &env.metadata(), env.info_keys())?;
        d.set_item("releases_gil", detach)?;
        Ok(d)
    }

    /// The env config (defaults filled in) as JSON text.
    fn config_json(&mut self) -> String {
        self.env().env_config_json().to_string()
    }

    /// The output buffer (uint8), the byte lengths of its f64, f32 and bool regions, and
    /// `(N, D, K, info_keys)`; the Python side takes typed views of the regions once.
    fn raw_buffers<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let keys = PyList::new(py, self.env().info_keys())?;
        let (l64, l32, lb) = region_lens(self.n, self.d, self.k);
        let dims = (self.n, self.d, self.k, keys).into_pyobject(py)?;
        let lens = (l64, l32, lb).into_pyobject(py)?;
        PyTuple::new(
            py,
            [
                self.bytes.bind(py).clone().into_any(),
                lens.into_any(),
                dims.into_any(),
            ],
        )
    }

    /// Resets the envs of `mask` (all if `None`); `seeds[i]` seeds env i (`None`: keep its RNG).
    #[pyo3(signature = (seeds=None, mask=None, options_json=None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        seeds: Option<Vec<Option<u64>>>,
        mask: Option<Vec<bool>>,
        options_json: Option<&str>,
    ) -> PyResult<()> {
        let options = parse_json(options_json, "the reset options")?;
        let opts = (!options.is_null()).then_some(&options);
        let spec = match &seeds {
            Some(s) => SeedSpec::PerEnv(s),
            None => SeedSpec::Continue,
        };
        let mask = mask.as_deref();
        self.with_buffers(py, |env, out| env.reset_into(spec, mask, opts, out))?
            .map_err(env_err)
    }

    /// Steps every env with `actions` (`[N]` ints, `[N, k]` ints or `[N, *shape]` float32).
    fn step(&mut self, py: Python<'_>, actions: &Bound<'_, PyAny>) -> PyResult<()> {
        let held = HeldBatch::new(actions, &self.kind, self.n)?;
        let batch = held.as_batch()?;
        self.with_buffers(py, |env, out| env.step_into(batch, out))?
            .map_err(env_err)
    }

    /// A uint8 `(H, W, 3)` picture of env `index`.
    fn render<'py>(&mut self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyAny>> {
        let env = self.env();
        let img = py.detach(|| env.render_rgb(index)).map_err(env_err)?;
        image_array(py, img)
    }
}
