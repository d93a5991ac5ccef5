//! Issue 18: every episode has a name. Start poses, seeds and ids derive from what an episode
//! is, so the same scenes in another order, one scene alone, or a campaign with more of
//! everything give the same rows for the same episodes; `evaluate --only ID` re-runs any row
//! of `metrics.csv` exactly.

use std::collections::BTreeMap;
use std::process::Command;
use std::sync::Arc;

use blendchair::blend::BlendMode;
use blendchair::eval::campaign::{
    C1Study, CampaignResult, CurveModel, EqualSafety, Row, STRESS_USERS, Set,
};
use blendchair::eval::{Campaign, EpisodeMetrics, EpisodeParams, report};
use blendchair::input::UserSpec;
use blendchair::scene::Scene;
use blendchair::sim::{AssistConfig, DoorwaySource};

fn scene(name: &str) -> Arc<Scene> {
    Arc::new(Scene::load(format!("scenes/{name}.ron")).unwrap())
}

fn users(names: &[&str]) -> Vec<UserSpec> {
    names
        .iter()
        .map(|u| UserSpec::parse(u, Some(Some(0.0)), None, None).unwrap())
        .collect()
}

/// A campaign with every set; `timeout` short so that running it stays cheap.
fn campaign(scenes: &[&str], user_names: &[&str], starts: usize, studies: bool) -> Campaign {
    let model = Arc::new(blendchair::learning::load_model("assets/model.json", None).unwrap());
    Campaign {
        scenes: scenes.iter().map(|s| scene(s)).collect(),
        blends: vec![BlendMode::Variance, BlendMode::Distance],
        users: users(user_names),
        starts,
        main_guard: false,
        main_monitor: false,
        seed: 7,
        model: model.clone(),
        assist: AssistConfig {
            model: Some(model.clone()),
            doorway_source: DoorwaySource::GroundTruth,
            ..AssistConfig::default()
        },
        params: EpisodeParams {
            timeout: 3.0,
            ..EpisodeParams::default()
        },
        c1: studies.then_some(C1Study {
            starts: 2,
            seeds: 2,
            product_starts: 1,
        }),
        equal_safety: studies.then(|| EqualSafety {
            sigma_multipliers: vec![1.0, 2.0],
            gains: vec![1.0],
            tune_starts: 1,
            judge_starts: 1,
        }),
        learning_curve: if studies {
            vec![CurveModel {
                per_scene: 6,
                subset: 0,
                model,
            }]
        } else {
            Vec::new()
        },
        curve_users: vec!["hard-left@exit".into()],
        curve_starts: 1,
        config: Default::default(),
        sweep: None,
    }
}

/// Every episode a campaign can run (judging at every setting), by id: what it is, where it
/// starts and its seed.
fn identities(c: &Campaign) -> BTreeMap<String, (String, [u32; 3], u64)> {
    let all: Vec<_> = c
        .episodes()
        .into_iter()
        .chain(c.judging_candidates())
        .collect();
    let map: BTreeMap<_, _> = all
        .iter()
        .map(|e| {
            let p = e.spec.start;
            (
                e.id.clone(),
                (
                    e.describe(),
                    [p.x.to_bits(), p.y.to_bits(), p.theta.to_bits()],
                    e.spec.seed,
                ),
            )
        })
        .collect();
    assert_eq!(map.len(), all.len(), "ids are unique in a campaign");
    assert!(c.duplicate_id().is_none());
    map
}

/// The episodes of `a` that are about `scene`.
fn of_scene(
    m: &BTreeMap<String, (String, [u32; 3], u64)>,
    scene: &str,
) -> BTreeMap<String, (String, [u32; 3], u64)> {
    m.iter()
        .filter(|(_, v)| v.0.contains(&format!(" / {scene} / ")))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect()
}

#[test]
fn start_poses_seeds_and_ids_follow_the_episode_not_the_lists() {
    let scenes = ["open_doorway", "wall_left", "wall_right", "hallway"];
    let users_a = ["cooperative", "tremor", "hard-right@exit"];
    let full = identities(&campaign(&scenes, &users_a, 2, true));
    // Every set is there: main, C1 (two seeds), product, tuning, judging candidates, curve.
    for set in ["main", "c1", "product", "tune", "judge", "curve"] {
        assert!(
            full.values().any(|v| v.0.starts_with(set)),
            "no {set} episode"
        );
    }
    let reordered = identities(&campaign(
        &["hallway", "wall_right", "open_doorway", "wall_left"],
        &["hard-right@exit", "cooperative", "tremor"],
        2,
        true,
    ));
    assert_eq!(full, reordered, "another list order names other episodes");
    // One scene alone: exactly the full campaign's episodes of that scene.
    for s in scenes {
        let alone = identities(&campaign(&[s], &users_a, 2, true));
        assert_eq!(alone, of_scene(&full, s), "{s} alone differs");
    }
    // Whatever else the campaign holds: more main starts, another user, no studies — the
    // episodes they share are the same.
    let bigger = identities(&campaign(
        &scenes,
        &["cooperative", "tremor", "hard-right@exit", "inattentive"],
        4,
        true,
    ));
    for (id, v) in &full {
        assert_eq!(bigger.get(id), Some(v), "{id} changed in a bigger campaign");
    }
    let main_only = identities(&campaign(&scenes, &users_a, 2, false));
    for (id, v) in &main_only {
        assert_eq!(full.get(id), Some(v), "{id} differs with the studies on");
    }
    // The campaign seed is part of every name.
    let mut other = campaign(&scenes, &users_a, 2, true);
    other.seed = 8;
    let other = identities(&other);
    assert!(other.keys().all(|id| !full.contains_key(id)));
}

#[test]
fn the_blenders_of_one_episode_share_its_seed_and_start() {
    let c = campaign(&["wall_right"], &["cooperative"], 2, true);
    let all: Vec<_> = c
        .episodes()
        .into_iter()
        .chain(c.judging_candidates())
        .collect();
    let mut groups: BTreeMap<(String, String, usize, usize), Vec<_>> = BTreeMap::new();
    for e in &all {
        let family = match e.set {
            Set::Tune(..) => "tune".to_string(),
            Set::Judge(..) => "judge".to_string(),
            s => s.name().to_string(),
        };
        // C1's two seeds of one start are two episodes: tell them apart by seed.
        let rep = if e.set == Set::C1 {
            e.spec.seed as usize
        } else {
            0
        };
        groups
            .entry((family, e.spec.user.name(), e.spec.start_index, rep))
            .or_default()
            .push(e);
    }
    let mut shared = 0;
    for (key, es) in &groups {
        let blends: std::collections::BTreeSet<_> =
            es.iter().map(|e| e.spec.blend.name()).collect();
        if blends.len() > 1 {
            shared += 1;
        }
        assert!(
            es.iter()
                .all(|e| e.spec.seed == es[0].spec.seed && e.spec.start == es[0].spec.start),
            "{key:?}: the blenders of one episode drive different episodes"
        );
    }
    // Main (variance, distance; two starts), tuning (three blenders, two σ multipliers) and
    // judging, per stress user.
    assert_eq!(shared, 2 + 2 * STRESS_USERS.len());
    // Main, C1 and the product line start from the same places; C1's two seeds differ.
    let start_of = |set: Set| {
        all.iter()
            .find(|e| e.set == set && e.spec.start_index == 0)
            .map(|e| e.spec.start)
            .unwrap()
    };
    assert_eq!(start_of(Set::Main), start_of(Set::C1));
    assert_eq!(start_of(Set::Main), start_of(Set::Product));
    let c1_seeds: std::collections::BTreeSet<u64> = all
        .iter()
        .filter(|e| e.set == Set::C1 && e.spec.start_index == 0)
        .map(|e| e.spec.seed)
        .collect();
    assert_eq!(c1_seeds.len(), 2 * STRESS_USERS.len());
}

/// `metrics.csv`'s lines of a campaign's run, by episode id.
fn run_lines(c: &Campaign) -> BTreeMap<String, String> {
    let rows = report::all_rows(&c.run(&|| {}));
    let text = String::from_utf8(report::metrics_csv(&rows).unwrap()).unwrap();
    let lines: BTreeMap<String, String> = text
        .lines()
        .skip(1)
        .map(|l| (l.split(',').next().unwrap().to_string(), l.to_string()))
        .collect();
    assert_eq!(lines.len(), rows.len());
    lines
}

#[test]
fn the_same_episodes_give_identical_rows_in_any_order_and_alone() {
    let users = ["cooperative", "hard-left@exit"];
    let ab = run_lines(&campaign(&["wall_left", "hallway"], &users, 1, false));
    let ba = run_lines(&campaign(&["hallway", "wall_left"], &users[..], 1, false));
    assert_eq!(ab.len(), 2 * 2 * 2);
    assert_eq!(ab, ba, "the rows depend on the scenes' order");
    let alone = run_lines(&campaign(&["hallway"], &["hard-left@exit"], 1, false));
    assert_eq!(alone.len(), 2);
    for (id, line) in &alone {
        assert_eq!(ab.get(id), Some(line), "hallway alone gives another row");
    }
}

#[test]
fn the_report_lists_failing_episodes_with_the_command_that_reruns_them() {
    let row = |id: &str, collisions_assisted: usize, error: &str| EpisodeMetrics {
        episode: id.into(),
        set: "c1".into(),
        scene: "wall_right".into(),
        blend: "variance".into(),
        user: "hard-right@exit".into(),
        collisions: collisions_assisted,
        collisions_assisted,
        error: error.into(),
        ..EpisodeMetrics::empty()
    };
    let result = CampaignResult {
        main: vec![row("aaaaaaaaaaaa", 0, "")],
        studies: vec![
            Row {
                set: Set::C1,
                metrics: row("bbbbbbbbbbbb", 2, ""),
            },
            Row {
                set: Set::C1,
                metrics: row("cccccccccccc", 0, "the start pose is inside a wall"),
            },
        ],
        chosen: Vec::new(),
        main_guard: false,
        traces: Vec::new(),
        wall_seconds: 1.0,
        episodes: 3,
        sweep: None,
    };
    let cmd = "blendchair evaluate --seed 3";
    let text = report::render_with_rerun(&result, "t", &[], cmd);
    let section = &text[text.find("## Failing episodes").expect("the section")..];
    assert!(
        section.contains("`bbbbbbbbbbbb`")
            && section.contains("2 collisions while blending")
            && section.contains(&format!("`{cmd} --only bbbbbbbbbbbb`")),
        "{section}"
    );
    assert!(
        section.contains(&format!("`{cmd} --only cccccccccccc`")),
        "{section}"
    );
    assert!(!section.contains("aaaaaaaaaaaa"), "{section}");
}

fn blendchair(args: &[&str]) -> (i32, String, String) {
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

/// A small campaign with every set (45 episodes of 4 s).
const SMALL: [&str; 36] = [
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
    "1",
    "--judge-starts",
    "1",
    "--sigma-multipliers",
    "2",
    "--gains",
    "1",
    "--c1-starts",
    "1",
    "--c1-seeds",
    "1",
    "--product-starts",
    "0",
    "--curve-per-scene",
    "6",
    "--curve-subsets",
    "1",
    "--curve-users",
    "hard-left@exit",
    "--curve-starts",
    "1",
    "--doorway",
    "truth",
    "--timeout",
    "4",
    "--seed=5",
];

#[test]
fn evaluate_only_reruns_any_row_of_metrics_csv_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let out_s = out.to_str().unwrap();
    let mut args = vec!["evaluate"];
    args.extend(SMALL);
    args.extend(["--out", out_s]);
    let (code, _, err) = blendchair(&args);
    assert_eq!(code, 0, "{err}");
    let metrics = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    let mut lines = metrics.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("episode,set,"), "{header}");
    // One row of each set.
    let mut picked: BTreeMap<String, &str> = BTreeMap::new();
    for line in lines {
        let set = line.split(',').nth(1).unwrap().to_string();
        picked.entry(set).or_insert(line);
    }
    assert_eq!(picked.len(), 5, "{:?}", picked.keys());
    let frames = std::env::var("BLENDCHAIR_SKIP_GPU").as_deref() != Ok("1");
    for (set, line) in &picked {
        let id = line.split(',').next().unwrap();
        let log = dir.path().join(format!("{id}.csv"));
        let mut only = args.clone();
        only.extend(["--only", id, "--log", log.to_str().unwrap()]);
        // The main row also renders its frames (unless there is no GPU here).
        let with_frames = set == "main" && frames;
        if with_frames {
            only.push("--frames");
        }
        let (code, stdout, err) = blendchair(&only);
        assert_eq!(code, 0, "{set} {id}: {err}");
        assert_eq!(
            stdout,
            format!("{header}\n{line}\n"),
            "{set} {id}: another row than metrics.csv's"
        );
        let log = std::fs::read_to_string(&log).unwrap();
        assert!(log.lines().count() > 100, "{set}: a 4 s log has 400 ticks");
        if with_frames {
            let seq = out.join("frames").join(id);
            assert!(seq.join("0000.png").is_file(), "{err}");
        }
    }
    // The report names its failing episodes by id, each with its re-run command.
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Failing episodes"));
    let mut rdr = csv::Reader::from_path(out.join("metrics.csv")).unwrap();
    let h = rdr.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (assisted, error) = (col("collisions_assisted"), col("error"));
    for r in rdr.records() {
        let r = r.unwrap();
        if &r[assisted] != "0" || !r[error].is_empty() {
            assert!(report.contains(&format!("--only {}`", &r[0])), "{r:?}");
        }
    }
}

#[test]
fn an_unknown_id_exits_with_code_2_and_says_why() {
    let mut args = vec!["evaluate"];
    args.extend(SMALL);
    args.extend(["--only", "0123456789ab"]);
    let (code, stdout, err) = blendchair(&args);
    assert_eq!(code, 2, "{err}");
    assert!(stdout.is_empty(), "{stdout}");
    assert!(
        err.contains("--only") && err.contains("0123456789ab") && err.contains("metrics.csv"),
        "{err}"
    );
    // `--log` belongs to `--only`.
    let (code, _, err) = blendchair(&["evaluate", "--log", "x.csv"]);
    assert_eq!(code, 2, "{err}");
    // Two scenes of one name would share their episodes' names: refused before any runs.
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("copy.ron");
    std::fs::copy("scenes/hallway.ron", &copy).unwrap();
    let out = dir.path().join("out");
    let (code, _, err) = blendchair(&[
        "evaluate",
        "--scenes",
        "scenes/hallway.ron",
        copy.to_str().unwrap(),
        "--sweep-starts",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("listed twice") && err.contains("hallway"),
        "{err}"
    );
    assert!(!out.exists(), "refused before the output was made");
}
