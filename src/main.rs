//! The `blendchair` command: a thin front end over the library.
//!
//! Every subcommand is listed whatever the build; one whose cargo feature is missing
//! (`render`, `evaluate --frames`: `render`; `drive`: `live`; `ros2`: `ros2`) exits with code 2 and says so.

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

// Parsed once per process: the size of `evaluate`'s many flags (with `--shard` and `merge`)
// costs nothing worth a box.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand, Debug)]
enum Command {
    /// Run one headless episode and print a summary.
    Run(cli::run::RunArgs),
    /// Render a top-down frame of a scene (offscreen, wgpu) to a PNG (feature `render`).
    Render(cli::render::RenderArgs),
    /// Drive the chair live in a window (feature `live`; keyboard; gamepad with `--features gamepad`).
    #[command(after_help = cli::drive::CONTROLS)]
    Drive(cli::drive::DriveArgs),
    /// Run the evaluation campaign and write metrics.csv and report.md.
    Evaluate(cli::evaluate::EvaluateArgs),
    /// Detect doorways in the depth cloud at a pose.
    Detect(cli::detect::DetectArgs),
    /// Write what the chair perceives at a pose: point cloud (PLY), occupancy and costmap (PGM, CSV).
    Inspect(cli::inspect::InspectArgs),
    /// Record demonstrations with the scripted teacher.
    Teach(cli::teach::TeachArgs),
    /// Fit the GMM to demonstrations and write the model file.
    Train(cli::train::TrainArgs),
    /// Query a model's GMR: σ_l, σ_r for rows of d_l, d_f, d_r, v_x.
    Gmr(cli::gmr::GmrArgs),
    /// Draw Fig. 4: σ_l/σ_r wedges along a path through the doorway and σ maps over (d_l, d_r).
    Fig4(cli::fig4::Fig4Args),
    /// Generated scenes: `scenes generate` writes a deterministic set and its index.csv.
    Scenes(cli::scenes::ScenesArgs),
    /// Compare the learning forms by leave-one-scene-out cross-validation.
    Cv(cli::cv::CvArgs),
    /// The BARN benchmark: each world from its start to its goal, planner only; results.csv, summary.md.
    Barn(cli::barn::BarnArgs),
    /// Import a world from another simulator: `import gazebo WORLD --out SCENE.ron`.
    Import(cli::import::ImportArgs),
    /// The parameters file: `config defaults` writes every field, `config check` validates one.
    Config(cli::config::ConfigArgs),
    /// ROS 2 (feature `ros2`): `ros2 bridge` blends on a real chair's topics, `ros2 sim` runs the simulator as a ROS 2 robot.
    Ros2(cli::ros2::Ros2Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Like any Unix filter, end quietly when the reader of stdout goes away (`… | head`):
    // Rust's runtime ignores SIGPIPE, so every `println!` after the reader closed panicked
    // with exit code 101. Not for the ROS 2 nodes, whose sockets must see EPIPE as an error.
    #[cfg(unix)]
    if !matches!(cli.command, Command::Ros2(_)) {
        // SAFETY: `signal` with SIG_DFL installs no handler code; it is called before any
        // other thread exists.
        unsafe {
            libc::signal(libc::SIGPIPE, libc::SIG_DFL);
        }
    }
    let result = match &cli.command {
        // Refused before the campaign runs, not after.
        Command::Evaluate(a) if a.frames && !cfg!(feature = "render") => Err(cli::MissingFeature {
            what: "evaluate --frames",
            feature: "render",
        }
        .into()),
        Command::Run(a) => cli::run::run(a),
        Command::Teach(a) => cli::teach::run(a),
        Command::Evaluate(a) => cli::evaluate::run(a),
        Command::Render(a) => cli::render::run(a),
        Command::Detect(a) => cli::detect::run(a),
        Command::Inspect(a) => cli::inspect::run(a),
        Command::Drive(a) => cli::drive::run(a),
        Command::Train(a) => cli::train::run(a),
        Command::Gmr(a) => cli::gmr::run(a),
        Command::Fig4(a) => cli::fig4::run(a),
        Command::Scenes(a) => cli::scenes::run(a),
        Command::Cv(a) => cli::cv::run(a),
        Command::Config(a) => cli::config::run(a),
        Command::Import(a) => cli::import::run(a),
        Command::Barn(a) => cli::barn::run(a),
        Command::Ros2(a) => cli::ros2::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            // Bad input (a file or value the user gave) is exit code 2, like clap's usage errors;
            // so is a command this build lacks.
            if e.chain().any(|c| {
                blendchair::error::input_error_in(c).is_some()
                    || c.downcast_ref::<cli::MissingFeature>().is_some()
            }) {
                ExitCode::from(blendchair::InputError::EXIT_CODE)
            } else {
                ExitCode::from(blendchair::error::ConfigError::EXIT_CODE)
            }
        }
    }
}
