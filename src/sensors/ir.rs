//! The six side IR range sensors (paper Fig. 3b): three on each side, facing outward.
//!
//! Modelled on Sharp GP2Y0A02-class sensors: 0.1–1.5 m, sampled at 50 Hz, Gaussian range
//! noise growing with distance, and occasional dropouts. A reading outside the range is
//! reported as [`IrReading::NoReturn`] or [`IrReading::TooNear`], never as a number.

use glam::Vec2;
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::geom::Pose2;

/// Where one sensor sits on the chair: position in the chair frame and the direction it
/// faces (radians, chair frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct IrMount {
    /// Forward of the chair's centre, m.
    pub x: f32,
    /// Left of the chair's centre, m.
    pub y: f32,
    /// The beam's direction from the chair's heading, rad (counter-clockwise).
    pub yaw: f32,
}

/// Sensor parameters, shared by all six sensors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct IrParams {
    /// Shortest measurable range, metres (issue: 0.1 m).
    pub min_range: f32,
    /// Longest measurable range, metres (issue: 1.5 m).
    pub max_range: f32,
    /// Sample rate, Hz (issue: 50 Hz).
    pub rate_hz: f32,
    /// Mount height above the floor, metres: the sensors see solids spanning this height.
    pub height: f32,
    /// Noise standard deviation at zero range, metres.
    pub noise_base: f32,
    /// Noise standard deviation growth per metre of range.
    pub noise_per_m: f32,
    /// Probability that one sample is lost (reported as `Invalid`).
    pub dropout_probability: f32,
    /// The mounts: three on the left side facing left, three on the right facing right.
    pub mounts: Vec<IrMount>,
}

impl Default for IrParams {
    fn default() -> Self {
        let half = std::f32::consts::FRAC_PI_2;
        let w = 0.325; // half the chair's width: sensors sit on its sides.
        let xs = [0.4, 0.0, -0.4];
        let mut mounts = Vec::new();
        for x in xs {
            mounts.push(IrMount { x, y: w, yaw: half });
        }
        for x in xs {
            mounts.push(IrMount {
                x,
                y: -w,
                yaw: -half,
            });
        }
        Self {
            min_range: 0.1,
            max_range: 1.5,
            rate_hz: 50.0,
            height: 0.3,
            noise_base: 0.005,
            noise_per_m: 0.015,
            dropout_probability: 0.002,
            mounts,
        }
    }
}

impl IrParams {
    /// Rejects parameters that make no sense, with a reason.
    pub fn validate(&self) -> Result<(), String> {
        let ok = |v: f32| v.is_finite() && v >= 0.0;
        if !(ok(self.min_range) && ok(self.max_range) && self.min_range < self.max_range) {
            return Err(format!(
                "IR min_range ({}) must be below max_range ({}), both finite and non-negative",
                self.min_range, self.max_range
            ));
        }
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(format!("IR rate_hz must be positive, got {}", self.rate_hz));
        }
        if !(ok(self.noise_base) && ok(self.noise_per_m) && ok(self.height)) {
            return Err("IR noise and height must be finite and non-negative".into());
        }
        if !(0.0..=1.0).contains(&self.dropout_probability) {
            return Err(format!(
                "IR dropout_probability must be in [0, 1], got {}",
                self.dropout_probability
            ));
        }
        Ok(())
    }

    /// The world-frame ray (origin, unit direction) of sensor `i` for a chair pose.
    pub fn ray(&self, i: usize, pose: Pose2) -> (Vec2, Vec2) {
        let m = self.mounts[i];
        (
            pose.transform_point(Vec2::new(m.x, m.y)),
            Vec2::from_angle(pose.theta + m.yaw),
        )
    }
}

/// One IR sample.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum IrReading {
    /// A range in metres, within [min_range, max_range].
    Range(f32),
    /// Nothing within max range.
    #[default]
    NoReturn,
    /// Something closer than min range (the sensor cannot tell how close).
    TooNear,
    /// The sample was lost (dropout, fault).
    Invalid,
}

impl IrReading {
    /// The range, if this is a valid measurement.
    pub fn range(&self) -> Option<f32> {
        match self {
            IrReading::Range(r) => Some(*r),
            _ => None,
        }
    }
}

/// Turns the true distance to the first surface along a sensor's ray (None: nothing within
/// `max_range`) into a noisy reading.
pub fn measure(true_range: Option<f32>, p: &IrParams, rng: &mut impl Rng) -> IrReading {
    if rng.random::<f32>() < p.dropout_probability {
        return IrReading::Invalid;
    }
    range_reading(
        true_range,
        p.min_range,
        p.max_range,
        |r| noise_sigma(r, p),
        rng,
    )
}

/// A range beam's reading of the true distance to the first surface (None: nothing within
/// range), with Gaussian noise of standard deviation `sigma(r)`: [`IrReading::TooNear`]
/// under `min_range`, [`IrReading::NoReturn`] when the noisy range is beyond `max_range`
/// (the IR sensors' and the laser scanner's model).
pub fn range_reading(
    true_range: Option<f32>,
    min_range: f32,
    max_range: f32,
    sigma: impl Fn(f32) -> f32,
    rng: &mut impl Rng,
) -> IrReading {
    let Some(r) = true_range.filter(|r| r.is_finite()) else {
        return IrReading::NoReturn;
    };
    if r < min_range {
        return IrReading::TooNear;
    }
    let noisy = r + Normal::new(0.0, sigma(r))
        .map(|n| n.sample(rng))
        .unwrap_or(0.0);
    if noisy > max_range {
        IrReading::NoReturn
    } else {
        IrReading::Range(noisy.max(min_range))
    }
}

/// The noise standard deviation at a range (for tests and consumers that weigh readings).
pub fn noise_sigma(r: f32, p: &IrParams) -> f32 {
    p.noise_base + p.noise_per_m * r
}
