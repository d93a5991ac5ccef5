//! Issue 14: the clinician's loop in the library's live session — keep a demonstration, the
//! model retrains in the background and is swapped into the running simulation; undo takes
//! it back out; a failed fit keeps the model.

use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use blendchair::input::keyboard::Key;
use blendchair::input::live::Action;
use blendchair::learning::demo::{self, Demo};
use blendchair::learning::gmm::EmParams;
use blendchair::learning::load_model;
use blendchair::learning::model::ModelFile;
use blendchair::live::{LiveSession, RecorderState, RetrainOptions, SessionOptions};
use blendchair::scene::Scene;
use blendchair::sim::SimConfig;

const MODEL: &str = "assets/model.json";
/// A query the variance blender asks near a wall.
const QUERY: [f32; 4] = [0.4, 1.5, 1.2, 0.3];
/// Long enough for a fit of a few demonstrations in a debug build on a loaded machine.
const PATIENCE: Duration = Duration::from_secs(240);

/// A few shipped demonstrations of two scenes (so the held-out score has two folds).
fn base() -> Vec<Demo> {
    ["hallway_00", "hallway_01", "wall_left_00", "wall_left_01"]
        .iter()
        .map(|n| demo::load_demo(format!("assets/demos/{n}.csv")).unwrap())
        .collect()
}

fn session(dir: &Path, base: Vec<Demo>) -> LiveSession {
    let scene = Arc::new(Scene::load("scenes/wall_left.ron").unwrap());
    let mut config = SimConfig::default();
    config.assist.mode = blendchair::blend::BlendMode::Variance;
    config.assist.model = Some(Arc::new(load_model(MODEL, None).unwrap()));
    let model = config.assist.model.clone().unwrap();
    LiveSession::new(
        scene,
        config,
        SessionOptions {
            record_dir: Some(dir.to_path_buf()),
            retrain: Some(RetrainOptions {
                base,
                form: model.form(),
                components: model.k(),
                em: EmParams {
                    restarts: 4,
                    ..EmParams::default()
                },
                model_out: Some(dir.join("model.json")),
                initial_file: Some(ModelFile::load(MODEL).unwrap()),
            }),
            ..SessionOptions::default()
        },
    )
    .unwrap()
}

/// Feeds `seconds` of wall time in 60 Hz frames.
fn frames_for(s: &mut LiveSession, seconds: f64) {
    for _ in 0..(seconds * 60.0).round() as usize {
        s.advance(Duration::from_nanos(16_666_667));
    }
}

/// Records `seconds` of forward driving with a weave, then ends the recording.
fn record(s: &mut LiveSession, seconds: f64) {
    s.key(Key::ArrowUp, true, false).unwrap();
    s.handle(Action::ToggleRecord).unwrap();
    assert_eq!(s.recorder_state(), RecorderState::Recording);
    let third = seconds / 3.0;
    frames_for(s, third);
    s.key(Key::A, true, false).unwrap();
    frames_for(s, third);
    s.key(Key::A, false, false).unwrap();
    s.key(Key::D, true, false).unwrap();
    frames_for(s, third);
    s.key(Key::D, false, false).unwrap();
    s.key(Key::ArrowUp, false, false).unwrap();
    s.handle(Action::ToggleRecord).unwrap();
    assert_eq!(s.recorder_state(), RecorderState::AwaitingDecision);
}

fn sigma(s: &LiveSession) -> [f32; 2] {
    s.sim().variance_model().expect("a model").sigma(QUERY)
}

#[test]
fn keeping_a_demonstration_retrains_swaps_the_model_in_and_undo_takes_it_out() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = session(dir.path(), base());
    let before = sigma(&s);
    let started = s.sim().variance_model().unwrap().clone();
    assert!(
        s.hud_lines().iter().any(|l| l.starts_with("MODEL v1")),
        "{:?}",
        s.hud_lines()
    );
    record(&mut s, 3.0);
    s.handle(Action::Keep).unwrap();
    assert!(
        s.message().contains("retraining on 5 demonstrations"),
        "{}",
        s.message()
    );
    assert!(s.retrainer().unwrap().busy());
    assert!(s.hud_lines().iter().any(|l| l.contains("retraining…")));
    // The chair keeps driving while the fit runs; the model in use is still the first.
    frames_for(&mut s, 0.2);
    if s.retrainer().unwrap().busy() {
        assert!(Arc::ptr_eq(s.sim().variance_model().unwrap(), &started));
        assert!(s.wait_for_retrain(PATIENCE), "{}", s.message());
    }
    assert_eq!(s.message(), "model v2 in use");
    let v2 = s.retrainer().unwrap().current().clone();
    assert_eq!(v2.version, 2);
    assert_eq!(v2.demos_per_scene.get("wall_left"), Some(&3));
    assert_eq!(v2.demos_per_scene.get("hallway"), Some(&2));
    assert!(v2.held_out.is_some_and(f64::is_finite));
    // The running simulation and the model file hold the new model.
    assert!(Arc::ptr_eq(s.sim().variance_model().unwrap(), &v2.model));
    let after = sigma(&s);
    assert_ne!(after, before, "σ at {QUERY:?}");
    let on_disk = load_model(dir.path().join("model.json"), None).unwrap();
    assert_eq!(on_disk.sigma(QUERY), after);
    let hud = s.hud_lines().join("\n");
    assert!(
        hud.contains("MODEL v2") && hud.contains("wall_left 3") && hud.contains("held-out"),
        "{hud}"
    );
    // A reset keeps the new model.
    s.handle(Action::Reset).unwrap();
    assert_eq!(sigma(&s), after);

    // Delete with nothing to decide undoes the last kept demonstration.
    s.handle(Action::Discard).unwrap();
    assert!(
        s.message().starts_with("undid human_wall_left_001"),
        "{}",
        s.message()
    );
    assert_eq!(s.retrainer().unwrap().current().version, 1);
    assert_eq!(sigma(&s), before);
    assert!(
        dir.path()
            .join("discarded/human_wall_left_001.csv")
            .exists()
    );
    assert!(
        dir.path()
            .join("discarded/human_wall_left_001.json")
            .exists()
    );
    assert!(!dir.path().join("human_wall_left_001.csv").exists());
    let reverted = ModelFile::load(dir.path().join("model.json")).unwrap();
    assert_eq!(reverted, ModelFile::load(MODEL).unwrap());
    s.handle(Action::Discard).unwrap();
    assert_eq!(s.message(), "nothing kept to undo");
}

#[test]
fn a_retrain_that_cannot_be_saved_keeps_the_model_and_says_why() {
    // The model file's place is taken by a directory: the fit succeeds, the save fails, and
    // the session keeps driving on the model it had (nothing half-written is used).
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("model.json")).unwrap();
    let mut s = session(dir.path(), base());
    let before = sigma(&s);
    record(&mut s, 1.5);
    s.handle(Action::Keep).unwrap();
    if s.retrainer().unwrap().busy() {
        s.wait_for_retrain(PATIENCE);
    }
    assert!(
        s.message().contains("cannot write") && s.message().contains("the model is unchanged"),
        "{}",
        s.message()
    );
    assert_eq!(s.retrainer().unwrap().current().version, 1);
    assert_eq!(sigma(&s), before);
}

#[test]
fn pause_stops_the_clock_and_next_previous_cycle_the_scene_set() {
    let load = |n: &str| Arc::new(Scene::load(format!("scenes/{n}.ron")).unwrap());
    let set = vec![load("hallway"), load("open_doorway"), load("wall_left")];
    let dir = tempfile::tempdir().unwrap();
    let mut s = LiveSession::new(
        load("open_doorway"),
        SimConfig::default(),
        SessionOptions {
            record_dir: Some(dir.path().to_path_buf()),
            scenes: set,
            ..SessionOptions::default()
        },
    )
    .unwrap();
    assert_eq!(s.scene_set().1, 1);
    frames_for(&mut s, 0.5);
    let t = s.sim().time();
    s.key(Key::P, true, false).unwrap();
    assert!(s.paused() && s.hud_lines()[0].contains("PAUSED"));
    frames_for(&mut s, 0.5);
    assert_eq!(s.sim().time(), t, "no step while paused");
    s.handle(Action::TogglePause).unwrap();
    frames_for(&mut s, 0.5);
    assert!(s.sim().time() > t);
    // A recording in progress ends and awaits its decision when the scene changes.
    s.handle(Action::ToggleRecord).unwrap();
    frames_for(&mut s, 0.3);
    s.key(Key::PageDown, true, false).unwrap();
    assert_eq!(s.scene().name(), "wall_left");
    assert_eq!(s.sim().scene().name(), "wall_left");
    assert_eq!(s.sim().time(), 0.0, "from the new scene's start");
    assert_eq!(s.recorder_state(), RecorderState::AwaitingDecision);
    assert!(
        s.message().starts_with("scene wall_left (3/3)"),
        "{}",
        s.message()
    );
    s.handle(Action::Keep).unwrap();
    // Next wraps to the first, previous goes back.
    s.handle(Action::NextScene).unwrap();
    assert_eq!(s.scene().name(), "hallway");
    s.key(Key::PageUp, true, false).unwrap();
    assert_eq!(s.scene().name(), "wall_left");
    // The kept demonstration is of the scene it was recorded in.
    let demos = demo::load_demo_dir(dir.path()).unwrap();
    assert_eq!(demos[0].meta.scene, "open_doorway");
}

// ---- Guided recording, replay (issue 14, items 3 and 4) ----

use blendchair::geom::Pose2;
use blendchair::learning::demo::{DemoSource, InputDevice, SpeedClass};
use blendchair::live::{GuideParams, ReplaySource};

fn load(n: &str) -> Arc<Scene> {
    Arc::new(Scene::load(format!("scenes/{n}.ron")).unwrap())
}

/// A guided session (no retraining) over hallway, open_doorway and wall_left, on `start`.
fn guided(dir: &Path, start: &str, per_scene: usize) -> LiveSession {
    LiveSession::new(
        load(start),
        SimConfig::default(),
        SessionOptions {
            record_dir: Some(dir.to_path_buf()),
            scenes: vec![load("hallway"), load("open_doorway"), load("wall_left")],
            guide: Some(GuideParams {
                per_scene,
                ..GuideParams::default()
            }),
            notes: "guided test".into(),
            ..SessionOptions::default()
        },
    )
    .unwrap()
}

fn guide_line(s: &LiveSession) -> String {
    s.hud_lines()
        .into_iter()
        .find(|l| l.starts_with("GUIDE"))
        .unwrap_or_else(|| panic!("no guide line in {:?}", s.hud_lines()))
}

/// Records half a second forward and stops; returns the pose at the stop.
fn record_briefly(s: &mut LiveSession) -> Pose2 {
    s.key(Key::ArrowUp, true, false).unwrap();
    s.handle(Action::ToggleRecord).unwrap();
    assert_eq!(
        s.recorder_state(),
        RecorderState::Recording,
        "{}",
        s.message()
    );
    frames_for(s, 0.5);
    s.key(Key::ArrowUp, false, false).unwrap();
    let stop = s.sim().pose();
    s.handle(Action::ToggleRecord).unwrap();
    assert_eq!(s.recorder_state(), RecorderState::AwaitingDecision);
    stop
}

/// A sidecar as written before the `device` and `complete` fields existed.
fn write_old_demo(dir: &Path, name: &str, scene: &str, class: &str) {
    std::fs::copy(
        "assets/demos/wall_left_00.csv",
        dir.join(format!("{name}.csv")),
    )
    .unwrap();
    std::fs::write(
        dir.join(format!("{name}.json")),
        format!(
            r#"{{"format_version": 1, "scene": "{scene}", "start": {{"x": 0.0, "y": 0.3, "theta": 1.5708}},
               "exit": null, "speed_class": "{class}", "seed": null, "source": "human", "notes": ""}}"#
        ),
    )
    .unwrap();
}

#[test]
fn guided_recording_counts_labels_the_sidecar_and_moves_to_the_next_scene() {
    let dir = tempfile::tempdir().unwrap();
    // Already there: an old-format wall_left slow demonstration (counts), a hallway moderate
    // one that was undone into discarded/ (does not count) and a mixed one (counts nowhere).
    write_old_demo(dir.path(), "old_wall_left", "wall_left", "slow");
    let old = demo::load_demo(dir.path().join("old_wall_left.csv")).unwrap();
    assert_eq!(
        old.meta.device, None,
        "an old sidecar loads without a device"
    );
    assert!(old.meta.complete);
    std::fs::create_dir(dir.path().join("discarded")).unwrap();
    write_old_demo(
        &dir.path().join("discarded"),
        "undone",
        "hallway",
        "moderate",
    );
    write_old_demo(dir.path(), "mixed_hallway", "hallway", "mixed");

    let mut s = guided(dir.path(), "wall_left", 2);
    assert_eq!(guide_line(&s), "GUIDE next: wall_left, moderate, 2 of 2");

    // A discarded recording does not count.
    record_briefly(&mut s);
    s.handle(Action::Discard).unwrap();
    assert_eq!(guide_line(&s), "GUIDE next: wall_left, moderate, 2 of 2");

    // The kept one is labelled with what the guide asked for, and completes wall_left: the
    // session moves on to the first scene after it (wrapping) that needs demonstrations.
    let stop = record_briefly(&mut s);
    assert!(s.message().contains("rows"), "{}", s.message());
    s.handle(Action::Keep).unwrap();
    assert!(
        s.message()
            .contains("wall_left done (2 of 2); now hallway, slow"),
        "{}",
        s.message()
    );
    assert_eq!(s.scene().name(), "hallway");
    assert_eq!(s.sim().time(), 0.0);
    assert_eq!(guide_line(&s), "GUIDE next: hallway, slow, 1 of 2");
    let kept = demo::load_demo(&s.kept()[0]).unwrap();
    assert_eq!(kept.name, "human_wall_left_001");
    assert_eq!(kept.meta.scene, "wall_left");
    assert_eq!(kept.meta.speed_class, SpeedClass::Moderate);
    assert_eq!(kept.meta.device, Some(InputDevice::Keyboard));
    assert_eq!(kept.meta.source, DemoSource::Human);
    assert_eq!(kept.meta.notes, "guided test");
    assert_eq!(
        kept.meta.exit,
        Some(stop),
        "the exit is where the chair stopped"
    );
    assert!(stop.y > kept.meta.start.y + 0.1, "it drove: {stop:?}");

    // Next-target order within a scene: slow, then moderate; a pad drives the second.
    record_briefly(&mut s);
    s.handle(Action::Keep).unwrap();
    assert_eq!(guide_line(&s), "GUIDE next: hallway, moderate, 2 of 2");
    s.set_pad(true, (0.5, 0.0));
    record_briefly(&mut s);
    s.handle(Action::Keep).unwrap();
    assert_eq!(s.scene().name(), "open_doorway");
    assert_eq!(guide_line(&s), "GUIDE next: open_doorway, slow, 1 of 2");
    let hallway: Vec<_> = s.kept()[1..]
        .iter()
        .map(|p| demo::load_demo(p).unwrap().meta)
        .collect();
    assert_eq!(
        hallway
            .iter()
            .map(|m| (m.speed_class, m.device))
            .collect::<Vec<_>>(),
        [
            (SpeedClass::Slow, Some(InputDevice::Keyboard)),
            (SpeedClass::Moderate, Some(InputDevice::Gamepad))
        ]
    );

    // The keyboard, then a pad that connects midway: both drove it.
    s.set_pad(false, (0.0, 0.0));
    s.key(Key::ArrowUp, true, false).unwrap();
    s.handle(Action::ToggleRecord).unwrap();
    frames_for(&mut s, 0.3);
    s.set_pad(true, (0.4, 0.0));
    frames_for(&mut s, 0.3);
    s.handle(Action::ToggleRecord).unwrap();
    s.handle(Action::Keep).unwrap();
    assert_eq!(
        demo::load_demo(s.kept().last().unwrap())
            .unwrap()
            .meta
            .device,
        Some(InputDevice::Mixed)
    );
    record_briefly(&mut s);
    s.handle(Action::Keep).unwrap();
    assert!(
        s.message()
            .ends_with("open_doorway done (2 of 2); protocol complete"),
        "{}",
        s.message()
    );
    assert_eq!(guide_line(&s), "GUIDE protocol complete (3 scenes × 2)");
    // Past the targets a recording is labelled mixed.
    record_briefly(&mut s);
    s.handle(Action::Keep).unwrap();
    assert_eq!(
        demo::load_demo(s.kept().last().unwrap())
            .unwrap()
            .meta
            .speed_class,
        SpeedClass::Mixed
    );

    // A later session counts what is on disk.
    let s2 = guided(dir.path(), "hallway", 3);
    assert_eq!(guide_line(&s2), "GUIDE next: hallway, slow, 3 of 3");
}

/// One physics step of wall time (10 ms at the default 100 Hz).
const STEP: Duration = Duration::from_millis(10);

#[test]
fn replaying_a_kept_demonstration_re_drives_its_trajectory() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = LiveSession::new(
        load("wall_left"),
        SimConfig::default(),
        SessionOptions {
            record_dir: Some(dir.path().to_path_buf()),
            ..SessionOptions::default()
        },
    )
    .unwrap();
    s.handle(Action::ReplayLast).unwrap();
    assert!(
        s.message().starts_with("nothing kept to replay"),
        "{}",
        s.message()
    );
    // Drive off the scene's start and come to rest, then record from there (at a simulation
    // time that is not on a control tick): forward, a left and a right weave.
    s.key(Key::ArrowUp, true, false).unwrap();
    s.key(Key::A, true, false).unwrap();
    frames_for(&mut s, 0.8);
    s.key(Key::ArrowUp, false, false).unwrap();
    s.key(Key::A, false, false).unwrap();
    frames_for(&mut s, 1.27);
    assert_eq!(s.sim().velocity().v, 0.0, "at rest");
    assert_eq!(s.sim().velocity().omega, 0.0, "at rest");
    let recorded_from = s.sim().time();
    assert!((recorded_from * 20.0).fract() > 0.05, "{recorded_from}");
    record(&mut s, 3.0);
    s.handle(Action::Keep).unwrap();
    let demo = demo::load_demo(&s.kept()[0]).unwrap();
    // Drive elsewhere, then replay: a fresh simulation at the demonstration's start.
    s.key(Key::A, true, false).unwrap();
    frames_for(&mut s, 0.5);
    s.key(Key::A, false, false).unwrap();
    s.key(Key::L, true, false).unwrap();
    assert_eq!(
        s.message(),
        "replaying human_wall_left_001 (L ends the replay)"
    );
    assert!(matches!(s.replay(), Some(ReplaySource::Demo(_))));
    assert!(
        s.hud_lines()[0].starts_with("INPUT replay human_wall_left_001"),
        "{:?}",
        s.hud_lines()
    );
    assert_eq!(s.sim().time(), 0.0);
    assert_eq!(s.sim().pose(), demo.meta.start);
    let scene_start = load("wall_left").start;
    assert!(
        (demo.meta.start.x - scene_start.x).hypot(demo.meta.start.y - scene_start.y) > 0.2,
        "the demonstration starts off the scene's start: {:?}",
        demo.meta.start
    );
    // The keyboard does not drive a replay, and nothing is recorded from it.
    s.key(Key::D, true, false).unwrap();
    s.handle(Action::ToggleRecord).unwrap();
    assert_eq!(s.recorder_state(), RecorderState::Idle);
    assert!(s.message().starts_with("recording is off during a replay"));

    // Row i holds the pose after the tick that started at its time; the replay's row i is
    // at its time since the first row. Step by step, the replay is compared at each row.
    // Same scene, start (at rest) and commands, and the chair's motion without assistance
    // depends on nothing else (not on the sensor noise, whose stream is at another tick
    // here); the simulation is deterministic and f32 values survive the CSV exactly, so the
    // paths agree; 1 mm / 1 mrad only keeps the test from depending on bitwise equality.
    let t0 = demo.rows[0].t;
    let mut compared = 0;
    let mut worst: f32 = 0.0;
    for row in &demo.rows {
        let due = (row.t - t0) as f32 + 0.01;
        while s.sim().time() < due - 1e-4 {
            assert_eq!(s.advance(STEP), 1);
        }
        let p = s.sim().pose();
        let err = (p.x - row.x).hypot(p.y - row.y);
        worst = worst.max(err);
        assert!(
            err < 1e-3 && (p.theta - row.theta).abs() < 1e-3,
            "at t = {}: replay {p:?}, recorded {:?}",
            row.t,
            row.pose()
        );
        compared += 1;
    }
    assert_eq!(compared, demo.rows.len());
    assert!(compared > 50, "{compared} rows");
    let first = demo.rows[0].pose();
    let last = demo.rows.last().unwrap().pose();
    assert!(
        (last.x - first.x).hypot(last.y - first.y) > 1.0,
        "the demonstration drove somewhere: {first:?} → {last:?}"
    );
    assert!(
        demo.rows.iter().any(|r| r.omega_cmd > 0.0) && demo.rows.iter().any(|r| r.omega_cmd < 0.0)
    );
    eprintln!("replay: {compared} rows, worst position error {worst} m");

    // L again ends it: live input from the scene's start.
    s.key(Key::D, false, false).unwrap();
    s.key(Key::L, true, false).unwrap();
    assert!(s.replay().is_none());
    assert_eq!(s.message(), "replay ended: live input");
    assert!(s.hud_lines()[0].starts_with("INPUT keyboard"));
    assert_eq!(s.sim().time(), 0.0);
}

#[test]
fn a_replay_file_that_is_neither_a_demonstration_nor_a_log_is_refused_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let odd = dir.path().join("odd.csv");
    std::fs::write(&odd, "a,b\n1,2\n").unwrap();
    let e = ReplaySource::load(&odd).unwrap_err().to_string();
    assert!(
        e.contains("odd.csv") && e.contains("line 1 (header)") && e.contains("v_cmd"),
        "{e}"
    );
    // A demonstration without its sidecar, and one with a bad number.
    let lone = dir.path().join("lone.csv");
    std::fs::copy("assets/demos/hallway_00.csv", &lone).unwrap();
    let e = ReplaySource::load(&lone).unwrap_err().to_string();
    assert!(e.contains("lone.csv") && e.contains("sidecar"), "{e}");
    write_old_demo(dir.path(), "bad", "wall_left", "slow");
    let text = std::fs::read_to_string(dir.path().join("bad.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    lines[3] = lines[3].replacen(',', ",zz", 1);
    std::fs::write(dir.path().join("bad.csv"), lines.join("\n")).unwrap();
    let e = ReplaySource::load(&dir.path().join("bad.csv"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bad.csv") && e.contains("zz") && e.contains("line 4"),
        "{e}"
    );
    // A demonstration of a scene outside the set cannot start a session.
    write_old_demo(dir.path(), "elsewhere", "no_such_scene", "slow");
    let source = ReplaySource::load(&dir.path().join("elsewhere.csv")).unwrap();
    let e = LiveSession::new(
        load("hallway"),
        SimConfig::default(),
        SessionOptions {
            replay: Some(source),
            ..SessionOptions::default()
        },
    )
    .err()
    .expect("refused")
    .to_string();
    assert!(
        e.contains("elsewhere.json") && e.contains("no_such_scene") && e.contains("hallway"),
        "{e}"
    );
    // At the command line: exit code 2, naming the file, before any window opens.
    let (code, _, stderr) = crate::cli::blendchair(&[
        "drive",
        "--scene",
        "scenes/hallway.ron",
        "--blend",
        "user",
        "--replay",
        odd.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("odd.csv") && stderr.contains("header"),
        "{stderr}"
    );
}
