//! Recording a demonstration while driving live: idle → recording → awaiting keep/discard →
//! idle.
//!
//! Recording writes the learning format through [`DemoWriter`] (sidecar first, then one
//! flushed row per control tick, so an interruption keeps what was driven) to the first free
//! `human_<scene>_<NNN>.csv` in the recording directory. When a recording ends the person
//! keeps it (the file is synced) or discards it (the CSV and its sidecar are deleted); a new
//! recording cannot start before that decision. A recording still open when the session
//! ends is kept, so nothing driven is lost silently.
//!
//! The sidecar says how the demonstration was driven: its speed class (what the guide asked
//! for, [`Recorder::set_speed_class`], `mixed` without a guide), the session's notes, the
//! input device that drove it ([`Recorder::drove`], reported each frame) and its exit pose
//! (where the chair was when the recording stopped; see [`DemoMeta::exit`]).

use std::path::{Path, PathBuf};

use crate::learning::demo::{
    DemoMeta, DemoSource, DemoWriter, InputDevice, SpeedClass, sidecar_path,
};
use crate::sim::Sim;

/// Where the recorder stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecorderState {
    /// Not recording.
    Idle,
    /// A demonstration is being written.
    Recording,
    /// A demonstration ended; keep or discard it.
    AwaitingDecision,
}

/// The recording state machine's data.
enum Recording {
    Idle,
    /// Being written to this CSV.
    Active(PathBuf),
    /// Ended; waiting for keep or discard.
    Pending(Box<DemoWriter>),
}

/// The demonstration recorder of a live session.
pub struct Recorder {
    /// Where demonstrations go (`None`: recording is off).
    dir: Option<PathBuf>,
    recording: Recording,
    /// The speed class the next recording is labelled with.
    speed_class: SpeedClass,
    /// The notes every recording's sidecar carries.
    notes: String,
    /// The devices that drove the recording in progress.
    device: Option<InputDevice>,
}

impl Recorder {
    /// A recorder writing into `dir`, or refusing to record without one; every sidecar
    /// carries `notes`.
    pub fn new(dir: Option<PathBuf>, notes: impl Into<String>) -> Self {
        Self {
            dir,
            recording: Recording::Idle,
            speed_class: SpeedClass::Mixed,
            notes: notes.into(),
            device: None,
        }
    }

    /// The speed class the next recording started is labelled with.
    pub fn set_speed_class(&mut self, class: SpeedClass) {
        self.speed_class = class;
    }

    /// `device` drove the chair this frame (counted while recording).
    pub fn drove(&mut self, device: InputDevice) {
        if matches!(self.recording, Recording::Active(_)) {
            self.device = Some(self.device.map_or(device, |d| d.and(device)));
        }
    }

    /// The demonstration awaiting keep or discard, if one does.
    pub fn pending_path(&self) -> Option<&Path> {
        match &self.recording {
            Recording::Pending(w) => Some(w.path()),
            _ => None,
        }
    }

    /// The recording directory, if recording is on.
    pub fn dir(&self) -> Option<&Path> {
        self.dir.as_deref()
    }

    /// Where the recorder stands.
    pub fn state(&self) -> RecorderState {
        match self.recording {
            Recording::Idle => RecorderState::Idle,
            Recording::Active(_) => RecorderState::Recording,
            Recording::Pending(_) => RecorderState::AwaitingDecision,
        }
    }

    /// Starts a recording (idle), ends it and asks keep/discard (recording), or reminds the
    /// person to decide first (awaiting). Returns the new status message, `None` to keep the
    /// current one.
    pub fn toggle(&mut self, sim: &mut Sim) -> Option<String> {
        let Some(dir) = self.dir.clone() else {
            return Some("recording needs --record DIR".into());
        };
        match std::mem::replace(&mut self.recording, Recording::Idle) {
            Recording::Idle => {
                let scene = sim.scene();
                let path = next_demo_path(&dir, scene.name());
                let mut meta = DemoMeta::new(
                    scene.name(),
                    sim.pose(),
                    self.speed_class,
                    DemoSource::Human,
                );
                meta.notes = self.notes.clone();
                match DemoWriter::create(&path, &meta) {
                    Ok(w) => {
                        sim.start_recording(w);
                        self.device = None;
                        let message = match self.speed_class {
                            SpeedClass::Mixed => format!("recording {}", file_name(&path)),
                            c => format!("recording {} ({})", file_name(&path), c.name()),
                        };
                        self.recording = Recording::Active(path);
                        Some(message)
                    }
                    Err(e) => Some(format!("cannot record to {}: {e}", path.display())),
                }
            }
            Recording::Active(path) => {
                let (writer, err) = sim.stop_recording();
                let mut message = err.map(|e| format!("recording failed: {e}"));
                match writer {
                    Some(mut w) => {
                        let meta = w.meta_mut();
                        meta.exit = Some(sim.pose());
                        meta.device = self.device.take();
                        message = Some(format!(
                            "{} rows: enter/K/square keeps, delete/X/circle discards",
                            w.rows()
                        ));
                        self.recording = Recording::Pending(Box::new(w));
                    }
                    None => discard(&path),
                }
                message
            }
            pending @ Recording::Pending(_) => {
                self.recording = pending;
                Some("keep (enter/K/square) or discard (delete/X/circle) the last demonstration first".into())
            }
        }
    }

    /// Keeps (syncs) or discards (deletes) the demonstration awaiting a decision; nothing
    /// otherwise. Returns the new status message (`None` to keep the current one) and the
    /// demonstration's CSV when it was kept.
    pub fn decide(&mut self, keep: bool) -> Option<(String, Option<PathBuf>)> {
        let Recording::Pending(w) = std::mem::replace(&mut self.recording, Recording::Idle) else {
            return None;
        };
        let path = w.path().to_path_buf();
        Some(if keep {
            match w.finish() {
                Ok(n) => (format!("kept {} ({n} rows)", file_name(&path)), Some(path)),
                Err(e) => (format!("cannot finish {}: {e}", path.display()), None),
            }
        } else {
            drop(w);
            discard(&path);
            (format!("discarded {}", file_name(&path)), None)
        })
    }

    /// Ends the session's recording: an open or undecided demonstration is kept. Returns what
    /// happened to it, if there was one.
    pub fn finish_on_exit(&mut self, sim: &mut Sim) -> Option<String> {
        if matches!(self.recording, Recording::Active(_)) {
            self.toggle(sim);
        }
        let Recording::Pending(w) = std::mem::replace(&mut self.recording, Recording::Idle) else {
            return None;
        };
        let path = w.path().to_path_buf();
        Some(match w.finish() {
            Ok(n) => format!("kept the open demonstration {} ({n} rows)", path.display()),
            Err(e) => format!("cannot finish {}: {e}", path.display()),
        })
    }
}

/// The first free `human_<scene>_<NNN>.csv` in `dir`.
pub fn next_demo_path(dir: &Path, scene: &str) -> PathBuf {
    (1..)
        .map(|n| dir.join(format!("human_{scene}_{n:03}.csv")))
        .find(|p| !p.exists())
        .expect("some number is free")
}

/// A path's file name, for status messages.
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
