//! Pictures of the selection: AGP heat maps, inertia/distortion curves and outcome histograms,
//! drawn with the report module's PNG canvas and bitmap font.

use std::path::Path;

use crate::report::plot::{BarChart, Canvas, Series};
use crate::report::write_atomic;
use mogt_agents::kmeans::ElbowCurves;
use mogt_agents::select::AgpMap;
use mogt_envs::grasp::GraspOutcome;

const BLACK: [u8; 3] = [0, 0, 0];

/// A blue -> green -> yellow ramp for `t` in [0, 1] (grey for NaN).
fn ramp(t: f64) -> [u8; 3] {
    if !t.is_finite() {
        return [200, 200, 200];
    }
    let stops = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let x = t.clamp(0.0, 1.0) * (stops.len() - 1) as f64;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f64;
    let c = |k: usize| (stops[i][k] + (stops[i + 1][k] - stops[i][k]) * f).round() as u8;
    [c(0), c(1), c(2)]
}

fn text_w(t: &str, scale: u32) -> f64 {
    (t.chars().count() as u32 * 6 * scale) as f64
}

/// The AGP heat map of one spread (F3 along x, F1=F2 along y), colour scale 0..=`vmax`.
#[must_use]
pub fn heat_map(map: &AgpMap, vmax: f64) -> Canvas {
    let (w, h) = (720u32, 520u32);
    let mut c = Canvas::new(w, h);
    let (left, top, right, bottom) = (70.0, 50.0, 110.0, 60.0);
    let title = format!("AGP, spread {:.0} deg", map.spread_deg);
    c.text(
        (f64::from(w) - text_w(&title, 2)) / 2.0,
        14.0,
        &title,
        2,
        BLACK,
    );
    let (nr, nc) = (map.f12_deg.len().max(1), map.f3_deg.len().max(1));
    let cw = (f64::from(w) - left - right) / nc as f64;
    let ch = (f64::from(h) - top - bottom) / nr as f64;
    let vmax = if vmax > 0.0 { vmax } else { 1.0 };
    for (i, row) in map.values.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            // Larger F1=F2 angles at the top.
            let y = top + (nr - 1 - i) as f64 * ch;
            c.fill_rect(
                left + j as f64 * cw,
                y,
                cw.ceil(),
                ch.ceil(),
                ramp(v / vmax),
            );
        }
    }
    let every = |n: usize| (n / 8).max(1);
    for (j, v) in map.f3_deg.iter().enumerate().step_by(every(nc)) {
        let l = format!("{v:.0}");
        c.text(
            left + (j as f64 + 0.5) * cw - text_w(&l, 1) / 2.0,
            f64::from(h) - bottom + 6.0,
            &l,
            1,
            BLACK,
        );
    }
    for (i, v) in map.f12_deg.iter().enumerate().step_by(every(nr)) {
        let l = format!("{v:.0}");
        let y = top + (nr - 1 - i) as f64 * ch + ch / 2.0 - 3.0;
        c.text(left - 8.0 - text_w(&l, 1), y, &l, 1, BLACK);
    }
    let xl = "F3 BASE ANGLE (DEG)";
    c.text(
        left + (f64::from(w) - left - right - text_w(xl, 1)) / 2.0,
        f64::from(h) - 24.0,
        xl,
        1,
        BLACK,
    );
    c.text(6.0, top - 14.0, "F1=F2 (DEG)", 1, BLACK);
    // Colour bar.
    let bx = f64::from(w) - right + 30.0;
    let bh = f64::from(h) - top - bottom;
    for k in 0..100 {
        let t = 1.0 - f64::from(k) / 99.0;
        c.fill_rect(
            bx,
            top + bh * f64::from(k) / 100.0,
            20.0,
            bh / 100.0 + 1.0,
            ramp(t),
        );
    }
    c.text(bx + 24.0, top - 3.0, &format!("{vmax:.2}"), 1, BLACK);
    c.text(bx + 24.0, top + bh - 4.0, "0", 1, BLACK);
    c
}

/// Inertia and distortion (each scaled to its value at k = 1) against k, the chosen k marked.
#[must_use]
pub fn elbow_chart(title: &str, curves: &ElbowCurves) -> Canvas {
    let (w, h) = (640u32, 400u32);
    let mut c = Canvas::new(w, h);
    let (left, top, right, bottom) = (60.0, 50.0, 20.0, 50.0);
    c.text(
        (f64::from(w) - text_w(title, 2)) / 2.0,
        14.0,
        title,
        2,
        BLACK,
    );
    let pw = f64::from(w) - left - right;
    let ph = f64::from(h) - top - bottom;
    let n = curves.ks.len().max(2);
    let x = |i: usize| left + pw * i as f64 / (n - 1) as f64;
    let y = |v: f64| top + ph * (1.0 - v.clamp(0.0, 1.0));
    c.fill_rect(left, top, 1.0, ph, BLACK);
    c.fill_rect(left, top + ph, pw, 1.0, BLACK);
    for t in 0..=4 {
        let v = f64::from(t) / 4.0;
        c.fill_rect(left, y(v), pw, 1.0, [225, 225, 225]);
        c.text(left - 30.0, y(v) - 3.0, &format!("{v:.2}"), 1, BLACK);
    }
    if let Some(i) = curves.ks.iter().position(|&k| k == curves.chosen_k) {
        c.fill_rect(x(i), top, 2.0, ph, [214, 39, 40]);
        c.text(
            x(i) + 4.0,
            top + 4.0,
            &format!("CHOSEN K = {}", curves.chosen_k),
            1,
            [214, 39, 40],
        );
    }
    let series = [
        (&curves.inertia, [31, 119, 180], "INERTIA"),
        (&curves.distortion, [255, 127, 14], "DISTORTION"),
    ];
    for (s, (vals, col, name)) in series.iter().enumerate() {
        let v0 = vals.first().copied().filter(|v| *v > 0.0).unwrap_or(1.0);
        let pts: Vec<(f64, f64)> = vals
            .iter()
            .enumerate()
            .map(|(i, v)| (x(i), y(v / v0)))
            .collect();
        for w2 in pts.windows(2) {
            let ((x0, y0), (x1, y1)) = (w2[0], w2[1]);
            let steps = ((x1 - x0).abs().max((y1 - y0).abs()) as usize).max(1);
            for k in 0..=steps {
                let t = k as f64 / steps as f64;
                c.fill_rect(
                    x0 + (x1 - x0) * t - 1.0,
                    y0 + (y1 - y0) * t - 1.0,
                    3.0,
                    3.0,
                    *col,
                );
            }
        }
        for &(px, py) in &pts {
            c.fill_rect(px - 3.0, py - 3.0, 7.0, 7.0, *col);
        }
        let lx = left + 20.0 + 150.0 * s as f64;
        c.fill_rect(lx, 34.0, 10.0, 10.0, *col);
        c.text(lx + 14.0, 35.0, name, 1, BLACK);
    }
    for (i, k) in curves.ks.iter().enumerate() {
        let l = k.to_string();
        c.text(x(i) - text_w(&l, 1) / 2.0, top + ph + 8.0, &l, 1, BLACK);
    }
    c.text(
        left + pw / 2.0 - 40.0,
        f64::from(h) - 22.0,
        "CLUSTERS K",
        1,
        BLACK,
    );
    c
}

/// Outcome histograms (percent of trials holding 0, 1, ... objects), one series per grasp; the
/// legend gives each grasp's mean count held.
#[must_use]
pub fn outcome_chart(title: &str, grasps: &[(String, &GraspOutcome)]) -> BarChart {
    let len = grasps.iter().map(|(_, o)| o.probs.len()).max().unwrap_or(1);
    BarChart {
        title: title.to_string(),
        y_label: "% of trials".to_string(),
        categories: (0..len).map(|i| format!("{i} held")).collect(),
        series: grasps
            .iter()
            .map(|(n, o)| Series {
                name: format!("{n} {:.2}", o.mean),
                values: (0..len)
                    .map(|i| 100.0 * o.probs.get(i).copied().unwrap_or(0.0))
                    .collect(),
                errors: None,
            })
            .collect(),
    }
}

/// Writes a canvas as PNG atomically.
///
/// # Errors
/// Encoding or I/O errors.
pub fn write_png(path: &Path, c: &Canvas) -> anyhow::Result<()> {
    write_atomic(path, &c.to_png()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heat_map_colours_follow_the_values() {
        let map = AgpMap {
            spread_deg: 20.0,
            f12_deg: vec![30.0, 33.0],
            f3_deg: vec![0.0, 3.0],
            values: vec![vec![0.0, 1.0], vec![2.0, f64::NAN]],
        };
        let c = heat_map(&map, 2.0);
        // Bottom-left cell (F1=F2 30, F3 0) is the ramp's start; top-left (33, 0) its end.
        assert_eq!(c.pixel(100, 400), Some(ramp(0.0)));
        assert_eq!(c.pixel(100, 100), Some(ramp(1.0)));
        assert_eq!(c.pixel(500, 100), Some([200, 200, 200]));
        assert_ne!(ramp(0.0), ramp(1.0));
    }

    #[test]
    fn elbow_chart_marks_the_chosen_k() {
        let curves = ElbowCurves {
            ks: vec![1, 2, 3, 4],
            inertia: vec![10.0, 3.0, 2.0, 1.5],
            distortion: vec![3.0, 1.5, 1.2, 1.0],
            chosen_k: 2,
        };
        let c = elbow_chart("T", &curves);
        let x = (60.0f64 + 560.0 / 3.0).round() as u32;
        // The marker line at k = 2 (away from the curves' points there, at y = 200 and 260).
        assert_eq!(c.pixel(x, 100), Some([214, 39, 40]));
        assert_ne!(c.pixel(x + 40, 100), Some([214, 39, 40]));
    }
}
