//! sensor_msgs/Joy → the user's command, with the `drive` command's stick mapping
//! ([`crate::input::gamepad::stick_to_command`]: dead zone, response curve, the chair's
//! limits) and its assistance toggle (Cross / A pressed: ask for assistance, or end it).
//!
//! ROS's `joy_node` reports the left stick as `axes[0]` (left **positive**) and `axes[1]`
//! (up positive), and Cross / A as `buttons[0]` on the common pads (Xbox, PS4/PS5 with
//! `joy_linux`); all three indices are settable ([`JoyMap`]). gilrs reports x right
//! positive, so the horizontal axis is negated before the shared mapping.
//!
//! The button is an edge-triggered toggle as in `drive`: holding it does nothing more; a
//! message that lacks the axis or button index keeps the stick centred and the button up.

use crate::input::gamepad::{StickParams, stick_to_command};

use super::msg::Joy;

/// Which Joy axes and button drive the chair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JoyMap {
    /// Axis for ω: the left stick's horizontal, left positive (joy_node: 0).
    pub axis_turn: usize,
    /// Axis for v: the left stick's vertical, up positive (joy_node: 1).
    pub axis_forward: usize,
    /// Button that toggles assistance: Cross / A (joy_node: 0).
    pub button_assist: usize,
}

impl Default for JoyMap {
    fn default() -> Self {
        Self {
            axis_turn: 0,
            axis_forward: 1,
            button_assist: 0,
        }
    }
}

/// The stick's (v, ω) for one Joy message: ROS's left-positive horizontal axis is turned
/// into gilrs' right-positive one, so stick left gives ω > 0 (counter-clockwise), as in `drive`.
pub fn joy_command(joy: &Joy, map: &JoyMap, stick: &StickParams) -> (f32, f32) {
    let axis = |i: usize| joy.axes.get(i).copied().unwrap_or(0.0);
    stick_to_command(-axis(map.axis_turn), axis(map.axis_forward), stick)
}

/// Whether the assistance button is down in this message.
pub fn assist_pressed(joy: &Joy, map: &JoyMap) -> bool {
    joy.buttons.get(map.button_assist).is_some_and(|&b| b != 0)
}

/// The assistance toggle across Joy messages: flips on each press (button up → down).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AssistToggle {
    /// Assistance is asked for.
    pub on: bool,
    was_down: bool,
}

impl AssistToggle {
    /// Applies a message's button state; returns whether assistance is now on.
    pub fn update(&mut self, down: bool) -> bool {
        if down && !self.was_down {
            self.on = !self.on;
        }
        self.was_down = down;
        self.on
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn joy(axes: &[f32], buttons: &[i32]) -> Joy {
        Joy {
            axes: axes.to_vec(),
            buttons: buttons.to_vec(),
            ..Joy::default()
        }
    }

    #[test]
    fn full_forward_is_the_chairs_top_speed_and_left_turns_counter_clockwise() {
        let p = StickParams::default();
        let (v, w) = joy_command(&joy(&[0.0, 1.0], &[]), &JoyMap::default(), &p);
        assert!((v - p.max_forward_speed).abs() < 1e-6 && w == 0.0);
        // joy_node: stick left is axes[0] = +1 → ω > 0 (CCW), the same as gilrs x = −1.
        let (v, w) = joy_command(&joy(&[1.0, 0.0], &[]), &JoyMap::default(), &p);
        assert_eq!(v, 0.0);
        assert!((w - p.max_angular_speed).abs() < 1e-6);
        assert_eq!((v, w), stick_to_command(-1.0, 0.0, &p));
        // Back, half right: the reverse limit and the shared response curve.
        let (v, w) = joy_command(&joy(&[-0.5, -1.0], &[]), &JoyMap::default(), &p);
        assert_eq!((v, w), stick_to_command(0.5, -1.0, &p));
        assert!((v + p.max_reverse_speed).abs() < 1e-6 && w < 0.0);
    }

    #[test]
    fn the_dead_zone_and_missing_axes_give_zero() {
        let p = StickParams::default();
        assert_eq!(
            joy_command(&joy(&[0.05, -0.1], &[]), &JoyMap::default(), &p),
            (0.0, 0.0)
        );
        assert_eq!(
            joy_command(&joy(&[], &[]), &JoyMap::default(), &p),
            (0.0, 0.0)
        );
        let map = JoyMap {
            axis_turn: 3,
            axis_forward: 4,
            button_assist: 2,
        };
        let (v, _) = joy_command(&joy(&[0.0, 1.0, 0.0, 0.0, 1.0], &[]), &map, &p);
        assert!((v - p.max_forward_speed).abs() < 1e-6);
        assert!(!assist_pressed(&joy(&[], &[1, 1]), &map));
        assert!(assist_pressed(&joy(&[], &[0, 0, 1]), &map));
    }

    #[test]
    fn the_button_toggles_on_each_press_not_while_held() {
        let mut t = AssistToggle::default();
        assert!(t.update(true));
        assert!(t.update(true), "held: still on");
        assert!(t.update(false));
        assert!(!t.update(true), "second press: off");
        assert!(!t.update(false));
    }
}
