//! The learning forms: which GMM is fitted, and how the blender's σ_l, σ_r are read from it.
//!
//! The paper learns a 6-D GMM on (d_l, d_f, d_r, v_x, ω_l, ω_r) with ω_l = max(ω, 0) and
//! ω_r = max(−ω, 0) (Sec. III-A) and reads σ_l, σ_r from Eq. 7. Every sample of that space
//! lies on one of the planes ω_l = 0 or ω_r = 0, *exactly*, and a Gaussian squeezed onto a
//! plane has a density that grows without bound as its variance across the plane shrinks:
//! EM spends its components on the sign of ω (one component per plane, held there only by
//! the regularisation λ), and σ_l, σ_r then follow that degeneracy rather than the spread of
//! the demonstrations. The forms below are the candidates against that; `blendchair cv`
//! compares them by leave-one-scene-out cross-validation (see [`crate::learning::cv`]).
//!
//! | form | fitted GMM | σ_l, σ_r |
//! |---|---|---|
//! | [`Form::Paper`] | 6-D split, λ only | Eq. 7 (the paper's printed form) |
//! | [`Form::TotalVariance`] | 6-D split, λ only | Eq. 7 + spread of the component means |
//! | [`Form::FlooredPaper`] | 6-D split, output variances ≥ [`OMEGA_RESOLUTION`]², inputs ≥ [`INPUT_RESOLUTION`]² | Eq. 7 |
//! | [`Form::FlooredTotal`] | 6-D split, floored as floored-paper | total variance |
//! | [`Form::Signed`] | 5-D on (d_l, d_f, d_r, v_x, ω), var(ω) ≥ [`OMEGA_RESOLUTION`]², inputs ≥ [`INPUT_RESOLUTION`]² | std of max(±ω, 0) |
//! | [`Form::SignedSemi`] | the same 5-D GMM | semi-deviations of ω about its mean |
//!
//! The two signed readings are described in [`crate::learning::signed`]. [`Form::DEFAULT`]
//! is the cross-validation winner on the shipped demonstrations (README, learning section).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::gmr::CovarianceMode;

/// The demonstrator's angular-speed resolution, rad/s: the smallest difference in ω a
/// demonstrator reproduces. A clinician steering a joystick (the paper's PS3 pad, Sec. IV-A)
/// holds a deflection to about 2 % of its travel, i.e. 2 % of the chair's ±1.2 rad/s span
/// (2.4 rad/s) ≈ 0.05 rad/s; the pad's 10-bit converter (2.4 / 1024 ≈ 0.002 rad/s) is far
/// finer, so the hand, not the hardware, sets the resolution. Demonstrated angular speeds
/// that agree to better than this carry no information, so no component of a floored form
/// may claim an angular-speed variance below its square: the floor enters EM's M-step on the
/// ω_l, ω_r diagonal (split forms) or the ω diagonal (signed forms).
pub const OMEGA_RESOLUTION: f64 = 0.05;

/// The resolution of the distance features d_l, d_f, d_r, m: the occupancy grid's cell
/// (`OccupancyParams::default().resolution`, 0.05 m). A feature is the distance to the
/// centre of the nearest occupied cell, so readings that differ by less than a cell do not
/// tell two places apart. The floored forms floor the variance of each distance feature at
/// its square: without it, the many samples at exactly the features' cap (3 m, "nothing
/// seen" — a third to a half of every demonstration) let a component collapse onto the plane
/// d = 3 m with a spread of λ (under a millimetre), just as the split outputs collapse onto
/// ω_l = 0, and a query on that plane is then answered by that one component alone.
pub const FEATURE_RESOLUTION: f64 = 0.05;

/// The resolution of the translational speed v_x, m/s: as for ω ([`OMEGA_RESOLUTION`]),
/// about 2 % of a joystick's travel, over the chair's −0.4…1.0 m/s (1.4 m/s) ≈ 0.03 m/s. A
/// demonstrator's cruise is held by the chair to far better than that, which without a
/// floor lets a component collapse onto one cruise speed.
pub const SPEED_RESOLUTION: f64 = 0.03;

/// The floors of the inputs (d_l, d_f, d_r, v_x) in the floored forms, as resolutions (the
/// variance floor is their square).
pub const INPUT_RESOLUTION: [f64; 4] = [
    FEATURE_RESOLUTION,
    FEATURE_RESOLUTION,
    FEATURE_RESOLUTION,
    SPEED_RESOLUTION,
];

/// How the GMM is fitted and read (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Form {
    /// The paper's printed form: 6-D split GMM, Eq. 7.
    Paper,
    /// The 6-D split GMM read with the law of total variance.
    TotalVariance,
    /// The 6-D split GMM with the output variances floored at [`OMEGA_RESOLUTION`]², Eq. 7.
    FlooredPaper,
    /// The floored 6-D split GMM read with the law of total variance.
    FlooredTotal,
    /// The 5-D signed-ω GMM; σ_l, σ_r are the standard deviations of max(ω, 0) and
    /// max(−ω, 0) under the conditional mixture of ω.
    Signed,
    /// The 5-D signed-ω GMM; σ_l, σ_r are the upper and lower semi-deviations of ω about
    /// its conditional mean.
    SignedSemi,
}

/// Which space a form's GMM lives in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Representation {
    /// 6-D: (d_l, d_f, d_r, v_x, ω_l, ω_r).
    Split,
    /// 5-D: (d_l, d_f, d_r, v_x, ω).
    Signed,
}

impl Form {
    /// Every form, in the order of the module docs' table.
    pub const ALL: [Form; 6] = [
        Form::Paper,
        Form::TotalVariance,
        Form::FlooredPaper,
        Form::FlooredTotal,
        Form::Signed,
        Form::SignedSemi,
    ];

    /// The default form of `train` and of the library's [`crate::learning::train_model`]:
    /// the winner of leave-one-scene-out cross-validation on the shipped demonstrations.
    pub const DEFAULT: Form = Form::Signed;

    /// The name used on the command line and in model files.
    pub fn name(self) -> &'static str {
        match self {
            Form::Paper => "paper",
            Form::TotalVariance => "total-variance",
            Form::FlooredPaper => "floored-paper",
            Form::FlooredTotal => "floored-total",
            Form::Signed => "signed",
            Form::SignedSemi => "signed-semi",
        }
    }

    /// The space of the form's GMM.
    pub fn representation(self) -> Representation {
        match self {
            Form::Signed | Form::SignedSemi => Representation::Signed,
            _ => Representation::Split,
        }
    }

    /// Whether the fit floors the angular-speed variances at [`OMEGA_RESOLUTION`]² and the
    /// inputs' at [`INPUT_RESOLUTION`]².
    pub fn floored(self) -> bool {
        !matches!(self, Form::Paper | Form::TotalVariance)
    }

    /// For a split form, the GMR covariance it reads; `None` for a signed form.
    pub fn covariance_mode(self) -> Option<CovarianceMode> {
        match self {
            Form::Paper | Form::FlooredPaper => Some(CovarianceMode::Paper),
            Form::TotalVariance | Form::FlooredTotal => Some(CovarianceMode::TotalVariance),
            Form::Signed | Form::SignedSemi => None,
        }
    }

    /// The form of a file of form `self` read as `reading` (a `--sigma-form` override): the
    /// fit stays what it was (floored or not), the reading changes. Only a reading of the same
    /// representation is possible; otherwise the message says why.
    pub fn read_as(self, reading: Form) -> Result<Form, String> {
        if self.representation() != reading.representation() {
            return Err(format!(
                "a `{}` model cannot be read as `{}`: {}",
                self.name(),
                reading.name(),
                match self.representation() {
                    Representation::Split =>
                        "a split (ω_l, ω_r) model reads as paper, total-variance, floored-paper or floored-total",
                    Representation::Signed => "a signed-ω model reads as signed or signed-semi",
                }
            ));
        }
        Ok(match (self.floored(), reading) {
            (_, Form::Signed | Form::SignedSemi) => reading,
            (false, Form::Paper | Form::FlooredPaper) => Form::Paper,
            (false, _) => Form::TotalVariance,
            (true, Form::Paper | Form::FlooredPaper) => Form::FlooredPaper,
            (true, _) => Form::FlooredTotal,
        })
    }
}

impl fmt::Display for Form {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Form {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim().to_ascii_lowercase().replace('_', "-");
        Form::ALL
            .into_iter()
            .find(|f| f.name() == t)
            .ok_or_else(|| {
                let names: Vec<&str> = Form::ALL.iter().map(|f| f.name()).collect();
                format!("unknown form `{s}`; valid: {}", names.join(", "))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_readings_stay_in_their_representation() {
        for f in Form::ALL {
            assert_eq!(f.name().parse::<Form>().unwrap(), f);
            assert_eq!(f.read_as(f).unwrap(), f);
        }
        assert!("bogus".parse::<Form>().is_err());
        assert_eq!(
            Form::FlooredTotal.read_as(Form::Paper).unwrap(),
            Form::FlooredPaper
        );
        assert_eq!(
            Form::Paper.read_as(Form::FlooredTotal).unwrap(),
            Form::TotalVariance
        );
        assert!(Form::Signed.read_as(Form::Paper).is_err());
        assert!(Form::Paper.read_as(Form::SignedSemi).is_err());
    }
}
