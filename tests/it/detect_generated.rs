//! Issue 13, item 3: the detector on layouts it was not built around — a corridor side door
//! seen at a grazing angle, a door with one jamb out of view (accumulation over frames, the
//! look-around), thick walls, and the acceptance figures on generated scenes.

use std::sync::Arc;

use blendchair::assist::AssistState;
use blendchair::doorway::{DetectorParams, DoorwayAccumulator, detect};
use blendchair::eval::detection::{DetectionTally, SurveyParams, survey_scene};
use blendchair::geom::Pose2;
use blendchair::scene::generate::{Family, generate};
use blendchair::scene::{DoorwayTruth, Scene};
use blendchair::sensors::depth::{DepthCameraParams, capture};
use blendchair::sim::SimConfig;
use glam::Vec2;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

/// Issue 13: the detected centre within this of the opening's centre on walls 0.10–0.35 m
/// thick, m.
const MAX_CENTRE_ERROR_M: f32 = 0.05;

/// A door with one jamb out of view at the request is found within this, simulated s (a
/// 60° look-around to the wrong side and back past the request heading at 0.5 rad/s).
const JAMB_OUT_OF_VIEW_FOUND_S: f32 = 8.0;

/// Issue 13's acceptance: the share of doors within 4 m and 45° of the heading found.
const MIN_IN_SCOPE_RATE: f32 = 0.95;

/// Generated scenes surveyed per family in the acceptance test (small for a debug build).
const PER_FAMILY: usize = 8;

/// The acceptance test's scene seed.
const SEED: u64 = 13;

fn generated(family: Family, seed: u64, index: usize) -> Arc<Scene> {
    let g = generate(family, seed, index).unwrap();
    Arc::new(Scene::parse(&g.text, &g.info.file).unwrap())
}

/// One frame from `pose`, its camera noise seeded.
fn frame(scene: &Scene, pose: Pose2, seed: u64) -> blendchair::sensors::depth::PointCloud {
    capture(
        scene,
        pose,
        &DepthCameraParams::default(),
        &mut ChaCha8Rng::seed_from_u64(seed),
    )
}

/// The world-frame centre error of the best single-frame detection, if any.
fn detect_error(scene: &Scene, pose: Pose2, truth: &DoorwayTruth) -> Option<f32> {
    let found = detect(&frame(scene, pose, 1), &DetectorParams::default());
    found
        .best()
        .map(|d| d.to_world(pose).center.distance(truth.center))
}

/// The bearing (radians, from the camera's axis) of a world point seen by a chair at `pose`.
fn bearing(pose: Pose2, p: Vec2) -> f32 {
    let cam = DepthCameraParams::default();
    let eye = pose.transform_point(Vec2::new(cam.mount_x_m, cam.mount_y_m));
    let local = Pose2::new(eye.x, eye.y, pose.theta).inverse_transform_point(p);
    local.y.atan2(local.x)
}

/// The jambs' near-face corners of a doorway.
fn jambs(t: &DoorwayTruth) -> [Vec2; 2] {
    let face = t.center - t.normal * (0.5 * t.wall_thickness);
    let along = t.normal.perp() * (0.5 * t.width);
    [face + along, face - along]
}

#[test]
fn a_corridor_side_door_seen_at_a_grazing_angle_is_detected() {
    // Every corridor scene whose door has both jambs in the camera's view from the start
    // (the chair in the corridor, turned ≤ 10° toward the door: the door wall is seen at
    // 10–35°). Today's detector loses these gaps behind the wall's thickness.
    let half_fov = (DepthCameraParams::default().hfov_deg * 0.5).to_radians();
    let mut tried = 0;
    for i in 0..12 {
        let scene = generated(Family::Corridor, 7, i);
        let t = scene.truth.unwrap();
        let start = scene.start;
        let in_view = jambs(&t).iter().all(|j| {
            bearing(start, *j).abs() < half_fov - 0.02 && j.distance(start.position()) < 3.5
        });
        if !in_view {
            continue;
        }
        tried += 1;
        let err = detect_error(&scene, start, &t);
        assert!(
            err.is_some_and(|e| e <= MAX_CENTRE_ERROR_M * 2.0),
            "{}: the side door {:.2} m away was not found ({err:?})",
            scene.name(),
            t.center.distance(start.position())
        );
    }
    assert!(
        tried >= 3,
        "only {tried} corridor starts see the whole door"
    );
}

#[test]
fn frames_that_each_see_one_jamb_are_fused_into_the_doorway() {
    // The chair turned 28° left sees the left jamb and part of the opening; turned 28°
    // right, the right jamb and the rest. Neither frame alone holds a door; their sum does.
    let scene = Scene::load("scenes/open_doorway.ron").unwrap();
    let t = scene.truth.unwrap();
    let params = DetectorParams::default();
    let turn = 28f32.to_radians();
    let poses = [
        Pose2::new(scene.start.x, scene.start.y, scene.start.theta + turn),
        Pose2::new(scene.start.x, scene.start.y, scene.start.theta - turn),
    ];
    let mut acc = DoorwayAccumulator::new();
    for (k, pose) in poses.iter().enumerate() {
        let cloud = frame(&scene, *pose, 10 + k as u64);
        assert!(
            detect(&cloud, &params).best().is_none(),
            "frame {k} alone already holds the door"
        );
        let fused = acc.detect(&cloud, *pose, 0.5 * k as f64, &params);
        if k == 0 {
            assert!(fused.best().is_none(), "one jamb is not a door");
        } else {
            let d = fused
                .best()
                .unwrap_or_else(|| panic!("not fused: {:?}", fused.reason))
                .to_world(*pose);
            assert!(
                d.center.distance(t.center) <= MAX_CENTRE_ERROR_M,
                "centre {} vs {}",
                d.center,
                t.center
            );
            assert!((d.width - t.width).abs() < 0.05, "width {}", d.width);
        }
    }
    // Evidence older than the window is forgotten: the second frame alone, much later, is
    // one jamb again.
    let late = params.accumulate_window_s as f64 + 10.0;
    let cloud = frame(&scene, poses[1], 12);
    acc.detect(&cloud, poses[1], late, &params);
    let cloud = frame(&scene, poses[0], 13);
    assert!(
        acc.detect(
            &cloud,
            poses[0],
            late + 2.0 * params.accumulate_window_s as f64,
            &params
        )
        .best()
        .is_none()
    );
}

#[test]
fn a_door_whose_near_jamb_is_out_of_view_is_found_by_looking_around() {
    // The open doorway with the chair turned 30° right of it at the request: the left jamb
    // is in view, the right one 11° outside the field of view. The look-around turns until
    // both are seen; the state is `looking` meanwhile, in the run's log too.
    let scene = Arc::new(Scene::load("scenes/open_doorway.ron").unwrap());
    let t = scene.truth.unwrap();
    for turn_deg in [30.0f32, -30.0] {
        let start = Pose2::new(
            scene.start.x,
            scene.start.y,
            scene.start.theta - turn_deg.to_radians(),
        );
        assert!(
            detect_error(&scene, start, &t).is_none(),
            "{turn_deg}°: the door is found without turning"
        );
        let config = SimConfig {
            start: Some(start),
            log: true,
            ..SimConfig::default()
        };
        let params = SurveyParams {
            seconds: JAMB_OUT_OF_VIEW_FOUND_S,
            ..SurveyParams::default()
        };
        let case = survey_scene(scene.clone(), &config, &params).unwrap();
        assert!(
            case.goal_is_target,
            "{turn_deg}°: not found within {JAMB_OUT_OF_VIEW_FOUND_S} s: {case:?}"
        );
        assert!(case.looked, "{turn_deg}°: found without looking around");
        assert!(case.centre_error_m.unwrap() <= MAX_CENTRE_ERROR_M);
    }
}

#[test]
fn the_look_around_is_logged_and_stops_when_assistance_is_released() {
    use blendchair::input::{UserCommand, UserModel, UserObservation};
    /// Holds the button for `until` seconds, then lets go; never drives.
    struct HoldThenRelease {
        until: f32,
    }
    impl UserModel for HoldThenRelease {
        fn name(&self) -> &str {
            "hold-then-release"
        }
        fn command(&mut self, obs: &UserObservation) -> UserCommand {
            UserCommand {
                assist: obs.t < self.until,
                connected: true,
                ..UserCommand::default()
            }
        }
    }
    // No doorway anywhere: the chair looks around, and stops turning at the release.
    let scene = generated(Family::NoOpening, 3, 0);
    let mut sim = blendchair::sim::Sim::new(
        scene,
        SimConfig {
            log: true,
            assist: blendchair::sim::AssistConfig {
                mode: blendchair::blend::BlendMode::Planner,
                ..Default::default()
            },
            ..SimConfig::default()
        },
        Box::new(HoldThenRelease { until: 2.0 }),
    )
    .unwrap();
    let mut looked = false;
    while sim.time() < 2.0 {
        sim.step();
        looked |= sim.assistance().state == AssistState::Looking;
    }
    assert!(looked, "no look-around: {:?}", sim.assistance().reason);
    let turned = sim.pose().theta;
    sim.run_for(2.0);
    assert_eq!(sim.assistance().state, AssistState::Off);
    assert!(sim.drive_command().omega.abs() < 1e-6);
    assert!(
        (sim.pose().theta - turned).abs() < 0.1,
        "still turning after the release"
    );
    assert!(
        sim.run_log()
            .rows
            .iter()
            .any(|r| r.assist_state == AssistState::Looking),
        "the log never says `looking`"
    );
}

/// Issue 13, the look-around close before a door: the chair's centre 1.05 m before the
/// wall's face, 4 cm inside one jamb, turning through ±28° about the bearing of the door's
/// centre (nine frames fused, as the look-around sees them). The camera, 0.35 m ahead of
/// the centre, then sees the wall beside that jamb nearer than its 0.8 m minimum range:
/// "too near" returns where the face itself lies within that range are the face's, so the
/// jamb is bounded there. Before, they counted as blocked rays, the gap ran on into the
/// wall and every door was rejected as too wide (`room-13-0352` of the survey).
#[test]
fn a_jamb_nearer_than_the_camera_s_minimum_range_still_bounds_the_door() {
    let cam = DepthCameraParams::default();
    let params = DetectorParams::default();
    let (mut found, mut worst) = (0, 0.0f32);
    for i in 0..24 {
        let scene = generated(Family::Room, 21, i);
        let t = scene.truth.unwrap();
        let face = t.center - t.normal * (0.5 * t.wall_thickness);
        let foot = face + t.normal.perp() * (0.5 * t.width - 0.04);
        let chair = foot - t.normal * 1.05;
        let aim = (t.center - chair).to_angle();
        let mut acc = DoorwayAccumulator::new();
        let mut best = None;
        for k in 0..=8u64 {
            let pose = Pose2::new(chair.x, chair.y, aim - 0.5 + k as f32 * 0.125);
            let cloud = capture(&scene, pose, &cam, &mut ChaCha8Rng::seed_from_u64(k));
            if let Some(d) = acc.detect(&cloud, pose, 0.25 * k as f64, &params).best() {
                best = Some(d.to_world(pose));
            }
        }
        let Some(d) = best else { continue };
        let err = d.center.distance(t.center);
        assert!(
            err <= MAX_CENTRE_ERROR_M && (d.width - t.width).abs() < 0.05,
            "{}: centre {err:.3} m off, width {:.3} for {:.3}",
            scene.name(),
            d.width,
            t.width
        );
        found += 1;
        worst = worst.max(err);
    }
    // 11 of 24 are found (none before); in the others the camera sees too little of the
    // wall beyond the range to find the wall at all.
    assert!(found >= 8, "only {found} of 24 doors found from 1.05 m");
    eprintln!("{found} of 24 found, worst centre error {worst:.3} m");
}

/// A pillar standing out from a side wall is not a doorway. Seen along a line through the
/// pillar's face, the stretch between the pillar and the side wall is a gap of door width,
/// and the side wall, where it crosses that line, was "wall" beside it; the chair was sent to
/// a goal inside the room it stood in (issue 13, the seed-19 survey: `clutter-19-0308`
/// and `clutter-19-0052`, each a 0.27 m cylinder near the room's wall, found while looking
/// around). A jamb's wall must lie on the face plane; a side wall puts its points behind it.
/// The real door of each scene is still found from in front of it.
#[test]
fn a_pillar_beside_a_side_wall_is_not_a_doorway() {
    let params = DetectorParams::default();
    for (index, (x, y, deg)) in [
        (308, (1.354, 1.922, 175.0f32)),
        (52, (1.07, -2.471, -124.0)),
    ] {
        let scene = generated(Family::Clutter, 19, index);
        assert_eq!(scene.name(), format!("clutter-19-{index:04}"));
        let t = scene.truth.unwrap();
        let pose = Pose2::new(x, y, deg.to_radians());
        for seed in 0..4 {
            for d in detect(&frame(&scene, pose, seed), &params).doorways {
                let d = d.to_world(pose);
                assert!(
                    d.center.distance(t.center) < 0.3,
                    "{} (noise seed {seed}): a doorway at ({:.2}, {:.2}), the door is at ({:.2}, {:.2})",
                    scene.name(),
                    d.center.x,
                    d.center.y,
                    t.center.x,
                    t.center.y
                );
            }
        }
        let before = t.center - t.normal * 2.0;
        let facing = Pose2::new(before.x, before.y, t.normal.to_angle());
        let err = detect_error(&scene, facing, &t);
        assert!(
            err.is_some_and(|e| e <= MAX_CENTRE_ERROR_M),
            "{}: the door from 2 m in front of it: {err:?}",
            scene.name()
        );
    }
}

#[test]
fn on_thick_walls_the_centre_is_within_five_centimetres() {
    // Room scenes of every wall thickness, seen from 2.5 m straight before the door: the
    // centre (the midpoint between the jambs, on the wall's centre line, as the scene's
    // ground truth) within 5 cm.
    let (mut thinnest, mut thickest) = (f32::MAX, 0.0f32);
    let mut worst = 0.0f32;
    for i in 0..24 {
        let scene = generated(Family::Room, 21, i);
        let t = scene.truth.unwrap();
        let cam = DepthCameraParams::default().mount_x_m;
        let eye = t.center - t.normal * (2.5 + 0.5 * t.wall_thickness);
        let heading = t.normal.to_angle();
        let chair = eye - t.normal * cam;
        let pose = Pose2::new(chair.x, chair.y, heading);
        let err = detect_error(&scene, pose, &t)
            .unwrap_or_else(|| panic!("{}: not detected", scene.name()));
        assert!(
            err <= MAX_CENTRE_ERROR_M,
            "{}: wall {:.2} m, centre {err:.3} m off",
            scene.name(),
            t.wall_thickness
        );
        worst = worst.max(err);
        thinnest = thinnest.min(t.wall_thickness);
        thickest = thickest.max(t.wall_thickness);
    }
    assert!(
        thinnest < 0.15 && thickest > 0.30,
        "walls {thinnest}–{thickest} m"
    );
    eprintln!("worst centre error {worst:.3} m on walls {thinnest:.2}–{thickest:.2} m");
}

/// Surveys `PER_FAMILY` scenes of each of `families` (seed [`SEED`]) on two threads.
fn survey_families(families: &[Family]) -> Vec<blendchair::eval::detection::DetectionCase> {
    let mut all = Vec::new();
    for &family in families {
        for i in 0..PER_FAMILY {
            all.push(generated(family, SEED, i));
        }
    }
    // A fixed order that mixes families (two threads run the list in halves).
    all.shuffle(&mut ChaCha8Rng::seed_from_u64(SEED));
    let params = SurveyParams::default();
    let config = SimConfig::default();
    let run = |part: &[Arc<Scene>]| {
        part.iter()
            .map(|sc| survey_scene(sc.clone(), &config, &params).unwrap())
            .collect::<Vec<_>>()
    };
    let (a, b) = all.split_at(all.len() / 2);
    std::thread::scope(|s| {
        let ha = s.spawn(|| run(a));
        let hb = s.spawn(|| run(b));
        let mut v = ha.join().unwrap();
        v.extend(hb.join().unwrap());
        v
    })
}

#[test]
fn generated_negatives_give_no_goal() {
    // Issue 13's acceptance: not one goal on a closed door, a gap too narrow for the chair
    // or a wall without an opening, look-around and accumulation included.
    let negatives: Vec<Family> = Family::ALL
        .into_iter()
        .filter(|f| !f.has_target())
        .collect();
    let cases = survey_families(&negatives);
    let mut tally = DetectionTally::default();
    for c in &cases {
        tally.add(c);
    }
    assert_eq!(tally.negatives, negatives.len() * PER_FAMILY);
    let goals: Vec<_> = cases
        .iter()
        .filter(|c| c.goal_at_s.is_some())
        .map(|c| (&c.scene, c.goal_at_s))
        .collect();
    assert_eq!(tally.negative_goals, 0, "goals on negatives: {goals:?}");
    // They looked before they gave up.
    assert!(
        cases.iter().all(|c| c.looked),
        "a negative without a look-around"
    );
}

#[test]
fn generated_doors_in_scope_are_found() {
    // Issue 13's acceptance: doors within 4 m and 45° of the heading at the request found
    // (≥ 95 %), the right door each time.
    let positives: Vec<Family> = Family::ALL.into_iter().filter(|f| f.has_target()).collect();
    let cases = survey_families(&positives);
    let mut tally = DetectionTally::default();
    for c in &cases {
        tally.add(c);
    }
    let missed: Vec<_> = cases
        .iter()
        .filter(|c| c.in_scope && !c.goal_is_target)
        .map(|c| (&c.scene, c.goal_at_s, c.centre_error_m, &c.reason))
        .collect();
    assert!(tally.in_scope >= PER_FAMILY * 2);
    assert!(
        tally.in_scope_rate() >= MIN_IN_SCOPE_RATE,
        "{}/{} in scope found: {missed:#?}",
        tally.in_scope_found,
        tally.in_scope
    );
}
