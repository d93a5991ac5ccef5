//! The safety guard (not in the paper; on by default, off in the evaluation's paper-method
//! runs): before a blended command is executed it is rolled out for
//! [`GuardParams::horizon_s`] in steps of [`GuardParams::step_s`] with the chair's footprint,
//! grown by [`GuardParams::padding_m`], on the costmap; if any step touches a lethal cell, the
//! verdict is
//! [`GuardVerdict::Unsafe`] and the caller executes the planner's command instead.

use glam::Vec2;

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
}

impl Default for GuardParams {
    fn default() -> Self {
        Self {
            horizon_s: 1.0,
            step_s: 0.1,
            padding_m: 0.02,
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
    /// [`GuardParams::padding_m`]) on `costmap`.
    pub fn check(
        &mut self,
        costmap: &Costmap,
        half_extents: Vec2,
        pose: Pose2,
        command: Twist,
    ) -> GuardVerdict {
        let half_extents = half_extents + Vec2::splat(self.params.padding_m);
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
            if checker.collides(p) {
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
        let into = guard.check(&costmap, chair.half_extents(), pose, Twist::new(1.0, 0.0));
        match into {
            GuardVerdict::Unsafe { after_s } => assert!(after_s > 0.0 && after_s <= 1.0),
            GuardVerdict::Safe => {
                panic!("1 m/s toward a wall 0.9 m ahead of the footprint must be refused")
            }
        }
        let slow = guard.check(&costmap, chair.half_extents(), pose, Twist::new(0.2, 0.0));
        assert_eq!(slow, GuardVerdict::Safe, "0.2 m/s for 1 s stays clear");
        let away = guard.check(&costmap, chair.half_extents(), pose, Twist::new(-0.3, 0.0));
        assert!(away.is_safe());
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
                .check(&costmap, chair.half_extents(), pose, cmd)
                .is_safe()
        );
        assert!(
            !long
                .check(&costmap, chair.half_extents(), pose, cmd)
                .is_safe()
        );
    }
}
