//! Doorway detection speed: a full 640×480 Kinect cloud of a paper scene → detections
//! (issue target: ≤ 15 ms on one core).

use std::hint::black_box;

use blendchair::doorway::{DetectorParams, detect};
use blendchair::scene::Scene;
use blendchair::sensors::depth::{DepthCameraParams, capture};
use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn bench_doorway(c: &mut Criterion) {
    let params = DetectorParams::default();
    for name in ["open_doorway", "wall_left", "hallway", "closed_door"] {
        let scene = Scene::load(format!("scenes/{name}.ron")).unwrap();
        let cloud = capture(
            &scene,
            scene.start,
            &DepthCameraParams::default(),
            &mut ChaCha8Rng::seed_from_u64(1),
        );
        c.bench_function(&format!("doorway_detect_640x480_{name}"), |b| {
            b.iter(|| detect(black_box(&cloud), &params))
        });
    }
}

criterion_group!(benches, bench_doorway);
criterion_main!(benches);
