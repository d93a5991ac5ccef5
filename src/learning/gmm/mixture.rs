//! The fitted mixture: [`Gmm`] with its parameters, each component prepared for density
//! evaluation (inverse Cholesky factor, log-weight), and its log-likelihood.

use nalgebra::{Matrix6, Vector6};

use super::{DIM, FitReport, LN_2PI, Sample, TRI};
use crate::learning::LearningError;

/// A Gaussian mixture over the 6-D learning space.
#[derive(Debug, Clone, PartialEq)]
pub struct Gmm {
    priors: Vec<f64>,
    means: Vec<Vector6<f64>>,
    covariances: Vec<Matrix6<f64>>,
    prepared: Vec<Prepared>,
    report: Option<FitReport>,
}

/// A component ready for density evaluation: log(π_k) − ½·D·ln 2π − ½·ln|Σ_k| and the
/// inverse of the Cholesky factor L of Σ_k (packed lower triangle, row by row), so the
/// Mahalanobis distance is ‖L⁻¹(x − μ)‖².
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Prepared {
    /// The mean μ_k.
    pub(super) mean: Sample,
    /// L⁻¹, packed lower triangle, row by row.
    pub(super) linv: [f64; TRI],
    /// L⁻¹ μ, so that L⁻¹(x − μ) = L⁻¹x − L⁻¹μ needs no subtraction per dimension.
    pub(super) offset: Sample,
    /// log(π_k) − ½·D·ln 2π − ½·ln|Σ_k|.
    pub(super) log_weight: f64,
}

impl Prepared {
    /// Prepares a component; `None` if its covariance is not positive definite or a value
    /// is not finite.
    pub(super) fn new(prior: f64, mean: &Vector6<f64>, cov: &Matrix6<f64>) -> Option<Self> {
        let chol = nalgebra::Cholesky::new(*cov)?;
        let l = chol.l();
        let linv = l.solve_lower_triangular(&Matrix6::identity())?;
        let mut packed = [0.0; TRI];
        let mut n = 0;
        let mut log_det_half = 0.0;
        for r in 0..DIM {
            log_det_half += l[(r, r)].ln();
            for c in 0..=r {
                packed[n] = linv[(r, c)];
                n += 1;
            }
        }
        let log_weight = prior.ln() - 0.5 * DIM as f64 * LN_2PI - log_det_half;
        if (!log_weight.is_finite() && prior > 0.0) || packed.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let offset = (linv * mean).into();
        Some(Self {
            mean: (*mean).into(),
            linv: packed,
            offset,
            log_weight,
        })
    }

    /// log(π_k · N(x; μ_k, Σ_k)), with `d` set to x − μ_k.
    #[inline(always)]
    fn log_density(&self, x: &Sample, d: &mut Sample) -> f64 {
        for j in 0..DIM {
            d[j] = x[j] - self.mean[j];
        }
        self.log_weight - 0.5 * mahalanobis(&self.linv, d)
    }
}

/// ‖L⁻¹ d‖² for a packed lower-triangular L⁻¹.
#[inline(always)]
fn mahalanobis(linv: &[f64; TRI], d: &Sample) -> f64 {
    let mut sum = 0.0;
    let mut n = 0;
    for r in 0..DIM {
        let mut z = 0.0;
        for dc in d.iter().take(r + 1) {
            z += linv[n] * dc;
            n += 1;
        }
        sum += z * z;
    }
    sum
}

impl Gmm {
    /// A mixture from its parameters. Priors must be non-negative and sum to 1 (within 1e-6;
    /// they are renormalised), every value finite and every covariance symmetric positive
    /// definite.
    pub fn new(
        priors: Vec<f64>,
        means: Vec<Sample>,
        covariances: Vec<[[f64; DIM]; DIM]>,
    ) -> Result<Self, LearningError> {
        let k = priors.len();
        if k == 0 || means.len() != k || covariances.len() != k {
            return Err(LearningError::InvalidParameter(format!(
                "a mixture needs K ≥ 1 priors, means and covariances alike (got {}, {}, {})",
                k,
                means.len(),
                covariances.len()
            )));
        }
        if priors.iter().any(|p| !p.is_finite() || *p < 0.0) {
            return Err(LearningError::InvalidParameter(
                "priors must be finite and non-negative".into(),
            ));
        }
        let sum: f64 = priors.iter().sum();
        if (sum - 1.0).abs() > 1e-6 {
            return Err(LearningError::InvalidParameter(format!(
                "priors sum to {sum}, not 1"
            )));
        }
        let priors = priors.iter().map(|p| p / sum).collect();
        let means: Vec<Vector6<f64>> = means.iter().map(|m| Vector6::from(*m)).collect();
        let covariances: Vec<Matrix6<f64>> = covariances
            .iter()
            .map(|c| Matrix6::from_fn(|r, col| c[r][col]))
            .collect();
        if means.iter().any(|m| m.iter().any(|v| !v.is_finite()))
            || covariances.iter().any(|c| c.iter().any(|v| !v.is_finite()))
        {
            return Err(LearningError::InvalidParameter(
                "means and covariances must be finite".into(),
            ));
        }
        Self::from_parts(priors, means, covariances, None)
    }

    /// A mixture from checked parameters and the report of the fit that produced it.
    pub(super) fn from_parts(
        priors: Vec<f64>,
        means: Vec<Vector6<f64>>,
        covariances: Vec<Matrix6<f64>>,
        report: Option<FitReport>,
    ) -> Result<Self, LearningError> {
        let mut prepared = Vec::with_capacity(priors.len());
        for (k, ((p, m), c)) in priors.iter().zip(&means).zip(&covariances).enumerate() {
            if (c - c.transpose()).abs().max()
                > 1e-9 * c.diagonal().abs().max().max(f64::MIN_POSITIVE)
            {
                return Err(LearningError::InvalidParameter(format!(
                    "the covariance of component {k} is not symmetric"
                )));
            }
            prepared.push(
                Prepared::new(*p, m, c)
                    .ok_or(LearningError::NotPositiveDefinite { component: k })?,
            );
        }
        Ok(Self {
            priors,
            means,
            covariances,
            prepared,
            report,
        })
    }

    /// Number of components K.
    pub fn k(&self) -> usize {
        self.priors.len()
    }

    /// The mixing weights π_k (they sum to 1).
    pub fn priors(&self) -> &[f64] {
        &self.priors
    }

    /// The mean of component `k`.
    pub fn mean(&self, k: usize) -> Sample {
        self.means[k].into()
    }

    /// The covariance of component `k`, row by row.
    pub fn covariance(&self, k: usize) -> [[f64; DIM]; DIM] {
        let c = &self.covariances[k];
        std::array::from_fn(|r| std::array::from_fn(|col| c[(r, col)]))
    }

    pub(crate) fn covariance_matrix(&self, k: usize) -> &Matrix6<f64> {
        &self.covariances[k]
    }

    /// The report of the fit that produced this mixture; `None` for a mixture built from
    /// parameters (e.g. loaded from a model file).
    pub fn fit_report(&self) -> Option<&FitReport> {
        self.report.as_ref()
    }

    /// Total log-likelihood Σᵢ ln p(xᵢ) of `samples` (natural log).
    pub fn log_likelihood(&self, samples: &[Sample]) -> f64 {
        let mut lp = vec![0.0; self.k()];
        let mut d = [0.0; DIM];
        samples
            .iter()
            .map(|x| {
                for (l, c) in lp.iter_mut().zip(&self.prepared) {
                    *l = c.log_density(x, &mut d);
                }
                log_sum_exp(&lp)
            })
            .sum()
    }
}

/// ln Σ exp(vᵢ), stable for large or very negative values; −∞ for an empty or all −∞ slice.
pub(super) fn log_sum_exp(v: &[f64]) -> f64 {
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if max == f64::NEG_INFINITY {
        return max;
    }
    max + v.iter().map(|x| (x - max).exp()).sum::<f64>().ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_sum_exp_is_stable() {
        assert_eq!(
            log_sum_exp(&[f64::NEG_INFINITY, f64::NEG_INFINITY]),
            f64::NEG_INFINITY
        );
        let v = log_sum_exp(&[-1000.0, -1000.0]);
        assert!((v - (-1000.0 + 2f64.ln())).abs() < 1e-12);
        assert!((log_sum_exp(&[800.0, 0.0]) - 800.0).abs() < 1e-12);
    }

    #[test]
    fn single_gaussian_density_matches_closed_form() {
        // A diagonal Gaussian: ln N(x) = −½ Σ (x_j − μ_j)²/σ_j² − ½ Σ ln(2π σ_j²).
        let var = [0.5, 1.0, 2.0, 0.1, 0.2, 0.3];
        let cov =
            std::array::from_fn(|r| std::array::from_fn(|c| if r == c { var[r] } else { 0.0 }));
        let g = Gmm::new(vec![1.0], vec![[0.0; 6]], vec![cov]).unwrap();
        let x = [1.0, -1.0, 0.5, 0.2, 0.0, 0.1];
        let expected: f64 = (0..6)
            .map(|j| -0.5 * x[j] * x[j] / var[j] - 0.5 * (LN_2PI + var[j].ln()))
            .sum();
        assert!((g.log_likelihood(&[x]) - expected).abs() < 1e-12);
        assert_eq!(g.n_parameters(), 27);
        assert!((g.bic(&[x, x]) - (-4.0 * expected + 27.0 * 2f64.ln())).abs() < 1e-9);
    }
}
