//! The crate's error type: one `thiserror` enum for every fallible call in mogt-estimators.

use std::path::Path;

/// Every error mogt-estimators returns.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An input (a CLI flag, a config field, a dataset column) is out of range or inconsistent.
    #[error("invalid `{field}`: {reason}")]
    Invalid {
        /// The offending field or column.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// An option that this version cannot honour yet (it fails instead of doing something else).
    #[error("`{option}` is not yet supported: {reason}")]
    Unsupported {
        /// The option.
        option: String,
        /// Why, and what to use instead.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A file exists but its contents are malformed (bad header, wrong shape, bad JSON).
    #[error("{path}: {reason}")]
    Format {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// The sweep reader failed.
    #[error(transparent)]
    Sweep(#[from] mogt_agents::Error),
    /// The physics or env layer failed.
    #[error(transparent)]
    Env(#[from] mogt_envs::Error),
    /// burn failed to save or load a model.
    #[error("model file {path}: {reason}")]
    Model {
        /// The model file.
        path: String,
        /// burn's message.
        reason: String,
    },
    /// The run was interrupted (Ctrl-C); finished work is on disk.
    #[error("interrupted")]
    Interrupted,
}

/// Result alias of mogt-estimators.
pub type Result<T> = std::result::Result<T, Error>;

/// An [`Error::Invalid`] for `field`.
pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::Invalid {
        field: field.into(),
        reason: reason.into(),
    }
}

/// An [`Error::Format`] for `path`.
pub fn format_err(path: &Path, reason: impl Into<String>) -> Error {
    Error::Format {
        path: path.display().to_string(),
        reason: reason.into(),
    }
}

/// A closure turning an I/O error into an [`Error::Io`] naming `path`.
pub fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Reads and parses the JSON file `path`; a missing file is a [`Error::Format`] that says how to
/// make one (`missing`), so a wrong directory is not reported as a bare "No such file".
///
/// # Errors
/// A missing or unreadable file, malformed JSON.
pub(crate) fn read_json<T: serde::de::DeserializeOwned>(path: &Path, missing: &str) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => format_err(path, missing),
        _ => io(path)(e),
    })?;
    serde_json::from_str(&text).map_err(|e| format_err(path, e.to_string()))
}

/// A [`Error::Format`] for `path` unless the `format` it declares is `expected`: a file of
/// another version is refused rather than read wrongly. `what` names the format in the message.
///
/// # Errors
/// `found` is not `expected`.
pub(crate) fn check_format(path: &Path, what: &str, found: u32, expected: u32) -> Result<()> {
    if found == expected {
        Ok(())
    } else {
        Err(format_err(
            path,
            format!("{what} {found} is not {expected}"),
        ))
    }
}

/// Writes `bytes` to `path` through a temp file in the same directory and a rename.
///
/// # Errors
/// I/O errors naming the file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write as _;
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(io(dir))?;
    tmp.write_all(bytes).map_err(io(path))?;
    tmp.persist(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        source: e.error,
    })?;
    Ok(())
}
