//! Step 1, the ground: the floor as the lowest dense horizontal band of a strided sample
//! near z = 0, refined by least-squares plane fits, and the levelled frame it defines.

use glam::{Mat3, Quat, Vec3};

use super::DetectorParams;
use super::result::{GroundPlane, NoDoorway};
use crate::pointcloud::{PixelStatus, PointCloud};

/// Fewest points that define a plane.
const MIN_PLANE_POINTS: usize = 3;

/// A 3×3 system whose determinant is below this, relative to the cube of its point count,
/// is singular (the points lie on a line).
const SINGULAR_DETERMINANT: f64 = 1e-9;

/// Fits the floor: the lowest dense horizontal band of a strided sample near z = 0, then a
/// least-squares plane z = a + b·x + c·y refined on its inliers.
pub(super) fn fit_ground(
    cloud: &PointCloud,
    params: &DetectorParams,
    cols: &std::ops::Range<usize>,
) -> Result<GroundPlane, NoDoorway> {
    let s = params.ground_stride.max(1) as usize;
    let (w, h) = (cloud.width as usize, cloud.height as usize);
    let search = params.ground_search_m;
    let mut pts: Vec<Vec3> = Vec::new();
    for v in (0..h).step_by(s) {
        for u in super::frame::strided(cols, s) {
            let i = v * w + u;
            let p = cloud.points[i];
            if cloud.status[i] == PixelStatus::Valid && p.is_finite() && p.z.abs() <= search {
                pts.push(p);
            }
        }
    }
    let needed = params.min_ground_points;
    let no_ground = |inliers: usize| NoDoorway::NoGround { inliers, needed };
    if pts.len() < needed.max(MIN_PLANE_POINTS) {
        return Err(no_ground(pts.len()));
    }
    // Histogram of heights; the lowest bin with at least half the peak's count.
    let bin = params.ground_histogram_bin_m;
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
    let mut band = params.ground_initial_band_m;
    let mut inliers = 0;
    for _ in 0..params.ground_fit_iterations {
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
        if inliers < needed.max(MIN_PLANE_POINTS) {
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

/// Solves the 3×3 system `m·x = r` by Cramer's rule; `None` if it is singular.
fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> Option<[f64; 3]> {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    if d.abs() < SINGULAR_DETERMINANT * (1.0 + m[0][0].powi(3)) {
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
pub(super) struct Level {
    /// Chair → levelled rotation: `levelled = origin + rot·(chair − origin)`.
    pub(super) rot: Mat3,
    /// Height of the floor in the levelled frame.
    pub(super) floor_z: f32,
}

impl Level {
    /// The levelled frame of the floor `g`, for a camera at `origin` (chair frame).
    pub(super) fn new(g: &GroundPlane, origin: Vec3) -> Self {
        let rot = Mat3::from_quat(Quat::from_rotation_arc(g.normal, Vec3::Z));
        Self {
            rot,
            floor_z: origin.z + g.offset - g.normal.dot(origin),
        }
    }
}
