//! The model file: a fitted mixture as JSON, from `blendchair train` to the controller.
//!
//! # Format (version 1)
//!
//! ```json
//! {
//!   "format_version": 1,
//!   "feature_names": ["d_l", "d_f", "d_r", "v_x", "omega_l", "omega_r"],
//!   "input_indices": [0, 1, 2, 3],
//!   "output_indices": [4, 5],
//!   "priors": [0.4, 0.35, 0.25],
//!   "means": [[d_l, d_f, d_r, v_x, omega_l, omega_r], ...],
//!   "covariances": [[[6 numbers], ... 6 rows], ... K matrices],
//!   "training": { "n_samples": 8640, "n_demos": 24, "components": 3, "seed": 0, ... }
//! }
//! ```
//!
//! `priors` has K entries, `means` is K×6 and `covariances` K×6×6, all in the column order of
//! `feature_names` (which must be exactly the one above, with inputs 0–3 and outputs 4–5).
//! `training` (see [`TrainingInfo`]) is informative and may be absent. [`ModelFile::load`]
//! refuses, with the file and the JSON place: malformed JSON, wrong shapes, NaN or infinite
//! numbers, non-symmetric or non-positive-definite covariances, negative priors or priors
//! that do not sum to 1 (within [`PRIOR_SUM_TOLERANCE`]), and any other feature layout.
//!
//! # Using a model from Python
//!
//! The file loads directly into the [`gmr`](https://github.com/AlexanderFabisch/gmr) package:
//!
//! ```python
//! import json
//! import numpy as np
//! from gmr import GMM
//!
//! m = json.load(open("assets/model.json"))
//! gmm = GMM(n_components=len(m["priors"]), priors=np.array(m["priors"]),
//!           means=np.array(m["means"]), covariances=np.array(m["covariances"]))
//! cond = gmm.condition([0, 1, 2, 3], np.array([d_l, d_f, d_r, v_x]))
//! mean = cond.priors @ cond.means                                   # Eq. 7, ξ̂
//! cov = np.einsum("k,kij->ij", cond.priors, cond.covariances)       # Eq. 7, Σ̂ (paper)
//! sigma_l, sigma_r = np.sqrt(np.diag(cov))
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::gmm::Gmm;
use super::{DIM, FEATURE_NAMES, INPUT_INDICES, LearningError, OUTPUT_INDICES};
use crate::error::{InputError, write_atomically};

/// The version of the model format this code writes and reads.
pub const MODEL_FORMAT_VERSION: u32 = 1;

/// How far the priors may sum from 1 and still be accepted (they are then renormalised).
pub const PRIOR_SUM_TOLERANCE: f64 = 1e-6;

/// How far a covariance may be from symmetric, relative to √(Σ_ii Σ_jj), and still be
/// accepted (it is then symmetrised).
pub const SYMMETRY_TOLERANCE: f64 = 1e-8;

/// How a model was trained. Informative only: nothing reads it back.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingInfo {
    /// Number of 6-D samples fitted.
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
}

/// The JSON model file. Build one with [`ModelFile::from_gmm`]; read one with
/// [`ModelFile::load`], which validates it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelFile {
    /// [`MODEL_FORMAT_VERSION`].
    pub format_version: u32,
    /// Names of the six dimensions: must be [`FEATURE_NAMES`].
    pub feature_names: Vec<String>,
    /// Indices of the GMR inputs: must be [`INPUT_INDICES`].
    pub input_indices: Vec<usize>,
    /// Indices of the GMR outputs: must be [`OUTPUT_INDICES`].
    pub output_indices: Vec<usize>,
    /// Mixing weights π_k, K entries summing to 1.
    pub priors: Vec<f64>,
    /// Component means, K × 6.
    pub means: Vec<Vec<f64>>,
    /// Component covariances, K × 6 × 6, symmetric positive definite.
    pub covariances: Vec<Vec<Vec<f64>>>,
    /// How the model was trained, if known.
    #[serde(default)]
    pub training: Option<TrainingInfo>,
}

impl ModelFile {
    /// The model file of a mixture.
    pub fn from_gmm(gmm: &Gmm, training: Option<TrainingInfo>) -> Self {
        Self {
            format_version: MODEL_FORMAT_VERSION,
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

    /// Reads and validates a model file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, InputError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| InputError::new(path, format!("cannot read model file: {e}")))?;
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
        self.to_gmm_checked()
            .map(|_| ())
            .map_err(|(place, message)| InputError::at(path.as_ref(), place, message))
    }

    /// The mixture this file describes (validated; priors renormalised, covariances
    /// symmetrised).
    pub fn to_gmm(&self) -> Result<Gmm, LearningError> {
        self.to_gmm_checked().map_err(|(place, message)| {
            LearningError::InvalidParameter(format!("{place}: {message}"))
        })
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

    fn to_gmm_checked(&self) -> Result<Gmm, (String, String)> {
        let err = |place: &str, msg: String| Err((place.to_string(), msg));
        if self.format_version != MODEL_FORMAT_VERSION {
            return err(
                "format_version",
                format!(
                    "version {} is not supported (this build reads version {MODEL_FORMAT_VERSION})",
                    self.format_version
                ),
            );
        }
        if self.feature_names != FEATURE_NAMES {
            return err(
                "feature_names",
                format!("expected {FEATURE_NAMES:?}, got {:?}", self.feature_names),
            );
        }
        if self.input_indices != INPUT_INDICES {
            return err(
                "input_indices",
                format!("expected {INPUT_INDICES:?}, got {:?}", self.input_indices),
            );
        }
        if self.output_indices != OUTPUT_INDICES {
            return err(
                "output_indices",
                format!("expected {OUTPUT_INDICES:?}, got {:?}", self.output_indices),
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
        let mut means = Vec::with_capacity(k);
        for (i, m) in self.means.iter().enumerate() {
            if m.len() != DIM {
                return err(
                    &format!("means[{i}]"),
                    format!("expected {DIM} numbers, got {}", m.len()),
                );
            }
            if let Some(j) = m.iter().position(|v| !v.is_finite()) {
                return err(
                    &format!("means[{i}][{j}]"),
                    format!("{} is not finite", m[j]),
                );
            }
            means.push(std::array::from_fn(|j| m[j]));
        }
        let mut covariances = Vec::with_capacity(k);
        for (i, c) in self.covariances.iter().enumerate() {
            let place = format!("covariances[{i}]");
            if c.len() != DIM {
                return err(
                    &place,
                    format!("expected a {DIM}×{DIM} matrix, got {} rows", c.len()),
                );
            }
            for (r, row) in c.iter().enumerate() {
                if row.len() != DIM {
                    return err(
                        &format!("{place}[{r}]"),
                        format!("expected {DIM} numbers, got {}", row.len()),
                    );
                }
                if let Some(j) = row.iter().position(|v| !v.is_finite()) {
                    return err(
                        &format!("{place}[{r}][{j}]"),
                        format!("{} is not finite", row[j]),
                    );
                }
            }
            let mut m = [[0.0; DIM]; DIM];
            for r in 0..DIM {
                if c[r][r] <= 0.0 {
                    return err(
                        &format!("{place}[{r}][{r}]"),
                        format!("a variance must be positive, got {}", c[r][r]),
                    );
                }
                for s in 0..DIM {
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
        let priors = self.priors.iter().map(|p| p / sum).collect();
        Gmm::new(priors, means, covariances).map_err(|e| match e {
            LearningError::NotPositiveDefinite { component } => (
                format!("covariances[{component}]"),
                "the matrix is not positive definite".to_string(),
            ),
            other => ("".to_string(), other.to_string()),
        })
    }
}
