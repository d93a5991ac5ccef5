//! The bridge's doorway goal, without DDS: the depth camera's organised cloud and `/odom` in,
//! the goal 1 m past a detected doorway out, as geometry_msgs/PoseStamped in the odometry
//! frame — the simulator's doorway assistance ([`crate::sim::assist`]) on a real chair's topics,
//! with the same library parts: [`DoorwayAccumulator`] (each wall's evidence summed over the
//! last frames, in the odometry frame), [`DoorwayTracker`] (gating, smoothing, holding the
//! goal while the doorway is out of view, loss) and its goal
//! ([`crate::doorway::goal_pose_at`], `tracker.goal.goal_distance_m` past the centre along
//! the normal).
//!
//! **When.** As in the simulator, the detector runs only while assistance is on (the
//! `/joy` button toggles it), at the tracker's re-detection rate
//! ([`TrackerParams::redetect_rate_hz`], 2 Hz), each time on a depth cloud not read before
//! and at most [`DoorwaySetup::cloud_timeout`] old; turning assistance off forgets the
//! doorway and its evidence. The goal is what a ROS 2 stack navigates to (Nav2's
//! `bt_navigator` takes a PoseStamped on `/goal_pose` as a new NavigateToPose goal), so it
//! is asked for with the button, as the simulator's assistance is, and not sent whenever a
//! doorway happens to be in view.
//!
//! **What is published.** After every detection while the tracker holds a goal (the doorway
//! just (re-)detected, or out of view and held): the goal, in the frame of `/odom`'s header,
//! stamped with the cloud's stamp (or, when the cloud has none, the odometry's). A doorway not
//! found, lost, or a detection that could not run publishes nothing.
//!
//! **Frames.** The detector's cloud is in the chair frame ([`super::depth`]); the chair's
//! pose in the odometry frame is `/odom`'s pose at the cloud's stamp, as a tf lookup at the
//! stamp would give it: interpolated between the two odometry messages around it (at most
//! 0.25 s apart), else the nearest within 0.05 s; a cloud newer than the newest odometry
//! waits up to 0.2 s for it; without stamps (either stamp zero), the newest. Without
//! fresh odometry (none for `odom_timeout`, or none at the cloud's stamp) nothing is
//! published: a goal in the chair frame would be wrong as soon as the chair moved, and the
//! evidence of several frames cannot be summed without the poses.
//!
//! The state of the last attempt ([`DoorwayDiag`]) goes into the bridge's diagnostics.

use std::collections::VecDeque;

use serde::Serialize;

use super::depth::{DepthCloudError, check_shape, depth_cloud};
use super::msg::{Header, Odometry, Point, PointCloud2, Pose, PoseStamped, Quaternion, Time};
use crate::doorway::{
    DetectorParams, DoorwayAccumulator, DoorwayTracker, TrackStatus, TrackerParams,
};
use crate::geom::{Pose2, wrap_angle};
use crate::pointcloud::CameraModel;

/// Odometry kept for looking up the pose at a cloud's stamp, s (by arrival).
const ODOM_HISTORY_S: f64 = 2.0;
/// At most this many odometry messages kept.
const ODOM_HISTORY_MAX: usize = 512;
/// The pose at a cloud's stamp is interpolated between two odometry messages at most this
/// far apart, s ...
const ODOM_GAP_S: f64 = 0.25;
/// ... else it is the nearest message's, within this, s (0.5 m/s × 0.05 s = 2.5 cm).
const ODOM_MATCH_S: f64 = 0.05;
/// A cloud newer than the newest odometry waits this long for the odometry at its stamp,
/// s (a large cloud can overtake the odometry sent after it).
const ODOM_WAIT_S: f64 = 0.2;

/// The pose at a cloud's stamp.
enum PoseLookup {
    /// The pose, the odometry frame, and the stamp to give the goal.
    Found(Pose2, String, f64),
    /// The cloud is newer than the newest odometry: wait for it.
    Ahead,
    /// No usable odometry: why.
    Missing(String),
}

/// What the doorway detection is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DoorwayState {
    /// No depth topic or no goal topic: detection never runs.
    Disabled,
    /// Assistance off: no detection, nothing tracked.
    Off,
    /// Assistance on, but no usable depth cloud (none yet, too old, or refused: see the
    /// reason).
    NoCloud,
    /// A cloud, but no fresh odometry at its time: nothing published.
    NoOdom,
    /// The detector ran and found no doorway (the reason says why).
    NotFound,
    /// A doorway (re-)detected: its goal published.
    Tracking,
    /// Not re-detected; the goal held in the odometry frame is published.
    Holding,
    /// Not re-detected for the tracker's loss timeout: no goal.
    Lost,
}

/// The doorway detection's part of the diagnostics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DoorwayDiag {
    pub state: DoorwayState,
    /// Why there is no goal (the detector's reason, a refused cloud, missing odometry), or
    /// why the doorway is held.
    pub reason: Option<String>,
    /// The goal last published while the doorway is tracked: x, y (m), yaw (rad) in `frame`.
    pub goal: Option<[f32; 3]>,
    /// The odometry frame of the goal.
    pub frame: Option<String>,
    /// The bridge's clock at the last detection, s.
    pub detected_at: Option<f64>,
    /// Consistent detections of the tracked doorway.
    pub detections: u32,
}

impl DoorwayDiag {
    fn new(state: DoorwayState) -> Self {
        Self {
            state,
            reason: None,
            goal: None,
            frame: None,
            detected_at: None,
            detections: 0,
        }
    }
}

/// One detection's outcome: the goal to publish, and a cloud refused on the way (for the
/// node to report).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DoorwayStep {
    pub goal: Option<PoseStamped>,
    pub refused: Option<DepthCloudError>,
}

#[derive(Debug, Clone)]
struct OdomSample {
    arrival: f64,
    stamp: f64,
    frame: String,
    pose: Pose2,
}

/// Where the doorway goal comes from: the settings of [`DoorwayGoal::new`].
#[derive(Debug, Clone)]
pub struct DoorwaySetup {
    /// Whether detection runs at all (a depth topic and a goal topic are set).
    pub enabled: bool,
    /// The configured camera: the depth clouds must be its size, on its rays.
    pub camera: CameraModel,
    /// The chair's frame and the camera's optical frame (the accepted cloud frames).
    pub base_frame: String,
    pub camera_frame: String,
    pub detector: DetectorParams,
    pub tracker: TrackerParams,
    /// A cloud older than this is not detected on, s.
    pub cloud_timeout: f64,
    /// Odometry older than this (or farther than this from the cloud's stamp) is not used, s.
    pub odom_timeout: f64,
}

/// The doorway goal's state. See the module docs.
pub struct DoorwayGoal {
    setup: DoorwaySetup,
    accumulator: DoorwayAccumulator,
    tracker: DoorwayTracker,
    /// The odometry frame the evidence and the track are in.
    frame: Option<String>,
    /// The newest cloud not detected on yet, with its arrival.
    cloud: Option<(f64, PointCloud2)>,
    /// The newest refusal of a cloud's shape or frame.
    refused: Option<DepthCloudError>,
    odom: VecDeque<OdomSample>,
    diag: DoorwayDiag,
}

impl DoorwayGoal {
    pub fn new(setup: DoorwaySetup) -> Self {
        let state = if setup.enabled {
            DoorwayState::Off
        } else {
            DoorwayState::Disabled
        };
        Self {
            tracker: DoorwayTracker::new(setup.tracker),
            setup,
            accumulator: DoorwayAccumulator::new(),
            frame: None,
            cloud: None,
            refused: None,
            odom: VecDeque::new(),
            diag: DoorwayDiag::new(state),
        }
    }

    /// The state of the last update.
    pub fn diag(&self) -> &DoorwayDiag {
        &self.diag
    }

    /// A depth cloud received at `now`: kept for the next detection if its shape and frame
    /// fit (checked at once, so a wrong topic is reported while assistance is still off; the
    /// points are read only when the detector runs).
    pub fn on_depth(&mut self, now: f64, cloud: PointCloud2) -> Result<(), DepthCloudError> {
        if !self.setup.enabled {
            return Ok(());
        }
        let s = &self.setup;
        match check_shape(&cloud, &s.camera, &s.base_frame, &s.camera_frame) {
            Ok(_) => {
                self.refused = None;
                self.cloud = Some((now, cloud));
                Ok(())
            }
            Err(e) => {
                self.refused = Some(e.clone());
                Err(e)
            }
        }
    }

    /// An `/odom` message received at `now` (a pose that is not finite is dropped).
    pub fn on_odom(&mut self, now: f64, odom: &Odometry) {
        let p = &odom.pose.pose;
        let pose = Pose2::new(
            p.position.x as f32,
            p.position.y as f32,
            p.orientation.yaw() as f32,
        );
        if !pose.is_finite() {
            return;
        }
        while self.odom.len() >= ODOM_HISTORY_MAX
            || self
                .odom
                .front()
                .is_some_and(|o| now - o.arrival > ODOM_HISTORY_S)
        {
            self.odom.pop_front();
        }
        self.odom.push_back(OdomSample {
            arrival: now,
            stamp: odom.header.stamp.as_secs_f64(),
            frame: odom.header.frame_id.clone(),
            pose,
        });
    }

    /// The chair's pose in the odometry frame at `stamp` (0: the newest), with the frame and
    /// the stamp to give the goal; see [`PoseLookup`].
    fn pose_at(&self, now: f64, stamp: f64) -> PoseLookup {
        let timeout = self.setup.odom_timeout;
        let newest = match self.odom.back() {
            Some(o) if now - o.arrival <= timeout => o,
            Some(_) => return PoseLookup::Missing(format!("no /odom for {timeout} s")),
            None => return PoseLookup::Missing("no /odom yet".into()),
        };
        if stamp <= 0.0 || newest.stamp <= 0.0 {
            return PoseLookup::Found(newest.pose, newest.frame.clone(), newest.stamp);
        }
        if stamp > newest.stamp && stamp - newest.stamp <= timeout {
            return PoseLookup::Ahead;
        }
        let same = |o: &&OdomSample| o.frame == newest.frame;
        // The two messages around the stamp, else the nearest.
        let after = self.odom.iter().filter(same).find(|o| o.stamp >= stamp);
        let before = self
            .odom
            .iter()
            .filter(same)
            .rev()
            .find(|o| o.stamp <= stamp);
        let pose = match (before, after) {
            (Some(a), Some(b)) if b.stamp - a.stamp <= ODOM_GAP_S => {
                let k = if b.stamp > a.stamp {
                    ((stamp - a.stamp) / (b.stamp - a.stamp)) as f32
                } else {
                    0.0
                };
                let lerp = |x: f32, y: f32| x + k * (y - x);
                Some(Pose2::new(
                    lerp(a.pose.x, b.pose.x),
                    lerp(a.pose.y, b.pose.y),
                    a.pose.theta + k * wrap_angle(b.pose.theta - a.pose.theta),
                ))
            }
            (a, b) => [a, b]
                .into_iter()
                .flatten()
                .filter(|o| (o.stamp - stamp).abs() <= ODOM_MATCH_S)
                .min_by(|x, y| (x.stamp - stamp).abs().total_cmp(&(y.stamp - stamp).abs()))
                .map(|o| o.pose),
        };
        match pose {
            Some(p) => PoseLookup::Found(p, newest.frame.clone(), stamp),
            None => PoseLookup::Missing(format!(
                "no /odom within {ODOM_MATCH_S} s of the cloud's stamp {stamp:.3} s"
            )),
        }
    }

    /// The newest odometry when it is within [`ODOM_MATCH_S`] of `stamp` (a cloud that
    /// waited for odometry that never came).
    fn pose_nearest(&self, stamp: f64) -> PoseLookup {
        match self.odom.back() {
            Some(o) if (o.stamp - stamp).abs() <= ODOM_MATCH_S => {
                PoseLookup::Found(o.pose, o.frame.clone(), stamp)
            }
            _ => PoseLookup::Missing(format!(
                "no /odom within {ODOM_MATCH_S} s of the cloud's stamp {stamp:.3} s"
            )),
        }
    }

    fn reset(&mut self) {
        self.accumulator.reset();
        self.tracker.reset();
        self.frame = None;
    }

    /// One update at `now` with assistance `assist`: detects when due and a cloud is there,
    /// and says what to publish.
    pub fn update(&mut self, now: f64, assist: bool) -> DoorwayStep {
        let mut step = DoorwayStep::default();
        if !self.setup.enabled {
            return step;
        }
        if !assist {
            if self.diag.state != DoorwayState::Off {
                self.reset();
                self.diag = DoorwayDiag::new(DoorwayState::Off);
            }
            return step;
        }
        if self.diag.state == DoorwayState::Off {
            self.diag = DoorwayDiag::new(DoorwayState::NoCloud);
        }
        if !self.tracker.is_due(now) {
            return step;
        }
        let fresh = match self.cloud.take() {
            Some((t, m)) if now - t <= self.setup.cloud_timeout => Some((t, m)),
            _ => None,
        };
        let Some((arrival, msg)) = fresh else {
            // Waits for a cloud; says why there is none unless a detection ran recently.
            let stale = self
                .diag
                .detected_at
                .is_none_or(|t| now - t > self.setup.cloud_timeout);
            if stale {
                self.diag.state = DoorwayState::NoCloud;
                self.diag.goal = None;
                self.diag.reason = Some(match &self.refused {
                    Some(e) => format!("depth cloud refused: {e}"),
                    None => format!("no depth cloud in the last {} s", self.setup.cloud_timeout),
                });
            }
            return step;
        };
        let cloud_stamp = msg.header.stamp.as_secs_f64();
        let lookup = match self.pose_at(now, cloud_stamp) {
            PoseLookup::Ahead if now - arrival <= ODOM_WAIT_S => {
                // The odometry at the cloud's stamp is on its way: keep the cloud.
                self.cloud = Some((arrival, msg));
                return step;
            }
            PoseLookup::Ahead => self.pose_nearest(cloud_stamp),
            other => other,
        };
        let (pose, frame, stamp) = match lookup {
            PoseLookup::Found(p, f, s) => (p, f, s),
            PoseLookup::Ahead | PoseLookup::Missing(_) => {
                self.diag.state = DoorwayState::NoOdom;
                self.diag.goal = None;
                self.diag.reason = Some(match lookup {
                    PoseLookup::Missing(why) => why,
                    _ => format!("no /odom at the cloud's stamp {cloud_stamp:.3} s"),
                });
                return step;
            }
        };
        let s = &self.setup;
        let cloud = match depth_cloud(&msg, &s.camera, &s.base_frame, &s.camera_frame) {
            Ok(c) => c,
            Err(e) => {
                self.diag.state = DoorwayState::NoCloud;
                self.diag.goal = None;
                self.diag.reason = Some(format!("depth cloud refused: {e}"));
                self.refused = Some(e.clone());
                step.refused = Some(e);
                return step;
            }
        };
        if self.frame.as_ref().is_some_and(|f| *f != frame) {
            // The odometry changed frames: the evidence and the track were in the old one.
            self.reset();
        }
        self.frame = Some(frame.clone());
        let result = self
            .accumulator
            .detect(&cloud, pose, now, &self.setup.detector);
        let found = result.best().map(|d| d.to_world(pose));
        let status = self.tracker.update(found, now);
        let goal = self.tracker.goal();
        self.diag = DoorwayDiag {
            state: match status {
                TrackStatus::NotFound => DoorwayState::NotFound,
                TrackStatus::Tracking => DoorwayState::Tracking,
                TrackStatus::Holding { .. } => DoorwayState::Holding,
                TrackStatus::Lost => DoorwayState::Lost,
            },
            reason: match status {
                TrackStatus::Holding { since_seen_s } => Some(format!(
                    "held: not re-detected for {since_seen_s:.1} s ({})",
                    result
                        .reason
                        .as_ref()
                        .map_or("another doorway".into(), |r| r.to_string())
                )),
                TrackStatus::Lost => Some(format!(
                    "lost: not re-detected for {} s",
                    self.tracker.params().lost_timeout_s
                )),
                _ => result.reason.as_ref().map(|r| r.to_string()),
            },
            goal: goal.map(|g| [g.x, g.y, g.theta]),
            frame: Some(frame.clone()),
            detected_at: Some(now),
            detections: self.tracker.detections(),
        };
        step.goal = goal.map(|g| PoseStamped {
            header: Header::new(Time::from_secs_f64(stamp), &frame),
            pose: Pose {
                position: Point {
                    x: g.x as f64,
                    y: g.y as f64,
                    z: 0.0,
                },
                orientation: Quaternion::from_yaw(g.theta as f64),
            },
        });
        step
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::depth::DepthCameraParams;

    fn goal() -> DoorwayGoal {
        DoorwayGoal::new(DoorwaySetup {
            enabled: true,
            camera: DepthCameraParams::default().camera_model(),
            base_frame: "base_link".into(),
            camera_frame: "camera_depth_optical_frame".into(),
            detector: DetectorParams::default(),
            tracker: TrackerParams::default(),
            cloud_timeout: 0.5,
            odom_timeout: 0.5,
        })
    }

    fn odom(frame: &str, stamp: f64, x: f64, yaw: f64) -> Odometry {
        let mut o = Odometry {
            header: Header::new(Time::from_secs_f64(stamp), frame),
            ..Odometry::default()
        };
        o.pose.pose.position.x = x;
        o.pose.pose.orientation = Quaternion::from_yaw(yaw);
        o
    }

    fn found(l: PoseLookup) -> (Pose2, String, f64) {
        match l {
            PoseLookup::Found(p, f, s) => (p, f, s),
            PoseLookup::Ahead => panic!("ahead"),
            PoseLookup::Missing(why) => panic!("missing: {why}"),
        }
    }

    fn missing(l: PoseLookup) -> String {
        match l {
            PoseLookup::Missing(why) => why,
            _ => panic!("not missing"),
        }
    }

    #[test]
    fn the_pose_at_a_clouds_stamp_is_interpolated_between_odometry_messages() {
        let mut g = goal();
        assert!(missing(g.pose_at(0.0, 1.0)).contains("no /odom yet"));
        // Heading across ±π: the short way round.
        g.on_odom(0.0, &odom("odom", 1.0, 0.0, 3.0));
        g.on_odom(0.1, &odom("odom", 1.1, 1.0, -3.0));
        let (p, frame, stamp) = found(g.pose_at(0.1, 1.075));
        assert_eq!((frame.as_str(), stamp), ("odom", 1.075));
        assert!((p.x - 0.75).abs() < 1e-5, "{p:?}");
        let half_way = 3.0 + 0.75 * wrap_angle(-3.0 - 3.0);
        assert!((p.theta - half_way).abs() < 1e-5 && p.theta > 3.0, "{p:?}");
        // Newer than the newest message: wait for it; far newer or older: none; a little
        // older than the oldest: the oldest.
        assert!(matches!(g.pose_at(0.1, 1.3), PoseLookup::Ahead));
        assert!(missing(g.pose_at(0.1, 2.0)).contains("within 0.05 s"));
        assert_eq!(found(g.pose_at(0.1, 0.98)).0.x, 0.0);
        assert!(matches!(g.pose_at(0.1, 0.9), PoseLookup::Missing(_)));
        assert_eq!(found(g.pose_nearest(1.12)).0.x, 1.0);
        assert!(matches!(g.pose_nearest(1.3), PoseLookup::Missing(_)));
        // A cloud without a stamp: the newest, stamped as it is.
        assert_eq!(found(g.pose_at(0.1, 0.0)).2, 1.1);
        // Messages too far apart to interpolate between (0.4 s).
        g.on_odom(0.5, &odom("odom", 1.5, 2.0, 0.0));
        assert!(matches!(g.pose_at(0.5, 1.3), PoseLookup::Missing(_)));
        // Stale odometry: none, whatever the stamps.
        assert!(missing(g.pose_at(1.1, 1.5)).contains("no /odom for"));
        // A pose that is not finite is dropped.
        g.on_odom(0.6, &odom("odom", 1.6, f64::NAN, 0.0));
        assert_eq!(g.odom.len(), 3);
    }
}
