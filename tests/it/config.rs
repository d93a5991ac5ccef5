//! The parameters file as a user meets it: `config defaults` and `config check`, `--config`
//! applied and overridden by flags, and every class of bad file refused with exit code 2.

use std::collections::BTreeSet;
use std::path::Path;

use blendchair::config::{Config, defaults_text};

use crate::cli::blendchair;

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn the_written_defaults_load_back_unchanged_and_check_clean() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("defaults.ron");
    let (code, _, err) = blendchair(&["config", "defaults", "--out", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text, defaults_text());
    assert_eq!(Config::load(&path).unwrap(), Config::default());
    let (code, out, err) = blendchair(&["config", "check", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("valid; 0 fields differ"), "{out}");
    // Standard output holds the same text.
    let (code, out, _) = blendchair(&["config", "defaults"]);
    assert_eq!(code, 0);
    assert_eq!(out, text);
}

/// The parameter structs that are deliberately not in the file, each with its reason.
const NOT_IN_THE_FILE: &[(&str, &str)] = &[
    ("SceneFile", "a scene, not a parameter: its own file"),
    ("StartPose", "part of a scene"),
    ("Wall", "part of a scene"),
    ("Doorway", "part of a scene"),
    (
        "SimConfig",
        "the run's container: the file's sections are its parameters",
    ),
    (
        "AssistConfig",
        "the run's container: blender, model and source are flags",
    ),
    (
        "FieldParams",
        "derived from the planner's parameters each plan",
    ),
    (
        "GenParams",
        "the synthetic doorway generator of the detector's tests",
    ),
    ("Fig4Config", "the fig4 command's flags"),
    ("CvParams", "the cv command's flags"),
    (
        "GuideParams",
        "the drive command's flags (--guided, --per-scene): a recording session's protocol",
    ),
    (
        "SurveyParams",
        "the detect --scenes survey's flags and acceptance scope",
    ),
    ("EmParams", "the train command's flags (K, restarts, seed)"),
    (
        "BridgeParams",
        "the ros2 bridge command's flags (topics, timeouts, rate, blender)",
    ),
];

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_parameter_struct_is_reachable_from_the_file() {
    // Every `…Params` / `…Config` struct and every struct that refuses unknown fields.
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    let mut found = BTreeSet::new();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let Some(rest) = line.trim_start().strip_prefix("pub struct ") else {
                continue;
            };
            let name: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            let strict = lines[i.saturating_sub(3)..i]
                .iter()
                .any(|l| l.contains("deny_unknown_fields"));
            // `Config` is the file itself.
            if name != "Config" && (strict || name.ends_with("Params") || name.ends_with("Config"))
            {
                found.insert(name);
            }
        }
    }
    let schema = schemars::schema_for!(Config);
    let defs: BTreeSet<String> = schema
        .as_value()
        .get("$defs")
        .and_then(|d| d.as_object())
        .map(|d| d.keys().cloned().collect())
        .unwrap_or_default();
    let excluded: BTreeSet<&str> = NOT_IN_THE_FILE.iter().map(|(n, _)| *n).collect();
    let missing: Vec<&String> = found
        .iter()
        .filter(|n| !defs.contains(*n) && !excluded.contains(n.as_str()))
        .collect();
    assert!(
        missing.is_empty(),
        "parameter structs neither in the configuration file nor excluded with a reason: {missing:?}"
    );
    // The exclusions are real structs (a renamed one must not hide here).
    for (n, _) in NOT_IN_THE_FILE {
        assert!(found.contains(*n), "{n} is excluded but no longer exists");
    }
    for n in [
        "PlannerParams",
        "DetectorParams",
        "CostmapParams",
        "AxialNoise",
        "HumanParams",
        "GuardParams",
        "StickParams",
        "KeyboardParams",
        "LiveParams",
        "TeacherParams",
        "EpisodeParams",
    ] {
        assert!(defs.contains(n), "{n} should be in the file");
    }
}

/// β over a short variance-blended run with a tremor-like hard turn, from `run --log`.
fn betas(extra: &[&str]) -> Vec<String> {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    let mut args = vec![
        "run",
        "--scene",
        "scenes/open_doorway.ron",
        "--user",
        "hard-left",
        "--assist-at",
        "0",
        "--seconds",
        "3",
        "--log",
        log.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let (code, _, err) = blendchair(&args);
    assert_eq!(code, 0, "{err}");
    let mut r = csv::Reader::from_path(&log).unwrap();
    let col = r
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == "beta")
        .expect("a beta column");
    r.records()
        .map(|row| row.unwrap()[col].to_string())
        .collect()
}

#[test]
fn the_sigma_multiplier_in_a_file_acts_as_the_flag_and_the_flag_overrides_it() {
    let dir = tempfile::tempdir().unwrap();
    let one = write(
        dir.path(),
        "k1.ron",
        "(assist: (blend: (sigma_multiplier: 1.0)))",
    );
    let from_file = betas(&["--config", &one]);
    let from_flag = betas(&["--sigma-multiplier", "1"]);
    let default = betas(&[]);
    assert_eq!(from_file, from_flag);
    assert_ne!(
        from_file, default,
        "the multiplier must change β on this run"
    );
    let overridden = betas(&["--config", &one, "--sigma-multiplier", "3"]);
    assert_eq!(overridden, default);
}

#[test]
fn a_file_changes_a_run_and_check_names_what_it_changes() {
    let dir = tempfile::tempdir().unwrap();
    let slow = write(
        dir.path(),
        "slow.ron",
        "// a slower chair\n(chair: (max_forward_speed: 0.3))",
    );
    let (code, out, err) = blendchair(&["config", "check", &slow]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("1 field differs")
            && out.contains("chair.max_forward_speed = 0.3 (default 1.0)"),
        "{out}"
    );
    let distance = |extra: &[&str]| {
        let mut args = vec![
            "run",
            "--scene",
            "scenes/open_doorway.ron",
            "--user",
            "straight",
            "--blend",
            "user",
            "--seconds",
            "4",
            "--json",
        ];
        args.extend_from_slice(extra);
        let (code, out, err) = blendchair(&args);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        v["distance_m"].as_f64().unwrap()
    };
    let (fast, slowed) = (distance(&[]), distance(&["--config", &slow]));
    assert!(
        slowed < 0.3 * 4.0 + 0.01 && slowed < fast,
        "{slowed} vs {fast}"
    );
}

/// Every class of bad file: exit code 2, the file named, the place and what was expected.
#[test]
fn bad_files_are_refused_with_the_file_the_place_and_the_expectation() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "syntax.ron",
            "(rates: (physics_hz: 100.0,)",
            &["line 1", "column"],
        ),
        (
            "unknown.ron",
            "(\n  rates: (tick_hz: 50.0),\n)",
            &["line 2", "tick_hz"],
        ),
        ("section.ron", "(plannner: ())", &["line 1", "plannner"]),
        (
            "type.ron",
            "(rates: (physics_hz: \"fast\"))",
            &["line 1, column 22", "Expected float"],
        ),
        (
            "range.ron",
            "(assist: (planner: (max_speed: -1.0)))",
            &["assist.planner.max_speed", "positive"],
        ),
        (
            "multiplier.ron",
            "(assist: (blend: (sigma_multiplier: 0.0)))",
            &["assist.blend.sigma_multiplier", "> 0"],
        ),
        (
            "rates.ron",
            "(rates: (physics_hz: 10.0, control_hz: 20.0))",
            &["rates.control_hz", "at most rates.physics_hz"],
        ),
        (
            "window.ron",
            "(perception: (occupancy: (size: 1.0)))",
            &["perception.occupancy.size", "diagonal"],
        ),
        (
            "hold.ron",
            "(perception: (occupancy: (hold_radius_m: -0.5)))",
            &["perception.occupancy.hold_radius_m", "zero or a positive"],
        ),
        (
            "camera.ron",
            "(perception: (depth: (width: 0)))",
            &["perception.depth.width", "at least 1 pixel"],
        ),
        (
            "user.ron",
            "(users: (tremor_hz: 0.0))",
            &["users.tremor_hz", "positive"],
        ),
        (
            "goal.ron",
            "(assist: (tracker: (goal: (goal_distance_m: 0.2))))",
            &["assist.tracker.goal", "min_goal_distance_m"],
        ),
        (
            "map.ron",
            "(assist: (look: (map: (min_free_fraction: 1.5))))",
            &["assist.look.map.min_free_fraction", "[0, 1]"],
        ),
    ];
    for (name, text, wants) in cases {
        let path = write(dir.path(), name, text);
        for command in [
            vec!["config", "check", path.as_str()],
            vec![
                "run",
                "--scene",
                "scenes/open_doorway.ron",
                "--seconds",
                "1",
                "--config",
                path.as_str(),
            ],
        ] {
            let (code, _, err) = blendchair(&command);
            assert_eq!(code, 2, "{name} with {command:?}: {err}");
            assert!(err.contains(name), "{name}: the file is named: {err}");
            for w in *wants {
                assert!(err.contains(w), "{name}: `{w}` in: {err}");
            }
        }
    }
    // A missing file, and flags out of range.
    let (code, _, err) = blendchair(&[
        "run",
        "--scene",
        "scenes/open_doorway.ron",
        "--config",
        "no/such.ron",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no/such.ron"), "{err}");
    let (code, _, err) = blendchair(&[
        "run",
        "--scene",
        "scenes/open_doorway.ron",
        "--sigma-multiplier=-2",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--sigma-multiplier"), "{err}");
}

#[test]
fn detect_and_inspect_take_the_file() {
    let dir = tempfile::tempdir().unwrap();
    // A detector that needs doors at least 1.5 m wide finds none in the shipped doorway.
    let wide = write(
        dir.path(),
        "wide.ron",
        "(assist: (detector: (min_door_width_m: 1.5, max_door_width_m: 2.0)))",
    );
    let (code, out, err) = blendchair(&["detect", "--scene", "scenes/open_doorway.ron", "--json"]);
    assert_eq!(code, 0, "{err}");
    let found = |out: &str| {
        let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        v["doorways"].as_array().unwrap().len()
    };
    assert!(found(&out) >= 1);
    let (code, out, err) = blendchair(&[
        "detect",
        "--scene",
        "scenes/open_doorway.ron",
        "--json",
        "--config",
        &wide,
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(found(&out), 0, "{out}");
    // The survey of scenes in the full simulation takes it too.
    let surveyed = |extra: &[&str]| {
        let mut args = vec!["detect", "--scenes", "scenes/open_doorway.ron", "--json"];
        args.extend_from_slice(extra);
        let (code, out, err) = blendchair(&args);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        v["all"]["found"].as_u64().unwrap()
    };
    assert_eq!(surveyed(&[]), 1);
    assert_eq!(surveyed(&["--config", &wide]), 0);
    // inspect writes the grid of the file's window size.
    let big = write(
        dir.path(),
        "big.ron",
        "(perception: (occupancy: (size: 8.0)))",
    );
    let out_dir = dir.path().join("inspect");
    let (code, _, err) = blendchair(&[
        "inspect",
        "--scene",
        "scenes/open_doorway.ron",
        "--settle",
        "0.2",
        "--out",
        out_dir.to_str().unwrap(),
        "--config",
        &big,
    ]);
    assert_eq!(code, 0, "{err}");
    let pgm = std::fs::read(out_dir.join("occupancy.pgm")).unwrap();
    let header = String::from_utf8_lossy(&pgm[..20]).to_string();
    assert!(header.starts_with("P5\n160 160\n"), "{header}");
}

#[test]
fn a_log_carries_its_provenance() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    let file = write(
        dir.path(),
        "k2.ron",
        "(assist: (blend: (sigma_multiplier: 2.0)))",
    );
    let (code, _, err) = blendchair(&[
        "run",
        "--scene",
        "scenes/open_doorway.ron",
        "--seconds",
        "1",
        "--seed",
        "5",
        "--log",
        log.to_str().unwrap(),
        "--config",
        &file,
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(dir.path().join("log.csv.manifest.json")).unwrap();
    let p: blendchair::config::provenance::Provenance = serde_json::from_str(&text).unwrap();
    assert_eq!(p.seed, Some(5));
    assert_eq!(
        p.config.as_ref().unwrap().assist.blend.sigma_multiplier,
        2.0
    );
    assert_eq!(p.config_file.as_ref().unwrap().path, Path::new(&file));
    let roles: Vec<&str> = p.inputs.iter().map(|i| i.role.as_str()).collect();
    assert_eq!(roles, ["scene", "model"]);
    assert_eq!(
        p.inputs[0].sha256,
        blendchair::config::provenance::sha256_file(Path::new("scenes/open_doorway.ron")).unwrap()
    );
    assert!(p.program.starts_with("blendchair ") && p.cores >= 1 && p.wall_seconds > 0.0);
    // Built from this checkout: the commit is recorded.
    assert!(
        p.git_commit.as_deref().is_some_and(|c| c.len() >= 40),
        "{:?}",
        p.git_commit
    );
}

/// A one-episode campaign's flags (the distance blender, one stress user, one start).
const SMALL_EVALUATION: &[&str] = &[
    "evaluate",
    "--scenes",
    "scenes/wall_right.ron",
    "--blend",
    "distance",
    "--users",
    "hard-left@exit",
    "--starts",
    "1",
    "--sweep-starts",
    "0",
    "--doorway",
    "truth",
    "--timeout",
    "12",
];

fn small_evaluation(out: &Path, extra: &[&str]) {
    let mut args = SMALL_EVALUATION.to_vec();
    args.extend_from_slice(&["--out", out.to_str().unwrap()]);
    args.extend_from_slice(extra);
    let (code, _, err) = blendchair(&args);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn evaluate_diff_names_the_one_parameter_that_differs() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let gain = write(
        dir.path(),
        "gain.ron",
        "(assist: (blend: (distance_gain: 0.25)))",
    );
    small_evaluation(&a, &[]);
    small_evaluation(&b, &["--config", &gain]);
    let (code, out, err) =
        blendchair(&["evaluate", "diff", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("config assist.blend.distance_gain: 2.0 → 0.25"),
        "{out}"
    );
    let config_lines: Vec<&str> = out
        .lines()
        .filter(|l| l.trim_start().starts_with("config "))
        .collect();
    assert_eq!(config_lines.len(), 1, "{out}");
    assert!(out.contains("Metrics"), "{out}");
    // The same folder against itself: nothing differs.
    let (code, out, _) =
        blendchair(&["evaluate", "diff", a.to_str().unwrap(), a.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(
        out.contains("Provenance: identical") && out.contains("(no metric changed)"),
        "{out}"
    );
    // A folder that holds no finished evaluation.
    let (code, _, err) = blendchair(&[
        "evaluate",
        "diff",
        a.to_str().unwrap(),
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no finished evaluation"), "{err}");
    // A manifest this blendchair cannot read (a configuration field a newer one wrote): the
    // error says where and why, and the manifest is left as it was.
    let newer = dir.path().join("newer");
    std::fs::create_dir_all(&newer).unwrap();
    std::fs::copy(a.join("metrics.csv"), newer.join("metrics.csv")).unwrap();
    let text = std::fs::read_to_string(a.join("manifest.json")).unwrap();
    assert_eq!(text.matches("\"config\": {").count(), 1, "{text}");
    let text = text.replacen("\"config\": {", "\"config\": {\"from_the_future\": 1,", 1);
    std::fs::write(newer.join("manifest.json"), &text).unwrap();
    let (code, _, err) = blendchair(&[
        "evaluate",
        "diff",
        a.to_str().unwrap(),
        newer.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("manifest.json")
            && err.contains("line ")
            && err.contains("unknown field `from_the_future`")
            && err.contains("newer blendchair"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(newer.join("manifest.json")).unwrap(),
        text
    );
}

#[test]
fn teach_takes_the_teacher_from_the_file_and_teach_and_train_record_their_provenance() {
    let dir = tempfile::tempdir().unwrap();
    let demos = dir.path().join("demos");
    let slow = write(dir.path(), "slow.ron", "(teacher: (slow_speed: 0.2))");
    let (code, _, err) = blendchair(&[
        "teach",
        "--scenes",
        "scenes/open_doorway.ron",
        "--per-scene",
        "1",
        "--out",
        demos.to_str().unwrap(),
        "--config",
        &slow,
    ]);
    assert_eq!(code, 0, "{err}");
    let read = |p: &Path| -> blendchair::config::provenance::Provenance {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let taught = read(&demos.join("manifest.json"));
    assert_eq!(taught.config.as_ref().unwrap().teacher.slow_speed, 0.2);
    assert_eq!(taught.inputs[0].role, "scene");
    // The slow demonstration cruises at the file's speed, not the default 0.3 m/s.
    let mut r = csv::Reader::from_path(demos.join("open_doorway_00.csv")).unwrap();
    let v = r.headers().unwrap().iter().position(|h| h == "v").unwrap();
    let top = r
        .records()
        .map(|row| row.unwrap()[v].parse::<f32>().unwrap())
        .fold(0.0f32, f32::max);
    assert!(top <= 0.21 && top > 0.15, "top speed {top}");
    let model = dir.path().join("model.json");
    let (code, _, err) = blendchair(&[
        "train",
        "--demos",
        demos.to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let trained = read(&dir.path().join("model.json.manifest.json"));
    let roles: Vec<&str> = trained.inputs.iter().map(|i| i.role.as_str()).collect();
    assert_eq!(roles, ["demonstration", "demonstration sidecar"]);
    assert!(trained.config.is_none());
}

#[test]
fn evaluate_sweeps_any_parameter_and_tabulates_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let sweep = "assist.blend.distance_gain=0.5,4";
    small_evaluation(&out, &["--sweep", sweep]);
    let mut r = csv::Reader::from_path(out.join("metrics.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let swept: Vec<&csv::StringRecord> = rows
        .iter()
        .filter(|row| &row[col("set")] == "sweep")
        .collect();
    let params: Vec<&str> = swept.iter().map(|row| &row[col("param")]).collect();
    assert_eq!(
        params,
        ["0.5", "4.0"],
        "one row per value of the one main episode"
    );
    // The gain changes what the distance blender does with the same episode.
    assert_ne!(swept[0][col("mean_beta")], swept[1][col("mean_beta")]);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let table = report
        .split("### Sweep: `assist.blend.distance_gain`")
        .nth(1)
        .expect("a sweep table");
    assert!(
        table.contains("| distance | 0.5 | 1 |") && table.contains("| distance | 4 | 1 |"),
        "{table}"
    );
    // A sweep row re-runs exactly from its id with the same flags.
    let id = &swept[1][col("episode")];
    let mut rerun = SMALL_EVALUATION.to_vec();
    rerun.extend_from_slice(&["--sweep", sweep, "--only", id]);
    let (code, stdout, err) = blendchair(&rerun);
    assert_eq!(code, 0, "{err}");
    let line = std::fs::read_to_string(out.join("metrics.csv"))
        .unwrap()
        .lines()
        .find(|l| l.starts_with(id))
        .unwrap()
        .to_string();
    assert_eq!(stdout.lines().nth(1), Some(line.as_str()));
    // Bad sweeps: exit 2, naming the option and what is wrong.
    for (bad, want) in [
        ("assist.blend.distance_gian=1,2", "no field `distance_gian`"),
        ("assist.blend.distance_gain", "PATH=V1,V2"),
        ("assist.blend.distance_gain=1,x", "finite number"),
        ("assist.blend.distance_gain=1,1", "listed twice"),
        ("assist.planner=1", "section"),
    ] {
        let (code, _, err) = blendchair(&[
            "evaluate",
            "--scenes",
            "scenes/wall_right.ron",
            "--sweep-starts",
            "0",
            "--sweep",
            bad,
            "--out",
            dir.path().join("bad").to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(
            err.contains("--sweep") && err.contains(want),
            "{bad}: {err}"
        );
    }
}

#[test]
fn the_evaluation_section_sets_the_episode_limit_and_the_flag_overrides_it() {
    let dir = tempfile::tempdir().unwrap();
    let short = write(dir.path(), "short.ron", "(evaluation: (timeout: 3.0))");
    let longest = |extra: &[&str]| {
        let out = dir.path().join(format!("e{}", extra.len()));
        let mut args = vec![
            "evaluate",
            "--scenes",
            "scenes/wall_right.ron",
            "--blend",
            "user",
            "--users",
            "inattentive",
            "--starts",
            "1",
            "--sweep-starts",
            "0",
            "--doorway",
            "truth",
            "--config",
            &short,
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let (code, _, err) = blendchair(&args);
        assert_eq!(code, 0, "{err}");
        let mut r = csv::Reader::from_path(out.join("metrics.csv")).unwrap();
        let col = r
            .headers()
            .unwrap()
            .iter()
            .position(|h| h == "time_s")
            .unwrap();
        r.records()
            .map(|row| row.unwrap()[col].parse::<f32>().unwrap())
            .fold(0.0f32, f32::max)
    };
    assert!(longest(&[]) <= 3.0 + 1e-3);
    assert!(longest(&["--timeout", "5"]) > 3.5);
}
