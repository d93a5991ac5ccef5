//! The bounded look-around (issue 13, not in the paper): when assistance is asked for and
//! no doorway is in view, the chair turns in place — first left up to
//! [`LookParams::max_angle_deg`] from its heading at the request, then right up to the same
//! angle on the other side, then back to that heading — while the detector keeps looking.
//! A chair still moving when the look is asked for is stopped first, and the look begins
//! where it comes to rest (`sim::assist::plan_to_goal`).
//! A doorway found ends it (the caller switches to the goal); the button released ends it;
//! when the sweep is over without a doorway the caller reports "no doorway", and with the
//! button still held the user drives alone — until the chair has been driven
//! [`LookParams::relook_after_m`] from there, when it looks again, up to
//! [`LookParams::max_looks`] looks (3) per request.
//!
//! A turn is made only where it is known to be safe: before each step the footprint swept
//! over the next [`LookParams::check_ahead_deg`] is sampled on the occupancy grid, and every
//! sample outside the footprint the chair stood on at the request must lie in a cell whose
//! costmap cell is not lethal and that was observed free (not occupied, and not unknown
//! unless it lies within [`LookParams::blind_margin_m`] of that footprint, where no sensor
//! on the chair can look), or — farther out — unknown but confirmed by the side IR beams,
//! as the planner admits a blind turn ([`Sweep::IrConfirmed`]; the turn is then made at the
//! planner's creep rate). Where it is not, that side's turn ends there (reported as
//! refused) and the sweep goes on to the other side. Where an IR reading that would
//! decide it was lost (a dropout), the chair holds still until the next reading instead
//! ([`Sweep::Unread`]).
//!
//! Without the IR rule the sweep ended about 20° either side at most requests: beside the
//! chair nothing is observed before it turns (the camera sees nothing nearer than 0.8 m or
//! outside its 57°), and the 0.15 m blind margin is used up by then. That left doors 25–45°
//! off the heading undetected (the detection survey's 85 %).
//!
//! Plain logic: [`LookAround::step`] takes the heading and a check saying whether a turn
//! between two headings may be made ([`sweep_check`] for the real check), and gives the
//! command.

use glam::Vec2;
use serde::{Deserialize, Serialize};

use crate::geom::{Pose2, wrap_angle};
use crate::perception::costmap::{Costmap, LETHAL};
use crate::perception::occupancy::{CellState, OccupancyGrid};
use crate::planner::params::SideClearance;

/// Parameters of the look-around. Each is a named, documented choice.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct LookParams {
    /// Whether to look around at all when no doorway is in view at the request.
    pub enabled: bool,
    /// Largest turn either side of the heading at the request, degrees (issue 13: ±60°,
    /// which with the camera's 57° field of view brings anything within ±88° into view).
    pub max_angle_deg: f32,
    /// Turn rate, rad/s (0.5 rad/s: the 2 Hz detector sees a frame every 14°, a quarter of
    /// the field of view, so each bearing is in about four frames).
    pub turn_rate_rad_s: f32,
    /// Within this of a sweep's end the turn slows linearly (rate · remaining / this), degrees.
    pub slow_down_deg: f32,
    /// A sweep's end is reached within this, degrees.
    pub arrive_tolerance_deg: f32,
    /// The swept footprint is checked this far ahead of the heading before each step,
    /// degrees (more than the turn of one control period, 1.4° at 0.5 rad/s and 20 Hz,
    /// plus what the chair turns while it stops).
    pub check_ahead_deg: f32,
    /// Angular spacing of the footprints sampled in a swept check, degrees.
    pub sweep_sample_deg: f32,
    /// Spacing of the samples inside one footprint, metres (half the grid's 5 cm cell).
    pub footprint_sample_m: f32,
    /// Unknown cells this close to the footprint the chair stood on at the request are
    /// accepted, metres: no sensor on the chair sees there before the turn (the camera sees
    /// nothing nearer than 0.8 m or outside its 57°, the IR only along six beams). A turn in
    /// place of the 1.05 × 0.65 m footprint moves its corners at most 0.09 m past its front
    /// and rear edges; past its sides, the IR beam at x = ±0.4 m sweeps a corner's path 18°
    /// before the corner gets there, in which the corner moves out 0.145 m. Farther out
    /// every swept cell must have been observed free.
    pub blind_margin_m: f32,
    /// A turn asked for that has not turned the chair by `stall_deg` in this long gives up
    /// its direction, s ([`LookAround::watch`]): something after the look-around (the
    /// collision monitor, predicting contact in a narrow corridor) stops the turn, and the
    /// sweep would otherwise wait for a heading that never comes.
    pub stall_s: f32,
    /// The least turn that counts as turning within `stall_s`, degrees.
    pub stall_deg: f32,
    /// Most look-arounds per request, the first included (3, the default; 1: never again).
    /// After one that found nothing the user drives alone, the button still held; once the
    /// chair has been driven [`Self::relook_after_m`] from where that look ended the next
    /// is made, so a door beside a corridor that the first look, close to the wall, could
    /// not turn far enough to see comes into a later one's view. Measured on issue 13's 300
    /// generated layouts (seed 13, planner only, monitor on), 1 against 3: 286 against 288
    /// successes (`clutter-13-0004` and `corridor-13-0073` gained, none lost), no colliding
    /// episode either way; variance blending with the exit stress users, guard and monitor
    /// on (600 episodes): 345 against 346 successes, the same one colliding episode
    /// (`hallway-13-0138`, which collides with one look too). Shipped off until both were
    /// measured: first measured, it collided twice, because a look began while the chair
    /// still rolled (now it begins at rest, `sim::assist::plan_to_goal`).
    pub max_looks: u32,
    /// How far the chair must have been driven from where the last look-around ended
    /// before the next, m (1.0 m: a door's width and a bit more, so the bearing of a door
    /// beside the chair has changed by tens of degrees).
    pub relook_after_m: f32,
    /// After a look-around that found no doorway in the camera's frames, the occupancy map
    /// is searched for one ([`crate::doorway::map`]) on every detector frame while the
    /// button stays held.
    pub map: crate::doorway::map::MapDoorwayParams,
}

impl Default for LookParams {
    fn default() -> Self {
        Self {
            enabled: true,
            max_angle_deg: 60.0,
            turn_rate_rad_s: 0.5,
            slow_down_deg: 10.0,
            arrive_tolerance_deg: 2.0,
            check_ahead_deg: 8.0,
            sweep_sample_deg: 2.0,
            footprint_sample_m: 0.025,
            blind_margin_m: 0.15,
            stall_s: 1.0,
            stall_deg: 1.0,
            max_looks: 3,
            relook_after_m: 1.0,
            map: crate::doorway::map::MapDoorwayParams::default(),
        }
    }
}

/// Which part of the sweep the chair is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LookPhase {
    /// Turning left toward +max.
    Left,
    /// Turning right toward −max.
    Right,
    /// Turning back to the heading at the request.
    Return,
    /// Over.
    Done,
}

/// What the look-around asks for on one control tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LookStep {
    /// Turn in place at this angular speed, rad/s (positive left).
    Turn(f32),
    /// The sweep is over: stop.
    Finished(LookOutcome),
}

/// How a finished look-around went.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LookOutcome {
    /// Farthest turn to the left of the heading at the request, degrees.
    pub left_deg: f32,
    /// Farthest turn to the right, degrees (positive).
    pub right_deg: f32,
    /// Whether a side stopped short of the maximum because its swept cells were not known free.
    pub refused: bool,
}

/// One look-around. See the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct LookAround {
    /// The chair's pose at the request (its footprint there counts as free).
    start: Pose2,
    phase: LookPhase,
    left: f32,
    right: f32,
    refused: bool,
    /// (time, heading) of the last turn of at least `stall_deg` ([`Self::watch`]).
    turned: Option<(f32, f32)>,
}

impl LookAround {
    /// A look-around from the chair's pose at the request.
    pub fn new(start: Pose2) -> Self {
        Self {
            start,
            phase: LookPhase::Left,
            left: 0.0,
            right: 0.0,
            refused: false,
            turned: None,
        }
    }

    /// Called each control cycle before [`Self::step`] with the time, s, and the chair's
    /// heading: a chair that has not turned by `stall_deg` for `stall_s` gives up the
    /// current direction — as a refused sweep does (the next phase; a side so given up
    /// counts as refused).
    pub fn watch(&mut self, t: f32, heading: f32, params: &LookParams) {
        match self.turned {
            Some((_, h)) if wrap_angle(heading - h).abs() >= params.stall_deg.to_radians() => {
                self.turned = Some((t, heading));
            }
            Some((since, _)) if t - since >= params.stall_s => {
                self.refused |= self.phase != LookPhase::Return;
                self.phase = match self.phase {
                    LookPhase::Left => LookPhase::Right,
                    LookPhase::Right => LookPhase::Return,
                    LookPhase::Return | LookPhase::Done => LookPhase::Done,
                };
                self.turned = Some((t, heading));
            }
            Some(_) => {}
            None => self.turned = Some((t, heading)),
        }
    }

    /// The pose at the request.
    pub fn start(&self) -> Pose2 {
        self.start
    }

    /// The current phase.
    pub fn phase(&self) -> LookPhase {
        self.phase
    }

    /// The outcome so far.
    pub fn outcome(&self) -> LookOutcome {
        LookOutcome {
            left_deg: self.left.to_degrees(),
            right_deg: self.right.to_degrees(),
            refused: self.refused,
        }
    }

    /// The command for a chair at `heading` (world, radians); `free(from, to)` says whether
    /// turning in place from heading `from` to `to` sweeps only known-free cells
    /// ([`sweep_check`] for the real check): [`Sweep::Refused`] ends that direction,
    /// [`Sweep::Unread`] holds the chair still (a zero turn) for this cycle, any other
    /// turns.
    pub fn step(
        &mut self,
        heading: f32,
        free: impl Fn(f32, f32) -> Sweep,
        params: &LookParams,
    ) -> LookStep {
        let max = params.max_angle_deg.max(0.0).to_radians();
        let tol = params.arrive_tolerance_deg.max(0.0).to_radians();
        let ahead = params.check_ahead_deg.max(0.0).to_radians();
        for _ in 0..5 {
            let offset = wrap_angle(heading - self.start.theta);
            self.left = self.left.max(offset);
            self.right = self.right.max(-offset);
            let (target, next) = match self.phase {
                LookPhase::Left => (max, LookPhase::Right),
                LookPhase::Right => (-max, LookPhase::Return),
                LookPhase::Return => (0.0, LookPhase::Done),
                LookPhase::Done => return LookStep::Finished(self.outcome()),
            };
            let remaining = target - offset;
            if remaining.abs() <= tol {
                self.phase = next;
                continue;
            }
            let dir = remaining.signum();
            let check_to = offset + dir * ahead.min(remaining.abs());
            match free(heading, self.start.theta + check_to) {
                Sweep::Refused => {
                    if self.phase != LookPhase::Return {
                        self.refused = true;
                    }
                    self.phase = next;
                    continue;
                }
                Sweep::Unread => return LookStep::Turn(0.0),
                Sweep::KnownFree | Sweep::IrConfirmed => {}
            }
            let slow = params.slow_down_deg.max(1e-3).to_radians();
            let rate = params.turn_rate_rad_s.max(0.0) * (remaining.abs() / slow).min(1.0);
            return LookStep::Turn(dir * rate);
        }
        LookStep::Finished(self.outcome())
    }
}

/// How a swept check came out ([`sweep_check`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sweep {
    /// Every sample lies in the footprint at the request, in a cell observed free, or in an
    /// unknown cell within [`LookParams::blind_margin_m`] of that footprint.
    KnownFree,
    /// Some samples lie in unknown cells farther out, and the side IR beams confirm each of
    /// them (the planner's rule for a blind turn, [`SideClearance::admits`]): the turn may
    /// be made, slowly ([`UnknownSweepParams::creep_angular_speed`]).
    ///
    /// [`UnknownSweepParams::creep_angular_speed`]: crate::planner::params::UnknownSweepParams
    IrConfirmed,
    /// No sample is refused, but some lie in unknown cells farther out on a side whose IR
    /// reading was lost on this reading (a dropout, [`crate::sensors::ir::IrReading::Invalid`]):
    /// neither admitted nor refused. The look-around holds still until the beams are read
    /// again ([`LookAround::step`]); one that stays unread is given up by the stall watch
    /// ([`LookAround::watch`]). Refused at once, one lost sample ended the look: in
    /// `clutter-13-0204` the rear-right beam's dropout (0.2 % of samples) ended it at 40°
    /// left, the right side never turned to, and the door 2° off the heading at 1.7 m was
    /// not found.
    Unread,
    /// A sample lies in a lethal or occupied cell, off the window, or in an unknown cell the
    /// IR do not confirm.
    Refused,
}

/// What the side IR beams say about unknown cells during a swept check: the beams' view
/// ([`SideClearance`], in the frame of the chair's current pose `pose`), the chair's half
/// width and the margin every confirmed point keeps inside the walls the beams see.
#[derive(Debug, Clone, Copy)]
pub struct IrView<'a> {
    /// The side beams' readings.
    pub side: &'a SideClearance,
    /// The chair's pose the readings were taken at.
    pub pose: Pose2,
    /// Half the chair's width, m.
    pub half_width: f32,
    /// [`crate::planner::params::UnknownSweepParams::ir_margin_m`], m.
    pub margin: f32,
}

/// Whether turning in place at `position` from heading `from` to `to` (radians) sweeps only
/// known-free cells: every sample of the footprint (half extents `half`) at headings
/// `sweep_sample_deg` apart lies inside the footprint at `stood` (where the chair stood at
/// the request), or in a cell that is not lethal on the costmap and was observed free on
/// the grid (or is unknown within [`LookParams::blind_margin_m`] of that footprint); with
/// `ir`, an unknown sample farther out is admitted where the side beams confirm it
/// ([`Sweep::IrConfirmed`]).
#[allow(clippy::too_many_arguments)]
pub fn sweep_check(
    grid: &OccupancyGrid,
    costmap: &Costmap,
    half: Vec2,
    position: Vec2,
    from: f32,
    to: f32,
    stood: Pose2,
    params: &LookParams,
    ir: Option<IrView<'_>>,
) -> Sweep {
    let span = wrap_angle(to - from);
    let steps = (span.abs() / params.sweep_sample_deg.max(0.1).to_radians()).ceil() as usize;
    let ds = params.footprint_sample_m.max(1e-3);
    let (nx, ny) = (
        (2.0 * half.x / ds).ceil() as usize,
        (2.0 * half.y / ds).ceil() as usize,
    );
    let mut confirmed = false;
    let mut unread = false;
    for k in 0..=steps.max(1) {
        let theta = from + span * (k as f32 / steps.max(1) as f32);
        let pose = Pose2::new(position.x, position.y, theta);
        for i in 0..=nx {
            for j in 0..=ny {
                let local = Vec2::new(
                    -half.x + 2.0 * half.x * i as f32 / nx as f32,
                    -half.y + 2.0 * half.y * j as f32 / ny as f32,
                );
                let p = pose.transform_point(local);
                let on_stood = stood.inverse_transform_point(p);
                let outside = (on_stood.abs() - half).max(Vec2::ZERO).length();
                if outside == 0.0 {
                    continue;
                }
                if costmap.cost_at(p).is_none_or(|c| c == LETHAL) {
                    return Sweep::Refused;
                }
                match grid.state_at(p) {
                    Some(CellState::Free) => {}
                    Some(CellState::Unknown) if outside <= params.blind_margin_m => {}
                    // No sensor confirms a suspect cell ([`OccupancyGrid::is_suspect`]).
                    Some(CellState::Unknown) if grid.is_suspect_at(p) == Some(true) => {
                        return Sweep::Refused;
                    }
                    Some(CellState::Unknown) => match ir {
                        Some(v) => {
                            let q = v.pose.inverse_transform_point(p);
                            if v.side.admits(q.x, q.y, v.half_width, v.margin) {
                                confirmed = true;
                            } else if v.side.is_lost_at(q.y) {
                                // The beams that would say were lost this reading: not
                                // refused on a dropout, not admitted either.
                                unread = true;
                            } else {
                                return Sweep::Refused;
                            }
                        }
                        None => return Sweep::Refused,
                    },
                    _ => return Sweep::Refused,
                }
            }
        }
    }
    if unread {
        Sweep::Unread
    } else if confirmed {
        Sweep::IrConfirmed
    } else {
        Sweep::KnownFree
    }
}

/// [`sweep_check`] without the IR: whether the sweep is [`Sweep::KnownFree`].
#[allow(clippy::too_many_arguments)]
pub fn sweep_is_known_free(
    grid: &OccupancyGrid,
    costmap: &Costmap,
    half: Vec2,
    position: Vec2,
    from: f32,
    to: f32,
    stood: Pose2,
    params: &LookParams,
) -> bool {
    sweep_check(grid, costmap, half, position, from, to, stood, params, None) == Sweep::KnownFree
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(
        look: &mut LookAround,
        free: impl Fn(f32, f32) -> bool,
        params: &LookParams,
    ) -> (Vec<f32>, LookOutcome) {
        // Integrate the commands at 20 Hz.
        let mut heading = look.start().theta;
        let mut trace = Vec::new();
        for _ in 0..2000 {
            let check = |a, b| {
                if free(a, b) {
                    Sweep::KnownFree
                } else {
                    Sweep::Refused
                }
            };
            match look.step(heading, check, params) {
                LookStep::Turn(w) => {
                    heading += w * 0.05;
                    trace.push(wrap_angle(heading - look.start().theta));
                }
                LookStep::Finished(o) => return (trace, o),
            }
        }
        panic!("the look-around never ended");
    }

    #[test]
    fn the_swept_check_needs_known_free_cells_beyond_the_blind_margin() {
        use crate::chair::ChairParams;
        use crate::perception::costmap::CostmapParams;
        use crate::perception::occupancy::OccupancyParams;
        use crate::scene::Scene;
        let chair = ChairParams::default();
        let half = chair.half_extents();
        let p = LookParams::default();
        let scene = Scene::load("scenes/open_doorway.ron").unwrap();
        let at = scene.start;
        let known =
            OccupancyGrid::from_scene(&scene, at.position(), OccupancyParams::default()).unwrap();
        let costmap = Costmap::from_grid(&known, CostmapParams::default(), &chair).unwrap();
        let check = |grid: &OccupancyGrid, to: f32| {
            sweep_is_known_free(grid, &costmap, half, at.position(), at.theta, to, at, &p)
        };
        // The whole room known: a 60° turn is free.
        assert!(check(&known, at.theta + 1.0));
        // Nothing known: only the turn whose swept cells stay within the blind margin.
        let unknown = OccupancyGrid::new(OccupancyParams::default(), at.position()).unwrap();
        assert!(check(&unknown, at.theta + 5f32.to_radians()));
        assert!(!check(&unknown, at.theta + 1.0));
        // 0.10 m from the right wall's face (x = 2.44), facing north: a small turn is free,
        // a large one either way swings a corner into the wall and is refused.
        let mut near = scene.clone();
        near.start = Pose2::new(2.44 - half.y - 0.10, 0.0, at.theta);
        let s = near.start;
        let known =
            OccupancyGrid::from_scene(&near, s.position(), OccupancyParams::default()).unwrap();
        let costmap = Costmap::from_grid(&known, CostmapParams::default(), &chair).unwrap();
        let turn =
            |to: f32| sweep_is_known_free(&known, &costmap, half, s.position(), s.theta, to, s, &p);
        assert!(turn(s.theta - 3f32.to_radians()));
        assert!(!turn(s.theta - 1.0) && !turn(s.theta + 1.0));
    }

    #[test]
    fn sweeps_left_then_right_then_back_within_the_bound() {
        let p = LookParams::default();
        let mut look = LookAround::new(Pose2::new(1.0, 2.0, 3.0));
        let (trace, out) = run(&mut look, |_, _| true, &p);
        let max = p.max_angle_deg.to_radians();
        let hi = trace.iter().cloned().fold(f32::MIN, f32::max);
        let lo = trace.iter().cloned().fold(f32::MAX, f32::min);
        assert!(hi <= max + 1e-3 && hi > max - 0.05, "left {hi}");
        assert!(lo >= -max - 1e-3 && lo < -max + 0.05, "right {lo}");
        assert!(trace.last().unwrap().abs() < p.arrive_tolerance_deg.to_radians() + 1e-3);
        assert!(!out.refused && out.left_deg > 57.0 && out.right_deg > 57.0);
        // Never faster than the turn rate.
        for w in trace.windows(2) {
            assert!((w[1] - w[0]).abs() <= p.turn_rate_rad_s * 0.05 + 1e-5);
        }
        assert_eq!(look.phase(), LookPhase::Done);
    }

    #[test]
    fn a_side_not_known_free_is_refused_and_the_other_side_still_swept() {
        let p = LookParams::default();
        let start = Pose2::new(0.0, 0.0, 0.5);
        let mut look = LookAround::new(start);
        // Known free only up to 20° left; the right is free.
        let limit = 0.5 + 20f32.to_radians();
        let (trace, out) = run(&mut look, |_, to| to <= limit, &p);
        assert!(out.refused);
        assert!(out.left_deg <= 20.0 + 1e-3, "{}", out.left_deg);
        assert!(out.right_deg > 57.0);
        assert!(trace.iter().all(|o| *o <= 20f32.to_radians() + 1e-3));
        // Nothing known free: it ends at once, without turning.
        let mut look = LookAround::new(start);
        let (trace, out) = run(&mut look, |_, _| false, &p);
        assert!(trace.is_empty() && out.refused);
        assert_eq!((out.left_deg, out.right_deg), (0.0, 0.0));
    }

    #[test]
    fn a_turn_that_something_else_stops_gives_up_its_direction_and_the_sweep_ends() {
        // The look-around asks for a turn, but the chair does not turn (the collision
        // monitor stops it): each direction is given up after `stall_s`; the chair is still at
        // its heading at the request, so there is nothing to return and the sweep ends, the
        // sides refused, instead of waiting for ever.
        let p = LookParams::default();
        let start = Pose2::new(0.0, 0.0, 0.5);
        let mut look = LookAround::new(start);
        let mut ended = None;
        for k in 0..200 {
            let t = k as f32 * 0.05;
            look.watch(t, start.theta, &p);
            match look.step(start.theta, |_, _| Sweep::KnownFree, &p) {
                LookStep::Turn(w) => assert!(w != 0.0),
                LookStep::Finished(o) => {
                    ended = Some((t, o));
                    break;
                }
            }
        }
        let (t, out) = ended.expect("a blocked look-around must end");
        assert!((t - 2.0 * p.stall_s).abs() < 0.11, "ended at {t}");
        assert!(out.refused && out.left_deg == 0.0 && out.right_deg == 0.0);
        // A chair that turns is never given up on.
        let mut look = LookAround::new(start);
        let mut heading = start.theta;
        for k in 0..2000 {
            look.watch(k as f32 * 0.05, heading, &p);
            match look.step(heading, |_, _| Sweep::KnownFree, &p) {
                LookStep::Turn(w) => heading += w * 0.05,
                LookStep::Finished(o) => {
                    assert!(!o.refused && o.left_deg > 57.0 && o.right_deg > 57.0);
                    return;
                }
            }
        }
        panic!("the turning look-around never ended");
    }

    #[test]
    fn a_lost_ir_reading_holds_the_turn_instead_of_ending_its_side() {
        // The IR reading that would confirm the left sweep is lost for 5 cycles at 20° left:
        // the chair holds still, then goes on to the full 60° — and one that stays lost is
        // given up by the stall watch, the right side still swept.
        let p = LookParams::default();
        let start = Pose2::new(0.0, 0.0, 0.5);
        for lost_cycles in [5, usize::MAX] {
            let mut look = LookAround::new(start);
            let mut heading = start.theta;
            let mut held = 0;
            let mut out = None;
            for k in 0..4000 {
                look.watch(k as f32 * 0.05, heading, &p);
                let left = wrap_angle(heading - start.theta);
                let unread = left >= 20f32.to_radians() && held < lost_cycles;
                let check = |_: f32, to: f32| {
                    if unread && to > heading {
                        Sweep::Unread
                    } else {
                        Sweep::KnownFree
                    }
                };
                match look.step(heading, check, &p) {
                    LookStep::Turn(w) => {
                        if w == 0.0 {
                            held += 1;
                        }
                        heading += w * 0.05;
                    }
                    LookStep::Finished(o) => {
                        out = Some(o);
                        break;
                    }
                }
            }
            let out = out.expect("the look-around must end");
            if lost_cycles == 5 {
                assert_eq!(held, 5);
                assert!(
                    !out.refused && out.left_deg > 57.0 && out.right_deg > 57.0,
                    "{out:?}"
                );
            } else {
                // Held for the stall time (1 s at 20 Hz), then the left side given up.
                assert!((20..=22).contains(&held), "held {held}");
                assert!(
                    out.refused && out.left_deg < 21.0 && out.right_deg > 57.0,
                    "{out:?}"
                );
            }
        }
    }

    #[test]
    fn unknown_cells_the_side_beams_confirm_are_admitted_and_a_lost_reading_is_unread() {
        use crate::chair::ChairParams;
        use crate::perception::costmap::CostmapParams;
        use crate::perception::occupancy::OccupancyParams;
        let chair = ChairParams::default();
        let half = chair.half_extents();
        let p = LookParams::default();
        let at = Pose2::new(0.0, 0.0, 0.0);
        // Nothing observed: a 30° turn swings the front-left corner out on the left and the
        // rear-right one on the right, beyond the blind margin.
        let grid = OccupancyGrid::new(OccupancyParams::default(), at.position()).unwrap();
        let costmap = Costmap::from_grid(&grid, CostmapParams::default(), &chair).unwrap();
        let beams = |left: Option<f32>, right: Option<f32>| {
            let mut side = SideClearance::default();
            for x in [0.4, 0.0, -0.4] {
                side.left.add(x, left);
                side.right.add(x, right);
            }
            side
        };
        let check = |side: &SideClearance| {
            let view = IrView {
                side,
                pose: at,
                half_width: chair.width * 0.5,
                margin: 0.05,
            };
            sweep_check(
                &grid,
                &costmap,
                half,
                at.position(),
                0.0,
                0.5,
                at,
                &p,
                Some(view),
            )
        };
        let open = beams(None, None);
        assert_eq!(check(&open), Sweep::IrConfirmed);
        // A wall 5 cm beyond the right side: refused.
        assert_eq!(check(&beams(None, Some(0.05))), Sweep::Refused);
        // The right side's reading lost: neither admitted nor refused.
        let mut lost = open;
        lost.right.lose();
        assert_eq!(check(&lost), Sweep::Unread);
        // …but a hard refusal on the other side still refuses.
        let mut lost_and_wall = beams(Some(0.05), None);
        lost_and_wall.right.lose();
        assert_eq!(check(&lost_and_wall), Sweep::Refused);
        // Without the IR, unknown cells out there are refused.
        let none = sweep_check(&grid, &costmap, half, at.position(), 0.0, 0.5, at, &p, None);
        assert_eq!(none, Sweep::Refused);
    }
}
