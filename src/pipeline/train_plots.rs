//! The charts `mogt train` writes beside `models.json`: each model's learning curve (training
//! and validation loss per epoch, the kept epoch marked) and the five test-split
//! precision-recall curves with each chosen threshold's point (docs/estimators.md).

use std::path::Path;

use mogt_envs::grasp::estimator::EstimatorModel;
use mogt_estimators::ModelsFile;

use crate::chart::{Chart as _, Labels, LineChart, LineSeries, Marker};

fn series(name: &str, points: Vec<(f64, f64)>, dots: bool) -> LineSeries {
    LineSeries {
        name: name.into(),
        points,
        band: None,
        dots,
        highlight: None,
    }
}

/// The learning curve of one model (epochs counted from 1).
#[must_use]
pub fn learning_curve(file: &ModelsFile, model: EstimatorModel) -> Option<LineChart> {
    let e = file.models.get(model.name())?;
    let pts = |v: &[f64]| {
        v.iter()
            .enumerate()
            .map(|(i, &l)| ((i + 1) as f64, l))
            .collect()
    };
    Some(LineChart {
        labels: Labels::new(
            format!("Learning curve: {} ({:?} labels)", model.name(), file.label),
            "epoch",
            "binary cross-entropy",
        ),
        series: vec![
            series("training (SMOTE-balanced)", pts(&e.curve.train_loss), true),
            series("validation", pts(&e.curve.val_loss), true),
        ],
        markers: vec![Marker {
            x: (e.best_epoch + 1) as f64,
            label: format!("kept: epoch {}", e.best_epoch + 1),
        }],
        y_range: None,
    })
}

/// Precision against recall on the test split for every model.
#[must_use]
pub fn pr_curves(file: &ModelsFile) -> LineChart {
    let mut out = Vec::new();
    for m in EstimatorModel::ALL {
        let Some(e) = file.models.get(m.name()) else {
            continue;
        };
        // Thresholds where nothing is called positive have no precision: left out.
        let pts = e
            .pr_curve
            .iter()
            .filter(|(_, p, r)| *r > 0.0 && p.is_finite())
            .map(|&(_, p, r)| (r, p))
            .collect();
        // One legend entry per model; its chosen threshold is the ringed dot on its curve.
        out.push(LineSeries {
            highlight: Some((e.test.recall, e.test.precision)),
            ..series(
                &format!("{}, threshold {:.2}", m.name(), e.threshold),
                pts,
                false,
            )
        });
    }
    LineChart {
        labels: Labels::new(
            format!(
                "Precision-recall, {:?} test split ({:?} labels); rings: chosen thresholds",
                file.domain, file.label
            ),
            "recall",
            "precision",
        ),
        series: out,
        markers: Vec::new(),
        y_range: Some((0.0, 1.02)),
    }
}

/// Writes `learning_curve_NAME.{png,svg}` per model and `pr_curves.{png,svg}` into `dir`.
///
/// # Errors
/// Drawing or I/O errors.
pub fn write_all(file: &ModelsFile, dir: &Path) -> crate::error::Result<()> {
    for m in EstimatorModel::ALL {
        if let Some(c) = learning_curve(file, m) {
            c.write(&dir.join(format!("learning_curve_{}", m.name())))?;
        }
    }
    pr_curves(file).write(&dir.join("pr_curves"))
}
