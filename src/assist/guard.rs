//! The safety guard (not in the paper; on by default, off in the evaluation's paper-method
//! runs): before a blended command is executed it is rolled out for
//! [`GuardParams::horizon_s`] in steps of [`GuardParams::step_s`] with the chair's footprint,
//! grown by [`GuardParams::padding_m`], on the costmap; if any step touches a lethal cell, the
//! verdict is
//! [`GuardVerdict::Unsafe`] and the caller executes the planner's command instead.
//!
//! Optionally ([`GuardParams::jamb_depth_m`]) the rollout is also refused where the padded
//! footprint would reach a tracked doorway's jamb rows ([`super::jamb_points`]): the
//! costmap can erase a jamb's corner (a camera ray through the free part of its cell), the
//! detector's measurement of the opening holds it. The guard hands such a blend to the
//! planner, where the collision monitor holding them would stop the chair (issue 13:
//! `hallway-13-0138`). The planner itself is not given the guard's rows (see
//! `sim::assist::plan_to_goal` for why).

use glam::Vec2;

use super::monitor::{footprint_holds, margined_points};
use crate::chair::Twist;
use crate::geom::Pose2;
use crate::perception::costmap::Costmap;
use crate::planner::dwa::{FootprintChecker, integrate};

/// The guard's rollout. Each is a named parameter.
#[derive(
    Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(default, deny_unknown_fields)]
pub struct GuardParams {
    /// How far ahead the command is rolled out, s (1 s: the distance blenders need to
    /// stop from 0.6 m/s with margin).
    pub horizon_s: f32,
    /// The rollout's integration step, s (the 20 Hz controller's period times two: fine
    /// enough that a 0.6 m/s chair moves 6 cm a step, less than the costmap's inflation).
    pub step_s: f32,
    /// How much the rolled-out footprint is grown on every side, m (0.02: the local
    /// planner's own `footprint_padding`, so the guard refuses a blend that comes nearer an
    /// obstacle than the planner would itself). Without it the test is exact only to the
    /// costmap's cell: a jamb 1 cm beside the chair can lie in a cell the unpadded footprint
    /// does not reach, and a blended turn swings the rear into it (issue 13).
    pub padding_m: f32,
    /// How far behind the wall's near face the tracked doorway's jamb rows reach, m; 0 = the
    /// guard does not hold them (see the module docs and [`super::jamb_points`]). 0.35: the
    /// thickest wall the scene generator builds, so a row covers every jamb's reveal.
    pub jamb_depth_m: f32,
    /// Spacing of the jamb rows' points, m (2 cm: less than the 6 cm a rollout step moves
    /// the footprint at 0.6 m/s, so a corner cannot step across a row).
    pub jamb_spacing_m: f32,
}

impl Default for GuardParams {
    fn default() -> Self {
        Self {
            horizon_s: 1.0,
            step_s: 0.1,
            padding_m: 0.02,
            jamb_depth_m: 0.35,
            jamb_spacing_m: 0.02,
        }
    }
}

/// What the guard says of a command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GuardVerdict {
    /// The rollout stays off lethal cells.
    Safe,
    /// The rollout touches a lethal cell after this long, s.
    Unsafe { after_s: f32 },
}

impl GuardVerdict {
    /// Whether the command may be executed.
    pub fn is_safe(self) -> bool {
        self == GuardVerdict::Safe
    }
}

/// The guard, with its footprint checker cached per costmap revision.
#[derive(Debug, Default)]
pub struct SafetyGuard {
    params: GuardParams,
    checker: Option<(u64, FootprintChecker)>,
}

impl SafetyGuard {
    /// A guard with these rollout parameters.
    pub fn new(params: GuardParams) -> Self {
        Self {
            params,
            checker: None,
        }
    }

    /// The rollout parameters.
    pub fn params(&self) -> GuardParams {
        self.params
    }

    /// Rolls `command` out from `pose` with a footprint of `half_extents` (grown by
    /// [`GuardParams::padding_m`]) on `costmap`, and against `jamb_points` (world frame;
    /// empty when no doorway is tracked or [`GuardParams::jamb_depth_m`] is 0). A jamb point
    /// the bare footprint already covers at `pose` is ignored, and one only the padding
    /// covers there counts against the bare footprint (a measurement a centimetre off must
    /// not refuse every command, turning away included).
    pub fn check(
        &mut self,
        costmap: &Costmap,
        half_extents: Vec2,
        pose: Pose2,
        command: Twist,
        jamb_points: &[Vec2],
    ) -> GuardVerdict {
        let bare = half_extents;
        let half_extents = half_extents + Vec2::splat(self.params.padding_m);
        // The footprint stays within its circumradius of the centre, which moves at most
        // |v| · horizon.
        let reach = half_extents.length() + command.v.abs() * self.params.horizon_s;
        let jambs = margined_points(jamb_points, pose, bare, half_extents, reach, true);
        let rev = costmap.revision();
        if self.checker.as_ref().is_none_or(|(r, _)| *r != rev) {
            self.checker = Some((rev, FootprintChecker::whole_cells(costmap, half_extents)));
        }
        let Some((_, checker)) = self.checker.as_ref() else {
            return GuardVerdict::Unsafe { after_s: 0.0 };
        };
        let dt = self.params.step_s;
        let steps = (self.params.horizon_s / dt).ceil() as usize;
        let mut p = pose;
        for k in 0..steps {
            p = integrate(p, command.v, command.omega, dt);
            if checker.collides(p) || jambs.iter().any(|&(pt, half)| footprint_holds(p, pt, half)) {
                return GuardVerdict::Unsafe {
                    after_s: (k + 1) as f32 * dt,
                };
            }
        }
        GuardVerdict::Safe
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chair::ChairParams;
    use crate::perception::occupancy::{OccupancyGrid, OccupancyParams};
    use crate::scene::Scene;

    /// A costmap of an empty room with a wall across x = 1.5 m, the chair at the origin
    /// facing it.
    fn costmap() -> (Costmap, ChairParams) {
        let text = "(version: 1, name: \"guard\", walls: [
            (from: (-6.0, -6.0), to: (6.0, -6.0)), (from: (6.0, -6.0), to: (6.0, 6.0)),
            (from: (6.0, 6.0), to: (-6.0, 6.0)), (from: (-6.0, 6.0), to: (-6.0, -6.0)),
            (from: (1.5, -3.0), to: (1.5, 3.0), thickness: 0.1),
        ], start: (x: 0.0, y: 0.0, theta_deg: 0.0))";
        let scene = Scene::parse(text, "guard.ron").unwrap();
        let grid = OccupancyGrid::from_scene(&scene, glam::Vec2::ZERO, OccupancyParams::default())
            .unwrap();
        let chair = ChairParams::default();
        let mut costmap = Costmap::new(Default::default(), &chair).unwrap();
        costmap.update(&grid);
        (costmap, chair)
    }

    #[test]
    fn a_command_into_the_wall_is_unsafe_and_one_along_it_is_safe() {
        let (costmap, chair) = costmap();
        let mut guard = SafetyGuard::new(GuardParams::default());
        let pose = Pose2::new(0.0, 0.0, 0.0);
        let into = guard.check(
            &costmap,
            chair.half_extents(),
            pose,
            Twist::new(1.0, 0.0),
            &[],
        );
        match into {
            GuardVerdict::Unsafe { after_s } => assert!(after_s > 0.0 && after_s <= 1.0),
            GuardVerdict::Safe => {
                panic!("1 m/s toward a wall 0.9 m ahead of the footprint must be refused")
            }
        }
        let slow = guard.check(
            &costmap,
            chair.half_extents(),
            pose,
            Twist::new(0.2, 0.0),
            &[],
        );
        assert_eq!(slow, GuardVerdict::Safe, "0.2 m/s for 1 s stays clear");
        let away = guard.check(
            &costmap,
            chair.half_extents(),
            pose,
            Twist::new(-0.3, 0.0),
            &[],
        );
        assert!(away.is_safe());
    }

    /// Issue 13: the tracked doorway's jamb rows refuse a blend that swings the chair into
    /// them (the planner's command is then executed), never a straight pass, and rows the
    /// bare footprint already covers are ignored.
    #[test]
    fn a_blend_that_swings_into_a_tracked_jamb_row_is_refused_but_not_a_straight_pass() {
        use crate::doorway::Doorway;
        let (costmap, chair) = costmap();
        let p = GuardParams::default();
        assert_eq!(p.jamb_depth_m, 0.35, "held by default");
        let mut guard = SafetyGuard::new(p);
        // A 0.81 m opening; the chair (0.65 m wide) stands centred in it, heading through;
        // the map holds no wall there.
        let at = Pose2::new(-3.0, 0.0, 0.0);
        let door = |width: f32| Doorway {
            center: at.position(),
            normal: Vec2::X,
            width,
            confidence: 1.0,
        };
        let rows = |width: f32| {
            crate::assist::jamb_points(&door(width), 0.12, p.jamb_depth_m, p.jamb_spacing_m)
        };
        let half = chair.half_extents();
        let mut check = |cmd: Twist, jambs: &[Vec2]| guard.check(&costmap, half, at, cmd, jambs);
        assert!(check(Twist::new(0.3, 0.0), &rows(0.81)).is_safe());
        let turn = Twist::new(0.0, 1.0);
        match check(turn, &rows(0.81)) {
            GuardVerdict::Unsafe { after_s } => assert!(after_s > 0.0 && after_s < 0.5),
            GuardVerdict::Safe => panic!("a turn in place swings a corner into the left row"),
        }
        assert!(
            check(turn, &[]).is_safe(),
            "the map alone has nothing there"
        );
        // A detection narrower than the chair puts the rows inside the footprint: ignored,
        // so the blend is not refused where the chair stands.
        assert!(check(turn, &rows(0.6)).is_safe());
        // Off: no rows.
        assert!(crate::assist::jamb_points(&door(0.81), 0.12, 0.0, p.jamb_spacing_m).is_empty());
    }

    #[test]
    fn the_horizon_is_a_parameter() {
        let (costmap, chair) = costmap();
        let pose = Pose2::new(0.0, 0.0, 0.0);
        let cmd = Twist::new(0.6, 0.0);
        let mut short = SafetyGuard::new(GuardParams {
            horizon_s: 0.5,
            ..GuardParams::default()
        });
        let mut long = SafetyGuard::new(GuardParams {
            horizon_s: 3.0,
            ..GuardParams::default()
        });
        assert!(
            short
                .check(&costmap, chair.half_extents(), pose, cmd, &[])
                .is_safe()
        );
        assert!(
            !long
                .check(&costmap, chair.half_extents(), pose, cmd, &[])
                .is_safe()
        );
    }
}
