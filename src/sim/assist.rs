//! Perception and assistance inside the world: the rolling grid, costmap and features; the
//! doorway goal; the local planner; and the blender that mixes user and planner.
//!
//! Rates (named in [`PerceptionConfig`] and [`AssistConfig`]): the costmap is fed a
//! decimated, voxel-filtered depth cloud and updated at 5 Hz (move_base's local costmap
//! rate); IR readings are fused at their 50 Hz; features, planner and blending run at the
//! 20 Hz control rate; the doorway detector reads the full-resolution cloud when assistance
//! starts and at its re-detection rate while it runs.
//!
//! Safety, by construction: a planner that stops (no path, no feasible trajectory, bad
//! goal or pose) stops the chair; a user device that disconnects during assistance leaves
//! the planner alone in charge; no goal means no assistance (reported, never invented).

use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::{Vec2, Vec3};

use super::*;
use crate::blend::{BlendInputs, BlendMode, BlendOutput, BlendParams, blend};
use crate::learning::gmr::Gmr;
use crate::perception::costmap::{Costmap, CostmapParams};
use crate::perception::features::{self, FeatureParams, Features};
use crate::perception::occupancy::{IrRay, OccupancyGrid, OccupancyParams};
use crate::planner::{LocalPlanner, PlanOutput, PlannerParams, PlannerStatus};
use crate::sensors::depth::{self, DepthCameraParams};

/// Perception configuration.
#[derive(Debug, Clone)]
pub struct PerceptionConfig {
    /// The depth camera at full resolution (the doorway detector's input).
    pub depth: DepthCameraParams,
    /// The costmap's depth frames are rendered at 1/`costmap_decimation` of the full
    /// resolution in each axis (the same field of view), like a driver's decimation filter.
    pub costmap_decimation: u32,
    /// Voxel size of the costmap's cloud, m (move_base feeds a voxel-filtered cloud).
    pub voxel: f32,
    /// Costmap update rate, Hz (move_base's local costmap: 5 Hz).
    pub costmap_hz: f32,
    /// Run the perception systems at all (off: physics and IR only, for pure teleoperation
    /// studies and benchmarks; assistance then refuses to start).
    pub enabled: bool,
    pub occupancy: OccupancyParams,
    pub costmap: CostmapParams,
    pub features: FeatureParams,
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        // Evidence decays slowly in the world: the Kinect cannot see closer than 0.8 m, so a
        // wall beside a chair that stops or turns in place is known only from memory and
        // the side IR sensors (move_base's obstacle layer keeps marks until rays clear them).
        let occupancy = OccupancyParams {
            decay_half_life: WORLD_DECAY_HALF_LIFE,
            ..OccupancyParams::default()
        };
        Self {
            depth: DepthCameraParams::default(),
            costmap_decimation: 4,
            voxel: 0.05,
            costmap_hz: 5.0,
            enabled: true,
            occupancy,
            costmap: CostmapParams::default(),
            features: FeatureParams::default(),
        }
    }
}

/// Half-life of occupancy evidence in the simulated chair's grid, s.
pub const WORLD_DECAY_HALF_LIFE: f32 = 30.0;

/// Where the assistance goal comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DoorwaySource {
    /// The depth-cloud doorway detector (the product).
    Detector,
    /// The scene's ground-truth doorway (an oracle, for ablations and planner tests).
    GroundTruth,
}

/// Assistance configuration.
#[derive(Debug, Clone)]
pub struct AssistConfig {
    pub mode: BlendMode,
    pub blend: BlendParams,
    /// The learned model (GMR over the GMM); required by `BlendMode::Variance`.
    pub model: Option<Arc<Gmr>>,
    pub planner: PlannerParams,
    pub doorway_source: DoorwaySource,
    /// The goal lies this far past the doorway along its normal, m (paper Sec. III: 1 m).
    pub goal_distance: f32,
    /// The doorway detector.
    pub detector: crate::doorway::DetectorParams,
    /// Doorway tracking while assistance runs (re-detection rate, gating, loss timeout).
    pub tracker: crate::doorway::TrackerParams,
    /// Safety guard (not in the paper): before a blended command is executed, it is rolled
    /// out for [`AssistConfig::guard_horizon`] on the costmap with the chair's footprint;
    /// if that would touch a lethal cell, the planner's command is executed instead (β = 0
    /// for that tick). The evaluation measures the paper's blenders with and without it.
    pub guard: bool,
    /// Look-ahead of the safety guard, s.
    pub guard_horizon: f32,
}

impl Default for AssistConfig {
    fn default() -> Self {
        Self {
            mode: BlendMode::User,
            blend: BlendParams::default(),
            model: None,
            planner: PlannerParams::default(),
            doorway_source: DoorwaySource::Detector,
            goal_distance: 1.0,
            detector: crate::doorway::DetectorParams::default(),
            // Hold the goal while the chair drives through and past the door (the camera no
            // longer sees it then; the goal is held in the world frame by odometry).
            tracker: crate::doorway::TrackerParams {
                lost_timeout_s: 15.0,
                ..crate::doorway::TrackerParams::default()
            },
            guard: true,
            guard_horizon: 1.0,
        }
    }
}

/// What assistance is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum AssistState {
    /// Not requested: the user drives.
    #[default]
    Off,
    /// Requested, but no doorway (yet): the user drives, and the status says why.
    NoDoorway,
    /// Driving to the goal, blending.
    Active,
    /// The goal was reached: assistance ended; the user drives again.
    Reached,
}

/// The live perception state.
#[derive(Resource)]
pub struct Perception {
    pub grid: OccupancyGrid,
    pub costmap: Costmap,
    pub features: Features,
    /// The latest decimated cloud fed to the grid (world frame).
    pub cloud: Vec<Vec3>,
    pub config: PerceptionConfig,
    /// Camera parameters of the costmap's frames.
    costmap_camera: DepthCameraParams,
}

impl Perception {
    pub fn new(
        config: PerceptionConfig,
        chair: &ChairParams,
        center: Vec2,
    ) -> Result<Self, SimError> {
        config
            .depth
            .validate()
            .map_err(|e| SimError::Config(e.to_string()))?;
        let d = config.costmap_decimation.max(1);
        let costmap_camera = DepthCameraParams {
            width: (config.depth.width / d).max(1),
            height: (config.depth.height / d).max(1),
            ..config.depth
        };
        let grid = OccupancyGrid::new(config.occupancy, center)
            .map_err(|e| SimError::Config(e.to_string()))?;
        let mut costmap =
            Costmap::new(config.costmap, chair).map_err(|e| SimError::Config(e.to_string()))?;
        costmap.update(&grid);
        let cap = config.features.max_distance;
        Ok(Self {
            grid,
            costmap,
            features: Features {
                d_l: cap,
                d_f: cap,
                d_r: cap,
            },
            cloud: Vec::new(),
            config,
            costmap_camera,
        })
    }
}

/// The live assistance state.
#[derive(Resource)]
pub struct Assistance {
    pub config: AssistConfig,
    pub state: AssistState,
    /// The goal pose in the world frame, while there is one.
    pub goal: Option<Pose2>,
    pub planner: LocalPlanner,
    /// The planner's latest output.
    pub plan: Option<PlanOutput>,
    /// The blender's latest output.
    pub blend: BlendOutput,
    /// GMR's (σ_l, σ_r) at the latest control tick.
    pub sigma: (f32, f32),
    /// When the goal was reached, s.
    pub reached_at: Option<f32>,
    /// Why there is no doorway, when there is none.
    pub reason: String,
    /// Whether the safety guard overrode the blend at the latest control tick.
    pub guarded: bool,
    /// Control ticks on which the guard overrode the blend.
    pub guard_count: u32,
    /// The tracked doorway (world frame), from the detector.
    pub tracker: crate::doorway::DoorwayTracker,
    /// The latest detection attempt's result (chair frame), for front ends to show.
    pub last_detection_result: Option<crate::doorway::DetectionResult>,
    /// The last doorway the tracker held (world frame).
    pub last_doorway: Option<crate::doorway::Doorway>,
    last_detection: Option<f32>,
    checker: Option<(u64, crate::planner::dwa::FootprintChecker)>,
}

impl Assistance {
    pub fn new(config: AssistConfig, chair: ChairParams) -> Self {
        let planner = LocalPlanner::new(config.planner, chair);
        let tracker = crate::doorway::DoorwayTracker::new(crate::doorway::TrackerParams {
            goal: crate::doorway::GoalParams {
                goal_distance_m: config.goal_distance,
            },
            ..config.tracker
        });
        Self {
            tracker,
            last_detection_result: None,
            last_doorway: None,
            config,
            state: AssistState::Off,
            goal: None,
            planner,
            plan: None,
            blend: BlendOutput::default(),
            sigma: (0.0, 0.0),
            reached_at: None,
            reason: String::new(),
            guarded: false,
            guard_count: 0,
            last_detection: None,
            checker: None,
        }
    }
}

/// Sense + Perceive (costmap rate): render a decimated depth frame, voxel-filter it, fuse
/// it into the rolling grid, let old evidence decay, and re-inflate the costmap.
pub fn update_costmap(
    mut perception: ResMut<Perception>,
    scene: Res<SceneRes>,
    clock: Res<SimClock>,
    faults: Res<SensorFaults>,
    mut rng: ResMut<SimRng>,
    chair: Single<&ChairPose, With<Chair>>,
) {
    let pose = chair.0;
    let p = &mut *perception;
    p.grid.recenter(pose.position());
    p.grid.decay(1.0 / p.config.costmap_hz);
    p.cloud.clear();
    if !SensorFaults::in_window(&faults.depth_dropout, clock.time()) {
        let frame = depth::capture(&scene.0, pose, &p.costmap_camera, &mut rng.depth);
        let points = depth::voxel_downsample(&frame, p.config.voxel);
        p.cloud
            .extend(points.iter().filter(|q| q.is_finite()).map(|q| {
                let xy = pose.transform_point(Vec2::new(q.x, q.y));
                Vec3::new(xy.x, xy.y, q.z)
            }));
        let origin = pose.transform_point(Vec2::new(
            p.config.depth.mount_x_m,
            p.config.depth.mount_y_m,
        ));
        let cloud = std::mem::take(&mut p.cloud);
        p.grid.integrate_depth(origin, &cloud);
        p.cloud = cloud;
    }
    p.costmap.update(&p.grid);
}

/// Perceive (IR rate): fuse the IR readings into the grid. Lost samples are skipped; a
/// "too near" reading marks an obstacle at the minimum range.
pub fn integrate_ir(
    mut perception: ResMut<Perception>,
    config: Res<SimConfig>,
    chair: Single<(&ChairPose, &IrReadings), With<Chair>>,
) {
    let (pose, readings) = *chair;
    let p = &config.ir;
    let rays: Vec<IrRay> = readings
        .0
        .iter()
        .enumerate()
        .filter_map(|(i, r)| {
            let (origin, direction) = p.ray(i, pose.0);
            let range = match r {
                IrReading::Range(x) => Some(*x),
                IrReading::TooNear => Some(p.min_range),
                IrReading::NoReturn => None,
                IrReading::Invalid => return None,
            };
            Some(IrRay {
                origin,
                direction,
                range,
                max_range: p.max_range,
            })
        })
        .collect();
    perception.grid.integrate_ir(&rays);
}

/// Perceive (control rate): the features d_l, d_f, d_r.
pub fn compute_features(
    mut perception: ResMut<Perception>,
    config: Res<SimConfig>,
    chair: Single<&ChairPose, With<Chair>>,
) {
    let f = features::compute(
        &perception.grid,
        chair.0,
        &config.chair,
        &perception.config.features,
    );
    perception.features = f;
}

/// Detect (control rate): while assistance is requested, find the doorway in a
/// full-resolution depth frame (at the tracker's re-detection rate) and hold its goal in the
/// world frame. No doorway, or a lost one, is reported in `Assistance::reason`.
#[allow(clippy::too_many_arguments)]
pub fn detect_doorway(
    mut assist: ResMut<Assistance>,
    cmd: Res<UserCommand>,
    clock: Res<SimClock>,
    scene: Res<SceneRes>,
    perception: Res<Perception>,
    faults: Res<SensorFaults>,
    mut rng: ResMut<SimRng>,
    chair: Single<&ChairPose, With<Chair>>,
) {
    let a = &mut *assist;
    if !cmd.assist {
        if a.state != AssistState::Off {
            a.state = AssistState::Off;
            a.goal = None;
            a.plan = None;
            a.reached_at = None;
            a.last_detection = None;
            a.planner.reset();
            a.tracker.reset();
            a.last_doorway = None;
        }
        return;
    }
    if a.config.mode == BlendMode::User || a.state == AssistState::Reached {
        return;
    }
    let t = clock.time();
    match a.config.doorway_source {
        DoorwaySource::GroundTruth => {
            if a.last_detection.is_some() {
                return;
            }
            a.last_detection = Some(t);
            match scene.0.truth.filter(|d| !d.closed) {
                Some(d) => {
                    let g = d.center + d.normal * a.config.goal_distance;
                    a.goal = Some(Pose2::new(g.x, g.y, d.normal.to_angle()));
                    a.state = AssistState::Active;
                }
                None => {
                    a.reason = "the scene has no open target doorway".into();
                    a.state = AssistState::NoDoorway;
                }
            }
        }
        DoorwaySource::Detector => {
            if !a.tracker.is_due(t as f64) {
                return;
            }
            a.last_detection = Some(t);
            let pose = chair.0;
            let result = if SensorFaults::in_window(&faults.depth_dropout, t) {
                let camera = perception.config.depth.camera_model();
                crate::doorway::detect(&depth::PointCloud::dropout(&camera), &a.config.detector)
            } else {
                let cloud =
                    depth::capture(&scene.0, pose, &perception.config.depth, &mut rng.depth);
                crate::doorway::detect(&cloud, &a.config.detector)
            };
            let found = result.best().map(|d| d.to_world(pose));
            let status = a.tracker.update(found, t as f64);
            if let Some(reason) = &result.reason {
                a.reason = reason.to_string();
            }
            a.last_detection_result = Some(result);
            match a.tracker.goal() {
                Some(goal) => {
                    a.last_doorway = a.tracker.doorway();
                    a.goal = Some(goal);
                    a.state = AssistState::Active;
                }
                None => {
                    // A doorway the camera cannot see from here (the chair is in it or past
                    // it, or it is beside the chair) is not lost: its goal stays held in the
                    // world frame. Only a doorway that should be in view and is not seen is.
                    let out_of_view = a.goal.is_some()
                        && a.last_doorway.is_some_and(|d| {
                            !in_camera_view(&perception.config.depth, pose, d.center)
                        });
                    if out_of_view {
                        a.reason =
                            "holding the goal: the doorway is out of the camera's view".into();
                    } else {
                        if status == crate::doorway::TrackStatus::Lost {
                            a.reason = format!(
                                "the doorway was lost (not seen for {:.0} s)",
                                a.tracker.params().lost_timeout_s
                            );
                        }
                        a.goal = None;
                        a.plan = None;
                        a.state = AssistState::NoDoorway;
                    }
                }
            }
        }
    }
}

/// Whether a world point is inside the depth camera's horizontal field of view and range
/// from a chair pose.
fn in_camera_view(cam: &DepthCameraParams, pose: Pose2, p: Vec2) -> bool {
    let origin = pose.transform_point(Vec2::new(cam.mount_x_m, cam.mount_y_m));
    let local = Pose2::new(origin.x, origin.y, pose.theta).inverse_transform_point(p);
    let bearing = local.y.atan2(local.x).abs();
    local.x > cam.min_range_m
        && local.length() < cam.max_range_m
        && bearing < (cam.hfov_deg * 0.5).to_radians()
}

/// Plan (control rate): the local planner's command toward the goal.
pub fn plan_to_goal(
    mut assist: ResMut<Assistance>,
    perception: Res<Perception>,
    clock: Res<SimClock>,
    chair: Single<(&ChairPose, &ChairVelocity), With<Chair>>,
) {
    let a = &mut *assist;
    if a.state != AssistState::Active {
        return;
    }
    let Some(goal) = a.goal else { return };
    let (pose, vel) = *chair;
    let out = a
        .planner
        .plan(&perception.costmap, pose.0, (vel.0.v, vel.0.omega), goal);
    if out.status == PlannerStatus::GoalReached {
        a.state = AssistState::Reached;
        a.reached_at = Some(clock.time());
    }
    a.plan = Some(out);
}

/// Blend (control rate): the drive command. Off / no doorway / reached → the user drives;
/// active → the chosen blender; a stopped planner → stop; a lost user device → planner only.
pub fn blend_commands(
    mut assist: ResMut<Assistance>,
    cmd: Res<UserCommand>,
    perception: Res<Perception>,
    config: Res<SimConfig>,
    chair: Single<(&ChairPose, &ChairVelocity, &mut DriveCommand), With<Chair>>,
) {
    let (pose, vel, mut drive) = chair.into_inner();
    let a = &mut *assist;
    let user = if cmd.is_usable() {
        Some(Twist::new(cmd.v, cmd.omega))
    } else {
        None
    };
    let active_plan = a.plan.filter(|_| a.state == AssistState::Active);
    let Some(plan) = active_plan else {
        drive.0 = user.unwrap_or(Twist::ZERO);
        a.blend = BlendOutput {
            command: drive.0,
            beta: 1.0,
            sigma_t: f32::INFINITY,
            delta_omega: 0.0,
        };
        return;
    };
    if plan.status != PlannerStatus::Driving {
        drive.0 = Twist::ZERO;
        a.blend = BlendOutput {
            command: Twist::ZERO,
            beta: 0.0,
            sigma_t: 0.0,
            delta_omega: 0.0,
        };
        return;
    }
    let planner = Twist::new(plan.v, plan.omega);
    let Some(user) = user else {
        drive.0 = planner;
        a.blend = BlendOutput {
            command: planner,
            beta: 0.0,
            sigma_t: 0.0,
            delta_omega: 0.0,
        };
        return;
    };
    let f = perception.features;
    let speed = vel.0.v;
    let sigma = match (&a.config.model, a.config.mode) {
        (Some(m), BlendMode::Variance) => {
            let o = m.query([f.d_l, f.d_f, f.d_r, speed]);
            (o.sigma[0], o.sigma[1])
        }
        _ => (0.0, 0.0),
    };
    a.sigma = sigma;
    let inputs = BlendInputs {
        user,
        planner,
        sigma_l: sigma.0,
        sigma_r: sigma.1,
        nearest_obstacle: f.d_l.min(f.d_f).min(f.d_r),
        speed,
        max_speed: config.chair.max_forward_speed,
    };
    a.blend = blend(a.config.mode, &inputs, &a.config.blend);
    a.guarded = false;
    if a.config.guard && a.blend.command != planner {
        let rev = perception.costmap.revision();
        if a.checker.as_ref().is_none_or(|(r, _)| *r != rev) {
            a.checker = Some((
                rev,
                crate::planner::dwa::FootprintChecker::new(
                    &perception.costmap,
                    config.chair.half_extents(),
                ),
            ));
        }
        let checker = &a.checker.as_ref().expect("just built").1;
        let dt = 0.1;
        let mut p = pose.0;
        let c = a.blend.command;
        let unsafe_blend = (0..(a.config.guard_horizon / dt).ceil() as usize).any(|_| {
            p = crate::planner::dwa::integrate(p, c.v, c.omega, dt);
            checker.collides(p)
        });
        if unsafe_blend {
            a.guarded = true;
            a.guard_count += 1;
            a.blend = BlendOutput {
                command: planner,
                beta: 0.0,
                ..a.blend
            };
        }
    }
    drive.0 = a.blend.command;
}
