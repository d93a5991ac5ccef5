//! Doorway detection on the depth cloud: the paper's four scenes from many poses, closed and
//! too-narrow doors, random generated scenes with and without doorways, bad input, and the
//! goal and tracker.

use blendchair::chair::ChairParams;
use blendchair::doorway::generator::{
    GenParams, doorway_in_view, doorway_scene, scene_without_doorway,
};
use blendchair::doorway::{
    DetectorParams, Doorway, DoorwayTracker, NoDoorway, TrackStatus, TrackerParams, detect,
    goal_pose,
};
use blendchair::geom::Pose2;
use blendchair::scene::{DoorwayTruth, Scene, StartPose};
use blendchair::sensors::depth::{DepthCameraParams, PixelStatus, PointCloud, capture};
use glam::{Vec2, Vec3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const PAPER_SCENES: [&str; 4] = ["open_doorway", "wall_left", "wall_right", "hallway"];

/// Errors of a detection against the truth: centre (m), heading (degrees), width (m).
fn errors(d: &Doorway, t: &DoorwayTruth) -> (f32, f32, f32) {
    d.errors_against(t)
}

/// The chair pose that puts the camera `dist` metres from the doorway centre, `off_deg`
/// off the doorway's axis, aimed at the centre with an error of `aim_deg`.
fn pose_towards(
    t: &DoorwayTruth,
    cam: &DepthCameraParams,
    dist: f32,
    off_deg: f32,
    aim_deg: f32,
) -> Pose2 {
    let back = -t.normal;
    let eye = t.center + Vec2::from_angle(off_deg.to_radians()).rotate(back) * dist;
    let to = t.center - eye;
    let heading = to.y.atan2(to.x) + aim_deg.to_radians();
    let chair = eye - Vec2::from_angle(heading) * cam.mount_x_m;
    Pose2::new(chair.x, chair.y, heading)
}

/// Whether the chair fits at `pose` in `scene`.
fn pose_is_free(scene: &Scene, pose: Pose2) -> bool {
    let mut f = scene.file.clone();
    f.start = StartPose {
        x: pose.x,
        y: pose.y,
        theta_deg: pose.theta.to_degrees(),
    };
    Scene::from_file(f, &ChairParams::default()).is_ok()
}

#[test]
fn paper_scenes_from_many_poses_are_detected_accurately() {
    let cam = DepthCameraParams::default();
    let params = DetectorParams::default();
    let (mut tried, mut worst) = (0, (0.0f32, 0.0f32, 0.0f32));
    for (si, name) in PAPER_SCENES.iter().enumerate() {
        let scene = Scene::load(format!("scenes/{name}.ron")).unwrap();
        let truth = scene.truth.unwrap();
        for (di, dist) in [1.0f32, 1.5, 2.0, 2.5, 3.0].into_iter().enumerate() {
            for (oi, off) in [-25.0f32, -12.5, 0.0, 12.5, 25.0].into_iter().enumerate() {
                // Aim errors put the door off the image centre (chair-frame lateral offsets).
                let aim = [-6.0f32, 0.0, 6.0][(di + oi + si) % 3];
                let pose = pose_towards(&truth, &cam, dist, off, aim);
                if !pose_is_free(&scene, pose) || !doorway_in_view(&scene, &truth, pose, &cam) {
                    continue;
                }
                tried += 1;
                let cloud = capture(
                    &scene,
                    pose,
                    &cam,
                    &mut ChaCha8Rng::seed_from_u64(100 + tried),
                );
                let res = detect(&cloud, &params);
                let d = res
                    .best()
                    .unwrap_or_else(|| {
                        panic!(
                            "{name} at {dist} m, {off}°, aim {aim}°: no doorway ({:?})",
                            res.reason
                        )
                    })
                    .to_world(pose);
                let (ce, he, we) = errors(&d, &truth);
                assert!(
                    ce <= 0.05 && he <= 3.0 && we <= 0.05,
                    "{name} at {dist} m, {off}°, aim {aim}°: centre {ce:.3} m, heading {he:.2}°, width {we:.3} m ({d:?})"
                );
                worst = (worst.0.max(ce), worst.1.max(he), worst.2.max(we));
            }
        }
    }
    eprintln!(
        "paper scenes: {tried} poses, worst centre {:.3} m, heading {:.2}°, width {:.3} m",
        worst.0, worst.1, worst.2
    );
    assert!(tried >= 60, "only {tried} poses were feasible");
}

#[test]
fn closed_doors_and_narrow_gaps_are_not_doorways() {
    let cam = DepthCameraParams::default();
    for name in ["closed_door", "narrow_gap"] {
        let scene = Scene::load(format!("scenes/{name}.ron")).unwrap();
        let truth = scene.truth.unwrap();
        let mut n = 0;
        for dist in [1.2f32, 2.0, 2.7] {
            for off in [-20.0f32, 0.0, 20.0] {
                let pose = pose_towards(&truth, &cam, dist, off, 0.0);
                if !pose_is_free(&scene, pose) {
                    continue;
                }
                n += 1;
                let cloud = capture(&scene, pose, &cam, &mut ChaCha8Rng::seed_from_u64(7));
                let res = detect(&cloud, &DetectorParams::default());
                assert!(
                    res.doorways.is_empty(),
                    "{name} at {dist} m, {off}°: detected {:?}",
                    res.doorways
                );
                let reason = res.reason.expect("no doorway comes with a reason");
                if name == "narrow_gap" {
                    // The 0.55 m gap is seen and measured, then rejected for its width.
                    let widths = res.gaps.iter().map(|g| g.width_m).collect::<Vec<_>>();
                    assert!(
                        widths.iter().any(|w| (w - 0.55).abs() < 0.05),
                        "{name} at {dist} m, {off}°: gaps {widths:?}, {reason}"
                    );
                    assert!(
                        matches!(reason, NoDoorway::NoGapOfDoorWidth { .. }),
                        "{reason}"
                    );
                }
            }
        }
        assert!(n >= 6);
    }
    // From its start pose the closed door is reported as such and the open one is found.
    let open = Scene::load("scenes/open_doorway.ron").unwrap();
    let cloud = capture(&open, open.start, &cam, &mut ChaCha8Rng::seed_from_u64(7));
    assert_eq!(detect(&cloud, &DetectorParams::default()).doorways.len(), 1);
}

/// Runs the detector on a generated scene; returns the chosen doorway's errors if any.
fn detect_generated(
    scene: &Scene,
    pose: Pose2,
    cam: &DepthCameraParams,
    seed: u64,
) -> (Option<(f32, f32, f32)>, Option<Doorway>) {
    let cloud = capture(scene, pose, cam, &mut ChaCha8Rng::seed_from_u64(seed));
    let res = detect(&cloud, &DetectorParams::default());
    let best = res.best().map(|d| d.to_world(pose));
    (best.zip(scene.truth).map(|(d, t)| errors(&d, &t)), best)
}

#[test]
fn random_doorway_scenes_are_detected_and_scenes_without_one_give_no_false_positive() {
    let gp = GenParams::default();
    let cam = gp.camera;
    let (mut in_view, mut hits, mut out_of_view, mut out_hits) = (0, 0, 0, 0);
    let mut errs: Vec<(f32, f32, f32)> = Vec::new();
    let mut misses = Vec::new();
    for seed in 0..280u64 {
        let g = doorway_scene(seed, &gp);
        let truth = g.opening.expect("doorway scenes have an opening");
        let visible = doorway_in_view(&g.scene, &truth, g.pose(), &cam);
        let (e, best) = detect_generated(&g.scene, g.pose(), &cam, seed);
        let good = e.is_some_and(|(c, h, w)| c <= 0.1 && h <= 5.0 && w <= 0.1);
        if visible {
            in_view += 1;
            if good {
                hits += 1;
                errs.push(e.unwrap());
            } else {
                misses.push((seed, e, best));
            }
        } else {
            out_of_view += 1;
            out_hits += good as usize;
        }
    }
    let (mut negatives, mut false_pos) = (0, Vec::new());
    for seed in 1000..1120u64 {
        let g = scene_without_doorway(seed, &gp);
        negatives += 1;
        let (_, best) = detect_generated(&g.scene, g.pose(), &cam, seed);
        if let Some(d) = best {
            false_pos.push((seed, g.kind, d));
        }
    }
    let rate = hits as f32 / in_view as f32;
    let pct = |v: &mut Vec<f32>, q: f32| {
        v.sort_by(f32::total_cmp);
        v[((v.len() - 1) as f32 * q) as usize]
    };
    let (mut c, mut h, mut w): (Vec<f32>, Vec<f32>, Vec<f32>) = (
        errs.iter().map(|e| e.0).collect(),
        errs.iter().map(|e| e.1).collect(),
        errs.iter().map(|e| e.2).collect(),
    );
    eprintln!(
        "generated doorways: {hits}/{in_view} detected in range and view ({:.1}%); {out_hits}/{out_of_view} out of view detected anyway; \
         errors p95/max: centre {:.3}/{:.3} m, heading {:.2}/{:.2}°, width {:.3}/{:.3} m",
        100.0 * rate,
        pct(&mut c, 0.95),
        pct(&mut c, 1.0),
        pct(&mut h, 0.95),
        pct(&mut h, 1.0),
        pct(&mut w, 0.95),
        pct(&mut w, 1.0)
    );
    eprintln!(
        "scenes without a doorway: {}/{negatives} false positives",
        false_pos.len()
    );
    for m in &misses {
        eprintln!("  missed: seed {} errors {:?} best {:?}", m.0, m.1, m.2);
    }
    for f in &false_pos {
        eprintln!("  false positive: seed {} {:?} {:?}", f.0, f.1, f.2);
    }
    assert!(in_view >= 200, "only {in_view} doorways in view");
    assert!(rate >= 0.95, "detection rate {rate}");
    assert!(false_pos.is_empty(), "{} false positives", false_pos.len());
}

#[test]
fn bad_clouds_give_no_doorway_with_a_reason() {
    let params = DetectorParams::default();
    let empty = PointCloud::invalid(0, 0);
    assert_eq!(detect(&empty, &params).reason, Some(NoDoorway::EmptyCloud));
    let dropout = PointCloud::invalid(64, 48);
    assert_eq!(
        detect(&dropout, &params).reason,
        Some(NoDoorway::AllInvalid { pixels: 64 * 48 })
    );
    // NaN and infinite coordinates behind a "valid" status are not points.
    let mut nans = PointCloud::invalid(64, 48);
    nans.status.fill(PixelStatus::Valid);
    nans.points.iter_mut().enumerate().for_each(|(i, p)| {
        *p = if i % 2 == 0 {
            Vec3::NAN
        } else {
            Vec3::INFINITY
        }
    });
    assert_eq!(
        detect(&nans, &params).reason,
        Some(NoDoorway::AllInvalid { pixels: 64 * 48 })
    );
    // Mismatched buffers are an empty cloud, not a panic.
    let mut broken = PointCloud::invalid(64, 48);
    broken.points.truncate(10);
    assert_eq!(detect(&broken, &params).reason, Some(NoDoorway::EmptyCloud));
    // Only floor in view: no wall. Nothing near the floor: no ground.
    let floor = Scene::parse(
        "(version: 1, name: \"floor\", start: (x: 0.0, y: 0.0, theta_deg: 0.0))",
        "test",
    )
    .unwrap();
    let cloud = capture(
        &floor,
        floor.start,
        &DepthCameraParams::default(),
        &mut ChaCha8Rng::seed_from_u64(1),
    );
    assert_eq!(detect(&cloud, &params).reason, Some(NoDoorway::NoWall));
    let wall = Scene::parse("(version: 1, name: \"w\", walls: [(from: (1.5, -3.0), to: (1.5, 3.0))], start: (x: 0.0, y: 0.0, theta_deg: 0.0))", "test").unwrap();
    let cam = DepthCameraParams {
        pitch_deg: 15.0,
        ..DepthCameraParams::default()
    };
    let cloud = capture(&wall, wall.start, &cam, &mut ChaCha8Rng::seed_from_u64(1));
    assert!(
        matches!(
            detect(&cloud, &params).reason,
            Some(NoDoorway::NoGround { .. })
        ),
        "{:?}",
        detect(&cloud, &params).reason
    );
    // Detector parameters are checked too.
    params.validate().unwrap();
    let bad = DetectorParams {
        max_door_width_m: 0.5,
        ..DetectorParams::default()
    };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("max_door_width_m")
    );
    let bad = DetectorParams {
        scan_stride_u: 0,
        ..DetectorParams::default()
    };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("scan_stride_u")
    );
    // Every reason reads as a sentence.
    assert!(
        NoDoorway::GapOccupied { points: 40 }
            .to_string()
            .contains("40 points")
    );
}

#[test]
fn tracked_goal_is_held_in_the_world_while_the_chair_drives_up_to_the_door() {
    // Re-detect at the tracker's rate while the chair drives straight at the door of
    // open_doorway; the goal stays within a few centimetres of the truth, is held when the
    // door gets too near to see, and is lost after the timeout once nothing is seen.
    let scene = Scene::load("scenes/open_doorway.ron").unwrap();
    let truth = scene.truth.unwrap();
    let cam = DepthCameraParams::default();
    let mut tracker = DoorwayTracker::new(TrackerParams::default());
    let goal_truth = truth.center + truth.normal * 1.0;
    let (dt, speed) = (0.1f64, 0.4f32);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (mut t, mut held) = (0.0f64, false);
    while t < 12.0 {
        let y = (scene.start.y + speed * t as f32).min(2.2);
        let pose = Pose2::new(0.0, y, scene.start.theta);
        if tracker.is_due(t) {
            let cloud = capture(&scene, pose, &cam, &mut rng);
            let det = detect(&cloud, &DetectorParams::default())
                .best()
                .map(|d| d.to_world(pose));
            let status = tracker.update(det, t);
            if let Some(g) = tracker.goal() {
                assert!(
                    g.position().distance(goal_truth) < 0.05,
                    "t = {t:.1}: goal {g:?}"
                );
                assert!((g.theta - truth.normal.y.atan2(truth.normal.x)).abs() < 0.02);
            }
            held |= matches!(status, TrackStatus::Holding { .. });
            if y >= 2.2 && t > 10.0 {
                // Parked 0.8 m from the wall, the camera is too near: the track times out.
                assert!(
                    matches!(status, TrackStatus::Lost | TrackStatus::Holding { .. }),
                    "{status:?}"
                );
            }
        }
        t += dt;
    }
    assert!(held, "the door never went out of view");
    assert_eq!(tracker.status(), TrackStatus::Lost);
    assert!(tracker.goal().is_none());
    let d = Doorway {
        center: truth.center,
        normal: truth.normal,
        width: truth.width,
        confidence: 1.0,
    };
    assert!((goal_pose(&d).position() - goal_truth).length() < 1e-6);
}

#[test]
fn a_few_degrees_of_camera_pitch_error_are_absorbed_by_the_ground_fit() {
    // The camera is mounted `err` degrees off its nominal pitch, and the driver turns
    // camera coordinates into the chair frame with the nominal pitch: the cloud comes out
    // rotated about the camera's optical centre, floor included.
    let scene = Scene::load("scenes/open_doorway.ron").unwrap();
    let truth = scene.truth.unwrap();
    let nominal = DepthCameraParams::default();
    for err in [-3.0f32, 3.0] {
        for (dist, off) in [(2.2f32, 0.0f32), (2.5, 20.0)] {
            let actual = DepthCameraParams {
                pitch_deg: nominal.pitch_deg + err,
                ..nominal
            };
            let pose = pose_towards(&truth, &nominal, dist, off, 0.0);
            let mut cloud = capture(&scene, pose, &actual, &mut ChaCha8Rng::seed_from_u64(5));
            let o = cloud.camera.origin;
            let (s, c) = (-err).to_radians().sin_cos();
            for p in cloud.points.iter_mut().filter(|p| p.is_finite()) {
                let q = *p - o;
                *p = o + Vec3::new(q.x * c - q.z * s, q.y, q.x * s + q.z * c);
            }
            cloud.camera.pitch = nominal.pitch_deg.to_radians();
            let res = detect(&cloud, &DetectorParams::default());
            let g = res.ground.expect("a ground plane");
            let tilt = g.normal.z.acos().to_degrees();
            assert!(
                (tilt - err.abs()).abs() < 0.5,
                "pitch error {err}°: fitted floor tilt {tilt}°"
            );
            let d = res
                .best()
                .unwrap_or_else(|| panic!("pitch error {err}°, {dist} m, {off}°: {:?}", res.reason))
                .to_world(pose);
            let (ce, he, we) = errors(&d, &truth);
            assert!(
                ce <= 0.05 && he <= 3.0 && we <= 0.05,
                "pitch error {err}°: centre {ce:.3}, heading {he:.2}, width {we:.3}"
            );
        }
    }
}

#[test]
fn of_two_doorways_in_view_the_nearer_is_chosen_and_both_are_reported() {
    let text = "(version: 1, name: \"two\", walls: [(from: (-3.0, 3.0), to: (3.0, 3.0), doorways: [
        (id: \"left\", offset: 2.2, width: 0.86), (id: \"right\", offset: 3.9, width: 0.9)])],
        start: (x: 0.3, y: -0.5, theta_deg: 90.0), target_doorway: Some(\"right\"))";
    let scene = Scene::parse(text, "test").unwrap();
    let cloud = capture(
        &scene,
        scene.start,
        &DepthCameraParams::default(),
        &mut ChaCha8Rng::seed_from_u64(2),
    );
    let res = detect(&cloud, &DetectorParams::default());
    let world: Vec<Doorway> = res
        .doorways
        .iter()
        .map(|d| d.to_world(scene.start))
        .collect();
    assert_eq!(world.len(), 2, "{world:?}");
    let (ce, _, we) = errors(&world[0], &scene.truth.unwrap());
    assert!(ce < 0.05 && we < 0.05, "chose {:?}", world[0]);
    let left = scene.doorways[0];
    assert!(world[1].center.distance(left.center) < 0.05 && (world[1].width - 0.86).abs() < 0.05);
}

#[test]
fn a_low_obstacle_standing_in_the_opening_occupies_the_door_volume() {
    // A 0.3 m high box in the opening leaves most rays through the gap free (so the gap is
    // found and measured) but puts points inside the door volume.
    let base = std::fs::read_to_string("scenes/open_doorway.ron").unwrap();
    let text = base.replace(
        "obstacles: [",
        "obstacles: [\n        Box(center: (0.0, 3.0), size: (0.5, 0.1), height: 0.3),",
    );
    let scene = Scene::parse(&text, "test").unwrap();
    let cloud = capture(
        &scene,
        scene.start,
        &DepthCameraParams::default(),
        &mut ChaCha8Rng::seed_from_u64(4),
    );
    let res = detect(&cloud, &DetectorParams::default());
    assert!(res.doorways.is_empty(), "{:?}", res.doorways);
    match res.reason {
        Some(NoDoorway::GapOccupied { points }) => assert!(points > 100, "{points}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn looking_around_the_paper_rooms_finds_only_real_doorways() {
    // From a grid of poses and headings in each room, every doorway reported must be one of
    // the scene's open doorways of door width: corners, the cabinet, the back wall and the
    // walls after the door are never doorways.
    let cam = DepthCameraParams {
        width: 320,
        height: 240,
        ..DepthCameraParams::default()
    };
    let (mut frames, mut found) = (0, 0);
    for name in crate::SHIPPED_SCENES {
        let scene = Scene::load(format!("scenes/{name}.ron")).unwrap();
        let real: Vec<&DoorwayTruth> = scene
            .doorways
            .iter()
            .filter(|d| !d.closed && d.width >= 0.8)
            .collect();
        for x in [-1.5f32, 0.0, 1.5] {
            for y in [-0.2f32, 1.0, 2.0] {
                for k in 0..8 {
                    let pose = Pose2::new(x, y, (k as f32 * 45.0).to_radians());
                    if !pose_is_free(&scene, pose) {
                        continue;
                    }
                    frames += 1;
                    let cloud = capture(&scene, pose, &cam, &mut ChaCha8Rng::seed_from_u64(k));
                    for d in detect(&cloud, &DetectorParams::default()).doorways {
                        let d = d.to_world(pose);
                        found += 1;
                        assert!(
                            real.iter().any(|t| t.center.distance(d.center) < 0.1
                                && (t.width - d.width).abs() < 0.1),
                            "{name} from {pose:?}: false doorway {d:?}"
                        );
                    }
                }
            }
        }
    }
    eprintln!("looking around: {found} doorways reported in {frames} frames, all real");
    assert!(frames > 300 && found >= 10, "{found} in {frames}");
}

#[test]
fn detector_files_without_the_score_fields_still_load_with_the_paper_weights() {
    // The confidence weights and the steps' other constants are fields with
    // `#[serde(default)]` semantics: a file written before they existed still loads.
    let p: DetectorParams = ron::from_str("(min_door_width_m: 0.85, confidence_tie: 0.1)").unwrap();
    assert_eq!(p.min_door_width_m, 0.85);
    assert_eq!(p.confidence_tie, 0.1);
    let d = DetectorParams::default();
    assert_eq!(
        (
            p.confidence_base,
            p.confidence_observed_weight,
            p.confidence_jamb_weight,
            p.confidence_volume_weight,
            p.confidence_lintel_bonus,
            p.confidence_jamb_m,
        ),
        (0.2, 0.3, 0.25, 0.25, 0.1, 0.2)
    );
    assert_eq!(
        DetectorParams {
            min_door_width_m: d.min_door_width_m,
            confidence_tie: d.confidence_tie,
            ..p
        },
        d
    );
    d.validate().unwrap();
    // Unknown fields are still refused.
    assert!(ron::from_str::<DetectorParams>("(confidence_weight: 0.3)").is_err());
    let bad = DetectorParams {
        open_fraction: 1.5,
        ..DetectorParams::default()
    };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("open_fraction")
    );
}

#[test]
fn the_confidence_is_the_weighted_sum_of_the_parameters() {
    let scene = Scene::load("scenes/open_doorway.ron").unwrap();
    let cloud = capture(
        &scene,
        scene.start,
        &DepthCameraParams::default(),
        &mut ChaCha8Rng::seed_from_u64(1),
    );
    let default = detect(&cloud, &DetectorParams::default());
    let d = default.best().expect("the open doorway is ahead");
    assert!(
        d.confidence > 0.2 && d.confidence <= 1.0,
        "{}",
        d.confidence
    );
    // With every term weighted zero the confidence is the base alone.
    let flat = DetectorParams {
        confidence_base: 0.5,
        confidence_observed_weight: 0.0,
        confidence_jamb_weight: 0.0,
        confidence_volume_weight: 0.0,
        confidence_lintel_bonus: 0.0,
        ..DetectorParams::default()
    };
    let res = detect(&cloud, &flat);
    assert!(!res.doorways.is_empty());
    assert!(res.doorways.iter().all(|d| d.confidence == 0.5));
    // The weights change only the score, not where the doorway is.
    assert_eq!(res.best().unwrap().center, d.center);
    assert_eq!(res.gaps, default.gaps);
}

#[test]
fn a_region_of_interest_around_a_tracked_doorway_finds_it_as_the_full_frame_does() {
    use blendchair::doorway::{DoorwayAccumulator, roi_columns};
    use blendchair::sensors::depth::capture_columns_into;
    let cam = DepthCameraParams::default();
    let params = DetectorParams::default();
    let mut engaged = 0;
    for name in PAPER_SCENES {
        let scene = Scene::load(format!("scenes/{name}.ron")).unwrap();
        let truth = scene.truth.unwrap();
        for (dist, off) in [
            (3.5, 0.0),
            (3.0, 15.0),
            (3.0, -15.0),
            (2.5, 0.0),
            (3.2, 25.0),
        ] {
            let pose = pose_towards(&truth, &cam, dist, off, 0.0);
            if !pose_is_free(&scene, pose) {
                continue;
            }
            let full = capture(&scene, pose, &cam, &mut ChaCha8Rng::seed_from_u64(3));
            let Some(found) = DoorwayAccumulator::new()
                .detect(&full, pose, 0.0, &params)
                .best()
                .copied()
            else {
                continue;
            };
            let Some(cols) = roi_columns(&full.camera, pose, &found.to_world(pose), &params) else {
                continue;
            };
            engaged += 1;
            let mut roi = PointCloud::dropout(&cam.camera_model());
            let rendered = capture_columns_into(
                &scene,
                pose,
                &cam,
                &mut ChaCha8Rng::seed_from_u64(3),
                &mut roi,
                cols.clone(),
            );
            assert!(rendered.start <= cols.start && rendered.end >= cols.end);
            let w = cam.width as usize;
            for (i, (p, s)) in roi.points.iter().zip(&roi.status).enumerate() {
                if rendered.contains(&((i % w) as u32)) {
                    assert_eq!(*s, full.status[i]);
                    assert!(p.to_array() == full.points[i].to_array() || !p.is_finite());
                } else {
                    assert_eq!(*s, PixelStatus::Dropout);
                }
            }
            let columns = rendered.start as usize..rendered.end as usize;
            let result =
                DoorwayAccumulator::new().detect_columns(&roi, pose, 0.0, &params, columns);
            let d = result
                .best()
                .unwrap_or_else(|| panic!("{name} {dist} {off}: {:?}", result.reason));
            assert!(
                d.center.distance(found.center) < 0.02
                    && d.normal.angle_to(found.normal).abs().to_degrees() < 1.0
                    && (d.width - found.width).abs() < 0.02,
                "{name} {dist} {off}: ROI {d:?}, full {found:?}"
            );
        }
    }
    assert!(
        engaged >= 3,
        "the region of interest was used {engaged} times"
    );
}

#[test]
fn an_empty_region_of_interest_reads_nothing_and_keeps_the_window() {
    // What the simulation hands the accumulator while the tracked doorway is out of view
    // (`DetectorParams::skip_out_of_view`): no column. Nothing is read, the reason says
    // so, and the walls' evidence of earlier frames stays until the window drops it.
    use blendchair::doorway::DoorwayAccumulator;
    let cam = DepthCameraParams::default();
    let params = DetectorParams::default();
    let scene = Scene::load("scenes/open_doorway.ron").unwrap();
    let truth = scene.truth.unwrap();
    let pose = pose_towards(&truth, &cam, 3.0, 0.0, 0.0);
    let full = capture(&scene, pose, &cam, &mut ChaCha8Rng::seed_from_u64(5));
    let mut acc = DoorwayAccumulator::new();
    assert!(acc.detect(&full, pose, 0.0, &params).best().is_some());
    let walls = acc.tracked_walls();
    assert!(walls > 0);
    let empty = PointCloud::dropout(&cam.camera_model());
    let r = acc.detect_columns(&empty, pose, 0.5, &params, 0..0);
    assert_eq!(r.reason, Some(NoDoorway::NoColumnsRead));
    assert!(r.doorways.is_empty() && r.walls.is_empty() && r.ground.is_none());
    assert_eq!(
        acc.tracked_walls(),
        walls,
        "evidence within the window stays"
    );
    // Even an empty region of a full frame reads nothing.
    let r = acc.detect_columns(&full, pose, 1.0, &params, 320..320);
    assert_eq!(r.reason, Some(NoDoorway::NoColumnsRead));
    let late = params.accumulate_window_s as f64 + 0.5;
    acc.detect_columns(&empty, pose, late, &params, 0..0);
    assert_eq!(
        acc.tracked_walls(),
        0,
        "evidence older than the window is dropped"
    );
    // An empty cloud is still an empty cloud.
    let r = acc.detect_columns(&PointCloud::invalid(0, 0), pose, late, &params, 0..0);
    assert_eq!(r.reason, Some(NoDoorway::EmptyCloud));
}
