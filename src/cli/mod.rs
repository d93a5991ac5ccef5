//! Command-line front end: one module per subcommand. Only this binary uses `anyhow`.
//!
//! Every subcommand is always listed; in a build without the `render` feature, `render` and
//! `evaluate --frames` exit with code 2 and a [`MissingFeature`] message, and so does `drive`
//! without `live`.

pub mod barn;
pub mod config;
pub mod cv;
pub mod detect;
pub mod drive;
pub mod evaluate;
pub mod fig4;
pub mod gmr;
pub mod import;
pub mod inspect;
pub mod render;
pub mod ros2;
pub mod run;
pub mod scenes;
pub mod teach;
pub mod train;

use std::path::PathBuf;

use blendchair::InputError;
use blendchair::geom::Pose2;

/// A command (or option) this binary was built without: exit code 2, like bad input.
#[derive(Debug, thiserror::Error)]
#[error(
    "built without the `{feature}` feature: `{what}` needs it; rebuild with `cargo build --release --features {feature}` (on by default)"
)]
pub struct MissingFeature {
    /// The command or option that needs the feature.
    pub what: &'static str,
    /// The cargo feature.
    pub feature: &'static str,
}

/// `--config FILE`, shared by every command that runs the simulation.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ConfigArg {
    /// Parameters file (RON; `blendchair config defaults` writes every field with its
    /// documentation). Every field is optional; a flag given explicitly overrides the file.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Robot preset: `chair` (the default) or `jackal` (BARN's robot, 0.508 × 0.430 m,
    /// 2 m/s): footprint, limits, planner speeds, inflation and sensor mounts together
    /// (`blendchair::config::robot`); `--config` is laid over it.
    #[arg(long, value_name = "ROBOT")]
    pub robot: Option<String>,
}

impl ConfigArg {
    /// The preset's configuration with the file (validated) laid over it, or the preset
    /// alone without `--config`.
    pub fn load(&self) -> Result<blendchair::config::Config, InputError> {
        let base = self.robot()?.config();
        match &self.config {
            Some(path) => blendchair::config::Config::load_over(path, &base),
            None => Ok(base),
        }
    }

    /// The `--robot` preset.
    pub fn robot(&self) -> Result<blendchair::config::robot::Robot, InputError> {
        match &self.robot {
            None => Ok(blendchair::config::robot::Robot::Chair),
            Some(r) => blendchair::config::robot::Robot::parse(r)
                .map_err(|m| InputError::value("--robot", m)),
        }
    }
}

/// The blender options shared by `run`, `render`, `drive` (through [`AssistArgs`]) and
/// `ros2 bridge`.
#[derive(clap::Args, Debug, Clone)]
pub struct BlenderArgs {
    /// Blender while assistance runs: variance (the paper), distance, constant, user, planner.
    #[arg(long, default_value = "variance")]
    pub blend: String,
    /// The learned model (JSON) for `--blend variance`.
    #[arg(long, default_value = "assets/model.json")]
    pub model: PathBuf,
    /// Read the model as this learning form instead of the file's own `form`: a split file
    /// as paper, total-variance, floored-paper or floored-total, a `signed` file as signed or
    /// signed-semi; the proximity and mirrored forms read only as themselves (see
    /// `blendchair::learning::form`).
    #[arg(long, value_name = "FORM")]
    pub sigma_form: Option<blendchair::learning::Form>,
    /// The variance blender's σ multiplier (the paper's 3 in β = exp(−|Δω|/3σ)); overrides
    /// `assist.blend.sigma_multiplier` of `--config` (default 3).
    #[arg(long, value_name = "K")]
    pub sigma_multiplier: Option<f32>,
    /// The distance blender's gain; overrides `assist.blend.distance_gain` of `--config`
    /// (default 2).
    #[arg(long, value_name = "GAIN")]
    pub distance_gain: Option<f32>,
}

impl BlenderArgs {
    /// The assistance configuration of `--blend` and `--model` with its doorway source
    /// (the model is loaded and checked).
    pub fn assist_config(&self, doorway: &str) -> anyhow::Result<blendchair::sim::AssistConfig> {
        run::assist_config(&self.blend, &self.model, doorway, self.sigma_form)
    }

    /// `base` with `--sigma-multiplier` and `--distance-gain` laid over it, checked (a bad
    /// value names its flag).
    pub fn blend_params(
        &self,
        mut base: blendchair::blend::BlendParams,
    ) -> Result<blendchair::blend::BlendParams, InputError> {
        if let Some(k) = self.sigma_multiplier {
            base.sigma_multiplier = k;
        }
        if let Some(g) = self.distance_gain {
            base.distance_gain = g;
        }
        base.validate().map_err(|e| {
            let flag = if e.parameter.ends_with("distance_gain") {
                "--distance-gain"
            } else {
                "--sigma-multiplier"
            };
            InputError::value(flag, e.message)
        })?;
        Ok(base)
    }
}

/// The assistance options shared by `run`, `render` and `drive`.
#[derive(clap::Args, Debug, Clone)]
pub struct AssistArgs {
    #[command(flatten)]
    pub blender: BlenderArgs,
    /// Where the doorway goal comes from: `detector` (the depth-cloud detector) or `truth`
    /// (the scene's ground truth, an oracle for ablations).
    #[arg(long, default_value = "detector")]
    pub doorway: String,
}

impl AssistArgs {
    /// The assistance configuration these options describe over the parameters of
    /// `params` (the model is loaded and checked; explicit flags override the file).
    pub fn config(
        &self,
        params: &blendchair::config::Config,
    ) -> anyhow::Result<blendchair::sim::AssistConfig> {
        let mut a = self.blender.assist_config(&self.doorway)?;
        params.assist.apply(&mut a);
        a.blend = self.blender.blend_params(a.blend)?;
        Ok(a)
    }

    /// The simulation configuration of `params` with these assistance options and `seed`.
    pub fn sim_config(
        &self,
        params: &blendchair::config::Config,
        seed: u64,
    ) -> anyhow::Result<blendchair::sim::SimConfig> {
        let mut s = params.sim_config();
        s.assist = self.config(params)?;
        s.seed = seed;
        Ok(s)
    }
}

/// A simulation that cannot be built, as the command line reports it: the user's mistake
/// (start pose, missing model) as an [`InputError`] at `place` (exit 2), a parameter set
/// wrong in code as a [`blendchair::error::ConfigError`] (a bug: exit 1).
pub fn sim_error(e: blendchair::sim::SimError, place: &str) -> anyhow::Error {
    match e.classify(place) {
        Ok(input) => input.into(),
        Err(bug) => bug.into(),
    }
}

/// Parses an optional `--pose x,y,theta_deg`.
pub fn pose_arg(s: Option<&str>) -> Result<Option<Pose2>, InputError> {
    s.map(blendchair::geom::parse_pose_deg)
        .transpose()
        .map_err(|m| InputError::value("--pose", m))
}
