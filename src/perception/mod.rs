//! Perception: the rolling occupancy grid, the inflated costmap and the features
//! d_l, d_f, d_r (Sec. III-A, IV-B).
//!
//! Data flow each perception tick (plain types; the ECS systems only call these):
//!
//! ```text
//! depth points (world, decimated) ─┐
//!                                  ├─▶ OccupancyGrid ──▶ Costmap ──▶ planner
//! IR rays (world) ─────────────────┘        │
//!                                           └──────────▶ features::compute ──▶ d_l, d_f, d_r
//! ```
//!
//! 1. [`OccupancyGrid::recenter`] on the chair, [`OccupancyGrid::decay`] by the time since
//!    the last tick, then [`OccupancyGrid::integrate_depth`] and
//!    [`OccupancyGrid::integrate_ir`] with the new readings.
//! 2. [`Costmap::update`] from the grid (move_base: 5 Hz).
//! 3. [`features::compute`] for the chair's pose.
//!
//! [`synthetic`] holds ground-truth sensor input for tests and benchmarks.

pub mod costmap;
pub mod features;
pub mod grid;
pub mod occupancy;
pub mod synthetic;

pub use costmap::{Costmap, CostmapParams};
pub use features::{FeatureParams, Features};
pub use grid::GridGeometry;
pub use occupancy::{CellState, IrRay, OccupancyGrid, OccupancyParams};
