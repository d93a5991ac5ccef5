//! The signed-ω forms ([`Form::Signed`], [`Form::SignedSemi`]): a 5-D GMM on
//! (d_l, d_f, d_r, v_x, ω), Gaussian mixture regression of ω on the inputs, and σ_l, σ_r read
//! as one-sided spreads of the resulting 1-D conditional mixture.
//!
//! **Why.** In the paper's 6-D space every sample lies on ω_l = 0 or ω_r = 0 (see
//! [`crate::learning::form`]); with the signed angular speed ω = ω_l − ω_r the outputs fill a
//! line, there is no plane to collapse onto, and EM spends its components on how the spread
//! of ω changes with the inputs.
//!
//! **Fit.** The 5-D samples are fitted with the crate's 6-D EM ([`gmm::fit`]) after
//! appending a constant sixth coordinate 0 ([`embed`]). That coordinate has zero variance,
//! zero covariance with everything and the same mean in every component, so each component's
//! density carries the same factor N(0; 0, λ) there: the responsibilities — and therefore
//! every EM step — are exactly those of a 5-D EM; [`SignedMixture::from_embedded`] drops the
//! coordinate again. (The only trace is the regularisation λ, which is relative to the mean
//! per-dimension variance: with a sixth, constant dimension it is 5/6 of the 5-D value.) The
//! variance of ω is floored at [`OMEGA_RESOLUTION`](super::form::OMEGA_RESOLUTION)² in the M-step, and BIC is computed in
//! 5-D ([`SignedMixture::bic`]).
//!
//! **Regression.** For component k with blocks μᴵ, μ_ω, Σᴵ, Σ_ωᴵ, Σ_ω:
//! m_k(x) = μ_ω + Σ_ωᴵ Σᴵ⁻¹ (x − μᴵ), s_k² = Σ_ω − Σ_ωᴵ Σᴵ⁻¹ Σᴵ_ω and
//! h_k(x) ∝ π_k N(x; μᴵ, Σᴵ) (Eqs. 5–6 with a 1-D output), so that
//! p(ω | x) = Σ_k h_k N(ω; m_k, s_k²).
//!
//! **σ_l, σ_r.** Two readings of that mixture, both in closed form through the moments of
//! a Gaussian's positive part: for X ~ N(μ, s²) and α = μ/s,
//! E[X⁺] = μ Φ(α) + s φ(α) and E[(X⁺)²] = (μ² + s²) Φ(α) + μ s φ(α).
//!
//! - [`SignedReading::Rectified`] ([`Form::Signed`]): σ_l = std(max(ω, 0)) and
//!   σ_r = std(max(−ω, 0)) under p(ω | x) — the paper's own definition (σ_l is the standard
//!   deviation of ω_l = max(ω, 0), Sec. III-A, III-C), computed from a model that does not
//!   degenerate. Where the demonstrations never turn right, σ_r → 0, as the paper intends.
//! - [`SignedReading::SemiDeviation`] ([`Form::SignedSemi`]): with the conditional mean
//!   m = Σ h_k m_k, σ_l² = 2 E[((ω − m)⁺)²] and σ_r² = 2 E[((m − ω)⁺)²] — the upper and lower
//!   semi-deviations, scaled so that a symmetric p(ω | x) gives σ_l = σ_r = its standard
//!   deviation (and σ_l² + σ_r² = 2 Var always). It measures the spread on each side of the
//!   typical command, not of each turning direction: a range shifted away from a wall but
//!   symmetric about its own centre gives σ_l = σ_r.
//!
//! **K.** Within one component the conditional variance s_k² does not depend on x (it is a
//! Schur complement): σ changes with the inputs only through the weights h_k(x), i.e. only
//! where components of different spread take over from each other. K must therefore be
//! large enough to tile the input space where the spread changes; on the synthetic
//! demonstrations (two speed classes) K = 3 spends its components on the speed classes and
//! gives a flat σ along the clearance, while K = 8 recovers the true ratio. Which K is used
//! is decided like every other choice, by cross-validation (`blendchair cv`).
//!
//! Φ is computed with `libm::erfc` (Φ(z) = ½ erfc(−z/√2)), which is accurate in both tails;
//! std has no erf.
//!
//! A query makes three passes over the components (the largest log-weight, then the sums,
//! then — for the semi-deviations — the spreads about the mean), recomputing each component's
//! conditional instead of storing it, so it allocates nothing for any K. As in
//! [`crate::learning::gmr`], an input for which no weight can be computed (non-finite, or so
//! far out that every Mahalanobis distance overflows) falls back to the marginal of ω.

use std::f64::consts::{FRAC_1_SQRT_2, PI};

use nalgebra::{Matrix4, SMatrix};

use super::form::{FitSpace, Form, InputSpace};
use super::gmm::{self, EmParams, Gmm};
use super::gmr::{GmrOutput, input_log_density, pack_input_factor};
use super::{LearningError, demo};

/// ln(2π).
const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Dimension of the signed learning space.
pub const SIGNED_DIM: usize = 5;

/// Names of the signed learning dimensions, in the column order of the model file.
pub const SIGNED_FEATURE_NAMES: [&str; SIGNED_DIM] = ["d_l", "d_f", "d_r", "v_x", "omega"];

/// Index of ω in [`SIGNED_FEATURE_NAMES`] (the inputs are 0–3, as in the split space).
pub const SIGNED_OUTPUT_INDEX: usize = 4;

/// One 5-D learning sample (d_l, d_f, d_r, v_x, ω).
pub type SignedSample = [f64; SIGNED_DIM];

/// The signed sample of a 6-D one: ω = ω_l − ω_r (exact: one of them is 0).
pub fn to_signed(s: &gmm::Sample) -> SignedSample {
    [s[0], s[1], s[2], s[3], s[4] - s[5]]
}

/// The names of the signed dimensions of a model whose inputs are in `inputs`.
pub fn feature_names(inputs: InputSpace) -> [&'static str; SIGNED_DIM] {
    let i = inputs.names();
    [
        i[0],
        i[1],
        i[2],
        i[3],
        SIGNED_FEATURE_NAMES[SIGNED_OUTPUT_INDEX],
    ]
}

/// The mirror image of a 6-D sample: the reflection about the chair's heading swaps the
/// sides (d_l ↔ d_r, ω_l ↔ ω_r, i.e. ω → −ω) and keeps d_f and v_x.
pub fn mirror(s: &gmm::Sample) -> gmm::Sample {
    MIRROR.map(|j| s[j])
}

/// The permutation of the six learning dimensions that the reflection about the chair's
/// heading makes: d_l ↔ d_r and the two outputs swap (ω_l ↔ ω_r, or s_l ↔ s_r in the spread
/// layout); d_f and v_x stay.
pub const MIRROR: [usize; 6] = [2, 1, 0, 3, 5, 4];

/// The 6-D `samples` and, when `fit` is mirrored, their mirror images after them, with the
/// inputs mapped into the fit's space and the outputs (columns 4, 5) kept: what the signed
/// and the spread fits are fitted to, before a signed fit folds its two outputs into ω.
pub fn fit_space_samples(
    samples: &[gmm::Sample],
    fit: FitSpace,
) -> impl Iterator<Item = gmm::Sample> + '_ {
    let mirrored = fit.mirrored.then(|| samples.iter().map(mirror));
    samples
        .iter()
        .copied()
        .chain(mirrored.into_iter().flatten())
        .map(move |s| {
            let x = fit.inputs.apply([s[0], s[1], s[2], s[3]]);
            [x[0], x[1], x[2], x[3], s[4], s[5]]
        })
}

/// The 5-D samples a signed fit `fit` is fitted to: the demonstrated 6-D `samples` (and,
/// when mirrored, their mirror images after them), signed, with the inputs mapped into the
/// fit's space.
pub fn fit_samples(samples: &[gmm::Sample], fit: FitSpace) -> Vec<SignedSample> {
    fit_space_samples(samples, fit)
        .map(|s| [s[0], s[1], s[2], s[3], s[4] - s[5]])
        .collect()
}

/// Every 5-D sample of `demos`, in order.
pub fn signed_samples(demos: &[demo::Demo]) -> Vec<SignedSample> {
    demo::samples(demos).iter().map(to_signed).collect()
}

/// The 6-D embedding the fit uses: the sample with a constant sixth coordinate 0.
pub fn embed(samples: &[SignedSample]) -> Vec<gmm::Sample> {
    samples
        .iter()
        .map(|s| [s[0], s[1], s[2], s[3], s[4], 0.0])
        .collect()
}

/// The EM settings of a signed fit: `params` with the variance of ω floored at
/// `resolution`² and that of each input (d_l, d_f, d_r, v_x) at `inputs`² (none on the
/// constant sixth coordinate of the embedding).
pub fn signed_em_params(params: &EmParams, resolution: f64, inputs: [f64; 4]) -> EmParams {
    let mut floor = [0.0; 6];
    for (f, r) in floor.iter_mut().zip(inputs) {
        *f = r * r;
    }
    floor[SIGNED_OUTPUT_INDEX] = resolution * resolution;
    EmParams {
        variance_floor: floor,
        ..params.clone()
    }
}

/// A signed fit: the 5-D mixture and the 6-D fit of its embedding (with the fit report).
pub type SignedFit = (SignedMixture, Gmm);

/// Fits the signed GMM: EM on the [`embed`]ding with `params` (its `variance_floor` is used
/// as given: see [`signed_em_params`]). Returns the 5-D mixture and the 6-D fit of the
/// embedding (which carries the [`gmm::FitReport`]).
pub fn fit_signed(samples: &[SignedSample], params: &EmParams) -> Result<SignedFit, LearningError> {
    let fitted = gmm::fit(&embed(samples), params)?;
    Ok((SignedMixture::from_embedded(&fitted), fitted))
}

/// Fits the signed GMM for every K in `k_range` and keeps the lowest 5-D BIC; returns it with
/// `(K, BIC)` for every K tried (a K capped at the number of distinct samples ends the range).
pub fn fit_signed_auto_k(
    samples: &[SignedSample],
    k_range: std::ops::RangeInclusive<usize>,
    params: &EmParams,
) -> Result<(SignedFit, Vec<(usize, f64)>), LearningError> {
    let mut best: Option<(SignedFit, f64)> = None;
    let mut scores = Vec::new();
    for k in k_range {
        let m = fit_signed(
            samples,
            &EmParams {
                components: k,
                ..params.clone()
            },
        )?;
        let capped = m.0.k() < k;
        let bic = m.0.bic(samples);
        scores.push((m.0.k(), bic));
        if best.as_ref().is_none_or(|(_, b)| bic < *b) {
            best = Some((m, bic));
        }
        if capped {
            break;
        }
    }
    let (m, _) =
        best.ok_or_else(|| LearningError::InvalidParameter("the range of K is empty".into()))?;
    Ok((m, scores))
}

/// A Gaussian mixture over the 5-D signed space (validated: priors ≥ 0 summing to 1,
/// covariances symmetric positive definite).
#[derive(Debug, Clone, PartialEq)]
pub struct SignedMixture {
    priors: Vec<f64>,
    means: Vec<SignedSample>,
    covariances: Vec<[[f64; SIGNED_DIM]; SIGNED_DIM]>,
    /// Per component: ln π_k − ½·5·ln 2π − ½ ln|Σ_k| and L⁻¹ (full 5×5).
    prepared: Vec<(f64, SMatrix<f64, 5, 5>)>,
}

impl SignedMixture {
    /// A mixture from its parameters; fails if the shapes disagree, a prior is negative or a
    /// covariance is not positive definite.
    pub fn new(
        priors: Vec<f64>,
        means: Vec<SignedSample>,
        covariances: Vec<[[f64; SIGNED_DIM]; SIGNED_DIM]>,
    ) -> Result<Self, LearningError> {
        if priors.is_empty() || means.len() != priors.len() || covariances.len() != priors.len() {
            return Err(LearningError::InvalidParameter(
                "a signed mixture needs one mean and one covariance per prior".into(),
            ));
        }
        if priors.iter().any(|p| !(p.is_finite() && *p >= 0.0)) {
            return Err(LearningError::InvalidParameter(
                "a prior must be a finite number ≥ 0".into(),
            ));
        }
        let mut prepared = Vec::with_capacity(priors.len());
        for (k, c) in covariances.iter().enumerate() {
            let m = SMatrix::<f64, 5, 5>::from_fn(|r, s| c[r][s]);
            let chol = nalgebra::Cholesky::new(m)
                .ok_or(LearningError::NotPositiveDefinite { component: k })?;
            let l = chol.l();
            let linv = l
                .solve_lower_triangular(&SMatrix::<f64, 5, 5>::identity())
                .ok_or(LearningError::NotPositiveDefinite { component: k })?;
            let log_det_half: f64 = (0..SIGNED_DIM).map(|r| l[(r, r)].ln()).sum();
            let log_w = priors[k].ln() - 0.5 * SIGNED_DIM as f64 * LN_2PI - log_det_half;
            if linv.iter().any(|v| !v.is_finite()) || log_det_half.is_nan() {
                return Err(LearningError::NotPositiveDefinite { component: k });
            }
            prepared.push((log_w, linv));
        }
        Ok(Self {
            priors,
            means,
            covariances,
            prepared,
        })
    }

    /// The 5-D mixture of a fit of the [`embed`]ding: its sixth coordinate dropped.
    pub fn from_embedded(gmm: &Gmm) -> Self {
        let priors = gmm.priors().to_vec();
        let means = (0..gmm.k())
            .map(|k| {
                let m = gmm.mean(k);
                std::array::from_fn(|j| m[j])
            })
            .collect();
        let covariances = (0..gmm.k())
            .map(|k| {
                let c = gmm.covariance(k);
                std::array::from_fn(|r| std::array::from_fn(|s| c[r][s]))
            })
            .collect();
        // A principal submatrix of an SPD matrix is SPD, so this cannot fail.
        Self::new(priors, means, covariances).expect("the 5-D block of a fitted SPD mixture is SPD")
    }

    /// Number of components K.
    pub fn k(&self) -> usize {
        self.priors.len()
    }

    /// Mixing weights.
    pub fn priors(&self) -> &[f64] {
        &self.priors
    }

    /// Mean of component `k`.
    pub fn mean(&self, k: usize) -> SignedSample {
        self.means[k]
    }

    /// Covariance of component `k`.
    pub fn covariance(&self, k: usize) -> [[f64; SIGNED_DIM]; SIGNED_DIM] {
        self.covariances[k]
    }

    /// Total log-likelihood of `samples` (natural log).
    pub fn log_likelihood(&self, samples: &[SignedSample]) -> f64 {
        samples
            .iter()
            .map(|x| {
                let lp = |k: usize| {
                    let (w, linv) = &self.prepared[k];
                    let d = nalgebra::Vector5::from_fn(|j, _| x[j] - self.means[k][j]);
                    w - 0.5 * (linv * d).norm_squared()
                };
                log_sum_exp((0..self.k()).map(lp))
            })
            .sum()
    }

    /// Free parameters of a 5-D K-component mixture: K − 1 + 5K + 15K.
    pub fn n_parameters(&self) -> usize {
        let k = self.k();
        k - 1 + k * SIGNED_DIM + k * SIGNED_DIM * (SIGNED_DIM + 1) / 2
    }

    /// BIC −2 ln L + p ln n on `samples`, in 5-D.
    pub fn bic(&self, samples: &[SignedSample]) -> f64 {
        -2.0 * self.log_likelihood(samples)
            + self.n_parameters() as f64 * (samples.len() as f64).ln()
    }
}

/// ln Σ exp(v), robust to −∞ terms; −∞ for an empty or all −∞ sequence.
fn log_sum_exp(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let max = values.clone().fold(f64::NEG_INFINITY, f64::max);
    if max == f64::NEG_INFINITY || max.is_nan() {
        return max;
    }
    max + values.map(|v| (v - max).exp()).sum::<f64>().ln()
}

/// ln N(x; m, v); a variance of 0 is taken as the smallest positive f64 (a point mass).
pub(crate) fn log_normal(x: f64, m: f64, v: f64) -> f64 {
    let v = v.max(f64::MIN_POSITIVE);
    -0.5 * (LN_2PI + v.ln() + (x - m) * (x - m) / v)
}

/// ln Σ exp(vᵢ) accumulated one term at a time, with a running maximum.
#[derive(Debug, Clone, Copy)]
pub(crate) struct StreamingLogSumExp {
    max: f64,
    sum: f64,
}

impl Default for StreamingLogSumExp {
    fn default() -> Self {
        Self {
            max: f64::NEG_INFINITY,
            sum: 0.0,
        }
    }
}

impl StreamingLogSumExp {
    /// Adds exp(`v`); −∞ and NaN terms add nothing.
    pub(crate) fn push(&mut self, v: f64) {
        if v.is_nan() || v == f64::NEG_INFINITY {
            return;
        }
        if v > self.max {
            self.sum = self.sum * (self.max - v).exp() + 1.0;
            self.max = v;
        } else {
            self.sum += (v - self.max).exp();
        }
    }

    /// The logarithm of the sum so far (−∞ for none).
    pub(crate) fn value(&self) -> f64 {
        self.max + self.sum.ln()
    }
}

/// How σ_l, σ_r are read from the conditional mixture of ω (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SignedReading {
    /// σ_l = std(max(ω, 0)), σ_r = std(max(−ω, 0)): [`Form::Signed`].
    Rectified,
    /// σ_l, σ_r = √2 × the upper, lower semi-deviation about the mean: [`Form::SignedSemi`].
    SemiDeviation,
}

/// One component, precomputed for queries.
#[derive(Debug, Clone, PartialEq)]
struct Component {
    /// ln π_k − ½·4·ln 2π − ½ ln|Σᴵ_k|.
    log_norm: f64,
    /// ln π_k (the weight of the marginal fallback).
    log_prior: f64,
    mu_in: [f64; 4],
    mu_out: f64,
    /// Inverse Cholesky factor of Σᴵ_k, packed lower triangle row by row.
    linv: [f64; 10],
    /// Σ_ωᴵ Σᴵ⁻¹.
    gain: [f64; 4],
    /// Conditional variance s_k².
    var: f64,
    /// Marginal variance Σ_ω (the fallback).
    var_marginal: f64,
}

/// The regression of ω on (d_l, d_f, d_r, v_x) of a [`SignedMixture`], ready for queries.
#[derive(Debug, Clone, PartialEq)]
pub struct SignedGmr {
    components: Vec<Component>,
    reading: SignedReading,
    /// The coordinates the mixture's inputs are in: every query's (d_l, d_f, d_r, v_x) is
    /// mapped into them first.
    inputs: InputSpace,
}

/// Standard normal density.
#[inline]
fn phi(z: f64) -> f64 {
    (-0.5 * z * z).exp() / (2.0 * PI).sqrt()
}

/// Standard normal distribution function Φ(z) = ½ erfc(−z/√2).
#[inline]
fn cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z * FRAC_1_SQRT_2)
}

/// (E[X⁺], E[(X⁺)²]) for X ~ N(mu, var); the point mass max(mu, 0) when var is 0.
#[inline]
fn positive_part_moments(mu: f64, var: f64) -> (f64, f64) {
    if var <= 0.0 {
        let p = mu.max(0.0);
        return (p, p * p);
    }
    let s = var.sqrt();
    let a = mu / s;
    let (big_phi, small_phi) = (cdf(a), phi(a));
    (
        mu * big_phi + s * small_phi,
        (mu * mu + var) * big_phi + mu * s * small_phi,
    )
}

impl SignedGmr {
    /// Precomputes the regression of a mixture over distance inputs; components with a zero
    /// prior are dropped.
    pub fn new(mixture: &SignedMixture, reading: SignedReading) -> Result<Self, LearningError> {
        Self::with_inputs(mixture, reading, InputSpace::Distance)
    }

    /// [`SignedGmr::new`] for a mixture whose inputs are in `inputs`: queries still take the
    /// features (d_l, d_f, d_r, v_x) and are mapped by [`InputSpace::apply`].
    pub fn with_inputs(
        mixture: &SignedMixture,
        reading: SignedReading,
        inputs: InputSpace,
    ) -> Result<Self, LearningError> {
        let mut components = Vec::with_capacity(mixture.k());
        for k in 0..mixture.k() {
            let prior = mixture.priors()[k];
            if prior <= 0.0 {
                continue;
            }
            let mean = mixture.mean(k);
            let cov = mixture.covariance(k);
            let s_in = Matrix4::from_fn(|r, c| cov[r][c]);
            let s_oi = nalgebra::RowVector4::from_fn(|_, c| cov[SIGNED_OUTPUT_INDEX][c]);
            let chol = nalgebra::Cholesky::new(s_in)
                .ok_or(LearningError::NotPositiveDefinite { component: k })?;
            let l = chol.l();
            let l_inv = l
                .solve_lower_triangular(&Matrix4::identity())
                .ok_or(LearningError::NotPositiveDefinite { component: k })?;
            let gain = chol.solve(&s_oi.transpose()).transpose();
            let var_marginal = cov[SIGNED_OUTPUT_INDEX][SIGNED_OUTPUT_INDEX];
            // The Schur complement; rounding can leave it a hair below zero when ω is (almost)
            // a linear function of the inputs.
            let var = (var_marginal - (gain * s_oi.transpose())[0]).max(0.0);
            let (linv, log_det_half) = pack_input_factor(&l, &l_inv);
            let comp = Component {
                log_norm: prior.ln() - 2.0 * LN_2PI - log_det_half,
                log_prior: prior.ln(),
                mu_in: std::array::from_fn(|j| mean[j]),
                mu_out: mean[SIGNED_OUTPUT_INDEX],
                linv,
                gain: std::array::from_fn(|c| gain[c]),
                var,
                var_marginal,
            };
            if !comp.log_norm.is_finite()
                || comp.gain.iter().chain([&comp.var]).any(|v| !v.is_finite())
            {
                return Err(LearningError::NotPositiveDefinite { component: k });
            }
            components.push(comp);
        }
        if components.is_empty() {
            return Err(LearningError::InvalidParameter(
                "the mixture has no component with a positive prior".into(),
            ));
        }
        Ok(Self {
            components,
            reading,
            inputs,
        })
    }

    /// The coordinates of the mixture's inputs.
    pub fn inputs(&self) -> InputSpace {
        self.inputs
    }

    /// Number of components used.
    pub fn k(&self) -> usize {
        self.components.len()
    }

    /// How σ is read.
    pub fn reading(&self) -> SignedReading {
        self.reading
    }

    /// Component `c` at `x`: (log-weight, conditional mean, conditional variance); the
    /// marginal (ln π_k, μ_ω, Σ_ω) when `marginal`.
    #[inline(always)]
    fn at(c: &Component, x: &[f64; 4], marginal: bool) -> (f64, f64, f64) {
        if marginal {
            return (c.log_prior, c.mu_out, c.var_marginal);
        }
        let (d, log_p) = input_log_density(c.log_norm, &c.mu_in, &c.linv, x);
        let g = &c.gain;
        let m = c.mu_out + g[0] * d[0] + g[1] * d[1] + g[2] * d[2] + g[3] * d[3];
        (log_p, m, c.var)
    }

    /// The largest log-weight at `x`, and whether the marginal fallback is needed.
    #[inline]
    fn max_log_weight(&self, x: &[f64; 4]) -> (f64, bool) {
        if x.iter().any(|v| !v.is_finite()) {
            return (self.max_prior(), true);
        }
        let max = self
            .components
            .iter()
            .map(|c| Self::at(c, x, false).0)
            .filter(|v| !v.is_nan())
            .fold(f64::NEG_INFINITY, f64::max);
        if max.is_finite() {
            (max, false)
        } else {
            (self.max_prior(), true)
        }
    }

    fn max_prior(&self) -> f64 {
        self.components
            .iter()
            .map(|c| c.log_prior)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Visits every component at `x` with its normalised weight h_k, conditional mean and
    /// variance. Allocation-free.
    #[inline]
    pub fn for_each_component(&self, x: [f64; 4], mut f: impl FnMut(f64, f64, f64)) {
        let x = self.inputs.apply(x);
        let (max, marginal) = self.max_log_weight(&x);
        let mut sum = 0.0;
        for c in &self.components {
            let (lp, _, _) = Self::at(c, &x, marginal);
            if !lp.is_nan() {
                sum += (lp - max).exp();
            }
        }
        for c in &self.components {
            let (lp, m, v) = Self::at(c, &x, marginal);
            if !lp.is_nan() {
                f((lp - max).exp() / sum, m, v);
            }
        }
    }

    /// The conditional mean E[ω | x].
    pub fn mean(&self, x: [f64; 4]) -> f64 {
        let mut mean = 0.0;
        self.for_each_component(x, |h, m, _| mean += h * m);
        mean
    }

    /// ln p(ω | x) under the conditional mixture.
    pub fn log_density(&self, x: [f64; 4], omega: f64) -> f64 {
        let mut lse = StreamingLogSumExp::default();
        self.for_each_component(x, |h, m, v| {
            lse.push(log_normal(omega, m, v) + h.ln());
        });
        lse.value()
    }

    /// (E(ω_l), E(ω_r)) and (σ_l, σ_r) at `x` in f64 (see the module docs for σ).
    pub fn predict(&self, x: [f64; 4]) -> ([f64; 2], [f64; 2]) {
        let mut mean = 0.0;
        let mut first = [0.0; 2];
        let mut second = [0.0; 2];
        self.for_each_component(x, |h, m, v| {
            mean += h * m;
            let (p1, p2) = positive_part_moments(m, v);
            let (n1, n2) = positive_part_moments(-m, v);
            first[0] += h * p1;
            first[1] += h * n1;
            second[0] += h * p2;
            second[1] += h * n2;
        });
        let sigma = match self.reading {
            SignedReading::Rectified => [
                (second[0] - first[0] * first[0]).max(0.0).sqrt(),
                (second[1] - first[1] * first[1]).max(0.0).sqrt(),
            ],
            SignedReading::SemiDeviation => {
                let mut semi = [0.0; 2];
                self.for_each_component(x, |h, m, v| {
                    semi[0] += h * positive_part_moments(m - mean, v).1;
                    semi[1] += h * positive_part_moments(mean - m, v).1;
                });
                semi.map(|s| (2.0 * s).max(0.0).sqrt())
            }
        };
        (first, sigma)
    }

    /// Single-precision (E(ω_l), E(ω_r)) and (σ_l, σ_r) for inputs (d_l, d_f, d_r, v_x).
    /// Allocation-free.
    #[inline]
    pub fn query(&self, input: [f32; 4]) -> GmrOutput {
        let (mean, sigma) = self.predict(input.map(f64::from));
        GmrOutput {
            mean: mean.map(|v| v as f32),
            sigma: sigma.map(|v| v as f32),
        }
    }
}

/// The reading of a signed form; `None` for a split form.
pub fn reading_of(form: Form) -> Option<SignedReading> {
    match form {
        Form::Signed => Some(SignedReading::Rectified),
        Form::SignedSemi => Some(SignedReading::SemiDeviation),
        Form::Proximity | Form::Mirrored | Form::MirroredProximity => {
            Some(SignedReading::Rectified)
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learning::form::OMEGA_RESOLUTION;

    fn one(mean: SignedSample, cov: [[f64; 5]; 5], reading: SignedReading) -> SignedGmr {
        let m = SignedMixture::new(vec![1.0], vec![mean], vec![cov]).unwrap();
        SignedGmr::new(&m, reading).unwrap()
    }

    fn diag(v: [f64; 5]) -> [[f64; 5]; 5] {
        std::array::from_fn(|r| std::array::from_fn(|c| if r == c { v[r] } else { 0.0 }))
    }

    #[test]
    fn positive_part_moments_match_quadrature() {
        for (mu, var) in [(0.0f64, 1.0f64), (0.7, 0.25), (-1.3, 0.5), (3.0, 0.01)] {
            let s = var.sqrt();
            let (mut e1, mut e2) = (0.0, 0.0);
            let n = 200_000;
            let (lo, hi) = (mu - 12.0 * s, mu + 12.0 * s);
            let h = (hi - lo) / n as f64;
            for i in 0..n {
                let x = lo + (i as f64 + 0.5) * h;
                let p = phi((x - mu) / s) / s * h;
                let xp = x.max(0.0);
                e1 += xp * p;
                e2 += xp * xp * p;
            }
            let (a, b) = positive_part_moments(mu, var);
            assert!((a - e1).abs() < 1e-7 && (b - e2).abs() < 1e-7, "{mu} {var}");
        }
    }

    #[test]
    fn a_symmetric_conditional_gives_equal_sides() {
        let cov = diag([1.0, 1.0, 1.0, 1.0, 0.16]);
        let semi = one([0.0; 5], cov, SignedReading::SemiDeviation);
        let (_, s) = semi.predict([0.3, 2.0, -0.1, 0.5]);
        assert!(
            (s[0] - 0.4).abs() < 1e-12 && (s[1] - 0.4).abs() < 1e-12,
            "{s:?}"
        );
        let rect = one([0.0; 5], cov, SignedReading::Rectified);
        let (m, s) = rect.predict([0.3, 2.0, -0.1, 0.5]);
        // max(X, 0) for X ~ N(0, σ²): mean σ/√(2π), variance σ²(½ − 1/(2π)).
        let expect = 0.4 * (0.5 - 1.0 / (2.0 * PI)).sqrt();
        assert!((s[0] - expect).abs() < 1e-12 && (s[1] - expect).abs() < 1e-12);
        assert!((m[0] - 0.4 / (2.0 * PI).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn a_left_shifted_conditional_has_the_larger_left_spread() {
        let cov = diag([1.0, 1.0, 1.0, 1.0, 0.09]);
        let rect = one([0.0, 0.0, 0.0, 0.0, 0.4], cov, SignedReading::Rectified);
        let (m, s) = rect.predict([0.0; 4]);
        assert!(m[0] > m[1] && s[0] > s[1], "{m:?} {s:?}");
    }

    #[test]
    fn mirrored_samples_swap_the_sides_and_proximity_maps_the_inputs() {
        let s: gmm::Sample = [0.4, 2.0, 1.6, 0.3, 0.0, 0.2];
        assert_eq!(mirror(&s), [1.6, 2.0, 0.4, 0.3, 0.2, 0.0]);
        let plain = FitSpace {
            inputs: InputSpace::Distance,
            mirrored: false,
        };
        assert_eq!(fit_samples(&[s], plain), vec![[0.4, 2.0, 1.6, 0.3, -0.2]]);
        let both = FitSpace {
            inputs: InputSpace::Proximity,
            mirrored: true,
        };
        let out = fit_samples(&[s], both);
        assert_eq!(out.len(), 2);
        assert_eq!(out[0], [2.5, 0.5, 0.625, 0.3, -0.2]);
        assert_eq!(out[1], [0.625, 0.5, 2.5, 0.3, 0.2]);
    }

    #[test]
    fn a_mirrored_fit_reads_the_same_on_both_sides_of_a_mirrored_place() {
        let demos = crate::learning::synthetic::demos(4, 60, 3);
        let samples = crate::learning::demo::samples(&demos);
        let fit = FitSpace {
            inputs: InputSpace::Proximity,
            mirrored: true,
        };
        let p = signed_em_params(
            &EmParams::default(),
            OMEGA_RESOLUTION,
            InputSpace::Proximity.resolutions(),
        );
        let (m, _) = fit_signed(&fit_samples(&samples, fit), &p).unwrap();
        let g =
            SignedGmr::with_inputs(&m, SignedReading::Rectified, InputSpace::Proximity).unwrap();
        for x in [
            [0.3, 3.0, 1.5, 0.3],
            [0.15, 1.0, 0.6, 0.5],
            [1.0, 2.0, 1.0, 0.4],
        ] {
            let (_, a) = g.predict(x);
            let (_, b) = g.predict([x[2], x[1], x[0], x[3]]);
            // EM on symmetric data finds a mixture symmetric up to its tolerance.
            for (u, v) in [(a[0], b[1]), (a[1], b[0])] {
                assert!(
                    (u - v).abs() <= 0.02 * u.max(v) + 1e-6,
                    "{x:?}: {a:?} vs {b:?}"
                );
            }
        }
    }

    #[test]
    fn the_embedded_fit_equals_a_density_over_five_dimensions() {
        let demos = crate::learning::synthetic::demos(4, 60, 3);
        let s = signed_samples(&demos);
        let p = signed_em_params(
            &EmParams::default(),
            OMEGA_RESOLUTION,
            crate::learning::form::INPUT_RESOLUTION,
        );
        let (m, _) = fit_signed(&s, &p).unwrap();
        assert_eq!(m.k(), 3);
        for k in 0..m.k() {
            assert!(m.covariance(k)[4][4] >= OMEGA_RESOLUTION.powi(2) * (1.0 - 1e-12));
            for (j, r) in crate::learning::form::INPUT_RESOLUTION.iter().enumerate() {
                assert!(m.covariance(k)[j][j] >= r * r * (1.0 - 1e-12));
            }
        }
        // The conditional mixture integrates to 1 over ω.
        let g = SignedGmr::new(&m, SignedReading::Rectified).unwrap();
        let x = [1.0, 2.0, 1.0, 0.3];
        let h = 1e-3;
        let total: f64 = (-4000..4000)
            .map(|i| g.log_density(x, (i as f64 + 0.5) * h).exp() * h)
            .sum();
        assert!((total - 1.0).abs() < 1e-6, "{total}");
        // Non-finite and far inputs stay finite.
        for x in [[f64::NAN, 0.0, 0.0, 0.0], [1e200, 0.0, 0.0, 0.0]] {
            let (a, b) = g.predict(x);
            assert!(a.iter().chain(&b).all(|v| v.is_finite()));
        }
    }
}
