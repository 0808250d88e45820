//! Charts for every report, drawn with plotters: [`LineChart`] (several series, optional
//! shaded bands and vertical markers), [`BarChart`] (grouped bars with optional error bars) and
//! [`HeatMap`] (a grid of values with a colour bar). Each is written as `STEM.svg` and
//! `STEM.png` by [`Chart::write`]. Text in PNGs uses DejaVu Sans, embedded in the binary
//! (assets/fonts), so no system font is needed.

mod bar;
mod heat;
mod line;

pub use bar::{BarChart, BarSeries};
pub use heat::{HeatMap, viridis};
pub use line::{LineChart, LineSeries, Marker};

use crate::error::{Error, Result};
use crate::report::write_atomic;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;
use std::path::Path;

/// The font file every PNG's text is drawn with (Bitstream Vera licence, see assets/fonts).
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// The family name charts ask for; also what SVG viewers see as `font-family`.
const FAMILY: &str = "sans-serif";

/// Series colours (the Tableau 10 palette), picked in order.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    // The last two, so the ten series of `mogt train`'s precision-recall chart (five curves,
    // five threshold points) get ten colours.
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The colour of series `i`.
#[must_use]
pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// The title of a chart and the titles of its axes.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Labels {
    /// Title above the plot, also used in error messages.
    pub title: String,
    /// Title of the x axis (may be empty).
    pub x: String,
    /// Title of the y axis.
    pub y: String,
}

impl Labels {
    /// Labels from the title and the two axis titles.
    pub fn new(title: impl Into<String>, x: impl Into<String>, y: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            x: x.into(),
            y: y.into(),
        }
    }
}

/// A chart that can draw itself on any plotters backend.
pub trait Chart {
    /// The title and axis titles.
    fn labels(&self) -> &Labels;
    /// Width and height in pixels (SVG user units); default 720 x 440.
    fn size(&self) -> (u32, u32) {
        (720, 440)
    }
    /// Draws the chart on `area` (already filled white).
    ///
    /// # Errors
    /// The backend's drawing errors, as text.
    fn draw_on<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult;

    /// The chart as SVG text.
    ///
    /// # Errors
    /// [`Error::Chart`] when drawing fails.
    fn to_svg(&self) -> Result<String> {
        let mut text = String::new();
        {
            let area = SVGBackend::with_string(&mut text, self.size()).into_drawing_area();
            render(self, &area)?;
        }
        Ok(text)
    }

    /// The chart as 8-bit RGB pixels, row by row.
    ///
    /// # Errors
    /// [`Error::Chart`] when drawing fails.
    fn to_rgb(&self) -> Result<Vec<u8>> {
        register_font();
        let (w, h) = self.size();
        let mut buf = vec![0u8; w as usize * h as usize * 3];
        {
            let area = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            render(self, &area)?;
        }
        Ok(buf)
    }

    /// The chart as a PNG file's bytes.
    ///
    /// # Errors
    /// [`Error::Chart`] when drawing or encoding fails.
    fn to_png(&self) -> Result<Vec<u8>> {
        let rgb = self.to_rgb()?;
        let (w, h) = self.size();
        let fail = |e: png::EncodingError| chart_err(&self.labels().title, e);
        let mut out = Vec::new();
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(fail)?;
        writer.write_image_data(&rgb).map_err(fail)?;
        writer.finish().map_err(fail)?;
        Ok(out)
    }

    /// Writes `STEM.svg` and `STEM.png`, each atomically.
    ///
    /// # Errors
    /// Drawing, encoding or I/O errors.
    fn write(&self, stem: &Path) -> Result<()> {
        write_atomic(&stem.with_extension("svg"), self.to_svg()?.as_bytes())?;
        write_atomic(&stem.with_extension("png"), &self.to_png()?)
    }
}

/// What [`Chart::draw_on`] returns: drawing errors as text (backends' error types differ).
pub type DrawResult = std::result::Result<(), String>;

/// Converts a plotters error into a [`DrawResult`] error.
pub(crate) fn drawing<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    e.to_string()
}

fn chart_err(title: &str, e: impl std::fmt::Display) -> Error {
    Error::Chart {
        chart: title.to_string(),
        reason: e.to_string(),
    }
}

fn render<C: Chart + ?Sized, DB: DrawingBackend>(
    chart: &C,
    area: &DrawingArea<DB, Shift>,
) -> Result<()> {
    register_font();
    area.fill(&WHITE)
        .map_err(|e| chart_err(&chart.labels().title, e))?;
    chart
        .draw_on(area)
        .map_err(|e| chart_err(&chart.labels().title, e))?;
    area.present()
        .map_err(|e| chart_err(&chart.labels().title, e))
}

/// Registers the embedded font under [`FAMILY`] once per process. Were the file unreadable,
/// every chart with text would fail with [`Error::Chart`]; a unit test checks that it reads.
fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

/// The text style of size `px` in the chart font.
pub(crate) fn font(px: f64) -> TextStyle<'static> {
    (FAMILY, px).into_font().color(&BLACK)
}

/// Which grid lines [`axes`] draws at the ticks.
#[derive(Clone, Copy)]
pub(crate) struct Grid {
    /// Vertical lines at the x ticks.
    pub x: bool,
    /// Horizontal lines at the y ticks.
    pub y: bool,
}

impl Grid {
    /// Lines at the ticks of both axes.
    pub const BOTH: Self = Self { x: true, y: true };
    /// Horizontal lines only (bar charts).
    pub const Y: Self = Self { x: false, y: true };
    /// No grid lines (heat maps).
    pub const NONE: Self = Self { x: false, y: false };
}

/// A chart builder on `area` with the margins and axis-label space every chart uses.
pub(crate) fn frame<'a, 'b, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(area);
    b.margin(12).x_label_area_size(50).y_label_area_size(70);
    b
}

/// Draws the axes with their titles, tick labels (`x_tick` names the x ticks; y ticks are round
/// numbers) and faint grid lines.
pub(crate) fn axes<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    labels: &Labels,
    x_tick: &dyn Fn(&f64) -> String,
    grid: Grid,
) -> DrawResult
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(&labels.x)
        .y_desc(&labels.y)
        .x_label_formatter(x_tick)
        .y_label_formatter(&|v| tick(*v))
        .label_style(font(14.0))
        .axis_desc_style(font(15.0))
        .light_line_style(WHITE)
        .bold_line_style(BLACK.mix(0.12));
    if !grid.x {
        mesh.disable_x_mesh();
    }
    if !grid.y {
        mesh.disable_y_mesh();
    }
    mesh.draw().map_err(drawing)
}

/// Draws the legend of the labelled series in `corner`.
pub(crate) fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    corner: SeriesLabelPosition,
) -> DrawResult {
    chart
        .configure_series_labels()
        .position(corner)
        .label_font(font(14.0))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(drawing)
}

/// A step of 1, 2 or 5 times a power of ten close to `raw`, for round axis ticks.
pub(crate) fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let f = if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    };
    f * p
}

/// A range that holds `lo..=hi` with a margin, never empty.
pub(crate) fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= f64::EPSILON * hi.abs().max(1.0) {
        return (lo - 0.5, hi + 0.5);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// Short tick text: no trailing zeros, at most 3 decimals.
pub(crate) fn tick(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
pub(crate) mod tests {
    use super::*;

    /// The pixel at (x, y) of an RGB buffer `w` wide.
    pub(crate) fn pixel(rgb: &[u8], w: u32, x: u32, y: u32) -> [u8; 3] {
        let i = (y as usize * w as usize + x as usize) * 3;
        [rgb[i], rgb[i + 1], rgb[i + 2]]
    }

    #[test]
    fn the_embedded_font_is_readable_and_case_is_kept() {
        assert!(ab_glyph_readable());
        // Lower- and upper-case text rasterise differently (the old bitmap font upper-cased all).
        let a = text_pixels("mean held");
        let b = text_pixels("MEAN HELD");
        assert!(a.iter().any(|&p| p < 128), "no text drawn");
        assert_ne!(a, b);
    }

    fn ab_glyph_readable() -> bool {
        plotters::style::register_font("probe", FontStyle::Normal, FONT).is_ok()
    }

    fn text_pixels(t: &str) -> Vec<u8> {
        register_font();
        let mut buf = vec![0u8; 200 * 40 * 3];
        {
            let area = BitMapBackend::with_buffer(&mut buf, (200, 40)).into_drawing_area();
            area.fill(&WHITE).unwrap();
            area.draw_text(t, &font(20.0), (5, 10)).unwrap();
            area.present().unwrap();
        }
        buf
    }

    #[test]
    fn ticks_and_ranges_are_round_and_never_empty() {
        assert_eq!(nice_step(0.3), 0.5);
        assert_eq!(nice_step(3.0), 5.0);
        assert_eq!(nice_step(12.0), 20.0);
        assert_eq!(nice_step(f64::NAN), 1.0);
        assert_eq!(tick(2.5000), "2.5");
        assert_eq!(tick(3.0), "3");
        assert_eq!(tick(-0.0001), "0");
        let (lo, hi) = padded(2.0, 2.0);
        assert!(lo < 2.0 && hi > 2.0);
        assert_eq!(padded(f64::NAN, 1.0), (0.0, 1.0));
    }
}
