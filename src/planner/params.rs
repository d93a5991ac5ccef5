//! The local planner's parameters ([`PlannerParams`]) and their validation.

use serde::{Deserialize, Serialize};

use crate::error::InputError;

/// Parameters of the local planner, with defaults for an indoor power wheelchair.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerParams {
    /// How often the planner runs, Hz (move_base's `controller_frequency`: 20 Hz).
    pub control_rate: f32,
    /// Top speed the planner commands in open space, m/s (below the chair's 1.0 m/s: a
    /// passenger is on board, and indoor chairs are driven at walking pace).
    pub max_speed: f32,
    /// Top speed where the inflated cost reaches 252 (touching the inscribed radius),
    /// m/s; the allowed speed falls linearly with the highest cost along a rollout from
    /// `max_speed` at cost 0. Through a 0.86 m doorway (cost ≈ 200 on its centre line) this
    /// allows about 0.35–0.45 m/s (issue: ≤ ~0.6 m/s in doorways).
    pub slow_speed: f32,
    /// Lowest speed the planner commands, m/s: 0 means it never reverses (turning in
    /// place stays allowed).
    pub min_speed: f32,
    /// Top angular speed the planner commands, rad/s (≤ the chair's limit).
    pub max_angular_speed: f32,
    /// Rollout horizon, seconds (DWB's `sim_time`, 1.7 s).
    pub sim_time: f32,
    /// Besides the plain arc (the turn held for the whole horizon), each turning target is
    /// also rolled out turning for only this long and then driving straight, seconds:
    /// constant arcs cannot express "correct the heading by a few degrees, then go", which
    /// is what lining up with a doorway takes.
    pub turn_time: f32,
    /// Longest step between checked poses of a rollout, seconds.
    pub sim_step: f32,
    /// Linear speed targets sampled across `[min_speed, max_speed]` (plus the current
    /// speed).
    pub v_samples: u32,
    /// Angular speed targets sampled across `[−max_angular_speed, max_angular_speed]`
    /// (plus the current turn rate).
    pub w_samples: u32,
    /// Margin added around the footprint rectangle for the collision check, metres
    /// (costmap_2d's `footprint_padding`, 0.01 m; a little more here for a passenger).
    pub footprint_padding: f32,
    /// Goal position tolerance, metres (issue: 10 cm).
    pub xy_goal_tolerance: f32,
    /// Goal heading tolerance, radians (issue: 10°).
    pub yaw_goal_tolerance: f32,
    /// Once the position tolerance was met, it stays met (latched, as move_base's
    /// `latch_xy_goal_tolerance`) while within this multiple of it, so turning in place
    /// to the goal heading is not undone by centimetres of drift.
    pub latch_slack: f32,
    /// Distance ahead of the chair's centre of the point that should also lie on the
    /// path, metres (DWB's `forward_point_distance`, 0.325 m): it aligns the chair with
    /// the path, and at the goal with the goal heading.
    pub forward_point_distance: f32,
    /// Weight of the cost-to-go at a rollout's end (per cost-weighted metre).
    pub progress_weight: f32,
    /// Weight of the end's distance from the path (per metre).
    pub path_weight: f32,
    /// Weight of the forward point's distance from the path (per metre).
    pub align_weight: f32,
    /// Weight of the highest obstacle cost of the swept footprint along a rollout (per 252;
    /// [`super::dwa::FootprintClearance`]).
    pub obstacle_weight: f32,
    /// Weight of the fraction of a rollout spent on unknown cells.
    pub unknown_weight: f32,
    /// Weight of the end's heading error to the goal heading (per radian), applied when
    /// the end is within `final_approach_distance` of the goal.
    pub heading_weight: f32,
    /// Distance from the goal within which the goal heading is scored, metres.
    pub final_approach_distance: f32,
    /// Speed limit near the goal: at most this gain times the distance to the goal, 1/s.
    pub arrival_gain: f32,
    /// The arrival limit never goes below this, m/s.
    pub arrival_min_speed: f32,
    /// Weight of the inflated cost in the grid path's step cost: a step costs its length
    /// times `1 + cost_weight · cost / 252`.
    pub cost_weight: f32,
    /// Extra step cost of unknown cells (and of the space beyond the window), per metre.
    /// The default, `cost_weight`, prices an unknown cell as the costliest passable one
    /// (cost 252), as Nav2's NavFn does with `allow_unknown` (an unknown cell becomes
    /// `COST_OBS - 1`): the path crosses unseen space where it must, never to avoid a
    /// narrow but observed passage. At 0.5 it left a 1.5 m corridor through the unseen
    /// wall behind the chair (issue 13).
    pub unknown_penalty: f32,
    /// Length of the final approach line back from the goal against its heading, metres
    /// ([`path::FieldParams::approach_length`]): 2 m puts its start 1 m in front of a
    /// doorway whose goal is 1 m past it.
    pub approach_length: f32,
    /// Cost-to-go per metre along the approach line ([`path::FieldParams::approach_rate`]).
    pub approach_rate: f32,
    /// Goals farther than this from the chair are "off the costmap", metres: the local
    /// planner works within its window and a short horizon beyond (a doorway seen at the
    /// Kinect's 4 m range plus the 1 m to the goal, with margin).
    pub max_goal_distance: f32,
    /// How a swept footprint that enters unknown cells is treated (issue 13, item 2).
    pub unknown_sweep: UnknownSweepParams,
}

/// The rule for rollouts whose swept footprint enters cells never observed (not in the
/// paper; Nav2's `track_unknown_space` with a creep allowance). The depth camera sees
/// nothing nearer than 0.8 m nor outside its 57° view, so the space beside and behind the
/// chair is mostly unknown: turning in place there into an unseen wall is what the
/// planner did before this rule. A *blind* rollout (its padded footprint overlaps an
/// unknown cell, or the window's edge, somewhere along the horizon) is admitted only when
/// its targets are within the creep speeds and the side IR beams confirm it
/// ([`SideClearance`]): each side is taken as walls at its beams' ranges (the beam nearest
/// along the chair, and beyond the outermost beams the line through the two outermost hits
/// where an oblique wall closes in), and every swept corner must
/// stay `ir_margin_m` inside those walls ([`crate::planner::dwa::Rollout::ir_confirmed`]).
/// Ahead of the chair, where no side beam looks, the creep speed and the collision
/// monitor are the protection. Cells under the chair's own footprint are known free (the
/// perception clears them, as Nav2's footprint clearing does).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct UnknownSweepParams {
    /// Apply the rule (false: unknown cells are only penalised by `unknown_weight`, the
    /// behaviour before issue 13).
    pub enabled: bool,
    /// Highest linear target speed of a blind rollout, m/s (0.15 m/s: the chair stops
    /// from it within 1 cm at its 2 m/s² braking limit).
    pub creep_speed: f32,
    /// Highest angular target speed of a blind rollout, rad/s (0.35 rad/s: the front
    /// corners, 0.62 m from the centre, move at 0.22 m/s).
    pub creep_angular_speed: f32,
    /// How far inside the walls the side beams see a blind rollout's swept corners must
    /// stay, m (5 cm: one costmap cell, and the IR noise at 1 m, 2 cm, twice).
    pub ir_margin_m: f32,
    /// The unknown cells the footprint overlaps where the chair stands do not make a
    /// rollout blind ([`super::dwa::FootprintChecker::enters_unknown_beyond`]): the chair's
    /// body is there. Off (the default, as before): a chair whose padded footprint reaches
    /// one unknown cell at a corner has every rollout blind, admitted only as an
    /// IR-confirmed creep (issue 13, `corridor-19-0025`: the planner held (0, 0) until
    /// "stuck"; on, it drives through). Off by default: on, the planner drives the paper's
    /// scenes at full speed from the start instead of creeping, and passes the wall_left
    /// and wall_right doors with 4.9 cm of clearance against 7.5 (the suite asks 5 cm;
    /// test `assist::the_detected_doorway_leads_the_planner_through_every_paper_scene`).
    /// Measured in the README.
    pub exempt_standing_cells: bool,
}

impl Default for UnknownSweepParams {
    fn default() -> Self {
        Self {
            enabled: true,
            creep_speed: 0.15,
            creep_angular_speed: 0.35,
            ir_margin_m: 0.05,
            exempt_standing_cells: false,
        }
    }
}

/// What the side IR beams see on one side of the chair: per beam, its position along the
/// chair's axis and its range beyond the side (infinite for no return), chair frame, m.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SideLine {
    beams: [(f32, f32); 4],
    n: usize,
    /// A reading on this side was lost: nothing on it is confirmed.
    lost: bool,
}

impl SideLine {
    /// Adds one beam's reading: `Some(range)` for a return, `None` for no return within
    /// its range; a lost reading is [`SideLine::lose`].
    pub fn add(&mut self, x: f32, range: Option<f32>) {
        if self.n < self.beams.len() {
            self.beams[self.n] = (x, range.map_or(f32::INFINITY, |r| r.max(0.0)));
            self.n += 1;
        }
    }

    /// Marks a lost reading.
    pub fn lose(&mut self) {
        self.lost = true;
    }

    /// Whether a reading on this side was lost (so nothing on it is confirmed).
    pub fn is_lost(&self) -> bool {
        self.lost
    }

    /// How far beyond the side the seen wall lies at `x` along the chair's axis, m: the
    /// range of the beam nearest in x; ahead of the front beam (behind the rear one), when
    /// that beam has a hit, also no farther than the line through it and the next hit,
    /// where an oblique wall closes in. Infinite with no beam, 0 when a reading is lost.
    pub fn at(&self, x: f32) -> f32 {
        if self.lost {
            return 0.0;
        }
        let beams = &self.beams[..self.n];
        let Some(&(_, near)) = beams
            .iter()
            .min_by(|a, b| (a.0 - x).abs().total_cmp(&(b.0 - x).abs()))
        else {
            return f32::INFINITY;
        };
        let hits: Vec<(f32, f32)> = beams.iter().copied().filter(|b| b.1.is_finite()).collect();
        let (lo, hi) = beams
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), b| {
                (l.min(b.0), h.max(b.0))
            });
        // A beam with no return there says nothing closes in ahead of it.
        if hits.len() < 2 || (x >= lo && x <= hi) || !near.is_finite() {
            return near;
        }
        // The two hits nearest the end x lies beyond.
        let mut hits = hits;
        hits.sort_by(|a, b| (a.0 - x).abs().total_cmp(&(b.0 - x).abs()));
        let ((x0, r0), (x1, r1)) = (hits[0], hits[1]);
        if (x0 - x1).abs() < 1e-4 {
            return near;
        }
        let line = r0 + (r1 - r0) * (x - x0) / (x1 - x0);
        near.min(line).max(0.0)
    }
}

/// What the side IR beams see beside the chair, each side taken as a wall through its
/// hits ([`SideLine`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SideClearance {
    pub left: SideLine,
    pub right: SideLine,
}

impl SideClearance {
    /// Nothing confirmed (no IR, or lost readings).
    pub const NONE: Self = Self {
        left: SideLine {
            beams: [(0.0, 0.0); 4],
            n: 0,
            lost: true,
        },
        right: SideLine {
            beams: [(0.0, 0.0); 4],
            n: 0,
            lost: true,
        },
    };

    /// Whether a point (x, y) of the swept footprint, in the chair frame where the beams
    /// were read, stays `margin` inside the walls seen beyond the sides (half width
    /// `half_width`), m.
    pub fn admits(&self, x: f32, y: f32, half_width: f32, margin: f32) -> bool {
        y.abs() <= self.side_of(y).at(x) + half_width - margin
    }

    /// Whether the side that would confirm a point at `y` (chair frame, m; as
    /// [`Self::admits`] reads it) lost a reading.
    pub fn is_lost_at(&self, y: f32) -> bool {
        self.side_of(y).is_lost()
    }

    /// The side a point at `y` lies on: left for `y ≥ 0`.
    fn side_of(&self, y: f32) -> &SideLine {
        if y >= 0.0 { &self.left } else { &self.right }
    }
}

impl Default for PlannerParams {
    fn default() -> Self {
        Self {
            control_rate: 20.0,
            max_speed: 0.8,
            slow_speed: 0.25,
            min_speed: 0.0,
            max_angular_speed: 1.0,
            sim_time: 1.5,
            turn_time: 0.5,
            sim_step: 0.1,
            v_samples: 6,
            w_samples: 11,
            footprint_padding: 0.02,
            xy_goal_tolerance: 0.10,
            yaw_goal_tolerance: 10f32.to_radians(),
            latch_slack: 1.5,
            forward_point_distance: 0.4,
            progress_weight: 1.0,
            path_weight: 1.0,
            align_weight: 1.0,
            obstacle_weight: 0.05,
            unknown_weight: 0.3,
            heading_weight: 0.3,
            final_approach_distance: 0.6,
            arrival_gain: 0.6,
            arrival_min_speed: 0.05,
            cost_weight: 3.0,
            unknown_penalty: 3.0,
            approach_length: 2.0,
            approach_rate: 1.0,
            max_goal_distance: 6.0,
            unknown_sweep: UnknownSweepParams::default(),
        }
    }
}

impl PlannerParams {
    /// Checks the parameters; the error names the field (`planner.<field>`).
    pub fn validate(&self) -> Result<(), InputError> {
        let positive = [
            ("control_rate", self.control_rate),
            ("max_speed", self.max_speed),
            ("max_angular_speed", self.max_angular_speed),
            ("sim_time", self.sim_time),
            ("sim_step", self.sim_step),
            ("turn_time", self.turn_time),
            ("xy_goal_tolerance", self.xy_goal_tolerance),
            ("yaw_goal_tolerance", self.yaw_goal_tolerance),
            ("max_goal_distance", self.max_goal_distance),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(InputError::value(
                    format!("planner.{name}"),
                    format!("must be a positive number, got {v}"),
                ));
            }
        }
        let non_negative = [
            ("slow_speed", self.slow_speed),
            ("footprint_padding", self.footprint_padding),
            ("forward_point_distance", self.forward_point_distance),
            ("progress_weight", self.progress_weight),
            ("path_weight", self.path_weight),
            ("align_weight", self.align_weight),
            ("obstacle_weight", self.obstacle_weight),
            ("unknown_weight", self.unknown_weight),
            ("heading_weight", self.heading_weight),
            ("final_approach_distance", self.final_approach_distance),
            ("arrival_gain", self.arrival_gain),
            ("arrival_min_speed", self.arrival_min_speed),
            ("cost_weight", self.cost_weight),
            ("unknown_penalty", self.unknown_penalty),
            ("approach_length", self.approach_length),
            ("approach_rate", self.approach_rate),
            ("unknown_sweep.creep_speed", self.unknown_sweep.creep_speed),
            (
                "unknown_sweep.creep_angular_speed",
                self.unknown_sweep.creep_angular_speed,
            ),
            ("unknown_sweep.ir_margin_m", self.unknown_sweep.ir_margin_m),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(InputError::value(
                    format!("planner.{name}"),
                    format!("must be zero or a positive number, got {v}"),
                ));
            }
        }
        if !(self.min_speed.is_finite() && self.min_speed <= 0.0) {
            return Err(InputError::value(
                "planner.min_speed",
                format!("must be zero or negative (reverse), got {}", self.min_speed),
            ));
        }
        if self.slow_speed > self.max_speed {
            return Err(InputError::value(
                "planner.slow_speed",
                format!("{} is above max_speed {}", self.slow_speed, self.max_speed),
            ));
        }
        if !(self.latch_slack.is_finite() && self.latch_slack >= 1.0) {
            return Err(InputError::value(
                "planner.latch_slack",
                format!("must be at least 1, got {}", self.latch_slack),
            ));
        }
        if self.v_samples < 2 || self.w_samples < 3 {
            return Err(InputError::value(
                "planner.v_samples",
                format!(
                    "need at least 2 speed and 3 turn-rate samples, got {} and {}",
                    self.v_samples, self.w_samples
                ),
            ));
        }
        Ok(())
    }

    /// The control period, seconds.
    pub fn control_period(&self) -> f32 {
        1.0 / self.control_rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_side_is_the_nearest_beams_wall_and_an_oblique_wall_closes_in_ahead() {
        // A wall 0.5 m beside the chair, parallel: the same everywhere.
        let mut parallel = SideLine::default();
        for x in [0.4, 0.0, -0.4] {
            parallel.add(x, Some(0.5));
        }
        assert!((parallel.at(0.55) - 0.5).abs() < 1e-6);
        assert!((parallel.at(-0.55) - 0.5).abs() < 1e-6);
        // A wall closing in ahead (0.3 at the front beam, 0.5 mid, 0.7 rear): 0.225 at the
        // front corner, 0.125 m ahead of the front beam.
        let mut oblique = SideLine::default();
        for (x, r) in [(0.4, 0.3), (0.0, 0.5), (-0.4, 0.7)] {
            oblique.add(x, Some(r));
        }
        assert!(
            (oblique.at(0.525) - 0.2375).abs() < 1e-4,
            "{}",
            oblique.at(0.525)
        );
        assert!(
            (oblique.at(0.1) - 0.5).abs() < 1e-6,
            "the mid beam is nearest"
        );
        assert!(
            (oblique.at(-0.6) - 0.7).abs() < 1e-6,
            "opening behind: the rear range"
        );
        // No return at the front: nothing closes in there.
        let mut open_front = SideLine::default();
        open_front.add(0.4, None);
        open_front.add(0.0, Some(0.4));
        open_front.add(-0.4, Some(0.8));
        assert_eq!(open_front.at(0.55), f32::INFINITY);
        // A lost reading confirms nothing; no beam at all sees nothing.
        let mut lost = parallel;
        lost.lose();
        assert_eq!(lost.at(0.0), 0.0);
        assert_eq!(SideLine::default().at(0.0), f32::INFINITY);
        let side = SideClearance {
            left: oblique,
            right: parallel,
        };
        assert!(side.admits(0.525, 0.325 + 0.18, 0.325, 0.05));
        assert!(!side.admits(0.525, 0.325 + 0.2, 0.325, 0.05));
        assert!(side.admits(0.0, -(0.325 + 0.44), 0.325, 0.05));
        assert!(!SideClearance::NONE.admits(0.0, 0.33, 0.325, 0.05));
    }
}
