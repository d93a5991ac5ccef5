//! The recording plugin: the per-tick run log (when [`SimConfig::log`] is on) and
//! demonstrations (while a front end has started one).
//!
//! Phase `Record`: [`record_log`] every tick, [`record_demonstration`] at the control rate.

use bevy_ecs::prelude::*;

use super::assist::{AssistStatus, BlendTelemetry, PlannerState};
use super::components::*;
use super::plugin::{SimBuilder, SimPlugin};
use super::{Sim, SimClock, SimError, SimSystems, every};
use crate::input::UserCommand;
use crate::learning::demo::{DemoRow, DemoWriter};
use crate::record::{LogRow, RunLog};

/// The run log as a world resource.
#[derive(Resource, Debug, Default)]
pub struct RunLogRes(pub RunLog);

/// A demonstration being recorded, if any.
#[derive(Resource, Default)]
pub struct DemoRecorder {
    pub writer: Option<DemoWriter>,
    /// The first write error, if writing failed (recording then stops).
    pub error: Option<String>,
    /// Time the recording started, s.
    pub started_at: f32,
}

/// Adds the run log (if on) and the demonstration recorder.
pub struct RecordingPlugin;

impl SimPlugin for RecordingPlugin {
    fn build(self, sim: &mut SimBuilder) -> Result<(), SimError> {
        let (log, control_hz) = (sim.config().log, sim.config().rates.control_hz);
        sim.insert_resource(RunLogRes::default())
            .insert_resource(DemoRecorder::default())
            .add_systems(
                SimSystems::Record,
                record_demonstration.run_if(every(control_hz)),
            );
        if log {
            sim.add_systems(SimSystems::Record, record_log);
        }
        Ok(())
    }
}

/// Record: one log row per tick.
#[allow(clippy::too_many_arguments)]
pub fn record_log(
    mut log: ResMut<RunLogRes>,
    clock: Res<SimClock>,
    cmd: Res<UserCommand>,
    odo: Res<Odometry>,
    collisions: Res<Collisions>,
    status: Res<AssistStatus>,
    planner: Res<PlannerState>,
    telemetry: Res<BlendTelemetry>,
    features: Res<SensedFeatures>,
    chair: Single<
        (
            &ChairPose,
            &ChairVelocity,
            &DriveCommand,
            &Actuator,
            &IrReadings,
        ),
        With<Chair>,
    >,
) {
    let (pose, vel, drive, act, ir) = *chair;
    let irv = |i: usize| ir.0.get(i).and_then(|r| r.range());
    let plan = planner.plan;
    let f = features.0;
    let goal = status.0.goal();
    log.0.rows.push(LogRow {
        t: clock.time() + clock.dt,
        x: pose.0.x,
        y: pose.0.y,
        theta: pose.0.theta,
        user_v: cmd.v,
        user_omega: cmd.omega,
        user_assist: cmd.assist,
        user_connected: cmd.connected,
        cmd_v: drive.0.v,
        cmd_omega: drive.0.omega,
        motor_v: act.0.v,
        motor_omega: act.0.omega,
        exec_v: vel.0.v,
        exec_omega: vel.0.omega,
        ir_l_front: irv(0),
        ir_l_mid: irv(1),
        ir_l_rear: irv(2),
        ir_r_front: irv(3),
        ir_r_mid: irv(4),
        ir_r_rear: irv(5),
        d_l: f.d_l,
        d_f: f.d_f,
        d_r: f.d_r,
        assist_state: status.0.state(),
        goal_x: goal.map(|g| g.x),
        goal_y: goal.map(|g| g.y),
        goal_theta: goal.map(|g| g.theta),
        planner_v: plan.map(|p| p.v),
        planner_omega: plan.map(|p| p.omega),
        planner_status: plan.map(|p| p.status),
        beta: telemetry.blend.beta,
        sigma_l: telemetry.sigma.0,
        sigma_r: telemetry.sigma.1,
        sigma_t: telemetry.blend.sigma_t,
        delta_omega: telemetry.blend.delta_omega,
        driver: telemetry.driver,
        monitor: telemetry.monitor.name(),
        clearance: odo.clearance,
        collisions: collisions.events.len() as u32,
    });
}

/// Record (control rate): one demonstration row, when a recording is on. A write error
/// stops the recording and is kept for the front end to report.
pub fn record_demonstration(
    mut rec: ResMut<DemoRecorder>,
    clock: Res<SimClock>,
    cmd: Res<UserCommand>,
    features: Res<SensedFeatures>,
    chair: Single<(&ChairPose, &ChairVelocity), With<Chair>>,
) {
    let started = rec.started_at;
    let Some(writer) = rec.writer.as_mut() else {
        return;
    };
    let (pose, vel) = *chair;
    let f = features.0;
    let row = DemoRow::from_state(
        (clock.time() - started) as f64,
        pose.0,
        [cmd.v, cmd.omega],
        [vel.0.v, vel.0.omega],
        [f.d_l, f.d_f, f.d_r],
    );
    if let Err(e) = writer.push(&row) {
        rec.error = Some(e.to_string());
        rec.writer = None;
    }
}

impl Sim {
    /// Starts recording a demonstration into `writer` from now on.
    pub fn start_recording(&mut self, writer: DemoWriter) {
        let t = self.time();
        let mut r = self.world.resource_mut::<DemoRecorder>();
        r.writer = Some(writer);
        r.error = None;
        r.started_at = t;
    }

    /// Stops recording and hands the writer back (to `finish` or discard), with the first
    /// write error if writing failed.
    pub fn stop_recording(&mut self) -> (Option<DemoWriter>, Option<String>) {
        let mut r = self.world.resource_mut::<DemoRecorder>();
        (r.writer.take(), r.error.take())
    }

    /// Whether a demonstration is being recorded, and its rows so far.
    pub fn recording(&self) -> Option<usize> {
        let r = self.world.resource::<DemoRecorder>();
        r.writer.as_ref().map(|w| w.rows())
    }

    /// The per-tick log (empty unless `SimConfig::log`).
    pub fn run_log(&self) -> &RunLog {
        &self.world.resource::<RunLogRes>().0
    }
}
