//! Learning from demonstration: the demonstration format, EM, GMR, the model file and the
//! `train` / `gmr` command handlers (issue 6).

use std::path::Path;

use blendchair::InputError;
use blendchair::geom::Pose2;
use blendchair::learning::demo::{self, DemoMeta, DemoRow, DemoSource, DemoWriter, SpeedClass};
use blendchair::learning::gmm::{self, EmParams, Gmm, Sample};
use blendchair::learning::gmr::{CovarianceMode, Gmr};
use blendchair::learning::model::ModelFile;
use blendchair::learning::{Components, synthetic};
use nalgebra::{Matrix2, Matrix4, Matrix6, SMatrix, Vector2, Vector4, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

// The command handlers live in the binary crate; they only use the library's public API, so
// they compile here too and can be tested without spawning the binary.
#[path = "../../src/cli/gmr.rs"]
#[allow(dead_code)]
mod gmr_cli;
#[path = "../../src/cli/train.rs"]
#[allow(dead_code)]
mod train_cli;

/// A random SPD matrix: A Aᵀ · scale + floor · I.
fn random_spd(rng: &mut ChaCha8Rng, scale: f64, floor: f64) -> Matrix6<f64> {
    let a = Matrix6::from_fn(|_, _| rng.random_range(-1.0..1.0));
    a * a.transpose() * scale + Matrix6::identity() * floor
}

/// Samples from N(mean, cov).
fn sample_normal(rng: &mut ChaCha8Rng, mean: &Vector6<f64>, cov: &Matrix6<f64>) -> Sample {
    let l = nalgebra::Cholesky::new(*cov).unwrap().l();
    let z = Vector6::from_fn(|_, _| StandardNormal.sample(rng));
    (mean + l * z).into()
}

struct Truth {
    priors: [f64; 3],
    means: [Vector6<f64>; 3],
    covs: [Matrix6<f64>; 3],
}

fn known_mixture(rng: &mut ChaCha8Rng) -> Truth {
    let means = [
        Vector6::new(0.5, 1.0, 0.5, 0.2, 0.1, 0.0),
        Vector6::new(2.5, 3.0, 2.5, 0.3, 0.6, 0.2),
        Vector6::new(1.0, 2.0, 3.0, 0.7, 0.0, 0.5),
    ];
    let covs = [
        random_spd(rng, 0.01, 0.002),
        random_spd(rng, 0.02, 0.002),
        random_spd(rng, 0.01, 0.003),
    ];
    Truth {
        priors: [0.5, 0.3, 0.2],
        means,
        covs,
    }
}

fn sample_mixture(truth: &Truth, n: usize, rng: &mut ChaCha8Rng) -> Vec<Sample> {
    (0..n)
        .map(|_| {
            let u: f64 = rng.random();
            let k = if u < truth.priors[0] {
                0
            } else if u < truth.priors[0] + truth.priors[1] {
                1
            } else {
                2
            };
            sample_normal(rng, &truth.means[k], &truth.covs[k])
        })
        .collect()
}

/// The permutation of fitted components that best matches the true means.
fn match_components(fit: &Gmm, truth: &Truth) -> [usize; 3] {
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let cost = |p: &[usize; 3]| -> f64 {
        (0..3)
            .map(|t| (Vector6::from(fit.mean(p[t])) - truth.means[t]).norm())
            .sum()
    };
    *perms
        .iter()
        .min_by(|a, b| cost(a).total_cmp(&cost(b)))
        .unwrap()
}

#[test]
fn em_recovers_a_known_three_component_mixture() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let truth = known_mixture(&mut rng);
    let samples = sample_mixture(&truth, 3000, &mut rng);
    let fit = gmm::fit(&samples, &EmParams::default()).unwrap();
    assert_eq!(fit.k(), 3);
    let perm = match_components(&fit, &truth);
    for (t, &k) in perm.iter().enumerate() {
        let mean_err = (Vector6::from(fit.mean(k)) - truth.means[t]).amax();
        assert!(mean_err < 0.03, "component {t}: mean off by {mean_err}");
        assert!(
            (fit.priors()[k] - truth.priors[t]).abs() < 0.03,
            "component {t}: prior {} vs {}",
            fit.priors()[k],
            truth.priors[t]
        );
        let c = fit.covariance(k);
        let cov_err = Matrix6::from_fn(|r, s| c[r][s] - truth.covs[t][(r, s)]).amax();
        let cov_scale = truth.covs[t].amax();
        assert!(
            cov_err < 0.2 * cov_scale,
            "component {t}: covariance off by {cov_err} (scale {cov_scale})"
        );
    }
    let report = fit.fit_report().unwrap();
    assert!(report.converged);
    assert_eq!(
        report.restart_log_likelihoods.len(),
        EmParams::default().restarts
    );
    // The vectorised E-step and the plain density evaluation agree.
    assert!(
        (report.log_likelihood - fit.log_likelihood(&samples)).abs()
            < 1e-10 * report.log_likelihood.abs()
    );
}

#[test]
fn bic_chooses_three_components_for_a_three_component_mixture() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let truth = known_mixture(&mut rng);
    let samples = sample_mixture(&truth, 1500, &mut rng);
    let params = EmParams {
        restarts: 2,
        ..EmParams::default()
    };
    let (best, scores) = gmm::fit_auto_k(&samples, 1..=5, &params).unwrap();
    assert_eq!(best.k(), 3, "BIC scores: {scores:?}");
    assert_eq!(
        scores.iter().map(|s| s.0).collect::<Vec<_>>(),
        vec![1, 2, 3, 4, 5]
    );
}

#[test]
fn em_log_likelihood_never_decreases() {
    let samples = demo::samples(&synthetic::demos(6, 150, 3));
    let mut long_traces = 0;
    for seed in 0..4 {
        let params = EmParams {
            restarts: 1,
            seed,
            tolerance: 1e-9,
            ..EmParams::default()
        };
        let fit = gmm::fit(&samples, &params).unwrap();
        let trace = &fit.fit_report().unwrap().trace;
        for w in trace.windows(2) {
            assert!(
                w[1] >= w[0] - 1e-9 * w[0].abs(),
                "seed {seed}: log-likelihood fell from {} to {}",
                w[0],
                w[1]
            );
        }
        assert!(
            trace.last().unwrap() > &trace[0],
            "seed {seed}: EM did not improve on its initialisation"
        );
        if trace.len() > 5 {
            long_traces += 1;
        }
    }
    assert!(long_traces > 0, "the traces are too short to show anything");
}

#[test]
fn a_floored_fit_runs_past_its_dips_and_returns_the_best_mixture_it_saw() {
    // The shipped demonstrations in the signed form's floored space: the floored M-step is
    // not an exact maximisation and the log-likelihood dips on the way.
    let demos = demo::load_demo_dir("assets/demos").unwrap();
    let samples =
        blendchair::learning::signed::embed(&blendchair::learning::signed::signed_samples(&demos));
    let mut went_on = 0;
    for seed in 0..3 {
        let params = blendchair::learning::form_em_params(
            blendchair::learning::Form::Signed,
            &EmParams {
                restarts: 1,
                seed,
                ..EmParams::default()
            },
        );
        let fit = gmm::fit(&samples, &params).unwrap();
        let report = fit.fit_report().unwrap();
        let best = report
            .trace
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(
            report.log_likelihood, best,
            "seed {seed}: {:?}",
            report.trace
        );
        assert!(
            (fit.log_likelihood(&samples) - best).abs() < 1e-9 * best.abs(),
            "seed {seed}: the returned mixture is not the best one evaluated"
        );
        // A dip larger than the tolerance, with iterations after it.
        let n = samples.len() as f64;
        let dips = report
            .trace
            .windows(2)
            .enumerate()
            .filter(|(_, w)| (w[0] - w[1]) / n > params.tolerance * (w[1] / n).abs().max(1.0));
        if dips.map(|(i, _)| i).any(|i| i + 2 < report.trace.len()) {
            went_on += 1;
        }
    }
    assert!(went_on > 0, "no run went on past a dip");
}

#[test]
fn the_same_seed_gives_the_same_model() {
    let samples = demo::samples(&synthetic::demos(4, 100, 1));
    let a = gmm::fit(&samples, &EmParams::default()).unwrap();
    let b = gmm::fit(&samples, &EmParams::default()).unwrap();
    assert_eq!(a, b);
}

/// A Gmm with one component N(mean, cov).
fn single(mean: Vector6<f64>, cov: Matrix6<f64>) -> Gmm {
    Gmm::new(
        vec![1.0],
        vec![mean.into()],
        vec![std::array::from_fn(|r| {
            std::array::from_fn(|c| cov[(r, c)])
        })],
    )
    .unwrap()
}

#[test]
fn one_component_gmr_equals_the_gaussian_conditional() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let cov = random_spd(&mut rng, 0.5, 0.05);
    let mean = Vector6::new(1.0, 2.0, 1.5, 0.4, 0.2, 0.1);
    let g = single(mean, cov);
    // The closed form, through explicit inverses (a different route from the Cholesky one).
    let s_ii: Matrix4<f64> = cov.fixed_view::<4, 4>(0, 0).into();
    let s_oi: SMatrix<f64, 2, 4> = cov.fixed_view::<2, 4>(4, 0).into();
    let s_oo: Matrix2<f64> = cov.fixed_view::<2, 2>(4, 4).into();
    let inv = s_ii.try_inverse().unwrap();
    let cond_cov = s_oo - s_oi * inv * s_oi.transpose();
    for mode in [CovarianceMode::Paper, CovarianceMode::TotalVariance] {
        let gmr = Gmr::new(&g, mode).unwrap();
        for x in [
            [1.0, 2.0, 1.5, 0.4],
            [0.3, 3.1, 0.8, 0.7],
            [2.0, 0.5, 2.5, 0.1],
        ] {
            let xv = Vector4::from(x);
            let cond_mean: Vector2<f64> =
                mean.fixed_rows::<2>(4) + s_oi * inv * (xv - mean.fixed_rows::<4>(0));
            let p = gmr.predict(x);
            for r in 0..2 {
                assert!(
                    (p.mean[r] - cond_mean[r]).abs() < 1e-10,
                    "mean {r}: {} vs {}",
                    p.mean[r],
                    cond_mean[r]
                );
                for s in 0..2 {
                    assert!((p.covariance[r][s] - cond_cov[(r, s)]).abs() < 1e-10);
                }
            }
            let q = gmr.query(x.map(|v| v as f32));
            for r in 0..2 {
                assert!((f64::from(q.mean[r]) - cond_mean[r]).abs() < 1e-5);
                assert!((f64::from(q.sigma[r]) - cond_cov[(r, r)].sqrt()).abs() < 1e-5);
            }
            // The Schur complement really is smaller than the output marginal (a '+' as
            // printed in Eq. 5 would make it larger).
            assert!(p.covariance[0][0] < s_oo[(0, 0)] && p.covariance[1][1] < s_oo[(1, 1)]);
        }
    }
}

#[test]
fn total_variance_is_never_below_the_paper_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let means = [
        [0.5, 1.0, 0.5, 0.2, 0.1, 0.0],
        [2.5, 3.0, 2.5, 0.5, 0.6, 0.3],
    ];
    let covs = [
        random_spd(&mut rng, 0.2, 0.01),
        random_spd(&mut rng, 0.2, 0.01),
    ];
    let to_rows = |c: &Matrix6<f64>| std::array::from_fn(|r| std::array::from_fn(|s| c[(r, s)]));
    let g = Gmm::new(
        vec![0.6, 0.4],
        means.to_vec(),
        covs.iter().map(to_rows).collect(),
    )
    .unwrap();
    let paper = Gmr::new(&g, CovarianceMode::Paper).unwrap();
    let total = Gmr::new(&g, CovarianceMode::TotalVariance).unwrap();
    let mut strictly = 0;
    for i in 0..=20 {
        let s = i as f32 / 20.0;
        let x = [0.5 + 2.0 * s, 1.0 + 2.0 * s, 0.5 + 2.0 * s, 0.2 + 0.3 * s];
        let (p, t) = (paper.query(x), total.query(x));
        assert_eq!(p.mean, t.mean);
        for r in 0..2 {
            assert!(
                t.sigma[r] >= p.sigma[r],
                "at {x:?}: total {} < paper {}",
                t.sigma[r],
                p.sigma[r]
            );
        }
        if t.sigma[0] > p.sigma[0] * 1.01 {
            strictly += 1;
        }
    }
    assert!(
        strictly > 0,
        "between the components the spread of the means must add variance"
    );
}

fn assert_finite_gmm(g: &Gmm, samples: &[Sample]) {
    for k in 0..g.k() {
        assert!(g.priors()[k].is_finite());
        assert!(g.mean(k).iter().all(|v| v.is_finite()));
        assert!(g.covariance(k).iter().flatten().all(|v| v.is_finite()));
    }
    assert!(g.log_likelihood(samples).is_finite());
    assert!(g.bic(samples).is_finite());
    for mode in [CovarianceMode::Paper, CovarianceMode::TotalVariance] {
        let gmr = Gmr::new(g, mode).unwrap();
        for x in samples.iter().take(50) {
            let q = gmr.query([x[0], x[1], x[2], x[3]].map(|v| v as f32));
            assert!(
                q.mean.iter().chain(&q.sigma).all(|v| v.is_finite()),
                "{q:?}"
            );
        }
    }
}

#[test]
fn degenerate_data_fits_without_nan() {
    // Nobody ever turned right: every ω_r = 0.
    let mut demos = synthetic::demos(4, 100, 2);
    for d in &mut demos {
        for r in &mut d.rows {
            r.omega_r = 0.0;
        }
    }
    let no_right = demo::samples(&demos);
    let g = gmm::fit(&no_right, &EmParams::default()).unwrap();
    assert_finite_gmm(&g, &no_right);
    // The learned σ_r is (almost) zero: the variance that was never shown is not granted.
    let gmr = Gmr::new(&g, CovarianceMode::Paper).unwrap();
    assert!(gmr.query([1.0, 1.5, 1.0, 0.3]).sigma[1] < 2e-3);

    // Two distinct points, each repeated: K is capped at 2.
    let dup: Vec<Sample> = (0..200)
        .map(|i| {
            if i % 2 == 0 {
                [1.0, 2.0, 1.0, 0.3, 0.2, 0.0]
            } else {
                [2.0, 1.0, 2.0, 0.5, 0.0, 0.4]
            }
        })
        .collect();
    let g = gmm::fit(&dup, &EmParams::default()).unwrap();
    assert_eq!(g.k(), 2);
    assert_finite_gmm(&g, &dup);

    // Fewer points than dimensions, and a single point.
    let few: Vec<Sample> = vec![
        [1.0, 2.0, 1.0, 0.3, 0.2, 0.0],
        [1.5, 2.5, 0.7, 0.4, 0.0, 0.1],
        [0.9, 1.1, 1.3, 0.5, 0.1, 0.0],
    ];
    let g = gmm::fit(&few, &EmParams::default()).unwrap();
    assert_finite_gmm(&g, &few);
    let one = vec![[1.0, 2.0, 1.0, 0.3, 0.2, 0.0]];
    let g = gmm::fit(&one, &EmParams::default()).unwrap();
    assert_eq!(g.k(), 1);
    assert_finite_gmm(&g, &one);

    // Every point identical in every column.
    let same = vec![[0.0; 6]; 10];
    assert_finite_gmm(&gmm::fit(&same, &EmParams::default()).unwrap(), &same);
}

#[test]
fn far_away_and_non_finite_queries_give_finite_output() {
    let samples = demo::samples(&synthetic::demos(4, 100, 4));
    let g = gmm::fit(&samples, &EmParams::default()).unwrap();
    for mode in [CovarianceMode::Paper, CovarianceMode::TotalVariance] {
        let gmr = Gmr::new(&g, mode).unwrap();
        let queries = [
            [100.0, 100.0, 100.0, 5.0],
            [1e6, -1e6, 1e6, 0.0],
            [1e30, 1e30, -1e30, 1e30],
            [f32::MAX, f32::MAX, f32::MAX, f32::MAX],
            [f32::NAN, 1.0, 1.0, 0.3],
            [f32::INFINITY, 1.0, 1.0, 0.3],
        ];
        for out in gmr.query_batch(&queries) {
            assert!(
                out.mean.iter().chain(&out.sigma).all(|v| v.is_finite()),
                "{mode:?}: {out:?}"
            );
            assert!(out.sigma.iter().all(|s| *s >= 0.0));
        }
    }
}

/// The ratios σ(tight, slow)/σ(open, slow) and σ(open, fast)/σ(open, slow), per side.
fn sigma_ratios(gmr: &Gmr) -> ([f32; 2], [f32; 2]) {
    let open_slow = gmr.query([2.3, 2.8, 2.3, 0.25]).sigma;
    let tight_slow = gmr.query([0.5, 0.6, 0.5, 0.25]).sigma;
    let open_fast = gmr.query([2.3, 2.8, 2.3, 0.6]).sigma;
    let ratio = |a: [f32; 2]| [a[0] / open_slow[0], a[1] / open_slow[1]];
    (ratio(tight_slow), ratio(open_fast))
}

#[test]
fn gmr_sigma_is_narrower_in_tight_spaces_and_at_higher_speed() {
    // The synthetic teacher's true ratios of the ω spread are 0.23 (tight/open) and 0.44
    // (fast/slow). Every sample lies on the plane ω_r = 0 or ω_l = 0, so EM spends
    // components on the turning direction; the spread between those components is what the
    // total-variance form adds, and with it even K = 3 follows the trend.
    let demos = synthetic::demos(12, 360, 2024);
    let samples = demo::samples(&demos);
    for (k, bound) in [(3, 0.9), (8, 0.7)] {
        let g = gmm::fit(
            &samples,
            &EmParams {
                components: k,
                ..EmParams::default()
            },
        )
        .unwrap();
        let gmr = Gmr::new(&g, CovarianceMode::TotalVariance).unwrap();
        let (tight, fast) = sigma_ratios(&gmr);
        for side in 0..2 {
            assert!(
                tight[side] < bound,
                "K={k}, side {side}: σ tight/open = {}",
                tight[side]
            );
            assert!(
                fast[side] < bound,
                "K={k}, side {side}: σ fast/slow = {}",
                fast[side]
            );
        }
    }
}

fn meta() -> DemoMeta {
    let mut m = DemoMeta::new(
        "wall_right",
        Pose2::new(0.0, 0.3, std::f32::consts::FRAC_PI_2),
        SpeedClass::Slow,
        DemoSource::Teacher,
    );
    m.exit = Some(Pose2::new(1.2, 4.5, 0.6));
    m.seed = Some(17);
    m.notes = "a test".into();
    m
}

fn row(i: usize) -> DemoRow {
    let w = 0.3 * (i as f32 * 0.7).sin();
    DemoRow::from_state(
        i as f64 * 0.1,
        Pose2::new(0.01 * i as f32, 0.3 + 0.02 * i as f32, 1.5),
        [0.3, w],
        [0.29, w * 0.9],
        [1.0, 2.0 - 0.01 * i as f32, 1.1],
    )
}

#[test]
fn demo_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("demo_a.csv");
    let rows: Vec<DemoRow> = (0..30).map(row).collect();
    demo::write_demo(&path, &meta(), &rows).unwrap();
    let header = std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    assert_eq!(
        header,
        "t,x,y,theta,v_cmd,omega_cmd,v,omega,d_l,d_f,d_r,v_x,omega_l,omega_r"
    );
    let loaded = demo::load_demo(&path).unwrap();
    assert_eq!(loaded.name, "demo_a");
    // Written whole, the demonstration is marked complete; the rest is what was given.
    assert_eq!(
        loaded.meta,
        DemoMeta {
            complete: true,
            ..meta()
        }
    );
    assert_eq!(loaded.rows, rows);
    let samples = demo::samples(std::slice::from_ref(&loaded));
    assert_eq!(samples.len(), 30);
    assert_eq!(samples[3], rows[3].sample());
    assert!(rows.iter().any(|r| r.omega < 0.0) && rows.iter().any(|r| r.omega > 0.0));
    for r in &loaded.rows {
        assert_eq!(r.omega_l, r.omega.max(0.0));
        assert_eq!(r.omega_r, (-r.omega).max(0.0));
    }
    // A directory loads in name order.
    demo::write_demo(dir.path().join("demo_0.csv"), &meta(), &rows[..5]).unwrap();
    let all = demo::load_demo_dir(dir.path()).unwrap();
    assert_eq!(
        all.iter().map(|d| d.name.as_str()).collect::<Vec<_>>(),
        vec!["demo_0", "demo_a"]
    );
    assert_eq!(demo::samples(&all).len(), 35);
}

#[test]
fn an_interrupted_recording_keeps_every_complete_row() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rec.csv");
    let mut writer = DemoWriter::create(&path, &meta()).unwrap();
    for i in 0..17 {
        writer.push(&row(i)).unwrap();
    }
    // Simulate a crash: the writer is never dropped or finished.
    std::mem::forget(writer);
    let loaded = demo::load_demo(&path).unwrap();
    assert_eq!(loaded.rows.len(), 17);
    assert_eq!(loaded.rows[16], row(16));
    // And a normally dropped writer keeps its rows too.
    let path2 = dir.path().join("rec2.csv");
    {
        let mut writer = DemoWriter::create(&path2, &meta()).unwrap();
        writer.push(&row(0)).unwrap();
        writer.push(&row(1)).unwrap();
    }
    assert_eq!(demo::load_demo(&path2).unwrap().rows.len(), 2);
}

/// Writes `csv` (and a valid sidecar unless `sidecar` is false) and loads it.
fn load_text(dir: &Path, name: &str, csv: &str, sidecar: bool) -> Result<demo::Demo, InputError> {
    let path = dir.join(format!("{name}.csv"));
    std::fs::write(&path, csv).unwrap();
    if sidecar {
        std::fs::write(
            dir.join(format!("{name}.json")),
            serde_json::to_string(&meta()).unwrap(),
        )
        .unwrap();
    }
    demo::load_demo(&path)
}

#[test]
fn malformed_demonstrations_are_refused_with_file_and_place() {
    let dir = tempfile::tempdir().unwrap();
    let header = "t,x,y,theta,v_cmd,omega_cmd,v,omega,d_l,d_f,d_r,v_x,omega_l,omega_r";
    let good = "0,0,0.3,1.57,0.3,0.1,0.3,0.1,1,2,1,0.3,0.1,0";

    let e = load_text(
        dir.path(),
        "missing",
        "t,x,y,theta,v_cmd,omega_cmd,v,omega,d_l,d_r,omega_l,omega_r\n0,0,0,0,0,0,0,0,1,1,0,0\n",
        true,
    )
    .unwrap_err();
    assert!(e.path.ends_with("missing.csv"));
    assert_eq!(e.place, "line 1 (header)");
    assert!(
        e.message.contains("`d_f`") && e.message.contains("`v_x`"),
        "{}",
        e.message
    );

    let e = load_text(
        dir.path(),
        "nan",
        &format!("{header}\n{good}\n0.1,0,0.3,1.57,0.3,0.1,0.3,0.1,1,NaN,1,0.3,0.1,0\n"),
        true,
    )
    .unwrap_err();
    assert!(e.path.ends_with("nan.csv"));
    assert_eq!(e.place, "row 2 (line 3), column d_f");
    assert!(e.message.contains("not a finite number"), "{}", e.message);

    let e = load_text(
        dir.path(),
        "word",
        &format!("{header}\n{good}\n0.1,0,0.3,1.57,0.3,0.1,0.3,0.1,1,2,1,fast,0.1,0\n"),
        true,
    )
    .unwrap_err();
    assert_eq!(e.place, "row 2 (line 3), column v_x");
    assert!(e.message.contains("`fast` is not a number"));

    let e = load_text(dir.path(), "empty", "", true).unwrap_err();
    assert!(
        e.path.ends_with("empty.csv") && e.message.contains("empty"),
        "{e}"
    );

    let e = load_text(dir.path(), "header_only", &format!("{header}\n"), true).unwrap_err();
    assert!(e.message.contains("no data rows"), "{e}");

    let e = load_text(
        dir.path(),
        "short",
        &format!("{header}\n{good}\n0.1,0,0.3\n"),
        true,
    )
    .unwrap_err();
    assert!(e.place.starts_with("row 2"), "{e}");

    let e = load_text(
        dir.path(),
        "negative",
        &format!("{header}\n0,0,0.3,1.57,0.3,0.1,0.3,0.1,1,2,1,0.3,-0.1,0\n"),
        true,
    )
    .unwrap_err();
    assert_eq!(e.place, "row 1, column omega_l");

    let e = load_text(
        dir.path(),
        "no_sidecar",
        &format!("{header}\n{good}\n"),
        false,
    )
    .unwrap_err();
    assert!(e.path.ends_with("no_sidecar.csv"));
    assert!(
        e.message.contains("no_sidecar.json") && e.message.contains("missing"),
        "{e}"
    );

    std::fs::write(
        dir.path().join("bad_sidecar.json"),
        "{ \"format_version\": 1, \"scene\": 3 }",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("bad_sidecar.csv"),
        format!("{header}\n{good}\n"),
    )
    .unwrap();
    let e = demo::load_demo(dir.path().join("bad_sidecar.csv")).unwrap_err();
    assert!(
        e.path.ends_with("bad_sidecar.json") && e.place.starts_with("line 1, column"),
        "{e}"
    );

    // A directory with one bad file is refused, naming that file.
    let e = demo::load_demo_dir(dir.path()).unwrap_err();
    assert!(
        e.path
            .extension()
            .is_some_and(|x| x == "csv" || x == "json")
    );
    let empty_dir = tempfile::tempdir().unwrap();
    assert!(
        demo::load_demo_dir(empty_dir.path())
            .unwrap_err()
            .message
            .contains("no demonstrations")
    );
}

fn trained_model() -> (Gmm, ModelFile) {
    let samples = demo::samples(&synthetic::demos(4, 100, 8));
    let g = gmm::fit(&samples, &EmParams::default()).unwrap();
    let m = ModelFile::from_gmm(&g, None);
    (g, m)
}

#[test]
fn model_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.json");
    let (g, m) = trained_model();
    m.save(&path).unwrap();
    let loaded = ModelFile::load(&path).unwrap();
    // serde_json parses floats to within one unit in the last place, not always exactly.
    let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
    assert_eq!(loaded.feature_names, m.feature_names);
    assert!(
        loaded
            .priors
            .iter()
            .zip(&m.priors)
            .all(|(a, b)| close(*a, *b))
    );
    assert!(
        loaded
            .means
            .iter()
            .flatten()
            .zip(m.means.iter().flatten())
            .all(|(a, b)| close(*a, *b))
    );
    let flat = |c: &Vec<Vec<Vec<f64>>>| c.iter().flatten().flatten().copied().collect::<Vec<f64>>();
    assert_eq!(flat(&loaded.covariances).len(), 3 * 36);
    assert!(
        flat(&loaded.covariances)
            .iter()
            .zip(flat(&m.covariances))
            .all(|(a, b)| close(*a, b))
    );
    let g2 = loaded.to_gmm().unwrap();
    let (a, b) = (
        Gmr::new(&g, CovarianceMode::Paper).unwrap(),
        Gmr::new(&g2, CovarianceMode::Paper).unwrap(),
    );
    let via_loader = blendchair::learning::load_gmr(&path, CovarianceMode::Paper).unwrap();
    for x in [[1.0, 1.5, 1.0, 0.3], [0.5, 0.6, 0.5, 0.5]] {
        let (p, q, r) = (a.predict(x), b.predict(x), via_loader.predict(x));
        for i in 0..2 {
            assert!((p.mean[i] - q.mean[i]).abs() < 1e-12 && (p.mean[i] - r.mean[i]).abs() < 1e-12);
            assert!((p.covariance[i][i] - q.covariance[i][i]).abs() < 1e-12);
        }
    }
}

/// Saves a mutated copy of a valid model as raw JSON and returns the load error.
fn refuse(dir: &Path, name: &str, mutate: impl FnOnce(&mut serde_json::Value)) -> InputError {
    let (_, m) = trained_model();
    let mut v = serde_json::to_value(&m).unwrap();
    mutate(&mut v);
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
    let e = ModelFile::load(&path).unwrap_err();
    assert!(e.path.ends_with(format!("{name}.json")), "{e}");
    e
}

#[test]
fn malformed_model_files_are_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let e = refuse(d, "short_mean", |v| {
        v["means"][1].as_array_mut().unwrap().pop();
    });
    assert_eq!(e.place, "means[1]");
    let e = refuse(d, "missing_cov", |v| {
        v["covariances"].as_array_mut().unwrap().pop();
    });
    assert_eq!(e.place, "covariances");
    let e = refuse(d, "short_row", |v| {
        v["covariances"][0][3].as_array_mut().unwrap().pop();
    });
    assert_eq!(e.place, "covariances[0][3]");
    let e = refuse(d, "asymmetric", |v| {
        let x = v["covariances"][2][1][0].as_f64().unwrap();
        v["covariances"][2][1][0] = serde_json::json!(x + 0.01);
    });
    assert!(
        e.place.starts_with("covariances[2]") && e.message.contains("not symmetric"),
        "{e}"
    );
    let e = refuse(d, "indefinite", |v| {
        // A symmetric matrix with a large off-diagonal pair is not positive definite.
        let a = v["covariances"][0][0][0].as_f64().unwrap();
        let b = v["covariances"][0][1][1].as_f64().unwrap();
        let big = 3.0 * (a * b).sqrt();
        v["covariances"][0][0][1] = serde_json::json!(big);
        v["covariances"][0][1][0] = serde_json::json!(big);
    });
    assert_eq!(e.place, "covariances[0]");
    assert!(e.message.contains("positive definite"), "{e}");
    let e = refuse(d, "negative_variance", |v| {
        v["covariances"][1][4][4] = serde_json::json!(-0.1);
    });
    assert_eq!(e.place, "covariances[1][4][4]");
    let e = refuse(d, "priors", |v| {
        let p = v["priors"][0].as_f64().unwrap();
        v["priors"][0] = serde_json::json!(p - 0.1);
    });
    assert_eq!(e.place, "priors");
    assert!(e.message.contains("sum"), "{e}");
    let e = refuse(d, "nan", |v| {
        v["means"][0][2] = serde_json::Value::Null;
    });
    assert!(e.place.starts_with("line 1, column"), "{e}");
    let e = refuse(d, "names", |v| {
        v["feature_names"][4] = serde_json::json!("omega");
    });
    assert_eq!(e.place, "feature_names");
    let e = refuse(d, "inputs", |v| {
        v["input_indices"] = serde_json::json!([0, 1, 2]);
    });
    assert_eq!(e.place, "input_indices");
    let e = refuse(d, "version", |v| {
        v["format_version"] = serde_json::json!(99);
    });
    assert_eq!(e.place, "format_version");
    // Raw NaN is not JSON at all.
    std::fs::write(d.join("raw_nan.json"), "{\"priors\": [NaN]}").unwrap();
    let e = ModelFile::load(d.join("raw_nan.json")).unwrap_err();
    assert!(e.place.starts_with("line 1, column"), "{e}");
}

#[test]
fn a_model_is_never_saved_invalid() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.json");
    std::fs::write(&path, "OLD").unwrap();
    let (_, mut m) = trained_model();
    m.priors[0] = f64::NAN;
    assert!(m.save(&path).is_err());
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "OLD");
}

#[test]
fn train_command_fits_saves_and_never_overwrites_with_a_failed_fit() {
    let dir = tempfile::tempdir().unwrap();
    let demos_dir = dir.path().join("demos");
    for d in synthetic::demos(4, 80, 6) {
        demo::write_demo(demos_dir.join(format!("{}.csv", d.name)), &d.meta, &d.rows).unwrap();
    }
    let out = dir.path().join("model.json");
    let args = train_cli::TrainArgs {
        demos: demos_dir.clone(),
        out: out.clone(),
        components: Components::Fixed(3),
        seed: 0,
        form: blendchair::learning::Form::Paper,
        include_incomplete: false,
    };
    train_cli::run(&args).unwrap();
    let model = ModelFile::load(&out).unwrap();
    let training = model.training.as_ref().unwrap();
    assert_eq!(
        (training.n_samples, training.n_demos, training.components),
        (320, 4, 3)
    );
    assert_eq!(training.demos[0], "synthetic_00");

    // A broken demonstration: the fit fails and the existing model stays as it was.
    let before = std::fs::read(&out).unwrap();
    std::fs::write(demos_dir.join("synthetic_01.csv"), "t,x\n1,2\n").unwrap();
    let err = train_cli::run(&args).unwrap_err();
    let input = err
        .chain()
        .find_map(|e| e.downcast_ref::<InputError>())
        .expect("an InputError in the chain");
    assert!(input.path.ends_with("synthetic_01.csv"), "{input}");
    assert_eq!(std::fs::read(&out).unwrap(), before);

    // The gmr command answers queries from that model.
    let queries = dir.path().join("q.csv");
    std::fs::write(
        &queries,
        "d_l,d_f,d_r,v_x\n2.3,2.8,2.3,0.25\n0.5,0.6,0.5,0.25\n",
    )
    .unwrap();
    let results = dir.path().join("s.csv");
    let gmr_args = gmr_cli::GmrArgs {
        model: out.clone(),
        queries: queries.clone(),
        out: results.clone(),
        sigma_form: Some(blendchair::learning::Form::Paper),
    };
    gmr_cli::run(&gmr_args).unwrap();
    let text = std::fs::read_to_string(&results).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "d_l,d_f,d_r,v_x,mean_l,mean_r,sigma_l,sigma_r");
    assert_eq!(lines.len(), 3);
    let gmr = blendchair::learning::load_gmr(&out, CovarianceMode::Paper).unwrap();
    let expected = gmr.query([0.5, 0.6, 0.5, 0.25]);
    let fields: Vec<f32> = lines[2].split(',').map(|f| f.parse().unwrap()).collect();
    assert_eq!(
        fields[4..],
        [
            expected.mean[0],
            expected.mean[1],
            expected.sigma[0],
            expected.sigma[1]
        ]
    );

    // A bad query file is an InputError naming the file.
    std::fs::write(&queries, "d_l,d_f,v_x\n1,2,3\n").unwrap();
    let err = gmr_cli::run(&gmr_args).unwrap_err();
    let input = err
        .chain()
        .find_map(|e| e.downcast_ref::<InputError>())
        .expect("an InputError in the chain");
    assert!(
        input.path.ends_with("q.csv") && input.message.contains("`d_r`"),
        "{input}"
    );
}

#[test]
fn components_parse_from_the_command_line() {
    assert_eq!("3".parse::<Components>(), Ok(Components::Fixed(3)));
    assert_eq!("auto".parse::<Components>(), Ok(Components::Auto));
    assert!("0".parse::<Components>().is_err());
    assert!("three".parse::<Components>().is_err());
    assert_eq!(
        "total-variance".parse::<CovarianceMode>(),
        Ok(CovarianceMode::TotalVariance)
    );
}

#[test]
fn a_tiny_teach_campaign_writes_demonstrations_that_load() {
    use blendchair::teach::{TeachCampaign, TeachSpeed};
    let dir = tempfile::tempdir().unwrap();
    let campaign = TeachCampaign {
        per_scene: 2,
        ..TeachCampaign::new(vec!["scenes/open_doorway.ron".into()], dir.path())
    };
    let mut seen = Vec::new();
    let report = campaign.run(&mut |d| seen.push(d.clone())).unwrap();
    assert_eq!(
        report.demos, seen,
        "every demonstration is reported as it is written"
    );
    assert_eq!(report.demos.len(), 2);
    assert_eq!(report.demos[0].speed, TeachSpeed::Slow);
    assert_eq!(report.demos[1].speed, TeachSpeed::Moderate);
    let demos = demo::load_demo_dir(dir.path()).unwrap();
    assert_eq!(demos.len(), 2);
    for (d, s) in demos.iter().zip(&report.demos) {
        assert_eq!(d.meta.scene, "open_doorway");
        assert_eq!(d.meta.source, DemoSource::Teacher);
        assert_eq!(d.rows.len(), s.rows, "{}", s.file.display());
        assert!(s.rows > 100 && s.min_clearance > 0.0, "{s:?}");
    }
}

#[test]
fn a_teach_campaign_refuses_bad_scenes_as_input_and_bad_parameters_as_bugs() {
    use blendchair::error::ConfigError;
    use blendchair::teach::{TeachCampaign, TeachError};
    let dir = tempfile::tempdir().unwrap();
    let missing = TeachCampaign::new(vec![dir.path().join("nowhere.ron")], dir.path());
    assert!(matches!(
        blendchair::teach::campaign::run(&missing),
        Err(TeachError::Input(_))
    ));
    let closed = TeachCampaign::new(vec!["scenes/closed_door.ron".into()], dir.path());
    match blendchair::teach::campaign::run(&closed) {
        Err(TeachError::Input(e)) => assert_eq!(e.place, "target_doorway"),
        other => panic!("{other:?}"),
    }
    let mut broken = TeachCampaign::new(vec!["scenes/open_doorway.ron".into()], dir.path());
    broken.teacher.horizon = f32::NAN;
    match blendchair::teach::campaign::run(&broken) {
        Err(TeachError::Config(e)) => assert_eq!(e.parameter, "TeacherParams::horizon"),
        other => panic!("{other:?}"),
    }
    assert_eq!(ConfigError::EXIT_CODE, 1);
    assert_eq!(InputError::EXIT_CODE, 2);
    assert!(
        std::fs::read_dir(dir.path()).unwrap().next().is_none(),
        "nothing written"
    );
}

/// Issue 17: a killed recording (14 of 200 rows) was accepted by `train` silently. Now the
/// sidecar says `complete: false` until `finish`, `load_demo_dir` skips it and `train` lists it.
#[test]
fn an_interrupted_recording_is_marked_incomplete_and_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let rows: Vec<DemoRow> = demo::load_demo(Path::new("assets/demos/hallway_00.csv"))
        .unwrap()
        .rows
        .into_iter()
        .take(40)
        .collect();
    let meta = DemoMeta::new(
        "hallway",
        Pose2::default(),
        SpeedClass::Slow,
        DemoSource::Teacher,
    );
    demo::write_demo(dir.path().join("done.csv"), &meta, &rows).unwrap();
    {
        // Killed midway: rows pushed, never finished.
        let mut w = DemoWriter::create(dir.path().join("killed.csv"), &meta).unwrap();
        for r in &rows[..14] {
            w.push(r).unwrap();
        }
    }
    let all = demo::load_demo_dir_all(dir.path()).unwrap();
    let incomplete: Vec<&str> = all.incomplete().map(|d| d.name.as_str()).collect();
    assert_eq!(incomplete, ["killed"]);
    let loaded = demo::load_demo_dir(dir.path()).unwrap();
    assert_eq!(loaded.len(), 1);
    assert_eq!(loaded[0].name, "done");
    assert!(loaded[0].meta.complete);

    let out = dir.path().join("model.json");
    let run = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_blendchair"))
            .args(["train", "--demos"])
            .arg(dir.path())
            .arg("--out")
            .arg(&out)
            .args(extra)
            .output()
            .unwrap()
    };
    let skipped = run(&[]);
    let err = String::from_utf8_lossy(&skipped.stderr);
    assert!(skipped.status.success(), "{err}");
    assert!(err.contains("killed") && err.contains("skipped"), "{err}");
    assert!(String::from_utf8_lossy(&skipped.stdout).contains("from 1 demonstrations"));
    let included = run(&["--include-incomplete"]);
    assert!(included.status.success());
    assert!(String::from_utf8_lossy(&included.stdout).contains("from 2 demonstrations"));
    // A directory of incomplete demonstrations only is refused (exit 2), not fitted.
    std::fs::remove_file(dir.path().join("done.csv")).unwrap();
    assert_eq!(run(&[]).status.code(), Some(2));
}

/// Sidecars written before the flag existed count as complete.
#[test]
fn a_sidecar_without_the_complete_flag_is_a_finished_recording() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("old.csv");
    std::fs::copy("assets/demos/hallway_00.csv", &csv).unwrap();
    let mut meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string("assets/demos/hallway_00.json").unwrap())
            .unwrap();
    meta.as_object_mut().unwrap().remove("complete");
    std::fs::write(dir.path().join("old.json"), meta.to_string()).unwrap();
    assert!(demo::load_demo(&csv).unwrap().meta.complete);
}
