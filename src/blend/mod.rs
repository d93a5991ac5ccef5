//! Blending the user's and the planner's commands (paper Sec. III-B, Fig. 2, Eqs. 1–3).
//!
//! Five blenders sit behind one interface, [`blend`], chosen by [`BlendMode`]:
//!
//! - [`BlendMode::Variance`] — the paper: β = exp(−Δω / σᵗ) with Δω = |ω_H − ω_P| (Eq. 2),
//!   σᵗ = k·σ (k = 3, Sec. IV-C) where σ is σ_r or σ_l as the *planner* turns right or left
//!   (Eq. 3); ω = (1 − β)·ω_P + β·ω_H (Eq. 1); v = (v_P + v_H) / 2 (Fig. 2, line 9).
//! - [`BlendMode::Distance`] — the paper's baseline (Sec. V-B, footnote 3): σᵗ replaced by the
//!   distance to the nearest obstacle times the normalised translational speed |v| / v_max,
//!   times a gain (for the units: metres are not rad/s).
//! - [`BlendMode::Constant`] — the ablation that asks whether *learning* matters: Eqs. 1–3
//!   with σ_l = σ_r = one constant, the demonstrations' overall angular-speed spread
//!   ([`BlendParams::constant_sigma`]), times the same multiplier as the variance blender.
//! - [`BlendMode::User`] and [`BlendMode::Planner`]: one side only.
//!
//! Edge cases, decided explicitly:
//! - Δω = 0 → β = 1 (the user already agrees with the planner; the limit of Eq. 2).
//! - σᵗ = 0 with Δω > 0 → β = 0 (no allowed flexibility: the planner decides; the limit of
//!   Eq. 2 as σ → 0). A non-finite or negative σ is treated as 0 (safe side).
//! - ω_P = 0 and ω_H = 0: Eq. 3 picks neither side; Δω = 0 so β = 1 and the choice is moot.
//! - Eq. 3 with ω_P = 0 picks the side the *user* turns to.
//!
//! ```
//! use blendchair::blend::{blend, BlendInputs, BlendMode, BlendParams};
//! use blendchair::chair::Twist;
//! let out = blend(BlendMode::Variance, &BlendInputs {
//!     user: Twist::new(0.4, 1.0), planner: Twist::new(0.6, 0.2),
//!     sigma_l: 0.1, sigma_r: 0.05, nearest_obstacle: 1.0, speed: 0.5, max_speed: 1.0,
//! }, &BlendParams::default());
//! // Planner turns left → σ_l; β = exp(−0.8 / 0.3).
//! assert!((out.beta - (-0.8f32 / 0.3).exp()).abs() < 1e-6);
//! assert!((out.command.v - 0.5).abs() < 1e-6);
//! ```

use serde::{Deserialize, Serialize};

use crate::chair::Twist;

/// Which blender.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BlendMode {
    /// The paper's learned-variance blending.
    Variance,
    /// The distance-based baseline.
    Distance,
    /// The constant-σ ablation: the paper's blender with σ that does not depend on the
    /// situation.
    Constant,
    /// The user alone (no assistance).
    User,
    /// The planner alone.
    Planner,
}

impl BlendMode {
    pub const ALL: [BlendMode; 5] = [
        BlendMode::Variance,
        BlendMode::Distance,
        BlendMode::Constant,
        BlendMode::User,
        BlendMode::Planner,
    ];

    pub fn name(self) -> &'static str {
        match self {
            BlendMode::Variance => "variance",
            BlendMode::Distance => "distance",
            BlendMode::Constant => "constant",
            BlendMode::User => "user",
            BlendMode::Planner => "planner",
        }
    }

    /// Parses a CLI name; the error lists the valid ones.
    pub fn parse(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown blender `{s}`; valid blenders are: variance, distance, constant, user, planner"
                )
            })
    }
}

/// Blending parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct BlendParams {
    /// σᵗ = `sigma_multiplier` · σ (paper Sec. IV-C: 3σ, chosen among {σ, 2σ, 3σ}).
    pub sigma_multiplier: f32,
    /// Distance blender: σᵗ = `distance_gain` · d_min · |v| / v_max, in (rad/s) per metre.
    /// The default is the largest gain that never collided under the hard-left/right stress
    /// tests on the four paper scenes (see the evaluation report's gain sweep).
    pub distance_gain: f32,
    /// Constant-σ blender: the σ used for both sides, rad/s (before `sigma_multiplier`).
    /// `evaluate` sets it from the demonstrations it loads; the default is the value of the
    /// shipped ones ([`DEFAULT_CONSTANT_SIGMA`]).
    pub constant_sigma: f32,
}

impl Default for BlendParams {
    fn default() -> Self {
        Self {
            sigma_multiplier: 3.0,
            distance_gain: DEFAULT_DISTANCE_GAIN,
            constant_sigma: DEFAULT_CONSTANT_SIGMA,
        }
    }
}

impl BlendParams {
    /// Problems with the parameters, if any: the multiplier and the constant σ positive and
    /// finite, the distance gain finite and not negative.
    pub fn validate(&self) -> Result<(), crate::error::ConfigError> {
        for (name, v, min_ok) in [
            ("sigma_multiplier", self.sigma_multiplier, false),
            ("constant_sigma", self.constant_sigma, false),
            ("distance_gain", self.distance_gain, true),
        ] {
            let ok = v.is_finite() && (v > 0.0 || (min_ok && v == 0.0));
            if !ok {
                let want = if min_ok { "≥ 0" } else { "> 0" };
                return Err(crate::error::ConfigError::new(
                    format!("BlendParams::{name}"),
                    format!("must be a finite number {want}, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// Default σ of the constant-σ blender (see [`BlendParams::constant_sigma`]): the standard
/// deviation of the signed angular speed ω = ω_l − ω_r over every sample of the shipped
/// demonstrations (`assets/demos`), rad/s. The test
/// `blend::default_constant_sigma_is_the_shipped_demonstrations_spread` keeps it true.
pub const DEFAULT_CONSTANT_SIGMA: f32 = 0.542;

/// Default gain of the distance blender (see [`BlendParams::distance_gain`]): the largest of
/// the swept gains {0.25, 0.5, 1, 2, 4} with no collision while blending under the six timed
/// hard-left/right stress tests in the four paper scenes, safety guard off (`evaluate`'s gain
/// sweep; 4 collided once).
pub const DEFAULT_DISTANCE_GAIN: f32 = 2.0;

/// What a blender may look at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlendInputs {
    /// The user's command (v_H, ω_H).
    pub user: Twist,
    /// The planner's command (v_P, ω_P).
    pub planner: Twist,
    /// GMR's σ for counter-clockwise (left) angular speed, rad/s.
    pub sigma_l: f32,
    /// GMR's σ for clockwise (right) angular speed, rad/s.
    pub sigma_r: f32,
    /// Distance from the chair to the nearest obstacle, m (min of d_l, d_f, d_r).
    pub nearest_obstacle: f32,
    /// The chair's current translational speed, m/s.
    pub speed: f32,
    /// The chair's top speed, m/s.
    pub max_speed: f32,
}

/// A blender's result, with everything the logs and plots show.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct BlendOutput {
    /// The executed command.
    pub command: Twist,
    /// β: the user's share of the angular speed (Eq. 1).
    pub beta: f32,
    /// σᵗ used in Eq. 2 (already multiplied), rad/s.
    pub sigma_t: f32,
    /// Δω = |ω_H − ω_P|, rad/s.
    pub delta_omega: f32,
}

/// Eq. 3: the σ for the side the planner turns to (or, when it goes straight, the user's).
/// Returns `None` when both go straight (then Δω = 0 and σ does not matter).
pub fn select_sigma(omega_p: f32, omega_h: f32, sigma_l: f32, sigma_r: f32) -> Option<f32> {
    if omega_p < 0.0 || (omega_p == 0.0 && omega_h < 0.0) {
        Some(sigma_r)
    } else if omega_p > 0.0 || (omega_p == 0.0 && omega_h > 0.0) {
        Some(sigma_l)
    } else {
        None
    }
}

/// Eq. 2 with the edge cases of the module docs.
pub fn beta(delta_omega: f32, sigma_t: f32) -> f32 {
    // NaN or zero Δω: nothing to arbitrate (written so that NaN takes this branch).
    if delta_omega.is_nan() || delta_omega <= 0.0 {
        return 1.0;
    }
    if !(sigma_t.is_finite() && sigma_t > 0.0) {
        return 0.0;
    }
    (-delta_omega / sigma_t).exp()
}

/// Eq. 1 and Fig. 2 line 9 for a given β.
pub fn mix(user: Twist, planner: Twist, beta: f32) -> Twist {
    Twist::new(
        0.5 * (planner.v + user.v),
        (1.0 - beta) * planner.omega + beta * user.omega,
    )
}

/// Runs the chosen blender.
pub fn blend(mode: BlendMode, x: &BlendInputs, p: &BlendParams) -> BlendOutput {
    let delta_omega = (x.user.omega - x.planner.omega).abs();
    match mode {
        BlendMode::User => BlendOutput {
            command: x.user,
            beta: 1.0,
            sigma_t: f32::INFINITY,
            delta_omega,
        },
        BlendMode::Planner => BlendOutput {
            command: x.planner,
            beta: 0.0,
            sigma_t: 0.0,
            delta_omega,
        },
        BlendMode::Variance | BlendMode::Distance | BlendMode::Constant => {
            let sigma_t = if mode == BlendMode::Distance {
                let norm_speed = if x.max_speed > 0.0 {
                    (x.speed.abs() / x.max_speed).min(1.0)
                } else {
                    0.0
                };
                let d = if x.nearest_obstacle.is_finite() {
                    x.nearest_obstacle.max(0.0)
                } else {
                    0.0
                };
                p.distance_gain * d * norm_speed
            } else {
                // Eq. 3 for the variance blender; for the constant one both sides are equal,
                // so only the multiplier and the constant matter.
                let (sigma_l, sigma_r) = if mode == BlendMode::Constant {
                    (p.constant_sigma, p.constant_sigma)
                } else {
                    (x.sigma_l, x.sigma_r)
                };
                let sigma =
                    select_sigma(x.planner.omega, x.user.omega, sigma_l, sigma_r).unwrap_or(0.0);
                // NaN: `max` gives 0, the safe side (the planner decides).
                p.sigma_multiplier * sigma.max(0.0)
            };
            let b = beta(delta_omega, sigma_t);
            BlendOutput {
                command: mix(x.user, x.planner, b),
                beta: b,
                sigma_t,
                delta_omega,
            }
        }
    }
}
