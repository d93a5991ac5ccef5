//! `blendchair drive`: drive the simulated chair live in a window (winit + wgpu).
//!
//! The behaviour is the library's [`blendchair::live::LiveSession`]: it owns the simulation,
//! the live input, the demonstration recorder and reset, and runs fixed 100 Hz
//! [`Sim::step`](blendchair::sim::Sim::step)s in real time through its
//! [`FixedStep`](blendchair::live::FixedStep) accumulator (at most 0.25 s of catch-up per
//! frame, so a stalled window never fast-forwards the chair). This file only opens the
//! window, turns its events (and the gamepad's) into the session's keys and actions once per
//! frame, and draws.
//!
//! The keyboard always drives; with the `gamepad` feature a connected pad takes over (see
//! `blendchair::input::keyboard` and `blendchair::input::gamepad` for the keys and
//! buttons). `--record DIR` lets R / Triangle start and stop a demonstration (REC in the
//! HUD); when one ends, Enter/K/Square keeps it and Delete/X/Circle discards it; it is
//! written in the learning format (`train --demos DIR` reads it). `--guided` walks the
//! paper's protocol (`--per-scene N` demonstrations per scene of the set, slow and moderate;
//! the HUD says what to record next). `--replay FILE` replays a `run --log` CSV, or a
//! recorded demonstration from its start pose, instead of live input; L / D-pad up replays
//! the last demonstration kept in the window. F12 / R1 saves the frame as a PNG in
//! `--screenshots DIR`. `--frames N` closes the window after N frames and prints timing (the
//! CI smoke test under `xvfb-run`): the frame rate over the intervals between frame starts,
//! and over those a background retrain ran in (`live::fixed_step::FrameRate`), and the wall
//! time of the window thread's work per frame (simulating, the snapshot, handing it over;
//! a thread of its own draws and presents it meanwhile). The loop is capped at `--max-fps`
//! (`FRAME_RATE_CAP_HZ`, 60 Hz, by default) on a fixed grid of deadlines that a slow frame
//! catches up on (`live::fixed_step::next_frame_deadline`).
//!
//! Needs the `live` cargo feature (on by default); without it the command exits with code 2.

use std::path::PathBuf;

/// The window's controls, as `drive --help` lists them (README's controls table).
pub const CONTROLS: &str = "Controls (keyboard / pad):
  arrows, WASD / left stick      drive
  Space / Cross (South)          ask for assistance, or end it
  R / Triangle (North)           start / stop recording (--record)
  Enter, K / Square (West)       keep the demonstration that just ended
  Delete, X / Circle (East)      discard it; with nothing to decide, undo the last kept one
  Backspace / Start              reset to the scene's start
  P / D-pad down                 pause / resume
  Page Down, Page Up / D-pad right, left   next / previous scene of the --scene file's folder
  L / D-pad up                   replay the last kept demonstration, or end the replay
  F12 / R1 (RB)                  screenshot: --screenshots DIR/<scene>_<NNN>.png
  Esc / Select                   quit";

/// `drive`'s options.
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
    /// With `--record`: keep the model as it started (by default each kept demonstration
    /// retrains it in the background and swaps it in; delete with nothing to decide undoes
    /// the last kept one).
    #[arg(long)]
    pub no_retrain: bool,
    /// The demonstrations every retrain fits besides the session's.
    #[arg(long, value_name = "DIR", default_value = "assets/demos")]
    pub base_demos: PathBuf,
    /// Retrain on the session's demonstrations alone (no `--base-demos`).
    #[arg(long)]
    pub no_base_demos: bool,
    /// Where each retrained model is written (atomically) [default: RECORD_DIR/model.json].
    #[arg(long, value_name = "FILE.json")]
    pub model_out: Option<PathBuf>,
    /// With `--record`: guide the recording through the paper's protocol (Sec. IV-C): per
    /// scene of the set `--per-scene` demonstrations, half slow, half moderate; the HUD says
    /// which scene and speed to record next, and keeping the one that completes a scene moves
    /// to the next scene that needs any.
    #[arg(long, requires = "record")]
    pub guided: bool,
    /// With `--guided`: demonstrations each scene needs (the paper: 6 per door).
    #[arg(long, value_name = "N", default_value_t = blendchair::live::DEFAULT_DEMOS_PER_SCENE as u16,
          value_parser = clap::value_parser!(u16).range(1..), requires = "guided")]
    pub per_scene: u16,
    /// Free notes written into the sidecar of every demonstration recorded this session.
    #[arg(long, value_name = "TEXT", default_value = "")]
    pub notes: String,
    /// Where F12 / R1 saves screenshots (PNG, `<scene>_<NNN>.png`, never overwritten).
    #[arg(long, value_name = "DIR", default_value = blendchair::live::screenshot::DEFAULT_SCREENSHOT_DIR)]
    pub screenshots: PathBuf,
    /// Replay instead of live input: a `run --log` CSV's user commands, or a recorded
    /// demonstration (its CSV, with the JSON sidecar beside it) from its start pose in its
    /// scene (which must be in the `--scene` file's folder); told apart by the header.
    #[arg(long, value_name = "FILE.csv")]
    pub replay: Option<PathBuf>,
    /// Close after this many frames and print timing (smoke tests).
    #[arg(long)]
    pub frames: Option<u64>,
    /// The frame-rate cap, frames per second (a cap above the display's rate measures the
    /// loop's headroom).
    #[arg(long, value_name = "HZ", default_value_t = FRAME_RATE_CAP_HZ, value_parser = parse_max_fps)]
    pub max_fps: f64,
    /// Seed for sensor noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Window width, pixels.
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    /// Window height, pixels.
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    #[command(flatten)]
    pub config: super::ConfigArg,
}

/// The live loop's default frame-rate cap, Hz: 60, a common display's refresh rate.
pub const FRAME_RATE_CAP_HZ: f64 = 60.0;

/// `--max-fps`: a finite rate of 1–1000 frames per second.
fn parse_max_fps(s: &str) -> Result<f64, String> {
    let hz: f64 = s
        .parse()
        .map_err(|e| format!("expected frames per second, a number: {e}"))?;
    if hz.is_finite() && (1.0..=1000.0).contains(&hz) {
        Ok(hz)
    } else {
        Err(format!("expected 1 to 1000 frames per second, got {s}"))
    }
}

/// Drives in a window until it closes; without the `live` feature, a
/// [`super::MissingFeature`] error (exit code 2).
pub fn run(args: &DriveArgs) -> anyhow::Result<()> {
    #[cfg(feature = "live")]
    {
        window::run(args)
    }
    #[cfg(not(feature = "live"))]
    {
        let _ = args;
        Err(super::MissingFeature {
            what: "drive",
            feature: "live",
        }
        .into())
    }
}

/// The window, its surface and the event loop (feature `live`).
#[cfg(feature = "live")]
mod window {
    use std::sync::Arc;
    use std::time::{Duration, Instant};

    use anyhow::{Context, anyhow};
    use blendchair::InputError;
    use blendchair::live::window::key_from_physical;
    use blendchair::live::{
        Flow, GuideParams, LiveError, LiveSession, ReplaySource, SessionOptions,
    };
    use blendchair::render::{
        Camera, FrameInput, Gpu, OffscreenRenderer, RgbaImage, SceneRenderer, Style,
    };
    use blendchair::scene::Scene;
    use blendchair::sim::SimConfig;
    use glam::UVec2;
    use winit::application::ApplicationHandler;
    use winit::event::{ElementState, WindowEvent};
    use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
    use winit::window::{Window, WindowId};

    use super::DriveArgs;

    /// How the session retrains: the running model's form and K, fitted to the base and the
    /// kept demonstrations; `None` without `--record`, with `--no-retrain` or without a model.
    fn retrain_options(
        args: &DriveArgs,
        config: &SimConfig,
    ) -> anyhow::Result<Option<blendchair::live::RetrainOptions>> {
        let (Some(dir), false, Some(model)) = (&args.record, args.no_retrain, &config.assist.model)
        else {
            return Ok(None);
        };
        let base = if args.no_base_demos {
            Vec::new()
        } else {
            blendchair::learning::demo::load_demo_dir(&args.base_demos)?
        };
        let initial_file =
            blendchair::learning::model::ModelFile::load(&args.assist.blender.model).ok();
        Ok(Some(blendchair::live::RetrainOptions {
            base,
            form: model.form(),
            components: model.k(),
            model_out: Some(
                args.model_out
                    .clone()
                    .unwrap_or_else(|| dir.join("model.json")),
            ),
            initial_file,
            ..Default::default()
        }))
    }

    /// The scenes next/previous cycle through: every `*.ron` beside `scene`, sorted by file
    /// name; one that does not load is left out with a warning.
    fn scene_set(scene: &std::path::Path) -> Vec<Arc<Scene>> {
        let dir = scene
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new("."));
        let mut paths: Vec<_> = std::fs::read_dir(dir)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == "ron"))
            .collect();
        paths.sort();
        paths
            .iter()
            .filter_map(|p| match Scene::load(p) {
                Ok(s) => Some(Arc::new(s)),
                Err(e) => {
                    eprintln!("warning: left out of the scene set: {e}");
                    None
                }
            })
            .collect()
    }

    /// Opens the window and drives until it closes, then prints timing.
    pub fn run(args: &DriveArgs) -> anyhow::Result<()> {
        let scene = Arc::new(Scene::load(&args.scene)?);
        let params = args.config.load()?;
        let config: SimConfig = args.assist.sim_config(&params, args.seed)?;
        let replay = match &args.replay {
            Some(p) => Some(ReplaySource::load(p)?),
            None => None,
        };
        if let Some(dir) = &args.record {
            std::fs::create_dir_all(dir).with_context(|| {
                format!("creating the demonstration directory {}", dir.display())
            })?;
        }
        if args.width == 0 || args.height == 0 {
            return Err(InputError::value(
                "--width/--height",
                "the window needs at least 1×1 pixels",
            )
            .into());
        }
        if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
            return Err(anyhow!(
                "`drive` needs a display, and neither DISPLAY nor WAYLAND_DISPLAY is set; run it on a desktop, or headless under `xvfb-run -a blendchair drive …` (apt-get install xvfb); `blendchair render` draws frames without one"
            ));
        }
        let event_loop = EventLoop::new().map_err(|e| {
            anyhow!("cannot open a window ({e}); `drive` needs a display (or `xvfb-run`)")
        })?;
        let retrain = retrain_options(args, &config)?;
        let scenes = scene_set(&args.scene);
        let options = SessionOptions {
            live: params.live.input,
            keyboard: params.live.keyboard,
            replay,
            record_dir: args.record.clone(),
            retrain,
            scenes,
            guide: args.guided.then(|| GuideParams {
                per_scene: usize::from(args.per_scene),
                ..GuideParams::default()
            }),
            notes: args.notes.clone(),
            screenshot_dir: args.screenshots.clone(),
            ..SessionOptions::default()
        };
        let session = LiveSession::new(scene, config, options).map_err(session_error)?;
        let mut app = App::new(args, session, params.live.stick);
        event_loop
            .run_app(&mut app)
            .map_err(|e| anyhow!("the window's event loop failed: {e}"))?;
        if let Some(m) = app.session.finish() {
            eprintln!("{m}");
        }
        if let Some(e) = app.error.take() {
            return Err(e);
        }
        let wall = app.started.map_or(0.0, |t| t.elapsed().as_secs_f64());
        let frame_ms = if app.frames > 0 {
            app.frame_time_total.as_secs_f64() * 1000.0 / app.frames as f64
        } else {
            0.0
        };
        let fps = app.rate.overall().map_or(0.0, |(_, f)| f);
        let retraining = match app.rate.while_retraining() {
            Some((n, f)) => format!("; {f:.2} fps over the {n} frame intervals a retrain ran in"),
            None => String::new(),
        };
        println!(
            "drove {} for {:.2} s simulated in {:.2} s wall: {} frames ({:.2} fps{}, {:.2} ms per frame of work) on {}",
            app.session.scene().name(),
            app.session.sim().time(),
            wall,
            app.frames,
            fps,
            retraining,
            frame_ms,
            app.adapter
        );
        Ok(())
    }

    /// A session error as the command reports it: an unusable scene or start is bad input
    /// (exit code 2), as a bad replay log is.
    fn session_error(e: LiveError) -> anyhow::Error {
        match e {
            LiveError::Input(e) => e.into(),
            LiveError::Sim(e) => InputError::value("--scene", e.to_string()).into(),
        }
    }

    /// The window, the thread that presents to it, and the screenshot renderer.
    struct Gfx {
        window: Arc<Window>,
        /// The GPU context (its device and queue are shared with the presenter).
        gpu: Gpu,
        /// The surface's size in pixels.
        size: UVec2,
        presenter: Presenter,
        /// Draws screenshots (made at the first one, remade when the window's size changed).
        shots: Option<OffscreenRenderer>,
    }

    /// What the presenting thread is asked to do.
    enum Present {
        /// Draw this frame and present it.
        Frame(Box<FrameInput>, Camera, UVec2),
        /// The window was resized: reconfigure the surface.
        Resize(u32, u32),
    }

    /// Pipelined presentation (Bevy's pipelined rendering, in small): a thread of its own
    /// owns the surface and draws and presents each frame's snapshot while the window's
    /// thread advances the simulation for the next one. On the software adapter a frame's
    /// drawing and presenting take 8–10 ms and a doorway detection 4–10 ms at 2 Hz; done
    /// one after the other in one thread, frames with a detection could not make the 60 Hz
    /// deadline (57.4 fps while retraining with assistance on, 59.1–59.4 presented apart);
    /// on two cores the two now overlap. At most one frame waits in the channel, so the
    /// picture is never more than a frame behind.
    struct Presenter {
        tx: Option<std::sync::mpsc::SyncSender<Present>>,
        thread: Option<std::thread::JoinHandle<()>>,
        /// The presenting thread's failure, for the window's thread to report.
        error: Arc<std::sync::Mutex<Option<anyhow::Error>>>,
    }

    impl Presenter {
        fn spawn(
            window: Arc<Window>,
            gpu: Gpu,
            surface: wgpu::Surface<'static>,
            mut config: wgpu::SurfaceConfiguration,
            mut renderer: SceneRenderer,
        ) -> anyhow::Result<Self> {
            let (tx, rx) = std::sync::mpsc::sync_channel::<Present>(1);
            let error = Arc::new(std::sync::Mutex::new(None));
            let slot = error.clone();
            let thread = std::thread::Builder::new()
                .name("blendchair present".into())
                .spawn(move || {
                    for m in rx {
                        let r = match m {
                            Present::Resize(w, h) => {
                                config.width = w;
                                config.height = h;
                                surface.configure(&gpu.device, &config);
                                Ok(())
                            }
                            Present::Frame(frame, camera, size) => present(
                                &window,
                                &gpu,
                                &surface,
                                &config,
                                &mut renderer,
                                &frame,
                                &camera,
                                size,
                            ),
                        };
                        if let Err(e) = r {
                            slot.lock()
                                .unwrap_or_else(|p| p.into_inner())
                                .get_or_insert(e);
                            return;
                        }
                    }
                })
                .context("starting the presenting thread")?;
            Ok(Self {
                tx: Some(tx),
                thread: Some(thread),
                error,
            })
        }

        /// Hands a message to the presenting thread (waiting while it is a frame behind);
        /// its failure if it has stopped.
        fn send(&self, m: Present) -> anyhow::Result<()> {
            if let Some(e) = self.error.lock().unwrap_or_else(|p| p.into_inner()).take() {
                return Err(e);
            }
            let sent = self.tx.as_ref().is_some_and(|tx| tx.send(m).is_ok());
            if sent {
                Ok(())
            } else {
                Err(self
                    .error
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .take()
                    .unwrap_or_else(|| anyhow!("the presenting thread stopped")))
            }
        }
    }

    impl Drop for Presenter {
        /// Lets the presenting thread finish the frame in hand, then stops it.
        fn drop(&mut self) {
            self.tx = None;
            if let Some(t) = self.thread.take() {
                let _ = t.join();
            }
        }
    }

    /// Draws one frame into the surface's next texture and presents it.
    #[allow(clippy::too_many_arguments)]
    fn present(
        window: &Window,
        gpu: &Gpu,
        surface: &wgpu::Surface<'static>,
        config: &wgpu::SurfaceConfiguration,
        renderer: &mut SceneRenderer,
        frame: &FrameInput,
        camera: &Camera,
        size: UVec2,
    ) -> anyhow::Result<()> {
        let texture = match surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
                return Ok(());
            }
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                surface.configure(&gpu.device, config);
                return Ok(());
            }
            other => return Err(anyhow!("the window's surface failed: {other:?}")),
        };
        let view = texture
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        let cmd = renderer.draw(gpu, &view, size, camera, frame);
        gpu.queue.submit([cmd]);
        window.pre_present_notify();
        gpu.queue.present(texture);
        Ok(())
    }

    /// The window loop's state around the session.
    struct App {
        session: LiveSession,
        #[cfg(feature = "gamepad")]
        pad: Option<blendchair::input::gamepad::pad::Gamepad>,
        #[cfg(feature = "gamepad")]
        stick: blendchair::input::gamepad::StickParams,
        gfx: Option<Gfx>,
        size: UVec2,
        last: Option<Instant>,
        next_frame: Instant,
        /// The cap asked for the next redraw (in `about_to_wait`); a redraw the window
        /// system asks for is drawn but not counted in `rate`.
        paced: bool,
        /// One frame per this period at most (`--max-fps`).
        frame_period: Duration,
        frames: u64,
        max_frames: Option<u64>,
        frame_time_total: Duration,
        rate: blendchair::live::fixed_step::FrameRate,
        started: Option<Instant>,
        adapter: String,
        error: Option<anyhow::Error>,
        /// The status line last printed to stderr (each new one is printed once: a log of
        /// the session beside the HUD, and what the window test reads).
        printed: String,
    }

    impl App {
        /// `stick`: the configuration's stick shaping (`None`: from the chair's limits).
        fn new(
            args: &DriveArgs,
            session: LiveSession,
            #[cfg_attr(not(feature = "gamepad"), allow(unused_variables))] stick: Option<
                blendchair::input::gamepad::StickParams,
            >,
        ) -> Self {
            #[cfg(feature = "gamepad")]
            let mut session = session;
            #[cfg(feature = "gamepad")]
            let pad = match blendchair::input::gamepad::pad::Gamepad::open() {
                Ok(p) => Some(p),
                Err(e) => {
                    eprintln!("{e}; the keyboard drives");
                    None
                }
            };
            #[cfg(feature = "gamepad")]
            session.set_message(match pad.as_ref().and_then(|p| p.name.clone()) {
                Some(n) => format!("gamepad: {n}"),
                None => "no gamepad: the keyboard drives".to_string(),
            });
            #[cfg(feature = "gamepad")]
            let stick = stick.unwrap_or_else(|| {
                blendchair::input::gamepad::StickParams::for_chair(&session.sim().config().chair)
            });
            Self {
                session,
                #[cfg(feature = "gamepad")]
                pad,
                #[cfg(feature = "gamepad")]
                stick,
                gfx: None,
                size: UVec2::new(args.width, args.height),
                last: None,
                next_frame: Instant::now(),
                paced: false,
                frame_period: Duration::from_secs_f64(1.0 / args.max_fps),
                frames: 0,
                max_frames: args.frames,
                frame_time_total: Duration::ZERO,
                rate: Default::default(),
                started: None,
                adapter: String::new(),
                error: None,
                printed: String::new(),
            }
        }

        fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
            self.error.get_or_insert(e);
            event_loop.exit();
        }

        /// Acts on what the session says after an input.
        fn follow(&mut self, event_loop: &ActiveEventLoop, flow: Result<Flow, LiveError>) {
            match flow {
                Ok(Flow::Continue) => {}
                Ok(Flow::Quit) => event_loop.exit(),
                Err(e) => self.fail(event_loop, session_error(e)),
            }
        }

        fn create_gfx(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<Gfx> {
            let attrs = Window::default_attributes()
                .with_title(format!("blendchair — {}", self.session.scene().name()))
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
            let size = UVec2::new(config.width, config.height);
            let presenter =
                Presenter::spawn(window.clone(), gpu.clone(), surface, config, renderer)?;
            Ok(Gfx {
                window,
                gpu,
                size,
                presenter,
                shots: None,
            })
        }

        /// Reads the gamepad into the session (feature `gamepad`).
        #[cfg(feature = "gamepad")]
        fn read_pad(&mut self, event_loop: &ActiveEventLoop) {
            let Some(pad) = self.pad.as_mut() else {
                return;
            };
            let actions = pad.poll();
            let command = pad.state.command(&self.stick);
            self.session.set_pad(pad.state.connected, command);
            for a in actions {
                let flow = self.session.handle(a);
                self.follow(event_loop, flow);
            }
        }

        fn frame(&mut self, event_loop: &ActiveEventLoop) {
            let work = Instant::now();
            let now = Instant::now();
            self.started.get_or_insert(now);
            let elapsed = self.last.map_or(Duration::ZERO, |t| now - t);
            self.last = Some(now);
            // Only the frames the cap paced count toward the rate: a redraw the window
            // system asks for (the window first shown, or exposed) comes between two of them,
            // and counted it made a short `--frames` run read up to 0.2 fps above the cap.
            if std::mem::take(&mut self.paced) {
                self.rate
                    .frame(now, self.session.retrainer().is_some_and(|r| r.busy()));
            }
            #[cfg(feature = "gamepad")]
            self.read_pad(event_loop);
            self.session.advance(elapsed);
            if self.session.message() != self.printed {
                self.printed = self.session.message().to_string();
                eprintln!("{}", self.printed);
            }
            if let Err(e) = self.draw() {
                self.fail(event_loop, e);
                return;
            }
            if self.session.take_screenshot_request() {
                match self.screenshot() {
                    Ok(img) => {
                        // The session writes it and says where (or why not) in the HUD.
                        let _ = self.session.save_screenshot(&img);
                    }
                    Err(e) => self
                        .session
                        .set_message(format!("cannot take a screenshot: {e}")),
                }
            }
            self.frame_time_total += work.elapsed();
            self.frames += 1;
            if self.max_frames.is_some_and(|n| self.frames >= n) {
                event_loop.exit();
            }
        }

        /// The frame the window shows, drawn again offscreen at the window's size (a frame is
        /// a pure function of its input, camera and style, so it is the same picture).
        fn screenshot(&mut self) -> anyhow::Result<RgbaImage> {
            let frame = self.frame_input();
            let g = self.gfx.as_mut().ok_or_else(|| anyhow!("no window yet"))?;
            let size = g.size;
            if g.shots.as_ref().is_none_or(|s| s.size() != size) {
                g.shots = Some(OffscreenRenderer::with_gpu(
                    g.gpu.clone(),
                    size.x,
                    size.y,
                    Style::default(),
                )?);
            }
            let shots = g.shots.as_mut().expect("made above");
            let camera = Camera::fit_scene(self.session.scene(), size);
            Ok(shots.render(&camera, &frame)?)
        }

        /// What this frame shows: the simulation and the session's HUD lines.
        fn frame_input(&self) -> FrameInput {
            let mut frame = FrameInput::from_sim(self.session.sim());
            frame.hud.lines.extend(self.session.hud_lines());
            frame
        }

        fn draw(&mut self) -> anyhow::Result<()> {
            let frame = self.frame_input();
            let Some(g) = self.gfx.as_mut() else {
                return Ok(());
            };
            let camera = Camera::fit_scene(self.session.scene(), g.size);
            g.presenter
                .send(Present::Frame(Box::new(frame), camera, g.size))
        }
    }

    impl ApplicationHandler for App {
        fn resumed(&mut self, event_loop: &ActiveEventLoop) {
            if self.gfx.is_some() {
                return;
            }
            match self.create_gfx(event_loop) {
                Ok(g) => {
                    // The cap's grid starts at the first frame, not at the loop's
                    // creation (the window and the GPU take a while).
                    self.next_frame = Instant::now();
                    g.window.request_redraw();
                    self.gfx = Some(g);
                }
                Err(e) => self.fail(event_loop, e),
            }
        }

        fn window_event(
            &mut self,
            event_loop: &ActiveEventLoop,
            _id: WindowId,
            event: WindowEvent,
        ) {
            match event {
                WindowEvent::CloseRequested => event_loop.exit(),
                WindowEvent::Resized(s) => {
                    if let Some(g) = self.gfx.as_mut()
                        && s.width > 0
                        && s.height > 0
                    {
                        g.size = UVec2::new(s.width, s.height);
                        if let Err(e) = g.presenter.send(Present::Resize(s.width, s.height)) {
                            self.fail(event_loop, e);
                        }
                    }
                }
                WindowEvent::Focused(false) => self.session.release_keys(),
                WindowEvent::KeyboardInput { event, .. } => {
                    let Some(key) = key_from_physical(event.physical_key) else {
                        return;
                    };
                    let down = event.state == ElementState::Pressed;
                    let flow = self.session.key(key, down, event.repeat);
                    self.follow(event_loop, flow);
                }
                WindowEvent::RedrawRequested => self.frame(event_loop),
                _ => {}
            }
        }

        fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
            let now = Instant::now();
            if now >= self.next_frame {
                self.next_frame = blendchair::live::fixed_step::next_frame_deadline(
                    self.next_frame,
                    now,
                    self.frame_period,
                );
                if let Some(g) = &self.gfx {
                    g.window.request_redraw();
                    self.paced = true;
                }
            }
            event_loop.set_control_flow(ControlFlow::WaitUntil(self.next_frame));
        }
    }
}
