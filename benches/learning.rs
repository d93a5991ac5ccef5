//! Criterion benchmarks of the learning library (issue 6): EM on ~8,600 6-D samples with
//! K = 3 (target ≤ 20 ms; scikit-learn's GaussianMixture takes 0.21 s), one GMR query
//! (target ≤ 0.5 µs) and a batch of 1,000 queries. Run with `cargo bench --bench learning`.

use std::hint::black_box;

use blendchair::learning::demo;
use blendchair::learning::gmm::{self, EmParams};
use blendchair::learning::gmr::{CovarianceMode, Gmr, GmrOutput};
use blendchair::learning::synthetic;
use criterion::{Criterion, criterion_group, criterion_main};

/// 24 demonstrations of 360 rows: 8,640 samples, the size of the shipped teacher set.
fn samples() -> Vec<[f64; 6]> {
    demo::samples(&synthetic::demos(24, 360, 2024))
}

fn bench_em(c: &mut Criterion) {
    let samples = samples();
    let defaults = EmParams::default();
    let fitted = gmm::fit(&samples, &defaults).unwrap();
    let report = fitted.fit_report().unwrap();
    eprintln!(
        "EM on {} samples, K = {}: {} restarts, winning restart {} iterations (converged: {})",
        samples.len(),
        fitted.k(),
        defaults.restarts,
        report.iterations,
        report.converged
    );
    let mut group = c.benchmark_group("em");
    group.sample_size(20);
    group.bench_function("fit_8640x6_k3_default", |b| {
        b.iter(|| gmm::fit(black_box(&samples), &defaults).unwrap())
    });
    let single = EmParams {
        restarts: 1,
        ..EmParams::default()
    };
    group.bench_function("fit_8640x6_k3_one_restart", |b| {
        b.iter(|| gmm::fit(black_box(&samples), &single).unwrap())
    });
    group.finish();
}

fn bench_gmr(c: &mut Criterion) {
    let samples = samples();
    let fitted = gmm::fit(&samples, &EmParams::default()).unwrap();
    let queries: Vec<[f32; 4]> = samples
        .iter()
        .step_by(samples.len() / 1000)
        .take(1000)
        .map(|x| [x[0], x[1], x[2], x[3]].map(|v| v as f32))
        .collect();
    for (name, mode) in [
        ("paper", CovarianceMode::Paper),
        ("total_variance", CovarianceMode::TotalVariance),
    ] {
        let gmr = Gmr::new(&fitted, mode).unwrap();
        c.bench_function(&format!("gmr_query_{name}"), |b| {
            b.iter(|| gmr.query(black_box([1.2, 1.6, 0.9, 0.35])))
        });
        let mut out = vec![GmrOutput::default(); queries.len()];
        c.bench_function(&format!("gmr_batch_1000_{name}"), |b| {
            b.iter(|| gmr.query_batch_into(black_box(&queries), &mut out))
        });
    }
}

/// Issue 14: the live session's retrain after a kept demonstration, on 30 demonstrations
/// (the 24 shipped ones and 6 of them again, as a clinician's re-recordings): the fit of the
/// default form (target < 1 s), and the fit with the held-out score the HUD shows (four
/// leave-one-scene-out fits more).
fn bench_retrain(c: &mut Criterion) {
    use blendchair::learning::cv::{CvParams, cross_validate};
    use blendchair::learning::{Components, Form, train_form_from};
    let mut demos = demo::load_demo_dir("assets/demos").unwrap();
    let again: Vec<_> = demos.iter().take(6).cloned().collect();
    demos.extend(again);
    assert_eq!(demos.len(), 30);
    let em = EmParams::default();
    let mut group = c.benchmark_group("retrain");
    group.sample_size(10);
    group.bench_function("retrain_30_demonstrations_fit", |b| {
        b.iter(|| {
            train_form_from(black_box(&demos), Form::DEFAULT, Components::Fixed(3), &em).unwrap()
        })
    });
    let cv = CvParams {
        fixed_k: 3,
        more_ks: vec![],
        bic: None,
        forms: vec![Form::DEFAULT],
        diagnostics: false,
        ..CvParams::default()
    };
    group.bench_function("retrain_30_demonstrations_fit_and_held_out", |b| {
        b.iter(|| {
            let t = train_form_from(black_box(&demos), Form::DEFAULT, Components::Fixed(3), &em)
                .unwrap();
            let score = cross_validate(&demos, &cv).unwrap();
            (t.n_samples, score.rows.len())
        })
    });
    group.finish();
}

criterion_group!(benches, bench_em, bench_gmr, bench_retrain);
criterion_main!(benches);
