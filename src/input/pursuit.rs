//! Path following shared by every scripted driver (the scripted and human-like users, the
//! teacher): the look-ahead point on a polyline, pure pursuit toward it, and the default
//! path through a scene's doorway.
//!
//! One pure pursuit with its gains as parameters ([`PursuitGains`]); each driver passes its
//! own, so the numbers each produced before they shared this code stay bit-identical.

use glam::Vec2;

use super::UserObservation;
use crate::geom::{Pose2, wrap_angle};

/// Cruise speed of scripted users, m/s (a moderate indoor speed).
pub const CRUISE_SPEED: f32 = 0.5;
/// Angular speed of a stick held hard left or right, rad/s (the chair's limit).
pub const HARD_TURN_RATE: f32 = 1.2;

/// Pure-pursuit look-ahead of the scripted and human-like users, m.
pub const LOOKAHEAD: f32 = 0.6;
/// A scripted user stops when it is this close to its path's end, m.
pub const STOP_RADIUS: f32 = 0.15;

/// The scripted and human-like users' pursuit: cruise speed, half the speed given up per
/// radian off the heading, a crawl beyond a radian, the stick's hard-over limit.
pub const USER_GAINS: PursuitGains = PursuitGains {
    lookahead: LOOKAHEAD,
    cruise: CRUISE_SPEED,
    slowdown_per_rad: 0.5,
    heading_error_limit: 1.0,
    beyond_limit_speed: Some(0.1),
    min_distance_sq: 1e-6,
    max_turn_rate: HARD_TURN_RATE,
    rounding: TurnRounding::CurvatureFirst,
};

/// Distance before the door plane of the doorway path's approach point, m.
pub const DOORWAY_PATH_APPROACH: f32 = 1.2;
/// Distance past the door plane of the doorway path's end (where the paper's goal is), m.
pub const DOORWAY_PATH_EXIT: f32 = 1.0;
/// Length of the straight path ahead in a scene without a target doorway, m.
pub const STRAIGHT_PATH_LENGTH: f32 = 3.0;

/// In which order the turn rate `2·v·y / d²` is rounded. The scripted users and the teacher
/// grew the same law with different float orders; both are kept so that results stay
/// bit-identical (one order for all would change every trajectory in the last bits).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TurnRounding {
    /// `v · (2y / d²)`: the curvature first (the scripted users).
    CurvatureFirst,
    /// `(2v · y) / d²`: the speed first (the teacher).
    SpeedFirst,
}

/// The gains of one pure-pursuit driver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PursuitGains {
    /// Look-ahead distance along the path, m.
    pub lookahead: f32,
    /// Speed when heading straight at the look-ahead point, m/s.
    pub cruise: f32,
    /// Fraction of the cruise speed given up per radian of heading error.
    pub slowdown_per_rad: f32,
    /// Heading error beyond which the slowdown stops growing, rad.
    pub heading_error_limit: f32,
    /// Speed beyond `heading_error_limit`, m/s; `None`: the slowdown at the limit.
    pub beyond_limit_speed: Option<f32>,
    /// Floor of the squared distance to the look-ahead point in the curvature, m².
    pub min_distance_sq: f32,
    /// Largest turn rate commanded, rad/s (either way).
    pub max_turn_rate: f32,
    /// Rounding order of the turn rate.
    pub rounding: TurnRounding,
}

/// Pure pursuit from `pose` toward the point `gains.lookahead` further along `path`:
/// (v, ω), slower the further the point is off the heading.
pub fn pure_pursuit(path: &[Vec2], pose: Pose2, gains: &PursuitGains) -> (f32, f32) {
    let target = lookahead_point(path, pose.position(), gains.lookahead);
    let local = pose.inverse_transform_point(target);
    let heading_err = wrap_angle(local.y.atan2(local.x));
    let v = match gains.beyond_limit_speed {
        Some(speed) if heading_err.abs() > gains.heading_error_limit => speed,
        Some(_) => gains.cruise * (1.0 - gains.slowdown_per_rad * heading_err.abs()),
        None => {
            gains.cruise
                * (1.0 - gains.slowdown_per_rad * heading_err.abs().min(gains.heading_error_limit))
        }
    };
    let d2 = local.length_squared().max(gains.min_distance_sq);
    let w = match gains.rounding {
        TurnRounding::CurvatureFirst => v * (2.0 * local.y / d2),
        TurnRounding::SpeedFirst => 2.0 * v * local.y / d2,
    };
    (v, w.clamp(-gains.max_turn_rate, gains.max_turn_rate))
}

/// A scripted user on its path: [`USER_GAINS`] pure pursuit, stopped within
/// [`STOP_RADIUS`] of the path's end.
pub fn follow_path(path: &[Vec2], obs: &UserObservation) -> (f32, f32) {
    let p = obs.pose.position();
    let end = *path.last().unwrap_or(&p);
    if p.distance(end) < STOP_RADIUS {
        return (0.0, 0.0);
    }
    pure_pursuit(path, obs.pose, &USER_GAINS)
}

/// Start → [`DOORWAY_PATH_APPROACH`] before the doorway → its centre →
/// [`DOORWAY_PATH_EXIT`] past it; where the scene has no target doorway, straight at the
/// observation's destination if it has one, else [`STRAIGHT_PATH_LENGTH`] straight ahead.
pub fn doorway_path(obs: &UserObservation) -> Vec<Vec2> {
    match obs.scene.truth {
        Some(d) => vec![
            obs.pose.position(),
            d.center - d.normal * DOORWAY_PATH_APPROACH,
            d.center,
            d.center + d.normal * DOORWAY_PATH_EXIT,
        ],
        None => match obs.destination {
            Some(g) => vec![obs.pose.position(), g],
            None => vec![
                obs.pose.position(),
                obs.pose.position() + obs.pose.forward() * STRAIGHT_PATH_LENGTH,
            ],
        },
    }
}

/// The point `lookahead` metres further along the polyline than the point on it closest to
/// `p` (the path's end if it is nearer).
pub fn lookahead_point(path: &[Vec2], p: Vec2, lookahead: f32) -> Vec2 {
    let Some(&end) = path.last() else { return p };
    let mut best = (f32::INFINITY, 0usize, 0.0f32);
    for i in 0..path.len().saturating_sub(1) {
        let (a, b) = (path[i], path[i + 1]);
        let e = b - a;
        let t = if e.length_squared() > 0.0 {
            ((p - a).dot(e) / e.length_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let d = p.distance(a + e * t);
        if d < best.0 {
            best = (d, i, t);
        }
    }
    let (mut i, mut t, mut left) = (best.1, best.2, lookahead);
    while i + 1 < path.len() {
        let (a, b) = (path[i], path[i + 1]);
        let seg = a.distance(b).max(1e-6);
        let rest = seg * (1.0 - t);
        if rest >= left {
            return a + (b - a) * (t + left / seg);
        }
        left -= rest;
        i += 1;
        t = 0.0;
    }
    end
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The scripted users' pursuit before it was shared (the reference for bit-identity).
    fn scripted_before(path: &[Vec2], pose: Pose2) -> (f32, f32) {
        let target = lookahead_point(path, pose.position(), 0.6);
        let local = pose.inverse_transform_point(target);
        let heading_err = wrap_angle(local.y.atan2(local.x));
        let curvature = 2.0 * local.y / local.length_squared().max(1e-6);
        let v = if heading_err.abs() > 1.0 {
            0.1
        } else {
            0.5 * (1.0 - 0.5 * heading_err.abs())
        };
        (v, (v * curvature).clamp(-1.2, 1.2))
    }

    /// The teacher's pursuit before it was shared.
    fn teacher_before(path: &[Vec2], pose: Pose2, cruise: f32) -> (f32, f32) {
        let target = lookahead_point(path, pose.position(), 0.5);
        let local = pose.inverse_transform_point(target);
        let heading_err = wrap_angle(local.y.atan2(local.x));
        let v = cruise * (1.0 - 0.6 * heading_err.abs().min(1.0));
        let w = (2.0 * v * local.y / local.length_squared().max(1e-4)).clamp(-1.2, 1.2);
        (v, w)
    }

    #[test]
    fn both_drivers_get_bit_identical_commands_from_the_shared_pursuit() {
        let path = [
            Vec2::new(0.0, 0.0),
            Vec2::new(2.0, 0.5),
            Vec2::new(3.0, 2.0),
            Vec2::new(3.2, 4.0),
        ];
        let teacher = |cruise| PursuitGains {
            lookahead: 0.5,
            cruise,
            slowdown_per_rad: 0.6,
            heading_error_limit: 1.0,
            beyond_limit_speed: None,
            min_distance_sq: 1e-4,
            max_turn_rate: 1.2,
            rounding: TurnRounding::SpeedFirst,
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..2000 {
            let pose = Pose2::new(
                rng.random_range(-1.0..4.0),
                rng.random_range(-1.0..5.0),
                rng.random_range(-3.2..3.2),
            );
            let (a, b) = (
                pure_pursuit(&path, pose, &USER_GAINS),
                scripted_before(&path, pose),
            );
            assert_eq!(
                (a.0.to_bits(), a.1.to_bits()),
                (b.0.to_bits(), b.1.to_bits())
            );
            for cruise in [0.3, 0.6] {
                let (a, b) = (
                    pure_pursuit(&path, pose, &teacher(cruise)),
                    teacher_before(&path, pose, cruise),
                );
                assert_eq!(
                    (a.0.to_bits(), a.1.to_bits()),
                    (b.0.to_bits(), b.1.to_bits())
                );
            }
        }
    }

    #[test]
    fn lookahead_point_walks_along_the_path_and_stops_at_its_end() {
        let path = [
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
        ];
        let p = lookahead_point(&path, Vec2::new(0.5, -0.2), 0.8);
        assert!((p - Vec2::new(1.0, 0.3)).length() < 1e-5, "{p}");
        assert_eq!(lookahead_point(&path, Vec2::new(1.0, 0.9), 5.0), path[2]);
        assert_eq!(lookahead_point(&[], Vec2::ONE, 1.0), Vec2::ONE);
    }
}
