//! Gazebo worlds in (`import gazebo`, a `.world` where a scene is expected), the robot
//! presets and the BARN protocol (`blendchair barn`) on small hand-written worlds.

use std::path::Path;
use std::sync::Arc;

use blendchair::chair::ChairParams;
use blendchair::scene::gazebo::{import_world, load_world};
use blendchair::scene::{Footprint, Obstacle, Scene, StartPose};
use blendchair::sim::Sim;
use glam::Vec2;

use crate::cli::blendchair;

const ORIGIN: StartPose = StartPose {
    x: 0.0,
    y: 0.0,
    theta_deg: 0.0,
};

/// A small world: a box in a link in a turned model (nested poses), a nested model with a
/// cylinder, a mesh (skipped), a light and a plugin (skipped), a tilted box (roll ignored),
/// a non-static model (skipped) and the ground plane (the floor).
const WORLD: &str = r#"<?xml version="1.0"?>
<sdf version="1.6">
  <world name="test">
    <light name="sun" type="directional"><pose>0 0 10 0 0 0</pose></light>
    <plugin name="p" filename="libfoo.so"/>
    <model name="ground_plane">
      <static>1</static>
      <link name="link"><collision name="c"><geometry><plane><normal>0 0 1</normal></plane></geometry></collision></link>
    </model>
    <model name="turned">
      <static>true</static>
      <pose>1 2 0 0 0 1.5707963267948966</pose>
      <link name="link">
        <pose>1 0 0 0 0 0</pose>
        <collision name="box">
          <pose>0 0 0.5 0 0 0</pose>
          <geometry><box><size>0.4 0.2 1.0</size></box></geometry>
        </collision>
        <collision name="mesh">
          <geometry><mesh><uri>model://chair/meshes/chair.dae</uri></mesh></geometry>
        </collision>
      </link>
      <model name="inner">
        <pose>0 -3 0 0 0 0</pose>
        <link name="l">
          <collision name="cyl">
            <geometry><cylinder><radius>0.25</radius><length>1.6</length></cylinder></geometry>
          </collision>
        </link>
      </model>
    </model>
    <model name="tilted">
      <static>1</static>
      <pose>-3 0 0.3 0.2 0 0</pose>
      <link name="link"><collision name="c"><geometry><box><size>1 1 0.6</size></box></geometry></collision></link>
    </model>
    <model name="loose">
      <pose>5 5 0 0 0 0</pose>
      <link name="link"><collision name="c"><geometry><box><size>1 1 1</size></box></geometry></collision></link>
    </model>
  </world>
</sdf>
"#;

#[test]
fn a_world_imports_its_static_boxes_and_cylinders_with_poses_composed() {
    let im = import_world(WORLD, Path::new("test.world"), ORIGIN).unwrap();
    assert_eq!(
        (im.report.boxes, im.report.cylinders),
        (2, 1),
        "{:?}",
        im.report
    );
    let skipped = &im.report.skipped;
    assert_eq!(skipped.get("mesh"), Some(&1));
    assert_eq!(skipped.get("light"), Some(&1));
    assert_eq!(skipped.get("plugin"), Some(&1));
    assert_eq!(skipped.get("non-static model"), Some(&1));
    let warnings = im.report.warnings();
    assert!(
        warnings.iter().any(|w| w.contains("skipped 1 × mesh")),
        "{warnings:?}"
    );
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("roll 0.2") && w.contains("line ")),
        "{warnings:?}"
    );
    let obs = &im.file.obstacles;
    // The model turned 90° at (1, 2), its link 1 m along the model's x: the box at (1, 3),
    // turned 90°, its top 1 m up.
    let Obstacle::Box {
        center,
        size,
        yaw_deg,
        height,
    } = obs[0]
    else {
        panic!("{obs:?}")
    };
    assert!(
        (center.0 - 1.0).abs() < 1e-5 && (center.1 - 3.0).abs() < 1e-5,
        "{center:?}"
    );
    assert_eq!(size, (0.4, 0.2));
    assert!((yaw_deg - 90.0).abs() < 1e-4);
    assert!((height - 1.0).abs() < 1e-6);
    // The inner model 3 m along the turned model's −y: (1 + 3, 2) = (4, 2); the cylinder
    // centred at z = 0 with length 1.6 keeps the 0.8 m above the floor.
    let Obstacle::Cylinder {
        center,
        radius,
        height,
    } = obs[1]
    else {
        panic!("{obs:?}")
    };
    assert!(
        (center.0 - 4.0).abs() < 1e-5 && (center.1 - 2.0).abs() < 1e-5,
        "{center:?}"
    );
    assert_eq!(radius, 0.25);
    assert!((height - 0.8).abs() < 1e-6);
    // The tilted box is upright, its top at 0.6 m.
    assert!(matches!(obs[2], Obstacle::Box { height, .. } if (height - 0.6).abs() < 1e-6));
}

#[test]
fn an_imported_world_written_as_ron_reloads_to_the_same_solids() {
    let dir = tempfile::tempdir().unwrap();
    let world = dir.path().join("small.world");
    std::fs::write(&world, WORLD).unwrap();
    let out = dir.path().join("small.ron");
    let (code, stdout, err) = blendchair(&[
        "import",
        "gazebo",
        world.to_str().unwrap(),
        "--start=-1,-1,45",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("2 boxes, 1 cylinders"), "{stdout}");
    assert!(err.contains("warning") && err.contains("mesh"), "{err}");
    let reloaded = Scene::load(&out).unwrap();
    let direct = Scene::from_import(
        load_world(
            &world,
            StartPose {
                x: -1.0,
                y: -1.0,
                theta_deg: 45.0,
            },
        )
        .unwrap(),
        &world,
        &ChairParams::default(),
    )
    .unwrap();
    assert_eq!(reloaded.solids, direct.solids);
    assert_eq!(reloaded.start, direct.start);
    assert_eq!(reloaded.solids.len(), 3);
    assert!(matches!(
        reloaded.solids[1].footprint,
        Footprint::Circle { .. }
    ));
    // A `.world` is a scene wherever one is expected (its start at the origin).
    let loaded = Scene::load(&world).unwrap();
    assert_eq!(loaded.solids, direct.solids);
    assert!(!loaded.import_warnings.is_empty());
    let (code, _, err) = blendchair(&[
        "run",
        "--scene",
        world.to_str().unwrap(),
        "--user",
        "straight",
        "--seconds",
        "0.5",
    ]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn malformed_or_non_sdf_worlds_are_refused_with_the_file_and_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "unclosed.world",
            "<sdf>\n<world>\n<model>\n</world></sdf>",
            "line 4",
        ),
        ("html.world", "<html><body/></html>", "not an SDF world"),
        ("empty.world", "<sdf version='1.6'/>", "no <world>"),
        (
            "badpose.world",
            "<sdf>\n <world>\n  <model><static>1</static>\n   <pose>1 2 x 0 0 0</pose>\n  </model>\n </world>\n</sdf>",
            "line 4",
        ),
        (
            "shortbox.world",
            "<sdf><world><model><static>1</static><link><collision><geometry><box><size>1 1</size></box></geometry></collision></link></model></world></sdf>",
            "expected 3",
        ),
        (
            "nocyl.world",
            "<sdf><world><model><static>1</static><link><collision><geometry><cylinder><radius>1</radius></cylinder></geometry></collision></link></model></world></sdf>",
            "needs a <length>",
        ),
    ];
    for (name, text, expect) in cases {
        let world = dir.path().join(name);
        std::fs::write(&world, text).unwrap();
        let out = dir.path().join("out.ron");
        let (code, _, err) = blendchair(&[
            "import",
            "gazebo",
            world.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(err.contains(name) && err.contains(expect), "{name}: {err}");
        assert!(!out.exists(), "{name}: nothing is written");
        let e = Scene::load(&world).unwrap_err();
        assert!(e.to_string().contains(expect), "{e}");
    }
}

/// Writes a BARN-like world (cylinders of radius 0.075 m, 1 m long, at z = 0): a box of
/// cylinders around the start whose top row, at y = 8, has a gap of `gap` m centred on
/// x = −2, and a straight reference path through it.
fn barn_fixture(dir: &Path, index: u32, gap: f32) {
    let worlds = dir.join("worlds");
    let paths = dir.join("paths");
    std::fs::create_dir_all(&worlds).unwrap();
    std::fs::create_dir_all(&paths).unwrap();
    let mut centres = Vec::new();
    for i in 0..=32 {
        centres.push((-4.4 + i as f32 * 0.15, 0.5));
    }
    // The gap's edges exactly `gap` apart, the row continuing outwards to the sides.
    for i in 0..16 {
        let off = gap * 0.5 + 0.075 + i as f32 * 0.15;
        if off < 2.4 {
            centres.push((-2.0 - off, 8.0));
            centres.push((-2.0 + off, 8.0));
        }
    }
    for i in 1..50 {
        let y = 0.5 + i as f32 * 0.15;
        if y < 8.0 {
            centres.push((-4.4, y));
            centres.push((0.4, y));
        }
    }
    let mut models = String::new();
    for (k, (x, y)) in centres.iter().enumerate() {
        models.push_str(&format!(
            "<model name='unit_cylinder_{k}'><static>1</static><pose frame=''>{x} {y} 0 0 0 0</pose><link name='link'><collision name='collision'><geometry><cylinder><radius>0.075</radius><length>1</length></cylinder></geometry></collision></link></model>\n"
        ));
    }
    std::fs::write(
        worlds.join(format!("world_{index}.world")),
        format!("<sdf version='1.6'><world name='default'>{models}</world></sdf>"),
    )
    .unwrap();
    // Cells (c, r) with x = c·0.15 − 4.575 = −2.025 (c = 17), y = r·0.15 + 5.075.
    let cells: Vec<i64> = (0..30).flat_map(|r| [17, r]).collect();
    let mut header = format!(
        "{{'descr': '<i8', 'fortran_order': False, 'shape': ({}, 2), }}",
        cells.len() / 2
    );
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend((header.len() as u16).to_le_bytes());
    bytes.extend(header.as_bytes());
    bytes.extend(cells.iter().flat_map(|v| v.to_le_bytes()));
    std::fs::write(paths.join(format!("path_{index}.npy")), bytes).unwrap();
}

#[test]
fn barn_runs_the_protocol_and_writes_its_results() {
    let dir = tempfile::tempdir().unwrap();
    // A 1.2 m gap (passable for both robots) and a 0.5 m one (the Jackal only).
    barn_fixture(dir.path(), 3, 1.2);
    barn_fixture(dir.path(), 8, 0.5);
    let out = dir.path().join("out");
    let (code, stdout, err) = blendchair(&[
        "barn",
        "--worlds",
        dir.path().join("worlds").to_str().unwrap(),
        "--paths",
        dir.path().join("paths").to_str().unwrap(),
        "--robot",
        "jackal",
        "--limit",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("metric (2·OT)") && stdout.contains("metric (4·OT)"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 2, "--limit 1 runs world 3 only: {csv}");
    assert!(rows[0].starts_with("world,run,outcome,time_s"));
    let f: Vec<&str> = rows[1].split(',').collect();
    assert_eq!(f[0], "3");
    assert_eq!(f[2], "succeeded", "{csv}");
    let gap: f32 = f[8].parse().unwrap();
    assert!((gap - 1.2).abs() < 0.01, "narrowest gap {gap}");
    assert!(out.join("summary.md").is_file());
    // The chair on both: the 0.5 m gap is not passable for its 0.65 m.
    let out = dir.path().join("chair");
    let (code, _, err) = blendchair(&[
        "barn",
        "--worlds",
        dir.path().join("worlds").to_str().unwrap(),
        "--paths",
        dir.path().join("paths").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let row8: Vec<&str> = csv.lines().nth(2).unwrap().split(',').collect();
    assert_eq!((row8[0], row8[9]), ("8", "false"), "{csv}");
    assert_ne!(row8[2], "succeeded", "{csv}");
    let png = out.join("failures").join("world_8-run_0.png");
    assert!(png.is_file() && png.with_extension("svg").is_file());
}

#[test]
fn a_bad_robot_or_missing_path_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    barn_fixture(dir.path(), 3, 1.2);
    let worlds = dir.path().join("worlds");
    let paths = dir.path().join("paths");
    let out = dir.path().join("out");
    let args = |robot: &'static str| {
        vec![
            "barn".to_string(),
            "--worlds".into(),
            worlds.to_str().unwrap().into(),
            "--paths".into(),
            paths.to_str().unwrap().into(),
            "--robot".into(),
            robot.into(),
            "--out".into(),
            out.to_str().unwrap().into(),
        ]
    };
    let a = args("tank");
    let (code, _, err) = blendchair(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--robot") && err.contains("jackal"), "{err}");
    std::fs::remove_file(paths.join("path_3.npy")).unwrap();
    let a = args("jackal");
    let (code, _, err) = blendchair(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("path_3.npy"), "{err}");
    // `run` takes the preset too.
    let (code, out, err) = blendchair(&[
        "run",
        "--scene",
        "scenes/open_doorway.ron",
        "--robot",
        "jackal",
        "--seconds",
        "1",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("sim_seconds"), "{out}");
}

#[test]
fn shared_control_in_clutter_runs_each_user_with_each_blender_toward_the_goal() {
    let dir = tempfile::tempdir().unwrap();
    // The start-to-goal line runs through the 1.2 m gap: a cooperative user driving
    // straight at the goal passes it alone.
    barn_fixture(dir.path(), 3, 1.2);
    let out = dir.path().join("out");
    let (code, stdout, err) = blendchair(&[
        "barn",
        "--worlds",
        dir.path().join("worlds").to_str().unwrap(),
        "--paths",
        dir.path().join("paths").to_str().unwrap(),
        "--robot",
        "jackal",
        "--no-figures",
        "--shared",
        "--blend",
        "user",
        "variance",
        "--users",
        "cooperative",
        "hard-left@always",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("## Shared control in clutter"), "{stdout}");
    let mut reader = csv::Reader::from_path(out.join("shared.csv")).unwrap();
    let header = reader.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let get = |r: &csv::StringRecord, name: &str| r[col(name)].to_string();
    // Worlds × users × blenders, in (user, blender) order.
    let cells: Vec<(String, String, String)> = rows
        .iter()
        .map(|r| (get(r, "scene"), get(r, "user"), get(r, "blend")))
        .collect();
    let want: Vec<(String, String, String)> = [
        ("cooperative", "user"),
        ("cooperative", "variance"),
        ("hard-left@always", "user"),
        ("hard-left@always", "variance"),
    ]
    .iter()
    .map(|(u, b)| ("world_3".into(), u.to_string(), b.to_string()))
    .collect();
    assert_eq!(cells, want);
    // The cooperative user alone arrives within BARN's 1 m (no planner reports it).
    let alone = &rows[0];
    assert_eq!(get(alone, "success"), "true", "{alone:?}");
    let t: f32 = get(alone, "time_s").parse().unwrap();
    assert!(t > 5.0 && t < 100.0, "{t}");
    assert_eq!(get(alone, "failure"), "");
    // Held hard over, the user alone circles at the start until BARN's 100 s: a timeout,
    // not "no doorway".
    let circling = &rows[2];
    assert_eq!(get(circling, "success"), "false");
    assert_eq!(get(circling, "failure"), "timeout", "{circling:?}");
    // Blended runs measure authority while the hard-over user disagrees with the planner.
    let blended = &rows[3];
    let a: f32 = get(blended, "authority").parse().unwrap();
    assert!((0.0..=1.0).contains(&a), "{blended:?}");
    assert!(get(blended, "doorway_found") == "true", "{blended:?}");
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    for row in [
        "| user | cooperative | 1 |",
        "| variance | hard-left@always | 1 |",
    ] {
        assert!(md.contains(row), "{row} in {md}");
    }
    // A stress timing of a doorway phase would never hold the stick over in BARN.
    let (code, _, err) = blendchair(&[
        "barn",
        "--worlds",
        dir.path().join("worlds").to_str().unwrap(),
        "--paths",
        dir.path().join("paths").to_str().unwrap(),
        "--shared",
        "--users",
        "hard-left@exit",
        "--out",
        dir.path().join("refused").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--users") && err.contains("@always"), "{err}");
    assert!(!dir.path().join("refused").exists());
}

/// A post just ahead of the Jackal's front-right corner (BARN world 270's collision): neither
/// the depth camera (0.8 m minimum range, 57°) nor the side IR beams (straight out from the
/// sides) see it; the planar laser scanner, when fitted to the grid, marks it there.
#[test]
fn only_the_laser_scanner_sees_a_post_just_ahead_of_a_front_corner() {
    let scene = Arc::new(Scene::parse(POST, "post.ron").unwrap());
    let post = Vec2::new(0.36, -0.25);
    let marked = |lidar: bool| {
        let mut config = blendchair::config::robot::Robot::Jackal.config();
        config.perception.lidar.enabled = lidar;
        config.perception.lidar.grid = true;
        config.validate().unwrap();
        let mut s = config.sim_config();
        s.assist.mode = blendchair::blend::BlendMode::User;
        s.start = Some(blendchair::geom::Pose2::new(0.0, 0.0, 0.0));
        let user = blendchair::input::UserSpec::parse("idle", None, None, None)
            .unwrap()
            .build()
            .unwrap();
        let mut sim = Sim::new(scene.clone(), s, user).unwrap();
        sim.run_for(0.5);
        assert!(sim.collisions().is_empty());
        let grid = &sim.perception().unwrap().grid;
        grid.occupied_points()
            .filter(|p| p.distance(post) < 0.075 + 0.05)
            .count()
    };
    assert_eq!(marked(false), 0, "the chair's sensor suite does not see it");
    assert!(marked(true) >= 2, "the scan marks the post's face");
}

/// The post of [`only_the_laser_scanner_sees_a_post_just_ahead_of_a_front_corner`], just
/// inside the Jackal's side line on its way to a goal straight ahead (BARN world 270's
/// collision, end to end): without the scanner the planner creeps into it; with the preset's
/// scanner (its hits checked as points by the planner and the collision monitor, not fused
/// into the grid) no command that reaches it is executed. (Here, with nothing around ever
/// seen, the way round is unknown space the planner only creeps into while the side IR
/// confirm it, and the monitor stops the creep round the post: the robot waits, stuck, short
/// of it. In BARN world 270 it goes on to the goal.)
#[test]
fn the_jackal_s_scan_points_keep_it_off_a_post_no_other_sensor_sees() {
    use blendchair::geom::Pose2;
    let scene = Arc::new(Scene::parse(POST, "post.ron").unwrap());
    let goal = Pose2::new(2.5, 0.0, 0.0);
    let drive = |lidar: bool| {
        let mut config = blendchair::config::robot::Robot::Jackal.config();
        assert!(
            config.perception.lidar.enabled
                && config.perception.lidar.points
                && !config.perception.lidar.grid,
            "the preset fits the scanner for its points alone"
        );
        config.perception.lidar.enabled = lidar;
        config.validate().unwrap();
        let mut s = config.sim_config();
        s.assist.mode = blendchair::blend::BlendMode::Planner;
        s.assist.model = None;
        s.assist.doorway_source = blendchair::sim::DoorwaySource::Goal(goal);
        s.start = Some(Pose2::new(0.0, 0.0, 0.0));
        let user = blendchair::input::UserSpec::parse("idle", None, None, None)
            .unwrap()
            .build()
            .unwrap();
        let mut sim = Sim::new(scene.clone(), s, user).unwrap();
        let mut commanded = false;
        while sim.time() < 10.0 {
            sim.step();
            let plan = sim.assistance().plan;
            commanded |= plan.is_some_and(|p| p.v > 0.0);
            if !sim.collisions().is_empty() {
                return (Some(sim.time()), commanded);
            }
        }
        (None, commanded)
    };
    let (hit, _) = drive(false);
    assert!(
        hit.is_some(),
        "without the scanner the Jackal creeps into the post"
    );
    let (hit, commanded) = drive(true);
    assert_eq!(hit, None, "with it, the post is never touched");
    assert!(commanded, "the planner did try to move");
}

/// One post, 0.075 m in radius, 0.36 m ahead and 0.25 m right of the origin (where the
/// Jackal starts: the scene's own start is checked against the chair's larger footprint).
const POST: &str = "(version: 1, name: \"post\", obstacles: [Cylinder(center: (0.36, -0.25), radius: 0.075, height: 0.5)], start: (x: -1.0, y: 0.0, theta_deg: 0.0))";
