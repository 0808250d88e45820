//! The `grasps.json` schema: the selected grasp types (CPPG for 1, 2, 3 objects, BEPG, MCPG),
//! each a pre-grasp, an end-grasp (the synergy's target) and its measured outcome distribution.
//!
//! Angles in the file are degrees (it is read by people); [`GraspType::pre_grasp`] and
//! [`GraspType::end_grasp`] convert to radians. `mogt select` writes the file; environments load
//! it with [`GraspTypes::load`] or fall back to [`GraspTypes::default`] (documented there).

use crate::world::{HandConfig, NUM_JOINTS};
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{PreGrasp, Result, Synergy, SynergyConfig, invalid};
use crate::error::Error;
use crate::world::HandSpec;

/// Version of the schema written by this code.
pub const SCHEMA_VERSION: u32 = 1;

/// What a grasp type was selected for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum GraspRole {
    /// Clustered-probability-based pre-grasp for exactly `target` objects (paper III-B-1).
    Cppg {
        /// The object count it maximises the probability of.
        target: u32,
    },
    /// Best-expectation pre-grasp: the highest mean count (paper III-B-2).
    Bepg,
    /// Maximum-capability pre-grasp: the largest in-grasp volume (paper III-B-3).
    Mcpg,
}

/// A measured outcome distribution: how many objects were held after the lift.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct GraspOutcome {
    /// Number of trials measured (0 for an unmeasured default).
    pub trials: u32,
    /// `counts[i]` = trials that held `i` objects.
    pub counts: Vec<u32>,
    /// `probs[i]` = `counts[i] / trials` (the PPG of the paper's eq. 2).
    pub probs: Vec<f64>,
    /// Mean count held (the AGP of eq. 4).
    pub mean: f64,
}

impl GraspOutcome {
    /// The distribution of `counts` (index = objects held).
    #[must_use]
    pub fn from_counts(counts: Vec<u32>) -> Self {
        let trials: u32 = counts.iter().sum();
        let t = f64::from(trials.max(1));
        let probs: Vec<f64> = counts.iter().map(|&c| f64::from(c) / t).collect();
        let mean = probs.iter().enumerate().map(|(i, p)| i as f64 * p).sum();
        Self {
            trials,
            counts,
            probs,
            mean,
        }
    }
}

/// A pre-grasp in degrees, as written in `grasps.json`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PreGraspDeg {
    /// Spread, degrees.
    pub spread_deg: f64,
    /// F1 = F2 base angle, degrees.
    pub f12_deg: f64,
    /// F3 base angle, degrees.
    pub f3_deg: f64,
}

/// One selected grasp type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspType {
    /// Unique name: `cppg1`, `cppg2`, `cppg3`, `bepg`, `mcpg` from `mogt select`.
    pub name: String,
    /// What it was selected for.
    pub role: GraspRole,
    /// The pre-grasp.
    pub pre_grasp: PreGraspDeg,
    /// The end-grasp (synergy target): 7 joint values in degrees, in [`HandConfig::to_array`] order.
    pub end_grasp_deg: [f64; NUM_JOINTS],
    /// How the synergy walks from pre-grasp to end-grasp.
    #[serde(default)]
    pub synergy: SynergyConfig,
    /// Outcome of the SFR from this pre-grasp (the re-evaluation trials).
    #[serde(default)]
    pub sfr_outcome: GraspOutcome,
    /// Outcome of the synergy (pre-grasp -> end-grasp) from this pre-grasp (`trials` 0 when
    /// not measured).
    #[serde(default)]
    pub synergy_outcome: GraspOutcome,
    /// Volume of the in-grasp convex hull at the pre-grasp, m^3 (0 if not computed).
    #[serde(default)]
    pub volume_m3: f64,
}

impl GraspType {
    /// The pre-grasp in radians (id 0: grasp types are not tied to a grid).
    #[must_use]
    pub fn pre_grasp(&self) -> PreGrasp {
        PreGrasp::from_degrees(
            self.pre_grasp.spread_deg,
            self.pre_grasp.f12_deg,
            self.pre_grasp.f3_deg,
        )
    }

    /// The end-grasp in radians.
    #[must_use]
    pub fn end_grasp(&self) -> HandConfig<f64> {
        HandConfig::from_array(self.end_grasp_deg).map(f64::to_radians)
    }

    /// The synergy routine for this grasp type.
    ///
    /// # Errors
    /// An invalid synergy config or non-finite joints.
    pub fn synergy(&self, hand: &HandSpec) -> Result<Synergy> {
        Synergy::new(
            self.synergy,
            &self.pre_grasp().joints(),
            &self.end_grasp(),
            hand,
        )
    }
}

/// The contents of `grasps.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraspTypes {
    /// Schema version (1).
    pub version: u32,
    /// Where the data came from (a sweep directory, or `builtin`).
    pub source: String,
    /// Objects in the pile the data was measured on. Default 30.
    pub objects: u32,
    /// The grasp types.
    pub grasps: Vec<GraspType>,
}

fn builtin(
    name: &str,
    role: GraspRole,
    pre: [f64; 3],
    end: [f64; NUM_JOINTS],
    counts: &[u32],
    volume: f64,
) -> GraspType {
    GraspType {
        name: name.to_string(),
        role,
        pre_grasp: PreGraspDeg {
            spread_deg: pre[0],
            f12_deg: pre[1],
            f3_deg: pre[2],
        },
        end_grasp_deg: end,
        synergy: SynergyConfig::default(),
        sfr_outcome: GraspOutcome::from_counts(counts.to_vec()),
        synergy_outcome: GraspOutcome::default(),
        volume_m3: volume,
    }
}

impl Default for GraspTypes {
    /// The built-in grasp types, used when no `grasps.json` is given: the selection measured by
    /// `mogt sweep --grid small --trials 10 --seed 0` (4,800 SFR trials, 30 spheres) then
    /// `mogt select` (100 SFR trials per evaluated pre-grasp), recorded in docs/selection.md.
    /// Angles in degrees; `sfr_outcome` holds those 100-trial outcome counts.
    fn default() -> Self {
        Self {
            version: SCHEMA_VERSION,
            source: "builtin (mogt sweep --grid small --trials 10 --seed 0; mogt select)"
                .to_string(),
            objects: 30,
            grasps: BUILTIN
                .iter()
                .map(|(name, role, pre, end, counts, volume)| {
                    builtin(name, *role, *pre, *end, counts, *volume)
                })
                .collect(),
        }
    }
}

/// The built-in selection: name, role, pre-grasp (spread, f12, f3 deg), end-grasp (deg),
/// 100-trial SFR outcome counts, object volume (m^3).
type BuiltinRow = (
    &'static str,
    GraspRole,
    [f64; 3],
    [f64; NUM_JOINTS],
    &'static [u32],
    f64,
);

#[rustfmt::skip]
const BUILTIN: [BuiltinRow; 5] = [
    ("cppg1", GraspRole::Cppg { target: 1 }, [0.0, 49.2, 52.8],
     [0.0, 41.6, 44.8, 47.8, 16.2, 16.8, 19.0], &[40, 49, 11], 0.0),
    ("cppg2", GraspRole::Cppg { target: 2 }, [180.0, 69.2, 120.8],
     [180.0, 49.6, 51.5, 137.5, 19.4, 20.4, 47.1], &[3, 23, 32, 32, 9, 1], 0.0),
    ("cppg3", GraspRole::Cppg { target: 3 }, [0.0, 73.333, 89.333],
     [0.0, 61.9, 63.3, 78.8, 22.2, 22.4, 42.3], &[0, 19, 31, 41, 8, 1], 0.0),
    ("bepg", GraspRole::Bepg, [0.0, 75.0, 120.0],
     [0.0, 56.7, 58.4, 132.7, 22.8, 20.7, 46.3], &[3, 12, 35, 27, 21, 2], 0.0),
    ("mcpg", GraspRole::Mcpg, [60.0, 30.0, 132.0],
     [60.0, 60.7, 120.4, 138.6, 30.7, 39.5, 47.5], &[95, 4, 1], 0.001_068_5),
];

impl GraspTypes {
    /// Checks names are unique and non-empty and every angle is finite.
    ///
    /// # Errors
    /// The first problem found, naming the grasp.
    pub fn validate(&self) -> Result<()> {
        let mut seen = std::collections::HashSet::new();
        for g in &self.grasps {
            if g.name.is_empty() || !seen.insert(g.name.as_str()) {
                return Err(invalid(
                    "grasps.name",
                    format!("empty or duplicate name {:?}", g.name),
                ));
            }
            let p = &g.pre_grasp;
            if ![p.spread_deg, p.f12_deg, p.f3_deg]
                .iter()
                .chain(&g.end_grasp_deg)
                .all(|v| v.is_finite())
            {
                return Err(invalid(
                    &format!("grasps[{}]", g.name),
                    "angles must be finite",
                ));
            }
            g.synergy.validate()?;
        }
        Ok(())
    }

    /// The grasp type called `name`.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&GraspType> {
        self.grasps.iter().find(|g| g.name == name)
    }

    /// The first grasp type with this role.
    #[must_use]
    pub fn by_role(&self, role: GraspRole) -> Option<&GraspType> {
        self.grasps.iter().find(|g| g.role == role)
    }

    /// Reads and validates a `grasps.json`.
    ///
    /// # Errors
    /// I/O, JSON or validation errors naming the file.
    pub fn load(path: &Path) -> Result<Self> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| Error::ReadFile {
            path: p.clone(),
            source,
        })?;
        let g: Self =
            serde_json::from_str(&text).map_err(|source| Error::FileJson { path: p, source })?;
        g.validate()?;
        Ok(g)
    }

    /// Writes the file with the one atomic, durable writer (`mogt_mdp::io::write_atomic`).
    ///
    /// # Errors
    /// Encoding or I/O errors naming the file; a symlink or special file at `path` is refused.
    pub fn save(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(|source| Error::FileJson {
            path: path.display().to_string(),
            source,
        })?;
        mogt_mdp::io::write_atomic(path, (text + "\n").as_bytes()).map_err(Error::Output)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_has_the_five_roles() {
        let g = GraspTypes::default();
        g.validate().unwrap();
        for t in 1..=3 {
            assert!(g.by_role(GraspRole::Cppg { target: t }).is_some());
        }
        assert!(g.by_role(GraspRole::Bepg).is_some() && g.by_role(GraspRole::Mcpg).is_some());
        assert!(g.get("bepg").unwrap().synergy(&HandSpec::default()).is_ok());
        // Measured: BEPG beats MCPG (the paper's Table I finding) and each outcome has 100 trials.
        assert!(g.get("bepg").unwrap().sfr_outcome.mean > 2.0);
        assert!(g.get("mcpg").unwrap().sfr_outcome.mean < 0.5);
        assert!(g.grasps.iter().all(|x| x.sfr_outcome.trials == 100));
    }

    #[test]
    fn json_round_trip_and_unknown_fields_rejected() {
        let g = GraspTypes::default();
        let s = serde_json::to_string(&g).unwrap();
        assert!(s.contains("\"kind\":\"cppg\",\"target\":1"));
        let back: GraspTypes = serde_json::from_str(&s).unwrap();
        assert_eq!(back, g);
        let bad = s.replacen("\"objects\"", "\"objectz\"", 1);
        assert!(serde_json::from_str::<GraspTypes>(&bad).is_err());
    }

    #[test]
    fn save_then_load() {
        let dir = std::env::temp_dir().join(format!("mogt-grasp-types-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("grasps.json");
        let mut g = GraspTypes::default();
        g.grasps[0].sfr_outcome = GraspOutcome::from_counts(vec![1, 3]);
        g.save(&path).unwrap();
        let back = GraspTypes::load(&path).unwrap();
        assert_eq!(back, g);
        assert!((back.grasps[0].sfr_outcome.mean - 0.75).abs() < 1e-12);
        g.grasps[1].name = g.grasps[0].name.clone();
        assert!(g.validate().is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
