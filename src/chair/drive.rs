//! Acceleration-limited differential drive: from a target (v, ω) to what the motors do.

use super::ChairParams;

/// A (v, ω) pair: translational speed along the chair's x axis (m/s) and angular speed
/// (rad/s, counter-clockwise positive).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Twist {
    /// Translational speed, m/s.
    pub v: f32,
    /// Angular speed, rad/s.
    pub omega: f32,
}

impl Twist {
    /// Standing still.
    pub const ZERO: Twist = Twist { v: 0.0, omega: 0.0 };

    /// The twist (v, ω).
    pub const fn new(v: f32, omega: f32) -> Self {
        Self { v, omega }
    }

    /// Whether both speeds are finite.
    pub fn is_finite(&self) -> bool {
        self.v.is_finite() && self.omega.is_finite()
    }
}

/// Clamps a target twist to the chair's speed limits. Non-finite targets become a stop.
pub fn clamp_to_limits(target: Twist, p: &ChairParams) -> Twist {
    if !target.is_finite() {
        return Twist::ZERO;
    }
    Twist::new(
        target.v.clamp(-p.max_reverse_speed, p.max_forward_speed),
        target
            .omega
            .clamp(-p.max_angular_speed, p.max_angular_speed),
    )
}

/// One actuation step: moves `current` toward the (clamped) `target` within the chair's
/// acceleration limits over `dt` seconds. Braking (speed magnitude decreasing) uses the
/// stronger deceleration limit.
pub fn step_toward(current: Twist, target: Twist, p: &ChairParams, dt: f32) -> Twist {
    let target = clamp_to_limits(target, p);
    let dv = target.v - current.v;
    let braking = target.v.abs() < current.v.abs() && target.v.signum() * current.v.signum() >= 0.0
        || target.v == 0.0;
    let a = if braking {
        p.max_linear_decel
    } else {
        p.max_linear_accel
    };
    let v = current.v + dv.clamp(-a * dt, a * dt);
    let dw = target.omega - current.omega;
    let omega = current.omega + dw.clamp(-p.max_angular_accel * dt, p.max_angular_accel * dt);
    Twist::new(v, omega)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_within_limits_and_brakes_harder() {
        let p = ChairParams::default();
        let dt = 0.01;
        let t = step_toward(Twist::ZERO, Twist::new(5.0, 5.0), &p, dt);
        assert!((t.v - p.max_linear_accel * dt).abs() < 1e-6);
        assert!((t.omega - p.max_angular_accel * dt).abs() < 1e-6);
        let b = step_toward(Twist::new(0.5, 0.0), Twist::ZERO, &p, dt);
        assert!((b.v - (0.5 - p.max_linear_decel * dt)).abs() < 1e-6);
        assert_eq!(
            step_toward(Twist::new(0.5, 0.2), Twist::new(f32::NAN, 0.0), &p, 1.0),
            Twist::ZERO
        );
    }
}
