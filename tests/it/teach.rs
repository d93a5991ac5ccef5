//! The scripted teacher: drives every paper scene to every exit at both speeds without a collision.

use std::sync::Arc;

use blendchair::chair::ChairParams;
use blendchair::scene::Scene;
use blendchair::sim::{Sim, SimConfig};
use blendchair::teach::{TeachPlan, TeachSpeed, Teacher, TeacherParams, exit_candidates};

#[test]
fn the_teacher_never_collides_and_reaches_its_exits() {
    for name in ["open_doorway", "wall_left", "wall_right", "hallway"] {
        let scene = Arc::new(Scene::load(format!("scenes/{name}.ron")).unwrap());
        let exits = exit_candidates(
            &scene,
            &ChairParams::default(),
            TeacherParams::default().margin,
        );
        assert!(!exits.is_empty(), "{name}: no exit");
        for (i, exit) in exits.iter().enumerate() {
            for speed in [TeachSpeed::Slow, TeachSpeed::Moderate] {
                let plan = TeachPlan {
                    exit: *exit,
                    speed,
                    phase: i as f32,
                };
                let teacher = Teacher::new(TeacherParams::default(), ChairParams::default(), plan);
                let mut sim =
                    Sim::new(scene.clone(), SimConfig::default(), Box::new(teacher)).unwrap();
                sim.run_for(35.0);
                let odo = sim.odometry();
                assert!(
                    sim.collisions().is_empty(),
                    "{name} exit {i} {speed:?}: collided {:?}",
                    sim.collisions()
                );
                let d = sim.pose().position().distance(exit.position());
                assert!(
                    d < 0.4,
                    "{name} exit {i} {speed:?}: ended {d:.2} m from the exit at {:?}",
                    sim.pose()
                );
                eprintln!(
                    "{name} exit {i} {speed:?}: min clearance {:.3} m, {:.1} s",
                    odo.min_clearance,
                    sim.time()
                );
                assert!(
                    odo.min_clearance > 0.03,
                    "{name} exit {i} {speed:?}: clearance {}",
                    odo.min_clearance
                );
            }
        }
    }
}
