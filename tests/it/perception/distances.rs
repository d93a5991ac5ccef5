//! The features d_l, d_f, d_r against distances computed from the scene's solids.

use super::*;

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
