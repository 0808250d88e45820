//! Python actions (ints, numpy scalars and arrays, lists) to the Rust `ActionRef` /
//! `ActionBatch`, checking kind, dtype and shape. Contiguous arrays of the right dtype are
//! borrowed, not copied; anything else is converted once by numpy and then borrowed.
use numpy::prelude::*;
use numpy::{Element, PyArrayDyn, PyReadonlyArrayDyn, PyUntypedArray};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::invalid_action;
use crate::spaces::ActionKind;
use mogt_envs::api::ActionRef;
use mogt_envs::vec_env::ActionBatch;

/// Which numpy dtype kinds an action array may have.
#[derive(Clone, Copy)]
enum Want {
    /// float32 only (what `Box(dtype=float32)` contains); Python floats in lists are accepted.
    F32,
    /// Any integer dtype, cast to int64.
    Int,
}

/// A contiguous, borrowed numpy array of `T` with exactly the shape `shape`.
fn as_array<'py, T: Element>(
    obj: &Bound<'py, PyAny>,
    want: Want,
    shape: &[usize],
    what: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, T>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let target = match want {
        Want::F32 => "float32",
        Want::Int => "int64",
    };
    let arr: Bound<'py, PyAny> = match obj.cast::<PyUntypedArray>() {
        Ok(a) => {
            let kind = a.dtype().kind();
            let ok = match want {
                Want::F32 => a.dtype().is_equiv_to(&numpy::dtype::<f32>(py)),
                Want::Int => kind == b'i' || kind == b'u',
            };
            if !ok {
                return Err(invalid_action(format!(
                    "{what}: expected a {} array, got dtype {}",
                    match want {
                        Want::F32 => "float32",
                        Want::Int => "integer",
                    },
                    a.dtype()
                )));
            }
            if a.shape() != shape {
                return Err(invalid_action(format!(
                    "{what}: expected shape {shape:?}, got {:?}",
                    a.shape()
                )));
            }
            if a.is_c_contiguous() && a.dtype().is_equiv_to(&numpy::dtype::<T>(py)) {
                a.clone().into_any()
            } else {
                np.call_method1("ascontiguousarray", (a, target))?
            }
        }
        Err(_) => {
            // A list / tuple / scalar: let numpy convert it, then check what came out.
            let kw = PyDict::new(py);
            kw.set_item("dtype", target)?;
            let converted = np
                .call_method("asarray", (obj,), Some(&kw))
                .map_err(|e| invalid_action(format!("{what}: cannot convert to {target}: {e}")))?;
            if let Want::Int = want {
                // Reject floats that numpy would silently truncate.
                let orig = np.call_method1("asarray", (obj,))?;
                let kind = orig.cast::<PyUntypedArray>()?.dtype().kind();
                if kind != b'i' && kind != b'u' {
                    return Err(invalid_action(format!(
                        "{what}: expected integers, got {}",
                        obj.get_type().name()?
                    )));
                }
            }
            let a = converted.cast::<PyUntypedArray>()?;
            if a.shape() != shape {
                return Err(invalid_action(format!(
                    "{what}: expected shape {shape:?}, got {:?}",
                    a.shape()
                )));
            }
            converted
        }
    };
    let typed = arr
        .cast_into::<PyArrayDyn<T>>()
        .map_err(|e| invalid_action(format!("{what}: {e}")))?;
    typed
        .try_readonly()
        .map_err(|e| invalid_action(format!("{what}: cannot borrow the array: {e}")))
}

/// A Python action of one env, converted and borrowed for the duration of a call.
pub enum HeldAction<'py> {
    /// A discrete action.
    Discrete(i64),
    /// Integer components.
    Ints(PyReadonlyArrayDyn<'py, i64>),
    /// Float components.
    Floats(PyReadonlyArrayDyn<'py, f32>),
}

impl<'py> HeldAction<'py> {
    /// Converts `obj` for an action space of kind `kind`.
    pub fn new(obj: &Bound<'py, PyAny>, kind: &ActionKind) -> PyResult<Self> {
        match kind {
            ActionKind::Discrete => {
                if obj.is_instance_of::<pyo3::types::PyFloat>() {
                    return Err(invalid_action(format!(
                        "expected an integer action, got the float {obj}"
                    )));
                }
                obj.extract::<i64>().map(Self::Discrete).map_err(|_| {
                    invalid_action(format!(
                        "expected an integer action, got {} {obj}",
                        obj.get_type()
                            .name()
                            .map(|n| n.to_string())
                            .unwrap_or_default()
                    ))
                })
            }
            ActionKind::MultiDiscrete { width } => {
                as_array::<i64>(obj, Want::Int, &[*width], "action").map(Self::Ints)
            }
            ActionKind::Continuous { shape, .. } => {
                as_array::<f32>(obj, Want::F32, shape, "action").map(Self::Floats)
            }
        }
    }

    /// The action as the env API's type-erased reference.
    pub fn as_ref(&self) -> PyResult<ActionRef<'_>> {
        Ok(match self {
            Self::Discrete(a) => ActionRef::Discrete(*a),
            Self::Ints(a) => ActionRef::MultiDiscrete(a.as_slice().map_err(not_contiguous)?),
            Self::Floats(a) => ActionRef::Continuous(a.as_slice().map_err(not_contiguous)?),
        })
    }
}

/// A batch of Python actions (`[N]` ints, `[N, k]` ints or `[N, *shape]` floats), borrowed.
pub enum HeldBatch<'py> {
    /// Integers (discrete or multi-discrete).
    Ints(PyReadonlyArrayDyn<'py, i64>, usize, bool),
    /// Floats.
    Floats(PyReadonlyArrayDyn<'py, f32>, usize),
}

impl<'py> HeldBatch<'py> {
    /// Converts `obj` for `n` envs with action kind `kind`.
    pub fn new(obj: &Bound<'py, PyAny>, kind: &ActionKind, n: usize) -> PyResult<Self> {
        match kind {
            ActionKind::Discrete => {
                // Fast path: an int64 vector of the right length.
                if let Ok(a) = obj.cast::<PyArrayDyn<i64>>() {
                    if a.shape() == [n] && a.is_c_contiguous() {
                        let r = a
                            .try_readonly()
                            .map_err(|e| invalid_action(format!("actions: {e}")))?;
                        return Ok(Self::Ints(r, 1, true));
                    }
                }
                as_array::<i64>(obj, Want::Int, &[n], "actions").map(|a| Self::Ints(a, 1, true))
            }
            ActionKind::MultiDiscrete { width } => {
                as_array::<i64>(obj, Want::Int, &[n, *width], "actions")
                    .map(|a| Self::Ints(a, *width, false))
            }
            ActionKind::Continuous { width, shape } => {
                let mut full = Vec::with_capacity(shape.len() + 1);
                full.push(n);
                full.extend_from_slice(shape);
                as_array::<f32>(obj, Want::F32, &full, "actions").map(|a| Self::Floats(a, *width))
            }
        }
    }

    /// The batch as the vector API's type-erased batch.
    pub fn as_batch(&self) -> PyResult<ActionBatch<'_>> {
        Ok(match self {
            Self::Ints(a, _, true) => ActionBatch::Discrete(a.as_slice().map_err(not_contiguous)?),
            Self::Ints(a, width, false) => ActionBatch::MultiDiscrete {
                data: a.as_slice().map_err(not_contiguous)?,
                width: *width,
            },
            Self::Floats(a, width) => ActionBatch::Continuous {
                data: a.as_slice().map_err(not_contiguous)?,
                width: *width,
            },
        })
    }
}

fn not_contiguous(e: numpy::AsSliceError) -> PyErr {
    invalid_action(format!("actions: {e}"))
}
