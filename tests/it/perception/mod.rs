//! Perception against scene geometry: the occupancy grid fed by ground-truth depth points
//! and IR rays, the inflated costmap against costmap_2d's formula, and the features
//! d_l, d_f, d_r against distances computed from the scene's solids.
//!
//! One module per concern: `occupancy` (the grid), `costmap` (inflation and export) and
//! `distances` (the features d_l, d_f, d_r); the shared scene helpers and the parameter
//! checks are here.

mod costmap;
mod distances;
mod occupancy;

use blendchair::chair::ChairParams;
use blendchair::geom::Pose2;
use blendchair::perception::costmap::{
    Costmap, CostmapParams, INSCRIBED, LETHAL, NO_INFORMATION, inflation_cost,
};
use blendchair::perception::features::{self, FeatureParams, Features};
use blendchair::perception::occupancy::{CellState, IrRay, OccupancyGrid, OccupancyParams, logit};
use blendchair::perception::synthetic::{SyntheticCamera, SyntheticIr};
use blendchair::scene::{Scene, SceneFile, StartPose, Wall};
use glam::{UVec2, Vec2, Vec3};

const PAPER_SCENES: [&str; 4] = ["open_doorway", "wall_left", "wall_right", "hallway"];

fn load(name: &str) -> Scene {
    Scene::load(format!("scenes/{name}.ron")).unwrap()
}

/// A grid centred on the chair after `scans` depth and IR scans from `pose`.
fn sensed_grid(scene: &Scene, pose: Pose2, scans: usize) -> OccupancyGrid {
    let chair = ChairParams::default();
    let camera = SyntheticCamera::default();
    let points = camera.points(scene, pose);
    let rays = SyntheticIr::default().rays(scene, pose, &chair);
    let mut grid = OccupancyGrid::new(OccupancyParams::default(), pose.position()).unwrap();
    for _ in 0..scans {
        grid.integrate_depth(camera.origin(pose), &points);
        grid.integrate_ir(&rays);
    }
    grid
}

#[test]
fn parameters_that_make_no_sense_are_rejected_with_the_field_named() {
    let bad = [
        OccupancyParams {
            resolution: 0.0,
            ..Default::default()
        },
        OccupancyParams {
            size: f32::NAN,
            ..Default::default()
        },
        OccupancyParams {
            obstacle_min_z: 2.0,
            ..Default::default()
        },
        OccupancyParams {
            occupied_threshold: 0.3,
            ..Default::default()
        },
        OccupancyParams {
            decay_half_life: 0.0,
            ..Default::default()
        },
        OccupancyParams {
            ir_hit_depth_m: -0.01,
            ..Default::default()
        },
    ];
    for p in bad {
        let e = OccupancyGrid::new(p, Vec2::ZERO).unwrap_err();
        assert!(e.place.starts_with("occupancy."), "{e}");
    }
    for reach in [-0.1, f32::NAN, f32::INFINITY] {
        let p = OccupancyParams {
            ir_occupied_clearing_m: Some(reach),
            ..Default::default()
        };
        let e = OccupancyGrid::new(p, Vec2::ZERO).unwrap_err();
        assert_eq!(e.place, "occupancy.ir_occupied_clearing_m", "{e}");
    }
    let e = Costmap::new(
        CostmapParams {
            inflation_radius: -1.0,
            ..Default::default()
        },
        &ChairParams::default(),
    )
    .unwrap_err();
    assert_eq!(e.place, "costmap.inflation_radius");
}
