//! Gaussian mixture regression (Sec. III-C, Eqs. 4–7): the distribution of the angular
//! speeds ξᴼ = (ω_l, ω_r) given the inputs ξᴵ = (d_l, d_f, d_r, v_x), and from it the
//! learned standard deviations σ_l, σ_r that the blender turns into authority.
//!
//! For each component k, with its blocks μᴵ, μᴼ, Σᴵ, Σᴵᴼ, Σᴼᴵ, Σᴼ:
//!
//! - ξ̂_k = μᴼ_k + Σᴼᴵ_k (Σᴵ_k)⁻¹ (ξᴵ − μᴵ_k)                      (Eq. 5, first line)
//! - Σ̂_k = Σᴼ_k − Σᴼᴵ_k (Σᴵ_k)⁻¹ Σᴵᴼ_k, the Schur complement        (Eq. 5, second line;
//!   the paper prints a '+', which is a typo)
//! - h_k = π_k N(ξᴵ; μᴵ_k, Σᴵ_k) / Σ_l π_l N(ξᴵ; μᴵ_l, Σᴵ_l)         (Eq. 6)
//! - ξ̂ = Σ_k h_k ξ̂_k and Σ̂ = Σ_k h_k Σ̂_k                             (Eq. 7)
//!
//! and σ_l, σ_r are the square roots of the diagonal of Σ̂. [`CovarianceMode::TotalVariance`]
//! adds the spread of the component means, Σ_k h_k (ξ̂_k − ξ̂)(ξ̂_k − ξ̂)ᵀ, which makes Σ̂ the
//! exact covariance of the conditional mixture (law of total variance); the paper's form
//! leaves it out.
//!
//! Everything that does not depend on the query (Σᴵ⁻¹ through its Cholesky factor, the
//! regression matrices, the conditional covariances and the log-normalisers) is computed once
//! in [`Gmr::new`]; a query is then a few dozen multiply-adds and one exponential per
//! component, with no allocation.
//!
//! **Which covariance?** Every sample lies on one of the planes ω_r = 0 (a left turn) or
//! ω_l = 0 (a right turn), and EM spends components on those planes: with K = 3 there is
//! typically one left and one right component, both spread over the whole input space.
//! Within the left component ω_l varies only among left turns; the spread *between* its ω̂_l
//! and the right component's ω̂_l ≈ 0 — much of the range of ω_l the demonstrations show —
//! is exactly the term the total-variance form adds. On synthetic demonstrations whose true
//! spread is four times narrower at the door, the paper's form with K = 3 gave σ(tight) /
//! σ(open) ≈ 1, the total-variance form 0.4–0.8 (integration test
//! `gmr_sigma_is_narrower_in_tight_spaces_and_at_higher_speed`). More components (or
//! `--components auto`) also help the paper's form.
//!
//! **Far-away inputs.** The weights h_k are computed by log-sum-exp, so an input far from
//! every component still gets finite weights: they concentrate on the component with the
//! highest log-density there, as the exact formula does. Only when no weight can be computed
//! at all — a non-finite input, or one so far out that every Mahalanobis distance overflows —
//! does the query fall back to the outputs' marginal: h_k = π_k, ξ̂_k = μᴼ_k.

use std::path::Path;
use std::str::FromStr;

use nalgebra::{Matrix2, Matrix4, SMatrix};

use super::gmm::Gmm;
use super::{INPUT_INDICES, LearningError, OUTPUT_INDICES};
use crate::error::{InputError, write_atomically};

/// ln(2π).
const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Which conditional covariance a query reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CovarianceMode {
    /// The paper's Eq. 7: Σ̂ = Σ_k h_k Σ̂_k.
    #[default]
    Paper,
    /// The law of total variance: Eq. 7 plus Σ_k h_k (ξ̂_k − ξ̂)(ξ̂_k − ξ̂)ᵀ. Never smaller.
    TotalVariance,
}

impl FromStr for CovarianceMode {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().replace('_', "-").as_str() {
            "paper" => Ok(CovarianceMode::Paper),
            "total-variance" | "total" => Ok(CovarianceMode::TotalVariance),
            _ => Err(format!("expected `paper` or `total-variance`, got `{s}`")),
        }
    }
}

/// The answer to one query: the conditional mean of (ω_l, ω_r) and the standard deviations
/// (σ_l, σ_r), in rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GmrOutput {
    /// Conditional mean ξ̂ = (ω̂_l, ω̂_r).
    pub mean: [f32; 2],
    /// (σ_l, σ_r): square roots of the diagonal of Σ̂.
    pub sigma: [f32; 2],
}

/// The full conditional Gaussian N(ξ̂, Σ̂), in f64.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmrPrediction {
    /// Conditional mean ξ̂.
    pub mean: [f64; 2],
    /// Conditional covariance Σ̂ (row by row).
    pub covariance: [[f64; 2]; 2],
}

impl GmrPrediction {
    /// Single-precision mean and standard deviations.
    pub fn output(&self) -> GmrOutput {
        GmrOutput {
            mean: self.mean.map(|m| m as f32),
            sigma: [
                self.covariance[0][0].max(0.0).sqrt() as f32,
                self.covariance[1][1].max(0.0).sqrt() as f32,
            ],
        }
    }
}

/// One component, precomputed for queries.
#[derive(Debug, Clone, PartialEq)]
struct Component {
    /// ln π_k − ½·4·ln 2π − ½·ln|Σᴵ_k|.
    log_norm: f64,
    mu_in: [f64; 4],
    mu_out: [f64; 2],
    /// Inverse of the Cholesky factor of Σᴵ_k, packed lower triangle row by row.
    linv: [f64; 10],
    /// Regression matrix Σᴼᴵ_k (Σᴵ_k)⁻¹, row by row.
    gain: [[f64; 4]; 2],
    /// Conditional covariance Σ̂_k as (xx, xy, yy).
    cov: [f64; 3],
}

/// The inverse Cholesky factor `l_inv` of a 4 × 4 input covariance packed as its lower
/// triangle row by row, and ½·ln|Σᴵ| from the factor `l` (shared by the split and the signed
/// regressions).
pub(crate) fn pack_input_factor(l: &Matrix4<f64>, l_inv: &Matrix4<f64>) -> ([f64; 10], f64) {
    let mut linv = [0.0; 10];
    let mut n = 0;
    let mut log_det_half = 0.0;
    for r in 0..4 {
        log_det_half += l[(r, r)].ln();
        for c in 0..=r {
            linv[n] = l_inv[(r, c)];
            n += 1;
        }
    }
    (linv, log_det_half)
}

/// A component's input offset d = x − μᴵ and its log-weight `log_norm` − ½‖L⁻¹d‖² (Eq. 6
/// before normalisation), with L⁻¹ packed by [`pack_input_factor`]. Allocation-free.
#[inline(always)]
pub(crate) fn input_log_density(
    log_norm: f64,
    mu_in: &[f64; 4],
    linv: &[f64; 10],
    x: &[f64; 4],
) -> ([f64; 4], f64) {
    let d = [
        x[0] - mu_in[0],
        x[1] - mu_in[1],
        x[2] - mu_in[2],
        x[3] - mu_in[3],
    ];
    let l = linv;
    let z0 = l[0] * d[0];
    let z1 = l[1] * d[0] + l[2] * d[1];
    let z2 = l[3] * d[0] + l[4] * d[1] + l[5] * d[2];
    let z3 = l[6] * d[0] + l[7] * d[1] + l[8] * d[2] + l[9] * d[3];
    (d, log_norm - 0.5 * (z0 * z0 + z1 * z1 + z2 * z2 + z3 * z3))
}

/// Gaussian mixture regression of (ω_l, ω_r) on (d_l, d_f, d_r, v_x), ready for queries.
#[derive(Debug, Clone, PartialEq)]
pub struct Gmr {
    components: Vec<Component>,
    mode: CovarianceMode,
    /// The answer when no weight can be computed (see the module docs).
    fallback: GmrPrediction,
}

impl Gmr {
    /// Precomputes the regression of outputs [`OUTPUT_INDICES`] on inputs [`INPUT_INDICES`].
    /// Components with a zero prior are dropped.
    pub fn new(gmm: &Gmm, mode: CovarianceMode) -> Result<Self, LearningError> {
        let mut components = Vec::with_capacity(gmm.k());
        for k in 0..gmm.k() {
            let prior = gmm.priors()[k];
            if prior <= 0.0 {
                continue;
            }
            let mean = gmm.mean(k);
            let cov = gmm.covariance_matrix(k);
            let s_in: Matrix4<f64> =
                Matrix4::from_fn(|r, c| cov[(INPUT_INDICES[r], INPUT_INDICES[c])]);
            let s_out: Matrix2<f64> =
                Matrix2::from_fn(|r, c| cov[(OUTPUT_INDICES[r], OUTPUT_INDICES[c])]);
            let s_oi: SMatrix<f64, 2, 4> =
                SMatrix::from_fn(|r, c| cov[(OUTPUT_INDICES[r], INPUT_INDICES[c])]);
            let chol = nalgebra::Cholesky::new(s_in)
                .ok_or(LearningError::NotPositiveDefinite { component: k })?;
            let l = chol.l();
            let l_inv = l
                .solve_lower_triangular(&Matrix4::identity())
                .ok_or(LearningError::NotPositiveDefinite { component: k })?;
            // Σᴼᴵ Σᴵ⁻¹ = (Σᴵ⁻¹ Σᴵᴼ)ᵀ, solved through the Cholesky factor rather than an inverse.
            let gain = chol.solve(&s_oi.transpose()).transpose();
            // The conditional covariance is the Schur complement Σᴼ − Σᴼᴵ Σᴵ⁻¹ Σᴵᴼ. The paper's
            // Eq. 5 prints a '+' here: that is a typo, since conditioning on the inputs can
            // only reduce the uncertainty of the outputs.
            let schur = s_out - gain * s_oi.transpose();
            let (linv, log_det_half) = pack_input_factor(&l, &l_inv);
            let comp = Component {
                log_norm: prior.ln() - 2.0 * LN_2PI - log_det_half,
                mu_in: INPUT_INDICES.map(|i| mean[i]),
                mu_out: OUTPUT_INDICES.map(|i| mean[i]),
                linv,
                gain: [
                    std::array::from_fn(|c| gain[(0, c)]),
                    std::array::from_fn(|c| gain[(1, c)]),
                ],
                // Rounding can leave a conditional variance a hair below zero when the output
                // is (almost) a linear function of the inputs; it is clamped at zero.
                cov: [
                    schur[(0, 0)].max(0.0),
                    0.5 * (schur[(0, 1)] + schur[(1, 0)]),
                    schur[(1, 1)].max(0.0),
                ],
            };
            if !comp.log_norm.is_finite()
                || comp
                    .gain
                    .iter()
                    .flatten()
                    .chain(&comp.cov)
                    .any(|v| !v.is_finite())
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
        let fallback = marginal(gmm, &components, mode);
        Ok(Self {
            components,
            mode,
            fallback,
        })
    }

    /// The covariance mode this regression reports.
    pub fn mode(&self) -> CovarianceMode {
        self.mode
    }

    /// Number of components used.
    pub fn k(&self) -> usize {
        self.components.len()
    }

    /// σ and mean of (ω_l, ω_r) for inputs (d_l, d_f, d_r, v_x). Allocation-free.
    #[inline]
    pub fn query(&self, input: [f32; 4]) -> GmrOutput {
        self.predict(input.map(f64::from)).output()
    }

    /// Queries for a batch of inputs, writing into `out` (which must be as long as `inputs`).
    pub fn query_batch_into(&self, inputs: &[[f32; 4]], out: &mut [GmrOutput]) {
        assert_eq!(
            inputs.len(),
            out.len(),
            "query_batch_into needs one output per input"
        );
        for (o, i) in out.iter_mut().zip(inputs) {
            *o = self.query(*i);
        }
    }

    /// Queries for a batch of inputs.
    pub fn query_batch(&self, inputs: &[[f32; 4]]) -> Vec<GmrOutput> {
        inputs.iter().map(|i| self.query(*i)).collect()
    }

    /// ln p(ω | x) of the signed angular speed ω = ω_l − ω_r implied by this regression at
    /// inputs `x`: the projection of the conditional distribution of (ω_l, ω_r) onto
    /// ω_l − ω_r. With `mixture` false it is the Gaussian this regression reports,
    /// N(ω; ω̂_l − ω̂_r, Σ̂_ll + Σ̂_rr − 2Σ̂_lr) with Σ̂ of its [`CovarianceMode`] (what the
    /// blender is handed); with `mixture` true it is the full conditional mixture
    /// Σ_k h_k N(ω; ξ̂_k,l − ξ̂_k,r, Σ̂_k,ll + Σ̂_k,rr − 2Σ̂_k,lr), the same for both modes.
    ///
    /// Why the projection: every demonstrated (ω_l, ω_r) lies on the axes, a set of zero
    /// area, so the 2-D density there is not a density of anything the data can be scored
    /// by (it integrates to 0 along the axes). ω ↦ (max(ω, 0), max(−ω, 0)) maps the line
    /// one-to-one onto those axes and ω_l − ω_r inverts it, so the density of ω_l − ω_r is
    /// the model's honest density of the signed ω, comparable with any other model of ω.
    /// A component collapsed onto a plane keeps a proper variance in this projection: its
    /// variance along the other output.
    pub fn omega_log_density(&self, x: [f64; 4], omega: f64, mixture: bool) -> f64 {
        use super::signed::{StreamingLogSumExp, log_normal};
        let project = |m: [f64; 2], c: [f64; 3]| (m[0] - m[1], c[0] + c[2] - 2.0 * c[1]);
        if !mixture || x.iter().any(|v| !v.is_finite()) {
            let p = self.predict(x);
            let c = p.covariance;
            let (m, v) = project(p.mean, [c[0][0], c[0][1], c[1][1]]);
            return log_normal(omega, m, v);
        }
        let mut num = StreamingLogSumExp::default();
        let mut den = StreamingLogSumExp::default();
        for c in &self.components {
            let (d, log_p) = input_log_density(c.log_norm, &c.mu_in, &c.linv, &x);
            let g = &c.gain;
            let m = [0, 1].map(|r| {
                c.mu_out[r] + g[r][0] * d[0] + g[r][1] * d[1] + g[r][2] * d[2] + g[r][3] * d[3]
            });
            let (mw, vw) = project(m, c.cov);
            den.push(log_p);
            num.push(log_p + log_normal(omega, mw, vw));
        }
        let (n, dn) = (num.value(), den.value());
        if dn.is_finite() {
            n - dn
        } else {
            let p = self.fallback;
            let c = p.covariance;
            let (m, v) = project(p.mean, [c[0][0], c[0][1], c[1][1]]);
            log_normal(omega, m, v)
        }
    }

    /// The full conditional Gaussian N(ξ̂, Σ̂) for inputs (d_l, d_f, d_r, v_x), in f64.
    pub fn predict(&self, x: [f64; 4]) -> GmrPrediction {
        if x.iter().any(|v| !v.is_finite()) {
            return self.fallback;
        }
        // One pass with a running maximum (streaming log-sum-exp): the accumulators are
        // rescaled whenever a component with a higher log-density appears.
        let mut max = f64::NEG_INFINITY;
        let mut sum = 0.0;
        let mut mean = [0.0; 2];
        let mut cov = [0.0; 3];
        let mut second = [0.0; 3];
        for c in &self.components {
            let (d, log_p) = input_log_density(c.log_norm, &c.mu_in, &c.linv, &x);
            if log_p.is_nan() || log_p == f64::NEG_INFINITY {
                continue;
            }
            let w = if log_p > max {
                let scale = if max == f64::NEG_INFINITY {
                    0.0
                } else {
                    (max - log_p).exp()
                };
                sum *= scale;
                mean.iter_mut()
                    .chain(cov.iter_mut())
                    .chain(second.iter_mut())
                    .for_each(|a| *a *= scale);
                max = log_p;
                1.0
            } else {
                (log_p - max).exp()
            };
            let g = &c.gain;
            let m0 =
                c.mu_out[0] + g[0][0] * d[0] + g[0][1] * d[1] + g[0][2] * d[2] + g[0][3] * d[3];
            let m1 =
                c.mu_out[1] + g[1][0] * d[0] + g[1][1] * d[1] + g[1][2] * d[2] + g[1][3] * d[3];
            sum += w;
            mean[0] += w * m0;
            mean[1] += w * m1;
            cov[0] += w * c.cov[0];
            cov[1] += w * c.cov[1];
            cov[2] += w * c.cov[2];
            if self.mode == CovarianceMode::TotalVariance {
                second[0] += w * m0 * m0;
                second[1] += w * m0 * m1;
                second[2] += w * m1 * m1;
            }
        }
        if !(sum > 0.0 && sum.is_finite()) {
            return self.fallback;
        }
        let inv = 1.0 / sum;
        let mean = [mean[0] * inv, mean[1] * inv];
        let mut cov = cov.map(|c| c * inv);
        if self.mode == CovarianceMode::TotalVariance {
            // Σ h_k ξ̂_k ξ̂_kᵀ − ξ̂ ξ̂ᵀ = Σ h_k (ξ̂_k − ξ̂)(ξ̂_k − ξ̂)ᵀ; the diagonal is clamped at zero
            // against rounding, so the result is never below the paper's form.
            cov[0] += (second[0] * inv - mean[0] * mean[0]).max(0.0);
            cov[1] += second[1] * inv - mean[0] * mean[1];
            cov[2] += (second[2] * inv - mean[1] * mean[1]).max(0.0);
        }
        let out = GmrPrediction {
            mean,
            covariance: [[cov[0], cov[1]], [cov[1], cov[2]]],
        };
        if out.mean.iter().chain(&cov).all(|v| v.is_finite()) {
            out
        } else {
            self.fallback
        }
    }
}

/// The outputs' marginal under the mixture: h_k = π_k and ξ̂_k = μᴼ_k.
fn marginal(gmm: &Gmm, components: &[Component], mode: CovarianceMode) -> GmrPrediction {
    let mut mean = [0.0; 2];
    let mut cov = [[0.0; 2]; 2];
    let kept: Vec<usize> = (0..gmm.k()).filter(|&k| gmm.priors()[k] > 0.0).collect();
    let total: f64 = kept.iter().map(|&k| gmm.priors()[k]).sum();
    for (&k, c) in kept.iter().zip(components) {
        let h = gmm.priors()[k] / total;
        let full = gmm.covariance(k);
        for r in 0..2 {
            mean[r] += h * c.mu_out[r];
            for s in 0..2 {
                cov[r][s] += h * full[OUTPUT_INDICES[r]][OUTPUT_INDICES[s]];
            }
        }
    }
    if mode == CovarianceMode::TotalVariance {
        for (&k, c) in kept.iter().zip(components) {
            let h = gmm.priors()[k] / total;
            for r in 0..2 {
                for s in 0..2 {
                    cov[r][s] += h * (c.mu_out[r] - mean[r]) * (c.mu_out[s] - mean[s]);
                }
            }
        }
    }
    GmrPrediction {
        mean,
        covariance: cov,
    }
}

/// The columns of a `gmr` query file.
pub const QUERY_COLUMNS: [&str; 4] = ["d_l", "d_f", "d_r", "v_x"];

/// The columns of a `gmr` result file: the query columns, then the answer.
pub const RESULT_COLUMNS: [&str; 8] = [
    "d_l", "d_f", "d_r", "v_x", "mean_l", "mean_r", "sigma_l", "sigma_r",
];

/// Reads a query CSV with (at least) the columns `d_l,d_f,d_r,v_x`.
pub fn read_queries(path: impl AsRef<Path>) -> Result<Vec<[f32; 4]>, InputError> {
    let path = path.as_ref();
    let table = super::table::read_numeric_csv(path, &QUERY_COLUMNS, "query")?;
    table
        .rows
        .iter()
        .enumerate()
        .map(
            |(i, r)| match super::input_problem([r[0], r[1], r[2], r[3]]) {
                Some(problem) => Err(InputError::at(path, format!("row {}", i + 1), problem)),
                None => Ok([r[0] as f32, r[1] as f32, r[2] as f32, r[3] as f32]),
            },
        )
        .collect()
}

/// Writes the queries and their answers as CSV with [`RESULT_COLUMNS`], atomically.
pub fn write_results(
    path: impl AsRef<Path>,
    queries: &[[f32; 4]],
    outputs: &[GmrOutput],
) -> std::io::Result<()> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer.write_record(RESULT_COLUMNS)?;
    for (q, o) in queries.iter().zip(outputs) {
        let row = [
            q[0], q[1], q[2], q[3], o.mean[0], o.mean[1], o.sigma[0], o.sigma[1],
        ];
        writer.write_record(row.iter().map(|v| v.to_string()))?;
    }
    let bytes = writer
        .into_inner()
        .map_err(|e| std::io::Error::other(e.to_string()))?;
    write_atomically(path.as_ref(), &bytes)
}
