//! The simulation: one `bevy_ecs::World`, one fixed-tick schedule, one [`Sim::step`].
//!
//! Each tick runs the phases of [`SimSystems`] once, in order:
//!
//! ```text
//! Input → Sense → Perceive → Detect → Plan → Blend → Actuate → Physics → Record
//! ```
//!
//! The tick is the physics rate ([`Rates::physics_hz`], 100 Hz); slower processes (the
//! 20 Hz controller, the 50 Hz IR sensors, the 30 Hz depth camera…) run on the ticks
//! where their own clock advances ([`every`]). Every front end — headless `run`,
//! `evaluate`, the live window — builds a `Sim` and calls the same `step`.
//!
//! The world is assembled from one plugin per concern ([`SimPlugin`]), each owning its
//! resources and systems in its phase: [`InputPlugin`] (Input), [`SensingPlugin`] (Sense:
//! IR and the depth frames), [`PerceptionPlugin`] (Perceive; left out when perception is
//! off), [`AssistancePlugin`] (Detect, Plan, Blend), [`PhysicsPlugin`] (Actuate, Physics)
//! and [`RecordingPlugin`] (Record). The world is private: front ends read it through
//! `Sim`'s accessors.
//!
//! Architecture invariant: nothing here knows about windows, GPUs or gamepads; a run is
//! deterministic given its scene, its input source and its seed; in debug builds a schedule
//! in which two systems of a phase touch the same data in no stated order is refused.
//!
//! ```
//! use std::sync::Arc;
//! use blendchair::{input::UserSpec, scene::Scene, sim::{Sim, SimConfig}};
//! let scene = Arc::new(Scene::load("scenes/open_doorway.ron").unwrap());
//! let user = UserSpec::parse("straight", None, None, None).unwrap().build().unwrap();
//! let mut sim = Sim::new(scene, SimConfig::default(), user).unwrap();
//! sim.run_for(1.0);
//! assert!(sim.pose().y > 0.5);
//! ```

pub mod assist;
pub mod components;
pub mod input;
pub mod motion;
pub mod perception;
pub mod physics;
pub mod plugin;
pub mod recording;
pub mod sensing;

use std::sync::Arc;

use bevy_ecs::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

pub use crate::assist::AssistState;
use crate::chair::{ChairParams, Twist};
use crate::geom::Pose2;
use crate::input::{UserCommand, UserModel};
use crate::scene::Scene;
use crate::sensors::ir::{IrParams, IrReading};
pub use assist::{AssistConfig, AssistancePlugin, AssistanceView, DoorwaySource};
pub use components::*;
pub use input::InputPlugin;
pub use motion::PhysicsPlugin;
pub use perception::{Perception, PerceptionConfig, PerceptionPlugin, WORLD_DECAY_HALF_LIFE};
pub use physics::Physics;
pub use plugin::{SimBuilder, SimPlugin};
pub use recording::{DemoRecorder, RecordingPlugin};
pub use sensing::SensingPlugin;

/// The longest simulated time a user may ask one run, episode or demonstration to last, s:
/// an hour of driving, 180,000 ticks at the default rates — far beyond any doorway task, and
/// bounded so that a typo such as `--seconds 1e12` is refused rather than run for ever.
pub const MAX_SIM_SECONDS: f32 = 3600.0;

/// Checks a simulated duration a user gave (`option` names it in the error, e.g.
/// `--seconds`): a finite number in (0, [`MAX_SIM_SECONDS`]].
pub fn check_sim_seconds(option: &str, seconds: f32) -> Result<f32, crate::error::InputError> {
    if seconds.is_finite() && seconds > 0.0 && seconds <= MAX_SIM_SECONDS {
        Ok(seconds)
    } else {
        Err(crate::error::InputError::value(
            option,
            format!(
                "expected simulated seconds in (0, {MAX_SIM_SECONDS}] (sim::MAX_SIM_SECONDS), got {seconds}"
            ),
        ))
    }
}

/// The phases of one tick, chained in this order.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SimSystems {
    /// [`InputPlugin`]: the input source writes the `UserCommand` (control rate).
    Input,
    /// [`SensingPlugin`]: IR readings; the depth frames for the costmap and the detector.
    Sense,
    /// [`PerceptionPlugin`]: occupancy grid, costmap and features from those frames.
    Perceive,
    /// [`AssistancePlugin`]: doorway detection on the detector's frame; the goal.
    Detect,
    /// [`AssistancePlugin`]: the local planner's command.
    Plan,
    /// [`AssistancePlugin`]: arbitration and blending into the drive command; the guard.
    Blend,
    /// [`PhysicsPlugin`]: acceleration-limited drive.
    Actuate,
    /// [`PhysicsPlugin`]: the rapier step, collisions, clearance.
    Physics,
    /// [`RecordingPlugin`]: logs and demonstrations.
    Record,
}

/// The rates of everything that runs on the tick. Each is a named parameter.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Resource,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
#[serde(default, deny_unknown_fields)]
pub struct Rates {
    /// The tick: physics and actuation, Hz.
    pub physics_hz: f32,
    /// User input, planner and blending, Hz (the paper's move_base controller: 20 Hz).
    pub control_hz: f32,
}

impl Default for Rates {
    fn default() -> Self {
        Self {
            physics_hz: 100.0,
            control_hz: 20.0,
        }
    }
}

/// Simulation time.
#[derive(Debug, Clone, Copy, Resource)]
pub struct SimClock {
    /// Ticks completed before this one.
    pub tick: u64,
    /// Seconds per tick.
    pub dt: f32,
    pub physics_hz: f64,
}

impl SimClock {
    /// Time at the start of the current tick, s.
    pub fn time(&self) -> f32 {
        (self.tick as f64 / self.physics_hz) as f32
    }

    /// Whether a process running at `hz` is due on this tick (it runs on tick 0 and
    /// whenever its own clock `floor(t·hz)` advances).
    pub fn due(&self, hz: f32) -> bool {
        if self.tick == 0 {
            return true;
        }
        let k = |n: u64| ((n as f64) * hz as f64 / self.physics_hz + 1e-9).floor();
        k(self.tick) != k(self.tick - 1)
    }
}

/// Run condition: true on the ticks where a process at `hz` is due.
pub fn every(hz: f32) -> impl FnMut(Res<SimClock>) -> bool + Clone {
    move |clock: Res<SimClock>| clock.due(hz)
}

/// Everything configurable about a run. Defaults are the paper's or the issue's values.
#[derive(Debug, Clone, Resource)]
pub struct SimConfig {
    /// The seed of every noise stream of the run.
    pub seed: u64,
    pub rates: Rates,
    pub chair: ChairParams,
    pub ir: IrParams,
    /// Contact points closer than this count as touching, m.
    pub contact_tolerance: f32,
    /// Clearance is measured exactly up to this distance, m (beyond: reported as this).
    pub clearance_horizon: f32,
    /// Keep a per-tick log in memory (for `run --log`).
    pub log: bool,
    /// Override the scene's start pose.
    pub start: Option<Pose2>,
    /// Depth camera, occupancy grid, costmap, features.
    pub perception: PerceptionConfig,
    /// Blending, planner and doorway goal.
    pub assist: AssistConfig,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            rates: Rates::default(),
            chair: ChairParams::default(),
            ir: IrParams::default(),
            contact_tolerance: 0.001,
            clearance_horizon: 3.0,
            log: false,
            start: None,
            perception: PerceptionConfig::default(),
            assist: AssistConfig::default(),
        }
    }
}

/// A configuration that cannot run. [`SimError::is_input`] tells a user's mistake (a start
/// pose in a wall, the variance blender without `--model`: exit 2 at the command line) from
/// a parameter set wrong in code (a bug: exit 1).
#[derive(Debug, Error)]
pub enum SimError {
    /// A parameter set wrong in code (rates, chair, sensors, planner, perception).
    #[error("invalid configuration: {0}")]
    Config(String),
    /// The start pose (from the scene or `--pose`) is not finite or touches a solid.
    #[error("the start pose overlaps the scene: {0}")]
    Start(String),
    /// The scene holds a solid physics cannot build (a scene that bypassed validation).
    #[error("the scene cannot be built: {0}")]
    Scene(String),
    /// The variance blender was chosen without a learned model.
    #[error("the variance blender needs a learned model (--model FILE.json)")]
    NeedsModel,
    /// A bug: two systems of one phase touch the same data in no stated order.
    #[error("the schedule is ambiguous: {0}")]
    Schedule(String),
}

impl SimError {
    /// Whether the user's input (scene, pose, arguments) is at fault, not the code.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            SimError::Start(_) | SimError::Scene(_) | SimError::NeedsModel
        )
    }

    /// The error as the library's error kinds: an [`crate::InputError`] at `place` (e.g.
    /// `--pose`) when the user's input is at fault, a [`crate::error::ConfigError`] otherwise.
    pub fn classify(self, place: &str) -> Result<crate::InputError, crate::error::ConfigError> {
        if self.is_input() {
            Ok(crate::InputError::value(place, self.to_string()))
        } else {
            Err(crate::error::ConfigError::new(
                "SimConfig",
                self.to_string(),
            ))
        }
    }
}

/// One simulation run: the ECS world and its schedule.
pub struct Sim {
    world: World,
    schedule: Schedule,
}

impl Sim {
    /// Builds a simulation of `scene` with an input source: [`Sim::builder`] with the
    /// standard plugins, built.
    pub fn new(
        scene: Arc<Scene>,
        config: SimConfig,
        user: Box<dyn UserModel>,
    ) -> Result<Self, SimError> {
        Self::builder(scene, config, user)?.build()
    }

    /// The configuration checked, the chair spawned and each concern's plugin added
    /// (perception only when [`PerceptionConfig::enabled`]); add plugins of your own to the
    /// builder before [`SimBuilder::build`].
    pub fn builder(
        scene: Arc<Scene>,
        config: SimConfig,
        user: Box<dyn UserModel>,
    ) -> Result<SimBuilder, SimError> {
        config.chair.validate().map_err(SimError::Config)?;
        config.ir.validate().map_err(SimError::Config)?;
        if !(config.rates.physics_hz > 0.0
            && config.rates.control_hz > 0.0
            && config.rates.control_hz <= config.rates.physics_hz)
        {
            return Err(SimError::Config(format!(
                "rates must be positive with control ≤ physics, got {:?}",
                config.rates
            )));
        }
        let start = config.start.unwrap_or(scene.start);
        if !start.is_finite() {
            return Err(SimError::Start("the start pose is not finite".into()));
        }
        let extent = crate::scene::MAX_EXTENT_M;
        if (start.x as f64).abs() > extent || (start.y as f64).abs() > extent {
            return Err(SimError::Start(format!(
                "the start ({}, {}) lies outside ±{extent} m, the largest scene extent",
                start.x, start.y
            )));
        }
        let seed = config.seed;
        let feature_cap = config.perception.features.max_distance;
        let ir_count = config.ir.mounts.len();
        let perceive = config.perception.enabled;
        let blends = config.assist.mode != crate::blend::BlendMode::User;
        let rates = config.rates;
        let mut b = SimBuilder::new(config);
        b.insert_resource(SimClock {
            tick: 0,
            dt: 1.0 / rates.physics_hz,
            physics_hz: rates.physics_hz as f64,
        })
        .insert_resource(rates)
        .insert_resource(SceneRes(scene))
        .insert_resource(IrRng(ChaCha8Rng::seed_from_u64(
            seed.wrapping_mul(0x9E37_79B9).wrapping_add(1),
        )))
        .insert_resource(DepthRng(ChaCha8Rng::seed_from_u64(
            seed.wrapping_mul(0x9E37_79B9).wrapping_add(2),
        )))
        .insert_resource(SensedFeatures(crate::perception::features::Features {
            d_l: feature_cap,
            d_f: feature_cap,
            d_r: feature_cap,
        }));
        b.world_mut().spawn((
            Chair,
            ChairPose(start),
            ChairVelocity::default(),
            DriveCommand::default(),
            Actuator::default(),
            IrReadings(vec![IrReading::NoReturn; ir_count]),
        ));
        b.add_plugin(PhysicsPlugin { start })?;
        b.config().assist.validate()?;
        if perceive {
            b.add_plugin(PerceptionPlugin {
                center: start.position(),
            })?;
        } else if blends {
            return Err(SimError::Config(
                "assistance needs perception: enable it or use the `user` blender".into(),
            ));
        }
        b.add_plugin(InputPlugin { user })?
            .add_plugin(SensingPlugin)?
            .add_plugin(AssistancePlugin)?
            .add_plugin(RecordingPlugin)?;
        Ok(b)
    }

    /// Advances one tick.
    pub fn step(&mut self) {
        self.schedule.run(&mut self.world);
        self.world.resource_mut::<SimClock>().tick += 1;
    }

    /// Advances by (at least) `seconds` of simulated time.
    pub fn run_for(&mut self, seconds: f32) {
        let hz = self.world.resource::<SimClock>().physics_hz;
        let ticks = (seconds as f64 * hz).round() as u64;
        for _ in 0..ticks {
            self.step();
        }
    }

    /// Simulated time, s.
    pub fn time(&self) -> f32 {
        self.world.resource::<SimClock>().time()
    }

    /// Ticks run so far.
    pub fn ticks(&self) -> u64 {
        self.world.resource::<SimClock>().tick
    }

    fn chair<T: Component + Copy>(&self) -> T {
        let mut world_ref = self
            .world
            .try_query_filtered::<&T, With<Chair>>()
            .expect("the chair's components are registered");
        *world_ref.single(&self.world).expect("exactly one chair")
    }

    /// The chair's pose.
    pub fn pose(&self) -> Pose2 {
        self.chair::<ChairPose>().0
    }

    /// The chair's executed speeds.
    pub fn velocity(&self) -> Twist {
        self.chair::<ChairVelocity>().0
    }

    /// The drive command the Blend phase produced.
    pub fn drive_command(&self) -> Twist {
        self.chair::<DriveCommand>().0
    }

    /// The latest IR readings.
    pub fn ir_readings(&self) -> Vec<IrReading> {
        let mut q = self
            .world
            .try_query_filtered::<&IrReadings, With<Chair>>()
            .expect("registered");
        q.single(&self.world).expect("one chair").0.clone()
    }

    /// Collisions so far.
    pub fn collisions(&self) -> &[CollisionEvent] {
        &self.world.resource::<Collisions>().events
    }

    /// Motion statistics so far.
    pub fn odometry(&self) -> Odometry {
        *self.world.resource::<Odometry>()
    }

    /// The scene.
    pub fn scene(&self) -> Arc<Scene> {
        self.world.resource::<SceneRes>().0.clone()
    }

    /// Injected faults (tests write these before running).
    pub fn faults_mut(&mut self) -> Mut<'_, SensorFaults> {
        self.world.resource_mut::<SensorFaults>()
    }

    /// Replaces the learned variance model from the next control tick on: the one part of
    /// the configuration a running simulation takes a new value of (a live session swaps in
    /// the model it retrained; see [`crate::live::retrain`]). Returns whether the run has
    /// assistance to use it (with the `user` blender alone it has none).
    pub fn set_variance_model(&mut self, model: Arc<crate::learning::VarianceModel>) -> bool {
        self.world.resource_mut::<SimConfig>().assist.model = Some(model.clone());
        match self.world.get_resource_mut::<assist::AssistConfig>() {
            Some(mut a) => {
                a.model = Some(model);
                true
            }
            None => false,
        }
    }

    /// The learned variance model the blender uses, if any.
    pub fn variance_model(&self) -> Option<&Arc<crate::learning::VarianceModel>> {
        match self.world.get_resource::<assist::AssistConfig>() {
            Some(a) => a.model.as_ref(),
            None => self.world.resource::<SimConfig>().assist.model.as_ref(),
        }
    }
}

impl Sim {
    /// The perception state (`None` when perception is off).
    pub fn perception(&self) -> Option<&Perception> {
        self.world.get_resource::<Perception>()
    }

    /// The sensor features d_l, d_f, d_r at the latest control tick.
    pub fn features(&self) -> crate::perception::features::Features {
        self.world.resource::<SensedFeatures>().0
    }

    /// The run's configuration.
    pub fn config(&self) -> &SimConfig {
        self.world.resource::<SimConfig>()
    }

    /// The user's command at the latest control tick.
    pub fn user_command(&self) -> UserCommand {
        *self.world.resource::<UserCommand>()
    }
}
