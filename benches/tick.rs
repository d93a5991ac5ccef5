//! Cost of simulation: one tick of the world (physics, IR, the depth-fed rolling costmap at
//! 5 Hz, features), a simulated second of it, and a simulated second of full assistance
//! (doorway detector on the full cloud at 2 Hz, planner and variance blending at 20 Hz).

use std::hint::black_box;
use std::sync::Arc;

use blendchair::blend::BlendMode;
use blendchair::input::UserSpec;
use blendchair::scene::Scene;
use blendchair::sim::{AssistConfig, Sim, SimConfig};
use criterion::{Criterion, criterion_group, criterion_main};

fn new_sim(user: &str, assist: AssistConfig) -> Sim {
    let scene = Arc::new(Scene::load("scenes/open_doorway.ron").unwrap());
    // The user presses the assistance button at once (only effective when a blender is set).
    let user = UserSpec::parse(user, Some(Some(0.0)), None, None)
        .unwrap()
        .build()
        .unwrap();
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

fn tick(c: &mut Criterion) {
    // Physics and IR alone (perception off).
    let quiet = || {
        let scene = Arc::new(Scene::load("scenes/open_doorway.ron").unwrap());
        let user = UserSpec::parse("waypoints", None, None, None)
            .unwrap()
            .build()
            .unwrap();
        let mut config = SimConfig::default();
        config.perception.enabled = false;
        Sim::new(scene, config, user).unwrap()
    };
    let mut sim = quiet();
    c.bench_function("tick/physics+IR (open_doorway)", |b| {
        b.iter(|| {
            if sim.time() > 8.0 {
                sim = quiet();
            }
            sim.step();
            black_box(sim.pose())
        })
    });
    let mut sim = new_sim("waypoints", AssistConfig::default());
    c.bench_function(
        "tick/world (physics+IR+costmap+features, open_doorway)",
        |b| {
            b.iter(|| {
                if sim.time() > 8.0 {
                    sim = new_sim("waypoints", AssistConfig::default());
                }
                sim.step();
                black_box(sim.pose())
            })
        },
    );
    c.bench_function("sim_second/world (100 ticks)", |b| {
        b.iter(|| {
            let mut sim = new_sim("straight", AssistConfig::default());
            sim.run_for(1.0);
            black_box(sim.pose())
        })
    });
    let model = Arc::new(blendchair::learning::load_model("assets/model.json", None).unwrap());
    let assist = AssistConfig {
        mode: BlendMode::Variance,
        model: Some(model),
        ..AssistConfig::default()
    };
    let mut sim = new_sim("cooperative", assist.clone());
    c.bench_function(
        "sim_second/assisted (detector 2 Hz + planner + variance blend)",
        |b| {
            b.iter(|| {
                if sim.time() > 7.0 {
                    sim = new_sim("cooperative", assist.clone());
                }
                sim.run_for(1.0);
                black_box(sim.pose())
            })
        },
    );
}

criterion_group!(benches, tick);
criterion_main!(benches);
