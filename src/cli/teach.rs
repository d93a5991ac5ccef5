//! `blendchair teach`: the scripted teacher records demonstrations in each scene
//! ([`blendchair::teach::campaign`]); this parses the options and prints each recording.

use std::path::PathBuf;

use anyhow::Context;
use blendchair::teach::{TeachCampaign, TeachError};

#[derive(clap::Args, Debug)]
pub struct TeachArgs {
    /// Scene files to demonstrate in (each needs a target doorway).
    #[arg(long, num_args = 1.., required = true)]
    pub scenes: Vec<PathBuf>,
    /// Demonstrations per scene (the paper: 6).
    #[arg(long, default_value_t = 6)]
    pub per_scene: usize,
    /// Output directory (CSV + JSON sidecar per demonstration).
    #[arg(long)]
    pub out: PathBuf,
    /// Seed for start-pose variation and sensor noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Longest a demonstration may take, s.
    #[arg(long, default_value_t = 45.0)]
    pub max_seconds: f32,
    #[command(flatten)]
    pub config: super::ConfigArg,
}

pub fn run(args: &TeachArgs) -> anyhow::Result<()> {
    let t0 = std::time::Instant::now();
    blendchair::sim::check_sim_seconds("--max-seconds", args.max_seconds)?;
    let params = args.config.load()?;
    let campaign = TeachCampaign {
        per_scene: args.per_scene,
        seed: args.seed,
        max_seconds: args.max_seconds,
        config: params.sim_config(),
        teacher: params.teacher,
        ..TeachCampaign::new(args.scenes.clone(), &args.out)
    };
    let report = campaign
        .run(&mut |d| {
            println!(
                "{}: {} samples, {:.1} s, {:?}, min clearance {:.3} m",
                d.file.display(),
                d.rows,
                d.seconds,
                d.speed,
                d.min_clearance
            );
        })
        .map_err(|e| match e {
            // Bad input stays an `InputError` at the top of the chain (exit code 2).
            TeachError::Input(e) => anyhow::Error::from(e),
            e => anyhow::Error::from(e),
        })?;
    println!(
        "{} demonstrations in {}",
        report.demos.len(),
        args.out.display()
    );
    let mut p = blendchair::config::provenance::Provenance::now(
        Some(&params),
        args.config.config.as_deref(),
        Some(args.seed),
    )?;
    for s in &args.scenes {
        p.input("scene", s)?;
    }
    p.wall_seconds = t0.elapsed().as_secs_f64();
    let manifest = args.out.join(blendchair::eval::manifest::MANIFEST_FILE);
    p.write(&manifest)
        .with_context(|| format!("writing {}", manifest.display()))?;
    Ok(())
}
