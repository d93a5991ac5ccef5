//! The wheelchair: dimensions, drive limits and acceleration-limited differential drive.

pub mod params;

pub use params::ChairParams;
