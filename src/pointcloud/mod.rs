//! Point clouds, shared by the depth camera that produces them ([`crate::sensors::depth`])
//! and the consumers that read them (the doorway detector, the costmap feed).
//!
//! - [`cloud`]: the organised [`PointCloud`] (one point and one [`PixelStatus`] per pixel,
//!   chair frame) and the [`CameraModel`] it carries ([`camera`]).
//! - [`voxel`]: [`voxel_downsample`], the voxel-grid filter (like PCL's `VoxelGrid`).
//! - [`ply`]: [`write_ply`], ASCII PLY export of the valid points.
//!
//! This module knows nothing of scenes or sensors: it is plain data and functions on it.

pub mod camera;
pub mod cloud;
pub mod ply;
pub mod voxel;

pub use camera::CameraModel;
pub use cloud::{NAN_POINT, PixelStatus, PointCloud};
pub use ply::write_ply;
pub use voxel::voxel_downsample;
