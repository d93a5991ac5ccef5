//! The spread forms ([`Form::Spread`] and its proximity and mirrored variants): σ_l, σ_r
//! regressed directly, as the one-sided spread of ω that the demonstrations show at a place.
//!
//! **Why.** Every GMM-based form so far reads σ from a conditional *covariance*, and within
//! one component a conditional covariance is a Schur complement that does not depend on the
//! inputs: σ changes only where components hand over, so with the paper's K = 3 it is nearly
//! flat along one side's clearance, and more components lose held-out likelihood (the README's
//! cross-validation table). A component's conditional *mean*, on the other hand, is linear in
//! the inputs (Eq. 5): if the quantity regressed is the spread itself, three components are
//! enough to let it narrow as a wall comes close or as the chair speeds up.
//!
//! **The spread samples** ([`spread_samples`]). For each recorded tick, the demonstrated
//! spread on each side at that place: over the ticks of the same demonstration whose path
//! position lies within ±[`SPREAD_WINDOW_M`] of it (arc length along the recorded path, so
//! a slow and a fast pass pool the same stretch of floor, not the same time),
//! s_l = √mean(ω² | ω > 0) and s_r = √mean(ω² | ω < 0), each floored at the demonstrator's
//! resolution [`OMEGA_RESOLUTION`] (a side on which the window never turns showed no spread
//! beyond what a hand can resolve). The 6-D sample is (d_l, d_f, d_r, v_x, s_l, s_r) — the
//! paper's layout, with the one-sided spreads in place of ω_l, ω_r — and every sample is a
//! point of a continuum: there is no plane to collapse onto.
//!
//! **σ.** A 6-D GMM is fitted by the crate's EM with the floored forms' variance floors,
//! and GMR's conditional mean (Eq. 7's ξ̂) of (s_l, s_r) at the query is (σ_l, σ_r),
//! floored at [`OMEGA_RESOLUTION`].
//!
//! **Density of ω** (what cross-validation scores, [`SpreadGmr::log_density`]). s_l is the
//! root mean square of the left turns, which is the left scale of a split normal with its
//! mode at 0: p(ω | x) = 2 / (√(2π) (σ_l + σ_r)) · exp(−ω² / 2σ²), σ = σ_l for ω ≥ 0 and σ_r
//! below. For that density E[ω² | ω > 0] = σ_l², so the model's σ are exactly the scales it
//! is scored by, and the score is comparable with every other form's ln p(ω | x).
//!
//! Mirror images and proximities ([`crate::learning::form`]) apply as for the signed forms:
//! the reflection swaps (d_l, s_l) with (d_r, s_r). A mirrored spread form also regresses
//! over the fitted mixture *and its mirror image* ([`symmetrised`]): the model file holds
//! the K fitted components, the controller queries those and their reflections.
//!
//! **The log scale** ([`SpreadScale::Log`], the `*-log-spread` forms). The GMM is fitted to
//! (inputs, ln s_l, ln s_r) instead, with the outputs' variances floored at
//! [`LOG_SPREAD_RESOLUTION`](super::form::LOG_SPREAD_RESOLUTION)², and σ is the exponential of
//! GMR's conditional mean of ln s: a geometric rather than an arithmetic mean of the spreads
//! at a place, so a component's linear regression narrows σ by a factor per metre (never
//! below zero) and, on proximities, as exp(a − b/d): flat far from a wall, steep next to it.
//! The density of ω it is scored by is the same split normal.

use std::f64::consts::PI;

use super::demo::Demo;
use super::form::{FitSpace, InputSpace, OMEGA_RESOLUTION, SpreadScale};
use super::gmm::{self, Gmm};
use super::gmr::{CovarianceMode, Gmr, GmrOutput};
use super::{LearningError, signed};

/// The half-width of the stretch of path over which a tick's spread is pooled, m (arc length
/// along the recorded path, before and after the tick). A third of the chair's 1.05 m length:
/// over it the side features change by a few occupancy cells, so it is one place for the
/// regression, and it holds 15–25 ticks of a demonstration at the slow and moderate speeds,
/// enough for a root mean square on each side. Chosen by leave-one-scene-out
/// cross-validation (`blendchair cv --spread-window M`, `mirrored-spread`, K = 3: 0.10 m
/// −0.769, 0.15 −0.616, 0.25 −0.512, 0.30 −0.504, 0.35 −0.497, 0.40 −0.501, 0.50 −0.560,
/// 0.60 −0.575 nats per held-out sample; the README's table is at this value).
pub const SPREAD_WINDOW_M: f64 = 0.35;

/// The names of the two outputs of a spread model file.
pub const SPREAD_OUTPUT_NAMES: [&str; 2] = ["s_l", "s_r"];

/// The names of the two outputs of a log-spread model file ([`SpreadScale::Log`]).
pub const LOG_SPREAD_OUTPUT_NAMES: [&str; 2] = ["ln s_l", "ln s_r"];

/// The names of the six dimensions of a spread model whose inputs are in `inputs` and
/// whose spreads are on `scale`.
pub fn feature_names(inputs: InputSpace, scale: SpreadScale) -> [&'static str; 6] {
    let i = inputs.names();
    let o = match scale {
        SpreadScale::Linear => SPREAD_OUTPUT_NAMES,
        SpreadScale::Log => LOG_SPREAD_OUTPUT_NAMES,
    };
    [i[0], i[1], i[2], i[3], o[0], o[1]]
}

/// The spread samples (d_l, d_f, d_r, v_x, s_l, s_r) of every row of `demos`, in the order
/// of [`crate::learning::demo::samples`]: s_l, s_r are the one-sided root-mean-square ω over
/// the rows of the same demonstration within ±`window_m` of path length (see the module
/// docs), floored at [`OMEGA_RESOLUTION`].
pub fn spread_samples(demos: &[Demo], window_m: f64) -> Vec<gmm::Sample> {
    let mut out = Vec::with_capacity(demos.iter().map(|d| d.rows.len()).sum());
    for d in demos {
        let rows = &d.rows;
        // Arc length along the recorded path.
        let mut arc = Vec::with_capacity(rows.len());
        let mut s = 0.0f64;
        for (i, r) in rows.iter().enumerate() {
            if i > 0 {
                let p = &rows[i - 1];
                let step = f64::from(r.x - p.x).hypot(f64::from(r.y - p.y));
                if step.is_finite() {
                    s += step;
                }
            }
            arc.push(s);
        }
        // A sliding window [lo, hi) over the rows, with running sums of ω² on each side.
        let (mut lo, mut hi) = (0usize, 0usize);
        let mut sum = [0.0f64; 2];
        let mut count = [0usize; 2];
        let side = |w: f64| {
            if w > 0.0 {
                Some(0)
            } else if w < 0.0 {
                Some(1)
            } else {
                None
            }
        };
        for (i, r) in rows.iter().enumerate() {
            while hi < rows.len() && arc[hi] <= arc[i] + window_m {
                let w = f64::from(rows[hi].omega);
                if let Some(k) = side(w) {
                    sum[k] += w * w;
                    count[k] += 1;
                }
                hi += 1;
            }
            while arc[lo] < arc[i] - window_m {
                let w = f64::from(rows[lo].omega);
                if let Some(k) = side(w) {
                    sum[k] -= w * w;
                    count[k] -= 1;
                }
                lo += 1;
            }
            let rms = |k: usize| {
                if count[k] == 0 {
                    OMEGA_RESOLUTION
                } else {
                    (sum[k].max(0.0) / count[k] as f64)
                        .sqrt()
                        .max(OMEGA_RESOLUTION)
                }
            };
            let x = r.sample();
            out.push([x[0], x[1], x[2], x[3], rms(0), rms(1)]);
        }
    }
    out
}

/// The 6-D samples a spread fit `fit` is fitted to: the spread `samples` (and, when
/// mirrored, their mirror images after them) with the inputs mapped into the fit's space
/// and the spreads onto `scale`.
pub fn fit_samples(samples: &[gmm::Sample], fit: FitSpace, scale: SpreadScale) -> Vec<gmm::Sample> {
    signed::fit_space_samples(samples, fit)
        .map(|s| [s[0], s[1], s[2], s[3], scale.apply(s[4]), scale.apply(s[5])])
        .collect()
}

/// The mixture together with its mirror image: each component and its reflection
/// ([`signed::MIRROR`]: d_l ↔ d_r, s_l ↔ s_r), each with half its prior. A mixture fitted to mirrored demonstrations and
/// its mirror image fit those (symmetric) data equally well, and so does their average — at
/// least as well as either, by Jensen's inequality — which is symmetric by construction, so
/// σ_l and σ_r swap exactly when the place is mirrored and two EM runs that found twin optima
/// (one the other's reflection, as an odd K must) give the same model.
pub fn symmetrised(gmm: &Gmm) -> Result<Gmm, LearningError> {
    let k = gmm.k();
    let mut priors = Vec::with_capacity(2 * k);
    let mut means = Vec::with_capacity(2 * k);
    let mut covs = Vec::with_capacity(2 * k);
    for c in 0..k {
        let (m, cov) = (gmm.mean(c), gmm.covariance(c));
        priors.push(0.5 * gmm.priors()[c]);
        means.push(m);
        covs.push(cov);
        priors.push(0.5 * gmm.priors()[c]);
        means.push(signed::MIRROR.map(|j| m[j]));
        covs.push(signed::MIRROR.map(|r| signed::MIRROR.map(|s| cov[r][s])));
    }
    Gmm::new(priors, means, covs)
}

/// The regression of (s_l, s_r) on the inputs of a spread mixture, ready for queries.
#[derive(Debug, Clone, PartialEq)]
pub struct SpreadGmr {
    gmr: Gmr,
    /// K of the fitted mixture (a mirrored form queries twice as many components).
    fitted_k: usize,
    /// The coordinates of the mixture's inputs: every query is mapped into them first.
    inputs: InputSpace,
    /// The scale of the mixture's spreads: every answer is mapped back from it.
    scale: SpreadScale,
}

impl SpreadGmr {
    /// Precomputes the regression of a 6-D spread mixture whose inputs are in `inputs` and
    /// spreads on `scale`; with `mirrored`, of the mixture and its mirror image
    /// ([`symmetrised`]).
    pub fn new(
        gmm: &Gmm,
        inputs: InputSpace,
        mirrored: bool,
        scale: SpreadScale,
    ) -> Result<Self, LearningError> {
        let gmr = if mirrored {
            Gmr::new(&symmetrised(gmm)?, CovarianceMode::Paper)?
        } else {
            Gmr::new(gmm, CovarianceMode::Paper)?
        };
        Ok(Self {
            gmr,
            fitted_k: gmm.priors().iter().filter(|p| **p > 0.0).count(),
            inputs,
            scale,
        })
    }

    /// K of the fitted mixture (a mirrored form queries these and their mirror images).
    pub fn k(&self) -> usize {
        self.fitted_k
    }

    /// Number of components the regression queries (a mirrored form: twice [`Self::k`]).
    pub fn queried_components(&self) -> usize {
        self.gmr.k()
    }

    /// The coordinates of the mixture's inputs.
    pub fn inputs(&self) -> InputSpace {
        self.inputs
    }

    /// (σ_l, σ_r) at the features `x` = (d_l, d_f, d_r, v_x): GMR's conditional mean of
    /// (s_l, s_r) — on the log scale, the exponential of that of (ln s_l, ln s_r) — floored
    /// at [`OMEGA_RESOLUTION`]. A non-finite input gets the marginal mean.
    #[inline]
    pub fn sigma(&self, x: [f64; 4]) -> [f64; 2] {
        let p = self.gmr.predict(self.inputs.apply(x));
        p.mean.map(|y| {
            let m = self.scale.invert(y);
            if m.is_finite() {
                m.max(OMEGA_RESOLUTION)
            } else {
                OMEGA_RESOLUTION
            }
        })
    }

    /// ln p(ω | x) of the split normal with mode 0 and scales (σ_l, σ_r) (module docs).
    pub fn log_density(&self, x: [f64; 4], omega: f64) -> f64 {
        split_normal_log_density(self.sigma(x), omega)
    }

    /// (E[max(ω, 0)], E[max(−ω, 0)]) under that split normal, and (σ_l, σ_r). Allocation-free.
    #[inline]
    pub fn query(&self, input: [f32; 4]) -> GmrOutput {
        let [l, r] = self.sigma(input.map(f64::from));
        // E[max(ω, 0)] = P(ω > 0) · E[ω | ω > 0] = l / (l + r) · l √(2/π).
        let c = (2.0 / PI).sqrt() / (l + r);
        GmrOutput {
            mean: [(c * l * l) as f32, (c * r * r) as f32],
            sigma: [l as f32, r as f32],
        }
    }
}

/// ln of the split-normal density with mode 0, left (ω ≥ 0) scale `sigma[0]` and right
/// scale `sigma[1]`, at ω.
pub fn split_normal_log_density(sigma: [f64; 2], omega: f64) -> f64 {
    let [l, r] = sigma;
    let s = if omega >= 0.0 { l } else { r };
    (2.0 / ((2.0 * PI).sqrt() * (l + r))).ln() - 0.5 * (omega / s).powi(2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learning::demo::{DemoMeta, DemoRow, DemoSource, SpeedClass};

    /// A straight demonstration along x at `v` m/s, 20 Hz, with ω(t) given.
    fn demo(n: usize, v: f32, omega: impl Fn(usize) -> f32) -> Demo {
        let rows = (0..n)
            .map(|i| {
                let w = omega(i);
                DemoRow {
                    t: i as f64 * 0.05,
                    x: v * 0.05 * i as f32,
                    omega: w,
                    d_l: 1.0,
                    d_f: 3.0,
                    d_r: 0.5,
                    v_x: v,
                    omega_l: w.max(0.0),
                    omega_r: (-w).max(0.0),
                    ..DemoRow::default()
                }
            })
            .collect();
        Demo {
            name: "d".into(),
            path: "d.csv".into(),
            meta: DemoMeta::new(
                "s",
                crate::geom::Pose2::new(0.0, 0.0, 0.0),
                SpeedClass::Slow,
                DemoSource::Teacher,
            ),
            rows,
        }
    }

    #[test]
    fn the_spread_is_the_one_sided_rms_over_the_window_of_path() {
        // Left turns of 0.4 and right turns of 0.1, alternating: s_l = 0.4, s_r = 0.1
        // wherever the window holds both.
        let d = demo(200, 0.5, |i| if i % 2 == 0 { 0.4 } else { -0.1 });
        let s = spread_samples(std::slice::from_ref(&d), 0.25);
        assert_eq!(s.len(), 200);
        for x in &s[10..190] {
            assert!(
                (x[4] - 0.4).abs() < 1e-6 && (x[5] - 0.1).abs() < 1e-6,
                "{x:?}"
            );
            assert_eq!(&x[..4], &[1.0, 3.0, 0.5, 0.5]);
        }
        // A side never turned to reads the resolution.
        let d = demo(100, 0.5, |_| 0.3);
        let s = spread_samples(&[d], 0.25);
        assert!(
            s.iter()
                .all(|x| x[5] == OMEGA_RESOLUTION && (x[4] - 0.3).abs() < 1e-6)
        );
    }

    #[test]
    fn the_window_is_path_length_not_time() {
        // ω is 0.6 for the first 1 m of path and 0.2 after it. At 0.25 m/s a 0.25 m window
        // spans 2 s of ticks; the sample 0.5 m past the change sees only 0.2 at either speed.
        for v in [0.25f32, 0.5] {
            let d = demo(400, v, |i| {
                if (v * 0.05 * i as f32) < 1.0 {
                    0.6
                } else {
                    0.2
                }
            });
            let s = spread_samples(&[d], 0.25);
            let at = |x: f32| ((x / (v * 0.05)).round() as usize).min(399);
            assert!(
                (s[at(1.5)][4] - 0.2).abs() < 1e-6,
                "v = {v}: {:?}",
                s[at(1.5)]
            );
            assert!(
                (s[at(0.5)][4] - 0.6).abs() < 1e-6,
                "v = {v}: {:?}",
                s[at(0.5)]
            );
            // At the change the window holds both.
            let mid = s[at(1.0)][4];
            assert!(mid > 0.2 && mid < 0.6, "v = {v}: {mid}");
        }
    }

    #[test]
    fn the_split_normal_integrates_to_one_and_its_side_rms_is_its_scale() {
        let sigma = [0.3, 0.1];
        let (mut mass, mut left_mass, mut left_m2) = (0.0, 0.0, 0.0);
        let h = 1e-4;
        let mut w = -3.0;
        while w < 3.0 {
            let p = split_normal_log_density(sigma, w).exp() * h;
            mass += p;
            if w > 0.0 {
                left_mass += p;
                left_m2 += p * w * w;
            }
            w += h;
        }
        assert!((mass - 1.0).abs() < 1e-3, "{mass}");
        assert!((left_mass - 0.75).abs() < 1e-3, "{left_mass}");
        assert!(((left_m2 / left_mass).sqrt() - 0.3).abs() < 1e-3);
    }

    #[test]
    fn the_symmetrised_mixture_answers_a_mirrored_place_with_swapped_sides() {
        let data: Vec<gmm::Sample> = (0..300)
            .map(|i| {
                let d = 0.1 + 0.005 * i as f64;
                [d, 3.0, 1.5, 0.3, 0.1 + 0.2 * d, 0.4 + 0.01 * (i % 7) as f64]
            })
            .collect();
        let g = gmm::fit(&data, &gmm::EmParams::default()).unwrap();
        let m = SpreadGmr::new(&g, InputSpace::Distance, true, SpreadScale::Linear).unwrap();
        assert_eq!((m.k(), m.queried_components()), (g.k(), 2 * g.k()));
        for x in [[0.3, 3.0, 1.5, 0.3], [0.2, 1.0, 0.9, 0.5]] {
            let a = m.sigma(x);
            let b = m.sigma([x[2], x[1], x[0], x[3]]);
            assert!(
                (a[0] - b[1]).abs() < 1e-9 && (a[1] - b[0]).abs() < 1e-9,
                "{a:?} {b:?}"
            );
        }
        // A symmetric place answers the same on both sides.
        let s = m.sigma([0.5, 3.0, 0.5, 0.3]);
        assert!((s[0] - s[1]).abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn mirrored_fit_samples_swap_the_sides() {
        let s = [[0.2, 3.0, 1.0, 0.4, 0.1, 0.3]];
        let fit = FitSpace {
            inputs: InputSpace::Distance,
            mirrored: true,
        };
        let f = fit_samples(&s, fit, SpreadScale::Linear);
        assert_eq!(f, vec![s[0], [1.0, 3.0, 0.2, 0.4, 0.3, 0.1]]);
        let p = fit_samples(
            &s,
            FitSpace {
                inputs: InputSpace::Proximity,
                mirrored: false,
            },
            SpreadScale::Log,
        );
        assert_eq!(p[0][0], 5.0);
        assert_eq!(&p[0][4..], &[0.1f64.ln(), 0.3f64.ln()]);
    }
}
