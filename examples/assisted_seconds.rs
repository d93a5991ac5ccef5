//! Profiling driver for the assisted simulated second (the `tick` bench's
//! "sim_second/assisted" case without criterion): `valgrind --tool=callgrind
//! target/release/examples/assisted_seconds [SECONDS]` gives deterministic instruction counts
//! per phase for SECONDS simulated seconds (default 7) of variance blending on
//! scenes/open_doorway.ron with the cooperative user and the doorway detector.

use std::sync::Arc;

use blendchair::blend::BlendMode;
use blendchair::input::UserSpec;
use blendchair::scene::Scene;
use blendchair::sim::{AssistConfig, Sim, SimConfig};

fn main() {
    let seconds: f32 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("SECONDS"))
        .unwrap_or(7.0);
    let scene = Arc::new(Scene::load("scenes/open_doorway.ron").unwrap());
    let model = Arc::new(blendchair::learning::load_model("assets/model.json", None).unwrap());
    let assist = AssistConfig {
        mode: BlendMode::Variance,
        model: Some(model),
        ..AssistConfig::default()
    };
    let user = UserSpec::parse("cooperative", Some(Some(0.0)), None, None)
        .unwrap()
        .build()
        .unwrap();
    let mut sim = Sim::new(
        scene,
        SimConfig {
            assist,
            ..SimConfig::default()
        },
        user,
    )
    .unwrap();
    let start = std::time::Instant::now();
    sim.run_for(seconds);
    let ms = start.elapsed().as_secs_f64() * 1e3 / seconds as f64;
    let a = sim.assistance();
    println!(
        "{seconds} s simulated: {ms:.2} ms per simulated second; pose {:?}; state {:?}; goal {:?}",
        sim.pose(),
        a.state,
        a.goal
    );
}
