//! Fig. 5-style PNG plots of an episode: the user's commanded and the executed angular speed
//! over time (the distance blender's executed speed as a second line), the traversal phases
//! shaded, and β below. Plotting is plotters' (bitmap backend); the few labels are drawn with
//! the renderer's built-in bitmap font, so no system font is needed.

use std::path::Path;

use plotters::prelude::*;

use super::episode::Trace;
use crate::render::font;
use crate::scene::TaskPhase;

/// Plot size, pixels.
pub const PLOT_W: u32 = 960;
pub const PLOT_H: u32 = 540;

const PHASE_SHADES: [RGBColor; 3] = [
    RGBColor(236, 240, 246),
    RGBColor(222, 228, 238),
    RGBColor(206, 214, 230),
];
const USER: RGBColor = RGBColor(120, 160, 230);
const EXEC: RGBColor = RGBColor(30, 30, 30);
const DIST: RGBColor = RGBColor(30, 160, 70);
const BETA: RGBColor = RGBColor(200, 90, 30);

/// Draws `s` with the renderer's bitmap font into an RGB buffer `w` pixels wide, at (x, y),
/// `scale` pixels per font pixel (clipped to the buffer).
pub(crate) fn text(
    buf: &mut [u8],
    w: u32,
    x: usize,
    y: usize,
    s: &str,
    scale: usize,
    rgb: [u8; 3],
) {
    for (i, c) in s.chars().enumerate() {
        let rows = font::glyph(c);
        for (gy, row) in rows.iter().enumerate() {
            for gx in 0..font::GLYPH_W {
                if row & (1 << (font::GLYPH_W - 1 - gx)) != 0 {
                    for dy in 0..scale {
                        for dx in 0..scale {
                            let px = x + (i * font::ADVANCE + gx) * scale + dx;
                            let py = y + gy * scale + dy;
                            if px < w as usize && py * (w as usize) + px < buf.len() / 3 {
                                let o = (py * w as usize + px) * 3;
                                buf[o..o + 3].copy_from_slice(&rgb);
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Draws one episode (`variance`) with the distance blender's executed ω as a second line.
pub fn fig5(
    path: &Path,
    title: &str,
    variance: &Trace,
    distance: Option<&Trace>,
) -> std::io::Result<()> {
    let (w, h) = (PLOT_W, PLOT_H);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let t_max = variance
        .t
        .last()
        .copied()
        .unwrap_or(1.0)
        .max(distance.and_then(|d| d.t.last().copied()).unwrap_or(0.0))
        .max(1.0);
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let (upper, lower) = root.split_vertically(h * 2 / 3);
        let err = |e: DrawingAreaErrorKind<_>| std::io::Error::other(e.to_string());
        let mut top = ChartBuilder::on(&upper)
            .margin(30)
            .build_cartesian_2d(0f32..t_max, -1.4f32..1.4f32)
            .map_err(err)?;
        // Phases shaded.
        let mut start = 0usize;
        for i in 1..=variance.t.len() {
            if i == variance.t.len() || variance.phase[i] != variance.phase[start] {
                if let Some(p) = variance.phase[start] {
                    let shade = PHASE_SHADES[p as usize];
                    top.draw_series(std::iter::once(Rectangle::new(
                        [(variance.t[start], -1.4), (variance.t[i - 1], 1.4)],
                        shade.filled(),
                    )))
                    .map_err(err)?;
                }
                start = i;
            }
        }
        top.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 0.0), (t_max, 0.0)],
            BLACK.mix(0.3),
        )))
        .map_err(err)?;
        top.draw_series(LineSeries::new(
            variance
                .t
                .iter()
                .copied()
                .zip(variance.user_omega.iter().copied()),
            USER.stroke_width(2),
        ))
        .map_err(err)?;
        if let Some(d) = distance {
            top.draw_series(LineSeries::new(
                d.t.iter().copied().zip(d.exec_omega.iter().copied()),
                DIST.stroke_width(2),
            ))
            .map_err(err)?;
        }
        top.draw_series(LineSeries::new(
            variance
                .t
                .iter()
                .copied()
                .zip(variance.exec_omega.iter().copied()),
            EXEC.stroke_width(2),
        ))
        .map_err(err)?;
        let mut bottom = ChartBuilder::on(&lower)
            .margin(30)
            .build_cartesian_2d(0f32..t_max, 0f32..1.05f32)
            .map_err(err)?;
        bottom
            .draw_series(LineSeries::new(
                variance
                    .t
                    .iter()
                    .copied()
                    .zip(variance.beta.iter().copied())
                    .filter(|(_, b)| b.is_finite()),
                BETA.stroke_width(2),
            ))
            .map_err(err)?;
        bottom
            .draw_series(std::iter::once(PathElement::new(
                vec![
                    (0.0, 0.0),
                    (t_max, 0.0),
                    (t_max, 1.0),
                    (0.0, 1.0),
                    (0.0, 0.0),
                ],
                BLACK.mix(0.4),
            )))
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    text(&mut buf, w, 30, 8, title, 2, [0, 0, 0]);
    text(
        &mut buf,
        w,
        30,
        30,
        "OMEGA RAD/S: USER (BLUE)  VARIANCE EXECUTED (BLACK)  DISTANCE EXECUTED (GREEN)",
        1,
        [60, 60, 60],
    );
    text(
        &mut buf,
        w,
        30,
        42,
        &format!(
            "SHADES: {} {} {}  T 0-{t_max:.0} S  Y -1.4..1.4",
            TaskPhase::Approach.name(),
            TaskPhase::Entry.name(),
            TaskPhase::Exit.name()
        ),
        1,
        [60, 60, 60],
    );
    text(
        &mut buf,
        w,
        30,
        (h * 2 / 3 + 10) as usize,
        "BETA (0-1) OF THE VARIANCE BLENDER",
        1,
        [60, 60, 60],
    );
    write_rgb_png(path, w, h, &buf)
}

/// One blender's curve on the frontier plot: its name, colour and (colliding-episode rate,
/// mean authority, parameter) per setting.
pub struct FrontierSeries {
    pub name: String,
    pub color: [u8; 3],
    pub points: Vec<(f32, f32, f32)>,
}

/// The equal-safety frontier: mean authority (y) against the rate of episodes colliding
/// while blending (x), one polyline per blender over its settings, as PNG.
pub fn frontier(path: &Path, title: &str, series: &[FrontierSeries]) -> std::io::Result<()> {
    let (w, h) = (PLOT_W, PLOT_H);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let x_max = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .fold(0.1f32, f32::max)
        * 1.1;
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| std::io::Error::other(e.to_string());
        let mut chart = ChartBuilder::on(&root)
            .margin(60)
            .build_cartesian_2d(-0.02f32..x_max, 0f32..1.05f32)
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![
                    (0.0, 0.0),
                    (x_max, 0.0),
                    (x_max, 1.0),
                    (0.0, 1.0),
                    (0.0, 0.0),
                ],
                BLACK.mix(0.4),
            )))
            .map_err(err)?;
        for s in series {
            let c = RGBColor(s.color[0], s.color[1], s.color[2]);
            let mut pts = s.points.clone();
            pts.sort_by(|a, b| a.2.total_cmp(&b.2));
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|p| (p.0, p.1)),
                    c.stroke_width(2),
                ))
                .map_err(err)?;
            chart
                .draw_series(pts.iter().map(|p| Circle::new((p.0, p.1), 5, c.filled())))
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    text(&mut buf, w, 60, 12, title, 2, [0, 0, 0]);
    text(
        &mut buf,
        w,
        60,
        36,
        &format!(
            "X: SHARE OF EPISODES COLLIDING WHILE BLENDING 0-{x_max:.2}   Y: MEAN AUTHORITY 0-1"
        ),
        1,
        [60, 60, 60],
    );
    for (i, s) in series.iter().enumerate() {
        text(
            &mut buf,
            w,
            60 + 220 * i,
            (h - 40) as usize,
            &s.name.to_uppercase(),
            2,
            s.color,
        );
    }
    write_rgb_png(path, w, h, &buf)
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
