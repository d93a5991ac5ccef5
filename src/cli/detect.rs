//! `blendchair detect`: one depth frame from a pose in a scene, the doorway detector on it,
//! and the result (in the world frame) with its errors against the scene's ground truth;
//! with `--scenes`, the detection survey ([`blendchair::eval::detection`]) over many scenes
//! in the full simulation, by family.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use blendchair::InputError;
use blendchair::chair::ChairParams;
use blendchair::doorway::{DetectorParams, Doorway, detect};
use blendchair::eval::detection::{DetectionCase, DetectionTally, SurveyParams, survey_scene};
use blendchair::geom::{Pose2, parse_pose_deg};
use blendchair::scene::{Scene, StartPose};
use blendchair::sensors::depth::{DepthCameraParams, capture};
use blendchair::sim::SimConfig;
use glam::Vec2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde_json::json;
use std::collections::BTreeMap;
use std::sync::Arc;

#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("input").required(true).args(["scene", "scenes"])))]
pub struct DetectArgs {
    /// Scene file (RON), e.g. scenes/open_doorway.ron.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Survey these scenes (files or directories, e.g. a `scenes generate` set) in the full
    /// simulation: button held, detector, look-around; the detection rate by family.
    #[arg(long, num_args = 1.., conflicts_with = "pose")]
    pub scenes: Vec<PathBuf>,
    /// With `--scenes`: the longest wait for a goal, simulated seconds.
    #[arg(long, default_value_t = SurveyParams::default().seconds)]
    pub seconds: f32,
    /// Chair pose `x,y,theta_deg` in the world frame (default: the scene's start).
    #[arg(long, allow_hyphen_values = true)]
    pub pose: Option<String>,
    /// Print one JSON object instead of a human summary.
    #[arg(long)]
    pub json: bool,
    /// Seed for the depth camera's noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The camera (`perception.depth`) and the detector (`assist.detector`) come from it.
    #[command(flatten)]
    pub config: super::ConfigArg,
}

/// Why a pose cannot be used, if it cannot: outside the scene's bounds, or the chair
/// overlapping a solid there.
fn pose_problem(scene: &Scene, pose: Pose2) -> Option<String> {
    let (lo, hi) = scene.bounds();
    if lo.is_finite()
        && hi.is_finite()
        && (pose.x < lo.x || pose.x > hi.x || pose.y < lo.y || pose.y > hi.y)
    {
        return Some(format!(
            "the pose ({:.2}, {:.2}) is outside the scene, whose solids span ({:.2}, {:.2})–({:.2}, {:.2})",
            pose.x, pose.y, lo.x, lo.y, hi.x, hi.y
        ));
    }
    let mut file = scene.file.clone();
    file.start = StartPose {
        x: pose.x,
        y: pose.y,
        theta_deg: pose.theta.to_degrees(),
    };
    Scene::from_file(file, &ChairParams::default())
        .err()
        .map(|(_, msg)| msg)
}

fn doorway_json(d: &Doorway) -> serde_json::Value {
    json!({ "center": [d.center.x, d.center.y], "normal": [d.normal.x, d.normal.y], "width_m": d.width, "confidence": d.confidence })
}

/// The family of a generated scene's name (`FAMILY-SEED-INDEX`), or the whole name.
fn family_of(name: &str) -> String {
    let mut parts = name.rsplitn(3, '-');
    match (parts.next(), parts.next(), parts.next()) {
        (Some(i), Some(s), Some(f))
            if i.chars().all(|c| c.is_ascii_digit()) && s.chars().all(|c| c.is_ascii_digit()) =>
        {
            f.to_string()
        }
        _ => name.to_string(),
    }
}

fn survey(args: &DetectArgs) -> anyhow::Result<()> {
    let seconds = blendchair::sim::check_sim_seconds("--seconds", args.seconds)?;
    let paths = blendchair::scene::expand_paths(&args.scenes)?;
    let scenes: Vec<Arc<Scene>> = paths
        .iter()
        .map(|p| Scene::load(p).map(Arc::new))
        .collect::<Result<_, _>>()?;
    let params = SurveyParams {
        seconds,
        ..SurveyParams::default()
    };
    // The parameters file and robot preset apply to the survey's simulations as to the
    // single-pose detection (they were ignored here: a survey of another camera or detector
    // setting measured the defaults).
    let config = SimConfig {
        seed: args.seed,
        ..args.config.load()?.sim_config()
    };
    let t0 = Instant::now();
    let cases: Vec<DetectionCase> = scenes
        .par_iter()
        .map(|s| survey_scene(s.clone(), &config, &params))
        .collect::<Result<_, _>>()
        .context("a surveyed scene could not be simulated")?;
    let mut by_family: BTreeMap<String, DetectionTally> = BTreeMap::new();
    let mut all = DetectionTally::default();
    for c in &cases {
        by_family.entry(family_of(&c.scene)).or_default().add(c);
        all.add(c);
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&json!({ "all": all, "families": by_family, "cases": cases }))?
        );
        return Ok(());
    }
    println!(
        "{} scenes, {:.0} s of wall time; in scope: target within {} m and {}° of the heading at the request",
        cases.len(),
        t0.elapsed().as_secs_f64(),
        params.scope_distance_m,
        params.scope_bearing_deg
    );
    println!(
        "{:<12} {:>6} {:>16} {:>14} {:>11} {:>15}",
        "family", "scenes", "in scope found", "all targets", "wrong goal", "negative goals"
    );
    let row = |name: &str, t: &DetectionTally| {
        println!(
            "{:<12} {:>6} {:>9}/{:<3} {:>3.0}% {:>9}/{:<4} {:>11} {:>9}/{:<5}",
            name,
            t.scenes,
            t.in_scope_found,
            t.in_scope,
            100.0 * t.in_scope_rate(),
            t.found,
            t.with_target,
            t.wrong_goals,
            t.negative_goals,
            t.negatives
        );
    };
    for (f, t) in &by_family {
        row(f, t);
    }
    row("all", &all);
    for c in cases
        .iter()
        .filter(|c| (c.in_scope && !c.goal_is_target) || (!c.has_target && c.goal_at_s.is_some()))
    {
        println!(
            "  missed or wrong: {} (target {:.2} m, {:.0}°): {}",
            c.scene,
            c.target_distance_m.unwrap_or(f32::NAN),
            c.target_bearing_deg.unwrap_or(f32::NAN),
            c.reason.clone().unwrap_or_else(|| match c.centre_error_m {
                Some(e) => format!("goal at {e:.2} m from the target's centre"),
                None => "a goal on a negative scene".into(),
            })
        );
    }
    Ok(())
}

pub fn run(args: &DetectArgs) -> anyhow::Result<()> {
    let Some(scene_path) = &args.scene else {
        return survey(args);
    };
    let scene = Scene::load(scene_path)?;
    let pose = match &args.pose {
        Some(p) => parse_pose_deg(p).map_err(|m| InputError::value("--pose", m))?,
        None => scene.start,
    };
    let config = args.config.load()?;
    let camera: DepthCameraParams = config.perception.depth;
    camera.validate().context("the depth camera")?;
    let params: DetectorParams = config.assist.detector;

    let mut out = json!({
        "scene": scene.name(),
        "pose": [pose.x, pose.y, pose.theta.to_degrees()],
        "doorways": [],
    });
    // A pose the chair cannot be at is the user's mistake: exit 2, not an empty answer.
    if let Some(problem) = pose_problem(&scene, pose) {
        let place = if args.pose.is_some() {
            "--pose"
        } else {
            "start"
        };
        return Err(InputError::value(place, problem).into());
    }
    let t0 = Instant::now();
    let cloud = capture(
        &scene,
        pose,
        &camera,
        &mut ChaCha8Rng::seed_from_u64(args.seed),
    );
    let t1 = Instant::now();
    let result = detect(&cloud, &params);
    let elapsed = t1.elapsed();
    out["capture_ms"] = json!((t1 - t0).as_secs_f64() * 1e3);
    out["elapsed_ms"] = json!(elapsed.as_secs_f64() * 1e3);
    let doorways: Vec<Doorway> = result.doorways.iter().map(|d| d.to_world(pose)).collect();
    let reason = result.reason.map(|r| format!("no doorway: {r}"));
    out["doorways"] = json!(doorways.iter().map(doorway_json).collect::<Vec<_>>());
    let errors = doorways
        .first()
        .zip(scene.truth)
        .map(|(d, t)| d.errors_against(&t));
    if let Some((c, h, w)) = errors {
        out["center_error_m"] = json!(c);
        out["heading_error_deg"] = json!(h);
        out["width_error_m"] = json!(w);
    }
    if let Some(r) = &reason {
        out["reason"] = json!(r);
    }
    // The walls and gaps behind the answer, in the world frame: why a doorway was found
    // where it was, or why none was.
    let walls: Vec<(Vec2, Vec2, f32)> = result
        .walls
        .iter()
        .map(|w| {
            let normal = Vec2::from_angle(pose.theta).rotate(w.normal);
            (pose.transform_point(w.normal * w.rho), normal, w.length_m)
        })
        .collect();
    out["walls"] = json!(
        walls
            .iter()
            .map(|(foot, n, len)| json!({"foot": [foot.x, foot.y], "normal": [n.x, n.y], "length_m": len}))
            .collect::<Vec<_>>()
    );
    out["gaps"] = json!(
        result
            .gaps
            .iter()
            .map(|g| json!({
                "wall": g.wall,
                "width_m": g.width_m,
                "observed": g.observed,
                "volume_points": g.volume_points,
                "rejected": g.rejected.as_ref().map(|r| r.to_string()),
            }))
            .collect::<Vec<_>>()
    );
    if args.json {
        println!("{}", serde_json::to_string(&out)?);
        return Ok(());
    }
    println!(
        "{} from ({:.2}, {:.2}, {:.1}°):",
        scene.name(),
        pose.x,
        pose.y,
        pose.theta.to_degrees()
    );
    match &reason {
        Some(r) => println!("  {r}"),
        None => {
            for (i, d) in doorways.iter().enumerate() {
                println!(
                    "  {} doorway at ({:.3}, {:.3}), normal ({:.3}, {:.3}), width {:.3} m, confidence {:.2}",
                    if i == 0 { "chosen" } else { "other " },
                    d.center.x,
                    d.center.y,
                    d.normal.x,
                    d.normal.y,
                    d.width,
                    d.confidence
                );
            }
        }
    }
    for (i, (foot, n, len)) in walls.iter().enumerate() {
        println!(
            "  wall {i}: face through ({:.3}, {:.3}), normal ({:.3}, {:.3}), {len:.2} m of cells",
            foot.x, foot.y, n.x, n.y
        );
    }
    for g in &result.gaps {
        println!(
            "  gap on wall {}: {:.3} m wide, {:.0} % seen through, {} volume points: {}",
            g.wall,
            g.width_m,
            100.0 * g.observed,
            g.volume_points,
            g.rejected
                .as_ref()
                .map_or_else(|| "a doorway".to_string(), |r| format!("rejected ({r})"))
        );
    }
    if let Some((c, h, w)) = errors {
        println!(
            "  against the scene's doorway: centre {c:.3} m, heading {h:.2}°, width {w:.3} m off"
        );
    }
    if let Some(ms) = out.get("elapsed_ms").and_then(|v| v.as_f64()) {
        println!(
            "  detection took {ms:.2} ms (capture {:.2} ms)",
            out["capture_ms"].as_f64().unwrap_or(0.0)
        );
    }
    Ok(())
}
