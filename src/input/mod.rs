//! User input: the one [`UserCommand`] per tick, and the sources that write it.
//!
//! Architecture invariant: every input source (scripted user model, replayed log,
//! keyboard, gamepad) implements [`UserModel`] and nothing else; the simulation reads only
//! the `UserCommand` it produced. A source that loses its device reports
//! `connected: false`, which the simulation treats as "stop" (or planner-only while
//! assistance runs).

pub mod assist_at;
pub mod gamepad;
pub mod keyboard;
pub mod live;
pub mod models;
pub mod pursuit;
pub mod scripted;

use bevy_ecs::prelude::Resource;
use serde::{Deserialize, Serialize};

use crate::geom::Pose2;
use crate::scene::Scene;

pub use assist_at::AssistAt;
pub use models::{HumanParams, HumanStyle, HumanUser, StressTiming};
pub use scripted::{ScriptedUser, USER_NAMES, UserKind, UserSpec};

/// What the user asks for this tick.
#[derive(Debug, Clone, Copy, PartialEq, Default, Resource, Serialize, Deserialize)]
pub struct UserCommand {
    /// Translational speed, m/s (stick forward/back scaled to the chair's limits).
    pub v: f32,
    /// Angular speed, rad/s, counter-clockwise positive (stick left).
    pub omega: f32,
    /// The assistance button (X / Cross on the paper's PS3 pad) is on: start or keep
    /// doorway assistance.
    pub assist: bool,
    /// The input device is present and producing input. `false` → safe stop.
    pub connected: bool,
}

impl UserCommand {
    pub fn drive(v: f32, omega: f32) -> Self {
        Self {
            v,
            omega,
            assist: false,
            connected: true,
        }
    }

    /// A command is usable when the device is connected and its numbers are finite.
    pub fn is_usable(&self) -> bool {
        self.connected && self.v.is_finite() && self.omega.is_finite()
    }
}

/// What an input source may look at when deciding its command (a person sees the room).
pub struct UserObservation<'a> {
    /// Simulation time, s.
    pub t: f32,
    /// The chair's pose.
    pub pose: Pose2,
    /// The chair's executed speeds (v, ω).
    pub velocity: (f32, f32),
    /// The scene (people see where the door is).
    pub scene: &'a Scene,
    /// Whether assistance is active.
    pub assisting: bool,
    /// Where the user is heading when the scene has no doorway: the goal given to the
    /// assistance ([`crate::sim::DoorwaySource::Goal`], e.g. BARN's), which a person
    /// driving there knows. `None` otherwise.
    pub destination: Option<glam::Vec2>,
}

/// An input source.
pub trait UserModel: Send + Sync {
    /// A short name for logs and reports.
    fn name(&self) -> &str;
    /// The command for this control tick.
    fn command(&mut self, obs: &UserObservation) -> UserCommand;
}

/// The input source plugged into a simulation.
#[derive(Resource)]
pub struct UserInput(pub Box<dyn UserModel>);
