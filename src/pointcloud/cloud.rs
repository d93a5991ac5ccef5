//! The organised point cloud: one point and one [`PixelStatus`] per pixel of a depth image,
//! in the chair frame, with the [`CameraModel`] that took it.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::CameraModel;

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
    /// Whether the pixel holds a point within the usable range.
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
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// One point per pixel; NaN where the pixel is invalid.
    pub points: Vec<Vec3>,
    /// One status per pixel.
    pub status: Vec<PixelStatus>,
    /// The camera that took it.
    pub camera: CameraModel,
}

/// The point an invalid pixel holds.
pub const NAN_POINT: Vec3 = Vec3::splat(f32::NAN);

impl PointCloud {
    /// An all-invalid cloud of the given camera.
    pub fn dropout(camera: &CameraModel) -> Self {
        let n = camera.width as usize * camera.height as usize;
        Self {
            width: camera.width,
            height: camera.height,
            points: vec![NAN_POINT; n],
            status: vec![PixelStatus::Dropout; n],
            camera: *camera,
        }
    }

    /// Makes this cloud [`Self::dropout`]`(camera)`, reusing its buffers.
    pub fn reset_to_dropout(&mut self, camera: &CameraModel) {
        let n = camera.width as usize * camera.height as usize;
        self.width = camera.width;
        self.height = camera.height;
        self.camera = *camera;
        self.points.clear();
        self.points.resize(n, NAN_POINT);
        self.status.clear();
        self.status.resize(n, PixelStatus::Dropout);
    }

    /// Number of pixels.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the cloud has no pixels.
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
