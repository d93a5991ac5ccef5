//! The front depth camera (Kinect v1-like): an organised 3-D point cloud from the 2.5-D scene.
//!
//! The camera is a pinhole with Kinect v1 defaults ([`DepthCameraParams::default`]):
//! 640×480 pixels at 30 Hz, a 57°×43° field of view, a 0.8–4.0 m range, mounted on a mast
//! 0.35 m ahead of the chair's centre, 1.1 m above the floor and pitched 10° down so that
//! it sees the floor and the lower part of a door from about 1 m to 4 m.
//!
//! [`capture`] renders one frame of the scene: the floor (z = 0), walls, the lintels above
//! doorways, door leaves and obstacles with their heights (box tops are visible from above).
//! Every pixel's ray is exact, also for a pitched camera; the solids a pixel can hit are
//! gathered once per image column from their angular extent (see [`capture_into`]).
//! Depth gets the axial noise of Nguyen, Izadi & Lovell (2012) and the Kinect's disparity
//! quantisation; pixels without a usable return are NaN and say why ([`PixelStatus`]).
//!
//! ```
//! use blendchair::geom::Pose2;
//! use blendchair::scene::Scene;
//! use blendchair::sensors::depth::{capture, DepthCameraParams};
//! use rand::SeedableRng;
//!
//! let scene = Scene::load("scenes/open_doorway.ron").unwrap();
//! let params = DepthCameraParams { width: 160, height: 120, ..Default::default() };
//! params.validate().unwrap();
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
//! let cloud = capture(&scene, scene.start, &params, &mut rng);
//! assert_eq!(cloud.points.len(), 160 * 120);
//! // Valid points are in the chair frame: ahead of the chair, at or above the floor.
//! assert!(cloud.valid_points().all(|p| p.x > 0.0 && p.z > -0.05));
//! ```

use std::path::Path;

use glam::{Vec2, Vec3};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::{InputError, write_atomically};
use crate::geom::Pose2;
use crate::scene::{Footprint, Scene};

/// Axial (along the optical axis) depth noise of a Kinect v1, after Nguyen, Izadi & Lovell,
/// "Modeling Kinect sensor noise for improved 3D reconstruction and tracking" (3DIMPVT 2012):
/// σ_z(z) = base + quadratic·(z − offset)².
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AxialNoise {
    /// Whether noise is added at all (tests of exact geometry switch it off).
    pub enabled: bool,
    /// Constant part of σ_z, metres (Nguyen et al.: 1.2 mm).
    pub sigma_base_m: f32,
    /// Quadratic coefficient of σ_z, metres per square metre (Nguyen et al.: 1.9 mm/m²).
    pub sigma_quadratic_per_m: f32,
    /// Depth at which the quadratic term vanishes, metres (Nguyen et al.: 0.4 m).
    pub sigma_offset_m: f32,
}

impl Default for AxialNoise {
    fn default() -> Self {
        Self {
            enabled: true,
            sigma_base_m: 0.0012,
            sigma_quadratic_per_m: 0.0019,
            sigma_offset_m: 0.4,
        }
    }
}

impl AxialNoise {
    /// The standard deviation σ_z of the depth noise at optical depth `z` (metres), whether
    /// or not noise is enabled.
    pub fn sigma(&self, z: f32) -> f32 {
        let d = z - self.sigma_offset_m;
        self.sigma_base_m + self.sigma_quadratic_per_m * d * d
    }
}

/// Depth quantisation of a structured-light camera: the Kinect measures disparity in steps
/// of 1/8 pixel, so depth comes in steps that grow with the square of the depth,
/// Δz = step·z²/(focal·baseline) (Khoshelham & Elberink 2012: about 2.9 mm at 1 m and
/// 4.6 cm at 4 m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DisparityQuantisation {
    /// Whether depth is quantised at all.
    pub enabled: bool,
    /// Focal length of the IR camera in its native 640-pixel image, pixels (Kinect v1: 580).
    pub focal_px: f32,
    /// Baseline between the IR projector and the IR camera, metres (Kinect v1: 7.5 cm).
    pub baseline_m: f32,
    /// Disparity step, pixels (Kinect v1: 1/8 pixel).
    pub step_px: f32,
}

impl Default for DisparityQuantisation {
    fn default() -> Self {
        Self {
            enabled: true,
            focal_px: 580.0,
            baseline_m: 0.075,
            step_px: 0.125,
        }
    }
}

impl DisparityQuantisation {
    /// Size of one depth step at depth `z`, metres.
    pub fn step_at(&self, z: f32) -> f32 {
        self.step_px * z * z / (self.focal_px * self.baseline_m)
    }

    /// Depth `z` rounded to the nearest representable disparity (infinite when the
    /// disparity rounds to zero).
    pub fn quantise(&self, z: f32) -> f32 {
        let k = self.focal_px * self.baseline_m;
        let d = ((k / z) / self.step_px).round() * self.step_px;
        if d > 0.0 { k / d } else { f32::INFINITY }
    }
}

/// Parameters of the front depth camera. Defaults: a Kinect v1 on a mast.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DepthCameraParams {
    /// Image width, pixels (Kinect v1 depth stream: 640).
    pub width: u32,
    /// Image height, pixels (Kinect v1 depth stream: 480).
    pub height: u32,
    /// Frame rate, Hz (Kinect v1: 30 Hz). The simulation schedules captures at this rate.
    pub rate_hz: f32,
    /// Horizontal field of view, degrees (Kinect v1: 57°).
    pub hfov_deg: f32,
    /// Vertical field of view, degrees (Kinect v1: 43°).
    pub vfov_deg: f32,
    /// Nearest usable optical depth, metres (Kinect v1: 0.8 m); nearer returns are invalid.
    pub min_range_m: f32,
    /// Farthest usable optical depth, metres (Kinect v1: 4.0 m); farther returns are invalid.
    pub max_range_m: f32,
    /// Optical centre ahead of the chair frame's origin (the footprint centre), metres.
    pub mount_x_m: f32,
    /// Optical centre to the left of the chair frame's origin, metres.
    pub mount_y_m: f32,
    /// Optical centre above the floor, metres (on a mast above the user's head height).
    pub mount_z_m: f32,
    /// Elevation of the optical axis above the horizontal, degrees; negative looks down
    /// (−10° sees the floor and the lower part of a door 1–4 m ahead).
    pub pitch_deg: f32,
    /// Axial depth noise.
    pub noise: AxialNoise,
    /// Disparity quantisation of depth.
    pub quantisation: DisparityQuantisation,
}

impl Default for DepthCameraParams {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            rate_hz: 30.0,
            hfov_deg: 57.0,
            vfov_deg: 43.0,
            min_range_m: 0.8,
            max_range_m: 4.0,
            mount_x_m: 0.35,
            mount_y_m: 0.0,
            mount_z_m: 1.1,
            pitch_deg: -10.0,
            noise: AxialNoise::default(),
            quantisation: DisparityQuantisation::default(),
        }
    }
}

/// Largest accepted image side, pixels (a guard against a mistyped resolution).
pub const MAX_IMAGE_SIDE: u32 = 8192;

impl DepthCameraParams {
    /// Checks that the parameters describe a camera that can exist. The error names the
    /// field (as `depth camera `field``) and what was expected.
    pub fn validate(&self) -> Result<(), InputError> {
        let err = |field: &str, msg: String| {
            Err(InputError::value(format!("depth camera `{field}`"), msg))
        };
        for (field, v) in [("width", self.width), ("height", self.height)] {
            if v == 0 {
                return err(
                    field,
                    "the resolution must be at least 1 pixel, got 0".into(),
                );
            }
            if v > MAX_IMAGE_SIDE {
                return err(
                    field,
                    format!("the resolution must be at most {MAX_IMAGE_SIDE} pixels, got {v}"),
                );
            }
        }
        let finite = [
            ("rate_hz", self.rate_hz),
            ("hfov_deg", self.hfov_deg),
            ("vfov_deg", self.vfov_deg),
            ("min_range_m", self.min_range_m),
            ("max_range_m", self.max_range_m),
            ("mount_x_m", self.mount_x_m),
            ("mount_y_m", self.mount_y_m),
            ("mount_z_m", self.mount_z_m),
            ("pitch_deg", self.pitch_deg),
            ("noise.sigma_base_m", self.noise.sigma_base_m),
            (
                "noise.sigma_quadratic_per_m",
                self.noise.sigma_quadratic_per_m,
            ),
            ("noise.sigma_offset_m", self.noise.sigma_offset_m),
            ("quantisation.focal_px", self.quantisation.focal_px),
            ("quantisation.baseline_m", self.quantisation.baseline_m),
            ("quantisation.step_px", self.quantisation.step_px),
        ];
        for (field, v) in finite {
            if !v.is_finite() {
                return err(field, format!("must be a finite number, got {v}"));
            }
        }
        if self.rate_hz <= 0.0 {
            return err(
                "rate_hz",
                format!("the frame rate must be positive, got {} Hz", self.rate_hz),
            );
        }
        for (field, v) in [("hfov_deg", self.hfov_deg), ("vfov_deg", self.vfov_deg)] {
            if v <= 0.0 || v >= 180.0 {
                return err(
                    field,
                    format!(
                        "a pinhole camera's field of view must lie strictly between 0° and 180°, got {v}°"
                    ),
                );
            }
        }
        if self.vfov_deg * 0.5 + self.pitch_deg.abs() >= 89.0 {
            return err(
                "pitch_deg",
                format!(
                    "pitch {}° with a {}° vertical field of view would look straight up or down; |pitch| + vfov/2 must stay below 89°",
                    self.pitch_deg, self.vfov_deg
                ),
            );
        }
        if self.min_range_m < 0.0 {
            return err(
                "min_range_m",
                format!("must not be negative, got {} m", self.min_range_m),
            );
        }
        if self.min_range_m >= self.max_range_m {
            return err(
                "min_range_m",
                format!(
                    "the minimum range ({} m) must be less than the maximum range ({} m)",
                    self.min_range_m, self.max_range_m
                ),
            );
        }
        if self.mount_z_m <= 0.0 {
            return err(
                "mount_z_m",
                format!(
                    "the camera must be above the floor, got {} m",
                    self.mount_z_m
                ),
            );
        }
        for (field, v) in [
            ("noise.sigma_base_m", self.noise.sigma_base_m),
            (
                "noise.sigma_quadratic_per_m",
                self.noise.sigma_quadratic_per_m,
            ),
        ] {
            if v < 0.0 {
                return err(field, format!("must not be negative, got {v}"));
            }
        }
        for (field, v) in [
            ("quantisation.focal_px", self.quantisation.focal_px),
            ("quantisation.baseline_m", self.quantisation.baseline_m),
            ("quantisation.step_px", self.quantisation.step_px),
        ] {
            if v <= 0.0 {
                return err(field, format!("must be positive, got {v}"));
            }
        }
        Ok(())
    }

    /// Focal length in pixels along the image rows, from the horizontal field of view.
    pub fn fx(&self) -> f32 {
        self.width as f32 * 0.5 / (self.hfov_deg.to_radians() * 0.5).tan()
    }

    /// Focal length in pixels along the image columns, from the vertical field of view.
    pub fn fy(&self) -> f32 {
        self.height as f32 * 0.5 / (self.vfov_deg.to_radians() * 0.5).tan()
    }

    /// The geometric camera model a cloud carries (intrinsics, mount, range).
    pub fn camera_model(&self) -> CameraModel {
        CameraModel {
            width: self.width,
            height: self.height,
            fx: self.fx(),
            fy: self.fy(),
            cx: self.width as f32 * 0.5,
            cy: self.height as f32 * 0.5,
            origin: Vec3::new(self.mount_x_m, self.mount_y_m, self.mount_z_m),
            pitch: self.pitch_deg.to_radians(),
            min_range: self.min_range_m,
            max_range: self.max_range_m,
        }
    }
}

/// The calibration a point cloud comes with: pinhole intrinsics, the optical centre in the
/// chair frame, the pitch, and the usable range. A consumer (the doorway detector, the
/// occupancy grid's ray clearing) needs it to follow the ray of an invalid pixel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraModel {
    pub width: u32,
    pub height: u32,
    /// Focal length along rows, pixels.
    pub fx: f32,
    /// Focal length along columns, pixels.
    pub fy: f32,
    /// Principal point, pixels (pixel `u` has its centre at `u + 0.5`).
    pub cx: f32,
    pub cy: f32,
    /// Optical centre in the chair frame, metres.
    pub origin: Vec3,
    /// Elevation of the optical axis, radians (negative looks down).
    pub pitch: f32,
    /// Usable optical depth range, metres.
    pub min_range: f32,
    pub max_range: f32,
}

impl CameraModel {
    /// The optical axis in the chair frame (unit length).
    pub fn forward(&self) -> Vec3 {
        Vec3::new(self.pitch.cos(), 0.0, self.pitch.sin())
    }

    /// The ray through pixel centre (`u`, `v`) in the chair frame, scaled so that its
    /// component along the optical axis is 1: `origin + ray·z` is the point at optical
    /// depth `z`.
    pub fn ray(&self, u: u32, v: u32) -> Vec3 {
        self.ray_at(u as f32 + 0.5, v as f32 + 0.5)
    }

    /// The ray through the (sub-pixel) image position (`u`, `v`); see [`CameraModel::ray`].
    pub fn ray_at(&self, u: f32, v: f32) -> Vec3 {
        let a = (u - self.cx) / self.fx;
        let b = (v - self.cy) / self.fy;
        let (s, c) = self.pitch.sin_cos();
        Vec3::new(c + b * s, -a, s - b * c)
    }

    /// Optical depth of a chair-frame point (its distance along the optical axis).
    pub fn depth_of(&self, p: Vec3) -> f32 {
        (p - self.origin).dot(self.forward())
    }
}

/// Why a pixel has (or lacks) a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum PixelStatus {
    /// A point within the usable range.
    Valid,
    /// The ray hit nothing (it went over the walls into an open sky).
    NoReturn,
    /// The surface is nearer than the minimum range.
    TooNear,
    /// The surface is beyond the maximum range.
    TooFar,
    /// No measurement at all (the sensor dropped the frame).
    Dropout,
}

impl PixelStatus {
    pub fn is_valid(self) -> bool {
        self == PixelStatus::Valid
    }

    /// Too near or too far: a surface exists but its depth is unusable.
    pub fn is_out_of_range(self) -> bool {
        matches!(self, PixelStatus::TooNear | PixelStatus::TooFar)
    }
}

/// An organised point cloud: one entry per pixel, row-major (`index = v·width + u`, row 0
/// at the top of the image), points in the CHAIR frame (x forward, y left, z up, origin on
/// the floor at the footprint centre). Invalid pixels hold NaN and a [`PixelStatus`] other
/// than `Valid`.
#[derive(Debug, Clone, PartialEq)]
pub struct PointCloud {
    pub width: u32,
    pub height: u32,
    /// One point per pixel; NaN where the pixel is invalid.
    pub points: Vec<Vec3>,
    /// One status per pixel.
    pub status: Vec<PixelStatus>,
    /// The camera that took it.
    pub camera: CameraModel,
}

const NAN3: Vec3 = Vec3::splat(f32::NAN);

impl PointCloud {
    /// An all-invalid cloud (every pixel a [`PixelStatus::Dropout`]) of a default Kinect at
    /// the given resolution: what a consumer sees while the sensor drops out.
    pub fn invalid(width: u32, height: u32) -> Self {
        let camera = DepthCameraParams {
            width,
            height,
            ..Default::default()
        }
        .camera_model();
        Self::dropout(&camera)
    }

    /// An all-invalid cloud of the given camera.
    pub fn dropout(camera: &CameraModel) -> Self {
        let n = camera.width as usize * camera.height as usize;
        Self {
            width: camera.width,
            height: camera.height,
            points: vec![NAN3; n],
            status: vec![PixelStatus::Dropout; n],
            camera: *camera,
        }
    }

    /// Number of pixels.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Row-major index of pixel (`u`, `v`).
    pub fn index(&self, u: u32, v: u32) -> usize {
        v as usize * self.width as usize + u as usize
    }

    /// The point at pixel (`u`, `v`), if it is valid (and inside the image).
    pub fn get(&self, u: u32, v: u32) -> Option<Vec3> {
        if u >= self.width || v >= self.height {
            return None;
        }
        let i = self.index(u, v);
        self.is_valid(i).then(|| self.points[i])
    }

    /// The status of pixel (`u`, `v`) (`Dropout` outside the image).
    pub fn status_at(&self, u: u32, v: u32) -> PixelStatus {
        if u >= self.width || v >= self.height {
            return PixelStatus::Dropout;
        }
        self.status
            .get(self.index(u, v))
            .copied()
            .unwrap_or(PixelStatus::Dropout)
    }

    /// Whether pixel `i` holds a usable point (valid status and finite coordinates).
    pub fn is_valid(&self, i: usize) -> bool {
        self.status.get(i).is_some_and(|s| s.is_valid())
            && self.points.get(i).is_some_and(|p| p.is_finite())
    }

    /// The valid points, in pixel order.
    pub fn valid_points(&self) -> impl Iterator<Item = Vec3> + '_ {
        self.points
            .iter()
            .zip(&self.status)
            .filter(|(p, s)| s.is_valid() && p.is_finite())
            .map(|(p, _)| *p)
    }

    /// How many pixels hold a usable point.
    pub fn valid_count(&self) -> usize {
        self.valid_points().count()
    }

    /// Whether no pixel holds a usable point (a dropout or an empty cloud).
    pub fn is_all_invalid(&self) -> bool {
        self.valid_points().next().is_none()
    }
}

/// Renders one depth frame of `scene` seen from a chair at `chair_pose` (world frame).
///
/// `params` should have passed [`DepthCameraParams::validate`]; a zero-size image gives an
/// empty cloud and a non-finite pose an all-`Dropout` one. The noise is a pure function of
/// one `u64` drawn from `rng` and the pixel index, so a frame is reproducible from the
/// state of `rng`.
pub fn capture(
    scene: &Scene,
    chair_pose: Pose2,
    params: &DepthCameraParams,
    rng: &mut impl Rng,
) -> PointCloud {
    let mut cloud = PointCloud::dropout(&params.camera_model());
    capture_into(scene, chair_pose, params, rng, &mut cloud);
    cloud
}

/// [`capture`] into an existing cloud, reusing its buffers (no allocation once sized).
///
/// How: every pixel's 3-D ray is exact. The floor's depth depends only on the image row.
/// The solids a pixel can hit are gathered per image column from their angular extent
/// seen from the camera (a pitched camera's rays in one column do not share one azimuth,
/// so each column takes the azimuth span of its top and bottom rows), sorted by distance.
/// For each candidate, the rows whose elevation can reach its height band at its distance
/// are found by bisection (elevation falls monotonically down a column while
/// |pitch| + vfov/2 < 90°), a candidate that cannot be nearer than what those rows already
/// hit is skipped, and the rest are swept in a branch-free loop: the 2-D entry/exit of the
/// ray's horizontal projection through the footprint (two slabs for rectangles), then the
/// side face at the entry if the ray's height is inside the solid's band there, else its
/// top or underside inside the interval. Noise, quantisation and range checks follow in
/// one row-major pass.
pub fn capture_into(
    scene: &Scene,
    chair_pose: Pose2,
    params: &DepthCameraParams,
    rng: &mut impl Rng,
    cloud: &mut PointCloud,
) {
    let cam = params.camera_model();
    let (w, h) = (params.width as usize, params.height as usize);
    let n = w * h;
    cloud.width = params.width;
    cloud.height = params.height;
    cloud.camera = cam;
    cloud.points.resize(n, NAN3);
    cloud.status.resize(n, PixelStatus::Dropout);
    let seed = rng.next_u64();
    if n == 0 {
        return;
    }
    if !chair_pose.is_finite()
        || !cam.fx.is_finite()
        || !cam.fy.is_finite()
        || !cam.origin.is_finite()
    {
        cloud.points.fill(NAN3);
        cloud.status.fill(PixelStatus::Dropout);
        return;
    }

    let (sp, cp) = cam.pitch.sin_cos();
    let oz = cam.origin.z;
    // Per-row constants: the ray of pixel (u, v) is (dx[v], −a[u], dz[v]) in the chair frame.
    let mut dx = Vec::with_capacity(h);
    let mut dz = Vec::with_capacity(h);
    let mut inv_dz = Vec::with_capacity(h);
    let mut floor_t = Vec::with_capacity(h);
    for v in 0..h {
        let b = (v as f32 + 0.5 - cam.cy) / cam.fy;
        let rx = cp + b * sp;
        let rz = sp - b * cp;
        dx.push(rx);
        dz.push(rz);
        inv_dz.push(1.0 / rz);
        floor_t.push(if rz < 0.0 { -oz / rz } else { f32::INFINITY });
    }
    let a_col: Vec<f32> = (0..w).map(|u| (u as f32 + 0.5 - cam.cx) / cam.fx).collect();
    let (dx_lo, dx_hi) = (dx[0].min(dx[h - 1]), dx[0].max(dx[h - 1]));

    // Solids relative to the camera, in the chair's orientation, nearest first.
    let cam_world = chair_pose.transform_point(cam.origin.truncate());
    let inv_rot = Vec2::from_angle(-chair_pose.theta);
    let to_cam = |p: Vec2| inv_rot.rotate(p - cam_world);
    let mut solids: Vec<Prepared> = scene
        .solids
        .iter()
        .filter_map(|s| Prepared::new(s, oz, to_cam))
        .collect();
    solids.sort_by(|a, b| a.dmin.total_cmp(&b.dmin));

    let noise = params.noise;
    let quant = params.quantisation;
    // Depth is focal·baseline/disparity; in disparity steps, qks / steps.
    let qks = quant.focal_px * quant.baseline_m / quant.step_px;
    let table = gaussian_table();
    let (min_r, max_r) = (cam.min_range, cam.max_range);
    let origin = cam.origin;

    // Columns are done in blocks: depths first (column by column), then points row by row
    // within the block, so that the output is written in contiguous runs.
    let mut block = vec![0.0f32; COLUMN_BLOCK * h];
    let mut tz = [f32::INFINITY; COLUMN_BLOCK];
    let mut g = [0.0f32; COLUMN_BLOCK];
    for u0 in (0..w).step_by(COLUMN_BLOCK) {
        let bw = COLUMN_BLOCK.min(w - u0);
        for j in 0..bw {
            let a = a_col[u0 + j];
            let col = &mut block[j * h..(j + 1) * h];
            // The azimuths of this column's rays span those of its top and bottom rows.
            let az0 = (-a).atan2(dx_lo);
            let az1 = (-a).atan2(dx_hi);
            let (az_lo, az_hi) = (az0.min(az1) - 1e-4, az0.max(az1) + 1e-4);
            let hmax = (dx_hi * dx_hi + a * a).sqrt();
            col.copy_from_slice(&floor_t);
            for s in &solids {
                if !(s.full || (s.az_hi >= az_lo && s.az_lo <= az_hi)) {
                    continue;
                }
                let (v0, v1) = s.row_range(a, &dx, &dz);
                if v0 >= v1 {
                    continue;
                }
                let t_lb = s.dmin / hmax;
                if col[v0..v1].iter().all(|&b| b <= t_lb) {
                    continue; // Everything these rows could see of it is hidden.
                }
                let rows = v0..v1;
                match &s.shape {
                    Shape::Slabs { n, lo, hi } => sweep_slabs(
                        *n,
                        *lo,
                        *hi,
                        s.z_min - oz,
                        s.z_max - oz,
                        a,
                        &dx[rows.clone()],
                        &dz[rows.clone()],
                        &inv_dz[rows.clone()],
                        &mut col[rows],
                    ),
                    _ => {
                        for v in rows {
                            if let Some(t) = s.hit(dx[v], a, dz[v], oz) {
                                col[v] = col[v].min(t);
                            }
                        }
                    }
                }
            }
        }
        for v in 0..h {
            let (rx, rz) = (dx[v], dz[v]);
            let row = v * w + u0;
            let pts = &mut cloud.points[row..row + bw];
            let st = &mut cloud.status[row..row + bw];
            // Depths of this row's run, noise and quantisation as straight-line loops over
            // a fixed-size block (which the compiler vectorises), then status and points.
            for (j, t) in tz.iter_mut().enumerate().take(bw) {
                *t = block[j * h + v];
            }
            let mut zz = tz;
            if noise.enabled {
                // One hash gives the noise of two neighbouring pixels.
                let mut pair = (0.0f32, 0.0f32);
                for (j, gj) in g.iter_mut().enumerate().take(bw) {
                    let k = row + j;
                    if j == 0 || k % 2 == 0 {
                        pair = table.sample2(seed, (k / 2) as u64);
                    }
                    *gj = if k % 2 == 0 { pair.0 } else { pair.1 };
                }
                for j in 0..COLUMN_BLOCK {
                    let d = tz[j] - noise.sigma_offset_m;
                    zz[j] =
                        tz[j] + (noise.sigma_base_m + noise.sigma_quadratic_per_m * d * d) * g[j];
                }
            }
            if quant.enabled {
                for z in zz.iter_mut() {
                    // Round the disparity to whole steps: adding and subtracting 1.5·2²³
                    // rounds to an integer without a library call (infinity gives 0
                    // steps, i.e. infinity again).
                    let r = qks / *z;
                    let r = if r > 0.0 { r } else { 0.0 };
                    let r = if r < 4_000_000.0 { r } else { 4_000_000.0 };
                    let steps = (r + 12_582_912.0) - 12_582_912.0;
                    *z = qks / steps;
                }
            }
            for (j, (p, s)) in pts.iter_mut().zip(st.iter_mut()).enumerate() {
                let (t, z) = (tz[j], zz[j]);
                let status = if t == f32::INFINITY {
                    PixelStatus::NoReturn
                } else if z < min_r {
                    PixelStatus::TooNear
                } else if z > max_r {
                    PixelStatus::TooFar
                } else {
                    PixelStatus::Valid
                };
                *s = status;
                *p = if status == PixelStatus::Valid {
                    origin + Vec3::new(rx, -a_col[u0 + j], rz) * z
                } else {
                    NAN3
                };
            }
        }
    }
}

/// Columns rendered together before their points are written (output locality).
const COLUMN_BLOCK: usize = 32;

/// Branch-free sweep of one parallelogram (two slabs) over a run of rows of one column.
/// Heights are relative to the camera; `col` holds the nearest depth so far per row.
#[allow(clippy::too_many_arguments)]
fn sweep_slabs(
    n: [Vec2; 2],
    lo: [f32; 2],
    hi: [f32; 2],
    zbot: f32,
    ztop: f32,
    a: f32,
    dx: &[f32],
    dz: &[f32],
    inv_dz: &[f32],
    col: &mut [f32],
) {
    #[inline(always)]
    fn mn(x: f32, y: f32) -> f32 {
        if x < y { x } else { y }
    }
    #[inline(always)]
    fn mx(x: f32, y: f32) -> f32 {
        if x > y { x } else { y }
    }
    // den_k = n_k · (rx, −a) = n_k.x·rx + c_k.
    let (n0, c0, n1, c1) = (n[0].x, -n[0].y * a, n[1].x, -n[1].y * a);
    let (lo0, hi0, lo1, hi1) = (lo[0], hi[0], lo[1], hi[1]);
    let m = col.len().min(dx.len()).min(dz.len()).min(inv_dz.len());
    let (dx, dz, inv_dz, col) = (&dx[..m], &dz[..m], &inv_dz[..m], &mut col[..m]);
    for i in 0..m {
        let (rx, rz, irz) = (dx[i], dz[i], inv_dz[i]);
        let i0 = 1.0 / (n0 * rx + c0);
        let (ta, tb) = (lo0 * i0, hi0 * i0);
        let i1 = 1.0 / (n1 * rx + c1);
        let (tc, td) = (lo1 * i1, hi1 * i1);
        let t0 = mx(mx(mn(ta, tb), mn(tc, td)), 0.0);
        let t1 = mn(mx(ta, tb), mx(tc, td));
        let z0 = t0 * rz;
        let th = if z0 > ztop {
            ztop * irz
        } else if z0 < zbot {
            zbot * irz
        } else {
            t0
        };
        let hit = if th >= t0 && th <= t1 {
            th
        } else {
            f32::INFINITY
        };
        col[i] = mn(col[i], hit);
    }
}

/// A solid prepared for one frame: footprint relative to the camera, height band,
/// distances and angular extent.
struct Prepared {
    shape: Shape,
    z_min: f32,
    z_max: f32,
    /// 2-D distance from the camera to the footprint (0 if inside).
    dmin: f32,
    /// Angular extent (azimuth in the chair's orientation, radians).
    az_lo: f32,
    az_hi: f32,
    /// The camera is inside or next to the footprint: every column is a candidate.
    full: bool,
    /// The ray's elevation slope k = rise per horizontal metre must lie in [k_lo, k_hi] for
    /// the ray to meet the band [z_min, z_max] somewhere between dmin and dmax.
    k_lo: f32,
    k_hi: f32,
}

enum Shape {
    /// A parallelogram as two slabs `lo_k ≤ n_k·p ≤ hi_k` (p relative to the camera).
    Slabs {
        n: [Vec2; 2],
        lo: [f32; 2],
        hi: [f32; 2],
    },
    /// A general convex polygon: outward edge normals and `n·(vertex − camera)`.
    Polygon { normals: Vec<Vec2>, nums: Vec<f32> },
    /// A circle: centre relative to the camera and radius squared.
    Circle { c: Vec2, r2: f32 },
}

impl Prepared {
    fn new(s: &crate::scene::Solid, oz: f32, to_cam: impl Fn(Vec2) -> Vec2) -> Option<Self> {
        if !s.z_min.is_finite() || !s.z_max.is_finite() || s.z_max <= s.z_min {
            return None;
        }
        let (shape, dmin, dmax, az_lo, az_hi, full) = match &s.footprint {
            Footprint::Polygon(pts) => {
                if pts.len() < 3 || pts.iter().any(|p| !p.is_finite()) {
                    return None;
                }
                let rel: Vec<Vec2> = pts.iter().map(|p| to_cam(*p)).collect();
                let dmin = polygon_distance(&rel);
                let dmax = rel.iter().map(|p| p.length()).fold(0.0, f32::max);
                let centroid = rel.iter().copied().sum::<Vec2>() / rel.len() as f32;
                let (az_lo, az_hi, full) = if dmin < 1e-3 || centroid.length() < 1e-6 {
                    (0.0, 0.0, true)
                } else {
                    let ac = centroid.y.atan2(centroid.x);
                    let (mut lo, mut hi) = (0.0f32, 0.0f32);
                    for p in &rel {
                        let d = crate::geom::wrap_angle(p.y.atan2(p.x) - ac);
                        lo = lo.min(d);
                        hi = hi.max(d);
                    }
                    (ac + lo, ac + hi, false)
                };
                (polygon_shape(&rel), dmin, dmax, az_lo, az_hi, full)
            }
            Footprint::Circle { center, radius } => {
                let c = to_cam(*center);
                let d = c.length();
                let dmin = (d - radius).max(0.0);
                let shape = Shape::Circle {
                    c,
                    r2: radius * radius,
                };
                if d <= radius + 1e-3 {
                    (shape, dmin, d + radius, 0.0, 0.0, true)
                } else {
                    let ac = c.y.atan2(c.x);
                    let half = (radius / d).asin();
                    (shape, dmin, d + radius, ac - half, ac + half, false)
                }
            }
        };
        // Extreme slopes of rays that meet the band over [dmin, dmax], with a margin.
        let (bot, top) = (s.z_min - oz, s.z_max - oz);
        let over = |num: f32, d: f32| {
            if d > 1e-6 {
                num / d
            } else if num >= 0.0 {
                f32::INFINITY
            } else {
                f32::NEG_INFINITY
            }
        };
        let k_lo = if bot < 0.0 {
            over(bot, dmin)
        } else {
            over(bot, dmax)
        };
        let k_hi = if top > 0.0 {
            over(top, dmin)
        } else {
            over(top, dmax)
        };
        let margin = 1e-4 * (1.0 + k_lo.abs().min(1e6)).max(1.0 + k_hi.abs().min(1e6));
        Some(Self {
            shape,
            z_min: s.z_min,
            z_max: s.z_max,
            dmin,
            az_lo,
            az_hi,
            full,
            k_lo: k_lo - margin,
            k_hi: k_hi + margin,
        })
    }

    /// The rows [v0, v1) of column `a` whose rays can meet this solid's height band.
    fn row_range(&self, a: f32, dx: &[f32], dz: &[f32]) -> (usize, usize) {
        let k = |v: usize| dz[v] / (dx[v] * dx[v] + a * a).sqrt();
        // k falls monotonically with v: find the first row with k ≤ k_hi and the first with k < k_lo.
        let first = |pred: &dyn Fn(f32) -> bool| {
            let (mut lo, mut hi) = (0usize, dx.len());
            while lo < hi {
                let mid = (lo + hi) / 2;
                if pred(k(mid)) {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            lo
        };
        let v0 = first(&|kv| kv <= self.k_hi);
        let v1 = first(&|kv| kv < self.k_lo);
        (v0, v1)
    }

    /// Optical depth at which the ray (rx, −a, rz) from the camera (height `oz`) first
    /// meets the prism, if it does (the scalar test, for shapes other than slabs).
    fn hit(&self, rx: f32, a: f32, rz: f32, oz: f32) -> Option<f32> {
        let dh = Vec2::new(rx, -a);
        let (t0, t1) = match &self.shape {
            Shape::Slabs { n, lo, hi } => {
                let mut t0 = 0.0f32;
                let mut t1 = f32::INFINITY;
                for k in 0..2 {
                    let den = n[k].dot(dh);
                    if den.abs() < 1e-12 {
                        if lo[k] > 0.0 || hi[k] < 0.0 {
                            return None;
                        }
                    } else {
                        let (ta, tb) = (lo[k] / den, hi[k] / den);
                        t0 = t0.max(ta.min(tb));
                        t1 = t1.min(ta.max(tb));
                    }
                }
                (t0, t1)
            }
            Shape::Polygon { normals, nums } => {
                let mut t0 = 0.0f32;
                let mut t1 = f32::INFINITY;
                for (nrm, num) in normals.iter().zip(nums) {
                    let den = nrm.dot(dh);
                    if den.abs() < 1e-12 {
                        if *num < 0.0 {
                            return None;
                        }
                    } else {
                        let t = num / den;
                        if den < 0.0 {
                            t0 = t0.max(t);
                        } else {
                            t1 = t1.min(t);
                        }
                    }
                }
                (t0, t1)
            }
            Shape::Circle { c, r2 } => {
                let aa = dh.length_squared();
                let bb = dh.dot(*c);
                let cc = c.length_squared() - r2;
                let disc = bb * bb - aa * cc;
                if disc < 0.0 {
                    return None;
                }
                let sq = disc.sqrt();
                ((bb - sq) / aa, (bb + sq) / aa)
            }
        };
        let t0 = t0.max(0.0);
        if t0 > t1 {
            return None;
        }
        let z0 = oz + t0 * rz;
        if z0 >= self.z_min && z0 <= self.z_max {
            Some(t0)
        } else if z0 > self.z_max {
            // Above the prism at entry: the ray may come down onto its top.
            let t = (self.z_max - oz) / rz;
            (rz < 0.0 && t <= t1).then_some(t)
        } else {
            // Below the prism at entry: the ray may rise into its underside.
            let t = (self.z_min - oz) / rz;
            (rz > 0.0 && t <= t1).then_some(t)
        }
    }
}

/// Distance from the origin to a convex CCW polygon (0 inside).
fn polygon_distance(pts: &[Vec2]) -> f32 {
    let n = pts.len();
    let mut inside = true;
    let mut best = f32::INFINITY;
    for i in 0..n {
        let a = pts[i];
        let e = pts[(i + 1) % n] - a;
        if e.perp_dot(-a) < 0.0 {
            inside = false;
        }
        let t = ((-a).dot(e) / e.length_squared().max(1e-12)).clamp(0.0, 1.0);
        best = best.min((a + e * t).length());
    }
    if inside { 0.0 } else { best }
}

fn polygon_shape(rel: &[Vec2]) -> Shape {
    if rel.len() == 4 {
        let e: Vec<Vec2> = (0..4).map(|i| rel[(i + 1) % 4] - rel[i]).collect();
        let parallel = |x: Vec2, y: Vec2| x.perp_dot(y).abs() <= 1e-5 * x.length() * y.length();
        if parallel(e[0], e[2])
            && parallel(e[1], e[3])
            && e[0].length() > 1e-6
            && e[1].length() > 1e-6
        {
            let n0 = e[0].perp().normalize();
            let n1 = e[1].perp().normalize();
            let (a0, b0) = (n0.dot(rel[0]), n0.dot(rel[2]));
            let (a1, b1) = (n1.dot(rel[1]), n1.dot(rel[3]));
            return Shape::Slabs {
                n: [n0, n1],
                lo: [a0.min(b0), a1.min(b1)],
                hi: [a0.max(b0), a1.max(b1)],
            };
        }
    }
    let n = rel.len();
    let mut normals = Vec::with_capacity(n);
    let mut nums = Vec::with_capacity(n);
    for i in 0..n {
        let a = rel[i];
        let e = rel[(i + 1) % n] - a;
        let outward = Vec2::new(e.y, -e.x);
        normals.push(outward);
        nums.push(outward.dot(a));
    }
    Shape::Polygon { normals, nums }
}

/// Standard normal samples as a pure function of (seed, index): a SplitMix64 hash of the
/// pair picks a point on a piecewise-linear inverse normal CDF with [`GAUSS_CELLS`] cells
/// (exact quantiles at the cell edges, so the distribution is the normal one truncated at
/// about ±3.9σ). Four times faster than a Ziggurat draw and order-independent.
struct GaussianTable {
    q: Vec<f32>,
}

/// Cells of the tabulated inverse normal CDF.
const GAUSS_CELLS: usize = 4096;

fn gaussian_table() -> &'static GaussianTable {
    static TABLE: std::sync::OnceLock<GaussianTable> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let n = GAUSS_CELLS;
        let mut q: Vec<f32> = (0..=n)
            .map(|j| inverse_normal_cdf(j as f64 / n as f64) as f32)
            .collect();
        // The two open tail cells end at the quantiles of a quarter cell.
        q[0] = inverse_normal_cdf(0.25 / n as f64) as f32;
        q[n] = -q[0];
        GaussianTable { q }
    })
}

impl GaussianTable {
    /// One standard normal sample for (seed, index).
    #[cfg(test)]
    fn sample(&self, seed: u64, i: u64) -> f32 {
        self.sample2(seed, i).0
    }

    /// Two independent standard normal samples for (seed, index), from one 64-bit hash:
    /// each half gives a 12-bit cell and a 20-bit position inside it.
    #[inline]
    fn sample2(&self, seed: u64, i: u64) -> (f32, f32) {
        let hsh = splitmix64(seed ^ i.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let pick = |x: u32| {
            let cell = (x >> 20) as usize; // 12 bits: 0..4096
            let frac = (x & 0xF_FFFF) as f32 * (1.0 / 1_048_576.0);
            let (a, b) = (self.q[cell], self.q[cell + 1]);
            a + (b - a) * frac
        };
        (pick((hsh >> 32) as u32), pick(hsh as u32))
    }
}

fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Inverse of the standard normal CDF (Acklam's rational approximation, relative error
/// below 1.2e-9); ±infinity at 0 and 1.
fn inverse_normal_cdf(p: f64) -> f64 {
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383_577_518_672_69e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let plow = 0.02425;
    if p < plow {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - plow {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -inverse_normal_cdf(1.0 - p)
    }
}

/// A voxel-grid filter (like PCL's `VoxelGrid`, which move_base's costmap feeds use): the
/// valid points are binned into cubes of side `voxel_m` and each occupied cube gives the
/// centroid of its points. Output is sorted by voxel (deterministic). A `voxel_m` that is
/// not a positive finite number returns all valid points unchanged.
pub fn voxel_downsample(cloud: &PointCloud, voxel_m: f32) -> Vec<Vec3> {
    if !(voxel_m.is_finite() && voxel_m > 0.0) {
        return cloud.valid_points().collect();
    }
    let inv = 1.0 / voxel_m;
    const BIAS: i32 = 1 << 20;
    const CHUNK: usize = 64;
    let limit = BIAS as f32;
    let mut map = VoxelTable::new();
    // Neighbouring pixels mostly fall in the same voxel: accumulate runs before hashing.
    let (mut run_key, mut run_sum, mut run_n) = (u64::MAX, Vec3::ZERO, 0u32);
    let mut keys = [u64::MAX; CHUNK];
    for (pc, sc) in cloud.points.chunks(CHUNK).zip(cloud.status.chunks(CHUNK)) {
        // Keys first, in a straight-line loop; an invalid or absurd point gets u64::MAX.
        for ((k, p), s) in keys.iter_mut().zip(pc).zip(sc) {
            let q = *p * inv;
            let ok = *s == PixelStatus::Valid
                && q.x.abs() < limit
                && q.y.abs() < limit
                && q.z.abs() < limit;
            // Floor without a library call or a saturating cast (`floor` is a libm call on
            // baseline x86-64): adding 1.5·2²³ rounds to an integer, one is taken off where
            // that rounded up, and the same addition leaves floor + 2²² in the low mantissa
            // bits, from which the biased index follows. NaN is masked by `ok`.
            const M: f32 = 12_582_912.0;
            let fl = |x: f32| {
                let r = (x + M) - M;
                let f = if r > x { r - 1.0 } else { r };
                (((f + M).to_bits() & 0x7F_FFFF) as i32 - (1 << 22) + BIAS) as u64 & 0x1F_FFFF
            };
            let key = (fl(q.x) << 42) | (fl(q.y) << 21) | fl(q.z);
            *k = if ok { key } else { u64::MAX };
        }
        for (&key, p) in keys.iter().zip(pc) {
            if key == u64::MAX {
                continue;
            }
            if key == run_key {
                run_sum += *p;
                run_n += 1;
            } else {
                if run_n > 0 {
                    map.add(run_key, run_sum, run_n);
                }
                (run_key, run_sum, run_n) = (key, *p, 1);
            }
        }
    }
    if run_n > 0 {
        map.add(run_key, run_sum, run_n);
    }
    let mut cells: Vec<(u64, Vec3)> = map
        .keys
        .iter()
        .zip(&map.sums)
        .map(|(k, (s, c))| (*k, *s / *c as f32))
        .collect();
    cells.sort_unstable_by_key(|c| c.0);
    cells.into_iter().map(|c| c.1).collect()
}

/// An open-addressing (linear probing) table from packed voxel keys to running sums: a
/// few nanoseconds a lookup where a general `HashMap` takes several times that.
struct VoxelTable {
    /// Slot → index into `keys`/`sums` plus one (0: empty).
    slots: Vec<u32>,
    keys: Vec<u64>,
    sums: Vec<(Vec3, u32)>,
}

impl VoxelTable {
    fn new() -> Self {
        Self {
            slots: vec![0; 1 << 14],
            keys: Vec::new(),
            sums: Vec::new(),
        }
    }

    fn slot(&self, key: u64) -> usize {
        let z = (key ^ (key >> 29)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        ((z ^ (z >> 32)) as usize) & (self.slots.len() - 1)
    }

    fn add(&mut self, key: u64, sum: Vec3, n: u32) {
        let mask = self.slots.len() - 1;
        let mut i = self.slot(key);
        loop {
            let e = self.slots[i];
            if e == 0 {
                self.slots[i] = self.keys.len() as u32 + 1;
                self.keys.push(key);
                self.sums.push((sum, n));
                if self.keys.len() * 2 > self.slots.len() {
                    self.grow();
                }
                return;
            }
            let k = (e - 1) as usize;
            if self.keys[k] == key {
                self.sums[k].0 += sum;
                self.sums[k].1 += n;
                return;
            }
            i = (i + 1) & mask;
        }
    }

    fn grow(&mut self) {
        self.slots = vec![0; self.slots.len() * 2];
        let mask = self.slots.len() - 1;
        for (k, &key) in self.keys.iter().enumerate() {
            let mut i = self.slot(key);
            while self.slots[i] != 0 {
                i = (i + 1) & mask;
            }
            self.slots[i] = k as u32 + 1;
        }
    }
}

/// Writes the valid points of `cloud` as an ASCII PLY file (x, y, z in the chair frame,
/// metres), atomically (a temporary file, then a rename).
pub fn write_ply(path: &Path, cloud: &PointCloud) -> std::io::Result<()> {
    use std::fmt::Write as _;
    let n = cloud.valid_count();
    let mut s = String::with_capacity(128 + n * 28);
    s.push_str("ply\nformat ascii 1.0\ncomment blendchair depth camera, chair frame (x forward, y left, z up), metres\n");
    let _ = writeln!(s, "element vertex {n}");
    s.push_str("property float x\nproperty float y\nproperty float z\nend_header\n");
    for p in cloud.valid_points() {
        let _ = writeln!(s, "{:.4} {:.4} {:.4}", p.x, p.y, p.z);
    }
    write_atomically(path, s.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_params_are_a_valid_kinect() {
        let p = DepthCameraParams::default();
        p.validate().unwrap();
        // 640 px over 57°: fx = 320 / tan(28.5°) ≈ 589 px.
        assert!((p.fx() - 320.0 / 28.5f32.to_radians().tan()).abs() < 1e-3);
        // Nguyen et al.: σ(1 m) = 1.2 mm + 1.9 mm·0.36 = 1.884 mm.
        assert!((p.noise.sigma(1.0) - 0.001884).abs() < 1e-6);
        // Kinect quantisation at 4 m is a few centimetres.
        let q = p.quantisation.step_at(4.0);
        assert!(q > 0.04 && q < 0.05, "{q}");
    }

    #[test]
    fn central_ray_is_the_optical_axis() {
        let cam = DepthCameraParams {
            width: 2,
            height: 2,
            ..Default::default()
        }
        .camera_model();
        let r = cam.ray_at(1.0, 1.0);
        assert!((r - cam.forward()).length() < 1e-6);
        let p = cam.origin + cam.ray(0, 1) * 2.0;
        assert!((cam.depth_of(p) - 2.0).abs() < 1e-5);
    }

    #[test]
    fn gaussian_table_has_unit_variance() {
        let t = gaussian_table();
        let n = 200_000u64;
        let (mut s1, mut s2, mut max) = (0.0f64, 0.0f64, 0.0f32);
        for i in 0..n {
            let x = t.sample(42, i);
            s1 += x as f64;
            s2 += (x * x) as f64;
            max = max.max(x.abs());
        }
        let mean = s1 / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "variance {var}");
        assert!(max > 3.0 && max < 3.95, "max {max}");
        assert!((inverse_normal_cdf(0.975) - 1.959964).abs() < 1e-5);
    }

    #[test]
    fn elevation_falls_monotonically_down_every_column() {
        for pitch in [-60.0f32, -10.0, 0.0, 30.0, 67.0] {
            let p = DepthCameraParams {
                width: 64,
                height: 48,
                hfov_deg: 120.0,
                vfov_deg: 43.0,
                pitch_deg: pitch,
                ..Default::default()
            };
            p.validate().unwrap();
            let cam = p.camera_model();
            for u in 0..64 {
                let k: Vec<f32> = (0..48)
                    .map(|v| cam.ray(u, v))
                    .map(|r| r.z / r.truncate().length())
                    .collect();
                assert!(
                    k.windows(2).all(|w| w[1] < w[0]),
                    "pitch {pitch}, column {u}"
                );
            }
        }
    }

    #[test]
    fn quantisation_is_idempotent_and_close() {
        let q = DisparityQuantisation::default();
        for z in [0.9f32, 1.7, 2.5, 3.9] {
            let a = q.quantise(z);
            assert!((a - z).abs() <= 0.5 * q.step_at(z) * 1.05, "{z} -> {a}");
            assert!((q.quantise(a) - a).abs() < 1e-4);
        }
    }
}
