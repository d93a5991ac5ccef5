//! Evaluation: the stress tests are real (user-only collides), the variance blender is safe
//! under them, and a small campaign writes files that parse.

use std::sync::Arc;

use blendchair::blend::BlendMode;
use blendchair::eval::campaign::{C1Study, CurveModel, EqualSafety};
use blendchair::eval::{Campaign, EpisodeParams, EpisodeSpec, report, run_episode, start_poses};
use blendchair::input::UserSpec;
use blendchair::scene::Scene;
use blendchair::sim::{AssistConfig, DoorwaySource};

const SCENES: [&str; 4] = ["open_doorway", "wall_left", "wall_right", "hallway"];

fn assist() -> AssistConfig {
    let model = Arc::new(blendchair::learning::load_model("assets/model.json", None).unwrap());
    AssistConfig {
        model: Some(model),
        doorway_source: DoorwaySource::GroundTruth,
        ..AssistConfig::default()
    }
}

fn episode(scene: &Arc<Scene>, blend: BlendMode, user: &str) -> blendchair::eval::EpisodeMetrics {
    let spec = EpisodeSpec {
        scene: scene.clone(),
        start_index: 0,
        start: scene.start,
        blend,
        user: UserSpec::parse(user, Some(Some(0.0)), None, None).unwrap(),
        seed: 1,
        // The paper's method: the collision monitor off, so that the user alone meets the
        // stress unprotected (with it on, the user-only runs stop before the walls).
        assist: AssistConfig {
            monitor: false,
            ..assist()
        },
        config: Default::default(),
    };
    run_episode(
        &spec,
        &EpisodeParams {
            timeout: 30.0,
            ..EpisodeParams::default()
        },
    )
    .0
}

#[test]
fn variance_survives_the_stress_tests_that_make_user_only_collide() {
    let mut user_collisions = 0;
    for name in SCENES {
        let scene = Arc::new(Scene::load(format!("scenes/{name}.ron")).unwrap());
        for user in ["hard-left@exit", "hard-right@exit"] {
            let v = episode(&scene, BlendMode::Variance, user);
            assert!(v.error.is_empty(), "{}", v.error);
            assert_eq!(
                v.collisions, 0,
                "variance collided in {name} with {user}: {v:?}"
            );
            let u = episode(&scene, BlendMode::User, user);
            user_collisions += u.collisions;
        }
    }
    assert!(
        user_collisions > 0,
        "the stress must be real: user-only should collide somewhere"
    );
}

#[test]
fn start_poses_are_varied_clear_and_deterministic() {
    let scene = Scene::load("scenes/wall_right.ron").unwrap();
    let a = start_poses(&scene, 12, 5);
    assert_eq!(a, start_poses(&scene, 12, 5));
    let d = scene.truth.unwrap();
    for p in &a {
        let back = -d.signed_distance(p.position());
        assert!((2.0..=3.4).contains(&back), "{back}");
    }
    assert!(a.windows(2).any(|w| (w[0].x - w[1].x).abs() > 0.05));
}

/// Issue 13: starts follow the scene's own start, whatever the layout. In a corridor with a
/// door in its side wall, the old sampler (2–4 m straight back from the door) put every start
/// behind the corridor's far wall, outside the building.
#[test]
fn start_poses_stay_near_the_scenes_start_in_generated_corridors() {
    use blendchair::scene::generate::{Family, generate};
    for index in 0..6 {
        let g = generate(Family::Corridor, 7, index).unwrap();
        let scene = Scene::parse(&g.text, "corridor.ron").unwrap();
        let d = scene.truth.unwrap();
        let side = d.signed_distance(scene.start.position()).signum();
        for p in start_poses(&scene, 8, 3) {
            assert!(
                p.position().distance(scene.start.position()) <= 0.8,
                "{p:?}"
            );
            assert_eq!(d.signed_distance(p.position()).signum(), side);
        }
    }
}

#[test]
fn a_small_campaign_writes_a_report_and_metrics_that_parse() {
    let scene = Arc::new(Scene::load("scenes/wall_right.ron").unwrap());
    let a = assist();
    let campaign = Campaign {
        scenes: vec![scene],
        blends: vec![BlendMode::Variance, BlendMode::Distance],
        users: vec![
            UserSpec::parse("hard-right@exit", Some(Some(0.0)), None, None).unwrap(),
            UserSpec::parse("cooperative", Some(Some(0.0)), None, None).unwrap(),
        ],
        starts: 1,
        main_guard: false,
        main_monitor: false,
        seed: 0,
        model: a.model.clone().unwrap(),
        learning_curve: vec![CurveModel {
            per_scene: 6,
            subset: 0,
            model: a.model.clone().unwrap(),
        }],
        assist: a,
        params: EpisodeParams {
            timeout: 25.0,
            ..EpisodeParams::default()
        },
        c1: Some(C1Study {
            starts: 1,
            seeds: 1,
            product_starts: 1,
        }),
        equal_safety: Some(EqualSafety {
            sigma_multipliers: vec![3.0],
            gains: vec![1.0],
            tune_starts: 1,
            judge_starts: 1,
        }),
        curve_users: vec!["hard-right@exit".into()],
        curve_starts: 1,
        config: Default::default(),
        sweep: None,
    };
    // Main matrix 2 × 2; per stress user: C1, product, tuning (variance, constant, distance at
    // one setting each) and judging (the same three); one curve model × one user.
    assert_eq!(campaign.episode_count(), 2 * 2 + 6 * (1 + 1 + 3 + 3) + 1);
    let result = campaign.run(&|| {});
    assert_eq!(result.episodes, campaign.episode_count());
    assert_eq!(
        result.chosen.len(),
        3,
        "one chosen setting per compared blender"
    );
    let dir = tempfile::tempdir().unwrap();
    let metrics = dir.path().join("metrics.csv");
    report::write_metrics(&metrics, &report::all_rows(&result)).unwrap();
    let mut rdr = csv::Reader::from_path(&metrics).unwrap();
    let headers = rdr.headers().unwrap().clone();
    for col in [
        "scene",
        "blend",
        "user",
        "start",
        "seed",
        "success",
        "collisions",
        "min_clearance_m",
        "time_s",
        "path_length_m",
        "jerk",
        "mean_beta",
        "authority",
        "authority_approach",
        "authority_entry",
        "authority_exit",
    ] {
        assert!(headers.iter().any(|h| h == col), "metrics.csv lacks {col}");
    }
    let set_col = headers
        .iter()
        .position(|h| h == "set")
        .expect("a set column");
    let sets: Vec<String> = rdr
        .records()
        .map(|r| r.unwrap()[set_col].to_string())
        .collect();
    assert_eq!(sets.len(), result.episodes);
    for set in ["main", "c1", "product", "tune", "judge", "curve"] {
        assert!(
            sets.iter().any(|s| s == set),
            "metrics.csv has no `{set}` rows"
        );
    }
    let text = report::render(&result, "test");
    for c in [
        "**C1**",
        "**C2**",
        "**C3**",
        "**C4**",
        "**C5**",
        "How the claims are judged",
        "Tuning set",
        "σ multiplier",
        "guarded product",
    ] {
        assert!(text.contains(c), "report lacks {c}");
    }
    // The learning curve's figure data: one point per number of demonstrations, each a share.
    let curve = report::curve_points(&result);
    assert!(!curve.is_empty(), "the curve ran");
    assert!(curve.windows(2).all(|w| w[0].demos < w[1].demos));
    for p in &curve {
        assert!((0.0..=1.0).contains(&p.colliding), "{p:?}");
        let (s, lo, hi) = p.success.expect("episodes ran");
        assert!(lo <= s && s <= hi && (0.0..=1.0).contains(&s), "{p:?}");
    }
    // Figures linked at their claims: the learning curve after C5, the frontier at C2.
    let figures = [
        report::ReportFigure::new("plots/learning_curve.png", "curve", report::FigureAt::C5),
        report::ReportFigure::new(
            "plots/frontier.png",
            "frontier",
            report::FigureAt::EqualSafety,
        ),
    ];
    let text = report::render_with_figures(&result, "test", &figures);
    let at = |s: &str| {
        text.find(s)
            .unwrap_or_else(|| panic!("{s} missing: {text}"))
    };
    assert!(at("- **C5** —") < at("(plots/learning_curve.png)"));
    assert!(at("(plots/learning_curve.png)") < at("(plots/learning_curve.svg)"));
    assert!(
        at("- **C2** —") < at("(plots/frontier.svg)")
            && at("(plots/frontier.svg)") < at("- **C3** —")
    );
}

/// The shipped product's safety requirement (not the paper's claim C1, which the report
/// judges guard-off): with the safety guard on, the variance blender under the exit stress
/// tests (four scenes × eight starts, detector on) never collides while blending.
#[test]
fn the_guarded_product_never_collides_while_blending_under_stress() {
    let scenes = SCENES
        .iter()
        .map(|n| Arc::new(Scene::load(format!("scenes/{n}.ron")).unwrap()))
        .collect();
    let model = Arc::new(blendchair::learning::load_model("assets/model.json", None).unwrap());
    let assist = AssistConfig {
        model: Some(model.clone()),
        ..AssistConfig::default()
    };
    let campaign = Campaign {
        scenes,
        blends: vec![BlendMode::Variance],
        users: ["hard-left@exit", "hard-right@exit"]
            .iter()
            .map(|u| UserSpec::parse(u, Some(Some(0.0)), None, None).unwrap())
            .collect(),
        starts: 8,
        main_guard: true,
        main_monitor: false,
        seed: 0,
        model,
        assist,
        params: EpisodeParams::default(),
        c1: None,
        equal_safety: None,
        learning_curve: Vec::new(),
        curve_users: Vec::new(),
        curve_starts: 0,
        config: Default::default(),
        sweep: None,
    };
    let result = campaign.run(&|| {});
    assert_eq!(result.main.len(), 64);
    let collisions: usize = result.main.iter().map(|m| m.collisions_assisted).sum();
    assert_eq!(
        collisions, 0,
        "the guarded product collided while blending under stress"
    );
}

/// Issue 13: a 0.86 m door into a hallway under 1.4 m wide puts the goal 1 m past the door
/// into the far wall's inflation; the planner reported `InvalidGoal` and assistance gave up
/// although the chair fits. The goal is now moved back toward the door (no nearer than
/// `PlannerParams::min_goal_distance_m` past it) until it is feasible.
#[test]
fn a_narrow_hallway_gets_an_adapted_goal_and_is_reached() {
    use blendchair::scene::generate::{Family, generate};
    let mut tried = 0;
    for index in 0..60 {
        let g = generate(Family::Hallway, 11, index).unwrap();
        let width = g.info.passage_width_m.unwrap();
        if !(1.25..1.4).contains(&width) {
            continue;
        }
        tried += 1;
        let scene = Arc::new(Scene::parse(&g.text, "hallway.ron").unwrap());
        let spec = EpisodeSpec {
            start_index: 0,
            start: scene.start,
            blend: BlendMode::Planner,
            user: UserSpec::parse("idle", None, None, None).unwrap(),
            seed: 1,
            assist: AssistConfig {
                doorway_source: blendchair::sim::DoorwaySource::GroundTruth,
                ..AssistConfig::default()
            },
            config: Default::default(),
            scene,
        };
        let (m, _) = run_episode(&spec, &EpisodeParams::default());
        assert!(
            m.reached_goal && m.collisions == 0,
            "hallway {width:.2} m wide (index {index}): {m:?}"
        );
        if tried == 3 {
            break;
        }
    }
    assert!(tried > 0, "no hallway in 1.25–1.4 m among the draws");
}
