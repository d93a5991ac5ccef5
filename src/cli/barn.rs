//! `blendchair barn`: the BARN benchmark's protocol on a directory of its worlds
//! ([`blendchair::eval::barn`]): `results.csv`, `summary.md` and a map of each failed run.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use blendchair::InputError;
use blendchair::eval::barn::{self, BarnProtocol, FailureFigure, Outcome};

#[derive(clap::Args, Debug)]
pub struct BarnArgs {
    /// Directory of BARN worlds (`world_N.world`, Gazebo SDF).
    #[arg(long)]
    pub worlds: PathBuf,
    /// Directory of their reference paths (`path_N.npy`).
    #[arg(long)]
    pub paths: PathBuf,
    /// Runs per world (each on its own seed).
    #[arg(long, default_value_t = 1)]
    pub runs: u32,
    /// Only the first N worlds (by index).
    #[arg(long)]
    pub limit: Option<usize>,
    /// Output directory: results.csv, summary.md, failures/world_N-run_K.png (+ .svg).
    #[arg(long)]
    pub out: PathBuf,
    /// Write no failure maps.
    #[arg(long)]
    pub no_figures: bool,
    /// Also run shared control in clutter: each world with every user of `--users`, each
    /// blender of `--blend` mixing the user with the planner toward the goal; `shared.csv`
    /// (the evaluation's metrics rows, `scene` = `world_N`) and a section of `summary.md`.
    #[arg(long)]
    pub shared: bool,
    /// Blenders of the shared-control runs (`user`: the user alone, the reference).
    #[arg(long, num_args = 1.., default_values = ["variance", "constant", "distance", "user"])]
    pub blend: Vec<String>,
    /// Users of the shared-control runs, each asking for assistance from the start. BARN's
    /// worlds have no doorway, so the stress users hold the stick over `@always`.
    #[arg(long, num_args = 1.., default_values = ["cooperative", "tremor", "hard-left@always", "hard-right@always"])]
    pub users: Vec<String>,
    /// The variance blender's model.
    #[arg(long, default_value = "assets/model.json")]
    pub model: PathBuf,
    /// Demonstrations, for the constant-σ blender's σ (their overall ω spread).
    #[arg(long, default_value = "assets/demos")]
    pub demos: PathBuf,
    /// Shared-control runs with the safety guard on (default off: the paper's method).
    #[arg(long)]
    pub guard: bool,
    /// Shared-control runs with the collision monitor on (default off).
    #[arg(long)]
    pub monitor: bool,
    #[command(flatten)]
    pub config: super::ConfigArg,
}

/// The shared-control matrix the flags describe (checked before anything runs).
fn shared_matrix(
    args: &BarnArgs,
    config: &blendchair::config::Config,
) -> anyhow::Result<barn::SharedMatrix> {
    use blendchair::blend::BlendMode;
    use blendchair::input::{HumanStyle, StressTiming, UserKind, UserSpec};
    let blends = args
        .blend
        .iter()
        .map(|b| BlendMode::parse(b).map_err(|m| InputError::value("--blend", m)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut users = Vec::new();
    for u in &args.users {
        let spec = UserSpec::parse(u, Some(Some(0.0)), None, None)?;
        if matches!(
            spec.kind,
            UserKind::Human(HumanStyle::Stress {
                timing: StressTiming::During(_),
                ..
            })
        ) {
            return Err(InputError::value(
                "--users",
                format!(
                    "`{u}`: BARN's worlds have no doorway, so a stress timing of a traversal phase never holds the stick over; use @always"
                ),
            )
            .into());
        }
        if matches!(spec.kind, UserKind::Replay(_) | UserKind::Waypoints(_)) {
            return Err(InputError::value(
                "--users",
                format!(
                    "`{u}` needs per-world input; BARN's runs take scripted or human-like users"
                ),
            )
            .into());
        }
        users.push(spec);
    }
    let mut assist = crate::cli::run::assist_config("variance", &args.model, "detector", None)?;
    config.assist.apply(&mut assist);
    let demos = blendchair::learning::demo::load_demo_dir(&args.demos)?;
    crate::cli::run::set_constant_sigma(&mut assist, &demos);
    assist.guard = args.guard;
    assist.monitor = args.monitor;
    Ok(barn::SharedMatrix {
        blends,
        users,
        assist,
    })
}

pub fn run(args: &BarnArgs) -> anyhow::Result<()> {
    if args.runs == 0 || args.runs > 100 {
        return Err(InputError::value("--runs", "must be from 1 to 100").into());
    }
    if args.out.exists() && !args.out.is_dir() {
        return Err(InputError::new(&args.out, "--out must be a directory, not a file").into());
    }
    let robot = args.config.robot()?;
    let config = args.config.load()?;
    let protocol = BarnProtocol::default();
    let matrix = if args.shared {
        Some(shared_matrix(args, &config)?)
    } else {
        None
    };
    let found = barn::find_worlds(&args.worlds, &args.paths, args.limit)?;
    let t0 = Instant::now();
    let worlds = found
        .iter()
        .map(|(n, w, p)| barn::load_world(*n, w, p, &protocol, &config))
        .collect::<Result<Vec<_>, _>>()?;
    for w in &worlds {
        for warning in &w.import_warnings {
            eprintln!("warning: world_{}: {warning}", w.index);
        }
    }
    let runs = barn::run_all(&worlds, args.runs, &protocol, &config)?;
    let wall = t0.elapsed().as_secs_f64();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let csv = args.out.join("results.csv");
    blendchair::error::write_atomically(&csv, &barn::results_csv(&runs)?)
        .with_context(|| format!("writing {}", csv.display()))?;
    if !args.no_figures {
        for r in runs.iter().filter(|r| r.outcome != Outcome::Succeeded) {
            let world = worlds
                .iter()
                .find(|w| w.index == r.world)
                .expect("every run's world is loaded");
            let png = args
                .out
                .join("failures")
                .join(format!("world_{}-run_{}.png", r.world, r.run));
            let fig = FailureFigure {
                world,
                run: r,
                protocol: &protocol,
                robot: robot.name(),
            };
            blendchair::eval::figure::write(&fig, &png)
                .with_context(|| format!("writing {}", png.display()))?;
        }
    }
    let mut md = barn::summary_markdown(&runs, robot.name(), &config);
    if let Some(matrix) = &matrix {
        let shared = barn::run_shared(
            &worlds,
            matrix,
            &protocol,
            &std::sync::Arc::new(config.clone()),
        );
        let rows: Vec<_> = shared.iter().map(|r| r.metrics.clone()).collect();
        let path = args.out.join("shared.csv");
        blendchair::eval::report::write_metrics(&path, &rows)
            .with_context(|| format!("writing {}", path.display()))?;
        md.push_str(&barn::shared_markdown(
            &barn::shared_cells(&shared, matrix),
            robot.name(),
            matrix.assist.guard,
            matrix.assist.monitor,
        ));
    }
    let summary = args.out.join("summary.md");
    blendchair::error::write_atomically(&summary, md.as_bytes())
        .with_context(|| format!("writing {}", summary.display()))?;
    print!("{md}");
    println!(
        "\n{} runs in {wall:.1} s of wall time; {} and {}",
        runs.len(),
        csv.display(),
        summary.display()
    );
    Ok(())
}
