//! Headless evaluation: the paper's claims as measured numbers.
//!
//! A campaign runs the matrix scenes × blenders × users × start poses in parallel (rayon
//! across episodes; each episode is single-threaded and deterministic in its seed), writes
//! one row per episode to `metrics.csv` (each named by an id that re-runs it:
//! [`identity`]), and a `report.md` that states each of the paper's
//! claims (C1–C5) as a number with its spread, plus the sweeps that make the comparison
//! fair (the distance blender's gain, the variance blender's σ multiplier) and a learning
//! curve over the number of demonstrations.

pub mod campaign;
pub mod detection;
pub mod diff;
pub mod episode;
pub mod fig4;
pub mod figure;
pub mod identity;
pub mod manifest;
pub mod plot;
pub mod report;
pub mod shard;
pub mod stats;
pub mod summary;

pub use campaign::{Campaign, CampaignResult};
pub use episode::{
    EpisodeMetrics, EpisodeParams, EpisodeSpec, run_episode, run_episode_logged,
    run_episode_observed, start_pose_for, start_poses, start_poses_for,
};
pub use summary::{RunLabels, RunSummary};
