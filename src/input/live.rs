//! Live input: a person at the keyboard or gamepad, fed into the simulation.
//!
//! The window loop reads the devices and writes the latest [`LiveSample`] into a shared
//! [`LiveCell`], stamped with the simulation time it was read at; [`LiveInput`] is the
//! [`UserModel`] the simulation polls at its 20 Hz control rate. [`InputMux`] picks the
//! source: the gamepad while one is connected, the keyboard otherwise.
//!
//! Safety (issue 8): when the pad disconnects, or its samples stop arriving for
//! [`LiveParams::stale_after_s`] (0.5 s) while the last command was moving the chair,
//! `LiveInput` reports `connected: false`, and the simulation stops the chair at the next
//! control tick (or leaves the planner alone in charge while assistance runs). A fresh
//! sample from a connected device resumes driving.
//!
//! "Stale" is measured in simulation time: the live loop runs the simulation in real time,
//! so 0.5 s of simulation is 0.5 s at the wheel; a loop that stalls long enough for the
//! accumulator to run 0.5 s of ticks without a new sample stops the chair too.

use std::sync::{Arc, Mutex};

use super::{UserCommand, UserModel, UserObservation};

/// What the person asked for besides driving. Keyboard and gamepad map to these.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Action {
    /// Ask for doorway assistance, or end it (a toggle: Cross/South, Space).
    ToggleAssist,
    /// Start recording a demonstration, or stop and ask keep/discard.
    ToggleRecord,
    /// Keep the demonstration that just ended.
    Keep,
    /// Discard the demonstration that just ended.
    Discard,
    /// Put the chair back at the scene's start.
    Reset,
    /// Stop the simulation's clock, or start it again (P; pad: D-pad down).
    TogglePause,
    /// Drive the next scene of the session's set, from its start (Page Down; pad: D-pad
    /// right).
    NextScene,
    /// Drive the previous scene of the set (Page Up; pad: D-pad left).
    PreviousScene,
    /// Save the frame shown as a PNG (F12; pad: R1 / RB).
    Screenshot,
    /// Replay the last kept demonstration from its start, or end the replay that runs (L;
    /// pad: D-pad up).
    ReplayLast,
    /// Leave the window.
    Quit,
}

/// Live-input parameters.
#[derive(
    Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(default, deny_unknown_fields)]
pub struct LiveParams {
    /// A moving command older than this is stale → stop, s (issue 8: 0.5 s).
    pub stale_after_s: f32,
    /// |v| (m/s) or |ω| (rad/s) above this counts as moving.
    pub moving_epsilon: f32,
}

impl Default for LiveParams {
    fn default() -> Self {
        Self {
            stale_after_s: 0.5,
            moving_epsilon: 1e-3,
        }
    }
}

/// The latest input, as the window loop read it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LiveSample {
    /// The command the device gave.
    pub command: UserCommand,
    /// Simulation time the sample was read at, s.
    pub stamp: f32,
}

/// The cell the window loop writes and [`LiveInput`] reads.
#[derive(Debug, Clone, Default)]
pub struct LiveCell(Arc<Mutex<LiveSample>>);

impl LiveCell {
    /// An empty cell (a default, disconnected sample).
    pub fn new() -> Self {
        Self::default()
    }

    /// Writes the latest sample.
    pub fn set(&self, sample: LiveSample) {
        *self.0.lock().unwrap_or_else(|p| p.into_inner()) = sample;
    }

    /// The latest sample.
    pub fn get(&self) -> LiveSample {
        *self.0.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// Whether a sample is fit to drive at simulation time `t`; `connected: false` when the
/// device is gone, or the sample is stale while moving.
pub fn checked_command(sample: LiveSample, t: f32, p: &LiveParams) -> UserCommand {
    let c = sample.command;
    let moving = c.v.abs() > p.moving_epsilon || c.omega.abs() > p.moving_epsilon;
    let stale = moving && t - sample.stamp > p.stale_after_s;
    if !c.connected || stale || !c.is_usable() {
        UserCommand {
            v: 0.0,
            omega: 0.0,
            assist: c.assist,
            connected: false,
        }
    } else {
        c
    }
}

/// The [`UserModel`] of a person at a live device.
pub struct LiveInput {
    /// Where the window loop writes the latest sample.
    pub cell: LiveCell,
    /// Staleness and motion thresholds.
    pub params: LiveParams,
}

impl LiveInput {
    /// A live input reading `cell`.
    pub fn new(cell: LiveCell, params: LiveParams) -> Self {
        Self { cell, params }
    }
}

impl UserModel for LiveInput {
    fn name(&self) -> &str {
        "live"
    }

    fn command(&mut self, obs: &UserObservation) -> UserCommand {
        checked_command(self.cell.get(), obs.t, &self.params)
    }
}

/// Which device drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The keyboard drives.
    Keyboard,
    /// A connected gamepad drives.
    Gamepad,
    /// The pad that was driving is gone, and the keyboard has not taken over.
    Lost,
}

/// Chooses between the keyboard and a gamepad: the pad while connected; after the pad
/// that was driving disconnects, nothing (stop) until it reconnects or a drive key is
/// pressed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InputMux {
    pad_connected: bool,
    pad_lost: bool,
}

impl InputMux {
    /// The pad connected or disconnected.
    pub fn set_pad_connected(&mut self, connected: bool) {
        if self.pad_connected && !connected {
            self.pad_lost = true;
        }
        if connected {
            self.pad_lost = false;
        }
        self.pad_connected = connected;
    }

    /// A drive key went down: the keyboard takes over from a lost pad.
    pub fn keyboard_used(&mut self) {
        self.pad_lost = false;
    }

    /// Which device drives now.
    pub fn source(&self) -> Source {
        match (self.pad_connected, self.pad_lost) {
            (true, _) => Source::Gamepad,
            (false, true) => Source::Lost,
            (false, false) => Source::Keyboard,
        }
    }

    /// The sample to write: the chosen device's (v, ω), the assist toggle, stamped `t`.
    pub fn sample(
        &self,
        keyboard: (f32, f32),
        pad: (f32, f32),
        assist: bool,
        t: f32,
    ) -> LiveSample {
        let ((v, omega), connected) = match self.source() {
            Source::Gamepad => (pad, true),
            Source::Keyboard => (keyboard, true),
            Source::Lost => ((0.0, 0.0), false),
        };
        LiveSample {
            command: UserCommand {
                v,
                omega,
                assist,
                connected,
            },
            stamp: t,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(v: f32, omega: f32, stamp: f32) -> LiveSample {
        LiveSample {
            command: UserCommand::drive(v, omega),
            stamp,
        }
    }

    #[test]
    fn stale_only_while_moving() {
        let p = LiveParams::default();
        // Fresh and moving: passes through.
        assert_eq!(
            checked_command(sample(0.5, 0.1, 1.0), 1.4, &p),
            UserCommand::drive(0.5, 0.1)
        );
        // 0.51 s old and moving: stale → disconnected, zero speeds.
        let c = checked_command(sample(0.5, 0.1, 1.0), 1.51, &p);
        assert!(!c.connected && c.v == 0.0 && c.omega == 0.0);
        // Old but at rest: still connected (a centred stick sends nothing).
        assert!(checked_command(sample(0.0, 0.0, 1.0), 9.0, &p).connected);
        // A disconnected device is never usable, and NaN speeds are refused.
        let mut s = sample(0.5, 0.0, 1.0);
        s.command.connected = false;
        assert!(!checked_command(s, 1.0, &p).connected);
        assert!(!checked_command(sample(f32::NAN, 0.0, 1.0), 1.0, &p).connected);
    }

    #[test]
    fn mux_stops_after_the_driving_pad_is_lost() {
        let mut m = InputMux::default();
        assert_eq!(m.source(), Source::Keyboard);
        m.set_pad_connected(true);
        assert_eq!(
            m.sample((0.3, 0.0), (0.8, 0.2), false, 0.0).command,
            UserCommand::drive(0.8, 0.2)
        );
        m.set_pad_connected(false);
        assert_eq!(m.source(), Source::Lost);
        assert!(
            !m.sample((0.3, 0.0), (0.8, 0.2), false, 0.0)
                .command
                .connected
        );
        m.keyboard_used();
        assert_eq!(m.sample((0.3, 0.0), (0.0, 0.0), true, 2.0).command.v, 0.3);
        m.set_pad_connected(false);
        assert_eq!(m.source(), Source::Keyboard);
        m.set_pad_connected(true);
        m.set_pad_connected(false);
        m.set_pad_connected(true);
        assert_eq!(m.source(), Source::Gamepad);
    }
}
