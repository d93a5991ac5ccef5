//! What a live session replays instead of live input: a run log (`run --log`) or a recorded
//! demonstration.
//!
//! A demonstration is replayed as it was driven: its recorded user commands (`v_cmd`,
//! `omega_cmd`, one per control tick) become the [`UserCommand`]s of a fresh simulation of
//! the demonstration's scene that starts at rest at its sidecar's `start` pose, the first row
//! at t = 0 and each later one at its time since the first. The simulation is deterministic
//! given its scene, seed and inputs, so a demonstration recorded from rest is re-driven along
//! the same path (a test holds it to a millimetre). One whose recording began while the chair
//! was moving starts here from rest, and its replay runs close to, not on, the recording.
//! Demonstrations do not record the assistance button, so a replay drives without it.
//!
//! [`ReplaySource::load`] tells the two kinds of file apart by their header: a demonstration
//! has `v_cmd` and `omega_cmd` (and needs its `NAME.json` sidecar), a run log `user_v`.

use std::path::Path;
use std::sync::Arc;

use crate::InputError;
use crate::chair::ChairParams;
use crate::input::scripted::Replay;
use crate::input::{UserCommand, UserModel, UserSpec};
use crate::learning::demo::{self, Demo};

/// What to replay.
#[derive(Debug, Clone)]
pub enum ReplaySource {
    /// The user columns of a run log.
    Log(UserSpec),
    /// A recorded demonstration, from its start pose.
    Demo(Arc<Demo>),
}

impl ReplaySource {
    /// Reads (and checks) a run log or a demonstration, told apart by the CSV header.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let text = crate::error::read_text(path, "replay file")?;
        let header: Vec<&str> = text
            .lines()
            .next()
            .unwrap_or("")
            .split(',')
            .map(str::trim)
            .collect();
        let has = |c: &str| header.contains(&c);
        if has("v_cmd") && has("omega_cmd") {
            let demo = demo::load_demo(path)?;
            Self::demo(Arc::new(demo))
        } else if has("user_v") {
            let spec = UserSpec::parse("replay", None, Some(path), None)?;
            // Read and check it now, so a bad log is refused before a window opens.
            spec.build()?;
            Ok(Self::Log(spec))
        } else {
            Err(InputError::at(
                path,
                "line 1 (header)",
                "expected a demonstration (columns t,x,y,theta,v_cmd,omega_cmd,… with its NAME.json sidecar, as `drive --record` and `teach` write) or a run log (columns t,user_v,user_omega,user_assist,… as `run --log` writes)",
            ))
        }
    }

    /// A demonstration to replay; refused without rows.
    pub fn demo(demo: Arc<Demo>) -> Result<Self, InputError> {
        if demo.rows.is_empty() {
            return Err(InputError::new(
                &demo.path,
                "the demonstration has no rows to replay",
            ));
        }
        Ok(Self::Demo(demo))
    }

    /// A short name for the HUD: the demonstration's or the log's file stem.
    pub fn name(&self) -> String {
        match self {
            Self::Demo(d) => d.name.clone(),
            Self::Log(spec) => match &spec.kind {
                crate::input::UserKind::Replay(p) => p
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                _ => spec.name(),
            },
        }
    }

    /// The input source of a simulation that replays this (`chair` and `control_hz` are the
    /// run's).
    pub fn user(
        &self,
        chair: &ChairParams,
        control_hz: f32,
    ) -> Result<Box<dyn UserModel>, InputError> {
        match self {
            Self::Log(spec) => spec.build_for(chair, control_hz),
            Self::Demo(d) => Ok(Box::new(
                Replay::from_commands(demo_commands(d))
                    .ok_or_else(|| InputError::new(&d.path, "no rows to replay"))?,
            )),
        }
    }
}

/// A demonstration's user commands, timed from its first row.
pub fn demo_commands(demo: &Demo) -> Vec<(f32, UserCommand)> {
    let t0 = demo.rows.first().map_or(0.0, |r| r.t);
    demo.rows
        .iter()
        .map(|r| ((r.t - t0) as f32, UserCommand::drive(r.v_cmd, r.omega_cmd)))
        .collect()
}
