//! The scene file format (RON), as serde types. See `scenes/README.md` for the user guide.

use glam::Vec2;
use serde::{Deserialize, Serialize};

use crate::geom::Pose2;

/// Current version of the scene format; files must say which one they are written in.
pub const SCENE_FORMAT_VERSION: u32 = 1;

/// A whole scene: static geometry with heights, the chair's start pose and which
/// doorway is the ground truth for tests and evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Format version; must equal [`SCENE_FORMAT_VERSION`].
    pub version: u32,
    /// Short machine-friendly name (used in reports).
    pub name: String,
    /// One line for people.
    #[serde(default)]
    pub description: String,
    /// Walls, each possibly with doorways cut into it.
    #[serde(default)]
    pub walls: Vec<Wall>,
    /// Free-standing obstacles.
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// Where the chair starts (x, y in metres; theta in degrees).
    pub start: StartPose,
    /// The `id` of the doorway that is the task's ground truth, if any.
    #[serde(default)]
    pub target_doorway: Option<String>,
}

/// The start pose as written in a file: heading in degrees for people.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartPose {
    pub x: f32,
    pub y: f32,
    /// Heading in degrees, counter-clockwise from +x.
    pub theta_deg: f32,
}

impl StartPose {
    pub fn pose(&self) -> Pose2 {
        Pose2::new(self.x, self.y, self.theta_deg.to_radians())
    }
}

/// A straight wall: a segment with thickness (centred on the segment) and height.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    /// One end of the wall's centre line.
    pub from: (f32, f32),
    /// The other end.
    pub to: (f32, f32),
    /// Thickness in metres (default 0.12 m, a framed interior wall).
    #[serde(default = "default_wall_thickness")]
    pub thickness: f32,
    /// Height in metres (default 2.4 m).
    #[serde(default = "default_wall_height")]
    pub height: f32,
    /// Openings cut into this wall.
    #[serde(default)]
    pub doorways: Vec<Doorway>,
}

/// An opening in a wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Doorway {
    /// Name used by `target_doorway`.
    pub id: String,
    /// Distance from the wall's `from` end to the centre of the opening, metres.
    pub offset: f32,
    /// Clear width of the opening, metres (ADA: at least 0.815 m).
    pub width: f32,
    /// Height of the underside of the lintel above the floor (default 2.03 m, a
    /// standard 6'8" door).
    #[serde(default = "default_lintel")]
    pub lintel: f32,
    /// A door leaf closing the opening (a closed door is not a doorway to drive through).
    #[serde(default)]
    pub closed: bool,
}

/// A free-standing obstacle standing on the floor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Obstacle {
    /// A box: centre, full size (x, y) in its own frame, yaw in degrees, height.
    Box {
        center: (f32, f32),
        size: (f32, f32),
        #[serde(default)]
        yaw_deg: f32,
        height: f32,
    },
    /// An upright cylinder: centre, radius, height.
    Cylinder {
        center: (f32, f32),
        radius: f32,
        height: f32,
    },
}

fn default_wall_thickness() -> f32 {
    0.12
}
fn default_wall_height() -> f32 {
    2.4
}
fn default_lintel() -> f32 {
    2.03
}

pub(crate) fn v2(p: (f32, f32)) -> Vec2 {
    Vec2::new(p.0, p.1)
}
