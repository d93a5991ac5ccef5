//! The window toolkit's side of live driving (cargo feature `live`): winit's physical key
//! codes in the crate's own [`Key`] terms. Nothing else in the library names winit.

use winit::keyboard::{KeyCode, PhysicalKey};

use crate::input::keyboard::Key;

/// The crate's key of a winit key code, `None` for a key the mapping ignores.
pub fn key_from_code(code: KeyCode) -> Option<Key> {
    Some(match code {
        KeyCode::ArrowUp => Key::ArrowUp,
        KeyCode::ArrowDown => Key::ArrowDown,
        KeyCode::ArrowLeft => Key::ArrowLeft,
        KeyCode::ArrowRight => Key::ArrowRight,
        KeyCode::KeyW => Key::W,
        KeyCode::KeyA => Key::A,
        KeyCode::KeyS => Key::S,
        KeyCode::KeyD => Key::D,
        KeyCode::Space => Key::Space,
        KeyCode::KeyR => Key::R,
        KeyCode::Enter => Key::Enter,
        KeyCode::NumpadEnter => Key::NumpadEnter,
        KeyCode::KeyK => Key::K,
        KeyCode::Delete => Key::Delete,
        KeyCode::KeyX => Key::X,
        KeyCode::Backspace => Key::Backspace,
        KeyCode::Escape => Key::Escape,
        KeyCode::KeyP => Key::P,
        KeyCode::PageUp => Key::PageUp,
        KeyCode::PageDown => Key::PageDown,
        KeyCode::KeyL => Key::L,
        KeyCode::F12 => Key::F12,
        _ => return None,
    })
}

/// The crate's key of a winit physical key (unidentified keys have none).
pub fn key_from_physical(key: PhysicalKey) -> Option<Key> {
    match key {
        PhysicalKey::Code(code) => key_from_code(code),
        PhysicalKey::Unidentified(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::keyboard::{DriveKey, action_key, drive_key};
    use crate::input::live::Action;

    #[test]
    fn winit_codes_map_to_the_keyboard_mapping() {
        let drive = |c| key_from_code(c).and_then(drive_key);
        assert_eq!(drive(KeyCode::ArrowUp), Some(DriveKey::Forward));
        assert_eq!(drive(KeyCode::KeyW), Some(DriveKey::Forward));
        assert_eq!(drive(KeyCode::KeyS), Some(DriveKey::Back));
        assert_eq!(drive(KeyCode::KeyA), Some(DriveKey::Left));
        assert_eq!(drive(KeyCode::ArrowRight), Some(DriveKey::Right));
        let act = |c| key_from_code(c).and_then(action_key);
        assert_eq!(act(KeyCode::Space), Some(Action::ToggleAssist));
        assert_eq!(act(KeyCode::KeyR), Some(Action::ToggleRecord));
        assert_eq!(act(KeyCode::NumpadEnter), Some(Action::Keep));
        assert_eq!(act(KeyCode::KeyX), Some(Action::Discard));
        assert_eq!(act(KeyCode::Backspace), Some(Action::Reset));
        assert_eq!(act(KeyCode::Escape), Some(Action::Quit));
        assert_eq!(act(KeyCode::KeyP), Some(Action::TogglePause));
        assert_eq!(act(KeyCode::PageDown), Some(Action::NextScene));
        assert_eq!(act(KeyCode::PageUp), Some(Action::PreviousScene));
        assert_eq!(act(KeyCode::KeyL), Some(Action::ReplayLast));
        assert_eq!(act(KeyCode::F12), Some(Action::Screenshot));
        assert_eq!(key_from_code(KeyCode::KeyQ), None);
        assert_eq!(
            key_from_physical(PhysicalKey::Code(KeyCode::KeyK)),
            Some(Key::K)
        );
    }
}
