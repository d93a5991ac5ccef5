//! The scripted teacher: drives every paper scene to every exit at both speeds without a
//! collision; shows each side's range by that side's clearance and the speed; dwells at the
//! limits.

use std::sync::{Arc, Mutex};

use blendchair::chair::ChairParams;
use blendchair::geom::Pose2;
use blendchair::input::{UserCommand, UserModel, UserObservation};
use blendchair::scene::Scene;
use blendchair::sim::{Sim, SimConfig};
use blendchair::teach::{
    TeachPlan, TeachSpeed, TeachTick, Teacher, TeacherParams, exit_candidates,
};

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

/// A corridor-less room with a doorway 5 m ahead of a chair at the origin facing +y, and a
/// tall box whose right face is `gap` metres left of the chair's left side (none if `None`).
fn side_box_scene(gap: Option<f32>) -> Scene {
    let half_width = ChairParams::default().width * 0.5;
    let obstacle = gap
        .map(|g| {
            let x = -(half_width + g + 0.25);
            format!("Box(center: ({x}, 1.0), size: (0.5, 6.0), height: 2.0)")
        })
        .unwrap_or_default();
    let text = format!(
        "(version: 1, name: \"side_box\",
          walls: [(from: (-4.0, 5.0), to: (4.0, 5.0), doorways: [
              (id: \"door\", offset: 4.0, width: 0.9, lintel: 2.03)])],
          obstacles: [{obstacle}],
          start: (x: 0.0, y: 0.0, theta_deg: 90.0),
          target_doorway: Some(\"door\"))"
    );
    Scene::parse(&text, "side_box.ron").unwrap()
}

/// The teacher's decision at its first tick at the scene's start, at `speed`.
fn first_tick(scene: &Scene, speed: TeachSpeed) -> TeachTick {
    let plan = TeachPlan {
        exit: Pose2::new(0.0, 6.3, std::f32::consts::FRAC_PI_2),
        speed,
        phase: 0.0,
    };
    let mut teacher = Teacher::new(TeacherParams::default(), ChairParams::default(), plan);
    let obs = UserObservation {
        t: 0.0,
        pose: scene.start,
        velocity: (0.0, 0.0),
        scene,
        assisting: false,
        destination: None,
    };
    teacher.command(&obs);
    teacher.last_tick().expect("the teacher is driving")
}

#[test]
fn the_range_narrows_with_that_sides_clearance_only_and_with_speed() {
    let params = TeacherParams::default();
    let open = first_tick(&side_box_scene(None), TeachSpeed::Slow);
    assert!(
        (open.amp_left - params.max_amplitude).abs() < 1e-4
            && (open.amp_right - params.max_amplitude).abs() < 1e-4,
        "open space at the slow speed shows the full range both ways: {open:?}"
    );
    let gaps = [0.06, 0.1, 0.2, 0.3, 0.45, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6];
    for speed in [TeachSpeed::Slow, TeachSpeed::Moderate] {
        let mut previous: Option<TeachTick> = None;
        for gap in gaps {
            let tick = first_tick(&side_box_scene(Some(gap)), speed);
            assert!(
                (tick.clearance_left - gap).abs() < 0.01,
                "{speed:?} gap {gap}: left clearance {}",
                tick.clearance_left
            );
            assert!(tick.clearance_right.is_infinite(), "{tick:?}");
            eprintln!(
                "{speed:?} gap {gap}: left {:.3}, right {:.3}",
                tick.amp_left, tick.amp_right
            );
            // A wall on the left narrows the left range only, once it is far enough that
            // turning away from it does not swing the chair's tail into it.
            let right = first_tick(&side_box_scene(None), speed).amp_right;
            assert!(
                gap < 0.3 || (tick.amp_right - right).abs() < 1e-4,
                "{speed:?} gap {gap}: the right range changed: {} vs {right}",
                tick.amp_right
            );
            if gap < params.full_clearance {
                assert!(
                    tick.amp_left < tick.amp_right || gap < 0.3,
                    "{speed:?} gap {gap}: left {} not narrower than right {}",
                    tick.amp_left,
                    tick.amp_right
                );
            }
            if let Some(p) = previous {
                assert!(
                    tick.amp_left > p.amp_left
                        || (gap >= params.full_clearance && tick.amp_left >= p.amp_left),
                    "{speed:?}: the left range does not widen from {} m ({}) to {gap} m ({})",
                    p.clearance_left,
                    p.amp_left,
                    tick.amp_left
                );
            }
            previous = Some(tick);
        }
    }
    // Narrower at the moderate speed than at the slow one, on the wall's side wherever there
    // is a range to show, and on the open side where the tail swing does not cap it (the
    // cap lets a faster chair turn away from a near wall a little more: it travels farther
    // per radian, so its tail swings less toward the wall).
    for gap in gaps {
        let scene = side_box_scene(Some(gap));
        let (slow, moderate) = (
            first_tick(&scene, TeachSpeed::Slow),
            first_tick(&scene, TeachSpeed::Moderate),
        );
        assert!(
            moderate.amp_left < slow.amp_left && (gap < 0.3 || moderate.amp_right < slow.amp_right),
            "gap {gap}: slow {slow:?}, moderate {moderate:?}"
        );
        assert!(
            moderate.v * moderate.amp_left.max(moderate.amp_right)
                <= params.max_lateral_accel + 1e-4,
            "gap {gap}: {moderate:?}"
        );
    }
}

/// Delegates to a teacher and keeps its decision at every tick, with the chair's executed
/// turn rate at the next tick.
struct Traced {
    teacher: Teacher,
    trace: Arc<Mutex<Vec<(TeachTick, f32)>>>,
}

impl UserModel for Traced {
    fn name(&self) -> &str {
        "traced teacher"
    }

    fn command(&mut self, obs: &UserObservation) -> UserCommand {
        let mut trace = self.trace.lock().unwrap();
        if let Some(last) = trace.last_mut() {
            last.1 = obs.velocity.1;
        }
        let c = self.teacher.command(obs);
        if let Some(tick) = self.teacher.last_tick() {
            trace.push((tick, f32::NAN));
        }
        c
    }
}

/// The teacher's trace through `scene` to its first exit at `speed`.
fn trace(name: &str, speed: TeachSpeed) -> Vec<(TeachTick, f32)> {
    let scene = Arc::new(Scene::load(format!("scenes/{name}.ron")).unwrap());
    let exit = exit_candidates(
        &scene,
        &ChairParams::default(),
        TeacherParams::default().margin,
    )[0];
    let plan = TeachPlan {
        exit,
        speed,
        phase: 0.0,
    };
    let trace = Arc::new(Mutex::new(Vec::new()));
    let user = Traced {
        teacher: Teacher::new(TeacherParams::default(), ChairParams::default(), plan),
        trace: trace.clone(),
    };
    let mut sim = Sim::new(scene, SimConfig::default(), Box::new(user)).unwrap();
    sim.run_for(30.0);
    assert!(
        sim.collisions().is_empty(),
        "{name}: {:?}",
        sim.collisions()
    );
    trace.lock().unwrap().clone()
}

#[test]
fn a_wall_on_one_side_narrows_the_range_on_that_side() {
    for (name, wall_left) in [("wall_left", true), ("wall_right", false)] {
        let t = trace(name, TeachSpeed::Slow);
        // Past the door, beside the scene's wall (near on one side, open on the other).
        let beside: Vec<&TeachTick> = t
            .iter()
            .map(|(tick, _)| tick)
            .filter(|tick| {
                let (near, far) = if wall_left {
                    (tick.clearance_left, tick.clearance_right)
                } else {
                    (tick.clearance_right, tick.clearance_left)
                };
                near < 0.6 && far > TeacherParams::default().full_clearance
            })
            .collect();
        assert!(
            beside.len() > 10,
            "{name}: {} ticks beside the wall",
            beside.len()
        );
        let mean = |f: fn(&TeachTick) -> f32| {
            beside.iter().map(|tick| f(tick)).sum::<f32>() / beside.len() as f32
        };
        let (left, right) = (mean(|k| k.amp_left), mean(|k| k.amp_right));
        eprintln!(
            "{name}: {} ticks beside the wall, mean amplitude left {left:.3}, right {right:.3}",
            beside.len()
        );
        if wall_left {
            assert!(left < 0.5 * right, "{name}: left {left}, right {right}");
        } else {
            assert!(right < 0.5 * left, "{name}: left {left}, right {right}");
        }
    }
}

#[test]
fn the_teacher_dwells_at_the_limits_of_its_range() {
    let t = trace("open_doorway", TeachSpeed::Slow);
    // Ticks with a range worth showing on the side the weave is on.
    let shown: Vec<&(TeachTick, f32)> = t
        .iter()
        .filter(|(k, w)| {
            let amp = if k.wave >= 0.0 {
                k.amp_left
            } else {
                k.amp_right
            };
            amp > 0.3 && w.is_finite()
        })
        .collect();
    assert!(shown.len() > 100, "{} ticks with a range", shown.len());
    let limit = |k: &TeachTick| {
        if k.wave >= 0.0 {
            k.w_track + k.amp_left
        } else {
            k.w_track - k.amp_right
        }
    };
    let near = |w: f32, k: &TeachTick| {
        let amp = if k.wave >= 0.0 {
            k.amp_left
        } else {
            k.amp_right
        };
        (w - limit(k)).abs() <= 0.15 * amp
    };
    let commanded = shown.iter().filter(|(k, _)| near(k.omega, k)).count() as f32;
    let executed = shown.iter().filter(|(k, w)| near(*w, k)).count() as f32;
    let n = shown.len() as f32;
    eprintln!(
        "{} ticks: commanded within 15 % of a limit {:.2}, executed {:.2}",
        shown.len(),
        commanded / n,
        executed / n
    );
    let dwell = TeacherParams::default().dwell_fraction;
    assert!(commanded / n >= dwell, "commanded {}", commanded / n);
    assert!(executed / n >= 0.5 * dwell, "executed {}", executed / n);
}
