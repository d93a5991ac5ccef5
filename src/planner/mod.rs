//! The local planner, in move_base's role (Sec. IV-B): dynamic-window rollouts of
//! (v, ω) on the inflated rolling costmap, toward the doorway goal, at 20 Hz. Its output
//! (v_P, ω_P) is the "safe command" blending pulls the user toward (Sec. III-B, Eq. 3).
//!
//! Each cycle ([`LocalPlanner::plan`]):
//! 1. Checks its input: a non-finite pose or velocity, or a pose off the costmap, is
//!    [`PlannerStatus::InvalidPose`]; a non-finite goal, a goal farther than
//!    `max_goal_distance`, a goal whose cell is lethal or inscribed, or a goal where the
//!    chair's footprint would overlap a lethal cell is [`PlannerStatus::InvalidGoal`].
//!    Every status other than `Driving` comes with a zero command.
//! 2. Builds (or reuses, when neither the costmap revision nor the goal changed) the
//!    cost-weighted Dijkstra field from the goal ([`path::NavField`], seeded with a final
//!    approach line back from the goal along its heading, so paths arrive lined up with
//!    a doorway) and the footprint tables ([`dwa::FootprintChecker`]), and descends the
//!    field from the chair to get the grid path. No path from the chair is
//!    [`PlannerStatus::NoPath`].
//! 3. Within the xy goal tolerance it turns in place to the goal heading, then reports
//!    [`PlannerStatus::GoalReached`] (10 cm, 10°).
//! 4. Otherwise samples targets over the whole admissible (v, ω) range, simulates each
//!    for `sim_time` seconds ramping from the current velocity under the chair's
//!    acceleration limits (as a plain arc, and turning for `turn_time` then straight),
//!    drops every rollout whose rectangular footprint ever overlaps a
//!    lethal cell (so it never commands into lethal cost) or whose target speed is above
//!    what the cost along it allows (slow near obstacles), and scores the rest:
//!    cost-to-go at the end (progress along the grid path), distance of the end and of a
//!    point ahead of it from the path (stay on it, aligned), the highest obstacle cost of
//!    the swept footprint (the costmap's inflation formula at the chair rectangle's
//!    clearance, not the centre cell's cost: [`dwa::FootprintClearance`]; it also sets the
//!    speed limit), and near the goal the heading error. The command is the best rollout's velocity
//!    after one control period, which lies inside the dynamic window. No admissible
//!    rollout is [`PlannerStatus::NoFeasibleTrajectory`].
//!
//!    The checks cost most of a cycle, and most targets cannot win, so each target's end
//!    pose is found first from the kinematics alone ([`dwa::rollout_end`], bit-identical
//!    to the checked rollout's end) and scored without the two terms that depend on the
//!    way there (obstacle cost and unknown fraction, never negative): a lower bound of its
//!    score. Targets are checked best bound first, and once the best score found is below
//!    the next bound the rest are skipped. The choice is the same as checking every target
//!    in order and keeping the first of the lowest score
//!    ([`LocalPlanner::set_exhaustive`] does that, for the test that holds them equal).
//!
//! **Unknown space** ([`UnknownSweepParams`]): a rollout whose footprint enters cells never
//! observed is *blind*; it is admitted only with targets within the creep speeds and, when
//! it turns, only while the side IR beams confirm the space beside the chair
//! ([`LocalPlanner::set_side_clearance`]). The creep targets are sampled besides the grid.
//! The turn in place at the goal follows the same rule.
//!
//! A goal beyond the rolling window (the doorway goal is 1 m past a door seen up to 4 m
//! away; the window reaches 3 m) is planned to through the window's edge, as if the
//! space beyond were unknown; the window catches up with it as the chair drives. So is a
//! goal on the window whose approach line runs off it: a side door past the window's edge
//! ([`path::NavField::compute_near`]).
//!
//! ```
//! use blendchair::chair::ChairParams;
//! use blendchair::geom::Pose2;
//! use blendchair::perception::{Costmap, CostmapParams, OccupancyGrid, OccupancyParams};
//! use blendchair::planner::{LocalPlanner, PlannerParams, PlannerStatus};
//! use blendchair::scene::Scene;
//! let scene = Scene::load("scenes/open_doorway.ron").unwrap();
//! let chair = ChairParams::default();
//! let grid = OccupancyGrid::from_scene(&scene, scene.start.position(), OccupancyParams::default()).unwrap();
//! let costmap = Costmap::from_grid(&grid, CostmapParams::default(), &chair).unwrap();
//! let mut planner = LocalPlanner::new(PlannerParams::default(), chair);
//! // The doorway goal: 1 m past the door's centre, heading through it.
//! let goal = Pose2::new(0.0, 4.0, std::f32::consts::FRAC_PI_2);
//! let out = planner.plan(&costmap, scene.start, (0.0, 0.0), goal);
//! assert_eq!(out.status, PlannerStatus::Driving);
//! assert!(out.v > 0.0);
//! ```

pub mod dwa;
pub mod params;
pub mod path;

pub use params::{PlannerParams, SideClearance, SideLine, UnknownSweepParams};

/// How far inside the back-up strip's boundary a cell centre must lie to count as in it, m:
/// float rounding, not a distance (a centre on the boundary is on neither side of it).
const BOUNDARY_M: f32 = 1e-4;

use glam::Vec2;
use serde::{Deserialize, Serialize};

use self::dwa::{
    FootprintChecker, FootprintClearance, RolloutLimits, approach, rollout_beyond, rollout_end,
};
use self::path::{FieldError, FieldParams, NavField, Polyline};
use crate::chair::ChairParams;
use crate::geom::{Pose2, wrap_angle};
use crate::perception::costmap::{Costmap, INSCRIBED};

/// What the planner is doing, or why it stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum PlannerStatus {
    /// Moving toward the goal.
    Driving,
    /// Within the position and heading tolerances: stopped.
    GoalReached,
    /// No grid path connects the chair with the goal (e.g. the doorway is blocked).
    NoPath,
    /// A path exists but no sampled trajectory is collision-free: stopped.
    NoFeasibleTrajectory,
    /// The goal is not finite, inside an obstacle (its cell lethal or inscribed, or the
    /// footprint at the goal on a lethal cell), or off the costmap (farther than
    /// `max_goal_distance`).
    InvalidGoal,
    /// The pose or velocity is not finite, or the pose is off the costmap.
    InvalidPose,
}

impl PlannerStatus {
    /// Whether the chair is meant to be stopped.
    pub fn is_stopped(self) -> bool {
        self != PlannerStatus::Driving
    }
}

/// One cycle's command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanOutput {
    /// Linear speed command v_P, m/s.
    pub v: f32,
    /// Angular speed command ω_P, rad/s (positive turns left).
    pub omega: f32,
    pub status: PlannerStatus,
}

impl PlanOutput {
    fn stop(status: PlannerStatus) -> Self {
        Self {
            v: 0.0,
            omega: 0.0,
            status,
        }
    }
}

#[derive(Debug, Clone)]
struct Cache {
    revision: u64,
    /// The goal the field was built for (position and heading: the approach line).
    goal: Pose2,
    field: Result<NavField, FieldError>,
    checker: FootprintChecker,
}

/// The local planner. Keeps its cached field and goal latch between cycles.
#[derive(Debug, Clone)]
pub struct LocalPlanner {
    params: PlannerParams,
    chair: ChairParams,
    cache: Option<Cache>,
    path: Vec<Vec2>,
    latched_goal: Option<Pose2>,
    field_builds: u64,
    side: SideClearance,
    /// The latest laser scan's hits, checked as exact points ([`Self::set_scan_points`]).
    scan: Vec<Vec2>,
    /// Check every target's rollout, in order, without the score bound (for the test that
    /// the bound changes no choice, and for benchmarks of what it saves).
    exhaustive: bool,
    /// Rollouts the score bound skipped, over every cycle so far.
    skipped: u64,
}

impl LocalPlanner {
    /// A planner for a chair. Call [`PlannerParams::validate`] on parameters that come
    /// from a user before building one.
    pub fn new(params: PlannerParams, chair: ChairParams) -> Self {
        Self {
            params,
            chair,
            cache: None,
            path: Vec::new(),
            latched_goal: None,
            field_builds: 0,
            side: SideClearance::NONE,
            scan: Vec::new(),
            exhaustive: false,
            skipped: 0,
        }
    }

    /// How many targets' rollouts the score bound skipped, over every cycle so far.
    pub fn rollouts_skipped(&self) -> usize {
        self.skipped as usize
    }

    /// Runs every target's rollout in order instead of bounding out the targets whose end
    /// alone scores worse than the best found: the same choice, slower (a test holds them
    /// equal; benchmarks measure the difference).
    pub fn set_exhaustive(&mut self, exhaustive: bool) {
        self.exhaustive = exhaustive;
    }

    /// The parameters.
    pub fn params(&self) -> &PlannerParams {
        &self.params
    }

    /// The grid path of the last cycle that had one (world points, chair to goal).
    pub fn path(&self) -> &[Vec2] {
        &self.path
    }

    /// How many times the Dijkstra field was (re)built, for tests of the cache.
    pub fn field_builds(&self) -> u64 {
        self.field_builds
    }

    /// What the side IR beams see, for the next cycles' blind rollouts
    /// ([`UnknownSweepParams`]); [`SideClearance::NONE`] (the default) confirms nothing.
    pub fn set_side_clearance(&mut self, side: SideClearance) {
        self.side = side;
    }

    /// The latest laser scan's hit points (world frame), for the next cycles: a rollout
    /// whose bare footprint comes over one is refused ([`dwa::hits_points`]). Empty (the
    /// default) without a scanner fitted for it (`perception.lidar.points`).
    pub fn set_scan_points(&mut self, points: Vec<Vec2>) {
        self.scan = points;
    }

    /// The cost-to-go (cost-weighted metres along the Dijkstra field) from a point to the
    /// goal of the latest cycle, on that cycle's field; `None` without a field, infinite
    /// where the field does not reach.
    pub fn cost_to_go(&self, p: Vec2) -> Option<f32> {
        match &self.cache.as_ref()?.field {
            Ok(f) => Some(f.value_at(p)),
            Err(_) => None,
        }
    }

    /// Whether a blind rollout with targets (v, ω), confirmed or not by the side IR, may
    /// be executed now.
    fn blind_admitted(&self, v: f32, omega: f32, ir_confirmed: bool) -> bool {
        let u = &self.params.unknown_sweep;
        let slow = v.abs() <= u.creep_speed + 1e-4 && omega.abs() <= u.creep_angular_speed + 1e-4;
        slow && ir_confirmed
    }

    /// Forgets the cached field and the goal latch.
    pub fn reset(&mut self) {
        self.cache = None;
        self.path.clear();
        self.latched_goal = None;
    }

    fn padded_half_extents(&self) -> Vec2 {
        self.chair.half_extents() + Vec2::splat(self.params.footprint_padding)
    }

    /// Whether backing straight up by `distance` from `pose` is clear on `costmap` (Nav2's
    /// BackUp recovery checks its reverse the same way): the padded footprint overlaps no
    /// lethal cell anywhere along it, and the strip it sweeps behind the chair — where no
    /// sensor looks — was observed (no unknown cell, nothing off the window). `false`
    /// until [`Self::plan`] has run on this costmap revision.
    pub fn reverse_is_clear(&self, costmap: &Costmap, pose: Pose2, distance: f32) -> bool {
        let Some(cache) = self
            .cache
            .as_ref()
            .filter(|c| c.revision == costmap.revision())
        else {
            return false;
        };
        if !(distance.is_finite() && distance >= 0.0 && pose.is_finite()) {
            return false;
        }
        let res = costmap.geometry().resolution;
        let step = 0.5 * res;
        let n = ((distance / step).ceil() as usize).max(1);
        let back = |d: f32| pose.position() - pose.forward() * d;
        if (1..=n).any(|k| {
            let q = back(distance * k as f32 / n as f32);
            cache.checker.collides(Pose2::new(q.x, q.y, pose.theta))
        }) {
            return false;
        }
        // The strip the body sweeps: from the rear edge back by `distance`, the body's width.
        // Its cells are judged as the perception's footprint clearing judges the chair's
        // own (a cell whose centre lies in the strip), so the cells the chair stood on and
        // drove over count as observed; a cell that only straddles the strip's edge holds
        // at most half a cell (2.5 cm) of it, inside the padding the lethal check above
        // already uses.
        let half = self.chair.half_extents();
        let g = costmap.geometry();
        let (x_lo, x_hi) = (-half.x - distance, -half.x);
        let corners = [
            Vec2::new(x_lo, -half.y),
            Vec2::new(x_lo, half.y),
            Vec2::new(x_hi, -half.y),
            Vec2::new(x_hi, half.y),
        ]
        .map(|c| g.to_cell_units(pose.transform_point(c)));
        let lo = corners
            .iter()
            .fold(Vec2::splat(f32::INFINITY), |a, c| a.min(*c));
        let hi = corners
            .iter()
            .fold(Vec2::splat(f32::NEG_INFINITY), |a, c| a.max(*c));
        if lo.x < 0.0 || lo.y < 0.0 || hi.x > g.size.x as f32 || hi.y > g.size.y as f32 {
            // The strip leaves the window: nothing is known there.
            return false;
        }
        let (x0, y0) = (lo.x.floor() as u32, lo.y.floor() as u32);
        let (x1, y1) = (
            (hi.x.ceil() as u32).min(g.size.x),
            (hi.y.ceil() as u32).min(g.size.y),
        );
        (y0..y1).all(|y| {
            (x0..x1).all(|x| {
                let c = glam::UVec2::new(x, y);
                let local = pose.inverse_transform_point(g.cell_center(c));
                // A centre on the strip's boundary (to rounding) is not inside it: the
                // footprint clearing's own test may have rounded it out.
                let inside = (x_lo + BOUNDARY_M..=x_hi - BOUNDARY_M).contains(&local.x)
                    && local.y.abs() <= half.y - BOUNDARY_M;
                !inside || costmap.cost(c) != crate::perception::costmap::NO_INFORMATION
            })
        })
    }

    /// One planning cycle. See the module documentation.
    pub fn plan(
        &mut self,
        costmap: &Costmap,
        pose: Pose2,
        velocity: (f32, f32),
        goal: Pose2,
    ) -> PlanOutput {
        let p = self.params;
        if !pose.is_finite() || !velocity.0.is_finite() || !velocity.1.is_finite() {
            return PlanOutput::stop(PlannerStatus::InvalidPose);
        }
        let geom = *costmap.geometry();
        if geom.is_empty() || !geom.contains(pose.position()) {
            return PlanOutput::stop(PlannerStatus::InvalidPose);
        }
        if !goal.is_finite() || goal.position().distance(pose.position()) > p.max_goal_distance {
            return PlanOutput::stop(PlannerStatus::InvalidGoal);
        }
        let goal_xy = goal.position();
        let stale = self
            .cache
            .as_ref()
            .is_none_or(|c| c.revision != costmap.revision() || c.goal != goal);
        if stale {
            let checker = match self.cache.take() {
                Some(c) if c.revision == costmap.revision() => c.checker,
                _ => FootprintChecker::new(costmap, self.padded_half_extents()),
            };
            let fp = FieldParams {
                cost_weight: p.cost_weight,
                unknown_penalty: p.unknown_penalty,
                approach_length: p.approach_length,
                approach_rate: p.approach_rate,
            };
            // Rollout ends lie within `sim_time · max_speed` of the chair, and the chair moves
            // on before the next costmap update: the field is needed that far (in
            // cost-weighted metres) beyond the chair's own cost-to-go.
            let reach = p.sim_time * p.max_speed + p.forward_point_distance + 0.5;
            let margin = reach * (1.0 + p.cost_weight.max(p.unknown_penalty)) * 1.1;
            let field = NavField::compute_near(costmap, goal, &fp, Some((pose.position(), margin)));
            self.field_builds += 1;
            self.cache = Some(Cache {
                revision: costmap.revision(),
                goal,
                field,
                checker,
            });
        }
        let cache = self.cache.as_ref().expect("cache was just filled");
        if let Some(c) = costmap.cost_at(goal_xy)
            && (c == INSCRIBED || c == crate::perception::costmap::LETHAL)
        {
            return PlanOutput::stop(PlannerStatus::InvalidGoal);
        }
        if geom.contains(goal_xy) && cache.checker.collides(goal) {
            return PlanOutput::stop(PlannerStatus::InvalidGoal);
        }
        let field = match &cache.field {
            Ok(f) => f,
            Err(FieldError::GoalInObstacle) => return PlanOutput::stop(PlannerStatus::InvalidGoal),
            Err(FieldError::NoEntry) => return PlanOutput::stop(PlannerStatus::NoPath),
        };

        // Goal tolerance, latched.
        if self.latched_goal.is_some_and(|g| g != goal) {
            self.latched_goal = None;
        }
        let dist = goal_xy.distance(pose.position());
        let yaw_err = wrap_angle(goal.theta - pose.theta);
        if dist <= p.xy_goal_tolerance {
            self.latched_goal = Some(goal);
        } else if dist > p.xy_goal_tolerance * p.latch_slack {
            self.latched_goal = None;
        }
        if self.latched_goal.is_some() {
            if yaw_err.abs() <= p.yaw_goal_tolerance {
                return PlanOutput::stop(PlannerStatus::GoalReached);
            }
            return self.turn_in_place(&cache.checker, pose, velocity, yaw_err);
        }

        let Some(path) = field.path_from(pose.position(), 3) else {
            self.path.clear();
            return PlanOutput::stop(PlannerStatus::NoPath);
        };
        // The part of the path within reach of the rollouts, extended past the goal along
        // the goal heading so the forward point lines up with it on the final approach.
        let reach = p.sim_time * p.max_speed + p.forward_point_distance + 0.5;
        let mut near: Vec<Vec2> = Vec::with_capacity(path.len() + 1);
        let mut acc = 0.0;
        let mut reached_goal = true;
        for (i, q) in path.iter().enumerate() {
            if i > 0 {
                acc += q.distance(path[i - 1]);
            }
            near.push(*q);
            if acc > reach {
                reached_goal = false;
                break;
            }
        }
        if reached_goal {
            near.push(goal_xy + goal.forward() * (1.5 * p.forward_point_distance));
        }
        let near = Polyline::new(near);

        let lim = RolloutLimits {
            linear_accel: self.chair.max_linear_accel,
            linear_decel: self.chair.max_linear_decel,
            angular_accel: self.chair.max_angular_accel,
            horizon: p.sim_time,
            max_step: p.sim_step,
            max_displacement: 1.5 * geom.resolution,
            circumscribed: self.padded_half_extents().length(),
            check_unknown: p.unknown_sweep.enabled,
            side: self.side,
            side_half_width: self.chair.width * 0.5,
            side_margin: p.unknown_sweep.ir_margin_m,
        };
        let arrival_cap = (p.arrival_gain * dist).max(p.arrival_min_speed);
        let v_hi = p
            .max_speed
            .min(self.chair.max_forward_speed)
            .min(arrival_cap);
        let v_lo = p.min_speed.max(-self.chair.max_reverse_speed);
        let w_hi = p.max_angular_speed.min(self.chair.max_angular_speed);
        let mut v_targets: Vec<f32> = (0..p.v_samples)
            .map(|i| v_lo + (v_hi - v_lo) * i as f32 / (p.v_samples - 1) as f32)
            .collect();
        if v_lo < 0.0 {
            v_targets.push(0.0);
        }
        v_targets.push(velocity.0.clamp(v_lo, v_hi));
        let mut w_targets: Vec<f32> = (0..p.w_samples)
            .map(|i| -w_hi + 2.0 * w_hi * i as f32 / (p.w_samples - 1) as f32)
            .collect();
        w_targets.push(velocity.1.clamp(-w_hi, w_hi));
        if p.unknown_sweep.enabled {
            // The creep targets, for blind rollouts.
            let u = &p.unknown_sweep;
            v_targets.push(u.creep_speed.min(v_hi));
            let w_creep = u.creep_angular_speed.min(w_hi);
            w_targets.extend([-w_creep, w_creep]);
        }
        let clearance = FootprintClearance::new(self.chair.half_extents(), geom.resolution);
        // The unknown cells the footprint overlaps where the chair stands: its body is there,
        // so a rollout is blind only where it overlaps others
        // ([`FootprintChecker::enters_unknown_beyond`]).
        let start_unknown = if p.unknown_sweep.enabled && p.unknown_sweep.exempt_standing_cells {
            cache
                .checker
                .unknown_cells_under(pose.position(), Vec2::from_angle(pose.theta))
        } else {
            Vec::new()
        };
        // The scan's points any rollout can reach (the footprint stays within its
        // circumradius of a centre that moves at most the top speed × the horizon).
        let reach = self.chair.half_extents().length()
            + v_hi.abs().max(v_lo.abs()).max(velocity.0.abs()) * p.sim_time;
        let scan: Vec<Vec2> = self
            .scan
            .iter()
            .copied()
            .filter(|q| q.distance(pose.position()) <= reach)
            .collect();
        // The score of a rollout's end: everything but the obstacle and unknown terms,
        // which depend on the way there. Both are never negative, so this is a lower bound
        // of the full score in floating point too (adding a non-negative number never
        // rounds below where it started).
        let end_score = |end: Pose2| -> Option<f32> {
            let progress = field.value_at(end.position());
            if !progress.is_finite() {
                return None;
            }
            let fwd_point = end.position() + end.forward() * p.forward_point_distance;
            Some(
                p.progress_weight * progress
                    + p.path_weight * near.distance(end.position())
                    + p.align_weight * near.distance(fwd_point),
            )
        };
        let heading_term = |end: Pose2| -> Option<f32> {
            (end.position().distance(goal_xy) < p.final_approach_distance)
                .then(|| p.heading_weight * wrap_angle(end.theta - goal.theta).abs())
        };
        // Every target (v, ω, turn time), in the order that breaks ties, with the bound of
        // its score from its end pose alone (the kinematics, without any check).
        let mut candidates: Vec<(f32, usize, (f32, f32), f32)> = Vec::new();
        for &vt in &v_targets {
            for &wt in &w_targets {
                // The plain arc, and for a turning target also "turn, then straight".
                for turn in [p.sim_time, p.turn_time] {
                    if turn < p.sim_time && wt == 0.0 {
                        continue;
                    }
                    let index = candidates.len();
                    let end = rollout_end(pose, velocity, (vt, wt), turn, &lim);
                    // A target whose end has no finite cost-to-go is never chosen.
                    let Some(mut bound) = end_score(end) else {
                        continue;
                    };
                    if let Some(h) = heading_term(end) {
                        bound += h;
                    }
                    candidates.push((bound, index, (vt, wt), turn));
                }
            }
        }
        // Best first, so that the rest are mostly bounded out before their rollouts run:
        // a target whose bound is above the best score found (or equal to it, with a later
        // index) cannot win. The choice is the same as checking every target in order and
        // keeping the first of the lowest score (a test holds them equal).
        let prune = !self.exhaustive && p.obstacle_weight >= 0.0 && p.unknown_weight >= 0.0;
        if prune {
            candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        }
        let mut best: Option<(f32, usize, (f32, f32))> = None;
        for (k, &(bound, index, (vt, wt), turn)) in candidates.iter().enumerate() {
            if prune && let Some((b, bi, _)) = best {
                if bound > b {
                    self.skipped += (candidates.len() - k) as u64;
                    break;
                }
                if bound == b && index > bi {
                    self.skipped += 1;
                    continue;
                }
            }
            let r = rollout_beyond(
                &cache.checker,
                &clearance,
                costmap,
                pose,
                velocity,
                (vt, wt),
                turn,
                &lim,
                &start_unknown,
            );
            if r.collided || (r.blind && !self.blind_admitted(vt, wt, r.ir_confirmed)) {
                continue;
            }
            if !scan.is_empty()
                && dwa::hits_points(
                    pose,
                    velocity,
                    (vt, wt),
                    turn,
                    &lim,
                    self.chair.half_extents(),
                    &scan,
                )
            {
                continue;
            }
            let allowed =
                p.max_speed - (p.max_speed - p.slow_speed) * (r.max_cost as f32 / 252.0).min(1.0);
            if vt.abs() > allowed + 1e-4 {
                continue;
            }
            let Some(end) = end_score(r.end) else {
                continue;
            };
            let mut score = end
                + p.obstacle_weight * (r.max_cost as f32 / 252.0)
                + p.unknown_weight * r.unknown_fraction;
            if let Some(h) = heading_term(r.end) {
                score += h;
            }
            if best.is_none_or(|(b, bi, _)| score < b || (score == b && index < bi)) {
                best = Some((score, index, (vt, wt)));
            }
        }
        self.path = path;
        let Some((_, _, (vt, wt))) = best else {
            return PlanOutput::stop(PlannerStatus::NoFeasibleTrajectory);
        };
        let dt = p.control_period();
        let v = approach(
            velocity.0,
            vt,
            self.chair.max_linear_accel,
            self.chair.max_linear_decel,
            dt,
        );
        let omega = approach(
            velocity.1,
            wt,
            self.chair.max_angular_accel,
            self.chair.max_angular_accel,
            dt,
        );
        PlanOutput {
            v,
            omega,
            status: PlannerStatus::Driving,
        }
    }

    /// Turns toward the goal heading in place, if the footprint can sweep there.
    fn turn_in_place(
        &self,
        checker: &FootprintChecker,
        pose: Pose2,
        velocity: (f32, f32),
        yaw_err: f32,
    ) -> PlanOutput {
        let p = &self.params;
        // Check the sweep to the goal heading in steps of at most 2°.
        let steps = ((yaw_err.abs() / 2f32.to_radians()).ceil() as usize).max(1);
        let at = |k: usize| {
            Pose2::new(
                pose.x,
                pose.y,
                pose.theta + yaw_err * k as f32 / steps as f32,
            )
        };
        if (1..=steps).any(|k| checker.collides(at(k))) {
            return PlanOutput::stop(PlannerStatus::NoFeasibleTrajectory);
        }
        let alpha = self.chair.max_angular_accel;
        let mut w_hi = p.max_angular_speed.min(self.chair.max_angular_speed);
        let u = &p.unknown_sweep;
        let start_unknown = if u.enabled && u.exempt_standing_cells {
            checker.unknown_cells_under(pose.position(), Vec2::from_angle(pose.theta))
        } else {
            Vec::new()
        };
        if u.enabled
            && (1..=steps).any(|k| {
                let q = at(k);
                checker.enters_unknown_beyond(
                    q.position(),
                    Vec2::from_angle(q.theta),
                    &start_unknown,
                )
            })
        {
            // A blind sweep: slowly, and only while the side IR confirm it.
            let half = self.padded_half_extents();
            let confirmed = (1..=steps).all(|k| {
                let (s, c) = (yaw_err * k as f32 / steps as f32).sin_cos();
                [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
                    .iter()
                    .all(|(sx, sy)| {
                        let (x0, y0) = (sx * half.x, sy * half.y);
                        self.side.admits(
                            x0 * c - y0 * s,
                            x0 * s + y0 * c,
                            self.chair.width * 0.5,
                            u.ir_margin_m,
                        )
                    })
            });
            if !confirmed {
                return PlanOutput::stop(PlannerStatus::NoFeasibleTrajectory);
            }
            w_hi = w_hi.min(u.creep_angular_speed);
        }
        // Fast enough to get there, slow enough to stop at the goal heading.
        let w_des = yaw_err.signum()
            * w_hi
                .min((alpha * yaw_err.abs()).sqrt())
                .min(2.0 * yaw_err.abs())
                .max(0.1);
        let dt = p.control_period();
        let v = approach(
            velocity.0,
            0.0,
            self.chair.max_linear_accel,
            self.chair.max_linear_decel,
            dt,
        );
        let omega = approach(velocity.1, w_des, alpha, alpha, dt);
        PlanOutput {
            v,
            omega,
            status: PlannerStatus::Driving,
        }
    }
}
