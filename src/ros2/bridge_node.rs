//! `ros2 bridge` on DDS: the [`super::bridge::Bridge`] fed from its subscriptions and
//! stepped at the control rate, publishing the command and its diagnostics each period.
//!
//! Between periods it drains each subscription every 2 ms (the newest `/cmd_vel_nav`, sensing
//! and depth cloud; every `/joy` waiting, for the button's edges, and every `/odom`, for the
//! pose at a cloud's stamp), stamping each with its arrival on a monotonic clock; each period
//! steps the bridge and publishes `/cmd_vel` and the diagnostics (std_msgs/String, one JSON
//! object: [`super::bridge::Diagnostics`]), then, with the command out, runs the doorway
//! detection when it is due ([`super::goal`]: assistance on, 2 Hz, a new depth cloud; a few
//! milliseconds at 640×480 in a release build) and publishes its goal on `/goal_pose`. A
//! depth cloud that cannot be detected on is reported on stderr once per kind of refusal
//! (and in every period's diagnostics). A depth topic that is the sensing `/points` topic is
//! one subscription feeding both. On leaving (after `--duration`) it sends one zero Twist.

use std::collections::HashSet;
use std::time::{Duration, Instant};

use super::bridge::Bridge;
use super::dds::{DdsError, RosNode};
use super::msg::{Joy, LaserScan, Odometry, PointCloud2, PoseStamped, StringMsg, Twist};

/// How often the subscriptions are read between control periods.
const POLL: Duration = Duration::from_millis(2);

/// The bridge's topic names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BridgeTopics {
    pub joy: String,
    pub nav: String,
    /// sensor_msgs/PointCloud2 input (both it and `scan` are read when set).
    pub points: Option<String>,
    /// sensor_msgs/LaserScan input.
    pub scan: Option<String>,
    pub odom: String,
    /// sensor_msgs/PointCloud2 from the depth camera, organised, for the doorway detector
    /// (may be `points`).
    pub depth: Option<String>,
    pub cmd_vel: String,
    /// geometry_msgs/PoseStamped: the doorway goal.
    pub goal: Option<String>,
    pub diagnostics: String,
}

impl Default for BridgeTopics {
    fn default() -> Self {
        Self {
            joy: "/joy".into(),
            nav: "/cmd_vel_nav".into(),
            points: Some("/points".into()),
            scan: Some("/scan".into()),
            odom: "/odom".into(),
            depth: Some("/camera/depth/points".into()),
            cmd_vel: "/cmd_vel".into(),
            goal: Some("/goal_pose".into()),
            diagnostics: "/blendchair/diagnostics".into(),
        }
    }
}

/// Runs the bridge for `duration` (forever when `None`).
pub fn run(
    mut bridge: Bridge,
    topics: &BridgeTopics,
    duration: Option<Duration>,
) -> Result<(), DdsError> {
    let mut node = RosNode::new("blendchair_bridge")?;
    let joy = node.subscription::<Joy>(&topics.joy)?;
    let nav = node.subscription::<Twist>(&topics.nav)?;
    // Every pose, for the one at a depth cloud's stamp (2 s at 50 Hz between reads).
    let odom = node.subscription_keeping::<Odometry>(&topics.odom, 100)?;
    let points = match &topics.points {
        Some(t) => Some(node.subscription::<PointCloud2>(t)?),
        None => None,
    };
    // Detection needs both ends; a depth topic that is the points topic shares its reader.
    let (depth_topic, goal_topic) = match (&topics.depth, &topics.goal) {
        (Some(d), Some(g)) => (Some(d), Some(g)),
        _ => (None, None),
    };
    let shared = depth_topic.is_some() && depth_topic == topics.points.as_ref();
    let depth = match depth_topic {
        Some(t) if !shared => Some(node.subscription::<PointCloud2>(t)?),
        _ => None,
    };
    let goal = match goal_topic {
        Some(t) => Some(node.publisher::<PoseStamped>(t)?),
        None => None,
    };
    let scan = match &topics.scan {
        Some(t) => Some(node.subscription::<LaserScan>(t)?),
        None => None,
    };
    let cmd = node.publisher::<Twist>(&topics.cmd_vel)?;
    let diag = node.publisher::<StringMsg>(&topics.diagnostics)?;
    let period = Duration::from_secs_f64(1.0 / bridge.params().control_hz);
    eprintln!(
        "blendchair ros2 bridge: {} + {} → {} at {} Hz ({} blender)",
        topics.joy,
        topics.nav,
        topics.cmd_vel,
        bridge.params().control_hz,
        bridge.params().mode.name()
    );
    let cam = &bridge.params().camera;
    match (depth_topic, goal_topic) {
        (Some(d), Some(g)) => eprintln!(
            "blendchair ros2 bridge: doorway goal while assistance is on: {d} (organised {}×{}, in {} or {}) + {} → {g} at {} Hz",
            cam.width,
            cam.height,
            bridge.params().base_frame,
            bridge.params().camera_frame,
            topics.odom,
            bridge.params().tracker.redetect_rate_hz
        ),
        _ => eprintln!(
            "blendchair ros2 bridge: no doorway detection (no depth topic or no goal topic)"
        ),
    }
    let mut refusals = HashSet::new();
    let mut refused = |e: &super::depth::DepthCloudError| {
        if refusals.insert(std::mem::discriminant(e)) {
            eprintln!(
                "warning: {}: no doorway detection on this cloud: {e}",
                depth_topic.map_or("", |s| s.as_str())
            );
        }
    };
    let start = Instant::now();
    let mut next = start;
    let mut warned = false;
    let now = || start.elapsed().as_secs_f64();
    loop {
        if duration.is_some_and(|d| start.elapsed() >= d) {
            break;
        }
        // Until the period is due, take what arrives every few milliseconds, so each message
        // is stamped within `POLL` of its arrival and staleness is judged from that.
        loop {
            let t = now();
            for j in joy.drain() {
                bridge.on_joy(t, &j);
            }
            if let Some(n) = nav.latest() {
                bridge.on_nav(t, &n);
            }
            for o in odom.drain() {
                bridge.on_odom(t, &o);
            }
            let mut sensed = Vec::new();
            if let Some(m) = points.as_ref().and_then(|s| s.latest()) {
                sensed.push(bridge.on_cloud(t, &m).map(|_| ()));
                if shared && let Err(e) = bridge.on_depth(t, m) {
                    refused(&e);
                }
            }
            if let Some(m) = depth.as_ref().and_then(|s| s.latest())
                && let Err(e) = bridge.on_depth(t, m)
            {
                refused(&e);
            }
            if let Some(m) = scan.as_ref().and_then(|s| s.latest()) {
                sensed.push(bridge.on_scan(t, &m).map(|_| ()));
            }
            for e in sensed.into_iter().filter_map(Result::err) {
                if !warned {
                    eprintln!("warning: sensing refused (the chair stops without it): {e}");
                    warned = true;
                }
            }
            let left = next.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            std::thread::sleep(left.min(POLL));
        }
        let (c, d) = bridge.step(now());
        cmd.publish(Twist::planar(c.v as f64, c.omega as f64))?;
        diag.publish(StringMsg {
            data: serde_json::to_string(&d).unwrap_or_default(),
        })?;
        // The command is out: now the doorway detection, when due.
        let step = bridge.doorway_goal(now());
        if let Some(e) = &step.refused {
            refused(e);
        }
        if let (Some(p), Some(g)) = (&goal, step.goal) {
            p.publish(g)?;
        }
        next += period;
        if next < Instant::now() {
            // Fell behind (a stalled machine): the next period starts now, no burst.
            next = Instant::now();
        }
    }
    cmd.publish(Twist::default())?;
    // Give the last zero command time to leave before the participant goes.
    std::thread::sleep(Duration::from_millis(100));
    Ok(())
}
