//! A fixed-timestep accumulator in the style of Bevy's `Time<Fixed>`: the front end adds the
//! wall time that passed, and the accumulator says how many fixed steps to run so that
//! simulated time keeps up with it.
//!
//! Time is kept in [`Duration`]s (whole nanoseconds), as Bevy does, so that repeated
//! accumulation and expenditure never drift. One frame adds at most
//! [`FixedStep::max_delta`] (Bevy's `Time<Virtual>::max_delta`): a stalled window (a drag,
//! a debugger, a slow first frame) never fast-forwards the chair.

use std::time::Duration;

/// The simulation's default physics step, 100 Hz (10 ms).
pub const DEFAULT_TIMESTEP: Duration = Duration::from_millis(10);
/// The most wall time one frame may catch up by default, s (0.25 s, as Bevy's
/// `Time<Virtual>` default `max_delta`).
pub const DEFAULT_MAX_DELTA: Duration = Duration::from_millis(250);

/// Accumulates wall time and hands it out in fixed steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FixedStep {
    /// The fixed step.
    timestep: Duration,
    /// The most time one [`accumulate`](Self::accumulate) adds.
    max_delta: Duration,
    /// Accumulated time not yet handed out as steps (always < `timestep` after
    /// [`steps`](Self::steps)).
    overstep: Duration,
}

impl Default for FixedStep {
    /// 10 ms steps (100 Hz), at most 0.25 s of catch-up per frame.
    fn default() -> Self {
        Self::new(DEFAULT_TIMESTEP, DEFAULT_MAX_DELTA)
    }
}

impl FixedStep {
    /// An accumulator of `timestep` steps that adds at most `max_delta` per frame.
    ///
    /// # Panics
    /// If `timestep` is zero (Bevy panics likewise).
    pub fn new(timestep: Duration, max_delta: Duration) -> Self {
        assert!(!timestep.is_zero(), "the fixed timestep must be positive");
        Self {
            timestep,
            max_delta,
            overstep: Duration::ZERO,
        }
    }

    /// An accumulator stepping at `hz` (rounded to whole nanoseconds), default catch-up.
    ///
    /// # Panics
    /// If `hz` is not finite and positive.
    pub fn from_hz(hz: f64) -> Self {
        assert!(hz.is_finite() && hz > 0.0, "the step rate must be positive");
        Self::new(Duration::from_secs_f64(1.0 / hz), DEFAULT_MAX_DELTA)
    }

    /// The fixed step.
    pub fn timestep(&self) -> Duration {
        self.timestep
    }

    /// The most time one frame adds.
    pub fn max_delta(&self) -> Duration {
        self.max_delta
    }

    /// Time accumulated but not yet handed out as a step.
    pub fn overstep(&self) -> Duration {
        self.overstep
    }

    /// The overstep as a fraction of a step, in [0, 1) after [`steps`](Self::steps)
    /// (for interpolating a drawing between the last two steps).
    pub fn overstep_fraction(&self) -> f64 {
        self.overstep.as_secs_f64() / self.timestep.as_secs_f64()
    }

    /// Adds a frame's wall time, clamped to [`max_delta`](Self::max_delta).
    pub fn accumulate(&mut self, delta: Duration) {
        self.overstep += delta.min(self.max_delta);
    }

    /// Takes one step out of the accumulated time if a whole one is there.
    pub fn expend(&mut self) -> bool {
        if self.overstep >= self.timestep {
            self.overstep -= self.timestep;
            true
        } else {
            false
        }
    }

    /// Adds a frame's wall time and takes all the whole steps it completes: the number of
    /// fixed steps to run this frame.
    pub fn steps(&mut self, delta: Duration) -> u32 {
        self.accumulate(delta);
        let mut n = 0;
        while self.expend() {
            n += 1;
        }
        n
    }

    /// Forgets the accumulated time (after a reset, the new simulation starts from rest).
    pub fn reset(&mut self) {
        self.overstep = Duration::ZERO;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: fn(u64) -> Duration = Duration::from_millis;

    #[test]
    fn expend_hands_out_whole_steps() {
        // As Bevy's `test_expend`: a 2 s step.
        let mut t = FixedStep::new(Duration::from_secs(2), Duration::from_secs(10));
        t.accumulate(Duration::from_secs(1));
        assert!(!t.expend());
        assert_eq!(t.overstep(), Duration::from_secs(1));
        assert_eq!(t.overstep_fraction(), 0.5);
        t.accumulate(Duration::from_secs(1));
        assert!(t.expend());
        assert_eq!(t.overstep(), Duration::ZERO);
        assert!(!t.expend());
        t.accumulate(Duration::from_secs(5));
        assert!(t.expend());
        assert!(t.expend());
        assert!(!t.expend());
        assert_eq!(t.overstep(), Duration::from_secs(1));
    }

    #[test]
    fn exact_step_counts_for_given_deltas() {
        let mut t = FixedStep::default();
        assert_eq!(t.timestep(), MS(10));
        assert_eq!(
            t.steps(Duration::ZERO),
            0,
            "the first frame has no elapsed time"
        );
        assert_eq!(t.steps(MS(9)), 0);
        assert_eq!(t.steps(MS(1)), 1, "9 + 1 ms is one whole step");
        assert_eq!(t.steps(MS(25)), 2);
        assert_eq!(t.overstep(), MS(5));
        assert_eq!(t.overstep_fraction(), 0.5);
        assert_eq!(t.steps(MS(5)), 1);
        assert_eq!(t.overstep(), Duration::ZERO);
        // 60 Hz frames (16,666,667 ns): 1, 2, 2 steps per three frames (5 per 50 ms).
        let frame = Duration::from_nanos(16_666_667);
        let counts: Vec<u32> = (0..6).map(|_| t.steps(frame)).collect();
        assert_eq!(counts, [1, 2, 2, 1, 2, 2]);
    }

    #[test]
    fn a_stalled_frame_catches_up_at_most_max_delta() {
        let mut t = FixedStep::default();
        assert_eq!(t.steps(Duration::from_secs(3)), 25, "0.25 s of 10 ms steps");
        assert_eq!(t.overstep(), Duration::ZERO);
        let mut t = FixedStep::new(MS(10), MS(100));
        assert_eq!(t.max_delta(), MS(100));
        assert_eq!(t.steps(MS(107)), 10);
        assert_eq!(
            t.overstep(),
            Duration::ZERO,
            "the excess is dropped, not kept"
        );
    }

    #[test]
    fn no_drift_over_many_frames() {
        // 100,000 frames of 7 ms = 700 s = 70,000 steps of 10 ms, exactly.
        let mut t = FixedStep::default();
        let total: u64 = (0..100_000).map(|_| t.steps(MS(7)) as u64).sum();
        assert_eq!(total, 70_000);
        assert_eq!(t.overstep(), Duration::ZERO);
        // At 60 Hz for an hour: 216,000 frames of 16,666,667 ns ≈ 3,600.000072 s.
        let mut t = FixedStep::default();
        let frame = Duration::from_nanos(16_666_667);
        let total: u64 = (0..216_000).map(|_| t.steps(frame) as u64).sum();
        assert_eq!(total, 360_000);
        assert_eq!(t.overstep(), Duration::from_nanos(72_000));
    }

    #[test]
    fn from_hz_and_reset() {
        let mut t = FixedStep::from_hz(100.0);
        assert_eq!(t.timestep(), MS(10));
        assert_eq!(t.steps(MS(15)), 1);
        t.reset();
        assert_eq!(t.overstep(), Duration::ZERO);
        assert_eq!(t.steps(MS(5)), 0);
        assert_eq!(FixedStep::from_hz(20.0).timestep(), MS(50));
    }
}
