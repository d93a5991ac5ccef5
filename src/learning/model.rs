//! The model file: a fitted mixture as JSON, from `blendchair train` to the controller.
//!
//! # Format (version 2)
//!
//! ```json
//! {
//!   "format_version": 2,
//!   "form": "signed",
//!   "feature_names": ["d_l", "d_f", "d_r", "v_x", "omega"],
//!   "input_indices": [0, 1, 2, 3],
//!   "output_indices": [4],
//!   "priors": [0.4, 0.35, 0.25],
//!   "means": [[d_l, d_f, d_r, v_x, omega], ...],
//!   "covariances": [[[5 numbers], ... 5 rows], ... K matrices],
//!   "training": { "n_samples": 6460, "n_demos": 24, "components": 3, "seed": 0, ... }
//! }
//! ```
//!
//! `form` (see [`crate::learning::form`]) says which mixture the file holds and how σ is
//! read from it. A split form (`paper`, `total-variance`, `floored-paper`, `floored-total`)
//! holds a 6-D mixture with `feature_names` `["d_l", "d_f", "d_r", "v_x", "omega_l",
//! "omega_r"]`, inputs 0–3 and outputs `[4, 5]`; a signed form (`signed`, `signed-semi`) a 5-D
//! one with the names above and output `[4]`. `priors` has K entries, `means` is K×D and
//! `covariances` K×D×D, in the column order of `feature_names`. `training` (see
//! [`TrainingInfo`]) is informative and may be absent.
//!
//! **Version 1** files (no `form`; always the 6-D split layout) still load, as the paper's
//! form; a `form` in a version-1 file is refused.
//!
//! [`ModelFile::load`] refuses, with the file and the JSON place: malformed JSON, an unknown
//! form, wrong shapes or feature layout, NaN or infinite numbers, means or standard
//! deviations beyond [`MAX_MAGNITUDE`], non-symmetric or non-positive-definite covariances,
//! and negative priors or priors that do not sum to 1 (within [`PRIOR_SUM_TOLERANCE`]).
//!
//! # Using a model from Python
//!
//! A split-form file loads directly into the [`gmr`](https://github.com/AlexanderFabisch/gmr)
//! package (a signed-form file alike, with inputs `[0, 1, 2, 3]` and the single output ω):
//!
//! ```python
//! import json
//! import numpy as np
//! from gmr import GMM
//!
//! m = json.load(open("assets/model-paper.json"))
//! gmm = GMM(n_components=len(m["priors"]), priors=np.array(m["priors"]),
//!           means=np.array(m["means"]), covariances=np.array(m["covariances"]))
//! cond = gmm.condition([0, 1, 2, 3], np.array([d_l, d_f, d_r, v_x]))
//! mean = cond.priors @ cond.means                                   # Eq. 7, ξ̂
//! cov = np.einsum("k,kij->ij", cond.priors, cond.covariances)       # Eq. 7, Σ̂ (paper)
//! sigma_l, sigma_r = np.sqrt(np.diag(cov))
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::form::{Form, Representation};
use super::gmm::Gmm;
use super::signed::{SIGNED_DIM, SIGNED_OUTPUT_INDEX, SignedMixture};
use super::variance::VarianceModel;
use super::{DIM, FEATURE_NAMES, INPUT_INDICES, LearningError, OUTPUT_INDICES};
use crate::error::{InputError, write_atomically};

/// The version of the model format this code writes (it reads this and version 1).
pub const MODEL_FORMAT_VERSION: u32 = 2;

/// The version-1 format: no `form`, the paper's 6-D split layout.
pub const LEGACY_FORMAT_VERSION: u32 = 1;

/// Largest magnitude a mean or a standard deviation in a model file may have. Every quantity
/// of the learning space is a distance in m or a speed in m/s or rad/s, none beyond a few
/// units; a value past 1e6 is garbage, not a fit, and is refused.
pub const MAX_MAGNITUDE: f64 = 1e6;

/// How far the priors may sum from 1 and still be accepted (they are then renormalised).
pub const PRIOR_SUM_TOLERANCE: f64 = 1e-6;

/// How far a covariance may be from symmetric, relative to √(Σ_ii Σ_jj), and still be
/// accepted (it is then symmetrised).
pub const SYMMETRY_TOLERANCE: f64 = 1e-8;

/// How a model was trained. Informative only: nothing reads it back.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingInfo {
    /// Number of demonstrated samples (a mirrored form fits these and as many mirror images).
    pub n_samples: usize,
    /// Number of demonstrations they came from.
    pub n_demos: usize,
    /// K of the fitted mixture.
    pub components: usize,
    /// What `--components` asked for (`3`, `auto`, …).
    pub components_requested: String,
    /// Seed of the EM initialisation.
    pub seed: u64,
    /// Total log-likelihood of the samples under the model (natural log).
    pub log_likelihood: f64,
    /// BIC of the model on the samples.
    pub bic: f64,
    /// Absolute regularisation λ added to each covariance diagonal.
    pub regularisation: f64,
    /// EM iterations of the winning restart.
    pub iterations: usize,
    /// Whether EM met its tolerance.
    pub converged: bool,
    /// Names of the demonstrations used.
    #[serde(default)]
    pub demos: Vec<String>,
    /// The floor on the angular-speed variances applied in EM's M-step, (rad/s)²; 0 for none.
    #[serde(default)]
    pub omega_variance_floor: f64,
    /// The floors on the input variances (d_l, d_f, d_r in m², v_x in (m/s)²) applied in
    /// EM's M-step; empty (older files) or 0 for none.
    #[serde(default)]
    pub input_variance_floor: Vec<f64>,
    /// A spread form's pooling half-width along the path, m
    /// ([`SPREAD_WINDOW_M`](super::spread::SPREAD_WINDOW_M)); absent for the other forms.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spread_window_m: Option<f64>,
}

/// The JSON model file. Build one with [`ModelFile::from_gmm`]; read one with
/// [`ModelFile::load`], which validates it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelFile {
    /// [`MODEL_FORMAT_VERSION`] (or [`LEGACY_FORMAT_VERSION`] for an old file).
    pub format_version: u32,
    /// The learning form; required from version 2 on, absent in version 1 (the paper's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub form: Option<Form>,
    /// Names of the dimensions: [`FEATURE_NAMES`] (split forms) or
    /// [`signed::feature_names`](super::signed::feature_names) of the form's input space
    /// (signed forms: `d_l, d_f, d_r, v_x, omega`, or `1/d_l, 1/d_f, 1/d_r, v_x, omega` for
    /// the proximity forms).
    pub feature_names: Vec<String>,
    /// Indices of the GMR inputs: must be [`INPUT_INDICES`].
    pub input_indices: Vec<usize>,
    /// Indices of the GMR outputs: [`OUTPUT_INDICES`] or `[4]` (signed forms).
    pub output_indices: Vec<usize>,
    /// Mixing weights π_k, K entries summing to 1.
    pub priors: Vec<f64>,
    /// Component means, K × D.
    pub means: Vec<Vec<f64>>,
    /// Component covariances, K × D × D, symmetric positive definite.
    pub covariances: Vec<Vec<Vec<f64>>>,
    /// How the model was trained, if known.
    #[serde(default)]
    pub training: Option<TrainingInfo>,
}

/// A validated mixture of either representation.
enum Checked {
    Split(Gmm),
    Signed(SignedMixture),
}

impl ModelFile {
    /// The model file of a 6-D mixture, as the paper's form.
    pub fn from_gmm(gmm: &Gmm, training: Option<TrainingInfo>) -> Self {
        Self::from_split(gmm, Form::Paper, training)
    }

    /// The model file of a 6-D mixture read as split form `form`.
    pub fn from_split(gmm: &Gmm, form: Form, training: Option<TrainingInfo>) -> Self {
        Self {
            format_version: MODEL_FORMAT_VERSION,
            form: Some(form),
            feature_names: FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
            input_indices: INPUT_INDICES.to_vec(),
            output_indices: OUTPUT_INDICES.to_vec(),
            priors: gmm.priors().to_vec(),
            means: (0..gmm.k()).map(|k| gmm.mean(k).to_vec()).collect(),
            covariances: (0..gmm.k())
                .map(|k| gmm.covariance(k).iter().map(|r| r.to_vec()).collect())
                .collect(),
            training,
        }
    }

    /// The model file of a 5-D signed mixture read as signed form `form`.
    pub fn from_signed(m: &SignedMixture, form: Form, training: Option<TrainingInfo>) -> Self {
        Self {
            format_version: MODEL_FORMAT_VERSION,
            form: Some(form),
            feature_names: super::signed::feature_names(form.inputs())
                .iter()
                .map(|s| s.to_string())
                .collect(),
            input_indices: INPUT_INDICES.to_vec(),
            output_indices: vec![SIGNED_OUTPUT_INDEX],
            priors: m.priors().to_vec(),
            means: (0..m.k()).map(|k| m.mean(k).to_vec()).collect(),
            covariances: (0..m.k())
                .map(|k| m.covariance(k).iter().map(|r| r.to_vec()).collect())
                .collect(),
            training,
        }
    }

    /// The model file of a 6-D spread mixture read as spread form `form`.
    pub fn from_spread(gmm: &Gmm, form: Form, training: Option<TrainingInfo>) -> Self {
        Self {
            feature_names: super::spread::feature_names(form.inputs(), form.spread_scale())
                .iter()
                .map(|s| s.to_string())
                .collect(),
            ..Self::from_split(gmm, form, training)
        }
    }

    /// The form of the file: its `form`, or the paper's for a version-1 file.
    pub fn effective_form(&self) -> Form {
        self.form.unwrap_or(Form::Paper)
    }

    /// The variance model of this file, read as its form or — `reading` — as another form
    /// of the same representation. Errors are (JSON place, message).
    pub fn to_variance_model(
        &self,
        reading: Option<Form>,
    ) -> Result<VarianceModel, (String, String)> {
        let own = self.effective_form();
        let form = match reading {
            Some(r) => own.read_as(r).map_err(|m| ("form".to_string(), m))?,
            None => own,
        };
        let built = match self.checked()? {
            Checked::Split(g) if form.representation() == Representation::Spread => {
                VarianceModel::spread(&g, form)
            }
            Checked::Split(g) => VarianceModel::split(&g, form),
            Checked::Signed(m) => VarianceModel::signed(&m, form),
        };
        built.map_err(|e| match e {
            LearningError::NotPositiveDefinite { component } => (
                format!("covariances[{component}]"),
                "the input block of the matrix is not positive definite".to_string(),
            ),
            other => (String::new(), other.to_string()),
        })
    }

    /// Reads and validates a model file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, InputError> {
        let path = path.as_ref();
        let text = crate::error::read_text(path, "model")?;
        Self::parse(&text, path)
    }

    /// Parses and validates model JSON; `path` only names the file in errors.
    pub fn parse(text: &str, path: impl AsRef<Path>) -> Result<Self, InputError> {
        let path = path.as_ref();
        let model: ModelFile = serde_json::from_str(text).map_err(|e| {
            InputError::at(
                path,
                format!("line {}, column {}", e.line(), e.column()),
                e.to_string(),
            )
        })?;
        model.validate(path)?;
        Ok(model)
    }

    /// Checks everything [`ModelFile::load`] checks; `path` only names the file in errors.
    pub fn validate(&self, path: impl AsRef<Path>) -> Result<(), InputError> {
        self.checked()
            .map(|_| ())
            .map_err(|(place, message)| InputError::at(path.as_ref(), place, message))
    }

    /// The 6-D mixture of a split-form file (validated; priors renormalised, covariances
    /// symmetrised). A signed-form file is an error.
    pub fn to_gmm(&self) -> Result<Gmm, LearningError> {
        match self.checked() {
            Ok(Checked::Split(g)) => Ok(g),
            Ok(Checked::Signed(_)) => Err(LearningError::InvalidParameter(format!(
                "form: a `{}` model holds a 5-D signed mixture, not a 6-D one",
                self.effective_form()
            ))),
            Err((place, message)) => Err(LearningError::InvalidParameter(format!(
                "{place}: {message}"
            ))),
        }
    }

    /// The 5-D mixture of a signed-form file (validated). A split-form file is an error.
    pub fn to_signed(&self) -> Result<SignedMixture, LearningError> {
        match self.checked() {
            Ok(Checked::Signed(m)) => Ok(m),
            Ok(Checked::Split(_)) => Err(LearningError::InvalidParameter(format!(
                "form: a `{}` model holds a 6-D split mixture, not a 5-D one",
                self.effective_form()
            ))),
            Err((place, message)) => Err(LearningError::InvalidParameter(format!(
                "{place}: {message}"
            ))),
        }
    }

    /// Writes the file atomically (temp file, then rename), after validating it: an invalid
    /// model never replaces an existing file.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), LearningError> {
        let path = path.as_ref();
        self.validate(path)?;
        let json = serde_json::to_string_pretty(self).map_err(|e| LearningError::Io {
            path: path.to_path_buf(),
            source: e.into(),
        })?;
        write_atomically(path, json.as_bytes()).map_err(|source| LearningError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    fn checked(&self) -> Result<Checked, (String, String)> {
        let err = |place: &str, msg: String| Err((place.to_string(), msg));
        let form = match (self.format_version, self.form) {
            (LEGACY_FORMAT_VERSION, None) => Form::Paper,
            (LEGACY_FORMAT_VERSION, Some(f)) => {
                return err(
                    "form",
                    format!(
                        "a version-1 file has no form (it is always the paper's), got `{f}`; \
                         write format_version {MODEL_FORMAT_VERSION} to name a form"
                    ),
                );
            }
            (MODEL_FORMAT_VERSION, Some(f)) => f,
            (MODEL_FORMAT_VERSION, None) => {
                return err(
                    "form",
                    format!("version {MODEL_FORMAT_VERSION} needs a form"),
                );
            }
            (v, _) => {
                return err(
                    "format_version",
                    format!(
                        "version {v} is not supported (this build reads versions \
                         {LEGACY_FORMAT_VERSION} and {MODEL_FORMAT_VERSION})"
                    ),
                );
            }
        };
        let signed = form.representation() == Representation::Signed;
        let signed_names = super::signed::feature_names(form.inputs());
        let spread_names = super::spread::feature_names(form.inputs(), form.spread_scale());
        let (names, outputs, dim): (&[&str], &[usize], usize) = match form.representation() {
            Representation::Signed => (&signed_names, &[SIGNED_OUTPUT_INDEX], SIGNED_DIM),
            Representation::Split => (&FEATURE_NAMES, &OUTPUT_INDICES, DIM),
            Representation::Spread => (&spread_names, &OUTPUT_INDICES, DIM),
        };
        if self.feature_names != names {
            return err(
                "feature_names",
                format!(
                    "a `{form}` model expects {names:?}, got {:?}",
                    self.feature_names
                ),
            );
        }
        if self.input_indices != INPUT_INDICES {
            return err(
                "input_indices",
                format!("expected {INPUT_INDICES:?}, got {:?}", self.input_indices),
            );
        }
        if self.output_indices != outputs {
            return err(
                "output_indices",
                format!(
                    "a `{form}` model expects {outputs:?}, got {:?}",
                    self.output_indices
                ),
            );
        }
        let k = self.priors.len();
        if k == 0 {
            return err("priors", "expected at least one component".into());
        }
        if self.means.len() != k {
            return err(
                "means",
                format!(
                    "expected {k} means (one per prior), got {}",
                    self.means.len()
                ),
            );
        }
        if self.covariances.len() != k {
            return err(
                "covariances",
                format!(
                    "expected {k} covariance matrices (one per prior), got {}",
                    self.covariances.len()
                ),
            );
        }
        for (i, p) in self.priors.iter().enumerate() {
            if !p.is_finite() || *p < 0.0 {
                return err(
                    &format!("priors[{i}]"),
                    format!("a prior must be a finite number ≥ 0, got {p}"),
                );
            }
        }
        let sum: f64 = self.priors.iter().sum();
        if (sum - 1.0).abs() > PRIOR_SUM_TOLERANCE {
            return err("priors", format!("the priors sum to {sum}, not 1"));
        }
        for (i, m) in self.means.iter().enumerate() {
            if m.len() != dim {
                return err(
                    &format!("means[{i}]"),
                    format!("expected {dim} numbers, got {}", m.len()),
                );
            }
            if let Some(j) = m.iter().position(|v| !v.is_finite()) {
                return err(
                    &format!("means[{i}][{j}]"),
                    format!("{} is not finite", m[j]),
                );
            }
            if let Some(j) = m.iter().position(|v| v.abs() > MAX_MAGNITUDE) {
                return err(
                    &format!("means[{i}][{j}]"),
                    format!("{} is beyond ±{MAX_MAGNITUDE:e}: not a fitted mean", m[j]),
                );
            }
        }
        let mut covariances: Vec<Vec<Vec<f64>>> = Vec::with_capacity(k);
        for (i, c) in self.covariances.iter().enumerate() {
            let place = format!("covariances[{i}]");
            if c.len() != dim {
                return err(
                    &place,
                    format!("expected a {dim}×{dim} matrix, got {} rows", c.len()),
                );
            }
            for (r, row) in c.iter().enumerate() {
                if row.len() != dim {
                    return err(
                        &format!("{place}[{r}]"),
                        format!("expected {dim} numbers, got {}", row.len()),
                    );
                }
                if let Some(j) = row.iter().position(|v| !v.is_finite()) {
                    return err(
                        &format!("{place}[{r}][{j}]"),
                        format!("{} is not finite", row[j]),
                    );
                }
            }
            let mut m = vec![vec![0.0; dim]; dim];
            for r in 0..dim {
                if c[r][r] <= 0.0 {
                    return err(
                        &format!("{place}[{r}][{r}]"),
                        format!("a variance must be positive, got {}", c[r][r]),
                    );
                }
                if c[r][r].sqrt() > MAX_MAGNITUDE {
                    return err(
                        &format!("{place}[{r}][{r}]"),
                        format!(
                            "a variance of {} (a standard deviation beyond {MAX_MAGNITUDE:e}) \
                             is not a fitted variance",
                            c[r][r]
                        ),
                    );
                }
                for s in 0..dim {
                    let scale = (c[r][r] * c[s][s]).sqrt();
                    if (c[r][s] - c[s][r]).abs() > SYMMETRY_TOLERANCE * scale {
                        return err(
                            &format!("{place}[{r}][{s}]"),
                            format!(
                                "the matrix is not symmetric: [{r}][{s}] = {} but [{s}][{r}] = {}",
                                c[r][s], c[s][r]
                            ),
                        );
                    }
                    m[r][s] = 0.5 * (c[r][s] + c[s][r]);
                }
            }
            covariances.push(m);
        }
        let priors: Vec<f64> = self.priors.iter().map(|p| p / sum).collect();
        let pd = |e: LearningError| match e {
            LearningError::NotPositiveDefinite { component } => (
                format!("covariances[{component}]"),
                "the matrix is not positive definite".to_string(),
            ),
            other => ("".to_string(), other.to_string()),
        };
        if signed {
            let (means, covs) = fixed(&self.means, &covariances);
            SignedMixture::new(priors, means, covs)
                .map(Checked::Signed)
                .map_err(pd)
        } else {
            let (means, covs) = fixed(&self.means, &covariances);
            Gmm::new(priors, means, covs)
                .map(Checked::Split)
                .map_err(pd)
        }
    }
}

/// The file's means and covariances as fixed-size `D`-dimensional arrays (their sizes were
/// checked against the form's dimension before).
#[allow(clippy::type_complexity)]
fn fixed<const D: usize>(
    means: &[Vec<f64>],
    covariances: &[Vec<Vec<f64>>],
) -> (Vec<[f64; D]>, Vec<[[f64; D]; D]>) {
    let means = means
        .iter()
        .map(|m| std::array::from_fn(|j| m[j]))
        .collect();
    let covs = covariances
        .iter()
        .map(|c| std::array::from_fn(|r| std::array::from_fn(|s| c[r][s])))
        .collect();
    (means, covs)
}
