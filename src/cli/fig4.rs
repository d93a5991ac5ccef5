//! `blendchair fig4`: the paper's Fig. 4 for a model and a scene — σ_l/σ_r wedges along the
//! planner's path through the doorway, and σ maps over (d_l, d_r) — as PNG files.
//!
//! The drawing is [`blendchair::eval::fig4`], which sees the model only as a σ function;
//! this is the one place that names the model's type.

use std::path::PathBuf;
use std::sync::Arc;

use blendchair::InputError;
use blendchair::blend::BlendParams;
use blendchair::eval::fig4::{self, Fig4Config, Fig4Error};
use blendchair::learning;
use blendchair::scene::Scene;

/// Arguments of `blendchair fig4`.
#[derive(clap::Args, Debug)]
pub struct Fig4Args {
    /// Model file written by `blendchair train`.
    #[arg(long, value_name = "FILE.json", default_value = "assets/model.json")]
    pub model: PathBuf,
    /// Scene file (RON) with a target doorway, e.g. scenes/wall_right.ron.
    #[arg(long)]
    pub scene: PathBuf,
    /// Output folder (created if missing) for fig4_wedges.png and fig4_sigma_maps.png, each
    /// with its SVG beside it.
    #[arg(long, value_name = "DIR", default_value = "out/fig4")]
    pub out: PathBuf,
    /// Read the model as this learning form instead of the file's own `form` (a split file
    /// as `paper` or `total-variance`, a signed one as `signed` or `signed-semi`).
    #[arg(long, value_name = "FORM")]
    pub sigma_form: Option<learning::Form>,
    /// k: the wedges' half-angles are k·σ rad per second of turning (the blender's σᵗ = k·σ).
    #[arg(long, default_value_t = BlendParams::default().sigma_multiplier)]
    pub sigma_multiplier: f32,
    /// Seed of the path run's sensor noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Runs `blendchair fig4`.
pub fn run(args: &Fig4Args) -> anyhow::Result<()> {
    if !(args.sigma_multiplier.is_finite() && args.sigma_multiplier > 0.0) {
        return Err(InputError::value(
            "--sigma-multiplier",
            format!("expected a positive number, got {}", args.sigma_multiplier),
        )
        .into());
    }
    let model = learning::load_model(&args.model, args.sigma_form)?;
    let scene = Arc::new(Scene::load(&args.scene)?);
    let config = Fig4Config::for_model(&args.model, args.sigma_multiplier, args.seed);
    let sigma = |x: [f32; 4]| model.sigma(x);
    let out = fig4::write_fig4(&sigma, &scene, &config, &args.out).map_err(into_anyhow)?;
    println!(
        "{}: {} wedges along {:.2} m of planner path ({}), σ maps at v_x = {:?} m/s",
        scene.name(),
        out.wedges.len(),
        out.trace.length(),
        if out.trace.reached_goal {
            "goal reached"
        } else {
            "goal NOT reached"
        },
        config.map_speeds
    );
    for f in &out.files {
        println!("  {}", f.display());
    }
    Ok(())
}

/// Keeps an `InputError` at the top of the chain, where the binary looks for it; a
/// simulation that cannot be built is classified as `run` does it.
fn into_anyhow(e: Fig4Error) -> anyhow::Error {
    match e {
        Fig4Error::Input(input) => anyhow::Error::new(input),
        Fig4Error::Sim(sim) => super::sim_error(sim, "--scene"),
        other => anyhow::Error::new(other),
    }
}
