//! The one type the controller queries for the learned σ: [`VarianceModel`], over every
//! learning form ([`crate::learning::form`]).
//!
//! A split form (paper, total-variance, floored-*) is a [`Gmr`] over the 6-D mixture; a
//! signed form (signed, signed-semi) a [`SignedGmr`] over the 5-D one, a spread form a
//! [`SpreadGmr`] over the 6-D mixture of the one-sided spreads. Each answers
//! [`VarianceModel::sigma`] — (σ_l, σ_r) for inputs (d_l, d_f, d_r, v_x) — without
//! allocating, every control tick, and [`VarianceModel::query`] adds the conditional means of
//! (ω_l, ω_r). [`VarianceModel::omega_log_density`] is the predictive density of the signed
//! ω that cross-validation scores.
//!
//! Load one with [`crate::learning::load_model`] (a model file, read as its `form` or as an
//! override of the same representation).

use super::LearningError;
use super::form::{Form, Representation};
use super::gmm::Gmm;
use super::gmr::{Gmr, GmrOutput};
use super::signed::{SignedGmr, SignedMixture, reading_of};
use super::spread::SpreadGmr;

/// The learned variance model the variance blender queries.
#[derive(Debug, Clone, PartialEq)]
pub enum VarianceModel {
    /// A split form: GMR of (ω_l, ω_r) on the inputs.
    Split {
        /// The regression (its covariance mode is the form's).
        gmr: Gmr,
        /// The form.
        form: Form,
    },
    /// A signed form: GMR of ω on the inputs, σ as one-sided spreads.
    Signed {
        /// The regression (its reading is the form's).
        gmr: SignedGmr,
        /// The form.
        form: Form,
    },
    /// A spread form: GMR of the one-sided spreads (s_l, s_r) on the inputs.
    Spread {
        /// The regression.
        gmr: SpreadGmr,
        /// The form.
        form: Form,
    },
}

impl VarianceModel {
    /// A split-form model of a 6-D mixture; `form` must be a split form.
    pub fn split(gmm: &Gmm, form: Form) -> Result<Self, LearningError> {
        let mode = form.covariance_mode().ok_or_else(|| {
            LearningError::InvalidParameter(format!("`{form}` is not a split form"))
        })?;
        Ok(VarianceModel::Split {
            gmr: Gmr::new(gmm, mode)?,
            form,
        })
    }

    /// A signed-form model of a 5-D mixture; `form` must be a signed form.
    pub fn signed(mixture: &SignedMixture, form: Form) -> Result<Self, LearningError> {
        let reading = reading_of(form).ok_or_else(|| {
            LearningError::InvalidParameter(format!("`{form}` is not a signed form"))
        })?;
        Ok(VarianceModel::Signed {
            gmr: SignedGmr::with_inputs(mixture, reading, form.inputs())?,
            form,
        })
    }

    /// A spread-form model of a 6-D spread mixture; `form` must be a spread form.
    pub fn spread(gmm: &Gmm, form: Form) -> Result<Self, LearningError> {
        if form.spread_fit().is_none() {
            return Err(LearningError::InvalidParameter(format!(
                "`{form}` is not a spread form"
            )));
        }
        Ok(VarianceModel::Spread {
            gmr: SpreadGmr::new(gmm, form.inputs(), form.mirrored(), form.spread_scale())?,
            form,
        })
    }

    /// The form this model is read as.
    pub fn form(&self) -> Form {
        match self {
            VarianceModel::Split { form, .. }
            | VarianceModel::Signed { form, .. }
            | VarianceModel::Spread { form, .. } => *form,
        }
    }

    /// The space of its mixture.
    pub fn representation(&self) -> Representation {
        self.form().representation()
    }

    /// Number of mixture components used.
    pub fn k(&self) -> usize {
        match self {
            VarianceModel::Split { gmr, .. } => gmr.k(),
            VarianceModel::Signed { gmr, .. } => gmr.k(),
            VarianceModel::Spread { gmr, .. } => gmr.k(),
        }
    }

    /// (σ_l, σ_r), rad/s, for inputs (d_l, d_f, d_r, v_x). Allocation-free.
    #[inline]
    pub fn sigma(&self, input: [f32; 4]) -> [f32; 2] {
        self.query(input).sigma
    }

    /// Conditional means of (ω_l, ω_r) and (σ_l, σ_r) for inputs (d_l, d_f, d_r, v_x).
    /// Allocation-free. For a signed form the means are E[max(ω, 0)] and E[max(−ω, 0)].
    #[inline]
    pub fn query(&self, input: [f32; 4]) -> GmrOutput {
        match self {
            VarianceModel::Split { gmr, .. } => gmr.query(input),
            VarianceModel::Signed { gmr, .. } => gmr.query(input),
            VarianceModel::Spread { gmr, .. } => gmr.query(input),
        }
    }

    /// [`VarianceModel::query`] for a batch of inputs.
    pub fn query_batch(&self, inputs: &[[f32; 4]]) -> Vec<GmrOutput> {
        inputs.iter().map(|i| self.query(*i)).collect()
    }

    /// ln p(ω | x) of the signed angular speed: for a signed form the conditional mixture,
    /// for a split form the Gaussian its reading reports, projected onto ω_l − ω_r (see
    /// [`Gmr::omega_log_density`]), for a spread form the split normal of its σ (see
    /// [`SpreadGmr::log_density`]).
    pub fn omega_log_density(&self, x: [f64; 4], omega: f64) -> f64 {
        match self {
            VarianceModel::Split { gmr, .. } => gmr.omega_log_density(x, omega, false),
            VarianceModel::Signed { gmr, .. } => gmr.log_density(x, omega),
            VarianceModel::Spread { gmr, .. } => gmr.log_density(x, omega),
        }
    }
}

impl std::fmt::Display for VarianceModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}-component `{}` model", self.k(), self.form())
    }
}
