//! Seeded user models for evaluation (issue: cooperative, tremor, inattentive, and the
//! paper's hard-left / hard-right stress tests with selectable timing).
//!
//! - `cooperative` steers toward the doorway like a person: pure pursuit along a path
//!   through the door, seen with a reaction lag (named, 0.3 s) and a slowly wandering
//!   steering error (Ornstein–Uhlenbeck, named σ and time constant).
//! - `tremor` is `cooperative` plus an oscillation at a physiological tremor frequency
//!   (named, 5 Hz) and white noise on the stick.
//! - `inattentive` asks for assistance and leaves the stick centred.
//! - `hard-left` / `hard-right` hold the stick hard over during the stress window
//!   (approach, entry, exit or always) and are `cooperative` outside it (Fig. 5).

use std::collections::VecDeque;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::pursuit::{CRUISE_SPEED, HARD_TURN_RATE, doorway_path, follow_path};
use super::{UserCommand, UserModel, UserObservation};
use crate::chair::ChairParams;
use crate::scene::TaskPhase;

/// Parameters of the human-like user models. [`HumanParams::for_run`]'s values are
/// plausible for a powered-chair user with a proportional joystick; the chair's length and
/// the control period come from the run.
#[derive(
    Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(default, deny_unknown_fields)]
pub struct HumanParams {
    /// Reaction lag between seeing and steering, s.
    pub lag: f32,
    /// Stationary standard deviation of the steering error, rad/s.
    pub error_sigma: f32,
    /// Time constant of the steering error, s.
    pub error_tau: f32,
    /// Tremor frequency, Hz (physiological / parkinsonian tremor: 4–6 Hz).
    pub tremor_hz: f32,
    /// Tremor amplitude on ω, rad/s.
    pub tremor_amplitude: f32,
    /// White noise on ω for `tremor`, rad/s.
    pub tremor_noise: f32,
    /// Footprint length, for the traversal phase of the stress window, m (set from the
    /// run's chair, never from a configuration file).
    #[serde(skip)]
    pub chair_length: f32,
    /// Control period, s (the models are called at the control rate; set from the run's
    /// rates, never from a configuration file).
    #[serde(skip)]
    pub dt: f32,
}

impl Default for HumanParams {
    /// The values of [`HumanParams::for_run`] for the default chair at the default control
    /// rate.
    fn default() -> Self {
        Self::for_run(&ChairParams::default(), super::scripted::DEFAULT_CONTROL_HZ)
    }
}

impl HumanParams {
    /// The models' parameters for a run with this chair whose input sources are called at
    /// `control_hz` (the run's `SimConfig::chair` and `rates.control_hz`).
    pub fn for_run(chair: &ChairParams, control_hz: f32) -> Self {
        Self::tuning().with_run(chair, control_hz)
    }

    /// Checks the user-tunable values; the error names the field.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let non_negative = [
            ("lag", self.lag),
            ("error_sigma", self.error_sigma),
            ("tremor_amplitude", self.tremor_amplitude),
            ("tremor_noise", self.tremor_noise),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err((name, format!("must be zero or a positive number, got {v}")));
            }
        }
        // The lag is a delay line at the control rate: bounded so it cannot take the memory.
        if self.lag > MAX_LAG_S {
            return Err((
                "lag",
                format!("must be at most {MAX_LAG_S} s, got {}", self.lag),
            ));
        }
        for (name, v) in [("error_tau", self.error_tau), ("tremor_hz", self.tremor_hz)] {
            if !(v.is_finite() && v > 0.0) {
                return Err((name, format!("must be a positive number, got {v}")));
            }
        }
        Ok(())
    }

    /// These parameters for a run with this chair at `control_hz`: the run-derived fields
    /// (`chair_length`, `dt`) set from the run, the rest kept.
    pub fn with_run(self, chair: &ChairParams, control_hz: f32) -> Self {
        Self {
            chair_length: chair.length,
            dt: 1.0 / control_hz,
            ..self
        }
    }

    /// The user-tunable values (the run-derived fields are placeholders).
    fn tuning() -> Self {
        Self {
            lag: 0.3,
            error_sigma: 0.15,
            error_tau: 1.0,
            tremor_hz: 5.0,
            tremor_amplitude: 0.4,
            tremor_noise: 0.1,
            chair_length: 1.0,
            dt: 0.05,
        }
    }
}

/// The longest reaction lag a configuration may set, s: far beyond any person's (0.3 s),
/// and small enough that the delay line stays a few hundred commands.
pub const MAX_LAG_S: f32 = 10.0;

/// When the stress test holds the stick hard over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StressTiming {
    /// The whole episode.
    Always,
    /// While the chair is in this traversal phase.
    During(TaskPhase),
}

impl StressTiming {
    /// Parses `approach`, `entry`, `exit` or `always`.
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "always" => Ok(StressTiming::Always),
            "approach" => Ok(StressTiming::During(TaskPhase::Approach)),
            "entry" => Ok(StressTiming::During(TaskPhase::Entry)),
            "exit" => Ok(StressTiming::During(TaskPhase::Exit)),
            _ => Err(format!(
                "unknown stress timing `{s}`; valid: approach, entry, exit, always"
            )),
        }
    }

    /// The timing's name as [`StressTiming::parse`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            StressTiming::Always => "always",
            StressTiming::During(p) => p.name(),
        }
    }
}

/// What the human-like model adds on top of cooperative steering.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HumanStyle {
    /// Steers toward the doorway with lag and a wandering error.
    Cooperative,
    /// `Cooperative` plus tremor and white noise on ω.
    Tremor,
    /// Asks for assistance and leaves the stick centred.
    Inattentive,
    /// Stick hard over to this side (+1 left, −1 right) during the window.
    Stress {
        /// +1 left, −1 right.
        side: f32,
        /// When the stick is held over.
        timing: StressTiming,
    },
}

/// A seeded human-like user.
pub struct HumanUser {
    name: String,
    style: HumanStyle,
    params: HumanParams,
    assist_at: Option<f32>,
    rng: ChaCha8Rng,
    path: Vec<glam::Vec2>,
    delayed: VecDeque<(f32, f32)>,
    error: f32,
}

impl HumanUser {
    /// A human-like user of this style asking for assistance from `assist_at` on, its
    /// randomness seeded by `seed`.
    pub fn new(
        name: impl Into<String>,
        style: HumanStyle,
        params: HumanParams,
        assist_at: Option<f32>,
        seed: u64,
    ) -> Self {
        Self {
            name: name.into(),
            style,
            params,
            assist_at,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x005E_ED0F_05E2),
            path: Vec::new(),
            delayed: VecDeque::new(),
            error: 0.0,
        }
    }

    /// Cooperative steering with lag and a wandering error.
    fn cooperative(&mut self, obs: &UserObservation) -> (f32, f32) {
        if self.path.is_empty() {
            self.path = doorway_path(obs);
        }
        let now = follow_path(&self.path, obs);
        let lag_ticks = (self.params.lag / self.params.dt).round() as usize;
        self.delayed.push_back(now);
        let (v, w) = if self.delayed.len() > lag_ticks {
            self.delayed.pop_front().unwrap_or(now)
        } else {
            (0.0, 0.0)
        };
        // Ornstein–Uhlenbeck steering error, exact discretisation.
        let a = (-self.params.dt / self.params.error_tau).exp();
        let n = Normal::new(0.0, self.params.error_sigma * (1.0 - a * a).sqrt())
            .map(|d| d.sample(&mut self.rng))
            .unwrap_or(0.0);
        self.error = a * self.error + n;
        (v, if v != 0.0 { w + self.error } else { w })
    }
}

impl UserModel for HumanUser {
    fn name(&self) -> &str {
        &self.name
    }

    fn command(&mut self, obs: &UserObservation) -> UserCommand {
        let (v, omega) = match self.style {
            HumanStyle::Inattentive => (0.0, 0.0),
            HumanStyle::Cooperative => self.cooperative(obs),
            HumanStyle::Tremor => {
                let (v, w) = self.cooperative(obs);
                let noise = Normal::new(0.0, self.params.tremor_noise)
                    .map(|d| d.sample(&mut self.rng))
                    .unwrap_or(0.0);
                (
                    v,
                    w + self.params.tremor_amplitude
                        * (std::f32::consts::TAU * self.params.tremor_hz * obs.t).sin()
                        + noise,
                )
            }
            HumanStyle::Stress { side, timing } => {
                let coop = self.cooperative(obs);
                let active = match (timing, obs.scene.truth) {
                    (StressTiming::Always, _) => true,
                    (StressTiming::During(p), Some(d)) => {
                        d.phase(obs.pose.position(), self.params.chair_length) == p
                    }
                    (StressTiming::During(_), None) => false,
                };
                if active {
                    (CRUISE_SPEED, side * HARD_TURN_RATE)
                } else {
                    coop
                }
            }
        };
        let omega = omega.clamp(-HARD_TURN_RATE, HARD_TURN_RATE);
        UserCommand {
            v,
            omega,
            assist: self.assist_at.is_some_and(|t| obs.t >= t),
            connected: true,
        }
    }
}
