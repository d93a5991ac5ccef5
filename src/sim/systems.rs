//! The systems of the world phases: thin adapters over the plain functions of each concern.

use bevy_ecs::prelude::*;

use super::*;
use crate::chair::step_toward;
use crate::input::UserObservation;
use crate::record::LogRow;
use crate::sensors::ir;

/// Input: asks the plugged-in source for this control tick's command. An unusable command
/// (device gone, NaN) becomes a disconnected, zero command: the chair stops.
pub fn read_user_input(
    mut input: ResMut<UserInput>,
    mut cmd: ResMut<UserCommand>,
    clock: Res<SimClock>,
    scene: Res<SceneRes>,
    chair: Single<(&ChairPose, &ChairVelocity), With<Chair>>,
) {
    let (pose, vel) = *chair;
    let obs = UserObservation {
        t: clock.time(),
        pose: pose.0,
        velocity: (vel.0.v, vel.0.omega),
        scene: &scene.0,
        assisting: false,
    };
    let c = input.0.command(&obs);
    *cmd = if c.is_usable() {
        c
    } else {
        UserCommand {
            v: 0.0,
            omega: 0.0,
            assist: c.assist,
            connected: false,
        }
    };
}

/// Sense: samples the six IR sensors by ray casts against the solids spanning their height.
pub fn sense_ir(
    physics: Res<Physics>,
    config: Res<SimConfig>,
    scene: Res<SceneRes>,
    clock: Res<SimClock>,
    faults: Res<SensorFaults>,
    mut rng: ResMut<SimRng>,
    chair: Single<(&ChairPose, &mut IrReadings), With<Chair>>,
) {
    let (pose, mut readings) = chair.into_inner();
    let p = &config.ir;
    let dropped = SensorFaults::in_window(&faults.ir_dropout, clock.time());
    let keep = |i: usize| scene.0.solids[i].spans_height(p.height);
    for (i, r) in readings.0.iter_mut().enumerate() {
        if dropped {
            *r = IrReading::Invalid;
            continue;
        }
        let (origin, dir) = p.ray(i, pose.0);
        let truth = physics.cast_ray(origin, dir, p.max_range * 1.2, &keep);
        *r = ir::measure(truth, p, &mut rng.ir);
    }
}

/// Actuate: moves the motors toward the drive command within the acceleration limits and
/// hands the result to the physics body.
pub fn actuate(
    config: Res<SimConfig>,
    clock: Res<SimClock>,
    mut physics: ResMut<Physics>,
    chair: Single<(&DriveCommand, &mut Actuator), With<Chair>>,
) {
    let (drive, mut act) = chair.into_inner();
    act.0 = step_toward(act.0, drive.0, &config.chair, clock.dt);
    physics.set_chair_twist(act.0.v, act.0.omega);
}

/// Physics: one rapier step; the chair's pose and executed speeds are read back.
pub fn step_physics(
    mut physics: ResMut<Physics>,
    clock: Res<SimClock>,
    mut odo: ResMut<Odometry>,
    chair: Single<(&mut ChairPose, &mut ChairVelocity), With<Chair>>,
) {
    let (mut pose, mut vel) = chair.into_inner();
    let before = pose.0;
    physics.step();
    let after = physics.chair_pose();
    let d = after.position() - before.position();
    vel.0 = Twist::new(
        d.dot(before.forward()) / clock.dt,
        crate::geom::wrap_angle(after.theta - before.theta) / clock.dt,
    );
    odo.distance += d.length();
    pose.0 = after;
}

/// Physics: a new contact with a solid is a collision event (time, contact point, solid).
pub fn detect_collisions(
    physics: Res<Physics>,
    config: Res<SimConfig>,
    clock: Res<SimClock>,
    mut collisions: ResMut<Collisions>,
    chair: Single<&ChairPose, With<Chair>>,
) {
    let touching = physics.touching(chair.0, config.contact_tolerance);
    let t = clock.time() + clock.dt;
    for &(solid, at) in &touching {
        if !collisions.touching.contains(&solid) {
            collisions.events.push(CollisionEvent {
                t,
                x: at.x,
                y: at.y,
                solid,
            });
        }
    }
    collisions.touching = touching.into_iter().map(|(s, _)| s).collect();
}

/// Physics: exact clearance between the footprint and the scene.
pub fn measure_clearance(
    physics: Res<Physics>,
    config: Res<SimConfig>,
    mut odo: ResMut<Odometry>,
    chair: Single<&ChairPose, With<Chair>>,
) {
    let c = physics.clearance(chair.0, config.clearance_horizon);
    odo.clearance = c;
    odo.min_clearance = odo.min_clearance.min(c);
}

/// Record: one log row per tick when logging is on.
#[allow(clippy::too_many_arguments)]
pub fn record_log(
    mut log: ResMut<RunLog>,
    clock: Res<SimClock>,
    cmd: Res<UserCommand>,
    odo: Res<Odometry>,
    collisions: Res<Collisions>,
    assist: Res<Assistance>,
    perception: Res<Perception>,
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
    if !log.enabled {
        return;
    }
    let (pose, vel, drive, act, ir) = *chair;
    let irv = |i: usize| ir.0.get(i).and_then(|r| r.range());
    log.rows.push(LogRow {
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
        d_l: perception.features.d_l,
        d_f: perception.features.d_f,
        d_r: perception.features.d_r,
        assist_state: assist.state,
        planner_v: assist.plan.map(|p| p.v),
        planner_omega: assist.plan.map(|p| p.omega),
        planner_status: assist.plan.map(|p| format!("{:?}", p.status)),
        beta: assist.blend.beta,
        sigma_l: assist.sigma.0,
        sigma_r: assist.sigma.1,
        sigma_t: assist.blend.sigma_t,
        delta_omega: assist.blend.delta_omega,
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
    perception: Res<Perception>,
    chair: Single<(&ChairPose, &ChairVelocity), With<Chair>>,
) {
    let started = rec.started_at;
    let Some(writer) = rec.writer.as_mut() else {
        return;
    };
    let (pose, vel) = *chair;
    let f = perception.features;
    let row = crate::learning::demo::DemoRow::from_state(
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
