//! The bridge's control law, without DDS: the latest `/joy`, `/cmd_vel_nav`, sensing and
//! odometry in, one blended command and its diagnostics out per control period.
//!
//! Each period ([`Bridge::step`]):
//! 1. No `/joy` for more than [`BridgeParams::joy_timeout`] (0.5 s), or none yet → zero
//!    Twist (`stop-joy`); no sensing message (scan or cloud) for more than
//!    [`BridgeParams::sensing_timeout`] → zero Twist (`stop-sensing`). Both are checked on
//!    every period, so the stop comes within one control period of the input going stale.
//! 2. Assistance off (the button toggles it, as in `drive`) → the user's stick (`user`).
//! 3. Assistance on but no fresh `/cmd_vel_nav` → the user's stick (`no-plan`, the
//!    simulator's arbitration: no plan → the user).
//! 4. Otherwise [`crate::blend::blend`] with the chosen blender (`blend`): σ_l, σ_r from the
//!    learned model at (d_l, d_f, d_r, v_x) — the features over the points of every fresh
//!    sensing source, scan and cloud together — the nearest obstacle min(d_l, d_f, d_r), v_x
//!    from a fresh `/odom` or else the last command sent.
//!
//! The inputs the blender saw are in the diagnostics ([`Diagnostics`]), so anyone can redo
//! the blend and check it.
//!
//! Beside the command, the doorway goal ([`super::goal`]): while assistance is on, the
//! depth camera's organised cloud (`on_depth`) and the odometry go through the library's
//! doorway detector and tracker at their re-detection rate (2 Hz), and
//! [`Bridge::doorway_goal`] gives the goal 1 m past the doorway in the odometry frame to
//! publish on `/goal_pose`; its state is the diagnostics' `doorway`.

use std::sync::Arc;

use serde::Serialize;

use crate::blend::{BlendInputs, BlendMode, BlendOutput, BlendParams, blend};
use crate::chair::{ChairParams, Twist};
use crate::doorway::{DetectorParams, TrackerParams};
use crate::input::gamepad::StickParams;
use crate::learning::VarianceModel;
use crate::perception::features::{FeatureParams, Features, compute_from_points};
use crate::sensors::depth::DepthCameraParams;

use super::depth::DepthCloudError;
use super::goal::{DoorwayDiag, DoorwayGoal, DoorwaySetup, DoorwayStep};
use super::joy::{AssistToggle, JoyMap, assist_pressed, joy_command};
use super::msg::{Joy, LaserScan, Odometry, PointCloud2};
use super::sensing::{HeightBand, SensingError, cloud_points, scan_points};

/// The bridge's parameters (each a `ros2 bridge` flag).
#[derive(Debug, Clone)]
pub struct BridgeParams {
    /// The blender while assistance runs.
    pub mode: BlendMode,
    pub blend: BlendParams,
    pub chair: ChairParams,
    pub stick: StickParams,
    pub joy_map: JoyMap,
    pub features: FeatureParams,
    pub band: HeightBand,
    /// The chair's frame; sensing in another frame is refused.
    pub base_frame: String,
    /// `/joy` older than this stops the chair, s.
    pub joy_timeout: f64,
    /// Sensing older than this stops the chair, s.
    pub sensing_timeout: f64,
    /// `/cmd_vel_nav` older than this is no plan, s.
    pub nav_timeout: f64,
    /// `/odom` older than this is not used for v_x, s.
    pub odom_timeout: f64,
    /// The control rate, Hz (the simulator's: 20).
    pub control_hz: f64,
    /// Whether the doorway goal is detected (a depth topic and a goal topic are set).
    pub doorway_goal: bool,
    /// The depth camera (`perception.depth`): the organised clouds the doorway detector
    /// reads must be its size, from its mount.
    pub camera: DepthCameraParams,
    /// The camera's optical frame (REP 103 `_optical`): the other frame a depth cloud may be
    /// in, moved into the chair frame by the camera's mount.
    pub camera_frame: String,
    /// The doorway detector (`assist.detector`).
    pub detector: DetectorParams,
    /// The doorway tracker and the goal past the doorway (`assist.tracker`).
    pub tracker: TrackerParams,
}

impl Default for BridgeParams {
    fn default() -> Self {
        let chair = ChairParams::default();
        Self {
            mode: BlendMode::Variance,
            blend: BlendParams::default(),
            stick: StickParams::for_chair(&chair),
            chair,
            joy_map: JoyMap::default(),
            features: FeatureParams::default(),
            band: HeightBand::default(),
            base_frame: "base_link".into(),
            joy_timeout: 0.5,
            sensing_timeout: 0.5,
            nav_timeout: 0.5,
            odom_timeout: 0.5,
            control_hz: 20.0,
            doorway_goal: true,
            camera: DepthCameraParams::default(),
            camera_frame: "camera_depth_optical_frame".into(),
            // The simulation's: the goal is held while the chair drives through the door.
            detector: crate::sim::AssistConfig::default().detector,
            tracker: crate::sim::AssistConfig::default().tracker,
        }
    }
}

/// What the bridge did this period and why.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BridgeMode {
    /// No fresh `/joy`: stopped.
    StopJoy,
    /// No fresh sensing: stopped.
    StopSensing,
    /// Assistance off: the user drives.
    User,
    /// Assistance on, no fresh plan: the user drives.
    NoPlan,
    /// Blending the user with the plan.
    Blend,
}

/// One period's diagnostics (published as JSON on the diagnostics topic).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnostics {
    /// The bridge's clock, s.
    pub t: f64,
    pub mode: BridgeMode,
    /// The blender's name (`variance`, …).
    pub blender: &'static str,
    pub assist: bool,
    pub beta: f32,
    pub sigma_l: f32,
    pub sigma_r: f32,
    pub sigma_t: f32,
    pub delta_omega: f32,
    pub d_l: f32,
    pub d_f: f32,
    pub d_r: f32,
    /// v_x given to the model and the distance blender, m/s.
    pub speed: f32,
    /// The user's (v, ω).
    pub user: [f32; 2],
    /// The plan's (v, ω), when fresh.
    pub planner: Option<[f32; 2]>,
    /// The command sent.
    pub command: [f32; 2],
    /// The doorway goal's detection: its state as of the last detection.
    pub doorway: DoorwayDiag,
}

/// The bridge's state: the latest of each input, stamped with the bridge's clock.
pub struct Bridge {
    params: BridgeParams,
    model: Option<Arc<VarianceModel>>,
    joy: Option<(f64, Twist)>,
    toggle: AssistToggle,
    nav: Option<(f64, Twist)>,
    /// The latest scan's and cloud's obstacle points (chair frame), stamped.
    scan_points: Option<(f64, Vec<glam::Vec2>)>,
    cloud_points: Option<(f64, Vec<glam::Vec2>)>,
    odom_speed: Option<(f64, f32)>,
    last: Twist,
    doorway: DoorwayGoal,
}

impl Bridge {
    /// A bridge; the variance blender needs `model`.
    pub fn new(params: BridgeParams, model: Option<Arc<VarianceModel>>) -> Self {
        let doorway = DoorwayGoal::new(DoorwaySetup {
            enabled: params.doorway_goal,
            camera: params.camera.camera_model(),
            base_frame: params.base_frame.clone(),
            camera_frame: params.camera_frame.clone(),
            detector: params.detector,
            tracker: params.tracker,
            cloud_timeout: params.sensing_timeout,
            odom_timeout: params.odom_timeout,
        });
        Self {
            doorway,
            params,
            model,
            joy: None,
            toggle: AssistToggle::default(),
            nav: None,
            scan_points: None,
            cloud_points: None,
            odom_speed: None,
            last: Twist::ZERO,
        }
    }

    pub fn params(&self) -> &BridgeParams {
        &self.params
    }

    /// A `/joy` message received at `now`.
    pub fn on_joy(&mut self, now: f64, joy: &Joy) {
        let (v, w) = joy_command(joy, &self.params.joy_map, &self.params.stick);
        self.toggle
            .update(assist_pressed(joy, &self.params.joy_map));
        self.joy = Some((now, Twist::new(v, w)));
    }

    /// A `/cmd_vel_nav` message.
    pub fn on_nav(&mut self, now: f64, twist: &super::msg::Twist) {
        self.nav = Some((
            now,
            Twist::new(twist.linear.x as f32, twist.angular.z as f32),
        ));
    }

    /// A `/scan` message: its points replace the last scan's; returns the features of this
    /// scan alone, or why it was refused (sensing then ages).
    pub fn on_scan(&mut self, now: f64, scan: &LaserScan) -> Result<Features, SensingError> {
        let pts = scan_points(scan, &self.params.base_frame)?;
        let f = self.features_of(&pts);
        self.scan_points = Some((now, pts));
        Ok(f)
    }

    /// A `/points` message: the same for the cloud.
    pub fn on_cloud(&mut self, now: f64, cloud: &PointCloud2) -> Result<Features, SensingError> {
        let pts = cloud_points(cloud, &self.params.base_frame, self.params.band)?;
        let f = self.features_of(&pts);
        self.cloud_points = Some((now, pts));
        Ok(f)
    }

    fn features_of(&self, pts: &[glam::Vec2]) -> Features {
        compute_from_points(
            pts.iter().copied(),
            &self.params.chair,
            &self.params.features,
        )
    }

    /// The features over the points of every fresh source (scan and cloud together), or
    /// `None` when neither is fresh.
    fn sensed(&self, now: f64) -> Option<Features> {
        let timeout = self.params.sensing_timeout;
        let fresh: Vec<&Vec<glam::Vec2>> = [&self.scan_points, &self.cloud_points]
            .into_iter()
            .filter_map(|s| s.as_ref())
            .filter(|(t, _)| now - t <= timeout)
            .map(|(_, p)| p)
            .collect();
        (!fresh.is_empty()).then(|| {
            compute_from_points(
                fresh.into_iter().flatten().copied(),
                &self.params.chair,
                &self.params.features,
            )
        })
    }

    /// An `/odom` message (its forward speed is v_x; its pose places the doorway goal).
    pub fn on_odom(&mut self, now: f64, odom: &Odometry) {
        self.odom_speed = Some((now, odom.twist.twist.linear.x as f32));
        self.doorway.on_odom(now, odom);
    }

    /// A depth camera cloud for the doorway detector (organised, the configured camera's;
    /// [`super::depth`]); refused at once when its shape or frame does not fit.
    pub fn on_depth(&mut self, now: f64, cloud: PointCloud2) -> Result<(), DepthCloudError> {
        self.doorway.on_depth(now, cloud)
    }

    /// The doorway detection at `now` (when due, assistance on and a cloud there): the goal
    /// to publish, if any ([`super::goal`]).
    pub fn doorway_goal(&mut self, now: f64) -> DoorwayStep {
        self.doorway.update(now, self.toggle.on)
    }

    fn fresh<T: Copy>(x: Option<(f64, T)>, now: f64, timeout: f64) -> Option<T> {
        x.and_then(|(t, v)| (now - t <= timeout).then_some(v))
    }

    /// The command for the period at `now` and its diagnostics.
    pub fn step(&mut self, now: f64) -> (Twist, Diagnostics) {
        let p = &self.params;
        let joy = Self::fresh(self.joy, now, p.joy_timeout);
        let features = self.sensed(now);
        let nav = Self::fresh(self.nav, now, p.nav_timeout);
        let speed = Self::fresh(self.odom_speed, now, p.odom_timeout).unwrap_or(self.last.v);
        let f = features.unwrap_or(Features {
            d_l: 0.0,
            d_f: 0.0,
            d_r: 0.0,
        });
        let user = joy.unwrap_or(Twist::ZERO);
        let assist = self.toggle.on;
        let alone = |c: Twist, beta| BlendOutput {
            command: c,
            beta,
            sigma_t: 0.0,
            delta_omega: 0.0,
        };
        let (mode, out, sigma) = match (joy, features, nav) {
            (None, _, _) => (BridgeMode::StopJoy, alone(Twist::ZERO, 0.0), (0.0, 0.0)),
            (_, None, _) => (BridgeMode::StopSensing, alone(Twist::ZERO, 0.0), (0.0, 0.0)),
            (Some(u), _, _) if !assist => (BridgeMode::User, alone(u, 1.0), (0.0, 0.0)),
            (Some(u), _, None) => (BridgeMode::NoPlan, alone(u, 1.0), (0.0, 0.0)),
            (Some(u), Some(f), Some(plan)) => {
                let sigma = match (&self.model, p.mode) {
                    (Some(m), BlendMode::Variance) => {
                        let [l, r] = m.sigma([f.d_l, f.d_f, f.d_r, speed]);
                        (l, r)
                    }
                    (_, BlendMode::Constant) => (p.blend.constant_sigma, p.blend.constant_sigma),
                    _ => (0.0, 0.0),
                };
                let inputs = BlendInputs {
                    user: u,
                    planner: plan,
                    sigma_l: sigma.0,
                    sigma_r: sigma.1,
                    nearest_obstacle: f.d_l.min(f.d_f).min(f.d_r),
                    speed,
                    max_speed: p.chair.max_forward_speed,
                };
                (BridgeMode::Blend, blend(p.mode, &inputs, &p.blend), sigma)
            }
        };
        self.last = out.command;
        let d = Diagnostics {
            t: now,
            mode,
            blender: p.mode.name(),
            assist,
            beta: out.beta,
            sigma_l: sigma.0,
            sigma_r: sigma.1,
            sigma_t: out.sigma_t,
            delta_omega: out.delta_omega,
            d_l: f.d_l,
            d_f: f.d_f,
            d_r: f.d_r,
            speed,
            user: [user.v, user.omega],
            planner: nav.map(|n| [n.v, n.omega]),
            command: [out.command.v, out.command.omega],
            doorway: self.doorway.diag().clone(),
        };
        (out.command, d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros2::msg;

    fn joy(x: f32, y: f32, button: bool) -> Joy {
        Joy {
            axes: vec![x, y],
            buttons: vec![button as i32],
            ..Joy::default()
        }
    }

    fn empty_scan() -> LaserScan {
        LaserScan {
            angle_increment: 0.1,
            range_max: 10.0,
            ranges: vec![f32::INFINITY; 10],
            ..LaserScan::default()
        }
    }

    #[test]
    fn blends_like_blend_and_stops_on_stale_joy_or_sensing() {
        let model = Arc::new(crate::learning::load_model("assets/model.json", None).unwrap());
        let mut b = Bridge::new(BridgeParams::default(), Some(model.clone()));
        assert_eq!(b.step(0.0).1.mode, BridgeMode::StopJoy);
        b.on_joy(0.0, &joy(0.5, 0.8, true));
        assert_eq!(b.step(0.0).1.mode, BridgeMode::StopSensing);
        b.on_scan(0.0, &empty_scan()).unwrap();
        assert_eq!(b.step(0.0).1.mode, BridgeMode::NoPlan);
        b.on_nav(0.0, &msg::Twist::planar(0.6, -0.2));
        let (cmd, d) = b.step(0.05);
        assert_eq!(d.mode, BridgeMode::Blend);
        let (uv, uw) = joy_command(
            &joy(0.5, 0.8, true),
            &JoyMap::default(),
            &StickParams::default(),
        );
        // v_x: the command of the period before (no-plan: the user's), as no /odom came.
        assert_eq!(d.speed, uv);
        let [l, r] = model.sigma([3.0, 3.0, 3.0, uv]);
        let want = blend(
            BlendMode::Variance,
            &BlendInputs {
                user: Twist::new(uv, uw),
                planner: Twist::new(0.6, -0.2),
                sigma_l: l,
                sigma_r: r,
                nearest_obstacle: 3.0,
                speed: uv,
                max_speed: ChairParams::default().max_forward_speed,
            },
            &BlendParams::default(),
        );
        assert_eq!(cmd, want.command);
        assert_eq!(d.beta, want.beta);
        // The next period uses the command just sent as v_x (no /odom).
        assert_eq!(b.step(0.1).1.speed, cmd.v);
        // Joy silent past 0.5 s: stop.
        assert_eq!(b.step(0.5).1.mode, BridgeMode::Blend);
        let (cmd, d) = b.step(0.51);
        assert_eq!((cmd, d.mode), (Twist::ZERO, BridgeMode::StopJoy));
        // Joy back, sensing stale.
        b.on_joy(0.6, &joy(0.0, 0.0, false));
        assert_eq!(b.step(0.6).1.mode, BridgeMode::StopSensing);
        // A second press turns assistance off.
        b.on_scan(0.6, &empty_scan()).unwrap();
        b.on_joy(0.6, &joy(0.0, 1.0, true));
        let (cmd, d) = b.step(0.6);
        assert_eq!(d.mode, BridgeMode::User);
        assert!(!d.assist && cmd.v > 0.0);
    }

    #[test]
    fn scan_and_cloud_are_merged_while_each_is_fresh() {
        let chair = ChairParams::default();
        let h = chair.half_extents();
        let mut b = Bridge::new(
            BridgeParams {
                mode: BlendMode::User,
                ..BridgeParams::default()
            },
            None,
        );
        // The scan: one return 1 m to the left of the centre; the cloud: a point 2 m ahead
        // at 0.5 m height and one on the floor (not an obstacle).
        let scan = LaserScan {
            angle_min: std::f32::consts::FRAC_PI_2,
            angle_increment: 0.1,
            range_max: 10.0,
            ranges: vec![1.0],
            ..LaserScan::default()
        };
        let cloud = crate::ros2::sensing::cloud_message(
            &[
                glam::Vec3::new(2.0, 0.0, 0.5),
                glam::Vec3::new(1.0, 0.0, 0.0),
            ],
            msg::Time::default(),
            "base_link",
        );
        b.on_joy(0.0, &joy(0.0, 0.0, false));
        let only_scan = b.on_scan(0.0, &scan).unwrap();
        assert_eq!(only_scan.d_f, 3.0);
        b.on_cloud(0.3, &cloud).unwrap();
        let d = b.step(0.4).1;
        assert!((d.d_l - (1.0 - h.y)).abs() < 1e-5 && (d.d_f - (2.0 - h.x)).abs() < 1e-5);
        assert_eq!(d.d_r, 3.0);
        // The scan stale (0.6 s), the cloud not: the cloud alone.
        let d = b.step(0.6).1;
        assert_eq!(d.mode, BridgeMode::StopJoy);
        b.on_joy(0.6, &joy(0.0, 0.0, false));
        let d = b.step(0.6).1;
        assert_eq!((d.mode, d.d_l), (BridgeMode::User, 3.0));
        assert!((d.d_f - (2.0 - h.x)).abs() < 1e-5);
        // Both stale: stop.
        assert_eq!(b.step(0.81).1.mode, BridgeMode::StopSensing);
        // A cloud in another frame is refused and sensing stays lost.
        let mut other = cloud.clone();
        other.header.frame_id = "camera".into();
        assert!(b.on_cloud(0.9, &other).is_err());
        b.on_joy(0.9, &joy(0.0, 0.0, false));
        assert_eq!(b.step(0.9).1.mode, BridgeMode::StopSensing);
    }

    /// `/odom` with the chair at `pose` in frame `odom`, stamped `stamp`.
    fn odom(pose: crate::geom::Pose2, stamp: f64) -> Odometry {
        let mut o = Odometry {
            header: msg::Header::new(msg::Time::from_secs_f64(stamp), "odom"),
            child_frame_id: "base_link".into(),
            ..Odometry::default()
        };
        o.pose.pose.position.x = pose.x as f64;
        o.pose.pose.position.y = pose.y as f64;
        o.pose.pose.orientation = msg::Quaternion::from_yaw(pose.theta as f64);
        o
    }

    /// The default camera's frame of `scene` from its start, as `ros2 sim` publishes it (the
    /// camera's optical frame), stamped `stamp`.
    fn depth_frame(scene: &crate::scene::Scene, stamp: f64, seed: u64) -> PointCloud2 {
        use rand::SeedableRng;
        let cloud = crate::sensors::depth::capture(
            scene,
            scene.start,
            &DepthCameraParams::default(),
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(seed),
        );
        crate::ros2::depth::depth_message(
            &cloud,
            msg::Time::from_secs_f64(stamp),
            "camera_depth_optical_frame",
            crate::ros2::depth::CloudFrame::Optical,
        )
    }

    #[test]
    fn the_doorway_goal_is_the_scenes_truth_in_the_odometry_frame_while_assistance_is_on() {
        use crate::geom::Pose2;
        use crate::ros2::goal::DoorwayState;
        let scene = crate::scene::Scene::load("scenes/open_doorway.ron").unwrap();
        let truth = scene.truth.unwrap();
        let goal_world = truth.center + truth.normal * 1.0;
        // The odometry frame is not the scene's: odom = T · world, T a shift and a turn.
        let t = Pose2::new(1.0, -2.0, 0.5);
        let start_odom = Pose2::new(
            t.transform_point(scene.start.position()).x,
            t.transform_point(scene.start.position()).y,
            scene.start.theta + t.theta,
        );
        let want = t.transform_point(goal_world);
        let want_yaw = truth.normal.to_angle() + t.theta;
        let mut b = Bridge::new(
            BridgeParams {
                mode: BlendMode::User,
                ..BridgeParams::default()
            },
            None,
        );
        let cloud = depth_frame(&scene, 10.0, 1);
        b.on_odom(0.0, &odom(start_odom, 10.0));
        b.on_depth(0.0, cloud.clone()).unwrap();
        // Assistance off: no detection.
        assert_eq!(b.doorway_goal(0.0).goal, None);
        assert_eq!(b.step(0.0).1.doorway.state, DoorwayState::Off);
        // The button: assistance on, the goal 1 m past the door in the odometry frame.
        b.on_joy(0.0, &joy(0.0, 0.0, true));
        let g = b
            .doorway_goal(0.0)
            .goal
            .expect("the open doorway is 2.7 m ahead");
        assert_eq!(g.header.frame_id, "odom");
        assert_eq!(g.header.stamp, msg::Time::from_secs_f64(10.0));
        let got = glam::Vec2::new(g.pose.position.x as f32, g.pose.position.y as f32);
        let err = got.distance(want);
        let yaw_err = crate::geom::wrap_angle(g.pose.orientation.yaw() as f32 - want_yaw).abs();
        eprintln!(
            "bridge goal vs truth: {:.1} mm, {:.2}°",
            err * 1e3,
            yaw_err.to_degrees()
        );
        assert!(err < 0.05 && yaw_err < 2f32.to_radians(), "{g:?} vs {want}");
        let d = b.step(0.0).1.doorway;
        assert_eq!((d.state, d.detections), (DoorwayState::Tracking, 1));
        assert_eq!(d.frame.as_deref(), Some("odom"));
        // Not due before the re-detection period (2 Hz), even with a new cloud; due after.
        // That cloud came before the odometry at its stamp: it waits for it.
        b.on_joy(0.2, &joy(0.0, 0.0, false));
        b.on_odom(0.2, &odom(start_odom, 10.2));
        b.on_depth(0.2, cloud.clone()).unwrap();
        assert_eq!(b.doorway_goal(0.2).goal, None);
        b.on_depth(0.45, depth_frame(&scene, 10.3, 2)).unwrap();
        assert_eq!(b.doorway_goal(0.5).goal, None);
        assert_eq!(b.step(0.5).1.doorway.detections, 1);
        b.on_odom(0.55, &odom(start_odom, 10.3));
        let g2 = b.doorway_goal(0.55).goal.expect("re-detected at the rate");
        assert_eq!(g2.header.stamp, msg::Time::from_secs_f64(10.3));
        assert!((g2.pose.position.x as f32 - want.x).abs() < 0.05);
        assert_eq!(b.step(0.55).1.doorway.detections, 2);
        // Due, but the cloud was read: nothing new until the next one comes.
        assert_eq!(b.doorway_goal(1.05).goal, None);
        // Without fresh odometry (the last 0.55 s old): nothing published.
        b.on_depth(1.1, cloud.clone()).unwrap();
        assert_eq!(b.doorway_goal(1.1).goal, None);
        assert_eq!(b.step(1.1).1.doorway.state, DoorwayState::NoOdom);
        // Odometry back, but none near the cloud's time (the cloud 5.0, the odometry 10–11).
        b.on_odom(1.15, &odom(start_odom, 11.0));
        let mut early = cloud.clone();
        early.header.stamp = msg::Time::from_secs_f64(5.0);
        b.on_depth(1.15, early).unwrap();
        assert_eq!(b.doorway_goal(1.15).goal, None);
        assert_eq!(b.step(1.15).1.doorway.state, DoorwayState::NoOdom);
        // Assistance off (the button again): forgotten.
        b.on_joy(1.2, &joy(0.0, 0.0, true));
        b.on_depth(1.2, cloud).unwrap();
        assert_eq!(b.doorway_goal(1.2).goal, None);
        let d = b.step(1.2).1.doorway;
        assert_eq!((d.state, d.goal), (DoorwayState::Off, None));
    }

    #[test]
    fn no_doorway_no_goal_and_unfit_clouds_say_why() {
        use crate::geom::Pose2;
        use crate::ros2::depth::DepthCloudError;
        use crate::ros2::goal::DoorwayState;
        let closed = crate::scene::Scene::load("scenes/closed_door.ron").unwrap();
        let mut b = Bridge::new(
            BridgeParams {
                mode: BlendMode::User,
                ..BridgeParams::default()
            },
            None,
        );
        b.on_joy(0.0, &joy(0.0, 0.0, true));
        b.on_odom(0.0, &odom(closed.start, 0.0));
        // No cloud yet.
        assert_eq!(b.doorway_goal(0.0).goal, None);
        let d = b.step(0.0).1.doorway;
        assert_eq!(d.state, DoorwayState::NoCloud);
        assert!(d.reason.unwrap().contains("no depth cloud"));
        // The closed door: the detector runs and finds no doorway.
        b.on_depth(0.0, depth_frame(&closed, 0.0, 1)).unwrap();
        assert_eq!(b.doorway_goal(0.0).goal, None);
        let d = b.step(0.0).1.doorway;
        assert_eq!((d.state, d.goal), (DoorwayState::NotFound, None));
        assert!(d.reason.is_some());
        // An unorganised cloud (the sensing clouds), refused at once; the state says so.
        let flat = crate::ros2::sensing::cloud_message(
            &[glam::Vec3::X],
            msg::Time::default(),
            "base_link",
        );
        assert!(matches!(
            b.on_depth(0.6, flat),
            Err(DepthCloudError::NotOrganised { .. })
        ));
        b.on_odom(1.0, &odom(Pose2::default(), 0.0));
        assert_eq!(b.doorway_goal(1.0).goal, None);
        let d = b.step(1.0).1.doorway;
        assert_eq!(d.state, DoorwayState::NoCloud);
        assert!(
            d.reason.unwrap().contains("not organised"),
            "{:?}",
            b.step(1.0).1.doorway
        );
        // A cloud of the right shape whose data does not hold it: refused when read, no panic.
        let mut bad = depth_frame(&closed, 0.0, 1);
        bad.data.truncate(1000);
        b.on_depth(1.0, bad).unwrap();
        let step = b.doorway_goal(1.0);
        assert!(matches!(step.refused, Some(DepthCloudError::Layout(_))));
        assert_eq!(step.goal, None);
        // Detection off (no depth or goal topic): never runs.
        let mut off = Bridge::new(
            BridgeParams {
                mode: BlendMode::User,
                doorway_goal: false,
                ..BridgeParams::default()
            },
            None,
        );
        off.on_joy(0.0, &joy(0.0, 0.0, true));
        off.on_depth(0.0, depth_frame(&closed, 0.0, 1)).unwrap();
        assert_eq!(
            off.doorway_goal(0.0),
            crate::ros2::goal::DoorwayStep::default()
        );
        assert_eq!(off.step(0.0).1.doorway.state, DoorwayState::Disabled);
    }
}
