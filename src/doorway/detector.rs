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
//!    it, or no return within range) is *open*, one stopped in front is *occluded*. A gap is
//!    a run of non-wall positions bounded by observed wall on both sides, mostly observed
//!    open (an unobserved or occluded stretch is not a gap), with jambs reaching door
//!    height, whose width lies in the door range.
//! 4. **Door volume.** The points of the original, full-resolution cloud inside the box
//!    bounded by the floor, the door height, the gap's jambs and the wall's two faces are
//!    counted; the doorway is open if that count is below a small threshold.
//!
//! The result is expressed in the chair frame ([`Doorway`]), corrected for the mount pitch
//! error the ground fit found; [`Doorway::to_world`] moves it to the world frame. A cloud without a doorway gives a [`NoDoorway`] reason, never
//! a panic or an invented goal.

use glam::{Mat3, Quat, Vec2, Vec3};
use serde::{Deserialize, Serialize};

use crate::geom::Pose2;
use crate::sensors::depth::{PixelStatus, PointCloud};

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
    #[error("the point cloud is empty")]
    EmptyCloud,
    #[error("the point cloud has no valid point (all {pixels} pixels are invalid or not finite)")]
    AllInvalid { pixels: usize },
    #[error(
        "no ground plane: {inliers} floor points found near the expected floor height, at least {needed} needed"
    )]
    NoGround { inliers: usize, needed: usize },
    #[error("no wall (vertical plane) found")]
    NoWall,
    #[error("no gap bounded by wall on both sides in any of the {walls} walls")]
    NoGap { walls: usize },
    #[error("no gap of door width ({min_m:.2}–{max_m:.2} m); gap widths seen: {widths_m:?}")]
    NoGapOfDoorWidth {
        min_m: f32,
        max_m: f32,
        widths_m: Vec<f32>,
    },
    #[error("the gaps of door width were not observed through (occluded or out of view)")]
    GapNotObserved,
    #[error("the gaps of door width have jambs too low to be door frames")]
    JambsTooLow,
    #[error("the gaps of door width are occupied ({points} points inside the door volume)")]
    GapOccupied { points: usize },
}

/// Parameters of the detector. Defaults suit a Kinect v1 at indoor doorways.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DetectorParams {
    /// Narrowest clear width that is a doorway, metres (ADA 2010 §404.2.3: 32 in ≈ 0.815 m).
    pub min_door_width_m: f32,
    /// Widest opening that is still a door, metres (a 48 in leaf ≈ 1.22 m).
    pub max_door_width_m: f32,
    /// Measurement allowance on the door width range, metres.
    pub width_tolerance_m: f32,
    /// Top of the door volume and of the band the gap must be clear in, metres (below a
    /// standard 2.03 m lintel, which therefore does not close the gap).
    pub door_height_m: f32,
    /// Wall thickness assumed to place the centre on the wall's centre line (only the
    /// near face is measured), metres (a framed interior wall: 0.12 m).
    pub assumed_wall_thickness_m: f32,
    /// The floor is searched within ± this of the mount's nominal floor height, metres.
    pub ground_search_m: f32,
    /// Distance to the fitted floor plane within which a point is a floor inlier, metres.
    pub ground_inlier_m: f32,
    /// Largest accepted tilt of the fitted floor against the expected one, degrees.
    pub max_ground_tilt_deg: f32,
    /// Fewest floor inliers (in the strided ground sample) for a ground plane.
    pub min_ground_points: usize,
    /// Pixel stride of the ground sample.
    pub ground_stride: u32,
    /// Height band of the points that make walls, metres above the floor.
    pub wall_band_min_m: f32,
    pub wall_band_max_m: f32,
    /// Pixel stride of the wall (Hough) sample.
    pub wall_stride: u32,
    /// Cell size of the floor-plan grid the Hough transform reads, metres.
    pub grid_cell_m: f32,
    /// Angular step of the Hough accumulator, degrees.
    pub hough_angle_step_deg: f32,
    /// Distance step of the Hough accumulator, metres.
    pub hough_rho_step_m: f32,
    /// Shortest wall (total length of its cells), metres.
    pub min_wall_length_m: f32,
    /// Most walls examined per frame.
    pub max_walls: usize,
    /// Range tolerance of a point against a plane: base + quadratic·z², metres (about
    /// 4σ of the Kinect noise plus half a quantisation step).
    pub range_tolerance_base_m: f32,
    pub range_tolerance_quadratic_per_m: f32,
    /// Points up to this far behind a wall's face belong to the wall (its thickness, the
    /// jambs' reveals, a door leaf), metres.
    pub max_wall_depth_m: f32,
    /// Lowest height at which rays and points take part in the gap scan, metres (above
    /// the floor's noise).
    pub scan_min_height_m: f32,
    /// Bin size along a wall for the gap scan, metres.
    pub scan_bin_m: f32,
    /// Column and row strides of the gap scan.
    pub scan_stride_u: u32,
    pub scan_stride_v: u32,
    /// Unobserved stretches up to this long between observed bins are sampling gaps and
    /// are filled from their neighbours, metres.
    pub max_fill_m: f32,
    /// Fewest rays for a bin to be classified.
    pub min_bin_rays: u32,
    /// A bin is wall if at least this fraction of its rays returned a wall point.
    pub wall_fraction: f32,
    /// Observed wall needed on each side of a gap, metres.
    pub min_jamb_m: f32,
    /// Fraction of a gap that must have been seen through.
    pub min_observed_fraction: f32,
    /// The jambs must have wall points up to this height (or as high as the camera sees
    /// there), metres: low furniture is not a door frame.
    pub min_jamb_height_m: f32,
    /// The door volume starts this far above the floor, metres (floor noise).
    pub floor_margin_m: f32,
    /// The door volume stays this far inside the jambs, metres (reveal points).
    pub edge_margin_m: f32,
    /// The door is open if the door volume holds at most this many points ...
    pub max_volume_points: usize,
    /// ... or at most this fraction of the rays that cross the opening.
    pub max_volume_fraction: f32,
    /// Confidences within this of the best are ties, broken by distance and obliquity.
    pub confidence_tie: f32,
}

impl Default for DetectorParams {
    fn default() -> Self {
        Self {
            min_door_width_m: 0.81,
            max_door_width_m: 1.22,
            width_tolerance_m: 0.02,
            door_height_m: 2.0,
            assumed_wall_thickness_m: 0.12,
            ground_search_m: 0.3,
            ground_inlier_m: 0.04,
            max_ground_tilt_deg: 8.0,
            min_ground_points: 60,
            ground_stride: 4,
            wall_band_min_m: 0.2,
            wall_band_max_m: 2.0,
            wall_stride: 2,
            grid_cell_m: 0.025,
            hough_angle_step_deg: 1.0,
            hough_rho_step_m: 0.05,
            min_wall_length_m: 0.5,
            max_walls: 8,
            range_tolerance_base_m: 0.04,
            range_tolerance_quadratic_per_m: 0.006,
            max_wall_depth_m: 0.3,
            scan_min_height_m: 0.1,
            scan_bin_m: 0.01,
            scan_stride_u: 1,
            scan_stride_v: 2,
            max_fill_m: 0.05,
            min_bin_rays: 2,
            wall_fraction: 0.3,
            min_jamb_m: 0.05,
            min_observed_fraction: 0.7,
            min_jamb_height_m: 1.0,
            floor_margin_m: 0.1,
            edge_margin_m: 0.04,
            max_volume_points: 10,
            max_volume_fraction: 0.02,
            confidence_tie: 0.05,
        }
    }
}

impl DetectorParams {
    /// Checks the parameters a user could set; the error names the field.
    pub fn validate(&self) -> Result<(), crate::InputError> {
        let err = |field: &str, msg: String| {
            Err(crate::InputError::value(format!("detector `{field}`"), msg))
        };
        let positive = [
            ("min_door_width_m", self.min_door_width_m),
            ("door_height_m", self.door_height_m),
            ("ground_search_m", self.ground_search_m),
            ("ground_inlier_m", self.ground_inlier_m),
            ("range_tolerance_base_m", self.range_tolerance_base_m),
            ("max_wall_depth_m", self.max_wall_depth_m),
            ("min_wall_length_m", self.min_wall_length_m),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return err(field, format!("must be a positive number, got {v}"));
            }
        }
        if !(self.max_door_width_m.is_finite() && self.max_door_width_m > self.min_door_width_m) {
            return err(
                "max_door_width_m",
                format!(
                    "must exceed min_door_width_m ({} m), got {}",
                    self.min_door_width_m, self.max_door_width_m
                ),
            );
        }
        for (field, v, lo) in [
            ("grid_cell_m", self.grid_cell_m, 0.005),
            ("hough_rho_step_m", self.hough_rho_step_m, 0.005),
            ("scan_bin_m", self.scan_bin_m, 0.001),
            ("hough_angle_step_deg", self.hough_angle_step_deg, 0.1),
        ] {
            if !(v.is_finite() && v >= lo && v <= 1.0) {
                return err(field, format!("must lie between {lo} and 1, got {v}"));
            }
        }
        for (field, v) in [
            ("wall_fraction", self.wall_fraction),
            ("min_observed_fraction", self.min_observed_fraction),
            ("max_volume_fraction", self.max_volume_fraction),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return err(field, format!("must be a fraction in [0, 1], got {v}"));
            }
        }
        for (field, v) in [
            ("ground_stride", self.ground_stride),
            ("wall_stride", self.wall_stride),
            ("scan_stride_u", self.scan_stride_u),
            ("scan_stride_v", self.scan_stride_v),
        ] {
            if v == 0 {
                return err(field, "a pixel stride must be at least 1".into());
            }
        }
        Ok(())
    }
}

/// Farthest reach of the detector's grids, metres (a guard against a cloud whose camera
/// claims an absurd range).
const MAX_REACH_M: f32 = 12.0;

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
    pub rho: f32,
    /// Total length of its grid cells, metres.
    pub length_m: f32,
}

/// A gap that was examined, with what became of it.
#[derive(Debug, Clone, PartialEq)]
pub struct GapReport {
    /// Index of the wall in [`DetectionResult::walls`].
    pub wall: usize,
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
    pub ground: Option<GroundPlane>,
    pub walls: Vec<WallLine>,
    pub gaps: Vec<GapReport>,
}

impl DetectionResult {
    /// The chosen doorway.
    pub fn best(&self) -> Option<&Doorway> {
        self.doorways.first()
    }

    fn none(reason: NoDoorway) -> Self {
        Self {
            doorways: Vec::new(),
            reason: Some(reason),
            ground: None,
            walls: Vec::new(),
            gaps: Vec::new(),
        }
    }
}

/// Detects open doorways in an organised cloud (chair frame). See the module docs.
pub fn detect(cloud: &PointCloud, params: &DetectorParams) -> DetectionResult {
    let (w, h) = (cloud.width as usize, cloud.height as usize);
    if w == 0 || h == 0 || cloud.points.len() != w * h || cloud.status.len() != w * h {
        return DetectionResult::none(NoDoorway::EmptyCloud);
    }
    let cam = cloud.camera;
    if cam.width != cloud.width
        || cam.height != cloud.height
        || !cam.origin.is_finite()
        || !(cam.fx > 0.0 && cam.fy > 0.0)
    {
        return DetectionResult::none(NoDoorway::EmptyCloud);
    }
    // Optical depth of every valid pixel (NaN elsewhere).
    let fwd = cam.forward();
    let depth: Vec<f32> = cloud
        .points
        .iter()
        .zip(&cloud.status)
        .map(|(p, s)| {
            if *s == PixelStatus::Valid && p.is_finite() {
                (*p - cam.origin).dot(fwd)
            } else {
                f32::NAN
            }
        })
        .collect();
    if !depth.iter().any(|d| d.is_finite()) {
        return DetectionResult::none(NoDoorway::AllInvalid { pixels: w * h });
    }

    // 1. Ground.
    let ground = match fit_ground(cloud, params) {
        Ok(g) => g,
        Err(e) => return DetectionResult::none(e),
    };
    let level = Level::new(&ground, cam.origin);
    let frame = Frame::new(cloud, &level);

    // 2. Walls.
    let walls = find_walls(cloud, &depth, &frame, params);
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
        for cand in scan_wall(cloud, &depth, &frame, wall, params) {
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
            } else if cand.observed < params.min_observed_fraction {
                report.rejected = Some(NoDoorway::GapNotObserved);
            } else if !cand.jambs_tall {
                report.rejected = Some(NoDoorway::JambsTooLow);
            } else {
                let (points, rays) = door_volume(cloud, &depth, &frame, wall, &cand, params);
                report.volume_points = points;
                let limit =
                    (params.max_volume_points as f32).max(params.max_volume_fraction * rays as f32);
                if points as f32 > limit {
                    report.rejected = Some(NoDoorway::GapOccupied { points });
                } else {
                    let occ = 1.0 - points as f32 / limit.max(1.0);
                    let obs = ((cand.observed - params.min_observed_fraction)
                        / (1.0 - params.min_observed_fraction).max(1e-3))
                    .clamp(0.0, 1.0);
                    let jamb = (cand.jamb_left_m.min(cand.jamb_right_m) / 0.2).clamp(0.0, 1.0);
                    let lintel = if cand.lintel_seen { 0.1 } else { 0.0 };
                    let confidence =
                        (0.2 + 0.3 * obs + 0.25 * jamb + 0.25 * occ + lintel).clamp(0.0, 1.0);
                    let d = frame.doorway_to_chair(wall, &cand, params);
                    let doorway = Doorway { confidence, ..d };
                    // Tie-break cost: distance from the camera plus obliquity of the view.
                    let to = doorway.center - cam.origin.truncate();
                    let oblique = to
                        .normalize_or_zero()
                        .dot(doorway.normal)
                        .clamp(-1.0, 1.0)
                        .acos();
                    found.push((doorway, to.length() + oblique));
                }
            }
            gaps.push(report);
        }
    }
    if found.is_empty() {
        let reason = summarise(&gaps, walls.len(), params);
        return DetectionResult {
            doorways: Vec::new(),
            reason: Some(reason),
            ground: Some(ground),
            walls,
            gaps,
        };
    }
    // Highest confidence first; near-ties go to the nearest, most frontal doorway.
    let best_conf = found.iter().map(|(d, _)| d.confidence).fold(0.0, f32::max);
    found.sort_by(|a, b| {
        let ta = a.0.confidence >= best_conf - params.confidence_tie;
        let tb = b.0.confidence >= best_conf - params.confidence_tie;
        tb.cmp(&ta).then(if ta && tb {
            a.1.total_cmp(&b.1)
        } else {
            b.0.confidence.total_cmp(&a.0.confidence)
        })
    });
    let doorways = dedupe(found.into_iter().map(|(d, _)| d).collect());
    DetectionResult {
        doorways,
        reason: None,
        ground: Some(ground),
        walls,
        gaps,
    }
}

/// The most informative reason among rejected gaps.
fn summarise(gaps: &[GapReport], walls: usize, params: &DetectorParams) -> NoDoorway {
    if gaps.is_empty() {
        return NoDoorway::NoGap { walls };
    }
    if let Some(points) = gaps
        .iter()
        .filter_map(|g| match g.rejected {
            Some(NoDoorway::GapOccupied { points }) => Some(points),
            _ => None,
        })
        .max()
    {
        return NoDoorway::GapOccupied { points };
    }
    if gaps
        .iter()
        .any(|g| g.rejected == Some(NoDoorway::JambsTooLow))
    {
        return NoDoorway::JambsTooLow;
    }
    if gaps
        .iter()
        .any(|g| g.rejected == Some(NoDoorway::GapNotObserved))
    {
        return NoDoorway::GapNotObserved;
    }
    let mut widths: Vec<f32> = gaps
        .iter()
        .map(|g| (g.width_m * 100.0).round() / 100.0)
        .collect();
    widths.sort_by(f32::total_cmp);
    widths.dedup();
    NoDoorway::NoGapOfDoorWidth {
        min_m: params.min_door_width_m,
        max_m: params.max_door_width_m,
        widths_m: widths,
    }
}

/// The same doorway found on two walls (e.g. two parallel lines of one thick wall) is kept once.
fn dedupe(ds: Vec<Doorway>) -> Vec<Doorway> {
    let mut out: Vec<Doorway> = Vec::new();
    for d in ds {
        if !out
            .iter()
            .any(|o| o.center.distance(d.center) < 0.3 && o.normal.dot(d.normal) > 0.9)
        {
            out.push(d);
        }
    }
    out
}

/// Range tolerance at optical depth `z`.
fn tolerance(params: &DetectorParams, z: f32) -> f32 {
    params.range_tolerance_base_m + params.range_tolerance_quadratic_per_m * z * z
}

/// Fits the floor: the lowest dense horizontal band of a strided sample near z = 0, then a
/// least-squares plane z = a + b·x + c·y refined on its inliers.
fn fit_ground(cloud: &PointCloud, params: &DetectorParams) -> Result<GroundPlane, NoDoorway> {
    let s = params.ground_stride.max(1) as usize;
    let (w, h) = (cloud.width as usize, cloud.height as usize);
    let search = params.ground_search_m;
    let mut pts: Vec<Vec3> = Vec::new();
    for v in (0..h).step_by(s) {
        for u in (0..w).step_by(s) {
            let i = v * w + u;
            let p = cloud.points[i];
            if cloud.status[i] == PixelStatus::Valid && p.is_finite() && p.z.abs() <= search {
                pts.push(p);
            }
        }
    }
    let needed = params.min_ground_points;
    let no_ground = |inliers: usize| NoDoorway::NoGround { inliers, needed };
    if pts.len() < needed.max(3) {
        return Err(no_ground(pts.len()));
    }
    // Histogram of heights; the lowest bin with at least half the peak's count.
    let bin = 0.02f32;
    let nb = ((2.0 * search / bin).ceil() as usize).max(1);
    let mut hist = vec![0usize; nb];
    for p in &pts {
        let b = (((p.z + search) / bin) as usize).min(nb - 1);
        hist[b] += 1;
    }
    let peak = hist.iter().copied().max().unwrap_or(0);
    let low = hist.iter().position(|&c| c * 2 >= peak).unwrap_or(0);
    let z0 = -search + (low as f32 + 0.5) * bin;
    let mut plane = (z0, 0.0f32, 0.0f32);
    let mut band = 0.06f32;
    let mut inliers = 0;
    for _ in 0..4 {
        // Normal equations of z = a + b x + c y over the points near the current plane.
        let mut m = [[0.0f64; 3]; 3];
        let mut r = [0.0f64; 3];
        inliers = 0;
        for p in &pts {
            let pred = plane.0 + plane.1 * p.x + plane.2 * p.y;
            if (p.z - pred).abs() <= band {
                let row = [1.0, p.x as f64, p.y as f64];
                for i in 0..3 {
                    for j in 0..3 {
                        m[i][j] += row[i] * row[j];
                    }
                    r[i] += row[i] * p.z as f64;
                }
                inliers += 1;
            }
        }
        if inliers < needed.max(3) {
            return Err(no_ground(inliers));
        }
        match solve3(m, r) {
            Some(x) => plane = (x[0] as f32, x[1] as f32, x[2] as f32),
            None => plane = (plane.0, 0.0, 0.0), // Degenerate (a single line of points): level plane.
        }
        band = params.ground_inlier_m;
    }
    let normal = Vec3::new(-plane.1, -plane.2, 1.0).normalize();
    let tilt = normal.z.clamp(-1.0, 1.0).acos().to_degrees();
    if tilt > params.max_ground_tilt_deg || plane.0.abs() > search || !normal.is_finite() {
        return Err(no_ground(0));
    }
    Ok(GroundPlane {
        normal,
        offset: plane.0 * normal.z,
        inliers,
    })
}

fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> Option<[f64; 3]> {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    if d.abs() < 1e-9 * (1.0 + m[0][0].powi(3)) {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut mk = m;
        for i in 0..3 {
            mk[i][k] = r[i];
        }
        *xk = det(mk) / d;
    }
    Some(x)
}

/// The levelled frame: the chair frame rotated about the camera's optical centre (where
/// a mis-set mount pitch turns the cloud) so that the floor's normal is +z.
struct Level {
    /// Chair → levelled rotation: `levelled = origin + rot·(chair − origin)`.
    rot: Mat3,
    /// Height of the floor in the levelled frame.
    floor_z: f32,
}

impl Level {
    fn new(g: &GroundPlane, origin: Vec3) -> Self {
        let rot = Mat3::from_quat(Quat::from_rotation_arc(g.normal, Vec3::Z));
        Self {
            rot,
            floor_z: origin.z + g.offset - g.normal.dot(origin),
        }
    }
}

/// Per-frame ray tables in the levelled frame: the ray of pixel (u, v) is `row[v] + col[u]`
/// and a pixel at optical depth t sits at `origin + t·ray`, at height `origin.z + t·ray.z`
/// above the floor.
struct Frame {
    rot: Mat3,
    floor_z: f32,
    /// Camera centre, levelled, with z the height above the floor.
    origin: Vec3,
    row: Vec<Vec3>,
    col: Vec<Vec3>,
    max_range: f32,
    /// Steepest upward slope (rise per horizontal metre) the camera sees.
    top_slope: f32,
}

impl Frame {
    fn new(cloud: &PointCloud, level: &Level) -> Self {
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
        let top_slope = top.z / top.truncate().length().max(1e-6);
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
            top_slope,
        }
    }

    /// The doorway of a gap, in the chair frame. The levelled frame is the chair frame
    /// corrected for a mount pitch error (a rotation about the camera's centre), so its
    /// floor-plan coordinates are the chair frame's.
    fn doorway_to_chair(&self, wall: &WallLine, gap: &Gap, params: &DetectorParams) -> Doorway {
        let n = wall.normal;
        let along = n.perp();
        let foot = n * wall.rho;
        let centre = foot
            + along * (0.5 * (gap.u_left + gap.u_right))
            + n * (0.5 * params.assumed_wall_thickness_m);
        Doorway {
            center: centre,
            normal: n,
            width: gap.u_right - gap.u_left,
            confidence: 0.0,
        }
    }
}

/// Finds the dominant vertical planes: wall-band points on a floor-plan grid, a Hough
/// transform over the occupied cells, weighted TLS refinement, removal, repeat.
fn find_walls(
    cloud: &PointCloud,
    depth: &[f32],
    frame: &Frame,
    params: &DetectorParams,
) -> Vec<WallLine> {
    let (w, h) = (cloud.width as usize, cloud.height as usize);
    let s = params.wall_stride.max(1) as usize;
    let cell = params.grid_cell_m.max(0.005);
    let o = frame.origin;
    // Grid around the camera, out to the maximum range.
    let reach = frame.max_range + 0.5;
    let nx = ((2.0 * reach / cell).ceil() as usize).max(1);
    let ny = nx;
    let x0 = o.x - reach;
    let y0 = o.y - reach;
    let mut grid = vec![0u32; nx * ny];
    let mut occupied: Vec<u32> = Vec::new();
    for v in (0..h).step_by(s) {
        let rv = frame.row[v];
        for u in (0..w).step_by(s) {
            let t = depth[v * w + u];
            if !t.is_finite() {
                continue;
            }
            let p = o + (rv + frame.col[u]) * t;
            if p.z < params.wall_band_min_m || p.z > params.wall_band_max_m {
                continue;
            }
            let (gx, gy) = ((p.x - x0) / cell, (p.y - y0) / cell);
            if gx < 0.0 || gy < 0.0 || gx >= nx as f32 || gy >= ny as f32 {
                continue;
            }
            let k = gy as usize * nx + gx as usize;
            if grid[k] == 0 {
                occupied.push(k as u32);
            }
            grid[k] += 1;
        }
    }
    if occupied.is_empty() {
        return Vec::new();
    }
    // Cell centres relative to the camera.
    let cells: Vec<(Vec2, u32)> = occupied
        .iter()
        .map(|&k| {
            let k = k as usize;
            let c = Vec2::new(
                x0 + ((k % nx) as f32 + 0.5) * cell,
                y0 + ((k / nx) as f32 + 0.5) * cell,
            ) - o.truncate();
            (c, grid[k])
        })
        .collect();
    let n_theta = ((180.0 / params.hough_angle_step_deg.max(0.1)).round() as usize).max(1);
    let rho_step = params.hough_rho_step_m.max(0.005);
    let rho_max = reach * std::f32::consts::SQRT_2;
    let n_rho = ((2.0 * rho_max / rho_step).ceil() as usize).max(1);
    let trig: Vec<Vec2> = (0..n_theta)
        .map(|i| Vec2::from_angle(i as f32 * std::f32::consts::PI / n_theta as f32))
        .collect();
    let mut acc = vec![0i32; n_theta * n_rho];
    let vote = |acc: &mut [i32], c: Vec2, d: i32| {
        for (i, tr) in trig.iter().enumerate() {
            let r = ((c.dot(*tr) + rho_max) / rho_step) as usize;
            if r < n_rho {
                acc[i * n_rho + r] += d;
            }
        }
    };
    for (c, _) in &cells {
        vote(&mut acc, *c, 1);
    }
    let mut alive = vec![true; cells.len()];
    let min_votes = (params.min_wall_length_m / cell * 0.7).max(3.0) as i32;
    let mut walls: Vec<WallLine> = Vec::new();
    for _ in 0..params.max_walls.max(1) * 2 {
        if walls.len() >= params.max_walls {
            break;
        }
        let (best, &votes) = match acc.iter().enumerate().max_by_key(|(_, v)| **v) {
            Some(x) => x,
            None => break,
        };
        if votes < min_votes {
            break;
        }
        let (ti, ri) = (best / n_rho, best % n_rho);
        let mut n = trig[ti];
        let mut rho = (ri as f32 + 0.5) * rho_step - rho_max;
        // Refine: weighted total least squares on the cells near the line, twice.
        let mut members: Vec<usize> = Vec::new();
        for pass in 0..3 {
            members.clear();
            let (mut sw, mut sx, mut sy) = (0.0f64, 0.0f64, 0.0f64);
            for (j, (c, cnt)) in cells.iter().enumerate() {
                if !alive[j] {
                    continue;
                }
                let dist = c.length();
                let band = if pass == 0 {
                    rho_step.max(tolerance(params, dist))
                } else {
                    tolerance(params, dist).max(cell)
                };
                if (c.dot(n) - rho).abs() <= band {
                    members.push(j);
                    let wgt = *cnt as f64;
                    sw += wgt;
                    sx += wgt * c.x as f64;
                    sy += wgt * c.y as f64;
                }
            }
            if members.len() < 3 || sw <= 0.0 {
                break;
            }
            let (mx, my) = (sx / sw, sy / sw);
            let (mut cxx, mut cxy, mut cyy) = (0.0f64, 0.0f64, 0.0f64);
            for &j in &members {
                let (c, cnt) = cells[j];
                let (dx, dy) = (c.x as f64 - mx, c.y as f64 - my);
                let wgt = cnt as f64;
                cxx += wgt * dx * dx;
                cxy += wgt * dx * dy;
                cyy += wgt * dy * dy;
            }
            // The normal is the eigenvector of the smaller eigenvalue.
            let angle = 0.5 * (2.0 * cxy).atan2(cxx - cyy); // Direction of the line.
            let dir = Vec2::new(angle.cos() as f32, angle.sin() as f32);
            let mut nn = dir.perp();
            if nn.dot(n) < 0.0 {
                nn = -nn;
            }
            n = nn;
            rho = n.dot(Vec2::new(mx as f32, my as f32));
        }
        // Remove the wall's cells (a generous band) from the accumulator.
        let mut removed = 0usize;
        for (j, (c, _)) in cells.iter().enumerate() {
            if alive[j]
                && (c.dot(n) - rho).abs() <= tolerance(params, c.length()).max(2.0 * cell) + cell
            {
                alive[j] = false;
                vote(&mut acc, *c, -1);
                removed += 1;
            }
        }
        if removed == 0 {
            // Nothing left near the peak: clear it to make progress.
            acc[best] = 0;
            continue;
        }
        if members.len() < 3 {
            continue;
        }
        // Orient the normal away from the camera (the camera is at the origin here).
        if rho < 0.0 {
            n = -n;
            rho = -rho;
        }
        if rho < 0.2 {
            continue; // A plane through the camera is not a wall it looks at.
        }
        let line = WallLine {
            normal: n,
            rho: rho + n.dot(o.truncate()),
            length_m: members.len() as f32 * cell,
        };
        if !walls
            .iter()
            .any(|x| x.normal.dot(line.normal) > 0.996 && (x.rho - line.rho).abs() < 0.1)
        {
            walls.push(line);
        }
    }
    walls
}

/// A gap along a wall: its jambs, how much of it was seen through, and its support.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Gap {
    /// Along-wall positions of the jambs (relative to the wall's foot point n·rho), metres.
    u_left: f32,
    u_right: f32,
    width: f32,
    observed: f32,
    jamb_left_m: f32,
    jamb_right_m: f32,
    jambs_tall: bool,
    lintel_seen: bool,
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum BinClass {
    Unknown,
    Wall,
    Open,
}

/// Follows the pixels' rays to a wall's face and finds the gaps along it.
fn scan_wall(
    cloud: &PointCloud,
    depth: &[f32],
    frame: &Frame,
    wall: &WallLine,
    params: &DetectorParams,
) -> Vec<Gap> {
    let (w, h) = (cloud.width as usize, cloud.height as usize);
    let n = wall.normal;
    let along = n.perp();
    let o = frame.origin;
    let oh = o.truncate();
    // The camera's signed distance to the face, and its along-wall position.
    let gap0 = wall.rho - n.dot(oh);
    if gap0 <= 0.0 {
        return Vec::new();
    }
    let u_cam = along.dot(oh - n * wall.rho);
    let bin = params.scan_bin_m.max(1e-3);
    let reach = frame.max_range + 0.5;
    let nb = ((2.0 * reach / bin).ceil() as usize).max(1);
    let base = u_cam - reach;
    let to_bin = |u: f32| {
        let b = (u - base) / bin;
        if b >= 0.0 && b < nb as f32 {
            Some(b as usize)
        } else {
            None
        }
    };
    let mut wall_n = vec![0u32; nb];
    // Wall hits on the face itself (within the range tolerance), for the jambs' edges.
    let mut face_n = vec![0u32; nb];
    // Points behind the face (a jamb's reveal, seen through the gap): count and sum of u.
    let mut behind_n = vec![0u32; nb];
    let mut behind_u = vec![0.0f32; nb];
    let mut open_n = vec![0u32; nb];
    let mut block_n = vec![0u32; nb];
    let mut top = vec![f32::NEG_INFINITY; nb];
    let mut lintel = vec![0u32; nb];
    let (band_lo, band_hi) = (params.scan_min_height_m, params.door_height_m);
    let range_limit = frame.max_range * 0.98;
    // Per-row and per-column parts of the ray along the normal and along the wall.
    let nrow: Vec<f32> = frame.row.iter().map(|r| n.dot(r.truncate())).collect();
    let ncol: Vec<f32> = frame.col.iter().map(|r| n.dot(r.truncate())).collect();
    let arow: Vec<f32> = frame.row.iter().map(|r| along.dot(r.truncate())).collect();
    let acol: Vec<f32> = frame.col.iter().map(|r| along.dot(r.truncate())).collect();
    let su = params.scan_stride_u.max(1) as usize;
    let sv = params.scan_stride_v.max(1) as usize;
    for v in (0..h).step_by(sv) {
        let rz = frame.row[v].z; // Column parts have no z.
        for u in (0..w).step_by(su) {
            let den = nrow[v] + ncol[u];
            if den <= 1e-4 {
                continue;
            }
            let tw = gap0 / den;
            if tw > frame.max_range {
                continue;
            }
            let ar = arow[v] + acol[u];
            let hc = o.z + tw * rz;
            let in_band = hc >= band_lo && hc <= band_hi;
            let i = v * w + u;
            let t = depth[i];
            if t.is_finite() {
                let delta = (t - tw) * den;
                if delta < -tolerance(params, t) {
                    if in_band && let Some(b) = to_bin(u_cam + tw * ar) {
                        block_n[b] += 1;
                    }
                } else if delta <= params.max_wall_depth_m {
                    let hp = o.z + t * rz;
                    if let Some(b) = to_bin(u_cam + t * ar) {
                        if hp >= band_lo && hp <= band_hi {
                            wall_n[b] += 1;
                            let tol = tolerance(params, t);
                            face_n[b] += (delta <= tol) as u32;
                            if delta > 0.5 * tol.min(0.05) {
                                behind_n[b] += 1;
                                behind_u[b] += u_cam + t * ar;
                            }
                            top[b] = top[b].max(hp);
                        } else if hp > band_hi && hp < band_hi + 0.6 {
                            lintel[b] += 1;
                        }
                    }
                } else if in_band && let Some(b) = to_bin(u_cam + tw * ar) {
                    open_n[b] += 1;
                }
            } else {
                match cloud.status[i] {
                    PixelStatus::TooFar | PixelStatus::NoReturn if tw < range_limit => {
                        if in_band && let Some(b) = to_bin(u_cam + tw * ar) {
                            open_n[b] += 1;
                        }
                    }
                    PixelStatus::TooNear => {
                        if in_band && let Some(b) = to_bin(u_cam + tw * ar) {
                            block_n[b] += 1;
                        }
                    }
                    _ => {}
                }
            }
        }
    }
    // Classify bins.
    let mut class: Vec<BinClass> = (0..nb)
        .map(|b| {
            let total = wall_n[b] + open_n[b] + block_n[b];
            if total < params.min_bin_rays {
                BinClass::Unknown
            } else if wall_n[b] as f32 >= params.wall_fraction * total as f32 {
                BinClass::Wall
            } else if open_n[b] as f32 >= 0.6 * total as f32 {
                BinClass::Open
            } else {
                BinClass::Unknown
            }
        })
        .collect();
    let observed: Vec<bool> = (0..nb)
        .map(|b| wall_n[b] + open_n[b] + block_n[b] > 0)
        .collect();
    // Fill short unobserved stretches (sampling gaps) from their neighbours. Between a
    // wall and an open bin the stretch is open: it is either a sampling gap (an error of
    // under one pixel spacing) or the part of the face plane hidden behind a jamb's
    // reveal, whose edge is the wall's.
    let max_fill = (params.max_fill_m / bin).round() as usize;
    let mut b = 0;
    while b < nb {
        if observed[b] {
            b += 1;
            continue;
        }
        let start = b;
        while b < nb && !observed[b] {
            b += 1;
        }
        if start == 0 || b >= nb || b - start > max_fill {
            continue;
        }
        let (l, r) = (class[start - 1], class[b]);
        let fill = match (l, r) {
            (BinClass::Wall, BinClass::Wall) => BinClass::Wall,
            (BinClass::Open, BinClass::Open)
            | (BinClass::Wall, BinClass::Open)
            | (BinClass::Open, BinClass::Wall) => BinClass::Open,
            _ => continue,
        };
        class[start..b].fill(fill);
    }
    // Trim wall bins at the end of a wall that hold only a spill of noisy points (a small
    // fraction of the wall's typical count nearby).
    let trim = |class: &mut Vec<BinClass>, edge: usize, dir: isize| {
        // `edge` is the outermost wall bin, the wall continues in direction `dir`.
        let typical: Vec<u32> = (5..15)
            .filter_map(|k| {
                let j = edge as isize + dir * k;
                (j >= 0 && (j as usize) < nb && class[j as usize] == BinClass::Wall)
                    .then(|| wall_n[j as usize])
            })
            .collect();
        if typical.len() < 5 {
            return;
        }
        let mut t = typical.clone();
        t.sort_unstable();
        let limit = t[t.len() / 2] as f32 * 0.25;
        let mut e = edge as isize;
        for _ in 0..4 {
            if e < 0
                || e as usize >= nb
                || class[e as usize] != BinClass::Wall
                || wall_n[e as usize] as f32 >= limit
            {
                break;
            }
            class[e as usize] = BinClass::Unknown;
            e += dir;
        }
    };
    for b in 1..nb {
        if class[b - 1] == BinClass::Wall && class[b] != BinClass::Wall {
            trim(&mut class, b - 1, -1);
        } else if class[b - 1] != BinClass::Wall && class[b] == BinClass::Wall {
            trim(&mut class, b, 1);
        }
    }
    // Gaps: maximal runs of non-wall bins with wall on both sides.
    let min_jamb = ((params.min_jamb_m / bin).round() as usize).max(1);
    let mut gaps = Vec::new();
    let mut b = 0;
    while b < nb {
        if class[b] != BinClass::Wall {
            b += 1;
            continue;
        }
        // b is a wall bin; find the next non-wall run.
        while b < nb && class[b] == BinClass::Wall {
            b += 1;
        }
        let start = b;
        while b < nb && class[b] != BinClass::Wall {
            b += 1;
        }
        if b >= nb || start == 0 {
            break;
        }
        let end = b; // First wall bin after the run.
        let run = end - start;
        if run == 0 {
            continue;
        }
        // Observed wall extent on each side.
        let left_jamb = (0..start)
            .rev()
            .take_while(|&k| class[k] == BinClass::Wall)
            .count();
        let right_jamb = (end..nb)
            .take_while(|&k| class[k] == BinClass::Wall)
            .count();
        if left_jamb < min_jamb || right_jamb < min_jamb {
            continue;
        }
        let open = class[start..end]
            .iter()
            .filter(|c| **c == BinClass::Open)
            .count();
        // The jambs' edges at half the face's typical density (unbiased for a bin the face
        // only partly covers; reveal points behind the face do not move it).
        let typical = |range: std::ops::Range<usize>| {
            let mut c: Vec<u32> = range
                .filter(|&k| class[k] == BinClass::Wall)
                .map(|k| face_n[k])
                .collect();
            c.sort_unstable();
            c.get(c.len() / 2).copied().unwrap_or(0) as f32
        };
        let half_l = 0.5 * typical(start.saturating_sub(15)..start.saturating_sub(4));
        let mut el = start.saturating_sub(4);
        while el < start + 3 && el < end && face_n[el] as f32 >= half_l {
            el += 1;
        }
        let half_r = 0.5 * typical((end + 4).min(nb)..(end + 15).min(nb));
        let mut er = (end + 4).min(nb);
        while er > end.saturating_sub(3) && er > el && face_n[er - 1] as f32 >= half_r {
            er -= 1;
        }
        let (el, er) = if half_l > 0.0 && half_r > 0.0 && er > el {
            (el, er)
        } else {
            (start, end)
        };
        // Where a jamb's reveal is seen, its points lie exactly at the edge: use their mean.
        let reveal = |centre: usize| {
            let range = centre.saturating_sub(3)..(centre + 3).min(nb);
            let n: u32 = behind_n[range.clone()].iter().sum();
            let sum: f32 = behind_u[range].iter().sum();
            (n >= 4 * params.min_bin_rays).then(|| sum / n as f32)
        };
        let u_left = reveal(el).unwrap_or(base + el as f32 * bin);
        let u_right = reveal(er).unwrap_or(base + er as f32 * bin);
        // The jambs' tops: as high as the camera sees at their distance, or door-frame height.
        let jamb_top =
            |range: std::ops::Range<usize>| range.map(|k| top[k]).fold(f32::NEG_INFINITY, f32::max);
        let k = min_jamb.max(10);
        let lt = jamb_top(start.saturating_sub(k)..start);
        let rt = jamb_top(end..(end + k).min(nb));
        let seen_top = |u_rel: f32| {
            let p = n * wall.rho + along * u_rel;
            o.z + frame.top_slope * (p - oh).length() - 0.1
        };
        let need_l = params.min_jamb_height_m.min(seen_top(u_left));
        let need_r = params.min_jamb_height_m.min(seen_top(u_right));
        let lintel_seen = lintel[start..end].iter().sum::<u32>() >= params.min_bin_rays * 3;
        gaps.push(Gap {
            u_left,
            u_right,
            width: u_right - u_left,
            observed: open as f32 / run as f32,
            jamb_left_m: left_jamb as f32 * bin,
            jamb_right_m: right_jamb as f32 * bin,
            jambs_tall: lt >= need_l && rt >= need_r,
            lintel_seen,
        });
    }
    gaps
}

/// Counts the full-resolution cloud's points inside the door volume (floor margin to door
/// height, jambs less a margin, the wall's face to its back face with the range
/// tolerance), and the rays that cross the opening. Only the pixels onto which the volume
/// projects are visited.
fn door_volume(
    cloud: &PointCloud,
    depth: &[f32],
    frame: &Frame,
    wall: &WallLine,
    gap: &Gap,
    params: &DetectorParams,
) -> (usize, usize) {
    let (w, h) = (cloud.width as usize, cloud.height as usize);
    let n = wall.normal;
    let along = n.perp();
    let o = frame.origin;
    let oh = o.truncate();
    let gap0 = wall.rho - n.dot(oh);
    let u_cam = along.dot(oh - n * wall.rho);
    let (ul, ur) = (
        gap.u_left + params.edge_margin_m,
        gap.u_right - params.edge_margin_m,
    );
    if ur <= ul {
        return (0, 0);
    }
    let (zl, zh) = (params.floor_margin_m, params.door_height_m);
    let back = params.assumed_wall_thickness_m;
    // The pixel box the volume projects into (the whole image if a corner is behind the camera).
    let cam = cloud.camera;
    let inv = frame.rot.transpose();
    let (mut u0, mut u1, mut v0, mut v1) = (
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::INFINITY,
        f32::NEG_INFINITY,
    );
    let mut whole = false;
    for &ua in &[ul, ur] {
        for &dn in &[-0.2f32, back + 0.2] {
            for &z in &[zl, zh] {
                let q = n * (wall.rho + dn) + along * ua;
                let lev = Vec3::new(q.x, q.y, z + frame.floor_z);
                let pc = inv * (lev - cam.origin); // Chair frame, relative to the camera.
                let (sp, cp) = cam.pitch.sin_cos();
                let zc = pc.x * cp + pc.z * sp;
                if zc <= 0.05 {
                    whole = true;
                    continue;
                }
                let right = -pc.y;
                let down = pc.x * sp - pc.z * cp;
                let px = cam.cx + cam.fx * right / zc;
                let py = cam.cy + cam.fy * down / zc;
                u0 = u0.min(px);
                u1 = u1.max(px);
                v0 = v0.min(py);
                v1 = v1.max(py);
            }
        }
    }
    let clampu = |x: f32| (x.max(0.0) as usize).min(w);
    let clampv = |x: f32| (x.max(0.0) as usize).min(h);
    let (cu0, cu1, cv0, cv1) = if whole {
        (0, w, 0, h)
    } else {
        (
            clampu(u0.floor() - 1.0),
            clampu(u1.ceil() + 2.0),
            clampv(v0.floor() - 1.0),
            clampv(v1.ceil() + 2.0),
        )
    };
    let (mut points, mut rays) = (0usize, 0usize);
    for v in cv0..cv1 {
        let rv = frame.row[v];
        for u in cu0..cu1 {
            let r = rv + frame.col[u];
            let den = n.dot(r.truncate());
            if den <= 1e-4 {
                continue;
            }
            let tw = gap0 / den;
            let uc = u_cam + tw * along.dot(r.truncate());
            let hc = o.z + tw * r.z;
            let crosses = uc >= ul && uc <= ur && hc >= zl && hc <= zh && tw < frame.max_range;
            let t = depth[v * w + u];
            if t.is_finite() {
                let p = o + r * t;
                let dn = n.dot(p.truncate()) - wall.rho;
                let up = along.dot(p.truncate() - n * wall.rho);
                let tol = tolerance(params, t);
                if up >= ul && up <= ur && p.z >= zl && p.z <= zh && dn >= -tol && dn <= back + tol
                {
                    points += 1;
                }
            }
            if crosses {
                rays += 1;
            }
        }
    }
    (points, rays)
}
