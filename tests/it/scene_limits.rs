//! Issue 17: scene geometry that would collapse in f32, and scene size caps, are refused
//! with an `InputError` naming the file, the place and the bound — never a panic.

use std::time::{Duration, Instant};

use blendchair::chair::ChairParams;
use blendchair::scene::{
    Doorway, MAX_DOORWAYS, MAX_EXTENT_M, MAX_OBSTACLES, MAX_SOLIDS, MAX_WALLS, MIN_FEATURE_M,
    Obstacle, SCENE_FORMAT_VERSION, Scene, SceneFile, StartPose, Wall,
};

/// A scene file with these walls and obstacles (RON fragments), starting at `start`.
fn scene(walls: &[String], obstacles: &[String], start: (f64, f64)) -> String {
    format!(
        "(version: 1, name: \"limits\", walls: [{}], obstacles: [{}], start: (x: {:?}, y: {:?}, theta_deg: 90.0))",
        walls.join(", "),
        obstacles.join(", "),
        start.0,
        start.1
    )
}

/// Parses `text` as `bad.ron` and returns the error's text; panics if it loads.
fn refused(text: &str) -> String {
    let err = Scene::parse(text, "bad.ron").expect_err("the scene must be refused");
    let msg = err.to_string();
    assert!(msg.starts_with("bad.ron: "), "names the file: {msg}");
    msg
}

#[test]
fn a_wall_thinner_than_the_smallest_feature_is_refused() {
    let msg = refused(&scene(
        &["(from: (-2.0, 3.0), to: (2.0, 3.0), thickness: 1e-8)".into()],
        &[],
        (0.0, 0.0),
    ));
    assert!(msg.contains("walls[0]"), "{msg}");
    assert!(msg.contains("thickness"), "{msg}");
    assert!(msg.contains("MIN_FEATURE_M"), "{msg}");
    assert!(msg.contains(&MIN_FEATURE_M.to_string()), "{msg}");
}

#[test]
fn thin_boxes_cylinders_and_doorways_are_refused() {
    let thin_box = refused(&scene(
        &[],
        &["Box(center: (2.0, 2.0), size: (1.0, 1e-8), height: 1.0)".into()],
        (0.0, 0.0),
    ));
    assert!(thin_box.contains("obstacles[0]") && thin_box.contains("size.1"));
    assert!(thin_box.contains("MIN_FEATURE_M"), "{thin_box}");
    let thin_cylinder = refused(&scene(
        &[],
        &["Cylinder(center: (2.0, 2.0), radius: 1e-9, height: 1.0)".into()],
        (0.0, 0.0),
    ));
    assert!(thin_cylinder.contains("radius") && thin_cylinder.contains("MIN_FEATURE_M"));
    let thin_door = refused(&scene(
        &["(from: (-2.0, 3.0), to: (2.0, 3.0), doorways: [(id: \"d\", offset: 2.0, width: 1e-7)])"
            .into()],
        &[],
        (0.0, 0.0),
    ));
    assert!(thin_door.contains("doorways[0]") && thin_door.contains("width"));
    assert!(thin_door.contains("MIN_FEATURE_M"), "{thin_door}");
}

fn names_the_extent(msg: &str) {
    assert!(msg.contains("MAX_EXTENT_M"), "{msg}");
    assert!(msg.contains(&MAX_EXTENT_M.to_string()), "{msg}");
}

#[test]
fn a_box_far_from_the_origin_is_refused() {
    let msg = refused(&scene(
        &[],
        &["Box(center: (1e7, 1e7), size: (1.0, 1.0), height: 1.0)".into()],
        (0.0, 0.0),
    ));
    assert!(
        msg.contains("obstacles[0]") && msg.contains("center"),
        "{msg}"
    );
    names_the_extent(&msg);
}

#[test]
fn a_wall_spanning_1e19_is_refused() {
    let msg = refused(&scene(
        &["(from: (-1e19, 3.0), to: (1e19, 3.0))".into()],
        &[],
        (0.0, 0.0),
    ));
    assert!(msg.contains("walls[0]") && msg.contains("from"), "{msg}");
    names_the_extent(&msg);
}

#[test]
fn a_wall_at_utm_coordinates_is_refused() {
    let msg = refused(&scene(
        &["(from: (500000.0, 4649776.0), to: (500005.0, 4649776.0))".into()],
        &[],
        (500002.5, 4649774.0),
    ));
    // The start is checked first; either way the reason is the extent.
    names_the_extent(&msg);
    let msg = refused(&scene(
        &["(from: (500000.0, 4649776.0), to: (500005.0, 4649776.0))".into()],
        &[],
        (0.0, 0.0),
    ));
    assert!(msg.contains("walls[0]"), "{msg}");
    names_the_extent(&msg);
}

#[test]
fn a_start_at_1e30_gets_the_extent_reason() {
    let msg = refused(&scene(
        &["(from: (-2.0, 3.0), to: (2.0, 3.0))".into()],
        &[],
        (1e30, 1e30),
    ));
    assert!(msg.contains("start"), "{msg}");
    assert!(!msg.contains("overlaps"), "a false reason: {msg}");
    names_the_extent(&msg);
}

fn wall(from: (f32, f32), to: (f32, f32), doorways: Vec<Doorway>) -> Wall {
    Wall {
        from,
        to,
        thickness: 0.12,
        height: 2.4,
        doorways,
    }
}

fn file(walls: Vec<Wall>, obstacles: Vec<Obstacle>) -> SceneFile {
    SceneFile {
        version: SCENE_FORMAT_VERSION,
        name: "limits".into(),
        description: String::new(),
        walls,
        obstacles,
        start: StartPose {
            x: 0.0,
            y: 0.0,
            theta_deg: 90.0,
        },
        target_doorway: None,
    }
}

/// Validates `file` as `bad.ron`, in under 10 s, and returns the error's text.
fn refused_quickly(file: SceneFile) -> String {
    let t = Instant::now();
    let (place, msg) =
        Scene::from_file(file, &ChairParams::default()).expect_err("the scene must be refused");
    assert!(t.elapsed() < Duration::from_secs(10), "{:?}", t.elapsed());
    blendchair::InputError::at("bad.ron", place, msg).to_string()
}

#[test]
fn a_scene_with_too_many_walls_is_refused_quickly() {
    let walls = vec![wall((-2.0, 3.0), (2.0, 3.0), vec![]); MAX_WALLS + 1];
    let msg = refused_quickly(file(walls, vec![]));
    assert!(msg.contains("walls") && msg.contains("MAX_WALLS"), "{msg}");
    assert!(msg.contains(&MAX_WALLS.to_string()), "{msg}");
}

#[test]
fn a_scene_with_too_many_obstacles_or_solids_is_refused_quickly() {
    let cylinder = Obstacle::Cylinder {
        center: (3.0, 3.0),
        radius: 0.2,
        height: 1.0,
    };
    let msg = refused_quickly(file(vec![], vec![cylinder.clone(); MAX_OBSTACLES + 1]));
    assert!(msg.contains("MAX_OBSTACLES"), "{msg}");
    // Each within its own cap, together more than MAX_SOLIDS.
    let msg = refused_quickly(file(
        vec![wall((-2.0, 3.0), (2.0, 3.0), vec![]); MAX_WALLS],
        vec![cylinder; MAX_OBSTACLES],
    ));
    assert!(msg.contains("MAX_SOLIDS"), "{msg}");
    assert!(msg.contains(&MAX_SOLIDS.to_string()), "{msg}");
}

#[test]
fn a_wall_with_100_000_doorways_is_refused_quickly() {
    let doors: Vec<Doorway> = (0..100_000)
        .map(|i| Doorway {
            id: format!("d{i}"),
            offset: i as f32 + 0.5,
            width: 0.9,
            lintel: 2.03,
            closed: false,
        })
        .collect();
    let msg = refused_quickly(file(
        vec![wall((-50.0, 3.0), (99950.0, 3.0), doors)],
        vec![],
    ));
    assert!(msg.contains("MAX_DOORWAYS"), "{msg}");
    assert!(msg.contains(&MAX_DOORWAYS.to_string()), "{msg}");
}

#[test]
fn doorways_up_to_the_cap_load_fast_and_overlaps_are_still_found() {
    // MAX_DOORWAYS doorways in one wall, in reverse order: sorted, not compared pairwise.
    let n = MAX_DOORWAYS;
    let doors: Vec<String> = (0..n)
        .rev()
        .map(|i| format!("(id: \"d{i}\", offset: {}.5, width: 0.5)", i))
        .collect();
    let wall = format!(
        "(from: (-1.0, 3.0), to: ({}.0, 3.0), doorways: [{}])",
        n - 1,
        doors.join(", ")
    );
    let t = Instant::now();
    let s = Scene::parse(
        &scene(std::slice::from_ref(&wall), &[], (-500.0, 0.0)),
        "ok.ron",
    )
    .unwrap();
    assert!(t.elapsed() < Duration::from_secs(10), "{:?}", t.elapsed());
    assert_eq!(s.doorways.len(), n);
    // Two overlapping openings far apart in the list are still found.
    let overlapping = wall.replacen("offset: 0.5,", "offset: 500.6,", 1);
    let msg = refused(&scene(&[overlapping], &[], (-500.0, 0.0)));
    assert!(msg.contains("overlaps another doorway"), "{msg}");
}

#[test]
fn shipped_scenes_load_within_the_limits() {
    for name in crate::SHIPPED_SCENES {
        let s = Scene::load(format!("scenes/{name}.ron")).unwrap();
        for solid in &s.solids {
            solid.check_footprint().unwrap();
            solid.shape().unwrap();
        }
    }
}
