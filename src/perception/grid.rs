//! The geometry shared by the occupancy grid, the costmap and the planner's fields: a
//! square-celled, world-aligned window onto one global integer lattice.
//!
//! Cell `(i, j)` of the *global* lattice covers `[i·r, (i+1)·r) × [j·r, (j+1)·r)` for
//! resolution `r`. A window stores `size.x × size.y` cells starting at the global cell
//! `origin_cell`; moving the window moves `origin_cell` by whole cells, so cell edges never
//! drift and a wall is always rasterized into the same cells wherever the chair is.

use glam::{IVec2, UVec2, Vec2};

/// A window of cells on the global lattice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridGeometry {
    /// Global index of the window's cell `(0, 0)` (its lower-left, south-west, cell).
    pub origin_cell: IVec2,
    /// Number of cells along x (columns) and y (rows).
    pub size: UVec2,
    /// Side of a cell, metres.
    pub resolution: f32,
}

impl GridGeometry {
    /// A window of `size` cells at `resolution` whose centre is as close to `center` as
    /// whole cells allow.
    pub fn centered(center: Vec2, size: UVec2, resolution: f32) -> Self {
        let mut g = Self {
            origin_cell: IVec2::ZERO,
            size,
            resolution,
        };
        g.origin_cell = g.origin_for_center(center);
        g
    }

    /// The `origin_cell` that centres this window on `center` (snapped to whole cells).
    pub fn origin_for_center(&self, center: Vec2) -> IVec2 {
        let c = if center.is_finite() {
            (center / self.resolution).floor()
        } else {
            Vec2::ZERO
        };
        IVec2::new(c.x as i32, c.y as i32) - (self.size / 2).as_ivec2()
    }

    /// World position of the window's lower-left corner.
    pub fn origin(&self) -> Vec2 {
        self.origin_cell.as_vec2() * self.resolution
    }

    /// World position of the window's upper-right corner.
    pub fn max_corner(&self) -> Vec2 {
        (self.origin_cell + self.size.as_ivec2()).as_vec2() * self.resolution
    }

    /// World position of the window's centre.
    pub fn center(&self) -> Vec2 {
        (self.origin() + self.max_corner()) * 0.5
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        (self.size.x * self.size.y) as usize
    }

    /// Whether the window has no cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The global lattice cell containing a world point (not limited to the window).
    /// Non-finite points map to `None`.
    pub fn global_cell(&self, p: Vec2) -> Option<IVec2> {
        let c = p / self.resolution;
        // Also false for NaN.
        if !(c.x.abs() < 1.0e9 && c.y.abs() < 1.0e9) {
            return None;
        }
        Some(IVec2::new(floor_i32(c.x), floor_i32(c.y)))
    }

    /// The window cell containing a world point, or `None` off the window (or non-finite).
    pub fn cell_of(&self, p: Vec2) -> Option<UVec2> {
        let local = self.global_cell(p)? - self.origin_cell;
        self.local(local)
    }

    /// A window-relative signed index as a cell, if it lies inside the window.
    pub fn local(&self, c: IVec2) -> Option<UVec2> {
        if c.x >= 0 && c.y >= 0 && (c.x as u32) < self.size.x && (c.y as u32) < self.size.y {
            Some(c.as_uvec2())
        } else {
            None
        }
    }

    /// Whether a world point lies inside the window.
    pub fn contains(&self, p: Vec2) -> bool {
        self.cell_of(p).is_some()
    }

    /// World position of a cell's centre.
    pub fn cell_center(&self, c: UVec2) -> Vec2 {
        ((self.origin_cell + c.as_ivec2()).as_vec2() + Vec2::splat(0.5)) * self.resolution
    }

    /// Row-major storage index of a cell (rows run along x; row 0 is the southern row).
    pub fn index(&self, c: UVec2) -> usize {
        (c.y * self.size.x + c.x) as usize
    }

    /// The cell at a storage index.
    pub fn cell(&self, index: usize) -> UVec2 {
        let i = index as u32;
        UVec2::new(i % self.size.x, i / self.size.x)
    }

    /// A world point in continuous window cell units (cell `(i, j)` spans `[i, i+1)`).
    pub fn to_cell_units(&self, p: Vec2) -> Vec2 {
        p / self.resolution - self.origin_cell.as_vec2()
    }
}

/// `x.floor() as i32` without a libm call (for |x| < 2³¹; hot in rasterization).
#[inline]
pub fn floor_i32(x: f32) -> i32 {
    let i = x as i32;
    i - ((x < i as f32) as i32)
}

/// Calls `visit(index)` for every window cell the segment `a → b` passes through, in
/// order, using the exact grid traversal of Amanatides and Woo (1987). The segment is
/// clipped to the window first. When `include_last` is false the cell containing `b` is
/// not visited (a ray clears space *before* its hit); if `b` lies off the window, the last
/// visited cell is the one at the window's edge and it *is* visited.
pub fn traverse_segment(
    geom: &GridGeometry,
    a: Vec2,
    b: Vec2,
    include_last: bool,
    mut visit: impl FnMut(usize),
) {
    if !(a.is_finite() && b.is_finite()) || geom.is_empty() {
        return;
    }
    let w = geom.size.x as f32;
    let h = geom.size.y as f32;
    let ua = geom.to_cell_units(a);
    let ub = geom.to_cell_units(b);
    // Liang–Barsky clipping against [0, w] × [0, h].
    let d = ub - ua;
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for (p, q) in [(-d.x, ua.x), (d.x, w - ua.x), (-d.y, ua.y), (d.y, h - ua.y)] {
        if p == 0.0 {
            if q < 0.0 {
                return;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return;
    }
    let end_clipped = t1 < 1.0;
    let include_last = include_last || end_clipped;
    let eps = 1e-4;
    let s = (ua + d * t0).clamp(Vec2::ZERO, Vec2::new(w - eps, h - eps));
    let e = (ua + d * t1).clamp(Vec2::ZERO, Vec2::new(w - eps, h - eps));
    let (mut ix, mut iy) = (s.x.floor() as i32, s.y.floor() as i32);
    let (ex, ey) = (e.x.floor() as i32, e.y.floor() as i32);
    let dd = e - s;
    let step_x = if dd.x > 0.0 { 1 } else { -1 };
    let step_y = if dd.y > 0.0 { 1 } else { -1 };
    let t_delta_x = if dd.x != 0.0 {
        1.0 / dd.x.abs()
    } else {
        f32::INFINITY
    };
    let t_delta_y = if dd.y != 0.0 {
        1.0 / dd.y.abs()
    } else {
        f32::INFINITY
    };
    let mut t_max_x = if dd.x > 0.0 {
        (ix as f32 + 1.0 - s.x) / dd.x
    } else if dd.x < 0.0 {
        (s.x - ix as f32) / -dd.x
    } else {
        f32::INFINITY
    };
    let mut t_max_y = if dd.y > 0.0 {
        (iy as f32 + 1.0 - s.y) / dd.y
    } else if dd.y < 0.0 {
        (s.y - iy as f32) / -dd.y
    } else {
        f32::INFINITY
    };
    let n = (ex - ix).unsigned_abs() + (ey - iy).unsigned_abs();
    let width = geom.size.x as i32;
    for _ in 0..=n {
        let at_end = ix == ex && iy == ey;
        if (!at_end || include_last) && ix >= 0 && iy >= 0 && ix < width && iy < geom.size.y as i32
        {
            visit((iy * width + ix) as usize);
        }
        if at_end {
            break;
        }
        if t_max_x < t_max_y {
            ix += step_x;
            t_max_x += t_delta_x;
        } else {
            iy += step_y;
            t_max_y += t_delta_y;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_round_trip_and_stay_on_the_lattice() {
        let g = GridGeometry::centered(Vec2::new(1.23, -0.51), UVec2::new(120, 120), 0.05);
        assert_eq!(g.origin_cell, IVec2::new(24 - 60, -11 - 60));
        let c = g.cell_of(Vec2::new(1.23, -0.51)).unwrap();
        assert_eq!(c, UVec2::new(60, 60));
        let p = g.cell_center(c);
        assert!((p - Vec2::new(1.225, -0.525)).length() < 1e-5);
        assert_eq!(g.cell(g.index(c)), c);
        assert!(g.cell_of(Vec2::new(100.0, 0.0)).is_none());
        assert!(g.cell_of(Vec2::new(f32::NAN, 0.0)).is_none());
    }

    #[test]
    fn traversal_visits_a_connected_run_and_skips_the_last_cell() {
        let g = GridGeometry {
            origin_cell: IVec2::ZERO,
            size: UVec2::new(10, 10),
            resolution: 1.0,
        };
        let mut v = Vec::new();
        traverse_segment(&g, Vec2::new(0.5, 0.5), Vec2::new(5.5, 0.5), false, |i| {
            v.push(i)
        });
        assert_eq!(v, vec![0, 1, 2, 3, 4]);
        v.clear();
        traverse_segment(&g, Vec2::new(0.5, 0.5), Vec2::new(3.5, 2.5), true, |i| {
            v.push(i)
        });
        assert_eq!(*v.last().unwrap(), 23);
        // Each step moves to a 4-neighbour.
        for w in v.windows(2) {
            let (a, b) = (g.cell(w[0]).as_ivec2(), g.cell(w[1]).as_ivec2());
            assert_eq!((a - b).abs().element_sum(), 1);
        }
        // A segment leaving the window is clipped and visits the edge cell.
        v.clear();
        traverse_segment(&g, Vec2::new(8.5, 0.5), Vec2::new(20.0, 0.5), false, |i| {
            v.push(i)
        });
        assert_eq!(v, vec![8, 9]);
    }
}
