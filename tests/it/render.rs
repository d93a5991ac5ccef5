//! Issue 8: offscreen rendering with structural pixel checks on the software adapter, live
//! input's safety stop in a running simulation, and a live-recorded demonstration through
//! `train`. Issue 11: the headless [`LiveSession`] (record → keep/discard, reset, a lost pad
//! stops the chair, the catch-up clamp).
//!
//! The GPU tests (feature `render`) need an adapter (CI installs Mesa's software drivers).
//! Without one they fail with a message saying what to install, unless
//! `BLENDCHAIR_SKIP_GPU=1` is set. The window test needs the `live` feature and a display.

use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

#[cfg(feature = "render")]
use blendchair::geom::Pose2;
use blendchair::input::UserCommand;
use blendchair::input::keyboard::Key;
use blendchair::input::live::{Action, LiveCell, LiveInput, LiveParams, LiveSample, Source};
use blendchair::learning::demo::{DemoMeta, DemoSource, DemoWriter, SpeedClass};
use blendchair::live::{Flow, LiveSession, RecorderState, SessionOptions};
use blendchair::scene::Scene;
use blendchair::sim::{Sim, SimConfig};
#[cfg(feature = "render")]
use {
    blendchair::render::{Camera, FrameInput, OffscreenRenderer, RenderError, RgbaImage, Style},
    blendchair::scene::{Footprint, SolidKind},
    glam::{UVec2, Vec2},
};

/// An offscreen renderer, or `None` when there is no adapter and the skip is asked for.
#[cfg(feature = "render")]
fn renderer(w: u32, h: u32, style: Style) -> Option<OffscreenRenderer> {
    let gpu = match blendchair::render::Gpu::headless() {
        Ok(g) => g,
        Err(e @ RenderError::NoAdapter(_)) => {
            if std::env::var("BLENDCHAIR_SKIP_GPU").as_deref() == Ok("1") {
                eprintln!("skipping a GPU test (BLENDCHAIR_SKIP_GPU=1): {e}");
                return None;
            }
            panic!(
                "{e}\n(set BLENDCHAIR_SKIP_GPU=1 to skip the GPU tests on a machine without one)"
            );
        }
        Err(e) => panic!("{e}"),
    };
    Some(OffscreenRenderer::with_gpu(gpu, w, h, style).expect("an offscreen target"))
}

#[cfg(feature = "render")]
fn rgba8(c: [f32; 4]) -> [u8; 4] {
    c.map(|x| (x * 255.0).round() as u8)
}

#[cfg(feature = "render")]
/// Whether a pixel has a palette colour (within one step per channel: the GPU's float →
/// 8-bit conversion may round x.5 either way).
fn same(p: &[u8], c: [f32; 4]) -> bool {
    p.iter().zip(rgba8(c)).all(|(a, b)| a.abs_diff(b) <= 1)
}

#[cfg(feature = "render")]
macro_rules! assert_colour {
    ($pixel:expr, $colour:expr) => {
        assert_colour!($pixel, $colour, "")
    };
    ($pixel:expr, $colour:expr, $($msg:tt)*) => {{
        let p = $pixel;
        assert!(same(&p, $colour), "{:?} is not {:?}: {}", p, rgba8($colour), format!($($msg)*));
    }};
}

fn scene(name: &str) -> Arc<Scene> {
    Arc::new(Scene::load(format!("scenes/{name}.ron")).unwrap())
}

#[cfg(feature = "render")]
fn at(img: &RgbaImage, cam: &Camera, p: Vec2) -> [u8; 4] {
    let size = UVec2::new(img.width, img.height);
    let px = cam.world_to_pixel(p, size);
    img.pixel(px.x.floor() as u32, px.y.floor() as u32)
}

#[cfg(feature = "render")]
#[test]
fn render_walls_chair_and_background() {
    let style = Style {
        hud: false,
        ..Style::default()
    };
    let Some(mut r) = renderer(320, 240, style) else {
        return;
    };
    let scene = scene("open_doorway");
    let size = r.size();
    let cam = Camera::fit_scene(&scene, size);
    // The chair faces east (0°) at (0.5, 1.0): 1.05 m along x, 0.65 m along y.
    let pose = Pose2::new(0.5, 1.0, 0.0);
    let frame = FrameInput::from_scene(scene.clone(), Default::default(), pose);
    let img = r.render(&cam, &frame).unwrap();
    assert_eq!((img.width, img.height), (320, 240));
    let pal = style.palette;

    // Every wall's footprint centroid has the wall colour.
    let mut walls = 0;
    for s in scene.solids.iter().filter(|s| s.kind == SolidKind::Wall) {
        let Footprint::Polygon(pts) = &s.footprint else {
            continue;
        };
        let c = pts.iter().copied().sum::<Vec2>() / pts.len() as f32;
        // Only walls at least 3 px thick have an unambiguous interior pixel.
        let (lo, hi) = s.aabb();
        if (hi - lo).min_element() / cam.meters_per_pixel < 3.0 {
            continue;
        }
        assert_colour!(at(&img, &cam, c), pal.wall, "wall centre {c}");
        walls += 1;
    }
    assert!(walls >= 3, "only {walls} walls checked");

    // The chair is drawn where its pose is, with its heading: 0.4 m ahead and behind the
    // centre is chair, 0.45 m to the side (outside the 0.325 m half-width) is not, although
    // it would be for a chair facing north.
    assert_colour!(at(&img, &cam, pose.position()), pal.chair);
    assert_colour!(
        at(&img, &cam, pose.transform_point(Vec2::new(-0.4, 0.0))),
        pal.chair
    );
    assert_colour!(
        at(&img, &cam, pose.transform_point(Vec2::new(0.75, 0.0))),
        pal.background
    );
    assert_colour!(
        at(&img, &cam, pose.transform_point(Vec2::new(0.0, 0.45))),
        pal.background
    );
    assert_colour!(
        at(&img, &cam, pose.transform_point(Vec2::new(0.0, -0.45))),
        pal.background
    );
    // The front mark sits in the forward half.
    assert_colour!(
        at(&img, &cam, pose.transform_point(Vec2::new(0.42, 0.0))),
        pal.chair_front
    );

    // Background elsewhere: the far corners of the frame and open floor in the room.
    assert_colour!(img.pixel(0, 0), pal.background);
    assert_colour!(img.pixel(319, 239), pal.background);
    assert_colour!(at(&img, &cam, Vec2::new(-1.5, 0.5)), pal.background);

    // Most pixels are background, and the chair covers about its area.
    let count = |c: [f32; 4]| img.pixels.chunks(4).filter(|p| same(p, c)).count();
    let chair_px = count(pal.chair) as f32;
    let area_px = 1.05 * 0.65 / cam.meters_per_pixel.powi(2);
    assert!(
        chair_px > 0.75 * area_px && chair_px < area_px,
        "{chair_px} vs {area_px}"
    );
    assert!(count(pal.background) > img.pixels.len() / 8);
}

#[cfg(feature = "render")]
#[test]
fn render_a_running_sim_shows_what_was_sensed() {
    let Some(mut r) = renderer(320, 240, Style::default()) else {
        return;
    };
    let scene = scene("wall_right");
    let user = blendchair::input::UserSpec::parse("straight", None, None, None)
        .unwrap()
        .build()
        .unwrap();
    let mut sim = Sim::new(scene.clone(), SimConfig::default(), user).unwrap();
    sim.run_for(0.5);
    let mut frame = FrameInput::from_sim(&sim);
    frame.hud.recording = true;
    let cam = Camera::fit_scene(&scene, r.size());
    let img = r.render(&cam, &frame).unwrap();
    let pal = Style::default().palette;
    let count = |c: [f32; 4]| img.pixels.chunks(4).filter(|p| same(p, c)).count();
    assert!(count(pal.cloud) > 50, "depth points: {}", count(pal.cloud));
    assert!(count(pal.free) > 100, "free cells: {}", count(pal.free));
    assert!(count(pal.user_arrow) > 10, "the user-command arrow");
    // The REC indicator: a red block in the top-right corner.
    let rec = (220..320)
        .flat_map(|x| (0..30).map(move |y| (x, y)))
        .filter(|&(x, y)| same(&img.pixel(x, y), pal.rec))
        .count();
    assert!(rec > 50, "REC pixels: {rec}");
    // The HUD panel darkens the top-left corner.
    assert!(img.pixel(1, 1)[0] < 100);
    let out = tempfile::tempdir().unwrap();
    let path = out.path().join("frame.png");
    img.write_png(&path).unwrap();
    assert!(std::fs::metadata(&path).unwrap().len() > 1000);
}

fn live_sim(cell: &LiveCell, config: SimConfig) -> Sim {
    let user = Box::new(LiveInput::new(cell.clone(), LiveParams::default()));
    Sim::new(scene("open_doorway"), config, user).unwrap()
}

/// Steps until time `t`, refreshing the live sample each tick when `fresh`.
fn drive_until(sim: &mut Sim, cell: &LiveCell, cmd: UserCommand, fresh: bool, t: f32) {
    while sim.time() < t - 1e-4 {
        if fresh {
            cell.set(LiveSample {
                command: cmd,
                stamp: sim.time(),
            });
        }
        sim.step();
    }
}

#[test]
fn live_input_stale_or_disconnected_stops_within_a_control_tick() {
    let cell = LiveCell::new();
    let mut sim = live_sim(&cell, SimConfig::default());
    let go = UserCommand::drive(0.6, 0.0);
    drive_until(&mut sim, &cell, go, true, 1.0);
    assert!(
        sim.drive_command().v > 0.5,
        "driving: {:?}",
        sim.drive_command()
    );
    let last = cell.get().stamp;
    // The input stops: up to 0.5 s later the chair still drives on the last command…
    drive_until(&mut sim, &cell, go, false, last + 0.5 - 0.01);
    assert!(sim.drive_command().v > 0.5);
    // …and within one control tick (0.05 s) after the sample turns stale, it is told to stop.
    drive_until(&mut sim, &cell, go, false, last + 0.5 + 0.05 + 0.011);
    assert_eq!(sim.drive_command().v, 0.0);
    assert!(!sim.user_command().connected);
    // Reconnecting (a fresh sample) resumes.
    let t = sim.time() + 0.06;
    drive_until(&mut sim, &cell, go, true, t);
    assert!(sim.drive_command().v > 0.5);
    // A disconnect stops the chair at the next control tick, and the chair comes to rest.
    cell.set(LiveSample {
        command: UserCommand {
            connected: false,
            ..go
        },
        stamp: sim.time(),
    });
    let t0 = sim.time();
    drive_until(&mut sim, &cell, go, false, t0 + 0.051);
    assert_eq!(sim.drive_command().v, 0.0);
    sim.run_for(0.6);
    assert!(
        sim.velocity().v.abs() < 1e-3,
        "stopped: {:?}",
        sim.velocity()
    );
}

#[test]
fn a_live_recorded_demonstration_trains() {
    let dir = tempfile::tempdir().unwrap();
    let cell = LiveCell::new();
    let mut sim = live_sim(&cell, SimConfig::default());
    let scene = sim.scene();
    let path = dir.path().join("human_open_doorway_001.csv");
    let meta = DemoMeta::new(
        scene.name(),
        sim.pose(),
        SpeedClass::Mixed,
        DemoSource::Human,
    );
    sim.start_recording(DemoWriter::create(&path, &meta).unwrap());
    // Forward, then a gentle left and right weave, as a person would drive.
    for (i, omega) in [0.0, 0.3, -0.3, 0.0].into_iter().enumerate() {
        drive_until(
            &mut sim,
            &cell,
            UserCommand::drive(0.5, omega),
            true,
            0.6 * (i + 1) as f32,
        );
    }
    let (writer, err) = sim.stop_recording();
    assert!(err.is_none());
    let rows = writer.unwrap().finish().unwrap();
    // 2.4 s at the 20 Hz control rate.
    assert!((47..=49).contains(&rows), "{rows} rows");
    let demos = blendchair::learning::demo::load_demo_dir(dir.path()).unwrap();
    assert_eq!(demos.len(), 1);
    assert_eq!(demos[0].meta.source, DemoSource::Human);
    assert_trains_from_one_demo(dir.path(), rows);
}

/// A frame-rate cap that is not a rate is refused before any window opens: exit code 2 and
/// the option named.
#[test]
fn drive_refuses_a_frame_rate_cap_that_is_not_a_rate() {
    for bad in ["0", "0.5", "nan", "inf", "1001", "fast"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_blendchair"))
            .args([
                "drive",
                "--scene",
                "scenes/open_doorway.ron",
                "--max-fps",
                bad,
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert!(
            err.contains("--max-fps") && err.contains("frames per second"),
            "{bad}: {err}"
        );
    }
}

/// The live window under a display (CI: `xvfb-run -a cargo test --test it render::window -- --ignored`).
#[cfg(feature = "live")]
#[test]
#[ignore = "needs a display: run under xvfb-run"]
fn window_opens_for_a_few_frames() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_blendchair"))
        .args([
            "drive",
            "--scene",
            "scenes/open_doorway.ron",
            "--blend",
            "user",
            "--frames",
            "20",
            "--width",
            "320",
            "--height",
            "240",
        ])
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{text}");
    assert!(text.contains("20 frames"), "{text}");
}

/// A live session on the open doorway, recording into `record` when given.
fn session(record: Option<&Path>) -> LiveSession {
    LiveSession::new(
        scene("open_doorway"),
        SimConfig::default(),
        SessionOptions {
            record_dir: record.map(Path::to_path_buf),
            ..SessionOptions::default()
        },
    )
    .unwrap()
}

/// Feeds `seconds` of wall time to the session in 60 Hz frames.
fn frames_for(s: &mut LiveSession, seconds: f64) {
    let frame = Duration::from_nanos(16_666_667);
    for _ in 0..(seconds * 60.0).round() as usize {
        s.advance(frame);
    }
}

/// Presses (and releases) a key that acts.
fn press(s: &mut LiveSession, key: Key) -> Flow {
    let flow = s.key(key, true, false).unwrap();
    s.key(key, false, false).unwrap();
    flow
}

#[test]
fn live_session_records_and_keeps_a_demonstration_that_trains() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = session(Some(dir.path()));
    assert_eq!(s.recorder_state(), RecorderState::Idle);
    s.key(Key::ArrowUp, true, false).unwrap();
    assert_eq!(press(&mut s, Key::R), Flow::Continue);
    assert_eq!(s.recorder_state(), RecorderState::Recording);
    assert_eq!(s.message(), "recording human_open_doorway_001.csv");
    // Forward, then a gentle left and right weave, as a person would drive.
    frames_for(&mut s, 0.6);
    s.key(Key::A, true, false).unwrap();
    frames_for(&mut s, 0.6);
    s.key(Key::A, false, false).unwrap();
    s.key(Key::D, true, false).unwrap();
    frames_for(&mut s, 0.6);
    s.key(Key::D, false, false).unwrap();
    frames_for(&mut s, 0.6);
    assert!(s.sim().recording().is_some());
    press(&mut s, Key::R);
    assert_eq!(s.recorder_state(), RecorderState::AwaitingDecision);
    assert!(
        s.message().contains("rows: enter/K/square keeps"),
        "{}",
        s.message()
    );
    // A new recording waits for the decision.
    s.handle(Action::ToggleRecord).unwrap();
    assert_eq!(s.recorder_state(), RecorderState::AwaitingDecision);
    press(&mut s, Key::Enter);
    assert_eq!(s.recorder_state(), RecorderState::Idle);
    assert!(
        s.message().starts_with("kept human_open_doorway_001.csv"),
        "{}",
        s.message()
    );
    assert_eq!(s.finish(), None, "nothing left open");
    let demos = blendchair::learning::demo::load_demo_dir(dir.path()).unwrap();
    assert_eq!(demos.len(), 1);
    assert_eq!(demos[0].meta.source, DemoSource::Human);
    // 2.4 s at the 20 Hz control rate.
    let rows = demos[0].rows.len();
    assert!((46..=50).contains(&rows), "{rows} rows");
    assert_trains_from_one_demo(dir.path(), rows);
}

#[test]
fn live_session_discard_leaves_no_file_and_exit_keeps_an_open_one() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = session(Some(dir.path()));
    s.key(Key::W, true, false).unwrap();
    s.handle(Action::ToggleRecord).unwrap();
    frames_for(&mut s, 0.5);
    s.handle(Action::ToggleRecord).unwrap();
    let files = || std::fs::read_dir(dir.path()).unwrap().count();
    assert_eq!(files(), 2, "the CSV and its sidecar, awaiting the decision");
    press(&mut s, Key::Delete);
    assert_eq!(s.recorder_state(), RecorderState::Idle);
    assert_eq!(s.message(), "discarded human_open_doorway_001.csv");
    assert_eq!(files(), 0);
    // Keep or discard with nothing pending changes nothing.
    s.handle(Action::Keep).unwrap();
    assert_eq!(s.message(), "discarded human_open_doorway_001.csv");
    // A recording still open at the end is kept.
    s.handle(Action::ToggleRecord).unwrap();
    frames_for(&mut s, 0.5);
    let m = s.finish().unwrap();
    assert!(m.starts_with("kept the open demonstration"), "{m}");
    assert_eq!(
        blendchair::learning::demo::load_demo_dir(dir.path())
            .unwrap()
            .len(),
        1
    );
    // Without a directory, recording is refused.
    let mut s = session(None);
    s.handle(Action::ToggleRecord).unwrap();
    assert_eq!(s.message(), "recording needs --record DIR");
    assert_eq!(s.recorder_state(), RecorderState::Idle);
}

#[test]
fn live_session_reset_returns_to_the_start() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = session(Some(dir.path()));
    let start = s.scene().start;
    s.key(Key::ArrowUp, true, false).unwrap();
    press(&mut s, Key::Space);
    assert!(s.assist_requested());
    s.handle(Action::ToggleRecord).unwrap();
    frames_for(&mut s, 1.0);
    assert!(s.sim().time() > 0.9);
    assert!((s.sim().pose().position() - start.position()).length() > 0.1);
    // Backspace resets: a fresh simulation, keys released, assistance request off; the
    // recording in progress ends and awaits keep/discard.
    assert_eq!(press(&mut s, Key::Backspace), Flow::Continue);
    assert_eq!(s.sim().time(), 0.0);
    assert_eq!(s.sim().pose(), start);
    assert!(!s.assist_requested());
    assert_eq!(s.recorder_state(), RecorderState::AwaitingDecision);
    frames_for(&mut s, 0.5);
    assert!((s.sim().pose().position() - start.position()).length() < 1e-4);
    s.handle(Action::Discard).unwrap();
    s.handle(Action::Reset).unwrap();
    assert_eq!(s.message(), "reset to the start");
}

#[test]
fn live_session_lost_pad_stops_the_chair() {
    let mut s = session(None);
    s.set_pad(true, (0.8, 0.0));
    frames_for(&mut s, 1.0);
    assert_eq!(s.source(), Source::Gamepad);
    assert!(s.sim().velocity().v > 0.5, "{:?}", s.sim().velocity());
    s.set_pad(false, (0.0, 0.0));
    assert_eq!(s.source(), Source::Lost);
    assert_eq!(
        s.hud_lines()[0],
        "INPUT gamepad lost: stopped  ASSIST REQUEST off"
    );
    frames_for(&mut s, 1.0);
    assert!(!s.sim().user_command().connected);
    assert!(
        s.sim().velocity().v.abs() < 1e-3,
        "{:?}",
        s.sim().velocity()
    );
    // A drive key hands over to the keyboard.
    s.key(Key::ArrowUp, true, false).unwrap();
    assert_eq!(s.source(), Source::Keyboard);
    frames_for(&mut s, 1.0);
    assert!(s.sim().user_command().connected);
    assert!(s.sim().velocity().v > 0.3, "{:?}", s.sim().velocity());
}

#[test]
fn live_session_catch_up_is_clamped_and_quit_asked() {
    let mut s = session(None);
    assert_eq!(s.advance(Duration::ZERO), 0);
    assert_eq!(
        s.advance(Duration::from_secs(5)),
        25,
        "at most 0.25 s of 10 ms steps"
    );
    assert!((s.sim().time() - 0.25).abs() < 1e-4, "{}", s.sim().time());
    assert_eq!(s.sim().ticks(), 25);
    // Auto-repeat does not toggle; Esc asks to quit.
    s.key(Key::Space, true, false).unwrap();
    s.key(Key::Space, true, true).unwrap();
    assert!(s.assist_requested());
    assert_eq!(s.key(Key::Escape, true, false).unwrap(), Flow::Quit);
}

/// `train` accepts a directory holding one recorded demonstration of `rows` samples.
fn assert_trains_from_one_demo(dir: &std::path::Path, rows: usize) {
    let trained =
        blendchair::learning::train_model(dir, blendchair::learning::Components::Fixed(1), 0)
            .unwrap();
    assert_eq!(trained.n_demos, 1);
    assert_eq!(trained.n_samples, rows);
}

/// Issue 14, end to end in the real window (CI: under `xvfb-run`, with xdotool typing):
/// record a demonstration, keep it, wait for the background retrain, check the model file,
/// the status the HUD shows and σ at a fixed query changed; then undo reverts them.
#[cfg(feature = "live")]
#[test]
#[ignore = "needs a display and xdotool: run under xvfb-run"]
fn window_clinicians_loop_records_keeps_retrains_and_undoes() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    use std::sync::Mutex;
    use std::time::Instant;

    let tmp = tempfile::tempdir().unwrap();
    let (rec, base) = (tmp.path().join("rec"), tmp.path().join("base"));
    std::fs::create_dir_all(&base).unwrap();
    for n in ["hallway_00", "wall_left_00", "wall_left_01"] {
        for ext in ["csv", "json"] {
            std::fs::copy(
                format!("assets/demos/{n}.{ext}"),
                base.join(format!("{n}.{ext}")),
            )
            .unwrap();
        }
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_blendchair"))
        .args([
            "drive",
            "--scene",
            "scenes/wall_left.ron",
            "--width",
            "640",
            "--height",
            "360",
        ])
        .arg("--record")
        .arg(&rec)
        .arg("--base-demos")
        .arg(&base)
        .arg("--screenshots")
        .arg(tmp.path().join("shots"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let log = Arc::new(Mutex::new(Vec::<String>::new()));
    let reader = {
        let log = log.clone();
        let err = child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(err).lines().map_while(Result::ok) {
                log.lock().unwrap().push(line);
            }
        })
    };
    let xdo = |args: &[&str]| {
        let out = Command::new("xdotool")
            .args(args)
            .output()
            .expect("xdotool");
        assert!(
            out.status.success(),
            "xdotool {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).trim().to_string()
    };
    let wait_for = |what: &str, secs: u64| {
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(secs) {
            if log.lock().unwrap().iter().any(|l| l.contains(what)) {
                return;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        panic!("no `{what}` in {:?}", log.lock().unwrap());
    };
    // This child's own window (its _NET_WM_PID): the other window test may have one open on
    // the same display at the same time, and typing into it was CI's failure of stop 27.
    let pid = child.id().to_string();
    let window = xdo(&[
        "search",
        "--sync",
        "--onlyvisible",
        "--pid",
        &pid,
        "--name",
        "^blendchair",
    ]);
    let window = window.lines().next().unwrap().to_string();
    xdo(&["windowfocus", "--sync", &window]);
    std::thread::sleep(Duration::from_millis(500));
    xdo(&["keydown", "Up"]);
    xdo(&["key", "r"]);
    wait_for("recording human_wall_left_001.csv", 30);
    std::thread::sleep(Duration::from_secs(2));
    xdo(&["key", "r"]);
    xdo(&["keyup", "Up"]);
    wait_for("rows: enter/K/square keeps", 30);
    xdo(&["key", "Return"]);
    wait_for("retraining on 4 demonstrations", 30);
    wait_for("model v2 in use", 240);
    let shipped = blendchair::learning::load_model("assets/model.json", None).unwrap();
    let retrained = blendchair::learning::load_model(rec.join("model.json"), None).unwrap();
    let q = [0.4, 1.5, 1.2, 0.3];
    assert_ne!(retrained.sigma(q), shipped.sigma(q));
    // The screenshot key writes the window's frame at the window's size.
    xdo(&["key", "F12"]);
    wait_for("screenshot ", 30);
    let shot = tmp.path().join("shots/wall_left_001.png");
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&shot).unwrap()));
    let info = dec.read_info().unwrap().info().clone();
    assert_eq!((info.width, info.height), (640, 360));
    // L replays the kept demonstration in the window, and ends the replay.
    xdo(&["key", "l"]);
    wait_for("replaying human_wall_left_001", 30);
    std::thread::sleep(Duration::from_millis(500));
    xdo(&["key", "l"]);
    wait_for("replay ended: live input", 30);
    xdo(&["key", "Delete"]);
    wait_for("undid human_wall_left_001", 30);
    let reverted = blendchair::learning::load_model(rec.join("model.json"), None).unwrap();
    assert_eq!(reverted.sigma(q), shipped.sigma(q));
    assert!(rec.join("discarded/human_wall_left_001.csv").exists());
    xdo(&["key", "Escape"]);
    let status = child.wait().unwrap();
    reader.join().unwrap();
    assert!(status.success(), "{:?}", log.lock().unwrap());
}

/// The screenshot key asks once; the frame the front end renders is written as a PNG of the
/// frame's size under a fresh name each time (issue 14, item 4).
#[cfg(feature = "render")]
#[test]
fn screenshot_key_writes_the_frame_as_a_png_of_its_size_under_fresh_names() {
    let (w, h) = (320, 200);
    let Some(mut r) = renderer(w, h, Style::default()) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let shots = dir.path().join("shots");
    let mut s = LiveSession::new(
        scene("open_doorway"),
        SimConfig::default(),
        SessionOptions {
            screenshot_dir: shots.clone(),
            ..SessionOptions::default()
        },
    )
    .unwrap();
    assert!(!s.take_screenshot_request());
    assert_eq!(press(&mut s, Key::F12), Flow::Continue);
    assert!(s.take_screenshot_request());
    assert!(!s.take_screenshot_request(), "one request, one picture");
    frames_for(&mut s, 0.2);
    let mut frame = FrameInput::from_sim(s.sim());
    frame.hud.lines.extend(s.hud_lines());
    let camera = Camera::fit_scene(s.scene(), r.size());
    let img = r.render(&camera, &frame).unwrap();
    let first = s.save_screenshot(&img).unwrap();
    assert_eq!(first, shots.join("open_doorway_001.png"));
    assert_eq!(s.message(), format!("screenshot {}", first.display()));
    s.handle(Action::Screenshot).unwrap();
    assert!(s.take_screenshot_request());
    let blank = RgbaImage {
        width: w,
        height: h,
        pixels: vec![0; (w * h * 4) as usize],
    };
    let second = s.save_screenshot(&blank).unwrap();
    assert_eq!(second, shots.join("open_doorway_002.png"));
    // The first is the rendered frame, unchanged by the second.
    let dec = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&first).unwrap(),
    ));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (w, h));
    assert_eq!(&buf[..info.buffer_size()], &img.pixels[..]);
    assert!(
        img.pixels.chunks(4).any(|p| p != &img.pixels[..4]),
        "the frame has content"
    );
}
