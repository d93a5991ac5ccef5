//! Plugins in Bevy's style: each concern (physics, sensing, perception, assistance,
//! recording, input) owns its resources and systems and adds them to its documented
//! [`SimSystems`] phase; a concern that is switched off is left out entirely.

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{
    LogLevel, ScheduleBuildSettings, ScheduleConfigs, SingleThreadedExecutor,
};
use bevy_ecs::system::ScheduleSystem;

use super::{Sim, SimConfig, SimError, SimSystems};

/// One concern of the simulation.
pub trait SimPlugin {
    /// Inserts the plugin's resources and adds its systems to their phases.
    fn build(self, sim: &mut SimBuilder) -> Result<(), SimError>;
}

/// The world and schedule under construction.
pub struct SimBuilder {
    pub(super) world: World,
    pub(super) schedule: Schedule,
}

impl SimBuilder {
    /// An empty world with the chained phases and the run's configuration as a resource.
    pub fn new(config: SimConfig) -> Self {
        let mut world = World::new();
        world.insert_resource(config);
        let mut schedule = Schedule::default();
        schedule.set_executor(SingleThreadedExecutor::new());
        // Architecture invariant: systems that touch the same data in one phase are
        // ordered. Debug builds (the tests) refuse to build an ambiguous schedule.
        schedule.set_build_settings(ScheduleBuildSettings {
            ambiguity_detection: if cfg!(debug_assertions) {
                LogLevel::Error
            } else {
                LogLevel::Ignore
            },
            ..ScheduleBuildSettings::default()
        });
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
        Self { world, schedule }
    }

    /// The run's configuration.
    pub fn config(&self) -> &SimConfig {
        self.world.resource::<SimConfig>()
    }

    /// The world, for inserting resources and spawning.
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// Inserts a resource.
    pub fn insert_resource<R: Resource>(&mut self, r: R) -> &mut Self {
        self.world.insert_resource(r);
        self
    }

    /// Adds systems to a phase.
    pub fn add_systems<M>(
        &mut self,
        phase: SimSystems,
        systems: impl IntoScheduleConfigs<ScheduleSystem, M>,
    ) -> &mut Self {
        let configs: ScheduleConfigs<ScheduleSystem> = systems.into_configs();
        self.schedule.add_systems(configs.in_set(phase));
        self
    }

    /// Adds a plugin.
    pub fn add_plugin(&mut self, plugin: impl SimPlugin) -> Result<&mut Self, SimError> {
        plugin.build(self)?;
        Ok(self)
    }

    /// Initialises the schedule and hands over the simulation (in debug builds this is
    /// where an ambiguous pair of systems is refused).
    pub fn build(mut self) -> Result<Sim, SimError> {
        if let Err(e) = self.schedule.initialize(&mut self.world) {
            let why = e.to_string(self.schedule.graph(), &self.world);
            return Err(SimError::Schedule(why));
        }
        Ok(Sim {
            world: self.world,
            schedule: self.schedule,
        })
    }
}
