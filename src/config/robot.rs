//! Robot presets: the chair (the default) and a Clearpath Jackal-sized robot, the robot of
//! the BARN benchmark (`blendchair barn`), so results can be set beside BARN's.
//!
//! A preset is a whole [`Config`]: it sets every field that follows from the robot's body
//! together — footprint and height, speed and acceleration limits, the planner's speeds,
//! the costmap's inflation, the sensors' mounts and the obstacle band of the occupancy grid
//! — so no field is left at a value derived from the other robot. A `--config` file is laid
//! over the preset ([`Config::load_over`]), so a file changes a preset the way it changes
//! the defaults.

use super::Config;
use crate::sensors::ir::IrMount;

/// A robot the simulation can be built for (`--robot`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Robot {
    /// The mid-wheel-drive power chair of the paper's system (1.05 × 0.65 m, 1 m/s).
    #[default]
    Chair,
    /// A Clearpath Jackal-sized skid-steer robot: 0.508 × 0.430 m, 2 m/s (BARN's robot).
    Jackal,
}

impl Robot {
    /// Every preset, by name.
    pub const ALL: [Robot; 2] = [Robot::Chair, Robot::Jackal];

    /// The name on the command line and in results.
    pub fn name(self) -> &'static str {
        match self {
            Robot::Chair => "chair",
            Robot::Jackal => "jackal",
        }
    }

    /// The preset named `s`; the error lists the valid names.
    pub fn parse(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|r| r.name() == s)
            .ok_or_else(|| format!("unknown robot `{s}`; valid: chair, jackal"))
    }

    /// The complete parameters of this robot.
    pub fn config(self) -> Config {
        let mut c = Config::default();
        if self == Robot::Jackal {
            jackal(&mut c);
        }
        c
    }
}

/// The Jackal's numbers: footprint and top speed from BARN's README (0.508 × 0.430 m,
/// 2 m/s, as Clearpath's datasheet); the rest chosen for a robot of that size and stated
/// here, not tuned on BARN's worlds.
fn jackal(c: &mut Config) {
    let ch = &mut c.chair;
    ch.length = 0.508;
    ch.width = 0.430;
    // The body with its sensor mast: BARN's cylinders stand 0.5 m above the floor, so it
    // hits them whatever its exact height.
    ch.height = 0.40;
    ch.max_forward_speed = 2.0;
    ch.max_reverse_speed = 2.0;
    // Skid steer, small and light: turns and accelerates harder than the chair.
    ch.max_angular_speed = 4.0;
    ch.max_linear_accel = 4.0;
    ch.max_linear_decel = 8.0;
    ch.max_angular_accel = 8.0;
    // The planner drives at the robot's top speed in open space (no passenger), slower
    // near obstacles as the chair's does (the same ratio of slow to top speed, 0.25/0.8).
    let p = &mut c.assist.planner;
    p.max_speed = 2.0;
    p.slow_speed = 0.6;
    p.max_angular_speed = 3.0;
    // The costmap: inflation scaled with the inscribed radius (chair: 1.0 m at 0.325 m;
    // here 0.215 m), the inscribed radius itself derived from the footprint (`None`).
    c.perception.costmap.inflation_radius = 0.66;
    c.perception.costmap.inscribed_radius = None;
    // Obstacles are what the robot can hit: up to its height.
    c.perception.occupancy.obstacle_max_z = ch.height;
    // The depth camera on the front of the top plate, the IR sensors on its sides.
    let d = &mut c.perception.depth;
    d.mount_x_m = 0.20;
    d.mount_z_m = 0.35;
    c.ir.height = 0.2;
    // BARN's Jackal carries a planar laser scanner (a Hokuyo UTM-30LX, 270°) on the front
    // of its top plate: fitted here, its hits checked as exact points by the planner and
    // the collision monitor but not fused into the grid (`perception.lidar.grid`; see
    // `crate::sensors::lidar` for why, measured on BARN's worlds).
    c.perception.lidar.x = 0.12;
    c.perception.lidar.enabled = true;
    c.perception.lidar.grid = false;
    let half_w = ch.width * 0.5;
    let half = std::f32::consts::FRAC_PI_2;
    c.ir.mounts = [0.2f32, 0.0, -0.2]
        .into_iter()
        .map(|x| IrMount {
            x,
            y: half_w,
            yaw: half,
        })
        .chain([0.2f32, 0.0, -0.2].into_iter().map(|x| IrMount {
            x,
            y: -half_w,
            yaw: -half,
        }))
        .collect();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_the_chair_is_the_default() {
        assert_eq!(Robot::Chair.config(), Config::default());
        for r in Robot::ALL {
            r.config().validate().unwrap();
            assert_eq!(Robot::parse(r.name()), Ok(r));
        }
        let j = Robot::Jackal.config();
        assert!(j.assist.planner.max_speed <= j.chair.max_forward_speed);
        assert!(j.ir.mounts.iter().all(|m| m.y.abs() <= j.chair.width * 0.5));
        assert!(Robot::parse("tank").is_err());
    }
}
