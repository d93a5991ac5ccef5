//! The inflated costmap against costmap_2d's formula, and the PGM/CSV export of the grid
//! and the costmap.

use super::*;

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
