//! Rust spaces as plain Python dicts (`{"kind": "box", "low": ..., ...}`); the Python package
//! turns them into Gymnasium spaces.
use mogt_envs::api::{EnvMetadata, Space};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

/// `(observation space, action space)` descriptions, as both env classes' `spaces()` return them.
pub fn describe_pair<'py>(
    py: Python<'py>,
    observation: &Space,
    action: &Space,
) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(py, [describe(py, observation)?, describe(py, action)?])
}

/// `{"id", "render_modes", "max_episode_steps", "step_cost_ns", "info_keys"}`: the metadata
/// both env classes return (the vector env adds its own keys).
pub fn metadata_dict<'py>(
    py: Python<'py>,
    m: &EnvMetadata,
    info_keys: &[&str],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("id", m.id)?;
    d.set_item("render_modes", PyList::new(py, m.render_modes)?)?;
    d.set_item("max_episode_steps", m.max_episode_steps)?;
    d.set_item("step_cost_ns", m.step_cost_ns)?;
    d.set_item("info_keys", PyList::new(py, info_keys)?)?;
    Ok(d)
}

/// The description of `space` (`kind` = `box` | `discrete` | `multi_discrete` | `dict`).
pub fn describe<'py>(py: Python<'py>, space: &Space) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match space {
        Space::Box(b) => {
            d.set_item("kind", "box")?;
            d.set_item("low", PyArray1::from_slice(py, b.low()))?;
            d.set_item("high", PyArray1::from_slice(py, b.high()))?;
            d.set_item("shape", b.shape().to_vec())?;
        }
        Space::Discrete(s) => {
            d.set_item("kind", "discrete")?;
            d.set_item("n", s.n())?;
            d.set_item("start", s.start())?;
        }
        Space::MultiDiscrete(s) => {
            d.set_item("kind", "multi_discrete")?;
            d.set_item("nvec", s.nvec().to_vec())?;
        }
        Space::Dict(s) => {
            d.set_item("kind", "dict")?;
            let entries = PyList::empty(py);
            for (name, sub) in s.entries() {
                entries.append((name.as_str(), describe(py, sub)?))?;
            }
            d.set_item("entries", entries)?;
        }
        _ => {
            return Err(crate::errors::MogtError::new_err(format!(
                "this version of the binding cannot convert the space {space:?}"
            )));
        }
    }
    Ok(d)
}

/// The kind of action a space takes, with what converting a Python action needs.
#[derive(Clone, Debug)]
pub enum ActionKind {
    /// One integer.
    Discrete,
    /// `width` integers.
    MultiDiscrete {
        /// Components.
        width: usize,
    },
    /// `width` f32 values in the given shape.
    Continuous {
        /// Elements.
        width: usize,
        /// The Box shape.
        shape: Vec<usize>,
    },
}

impl ActionKind {
    /// The action kind of `space`, or an error for spaces actions cannot live in (Dict).
    pub fn of(space: &Space) -> PyResult<Self> {
        match space {
            Space::Discrete(_) => Ok(Self::Discrete),
            Space::MultiDiscrete(m) => Ok(Self::MultiDiscrete {
                width: m.nvec().len(),
            }),
            Space::Box(b) => Ok(Self::Continuous {
                width: b.size(),
                shape: b.shape().to_vec(),
            }),
            other => Err(crate::errors::MogtError::new_err(format!(
                "action spaces of this kind are not supported by the binding: {other:?}"
            ))),
        }
    }
}
