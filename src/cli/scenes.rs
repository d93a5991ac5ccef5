//! `blendchair scenes generate`: writes a deterministic set of generated scenes
//! ([`blendchair::scene::generate`]) and its `index.csv`.

use std::path::PathBuf;

use anyhow::Context;
use blendchair::InputError;
use blendchair::scene::generate::{FamilyChoice, MAX_COUNT, generate_set, index_csv};

#[derive(clap::Args, Debug)]
pub struct ScenesArgs {
    #[command(subcommand)]
    pub command: ScenesCommand,
}

#[derive(clap::Subcommand, Debug)]
pub enum ScenesCommand {
    /// Write N generated scenes (RON) and DIR/index.csv; the same seed gives the same files.
    Generate(GenerateArgs),
}

#[derive(clap::Args, Debug)]
pub struct GenerateArgs {
    /// Family: room, corridor, hallway, multi-door, clutter, closed-door, narrow-gap,
    /// no-opening, or all (scene i from the i-th family in turn).
    #[arg(long, default_value = "all")]
    pub family: String,
    /// How many scenes.
    #[arg(long, default_value_t = 16)]
    pub count: usize,
    /// Seed: scene i of a family is a function of (family, seed, i) alone.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output directory (created if missing; files of the same names are replaced).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: &ScenesArgs) -> anyhow::Result<()> {
    match &args.command {
        ScenesCommand::Generate(a) => generate(a),
    }
}

fn generate(args: &GenerateArgs) -> anyhow::Result<()> {
    let choice = FamilyChoice::parse(&args.family)?;
    if args.count == 0 || args.count > MAX_COUNT {
        return Err(InputError::value(
            "--count",
            format!("must be from 1 to {MAX_COUNT}, got {}", args.count),
        )
        .into());
    }
    if args.out.exists() && !args.out.is_dir() {
        return Err(InputError::new(&args.out, "--out must be a directory, not a file").into());
    }
    let set = generate_set(choice, args.count, args.seed)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    for g in &set {
        let path = args.out.join(&g.info.file);
        blendchair::error::write_atomically(&path, g.text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let infos: Vec<_> = set.into_iter().map(|g| g.info).collect();
    let index = args.out.join("index.csv");
    let bytes = index_csv(&infos).context("formatting index.csv")?;
    blendchair::error::write_atomically(&index, &bytes)
        .with_context(|| format!("writing {}", index.display()))?;
    println!(
        "{} scenes ({}, seed {}) in {}\nindex: {}",
        infos.len(),
        args.family,
        args.seed,
        args.out.display(),
        index.display()
    );
    Ok(())
}
