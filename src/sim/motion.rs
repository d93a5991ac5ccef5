//! The physics plugin: actuation (acceleration-limited drive) and the rapier step, with
//! collisions and exact clearance read back.
//!
//! Phases: `Actuate` ([`actuate`]) and `Physics` ([`step_physics`] → [`detect_collisions`]
//! → [`measure_clearance`]), every tick.

use bevy_ecs::prelude::*;

use super::components::*;
use super::plugin::{SimBuilder, SimPlugin};
use super::{Physics, SimClock, SimConfig, SimError, SimSystems};
use crate::chair::{Twist, step_toward};
use crate::geom::Pose2;

/// Builds the rapier world, checks that the chair starts clear of the scene and adds the
/// actuation and physics systems.
pub struct PhysicsPlugin {
    /// The chair's start pose.
    pub start: Pose2,
}

impl SimPlugin for PhysicsPlugin {
    fn build(self, sim: &mut SimBuilder) -> Result<(), SimError> {
        let (config_chair, horizon) = (sim.config().chair, sim.config().clearance_horizon);
        let scene = sim.world_mut().resource::<SceneRes>().0.clone();
        let dt = sim.world_mut().resource::<SimClock>().dt;
        let physics = Physics::new(&scene, &config_chair, self.start, dt)?;
        let c0 = physics.clearance(self.start, horizon);
        if c0 <= 0.0 {
            return Err(SimError::Start(format!(
                "the chair at ({:.2}, {:.2}, {:.0}°) touches a solid",
                self.start.x,
                self.start.y,
                self.start.theta.to_degrees()
            )));
        }
        sim.insert_resource(physics)
            .insert_resource(Collisions::default())
            .insert_resource(Odometry {
                distance: 0.0,
                min_clearance: c0,
                clearance: c0,
            })
            .add_systems(SimSystems::Actuate, actuate)
            .add_systems(
                SimSystems::Physics,
                (step_physics, detect_collisions, measure_clearance).chain(),
            );
        Ok(())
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
