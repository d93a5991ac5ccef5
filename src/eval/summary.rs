//! One run's summary, read from a [`Sim`] in one place: what `run --json` prints and what
//! an evaluation episode's metrics start from.
//!
//! Every read of the assistance state for a summary goes through [`read_assistance`], so
//! a change in how `Sim` keeps that state is adapted here once.

use crate::geom::{Pose2, wrap_angle};
use crate::sim::{AssistState, CollisionEvent, Sim};

/// What assistance did in a run.
#[derive(Debug, Clone, PartialEq)]
pub struct AssistSummary {
    /// Its state at the end.
    pub state: AssistState,
    /// The doorway goal (world frame), if it had one at the end.
    pub goal: Option<Pose2>,
    /// When the goal was reached, s.
    pub reached_at: Option<f32>,
    /// The planner's latest status (serialized by name: `Driving`, `GoalReached`, …).
    pub planner_status: Option<crate::planner::PlannerStatus>,
    /// Why there is no doorway, when assistance has no goal and says why; or why it is
    /// stuck.
    pub doorway_reason: Option<String>,
}

/// The assistance part of a run's summary: the one function that reads `Sim`'s
/// assistance state for it.
pub fn read_assistance(sim: &Sim) -> AssistSummary {
    let a = sim.assistance();
    AssistSummary {
        state: a.state,
        goal: a.goal,
        reached_at: a.reached_at,
        planner_status: a.plan.map(|p| p.status),
        doorway_reason: a
            .reason
            .filter(|_| a.goal.is_none() || a.state == AssistState::Stuck)
            .map(|r| r.to_string()),
    }
}

/// Whether a run's assistance has reached its goal (an episode ends the tick it does).
pub fn goal_reached(sim: &Sim) -> bool {
    read_assistance(sim).state == AssistState::Reached
}

/// A run's outcome: time, collisions, clearance, distance, where it ended, what
/// assistance did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// The scene's name.
    pub scene: String,
    /// The run's seed.
    pub seed: u64,
    /// Simulated time, s.
    pub sim_seconds: f32,
    /// Ticks run.
    pub ticks: u64,
    /// Every start of contact with the scene.
    pub collisions: Vec<CollisionEvent>,
    /// The smallest clearance on the way, m.
    pub min_clearance_m: f32,
    /// Distance driven, m.
    pub distance_m: f32,
    /// The chair's pose at the end.
    pub final_pose: Pose2,
    /// What assistance did.
    pub assistance: AssistSummary,
}

/// What a front end adds to a run's summary when it prints it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunLabels<'a> {
    /// The user as it was given (e.g. `idle`, `hard-left@exit`).
    pub user: &'a str,
    /// The blender as it was given.
    pub blend: &'a str,
    /// Wall-clock time the run took, s.
    pub wall_seconds: f64,
}

impl RunSummary {
    /// The summary of `sim` as it stands.
    pub fn from_sim(sim: &Sim) -> Self {
        let odo = sim.odometry();
        Self {
            scene: sim.scene().name().to_string(),
            seed: sim.config().seed,
            sim_seconds: sim.time(),
            ticks: sim.ticks(),
            collisions: sim.collisions().to_vec(),
            min_clearance_m: odo.min_clearance,
            distance_m: odo.distance,
            final_pose: sim.pose(),
            assistance: read_assistance(sim),
        }
    }

    /// Whether assistance reached its goal.
    pub fn reached_goal(&self) -> bool {
        self.assistance.reached_at.is_some()
    }

    /// The time to the goal, or the time the run ran, s.
    pub fn time_s(&self) -> f32 {
        self.assistance.reached_at.unwrap_or(self.sim_seconds)
    }

    /// How far the chair ended from the goal, m.
    pub fn goal_error_m(&self) -> Option<f32> {
        self.assistance
            .goal
            .map(|g| g.position().distance(self.final_pose.position()))
    }

    /// How far the chair's heading ended from the goal's, degrees.
    pub fn goal_heading_error_deg(&self) -> Option<f32> {
        self.assistance.goal.map(|g| {
            wrap_angle(self.final_pose.theta - g.theta)
                .to_degrees()
                .abs()
        })
    }

    /// The JSON object `run --json` prints.
    pub fn to_json(&self, labels: &RunLabels) -> serde_json::Value {
        let pose = self.final_pose;
        let wall = labels.wall_seconds;
        let a = &self.assistance;
        let mut summary = serde_json::json!({
            "scene": self.scene,
            "user": labels.user,
            "seed": self.seed,
            "sim_seconds": self.sim_seconds,
            "wall_seconds": wall,
            "real_time_factor": self.sim_seconds as f64 / wall.max(1e-9),
            "ticks": self.ticks,
            "collisions": self.collisions.len(),
            "collision_events": self.collisions,
            "min_clearance_m": self.min_clearance_m,
            "distance_m": self.distance_m,
            "final_pose": { "x": pose.x, "y": pose.y, "theta_deg": pose.theta.to_degrees() },
            "blend": labels.blend,
            "assist_state": a.state,
            "reached_goal": self.reached_goal(),
            "goal_error_m": self.goal_error_m(),
            "goal_heading_error_deg": self.goal_heading_error_deg(),
            "time_to_goal_s": a.reached_at,
            "planner_status": a.planner_status,
        });
        if let Some(reason) = &a.doorway_reason {
            summary["doorway_reason"] = serde_json::Value::from(reason.clone());
        }
        summary
    }
}
