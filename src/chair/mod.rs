//! The wheelchair: dimensions, drive limits and acceleration-limited differential drive.

pub mod drive;
pub mod params;

pub use drive::{Twist, clamp_to_limits, step_toward};
pub use params::ChairParams;
