//! The assistance state machine: `Off → (NoDoorway ⇄ Active) → Reached`, and back to `Off`
//! when the user releases the assistance button.
//!
//! | from | event | to |
//! |---|---|---|
//! | any but `Off` | [`AssistEvent::Released`] | `Off` (goal and reason cleared) |
//! | `Off`, `NoDoorway`, `Looking`, `Active` | [`AssistEvent::GoalFound`] | `Active` (goal set) |
//! | `Active` | [`AssistEvent::GoalHeld`] | `Active` (goal kept; the doorway is out of view) |
//! | `Off`, `NoDoorway`, `Looking` | [`AssistEvent::Look`] | `Looking` (no goal yet: turning in place to find one) |
//! | `Off`, `NoDoorway`, `Looking`, `Active` | [`AssistEvent::NoGoal`] | `NoDoorway` (goal cleared, reason set) |
//! | `Active` | [`AssistEvent::GoalReached`] | `Reached` (time kept) |
//! | `Active` | [`AssistEvent::Stuck`] | `Stuck` (goal kept, reason [`AssistReason::Stuck`]): the chair is stopped |
//! | `Reached` | anything but `Released` | `Reached`: assistance has ended; the user drives |
//! | `Stuck` | anything but `Released` | `Stuck`: the chair stays stopped until the button is released |
//!
//! [`AssistEvent::Note`] records why the latest detection failed without changing state (a
//! tracked goal survives a frame in which the door was not seen).

use serde::Serialize;

use crate::doorway::NoDoorway;
use crate::geom::Pose2;

/// What assistance is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum AssistState {
    /// Not requested: the user drives.
    #[default]
    Off,
    /// Requested, but no doorway (yet): the user drives, and the reason says why.
    NoDoorway,
    /// Requested, no doorway in view yet: turning in place (a bounded look-around,
    /// [`crate::assist::look`]) to find one.
    Looking,
    /// Driving to the goal, blending.
    Active,
    /// The goal was reached: assistance ended; the user drives again.
    Reached,
    /// No progress toward the goal for the named time: the chair is stopped until the
    /// button is released (never pushing on).
    Stuck,
}

impl AssistState {
    /// The state's name in logs and on the HUD (`off`, `no-doorway`, `looking`, `active`,
    /// `reached`, `stuck`).
    pub fn name(self) -> &'static str {
        match self {
            AssistState::Off => "off",
            AssistState::NoDoorway => "no-doorway",
            AssistState::Looking => "looking",
            AssistState::Active => "active",
            AssistState::Reached => "reached",
            AssistState::Stuck => "stuck",
        }
    }
}

/// Why assistance has no goal (or holds one it cannot see).
#[derive(Debug, Clone, PartialEq, Serialize, thiserror::Error)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum AssistReason {
    /// The ground-truth source found no open target doorway in the scene.
    #[error("the scene has no open target doorway")]
    NoTruthDoorway,
    /// The detector found no doorway in the latest frame.
    #[error("{detail}")]
    NotDetected {
        /// The detector's own reason, serialized as its message.
        #[serde(serialize_with = "as_message")]
        detail: NoDoorway,
    },
    /// The tracked doorway was not seen again within the tracker's timeout.
    #[error("the doorway was lost (not seen for {after_s:.0} s)")]
    Lost {
        /// The tracker's loss timeout, s.
        after_s: f32,
    },
    /// The detector's doorway was not usable (not finite).
    #[error("the detected doorway was not usable (not finite)")]
    InvalidDetection,
    /// The goal is held in the world frame: the doorway is out of the camera's view.
    #[error("holding the goal: the doorway is out of the camera's view")]
    HoldingOutOfView,
    /// No doorway in view at the request: looking around for one.
    #[error("no doorway in view: looking around (up to ±{max_deg:.0}°)")]
    LookingAround {
        /// The look-around's largest turn either side, degrees.
        max_deg: f32,
    },
    /// The look-around ended without a doorway; the detector's latest reason.
    #[error(
        "no doorway after looking around ({left_deg:.0}° left, {right_deg:.0}° right{}): {detail}",
        if *refused { "; the rest of the turn swept cells not known free" } else { "" }
    )]
    NotFoundAfterLooking {
        /// How far the chair turned left, degrees.
        left_deg: f32,
        /// How far it turned right, degrees.
        right_deg: f32,
        /// Whether a side's turn stopped short because its swept cells were not known free.
        refused: bool,
        /// The detector's latest reason, serialized as its message.
        #[serde(serialize_with = "as_message")]
        detail: NoDoorway,
    },
    /// The goal past the door was infeasible and was moved nearer the door.
    #[error(
        "the goal was adapted to {past_door_m:.2} m past the door (the usual one is infeasible)"
    )]
    GoalAdapted {
        /// How far past the door the adapted goal lies, m.
        past_door_m: f32,
    },
    /// No progress toward the goal for `after_s`: stopped.
    #[error("stuck: no progress toward the goal for {after_s:.0} s (planner: {planner}); stopped")]
    Stuck {
        /// The progress watch's time, s.
        after_s: f32,
        /// The planner's status then (`Driving`, `NoPath`, …).
        planner: String,
    },
}

fn as_message<S: serde::Serializer>(e: &NoDoorway, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&e.to_string())
}

/// One input to the state machine.
#[derive(Debug, Clone, PartialEq)]
pub enum AssistEvent {
    /// The user released the assistance button (or never pressed it).
    Released,
    /// Goal finding gave a goal (world frame).
    GoalFound(Pose2),
    /// Goal finding has no new sighting but the doorway is out of view: keep the goal.
    GoalHeld,
    /// Goal finding has no goal, and why.
    NoGoal(AssistReason),
    /// No goal yet, and a look-around is under way (the reason says so).
    Look(AssistReason),
    /// Why the latest detection failed, while the state stays as it is.
    Note(AssistReason),
    /// The planner reports the goal reached at this time, s.
    GoalReached { t: f32 },
    /// The progress watch reports no progress (the reason says for how long).
    Stuck(AssistReason),
}

/// A change of state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Transition {
    pub from: AssistState,
    pub to: AssistState,
}

/// The state machine: its state, the goal it drives to and the reason it reports.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AssistMachine {
    state: AssistState,
    goal: Option<Pose2>,
    reason: Option<AssistReason>,
    reached_at: Option<f32>,
}

impl AssistMachine {
    /// Applies one event; returns the state after it and the transition, if the state changed.
    pub fn step(&mut self, event: AssistEvent) -> (AssistState, Option<Transition>) {
        let from = self.state;
        match event {
            AssistEvent::Released => {
                if from != AssistState::Off {
                    *self = Self::default();
                }
            }
            _ if matches!(from, AssistState::Reached | AssistState::Stuck) => {}
            AssistEvent::GoalFound(goal) => {
                self.goal = Some(goal);
                self.reason = None;
                self.state = AssistState::Active;
            }
            AssistEvent::GoalHeld => {
                if from == AssistState::Active {
                    self.reason = Some(AssistReason::HoldingOutOfView);
                }
            }
            AssistEvent::NoGoal(reason) => {
                self.goal = None;
                self.reason = Some(reason);
                self.state = AssistState::NoDoorway;
            }
            AssistEvent::Look(reason) => {
                if from != AssistState::Active {
                    self.goal = None;
                    self.reason = Some(reason);
                    self.state = AssistState::Looking;
                }
            }
            AssistEvent::Note(reason) => self.reason = Some(reason),
            AssistEvent::GoalReached { t } => {
                if from == AssistState::Active {
                    self.state = AssistState::Reached;
                    self.reached_at = Some(t);
                }
            }
            AssistEvent::Stuck(reason) => {
                if from == AssistState::Active {
                    self.state = AssistState::Stuck;
                    self.reason = Some(reason);
                }
            }
        }
        let to = self.state;
        (to, (to != from).then_some(Transition { from, to }))
    }

    /// The current state.
    pub fn state(&self) -> AssistState {
        self.state
    }

    /// The goal in the world frame, while there is one.
    pub fn goal(&self) -> Option<Pose2> {
        self.goal
    }

    /// Why there is no goal (or why it is held), if anything is to be said.
    pub fn reason(&self) -> Option<&AssistReason> {
        self.reason.as_ref()
    }

    /// When the goal was reached, s.
    pub fn reached_at(&self) -> Option<f32> {
        self.reached_at
    }

    /// Whether goal finding should run while the button is held: not once the goal is
    /// reached or the chair is stuck.
    pub fn wants_goal(&self) -> bool {
        !matches!(self.state, AssistState::Reached | AssistState::Stuck)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn goal() -> Pose2 {
        Pose2::new(0.0, 4.0, 1.5)
    }

    #[test]
    fn released_resets_from_every_state_and_is_silent_when_off() {
        let mut m = AssistMachine::default();
        assert_eq!(m.step(AssistEvent::Released), (AssistState::Off, None));
        m.step(AssistEvent::GoalFound(goal()));
        let (s, t) = m.step(AssistEvent::Released);
        assert_eq!(s, AssistState::Off);
        assert_eq!(
            t,
            Some(Transition {
                from: AssistState::Active,
                to: AssistState::Off
            })
        );
        assert_eq!((m.goal(), m.reason(), m.reached_at()), (None, None, None));
    }

    #[test]
    fn no_goal_clears_the_goal_and_keeps_the_reason() {
        let mut m = AssistMachine::default();
        m.step(AssistEvent::GoalFound(goal()));
        let (s, _) = m.step(AssistEvent::NoGoal(AssistReason::Lost { after_s: 15.0 }));
        assert_eq!(s, AssistState::NoDoorway);
        assert_eq!(m.goal(), None);
        assert_eq!(
            m.reason().map(|r| r.to_string()).as_deref(),
            Some("the doorway was lost (not seen for 15 s)")
        );
        let (s, t) = m.step(AssistEvent::GoalFound(goal()));
        assert_eq!(
            (s, t.map(|t| t.from)),
            (AssistState::Active, Some(AssistState::NoDoorway))
        );
        assert_eq!(m.reason(), None);
    }

    #[test]
    fn held_goal_stays_and_notes_do_not_change_state() {
        let mut m = AssistMachine::default();
        m.step(AssistEvent::GoalFound(goal()));
        assert_eq!(m.step(AssistEvent::GoalHeld), (AssistState::Active, None));
        assert_eq!(m.goal(), Some(goal()));
        assert_eq!(m.reason(), Some(&AssistReason::HoldingOutOfView));
        let note = AssistReason::NotDetected {
            detail: NoDoorway::NoWall,
        };
        assert_eq!(
            m.step(AssistEvent::Note(note.clone())),
            (AssistState::Active, None)
        );
        assert_eq!(m.reason(), Some(&note));
        // Holding without a goal means nothing.
        let mut off = AssistMachine::default();
        assert_eq!(off.step(AssistEvent::GoalHeld), (AssistState::Off, None));
        assert_eq!(off.reason(), None);
    }

    #[test]
    fn reached_is_final_until_released() {
        let mut m = AssistMachine::default();
        // Reaching needs an active goal.
        assert_eq!(
            m.step(AssistEvent::GoalReached { t: 1.0 }).0,
            AssistState::Off
        );
        m.step(AssistEvent::GoalFound(goal()));
        let (s, t) = m.step(AssistEvent::GoalReached { t: 7.25 });
        assert_eq!(
            (s, t.map(|t| t.to)),
            (AssistState::Reached, Some(AssistState::Reached))
        );
        assert!(!m.wants_goal());
        for e in [
            AssistEvent::GoalFound(Pose2::new(9.0, 9.0, 0.0)),
            AssistEvent::NoGoal(AssistReason::NoTruthDoorway),
            AssistEvent::GoalHeld,
        ] {
            assert_eq!(m.step(e), (AssistState::Reached, None));
        }
        assert_eq!((m.goal(), m.reached_at()), (Some(goal()), Some(7.25)));
        assert_eq!(m.step(AssistEvent::Released).0, AssistState::Off);
        assert!(m.wants_goal());
    }

    #[test]
    fn looking_waits_for_a_goal_and_ends_in_one_or_in_no_doorway() {
        let mut m = AssistMachine::default();
        let look = AssistReason::LookingAround { max_deg: 60.0 };
        let (s, t) = m.step(AssistEvent::Look(look.clone()));
        assert_eq!(
            (s, t.map(|t| t.from)),
            (AssistState::Looking, Some(AssistState::Off))
        );
        assert_eq!(AssistState::Looking.name(), "looking");
        assert!(m.wants_goal() && m.goal().is_none());
        assert_eq!(
            m.reason().map(|r| r.to_string()).as_deref(),
            Some("no doorway in view: looking around (up to ±60°)")
        );
        // Found while looking: active.
        assert_eq!(
            m.step(AssistEvent::GoalFound(goal())).0,
            AssistState::Active
        );
        // An active goal is not given up for a look-around.
        assert_eq!(
            m.step(AssistEvent::Look(look.clone())),
            (AssistState::Active, None)
        );
        assert_eq!(m.goal(), Some(goal()));
        // Released while looking: off.
        let mut m = AssistMachine::default();
        m.step(AssistEvent::Look(look.clone()));
        assert_eq!(m.step(AssistEvent::Released).0, AssistState::Off);
        // The look-around ends without a doorway: no-doorway, and why.
        let mut m = AssistMachine::default();
        m.step(AssistEvent::Look(look));
        let end = AssistReason::NotFoundAfterLooking {
            left_deg: 60.0,
            right_deg: 20.0,
            refused: true,
            detail: NoDoorway::NoWall,
        };
        assert_eq!(m.step(AssistEvent::NoGoal(end)).0, AssistState::NoDoorway);
        assert_eq!(
            m.reason().map(|r| r.to_string()).as_deref(),
            Some(
                "no doorway after looking around (60° left, 20° right; the rest of the turn \
                 swept cells not known free): no wall (vertical plane) found"
            )
        );
    }

    #[test]
    fn stuck_comes_only_from_active_keeps_the_goal_and_lasts_until_released() {
        let stuck = AssistReason::Stuck {
            after_s: 3.0,
            planner: "NoPath".into(),
        };
        let mut m = AssistMachine::default();
        assert_eq!(
            m.step(AssistEvent::Stuck(stuck.clone())),
            (AssistState::Off, None)
        );
        m.step(AssistEvent::GoalFound(goal()));
        let (s, t) = m.step(AssistEvent::Stuck(stuck.clone()));
        assert_eq!(
            (s, t.map(|t| t.to)),
            (AssistState::Stuck, Some(AssistState::Stuck))
        );
        assert_eq!((m.goal(), m.reason()), (Some(goal()), Some(&stuck)));
        assert!(!m.wants_goal());
        assert_eq!(
            m.reason().map(|r| r.to_string()).as_deref(),
            Some("stuck: no progress toward the goal for 3 s (planner: NoPath); stopped")
        );
        for e in [
            AssistEvent::GoalFound(goal()),
            AssistEvent::GoalReached { t: 4.0 },
            AssistEvent::NoGoal(AssistReason::NoTruthDoorway),
        ] {
            assert_eq!(m.step(e), (AssistState::Stuck, None));
        }
        assert_eq!(m.step(AssistEvent::Released).0, AssistState::Off);
        assert_eq!(AssistState::Stuck.name(), "stuck");
    }

    #[test]
    fn reasons_serialize_with_a_kind_and_a_message() {
        let r = AssistReason::NotDetected {
            detail: NoDoorway::EmptyCloud,
        };
        assert_eq!(
            serde_json::to_string(&r).unwrap(),
            r#"{"kind":"not-detected","detail":"the point cloud is empty"}"#
        );
        assert_eq!(
            serde_json::to_string(&AssistReason::Lost { after_s: 2.0 }).unwrap(),
            r#"{"kind":"lost","after_s":2.0}"#
        );
        assert_eq!(
            serde_json::to_string(&AssistState::NoDoorway).unwrap(),
            r#""no-doorway""#
        );
    }
}
