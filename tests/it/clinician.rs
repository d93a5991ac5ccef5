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
