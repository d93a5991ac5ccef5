//! The `blendchair` command: a thin front end over the library.

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Simulator and shared controller for an assistive powered wheelchair.
#[derive(Parser, Debug)]
#[command(name = "blendchair", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run one headless episode and print a summary.
    Run(cli::run::RunArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Run(a) => cli::run::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            // Bad input (a file or value the user gave) is exit code 2, like clap's usage errors.
            if e.chain()
                .any(|c| c.downcast_ref::<blendchair::InputError>().is_some())
            {
                ExitCode::from(2)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
