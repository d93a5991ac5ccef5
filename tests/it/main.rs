//! The one integration-test binary (one link, one binary: see DESIGN.md). One module per concern.

mod assist;
mod barn;
mod blend;
mod boundaries;
mod cli;
mod clinician;
mod config;
mod depth;
mod detect_generated;
mod determinism;
mod doorway;
mod episodes;
mod eval;
mod fig4;
mod figures;
mod fuzz;
mod generate;
mod learning;
mod monitor;
mod outputs;
mod perception;
mod planner;
mod render;
#[cfg(feature = "ros2")]
mod ros2;
mod scene_limits;
mod scenes;
mod shard;
mod shipped;
mod teach;
mod variance;
mod world;

/// Every scene shipped in `scenes/`: the paper's four doorways and the two non-doorways.
pub const SHIPPED_SCENES: [&str; 6] = [
    "open_doorway",
    "wall_left",
    "wall_right",
    "hallway",
    "closed_door",
    "narrow_gap",
];
