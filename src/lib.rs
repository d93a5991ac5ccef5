//! blendchair: a simulator and shared controller for an assistive powered wheelchair that
//! blends its user's commands with an autonomous planner by learned task variance
//! (Goil, Derry & Argall). See README.md for the architecture.
//!
//! Cargo features (README, "The two commands"): `render` (wgpu: offscreen frames, the window's
//! drawing) and `live` (winit: the live window) are on by default; `gamepad` (gilrs) is off.
//! With `--no-default-features` the library is the simulation, the algorithms and the
//! headless front ends only; the module boundaries are checked by `tests/it/boundaries.rs`.

pub mod assist;
pub mod blend;
pub mod chair;
pub mod config;
pub mod doorway;
pub mod error;
pub mod eval;
pub mod geom;
pub mod input;
pub mod learning;
pub mod live;
pub mod perception;
pub mod planner;
pub mod pointcloud;
pub mod record;
pub mod render;
pub mod ros2;
pub mod scene;
pub mod sensors;
pub mod sim;
pub mod teach;

pub use error::InputError;
