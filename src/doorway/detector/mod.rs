//! The doorway detector of Derry & Argall (ICRA 2013), on the organised depth cloud alone.
//!
//! Steps (paper Sec. III-D), each using the structure of the problem instead of generic
//! RANSAC on the raw cloud:
//! 1. **Ground.** Gravity and the mount are known, so the floor is searched as the lowest
//!    dense horizontal band of a strided sample near z = 0 and refined by a least-squares
//!    plane (which absorbs a few degrees of pitch error). All later work happens in this
//!    levelled frame.
//! 2. **Walls.** Walls are vertical planes: the points in the wall height band are
//!    projected onto the floor into a 2-D grid and the dominant lines are found by a Hough
//!    transform, each refined by a weighted total-least-squares fit.
//! 3. **Gaps.** For every wall, the pixels' rays are followed to the wall's face plane:
//!    a ray returning a point on the plane is *wall*, one passing beyond it (a point behind
//!    it, or no return within range) is *open*, one stopped in front is *occluded*; one that
//!    came back "too near" where the face itself lies inside the camera's minimum range is
//!    *solid*, as a wall point is (the face, or something at it, stopped it). A gap is
//!    a run of non-wall positions bounded by observed wall on both sides (wall on the face
//!    plane, not a side wall crossing it behind the face), mostly observed
//!    open (an unobserved or occluded stretch is not a gap), with jambs reaching door
//!    height, whose width lies in the door range.
//! 4. **Door volume.** The points of the original, full-resolution cloud inside the box
//!    bounded by the floor, the door height, the gap's jambs and the wall's two faces are
//!    counted; the doorway is open if that count is below a small threshold.
//!
//! The result is expressed in the chair frame ([`Doorway`]), corrected for the mount pitch
//! error the ground fit found; [`Doorway::to_world`] moves it to the world frame. A cloud
//! without a doorway gives a [`NoDoorway`] reason, never a panic or an invented goal.
//!
//! One private module per step: `ground` (and the levelled `frame` it defines), `walls`,
//! `gaps`, `volume`, and `score`, the confidence (its weights are fields of
//! [`DetectorParams`], in `params`) and the order of the doorways found; `result` holds
//! what [`detect`] reports.

mod accumulate;
mod frame;
mod gaps;
mod ground;
mod params;
mod result;
mod score;
mod volume;
mod walls;

pub use accumulate::DoorwayAccumulator;
pub use params::DetectorParams;
pub use result::{DetectionResult, Doorway, GapReport, GroundPlane, NoDoorway, WallLine};

use std::ops::Range;

use crate::pointcloud::{PixelStatus, PointCloud};
use frame::Frame;
use gaps::Gap;
use ground::Level;

/// Detects open doorways in an organised cloud (chair frame). See the module docs.
pub fn detect(cloud: &PointCloud, params: &DetectorParams) -> DetectionResult {
    let Prepared {
        depth,
        ground,
        frame,
    } = match prepare(cloud, params, 0..cloud.width as usize) {
        Ok(p) => p,
        Err(reason) => return DetectionResult::none(reason),
    };

    // 2. Walls.
    let walls = walls::find_walls(cloud, &depth, &frame, params);
    if walls.is_empty() {
        return DetectionResult {
            ground: Some(ground),
            ..DetectionResult::none(NoDoorway::NoWall)
        };
    }

    // 3 and 4. Gaps and door volumes.
    let mut gaps = Vec::new();
    let mut found: Vec<(Doorway, f32)> = Vec::new();
    for (wi, wall) in walls.iter().enumerate() {
        for cand in gaps::scan_wall(cloud, &depth, &frame, wall, params) {
            let (report, doorway) = examine_gap(cloud, &depth, &frame, wi, wall, &cand, params);
            found.extend(doorway);
            gaps.push(report);
        }
    }
    conclude(found, gaps, walls, ground, params)
}

/// The result from the doorways found (with their tie-break costs) and the gaps examined:
/// ranked doorways, or the most informative reason why there is none.
fn conclude(
    found: Vec<(Doorway, f32)>,
    gaps: Vec<GapReport>,
    walls: Vec<WallLine>,
    ground: GroundPlane,
    params: &DetectorParams,
) -> DetectionResult {
    if found.is_empty() {
        let reason = if walls.is_empty() {
            NoDoorway::NoWall
        } else {
            score::summarise(&gaps, walls.len(), params)
        };
        return DetectionResult {
            doorways: Vec::new(),
            reason: Some(reason),
            ground: Some(ground),
            walls,
            gaps,
        };
    }
    // Highest confidence first; near-ties go to the nearest, most frontal doorway.
    let doorways = score::rank(found, params);
    DetectionResult {
        doorways,
        reason: None,
        ground: Some(ground),
        walls,
        gaps,
    }
}

/// What every detection starts from: the optical depth of every pixel, the ground and the
/// levelled frame's ray tables.
struct Prepared {
    /// Optical depth of every valid pixel (NaN elsewhere).
    depth: Vec<f32>,
    ground: GroundPlane,
    frame: Frame,
}

/// Checks the cloud and finds the ground (step 1); why there is no doorway when that fails.
/// Only the columns `cols` are read (a region of interest; `0..width` for the whole frame).
fn prepare(
    cloud: &PointCloud,
    params: &DetectorParams,
    cols: Range<usize>,
) -> Result<Prepared, NoDoorway> {
    let (w, h) = (cloud.width as usize, cloud.height as usize);
    if w == 0 || h == 0 || cloud.points.len() != w * h || cloud.status.len() != w * h {
        return Err(NoDoorway::EmptyCloud);
    }
    let cam = cloud.camera;
    if cam.width != cloud.width
        || cam.height != cloud.height
        || !cam.origin.is_finite()
        || !(cam.fx > 0.0 && cam.fy > 0.0)
    {
        return Err(NoDoorway::EmptyCloud);
    }
    let fwd = cam.forward();
    let cols = cols.start.min(w)..cols.end.min(w);
    let mut depth = vec![f32::NAN; w * h];
    let mut any = false;
    let (o, f) = (cam.origin, fwd);
    for v in 0..h {
        let row = v * w + cols.start..v * w + cols.end;
        // Branch-free, so that the loop vectorises: the same depths as computing them only
        // for the valid pixels.
        for ((d, p), s) in depth[row.clone()]
            .iter_mut()
            .zip(&cloud.points[row.clone()])
            .zip(&cloud.status[row])
        {
            let valid = (*s == PixelStatus::Valid) & p.is_finite();
            let t = (p.x - o.x) * f.x + (p.y - o.y) * f.y + (p.z - o.z) * f.z;
            *d = if valid { t } else { f32::NAN };
            any |= valid;
        }
    }
    if !any {
        return Err(NoDoorway::AllInvalid { pixels: w * h });
    }
    // 1. Ground.
    let ground = ground::fit_ground(cloud, params, &cols)?;
    let level = Level::new(&ground, cam.origin);
    let frame = Frame::new(cloud, &level, cols);
    Ok(Prepared {
        depth,
        ground,
        frame,
    })
}

/// Tests one gap of `wall` (index `wi`) against the door width, the observed fraction, the
/// jambs and the door volume: its report, and the doorway with its tie-break cost if it
/// passed.
fn examine_gap(
    cloud: &PointCloud,
    depth: &[f32],
    frame: &Frame,
    wi: usize,
    wall: &WallLine,
    cand: &Gap,
    params: &DetectorParams,
) -> (GapReport, Option<(Doorway, f32)>) {
    let mut report = GapReport {
        wall: wi,
        width_m: cand.width,
        observed: cand.observed,
        volume_points: 0,
        rejected: None,
    };
    let (lo, hi) = (
        params.min_door_width_m - params.width_tolerance_m,
        params.max_door_width_m + params.width_tolerance_m,
    );
    if cand.width < lo || cand.width > hi {
        report.rejected = Some(NoDoorway::NoGapOfDoorWidth {
            min_m: params.min_door_width_m,
            max_m: params.max_door_width_m,
            widths_m: vec![cand.width],
        });
        return (report, None);
    }
    if cand.observed < params.min_observed_fraction {
        report.rejected = Some(NoDoorway::GapNotObserved);
        return (report, None);
    }
    if !cand.jambs_tall {
        report.rejected = Some(NoDoorway::JambsTooLow);
        return (report, None);
    }
    let (points, rays) = volume::door_volume(cloud, depth, frame, wall, cand, params);
    report.volume_points = points;
    let limit = volume::compute_volume_limit(params, rays);
    if points as f32 > limit {
        report.rejected = Some(NoDoorway::GapOccupied { points });
        return (report, None);
    }
    // The same test on the (strided, possibly accumulated) scan's bins: it also covers a
    // door volume that was seen in earlier frames and is out of this one's view.
    let scanned = cand.inner_points as usize;
    if scanned as f32 > volume::compute_volume_limit(params, cand.inner_rays as usize) {
        report.volume_points = report.volume_points.max(scanned);
        report.rejected = Some(NoDoorway::GapOccupied { points: scanned });
        return (report, None);
    }
    let confidence = score::score_confidence(cand, points, limit, params);
    let d = frame.doorway_to_chair(wall, cand);
    let doorway = Doorway { confidence, ..d };
    let cost = score::measure_tie_cost(&doorway, cloud.camera.origin.truncate());
    (report, Some((doorway, cost)))
}

/// The image columns of a region of interest around a tracked doorway (world frame) seen by
/// `camera` from a chair at `pose` (world): the columns its opening, widened by
/// [`DetectorParams::roi_margin_m`] on each side and [`DetectorParams::roi_depth_m`] in
/// front and behind, projects to from the floor to the door height, padded by
/// [`DetectorParams::roi_pad_px`]. `None` (read the full frame) when any of it is behind or
/// too near the camera, when none of it is in the image, or when the region is wider than
/// [`DetectorParams::roi_max_fraction`] of the image.
pub fn roi_columns(
    camera: &crate::pointcloud::CameraModel,
    pose: crate::geom::Pose2,
    doorway: &Doorway,
    params: &DetectorParams,
) -> Option<Range<u32>> {
    use glam::{Vec2, Vec3};
    let (n, along) = (doorway.normal.normalize_or_zero(), doorway.normal.perp());
    if n == Vec2::ZERO || !doorway.center.is_finite() || !doorway.width.is_finite() {
        return None;
    }
    let half = 0.5 * doorway.width + params.roi_margin_m;
    let (sp, cp) = camera.pitch.sin_cos();
    let (mut u0, mut u1) = (f32::INFINITY, f32::NEG_INFINITY);
    for s in [-half, half] {
        for dn in [-params.roi_depth_m, params.roi_depth_m] {
            let q = pose.inverse_transform_point(doorway.center + along * s + n * dn);
            for z in [0.0, params.door_height_m] {
                let pc = Vec3::new(q.x, q.y, z) - camera.origin;
                let zc = pc.x * cp + pc.z * sp;
                if zc.is_nan() || zc <= params.min_projection_depth_m {
                    return None;
                }
                let px = camera.cx + camera.fx * (-pc.y) / zc;
                u0 = u0.min(px);
                u1 = u1.max(px);
            }
        }
    }
    let pad = params.roi_pad_px as f32;
    let w = camera.width as f32;
    let (u0, u1) = ((u0 - pad).floor().max(0.0), (u1 + pad).ceil().min(w));
    if u1.is_nan() || u0.is_nan() || u1 <= u0 || u1 - u0 > params.roi_max_fraction * w {
        return None;
    }
    Some(u0 as u32..u1 as u32)
}
