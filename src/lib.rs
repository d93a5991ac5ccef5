//! blendchair: a simulator and shared controller for an assistive powered wheelchair that
//! blends its user's commands with an autonomous planner by learned task variance
//! (Goil, Derry & Argall). See README.md for the architecture.

pub mod assist;
pub mod blend;
pub mod chair;
pub mod doorway;
pub mod error;
pub mod eval;
pub mod geom;
pub mod input;
pub mod learning;
pub mod perception;
pub mod planner;
pub mod pointcloud;
pub mod record;
pub mod render;
pub mod scene;
pub mod sensors;
pub mod sim;
pub mod teach;

pub use error::InputError;
