//! The EM iteration: the sufficient statistics of the E-step, the M-step, and one run
//! that can be paused after screening and resumed.

use nalgebra::{Matrix6, Vector6};

use super::mixture::Prepared;
use super::{DIM, EmParams, Sample, TRI, estep};

/// Sufficient statistics of one component: Σ r, Σ r x and Σ r x xᵀ (packed), over centred
/// data. Centring the data keeps the covariance Σ r x xᵀ / Σ r − μ μᵀ free of harmful
/// cancellation: its rounding error (≈ 1e-16 of the data's spread) is far below the
/// regularisation.
#[derive(Clone)]
pub(super) struct Acc {
    /// Σ r.
    pub(super) weight: f64,
    /// Σ r x.
    pub(super) first: Sample,
    /// Σ r x xᵀ, packed lower triangle.
    pub(super) second: [f64; TRI],
}

impl Acc {
    /// No statistics.
    pub(super) const ZERO: Acc = Acc {
        weight: 0.0,
        first: [0.0; DIM],
        second: [0.0; TRI],
    };

    #[inline(always)]
    /// Adds sample `d` with responsibility `r`.
    pub(super) fn add(&mut self, r: f64, d: &Sample) {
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
pub(super) struct Params {
    /// Mixing weights.
    pub(super) priors: Vec<f64>,
    /// Means (centred coordinates).
    pub(super) means: Vec<Vector6<f64>>,
    /// Covariances.
    pub(super) covariances: Vec<Matrix6<f64>>,
}

/// Smallest prior a component keeps, so ln π stays finite when a component loses its points.
const MIN_PRIOR: f64 = 1e-300;

/// A component whose total responsibility is below this (in samples) keeps its previous mean
/// and covariance: there is nothing to estimate them from.
const MIN_COMPONENT_WEIGHT: f64 = 1e-9;

impl Params {
    /// Every component prepared for the E-step; `None` if one is not positive definite.
    pub(super) fn prepare(&self) -> Option<Vec<Prepared>> {
        (0..self.priors.len())
            .map(|k| Prepared::new(self.priors[k], &self.means[k], &self.covariances[k]))
            .collect()
    }

    /// The M-step from accumulated statistics: every covariance gets λ on its diagonal, and
    /// then each diagonal entry is raised to at least `floor[j]` (a per-dimension floor on
    /// the variance, 0 where there is none). Raising a diagonal entry of an SPD matrix keeps
    /// it SPD.
    pub(super) fn m_step(&mut self, acc: &[Acc], n: f64, lambda: f64, floor: &Sample) {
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
                cov[(j, j)] = (cov[(j, j)].max(0.0) + lambda).max(floor[j]);
            }
            self.means[k] = mean;
            self.covariances[k] = cov;
        }
        let sum: f64 = self.priors.iter().sum();
        self.priors.iter_mut().for_each(|p| *p /= sum);
    }
}

/// One EM run, which can be paused (after screening) and resumed.
pub(super) struct Run {
    /// The current parameters.
    pub(super) params: Params,
    /// The parameters before the last M-step.
    previous: Option<Params>,
    /// Log-likelihood of every E-step so far.
    pub(super) trace: Vec<f64>,
    /// M-steps done.
    pub(super) m_steps: usize,
    /// Whether the E-step statistics of `params` are in `acc` (and its log-likelihood is
    /// the last entry of `trace`).
    evaluated: bool,
    acc: Vec<Acc>,
    /// Log-likelihood of the parameters the run will return.
    pub(super) log_likelihood: f64,
    /// With a variance floor: the best evaluated parameters so far and their
    /// log-likelihood, if they are not the current ones (see [`Run::advance`]).
    best: Option<(f64, Params)>,
    /// `Some(converged)` once the run has stopped.
    pub(super) stopped: Option<bool>,
}

/// What a run needs from the fit: the data, the settings and the regularisation.
pub(super) struct Context<'a> {
    /// The centred data, in blocks.
    pub(super) blocks: &'a estep::Blocks,
    /// Number of samples.
    pub(super) n: f64,
    /// The settings.
    pub(super) em: &'a EmParams,
    /// The absolute regularisation λ.
    pub(super) lambda: f64,
}

impl Run {
    /// A run from initial parameters, not yet evaluated.
    pub(super) fn new(params: Params) -> Self {
        let k = params.priors.len();
        Self {
            params,
            previous: None,
            trace: Vec::new(),
            m_steps: 0,
            evaluated: false,
            acc: vec![Acc::ZERO; k],
            log_likelihood: f64::NEG_INFINITY,
            best: None,
            stopped: None,
        }
    }

    /// Stops the run; with a floor, returns to the best parameters it has evaluated.
    fn stop(&mut self, converged: bool) {
        if let Some((ll, p)) = self.best.take()
            && ll > self.log_likelihood
        {
            self.params = p;
            self.log_likelihood = ll;
        }
        self.stopped = Some(converged);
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
    ///
    /// Without a variance floor every M-step maximises, so the log-likelihood never falls:
    /// a fall can only be rounding at convergence, and the run stops there with the previous
    /// mixture. A floored M-step (the diagonal raised to the floor) is not the constrained
    /// maximum, and the log-likelihood can dip on the way to a better optimum — stopping at
    /// the first dip ends most floored runs a few iterations in, far from convergence and
    /// wherever their initialisation happened to be. So with a floor a dip larger than the
    /// tolerance does not stop the run: it goes on until the gain is within the tolerance
    /// (either way) or the iterations run out, and returns the best mixture it evaluated.
    pub(super) fn advance(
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
                let floored = ctx.em.variance_floor.iter().any(|f| *f > 0.0);
                if let Some(last) = last {
                    let gain = (ll - last) / ctx.n;
                    let tolerance = ctx.em.tolerance * (ll / ctx.n).abs().max(1.0);
                    if floored {
                        if gain < 0.0 && self.best.as_ref().is_none_or(|(b, _)| last > *b) {
                            // Keep the mixture before the dip (the one `previous` holds).
                            if let Some(p) = &self.previous {
                                self.best = Some((last, p.clone()));
                            }
                        }
                        if gain.abs() <= tolerance {
                            self.stop(true);
                            return;
                        }
                    } else if gain < 0.0 {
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
                    if !floored && gain <= tolerance {
                        self.stopped = Some(true);
                        return;
                    }
                }
            }
            if self.m_steps >= ctx.em.max_iterations {
                self.stop(false);
                return;
            }
            if self.m_steps >= m_step_limit {
                return;
            }
            self.previous = Some(self.params.clone());
            self.params
                .m_step(&self.acc, ctx.n, ctx.lambda, &ctx.em.variance_floor);
            self.m_steps += 1;
            self.evaluated = false;
        }
    }

    /// Whether the run ended with a finite log-likelihood.
    pub(super) fn usable(&self) -> bool {
        self.log_likelihood.is_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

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
}
