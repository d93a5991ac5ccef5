//! `ros2 sim`: the simulator as a ROS 2 robot, in place of Gazebo.
//!
//! The [`Sim`] runs with the `user` blender and [`CmdVelInput`] as its user: the newest
//! `/cmd_vel` is the chair's command, and none for [`SimTopics::cmd_timeout`] simulated
//! seconds is a lost device (the simulation's safe stop). Every tick (100 Hz) it publishes
//! `/clock`; at [`SimTopics::odom_hz`] `/odom` (nav_msgs/Odometry, `odom` → `base_link`,
//! the scene's frame taken as `odom`) and the same transform on `/tf`; the six IR sensors as
//! sensor_msgs/Range on `/ir/range_0` … `/ir/range_5` (frames `ir_0` … on `/tf_static`, latched) at
//! their own rate (50 Hz); the depth camera's decimated, voxel-filtered cloud (what the
//! costmap reads) on `/points` in `base_link` at the costmap rate (5 Hz); and the depth
//! camera's full-resolution organised frame (what the doorway detector reads: 640×480 by
//! default, invalid pixels NaN) on `/camera/depth/points` in its optical frame
//! `camera_depth_optical_frame` (on `/tf_static` too, from the configured mount) at
//! [`SimTopics::depth_hz`] (2 Hz, the detector's re-detection rate), rendered by its own
//! noise stream so the simulation's is untouched.
//!
//! Pacing: `rate` × real time (1: real time; 0: as fast as it goes), the stamps always the
//! simulated time, so ROS nodes with `use_sim_time` follow `/clock`.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::chair::Twist;
use crate::input::{UserCommand, UserModel, UserObservation};
use crate::sensors::ir::IrReading;
use crate::sim::{Sim, SimClock};

use super::dds::{DdsError, RosNode};
use super::depth::{CloudFrame, depth_message, optical_rotation};
use super::msg::{self, Clock, Header, Odometry, Range, TfMessage, Time, TransformStamped};
use super::sensing::cloud_message;

/// The latest `/cmd_vel`, shared between the subscription and the simulation's user.
#[derive(Debug, Clone, Default)]
pub struct CmdVelInput {
    latest: Arc<Mutex<Option<(f32, Twist)>>>,
    timeout: f32,
}

impl CmdVelInput {
    /// An input that goes stale `timeout` simulated seconds after the last command.
    pub fn new(timeout: f32) -> Self {
        Self {
            latest: Arc::default(),
            timeout,
        }
    }

    /// A command received at simulated time `t`.
    pub fn set(&self, t: f32, twist: Twist) {
        *self.latest.lock().unwrap_or_else(|e| e.into_inner()) = Some((t, twist));
    }
}

impl UserModel for CmdVelInput {
    fn name(&self) -> &str {
        "cmd_vel"
    }

    fn command(&mut self, obs: &UserObservation) -> UserCommand {
        let latest = *self.latest.lock().unwrap_or_else(|e| e.into_inner());
        match latest {
            Some((t, c)) if obs.t - t <= self.timeout => UserCommand::drive(c.v, c.omega),
            _ => UserCommand {
                connected: false,
                ..UserCommand::default()
            },
        }
    }
}

/// The simulator's topics, frames and rates.
#[derive(Debug, Clone)]
pub struct SimTopics {
    pub cmd_vel: String,
    pub odom: String,
    pub points: String,
    /// The IR topics are `{ir_prefix}_{i}`.
    pub ir_prefix: String,
    pub odom_frame: String,
    pub base_frame: String,
    pub odom_hz: f32,
    /// `/cmd_vel` older than this (simulated seconds) stops the chair.
    pub cmd_timeout: f32,
    /// The depth camera's organised full-resolution frame (none: not published).
    pub depth: Option<String>,
    /// Its frame: the camera's optical frame.
    pub depth_frame: String,
    /// Its rate, Hz (simulated).
    pub depth_hz: f32,
}

impl Default for SimTopics {
    fn default() -> Self {
        Self {
            cmd_vel: "/cmd_vel".into(),
            odom: "/odom".into(),
            points: "/points".into(),
            ir_prefix: "/ir/range".into(),
            odom_frame: "odom".into(),
            base_frame: "base_link".into(),
            odom_hz: 50.0,
            cmd_timeout: 0.5,
            depth: Some("/camera/depth/points".into()),
            depth_frame: "camera_depth_optical_frame".into(),
            depth_hz: crate::doorway::TrackerParams::default().redetect_rate_hz,
        }
    }
}

/// What a run did: simulated and wall seconds and what it published.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SimReport {
    pub sim_seconds: f64,
    pub wall_seconds: f64,
    pub odom_messages: u64,
    pub cloud_messages: u64,
    pub cloud_points: u64,
    pub range_messages: u64,
    pub clock_messages: u64,
    pub depth_messages: u64,
}

impl SimReport {
    /// Simulated seconds per wall second.
    pub fn real_time_factor(&self) -> f64 {
        self.sim_seconds / self.wall_seconds.max(1e-9)
    }
}

fn transform(
    stamp: Time,
    parent: &str,
    child: &str,
    x: f64,
    y: f64,
    z: f64,
    yaw: f64,
) -> TransformStamped {
    TransformStamped {
        header: Header::new(stamp, parent),
        child_frame_id: child.into(),
        transform: msg::Transform {
            translation: msg::Vector3 { x, y, z },
            rotation: msg::Quaternion::from_yaw(yaw),
        },
    }
}

/// Runs `sim` (built with `input` as its user) for `seconds` simulated seconds (forever when
/// `None`) at `rate` × real time (0: unpaced).
pub fn run(
    mut sim: Sim,
    input: CmdVelInput,
    topics: &SimTopics,
    seconds: Option<f64>,
    rate: f64,
) -> Result<SimReport, DdsError> {
    let mut node = RosNode::new("blendchair_sim")?;
    let cmd = node.subscription::<msg::Twist>(&topics.cmd_vel)?;
    let odom_pub = node.publisher::<Odometry>(&topics.odom)?;
    let tf_pub = node.publisher::<TfMessage>("/tf")?;
    let tf_static = node.latched_publisher::<TfMessage>("/tf_static", 1)?;
    let clock_pub = node.publisher::<Clock>("/clock")?;
    let cloud_pub = node.publisher::<msg::PointCloud2>(&topics.points)?;
    let config = sim.config().clone();
    let depth_pub = match &topics.depth {
        Some(t) => Some(node.publisher::<msg::PointCloud2>(t)?),
        None => None,
    };
    let camera = config.perception.depth;
    let model = camera.camera_model();
    // The depth frames' own noise stream (the simulation's stays as it would be without).
    let mut depth_rng = {
        use rand::SeedableRng;
        rand_chacha::ChaCha8Rng::seed_from_u64(config.seed ^ 0x0de9_7b00_c10d)
    };
    let ir_pubs = (0..config.ir.mounts.len())
        .map(|i| node.publisher::<Range>(&format!("{}_{i}", topics.ir_prefix)))
        .collect::<Result<Vec<_>, _>>()?;
    // The IR sensors' mounts, once, latched.
    let statics: Vec<TransformStamped> = config
        .ir
        .mounts
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let (x, y, z, yaw) = (
                m.x as f64,
                m.y as f64,
                config.ir.height as f64,
                m.yaw as f64,
            );
            transform(
                Time::default(),
                &topics.base_frame,
                &format!("ir_{i}"),
                x,
                y,
                z,
                yaw,
            )
        })
        .collect();
    let mut statics = statics;
    if depth_pub.is_some() {
        let q = optical_rotation(&model);
        statics.push(TransformStamped {
            header: Header::new(Time::default(), &topics.base_frame),
            child_frame_id: topics.depth_frame.clone(),
            transform: msg::Transform {
                translation: msg::Vector3 {
                    x: model.origin.x as f64,
                    y: model.origin.y as f64,
                    z: model.origin.z as f64,
                },
                rotation: msg::Quaternion {
                    x: q.x,
                    y: q.y,
                    z: q.z,
                    w: q.w,
                },
            },
        });
    }
    tf_static.publish(TfMessage {
        transforms: statics,
    })?;
    let physics_hz = config.rates.physics_hz as f64;
    let clock_at = |tick: u64| SimClock {
        tick,
        dt: (1.0 / physics_hz) as f32,
        physics_hz,
    };
    let mut report = SimReport::default();
    let start = Instant::now();
    let end_tick = seconds.map(|s| (s * physics_hz).round() as u64);
    eprintln!(
        "blendchair ros2 sim: {} at {}× real time; {} → chair → {}, {}, {}/clock, /tf",
        sim.scene().name(),
        rate,
        topics.cmd_vel,
        topics.odom,
        topics.points,
        topics
            .depth
            .as_ref()
            .map(|d| format!(
                "{d} ({}×{} at {} Hz), ",
                camera.width, camera.height, topics.depth_hz
            ))
            .unwrap_or_default()
    );
    loop {
        let tick = sim.ticks();
        if end_tick.is_some_and(|e| tick >= e) {
            break;
        }
        if let Some(c) = cmd.latest() {
            input.set(
                sim.time(),
                Twist::new(c.linear.x as f32, c.angular.z as f32),
            );
        }
        sim.step();
        let t = sim.ticks() as f64 / physics_hz;
        let stamp = Time::from_secs_f64(t);
        let clock = clock_at(sim.ticks() - 1);
        clock_pub.publish(Clock { clock: stamp })?;
        report.clock_messages += 1;
        if clock.due(topics.odom_hz) {
            let pose = sim.pose();
            let vel = sim.velocity();
            let o = Odometry {
                header: Header::new(stamp, &topics.odom_frame),
                child_frame_id: topics.base_frame.clone(),
                pose: msg::PoseWithCovariance {
                    pose: msg::Pose {
                        position: msg::Point {
                            x: pose.x as f64,
                            y: pose.y as f64,
                            z: 0.0,
                        },
                        orientation: msg::Quaternion::from_yaw(pose.theta as f64),
                    },
                    covariance: msg::Covariance::default(),
                },
                twist: msg::TwistWithCovariance {
                    twist: msg::Twist::planar(vel.v as f64, vel.omega as f64),
                    covariance: msg::Covariance::default(),
                },
            };
            odom_pub.publish(o)?;
            let tf = transform(
                stamp,
                &topics.odom_frame,
                &topics.base_frame,
                pose.x as f64,
                pose.y as f64,
                0.0,
                pose.theta as f64,
            );
            tf_pub.publish(TfMessage {
                transforms: vec![tf],
            })?;
            report.odom_messages += 1;
        }
        if clock.due(config.ir.rate_hz) {
            for (i, (r, p)) in sim.ir_readings().iter().zip(&ir_pubs).enumerate() {
                // REP 117: −inf too near, +inf nothing in range; a lost sample is NaN.
                let range = match r {
                    IrReading::Range(d) => *d,
                    IrReading::NoReturn => f32::INFINITY,
                    IrReading::TooNear => f32::NEG_INFINITY,
                    IrReading::Invalid => f32::NAN,
                };
                p.publish(Range {
                    header: Header::new(stamp, &format!("ir_{i}")),
                    radiation_type: Range::INFRARED,
                    field_of_view: 0.05,
                    min_range: config.ir.min_range,
                    max_range: config.ir.max_range,
                    range,
                })?;
                report.range_messages += 1;
            }
        }
        if clock.due(config.perception.costmap_hz)
            && let Some(p) = sim.perception()
        {
            // The world-frame cloud into the chair's frame at this tick.
            let pose = sim.pose();
            let (s, c) = pose.theta.sin_cos();
            let pts: Vec<glam::Vec3> = p
                .cloud
                .iter()
                .map(|w| {
                    let (dx, dy) = (w.x - pose.x, w.y - pose.y);
                    glam::Vec3::new(c * dx + s * dy, -s * dx + c * dy, w.z)
                })
                .collect();
            report.cloud_points += pts.len() as u64;
            cloud_pub.publish(cloud_message(&pts, stamp, &topics.base_frame))?;
            report.cloud_messages += 1;
        }
        if let Some(p) = &depth_pub
            && clock.due(topics.depth_hz)
        {
            let scene = sim.scene();
            let frame = crate::sensors::depth::capture(&scene, sim.pose(), &camera, &mut depth_rng);
            p.publish(depth_message(
                &frame,
                stamp,
                &topics.depth_frame,
                CloudFrame::Optical,
            ))?;
            report.depth_messages += 1;
        }
        if rate > 0.0 {
            let due = Duration::from_secs_f64(t / rate);
            let wait = due.saturating_sub(start.elapsed());
            if !wait.is_zero() {
                std::thread::sleep(wait);
            }
        }
    }
    report.sim_seconds = sim.ticks() as f64 / physics_hz;
    report.wall_seconds = start.elapsed().as_secs_f64();
    std::thread::sleep(Duration::from_millis(100));
    Ok(report)
}
