//! Stage caching of `mogt reproduce`: each stage owns `DIR/<stage>/`, keyed by a hash of its
//! configuration and of its inputs' keys. `stage.json` (key, config, inputs) is written last,
//! atomically, so its presence with the current key means the stage's outputs are complete.
//! `pending.json` records the key a stage started with: an interrupted stage with the same key
//! keeps its partial outputs (the sweep and the training resume from them); a different key
//! clears the directory first.

use crate::error::{Error, Result};
use crate::report::write_atomic;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What `stage.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageRecord {
    /// The stage's name (its directory).
    pub stage: String,
    /// Hash of `config` and `inputs` (16 hex digits, FNV-1a 64 of canonical JSON).
    pub key: String,
    /// The stage's own configuration.
    pub config: serde_json::Value,
    /// The keys of the stages whose outputs it reads, by stage name.
    pub inputs: Vec<(String, String)>,
    /// Wall time the stage took when computed, s.
    pub seconds: f64,
}

/// Whether a stage ran or was taken from the cache.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StageStatus {
    /// Its outputs were computed by this run.
    Computed,
    /// Its outputs were complete with the same key and were reused.
    Cached,
}

/// A stage about to run: its directory and key.
#[derive(Debug, Clone)]
pub struct Stage {
    /// Stage name.
    pub name: String,
    /// `DIR/<name>`.
    pub dir: PathBuf,
    /// The key.
    pub key: String,
    config: serde_json::Value,
    inputs: Vec<(String, String)>,
}

/// FNV-1a 64 of `bytes`: a stable hash (the same on every platform and release), which
/// `std`'s hashers do not promise.
#[must_use]
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

impl Stage {
    /// The stage `name` under `root` with its configuration and its inputs' keys.
    ///
    /// # Errors
    /// A configuration that does not encode to JSON.
    pub fn new<C: Serialize>(
        root: &Path,
        name: &str,
        config: &C,
        inputs: &[&Stage],
    ) -> Result<Self> {
        let config = serde_json::to_value(config).map_err(|source| Error::Encode {
            what: format!("{name} stage config"),
            source,
        })?;
        let inputs: Vec<(String, String)> = inputs
            .iter()
            .map(|s| (s.name.clone(), s.key.clone()))
            .collect();
        // serde_json's map is ordered by key, so this text is canonical.
        let canon = serde_json::json!({"config": config, "inputs": inputs}).to_string();
        Ok(Self {
            name: name.into(),
            dir: root.join(name),
            key: format!("{:016x}", fnv1a(canon.as_bytes())),
            config,
            inputs,
        })
    }

    /// The record of a complete stage with this key, if there is one.
    #[must_use]
    pub fn done(&self) -> Option<StageRecord> {
        let text = std::fs::read_to_string(self.dir.join("stage.json")).ok()?;
        let rec: StageRecord = serde_json::from_str(&text).ok()?;
        (rec.key == self.key).then_some(rec)
    }

    /// Whether the stage was begun with this key and is not finished yet.
    #[must_use]
    pub fn is_pending(&self) -> bool {
        std::fs::read_to_string(self.dir.join("pending.json"))
            .is_ok_and(|t| t.trim() == self.key_json())
    }

    /// Prepares the directory for computing: clears it unless it holds a partial run with the
    /// same key, then records the key as pending.
    ///
    /// # Errors
    /// I/O errors.
    pub fn begin(&self) -> Result<()> {
        if !self.is_pending() && self.dir.exists() {
            std::fs::remove_dir_all(&self.dir).map_err(Error::io(&self.dir))?;
        }
        std::fs::create_dir_all(&self.dir).map_err(Error::io(&self.dir))?;
        let _ = std::fs::remove_file(self.dir.join("stage.json"));
        write_atomic(&self.dir.join("pending.json"), self.key_json().as_bytes())
    }

    /// Marks the stage done (its outputs are written): `stage.json`, atomically.
    ///
    /// # Errors
    /// I/O errors.
    pub fn finish(&self, seconds: f64) -> Result<StageRecord> {
        let rec = StageRecord {
            stage: self.name.clone(),
            key: self.key.clone(),
            config: self.config.clone(),
            inputs: self.inputs.clone(),
            seconds,
        };
        let text = serde_json::to_string_pretty(&rec).map_err(|source| Error::Encode {
            what: "stage.json".into(),
            source,
        })?;
        write_atomic(&self.dir.join("stage.json"), text.as_bytes())?;
        let _ = std::fs::remove_file(self.dir.join("pending.json"));
        Ok(rec)
    }

    fn key_json(&self) -> String {
        serde_json::json!({ "key": self.key }).to_string()
    }
}

/// Writes `value` as pretty JSON to `path` atomically.
///
/// # Errors
/// Encoding or I/O errors.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|source| Error::Encode {
        what: path.display().to_string(),
        source,
    })?;
    write_atomic(path, text.as_bytes())
}

/// Reads a JSON document a stage wrote.
///
/// # Errors
/// A missing or malformed file.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(Error::io(path))?;
    serde_json::from_str(&text).map_err(|e| Error::Invalid {
        field: path.display().to_string(),
        reason: e.to_string(),
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn keys_follow_config_and_inputs_and_done_needs_the_same_key() {
        let dir = tempfile::tempdir().unwrap();
        let a = Stage::new(dir.path(), "a", &serde_json::json!({"x": 1}), &[]).unwrap();
        let a2 = Stage::new(dir.path(), "a", &serde_json::json!({"x": 2}), &[]).unwrap();
        assert_ne!(a.key, a2.key);
        let b = Stage::new(dir.path(), "b", &1, &[&a]).unwrap();
        let b2 = Stage::new(dir.path(), "b", &1, &[&a2]).unwrap();
        assert_ne!(b.key, b2.key, "an input's key changes the stage's key");
        assert!(a.done().is_none());
        a.begin().unwrap();
        std::fs::write(a.dir.join("out.txt"), "partial").unwrap();
        // An interrupted stage with the same key keeps its partial outputs ...
        a.begin().unwrap();
        assert!(a.dir.join("out.txt").exists());
        assert!(a.done().is_none(), "not done before finish");
        a.finish(1.0).unwrap();
        assert_eq!(a.done().unwrap().key, a.key);
        assert!(a2.done().is_none());
        // ... a different key clears them.
        a2.begin().unwrap();
        assert!(!a2.dir.join("out.txt").exists());
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
    }
}

/// Serde for an `f64` that may be infinite (the expected lifts of a policy that can fail to
/// reach the target): JSON has no infinity, so it is written as `null` and read back as +inf.
pub mod inf_as_null {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// Writes a finite value as a number, any other as `null`.
    ///
    /// # Errors
    /// The serializer's.
    #[allow(clippy::trivially_copy_pass_by_ref)] // serde's `with` signature
    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        x.is_finite().then_some(*x).serialize(s)
    }

    /// Reads a number, or `null` as +inf.
    ///
    /// # Errors
    /// The value is neither a number nor `null`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }
}
