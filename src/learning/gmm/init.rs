//! Initialisation of EM: the data statistics that fix the regularisation and the k-means
//! metric, k-means++ seeding, Lloyd refinement, and the hard-assignment initial mixture.

use nalgebra::{Matrix6, Vector6};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::em::{Acc, Params};
use super::estep;
use super::{DIM, Sample};

/// Statistics of the data set that fix the regularisation and the k-means metric.
pub(super) struct DataStats {
    /// Per-dimension mean.
    pub(super) mean: Sample,
    /// Per-dimension variance.
    pub(super) variance: Sample,
    /// Covariance of the whole data set.
    pub(super) covariance: Matrix6<f64>,
    /// The absolute regularisation λ.
    pub(super) lambda: f64,
}

impl DataStats {
    /// The statistics of `samples`, with λ = `regularisation` × their mean variance.
    pub(super) fn new(samples: &[Sample], regularisation: f64) -> Self {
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

/// Standardised squared distance used by k-means (each dimension divided by its variance;
/// dimensions that never vary do not count).
#[inline]
fn kdist(a: &Sample, b: &Sample, w: &Sample) -> f64 {
    (0..DIM).map(|j| w[j] * (a[j] - b[j]) * (a[j] - b[j])).sum()
}

/// k-means++ seeding: up to `k` centres; fewer when the data hold fewer distinct points.
pub(super) fn kmeans_pp(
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
pub(super) fn lloyd(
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
pub(super) fn initial_params(
    data: &[Sample],
    centres: &[Sample],
    assign: &[usize],
    stats: &DataStats,
    floor: &Sample,
) -> Params {
    let k = centres.len();
    let mut acc = vec![Acc::ZERO; k];
    let means: Vec<Vector6<f64>> = centres.iter().map(|c| Vector6::from(*c)).collect();
    for (a, x) in assign.iter().zip(data) {
        acc[*a].add(1.0, x);
    }
    // An empty cluster starts at its centre with the covariance of the whole data set.
    let mut global = stats.covariance + Matrix6::identity() * stats.lambda;
    for j in 0..DIM {
        global[(j, j)] = global[(j, j)].max(floor[j]);
    }
    let mut params = Params {
        priors: vec![1.0 / k as f64; k],
        means,
        covariances: vec![global; k],
    };
    params.m_step(&acc, data.len() as f64, stats.lambda, floor);
    params
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn kmeans_pp_stops_at_distinct_points() {
        let data = vec![[1.0; 6], [1.0; 6], [2.0; 6], [2.0; 6]];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut d2 = vec![0.0; 4];
        let c = kmeans_pp(&data, 3, &[1.0; 6], &mut rng, &mut d2);
        assert_eq!(c.len(), 2);
        assert_ne!(c[0], c[1]);
    }
}
