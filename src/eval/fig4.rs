//! Fig. 4 of the paper, reproduced: the learned angular-speed variance drawn as wedges along
//! a path through the doorway, and as maps over (d_l, d_r).
//!
//! The paper's caption: "The value of the angular speed variance is directly proportional to
//! the width of the blue triangle, which is centred on the user-commanded velocity vector
//! (blue arrow). Narrower triangles mean angular speed is more restricted. The gray grid
//! cells depict the obstacle costmap." Here:
//!
//! - **Wedges** ([`WEDGES_FILE`]): the headless [`Sim`] drives the planner alone to the
//!   scene's ground-truth doorway goal from the scene's start ([`trace_doorway_path`]). Every
//!   [`Fig4Config::wedge_spacing_m`] of path a circular sector is drawn at the chair, centred
//!   on its heading (the direction of its velocity; the chair cannot strafe), with a left
//!   half-angle of k·σ_l·[`WEDGE_HORIZON_S`] and a right one of k·σ_r·[`WEDGE_HORIZON_S`]
//!   (the heading change k·σ allows in that time; k = [`Fig4Config::sigma_multiplier`], the
//!   blender's 3 by default), each capped at [`MAX_HALF_ANGLE_DEG`]. σ is the model's at the
//!   features d_l, d_f, d_r the chair sensed there and its speed v_x. The costmap cells the
//!   chair saw on the way are grey (darker: lethal or inscribed), walls and obstacles dark.
//! - **σ maps** ([`SIGMA_MAPS_FILE`]): σ_l and σ_r over d_l and d_r from [`MAP_D_MIN`] to
//!   [`MAP_D_MAX`] m (the IR range) at the speeds [`Fig4Config::map_speeds`], with d_f fixed
//!   at [`Fig4Config::map_d_front`] (by default the features' cap: nothing ahead), on one
//!   shared colour scale.
//!
//! The model is only a σ function `(d_l, d_f, d_r, v_x) → (σ_l, σ_r)`, so this module knows
//! nothing of the model's type. Both figures are drawn in the style of [`super::figure`] (axes
//! with ticks and units, the embedded font: no system font) as PNG and as SVG; all four files
//! are drawn and encoded before any is written, each atomically.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{IVec2, Vec2};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::figure::{self, Figure, Msg};

use crate::blend::{BlendMode, BlendParams};
use crate::error::{InputError, write_atomically};
use crate::geom::Pose2;
use crate::input::UserSpec;
use crate::perception::FeatureParams;
use crate::perception::costmap::{FREE, INSCRIBED, NO_INFORMATION};
use crate::scene::{Footprint, Scene, SolidKind};
use crate::sim::{AssistConfig, AssistState, DoorwaySource, Sim, SimConfig, SimError};

/// The model as this module sees it: (d_l, d_f, d_r, v_x) in m, m, m, m/s → (σ_l, σ_r) in rad/s.
pub type SigmaFn<'a> = &'a dyn Fn([f32; 4]) -> [f32; 2];

/// File name of the wedge figure inside the output folder.
pub const WEDGES_FILE: &str = "fig4_wedges.png";
/// File name of the σ-map figure inside the output folder.
pub const SIGMA_MAPS_FILE: &str = "fig4_sigma_maps.png";

/// The time over which a wedge's half-angle is the heading change k·σ allows, s: a half-angle
/// is k·σ·`WEDGE_HORIZON_S` radians.
pub const WEDGE_HORIZON_S: f32 = 1.0;
/// The largest half-angle a wedge is drawn with, degrees (so a wedge stays a wedge).
pub const MAX_HALF_ANGLE_DEG: f32 = 85.0;
/// Radius of a wedge, m.
pub const WEDGE_RADIUS_M: f32 = 0.35;
/// A wedge's number is drawn this far right of its apex, m (beyond the wedge's radius).
const LABEL_SIDE_M: f32 = 0.45;
/// A wedge's number is drawn this far ahead of its apex, m.
const LABEL_AHEAD_M: f32 = 0.15;
/// Path samples before this time get no wedge, s: perception has not yet filled the grid
/// and the features still read their cap.
pub const WARMUP_S: f32 = 0.5;
/// How far around the path the wedge figure shows the scene, m.
pub const VIEW_MARGIN_M: f32 = 1.2;
/// The longer side of the wedge figure's map, pixels.
pub const MAP_LONG_SIDE_PX: f32 = 760.0;
/// Width of the text column beside the wedge figure's map, pixels.
pub const WEDGE_TABLE_W: u32 = 360;
/// The smallest d_l and d_r of the σ maps, m (the IR sensors' near limit).
pub const MAP_D_MIN: f32 = 0.1;
/// The largest d_l and d_r of the σ maps, m (the IR sensors' range).
pub const MAP_D_MAX: f32 = 1.5;
/// Cells per axis of a σ map.
pub const MAP_CELLS: u32 = 56;
/// Pixels per σ-map cell.
pub const MAP_CELL_PX: u32 = 5;
/// Side of a σ-map panel, pixels.
pub const PANEL_PX: u32 = MAP_CELLS * MAP_CELL_PX;
/// Left edge of the first σ-map panel column, pixels.
const PANEL_LEFT: u32 = 80;
/// Top edge of the first σ-map panel row, pixels.
const PANEL_TOP: u32 = 100;
/// Horizontal and vertical gap between σ-map panels, pixels.
const PANEL_GAP: u32 = 100;
/// The most steps between the colour bar's tick labels.
const MAX_BAR_TICKS: u32 = 8;
/// Width of the σ maps' colour bar, pixels.
const COLOUR_BAR_W: u32 = 24;
/// Longest path the figure samples, s of simulated time (the ground-truth goal is normally
/// reached in about 10 s).
pub const DEFAULT_TIMEOUT_S: f32 = 40.0;
/// Longest simulated time a configuration may ask for, s.
pub const MAX_TIMEOUT_S: f32 = 600.0;

/// Background.
const WHITE_BG: RGBColor = RGBColor(255, 255, 255);
/// Walls, door leaves and obstacles.
const SOLID: RGBColor = RGBColor(70, 70, 70);
/// Lethal and inscribed costmap cells.
const COST_HIGH: RGBColor = RGBColor(165, 165, 165);
/// The lightest inflated costmap cell.
const COST_LOW: RGBColor = RGBColor(232, 232, 232);
/// The path driven.
const PATH: RGBColor = RGBColor(230, 120, 20);
/// The wedges' fill (drawn 40 % opaque).
pub const WEDGE_FILL: RGBColor = RGBColor(40, 100, 235);
/// Opacity of a wedge's fill.
const WEDGE_ALPHA: f64 = 0.4;
/// A wedge's outline.
const WEDGE_EDGE: RGBColor = RGBColor(25, 70, 190);
/// The heading arrows.
const ARROW: RGBColor = RGBColor(10, 30, 120);
/// The doorway goal marker.
const GOAL: RGBColor = RGBColor(30, 150, 60);
/// A σ-map cell whose σ is not finite.
const NO_VALUE: RGBColor = RGBColor(255, 0, 255);
/// Stops of the σ maps' colour scale (viridis), low to high.
const COLOUR_STOPS: [[u8; 3]; 5] = [
    [68, 1, 84],
    [59, 82, 139],
    [33, 145, 140],
    [94, 201, 98],
    [253, 231, 37],
];
/// The wedge's fill over white (its legend key).
const WEDGE_KEY: RGBColor = RGBColor(169, 193, 247);
/// Room for the tick numbers and the axis label beside and below a map, pixels.
const MAP_AXIS_PX: u32 = 60;

/// Something that stopped the figure from being drawn.
#[derive(Debug, thiserror::Error)]
pub enum Fig4Error {
    /// The scene or a configuration value is unusable.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The simulation could not be built (its [`SimError::classify`] tells whose fault).
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Drawing or encoding an image failed.
    #[error("cannot draw {what}: {message}")]
    Draw {
        /// Which image.
        what: &'static str,
        /// Why.
        message: String,
    },
    /// Writing a file failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

/// What the figure is drawn with. [`Fig4Config::default`] is the paper's setting.
#[derive(Debug, Clone, PartialEq)]
pub struct Fig4Config {
    /// k: a wedge's half-angles are k·σ·[`WEDGE_HORIZON_S`] (the blender's σᵗ = k·σ).
    pub sigma_multiplier: f32,
    /// The simulation's seed (sensor noise).
    pub seed: u64,
    /// The longest the path run may take, s.
    pub timeout_s: f32,
    /// Path length between two wedges, m.
    pub wedge_spacing_m: f32,
    /// The speeds v_x of the σ maps' two rows, m/s.
    pub map_speeds: [f32; 2],
    /// d_f of the σ maps, m.
    pub map_d_front: f32,
    /// A name for the titles (e.g. the model file's).
    pub label: String,
}

impl Fig4Config {
    /// The defaults with the blender's multiplier `k`, the run's `seed`, and the model file's
    /// name as the label.
    pub fn for_model(model: &Path, k: f32, seed: u64) -> Self {
        Self {
            sigma_multiplier: k,
            seed,
            label: model
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            ..Self::default()
        }
    }
}

impl Default for Fig4Config {
    fn default() -> Self {
        Self {
            sigma_multiplier: BlendParams::default().sigma_multiplier,
            seed: 0,
            timeout_s: DEFAULT_TIMEOUT_S,
            wedge_spacing_m: 0.4,
            map_speeds: [0.3, 0.6],
            map_d_front: FeatureParams::default().max_distance,
            label: String::new(),
        }
    }
}

impl Fig4Config {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), InputError> {
        let positive = |name: &str, v: f32, max: f32| {
            if v.is_finite() && v > 0.0 && v <= max {
                Ok(())
            } else {
                Err(InputError::value(
                    name,
                    format!("expected a number in (0, {max}], got {v}"),
                ))
            }
        };
        positive("sigma_multiplier", self.sigma_multiplier, 100.0)?;
        positive("timeout_s", self.timeout_s, MAX_TIMEOUT_S)?;
        positive("wedge_spacing_m", self.wedge_spacing_m, 100.0)?;
        for v in self.map_speeds {
            if !(v.is_finite() && (0.0..=10.0).contains(&v)) {
                return Err(InputError::value(
                    "map_speeds",
                    format!("expected speeds in [0, 10] m/s, got {v}"),
                ));
            }
        }
        if !(self.map_d_front.is_finite() && (0.0..=100.0).contains(&self.map_d_front)) {
            return Err(InputError::value(
                "map_d_front",
                format!(
                    "expected a distance in [0, 100] m, got {}",
                    self.map_d_front
                ),
            ));
        }
        Ok(())
    }
}

/// One tick of the path run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathSample {
    /// Simulated time, s.
    pub t: f32,
    /// The chair's pose.
    pub pose: Pose2,
    /// The sensed features (d_l, d_f, d_r), m.
    pub features: [f32; 3],
    /// The executed forward speed v_x, m/s.
    pub v: f32,
}

impl PathSample {
    /// The σ function's input: (d_l, d_f, d_r, v_x).
    pub fn query(&self) -> [f32; 4] {
        let [l, f, r] = self.features;
        [l, f, r, self.v]
    }
}

/// A costmap cell the chair saw on the way: its cell on the global lattice and the last
/// cost it held while known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeenCell {
    /// Global cell index (the cell covers `[i·r, (i+1)·r)` on both axes).
    pub cell: IVec2,
    /// Its cost (never `NO_INFORMATION`).
    pub cost: u8,
}

/// The planner-only run through the doorway.
#[derive(Debug, Clone)]
pub struct PathTrace {
    /// Every tick, in order.
    pub samples: Vec<PathSample>,
    /// Costmap cells seen on the way, with a cost above free.
    pub costmap: Vec<SeenCell>,
    /// The costmap's cell side, m.
    pub resolution: f32,
    /// The doorway goal (1 m past the doorway).
    pub goal: Option<Pose2>,
    /// Whether the planner reached the goal within the timeout.
    pub reached_goal: bool,
}

impl PathTrace {
    /// Path length driven, m.
    pub fn length(&self) -> f32 {
        self.samples
            .windows(2)
            .map(|w| w[0].pose.position().distance(w[1].pose.position()))
            .sum()
    }

    /// Indices of the samples that get a wedge: the first after [`WARMUP_S`], then one every
    /// `spacing` metres of path.
    pub fn wedge_indices(&self, spacing: f32) -> Vec<usize> {
        let mut out = Vec::new();
        let mut since = 0.0f32;
        let mut last: Option<Vec2> = None;
        for (i, s) in self.samples.iter().enumerate() {
            let p = s.pose.position();
            if let Some(q) = last {
                since += p.distance(q);
            }
            last = Some(p);
            if s.t < WARMUP_S {
                continue;
            }
            if out.is_empty() || since >= spacing {
                out.push(i);
                since = 0.0;
            }
        }
        out
    }
}

/// Runs the headless simulation with the planner alone (the `planner` blender, an idle user
/// who asks for assistance at once) toward the scene's ground-truth doorway goal from the
/// scene's start, until the goal is reached or `config.timeout_s`; records every tick and
/// the costmap cells seen.
pub fn trace_doorway_path(scene: &Arc<Scene>, config: &Fig4Config) -> Result<PathTrace, Fig4Error> {
    config.validate()?;
    if scene.truth.is_none() {
        return Err(InputError::new(
            &scene.path,
            "the scene has no target doorway (`target_doorway`); Fig. 4 needs a doorway to drive through",
        )
        .into());
    }
    let sim_config = SimConfig {
        seed: config.seed,
        assist: AssistConfig {
            mode: BlendMode::Planner,
            doorway_source: DoorwaySource::GroundTruth,
            ..AssistConfig::default()
        },
        ..SimConfig::default()
    };
    let user = UserSpec::parse("idle", None, None, None)?
        .build_for(&sim_config.chair, sim_config.rates.control_hz)?;
    let mut sim = Sim::new(scene.clone(), sim_config, user)?;
    let mut samples = Vec::new();
    let mut seen: HashMap<IVec2, u8> = HashMap::new();
    let mut revision = None;
    let mut resolution = 0.05;
    let mut record = |sim: &Sim, samples: &mut Vec<PathSample>| {
        let f = sim.features();
        samples.push(PathSample {
            t: sim.time(),
            pose: sim.pose(),
            features: [f.d_l, f.d_f, f.d_r],
            v: sim.velocity().v,
        });
        if let Some(p) = sim.perception()
            && revision != Some(p.costmap.revision())
        {
            revision = Some(p.costmap.revision());
            let geom = *p.costmap.geometry();
            resolution = geom.resolution;
            for (i, &cost) in p.costmap.costs().iter().enumerate() {
                if cost != NO_INFORMATION {
                    seen.insert(geom.origin_cell + geom.cell(i).as_ivec2(), cost);
                }
            }
        }
    };
    record(&sim, &mut samples);
    while sim.time() < config.timeout_s && sim.assistance().state != AssistState::Reached {
        sim.step();
        record(&sim, &mut samples);
    }
    let mut costmap: Vec<SeenCell> = seen
        .into_iter()
        .filter(|(_, c)| *c > FREE)
        .map(|(cell, cost)| SeenCell { cell, cost })
        .collect();
    costmap.sort_by_key(|c| (c.cell.y, c.cell.x));
    let a = sim.assistance();
    Ok(PathTrace {
        samples,
        costmap,
        resolution,
        goal: a.goal,
        reached_goal: a.state == AssistState::Reached,
    })
}

/// A drawn figure: the RGB bitmap and the same drawing as SVG.
pub type Image = figure::Rendered;

/// How the wedge figure maps the world (x east, y north) onto its pixels (y down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TopDownView {
    /// The world's south-west corner shown, m.
    pub min: Vec2,
    /// The world's north-east corner shown, m.
    pub max: Vec2,
    /// Scale, pixels per metre.
    pub px_per_m: f32,
    /// Where the map's top-left corner lies in the image, pixels.
    pub offset: (u32, u32),
}

impl TopDownView {
    /// The view of the path's surroundings: the bounding box of the path, the goal and the
    /// doorway's centre grown by [`VIEW_MARGIN_M`],
    /// within the scene's bounds, scaled so its longer side is [`MAP_LONG_SIDE_PX`].
    pub fn fit(scene: &Scene, trace: &PathTrace) -> Self {
        let (slo, shi) = scene.bounds();
        let mut lo = Vec2::splat(f32::INFINITY);
        let mut hi = Vec2::splat(f32::NEG_INFINITY);
        for s in &trace.samples {
            lo = lo.min(s.pose.position());
            hi = hi.max(s.pose.position());
        }
        for p in trace
            .goal
            .map(|g| g.position())
            .into_iter()
            .chain(scene.truth.map(|d| d.center))
        {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        if !(lo.is_finite() && hi.is_finite()) {
            lo = scene.start.position();
            hi = lo;
        }
        lo -= Vec2::splat(VIEW_MARGIN_M);
        hi += Vec2::splat(VIEW_MARGIN_M);
        if slo.is_finite() && shi.is_finite() {
            lo = lo.max(slo - Vec2::splat(0.1));
            hi = hi.min(shi + Vec2::splat(0.1));
        }
        // A path outside its scene's bounds still gets a view of itself.
        let size = (hi - lo).max(Vec2::splat(1.0));
        Self {
            min: lo,
            max: lo + size,
            px_per_m: MAP_LONG_SIDE_PX / size.max_element(),
            offset: (MAP_AXIS_PX + 20, 70),
        }
    }

    /// The map's size, pixels.
    pub fn size_px(&self) -> (u32, u32) {
        let s = (self.max - self.min) * self.px_per_m;
        (s.x.ceil() as u32, s.y.ceil() as u32)
    }

    /// The pixel of a world point (may lie outside the image).
    pub fn to_px(&self, p: Vec2) -> (i32, i32) {
        (
            self.offset.0 as i32 + ((p.x - self.min.x) * self.px_per_m).round() as i32,
            self.offset.1 as i32 + ((self.max.y - p.y) * self.px_per_m).round() as i32,
        )
    }

    /// The world point at the centre of pixel (x, y).
    pub fn to_world(&self, x: u32, y: u32) -> Vec2 {
        Vec2::new(
            self.min.x + (x as f32 + 0.5 - self.offset.0 as f32) / self.px_per_m,
            self.max.y - (y as f32 + 0.5 - self.offset.1 as f32) / self.px_per_m,
        )
    }
}

/// One wedge as drawn: where, what the model was asked and answered, and its half-angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wedge {
    /// The path sample it stands on.
    pub sample: PathSample,
    /// (σ_l, σ_r) there, rad/s (non-finite answers drawn as 0).
    pub sigma: [f32; 2],
    /// Left (counter-clockwise) half-angle, rad.
    pub half_left: f32,
    /// Right (clockwise) half-angle, rad.
    pub half_right: f32,
}

/// The wedge half-angle for σ: k·σ·[`WEDGE_HORIZON_S`], capped at [`MAX_HALF_ANGLE_DEG`];
/// 0 for a non-finite or negative σ.
pub fn half_angle(sigma: f32, k: f32) -> f32 {
    let a = k * sigma * WEDGE_HORIZON_S;
    if a.is_finite() && a > 0.0 {
        a.min(MAX_HALF_ANGLE_DEG.to_radians())
    } else {
        0.0
    }
}

/// The wedges along `trace`, σ from `sigma`.
pub fn wedges(sigma: SigmaFn<'_>, trace: &PathTrace, config: &Fig4Config) -> Vec<Wedge> {
    trace
        .wedge_indices(config.wedge_spacing_m)
        .into_iter()
        .map(|i| {
            let sample = trace.samples[i];
            let s = sigma(sample.query()).map(|x| if x.is_finite() { x } else { 0.0 });
            Wedge {
                sample,
                sigma: s,
                half_left: half_angle(s[0], config.sigma_multiplier),
                half_right: half_angle(s[1], config.sigma_multiplier),
            }
        })
        .collect()
}

fn draw_err(what: &'static str) -> impl Fn(String) -> Fig4Error {
    move |message| Fig4Error::Draw { what, message }
}

/// The grey of a costmap cell.
fn cost_colour(cost: u8) -> RGBColor {
    if cost >= INSCRIBED {
        return COST_HIGH;
    }
    let t = cost as f32 / INSCRIBED as f32;
    let lerp = |a: u8, b: u8| (a as f32 + (b as f32 - a as f32) * t).round() as u8;
    RGBColor(
        lerp(COST_LOW.0, COST_HIGH.0),
        lerp(COST_LOW.1, COST_HIGH.1),
        lerp(COST_LOW.2, COST_HIGH.2),
    )
}

/// Draws the wedge figure: the scene around the path with metric axes, the costmap seen, the
/// path and the wedges, with a numbered table of each wedge's features and σ and a legend
/// beside the map.
pub fn draw_wedges(
    scene: &Scene,
    trace: &PathTrace,
    wedges: &[Wedge],
    config: &Fig4Config,
) -> Result<(Image, TopDownView), Fig4Error> {
    let view = TopDownView::fit(scene, trace);
    let fig = WedgeFigure {
        scene,
        trace,
        wedges,
        config,
        view,
    };
    let img = figure::render(&fig).map_err(draw_err("the wedge figure"))?;
    Ok((img, view))
}

/// Height of a row of the wedge table, pixels.
const ROW_PX: u32 = 17;

struct WedgeFigure<'a> {
    scene: &'a Scene,
    trace: &'a PathTrace,
    wedges: &'a [Wedge],
    config: &'a Fig4Config,
    view: TopDownView,
}

impl Figure for WedgeFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let (mw, mh) = self.view.size_px();
        let width = self.view.offset.0 + mw + 30 + WEDGE_TABLE_W;
        let height = (self.view.offset.1 + mh + MAP_AXIS_PX + 10)
            .max(self.view.offset.1 + 2 * ROW_PX + ROW_PX * self.wedges.len() as u32 + 220);
        (width, height)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (scene, trace, wedges, config, view) =
            (self.scene, self.trace, self.wedges, self.config, self.view);
        let (mw, mh) = view.size_px();
        let map = root
            .clone()
            .shrink((view.offset.0, view.offset.1), (mw, mh));
        // The map is drawn in image pixels; `map` clips to its area.
        let to = |p: Vec2| {
            let (x, y) = view.to_px(p);
            (x - view.offset.0 as i32, y - view.offset.1 as i32)
        };
        let r = trace.resolution;
        for c in &trace.costmap {
            let lo = c.cell.as_vec2() * r;
            let (x0, y1) = to(lo);
            let (x1, y0) = to(lo + Vec2::splat(r));
            map.draw(&Rectangle::new(
                [(x0, y0), (x1, y1)],
                cost_colour(c.cost).filled(),
            ))
            .msg()?;
        }
        for s in &scene.solids {
            if s.kind == SolidKind::Lintel {
                continue; // Above the opening: the chair passes under it.
            }
            match &s.footprint {
                Footprint::Polygon(pts) => map
                    .draw(&Polygon::new(
                        pts.iter().map(|p| to(*p)).collect::<Vec<_>>(),
                        SOLID.filled(),
                    ))
                    .msg()?,
                Footprint::Circle { center, radius } => map
                    .draw(&Circle::new(
                        to(*center),
                        (radius * view.px_per_m).round() as i32,
                        SOLID.filled(),
                    ))
                    .msg()?,
            }
        }
        map.draw(&PathElement::new(
            trace
                .samples
                .iter()
                .map(|s| to(s.pose.position()))
                .collect::<Vec<_>>(),
            PATH.stroke_width(3),
        ))
        .msg()?;
        if let Some(g) = trace.goal {
            let (x, y) = to(g.position());
            map.draw(&Cross::new((x, y), 8, GOAL.stroke_width(3)))
                .msg()?;
        }
        let rad = WEDGE_RADIUS_M * view.px_per_m;
        for w in wedges {
            let p = w.sample.pose.position();
            let theta = w.sample.pose.theta;
            const ARC_STEPS: usize = 24;
            let mut pts = vec![to(p)];
            for j in 0..=ARC_STEPS {
                let a = theta - w.half_right
                    + (w.half_left + w.half_right) * j as f32 / ARC_STEPS as f32;
                pts.push(to(p + Vec2::from_angle(a) * WEDGE_RADIUS_M));
            }
            map.draw(&Polygon::new(
                pts.clone(),
                WEDGE_FILL.mix(WEDGE_ALPHA).filled(),
            ))
            .msg()?;
            pts.push(to(p));
            map.draw(&PathElement::new(pts, WEDGE_EDGE.stroke_width(1)))
                .msg()?;
            // The heading arrow, a little longer than the wedge.
            let f = Vec2::from_angle(theta);
            let tip = p + f * (WEDGE_RADIUS_M * 1.15);
            let head = 0.35 * rad / view.px_per_m;
            map.draw(&PathElement::new(
                vec![to(p), to(tip)],
                ARROW.stroke_width(2),
            ))
            .msg()?;
            for side in [-1.0f32, 1.0] {
                let back = tip - Vec2::from_angle(theta + side * 0.45) * head * 0.5;
                map.draw(&PathElement::new(
                    vec![to(tip), to(back)],
                    ARROW.stroke_width(2),
                ))
                .msg()?;
            }
        }
        // Wedge numbers on a white patch to the right of each wedge, clear of its arc.
        let centred = figure::text(figure::NOTE_PX - 2.0, figure::INK)
            .pos(Pos::new(HPos::Center, VPos::Center));
        for (i, w) in wedges.iter().enumerate() {
            let p = w.sample.pose;
            let at = p.position() - p.left() * LABEL_SIDE_M + p.forward() * LABEL_AHEAD_M;
            let (x, y) = to(at);
            let s = format!("{}", i + 1);
            let half_w = 4 * s.len() as i32 + 2;
            map.draw(&Rectangle::new(
                [(x - half_w, y - 8), (x + half_w, y + 8)],
                WHITE_BG.filled(),
            ))
            .msg()?;
            map.draw(&Text::new(s, (x, y), centred.clone())).msg()?;
        }
        // Metric axes around the map: x and y in the scene's frame, m.
        let area = root.clone().shrink(
            (view.offset.0 - MAP_AXIS_PX, view.offset.1),
            (mw + MAP_AXIS_PX, mh + MAP_AXIS_PX),
        );
        let x_end = view.min.x + mw as f32 / view.px_per_m;
        let y_start = view.max.y - mh as f32 / view.px_per_m;
        let mut chart = ChartBuilder::on(&area)
            .x_label_area_size(MAP_AXIS_PX)
            .y_label_area_size(MAP_AXIS_PX)
            .build_cartesian_2d(view.min.x..x_end, y_start..view.max.y)
            .msg()?;
        figure::axes_only(&mut chart, "x (m)", "y (m)")?;
        map.draw(&Rectangle::new(
            [(0, 0), (mw as i32 - 1, mh as i32 - 1)],
            BLACK.mix(0.5),
        ))
        .msg()?;
        // Title and the wedges' rule.
        let x0 = view.offset.0 as i32;
        let title = if config.label.is_empty() {
            format!(
                "Fig. 4: σ wedges along the planner's path, {}",
                scene.name()
            )
        } else {
            format!(
                "Fig. 4: σ wedges along the planner's path, {}, model {}",
                scene.name(),
                config.label
            )
        };
        figure::label(root, &title, (x0, 8), &figure::title())?;
        figure::label(
            root,
            &format!(
                "Wedge half-angles: left = k·σ_l·{WEDGE_HORIZON_S:.0} s, right = k·σ_r·{WEDGE_HORIZON_S:.0} s, k = {}, capped at {MAX_HALF_ANGLE_DEG:.0}°{}",
                config.sigma_multiplier,
                if trace.reached_goal {
                    ""
                } else {
                    "; the goal was NOT reached"
                }
            ),
            (x0, 42),
            &figure::text(figure::NOTE_PX, figure::INK_SOFT),
        )?;
        // The table: one row per wedge, columns at fixed places.
        let tx = (view.offset.0 + mw + 30) as i32;
        let mut ty = view.offset.1 as i32;
        const COLS: [(&str, &str, i32); 7] = [
            ("n", "", 24),
            ("d_l", "m", 70),
            ("d_f", "m", 118),
            ("d_r", "m", 166),
            ("v_x", "m/s", 214),
            ("σ_l", "rad/s", 272),
            ("σ_r", "rad/s", 330),
        ];
        let right =
            |size: f64, c: RGBColor| figure::text(size, c).pos(Pos::new(HPos::Right, VPos::Top));
        let (head, unit, body) = (
            right(figure::NOTE_PX, figure::INK),
            right(figure::NOTE_PX - 2.0, figure::INK_SOFT),
            right(figure::NOTE_PX - 1.0, figure::INK),
        );
        for (name, u, cx) in COLS {
            figure::label(root, name, (tx + cx, ty), &head)?;
            figure::label(root, u, (tx + cx, ty + ROW_PX as i32), &unit)?;
        }
        ty += 2 * ROW_PX as i32 + 6;
        for (i, w) in wedges.iter().enumerate() {
            let [l, f, r, v] = w.sample.query();
            let cells = [
                format!("{}", i + 1),
                format!("{l:.2}"),
                format!("{f:.2}"),
                format!("{r:.2}"),
                format!("{v:.2}"),
                format!("{:.3}", w.sigma[0]),
                format!("{:.3}", w.sigma[1]),
            ];
            for (s, (_, _, cx)) in cells.iter().zip(COLS) {
                figure::label(root, s, (tx + cx, ty), &body)?;
            }
            ty += ROW_PX as i32;
        }
        ty += 12;
        let note = figure::text(figure::NOTE_PX - 1.0, figure::INK_SOFT);
        for line in [
            format!(
                "{} wedges, one per {:.2} m of path",
                wedges.len(),
                config.wedge_spacing_m
            ),
            format!(
                "path {:.2} m in {:.1} s, {:.0} px per m",
                trace.length(),
                trace.samples.last().map_or(0.0, |s| s.t),
                view.px_per_m
            ),
        ] {
            figure::label(root, &line, (tx, ty), &note)?;
            ty += ROW_PX as i32;
        }
        // The legend.
        ty += 10;
        let key =
            |c: RGBColor, y: i32| Rectangle::new([(tx, y + 2), (tx + 22, y + 13)], c.filled());
        let keys: [(RGBColor, &str); 5] = [
            (WEDGE_KEY, "σ wedge (width ∝ k·σ)"),
            (PATH, "path driven by the planner"),
            (ARROW, "heading"),
            (COST_HIGH, "costmap cells seen (lethal, inscribed)"),
            (SOLID, "walls and obstacles"),
        ];
        for (c, name) in keys {
            root.draw(&key(c, ty)).msg()?;
            figure::label(root, name, (tx + 30, ty), &note)?;
            ty += ROW_PX as i32 + 2;
        }
        root.draw(&Cross::new((tx + 11, ty + 8), 6, GOAL.stroke_width(3)))
            .msg()?;
        figure::label(root, "the true doorway goal", (tx + 30, ty), &note)?;
        Ok(())
    }
}

/// The colour of σ on the scale `0..=max` (viridis; magenta where σ is not finite).
pub fn sigma_colour(sigma: f32, max: f32) -> [u8; 3] {
    if !sigma.is_finite() {
        return [NO_VALUE.0, NO_VALUE.1, NO_VALUE.2];
    }
    let t = (sigma / max).clamp(0.0, 1.0) * (COLOUR_STOPS.len() - 1) as f32;
    let i = (t.floor() as usize).min(COLOUR_STOPS.len() - 2);
    let u = t - i as f32;
    let (a, b) = (COLOUR_STOPS[i], COLOUR_STOPS[i + 1]);
    std::array::from_fn(|c| (a[c] as f32 + (b[c] as f32 - a[c] as f32) * u).round() as u8)
}

/// The d of a σ-map cell's centre, m (cell 0 is [`MAP_D_MIN`]'s).
pub fn map_distance(cell: u32) -> f32 {
    MAP_D_MIN + (MAP_D_MAX - MAP_D_MIN) * (cell as f32 + 0.5) / MAP_CELLS as f32
}

/// The top-left pixel of the σ-map panel for speed row `row` (0, 1) and output `col`
/// (0: σ_l, 1: σ_r). Within a panel d_l grows to the right and d_r upward, one
/// [`MAP_CELL_PX`] square per cell.
pub fn panel_origin(row: u32, col: u32) -> (u32, u32) {
    (
        PANEL_LEFT + col * (PANEL_PX + PANEL_GAP),
        PANEL_TOP + row * (PANEL_PX + PANEL_GAP),
    )
}

/// The pixel at the centre of the σ-map cell for (d_l cell `i`, d_r cell `j`) in a panel.
pub fn map_cell_px(row: u32, col: u32, i: u32, j: u32) -> (u32, u32) {
    let (x, y) = panel_origin(row, col);
    (
        x + i * MAP_CELL_PX + MAP_CELL_PX / 2,
        y + (MAP_CELLS - 1 - j) * MAP_CELL_PX + MAP_CELL_PX / 2,
    )
}

/// A colour scale's top rounded up to a readable number, and the step between its ticks
/// (at most [`MAX_BAR_TICKS`] steps).
fn nice_scale(max: f32) -> (f32, f32) {
    if !(max.is_finite() && max > 0.0) {
        return (1.0, 0.25);
    }
    let mut step = 10f32.powf(max.log10().floor() - 1.0);
    for factor in [2.0, 2.5, 2.0, 2.0, 2.5, 2.0] {
        if (max / step).ceil() <= MAX_BAR_TICKS as f32 {
            break;
        }
        step *= factor;
    }
    ((max / step).ceil() * step, step)
}

/// Draws σ_l and σ_r over (d_l, d_r) at the two speeds on one colour scale, with axes,
/// ticks and a colour bar.
pub fn draw_sigma_maps(sigma: SigmaFn<'_>, config: &Fig4Config) -> Result<Image, Fig4Error> {
    config.validate()?;
    let n = MAP_CELLS as usize;
    // values[row][cell j·n + i] = (σ_l, σ_r) at d_l cell i, d_r cell j.
    let values: Vec<Vec<[f32; 2]>> = config
        .map_speeds
        .iter()
        .map(|&v| {
            (0..n * n)
                .map(|k| {
                    let (i, j) = ((k % n) as u32, (k / n) as u32);
                    sigma([map_distance(i), config.map_d_front, map_distance(j), v])
                })
                .collect()
        })
        .collect();
    let (max, step) = nice_scale(
        values
            .iter()
            .flatten()
            .flatten()
            .copied()
            .filter(|s| s.is_finite())
            .fold(0.0f32, f32::max),
    );
    figure::render(&SigmaMaps {
        values,
        max,
        step,
        config,
    })
    .map_err(draw_err("the sigma maps"))
}

struct SigmaMaps<'a> {
    values: Vec<Vec<[f32; 2]>>,
    max: f32,
    step: f32,
    config: &'a Fig4Config,
}

impl SigmaMaps<'_> {
    /// The colour bar's left edge, pixels.
    fn bar_x() -> u32 {
        panel_origin(0, 2).0 - PANEL_GAP + 40
    }
}

impl Figure for SigmaMaps<'_> {
    fn size(&self) -> (u32, u32) {
        let (_, bottom) = panel_origin(1, 0);
        (
            Self::bar_x() + COLOUR_BAR_W + 110,
            bottom + PANEL_PX + MAP_AXIS_PX + 10,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (max, step, config) = (self.max, self.step, self.config);
        let n = MAP_CELLS as usize;
        let range = MAP_D_MIN..MAP_D_MAX;
        for (row, vals) in self.values.iter().enumerate() {
            for col in 0..2u32 {
                let (x0, y0) = panel_origin(row as u32, col);
                for (k, s) in vals.iter().enumerate() {
                    let (i, j) = ((k % n) as u32, (k / n) as u32);
                    let x = (x0 + i * MAP_CELL_PX) as i32;
                    let y = (y0 + (MAP_CELLS - 1 - j) * MAP_CELL_PX) as i32;
                    let [r, g, b] = sigma_colour(s[col as usize], max);
                    root.draw(&Rectangle::new(
                        [(x, y), (x + MAP_CELL_PX as i32, y + MAP_CELL_PX as i32)],
                        RGBColor(r, g, b).filled(),
                    ))
                    .msg()?;
                }
                // Axes with ticks: the panel is the chart's plotting area, pixel for pixel.
                let area = root.clone().shrink(
                    (x0 - MAP_AXIS_PX, y0),
                    (PANEL_PX + MAP_AXIS_PX, PANEL_PX + MAP_AXIS_PX),
                );
                let mut chart = ChartBuilder::on(&area)
                    .x_label_area_size(MAP_AXIS_PX)
                    .y_label_area_size(MAP_AXIS_PX)
                    .build_cartesian_2d(range.clone(), range.clone())
                    .msg()?;
                figure::axes_only(&mut chart, "d_l (m)", "d_r (m)")?;
                root.draw(&Rectangle::new(
                    [
                        (x0 as i32 - 1, y0 as i32 - 1),
                        ((x0 + PANEL_PX) as i32, (y0 + PANEL_PX) as i32),
                    ],
                    BLACK,
                ))
                .msg()?;
                let name = if col == 0 { "σ_l" } else { "σ_r" };
                figure::label(
                    root,
                    &format!("{name} at v_x = {:.2} m/s", config.map_speeds[row]),
                    (x0 as i32, y0 as i32 - 26),
                    &figure::text(figure::LABEL_PX, figure::INK),
                )?;
            }
        }
        // The colour bar, 0 at the bottom, `max` at the top, as tall as both rows.
        let bar_x = Self::bar_x();
        let (_, top) = panel_origin(0, 0);
        let (_, bottom) = panel_origin(1, 0);
        let bar_h = bottom + PANEL_PX - top;
        for y in 0..bar_h {
            let s = max * (bar_h - 1 - y) as f32 / (bar_h - 1) as f32;
            let [r, g, b] = sigma_colour(s, max);
            root.draw(&Rectangle::new(
                [
                    (bar_x as i32, (top + y) as i32),
                    ((bar_x + COLOUR_BAR_W) as i32, (top + y + 1) as i32),
                ],
                RGBColor(r, g, b).filled(),
            ))
            .msg()?;
        }
        root.draw(&Rectangle::new(
            [
                (bar_x as i32 - 1, top as i32 - 1),
                ((bar_x + COLOUR_BAR_W) as i32, (top + bar_h) as i32),
            ],
            BLACK,
        ))
        .msg()?;
        let tick =
            figure::text(figure::TICK_PX, figure::INK).pos(Pos::new(HPos::Left, VPos::Center));
        let steps = (max / step).round() as u32;
        for k in 0..=steps {
            let s = step * k as f32;
            let y = (top + bar_h - 1 - (bar_h - 1) * k / steps.max(1)) as i32;
            let x = (bar_x + COLOUR_BAR_W) as i32;
            root.draw(&PathElement::new(vec![(x, y), (x + 5, y)], BLACK))
                .msg()?;
            figure::label(root, &figure::tick(s), (x + 8, y), &tick)?;
        }
        figure::label(
            root,
            "σ (rad/s)",
            (bar_x as i32 - 6, top as i32 - 26),
            &figure::text(figure::LABEL_PX, figure::INK),
        )?;
        // Title and the fixed feature.
        let label = if config.label.is_empty() {
            String::new()
        } else {
            format!(", model {}", config.label)
        };
        figure::label(
            root,
            &format!("Fig. 4: the learned σ over (d_l, d_r){label}"),
            (PANEL_LEFT as i32, 8),
            &figure::title(),
        )?;
        figure::label(
            root,
            &format!(
                "d_f = {:.2} m{}; one colour scale for all four panels",
                config.map_d_front,
                if (config.map_d_front - FeatureParams::default().max_distance).abs() < 1e-6 {
                    " (open: the features' cap)"
                } else {
                    ""
                }
            ),
            (PANEL_LEFT as i32, 40),
            &figure::text(figure::NOTE_PX, figure::INK_SOFT),
        )?;
        Ok(())
    }
}

/// What [`write_fig4`] drew.
#[derive(Debug, Clone)]
pub struct Fig4Output {
    /// The files written: [`WEDGES_FILE`], [`SIGMA_MAPS_FILE`], then the SVG beside each
    /// (same name, extension `svg`), in that order.
    pub files: Vec<PathBuf>,
    /// The path run.
    pub trace: PathTrace,
    /// The wedges drawn, in path order (numbered from 1 in the figure).
    pub wedges: Vec<Wedge>,
    /// How the wedge figure maps the world to pixels.
    pub view: TopDownView,
}

/// Draws both figures for `scene` with the model `sigma` and writes them into `out_dir`
/// (created if missing): [`WEDGES_FILE`] and [`SIGMA_MAPS_FILE`]. Nothing is written unless
/// both images were drawn and encoded; each file is replaced atomically.
pub fn write_fig4(
    sigma: SigmaFn<'_>,
    scene: &Arc<Scene>,
    config: &Fig4Config,
    out_dir: &Path,
) -> Result<Fig4Output, Fig4Error> {
    config.validate()?;
    let trace = trace_doorway_path(scene, config)?;
    let wedges = wedges(sigma, &trace, config);
    let (wedge_img, view) = draw_wedges(scene, &trace, &wedges, config)?;
    let maps = draw_sigma_maps(sigma, config)?;
    let encode = |img: &Image, what: &'static str| {
        img.encode_png().map_err(|e| draw_err(what)(e.to_string()))
    };
    let wedges_png = out_dir.join(WEDGES_FILE);
    let maps_png = out_dir.join(SIGMA_MAPS_FILE);
    let bytes = [
        (wedges_png.clone(), encode(&wedge_img, "the wedge figure")?),
        (maps_png.clone(), encode(&maps, "the sigma maps")?),
        (figure::svg_path(&wedges_png), wedge_img.svg.into_bytes()),
        (figure::svg_path(&maps_png), maps.svg.into_bytes()),
    ];
    let mut files = Vec::new();
    for (path, b) in bytes {
        write_atomically(&path, &b).map_err(|source| Fig4Error::Io {
            path: path.clone(),
            source,
        })?;
        files.push(path);
    }
    Ok(Fig4Output {
        files,
        trace,
        wedges,
        view,
    })
}
