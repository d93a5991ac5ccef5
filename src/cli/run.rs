//! `blendchair run`: one headless episode, a summary, optionally a per-tick CSV log.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use blendchair::InputError;
use blendchair::eval::summary::{RunLabels, RunSummary};
use blendchair::input::{AssistAt, UserSpec};
use blendchair::scene::Scene;
use blendchair::sim::{Sim, SimConfig};

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Scene file (RON), e.g. scenes/open_doorway.ron.
    #[arg(long)]
    pub scene: PathBuf,
    /// Input source: idle, straight, hard-left, hard-right, waypoints, replay.
    #[arg(long, default_value = "straight")]
    pub user: String,
    /// Simulated seconds to run.
    #[arg(long, default_value_t = 10.0)]
    pub seconds: f32,
    /// Seed for sensor noise and user models.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write a per-tick CSV log here.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Print one JSON object instead of a human summary.
    #[arg(long)]
    pub json: bool,
    /// When the user asks for assistance: seconds, or `never` (default: idle at 0 s, others never).
    #[arg(long)]
    pub assist_at: Option<String>,
    /// For `--user replay`: a log written by `run --log`.
    #[arg(long)]
    pub replay: Option<PathBuf>,
    /// For `--user waypoints`: `x,y;x,y;…` in the world frame (default: through the doorway).
    #[arg(long)]
    pub waypoints: Option<String>,
    /// Start pose `x,y,theta_deg` instead of the scene's.
    #[arg(long)]
    pub pose: Option<String>,
    /// Blender, model and doorway source while assistance runs.
    #[command(flatten)]
    pub assist: super::AssistArgs,
    #[command(flatten)]
    pub config: super::ConfigArg,
}

/// Builds the assistance configuration from the CLI's `--blend`, `--model`, `--doorway` and
/// `--sigma-form`: the model is read as `sigma_form` (a form of the file's representation)
/// or, when that is `None`, as the file's own form.
pub fn assist_config(
    blend: &str,
    model: &std::path::Path,
    doorway: &str,
    sigma_form: Option<blendchair::learning::Form>,
) -> anyhow::Result<blendchair::sim::AssistConfig> {
    use blendchair::blend::BlendMode;
    use blendchair::sim::{AssistConfig, DoorwaySource};
    let mode = BlendMode::parse(blend).map_err(|m| InputError::value("--blend", m))?;
    let doorway_source = match doorway {
        "detector" => DoorwaySource::Detector,
        "truth" => DoorwaySource::GroundTruth,
        other => {
            return Err(InputError::value(
                "--doorway",
                format!("unknown doorway source `{other}`; valid: detector, truth"),
            )
            .into());
        }
    };
    let model = if mode == BlendMode::Variance {
        Some(Arc::new(blendchair::learning::load_model(
            model, sigma_form,
        )?))
    } else {
        None
    };
    Ok(AssistConfig {
        mode,
        model,
        doorway_source,
        ..AssistConfig::default()
    })
}

/// Sets the constant-σ blender's σ to the demonstrations' overall ω spread (the ablation's
/// definition; left as it is when they hold no samples).
pub fn set_constant_sigma(
    assist: &mut blendchair::sim::AssistConfig,
    demos: &[blendchair::learning::demo::Demo],
) {
    use blendchair::learning::demo;
    if let Some(spread) = blendchair::eval::stats::omega_spread(&demo::samples(demos)) {
        assist.blend.constant_sigma = spread as f32;
    }
}

pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    let scene = Arc::new(Scene::load(&args.scene)?);
    for w in &scene.import_warnings {
        eprintln!("warning: {}: {w}", args.scene.display());
    }
    let spec = UserSpec::parse(
        &args.user,
        AssistAt::parse(args.assist_at.as_deref())?.as_override(),
        args.replay.as_deref(),
        args.waypoints.as_deref(),
    )?;
    blendchair::sim::check_sim_seconds("--seconds", args.seconds)?;
    let start = super::pose_arg(args.pose.as_deref())?;
    let params = args.config.load()?;
    let config = SimConfig {
        log: args.log.is_some(),
        start,
        ..args.assist.sim_config(&params, args.seed)?
    };
    let user = spec.build_with(&config.chair, config.rates.control_hz, &params.users)?;
    let mut sim =
        Sim::new(scene.clone(), config, user).map_err(|e| super::sim_error(e, "--scene/--pose"))?;
    let t0 = Instant::now();
    sim.run_for(args.seconds);
    let wall = t0.elapsed().as_secs_f64();
    if let Some(path) = &args.log {
        sim.run_log()
            .write_csv(path)
            .with_context(|| format!("writing the log {}", path.display()))?;
        let effective = blendchair::config::Config::of(sim.config(), &params.users);
        let mut p = blendchair::config::provenance::Provenance::now(
            Some(&effective),
            args.config.config.as_deref(),
            Some(args.seed),
        )?;
        p.input("scene", &args.scene)?;
        if sim.config().assist.model.is_some() {
            p.input("model", &args.assist.blender.model)?;
        }
        if let Some(replay) = &args.replay {
            p.input("replay", replay)?;
        }
        p.wall_seconds = wall;
        let manifest = blendchair::config::provenance::beside(path);
        p.write(&manifest)
            .with_context(|| format!("writing {}", manifest.display()))?;
    }
    let summary = RunSummary::from_sim(&sim);
    if args.json {
        let labels = RunLabels {
            user: &args.user,
            blend: &args.assist.blender.blend,
            wall_seconds: wall,
        };
        println!("{}", summary.to_json(&labels));
    } else {
        print_summary(args, &scene, &summary, wall);
    }
    Ok(())
}

/// The human-readable summary.
fn print_summary(args: &RunArgs, scene: &Scene, summary: &RunSummary, wall: f64) {
    let pose = summary.final_pose;
    let collisions = &summary.collisions;
    println!(
        "{} with user `{}`: {:.1} s simulated in {:.3} s ({:.0}× real time), {} ticks",
        scene.name(),
        args.user,
        summary.sim_seconds,
        wall,
        summary.sim_seconds as f64 / wall.max(1e-9),
        summary.ticks
    );
    println!(
        "  drove {:.2} m, ended at ({:.2}, {:.2}, {:.0}°)",
        summary.distance_m,
        pose.x,
        pose.y,
        pose.theta.to_degrees()
    );
    println!(
        "  collisions: {}, minimum clearance {:.3} m",
        collisions.len(),
        summary.min_clearance_m
    );
    let a = &summary.assistance;
    if a.state != blendchair::sim::AssistState::Off {
        println!(
            "  assistance: {}{}",
            a.state.name(),
            a.doorway_reason
                .as_ref()
                .map(|r| format!(" ({r})"))
                .unwrap_or_default()
        );
    }
    for c in collisions.iter().take(5) {
        println!(
            "    t = {:.2} s at ({:.2}, {:.2}) with solid #{} ({:?})",
            c.t, c.x, c.y, c.solid, scene.solids[c.solid].kind
        );
    }
    if let Some(p) = &args.log {
        println!("  log: {}", p.display());
    }
}
