//! `blendchair detect`: one depth frame from a pose in a scene, the doorway detector on it,
//! and the result (in the world frame) with its errors against the scene's ground truth.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use blendchair::InputError;
use blendchair::chair::ChairParams;
use blendchair::doorway::{DetectorParams, Doorway, detect};
use blendchair::geom::{Pose2, parse_pose_deg};
use blendchair::scene::{Scene, StartPose};
use blendchair::sensors::depth::{DepthCameraParams, capture};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::json;

#[derive(clap::Args, Debug)]
pub struct DetectArgs {
    /// Scene file (RON), e.g. scenes/open_doorway.ron.
    #[arg(long)]
    pub scene: PathBuf,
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

pub fn run(args: &DetectArgs) -> anyhow::Result<()> {
    let scene = Scene::load(&args.scene)?;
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
