//! Saving and loading a [`Dataset`]: one `.npy` per column and `manifest.json`, written last so
//! a directory with a manifest always holds a complete dataset.

use std::collections::BTreeMap;
use std::path::Path;

use mogt_envs::world::sensors::FEATURE_BLOCKS;
use mogt_envs::world::{Domain, FEATURE_LEN};
use serde::{Deserialize, Serialize};

use super::{Dataset, DatasetConfig, Split};
use crate::error::{Result, check_format, format_err, invalid, io, read_json, write_atomic};
use crate::npy;

/// Dataset format version written by this code.
pub const FORMAT_VERSION: u32 = 1;

/// Column files of a dataset, in manifest order.
pub const COLUMNS: [&str; 9] = [
    "features",
    "trial",
    "tick",
    "pregrasp_id",
    "routine",
    "domain",
    "label_final",
    "label_counterfactual",
    "split",
];

/// One column file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnInfo {
    /// File name in the dataset directory.
    pub file: String,
    /// numpy dtype string.
    pub dtype: String,
    /// Array shape.
    pub shape: Vec<usize>,
}

/// Trials, rows and rows per final-label count of one split.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SplitCounts {
    /// Trials in the split.
    pub trials: usize,
    /// Rows in the split.
    pub samples: usize,
    /// Rows per `label_final` count (keys are the counts).
    pub samples_by_count: BTreeMap<u8, usize>,
    /// Trials per `label_final` count.
    pub trials_by_count: BTreeMap<u8, usize>,
    /// Rows per measured `label_counterfactual` count (rows without one are not counted).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub counterfactual_by_count: BTreeMap<u8, usize>,
}

/// `manifest.json` of a dataset directory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetManifest {
    /// Format version (1).
    pub format: u32,
    /// How the dataset was built.
    pub config: DatasetConfig,
    /// The sweep directory the rows come from.
    pub source: String,
    /// Domain of every row.
    pub domain: Domain,
    /// Rows.
    pub samples: usize,
    /// Trials.
    pub trials: usize,
    /// Length of a feature row (113).
    pub feature_len: usize,
    /// (name, offset, length) of the feature blocks.
    pub feature_blocks: Vec<(String, usize, usize)>,
    /// The column files.
    pub columns: BTreeMap<String, ColumnInfo>,
    /// Counts per split (`train`, `val`, `test`).
    pub counts: BTreeMap<String, SplitCounts>,
}

fn counts(d: &Dataset) -> BTreeMap<String, SplitCounts> {
    let mut out: BTreeMap<String, SplitCounts> = Split::ALL
        .iter()
        .map(|s| (s.name().to_string(), SplitCounts::default()))
        .collect();
    let mut last_trial = None;
    for i in 0..d.len() {
        let name = Split::ALL[usize::from(d.split[i].min(2))].name();
        let Some(c) = out.get_mut(name) else { continue };
        c.samples += 1;
        *c.samples_by_count.entry(d.label_final[i]).or_default() += 1;
        if d.label_counterfactual[i] != super::NOT_MEASURED {
            *c.counterfactual_by_count
                .entry(d.label_counterfactual[i])
                .or_default() += 1;
        }
        if last_trial != Some(d.trial[i]) {
            c.trials += 1;
            *c.trials_by_count.entry(d.label_final[i]).or_default() += 1;
            last_trial = Some(d.trial[i]);
        }
    }
    out
}

impl Dataset {
    /// Writes the columns and then `manifest.json` into `dir` (created if missing); each file
    /// atomically. Returns the manifest.
    ///
    /// # Errors
    /// An invalid dataset or I/O errors.
    pub fn save(
        &self,
        dir: &Path,
        config: &DatasetConfig,
        source: &str,
        domain: Domain,
    ) -> Result<DatasetManifest> {
        self.validate()?;
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let manifest_path = dir.join("manifest.json");
        if manifest_path.exists() {
            std::fs::remove_file(&manifest_path).map_err(io(&manifest_path))?;
        }
        let n = self.len();
        let mut columns = BTreeMap::new();
        let mut put = |name: &str, dtype: &str, shape: Vec<usize>, bytes: Vec<u8>| -> Result<()> {
            let file = format!("{name}.npy");
            write_atomic(&dir.join(&file), &bytes)?;
            columns.insert(
                name.to_string(),
                ColumnInfo {
                    file,
                    dtype: dtype.into(),
                    shape,
                },
            );
            Ok(())
        };
        put(
            "features",
            "<f4",
            vec![n, FEATURE_LEN],
            npy::encode(&self.features, &[n, FEATURE_LEN]),
        )?;
        for (name, col) in [
            ("trial", &self.trial),
            ("tick", &self.tick),
            ("pregrasp_id", &self.pregrasp_id),
        ] {
            put(name, "<u4", vec![n], npy::encode(col, &[n]))?;
        }
        for (name, col) in [
            ("routine", &self.routine),
            ("domain", &self.domain),
            ("label_final", &self.label_final),
            ("label_counterfactual", &self.label_counterfactual),
            ("split", &self.split),
        ] {
            put(name, "|u1", vec![n], npy::encode(col, &[n]))?;
        }
        let manifest = DatasetManifest {
            format: FORMAT_VERSION,
            config: config.clone(),
            source: source.to_string(),
            domain,
            samples: n,
            trials: self.trial.last().map_or(0, |&t| t as usize + 1),
            feature_len: FEATURE_LEN,
            feature_blocks: FEATURE_BLOCKS
                .iter()
                .map(|&(s, a, b)| (s.to_string(), a, b))
                .collect(),
            columns,
            counts: counts(self),
        };
        let text = serde_json::to_string_pretty(&manifest)
            .map_err(|e| format_err(&manifest_path, e.to_string()))?;
        write_atomic(&manifest_path, (text + "\n").as_bytes())?;
        Ok(manifest)
    }

    /// Loads a dataset directory written by [`Self::save`] and validates it.
    ///
    /// # Errors
    /// A missing or malformed manifest or column, columns of different lengths, non-finite
    /// features, an empty dataset.
    pub fn load(dir: &Path) -> Result<(Self, DatasetManifest)> {
        let mpath = dir.join("manifest.json");
        let m: DatasetManifest = read_json(
            &mpath,
            "no dataset manifest here (build one with `mogt dataset`)",
        )?;
        check_format(&mpath, "dataset format", m.format, FORMAT_VERSION)?;
        let (features, shape) = npy::read::<f32>(&dir.join("features.npy"))?;
        if shape.len() != 2 || shape[1] != FEATURE_LEN {
            return Err(invalid(
                "features",
                format!("shape {shape:?}, expected [rows, {FEATURE_LEN}]"),
            ));
        }
        let u32col = |name: &str| npy::read::<u32>(&dir.join(format!("{name}.npy"))).map(|c| c.0);
        let u8col = |name: &str| npy::read::<u8>(&dir.join(format!("{name}.npy"))).map(|c| c.0);
        let d = Self {
            features,
            trial: u32col("trial")?,
            tick: u32col("tick")?,
            pregrasp_id: u32col("pregrasp_id")?,
            routine: u8col("routine")?,
            domain: u8col("domain")?,
            label_final: u8col("label_final")?,
            // Datasets written before the column existed hold final labels only.
            label_counterfactual: if dir.join("label_counterfactual.npy").exists() {
                u8col("label_counterfactual")?
            } else {
                vec![super::NOT_MEASURED; m.samples]
            },
            split: u8col("split")?,
        };
        d.validate()?;
        if d.len() != m.samples {
            return Err(format_err(
                &mpath,
                format!("manifest says {} rows, columns hold {}", m.samples, d.len()),
            ));
        }
        Ok((d, m))
    }
}
