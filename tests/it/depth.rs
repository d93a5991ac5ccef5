//! The depth camera: points on scene surfaces within the noise bound, exact depths of known
//! walls, lintels above openings, invalid pixels flagged, parameter validation, the voxel
//! filter and the PLY writer.

use blendchair::geom::Pose2;
use blendchair::scene::{Footprint, Scene, Solid};
use blendchair::sensors::depth::{
    AxialNoise, DepthCameraParams, DisparityQuantisation, PixelStatus, PointCloud, capture,
    voxel_downsample, write_ply,
};
use glam::{Vec2, Vec3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn exact(mut p: DepthCameraParams) -> DepthCameraParams {
    p.noise.enabled = false;
    p.quantisation.enabled = false;
    p
}

fn small() -> DepthCameraParams {
    DepthCameraParams {
        width: 320,
        height: 240,
        ..Default::default()
    }
}

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A scene with one wall whose near face is `face_x` metres ahead of the world origin
/// (across x), and the chair at the origin facing +x.
fn wall_scene(face_x: f32, extra: &str) -> Scene {
    let cx = face_x + 0.06;
    let text = format!(
        "(version: 1, name: \"wall\", walls: [(from: ({cx}, -4.0), to: ({cx}, 4.0){extra})], start: (x: 0.0, y: 0.0, theta_deg: 0.0))"
    );
    Scene::parse(&text, "test").unwrap()
}

/// Distance from a floor-plan point to the boundary of a footprint, and whether it is inside.
fn footprint_boundary(s: &Solid, p: Vec2) -> (f32, bool) {
    match &s.footprint {
        Footprint::Circle { center, radius } => {
            let d = p.distance(*center);
            ((d - radius).abs(), d <= *radius)
        }
        Footprint::Polygon(pts) => {
            let n = pts.len();
            let mut inside = true;
            let mut best = f32::INFINITY;
            for i in 0..n {
                let a = pts[i];
                let e = pts[(i + 1) % n] - a;
                if e.perp_dot(p - a) < 0.0 {
                    inside = false;
                }
                let t = ((p - a).dot(e) / e.length_squared()).clamp(0.0, 1.0);
                best = best.min(p.distance(a + e * t));
            }
            (best, inside)
        }
    }
}

/// Distance from a world point to the nearest scene surface (the floor or any solid's
/// boundary).
fn surface_distance(scene: &Scene, q: Vec3) -> f32 {
    let mut best = q.z.abs();
    for s in &scene.solids {
        let (db, inside) = footprint_boundary(s, q.truncate());
        let d = if inside {
            if q.z >= s.z_min && q.z <= s.z_max {
                db.min(q.z - s.z_min).min(s.z_max - q.z)
            } else {
                (s.z_min - q.z).max(q.z - s.z_max)
            }
        } else {
            let dz = (s.z_min - q.z).max(q.z - s.z_max).max(0.0);
            (db * db + dz * dz).sqrt()
        };
        best = best.min(d);
    }
    best
}

/// Checks every valid point of a capture against the scene: it must lie on a surface within
/// `k`·σ plus half a quantisation step (along its ray). Returns the number of valid points.
fn assert_on_surfaces(
    scene: &Scene,
    pose: Pose2,
    params: &DepthCameraParams,
    k: f32,
    seed: u64,
) -> usize {
    let cloud = capture(scene, pose, params, &mut rng(seed));
    let cam = cloud.camera;
    let mut valid = 0;
    for (i, p) in cloud.points.iter().enumerate() {
        if !cloud.is_valid(i) {
            assert!(p.is_nan(), "invalid pixel {i} holds a number {p}");
            continue;
        }
        valid += 1;
        let z = cam.depth_of(*p);
        let ray_len = (*p - cam.origin).length() / z;
        let mut tol = 1e-3;
        if params.noise.enabled {
            tol += k * params.noise.sigma(z) * ray_len;
        }
        if params.quantisation.enabled {
            tol += 0.5 * params.quantisation.step_at(z) * 1.01 * ray_len;
        }
        let w = pose.transform_point(p.truncate());
        let q = Vec3::new(w.x, w.y, p.z);
        let d = surface_distance(scene, q);
        assert!(
            d <= tol,
            "{}: pixel {i} at depth {z:.3} m lies {d:.4} m off every surface (tolerance {tol:.4})",
            scene.name()
        );
        assert!(
            z >= cam.min_range - 1e-4 && z <= cam.max_range + 1e-4,
            "depth {z} outside the range"
        );
    }
    valid
}

#[test]
fn noise_free_points_lie_exactly_on_scene_surfaces_in_every_paper_scene() {
    for name in [
        "open_doorway",
        "wall_left",
        "wall_right",
        "hallway",
        "closed_door",
    ] {
        let scene = Scene::load(format!("scenes/{name}.ron")).unwrap();
        for (pose, pitch) in [
            (scene.start, -10.0),
            (Pose2::new(-0.8, 0.9, 70f32.to_radians()), 5.0),
            (Pose2::new(1.2, 1.5, 150f32.to_radians()), -25.0),
        ] {
            let params = exact(DepthCameraParams {
                pitch_deg: pitch,
                ..small()
            });
            let n = assert_on_surfaces(&scene, pose, &params, 0.0, 1);
            assert!(n > 20_000, "{name}: only {n} valid points");
        }
    }
}

#[test]
fn noisy_points_lie_on_scene_surfaces_within_the_noise_bound() {
    // Six sigma: with ~10⁵ points a 4σ bound would be crossed by chance a few times.
    for name in ["open_doorway", "hallway"] {
        let scene = Scene::load(format!("scenes/{name}.ron")).unwrap();
        let n = assert_on_surfaces(&scene, scene.start, &small(), 6.0, 11);
        assert!(n > 20_000);
    }
}

#[test]
fn a_wall_two_metres_ahead_gives_the_expected_depth() {
    // The camera is 0.35 m ahead of the chair centre; the wall's face 2 m ahead of the camera.
    let scene = wall_scene(2.35, "");
    let level = exact(DepthCameraParams {
        pitch_deg: 0.0,
        ..DepthCameraParams::default()
    });
    let cloud = capture(&scene, scene.start, &level, &mut rng(2));
    // The pixels either side of the optical axis see the wall at optical depth 2 m exactly,
    // and every wall point has chair-frame x = 2.35.
    for (u, v) in [(319, 239), (320, 240), (0, 240), (639, 200)] {
        let p = cloud.get(u, v).expect("the wall is in range");
        assert!((p.x - 2.35).abs() < 1e-4, "pixel ({u},{v}) at x = {}", p.x);
        assert!((cloud.camera.depth_of(p) - 2.0).abs() < 1e-4);
    }
    // Pitched 10° down, the central ray meets the wall at 2 m horizontally: depth 2/cos 10°,
    // height 1.1 − 2·tan 10°.
    let pitched = exact(DepthCameraParams::default());
    let cloud = capture(&scene, scene.start, &pitched, &mut rng(2));
    let cam = cloud.camera;
    let p = cam.origin + cam.ray_at(320.0, 240.0) * (2.0 / 10f32.to_radians().cos());
    assert!(
        (p.x - 2.35).abs() < 1e-4 && (p.z - (1.1 - 2.0 * 10f32.to_radians().tan())).abs() < 1e-4
    );
    let q = cloud.get(320, 240).unwrap();
    // Pixel (320, 240)'s centre is half a pixel off the axis: same wall, within a few mm.
    assert!(
        (q.x - 2.35).abs() < 1e-4 && (q.z - p.z).abs() < 0.01,
        "{q} vs {p}"
    );

    // With noise (no quantisation) the wall points scatter along x with σ_z(2 m) ≈ 6.1 mm.
    let noisy = DepthCameraParams {
        pitch_deg: 0.0,
        quantisation: DisparityQuantisation {
            enabled: false,
            ..Default::default()
        },
        ..DepthCameraParams::default()
    };
    let cloud = capture(&scene, scene.start, &noisy, &mut rng(3));
    let xs: Vec<f32> = (200..280)
        .flat_map(|v| (280..360).map(move |u| (u, v)))
        .filter_map(|(u, v)| cloud.get(u, v))
        .map(|p| p.x)
        .collect();
    let n = xs.len() as f32;
    let mean = xs.iter().sum::<f32>() / n;
    let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / n).sqrt();
    let sigma = AxialNoise::default().sigma(2.0);
    assert!((sigma - 0.0061).abs() < 0.0002);
    assert!((mean - 2.35).abs() < 0.001, "mean {mean}");
    assert!(
        sd > 0.85 * sigma && sd < 1.15 * sigma,
        "sd {sd} vs σ {sigma}"
    );
}

#[test]
fn lintel_points_appear_above_the_doorway_and_none_inside_the_opening() {
    // A level camera 3 m from a wall with a 0.9 m opening (lintel 2.03 m, wall 2.4 m).
    let scene = wall_scene(
        3.35,
        ", doorways: [(id: \"d\", offset: 4.0, width: 0.9, lintel: 2.03)]",
    );
    let params = exact(DepthCameraParams {
        pitch_deg: 0.0,
        ..DepthCameraParams::default()
    });
    let cloud = capture(&scene, scene.start, &params, &mut rng(4));
    let (mut lintel, mut inside, mut beyond) = (0, 0, 0);
    for p in cloud.valid_points() {
        let in_opening = p.y.abs() < 0.45 - 1e-3;
        if !in_opening {
            continue;
        }
        if p.x >= 3.35 - 1e-3 && p.x <= 3.47 + 1e-3 {
            if p.z >= 2.03 - 1e-3 {
                lintel += 1;
            } else if p.z > 1e-3 {
                // Above the floor of the threshold and below the lintel: the opening itself.
                inside += 1;
            }
        } else if p.x > 3.47 {
            beyond += 1;
        }
    }
    assert!(lintel > 500, "only {lintel} lintel points");
    assert_eq!(inside, 0, "points inside the opening below the lintel");
    assert!(
        beyond > 0 || cloud.status.contains(&PixelStatus::TooFar),
        "nothing seen through the opening"
    );
    // Rays through the opening that would hit the floor beyond 4 m are out of range.
    let cam = cloud.camera;
    let v = 300;
    let u = 320;
    let r = cam.ray(u, v);
    let floor_depth = -cam.origin.z / r.z;
    assert!(floor_depth > 4.0);
    assert_eq!(cloud.status_at(u, v), PixelStatus::TooFar);
}

#[test]
fn invalid_pixels_say_why_and_hold_no_numbers() {
    // A wall 6 m ahead: beyond range where seen, no return above its top.
    let scene = wall_scene(6.35, "");
    let params = exact(DepthCameraParams {
        pitch_deg: 0.0,
        ..small()
    });
    let cloud = capture(&scene, scene.start, &params, &mut rng(5));
    let cam = cloud.camera;
    let mut counts = std::collections::HashMap::new();
    for v in 0..cloud.height {
        for u in 0..cloud.width {
            let r = cam.ray(u, v);
            // Closed form: the floor (z = 0) or the wall face (x = 6.35) or nothing.
            let t_floor = if r.z < 0.0 {
                -cam.origin.z / r.z
            } else {
                f32::INFINITY
            };
            let t_wall = (6.35 - cam.origin.x) / r.x;
            let z_wall = cam.origin.z + t_wall * r.z;
            let t_wall = if (0.0..=2.4).contains(&z_wall) {
                t_wall
            } else {
                f32::INFINITY
            };
            let t = t_floor.min(t_wall);
            let expected = if t.is_infinite() {
                PixelStatus::NoReturn
            } else if t > 4.0 {
                PixelStatus::TooFar
            } else {
                PixelStatus::Valid
            };
            let got = cloud.status_at(u, v);
            assert_eq!(got, expected, "pixel ({u},{v})");
            let p = cloud.points[cloud.index(u, v)];
            assert_eq!(p.is_nan(), !got.is_valid());
            if got.is_valid() {
                assert!((cam.depth_of(p) - t).abs() < 1e-3);
            }
            *counts.entry(got).or_insert(0) += 1;
        }
    }
    assert!(
        counts[&PixelStatus::NoReturn] > 1000
            && counts[&PixelStatus::TooFar] > 1000
            && counts[&PixelStatus::Valid] > 1000,
        "{counts:?}"
    );

    // A wall 0.5 m ahead of the camera is too near everywhere it is seen.
    let near = wall_scene(0.85, "");
    let cloud = capture(&near, near.start, &exact(small()), &mut rng(5));
    let too_near = cloud
        .status
        .iter()
        .filter(|s| **s == PixelStatus::TooNear)
        .count();
    assert!(too_near > cloud.len() / 2, "{too_near}");
    assert!(
        cloud
            .valid_points()
            .all(|p| cloud.camera.depth_of(p) >= 0.8)
    );

    // A dropout cloud has nothing valid.
    let drop = PointCloud::invalid(64, 48);
    assert_eq!(drop.len(), 64 * 48);
    assert!(drop.is_all_invalid() && drop.valid_count() == 0);
    assert!(drop.points.iter().all(|p| p.is_nan()));
    assert_eq!(drop.status_at(3, 3), PixelStatus::Dropout);
}

#[test]
fn box_tops_are_seen_from_above() {
    let text = "(version: 1, name: \"box\", obstacles: [Box(center: (2.0, 0.0), size: (0.6, 0.6), height: 0.5)], start: (x: 0.0, y: 0.0, theta_deg: 0.0))";
    let scene = Scene::parse(text, "test").unwrap();
    let params = exact(DepthCameraParams {
        pitch_deg: -25.0,
        ..small()
    });
    let cloud = capture(&scene, scene.start, &params, &mut rng(6));
    let top = cloud
        .valid_points()
        .filter(|p| (p.z - 0.5).abs() < 1e-3 && (p.x - 2.0).abs() < 0.299 && p.y.abs() < 0.299)
        .count();
    let front = cloud
        .valid_points()
        .filter(|p| (p.x - 1.7).abs() < 1e-3 && p.z < 0.5 && p.z > 0.0)
        .count();
    assert!(top > 300 && front > 300, "top {top}, front {front}");
    // The floor behind the box is hidden: no floor points in its shadow just behind it.
    let shadow = cloud
        .valid_points()
        .filter(|p| p.z.abs() < 1e-3 && p.x > 2.3 && p.x < 2.6 && p.y.abs() < 0.2)
        .count();
    assert_eq!(shadow, 0);
}

#[test]
fn captures_are_reproducible_from_the_seed() {
    let scene = Scene::load("scenes/open_doorway.ron").unwrap();
    let a = capture(&scene, scene.start, &small(), &mut rng(9));
    let b = capture(&scene, scene.start, &small(), &mut rng(9));
    let c = capture(&scene, scene.start, &small(), &mut rng(10));
    assert_eq!(a.status, b.status);
    assert!(
        a.points
            .iter()
            .zip(&b.points)
            .all(|(p, q)| p == q || (p.is_nan() && q.is_nan()))
    );
    assert!(
        a.points
            .iter()
            .zip(&c.points)
            .any(|(p, q)| p.is_finite() && q.is_finite() && p != q)
    );
}

#[test]
fn bad_camera_parameters_are_rejected_with_a_clear_message() {
    let cases: [(DepthCameraParams, &str); 7] = [
        (
            DepthCameraParams {
                width: 0,
                ..Default::default()
            },
            "width",
        ),
        (
            DepthCameraParams {
                height: 0,
                ..Default::default()
            },
            "height",
        ),
        (
            DepthCameraParams {
                hfov_deg: 180.0,
                ..Default::default()
            },
            "hfov_deg",
        ),
        (
            DepthCameraParams {
                vfov_deg: 0.0,
                ..Default::default()
            },
            "vfov_deg",
        ),
        (
            DepthCameraParams {
                min_range_m: 4.0,
                max_range_m: 4.0,
                ..Default::default()
            },
            "min_range_m",
        ),
        (
            DepthCameraParams {
                max_range_m: f32::NAN,
                ..Default::default()
            },
            "max_range_m",
        ),
        (
            DepthCameraParams {
                pitch_deg: 80.0,
                ..Default::default()
            },
            "pitch_deg",
        ),
    ];
    for (p, field) in cases {
        let e = p.validate().expect_err(field);
        let msg = e.to_string();
        assert!(msg.contains(field), "`{msg}` does not name `{field}`");
    }
    let e = DepthCameraParams {
        hfov_deg: 200.0,
        ..Default::default()
    }
    .validate()
    .unwrap_err()
    .to_string();
    assert!(e.contains("180"), "{e}");
    // Invalid parameters never panic the capture: a zero-size image is an empty cloud.
    let scene = Scene::load("scenes/open_doorway.ron").unwrap();
    let cloud = capture(
        &scene,
        scene.start,
        &DepthCameraParams {
            width: 0,
            ..Default::default()
        },
        &mut rng(1),
    );
    assert!(cloud.is_empty());
}

#[test]
fn voxel_filter_gives_centroids_of_occupied_voxels() {
    let mut cloud = PointCloud::invalid(4, 1);
    let pts = [
        Vec3::new(0.01, 0.01, 0.01),
        Vec3::new(0.03, 0.03, 0.03),
        Vec3::new(0.21, 0.0, 0.0),
        Vec3::new(0.22, 0.0, 0.0),
    ];
    cloud.points.copy_from_slice(&pts);
    cloud.status.fill(PixelStatus::Valid);
    cloud.status[3] = PixelStatus::TooFar; // An invalid pixel is ignored even if it holds a number.
    let v = voxel_downsample(&cloud, 0.1);
    assert_eq!(v.len(), 2);
    assert!((v[0] - Vec3::splat(0.02)).length() < 1e-6);
    assert!((v[1] - Vec3::new(0.21, 0.0, 0.0)).length() < 1e-6);

    let scene = Scene::load("scenes/hallway.ron").unwrap();
    let full = capture(&scene, scene.start, &small(), &mut rng(3));
    let vox = voxel_downsample(&full, 0.05);
    assert!(
        vox.len() > 500 && vox.len() * 10 < full.valid_count(),
        "{} voxels from {}",
        vox.len(),
        full.valid_count()
    );
    assert!(vox.iter().all(|p| p.is_finite()));
}

#[test]
fn ply_holds_the_valid_points() {
    let scene = Scene::load("scenes/open_doorway.ron").unwrap();
    let cloud = capture(
        &scene,
        scene.start,
        &DepthCameraParams {
            width: 80,
            height: 60,
            ..Default::default()
        },
        &mut rng(3),
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cloud.ply");
    write_ply(&path, &cloud).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let n = cloud.valid_count();
    assert!(text.starts_with("ply\nformat ascii 1.0\n"));
    assert!(text.contains(&format!("element vertex {n}\n")));
    let body: Vec<&str> = text.split("end_header\n").nth(1).unwrap().lines().collect();
    assert_eq!(body.len(), n);
    let first: Vec<f32> = body[0].split(' ').map(|x| x.parse().unwrap()).collect();
    let p = cloud.valid_points().next().unwrap();
    assert!((first[0] - p.x).abs() < 1e-3 && (first[2] - p.z).abs() < 1e-3);
}

#[test]
fn voxel_filter_floors_negative_coordinates_into_their_own_voxels() {
    // The hand-rolled floor (no libm call) must put −0.01 and 0.01 in different voxels, and
    // order the output by voxel key (negative coordinates first).
    let mut cloud = blendchair::pointcloud::PointCloud::invalid(4, 1);
    cloud.points.copy_from_slice(&[
        Vec3::new(0.01, -0.25, 0.5),
        Vec3::new(-0.01, -0.25, 0.5),
        Vec3::new(0.02, -0.25, 0.5),
        Vec3::new(-0.1, -0.25, 0.5),
    ]);
    cloud
        .status
        .fill(blendchair::pointcloud::PixelStatus::Valid);
    let v = blendchair::pointcloud::voxel_downsample(&cloud, 0.1);
    assert_eq!(v.len(), 2, "{v:?}");
    assert!(
        (v[0] - Vec3::new(-0.055, -0.25, 0.5)).length() < 1e-6,
        "{v:?}"
    );
    assert!(
        (v[1] - Vec3::new(0.015, -0.25, 0.5)).length() < 1e-6,
        "{v:?}"
    );
    // A voxel size that is not a positive number keeps every valid point.
    assert_eq!(
        blendchair::pointcloud::voxel_downsample(&cloud, f32::NAN).len(),
        4
    );
    assert_eq!(
        blendchair::pointcloud::voxel_downsample(&cloud, 0.0).len(),
        4
    );
}

#[test]
fn the_depth_paths_are_the_point_cloud_module_s_items() {
    // `sensors::depth` re-exports the cloud, its camera model, the voxel filter and PLY
    // export from `pointcloud`: the same types, so a capture feeds either path.
    let scene = Scene::load("scenes/open_doorway.ron").unwrap();
    let params = DepthCameraParams {
        width: 64,
        height: 48,
        ..Default::default()
    };
    let cloud: blendchair::pointcloud::PointCloud =
        capture(&scene, scene.start, &params, &mut rng(5));
    let camera: blendchair::pointcloud::CameraModel = params.camera_model();
    assert_eq!(cloud.camera, camera);
    assert_eq!(
        blendchair::pointcloud::voxel_downsample(&cloud, 0.05),
        voxel_downsample(&cloud, 0.05)
    );
    let dropout = blendchair::pointcloud::PointCloud::dropout(&camera);
    // (NaN points never compare equal: compare what is not NaN.)
    let invalid = PointCloud::invalid(64, 48);
    assert_eq!(
        (dropout.camera, &dropout.status),
        (invalid.camera, &invalid.status)
    );
    assert!(dropout.points.iter().all(|p| p.is_nan()) && dropout.is_all_invalid());
    assert_eq!(dropout.status_at(64, 0), PixelStatus::Dropout);
    assert_eq!(cloud.get(0, 48), None);
}
