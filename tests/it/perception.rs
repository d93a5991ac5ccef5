//! Perception against scene geometry: the occupancy grid fed by ground-truth depth points
//! and IR rays, the inflated costmap against costmap_2d's formula, and the features
//! d_l, d_f, d_r against distances computed from the scene's solids.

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
fn occupancy_marks_walls_clears_free_space_and_keeps_unknown_apart() {
    let scene = load("open_doorway");
    let pose = scene.start;
    let grid = sensed_grid(&scene, pose, 4);
    let p = *grid.params();
    let half_diag = p.resolution * std::f32::consts::FRAC_1_SQRT_2;
    // Every occupied cell lies on a solid in the obstacle band (no phantom obstacles).
    let mut occupied = 0;
    for c in grid.occupied_cells() {
        let q = grid.geometry().cell_center(c);
        let d = scene.nearest_solid_distance(q, p.obstacle_min_z, p.obstacle_max_z);
        assert!(
            d <= half_diag + 1e-4,
            "occupied cell at {q} is {d} m from any solid"
        );
        occupied += 1;
    }
    assert!(occupied >= 30, "only {occupied} occupied cells");
    // The door wall's face beside the opening, in the camera's view, is marked.
    for x in [-0.9f32, -0.7, 0.7, 0.9] {
        assert_eq!(
            grid.state_at(Vec2::new(x, 2.93)),
            Some(CellState::Occupied),
            "door wall at x = {x}"
        );
    }
    // The approach and the opening are free.
    for y in [1.2f32, 1.8, 2.4, 2.8, 3.0] {
        assert_eq!(
            grid.state_at(Vec2::new(0.0, y)),
            Some(CellState::Free),
            "centre line at y = {y}"
        );
    }
    // Behind the chair nothing was ever observed: unknown, not free.
    for q in [Vec2::new(0.0, -0.7), Vec2::new(-1.5, -0.5)] {
        assert_eq!(grid.state_at(q), Some(CellState::Unknown), "{q}");
        assert_eq!(grid.occupancy_at(q), None);
    }
    // Occupancy stays a probability.
    for (_, _, occ) in grid.cells() {
        if let Some(o) = occ {
            assert!((0.0..=1.0).contains(&o));
        }
    }
    let (unknown, free, occ) = grid.counts();
    assert_eq!(unknown + free + occ, 120 * 120);
    assert!(
        unknown > 10000 && free > 1000,
        "unknown {unknown}, free {free}"
    );
}

#[test]
fn ir_rays_mark_their_hit_and_out_of_range_rays_only_clear() {
    let mut grid = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
    let hit = IrRay {
        origin: Vec2::ZERO,
        direction: Vec2::Y,
        range: Some(1.0),
        max_range: 1.5,
    };
    let miss = IrRay {
        origin: Vec2::ZERO,
        direction: -Vec2::Y,
        range: None,
        max_range: 1.5,
    };
    for _ in 0..2 {
        grid.integrate_ir(&[hit, miss]);
    }
    assert_eq!(
        grid.state_at(Vec2::new(0.01, 1.01)),
        Some(CellState::Occupied)
    );
    assert_eq!(grid.state_at(Vec2::new(0.01, 0.5)), Some(CellState::Free));
    assert_eq!(grid.state_at(Vec2::new(0.01, -1.4)), Some(CellState::Free));
    // Beyond the clearing range nothing is known, and no out-of-range ray marks.
    assert_eq!(
        grid.state_at(Vec2::new(0.01, -1.6)),
        Some(CellState::Unknown)
    );
    assert_eq!(grid.counts().2, 1);
}

#[test]
fn nan_and_infinite_readings_never_reach_the_grid() {
    let mut grid = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
    let bad = [
        Vec3::new(f32::NAN, 1.0, 0.5),
        Vec3::new(1.0, f32::INFINITY, 0.5),
        Vec3::new(1.0, 1.0, f32::NAN),
        Vec3::new(f32::NEG_INFINITY, 0.0, 0.5),
    ];
    let stats = grid.integrate_depth(Vec2::ZERO, &bad);
    assert_eq!(stats.rejected, bad.len());
    assert_eq!((stats.marked_cells, stats.cleared_cells), (0, 0));
    let stats = grid.integrate_depth(Vec2::new(f32::NAN, 0.0), &[Vec3::new(1.0, 0.0, 0.5)]);
    assert_eq!(stats.rejected, 1);
    let rays = [
        IrRay {
            origin: Vec2::ZERO,
            direction: Vec2::X,
            range: Some(f32::NAN),
            max_range: 1.5,
        },
        IrRay {
            origin: Vec2::new(f32::INFINITY, 0.0),
            direction: Vec2::X,
            range: Some(1.0),
            max_range: 1.5,
        },
        IrRay {
            origin: Vec2::ZERO,
            direction: Vec2::new(f32::NAN, 0.0),
            range: None,
            max_range: 1.5,
        },
        IrRay {
            origin: Vec2::ZERO,
            direction: Vec2::ZERO,
            range: Some(1.0),
            max_range: 1.5,
        },
    ];
    assert_eq!(grid.integrate_ir(&rays).rejected, rays.len());
    grid.decay(f32::NAN);
    grid.recenter(Vec2::new(f32::NAN, 1.0));
    assert_eq!(
        grid.counts(),
        (120 * 120, 0, 0),
        "the grid stays all unknown"
    );
    // Mixed with good points, only the good ones count.
    let stats = grid.integrate_depth(
        Vec2::ZERO,
        &[Vec3::new(1.0, 0.0, 0.5), Vec3::new(f32::NAN, 0.0, 0.5)],
    );
    assert_eq!((stats.rejected, stats.marked_cells), (1, 1));
}

#[test]
fn floor_and_points_above_the_chair_never_mark() {
    let mut grid = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
    let floor = Vec3::new(1.0, 0.0, 0.01);
    let lintel = Vec3::new(2.0, 0.0, 2.05);
    let in_band = Vec3::new(0.0, 1.5, 1.0);
    for _ in 0..3 {
        grid.integrate_depth(Vec2::ZERO, &[floor, lintel, in_band]);
    }
    assert_eq!(grid.state_at(floor.truncate()), Some(CellState::Free));
    assert_eq!(grid.state_at(lintel.truncate()), Some(CellState::Unknown));
    assert_eq!(grid.state_at(in_band.truncate()), Some(CellState::Occupied));
    assert_eq!(grid.counts().2, 1);
}

#[test]
fn decay_halves_the_evidence_per_half_life_and_remembers_a_jamb_for_seconds() {
    let p = OccupancyParams::default();
    let mut grid = OccupancyGrid::new(p, Vec2::ZERO).unwrap();
    let jamb = Vec3::new(1.0, 0.5, 0.8);
    for _ in 0..10 {
        grid.integrate_depth(Vec2::ZERO, &[jamb]);
    }
    let cell = grid.geometry().cell_of(jamb.truncate()).unwrap();
    assert_eq!(grid.log_odds(cell), p.max_log_odds);
    grid.decay(p.decay_half_life);
    assert!((grid.log_odds(cell) - 0.5 * p.max_log_odds).abs() < 1e-4);
    // A depth dropout: 1 s of 20 Hz ticks with no readings at all.
    let mut grid = OccupancyGrid::new(p, Vec2::ZERO).unwrap();
    for _ in 0..10 {
        grid.integrate_depth(Vec2::ZERO, &[jamb]);
    }
    for _ in 0..20 {
        grid.decay(0.05);
        grid.integrate_depth(Vec2::ZERO, &[]);
        grid.integrate_ir(&[]);
    }
    assert!(grid.occupied(cell), "a 1 s dropout forgets nothing");
    // A saturated cell stays occupied until its log-odds decays to the threshold.
    let t_occupied = p.decay_half_life * (p.max_log_odds / logit(p.occupied_threshold)).log2();
    assert!(
        t_occupied > 5.0,
        "jambs are remembered for {t_occupied} s, not several seconds"
    );
    let mut t = 1.0;
    while t + 0.05 < t_occupied - 0.1 {
        grid.decay(0.05);
        t += 0.05;
    }
    assert!(grid.occupied(cell), "still occupied at {t:.2} s");
    for _ in 0..6 {
        grid.decay(0.05);
    }
    assert!(
        !grid.occupied(cell),
        "forgotten after {:.2} s (expected {t_occupied:.2} s)",
        t + 0.3
    );
    assert_eq!(grid.state(cell), CellState::Free);
    // And much later it is unknown again, like every other cell.
    grid.decay(60.0);
    assert_eq!(grid.state(cell), CellState::Unknown);
    assert_eq!(grid.counts().0, 120 * 120);
}

#[test]
fn recentering_keeps_cells_on_the_floor_and_brings_in_unknown_cells() {
    let mut grid = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
    let obstacle = Vec3::new(1.0, 1.0, 0.5);
    grid.integrate_depth(Vec2::new(0.2, 0.2), &[obstacle]);
    grid.integrate_depth(Vec2::new(0.2, 0.2), &[obstacle]);
    assert_eq!(
        grid.state_at(obstacle.truncate()),
        Some(CellState::Occupied)
    );
    let origin = grid.geometry().origin();
    grid.recenter(Vec2::new(1.03, -0.51));
    // The origin moved by whole cells, the obstacle stayed where it was.
    let moved = grid.geometry().origin() - origin;
    let cells = moved / 0.05;
    assert!((cells - cells.round()).abs().max_element() < 1e-3);
    assert!((moved - Vec2::new(1.0, -0.55)).length() < 1e-4, "{moved}");
    assert_eq!(
        grid.state_at(obstacle.truncate()),
        Some(CellState::Occupied)
    );
    assert_eq!(
        grid.state_at(Vec2::new(0.6, 0.6)),
        Some(CellState::Free),
        "the cleared ray stays"
    );
    // The strip that entered on the east side is unknown.
    assert_eq!(grid.state_at(Vec2::new(3.9, 0.0)), Some(CellState::Unknown));
    // A jump farther than the window drops everything.
    grid.recenter(Vec2::new(20.0, 0.0));
    assert_eq!(grid.counts().0, 120 * 120);
}

#[test]
fn costmap_values_follow_the_inflation_formula_at_measured_distances() {
    let chair = ChairParams::default();
    let params = CostmapParams::default();
    for name in ["wall_left", "hallway"] {
        let scene = load(name);
        let grid =
            OccupancyGrid::from_scene(&scene, Vec2::new(0.0, 2.2), OccupancyParams::default())
                .unwrap();
        let costmap = Costmap::from_grid(&grid, params, &chair).unwrap();
        let g = *costmap.geometry();
        let lethal: Vec<Vec2> = grid.occupied_points().collect();
        assert!(!lethal.is_empty());
        for i in (0..g.len()).step_by(7) {
            let c = g.cell(i);
            let q = g.cell_center(c);
            // Whole-cell offsets, so the distance is exact.
            let d = lethal
                .iter()
                .map(|l| ((*l - q) / g.resolution).round().length() * g.resolution)
                .fold(f32::INFINITY, f32::min);
            if (d - params.inflation_radius).abs() < 1e-4 {
                continue;
            }
            let expected = if d < 1e-4 {
                LETHAL
            } else if d <= chair.inscribed_radius() {
                INSCRIBED
            } else if d <= params.inflation_radius {
                (252.0 * (-params.cost_scaling_factor * (d - chair.inscribed_radius())).exp()) as u8
            } else {
                0
            };
            let got = costmap.cost(c);
            // Distances are the same up to float rounding; allow one unit where the
            // truncation flips.
            assert!(
                got.abs_diff(expected) <= 1,
                "{name}: cell {c} at {q}, {d:.4} m from a lethal cell: cost {got}, expected {expected}"
            );
            assert!((costmap.distance_to_lethal(c) - d).abs() < 1e-3);
        }
        // The centre of the 0.86 m doorway (cell centres 0.40 m from the lethal jamb
        // cells) is passable: neither lethal nor inscribed.
        let door = costmap.cost_at(Vec2::new(0.01, 3.0)).unwrap();
        assert_eq!(
            door,
            inflation_cost(0.40, chair.inscribed_radius(), &params)
        );
        assert!(door < INSCRIBED);
    }
}

#[test]
fn unknown_cells_have_no_information_unless_an_obstacle_is_within_the_inscribed_radius() {
    let chair = ChairParams::default();
    let mut grid = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
    // One obstacle seen by an IR ray from the east, so the cells west of it stay unknown.
    let ray = IrRay {
        origin: Vec2::new(1.52, 0.02),
        direction: -Vec2::X,
        range: Some(0.5),
        max_range: 1.5,
    };
    grid.integrate_ir(&[ray]);
    grid.integrate_ir(&[ray]);
    let costmap = Costmap::from_grid(&grid, CostmapParams::default(), &chair).unwrap();
    let obstacle = Vec2::new(1.02, 0.02);
    assert_eq!(costmap.cost_at(obstacle), Some(LETHAL));
    // Unknown, 0.2 m west of it: inscribed. Unknown, 0.5 m west: no information.
    assert_eq!(
        costmap.cost_at(obstacle - Vec2::new(0.2, 0.0)),
        Some(INSCRIBED)
    );
    assert_eq!(
        costmap.cost_at(obstacle - Vec2::new(0.5, 0.0)),
        Some(NO_INFORMATION)
    );
    // Known free, 0.4 m east (on the ray): the formula.
    let east = costmap.cost_at(obstacle + Vec2::new(0.4, 0.0)).unwrap();
    assert_eq!(
        east,
        inflation_cost(0.4, chair.inscribed_radius(), &CostmapParams::default())
    );
}

/// Ground-truth feature distances: along lines across each region, the nearest entry
/// into a solid in the obstacle band, from the footprint's edge, within the grid's
/// window `(lo, hi)` (what lies beyond it is not in the grid).
fn true_features(
    scene: &Scene,
    pose: Pose2,
    chair: &ChairParams,
    cap: f32,
    window: (Vec2, Vec2),
) -> Features {
    let h = chair.half_extents();
    let solids: Vec<_> = scene
        .solids
        .iter()
        .filter(|s| s.overlaps_band(0.05, 1.35))
        .collect();
    let along = |origin_local: Vec2, dir_local: Vec2| {
        let o = pose.transform_point(origin_local);
        let d = pose.transform_vector(dir_local);
        // Where the line leaves the window.
        let exit = [
            (d.x, window.0.x - o.x, window.1.x - o.x),
            (d.y, window.0.y - o.y, window.1.y - o.y),
        ]
        .iter()
        .map(|&(dd, lo, hi)| {
            if dd > 0.0 {
                hi / dd
            } else if dd < 0.0 {
                lo / dd
            } else {
                f32::INFINITY
            }
        })
        .fold(f32::INFINITY, f32::min);
        solids
            .iter()
            .filter_map(|s| s.ray_interval(o, d).map(|(a, _)| a))
            .filter(|&a| a < exit)
            .fold(cap, f32::min)
    };
    let lines =
        |n: usize, half: f32| (0..=n).map(move |i| -half + 2.0 * half * i as f32 / n as f32);
    Features {
        d_f: lines(65, h.y)
            .map(|y| along(Vec2::new(h.x, y), Vec2::X))
            .fold(cap, f32::min),
        d_l: lines(105, h.x)
            .map(|x| along(Vec2::new(x, h.y), Vec2::Y))
            .fold(cap, f32::min),
        d_r: lines(105, h.x)
            .map(|x| along(Vec2::new(x, -h.y), -Vec2::Y))
            .fold(cap, f32::min),
    }
}

#[test]
fn features_match_scene_geometry_at_known_poses_in_the_four_scenes() {
    let chair = ChairParams::default();
    let fp = FeatureParams::default();
    let poses = [
        Pose2::new(0.0, 0.3, 90f32.to_radians()),
        Pose2::new(0.4, 1.5, 70f32.to_radians()),
        Pose2::new(0.0, 2.6, 90f32.to_radians()),
        // Inside the doorway.
        Pose2::new(0.0, 3.0, 90f32.to_radians()),
        // Past it, turned toward the side wall.
        Pose2::new(0.1, 3.9, 120f32.to_radians()),
    ];
    for name in PAPER_SCENES {
        let scene = load(name);
        for pose in poses {
            let grid =
                OccupancyGrid::from_scene(&scene, pose.position(), OccupancyParams::default())
                    .unwrap();
            let f = features::compute(&grid, pose, &chair, &fp);
            let g = grid.geometry();
            let t = true_features(
                &scene,
                pose,
                &chair,
                fp.max_distance,
                (g.origin(), g.max_corner()),
            );
            for (what, got, want) in [
                ("d_l", f.d_l, t.d_l),
                ("d_f", f.d_f, t.d_f),
                ("d_r", f.d_r, t.d_r),
            ] {
                assert!(
                    (got - want).abs() <= 2.0 * 0.05,
                    "{name} at ({:.2}, {:.2}, {:.0}°): {what} = {got:.3}, geometry says {want:.3}",
                    pose.x,
                    pose.y,
                    pose.theta.to_degrees()
                );
                assert!(got.is_finite() && (0.0..=fp.max_distance).contains(&got));
            }
        }
    }
    // Inside the 0.86 m doorway the jambs are 0.105 m from each side, nothing is ahead
    // within the corridor for wall_left's far side.
    let scene = load("wall_left");
    let pose = Pose2::new(0.0, 3.0, 90f32.to_radians());
    let grid =
        OccupancyGrid::from_scene(&scene, pose.position(), OccupancyParams::default()).unwrap();
    let f = features::compute(&grid, pose, &chair, &fp);
    assert!(
        (f.d_l - 0.105).abs() <= 0.05 && (f.d_r - 0.105).abs() <= 0.05,
        "{f:?}"
    );
}

/// A scene with one wall across the chair's way, `gap` metres ahead of its front.
fn wall_ahead_scene(gap: f32) -> Scene {
    let chair = ChairParams::default();
    let x = chair.length * 0.5 + gap + 0.06;
    let file = SceneFile {
        version: 1,
        name: "wall_ahead".into(),
        description: String::new(),
        walls: vec![Wall {
            from: (x, -2.0),
            to: (x, 2.0),
            thickness: 0.12,
            height: 2.4,
            doorways: vec![],
        }],
        obstacles: vec![],
        start: StartPose {
            x: 0.0,
            y: 0.0,
            theta_deg: 0.0,
        },
        target_doorway: None,
    };
    Scene::from_file(file, &chair).unwrap()
}

#[test]
fn a_wall_two_metres_ahead_gives_d_f_to_within_one_cell() {
    let chair = ChairParams::default();
    let fp = FeatureParams::default();
    let scene = wall_ahead_scene(2.0);
    // Sensed by the depth camera, at several sub-cell offsets of the chair.
    for dy in [0.0f32, 0.013, 0.031] {
        let pose = Pose2::new(0.0, dy, 0.0);
        let grid = sensed_grid(&scene, pose, 3);
        let f = features::compute(&grid, pose, &chair, &fp);
        assert!(
            (f.d_f - 2.0).abs() <= 0.05,
            "sensed d_f = {} at dy {dy}",
            f.d_f
        );
        assert_eq!((f.d_l, f.d_r), (fp.max_distance, fp.max_distance));
        let truth =
            OccupancyGrid::from_scene(&scene, pose.position(), OccupancyParams::default()).unwrap();
        let f = features::compute(&truth, pose, &chair, &fp);
        assert!((f.d_f - 2.0).abs() <= 0.05, "ground-truth d_f = {}", f.d_f);
    }
    // Turned 90° the same wall is on the right.
    let pose = Pose2::new(0.0, 0.0, 90f32.to_radians());
    let grid =
        OccupancyGrid::from_scene(&scene, pose.position(), OccupancyParams::default()).unwrap();
    let f = features::compute(&grid, pose, &chair, &fp);
    let want = 2.0 + chair.length * 0.5 - chair.width * 0.5;
    assert!((f.d_r - want).abs() <= 0.05, "d_r = {}, want {want}", f.d_r);
    assert_eq!((f.d_f, f.d_l), (fp.max_distance, fp.max_distance));
    // A non-finite pose gives the cap, never NaN.
    let f = features::compute(&grid, Pose2::new(f32::NAN, 0.0, 0.0), &chair, &fp);
    assert_eq!(f.to_array(), [fp.max_distance; 3]);
}

#[test]
fn grid_and_costmap_export_as_pgm_and_csv() {
    let scene = load("open_doorway");
    let grid = sensed_grid(&scene, scene.start, 2);
    let costmap =
        Costmap::from_grid(&grid, CostmapParams::default(), &ChairParams::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (gp, cp) = (dir.path().join("grid.pgm"), dir.path().join("costmap.pgm"));
    grid.write_pgm(&gp).unwrap();
    costmap.write_pgm(&cp).unwrap();
    for path in [&gp, &cp] {
        let bytes = std::fs::read(path).unwrap();
        let header = b"P5\n120 120\n255\n";
        assert_eq!(&bytes[..header.len()], header);
        assert_eq!(bytes.len(), header.len() + 120 * 120);
    }
    // North up: the first image row is the grid's northern row.
    let bytes = std::fs::read(&gp).unwrap();
    let first_row_pixel = bytes[15 + 60];
    let g = grid.geometry();
    let north = grid.occupancy(UVec2::new(60, 119));
    assert_eq!(
        first_row_pixel,
        north.map_or(205, |p| 254 - (p * 254.0).round() as u8)
    );
    grid.write_csv(&dir.path().join("grid.csv")).unwrap();
    costmap.write_csv(&dir.path().join("costmap.csv")).unwrap();
    let text = std::fs::read_to_string(dir.path().join("grid.csv")).unwrap();
    assert_eq!(text.lines().count(), 1 + g.len());
    assert!(text.starts_with("ix,iy,x,y,state,occupancy\n"));
    let text = std::fs::read_to_string(dir.path().join("costmap.csv")).unwrap();
    assert_eq!(text.lines().count(), 1 + g.len());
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
    ];
    for p in bad {
        let e = OccupancyGrid::new(p, Vec2::ZERO).unwrap_err();
        assert!(e.place.starts_with("occupancy."), "{e}");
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
