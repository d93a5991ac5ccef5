//! The teaching campaign: the scripted teacher records demonstrations in each scene
//! (scenes × exits × speeds), each a CSV with its JSON sidecar in one directory, the way
//! `learning::demo` loads them.
//!
//! Demonstrations come in pairs, one at each speed: demonstration `i` of a scene drives to
//! exit `(i / 2) mod exits` at the slow speed for even `i` and the moderate one for odd `i`
//! ([`plan_of`]), so every exit driven is driven at both speeds and the speed is never
//! confounded with the way the chair turns (with `i mod exits`, six demonstrations in a
//! scene with seven exits drove every left-turning exit at the moderate speed and every
//! right-turning one slowly). Each starts from the scene's start varied by a seeded draw
//! (kept clear of walls). A collision fails the campaign: the teacher never collides
//! (tested).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use rand::{Rng, SeedableRng};

use super::{TeachPlan, TeachSpeed, Teacher, TeacherParams, exit_candidates, footprint_clearance};
use crate::error::{ConfigError, InputError};
use crate::geom::Pose2;
use crate::learning::demo::{DemoMeta, DemoSource, DemoWriter, SpeedClass};
use crate::scene::Scene;
use crate::sim::{CollisionEvent, Sim, SimConfig, SimError};

/// What to record.
#[derive(Debug, Clone)]
pub struct TeachCampaign {
    /// Scene files to demonstrate in (each needs an open target doorway).
    pub scenes: Vec<PathBuf>,
    /// Demonstrations per scene (the paper: 6).
    pub per_scene: usize,
    /// Output directory (CSV + JSON sidecar per demonstration).
    pub out: PathBuf,
    /// Seed for start-pose variation and sensor noise.
    pub seed: u64,
    /// Longest a demonstration may take, s.
    pub max_seconds: f32,
    /// The teacher.
    pub teacher: TeacherParams,
    /// The simulation each demonstration runs in (its chair is the teacher's); the seed and
    /// the start are set per demonstration.
    pub config: SimConfig,
    /// Look for an arrival every this many simulated seconds, s.
    pub check_every: f32,
    /// A demonstration has arrived within this distance of its exit, m…
    pub arrive_radius: f32,
    /// …at a speed below this, m/s…
    pub arrive_speed: f32,
    /// …and after this long, s.
    pub min_seconds: f32,
    /// How far the start is varied sideways (either way), m.
    pub start_lateral: f32,
    /// How far the start is moved back, m.
    pub start_back: f32,
    /// How far the start is moved forward, m.
    pub start_forward: f32,
    /// How far the start's heading is turned (either way), degrees.
    pub start_turn_deg: f32,
    /// Clearance a varied start keeps from everything, m.
    pub start_clearance: f32,
    /// Draws of a varied start before falling back to the scene's.
    pub start_tries: usize,
    /// Weave phase step between a scene's demonstrations, rad.
    pub phase_step: f32,
}

impl TeachCampaign {
    /// A campaign over `scenes` into `out` with the defaults of `blendchair teach`.
    pub fn new(scenes: Vec<PathBuf>, out: impl Into<PathBuf>) -> Self {
        Self {
            scenes,
            per_scene: 6,
            out: out.into(),
            seed: 0,
            max_seconds: 45.0,
            teacher: TeacherParams::default(),
            config: SimConfig::default(),
            check_every: 0.5,
            arrive_radius: 0.5,
            arrive_speed: 0.02,
            min_seconds: 2.0,
            start_lateral: 0.4,
            start_back: 0.5,
            start_forward: 0.3,
            start_turn_deg: 15.0,
            start_clearance: 0.3,
            start_tries: 50,
            phase_step: 1.3,
        }
    }
}

/// One recorded demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoSummary {
    /// The CSV written (its sidecar beside it).
    pub file: PathBuf,
    /// Samples recorded.
    pub rows: usize,
    /// Simulated time the demonstration took, s.
    pub seconds: f32,
    /// The speed class driven.
    pub speed: TeachSpeed,
    /// The smallest clearance on the way, m.
    pub min_clearance: f32,
}

/// What a campaign recorded.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TeachReport {
    /// Every demonstration, in the order recorded.
    pub demos: Vec<DemoSummary>,
}

/// Why a campaign stopped.
#[derive(Debug, thiserror::Error)]
pub enum TeachError {
    /// A scene file is unusable or has no open target doorway.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The teacher's or the chair's parameters are wrong (a bug).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// No exit pose past the scene's doorway is clear and reachable.
    #[error("{}: no reachable exit pose past the doorway", scene.display())]
    NoExit {
        /// The scene file.
        scene: PathBuf,
    },
    /// The simulation refused its configuration.
    #[error("{}: {error}", scene.display())]
    Sim {
        /// The scene file.
        scene: PathBuf,
        /// What the simulation said.
        error: SimError,
    },
    /// A demonstration file could not be created.
    #[error("creating {}", file.display())]
    Create {
        /// The CSV.
        file: PathBuf,
        /// Why.
        #[source]
        error: std::io::Error,
    },
    /// Recording a sample failed.
    #[error("writing {}: {message}", file.display())]
    Record {
        /// The CSV.
        file: PathBuf,
        /// What the recorder said.
        message: String,
    },
    /// A demonstration file could not be completed.
    #[error("finishing {}", file.display())]
    Finish {
        /// The CSV.
        file: PathBuf,
        /// Why.
        #[source]
        error: std::io::Error,
    },
    /// The teacher touched the scene.
    #[error("{}: the teacher collided in demonstration {index} ({event:?}); nothing was kept", scene.display())]
    Collided {
        /// The scene file.
        scene: PathBuf,
        /// The demonstration's index in its scene.
        index: usize,
        /// The first collision.
        event: CollisionEvent,
    },
}

/// The exit (an index into the scene's `exits` candidates) and the speed of a scene's
/// demonstration `i`: exit `(i / 2) mod exits`, slow for even `i`, moderate for odd `i` —
/// every exit at both speeds, in pairs.
pub fn plan_of(i: usize, exits: usize) -> (usize, TeachSpeed) {
    let speed = if i.is_multiple_of(2) {
        TeachSpeed::Slow
    } else {
        TeachSpeed::Moderate
    };
    ((i / 2) % exits.max(1), speed)
}

/// Runs `campaign` with no progress reports.
pub fn run(campaign: &TeachCampaign) -> Result<TeachReport, TeachError> {
    campaign.run(&mut |_| {})
}

impl TeachCampaign {
    /// Records every demonstration, calling `on_demo` after each one is written.
    pub fn run(&self, on_demo: &mut dyn FnMut(&DemoSummary)) -> Result<TeachReport, TeachError> {
        self.teacher.validate()?;
        self.config
            .chair
            .validate()
            .map_err(|m| ConfigError::new("TeachCampaign::config.chair", m))?;
        let mut report = TeachReport::default();
        for path in &self.scenes {
            self.record_scene(path, &mut report, on_demo)?;
        }
        Ok(report)
    }

    /// Records the demonstrations of one scene file.
    fn record_scene(
        &self,
        path: &Path,
        report: &mut TeachReport,
        on_demo: &mut dyn FnMut(&DemoSummary),
    ) -> Result<(), TeachError> {
        let chair = self.config.chair;
        let scene = Arc::new(Scene::load(path)?);
        if scene.truth.is_none_or(|d| d.closed) {
            return Err(InputError::at(
                path,
                "target_doorway",
                "the teacher needs a scene with an open target doorway",
            )
            .into());
        }
        let exits = exit_candidates(&scene, &chair, self.teacher.margin);
        if exits.is_empty() {
            return Err(TeachError::NoExit {
                scene: path.to_path_buf(),
            });
        }
        let total = report.demos.len();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.seed ^ (total as u64 + 1));
        for i in 0..self.per_scene {
            let (exit_index, speed) = plan_of(i, exits.len());
            let exit = exits[exit_index];
            let start = self.vary_start(&scene, &mut rng);
            let plan = TeachPlan {
                exit,
                speed,
                phase: i as f32 * self.phase_step,
            };
            let seed = self.seed.wrapping_add(report.demos.len() as u64);
            let config = SimConfig {
                seed,
                start: Some(start),
                ..self.config.clone()
            };
            let mut sim = Sim::new(
                scene.clone(),
                config,
                Box::new(Teacher::new(self.teacher, chair, plan)),
            )
            .map_err(|error| TeachError::Sim {
                scene: path.to_path_buf(),
                error,
            })?;
            let file = self.out.join(format!("{}_{i:02}.csv", scene.name()));
            let mut meta = DemoMeta::new(
                scene.name(),
                start,
                if speed == TeachSpeed::Slow {
                    SpeedClass::Slow
                } else {
                    SpeedClass::Moderate
                },
                DemoSource::Teacher,
            );
            meta.exit = Some(exit);
            meta.seed = Some(seed);
            meta.notes = format!("scripted teacher, exit {exit_index} of {}", exits.len());
            let writer = DemoWriter::create(&file, &meta).map_err(|error| TeachError::Create {
                file: file.clone(),
                error,
            })?;
            sim.start_recording(writer);
            self.drive_to(&mut sim, exit);
            let (writer, err) = sim.stop_recording();
            if let Some(message) = err {
                return Err(TeachError::Record { file, message });
            }
            // A demonstration that collided is left marked incomplete (not finished).
            if let Some(&event) = sim.collisions().first() {
                return Err(TeachError::Collided {
                    scene: path.to_path_buf(),
                    index: i,
                    event,
                });
            }
            let rows = writer
                .map(|w| w.finish())
                .transpose()
                .map_err(|error| TeachError::Finish {
                    file: file.clone(),
                    error,
                })?
                .unwrap_or(0);
            let demo = DemoSummary {
                file,
                rows,
                seconds: sim.time(),
                speed,
                min_clearance: sim.odometry().min_clearance,
            };
            on_demo(&demo);
            report.demos.push(demo);
        }
        Ok(())
    }

    /// The scene's start, varied sideways, along and in heading, kept clear of walls.
    fn vary_start(&self, scene: &Scene, rng: &mut rand_chacha::ChaCha8Rng) -> Pose2 {
        let chair = &self.config.chair;
        (0..self.start_tries)
            .map(|_| {
                let s = scene.start;
                let p = s.position()
                    + s.left() * rng.random_range(-self.start_lateral..self.start_lateral)
                    + s.forward() * rng.random_range(-self.start_back..self.start_forward);
                Pose2::new(
                    p.x,
                    p.y,
                    s.theta
                        + rng
                            .random_range(-self.start_turn_deg..self.start_turn_deg)
                            .to_radians(),
                )
            })
            .find(|p| footprint_clearance(scene, chair, *p) > self.start_clearance)
            .unwrap_or(scene.start)
    }

    /// Runs the demonstration until the chair has arrived at `exit` or time is up.
    fn drive_to(&self, sim: &mut Sim, exit: Pose2) {
        while sim.time() < self.max_seconds {
            sim.run_for(self.check_every);
            let arrived = sim.pose().position().distance(exit.position()) < self.arrive_radius
                && sim.velocity().v.abs() < self.arrive_speed
                && sim.time() > self.min_seconds;
            if arrived {
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_exit_driven_is_driven_at_both_speeds() {
        for exits in 1..=7 {
            let plans: Vec<_> = (0..6).map(|i| plan_of(i, exits)).collect();
            for &(e, _) in &plans {
                assert!(e < exits);
                for speed in [TeachSpeed::Slow, TeachSpeed::Moderate] {
                    assert!(plans.contains(&(e, speed)), "{exits} exits: {plans:?}");
                }
            }
        }
        assert_eq!(plan_of(0, 7), (0, TeachSpeed::Slow));
        assert_eq!(plan_of(1, 7), (0, TeachSpeed::Moderate));
        assert_eq!(plan_of(4, 7), (2, TeachSpeed::Slow));
    }
}
