//! The gamepad: pure functions from axis values and buttons to commands and actions, and
//! (with the `gamepad` cargo feature) the gilrs bridge.
//!
//! Left stick: forward/back → v, left/right → ω (left positive, CCW), each axis through a
//! dead zone and a power response curve, scaled to the chair's limits and saturated.
//!
//! | button (PS3 / Xbox) | does |
//! |---|---|
//! | Cross / A (South) | ask for assistance, or end it (paper Sec. IV-A) |
//! | Triangle / Y (North) | start / stop recording a demonstration |
//! | Square / X (West) | keep the demonstration that just ended |
//! | Circle / B (East) | discard it |
//! | Start | reset the scene |
//! | Select / Back | quit |
//! | D-pad right / left | next / previous scene of the set |
//! | D-pad down | pause / resume |
//! | D-pad up | replay the last kept demonstration, or end the replay |
//! | R1 / RB (right bumper) | save the frame as a PNG (screenshot) |
//!
//! Building with `--features gamepad` needs `apt-get install pkg-config libudev-dev`.

use super::live::Action;
use crate::chair::ChairParams;

/// Stick shaping and scaling. Each is a named parameter.
#[derive(
    Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(default, deny_unknown_fields)]
pub struct StickParams {
    /// Deflections below this (of 1) read as zero: a centred stick never creeps.
    pub dead_zone: f32,
    /// Response curve exponent: output = ((|x| − dz)/(1 − dz))^exponent, so small
    /// deflections give fine control near zero (1 = linear).
    pub exponent: f32,
    /// Full forward deflection, m/s.
    pub max_forward_speed: f32,
    /// Full back deflection (positive), m/s.
    pub max_reverse_speed: f32,
    /// Full sideways deflection, rad/s.
    pub max_angular_speed: f32,
}

impl Default for StickParams {
    fn default() -> Self {
        Self::for_chair(&ChairParams::default())
    }
}

impl StickParams {
    /// Dead zone 0.12, exponent 2, full deflection = the chair's speed limits.
    pub fn for_chair(chair: &ChairParams) -> Self {
        Self {
            dead_zone: 0.12,
            exponent: 2.0,
            max_forward_speed: chair.max_forward_speed,
            max_reverse_speed: chair.max_reverse_speed,
            max_angular_speed: chair.max_angular_speed,
        }
    }
}

/// One axis through the dead zone and the response curve: sign kept, |output| ≤ 1,
/// non-finite input → 0.
pub fn shape_axis(x: f32, dead_zone: f32, exponent: f32) -> f32 {
    if !x.is_finite() {
        return 0.0;
    }
    let a = x.abs().min(1.0);
    let dz = dead_zone.clamp(0.0, 0.99);
    if a <= dz {
        return 0.0;
    }
    let t = ((a - dz) / (1.0 - dz)).clamp(0.0, 1.0);
    t.powf(exponent.max(0.01)).copysign(x)
}

/// The left stick (x right positive, y up positive, as gilrs reports them) → (v, ω).
pub fn stick_to_command(x: f32, y: f32, p: &StickParams) -> (f32, f32) {
    let fy = shape_axis(y, p.dead_zone, p.exponent);
    let fx = shape_axis(x, p.dead_zone, p.exponent);
    let v = if fy >= 0.0 {
        fy * p.max_forward_speed
    } else {
        fy * p.max_reverse_speed
    };
    // Stick right turns right: negative ω.
    (v, -fx * p.max_angular_speed)
}

/// The pad's buttons the mapping knows (gilrs names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PadButton {
    /// Cross / A.
    South,
    /// Circle / B.
    East,
    /// Triangle / Y.
    North,
    /// Square / X.
    West,
    /// Start.
    Start,
    /// Select / Back.
    Select,
    /// D-pad left.
    DPadLeft,
    /// D-pad right.
    DPadRight,
    /// D-pad down.
    DPadDown,
    /// D-pad up.
    DPadUp,
    /// R1 / RB: the right shoulder button (gilrs: `RightTrigger`; R2 is `RightTrigger2`).
    RightBumper,
    /// Any other button (no action).
    Other,
}

/// The action of a pressed button.
pub fn button_action(b: PadButton) -> Option<Action> {
    match b {
        PadButton::South => Some(Action::ToggleAssist),
        PadButton::North => Some(Action::ToggleRecord),
        PadButton::West => Some(Action::Keep),
        PadButton::East => Some(Action::Discard),
        PadButton::Start => Some(Action::Reset),
        PadButton::Select => Some(Action::Quit),
        PadButton::DPadRight => Some(Action::NextScene),
        PadButton::DPadLeft => Some(Action::PreviousScene),
        PadButton::DPadDown => Some(Action::TogglePause),
        PadButton::DPadUp => Some(Action::ReplayLast),
        PadButton::RightBumper => Some(Action::Screenshot),
        PadButton::Other => None,
    }
}

/// A pad event in the mapping's terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PadEvent {
    /// The left stick's x moved to this value.
    StickX(f32),
    /// The left stick's y moved to this value.
    StickY(f32),
    /// A button went down.
    Pressed(PadButton),
    /// The pad connected.
    Connected,
    /// The pad disconnected.
    Disconnected,
}

/// The pad's state: stick position and connection.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PadState {
    /// The left stick's x, right positive, in [−1, 1].
    pub x: f32,
    /// The left stick's y, up positive, in [−1, 1].
    pub y: f32,
    /// A pad is connected.
    pub connected: bool,
}

impl PadState {
    /// Applies an event; returns the action of a pressed button. A disconnect centres the
    /// stick, so a reconnected pad starts from rest.
    pub fn apply(&mut self, ev: PadEvent) -> Option<Action> {
        match ev {
            PadEvent::StickX(x) => self.x = x,
            PadEvent::StickY(y) => self.y = y,
            PadEvent::Pressed(b) => return button_action(b),
            PadEvent::Connected => self.connected = true,
            PadEvent::Disconnected => *self = Self::default(),
        }
        None
    }

    /// The stick's command.
    pub fn command(&self, p: &StickParams) -> (f32, f32) {
        if self.connected {
            stick_to_command(self.x, self.y, p)
        } else {
            (0.0, 0.0)
        }
    }
}

/// The gilrs bridge (feature `gamepad`).
#[cfg(feature = "gamepad")]
pub mod pad {
    use super::*;
    use gilrs::{Axis, Button, EventType, Gilrs};

    /// A gilrs button in the mapping's terms.
    pub fn pad_button(b: Button) -> PadButton {
        match b {
            Button::South => PadButton::South,
            Button::East => PadButton::East,
            Button::North => PadButton::North,
            Button::West => PadButton::West,
            Button::Start => PadButton::Start,
            Button::Select => PadButton::Select,
            Button::DPadLeft => PadButton::DPadLeft,
            Button::DPadRight => PadButton::DPadRight,
            Button::DPadDown => PadButton::DPadDown,
            Button::DPadUp => PadButton::DPadUp,
            Button::RightTrigger => PadButton::RightBumper,
            _ => PadButton::Other,
        }
    }

    /// A gilrs event in the mapping's terms (`None` for what the mapping ignores).
    pub fn pad_event(ev: &EventType) -> Option<PadEvent> {
        match *ev {
            EventType::AxisChanged(Axis::LeftStickX, v, _) => Some(PadEvent::StickX(v)),
            EventType::AxisChanged(Axis::LeftStickY, v, _) => Some(PadEvent::StickY(v)),
            EventType::ButtonPressed(b, _) => Some(PadEvent::Pressed(pad_button(b))),
            EventType::Connected => Some(PadEvent::Connected),
            EventType::Disconnected => Some(PadEvent::Disconnected),
            _ => None,
        }
    }

    /// The first gamepad, read through gilrs. Logs and carries on without one.
    pub struct Gamepad {
        gilrs: Gilrs,
        /// The pad's stick and connection.
        pub state: PadState,
        /// The connected pad's name, if one is connected.
        pub name: Option<String>,
    }

    impl Gamepad {
        /// Opens gilrs; an error message when the platform's input layer is unusable.
        pub fn open() -> Result<Self, String> {
            let gilrs = Gilrs::new().map_err(|e| format!("gamepad support unavailable: {e}"))?;
            let mut state = PadState::default();
            let mut name = None;
            if let Some((_, g)) = gilrs.gamepads().next() {
                state.connected = true;
                state.x = g.value(Axis::LeftStickX);
                state.y = g.value(Axis::LeftStickY);
                name = Some(g.name().to_string());
            }
            Ok(Self { gilrs, state, name })
        }

        /// Drains pending events; returns the actions of pressed buttons.
        pub fn poll(&mut self) -> Vec<Action> {
            let mut actions = Vec::new();
            while let Some(ev) = self.gilrs.next_event() {
                if matches!(ev.event, EventType::Connected) {
                    self.name = Some(self.gilrs.gamepad(ev.id).name().to_string());
                }
                if let Some(pe) = pad_event(&ev.event) {
                    actions.extend(self.state.apply(pe));
                }
            }
            actions
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn gilrs_events_map_to_pad_events() {
            let code = Button::South.to_nec().unwrap();
            let mut s = PadState::default();
            assert_eq!(s.apply(pad_event(&EventType::Connected).unwrap()), None);
            s.apply(pad_event(&EventType::AxisChanged(Axis::LeftStickY, 1.0, code)).unwrap());
            s.apply(pad_event(&EventType::AxisChanged(Axis::LeftStickX, -1.0, code)).unwrap());
            let p = StickParams::default();
            assert_eq!(s.command(&p), (1.0, 1.2), "full forward and full left");
            let press = |b| pad_event(&EventType::ButtonPressed(b, code));
            assert_eq!(
                s.apply(press(Button::South).unwrap()),
                Some(Action::ToggleAssist)
            );
            assert_eq!(
                s.apply(press(Button::North).unwrap()),
                Some(Action::ToggleRecord)
            );
            assert_eq!(s.apply(press(Button::Start).unwrap()), Some(Action::Reset));
            assert_eq!(
                s.apply(press(Button::DPadUp).unwrap()),
                Some(Action::ReplayLast)
            );
            assert_eq!(
                s.apply(press(Button::RightTrigger).unwrap()),
                Some(Action::Screenshot)
            );
            // R2, L1 and the mode button do nothing.
            assert_eq!(s.apply(press(Button::RightTrigger2).unwrap()), None);
            assert_eq!(s.apply(press(Button::LeftTrigger).unwrap()), None);
            assert_eq!(s.apply(press(Button::Mode).unwrap()), None);
            // Releases, right-stick motion and triggers are ignored.
            assert_eq!(
                pad_event(&EventType::ButtonReleased(Button::South, code)),
                None
            );
            assert_eq!(
                pad_event(&EventType::AxisChanged(Axis::RightStickX, 1.0, code)),
                None
            );
            s.apply(pad_event(&EventType::Disconnected).unwrap());
            assert_eq!(s.command(&p), (0.0, 0.0));
            assert!(!s.connected);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dead_zone_curve_and_saturation() {
        let (dz, e) = (0.12, 2.0);
        assert_eq!(shape_axis(0.0, dz, e), 0.0);
        assert_eq!(
            shape_axis(0.12, dz, e),
            0.0,
            "the dead zone's edge is still zero"
        );
        assert_eq!(shape_axis(-0.1, dz, e), 0.0);
        // Half-way through the live range → 0.5² = 0.25, sign kept.
        let half = dz + (1.0 - dz) * 0.5;
        assert!((shape_axis(half, dz, e) - 0.25).abs() < 1e-6);
        assert!((shape_axis(-half, dz, e) + 0.25).abs() < 1e-6);
        assert_eq!(shape_axis(1.0, dz, e), 1.0);
        assert_eq!(shape_axis(1.7, dz, e), 1.0, "saturates");
        assert_eq!(shape_axis(-3.0, dz, e), -1.0);
        assert_eq!(shape_axis(f32::NAN, dz, e), 0.0);
        // Linear response: exponent 1.
        assert!((shape_axis(half, dz, 1.0) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn stick_scales_to_chair_limits() {
        let p = StickParams::default();
        assert_eq!(stick_to_command(0.0, 1.0, &p), (1.0, 0.0));
        assert_eq!(
            stick_to_command(0.0, -1.0, &p),
            (-0.4, 0.0),
            "reverse is slower"
        );
        assert_eq!(
            stick_to_command(1.0, 0.0, &p),
            (0.0, -1.2),
            "right turns clockwise"
        );
        assert_eq!(stick_to_command(-1.0, 0.0, &p), (0.0, 1.2));
        assert_eq!(stick_to_command(0.05, -0.08, &p), (0.0, 0.0));
        let (v, w) = stick_to_command(2.0, 2.0, &p);
        assert_eq!((v, w), (1.0, -1.2), "saturated");
    }

    #[test]
    fn buttons_and_disconnect() {
        assert_eq!(button_action(PadButton::South), Some(Action::ToggleAssist));
        assert_eq!(button_action(PadButton::North), Some(Action::ToggleRecord));
        assert_eq!(button_action(PadButton::Start), Some(Action::Reset));
        assert_eq!(button_action(PadButton::Other), None);
        assert_eq!(button_action(PadButton::West), Some(Action::Keep));
        assert_eq!(button_action(PadButton::East), Some(Action::Discard));
        assert_eq!(button_action(PadButton::DPadRight), Some(Action::NextScene));
        assert_eq!(
            button_action(PadButton::DPadLeft),
            Some(Action::PreviousScene)
        );
        assert_eq!(
            button_action(PadButton::DPadDown),
            Some(Action::TogglePause)
        );
        assert_eq!(button_action(PadButton::DPadUp), Some(Action::ReplayLast));
        assert_eq!(
            button_action(PadButton::RightBumper),
            Some(Action::Screenshot)
        );
        let mut s = PadState::default();
        s.apply(PadEvent::Connected);
        s.apply(PadEvent::StickY(1.0));
        assert_eq!(s.command(&StickParams::default()).0, 1.0);
        s.apply(PadEvent::Disconnected);
        assert_eq!(s, PadState::default());
        s.apply(PadEvent::Connected);
        assert_eq!(
            s.command(&StickParams::default()),
            (0.0, 0.0),
            "reconnects at rest"
        );
    }
}
