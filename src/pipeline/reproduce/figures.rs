//! The figures of `mogt reproduce` (`figures/`, each as PNG and SVG through `crate::chart`):
//! Table I outcome histograms with 95 % intervals, Table III bars with error bars, and the
//! estimators' validation learning curves (the per-model charts of `mogt train` are in each
//! models directory).

use super::report::{ReproduceReport, Table1Entry};
use crate::chart::{BarChart, BarSeries, Chart as _, Labels, LineChart, LineSeries};
use crate::error::Result;
use mogt_estimators::ModelsFile;
use std::path::Path;

/// The Table I histogram of one domain: BEPG and MCPG (depth aim, with intervals), their
/// oracle-aim pmfs and the paper's.
#[must_use]
pub fn table1_chart(domain: &str, t: &std::collections::BTreeMap<String, Table1Entry>) -> BarChart {
    let len = t
        .values()
        .map(|e| e.probs.len().max(e.paper_probs.len()))
        .max()
        .unwrap_or(0);
    let pad = |v: &[f64]| {
        (0..len)
            .map(|k| v.get(k).copied().unwrap_or(0.0))
            .collect::<Vec<_>>()
    };
    let mut series = Vec::new();
    for (name, e) in t {
        series.push(BarSeries {
            name: format!("{name} depth aim (n = {})", e.trials),
            values: pad(&e.probs),
            errors: Some(
                (0..len)
                    .map(|k| e.probs_ci.get(k).map_or((0.0, 0.0), |c| (c[0], c[1])))
                    .collect(),
            ),
        });
        if let Some(o) = &e.oracle {
            series.push(BarSeries {
                name: format!("{name} oracle aim"),
                values: pad(&o.probs),
                errors: None,
            });
        }
        series.push(BarSeries {
            name: format!("{name} paper"),
            values: pad(&e.paper_probs),
            errors: None,
        });
    }
    BarChart {
        labels: Labels::new(
            format!("Table I ({domain}): spheres held per grasp (SFR)"),
            "spheres held",
            "share of trials (whiskers: 95 % Wilson CI)",
        ),
        categories: (0..len).map(|k| k.to_string()).collect(),
        series,
    }
}

/// The Table III bars of one domain: lifts and transfers per approach and routine.
#[must_use]
pub fn table3_chart(r: &ReproduceReport, domain: &str) -> BarChart {
    let rows: Vec<_> = r
        .table3
        .iter()
        .filter(|x| x.outcome.domain == domain)
        .collect();
    let err = |f: fn(&super::report::Table3Row) -> &mogt_mdp::Estimate| {
        Some(rows.iter().map(|x| (f(x).ci_low, f(x).ci_high)).collect())
    };
    BarChart {
        labels: Labels::new(
            format!(
                "Table III ({domain}): Algorithm 1 in physics, target {}",
                r.target
            ),
            "approach / routine",
            "per episode (whiskers: 95 % CI)",
        ),
        categories: rows
            .iter()
            .map(|x| format!("{} / {}", x.outcome.approach, x.outcome.routine))
            .collect(),
        series: vec![
            BarSeries {
                name: "lifts".into(),
                values: rows.iter().map(|x| x.outcome.lifts.mean).collect(),
                errors: err(|x| &x.outcome.lifts),
            },
            BarSeries {
                name: "transfers".into(),
                values: rows.iter().map(|x| x.outcome.transfers.mean).collect(),
                errors: err(|x| &x.outcome.transfers),
            },
            BarSeries {
                name: "model expected lifts".into(),
                values: rows.iter().map(|x| x.model_expected_lifts).collect(),
                errors: None,
            },
        ],
    }
}

/// Validation loss per epoch of the five models in `file`.
#[must_use]
pub fn learning_curves(file: &ModelsFile, domain: &str) -> LineChart {
    LineChart {
        labels: Labels::new(
            format!(
                "Estimator learning curves ({domain}, {} labels): validation loss",
                file.label.as_str()
            ),
            "epoch",
            "validation BCE",
        ),
        series: file
            .models
            .iter()
            .map(|(name, e)| LineSeries {
                name: name.clone(),
                points: e
                    .curve
                    .val_loss
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| ((i + 1) as f64, v))
                    .collect(),
                band: None,
                dots: true,
                highlight: None,
            })
            .collect(),
        markers: Vec::new(),
        y_range: None,
    }
}

/// Writes every figure of `r` into `dir`; `out` is the run directory (for the models files).
///
/// # Errors
/// Drawing or I/O errors.
pub fn write_all(r: &ReproduceReport, dir: &Path, out: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(crate::Error::io(dir))?;
    for (d, t) in &r.table1_by_domain {
        table1_chart(d, t).write(&dir.join(format!("table1_{d}")))?;
    }
    for d in &r.domains {
        table3_chart(r, d).write(&dir.join(format!("table3_{d}")))?;
        let dom = if d == "real" {
            mogt_envs::world::Domain::Real
        } else {
            mogt_envs::world::Domain::Sim
        };
        let (file, counterfactual) = super::domain_models(out, dom)?;
        learning_curves(&file, d).write(&dir.join(format!("learning_curves_{d}")))?;
        if let Some(file) = counterfactual {
            learning_curves(&file, d)
                .write(&dir.join(format!("learning_curves_{d}_counterfactual")))?;
        }
    }
    Ok(())
}
