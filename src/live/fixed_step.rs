//! A fixed-timestep accumulator in the style of Bevy's `Time<Fixed>`: the front end adds the
//! wall time that passed, and the accumulator says how many fixed steps to run so that
//! simulated time keeps up with it.
//!
//! Time is kept in [`Duration`]s (whole nanoseconds), as Bevy does, so that repeated
//! accumulation and expenditure never drift. One frame adds at most
//! [`FixedStep::max_delta`] (Bevy's `Time<Virtual>::max_delta`): a stalled window (a drag,
//! a debugger, a slow first frame) never fast-forwards the chair.

use std::time::{Duration, Instant};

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

/// How many periods late a frame may start and still keep the cap's grid of deadlines
/// (so that the frames after it catch up), for [`next_frame_deadline`]: 3. A frame that
/// starts later than that re-anchors the grid at its wake-up instead, so a real stall (a
/// drag, a debugger, a swapped-out page) is not followed by a long burst of quick frames.
/// With a grid that was re-anchored after any whole period of lateness, the live loop lost
/// a frame at each slow one: 59.4–59.7 fps while a retrain ran, under a 60 Hz cap.
pub const FRAME_CATCH_UP_PERIODS: u32 = 3;

/// The deadline of the frame after the one due at `due`, woken at `now` (≥ `due`), for a
/// frame-rate cap of one frame per `period`: one period after `due`, so that neither the
/// event loop's wake-up latency nor a slow frame lowers the rate (counted from `now`, the
/// live loop ran at 59.4 fps under a 60 Hz cap on an idle machine) — a deadline already
/// past means the next frame starts at once, until the loop is back on its grid; one
/// period after `now` once more than [`FRAME_CATCH_UP_PERIODS`] periods late, so that a
/// stall is followed by at most that many quick frames.
pub fn next_frame_deadline(due: Instant, now: Instant, period: Duration) -> Instant {
    if now.saturating_duration_since(due) > period * FRAME_CATCH_UP_PERIODS {
        now + period
    } else {
        due + period
    }
}

/// Frame intervals counted as the live loop's frame rate: over the whole run, and over the
/// intervals during which a background retrain ran (issue 14 asks for the rate *while* a
/// retrain runs; averaged over a whole session the few seconds of retraining vanish). A
/// rate is intervals per second between frame starts, so N frames give N − 1 intervals.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FrameRate {
    last: Option<(Instant, bool)>,
    all: (u64, Duration),
    busy: (u64, Duration),
}

impl FrameRate {
    /// A frame started at `now`; `busy`: a retrain is running. The interval since the last
    /// frame counts as "while retraining" when a retrain ran at either end of it.
    pub fn frame(&mut self, now: Instant, busy: bool) {
        if let Some((t, was_busy)) = self.last {
            let d = now.saturating_duration_since(t);
            self.all.0 += 1;
            self.all.1 += d;
            if busy || was_busy {
                self.busy.0 += 1;
                self.busy.1 += d;
            }
        }
        self.last = Some((now, busy));
    }

    /// Frames per second over every interval, with their count; `None` before two frames.
    pub fn overall(&self) -> Option<(u64, f64)> {
        rate(self.all)
    }

    /// Frames per second over the intervals during which a retrain ran, with their count.
    pub fn while_retraining(&self) -> Option<(u64, f64)> {
        rate(self.busy)
    }
}

fn rate((n, d): (u64, Duration)) -> Option<(u64, f64)> {
    (n > 0 && !d.is_zero()).then(|| (n, n as f64 / d.as_secs_f64()))
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: fn(u64) -> Duration = Duration::from_millis;

    #[test]
    fn frame_rates_count_intervals_and_those_a_retrain_ran_in() {
        let t0 = Instant::now();
        let mut r = FrameRate::default();
        assert_eq!(r.overall(), None);
        // Ten frames 10 ms apart, a retrain running at frames 4–6, then ten 20 ms apart.
        let mut t = t0;
        for k in 0..10 {
            r.frame(t, (4..=6).contains(&k));
            t += MS(10);
        }
        for _ in 0..10 {
            r.frame(t, false);
            t += MS(20);
        }
        let (n, fps) = r.overall().unwrap();
        assert_eq!(n, 19);
        assert!((fps - 19.0 / 0.28).abs() < 1e-6, "{fps}");
        // Intervals 3→4, 4→5, 5→6 and 6→7 touch the retrain.
        let (n, fps) = r.while_retraining().unwrap();
        assert_eq!(n, 4);
        assert!((fps - 100.0).abs() < 1e-6, "{fps}");
    }

    #[test]
    fn frame_deadlines_keep_the_cap_s_rate_whatever_the_wake_up_latency() {
        let (t0, period) = (Instant::now(), MS(16));
        // Woken 1–3 ms late every frame: the deadlines stay on the 16 ms grid.
        let mut due = t0;
        for k in 1..=100u32 {
            let now = due + MS(u64::from(k % 3) + 1);
            due = next_frame_deadline(due, now, period);
            assert_eq!(due, t0 + period * k);
        }
        // A frame a whole period late, or up to the catch-up bound: the grid is kept, so the
        // next frames start at once until the loop is back on it (no frame lost).
        let now = due + period + MS(5);
        assert_eq!(next_frame_deadline(due, now, period), due + period);
        let late = due + period * FRAME_CATCH_UP_PERIODS;
        assert_eq!(next_frame_deadline(due, late, period), due + period);
        // Later than that (a stall): a period after waking, no long burst to catch up.
        let now = late + MS(1);
        assert_eq!(next_frame_deadline(due, now, period), now + period);
    }

    #[test]
    fn a_slow_frame_is_caught_up_so_the_cap_s_rate_holds() {
        // Frames take 10 ms of work, every tenth 40 ms (a detection and a retrain at once):
        // frames start at their deadline or when the previous one ends, whichever is later.
        let (t0, period) = (Instant::now(), Duration::from_nanos(16_666_667));
        let fps_under = |rule: &dyn Fn(Instant, Instant) -> Instant| {
            let (mut due, mut start) = (t0, t0);
            let mut r = FrameRate::default();
            for k in 0..600u32 {
                r.frame(start, false);
                let end = start + MS(if k % 10 == 9 { 40 } else { 10 });
                due = rule(due, start);
                start = end.max(due);
            }
            r.overall().unwrap().1
        };
        let fps = fps_under(&|due, now| next_frame_deadline(due, now, period));
        assert!((fps - 60.0).abs() < 0.05, "{fps}");
        // Re-anchored after each whole period of lateness (the rule before), the same frames
        // ran at 55 fps.
        let before = fps_under(&|due, now| {
            let next = due + period;
            if next > now { next } else { now + period }
        });
        assert!(before < 58.0, "{before}");
    }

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
