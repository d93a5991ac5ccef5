//! The simulated world: kinematics, limits, collisions, IR sensors, determinism.

use std::sync::Arc;

use blendchair::chair::ChairParams;
use blendchair::geom::Pose2;
use blendchair::input::{UserCommand, UserModel, UserObservation, UserSpec};
use blendchair::scene::Scene;
use blendchair::sensors::ir::{IrParams, IrReading, noise_sigma};
use blendchair::sim::{Sim, SimConfig};

/// An input source that holds a fixed command.
struct Hold(UserCommand);
impl UserModel for Hold {
    fn name(&self) -> &str {
        "hold"
    }
    fn command(&mut self, _: &UserObservation) -> UserCommand {
        self.0
    }
}

/// An empty 20 m × 20 m room with one wall segment along x = `wall_x` (if given).
fn room(wall_x: Option<f32>) -> Arc<Scene> {
    let wall = wall_x
        .map(|x| format!("(from: ({x}, -3.0), to: ({x}, 3.0), thickness: 0.1),"))
        .unwrap_or_default();
    let text = format!(
        "(version: 1, name: \"room\", walls: [
            (from: (-10.0, -10.0), to: (10.0, -10.0)), (from: (10.0, -10.0), to: (10.0, 10.0)),
            (from: (10.0, 10.0), to: (-10.0, 10.0)), (from: (-10.0, 10.0), to: (-10.0, -10.0)),
            {wall}
        ], start: (x: 0.0, y: 0.0, theta_deg: 0.0))"
    );
    Arc::new(Scene::parse(&text, "room.ron").unwrap())
}

fn sim_with(scene: Arc<Scene>, cmd: UserCommand, config: SimConfig) -> Sim {
    Sim::new(scene, config, Box::new(Hold(cmd))).unwrap()
}

#[test]
fn two_seconds_at_half_a_metre_per_second_covers_one_metre() {
    let mut sim = sim_with(
        room(None),
        UserCommand::drive(0.5, 0.0),
        SimConfig::default(),
    );
    sim.run_for(1.0); // ramp up to speed under the acceleration limit
    assert!(
        (sim.velocity().v - 0.5).abs() < 1e-3,
        "steady speed {}",
        sim.velocity().v
    );
    let p0 = sim.pose();
    sim.run_for(2.0);
    let d = sim.pose().position().distance(p0.position());
    assert!((d - 1.0).abs() <= 0.02, "covered {d} m");
    assert!(sim.pose().theta.abs() < 1e-3);
}

#[test]
fn turning_in_place_turns_without_moving() {
    let mut sim = sim_with(
        room(None),
        UserCommand::drive(0.0, 0.5),
        SimConfig::default(),
    );
    sim.run_for(1.0);
    let p0 = sim.pose();
    sim.run_for(2.0);
    let turned = blendchair::geom::wrap_angle(sim.pose().theta - p0.theta);
    assert!((turned - 1.0).abs() < 0.02, "turned {turned} rad");
    assert!(sim.pose().position().distance(p0.position()) < 0.01);
}

#[test]
fn speed_and_acceleration_limits_are_honoured() {
    let p = ChairParams::default();
    let mut sim = sim_with(
        room(None),
        UserCommand::drive(5.0, 5.0),
        SimConfig::default(),
    );
    let mut last = sim.velocity();
    let dt = 0.01;
    for _ in 0..300 {
        sim.step();
        let v = sim.velocity();
        assert!(
            v.v <= p.max_forward_speed + 1e-3 && v.omega <= p.max_angular_speed + 1e-3,
            "{v:?}"
        );
        assert!(
            (v.v - last.v).abs() <= p.max_linear_accel * dt + 1e-3,
            "linear jump {} → {}",
            last.v,
            v.v
        );
        assert!((v.omega - last.omega).abs() <= p.max_angular_accel * dt + 1e-3);
        last = v;
    }
    assert!(
        (last.v - p.max_forward_speed).abs() < 0.01
            && (last.omega - p.max_angular_speed).abs() < 0.01
    );
}

#[test]
fn driving_into_a_wall_is_a_collision_and_passing_beside_it_is_not() {
    // Into the wall at x = 2: collision, logged with time and place near the wall.
    let mut sim = sim_with(
        room(Some(2.0)),
        UserCommand::drive(0.6, 0.0),
        SimConfig::default(),
    );
    sim.run_for(6.0);
    let c = sim.collisions();
    assert!(!c.is_empty(), "driving into a wall must collide");
    assert!((c[0].x - 1.95).abs() < 0.05, "contact at x = {}", c[0].x);
    assert!(c[0].t > 2.0 && c[0].t < 4.5);
    assert!(
        sim.pose().x < 1.95 - 0.5 + 0.03,
        "the wall stops the chair, it ended at {}",
        sim.pose().x
    );
    assert!(sim.odometry().min_clearance < 0.005);

    // Along the wall, its face 10 cm from the chair's side: no collision.
    let face = 2.0 - 0.05;
    let y = face - 0.10 - 0.325;
    let config = SimConfig {
        start: Some(Pose2::new(0.0, -4.0 + 0.0, std::f32::consts::FRAC_PI_2)),
        ..SimConfig::default()
    };
    let config = SimConfig {
        start: Some(Pose2::new(y, -5.0, std::f32::consts::FRAC_PI_2)),
        ..config
    };
    let mut sim = sim_with(room(Some(2.0)), UserCommand::drive(0.8, 0.0), config);
    sim.run_for(12.0);
    assert!(sim.pose().y > 4.0, "passed the wall");
    assert!(sim.collisions().is_empty(), "{:?}", sim.collisions());
    let m = sim.odometry().min_clearance;
    assert!((m - 0.10).abs() < 0.005, "min clearance {m}");
}

#[test]
fn ir_readings_match_the_geometry_within_the_noise() {
    // Chair at x = 0 facing +x; the wall at y = 1 (via a rotated room): the left sensors see it.
    let text =
        "(version: 1, name: \"ir\", walls: [(from: (-5.0, 1.0), to: (5.0, 1.0), thickness: 0.1)],
                 start: (x: 0.0, y: 0.0, theta_deg: 0.0))";
    let scene = Arc::new(Scene::parse(text, "ir.ron").unwrap());
    let p = IrParams {
        dropout_probability: 0.0,
        ..IrParams::default()
    };
    let expected = 1.0 - 0.05 - 0.325;
    let mut sums = [0.0f32; 3];
    let n = 40;
    let mut sim = sim_with(
        scene,
        UserCommand::drive(0.0, 0.0),
        SimConfig {
            ir: p.clone(),
            seed: 7,
            ..SimConfig::default()
        },
    );
    for _ in 0..n {
        sim.run_for(0.02);
        let r = sim.ir_readings();
        for i in 0..3 {
            let v = r[i].range().expect("left sensors see the wall");
            assert!(
                (v - expected).abs() < 4.0 * noise_sigma(expected, &p),
                "sensor {i}: {v} vs {expected}"
            );
            sums[i] += v;
        }
        for (i, reading) in r.iter().enumerate().skip(3) {
            assert_eq!(
                *reading,
                IrReading::NoReturn,
                "right sensor {i} sees nothing"
            );
        }
    }
    for s in sums {
        assert!(
            (s / n as f32 - expected).abs() < 0.01,
            "mean {} vs {expected}",
            s / n as f32
        );
    }
}

#[test]
fn ir_dropout_is_reported_not_invented() {
    let mut sim = sim_with(
        room(None),
        UserCommand::drive(0.0, 0.0),
        SimConfig::default(),
    );
    sim.faults_mut().ir_dropout.push((0.0, 1.0));
    sim.run_for(0.5);
    assert!(sim.ir_readings().iter().all(|r| *r == IrReading::Invalid));
    sim.run_for(1.0);
    assert!(
        sim.ir_readings().iter().all(|r| *r == IrReading::NoReturn),
        "nothing within 1.5 m in the big room"
    );
}

#[test]
fn a_disconnected_or_nan_input_stops_the_chair() {
    let cmd = UserCommand {
        v: f32::NAN,
        omega: 0.3,
        assist: false,
        connected: true,
    };
    let config = SimConfig::default();
    let mut sim = sim_with(room(None), cmd, config);
    sim.run_for(1.0);
    assert_eq!(sim.velocity().v, 0.0);
    assert!(sim.pose().position().length() < 1e-4);
    let gone = UserCommand {
        v: 0.5,
        omega: 0.0,
        assist: false,
        connected: false,
    };
    let mut sim = sim_with(room(None), gone, SimConfig::default());
    sim.run_for(1.0);
    assert!(sim.pose().position().length() < 1e-4);
}

fn pose_hash(seed: u64) -> (u64, Vec<(f32, f32, f32)>) {
    use std::hash::{Hash, Hasher};
    let scene = Arc::new(Scene::load("scenes/wall_right.ron").unwrap());
    let user = UserSpec::parse("waypoints", None, None, None)
        .unwrap()
        .build()
        .unwrap();
    let mut sim = Sim::new(
        scene,
        SimConfig {
            seed,
            ..SimConfig::default()
        },
        user,
    )
    .unwrap();
    let mut h = std::collections::hash_map::DefaultHasher::new();
    let mut poses = Vec::new();
    for _ in 0..1000 {
        sim.step();
        let p = sim.pose();
        (p.x.to_bits(), p.y.to_bits(), p.theta.to_bits()).hash(&mut h);
        for r in sim.ir_readings() {
            format!("{r:?}").hash(&mut h);
        }
        poses.push((p.x, p.y, p.theta));
    }
    (h.finish(), poses)
}

#[test]
fn same_seed_same_run() {
    let (a, pa) = pose_hash(3);
    let (b, _) = pose_hash(3);
    assert_eq!(a, b, "same seed must give bit-identical poses and readings");
    let (c, _) = pose_hash(4);
    assert_ne!(a, c, "a different seed changes the sensor noise");
    assert!(
        pa.last().unwrap().1 > 1.0,
        "the waypoint user drove toward the door"
    );
}

#[test]
fn bad_scenes_are_rejected_with_file_place_and_reason() {
    let e = Scene::parse("(version: 1, name: \"x\", walls: [(from: (0.0, 0.0) to: (1.0, 0.0))], start: (x: 0.0, y: 0.0, theta_deg: 0.0))", "bad.ron").unwrap_err();
    assert!(e.to_string().starts_with("bad.ron: line 1, column"), "{e}");
    let cases = [
        (
            "walls: [(from: (0.0, 2.0), to: (4.0, 2.0), thickness: -0.1)]",
            "thickness",
        ),
        (
            "walls: [(from: (0.0, 2.0), to: (1.0, 2.0), doorways: [(id: \"d\", offset: 0.5, width: 2.0)])]",
            "wider than its wall",
        ),
        ("walls: [(from: (-2.0, 0.0), to: (2.0, 0.0))]", "overlaps"),
        ("walls: [(from: (0.0, 2.0), to: (NaN, 2.0))]", "finite"),
        (
            "walls: [], target_doorway: Some(\"nope\")",
            "no doorway has id",
        ),
    ];
    for (walls, want) in cases {
        let text =
            format!("(version: 1, name: \"x\", {walls}, start: (x: 0.0, y: 0.0, theta_deg: 0.0))");
        let e = Scene::parse(&text, "case.ron").unwrap_err();
        assert!(e.to_string().contains(want), "expected `{want}` in `{e}`");
        assert!(e.to_string().starts_with("case.ron: "), "{e}");
    }
    let e = Scene::parse(
        "(version: 9, name: \"x\", start: (x: 0.0, y: 0.0, theta_deg: 0.0))",
        "v.ron",
    )
    .unwrap_err();
    assert!(e.to_string().contains("version"), "{e}");
}

#[test]
fn unknown_user_lists_the_valid_ones() {
    let e = UserSpec::parse("wobbly", None, None, None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("wobbly") && e.contains("hard-left") && e.contains("replay"),
        "{e}"
    );
}

#[test]
fn human_users_take_the_control_period_and_chair_length_from_the_run() {
    use blendchair::input::HumanParams;
    use blendchair::input::scripted::DEFAULT_CONTROL_HZ;
    use blendchair::sim::Rates;
    assert_eq!(DEFAULT_CONTROL_HZ, Rates::default().control_hz);
    let config = SimConfig::default();
    let p = HumanParams::for_run(&config.chair, config.rates.control_hz);
    // The values these parameters had as literals, bit for bit.
    assert_eq!(p.dt.to_bits(), 0.05f32.to_bits());
    assert_eq!(p.chair_length.to_bits(), 1.05f32.to_bits());
    let long = ChairParams {
        length: 1.3,
        ..ChairParams::default()
    };
    let p = HumanParams::for_run(&long, 50.0);
    assert_eq!((p.dt, p.chair_length), (0.02, 1.3));
}

/// A wall 3 cm beside the chair's left side, nearer than the IR sensors' 0.1 m minimum
/// range: its face must not be cleared. A "too near" reading was fused as a hit at the
/// minimum range *and a clearing of the beam before it*, so the cells holding the wall's face
/// read free; the planner and the safety guard then saw 6 cm more room than there was, and
/// in a tight door a blended turn swung the chair's rear into the jamb (issue 13).
#[test]
fn a_wall_nearer_than_the_ir_minimum_range_is_not_cleared() {
    let text = r#"(version: 1, name: "wall_beside",
        walls: [
            (from: (-3.0, 0.405), to: (3.0, 0.405), thickness: 0.1),
            (from: (-3.0, -2.0), to: (3.0, -2.0), thickness: 0.1),
            (from: (-3.0, -2.0), to: (-3.0, 0.405), thickness: 0.1),
            (from: (3.0, -2.0), to: (3.0, 0.405), thickness: 0.1),
        ],
        start: (x: 0.0, y: 0.0, theta_deg: 0.0))"#;
    let scene = Arc::new(Scene::parse(text, "wall_beside.ron").unwrap());
    let user = UserSpec::parse("idle", None, None, None)
        .unwrap()
        .build()
        .unwrap();
    let mut sim = Sim::new(scene, SimConfig::default(), user).unwrap();
    while sim.time() < 2.0 {
        sim.step();
    }
    let too_near = sim
        .ir_readings()
        .iter()
        .filter(|r| matches!(r, IrReading::TooNear))
        .count();
    assert!(too_near >= 3, "the three left IR sensors read too near");
    let grid = &sim.perception().unwrap().grid;
    // The wall's face is at y = 0.355; the chair's side at y = 0.325.
    for x in [-0.4f32, -0.2, 0.0, 0.2, 0.4] {
        for y in [0.365f32, 0.38] {
            assert_ne!(
                grid.state_at(glam::Vec2::new(x, y)),
                Some(blendchair::perception::occupancy::CellState::Free),
                "the wall at ({x}, {y}) reads free"
            );
        }
    }
}
