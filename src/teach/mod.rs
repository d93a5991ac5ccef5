//! The scripted teacher: teleoperates the chair through a doorway as a clinician would
//! when recording demonstrations (paper Sec. IV-C).
//!
//! It is an input source like any other ([`UserModel`]) and is not the planner: it follows
//! a smooth hand-made path — from its start, to a point before the door, through the door's
//! centre, to an exit pose — by pure pursuit, at a slow or a moderate speed. On top of that
//! it *deliberately shows the limits* of the acceptable angular-speed range (footnote 4):
//! it weaves, and the weave's amplitude is, at every control tick, the largest of a ladder
//! of amplitudes for which holding that turn (either way) for a look-ahead horizon keeps the
//! footprint a safety margin away from everything, judged on the true scene geometry (a
//! clinician sees the room). Tight spaces and higher speeds therefore show a narrower range,
//! open space at low speed a wide one — because of geometry, not because anything says so.
//! It never collides (tested).

use glam::Vec2;

use crate::chair::ChairParams;
use crate::geom::{Pose2, wrap_angle};
use crate::input::scripted::lookahead_point;
use crate::input::{UserCommand, UserModel, UserObservation};
use crate::scene::Scene;

/// The teacher's speed classes (Sec. IV-C: "moderate and slow translational speeds").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TeachSpeed {
    Slow,
    Moderate,
}

/// Teacher parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeacherParams {
    /// Cruise speed of the slow class, m/s.
    pub slow_speed: f32,
    /// Cruise speed of the moderate class, m/s.
    pub moderate_speed: f32,
    /// Weave frequency, Hz.
    pub weave_hz: f32,
    /// The amplitude ladder, rad/s, largest first; the chair's limit is 1.2 rad/s.
    pub amplitudes: [f32; 8],
    /// Look-ahead for the safety check of a weave amplitude, s.
    pub horizon: f32,
    /// Clearance the teacher keeps from everything, m.
    pub margin: f32,
    /// Pure-pursuit look-ahead, m.
    pub lookahead: f32,
    /// Distance before the door plane of the approach waypoint, m.
    pub pre_door: f32,
    /// Largest lateral acceleration v·ω the teacher shows, m/s²: what a clinician finds
    /// comfortable for a seated passenger (ride-comfort studies put it at 0.3–0.5 m/s²).
    /// It makes the shown range narrower at higher speed.
    pub max_lateral_accel: f32,
}

impl Default for TeacherParams {
    fn default() -> Self {
        Self {
            slow_speed: 0.3,
            moderate_speed: 0.6,
            weave_hz: 0.8,
            amplitudes: [1.0, 0.8, 0.6, 0.45, 0.3, 0.2, 0.1, 0.0],
            horizon: 1.2,
            margin: 0.05,
            lookahead: 0.5,
            pre_door: 1.3,
            max_lateral_accel: 0.35,
        }
    }
}

/// One demonstration to drive: where to exit, how fast.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeachPlan {
    /// Exit pose past the door.
    pub exit: Pose2,
    pub speed: TeachSpeed,
    /// Weave phase offset, rad (so demonstrations differ).
    pub phase: f32,
}

/// Candidate exits past a doorway, most natural first: straight through, then turning away
/// to either side. Only those whose footprint is clear by `margin` are returned.
pub fn exit_candidates(scene: &Scene, chair: &ChairParams, margin: f32) -> Vec<Pose2> {
    let Some(d) = scene.truth else {
        return Vec::new();
    };
    let base = d.normal.to_angle();
    let mut out = Vec::new();
    for (dist, lateral, turn) in [
        (1.3f32, 0.0f32, 0.0f32),
        (2.0, 0.6, 0.7),
        (2.0, -0.6, -0.7),
        (1.6, 0.25, 0.3),
        (1.6, -0.25, -0.3),
        (0.86, 1.6, std::f32::consts::FRAC_PI_2),
        (0.86, -1.6, -std::f32::consts::FRAC_PI_2),
    ] {
        let p = d.center + d.normal * dist + d.normal.perp() * lateral;
        let pose = Pose2::new(p.x, p.y, base + turn);
        // Reachable: the straight run from past the door to the exit is clear too.
        let from = d.center + d.normal * dist.min(1.0);
        let heading = if p.distance(from) > 1e-3 {
            (p - from).to_angle()
        } else {
            pose.theta
        };
        let run_clear = (0..=10).all(|k| {
            let q = from + (p - from) * (k as f32 / 10.0);
            footprint_clearance(scene, chair, Pose2::new(q.x, q.y, heading)) > margin
        });
        if run_clear && footprint_clearance(scene, chair, pose) > margin + 0.1 {
            out.push(pose);
        }
    }
    out
}

/// Smallest distance from the footprint's boundary to any solid the chair could hit, m
/// (sampled every 5 cm along the boundary; for the teacher's margin checks).
pub fn footprint_clearance(scene: &Scene, chair: &ChairParams, pose: Pose2) -> f32 {
    let c = chair.footprint_corners();
    let mut best = f32::INFINITY;
    for i in 0..4 {
        let (a, b) = (c[i], c[(i + 1) % 4]);
        let n = ((a.distance(b) / 0.05).ceil() as usize).max(1);
        for k in 0..n {
            let p = pose.transform_point(a + (b - a) * (k as f32 / n as f32));
            best = best.min(scene.nearest_solid_distance(p, 0.0, chair.height));
        }
    }
    best
}

/// The teacher as an input source.
pub struct Teacher {
    params: TeacherParams,
    chair: ChairParams,
    plan: TeachPlan,
    path: Vec<Vec2>,
    done: bool,
}

impl Teacher {
    pub fn new(params: TeacherParams, chair: ChairParams, plan: TeachPlan) -> Self {
        Self {
            params,
            chair,
            plan,
            path: Vec::new(),
            done: false,
        }
    }

    fn speed(&self) -> f32 {
        match self.plan.speed {
            TeachSpeed::Slow => self.params.slow_speed,
            TeachSpeed::Moderate => self.params.moderate_speed,
        }
    }

    /// Whether turning at `omega` for `hold` seconds and then tracking the path again keeps
    /// the margin over the look-ahead horizon (a turn is only shown if the chair can recover
    /// from it).
    fn safe(&self, scene: &Scene, pose: Pose2, v: f32, omega: f32, hold: f32) -> bool {
        let dt = 0.1;
        let steps = (self.params.horizon / dt).ceil() as usize;
        let mut p = pose;
        for k in 0..steps {
            let w = if (k as f32) * dt < hold {
                omega
            } else {
                self.track(p, v).1
            };
            p = Pose2::new(
                p.x + v * dt * p.theta.cos(),
                p.y + v * dt * p.theta.sin(),
                p.theta + w * dt,
            );
            if footprint_clearance(scene, &self.chair, p) < self.params.margin {
                return false;
            }
        }
        true
    }

    /// Pure pursuit on the path: (v, ω) toward the look-ahead point.
    fn track(&self, pose: Pose2, cruise: f32) -> (f32, f32) {
        let target = lookahead_point(&self.path, pose.position(), self.params.lookahead);
        let local = pose.inverse_transform_point(target);
        let heading_err = wrap_angle(local.y.atan2(local.x));
        let v = cruise * (1.0 - 0.6 * heading_err.abs().min(1.0));
        let w = (2.0 * v * local.y / local.length_squared().max(1e-4))
            .clamp(-self.chair.max_angular_speed, self.chair.max_angular_speed);
        (v, w)
    }

    /// Whether the demonstration has reached its exit.
    pub fn finished(&self) -> bool {
        self.done
    }
}

impl UserModel for Teacher {
    fn name(&self) -> &str {
        "teacher"
    }

    fn command(&mut self, obs: &UserObservation) -> UserCommand {
        let Some(d) = obs.scene.truth else {
            return UserCommand::drive(0.0, 0.0);
        };
        if self.path.is_empty() {
            let exit = self.plan.exit.position();
            self.path = vec![
                obs.pose.position(),
                d.center - d.normal * self.params.pre_door,
                d.center - d.normal * 0.7,
                d.center + d.normal * d.signed_distance(exit).min(1.0),
                exit,
                exit + self.plan.exit.forward() * 0.5,
            ];
        }
        let pose = obs.pose;
        if self.done
            || pose.position().distance(self.plan.exit.position()) < 0.15
            || (pose.position().distance(self.plan.exit.position()) < 0.5
                && (pose.position() - self.plan.exit.position()).dot(self.plan.exit.forward())
                    > 0.0)
        {
            self.done = true;
            return UserCommand::drive(0.0, 0.0);
        }
        let (v, w_track) = self.track(pose, self.speed());
        // The widest weave that is safe (with recovery) both ways, shown as a sinusoid.
        let hold = 0.25 / self.params.weave_hz;
        let amp = self
            .params
            .amplitudes
            .iter()
            .copied()
            .filter(|&a| a * v.abs() <= self.params.max_lateral_accel)
            .find(|&a| {
                self.safe(obs.scene, pose, v, w_track + a, hold)
                    && self.safe(obs.scene, pose, v, w_track - a, hold)
            })
            .unwrap_or(0.0);
        let mut omega = w_track
            + amp * (std::f32::consts::TAU * self.params.weave_hz * obs.t + self.plan.phase).sin();
        if !self.safe(obs.scene, pose, v, omega, hold) {
            // Fall back to tracking, then to gentler turns, then to straight ahead.
            omega = [w_track, 0.5 * w_track, 0.0]
                .into_iter()
                .find(|&w| self.safe(obs.scene, pose, v, w, self.params.horizon))
                .unwrap_or(w_track);
        }
        let v = if self.safe(obs.scene, pose, v, omega, 0.0) {
            v
        } else {
            (v * 0.5).min(0.15)
        };
        UserCommand::drive(
            v,
            omega.clamp(-self.chair.max_angular_speed, self.chair.max_angular_speed),
        )
    }
}
