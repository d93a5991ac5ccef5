//! Scene geometry → coloured triangles in clip space, on the CPU.
//!
//! [`build_vertices`] is the whole frame as a triangle list; [`Canvas`] holds the shape
//! helpers (convex polygons, circles, thick lines, arrows, wedges in world metres; boxes
//! and text in pixels for the HUD). Triangles are drawn in order with alpha blending, so
//! later shapes cover earlier ones.

use glam::{UVec2, Vec2};

use super::font;
use super::{Camera, FrameInput, Rgba, Style};
use crate::perception::costmap::{INSCRIBED, LETHAL, NO_INFORMATION};
use crate::perception::occupancy::CellState;
use crate::scene::{Footprint, SolidKind};
use crate::sensors::ir::IrReading;

/// One vertex: a clip-space position and a colour (plain old data for the GPU's vertex
/// buffer with the `render` feature).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "render", derive(bytemuck::Pod, bytemuck::Zeroable))]
pub struct Vertex {
    pub position: [f32; 2],
    pub color: [f32; 4],
}

/// A triangle list under construction, with the camera that maps world metres and pixels
/// to clip space.
pub struct Canvas {
    pub camera: Camera,
    pub size: UVec2,
    pub vertices: Vec<Vertex>,
}

impl Canvas {
    pub fn new(camera: Camera, size: UVec2) -> Self {
        Self {
            camera,
            size,
            vertices: Vec::new(),
        }
    }

    /// Metres per pixel.
    pub fn mpp(&self) -> f32 {
        self.camera.meters_per_pixel
    }

    fn world_clip(&self, p: Vec2) -> [f32; 2] {
        let half = self.size.as_vec2() * 0.5 * self.camera.meters_per_pixel;
        let d = (p - self.camera.center) / half;
        [d.x, d.y]
    }

    fn pixel_clip(&self, p: Vec2) -> [f32; 2] {
        let s = self.size.as_vec2();
        [p.x / s.x * 2.0 - 1.0, 1.0 - p.y / s.y * 2.0]
    }

    fn push(&mut self, p: [f32; 2], color: Rgba) {
        self.vertices.push(Vertex { position: p, color });
    }

    /// A triangle, world coordinates.
    pub fn triangle(&mut self, a: Vec2, b: Vec2, c: Vec2, color: Rgba) {
        for p in [a, b, c] {
            let q = self.world_clip(p);
            self.push(q, color);
        }
    }

    /// A convex polygon (any winding), world coordinates.
    pub fn polygon(&mut self, pts: &[Vec2], color: Rgba) {
        for i in 1..pts.len().saturating_sub(1) {
            self.triangle(pts[0], pts[i], pts[i + 1], color);
        }
    }

    /// An axis-aligned rectangle, world coordinates.
    pub fn rect(&mut self, min: Vec2, max: Vec2, color: Rgba) {
        self.polygon(
            &[min, Vec2::new(max.x, min.y), max, Vec2::new(min.x, max.y)],
            color,
        );
    }

    /// The cells of a grid window, each in the colour `color_of(storage index)` gives it
    /// (`None`: not drawn), as one rectangle per run of equal colour along a row: the same
    /// pixels as a rectangle per cell, with fewer vertices to build every frame and fewer
    /// tiny quads for a software rasteriser.
    pub fn cell_runs(
        &mut self,
        geometry: &crate::perception::grid::GridGeometry,
        color_of: impl Fn(usize) -> Option<Rgba>,
    ) {
        let (w, h, r) = (
            geometry.size.x as usize,
            geometry.size.y as usize,
            geometry.resolution,
        );
        let origin = geometry.origin();
        for y in 0..h {
            let (y0, y1) = (origin.y + y as f32 * r, origin.y + (y + 1) as f32 * r);
            let mut run: Option<(usize, Rgba)> = None;
            for x in 0..=w {
                let color = if x < w { color_of(y * w + x) } else { None };
                if let Some((start, rc)) = run {
                    if color == Some(rc) {
                        continue;
                    }
                    let (x0, x1) = (origin.x + start as f32 * r, origin.x + x as f32 * r);
                    self.rect(Vec2::new(x0, y0), Vec2::new(x1, y1), rc);
                }
                run = color.map(|c| (x, c));
            }
        }
    }

    /// Squares of `px` pixels centred on `points` (world), one per whole pixel a point's
    /// centre rounds to, none off the canvas: a depth cloud projected to the floor puts many
    /// points on one spot (one per voxel of height), and a software rasteriser pays for
    /// every tiny quad. The picture is the same to within half a pixel.
    pub fn points(&mut self, points: &[Vec2], px: f32, color: Rgba) {
        let (w, h) = (self.size.x as f32, self.size.y as f32);
        let half = px * 0.5;
        let mut keys: Vec<(i32, i32)> = points
            .iter()
            .filter(|q| q.is_finite())
            .map(|q| self.camera.world_to_pixel(*q, self.size).round())
            .filter(|p| p.x >= -half && p.y >= -half && p.x <= w + half && p.y <= h + half)
            .map(|p| (p.x as i32, p.y as i32))
            .collect();
        keys.sort_unstable();
        keys.dedup();
        for (x, y) in keys {
            let c = Vec2::new(x as f32, y as f32);
            self.rect_px(c - half, c + half, color);
        }
    }

    /// A filled circle, world coordinates, with segments enough for a smooth edge.
    pub fn circle(&mut self, center: Vec2, radius: f32, color: Rgba) {
        let r_px = radius / self.mpp();
        let n = ((r_px * 0.8) as usize).clamp(12, 64);
        let pts: Vec<Vec2> = (0..n)
            .map(|i| {
                center + Vec2::from_angle(i as f32 * std::f32::consts::TAU / n as f32) * radius
            })
            .collect();
        self.polygon(&pts, color);
    }

    /// A line segment `width_px` pixels wide, world coordinates.
    pub fn line(&mut self, a: Vec2, b: Vec2, width_px: f32, color: Rgba) {
        let d = b - a;
        if d.length_squared() <= 0.0 || !d.is_finite() {
            return;
        }
        let n = d.normalize().perp() * (width_px * 0.5 * self.mpp());
        self.polygon(&[a - n, b - n, b + n, a + n], color);
    }

    /// The outline of a closed polygon.
    pub fn outline(&mut self, pts: &[Vec2], width_px: f32, color: Rgba) {
        for i in 0..pts.len() {
            self.line(pts[i], pts[(i + 1) % pts.len()], width_px, color);
        }
    }

    /// An arrow from `from` to `to` with a head `head_px` pixels long.
    pub fn arrow(&mut self, from: Vec2, to: Vec2, width_px: f32, head_px: f32, color: Rgba) {
        let d = to - from;
        let len = d.length();
        if len <= 0.0 || !len.is_finite() {
            return;
        }
        let u = d / len;
        let head = (head_px * self.mpp()).min(len * 0.6);
        let base = to - u * head;
        self.line(from, base, width_px, color);
        let w = u.perp() * head * 0.5;
        self.triangle(to, base + w, base - w, color);
    }

    /// A wedge (circular sector) from `apex` with radius `radius`, from heading
    /// `theta - right` to `theta + left`.
    pub fn wedge(
        &mut self,
        apex: Vec2,
        radius: f32,
        theta: f32,
        left: f32,
        right: f32,
        color: Rgba,
    ) {
        let span = left + right;
        if span <= 0.0 || !span.is_finite() {
            return;
        }
        let n = ((span.to_degrees() / 5.0).ceil() as usize).clamp(1, 64);
        for i in 0..n {
            let a0 = theta - right + span * i as f32 / n as f32;
            let a1 = theta - right + span * (i + 1) as f32 / n as f32;
            self.triangle(
                apex,
                apex + Vec2::from_angle(a0) * radius,
                apex + Vec2::from_angle(a1) * radius,
                color,
            );
        }
    }

    /// A box in pixels from the top-left corner.
    pub fn rect_px(&mut self, min: Vec2, max: Vec2, color: Rgba) {
        let (a, b, c, d) = (
            self.pixel_clip(min),
            self.pixel_clip(Vec2::new(max.x, min.y)),
            self.pixel_clip(max),
            self.pixel_clip(Vec2::new(min.x, max.y)),
        );
        for p in [a, b, c, a, c, d] {
            self.push(p, color);
        }
    }

    /// Text in the built-in bitmap font, top-left corner at `at` (pixels), `scale`
    /// pixels per font pixel. Returns the width drawn, pixels.
    pub fn text_px(&mut self, at: Vec2, scale: f32, text: &str, color: Rgba) -> f32 {
        let mut x = at.x;
        for ch in text.chars() {
            let rows = font::glyph(ch);
            for (j, row) in rows.iter().enumerate() {
                for i in 0..font::GLYPH_W {
                    if row & (1 << (font::GLYPH_W - 1 - i)) != 0 {
                        let p = Vec2::new(x + i as f32 * scale, at.y + j as f32 * scale);
                        self.rect_px(p, p + Vec2::splat(scale), color);
                    }
                }
            }
            x += font::ADVANCE as f32 * scale;
        }
        x - at.x
    }
}

/// The colour of an inflated costmap cell: linear from `low` (cost 1) to `high` (253).
pub fn inflated_color(cost: u8, low: Rgba, high: Rgba) -> Rgba {
    let t = (cost.saturating_sub(1) as f32 / (INSCRIBED - 1) as f32).clamp(0.0, 1.0);
    std::array::from_fn(|i| low[i] + (high[i] - low[i]) * t)
}

/// Formats a number for the HUD: `INF` for infinities, `-` for NaN.
fn num(x: f32, decimals: usize) -> String {
    if x.is_nan() {
        "-".into()
    } else if x.is_infinite() {
        if x > 0.0 { "INF".into() } else { "-INF".into() }
    } else {
        format!("{x:.decimals$}")
    }
}

/// The whole frame as a triangle list in clip space (back to front; see the module docs
/// of [`super`] for the layers).
pub fn build_vertices(
    frame: &FrameInput,
    camera: &Camera,
    size: UVec2,
    style: &Style,
) -> Vec<Vertex> {
    let mut c = Canvas::new(*camera, size);
    let pal = &style.palette;

    if style.perception {
        if let Some(g) = &frame.grid {
            c.cell_runs(&g.geometry, |i| {
                (g.cells[i] == CellState::Free).then_some(pal.free)
            });
        }
        if let Some(m) = &frame.costmap {
            c.cell_runs(&m.geometry, |i| match m.costs[i] {
                0 | NO_INFORMATION => None,
                LETHAL => Some(pal.occupied),
                k => Some(inflated_color(k, pal.inflated_low, pal.inflated_high)),
            });
        }
        if let Some(g) = &frame.grid {
            c.cell_runs(&g.geometry, |i| {
                (g.cells[i] == CellState::Occupied).then_some(pal.occupied)
            });
        }
    }

    for solid in &frame.scene.solids {
        let color = match solid.kind {
            SolidKind::Wall => pal.wall,
            SolidKind::Lintel => pal.lintel,
            SolidKind::DoorLeaf => pal.door_leaf,
            SolidKind::Obstacle => pal.obstacle,
        };
        let outline_only = solid.kind == SolidKind::Lintel;
        match &solid.footprint {
            Footprint::Polygon(pts) if outline_only => c.outline(pts, style.line_px, color),
            Footprint::Polygon(pts) => c.polygon(pts, color),
            Footprint::Circle { center, radius } => c.circle(*center, *radius, color),
        }
    }

    if let Some(d) = frame.scene.truth {
        let along = d.normal.perp() * (d.width * 0.5);
        c.line(
            d.center - along,
            d.center + along,
            style.line_px,
            pal.doorway,
        );
    }
    if let Some(g) = frame.goal {
        let p = g.position();
        let r = style.goal_radius_m;
        let ring: Vec<Vec2> = (0..32)
            .map(|i| p + Vec2::from_angle(i as f32 * std::f32::consts::TAU / 32.0) * r)
            .collect();
        c.outline(&ring, style.line_px * 1.5, pal.goal);
        c.arrow(p, p + g.forward() * r * 2.5, style.line_px, 10.0, pal.goal);
    }

    if style.cloud {
        c.points(&frame.cloud, style.point_px, pal.cloud);
    }

    if style.ir {
        for ray in &frame.ir {
            match ray.reading {
                IrReading::Range(r) => {
                    let hit = ray.origin + ray.direction * r;
                    c.line(ray.origin, hit, style.line_px, pal.ir_hit);
                    c.circle(hit, style.point_px * c.mpp(), pal.ir_hit);
                }
                IrReading::TooNear => c.circle(ray.origin, style.point_px * c.mpp(), pal.ir_hit),
                IrReading::NoReturn => c.line(
                    ray.origin,
                    ray.origin + ray.direction * ray.max_range,
                    style.line_px * 0.5,
                    pal.ir_miss,
                ),
                IrReading::Invalid => {}
            }
        }
    }

    // The chair: footprint, then a triangle at its front.
    let pose = frame.pose;
    let corners = frame
        .chair
        .footprint_corners()
        .map(|q| pose.transform_point(q));
    c.polygon(&corners, pal.chair);
    let h = frame.chair.half_extents();
    c.triangle(
        pose.transform_point(Vec2::new(h.x * 0.95, 0.0)),
        pose.transform_point(Vec2::new(h.x * 0.55, h.y * 0.45)),
        pose.transform_point(Vec2::new(h.x * 0.55, -h.y * 0.45)),
        pal.chair_front,
    );

    // The user command and its σ wedge (Fig. 4), then the blended drive command.
    let tau = style.preview_s;
    let arrow_len = |v: f32| (v.abs() * style.arrow_m_per_mps).max(style.arrow_min_m);
    // The velocity vector's direction after the preview time: heading + ω·τ, flipped when
    // reversing.
    let arrow_dir = |v: f32, omega: f32| {
        let heading = pose.theta + omega * tau;
        if v < 0.0 {
            heading + std::f32::consts::PI
        } else {
            heading
        }
    };
    if let Some(u) = frame
        .user
        .filter(|u| u.is_usable() && (u.v != 0.0 || u.omega != 0.0))
    {
        let theta = arrow_dir(u.v, u.omega);
        let len = arrow_len(u.v);
        if let Some((sl, sr)) = frame.sigma {
            let m = frame.sigma_multiplier.max(0.0);
            let clamp = |s: f32| (s.max(0.0) * m * style.wedge_s).min(style.wedge_max_half_angle);
            c.wedge(
                pose.position(),
                len,
                theta,
                clamp(sl),
                clamp(sr),
                pal.sigma_wedge,
            );
        }
        c.arrow(
            pose.position(),
            pose.position() + Vec2::from_angle(theta) * len,
            style.line_px * 1.5,
            14.0,
            pal.user_arrow,
        );
    }
    if let Some(p) = frame.planner {
        let theta = arrow_dir(p.v, p.omega);
        c.line(
            pose.position(),
            pose.position() + Vec2::from_angle(theta) * arrow_len(p.v),
            style.line_px,
            pal.planner_ray,
        );
    }
    if let Some(d) = frame.drive.filter(|d| d.v != 0.0 || d.omega != 0.0) {
        let theta = arrow_dir(d.v, d.omega);
        let len = arrow_len(d.v) * 0.8;
        c.arrow(
            pose.position(),
            pose.position() + Vec2::from_angle(theta) * len,
            style.line_px,
            10.0,
            pal.drive_arrow,
        );
    }

    if style.hud {
        draw_hud(&mut c, frame, style);
    }
    c.vertices
}

/// The HUD: a panel of upper-case lines at the top left and REC at the top right.
fn draw_hud(c: &mut Canvas, frame: &FrameInput, style: &Style) {
    let pal = &style.palette;
    let h = &frame.hud;
    let mut lines = vec![
        format!("T {} S  MODE {}", num(h.time, 1), h.mode),
        format!("ASSIST {}", h.assist),
        format!("BETA {}  SIGMA_T {}", num(h.beta, 2), num(h.sigma_t, 2)),
        format!(
            "V {} M/S  W {} RAD/S",
            num(h.velocity.v, 2),
            num(h.velocity.omega, 2)
        ),
    ];
    if let Some((l, r)) = frame.sigma {
        lines.push(format!("SIGMA L {}  R {}", num(l, 2), num(r, 2)));
    }
    lines.extend(h.lines.iter().cloned());
    let s = style.hud_scale;
    let line_h = (font::GLYPH_H as f32 + 3.0) * s;
    let width = lines.iter().map(|l| l.chars().count()).max().unwrap_or(0) as f32
        * font::ADVANCE as f32
        * s;
    let pad = 4.0 * s;
    let panel_h = lines.len() as f32 * line_h + 2.0 * pad - 3.0 * s;
    c.rect_px(
        Vec2::ZERO,
        Vec2::new(width + 2.0 * pad, panel_h),
        pal.hud_panel,
    );
    // β as a bar under the panel: the user's share of control.
    let (bar_w, bar_h) = (width.max(60.0 * s), font::GLYPH_H as f32 * s);
    let top = panel_h + pad;
    c.rect_px(
        Vec2::new(0.0, top - pad),
        Vec2::new(bar_w + 2.0 * pad, top + bar_h + pad),
        pal.hud_panel,
    );
    let beta = if h.beta.is_finite() {
        h.beta.clamp(0.0, 1.0)
    } else {
        0.0
    };
    if beta > 0.0 {
        c.rect_px(
            Vec2::new(pad, top),
            Vec2::new(pad + beta * bar_w, top + bar_h),
            pal.beta_bar,
        );
    }
    for (i, line) in lines.iter().enumerate() {
        c.text_px(
            Vec2::new(pad, pad + i as f32 * line_h),
            s,
            &line.to_uppercase(),
            pal.hud_text,
        );
    }
    if h.recording {
        let label = format!("REC {}", h.recorded_rows);
        let w = label.chars().count() as f32 * font::ADVANCE as f32 * s;
        let dot = font::GLYPH_H as f32 * s;
        let x0 = c.size.x as f32 - w - dot - 3.0 * pad;
        c.rect_px(
            Vec2::new(x0, 0.0),
            Vec2::new(c.size.x as f32, dot + 2.0 * pad),
            pal.hud_panel,
        );
        c.rect_px(
            Vec2::new(x0 + pad, pad),
            Vec2::new(x0 + pad + dot, pad + dot),
            pal.rec,
        );
        c.text_px(Vec2::new(x0 + 2.0 * pad + dot, pad), s, &label, pal.rec);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chair::Twist;
    use crate::geom::Pose2;

    #[test]
    fn world_and_pixel_transforms_agree() {
        let cam = Camera {
            center: Vec2::new(1.0, 2.0),
            meters_per_pixel: 0.01,
        };
        let size = UVec2::new(200, 100);
        let mut c = Canvas::new(cam, size);
        // The camera centre is the clip origin; a point 1 m east is at the right edge.
        assert_eq!(c.world_clip(Vec2::new(1.0, 2.0)), [0.0, 0.0]);
        assert_eq!(c.world_clip(Vec2::new(2.0, 2.5)), [1.0, 1.0]);
        let px = cam.world_to_pixel(Vec2::new(2.0, 2.5), size);
        assert_eq!(px, Vec2::new(200.0, 0.0));
        assert_eq!(c.pixel_clip(px), [1.0, 1.0]);
        assert!((cam.pixel_to_world(px, size) - Vec2::new(2.0, 2.5)).length() < 1e-6);
        c.polygon(&[Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y], [1.0; 4]);
        assert_eq!(c.vertices.len(), 6);
    }

    #[test]
    fn cloud_points_are_drawn_once_per_pixel_and_only_on_the_canvas() {
        let cam = Camera {
            center: Vec2::ZERO,
            meters_per_pixel: 0.01,
        };
        let size = UVec2::new(200, 100);
        let mut c = Canvas::new(cam, size);
        // Three points on one pixel (a wall's voxels at three heights), one 2 px away, one
        // off the canvas, one not a number.
        let pts = [
            Vec2::new(0.301, 0.2),
            Vec2::new(0.302, 0.2),
            Vec2::new(0.299, 0.2),
            Vec2::new(0.32, 0.2),
            Vec2::new(5.0, 0.0),
            Vec2::NAN,
        ];
        c.points(&pts, 3.0, [1.0; 4]);
        assert_eq!(
            c.vertices.len(),
            2 * 6,
            "one square per pixel on the canvas"
        );
        // Each square is 3 px wide and holds its point.
        for (k, q) in [pts[0], pts[3]].into_iter().enumerate() {
            let quad = &c.vertices[k * 6..k * 6 + 6];
            let px = cam.world_to_pixel(q, size);
            let clip = c.pixel_clip(px);
            let xs: Vec<f32> = quad.iter().map(|v| v.position[0]).collect();
            let ys: Vec<f32> = quad.iter().map(|v| v.position[1]).collect();
            let (x0, x1) = (
                xs.iter().copied().fold(f32::MAX, f32::min),
                xs.iter().copied().fold(f32::MIN, f32::max),
            );
            let (y0, y1) = (
                ys.iter().copied().fold(f32::MAX, f32::min),
                ys.iter().copied().fold(f32::MIN, f32::max),
            );
            assert!(
                (x0..=x1).contains(&clip[0]) && (y0..=y1).contains(&clip[1]),
                "{k}"
            );
            assert!(
                ((x1 - x0) * 100.0 - 3.0).abs() < 1e-3,
                "{}",
                (x1 - x0) * 100.0
            );
            assert!(((y1 - y0) * 50.0 - 3.0).abs() < 1e-3);
        }
    }

    #[test]
    fn grid_cells_are_drawn_as_one_rectangle_per_run_covering_exactly_them() {
        use crate::perception::grid::GridGeometry;
        let cam = Camera {
            center: Vec2::ZERO,
            meters_per_pixel: 0.01,
        };
        let g = GridGeometry::centered(Vec2::ZERO, UVec2::new(6, 3), 0.1);
        let (a, b) = ([1.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0]);
        // Row 0: a a . b b a; row 1: nothing; row 2: a a a a a a.
        let colours = [
            [Some(a), Some(a), None, Some(b), Some(b), Some(a)],
            [None; 6],
            [Some(a); 6],
        ];
        let mut c = Canvas::new(cam, UVec2::new(100, 100));
        c.cell_runs(&g, |i| colours[i / 6][i % 6]);
        // Four runs, two triangles each.
        assert_eq!(c.vertices.len(), 4 * 6);
        // Each run's rectangle spans exactly its cells (clip units: 0.5 m each way).
        let to_world = |v: &Vertex| Vec2::new(v.position[0], v.position[1]) * 0.5;
        let mut runs: Vec<(Vec2, Vec2, Rgba)> = c
            .vertices
            .chunks(6)
            .map(|q| {
                let (lo, hi) = q.iter().fold(
                    (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
                    |(lo, hi), v| (lo.min(to_world(v)), hi.max(to_world(v))),
                );
                assert!(q.iter().all(|v| v.color == q[0].color));
                (lo, hi, q[0].color)
            })
            .collect();
        runs.sort_by(|p, q| (p.0.y, p.0.x).partial_cmp(&(q.0.y, q.0.x)).unwrap());
        let o = g.origin();
        let cell = |x: f32, y: f32| o + Vec2::new(x, y) * 0.1;
        let want = [
            (cell(0.0, 0.0), cell(2.0, 1.0), a),
            (cell(3.0, 0.0), cell(5.0, 1.0), b),
            (cell(5.0, 0.0), cell(6.0, 1.0), a),
            (cell(0.0, 2.0), cell(6.0, 3.0), a),
        ];
        for (got, want) in runs.iter().zip(want) {
            assert!((got.0 - want.0).length() < 1e-5, "{got:?} {want:?}");
            assert!((got.1 - want.1).length() < 1e-5, "{got:?} {want:?}");
            assert_eq!(got.2, want.2);
        }
    }

    #[test]
    fn inflated_colours_darken_with_cost() {
        let lo = [0.8, 0.8, 0.8, 1.0];
        let hi = [0.4, 0.4, 0.4, 1.0];
        assert_eq!(inflated_color(1, lo, hi), lo);
        assert_eq!(inflated_color(INSCRIBED, lo, hi), hi);
        assert!((inflated_color(127, lo, hi)[0] - 0.6).abs() < 1e-6);
    }

    #[test]
    fn wedge_spans_left_and_right_half_angles() {
        let cam = Camera {
            center: Vec2::ZERO,
            meters_per_pixel: 0.01,
        };
        let mut c = Canvas::new(cam, UVec2::new(100, 100));
        c.wedge(Vec2::ZERO, 1.0, 0.0, 0.4, 0.2, [1.0; 4]);
        // Every outer vertex lies within [−0.2, 0.4] rad of the heading.
        let half = 0.5; // metres per clip unit here
        for v in c.vertices.iter().filter(|v| v.position != [0.0, 0.0]) {
            let a = (v.position[1] * half).atan2(v.position[0] * half);
            assert!((-0.2 - 1e-5..=0.4 + 1e-5).contains(&a), "{a}");
        }
        assert_eq!(
            c.text_px(Vec2::ZERO, 1.0, "AB", [1.0; 4]),
            2.0 * font::ADVANCE as f32
        );
    }

    /// A frame of the shipped open doorway with the chair at the origin, the user turning
    /// slightly and the variance blender's σ shown.
    fn blending_frame(multiplier: f32, beta: f32, planner: Option<Twist>) -> FrameInput {
        let scene =
            std::sync::Arc::new(crate::scene::Scene::load("scenes/open_doorway.ron").unwrap());
        let mut f = FrameInput::from_scene(
            scene,
            crate::chair::ChairParams::default(),
            Pose2::new(0.0, 0.0, 0.0),
        );
        f.user = Some(crate::input::UserCommand::drive(0.4, 0.1));
        f.sigma = Some((0.1, 0.05));
        f.sigma_multiplier = multiplier;
        f.planner = planner;
        f.hud.beta = beta;
        f
    }

    fn with_color(v: &[Vertex], color: Rgba) -> Vec<&Vertex> {
        v.iter().filter(|v| v.color == color).collect()
    }

    #[test]
    fn the_wedge_is_the_blenders_spread_and_the_planner_and_beta_are_drawn() {
        let cam = Camera {
            center: Vec2::ZERO,
            meters_per_pixel: 0.01,
        };
        let size = UVec2::new(400, 400);
        let style = Style::default();
        let pal = &style.palette;
        let spread = |m: f32| {
            let v = build_vertices(&blending_frame(m, 1.0, None), &cam, size, &style);
            let w = with_color(&v, pal.sigma_wedge);
            assert!(!w.is_empty());
            let angles: Vec<f32> = w
                .iter()
                .filter(|v| v.position != [0.0, 0.0])
                .map(|v| v.position[1].atan2(v.position[0]))
                .collect();
            let (lo, hi) = angles
                .iter()
                .fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
            hi - lo
        };
        // k·σ·(σ_l + σ_r): three times as wide at the paper's 3 as at 1.
        let (one, three) = (spread(1.0), spread(3.0));
        assert!((three / one - 3.0).abs() < 0.05, "{one} {three}");
        assert!((one - style.wedge_s * 0.15).abs() < 1e-3, "{one}");
        // The planner's ray only while there is a plan.
        let none = build_vertices(&blending_frame(3.0, 1.0, None), &cam, size, &style);
        assert!(with_color(&none, pal.planner_ray).is_empty());
        let some = build_vertices(
            &blending_frame(3.0, 1.0, Some(Twist::new(0.3, -0.2))),
            &cam,
            size,
            &style,
        );
        assert!(!with_color(&some, pal.planner_ray).is_empty());
        // The β bar's fill grows with β, and is absent at 0.
        let bar = |beta: f32| {
            let v = build_vertices(&blending_frame(3.0, beta, None), &cam, size, &style);
            let xs: Vec<f32> = with_color(&v, pal.beta_bar)
                .iter()
                .map(|v| v.position[0])
                .collect();
            xs.iter().cloned().fold(f32::MIN, f32::max)
                - xs.iter().cloned().fold(f32::MAX, f32::min)
        };
        let (quarter, full) = (bar(0.25), bar(1.0));
        assert!((full / quarter - 4.0).abs() < 1e-3, "{quarter} {full}");
        let v = build_vertices(&blending_frame(3.0, 0.0, None), &cam, size, &style);
        assert!(with_color(&v, pal.beta_bar).is_empty());
    }
}
