//! `blendchair ros2 bridge|sim`: the ROS 2 front ends (feature `ros2`; without it the
//! command exits with code 2 and says so, like `drive` without `live`).
//!
//! The flags are parsed here into the library's [`blendchair::ros2`] types; the loops are
//! `blendchair::ros2::bridge_node::run` and `blendchair::ros2::sim_node::run`.

use std::path::PathBuf;

/// `ros2`'s subcommands.
#[derive(clap::Args, Debug)]
pub struct Ros2Args {
    #[command(subcommand)]
    pub command: Ros2Command,
}

#[derive(clap::Subcommand, Debug)]
pub enum Ros2Command {
    /// Run the blender on a real chair's topics: /joy + /cmd_vel_nav + /scan or /points → /cmd_vel; the depth camera + /odom → /goal_pose.
    Bridge(BridgeArgs),
    /// Run the simulator as a ROS 2 robot: /cmd_vel → /odom, /points, /camera/depth/points, /ir/range_*, /clock, /tf.
    Sim(SimArgs),
}

/// `ros2 bridge`'s options.
#[derive(clap::Args, Debug)]
pub struct BridgeArgs {
    #[command(flatten)]
    pub blender: crate::cli::BlenderArgs,
    /// sensor_msgs/Joy topic (the user's stick and the assistance button).
    #[arg(long, default_value = "/joy")]
    pub joy_topic: String,
    /// geometry_msgs/Twist topic of the autonomy (e.g. Nav2's controller).
    #[arg(long, default_value = "/cmd_vel_nav")]
    pub nav_topic: String,
    /// sensor_msgs/PointCloud2 topic for d_l, d_f, d_r (in `--base-frame`); `none` to ignore.
    #[arg(long, default_value = "/points")]
    pub points_topic: String,
    /// sensor_msgs/LaserScan topic for d_l, d_f, d_r (in `--base-frame`); `none` to ignore.
    #[arg(long, default_value = "/scan")]
    pub scan_topic: String,
    /// nav_msgs/Odometry topic for the chair's speed v_x and its pose (the doorway goal's frame).
    #[arg(long, default_value = "/odom")]
    pub odom_topic: String,
    /// sensor_msgs/PointCloud2 of the depth camera for the doorway detector: organised, the
    /// configured camera's size (perception.depth: 640×480), in `--base-frame` or
    /// `--camera-frame`; may be the `--points-topic`; `none` to turn detection off.
    #[arg(long, default_value = "/camera/depth/points")]
    pub depth_topic: String,
    /// The depth camera's optical frame (z forward, x right, y down), placed on the chair by
    /// the configured camera's mount (perception.depth; no tf lookup).
    #[arg(long, default_value = "camera_depth_optical_frame")]
    pub camera_frame: String,
    /// The blended geometry_msgs/Twist.
    #[arg(long, default_value = "/cmd_vel")]
    pub cmd_vel_topic: String,
    /// geometry_msgs/PoseStamped: the doorway goal (1 m past the doorway, in /odom's frame)
    /// while assistance is on; `none` to turn detection off.
    #[arg(long, default_value = "/goal_pose")]
    pub goal_topic: String,
    /// std_msgs/String, one JSON object a period: β, σ_l, σ_r, Δω, the mode and the inputs.
    #[arg(long, default_value = "/blendchair/diagnostics")]
    pub diagnostics_topic: String,
    /// The chair's frame: sensing must be in it (there is no tf lookup).
    #[arg(long, default_value = "base_link")]
    pub base_frame: String,
    /// Joy axis for turning (left positive).
    #[arg(long, default_value_t = 0)]
    pub joy_axis_turn: usize,
    /// Joy axis for forward (up positive).
    #[arg(long, default_value_t = 1)]
    pub joy_axis_forward: usize,
    /// Joy button that toggles assistance (Cross / A).
    #[arg(long, default_value_t = 0)]
    pub joy_button_assist: usize,
    /// `/joy` older than this stops the chair, s.
    #[arg(long, default_value_t = 0.5)]
    pub joy_timeout: f64,
    /// Sensing older than this stops the chair, s.
    #[arg(long, default_value_t = 0.5)]
    pub sensing_timeout: f64,
    /// `/cmd_vel_nav` older than this is no plan (the user drives), s.
    #[arg(long, default_value_t = 0.5)]
    pub nav_timeout: f64,
    /// Control rate, Hz.
    #[arg(long, default_value_t = 20.0)]
    pub rate: f64,
    /// Stop after this many seconds (default: run until killed).
    #[arg(long)]
    pub duration: Option<f64>,
    #[command(flatten)]
    pub config: super::ConfigArg,
}

/// `ros2 sim`'s options.
#[derive(clap::Args, Debug)]
pub struct SimArgs {
    /// Scene file (RON), e.g. scenes/open_doorway.ron.
    #[arg(long)]
    pub scene: PathBuf,
    /// Start pose `x,y,theta_deg` instead of the scene's.
    #[arg(long)]
    pub pose: Option<String>,
    /// Speed: this many times real time (1: real time; 0: as fast as it goes). Stamps and
    /// /clock are simulated time either way.
    #[arg(long, default_value_t = 1.0)]
    pub rate: f64,
    /// Simulated seconds to run (default: until killed).
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Seed for sensor noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long, default_value = "/cmd_vel")]
    pub cmd_vel_topic: String,
    #[arg(long, default_value = "/odom")]
    pub odom_topic: String,
    #[arg(long, default_value = "/points")]
    pub points_topic: String,
    /// The depth camera's organised full-resolution frame (what the doorway detector reads),
    /// in `camera_depth_optical_frame`; `none` to leave it out.
    #[arg(long, default_value = "/camera/depth/points")]
    pub depth_topic: String,
    /// Its rate, Hz (simulated time).
    #[arg(long, default_value_t = 2.0)]
    pub depth_hz: f32,
    /// The IR sensors publish on `PREFIX_0` … `PREFIX_5`.
    #[arg(long, default_value = "/ir/range")]
    pub ir_prefix: String,
    /// `/cmd_vel` older than this (simulated seconds) stops the chair.
    #[arg(long, default_value_t = 0.5)]
    pub cmd_timeout: f32,
    #[command(flatten)]
    pub config: super::ConfigArg,
}

pub fn run(args: &Ros2Args) -> anyhow::Result<()> {
    #[cfg(feature = "ros2")]
    {
        match &args.command {
            Ros2Command::Bridge(a) => imp::bridge(a),
            Ros2Command::Sim(a) => imp::sim(a),
        }
    }
    #[cfg(not(feature = "ros2"))]
    {
        let what = match &args.command {
            Ros2Command::Bridge(_) => "ros2 bridge",
            Ros2Command::Sim(_) => "ros2 sim",
        };
        Err(super::MissingFeature {
            what,
            feature: "ros2",
        }
        .into())
    }
}

#[cfg(feature = "ros2")]
mod imp {
    use std::sync::Arc;
    use std::time::Duration;

    use blendchair::InputError;
    use blendchair::ros2::bridge::{Bridge, BridgeParams};
    use blendchair::ros2::bridge_node::{self, BridgeTopics};
    use blendchair::ros2::dds::{DdsError, topic_name};
    use blendchair::ros2::joy::JoyMap;
    use blendchair::ros2::sim_node::{self, CmdVelInput, SimTopics};
    use blendchair::scene::Scene;
    use blendchair::sim::Sim;

    use super::{BridgeArgs, SimArgs};

    fn dds(e: DdsError) -> anyhow::Error {
        if e.is_input() {
            InputError::value("topic", e.to_string()).into()
        } else {
            e.into()
        }
    }

    fn topic(flag: &str, name: &str) -> Result<String, InputError> {
        topic_name(name)
            .map(|_| name.to_string())
            .map_err(|e| InputError::value(flag, e.to_string()))
    }

    fn optional_topic(flag: &str, name: &str) -> Result<Option<String>, InputError> {
        if name == "none" {
            Ok(None)
        } else {
            topic(flag, name).map(Some)
        }
    }

    fn positive(flag: &str, v: f64) -> Result<f64, InputError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(InputError::value(
                flag,
                format!("must be a number > 0, got {v}"),
            ))
        }
    }

    pub fn bridge(a: &BridgeArgs) -> anyhow::Result<()> {
        let params = a.config.load()?;
        let mut assist = a.blender.assist_config("detector")?;
        let blend = a.blender.blend_params(params.assist.blend)?;
        let chair = params.chair;
        let bp = BridgeParams {
            mode: assist.mode,
            blend,
            chair,
            stick: params
                .live
                .stick
                .unwrap_or_else(|| blendchair::input::gamepad::StickParams::for_chair(&chair)),
            joy_map: JoyMap {
                axis_turn: a.joy_axis_turn,
                axis_forward: a.joy_axis_forward,
                button_assist: a.joy_button_assist,
            },
            features: params.perception.features,
            band: blendchair::ros2::sensing::HeightBand {
                min_z: params.perception.occupancy.obstacle_min_z,
                max_z: params.perception.occupancy.obstacle_max_z,
            },
            base_frame: a.base_frame.clone(),
            joy_timeout: positive("--joy-timeout", a.joy_timeout)?,
            sensing_timeout: positive("--sensing-timeout", a.sensing_timeout)?,
            nav_timeout: positive("--nav-timeout", a.nav_timeout)?,
            odom_timeout: 0.5,
            control_hz: positive("--rate", a.rate)?,
            doorway_goal: a.depth_topic != "none" && a.goal_topic != "none",
            camera: params.perception.depth,
            camera_frame: a.camera_frame.clone(),
            detector: params.assist.detector,
            tracker: params.assist.tracker,
        };
        let topics = BridgeTopics {
            joy: topic("--joy-topic", &a.joy_topic)?,
            nav: topic("--nav-topic", &a.nav_topic)?,
            points: optional_topic("--points-topic", &a.points_topic)?,
            scan: optional_topic("--scan-topic", &a.scan_topic)?,
            odom: topic("--odom-topic", &a.odom_topic)?,
            depth: optional_topic("--depth-topic", &a.depth_topic)?,
            cmd_vel: topic("--cmd-vel-topic", &a.cmd_vel_topic)?,
            goal: optional_topic("--goal-topic", &a.goal_topic)?,
            diagnostics: topic("--diagnostics-topic", &a.diagnostics_topic)?,
        };
        if topics.points.is_none() && topics.scan.is_none() {
            return Err(InputError::value(
                "--points-topic/--scan-topic",
                "at least one sensing topic is needed (the chair stops without sensing)",
            )
            .into());
        }
        let duration = a
            .duration
            .map(|d| positive("--duration", d).map(Duration::from_secs_f64))
            .transpose()?;
        let bridge = Bridge::new(bp, assist.model.take());
        bridge_node::run(bridge, &topics, duration).map_err(dds)
    }

    pub fn sim(a: &SimArgs) -> anyhow::Result<()> {
        let scene = Arc::new(Scene::load(&a.scene)?);
        let start = crate::cli::pose_arg(a.pose.as_deref())?;
        if !(a.rate.is_finite() && a.rate >= 0.0) {
            return Err(InputError::value("--rate", format!("must be ≥ 0, got {}", a.rate)).into());
        }
        let seconds = a
            .seconds
            .map(|s| {
                blendchair::sim::check_sim_seconds("--seconds", s as f32)?;
                Ok::<_, InputError>(s)
            })
            .transpose()?;
        if !(a.cmd_timeout.is_finite() && a.cmd_timeout > 0.0) {
            return Err(InputError::value("--cmd-timeout", "must be a number > 0").into());
        }
        let params = a.config.load()?;
        let mut config = params.sim_config();
        config.seed = a.seed;
        config.start = start;
        // The chair executes /cmd_vel as it comes: blending is the bridge's job.
        config.assist.mode = blendchair::blend::BlendMode::User;
        config.assist.model = None;
        let input = CmdVelInput::new(a.cmd_timeout);
        let sim = Sim::new(scene, config, Box::new(input.clone()))
            .map_err(|e| crate::cli::sim_error(e, "--scene/--pose"))?;
        let topics = SimTopics {
            cmd_vel: topic("--cmd-vel-topic", &a.cmd_vel_topic)?,
            odom: topic("--odom-topic", &a.odom_topic)?,
            points: topic("--points-topic", &a.points_topic)?,
            ir_prefix: topic("--ir-prefix", &a.ir_prefix)?,
            cmd_timeout: a.cmd_timeout,
            depth: optional_topic("--depth-topic", &a.depth_topic)?,
            depth_hz: positive("--depth-hz", a.depth_hz as f64)? as f32,
            ..SimTopics::default()
        };
        let r = sim_node::run(sim, input, &topics, seconds, a.rate).map_err(dds)?;
        println!(
            "{:.2} s simulated in {:.2} s ({:.2}× real time); published {} /clock, {} odometry, {} clouds ({:.0} points each), {} depth frames, {} ranges",
            r.sim_seconds,
            r.wall_seconds,
            r.real_time_factor(),
            r.clock_messages,
            r.odom_messages,
            r.cloud_messages,
            r.cloud_points as f64 / r.cloud_messages.max(1) as f64,
            r.depth_messages,
            r.range_messages
        );
        Ok(())
    }
}
