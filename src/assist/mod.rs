//! Assistance as plain types: the state machine that decides whether the chair is being
//! assisted ([`state`]), the typed reasons it reports when it is not, the safety guard that
//! vets a blended command before it is executed ([`guard`]), the bounded look-around when no
//! doorway is in view at the request ([`look`]), the arbitration that turns the user's and
//! the planner's commands into the drive command ([`arbitrate`]), the collision monitor
//! every executed command passes while assistance is requested ([`monitor`]) and the
//! progress watch that backs the chair up and then declares it stuck ([`progress`]).
//!
//! Nothing here knows about the ECS: the simulation's assistance systems (`sim::assist`)
//! feed these types from resources and write their results back, and every rule lives
//! here, unit-tested without a `World`.
//!
//! ```
//! use blendchair::assist::{AssistEvent, AssistMachine, AssistState};
//! use blendchair::geom::Pose2;
//! let mut m = AssistMachine::default();
//! let goal = Pose2::new(0.0, 4.0, 1.57);
//! let (state, t) = m.step(AssistEvent::GoalFound(goal));
//! assert_eq!(state, AssistState::Active);
//! assert_eq!(t.map(|t| t.to), Some(AssistState::Active));
//! let (state, _) = m.step(AssistEvent::GoalReached { t: 9.5 });
//! assert_eq!((state, m.reached_at()), (AssistState::Reached, Some(9.5)));
//! ```

pub mod arbitrate;
pub mod guard;
pub mod look;
pub mod monitor;
pub mod progress;
pub mod state;

pub use arbitrate::{ArbiterInputs, Driver, arbitrate};
pub use guard::{GuardParams, GuardVerdict, SafetyGuard};
pub use look::{
    IrView, LookAround, LookOutcome, LookParams, LookStep, Sweep, sweep_check, sweep_is_known_free,
};
pub use monitor::{
    CollisionMonitor, MonitorAction, MonitorInputs, MonitorParams, StopCause, jamb_points,
};
pub use progress::{BackUps, ProgressWatch, StuckParams};
pub use state::{AssistEvent, AssistMachine, AssistReason, AssistState, Transition};
