//! `table2.md`: the paper's Table II (precision and RMSE per model, sim and real) beside ours,
//! with 95 % confidence intervals.

use std::fmt::Write as _;

use mogt_envs::grasp::estimator::EstimatorModel;

use crate::models::ModelsFile;

/// The paper's Table II: (precision sim %, precision real %, RMSE sim, RMSE real).
#[must_use]
pub fn paper(model: EstimatorModel) -> (f64, f64, Option<f64>, Option<f64>) {
    match model {
        EstimatorModel::NonZero => (95.1, 96.09, None, None),
        EstimatorModel::One => (85.97, 51.72, Some(0.6), Some(0.69)),
        EstimatorModel::Two => (67.18, 51.46, Some(0.97), Some(0.87)),
        EstimatorModel::Three => (40.95, 38.24, Some(1.84), Some(0.92)),
        EstimatorModel::AtLeastTwo => (78.97, 83.04, None, None),
    }
}

fn precision_cell(f: Option<&ModelsFile>, m: EstimatorModel) -> String {
    match f.and_then(|f| f.models.get(m.name())) {
        Some(e) => {
            let t = &e.test;
            format!(
                "{:.2} [{:.1}, {:.1}] (recall {:.2}, n {})",
                100.0 * t.precision,
                100.0 * t.precision_ci95[0],
                100.0 * t.precision_ci95[1],
                t.recall,
                t.predicted_positive
            )
        }
        None => "not measured".into(),
    }
}

fn rmse_cell(f: Option<&ModelsFile>, m: EstimatorModel) -> String {
    match f.and_then(|f| f.models.get(m.name())) {
        Some(e) => match (e.test.rmse, e.test.rmse_ci95) {
            (Some(r), Some([lo, hi])) => format!("{r:.2} [{lo:.2}, {hi:.2}]"),
            _ => "-".into(),
        },
        None => "not measured".into(),
    }
}

/// The markdown table. `sim` and `real` are the models evaluated on a sim and on a Real test
/// split (either may be missing); `title` heads the section.
#[must_use]
pub fn table2(title: &str, sim: Option<&ModelsFile>, real: Option<&ModelsFile>) -> String {
    let mut s = format!("## {title}\n\n");
    for (name, f) in [("sim", sim), ("real", real)] {
        if let Some(f) = f {
            let _ = writeln!(
                s,
                "- {name}: label `{:?}`, domain `{:?}`, dataset `{}` ({} test rows){}",
                f.label,
                f.domain,
                f.dataset,
                f.dataset_samples.get("test").copied().unwrap_or(0),
                f.finetuned_from
                    .as_ref()
                    .map_or(String::new(), |b| format!(", fine-tuned from `{b}`"))
            );
        }
    }
    s.push_str(
        "\nPrecision in %, test split, at the threshold chosen on validation; [95 % Wilson \
         interval]; n = rows called positive. RMSE: root mean square of (true count - k) over \
         the rows called positive, [95 % interval].\n\n",
    );
    s.push_str(
        "| model | paper sim precision | ours sim precision | paper real precision | ours real precision | paper sim RMSE | ours sim RMSE | paper real RMSE | ours real RMSE |\n",
    );
    s.push_str("|---|---|---|---|---|---|---|---|---|\n");
    for m in EstimatorModel::ALL {
        let (ps, pr, rs, rr) = paper(m);
        let f = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.2}"));
        let _ = writeln!(
            s,
            "| {} | {ps:.2} | {} | {pr:.2} | {} | {} | {} | {} | {} |",
            m.name(),
            precision_cell(sim, m),
            precision_cell(real, m),
            f(rs),
            rmse_cell(sim, m),
            f(rr),
            rmse_cell(real, m),
        );
    }
    s
}
