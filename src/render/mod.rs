//! Rendering: a top-down, rviz-like view of the world, drawn with wgpu.
//!
//! The renderer only *reads* the world. A [`FrameInput`] is a snapshot of what one frame
//! shows (built from a running [`Sim`] with [`FrameInput::from_sim`], or from a scene and
//! a pose alone with [`FrameInput::from_scene`]); [`draw::build_vertices`] turns it into
//! coloured triangles on the CPU; [`SceneRenderer`] draws those triangles into any
//! colour target, offscreen ([`offscreen::OffscreenRenderer`], for PNGs, reports and
//! tests) or into a window surface (the live `drive` loop).
//!
//! What a frame shows, back to front (colours in [`Palette`]):
//!
//! - the background (unknown space, rviz's map grey);
//! - the occupancy grid: free cells light grey, occupied cells black; the costmap's
//!   inflated cells in greys that darken with cost (Fig. 5: "the gray and black squares
//!   are inflated and actual obstacles");
//! - the scene solids filled by kind (walls, door leaves, obstacles); lintels (overhead,
//!   passable) only outlined;
//! - the ground-truth doorway opening as a line, and the assistance goal as a ring with a
//!   heading tick (the goal is what assistance holds from the doorway detector or truth);
//! - the depth points of the last decimated frame projected to the floor (blue dots);
//! - the IR rays (red to the hit, faint to the maximum range when nothing returned);
//! - the chair footprint with a mark at its front;
//! - the user-command arrow (blue) inside a wedge whose half-angles are σ_l and σ_r times
//!   [`Style::wedge_s`] (Fig. 4: "the value of the angular speed variance is
//!   directly proportional to the width of the blue triangle, which is centred on the
//!   user-commanded velocity vector"), and the blended drive command (dark green);
//! - a HUD in a built-in 5×7 bitmap font (upper-case letters, digits, a few signs; no
//!   font crate): mode, assistance state, β, σ_t, σ_l/σ_r, speeds, time and a red REC
//!   block while recording.
//!
//! Architecture invariant: nothing here writes to the world; a frame is a pure function
//! of its [`FrameInput`], its [`Camera`] and its [`Style`].
//!
//! No adapter → [`RenderError::NoAdapter`], whose message says what to install.
//!
//! Cargo feature `render` (on by default): the GPU parts ([`gpu`]: [`Gpu`], [`SceneRenderer`];
//! [`offscreen`]) need wgpu and are compiled only with it. What needs no GPU is always
//! compiled: the frame snapshot ([`frame`]), the palette, style and camera (here), the CPU
//! triangle builder ([`draw`]), the PNG image ([`image`]) and the HUD's bitmap [`font`] (the
//! evaluation's figures draw their text with the TrueType font of `eval::figure`). Without the
//! feature there is no `OffscreenRenderer`; the
//! commands that need one exit with code 2 and say which feature to build.

pub mod draw;
pub mod font;
pub mod frame;
#[cfg(feature = "render")]
pub mod gpu;
pub mod image;
#[cfg(feature = "render")]
pub mod offscreen;

use glam::{UVec2, Vec2};
use thiserror::Error;

use crate::scene::Scene;

pub use draw::Vertex;
pub use frame::{CostLayer, FrameInput, GridLayer, Hud, IrRaySample, assist_name};
#[cfg(feature = "render")]
pub use gpu::{Gpu, SHADER, SceneRenderer};
pub use image::RgbaImage;
#[cfg(feature = "render")]
pub use offscreen::OffscreenRenderer;

/// What an install needs to give wgpu a software adapter.
pub const INSTALL_HINT: &str = "install a GPU driver or Mesa's software drivers: `apt-get install mesa-vulkan-drivers` (Vulkan, lavapipe) or `apt-get install libegl1 libgl1-mesa-dri` (GL, llvmpipe); WGPU_BACKEND=vulkan|gl picks a backend";

/// Errors of the renderer and the window.
#[derive(Debug, Error)]
pub enum RenderError {
    /// No adapter: no GPU and no software driver.
    #[error("no graphics adapter found ({0}); {INSTALL_HINT}")]
    NoAdapter(String),
    /// The adapter refused a device.
    #[error("the graphics adapter refused a device: {0}")]
    Device(String),
    /// A GPU operation failed (mapping the read-back buffer, a lost device).
    #[error("GPU operation failed: {0}")]
    Gpu(String),
    /// The requested frame size is unusable.
    #[error("invalid frame size {width}×{height}: {reason}")]
    Size {
        width: u32,
        height: u32,
        reason: String,
    },
    /// Writing the image failed.
    #[error("writing {path}: {message}")]
    Write { path: String, message: String },
}

/// An RGBA colour, components in [0, 1], written unchanged into a `*Unorm` target.
pub type Rgba = [f32; 4];

/// The colours of a frame. Each is a named, documented parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Palette {
    /// Unknown space (and everything outside the grid).
    pub background: Rgba,
    /// A free occupancy cell.
    pub free: Rgba,
    /// An occupied occupancy cell (and a lethal costmap cell).
    pub occupied: Rgba,
    /// The lightest inflated costmap cell (cost 1); darker toward `inflated_high`.
    pub inflated_low: Rgba,
    /// The darkest inflated cell (the inscribed cost, 253).
    pub inflated_high: Rgba,
    /// A wall.
    pub wall: Rgba,
    /// The outline of a lintel (overhead; the chair passes under it).
    pub lintel: Rgba,
    /// A closed door leaf.
    pub door_leaf: Rgba,
    /// An obstacle (furniture).
    pub obstacle: Rgba,
    /// The ground-truth doorway opening.
    pub doorway: Rgba,
    /// The assistance goal.
    pub goal: Rgba,
    /// Depth points projected to the floor.
    pub cloud: Rgba,
    /// An IR ray up to its hit.
    pub ir_hit: Rgba,
    /// An IR ray that returned nothing (drawn to the maximum range).
    pub ir_miss: Rgba,
    /// The chair's footprint.
    pub chair: Rgba,
    /// The mark at the chair's front.
    pub chair_front: Rgba,
    /// The user-command arrow.
    pub user_arrow: Rgba,
    /// The σ wedge around the user-command arrow.
    pub sigma_wedge: Rgba,
    /// The blended drive command arrow.
    pub drive_arrow: Rgba,
    /// The HUD panel.
    pub hud_panel: Rgba,
    /// HUD text.
    pub hud_text: Rgba,
    /// The REC indicator.
    pub rec: Rgba,
}

impl Default for Palette {
    fn default() -> Self {
        Self {
            background: [0.78, 0.80, 0.82, 1.0],
            free: [0.96, 0.96, 0.96, 1.0],
            occupied: [0.04, 0.04, 0.04, 1.0],
            inflated_low: [0.80, 0.80, 0.80, 1.0],
            inflated_high: [0.45, 0.45, 0.45, 1.0],
            wall: [0.20, 0.30, 0.50, 1.0],
            lintel: [0.55, 0.40, 0.75, 1.0],
            door_leaf: [0.55, 0.35, 0.15, 1.0],
            obstacle: [0.85, 0.50, 0.10, 1.0],
            doorway: [0.05, 0.70, 0.75, 1.0],
            goal: [0.85, 0.10, 0.70, 1.0],
            cloud: [0.15, 0.35, 0.95, 1.0],
            ir_hit: [0.90, 0.10, 0.10, 1.0],
            ir_miss: [0.90, 0.10, 0.10, 0.30],
            chair: [0.10, 0.60, 0.30, 1.0],
            chair_front: [1.0, 1.0, 1.0, 1.0],
            user_arrow: [0.10, 0.25, 0.90, 1.0],
            sigma_wedge: [0.30, 0.50, 1.0, 0.35],
            drive_arrow: [0.0, 0.35, 0.10, 1.0],
            hud_panel: [0.0, 0.0, 0.0, 0.65],
            hud_text: [1.0, 1.0, 1.0, 1.0],
            rec: [0.90, 0.0, 0.0, 1.0],
        }
    }
}

/// Sizes and switches of a frame. Each is a named, documented parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Style {
    /// The colours.
    pub palette: Palette,
    /// Draw the occupancy grid and costmap.
    pub perception: bool,
    /// Draw the depth points.
    pub cloud: bool,
    /// Draw the IR rays.
    pub ir: bool,
    /// Draw the HUD.
    pub hud: bool,
    /// Width of lines (IR rays, outlines), pixels.
    pub line_px: f32,
    /// Side of a depth point's square, pixels.
    pub point_px: f32,
    /// Preview time of the command arrows, s: an arrow points along the heading turned by
    /// ω·τ (where the chair would face after τ at that angular speed).
    pub preview_s: f32,
    /// Wedge half-angle per unit of σ, rad per (rad/s): the half-angles are σ_l·k (left)
    /// and σ_r·k (right), i.e. the heading spread the angular-speed spread reaches in k
    /// seconds. Fig. 4 only says "directly proportional"; k = 1.5 s makes typical σ
    /// (0.1–0.5 rad/s) visible.
    pub wedge_s: f32,
    /// Arrow length per unit of translational speed, m per (m/s).
    pub arrow_m_per_mps: f32,
    /// Shortest arrow drawn (a command that only turns still shows its direction), m.
    pub arrow_min_m: f32,
    /// The widest wedge half-angle drawn, rad (σ beyond this is drawn at this width).
    pub wedge_max_half_angle: f32,
    /// Radius of the goal ring, m.
    pub goal_radius_m: f32,
    /// HUD text scale: pixels per font pixel.
    pub hud_scale: f32,
}

impl Default for Style {
    fn default() -> Self {
        Self {
            palette: Palette::default(),
            perception: true,
            cloud: true,
            ir: true,
            hud: true,
            line_px: 2.0,
            point_px: 3.0,
            preview_s: 0.5,
            wedge_s: 1.5,
            arrow_m_per_mps: 2.0,
            arrow_min_m: 0.6,
            wedge_max_half_angle: 80f32.to_radians(),
            goal_radius_m: 0.15,
            hud_scale: 2.0,
        }
    }
}

/// A top-down orthographic camera: the world point at the frame's centre and the scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// World point at the centre of the frame, m.
    pub center: Vec2,
    /// Metres per pixel (square pixels).
    pub meters_per_pixel: f32,
}

impl Camera {
    /// The camera that shows the box `[min, max]` whole in a `size` frame with `margin`
    /// metres around it.
    pub fn fit(min: Vec2, max: Vec2, size: UVec2, margin: f32) -> Self {
        let span = (max - min + Vec2::splat(2.0 * margin)).max(Vec2::splat(1e-3));
        let mpp = (span.x / size.x.max(1) as f32).max(span.y / size.y.max(1) as f32);
        Self {
            center: (min + max) * 0.5,
            meters_per_pixel: mpp,
        }
    }

    /// The camera that shows the whole scene (all solids and the start) with a 0.3 m margin.
    pub fn fit_scene(scene: &Scene, size: UVec2) -> Self {
        let (mut lo, mut hi) = (scene.start.position(), scene.start.position());
        for s in &scene.solids {
            let (a, b) = s.aabb();
            lo = lo.min(a);
            hi = hi.max(b);
        }
        Self::fit(lo, hi, size, 0.3)
    }

    /// Where a world point lands in a `size` frame, pixels from the top-left corner
    /// (x right, y down; pixel (i, j) covers [i, i+1) × [j, j+1)).
    pub fn world_to_pixel(&self, p: Vec2, size: UVec2) -> Vec2 {
        let d = (p - self.center) / self.meters_per_pixel;
        Vec2::new(size.x as f32 * 0.5 + d.x, size.y as f32 * 0.5 - d.y)
    }

    /// The world point under a pixel position (the inverse of [`Self::world_to_pixel`]).
    pub fn pixel_to_world(&self, px: Vec2, size: UVec2) -> Vec2 {
        let d = Vec2::new(px.x - size.x as f32 * 0.5, size.y as f32 * 0.5 - px.y);
        self.center + d * self.meters_per_pixel
    }
}
