//! The input plugin: the plugged-in source writes this control tick's [`UserCommand`].
//!
//! Phase: `Input` ([`read_user_input`], control rate).

use bevy_ecs::prelude::*;

use super::components::*;
use super::plugin::{SimBuilder, SimPlugin};
use super::{SimClock, SimError, SimSystems, every};
use crate::input::{UserCommand, UserInput, UserModel, UserObservation};

/// Plugs a user model (scripted, seeded, replayed or live) into the world.
pub struct InputPlugin {
    pub user: Box<dyn UserModel>,
}

impl SimPlugin for InputPlugin {
    fn build(self, sim: &mut SimBuilder) -> Result<(), SimError> {
        let control_hz = sim.config().rates.control_hz;
        sim.insert_resource(UserCommand::default())
            .insert_resource(UserInput(self.user))
            .add_systems(SimSystems::Input, read_user_input.run_if(every(control_hz)));
        Ok(())
    }
}

/// Input: asks the plugged-in source for this control tick's command. An unusable command
/// (device gone, NaN) becomes a disconnected, zero command: the chair stops.
pub fn read_user_input(
    mut input: ResMut<UserInput>,
    mut cmd: ResMut<UserCommand>,
    clock: Res<SimClock>,
    scene: Res<SceneRes>,
    chair: Single<(&ChairPose, &ChairVelocity), With<Chair>>,
    assist: Option<Res<super::AssistConfig>>,
) {
    let (pose, vel) = *chair;
    let destination = assist.and_then(|a| match a.doorway_source {
        super::DoorwaySource::Goal(g) => Some(g.position()),
        _ => None,
    });
    let obs = UserObservation {
        t: clock.time(),
        pose: pose.0,
        velocity: (vel.0.v, vel.0.omega),
        scene: &scene.0,
        assisting: false,
        destination,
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
