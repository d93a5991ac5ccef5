//! `blendchair evaluate`: the campaign, its metrics, its report.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Context;
use blendchair::InputError;
use blendchair::blend::BlendMode;
use blendchair::eval::{Campaign, EpisodeParams, report};
use blendchair::input::UserSpec;
use blendchair::learning::{Components, demo, gmm, train_form_from};
use blendchair::scene::Scene;

#[derive(clap::Args, Debug)]
pub struct EvaluateArgs {
    /// Scene files (default: the paper's four).
    #[arg(long, num_args = 1.., default_values = ["scenes/open_doorway.ron", "scenes/wall_left.ron", "scenes/wall_right.ron", "scenes/hallway.ron"])]
    pub scenes: Vec<PathBuf>,
    /// Blenders (default: all four).
    #[arg(long, num_args = 1.., default_values = ["variance", "distance", "user", "planner"])]
    pub blend: Vec<String>,
    /// User models (default: the stress tests, cooperative, tremor, inattentive).
    #[arg(long, num_args = 1.., default_values = ["hard-left@exit", "hard-right@exit", "cooperative", "tremor", "inattentive"])]
    pub users: Vec<String>,
    /// Start poses per scene.
    #[arg(long, default_value_t = 8)]
    pub starts: usize,
    /// Start poses per configuration in the sweeps and the learning curve (0: no sweeps).
    #[arg(long, default_value_t = 1)]
    pub sweep_starts: usize,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The variance blender's model.
    #[arg(long, default_value = "assets/model.json")]
    pub model: PathBuf,
    /// Read the model as this learning form instead of the file's own `form` (see `run`);
    /// the learning curve trains the same form.
    #[arg(long, value_name = "FORM")]
    pub sigma_form: Option<blendchair::learning::Form>,
    /// Demonstrations for the learning curve (trained on 1, 2, 4, 6 per scene).
    #[arg(long, default_value = "assets/demos")]
    pub demos: PathBuf,
    /// Where the doorway goal comes from: detector or truth.
    #[arg(long, default_value = "detector")]
    pub doorway: String,
    /// Output directory for metrics.csv and report.md.
    #[arg(long, default_value = "out/evaluation")]
    pub out: PathBuf,
    /// Longest episode, s.
    #[arg(long, default_value_t = 40.0)]
    pub timeout: f32,
    /// Also render image sequences (PNG, 5 frames per second of simulated time) of the first
    /// start of every scene × user with the variance blender, into OUT/frames/.
    #[arg(long)]
    pub frames: bool,
}

/// Without the `render` feature there is no offscreen renderer (`main` refuses
/// `--frames` before the campaign runs; this is the same refusal for any other caller).
#[cfg(not(feature = "render"))]
fn write_frames(
    _campaign: &Campaign,
    _params: &EpisodeParams,
    _dir: &std::path::Path,
) -> anyhow::Result<usize> {
    Err(super::MissingFeature {
        what: "evaluate --frames",
        feature: "render",
    }
    .into())
}

/// Re-runs the variance blender's first episodes, rendering frames offscreen.
#[cfg(feature = "render")]
fn write_frames(
    campaign: &Campaign,
    params: &EpisodeParams,
    dir: &std::path::Path,
) -> anyhow::Result<usize> {
    use blendchair::render::{Camera, FrameInput, OffscreenRenderer};
    let (w, h) = (960u32, 540u32);
    let mut renderer = OffscreenRenderer::new(w, h)?;
    let mut count = 0;
    for spec in campaign.first_episodes(BlendMode::Variance) {
        let seq = dir.join(format!(
            "{}_{}",
            spec.scene.name(),
            spec.user.name().replace('@', "_")
        ));
        std::fs::create_dir_all(&seq).with_context(|| format!("creating {}", seq.display()))?;
        let camera = Camera::fit_scene(&spec.scene, glam::UVec2::new(w, h));
        let mut error = None;
        let mut n = 0usize;
        blendchair::eval::run_episode_observed(&spec, params, &mut |sim| {
            if error.is_some() || sim.ticks() % 20 != 0 {
                return;
            }
            let path = seq.join(format!("{n:04}.png"));
            let result = renderer
                .render(&camera, &FrameInput::from_sim(sim))
                .map_err(anyhow::Error::from)
                .and_then(|img| img.write_png(&path).map_err(anyhow::Error::from));
            match result {
                Ok(()) => n += 1,
                Err(e) => error = Some(e.context(format!("rendering {}", path.display()))),
            }
        });
        if let Some(e) = error {
            return Err(e);
        }
        count += n;
    }
    Ok(count)
}

pub fn run(args: &EvaluateArgs) -> anyhow::Result<()> {
    let scenes = args
        .scenes
        .iter()
        .map(|p| Scene::load(p).map(Arc::new))
        .collect::<Result<Vec<_>, _>>()?;
    let blends = args
        .blend
        .iter()
        .map(|b| BlendMode::parse(b).map_err(|m| InputError::value("--blend", m)))
        .collect::<Result<Vec<_>, _>>()?;
    let users = args
        .users
        .iter()
        .map(|u| UserSpec::parse(u, Some(Some(0.0)), None, None))
        .collect::<Result<Vec<_>, _>>()?;
    if args.starts == 0 {
        return Err(InputError::value("--starts", "must be at least 1").into());
    }
    // The model is checked before any episode runs.
    let assist =
        crate::cli::run::assist_config("variance", &args.model, &args.doorway, args.sigma_form)?;
    let model = assist.model.clone().expect("variance has a model");
    let mut learning_curve = Vec::new();
    if args.sweep_starts > 0 {
        let demos = demo::load_demo_dir(&args.demos)?;
        for n in [1usize, 2, 4, 6] {
            let mut subset = Vec::new();
            let mut per_scene = std::collections::BTreeMap::<String, usize>::new();
            for d in &demos {
                let c = per_scene.entry(d.meta.scene.clone()).or_default();
                if *c < n {
                    *c += 1;
                    subset.push(d.clone());
                }
            }
            let trained = train_form_from(
                &subset,
                model.form(),
                Components::Fixed(3),
                &gmm::EmParams {
                    seed: args.seed,
                    ..gmm::EmParams::default()
                },
            )
            .with_context(|| {
                format!("training the learning-curve model on {n} demonstrations per scene")
            })?;
            learning_curve.push((n, Arc::new(trained.variance)));
        }
    }
    let campaign = Campaign {
        scenes,
        blends,
        users,
        starts: args.starts,
        seed: args.seed,
        model,
        assist,
        params: EpisodeParams {
            timeout: args.timeout,
            ..EpisodeParams::default()
        },
        gain_sweep: if args.sweep_starts > 0 {
            vec![0.25, 0.5, 1.0, 2.0, 4.0]
        } else {
            Vec::new()
        },
        sigma_sweep: if args.sweep_starts > 0 {
            vec![1.0, 2.0, 3.0]
        } else {
            Vec::new()
        },
        learning_curve,
        sweep_starts: args.sweep_starts,
        chair: blendchair::sim::SimConfig::default().chair,
    };
    let n = campaign.episode_count();
    let bar = indicatif::ProgressBar::new(n as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} episodes, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let result = campaign.run(&|| bar.inc(1));
    bar.finish_and_clear();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let metrics = args.out.join("metrics.csv");
    report::write_metrics(&metrics, &result.main)
        .with_context(|| format!("writing {}", metrics.display()))?;
    let text = report::render(&result, "blendchair evaluation");
    let report_path = args.out.join("report.md");
    blendchair::error::write_atomically(&report_path, text.as_bytes())
        .with_context(|| format!("writing {}", report_path.display()))?;
    let plots = args.out.join("plots");
    std::fs::create_dir_all(&plots).with_context(|| format!("creating {}", plots.display()))?;
    let mut n_plots = 0usize;
    for (scene, blend, user, trace) in &result.traces {
        if blend != "variance" || trace.t.is_empty() {
            continue;
        }
        let distance = result
            .traces
            .iter()
            .find(|(s, b, u, _)| s == scene && b == "distance" && u == user)
            .map(|x| &x.3);
        let file = plots.join(format!("{scene}_{}.png", user.replace('@', "_")));
        blendchair::eval::plot::fig5(
            &file,
            &format!("{scene} {}", user.replace('@', " at ")),
            trace,
            distance,
        )
        .with_context(|| format!("writing {}", file.display()))?;
        n_plots += 1;
    }
    if args.frames {
        let dir = args.out.join("frames");
        let n = write_frames(&campaign, &campaign.params, &dir)?;
        println!("frames: {n} in {}", dir.display());
    }
    let c = report::claims(&result);
    println!(
        "{} episodes in {:.1} s; C1: {} collisions of `variance` under stress in {} episodes",
        result.episodes, result.wall_seconds, c.c1_collisions, c.c1_episodes
    );
    println!(
        "report: {}\nmetrics: {}\nplots: {n_plots} in {}",
        report_path.display(),
        metrics.display(),
        plots.display()
    );
    Ok(())
}
