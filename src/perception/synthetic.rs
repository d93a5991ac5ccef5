//! Noise-free, ground-truth sensor input for perception and planner tests and benchmarks:
//! a Kinect-like depth point set (voxel-decimated, in the world frame) and the six side IR
//! rays, ray-cast against a scene's 2.5-D solids and the floor.
//!
//! This is a test fixture, not the sensor model: the simulation's depth camera (with
//! Kinect noise, quantisation and invalid pixels) lives in [`crate::sensors`]. It gives the
//! occupancy grid the same *kind* of input — points on walls, obstacles, lintels and the
//! floor within the camera's frustum and range — so that tests can check the grid
//! against scene geometry and benchmarks can time realistic point counts.

use std::collections::HashSet;

use glam::{IVec3, Vec2, Vec3};

use super::occupancy::IrRay;
use crate::chair::ChairParams;
use crate::geom::Pose2;
use crate::scene::Scene;

/// A simple pinhole depth camera on the chair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SyntheticCamera {
    /// Mount position in the chair frame: x forward, y left, z height (metres).
    pub mount: Vec3,
    /// Downward pitch of the optical axis, radians (positive looks down).
    pub pitch: f32,
    /// Horizontal field of view, radians (Kinect v1: 57°).
    pub hfov: f32,
    /// Vertical field of view, radians (Kinect v1: 43°).
    pub vfov: f32,
    /// Pixel columns cast (a sub-sampled 640).
    pub cols: u32,
    /// Pixel rows cast (a sub-sampled 480).
    pub rows: u32,
    /// Minimum depth along the optical axis, metres (Kinect v1: 0.8 m).
    pub min_range: f32,
    /// Maximum depth along the optical axis, metres (Kinect v1: 4.0 m).
    pub max_range: f32,
    /// Voxel side of the decimation filter, metres (one point kept per voxel).
    pub voxel: f32,
}

impl Default for SyntheticCamera {
    fn default() -> Self {
        Self {
            mount: Vec3::new(0.45, 0.0, 1.1),
            pitch: 15f32.to_radians(),
            hfov: 57f32.to_radians(),
            vfov: 43f32.to_radians(),
            cols: 320,
            rows: 240,
            min_range: 0.8,
            max_range: 4.0,
            voxel: 0.05,
        }
    }
}

impl SyntheticCamera {
    /// The camera's position on the floor plan (world) for a chair pose.
    pub fn origin(&self, pose: Pose2) -> Vec2 {
        pose.transform_point(self.mount.truncate())
    }

    /// The voxel-decimated world-frame points the camera sees from a chair pose.
    pub fn points(&self, scene: &Scene, pose: Pose2) -> Vec<Vec3> {
        let o2 = self.origin(pose);
        let o = o2.extend(self.mount.z);
        let fwd = pose.forward();
        let left = pose.left();
        let (sp, cp) = self.pitch.sin_cos();
        // Optical axis and image axes in the world.
        let axis = (fwd * cp).extend(-sp);
        let up = (fwd * sp).extend(cp);
        let right = (-left).extend(0.0);
        let (tx, ty) = ((self.hfov * 0.5).tan(), (self.vfov * 0.5).tan());
        let mut seen = HashSet::new();
        let mut out = Vec::new();
        for r in 0..self.rows {
            let v = ty * (1.0 - 2.0 * (r as f32 + 0.5) / self.rows as f32);
            for c in 0..self.cols {
                let u = tx * (2.0 * (c as f32 + 0.5) / self.cols as f32 - 1.0);
                let ray = (axis + right * u + up * v).normalize();
                let Some(t) = cast_3d(scene, o, ray) else {
                    continue;
                };
                let depth = t * ray.dot(axis);
                if depth < self.min_range || depth > self.max_range {
                    continue;
                }
                let p = o + ray * t;
                let key = (p / self.voxel).floor();
                if seen.insert(IVec3::new(key.x as i32, key.y as i32, key.z as i32)) {
                    out.push(p);
                }
            }
        }
        out
    }
}

/// The first hit of a 3-D ray (unit `dir`) from `o` with the scene's solids or the floor
/// (z = 0): the distance along the ray.
pub fn cast_3d(scene: &Scene, o: Vec3, dir: Vec3) -> Option<f32> {
    let mut best = f32::INFINITY;
    if dir.z < -1e-6 {
        best = -o.z / dir.z;
    }
    let dh = dir.truncate();
    let s = dh.length();
    if s > 1e-6 {
        let u = dh / s;
        for solid in &scene.solids {
            let Some((a, b)) = solid.ray_interval(o.truncate(), u) else {
                continue;
            };
            // Horizontal distance h ↔ ray length h / s; height z(h) = o.z + dir.z · h / s.
            let (mut lo, mut hi) = (a, b);
            if dir.z.abs() < 1e-9 {
                if !solid.spans_height(o.z) {
                    continue;
                }
            } else {
                let h1 = (solid.z_min - o.z) * s / dir.z;
                let h2 = (solid.z_max - o.z) * s / dir.z;
                lo = lo.max(h1.min(h2));
                hi = hi.min(h1.max(h2));
            }
            if lo <= hi && lo >= 0.0 {
                best = best.min(lo / s);
            }
        }
    }
    best.is_finite().then_some(best)
}

/// The chair's six outward-facing side IR sensors (three per side, Sec. IV): mount points
/// in the chair frame, direction (±y), mount height and max range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SyntheticIr {
    /// Positions along the chair's length of the three sensors on each side, metres.
    pub along: [f32; 3],
    /// Mount height, metres.
    pub height: f32,
    /// Maximum range, metres.
    pub max_range: f32,
}

impl Default for SyntheticIr {
    fn default() -> Self {
        Self {
            along: [-0.35, 0.0, 0.35],
            height: 0.3,
            max_range: 1.5,
        }
    }
}

impl SyntheticIr {
    /// The six readings from a chair pose, as rays.
    pub fn rays(&self, scene: &Scene, pose: Pose2, chair: &ChairParams) -> Vec<IrRay> {
        let h = chair.half_extents();
        let mut out = Vec::with_capacity(6);
        for side in [1.0f32, -1.0] {
            for &x in &self.along {
                let origin = pose.transform_point(Vec2::new(x, side * h.y));
                let direction = pose.transform_vector(Vec2::new(0.0, side));
                let t = scene
                    .solids
                    .iter()
                    .filter(|s| s.spans_height(self.height))
                    .filter_map(|s| s.ray_interval(origin, direction).map(|(a, _)| a))
                    .fold(f32::INFINITY, f32::min);
                out.push(IrRay {
                    origin,
                    direction,
                    range: (t <= self.max_range).then_some(t),
                    max_range: self.max_range,
                });
            }
        }
        out
    }
}
