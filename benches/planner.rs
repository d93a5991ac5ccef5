//! One local-planner cycle in a doorway scene (target ≤ 1 ms on one core).
//!
//! - `cycle_cached`: what runs on most 20 Hz cycles: the costmap is unchanged since the
//!   last cycle, so the Dijkstra field and footprint tables are reused; the grid path
//!   descent, the rollouts and their scoring run.
//! - `cycle_after_costmap_update`: the cycle after a costmap update (5 Hz, every fourth
//!   cycle): the field and the footprint tables are rebuilt too.
//! - `costmap_update_and_cycle`: the costmap's inflation plus that cycle.
//! - `field_only`: the Dijkstra field alone.
//! - `cycle_cached_exhaustive`: `cycle_cached` with every target's rollout run in order
//!   (`LocalPlanner::set_exhaustive`): what bounding out targets by their end's score saves.

use std::hint::black_box;

use blendchair::chair::ChairParams;
use blendchair::geom::Pose2;
use blendchair::perception::costmap::{Costmap, CostmapParams};
use blendchair::perception::occupancy::{OccupancyGrid, OccupancyParams};
use blendchair::planner::path::{FieldParams, NavField};
use blendchair::planner::{LocalPlanner, PlannerParams, PlannerStatus};
use blendchair::scene::Scene;
use criterion::{Criterion, criterion_group, criterion_main};

fn setup() -> (OccupancyGrid, Costmap, LocalPlanner, Pose2, Pose2) {
    let scene = Scene::load("scenes/wall_left.ron").expect("the scene loads");
    let chair = ChairParams::default();
    // Approaching the 0.86 m door, 1 m before it and a little off its axis.
    let pose = Pose2::new(0.15, 1.9, 80f32.to_radians());
    let truth = scene.truth.expect("the scene names its doorway");
    let g = truth.center + truth.normal;
    let goal = Pose2::new(g.x, g.y, truth.normal.to_angle());
    let grid = OccupancyGrid::from_scene(&scene, pose.position(), OccupancyParams::default())
        .expect("valid parameters");
    let costmap =
        Costmap::from_grid(&grid, CostmapParams::default(), &chair).expect("valid parameters");
    let planner = LocalPlanner::new(PlannerParams::default(), chair);
    (grid, costmap, planner, pose, goal)
}

fn bench(c: &mut Criterion) {
    let (grid, mut costmap, mut planner, pose, goal) = setup();
    let vel = (0.3, 0.1);
    assert_eq!(
        planner.plan(&costmap, pose, vel, goal).status,
        PlannerStatus::Driving
    );
    c.bench_function("planner/cycle_cached", |b| {
        b.iter(|| black_box(planner.plan(black_box(&costmap), black_box(pose), vel, goal)))
    });
    let mut exhaustive = LocalPlanner::new(PlannerParams::default(), ChairParams::default());
    exhaustive.set_exhaustive(true);
    assert_eq!(
        exhaustive.plan(&costmap, pose, vel, goal),
        planner.plan(&costmap, pose, vel, goal)
    );
    c.bench_function("planner/cycle_cached_exhaustive", |b| {
        b.iter(|| black_box(exhaustive.plan(black_box(&costmap), black_box(pose), vel, goal)))
    });
    let d = PlannerParams::default();
    let fp = FieldParams {
        cost_weight: d.cost_weight,
        unknown_penalty: d.unknown_penalty,
        approach_length: d.approach_length,
        approach_rate: d.approach_rate,
    };
    c.bench_function("planner/field_only", |b| {
        b.iter(|| black_box(NavField::compute(black_box(&costmap), goal, &fp).is_ok()))
    });
    let mut other = costmap.clone();
    c.bench_function("planner/cycle_after_costmap_update", |b| {
        b.iter(|| {
            // Alternate between two costmaps with different revisions so that every cycle
            // sees a new one and rebuilds its field.
            std::mem::swap(&mut costmap, &mut other);
            other.update(&grid);
            black_box(planner.plan(black_box(&costmap), black_box(pose), vel, goal))
        })
    });
    c.bench_function("planner/costmap_update_and_cycle", |b| {
        b.iter(|| {
            costmap.update(black_box(&grid));
            black_box(planner.plan(&costmap, black_box(pose), vel, goal))
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
