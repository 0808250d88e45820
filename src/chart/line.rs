//! Line charts: several series over a numeric x axis, each with an optional shaded band (a
//! confidence interval, a min-max range), and labelled vertical markers (e.g. a chosen k).

use super::{
    Chart, DrawResult, Grid, Labels, axes, colour, drawing, font, frame, legend, padded, tick,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::series::LineSeries as Polyline;

/// One line (one colour, one legend entry).
#[derive(Debug, Clone, PartialEq)]
pub struct LineSeries {
    /// Legend name.
    pub name: String,
    /// (x, y) points, drawn in order; non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
    /// Optional (low, high) band per point, shaded in the series' colour.
    pub band: Option<Vec<(f64, f64)>>,
    /// Whether each point gets a dot (useful for few points).
    pub dots: bool,
    /// One point drawn as a large outlined dot in the series' colour (an operating point on a
    /// curve), with no legend entry of its own.
    pub highlight: Option<(f64, f64)>,
}

impl LineSeries {
    /// The finite points paired with their band entries.
    fn banded(&self) -> impl Iterator<Item = (&(f64, f64), &(f64, f64))> + Clone {
        let ok = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
        self.points
            .iter()
            .zip(self.band.iter().flatten())
            .filter(move |(p, _)| ok(p))
    }
}

/// A vertical line at `x` with a label at its top.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Position on the x axis.
    pub x: f64,
    /// Text next to the line.
    pub label: String,
}

/// A line chart.
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart {
    /// The title and the axis titles.
    pub labels: Labels,
    /// The lines.
    pub series: Vec<LineSeries>,
    /// Vertical markers, drawn in dark red.
    pub markers: Vec<Marker>,
    /// Fixed y range; `None` fits the data and bands.
    pub y_range: Option<(f64, f64)>,
}

/// The colour of markers.
pub(crate) const MARKER: RGBColor = RGBColor(178, 24, 43);

fn whole(x: f64) -> bool {
    (x - x.round()).abs() < 1e-9
}

impl LineChart {
    /// Whether every finite x is a whole number (epochs, steps).
    fn counts_on_x(&self) -> bool {
        self.series
            .iter()
            .flat_map(|s| &s.points)
            .all(|p| !p.0.is_finite() || whole(p.0))
    }

    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
        let pts = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().filter(|p| finite(p)));
        let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
        for &(x, y) in pts {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
        for s in &self.series {
            for (_, &(lo, hi)) in s.banded().filter(|(_, b)| finite(b)) {
                (y0, y1) = (y0.min(lo), y1.max(hi));
            }
        }
        for m in self.markers.iter().filter(|m| m.x.is_finite()) {
            (x0, x1) = (x0.min(m.x), x1.max(m.x));
        }
        (
            padded(x0, x1),
            self.y_range.unwrap_or_else(|| padded(y0, y1)),
        )
    }

    /// The plot corner whose box (the outer 45 % of each axis) covers the fewest points, so
    /// the legend hides as little as it can (ties: upper right, upper left, lower left, lower
    /// right). Precision-recall curves, for one, crowd the upper right.
    fn legend_corner(&self, xr: (f64, f64), yr: (f64, f64)) -> SeriesLabelPosition {
        self.legend_corner_covering(xr, yr).0
    }

    /// The y range to draw and the legend's corner: where every corner covers data and the
    /// range is fitted, the top grows by 60 % so the legend sits above the lines, not on them.
    fn legend_place(
        &self,
        xr: (f64, f64),
        (y0, y1): (f64, f64),
    ) -> ((f64, f64), SeriesLabelPosition) {
        let (corner, covered) = self.legend_corner_covering(xr, (y0, y1));
        if covered == 0 || self.y_range.is_some() {
            return ((y0, y1), corner);
        }
        let grown = (y0, y1 + 0.6 * (y1 - y0));
        (grown, self.legend_corner(xr, grown))
    }

    fn legend_corner_covering(
        &self,
        (x0, x1): (f64, f64),
        (y0, y1): (f64, f64),
    ) -> (SeriesLabelPosition, usize) {
        let (w, h) = (0.45 * (x1 - x0), 0.45 * (y1 - y0));
        let corners = [
            (SeriesLabelPosition::UpperRight, true, true),
            (SeriesLabelPosition::UpperLeft, false, true),
            (SeriesLabelPosition::LowerLeft, false, false),
            (SeriesLabelPosition::LowerRight, true, false),
        ];
        let covered = |right: bool, upper: bool| {
            self.series
                .iter()
                .flat_map(|s| &s.points)
                .filter(|&&(x, y)| {
                    let in_x = if right { x >= x1 - w } else { x <= x0 + w };
                    let in_y = if upper { y >= y1 - h } else { y <= y0 + h };
                    in_x && in_y
                })
                .count()
        };
        let mut best = (SeriesLabelPosition::UpperRight, usize::MAX);
        for (corner, right, upper) in corners {
            let n = covered(right, upper);
            if n < best.1 {
                best = (corner, n);
            }
        }
        best
    }
}

impl Chart for LineChart {
    fn labels(&self) -> &Labels {
        &self.labels
    }

    fn draw_on<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let ((x0, x1), fitted) = self.ranges();
        let ((y0, y1), corner) = self.legend_place((x0, x1), fitted);
        let mut chart = frame(area)
            .caption(&self.labels.title, font(22.0))
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(drawing)?;
        // Counts on x (epochs, steps): no ticks between whole numbers.
        let counts = self.counts_on_x();
        let x_tick = |v: &f64| {
            if counts && !whole(*v) {
                String::new()
            } else {
                tick(*v)
            }
        };
        axes(&mut chart, &self.labels, &x_tick, Grid::BOTH)?;
        for (s, series) in self.series.iter().enumerate() {
            let c = colour(s);
            if series.band.is_some() {
                let pairs = series.banded().map(|(p, b)| (p, *b));
                let upper = pairs.clone().map(|(p, b)| (p.0, b.1));
                let lower: Vec<_> = pairs.map(|(p, b)| (p.0, b.0)).collect();
                let outline: Vec<(f64, f64)> = upper
                    .chain(lower.into_iter().rev())
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .collect();
                chart
                    .draw_series(std::iter::once(Polygon::new(outline, c.mix(0.2).filled())))
                    .map_err(drawing)?;
            }
            let pts: Vec<(f64, f64)> = series
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            chart
                .draw_series(Polyline::new(pts.iter().copied(), c.stroke_width(2)))
                .map_err(drawing)?
                .label(&series.name)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(3)));
            if series.dots {
                let dots = pts.iter().map(|&p| Circle::new(p, 4, c.filled()));
                chart.draw_series(dots).map_err(drawing)?;
            }
            if let Some(p) = series
                .highlight
                .filter(|p| p.0.is_finite() && p.1.is_finite())
            {
                let ring = Circle::new(p, 8, BLACK.stroke_width(2));
                chart
                    .draw_series([Circle::new(p, 7, c.filled()), ring])
                    .map_err(drawing)?;
            }
        }
        for m in self.markers.iter().filter(|m| m.x.is_finite()) {
            let line = PathElement::new([(m.x, y0), (m.x, y1)], MARKER.stroke_width(2));
            let text = Text::new(
                format!(" {}", m.label),
                (m.x, y1 - (y1 - y0) * 0.02),
                font(14.0).color(&MARKER),
            );
            chart.draw_series([line]).map_err(drawing)?;
            chart.draw_series([text]).map_err(drawing)?;
        }
        legend(&mut chart, corner)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::super::tests::pixel;
    use super::*;

    fn chart() -> LineChart {
        LineChart {
            labels: Labels::new("Elbow", "clusters k", "scaled to k = 1"),
            series: vec![LineSeries {
                name: "inertia".into(),
                points: vec![(1.0, 1.0), (2.0, 0.3), (3.0, 0.2), (4.0, f64::NAN)],
                band: Some(vec![(0.9, 1.1), (0.2, 0.4), (0.1, 0.3), (0.0, 0.0)]),
                dots: true,
                highlight: None,
            }],
            markers: vec![Marker {
                x: 2.0,
                label: "chosen k = 2".into(),
            }],
            y_range: None,
        }
    }

    #[test]
    fn a_highlighted_point_is_ringed_without_a_legend_entry_of_its_own() {
        let count = |c: &LineChart, want: [u8; 3]| {
            let (w, h) = c.size();
            let rgb = c.to_rgb().unwrap();
            (0..w * h)
                .filter(|&i| pixel(&rgb, w, i % w, i / w) == want)
                .count()
        };
        let mut plain = chart();
        plain.markers.clear();
        let mut ringed = plain.clone();
        ringed.series[0].highlight = Some((2.0, 0.3));
        let black = [BLACK.0, BLACK.1, BLACK.2];
        // The ring adds black pixels; the dot inside it adds the series' colour.
        assert!(count(&ringed, black) > count(&plain, black) + 20);
        let c0 = colour(0);
        let c0 = [c0.0, c0.1, c0.2];
        assert!(count(&ringed, c0) > count(&plain, c0) + 20);
    }

    #[test]
    fn the_marker_is_drawn_at_its_x_and_the_band_is_shaded() {
        let c = chart();
        let (w, h) = c.size();
        let rgb = c.to_rgb().unwrap();
        let red = [MARKER.0, MARKER.1, MARKER.2];
        let cols: Vec<u32> = (0..w)
            .filter(|&x| (0..h).filter(|&y| pixel(&rgb, w, x, y) == red).count() > 100)
            .collect();
        assert!(!cols.is_empty(), "no marker line");
        // x = 2 lies between the plot's ends (1 and 3 after padding): near the middle.
        let mid = cols[0] as f64 / f64::from(w);
        assert!((0.35..0.7).contains(&mid), "{mid}");
        let c0 = colour(0);
        let shade = (0..w * h).any(|i| {
            let p = pixel(&rgb, w, i % w, i / w);
            p != [255, 255, 255] && p != [c0.0, c0.1, c0.2] && p[2] > p[0] && p[0] > 150
        });
        assert!(shade, "no light-blue band");
    }

    #[test]
    fn the_legend_goes_to_the_emptiest_corner() {
        let mut c = chart();
        // A precision-recall curve: high precision across recall, falling at the end.
        c.series[0].points = (0..=20)
            .map(|i| {
                (
                    f64::from(i) / 20.0,
                    1.0 - 0.5 * (f64::from(i) / 20.0).powi(4),
                )
            })
            .collect();
        c.series[0].band = None;
        let corner = c.legend_corner((0.0, 1.0), (0.0, 1.0));
        assert!(
            matches!(corner, SeriesLabelPosition::LowerLeft),
            "{corner:?}"
        );
        // A falling loss curve leaves the upper right empty: the default stays.
        c.series[0].points = (0..=20)
            .map(|i| (f64::from(i), 1.0 / (1.0 + f64::from(i))))
            .collect();
        let corner = c.legend_corner((0.0, 20.0), (0.0, 1.0));
        assert!(
            matches!(corner, SeriesLabelPosition::UpperRight),
            "{corner:?}"
        );
    }

    #[test]
    fn a_legend_with_no_free_corner_gets_headroom_above_the_lines() {
        let mut c = chart();
        // Lines in every corner (learning curves that cross): no corner is free.
        c.series[0].points = vec![(0.0, 0.0), (0.0, 1.0), (1.0, 0.0), (1.0, 1.0)];
        c.series[0].band = None;
        let ((y0, y1), corner) = c.legend_place((0.0, 1.0), (0.0, 1.0));
        assert_eq!(y0, 0.0);
        assert!((y1 - 1.6).abs() < 1e-12, "{y1}");
        assert!(
            matches!(corner, SeriesLabelPosition::UpperRight),
            "{corner:?}"
        );
        // A fixed range is the caller's: it is kept as given.
        c.y_range = Some((0.0, 1.0));
        assert_eq!(c.legend_place((0.0, 1.0), (0.0, 1.0)).0, (0.0, 1.0));
        // A free corner needs no headroom.
        c.y_range = None;
        c.series[0].points = vec![(0.0, 0.0), (1.0, 0.1)];
        assert_eq!(c.legend_place((0.0, 1.0), (0.0, 1.0)).0, (0.0, 1.0));
    }

    #[test]
    fn whole_number_x_values_are_counts() {
        let mut c = chart();
        for s in &mut c.series {
            s.points = vec![(1.0, 0.5), (2.0, 0.4), (f64::NAN, 0.3)];
        }
        assert!(c.counts_on_x());
        c.series[0].points.push((1.5, 0.2));
        assert!(!c.counts_on_x());
    }

    #[test]
    fn non_finite_points_do_not_stretch_the_axes() {
        let ((x0, x1), (y0, y1)) = chart().ranges();
        assert!(x0 > 0.8 && x1 < 3.2, "{x0} {x1}");
        assert!(y0 < 0.1 && y1 > 1.1 && y1 < 1.2, "{y0} {y1}");
    }

    #[test]
    fn svg_keeps_the_labels_as_written() {
        let svg = chart().to_svg().unwrap();
        for t in ["Elbow", "clusters k", "inertia", "chosen k = 2"] {
            assert!(svg.contains(t), "{t} missing");
        }
    }
}
