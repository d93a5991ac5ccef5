//! Live driving as a library type: a person drives the simulated chair in real time.
//!
//! [`LiveSession`] owns the behaviour — the simulation, the live input (keyboard and pad
//! through the [`InputMux`](crate::input::live::InputMux) into the
//! [`LiveCell`](crate::input::live::LiveCell)), the demonstration [`Recorder`] (idle →
//! recording → awaiting keep/discard → idle) and reset — and advances the simulation in real
//! time with a [`FixedStep`] accumulator. It needs no window or GPU, so it is tested
//! headless. A front end (the `drive` command) only opens the window, turns its events into
//! the session's keys and actions, and draws.
//!
//! The window toolkit's side lives in `window` (cargo feature `live`, winit): the conversion
//! of winit's key codes to the crate's [`Key`](crate::input::keyboard::Key).
//!
//! With retraining on ([`SessionOptions::retrain`]), keeping a demonstration refits the
//! variance model on a worker thread and swaps it in when done ([`retrain`]); the HUD shows
//! the model's version, the demonstrations per scene and whether the held-out score rose.
//!
//! Guided recording ([`guide`]) walks the paper's protocol: per scene of the set a target
//! count and speed class, shown in the HUD and written into each sidecar. [`replay`] re-drives
//! a run log or a recorded demonstration; [`screenshot`] names and writes PNGs of the frame.

pub mod fixed_step;
pub mod guide;
pub mod recorder;
pub mod replay;
pub mod retrain;
pub mod screenshot;
pub mod session;
#[cfg(feature = "live")]
pub mod window;

pub use fixed_step::FixedStep;
pub use guide::{DEFAULT_DEMOS_PER_SCENE, Guide, GuideParams, Next, Target};
pub use recorder::{Recorder, RecorderState};
pub use replay::ReplaySource;
pub use retrain::{ModelVersion, RetrainEvent, RetrainOptions, Retrainer};
pub use session::{Flow, LiveError, LiveSession, SessionOptions};
