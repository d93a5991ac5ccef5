//! The camera model of a [`DepthCameraParams`]: focal lengths from the fields of view and
//! the [`CameraModel`] (intrinsics, mount, range) every cloud it takes carries.

use glam::Vec3;

use super::DepthCameraParams;
use crate::pointcloud::{CameraModel, PointCloud};

impl DepthCameraParams {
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
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
