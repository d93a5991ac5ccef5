//! The camera model a point cloud carries: pinhole intrinsics, the optical centre and pitch
//! in the chair frame, and the usable range, from which the ray of any pixel follows.

use glam::Vec3;
use serde::{Deserialize, Serialize};

/// The calibration a point cloud comes with: pinhole intrinsics, the optical centre in the
/// chair frame, the pitch, and the usable range. A consumer (the doorway detector, the
/// occupancy grid's ray clearing) needs it to follow the ray of an invalid pixel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraModel {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length along rows, pixels.
    pub fx: f32,
    /// Focal length along columns, pixels.
    pub fy: f32,
    /// Principal point along rows, pixels (pixel `u` has its centre at `u + 0.5`).
    pub cx: f32,
    /// Principal point along columns, pixels (pixel `v` has its centre at `v + 0.5`).
    pub cy: f32,
    /// Optical centre in the chair frame, metres.
    pub origin: Vec3,
    /// Elevation of the optical axis, radians (negative looks down).
    pub pitch: f32,
    /// Nearest usable optical depth, metres.
    pub min_range: f32,
    /// Farthest usable optical depth, metres.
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
