//! A layout in its own frame (the target door's centre at the origin, its wall along x, the
//! chair on the −y side), and how it is placed in the world and written.
//!
//! Families build a [`Layout`]; [`Layout::place`] draws a rotation and a translation (and
//! applies the family's mirror), rounds every number to [`ROUND_M`] or [`ROUND_DEG`], and
//! [`Placed::finish`] writes the RON text and the index row.

use glam::Vec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::{Family, Generated, SceneInfo};
use crate::chair::ChairParams;
use crate::geom::{Pose2, wrap_angle};
use crate::scene::{Doorway, Obstacle, SCENE_FORMAT_VERSION, Scene, SceneFile, StartPose, Wall};

/// Lengths are written rounded to this, m (1 mm).
pub const ROUND_M: f64 = 0.001;

/// Angles are written rounded to this, degrees.
pub const ROUND_DEG: f64 = 0.01;

/// Half the side of the square the layout's origin (the target door's centre) is placed in,
/// m: scenes land anywhere within ±10 m of the world origin.
pub const PLACE_TRANSLATION_M: f32 = 10.0;

/// Wall height of every generated wall, m (the format's default).
pub const WALL_HEIGHT_M: f32 = 2.4;

/// Lintel of every generated doorway, m (a 6'8" door, the format's default).
pub const LINTEL_M: f32 = 2.03;

/// Rounds a length to [`ROUND_M`] (in f64, so the written decimal is exact); never −0.
pub fn mm(v: f32) -> f32 {
    ((f64::from(v) / ROUND_M).round() * ROUND_M) as f32 + 0.0
}

fn round_deg(v: f32) -> f32 {
    ((f64::from(v) / ROUND_DEG).round() * ROUND_DEG) as f32 + 0.0
}

/// An opening in the door wall, in the layout frame.
#[derive(Debug, Clone)]
pub(super) struct Opening {
    pub id: String,
    /// x of its centre (the wall runs along x at y = 0).
    pub center_x: f32,
    pub width: f32,
    pub closed: bool,
}

/// A scene in the layout frame, before it is placed.
#[derive(Debug, Clone)]
pub(super) struct Layout {
    pub walls: Vec<Wall>,
    pub obstacles: Vec<Obstacle>,
    pub start: Pose2,
    pub target: Option<String>,
    /// Mirror x → −x before rotating (the corridor's door on the chair's other side).
    pub mirror: bool,
    /// Clear width of the target, closed door or gap.
    pub door_width: Option<f32>,
    /// Thickness of the door wall.
    pub wall_thickness: f32,
    /// Clear width of a corridor or hallway.
    pub passage_width: Option<f32>,
    /// Openings in the door wall.
    pub doors: usize,
    pub description: String,
}

/// A layout with its placement drawn.
pub(super) struct Placed {
    layout: Layout,
    rotation: f32,
    translation: Vec2,
}

/// A wall segment in the layout frame with the generator's height and no openings.
pub(super) fn wall(from: (f32, f32), to: (f32, f32), thickness: f32) -> Wall {
    Wall {
        from,
        to,
        thickness,
        height: WALL_HEIGHT_M,
        doorways: Vec::new(),
    }
}

/// The door wall along y = 0 from `x_lo` to `x_hi`, with `openings`.
pub(super) fn door_wall(x_lo: f32, x_hi: f32, thickness: f32, openings: &[Opening]) -> Wall {
    let mut w = wall((x_lo, 0.0), (x_hi, 0.0), thickness);
    w.doorways = openings
        .iter()
        .map(|o| Doorway {
            id: o.id.clone(),
            offset: o.center_x - x_lo,
            width: o.width,
            lintel: LINTEL_M,
            closed: o.closed,
        })
        .collect();
    w
}

/// The layout's walls and obstacles as a scene (for clearance queries while sampling the
/// start), with the start put where nothing is.
pub(super) fn geometry(
    walls: &[Wall],
    obstacles: &[Obstacle],
    chair: &ChairParams,
) -> Result<Scene, String> {
    let far = walls
        .iter()
        .flat_map(|w| [w.from.0, w.from.1, w.to.0, w.to.1])
        .fold(0.0f32, |m, v| m.max(v.abs()))
        + 10.0;
    let file = SceneFile {
        version: SCENE_FORMAT_VERSION,
        name: "layout".into(),
        description: String::new(),
        walls: walls.to_vec(),
        obstacles: obstacles.to_vec(),
        start: StartPose {
            x: far,
            y: far,
            theta_deg: 0.0,
        },
        target_doorway: None,
    };
    Scene::from_file(file, chair).map_err(|(place, msg)| format!("{place}: {msg}"))
}

impl Layout {
    /// Draws the placement: a rotation in [0°, 360°) and a translation within
    /// ±[`PLACE_TRANSLATION_M`].
    pub fn place(self, rng: &mut ChaCha8Rng) -> Placed {
        let rotation = round_deg(rng.random_range(0.0f32..360.0)) % 360.0;
        let t = PLACE_TRANSLATION_M;
        let translation = Vec2::new(mm(rng.random_range(-t..=t)), mm(rng.random_range(-t..=t)));
        Placed {
            layout: self,
            rotation,
            translation,
        }
    }
}

impl Placed {
    fn point(&self, p: (f32, f32)) -> (f32, f32) {
        let x = if self.layout.mirror { -p.0 } else { p.0 };
        let q = Vec2::from_angle(self.rotation.to_radians()).rotate(Vec2::new(x, p.1))
            + self.translation;
        (mm(q.x), mm(q.y))
    }

    /// A heading in degrees.
    fn angle_deg(&self, a: f32) -> f32 {
        let a = if self.layout.mirror { 180.0 - a } else { a };
        let r = (a + self.rotation).rem_euclid(360.0);
        let r = if r > 180.0 { r - 360.0 } else { r };
        round_deg(r)
    }

    /// The scene file, its text and its index row.
    pub fn finish(
        self,
        family: Family,
        seed: u64,
        index: usize,
        name: &str,
    ) -> Result<Generated, String> {
        let l = &self.layout;
        let walls: Vec<Wall> = l
            .walls
            .iter()
            .map(|w| Wall {
                from: self.point(w.from),
                to: self.point(w.to),
                thickness: mm(w.thickness),
                height: w.height,
                doorways: w
                    .doorways
                    .iter()
                    .map(|d| Doorway {
                        offset: mm(d.offset),
                        width: mm(d.width),
                        ..d.clone()
                    })
                    .collect(),
            })
            .collect();
        let obstacles: Vec<Obstacle> = l
            .obstacles
            .iter()
            .map(|o| match *o {
                Obstacle::Box {
                    center,
                    size,
                    yaw_deg,
                    height,
                } => Obstacle::Box {
                    center: self.point(center),
                    size: (mm(size.0), mm(size.1)),
                    yaw_deg: self.angle_deg(yaw_deg),
                    height: mm(height),
                },
                Obstacle::Cylinder {
                    center,
                    radius,
                    height,
                } => Obstacle::Cylinder {
                    center: self.point(center),
                    radius: mm(radius),
                    height: mm(height),
                },
            })
            .collect();
        let (sx, sy) = self.point((l.start.x, l.start.y));
        let start = StartPose {
            x: sx,
            y: sy,
            theta_deg: self.angle_deg(l.start.theta.to_degrees()),
        };
        let file = SceneFile {
            version: SCENE_FORMAT_VERSION,
            name: name.to_string(),
            description: l.description.clone(),
            walls,
            obstacles,
            start,
            target_doorway: l.target.clone(),
        };
        let body = ron::ser::to_string_pretty(
            &file,
            ron::ser::PrettyConfig::new()
                .depth_limit(2)
                .indentor("    ".to_string()),
        )
        .map_err(|e| format!("cannot write RON: {e}"))?;
        let text = format!(
            "// Generated by `blendchair scenes generate`: family {family}, seed {seed}, index {index}.\n\
             // {}\n\
             // Units: metres and degrees. World frame: x east, y north. Format: scenes/README.md.\n\
             {body}\n",
            l.description
        );
        // Where the target door (or, in a negative, the would-be door) lies in the world.
        let c = Vec2::from(self.point((0.0, 0.0)));
        let n = Vec2::from_angle(self.rotation.to_radians()).rotate(Vec2::Y);
        let p = Vec2::new(start.x, start.y);
        let theta = start.theta_deg.to_radians();
        let rel = p - c;
        let info = SceneInfo {
            file: format!("{name}.ron"),
            name: name.to_string(),
            family: family.name().to_string(),
            seed,
            index,
            target: l.target.clone().unwrap_or_default(),
            door_width_m: l.door_width.map(mm),
            wall_thickness_m: mm(l.wall_thickness),
            passage_width_m: l.passage_width.map(mm),
            doors: l.doors,
            obstacles: file.obstacles.len(),
            start_x: start.x,
            start_y: start.y,
            start_theta_deg: start.theta_deg,
            start_depth_m: mm(-rel.dot(n)),
            start_lateral_m: mm(rel.dot(n.perp())),
            start_yaw_deg: round_deg(wrap_angle(theta - (c - p).to_angle()).to_degrees()),
            start_turn_deg: round_deg(wrap_angle(theta - n.to_angle()).to_degrees()),
            rotation_deg: self.rotation,
            mirrored: l.mirror,
        };
        Ok(Generated { text, file, info })
    }
}
