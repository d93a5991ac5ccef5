//! Records: the per-tick run log (`run --log`), a CSV that pandas reads as it is.
//!
//! Columns: `t` (s, end of the tick), pose `x`, `y` (m), `theta` (rad); the user's command
//! `user_v`, `user_omega`, `user_assist`, `user_connected`; the blended drive command
//! `cmd_v`, `cmd_omega`; the motors after acceleration limits `motor_v`, `motor_omega`;
//! the executed speeds `exec_v`, `exec_omega`; the six IR ranges `ir_*` (m; empty when out
//! of range or lost); the features `d_l`, `d_f`, `d_r` (m); assistance: `assist_state`
//! (off, no-doorway, active, reached), the goal assistance drives to `goal_x`, `goal_y`,
//! `goal_theta` (world frame, m and rad; empty while there is none), the planner's
//! `planner_v`, `planner_omega`, `planner_status`, the blender's `beta`, GMR's `sigma_l`, `sigma_r`, the `sigma_t` used in
//! Eq. 2 and `delta_omega`; who drove (`driver`: user, planner, blend) and what the
//! collision monitor did (`monitor`: pass, slow, stop) at the latest control tick;
//! `clearance` (m, exact footprint-to-scene distance) and the running `collisions` count.

use std::path::Path;

use serde::Serialize;

/// One tick of the run log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LogRow {
    pub t: f32,
    pub x: f32,
    pub y: f32,
    pub theta: f32,
    pub user_v: f32,
    pub user_omega: f32,
    pub user_assist: bool,
    pub user_connected: bool,
    pub cmd_v: f32,
    pub cmd_omega: f32,
    pub motor_v: f32,
    pub motor_omega: f32,
    pub exec_v: f32,
    pub exec_omega: f32,
    pub ir_l_front: Option<f32>,
    pub ir_l_mid: Option<f32>,
    pub ir_l_rear: Option<f32>,
    pub ir_r_front: Option<f32>,
    pub ir_r_mid: Option<f32>,
    pub ir_r_rear: Option<f32>,
    pub d_l: f32,
    pub d_f: f32,
    pub d_r: f32,
    pub assist_state: crate::assist::AssistState,
    pub goal_x: Option<f32>,
    pub goal_y: Option<f32>,
    pub goal_theta: Option<f32>,
    pub planner_v: Option<f32>,
    pub planner_omega: Option<f32>,
    pub planner_status: Option<crate::planner::PlannerStatus>,
    pub beta: f32,
    pub sigma_l: f32,
    pub sigma_r: f32,
    pub sigma_t: f32,
    pub delta_omega: f32,
    pub driver: crate::assist::Driver,
    pub monitor: &'static str,
    pub clearance: f32,
    pub collisions: u32,
}

/// The in-memory log of a run.
#[derive(Debug, Default, Clone)]
pub struct RunLog {
    pub rows: Vec<LogRow>,
}

impl RunLog {
    /// Writes the log as CSV (atomically: a temp file, then a rename).
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        let mut w = csv::Writer::from_writer(Vec::new());
        for r in &self.rows {
            w.serialize(r).map_err(std::io::Error::other)?;
        }
        let bytes = w
            .into_inner()
            .map_err(|e| std::io::Error::other(e.to_string()))?;
        crate::error::write_atomically(path, &bytes)
    }
}
