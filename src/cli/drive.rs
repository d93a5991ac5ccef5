//! `blendchair drive`: drive the simulated chair live in a window (winit + wgpu).
//!
//! The simulation runs in real time: each frame adds the elapsed wall time to an
//! accumulator and runs as many fixed 100 Hz [`Sim::step`]s as it holds (at most
//! [`MAX_CATCH_UP_S`] per frame, so a stalled window never fast-forwards the chair). Input
//! is read once per frame, before the fixed steps, into the [`LiveCell`] that the
//! simulation's [`LiveInput`] reads at its 20 Hz control rate.
//!
//! The keyboard always drives; with the `gamepad` feature a connected pad takes over (see
//! `blendchair::input::keyboard` and `blendchair::input::gamepad` for the keys and
//! buttons). `--record DIR` lets R / Triangle start and stop a demonstration (REC in the
//! HUD); when one ends, Enter/K/Square keeps it and Delete/X/Circle discards it; it is
//! written in the learning format (`train --demos DIR` reads it). `--replay LOG` replays a
//! `run --log` CSV in the window instead of live input. `--frames N` closes the window
//! after N frames and prints timing (the CI smoke test under `xvfb-run`).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow};
use blendchair::InputError;
use blendchair::input::gamepad::StickParams;
use blendchair::input::keyboard::{self, HeldKeys, KeyboardParams};
use blendchair::input::live::{Action, InputMux, LiveCell, LiveInput, LiveParams, Source};
use blendchair::input::{UserModel, UserSpec};
use blendchair::learning::demo::{DemoMeta, DemoSource, DemoWriter, SpeedClass, sidecar_path};
use blendchair::render::{Camera, FrameInput, Gpu, SceneRenderer, Style};
use blendchair::scene::Scene;
use blendchair::sim::{Sim, SimConfig};
use glam::UVec2;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::PhysicalKey;
use winit::window::{Window, WindowId};

/// The most simulated time one frame may catch up, s.
pub const MAX_CATCH_UP_S: f64 = 0.25;
/// The frame-rate cap of the live loop, Hz.
pub const FRAME_RATE_CAP_HZ: f64 = 60.0;

#[derive(clap::Args, Debug)]
pub struct DriveArgs {
    /// Scene file (RON), e.g. scenes/open_doorway.ron.
    #[arg(long)]
    pub scene: PathBuf,
    /// Blender, model and doorway source while assistance runs.
    #[command(flatten)]
    pub assist: super::AssistArgs,
    /// Directory for demonstrations recorded with R / Triangle.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Replay the user commands of a `run --log` CSV instead of live input.
    #[arg(long)]
    pub replay: Option<PathBuf>,
    /// Close after this many frames and print timing (smoke tests).
    #[arg(long)]
    pub frames: Option<u64>,
    /// Seed for sensor noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Window width, pixels.
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    /// Window height, pixels.
    #[arg(long, default_value_t = 720)]
    pub height: u32,
}

pub fn run(args: &DriveArgs) -> anyhow::Result<()> {
    let scene = Arc::new(Scene::load(&args.scene)?);
    let assist = args.assist.config()?;
    let config = SimConfig {
        seed: args.seed,
        assist,
        ..SimConfig::default()
    };
    let replay = match &args.replay {
        Some(p) => Some(UserSpec::parse("replay", None, Some(p), None)?),
        None => None,
    };
    if let Some(dir) = &args.record {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("creating the demonstration directory {}", dir.display()))?;
    }
    if args.width == 0 || args.height == 0 {
        return Err(
            InputError::value("--width/--height", "the window needs at least 1×1 pixels").into(),
        );
    }
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        return Err(anyhow!(
            "`drive` needs a display, and neither DISPLAY nor WAYLAND_DISPLAY is set; run it on a desktop, or headless under `xvfb-run -a blendchair drive …` (apt-get install xvfb); `blendchair render` draws frames without one"
        ));
    }
    let event_loop = EventLoop::new().map_err(|e| {
        anyhow!("cannot open a window ({e}); `drive` needs a display (or `xvfb-run`)")
    })?;
    let mut app = App::new(args, scene, config, replay)?;
    event_loop
        .run_app(&mut app)
        .map_err(|e| anyhow!("the window's event loop failed: {e}"))?;
    app.finish_recording_on_exit();
    if let Some(e) = app.error.take() {
        return Err(e);
    }
    let wall = app.started.map_or(0.0, |t| t.elapsed().as_secs_f64());
    let frame_ms = if app.frames > 0 {
        app.frame_time_total.as_secs_f64() * 1000.0 / app.frames as f64
    } else {
        0.0
    };
    println!(
        "drove {} for {:.2} s simulated in {:.2} s wall: {} frames ({:.1} fps, {:.2} ms per frame of work) on {}",
        app.scene.name(),
        app.sim.time(),
        wall,
        app.frames,
        app.frames as f64 / wall.max(1e-9),
        frame_ms,
        app.adapter
    );
    Ok(())
}

/// A demonstration's recording state.
enum Recording {
    Idle,
    Active(PathBuf),
    /// Ended; waiting for keep or discard.
    Pending(Box<DemoWriter>),
}

/// The window, its surface and the renderer.
struct Gfx {
    window: Arc<Window>,
    gpu: Gpu,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    renderer: SceneRenderer,
}

struct App {
    scene: Arc<Scene>,
    config: SimConfig,
    replay: Option<UserSpec>,
    sim: Sim,
    cell: LiveCell,
    keys: HeldKeys,
    keyboard: KeyboardParams,
    stick: StickParams,
    mux: InputMux,
    #[cfg(feature = "gamepad")]
    pad: Option<blendchair::input::gamepad::pad::Gamepad>,
    assist: bool,
    record_dir: Option<PathBuf>,
    recording: Recording,
    message: String,
    gfx: Option<Gfx>,
    size: UVec2,
    last: Option<Instant>,
    next_frame: Instant,
    accumulator: f64,
    frames: u64,
    max_frames: Option<u64>,
    frame_time_total: Duration,
    started: Option<Instant>,
    adapter: String,
    error: Option<anyhow::Error>,
}

impl App {
    fn new(
        args: &DriveArgs,
        scene: Arc<Scene>,
        config: SimConfig,
        replay: Option<UserSpec>,
    ) -> anyhow::Result<Self> {
        let cell = LiveCell::new();
        let sim = build_sim(&scene, &config, &replay, &cell)?;
        #[cfg(feature = "gamepad")]
        let pad = match blendchair::input::gamepad::pad::Gamepad::open() {
            Ok(p) => Some(p),
            Err(e) => {
                eprintln!("{e}; the keyboard drives");
                None
            }
        };
        #[cfg(not(feature = "gamepad"))]
        let message =
            "keyboard: arrows/WASD drive, space assist, R record, backspace reset, esc quit"
                .to_string();
        #[cfg(feature = "gamepad")]
        let message = match pad.as_ref().and_then(|p| p.name.clone()) {
            Some(n) => format!("gamepad: {n}"),
            None => "no gamepad: the keyboard drives".to_string(),
        };
        let stick = StickParams::for_chair(&config.chair);
        Ok(Self {
            scene,
            config,
            replay,
            sim,
            cell,
            keys: HeldKeys::default(),
            keyboard: KeyboardParams::default(),
            stick,
            mux: InputMux::default(),
            #[cfg(feature = "gamepad")]
            pad,
            assist: false,
            record_dir: args.record.clone(),
            recording: Recording::Idle,
            message,
            gfx: None,
            size: UVec2::new(args.width, args.height),
            last: None,
            next_frame: Instant::now(),
            accumulator: 0.0,
            frames: 0,
            max_frames: args.frames,
            frame_time_total: Duration::ZERO,
            started: None,
            adapter: String::new(),
            error: None,
        })
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        self.error.get_or_insert(e);
        event_loop.exit();
    }

    fn create_gfx(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<Gfx> {
        let attrs = Window::default_attributes()
            .with_title(format!("blendchair — {}", self.scene.name()))
            .with_inner_size(winit::dpi::PhysicalSize::new(self.size.x, self.size.y));
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .context("creating the window")?,
        );
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(
                Box::new(event_loop.owned_display_handle()),
            ));
        let surface = instance
            .create_surface(window.clone())
            .context("creating the window's surface")?;
        let gpu = Gpu::with_instance(instance, Some(&surface))?;
        let inner = window.inner_size();
        let (w, h) = (inner.width.max(1), inner.height.max(1));
        let mut config = surface
            .get_default_config(&gpu.adapter, w, h)
            .ok_or_else(|| {
                anyhow!(
                    "the adapter {} cannot present to this window",
                    gpu.describe()
                )
            })?;
        // A non-sRGB format keeps the palette's colours as they are in the PNGs.
        let caps = surface.get_capabilities(&gpu.adapter);
        if let Some(f) = caps.formats.iter().find(|f| !f.is_srgb()) {
            config.format = *f;
        }
        config.present_mode = wgpu::PresentMode::AutoVsync;
        surface.configure(&gpu.device, &config);
        let renderer = SceneRenderer::new(&gpu.device, config.format, Style::default());
        self.adapter = gpu.describe();
        Ok(Gfx {
            window,
            gpu,
            surface,
            config,
            renderer,
        })
    }

    fn handle(&mut self, action: Action, event_loop: &ActiveEventLoop) {
        match action {
            Action::Quit => event_loop.exit(),
            Action::ToggleAssist => {
                self.assist = !self.assist;
            }
            Action::ToggleRecord => self.toggle_record(),
            Action::Keep => self.decide(true),
            Action::Discard => self.decide(false),
            Action::Reset => {
                if matches!(self.recording, Recording::Active(_)) {
                    self.toggle_record();
                }
                match build_sim(&self.scene, &self.config, &self.replay, &self.cell) {
                    Ok(sim) => {
                        self.sim = sim;
                        self.assist = false;
                        self.accumulator = 0.0;
                        self.keys.clear();
                        if matches!(self.recording, Recording::Idle) {
                            self.message = "reset to the start".into();
                        }
                    }
                    Err(e) => self.fail(event_loop, e),
                }
            }
        }
    }

    fn toggle_record(&mut self) {
        let Some(dir) = self.record_dir.clone() else {
            self.message = "recording needs --record DIR".into();
            return;
        };
        match std::mem::replace(&mut self.recording, Recording::Idle) {
            Recording::Idle => {
                let path = next_demo_path(&dir, self.scene.name());
                let meta = DemoMeta::new(
                    self.scene.name(),
                    self.sim.pose(),
                    SpeedClass::Mixed,
                    DemoSource::Human,
                );
                match DemoWriter::create(&path, &meta) {
                    Ok(w) => {
                        self.sim.start_recording(w);
                        self.message = format!("recording {}", file_name(&path));
                        self.recording = Recording::Active(path);
                    }
                    Err(e) => self.message = format!("cannot record to {}: {e}", path.display()),
                }
            }
            Recording::Active(path) => {
                let (writer, err) = self.sim.stop_recording();
                if let Some(e) = err {
                    self.message = format!("recording failed: {e}");
                }
                match writer {
                    Some(w) => {
                        self.message = format!(
                            "{} rows: enter/K/square keeps, delete/X/circle discards",
                            w.rows()
                        );
                        self.recording = Recording::Pending(Box::new(w));
                    }
                    None => {
                        discard(&path);
                    }
                }
            }
            pending @ Recording::Pending(_) => {
                self.recording = pending;
                self.message = "keep (enter/K/square) or discard (delete/X/circle) the last demonstration first".into();
            }
        }
    }

    fn decide(&mut self, keep: bool) {
        let Recording::Pending(w) = std::mem::replace(&mut self.recording, Recording::Idle) else {
            return;
        };
        let path = w.path().to_path_buf();
        if keep {
            self.message = match w.finish() {
                Ok(n) => format!("kept {} ({n} rows)", file_name(&path)),
                Err(e) => format!("cannot finish {}: {e}", path.display()),
            };
        } else {
            drop(w);
            discard(&path);
            self.message = format!("discarded {}", file_name(&path));
        }
    }

    /// A recording still open at exit is kept (nothing the user drove is lost silently).
    fn finish_recording_on_exit(&mut self) {
        if matches!(self.recording, Recording::Active(_)) {
            self.toggle_record();
        }
        if let Recording::Pending(w) = std::mem::replace(&mut self.recording, Recording::Idle) {
            let path = w.path().to_path_buf();
            match w.finish() {
                Ok(n) => eprintln!("kept the open demonstration {} ({n} rows)", path.display()),
                Err(e) => eprintln!("cannot finish {}: {e}", path.display()),
            }
        }
    }

    /// Reads the devices and writes the live sample.
    fn read_input(&mut self, event_loop: &ActiveEventLoop) {
        #[allow(unused_mut)]
        let mut pad_cmd = (0.0, 0.0);
        #[cfg(feature = "gamepad")]
        if let Some(pad) = self.pad.as_mut() {
            let actions = pad.poll();
            self.mux.set_pad_connected(pad.state.connected);
            pad_cmd = pad.state.command(&self.stick);
            for a in actions {
                self.handle(a, event_loop);
            }
        }
        let _ = (&event_loop, &self.stick);
        let kb = keyboard::keyboard_command(&self.keys, &self.keyboard);
        let sample = self.mux.sample(kb, pad_cmd, self.assist, self.sim.time());
        self.cell.set(sample);
    }

    fn frame(&mut self, event_loop: &ActiveEventLoop) {
        let work = Instant::now();
        let now = Instant::now();
        self.started.get_or_insert(now);
        let elapsed = self.last.map_or(0.0, |t| (now - t).as_secs_f64());
        self.last = Some(now);
        self.accumulator += elapsed.min(MAX_CATCH_UP_S);
        self.read_input(event_loop);
        let dt = 1.0 / self.config.rates.physics_hz as f64;
        while self.accumulator >= dt {
            self.sim.step();
            self.accumulator -= dt;
        }
        if let Err(e) = self.draw() {
            self.fail(event_loop, e);
            return;
        }
        self.frame_time_total += work.elapsed();
        self.frames += 1;
        if self.max_frames.is_some_and(|n| self.frames >= n) {
            event_loop.exit();
        }
    }

    fn draw(&mut self) -> anyhow::Result<()> {
        let mut frame = FrameInput::from_sim(&self.sim);
        let source = match self.mux.source() {
            Source::Keyboard if self.replay.is_some() => "replay".to_string(),
            Source::Keyboard => "keyboard".to_string(),
            Source::Gamepad => "gamepad".to_string(),
            Source::Lost => "gamepad lost: stopped".to_string(),
        };
        frame.hud.lines.push(format!(
            "INPUT {source}  ASSIST REQUEST {}",
            if self.assist { "on" } else { "off" }
        ));
        if !self.message.is_empty() {
            frame.hud.lines.push(self.message.clone());
        }
        let Some(g) = self.gfx.as_mut() else {
            return Ok(());
        };
        let texture = match g.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
                return Ok(());
            }
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                g.surface.configure(&g.gpu.device, &g.config);
                return Ok(());
            }
            other => return Err(anyhow!("the window's surface failed: {other:?}")),
        };
        let view = texture
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        let size = UVec2::new(g.config.width, g.config.height);
        let camera = Camera::fit_scene(&self.scene, size);
        let cmd = g.renderer.draw(&g.gpu, &view, size, &camera, &frame);
        g.gpu.queue.submit([cmd]);
        g.window.pre_present_notify();
        g.gpu.queue.present(texture);
        Ok(())
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_some() {
            return;
        }
        match self.create_gfx(event_loop) {
            Ok(g) => {
                g.window.request_redraw();
                self.gfx = Some(g);
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(s) => {
                if let Some(g) = self.gfx.as_mut()
                    && s.width > 0
                    && s.height > 0
                {
                    g.config.width = s.width;
                    g.config.height = s.height;
                    g.surface.configure(&g.gpu.device, &g.config);
                }
            }
            WindowEvent::Focused(false) => self.keys.clear(),
            WindowEvent::KeyboardInput { event, .. } => {
                let PhysicalKey::Code(code) = event.physical_key else {
                    return;
                };
                let down = event.state == ElementState::Pressed;
                if let Some(k) = keyboard::drive_key(code) {
                    self.keys.set(k, down);
                    if down {
                        self.mux.keyboard_used();
                    }
                } else if down
                    && !event.repeat
                    && let Some(a) = keyboard::action_key(code)
                {
                    self.handle(a, event_loop);
                }
            }
            WindowEvent::RedrawRequested => self.frame(event_loop),
            _ => {}
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let now = Instant::now();
        if now >= self.next_frame {
            self.next_frame = now + Duration::from_secs_f64(1.0 / FRAME_RATE_CAP_HZ);
            if let Some(g) = &self.gfx {
                g.window.request_redraw();
            }
        }
        event_loop.set_control_flow(ControlFlow::WaitUntil(self.next_frame));
    }
}

/// A simulation with live input (or the replay), from the scene's start.
fn build_sim(
    scene: &Arc<Scene>,
    config: &SimConfig,
    replay: &Option<UserSpec>,
    cell: &LiveCell,
) -> anyhow::Result<Sim> {
    let user: Box<dyn UserModel> = match replay {
        Some(spec) => spec.build()?,
        None => Box::new(LiveInput::new(cell.clone(), LiveParams::default())),
    };
    cell.set(Default::default());
    Sim::new(scene.clone(), config.clone(), user)
        .map_err(|e| InputError::value("--scene", e.to_string()).into())
}

/// The first free `human_<scene>_<NNN>.csv` in `dir`.
fn next_demo_path(dir: &Path, scene: &str) -> PathBuf {
    (1..)
        .map(|n| dir.join(format!("human_{scene}_{n:03}.csv")))
        .find(|p| !p.exists())
        .expect("some number is free")
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Deletes a discarded demonstration (CSV and sidecar).
fn discard(path: &Path) {
    let _ = std::fs::remove_file(path);
    let _ = std::fs::remove_file(sidecar_path(path));
}
