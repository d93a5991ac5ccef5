//! Model selection: the parameter count and the Bayesian information criterion of a
//! mixture, and [`fit_auto_k`], which picks K by BIC.

use super::{DIM, EmParams, Gmm, Sample, TRI, fit};
use crate::learning::LearningError;

impl Gmm {
    /// Number of free parameters: K − 1 priors, K·D means and K·D(D+1)/2 covariance entries.
    pub fn n_parameters(&self) -> usize {
        n_parameters(self.k())
    }

    /// Bayesian information criterion −2 ln L + p ln n on `samples` (lower is better).
    pub fn bic(&self, samples: &[Sample]) -> f64 {
        -2.0 * self.log_likelihood(samples)
            + self.n_parameters() as f64 * (samples.len() as f64).ln()
    }
}

/// Number of free parameters of a K-component mixture.
fn n_parameters(k: usize) -> usize {
    k - 1 + k * DIM + k * TRI
}

/// Fits a mixture for every K in `k_range` and returns the one with the lowest BIC, with
/// `(K, BIC)` for every K tried. K values beyond the number of distinct samples are skipped.
pub fn fit_auto_k(
    samples: &[Sample],
    k_range: std::ops::RangeInclusive<usize>,
    params: &EmParams,
) -> Result<(Gmm, Vec<(usize, f64)>), LearningError> {
    let mut best: Option<(Gmm, f64)> = None;
    let mut scores = Vec::new();
    for k in k_range {
        let gmm = fit(
            samples,
            &EmParams {
                components: k,
                ..params.clone()
            },
        )?;
        // Fewer distinct points than k: K was capped, and larger K would be capped alike.
        let capped = gmm.k() < k;
        if !(capped && scores.iter().any(|(kk, _)| *kk == gmm.k())) {
            let bic = gmm.bic(samples);
            scores.push((gmm.k(), bic));
            if best.as_ref().is_none_or(|(_, b)| bic < *b) {
                best = Some((gmm, bic));
            }
        }
        if capped {
            break;
        }
    }
    let (gmm, _) =
        best.ok_or_else(|| LearningError::InvalidParameter("the range of K is empty".into()))?;
    Ok((gmm, scores))
}
