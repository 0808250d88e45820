//! Grouped bar charts written as SVG (vector, with text) and PNG (own small rasteriser with a
//! bitmap font), e.g. lifts and transfers per policy. Reusable by every report.

use super::font::glyph;
use anyhow::Context as _;
use std::fmt::Write as _;
use std::path::Path;

/// One series of bars (one colour), with optional error half-widths.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend name.
    pub name: String,
    /// One value per category.
    pub values: Vec<f64>,
    /// Optional (low, high) error bar ends per category.
    pub errors: Option<Vec<(f64, f64)>>,
}

/// A grouped bar chart: categories along x, one bar per series in each group.
#[derive(Debug, Clone, PartialEq)]
pub struct BarChart {
    /// Title above the plot.
    pub title: String,
    /// Label of the y axis.
    pub y_label: String,
    /// Group labels along x.
    pub categories: Vec<String>,
    /// The series.
    pub series: Vec<Series>,
}

const W: u32 = 640;
const H: u32 = 400;
const LEFT: f64 = 70.0;
const RIGHT: f64 = 20.0;
const TOP: f64 = 50.0;
const BOTTOM: f64 = 50.0;
const COLOURS: [[u8; 3]; 6] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
];

/// Geometry shared by the SVG and PNG renderers.
struct Layout {
    y_max: f64,
    ticks: Vec<f64>,
}

impl BarChart {
    fn layout(&self) -> Layout {
        let mut max: f64 = 0.0;
        for s in &self.series {
            for (i, v) in s.values.iter().enumerate() {
                let hi = s
                    .errors
                    .as_ref()
                    .and_then(|e| e.get(i))
                    .map_or(*v, |e| e.1.max(*v));
                if hi.is_finite() {
                    max = max.max(hi);
                }
            }
        }
        let step = nice_step(if max > 0.0 { max } else { 1.0 } / 5.0);
        let top = (max / step).ceil().max(1.0) * step;
        let ticks = (0..=((top / step).round() as usize))
            .map(|i| i as f64 * step)
            .collect();
        Layout { y_max: top, ticks }
    }

    fn y_px(&self, l: &Layout, v: f64) -> f64 {
        let plot_h = f64::from(H) - TOP - BOTTOM;
        f64::from(H) - BOTTOM - (v.clamp(0.0, l.y_max) / l.y_max) * plot_h
    }

    /// (x, width) of bar `j` in group `i`.
    fn bar_x(&self, i: usize, j: usize) -> (f64, f64) {
        let plot_w = f64::from(W) - LEFT - RIGHT;
        let group = plot_w / self.categories.len().max(1) as f64;
        let bars = self.series.len().max(1) as f64;
        let bw = group * 0.8 / bars;
        (LEFT + group * i as f64 + group * 0.1 + bw * j as f64, bw)
    }

    /// The chart as an SVG document.
    #[must_use]
    pub fn to_svg(&self) -> String {
        let l = self.layout();
        let mut s = String::new();
        let _ = write!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12"><rect width="100%" height="100%" fill="white"/>"#
        );
        let _ = write!(
            s,
            r#"<text x="{}" y="28" font-size="16" text-anchor="middle">{}</text>"#,
            W / 2,
            esc(&self.title)
        );
        for t in &l.ticks {
            let y = self.y_px(&l, *t);
            let _ = write!(
                s,
                r##"<line x1="{LEFT}" x2="{}" y1="{y:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" text-anchor="end">{}</text>"##,
                f64::from(W) - RIGHT,
                LEFT - 6.0,
                y + 4.0,
                fmt_tick(*t)
            );
        }
        let _ = write!(
            s,
            r#"<text transform="translate(16,{}) rotate(-90)" text-anchor="middle">{}</text>"#,
            H / 2,
            esc(&self.y_label)
        );
        for (j, ser) in self.series.iter().enumerate() {
            let c = COLOURS[j % COLOURS.len()];
            for (i, v) in ser.values.iter().enumerate().take(self.categories.len()) {
                let (x, bw) = self.bar_x(i, j);
                let y = self.y_px(&l, *v);
                let _ = write!(
                    s,
                    r#"<rect x="{x:.1}" y="{y:.1}" width="{bw:.1}" height="{:.1}" fill="rgb({},{},{})"/>"#,
                    f64::from(H) - BOTTOM - y,
                    c[0],
                    c[1],
                    c[2]
                );
                let _ = write!(
                    s,
                    r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="10">{}</text>"#,
                    x + bw / 2.0,
                    y - 3.0,
                    fmt_tick(*v)
                );
                if let Some((lo, hi)) = ser.errors.as_ref().and_then(|e| e.get(i)) {
                    let xm = x + bw / 2.0;
                    let _ = write!(
                        s,
                        r#"<line x1="{xm:.1}" x2="{xm:.1}" y1="{:.1}" y2="{:.1}" stroke="black"/>"#,
                        self.y_px(&l, *lo),
                        self.y_px(&l, *hi)
                    );
                }
            }
            let lx = LEFT + 10.0 + 130.0 * j as f64;
            let _ = write!(
                s,
                r#"<rect x="{lx}" y="36" width="10" height="10" fill="rgb({},{},{})"/><text x="{}" y="45">{}</text>"#,
                c[0],
                c[1],
                c[2],
                lx + 14.0,
                esc(&ser.name)
            );
        }
        for (i, cat) in self.categories.iter().enumerate() {
            let (x0, _) = self.bar_x(i, 0);
            let (x1, bw) = self.bar_x(i, self.series.len().saturating_sub(1));
            let _ = write!(
                s,
                r#"<text x="{:.1}" y="{}" text-anchor="middle">{}</text>"#,
                (x0 + x1 + bw) / 2.0,
                H - 30,
                esc(cat)
            );
        }
        let _ = write!(
            s,
            r#"<line x1="{LEFT}" x2="{LEFT}" y1="{TOP}" y2="{}" stroke="black"/><line x1="{LEFT}" x2="{}" y1="{}" y2="{}" stroke="black"/></svg>"#,
            f64::from(H) - BOTTOM,
            f64::from(W) - RIGHT,
            f64::from(H) - BOTTOM,
            f64::from(H) - BOTTOM
        );
        s.push('\n');
        s
    }

    /// The chart as an RGB canvas.
    #[must_use]
    pub fn raster(&self) -> Canvas {
        let l = self.layout();
        let mut c = Canvas::new(W, H);
        let grey = [221, 221, 221];
        let black = [0, 0, 0];
        let text_w = |t: &str, scale: u32| (t.chars().count() as u32 * 6 * scale) as f64;
        let title_scale = if text_w(&self.title, 2) <= f64::from(W) - 20.0 {
            2
        } else {
            1
        };
        c.text(
            (f64::from(W) - text_w(&self.title, title_scale)) / 2.0,
            14.0,
            &self.title,
            title_scale,
            black,
        );
        for t in &l.ticks {
            let y = self.y_px(&l, *t);
            c.fill_rect(LEFT, y, f64::from(W) - RIGHT - LEFT, 1.0, grey);
            let label = fmt_tick(*t);
            c.text(LEFT - 6.0 - text_w(&label, 1), y - 3.0, &label, 1, black);
        }
        for (j, ser) in self.series.iter().enumerate() {
            let col = COLOURS[j % COLOURS.len()];
            for (i, v) in ser.values.iter().enumerate().take(self.categories.len()) {
                let (x, bw) = self.bar_x(i, j);
                let y = self.y_px(&l, *v);
                c.fill_rect(x, y, bw, f64::from(H) - BOTTOM - y, col);
                let label = fmt_tick(*v);
                c.text(
                    x + (bw - text_w(&label, 1)) / 2.0,
                    y - 10.0,
                    &label,
                    1,
                    black,
                );
                if let Some((lo, hi)) = ser.errors.as_ref().and_then(|e| e.get(i)) {
                    let (ylo, yhi) = (self.y_px(&l, *lo), self.y_px(&l, *hi));
                    c.fill_rect(x + bw / 2.0, yhi, 1.0, ylo - yhi, black);
                }
            }
            let lx = LEFT + 10.0 + 130.0 * j as f64;
            c.fill_rect(lx, 36.0, 10.0, 10.0, col);
            c.text(lx + 14.0, 37.0, &ser.name, 1, black);
        }
        for (i, cat) in self.categories.iter().enumerate() {
            let (x0, _) = self.bar_x(i, 0);
            let (x1, bw) = self.bar_x(i, self.series.len().saturating_sub(1));
            c.text(
                (x0 + x1 + bw - text_w(cat, 1)) / 2.0,
                f64::from(H) - 40.0,
                cat,
                1,
                black,
            );
        }
        c.fill_rect(LEFT, TOP, 1.0, f64::from(H) - BOTTOM - TOP, black);
        c.fill_rect(
            LEFT,
            f64::from(H) - BOTTOM,
            f64::from(W) - RIGHT - LEFT,
            1.0,
            black,
        );
        c
    }

    /// Writes `<stem>.svg` and `<stem>.png` (each atomically).
    pub fn write(&self, stem: &Path) -> anyhow::Result<()> {
        super::write_atomic(&stem.with_extension("svg"), self.to_svg().as_bytes())?;
        super::write_atomic(&stem.with_extension("png"), &self.raster().to_png()?)?;
        Ok(())
    }
}

/// An RGB image with simple drawing operations.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Canvas {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major RGB bytes.
    pub rgb: Vec<u8>,
}

impl Canvas {
    /// A white canvas.
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            rgb: vec![255; width as usize * height as usize * 3],
        }
    }
    /// The colour at (x, y).
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 3]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y as usize * self.width as usize + x as usize) * 3;
        Some([self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]])
    }
    /// Fills a rectangle: every pixel the rectangle [x, x + w) x [y, y + h) touches (floor of
    /// the start, ceil of the end, so thin lines never vanish), at least one pixel wide and high;
    /// clipped to the canvas; non-finite input draws nothing.
    pub fn fill_rect(&mut self, x: f64, y: f64, w: f64, h: f64, c: [u8; 3]) {
        if !(x.is_finite() && y.is_finite() && w.is_finite() && h.is_finite()) {
            return;
        }
        let clampx = |v: f64| v.clamp(0.0, f64::from(self.width)) as usize;
        let clampy = |v: f64| v.clamp(0.0, f64::from(self.height)) as usize;
        let (x0, x1) = (clampx(x.floor()), clampx((x + w.max(1.0)).ceil()));
        let (y0, y1) = (clampy(y.floor()), clampy((y + h.max(1.0)).ceil()));
        for yy in y0..y1 {
            for xx in x0..x1 {
                let i = (yy * self.width as usize + xx) * 3;
                self.rgb[i..i + 3].copy_from_slice(&c);
            }
        }
    }
    /// Draws `text` in the 5x7 bitmap font, top-left at (x, y), `scale` pixels per dot.
    pub fn text(&mut self, x: f64, y: f64, text: &str, scale: u32, c: [u8; 3]) {
        let s = f64::from(scale);
        // Whole-pixel origin: dots at fractional positions would touch two pixels each.
        let (x, y) = (x.round(), y.round());
        for (n, ch) in text.chars().enumerate() {
            let gx = x + n as f64 * 6.0 * s;
            for (r, row) in glyph(ch).iter().enumerate() {
                for (col, b) in row.bytes().enumerate() {
                    if b == b'#' {
                        self.fill_rect(gx + col as f64 * s, y + r as f64 * s, s, s, c);
                    }
                }
            }
        }
    }
    /// PNG bytes (8-bit RGB).
    pub fn to_png(&self) -> anyhow::Result<Vec<u8>> {
        let mut out = Vec::new();
        let mut enc = png::Encoder::new(&mut out, self.width, self.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().context("PNG header")?;
        w.write_image_data(&self.rgb).context("PNG data")?;
        w.finish().context("PNG end")?;
        Ok(out)
    }
}

fn nice_step(raw: f64) -> f64 {
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let nice = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

fn fmt_tick(v: f64) -> String {
    if !v.is_finite() {
        "inf".into()
    } else if (v.fract() == 0.0 && v.abs() < 1e9) || v.abs() >= 100.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.2}")
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn chart() -> BarChart {
        BarChart {
            title: "Lifts".into(),
            y_label: "count".into(),
            categories: vec!["optimal".into(), "naive".into()],
            series: vec![
                Series {
                    name: "lifts".into(),
                    values: vec![4.0, 5.0],
                    errors: Some(vec![(3.9, 4.1), (4.8, 5.2)]),
                },
                Series {
                    name: "transfers".into(),
                    values: vec![3.5, 4.0],
                    errors: None,
                },
            ],
        }
    }

    #[test]
    fn svg_has_one_rect_per_bar_and_the_labels() {
        let svg = chart().to_svg();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains(">optimal<") && svg.contains(">transfers<"));
        // background + 4 bars + 2 legend swatches
        assert_eq!(svg.matches("<rect").count(), 7);
    }

    #[test]
    fn png_bars_are_coloured_where_expected() {
        let c = chart();
        let r = c.raster();
        let l = c.layout();
        let (x, bw) = c.bar_x(1, 0);
        let y = c.y_px(&l, 2.0);
        assert_eq!(
            r.pixel((x + bw / 2.0 + 3.0) as u32, y as u32),
            Some(COLOURS[0])
        );
        let png = r.to_png().unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }

    #[test]
    fn nice_steps() {
        assert_eq!(nice_step(0.9), 1.0);
        assert_eq!(nice_step(1.3), 2.0);
        assert_eq!(nice_step(31.0), 50.0);
    }
}
