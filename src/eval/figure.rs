//! The one style of every evaluation figure (Fig. 5 time series, the Fig. 4 σ maps and
//! wedges, the equal-safety frontier, the learning curve), and how a figure is written: as
//! `FILE.png` (plotters' bitmap backend) and `FILE.svg` beside it (plotters' SVG backend,
//! text as `<text>` elements), each atomically.
//!
//! Text is DejaVu Sans, embedded from `assets/fonts/DejaVuSans.ttf` (`include_bytes!`; its
//! licence is beside it) and registered with plotters' `ab_glyph` support under
//! [`FONT_FAMILY`]: no system font is looked up, on any machine. Every figure draws through
//! [`Figure::draw`], generic over the backend, so the PNG and the SVG are the same drawing.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf32;
use plotters::prelude::*;

use crate::error::write_atomically;

/// The TrueType font every figure is drawn with (DejaVu Sans, Bitstream Vera licence: see
/// `assets/fonts/`).
pub const FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// The family name the font is registered under (and the SVG's `font-family`).
pub const FONT_FAMILY: &str = "sans-serif";

/// Title size, pixels.
pub const TITLE_PX: f64 = 24.0;
/// Axis-label (description) size, pixels.
pub const LABEL_PX: f64 = 18.0;
/// Tick-number size, pixels.
pub const TICK_PX: f64 = 15.0;
/// Legend and annotation size, pixels.
pub const NOTE_PX: f64 = 15.0;
/// Width of a data line, pixels.
pub const LINE_PX: u32 = 2;

/// Text and axes.
pub const INK: RGBColor = RGBColor(20, 20, 20);
/// Secondary text (notes, phase names).
pub const INK_SOFT: RGBColor = RGBColor(80, 80, 80);
/// The grid's lines (at the ticks; no finer lines).
pub const GRID_MAIN: RGBColor = RGBColor(210, 210, 210);
/// The user's command.
pub const USER: RGBColor = RGBColor(70, 120, 220);
/// The variance blender (its executed command; its curve on the frontier).
pub const VARIANCE: RGBColor = RGBColor(20, 20, 20);
/// The constant-σ blender.
pub const CONSTANT: RGBColor = RGBColor(210, 100, 20);
/// The distance blender.
pub const DISTANCE: RGBColor = RGBColor(30, 150, 70);
/// β and the second series of a panel.
pub const ACCENT: RGBColor = RGBColor(190, 60, 30);
/// The traversal phases' shades: approach, entry, exit.
pub const PHASE_SHADES: [RGBColor; 3] = [
    RGBColor(238, 242, 248),
    RGBColor(222, 230, 242),
    RGBColor(204, 216, 236),
];

/// Registers the embedded font with plotters (once per process; every draw calls it).
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            // The font is shipped with the crate; a parse failure would surface as a
            // "font unavailable" error when the first text is drawn.
            let _ = plotters::style::register_font(FONT_FAMILY, style, FONT_BYTES);
        }
    });
}

/// The figures' text style at `size` pixels in `color`.
pub fn text(size: f64, color: RGBColor) -> TextStyle<'static> {
    (FONT_FAMILY, size).into_font().color(&color)
}

/// The title style.
pub fn title() -> TextStyle<'static> {
    (FONT_FAMILY, TITLE_PX, FontStyle::Bold)
        .into_font()
        .color(&INK)
}

/// A figure: its size and a drawing generic over the backend, so that the PNG and the SVG
/// are one drawing.
pub trait Figure {
    /// Width and height, pixels.
    fn size(&self) -> (u32, u32);
    /// Draws onto `root` (already filled white, the font registered).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// A figure drawn both ways.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `width × height × 3` bytes, RGB, rows top first.
    pub rgb: Vec<u8>,
    /// The same drawing as SVG.
    pub svg: String,
}

impl Rendered {
    /// The pixel at (x, y), or `None` outside.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 3]> {
        (x < self.width && y < self.height).then(|| {
            let o = ((y * self.width + x) * 3) as usize;
            [self.rgb[o], self.rgb[o + 1], self.rgb[o + 2]]
        })
    }

    /// The bitmap as PNG bytes.
    pub fn encode_png(&self) -> std::io::Result<Vec<u8>> {
        super::plot::encode_rgb_png(self.width, self.height, &self.rgb)
    }

    /// Writes `png` and the SVG beside it ([`svg_path`]), each atomically; returns both
    /// paths, PNG first. Both are encoded before either is written.
    pub fn write(&self, png: &Path) -> std::io::Result<[PathBuf; 2]> {
        let bytes = self.encode_png()?;
        let svg = svg_path(png);
        write_atomically(png, &bytes)?;
        write_atomically(&svg, self.svg.as_bytes())?;
        Ok([png.to_path_buf(), svg])
    }
}

/// The SVG written beside a PNG: the same name, extension `svg`.
pub fn svg_path(png: &Path) -> PathBuf {
    png.with_extension("svg")
}

/// Draws `fig` to a bitmap and to SVG.
pub fn render<F: Figure>(fig: &F) -> Result<Rendered, String> {
    register_font();
    let (width, height) = fig.size();
    let mut rgb = vec![255u8; (width as usize) * (height as usize) * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        root.fill(&WHITE).msg()?;
        fig.draw(&root)?;
        root.present().msg()?;
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).msg()?;
        fig.draw(&root)?;
        root.present().msg()?;
    }
    Ok(Rendered {
        width,
        height,
        rgb,
        svg,
    })
}

/// Draws `fig` and writes it as `png` and the SVG beside it; returns both paths.
pub fn write<F: Figure>(fig: &F, png: &Path) -> std::io::Result<[PathBuf; 2]> {
    render(fig).map_err(std::io::Error::other)?.write(png)
}

/// Errors of plotters as messages.
pub trait Msg<T> {
    /// The error as its message.
    fn msg(self) -> Result<T, String>;
}

impl<T, E: std::fmt::Display> Msg<T> for Result<T, E> {
    fn msg(self) -> Result<T, String> {
        self.map_err(|e| e.to_string())
    }
}

/// A chart of the figures' style on `area`: `caption` on top (none if empty), tick labels
/// left and below, `x` × `y` in data units.
pub type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf32, RangedCoordf32>>;

/// Builds a [`Chart`] on `area`.
pub fn chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    x: Range<f32>,
    y: Range<f32>,
) -> Result<Chart<'a, DB>, String> {
    let mut b = ChartBuilder::on(area);
    b.margin(12)
        .margin_right(28)
        .x_label_area_size(52)
        .y_label_area_size(78);
    if !caption.is_empty() {
        b.caption(caption, text(LABEL_PX, INK));
    }
    b.build_cartesian_2d(x, y).msg()
}

/// Draws the axes of `chart`: ticks with numbers on both axes, a light grid at the ticks, and the axis
/// labels `x_desc` and `y_desc` (with units, e.g. "t (s)").
pub fn axes<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    x_desc: &str,
    y_desc: &str,
) -> Result<(), String> {
    axes_with(chart, x_desc, y_desc, true)
}

/// [`axes`] without the grid (over an image: a map, a colour field).
pub fn axes_only<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    x_desc: &str,
    y_desc: &str,
) -> Result<(), String> {
    axes_with(chart, x_desc, y_desc, false)
}

fn axes_with<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    x_desc: &str,
    y_desc: &str,
    grid: bool,
) -> Result<(), String> {
    let mut mesh = chart.configure_mesh();
    if !grid {
        mesh.disable_mesh();
    }
    mesh.bold_line_style(GRID_MAIN.stroke_width(1))
        .max_light_lines(0)
        .axis_style(INK.stroke_width(1))
        .x_labels(10)
        .y_labels(7)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .label_style(text(TICK_PX, INK))
        .axis_desc_style(text(LABEL_PX, INK))
        .x_desc(x_desc)
        .y_desc(y_desc)
        .draw()
        .msg()
}

/// Draws the legend of `chart`'s labelled series in the corner `at`.
pub fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    at: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(at)
        .label_font(text(NOTE_PX, INK))
        .background_style(WHITE.mix(0.9))
        .border_style(INK_SOFT.stroke_width(1))
        .margin(10)
        .draw()
        .msg()
}

/// A legend key: a short line in `color`.
pub fn line_key(color: RGBColor) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(3))
}

/// A tick number: the shortest of up to three decimals that shows `v` (no "0.30000001").
pub fn tick(v: f32) -> String {
    let v = if v.abs() < 1e-6 { 0.0 } else { v };
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// Draws `s` at pixel `at` of `area` in `style` (anchored at its top-left unless the style
/// says otherwise).
pub fn label<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: &str,
    at: (i32, i32),
    style: &TextStyle<'_>,
) -> Result<(), String> {
    area.draw(&Text::new(s.to_string(), at, style.clone()))
        .msg()
}

#[cfg(test)]
mod tests {
    use super::tick;

    #[test]
    fn ticks_are_short() {
        assert_eq!(tick(0.1 + 0.2), "0.3");
        assert_eq!(tick(1.0 / 3.0), "0.333");
        assert_eq!(tick(-0.0), "0");
        assert_eq!(tick(12.0), "12");
        assert_eq!(tick(-1.25), "-1.25");
    }
}
