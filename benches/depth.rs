//! Depth camera speed: one 640×480 Kinect frame of a paper scene → organised point cloud
//! (issue target: ≤ 3 ms on one core), plus the voxel filter that feeds the costmap.

use std::hint::black_box;

use blendchair::scene::Scene;
use blendchair::sensors::depth::{DepthCameraParams, capture, capture_into, voxel_downsample};
use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn bench_depth(c: &mut Criterion) {
    let params = DepthCameraParams::default();
    for name in ["open_doorway", "hallway"] {
        let scene = Scene::load(format!("scenes/{name}.ron")).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut cloud = capture(&scene, scene.start, &params, &mut rng);
        c.bench_function(&format!("depth_capture_640x480_{name}"), |b| {
            b.iter(|| {
                capture_into(
                    black_box(&scene),
                    black_box(scene.start),
                    &params,
                    &mut rng,
                    &mut cloud,
                )
            })
        });
    }
    let scene = Scene::load("scenes/open_doorway.ron").unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let exact = DepthCameraParams {
        noise: blendchair::sensors::depth::AxialNoise {
            enabled: false,
            ..Default::default()
        },
        quantisation: blendchair::sensors::depth::DisparityQuantisation {
            enabled: false,
            ..Default::default()
        },
        ..params
    };
    let mut cloud = capture(&scene, scene.start, &exact, &mut rng);
    c.bench_function("depth_capture_640x480_open_doorway_noise_free", |b| {
        b.iter(|| {
            capture_into(
                black_box(&scene),
                black_box(scene.start),
                &exact,
                &mut rng,
                &mut cloud,
            )
        })
    });
    let cloud = capture(&scene, scene.start, &params, &mut rng);
    c.bench_function("voxel_downsample_640x480_5cm", |b| {
        b.iter(|| voxel_downsample(black_box(&cloud), 0.05))
    });
}

criterion_group!(benches, bench_depth);
criterion_main!(benches);
