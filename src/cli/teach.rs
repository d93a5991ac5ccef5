//! `blendchair teach`: the scripted teacher records demonstrations in each scene.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, bail};
use blendchair::InputError;
use blendchair::chair::ChairParams;
use blendchair::geom::Pose2;
use blendchair::learning::demo::{DemoMeta, DemoSource, DemoWriter, SpeedClass};
use blendchair::scene::Scene;
use blendchair::sim::{Sim, SimConfig};
use blendchair::teach::{
    TeachPlan, TeachSpeed, Teacher, TeacherParams, exit_candidates, footprint_clearance,
};
use rand::{Rng, SeedableRng};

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
}

pub fn run(args: &TeachArgs) -> anyhow::Result<()> {
    let chair = ChairParams::default();
    let params = TeacherParams::default();
    let mut total = 0;
    for path in &args.scenes {
        let scene = Arc::new(Scene::load(path)?);
        if scene.truth.is_none_or(|d| d.closed) {
            return Err(InputError::at(
                path,
                "target_doorway",
                "the teacher needs a scene with an open target doorway",
            )
            .into());
        }
        let exits = exit_candidates(&scene, &chair, params.margin);
        if exits.is_empty() {
            bail!(
                "{}: no reachable exit pose past the doorway",
                path.display()
            );
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(args.seed ^ (total as u64 + 1));
        for i in 0..args.per_scene {
            let exit = exits[i % exits.len()];
            let speed = if i % 2 == 0 {
                TeachSpeed::Slow
            } else {
                TeachSpeed::Moderate
            };
            // Vary the start: up to ±0.4 m sideways, ±0.5 m along, ±15° (kept clear of walls).
            let start = (0..50)
                .map(|_| {
                    let s = scene.start;
                    let p = s.position()
                        + s.left() * rng.random_range(-0.4..0.4)
                        + s.forward() * rng.random_range(-0.5..0.3);
                    Pose2::new(
                        p.x,
                        p.y,
                        s.theta + rng.random_range(-15f32..15.0).to_radians(),
                    )
                })
                .find(|p| footprint_clearance(&scene, &chair, *p) > 0.3)
                .unwrap_or(scene.start);
            let plan = TeachPlan {
                exit,
                speed,
                phase: i as f32 * 1.3,
            };
            let seed = args.seed.wrapping_add(total as u64);
            let config = SimConfig {
                seed,
                start: Some(start),
                ..SimConfig::default()
            };
            let mut sim = Sim::new(
                scene.clone(),
                config,
                Box::new(Teacher::new(params, chair, plan)),
            )
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
            let file = args.out.join(format!("{}_{i:02}.csv", scene.name()));
            let mut meta = DemoMeta::new(
                scene.name(),
                start,
                if speed == TeachSpeed::Slow {
                    SpeedClass::Slow
                } else {
                    SpeedClass::Moderate
                },
                DemoSource::Teacher,
            );
            meta.exit = Some(exit);
            meta.seed = Some(seed);
            meta.notes = format!(
                "scripted teacher, exit {} of {}",
                i % exits.len(),
                exits.len()
            );
            let writer = DemoWriter::create(&file, &meta)
                .with_context(|| format!("creating {}", file.display()))?;
            sim.start_recording(writer);
            while sim.time() < args.max_seconds {
                sim.run_for(0.5);
                let arrived = sim.pose().position().distance(exit.position()) < 0.5
                    && sim.velocity().v.abs() < 0.02
                    && sim.time() > 2.0;
                if arrived {
                    break;
                }
            }
            let (writer, err) = sim.stop_recording();
            if let Some(e) = err {
                bail!("writing {}: {e}", file.display());
            }
            let rows = writer
                .map(|w| w.finish())
                .transpose()
                .with_context(|| format!("finishing {}", file.display()))?
                .unwrap_or(0);
            if !sim.collisions().is_empty() {
                bail!(
                    "{}: the teacher collided in demonstration {i} ({:?}); nothing was kept",
                    path.display(),
                    sim.collisions()[0]
                );
            }
            println!(
                "{}: {rows} samples, {:.1} s, {:?}, min clearance {:.3} m",
                file.display(),
                sim.time(),
                speed,
                sim.odometry().min_clearance
            );
            total += 1;
        }
    }
    println!("{total} demonstrations in {}", args.out.display());
    Ok(())
}
