//! The charts of the selection (docs/selection.md): AGP heat maps, the elbow curves of the
//! pre-grasp and end-grasp clusterings, per-spread means and SFR outcome histograms.

use crate::chart::{
    BarChart, BarSeries, Chart as _, HeatMap, Labels, LineChart, LineSeries, Marker,
};
use crate::error::{Error, Result};
use mogt_agents::kmeans::ElbowCurves;
use mogt_agents::select::{AgpMap, SelectionReport, agp_maps};
use mogt_agents::sweep::SweepData;
use mogt_envs::grasp::{GraspOutcome, GraspTypes};
use std::path::Path;

/// The AGP heat map of one spread (F3 along x, F1 = F2 along y), colour scale 0..=`vmax`.
#[must_use]
pub fn heat_map(map: &AgpMap, vmax: f64) -> HeatMap {
    HeatMap {
        labels: Labels::new(
            format!("AGP of each pre-grasp, spread {:.0}°", map.spread_deg),
            "F3 base angle (deg)",
            "F1 = F2 base angle (deg)",
        ),
        value_label: "AGP (objects per grasp)".into(),
        x_values: map.f3_deg.clone(),
        y_values: map.f12_deg.clone(),
        values: map.values.clone(),
        range: (0.0, if vmax > 0.0 { vmax } else { 1.0 }),
    }
}

/// Inertia and distortion (each scaled to its value at k = 1) against k, the chosen k marked.
#[must_use]
pub fn elbow_chart(title: &str, curves: &ElbowCurves) -> LineChart {
    let scaled = |name: &str, vals: &[f64]| {
        let v0 = vals.first().copied().filter(|v| *v > 0.0).unwrap_or(1.0);
        LineSeries {
            name: name.into(),
            points: curves
                .ks
                .iter()
                .zip(vals)
                .map(|(&k, v)| (k as f64, v / v0))
                .collect(),
            band: None,
            dots: true,
            highlight: None,
        }
    };
    LineChart {
        labels: Labels::new(title, "clusters k", "relative to k = 1"),
        series: vec![
            scaled("inertia", &curves.inertia),
            scaled("distortion", &curves.distortion),
        ],
        markers: vec![Marker {
            x: curves.chosen_k as f64,
            label: format!("chosen k = {}", curves.chosen_k),
        }],
        y_range: Some((0.0, 1.05)),
    }
}

/// Outcome histograms (percent of trials holding 0, 1, ... objects), one series per grasp,
/// each legend entry with the grasp's mean count held.
#[must_use]
pub fn outcome_chart(title: &str, grasps: &[(String, &GraspOutcome)]) -> BarChart {
    let len = grasps.iter().map(|(_, o)| o.probs.len()).max().unwrap_or(1);
    BarChart {
        labels: Labels::new(title, "objects held after the lift", "% of trials"),
        categories: (0..len).map(|i| i.to_string()).collect(),
        series: grasps
            .iter()
            .map(|(n, o)| BarSeries {
                name: format!("{n} (mean {:.2})", o.mean),
                values: (0..len)
                    .map(|i| 100.0 * o.probs.get(i).copied().unwrap_or(0.0))
                    .collect(),
                errors: None,
            })
            .collect(),
    }
}

/// The mean AGP and each CPPG criterion per spread.
#[must_use]
pub fn spread_chart(report: &SelectionReport) -> BarChart {
    let mut series = vec![BarSeries {
        name: "mean AGP".into(),
        values: report.spread_mean_agp.clone(),
        errors: None,
    }];
    series.extend(report.cppg.iter().map(|c| BarSeries {
        name: format!("mean {}", c.criterion.to_uppercase()),
        values: c.spread_means.clone(),
        errors: None,
    }));
    BarChart {
        labels: Labels::new(
            "Per-spread means over the sweep",
            "spread of F1 and F2",
            "mean over the spread's pre-grasps",
        ),
        categories: report
            .spreads_deg
            .iter()
            .map(|s| format!("{s:.0}°"))
            .collect(),
        series,
    }
}

/// Writes every selection chart (SVG and PNG) into `dir`.
///
/// # Errors
/// A malformed sweep grid, drawing or I/O errors.
pub fn write_all(
    dir: &Path,
    types: &GraspTypes,
    report: &SelectionReport,
    data: &SweepData,
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
    let maps = agp_maps(data)?;
    let vmax = maps
        .iter()
        .flat_map(|m| m.values.iter().flatten())
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    for m in &maps {
        let stem = format!("agp_spread_{:03.0}", m.spread_deg);
        heat_map(m, vmax).write(&dir.join(stem))?;
    }
    for c in report.cppg.iter().chain(std::iter::once(&report.bepg)) {
        let title = format!("{} pre-grasp clusters", c.name.to_uppercase());
        elbow_chart(&title, &c.curves).write(&dir.join(format!("elbow_{}", c.name)))?;
    }
    for e in &report.end_grasps {
        let title = format!("{} end-grasp clusters", e.name.to_uppercase());
        elbow_chart(&title, &e.curves).write(&dir.join(format!("elbow_end_{}", e.name)))?;
    }
    spread_chart(report).write(&dir.join("spreads"))?;
    let all: Vec<(String, &GraspOutcome)> = types
        .grasps
        .iter()
        .map(|g| (g.name.to_uppercase(), &g.sfr_outcome))
        .collect();
    outcome_chart("SFR outcomes of the selected grasps", &all).write(&dir.join("outcomes"))?;
    let pick = |name: &str| {
        types
            .get(name)
            .map(|g| (name.to_uppercase(), &g.sfr_outcome))
    };
    let t1: Vec<_> = ["bepg", "mcpg"].into_iter().filter_map(pick).collect();
    outcome_chart("Table I in simulation: BEPG vs MCPG", &t1).write(&dir.join("table1"))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_elbow_chart_scales_to_k_1_and_marks_the_chosen_k() {
        let curves = ElbowCurves {
            ks: vec![1, 2, 3, 4],
            inertia: vec![10.0, 3.0, 2.0, 1.5],
            distortion: vec![3.0, 1.5, 1.2, 1.0],
            chosen_k: 2,
        };
        let c = elbow_chart("CPPG1 pre-grasp clusters", &curves);
        assert_eq!(c.series[0].points[1], (2.0, 0.3));
        assert_eq!(c.series[1].points[0], (1.0, 1.0));
        assert_eq!(c.markers[0].x, 2.0);
        assert!(c.to_svg().unwrap().contains("chosen k = 2"));
    }

    #[test]
    fn outcome_bars_are_percentages_padded_to_the_longest_pmf() {
        let a = GraspOutcome::from_counts(vec![1, 3]);
        let b = GraspOutcome::from_counts(vec![0, 0, 2]);
        let c = outcome_chart("t", &[("A".into(), &a), ("B".into(), &b)]);
        assert_eq!(c.categories, ["0", "1", "2"]);
        assert_eq!(c.series[0].values, [25.0, 75.0, 0.0]);
        assert_eq!(c.series[1].values, [0.0, 0.0, 100.0]);
        assert!(c.series[0].name.starts_with("A (mean 0.75"));
    }

    #[test]
    fn the_heat_map_keeps_the_grid_and_scale() {
        let map = AgpMap {
            spread_deg: 20.0,
            f12_deg: vec![30.0, 33.0],
            f3_deg: vec![0.0, 3.0],
            values: vec![vec![0.0, 1.0], vec![2.0, f64::NAN]],
        };
        let h = heat_map(&map, 0.0);
        assert_eq!(h.range, (0.0, 1.0));
        assert_eq!((h.x_values.len(), h.y_values.len()), (2, 2));
        assert!(h.labels.title.contains("spread 20"));
    }
}
