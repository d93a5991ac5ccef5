//! The progress watch (not in the paper; issue 13, item 2): while assistance drives to a
//! goal, no progress toward it for [`StuckParams::after_s`] means "stuck" — the state
//! machine stops the chair ([`super::AssistEvent::Stuck`]) instead of pushing on.
//!
//! Progress is measured on the planner's own cost-to-go field, so a detour around an
//! obstacle counts as progress and pushing against a wall does not:
//! `m(pose) = c(centre) + c(centre + forward · min(forward_point_m, distance to the goal))`
//! plus, within
//! `final_approach_m` of the goal, `heading_weight_m · |heading error|` (the forward point
//! makes turning to face the path count; the heading term the final turn at the goal).
//! Each cycle the watch compares `m` of the chair with `m` of the *mark* — the pose of the
//! last progress, re-evaluated on the current field, since the field is rebuilt as the
//! costmap changes. A drop of at least `min_progress_m` moves the mark and restarts the
//! clock. A field that does not reach the chair (no path) is no progress. While the user's
//! command moves the chair in a blend, the caller holds the mark ([`ProgressWatch::hold`]):
//! only the planner driving, or a chair that does not move, can be stuck.
//!
//! **Back-up before giving up** ([`BackUps`], Nav2's BackUp recovery behaviour): a chair that
//! stands without progress for [`StuckParams::backup_after_s`] — typically its footprint
//! wedged at a jamb it met at an angle, every forward rollout refused — first reverses
//! straight back up to [`StuckParams::backup_distance_m`] (where it stands across the tracked
//! doorway's wall, [`StuckParams::doorway_backup_distance_m`]: far enough to take its front out
//! of the opening) at [`StuckParams::backup_speed`] —
//! the longest distance, in steps of [`StuckParams::backup_min_m`] down to it, that the
//! planner finds clear (no lethal cell, and the strip behind the chair observed: no sensor
//! looks there) — and the planner tries again from there. At most
//! [`StuckParams::max_backups`] per request (until the goal is reached or the button released); after those, or where backing up is not clear, the
//! watch's "stuck" stands as before. While a back-up runs the caller holds the mark.

use glam::Vec2;

use crate::geom::{Pose2, wrap_angle};

/// When the chair counts as stuck. Each is a named parameter.
#[derive(
    Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(default, deny_unknown_fields)]
pub struct StuckParams {
    /// No progress for this long is stuck, s (issue 13: "a named time", 3 s: at the
    /// 0.35 rad/s creep turn the chair turns 60° in that time, which moves its forward
    /// point by ~0.4 m).
    pub after_s: f32,
    /// The least drop of the progress measure that counts, cost-weighted m.
    pub min_progress_m: f32,
    /// Distance ahead of the centre of the second point measured, m (the planner's
    /// `forward_point_distance`).
    pub forward_point_m: f32,
    /// Within this distance of the goal the heading error is measured too, m.
    pub final_approach_m: f32,
    /// Weight of the heading error there, m per radian.
    pub heading_weight_m: f32,
    /// Standing without progress this long backs the chair up first, s (before
    /// `after_s`, so the back-up comes before "stuck").
    pub backup_after_s: f32,
    /// How far one back-up reverses at most, m (about a third of the chair's length: room
    /// to realign for a doorway met at an angle).
    pub backup_distance_m: f32,
    /// How far one back-up reverses at most where the chair stands across the tracked
    /// doorway's wall — its centre before the wall's centre line, its front at it or past
    /// it, beside the opening ([`straddles_doorway`]) — m. 0.6 m, a little over half the
    /// chair's length: a chair wedged in a doorway it entered at an angle stands with its
    /// centre about at the wall's near face and its front half in the opening, and backing
    /// up `backup_distance_m` left its front there, so it drove in again at the same angle
    /// (six of the seven corridor side doors of issue 13's seed-19 survey that ended
    /// "stuck"). Elsewhere the longer back-up did harm: applied everywhere, the paper
    /// scenes' stress users (turning hard at the exit, the chair past the wall) lost five
    /// successes and gained a colliding episode.
    pub doorway_backup_distance_m: f32,
    /// The shortest back-up worth making, m: where the full distance is not clear the
    /// chair reverses the longest clear distance in steps of this, down to it (two
    /// costmap cells: less does not change which rollouts are open). Equal to
    /// `backup_distance_m`: all or nothing, as before stop 43.
    pub backup_min_m: f32,
    /// The back-up's speed, m/s (the planner's slow creep).
    pub backup_speed: f32,
    /// Back-ups per assistance request before "stuck" stands (0: never back up).
    pub max_backups: u32,
}

impl Default for StuckParams {
    fn default() -> Self {
        Self {
            after_s: 3.0,
            min_progress_m: 0.05,
            forward_point_m: 0.4,
            final_approach_m: 0.3,
            heading_weight_m: 0.5,
            backup_after_s: 1.5,
            backup_distance_m: 0.3,
            doorway_backup_distance_m: 0.6,
            backup_min_m: 0.1,
            backup_speed: 0.1,
            max_backups: 2,
        }
    }
}

/// How near the wall's centre line the middle of the chair's front edge must come for the
/// chair to stand across the wall ([`straddles_doorway`]), m: half the thickest wall the
/// generated layouts build (0.35 m), and a little; the detector gives the doorway's centre
/// on the wall's centre line but no thickness.
pub const STRADDLE_REACH_M: f32 = 0.2;

/// Whether a chair at `pose` with footprint half extents `half` stands across the wall of
/// `doorway` (world frame; its centre on the wall's centre line, its normal through the
/// door): its centre before the centre line, the middle of its front edge less than
/// `reach_m` before it or past it, and its centre within the opening's half width plus the
/// chair's half width of the opening's centre along the wall. Where this holds a back-up goes
/// [`StuckParams::doorway_backup_distance_m`].
pub fn straddles_doorway(
    pose: Pose2,
    half: Vec2,
    doorway: &crate::doorway::Doorway,
    reach_m: f32,
) -> bool {
    let n = doorway.normal.normalize_or_zero();
    let rel = pose.position() - doorway.center;
    let centre = rel.dot(n);
    let front = centre + half.x * pose.forward().dot(n);
    let lateral = rel.dot(n.perp()).abs();
    centre < 0.0 && front > -reach_m && lateral <= 0.5 * doorway.width + half.y
}

/// The watch: the mark (pose and time of the last progress).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ProgressWatch {
    mark: Option<(Pose2, f32)>,
}

impl ProgressWatch {
    /// Moves the mark here without judging (the chair moves by the user's authority in a
    /// blend: going elsewhere than the planner would is not being stuck).
    pub fn hold(&mut self, t: f32, pose: Pose2) {
        self.mark = Some((pose, t));
    }

    /// Forgets the mark (a new goal, or assistance ended).
    pub fn reset(&mut self) {
        self.mark = None;
    }

    /// How long, at time `t`, s, since the last progress (0 before the first cycle).
    pub fn stalled_s(&self, t: f32) -> f32 {
        self.mark.map_or(0.0, |(_, since)| (t - since).max(0.0))
    }

    /// One cycle at time `t`, s: whether the chair has made no progress for
    /// `p.after_s`. `cost_to_go` is the planner's field (infinite or `None` where it does
    /// not reach).
    pub fn update(
        &mut self,
        t: f32,
        pose: Pose2,
        goal: Pose2,
        cost_to_go: impl Fn(Vec2) -> Option<f32>,
        p: &StuckParams,
    ) -> bool {
        let measure = |q: Pose2| -> f32 {
            let c = |x: Vec2| cost_to_go(x).unwrap_or(f32::INFINITY);
            // The forward point never passes the goal: past it the cost-to-go rises again, and
            // a chair creeping the last decimetres would cancel its own progress.
            let ahead = p
                .forward_point_m
                .min(q.position().distance(goal.position()));
            let mut m = c(q.position()) + c(q.position() + q.forward() * ahead);
            if q.position().distance(goal.position()) < p.final_approach_m {
                m += p.heading_weight_m * wrap_angle(goal.theta - q.theta).abs();
            }
            m
        };
        let Some((mark, since)) = self.mark else {
            self.mark = Some((pose, t));
            return false;
        };
        let (now, then) = (measure(pose), measure(mark));
        let progressed = now.is_finite() && (!then.is_finite() || now <= then - p.min_progress_m);
        if progressed {
            self.mark = Some((pose, t));
            return false;
        }
        t - since >= p.after_s
    }
}

/// The back-ups made in this request, and the one under way (see the module docs).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BackUps {
    /// Where the back-up under way started, and how far it goes, m.
    from: Option<(Pose2, f32)>,
    used: u32,
}

impl BackUps {
    /// Forgets the back-ups (the goal reached, or assistance ended).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Whether a back-up is under way.
    pub fn is_active(&self) -> bool {
        self.from.is_some()
    }

    /// Back-ups started in this request.
    pub fn used(&self) -> u32 {
        self.used
    }

    /// One control cycle: the reverse speed target while backing up, `None` otherwise.
    /// `stalled_s` is the watch's time without progress ([`ProgressWatch::stalled_s`]),
    /// `standing` whether the chair is (nearly) still, and `clear(d)` whether reversing
    /// `d` metres from `pose` is clear. A back-up goes the longest clear distance of
    /// `backup_distance_m`, less `backup_min_m` at a time, down to `backup_min_m`; one
    /// under way ends once it has gone that far, or when what remains of it is no longer
    /// clear.
    pub fn step(
        &mut self,
        pose: Pose2,
        stalled_s: f32,
        standing: bool,
        p: &StuckParams,
        clear: impl Fn(f32) -> bool,
    ) -> Option<f32> {
        if let Some((from, distance)) = self.from {
            let remaining = distance - from.position().distance(pose.position());
            if remaining <= 0.0 || !clear(remaining) {
                self.from = None;
                return None;
            }
            return Some(-p.backup_speed);
        }
        let due = standing && stalled_s >= p.backup_after_s && self.used < p.max_backups;
        if !due {
            return None;
        }
        let (full, step) = (p.backup_distance_m, p.backup_min_m);
        let mut d = full;
        while d >= step - 1e-6 {
            if clear(d) {
                self.used += 1;
                self.from = Some((pose, d));
                return Some(-p.backup_speed);
            }
            if step <= 0.0 {
                break;
            }
            d -= step;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chair_stands_across_a_doorway_s_wall_only_with_its_front_in_the_opening() {
        // A 0.9 m door in the wall y = 3 (centre line), passed northward; the chair's
        // footprint 1.05 × 0.65 m.
        let door = crate::doorway::Doorway {
            center: Vec2::new(0.0, 3.0),
            normal: Vec2::Y,
            width: 0.9,
            confidence: 1.0,
        };
        let half = Vec2::new(0.525, 0.325);
        let north = std::f32::consts::FRAC_PI_2;
        let at = |x: f32, y: f32, theta: f32| {
            straddles_doorway(Pose2::new(x, y, theta), half, &door, STRADDLE_REACH_M)
        };
        // Wedged 15° off the axis, the centre 0.2 m before the centre line: across.
        assert!(at(0.05, 2.8, north - 0.26));
        // Straight in, the front just past the centre line: across.
        assert!(at(0.0, 2.45, north));
        // 1 m before the door, facing it: the front 0.475 m short of the line, not yet.
        assert!(!at(0.0, 2.0, north));
        // Backing toward the door (the front away from it): not across.
        assert!(!at(0.0, 2.6, -north));
        // The centre through (the exit, where the stress users turn hard): not across.
        assert!(!at(0.0, 3.1, north));
        // Against the wall 1 m beside the opening: not the doorway.
        assert!(!at(1.5, 2.6, north));
    }

    /// A field that is the straight-line distance to the goal at (3, 0).
    fn field(p: Vec2) -> Option<f32> {
        Some(p.distance(Vec2::new(3.0, 0.0)))
    }

    #[test]
    fn driving_on_is_progress_and_pushing_against_a_wall_is_stuck_after_the_named_time() {
        let p = StuckParams::default();
        let goal = Pose2::new(3.0, 0.0, 0.0);
        let mut w = ProgressWatch::default();
        // Driving toward the goal at 0.3 m/s for 5 s: never stuck.
        for k in 0..100 {
            let t = k as f32 * 0.05;
            assert!(!w.update(t, Pose2::new(0.3 * t - 1.0, 0.0, 0.0), goal, field, &p));
        }
        // Then standing still (pushing against something): stuck once 3 s have passed.
        let here = Pose2::new(0.5, 0.0, 0.0);
        let t0 = 5.0;
        let mut stuck_at = None;
        for k in 0..100 {
            let t = t0 + k as f32 * 0.05;
            if w.update(t, here, goal, field, &p) && stuck_at.is_none() {
                stuck_at = Some(t);
            }
        }
        let at = stuck_at.expect("standing still must become stuck");
        assert!((at - t0 - p.after_s).abs() < 0.2, "stuck at {at}");
    }

    #[test]
    fn creeping_the_last_decimetres_to_the_goal_is_progress() {
        // The arrival speed limit slows the chair to a few cm/s near the goal; its forward
        // point would pass the goal there, where the cost-to-go rises as fast as the centre's
        // falls.
        let p = StuckParams::default();
        let goal = Pose2::new(3.0, 0.0, 0.0);
        let mut w = ProgressWatch::default();
        for k in 0..300 {
            let t = k as f32 * 0.05;
            let x = 2.5 + 0.025 * t;
            assert!(
                !w.update(t, Pose2::new(x, 0.0, 0.0), goal, field, &p),
                "stuck at x = {x}, {:.2} m from the goal",
                3.0 - x
            );
        }
    }

    #[test]
    fn a_stalled_chair_backs_up_its_distance_at_most_max_backups_times_and_only_where_clear() {
        let p = StuckParams::default();
        let mut b = BackUps::default();
        let here = Pose2::new(0.0, 0.0, 0.0);
        // Not yet due, or moving: nothing.
        assert_eq!(
            b.step(here, p.backup_after_s - 0.1, true, &p, |_| true),
            None
        );
        assert_eq!(b.step(here, p.backup_after_s, false, &p, |_| true), None);
        // Due but the reverse is not clear: nothing, and no back-up is used up.
        assert_eq!(b.step(here, p.backup_after_s, true, &p, |_| false), None);
        assert_eq!(b.used(), 0);
        // Due and clear: reverse at the back-up speed until the distance is covered.
        let mut x = 0.0;
        let mut cycles = 0;
        while let Some(v) = b.step(Pose2::new(x, 0.0, 0.0), 5.0, true, &p, |_| true) {
            assert_eq!(v, -p.backup_speed);
            x += v * 0.05;
            cycles += 1;
            assert!(cycles < 1000, "the back-up never ended");
        }
        assert!(
            (-x - p.backup_distance_m).abs() <= p.backup_speed * 0.05 + 1e-6,
            "{x}"
        );
        assert!(!b.is_active());
        // A back-up whose remaining reverse stops being clear ends there.
        assert!(b.step(here, 5.0, true, &p, |_| true).is_some());
        assert_eq!(b.step(here, 5.0, true, &p, |_| false), None);
        // Both used: no third, and a reset gives them back.
        assert_eq!(b.used(), p.max_backups);
        assert_eq!(b.step(here, 5.0, true, &p, |_| true), None);
        b.reset();
        assert!(b.step(here, 5.0, true, &p, |_| true).is_some());
    }

    #[test]
    fn where_the_full_back_up_is_not_clear_the_chair_reverses_the_longest_clear_distance() {
        let p = StuckParams::default();
        assert!(p.backup_min_m < p.backup_distance_m);
        let run = |clear_to: f32| {
            let mut b = BackUps::default();
            let mut x = 0.0f32;
            let mut cycles = 0;
            // Clear as far back as `clear_to` from the start (x = 0), nothing beyond.
            while let Some(v) = b.step(Pose2::new(x, 0.0, 0.0), 5.0, true, &p, |d| {
                -x + d <= clear_to + 1e-4
            }) {
                x += v * 0.05;
                cycles += 1;
                assert!(cycles < 1000, "the back-up never ended");
            }
            (-x, b.used())
        };
        // The full distance where it is clear.
        let (went, used) = run(1.0);
        assert!((went - p.backup_distance_m).abs() <= 0.006, "{went}");
        assert_eq!(used, 1);
        // Clear to 0.25 m: the longest clear step down from 0.3 m, 0.2 m.
        let (went, used) = run(p.backup_distance_m - 0.5 * p.backup_min_m);
        let want = p.backup_distance_m - p.backup_min_m;
        assert!((went - want).abs() <= 0.006, "{went} vs {want}");
        assert_eq!(used, 1);
        // Less than the shortest back-up clear: none.
        assert_eq!(run(0.5 * p.backup_min_m), (0.0, 0));
        // All or nothing when the shortest is the full distance (before stop 43).
        let strict = StuckParams {
            backup_min_m: p.backup_distance_m,
            ..p
        };
        let mut b = BackUps::default();
        assert_eq!(
            b.step(Pose2::new(0.0, 0.0, 0.0), 5.0, true, &strict, |d| d <= 0.25),
            None
        );
    }

    #[test]
    fn turning_to_face_the_path_is_progress_and_no_field_is_none() {
        let p = StuckParams::default();
        let goal = Pose2::new(3.0, 0.0, 0.0);
        let mut w = ProgressWatch::default();
        // Turning in place from facing away (180°) to facing the goal at 0.35 rad/s: 9 s.
        for k in 0..180 {
            let t = k as f32 * 0.05;
            let theta = std::f32::consts::PI - 0.35 * t;
            assert!(
                !w.update(t, Pose2::new(0.0, 0.0, theta.max(0.0)), goal, field, &p),
                "stuck while turning at t = {t}"
            );
        }
        let mut none = ProgressWatch::default();
        let stuck = (0..80).any(|k| {
            none.update(
                k as f32 * 0.05,
                Pose2::new(0.05 * k as f32, 0.0, 0.0),
                goal,
                |_| None,
                &p,
            )
        });
        assert!(stuck, "no field reaching the chair is no progress");
    }
}
