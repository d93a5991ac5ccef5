//! `blendchair inspect`: what the chair perceives at a pose, as files a person can open:
//! the depth point cloud (PLY), the occupancy grid and the costmap (PGM and CSV).

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Context;
use blendchair::input::UserSpec;
use blendchair::scene::Scene;
use blendchair::sensors::depth;
use blendchair::sim::{Sim, SimConfig};
use rand::SeedableRng;

#[derive(clap::Args, Debug)]
pub struct InspectArgs {
    /// Scene file (RON).
    #[arg(long)]
    pub scene: PathBuf,
    /// Chair pose `x,y,theta_deg` (default: the scene's start).
    #[arg(long)]
    pub pose: Option<String>,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Seconds of standing still to let the grid fill before writing.
    #[arg(long, default_value_t = 1.0)]
    pub settle: f32,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub config: super::ConfigArg,
}

pub fn run(args: &InspectArgs) -> anyhow::Result<()> {
    let scene = Arc::new(Scene::load(&args.scene)?);
    let start = super::pose_arg(args.pose.as_deref())?;
    let user = UserSpec::parse("idle", Some(None), None, None)?.build()?;
    let config = SimConfig {
        seed: args.seed,
        start,
        ..args.config.load()?.sim_config()
    };
    let mut sim =
        Sim::new(scene.clone(), config.clone(), user).map_err(|e| super::sim_error(e, "--pose"))?;
    sim.run_for(args.settle.max(0.0));
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let pose = sim.pose();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(args.seed);
    let cloud = depth::capture(&scene, pose, &config.perception.depth, &mut rng);
    let files = [
        (
            "cloud.ply",
            "depth point cloud, chair frame (x forward, y left, z up), m",
        ),
        (
            "occupancy.pgm",
            "occupancy grid: white free, black occupied, grey unknown",
        ),
        ("occupancy.csv", "occupancy grid values"),
        ("costmap.pgm", "inflated costmap (Nav2 costs, 254 lethal)"),
        ("costmap.csv", "costmap values"),
    ];
    depth::write_ply(&args.out.join(files[0].0), &cloud).context("writing cloud.ply")?;
    let p = sim
        .perception()
        .context("perception is off in this configuration")?;
    p.grid
        .write_pgm(&args.out.join(files[1].0))
        .context("writing occupancy.pgm")?;
    p.grid
        .write_csv(&args.out.join(files[2].0))
        .context("writing occupancy.csv")?;
    p.costmap
        .write_pgm(&args.out.join(files[3].0))
        .context("writing costmap.pgm")?;
    p.costmap
        .write_csv(&args.out.join(files[4].0))
        .context("writing costmap.csv")?;
    let f = sim.features();
    println!(
        "{} at ({:.2}, {:.2}, {:.0}°): d_l {:.2} m, d_f {:.2} m, d_r {:.2} m; {} valid depth points",
        scene.name(),
        pose.x,
        pose.y,
        pose.theta.to_degrees(),
        f.d_l,
        f.d_f,
        f.d_r,
        cloud.valid_count()
    );
    for (name, what) in files {
        println!("  {}: {what}", args.out.join(name).display());
    }
    Ok(())
}
