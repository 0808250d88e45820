//! `_mogt.Env`: one type-erased Rust env (`DynEnv`) for the Python `MogtEnv` wrapper.
use std::sync::Mutex;

use mogt_envs::api::{DynEnv, Info, RgbImage};
use mogt_envs::registry;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::actions::HeldAction;
use crate::errors::{env_err, invalid_config};
use crate::spaces::{ActionKind, describe_pair, metadata_dict};

/// Parses optional JSON text (config or options) coming from Python.
pub fn parse_json(text: Option<&str>, what: &str) -> PyResult<serde_json::Value> {
    match text {
        None => Ok(serde_json::Value::Null),
        Some(t) => serde_json::from_str(t)
            .map_err(|e| invalid_config(format!("{what} is not valid JSON: {e}"))),
    }
}

/// Envs whose steps cost less than this keep the GIL: releasing and re-taking it costs more.
pub const DETACH_THRESHOLD_NS: u64 = 2_000;

/// The info of one step as a dict of the keys that are set.
pub fn info_dict<'py>(py: Python<'py>, info: &Info) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in info.iter() {
        d.set_item(k, v)?;
    }
    Ok(d)
}

/// An RGB image as a uint8 `(H, W, 3)` array.
pub fn image_array(py: Python<'_>, img: RgbImage) -> PyResult<Bound<'_, PyAny>> {
    let (h, w) = (img.height, img.width);
    let flat = PyArray1::from_vec(py, img.data);
    Ok(flat.reshape([h, w, 3])?.into_any())
}

/// One Rust environment.
#[pyclass(module = "mogt._mogt", name = "Env")]
pub struct PyEnv {
    // Mutex only makes the class `Sync` for pyo3; `&mut self` methods use `get_mut` (no lock).
    inner: Mutex<Box<dyn DynEnv>>,
    id: String,
    kind: ActionKind,
    obs: Vec<f32>,
    detach: bool,
}

impl PyEnv {
    fn env(&mut self) -> &mut Box<dyn DynEnv> {
        crate::unpoisoned(&mut self.inner)
    }
}

#[pymethods]
impl PyEnv {
    /// Builds the env registered as `env_id` from a JSON config (`None`: defaults).
    #[new]
    #[pyo3(signature = (env_id, config_json=None))]
    fn new(env_id: &str, config_json: Option<&str>) -> PyResult<Self> {
        let cfg = parse_json(config_json, "the env config")?;
        let env = registry::make(env_id, &cfg).map_err(env_err)?;
        let kind = ActionKind::of(env.dyn_action_space())?;
        let obs = vec![0.0; env.obs_dim()];
        let detach = env.dyn_metadata().step_cost_ns >= DETACH_THRESHOLD_NS;
        Ok(Self {
            inner: Mutex::new(env),
            id: env_id.to_string(),
            kind,
            obs,
            detach,
        })
    }

    /// The registered id.
    #[getter]
    fn id(&self) -> &str {
        &self.id
    }

    /// `(observation space, action space)` descriptions.
    fn spaces<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let env = self.env();
        describe_pair(py, env.dyn_observation_space(), env.dyn_action_space())
    }

    /// `{"id", "render_modes", "max_episode_steps", "step_cost_ns", "info_keys"}`.
    fn metadata<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let env = self.env();
        metadata_dict(py, &env.dyn_metadata(), env.dyn_info_keys())
    }

    /// The full config (defaults filled in) as JSON text.
    fn config_json(&mut self) -> String {
        self.env().dyn_config_json().to_string()
    }

    /// Whether `step` would raise `NeedsReset`.
    #[getter]
    fn needs_reset(&mut self) -> bool {
        self.env().dyn_needs_reset()
    }

    /// Starts an episode: `(obs, info)`; `seed` reseeds the Rust RNG, `None` continues it.
    #[pyo3(signature = (seed=None, options_json=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        options_json: Option<&str>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let options = parse_json(options_json, "the reset options")?;
        let opts = (!options.is_null()).then_some(&options);
        let mut obs = std::mem::take(&mut self.obs);
        let detach = self.detach;
        let env = self.env();
        let r = if detach {
            py.detach(|| env.reset_into(seed, opts, &mut obs))
        } else {
            env.reset_into(seed, opts, &mut obs)
        };
        let arr = PyArray1::from_slice(py, &obs);
        self.obs = obs;
        let info = r.map_err(env_err)?;
        PyTuple::new(py, [arr.into_any(), info_dict(py, &info)?.into_any()])
    }

    /// One step: `(obs, reward, terminated, truncated, info)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let held = HeldAction::new(action, &self.kind)?;
        let a = held.as_ref()?;
        let mut obs = std::mem::take(&mut self.obs);
        let detach = self.detach;
        let env = self.env();
        let r = if detach {
            py.detach(|| env.step_into(a, &mut obs))
        } else {
            env.step_into(a, &mut obs)
        };
        let arr = PyArray1::from_slice(py, &obs);
        self.obs = obs;
        let s = r.map_err(env_err)?;
        (
            arr,
            s.reward,
            s.terminated,
            s.truncated,
            info_dict(py, &s.info)?,
        )
            .into_pyobject(py)
    }

    /// A uint8 `(H, W, 3)` picture of the current state.
    fn render<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let env = self.env();
        let img = py.detach(|| env.dyn_render_rgb()).map_err(env_err)?;
        image_array(py, img)
    }
}

/// Every registered env id, in the registry's order.
#[pyfunction]
pub fn env_ids() -> Vec<&'static str> {
    registry::registered_ids().collect()
}

/// The default config of `env_id` as JSON text.
#[pyfunction]
pub fn default_config_json(env_id: &str) -> PyResult<String> {
    let spec = registry::spec(env_id).map_err(env_err)?;
    Ok((spec.default_config)().to_string())
}

/// A small, fast config of `env_id` for checks and tests, as JSON text.
#[pyfunction]
pub fn test_config_json(env_id: &str) -> PyResult<String> {
    let spec = registry::spec(env_id).map_err(env_err)?;
    Ok((spec.test_config)().to_string())
}

/// Adds the env class and the registry's functions to the native module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEnv>()?;
    m.add_function(wrap_pyfunction!(env_ids, m)?)?;
    m.add_function(wrap_pyfunction!(default_config_json, m)?)?;
    m.add_function(wrap_pyfunction!(test_config_json, m)?)?;
    Ok(())
}
