//! Generated scenes (`scene::generate`, `blendchair scenes generate`): valid, deterministic,
//! within their documented ranges, starts clear, targets open and passable, negatives without
//! a target; `evaluate --scenes DIR` expands directories.

use blendchair::chair::ChairParams;
use blendchair::geom::wrap_angle;
use blendchair::scene::generate::*;
use blendchair::scene::{Obstacle, Scene, expand_paths};

/// Scenes checked per family (fast: generation takes milliseconds).
const PER_FAMILY: usize = 12;

/// Tolerance for numbers written rounded to millimetres and placed by a rotation, m.
const TOL_M: f32 = 0.003;

/// Tolerance for angles written rounded to hundredths of a degree, degrees.
const TOL_DEG: f32 = 0.05;

fn within(v: f32, (lo, hi): (f32, f32), tol: f32) -> bool {
    v >= lo - tol && v <= hi + tol
}

fn all_scenes(seed: u64) -> Vec<(Family, Generated, Scene)> {
    let mut out = Vec::new();
    for family in Family::ALL {
        for i in 0..PER_FAMILY {
            let g = generate(family, seed, i).unwrap_or_else(|e| panic!("{e}"));
            let scene = Scene::parse(&g.text, &g.info.file)
                .unwrap_or_else(|e| panic!("{family} {i} does not load: {e}"));
            out.push((family, g, scene));
        }
    }
    out
}

#[test]
fn every_family_generates_scenes_that_load_and_validate() {
    let dir = tempfile::tempdir().unwrap();
    for (family, g, scene) in all_scenes(3) {
        let path = dir.path().join(&g.info.file);
        std::fs::write(&path, &g.text).unwrap();
        let loaded = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(loaded.file, scene.file);
        assert_eq!(scene.file, g.file, "{family}: the text is the file");
        assert_eq!(scene.name(), g.info.name);
        assert_eq!(g.info.family, family.name());
        assert_eq!(g.info.obstacles, scene.file.obstacles.len());
    }
}

#[test]
fn generation_is_deterministic_by_family_seed_and_index() {
    for family in Family::ALL {
        let a = generate(family, 11, 5).unwrap();
        let b = generate(family, 11, 5).unwrap();
        assert_eq!(a.text, b.text, "{family}: same seed, same bytes");
        assert_eq!(a.info, b.info);
        assert_ne!(
            a.text,
            generate(family, 12, 5).unwrap().text,
            "{family}: seed"
        );
        assert_ne!(
            a.text,
            generate(family, 11, 6).unwrap().text,
            "{family}: index"
        );
    }
    // A set's scene i does not depend on how many the set has, and `all` cycles families.
    let set = generate_set(FamilyChoice::All, 10, 4).unwrap();
    for (i, g) in set.iter().enumerate() {
        let family = Family::ALL[i % Family::ALL.len()];
        assert_eq!(g.text, generate(family, 4, i).unwrap().text);
    }
    let short = generate_set(FamilyChoice::All, 3, 4).unwrap();
    assert_eq!(short[2].text, set[2].text);
}

#[test]
fn parameters_stay_within_their_documented_ranges() {
    for (family, g, scene) in all_scenes(5) {
        let info = &g.info;
        let what = format!("{family} {}", info.name);
        assert!(
            within(info.wall_thickness_m, WALL_THICKNESS_M, 0.0),
            "{what}: wall {}",
            info.wall_thickness_m
        );
        let door_wall = scene.file.walls.iter().find(|w| !w.doorways.is_empty());
        if let Some(w) = door_wall {
            assert_eq!(w.thickness, info.wall_thickness_m, "{what}");
            assert_eq!(w.doorways.len(), info.doors, "{what}");
        }
        if let Some(t) = scene.truth {
            assert_eq!(t.wall_thickness, info.wall_thickness_m, "{what}");
        }
        if let Some(w) = info.door_width_m {
            let range = if family == Family::NarrowGap {
                NARROW_GAP_M
            } else {
                DOOR_WIDTH_M
            };
            assert!(within(w, range, 0.0), "{what}: door width {w}");
            assert!(
                scene.doorways.iter().any(|d| (d.width - w).abs() < 1e-6),
                "{what}"
            );
        } else {
            assert_eq!(family, Family::NoOpening);
            assert!(scene.doorways.is_empty(), "{what}");
        }
        // Depth, lateral offset and heading as measured in the loaded scene where there is a
        // target; from the index where there is none.
        let (depth, lateral, yaw, turn) = match scene.truth {
            Some(t) => {
                let p = scene.start.position();
                let rel = p - t.center;
                let th = scene.start.theta;
                (
                    -rel.dot(t.normal),
                    rel.dot(t.normal.perp()),
                    wrap_angle(th - (t.center - p).to_angle()).to_degrees(),
                    wrap_angle(th - t.normal.to_angle()).to_degrees(),
                )
            }
            None => (
                info.start_depth_m,
                info.start_lateral_m,
                info.start_yaw_deg,
                info.start_turn_deg,
            ),
        };
        assert!(
            (depth - info.start_depth_m).abs() < TOL_M,
            "{what}: index depth"
        );
        assert!(
            (lateral - info.start_lateral_m).abs() < TOL_M,
            "{what}: index lateral"
        );
        assert!(
            (yaw - info.start_yaw_deg).abs() < TOL_DEG,
            "{what}: index yaw"
        );
        match family {
            Family::Corridor => {
                let wc = info.passage_width_m.expect("corridor width");
                assert!(within(wc, CORRIDOR_WIDTH_M, 0.0), "{what}: corridor {wc}");
                // Along the corridor, heading along it: a quarter turn into the door.
                assert!(
                    within(lateral.abs(), CORRIDOR_START_M, TOL_M),
                    "{what}: {lateral}"
                );
                assert!(
                    (turn.abs() - 90.0).abs() <= CORRIDOR_YAW_DEG + TOL_DEG,
                    "{what}: turn {turn}"
                );
                assert!(depth > 0.0 && depth < wc + info.wall_thickness_m, "{what}");
            }
            _ => {
                assert!(within(depth, START_DEPTH_M, TOL_M), "{what}: depth {depth}");
                assert!(
                    lateral.abs() <= START_LATERAL_M + TOL_M,
                    "{what}: lateral {lateral}"
                );
                assert!(yaw.abs() <= START_YAW_DEG + TOL_DEG, "{what}: yaw {yaw}");
            }
        }
        match family {
            Family::Hallway => {
                let wh = info.passage_width_m.expect("hallway width");
                assert!(within(wh, HALLWAY_WIDTH_M, 0.0), "{what}: hallway {wh}");
            }
            Family::MultiDoor => {
                assert!(
                    (MULTI_DOORS.0..=MULTI_DOORS.1).contains(&info.doors),
                    "{what}"
                );
                // The chair faces the target: its heading ray crosses the target's opening.
                let t = scene.truth.unwrap();
                let f = scene.start.forward();
                let along = f.dot(t.normal);
                assert!(along > 0.0, "{what}");
                let hit = scene.start.position()
                    + f * ((t.center - scene.start.position()).dot(t.normal) / along);
                assert!(
                    (hit - t.center).length() < t.width * 0.5,
                    "{what}: faces {hit}"
                );
            }
            Family::Room | Family::Clutter | Family::ClosedDoor | Family::NarrowGap => {
                // The door is off the centre of its wall.
                let door_wall = door_wall.expect("the door wall");
                let d = &door_wall.doorways[0];
                let len = glam::Vec2::from(door_wall.from).distance(door_wall.to.into());
                assert!(
                    (d.offset - len * 0.5).abs() >= 0.1 - TOL_M,
                    "{what}: offset {} of {len}",
                    d.offset
                );
            }
            _ => {}
        }
        if family == Family::Clutter {
            let t = scene.truth.unwrap();
            let side = |o: &Obstacle| {
                let c = match o {
                    Obstacle::Box { center, .. } | Obstacle::Cylinder { center, .. } => *center,
                };
                t.signed_distance(c.into()) > 0.0
            };
            let obstacles = &scene.file.obstacles;
            assert!(obstacles.iter().any(side), "{what}: clutter after the door");
            assert!(
                obstacles.iter().any(|o| !side(o)),
                "{what}: clutter before the door"
            );
            assert!(
                obstacles
                    .iter()
                    .any(|o| matches!(o, Obstacle::Box { size, height, .. }
                    if within(*height, TABLE_HEIGHT_M, 0.0) && size.1 == TABLE_DEPTH_M)),
                "{what}: a table"
            );
            assert!(obstacles.iter().all(|o| match o {
                Obstacle::Box { height, .. } => *height <= BOX_HEIGHT_M.1,
                Obstacle::Cylinder { radius, height, .. } =>
                    within(*radius, CYLINDER_RADIUS_M, 0.0)
                        && within(*height, CYLINDER_HEIGHT_M, 0.0),
            }));
        } else {
            assert!(scene.file.obstacles.is_empty(), "{what}");
        }
    }
}

#[test]
fn starts_are_clear_of_every_solid() {
    let chair = ChairParams::default();
    for (family, g, scene) in all_scenes(6) {
        let c = start_clearance(&scene, &chair);
        assert!(
            c >= START_CLEARANCE_M,
            "{family} {}: start clearance {c}",
            g.info.name
        );
        // And the start is inside the scene, not outside its walls.
        let (lo, hi) = scene.bounds();
        let p = scene.start.position();
        assert!(p.cmpgt(lo).all() && p.cmplt(hi).all(), "{family}");
    }
}

#[test]
fn targets_are_open_and_passable_and_negatives_have_none() {
    let chair = ChairParams::default();
    for (family, g, scene) in all_scenes(7) {
        let what = format!("{family} {}", g.info.name);
        match scene.truth {
            Some(t) => {
                assert!(family.has_target(), "{what}");
                assert!(!t.closed, "{what}");
                assert_eq!(g.info.target, scene.file.target_doorway.clone().unwrap());
                let p = doorway_probe_clearance(&scene, &t, &chair);
                assert!(p >= PROBE_MARGIN_M, "{what}: probe keeps {p}");
                // The normal points from the start side through the door.
                assert!(t.signed_distance(scene.start.position()) < 0.0, "{what}");
            }
            None => {
                assert!(!family.has_target(), "{what}: positive without a target");
                assert!(g.info.target.is_empty());
                match family {
                    Family::ClosedDoor => {
                        for d in &scene.doorways {
                            assert!(d.closed, "{what}");
                            assert_eq!(doorway_probe_clearance(&scene, d, &chair), 0.0);
                        }
                    }
                    // Narrower than any doorway (the detector's minimum is the ADA 0.81 m);
                    // below the chair's width the probe cannot pass at all.
                    Family::NarrowGap => {
                        for d in &scene.doorways {
                            assert!(!d.closed && d.width < DOOR_WIDTH_M.0, "{what}");
                            if d.width < chair.width {
                                assert_eq!(doorway_probe_clearance(&scene, d, &chair), 0.0);
                            }
                        }
                    }
                    _ => assert!(scene.doorways.is_empty(), "{what}"),
                }
            }
        }
    }
}

#[test]
fn the_probe_sees_what_blocks_a_shipped_doorway() {
    let chair = ChairParams::default();
    let open = Scene::load("scenes/open_doorway.ron").unwrap();
    let t = open.truth.unwrap();
    assert!(doorway_probe_clearance(&open, &t, &chair) >= PROBE_MARGIN_M);
    let closed = Scene::load("scenes/closed_door.ron").unwrap();
    assert_eq!(
        doorway_probe_clearance(&closed, &closed.truth.unwrap(), &chair),
        0.0
    );
    let narrow = Scene::load("scenes/narrow_gap.ron").unwrap();
    assert_eq!(
        doorway_probe_clearance(&narrow, &narrow.truth.unwrap(), &chair),
        0.0
    );
    // A small box in the middle of the opening, between the chair's sides.
    let mut file = open.file.clone();
    file.obstacles.push(Obstacle::Box {
        center: (t.center.x, t.center.y + 0.4),
        size: (0.1, 0.1),
        yaw_deg: 0.0,
        height: 0.5,
    });
    let blocked = Scene::from_file(file, &chair).unwrap();
    assert_eq!(doorway_probe_clearance(&blocked, &t, &chair), 0.0);
}

#[test]
fn families_parse_by_name_and_bad_names_are_input_errors() {
    for f in Family::ALL {
        assert_eq!(FamilyChoice::parse(f.name()).unwrap(), FamilyChoice::One(f));
    }
    assert_eq!(FamilyChoice::parse("all").unwrap(), FamilyChoice::All);
    let e = FamilyChoice::parse("attic").unwrap_err();
    assert!(e.to_string().contains("multi-door"), "{e}");
}

#[test]
fn directories_expand_to_their_sorted_scene_files() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["b.ron", "a.ron", "notes.txt", "c.ron"] {
        std::fs::write(dir.path().join(name), "").unwrap();
    }
    std::fs::create_dir(dir.path().join("sub.ron")).unwrap();
    let file = std::path::PathBuf::from("scenes/hallway.ron");
    let got = expand_paths(&[file.clone(), dir.path().to_path_buf()]).unwrap();
    let names: Vec<String> = got
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["hallway.ron", "a.ron", "b.ron", "c.ron"]);
    assert_eq!(got[0], file);
    let empty = tempfile::tempdir().unwrap();
    let e = expand_paths(&[empty.path().to_path_buf()]).unwrap_err();
    assert!(e.message.contains("no scene files"), "{e}");
}

use crate::cli::blendchair;

#[test]
fn the_command_writes_n_scenes_and_an_index_and_refuses_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("set");
    let out_s = out.to_str().unwrap();
    let (code, stdout, stderr) = blendchair(&[
        "scenes", "generate", "--family", "all", "--count", "10", "--seed", "9", "--out", out_s,
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let scenes = expand_paths(std::slice::from_ref(&out)).unwrap();
    assert_eq!(scenes.len(), 10);
    for p in &scenes {
        Scene::load(p).unwrap_or_else(|e| panic!("{e}"));
    }
    let index = std::fs::read_to_string(out.join("index.csv")).unwrap();
    assert_eq!(index.lines().count(), 11, "{index}");
    assert!(index.starts_with("file,name,family,seed,index,target,door_width_m"));
    // Again: the same bytes.
    let first = std::fs::read(&scenes[3]).unwrap();
    let (code, _, _) = blendchair(&[
        "scenes", "generate", "--count", "10", "--seed", "9", "--out", out_s,
    ]);
    assert_eq!(code, 0);
    assert_eq!(std::fs::read(&scenes[3]).unwrap(), first);
    // Bad arguments: exit code 2 and a message naming the option.
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    for (args, says) in [
        (vec!["--family", "attic", "--out", out_s], "--family"),
        (vec!["--count", "0", "--out", out_s], "--count"),
        (vec!["--count", "-3", "--out", out_s], "-3"),
        (vec!["--seed", "x", "--out", out_s], "seed"),
        (vec!["--out", file.to_str().unwrap()], "directory"),
        (vec!["--count", "2"], "--out"),
    ] {
        let mut all = vec!["scenes", "generate"];
        all.extend(args.iter().copied());
        let (code, _, stderr) = blendchair(&all);
        assert_eq!(code, 2, "{all:?}: {stderr}");
        assert!(stderr.contains(says), "{all:?}: {stderr}");
    }
    // `evaluate --scenes` refuses a directory without scenes before running anything.
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let (code, _, stderr) = blendchair(&[
        "evaluate",
        "--scenes",
        empty.to_str().unwrap(),
        "--out",
        out_s,
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("no scene files"), "{stderr}");
}

/// Draws reach both ends of their ranges (no check quietly rejects one end).
#[test]
fn draws_cover_their_ranges() {
    let spread = |family: Family, range: (f32, f32), get: &dyn Fn(&SceneInfo) -> f32| {
        let v: Vec<f32> = (0..40)
            .map(|i| get(&generate(family, 8, i).unwrap().info))
            .collect();
        let (lo, hi) = v
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        let end = (range.1 - range.0) * 0.2;
        assert!(
            lo < range.0 + end && hi > range.1 - end,
            "{family}: drawn {lo}–{hi} of {range:?}"
        );
    };
    let passage = |i: &SceneInfo| i.passage_width_m.unwrap();
    spread(Family::Corridor, CORRIDOR_WIDTH_M, &passage);
    spread(Family::Hallway, HALLWAY_WIDTH_M, &passage);
    for f in [
        Family::Room,
        Family::Corridor,
        Family::Hallway,
        Family::Clutter,
    ] {
        spread(f, DOOR_WIDTH_M, &|i| i.door_width_m.unwrap());
        spread(f, WALL_THICKNESS_M, &|i| i.wall_thickness_m);
    }
    spread(Family::NarrowGap, NARROW_GAP_M, &|i| {
        i.door_width_m.unwrap()
    });
    spread(Family::Room, START_DEPTH_M, &|i| i.start_depth_m);
    spread(Family::Room, (-START_YAW_DEG, START_YAW_DEG), &|i| {
        i.start_yaw_deg
    });
    spread(Family::Room, (-START_LATERAL_M, START_LATERAL_M), &|i| {
        i.start_lateral_m
    });
    spread(Family::Corridor, CORRIDOR_START_M, &|i| {
        i.start_lateral_m.abs()
    });
}
