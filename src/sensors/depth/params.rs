//! The depth camera's parameters ([`DepthCameraParams`], Kinect v1 defaults) and their
//! validation.

use serde::{Deserialize, Serialize};

use super::noise::{AxialNoise, DisparityQuantisation};
use crate::error::InputError;

/// Parameters of the front depth camera. Defaults: a Kinect v1 on a mast.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DepthCameraParams {
    /// Image width, pixels (Kinect v1 depth stream: 640).
    pub width: u32,
    /// Image height, pixels (Kinect v1 depth stream: 480).
    pub height: u32,
    /// Frame rate, Hz (Kinect v1: 30 Hz). The simulation schedules captures at this rate.
    pub rate_hz: f32,
    /// Horizontal field of view, degrees (Kinect v1: 57°).
    pub hfov_deg: f32,
    /// Vertical field of view, degrees (Kinect v1: 43°).
    pub vfov_deg: f32,
    /// Nearest usable optical depth, metres (Kinect v1: 0.8 m); nearer returns are invalid.
    pub min_range_m: f32,
    /// Farthest usable optical depth, metres (Kinect v1: 4.0 m); farther returns are invalid.
    pub max_range_m: f32,
    /// Optical centre ahead of the chair frame's origin (the footprint centre), metres.
    pub mount_x_m: f32,
    /// Optical centre to the left of the chair frame's origin, metres.
    pub mount_y_m: f32,
    /// Optical centre above the floor, metres (on a mast above the user's head height).
    pub mount_z_m: f32,
    /// Elevation of the optical axis above the horizontal, degrees; negative looks down
    /// (−10° sees the floor and the lower part of a door 1–4 m ahead).
    pub pitch_deg: f32,
    /// Axial depth noise.
    pub noise: AxialNoise,
    /// Disparity quantisation of depth.
    pub quantisation: DisparityQuantisation,
}

impl Default for DepthCameraParams {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            rate_hz: 30.0,
            hfov_deg: 57.0,
            vfov_deg: 43.0,
            min_range_m: 0.8,
            max_range_m: 4.0,
            mount_x_m: 0.35,
            mount_y_m: 0.0,
            mount_z_m: 1.1,
            pitch_deg: -10.0,
            noise: AxialNoise::default(),
            quantisation: DisparityQuantisation::default(),
        }
    }
}

/// Largest accepted image side, pixels (a guard against a mistyped resolution).
pub const MAX_IMAGE_SIDE: u32 = 8192;

impl DepthCameraParams {
    /// Checks that the parameters describe a camera that can exist. The error names the
    /// field (as `depth camera `field``) and what was expected.
    pub fn validate(&self) -> Result<(), InputError> {
        let err = |field: &str, msg: String| {
            Err(InputError::value(format!("depth camera `{field}`"), msg))
        };
        for (field, v) in [("width", self.width), ("height", self.height)] {
            if v == 0 {
                return err(
                    field,
                    "the resolution must be at least 1 pixel, got 0".into(),
                );
            }
            if v > MAX_IMAGE_SIDE {
                return err(
                    field,
                    format!("the resolution must be at most {MAX_IMAGE_SIDE} pixels, got {v}"),
                );
            }
        }
        let finite = [
            ("rate_hz", self.rate_hz),
            ("hfov_deg", self.hfov_deg),
            ("vfov_deg", self.vfov_deg),
            ("min_range_m", self.min_range_m),
            ("max_range_m", self.max_range_m),
            ("mount_x_m", self.mount_x_m),
            ("mount_y_m", self.mount_y_m),
            ("mount_z_m", self.mount_z_m),
            ("pitch_deg", self.pitch_deg),
            ("noise.sigma_base_m", self.noise.sigma_base_m),
            (
                "noise.sigma_quadratic_per_m",
                self.noise.sigma_quadratic_per_m,
            ),
            ("noise.sigma_offset_m", self.noise.sigma_offset_m),
            ("quantisation.focal_px", self.quantisation.focal_px),
            ("quantisation.baseline_m", self.quantisation.baseline_m),
            ("quantisation.step_px", self.quantisation.step_px),
        ];
        for (field, v) in finite {
            if !v.is_finite() {
                return err(field, format!("must be a finite number, got {v}"));
            }
        }
        if self.rate_hz <= 0.0 {
            return err(
                "rate_hz",
                format!("the frame rate must be positive, got {} Hz", self.rate_hz),
            );
        }
        for (field, v) in [("hfov_deg", self.hfov_deg), ("vfov_deg", self.vfov_deg)] {
            if v <= 0.0 || v >= 180.0 {
                return err(
                    field,
                    format!(
                        "a pinhole camera's field of view must lie strictly between 0° and 180°, got {v}°"
                    ),
                );
            }
        }
        if self.vfov_deg * 0.5 + self.pitch_deg.abs() >= 89.0 {
            return err(
                "pitch_deg",
                format!(
                    "pitch {}° with a {}° vertical field of view would look straight up or down; |pitch| + vfov/2 must stay below 89°",
                    self.pitch_deg, self.vfov_deg
                ),
            );
        }
        if self.min_range_m < 0.0 {
            return err(
                "min_range_m",
                format!("must not be negative, got {} m", self.min_range_m),
            );
        }
        if self.min_range_m >= self.max_range_m {
            return err(
                "min_range_m",
                format!(
                    "the minimum range ({} m) must be less than the maximum range ({} m)",
                    self.min_range_m, self.max_range_m
                ),
            );
        }
        if self.mount_z_m <= 0.0 {
            return err(
                "mount_z_m",
                format!(
                    "the camera must be above the floor, got {} m",
                    self.mount_z_m
                ),
            );
        }
        for (field, v) in [
            ("noise.sigma_base_m", self.noise.sigma_base_m),
            (
                "noise.sigma_quadratic_per_m",
                self.noise.sigma_quadratic_per_m,
            ),
        ] {
            if v < 0.0 {
                return err(field, format!("must not be negative, got {v}"));
            }
        }
        for (field, v) in [
            ("quantisation.focal_px", self.quantisation.focal_px),
            ("quantisation.baseline_m", self.quantisation.baseline_m),
            ("quantisation.step_px", self.quantisation.step_px),
        ] {
            if v <= 0.0 {
                return err(field, format!("must be positive, got {v}"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_params_are_a_valid_kinect() {
        let p = DepthCameraParams::default();
        p.validate().unwrap();
        // 640 px over 57°: fx = 320 / tan(28.5°) ≈ 589 px.
        assert!((p.fx() - 320.0 / 28.5f32.to_radians().tan()).abs() < 1e-3);
        // Nguyen et al.: σ(1 m) = 1.2 mm + 1.9 mm·0.36 = 1.884 mm.
        assert!((p.noise.sigma(1.0) - 0.001884).abs() < 1e-6);
        // Kinect quantisation at 4 m is a few centimetres.
        let q = p.quantisation.step_at(4.0);
        assert!(q > 0.04 && q < 0.05, "{q}");
    }
}
