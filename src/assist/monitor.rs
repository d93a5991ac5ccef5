//! The collision monitor (not in the paper; Nav2's `collision_monitor` idea, in its
//! "approach" mode): the last check every executed drive command passes while it is on —
//! the user's alone (assistance asked for but no doorway, or the doorway lost), the
//! planner's, or the blend. The command is projected ahead for
//! [`MonitorParams::horizon_s`] at constant (v, ω) with the chair's footprint, against the
//! costmap's lethal cells and the latest IR hit points:
//! - the physics reports contact now → [`MonitorAction::Stop`] (`Contact`): never push on;
//! - a predicted contact within [`MonitorParams::stop_within_s`] → `Stop` (`Predicted`);
//!   once stopped (for any cause), the chair stays stopped until the predicted contact is more than
//!   [`MonitorParams::release_within_s`] away (hysteresis: no stop/slow flicker);
//! - a predicted contact at `t` within the horizon → [`MonitorAction::Slow`]: (v, ω) scaled
//!   by `t / horizon_s`, so that at the slower command the contact is a whole horizon away
//!   (the speed falls in proportion to the distance left);
//! - otherwise [`MonitorAction::Pass`].
//!
//! Each IR hit stands for a short stretch of wall along the chair's axis
//! ([`MonitorParams::ir_wall_half_m`]); three neighbouring beams on one side whose hits lie
//! on one line along that side ([`MonitorParams::ir_join_max_angle_deg`],
//! [`MonitorParams::ir_join_tolerance_m`]) are one wall, the segment through the hits
//! continued past the end ones ([`ir_wall_points`]), so a wall met at an angle is held where
//! it really runs — toward the corner that closes on it.
//!
//! With a laser scanner fitted for it (`perception.lidar.points`), the latest scan's hit
//! points count as obstacles too, each a point with [`MonitorParams::scan_padding_m`] of
//! margin (a point already inside that margin at the current pose counts only against the
//! bare footprint, so a robot stopped close beside a post can still move away from it).
//!
//! Optionally (off by default, [`MonitorParams::jamb_depth_m`]), while a doorway is
//! tracked its jambs count too ([`jamb_points`]): a row of points along each edge of the measured
//! opening, through the wall, against the bare footprint (those it already covers are
//! ignored) — the costmap can erase a jamb's corner, the detector's measurement holds it.
//! The planner is given the same points (`sim::assist::plan_to_goal`), so it plans around
//! them instead of being stopped at them.
//!
//! Where the footprint already overlaps a lethal cell at the current pose (the 5 cm grid
//! is coarser than the chair's clearance in a tight doorway), the costmap cannot tell a
//! closing command from an opening one, so lethal cells count only from the first pose
//! that is clear of them; IR points and actual contact still count.
//!
//! When it is on is the caller's rule (`AssistConfig::monitor` in the simulation: while
//! assistance is requested).

use glam::Vec2;
use serde::Serialize;

use crate::chair::Twist;
use crate::geom::Pose2;
use crate::perception::costmap::Costmap;
use crate::planner::dwa::{FootprintChecker, integrate};

/// The monitor's projection. Each is a named parameter.
#[derive(
    Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(default, deny_unknown_fields)]
pub struct MonitorParams {
    /// How far ahead a command is projected, s (Nav2's `time_before_collision`, 1.2 s: at
    /// the chair's 1.0 m/s top speed, 1.2 m — past the 0.8 m the camera cannot see).
    pub horizon_s: f32,
    /// The projection's step, s (at 1 m/s, 5 cm: one costmap cell).
    pub step_s: f32,
    /// A predicted contact sooner than this stops the chair, s (0.3 s: braking from
    /// 0.6 m/s at the chair's 2 m/s² takes 0.3 s).
    pub stop_within_s: f32,
    /// After a stop, the chair stays stopped until the predicted contact for the
    /// command is more than this far away, s (0.6 s, twice [`Self::stop_within_s`]; at
    /// most `stop_within_s` turns the hysteresis off). Without it the monitor
    /// alternated stop and slow from tick to tick as the contact crossed 0.3 s, and each
    /// "slow" tick crept 1–3 cm/s toward the wall: in `corridor-19-0153` (issue 13, planner
    /// only, the user alone after "no doorway") the clearance fell from 3 cm at 8.7 s to a
    /// collision at 18.66 s.
    pub release_within_s: f32,
    /// Margin around the footprint for the IR hit points, m (the IR noise at 0.5 m,
    /// 1.25 cm, twice).
    pub ir_padding_m: f32,
    /// Each IR hit is taken as a wall stretch this far either way along the chair's axis,
    /// m (0.2 m: half the 0.4 m spacing of the side beams, so a wall beside the chair is
    /// covered end to end).
    pub ir_wall_half_m: f32,
    /// Three neighbouring beams on one side whose hits lie on one line
    /// ([`Self::ir_join_tolerance_m`]) at most this far from the line of their mounts,
    /// degrees, are taken as one wall: the segment through the hits, continued
    /// [`Self::ir_wall_half_m`] past the end ones ([`ir_wall_points`]). The
    /// stretch along the chair's own axis misses a wall met at an angle: in
    /// `corridor-17-0465` (issue 13) the chair stood at 42° to the corridor wall, its
    /// rear corner 2 cm from it, the three right beams reading 0.12, 0.40 and 0.70 m; the
    /// stretch lay up to 0.13 m inside the wall, so a slow turn in place was only slowed
    /// until the corner touched. 60°: a far return past a jamb (the other beam reading a
    /// jamb 0.1 m away) differs by over 1 m at the 0.4 m mount spacing, 70° and more, and is
    /// not joined; 0 joins nothing.
    pub ir_join_max_angle_deg: f32,
    /// How far the middle hit of three may lie from the line through the outer two for
    /// them to be one wall, m (3 cm: the IR noise at 1 m, 2 cm, and half again). Joining
    /// any two neighbouring hits instead made phantom walls between a jamb and what lies
    /// beyond it: on issue 13's seed-13 layouts, planner only, 286 successes against 293,
    /// six more "stuck" (corridor side doors and a clutter room).
    pub ir_join_tolerance_m: f32,
    /// Margin around the footprint for the laser scan's hit points, m (0: the planner
    /// checks them against the bare footprint too, and [`Self::stop_within_s`] is the
    /// margin — at the 0.15 m/s creep, 4.5 cm, over the scanner's 1 cm noise). With 2 cm
    /// (its noise, twice) the monitor stopped the Jackal, planning on the bare footprint,
    /// in 22 of BARN's 100 worlds it passes (success 0.69, measured with the monitor alone
    /// reading the scan).
    pub scan_padding_m: f32,
    /// The tracked doorway's jambs are held as obstacles ([`jamb_points`], issue 13), by
    /// the monitor and the planner: a row of points along each jamb's edge line, through
    /// the wall from its near face to this depth behind it, m (0, the default: off; 0.35
    /// when on, the thickest wall of the generated layouts, 0.10–0.35 m). Built because
    /// the costmap can lose a jamb's corner — a camera ray through the free part of the
    /// corner's cell erases the cell (`hallway-13-0138`: the hallway-side corner, marked by
    /// the side IR at 11.3 s, erased at 18.2 s, hit 3.5 s later by a stress user's exit
    /// turn) — while the detector measured the opening. In a thinner wall the row stands up
    /// to 0.25 m past the far face, on the opening's edge line. Measured at 0.35 on issue
    /// 13's seed-13 layouts (release, the survey flags): planner only, monitor on, 288
    /// successes as without it (`corridor-13-0265` gained, `corridor-13-0249` lost; the
    /// monitor alone, the planner not told, lost 6 corridor side doors to "stuck"), no
    /// collision; but under variance blending with the exit stress users (guard and
    /// monitor on, 600 episodes) 61 successes against 346 (409 time out: the monitor stops
    /// every blended turn the hard-over user puts into a row beside the chair), and one
    /// colliding episode still (`multi-door-13-0355` in place of `hallway-13-0138`). So it
    /// is off.
    pub jamb_depth_m: f32,
    /// Spacing of the jamb points, m (2 cm: less than the 5 cm a projection step moves
    /// the footprint at 1 m/s, so a corner cannot step across the row).
    pub jamb_spacing_m: f32,
}

impl Default for MonitorParams {
    fn default() -> Self {
        Self {
            horizon_s: 1.2,
            step_s: 0.05,
            stop_within_s: 0.3,
            release_within_s: 0.6,
            ir_padding_m: 0.025,
            ir_wall_half_m: 0.2,
            ir_join_max_angle_deg: 60.0,
            ir_join_tolerance_m: 0.03,
            scan_padding_m: 0.0,
            jamb_depth_m: 0.0,
            jamb_spacing_m: 0.02,
        }
    }
}

/// The points [`MonitorParams::jamb_depth_m`] holds for a tracked doorway (world frame):
/// along each jamb's edge line (the clear opening's side, `width / 2` from the centre along
/// the wall), from the wall's near face — the detector places the centre
/// `assumed_thickness / 2` behind it — to `depth` behind that face, `spacing` apart.
pub fn jamb_points(
    doorway: &crate::doorway::Doorway,
    assumed_thickness: f32,
    depth: f32,
    spacing: f32,
) -> Vec<Vec2> {
    let n = doorway.normal.normalize_or_zero();
    if depth <= 0.0 || spacing <= 0.0 || n == Vec2::ZERO || !doorway.width.is_finite() {
        return Vec::new();
    }
    let along = n.perp();
    let near = doorway.center - n * (0.5 * assumed_thickness.max(0.0));
    let count = (depth / spacing).ceil() as usize;
    let mut points = Vec::with_capacity(2 * (count + 1));
    for side in [-1.0f32, 1.0] {
        let edge = near + along * (side * 0.5 * doorway.width);
        for k in 0..=count {
            points.push(edge + n * (depth * k as f32 / count as f32));
        }
    }
    points
}

/// Spacing of the points along a joined IR wall, m (2 cm: less than the 5 cm a projection
/// step moves the footprint at 1 m/s, so a corner cannot step across the line).
pub const IR_WALL_SPACING_M: f32 = 0.02;

/// The walls the side IR beams show together ([`MonitorParams::ir_join_max_angle_deg`]):
/// for each three neighbouring beams facing the same way (mounts in order along the side)
/// that all return, with the middle hit within `tolerance` of the line through the outer
/// two and that line within `max_angle_deg` of the line of their mounts, the segment from
/// the first hit to the last continued `extend` past each end, as points
/// [`IR_WALL_SPACING_M`] apart, world frame. Three returns on one line are one wall; two
/// may be two things (a jamb and the room beyond it). `hits[i]` is beam `i`'s origin and
/// hit point, `None` without a return.
pub fn ir_wall_points(
    mounts: &[crate::sensors::ir::IrMount],
    hits: &[Option<(Vec2, Vec2)>],
    max_angle_deg: f32,
    tolerance: f32,
    extend: f32,
) -> Vec<Vec2> {
    let mut points = Vec::new();
    if max_angle_deg.is_nan() || max_angle_deg <= 0.0 {
        return points;
    }
    let cos_max = max_angle_deg.min(89.9).to_radians().cos();
    // Beams facing the same way, in order along the side they face from.
    let mut order: Vec<usize> = (0..mounts.len().min(hits.len())).collect();
    let side = |i: usize| Vec2::from_angle(mounts[i].yaw).perp();
    order.sort_by(|&a, &b| {
        let (ya, yb) = (mounts[a].yaw, mounts[b].yaw);
        ya.total_cmp(&yb).then_with(|| {
            let s = side(a);
            s.dot(Vec2::new(mounts[a].x, mounts[a].y))
                .total_cmp(&s.dot(Vec2::new(mounts[b].x, mounts[b].y)))
        })
    });
    for triple in order.windows(3) {
        let (a, m, b) = (triple[0], triple[1], triple[2]);
        if (mounts[a].yaw - mounts[m].yaw).abs() > 1e-3
            || (mounts[a].yaw - mounts[b].yaw).abs() > 1e-3
        {
            continue;
        }
        let (Some((oa, ha)), Some((_, hm)), Some((ob, hb))) = (hits[a], hits[m], hits[b]) else {
            continue;
        };
        let (wall, base) = (hb - ha, ob - oa);
        let (len, base_len) = (wall.length(), base.length());
        if !(len > 1e-4 && base_len > 1e-4) || wall.dot(base) / (len * base_len) < cos_max {
            continue;
        }
        let dir = wall / len;
        if dir.perp_dot(hm - ha).abs() > tolerance {
            continue;
        }
        let start = ha - dir * extend;
        let total = len + 2.0 * extend.max(0.0);
        let n = (total / IR_WALL_SPACING_M).ceil().max(1.0) as usize;
        points.extend((0..=n).map(|k| start + dir * (total * k as f32 / n as f32)));
    }
    points
}

/// Whether the footprint of half-extents `half` at `pose` holds the point `pt`.
pub(super) fn footprint_holds(pose: Pose2, pt: Vec2, half: Vec2) -> bool {
    let l = pose.inverse_transform_point(pt);
    l.x.abs() <= half.x && l.y.abs() <= half.y
}

/// The obstacle points within `reach` of `pose`, each with the half-extents a projected
/// footprint is checked against: `padded`, or `bare` for a point the padding already covers
/// at `pose` (a point a centimetre inside the margin must not stop every command, turning
/// away included). With `skip_covered`, points the bare footprint covers at `pose` are
/// dropped (a measurement, not an obstacle the chair stands in).
pub(super) fn margined_points(
    points: &[Vec2],
    pose: Pose2,
    bare: Vec2,
    padded: Vec2,
    reach: f32,
    skip_covered: bool,
) -> Vec<(Vec2, Vec2)> {
    points
        .iter()
        .filter(|&&pt| {
            pt.distance(pose.position()) <= reach
                && !(skip_covered && footprint_holds(pose, pt, bare))
        })
        .map(|&pt| {
            let half = if footprint_holds(pose, pt, padded) {
                bare
            } else {
                padded
            };
            (pt, half)
        })
        .collect()
}

/// Why the monitor stopped the chair.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum StopCause {
    /// The chair touches a solid (reported by the physics).
    Contact,
    /// A contact was predicted this soon, s.
    Predicted { after_s: f32 },
    /// There is no costmap to project on (perception off).
    NoCostmap,
}

/// What the monitor does to a command.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[serde(tag = "action", rename_all = "kebab-case")]
pub enum MonitorAction {
    /// The command is executed as it is.
    #[default]
    Pass,
    /// The command is scaled by `scale` (in (0, 1)); the contact was predicted after
    /// `after_s` seconds.
    Slow { scale: f32, after_s: f32 },
    /// The chair stops.
    Stop { cause: StopCause },
}

impl MonitorAction {
    /// The command after the action.
    pub fn apply(self, command: Twist) -> Twist {
        match self {
            MonitorAction::Pass => command,
            MonitorAction::Slow { scale, .. } => {
                Twist::new(command.v * scale, command.omega * scale)
            }
            MonitorAction::Stop { .. } => Twist::ZERO,
        }
    }

    /// The action's name in logs (`pass`, `slow`, `stop`).
    pub fn name(self) -> &'static str {
        match self {
            MonitorAction::Pass => "pass",
            MonitorAction::Slow { .. } => "slow",
            MonitorAction::Stop { .. } => "stop",
        }
    }
}

/// What the monitor checks a command against.
#[derive(Debug, Clone, Copy)]
pub struct MonitorInputs<'a> {
    /// The costmap (`None`: perception off, and the chair is stopped).
    pub costmap: Option<&'a Costmap>,
    /// The latest IR hit points, world frame.
    pub ir_points: &'a [Vec2],
    /// The walls joined from neighbouring IR hits ([`ir_wall_points`]), world frame, each
    /// point with [`MonitorParams::ir_padding_m`] of margin (against the bare footprint where
    /// the margin covers it now; ignored where the footprint covers it).
    pub ir_wall_points: &'a [Vec2],
    /// The latest laser scan's hit points, world frame (empty without a scanner fitted for
    /// the monitor).
    pub scan_points: &'a [Vec2],
    /// The tracked doorway's jamb points ([`jamb_points`]), world frame (empty without a
    /// doorway). Those the footprint already covers are ignored (a detection a few
    /// centimetres off must not pin the chair in the opening).
    pub jamb_points: &'a [Vec2],
    /// Half the chair's footprint, m.
    pub half_extents: Vec2,
    pub pose: Pose2,
    /// Whether the physics reports contact now.
    pub touching: bool,
}

/// The monitor, with its footprint checker cached per costmap revision.
#[derive(Debug, Default)]
pub struct CollisionMonitor {
    params: MonitorParams,
    checker: Option<(u64, FootprintChecker)>,
    /// The last check stopped the chair ([`MonitorParams::release_within_s`]).
    held: bool,
}

impl CollisionMonitor {
    /// A monitor with these parameters.
    pub fn new(params: MonitorParams) -> Self {
        Self {
            params,
            checker: None,
            held: false,
        }
    }

    /// The parameters.
    pub fn params(&self) -> MonitorParams {
        self.params
    }

    /// The action for `command` (see the module documentation).
    pub fn check(&mut self, x: &MonitorInputs, command: Twist) -> MonitorAction {
        let action = self.project(x, command);
        // Held after any stop: contact now, no costmap, or a predicted contact.
        self.held = matches!(action, MonitorAction::Stop { .. });
        action
    }

    fn project(&mut self, x: &MonitorInputs, command: Twist) -> MonitorAction {
        if x.touching {
            return MonitorAction::Stop {
                cause: StopCause::Contact,
            };
        }
        let Some(costmap) = x.costmap else {
            return MonitorAction::Stop {
                cause: StopCause::NoCostmap,
            };
        };
        if command.v == 0.0 && command.omega == 0.0 {
            return MonitorAction::Pass;
        }
        let rev = costmap.revision();
        if self.checker.as_ref().is_none_or(|(r, _)| *r != rev) {
            self.checker = Some((rev, FootprintChecker::whole_cells(costmap, x.half_extents)));
        }
        let Some((_, checker)) = self.checker.as_ref() else {
            return MonitorAction::Stop {
                cause: StopCause::NoCostmap,
            };
        };
        let p = &self.params;
        let ir_half = x.half_extents + Vec2::splat(p.ir_padding_m);
        // Each side beam's hit stands for a short stretch of wall along the chair's side
        // (a single point would let a corner sweep past it into the wall beside it).
        let along = x.pose.forward() * p.ir_wall_half_m;
        let ir_hit = |q: Pose2| {
            x.ir_points.iter().any(|&pt| {
                (-2..=2).any(|j| {
                    let l = q.inverse_transform_point(pt + along * (j as f32 * 0.5));
                    l.x.abs() <= ir_half.x && l.y.abs() <= ir_half.y
                })
            })
        };
        // The scan's points within reach of the projection, each with its margin.
        // (The footprint stays within its circumradius of the centre, which moves at most
        // |v| · horizon.)
        let reach = x.half_extents.length() + p.scan_padding_m + command.v.abs() * p.horizon_s;
        let padded = x.half_extents + Vec2::splat(p.scan_padding_m);
        let scan = margined_points(x.scan_points, x.pose, x.half_extents, padded, reach, false);
        let scan_hit = |q: Pose2| scan.iter().any(|&(pt, half)| footprint_holds(q, pt, half));
        let ir_walls = margined_points(
            x.ir_wall_points,
            x.pose,
            x.half_extents,
            ir_half,
            reach + p.ir_padding_m,
            true,
        );
        let ir_wall_hit = |q: Pose2| {
            ir_walls
                .iter()
                .any(|&(pt, half)| footprint_holds(q, pt, half))
        };
        // The jambs against the bare footprint, those it already covers ignored.
        let bare = x.half_extents;
        let jambs = margined_points(x.jamb_points, x.pose, bare, bare, reach, true);
        let jamb_hit = |q: Pose2| jambs.iter().any(|&(pt, half)| footprint_holds(q, pt, half));
        let mut lethal_counts = !checker.collides(x.pose);
        let steps = (p.horizon_s / p.step_s).ceil().max(1.0) as usize;
        let mut q = x.pose;
        let mut contact = None;
        for k in 1..=steps {
            q = integrate(q, command.v, command.omega, p.step_s);
            let on_lethal = checker.collides(q);
            if (lethal_counts && on_lethal)
                || ir_hit(q)
                || ir_wall_hit(q)
                || scan_hit(q)
                || jamb_hit(q)
            {
                contact = Some(k as f32 * p.step_s);
                break;
            }
            lethal_counts |= !on_lethal;
        }
        let stop_within = if self.held {
            p.release_within_s.max(p.stop_within_s)
        } else {
            p.stop_within_s
        };
        match contact {
            None => MonitorAction::Pass,
            Some(t) if t <= stop_within => MonitorAction::Stop {
                cause: StopCause::Predicted { after_s: t },
            },
            Some(t) => MonitorAction::Slow {
                scale: (t / p.horizon_s).min(1.0),
                after_s: t,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chair::ChairParams;
    use crate::perception::occupancy::{OccupancyGrid, OccupancyParams};
    use crate::scene::Scene;

    /// An empty room with a wall across x = 1.5 m; the chair at the origin faces it.
    fn costmap() -> Costmap {
        let text = "(version: 1, name: \"monitor\", walls: [
            (from: (-6.0, -6.0), to: (6.0, -6.0)), (from: (6.0, -6.0), to: (6.0, 6.0)),
            (from: (6.0, 6.0), to: (-6.0, 6.0)), (from: (-6.0, 6.0), to: (-6.0, -6.0)),
            (from: (1.5, -3.0), to: (1.5, 3.0), thickness: 0.1),
        ], start: (x: 0.0, y: 0.0, theta_deg: 0.0))";
        let scene = Scene::parse(text, "monitor.ron").unwrap();
        let grid =
            OccupancyGrid::from_scene(&scene, Vec2::ZERO, OccupancyParams::default()).unwrap();
        let mut costmap = Costmap::new(Default::default(), &ChairParams::default()).unwrap();
        costmap.update(&grid);
        costmap
    }

    fn inputs<'a>(costmap: &'a Costmap, pose: Pose2, ir: &'a [Vec2]) -> MonitorInputs<'a> {
        MonitorInputs {
            costmap: Some(costmap),
            ir_points: ir,
            ir_wall_points: &[],
            scan_points: &[],
            jamb_points: &[],
            half_extents: ChairParams::default().half_extents(),
            pose,
            touching: false,
        }
    }

    #[test]
    fn toward_a_wall_it_passes_then_slows_in_proportion_then_stops() {
        let c = costmap();
        let mut m = CollisionMonitor::new(MonitorParams::default());
        // The wall's face at x = 1.45, the chair's front at x + 0.525.
        let far = m.check(
            &inputs(&c, Pose2::new(-1.0, 0.0, 0.0), &[]),
            Twist::new(0.5, 0.0),
        );
        assert_eq!(far, MonitorAction::Pass, "1.9 m away at 0.5 m/s: 3.8 s");
        let mid = m.check(
            &inputs(&c, Pose2::new(0.5, 0.0, 0.0), &[]),
            Twist::new(0.5, 0.0),
        );
        let MonitorAction::Slow { scale, after_s } = mid else {
            panic!("0.4 m away at 0.5 m/s must slow, got {mid:?}")
        };
        assert!((0.7..0.95).contains(&after_s), "{after_s}");
        assert!((scale - after_s / 1.2).abs() < 1e-6);
        let slowed = mid.apply(Twist::new(0.5, 0.2));
        assert!((slowed.v - 0.5 * scale).abs() < 1e-6 && (slowed.omega - 0.2 * scale).abs() < 1e-6);
        let near = m.check(
            &inputs(&c, Pose2::new(0.8, 0.0, 0.0), &[]),
            Twist::new(0.5, 0.0),
        );
        assert!(
            matches!(
                near,
                MonitorAction::Stop {
                    cause: StopCause::Predicted { .. }
                }
            ),
            "{near:?}"
        );
        assert_eq!(near.apply(Twist::new(0.5, 0.3)), Twist::ZERO);
        // Away from the wall, or standing still, passes.
        let away = m.check(
            &inputs(&c, Pose2::new(0.8, 0.0, 0.0), &[]),
            Twist::new(-0.3, 0.0),
        );
        assert_eq!(away, MonitorAction::Pass);
    }

    #[test]
    fn once_stopped_for_a_predicted_contact_it_stays_stopped_until_the_contact_is_farther_off() {
        let c = costmap();
        let is_stop = |a: MonitorAction| {
            matches!(
                a,
                MonitorAction::Stop {
                    cause: StopCause::Predicted { .. }
                }
            )
        };
        let at = |x: f32| Pose2::new(x, 0.0, 0.0);
        let fast = Twist::new(0.5, 0.0);
        for (release, held) in [(0.6, true), (0.0, false)] {
            let params = MonitorParams {
                release_within_s: release,
                ..MonitorParams::default()
            };
            let mut m = CollisionMonitor::new(params);
            // 0.225 m from the wall at 0.5 m/s: about 0.45 s, past the 0.3 s stop.
            let fresh = m.check(&inputs(&c, at(0.7), &[]), fast);
            assert!(matches!(fresh, MonitorAction::Slow { .. }), "{fresh:?}");
            assert!(is_stop(m.check(&inputs(&c, at(0.8), &[]), fast)));
            // The same 0.45 s, right after a stop: held at 0.6 s, slowed with it off.
            let again = m.check(&inputs(&c, at(0.7), &[]), fast);
            assert_eq!(is_stop(again), held, "release {release}: {again:?}");
            // A command whose contact is past 0.6 s releases the hold …
            let gentle = m.check(&inputs(&c, at(0.7), &[]), Twist::new(0.25, 0.0));
            assert!(matches!(gentle, MonitorAction::Slow { .. }), "{gentle:?}");
            // … and the 0.45 s command is slowed again, not stopped.
            let after = m.check(&inputs(&c, at(0.7), &[]), fast);
            assert!(matches!(after, MonitorAction::Slow { .. }), "{after:?}");
        }
    }

    #[test]
    fn an_ir_point_the_costmap_lacks_stops_a_turn_into_it_and_contact_always_stops() {
        let c = costmap();
        let mut m = CollisionMonitor::new(MonitorParams::default());
        let pose = Pose2::new(-2.0, 0.0, 0.0);
        // Something the camera never saw, beside the front-left corner (0.525, 0.325).
        let ir = [Vec2::new(-2.0 + 0.45, 0.5)];
        let turn = m.check(&inputs(&c, pose, &ir), Twist::new(0.0, 0.8));
        assert!(!matches!(turn, MonitorAction::Pass), "{turn:?}");
        let other = m.check(&inputs(&c, pose, &ir), Twist::new(0.0, -0.8));
        assert_eq!(
            other,
            MonitorAction::Pass,
            "turning right swings that corner away"
        );
        let mut touching = inputs(&c, pose, &[]);
        touching.touching = true;
        assert_eq!(
            m.check(&touching, Twist::new(-0.2, 0.0)),
            MonitorAction::Stop {
                cause: StopCause::Contact
            }
        );
        let mut none = inputs(&c, pose, &[]);
        none.costmap = None;
        assert!(matches!(
            m.check(&none, Twist::new(0.2, 0.0)),
            MonitorAction::Stop {
                cause: StopCause::NoCostmap
            }
        ));
    }

    #[test]
    fn a_wall_met_at_an_angle_that_only_the_side_beams_show_stops_a_slow_turn_into_it() {
        // corridor-17-0465 (issue 13): the chair at 42° to a wall on its right that no
        // lethal cell shows, its rear-right corner 2 cm from it; the wall recedes toward the
        // front. A slow turn in place to the left swings that corner into it.
        use crate::sensors::ir::IrParams;
        let c = costmap();
        let params = MonitorParams::default();
        let mut m = CollisionMonitor::new(params);
        let pose = Pose2::new(-2.0, 0.0, 0.0);
        let half = ChairParams::default().half_extents();
        let a = 42f32.to_radians();
        let (u, n) = (Vec2::new(a.cos(), -a.sin()), Vec2::new(a.sin(), a.cos()));
        let on_wall = pose.transform_point(Vec2::new(-half.x, -half.y)) - n * 0.02;
        let ir = IrParams::default();
        let hits: Vec<Option<(Vec2, Vec2)>> = (0..ir.mounts.len())
            .map(|i| {
                let (o, d) = ir.ray(i, pose);
                // Where the beam meets the wall line, if it faces it within range.
                let denom = d.perp_dot(u);
                let t = (on_wall - o).perp_dot(u) / denom;
                (denom.abs() > 1e-6 && (ir.min_range..=ir.max_range).contains(&t))
                    .then(|| (o, o + d * t))
            })
            .collect();
        let ranges: Vec<f32> = hits.iter().flatten().map(|&(o, h)| o.distance(h)).collect();
        assert_eq!(ranges.len(), 3, "the three right beams, {ranges:?}");
        assert!((ranges[2] - 0.12).abs() < 0.02, "rear beam {ranges:?}");
        let points: Vec<Vec2> = hits.iter().flatten().map(|&(_, h)| h).collect();
        let walls = ir_wall_points(
            &ir.mounts,
            &hits,
            params.ir_join_max_angle_deg,
            params.ir_join_tolerance_m,
            params.ir_wall_half_m,
        );
        assert!(!walls.is_empty());
        let turn = Twist::new(0.0, 0.15);
        // The hits alone, each stretched along the chair's axis: not stopped.
        let alone = m.check(&inputs(&c, pose, &points), turn);
        assert!(!matches!(alone, MonitorAction::Stop { .. }), "{alone:?}");
        let joined = MonitorInputs {
            ir_wall_points: &walls,
            ..inputs(&c, pose, &points)
        };
        let stop = m.check(&joined, turn);
        assert!(
            matches!(
                stop,
                MonitorAction::Stop {
                    cause: StopCause::Predicted { .. }
                }
            ),
            "{stop:?}"
        );
        // Turning the other way and driving on, away from the wall, pass.
        assert_eq!(
            m.check(&joined, Twist::new(0.0, -0.15)),
            MonitorAction::Pass
        );
        assert_eq!(m.check(&joined, Twist::new(0.3, 0.0)), MonitorAction::Pass);
        // With joining off, the turn is not stopped either.
        let off = ir_wall_points(&ir.mounts, &hits, 0.0, 0.03, params.ir_wall_half_m);
        assert!(off.is_empty());
    }

    #[test]
    fn three_ir_hits_are_joined_only_when_they_lie_on_one_line_along_the_side() {
        use crate::sensors::ir::IrParams;
        let ir = IrParams::default();
        let pose = Pose2::default();
        let hit = |i: usize, r: f32| {
            let (o, d) = ir.ray(i, pose);
            Some((o, o + d * r))
        };
        // Left beams 0..3 (front, mid, rear at x = 0.4, 0, -0.4), right beams 3..6.
        let walls_of = |left: [f32; 3], max_deg: f32| {
            let mut hits = vec![None; 6];
            for (i, r) in left.into_iter().enumerate() {
                hits[i] = (r > 0.0).then(|| hit(i, r)).flatten();
            }
            hits[4] = hit(4, 0.3); // one right beam: nothing to join.
            ir_wall_points(&ir.mounts, &hits, max_deg, 0.03, 0.2)
        };
        // A wall parallel to the left side 0.5 m out: y = 0.825 from x = 0.6 to -0.6.
        let walls = walls_of([0.5, 0.5, 0.5], 60.0);
        assert!(walls.len() >= 60, "{}", walls.len());
        assert!(
            walls.iter().all(|q| (q.y - 0.825).abs() < 1e-4),
            "{walls:?}"
        );
        let (lo, hi) = walls
            .iter()
            .fold((f32::MAX, f32::MIN), |(l, h), q| (l.min(q.x), h.max(q.x)));
        assert!(
            (lo + 0.6).abs() < 1e-4 && (hi - 0.6).abs() < 1e-4,
            "{lo} {hi}"
        );
        // At 40° to the side (0.336 m more per 0.4 m), still one wall.
        let t = 40f32.to_radians().tan() * 0.4;
        assert!(!walls_of([0.2 + 2.0 * t, 0.2 + t, 0.2], 60.0).is_empty());
        // The middle return 10 cm off the line (a post, or the room past a jamb): two
        // things, not one wall. Two returns only: not joined either.
        assert!(walls_of([0.5, 0.6, 0.5], 60.0).is_empty());
        assert!(walls_of([0.5, 0.5, 0.0], 60.0).is_empty());
        // At 66° to the side (0.9 m more per 0.4 m): not joined at 60°, joined at 70°.
        assert!(walls_of([2.0, 1.1, 0.2], 60.0).is_empty());
        assert!(!walls_of([2.0, 1.1, 0.2], 70.0).is_empty());
    }

    #[test]
    fn a_scan_point_the_costmap_lacks_stops_a_drive_into_it_but_not_a_drive_away() {
        let c = costmap();
        let mut m = CollisionMonitor::new(MonitorParams::default());
        let pose = Pose2::new(-2.0, 0.0, 0.0);
        // A post 0.1 m ahead of the front-right corner (0.525, -0.325), that no IR beam
        // and no lethal cell shows.
        let scan = [Vec2::new(-2.0 + 0.625, -0.3)];
        let mut x = inputs(&c, pose, &[]);
        x.scan_points = &scan;
        let ahead = m.check(&x, Twist::new(0.5, 0.0));
        assert!(
            matches!(
                ahead,
                MonitorAction::Stop {
                    cause: StopCause::Predicted { .. }
                }
            ),
            "{ahead:?}"
        );
        assert_eq!(m.check(&x, Twist::new(-0.3, 0.0)), MonitorAction::Pass);
        x.scan_points = &[];
        assert_eq!(
            m.check(&x, Twist::new(0.5, 0.0)),
            MonitorAction::Pass,
            "without the scan nothing is in the way"
        );
    }

    #[test]
    fn a_tracked_doorway_s_jambs_stop_a_turn_that_swings_into_them_but_not_a_straight_pass() {
        use crate::doorway::Doorway;
        let c = costmap();
        let p = MonitorParams {
            jamb_depth_m: 0.35,
            ..MonitorParams::default()
        };
        let mut m = CollisionMonitor::new(p);
        // A 0.81 m opening; the chair (0.65 m wide) stands centred in it, heading through.
        let at = Pose2::new(-3.0, 0.0, 0.0);
        let door = |width: f32| Doorway {
            center: at.position(),
            normal: Vec2::X,
            width,
            confidence: 1.0,
        };
        let jambs = jamb_points(&door(0.81), 0.12, p.jamb_depth_m, p.jamb_spacing_m);
        // Two rows along the edges y = ±0.405, from the near face (x − 0.06) 0.35 m on.
        assert_eq!(jambs.len(), 2 * (18 + 1));
        assert!(jambs.iter().all(|q| (q.y.abs() - 0.405).abs() < 1e-4));
        let (lo, hi) = jambs
            .iter()
            .fold((f32::MAX, f32::MIN), |(l, h), q| (l.min(q.x), h.max(q.x)));
        assert!((lo - (-3.06)).abs() < 1e-4 && (hi - (-2.71)).abs() < 1e-4);
        let with = |m: &mut CollisionMonitor, jambs: &[Vec2], cmd: Twist| {
            let x = MonitorInputs {
                jamb_points: jambs,
                ..inputs(&c, at, &[])
            };
            m.check(&x, cmd)
        };
        // Straight through: nothing in the way.
        assert_eq!(
            with(&mut m, &jambs, Twist::new(0.5, 0.0)),
            MonitorAction::Pass
        );
        // A turn in place at 1 rad/s swings the front-left side into the left jamb's row
        // after about 14°: stopped. The map alone (no wall there) passes it.
        let turn = Twist::new(0.0, 1.0);
        assert!(
            matches!(
                with(&mut m, &jambs, turn),
                MonitorAction::Stop {
                    cause: StopCause::Predicted { .. }
                }
            ),
            "{:?}",
            with(&mut m, &jambs, turn)
        );
        assert_eq!(with(&mut m, &[], turn), MonitorAction::Pass);
        // A detection narrower than the chair puts the rows inside the footprint: they are
        // ignored, so the chair is not pinned where it stands.
        let inside = jamb_points(&door(0.6), 0.12, p.jamb_depth_m, p.jamb_spacing_m);
        assert_eq!(
            with(&mut m, &inside, Twist::new(0.5, 0.0)),
            MonitorAction::Pass
        );
        // Off: no points.
        assert!(jamb_points(&door(0.81), 0.12, 0.0, p.jamb_spacing_m).is_empty());
    }
}
