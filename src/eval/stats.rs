//! The statistics of the report: percentile-bootstrap 95 % intervals of means, proportions
//! and differences, deterministic by seed.
//!
//! Why hand-written: a percentile bootstrap is a dozen lines over `rand_chacha` (already a
//! dependency, and what makes it reproducible); the statistics crates of the ecosystem
//! (`statrs`, `bootstrap`) either lack resampling or pull in a numeric stack for it.
//!
//! An interval of a proportion with no events at all is [0, 0] by the bootstrap, which says
//! nothing about the rate that was *not* observed: [`Interval::rule_of_three`] gives the
//! one-sided 95 % upper bound 3 / n for that case (Hanley & Lippman-Hand, 1983), and the
//! report prints it beside every zero count.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Bootstrap resamples per interval.
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

/// Coverage of every interval.
pub const CONFIDENCE: f64 = 0.95;

/// A point estimate with its 95 % interval and the number of values behind it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// The estimate (a mean, a proportion or a difference of means).
    pub estimate: f64,
    /// Lower end of the 95 % interval.
    pub lo: f64,
    /// Upper end of the 95 % interval.
    pub hi: f64,
    /// Number of values (for a difference, the smaller of the two groups).
    pub n: usize,
}

impl Interval {
    /// The one-sided 95 % upper bound of a rate when none of `n` trials had the event.
    pub fn rule_of_three(n: usize) -> f64 {
        if n == 0 {
            1.0
        } else {
            (3.0 / n as f64).min(1.0)
        }
    }

    /// Whether the whole interval lies above `x`.
    pub fn above(&self, x: f64) -> bool {
        self.lo > x
    }

    /// Whether the whole interval lies below `x`.
    pub fn below(&self, x: f64) -> bool {
        self.hi < x
    }

    /// `estimate [lo, hi] (n = …)` with `digits` decimals.
    pub fn show(&self, digits: usize) -> String {
        format!(
            "{:.d$} [{:.d$}, {:.d$}] (n = {})",
            self.estimate,
            self.lo,
            self.hi,
            self.n,
            d = digits
        )
    }

    /// As [`Interval::show`], in percent.
    pub fn show_percent(&self) -> String {
        format!(
            "{:.0} % [{:.0}, {:.0}] (n = {})",
            100.0 * self.estimate,
            100.0 * self.lo,
            100.0 * self.hi,
            self.n
        )
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

fn resample_mean(v: &[f64], rng: &mut ChaCha8Rng) -> f64 {
    let mut s = 0.0;
    for _ in 0..v.len() {
        s += v[rng.random_range(0..v.len())];
    }
    s / v.len() as f64
}

fn interval_of(mut stats: Vec<f64>, estimate: f64, n: usize) -> Interval {
    stats.sort_by(f64::total_cmp);
    let tail = (1.0 - CONFIDENCE) / 2.0;
    Interval {
        estimate,
        lo: percentile(&stats, tail),
        hi: percentile(&stats, 1.0 - tail),
        n,
    }
}

/// The mean of the finite `values` with its percentile-bootstrap 95 % interval; `None` when
/// there are none.
pub fn mean_ci(values: impl IntoIterator<Item = f64>, seed: u64) -> Option<Interval> {
    let v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let stats = (0..BOOTSTRAP_RESAMPLES)
        .map(|_| resample_mean(&v, &mut rng))
        .collect();
    Some(interval_of(stats, mean(&v), v.len()))
}

/// The proportion of `true` with its bootstrap interval; `None` when there are no trials.
pub fn proportion_ci(trials: impl IntoIterator<Item = bool>, seed: u64) -> Option<Interval> {
    mean_ci(trials.into_iter().map(|b| if b { 1.0 } else { 0.0 }), seed)
}

/// mean(a) − mean(b) with its bootstrap interval (the groups resampled independently);
/// `None` when either group is empty.
pub fn diff_ci(
    a: impl IntoIterator<Item = f64>,
    b: impl IntoIterator<Item = f64>,
    seed: u64,
) -> Option<Interval> {
    let a: Vec<f64> = a.into_iter().filter(|x| x.is_finite()).collect();
    let b: Vec<f64> = b.into_iter().filter(|x| x.is_finite()).collect();
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let stats = (0..BOOTSTRAP_RESAMPLES)
        .map(|_| resample_mean(&a, &mut rng) - resample_mean(&b, &mut rng))
        .collect();
    Some(interval_of(
        stats,
        mean(&a) - mean(&b),
        a.len().min(b.len()),
    ))
}

/// The standard deviation (population) of the signed angular speed ω = ω_l − ω_r over 6-D
/// learning samples (columns 4 and 5): the constant-σ blender's σ. `None` without samples.
pub fn omega_spread(samples: &[[f64; 6]]) -> Option<f64> {
    if samples.is_empty() {
        return None;
    }
    let w: Vec<f64> = samples.iter().map(|s| s[4] - s[5]).collect();
    let m = mean(&w);
    Some((w.iter().map(|x| (x - m).powi(2)).sum::<f64>() / w.len() as f64).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_covers_the_mean_and_shrinks_with_n() {
        let small: Vec<f64> = (0..10).map(|i| (i % 5) as f64).collect();
        let large: Vec<f64> = (0..1000).map(|i| (i % 5) as f64).collect();
        let a = mean_ci(small, 1).unwrap();
        let b = mean_ci(large, 1).unwrap();
        assert!((a.estimate - 2.0).abs() < 1e-12 && (b.estimate - 2.0).abs() < 1e-12);
        assert!(a.lo < 2.0 && a.hi > 2.0);
        assert!(b.hi - b.lo < 0.5 * (a.hi - a.lo));
    }

    #[test]
    fn deterministic_by_seed() {
        let v: Vec<f64> = (0..30).map(|i| (i * 7 % 11) as f64).collect();
        assert_eq!(mean_ci(v.clone(), 3), mean_ci(v.clone(), 3));
        assert_ne!(mean_ci(v.clone(), 3), mean_ci(v, 4));
    }

    #[test]
    fn difference_of_separated_groups_excludes_zero() {
        let a = (0..40).map(|i| 1.0 + 0.01 * i as f64);
        let b = (0..40).map(|i| 0.2 + 0.01 * i as f64);
        let d = diff_ci(a, b, 0).unwrap();
        assert!((d.estimate - 0.8).abs() < 1e-9);
        assert!(d.above(0.0));
        let same = diff_ci((0..40).map(f64::from), (0..40).map(f64::from), 0).unwrap();
        assert!(!same.above(0.0) && !same.below(0.0));
    }

    #[test]
    fn proportions_and_the_rule_of_three() {
        let p = proportion_ci((0..20).map(|i| i < 5), 0).unwrap();
        assert!((p.estimate - 0.25).abs() < 1e-12);
        assert!(proportion_ci(std::iter::empty(), 0).is_none());
        assert!((Interval::rule_of_three(300) - 0.01).abs() < 1e-12);
        assert_eq!(Interval::rule_of_three(0), 1.0);
    }

    #[test]
    fn omega_spread_is_the_std_of_signed_omega() {
        let s = [
            [0.0, 0.0, 0.0, 0.0, 0.5, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.5],
        ];
        assert!((omega_spread(&s).unwrap() - 0.5).abs() < 1e-12);
        assert!(omega_spread(&[]).is_none());
    }
}
