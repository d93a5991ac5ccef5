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
//! Architecture invariant: nothing here knows about windows, GPUs or gamepads; a run is
//! deterministic given its scene, its input source and its seed.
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
pub mod physics;
pub mod systems;

use std::sync::Arc;

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::SingleThreadedExecutor;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

use crate::chair::{ChairParams, Twist};
use crate::geom::Pose2;
use crate::input::{UserCommand, UserInput, UserModel};
use crate::record::RunLog;
use crate::scene::Scene;
use crate::sensors::ir::{IrParams, IrReading};
pub use assist::{
    AssistConfig, AssistState, Assistance, DoorwaySource, Perception, PerceptionConfig,
};
pub use physics::Physics;

/// The phases of one tick, chained in this order.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SimSystems {
    /// Input sources write the `UserCommand`.
    Input,
    /// Sensors sample the world.
    Sense,
    /// Occupancy grid, costmap and features.
    Perceive,
    /// Doorway detection and the assistance goal.
    Detect,
    /// The local planner's command.
    Plan,
    /// Blending user and planner into the drive command.
    Blend,
    /// Acceleration-limited drive.
    Actuate,
    /// The rapier step, collisions, clearance.
    Physics,
    /// Logs and demonstrations.
    Record,
}

/// The rates of everything that runs on the tick. Each is a named parameter.
#[derive(Debug, Clone, Copy, PartialEq, Resource, serde::Serialize, serde::Deserialize)]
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

/// Per-stream random generators, all derived from the run's seed.
#[derive(Resource)]
pub struct SimRng {
    pub ir: ChaCha8Rng,
    pub depth: ChaCha8Rng,
}

/// Faults injected for tests and robustness studies.
#[derive(Debug, Clone, Default, Resource)]
pub struct SensorFaults {
    /// IR readings are lost (Invalid) during these [start, end) windows, s.
    pub ir_dropout: Vec<(f32, f32)>,
    /// The depth camera returns no valid pixel during these windows, s.
    pub depth_dropout: Vec<(f32, f32)>,
}

impl SensorFaults {
    pub fn in_window(windows: &[(f32, f32)], t: f32) -> bool {
        windows.iter().any(|&(a, b)| t >= a && t < b)
    }
}

/// Everything configurable about a run. Defaults are the paper's or the issue's values.
#[derive(Debug, Clone, Resource)]
pub struct SimConfig {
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

/// A configuration that cannot run.
#[derive(Debug, Error)]
pub enum SimError {
    #[error("invalid configuration: {0}")]
    Config(String),
    #[error("the start pose overlaps the scene: {0}")]
    Start(String),
}

/// One simulation run: the ECS world and its schedule.
pub struct Sim {
    world: World,
    schedule: Schedule,
}

impl Sim {
    /// Builds a simulation of `scene` with an input source.
    pub fn new(
        scene: Arc<Scene>,
        config: SimConfig,
        user: Box<dyn UserModel>,
    ) -> Result<Self, SimError> {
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
        let dt = 1.0 / config.rates.physics_hz;
        let physics = Physics::new(&scene, &config.chair, start, dt);
        let c0 = physics.clearance(start, config.clearance_horizon);
        if c0 <= 0.0 {
            return Err(SimError::Start(format!(
                "the chair at ({:.2}, {:.2}, {:.0}°) touches a solid",
                start.x,
                start.y,
                start.theta.to_degrees()
            )));
        }
        if config.assist.mode == crate::blend::BlendMode::Variance && config.assist.model.is_none()
        {
            return Err(SimError::Config(
                "the variance blender needs a learned model (--model FILE.json)".into(),
            ));
        }
        config
            .assist
            .planner
            .validate()
            .map_err(|e| SimError::Config(e.to_string()))?;
        let perception =
            Perception::new(config.perception.clone(), &config.chair, start.position())?;
        let assistance = Assistance::new(config.assist.clone(), config.chair);
        let costmap_hz = config.perception.costmap_hz;
        let perceive = config.perception.enabled;
        if !perceive && config.assist.mode != crate::blend::BlendMode::User {
            return Err(SimError::Config(
                "assistance needs perception: enable it or use the `user` blender".into(),
            ));
        }
        let mut world = World::new();
        world.insert_resource(perception);
        world.insert_resource(assistance);
        world.insert_resource(DemoRecorder::default());
        world.insert_resource(SimClock {
            tick: 0,
            dt,
            physics_hz: config.rates.physics_hz as f64,
        });
        world.insert_resource(config.rates);
        world.insert_resource(SceneRes(scene));
        world.insert_resource(physics);
        world.insert_resource(UserCommand::default());
        world.insert_resource(UserInput(user));
        world.insert_resource(Collisions::default());
        world.insert_resource(Odometry {
            distance: 0.0,
            min_clearance: c0,
            clearance: c0,
        });
        world.insert_resource(SimRng {
            ir: ChaCha8Rng::seed_from_u64(config.seed.wrapping_mul(0x9E37_79B9).wrapping_add(1)),
            depth: ChaCha8Rng::seed_from_u64(config.seed.wrapping_mul(0x9E37_79B9).wrapping_add(2)),
        });
        world.insert_resource(SensorFaults::default());
        world.insert_resource(RunLog {
            enabled: config.log,
            rows: Vec::new(),
        });
        world.spawn((
            Chair,
            ChairPose(start),
            ChairVelocity::default(),
            DriveCommand::default(),
            Actuator::default(),
            IrReadings(vec![IrReading::NoReturn; config.ir.mounts.len()]),
        ));
        let control_hz = config.rates.control_hz;
        let ir_hz = config.ir.rate_hz;
        world.insert_resource(config);

        let mut schedule = Schedule::default();
        schedule.set_executor(SingleThreadedExecutor::new());
        schedule.configure_sets(
            (
                SimSystems::Input,
                SimSystems::Sense,
                SimSystems::Perceive,
                SimSystems::Detect,
                SimSystems::Plan,
                SimSystems::Blend,
                SimSystems::Actuate,
                SimSystems::Physics,
                SimSystems::Record,
            )
                .chain(),
        );
        schedule.add_systems((
            systems::read_user_input
                .in_set(SimSystems::Input)
                .run_if(every(control_hz)),
            systems::sense_ir
                .in_set(SimSystems::Sense)
                .run_if(every(ir_hz)),
            assist::update_costmap
                .in_set(SimSystems::Perceive)
                .run_if(every(costmap_hz))
                .run_if(move || perceive),
            assist::integrate_ir
                .in_set(SimSystems::Perceive)
                .run_if(every(ir_hz))
                .run_if(move || perceive)
                .before(assist::update_costmap),
            assist::compute_features
                .in_set(SimSystems::Perceive)
                .run_if(every(control_hz))
                .run_if(move || perceive)
                .after(assist::update_costmap),
            assist::detect_doorway
                .in_set(SimSystems::Detect)
                .run_if(every(control_hz)),
            assist::plan_to_goal
                .in_set(SimSystems::Plan)
                .run_if(every(control_hz)),
            assist::blend_commands
                .in_set(SimSystems::Blend)
                .run_if(every(control_hz)),
            systems::actuate.in_set(SimSystems::Actuate),
            (
                systems::step_physics,
                systems::detect_collisions,
                systems::measure_clearance,
            )
                .chain()
                .in_set(SimSystems::Physics),
            systems::record_log.in_set(SimSystems::Record),
            systems::record_demonstration
                .in_set(SimSystems::Record)
                .run_if(every(control_hz)),
        ));
        Ok(Self { world, schedule })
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
}

/// A demonstration being recorded (Record phase, control rate), if any.
#[derive(Resource, Default)]
pub struct DemoRecorder {
    pub writer: Option<crate::learning::demo::DemoWriter>,
    /// The first write error, if writing failed (recording then stops).
    pub error: Option<String>,
    /// Time the recording started, s.
    pub started_at: f32,
}

impl Sim {
    /// Starts recording a demonstration into `writer` from now on.
    pub fn start_recording(&mut self, writer: crate::learning::demo::DemoWriter) {
        let t = self.time();
        let mut r = self.world.resource_mut::<DemoRecorder>();
        r.writer = Some(writer);
        r.error = None;
        r.started_at = t;
    }

    /// Stops recording and hands the writer back (to `finish` or discard).
    pub fn stop_recording(
        &mut self,
    ) -> (Option<crate::learning::demo::DemoWriter>, Option<String>) {
        let mut r = self.world.resource_mut::<DemoRecorder>();
        (r.writer.take(), r.error.take())
    }

    /// The assistance state.
    pub fn assistance(&self) -> &Assistance {
        self.world.resource::<Assistance>()
    }

    /// The perception state.
    pub fn perception(&self) -> &Perception {
        self.world.resource::<Perception>()
    }

    /// The run's configuration.
    pub fn config(&self) -> &SimConfig {
        self.world.resource::<SimConfig>()
    }

    /// The user's command at the latest control tick.
    pub fn user_command(&self) -> UserCommand {
        *self.world.resource::<UserCommand>()
    }

    /// Whether a demonstration is being recorded, and its rows so far.
    pub fn recording(&self) -> Option<usize> {
        let r = self.world.resource::<DemoRecorder>();
        r.writer.as_ref().map(|w| w.rows())
    }

    /// The per-tick log (empty unless `SimConfig::log`).
    pub fn run_log(&self) -> &RunLog {
        self.world.resource::<RunLog>()
    }
}

/// The scene, shared read-only.
#[derive(Resource, Clone)]
pub struct SceneRes(pub Arc<Scene>);
