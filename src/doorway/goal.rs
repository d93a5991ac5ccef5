//! The assistance goal (paper Sec. III: "a point 1 meter inside the door, pointing outwards
//! from the door in the direction normal to the doorway") and the doorway tracker that
//! keeps it in the world frame while assistance runs.
//!
//! The tracker is a plain struct: the simulation calls [`DoorwayTracker::update`] with each
//! re-detection (at [`TrackerParams::redetect_rate_hz`], see [`DoorwayTracker::is_due`])
//! already moved to the world frame, and reads [`DoorwayTracker::goal`]. A re-detection
//! within the gate refines the doorway; while none comes (the doorway is too near or out
//! of view) the goal is held; after [`TrackerParams::lost_timeout_s`] without a consistent
//! detection the doorway is reported [`TrackStatus::Lost`] and no goal is given.

use serde::{Deserialize, Serialize};

use super::detector::Doorway;
use crate::geom::Pose2;

/// Where the goal lies relative to the doorway.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct GoalParams {
    /// Distance of the goal past the doorway's centre along its normal, metres (paper
    /// Sec. III: 1 m).
    pub goal_distance_m: f32,
    /// When the goal at `goal_distance_m` is infeasible (in an obstacle's inflation: a
    /// hallway narrower than the chair's length plus its margins beyond the door), the goal is
    /// moved back toward the door, but never nearer than this past it, metres (not in the
    /// paper; half the paper's distance still has the whole chair through the doorway).
    pub min_goal_distance_m: f32,
    /// Step of that search, metres.
    pub adapt_step_m: f32,
}

impl Default for GoalParams {
    fn default() -> Self {
        Self {
            goal_distance_m: 1.0,
            min_goal_distance_m: 0.5,
            adapt_step_m: 0.05,
        }
    }
}

impl GoalParams {
    /// The poses to try, in order, when the goal `goal` (heading along the doorway's normal)
    /// is infeasible: moved back toward the door by one step at a time, down to
    /// [`GoalParams::min_goal_distance_m`] past it.
    pub fn fallbacks(&self, goal: Pose2) -> impl Iterator<Item = (f32, Pose2)> + use<> {
        let span = (self.goal_distance_m - self.min_goal_distance_m).max(0.0);
        let step = self.adapt_step_m.max(1e-3);
        let n = (span / step).ceil() as usize;
        let back = -goal.forward();
        (1..=n).map(move |i| {
            let d = (i as f32 * step).min(span);
            let p = goal.position() + back * d;
            (d, Pose2::new(p.x, p.y, goal.theta))
        })
    }
}

/// The goal [`GoalParams::default`] puts past `doorway`: 1 m beyond its centre along the
/// normal, heading along the normal. Same frame as the doorway.
pub fn goal_pose(doorway: &Doorway) -> Pose2 {
    goal_pose_at(doorway, GoalParams::default().goal_distance_m)
}

/// The goal `distance` metres past the doorway's centre along its normal, heading along it.
pub fn goal_pose_at(doorway: &Doorway, distance: f32) -> Pose2 {
    let n = doorway.normal.normalize_or_zero();
    let p = doorway.center + n * distance;
    Pose2::new(p.x, p.y, n.y.atan2(n.x))
}

/// Parameters of the doorway tracker.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct TrackerParams {
    /// How often the detector re-runs while assistance is on, Hz (2 Hz: the detector
    /// costs a few milliseconds; the chair moves ≤ 0.5 m between runs).
    pub redetect_rate_hz: f32,
    /// A re-detection whose centre is farther than this from the tracked one is another
    /// doorway (or a wrong one) and is ignored, metres.
    pub gate_distance_m: f32,
    /// ... or whose normal differs by more than this, degrees.
    pub gate_angle_deg: f32,
    /// Weight of a consistent re-detection in the running estimate (exponential smoothing).
    pub smoothing: f32,
    /// Without a consistent detection for this long the doorway is lost, seconds (long
    /// enough to hold the goal while the chair passes through the door, where the camera
    /// is too near to see it).
    pub lost_timeout_s: f32,
    /// Where the goal lies.
    pub goal: GoalParams,
}

impl Default for TrackerParams {
    fn default() -> Self {
        Self {
            redetect_rate_hz: 2.0,
            gate_distance_m: 0.4,
            gate_angle_deg: 20.0,
            smoothing: 0.3,
            lost_timeout_s: 5.0,
            goal: GoalParams::default(),
        }
    }
}

/// What the tracker knows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrackStatus {
    /// No doorway detected since the last reset.
    NotFound,
    /// The doorway was (re-)detected at the last update.
    Tracking,
    /// The doorway is out of view; its goal is held in the world frame.
    Holding { since_seen_s: f32 },
    /// No consistent detection for longer than the timeout: no goal.
    Lost,
}

/// Tracks one doorway in the world frame. See the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct DoorwayTracker {
    params: TrackerParams,
    doorway: Option<Doorway>,
    last_seen: f64,
    last_attempt: Option<f64>,
    status: TrackStatus,
    detections: u32,
    /// Consistent detections in a row (reset by an update without one).
    consecutive: u32,
}

impl DoorwayTracker {
    pub fn new(params: TrackerParams) -> Self {
        Self {
            params,
            doorway: None,
            last_seen: 0.0,
            last_attempt: None,
            status: TrackStatus::NotFound,
            detections: 0,
            consecutive: 0,
        }
    }

    pub fn params(&self) -> &TrackerParams {
        &self.params
    }

    /// Forgets the doorway (assistance switched off).
    pub fn reset(&mut self) {
        *self = Self::new(self.params);
    }

    /// Whether a re-detection is due at time `t` (seconds), at the re-detection rate.
    pub fn is_due(&self, t: f64) -> bool {
        match self.last_attempt {
            None => true,
            Some(last) => t - last >= 1.0 / self.params.redetect_rate_hz.max(1e-3) as f64 - 1e-9,
        }
    }

    /// Feeds one detection attempt at time `t` (seconds): the chosen doorway already in the
    /// world frame, or `None` when the detector found none.
    pub fn update(&mut self, detection_in_world: Option<Doorway>, t: f64) -> TrackStatus {
        self.last_attempt = Some(t);
        let det = detection_in_world.filter(|d| {
            d.center.is_finite()
                && d.normal.is_finite()
                && d.normal.length() > 0.5
                && d.width.is_finite()
        });
        match (self.doorway, det) {
            (None, Some(d)) => {
                self.doorway = Some(Doorway {
                    normal: d.normal.normalize(),
                    ..d
                });
                self.last_seen = t;
                self.detections = 1;
                self.consecutive = 1;
                self.status = TrackStatus::Tracking;
            }
            (Some(cur), Some(d)) if self.consistent(&cur, &d) => {
                let a = self.params.smoothing.clamp(0.0, 1.0);
                let mix = |x: f32, y: f32| x + a * (y - x);
                let normal = (cur.normal + a * (d.normal - cur.normal)).normalize_or(cur.normal);
                self.doorway = Some(Doorway {
                    center: cur.center + a * (d.center - cur.center),
                    normal,
                    width: mix(cur.width, d.width),
                    confidence: mix(cur.confidence, d.confidence),
                });
                self.last_seen = t;
                self.detections += 1;
                self.consecutive += 1;
                self.status = TrackStatus::Tracking;
            }
            (Some(_), _) => {
                self.consecutive = 0;
                let since = (t - self.last_seen) as f32;
                if since > self.params.lost_timeout_s {
                    self.doorway = None;
                    self.status = TrackStatus::Lost;
                } else {
                    self.status = TrackStatus::Holding {
                        since_seen_s: since,
                    };
                }
            }
            (None, None) => {}
        }
        self.status
    }

    fn consistent(&self, cur: &Doorway, d: &Doorway) -> bool {
        cur.center.distance(d.center) <= self.params.gate_distance_m
            && cur.normal.dot(d.normal.normalize()) >= self.params.gate_angle_deg.to_radians().cos()
    }

    /// The status after the last update.
    pub fn status(&self) -> TrackStatus {
        self.status
    }

    /// The tracked doorway in the world frame (none when not found or lost).
    pub fn doorway(&self) -> Option<Doorway> {
        self.doorway
    }

    /// The goal in the world frame (none when not found or lost).
    pub fn goal(&self) -> Option<Pose2> {
        self.doorway
            .map(|d| goal_pose_at(&d, self.params.goal.goal_distance_m))
    }

    /// Consistent detections since the track started.
    pub fn detections(&self) -> u32 {
        self.detections
    }

    /// Consistent detections in a row up to the last update (0 after one without).
    pub fn consecutive(&self) -> u32 {
        self.consecutive
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fallbacks_step_back_toward_the_door_down_to_the_minimum() {
        let g = GoalParams::default();
        let goal = Pose2::new(0.0, 4.0, std::f32::consts::FRAC_PI_2);
        let f: Vec<(f32, Pose2)> = g.fallbacks(goal).collect();
        assert_eq!(f.len(), 10);
        assert!((f[0].0 - 0.05).abs() < 1e-6 && (f[9].0 - 0.5).abs() < 1e-6);
        for (d, p) in &f {
            assert!((p.y - (4.0 - d)).abs() < 1e-5 && p.x.abs() < 1e-5);
            assert_eq!(p.theta, goal.theta);
        }
        let none = GoalParams {
            min_goal_distance_m: 1.0,
            ..GoalParams::default()
        };
        assert_eq!(none.fallbacks(goal).count(), 0);
    }
    use glam::Vec2;

    fn door(x: f32) -> Doorway {
        Doorway {
            center: Vec2::new(x, 3.0),
            normal: Vec2::Y,
            width: 0.9,
            confidence: 0.8,
        }
    }

    #[test]
    fn goal_is_one_metre_past_the_centre_along_the_normal() {
        let d = Doorway {
            center: Vec2::new(1.0, 2.0),
            normal: Vec2::new(0.6, 0.8),
            width: 0.9,
            confidence: 1.0,
        };
        let g = goal_pose(&d);
        assert!((g.x - 1.6).abs() < 1e-6 && (g.y - 2.8).abs() < 1e-6);
        assert!((g.theta - 0.8f32.atan2(0.6)).abs() < 1e-6);
        let g2 = goal_pose_at(&d, 2.0);
        assert!((g2.position() - Vec2::new(2.2, 3.6)).length() < 1e-6);
    }

    #[test]
    fn tracker_smooths_holds_and_loses() {
        let mut tr = DoorwayTracker::new(TrackerParams::default());
        assert!(tr.is_due(0.0));
        assert_eq!(tr.update(None, 0.0), TrackStatus::NotFound);
        assert!(tr.goal().is_none());
        assert!(!tr.is_due(0.2) && tr.is_due(0.5));
        assert_eq!(tr.update(Some(door(0.0)), 0.5), TrackStatus::Tracking);
        // A consistent re-detection 10 cm away moves the estimate by the smoothing weight.
        tr.update(Some(door(0.1)), 1.0);
        assert!((tr.doorway().unwrap().center.x - 0.03).abs() < 1e-6);
        // A detection 2 m away is another doorway: ignored, the goal is held.
        assert!(matches!(
            tr.update(Some(door(2.0)), 1.5),
            TrackStatus::Holding { .. }
        ));
        assert!((tr.doorway().unwrap().center.x - 0.03).abs() < 1e-6);
        let g = tr.goal().unwrap();
        assert!((g.y - 4.0).abs() < 1e-6);
        // Out of view for less than the timeout: held; beyond: lost, no goal.
        assert!(matches!(tr.update(None, 5.9), TrackStatus::Holding { .. }));
        assert_eq!(tr.update(None, 6.6), TrackStatus::Lost);
        assert!(tr.goal().is_none());
        // A new detection starts a new track.
        assert_eq!(tr.update(Some(door(2.0)), 7.0), TrackStatus::Tracking);
        assert_eq!(tr.detections(), 1);
        // Garbage is not a detection.
        let bad = Doorway {
            center: Vec2::NAN,
            ..door(0.0)
        };
        assert!(matches!(
            tr.update(Some(bad), 7.5),
            TrackStatus::Holding { .. }
        ));
    }
}
