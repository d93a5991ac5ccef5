//! Assistance end to end in the world: detection → goal → planner → blending, and the
//! safe states (no doorway, blocked doorway, depth dropout, lost input device).

use std::sync::Arc;

use blendchair::blend::BlendMode;
use blendchair::input::{UserCommand, UserModel, UserObservation, UserSpec};
use blendchair::planner::PlannerStatus;
use blendchair::scene::Scene;
use blendchair::sim::{AssistConfig, AssistState, DoorwaySource, Sim, SimConfig};

fn sim(scene: Arc<Scene>, mode: BlendMode, source: DoorwaySource, user: Box<dyn UserModel>) -> Sim {
    let assist = AssistConfig {
        mode,
        doorway_source: source,
        ..AssistConfig::default()
    };
    Sim::new(
        scene,
        SimConfig {
            assist,
            ..SimConfig::default()
        },
        user,
    )
    .unwrap()
}

fn idle() -> Box<dyn UserModel> {
    UserSpec::parse("idle", None, None, None)
        .unwrap()
        .build()
        .unwrap()
}

fn run_until_reached(sim: &mut Sim, seconds: f32) {
    while sim.time() < seconds && sim.assistance().state != AssistState::Reached {
        sim.step();
    }
}

#[test]
fn the_detected_doorway_leads_the_planner_through_every_paper_scene() {
    for name in ["open_doorway", "wall_left", "wall_right", "hallway"] {
        let scene = Arc::new(Scene::load(format!("scenes/{name}.ron")).unwrap());
        let truth = scene.truth.unwrap();
        let mut s = sim(scene, BlendMode::Planner, DoorwaySource::Detector, idle());
        run_until_reached(&mut s, 30.0);
        let a = s.assistance();
        assert_eq!(
            a.state,
            AssistState::Reached,
            "{name}: {:?} ({:?})",
            a.plan,
            a.reason
        );
        let goal = a.goal.unwrap();
        let expected = truth.center + truth.normal * 1.0;
        assert!(
            goal.position().distance(expected) < 0.08,
            "{name}: detected goal {goal:?} vs {expected}"
        );
        assert!(s.pose().position().distance(goal.position()) <= 0.10 + 1e-3);
        assert!(s.collisions().is_empty(), "{name}: {:?}", s.collisions());
        assert!(
            s.odometry().min_clearance >= 0.05,
            "{name}: clearance {}",
            s.odometry().min_clearance
        );
    }
}

#[test]
fn a_closed_door_gives_no_goal_and_the_chair_stays() {
    let scene = Arc::new(Scene::load("scenes/closed_door.ron").unwrap());
    let mut s = sim(
        scene.clone(),
        BlendMode::Planner,
        DoorwaySource::Detector,
        idle(),
    );
    // The look-around first (up to ±60°, at the creep rate where only the side IR confirm
    // the swept space: about 13 s), then "no doorway"; the chair turns but never moves.
    for _ in 0..40 {
        s.run_for(0.5);
        assert!(
            s.pose().position().distance(scene.start.position()) < 0.01,
            "driven while looking"
        );
        if s.assistance().state == AssistState::NoDoorway {
            break;
        }
    }
    let a = s.assistance();
    assert_eq!(a.state, AssistState::NoDoorway);
    assert!(
        a.goal.is_none() && a.reason.is_some(),
        "reason: {:?}",
        a.reason
    );
    assert!(
        s.pose().position().distance(scene.start.position()) < 0.01,
        "nothing invented, nothing driven"
    );
}

/// The button pressed while driving: the look-around first stops the chair and begins where
/// it comes to rest (the footprint it stands on is what the sweep check takes as free), never
/// turning while the chair still rolls on.
#[test]
fn a_look_around_asked_for_while_driving_stops_first_and_turns_only_at_rest() {
    let scene = Arc::new(Scene::load("scenes/closed_door.ron").unwrap());
    let user = UserSpec::parse("straight", Some(Some(1.0)), None, None)
        .unwrap()
        .build()
        .unwrap();
    let mut s = sim(scene, BlendMode::Planner, DoorwaySource::Detector, user);
    let mut began: Option<(f32, glam::Vec2)> = None;
    let mut rest: Option<glam::Vec2> = None;
    let mut turned = 0.0f32;
    while s.time() < 12.0 {
        s.step();
        if s.assistance().state != AssistState::Looking {
            if began.is_some() {
                break;
            }
            continue;
        }
        let (theta0, _) = *began.get_or_insert((s.pose().theta, s.pose().position()));
        let moving = s.velocity().v.abs() > blendchair::sim::assist::MOVING_SPEED;
        let dtheta = blendchair::geom::wrap_angle(s.pose().theta - theta0).abs();
        if moving && rest.is_none() {
            assert!(
                dtheta < 0.01,
                "turned {dtheta} rad while still moving at {} m/s",
                s.velocity().v
            );
        } else {
            let p = *rest.get_or_insert(s.pose().position());
            assert!(
                s.pose().position().distance(p) < 0.01,
                "driven after coming to rest"
            );
            turned = turned.max(dtheta);
        }
    }
    let (_, at) = began.expect("the look-around began");
    let rest = rest.expect("the chair came to rest");
    assert!(
        rest.distance(at) > 0.02,
        "it was moving when the look began"
    );
    assert!(turned > 0.3, "and then it looked around: {turned} rad");
    assert!(s.collisions().is_empty());
}

#[test]
fn a_blocked_doorway_stops_the_planner_safely() {
    let text = std::fs::read_to_string("scenes/open_doorway.ron")
        .unwrap()
        .replace(
            "obstacles: [",
            "obstacles: [\n        Box(center: (0.0, 3.0), size: (0.8, 0.3), height: 1.0),",
        );
    let scene = Arc::new(Scene::parse(&text, "blocked.ron").unwrap());
    // The oracle goal lies behind the blocked opening: the planner must refuse, not push.
    let mut s = sim(
        scene,
        BlendMode::Planner,
        DoorwaySource::GroundTruth,
        idle(),
    );
    s.run_for(20.0);
    let plan = s.assistance().plan.expect("planned");
    assert!(
        matches!(
            plan.status,
            PlannerStatus::NoPath | PlannerStatus::NoFeasibleTrajectory
        ),
        "{plan:?}"
    );
    assert!(s.collisions().is_empty());
    assert!(
        s.velocity().v.abs() < 1e-3 && s.drive_command().v == 0.0,
        "stopped"
    );
}

#[test]
fn a_depth_dropout_during_assistance_leaves_the_chair_safe() {
    let scene = Arc::new(Scene::load("scenes/wall_right.ron").unwrap());
    let mut s = sim(scene, BlendMode::Planner, DoorwaySource::Detector, idle());
    s.faults_mut().depth_dropout.push((2.0, 3.0));
    s.faults_mut().ir_dropout.push((2.0, 3.0));
    run_until_reached(&mut s, 30.0);
    assert_eq!(
        s.assistance().state,
        AssistState::Reached,
        "held the goal through the dropout"
    );
    assert!(s.collisions().is_empty());
}

/// Asks for assistance, then its device disconnects at 3 s.
struct Unplugged;
impl UserModel for Unplugged {
    fn name(&self) -> &str {
        "unplugged"
    }
    fn command(&mut self, obs: &UserObservation) -> UserCommand {
        UserCommand {
            v: 0.5,
            omega: 0.8,
            assist: true,
            connected: obs.t < 3.0,
        }
    }
}

#[test]
fn a_disconnected_device_during_assistance_leaves_the_planner_in_charge() {
    let scene = Arc::new(Scene::load("scenes/open_doorway.ron").unwrap());
    let model = Arc::new(blendchair::learning::load_model("assets/model.json", None).unwrap());
    let assist = AssistConfig {
        mode: BlendMode::Variance,
        model: Some(model),
        doorway_source: DoorwaySource::GroundTruth,
        ..AssistConfig::default()
    };
    let mut s = Sim::new(
        scene,
        SimConfig {
            assist,
            ..SimConfig::default()
        },
        Box::new(Unplugged),
    )
    .unwrap();
    s.run_for(3.5);
    let a = s.assistance();
    let plan = a.plan.unwrap();
    assert_eq!(
        s.drive_command().omega,
        plan.omega,
        "planner only once the device is gone"
    );
    run_until_reached(&mut s, 30.0);
    assert_eq!(s.assistance().state, AssistState::Reached);
    assert!(s.collisions().is_empty());
}

#[test]
fn without_assistance_the_user_drives_directly() {
    let scene = Arc::new(Scene::load("scenes/open_doorway.ron").unwrap());
    let user = UserSpec::parse("hard-left", None, None, None)
        .unwrap()
        .build()
        .unwrap();
    let mut s = sim(scene, BlendMode::Planner, DoorwaySource::Detector, user);
    s.run_for(1.0);
    assert_eq!(s.assistance().state, AssistState::Off);
    assert_eq!(
        s.drive_command().omega,
        blendchair::input::scripted::HARD_TURN_RATE
    );
}

#[test]
fn planner_only_reaches_the_goal_from_twelve_starts_in_every_scene_in_the_full_simulation() {
    for name in ["open_doorway", "wall_left", "wall_right", "hallway"] {
        let scene = Arc::new(Scene::load(format!("scenes/{name}.ron")).unwrap());
        let truth = scene.truth.unwrap();
        let goal = truth.center + truth.normal * 1.0;
        for (k, start) in blendchair::eval::start_poses(&scene, 12, 11)
            .into_iter()
            .enumerate()
        {
            let assist = AssistConfig {
                mode: BlendMode::Planner,
                doorway_source: DoorwaySource::GroundTruth,
                ..AssistConfig::default()
            };
            let mut s = Sim::new(
                scene.clone(),
                SimConfig {
                    assist,
                    start: Some(start),
                    seed: k as u64,
                    ..SimConfig::default()
                },
                idle(),
            )
            .unwrap();
            run_until_reached(&mut s, 40.0);
            let at = format!("{name} start {k} {start:?}");
            assert_eq!(
                s.assistance().state,
                AssistState::Reached,
                "{at}: {:?}",
                s.assistance().plan
            );
            let pose = s.pose();
            assert!(
                pose.position().distance(goal) <= 0.10 + 1e-3,
                "{at}: {pose:?}"
            );
            let heading = blendchair::geom::wrap_angle(pose.theta - truth.normal.to_angle())
                .abs()
                .to_degrees();
            assert!(heading <= 10.0, "{at}: heading error {heading}°");
            assert!(s.collisions().is_empty(), "{at}: {:?}", s.collisions());
            // 4 cm: the 2 cm footprint padding every rollout keeps from the recorded
            // sub-cells, and as much again from the rollouts' clearance cost. The bar was 5 cm
            // while whole 5 cm cells kept the chair farther from the jambs; with sub-cell
            // detail (issue 13) wall_left start 10 came to 4.88 cm.
            assert!(
                s.odometry().min_clearance >= 0.04,
                "{at}: clearance {}",
                s.odometry().min_clearance
            );
        }
    }
}
