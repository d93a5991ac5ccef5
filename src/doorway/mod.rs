//! Doorway detection from the depth point cloud (Derry & Argall) and the assistance goal.
//!
//! - [`detector`]: [`detect`] finds open doorways in an organised cloud (chair frame) from
//!   the cloud alone: ground, walls, gaps of door width, door volume; [`DoorwayAccumulator`]
//!   the same with each wall's evidence summed over the last few frames.
//! - [`goal`]: the assistance goal 1 m past the doorway (paper Sec. III), and
//!   [`DoorwayTracker`], which holds the doorway in the world frame while assistance runs.
//! - [`map`]: a doorway read from the occupancy map, the fallback after a look-around that
//!   found none in the camera's frames.
//! - [`generator`]: seeded random doorway scenes (and scenes without one) for tests and evaluation.
//!
//! ```
//! use blendchair::doorway::{detect, goal_pose, DetectorParams};
//! use blendchair::scene::Scene;
//! use blendchair::sensors::depth::{capture, DepthCameraParams};
//! use rand::SeedableRng;
//!
//! let scene = Scene::load("scenes/open_doorway.ron").unwrap();
//! let cloud = capture(&scene, scene.start, &DepthCameraParams::default(), &mut rand_chacha::ChaCha8Rng::seed_from_u64(1));
//! let found = detect(&cloud, &DetectorParams::default());
//! let door = found.best().expect("the open doorway is 2.7 m ahead").to_world(scene.start);
//! let truth = scene.truth.unwrap();
//! assert!(door.center.distance(truth.center) < 0.05);
//! let goal = goal_pose(&door);
//! assert!((goal.y - 4.0).abs() < 0.1); // 1 m past the door wall at y = 3.
//! ```

pub mod detector;
pub mod generator;
pub mod goal;
pub mod map;

pub use detector::{
    DetectionResult, DetectorParams, Doorway, DoorwayAccumulator, GapReport, GroundPlane,
    NoDoorway, WallLine, detect, roi_columns,
};
pub use goal::{DoorwayTracker, GoalParams, TrackStatus, TrackerParams, goal_pose, goal_pose_at};
