//! The keyboard as a joystick: pure functions from keys to commands and actions.
//!
//! | key | does |
//! |---|---|
//! | ↑ / W, ↓ / S | forward / reverse at [`KeyboardParams`]' speeds |
//! | ← / A, → / D | turn left / right |
//! | Space | ask for assistance, or end it (the pad's Cross/South) |
//! | R | start / stop recording a demonstration |
//! | Enter / K | keep the demonstration that just ended |
//! | Delete / X | discard it |
//! | Backspace | reset the scene (the pad's Start) |
//! | P | pause / resume |
//! | Page Down / Page Up | next / previous scene of the set |
//! | L | replay the last kept demonstration, or end the replay |
//! | F12 | save the frame as a PNG (screenshot) |
//! | Esc | quit |
//!
//! The mapping is over the crate's own [`Key`], so the simulation's input path knows nothing
//! of windows; the window toolkit's key codes are converted to it with the window code
//! (`blendchair::live::window`, feature `live`).

use super::live::Action;

/// The physical keys the mapping knows (US layout positions), independent of any window
/// toolkit. Keys the mapping ignores have no `Key`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Key {
    /// ↑
    ArrowUp,
    /// ↓
    ArrowDown,
    /// ←
    ArrowLeft,
    /// →
    ArrowRight,
    /// W
    W,
    /// A
    A,
    /// S
    S,
    /// D
    D,
    /// Space bar
    Space,
    /// R
    R,
    /// Enter (main block)
    Enter,
    /// Enter (numeric keypad)
    NumpadEnter,
    /// K
    K,
    /// Delete
    Delete,
    /// X
    X,
    /// Backspace
    Backspace,
    /// Esc
    Escape,
    /// P
    P,
    /// Page Up
    PageUp,
    /// Page Down
    PageDown,
    /// L
    L,
    /// F12
    F12,
}

/// Keyboard driving speeds. Each is a named parameter.
#[derive(
    Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(default, deny_unknown_fields)]
pub struct KeyboardParams {
    /// Forward speed while forward is held, m/s.
    pub forward_speed: f32,
    /// Reverse speed while back is held (positive), m/s.
    pub reverse_speed: f32,
    /// Angular speed while left or right is held, rad/s.
    pub turn_rate: f32,
}

impl Default for KeyboardParams {
    fn default() -> Self {
        Self {
            forward_speed: 0.6,
            reverse_speed: 0.3,
            turn_rate: 0.8,
        }
    }
}

/// A key that drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DriveKey {
    /// ↑ / W: forward.
    Forward,
    /// ↓ / S: reverse.
    Back,
    /// ← / A: turn left.
    Left,
    /// → / D: turn right.
    Right,
}

/// The drive key of a physical key, if it is one.
pub fn drive_key(key: Key) -> Option<DriveKey> {
    match key {
        Key::ArrowUp | Key::W => Some(DriveKey::Forward),
        Key::ArrowDown | Key::S => Some(DriveKey::Back),
        Key::ArrowLeft | Key::A => Some(DriveKey::Left),
        Key::ArrowRight | Key::D => Some(DriveKey::Right),
        _ => None,
    }
}

/// The action of a physical key pressed (not repeated), if it has one.
pub fn action_key(key: Key) -> Option<Action> {
    match key {
        Key::Space => Some(Action::ToggleAssist),
        Key::R => Some(Action::ToggleRecord),
        Key::Enter | Key::NumpadEnter | Key::K => Some(Action::Keep),
        Key::Delete | Key::X => Some(Action::Discard),
        Key::Backspace => Some(Action::Reset),
        Key::Escape => Some(Action::Quit),
        Key::P => Some(Action::TogglePause),
        Key::PageDown => Some(Action::NextScene),
        Key::PageUp => Some(Action::PreviousScene),
        Key::L => Some(Action::ReplayLast),
        Key::F12 => Some(Action::Screenshot),
        _ => None,
    }
}

/// Which drive keys are held.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HeldKeys {
    /// Forward is held.
    pub forward: bool,
    /// Back is held.
    pub back: bool,
    /// Left is held.
    pub left: bool,
    /// Right is held.
    pub right: bool,
}

impl HeldKeys {
    /// A drive key went down or up.
    pub fn set(&mut self, key: DriveKey, down: bool) {
        match key {
            DriveKey::Forward => self.forward = down,
            DriveKey::Back => self.back = down,
            DriveKey::Left => self.left = down,
            DriveKey::Right => self.right = down,
        }
    }

    /// Releases everything (the window lost focus: keys released elsewhere never arrive).
    pub fn clear(&mut self) {
        *self = Self::default();
    }
}

/// The (v, ω) of the held keys: opposite keys cancel.
pub fn keyboard_command(keys: &HeldKeys, p: &KeyboardParams) -> (f32, f32) {
    let v = match (keys.forward, keys.back) {
        (true, false) => p.forward_speed,
        (false, true) => -p.reverse_speed,
        _ => 0.0,
    };
    let omega = match (keys.left, keys.right) {
        (true, false) => p.turn_rate,
        (false, true) => -p.turn_rate,
        _ => 0.0,
    };
    (v, omega)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrows_and_wasd_drive() {
        let p = KeyboardParams::default();
        let mut k = HeldKeys::default();
        assert_eq!(keyboard_command(&k, &p), (0.0, 0.0));
        k.set(drive_key(Key::ArrowUp).unwrap(), true);
        assert_eq!(keyboard_command(&k, &p), (0.6, 0.0));
        k.set(drive_key(Key::A).unwrap(), true);
        assert_eq!(keyboard_command(&k, &p), (0.6, 0.8));
        k.set(drive_key(Key::D).unwrap(), true);
        assert_eq!(
            keyboard_command(&k, &p),
            (0.6, 0.0),
            "left and right cancel"
        );
        k.set(DriveKey::Forward, false);
        k.set(drive_key(Key::S).unwrap(), true);
        k.set(DriveKey::Left, false);
        assert_eq!(keyboard_command(&k, &p), (-0.3, -0.8));
        k.clear();
        assert_eq!(keyboard_command(&k, &p), (0.0, 0.0));
        assert_eq!(drive_key(Key::Space), None);
    }

    #[test]
    fn action_keys() {
        assert_eq!(action_key(Key::Space), Some(Action::ToggleAssist));
        assert_eq!(action_key(Key::R), Some(Action::ToggleRecord));
        assert_eq!(action_key(Key::Enter), Some(Action::Keep));
        assert_eq!(action_key(Key::NumpadEnter), Some(Action::Keep));
        assert_eq!(action_key(Key::K), Some(Action::Keep));
        assert_eq!(action_key(Key::Delete), Some(Action::Discard));
        assert_eq!(action_key(Key::X), Some(Action::Discard));
        assert_eq!(action_key(Key::Backspace), Some(Action::Reset));
        assert_eq!(action_key(Key::Escape), Some(Action::Quit));
        assert_eq!(action_key(Key::L), Some(Action::ReplayLast));
        assert_eq!(action_key(Key::F12), Some(Action::Screenshot));
        assert_eq!(action_key(Key::ArrowUp), None);
        // The new keys drive nothing.
        assert_eq!(drive_key(Key::L), None);
        assert_eq!(drive_key(Key::F12), None);
    }
}
