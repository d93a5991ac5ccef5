//! Cost of one simulation tick (physics + IR + input + actuation + logging off), and of a
//! simulated second, on the paper's open-doorway scene.

use std::hint::black_box;
use std::sync::Arc;

use blendchair::input::UserSpec;
use blendchair::scene::Scene;
use blendchair::sim::{Sim, SimConfig};
use criterion::{Criterion, criterion_group, criterion_main};

fn new_sim(user: &str) -> Sim {
    let scene = Arc::new(Scene::load("scenes/open_doorway.ron").unwrap());
    let user = UserSpec::parse(user, None, None, None)
        .unwrap()
        .build()
        .unwrap();
    Sim::new(scene, SimConfig::default(), user).unwrap()
}

fn tick(c: &mut Criterion) {
    let mut sim = new_sim("waypoints");
    c.bench_function("tick/world (physics+IR, open_doorway)", |b| {
        b.iter(|| {
            if sim.time() > 8.0 {
                sim = new_sim("waypoints");
            }
            sim.step();
            black_box(sim.pose())
        })
    });
    c.bench_function("sim_second/world (100 ticks)", |b| {
        b.iter(|| {
            let mut sim = new_sim("straight");
            sim.run_for(1.0);
            black_box(sim.pose())
        })
    });
}

criterion_group!(benches, tick);
criterion_main!(benches);
