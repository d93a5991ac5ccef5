//! Cost of one offscreen 1280×720 frame of a running simulation (grid, costmap, depth
//! points, IR rays, chair, arrows, HUD) on the adapter wgpu picks (the software adapter,
//! llvmpipe/lavapipe, on a machine without a GPU), including the read-back; and of the
//! CPU part alone (building the triangles).

use std::hint::black_box;
use std::sync::Arc;

use blendchair::input::UserSpec;
use blendchair::render::{Camera, FrameInput, OffscreenRenderer, Style, draw};
use blendchair::scene::Scene;
use blendchair::sim::{Sim, SimConfig};
use criterion::{Criterion, criterion_group, criterion_main};

fn frame() -> (Arc<Scene>, FrameInput) {
    let scene = Arc::new(Scene::load("scenes/wall_right.ron").unwrap());
    let user = UserSpec::parse("straight", None, None, None)
        .unwrap()
        .build()
        .unwrap();
    let mut sim = Sim::new(scene.clone(), SimConfig::default(), user).unwrap();
    sim.run_for(2.0);
    (scene, FrameInput::from_sim(&sim))
}

fn render(c: &mut Criterion) {
    let (scene, frame) = frame();
    let mut r = match OffscreenRenderer::new(1280, 720) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("render bench skipped: {e}");
            return;
        }
    };
    eprintln!("adapter: {}", r.gpu.describe());
    let cam = Camera::fit_scene(&scene, r.size());
    let name = format!(
        "render/offscreen 1280x720 + readback ({})",
        r.gpu.describe()
    );
    c.bench_function(&name, |b| {
        b.iter(|| black_box(r.render(&cam, &frame).unwrap()))
    });
    let style = Style::default();
    c.bench_function("render/build_vertices 1280x720", |b| {
        b.iter(|| black_box(draw::build_vertices(&frame, &cam, r.size(), &style).len()))
    });
}

criterion_group!(benches, render);
criterion_main!(benches);
