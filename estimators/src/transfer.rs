//! Trained models scored on another dataset's split at their own thresholds: the sim -> "real"
//! transfer report (sim-only, real-only and fine-tuned models on one Real test split;
//! docs/estimators.md, "Sim -> real transfer").

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use mogt_envs::grasp::estimator::{EstimatorModel, NUM_ESTIMATORS, QuantityEstimator};
use mogt_envs::world::FEATURE_LEN;

use crate::dataset::{Dataset, LabelKind, Split};
use crate::error::Result;
use crate::infer::Estimators;
use crate::metrics::{Metrics, evaluate};

/// Rows scored per inference call.
const CHUNK: usize = 4096;

/// The metrics of the five models of `models` on `split` of `data` (final labels), each at the
/// threshold stored with the model.
///
/// # Errors
/// Missing or corrupt models, an empty split.
pub fn evaluate_dir(
    models: &Path,
    data: &Dataset,
    split: Split,
) -> Result<BTreeMap<String, Metrics>> {
    evaluate_dir_on(models, data, split, LabelKind::Final)
}

/// [`evaluate_dir`] on `label`'s column (counterfactual: the rows that have one).
///
/// # Errors
/// Missing or corrupt models, a split with no row of that label.
pub fn evaluate_dir_on(
    models: &Path,
    data: &Dataset,
    split: Split,
    label: LabelKind,
) -> Result<BTreeMap<String, Metrics>> {
    let column = data.labels(label);
    let rows = data.labelled_rows(split, label)?;
    let mut est = Estimators::load(models)?;
    let mut probs = vec![0.0f32; rows.len() * NUM_ESTIMATORS];
    let mut feats = Vec::with_capacity(CHUNK * FEATURE_LEN);
    for (c, chunk) in rows.chunks(CHUNK).enumerate() {
        feats.clear();
        for &r in chunk {
            feats.extend_from_slice(data.row(r));
        }
        let at = c * CHUNK * NUM_ESTIMATORS;
        est.predict_batch(&feats, &mut probs[at..at + chunk.len() * NUM_ESTIMATORS])?;
    }
    let counts: Vec<u8> = rows.iter().map(|&r| column[r]).collect();
    let mut out = BTreeMap::new();
    for m in EstimatorModel::ALL {
        let p: Vec<f32> = probs
            .iter()
            .skip(m.column())
            .step_by(NUM_ESTIMATORS)
            .copied()
            .collect();
        let y: Vec<bool> = counts
            .iter()
            .map(|&c| m.is_positive(u32::from(c)))
            .collect();
        let t = est.threshold(m);
        out.insert(
            m.name().to_string(),
            evaluate(&p, &y, &counts, m.exact_count(), t),
        );
    }
    Ok(out)
}

/// The paper's real-system precision per model (Table II), in [`EstimatorModel::ALL`] order.
pub const PAPER_REAL_PRECISION: [f64; NUM_ESTIMATORS] = [0.9609, 0.5172, 0.5146, 0.3824, 0.8304];

/// A markdown table: one row per model, per named set of models its test precision (95 %
/// interval) and recall, the paper's real column beside them, and which set has the highest
/// precision.
#[must_use]
pub fn transfer_table(title: &str, sets: &[(&str, &BTreeMap<String, Metrics>)]) -> String {
    let mut s = format!("## {title}\n\n| model | paper real precision |");
    for (name, _) in sets {
        let _ = write!(s, " {name}: precision [95 % CI], recall |");
    }
    s.push_str(" best |\n|---|---|");
    for _ in sets {
        s.push_str("---|");
    }
    s.push_str("---|\n");
    for (i, m) in EstimatorModel::ALL.iter().enumerate() {
        let _ = write!(
            s,
            "| {} | {:.2} % |",
            m.name(),
            PAPER_REAL_PRECISION[i] * 100.0
        );
        let mut best: Option<(f64, &str)> = None;
        for (name, metrics) in sets {
            match metrics.get(m.name()) {
                Some(t) => {
                    let _ = write!(
                        s,
                        " {:.1} % [{:.1}, {:.1}], {:.2} |",
                        t.precision * 100.0,
                        t.precision_ci95[0] * 100.0,
                        t.precision_ci95[1] * 100.0,
                        t.recall
                    );
                    if best.is_none_or(|(b, _)| t.precision > b) {
                        best = Some((t.precision, name));
                    }
                }
                None => s.push_str(" - |"),
            }
        }
        let _ = writeln!(s, " {} |", best.map_or("-", |(_, n)| n));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(precision: f64) -> Metrics {
        evaluate(&[0.9, 0.1], &[true, false], &[1, 0], None, 0.5).with_precision(precision)
    }

    impl Metrics {
        fn with_precision(mut self, p: f64) -> Self {
            self.precision = p;
            self
        }
    }

    #[test]
    fn table_names_the_best_set_per_model() {
        let a: BTreeMap<String, Metrics> = [("one".to_string(), m(0.4))].into();
        let b: BTreeMap<String, Metrics> = [("one".to_string(), m(0.7))].into();
        let t = transfer_table("t", &[("sim-only", &a), ("fine-tuned", &b)]);
        let row = t.lines().find(|l| l.starts_with("| one ")).unwrap();
        assert!(row.ends_with(" fine-tuned |"), "{row}");
        assert!(row.contains("51.72 %") && row.contains("70.0 %"), "{row}");
        let nz = t.lines().find(|l| l.starts_with("| non_zero ")).unwrap();
        assert!(nz.ends_with(" - |"), "{nz}");
    }
}
