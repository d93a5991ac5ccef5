//! Determinism that covers assistance: a full assisted episode (the depth-cloud detector,
//! the planner, GMR and the variance blender) hashed tick by tick is bit-identical for one
//! seed and differs for another; a campaign gives identical metrics on one thread and two.

use std::hash::{Hash, Hasher};
use std::sync::Arc;

use blendchair::blend::BlendMode;
use blendchair::eval::{Campaign, EpisodeParams, report};
use blendchair::input::UserSpec;
use blendchair::scene::Scene;
use blendchair::sim::{AssistConfig, AssistState, DoorwaySource, Sim, SimConfig};

fn model() -> Arc<blendchair::learning::VarianceModel> {
    Arc::new(blendchair::learning::load_model("assets/model.json", None).unwrap())
}

/// Hash of every tick's pose, IR readings and log row (user, blend, planner, β, σ) over an
/// assisted episode with a tremor user (its own seeded noise) in wall_right.
fn assisted_hash(seed: u64) -> (u64, AssistState, usize) {
    let scene = Arc::new(Scene::load("scenes/wall_right.ron").unwrap());
    let user = UserSpec::parse("tremor", Some(Some(0.0)), None, None)
        .unwrap()
        .with_seed(seed)
        .build()
        .unwrap();
    let config = SimConfig {
        seed,
        log: true,
        assist: AssistConfig {
            mode: BlendMode::Variance,
            model: Some(model()),
            doorway_source: DoorwaySource::Detector,
            ..AssistConfig::default()
        },
        ..SimConfig::default()
    };
    let mut sim = Sim::new(scene, config, user).unwrap();
    let mut h = std::collections::hash_map::DefaultHasher::new();
    let mut active_ticks = 0;
    for _ in 0..1200 {
        sim.step();
        let p = sim.pose();
        (p.x.to_bits(), p.y.to_bits(), p.theta.to_bits()).hash(&mut h);
        for r in sim.ir_readings() {
            format!("{r:?}").hash(&mut h);
        }
        if sim.assistance().state == AssistState::Active {
            active_ticks += 1;
        }
    }
    for row in &sim.run_log().rows {
        format!("{row:?}").hash(&mut h);
    }
    (h.finish(), sim.assistance().state, active_ticks)
}

#[test]
fn an_assisted_episode_is_bit_identical_for_one_seed() {
    let (a, state, active) = assisted_hash(7);
    assert!(
        active > 100 && matches!(state, AssistState::Active | AssistState::Reached),
        "the episode must exercise detection, planning and blending: {state:?} after {active} active ticks"
    );
    let (b, _, _) = assisted_hash(7);
    assert_eq!(a, b, "same seed, same assisted run");
    let (c, _, _) = assisted_hash(8);
    assert_ne!(a, c, "another seed changes sensor and user noise");
}

fn small_campaign() -> Campaign {
    let model = model();
    let scene = Arc::new(Scene::load("scenes/hallway.ron").unwrap());
    Campaign {
        scenes: vec![scene],
        blends: vec![BlendMode::Variance, BlendMode::Distance, BlendMode::User],
        users: ["cooperative", "tremor"]
            .iter()
            .map(|u| UserSpec::parse(u, Some(Some(0.0)), None, None).unwrap())
            .collect(),
        starts: 2,
        main_guard: true,
        main_monitor: false,
        seed: 5,
        model: model.clone(),
        assist: AssistConfig {
            model: Some(model),
            ..AssistConfig::default()
        },
        params: EpisodeParams {
            timeout: 12.0,
            ..EpisodeParams::default()
        },
        c1: None,
        equal_safety: None,
        learning_curve: Vec::new(),
        curve_users: Vec::new(),
        curve_starts: 0,
        config: Default::default(),
        sweep: None,
    }
}

fn metrics_csv(threads: usize) -> String {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let result = pool.install(|| small_campaign().run(&|| {}));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("metrics.csv");
    report::write_metrics(&path, &result.main).unwrap();
    std::fs::read_to_string(path).unwrap()
}

#[test]
fn a_campaign_gives_identical_metrics_on_one_thread_and_two() {
    let one = metrics_csv(1);
    let two = metrics_csv(2);
    assert!(one.lines().count() > 6, "{one}");
    assert_eq!(one, two);
}

/// A plugin of a researcher's own, with two systems that write one resource in one phase
/// and no stated order.
struct Ambiguous;

#[derive(bevy_ecs::prelude::Resource, Default)]
struct Counter(u32);

fn bump(mut c: bevy_ecs::prelude::ResMut<Counter>) {
    c.0 += 1;
}

fn double(mut c: bevy_ecs::prelude::ResMut<Counter>) {
    c.0 *= 2;
}

impl blendchair::sim::SimPlugin for Ambiguous {
    fn build(self, sim: &mut blendchair::sim::SimBuilder) -> Result<(), blendchair::sim::SimError> {
        sim.insert_resource(Counter::default())
            .add_systems(blendchair::sim::SimSystems::Record, (bump, double));
        Ok(())
    }
}

#[test]
fn an_ambiguous_schedule_is_refused_and_the_standard_one_is_not() {
    let scene = Arc::new(Scene::load("scenes/open_doorway.ron").unwrap());
    let user = || {
        UserSpec::parse("idle", None, None, None)
            .unwrap()
            .build()
            .unwrap()
    };
    let mut b = Sim::builder(scene.clone(), SimConfig::default(), user()).unwrap();
    b.add_plugin(Ambiguous).unwrap();
    match b.build() {
        Err(blendchair::sim::SimError::Schedule(e)) => {
            assert!(
                e.contains("bump") || e.contains("double") || e.contains("mbigu"),
                "{e}"
            )
        }
        Err(e) => panic!("wrong error: {e}"),
        Ok(_) => panic!("two systems writing one resource in one phase must be refused"),
    }
    // Every standard configuration builds: assisted with the detector and the ground truth,
    // logging on, perception off.
    let configs = [
        SimConfig {
            log: true,
            assist: AssistConfig {
                mode: BlendMode::Variance,
                model: Some(model()),
                ..AssistConfig::default()
            },
            ..SimConfig::default()
        },
        SimConfig {
            assist: AssistConfig {
                mode: BlendMode::Planner,
                doorway_source: DoorwaySource::GroundTruth,
                ..AssistConfig::default()
            },
            ..SimConfig::default()
        },
        SimConfig {
            perception: blendchair::sim::PerceptionConfig {
                enabled: false,
                ..Default::default()
            },
            ..SimConfig::default()
        },
    ];
    for config in configs {
        Sim::new(scene.clone(), config, user()).unwrap();
    }
}
