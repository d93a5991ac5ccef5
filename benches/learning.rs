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

criterion_group!(benches, bench_em, bench_gmr);
criterion_main!(benches);
