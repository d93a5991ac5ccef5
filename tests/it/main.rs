//! The one integration-test binary (one link, one binary: see DESIGN.md). One module per concern.

mod assist;
mod blend;
mod boundaries;
mod cli;
mod depth;
mod determinism;
mod doorway;
mod eval;
mod learning;
mod perception;
mod planner;
mod render;
mod scene_limits;
mod scenes;
mod shipped;
mod teach;
mod world;
