//! The occupancy grid fed by ground-truth depth points and IR rays: marking, clearing,
//! rejected readings, decay and recentring.

use super::*;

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

/// The sub-cell detail (4 × 4 bits per 5 cm cell) of the cell under `p`.
fn detail_of(grid: &OccupancyGrid, p: Vec2) -> u16 {
    let g = grid.geometry();
    grid.detail()[g.index(g.cell_of(p).unwrap())]
}

#[test]
fn sub_cell_detail_records_where_in_its_cell_a_hit_fell() {
    use blendchair::perception::occupancy::DETAIL_FULL;
    // The cell [0.50, 0.55) × [0.20, 0.25): points only in its low-x, high-y corner
    // (sub-cell (0, 3) → bit 12) and in sub-cell (2, 3) → bit 14.
    let detail = [
        Vec3::new(0.502, 0.247, 0.5),
        Vec3::new(0.505, 0.245, 0.9),
        Vec3::new(0.528, 0.240, 0.5),
        // Outside the obstacle band: records nothing.
        Vec3::new(0.545, 0.205, 0.01),
    ];
    let centroid = [Vec3::new(0.51, 0.245, 0.6)];
    let mut grid = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
    grid.integrate_depth_detailed(Vec2::ZERO, &centroid, &detail, None);
    let at = Vec2::new(0.52, 0.22);
    assert_eq!(grid.state_at(at), Some(CellState::Occupied));
    assert_eq!(detail_of(&grid, at), (1 << 12) | (1 << 14));
    // More scans only add sub-cells.
    grid.integrate_depth_detailed(Vec2::ZERO, &centroid, &[Vec3::new(0.548, 0.202, 0.5)], None);
    assert_eq!(detail_of(&grid, at), (1 << 12) | (1 << 14) | (1 << 3));
    // A scan without detail leaves the cells it marks solid throughout.
    let mut plain = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
    plain.integrate_depth(Vec2::ZERO, &centroid);
    assert_eq!(detail_of(&plain, at), DETAIL_FULL);
    // So does a centroid with no detail point in its cell, and the detail switched off.
    let mut other = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
    other.integrate_depth_detailed(Vec2::ZERO, &[Vec3::new(0.9, 0.9, 0.5)], &detail, None);
    assert_eq!(detail_of(&other, Vec2::new(0.9, 0.9)), DETAIL_FULL);
    let off = OccupancyParams {
        sub_cell_detail: false,
        ..OccupancyParams::default()
    };
    let mut off = OccupancyGrid::new(off, Vec2::ZERO).unwrap();
    off.integrate_depth_detailed(Vec2::ZERO, &centroid, &detail, None);
    assert_eq!(detail_of(&off, at), DETAIL_FULL);
    // Recentring carries a cell's detail with it; forgetting the cell drops it.
    grid.recenter(Vec2::new(0.5, -0.35));
    assert_eq!(detail_of(&grid, at), (1 << 12) | (1 << 14) | (1 << 3));
    grid.decay(120.0);
    assert_eq!(grid.state_at(at), Some(CellState::Unknown));
    assert_eq!(detail_of(&grid, at), 0);
}

#[test]
fn an_ir_hit_records_the_last_stretch_of_its_beam_and_a_too_near_one_the_whole_cell() {
    use blendchair::perception::occupancy::DETAIL_FULL;
    let mut grid = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
    // Along +x at y = 0.0125 (sub-row 1 of row [0, 0.05)), hitting at x = 1.035: the
    // last 2 cm, x ∈ [1.015, 1.035], lie in the cell [1.00, 1.05) and cross its sub-cells
    // 1 (x ∈ [1.0125, 1.025)) and 2 (x ∈ [1.025, 1.0375)) of sub-row 1.
    let ray = IrRay {
        origin: Vec2::new(0.0, 0.0187),
        direction: Vec2::X,
        range: Some(1.035),
        max_range: 1.5,
    };
    grid.integrate_ir(&[ray]);
    let at = Vec2::new(1.02, 0.02);
    assert_eq!(grid.state_at(at), Some(CellState::Occupied));
    assert_eq!(detail_of(&grid, at), (1 << 5) | (1 << 6));
    let near = IrRay {
        origin: Vec2::new(0.0, 0.52),
        direction: Vec2::X,
        range: Some(0.0),
        max_range: 1.5,
    };
    grid.integrate_ir(&[near]);
    assert_eq!(detail_of(&grid, Vec2::new(0.01, 0.52)), DETAIL_FULL);
}

/// Issue 13, guarded stress runs: what no sensor can re-observe beside the chair is kept.
/// A low box 0.6 m ahead of a chair that stands against it for 30 s: with the hold zone
/// (`hold_radius_m` 1.15 m, the camera's blind distance; off by default) neither decay nor the camera's rays to the wall
/// behind it (passing over the box at about the camera's height) take it out of the map;
/// without the zone both do. Outside the zone a cell decays and is cleared as before.
#[test]
fn a_box_beside_the_chair_is_neither_forgotten_nor_erased_by_rays_passing_over_it() {
    let p = OccupancyParams {
        hold_radius_m: 1.15,
        ..OccupancyParams::default()
    };
    let chair = Vec2::ZERO;
    // Points at cell centres, each wall point straight behind its box as the camera sees it.
    let camera = Vec2::new(0.35, 0.025);
    let near_box = Vec3::new(0.625, 0.025, 0.4);
    let far_box = Vec3::new(2.025, 1.025, 0.4);
    let behind = |b: Vec3| (camera + (b.truncate() - camera) * 1.5).extend(1.0);
    let (wall_behind_near, wall_behind_far) = (behind(near_box), behind(far_box));
    let run = |hold: Option<(Vec2, f32)>| {
        let mut grid = OccupancyGrid::new(p, chair).unwrap();
        for _ in 0..10 {
            grid.integrate_depth_detailed(camera, &[near_box, far_box], &[], hold);
        }
        // 30 s at the costmap's 5 Hz: the camera sees only the walls behind the boxes.
        for _ in 0..150 {
            grid.decay_holding(0.2, hold);
            grid.integrate_depth_detailed(camera, &[wall_behind_near, wall_behind_far], &[], hold);
        }
        (
            grid.state_at(near_box.truncate()),
            grid.state_at(far_box.truncate()),
        )
    };
    let (near, far) = run(Some((chair, p.hold_radius_m)));
    assert_eq!(
        near,
        Some(CellState::Occupied),
        "the box beside the chair is kept"
    );
    assert_eq!(
        far,
        Some(CellState::Free),
        "outside the zone rays clear as before"
    );
    let (near, _) = run(None);
    assert_eq!(
        near,
        Some(CellState::Free),
        "without the zone the rays erase it"
    );
    // Decay alone, with no rays: held inside, forgotten outside.
    let mut grid = OccupancyGrid::new(p, chair).unwrap();
    for _ in 0..10 {
        grid.integrate_depth(camera, &[near_box, far_box]);
    }
    for _ in 0..150 {
        grid.decay_holding(0.2, Some((chair, p.hold_radius_m)));
    }
    assert_eq!(
        grid.state_at(near_box.truncate()),
        Some(CellState::Occupied)
    );
    assert_eq!(grid.state_at(far_box.truncate()), Some(CellState::Unknown));
}

/// BARN (issue 16): a 1 m post the camera (1.1 m up) saw at 2 m, now within its 0.8 m blind
/// zone, with rays to clutter behind it passing over its top. They leave it in the map; with
/// the 2-D rule (`height_aware_clearing: false`) they erased it, and the planner drove into
/// it. A ray that passes the post's cell *below* its top (toward the floor beyond) does
/// clear it: nothing was there to stop it.
#[test]
fn a_ray_passing_over_a_posts_top_leaves_it_and_one_passing_below_clears_it() {
    let camera = Vec3::new(0.0, 0.025, 1.1);
    let post = Vec3::new(1.025, 0.025, 0.95);
    // Beyond the post, on the same bearing: clutter 3 m out at 1.15 m (the ray passes the
    // post at about 1.12 m), and a floor point 1.5 m out (passing it at about 0.35 m).
    let high = Vec3::new(3.025, 0.025, 1.15);
    let floor = Vec3::new(1.525, 0.025, 0.0);
    let run = |height_aware: bool, beyond: Vec3| {
        let p = OccupancyParams {
            height_aware_clearing: height_aware,
            ..OccupancyParams::default()
        };
        let mut grid = OccupancyGrid::new(p, Vec2::ZERO).unwrap();
        for _ in 0..5 {
            grid.integrate_depth_from(camera, &[post], &[], None);
        }
        assert_eq!(grid.state_at(post.truncate()), Some(CellState::Occupied));
        for _ in 0..20 {
            grid.integrate_depth_from(camera, &[beyond], &[], None);
        }
        grid.state_at(post.truncate())
    };
    assert_eq!(
        run(true, high),
        Some(CellState::Occupied),
        "passed over: kept"
    );
    assert_eq!(
        run(false, high),
        Some(CellState::Free),
        "the 2-D rule erases it"
    );
    assert_eq!(
        run(true, floor),
        Some(CellState::Free),
        "passed below: cleared"
    );
    // Without the sensor's height (`integrate_depth_detailed`) rays clear as before.
    let mut grid = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
    for _ in 0..5 {
        grid.integrate_depth_detailed(camera.truncate(), &[post], &[], None);
    }
    for _ in 0..20 {
        grid.integrate_depth_detailed(camera.truncate(), &[high], &[], None);
    }
    assert_eq!(grid.state_at(post.truncate()), Some(CellState::Free));
}

/// IR beams at their mount height: a low box one of them marked keeps that height as its
/// top, so the camera's rays over it leave it, while the same beam at its own height,
/// finding nothing there any more, clears it (with every IR ray clearing what it crosses,
/// `ir_occupied_clearing_m: None`; by default a beam without a return lowers no occupied
/// cell: see `an_ir_beam_lowers_an_occupied_cell_only_near_its_hit`).
#[test]
fn an_ir_hit_holds_the_beams_height_against_rays_over_it() {
    let p = OccupancyParams {
        ir_occupied_clearing_m: None,
        ..OccupancyParams::default()
    };
    let mut grid = OccupancyGrid::new(p, Vec2::ZERO).unwrap();
    let ir_height = 0.3;
    let hit = IrRay {
        origin: Vec2::new(0.0, 0.025),
        direction: Vec2::X,
        range: Some(0.6),
        max_range: 1.5,
    };
    for _ in 0..5 {
        grid.integrate_ir_at(&[hit], ir_height);
    }
    let at = Vec2::new(0.61, 0.025);
    assert_eq!(grid.state_at(at), Some(CellState::Occupied));
    // The camera's rays to a wall 3 m out pass over it at about 1.1 m.
    let camera = Vec3::new(-0.5, 0.025, 1.1);
    for _ in 0..20 {
        grid.integrate_depth_from(camera, &[Vec3::new(2.525, 0.025, 1.1)], &[], None);
    }
    assert_eq!(
        grid.state_at(at),
        Some(CellState::Occupied),
        "seen over: kept"
    );
    let gone = IrRay { range: None, ..hit };
    for _ in 0..20 {
        grid.integrate_ir_at(&[gone], ir_height);
    }
    assert_eq!(
        grid.state_at(at),
        Some(CellState::Free),
        "the beam clears it"
    );
}

/// A depth ray that returned "too near" (issue 16, BARN world 270): something stands on
/// its first minimum range, where exactly not known. The never-observed cells under it
/// become suspect (still unknown); a cell observed free is not suspected, a stretch that
/// leaves the obstacle band (it may have met the floor) or crosses an occupied cell (that
/// explains it) suspects nothing, observing a cell ends its suspicion, and with
/// `mark_too_near` off nothing is suspected.
#[test]
fn a_too_near_ray_suspects_the_unobserved_cells_under_it_and_nothing_else() {
    let camera = Vec3::new(0.0, 0.025, 0.35);
    // Level, 0.8 m: inside the band (0.05–1.35 m) all the way.
    let level = (camera, Vec3::new(0.8, 0.025, 0.35));
    // Down to the floor within its minimum range: the floor may be what it met.
    let to_floor = (camera, Vec3::new(0.0, 0.8, 0.0));
    let run = |mark: bool, seen_free: bool| {
        let p = OccupancyParams {
            mark_too_near: mark,
            ..OccupancyParams::default()
        };
        let mut grid = OccupancyGrid::new(p, Vec2::ZERO).unwrap();
        if seen_free {
            // A floor point 0.45 m out on the same bearing clears the stretch up to it.
            grid.integrate_depth_from(camera, &[Vec3::new(0.45, 0.025, 0.0)], &[], None);
        }
        let stats = grid.integrate_too_near(&[level, to_floor]);
        (grid, stats)
    };
    let suspect = |g: &OccupancyGrid, x: f32, y: f32| g.is_suspect_at(Vec2::new(x, y)).unwrap();
    let (grid, stats) = run(true, false);
    assert_eq!(stats.ignored, 1, "the stretch to the floor is skipped");
    for x in [0.1f32, 0.4, 0.75] {
        assert!(suspect(&grid, x, 0.025), "x = {x}");
        assert_eq!(grid.state_at(Vec2::new(x, 0.025)), Some(CellState::Unknown));
    }
    assert!(!suspect(&grid, 0.025, 0.5), "under the floor stretch");
    assert!(!suspect(&grid, 1.0, 0.025), "beyond the minimum range");
    assert_eq!(
        grid.occupied_cells().count(),
        0,
        "nothing is marked occupied"
    );
    let (grid, _) = run(true, true);
    assert!(!suspect(&grid, 0.2, 0.025), "observed free");
    assert!(suspect(&grid, 0.7, 0.025));
    // An occupied cell on the stretch (a post seen before, 0.6 m out) explains the return.
    let on = OccupancyParams {
        mark_too_near: true,
        ..OccupancyParams::default()
    };
    let mut grid = OccupancyGrid::new(on, Vec2::ZERO).unwrap();
    let post = Vec3::new(0.625, 0.025, 0.3);
    for _ in 0..3 {
        grid.integrate_depth_from(Vec3::new(-1.0, 0.025, 0.35), &[post], &[], None);
    }
    let stats = grid.integrate_too_near(&[level]);
    assert_eq!((stats.marked_cells, stats.ignored), (0, 1));
    assert!(!suspect(&grid, 0.775, 0.025));
    let (grid, stats) = run(false, false);
    assert_eq!(stats.marked_cells, 0);
    assert!(!suspect(&grid, 0.4, 0.025));
    // Observing a cell ends its suspicion; an unobserved one's fades as evidence does.
    let (mut grid, _) = run(true, false);
    grid.integrate_depth_from(camera, &[Vec3::new(0.3, 0.025, 0.0)], &[], None);
    assert!(!suspect(&grid, 0.2, 0.025) && suspect(&grid, 0.6, 0.025));
    grid.decay(60.0);
    assert!(!suspect(&grid, 0.6, 0.025), "forgotten");
}

/// The same in the simulation (issue 16, BARN world 270): a Jackal whose camera (0.35 m
/// up, 0.8 m minimum range) has a post just inside the edge of its view, 0.4 m away, and
/// nothing else to see. The post's pixels are "too near": with `mark_too_near` the unknown
/// cells toward it are suspect after the first costmap update, and only those; without,
/// nothing is, and the planner's blind-sweep rule would let the robot creep into it.
#[test]
fn a_post_inside_the_cameras_minimum_range_is_suspected_in_the_simulation() {
    use blendchair::config::robot::Robot;
    use blendchair::input::UserSpec;
    use blendchair::sim::Sim;
    use std::sync::Arc;
    let text = r#"(version: 1, name: "post", walls: [],
        obstacles: [Cylinder(center: (0.55, -0.25), radius: 0.075, height: 0.5)],
        start: (x: 0.0, y: 0.0, theta_deg: 0.0))"#;
    let jackal = Robot::Jackal.config();
    let file: SceneFile = ron::from_str(text).unwrap();
    let scene = Arc::new(Scene::from_file(file, &jackal.chair).unwrap());
    let run = |mark: bool| {
        let mut config = jackal.clone();
        config.perception.occupancy.mark_too_near = mark;
        let s = config.sim_config();
        let user = UserSpec::parse("idle", None, None, None)
            .unwrap()
            .build_with(&s.chair, s.rates.control_hz, &config.users)
            .unwrap();
        let mut sim = Sim::new(scene.clone(), s, user).unwrap();
        sim.run_for(0.5);
        let grid = &sim.perception().unwrap().grid;
        let g = *grid.geometry();
        (0..g.len())
            .map(|i| g.cell(i))
            .filter(|&c| grid.is_suspect(c))
            .map(|c| g.cell_center(c))
            .collect::<Vec<_>>()
    };
    let suspects = run(true);
    let post = Vec2::new(0.55, -0.25);
    assert!(
        suspects.iter().any(|q| q.distance(post) <= 0.075 + 0.05),
        "the post's edge is suspect: {suspects:?}"
    );
    // Every suspect cell lies in the wedge from the camera (x = 0.2) toward the post,
    // within the minimum range (0.8 m of optical depth: 0.91 m along the edge of the
    // 57° view) and a cell.
    let camera = Vec2::new(0.2, 0.0);
    for q in &suspects {
        let bearing = (*q - camera).to_angle().to_degrees();
        assert!(
            (-48.0..=-20.0).contains(&bearing) && q.distance(camera) <= 0.97,
            "a suspect cell off the post's bearings at {q} ({bearing:.1}°)"
        );
    }
    assert!(run(false).is_empty());
}

/// Issue 13, guarded stress runs (`hallway-13-0138`): a side beam passing a jamb's corner
/// 1 cm away crossed the corner's cell through its free part and erased it; the chair's
/// corner then met the jamb where the map held nothing. A ray clears a cell with occupied
/// evidence only where it crosses the sub-cells its hits fell in
/// (`OccupancyParams::clear_through_detail`); off, it clears any cell it crosses.
#[test]
fn a_ray_through_the_free_part_of_a_cell_leaves_the_hits_recorded_in_it() {
    // The hit of a beam along +x at y = 0.0187 records sub-cells 1 and 2 of sub-row 1 of
    // the cell [1.00, 1.05) × [0, 0.05) (see
    // `an_ir_hit_records_the_last_stretch_of_its_beam_and_a_too_near_one_the_whole_cell`).
    let hit = IrRay {
        origin: Vec2::new(0.0, 0.0187),
        direction: Vec2::X,
        range: Some(1.035),
        max_range: 1.5,
    };
    let at = Vec2::new(1.02, 0.02);
    // Beams that see nothing within range: one along sub-row 3 (y = 0.045), beside the
    // hits, and one along the first beam's own line, through them.
    let beside = IrRay {
        origin: Vec2::new(0.0, 0.045),
        range: None,
        ..hit
    };
    let through = IrRay { range: None, ..hit };
    for (on, ray, kept) in [
        (true, beside, true),
        (true, through, false),
        (false, beside, false),
    ] {
        // Every IR ray clearing what it crosses, as before the rule of
        // `ir_occupied_clearing_m`, which would keep the cell from both beams.
        let p = OccupancyParams {
            clear_through_detail: on,
            ir_occupied_clearing_m: None,
            ..OccupancyParams::default()
        };
        let mut grid = OccupancyGrid::new(p, Vec2::ZERO).unwrap();
        for _ in 0..3 {
            grid.integrate_ir(&[hit]);
        }
        assert_eq!(grid.state_at(at), Some(CellState::Occupied));
        for _ in 0..20 {
            grid.integrate_ir(&[ray]);
        }
        let state = grid.state_at(at);
        assert_eq!(
            state == Some(CellState::Occupied),
            kept,
            "rule {on}, beam at y = {}: {state:?}",
            ray.origin.y
        );
        // The beam beside the hits still clears the cells before and after the hit's cell.
        assert_eq!(
            grid.state_at(Vec2::new(0.52, ray.origin.y)),
            Some(CellState::Free)
        );
    }
}

/// Issue 13, `multi-door-23-0163` (guarded stress): an IR beam that slid off a jamb's
/// corner into the opening ("no return") erased the corner's cell, and a blended turn met
/// the jamb there. By default (`ir_occupied_clearing_m` 0.1 m) an IR beam lowers a cell
/// with occupied evidence only within 0.1 m of its hit — a reading that came out short is
/// still undone by the next — and a beam without a return lowers none; the unknown and
/// free cells either crosses are cleared as before. With `None` every beam clears every
/// cell it crosses.
#[test]
fn an_ir_beam_lowers_an_occupied_cell_only_near_its_hit() {
    // A wall cell at x ∈ [1.00, 1.05), marked by a beam along y = 0.025.
    let wall = IrRay {
        origin: Vec2::new(0.0, 0.025),
        direction: Vec2::X,
        range: Some(1.02),
        max_range: 1.5,
    };
    let at = Vec2::new(1.02, 0.025);
    // Readings 6 cm short mark the cell before the wall's.
    let short = IrRay {
        range: Some(0.96),
        ..wall
    };
    let before = Vec2::new(0.97, 0.025);
    // Beams crossing the wall's cell: one finding nothing within range, one hitting 0.4 m
    // beyond the cell.
    let gone = IrRay {
        range: None,
        ..wall
    };
    let far = IrRay {
        range: Some(1.45),
        ..wall
    };
    for (reach, ray, kept) in [
        (Some(0.1), gone, true),
        (Some(0.1), far, true),
        (None, gone, false),
        (None, far, false),
    ] {
        let p = OccupancyParams {
            ir_occupied_clearing_m: reach,
            ..OccupancyParams::default()
        };
        let mut grid = OccupancyGrid::new(p, Vec2::ZERO).unwrap();
        for _ in 0..3 {
            grid.integrate_ir(&[short]);
        }
        assert_eq!(grid.state_at(before), Some(CellState::Occupied));
        for _ in 0..6 {
            grid.integrate_ir(&[wall]);
        }
        assert_eq!(grid.state_at(at), Some(CellState::Occupied));
        // The true reading undoes the short one's mark, 6 cm before its hit, either way.
        assert_eq!(
            grid.state_at(before),
            Some(CellState::Free),
            "{reach:?}: the short reading's cell"
        );
        for _ in 0..20 {
            grid.integrate_ir(&[ray]);
        }
        let state = grid.state_at(at);
        assert_eq!(
            state == Some(CellState::Occupied),
            kept,
            "{reach:?}, beam {:?}: {state:?}",
            ray.range
        );
        // Free cells on the way stay free, and unknown ones past the wall become known.
        assert_eq!(grid.state_at(Vec2::new(0.5, 0.025)), Some(CellState::Free));
        assert_eq!(grid.state_at(Vec2::new(1.3, 0.025)), Some(CellState::Free));
    }
}

/// Issue 13, `clutter-23-0156`: an obstacle inside the camera's minimum range is seen by no
/// ray, while rays to the floor past it cross its cells. A ray that returned "too near"
/// reaffirms the first occupied cell under its minimum-range stretch
/// (`OccupancyParams::reaffirm_too_near`, on by default), so that cell survives the floor
/// rays that erase it without; cells beyond the first, stretches that leave the obstacle
/// band (the floor may be what they met) and stretches that cross a cell only where none of
/// its hits fell reaffirm nothing.
#[test]
fn a_too_near_ray_reaffirms_the_first_occupied_cell_under_it() {
    let camera = Vec3::new(0.0, 0.025, 0.35);
    let level = (camera, Vec3::new(0.8, 0.025, 0.35));
    let to_floor = (camera, Vec3::new(0.8, 0.025, 0.0));
    // A post's two cells, 0.6 and 0.7 m out, seen from farther back.
    let (near, far) = (Vec2::new(0.625, 0.025), Vec2::new(0.725, 0.025));
    let run = |reaffirm: bool, stretch: (Vec3, Vec3)| {
        let p = OccupancyParams {
            reaffirm_too_near: reaffirm,
            ..OccupancyParams::default()
        };
        let mut grid = OccupancyGrid::new(p, Vec2::ZERO).unwrap();
        let seen = [near.extend(0.3), far.extend(0.3)];
        for _ in 0..4 {
            grid.integrate_depth_from(Vec3::new(-1.0, 0.025, 0.35), &seen, &[], None);
        }
        assert_eq!(grid.state_at(near), Some(CellState::Occupied));
        assert_eq!(grid.state_at(far), Some(CellState::Occupied));
        // Each frame: the "too near" return, then a ray to the floor 1.5 m out on the same
        // bearing, under the post's 0.3 m top where it crosses it.
        for _ in 0..20 {
            grid.reaffirm_too_near(&[stretch]);
            grid.integrate_depth_from(camera, &[Vec3::new(1.5, 0.025, 0.0)], &[], None);
        }
        (grid.state_at(near), grid.state_at(far))
    };
    let default = OccupancyParams::default().reaffirm_too_near;
    assert!(default);
    assert_eq!(
        run(true, level),
        (Some(CellState::Occupied), Some(CellState::Free)),
        "the first cell reaffirmed, the one beyond it not"
    );
    assert_eq!(
        run(false, level),
        (Some(CellState::Free), Some(CellState::Free)),
        "off: both erased"
    );
    assert_eq!(
        run(true, to_floor),
        (Some(CellState::Free), Some(CellState::Free)),
        "a stretch that leaves the band"
    );
    // A cell whose hits fell in one corner (a wall's staircase of cells reaching into an
    // opening) is reaffirmed by a stretch through that corner, not by one through its free
    // part.
    let corner = Vec2::new(0.645, 0.045);
    let run_corner = |y: f32| {
        let mut grid = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
        for _ in 0..4 {
            grid.integrate_depth_from(
                Vec3::new(-1.0, 0.045, 0.35),
                &[corner.extend(0.3)],
                &[corner.extend(0.3)],
                None,
            );
        }
        assert_eq!(grid.state_at(corner), Some(CellState::Occupied));
        let from = Vec3::new(0.0, y, 0.35);
        for _ in 0..20 {
            grid.reaffirm_too_near(&[(from, Vec3::new(0.8, y, 0.35))]);
            grid.integrate_depth_from(from, &[Vec3::new(1.5, y, 0.0)], &[], None);
        }
        grid.state_at(corner)
    };
    assert_eq!(
        run_corner(0.044),
        Some(CellState::Occupied),
        "through the hits"
    );
    assert_eq!(
        run_corner(0.006),
        Some(CellState::Free),
        "through the free part"
    );
}
