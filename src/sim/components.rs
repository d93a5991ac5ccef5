//! The chair's components and the world's shared resources: what every plugin reads.

use std::sync::Arc;

use bevy_ecs::prelude::*;
use rand_chacha::ChaCha8Rng;

use crate::chair::Twist;
use crate::geom::Pose2;
use crate::perception::features::Features;
use crate::scene::Scene;
use crate::sensors::ir::IrReading;

/// Marks the wheelchair entity.
#[derive(Component, Debug, Default)]
pub struct Chair;

/// The chair's pose, read back from physics each tick.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct ChairPose(pub Pose2);

/// The chair's executed speeds (from its motion over the last tick).
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct ChairVelocity(pub Twist);

/// The target (v, ω) the Blend phase hands to actuation.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct DriveCommand(pub Twist);

/// What the motors are doing (the target after acceleration limits).
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct Actuator(pub Twist);

/// The latest reading of each IR sensor, in mount order.
#[derive(Component, Debug, Clone, Default)]
pub struct IrReadings(pub Vec<IrReading>);

/// The scene, shared read-only.
#[derive(Resource, Clone)]
pub struct SceneRes(pub Arc<Scene>);

/// Where the rolling map should reach: the goal assistance drives to, while there is one
/// (written by the assistance plugin at the control rate, read by the perception plugin,
/// [`crate::perception::OccupancyParams::lookahead_m`]). `None` centres the map on the
/// chair.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq)]
pub struct MapFocus(pub Option<glam::Vec2>);

/// The sensor features d_l, d_f, d_r at the latest control tick (written by the perception
/// plugin; the feature cap when perception is off).
#[derive(Resource, Debug, Clone, Copy)]
pub struct SensedFeatures(pub Features);

/// Collisions: every start of contact between the chair and the scene.
#[derive(Debug, Clone, Default, Resource)]
pub struct Collisions {
    pub events: Vec<CollisionEvent>,
    /// Solids in contact at the last tick (to detect new contacts).
    pub touching: Vec<usize>,
}

/// One collision: when, where (the contact point) and with what.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CollisionEvent {
    pub t: f32,
    pub x: f32,
    pub y: f32,
    /// Index into `Scene::solids`.
    pub solid: usize,
}

/// Running motion statistics.
#[derive(Debug, Clone, Copy, Resource)]
pub struct Odometry {
    /// Path length driven, m.
    pub distance: f32,
    /// Smallest clearance seen between the footprint and the scene, m.
    pub min_clearance: f32,
    /// Clearance at the last tick, m.
    pub clearance: f32,
}

/// The IR sensors' noise stream (derived from the run's seed).
#[derive(Resource)]
pub struct IrRng(pub ChaCha8Rng);

/// The depth camera's noise stream (derived from the run's seed), shared by the costmap's
/// and the detector's frames in that order within a tick.
#[derive(Resource)]
pub struct DepthRng(pub ChaCha8Rng);

/// Faults injected for tests and robustness studies.
#[derive(Debug, Clone, Default, Resource)]
pub struct SensorFaults {
    /// IR readings are lost (Invalid) during these [start, end) windows, s.
    pub ir_dropout: Vec<(f32, f32)>,
    /// The depth camera returns no valid pixel during these windows, s.
    pub depth_dropout: Vec<(f32, f32)>,
}

impl SensorFaults {
    /// Whether `t` lies in one of the [start, end) windows.
    pub fn in_window(windows: &[(f32, f32)], t: f32) -> bool {
        windows.iter().any(|&(a, b)| t >= a && t < b)
    }
}
