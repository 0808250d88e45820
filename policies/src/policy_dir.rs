//! A POLICY_DIR: `policy.json` (what was trained, on which env and config, the
//! hyper-parameters, the training curve, the resumption state) beside the learned parameters
//! (`q_table.json`, or burn's burnpack `.bpk` files). Every file is written atomically through
//! `mogt_mdp::io`, weights first and `policy.json` last, so a directory whose `policy.json`
//! reads is a consistent checkpoint.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{PolicyError, Result, invalid};
use crate::rollout::Curve;

/// The `format` of `policy.json`.
pub const FORMAT: &str = "mogt-policy/1";
/// The file name of the policy document in a POLICY_DIR.
pub const POLICY_FILE: &str = "policy.json";
/// Largest file a POLICY_DIR reader accepts (bytes).
pub const MAX_FILE_BYTES: u64 = 256 << 20;

/// The learning algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Algo {
    /// Tabular Q-learning.
    Q,
    /// Double DQN.
    Dqn,
    /// PPO (clipped objective, GAE).
    Ppo,
}

mogt_mdp::spelled_enum!(Algo, PolicyError, invalid, "algo", {
    Q => "q",
    Dqn => "dqn",
    Ppo => "ppo",
});

/// `policy.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyFile {
    /// [`FORMAT`].
    pub format: String,
    /// The algorithm.
    pub algo: Algo,
    /// The env id.
    pub env: String,
    /// The env config (`registry::make`'s JSON).
    pub env_config: serde_json::Value,
    /// Root seed.
    pub seed: u64,
    /// Envs stepped together.
    pub envs: usize,
    /// Env steps asked for.
    pub steps: u64,
    /// Env steps done (all envs).
    pub steps_done: u64,
    /// Whether training reached `steps`.
    pub complete: bool,
    /// Discount the learner used.
    pub gamma: f64,
    /// The algorithm's hyper-parameters.
    pub hyper: serde_json::Value,
    /// The algorithm's learned state that is not in a parameter file (normalisers, counters).
    pub state: serde_json::Value,
    /// The training curve.
    pub curve: Curve,
    /// Wall seconds spent training (all sessions).
    pub train_seconds: f64,
    /// Env steps per second including learning (the last training session).
    pub steps_per_second: f64,
}

/// The paths of a POLICY_DIR.
#[derive(Debug, Clone)]
pub struct PolicyDir {
    root: PathBuf,
}

impl PolicyDir {
    /// The directory at `root` (not read yet).
    #[must_use]
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Self { root: root.into() }
    }

    /// The directory.
    #[must_use]
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// A file inside it.
    #[must_use]
    pub fn file(&self, name: &str) -> PathBuf {
        self.root.join(name)
    }

    /// Whether it holds a `policy.json`.
    #[must_use]
    pub fn exists(&self) -> bool {
        self.file(POLICY_FILE).is_file()
    }

    /// Whether `path` looks like a POLICY_DIR (a directory with a `policy.json`).
    #[must_use]
    pub fn is_policy_dir(path: &Path) -> bool {
        path.is_dir() && path.join(POLICY_FILE).is_file()
    }

    /// Reads `policy.json`.
    ///
    /// # Errors
    /// A missing or malformed file (the error names the field).
    pub fn read(&self) -> Result<PolicyFile> {
        let path = self.file(POLICY_FILE);
        let file: PolicyFile = self.read_json(POLICY_FILE)?;
        if file.format != FORMAT {
            return Err(PolicyError::Format {
                path: path.display().to_string(),
                reason: format!("format `{}`, expected `{FORMAT}`", file.format),
            });
        }
        Ok(file)
    }

    /// Writes `policy.json` (last, after the parameter files).
    ///
    /// # Errors
    /// I/O errors.
    pub fn write(&self, file: &PolicyFile) -> Result<()> {
        self.write_json(POLICY_FILE, file)
    }

    /// Writes `value` as pretty JSON to `name`.
    ///
    /// # Errors
    /// I/O errors.
    pub fn write_json<T: Serialize>(&self, name: &str, value: &T) -> Result<()> {
        let text = serde_json::to_string_pretty(value)
            .map_err(|e| invalid(name, format!("cannot serialise: {e}")))?;
        self.write_bytes(name, text.as_bytes())
    }

    /// Writes raw bytes to `name`.
    ///
    /// # Errors
    /// I/O errors.
    pub fn write_bytes(&self, name: &str, bytes: &[u8]) -> Result<()> {
        Ok(mogt_mdp::io::write_atomic(&self.file(name), bytes)?)
    }

    /// Reads a JSON file of the directory.
    ///
    /// # Errors
    /// A missing or malformed file.
    pub fn read_json<T: for<'de> Deserialize<'de>>(&self, name: &str) -> Result<T> {
        let path = self.file(name);
        let text = mogt_mdp::io::read_input(&path, name, MAX_FILE_BYTES)?;
        mogt_mdp::json::from_json(&text, name).map_err(|e| PolicyError::Format {
            path: path.display().to_string(),
            reason: e.to_string(),
        })
    }

    /// Reads a binary file of the directory.
    ///
    /// # Errors
    /// A missing file.
    pub fn read_bytes(&self, name: &str) -> Result<Vec<u8>> {
        let path = self.file(name);
        std::fs::read(&path).map_err(|e| {
            PolicyError::Mdp(mogt_mdp::MdpError::Io {
                path: path.display().to_string(),
                message: e.to_string(),
            })
        })
    }
}

/// Parses an algorithm's section of JSON (`null` = defaults) with field paths in errors.
///
/// # Errors
/// Unknown fields or wrong types, naming the field under `what`.
pub fn parse_section<T: for<'de> Deserialize<'de> + Default>(
    what: &str,
    v: &serde_json::Value,
) -> Result<T> {
    if v.is_null() {
        return Ok(T::default());
    }
    parse_value(what, v)
}

/// Parses a section of JSON that must be present, with field paths under `what` in errors.
///
/// # Errors
/// Unknown fields or wrong types, naming the field.
pub fn parse_value<T: for<'de> Deserialize<'de>>(what: &str, v: &serde_json::Value) -> Result<T> {
    serde_path_to_error::deserialize(v)
        .map_err(|e| invalid(format!("{what}.{}", e.path()), e.inner().to_string()))
}

/// A section as JSON.
#[must_use]
pub fn to_value<T: Serialize>(x: &T) -> serde_json::Value {
    serde_json::to_value(x).unwrap_or(serde_json::Value::Null)
}
