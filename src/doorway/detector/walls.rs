//! Step 2, the walls: the wall-band points on a floor-plan grid, a Hough transform over the
//! occupied cells, each peak refined by weighted total least squares and removed, repeated.

use glam::Vec2;

use super::DetectorParams;
use super::frame::Frame;
use super::params::{MIN_GRID_CELL_M, MIN_HOUGH_ANGLE_STEP_DEG, MIN_HOUGH_RHO_STEP_M, tolerance};
use super::result::WallLine;
use crate::pointcloud::PointCloud;

/// Fewest grid cells a line fit needs.
const MIN_LINE_CELLS: usize = 3;

/// Finds the dominant vertical planes: wall-band points on a floor-plan grid, a Hough
/// transform over the occupied cells, weighted TLS refinement, removal, repeat.
pub(super) fn find_walls(
    cloud: &PointCloud,
    depth: &[f32],
    frame: &Frame,
    params: &DetectorParams,
) -> Vec<WallLine> {
    let (w, h) = (cloud.width as usize, cloud.height as usize);
    let s = params.wall_stride.max(1) as usize;
    let cell = params.grid_cell_m.max(MIN_GRID_CELL_M);
    let o = frame.origin;
    // Grid around the camera, out to the maximum range.
    let reach = frame.reach();
    let nx = ((2.0 * reach / cell).ceil() as usize).max(1);
    let ny = nx;
    let x0 = o.x - reach;
    let y0 = o.y - reach;
    let mut grid = vec![0u32; nx * ny];
    let mut occupied: Vec<u32> = Vec::new();
    for v in (0..h).step_by(s) {
        let rv = frame.row[v];
        for u in frame.columns(s) {
            let t = depth[v * w + u];
            if !t.is_finite() {
                continue;
            }
            let p = o + (rv + frame.col[u]) * t;
            if p.z < params.wall_band_min_m || p.z > params.wall_band_max_m {
                continue;
            }
            let (gx, gy) = ((p.x - x0) / cell, (p.y - y0) / cell);
            if gx < 0.0 || gy < 0.0 || gx >= nx as f32 || gy >= ny as f32 {
                continue;
            }
            let k = gy as usize * nx + gx as usize;
            if grid[k] == 0 {
                occupied.push(k as u32);
            }
            grid[k] += 1;
        }
    }
    if occupied.is_empty() {
        return Vec::new();
    }
    // Cell centres relative to the camera.
    let cells: Vec<(Vec2, u32)> = occupied
        .iter()
        .map(|&k| {
            let k = k as usize;
            let c = Vec2::new(
                x0 + ((k % nx) as f32 + 0.5) * cell,
                y0 + ((k / nx) as f32 + 0.5) * cell,
            ) - o.truncate();
            (c, grid[k])
        })
        .collect();
    let n_theta = ((180.0 / params.hough_angle_step_deg.max(MIN_HOUGH_ANGLE_STEP_DEG)).round()
        as usize)
        .max(1);
    let rho_step = params.hough_rho_step_m.max(MIN_HOUGH_RHO_STEP_M);
    let rho_max = reach * std::f32::consts::SQRT_2;
    let n_rho = ((2.0 * rho_max / rho_step).ceil() as usize).max(1);
    let trig: Vec<Vec2> = (0..n_theta)
        .map(|i| Vec2::from_angle(i as f32 * std::f32::consts::PI / n_theta as f32))
        .collect();
    let mut acc = vec![0i32; n_theta * n_rho];
    let vote = |acc: &mut [i32], c: Vec2, d: i32| {
        for (i, tr) in trig.iter().enumerate() {
            let r = ((c.dot(*tr) + rho_max) / rho_step) as usize;
            if r < n_rho {
                acc[i * n_rho + r] += d;
            }
        }
    };
    for (c, _) in &cells {
        vote(&mut acc, *c, 1);
    }
    let mut alive = vec![true; cells.len()];
    let min_votes = (params.min_wall_length_m / cell * params.hough_votes_per_cell)
        .max(params.min_hough_votes) as i32;
    let mut walls: Vec<WallLine> = Vec::new();
    for _ in 0..params.max_walls.max(1) * 2 {
        if walls.len() >= params.max_walls {
            break;
        }
        let (best, &votes) = match acc.iter().enumerate().max_by_key(|(_, v)| **v) {
            Some(x) => x,
            None => break,
        };
        if votes < min_votes {
            break;
        }
        let (ti, ri) = (best / n_rho, best % n_rho);
        let mut n = trig[ti];
        let mut rho = (ri as f32 + 0.5) * rho_step - rho_max;
        // Refine: weighted total least squares on the cells near the line.
        let mut members: Vec<usize> = Vec::new();
        for pass in 0..params.wall_refine_passes {
            members.clear();
            let (mut sw, mut sx, mut sy) = (0.0f64, 0.0f64, 0.0f64);
            for (j, (c, cnt)) in cells.iter().enumerate() {
                if !alive[j] {
                    continue;
                }
                let dist = c.length();
                let band = if pass == 0 {
                    rho_step.max(tolerance(params, dist))
                } else {
                    tolerance(params, dist).max(cell)
                };
                if (c.dot(n) - rho).abs() <= band {
                    members.push(j);
                    let wgt = *cnt as f64;
                    sw += wgt;
                    sx += wgt * c.x as f64;
                    sy += wgt * c.y as f64;
                }
            }
            if members.len() < MIN_LINE_CELLS || sw <= 0.0 {
                break;
            }
            let (mx, my) = (sx / sw, sy / sw);
            let (mut cxx, mut cxy, mut cyy) = (0.0f64, 0.0f64, 0.0f64);
            for &j in &members {
                let (c, cnt) = cells[j];
                let (dx, dy) = (c.x as f64 - mx, c.y as f64 - my);
                let wgt = cnt as f64;
                cxx += wgt * dx * dx;
                cxy += wgt * dx * dy;
                cyy += wgt * dy * dy;
            }
            // The normal is the eigenvector of the smaller eigenvalue.
            let angle = 0.5 * (2.0 * cxy).atan2(cxx - cyy); // Direction of the line.
            let dir = Vec2::new(angle.cos() as f32, angle.sin() as f32);
            let mut nn = dir.perp();
            if nn.dot(n) < 0.0 {
                nn = -nn;
            }
            n = nn;
            rho = n.dot(Vec2::new(mx as f32, my as f32));
        }
        // Remove the wall's cells (a generous band) from the accumulator.
        let mut removed = 0usize;
        for (j, (c, _)) in cells.iter().enumerate() {
            if alive[j]
                && (c.dot(n) - rho).abs() <= tolerance(params, c.length()).max(2.0 * cell) + cell
            {
                alive[j] = false;
                vote(&mut acc, *c, -1);
                removed += 1;
            }
        }
        if removed == 0 {
            // Nothing left near the peak: clear it to make progress.
            acc[best] = 0;
            continue;
        }
        if members.len() < MIN_LINE_CELLS {
            continue;
        }
        // Orient the normal away from the camera (the camera is at the origin here).
        if rho < 0.0 {
            n = -n;
            rho = -rho;
        }
        if rho < params.min_wall_distance_m {
            continue; // A plane through the camera is not a wall it looks at.
        }
        let line = WallLine {
            normal: n,
            rho: rho + n.dot(o.truncate()),
            length_m: members.len() as f32 * cell,
        };
        if !walls.iter().any(|x| {
            x.normal.dot(line.normal) > params.wall_merge_cos
                && (x.rho - line.rho).abs() < params.wall_merge_rho_m
        }) {
            walls.push(line);
        }
    }
    walls
}
