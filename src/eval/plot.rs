//! The evaluation's plots: Fig. 5-style time series of an episode (the user's commanded and
//! the executed angular speed, the distance blender's executed speed as a second line, the
//! traversal phases shaded and named at the foot of each band, β below), the equal-safety frontier and the learning
//! curve. Each is drawn in the style of [`super::figure`] and written as PNG with an SVG
//! beside it.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::episode::Trace;
use super::figure::{self, Figure, Msg};
use crate::scene::TaskPhase;

/// Plot size, pixels.
pub const PLOT_W: u32 = 1100;
pub const PLOT_H: u32 = 720;

/// The runs of finite values of `v` over `t`, as polylines (a NaN breaks the line).
fn finite_runs(t: &[f32], v: &[f32]) -> Vec<Vec<(f32, f32)>> {
    let mut out: Vec<Vec<(f32, f32)>> = Vec::new();
    let mut cur = Vec::new();
    for (&t, &v) in t.iter().zip(v) {
        if v.is_finite() {
            cur.push((t, v));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Draws `runs` as one labelled series (the legend entry once).
fn draw_runs<DB: DrawingBackend>(
    chart: &mut figure::Chart<'_, DB>,
    runs: Vec<Vec<(f32, f32)>>,
    color: RGBColor,
    name: &str,
) -> Result<(), String> {
    for (i, run) in runs.into_iter().enumerate() {
        let s = chart
            .draw_series(LineSeries::new(run, color.stroke_width(figure::LINE_PX)))
            .msg()?;
        if i == 0 {
            s.label(name).legend(figure::line_key(color));
        }
    }
    Ok(())
}

/// The phase intervals of a trace: (phase, first t, last t).
pub fn phase_spans(trace: &Trace) -> Vec<(TaskPhase, f32, f32)> {
    let mut out = Vec::new();
    let mut start = 0usize;
    for i in 1..=trace.t.len() {
        if i == trace.t.len() || trace.phase[i] != trace.phase[start] {
            if let Some(p) = trace.phase[start] {
                let end = trace.t[(i).min(trace.t.len() - 1)];
                out.push((p, trace.t[start], end));
            }
            start = i;
        }
    }
    out
}

/// Fig. 5 of one episode.
pub struct Fig5<'a> {
    /// The title.
    pub title: &'a str,
    /// The variance blender's episode.
    pub variance: &'a Trace,
    /// The distance blender's episode with the same scene, user and start, if run.
    pub distance: Option<&'a Trace>,
}

impl Figure for Fig5<'_> {
    fn size(&self) -> (u32, u32) {
        (PLOT_W, PLOT_H)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (variance, distance) = (self.variance, self.distance);
        let t_max = variance
            .t
            .last()
            .copied()
            .unwrap_or(1.0)
            .max(distance.and_then(|d| d.t.last().copied()).unwrap_or(0.0))
            .max(1.0);
        let w_max = variance
            .user_omega
            .iter()
            .chain(&variance.exec_omega)
            .chain(distance.map_or(&[][..], |d| &d.exec_omega[..]))
            .filter(|w| w.is_finite())
            .fold(0.5f32, |m, w| m.max(w.abs()))
            * 1.25;
        let root = root.titled(self.title, figure::title()).msg()?;
        let (upper, lower) = root.split_vertically(PLOT_H * 3 / 5);
        // Room above the data for the legend.
        let w_top = w_max * 1.8;
        let mut top = figure::chart(&upper, "", 0f32..t_max, -w_max..w_top)?;
        // The phases shaded and named.
        let spans = phase_spans(variance);
        for &(p, a, b) in &spans {
            top.draw_series(std::iter::once(Rectangle::new(
                [(a, -w_max), (b, w_top)],
                figure::PHASE_SHADES[p as usize].filled(),
            )))
            .msg()?;
        }
        top.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 0.0), (t_max, 0.0)],
            figure::INK.mix(0.3),
        )))
        .msg()?;
        figure::axes(&mut top, "t (s)", "ω (rad/s)")?;
        let name_style = figure::text(figure::NOTE_PX, figure::INK_SOFT).pos(
            plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Bottom,
            ),
        );
        for &(p, a, b) in &spans {
            let (xa, _) = top.backend_coord(&(a, w_max));
            let (xb, _) = top.backend_coord(&(b, w_max));
            if xb - xa >= 40 {
                top.draw_series(std::iter::once(Text::new(
                    p.name().to_string(),
                    ((a + b) * 0.5, -w_max * 0.97),
                    name_style.clone(),
                )))
                .msg()?;
            }
        }
        draw_runs(
            &mut top,
            finite_runs(&variance.t, &variance.user_omega),
            figure::USER,
            "ω user (commanded)",
        )?;
        if let Some(d) = distance {
            draw_runs(
                &mut top,
                finite_runs(&d.t, &d.exec_omega),
                figure::DISTANCE,
                "ω executed, distance blender",
            )?;
        }
        draw_runs(
            &mut top,
            finite_runs(&variance.t, &variance.exec_omega),
            figure::VARIANCE,
            "ω executed, variance blender",
        )?;
        figure::legend(&mut top, SeriesLabelPosition::UpperRight)?;
        let mut bottom = figure::chart(&lower, "", 0f32..t_max, 0f32..1.05f32)?;
        for &(p, a, b) in &spans {
            bottom
                .draw_series(std::iter::once(Rectangle::new(
                    [(a, 0.0), (b, 1.05)],
                    figure::PHASE_SHADES[p as usize].filled(),
                )))
                .msg()?;
        }
        figure::axes(&mut bottom, "t (s)", "β (variance blender)")?;
        draw_runs(
            &mut bottom,
            finite_runs(&variance.t, &variance.beta),
            figure::ACCENT,
            "β, variance blender",
        )?;
        Ok(())
    }
}

/// Draws one episode (`variance`) with the distance blender's executed ω as a second line,
/// and writes it as `path` (PNG) and the SVG beside it; returns both paths.
pub fn fig5(
    path: &Path,
    title: &str,
    variance: &Trace,
    distance: Option<&Trace>,
) -> std::io::Result<[PathBuf; 2]> {
    figure::write(
        &Fig5 {
            title,
            variance,
            distance,
        },
        path,
    )
}

/// One blender's curve on the frontier plot: its name, colour and (colliding-episode rate,
/// mean authority, parameter) per setting.
pub struct FrontierSeries {
    pub name: String,
    pub color: [u8; 3],
    pub points: Vec<(f32, f32, f32)>,
}

/// The equal-safety frontier: mean authority against the share of episodes colliding while
/// blending, one polyline per blender over its settings, each point named by its parameter
/// (the σ multiplier of variance and constant-σ, the distance blender's gain).
pub struct Frontier<'a> {
    /// The title.
    pub title: &'a str,
    /// One per blender.
    pub series: &'a [FrontierSeries],
}

impl Figure for Frontier<'_> {
    fn size(&self) -> (u32, u32) {
        (PLOT_W, PLOT_H)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let x_max = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .fold(0.1f32, f32::max)
            * 1.1;
        let root = root.titled(self.title, figure::title()).msg()?;
        let mut chart = figure::chart(&root, "", -0.02f32..x_max, 0f32..1.05f32)?;
        figure::axes(
            &mut chart,
            "share of episodes colliding while blending",
            "mean authority",
        )?;
        for s in self.series {
            let c = RGBColor(s.color[0], s.color[1], s.color[2]);
            let mut pts = s.points.clone();
            pts.sort_by(|a, b| a.2.total_cmp(&b.2));
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|p| (p.0, p.1)),
                    c.stroke_width(figure::LINE_PX),
                ))
                .msg()?
                .label(s.name.as_str())
                .legend(figure::line_key(c));
            chart
                .draw_series(pts.iter().map(|p| Circle::new((p.0, p.1), 5, c.filled())))
                .msg()?;
            chart
                .draw_series(pts.iter().map(|p| {
                    EmptyElement::at((p.0, p.1))
                        + Text::new(
                            figure::tick(p.2),
                            (7, -22),
                            figure::text(figure::NOTE_PX - 2.0, c),
                        )
                }))
                .msg()?;
        }
        // Low authority with many collisions is the corner no setting should reach.
        figure::legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        Ok(())
    }
}

/// Draws the frontier and writes it as `path` (PNG) and the SVG beside it; returns both.
pub fn frontier(
    path: &Path,
    title: &str,
    series: &[FrontierSeries],
) -> std::io::Result<[PathBuf; 2]> {
    figure::write(&Frontier { title, series }, path)
}

/// One point of the learning curve: demonstrations per scene and, over the episodes of the
/// models trained on that many, the success share and the mean authority with their 95 %
/// intervals (estimate, lo, hi).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// Demonstrations per scene.
    pub demos: usize,
    /// Share of episodes that reached the goal without collision.
    pub success: Option<(f32, f32, f32)>,
    /// Mean authority.
    pub authority: Option<(f32, f32, f32)>,
    /// Share of episodes colliding while blending.
    pub colliding: f32,
}

/// One statistic of a curve point: (estimate, lo, hi).
type Stat = fn(&CurvePoint) -> Option<(f32, f32, f32)>;

/// The learning curve (C5): success, authority and colliding share against the number of
/// demonstrations per scene, intervals as whiskers.
pub struct LearningCurve<'a> {
    /// The title.
    pub title: &'a str,
    /// Ascending in `demos`.
    pub points: &'a [CurvePoint],
}

impl Figure for LearningCurve<'_> {
    fn size(&self) -> (u32, u32) {
        (PLOT_W, PLOT_H)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let n_max = self.points.iter().map(|p| p.demos).max().unwrap_or(1) as f32;
        let root = root.titled(self.title, figure::title()).msg()?;
        let mut chart = figure::chart(&root, "", 0f32..n_max + 1.0, 0f32..1.05f32)?;
        figure::axes(&mut chart, "demonstrations per scene", "share / authority")?;
        let series: [(&str, RGBColor, Stat); 3] = [
            ("success (share of episodes)", figure::DISTANCE, |p| {
                p.success
            }),
            ("mean authority", figure::VARIANCE, |p| p.authority),
            ("colliding while blending (share)", figure::ACCENT, |p| {
                Some((p.colliding, p.colliding, p.colliding))
            }),
        ];
        for (name, c, f) in series {
            let pts: Vec<(f32, (f32, f32, f32))> = self
                .points
                .iter()
                .filter_map(|p| f(p).map(|v| (p.demos as f32, v)))
                .collect();
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|(x, v)| (*x, v.0)),
                    c.stroke_width(figure::LINE_PX),
                ))
                .msg()?
                .label(name)
                .legend(figure::line_key(c));
            chart
                .draw_series(
                    pts.iter()
                        .map(|(x, v)| Circle::new((*x, v.0), 5, c.filled())),
                )
                .msg()?;
            chart
                .draw_series(
                    pts.iter().filter(|(_, v)| v.2 > v.1).map(|(x, v)| {
                        ErrorBar::new_vertical(*x, v.1, v.0, v.2, c.stroke_width(2), 10)
                    }),
                )
                .msg()?;
        }
        figure::legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        Ok(())
    }
}

/// Draws the learning curve and writes it as `path` (PNG) and the SVG beside it.
pub fn learning_curve(
    path: &Path,
    title: &str,
    points: &[CurvePoint],
) -> std::io::Result<[PathBuf; 2]> {
    figure::write(&LearningCurve { title, points }, path)
}

/// Encodes an RGB buffer as PNG and writes it atomically.
pub fn write_rgb_png(path: &Path, w: u32, h: u32, buf: &[u8]) -> std::io::Result<()> {
    crate::error::write_atomically(path, &encode_rgb_png(w, h, buf)?)
}

/// Encodes an RGB buffer `w` × `h` as PNG bytes.
pub fn encode_rgb_png(w: u32, h: u32, buf: &[u8]) -> std::io::Result<Vec<u8>> {
    let mut png_bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png_bytes, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(buf)
            .map_err(std::io::Error::other)?;
    }
    Ok(png_bytes)
}
