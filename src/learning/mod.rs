//! Learning from demonstration (Sec. III-A, III-C and IV-C of the paper): the demonstration
//! format, fitting a Gaussian mixture model by EM, Gaussian mixture regression (GMR) and the
//! model file.
//!
//! The learning space is 6-D: the inputs ξᴵ = (d_l, d_f, d_r, v_x) — the three sensor features
//! and the translational speed — and the outputs ξᴼ = (ω_l, ω_r), the counter-clockwise and
//! clockwise angular speeds, ω_l = max(ω, 0) and ω_r = max(−ω, 0) (Sec. III-A). The *variance*
//! of the outputs given the inputs is what the blender needs: GMR turns the fitted mixture into
//! σ_l, σ_r for any input, fast enough for every control tick.
//!
//! The pipeline, and the modules that implement it:
//!
//! 1. [`demo`]: demonstrations recorded by the teacher (or a person) as CSV files with JSON
//!    sidecars; [`demo::load_demo_dir`] and [`demo::samples`] turn them into 6-D samples.
//! 2. [`gmm`]: EM for a full-covariance GMM ([`gmm::fit`], [`gmm::fit_auto_k`] by BIC).
//! 3. [`gmr`]: the regression of Eqs. 4–7 ([`gmr::Gmr::query`]).
//! 4. [`model`]: the JSON model file that carries a fitted mixture from `train` to the
//!    controller (and to Python).
//!
//! **Forms.** In the paper's 6-D space every sample lies on ω_l = 0 or ω_r = 0 and EM
//! collapses components onto those planes (see [`form`]). The learning *forms* are the
//! alternatives: the paper's printed form and its total-variance reading, the same split
//! space with a physical floor on the output variances ([`form::OMEGA_RESOLUTION`]), a
//! 5-D signed-ω form ([`signed`]) whose σ_l, σ_r are one-sided spreads of the conditional
//! mixture of ω, and the spread forms ([`spread`]), which regress the one-sided spread the
//! demonstrations show at each place. [`cv`] compares them by leave-one-scene-out
//! cross-validation of log p(ω | d_l, d_f, d_r, v_x) (`blendchair cv`); the winner,
//! [`form::Form::DEFAULT`] (`mirrored-spread`), is the default of `train` and is what
//! `assets/model.json` holds, while
//! `assets/model-paper.json` keeps the paper's form. The controller queries any form
//! through one type, [`variance::VarianceModel`].
//!
//! [`train_model`] runs steps 1–2 for the default form and packs the result as a
//! [`model::ModelFile`] ([`train_form`] for any form), which is what `blendchair train`
//! calls. A controller loads a model with [`load_model`] ([`load_gmr`] for a split form's
//! bare regression).
//!
//! ```
//! use blendchair::learning::{gmm, gmr::{CovarianceMode, Gmr}, synthetic};
//!
//! let demos = synthetic::demos(4, 120, 7);
//! let samples = blendchair::learning::demo::samples(&demos);
//! let fitted = gmm::fit(&samples, &gmm::EmParams::default()).unwrap();
//! let regression = Gmr::new(&fitted, CovarianceMode::Paper).unwrap();
//! let out = regression.query([1.0, 2.0, 1.0, 0.3]);
//! assert!(out.sigma[0] > 0.0 && out.sigma[1] > 0.0);
//! ```

pub mod cv;
pub mod demo;
pub mod form;
pub mod gmm;
pub mod gmr;
pub mod model;
pub mod signed;
pub mod spread;
pub mod synthetic;
mod table;
pub mod variance;

pub use form::Form;
pub use variance::VarianceModel;

use std::fmt;
use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use crate::error::InputError;

/// Dimension of the learning space: 4 inputs and 2 outputs (Sec. III-A, III-C).
pub const DIM: usize = 6;

/// Names of the six learning dimensions, in the column order used by demonstrations and the
/// model file.
pub const FEATURE_NAMES: [&str; DIM] = ["d_l", "d_f", "d_r", "v_x", "omega_l", "omega_r"];

/// Indices of the GMR inputs ξᴵ = (d_l, d_f, d_r, v_x) in [`FEATURE_NAMES`].
pub const INPUT_INDICES: [usize; 4] = [0, 1, 2, 3];

/// Indices of the GMR outputs ξᴼ = (ω_l, ω_r) in [`FEATURE_NAMES`].
pub const OUTPUT_INDICES: [usize; 2] = [4, 5];

/// The largest distance feature (d_l, d_f, d_r) a query or demonstration may hold, m: far
/// beyond any sensor's range (the IR see 1.5 m, the features are capped at a few metres), so
/// only a broken file reaches it.
pub const MAX_INPUT_DISTANCE_M: f64 = 100.0;

/// The largest |speed| (v_x, m/s, or ω, rad/s) a query or demonstration may hold: ten times a
/// powered wheelchair's top speed.
pub const MAX_INPUT_SPEED: f64 = 10.0;

/// Why the inputs (d_l, d_f, d_r, v_x) of a query or sample are physically impossible, if they
/// are: a negative or absurd distance, an absurd speed.
pub fn input_problem(x: [f64; 4]) -> Option<String> {
    for (name, v) in ["d_l", "d_f", "d_r"].iter().zip(&x[..3]) {
        if !(0.0..=MAX_INPUT_DISTANCE_M).contains(v) {
            return Some(format!(
                "{name} = {v} is not a distance in [0, {MAX_INPUT_DISTANCE_M}] m (learning::MAX_INPUT_DISTANCE_M)"
            ));
        }
    }
    if !(-MAX_INPUT_SPEED..=MAX_INPUT_SPEED).contains(&x[3]) {
        return Some(format!(
            "v_x = {} is not a speed within ±{MAX_INPUT_SPEED} m/s (learning::MAX_INPUT_SPEED)",
            x[3]
        ));
    }
    None
}

/// The range of K that `--components auto` tries, choosing the one with the lowest BIC.
pub const AUTO_COMPONENTS: RangeInclusive<usize> = 1..=8;

/// Something that went wrong while learning: bad input files, or data EM cannot fit.
#[derive(Debug, thiserror::Error)]
pub enum LearningError {
    /// A demonstration, model or query file (or a command-line value) is malformed.
    #[error(transparent)]
    Input(#[from] InputError),
    /// There are no samples to fit.
    #[error("no samples to fit: the demonstrations hold no rows")]
    NoSamples,
    /// A sample holds NaN or an infinity.
    #[error("sample {index} has a non-finite value in column {column}")]
    NonFinite {
        /// Index of the sample (0-based).
        index: usize,
        /// Name of the column.
        column: &'static str,
    },
    /// A parameter of the fit (or of a mixture) is out of its range.
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// A covariance matrix is not symmetric positive definite even after regularisation.
    #[error("the covariance of component {component} is not positive definite")]
    NotPositiveDefinite {
        /// Index of the component (0-based).
        component: usize,
    },
    /// Writing a file failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file that could not be written.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl LearningError {
    /// The [`InputError`] inside, if this error is about a user's file or value.
    pub fn input_error(&self) -> Option<&InputError> {
        match self {
            LearningError::Input(e) => Some(e),
            _ => None,
        }
    }
}

/// How many mixture components to fit: a fixed K, or K chosen by BIC over
/// [`AUTO_COMPONENTS`]. Parses from `3` or `auto` (the `--components` option).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Components {
    /// Exactly this many components (at least 1). The paper uses 3 (Sec. III-C, IV-C).
    Fixed(usize),
    /// The K in [`AUTO_COMPONENTS`] with the lowest BIC.
    Auto,
}

impl Default for Components {
    /// Three components, as in the paper (Sec. III-C: "K is empirically set to 3").
    fn default() -> Self {
        Components::Fixed(3)
    }
}

impl FromStr for Components {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let s = s.trim();
        if s.eq_ignore_ascii_case("auto") {
            return Ok(Components::Auto);
        }
        match s.parse::<usize>() {
            Ok(k) if k >= 1 => Ok(Components::Fixed(k)),
            _ => Err(format!(
                "expected a number of components ≥ 1 or `auto`, got `{s}`"
            )),
        }
    }
}

impl fmt::Display for Components {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Components::Fixed(k) => write!(f, "{k}"),
            Components::Auto => write!(f, "auto"),
        }
    }
}

/// The result of [`train_model`] / [`train_form`]: the model file to save and what the fit
/// saw.
#[derive(Debug, Clone)]
pub struct Trained {
    /// The model, ready for [`model::ModelFile::save`].
    pub model: model::ModelFile,
    /// The fitted 6-D mixture, with its fit report. For a signed form this is the fit of the
    /// 6-D embedding (see [`signed`]); the 5-D mixture is in `model` and `variance`.
    pub gmm: gmm::Gmm,
    /// The model as the controller queries it.
    pub variance: VarianceModel,
    /// Number of demonstrations read.
    pub n_demos: usize,
    /// Number of 6-D samples fitted.
    pub n_samples: usize,
    /// `(K, BIC)` for every K tried; one entry unless `Components::Auto` was asked for.
    pub bic_scores: Vec<(usize, f64)>,
}

/// Loads every demonstration in `demos_dir` and fits a model of the default form
/// ([`Form::DEFAULT`]) with `components` components from `seed` (the other EM settings are
/// [`gmm::EmParams::default`]). Nothing is written: save the returned model with
/// [`model::ModelFile::save`].
pub fn train_model(
    demos_dir: &Path,
    components: Components,
    seed: u64,
) -> Result<Trained, LearningError> {
    train_form(demos_dir, Form::DEFAULT, components, seed)
}

/// [`train_model`] for any form.
pub fn train_form(
    demos_dir: &Path,
    form: Form,
    components: Components,
    seed: u64,
) -> Result<Trained, LearningError> {
    let demos = demo::load_demo_dir(demos_dir)?;
    let params = gmm::EmParams {
        seed,
        ..gmm::EmParams::default()
    };
    train_form_from(&demos, form, components, &params)
}

/// Fits a model of the default form to already loaded demonstrations; `params.components`
/// is replaced by `components`.
pub fn train_model_from(
    demos: &[demo::Demo],
    components: Components,
    params: &gmm::EmParams,
) -> Result<Trained, LearningError> {
    train_form_from(demos, Form::DEFAULT, components, params)
}

/// The EM settings of `form`: `params` with the floors of a floored form on the diagonal —
/// the angular-speed resolution ([`form::OMEGA_RESOLUTION`]²) on the outputs and the inputs'
/// resolutions ([`form::INPUT_RESOLUTION`]²) on the inputs (a spread form: the same floors, on
/// the spreads and on its input space's resolutions).
pub fn form_em_params(form: Form, params: &gmm::EmParams) -> gmm::EmParams {
    match (form.representation(), form.floored()) {
        (form::Representation::Signed, _) => {
            signed::signed_em_params(params, form::OMEGA_RESOLUTION, form.inputs().resolutions())
        }
        // The floored split forms and the spread forms: the angular-speed resolution on the
        // two outputs, the input space's resolutions on the inputs (a split form's inputs
        // are the distances).
        (form::Representation::Split, true) | (form::Representation::Spread, _) => {
            let mut p = params.clone();
            // A split form's outputs and a linear spread form's are angular speeds; a
            // log-spread form's are logarithms, floored at the log resolution.
            let r = form.spread_scale().resolution();
            for j in OUTPUT_INDICES {
                p.variance_floor[j] = r * r;
            }
            for (j, r) in INPUT_INDICES.iter().zip(form.inputs().resolutions()) {
                p.variance_floor[*j] = r * r;
            }
            p
        }
        (form::Representation::Split, false) => params.clone(),
    }
}

/// Fits a model of `form` to already loaded demonstrations; `params.components` is replaced
/// by `components`, and the form's floor is applied ([`form_em_params`]).
pub fn train_form_from(
    demos: &[demo::Demo],
    form: Form,
    components: Components,
    params: &gmm::EmParams,
) -> Result<Trained, LearningError> {
    let samples = demo::samples(demos);
    if samples.is_empty() {
        return Err(LearningError::NoSamples);
    }
    let params = form_em_params(form, params);
    let fixed = |k: usize| gmm::EmParams {
        components: k,
        ..params.clone()
    };
    let info = |fitted: &gmm::Gmm, k: usize, log_likelihood: f64, bic: f64| {
        let report = fitted.fit_report();
        model::TrainingInfo {
            n_samples: samples.len(),
            n_demos: demos.len(),
            components: k,
            components_requested: components.to_string(),
            seed: params.seed,
            log_likelihood,
            bic,
            regularisation: report.map_or(0.0, |r| r.regularisation),
            iterations: report.map_or(0, |r| r.iterations),
            converged: report.is_some_and(|r| r.converged),
            demos: demos.iter().map(|d| d.name.clone()).collect(),
            omega_variance_floor: params.variance_floor[OUTPUT_INDICES[0]],
            input_variance_floor: INPUT_INDICES.map(|j| params.variance_floor[j]).to_vec(),
            spread_window_m: None,
        }
    };
    let (model, fitted, variance, bic_scores) = match form.representation() {
        form::Representation::Split => {
            let (fitted, bic_scores) = match components {
                Components::Fixed(k) => {
                    let fitted = gmm::fit(&samples, &fixed(k))?;
                    let score = (fitted.k(), fitted.bic(&samples));
                    (fitted, vec![score])
                }
                Components::Auto => gmm::fit_auto_k(&samples, AUTO_COMPONENTS, &params)?,
            };
            let training = info(
                &fitted,
                fitted.k(),
                fitted.log_likelihood(&samples),
                fitted.bic(&samples),
            );
            let variance = VarianceModel::split(&fitted, form)?;
            let model = model::ModelFile::from_split(&fitted, form, Some(training));
            (model, fitted, variance, bic_scores)
        }
        form::Representation::Signed => {
            let fit = form.signed_fit().expect("a signed form has a signed fit");
            let s5 = signed::fit_samples(&samples, fit);
            let ((mixture, fitted), bic_scores) = match components {
                Components::Fixed(k) => {
                    let fit = signed::fit_signed(&s5, &fixed(k))?;
                    let score = (fit.0.k(), fit.0.bic(&s5));
                    (fit, vec![score])
                }
                Components::Auto => signed::fit_signed_auto_k(&s5, AUTO_COMPONENTS, &params)?,
            };
            let training = info(
                &fitted,
                mixture.k(),
                mixture.log_likelihood(&s5),
                mixture.bic(&s5),
            );
            let variance = VarianceModel::signed(&mixture, form)?;
            let model = model::ModelFile::from_signed(&mixture, form, Some(training));
            (model, fitted, variance, bic_scores)
        }
        form::Representation::Spread => {
            let fit = form.spread_fit().expect("a spread form has a spread fit");
            let s6 = spread::fit_samples(
                &spread::spread_samples(demos, spread::SPREAD_WINDOW_M),
                fit,
                form.spread_scale(),
            );
            let (fitted, bic_scores) = match components {
                Components::Fixed(k) => {
                    let fitted = gmm::fit(&s6, &fixed(k))?;
                    let score = (fitted.k(), fitted.bic(&s6));
                    (fitted, vec![score])
                }
                Components::Auto => gmm::fit_auto_k(&s6, AUTO_COMPONENTS, &params)?,
            };
            let mut training = info(
                &fitted,
                fitted.k(),
                fitted.log_likelihood(&s6),
                fitted.bic(&s6),
            );
            training.spread_window_m = Some(spread::SPREAD_WINDOW_M);
            let variance = VarianceModel::spread(&fitted, form)?;
            let model = model::ModelFile::from_spread(&fitted, form, Some(training));
            (model, fitted, variance, bic_scores)
        }
    };
    Ok(Trained {
        model,
        gmm: fitted,
        variance,
        n_demos: demos.len(),
        n_samples: samples.len(),
        bic_scores,
    })
}

/// Loads a split-form model file and builds its bare regression with covariance `mode`
/// (a signed-form file is refused: use [`load_model`]).
pub fn load_gmr(path: impl AsRef<Path>, mode: gmr::CovarianceMode) -> Result<gmr::Gmr, InputError> {
    let path = path.as_ref();
    let file = model::ModelFile::load(path)?;
    let mixture = file
        .to_gmm()
        .map_err(|e| InputError::new(path, e.to_string()))?;
    gmr::Gmr::new(&mixture, mode).map_err(|e| InputError::new(path, e.to_string()))
}

/// Loads a model file and builds the [`VarianceModel`] the controller queries every tick:
/// read as the file's `form`, or as `reading` (a form of the same representation: a split
/// file as paper or total-variance, a signed file as signed or signed-semi).
pub fn load_model(
    path: impl AsRef<Path>,
    reading: Option<Form>,
) -> Result<VarianceModel, InputError> {
    let path = path.as_ref();
    let file = model::ModelFile::load(path)?;
    file.to_variance_model(reading)
        .map_err(|(place, message)| InputError::at(path, place, message))
}
