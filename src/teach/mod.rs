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
//! It never collides (tested). [`campaign`] records a directory of demonstrations with it.

use glam::Vec2;

pub mod campaign;

use crate::chair::ChairParams;
use crate::error::ConfigError;
use crate::geom::{Pose2, sampled_clearance};
use crate::input::pursuit::{PursuitGains, TurnRounding, pure_pursuit};
use crate::input::{UserCommand, UserModel, UserObservation};
use crate::scene::Scene;

pub use campaign::{DemoSummary, TeachCampaign, TeachError, TeachReport};

/// Heading error at which the teacher's slowdown saturates, rad.
const HEADING_ERROR_LIMIT: f32 = 1.0;
/// Floor of the squared distance to the look-ahead point in the teacher's curvature, m².
const MIN_LOOKAHEAD_DISTANCE_SQ: f32 = 1e-4;

/// The teacher's speed classes (Sec. IV-C: "moderate and slow translational speeds").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TeachSpeed {
    /// [`TeacherParams::slow_speed`].
    Slow,
    /// [`TeacherParams::moderate_speed`].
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
    /// Fraction of the cruise speed given up per radian of heading error (saturating at a
    /// radian).
    pub slowdown_per_rad: f32,
    /// Time step of the safety look-ahead's rollout, s.
    pub rollout_step: f32,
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
            slowdown_per_rad: 0.6,
            rollout_step: 0.1,
            pre_door: 1.3,
            max_lateral_accel: 0.35,
        }
    }
}

impl TeacherParams {
    /// Problems with the parameters, if any: speeds, rates, times and distances positive
    /// and finite, the margin and the amplitudes finite and not negative, the slowdown a
    /// fraction.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive = [
            ("slow_speed", self.slow_speed),
            ("moderate_speed", self.moderate_speed),
            ("weave_hz", self.weave_hz),
            ("horizon", self.horizon),
            ("lookahead", self.lookahead),
            ("pre_door", self.pre_door),
            ("max_lateral_accel", self.max_lateral_accel),
            ("rollout_step", self.rollout_step),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::new(
                    format!("TeacherParams::{name}"),
                    format!("must be a positive finite number, got {v}"),
                ));
            }
        }
        let not_negative = std::iter::once(("margin", self.margin))
            .chain(self.amplitudes.iter().map(|&a| ("amplitudes", a)));
        for (name, v) in not_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ConfigError::new(
                    format!("TeacherParams::{name}"),
                    format!("must be a finite number ≥ 0, got {v}"),
                ));
            }
        }
        if !(0.0..=1.0).contains(&self.slowdown_per_rad) {
            return Err(ConfigError::new(
                "TeacherParams::slowdown_per_rad",
                format!("must be in [0, 1], got {}", self.slowdown_per_rad),
            ));
        }
        Ok(())
    }
}

/// One demonstration to drive: where to exit, how fast.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeachPlan {
    /// Exit pose past the door.
    pub exit: Pose2,
    /// How fast the teacher drives.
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
/// (sampled along the boundary, [`sampled_clearance`]; for the teacher's margin checks and
/// start poses).
pub fn footprint_clearance(scene: &Scene, chair: &ChairParams, pose: Pose2) -> f32 {
    sampled_clearance(&chair.footprint_corners(), pose, |p| {
        scene.nearest_solid_distance(p, 0.0, chair.height)
    })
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
    /// The teacher for one demonstration with this chair.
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
        let dt = self.params.rollout_step;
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
        let gains = PursuitGains {
            lookahead: self.params.lookahead,
            cruise,
            slowdown_per_rad: self.params.slowdown_per_rad,
            heading_error_limit: HEADING_ERROR_LIMIT,
            beyond_limit_speed: None,
            min_distance_sq: MIN_LOOKAHEAD_DISTANCE_SQ,
            max_turn_rate: self.chair.max_angular_speed,
            rounding: TurnRounding::SpeedFirst,
        };
        pure_pursuit(&self.path, pose, &gains)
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
