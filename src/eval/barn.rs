//! The BARN benchmark (Benchmark Autonomous Robot Navigation, Perille et al. 2020; the BARN
//! Challenge's `run.py`) as a protocol: each Gazebo world imported ([`crate::scene::gazebo`]),
//! the planner alone driving from the protocol's start to its goal, every run classified
//! succeeded, collided or timed out, and BARN's metric computed from the world's reference
//! path.
//!
//! The protocol, as the shared copy's README states `run.py` ([`BarnProtocol`]): start
//! (x, y, yaw) = (−2, 3, 1.57 rad), goal = start + (0, 10) m; success when the robot's centre
//! is within 1 m of the goal with no collision before 100 s of simulated time. The metric of
//! a run is `success × OT / clip(AT, 2·OT, 8·OT)` with OT = reference path length / 2 m/s and
//! AT the time taken (from the start of the run); releases before 2023 clipped at 4·OT
//! instead, and both are reported, labelled ([`metric`]).
//!
//! What differs from BARN here, and is said with every result: the robot senses with this
//! project's Kinect-like depth camera and side IR sensors (the Jackal preset adds its 270°
//! laser scan, checked as points rather than fused into the costmap); the
//! planner is this project's dynamic-window planner on its own costmap, not move_base's
//! DWA; physics is rapier2d in the plane, not Gazebo's ODE.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec2;
use rayon::prelude::*;

use crate::blend::BlendMode;
use crate::config::Config;
use crate::error::InputError;
use crate::eval::episode::{Arrival, EpisodeMetrics, EpisodeSpec, Failure, run_episode_to};
use crate::eval::stats::{Interval, mean_ci, proportion_ci};
use crate::geom::Pose2;
use crate::input::UserSpec;
use crate::scene::{Footprint, Scene, SolidKind, StartPose, gazebo};
use crate::sim::{AssistConfig, DoorwaySource, Sim, SimConfig};

/// The protocol's numbers (BARN's `run.py`, as `../shared/barn/README.md` states them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BarnProtocol {
    /// Start pose in the world frame: x, y (m), yaw (rad).
    pub start: (f32, f32, f32),
    /// The goal relative to the start, m.
    pub goal_offset: (f32, f32),
    /// Success radius around the goal, m.
    pub goal_radius: f32,
    /// Longest run, s of simulated time.
    pub timeout_s: f32,
    /// The speed that defines the optimal time OT = path length / speed, m/s.
    pub optimal_speed: f32,
    /// The reference path's grid: cell size, m, and the world position of cell (0, 0)
    /// (x = c·cell + x0, y = r·cell + y0).
    pub cell_m: f64,
    pub cell_origin: (f64, f64),
}

impl Default for BarnProtocol {
    fn default() -> Self {
        Self {
            start: (-2.0, 3.0, 1.57),
            goal_offset: (0.0, 10.0),
            goal_radius: 1.0,
            timeout_s: 100.0,
            optimal_speed: 2.0,
            cell_m: 0.15,
            cell_origin: (-4.575, 5.075),
        }
    }
}

impl BarnProtocol {
    /// The start as a scene's start pose (degrees).
    pub fn start_pose(&self) -> StartPose {
        StartPose {
            x: self.start.0,
            y: self.start.1,
            theta_deg: self.start.2.to_degrees(),
        }
    }

    /// The goal position in the world frame.
    pub fn goal(&self) -> Vec2 {
        Vec2::new(
            self.start.0 + self.goal_offset.0,
            self.start.1 + self.goal_offset.1,
        )
    }

    /// The reference path in the world frame: the start, each cell's centre, the goal.
    pub fn path_points(&self, cells: &[(i64, i64)]) -> Vec<Vec2> {
        let mut pts = vec![Vec2::new(self.start.0, self.start.1)];
        pts.extend(cells.iter().map(|&(c, r)| {
            Vec2::new(
                (c as f64 * self.cell_m + self.cell_origin.0) as f32,
                (r as f64 * self.cell_m + self.cell_origin.1) as f32,
            )
        }));
        pts.push(self.goal());
        pts
    }

    /// The reference path's length, m (`run.py`: the sum of its segments).
    pub fn path_length(&self, cells: &[(i64, i64)]) -> f64 {
        let pts = self.path_points(cells);
        pts.windows(2).map(|w| f64::from(w[0].distance(w[1]))).sum()
    }
}

/// BARN's metric of one run: `success × OT / clip(AT, lo·OT, 8·OT)`; `lo` is 2 (the current
/// `run.py`) or 4 (releases before 2023). A run that did not succeed scores 0.
pub fn metric(success: bool, actual_s: f64, optimal_s: f64, lo: f64) -> f64 {
    if !success || optimal_s <= 0.0 {
        return 0.0;
    }
    optimal_s / actual_s.clamp(lo * optimal_s, 8.0 * optimal_s)
}

/// Reads a reference path: NumPy `.npy`, a 2-D array of integers (n, 2), C order.
///
/// A minimal reader rather than a crate: BARN's paths are one dtype and one shape, and the
/// format (a magic string, a version, a header length, a Python-literal header, raw data;
/// numpy's `format.py`) is short to read exactly; anything else — another dtype, Fortran
/// order, a shape that is not (n, 2), a short file — is refused with what was found.
/// Accepted dtypes: little-endian `<i8`, `<i4` and `<i2`; versions 1.0, 2.0 and 3.0.
pub fn read_npy_cells(path: &Path) -> Result<Vec<(i64, i64)>, InputError> {
    let bytes = std::fs::read(path)
        .map_err(|e| InputError::new(path, format!("cannot read the reference path: {e}")))?;
    parse_npy_cells(&bytes).map_err(|m| InputError::new(path, format!("not a BARN path: {m}")))
}

/// [`read_npy_cells`] on bytes.
pub fn parse_npy_cells(bytes: &[u8]) -> Result<Vec<(i64, i64)>, String> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err("no NumPy .npy magic string".into());
    }
    let (header_len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        v => return Err(format!("unsupported .npy version {v}")),
    };
    let header = bytes
        .get(start..start + header_len)
        .ok_or("the header is cut short")?;
    let header = std::str::from_utf8(header).map_err(|_| "the header is not text")?;
    let field = |key: &str| -> Option<&str> {
        let at = header.find(&format!("'{key}'"))? + key.len() + 2;
        Some(header[at..].trim_start().strip_prefix(':')?.trim_start())
    };
    let descr = field("descr").ok_or("no descr in the header")?;
    let width = if descr.starts_with("'<i8'") {
        8
    } else if descr.starts_with("'<i4'") {
        4
    } else if descr.starts_with("'<i2'") {
        2
    } else {
        return Err(format!(
            "dtype {} is not a little-endian integer",
            descr.split(',').next().unwrap_or("")
        ));
    };
    if !field("fortran_order").is_some_and(|f| f.starts_with("False")) {
        return Err("Fortran order is not supported".into());
    }
    let shape = field("shape").ok_or("no shape in the header")?;
    let inner = shape
        .strip_prefix('(')
        .and_then(|s| s.split(')').next())
        .ok_or("a shape that is not a tuple")?;
    let dims: Vec<usize> = inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>().map_err(|_| format!("shape ({inner})")))
        .collect::<Result<_, _>>()?;
    if dims.len() != 2 || dims[1] != 2 {
        return Err(format!("shape ({inner}), expected (n, 2)"));
    }
    let data = &bytes[start + header_len..];
    let n = dims[0];
    if data.len() < n * 2 * width {
        return Err(format!(
            "{} data bytes for shape ({inner}) of {width}-byte integers",
            data.len()
        ));
    }
    let value = |i: usize| -> i64 {
        let b = &data[i * width..(i + 1) * width];
        match width {
            8 => i64::from_le_bytes(b.try_into().expect("8 bytes")),
            4 => i64::from(i32::from_le_bytes(b.try_into().expect("4 bytes"))),
            _ => i64::from(i16::from_le_bytes(b.try_into().expect("2 bytes"))),
        }
    };
    Ok((0..n).map(|i| (value(2 * i), value(2 * i + 1))).collect())
}

/// The narrowest gap along a path, m: at points every `step` m along it, the free width
/// across it (to the nearest solid that spans `[0, height]` on its left plus on its right,
/// each side capped at `cap`), the least of them. A robot whose width exceeds it cannot
/// follow this path (it may still find another).
pub fn narrowest_gap(scene: &Scene, path: &[Vec2], height: f32, step: f32, cap: f32) -> f32 {
    let solids: Vec<_> = scene
        .solids
        .iter()
        .filter(|s| s.overlaps_band(0.0, height))
        .collect();
    let nearest = |p: Vec2| {
        solids
            .iter()
            .map(|s| s.distance_to_point(p))
            .fold(f32::INFINITY, f32::min)
    };
    // Sphere tracing: the nearest solid's distance is a step that cannot overshoot one.
    let free = |p: Vec2, dir: Vec2| {
        let mut t = 0.0f32;
        for _ in 0..256 {
            let d = nearest(p + dir * t);
            if d < 1e-3 || t >= cap {
                break;
            }
            t += d;
        }
        t.min(cap)
    };
    let mut least = f32::INFINITY;
    for w in path.windows(2) {
        let seg = w[1] - w[0];
        let len = seg.length();
        if len < 1e-6 {
            continue;
        }
        let n = seg.perp() / len;
        let k = (len / step).ceil().max(1.0) as usize;
        for i in 0..k {
            let p = w[0] + seg * (i as f32 / k as f32);
            least = least.min(free(p, n) + free(p, -n));
        }
    }
    least
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    Succeeded,
    Collided,
    Timeout,
}

impl Outcome {
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Succeeded => "succeeded",
            Outcome::Collided => "collided",
            Outcome::Timeout => "timeout",
        }
    }
}

/// One world of the benchmark, ready to run.
#[derive(Debug, Clone)]
pub struct BarnWorld {
    /// BARN's index of the world (`world_N.world`).
    pub index: u32,
    pub scene: Arc<Scene>,
    /// The reference path's length, m.
    pub path_length_m: f64,
    /// The reference path in the world frame.
    pub path: Vec<Vec2>,
    /// The narrowest gap along the reference path, m ([`narrowest_gap`]).
    pub narrowest_gap_m: f32,
    /// What the import skipped.
    pub import_warnings: Vec<String>,
}

/// One run's result.
#[derive(Debug, Clone)]
pub struct BarnRun {
    pub world: u32,
    pub run: u32,
    pub outcome: Outcome,
    /// Simulated time taken (to the goal, the collision or the timeout), s.
    pub time_s: f64,
    pub path_length_m: f64,
    pub optimal_time_s: f64,
    /// BARN's metric, current clipping (2·OT).
    pub metric_2ot: f64,
    /// BARN's metric, older clipping (4·OT).
    pub metric_4ot: f64,
    pub narrowest_gap_m: f32,
    /// The robot's width fits the reference path's narrowest gap.
    pub passable: bool,
    /// Distance from the goal at the end, m.
    pub goal_distance_m: f32,
    pub distance_m: f32,
    /// The robot's positions, every 0.1 s.
    pub trajectory: Vec<Vec2>,
    /// The robot's footprint corners at the end, world frame.
    pub final_footprint: [Vec2; 4],
}

/// Finds `world_N.world` in `worlds` and `path_N.npy` in `paths`, sorted by N; at most
/// `limit` of them.
pub fn find_worlds(
    worlds: &Path,
    paths: &Path,
    limit: Option<usize>,
) -> Result<Vec<(u32, PathBuf, PathBuf)>, InputError> {
    let entries = std::fs::read_dir(worlds)
        .map_err(|e| InputError::new(worlds, format!("cannot read the worlds directory: {e}")))?;
    let mut found = Vec::new();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(n) = name
            .strip_prefix("world_")
            .and_then(|s| s.strip_suffix(".world"))
            .and_then(|s| s.parse::<u32>().ok())
        else {
            continue;
        };
        let path = paths.join(format!("path_{n}.npy"));
        if !path.is_file() {
            return Err(InputError::new(
                &path,
                format!("the reference path of {name} is missing"),
            ));
        }
        found.push((n, e.path(), path));
    }
    if found.is_empty() {
        return Err(InputError::new(
            worlds,
            "the directory holds no BARN worlds (world_N.world)",
        ));
    }
    found.sort_by_key(|f| f.0);
    if let Some(l) = limit {
        found.truncate(l);
    }
    Ok(found)
}

/// Imports a world for `config`'s robot (validated: the start must be clear of it) and
/// measures its reference path.
pub fn load_world(
    index: u32,
    world: &Path,
    path: &Path,
    protocol: &BarnProtocol,
    config: &Config,
) -> Result<BarnWorld, InputError> {
    let import = gazebo::load_world(world, protocol.start_pose())?;
    let scene = Scene::from_import(import, world, &config.chair)?;
    let cells = read_npy_cells(path)?;
    let points = protocol.path_points(&cells);
    let gap = narrowest_gap(&scene, &points, config.chair.height, 0.05, 5.0);
    Ok(BarnWorld {
        index,
        import_warnings: scene.import_warnings.clone(),
        scene: Arc::new(scene),
        path_length_m: protocol.path_length(&cells),
        path: points,
        narrowest_gap_m: gap,
    })
}

/// The simulation of a BARN run: the planner alone (`planner` blender, the user idle and
/// asking for assistance from the start) toward the protocol's goal, given
/// ([`DoorwaySource::Goal`], heading along the start-to-goal line); the planner's goal range
/// widened to reach it (the goal is 10 m away, beyond `max_goal_distance`'s 6 m: the path
/// field reaches it through the costmap window's edge).
pub fn sim_config(protocol: &BarnProtocol, config: &Config, seed: u64) -> SimConfig {
    let mut s = config.sim_config();
    s.assist.mode = BlendMode::Planner;
    s.assist.model = None;
    aim_at_goal(protocol, &mut s.assist);
    s.seed = seed;
    s
}

/// Gives `assist` the protocol's goal instead of a doorway ([`DoorwaySource::Goal`], heading
/// along the start-to-goal line) and widens the planner's goal range to reach it.
pub fn aim_at_goal(protocol: &BarnProtocol, assist: &mut AssistConfig) {
    let goal = protocol.goal();
    let start = Vec2::new(protocol.start.0, protocol.start.1);
    let heading = (goal - start).to_angle();
    assist.doorway_source = DoorwaySource::Goal(Pose2::new(goal.x, goal.y, heading));
    let reach = start.distance(goal) + 2.0;
    assist.planner.max_goal_distance = assist.planner.max_goal_distance.max(reach);
}

/// Runs one world once.
pub fn run_world(
    w: &BarnWorld,
    run: u32,
    protocol: &BarnProtocol,
    config: &Config,
) -> Result<BarnRun, InputError> {
    let seed = u64::from(w.index) * 1_000 + u64::from(run);
    let s = sim_config(protocol, config, seed);
    let user = UserSpec::parse("idle", None, None, None)?.build_with(
        &s.chair,
        s.rates.control_hz,
        &config.users,
    )?;
    let mut sim = Sim::new(w.scene.clone(), s, user).map_err(|e| {
        e.classify("BARN world")
            .unwrap_or_else(|bug| InputError::new(&w.scene.path, bug.to_string()))
    })?;
    let goal = protocol.goal();
    let mut trajectory = vec![sim.pose().position()];
    let mut last_sample = 0.0f32;
    let outcome = loop {
        sim.step();
        let t = sim.time();
        let p = sim.pose().position();
        if t - last_sample >= 0.1 - 1e-4 {
            trajectory.push(p);
            last_sample = t;
        }
        if !sim.collisions().is_empty() {
            break Outcome::Collided;
        }
        if p.distance(goal) <= protocol.goal_radius {
            break Outcome::Succeeded;
        }
        if t >= protocol.timeout_s {
            break Outcome::Timeout;
        }
    };
    trajectory.push(sim.pose().position());
    let end = sim.pose();
    let final_footprint = config
        .chair
        .footprint_corners()
        .map(|c| end.transform_point(c));
    let time_s = f64::from(sim.time());
    let optimal = w.path_length_m / f64::from(protocol.optimal_speed);
    let ok = outcome == Outcome::Succeeded;
    Ok(BarnRun {
        world: w.index,
        run,
        outcome,
        time_s,
        path_length_m: w.path_length_m,
        optimal_time_s: optimal,
        metric_2ot: metric(ok, time_s, optimal, 2.0),
        metric_4ot: metric(ok, time_s, optimal, 4.0),
        narrowest_gap_m: w.narrowest_gap_m,
        passable: w.narrowest_gap_m >= config.chair.width,
        goal_distance_m: sim.pose().position().distance(goal),
        distance_m: sim.odometry().distance,
        trajectory,
        final_footprint,
    })
}

/// Runs every world `runs` times, worlds side by side (rayon); results in (world, run)
/// order whatever the threads.
pub fn run_all(
    worlds: &[BarnWorld],
    runs: u32,
    protocol: &BarnProtocol,
    config: &Config,
) -> Result<Vec<BarnRun>, InputError> {
    let jobs: Vec<(usize, u32)> = (0..worlds.len())
        .flat_map(|w| (0..runs).map(move |r| (w, r)))
        .collect();
    jobs.into_par_iter()
        .map(|(w, r)| run_world(&worlds[w], r, protocol, config))
        .collect()
}

/// Means over a set of runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BarnSummary {
    pub runs: usize,
    pub success: f64,
    pub collision: f64,
    pub timeout: f64,
    /// Mean time of every run (a collision's or timeout's time included), s.
    pub time_all_s: f64,
    /// Mean time of the successful runs, s (NaN without one).
    pub time_success_s: f64,
    pub metric_2ot: f64,
    pub metric_4ot: f64,
}

impl BarnSummary {
    pub fn of<'a>(runs: impl IntoIterator<Item = &'a BarnRun>) -> Self {
        let runs: Vec<&BarnRun> = runs.into_iter().collect();
        let n = runs.len().max(1) as f64;
        let frac = |o: Outcome| runs.iter().filter(|r| r.outcome == o).count() as f64 / n;
        let ok: Vec<&&BarnRun> = runs
            .iter()
            .filter(|r| r.outcome == Outcome::Succeeded)
            .collect();
        Self {
            runs: runs.len(),
            success: frac(Outcome::Succeeded),
            collision: frac(Outcome::Collided),
            timeout: frac(Outcome::Timeout),
            time_all_s: runs.iter().map(|r| r.time_s).sum::<f64>() / n,
            time_success_s: if ok.is_empty() {
                f64::NAN
            } else {
                ok.iter().map(|r| r.time_s).sum::<f64>() / ok.len() as f64
            },
            metric_2ot: runs.iter().map(|r| r.metric_2ot).sum::<f64>() / n,
            metric_4ot: runs.iter().map(|r| r.metric_4ot).sum::<f64>() / n,
        }
    }
}

/// The results as CSV, one row per run.
pub fn results_csv(runs: &[BarnRun]) -> std::io::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "world",
        "run",
        "outcome",
        "time_s",
        "path_length_m",
        "optimal_time_s",
        "metric_2ot",
        "metric_4ot",
        "narrowest_gap_m",
        "passable",
        "goal_distance_m",
        "distance_m",
    ])?;
    for r in runs {
        w.write_record([
            r.world.to_string(),
            r.run.to_string(),
            r.outcome.name().to_string(),
            format!("{:.2}", r.time_s),
            format!("{:.3}", r.path_length_m),
            format!("{:.3}", r.optimal_time_s),
            format!("{:.4}", r.metric_2ot),
            format!("{:.4}", r.metric_4ot),
            format!("{:.3}", r.narrowest_gap_m),
            r.passable.to_string(),
            format!("{:.3}", r.goal_distance_m),
            format!("{:.3}", r.distance_m),
        ])?;
    }
    w.into_inner().map_err(|e| e.into_error())
}

/// The summary as Markdown: all runs, and the runs on worlds passable for the robot.
pub fn summary_markdown(runs: &[BarnRun], robot: &str, config: &Config) -> String {
    let width_m = config.chair.width;
    let all = BarnSummary::of(runs);
    let passable = BarnSummary::of(runs.iter().filter(|r| r.passable));
    let mut worlds: Vec<(u32, bool)> = runs.iter().map(|r| (r.world, r.passable)).collect();
    worlds.dedup();
    let n_pass = worlds.iter().filter(|w| w.1).count();
    let row = |name: &str, s: &BarnSummary| {
        format!(
            "| {name} | {} | {:.3} | {:.3} | {:.3} | {:.2} | {:.2} | {:.4} | {:.4} |\n",
            s.runs,
            s.success,
            s.collision,
            s.timeout,
            s.time_all_s,
            s.time_success_s,
            s.metric_2ot,
            s.metric_4ot
        )
    };
    let mut md = format!(
        "# BARN: robot `{robot}`, planner only\n\n\
         {} worlds, {} runs. Protocol: start (−2, 3, 1.57 rad), goal 10 m ahead, success \
         within 1 m with no collision before 100 s. Metric = success × OT / clip(AT, k·OT, \
         8·OT), OT = reference path length / 2 m/s: k = 2 (BARN's current `run.py`) and \
         k = 4 (releases before 2023); the two are not comparable.\n\n\
         Passable: the reference path's narrowest gap is at least the robot's width \
         ({width_m:.3} m): {n_pass} of {} worlds.\n\n\
         | runs | n | success | collision | timeout | mean time, all (s) | mean time, successes (s) | metric (2·OT) | metric (4·OT) |\n\
         |---|---|---|---|---|---|---|---|---|\n",
        worlds.len(),
        runs.len(),
        worlds.len()
    );
    md.push_str(&row("all", &all));
    md.push_str(&row("passable worlds", &passable));
    let lidar = &config.perception.lidar;
    let sensors = match (lidar.enabled, lidar.grid, lidar.points) {
        (false, ..) => "a depth camera and side IR sensors instead of a 270° lidar",
        (true, false, true) => {
            "a depth camera and side IR sensors, and a 270° laser scan whose hits the planner \
             and the collision monitor check as points (not fused into the costmap)"
        }
        (true, ..) => "a depth camera and side IR sensors beside a 270° laser scan",
    };
    md.push_str(&format!(
        "\nFor comparison (BARN's README): move_base + DWA, 50 worlds × 10 runs: success \
         0.88, collision 0.048, timeout 0.072, mean time 33.5 s, metric 0.1693. Not the \
         same conditions: here {sensors}, this project's planner and costmap, rapier2d \
         physics in the plane.\n",
    ));
    md
}

/// Shared control in clutter (beyond BARN's protocol): the same worlds and start, a user
/// model driving and asking for assistance from the start, each blender mixing it with the
/// planner toward the protocol's goal (given, as in the planner-only runs, instead of a
/// detected doorway). The runs are the evaluation's episodes ([`crate::eval::episode`]):
/// collisions are counted over the whole run (the chair drives on after a contact, each
/// collision attributed to whoever drove), with authority, β and the failure class; a run
/// ends reached at BARN's 1 m from the goal, stuck, or at BARN's 100 s.
#[derive(Debug, Clone)]
pub struct SharedMatrix {
    /// The blenders compared.
    pub blends: Vec<BlendMode>,
    /// The user models (each asking for assistance from the start).
    pub users: Vec<UserSpec>,
    /// The assistance: the model, the constant σ, guard, monitor and every parameter; its
    /// mode and goal are set per run.
    pub assist: AssistConfig,
}

/// One shared-control run.
#[derive(Debug, Clone)]
pub struct SharedRun {
    /// BARN's index of the world.
    pub world: u32,
    /// The episode's metrics row (`scene` is `world_N`).
    pub metrics: EpisodeMetrics,
}

/// The seed of world `world`'s runs with user `user` (an index into the matrix's users):
/// the same for every blender, so the blenders meet the same user draws.
pub fn shared_seed(world: u32, user: usize) -> u64 {
    u64::from(world) * 1_000 + 500 + user as u64
}

/// Runs the matrix on every world (worlds × users × blenders, side by side with rayon);
/// results in (world, user, blender) order whatever the threads.
pub fn run_shared(
    worlds: &[BarnWorld],
    matrix: &SharedMatrix,
    protocol: &BarnProtocol,
    config: &Arc<Config>,
) -> Vec<SharedRun> {
    let mut jobs = Vec::new();
    for (w, world) in worlds.iter().enumerate() {
        for (u, user) in matrix.users.iter().enumerate() {
            for &blend in &matrix.blends {
                let mut assist = AssistConfig {
                    mode: blend,
                    ..matrix.assist.clone()
                };
                aim_at_goal(protocol, &mut assist);
                let spec = EpisodeSpec {
                    scene: world.scene.clone(),
                    start_index: 0,
                    start: Pose2::new(protocol.start.0, protocol.start.1, protocol.start.2),
                    blend,
                    user: user.clone(),
                    seed: shared_seed(world.index, u),
                    assist,
                    config: config.clone(),
                };
                jobs.push((w, spec));
            }
        }
    }
    let params = crate::config::EpisodeParams {
        timeout: protocol.timeout_s,
        ..config.evaluation
    };
    let arrival = Arrival {
        at: protocol.goal(),
        radius: protocol.goal_radius,
    };
    jobs.into_par_iter()
        .map(|(w, spec)| {
            let mut metrics = run_episode_to(&spec, &params, arrival);
            metrics.scene = format!("world_{}", worlds[w].index);
            // The user alone has no assistance to find a goal: not reaching it is running
            // out of time, not "no doorway".
            if spec.blend == BlendMode::User && metrics.failure == Some(Failure::NoDoorway) {
                metrics.failure = Some(Failure::Timeout);
            }
            SharedRun {
                world: worlds[w].index,
                metrics,
            }
        })
        .collect()
}

/// One (blender, user) cell of the shared-control summary.
#[derive(Debug, Clone, PartialEq)]
pub struct SharedCell {
    pub blend: String,
    pub user: String,
    /// Runs that ran (a run that failed to start is counted in `errors`).
    pub runs: usize,
    pub errors: usize,
    /// Reached within 1 m with no collision on the way.
    pub success: Option<Interval>,
    /// Runs with at least one collision, whoever drove.
    pub collided: Option<Interval>,
    /// Runs with a collision while the planner or a blend drove (not the user alone).
    pub collided_assisted: Option<Interval>,
    /// Collisions per run.
    pub collisions_per_run: f64,
    /// Mean authority over the runs that have one (the user disagreed with the planner).
    pub authority: Option<Interval>,
    /// Mean β over the runs that blended.
    pub mean_beta: Option<f64>,
    /// Failure classes and their counts, by name.
    pub failures: Vec<(String, usize)>,
}

/// The summary's cells, in the matrix's (blender, user) order.
pub fn shared_cells(runs: &[SharedRun], matrix: &SharedMatrix) -> Vec<SharedCell> {
    let mut cells = Vec::new();
    for &blend in &matrix.blends {
        for user in &matrix.users {
            let (b, u) = (blend.name().to_string(), user.name());
            let all: Vec<&EpisodeMetrics> = runs
                .iter()
                .map(|r| &r.metrics)
                .filter(|m| m.blend == b && m.user == u)
                .collect();
            let ran: Vec<&&EpisodeMetrics> = all.iter().filter(|m| m.error.is_empty()).collect();
            let seed = 16;
            let mut failures: Vec<(String, usize)> = Vec::new();
            for m in &ran {
                if let Some(f) = m.failure {
                    match failures.iter_mut().find(|(n, _)| n == f.name()) {
                        Some(e) => e.1 += 1,
                        None => failures.push((f.name().to_string(), 1)),
                    }
                }
            }
            failures.sort();
            let betas: Vec<f64> = ran
                .iter()
                .map(|m| f64::from(m.mean_beta))
                .filter(|x| x.is_finite())
                .collect();
            cells.push(SharedCell {
                runs: ran.len(),
                errors: all.len() - ran.len(),
                success: proportion_ci(ran.iter().map(|m| m.success), seed),
                collided: proportion_ci(ran.iter().map(|m| m.collisions > 0), seed),
                collided_assisted: proportion_ci(
                    ran.iter()
                        .map(|m| m.collisions_planner + m.collisions_blend > 0),
                    seed,
                ),
                collisions_per_run: if ran.is_empty() {
                    f64::NAN
                } else {
                    ran.iter().map(|m| m.collisions as f64).sum::<f64>() / ran.len() as f64
                },
                authority: mean_ci(ran.iter().filter_map(|m| m.authority.map(f64::from)), seed),
                mean_beta: (!betas.is_empty())
                    .then(|| betas.iter().sum::<f64>() / betas.len() as f64),
                failures,
                blend: b,
                user: u,
            });
        }
    }
    cells
}

/// The shared-control summary as Markdown (a section after the planner-only summary).
pub fn shared_markdown(cells: &[SharedCell], robot: &str, guard: bool, monitor: bool) -> String {
    let on = |b: bool| if b { "on" } else { "off" };
    let mut md = format!(
        "\n## Shared control in clutter: robot `{robot}`, guard {}, collision monitor {}\n\n\
         Each world from BARN's start, the user asking for assistance from the start, the \
         blender mixing the user with the planner toward BARN's goal (given). A run ends \
         reached within 1 m of the goal, stuck, or at 100 s; collisions are counted over the \
         whole run (the robot drives on after a contact) and attributed to whoever drove. \
         Success = reached with no collision. 95 % bootstrap intervals; a rate of 0 has the \
         one-sided upper bound 3/n beside it. Authority = mean |ω_exec − ω_P| / |ω_H − ω_P| \
         over the ticks the user disagrees with the planner (1 = the user's turn executed).\n\n\
         | blender | user | runs | success | runs with a collision | … while planner or blend drove | collisions per run | authority | mean β | failures |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
        on(guard),
        on(monitor)
    );
    let rate = |i: &Option<Interval>| match i {
        Some(i) if i.estimate == 0.0 => {
            format!("0 (≤ {:.3})", Interval::rule_of_three(i.n))
        }
        Some(i) => format!("{:.3} [{:.3}, {:.3}]", i.estimate, i.lo, i.hi),
        None => "—".into(),
    };
    for c in cells {
        let failures = if c.failures.is_empty() {
            "—".to_string()
        } else {
            c.failures
                .iter()
                .map(|(n, k)| format!("{n} {k}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        md.push_str(&format!(
            "| {} | {} | {}{} | {} | {} | {} | {:.2} | {} | {} | {} |\n",
            c.blend,
            c.user,
            c.runs,
            if c.errors > 0 {
                format!(" ({} failed to start)", c.errors)
            } else {
                String::new()
            },
            rate(&c.success),
            rate(&c.collided),
            rate(&c.collided_assisted),
            c.collisions_per_run,
            c.authority
                .map(|a| format!("{:.3} [{:.3}, {:.3}]", a.estimate, a.lo, a.hi))
                .unwrap_or_else(|| "—".into()),
            c.mean_beta
                .map(|b| format!("{b:.3}"))
                .unwrap_or_else(|| "—".into()),
            failures
        ));
    }
    md
}

/// A failed run's top-down map (solids, reference path, trajectory, start and goal), in
/// the figures' style ([`super::figure`]).
pub struct FailureFigure<'a> {
    pub world: &'a BarnWorld,
    pub run: &'a BarnRun,
    pub protocol: &'a BarnProtocol,
    pub robot: &'a str,
}

impl super::figure::Figure for FailureFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (640, 960)
    }

    fn draw<DB: plotters::prelude::DrawingBackend>(
        &self,
        root: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String> {
        use super::figure::{self, Msg};
        use plotters::prelude::*;
        let (x0, x1, y0, y1) = (-6.0f32, 2.0f32, 0.0f32, 15.0f32);
        let caption = format!(
            "BARN world {} run {} ({}): {} at {:.1} s",
            self.run.world,
            self.run.run,
            self.robot,
            self.run.outcome.name(),
            self.run.time_s
        );
        let mut chart = figure::chart(root, &caption, x0..x1, y0..y1)?;
        figure::axes(&mut chart, "x (m)", "y (m)")?;
        let px = {
            let (xr, _) = chart.plotting_area().get_pixel_range();
            (xr.end - xr.start) as f32 / (x1 - x0)
        };
        let solid = RGBColor(90, 90, 90);
        for s in &self.world.scene.solids {
            if s.kind == SolidKind::Lintel {
                continue;
            }
            match &s.footprint {
                Footprint::Circle { center, radius } => chart
                    .draw_series(std::iter::once(Circle::new(
                        (center.x, center.y),
                        ((radius * px).round() as i32).max(1),
                        solid.filled(),
                    )))
                    .msg()?,
                Footprint::Polygon(pts) => chart
                    .draw_series(std::iter::once(Polygon::new(
                        pts.iter().map(|p| (p.x, p.y)).collect::<Vec<_>>(),
                        solid.filled(),
                    )))
                    .msg()?,
            };
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                self.world
                    .path
                    .iter()
                    .map(|p| (p.x, p.y))
                    .collect::<Vec<_>>(),
                figure::DISTANCE.stroke_width(2),
            )))
            .msg()?
            .label("reference path")
            .legend(figure::line_key(figure::DISTANCE));
        chart
            .draw_series(std::iter::once(PathElement::new(
                self.run
                    .trajectory
                    .iter()
                    .map(|p| (p.x, p.y))
                    .collect::<Vec<_>>(),
                figure::ACCENT.stroke_width(figure::LINE_PX + 1),
            )))
            .msg()?
            .label("robot's centre")
            .legend(figure::line_key(figure::ACCENT));
        let g = self.protocol.goal();
        chart
            .draw_series(std::iter::once(Circle::new(
                (g.x, g.y),
                (self.protocol.goal_radius * px).round() as i32,
                figure::USER.stroke_width(2),
            )))
            .msg()?
            .label("goal (1 m)")
            .legend(figure::line_key(figure::USER));
        let mut outline: Vec<(f32, f32)> = self
            .run
            .final_footprint
            .iter()
            .map(|p| (p.x, p.y))
            .collect();
        outline.push(outline[0]);
        chart
            .draw_series(std::iter::once(PathElement::new(
                outline,
                figure::INK.stroke_width(2),
            )))
            .msg()?
            .label("footprint at the end")
            .legend(figure::line_key(figure::INK));
        figure::legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_metric_clips_as_run_py() {
        // OT = 5 s: at 8 s the 2·OT clip gives 5/10, the 4·OT one 5/20.
        assert!((metric(true, 8.0, 5.0, 2.0) - 0.5).abs() < 1e-12);
        assert!((metric(true, 8.0, 5.0, 4.0) - 0.25).abs() < 1e-12);
        assert!((metric(true, 12.0, 5.0, 2.0) - 5.0 / 12.0).abs() < 1e-12);
        assert!((metric(true, 100.0, 5.0, 2.0) - 0.125).abs() < 1e-12);
        assert_eq!(metric(false, 8.0, 5.0, 2.0), 0.0);
    }

    #[test]
    fn a_path_is_measured_from_the_start_through_its_cells_to_the_goal() {
        let p = BarnProtocol::default();
        // Cell (c, r) = (17, 0) lies at (−2.025, 5.075).
        let pts = p.path_points(&[(17, 0)]);
        assert_eq!(pts.len(), 3);
        assert!((pts[1] - Vec2::new(-2.025, 5.075)).length() < 1e-5);
        let l = p.path_length(&[(17, 0)]);
        let want = (0.025f64.hypot(2.075)) + (0.025f64.hypot(7.925));
        assert!((l - want).abs() < 1e-4, "{l} vs {want}");
    }

    fn npy(descr: &str, shape: &str, data: &[u8]) -> Vec<u8> {
        let mut h = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
        while (10 + h.len() + 1) % 64 != 0 {
            h.push(' ');
        }
        h.push('\n');
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        b.extend((h.len() as u16).to_le_bytes());
        b.extend(h.as_bytes());
        b.extend(data);
        b
    }

    #[test]
    fn npy_paths_are_read_and_other_arrays_refused() {
        let data: Vec<u8> = [26i64, 0, 25, 1]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        assert_eq!(
            parse_npy_cells(&npy("<i8", "(2, 2)", &data)).unwrap(),
            vec![(26, 0), (25, 1)]
        );
        assert!(parse_npy_cells(&npy("<f8", "(2, 2)", &data)).is_err());
        assert!(parse_npy_cells(&npy("<i8", "(4,)", &data)).is_err());
        assert!(parse_npy_cells(&npy("<i8", "(3, 2)", &data)).is_err());
        assert!(parse_npy_cells(b"not numpy").is_err());
    }
}
