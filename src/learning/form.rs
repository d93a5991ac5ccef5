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
//! | [`Form::Proximity`] | 5-D on (1/d_l, 1/d_f, 1/d_r, v_x, ω) ([`InputSpace::Proximity`]), floored | std of max(±ω, 0) |
//! | [`Form::Mirrored`] | as `signed`, on the demonstrations and their mirror images | std of max(±ω, 0) |
//! | [`Form::MirroredProximity`] | as `proximity`, on the demonstrations and their mirror images | std of max(±ω, 0) |
//! | [`Form::Spread`] | 6-D on (d_l, d_f, d_r, v_x, s_l, s_r), s the demonstrated one-sided spread of ω at the place ([`crate::learning::spread`]), floored | GMR's conditional mean of (s_l, s_r) |
//! | [`Form::ProximitySpread`] | as `spread`, on the proximities 1/d | the same |
//! | [`Form::MirroredSpread`] | as `spread`, on the demonstrations and their mirror images | the same |
//! | [`Form::MirroredProximitySpread`] | as `proximity-spread`, with mirror images | the same |
//! | [`Form::MirroredLogSpread`] | as `mirrored-spread`, on the spreads' logarithms (ln s_l, ln s_r) ([`SpreadScale::Log`]) | exp of GMR's conditional mean of (ln s_l, ln s_r) |
//! | [`Form::MirroredProximityLogSpread`] | as `mirrored-log-spread`, on the proximities 1/d | the same |
//!
//! **Proximity.** Within one component the conditional variance of ω is constant, so σ
//! changes only where components hand over, and in distances the places where the spread
//! changes — the last half metre before a wall — are a thin slab beside the 3 m cap where a
//! third to a half of all samples sit. In proximity p = 1/d (a repulsive potential's
//! coordinate, and the inverse of a time to contact at unit speed) that slab spans most of
//! the axis (p from 2 to 20 m⁻¹ below 0.5 m, against 0.33–2 m⁻¹ for everything beyond), and a
//! component's linear regression of ω on p_l − p_r is the turn away from the nearer wall that
//! grows as the wall comes close. The map is one-to-one on the features' range, so the
//! conditional density of ω is the same function of the same place: the forms stay
//! comparable by held-out ln p(ω | x).
//!
//! **Mirror images.** The chair, its sensors and its task are symmetric under the reflection
//! about the chair's heading: a demonstration mirrored (d_l ↔ d_r, ω → −ω) is a demonstration
//! of the mirrored place, which is as likely as the original. The mirrored forms fit the
//! demonstrations together with their mirror images, so that what is learned about a wall on
//! one side holds for a wall on the other, and σ_l, σ_r agree (up to EM's tolerance) wherever
//! the place is symmetric, as in a doorway's centre.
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

/// The features' cap, m: an open direction reads this (`FeatureParams::max_distance`'s
/// default, checked by a test). The smallest proximity a feature takes is its inverse.
pub const FEATURE_CAP: f64 = 3.0;

/// The resolution of a proximity feature 1/d, m⁻¹: the smallest step one occupancy cell
/// ([`FEATURE_RESOLUTION`]) makes in 1/d anywhere on the features' range, which is at the cap
/// (d(1/d) = δd / d²). It floors the proximities' variances as [`FEATURE_RESOLUTION`] floors
/// the distances': no component may collapse onto the plane 1/d = 1/cap where the open
/// directions sit.
pub const PROXIMITY_RESOLUTION: f64 = FEATURE_RESOLUTION / (FEATURE_CAP * FEATURE_CAP);

/// The floors of the inputs (1/d_l, 1/d_f, 1/d_r, v_x) of the proximity forms, as resolutions.
pub const PROXIMITY_INPUT_RESOLUTION: [f64; 4] = [
    PROXIMITY_RESOLUTION,
    PROXIMITY_RESOLUTION,
    PROXIMITY_RESOLUTION,
    SPEED_RESOLUTION,
];

/// The largest one-sided spread of ω a demonstration can show, rad/s: the chair's top
/// angular speed (`ChairParams::default().max_angular_speed`, checked by a test).
pub const SPREAD_CAP: f64 = 1.2;

/// The resolution of a spread's logarithm ln s: the smallest step the demonstrator's
/// resolution [`OMEGA_RESOLUTION`] makes in ln s anywhere on the spreads' range, which is at
/// the widest spread (d(ln s) = δs / s, at s = [`SPREAD_CAP`]). It floors the log-spread
/// forms' output variances as [`PROXIMITY_RESOLUTION`] floors the proximities': spreads that
/// differ by less than a hand can resolve must not be told apart by a component.
pub const LOG_SPREAD_RESOLUTION: f64 = OMEGA_RESOLUTION / SPREAD_CAP;

/// How a spread form's GMM sees the two spreads (s_l, s_r).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SpreadScale {
    /// The spreads themselves (rad/s); σ is the conditional mean.
    Linear,
    /// Their logarithms ln s (s in rad/s, floored at [`OMEGA_RESOLUTION`] so always finite);
    /// σ is the exponential of the conditional mean of ln s. A spread is a *scale*: positive,
    /// ranging over more than an order of magnitude (0.05 rad/s beside a wall to ~1 rad/s in
    /// the open), and changing by factors, not by amounts. On the log scale a component's
    /// linear regression is a factor per metre (so no extrapolation can go below zero), and
    /// the narrow spreads next to walls are as far from the open ones as they are in ratio —
    /// on the linear scale the 0.05–0.2 rad/s near a wall all sit within a component's
    /// noise of each other.
    Log,
}

impl SpreadScale {
    /// The GMM's coordinate for a spread `s` (rad/s, ≥ [`OMEGA_RESOLUTION`]).
    #[inline]
    pub fn apply(self, s: f64) -> f64 {
        match self {
            SpreadScale::Linear => s,
            SpreadScale::Log => s.ln(),
        }
    }

    /// The spread (rad/s) of the GMM's coordinate `y`.
    #[inline]
    pub fn invert(self, y: f64) -> f64 {
        match self {
            SpreadScale::Linear => y,
            SpreadScale::Log => y.exp(),
        }
    }

    /// The resolution that floors the outputs' variances on this scale.
    pub fn resolution(self) -> f64 {
        match self {
            SpreadScale::Linear => OMEGA_RESOLUTION,
            SpreadScale::Log => LOG_SPREAD_RESOLUTION,
        }
    }
}

/// The coordinates a signed form's GMM sees for the distance features.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum InputSpace {
    /// The distances d_l, d_f, d_r themselves (m).
    Distance,
    /// Their proximities 1/max(d, [`FEATURE_RESOLUTION`]) (m⁻¹): a distance under one cell
    /// is one cell away (the features measure to cell centres).
    Proximity,
}

impl InputSpace {
    /// The GMM's inputs for the features (d_l, d_f, d_r, v_x); v_x is kept. A NaN stays NaN
    /// (the regression then falls back to the marginal, as for any non-finite input).
    #[inline]
    pub fn apply(self, x: [f64; 4]) -> [f64; 4] {
        match self {
            InputSpace::Distance => x,
            InputSpace::Proximity => {
                let p = |d: f64| {
                    if d.is_nan() {
                        d
                    } else {
                        1.0 / d.max(FEATURE_RESOLUTION)
                    }
                };
                [p(x[0]), p(x[1]), p(x[2]), x[3]]
            }
        }
    }

    /// The resolutions that floor the inputs' variances in this space.
    pub fn resolutions(self) -> [f64; 4] {
        match self {
            InputSpace::Distance => INPUT_RESOLUTION,
            InputSpace::Proximity => PROXIMITY_INPUT_RESOLUTION,
        }
    }

    /// The names of the GMM's input dimensions in a model file.
    pub fn names(self) -> [&'static str; 4] {
        match self {
            InputSpace::Distance => ["d_l", "d_f", "d_r", "v_x"],
            InputSpace::Proximity => ["1/d_l", "1/d_f", "1/d_r", "v_x"],
        }
    }
}

/// One signed fit: what the GMM is fitted to. Forms of the same fit differ only in how σ is
/// read (signed and signed-semi), so cross-validation fits each once.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FitSpace {
    /// The coordinates of the distance features.
    pub inputs: InputSpace,
    /// Whether the demonstrations' mirror images are fitted too.
    pub mirrored: bool,
}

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
    /// The 5-D signed GMM on the proximities of the distance features
    /// ([`InputSpace::Proximity`]); σ read as in [`Form::Signed`].
    Proximity,
    /// [`Form::Signed`] fitted to the demonstrations and their mirror images.
    Mirrored,
    /// [`Form::Proximity`] fitted to the demonstrations and their mirror images.
    MirroredProximity,
    /// The 6-D GMM of the inputs and the demonstrated one-sided spreads (s_l, s_r) of ω at
    /// each place; σ_l, σ_r are their GMR conditional means ([`crate::learning::spread`]).
    Spread,
    /// [`Form::Spread`] on the proximities of the distance features.
    ProximitySpread,
    /// [`Form::Spread`] fitted to the demonstrations and their mirror images.
    MirroredSpread,
    /// [`Form::ProximitySpread`] fitted to the demonstrations and their mirror images.
    MirroredProximitySpread,
    /// [`Form::MirroredSpread`] on the spreads' logarithms ([`SpreadScale::Log`]).
    MirroredLogSpread,
    /// [`Form::MirroredProximitySpread`] on the spreads' logarithms.
    MirroredProximityLogSpread,
}

/// Which space a form's GMM lives in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Representation {
    /// 6-D: (d_l, d_f, d_r, v_x, ω_l, ω_r).
    Split,
    /// 5-D: (d_l, d_f, d_r, v_x, ω).
    Signed,
    /// 6-D: (d_l, d_f, d_r, v_x, s_l, s_r), the one-sided spreads of ω at the place.
    Spread,
}

impl Form {
    /// Every form, in the order of the module docs' table.
    pub const ALL: [Form; 15] = [
        Form::Paper,
        Form::TotalVariance,
        Form::FlooredPaper,
        Form::FlooredTotal,
        Form::Signed,
        Form::SignedSemi,
        Form::Proximity,
        Form::Mirrored,
        Form::MirroredProximity,
        Form::Spread,
        Form::ProximitySpread,
        Form::MirroredSpread,
        Form::MirroredProximitySpread,
        Form::MirroredLogSpread,
        Form::MirroredProximityLogSpread,
    ];

    /// The default form of `train` and of the library's [`crate::learning::train_model`]:
    /// the winner of leave-one-scene-out cross-validation on the shipped demonstrations.
    pub const DEFAULT: Form = Form::MirroredSpread;

    /// The name used on the command line and in model files.
    pub fn name(self) -> &'static str {
        match self {
            Form::Paper => "paper",
            Form::TotalVariance => "total-variance",
            Form::FlooredPaper => "floored-paper",
            Form::FlooredTotal => "floored-total",
            Form::Signed => "signed",
            Form::SignedSemi => "signed-semi",
            Form::Proximity => "proximity",
            Form::Mirrored => "mirrored",
            Form::MirroredProximity => "mirrored-proximity",
            Form::Spread => "spread",
            Form::ProximitySpread => "proximity-spread",
            Form::MirroredSpread => "mirrored-spread",
            Form::MirroredProximitySpread => "mirrored-proximity-spread",
            Form::MirroredLogSpread => "mirrored-log-spread",
            Form::MirroredProximityLogSpread => "mirrored-proximity-log-spread",
        }
    }

    /// The space of the form's GMM.
    pub fn representation(self) -> Representation {
        match self {
            Form::Paper | Form::TotalVariance | Form::FlooredPaper | Form::FlooredTotal => {
                Representation::Split
            }
            Form::Spread
            | Form::ProximitySpread
            | Form::MirroredSpread
            | Form::MirroredProximitySpread
            | Form::MirroredLogSpread
            | Form::MirroredProximityLogSpread => Representation::Spread,
            _ => Representation::Signed,
        }
    }

    /// For a signed form, what its GMM is fitted to; `None` for a split form.
    pub fn signed_fit(self) -> Option<FitSpace> {
        let (inputs, mirrored) = match self {
            Form::Signed | Form::SignedSemi => (InputSpace::Distance, false),
            Form::Proximity => (InputSpace::Proximity, false),
            Form::Mirrored => (InputSpace::Distance, true),
            Form::MirroredProximity => (InputSpace::Proximity, true),
            _ => return None,
        };
        Some(FitSpace { inputs, mirrored })
    }

    /// For a spread form, what its GMM is fitted to; `None` otherwise.
    pub fn spread_fit(self) -> Option<FitSpace> {
        let (inputs, mirrored) = match self {
            Form::Spread => (InputSpace::Distance, false),
            Form::ProximitySpread => (InputSpace::Proximity, false),
            Form::MirroredSpread => (InputSpace::Distance, true),
            Form::MirroredProximitySpread => (InputSpace::Proximity, true),
            Form::MirroredLogSpread => (InputSpace::Distance, true),
            Form::MirroredProximityLogSpread => (InputSpace::Proximity, true),
            _ => return None,
        };
        Some(FitSpace { inputs, mirrored })
    }

    /// How a spread form's GMM sees the spreads (another form: [`SpreadScale::Linear`], unused).
    pub fn spread_scale(self) -> SpreadScale {
        match self {
            Form::MirroredLogSpread | Form::MirroredProximityLogSpread => SpreadScale::Log,
            _ => SpreadScale::Linear,
        }
    }

    /// The coordinates the form's GMM sees for the distance features (a split form: the
    /// distances).
    pub fn inputs(self) -> InputSpace {
        self.signed_fit()
            .or(self.spread_fit())
            .map_or(InputSpace::Distance, |f| f.inputs)
    }

    /// Whether the form is fitted to the demonstrations' mirror images too.
    pub fn mirrored(self) -> bool {
        self.signed_fit()
            .or(self.spread_fit())
            .is_some_and(|f| f.mirrored)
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
            _ => None,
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
                    Representation::Spread => "a spread model reads only as its own form",
                }
            ));
        }
        if self.representation() == Representation::Spread {
            // One reading per fit: σ is the regression's mean, there is nothing to choose.
            return if self == reading {
                Ok(self)
            } else {
                Err(format!(
                    "a `{}` model cannot be read as `{}`: a spread model reads only as its own form",
                    self.name(),
                    reading.name()
                ))
            };
        }
        if self.signed_fit() != reading.signed_fit() {
            let same: Vec<&str> = Form::ALL
                .iter()
                .filter(|f| f.signed_fit() == self.signed_fit())
                .map(|f| f.name())
                .collect();
            return Err(format!(
                "a `{}` model cannot be read as `{}`: its GMM was fitted in another space \
                 (inputs or mirror images); it reads as {}",
                self.name(),
                reading.name(),
                same.join(" or ")
            ));
        }
        Ok(match (self.floored(), reading) {
            (_, r) if r.representation() == Representation::Signed => reading,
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
    fn the_spread_cap_is_the_chair_s_top_angular_speed_and_the_log_scale_inverts() {
        let top = crate::chair::ChairParams::default().max_angular_speed;
        assert_eq!(SPREAD_CAP as f32, top);
        for s in [OMEGA_RESOLUTION, 0.3, SPREAD_CAP] {
            for scale in [SpreadScale::Linear, SpreadScale::Log] {
                assert!((scale.invert(scale.apply(s)) - s).abs() < 1e-12);
            }
        }
        // One resolution step at the widest spread is one log resolution.
        let step = SpreadScale::Log.apply(SPREAD_CAP)
            - SpreadScale::Log.apply(SPREAD_CAP - OMEGA_RESOLUTION);
        assert!((step - LOG_SPREAD_RESOLUTION).abs() < 0.1 * LOG_SPREAD_RESOLUTION);
        assert_eq!(Form::MirroredLogSpread.spread_scale(), SpreadScale::Log);
        assert_eq!(Form::MirroredSpread.spread_scale(), SpreadScale::Linear);
        assert_eq!(
            Form::MirroredProximityLogSpread.inputs(),
            InputSpace::Proximity
        );
        assert!(Form::MirroredLogSpread.mirrored());
    }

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
        // A reading never moves a model into another fit space.
        assert_eq!(
            Form::Signed.read_as(Form::SignedSemi).unwrap(),
            Form::SignedSemi
        );
        for (a, b) in [
            (Form::Proximity, Form::Signed),
            (Form::Signed, Form::Proximity),
            (Form::MirroredProximity, Form::Proximity),
            (Form::Mirrored, Form::SignedSemi),
        ] {
            let e = a.read_as(b).unwrap_err();
            assert!(e.contains("another space"), "{e}");
        }
        for f in Form::ALL {
            assert_eq!(
                f.signed_fit().is_some(),
                f.representation() == Representation::Signed
            );
            assert_eq!(
                f.spread_fit().is_some(),
                f.representation() == Representation::Spread
            );
        }
        // A spread model reads only as itself.
        assert!(Form::MirroredSpread.read_as(Form::Spread).is_err());
        assert!(Form::Spread.read_as(Form::Signed).is_err());
        assert_eq!(
            Form::MirroredSpread.read_as(Form::MirroredSpread),
            Ok(Form::MirroredSpread)
        );
    }

    #[test]
    fn the_proximity_space_maps_distances_one_to_one_and_keeps_nan() {
        let p = InputSpace::Proximity.apply([0.5, 3.0, 0.01, 0.4]);
        assert_eq!(p, [2.0, 1.0 / 3.0, 1.0 / FEATURE_RESOLUTION, 0.4]);
        assert!(InputSpace::Proximity.apply([f64::NAN, 1.0, 1.0, 0.0])[0].is_nan());
        assert_eq!(
            InputSpace::Distance.apply([0.5, 3.0, 0.01, 0.4]),
            [0.5, 3.0, 0.01, 0.4]
        );
        // The resolution at the cap is one cell's step of 1/d there.
        let step = 1.0 / (FEATURE_CAP - FEATURE_RESOLUTION) - 1.0 / FEATURE_CAP;
        assert!((PROXIMITY_RESOLUTION - step).abs() / step < 0.02);
        assert_eq!(
            f64::from(crate::perception::features::FeatureParams::default().max_distance),
            FEATURE_CAP
        );
    }
}
