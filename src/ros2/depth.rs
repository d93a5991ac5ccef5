//! The depth camera's organised cloud as sensor_msgs/PointCloud2, and back into what the
//! doorway detector reads: a [`PointCloud`] (one point per pixel, chair frame) with the
//! [`CameraModel`] that took it.
//!
//! **Shape.** The detector follows every pixel's ray, so only an organised cloud will do:
//! `height` > 1, one point per pixel, row-major with row 0 at the top of the image (as depth
//! camera drivers publish it), exactly the configured camera's `width` × `height`
//! (`perception.depth`, the simulator's camera: 640 × 480 by default), FLOAT32 `x`, `y`, `z`.
//!
//! **Frames.** The detector works in the chair frame (`base_link`: x forward, y left, z up
//! from the floor at the footprint centre), with the camera's mount and pitch in it from the
//! configured camera. A cloud is accepted in one of two frames:
//! - the chair's (`--base-frame`): taken as it is;
//! - the camera's optical frame (`--camera-frame`, by default `camera_depth_optical_frame`;
//!   REP 103's `_optical` convention: z along the optical axis, x right and y down in the
//!   image), as depth camera drivers publish it: moved into the chair frame by the configured
//!   mount, p = origin + (c·z + s·y, −x, s·z − c·y), with s, c the sine and cosine of the
//!   pitch. There is no tf lookup: the mount must be the configured one (`ros2 sim` publishes
//!   the same transform on `/tf_static`, where it can be compared).
//!
//! **Pixels.** A finite point is a measurement: `Valid` inside the configured range,
//! `TooNear` / `TooFar` outside it (as the simulated camera marks them). A point with a NaN
//! or infinite coordinate is a pixel without one (`Dropout`): drivers write NaN for every
//! invalid pixel, too near, too far or nothing, so none is taken as seen through.
//!
//! **Check.** A cloud whose valid points do not lie on the configured camera's pixel rays —
//! another camera or mount, a flipped image, the wrong frame — is refused
//! ([`DepthCloudError::OffRays`]) rather than read into a wrong doorway.

use glam::Vec3;

use super::msg::{PointCloud2, Time};
use super::sensing::{SensingError, xyz_message, xyz_points};
use crate::pointcloud::{CameraModel, NAN_POINT, PixelStatus, PointCloud};

/// A valid point farther than this from its pixel's ray (in pixels, either image axis) is
/// off its ray.
pub const RAY_TOLERANCE_PX: f32 = 2.0;
/// More than this fraction of the valid points off their rays refuses the cloud.
pub const MAX_OFF_RAY_FRACTION: f32 = 0.05;

/// Why an organised depth cloud cannot go to the doorway detector.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DepthCloudError {
    /// An unorganised cloud (height 1): no pixel grid to follow rays in.
    #[error(
        "the cloud is not organised ({width}×{height}): the doorway detector needs the depth \
         image's rows (height > 1)"
    )]
    NotOrganised { width: u32, height: u32 },
    /// Organised, but not the configured camera's size.
    #[error(
        "the cloud is {width}×{height}, the configured camera (perception.depth) {want_width}×{want_height}"
    )]
    Size {
        width: u32,
        height: u32,
        want_width: u32,
        want_height: u32,
    },
    /// Neither the chair's frame nor the camera's optical frame.
    #[error(
        "frame `{got}` is neither the chair's `{base}` nor the camera's optical frame `{camera}` (no tf lookup)"
    )]
    Frame {
        got: String,
        base: String,
        camera: String,
    },
    /// The fields or the sizes do not add up.
    #[error("{0}")]
    Layout(SensingError),
    /// Too many valid points off their pixel's ray.
    #[error(
        "{off} of {valid} valid points lie more than {RAY_TOLERANCE_PX} px off the configured \
         camera's pixel rays (another camera, mount or frame?)"
    )]
    OffRays { off: usize, valid: usize },
}

/// The frame a depth cloud is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CloudFrame {
    /// The chair's (`base_link`).
    Base,
    /// The camera's optical frame (z forward, x right, y down).
    Optical,
}

/// A chair-frame point in the camera's optical frame.
pub fn to_optical(camera: &CameraModel, p: Vec3) -> Vec3 {
    let (s, c) = camera.pitch.sin_cos();
    let d = p - camera.origin;
    Vec3::new(-d.y, s * d.x - c * d.z, c * d.x + s * d.z)
}

/// An optical-frame point in the chair frame.
pub fn from_optical(camera: &CameraModel, q: Vec3) -> Vec3 {
    let (s, c) = camera.pitch.sin_cos();
    camera.origin + Vec3::new(c * q.z + s * q.y, -q.x, s * q.z - c * q.y)
}

/// The rotation of the optical frame in the chair frame (its axes as columns), for `/tf`.
pub fn optical_rotation(camera: &CameraModel) -> glam::DQuat {
    let (s, c) = (camera.pitch as f64).sin_cos();
    glam::DQuat::from_mat3(&glam::DMat3::from_cols(
        glam::DVec3::new(0.0, -1.0, 0.0),
        glam::DVec3::new(s, 0.0, -c),
        glam::DVec3::new(c, 0.0, s),
    ))
}

/// The organised cloud `cloud` (chair frame) as a PointCloud2 in `frame_id`, which is the
/// chair's frame or the camera's optical frame as `kind` says: little-endian FLOAT32 x, y, z
/// in 16-byte points (as PCL writes them), invalid pixels NaN, `is_dense` false.
pub fn depth_message(
    cloud: &PointCloud,
    stamp: Time,
    frame_id: &str,
    kind: CloudFrame,
) -> PointCloud2 {
    let points = (0..cloud.len()).map(|i| {
        if !cloud.is_valid(i) {
            NAN_POINT
        } else {
            match kind {
                CloudFrame::Base => cloud.points[i],
                CloudFrame::Optical => to_optical(&cloud.camera, cloud.points[i]),
            }
        }
    });
    xyz_message(points, cloud.height, cloud.width, false, stamp, frame_id)
}

/// The checks of [`depth_cloud`] that need no point read: organised, the configured
/// camera's size, one of the two frames (which one is returned).
pub fn check_shape(
    msg: &PointCloud2,
    camera: &CameraModel,
    base_frame: &str,
    camera_frame: &str,
) -> Result<CloudFrame, DepthCloudError> {
    if msg.height <= 1 {
        return Err(DepthCloudError::NotOrganised {
            width: msg.width,
            height: msg.height,
        });
    }
    if (msg.width, msg.height) != (camera.width, camera.height) {
        return Err(DepthCloudError::Size {
            width: msg.width,
            height: msg.height,
            want_width: camera.width,
            want_height: camera.height,
        });
    }
    let frame = &msg.header.frame_id;
    if frame.is_empty() || frame == base_frame {
        Ok(CloudFrame::Base)
    } else if frame == camera_frame {
        Ok(CloudFrame::Optical)
    } else {
        Err(DepthCloudError::Frame {
            got: frame.clone(),
            base: base_frame.into(),
            camera: camera_frame.into(),
        })
    }
}

/// The organised cloud `msg` in the chair frame, with `camera` (the configured camera's
/// model) as the camera that took it; see the module docs for what is accepted.
pub fn depth_cloud(
    msg: &PointCloud2,
    camera: &CameraModel,
    base_frame: &str,
    camera_frame: &str,
) -> Result<PointCloud, DepthCloudError> {
    let kind = check_shape(msg, camera, base_frame, camera_frame)?;
    // The layout first: only a cloud whose data holds its points sizes the buffers.
    let xyz = xyz_points(msg).map_err(DepthCloudError::Layout)?;
    let n = (msg.width as usize).saturating_mul(msg.height as usize);
    let mut points = Vec::with_capacity(n);
    let mut status = Vec::with_capacity(n);
    let (s, c) = camera.pitch.sin_cos();
    let (mut valid, mut off) = (0usize, 0usize);
    let w = msg.width as usize;
    for (i, q) in xyz.enumerate() {
        if !q.is_finite() {
            points.push(NAN_POINT);
            status.push(PixelStatus::Dropout);
            continue;
        }
        let p = match kind {
            CloudFrame::Base => q,
            CloudFrame::Optical => from_optical(camera, q),
        };
        // The pixel this point projects to against the pixel it is stored at.
        let d = p - camera.origin;
        let depth = c * d.x + s * d.z;
        let (u, v) = ((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
        let on_ray = depth > 1e-3 && {
            let pu = camera.cx + camera.fx * (-d.y) / depth;
            let pv = camera.cy + camera.fy * (s * d.x - c * d.z) / depth;
            (pu - u).abs() <= RAY_TOLERANCE_PX && (pv - v).abs() <= RAY_TOLERANCE_PX
        };
        valid += 1;
        off += !on_ray as usize;
        let st = if depth < camera.min_range {
            PixelStatus::TooNear
        } else if depth > camera.max_range {
            PixelStatus::TooFar
        } else {
            PixelStatus::Valid
        };
        points.push(if st.is_valid() { p } else { NAN_POINT });
        status.push(st);
    }
    if off as f32 > MAX_OFF_RAY_FRACTION * valid as f32 {
        return Err(DepthCloudError::OffRays { off, valid });
    }
    Ok(PointCloud {
        width: msg.width,
        height: msg.height,
        points,
        status,
        camera: *camera,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;
    use crate::sensors::depth::{DepthCameraParams, capture};
    use rand::SeedableRng;

    fn small() -> DepthCameraParams {
        DepthCameraParams {
            width: 80,
            height: 60,
            ..DepthCameraParams::default()
        }
    }

    fn captured() -> PointCloud {
        let scene = Scene::load("scenes/open_doorway.ron").unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        capture(&scene, scene.start, &small(), &mut rng)
    }

    #[test]
    fn optical_frame_round_trips_and_its_rotation_is_the_mount() {
        let cam = small().camera_model();
        let p = Vec3::new(2.0, 0.3, 0.4);
        let q = to_optical(&cam, p);
        assert!((from_optical(&cam, q) - p).length() < 1e-5);
        // The optical axis (optical z) is the camera's forward; optical x is the chair's −y.
        assert!((from_optical(&cam, Vec3::Z) - cam.origin - cam.forward()).length() < 1e-6);
        assert!((from_optical(&cam, Vec3::X) - cam.origin - Vec3::NEG_Y).length() < 1e-6);
        let r = optical_rotation(&cam);
        for q in [Vec3::X, Vec3::Y, Vec3::Z, Vec3::new(0.3, -1.0, 2.0)] {
            let want = from_optical(&cam, q) - cam.origin;
            let got = r * q.as_dvec3();
            assert!((got.as_vec3() - want).length() < 1e-6, "{q}");
        }
    }

    #[test]
    fn a_captured_cloud_round_trips_in_either_frame() {
        let cloud = captured();
        let cam = cloud.camera;
        for (frame, kind) in [
            ("base_link", CloudFrame::Base),
            ("camera_depth_optical_frame", CloudFrame::Optical),
        ] {
            let msg = depth_message(&cloud, Time::default(), frame, kind);
            assert_eq!(
                (msg.width, msg.height, msg.data.len()),
                (80, 60, 80 * 60 * 16)
            );
            let back = depth_cloud(&msg, &cam, "base_link", "camera_depth_optical_frame").unwrap();
            assert_eq!(back.camera, cam);
            for i in 0..cloud.len() {
                if cloud.is_valid(i) {
                    assert_eq!(back.status[i], PixelStatus::Valid);
                    assert!((back.points[i] - cloud.points[i]).length() < 1e-4);
                } else {
                    // NaN on the wire: no measurement.
                    assert_eq!(back.status[i], PixelStatus::Dropout);
                }
            }
        }
    }

    #[test]
    fn unfit_clouds_are_refused_and_none_panics() {
        let cloud = captured();
        let cam = cloud.camera;
        let ok = depth_message(&cloud, Time::default(), "base_link", CloudFrame::Base);
        let refuse = |m: &PointCloud2| depth_cloud(m, &cam, "base_link", "cam").unwrap_err();
        // Unorganised (the sensing clouds), another size, another frame.
        let flat = super::super::sensing::cloud_message(&[Vec3::X], Time::default(), "base_link");
        assert!(matches!(
            refuse(&flat),
            DepthCloudError::NotOrganised { .. }
        ));
        let mut m = ok.clone();
        m.width = 40;
        assert!(matches!(refuse(&m), DepthCloudError::Size { .. }));
        let mut m = ok.clone();
        m.header.frame_id = "map".into();
        assert!(matches!(refuse(&m), DepthCloudError::Frame { .. }));
        // Truncated data, a missing field, a point step too short for the fields.
        let mut m = ok.clone();
        m.data.truncate(m.data.len() - 1);
        assert!(matches!(refuse(&m), DepthCloudError::Layout(_)));
        let mut m = ok.clone();
        m.fields.pop();
        assert!(matches!(refuse(&m), DepthCloudError::Layout(_)));
        let mut m = ok.clone();
        m.point_step = 8;
        assert!(matches!(refuse(&m), DepthCloudError::Layout(_)));
        let mut m = ok.clone();
        m.row_step = u32::MAX;
        assert!(matches!(refuse(&m), DepthCloudError::Layout(_)));
        // The image upside down (rows reversed): the points are off their pixels' rays.
        let mut m = ok.clone();
        let row = (m.row_step) as usize;
        let rows: Vec<Vec<u8>> = m.data.chunks(row).rev().map(<[u8]>::to_vec).collect();
        m.data = rows.concat();
        assert!(matches!(refuse(&m), DepthCloudError::OffRays { .. }));
        // An optical-frame cloud labelled as the chair's: off the rays too.
        let mut m = depth_message(&cloud, Time::default(), "base_link", CloudFrame::Optical);
        m.header.frame_id = "base_link".into();
        assert!(matches!(refuse(&m), DepthCloudError::OffRays { .. }));
        // Garbage values (NaN, inf, huge) read as pixels without a measurement or off-ray,
        // never a panic; an all-NaN cloud is accepted and has no valid pixel.
        let mut m = ok.clone();
        for (i, b) in m.data.iter_mut().enumerate() {
            *b = (i * 7919 % 251) as u8;
        }
        let _ = depth_cloud(&m, &cam, "base_link", "cam");
        let mut m = ok.clone();
        for chunk in m.data.chunks_mut(4) {
            chunk.copy_from_slice(&f32::NAN.to_le_bytes());
        }
        let all_nan = depth_cloud(&m, &cam, "base_link", "cam").unwrap();
        assert!(all_nan.is_all_invalid());
        // Zero-sized and absurd headers.
        let mut m = ok.clone();
        m.width = 0;
        m.height = 2;
        assert!(matches!(refuse(&m), DepthCloudError::Size { .. }));
        let zero_cam = CameraModel {
            width: 0,
            height: 2,
            ..cam
        };
        let _ = depth_cloud(&m, &zero_cam, "base_link", "cam");
        let mut m = ok;
        m.width = u32::MAX;
        m.height = u32::MAX;
        let big = CameraModel {
            width: u32::MAX,
            height: u32::MAX,
            ..cam
        };
        assert!(matches!(
            depth_cloud(&m, &big, "base_link", "cam"),
            Err(DepthCloudError::Layout(_))
        ));
    }
}
