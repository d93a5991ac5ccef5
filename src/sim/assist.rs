//! The assistance plugin: the doorway goal, the local planner and the blender, as thin
//! systems over the plain types of [`crate::assist`].
//!
//! Phases, at the control rate: `Detect` ([`detect_doorway`]: feeds the state machine from
//! the detector's frame or the scene's ground truth; the goal is held in the world frame by
//! the tracker), `Plan` ([`plan_to_goal`]) and `Blend` ([`blend_commands`]: arbitration, then
//! the safety guard, then the collision monitor). Each concern keeps its own resource:
//! [`AssistStatus`] (the state machine and its goal), [`DoorwayTrack`], [`PlannerState`]
//! (with the progress watch), [`BlendTelemetry`], [`Guard`] and [`Monitor`]. With the
//! `user` blender only `Blend` runs (the user drives).
//!
//! The collision monitor ([`crate::assist::monitor`], `AssistConfig::monitor`) checks
//! every executed command while assistance is requested (the button held) — the user's
//! alone when there is no doorway or it was lost, the planner's, the blend — so asking for
//! assistance is safe even when nobody assists. With the button released the user drives
//! as on a plain chair. The progress watch ([`crate::assist::progress`]) turns an active
//! assistance that makes no progress into `Stuck`, which stops the chair.
//!
//! Safety, by construction: a planner that stops (no path, no feasible trajectory, bad
//! goal or pose) stops the chair; a user device that disconnects during assistance leaves
//! the planner alone in charge; no goal means no assistance (reported, never invented).

use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::Vec2;

use super::components::*;
use super::perception::Perception;
use super::plugin::{SimBuilder, SimPlugin};
use super::sensing::doorway_in_camera_view;
use super::sensing::{DetectorFrame, LidarScan};
use super::{Sim, SimClock, SimConfig, SimError, SimSystems, every};
use crate::assist::{
    ArbiterInputs, AssistEvent, AssistMachine, AssistReason, AssistState, BackUps,
    CollisionMonitor, Driver, GuardParams, GuardVerdict, IrView, LookAround, LookOutcome,
    LookParams, LookStep, MonitorAction, MonitorInputs, MonitorParams, ProgressWatch, SafetyGuard,
    StuckParams, Sweep, arbitrate, jamb_points, sweep_check,
};
use crate::blend::{BlendMode, BlendOutput, BlendParams};
use crate::chair::{ChairParams, Twist};
use crate::doorway::{
    DetectionResult, DetectorParams, Doorway, DoorwayAccumulator, DoorwayTracker, NoDoorway,
    TrackStatus, TrackerParams,
};
use crate::geom::Pose2;
use crate::input::UserCommand;
use crate::learning::VarianceModel;
use crate::planner::dwa::approach;
use crate::planner::{LocalPlanner, PlanOutput, PlannerParams, PlannerStatus, SideClearance};

/// Where the assistance goal comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DoorwaySource {
    /// The depth-cloud doorway detector (the product).
    Detector,
    /// The scene's ground-truth doorway (an oracle, for ablations and planner tests).
    GroundTruth,
    /// A goal given in the world frame, no doorway at all (a benchmark's goal, e.g. BARN's:
    /// `blendchair barn`). Taken once, at the request, like the ground truth.
    Goal(Pose2),
}

/// Assistance configuration.
#[derive(Debug, Clone, Resource)]
pub struct AssistConfig {
    pub mode: BlendMode,
    pub blend: BlendParams,
    /// The learned variance model (any learning form); required by `BlendMode::Variance`.
    pub model: Option<Arc<VarianceModel>>,
    pub planner: PlannerParams,
    pub doorway_source: DoorwaySource,
    /// The doorway detector.
    pub detector: DetectorParams,
    /// Doorway tracking while assistance runs (re-detection rate, gating, loss timeout) and
    /// the goal past the doorway (`tracker.goal.goal_distance_m`, paper Sec. III: 1 m; the
    /// one place that distance is set, for the detector and the ground truth alike).
    pub tracker: TrackerParams,
    /// Safety guard (not in the paper): before a blended command is executed, it is rolled
    /// out on the costmap with the chair's footprint ([`AssistConfig::guard_params`]); if
    /// that would touch a lethal cell, the planner's command is executed instead (β = 0
    /// for that tick). The evaluation measures the paper's blenders with and without it.
    pub guard: bool,
    /// The guard's rollout horizon and step.
    pub guard_params: GuardParams,
    /// The bounded look-around when no doorway is in view at the request (issue 13).
    pub look: LookParams,
    /// Collision monitor (not in the paper; issue 13, items 2 and 5): while assistance is
    /// requested, every executed command is projected ahead on the costmap and the latest
    /// IR hits and slowed or stopped before contact, and stopped on contact
    /// ([`crate::assist::monitor`]). On by default (the product); the evaluation's
    /// paper-method runs leave it off unless `evaluate --monitor`.
    pub monitor: bool,
    /// The monitor's projection.
    pub monitor_params: MonitorParams,
    /// When active assistance without progress is stuck ([`crate::assist::progress`]).
    pub stuck: StuckParams,
}

impl Default for AssistConfig {
    fn default() -> Self {
        Self {
            mode: BlendMode::User,
            blend: BlendParams::default(),
            model: None,
            planner: PlannerParams::default(),
            doorway_source: DoorwaySource::Detector,
            detector: DetectorParams::default(),
            // Hold the goal while the chair drives through and past the door (the camera no
            // longer sees it then; the goal is held in the world frame by odometry).
            tracker: TrackerParams {
                lost_timeout_s: 15.0,
                ..TrackerParams::default()
            },
            guard: true,
            guard_params: GuardParams::default(),
            look: LookParams::default(),
            monitor: true,
            monitor_params: MonitorParams::default(),
            stuck: StuckParams::default(),
        }
    }
}

impl AssistConfig {
    /// The goal's distance past the doorway, m.
    pub fn goal_distance(&self) -> f32 {
        self.tracker.goal.goal_distance_m
    }

    /// Checks what assistance needs before a run starts.
    pub fn validate(&self) -> Result<(), SimError> {
        if self.mode == BlendMode::Variance && self.model.is_none() {
            return Err(SimError::NeedsModel);
        }
        self.blend
            .validate()
            .map_err(|e| SimError::Config(e.to_string()))?;
        self.planner
            .validate()
            .map_err(|e| SimError::Config(e.to_string()))
    }
}

/// The state machine: state, goal (world frame), reason.
#[derive(Resource, Debug, Default)]
pub struct AssistStatus(pub AssistMachine);

/// The tracked doorway and the detector's latest result.
#[derive(Resource, Debug)]
pub struct DoorwayTrack {
    pub tracker: DoorwayTracker,
    /// The detector, with its evidence accumulated over the last frames (world frame).
    pub accumulator: DoorwayAccumulator,
    /// The latest detection attempt's result (chair frame), for front ends to show.
    pub last_result: Option<DetectionResult>,
    /// The last doorway the tracker held (world frame).
    pub last_doorway: Option<Doorway>,
    /// When the ground-truth goal was taken, s.
    pub taken_at: Option<f32>,
}

impl DoorwayTrack {
    fn reset(&mut self) {
        self.tracker.reset();
        self.accumulator.reset();
        self.last_doorway = None;
        self.taken_at = None;
    }
}

/// The look-around (issue 13): under way while the state is `Looking`; its outcome once
/// it is over, until the button is released.
#[derive(Resource, Debug, Default)]
pub struct LookState {
    pub look: Option<LookAround>,
    pub outcome: Option<LookOutcome>,
    /// Look-arounds begun since the request.
    pub looks: u32,
    /// Where the chair stood when the last look-around ended.
    pub ended_at: Option<Vec2>,
}

/// The local planner and its latest output.
#[derive(Resource, Debug)]
pub struct PlannerState {
    pub planner: LocalPlanner,
    pub plan: Option<PlanOutput>,
    /// (the tracked goal, the feasible goal planned to instead) while the tracked one is
    /// infeasible ([`crate::doorway::GoalParams::fallbacks`]).
    pub adapted: Option<(Pose2, Pose2)>,
    /// No progress toward the goal for long is stuck.
    pub progress: ProgressWatch,
    /// The back-ups before "stuck" ([`crate::assist::progress::BackUps`]).
    pub backups: BackUps,
}

/// What the blender did at the latest control tick.
#[derive(Resource, Debug, Clone, Copy)]
pub struct BlendTelemetry {
    pub blend: BlendOutput,
    /// GMR's (σ_l, σ_r) at the latest blended control tick.
    pub sigma: (f32, f32),
    /// Whether the safety guard overrode the blend at the latest blended control tick.
    pub guarded: bool,
    /// Control ticks on which the guard overrode the blend.
    pub guard_count: u32,
    /// Who drove at the latest control tick.
    pub driver: Driver,
    /// What the collision monitor did at the latest control tick (`Pass` when off).
    pub monitor: MonitorAction,
    /// Control ticks on which the monitor slowed the command.
    pub monitor_slowed: u32,
    /// Control ticks on which the monitor stopped the chair.
    pub monitor_stopped: u32,
}

/// The collision monitor.
#[derive(Resource, Debug)]
pub struct Monitor(pub CollisionMonitor);

/// The safety guard.
#[derive(Resource, Debug)]
pub struct Guard(pub SafetyGuard);

/// Adds goal finding, planning and blending.
pub struct AssistancePlugin;

impl SimPlugin for AssistancePlugin {
    fn build(self, sim: &mut SimBuilder) -> Result<(), SimError> {
        let config = sim.config();
        let (assist, chair, control_hz) =
            (config.assist.clone(), config.chair, config.rates.control_hz);
        sim.insert_resource(AssistStatus::default())
            .insert_resource(LookState::default())
            .insert_resource(DoorwayTrack {
                tracker: DoorwayTracker::new(assist.tracker),
                accumulator: DoorwayAccumulator::new(),
                last_result: None,
                last_doorway: None,
                taken_at: None,
            })
            .insert_resource(PlannerState {
                planner: LocalPlanner::new(assist.planner, chair),
                plan: None,
                adapted: None,
                progress: ProgressWatch::default(),
                backups: BackUps::default(),
            })
            .insert_resource(BlendTelemetry {
                blend: BlendOutput::default(),
                sigma: (0.0, 0.0),
                guarded: false,
                guard_count: 0,
                driver: Driver::User,
                monitor: MonitorAction::Pass,
                monitor_slowed: 0,
                monitor_stopped: 0,
            })
            .insert_resource(Guard(SafetyGuard::new(assist.guard_params)))
            .insert_resource(Monitor(CollisionMonitor::new(assist.monitor_params)));
        if assist.mode != BlendMode::User {
            sim.world_mut().init_resource::<MapFocus>();
            sim.add_systems(SimSystems::Detect, detect_doorway.run_if(every(control_hz)))
                .add_systems(SimSystems::Plan, plan_to_goal.run_if(every(control_hz)))
                .add_systems(
                    SimSystems::Plan,
                    focus_map.run_if(every(control_hz)).after(plan_to_goal),
                );
        }
        sim.insert_resource(assist)
            .add_systems(SimSystems::Blend, blend_commands.run_if(every(control_hz)));
        Ok(())
    }
}

/// Plan (control rate, after [`plan_to_goal`]): the rolling map reaches toward the goal
/// being driven to, if any ([`MapFocus`]).
pub fn focus_map(status: Res<AssistStatus>, mut focus: ResMut<MapFocus>) {
    let goal = status.0.goal().map(|g| g.position());
    if focus.0 != goal {
        focus.0 = goal;
    }
}

/// Whether the doorway detector runs on this control tick: the button is held, assistance
/// has not ended, the detector is the goal source and the tracker is due to re-detect.
pub fn detector_due(
    cmd: &UserCommand,
    config: &AssistConfig,
    status: &AssistStatus,
    track: &DoorwayTrack,
    t: f32,
) -> bool {
    cmd.assist
        && config.mode != BlendMode::User
        && status.0.wants_goal()
        && config.doorway_source == DoorwaySource::Detector
        && track.tracker.is_due(t as f64)
}

/// Detect (control rate): while assistance is requested, find the doorway in the sensing
/// plugin's full-resolution frame (or take the scene's ground truth) and hold its goal in
/// the world frame. Releasing the button resets assistance.
#[allow(clippy::too_many_arguments)]
pub fn detect_doorway(
    mut status: ResMut<AssistStatus>,
    mut track: ResMut<DoorwayTrack>,
    mut planner: ResMut<PlannerState>,
    mut look: ResMut<LookState>,
    mut frame: Option<ResMut<DetectorFrame>>,
    config: Res<AssistConfig>,
    sim_config: Res<SimConfig>,
    cmd: Res<UserCommand>,
    clock: Res<SimClock>,
    scene: Res<SceneRes>,
    perception: Option<Res<Perception>>,
    chair: Single<&ChairPose, With<Chair>>,
) {
    let m = &mut status.0;
    if !cmd.assist {
        let (_, transition) = m.step(AssistEvent::Released);
        if transition.is_some() {
            planner.plan = None;
            planner.adapted = None;
            planner.planner.reset();
            planner.progress.reset();
            planner.backups.reset();
            track.reset();
        }
        *look = LookState::default();
        return;
    }
    if !m.wants_goal() {
        return;
    }
    let t = clock.time();
    match config.doorway_source {
        DoorwaySource::GroundTruth => {
            if track.taken_at.is_some() {
                return;
            }
            track.taken_at = Some(t);
            let event = match scene.0.truth.filter(|d| !d.closed) {
                Some(d) => {
                    // Not `goal_pose_at`: the truth normal is already unit length, and this
                    // form (no renormalisation, `to_angle`) is the one the evaluation's
                    // results were produced with, bit for bit.
                    let g = d.center + d.normal * config.goal_distance();
                    AssistEvent::GoalFound(Pose2::new(g.x, g.y, d.normal.to_angle()))
                }
                None => AssistEvent::NoGoal(AssistReason::NoTruthDoorway),
            };
            m.step(event);
        }
        DoorwaySource::Goal(goal) => {
            if track.taken_at.is_some() {
                return;
            }
            track.taken_at = Some(t);
            m.step(AssistEvent::GoalFound(goal));
        }
        DoorwaySource::Detector => {
            let Some((cloud, columns)) = frame
                .as_mut()
                .and_then(|f| Some((f.cloud.take()?, f.columns.clone())))
            else {
                return;
            };
            let pose = chair.0;
            let columns = columns.start as usize..columns.end as usize;
            let result =
                track
                    .accumulator
                    .detect_columns(&cloud, pose, t as f64, &config.detector, columns);
            if let Some(f) = frame.as_mut() {
                f.spare = Some(cloud); // Its buffers take the next frame.
            }
            let found = result.best().map(|d| d.to_world(pose));
            let t64 = t as f64;
            let track = &mut *track;
            let tracked = track.tracker.update(found, t64);
            if let Some(reason) = &result.reason {
                m.step(AssistEvent::Note(AssistReason::NotDetected {
                    detail: reason.clone(),
                }));
            }
            track.last_result = Some(result);
            match track.tracker.goal() {
                Some(goal) => {
                    track.last_doorway = track.tracker.doorway();
                    m.step(AssistEvent::GoalFound(goal));
                    look.look = None;
                }
                None => {
                    // A doorway the camera cannot see from here (the chair is in it or past
                    // it, it is beside the chair, or its jambs are outside the view) is not
                    // lost: its goal stays held in the world frame. Only a doorway that should
                    // be seen whole and is not seen is.
                    let camera = &sim_config.perception.depth;
                    let margin = config.detector.min_jamb_m;
                    let out_of_view = m.goal().is_some()
                        && track
                            .last_doorway
                            .is_some_and(|d| !doorway_in_camera_view(camera, pose, &d, margin));
                    // Nothing found since the request: look around (once per request)
                    // before saying "no doorway".
                    let never_found = tracked == TrackStatus::NotFound && m.goal().is_none();
                    // Driven far enough from where the last look found nothing: look again.
                    let relook = config.look.enabled
                        && never_found
                        && look.look.is_none()
                        && look.looks < config.look.max_looks
                        && look.ended_at.is_some_and(|p| {
                            p.distance(pose.position()) >= config.look.relook_after_m
                        });
                    if relook {
                        look.outcome = None;
                    }
                    // A look-around that found nothing in the camera's frames: the map may
                    // hold the door whole (`crate::doorway::map`), checked on every frame
                    // while the button stays held (never found: no goal is held out of view).
                    let from_map = (never_found && look.outcome.is_some())
                        .then(|| {
                            perception.as_ref().and_then(|p| {
                                crate::doorway::map::find_in_grid(
                                    &p.grid,
                                    pose,
                                    &config.look.map,
                                    &config.detector,
                                )
                            })
                        })
                        .flatten();
                    if let Some(d) = from_map {
                        track.tracker.update(Some(d), t64);
                        track.last_doorway = track.tracker.doorway();
                        if let Some(goal) = track.tracker.goal() {
                            m.step(AssistEvent::GoalFound(goal));
                            look.look = None;
                        }
                    } else if out_of_view {
                        m.step(AssistEvent::GoalHeld);
                    } else if never_found && config.look.enabled && look.outcome.is_none() {
                        if look.look.is_none() {
                            look.look = Some(LookAround::new(pose));
                            look.looks += 1;
                        }
                        m.step(AssistEvent::Look(AssistReason::LookingAround {
                            max_deg: config.look.max_angle_deg,
                        }));
                    } else if let Some(outcome) = look.outcome.filter(|_| never_found) {
                        let detail = track
                            .last_result
                            .as_ref()
                            .and_then(|r| r.reason.clone())
                            .unwrap_or(NoDoorway::NoWall);
                        m.step(AssistEvent::NoGoal(AssistReason::NotFoundAfterLooking {
                            left_deg: outcome.left_deg,
                            right_deg: outcome.right_deg,
                            refused: outcome.refused,
                            detail,
                        }));
                        planner.plan = None;
                    } else {
                        let reason = if tracked == TrackStatus::Lost {
                            Some(AssistReason::Lost {
                                after_s: track.tracker.params().lost_timeout_s,
                            })
                        } else {
                            m.reason().cloned()
                        };
                        m.step(AssistEvent::NoGoal(
                            reason.unwrap_or(AssistReason::InvalidDetection),
                        ));
                        planner.plan = None;
                    }
                }
            }
        }
    }
}

/// The tracked doorway's jamb rows ([`jamb_points`], world frame) reaching `depth` behind
/// the near face, `spacing` apart; none without a doorway or with `depth` 0
/// ([`MonitorParams::jamb_depth_m`], [`GuardParams::jamb_depth_m`]).
fn tracked_jamb_points(
    config: &AssistConfig,
    track: &DoorwayTrack,
    depth: f32,
    spacing: f32,
) -> Vec<Vec2> {
    track.last_doorway.map_or_else(Vec::new, |d| {
        jamb_points(&d, config.detector.assumed_wall_thickness_m, depth, spacing)
    })
}

/// Above this forward speed the chair counts as moving for the progress watch, m/s.
pub const MOVING_SPEED: f32 = 0.02;
/// …or above this turn rate, rad/s.
pub const MOVING_TURN_RATE: f32 = 0.05;

/// What the side IR beams see, per side ([`SideClearance`]; a lost reading confirms
/// nothing on its side).
pub fn side_clearance(ir: &crate::sensors::ir::IrParams, readings: &IrReadings) -> SideClearance {
    use crate::sensors::ir::IrReading;
    let mut side = SideClearance::default();
    for (mount, r) in ir.mounts.iter().zip(&readings.0) {
        let s = if mount.yaw > 0.0 {
            &mut side.left
        } else {
            &mut side.right
        };
        match r {
            IrReading::Range(x) => s.add(mount.x, Some(*x)),
            // Something nearer than the minimum range, how near not known: nothing beyond
            // the side is confirmed there (taken at the minimum range, a post 2 cm off the
            // Jackal's side left a turn toward it 5 cm of room; BARN world 298).
            IrReading::TooNear => s.add(mount.x, Some(0.0)),
            IrReading::NoReturn => s.add(mount.x, None),
            IrReading::Invalid => s.lose(),
        }
    }
    side
}

/// Plan (control rate): the local planner's command toward the goal; a reached goal ends
/// assistance; no progress for the named time is stuck (the chair stops). While looking
/// around, the command is the look-around's turn in place.
#[allow(clippy::too_many_arguments)]
pub fn plan_to_goal(
    config: Res<AssistConfig>,
    sim_config: Res<SimConfig>,
    mut status: ResMut<AssistStatus>,
    mut planner: ResMut<PlannerState>,
    mut look: ResMut<LookState>,
    perception: Res<Perception>,
    clock: Res<SimClock>,
    telemetry: Res<BlendTelemetry>,
    scan: Option<Res<LidarScan>>,
    track: Res<DoorwayTrack>,
    chair: Single<(&ChairPose, &ChairVelocity, &IrReadings), With<Chair>>,
) {
    let m = &mut status.0;
    let (pose, vel, ir) = *chair;
    if m.state() == AssistState::Looking {
        // The planner's command while looking is the turn.
        let half = sim_config.chair.half_extents();
        let (grid, costmap) = (&perception.grid, &perception.costmap);
        let step = match look.look.as_mut() {
            // Not at rest (the button pressed while driving): stop first, and begin the look
            // where the chair comes to rest — the footprint it stands on is what the sweep
            // check takes as free. Turning at once, the chair rolled on while it turned.
            Some(l) if vel.0.v.abs() > MOVING_SPEED => {
                *l = LookAround::new(pose.0);
                LookStep::Turn(0.0)
            }
            Some(l) => {
                l.watch(clock.time(), pose.0.theta, &config.look);
                let stood = l.start();
                let side = side_clearance(&sim_config.ir, ir);
                let unknown = &config.planner.unknown_sweep;
                let view = IrView {
                    side: &side,
                    pose: pose.0,
                    half_width: sim_config.chair.width * 0.5,
                    margin: unknown.ir_margin_m,
                };
                // A sweep the side IR must confirm is made at the planner's creep rate.
                let creep = std::cell::Cell::new(false);
                let step = l.step(
                    pose.0.theta,
                    |from, to| {
                        let check = sweep_check(
                            grid,
                            costmap,
                            half,
                            pose.0.position(),
                            from,
                            to,
                            stood,
                            &config.look,
                            unknown.enabled.then_some(view),
                        );
                        creep.set(check == Sweep::IrConfirmed);
                        check
                    },
                    &config.look,
                );
                match step {
                    LookStep::Turn(w) if creep.get() => LookStep::Turn(
                        w.clamp(-unknown.creep_angular_speed, unknown.creep_angular_speed),
                    ),
                    other => other,
                }
            }
            // Over (its outcome kept): stopped until Detect reports "no doorway".
            None => LookStep::Turn(0.0),
        };
        let omega = match step {
            LookStep::Turn(w) => w,
            LookStep::Finished(outcome) => {
                look.look = None;
                look.outcome = Some(outcome);
                look.ended_at = Some(pose.0.position());
                0.0
            }
        };
        planner.plan = Some(PlanOutput {
            v: 0.0,
            omega,
            status: PlannerStatus::Driving,
        });
        return;
    }
    if m.state() != AssistState::Active {
        return;
    }
    let Some(goal) = m.goal() else { return };
    let p = &mut *planner;
    p.planner
        .set_side_clearance(side_clearance(&sim_config.ir, ir));
    let lidar = &sim_config.perception.lidar;
    let mut points = match &scan {
        Some(s) if lidar.points => s.points.clone(),
        _ => Vec::new(),
    };
    // The tracked doorway's jambs, as the monitor holds them: planned around, not only
    // stopped at (the monitor alone stopped the planner's turns through side doors). The
    // guard's rows are not given to the planner: planning around them too, the planner
    // found no way forward once a stress user had turned the chair in the doorway, and
    // the guard, refusing the blend, handed over a standing planner (guarded stress runs:
    // 253 successes of 600 against 352 without rows; see `GuardParams::jamb_depth_m`).
    let mp = &config.monitor_params;
    if config.monitor {
        points.extend(tracked_jamb_points(
            &config,
            &track,
            mp.jamb_depth_m,
            mp.jamb_spacing_m,
        ));
    }
    p.planner.set_scan_points(points);
    let velocity = (vel.0.v, vel.0.omega);
    let target = match p.adapted {
        Some((tracked, adapted)) if tracked == goal => adapted,
        _ => goal,
    };
    let mut out = p
        .planner
        .plan(&perception.costmap, pose.0, velocity, target);
    if out.status == PlannerStatus::InvalidGoal {
        // The goal past the door is infeasible (e.g. in a narrow hallway's far-wall
        // inflation): the farthest feasible pose nearer the door, reported as adapted.
        p.adapted = None;
        for (back, candidate) in config.tracker.goal.fallbacks(goal) {
            let o = p
                .planner
                .plan(&perception.costmap, pose.0, velocity, candidate);
            if o.status != PlannerStatus::InvalidGoal {
                out = o;
                p.adapted = Some((goal, candidate));
                m.step(AssistEvent::Note(AssistReason::GoalAdapted {
                    past_door_m: config.goal_distance() - back,
                }));
                break;
            }
        }
    }
    if out.status == PlannerStatus::GoalReached {
        m.step(AssistEvent::GoalReached { t: clock.time() });
        p.progress.reset();
        p.backups.reset();
    } else {
        let planned = match p.adapted {
            Some((tracked, adapted)) if tracked == goal => adapted,
            _ => goal,
        };
        let planner_ref = &p.planner;
        // The user's authority moving the chair in a blend is not being stuck.
        let moving = vel.0.v.abs() > MOVING_SPEED || vel.0.omega.abs() > MOVING_TURN_RATE;
        // Before "stuck", back up (and hold the mark: reversing is the recovery's doing);
        // farther where the chair stands across the tracked doorway's wall.
        let across = track.last_doorway.is_some_and(|d| {
            crate::assist::progress::straddles_doorway(
                pose.0,
                sim_config.chair.half_extents(),
                &d,
                crate::assist::progress::STRADDLE_REACH_M,
            )
        });
        let stuck = if across {
            StuckParams {
                backup_distance_m: config.stuck.doorway_backup_distance_m,
                ..config.stuck
            }
        } else {
            config.stuck
        };
        let reverse = p.backups.step(
            pose.0,
            p.progress.stalled_s(clock.time()),
            !moving,
            &stuck,
            |d| planner_ref.reverse_is_clear(&perception.costmap, pose.0, d),
        );
        if let Some(v_target) = reverse {
            p.progress.hold(clock.time(), pose.0);
            let (chair, dt) = (&sim_config.chair, config.planner.control_period());
            out = PlanOutput {
                v: approach(
                    vel.0.v,
                    v_target,
                    chair.max_linear_accel,
                    chair.max_linear_decel,
                    dt,
                ),
                omega: approach(
                    vel.0.omega,
                    0.0,
                    chair.max_angular_accel,
                    chair.max_angular_accel,
                    dt,
                ),
                status: PlannerStatus::Driving,
            };
        } else if telemetry.driver != Driver::Planner && moving {
            p.progress.hold(clock.time(), pose.0);
        } else if p.progress.update(
            clock.time(),
            pose.0,
            planned,
            |x| planner_ref.cost_to_go(x),
            &config.stuck,
        ) {
            m.step(AssistEvent::Stuck(AssistReason::Stuck {
                after_s: config.stuck.after_s,
                planner: format!("{:?}", out.status),
            }));
            out = PlanOutput {
                v: 0.0,
                omega: 0.0,
                status: out.status,
            };
        }
    }
    p.plan = Some(out);
}

/// Blend (control rate): the drive command by [`arbitrate`], then the safety guard, then
/// (while assistance is requested) the collision monitor; a stuck assistance stops the
/// chair.
#[allow(clippy::too_many_arguments)]
pub fn blend_commands(
    mut telemetry: ResMut<BlendTelemetry>,
    mut guard: ResMut<Guard>,
    mut monitor: ResMut<Monitor>,
    collisions: Option<Res<Collisions>>,
    status: Res<AssistStatus>,
    planner: Res<PlannerState>,
    config: Res<AssistConfig>,
    sim_config: Res<SimConfig>,
    features: Res<SensedFeatures>,
    cmd: Res<UserCommand>,
    perception: Option<Res<Perception>>,
    scan: Option<Res<LidarScan>>,
    track: Res<DoorwayTrack>,
    chair: Single<(&ChairPose, &ChairVelocity, &IrReadings, &mut DriveCommand), With<Chair>>,
) {
    let (pose, vel, ir, mut drive) = chair.into_inner();
    let chair_params: &ChairParams = &sim_config.chair;
    let arb = arbitrate(&ArbiterInputs {
        user: cmd.is_usable().then(|| Twist::new(cmd.v, cmd.omega)),
        plan: planner
            .plan
            .filter(|_| matches!(status.0.state(), AssistState::Active | AssistState::Looking)),
        manoeuvre: status.0.state() == AssistState::Looking || planner.backups.is_active(),
        mode: config.mode,
        params: &config.blend,
        model: config.model.as_deref(),
        features: features.0,
        speed: vel.0.v,
        max_speed: chair_params.max_forward_speed,
    });
    let t = &mut *telemetry;
    t.blend = arb.blend;
    t.driver = arb.driver;
    if let Some(sigma) = arb.sigma {
        t.sigma = sigma;
    }
    if let Some(planner_cmd) = arb.planner {
        t.guarded = false;
        if config.guard && t.blend.command != planner_cmd {
            // The tracked doorway's jambs, while assistance holds its goal.
            let gp = &config.guard_params;
            let jambs = match status.0.goal() {
                Some(_) => tracked_jamb_points(&config, &track, gp.jamb_depth_m, gp.jamb_spacing_m),
                None => Vec::new(),
            };
            let verdict = match &perception {
                Some(p) => guard.0.check(
                    &p.costmap,
                    chair_params.half_extents(),
                    pose.0,
                    t.blend.command,
                    &jambs,
                ),
                None => GuardVerdict::Unsafe { after_s: 0.0 },
            };
            if !verdict.is_safe() {
                t.guarded = true;
                t.guard_count += 1;
                t.driver = Driver::Planner;
                t.blend = BlendOutput {
                    command: planner_cmd,
                    beta: 0.0,
                    ..t.blend
                };
            }
        }
    }
    if status.0.state() == AssistState::Stuck && cmd.assist {
        // Stuck: stopped until the button is released, never pushing on.
        t.driver = Driver::Planner;
        t.blend = BlendOutput {
            command: Twist::ZERO,
            beta: 0.0,
            ..t.blend
        };
    }
    t.monitor = MonitorAction::Pass;
    if config.monitor && cmd.assist {
        let ir_hits: Vec<Option<(Vec2, Vec2)>> =
            ir.0.iter()
                .enumerate()
                .map(|(i, r)| {
                    let range = match r {
                        crate::sensors::ir::IrReading::Range(x) => *x,
                        crate::sensors::ir::IrReading::TooNear => sim_config.ir.min_range,
                        _ => return None,
                    };
                    let (origin, dir) = sim_config.ir.ray(i, pose.0);
                    Some((origin, origin + dir * range))
                })
                .collect();
        let ir_points: Vec<Vec2> = ir_hits.iter().flatten().map(|&(_, h)| h).collect();
        let mp = &config.monitor_params;
        let ir_wall_points = crate::assist::monitor::ir_wall_points(
            &sim_config.ir.mounts,
            &ir_hits,
            mp.ir_join_max_angle_deg,
            mp.ir_join_tolerance_m,
            mp.ir_wall_half_m,
        );
        let lidar = &sim_config.perception.lidar;
        let scan_points: &[Vec2] = match &scan {
            Some(s) if lidar.points => &s.points,
            _ => &[],
        };
        // The tracked doorway's jambs, while assistance holds its goal.
        let jamb_points = match status.0.goal() {
            Some(_) => tracked_jamb_points(&config, &track, mp.jamb_depth_m, mp.jamb_spacing_m),
            None => Vec::new(),
        };
        let action = monitor.0.check(
            &MonitorInputs {
                costmap: perception.as_ref().map(|p| &p.costmap),
                ir_points: &ir_points,
                ir_wall_points: &ir_wall_points,
                scan_points,
                jamb_points: &jamb_points,
                half_extents: chair_params.half_extents(),
                pose: pose.0,
                touching: collisions.is_some_and(|c| !c.touching.is_empty()),
            },
            t.blend.command,
        );
        match action {
            MonitorAction::Pass => {}
            MonitorAction::Slow { .. } => t.monitor_slowed += 1,
            MonitorAction::Stop { .. } => t.monitor_stopped += 1,
        }
        t.monitor = action;
        t.blend.command = action.apply(t.blend.command);
    }
    drive.0 = t.blend.command;
}

/// A read-only view of assistance for front ends and the evaluation.
#[derive(Debug, Clone, Copy)]
pub struct AssistanceView<'a> {
    pub config: &'a AssistConfig,
    pub state: AssistState,
    /// The goal pose in the world frame, while there is one.
    pub goal: Option<Pose2>,
    /// The planner's latest output.
    pub plan: Option<PlanOutput>,
    /// The blender's latest output.
    pub blend: BlendOutput,
    /// GMR's (σ_l, σ_r) at the latest blended control tick.
    pub sigma: (f32, f32),
    /// When the goal was reached, s.
    pub reached_at: Option<f32>,
    /// Why there is no goal (or why it is held).
    pub reason: Option<&'a AssistReason>,
    /// Whether the safety guard overrode the latest blend.
    pub guarded: bool,
    /// Control ticks on which the guard overrode the blend.
    pub guard_count: u32,
    /// Who drove at the latest control tick.
    pub driver: Driver,
    /// What the collision monitor did at the latest control tick.
    pub monitor: MonitorAction,
    /// Control ticks on which the monitor slowed / stopped the chair.
    pub monitor_slowed: u32,
    pub monitor_stopped: u32,
    /// The tracked doorway (world frame).
    pub tracker: &'a DoorwayTracker,
    /// The latest detection attempt's result (chair frame).
    pub last_detection_result: Option<&'a DetectionResult>,
    /// The last doorway the tracker held (world frame).
    pub last_doorway: Option<Doorway>,
    /// Whether the back-up before "stuck" is under way
    /// ([`crate::assist::progress::BackUps`]).
    pub backing_up: bool,
}

impl Sim {
    /// The assistance state.
    pub fn assistance(&self) -> AssistanceView<'_> {
        let w = &self.world;
        let m = &w.resource::<AssistStatus>().0;
        let track = w.resource::<DoorwayTrack>();
        let planner = w.resource::<PlannerState>();
        let tel = w.resource::<BlendTelemetry>();
        AssistanceView {
            config: w.resource::<AssistConfig>(),
            state: m.state(),
            goal: m.goal(),
            plan: planner.plan,
            blend: tel.blend,
            sigma: tel.sigma,
            reached_at: m.reached_at(),
            reason: m.reason(),
            guarded: tel.guarded,
            guard_count: tel.guard_count,
            driver: tel.driver,
            monitor: tel.monitor,
            monitor_slowed: tel.monitor_slowed,
            monitor_stopped: tel.monitor_stopped,
            tracker: &track.tracker,
            last_detection_result: track.last_result.as_ref(),
            last_doorway: track.last_doorway,
            backing_up: planner.backups.is_active(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::ir::{IrParams, IrReading};

    /// A "too near" side reading (something within the IR's 0.1 m minimum range, how near
    /// not known) confirms nothing beyond the chair's side there; a range confirms up to it.
    #[test]
    fn a_too_near_side_reading_confirms_nothing_beyond_the_side() {
        let ir = IrParams::default();
        let half_width = 0.325;
        let reading = |front_left: IrReading| {
            let mut r = vec![IrReading::NoReturn; ir.mounts.len()];
            r[0] = front_left;
            side_clearance(&ir, &IrReadings(r))
        };
        assert!(
            ir.mounts[0].yaw > 0.0 && ir.mounts[0].x > 0.0,
            "the left front beam"
        );
        let x = ir.mounts[0].x;
        // 3 cm beyond the side, with a 2 cm margin.
        let (y, margin) = (half_width + 0.03, 0.02);
        assert!(reading(IrReading::Range(0.3)).admits(x, y, half_width, margin));
        assert!(!reading(IrReading::TooNear).admits(x, y, half_width, margin));
        assert!(!reading(IrReading::Invalid).admits(x, y, half_width, margin));
        // Inside the side, nothing needs confirming.
        assert!(reading(IrReading::TooNear).admits(x, half_width - 0.05, half_width, margin));
    }
}
