//! The occupancy grid's parameters ([`OccupancyParams`], move_base and OctoMap defaults)
//! and their validation.

use glam::Vec2;
use serde::{Deserialize, Serialize};

use super::logit;
use crate::error::InputError;

/// Parameters of the rolling occupancy grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct OccupancyParams {
    /// Side of the square window, metres (move_base local costmap: 6 m).
    pub size: f32,
    /// Side of a cell, metres (move_base local costmap: 0.05 m).
    pub resolution: f32,
    /// How far the window's centre is moved from the chair toward the goal, while there is
    /// one, metres (issue 13; at most half the window less [`KEEP_AROUND_CHAIR_M`], so the
    /// chair keeps that much map on every side: 1.5 m of the default 6 m window). 0 (the
    /// default) centres the window on the chair, as move_base's rolling local costmap. With a
    /// centred 6 m window a goal 1 m past a door 2–3 m ahead lies near the window's edge, and
    /// a door beyond the edge is cut by it: in `corridor-19-0137` (a side door 3.1 m ahead)
    /// half the opening lay outside, the planner's field routed through unknown cells behind
    /// the chair instead, and the chair stood until "stuck"; with 1.5 it drives through.
    /// Off by default: with 1.5 a doorway blocked by a box is no longer refused as "no path"
    /// within 20 s (the field finds ways through the unknown space the moved window takes in,
    /// and the chair turns and backs up instead; test
    /// `assist::a_blocked_doorway_stops_the_planner_safely`). Measured in the README.
    pub lookahead_m: f32,
    /// Lowest point height that marks an obstacle, metres above the floor; below is floor.
    pub obstacle_min_z: f32,
    /// Highest point height that marks an obstacle, metres: the chair's height with its
    /// user (1.35 m, [`crate::chair::ChairParams::height`]); above it (door lintels at
    /// 2.03 m) nothing can be hit.
    pub obstacle_max_z: f32,
    /// Log-odds added to a cell hit in a scan (0.85 ≈ P(occupied | hit) = 0.7, OctoMap's
    /// default).
    pub hit_log_odds: f32,
    /// Log-odds added to a cell a ray passes through (−0.4 ≈ P(occupied | miss) = 0.4,
    /// OctoMap's default).
    pub miss_log_odds: f32,
    /// Lower clamp on a cell's log-odds (−2.0 ≈ p = 0.12), so free space can turn occupied
    /// within a few scans when something moves into it.
    pub min_log_odds: f32,
    /// Upper clamp (3.5 ≈ p = 0.97, OctoMap's default), which also bounds how long decay
    /// keeps an unobserved obstacle.
    pub max_log_odds: f32,
    /// Probability at or above which a known cell is occupied.
    pub occupied_threshold: f32,
    /// Half-life of the pull of unobserved evidence toward unknown, seconds (see the module
    /// documentation for why 4 s).
    pub decay_half_life: f32,
    /// A decaying cell whose |log-odds| falls below this becomes unknown again.
    pub forget_log_odds: f32,
    /// Cells whose centre lies this close to the chair's centre neither decay nor are
    /// cleared by depth rays, metres ([`super::OccupancyGrid::decay_holding`],
    /// [`super::OccupancyGrid::integrate_depth_detailed`]; the IR still mark and clear
    /// them): no sensor can re-observe them, and the chair is beside them. 0 (the default)
    /// holds nothing. 1.15 m is the camera's blind distance straight ahead (its 0.35 m mount
    /// plus its 0.8 m minimum range). Measured on issue 13's seed-13 survey with 1.15 m:
    /// guarded stress runs with a collision 4 → 3 of 600 (a chair held for 20–30 s against a
    /// box it could no longer see forgot it, or erased it with rays to the wall behind, and
    /// crept into it), but planner-only success 284 → 262 of 300 (21 more "stuck": what the
    /// rays would have cleared in a doorway the chair is in stays). So it is off by default.
    pub hold_radius_m: f32,
    /// A ray of known height does not clear a cell it passes over above the highest hit the
    /// cell holds (see the module documentation, "height-aware clearing"). Off: every ray
    /// clears every cell it crosses on the floor plan, as in costmap_2d's 2-D obstacle
    /// layer.
    pub height_aware_clearing: bool,
    /// Whether a depth pixel that returned "too near" makes the never-observed cells under
    /// its ray's first minimum range *suspect* ([`super::OccupancyGrid::integrate_too_near`]).
    /// Such a pixel says that something stands on that stretch of the ray (where the ray
    /// stays inside the obstacle band, the floor cannot be what it met), where exactly not
    /// known. A suspect cell stays unknown to everything else (costmap, features, detector);
    /// the planner's blind-sweep rule and the look-around just take no confirmation from
    /// the side IR for a sweep into it. Off: too-near pixels are dropped, as costmap_2d
    /// drops NaN points, and a post beside the robot's front that the camera sees only
    /// inside its 0.8 m minimum range is crept into (BARN world 270, the Jackal).
    pub mark_too_near: bool,
    /// Whether a depth pixel that returned "too near" reaffirms the first occupied cell
    /// under its ray's first minimum range whose recorded sub-cells the ray crosses
    /// ([`super::OccupancyGrid::reaffirm_too_near`]): the return says something stands
    /// there, and that cell is the map's account of it. On by default. Off, an obstacle that
    /// comes within the camera's 0.8 m minimum range is seen by no ray, while rays to the
    /// floor past its sides cross the free part of its cells and erase it: in
    /// `clutter-23-0156` (issue 13, guarded stress) a 0.13 m post 0.7 m ahead of the camera
    /// was gone from the map 7 s after it came that near, and a blend the monitor slowed
    /// but did not stop crept the chair's front into it. A cell whose recorded sub-cells the
    /// ray misses is not reaffirmed: a ray along a wall's staircase of cells crosses their
    /// free part. Keeping more of a tight door's cells costs time there: in
    /// `corridor-19-0097` (planner only, a 0.83 m door in a 0.28 m wall) the chair passes
    /// in 17.35 s with neither this nor [`Self::ir_occupied_clearing_m`], 28.4 s with the
    /// latter, 39.0 s with both (of the 40 s allowed).
    pub reaffirm_too_near: bool,
    /// A ray does not clear a cell with occupied evidence and recorded sub-cells unless it
    /// crosses one of those sub-cells ([`super::OccupancyGrid::detail`]): a ray that passes
    /// through the free part of a cell a wall's corner or a post's edge reaches into says
    /// nothing of the part its hits fell in. Off (the default): a ray clears every cell it
    /// crosses, as in costmap_2d — rays beside a jamb's corner erased the corner's cell, and
    /// a guarded stress run met the jamb there (issue 13, `hallway-13-0138`). On, no run
    /// measured collides (BARN, both robots; the seed-13 layouts), but the kept edges are
    /// whole lethal cells to the collision monitor, which then stops the chair in a 0.812 m
    /// door at 48° to the grid that the suite requires it to pass (`room-13-0176`), and in
    /// BARN gaps over 1 m wide (README, BARN).
    pub clear_through_detail: bool,
    /// Depth points farther than this (horizontally) from the sensor neither mark nor clear
    /// beyond it, metres (the Kinect's 4 m maximum range).
    pub depth_max_range: f32,
    /// Whether floor points (below the band) clear the cells up to and including theirs:
    /// the floor seen through a doorway is the best evidence that the opening is free.
    pub clear_from_floor_points: bool,
    /// How far an out-of-range IR ray clears, metres; `None` clears to the ray's own max
    /// range (1.5 m for the chair's IR sensors).
    pub ir_clearing_range: Option<f32>,
    /// How near its hit an IR ray lowers a cell that holds occupied evidence, metres
    /// (between cell centre and hit); a ray without a return lowers none. `None`: every IR
    /// ray clears every cell it crosses, as costmap_2d's obstacle layer does. 0.1 m: three
    /// noise σ at the beam's 1.5 m reach (`sensors::ir`: 0.005 + 0.015 r), so a reading
    /// that came out short and marked a cell before the surface is still undone by the
    /// next. Further back, a thin beam crossing a cell says only that the line it crossed
    /// is free, not the cell: in `multi-door-23-0163` (issue 13, guarded stress) the left
    /// front beam slid off a jamb's corner into the opening as the chair backed up; its "no
    /// return" erased the corner's cell, and 3 s later a blended exit turn put the front
    /// corner into the jamb where the map, the guard and the monitor held nothing. Nav2's
    /// range sensor layer does not clear on a max-range reading by default either
    /// (`clear_on_max_reading: false`); here such a reading still clears the unknown and
    /// free cells it crosses, which the planner's blind-sweep rule reads.
    pub ir_occupied_clearing_m: Option<f32>,
    /// Whether a hit also records where in its cell it fell, on a 4 × 4 sub-cell raster
    /// ([`super::DETAIL_SUBCELLS`]), so the footprint check can test the chair against the
    /// sub-cells seen occupied instead of the whole 5 cm square (issue 13: a wall at 45° to
    /// the grid marks a staircase of cells reaching up to 7 cm into a doorway's opening, which
    /// leaves a 0.81 m door no room for the padded 0.69 m chair). Off: every occupied cell is
    /// solid throughout, as in costmap_2d.
    pub sub_cell_detail: bool,
    /// An IR hit records the sub-cells of the last stretch of its beam this long before the
    /// measured range, metres: the surface lies within about three noise σ of the reading
    /// (σ = 0.005 + 0.015 r, `sensors::ir`: 2 cm at 0.1 m), in front of it or behind, and the
    /// stretch in front covers a reading that came out too long.
    pub ir_hit_depth_m: f32,
}

impl Default for OccupancyParams {
    fn default() -> Self {
        Self {
            size: 6.0,
            resolution: 0.05,
            lookahead_m: 0.0,
            obstacle_min_z: 0.05,
            obstacle_max_z: 1.35,
            hit_log_odds: 0.85,
            miss_log_odds: -0.4,
            min_log_odds: -2.0,
            max_log_odds: 3.5,
            occupied_threshold: 0.65,
            decay_half_life: 4.0,
            forget_log_odds: 0.1,
            hold_radius_m: 0.0,
            height_aware_clearing: true,
            mark_too_near: false,
            reaffirm_too_near: true,
            clear_through_detail: false,
            depth_max_range: 4.0,
            clear_from_floor_points: true,
            ir_clearing_range: None,
            ir_occupied_clearing_m: Some(0.1),
            sub_cell_detail: true,
            ir_hit_depth_m: 0.02,
        }
    }
}

/// The map the window keeps around the chair on every side however far
/// [`OccupancyParams::lookahead_m`] moves it, metres (the chair's 0.62 m circumradius, its
/// rollouts' 0.6 m, and a margin).
pub const KEEP_AROUND_CHAIR_M: f32 = 1.5;

impl OccupancyParams {
    /// The window's centre for a chair at `chair` and a goal at `goal`, if any: moved toward
    /// the goal by [`Self::lookahead_m`] (no farther than the goal, and keeping
    /// [`KEEP_AROUND_CHAIR_M`] around the chair).
    pub fn window_center(&self, chair: Vec2, goal: Option<Vec2>) -> Vec2 {
        let Some(goal) = goal.filter(|g| g.is_finite()) else {
            return chair;
        };
        let reach = self
            .lookahead_m
            .min(0.5 * self.size - KEEP_AROUND_CHAIR_M)
            .max(0.0);
        let to = goal - chair;
        let d = to.length();
        if d <= f32::EPSILON || reach <= 0.0 {
            return chair;
        }
        chair + to * (reach.min(d) / d)
    }

    /// Checks the parameters; the error names the field (`occupancy.<field>`).
    pub fn validate(&self) -> Result<(), InputError> {
        let bad =
            |field: &str, msg: String| Err(InputError::value(format!("occupancy.{field}"), msg));
        if !(self.resolution.is_finite() && self.resolution > 0.0) {
            return bad(
                "resolution",
                format!(
                    "must be a positive number of metres, got {}",
                    self.resolution
                ),
            );
        }
        if !(self.size.is_finite() && self.size >= 2.0 * self.resolution) {
            return bad(
                "size",
                format!(
                    "must be at least two cells ({} m), got {}",
                    2.0 * self.resolution,
                    self.size
                ),
            );
        }
        if (self.size / self.resolution).round() > 4096.0 {
            return bad(
                "size",
                format!(
                    "{} m at {} m gives more than 4096 cells a side",
                    self.size, self.resolution
                ),
            );
        }
        if !(self.obstacle_min_z.is_finite()
            && self.obstacle_max_z.is_finite()
            && self.obstacle_min_z < self.obstacle_max_z)
        {
            return bad(
                "obstacle_min_z",
                format!(
                    "the obstacle band [{}, {}] must be finite with min < max",
                    self.obstacle_min_z, self.obstacle_max_z
                ),
            );
        }
        if !(self.hit_log_odds.is_finite() && self.hit_log_odds > 0.0) {
            return bad(
                "hit_log_odds",
                format!("must be positive, got {}", self.hit_log_odds),
            );
        }
        if !(self.miss_log_odds.is_finite() && self.miss_log_odds < 0.0) {
            return bad(
                "miss_log_odds",
                format!("must be negative, got {}", self.miss_log_odds),
            );
        }
        if !(self.min_log_odds.is_finite()
            && self.max_log_odds.is_finite()
            && self.min_log_odds < 0.0
            && self.max_log_odds > 0.0)
        {
            return bad(
                "min_log_odds",
                format!(
                    "clamps must satisfy min < 0 < max, got [{}, {}]",
                    self.min_log_odds, self.max_log_odds
                ),
            );
        }
        if !(self.occupied_threshold > 0.5 && self.occupied_threshold < 1.0) {
            return bad(
                "occupied_threshold",
                format!(
                    "must be a probability in (0.5, 1), got {}",
                    self.occupied_threshold
                ),
            );
        }
        if logit(self.occupied_threshold) > self.max_log_odds {
            return bad(
                "occupied_threshold",
                format!(
                    "{} can never be reached with max_log_odds {}",
                    self.occupied_threshold, self.max_log_odds
                ),
            );
        }
        if self.decay_half_life.is_nan() || self.decay_half_life <= 0.0 {
            return bad(
                "decay_half_life",
                format!(
                    "must be positive seconds (use a huge value for no decay), got {}",
                    self.decay_half_life
                ),
            );
        }
        if !(self.lookahead_m.is_finite() && self.lookahead_m >= 0.0) {
            return bad(
                "lookahead_m",
                format!(
                    "must be zero or a positive number of metres, got {}",
                    self.lookahead_m
                ),
            );
        }
        if !(self.hold_radius_m.is_finite() && self.hold_radius_m >= 0.0) {
            return bad(
                "hold_radius_m",
                format!(
                    "must be zero or a positive number of metres, got {}",
                    self.hold_radius_m
                ),
            );
        }
        if !(self.forget_log_odds.is_finite() && self.forget_log_odds >= 0.0) {
            return bad(
                "forget_log_odds",
                format!("must be zero or positive, got {}", self.forget_log_odds),
            );
        }
        if !(self.depth_max_range.is_finite() && self.depth_max_range > 0.0) {
            return bad(
                "depth_max_range",
                format!("must be positive metres, got {}", self.depth_max_range),
            );
        }
        if let Some(r) = self.ir_clearing_range
            && !(r.is_finite() && r >= 0.0)
        {
            return bad(
                "ir_clearing_range",
                format!("must be zero or positive metres, got {r}"),
            );
        }
        if let Some(r) = self.ir_occupied_clearing_m
            && !(r.is_finite() && r >= 0.0)
        {
            return bad(
                "ir_occupied_clearing_m",
                format!("must be zero or positive metres, got {r}"),
            );
        }
        if !(self.ir_hit_depth_m.is_finite() && self.ir_hit_depth_m >= 0.0) {
            return bad(
                "ir_hit_depth_m",
                format!(
                    "must be zero or positive metres, got {}",
                    self.ir_hit_depth_m
                ),
            );
        }
        Ok(())
    }

    /// Cells along each side of the window.
    pub fn cells_per_side(&self) -> u32 {
        ((self.size / self.resolution).round() as u32).max(2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_window_moves_toward_the_goal_by_the_lookahead_keeping_room_around_the_chair() {
        let p = OccupancyParams::default();
        let chair = Vec2::new(1.0, 2.0);
        assert_eq!(p.window_center(chair, None), chair);
        assert_eq!(p.lookahead_m, 0.0, "off by default");
        assert_eq!(p.window_center(chair, Some(Vec2::new(5.0, 2.0))), chair);
        let p = OccupancyParams {
            lookahead_m: 1.5,
            ..p
        };
        // A goal 4 m along +x: the window's centre 1.5 m toward it.
        let c = p.window_center(chair, Some(Vec2::new(5.0, 2.0)));
        assert!((c - Vec2::new(2.5, 2.0)).length() < 1e-5, "{c}");
        // No farther than the goal.
        let c = p.window_center(chair, Some(Vec2::new(1.0, 2.5)));
        assert!((c - Vec2::new(1.0, 2.5)).length() < 1e-5, "{c}");
        // A larger lookahead is held to half the window less the room kept.
        let far = OccupancyParams {
            lookahead_m: 10.0,
            ..p
        };
        let c = far.window_center(chair, Some(Vec2::new(11.0, 2.0)));
        let most = 0.5 * p.size - KEEP_AROUND_CHAIR_M;
        assert!((c.x - (1.0 + most)).abs() < 1e-5, "{c}");
        // 0 centres the window on the chair; a NaN goal is no goal.
        let off = OccupancyParams {
            lookahead_m: 0.0,
            ..p
        };
        assert_eq!(off.window_center(chair, Some(Vec2::new(5.0, 2.0))), chair);
        assert_eq!(p.window_center(chair, Some(Vec2::NAN)), chair);
        // Validated.
        for bad in [-1.0, f32::NAN, f32::INFINITY] {
            let q = OccupancyParams {
                lookahead_m: bad,
                ..p
            };
            let e = q.validate().unwrap_err();
            assert!(format!("{e:?}").contains("lookahead_m"), "{e:?}");
        }
    }
}
