//! Doorway detection speed: a full 640×480 Kinect cloud of a paper scene → detections
//! (issue target: ≤ 15 ms on one core); and the accumulating detector with six frames of
//! evidence.

use std::hint::black_box;

use blendchair::doorway::{DetectorParams, DoorwayAccumulator, detect};
use blendchair::geom::Pose2;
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

/// The accumulating detector as the simulation calls it: one frame at 2 Hz while the chair
/// turns in place, with the last 3 s of frames' evidence summed (six frames).
fn bench_accumulate(c: &mut Criterion) {
    let params = DetectorParams::default();
    let scene = Scene::load("scenes/open_doorway.ron").unwrap();
    let poses: Vec<Pose2> = (0..6)
        .map(|k| {
            let s = scene.start;
            Pose2::new(s.x, s.y, s.theta + (k as f32 - 2.5) * 0.12)
        })
        .collect();
    let clouds: Vec<_> = poses
        .iter()
        .map(|p| {
            capture(
                &scene,
                *p,
                &DepthCameraParams::default(),
                &mut ChaCha8Rng::seed_from_u64(1),
            )
        })
        .collect();
    let mut acc = DoorwayAccumulator::new();
    let mut t = 0.0;
    for (cl, p) in clouds.iter().zip(&poses) {
        acc.detect(cl, *p, t, &params);
        t += 0.5;
    }
    let mut k = 0;
    c.bench_function("doorway_accumulate_640x480_open_doorway_turning", |b| {
        b.iter(|| {
            let r = acc.detect(black_box(&clouds[k % 6]), poses[k % 6], t, &params);
            k += 1;
            t += 0.5;
            r
        })
    });
}

/// Re-detection of a tracked doorway 3.5 m ahead (open_doorway): the full frame against the
/// region of interest around the doorway (issue 15), capture included in both.
fn bench_roi(c: &mut Criterion) {
    use blendchair::doorway::roi_columns;
    use blendchair::sensors::depth::{PointCloud, capture_columns_into};
    let params = DetectorParams::default();
    let cam = DepthCameraParams::default();
    let scene = Scene::load("scenes/open_doorway.ron").unwrap();
    let pose = Pose2::new(0.0, 3.0 - 3.5 - cam.mount_x_m, std::f32::consts::FRAC_PI_2);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let full = capture(&scene, pose, &cam, &mut rng);
    let mut acc = DoorwayAccumulator::new();
    let door = acc
        .detect(&full, pose, 0.0, &params)
        .best()
        .copied()
        .unwrap();
    let cols = roi_columns(&full.camera, pose, &door.to_world(pose), &params).unwrap();
    let mut t = 0.5;
    c.bench_function("doorway_redetect_full_open_doorway_3.5m", |b| {
        b.iter(|| {
            let cloud = capture(&scene, pose, &cam, &mut rng);
            t += 0.5;
            acc.detect(black_box(&cloud), pose, t, &params)
        })
    });
    let mut acc = DoorwayAccumulator::new();
    let mut cloud = PointCloud::dropout(&cam.camera_model());
    c.bench_function("doorway_redetect_roi_open_doorway_3.5m", |b| {
        b.iter(|| {
            let r = capture_columns_into(&scene, pose, &cam, &mut rng, &mut cloud, cols.clone());
            t += 0.5;
            let r = r.start as usize..r.end as usize;
            acc.detect_columns(black_box(&cloud), pose, t, &params, r)
        })
    });
}

criterion_group!(benches, bench_doorway, bench_accumulate, bench_roi);
criterion_main!(benches);
