//! Evaluation: the stress tests are real (user-only collides), the variance blender is safe
//! under them, and a small campaign writes files that parse.

use std::sync::Arc;

use blendchair::blend::BlendMode;
use blendchair::chair::ChairParams;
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
        assist: assist(),
        chair: ChairParams::default(),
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
        assert!((2.0..=4.0).contains(&back), "{back}");
    }
    assert!(a.windows(2).any(|w| (w[0].x - w[1].x).abs() > 0.05));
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
        seed: 0,
        model: a.model.clone().unwrap(),
        assist: a,
        params: EpisodeParams {
            timeout: 25.0,
            ..EpisodeParams::default()
        },
        gain_sweep: vec![1.0],
        sigma_sweep: vec![3.0],
        learning_curve: Vec::new(),
        sweep_starts: 1,
        chair: ChairParams::default(),
    };
    // Main matrix 2 × 2; per stress user: unguarded variance + distance, one gain, one σ multiplier.
    assert_eq!(campaign.episode_count(), 2 * 2 + 6 * 4);
    let result = campaign.run(&|| {});
    let dir = tempfile::tempdir().unwrap();
    let metrics = dir.path().join("metrics.csv");
    report::write_metrics(&metrics, &result.main).unwrap();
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
    assert_eq!(rdr.records().count(), 4);
    let text = report::render(&result, "test");
    for c in [
        "**C1**",
        "**C2**",
        "**C3**",
        "**C4**",
        "**C5**",
        "gain sweep",
        "σ multiplier",
    ] {
        assert!(text.contains(c), "report lacks {c}");
    }
}

/// C1 is a safety requirement: the default campaign's stress episodes of the variance blender
/// (same scenes, users, start poses and seeds as `evaluate`'s defaults, detector on) never
/// collide while blending.
#[test]
fn c1_holds_on_the_default_campaigns_stress_episodes() {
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
        seed: 0,
        model,
        assist,
        params: EpisodeParams::default(),
        gain_sweep: Vec::new(),
        sigma_sweep: Vec::new(),
        learning_curve: Vec::new(),
        sweep_starts: 0,
        chair: ChairParams::default(),
    };
    let result = campaign.run(&|| {});
    let c = report::claims(&result);
    assert_eq!(c.c1_episodes, 64);
    assert_eq!(
        c.c1_collisions, 0,
        "variance collided while blending under stress"
    );
}
