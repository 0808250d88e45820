//! The sweep's configuration (saved as `sweep.json` beside the records) and shard selection.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, format_err, invalid, io};
use mogt_envs::grasp::{PreGraspGrid, SfrConfig};
use mogt_envs::world::{AimMode, SceneConfig};

/// The most pre-grasps a sweep's grid may have (the paper's has 9,000).
pub const MAX_PREGRASPS: u64 = 1_000_000;
/// The most trials one sweep (all shards together) may have: its work list is built in memory.
pub const MAX_SWEEP_TRIALS: u64 = 10_000_000;

/// Everything that determines a sweep's records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SweepConfig {
    /// The pre-grasp grid. Default: the paper's 9,000 pre-grasps.
    pub grid: PreGraspGrid,
    /// SFR trials per pre-grasp. Default 10.
    pub trials: u32,
    /// Root seed; trial seeds derive from it (`TrialSeeds::derive`). Default 0.
    pub seed: u64,
    /// The stochastic flexing routine.
    pub sfr: SfrConfig,
    /// The physics scene (`scene.pile.count` is the object count, default 30). Default:
    /// `SceneConfig::default()` with the ground-truth `footprint` aim, so the grid statistics
    /// stay comparable with earlier sweeps (docs/algorithm1.md).
    pub scene: SceneConfig,
    /// Whether per-step sensor traces are written to `traces*.bin`. Default true.
    pub traces: bool,
}

/// The sweep's default scene: the default world planning its approach on ground truth.
fn sweep_scene() -> SceneConfig {
    let mut s = SceneConfig::default();
    s.motion.aim = AimMode::Footprint;
    s
}

impl Default for SweepConfig {
    fn default() -> Self {
        Self {
            grid: PreGraspGrid::paper(),
            trials: 10,
            seed: 0,
            sfr: SfrConfig::default(),
            scene: sweep_scene(),
            traces: true,
        }
    }
}

impl SweepConfig {
    /// Checks the fields this crate owns (the grid, trials, SFR).
    ///
    /// # Errors
    /// The first invalid field.
    pub fn validate(&self) -> Result<()> {
        // Sized before the grid is built: the grid and the work list scale with these counts.
        let mut pregrasps = 1u64;
        for (field, range) in [
            ("grid.spread", &self.grid.spread),
            ("grid.f12", &self.grid.f12),
            ("grid.f3", &self.grid.f3),
        ] {
            pregrasps = pregrasps.saturating_mul(range.values(field)?.len() as u64);
        }
        if pregrasps > MAX_PREGRASPS {
            return Err(invalid(
                "grid",
                format!("{pregrasps} pre-grasps; at most {MAX_PREGRASPS}"),
            ));
        }
        self.grid.build()?;
        self.sfr.validate()?;
        self.scene
            .validate()
            .map_err(|e| invalid("scene", e.to_string()))?;
        if self.trials == 0 || self.trials > 1_000_000 {
            return Err(invalid("trials", "must be in 1..=1000000"));
        }
        let total = pregrasps * u64::from(self.trials);
        if total > MAX_SWEEP_TRIALS {
            return Err(invalid(
                "trials",
                format!(
                    "{pregrasps} pre-grasps x {} trials = {total} trials; a sweep has at most \
                     {MAX_SWEEP_TRIALS} (shard it, or use fewer trials)",
                    self.trials
                ),
            ));
        }
        Ok(())
    }
}

/// Shard `index` of `count`: the trials whose global index `g = pregrasp_id * trials + trial`
/// satisfies `g % count == index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: u32,
    /// Number of shards (>= 1).
    pub count: u32,
}

impl Shard {
    /// The whole sweep (shard 0 of 1).
    pub const WHOLE: Self = Self { index: 0, count: 1 };

    /// Parses `I/N` (e.g. `0/3`).
    ///
    /// # Errors
    /// Malformed text, `N == 0` or `I >= N`.
    pub fn parse(s: &str) -> Result<Self> {
        let bad = || invalid("shard", format!("expected I/N with 0 <= I < N, got {s:?}"));
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u32 = i.trim().parse().map_err(|_| bad())?;
        let count: u32 = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    /// Whether the sweep is unsharded.
    #[must_use]
    pub fn is_whole(&self) -> bool {
        self.count == 1
    }

    /// File-name suffix: empty for the whole sweep, `.shard-I-of-N` otherwise.
    #[must_use]
    pub fn suffix(&self) -> String {
        if self.is_whole() {
            String::new()
        } else {
            format!(".shard-{}-of-{}", self.index, self.count)
        }
    }

    /// Whether global trial index `g` belongs to this shard.
    #[must_use]
    pub fn owns(&self, g: u64) -> bool {
        g % u64::from(self.count) == u64::from(self.index)
    }
}

/// The `sweep*.json` file: the config, the shard and the record format version.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepManifest {
    /// Record format version (1).
    pub format: u32,
    /// The shard these records are (`{index: 0, count: 1}` for a whole or merged sweep).
    pub shard: Shard,
    /// The configuration.
    pub config: SweepConfig,
}

/// Record format version written by this code.
pub const FORMAT_VERSION: u32 = 1;

/// Paths of one shard's files in `dir`.
#[derive(Debug, Clone)]
pub struct SweepFiles {
    /// `sweep{suffix}.json`.
    pub manifest: std::path::PathBuf,
    /// `trials{suffix}.csv`.
    pub trials: std::path::PathBuf,
    /// `traces{suffix}.bin`.
    pub traces: std::path::PathBuf,
    /// `traces{suffix}.crc`: a checksum per trace block (`integrity`).
    pub sums: std::path::PathBuf,
}

impl SweepFiles {
    /// The files of `shard` in `dir`.
    #[must_use]
    pub fn new(dir: &Path, shard: Shard) -> Self {
        let s = shard.suffix();
        Self {
            manifest: dir.join(format!("sweep{s}.json")),
            trials: dir.join(format!("trials{s}.csv")),
            traces: dir.join(format!("traces{s}.bin")),
            sums: dir.join(format!("traces{s}.crc")),
        }
    }
}

impl SweepManifest {
    /// Reads a manifest.
    ///
    /// # Errors
    /// I/O or JSON errors naming the file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(io(path))?;
        let m: Self = serde_json::from_str(&text).map_err(|e| format_err(path, e.to_string()))?;
        if m.format != FORMAT_VERSION {
            return Err(format_err(
                path,
                format!("record format {} is not {FORMAT_VERSION}", m.format),
            ));
        }
        Ok(m)
    }

    /// Writes the manifest atomically.
    ///
    /// # Errors
    /// I/O errors.
    pub fn save(&self, path: &Path) -> Result<()> {
        let text =
            serde_json::to_string_pretty(self).map_err(|e| format_err(path, e.to_string()))?;
        Ok(mogt_mdp::io::write_atomic(path, (text + "\n").as_bytes())?)
    }

    /// Fails with [`Error::ConfigMismatch`] unless `other` has the same config and shard.
    ///
    /// # Errors
    /// The mismatch.
    pub fn ensure_same(&self, other: &Self, path: &Path) -> Result<()> {
        let mismatch = |reason: &str| Error::ConfigMismatch {
            path: path.display().to_string(),
            reason: reason.into(),
        };
        if self.shard != other.shard {
            return Err(mismatch("shard"));
        }
        let a = serde_json::to_value(&self.config).map_err(|e| format_err(path, e.to_string()))?;
        let b = serde_json::to_value(&other.config).map_err(|e| format_err(path, e.to_string()))?;
        if let (Some(a), Some(b)) = (a.as_object(), b.as_object()) {
            for (k, v) in a {
                if b.get(k) != Some(v) {
                    return Err(mismatch(k));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_parse_and_ownership() {
        let s = Shard::parse("1/3").unwrap();
        assert_eq!(s, Shard { index: 1, count: 3 });
        assert!(s.owns(4) && !s.owns(5));
        assert_eq!(s.suffix(), ".shard-1-of-3");
        assert_eq!(Shard::WHOLE.suffix(), "");
        for bad in ["3/3", "1", "a/2", "0/0", "-1/2"] {
            assert!(
                Shard::parse(bad).unwrap_err().to_string().contains("shard"),
                "{bad}"
            );
        }
    }

    #[test]
    fn config_round_trips_and_rejects_unknown_fields() {
        let c = SweepConfig {
            trials: 3,
            ..SweepConfig::default()
        };
        let s = serde_json::to_string(&c).unwrap();
        assert_eq!(serde_json::from_str::<SweepConfig>(&s).unwrap(), c);
        assert!(serde_json::from_str::<SweepConfig>(r#"{"trails": 3}"#).is_err());
        assert!(
            SweepConfig { trials: 0, ..c }
                .validate()
                .unwrap_err()
                .to_string()
                .contains("trials")
        );
    }
}
