//! Perception update costs (target: occupancy + costmap update ≤ 1 ms on one core).
//!
//! Input: a Kinect-like depth scan of the wall_left doorway from 1.5 m before the door
//! (320 × 240 rays, voxel-decimated at 5 cm, as a costmap is fed) and the six IR rays.
//!
//! - `occupancy_update`: recentre (a one-cell move), decay, integrate the depth scan and the
//!   IR rays.
//! - `costmap_update`: inflation (exact distance transform) of the 120 × 120 window.
//! - `occupancy_and_costmap_update`: both, as one perception tick.
//! - `features`: d_l, d_f, d_r.

use std::hint::black_box;

use blendchair::chair::ChairParams;
use blendchair::geom::Pose2;
use blendchair::perception::costmap::{Costmap, CostmapParams};
use blendchair::perception::features::{self, FeatureParams};
use blendchair::perception::occupancy::{OccupancyGrid, OccupancyParams};
use blendchair::perception::synthetic::{SyntheticCamera, SyntheticIr};
use blendchair::scene::Scene;
use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec2;

fn bench(c: &mut Criterion) {
    let scene = Scene::load("scenes/wall_left.ron").expect("the scene loads");
    let chair = ChairParams::default();
    let pose = Pose2::new(0.1, 1.5, 85f32.to_radians());
    let camera = SyntheticCamera::default();
    let points = camera.points(&scene, pose);
    let origin = camera.origin(pose);
    let rays = SyntheticIr::default().rays(&scene, pose, &chair);
    eprintln!(
        "depth scan: {} decimated points, {} IR rays",
        points.len(),
        rays.len()
    );
    let mut grid =
        OccupancyGrid::new(OccupancyParams::default(), pose.position()).expect("valid parameters");
    for _ in 0..5 {
        grid.integrate_depth(origin, &points);
        grid.integrate_ir(&rays);
    }
    let mut costmap =
        Costmap::from_grid(&grid, CostmapParams::default(), &chair).expect("valid parameters");
    let step = Vec2::new(0.0, 0.05);
    let mut flip = false;
    let mut tick = |grid: &mut OccupancyGrid| {
        // Move the window by one cell back and forth so recentring shifts data every time.
        flip = !flip;
        grid.recenter(pose.position() + if flip { step } else { Vec2::ZERO });
        grid.decay(0.2);
        grid.integrate_depth(black_box(origin), black_box(&points));
        grid.integrate_ir(black_box(&rays));
    };
    c.bench_function("perception/occupancy_update", |b| {
        b.iter(|| tick(&mut grid))
    });
    c.bench_function("perception/costmap_update", |b| {
        b.iter(|| costmap.update(black_box(&grid)))
    });
    c.bench_function("perception/occupancy_and_costmap_update", |b| {
        b.iter(|| {
            tick(&mut grid);
            costmap.update(&grid);
        })
    });
    let fp = FeatureParams::default();
    c.bench_function("perception/features", |b| {
        b.iter(|| {
            black_box(features::compute(
                black_box(&grid),
                black_box(pose),
                &chair,
                &fp,
            ))
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
