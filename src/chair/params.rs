//! The wheelchair's dimensions and drive limits.

use glam::Vec2;
use serde::{Deserialize, Serialize};

/// A mid-wheel-drive indoor power chair (in the size class of a Permobil M3 or Quantum
/// Q6 Edge). The chair frame's origin is the centre of the footprint, which is also the
/// centre of rotation of a mid-wheel drive.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ChairParams {
    /// Footprint length along x (front to back), metres. Issue: ~1.05 m.
    pub length: f32,
    /// Footprint width along y, metres. Issue: ~0.65 m.
    pub width: f32,
    /// Height of the chair with its user, metres: geometry above this is not hit
    /// (door lintels at 2.03 m are above it).
    pub height: f32,
    /// Top forward speed, m/s (indoor powered chairs: ~1 m/s).
    pub max_forward_speed: f32,
    /// Top reverse speed (positive number), m/s.
    pub max_reverse_speed: f32,
    /// Top angular speed, rad/s.
    pub max_angular_speed: f32,
    /// Linear acceleration limit, m/s².
    pub max_linear_accel: f32,
    /// Linear deceleration limit (braking), m/s². Power chairs brake harder than they
    /// accelerate.
    pub max_linear_decel: f32,
    /// Angular acceleration limit, rad/s².
    pub max_angular_accel: f32,
}

impl Default for ChairParams {
    fn default() -> Self {
        Self {
            length: 1.05,
            width: 0.65,
            height: 1.35,
            max_forward_speed: 1.0,
            max_reverse_speed: 0.4,
            max_angular_speed: 1.2,
            max_linear_accel: 1.0,
            max_linear_decel: 2.0,
            max_angular_accel: 3.0,
        }
    }
}

impl ChairParams {
    /// Half extents of the footprint rectangle (x forward, y left).
    pub fn half_extents(&self) -> Vec2 {
        Vec2::new(self.length * 0.5, self.width * 0.5)
    }

    /// Radius of the largest circle inside the footprint (costmap "inscribed radius").
    pub fn inscribed_radius(&self) -> f32 {
        self.length.min(self.width) * 0.5
    }

    /// Radius of the smallest circle around the footprint (costmap "circumscribed radius").
    pub fn circumscribed_radius(&self) -> f32 {
        self.half_extents().length()
    }

    /// The footprint corners in the chair frame, counter-clockwise from rear-right.
    pub fn footprint_corners(&self) -> [Vec2; 4] {
        let h = self.half_extents();
        [
            Vec2::new(-h.x, -h.y),
            Vec2::new(h.x, -h.y),
            Vec2::new(h.x, h.y),
            Vec2::new(-h.x, h.y),
        ]
    }

    /// Problems with the parameters, if any (all sizes and limits must be positive and finite).
    pub fn validate(&self) -> Result<(), String> {
        let fields = [
            ("length", self.length),
            ("width", self.width),
            ("height", self.height),
            ("max_forward_speed", self.max_forward_speed),
            ("max_reverse_speed", self.max_reverse_speed),
            ("max_angular_speed", self.max_angular_speed),
            ("max_linear_accel", self.max_linear_accel),
            ("max_linear_decel", self.max_linear_decel),
            ("max_angular_accel", self.max_angular_accel),
        ];
        for (name, v) in fields {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "chair `{name}` must be a positive finite number, got {v}"
                ));
            }
        }
        Ok(())
    }
}
