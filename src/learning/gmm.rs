//! Gaussian mixture models with full covariances, fitted by expectation–maximisation
//! (Sec. III-C: "the dataset is encoded in a Gaussian Mixture Model Ω with K Gaussian
//! components"; K = 3 in the paper).
//!
//! The fit, [`fit`], is the textbook EM with the safeguards a real data set needs:
//!
//! - **Initialisation**: k-means++ seeding from a seed ([`EmParams::seed`], `ChaCha8Rng`),
//!   in per-dimension standardised units, refined by a few Lloyd iterations; the initial
//!   mixture is the hard-assignment estimate of the resulting clusters.
//! - **Restarts**: [`EmParams::restarts`] initialisations from the same random stream. Each
//!   runs [`EmParams::screening_iterations`] EM iterations; the one with the highest
//!   log-likelihood then runs to convergence ("small EM" screening, which costs a fraction
//!   of running every restart to the end).
//! - **E-step** in the log domain: responsibilities by log-sum-exp, so far-away points
//!   never divide zero by zero.
//! - **Regularisation**: λ·I is added to every covariance, λ = [`EmParams::regularisation`]
//!   × (mean per-dimension variance of the data). This keeps a component SPD when the data
//!   are degenerate — a column that never varies (every ω_r = 0 when nobody turned right),
//!   duplicated points, or fewer points than dimensions.
//! - **Convergence** on the relative change of the mean per-sample log-likelihood
//!   ([`EmParams::tolerance`]), or after [`EmParams::max_iterations`].
//! - **K is capped** at the number of distinct points, so duplicated data cannot leave a
//!   component without points.
//!
//! The log-likelihood of every iteration of the winning restart is kept in
//! [`FitReport::trace`] (EM never lets it decrease). [`fit_auto_k`] chooses K by BIC.
//!
//! The inner loop (one pass over the data per iteration, doing the E-step and accumulating
//! the M-step statistics at once, with each component's inverse Cholesky factor precomputed)
//! allocates nothing per sample and is vectorised across samples (see `gmm/estep.rs`).

use nalgebra::{Matrix6, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{DIM, FEATURE_NAMES, LearningError};

mod estep;

/// One 6-D learning sample (d_l, d_f, d_r, v_x, ω_l, ω_r).
pub type Sample = [f64; DIM];

/// Number of entries in the packed lower triangle of a 6×6 matrix.
const TRI: usize = DIM * (DIM + 1) / 2;

/// ln(2π).
const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Settings of the EM fit. `Default` gives the paper's K = 3 and the documented defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct EmParams {
    /// Number of Gaussian components K (Sec. III-C and IV-C: "We use 3 gaussian components").
    /// Capped at the number of distinct samples.
    pub components: usize,
    /// Number of independent k-means++ initialisations; the fit with the highest
    /// log-likelihood is kept. Default 4.
    pub restarts: usize,
    /// Seed of the random stream (`ChaCha8Rng`) that drives the initialisations. Default 0.
    pub seed: u64,
    /// Lloyd (k-means) iterations that refine each k-means++ seeding before EM. Default 5.
    pub kmeans_iterations: usize,
    /// Screening ("small EM", Biernacki, Celeux & Govaert 2003): every restart first runs
    /// this many EM iterations, and only the one with the highest log-likelihood then
    /// continues to convergence. 0 runs every restart to convergence. Default 15.
    pub screening_iterations: usize,
    /// Most EM iterations (M-steps) of a run. Default 200.
    pub max_iterations: usize,
    /// Convergence tolerance: EM stops when the mean per-sample log-likelihood ℓ̄ rises by
    /// less than `tolerance · max(|ℓ̄|, 1)` in one iteration. Default 1e-5.
    pub tolerance: f64,
    /// Covariance regularisation, relative to the data scale: λ·I with λ = `regularisation`
    /// × (mean of the per-dimension variances of the data; 1 if the data do not vary at
    /// all) is added to every covariance. Default 1e-6: it keeps every covariance SPD and
    /// floors a standard deviation at 0.1 % of the data's typical spread.
    pub regularisation: f64,
}

impl Default for EmParams {
    fn default() -> Self {
        Self {
            components: 3,
            restarts: 4,
            seed: 0,
            kmeans_iterations: 5,
            screening_iterations: 15,
            max_iterations: 200,
            tolerance: 1e-5,
            regularisation: 1e-6,
        }
    }
}

/// What a fit did: the numbers behind a [`Gmm`] produced by [`fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct FitReport {
    /// Total log-likelihood of the samples under the returned mixture (natural log).
    pub log_likelihood: f64,
    /// Total log-likelihood at every EM iteration of the winning restart, starting with the
    /// initial mixture. EM stops at the first entry that is not higher than the one before
    /// (or within the tolerance of it); `log_likelihood` is the highest entry.
    pub trace: Vec<f64>,
    /// M-steps done by the winning restart.
    pub iterations: usize,
    /// Whether the winning restart met the tolerance (rather than running out of iterations).
    pub converged: bool,
    /// Index of the winning restart.
    pub best_restart: usize,
    /// Log-likelihood of every restart when screening ended (the winner's after its full
    /// run).
    pub restart_log_likelihoods: Vec<f64>,
    /// K asked for.
    pub components_requested: usize,
    /// The absolute regularisation λ added to every covariance diagonal.
    pub regularisation: f64,
    /// Number of samples fitted.
    pub n_samples: usize,
}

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
struct Prepared {
    mean: Sample,
    linv: [f64; TRI],
    /// L⁻¹ μ, so that L⁻¹(x − μ) = L⁻¹x − L⁻¹μ needs no subtraction per dimension.
    offset: Sample,
    log_weight: f64,
}

impl Prepared {
    fn new(prior: f64, mean: &Vector6<f64>, cov: &Matrix6<f64>) -> Option<Self> {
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

    fn from_parts(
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

fn n_parameters(k: usize) -> usize {
    k - 1 + k * DIM + k * TRI
}

/// ln Σ exp(vᵢ), stable for large or very negative values; −∞ for an empty or all −∞ slice.
fn log_sum_exp(v: &[f64]) -> f64 {
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if max == f64::NEG_INFINITY {
        return max;
    }
    max + v.iter().map(|x| (x - max).exp()).sum::<f64>().ln()
}

/// Statistics of the data set that fix the regularisation and the k-means metric.
struct DataStats {
    mean: Sample,
    variance: Sample,
    covariance: Matrix6<f64>,
    lambda: f64,
}

impl DataStats {
    fn new(samples: &[Sample], regularisation: f64) -> Self {
        let n = samples.len() as f64;
        let mut mean = [0.0; DIM];
        for x in samples {
            for j in 0..DIM {
                mean[j] += x[j];
            }
        }
        mean.iter_mut().for_each(|m| *m /= n);
        let mut covariance = Matrix6::zeros();
        for x in samples {
            let d = Vector6::from_fn(|j, _| x[j] - mean[j]);
            covariance += d * d.transpose();
        }
        covariance /= n;
        let variance: Sample = std::array::from_fn(|j| covariance[(j, j)]);
        let scale = variance.iter().sum::<f64>() / DIM as f64;
        let scale = if scale > 0.0 && scale.is_finite() {
            scale
        } else {
            1.0
        };
        Self {
            mean,
            variance,
            covariance,
            lambda: regularisation * scale,
        }
    }
}

/// Sufficient statistics of one component: Σ r, Σ r x and Σ r x xᵀ (packed), over centred
/// data. Centring the data keeps the covariance Σ r x xᵀ / Σ r − μ μᵀ free of harmful
/// cancellation: its rounding error (≈ 1e-16 of the data's spread) is far below the
/// regularisation.
#[derive(Clone)]
struct Acc {
    weight: f64,
    first: Sample,
    second: [f64; TRI],
}

impl Acc {
    const ZERO: Acc = Acc {
        weight: 0.0,
        first: [0.0; DIM],
        second: [0.0; TRI],
    };

    #[inline(always)]
    fn add(&mut self, r: f64, d: &Sample) {
        self.weight += r;
        let mut n = 0;
        for a in 0..DIM {
            let rd = r * d[a];
            self.first[a] += rd;
            for db in d.iter().take(a + 1) {
                self.second[n] += rd * db;
                n += 1;
            }
        }
    }
}

/// The parameters EM iterates on (in centred coordinates).
#[derive(Clone)]
struct Params {
    priors: Vec<f64>,
    means: Vec<Vector6<f64>>,
    covariances: Vec<Matrix6<f64>>,
}

/// Smallest prior a component keeps, so ln π stays finite when a component loses its points.
const MIN_PRIOR: f64 = 1e-300;

/// A component whose total responsibility is below this (in samples) keeps its previous mean
/// and covariance: there is nothing to estimate them from.
const MIN_COMPONENT_WEIGHT: f64 = 1e-9;

impl Params {
    fn prepare(&self) -> Option<Vec<Prepared>> {
        (0..self.priors.len())
            .map(|k| Prepared::new(self.priors[k], &self.means[k], &self.covariances[k]))
            .collect()
    }

    /// The M-step from accumulated statistics.
    fn m_step(&mut self, acc: &[Acc], n: f64, lambda: f64) {
        for (k, a) in acc.iter().enumerate() {
            self.priors[k] = (a.weight / n).max(MIN_PRIOR);
            if a.weight < MIN_COMPONENT_WEIGHT {
                continue;
            }
            let mean = Vector6::from(a.first) / a.weight;
            let mut cov = Matrix6::zeros();
            let mut idx = 0;
            for r in 0..DIM {
                for c in 0..=r {
                    let v = a.second[idx] / a.weight - mean[r] * mean[c];
                    cov[(r, c)] = v;
                    cov[(c, r)] = v;
                    idx += 1;
                }
            }
            for j in 0..DIM {
                cov[(j, j)] = cov[(j, j)].max(0.0) + lambda;
            }
            self.means[k] = mean;
            self.covariances[k] = cov;
        }
        let sum: f64 = self.priors.iter().sum();
        self.priors.iter_mut().for_each(|p| *p /= sum);
    }
}

/// Standardised squared distance used by k-means (each dimension divided by its variance;
/// dimensions that never vary do not count).
#[inline]
fn kdist(a: &Sample, b: &Sample, w: &Sample) -> f64 {
    (0..DIM).map(|j| w[j] * (a[j] - b[j]) * (a[j] - b[j])).sum()
}

/// k-means++ seeding: up to `k` centres; fewer when the data hold fewer distinct points.
fn kmeans_pp(
    data: &[Sample],
    k: usize,
    w: &Sample,
    rng: &mut ChaCha8Rng,
    d2: &mut [f64],
) -> Vec<Sample> {
    let n = data.len();
    let mut centres = vec![data[rng.random_range(0..n)]];
    for (d, x) in d2.iter_mut().zip(data) {
        *d = kdist(x, &centres[0], w);
    }
    while centres.len() < k {
        let total: f64 = d2.iter().sum();
        if total <= 0.0 || !total.is_finite() {
            // Every point coincides with a centre already chosen: there are no more
            // distinct points.
            break;
        }
        let mut u = rng.random::<f64>() * total;
        let mut pick = n - 1;
        for (i, d) in d2.iter().enumerate() {
            if u < *d {
                pick = i;
                break;
            }
            u -= d;
        }
        if d2[pick] <= 0.0 {
            // Rounding walked past the last positive weight: take the farthest point.
            pick = d2
                .iter()
                .enumerate()
                .fold(0, |b, (i, d)| if *d > d2[b] { i } else { b });
        }
        let c = data[pick];
        for (d, x) in d2.iter_mut().zip(data) {
            *d = d.min(kdist(x, &c, w));
        }
        centres.push(c);
    }
    centres
}

/// Lloyd iterations on `centres`; returns the final assignment of every point.
fn lloyd(
    data: &[Sample],
    blocks: &estep::Blocks,
    centres: &mut [Sample],
    w: &Sample,
    iterations: usize,
) -> Vec<usize> {
    let k = centres.len();
    let mut assign = vec![usize::MAX; data.len()];
    for it in 0..=iterations {
        let changed = estep::assign_nearest(blocks, centres, w, &mut assign);
        if !changed || it == iterations {
            break;
        }
        let mut sums = vec![[0.0; DIM]; k];
        let mut counts = vec![0usize; k];
        for (a, x) in assign.iter().zip(data) {
            counts[*a] += 1;
            for j in 0..DIM {
                sums[*a][j] += x[j];
            }
        }
        for j in 0..k {
            if counts[j] > 0 {
                centres[j] = sums[j].map(|s| s / counts[j] as f64);
            }
        }
    }
    assign
}

/// The hard-assignment estimate of a mixture from cluster labels (centred data).
fn initial_params(
    data: &[Sample],
    centres: &[Sample],
    assign: &[usize],
    stats: &DataStats,
) -> Params {
    let k = centres.len();
    let mut acc = vec![Acc::ZERO; k];
    let means: Vec<Vector6<f64>> = centres.iter().map(|c| Vector6::from(*c)).collect();
    for (a, x) in assign.iter().zip(data) {
        acc[*a].add(1.0, x);
    }
    // An empty cluster starts at its centre with the covariance of the whole data set.
    let global = stats.covariance + Matrix6::identity() * stats.lambda;
    let mut params = Params {
        priors: vec![1.0 / k as f64; k],
        means,
        covariances: vec![global; k],
    };
    params.m_step(&acc, data.len() as f64, stats.lambda);
    params
}

/// One EM run, which can be paused (after screening) and resumed.
struct Run {
    /// The current parameters.
    params: Params,
    /// The parameters before the last M-step.
    previous: Option<Params>,
    /// Log-likelihood of every E-step so far.
    trace: Vec<f64>,
    /// M-steps done.
    m_steps: usize,
    /// Whether the E-step statistics of `params` are in `acc` (and its log-likelihood is
    /// the last entry of `trace`).
    evaluated: bool,
    acc: Vec<Acc>,
    /// Log-likelihood of the parameters the run will return.
    log_likelihood: f64,
    /// `Some(converged)` once the run has stopped.
    stopped: Option<bool>,
}

/// What a run needs from the fit: the data, the settings and the regularisation.
struct Context<'a> {
    blocks: &'a estep::Blocks,
    n: f64,
    em: &'a EmParams,
    lambda: f64,
}

impl Run {
    fn new(params: Params) -> Self {
        let k = params.priors.len();
        Self {
            params,
            previous: None,
            trace: Vec::new(),
            m_steps: 0,
            evaluated: false,
            acc: vec![Acc::ZERO; k],
            log_likelihood: f64::NEG_INFINITY,
            stopped: None,
        }
    }

    /// Stops the run and falls back to the parameters before the last M-step (whose
    /// log-likelihood is the last entry of the trace).
    fn fall_back(&mut self, converged: bool) {
        if let Some(p) = self.previous.take() {
            self.params = p;
            self.m_steps -= 1;
            self.log_likelihood = *self.trace.last().unwrap_or(&f64::NEG_INFINITY);
        }
        self.stopped = Some(converged);
    }

    /// Iterates until convergence, failure, or `m_step_limit` M-steps (the run can then be
    /// resumed with a higher limit).
    fn advance(
        &mut self,
        ctx: &Context,
        m_step_limit: usize,
        lane_acc: &mut [estep::LaneAcc],
        scratch: &mut [estep::Scratch],
    ) {
        while self.stopped.is_none() {
            if !self.evaluated {
                let Some(prepared) = self.params.prepare() else {
                    // A covariance lost positive definiteness to rounding: keep the last
                    // good mixture.
                    self.fall_back(false);
                    return;
                };
                let (ll, acc) = estep::e_step(ctx.blocks, &prepared, lane_acc, scratch);
                if !ll.is_finite() {
                    self.fall_back(false);
                    return;
                }
                let last = self.trace.last().copied();
                self.trace.push(ll);
                self.acc = acc;
                self.evaluated = true;
                self.log_likelihood = ll;
                if let Some(last) = last {
                    let gain = (ll - last) / ctx.n;
                    if gain < 0.0 {
                        // A decrease can only come from rounding at convergence: the
                        // previous mixture is the better one.
                        if let Some(p) = self.previous.take() {
                            self.params = p;
                            self.m_steps -= 1;
                            self.log_likelihood = last;
                        }
                        self.stopped = Some(true);
                        return;
                    }
                    if gain <= ctx.em.tolerance * (ll / ctx.n).abs().max(1.0) {
                        self.stopped = Some(true);
                        return;
                    }
                }
            }
            if self.m_steps >= ctx.em.max_iterations {
                self.stopped = Some(false);
                return;
            }
            if self.m_steps >= m_step_limit {
                return;
            }
            self.previous = Some(self.params.clone());
            self.params.m_step(&self.acc, ctx.n, ctx.lambda);
            self.m_steps += 1;
            self.evaluated = false;
        }
    }

    fn usable(&self) -> bool {
        self.log_likelihood.is_finite()
    }
}

/// Fits a K-component full-covariance GMM to `samples` by EM (see the module docs).
///
/// Fails on empty or non-finite data and on out-of-range parameters; degenerate but finite
/// data (constant columns, duplicates, fewer points than dimensions) always fit.
pub fn fit(samples: &[Sample], params: &EmParams) -> Result<Gmm, LearningError> {
    validate(samples, params)?;
    let stats = DataStats::new(samples, params.regularisation);
    // Work on centred data: the covariance sums stay well conditioned.
    let data: Vec<Sample> = samples
        .iter()
        .map(|x| std::array::from_fn(|j| x[j] - stats.mean[j]))
        .collect();
    let blocks = estep::Blocks::new(&data);
    let ctx = Context {
        blocks: &blocks,
        n: data.len() as f64,
        em: params,
        lambda: stats.lambda,
    };
    let w: Sample = std::array::from_fn(|j| {
        if stats.variance[j] > 0.0 {
            1.0 / stats.variance[j]
        } else {
            0.0
        }
    });
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let mut d2 = vec![0.0; data.len()];
    let mut runs = Vec::with_capacity(params.restarts);
    let mut lane_acc = Vec::new();
    let mut scratch = Vec::new();
    // Screening: every restart runs `screening_iterations` M-steps (all of them when that
    // is 0); then only the best continues to convergence.
    let screen = if params.screening_iterations == 0 {
        usize::MAX
    } else {
        params.screening_iterations
    };
    for _ in 0..params.restarts {
        let mut centres = kmeans_pp(&data, params.components, &w, &mut rng, &mut d2);
        let assign = lloyd(&data, &blocks, &mut centres, &w, params.kmeans_iterations);
        let init = initial_params(&data, &centres, &assign, &stats);
        let k = init.priors.len();
        lane_acc.resize(k, estep::LaneAcc::ZERO);
        scratch.resize(k, estep::Scratch::ZERO);
        let mut run = Run::new(init);
        run.advance(&ctx, screen, &mut lane_acc[..k], &mut scratch[..k]);
        runs.push(run);
    }
    let best_restart = (0..runs.len())
        .filter(|&r| runs[r].usable())
        .max_by(|&a, &b| runs[a].log_likelihood.total_cmp(&runs[b].log_likelihood))
        .ok_or(LearningError::NotPositiveDefinite { component: 0 })?;
    let mut restart_lls: Vec<f64> = runs.iter().map(|r| r.log_likelihood).collect();
    let mut run = runs.swap_remove(best_restart);
    let k = run.params.priors.len();
    run.advance(&ctx, usize::MAX, &mut lane_acc[..k], &mut scratch[..k]);
    restart_lls[best_restart] = run.log_likelihood;
    let means = run
        .params
        .means
        .iter()
        .map(|m| m + Vector6::from(stats.mean))
        .collect();
    let report = FitReport {
        log_likelihood: run.log_likelihood,
        trace: run.trace,
        iterations: run.m_steps,
        converged: run.stopped == Some(true),
        best_restart,
        restart_log_likelihoods: restart_lls,
        components_requested: params.components,
        regularisation: stats.lambda,
        n_samples: samples.len(),
    };
    Gmm::from_parts(
        run.params.priors,
        means,
        run.params.covariances,
        Some(report),
    )
}

fn validate(samples: &[Sample], params: &EmParams) -> Result<(), LearningError> {
    if samples.is_empty() {
        return Err(LearningError::NoSamples);
    }
    for (index, x) in samples.iter().enumerate() {
        if let Some(j) = x.iter().position(|v| !v.is_finite()) {
            return Err(LearningError::NonFinite {
                index,
                column: FEATURE_NAMES[j],
            });
        }
    }
    let bad = |what: &str| Err(LearningError::InvalidParameter(what.to_string()));
    if params.components == 0 {
        return bad("the number of components must be at least 1");
    }
    if params.restarts == 0 {
        return bad("the number of restarts must be at least 1");
    }
    if !(params.tolerance >= 0.0 && params.tolerance.is_finite()) {
        return bad("the tolerance must be a finite number ≥ 0");
    }
    if !(params.regularisation > 0.0 && params.regularisation.is_finite()) {
        return bad("the regularisation must be a finite number > 0");
    }
    Ok(())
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

    #[test]
    fn kmeans_pp_stops_at_distinct_points() {
        let data = vec![[1.0; 6], [1.0; 6], [2.0; 6], [2.0; 6]];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut d2 = vec![0.0; 4];
        let c = kmeans_pp(&data, 3, &[1.0; 6], &mut rng, &mut d2);
        assert_eq!(c.len(), 2);
        assert_ne!(c[0], c[1]);
    }

    #[test]
    fn blocked_e_step_matches_the_textbook_formulas() {
        // 13 samples: one full block of 8 and a padded one.
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let data: Vec<Sample> = (0..13)
            .map(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0)))
            .collect();
        let means = vec![Vector6::from([0.2; 6]), Vector6::from([-0.3; 6])];
        let a = Matrix6::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let covs = vec![
            a * a.transpose() + Matrix6::identity() * 0.1,
            Matrix6::identity() * 0.5,
        ];
        let params = Params {
            priors: vec![0.3, 0.7],
            means,
            covariances: covs,
        };
        let prepared = params.prepare().unwrap();
        let blocks = estep::Blocks::new(&data);
        let mut lane_acc = vec![estep::LaneAcc::ZERO; 2];
        let mut scratch = vec![estep::Scratch::ZERO; 2];
        let (ll, acc) = estep::e_step(&blocks, &prepared, &mut lane_acc, &mut scratch);
        // Textbook: densities through nalgebra's inverse and determinant.
        let mut expected_ll = 0.0;
        let mut weight = [0.0; 2];
        let mut second = [Matrix6::zeros(); 2];
        for x in &data {
            let xv = Vector6::from(*x);
            let p: Vec<f64> = (0..2)
                .map(|k| {
                    let d = xv - params.means[k];
                    let inv = params.covariances[k].try_inverse().unwrap();
                    let det = params.covariances[k].determinant();
                    params.priors[k] * (-0.5 * (d.transpose() * inv * d)[0]).exp()
                        / ((2.0 * std::f64::consts::PI).powi(6) * det).sqrt()
                })
                .collect();
            let total: f64 = p.iter().sum();
            expected_ll += total.ln();
            for k in 0..2 {
                weight[k] += p[k] / total;
                second[k] += xv * xv.transpose() * (p[k] / total);
            }
        }
        assert!(
            (ll - expected_ll).abs() < 1e-10 * expected_ll.abs(),
            "{ll} vs {expected_ll}"
        );
        for k in 0..2 {
            assert!((acc[k].weight - weight[k]).abs() < 1e-12);
            let mut n = 0;
            for r in 0..DIM {
                for c in 0..=r {
                    assert!((acc[k].second[n] - second[k][(r, c)]).abs() < 1e-12);
                    n += 1;
                }
            }
        }
        assert!((acc[0].weight + acc[1].weight - 13.0).abs() < 1e-12);
    }

    #[test]
    fn refuses_bad_input() {
        assert!(matches!(
            fit(&[], &EmParams::default()),
            Err(LearningError::NoSamples)
        ));
        let mut x = [[0.0; 6]; 3];
        x[1][4] = f64::NAN;
        assert!(matches!(
            fit(&x, &EmParams::default()),
            Err(LearningError::NonFinite {
                index: 1,
                column: "omega_l"
            })
        ));
        let ok = [[0.0; 6]; 3];
        assert!(
            fit(
                &ok,
                &EmParams {
                    components: 0,
                    ..EmParams::default()
                }
            )
            .is_err()
        );
        assert!(
            fit(
                &ok,
                &EmParams {
                    regularisation: 0.0,
                    ..EmParams::default()
                }
            )
            .is_err()
        );
    }
}
