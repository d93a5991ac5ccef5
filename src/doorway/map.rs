//! Doorways from the occupancy map (issue 13, item 3: wall and gap evidence "from the
//! occupancy map"): what the assistance falls back on when a look-around found no doorway
//! in the camera's frames.
//!
//! **Why.** The camera sees nothing nearer than its 0.8 m minimum range (1.15 m ahead of the
//! chair's centre) and nothing outside its 57° view, and the detector needs both jambs, with
//! wall beside each, in the frames it sums. A chair that stands a metre or two from a wide
//! door at an angle — its far jamb 70–110° off the heading, past what the ±60° look-around
//! brings into view — never has the door whole in a frame, while its side IR beams, swept
//! round by the look-around, map the wall on both sides of the opening. On issue 13's
//! seed-29 layouts (planner only) this was 7 of the 13 failures, 6 of them hallways: the
//! look-around ended "no doorway", the user drove on toward the door, and the next look, from
//! 0.9 m, was inside the camera's minimum range (`hallway-29-0122`, test
//! `monitor::a_door_the_camera_never_sees_whole_is_read_from_the_map_after_the_look_around`).
//!
//! **How** ([`find_in_grid`]), on the occupied cells within [`MapDoorwayParams::radius_m`]
//! of the chair:
//! 1. **Walls**: a Hough transform of the cells' centres (1° × one cell), its peaks with
//!    at least [`MapDoorwayParams::min_votes`] cells, each at least 5° or two cells from a
//!    stronger one; a wall's cells are those within [`MapDoorwayParams::line_tolerance_m`]
//!    of its line.
//! 2. **Gaps**: along the line, two consecutive wall cells whose facing edges are at least
//!    [`DetectorParams::min_door_width_m`] and at most [`DetectorParams::max_door_width_m`]
//!    apart, the width counted *conservatively*: a cell says only that something stands
//!    somewhere in it, so the opening is taken to be the distance between the cells' centres
//!    less their whole projected extent (one cell, up to √2 cells on a diagonal). A 0.78 m
//!    gap therefore never reads as a 0.81 m door, and the narrowest doors are left to the
//!    camera.
//! 3. **Wall beside each jamb**: a run of wall cells, no more than
//!    [`MapDoorwayParams::max_wall_step_m`] apart, at least [`MapDoorwayParams::min_wall_m`]
//!    long on each side.
//! 4. **An observed opening**: at least [`MapDoorwayParams::min_free_fraction`] of the line
//!    across the gap observed free (a stretch never observed is a wall not seen, not an
//!    opening), and the way through it observed: along the normal from the gap's centre to
//!    [`MapDoorwayParams::beyond_m`] past the face no occupied cell (a closed door's leaf
//!    set back in its wall stops it), and the floor there observed free — a ray went through.
//! 5. Of the doorways found within [`MapDoorwayParams::max_bearing_deg`] of the chair's
//!    heading, the one nearest it (the door the chair faces), then the nearest.
//!
//! The doorway's centre is on the face line the map shows, moved half the wall's thickness
//! along the normal where the jamb's reveal is mapped behind it (one cell at least), its
//! normal points away from the chair, its width is the conservative width above, and its
//! confidence is [`MAP_CONFIDENCE`]. The map knows no heights: what it reads as a wall may be
//! a low cabinet's face, so this is a fallback after the camera, never a replacement.

use glam::Vec2;
use serde::{Deserialize, Serialize};

use super::{DetectorParams, Doorway};
use crate::geom::{Pose2, wrap_angle};
use crate::perception::occupancy::{CellState, OccupancyGrid};

/// The confidence given to a doorway read from the map: below any the camera's detector
/// reports for a door it saw through (its weighted sum starts at the gap seen through).
pub const MAP_CONFIDENCE: f32 = 0.25;

/// Parameters of the map fallback. Each is a named, documented choice.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct MapDoorwayParams {
    /// Whether a look-around that found no doorway in the camera's frames searches the
    /// occupancy map before "no doorway". Off: the look-around ends as before.
    pub enabled: bool,
    /// How far from the chair's centre the map is searched, m (the side IR beams' 1.5 m
    /// reach from the chair's sides, plus its half-length, and a little: what the IR map
    /// round a chair turning in place).
    pub radius_m: f32,
    /// Fewest wall cells on a line for it to be a wall (0.5 m of wall at 5 cm cells).
    pub min_votes: u32,
    /// A cell within this of a line is on it, m (a cell: a wall at an angle to the grid
    /// marks a staircase of cells whose centres lie up to 3.5 cm off its face).
    pub line_tolerance_m: f32,
    /// Wall beside each jamb: a run this long at least, m.
    pub min_wall_m: f32,
    /// Consecutive cells of a wall's run are at most this far apart along it, m (a cell's
    /// diagonal, and a missing cell).
    pub max_wall_step_m: f32,
    /// Least fraction of the line across the gap observed free.
    pub min_free_fraction: f32,
    /// How far past the face the way through is checked, m.
    pub beyond_m: f32,
    /// Thickest wall whose reveal is followed behind a jamb for the centre line, m (the
    /// generated layouts' thickest, 0.35 m).
    pub max_thickness_m: f32,
    /// Only a doorway whose centre lies within this of the chair's heading, degrees: what the
    /// look-around could turn the camera to (±60° and half the 57° view, 88.5°). A door behind
    /// the chair — one the user has just driven through alone — is not the one it faces, and
    /// its goal, past it away from the chair, would lead back.
    pub max_bearing_deg: f32,
}

impl Default for MapDoorwayParams {
    fn default() -> Self {
        Self {
            enabled: true,
            radius_m: 2.5,
            min_votes: 10,
            line_tolerance_m: 0.05,
            min_wall_m: 0.2,
            max_wall_step_m: 0.12,
            min_free_fraction: 0.6,
            beyond_m: 0.5,
            max_thickness_m: 0.35,
            max_bearing_deg: 90.0,
        }
    }
}

/// Hough angle step, degrees.
const ANGLE_STEP_DEG: f32 = 1.0;
/// Two peaks closer than this in angle (and [`PEAK_RHO_CELLS`] in offset) are one wall.
const PEAK_ANGLE_DEG: i32 = 5;
/// …in offset, cells.
const PEAK_RHO_CELLS: i32 = 2;
/// At most this many walls are examined.
const MAX_WALLS: usize = 12;

/// A doorway read from `grid` around a chair at `pose` (world frame), if any (see the module
/// documentation); `None` when nothing qualifies or the fallback is disabled.
pub fn find_in_grid(
    grid: &OccupancyGrid,
    pose: Pose2,
    params: &MapDoorwayParams,
    detector: &DetectorParams,
) -> Option<Doorway> {
    if !params.enabled || !pose.is_finite() {
        return None;
    }
    let res = grid.geometry().resolution;
    let c = pose.position();
    let r2 = params.radius_m * params.radius_m;
    let cells: Vec<Vec2> = grid
        .occupied_points()
        .map(|p| p - c)
        .filter(|p| p.length_squared() <= r2)
        .collect();
    if cells.len() < params.min_votes as usize {
        return None;
    }
    let n_theta = (180.0 / ANGLE_STEP_DEG).round() as usize;
    let n_rho = (2.0 * params.radius_m / res).ceil() as usize + 1;
    let dirs: Vec<Vec2> = (0..n_theta)
        .map(|k| Vec2::from_angle((k as f32 * ANGLE_STEP_DEG).to_radians()))
        .collect();
    let rho_bin = |rho: f32| ((rho + params.radius_m) / res).round() as i64;
    let mut votes = vec![0u32; n_theta * n_rho];
    for p in &cells {
        for (k, n) in dirs.iter().enumerate() {
            let b = rho_bin(p.dot(*n));
            if (0..n_rho as i64).contains(&b) {
                votes[k * n_rho + b as usize] += 1;
            }
        }
    }
    // Peaks, strongest first (ties by index, so the order is deterministic).
    let mut order: Vec<usize> = (0..votes.len())
        .filter(|&i| votes[i] >= params.min_votes)
        .collect();
    order.sort_by(|&a, &b| votes[b].cmp(&votes[a]).then(a.cmp(&b)));
    let mut peaks: Vec<(usize, usize)> = Vec::new();
    for i in order {
        let (k, b) = (i / n_rho, i % n_rho);
        let near = peaks.iter().any(|&(pk, pb)| {
            let dk = (k as i32 - pk as i32).rem_euclid(n_theta as i32);
            let dk = dk.min(n_theta as i32 - dk);
            dk <= PEAK_ANGLE_DEG && (b as i32 - pb as i32).abs() <= PEAK_RHO_CELLS
        });
        if !near {
            peaks.push((k, b));
            if peaks.len() >= MAX_WALLS {
                break;
            }
        }
    }
    let mut found: Vec<(f32, f32, Doorway)> = Vec::new();
    for (k, b) in peaks {
        let n = dirs[k];
        let rho = b as f32 * res - params.radius_m;
        found.extend(
            gaps_on_line(grid, pose, n, rho, &cells, params, detector)
                .into_iter()
                .map(|d| {
                    let bearing = wrap_angle((d.center - c).to_angle() - pose.theta).abs();
                    (bearing, d.center.distance(c), d)
                }),
        );
    }
    let widest = params.max_bearing_deg.to_radians();
    found
        .into_iter()
        .filter(|f| f.0 <= widest)
        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)))
        .map(|(_, _, d)| d)
}

/// The doorways in the gaps of one wall line `p · n = rho` (chair-relative `cells`).
fn gaps_on_line(
    grid: &OccupancyGrid,
    pose: Pose2,
    n: Vec2,
    rho: f32,
    cells: &[Vec2],
    params: &MapDoorwayParams,
    detector: &DetectorParams,
) -> Vec<Doorway> {
    let c = pose.position();
    let res = grid.geometry().resolution;
    // A line through the chair is no wall it faces; otherwise the normal away from the chair
    // (at the origin of `cells`).
    if rho.abs() < res {
        return Vec::new();
    }
    let away = if rho >= 0.0 { n } else { -n };
    let t = n.perp();
    let mut along: Vec<f32> = cells
        .iter()
        .filter(|p| (p.dot(n) - rho).abs() <= params.line_tolerance_m)
        .map(|p| p.dot(t))
        .collect();
    along.sort_by(f32::total_cmp);
    // A cell's extent projected on the line (both of a gap's cells together: one each side).
    let extent = res * (t.x.abs() + t.y.abs());
    let run = |from: usize, step: isize| -> f32 {
        // Length of the run of wall cells from `along[from]` away from the gap.
        let mut i = from as isize;
        loop {
            let j = i + step;
            if j < 0 || j as usize >= along.len() {
                break;
            }
            if (along[j as usize] - along[i as usize]).abs() > params.max_wall_step_m {
                break;
            }
            i = j;
        }
        (along[i as usize] - along[from]).abs()
    };
    let state = |q: Vec2| grid.state_at(q + c);
    let mut out = Vec::new();
    for i in 0..along.len().saturating_sub(1) {
        let (a, b) = (along[i], along[i + 1]);
        let width = b - a - extent;
        if !(width >= detector.min_door_width_m && width <= detector.max_door_width_m) {
            continue;
        }
        if run(i, -1) < params.min_wall_m || run(i + 1, 1) < params.min_wall_m {
            continue;
        }
        // The line across the opening (between the wall cells' edges), observed free.
        let (lo, hi) = (a + 0.5 * extent, b - 0.5 * extent);
        let samples = ((hi - lo) / (0.5 * res)).ceil().max(1.0) as usize;
        let mut free = 0;
        let mut blocked = false;
        for s in 1..samples {
            let q = n * rho + t * (lo + (hi - lo) * s as f32 / samples as f32);
            match state(q) {
                Some(CellState::Free) => free += 1,
                Some(CellState::Occupied) => blocked = true,
                _ => {}
            }
        }
        if blocked || (free as f32) < params.min_free_fraction * (samples - 1).max(1) as f32 {
            continue;
        }
        let face_mid = n * rho + t * (0.5 * (a + b));
        // The way through: nothing occupied along the normal, the floor past it seen free.
        let steps = (params.beyond_m / (0.5 * res)).ceil() as usize;
        let mut through = true;
        for s in 1..=steps {
            if state(face_mid + away * (s as f32 * 0.5 * res)) == Some(CellState::Occupied) {
                through = false;
                break;
            }
        }
        if !through || state(face_mid + away * params.beyond_m) != Some(CellState::Free) {
            continue;
        }
        // Half the wall's thickness: the jamb's reveal mapped behind the face.
        let reveal = |s: f32| -> f32 {
            let mut depth = 0.0;
            let mut d = res;
            while d <= params.max_thickness_m + 1e-4 {
                if state(n * rho + t * s + away * d) == Some(CellState::Occupied) {
                    depth = d;
                }
                d += 0.5 * res;
            }
            depth
        };
        let thickness = reveal(a).max(reveal(b)).max(res);
        let center = face_mid + away * (0.5 * thickness) + c;
        out.push(Doorway {
            center,
            normal: away,
            width,
            confidence: MAP_CONFIDENCE,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::occupancy::OccupancyParams;
    use glam::Vec3;

    /// A grid seen from the origin: a wall's face along y = `y` (x from −2 to 2, a 0.25 m
    /// thick wall behind it) with an opening from `x0` to `x1`; with `seen_through`, floor
    /// points 0.9 m past the face through the opening clear the way there; `leaf` puts a
    /// solid across the opening `leaf` metres behind the face.
    fn grid(y: f32, x0: f32, x1: f32, seen_through: bool, leaf: Option<f32>) -> OccupancyGrid {
        let mut g = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
        let mut points = Vec::new();
        let mut x = -2.0;
        while x <= 2.0 {
            if x < x0 || x > x1 {
                points.push(Vec3::new(x, y + 0.01, 0.5));
            } else if let Some(d) = leaf {
                points.push(Vec3::new(x, y + d, 0.5));
            } else if seen_through {
                points.push(Vec3::new(x, y + 0.9, 0.0));
            }
            x += 0.01;
        }
        // The jambs' reveals, seen through the opening.
        for k in 0..25 {
            let d = 0.01 * k as f32;
            points.push(Vec3::new(x0 - 0.005, y + d, 0.5));
            points.push(Vec3::new(x1 + 0.005, y + d, 0.5));
        }
        // Several scans, so the evidence passes the occupied threshold.
        for _ in 0..4 {
            g.integrate_depth(Vec2::ZERO, &points);
        }
        g
    }

    fn find(g: &OccupancyGrid) -> Option<Doorway> {
        find_in_grid(
            g,
            Pose2::new(0.0, 0.0, std::f32::consts::FRAC_PI_2),
            &MapDoorwayParams::default(),
            &DetectorParams::default(),
        )
    }

    #[test]
    fn a_door_seen_through_in_a_mapped_wall_is_found_with_a_conservative_width() {
        let g = grid(1.5, -0.2, 0.8, true, None);
        let d = find(&g).expect("a 1.0 m opening in a mapped wall");
        assert!((d.center.x - 0.3).abs() < 0.05, "{d:?}");
        // On the face line, plus half the mapped reveal: inside the wall.
        assert!(d.center.y > 1.5 && d.center.y < 1.5 + 0.2, "{d:?}");
        assert!(d.normal.distance(Vec2::Y) < 1e-3, "{d:?}");
        // Never wider than the opening: at most a cell under it.
        assert!(d.width <= 1.0 && d.width >= 0.9, "{d:?}");
        assert_eq!(d.confidence, MAP_CONFIDENCE);
        // Off, nothing.
        let off = MapDoorwayParams {
            enabled: false,
            ..MapDoorwayParams::default()
        };
        let pose = Pose2::new(0.0, 0.0, 0.0);
        assert!(find_in_grid(&g, pose, &off, &DetectorParams::default()).is_none());
        // Behind the chair (facing −y), it is not the door the chair faces.
        let behind = Pose2::new(0.0, 0.0, -std::f32::consts::FRAC_PI_2);
        let params = MapDoorwayParams::default();
        assert!(find_in_grid(&g, behind, &params, &DetectorParams::default()).is_none());
        // Beside it (facing +x: the door 79° to the left), still within the look's reach.
        let beside = Pose2::new(0.0, 0.0, 0.0);
        assert!(find_in_grid(&g, beside, &params, &DetectorParams::default()).is_some());
    }

    #[test]
    fn a_gap_narrower_than_a_door_never_reads_as_one() {
        // 0.78 m: the negatives' widest gap. Its cells' centres lie up to a cell further
        // apart than its edges; the width counted between the cells' edges stays under 0.81.
        for x0 in [-0.2, -0.185, -0.17, -0.155] {
            let g = grid(1.5, x0, x0 + 0.78, true, None);
            assert!(find(&g).is_none(), "x0 = {x0}: {:?}", find(&g));
        }
    }

    #[test]
    fn an_opening_never_observed_or_blocked_behind_is_no_door() {
        // Nothing seen through the opening: its cells are unknown, a wall not seen.
        assert!(find(&grid(1.5, -0.2, 0.8, false, None)).is_none());
        // A closed door's leaf set back 0.15 m in its wall: the way through is blocked.
        assert!(find(&grid(1.5, -0.2, 0.8, false, Some(0.15))).is_none());
    }
}
