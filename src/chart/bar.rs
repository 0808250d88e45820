//! Grouped bar charts: categories along x, one bar per series in each group, optional error
//! bars (e.g. 95 % confidence intervals), the value printed above each bar.

use super::{
    Chart, DrawResult, Grid, Labels, axes, colour, drawing, font, frame, legend, nice_step, tick,
};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, ValueFormatter};
use plotters::prelude::*;
use std::ops::Range;

/// The x axis of a bar chart: category `i` is centred on `i`, one tick per category.
struct Categories(usize);

impl Ranged for Categories {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;
    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = (value + 0.5) / self.0.max(1) as f64;
        limit.0 + (f64::from(limit.1 - limit.0) * t).round() as i32
    }
    fn key_points<H: KeyPointHint>(&self, _: H) -> Vec<f64> {
        (0..self.0).map(|i| i as f64).collect()
    }
    fn range(&self) -> Range<f64> {
        -0.5..self.0 as f64 - 0.5
    }
}

impl ValueFormatter<f64> for Categories {
    fn format(value: &f64) -> String {
        tick(*value)
    }
}

/// One series of bars (one colour, one legend entry).
#[derive(Debug, Clone, PartialEq)]
pub struct BarSeries {
    /// Legend name.
    pub name: String,
    /// One value per category.
    pub values: Vec<f64>,
    /// Optional (low, high) error-bar ends per category.
    pub errors: Option<Vec<(f64, f64)>>,
}

/// A grouped bar chart.
#[derive(Debug, Clone, PartialEq)]
pub struct BarChart {
    /// The title and the axis titles.
    pub labels: Labels,
    /// Group labels along x.
    pub categories: Vec<String>,
    /// The series.
    pub series: Vec<BarSeries>,
}

impl BarChart {
    /// The y range: from min(0, lowest) to the highest bar or error-bar end, rounded to a tick.
    fn y_range(&self) -> (f64, f64) {
        let mut lo: f64 = 0.0;
        let mut hi: f64 = 0.0;
        for s in &self.series {
            for (i, &v) in s.values.iter().enumerate() {
                let (a, b) = s
                    .errors
                    .as_ref()
                    .and_then(|e| e.get(i))
                    .map_or((v, v), |&(l, h)| (l.min(v), h.max(v)));
                if a.is_finite() {
                    lo = lo.min(a);
                }
                if b.is_finite() {
                    hi = hi.max(b);
                }
            }
        }
        if hi - lo <= 0.0 {
            hi = lo + 1.0;
        }
        // Headroom for the value labels and the legend.
        let step = nice_step((hi - lo) / 5.0);
        let top = ((hi + 0.25 * (hi - lo)) / step).ceil() * step;
        let bottom = if lo < 0.0 {
            (lo / step).floor() * step
        } else {
            0.0
        };
        (bottom, top)
    }
}

impl Chart for BarChart {
    fn labels(&self) -> &Labels {
        &self.labels
    }

    fn size(&self) -> (u32, u32) {
        // Each category gets room for its bars and for the longest category label (about 8 px
        // a character at the axis font), so neighbouring labels do not overlap.
        let longest = self.categories.iter().map(|c| c.chars().count()).max();
        let per_category = (40 * self.series.len().max(1)).max(8 * longest.unwrap_or(0) + 16);
        let width = 160 + per_category * self.categories.len().max(1);
        (width.clamp(640, 2000) as u32, 440)
    }

    fn draw_on<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let n = self.categories.len().max(1);
        let (y0, y1) = self.y_range();
        let mut chart = frame(area)
            .caption(&self.labels.title, font(22.0))
            .build_cartesian_2d(Categories(n), y0..y1)
            .map_err(drawing)?;
        let names = &self.categories;
        let label = |x: &f64| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                names.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        };
        axes(&mut chart, &self.labels, &label, Grid::Y)?;
        let k = self.series.len().max(1) as f64;
        let group = 0.8;
        let bar = group / k;
        for (s, series) in self.series.iter().enumerate() {
            let c = colour(s);
            let left = |i: usize| i as f64 - group / 2.0 + s as f64 * bar;
            let bars = series
                .values
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite());
            chart
                .draw_series(bars.clone().map(|(i, &v)| {
                    Rectangle::new([(left(i), 0.0), (left(i) + bar * 0.92, v)], c.filled())
                }))
                .map_err(drawing)?
                .label(&series.name)
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], c.filled()));
            if let Some(errors) = &series.errors {
                // A whisker from low to high with caps (plotters' ErrorBar also draws a dot).
                let cap = bar * 0.2;
                let whiskers = bars.clone().filter_map(|(i, _)| {
                    let &(lo, hi) = errors
                        .get(i)
                        .filter(|e| e.0.is_finite() && e.1.is_finite())?;
                    let x = left(i) + bar * 0.46;
                    Some([
                        vec![(x, lo), (x, hi)],
                        vec![(x - cap, lo), (x + cap, lo)],
                        vec![(x - cap, hi), (x + cap, hi)],
                    ])
                });
                let lines = whiskers
                    .flatten()
                    .map(|p| PathElement::new(p, BLACK.stroke_width(2)));
                chart.draw_series(lines).map_err(drawing)?;
            }
            let values = bars.map(|(i, &v)| {
                let top = series
                    .errors
                    .as_ref()
                    .and_then(|e| e.get(i))
                    .map_or(v, |e| e.1.max(v));
                let x = left(i) + bar * 0.46;
                let pos = plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Bottom,
                );
                Text::new(
                    format!("{v:.2}"),
                    (x, top + (y1 - y0) * 0.015),
                    font(12.0).pos(pos),
                )
            });
            chart.draw_series(values).map_err(drawing)?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::super::tests::pixel;
    use super::*;

    fn chart() -> BarChart {
        BarChart {
            labels: Labels::new("Expected lifts", "policy", "per episode"),
            categories: vec!["optimal".into(), "single".into()],
            series: vec![BarSeries {
                name: "lifts".into(),
                values: vec![2.0, 8.0],
                errors: Some(vec![(1.5, 2.5), (7.0, 9.0)]),
            }],
        }
    }

    /// Rows (from the top) of the first bar-coloured pixel in column `x`.
    fn bar_top(rgb: &[u8], w: u32, h: u32, x: u32) -> Option<u32> {
        let c = colour(0);
        (0..h).find(|&y| pixel(rgb, w, x, y) == [c.0, c.1, c.2])
    }

    #[test]
    fn taller_values_draw_taller_bars() {
        let c = chart();
        let (w, h) = c.size();
        let rgb = c.to_rgb().unwrap();
        // Bars are centred on their category: find a bar column in each half of the plot.
        let cols: Vec<u32> = (0..w)
            .filter(|&x| bar_top(&rgb, w, h, x).is_some())
            .collect();
        let first = cols.iter().copied().find(|&x| x < w / 2).unwrap();
        let last = cols.iter().copied().rev().find(|&x| x > w / 2).unwrap();
        let (t1, t2) = (
            bar_top(&rgb, w, h, first).unwrap(),
            bar_top(&rgb, w, h, last).unwrap(),
        );
        assert!(t2 < t1, "8 should reach higher than 2: rows {t2} vs {t1}");
    }

    #[test]
    fn svg_keeps_the_labels_as_written() {
        let svg = chart().to_svg().unwrap();
        for t in ["Expected lifts", "per episode", "optimal", "lifts", "8.00"] {
            assert!(svg.contains(t), "{t} missing");
        }
        assert!(svg.contains("sans-serif"));
    }

    #[test]
    fn the_y_range_holds_error_bars_and_negative_values() {
        let mut c = chart();
        assert!(c.y_range().1 >= 9.0);
        c.series[0].values[0] = -3.0;
        c.series[0].errors = None;
        let (lo, hi) = c.y_range();
        assert!(lo <= -3.0 && hi >= 8.0, "{lo} {hi}");
    }

    #[test]
    fn png_has_the_chart_size() {
        let c = chart();
        let png = c.to_png().unwrap();
        let dec = png::Decoder::new(std::io::Cursor::new(png));
        let reader = dec.read_info().unwrap();
        assert_eq!((reader.info().width, reader.info().height), c.size());
    }
}
