//! One evaluation episode: a scene, a start pose, a blender and a user model, run headless
//! until the goal is reached, the chair is stuck (assistance's `Stuck` state), or time runs
//! out; then its metrics. Collisions are counted over the whole episode, each attributed
//! to the assistance state and the driver (user, planner, blend) at the tick it began;
//! an episode that fails is classified ([`Failure`]).

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::summary::{RunSummary, goal_reached};
use crate::assist::Driver;
use crate::blend::BlendMode;
use crate::chair::ChairParams;
use crate::geom::{Pose2, sampled_clearance};
use crate::input::UserSpec;
use crate::record::RunLog;
use crate::scene::{Scene, TaskPhase};
use crate::sim::{AssistConfig, AssistState, Sim, SimConfig};

/// Clearance a start pose keeps from everything, m.
const START_CLEARANCE: f32 = 0.15;

/// Episode limits and metric definitions: a section of the parameters file
/// (`evaluation`), defined there so the file can hold it.
pub use crate::config::EpisodeParams;

/// Why an episode did not succeed (the `failure` column; empty on success).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Failure {
    /// Assistance never had a doorway goal (none in the scene, or not detected).
    NoDoorway,
    /// Stuck while the planner found no path or no feasible goal (`NoPath`, `InvalidGoal`).
    NoPath,
    /// Stuck otherwise: no progress toward the goal (no feasible trajectory, or blocked).
    Stuck,
    /// The goal was reached, with a collision on the way.
    Collision,
    /// Time ran out (or the run could not start).
    Timeout,
}

impl Failure {
    /// The class's name in reports (`no-doorway`, `no-path`, `stuck`, `collision`, `timeout`).
    pub fn name(self) -> &'static str {
        match self {
            Failure::NoDoorway => "no-doorway",
            Failure::NoPath => "no-path",
            Failure::Stuck => "stuck",
            Failure::Collision => "collision",
            Failure::Timeout => "timeout",
        }
    }

    /// The class of an episode's outcome; `None` on success.
    pub fn classify(
        success: bool,
        reached: bool,
        doorway_found: bool,
        state: AssistState,
        planner: Option<crate::planner::PlannerStatus>,
    ) -> Option<Self> {
        use crate::planner::PlannerStatus as P;
        Some(if success {
            return None;
        } else if reached {
            Failure::Collision
        } else if !doorway_found {
            Failure::NoDoorway
        } else if state == AssistState::Stuck {
            match planner {
                Some(P::NoPath | P::InvalidGoal) => Failure::NoPath,
                _ => Failure::Stuck,
            }
        } else {
            Failure::Timeout
        })
    }
}

/// One row of `metrics.csv` (read back by `evaluate merge` from the shards' files).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EpisodeMetrics {
    /// The episode's id (12 hex digits, `eval::identity`): `evaluate --only ID` with the
    /// campaign's flags re-runs it and prints this row. Empty outside a campaign.
    pub episode: String,
    /// The campaign's set the episode belongs to (`main`, `c1`, `product`, `tune`, `judge`,
    /// `curve`; empty outside a campaign).
    pub set: String,
    /// The set's parameter: the σ multiplier or gain (`tune`, `judge`), the demonstrations
    /// per scene (`curve`); empty otherwise.
    pub param: Option<f32>,
    /// Whether the safety guard was on.
    pub guard: bool,
    /// Whether the collision monitor was on.
    pub monitor: bool,
    /// The scene's name.
    pub scene: String,
    /// The blender's name.
    pub blend: String,
    /// The user's name.
    pub user: String,
    /// The start pose's index among its set's starts (main, c1 and product share theirs;
    /// tune, judge and curve each have their own: see `eval::identity`).
    pub start: usize,
    /// The start pose (so `run --pose x,y,θ --seed S` reproduces the episode).
    pub start_x: f32,
    /// The start pose's y, m.
    pub start_y: f32,
    /// The start pose's heading, degrees.
    pub start_theta_deg: f32,
    /// The episode's seed.
    pub seed: u64,
    /// Reached the goal without a collision.
    pub success: bool,
    /// Reached the goal (collisions or not).
    pub reached_goal: bool,
    /// Whether assistance ever had a doorway goal (false: the detector never found the door,
    /// and the user drove alone).
    pub doorway_found: bool,
    /// Why the episode failed (empty on success).
    pub failure: Option<Failure>,
    /// Collisions (starts of contact) over the whole episode.
    pub collisions: usize,
    /// Collisions that began while assistance was active (blending running).
    pub collisions_assisted: usize,
    /// Collisions that began while the user drove alone (assistance off, no doorway,
    /// reached).
    pub collisions_user: usize,
    /// … while the planner drove alone (the `planner` blender, the guard's override).
    pub collisions_planner: usize,
    /// … while a blend of the two drove.
    pub collisions_blend: usize,
    /// Every collision as `t state driver` (s, assistance state, driver), `;`-separated.
    pub collision_detail: String,
    /// Control ticks on which the collision monitor slowed / stopped the chair.
    pub monitor_slowed: u32,
    pub monitor_stopped: u32,
    /// The smallest clearance on the way, m.
    pub min_clearance_m: f32,
    /// Time to the goal, or the time the episode ran.
    pub time_s: f32,
    /// Distance driven, m.
    pub path_length_m: f32,
    /// RMS angular jerk of the executed command, rad/s³ (smoothness).
    pub jerk: f32,
    /// Mean β over the control ticks with assistance active.
    pub mean_beta: f32,
    /// Mean of |ω_exec − ω_P| / |ω_H − ω_P| over ticks where the user disagrees with the
    /// planner (1 = the user's ω is executed, 0 = the planner's). Empty when never disagreeing.
    pub authority: Option<f32>,
    /// `authority` during the approach.
    pub authority_approach: Option<f32>,
    /// `authority` during the entry.
    pub authority_entry: Option<f32>,
    /// `authority` during the exit.
    pub authority_exit: Option<f32>,
    /// Empty when the episode ran; else why it failed to run.
    pub error: String,
}

impl EpisodeMetrics {
    /// A row with no episode behind it (names empty, counts zero, authorities empty).
    pub fn empty() -> Self {
        Self {
            episode: String::new(),
            set: String::new(),
            param: None,
            guard: false,
            monitor: false,
            scene: String::new(),
            blend: String::new(),
            user: String::new(),
            start: 0,
            start_x: 0.0,
            start_y: 0.0,
            start_theta_deg: 0.0,
            seed: 0,
            success: false,
            reached_goal: false,
            doorway_found: false,
            failure: None,
            collisions: 0,
            collisions_assisted: 0,
            collisions_user: 0,
            collisions_planner: 0,
            collisions_blend: 0,
            collision_detail: String::new(),
            monitor_slowed: 0,
            monitor_stopped: 0,
            min_clearance_m: 0.0,
            time_s: 0.0,
            path_length_m: 0.0,
            jerk: 0.0,
            mean_beta: 0.0,
            authority: None,
            authority_approach: None,
            authority_entry: None,
            authority_exit: None,
            error: String::new(),
        }
    }
}

/// The per-tick trace of an episode, for plots.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// Time of each control tick, s.
    pub t: Vec<f32>,
    /// The user's ω, rad/s.
    pub user_omega: Vec<f32>,
    /// The executed ω, rad/s.
    pub exec_omega: Vec<f32>,
    /// The planner's ω (NaN without a plan), rad/s.
    pub planner_omega: Vec<f32>,
    /// β while assistance is active (NaN otherwise).
    pub beta: Vec<f32>,
    /// The traversal phase, where the scene has a doorway.
    pub phase: Vec<Option<TaskPhase>>,
}

/// What to run.
#[derive(Debug, Clone)]
pub struct EpisodeSpec {
    /// The scene.
    pub scene: Arc<Scene>,
    /// The start pose's index (for the metrics row).
    pub start_index: usize,
    /// The start pose.
    pub start: Pose2,
    /// The blender.
    pub blend: BlendMode,
    /// The user.
    pub user: UserSpec,
    /// The episode's seed (noise and the user's randomness).
    pub seed: u64,
    /// The assistance configuration (its mode is `blend`).
    pub assist: AssistConfig,
    /// Every other parameter of the run: chair, rates, sensors, perception, the user
    /// models (`blendchair::config`). Its `assist` section is not read: `assist` is the
    /// episode's assistance, parameters included.
    pub config: Arc<crate::config::Config>,
}

/// Runs one episode; a configuration error becomes a failed row, not a panic.
pub fn run_episode(spec: &EpisodeSpec, p: &EpisodeParams) -> (EpisodeMetrics, Trace) {
    run_episode_observed(spec, p, &mut |_| {})
}

/// [`run_episode`], calling `observe` with the world after every tick (front ends use it to
/// render frames; it must only read).
pub fn run_episode_observed(
    spec: &EpisodeSpec,
    p: &EpisodeParams,
    observe: &mut dyn FnMut(&Sim),
) -> (EpisodeMetrics, Trace) {
    let (m, trace, _) = run(spec, p, observe, false, None);
    (m, trace)
}

/// Where an episode with a given goal ends, reached: the chair's centre within `radius` of
/// `at` (BARN's rule, [`crate::eval::barn`]), whoever drives — the `user` blender runs no
/// planner, so its assistance never reports the goal reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrival {
    /// The goal's position, world frame, m.
    pub at: glam::Vec2,
    /// How near counts as arrived, m.
    pub radius: f32,
}

/// [`run_episode`] that also ends, reached, on `arrival` (as well as on the assistance's
/// own goal reached).
pub fn run_episode_to(spec: &EpisodeSpec, p: &EpisodeParams, arrival: Arrival) -> EpisodeMetrics {
    run(spec, p, &mut |_| {}, false, Some(arrival)).0
}

/// [`run_episode_observed`], also returning the per-tick log (what `run --log` writes; empty
/// when the episode failed to run).
pub fn run_episode_logged(
    spec: &EpisodeSpec,
    p: &EpisodeParams,
    observe: &mut dyn FnMut(&Sim),
) -> (EpisodeMetrics, Trace, RunLog) {
    let (m, trace, log) = run(spec, p, observe, true, None);
    (m, trace, log.unwrap_or_default())
}

fn run(
    spec: &EpisodeSpec,
    p: &EpisodeParams,
    observe: &mut dyn FnMut(&Sim),
    keep_log: bool,
    arrival: Option<Arrival>,
) -> (EpisodeMetrics, Trace, Option<RunLog>) {
    let mut m = EpisodeMetrics {
        guard: spec.assist.guard,
        monitor: spec.assist.monitor,
        scene: spec.scene.name().to_string(),
        blend: spec.blend.name().to_string(),
        user: spec.user.name(),
        start: spec.start_index,
        start_x: spec.start.x,
        start_y: spec.start.y,
        start_theta_deg: spec.start.theta.to_degrees(),
        seed: spec.seed,
        ..EpisodeMetrics::empty()
    };
    let config = SimConfig {
        seed: spec.seed,
        start: Some(spec.start),
        log: true,
        assist: AssistConfig {
            mode: spec.blend,
            ..spec.assist.clone()
        },
        ..spec.config.sim_config()
    };
    let user = match spec.user.clone().with_seed(spec.seed).build_with(
        &config.chair,
        config.rates.control_hz,
        &spec.config.users,
    ) {
        Ok(u) => u,
        Err(e) => {
            m.error = e.to_string();
            return (m, Trace::default(), None);
        }
    };
    let mut sim = match Sim::new(spec.scene.clone(), config, user) {
        Ok(s) => s,
        Err(e) => {
            m.error = e.to_string();
            return (m, Trace::default(), None);
        }
    };
    // The episode ends the tick the goal is reached (assistance then hands back to the user)
    // or the chair is stuck (it stays stopped until the button is released), or on the
    // arrival given.
    let arrived =
        |sim: &Sim| arrival.is_some_and(|a| sim.pose().position().distance(a.at) <= a.radius);
    while sim.time() < p.timeout
        && !goal_reached(&sim)
        && !arrived(&sim)
        && sim.assistance().state != AssistState::Stuck
    {
        sim.step();
        observe(&sim);
    }
    let summary = RunSummary::from_sim(&sim);
    let arrived = arrived(&sim);
    m.reached_goal = summary.reached_goal() || arrived;
    m.collisions = summary.collisions.len();
    m.success = m.reached_goal && m.collisions == 0;
    m.time_s = if arrived && !summary.reached_goal() {
        sim.time()
    } else {
        summary.time_s()
    };
    m.min_clearance_m = summary.min_clearance_m;
    m.path_length_m = summary.distance_m;
    let truth = spec.scene.truth;
    let length = sim.config().chair.length;
    let log = sim.run_log();
    let mut trace = Trace::default();
    let (mut betas, mut auth_all) = (Vec::new(), Vec::new());
    let mut auth_phase: [Vec<f32>; 3] = Default::default();
    let mut last: Option<(f32, f32, f32)> = None; // (t, ω, dω/dt)
    let mut jerk_sq = Vec::new();
    let mut last_collisions = 0;
    let mut detail = Vec::new();
    for r in &log.rows {
        if r.collisions > last_collisions {
            let n = (r.collisions - last_collisions) as usize;
            if r.assist_state == AssistState::Active {
                m.collisions_assisted += n;
            }
            match r.driver {
                Driver::User => m.collisions_user += n,
                Driver::Planner => m.collisions_planner += n,
                Driver::Blend => m.collisions_blend += n,
            }
            detail.push(format!(
                "{:.2} {} {}",
                r.t,
                r.assist_state.name(),
                r.driver.name()
            ));
        }
        last_collisions = r.collisions;
        m.doorway_found |= matches!(
            r.assist_state,
            AssistState::Active | AssistState::Reached | AssistState::Stuck
        );
    }
    m.collision_detail = detail.join("; ");
    let view = sim.assistance();
    m.monitor_slowed = view.monitor_slowed;
    m.monitor_stopped = view.monitor_stopped;
    m.failure = Failure::classify(
        m.success,
        m.reached_goal,
        m.doorway_found,
        summary.assistance.state,
        summary.assistance.planner_status,
    );
    for r in log
        .rows
        .iter()
        .filter(|r| ((r.t * 20.0).round() - r.t * 20.0).abs() < 1e-3)
    {
        let phase = truth.map(|d| d.phase(glam::Vec2::new(r.x, r.y), length));
        let active = r.assist_state == AssistState::Active;
        if let (Some(pw), true) = (r.planner_omega, active) {
            betas.push(r.beta);
            let dis = (r.user_omega - pw).abs();
            if dis > p.disagreement {
                let a = ((r.cmd_omega - pw).abs() / dis).min(1.0);
                auth_all.push(a);
                if let Some(ph) = phase {
                    auth_phase[ph as usize].push(a);
                }
            }
        }
        if let Some((t0, w0, dw0)) = last {
            let dt = r.t - t0;
            if dt > 0.0 {
                let dw = (r.cmd_omega - w0) / dt;
                jerk_sq.push(((dw - dw0) / dt).powi(2));
                last = Some((r.t, r.cmd_omega, dw));
            }
        } else {
            last = Some((r.t, r.cmd_omega, 0.0));
        }
        trace.t.push(r.t);
        trace.user_omega.push(r.user_omega);
        trace.exec_omega.push(r.cmd_omega);
        trace
            .planner_omega
            .push(r.planner_omega.unwrap_or(f32::NAN));
        trace.beta.push(if active { r.beta } else { f32::NAN });
        trace.phase.push(phase);
    }
    let mean = |v: &[f32]| {
        if v.is_empty() {
            None
        } else {
            Some(v.iter().sum::<f32>() / v.len() as f32)
        }
    };
    m.mean_beta = mean(&betas).unwrap_or(f32::NAN);
    m.authority = mean(&auth_all);
    m.authority_approach = mean(&auth_phase[0]);
    m.authority_entry = mean(&auth_phase[1]);
    m.authority_exit = mean(&auth_phase[2]);
    m.jerk = mean(&jerk_sq).map(f32::sqrt).unwrap_or(0.0);
    (m, trace, keep_log.then(|| log.clone()))
}

/// [`start_poses_for`] the default chair.
pub fn start_poses(scene: &Scene, n: usize, seed: u64) -> Vec<Pose2> {
    start_poses_for(scene, &ChairParams::default(), n, seed)
}

/// How far a campaign's start poses are moved from the scene's own start along its heading
/// (either way), m.
pub const START_JITTER_FORWARD_M: f32 = 0.6;
/// …sideways (either way), m.
pub const START_JITTER_LATERAL_M: f32 = 0.5;
/// …and turned (either way), degrees.
pub const START_JITTER_TURN_DEG: f32 = 30.0;

/// `n` start poses around the scene's own start — moved up to [`START_JITTER_FORWARD_M`]
/// along its heading, [`START_JITTER_LATERAL_M`] sideways and turned up to
/// [`START_JITTER_TURN_DEG`] — each clear of the scene for `chair` (sampled clearance over
/// 0.15 m) and, where the scene has a target doorway, on the same side of it as the scene's
/// start (so a start never lands behind a wall, outside the building); deterministic in
/// `seed`. The scene's start is where its author (or the generator) put the chair, so this
/// works for any layout, not only a door straight ahead.
pub fn start_poses_for(scene: &Scene, chair: &ChairParams, n: usize, seed: u64) -> Vec<Pose2> {
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x0057_A275);
    let mut out = Vec::new();
    let mut tries = 0;
    while out.len() < n && tries < 10_000 {
        tries += 1;
        if let Some(pose) = start_candidate(scene, chair, &mut rng) {
            out.push(pose);
        }
    }
    while out.len() < n {
        out.push(scene.start);
    }
    out
}

/// Candidates [`start_pose_for`] draws before it falls back to the scene's own start (a
/// scene whose start has no clear pose around it).
pub const START_TRIES_PER_POSE: usize = 1_000;

/// One start pose as [`start_poses_for`] draws them, from its own `seed`: the campaign's
/// start k (`eval::identity::start_seed`), the same whatever else the campaign draws. The
/// scene's own start when [`START_TRIES_PER_POSE`] candidates were all refused.
pub fn start_pose_for(scene: &Scene, chair: &ChairParams, seed: u64) -> Pose2 {
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..START_TRIES_PER_POSE)
        .find_map(|_| start_candidate(scene, chair, &mut rng))
        .unwrap_or(scene.start)
}

/// One jittered candidate around the scene's start; `None` when it is not clear or lies on
/// the other side of the target doorway.
fn start_candidate(
    scene: &Scene,
    chair: &ChairParams,
    rng: &mut rand_chacha::ChaCha8Rng,
) -> Option<Pose2> {
    use rand::Rng;
    let base = scene.start;
    let fwd = rng.random_range(-START_JITTER_FORWARD_M..START_JITTER_FORWARD_M);
    let lateral = rng.random_range(-START_JITTER_LATERAL_M..START_JITTER_LATERAL_M);
    let turn = rng
        .random_range(-START_JITTER_TURN_DEG..START_JITTER_TURN_DEG)
        .to_radians();
    let p = base.position() + base.forward() * fwd + base.forward().perp() * lateral;
    let pose = Pose2::new(p.x, p.y, base.theta + turn);
    if let Some(d) = scene.truth
        && d.signed_distance(p).signum() != d.signed_distance(base.position()).signum()
    {
        return None;
    }
    let clearance = sampled_clearance(&chair.footprint_corners(), pose, |p| {
        scene.nearest_solid_distance(p, 0.0, chair.height)
    });
    (clearance > START_CLEARANCE).then_some(pose)
}
