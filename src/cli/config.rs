//! `blendchair config`: the parameters file ([`blendchair::config`]). `defaults` writes the
//! complete built-in configuration with every field's documentation; `check` validates a
//! file and lists what it changes.

use std::path::PathBuf;

use anyhow::Context;
use blendchair::config::{Config, defaults_text};

#[derive(clap::Args, Debug)]
pub struct ConfigArgs {
    #[command(subcommand)]
    pub command: ConfigCommand,
}

#[derive(clap::Subcommand, Debug)]
pub enum ConfigCommand {
    /// Write the complete default configuration, each field with its documentation.
    Defaults {
        /// Write it here (atomically) instead of to standard output.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Validate a parameters file and list the fields it changes from the defaults.
    Check {
        /// The file (RON).
        file: PathBuf,
    },
}

pub fn run(args: &ConfigArgs) -> anyhow::Result<()> {
    match &args.command {
        ConfigCommand::Defaults { out: None } => {
            print!("{}", defaults_text());
            Ok(())
        }
        ConfigCommand::Defaults { out: Some(path) } => {
            blendchair::error::write_atomically(path, defaults_text().as_bytes())
                .with_context(|| format!("writing {}", path.display()))?;
            println!("{}: the default configuration", path.display());
            Ok(())
        }
        ConfigCommand::Check { file } => {
            let config = Config::load(file)?;
            let changes = blendchair::config::differences(&Config::default(), &config);
            println!(
                "{}: valid; {} field{} differ{} from the defaults",
                file.display(),
                changes.len(),
                if changes.len() == 1 { "" } else { "s" },
                if changes.len() == 1 { "s" } else { "" }
            );
            for d in &changes {
                println!("  {} = {} (default {})", d.field, d.b, d.a);
            }
            Ok(())
        }
    }
}
