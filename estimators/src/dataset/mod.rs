//! Per-tick datasets for the estimators (`mogt dataset`): one row per recorded routine step of
//! a trial, the 113-D feature vector of `SensorFrame::features()` and the trial's labels, one
//! `.npy` file per column plus `manifest.json` (docs/estimators.md lists the files).

mod build;
mod split;
mod store;
mod synergy;

pub use build::{from_sweep, from_sweep_with};
pub use split::{Split, split_trials};
pub use store::{COLUMNS, DatasetManifest, SplitCounts};
pub use synergy::{NOT_MEASURED, SYNERGY_ID_BASE, append_synergy_trials};

use mogt_envs::world::FEATURE_LEN;
use serde::{Deserialize, Serialize};

use crate::error::{Result, invalid};

/// Which labels a dataset carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum LabelKind {
    /// The count held after the trial's own lift, on every tick of the trial (the paper's).
    #[default]
    Final,
    /// The count a lift at that tick would hold (snapshot, lift, count, restore).
    Counterfactual,
    /// Both columns.
    Both,
}

mogt_mdp::spelled_enum!(LabelKind, crate::Error, invalid, "labels", {
    Final => "final",
    Counterfactual => "counterfactual",
    Both => "both",
});

/// The grasp routine that produced a trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[repr(u8)]
pub enum Routine {
    /// Stochastic flexing (the sweep's trials).
    Sfr = 0,
    /// A selected grasp type's synergy.
    Synergy = 1,
}

/// How a dataset is built.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DatasetConfig {
    /// Which labels to write. Default `final`.
    pub labels: LabelKind,
    /// Seed of the split by trial. Default 0.
    pub seed: u64,
    /// Fractions of trials in train, validation and test. Default `[0.7, 0.15, 0.15]`.
    pub split: [f64; 3],
    /// New synergy trials per selected grasp type (needs `grasps`). Default 0.
    pub synergy_trials: u32,
    /// Only the sweep's trials from these pre-grasp ids (empty: all). Default empty.
    pub pregrasps: Vec<u32>,
    /// grasps.json of `mogt select` whose types the synergy trials run (needed when
    /// `synergy_trials > 0`). Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grasps: Option<String>,
    /// Counterfactual labels at every this many routine steps of a synergy trial (and its
    /// last step). Default 1 (every step).
    pub counterfactual_every: u32,
}

impl Default for DatasetConfig {
    fn default() -> Self {
        Self {
            labels: LabelKind::Final,
            seed: 0,
            split: [0.7, 0.15, 0.15],
            synergy_trials: 0,
            pregrasps: Vec::new(),
            grasps: None,
            counterfactual_every: 1,
        }
    }
}

impl DatasetConfig {
    /// Checks the fields.
    ///
    /// # Errors
    /// Split fractions that are negative, non-finite or do not sum to 1.
    pub fn validate(&self) -> Result<()> {
        let s: f64 = self.split.iter().sum();
        if self.split.iter().any(|f| !(f.is_finite() && *f >= 0.0)) || (s - 1.0).abs() > 1e-9 {
            return Err(invalid(
                "split",
                format!("fractions must be >= 0 and sum to 1, got {:?}", self.split),
            ));
        }
        if self.split[0] == 0.0 {
            return Err(invalid("split", "the train fraction must be > 0"));
        }
        if self.synergy_trials > 0 && self.grasps.is_none() {
            return Err(invalid(
                "grasps",
                "synergy trials need the grasp types: give --grasps grasps.json",
            ));
        }
        if self.labels != LabelKind::Final && self.synergy_trials == 0 {
            return Err(invalid(
                "labels",
                "counterfactual labels are measured in new synergy trials (a sweep's traces \
                 cannot be re-lifted): give --grasps and --synergy-trials N",
            ));
        }
        if self.counterfactual_every == 0 {
            return Err(invalid("counterfactual_every", "must be >= 1"));
        }
        Ok(())
    }
}

/// A dataset in memory: one entry per row in every column.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Dataset {
    /// Feature rows, row-major, `len() * FEATURE_LEN`.
    pub features: Vec<f32>,
    /// Trial id within the dataset (0-based, dense).
    pub trial: Vec<u32>,
    /// Recorded step of the trial's routine (0-based).
    pub tick: Vec<u32>,
    /// Pre-grasp id in the source sweep's grid.
    pub pregrasp_id: Vec<u32>,
    /// [`Routine`] as `u8`.
    pub routine: Vec<u8>,
    /// Domain: 0 sim, 1 real.
    pub domain: Vec<u8>,
    /// Objects held after the trial's lift.
    pub label_final: Vec<u8>,
    /// Objects a lift at this step would hold ([`NOT_MEASURED`]: not measured, e.g. every row
    /// read from a sweep's traces).
    pub label_counterfactual: Vec<u8>,
    /// [`Split`] as `u8`.
    pub split: Vec<u8>,
}

impl Dataset {
    /// Number of rows.
    #[must_use]
    pub fn len(&self) -> usize {
        self.trial.len()
    }

    /// Whether the dataset has no rows.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.trial.is_empty()
    }

    /// Row `i`'s features.
    #[must_use]
    pub fn row(&self, i: usize) -> &[f32] {
        &self.features[i * FEATURE_LEN..(i + 1) * FEATURE_LEN]
    }

    /// Indices of the rows in `split`.
    #[must_use]
    pub fn rows_of(&self, split: Split) -> Vec<usize> {
        (0..self.len())
            .filter(|&i| self.split[i] == split as u8)
            .collect()
    }

    /// The label column `label` names (`final` for `both`).
    #[must_use]
    pub fn labels(&self, label: LabelKind) -> &[u8] {
        match label {
            LabelKind::Counterfactual => &self.label_counterfactual,
            LabelKind::Final | LabelKind::Both => &self.label_final,
        }
    }

    /// Indices of the rows in `split` that have a `label` (counterfactual labels are measured
    /// on some rows only).
    ///
    /// # Errors
    /// No such row, naming the split.
    pub fn labelled_rows(&self, split: Split, label: LabelKind) -> Result<Vec<usize>> {
        let column = self.labels(label);
        let mut rows = self.rows_of(split);
        rows.retain(|&r| column[r] != NOT_MEASURED);
        if rows.is_empty() {
            return Err(invalid(
                format!("{} split", split.name()),
                format!(
                    "has no rows with a {} label (too few trials in the dataset?)",
                    label.as_str()
                ),
            ));
        }
        Ok(rows)
    }

    /// Checks that every column has one entry per row, features are finite and labels and
    /// splits are in range.
    ///
    /// # Errors
    /// The first inconsistent column or value, named.
    pub fn validate(&self) -> Result<()> {
        let n = self.len();
        if n == 0 {
            return Err(invalid("dataset", "the dataset is empty (no rows)"));
        }
        if self.features.len() != n * FEATURE_LEN {
            return Err(invalid(
                "features",
                format!(
                    "{} values, expected {n} rows x {FEATURE_LEN}",
                    self.features.len()
                ),
            ));
        }
        for (name, len) in [
            ("tick", self.tick.len()),
            ("pregrasp_id", self.pregrasp_id.len()),
            ("routine", self.routine.len()),
            ("domain", self.domain.len()),
            ("label_final", self.label_final.len()),
            ("label_counterfactual", self.label_counterfactual.len()),
            ("split", self.split.len()),
        ] {
            if len != n {
                return Err(invalid(name, format!("{len} rows, expected {n}")));
            }
        }
        if let Some(i) = self.features.iter().position(|v| !v.is_finite()) {
            return Err(invalid(
                format!("features[{}][{}]", i / FEATURE_LEN, i % FEATURE_LEN),
                "not finite (NaN or infinite)",
            ));
        }
        if let Some(i) = self.split.iter().position(|&s| s > 2) {
            return Err(invalid(format!("split[{i}]"), "must be 0, 1 or 2"));
        }
        Ok(())
    }
}
