//! `blendchair import gazebo WORLD --out SCENE.ron`: a Gazebo SDF world as a scene
//! ([`blendchair::scene::gazebo`]).

use std::path::PathBuf;

use anyhow::Context;
use blendchair::InputError;
use blendchair::chair::ChairParams;
use blendchair::scene::{Scene, StartPose, gazebo};

#[derive(clap::Args, Debug)]
pub struct ImportArgs {
    #[command(subcommand)]
    pub command: ImportCommand,
}

#[derive(clap::Subcommand, Debug)]
pub enum ImportCommand {
    /// Import the static box and cylinder collisions of a Gazebo SDF world as a RON scene.
    Gazebo(GazeboArgs),
}

#[derive(clap::Args, Debug)]
pub struct GazeboArgs {
    /// The world file (SDF, e.g. `world_0.world`).
    pub world: PathBuf,
    /// The scene's start pose `x,y,theta_deg` (an SDF world has none; default the origin).
    #[arg(long, default_value = "0,0,0")]
    pub start: String,
    /// The scene file to write (RON).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: &ImportArgs) -> anyhow::Result<()> {
    match &args.command {
        ImportCommand::Gazebo(a) => import_gazebo(a),
    }
}

fn import_gazebo(args: &GazeboArgs) -> anyhow::Result<()> {
    // Checked by the shared parser; the heading is kept in degrees as written.
    blendchair::geom::parse_pose_deg(&args.start).map_err(|m| InputError::value("--start", m))?;
    let v: Vec<f32> = args
        .start
        .split(',')
        .map(|p| p.trim().parse().unwrap_or(0.0))
        .collect();
    let start = StartPose {
        x: v[0],
        y: v[1],
        theta_deg: v[2],
    };
    let import = gazebo::load_world(&args.world, start)?;
    let text = import
        .to_ron(&args.world)
        .map_err(|m| InputError::new(&args.world, m))?;
    // Validated as it will be loaded, before anything is written.
    let scene = Scene::from_import(import.clone(), &args.world, &ChairParams::default())?;
    blendchair::error::write_atomically(&args.out, text.as_bytes())
        .with_context(|| format!("writing {}", args.out.display()))?;
    for w in &import.report.warnings() {
        eprintln!("warning: {}: {w}", args.world.display());
    }
    println!(
        "{}: {} boxes, {} cylinders ({} solids) → {}",
        args.world.display(),
        import.report.boxes,
        import.report.cylinders,
        scene.solids.len(),
        args.out.display()
    );
    Ok(())
}
