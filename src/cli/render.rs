//! `blendchair render`: one top-down frame of a scene, offscreen, to a PNG.
//!
//! The chair stands at `--pose` (or the scene's start) and, with `--user U --at T`, the
//! simulation first runs T seconds with that input source, so the frame shows what the
//! chair sensed and how assistance blended by then. Needs the `render` cargo feature (on by
//! default); without it the command exits with code 2.

use std::path::PathBuf;

/// `render`'s options.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// Scene file (RON), e.g. scenes/open_doorway.ron.
    #[arg(long)]
    pub scene: PathBuf,
    /// Chair pose `x,y,theta_deg` (default: the scene's start).
    #[arg(long)]
    pub pose: Option<String>,
    /// Input source to run before the frame (see `run --user`).
    #[arg(long, default_value = "idle")]
    pub user: String,
    /// Simulated seconds to run before the frame (the sensors always run one tick).
    #[arg(long, default_value_t = 0.0)]
    pub at: f32,
    /// When the user asks for assistance: seconds, or `never` (default: never).
    #[arg(long, default_value = "never")]
    pub assist_at: String,
    /// Blender, model and doorway source while assistance runs.
    #[command(flatten)]
    pub assist: super::AssistArgs,
    /// Seed for sensor noise and user models.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The PNG to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Frame width, pixels.
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    /// Frame height, pixels.
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    #[command(flatten)]
    pub config: super::ConfigArg,
}

/// Renders the frame; without the `render` feature, a [`super::MissingFeature`] error
/// (exit code 2) before any work.
pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    #[cfg(feature = "render")]
    return render_frame(args);
    #[cfg(not(feature = "render"))]
    {
        let _ = args;
        Err(super::MissingFeature {
            what: "render",
            feature: "render",
        }
        .into())
    }
}

/// The frame, rendered on the offscreen GPU renderer.
#[cfg(feature = "render")]
fn render_frame(args: &RenderArgs) -> anyhow::Result<()> {
    use std::sync::Arc;

    use anyhow::Context;
    use blendchair::InputError;
    use blendchair::input::UserSpec;
    use blendchair::render::{Camera, FrameInput, OffscreenRenderer};
    use blendchair::scene::Scene;
    use blendchair::sim::{Sim, SimConfig};
    use glam::UVec2;

    let scene = Arc::new(Scene::load(&args.scene)?);
    if !(args.at.is_finite() && args.at >= 0.0) {
        return Err(
            InputError::value("--at", format!("expected seconds ≥ 0, got {}", args.at)).into(),
        );
    }
    if args.width == 0 || args.height == 0 {
        return Err(
            InputError::value("--width/--height", "the frame needs at least 1×1 pixels").into(),
        );
    }
    let start = super::pose_arg(args.pose.as_deref())?;
    let assist_at = blendchair::input::AssistAt::parse(Some(&args.assist_at))?.as_override();
    let user = UserSpec::parse(&args.user, assist_at, None, None)?;
    let params = args.config.load()?;
    let config = SimConfig {
        start,
        ..args.assist.sim_config(&params, args.seed)?
    };
    let user = user.build_with(&config.chair, config.rates.control_hz, &params.users)?;
    let mut sim =
        Sim::new(scene.clone(), config, user).map_err(|e| super::sim_error(e, "--scene/--pose"))?;
    sim.step();
    sim.run_for(args.at);
    let frame = FrameInput::from_sim(&sim);
    let mut renderer = OffscreenRenderer::new(args.width, args.height)?;
    let camera = Camera::fit_scene(&scene, UVec2::new(args.width, args.height));
    let image = renderer.render(&camera, &frame)?;
    image
        .write_png(&args.out)
        .with_context(|| format!("writing the frame {}", args.out.display()))?;
    let pose = sim.pose();
    println!(
        "{}: {}×{} frame at t = {:.2} s, chair at ({:.2}, {:.2}, {:.0}°), on {} → {}",
        scene.name(),
        args.width,
        args.height,
        sim.time(),
        pose.x,
        pose.y,
        pose.theta.to_degrees(),
        renderer.describe(),
        args.out.display()
    );
    Ok(())
}
