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
//!
//! The camera's concerns, one private module each, in the order a frame goes through them:
//! - `params`: [`DepthCameraParams`] (Kinect v1 defaults) and their validation;
//! - `camera`: the focal lengths and the [`CameraModel`] a cloud carries;
//! - `raycast`: [`capture`] and [`capture_into`], the exact per-pixel ray caster over
//!   the scene's solids prepared per frame (`solids`);
//! - `noise`: the axial noise ([`AxialNoise`]) and disparity quantisation
//!   ([`DisparityQuantisation`]) applied to every depth.
//!
//! The cloud itself, the voxel filter and PLY export live in [`crate::pointcloud`], which
//! the consumers of a cloud use; they are re-exported here under their old paths.

mod camera;
mod noise;
mod params;
mod raycast;
mod solids;

pub use noise::{AxialNoise, DisparityQuantisation};
pub use params::{DepthCameraParams, MAX_IMAGE_SIDE};
pub use raycast::{COLUMN_BLOCK, block_columns, capture, capture_columns_into, capture_into};

pub use crate::pointcloud::{CameraModel, PixelStatus, PointCloud, voxel_downsample, write_ply};
