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
    #[command(flatten)]
    pub config: super::ConfigArg,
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
    let md = barn::summary_markdown(&runs, robot.name(), config.chair.width);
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
