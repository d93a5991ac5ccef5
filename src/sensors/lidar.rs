//! A planar laser scanner (a 2-D lidar), off by default (`perception.lidar.enabled`): the
//! paper's chair has none, BARN's Jackal carries one (a Hokuyo UTM-30LX: 270° field of
//! view, 0.1–30 m), and the Jackal preset fits it, 0.12 m ahead of the centre. Its hits are
//! used two ways, each a switch:
//! - [`LidarParams::points`] (on): the planner refuses a rollout whose bare footprint comes
//!   over a hit of the latest scan ([`crate::planner::dwa::hits_points`]) and the collision
//!   monitor checks every executed command against them ([`crate::assist::monitor`]);
//! - [`LidarParams::grid`] (on; off in the Jackal preset): each beam marks its hit in the
//!   occupancy grid (clearing the cells it passes, as the IR beams do, is
//!   [`LidarParams::clearing`], off), and so reaches the costmap.
//!
//! Why: the depth camera sees nothing nearer than 0.8 m nor outside its 57°, and the side IR
//! beams look straight out from the sides, so a post just ahead of a front corner is seen by
//! no sensor of the chair's suite (BARN world 270: a post 0.14 m ahead of the Jackal's
//! front-right IR beam, 0.29–0.57 m from the camera, hit at creep speed). The scanner's fan
//! covers that corner. Measured on BARN's 100 shared worlds (Jackal, planner only, one run
//! each; success / collision / timeout): without the scanner 0.92 / 0.01 / 0.07 (world 270
//! collides); fused into the grid, 0.61 / 0.00 / 0.39 (32 more worlds stuck with "no
//! feasible trajectory", e.g. world 4 6 cm from a post in a gap the scan shows on both
//! sides: with 5 cm cells and 2 cm of footprint padding no rollout is left); with clearing
//! too, 0.54 / 0.00 / 0.46; as points for the monitor alone, 0.91 / 0.00 / 0.09 (the planner,
//! blind to them, keeps turning into a post the monitor stops it short of); **as points for
//! the planner and the monitor, 0.92 / 0.00 / 0.08** (three runs a world: 0.910 / 0.000 /
//! 0.090, against 0.897 / 0.013 / 0.090 without the scanner). Points are exact where cells
//! are not: the Jackal passes BARN's posts with a few centimetres to spare, which a 5 cm
//! cell closes.
//!
//! The robot's own body does not occlude a beam here (the real scanner stands on the front
//! of the top plate, above the body's sides).

use glam::Vec2;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::geom::Pose2;
use crate::sensors::ir::IrReading;

/// The scanner: where it sits, its fan of beams, its range and noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct LidarParams {
    /// Fit the scanner (false, the default: the paper's sensor suite, camera and IR only).
    pub enabled: bool,
    /// Forward of the chair's centre, m.
    pub x: f32,
    /// Left of the chair's centre, m.
    pub y: f32,
    /// Height of the scan plane above the floor, m: it sees solids spanning this height.
    pub height: f32,
    /// Field of view, rad, centred on the heading (UTM-30LX: 270°).
    pub fov: f32,
    /// Beams over the field of view, its two ends included (271: one per degree of 270°,
    /// every fourth of the UTM-30LX's 1,081 — a 0.15 m BARN post 0.8 m away spans 10°).
    pub beams: u32,
    /// Shortest measurable range, m (UTM-30LX: 0.1 m).
    pub min_range: f32,
    /// Longest range used, m (the UTM-30LX reaches 30 m; 4 m, the depth camera's, covers
    /// the rolling grid around the chair at a fraction of the rays' cost).
    pub max_range: f32,
    /// Scans per second used, Hz (the UTM-30LX scans at 40 Hz; 10 Hz, for cost, is twice
    /// the costmap's rate).
    pub rate_hz: f32,
    /// Range noise standard deviation, m (UTM-30LX: ±30 mm accuracy under 10 m; 0.01 m).
    pub noise: f32,
    /// Whether a beam clears the grid cells it passes (false, the default: it only marks
    /// its hit). A fan of thin rays passes through the edge cells of a round post without
    /// touching it and clears them (on BARN's worlds the fitted Jackal then timed out in 46
    /// of 100 worlds, against 39 without clearing).
    pub clearing: bool,
    /// Whether the scan's hits are fused into the occupancy grid (true, the default), and so
    /// reach the costmap, the planner and the features.
    pub grid: bool,
    /// Whether the latest scan's hits are checked as exact points (true, the default): the
    /// planner refuses a rollout whose footprint comes over one
    /// ([`crate::planner::LocalPlanner::set_scan_points`]) and the collision monitor checks
    /// every executed command against them ([`crate::assist::monitor`]). The Jackal preset
    /// fits the scanner for this alone (see the module documentation).
    pub points: bool,
}

impl Default for LidarParams {
    fn default() -> Self {
        Self {
            enabled: false,
            x: 0.0,
            y: 0.0,
            height: 0.3,
            fov: 270f32.to_radians(),
            beams: 271,
            min_range: 0.1,
            max_range: 4.0,
            rate_hz: 10.0,
            noise: 0.01,
            clearing: false,
            grid: true,
            points: true,
        }
    }
}

impl LidarParams {
    /// Rejects parameters that make no sense, with a reason.
    pub fn validate(&self) -> Result<(), String> {
        let finite = [
            self.x,
            self.y,
            self.height,
            self.fov,
            self.min_range,
            self.max_range,
            self.rate_hz,
            self.noise,
        ];
        if finite.iter().any(|v| !v.is_finite()) {
            return Err("every lidar parameter must be a finite number".into());
        }
        if !(self.fov > 0.0 && self.fov <= std::f32::consts::TAU) {
            return Err(format!(
                "lidar fov must be in (0, 2π] rad, got {}",
                self.fov
            ));
        }
        if !(2..=4096).contains(&self.beams) {
            return Err(format!(
                "lidar beams must be from 2 to 4096, got {}",
                self.beams
            ));
        }
        if !(self.min_range >= 0.0 && self.min_range < self.max_range) {
            return Err(format!(
                "lidar min_range ({}) must be non-negative and below max_range ({})",
                self.min_range, self.max_range
            ));
        }
        if self.rate_hz <= 0.0 || self.noise < 0.0 || self.height < 0.0 {
            return Err(
                "lidar rate_hz must be positive, noise and height non-negative".to_string(),
            );
        }
        Ok(())
    }

    /// The direction of beam `i` from the chair's heading, rad (counter-clockwise; beam 0
    /// at −fov/2, the last at +fov/2).
    pub fn beam_yaw(&self, i: usize) -> f32 {
        let n = self.beams.max(2) as f32;
        -0.5 * self.fov + self.fov * i as f32 / (n - 1.0)
    }

    /// The world-frame points a scan's beams hit (a "too near" reading at the minimum
    /// range; no return, none).
    pub fn hit_points(&self, readings: &[IrReading], pose: Pose2) -> Vec<Vec2> {
        readings
            .iter()
            .enumerate()
            .filter_map(|(i, r)| {
                let range = match *r {
                    IrReading::Range(x) => x,
                    IrReading::TooNear => self.min_range,
                    IrReading::NoReturn | IrReading::Invalid => return None,
                };
                let (origin, dir) = self.ray(i, pose);
                Some(origin + dir * range)
            })
            .collect()
    }

    /// The world-frame ray (origin, unit direction) of beam `i` for a chair pose.
    pub fn ray(&self, i: usize, pose: Pose2) -> (Vec2, Vec2) {
        (
            pose.transform_point(Vec2::new(self.x, self.y)),
            Vec2::from_angle(pose.theta + self.beam_yaw(i)),
        )
    }
}

/// Turns the true distance to the first surface along a beam (None: nothing within
/// `max_range`) into a noisy reading: [`IrReading::TooNear`] under `min_range`,
/// [`IrReading::NoReturn`] beyond `max_range`.
pub fn measure(true_range: Option<f32>, p: &LidarParams, rng: &mut impl Rng) -> IrReading {
    crate::sensors::ir::range_reading(true_range, p.min_range, p.max_range, |_| p.noise, rng)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_fan_spans_the_field_of_view_evenly_about_the_heading() {
        let p = LidarParams {
            x: 0.2,
            ..LidarParams::default()
        };
        p.validate().unwrap();
        assert!((p.beam_yaw(0) + 135f32.to_radians()).abs() < 1e-5);
        assert!(
            (p.beam_yaw(135)).abs() < 1e-5,
            "the middle beam looks ahead"
        );
        assert!((p.beam_yaw(270) - 135f32.to_radians()).abs() < 1e-5);
        // Beam 135 of a chair at (1, 2) facing +y starts 0.2 m ahead and points along +y.
        let (o, d) = p.ray(135, Pose2::new(1.0, 2.0, std::f32::consts::FRAC_PI_2));
        assert!((o - Vec2::new(1.0, 2.2)).length() < 1e-5);
        assert!((d - Vec2::Y).length() < 1e-5);
    }

    #[test]
    fn readings_outside_the_range_are_never_numbers() {
        let p = LidarParams::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        assert_eq!(measure(None, &p, &mut rng), IrReading::NoReturn);
        assert_eq!(measure(Some(0.05), &p, &mut rng), IrReading::TooNear);
        assert_eq!(measure(Some(9.0), &p, &mut rng), IrReading::NoReturn);
        assert_eq!(measure(Some(f32::NAN), &p, &mut rng), IrReading::NoReturn);
        let IrReading::Range(r) = measure(Some(1.0), &p, &mut rng) else {
            panic!("a surface at 1 m is measured");
        };
        assert!((r - 1.0).abs() < 0.06, "{r}");
    }

    #[test]
    fn parameters_that_cannot_scan_are_refused() {
        let ok = LidarParams::default();
        for bad in [
            LidarParams { fov: 0.0, ..ok },
            LidarParams { fov: 7.0, ..ok },
            LidarParams { beams: 1, ..ok },
            LidarParams {
                min_range: 5.0,
                ..ok
            },
            LidarParams { rate_hz: 0.0, ..ok },
            LidarParams {
                noise: f32::NAN,
                ..ok
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }
}
