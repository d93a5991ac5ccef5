//! The sensor features d_l, d_f, d_r of Sec. III-A and Fig. 1(a).
//!
//! "The space surrounding the robot is divided into three regions defined by extending
//! the distance to the front, left and right boundaries of the robot. A sensor feature is
//! defined as the Euclidean distance from the robot to the closest occupied grid cell in
//! a particular region." In the chair frame (x forward, y left, footprint half extents
//! `(L/2, W/2)`):
//!
//! - **front** region: `x > L/2` and `|y| ≤ W/2` — the footprint's width swept forward;
//! - **left** region: `y > W/2` and `|x| ≤ L/2` — the footprint's length swept left;
//! - **right** region: `y < −W/2` and `|x| ≤ L/2` — the length swept right.
//!
//! Distances are measured from the chair's **footprint boundary** (so a wall touching the
//! front bumper gives `d_f = 0`), to the **centre** of each occupied cell (unbiased to
//! within half a cell). Inside a swept region the Euclidean distance to the rectangle is
//! exactly the perpendicular distance to the edge it was swept from. A region with no
//! occupied cell, or one farther than `max_distance`, gives `max_distance`: the features
//! are never infinite or NaN, as the GMM needs. Only the grid is searched, so what lies
//! beyond the rolling window (3 m from the chair's centre by default: 2.5 m ahead of the
//! front edge, 2.7 m beside the sides) is not seen, as on the real chair.
//!
//! ```
//! use blendchair::chair::ChairParams;
//! use blendchair::geom::Pose2;
//! use blendchair::perception::features::{FeatureParams, compute};
//! use blendchair::perception::occupancy::{OccupancyGrid, OccupancyParams};
//! use glam::Vec2;
//! let g = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
//! let f = compute(&g, Pose2::default(), &ChairParams::default(), &FeatureParams::default());
//! assert_eq!((f.d_l, f.d_f, f.d_r), (3.0, 3.0, 3.0));
//! ```

use serde::{Deserialize, Serialize};

use super::occupancy::OccupancyGrid;
use crate::chair::ChairParams;
use crate::geom::Pose2;

/// Parameters of the features.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct FeatureParams {
    /// Cap on every feature, metres: what a region with nothing in it (or nothing nearer)
    /// reports. 3.0 m is half the 6 m rolling window, about what the grid can see to the
    /// sides.
    pub max_distance: f32,
}

impl Default for FeatureParams {
    fn default() -> Self {
        Self { max_distance: 3.0 }
    }
}

/// The three distances, metres, each in `[0, max_distance]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Features {
    /// Distance to the closest occupied cell in the left region.
    pub d_l: f32,
    /// Distance to the closest occupied cell in the front region.
    pub d_f: f32,
    /// Distance to the closest occupied cell in the right region.
    pub d_r: f32,
}

impl Features {
    /// The features as an array in the paper's order `[d_l, d_f, d_r]`.
    pub fn to_array(&self) -> [f32; 3] {
        [self.d_l, self.d_f, self.d_r]
    }
}

/// The distance cap (0 for a non-finite or non-positive one) and every feature at it.
fn at_cap(params: &FeatureParams) -> (f32, Features) {
    let cap = if params.max_distance.is_finite() && params.max_distance > 0.0 {
        params.max_distance
    } else {
        0.0
    };
    let f = Features {
        d_l: cap,
        d_f: cap,
        d_r: cap,
    };
    (cap, f)
}

/// Computes the features for a chair at `pose` on the grid. A non-finite pose, or a
/// non-finite or negative cap, gives every feature at the cap (or 0 for a bad cap).
pub fn compute(
    grid: &OccupancyGrid,
    pose: Pose2,
    chair: &ChairParams,
    params: &FeatureParams,
) -> Features {
    let (cap, mut f) = at_cap(params);
    if !pose.is_finite() {
        return f;
    }
    let h = chair.half_extents();
    let geom = grid.geometry();
    // Only cells within reach of a region matter: a box around the chair of radius
    // (circumscribed radius + cap), clipped to the window.
    let reach = chair.circumscribed_radius() + cap + geom.resolution;
    let lo = geom.global_cell(pose.position() - glam::Vec2::splat(reach));
    let hi = geom.global_cell(pose.position() + glam::Vec2::splat(reach));
    let (Some(lo), Some(hi)) = (lo, hi) else {
        return f;
    };
    let lo = (lo - geom.origin_cell).max(glam::IVec2::ZERO);
    let hi = (hi - geom.origin_cell).min(geom.size.as_ivec2() - 1);
    let (s, c) = pose.theta.sin_cos();
    let res = geom.resolution;
    let origin = geom.origin() + glam::Vec2::splat(0.5 * res);
    for iy in lo.y..=hi.y {
        let row = (iy as usize) * geom.size.x as usize;
        for ix in lo.x..=hi.x {
            if !grid.occupied_index(row + ix as usize) {
                continue;
            }
            let p = origin + glam::Vec2::new(ix as f32, iy as f32) * res - pose.position();
            // Into the chair frame.
            let x = c * p.x + s * p.y;
            let y = -s * p.x + c * p.y;
            add_point(&mut f, glam::Vec2::new(x, y), h);
        }
    }
    f
}

/// The features from obstacle points already in the chair frame (x forward, y left), with
/// the same regions and distances as [`compute`] but no grid: a real chair's laser scan or
/// height-filtered depth cloud (the `ros2 bridge`). Non-finite points are skipped.
pub fn compute_from_points(
    points: impl IntoIterator<Item = glam::Vec2>,
    chair: &ChairParams,
    params: &FeatureParams,
) -> Features {
    let (_, mut f) = at_cap(params);
    let h = chair.half_extents();
    for p in points {
        if p.is_finite() {
            add_point(&mut f, p, h);
        }
    }
    f
}

/// One occupied point `p` (chair frame) into the region it lies in, if any.
#[inline]
fn add_point(f: &mut Features, p: glam::Vec2, h: glam::Vec2) {
    let (x, y) = (p.x, p.y);
    if x > h.x && y.abs() <= h.y {
        f.d_f = f.d_f.min(x - h.x);
    } else if x.abs() <= h.x {
        if y > h.y {
            f.d_l = f.d_l.min(y - h.y);
        } else if y < -h.y {
            f.d_r = f.d_r.min(-y - h.y);
        }
    }
}
