//! The exception classes of mogt, each also a subclass of the builtin (or Gymnasium) exception
//! its error means, e.g. `InvalidAction(MogtError, ValueError)` (docs/python.md, "Exceptions").
//!
//! pyo3's `create_exception!` takes one base class, so the classes are made at import by
//! calling Python's `type(name, bases, namespace)` and kept in a `PyOnceLock`. Each class has
//! the `new_err(msg)` constructor `create_exception!` types have, so call sites read the same.
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

/// Where a class's extra base comes from.
#[derive(Clone, Copy)]
enum Extra {
    /// Only the mogt parent.
    None,
    /// A builtin exception (`builtins.<name>`).
    Builtin(&'static str),
    /// An exception of `gymnasium.error`.
    Gymnasium(&'static str),
}

/// One class: name, parent (index into `CLASSES`, `None`: `Exception`), extra base, doc.
struct Spec {
    name: &'static str,
    parent: Option<usize>,
    extra: Extra,
    doc: &'static str,
}

const CLASSES: &[Spec] = &[
    Spec {
        name: "MogtError",
        parent: None,
        extra: Extra::None,
        doc: "Base class of every error raised by mogt; the message is the Rust error's.",
    },
    Spec {
        name: "InvalidAction",
        parent: Some(0),
        extra: Extra::Builtin("ValueError"),
        doc: "The action is outside the action space (range, NaN, length, dtype or shape); the env is unchanged.",
    },
    Spec {
        name: "NeedsReset",
        parent: Some(0),
        extra: Extra::Gymnasium("ResetNeeded"),
        doc: "step() was called on an episode that has terminated or been truncated, or before reset().",
    },
    Spec {
        name: "InvalidModel",
        parent: Some(0),
        extra: Extra::Builtin("ValueError"),
        doc: "The MDP model (dict / JSON) is malformed or inconsistent.",
    },
    Spec {
        name: "InvalidConfig",
        parent: Some(0),
        extra: Extra::Builtin("ValueError"),
        doc: "An environment or solver configuration (or reset option, seed) is malformed or out of range.",
    },
    Spec {
        name: "UnknownEnv",
        parent: Some(0),
        extra: Extra::Builtin("LookupError"),
        doc: "No environment is registered under this id.",
    },
    Spec {
        name: "SolverError",
        parent: Some(0),
        extra: Extra::Builtin("RuntimeError"),
        doc: "A solver failed (for example it did not converge within its iteration limit).",
    },
    Spec {
        name: "UnsupportedRenderMode",
        parent: Some(4),
        // TypeError as well: an env without a `render_mode` argument raises TypeError, and
        // callers that retry without it (SB3's make_vec_env) catch exactly that.
        extra: Extra::Builtin("TypeError"),
        doc: "The env has no renderer for this render_mode (an InvalidConfig and a TypeError).",
    },
    Spec {
        name: "MissingFile",
        parent: Some(0),
        extra: Extra::Builtin("FileNotFoundError"),
        doc: "A file named in a config (model_path, grasps_path, a sweep directory...) does not exist.",
    },
    Spec {
        name: "FileError",
        parent: Some(0),
        extra: Extra::Builtin("OSError"),
        doc: "Reading or writing a file failed for another reason than its absence.",
    },
];

static TYPES: PyOnceLock<Vec<Py<PyType>>> = PyOnceLock::new();

fn build(py: Python<'_>) -> PyResult<Vec<Py<PyType>>> {
    let builtins = py.import("builtins")?;
    let type_fn = builtins.getattr("type")?;
    let mut out: Vec<Py<PyType>> = Vec::with_capacity(CLASSES.len());
    for spec in CLASSES {
        let mut bases: Vec<Bound<'_, PyAny>> = Vec::new();
        match spec.parent {
            Some(i) => bases.push(out[i].bind(py).clone().into_any()),
            None => bases.push(builtins.getattr("Exception")?),
        }
        match spec.extra {
            Extra::None => {}
            Extra::Builtin(name) => bases.push(builtins.getattr(name)?),
            Extra::Gymnasium(name) => bases.push(py.import("gymnasium.error")?.getattr(name)?),
        }
        let ns = PyDict::new(py);
        ns.set_item("__module__", "mogt")?;
        ns.set_item("__doc__", spec.doc)?;
        let cls = type_fn.call1((spec.name, PyTuple::new(py, bases)?, ns))?;
        out.push(cls.cast_into::<PyType>()?.unbind());
    }
    Ok(out)
}

fn class(py: Python<'_>, index: usize) -> PyResult<Bound<'_, PyType>> {
    let types = TYPES.get_or_try_init(py, || build(py))?;
    Ok(types[index].bind(py).clone())
}

/// A `PyErr` of class `index` with constructor arguments `args`; if the class cannot be made
/// (gymnasium missing), the error saying so.
fn raise_with(
    index: usize,
    args: impl for<'py> IntoPyObject<'py> + Send + Sync + 'static,
) -> PyErr {
    Python::attach(|py| match class(py, index) {
        Ok(cls) => PyErr::from_type(cls, args),
        Err(e) => e,
    })
}

macro_rules! exception {
    ($name:ident, $index:expr) => {
        #[doc = concat!("The `mogt.", stringify!($name), "` exception class.")]
        pub struct $name;
        // Not every class is raised with a bare message (MissingFile has `for_path`).
        #[allow(dead_code)]
        impl $name {
            /// A new error of this class with message `msg`.
            pub fn new_err(msg: impl Into<String>) -> PyErr {
                raise_with($index, (msg.into(),))
            }
        }
    };
}

exception!(MogtError, 0);
exception!(InvalidAction, 1);
exception!(NeedsReset, 2);
exception!(InvalidModel, 3);
exception!(InvalidConfig, 4);
exception!(UnknownEnv, 5);
exception!(SolverError, 6);
exception!(UnsupportedRenderMode, 7);
exception!(MissingFile, 8);
exception!(FileError, 9);

impl MissingFile {
    /// `FileNotFoundError(ENOENT, msg, path)`: `errno`, `strerror` and `filename` are set as
    /// Python's own would be.
    pub fn for_path(msg: impl Into<String>, path: impl Into<String>) -> PyErr {
        // ENOENT is 2 on every platform CPython supports.
        raise_with(8, (2_i32, msg.into(), path.into()))
    }
}

/// Adds every class to the native module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    for (i, spec) in CLASSES.iter().enumerate() {
        m.add(spec.name, class(py, i)?)?;
    }
    Ok(())
}
