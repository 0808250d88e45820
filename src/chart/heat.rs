//! Heat maps: a grid of values over two numeric axes with a colour bar (e.g. the AGP of every
//! pre-grasp of one spread).

use super::{Chart, DrawResult, Grid, Labels, axes, drawing, font, frame, tick};
use plotters::coord::Shift;
use plotters::prelude::*;

/// A heat map; cell (row i, column j) sits at (`x_values[j]`, `y_values[i]`).
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    /// The title and the axis titles.
    pub labels: Labels,
    /// Title of the colour bar.
    pub value_label: String,
    /// Cell centres along x, increasing.
    pub x_values: Vec<f64>,
    /// Cell centres along y, increasing (drawn bottom to top).
    pub y_values: Vec<f64>,
    /// `values[i][j]` for row i (y) and column j (x); NaN cells are grey.
    pub values: Vec<Vec<f64>>,
    /// The values the colour scale's ends stand for.
    pub range: (f64, f64),
}

/// Colour of cells without a value.
pub(crate) const MISSING: RGBColor = RGBColor(200, 200, 200);

/// The viridis-like blue -> green -> yellow ramp at `t` in [0, 1]; grey for NaN.
#[must_use]
pub fn viridis(t: f64) -> RGBColor {
    if !t.is_finite() {
        return MISSING;
    }
    const STOPS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let c = |k: usize| (STOPS[i][k] + (STOPS[i + 1][k] - STOPS[i][k]) * f).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// Cell edges around increasing centres: midpoints between neighbours, half a step outside.
fn edges(centres: &[f64]) -> Vec<f64> {
    match centres {
        [] => vec![-0.5, 0.5],
        [c] => vec![c - 0.5, c + 0.5],
        _ => {
            let n = centres.len();
            let mut e = Vec::with_capacity(n + 1);
            e.push(centres[0] - (centres[1] - centres[0]) / 2.0);
            e.extend(centres.windows(2).map(|w| (w[0] + w[1]) / 2.0));
            e.push(centres[n - 1] + (centres[n - 1] - centres[n - 2]) / 2.0);
            e
        }
    }
}

impl HeatMap {
    /// The colour of value `v` on this map's scale.
    #[must_use]
    pub fn colour_of(&self, v: f64) -> RGBColor {
        let (lo, hi) = self.range;
        let span = if hi > lo { hi - lo } else { 1.0 };
        viridis((v - lo) / span)
    }
}

impl Chart for HeatMap {
    fn labels(&self) -> &Labels {
        &self.labels
    }

    fn size(&self) -> (u32, u32) {
        (760, 560)
    }

    fn draw_on<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let area = area
            .titled(&self.labels.title, font(22.0))
            .map_err(drawing)?;
        let (w, _) = area.dim_in_pixel();
        let (main, bar) = area.split_horizontally(w.saturating_sub(130));
        let (xe, ye) = (edges(&self.x_values), edges(&self.y_values));
        let (x0, x1) = (xe[0], xe[xe.len() - 1]);
        let (y0, y1) = (ye[0], ye[ye.len() - 1]);
        let mut chart = frame(&main)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(drawing)?;
        axes(&mut chart, &self.labels, &|v| tick(*v), Grid::NONE)?;
        let (xe, ye) = (&xe, &ye);
        let cells = self.values.iter().enumerate().flat_map(|(i, row)| {
            row.iter().enumerate().filter_map(move |(j, &v)| {
                let (xa, xb) = (*xe.get(j)?, *xe.get(j + 1)?);
                let (ya, yb) = (*ye.get(i)?, *ye.get(i + 1)?);
                Some(Rectangle::new(
                    [(xa, ya), (xb, yb)],
                    self.colour_of(v).filled(),
                ))
            })
        });
        chart.draw_series(cells).map_err(drawing)?;
        let (lo, hi) = self.range;
        let hi = if hi > lo { hi } else { lo + 1.0 };
        let mut scale = ChartBuilder::on(&bar)
            .margin_top(10)
            .margin_bottom(60)
            .margin_right(10)
            .y_label_area_size(0)
            .right_y_label_area_size(60)
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(drawing)?;
        scale
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(&self.value_label)
            .y_label_formatter(&|v| tick(*v))
            .label_style(font(13.0))
            .axis_desc_style(font(15.0))
            .draw()
            .map_err(drawing)?;
        let steps = 100;
        let strip = (0..steps).map(|k| {
            let a = lo + (hi - lo) * f64::from(k) / f64::from(steps);
            let b = lo + (hi - lo) * f64::from(k + 1) / f64::from(steps);
            Rectangle::new([(0.0, a), (1.0, b)], self.colour_of((a + b) / 2.0).filled())
        });
        scale.draw_series(strip).map_err(drawing)?;
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::super::tests::pixel;
    use super::*;

    fn map() -> HeatMap {
        HeatMap {
            labels: Labels::new(
                "AGP, spread 20°",
                "F3 base angle (deg)",
                "F1 = F2 base angle (deg)",
            ),
            value_label: "AGP".into(),
            x_values: vec![0.0, 3.0],
            y_values: vec![30.0, 33.0],
            values: vec![vec![0.0, 1.0], vec![2.0, f64::NAN]],
            range: (0.0, 2.0),
        }
    }

    fn count(rgb: &[u8], w: u32, c: RGBColor) -> usize {
        (0..rgb.len() as u32 / 3)
            .filter(|i| pixel(rgb, w, i % w, i / w) == [c.0, c.1, c.2])
            .count()
    }

    #[test]
    fn cells_take_the_colour_of_their_values() {
        let m = map();
        let (w, _) = m.size();
        let rgb = m.to_rgb().unwrap();
        // Each of the four cells covers a quarter of the plot: tens of thousands of pixels.
        for c in [m.colour_of(0.0), m.colour_of(1.0), MISSING] {
            assert!(count(&rgb, w, c) > 10_000, "{c:?}");
        }
        // The top-left cell (F1=F2 33, F3 0) holds 2.0, the scale's top; it lies above the
        // bottom-left one (30, 0) holding 0.0.
        let top = m.colour_of(2.0);
        let bottom = m.colour_of(0.0);
        let col = (0..w).find(|&x| pixel(&rgb, w, x, 200) == [top.0, top.1, top.2]);
        let x = col.unwrap();
        assert_eq!(pixel(&rgb, w, x, 400), [bottom.0, bottom.1, bottom.2]);
    }

    #[test]
    fn edges_surround_the_centres() {
        assert_eq!(edges(&[0.0, 2.0, 4.0]), vec![-1.0, 1.0, 3.0, 5.0]);
        assert_eq!(edges(&[7.0]), vec![6.5, 7.5]);
        assert_eq!(viridis(f64::NAN), MISSING);
        assert_ne!(viridis(0.0), viridis(1.0));
    }
}
