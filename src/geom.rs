//! Plane geometry shared by every concern: poses, frames, angles, and the sampled
//! clearance of a footprint in a distance field.
//!
//! Conventions (used everywhere in blendchair):
//! - World frame: x east, y north, z up, metres. Angles in radians, counter-clockwise
//!   positive (ROS REP 103).
//! - Chair frame: origin at the centre of the footprint on the floor, x forward, y left.
//! - Positive ω turns the chair left (counter-clockwise), negative ω turns it right.

use glam::Vec2;
use serde::{Deserialize, Serialize};

/// A planar pose: position and heading.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// East, m.
    pub x: f32,
    /// North, m.
    pub y: f32,
    /// Heading in radians, counter-clockwise from the world x axis.
    pub theta: f32,
}

impl Pose2 {
    /// The pose at (x, y) with heading `theta` (radians).
    pub const fn new(x: f32, y: f32, theta: f32) -> Self {
        Self { x, y, theta }
    }

    /// The position (x, y).
    pub fn position(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }

    /// Unit vector along the heading.
    pub fn forward(&self) -> Vec2 {
        Vec2::from_angle(self.theta)
    }

    /// Unit vector to the left of the heading.
    pub fn left(&self) -> Vec2 {
        self.forward().perp()
    }

    /// A point given in this pose's frame, expressed in the parent (world) frame.
    pub fn transform_point(&self, p: Vec2) -> Vec2 {
        self.position() + Vec2::from_angle(self.theta).rotate(p)
    }

    /// A world point expressed in this pose's frame.
    pub fn inverse_transform_point(&self, p: Vec2) -> Vec2 {
        Vec2::from_angle(-self.theta).rotate(p - self.position())
    }

    /// A direction given in this pose's frame, expressed in the world frame.
    pub fn transform_vector(&self, v: Vec2) -> Vec2 {
        Vec2::from_angle(self.theta).rotate(v)
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f32) -> f32 {
    let two_pi = std::f32::consts::TAU;
    let mut r = (a + std::f32::consts::PI).rem_euclid(two_pi) - std::f32::consts::PI;
    if r <= -std::f32::consts::PI {
        r += two_pi;
    }
    r
}

/// Spacing of the samples along a footprint's boundary in [`sampled_clearance`], m.
pub const CLEARANCE_SAMPLE_SPACING: f32 = 0.05;

/// Smallest value of the distance field `distance` over the boundary of the polygon
/// `corners` (given in the pose's frame) placed at `pose`, sampled every
/// [`CLEARANCE_SAMPLE_SPACING`] along each edge from its first corner.
///
/// The sampled clearance for queries without a physics world (the teacher's look-ahead,
/// start poses); the simulation measures its clearance exactly with parry.
pub fn sampled_clearance(corners: &[Vec2], pose: Pose2, distance: impl Fn(Vec2) -> f32) -> f32 {
    let mut best = f32::INFINITY;
    for i in 0..corners.len() {
        let (a, b) = (corners[i], corners[(i + 1) % corners.len()]);
        let n = ((a.distance(b) / CLEARANCE_SAMPLE_SPACING).ceil() as usize).max(1);
        for k in 0..n {
            let p = pose.transform_point(a + (b - a) * (k as f32 / n as f32));
            best = best.min(distance(p));
        }
    }
    best
}

/// A circle around `points`: the centre of their bounding box and the distance from it to
/// the farthest of them (not the smallest circle; a bound for distance queries). The empty
/// slice gives a NaN centre and radius 0.
pub fn bounding_circle(points: &[Vec2]) -> (Vec2, f32) {
    let (lo, hi) = points.iter().fold(
        (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
        |(lo, hi), q| (lo.min(*q), hi.max(*q)),
    );
    let c = 0.5 * (lo + hi);
    (
        c,
        points.iter().map(|q| q.distance(c)).fold(0.0f32, f32::max),
    )
}

/// Parses `x,y,theta` (theta in degrees, as a person types it) into a pose.
pub fn parse_pose_deg(s: &str) -> Result<Pose2, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("expected x,y,theta_deg (three numbers), got `{s}`"));
    }
    let mut v = [0.0f32; 3];
    for (i, p) in parts.iter().enumerate() {
        v[i] = p
            .parse::<f32>()
            .map_err(|_| format!("`{p}` is not a number in `{s}`"))?;
        if !v[i].is_finite() {
            return Err(format!("`{p}` is not finite in `{s}`"));
        }
    }
    Ok(Pose2::new(v[0], v[1], v[2].to_radians()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_is_in_range() {
        for a in [-10.0f32, -3.2, -1.0, 0.0, 1.0, 3.2, 10.0] {
            let w = wrap_angle(a);
            assert!(w > -std::f32::consts::PI - 1e-6 && w <= std::f32::consts::PI + 1e-6);
            assert!(
                ((w - a) / std::f32::consts::TAU).fract().abs() < 1e-4
                    || ((w - a) / std::f32::consts::TAU).fract().abs() > 1.0 - 1e-4
            );
        }
    }

    #[test]
    fn transforms_round_trip() {
        let p = Pose2::new(1.0, 2.0, 0.7);
        let q = Vec2::new(0.3, -0.4);
        let back = p.inverse_transform_point(p.transform_point(q));
        assert!((back - q).length() < 1e-5);
        assert!((p.left() - Vec2::new(-0.7f32.sin(), 0.7f32.cos())).length() < 1e-6);
    }
}
