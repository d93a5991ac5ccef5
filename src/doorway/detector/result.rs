//! What the detector reports: the [`Doorway`]s it found, or why there is none
//! ([`NoDoorway`]), with the ground, walls and gaps it saw on the way.

use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use crate::geom::Pose2;

/// A detected doorway.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Doorway {
    /// Centre of the opening on the floor, on the wall's centre line (mid-thickness).
    pub center: Vec2,
    /// Unit normal of the wall, pointing away from the chair (the way through).
    pub normal: Vec2,
    /// Clear width between the jambs, metres.
    pub width: f32,
    /// How sure the detector is, in [0, 1]: a weighted sum of how much of the gap was seen
    /// through, how much wall was seen beside each jamb (up to 20 cm), how empty the door
    /// volume is against its threshold, plus a bonus when the lintel was seen.
    pub confidence: f32,
}

impl Doorway {
    /// The doorway, given in the frame of `pose` (e.g. the chair frame with the chair's
    /// world pose), expressed in the parent (world) frame.
    pub fn to_world(&self, pose: Pose2) -> Doorway {
        Doorway {
            center: pose.transform_point(self.center),
            normal: pose.transform_vector(self.normal),
            ..*self
        }
    }

    /// The doorway, given in the world frame, expressed in the frame of `pose`.
    pub fn to_local(&self, pose: Pose2) -> Doorway {
        Doorway {
            center: pose.inverse_transform_point(self.center),
            normal: Vec2::from_angle(-pose.theta).rotate(self.normal),
            ..*self
        }
    }

    /// Errors of this (world-frame) doorway against a ground truth: centre distance (m),
    /// angle between the normals (degrees), width difference (m).
    pub fn errors_against(&self, truth: &crate::scene::DoorwayTruth) -> (f32, f32, f32) {
        let heading = self
            .normal
            .normalize_or_zero()
            .dot(truth.normal)
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        (
            self.center.distance(truth.center),
            heading,
            (self.width - truth.width).abs(),
        )
    }

    /// Heading of the normal, radians.
    pub fn heading(&self) -> f32 {
        self.normal.y.atan2(self.normal.x)
    }
}

/// Why no doorway was detected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NoDoorway {
    /// The cloud has no pixels (or its buffers and camera disagree).
    #[error("the point cloud is empty")]
    EmptyCloud,
    /// No image column was read: the frame's region of interest is empty (the simulation
    /// reads none while the tracked doorway is out of the camera's view,
    /// [`DetectorParams::skip_out_of_view`](super::DetectorParams)).
    #[error("no image column was read (the tracked doorway is out of the camera's view)")]
    NoColumnsRead,
    /// No pixel holds a usable point.
    #[error("the point cloud has no valid point (all {pixels} pixels are invalid or not finite)")]
    AllInvalid {
        /// Pixels in the cloud.
        pixels: usize,
    },
    /// Too few floor points for a ground plane (or a plane too tilted).
    #[error(
        "no ground plane: {inliers} floor points found near the expected floor height, at least {needed} needed"
    )]
    NoGround {
        /// Floor points found.
        inliers: usize,
        /// Floor points needed.
        needed: usize,
    },
    /// No vertical plane was found.
    #[error("no wall (vertical plane) found")]
    NoWall,
    /// No wall has a gap with wall on both sides.
    #[error("no gap bounded by wall on both sides in any of the {walls} walls")]
    NoGap {
        /// Walls examined.
        walls: usize,
    },
    /// Every gap is too narrow or too wide for a door.
    #[error("no gap of door width ({min_m:.2}–{max_m:.2} m); gap widths seen: {widths_m:?}")]
    NoGapOfDoorWidth {
        /// Narrowest door width, metres.
        min_m: f32,
        /// Widest door width, metres.
        max_m: f32,
        /// The gap widths seen, metres.
        widths_m: Vec<f32>,
    },
    /// The gaps of door width were not seen through enough.
    #[error("the gaps of door width were not observed through (occluded or out of view)")]
    GapNotObserved,
    /// The gaps of door width have jambs below door-frame height.
    #[error("the gaps of door width have jambs too low to be door frames")]
    JambsTooLow,
    /// Something stands in the door volume of every gap of door width.
    #[error("the gaps of door width are occupied ({points} points inside the door volume)")]
    GapOccupied {
        /// Points in the door volume (the most of any gap).
        points: usize,
    },
}

/// The fitted floor, in the chair frame: the points p with `normal·p = offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundPlane {
    /// Unit normal in the chair frame (≈ +z).
    pub normal: Vec3,
    /// Height of the plane above the chair frame's origin along the normal, metres.
    pub offset: f32,
    /// Floor inliers in the strided sample.
    pub inliers: usize,
}

/// A wall found in the levelled floor plan (the chair frame corrected for the mount's pitch
/// error): the floor-plan points q with `normal·q = rho` lie on its near face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallLine {
    /// Unit normal, pointing away from the camera.
    pub normal: Vec2,
    /// Distance of the near face from the chair frame's origin along `normal`, metres.
    pub rho: f32,
    /// Total length of its grid cells, metres.
    pub length_m: f32,
}

/// A gap that was examined, with what became of it.
#[derive(Debug, Clone, PartialEq)]
pub struct GapReport {
    /// Index of the wall in [`DetectionResult::walls`].
    pub wall: usize,
    /// Width between its jambs, metres.
    pub width_m: f32,
    /// Fraction of the gap seen through.
    pub observed: f32,
    /// Points found in the door volume (only counted for gaps that got that far).
    pub volume_points: usize,
    /// `None` if it became a doorway, else why not.
    pub rejected: Option<NoDoorway>,
}

/// What [`detect`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionResult {
    /// Open doorways in the chair frame, the chosen one first; empty exactly when
    /// `reason` is set.
    pub doorways: Vec<Doorway>,
    /// Why there is no doorway.
    pub reason: Option<NoDoorway>,
    /// The floor, if one was found.
    pub ground: Option<GroundPlane>,
    /// The walls found.
    pub walls: Vec<WallLine>,
    /// Every gap examined, with what became of it.
    pub gaps: Vec<GapReport>,
}

impl DetectionResult {
    /// The chosen doorway.
    pub fn best(&self) -> Option<&Doorway> {
        self.doorways.first()
    }

    pub(super) fn none(reason: NoDoorway) -> Self {
        Self {
            doorways: Vec::new(),
            reason: Some(reason),
            ground: None,
            walls: Vec::new(),
            gaps: Vec::new(),
        }
    }
}
