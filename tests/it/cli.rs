//! The command line as a user meets it: JSON summaries, exit code 2 on bad input.

use std::process::Command;

/// Runs the binary: (exit code, stdout, stderr). Shared by the modules that test commands.
pub(crate) fn blendchair(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_blendchair"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn run_json_has_the_documented_fields() {
    let (code, out, err) = blendchair(&[
        "run",
        "--scene",
        "scenes/open_doorway.ron",
        "--user",
        "idle",
        "--blend",
        "planner",
        "--seconds",
        "14",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    for k in [
        "sim_seconds",
        "wall_seconds",
        "real_time_factor",
        "ticks",
        "collisions",
        "min_clearance_m",
        "distance_m",
        "reached_goal",
        "goal_error_m",
        "goal_heading_error_deg",
        "time_to_goal_s",
    ] {
        assert!(v.get(k).is_some(), "missing {k} in {out}");
    }
    assert_eq!(v["ticks"], 1400);
    assert_eq!(v["reached_goal"], true, "{out}");
    assert!(v["goal_error_m"].as_f64().unwrap() <= 0.1);
}

/// The fields `run --json` prints, in the order it prints them (`doorway_reason` only when
/// assistance has no doorway and says why).
const RUN_JSON_FIELDS: [&str; 19] = [
    "scene",
    "user",
    "seed",
    "sim_seconds",
    "wall_seconds",
    "real_time_factor",
    "ticks",
    "collisions",
    "collision_events",
    "min_clearance_m",
    "distance_m",
    "final_pose",
    "blend",
    "assist_state",
    "reached_goal",
    "goal_error_m",
    "goal_heading_error_deg",
    "time_to_goal_s",
    "planner_status",
];

#[test]
fn run_json_is_the_library_run_summary_with_exactly_its_fields() {
    use std::sync::Arc;

    use blendchair::blend::BlendMode;
    use blendchair::eval::{RunLabels, RunSummary};
    use blendchair::input::UserSpec;
    use blendchair::scene::Scene;
    use blendchair::sim::{AssistConfig, Sim, SimConfig};
    for (scene, user, blend, mode) in [
        ("open_doorway", "idle", "planner", BlendMode::Planner),
        ("closed_door", "idle", "distance", BlendMode::Distance),
    ] {
        let path = format!("scenes/{scene}.ron");
        let args = [
            "run",
            "--scene",
            &path,
            "--user",
            user,
            "--blend",
            blend,
            "--seconds",
            "4",
            "--seed",
            "3",
            "--json",
        ];
        let (code, out, err) = blendchair(&args);
        assert_eq!(code, 0, "{err}");
        let printed: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        let obj = printed.as_object().unwrap();
        let mut expected: Vec<&str> = RUN_JSON_FIELDS.to_vec();
        if obj.contains_key("doorway_reason") {
            expected.push("doorway_reason");
        }
        let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
        keys.sort_unstable();
        expected.sort_unstable();
        assert_eq!(keys, expected, "{out}");
        // The same run in the library gives the same values (wall time aside).
        let config = SimConfig {
            seed: 3,
            assist: AssistConfig {
                mode,
                ..AssistConfig::default()
            },
            ..SimConfig::default()
        };
        let spec = UserSpec::parse(user, None, None, None).unwrap();
        let built = spec
            .build_for(&config.chair, config.rates.control_hz)
            .unwrap();
        let loaded = Arc::new(Scene::load(&path).unwrap());
        let mut sim = Sim::new(loaded, config, built).unwrap();
        sim.run_for(4.0);
        let labels = RunLabels {
            user,
            blend,
            wall_seconds: printed["wall_seconds"].as_f64().unwrap(),
        };
        let mut mine = RunSummary::from_sim(&sim).to_json(&labels);
        mine["real_time_factor"] = printed["real_time_factor"].clone();
        // Through the same text and parser as the printed object (serde_json's parser may
        // round the last digit).
        let mine: serde_json::Value = serde_json::from_str(&mine.to_string()).unwrap();
        assert_eq!(mine, printed);
        if scene == "closed_door" {
            assert!(obj.contains_key("doorway_reason"), "{out}");
        }
    }
}

#[test]
fn run_log_is_a_csv_with_features_and_blending_columns() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    let (code, _, err) = blendchair(&[
        "run",
        "--scene",
        "scenes/wall_left.ron",
        "--user",
        "cooperative",
        "--assist-at",
        "0",
        "--seconds",
        "3",
        "--log",
        log.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let mut rdr = csv::Reader::from_path(&log).unwrap();
    let h = rdr.headers().unwrap().clone();
    for c in [
        "t",
        "x",
        "y",
        "theta",
        "user_v",
        "user_omega",
        "cmd_v",
        "cmd_omega",
        "exec_v",
        "exec_omega",
        "ir_l_front",
        "d_l",
        "d_f",
        "d_r",
        "beta",
        "sigma_l",
        "sigma_r",
        "delta_omega",
    ] {
        assert!(h.iter().any(|x| x == c), "missing {c}");
    }
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 300);
    // The goal assistance drives to: the point 1 m past wall_left's door (x = 0, y = 3)
    // heading through it.
    let col = |name: &str| h.iter().position(|x| x == name).unwrap();
    let (gx, gy, gt) = (col("goal_x"), col("goal_y"), col("goal_theta"));
    let last = &rows[rows.len() - 1];
    let (x, y, th): (f32, f32, f32) = (
        last[gx].parse().unwrap(),
        last[gy].parse().unwrap(),
        last[gt].parse().unwrap(),
    );
    assert!(
        x.abs() < 0.1 && (y - 4.0).abs() < 0.1 && (th - std::f32::consts::FRAC_PI_2).abs() < 0.05,
        "goal ({x}, {y}, {th})"
    );
}

#[test]
fn bad_input_exits_with_code_2_and_says_where() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.ron");
    std::fs::write(&bad, "(version: 1, name: \"x\", walls: [(from: (0.0, 2.0) to: (1.0, 2.0))], start: (x: 0.0, y: 0.0, theta_deg: 0.0))").unwrap();
    let (code, _, err) = blendchair(&["run", "--scene", bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("bad.ron: line 1, column"), "{err}");
    let (code, _, err) = blendchair(&["run", "--scene", "scenes/hallway.ron", "--user", "nope"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("cooperative") && err.contains("hard-left"),
        "{err}"
    );
    let (code, _, err) = blendchair(&[
        "evaluate",
        "--blend",
        "nope",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("variance, distance, constant, user, planner"),
        "{err}"
    );
    let model = dir.path().join("model.json");
    std::fs::write(&model, "{\"priors\": [1.0]}").unwrap();
    let (code, _, err) = blendchair(&[
        "run",
        "--scene",
        "scenes/hallway.ron",
        "--blend",
        "variance",
        "--model",
        model.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("model.json"), "{err}");
}

#[test]
fn detect_json_reports_errors_against_the_ground_truth() {
    let (code, out, err) = blendchair(&["detect", "--scene", "scenes/hallway.ron", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["doorways"].as_array().unwrap().len(), 1, "{out}");
    assert!(v["center_error_m"].as_f64().unwrap() <= 0.05, "{out}");
    assert!(v["heading_error_deg"].as_f64().unwrap() <= 3.0, "{out}");
    assert!(v["width_error_m"].as_f64().unwrap() <= 0.05, "{out}");
    // The walls and gaps behind the answer, in the world frame: the hallway's door wall
    // (y = 3, its near face toward the chair at y < 3) with the gap that became the doorway.
    let walls = v["walls"].as_array().unwrap();
    let door_wall = walls
        .iter()
        .position(|w| {
            let n = &w["normal"];
            n[1].as_f64().unwrap() > 0.99 && (w["foot"][1].as_f64().unwrap() - 2.94).abs() < 0.1
        })
        .unwrap_or_else(|| panic!("no door wall in {out}"));
    let gaps = v["gaps"].as_array().unwrap();
    assert!(
        gaps.iter()
            .any(|g| g["wall"].as_u64() == Some(door_wall as u64)
                && g["rejected"].is_null()
                && (g["width_m"].as_f64().unwrap()
                    - v["doorways"][0]["width_m"].as_f64().unwrap())
                .abs()
                    < 0.01),
        "{out}"
    );
    let (code, out, _) = blendchair(&["detect", "--scene", "scenes/closed_door.ron", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert!(
        v["doorways"].as_array().unwrap().is_empty() && v["reason"].is_string(),
        "{out}"
    );
    // The closed door's wall is seen, and no gap on it became a doorway.
    assert!(
        v["walls"].as_array().unwrap().iter().any(|w| {
            w["normal"][1].as_f64().unwrap() > 0.99
                && (w["foot"][1].as_f64().unwrap() - 2.94).abs() < 0.1
        }),
        "{out}"
    );
    assert!(
        v["gaps"]
            .as_array()
            .unwrap()
            .iter()
            .all(|g| g["rejected"].is_string()),
        "{out}"
    );
}

#[test]
fn inspect_writes_files_a_person_can_open() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = blendchair(&[
        "inspect",
        "--scene",
        "scenes/open_doorway.ron",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let ply = std::fs::read_to_string(dir.path().join("cloud.ply")).unwrap();
    assert!(ply.starts_with("ply"));
    let pgm = std::fs::read(dir.path().join("costmap.pgm")).unwrap();
    assert!(pgm.starts_with(b"P5") || pgm.starts_with(b"P2"));
}

#[test]
fn evaluate_writes_metrics_report_plots_and_frames() {
    if std::env::var("BLENDCHAIR_SKIP_GPU").as_deref() == Ok("1") {
        eprintln!("BLENDCHAIR_SKIP_GPU=1: skipping the frames of this test");
    }
    let frames = std::env::var("BLENDCHAIR_SKIP_GPU").as_deref() != Ok("1");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let mut args = vec![
        "evaluate",
        "--scenes",
        "scenes/wall_right.ron",
        "--blend",
        "variance",
        "distance",
        "--users",
        "cooperative",
        "--starts",
        "1",
        "--sweep-starts",
        "0",
        "--doorway",
        "truth",
        "--timeout",
        "20",
        "--out",
        out,
    ];
    if frames {
        args.push("--frames");
    }
    let (code, stdout, err) = blendchair(&args);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("report:"), "{stdout}");
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(report.contains("**C1**") && report.contains("wall_right"));
    assert_eq!(
        csv::Reader::from_path(dir.path().join("metrics.csv"))
            .unwrap()
            .records()
            .count(),
        2
    );
    let png = std::fs::read(dir.path().join("plots/wall_right_cooperative.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
    // Every figure has its SVG beside it, and the report links both where the claim is stated
    // (Fig. 5 and Fig. 4 of wall_right at C3, before C4's line).
    for f in [
        "plots/wall_right_cooperative.svg",
        "fig4/wall_right/fig4_wedges.svg",
        "fig4/wall_right/fig4_sigma_maps.svg",
    ] {
        let svg = std::fs::read_to_string(dir.path().join(f)).unwrap();
        assert!(
            svg.contains("<text") && (svg.contains("(m)") || svg.contains("t (s)")),
            "{f}"
        );
    }
    let c3 = report.find("- **C3** —").expect("C3 stated");
    let c4 = report.find("- **C4** —").expect("C4 stated");
    for link in [
        "(plots/wall_right_cooperative.png)",
        "(plots/wall_right_cooperative.svg)",
        "(fig4/wall_right/fig4_wedges.png)",
        "(fig4/wall_right/fig4_sigma_maps.svg)",
    ] {
        let at = report
            .find(link)
            .unwrap_or_else(|| panic!("{link} not linked: {report}"));
        assert!(c3 < at && at < c4, "{link} is not linked at C3");
    }
    // Fig. 4 is drawn for the scene and linked from the report.
    assert!(dir.path().join("fig4/wall_right/fig4_wedges.png").is_file());
    assert!(
        report.contains("fig4/wall_right/fig4_sigma_maps.png"),
        "{report}"
    );
    // The manifest, written last, lists what the run wrote.
    let m = blendchair::eval::manifest::read(dir.path()).expect("a finished run has a manifest");
    for f in [
        "metrics.csv",
        "report.md",
        "plots/wall_right_cooperative.png",
        "plots/wall_right_cooperative.svg",
        "fig4/wall_right/fig4_sigma_maps.svg",
    ] {
        assert!(
            m.files.iter().any(|e| e.path == std::path::Path::new(f)),
            "the manifest lacks {f}: {m:?}"
        );
    }
    if frames {
        let seq = dir.path().join("frames/wall_right_cooperative");
        let n = std::fs::read_dir(&seq).unwrap().count();
        assert!(n >= 10, "{n} frames");
    }
}

#[test]
fn a_scene_that_collapses_in_f32_exits_with_code_2_not_a_panic() {
    // Issue 17: these panicked (exit 101) in the solids' construction.
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "thin.ron",
            "(from: (-2.0, 3.0), to: (2.0, 3.0), thickness: 1e-8)",
            "MIN_FEATURE_M",
        ),
        (
            "utm.ron",
            "(from: (500000.0, 4649776.0), to: (500005.0, 4649776.0))",
            "MAX_EXTENT_M",
        ),
    ];
    for (name, wall, bound) in cases {
        let bad = dir.path().join(name);
        std::fs::write(
            &bad,
            format!("(version: 1, name: \"x\", walls: [{wall}], start: (x: 0.0, y: 0.0, theta_deg: 90.0))"),
        )
        .unwrap();
        let (code, _, err) =
            blendchair(&["run", "--scene", bad.to_str().unwrap(), "--user", "idle"]);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(
            err.contains(name) && err.contains("walls[0]") && err.contains(bound),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
}

/// A start pose given on the command line is held to the scene extent (exit 2); a variance
/// blender without a model is classified as the user's mistake, a bad rate as a bug.
#[test]
fn a_far_away_pose_exits_with_code_2_and_sim_errors_are_classified() {
    let (code, _, err) = blendchair(&[
        "run",
        "--scene",
        "scenes/open_doorway.ron",
        "--user",
        "idle",
        "--pose",
        "1e30,1e30,0",
        "--seconds",
        "1",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--scene/--pose") && err.contains("outside"),
        "{err}"
    );

    use blendchair::sim::{AssistConfig, Rates, Sim, SimConfig, SimError};
    let scene =
        std::sync::Arc::new(blendchair::scene::Scene::load("scenes/open_doorway.ron").unwrap());
    let user = || {
        blendchair::input::UserSpec::parse("idle", None, None, None)
            .unwrap()
            .build()
            .unwrap()
    };
    let no_model = SimConfig {
        assist: AssistConfig {
            mode: blendchair::blend::BlendMode::Variance,
            model: None,
            ..AssistConfig::default()
        },
        ..SimConfig::default()
    };
    let e = Sim::new(scene.clone(), no_model, user()).err().unwrap();
    assert!(matches!(e, SimError::NeedsModel) && e.is_input(), "{e}");
    assert!(e.classify("--model").is_ok());
    let bad_rates = SimConfig {
        rates: Rates {
            physics_hz: 10.0,
            control_hz: 20.0,
        },
        ..SimConfig::default()
    };
    let e = Sim::new(scene, bad_rates, user()).err().unwrap();
    assert!(!e.is_input(), "{e}");
    let bug = e.classify("--scene").unwrap_err();
    assert!(bug.to_string().contains("a bug"), "{bug}");
}

/// Issue 17: a killed `evaluate` leaves no manifest, so its half-written folder is never
/// mistaken for a finished run (the old run's manifest is removed before the first episode).
#[test]
fn a_killed_evaluate_leaves_its_folder_marked_unfinished() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = dir.path().join(blendchair::eval::manifest::MANIFEST_FILE);
    std::fs::write(&manifest, "{}").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_blendchair"))
        .args(["evaluate", "--scenes", "scenes/hallway.ron", "--out"])
        .arg(dir.path())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while manifest.exists() && t0.elapsed() < std::time::Duration::from_secs(60) {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !manifest.exists(),
        "the old manifest must go before the campaign runs"
    );
    assert!(blendchair::eval::manifest::read(dir.path()).is_none());
}

#[test]
fn simulated_durations_are_bounded() {
    for (args, option) in [
        (
            vec!["run", "--scene", "scenes/hallway.ron", "--seconds", "1e12"],
            "--seconds",
        ),
        (
            vec!["run", "--scene", "scenes/hallway.ron", "--seconds", "nan"],
            "--seconds",
        ),
        (
            vec!["evaluate", "--timeout", "0", "--out", "/nonexistent/x"],
            "--timeout",
        ),
        (
            vec![
                "teach",
                "--scenes",
                "scenes/hallway.ron",
                "--max-seconds",
                "nan",
                "--out",
                "/nonexistent/x",
            ],
            "--max-seconds",
        ),
    ] {
        let (code, _, err) = blendchair(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(option) && err.contains("3600"), "{err}");
    }
}

/// Issue 17: `detect --pose` inside a wall (or outside the scene) exited 0 with an empty
/// answer; `--waypoints ''` was accepted as a path of no points.
#[test]
fn impossible_poses_and_empty_waypoints_exit_2() {
    for pose in ["1.5,3,90", "1e6,0,0"] {
        let (code, _, err) =
            blendchair(&["detect", "--scene", "scenes/hallway.ron", "--pose", pose]);
        assert_eq!(code, 2, "--pose {pose}: {err}");
        assert!(err.contains("--pose"), "{err}");
    }
    for w in ["", ";", "1e30,0"] {
        let (code, _, err) = blendchair(&[
            "run",
            "--scene",
            "scenes/hallway.ron",
            "--user",
            "waypoints",
            "--waypoints",
            w,
            "--seconds",
            "1",
        ]);
        assert_eq!(code, 2, "--waypoints {w:?}: {err}");
        assert!(err.contains("--waypoints"), "{err}");
    }
}

/// Without the `ros2` feature both ROS 2 commands are listed and refuse with exit code 2,
/// naming the feature (and start no DDS participant).
#[cfg(not(feature = "ros2"))]
#[test]
fn ros2_commands_without_the_feature_exit_2_naming_it() {
    for args in [
        &["ros2", "bridge", "--duration", "1"][..],
        &[
            "ros2",
            "sim",
            "--scene",
            "scenes/hallway.ron",
            "--seconds",
            "1",
        ],
    ] {
        let (code, _, err) = blendchair(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains("`ros2` feature"), "{err}");
    }
}

/// `blendchair … | head` ends quietly when the reader closes the pipe: the process is ended
/// by SIGPIPE as any Unix filter is, not by a panic (exit code 101, "Broken pipe" on stderr).
#[cfg(unix)]
#[test]
fn a_closed_stdout_ends_the_command_quietly() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    // The reader is gone before the first line is written.
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_blendchair"))
        .args(["config", "defaults"])
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_ne!(out.status.code(), Some(101), "{err}");
    assert_eq!(out.status.signal(), Some(libc::SIGPIPE), "{:?}", out.status);
}
