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
//!   runs [`EmParams::screening_iterations`] EM iterations (the restarts side by side on
//!   rayon's threads, with the same result on any number of them); the one with the highest
//!   log-likelihood then runs to convergence ("small EM" screening, which costs a fraction
//!   of running every restart to the end).
//! - **E-step** in the log domain: responsibilities by log-sum-exp, so far-away points
//!   never divide zero by zero.
//! - **Regularisation**: λ·I is added to every covariance, λ = [`EmParams::regularisation`]
//!   × (mean per-dimension variance of the data). This keeps a component SPD when the data
//!   are degenerate — a column that never varies (every ω_r = 0 when nobody turned right),
//!   duplicated points, or fewer points than dimensions.
//! - **Variance floor** ([`EmParams::variance_floor`], off by default): a per-dimension
//!   lower bound on every covariance's diagonal, applied in the M-step after λ. It is how a
//!   physical resolution enters the fit: on the outputs it stops a component from collapsing
//!   onto a plane where the data are exactly constant (every ω_l = 0 in a right turn), a
//!   collapse the likelihood otherwise rewards without bound but for λ.
//! - **Convergence** on the relative change of the mean per-sample log-likelihood
//!   ([`EmParams::tolerance`]), or after [`EmParams::max_iterations`].
//! - **K is capped** at the number of distinct points, so duplicated data cannot leave a
//!   component without points.
//!
//! The log-likelihood of every iteration of the winning restart is kept in
//! [`FitReport::trace`] (without a variance floor EM never lets it decrease; a floored run
//! can dip and returns the best mixture it evaluated). [`fit_auto_k`] chooses K by BIC.
//!
//! The inner loop (one pass over the data per iteration, doing the E-step and accumulating
//! the M-step statistics at once, with each component's inverse Cholesky factor precomputed)
//! allocates nothing per sample and is vectorised across samples (see `gmm/estep.rs`).
//!
//! The steps, one private module each: `init` (data statistics, k-means++, Lloyd), `em`
//! (the E/M iteration and a resumable run), `estep` (the vectorised E-step), `mixture` (the
//! fitted [`Gmm`]) and `bic` (BIC and [`fit_auto_k`]); [`fit`] ties them together.

use nalgebra::Vector6;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{DIM, FEATURE_NAMES, LearningError};

mod bic;
mod em;
mod estep;
mod init;
mod mixture;

pub use bic::fit_auto_k;
pub use mixture::Gmm;

use em::{Context, Run};
use init::{DataStats, initial_params, kmeans_pp, lloyd};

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
    /// log-likelihood is kept (scikit-learn's `n_init`). Default 100: on the shipped
    /// demonstrations (signed form, K = 3) the optimum EM reaches depends on where it starts
    /// — with 4 restarts six seeds ended 6,000 nats apart (−12,237 to −18,442), with 16 still
    /// 6,200 apart, with 48 within 450 (−12,191 to −12,639; the best solutions put a
    /// component on the features' cap, d_l = 3 m, which few initialisations find). The
    /// mirrored spread form (K = 3) needs more: with 48 restarts seeds 2–4 of 0–5 ended at
    /// −16,084 or −14,531 against −12,959 (even when every restart ran to convergence), with
    /// 100 restarts 15 of seeds 0–15 reached −12,959 (seed 12: −16,084), with 120 or more
    /// (screening 10 or 20) every seed of 0–5 did. Screening keeps that cheap (a 6,670-sample
    /// fit in about 0.45 s here).
    pub restarts: usize,
    /// Seed of the random stream (`ChaCha8Rng`) that drives the initialisations. Default 0.
    pub seed: u64,
    /// Lloyd (k-means) iterations that refine each k-means++ seeding before EM. Default 5.
    pub kmeans_iterations: usize,
    /// Screening ("small EM", Biernacki, Celeux & Govaert 2003): every restart first runs
    /// this many EM iterations, and only the one with the highest log-likelihood then
    /// continues to convergence. 0 runs every restart to convergence. Default 20 (on the
    /// shipped demonstrations it picks the same winners as running every restart to the
    /// end).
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
    /// Per-dimension floor on every component's variance, in the data's squared units: the
    /// M-step raises each diagonal entry Σ_jj (after adding λ) to at least
    /// `variance_floor[j]`. Default all 0 (no floor beyond λ): the paper's fit. The learning
    /// forms that floor the angular-speed outputs set it from
    /// [`crate::learning::form::OMEGA_RESOLUTION`].
    pub variance_floor: Sample,
}

impl Default for EmParams {
    fn default() -> Self {
        Self {
            components: 3,
            restarts: 100,
            seed: 0,
            kmeans_iterations: 5,
            screening_iterations: 20,
            max_iterations: 200,
            tolerance: 1e-5,
            regularisation: 1e-6,
            variance_floor: [0.0; DIM],
        }
    }
}

/// What a fit did: the numbers behind a [`Gmm`] produced by [`fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct FitReport {
    /// Total log-likelihood of the samples under the returned mixture (natural log).
    pub log_likelihood: f64,
    /// Total log-likelihood at every EM iteration of the winning restart, starting with the
    /// initial mixture. Without a variance floor EM stops at the first entry that is not
    /// higher than the one before (or within the tolerance of it); a floored run stops once
    /// an entry is within the tolerance of the one before, either way, or at the iteration
    /// limit. `log_likelihood` is the highest entry.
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
    // The initialisations draw from the one random stream in order; the screenings, which
    // draw nothing, run side by side (rayon: 84 % of a fit is the E-step of the screening
    // iterations). Each restart's screening depends on its initialisation alone and the
    // runs are collected in restart order, so the fit is the same on any number of threads.
    let inits: Vec<_> = (0..params.restarts)
        .map(|_| {
            let mut centres = kmeans_pp(&data, params.components, &w, &mut rng, &mut d2);
            let assign = lloyd(&data, &blocks, &mut centres, &w, params.kmeans_iterations);
            initial_params(&data, &centres, &assign, &stats, &params.variance_floor)
        })
        .collect();
    {
        use rayon::prelude::*;
        runs.par_extend(inits.into_par_iter().map_init(
            || (Vec::new(), Vec::new()),
            |(lane_acc, scratch), init| {
                let k = init.priors.len();
                lane_acc.resize(k, estep::LaneAcc::ZERO);
                scratch.resize(k, estep::Scratch::ZERO);
                let mut run = Run::new(init);
                run.advance(&ctx, screen, &mut lane_acc[..k], &mut scratch[..k]);
                run
            },
        ));
    }
    lane_acc.resize(params.components, estep::LaneAcc::ZERO);
    scratch.resize(params.components, estep::Scratch::ZERO);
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
    if params
        .variance_floor
        .iter()
        .any(|f| !(f.is_finite() && *f >= 0.0))
    {
        return bad("every variance floor must be a finite number ≥ 0");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
