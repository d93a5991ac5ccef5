//! Issue 13, items 2 and 5: a chair that never drives into what it has not seen, and is
//! safe when nobody assists — the unknown-sweep rule of the planner, the collision monitor,
//! the stuck state, and whole-episode collisions in the metrics.

use std::sync::Arc;

use blendchair::blend::BlendMode;
use blendchair::eval::episode::Failure;
use blendchair::eval::{EpisodeParams, EpisodeSpec, run_episode};
use blendchair::geom::Pose2;
use blendchair::input::UserSpec;
use blendchair::scene::Scene;
use blendchair::sim::{AssistConfig, AssistState, DoorwaySource, Sim, SimConfig};

/// A 1.6 m corridor along x (walls' faces at y = ±0.8), a 0.9 m door in its left (north)
/// wall 1.8 m ahead, a room beyond it; the chair 0.2 m right of the axis, turned 10° toward
/// the door. The issue's first failure: before issue 13 the planner-only chair hit the wall
/// (30 contacts in 60 s).
const CORRIDOR_SIDE_DOOR: &str = r#"(version: 1, name: "corridor_side_door",
    walls: [
        (from: (-2.0, 0.85), to: (6.0, 0.85), thickness: 0.1,
            doorways: [(id: "door", offset: 3.8, width: 0.9, lintel: 2.03, closed: false)]),
        (from: (-2.0, -0.85), to: (6.0, -0.85), thickness: 0.1),
        (from: (-2.0, -0.85), to: (-2.0, 0.85), thickness: 0.1),
        (from: (6.0, -0.85), to: (6.0, 0.85), thickness: 0.1),
        (from: (-2.0, 0.85), to: (-2.0, 4.5), thickness: 0.1),
        (from: (6.0, 0.85), to: (6.0, 4.5), thickness: 0.1),
        (from: (-2.0, 4.5), to: (6.0, 4.5), thickness: 0.1),
    ],
    start: (x: 0.0, y: -0.2, theta_deg: 10.0),
    target_doorway: Some("door"))"#;

/// A closed room, 4 m × 4 m inside; the chair 1.6 m from its east wall, facing it.
const CLOSED_ROOM: &str = r#"(version: 1, name: "closed_room",
    walls: [
        (from: (-2.0, -2.0), to: (2.0, -2.0), thickness: 0.1),
        (from: (2.0, -2.0), to: (2.0, 2.0), thickness: 0.1),
        (from: (2.0, 2.0), to: (-2.0, 2.0), thickness: 0.1),
        (from: (-2.0, 2.0), to: (-2.0, -2.0), thickness: 0.1),
    ],
    start: (x: 0.4, y: 0.0, theta_deg: 0.0))"#;

fn scene(text: &str, name: &str) -> Arc<Scene> {
    Arc::new(Scene::parse(text, name).unwrap())
}

fn config(monitor: bool) -> SimConfig {
    SimConfig {
        assist: AssistConfig {
            mode: BlendMode::Planner,
            doorway_source: DoorwaySource::GroundTruth,
            monitor,
            ..AssistConfig::default()
        },
        ..SimConfig::default()
    }
}

fn user(name: &str) -> Box<dyn blendchair::input::UserModel> {
    UserSpec::parse(name, Some(Some(0.0)), None, None)
        .unwrap()
        .build()
        .unwrap()
}

/// Runs until the goal is reached, the chair is stuck, or `seconds` pass.
fn run(sim: &mut Sim, seconds: f32) {
    while sim.time() < seconds
        && !matches!(
            sim.assistance().state,
            AssistState::Reached | AssistState::Stuck
        )
    {
        sim.step();
    }
}

fn corridor_outcome(monitor: bool) {
    let mut sim = Sim::new(
        scene(CORRIDOR_SIDE_DOOR, "corridor_side_door.ron"),
        config(monitor),
        user("idle"),
    )
    .unwrap();
    run(&mut sim, 60.0);
    let a = sim.assistance();
    assert!(
        sim.collisions().is_empty(),
        "monitor {monitor}: the chair touched a wall: {:?} (state {:?}, plan {:?})",
        sim.collisions(),
        a.state,
        a.plan
    );
    match a.state {
        AssistState::Reached => {}
        AssistState::Stuck => {
            // A clean stop: the chair stands still a second later.
            let reason = a.reason.map(|r| r.to_string()).unwrap_or_default();
            for _ in 0..100 {
                sim.step();
            }
            let v = sim.velocity();
            assert!(
                v.v.abs() < 1e-3 && v.omega.abs() < 1e-3,
                "stuck ({reason}) but moving: {v:?}"
            );
            assert!(sim.collisions().is_empty());
        }
        s => panic!(
            "monitor {monitor}: neither reached nor a clean stop after 60 s: {s:?}, {:?}, at {:?}",
            a.plan,
            sim.pose()
        ),
    }
}

/// The issue's first failure: before issue 13 the planner turned in place into the unseen
/// corridor wall within 0.7 s and pushed against it for the rest of the minute.
#[test]
fn a_side_door_in_a_corridor_is_reached_or_a_clean_stop_without_touching_a_wall() {
    corridor_outcome(true);
}

/// The same with the collision monitor off: the planner's own unknown-sweep rule and the
/// stuck stop are enough.
#[test]
fn the_corridor_side_door_is_safe_by_the_planner_alone() {
    corridor_outcome(false);
}

/// Item 5: assistance asked for, no doorway (the closed room), the user drives straight
/// at the wall: the collision monitor slows and stops the chair before contact.
#[test]
fn asking_for_assistance_with_no_doorway_stops_a_user_driving_into_a_wall() {
    let mut sim = Sim::new(
        scene(CLOSED_ROOM, "closed_room.ron"),
        config(true),
        user("straight"),
    )
    .unwrap();
    sim.run_for(12.0);
    let a = sim.assistance();
    assert_eq!(a.state, AssistState::NoDoorway, "{:?}", a.reason);
    assert!(sim.collisions().is_empty(), "{:?}", sim.collisions());
    assert!(a.monitor_stopped > 0 && a.monitor_slowed > 0, "{a:?}");
    assert!(sim.velocity().v.abs() < 1e-3, "{:?}", sim.velocity());
    // It stopped near the wall, not far from it: the monitor slows, it does not forbid.
    let front = sim.pose().x + 0.525;
    assert!(front > 1.5 && front < 1.95, "front at x = {front}");
    // Without the monitor (the paper's method) the same user hits the wall.
    let mut bare = Sim::new(
        scene(CLOSED_ROOM, "closed_room.ron"),
        config(false),
        user("straight"),
    )
    .unwrap();
    bare.run_for(12.0);
    assert!(!bare.collisions().is_empty());
}

/// Whole-episode collisions in the metrics, with who drove and the failure class.
#[test]
fn episode_metrics_count_whole_episode_collisions_by_driver_and_classify_the_failure() {
    let spec = |monitor: bool| EpisodeSpec {
        scene: scene(CLOSED_ROOM, "closed_room.ron"),
        start_index: 0,
        start: Pose2::new(0.4, 0.0, 0.0),
        blend: BlendMode::Planner,
        user: UserSpec::parse("straight", Some(Some(0.0)), None, None).unwrap(),
        seed: 3,
        assist: AssistConfig {
            doorway_source: DoorwaySource::GroundTruth,
            monitor,
            ..AssistConfig::default()
        },
        config: Default::default(),
    };
    let params = EpisodeParams {
        timeout: 10.0,
        ..EpisodeParams::default()
    };
    let (bare, _) = run_episode(&spec(false), &params);
    assert!(bare.collisions > 0);
    assert_eq!(bare.collisions_assisted, 0, "nobody assisted");
    assert_eq!(bare.collisions_user, bare.collisions);
    assert_eq!(bare.collisions_planner + bare.collisions_blend, 0);
    assert!(
        bare.collision_detail.contains("no-doorway user"),
        "{}",
        bare.collision_detail
    );
    assert_eq!(bare.failure.map(|f| f.name()), Some("no-doorway"));
    assert!(!bare.monitor);
    let (safe, _) = run_episode(&spec(true), &params);
    assert_eq!(safe.collisions, 0, "{}", safe.collision_detail);
    assert!(safe.monitor && safe.monitor_stopped > 0);
}

/// A wall 3 cm beside the chair's left side (nearer than the IR sensors' 0.1 m minimum
/// range): its face must not be cleared. Before the fix a "too near" reading was fused as a
/// hit at the minimum range *and a clearing of the beam before it*, so the cells holding the
/// wall's face read free; the guard and the planner then saw 6 cm more room than there was,
/// and a blended turn in a tight door swung the chair's rear into the jamb (campaign episode
/// 4e5d79c1bea7 of the guarded-product test).
#[test]
fn a_wall_nearer_than_the_ir_minimum_range_is_not_cleared() {
    let text = r#"(version: 1, name: "wall_beside",
        walls: [
            (from: (-3.0, 0.405), to: (3.0, 0.405), thickness: 0.1),
            (from: (-3.0, -2.0), to: (3.0, -2.0), thickness: 0.1),
            (from: (-3.0, -2.0), to: (-3.0, 0.405), thickness: 0.1),
            (from: (3.0, -2.0), to: (3.0, 0.405), thickness: 0.1),
        ],
        start: (x: 0.0, y: 0.0, theta_deg: 0.0))"#;
    let scene = scene(text, "wall_beside.ron");
    let mut sim = Sim::builder(scene, config(false), user("idle"))
        .unwrap()
        .build()
        .unwrap();
    while sim.time() < 2.0 {
        sim.step();
    }
    let left_ir = sim
        .ir_readings()
        .iter()
        .filter(|r| matches!(r, blendchair::sensors::ir::IrReading::TooNear))
        .count();
    assert!(left_ir >= 3, "the three left IR sensors read too near");
    let grid = &sim.perception().unwrap().grid;
    // The wall's face is at y = 0.355; the chair's side at y = 0.325.
    for x in [-0.4f32, -0.2, 0.0, 0.2, 0.4] {
        for y in [0.365f32, 0.38] {
            let state = grid.state_at(glam::Vec2::new(x, y));
            assert_ne!(
                state,
                Some(blendchair::perception::occupancy::CellState::Free),
                "the wall at ({x}, {y}) reads free"
            );
        }
    }
}

/// Back-up before "stuck" (Nav2's BackUp recovery). `corridor-13-0065` (generated, seed 13)
/// from the survey's start 0 and seed, planner only with the monitor on, as `evaluate
/// --monitor` runs it: the chair turns from the corridor into the side door at an angle and
/// wedges its front corner at the jamb, every forward rollout refused. Without back-ups it
/// stands there until "stuck" (it did before back-ups existed); with them it reverses, tries
/// again and reaches the goal, touching nothing.
#[test]
fn a_chair_wedged_at_a_jamb_backs_up_and_then_reaches_the_goal() {
    use blendchair::eval::episode::Failure;
    use blendchair::scene::generate::{Family, generate};
    let g = generate(Family::Corridor, 13, 65).unwrap();
    let scene = Arc::new(Scene::parse(&g.text, &g.info.file).unwrap());
    let run = |max_backups: u32| {
        let mut assist = AssistConfig {
            guard: false,
            monitor: true,
            ..AssistConfig::default()
        };
        assist.stuck.max_backups = max_backups;
        let spec = EpisodeSpec {
            scene: scene.clone(),
            start_index: 0,
            start: Pose2::new(-1.1688256, -1.5980958, (-65.120766f32).to_radians()),
            blend: BlendMode::Planner,
            user: UserSpec::parse("cooperative", Some(Some(0.0)), None, None).unwrap(),
            seed: 7309238967546613885,
            assist,
            config: Default::default(),
        };
        let mut slowest = 0.0f32;
        let (m, _) = blendchair::eval::episode::run_episode_observed(
            &spec,
            &EpisodeParams::default(),
            &mut |sim| slowest = slowest.min(sim.velocity().v),
        );
        (m, slowest)
    };
    let (without, reversed) = run(0);
    assert_eq!(
        (without.success, without.failure, without.collisions),
        (false, Some(Failure::Stuck), 0),
        "without back-ups: {without:?}"
    );
    assert!(
        reversed > -0.01,
        "the planner alone never reverses: {reversed}"
    );
    let (with, reversed) = run(2);
    assert!(with.success, "with back-ups: {with:?}");
    assert_eq!(with.collisions, 0);
    assert!(
        reversed < -0.05,
        "it reached the goal by backing up: {reversed}"
    );
}

/// The look-around ends though the collision monitor stops its turn. `corridor-13-0305`
/// (generated, seed 13: a 1.2 m corridor, the door in its side wall) from the survey's start
/// 0: no doorway is in view at the request, the look-around asks for a turn in place, and the
/// monitor stops it (a corner would meet the corridor wall). The look-around used to wait for
/// a heading that never came, "looking" for the whole 40 s; now each blocked direction is
/// given up after `LookParams::stall_s` and the request moves on.
#[test]
fn a_look_around_whose_turn_the_monitor_stops_still_ends() {
    use blendchair::scene::generate::{Family, generate};
    let g = generate(Family::Corridor, 13, 305).unwrap();
    let scene = Arc::new(Scene::parse(&g.text, &g.info.file).unwrap());
    let mut config = config(true);
    config.assist.doorway_source = DoorwaySource::Detector;
    config.seed = 963074460393852296;
    config.start = Some(Pose2::new(1.1738482, -6.0674024, 89.90398f32.to_radians()));
    let mut sim = Sim::new(scene, config, user("cooperative")).unwrap();
    let mut looked_until = 0.0;
    while sim.time() < 12.0 {
        sim.step();
        if sim.assistance().state == AssistState::Looking {
            looked_until = sim.time();
        }
    }
    assert!(looked_until > 0.0, "it looked around");
    let p = blendchair::assist::LookParams::default();
    assert!(
        looked_until < 2.0 * p.stall_s + 4.0,
        "still looking at {looked_until} s"
    );
    assert!(sim.collisions().is_empty());
}

/// An episode of issue 13's seed-13 stress survey as `evaluate` runs it: generated clutter
/// scene `index`, its start 0 (`x, y, θ°`) and seed, the variance blender on the shipped model
/// with `user`, guard and monitor on or off, and `config`.
fn clutter_stress_episode(
    index: usize,
    start: (f32, f32, f32),
    user: &str,
    seed: u64,
    guarded: bool,
    config: blendchair::config::Config,
) -> EpisodeSpec {
    use blendchair::scene::generate::{Family, generate};
    let g = generate(Family::Clutter, 13, index).unwrap();
    // The stress survey that found these episodes ran the model shipped then (the `signed`
    // form, K = 3); they keep it, so each replays the episode as it was found.
    let model =
        Arc::new(blendchair::learning::load_model("tests/data/model-signed.json", None).unwrap());
    EpisodeSpec {
        scene: Arc::new(Scene::parse(&g.text, &g.info.file).unwrap()),
        start_index: 0,
        start: Pose2::new(start.0, start.1, start.2.to_radians()),
        blend: BlendMode::Variance,
        user: UserSpec::parse(user, Some(Some(0.0)), None, None).unwrap(),
        seed,
        assist: AssistConfig {
            mode: BlendMode::Variance,
            model: Some(model),
            guard: guarded,
            monitor: guarded,
            ..AssistConfig::default()
        },
        config: Arc::new(config),
    }
}

/// The look-around turns where the chair stands, whoever else wants to drive.
/// `clutter-13-0412` (generated, seed 13) from the stress survey's start 0 and seed, the
/// variance blender with guard and monitor on and a user who pushes forward and hard left at
/// the exit: no doorway is in view at the request, so the chair looks around. The blend used to
/// pass the user's forward speed into the look's turn (checked for a turn in place): the
/// chair moved about a metre while "looking", and its rear corner met a clutter box at 8.29 s.
/// Now the turn drives alone, the chair stays where it stood while looking, and touches
/// nothing.
#[test]
fn the_look_around_turns_in_place_under_a_blend_with_a_pushing_user() {
    let spec = clutter_stress_episode(
        412,
        (1.3109944, 0.04770062, -96.67676),
        "hard-left@exit",
        9931605797222438750,
        true,
        Default::default(),
    );
    let (mut looked, mut drift) = (0usize, 0.0f32);
    let mut mark: Option<glam::Vec2> = None;
    let (m, _) = blendchair::eval::episode::run_episode_observed(
        &spec,
        &EpisodeParams::default(),
        &mut |sim| {
            let p = sim.pose().position();
            if sim.assistance().state == AssistState::Looking {
                looked += 1;
                let at = *mark.get_or_insert(p);
                drift = drift.max(at.distance(p));
            } else {
                mark = None;
            }
        },
    );
    assert!(looked > 0, "it looked around: {m:?}");
    assert!(drift < 0.05, "moved {drift} m while looking around");
    assert_eq!(m.collisions, 0, "{m:?}");
}

/// The back-up before "stuck" reverses, whoever else wants to drive. `clutter-13-0012`
/// (generated, seed 13) from the stress survey's start 0 and seed, the variance blender with
/// neither guard nor monitor (the paper's method alone) and a user who pushes forward and hard
/// left at the exit. Wedged by a box, the planner finds no feasible rollout and backs up. The
/// blend used to mix the user's forward push into the straight reverse (checked for the
/// reverse alone): the chair crept forward at 0.22 m/s instead and touched the box at 13.49 s.
/// Now the back-up drives alone: every tick of it reverses or stands, and the chair touches
/// nothing.
#[test]
fn the_back_up_reverses_under_a_blend_with_a_pushing_user() {
    use blendchair::assist::Driver;
    let spec = clutter_stress_episode(
        12,
        (-2.576058, 6.557301, 83.31325),
        "hard-left@exit",
        6454484906101101356,
        false,
        Default::default(),
    );
    let (mut backing, mut forward, mut blended) = (0usize, 0.0f32, 0usize);
    let (m, _) = blendchair::eval::episode::run_episode_observed(
        &spec,
        &EpisodeParams::default(),
        &mut |sim| {
            let a = sim.assistance();
            if a.backing_up {
                backing += 1;
                forward = forward.max(a.blend.command.v);
                blended += usize::from(a.driver != Driver::Planner);
            }
        },
    );
    assert!(backing > 0, "it backed up: {m:?}");
    assert_eq!(blended, 0, "ticks of the back-up driven by the blend");
    assert!(
        forward <= 0.0,
        "commanded {forward} m/s forward while backing up"
    );
    assert_eq!(m.collisions, 0, "{m:?}");
}

/// What no sensor can re-observe beside the chair is kept.
/// `clutter-13-0428` (generated, seed 13) from the stress survey's start 0 and seed, the
/// variance blender with guard and monitor on and a user who pushes forward and hard right:
/// for 20 s the planner turns in place against a box ahead and to the right, which the camera
/// no longer sees (nearer than its minimum range) and sees over toward the wall behind. With
/// neither height-aware clearing nor the hold zone the box was erased from the map, the guard
/// passed blends that crept forward a few millimetres at a time, and the chair touched it at
/// 26.91 s. Either keeps it: the hold zone (`occupancy.hold_radius_m` 1.15 m, off by default
/// because it costs planner-only success) or height-aware clearing (on by default: the rays
/// pass over the box's top and leave it).
#[test]
fn a_box_the_chair_stands_against_is_kept_in_the_map() {
    let run = |hold_radius_m: f32, height_aware: bool| {
        let mut config = blendchair::config::Config::default();
        config.perception.occupancy.hold_radius_m = hold_radius_m;
        config.perception.occupancy.height_aware_clearing = height_aware;
        let spec = clutter_stress_episode(
            428,
            (7.0932174, 3.0524335, -18.815918),
            "hard-right@exit",
            10376555319824216416,
            true,
            config,
        );
        run_episode(&spec, &EpisodeParams::default()).0
    };
    let default = blendchair::config::Config::default().perception.occupancy;
    assert!(default.height_aware_clearing && default.hold_radius_m == 0.0);
    let height_aware = run(0.0, true);
    assert_eq!(height_aware.collisions, 0, "{height_aware:?}");
    let held = run(1.15, false);
    assert_eq!(held.collisions, 0, "{held:?}");
    let forgotten = run(0.0, false);
    assert!(
        forgotten.collisions > 0,
        "with neither the chair crept into the box it forgot: {forgotten:?}"
    );
}

/// Sub-cell detail in the footprint check (issue 13). `room-13-0176` (generated, seed 13:
/// a 0.812 m door in a wall at 48° to the grid) from the survey's start 0 and seed, planner
/// only with the monitor on, as `evaluate --monitor` runs it. The wall's staircase of 5 cm
/// cells reaches into the opening and leaves the padded 0.69 m chair no feasible rollout
/// through it: with whole cells the chair backs up twice, re-enters the same wedge and is
/// stuck. With the sub-cells its hits fell in it passes, touching nothing.
#[test]
fn a_narrow_door_at_45_degrees_to_the_grid_is_passed_on_the_sub_cells_it_was_seen_in() {
    use blendchair::eval::episode::Failure;
    use blendchair::scene::generate::{Family, generate};
    let g = generate(Family::Room, 13, 176).unwrap();
    let scene = Arc::new(Scene::parse(&g.text, &g.info.file).unwrap());
    let run = |detail: bool| {
        let mut config = blendchair::config::Config::default();
        config.perception.occupancy.sub_cell_detail = detail;
        let spec = EpisodeSpec {
            scene: scene.clone(),
            start_index: 0,
            start: Pose2::new(2.2772067, 6.5127783, 28.327003f32.to_radians()),
            blend: BlendMode::Planner,
            user: UserSpec::parse("cooperative", Some(Some(0.0)), None, None).unwrap(),
            seed: 3435775452041435990,
            assist: AssistConfig {
                guard: false,
                monitor: true,
                ..AssistConfig::default()
            },
            config: Arc::new(config),
        };
        run_episode(&spec, &EpisodeParams::default()).0
    };
    let cells = run(false);
    assert_eq!(
        (cells.success, cells.failure, cells.collisions),
        (false, Some(Failure::Stuck), 0),
        "whole cells: {cells:?}"
    );
    let sub = run(true);
    assert!(sub.success, "sub-cells: {sub:?}");
    assert_eq!(sub.collisions, 0);
}

/// Looking again (`assist.look.max_looks`, 3 by default; issue 13). `corridor-13-0073`
/// (generated, seed 13: a 0.97 m door in the left wall of a 1.77 m corridor, 33° off the
/// heading at the request) from the survey's start 0 and seed, planner only with the
/// monitor on: the chair starts 0.2 m from the right wall, so the first look-around cannot
/// turn far enough to see the door, and with one look the user drives on alone ("no
/// doorway"). With three, the look made after the user has driven the chair a metre finds
/// it, and the planner takes the chair through. Both without the map fallback (stop 46,
/// `assist.look.map`), which reads this door from the map after the first look.
#[test]
fn a_door_the_first_look_could_not_turn_to_is_found_by_looking_again_further_on() {
    use blendchair::assist::look::LookParams;
    use blendchair::doorway::map::MapDoorwayParams;
    use blendchair::eval::episode::Failure;
    use blendchair::scene::generate::Family;
    let run_with = |max_looks: u32, map: bool| {
        let spec = survey_episode(
            Family::Corridor,
            73,
            (-1.9805816, 8.987814, -166.91365),
            BlendMode::Planner,
            "cooperative",
            18181476339180762993,
            AssistConfig {
                guard: false,
                monitor: true,
                look: LookParams {
                    max_looks,
                    map: MapDoorwayParams {
                        enabled: map,
                        ..MapDoorwayParams::default()
                    },
                    ..LookParams::default()
                },
                ..AssistConfig::default()
            },
        );
        run_episode(&spec, &EpisodeParams::default()).0
    };
    let run = |max_looks: u32| run_with(max_looks, false);
    assert_eq!(LookParams::default().max_looks, 3);
    let once = run(1);
    assert_eq!(
        (once.success, once.failure, once.doorway_found),
        (false, Some(Failure::NoDoorway), false),
        "one look: {once:?}"
    );
    let again = run(3);
    assert!(
        again.success && again.doorway_found,
        "three looks: {again:?}"
    );
    assert_eq!(again.collisions, 0);
    // With the map fallback one look is enough.
    let mapped = run_with(1, true);
    assert!(mapped.success && mapped.doorway_found, "{mapped:?}");
    assert_eq!(mapped.collisions, 0);
}

/// `clutter-13-0204` (issue 13's survey): a 1.21 m door 2° off the heading, 1.7 m ahead, too
/// wide for one frame from there to show wall on both sides of it. The look-around turned
/// left until one rear-right IR sample was lost (a dropout) and refused both remaining
/// directions on it, so the door was never seen beside its right jamb and the episode ended
/// "no doorway". A lost reading now holds the turn for a cycle (`Sweep::Unread`).
#[test]
fn a_look_around_is_not_ended_by_one_lost_ir_sample() {
    assert_planner_survey_succeeds(
        blendchair::scene::generate::Family::Clutter,
        204,
        (-4.1821723, 6.945676, 139.36665),
        17103011510798336991,
    );
}

/// Issue 13: `hallway-29-0122` (generated, seed 29: the held-out set of stop 45), planner
/// only, from the survey's start 0 and seed: a 1.22 m door in a 0.29 m wall 1.83 m away, its
/// far jamb 92° off the heading. The ±60° look-around never has that jamb in the camera's
/// view (it needs 62°), the user then drove on toward the door, and the next look, from
/// 0.9 m, was inside the camera's minimum range: "no doorway" for 40 s. The side IR beams
/// had mapped the wall on both sides of the opening during the first look; the map fallback
/// (`assist.look.map`, `doorway::map`) reads the door there.
#[test]
fn a_door_the_camera_never_sees_whole_is_read_from_the_map_after_the_look_around() {
    let run = |enabled: bool| {
        let mut assist = AssistConfig {
            guard: false,
            monitor: true,
            ..AssistConfig::default()
        };
        assist.look.map.enabled = enabled;
        let spec = survey_episode_of(
            29,
            blendchair::scene::generate::Family::Hallway,
            122,
            (8.442056, 6.2772665, -103.57052),
            BlendMode::Planner,
            "cooperative",
            13540426432744596438,
            assist,
        );
        run_episode(&spec, &EpisodeParams::default()).0
    };
    let m = run(true);
    assert!(m.success && m.doorway_found, "{m:?}");
    assert_eq!(m.collisions, 0);
    let off = run(false);
    assert!(!off.doorway_found, "{off:?}");
    assert_eq!(off.failure, Some(Failure::NoDoorway), "{off:?}");
}

/// Issue 13: `room-13-0352` (generated, seed 13), planner only, from the survey's start 0
/// and seed: a 1.03 m door in a 0.34 m wall, 1.28 m away and 21° off the heading. The
/// look-around turns the camera toward the wall, and the wall beside the near jamb is then
/// nearer than the camera's 0.8 m minimum range. Its "too near" returns counted as blocked
/// rays, so the gap ran on 0.45 m into the wall, every frame read a 1.46–1.50 m opening,
/// too wide for a door, and the episode ended "no doorway". They now bound the jamb.
#[test]
fn a_door_whose_near_jamb_is_within_the_camera_s_minimum_range_is_found() {
    assert_planner_survey_succeeds(
        blendchair::scene::generate::Family::Room,
        352,
        (-6.2237105, -3.9311628, -108.205605),
        14004413539642882204,
    );
}

/// The tracked doorway's jambs held from the detector's measurement (issue 13).
/// `hallway-13-0138` (generated, seed 13) from the stress survey's start 0 and seed: the
/// variance blender on the shipped model, guard and monitor on, a user who steers hard left
/// at the exit. The costmap lost the hallway-side corner of the right jamb (a camera ray
/// through the free part of its cell erased it at 18.2 s), and at 21.69 s the blend's exit
/// turn swung the chair's front-right corner into it: the only colliding episode of the 600
/// guarded stress runs. With the jamb rows held by the guard (`GuardParams::jamb_depth_m`,
/// 0.35 by default) the blend reaching them is handed to the planner, and nothing is
/// touched; held by the monitor instead (`MonitorParams::jamb_depth_m: 0.35`, off by
/// default for what it costs the stress users elsewhere) the turn is stopped, and nothing is
/// touched either; held by neither, on the build the collision was found on (no monitor
/// hysteresis, the map centred on the chair, every unknown cell under the footprint blind),
/// the collision is still there (with stop 45's map rules, which keep the corner's cell, it
/// is not: `as_before_stop_45`). The guard's rows hold on that build and on today's.
#[test]
fn a_jamb_corner_the_costmap_erased_is_held_from_the_detected_doorway() {
    let model = Arc::new(blendchair::learning::load_model("assets/model.json", None).unwrap());
    let run_as = |monitor_depth_m: f32, guard_depth_m: f32, as_found: bool| {
        let mut assist = guarded_variance(&model);
        assist.monitor_params.jamb_depth_m = monitor_depth_m;
        assist.guard_params.jamb_depth_m = guard_depth_m;
        let mut config = blendchair::config::Config::default();
        if as_found {
            // The build the collision was found on: no monitor hysteresis, the map centred
            // on the chair, every unknown cell under the footprint blind. Each of those,
            // landed after, changes this episode's path so that the erased corner is no
            // longer met.
            assist.monitor_params.release_within_s = 0.0;
            assist.planner.unknown_sweep.exempt_standing_cells = false;
            config.perception.occupancy.lookahead_m = 0.0;
            as_before_stop_45(&mut config.perception.occupancy);
        }
        let mut spec = survey_episode(
            blendchair::scene::generate::Family::Hallway,
            138,
            (-9.394056, 6.5769787, 21.395514),
            BlendMode::Variance,
            "hard-left@exit",
            7427595810269845675,
            assist,
        );
        spec.config = Arc::new(config);
        run_episode(&spec, &EpisodeParams::default()).0
    };
    let run =
        |monitor_depth_m: f32, guard_depth_m: f32| run_as(monitor_depth_m, guard_depth_m, false);
    let monitor_default = blendchair::assist::MonitorParams::default().jamb_depth_m;
    let guard_default = blendchair::assist::GuardParams::default().jamb_depth_m;
    assert_eq!((monitor_default, guard_default), (0.0, 0.35));
    let by_guard = run(monitor_default, guard_default);
    assert_eq!(by_guard.collisions, 0, "held by the guard: {by_guard:?}");
    let by_monitor = run(0.35, 0.0);
    assert_eq!(
        by_monitor.collisions, 0,
        "held by the monitor: {by_monitor:?}"
    );
    for as_found in [false, true] {
        let by_guard = run_as(monitor_default, guard_default, as_found);
        assert_eq!(by_guard.collisions, 0, "as found {as_found}: {by_guard:?}");
    }
    let neither = run_as(0.0, 0.0, true);
    assert!(neither.collisions > 0, "held by neither: {neither:?}");
}

/// `multi-door-23-0163`, of the held-out seed-23 layouts (issue 13, guarded stress): three
/// doors in one wall, the variance blender (guard and monitor on), a user who steers hard
/// left once through. Past door 2, turned back toward the wall, the chair backed up beside
/// the jamb of door 2; its left front IR beam slid off the jamb's corner into the opening,
/// and that beam's "no return" erased the corner's cell at 24.2 s. At 26.96 s the blend's
/// turn (and the planner's, when the guard handed over) put the front-right corner into the
/// jamb where the map, the guard and the monitor held nothing: the only colliding episode
/// of the 600. An IR beam now lowers an occupied cell only within 0.1 m of its hit, and a
/// beam without a return none (`OccupancyParams::ir_occupied_clearing_m`); with every
/// beam clearing every cell it crosses (`None`) the collision is still there.
#[test]
fn an_ir_beam_sliding_off_a_jamb_does_not_erase_the_jamb_s_corner() {
    let run = |reach: Option<f32>| {
        guarded_stress_23(
            blendchair::scene::generate::Family::MultiDoor,
            163,
            (1.4537617, -7.9534507, 29.988642),
            12500507107162270784,
            |o| o.ir_occupied_clearing_m = reach,
        )
    };
    let default = blendchair::perception::OccupancyParams::default().ir_occupied_clearing_m;
    assert_eq!(default, Some(0.1));
    let kept = run(default);
    assert_eq!(kept.collisions, 0, "the corner kept: {kept:?}");
    let erased = run(None);
    assert!(erased.collisions > 0, "every beam clearing: {erased:?}");
}

/// `clutter-23-0156`, of the held-out seed-23 layouts (issue 13, guarded stress): a room
/// with eight obstacles beyond a 1.19 m door, the user steering hard left once through.
/// Past the door the chair stood facing a 0.13 m post, which came within the camera's
/// 0.8 m minimum range as the blend crept forward; no ray saw it any more, and rays to the
/// floor past its sides erased its cells one by one (the last at 20 s). The monitor then
/// held nothing ahead but slowed the blend, which crept the front into the post at 36.3 s.
/// The pixels that return "too near" now reaffirm the first occupied cell under them
/// (`OccupancyParams::reaffirm_too_near`, on by default), and the post stays in the map;
/// off, the collision is there.
#[test]
fn a_post_inside_the_camera_s_minimum_range_stays_in_the_map() {
    let run = |reaffirm: bool| {
        guarded_stress_23(
            blendchair::scene::generate::Family::Clutter,
            156,
            (8.116802, -5.0504813, -134.63033),
            8555498501770830415,
            |o| o.reaffirm_too_near = reaffirm,
        )
    };
    let default = blendchair::perception::OccupancyParams::default().reaffirm_too_near;
    assert!(default);
    let kept = run(default);
    assert_eq!(kept.collisions, 0, "reaffirmed: {kept:?}");
    let erased = run(false);
    assert!(erased.collisions > 0, "not reaffirmed: {erased:?}");
}

/// `corridor-17-0465`, of the seed-17 layouts nothing was built on (issue 13): a 0.97 m door
/// in the left wall of a 1.47 m corridor, the exit stress user turning hard right. The
/// guard hands the blend to the planner, which turns in place slowly with the chair at 42°
/// to the corridor wall behind it, its rear-right corner closing on a wall that only the
/// three right IR beams show (0.12, 0.40, 0.70 m). Their hits, on one line, joined into one
/// wall (`MonitorParams::ir_join_max_angle_deg`, 60° by default, and `ir_join_tolerance_m`),
/// the monitor stops the turn before contact; with each hit only stretched along the
/// chair's own axis (0: joining off) the monitor merely slowed the turn, and the corner
/// touched the wall.
#[test]
fn a_wall_the_side_beams_show_at_an_angle_stops_the_planner_s_slow_turn_into_it() {
    let model = Arc::new(blendchair::learning::load_model("assets/model.json", None).unwrap());
    let run = |join_deg: f32| {
        let mut assist = guarded_variance(&model);
        assist.monitor_params.ir_join_max_angle_deg = join_deg;
        let spec = survey_episode_of(
            17,
            blendchair::scene::generate::Family::Corridor,
            465,
            (-0.77449334, 0.09818745, -152.24663),
            BlendMode::Variance,
            "hard-right@exit",
            13289571950424472192,
            assist,
        );
        run_episode(&spec, &EpisodeParams::default()).0
    };
    let default = blendchair::assist::MonitorParams::default().ir_join_max_angle_deg;
    assert_eq!(default, 60.0);
    let joined = run(default);
    assert_eq!(joined.collisions, 0, "joined: {joined:?}");
    let alone = run(0.0);
    assert!(alone.collisions > 0, "not joined: {alone:?}");
}

/// `corridor-19-0153`, of the seed-19 layouts nothing was built on (issue 13): a 1.27 m
/// corridor with a 1.17 m door in its right wall. Planner only, the look-around finds no
/// doorway and the cooperative user drives alone toward the left wall, through the monitor.
/// Without hysteresis (`MonitorParams::release_within_s` at `stop_within_s`) the monitor
/// alternated stop and slow as the predicted contact crossed 0.3 s, and the "slow" ticks
/// crept the chair into the wall (a collision at 18.66 s); held stopped until the contact is
/// 0.6 s away, it never touches.
#[test]
fn a_stop_for_a_predicted_contact_is_held_so_the_chair_does_not_creep_into_the_wall() {
    let run = |release_s: f32| {
        planner_only_19(
            blendchair::scene::generate::Family::Corridor,
            153,
            (-6.7387967, 9.164111, -86.96143),
            14406158612308058114,
            blendchair::config::Config::default(),
            |a| a.monitor_params.release_within_s = release_s,
        )
    };
    let default = blendchair::assist::MonitorParams::default();
    assert_eq!(default.release_within_s, 0.6);
    let held = run(default.release_within_s);
    assert_eq!(held.collisions, 0, "held: {held:?}");
    let flicker = run(default.stop_within_s);
    assert!(flicker.collisions > 0, "no hysteresis: {flicker:?}");
}

/// A planner-only episode (monitor on, guard off, the cooperative user) of the seed-19
/// layouts, under `config`, its assistance changed by `tweak`.
fn planner_only_19(
    family: blendchair::scene::generate::Family,
    index: usize,
    start: (f32, f32, f32),
    seed: u64,
    config: blendchair::config::Config,
    tweak: impl FnOnce(&mut AssistConfig),
) -> blendchair::eval::EpisodeMetrics {
    let mut assist = AssistConfig {
        guard: false,
        monitor: true,
        ..AssistConfig::default()
    };
    tweak(&mut assist);
    let mut spec = survey_episode_of(
        19,
        family,
        index,
        start,
        BlendMode::Planner,
        "cooperative",
        seed,
        assist,
    );
    spec.config = Arc::new(config);
    run_episode(&spec, &EpisodeParams::default()).0
}

/// `corridor-19-0137` (issue 13, planner only): a 0.96 m door in the right wall of a 1.66 m
/// corridor, 3.1 m ahead. With the rolling map centred on the chair, half the opening lay
/// past the 6 m window's edge, the goal on the window in the unknown room beyond; the
/// planner's field routed through unknown cells behind the chair — through the corridor's
/// unobserved wall — and the chair held (0, 0) until "stuck" at 5.1 s. The field now reaches
/// a goal on the window through the window's edge too (stop 43,
/// `planner::path::NavField::compute_near`), and the chair drives through with the map
/// centred (the default), as it does with the window moved toward the goal
/// (`OccupancyParams::lookahead_m: 1.5`, an option, with the standing cells exempted).
#[test]
fn a_door_past_the_edge_of_a_chair_centred_map_is_reached_through_the_window_s_edge() {
    let default = blendchair::perception::OccupancyParams::default().lookahead_m;
    assert_eq!(default, 0.0);
    let centred = planner_only_19(
        blendchair::scene::generate::Family::Corridor,
        137,
        (5.093492, 11.36224, -8.684643),
        16285338745149850794,
        blendchair::config::Config::default(),
        |_| {},
    );
    assert!(
        centred.success && centred.collisions == 0,
        "centred: {centred:?}"
    );
    let mut config = blendchair::config::Config::default();
    config.perception.occupancy.lookahead_m = 1.5;
    let ahead = planner_only_19(
        blendchair::scene::generate::Family::Corridor,
        137,
        (5.093492, 11.36224, -8.684643),
        16285338745149850794,
        config,
        |a| a.planner.unknown_sweep.exempt_standing_cells = true,
    );
    assert!(ahead.success && ahead.collisions == 0, "{ahead:?}");
}

/// `corridor-19-0025` (issue 13, planner only): a 0.91 m door in the right wall of a 1.61 m
/// corridor. The chair met it at about 15° and wedged in the opening, its front half through
/// and 8 cm of clearance at both jambs. Backing up 0.3 m (stops 41–43) left its front in
/// the opening, and it drove in again at the same angle until "stuck"; standing across the
/// doorway's wall the chair now backs up 0.6 m (`StuckParams::doorway_backup_distance_m`),
/// which frees its front corners, and it lines up and drives through. With the cells the
/// chair stands on not making a rollout blind (`UnknownSweepParams::exempt_standing_cells`,
/// an option) it never wedged: that still gets it through with the short back-up. The
/// short back-up's "stuck" is on the map as it was when it was found (every IR beam
/// clearing what it crosses, nothing reaffirmed by "too near" rays, stop 45): with those
/// rules the chair takes another path there.
#[test]
fn a_chair_wedged_in_a_side_door_backs_out_far_enough_to_line_up() {
    let run = |exempt: bool, backup_m: Option<f32>| {
        let mut config = blendchair::config::Config::default();
        if backup_m.is_some() {
            as_before_stop_45(&mut config.perception.occupancy);
        }
        planner_only_19(
            blendchair::scene::generate::Family::Corridor,
            25,
            (5.770553, 10.499214, -20.332216),
            3823790883194221688,
            config,
            |a| {
                a.planner.unknown_sweep.exempt_standing_cells = exempt;
                if let Some(d) = backup_m {
                    a.stuck.doorway_backup_distance_m = d;
                }
            },
        )
    };
    let default = blendchair::planner::PlannerParams::default()
        .unknown_sweep
        .exempt_standing_cells;
    assert!(!default, "off by default");
    let short = run(false, Some(0.3));
    assert!(!short.success, "0.3 m back-ups: {short:?}");
    assert_eq!(short.failure, Some(Failure::Stuck), "{short:?}");
    let full = run(false, None);
    assert!(
        full.success && full.collisions == 0,
        "the default: {full:?}"
    );
    let exempt = run(true, Some(0.3));
    assert!(exempt.success && exempt.collisions == 0, "{exempt:?}");
}

/// `corridor-19-0209` (issue 13, planner only): a 0.84 m door in the left wall of a 1.77 m
/// corridor, 3.2 m ahead. Last detected as the chair drove along the corridor, it was lost
/// 15 s later (`TrackerParams::lost_timeout_s`), while the chair backed out of the door
/// 0.8 m before it: its centre lay in the camera's view, its jambs did not. The goal was
/// dropped there and the chair stood without one. A doorway whose jambs are out of view
/// cannot be re-detected, so its goal is held now (`sim::sensing::doorway_in_camera_view`),
/// and the chair reaches it.
#[test]
fn a_door_too_near_to_see_whole_keeps_its_goal_while_the_chair_backs_out() {
    let run = planner_only_19(
        blendchair::scene::generate::Family::Corridor,
        209,
        (9.856972, 0.07896693, 88.79859),
        8638374559040336584,
        blendchair::config::Config::default(),
        |_| {},
    );
    assert!(run.success && run.collisions == 0, "{run:?}");
}

/// The map's rules before stop 45: every IR beam clears every cell it crosses
/// (`OccupancyParams::ir_occupied_clearing_m: None`) and "too near" depth rays reaffirm
/// nothing (`reaffirm_too_near: false`).
fn as_before_stop_45(p: &mut blendchair::perception::OccupancyParams) {
    p.ir_occupied_clearing_m = None;
    p.reaffirm_too_near = false;
}

/// A guarded stress episode of the seed-23 layouts (variance blending on the shipped model,
/// guard and monitor on, the user steering hard left at the exit), the map's parameters
/// changed by `tweak`.
fn guarded_stress_23(
    family: blendchair::scene::generate::Family,
    index: usize,
    start: (f32, f32, f32),
    seed: u64,
    tweak: impl FnOnce(&mut blendchair::perception::OccupancyParams),
) -> blendchair::eval::EpisodeMetrics {
    let model = Arc::new(blendchair::learning::load_model("assets/model.json", None).unwrap());
    let mut config = blendchair::config::Config::default();
    tweak(&mut config.perception.occupancy);
    let mut spec = survey_episode_of(
        23,
        family,
        index,
        start,
        BlendMode::Variance,
        "hard-left@exit",
        seed,
        guarded_variance(&model),
    );
    spec.config = Arc::new(config);
    run_episode(&spec, &EpisodeParams::default()).0
}

/// Variance blending on `model` with the guard and the collision monitor on: the guarded
/// stress surveys' assistance.
fn guarded_variance(model: &Arc<blendchair::learning::VarianceModel>) -> AssistConfig {
    AssistConfig {
        mode: BlendMode::Variance,
        model: Some(model.clone()),
        guard: true,
        monitor: true,
        ..AssistConfig::default()
    }
}

/// A planner-only episode of issue 13's seed-13 survey (monitor on, guard off, the
/// cooperative user) reaches its goal through the detected doorway without a collision.
fn assert_planner_survey_succeeds(
    family: blendchair::scene::generate::Family,
    index: usize,
    start: (f32, f32, f32),
    seed: u64,
) {
    let spec = survey_episode(
        family,
        index,
        start,
        BlendMode::Planner,
        "cooperative",
        seed,
        AssistConfig {
            guard: false,
            monitor: true,
            ..AssistConfig::default()
        },
    );
    let m = run_episode(&spec, &EpisodeParams::default()).0;
    assert!(m.success && m.doorway_found, "{m:?}");
    assert_eq!(m.collisions, 0);
}

/// An episode of issue 13's seed-13 surveys as `evaluate` runs it: generated `family` scene
/// `index`, its start 0 (`x, y, θ°`) and seed, `blend` with `user` asking at t = 0, and
/// `assist`.
fn survey_episode(
    family: blendchair::scene::generate::Family,
    index: usize,
    start: (f32, f32, f32),
    blend: BlendMode,
    user: &str,
    seed: u64,
    assist: AssistConfig,
) -> EpisodeSpec {
    survey_episode_of(13, family, index, start, blend, user, seed, assist)
}

/// [`survey_episode`] on the layouts generated with `layout_seed`.
#[allow(clippy::too_many_arguments)]
fn survey_episode_of(
    layout_seed: u64,
    family: blendchair::scene::generate::Family,
    index: usize,
    start: (f32, f32, f32),
    blend: BlendMode,
    user: &str,
    seed: u64,
    assist: AssistConfig,
) -> EpisodeSpec {
    let g = blendchair::scene::generate::generate(family, layout_seed, index).unwrap();
    EpisodeSpec {
        scene: Arc::new(Scene::parse(&g.text, &g.info.file).unwrap()),
        start_index: 0,
        start: Pose2::new(start.0, start.1, start.2.to_radians()),
        blend,
        user: UserSpec::parse(user, Some(Some(0.0)), None, None).unwrap(),
        seed,
        assist,
        config: Arc::new(blendchair::config::Config::default()),
    }
}
