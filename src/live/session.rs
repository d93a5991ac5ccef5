//! A live driving session: the simulation, the person's input, the demonstration recorder
//! and reset, advanced in real time. Headless: a front end feeds it keys, pad state, actions
//! and wall time, and draws [`LiveSession::sim`] with [`LiveSession::hud_lines`].
//!
//! Each frame the front end reports input ([`LiveSession::key`], [`LiveSession::set_pad`],
//! [`LiveSession::handle`]) and then calls [`LiveSession::advance`] with the wall time since
//! the last frame: the session writes the latest input sample, stamped with the simulation
//! time, into the [`LiveCell`] that the simulation's [`LiveInput`] reads at its 20 Hz control
//! rate, and runs as many fixed physics steps as the [`FixedStep`] accumulator yields.
//!
//! Besides driving and recording, the session owns the clinician's conveniences: guided
//! recording ([`SessionOptions::guide`], see [`super::guide`]: the HUD says which scene and
//! speed to record next, each recording's sidecar is labelled with it, and keeping the
//! demonstration that completes a scene moves to the next one that needs any), replay
//! ([`SessionOptions::replay`], or L / D-pad up for the last kept demonstration, see
//! [`super::replay`]) and screenshots (F12 / R1: the session asks, the front end renders and
//! hands the image back, see [`super::screenshot`]).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use thiserror::Error;

use super::fixed_step::{DEFAULT_MAX_DELTA, FixedStep};
use super::guide::{Guide, GuideParams, Next};
use super::recorder::{Recorder, RecorderState};
use super::replay::ReplaySource;
use super::retrain::{RetrainEvent, RetrainOptions, Retrainer, model_line};
use super::screenshot::{DEFAULT_SCREENSHOT_DIR, save_new_png};
use crate::InputError;
use crate::input::UserModel;
use crate::input::keyboard::{self, HeldKeys, Key, KeyboardParams};
use crate::input::live::{Action, InputMux, LiveCell, LiveInput, LiveParams, Source};
use crate::learning::demo::{self, InputDevice, SpeedClass, sidecar_path};
use crate::render::RgbaImage;
use crate::scene::Scene;
use crate::sim::{Sim, SimConfig, SimError};

/// The status line a keyboard-only session starts with.
pub const KEYBOARD_HELP: &str = "keyboard: arrows/WASD drive, space assist, R record, backspace reset, P pause, page up/down scene, L replay, F12 screenshot, esc quit";

/// A session that cannot (re)start its simulation.
#[derive(Debug, Error)]
pub enum LiveError {
    /// The replayed log or demonstration is unusable.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The scene, start or configuration cannot run.
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// What the front end does after an input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Carry on.
    Continue,
    /// The person asked to leave: close the window (then call [`LiveSession::finish`]).
    Quit,
}

/// How a session is set up besides its scene and simulation configuration.
#[derive(Debug, Clone)]
pub struct SessionOptions {
    /// Replay this (a `run --log` CSV's user commands, or a demonstration from its start
    /// pose in its scene) instead of live input.
    pub replay: Option<ReplaySource>,
    /// Where recorded demonstrations go (`None`: recording is off).
    pub record_dir: Option<PathBuf>,
    /// Live input's staleness and motion thresholds.
    pub live: LiveParams,
    /// Keyboard driving speeds.
    pub keyboard: KeyboardParams,
    /// The most wall time one frame may catch up (a stalled window never fast-forwards).
    pub max_catch_up: Duration,
    /// Retrain the variance model from each kept demonstration (needs `record_dir` and a
    /// model in the configuration); `None`: the model stays as it started.
    pub retrain: Option<RetrainOptions>,
    /// The scene set next/previous scene cycle through (the session's own scene is added if
    /// missing); empty: the session's scene alone.
    pub scenes: Vec<Arc<Scene>>,
    /// Guide the recording through the protocol's targets per scene (needs `record_dir`);
    /// `None`: recordings are labelled `mixed` and nothing is counted.
    pub guide: Option<GuideParams>,
    /// Free notes written into every recorded demonstration's sidecar.
    pub notes: String,
    /// Where screenshots go ([`DEFAULT_SCREENSHOT_DIR`]).
    pub screenshot_dir: PathBuf,
}

impl Default for SessionOptions {
    /// Live input, no recording or guide, default speeds and thresholds, 0.25 s catch-up,
    /// screenshots into `screenshots/`.
    fn default() -> Self {
        Self {
            replay: None,
            record_dir: None,
            live: LiveParams::default(),
            keyboard: KeyboardParams::default(),
            max_catch_up: DEFAULT_MAX_DELTA,
            retrain: None,
            scenes: Vec::new(),
            guide: None,
            notes: String::new(),
            screenshot_dir: PathBuf::from(DEFAULT_SCREENSHOT_DIR),
        }
    }
}

/// A person driving the simulated chair in real time.
pub struct LiveSession {
    scene: Arc<Scene>,
    config: SimConfig,
    replay: Option<ReplaySource>,
    live: LiveParams,
    sim: Sim,
    cell: LiveCell,
    mux: InputMux,
    keys: HeldKeys,
    keyboard: KeyboardParams,
    /// The pad's latest (v, ω).
    pad: (f32, f32),
    /// The assistance request (toggled by Space / Cross).
    assist: bool,
    recorder: Recorder,
    retrainer: Option<Retrainer>,
    /// The scene set and the index of the scene being driven.
    scenes: Vec<Arc<Scene>>,
    scene_index: usize,
    /// The simulation's clock is stopped.
    paused: bool,
    clock: FixedStep,
    message: String,
    /// The protocol's counts (guided recording).
    guide: Option<Guide>,
    /// The demonstrations kept this session, oldest first (undo takes them out).
    kept: Vec<PathBuf>,
    screenshot_dir: PathBuf,
    /// The person asked for a screenshot the front end has not taken yet.
    screenshot_requested: bool,
}

impl LiveSession {
    /// A session on `scene` from its start, stepping at `config.rates.physics_hz`.
    pub fn new(
        scene: Arc<Scene>,
        config: SimConfig,
        options: SessionOptions,
    ) -> Result<Self, LiveError> {
        let cell = LiveCell::new();
        let mut scenes = options.scenes;
        let mut scene_index = match scenes.iter().position(|s| s.name() == scene.name()) {
            Some(i) => i,
            None => {
                scenes.insert(0, scene.clone());
                0
            }
        };
        let mut scene = scene;
        if let Some(ReplaySource::Demo(d)) = &options.replay {
            scene_index = demo_scene(&scenes, d)?;
            scene = scenes[scene_index].clone();
        }
        let sim = build_sim(
            &scene,
            &config,
            options.replay.as_ref(),
            &cell,
            options.live,
        )?;
        let hz = config.rates.physics_hz;
        let timestep = Duration::try_from_secs_f64(1.0 / hz as f64)
            .ok()
            .filter(|d| !d.is_zero())
            .ok_or_else(|| SimError::Config(format!("physics rate {hz} Hz: expected > 0")))?;
        let mut message = KEYBOARD_HELP.to_string();
        let retrainer = match (options.retrain, &config.assist.model) {
            (Some(r), Some(model)) if options.record_dir.is_some() => {
                let initial_file = r.initial_file.clone();
                Some(Retrainer::new(model.clone(), initial_file, r))
            }
            (Some(_), None) => {
                message = "retraining needs a learned model (--model); recording only".into();
                None
            }
            _ => None,
        };
        let guide = match (options.guide, &options.record_dir) {
            (Some(params), Some(dir)) => {
                let names = scenes.iter().map(|s| s.name().to_string()).collect();
                let mut g = Guide::new(params, names);
                if let Some(e) = g.recount(dir).first() {
                    message = format!("guide: left out of the counts: {e}");
                }
                Some(g)
            }
            (Some(_), None) => {
                message = "guided recording needs --record DIR; guide off".into();
                None
            }
            (None, _) => None,
        };
        let mut recorder = Recorder::new(options.record_dir, options.notes);
        if let Some(g) = &guide {
            recorder.set_speed_class(g.class_for(scene.name()).unwrap_or(SpeedClass::Mixed));
        }
        Ok(Self {
            guide,
            kept: Vec::new(),
            screenshot_dir: options.screenshot_dir,
            screenshot_requested: false,
            retrainer,
            scenes,
            scene_index,
            paused: false,
            clock: FixedStep::new(timestep, options.max_catch_up),
            scene,
            config,
            replay: options.replay,
            live: options.live,
            sim,
            cell,
            mux: InputMux::default(),
            keys: HeldKeys::default(),
            keyboard: options.keyboard,
            pad: (0.0, 0.0),
            assist: false,
            recorder,
            message,
        })
    }

    /// The running simulation (read it to draw).
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The scene being driven.
    pub fn scene(&self) -> &Arc<Scene> {
        &self.scene
    }

    /// The status line (the last thing the session has to say).
    pub fn message(&self) -> &str {
        &self.message
    }

    /// Replaces the status line (the front end's news, e.g. which gamepad it found).
    pub fn set_message(&mut self, message: impl Into<String>) {
        self.message = message.into();
    }

    /// Whether the person is asking for assistance.
    pub fn assist_requested(&self) -> bool {
        self.assist
    }

    /// Which device drives.
    pub fn source(&self) -> Source {
        self.mux.source()
    }

    /// Where the demonstration recorder stands.
    pub fn recorder_state(&self) -> RecorderState {
        self.recorder.state()
    }

    /// The fixed-step accumulator (its overstep, for interpolating a drawing).
    pub fn clock(&self) -> &FixedStep {
        &self.clock
    }

    /// A physical key went down (`down`) or up; `repeat` marks the keyboard's auto-repeat.
    /// Drive keys are held; any other mapped key acts once when first pressed.
    pub fn key(&mut self, key: Key, down: bool, repeat: bool) -> Result<Flow, LiveError> {
        if let Some(k) = keyboard::drive_key(key) {
            self.keys.set(k, down);
            if down {
                self.mux.keyboard_used();
            }
        } else if down
            && !repeat
            && let Some(a) = keyboard::action_key(key)
        {
            return self.handle(a);
        }
        Ok(Flow::Continue)
    }

    /// Releases every key (the window lost focus: releases elsewhere never arrive).
    pub fn release_keys(&mut self) {
        self.keys.clear();
    }

    /// The pad's state this frame: whether one is connected, and its stick's (v, ω).
    pub fn set_pad(&mut self, connected: bool, command: (f32, f32)) {
        self.mux.set_pad_connected(connected);
        self.pad = command;
    }

    /// Does what the person asked for.
    pub fn handle(&mut self, action: Action) -> Result<Flow, LiveError> {
        match action {
            Action::Quit => return Ok(Flow::Quit),
            Action::ToggleAssist => self.assist = !self.assist,
            Action::ToggleRecord => self.toggle_record(),
            Action::Keep => self.decide(true),
            Action::Discard => self.decide(false),
            Action::Reset => self.reset()?,
            Action::TogglePause => {
                self.paused = !self.paused;
                self.message = if self.paused { "paused" } else { "resumed" }.into();
            }
            Action::NextScene => self.step_scene(1)?,
            Action::PreviousScene => self.step_scene(self.scenes.len() - 1)?,
            Action::Screenshot => {
                self.screenshot_requested = true;
            }
            Action::ReplayLast => self.toggle_replay()?,
        }
        Ok(Flow::Continue)
    }

    /// Starts or stops a recording; a new one is labelled with the speed class the guide asks
    /// for in this scene (`mixed` without a guide, or once the scene's targets are met).
    /// Refused during a replay: what is recorded is a person's driving.
    fn toggle_record(&mut self) {
        if self.replay.is_some() && self.recorder.state() == RecorderState::Idle {
            self.message = "recording is off during a replay (L ends it)".into();
            return;
        }
        if let Some(g) = &self.guide {
            let class = g.class_for(self.scene.name()).unwrap_or(SpeedClass::Mixed);
            self.recorder.set_speed_class(class);
        }
        if let Some(m) = self.recorder.toggle(&mut self.sim) {
            self.message = m;
        }
    }

    /// Replays the last demonstration kept this session from its start, or ends the replay
    /// that runs (back to live input at the scene's start).
    fn toggle_replay(&mut self) -> Result<(), LiveError> {
        if self.replay.take().is_some() {
            self.reset()?;
            self.message = "replay ended: live input".into();
            return Ok(());
        }
        if self.recorder.state() != RecorderState::Idle {
            self.message = "finish the recording first (keep or discard it)".into();
            return Ok(());
        }
        let Some(path) = self.kept.last().cloned() else {
            self.message = "nothing kept to replay yet (R records, enter keeps)".into();
            return Ok(());
        };
        let source = match demo::load_demo(&path).and_then(|d| ReplaySource::demo(Arc::new(d))) {
            Ok(s) => s,
            Err(e) => {
                self.message = format!("cannot replay: {e}");
                return Ok(());
            }
        };
        self.start_replay(source)
    }

    /// Replays `source` from its start (a demonstration in its own scene).
    pub fn start_replay(&mut self, source: ReplaySource) -> Result<(), LiveError> {
        if let ReplaySource::Demo(d) = &source {
            self.scene_index = demo_scene(&self.scenes, d)?;
            self.scene = self.scenes[self.scene_index].clone();
        }
        let name = source.name();
        let previous = self.replay.replace(source);
        if let Err(e) = self.reset() {
            self.replay = previous;
            return Err(e);
        }
        self.message = format!("replaying {name} (L ends the replay)");
        Ok(())
    }

    /// What the session replays, if it does.
    pub fn replay(&self) -> Option<&ReplaySource> {
        self.replay.as_ref()
    }

    /// The demonstrations kept this session (and not undone), oldest first.
    pub fn kept(&self) -> &[PathBuf] {
        &self.kept
    }

    /// The protocol's counts, when recording is guided.
    pub fn guide(&self) -> Option<&Guide> {
        self.guide.as_ref()
    }

    /// Whether the person asked for a screenshot since the last call (the front end then
    /// renders the frame it shows and passes it to [`LiveSession::save_screenshot`]).
    pub fn take_screenshot_request(&mut self) -> bool {
        std::mem::take(&mut self.screenshot_requested)
    }

    /// Writes `frame` as the next free `<scene>_<NNN>.png` in the screenshot directory
    /// (atomically, never over an existing file) and says so in the status line.
    pub fn save_screenshot(&mut self, frame: &RgbaImage) -> std::io::Result<PathBuf> {
        let saved = save_new_png(&self.screenshot_dir, self.scene.name(), frame);
        self.message = match &saved {
            Ok(p) => format!("screenshot {}", p.display()),
            Err(e) => format!(
                "cannot save a screenshot in {}: {e}",
                self.screenshot_dir.display()
            ),
        };
        saved
    }

    /// Keeps or discards the demonstration awaiting a decision; keeping retrains (when the
    /// session retrains). A discard with nothing awaiting a decision undoes the last kept
    /// demonstration: its files move to `discarded/` in the recording directory (nothing is
    /// deleted) and the model goes back to the version before it.
    fn decide(&mut self, keep: bool) {
        match self.recorder.decide(keep) {
            Some((m, kept)) => {
                self.message = m;
                let Some(path) = kept else {
                    return;
                };
                if let Some(r) = self.retrainer.as_mut() {
                    let news = r.kept(&path);
                    self.message = format!("{}; {news}", self.message);
                }
                self.kept.push(path);
                self.guide_on();
            }
            None if !keep => self.undo_last_kept(),
            None => {}
        }
    }

    /// After a keep: recounts, and when the scene's targets are met, moves to the next scene
    /// that needs demonstrations (or says the protocol is complete).
    fn guide_on(&mut self) {
        let Some(g) = self.guide.as_mut() else {
            return;
        };
        if let Some(dir) = self.recorder.dir() {
            g.recount(dir);
        }
        let scene = self.scene.name().to_string();
        if g.class_for(&scene).is_some() {
            return;
        }
        let done = format!(
            "{scene} done ({} of {})",
            g.done(&scene),
            g.params().per_scene
        );
        let next = g.next(self.scene_index);
        let kept = std::mem::take(&mut self.message);
        let news = match next {
            Next::Record(t) => {
                let n = self.scenes.len();
                match self.step_scene((t.scene_index + n - self.scene_index) % n) {
                    Ok(()) => format!("{done}; now {}, {}", t.scene, t.class.name()),
                    Err(e) => format!("{done}; cannot start {}: {e}", t.scene),
                }
            }
            Next::Complete => format!("{done}; protocol complete"),
        };
        self.message = format!("{kept}; {news}");
    }

    /// Takes the last kept demonstration out (see [`LiveSession::decide`]).
    fn undo_last_kept(&mut self) {
        let Some(r) = self.retrainer.as_mut() else {
            return;
        };
        let Some((demo, version)) = r.revert() else {
            self.message = "nothing kept to undo".into();
            return;
        };
        let moved = match self.recorder.dir() {
            Some(dir) => move_aside(&demo.path, &dir.join("discarded")),
            None => Ok(()),
        };
        if let Some(i) = self.kept.iter().rposition(|p| *p == demo.path) {
            self.kept.remove(i);
        }
        if let (Some(g), Some(dir)) = (self.guide.as_mut(), self.recorder.dir()) {
            g.recount(dir);
        }
        self.swap_model(version.model.clone());
        self.message = match moved {
            Ok(()) => format!(
                "undid {}: moved to discarded/, model back to v{}",
                demo.name, version.version
            ),
            Err(e) => format!(
                "undid {} (model back to v{}), but cannot move it aside: {e}",
                demo.name, version.version
            ),
        };
    }

    /// Swaps `model` into the running simulation and the configuration a reset rebuilds.
    fn swap_model(&mut self, model: Arc<crate::learning::VarianceModel>) {
        self.config.assist.model = Some(model.clone());
        self.sim.set_variance_model(model);
    }

    /// The background retrainer, if the session retrains.
    pub fn retrainer(&self) -> Option<&Retrainer> {
        self.retrainer.as_ref()
    }

    /// Waits up to `timeout` for a running retrain and swaps its model in, as
    /// [`LiveSession::advance`] does when it finds one finished (tests and scripts). Returns
    /// whether a new model was swapped in.
    pub fn wait_for_retrain(&mut self, timeout: Duration) -> bool {
        let event = self.retrainer.as_mut().and_then(|r| r.wait(timeout));
        self.apply_retrain(event)
    }

    fn apply_retrain(&mut self, event: Option<RetrainEvent>) -> bool {
        match event {
            Some(RetrainEvent::Ready { version, .. }) => {
                self.swap_model(version.model.clone());
                self.message = format!("model v{} in use", version.version);
                true
            }
            Some(RetrainEvent::Failed(e)) => {
                self.message = e;
                false
            }
            None => false,
        }
    }

    /// Whether the simulation's clock is stopped.
    pub fn paused(&self) -> bool {
        self.paused
    }

    /// The scene set and the index of the scene being driven.
    pub fn scene_set(&self) -> (&[Arc<Scene>], usize) {
        (&self.scenes, self.scene_index)
    }

    /// Moves `by` scenes on in the set (modulo its size) and starts there, as a reset does.
    fn step_scene(&mut self, by: usize) -> Result<(), LiveError> {
        if self.scenes.len() < 2 {
            self.message = "one scene only (drive --scene in a folder of scenes to cycle)".into();
            return Ok(());
        }
        let next = (self.scene_index + by) % self.scenes.len();
        let previous = std::mem::replace(&mut self.scene, self.scenes[next].clone());
        // A demonstration's replay belongs to its scene: another scene is driven live.
        let replay = match self.replay.take() {
            Some(ReplaySource::Demo(d)) => Some(ReplaySource::Demo(d)),
            log => {
                self.replay = log;
                None
            }
        };
        if let Err(e) = self.reset() {
            self.scene = previous;
            if replay.is_some() {
                self.replay = replay;
            }
            return Err(e);
        }
        self.scene_index = next;
        let news = format!(
            "scene {} ({}/{})",
            self.scene.name(),
            next + 1,
            self.scenes.len()
        );
        self.message = if self.recorder.state() == RecorderState::AwaitingDecision {
            format!("{news}; {}", self.message)
        } else {
            news
        };
        Ok(())
    }

    /// Puts the chair back at the scene's start in a fresh simulation; a recording in
    /// progress ends and awaits keep/discard.
    pub fn reset(&mut self) -> Result<(), LiveError> {
        if self.recorder.state() == RecorderState::Recording
            && let Some(m) = self.recorder.toggle(&mut self.sim)
        {
            self.message = m;
        }
        self.sim = build_sim(
            &self.scene,
            &self.config,
            self.replay.as_ref(),
            &self.cell,
            self.live,
        )?;
        self.assist = false;
        self.clock.reset();
        self.keys.clear();
        if self.recorder.state() == RecorderState::Idle {
            self.message = "reset to the start".into();
        }
        Ok(())
    }

    /// Writes this frame's input sample and runs the fixed steps that `wall` (the wall time
    /// since the last frame) completes. Returns how many ran.
    pub fn advance(&mut self, wall: Duration) -> u32 {
        let event = self.retrainer.as_mut().and_then(Retrainer::poll);
        self.apply_retrain(event);
        if self.paused {
            return 0;
        }
        self.clock.accumulate(wall);
        let kb = keyboard::keyboard_command(&self.keys, &self.keyboard);
        let sample = self.mux.sample(kb, self.pad, self.assist, self.sim.time());
        self.cell.set(sample);
        match self.mux.source() {
            Source::Keyboard => self.recorder.drove(InputDevice::Keyboard),
            Source::Gamepad => self.recorder.drove(InputDevice::Gamepad),
            Source::Lost => {}
        }
        let mut steps = 0;
        while self.clock.expend() {
            self.sim.step();
            steps += 1;
        }
        steps
    }

    /// The HUD's status lines: the driving device and assistance request, then the status.
    pub fn hud_lines(&self) -> Vec<String> {
        let source = match (&self.replay, self.mux.source()) {
            (Some(r), _) => format!("replay {}", r.name()),
            (None, Source::Keyboard) => "keyboard".into(),
            (None, Source::Gamepad) => "gamepad".into(),
            (None, Source::Lost) => "gamepad lost: stopped".into(),
        };
        let mut lines = vec![format!(
            "INPUT {source}  ASSIST REQUEST {}{}",
            if self.assist { "on" } else { "off" },
            if self.paused { "  PAUSED" } else { "" }
        )];
        if let Some(r) = &self.retrainer {
            lines.push(model_line(r.current(), r.previous_held_out(), r.busy()));
        }
        if let Some(g) = &self.guide {
            lines.push(g.hud_line(self.scene_index));
        }
        if !self.message.is_empty() {
            lines.push(self.message.clone());
        }
        lines
    }

    /// Ends the session: a recording still open or undecided is kept. Returns what happened
    /// to it, if there was one.
    pub fn finish(&mut self) -> Option<String> {
        self.recorder.finish_on_exit(&mut self.sim)
    }
}

/// Moves a demonstration's CSV and sidecar into `dir` (created if needed), under the same
/// names (a number appended if taken).
fn move_aside(csv: &Path, dir: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let stem = csv
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let target = (0..)
        .map(|i| {
            if i == 0 {
                dir.join(format!("{stem}.csv"))
            } else {
                dir.join(format!("{stem}-{i}.csv"))
            }
        })
        .find(|p| !p.exists() && !sidecar_path(p).exists())
        .expect("some name is free");
    std::fs::rename(sidecar_path(csv), sidecar_path(&target))?;
    std::fs::rename(csv, target)
}

/// A simulation with live input (or the replay), from the scene's start (a demonstration's
/// replay: from the demonstration's start); the cell starts empty.
fn build_sim(
    scene: &Arc<Scene>,
    config: &SimConfig,
    replay: Option<&ReplaySource>,
    cell: &LiveCell,
    live: LiveParams,
) -> Result<Sim, LiveError> {
    let mut config = config.clone();
    let user: Box<dyn UserModel> = match replay {
        Some(r) => {
            if let ReplaySource::Demo(d) = r {
                config.start = Some(d.meta.start);
            }
            r.user(&config.chair, config.rates.control_hz)?
        }
        None => Box::new(LiveInput::new(cell.clone(), live)),
    };
    cell.set(Default::default());
    Ok(Sim::new(scene.clone(), config, user)?)
}

/// The index in `scenes` of the scene a demonstration was recorded in.
fn demo_scene(scenes: &[Arc<Scene>], d: &demo::Demo) -> Result<usize, InputError> {
    scenes
        .iter()
        .position(|s| s.name() == d.meta.scene)
        .ok_or_else(|| {
            let names: Vec<&str> = scenes.iter().map(|s| s.name()).collect();
            InputError::at(
                demo::sidecar_path(&d.path),
                "scene",
                format!(
                    "the demonstration is of scene `{}`, which is not in the scene set ({}); pass --scene with a scene file of that name",
                    d.meta.scene,
                    names.join(", ")
                ),
            )
        })
}
