//! The levelled frame's per-frame ray tables, shared by the walls, gaps and volume steps,
//! and the view of one wall from the camera.

use std::ops::Range;

use glam::{Mat3, Vec2, Vec3};

use super::gaps::Gap;
use super::ground::Level;
use super::params::MAX_REACH_M;
use super::result::{Doorway, WallLine};
use crate::pointcloud::PointCloud;

/// The floor-plan grids of the walls and gaps steps reach this far beyond the camera's
/// maximum range, metres.
const GRID_MARGIN_M: f32 = 0.5;

/// A horizontal length below this is zero (the top ray's slope guard).
const MIN_HORIZONTAL_M: f32 = 1e-6;

/// Per-frame ray tables in the levelled frame: the ray of pixel (u, v) is `row[v] + col[u]`
/// and a pixel at optical depth t sits at `origin + t·ray`, at height `origin.z + t·ray.z`
/// above the floor.
pub(super) struct Frame {
    /// Chair → levelled rotation (see [`Level`]).
    pub(super) rot: Mat3,
    /// Height of the floor in the levelled frame.
    pub(super) floor_z: f32,
    /// Camera centre, levelled, with z the height above the floor.
    pub(super) origin: Vec3,
    /// Per-row part of the rays.
    pub(super) row: Vec<Vec3>,
    /// Per-column part of the rays.
    pub(super) col: Vec<Vec3>,
    /// Farthest optical depth considered, metres (the camera's, at most [`MAX_REACH_M`]).
    pub(super) max_range: f32,
    /// The camera's nearest usable optical depth, metres (0 when not finite).
    pub(super) min_range: f32,
    /// Steepest upward slope (rise per horizontal metre) the camera sees.
    pub(super) top_slope: f32,
    /// The image columns the detector reads (all of them, or a region of interest).
    pub(super) cols: Range<usize>,
}

impl Frame {
    /// The ray tables of `cloud` in the levelled frame `level`.
    pub(super) fn new(cloud: &PointCloud, level: &Level, cols: Range<usize>) -> Self {
        let cam = cloud.camera;
        let (sp, cp) = cam.pitch.sin_cos();
        let r = level.rot;
        let row: Vec<Vec3> = (0..cloud.height)
            .map(|v| {
                let b = (v as f32 + 0.5 - cam.cy) / cam.fy;
                r * Vec3::new(cp + b * sp, 0.0, sp - b * cp)
            })
            .collect();
        let col: Vec<Vec3> = (0..cloud.width)
            .map(|u| r * Vec3::new(0.0, -(u as f32 + 0.5 - cam.cx) / cam.fx, 0.0))
            .collect();
        let origin = Vec3::new(cam.origin.x, cam.origin.y, cam.origin.z - level.floor_z);
        let top = row[0] + col[col.len() / 2];
        let top_slope = top.z / top.truncate().length().max(MIN_HORIZONTAL_M);
        Self {
            rot: r,
            floor_z: level.floor_z,
            origin,
            row,
            col,
            max_range: if cam.max_range.is_finite() && cam.max_range > 0.0 {
                cam.max_range.min(MAX_REACH_M)
            } else {
                MAX_REACH_M
            },
            min_range: if cam.min_range.is_finite() {
                cam.min_range.max(0.0)
            } else {
                0.0
            },
            top_slope,
            cols,
        }
    }

    /// The columns of [`Self::cols`] on a pixel stride of the whole image (the same pixels
    /// a full frame's strided loops visit).
    pub(super) fn columns(&self, stride: usize) -> std::iter::StepBy<Range<usize>> {
        strided(&self.cols, stride)
    }

    /// The doorway of a gap, in the chair frame, its centre half the measured thickness
    /// behind the face. The levelled frame is the chair frame
    /// corrected for a mount pitch error (a rotation about the camera's centre), so its
    /// floor-plan coordinates are the chair frame's.
    pub(super) fn doorway_to_chair(&self, wall: &WallLine, gap: &Gap) -> Doorway {
        let n = wall.normal;
        let along = n.perp();
        let foot = n * wall.rho;
        let centre = foot + along * (0.5 * (gap.u_left + gap.u_right)) + n * (0.5 * gap.thickness);
        Doorway {
            center: centre,
            normal: n,
            width: gap.u_right - gap.u_left,
            confidence: 0.0,
        }
    }

    /// Half the side of the floor-plan grids around the camera, metres: the maximum range
    /// plus a margin.
    pub(super) fn reach(&self) -> f32 {
        self.max_range + GRID_MARGIN_M
    }
}

/// One wall seen from the camera: its normal and direction, the camera's distance to its
/// face and the camera's position along it (relative to the wall's foot point n·rho).
#[derive(Debug, Clone, Copy)]
pub(super) struct WallView {
    /// Unit normal, away from the camera.
    pub(super) n: Vec2,
    /// Unit direction along the wall (the normal turned left).
    pub(super) along: Vec2,
    /// The camera's signed distance to the face, metres.
    pub(super) gap0: f32,
    /// The camera's position along the wall, metres.
    pub(super) u_cam: f32,
}

impl WallView {
    /// The view of `wall` from the camera of `frame`.
    pub(super) fn new(frame: &Frame, wall: &WallLine) -> Self {
        let n = wall.normal;
        let along = n.perp();
        let oh = frame.origin.truncate();
        Self {
            n,
            along,
            gap0: wall.rho - n.dot(oh),
            u_cam: along.dot(oh - n * wall.rho),
        }
    }
}

/// The columns of `cols` on a stride of the whole image (multiples of `stride`).
pub(super) fn strided(cols: &Range<usize>, stride: usize) -> std::iter::StepBy<Range<usize>> {
    let s = stride.max(1);
    (cols.start.div_ceil(s) * s..cols.end).step_by(s)
}
