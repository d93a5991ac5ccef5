//! Dynamic-window rollouts: the footprint check against lethal cells and the forward
//! simulation of one sampled (v, ω) target under the chair's acceleration limits.
//!
//! **Footprint check.** The chair's rectangle (padded by `footprint_padding`) collides
//! when it overlaps any lethal cell's square — an exact rectangle-against-cells test,
//! not circles or the inscribed radius, so a 0.65 m chair fits a 0.86 m doorway exactly
//! as far as the grid allows. It is done row by row: for each cell row the rectangle
//! covers, the x-range of the rectangle inside the row's strip is computed from its edges,
//! and a per-row "next lethal cell to the right" table answers whether a lethal cell lies
//! in that range in O(1). Poses farther from every lethal cell than the rectangle's
//! circumscribed radius (by the costmap's distance transform), or whose three covering
//! circles are each clear of lethal cells, skip the exact test.
//!
//! **Sub-cell detail (the planner's check).** A lethal cell whose grid cell recorded where
//! its hits fell ([`crate::perception::occupancy::OccupancyGrid::detail`], 4 × 4 sub-cells
//! of 1.25 cm) collides only when one of those sub-cells' squares overlaps the rectangle (an
//! exact separating-axis test of two boxes); a cell without detail is solid throughout, as
//! before. A wall at 45° to the grid marks a staircase of cells reaching up to 7 cm past
//! its face; the sub-cells follow the face to within 1.25 cm, which is what lets the
//! padded chair through a 0.81 m door that is not aligned with the grid (issue 13). The
//! safety guard and the collision monitor keep whole cells
//! ([`FootprintChecker::whole_cells`]): the detail does not record what was never seen.
//!
//! **Unknown cells.** The same row-by-row test against a "next unknown cell" table
//! ([`FootprintChecker::enters_unknown_at`]) says whether the footprint overlaps a cell
//! never observed (cost [`NO_INFORMATION`], or off the window): a rollout that does is
//! *blind* ([`Rollout::blind`]), and the planner admits it only at creep speed while the
//! side IR confirm the space beside the chair ([`super::params::UnknownSweepParams`]).
//! They confirm nothing that the grid suspects ([`FootprintChecker::enters_suspect_at`]:
//! unknown cells under a depth ray that came back "too near").
//!
//! **Obstacle cost of the swept footprint** ([`FootprintClearance`]). The costmap's inflated
//! cost of a cell is the cost of the chair's *inscribed circle* centred there: a function
//! of that circle's clearance, the distance to the nearest lethal cell less the inscribed
//! radius. For the 1.05 × 0.65 m rectangle that misses everything the corners and the
//! ends reach beyond the circle: turning in a doorway swings the rear corners toward the
//! jambs while the centre's cost hardly changes (wall_left, start 3 of the twelve-start
//! test, came within 0.048 m of the right jamb). So a rollout's obstacle cost is the same
//! inflation formula applied to the clearance of the chair's rectangle itself: the least
//! distance, along the rollout, from points on the rectangle's outline (its corners and
//! points at most one cell apart along each edge) to the nearest lethal cell centre, by
//! bilinear interpolation of the costmap's exact distance transform (the same centre-to-
//! centre metric the costmap's cost uses; sub-cell, so a turn of a degree or two that
//! moves a corner by a centimetre changes it). For a circular chair the two agree; for the
//! rectangle it is never below the centre's cost where a side is nearest, and higher where
//! a corner or an end is.

use glam::Vec2;

use crate::geom::Pose2;
use crate::perception::costmap::{Costmap, LETHAL, NO_INFORMATION};
use crate::perception::grid::{GridGeometry, floor_i32};
use crate::perception::occupancy::{DETAIL_FULL, DETAIL_SUBCELLS};

/// Lethal-cell lookup for exact footprint checks, built once per costmap revision.
#[derive(Debug, Clone)]
pub struct FootprintChecker {
    geom: GridGeometry,
    /// For each cell, the column of the first lethal cell at or right of it in its row
    /// (`size.x` when none).
    next_lethal: Vec<u16>,
    /// The same for unknown (`NO_INFORMATION`) cells.
    next_unknown: Vec<u16>,
    /// The same for suspect cells ([`Costmap::suspect`]); empty when there are none.
    next_suspect: Vec<u16>,
    /// The costmap's sub-cell detail of every cell (0 or `DETAIL_FULL`: solid throughout);
    /// empty when every lethal cell is tested whole ([`Self::whole_cells`], or a costmap
    /// without detail).
    detail: Vec<u16>,
    /// Squared distance from each cell centre to the nearest lethal cell centre, cells².
    dist2: Vec<f32>,
    /// The same to the nearest unknown cell centre (the first tier of
    /// [`Self::enters_unknown_at`]), computed on its first call: the safety layers' checkers
    /// never ask.
    unknown_dist2: std::sync::OnceLock<Vec<f32>>,
    /// The footprint's circumscribed radius, cells.
    circumscribed: f32,
    /// Half extents of the padded footprint.
    pub(crate) half: Vec2,
    /// Half the spacing of the three covering circles.
    cover_half_step: f32,
    /// Squared distances (cells²) a cell's nearest lethal cell must exceed for the whole
    /// footprint, or a covering circle, centred in it to be clear: (radius + one cell
    /// diagonal)².
    clear_all2: f32,
    clear_cover2: f32,
}

impl FootprintChecker {
    /// Builds the tables for a costmap and a padded footprint, lethal cells tested on their
    /// recorded sub-cells (the planner's check; see the module documentation).
    pub fn new(costmap: &Costmap, half_extents: Vec2) -> Self {
        Self::build(costmap, half_extents, true)
    }

    /// [`Self::new`] with every lethal cell solid throughout, whatever its sub-cell detail:
    /// the safety layers' check (the guard and the collision monitor). A cell's detail
    /// records only the sub-cells its hits fell in, not the parts of an obstacle the sensors
    /// never saw (the hidden side of a box, a post passed from behind); the planner may
    /// search on it, the layers that catch the planner's and the user's mistakes keep the
    /// whole cell. With the detail there too, guarded stress runs in clutter collided in 10
    /// of 20 episodes where 3 did with whole cells.
    pub fn whole_cells(costmap: &Costmap, half_extents: Vec2) -> Self {
        Self::build(costmap, half_extents, false)
    }

    fn build(costmap: &Costmap, half_extents: Vec2, sub_cells: bool) -> Self {
        let geom = *costmap.geometry();
        let (w, h) = (geom.size.x as usize, geom.size.y as usize);
        let costs = costmap.costs();
        let mut next_lethal = vec![0u16; w * h];
        let mut next_unknown = vec![0u16; w * h];
        for y in 0..h {
            let (mut next, mut next_u) = (w as u16, w as u16);
            for x in (0..w).rev() {
                match costs[y * w + x] {
                    LETHAL => next = x as u16,
                    NO_INFORMATION => next_u = x as u16,
                    _ => {}
                }
                next_lethal[y * w + x] = next;
                next_unknown[y * w + x] = next_u;
            }
        }
        let suspect = costmap.suspect();
        let next_suspect = if suspect.len() == w * h && suspect.iter().any(|&s| s) {
            let mut next_s = vec![0u16; w * h];
            for y in 0..h {
                let mut next = w as u16;
                for x in (0..w).rev() {
                    if suspect[y * w + x] {
                        next = x as u16;
                    }
                    next_s[y * w + x] = next;
                }
            }
            next_s
        } else {
            Vec::new()
        };
        let slack = std::f32::consts::SQRT_2;
        let inv = 1.0 / geom.resolution;
        let circumscribed = half_extents.length() * inv + slack;
        let cover = Vec2::new(half_extents.x / 3.0, half_extents.y).length() * inv + slack;
        Self {
            geom,
            next_lethal,
            next_unknown,
            next_suspect,
            detail: if sub_cells && costmap.detail().len() == w * h {
                costmap.detail().to_vec()
            } else {
                Vec::new()
            },
            dist2: costmap.distances_squared().to_vec(),
            unknown_dist2: std::sync::OnceLock::new(),
            circumscribed: half_extents.length() * inv,
            half: half_extents,
            cover_half_step: half_extents.x / 3.0,
            clear_all2: circumscribed * circumscribed,
            clear_cover2: cover * cover,
        }
    }

    /// Whether the footprint at `pose` overlaps a lethal cell. Parts of the footprint off
    /// the window are not checked (unknown space).
    pub fn collides(&self, pose: Pose2) -> bool {
        self.collides_at(pose.position(), Vec2::from_angle(pose.theta))
    }

    /// [`Self::collides`] for a position and a unit heading vector `(cos θ, sin θ)`.
    pub fn collides_at(&self, p: Vec2, heading: Vec2) -> bool {
        let g = &self.geom;
        let u = g.to_cell_units(p);
        let (w, h) = (g.size.x as i32, g.size.y as i32);
        let (cx, cy) = (floor_i32(u.x), floor_i32(u.y));
        if cx >= 0
            && cy >= 0
            && cx < w
            && cy < h
            && self.dist2[(cy * w + cx) as usize] > self.clear_all2
        {
            return false;
        }
        // Second tier: three circles along the footprint's axis cover it; if each is clear
        // of every lethal cell, so is the footprint.
        let step = heading * (2.0 * self.cover_half_step / g.resolution);
        let clear = |q: Vec2| {
            let (x, y) = (floor_i32(q.x), floor_i32(q.y));
            x >= 0
                && y >= 0
                && x < w
                && y < h
                && self.dist2[(y * w + x) as usize] > self.clear_cover2
        };
        if clear(u) && clear(u + step) && clear(u - step) {
            return false;
        }
        let detail = (!self.detail.is_empty()).then_some(self.detail.as_slice());
        self.overlaps(&self.next_lethal, detail, &[], u, heading)
            .unwrap_or(false)
    }

    /// Whether the footprint at a position and unit heading overlaps a cell never observed
    /// (cost `NO_INFORMATION`) or reaches off the window.
    pub fn enters_unknown_at(&self, p: Vec2, heading: Vec2) -> bool {
        self.enters_unknown_beyond(p, heading, &[])
    }

    /// The unknown cells (indices, ascending) the footprint at a position and unit heading
    /// overlaps: those the chair stands on now, for [`Self::enters_unknown_beyond`].
    pub fn unknown_cells_under(&self, p: Vec2, heading: Vec2) -> Vec<u32> {
        let mut cells: Vec<u32> = Vec::new();
        if !self.enters_unknown_at(p, heading) {
            return cells;
        }
        let u = self.geom.to_cell_units(p);
        // Each overlapped unknown cell in turn: the first one found is recorded and exempt
        // from the next search, until none is left (a footprint overlaps few cells).
        while let Some(i) = self.first_overlap(&self.next_unknown, &cells, u, heading) {
            let at = cells.partition_point(|&c| c < i);
            cells.insert(at, i);
        }
        cells
    }

    /// [`Self::enters_unknown_at`], the unknown cells `exempt` (ascending indices: those
    /// the footprint overlaps where the chair stands, [`Self::unknown_cells_under`])
    /// excepted. The footprint's own cells are not "never observed" space the chair moves
    /// into: its body stands there. Cleared cells are those whose centre lies under the
    /// unpadded footprint, so the padded footprint of a chair that has turned or moved off
    /// the cells it was seen from overlaps unknown cells at its corners, and without the
    /// exception every move of it was blind, admitted only as an IR-confirmed creep: in
    /// `corridor-19-0137` (issue 13, planner only) the rear-right corner stood on unknown
    /// cells and the planner held (0, 0) until "stuck", with the corridor ahead seen free.
    pub fn enters_unknown_beyond(&self, p: Vec2, heading: Vec2, exempt: &[u32]) -> bool {
        let g = &self.geom;
        let u = g.to_cell_units(p);
        // First tier, exact as the lethal one in `collides_at`: a footprint whose
        // circumscribed circle lies on the window and whose cell is farther than that circle
        // plus a cell diagonal from every unknown cell overlaps none (the scan below would
        // find nothing). Most poses of a rollout in observed space end here.
        let (w, h) = (g.size.x as f32, g.size.y as f32);
        let r = self.circumscribed + 1e-3;
        if u.x - r >= 0.0 && u.y - r >= 0.0 && u.x + r < w && u.y + r < h {
            let (cx, cy) = (floor_i32(u.x), floor_i32(u.y));
            if self.unknown_distances2()[(cy * g.size.x as i32 + cx) as usize] > self.clear_all2 {
                return false;
            }
        }
        self.overlaps(&self.next_unknown, None, exempt, u, heading)
            .unwrap_or(true)
    }

    /// Whether the footprint at a position and unit heading overlaps a suspect cell
    /// ([`Costmap::suspect`]: unknown, and a "too near" depth ray says something stands
    /// there or on its way to it).
    pub fn enters_suspect_at(&self, p: Vec2, heading: Vec2) -> bool {
        !self.next_suspect.is_empty()
            && self
                .overlaps(
                    &self.next_suspect,
                    None,
                    &[],
                    self.geom.to_cell_units(p),
                    heading,
                )
                .unwrap_or(false)
    }

    /// [`Self::unknown_dist2`], computed once. A cell is unknown where its "next unknown
    /// cell" entry is its own column.
    fn unknown_distances2(&self) -> &[f32] {
        self.unknown_dist2.get_or_init(|| {
            let w = self.geom.size.x as usize;
            let h = self.geom.size.y as usize;
            crate::perception::costmap::squared_distance_transform(w, h, |i| {
                self.next_unknown[i] as usize == i % w
            })
        })
    }

    /// Whether the footprint centred at `u` (cell units) overlaps a cell flagged in `table`
    /// (a "next flagged cell to the right" table) — with `detail`, one of the flagged cell's
    /// recorded sub-cells; `None` when the footprint reaches off the window (the parts on it
    /// are checked first: a hit there is `Some(true)`).
    fn overlaps(
        &self,
        table: &[u16],
        detail: Option<&[u16]>,
        exempt: &[u32],
        u: Vec2,
        heading: Vec2,
    ) -> Option<bool> {
        self.scan_rows(table, detail, exempt, u, heading)
            .map(|hit| hit.is_some())
    }

    /// The first overlapped cell of `table` (not in `exempt`) and whether the footprint is
    /// on the window; the unknown cells the footprint overlaps off the window are none.
    fn first_overlap(&self, table: &[u16], exempt: &[u32], u: Vec2, heading: Vec2) -> Option<u32> {
        self.scan_rows(table, None, exempt, u, heading).flatten()
    }

    /// The row-by-row scan of [`Self::overlaps`]: `Some(Some(cell))` for the first
    /// overlapped cell found, `Some(None)` for none, `None` for none on a footprint that
    /// reaches off the window.
    fn scan_rows(
        &self,
        table: &[u16],
        detail: Option<&[u16]>,
        exempt: &[u32],
        u: Vec2,
        heading: Vec2,
    ) -> Option<Option<u32>> {
        let g = &self.geom;
        let (w, h) = (g.size.x as i32, g.size.y as i32);
        let mut off_window = false;
        let inv = 1.0 / g.resolution;
        let fwd = heading * (self.half.x * inv);
        let left = heading.perp() * (self.half.y * inv);
        // Corners in cell units, counter-clockwise.
        let corners = [
            u - fwd - left,
            u + fwd - left,
            u + fwd + left,
            u - fwd + left,
        ];
        // The lowest corner; from it the right chain runs counter-clockwise to the top
        // corner (opposite it) and the left chain clockwise.
        let mut b = 0;
        for k in 1..4 {
            if corners[k].y < corners[b].y {
                b = k;
            }
        }
        let bot = corners[b];
        let rgt = corners[(b + 1) % 4];
        let top = corners[(b + 2) % 4];
        let lft = corners[(b + 3) % 4];
        let (row0, row1) = (floor_i32(bot.y), floor_i32(top.y));
        off_window |= row0 < 0 || row1 > h - 1;
        let (row0, row1) = (row0.max(0), row1.min(h - 1));
        let slope = |a: Vec2, c: Vec2| {
            let dy = c.y - a.y;
            if dy.abs() < 1e-6 {
                0.0
            } else {
                (c.x - a.x) / dy
            }
        };
        let (s_bl, s_lt, s_br, s_rt) = (
            slope(bot, lft),
            slope(lft, top),
            slope(bot, rgt),
            slope(rgt, top),
        );
        let left_x = |y: f32| {
            if y <= lft.y {
                bot.x + (y - bot.y) * s_bl
            } else {
                lft.x + (y - lft.y) * s_lt
            }
        };
        let right_x = |y: f32| {
            if y <= rgt.y {
                bot.x + (y - bot.y) * s_br
            } else {
                rgt.x + (y - rgt.y) * s_rt
            }
        };
        for row in row0..=row1 {
            let ya = (row as f32).max(bot.y);
            let yb = (row as f32 + 1.0).min(top.y);
            let mut xmin = left_x(ya).min(left_x(yb));
            if lft.y >= ya && lft.y <= yb {
                xmin = xmin.min(lft.x);
            }
            let mut xmax = right_x(ya).max(right_x(yb));
            if rgt.y >= ya && rgt.y <= yb {
                xmax = xmax.max(rgt.x);
            }
            let (c0, c1) = (floor_i32(xmin), floor_i32(xmax));
            off_window |= c0 < 0 || c1 > w - 1;
            let (c0, c1) = (c0.max(0), c1.min(w - 1));
            if c0 > c1 {
                continue;
            }
            let mut x = table[(row * w + c0) as usize] as i32;
            while x <= c1 {
                let index = (row * w + x) as u32;
                let solid = exempt.binary_search(&index).is_err()
                    && detail.is_none_or(|d| {
                        let bits = d[(row * w + x) as usize];
                        bits == 0 || bits == DETAIL_FULL || {
                            let half = Vec2::new(self.half.x, self.half.y) * inv;
                            subcells_overlap(
                                bits,
                                Vec2::new(x as f32, row as f32),
                                u,
                                heading,
                                half,
                            )
                        }
                    });
                if solid {
                    return Some(Some(index));
                }
                if x >= c1 {
                    break;
                }
                x = table[(row * w + x + 1) as usize] as i32;
            }
        }
        (!off_window).then_some(None)
    }
}

/// Whether a recorded sub-cell (a set bit of `bits`, [`DETAIL_SUBCELLS`]² of them) of the
/// cell whose low corner is `cell` overlaps the rectangle centred at `u` with unit heading
/// `heading` and half extents `half` (all in cell units): the separating-axis test of two
/// boxes, on the sub-cell's axes and the rectangle's.
fn subcells_overlap(bits: u16, cell: Vec2, u: Vec2, heading: Vec2, half: Vec2) -> bool {
    let n = DETAIL_SUBCELLS;
    let q = 0.5 / n as f32;
    let (h, p) = (heading, heading.perp());
    // The rectangle's half extents projected on the world axes, plus the sub-cell's.
    let ex = half.x * h.x.abs() + half.y * p.x.abs() + q;
    let ey = half.x * h.y.abs() + half.y * p.y.abs() + q;
    // The sub-cell's half extent projected on the rectangle's axes.
    let qh = q * (h.x.abs() + h.y.abs());
    let mut rest = bits;
    while rest != 0 {
        let k = rest.trailing_zeros();
        rest &= rest - 1;
        let (sx, sy) = (k % n, k / n);
        let centre = cell + Vec2::new((sx as f32 + 0.5) / n as f32, (sy as f32 + 0.5) / n as f32);
        let d = centre - u;
        if d.x.abs() <= ex
            && d.y.abs() <= ey
            && d.dot(h).abs() <= half.x + qh
            && d.dot(p).abs() <= half.y + qh
        {
            return true;
        }
    }
    false
}

/// The clearance of the chair's rectangle (not padded) from lethal cells, for the rollout's
/// obstacle cost (see the module documentation).
#[derive(Debug, Clone)]
pub struct FootprintClearance {
    /// Points of the rectangle's outline in the body frame, metres, in order around it: each
    /// corner, then points at most one cell apart along the edge to the next.
    outline: Vec<Vec2>,
    /// Runs of [`CLEARANCE_GROUP`] consecutive outline points: the first index, the centre
    /// of their bounding box (body frame, metres) and the farthest point's distance from it.
    groups: Vec<(usize, Vec2, f32)>,
    /// The rectangle's circumscribed radius, metres.
    circumscribed: f32,
}

/// Outline points per group of [`FootprintClearance`].
const CLEARANCE_GROUP: usize = 8;

/// How far below the distance at a group's centre cell (cells, less the group's radius)
/// the interpolated distance of any of its points can lie: half a cell diagonal from the
/// centre to its cell's centre, another from a point to its interpolation corners, one
/// cell diagonal more where a corner is clamped onto the window's edge (the distances
/// are 1-Lipschitz across cell centres), and slack for rounding.
const GROUP_BOUND_CELLS: f32 = 3.0;

impl FootprintClearance {
    /// The outline samples of a rectangle of `half_extents`, for a grid of `resolution`.
    pub fn new(half_extents: Vec2, resolution: f32) -> Self {
        let h = half_extents.max(Vec2::ZERO);
        let corners = [
            Vec2::new(h.x, h.y),
            Vec2::new(-h.x, h.y),
            Vec2::new(-h.x, -h.y),
            Vec2::new(h.x, -h.y),
        ];
        let mut outline = Vec::new();
        for k in 0..4 {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            let n = (a.distance(b) / resolution.max(1e-6)).ceil() as usize;
            outline.push(a);
            outline.extend((1..n).map(|i| a.lerp(b, i as f32 / n as f32)));
        }
        let groups = (0..outline.len())
            .step_by(CLEARANCE_GROUP)
            .map(|first| {
                let pts = &outline[first..(first + CLEARANCE_GROUP).min(outline.len())];
                let (c, r) = crate::geom::bounding_circle(pts);
                (first, c, r)
            })
            .collect();
        Self {
            outline,
            groups,
            circumscribed: h.length(),
        }
    }

    /// The number of outline samples.
    pub fn samples(&self) -> usize {
        self.outline.len()
    }

    /// Least distance from the rectangle at `p` with unit heading `heading` to the nearest
    /// lethal cell centre, metres (interpolated distance transform; off-window samples are
    /// not counted). Poses whose rectangle is provably at least `cap` from every lethal
    /// cell return `cap` without sampling.
    pub fn clearance_at(&self, costmap: &Costmap, p: Vec2, heading: Vec2, cap: f32) -> f32 {
        self.clearance_below(costmap, p, heading, cap, cap)
    }

    /// [`Self::clearance_at`] where only a clearance below `floor` matters (a rollout's
    /// least clearance so far): the result `c` has `min(floor, c)` equal, to the bit, to
    /// `min(floor, clearance_at(…))`. The outline's groups of points whose distance is
    /// provably at least the least of `floor`, `cap` and the points measured so far are not
    /// sampled ([`GROUP_BOUND_CELLS`]).
    pub fn clearance_below(
        &self,
        costmap: &Costmap,
        p: Vec2,
        heading: Vec2,
        cap: f32,
        floor: f32,
    ) -> f32 {
        self.measure::<true>(costmap, p, heading, cap, floor).0
    }

    /// [`Self::clearance_below`] and the number of outline points it sampled; without
    /// `BOUNDS`, every outline point is sampled (the tests' reference).
    fn measure<const BOUNDS: bool>(
        &self,
        costmap: &Costmap,
        p: Vec2,
        heading: Vec2,
        cap: f32,
        floor: f32,
    ) -> (f32, usize) {
        let g = costmap.geometry();
        // The distances themselves (cells), computed once per costmap update: the same
        // square roots as taking them here, without four per outline sample.
        let d = costmap.distances();
        let (w, h) = (g.size.x as i32, g.size.y as i32);
        let res = g.resolution;
        let u = g.to_cell_units(p);
        let (cx, cy) = (floor_i32(u.x), floor_i32(u.y));
        if cx >= 0 && cy >= 0 && cx < w && cy < h {
            // Every point of the rectangle is within the circumscribed radius of the centre,
            // and the centre within a half cell diagonal of its cell's centre.
            let lower = d[(cy * w + cx) as usize] * res
                - self.circumscribed
                - std::f32::consts::FRAC_1_SQRT_2 * res;
            if lower >= cap {
                return (cap, 0);
            }
        }
        let dist = |x: i32, y: i32| -> f32 {
            let (x, y) = (x.clamp(0, w - 1), y.clamp(0, h - 1));
            d[(y * w + x) as usize]
        };
        let inv = 1.0 / res;
        let (fwd, left) = (heading * inv, heading.perp() * inv);
        // Below this (metres) a point changes the result; NaN never skips.
        let wanted = floor.min(cap);
        let mut least = f32::INFINITY;
        let mut sampled = 0;
        for &(first, c, r) in &self.groups {
            let q = u + fwd * c.x + left * c.y;
            let (gx, gy) = (floor_i32(q.x), floor_i32(q.y));
            if BOUNDS && gx >= 0 && gy >= 0 && gx < w && gy < h {
                let bound = (d[(gy * w + gx) as usize] - r * inv - GROUP_BOUND_CELLS) * res;
                if bound >= wanted.min(least * res) {
                    continue;
                }
            }
            let last = (first + CLEARANCE_GROUP).min(self.outline.len());
            sampled += last - first;
            for o in &self.outline[first..last] {
                let q = u + fwd * o.x + left * o.y;
                // Bilinear interpolation between the four nearest cell centres.
                let (qx, qy) = (q.x - 0.5, q.y - 0.5);
                let (x0, y0) = (floor_i32(qx), floor_i32(qy));
                if x0 < -1 || y0 < -1 || x0 >= w || y0 >= h {
                    continue;
                }
                let (fx, fy) = (qx - x0 as f32, qy - y0 as f32);
                let (a, b) = (dist(x0, y0), dist(x0 + 1, y0));
                let (c, d) = (dist(x0, y0 + 1), dist(x0 + 1, y0 + 1));
                let v = (a + (b - a) * fx) * (1.0 - fy) + (c + (d - c) * fx) * fy;
                least = least.min(v);
            }
        }
        let value = if least.is_finite() {
            (least * res).min(cap)
        } else {
            cap
        };
        (value, sampled)
    }
}

/// Rotates a unit vector by a small angle `a` (|a| ≲ 0.1 rad) with a Taylor series, which
/// is exact to float precision there and much cheaper than `sin_cos`.
#[inline]
fn rotate_small(v: Vec2, a: f32) -> Vec2 {
    let a2 = a * a;
    let c = 1.0 - a2 * (0.5 - a2 / 24.0);
    let s = a * (1.0 - a2 / 6.0);
    Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// Moves `v` toward `target` by at most one time step's worth of acceleration: `accel`
/// when speeding up, `decel` when slowing toward zero.
pub fn approach(v: f32, target: f32, accel: f32, decel: f32, dt: f32) -> f32 {
    let dv = target - v;
    let braking = v * dv < 0.0;
    let limit = if braking { decel } else { accel } * dt;
    v + dv.clamp(-limit, limit)
}

/// Unicycle step with the midpoint heading.
pub fn integrate(pose: Pose2, v: f32, omega: f32, dt: f32) -> Pose2 {
    let mid = pose.theta + 0.5 * omega * dt;
    Pose2::new(
        pose.x + v * mid.cos() * dt,
        pose.y + v * mid.sin() * dt,
        crate::geom::wrap_angle(pose.theta + omega * dt),
    )
}

/// The result of one rollout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rollout {
    /// The sampled target (v, ω).
    pub target: (f32, f32),
    /// The pose at the end of the horizon.
    pub end: Pose2,
    /// The highest obstacle cost of the footprint along the way: the costmap's inflation
    /// formula at the chair rectangle's clearance plus the inscribed radius (see the module
    /// documentation; unknown cells under the centre are counted in `unknown_fraction`).
    pub max_cost: u8,
    /// The least clearance of the chair's rectangle from lethal cells along the way, metres
    /// (capped at the inflation radius less the inscribed radius, where the cost is 0).
    pub min_clearance: f32,
    /// Fraction of the checked poses whose centre was on an unknown cell (or off the
    /// window).
    pub unknown_fraction: f32,
    /// Whether the footprint hit a lethal cell somewhere along the horizon.
    pub collided: bool,
    /// Whether the footprint overlapped a cell never observed (or off the window)
    /// somewhere along the horizon; only checked with [`RolloutLimits::check_unknown`].
    pub blind: bool,
    /// Whether every padded footprint corner along the horizon stayed inside the walls
    /// the side IR beams saw at the start ([`RolloutLimits::side`]; only checked with
    /// `check_unknown`, else true).
    pub ir_confirmed: bool,
}

/// Limits for a rollout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RolloutLimits {
    pub linear_accel: f32,
    pub linear_decel: f32,
    pub angular_accel: f32,
    /// Horizon, seconds.
    pub horizon: f32,
    /// Largest step between checked poses, seconds.
    pub max_step: f32,
    /// Largest footprint displacement between checked poses, metres.
    pub max_displacement: f32,
    /// Circumscribed radius of the footprint, metres (for the displacement bound).
    pub circumscribed: f32,
    /// Whether to check the footprint against unknown cells ([`Rollout::blind`]).
    pub check_unknown: bool,
    /// What the side IR beams see, the chair's half width and the margin the swept corners
    /// keep from those walls ([`Rollout::ir_confirmed`]).
    pub side: super::params::SideClearance,
    pub side_half_width: f32,
    pub side_margin: f32,
}

/// A rollout's kinematics, one checked pose at a time: [`rollout`] and [`rollout_end`]
/// step the same way, so the end pose of a rollout that runs its whole horizon is the same
/// to the bit in both.
struct Stepper {
    dt: f32,
    steps: usize,
    k: usize,
    v: f32,
    w: f32,
    target: (f32, f32),
    turn_time: f32,
    linear_accel: f32,
    linear_decel: f32,
    angular_accel: f32,
    pos: Vec2,
    heading: Vec2,
    theta: f32,
}

impl Stepper {
    fn new(
        start: Pose2,
        vel: (f32, f32),
        target: (f32, f32),
        turn_time: f32,
        lim: &RolloutLimits,
    ) -> Self {
        let rate =
            vel.0.abs().max(target.0.abs()) + vel.1.abs().max(target.1.abs()) * lim.circumscribed;
        let dt = if rate > 1e-6 {
            (lim.max_displacement / rate).min(lim.max_step)
        } else {
            lim.max_step
        };
        let steps = ((lim.horizon / dt).ceil() as usize).max(1);
        Self {
            dt: lim.horizon / steps as f32,
            steps,
            k: 0,
            v: vel.0,
            w: vel.1,
            target,
            turn_time,
            linear_accel: lim.linear_accel,
            linear_decel: lim.linear_decel,
            angular_accel: lim.angular_accel,
            pos: start.position(),
            heading: Vec2::from_angle(start.theta),
            theta: start.theta,
        }
    }

    /// Advances one step; false once the horizon is run.
    #[inline]
    fn step(&mut self) -> bool {
        if self.k >= self.steps {
            return false;
        }
        let dt = self.dt;
        let wt = if (self.k as f32 + 0.5) * dt < self.turn_time {
            self.target.1
        } else {
            0.0
        };
        let (v0, w0) = (self.v, self.w);
        self.v = approach(
            self.v,
            self.target.0,
            self.linear_accel,
            self.linear_decel,
            dt,
        );
        self.w = approach(self.w, wt, self.angular_accel, self.angular_accel, dt);
        // Unicycle step with the mean speeds over the step and the midpoint heading
        // (exact for the piecewise-linear velocity ramps).
        let turn = 0.5 * (w0 + self.w) * dt;
        self.pos += rotate_small(self.heading, 0.5 * turn) * (0.5 * (v0 + self.v) * dt);
        self.heading = rotate_small(self.heading, turn);
        self.theta += turn;
        self.k += 1;
        true
    }

    fn pose(&self) -> Pose2 {
        Pose2::new(self.pos.x, self.pos.y, crate::geom::wrap_angle(self.theta))
    }
}

/// Where [`rollout`] of the same arguments ends when nothing stops it (bit-identical), at
/// the cost of the kinematics alone: the planner scores a rollout's end before it checks
/// the way there.
pub fn rollout_end(
    start: Pose2,
    vel: (f32, f32),
    target: (f32, f32),
    turn_time: f32,
    lim: &RolloutLimits,
) -> Pose2 {
    let mut s = Stepper::new(start, vel, target, turn_time, lim);
    while s.step() {}
    s.pose()
}

/// Whether the rollout of the same arguments as [`rollout_end`] brings the footprint
/// (half extents `half`, unpadded) over any of `points` (world frame; a laser scan's hits)
/// within its horizon. A point the footprint already covers at the start is not counted
/// (that is contact, the physics' to report): the way out of it stays open. Exact points
/// rather than grid cells: a scan's posts quantised to the costmap's 5 cm cells close the
/// gaps a BARN robot passes with a few centimetres to spare.
pub fn hits_points(
    start: Pose2,
    vel: (f32, f32),
    target: (f32, f32),
    turn_time: f32,
    lim: &RolloutLimits,
    half: Vec2,
    points: &[Vec2],
) -> bool {
    let inside = |pos: Vec2, heading: Vec2, pt: Vec2| {
        let d = pt - pos;
        heading.dot(d).abs() <= half.x && heading.perp().dot(d).abs() <= half.y
    };
    let start_heading = Vec2::from_angle(start.theta);
    let live: Vec<Vec2> = points
        .iter()
        .copied()
        .filter(|&pt| !inside(start.position(), start_heading, pt))
        .collect();
    if live.is_empty() {
        return false;
    }
    let mut s = Stepper::new(start, vel, target, turn_time, lim);
    while s.step() {
        if live.iter().any(|&pt| inside(s.pos, s.heading, pt)) {
            return true;
        }
    }
    false
}

/// Simulates a target (v, ω) from the current state, ramping under the acceleration
/// limits, checking the footprint at every step; stops at the first collision. After
/// `turn_time` seconds the angular target becomes 0 ("turn, then go straight"), so a
/// rollout can express a heading correction followed by driving along the new heading.
#[allow(clippy::too_many_arguments)]
pub fn rollout(
    checker: &FootprintChecker,
    clearance: &FootprintClearance,
    costmap: &Costmap,
    start: Pose2,
    vel: (f32, f32),
    target: (f32, f32),
    turn_time: f32,
    lim: &RolloutLimits,
) -> Rollout {
    rollout_beyond(
        checker,
        clearance,
        costmap,
        start,
        vel,
        target,
        turn_time,
        lim,
        &[],
    )
}

/// [`rollout`], with the unknown cells the footprint overlaps at the start
/// (`start_unknown`, [`FootprintChecker::unknown_cells_under`]) not counted as blind
/// ([`FootprintChecker::enters_unknown_beyond`]).
#[allow(clippy::too_many_arguments)]
pub fn rollout_beyond(
    checker: &FootprintChecker,
    clearance: &FootprintClearance,
    costmap: &Costmap,
    start: Pose2,
    vel: (f32, f32),
    target: (f32, f32),
    turn_time: f32,
    lim: &RolloutLimits,
    start_unknown: &[u32],
) -> Rollout {
    let mut stepper = Stepper::new(start, vel, target, turn_time, lim);
    let steps = stepper.steps;
    let mut unknown = 0usize;
    let inscribed = costmap.inscribed_radius();
    let cap = (costmap.params().inflation_radius - inscribed).max(0.0);
    let mut min_clearance = cap;
    let geom = costmap.geometry();
    let costs = costmap.costs();
    let (gw, gh) = (geom.size.x as i32, geom.size.y as i32);
    let mut collided = false;
    let mut blind = false;
    let mut ir_confirmed = true;
    let (frame, half) = (Vec2::from_angle(start.theta), checker.half);
    while stepper.step() {
        let (pos, heading) = (stepper.pos, stepper.heading);
        let u = geom.to_cell_units(pos);
        let (cx, cy) = (floor_i32(u.x), floor_i32(u.y));
        if !(cx >= 0 && cy >= 0 && cx < gw && cy < gh)
            || costs[(cy * gw + cx) as usize] == NO_INFORMATION
        {
            unknown += 1;
        }
        if checker.collides_at(pos, heading) {
            collided = true;
            break;
        }
        min_clearance =
            min_clearance.min(clearance.clearance_below(costmap, pos, heading, cap, min_clearance));
        if lim.check_unknown {
            if !blind && checker.enters_unknown_beyond(pos, heading, start_unknown) {
                blind = true;
            }
            // No sensor confirms a sweep into a suspect cell: the side IR look sideways, and
            // the camera's ray there came back too near.
            if blind && ir_confirmed && checker.enters_suspect_at(pos, heading) {
                ir_confirmed = false;
            }
            for (sx, sy) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                let q = pos + heading * (sx * half.x) + heading.perp() * (sy * half.y)
                    - start.position();
                let (x, y) = (frame.dot(q), frame.perp().dot(q));
                // A corner within the footprint the chair stands on now sweeps nothing new
                // and needs no confirmation. Checking it too left a chair in a doorway
                // unable to creep on: with the rear beam on the jamb and the middle one on
                // the far room, the line through their hits closes in behind the chair,
                // through its own rear corners.
                if x.abs() <= half.x + 1e-4 && y.abs() <= half.y + 1e-4 {
                    continue;
                }
                ir_confirmed &= lim.side.admits(x, y, lim.side_half_width, lim.side_margin);
            }
        }
    }
    Rollout {
        target,
        end: stepper.pose(),
        // The costmap's own cost of a circle this far from the lethal cells; none beyond
        // the inflation radius.
        max_cost: if min_clearance >= cap {
            0
        } else {
            costmap.inflation_cost(min_clearance + inscribed)
        },
        min_clearance,
        unknown_fraction: unknown as f32 / steps as f32,
        collided,
        blind,
        ir_confirmed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chair::ChairParams;
    use crate::perception::costmap::CostmapParams;
    use crate::perception::occupancy::{OccupancyGrid, OccupancyParams};
    use crate::scene::Scene;
    use rand::{Rng, SeedableRng};

    const SCENE: &str = r#"(version: 1, name: "t", walls: [],
        obstacles: [
            Cylinder(center: (0.9, 0.2), radius: 0.07, height: 1.0),
            Box(center: (-0.8, 0.6), size: (0.3, 0.05), yaw_deg: 30.0, height: 1.0),
            Box(center: (0.1, -1.0), size: (0.9, 0.12), height: 1.0),
        ],
        start: (x: 0.0, y: 0.0, theta_deg: 0.0))"#;

    /// Whether the rectangle (centre, heading, half extents) overlaps the axis-aligned
    /// square (centre, half side), by separating axes.
    fn rect_overlaps_square(p: Vec2, h: Vec2, half: Vec2, c: Vec2, s: f32) -> bool {
        let axes = [Vec2::X, Vec2::Y, h, h.perp()];
        let corners = [
            p + h * half.x + h.perp() * half.y,
            p + h * half.x - h.perp() * half.y,
            p - h * half.x + h.perp() * half.y,
            p - h * half.x - h.perp() * half.y,
        ];
        let sq = [
            c + Vec2::new(s, s),
            c + Vec2::new(s, -s),
            c + Vec2::new(-s, s),
            c + Vec2::new(-s, -s),
        ];
        axes.iter().all(|a| {
            let (r0, r1) = corners
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), q| {
                    (lo.min(a.dot(*q)), hi.max(a.dot(*q)))
                });
            let (s0, s1) = sq
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), q| {
                    (lo.min(a.dot(*q)), hi.max(a.dot(*q)))
                });
            r0 < s1 && s0 < r1
        })
    }

    #[test]
    fn footprint_check_matches_brute_force_rectangle_against_lethal_cells() {
        let scene = Scene::parse(SCENE, "test.ron").unwrap();
        let grid =
            OccupancyGrid::from_scene(&scene, Vec2::ZERO, OccupancyParams::default()).unwrap();
        let costmap =
            Costmap::from_grid(&grid, CostmapParams::default(), &ChairParams::default()).unwrap();
        let half = ChairParams::default().half_extents() + Vec2::splat(0.02);
        let checker = FootprintChecker::new(&costmap, half);
        let g = *costmap.geometry();
        let lethal: Vec<Vec2> = (0..g.len())
            .filter(|&i| costmap.costs()[i] == LETHAL)
            .map(|i| g.cell_center(g.cell(i)))
            .collect();
        assert!(lethal.len() > 20);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..3000 {
            let p = Vec2::new(rng.random_range(-1.6..1.6), rng.random_range(-1.6..1.6));
            let theta: f32 = rng.random_range(-3.2..3.2);
            let h = Vec2::from_angle(theta);
            let brute = lethal
                .iter()
                .any(|c| rect_overlaps_square(p, h, half, *c, 0.5 * g.resolution));
            let fast = checker.collides(Pose2::new(p.x, p.y, theta));
            if brute != fast {
                // Only a graze within float rounding of an edge may differ.
                let graze = lethal.iter().any(|c| {
                    rect_overlaps_square(p, h, half + Vec2::splat(1e-4), *c, 0.5 * g.resolution)
                }) && !lethal.iter().any(|c| {
                    rect_overlaps_square(p, h, half - Vec2::splat(1e-4), *c, 0.5 * g.resolution)
                });
                assert!(
                    graze,
                    "pose ({p}, {theta}): brute force {brute}, checker {fast}"
                );
            }
            if brute { hits += 1 } else { misses += 1 }
        }
        assert!(hits > 300 && misses > 300, "{hits} hits, {misses} misses");
    }

    /// The unknown check's first tier (the distance to the nearest unknown cell) changes no
    /// answer: against the row scan alone, on a window observed only in a sector in front of
    /// the sensor, at poses inside, across and off the observed region.
    #[test]
    fn the_unknown_check_agrees_with_its_scan_alone() {
        use glam::Vec3;
        let mut grid = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
        // A fan of returns 2.2 m ahead over ±50°, from the window's centre: the cells along
        // the rays are observed free, the arc occupied, the rest never observed.
        let fan: Vec<Vec3> = (0..400)
            .map(|i| {
                let a = -0.87 + 1.74 * i as f32 / 399.0;
                Vec3::new(2.2 * a.cos() - 0.4, 2.2 * a.sin(), 0.5)
            })
            .collect();
        for _ in 0..3 {
            grid.integrate_depth_detailed(Vec2::new(-0.4, 0.0), &fan, &[], None);
        }
        let costmap =
            Costmap::from_grid(&grid, CostmapParams::default(), &ChairParams::default()).unwrap();
        let half = ChairParams::default().half_extents() + Vec2::splat(0.02);
        let checker = FootprintChecker::new(&costmap, half);
        let g = *costmap.geometry();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (mut blind, mut seen, mut tier) = (0, 0, 0);
        for _ in 0..6000 {
            let p = Vec2::new(rng.random_range(-3.2..3.2), rng.random_range(-3.2..3.2));
            let h = Vec2::from_angle(rng.random_range(-3.2f32..3.2));
            let u = g.to_cell_units(p);
            let scan = checker
                .overlaps(&checker.next_unknown, None, &[], u, h)
                .unwrap_or(true);
            assert_eq!(
                checker.enters_unknown_at(p, h),
                scan,
                "pose {p}, heading {h}"
            );
            if scan {
                blind += 1
            } else {
                seen += 1
            }
            let (cx, cy) = (floor_i32(u.x), floor_i32(u.y));
            let r = checker.circumscribed + 1e-3;
            if u.x - r >= 0.0
                && u.y - r >= 0.0
                && u.x + r < g.size.x as f32
                && u.y + r < g.size.y as f32
                && checker.unknown_distances2()[(cy * g.size.x as i32 + cx) as usize]
                    > checker.clear_all2
            {
                tier += 1;
            }
        }
        assert!(
            blind > 500 && seen > 200 && tier > 100,
            "{blind} blind, {seen} seen, {tier} by the tier"
        );
    }

    /// With sub-cell detail, a lethal cell collides exactly where one of its recorded
    /// sub-cells does: against brute force over the sub-cell squares, on a wall at 45° to the
    /// grid seen by dense points (its voxel-sized centroids mark the cells) and one cell marked
    /// without detail (solid throughout). Some poses collide with the cells' squares and not
    /// with the sub-cells: the detail is what frees them. The safety layers' checker
    /// ([`FootprintChecker::whole_cells`]) matches brute force over the whole squares.
    #[test]
    fn footprint_check_with_sub_cell_detail_matches_brute_force_over_the_sub_cells() {
        use crate::perception::occupancy::{DETAIL_FULL, DETAIL_SUBCELLS};
        use glam::Vec3;
        let mut grid = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
        let dense: Vec<Vec3> = (0..2000)
            .map(|i| {
                let t = -1.2 + 2.4 * i as f32 / 1999.0;
                Vec3::new(t, t + 0.31, 0.5)
            })
            .collect();
        let mut centroids: Vec<Vec3> = dense.iter().step_by(25).copied().collect();
        centroids.push(Vec3::new(0.62, -0.93, 0.5));
        for _ in 0..3 {
            grid.integrate_depth_detailed(Vec2::new(1.2, -1.2), &centroids, &dense, None);
        }
        let costmap =
            Costmap::from_grid(&grid, CostmapParams::default(), &ChairParams::default()).unwrap();
        let half = ChairParams::default().half_extents() + Vec2::splat(0.02);
        let checker = FootprintChecker::new(&costmap, half);
        let whole_cells = FootprintChecker::whole_cells(&costmap, half);
        let g = *costmap.geometry();
        let (n, sub) = (DETAIL_SUBCELLS, g.resolution / DETAIL_SUBCELLS as f32);
        let mut squares = Vec::new();
        let mut cells = Vec::new();
        let mut with_detail = 0;
        for i in (0..g.len()).filter(|&i| costmap.costs()[i] == LETHAL) {
            let c = g.cell_center(g.cell(i));
            cells.push(c);
            let bits = costmap.detail()[i];
            if bits == 0 || bits == DETAIL_FULL {
                squares.push((c, 0.5 * g.resolution));
                continue;
            }
            with_detail += 1;
            let low = c - Vec2::splat(0.5 * g.resolution);
            for k in (0..n * n).filter(|k| bits & (1 << k) != 0) {
                let q = low + Vec2::new((k % n) as f32 + 0.5, (k / n) as f32 + 0.5) * sub;
                squares.push((q, 0.5 * sub));
            }
        }
        assert!(with_detail > 40, "{with_detail} cells with detail");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (mut hits, mut misses, mut freed) = (0, 0, 0);
        for _ in 0..4000 {
            let p = Vec2::new(rng.random_range(-1.5..1.5), rng.random_range(-1.5..1.5));
            let theta: f32 = rng.random_range(-3.2..3.2);
            let h = Vec2::from_angle(theta);
            let over = |grow: f32| {
                squares
                    .iter()
                    .any(|(c, s)| rect_overlaps_square(p, h, half + Vec2::splat(grow), *c, *s))
            };
            let brute = over(0.0);
            let fast = checker.collides(Pose2::new(p.x, p.y, theta));
            if brute != fast {
                assert!(
                    over(1e-4) && !over(-1e-4),
                    "pose ({p}, {theta}): brute force {brute}, checker {fast}"
                );
            }
            let whole = cells
                .iter()
                .any(|c| rect_overlaps_square(p, h, half, *c, 0.5 * g.resolution));
            let safety = whole_cells.collides(Pose2::new(p.x, p.y, theta));
            if whole != safety {
                let graze = |grow: f32| {
                    cells.iter().any(|c| {
                        rect_overlaps_square(p, h, half + Vec2::splat(grow), *c, 0.5 * g.resolution)
                    })
                };
                assert!(
                    graze(1e-4) && !graze(-1e-4),
                    "whole cells at ({p}, {theta}): brute force {whole}, checker {safety}"
                );
            }
            freed += (whole && !brute) as u32;
            if brute { hits += 1 } else { misses += 1 }
        }
        assert!(hits > 300 && misses > 300, "{hits} hits, {misses} misses");
        assert!(freed > 20, "only {freed} poses freed by the detail");
    }

    /// Distance from `q` to the rectangle's outline (centre `p`, unit heading `h`).
    fn outline_distance(q: Vec2, p: Vec2, h: Vec2, half: Vec2) -> f32 {
        let l = q - p;
        let (x, y) = (h.dot(l).abs(), h.perp().dot(l).abs());
        let (dx, dy) = (x - half.x, y - half.y);
        if dx > 0.0 || dy > 0.0 {
            Vec2::new(dx.max(0.0), dy.max(0.0)).length()
        } else {
            -dx.max(dy)
        }
    }

    #[test]
    fn footprint_clearance_matches_the_distance_from_the_outline_to_lethal_cells() {
        let scene = Scene::parse(SCENE, "test.ron").unwrap();
        let grid =
            OccupancyGrid::from_scene(&scene, Vec2::ZERO, OccupancyParams::default()).unwrap();
        let costmap =
            Costmap::from_grid(&grid, CostmapParams::default(), &ChairParams::default()).unwrap();
        let half = ChairParams::default().half_extents();
        let g = *costmap.geometry();
        let clear = FootprintClearance::new(half, g.resolution);
        // Corners plus ≤ one cell along the 1.05 m and 0.65 m edges.
        assert_eq!(clear.samples(), 4 + 2 * (20 + 12));
        let lethal: Vec<Vec2> = (0..g.len())
            .filter(|&i| costmap.costs()[i] == LETHAL)
            .map(|i| g.cell_center(g.cell(i)))
            .collect();
        let inside = |p: Vec2, h: Vec2, c: Vec2| {
            let l = c - p;
            h.dot(l).abs() <= half.x && h.perp().dot(l).abs() <= half.y
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (mut n, mut err_sum, mut near) = (0, 0.0f32, 0);
        let cap = 0.675;
        while n < 2000 {
            let p = Vec2::new(rng.random_range(-1.6..1.6), rng.random_range(-1.6..1.6));
            let h = Vec2::from_angle(rng.random_range(-3.2f32..3.2));
            if lethal.iter().any(|c| inside(p, h, *c)) {
                continue;
            }
            let brute = lethal
                .iter()
                .map(|c| outline_distance(*c, p, h, half))
                .fold(f32::INFINITY, f32::min)
                .min(cap);
            let fast = clear.clearance_at(&costmap, p, h, cap);
            // Bilinear interpolation of the distance transform, and the outline sampled a
            // cell apart, are within a fraction of a cell of the exact distance.
            assert!(
                (fast - brute).abs() <= 0.5 * g.resolution,
                "pose ({p}, {h}): exact {brute}, sampled {fast}"
            );
            err_sum += (fast - brute).abs();
            near += usize::from(brute < 0.15);
            n += 1;
        }
        assert!(near > 200, "{near}");
        assert!(
            err_sum / n as f32 <= 0.005,
            "mean error {}",
            err_sum / n as f32
        );
    }

    /// The groups' bounds change no rollout's least clearance: for random poses (on and off
    /// the window, near and far from the obstacles) and floors, `min(floor, clearance)` is
    /// the same to the bit as sampling every outline point, and many groups are skipped.
    #[test]
    fn the_clearance_s_skipped_outline_groups_change_no_least_clearance() {
        let scene = Scene::parse(SCENE, "test.ron").unwrap();
        let grid =
            OccupancyGrid::from_scene(&scene, Vec2::ZERO, OccupancyParams::default()).unwrap();
        let costmap =
            Costmap::from_grid(&grid, CostmapParams::default(), &ChairParams::default()).unwrap();
        let res = costmap.geometry().resolution;
        let clear = FootprintClearance::new(ChairParams::default().half_extents(), res);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        let (mut sampled, mut measured, mut total) = (0usize, 0usize, 0usize);
        for _ in 0..20_000 {
            let p = Vec2::new(rng.random_range(-3.5..3.5), rng.random_range(-3.5..3.5));
            let h = Vec2::from_angle(rng.random_range(-3.2f32..3.2));
            let cap = [0.3, 0.675, 2.0][rng.random_range(0..3)];
            let every = clear.measure::<false>(&costmap, p, h, cap, cap).0;
            assert_eq!(
                clear.clearance_at(&costmap, p, h, cap).to_bits(),
                every.to_bits(),
                "pose ({p}, {h}), cap {cap}"
            );
            let floor = rng.random_range(0.0..cap);
            let (c, n) = clear.measure::<true>(&costmap, p, h, cap, floor);
            assert_eq!(
                floor.min(c).to_bits(),
                floor.min(every).to_bits(),
                "pose ({p}, {h}), cap {cap}, floor {floor}"
            );
            if n > 0 || every < cap {
                measured += 1;
                sampled += n;
                total += clear.samples();
            }
        }
        assert!(measured > 2000, "{measured}");
        // At least a quarter of the points are skipped (about half, when this was written).
        assert!(
            sampled * 4 < total * 3,
            "{sampled} of {total} outline points sampled"
        );
    }

    #[test]
    fn a_turn_that_swings_a_corner_toward_an_obstacle_costs_more_than_its_centre_says() {
        // A wall along x = 0.6 beside a chair at the origin heading north: turning left
        // swings the rear corner (−0.325, −0.525 in the body frame) toward +x, i.e. the wall.
        let scene = Scene::parse(
            r#"(version: 1, name: "t", walls: [(from: (0.6, -2.0), to: (0.6, 2.0), thickness: 0.05)],
                start: (x: 0.0, y: 0.0, theta_deg: 90.0))"#,
            "test.ron",
        )
        .unwrap();
        let grid =
            OccupancyGrid::from_scene(&scene, Vec2::ZERO, OccupancyParams::default()).unwrap();
        let chair = ChairParams::default();
        let costmap = Costmap::from_grid(&grid, CostmapParams::default(), &chair).unwrap();
        let checker = FootprintChecker::new(&costmap, chair.half_extents() + Vec2::splat(0.02));
        let clear = FootprintClearance::new(chair.half_extents(), 0.05);
        let lim = RolloutLimits {
            linear_accel: 1.0,
            linear_decel: 2.0,
            angular_accel: 3.0,
            horizon: 1.5,
            max_step: 0.1,
            max_displacement: 0.075,
            circumscribed: 0.64,
            check_unknown: false,
            side: crate::planner::SideClearance::NONE,
            side_half_width: 0.325,
            side_margin: 0.05,
        };
        let start = Pose2::new(0.0, 0.0, std::f32::consts::FRAC_PI_2);
        let straight = rollout(
            &checker,
            &clear,
            &costmap,
            start,
            (0.0, 0.0),
            (0.0, 0.0),
            1.5,
            &lim,
        );
        let left = rollout(
            &checker,
            &clear,
            &costmap,
            start,
            (0.0, 0.0),
            (0.0, 0.2),
            1.5,
            &lim,
        );
        assert!(!straight.collided && !left.collided);
        // The centre stays where it is: its cell's cost is the same for both.
        assert_eq!(straight.end.position(), left.end.position());
        assert!(
            left.min_clearance < straight.min_clearance - 0.02,
            "{straight:?} {left:?}"
        );
        assert!(left.max_cost > straight.max_cost, "{straight:?} {left:?}");
    }

    /// A chair in a doorway, seen from nowhere before (every cell unknown): the right rear
    /// beam on the jamb (0.23 m), the right front and middle beams on the far room (1.2 m),
    /// nothing on the left.
    fn doorway_creep(target: (f32, f32)) -> Rollout {
        doorway_creep_on(
            OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap(),
            target,
        )
    }

    fn doorway_creep_on(grid: OccupancyGrid, target: (f32, f32)) -> Rollout {
        let chair = ChairParams::default();
        let costmap = Costmap::from_grid(&grid, CostmapParams::default(), &chair).unwrap();
        let checker = FootprintChecker::new(&costmap, chair.half_extents() + Vec2::splat(0.02));
        let clear = FootprintClearance::new(chair.half_extents(), 0.05);
        let mut side = crate::planner::SideClearance::default();
        for x in [0.4, 0.0, -0.4] {
            side.left.add(x, None);
        }
        side.right.add(0.4, Some(1.2));
        side.right.add(0.0, Some(1.18));
        side.right.add(-0.4, Some(0.23));
        let lim = RolloutLimits {
            linear_accel: 1.0,
            linear_decel: 2.0,
            angular_accel: 3.0,
            horizon: 1.5,
            max_step: 0.1,
            max_displacement: 0.075,
            circumscribed: 0.64,
            check_unknown: true,
            side,
            side_half_width: 0.325,
            side_margin: 0.05,
        };
        let start = Pose2::new(0.0, 0.0, 1.4);
        rollout(
            &checker,
            &clear,
            &costmap,
            start,
            (0.0, 0.0),
            target,
            1.5,
            &lim,
        )
    }

    #[test]
    fn a_straight_creep_out_of_a_doorway_is_confirmed_though_the_rear_beam_is_on_the_jamb() {
        // The line through the rear and middle hits closes in behind the chair, through its
        // own rear corners; they sweep nothing new going straight, so only the front
        // corners need the beams, and the front beams see the far room. Before, every
        // corner was checked and the chair stood stuck in the doorway.
        let r = doorway_creep((0.15, 0.0));
        assert!(!r.collided && r.blind, "{r:?}");
        assert!(r.ir_confirmed, "{r:?}");
    }

    #[test]
    fn a_straight_creep_into_cells_a_too_near_ray_suspects_is_not_confirmed() {
        // The same creep, with a "too near" depth ray over the cells ahead of the chair
        // (heading 1.4 rad): the side beams, which look sideways, cannot confirm them.
        let p = OccupancyParams {
            mark_too_near: true,
            ..OccupancyParams::default()
        };
        let mut grid = OccupancyGrid::new(p, Vec2::ZERO).unwrap();
        let ahead = Vec2::from_angle(1.4);
        let camera = (ahead * 0.35).extend(1.1);
        grid.integrate_too_near(&[(camera, (ahead * 1.1).extend(0.9))]);
        let r = doorway_creep_on(grid, (0.15, 0.0));
        assert!(!r.collided && r.blind, "{r:?}");
        assert!(!r.ir_confirmed, "{r:?}");
    }

    #[test]
    fn a_creep_turn_that_swings_the_rear_toward_the_closing_line_is_not_confirmed() {
        // Turning left swings the rear corners out to the right, behind the rear beam,
        // where the beams' line says a wall closes in: still refused.
        let r = doorway_creep((0.15, 0.35));
        assert!(!r.collided && r.blind, "{r:?}");
        assert!(!r.ir_confirmed, "{r:?}");
    }

    /// A chair whose rear overhangs the observed area by a few centimetres (it drove off
    /// the cells it was seen from): the unknown cells its footprint overlaps where it stands
    /// make no rollout blind, any other unknown cell does.
    #[test]
    fn the_unknown_cells_the_chair_stands_on_make_no_rollout_blind_but_others_do() {
        let mut grid = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
        // Observed free: x in [-1, 2], y in [-0.8, 0.8].
        grid.clear_footprint(Pose2::new(0.5, 0.0, 0.0), Vec2::new(1.5, 0.8));
        let chair = ChairParams::default();
        let costmap = Costmap::from_grid(&grid, CostmapParams::default(), &chair).unwrap();
        let half = chair.half_extents() + Vec2::splat(0.02);
        let checker = FootprintChecker::new(&costmap, half);
        // The rear face 5 cm past x = -1.
        let start = Pose2::new(-1.05 + half.x, 0.0, 0.0);
        let (p, h) = (start.position(), start.forward());
        assert!(checker.enters_unknown_at(p, h));
        let under = checker.unknown_cells_under(p, h);
        assert!(!under.is_empty());
        assert!(under.windows(2).all(|w| w[0] < w[1]), "{under:?}");
        let g = *costmap.geometry();
        for &i in &under {
            let c = glam::UVec2::new(i % g.size.x, i / g.size.x);
            assert_eq!(costmap.cost_at(g.cell_center(c)), Some(NO_INFORMATION));
        }
        assert!(!checker.enters_unknown_beyond(p, h, &under));
        let clear = FootprintClearance::new(chair.half_extents(), 0.05);
        let lim = test_limits(true);
        let go = |target: (f32, f32), exempt: &[u32]| {
            rollout_beyond(
                &checker,
                &clear,
                &costmap,
                start,
                (0.0, 0.0),
                target,
                1.5,
                &lim,
                exempt,
            )
        };
        // Forward, into the observed area: blind only without the exception.
        assert!(!go((0.4, 0.0), &under).blind);
        assert!(go((0.4, 0.0), &[]).blind);
        // Backing up, or turning the rear corners out, reaches other unknown cells.
        assert!(go((-0.1, 0.0), &under).blind);
        assert!(go((0.0, 0.6), &under).blind);
    }

    /// The chair's limits for the rollout tests: 1.5 s horizon, 0.1 s steps.
    fn test_limits(check_unknown: bool) -> RolloutLimits {
        RolloutLimits {
            linear_accel: 1.0,
            linear_decel: 2.0,
            angular_accel: 3.0,
            horizon: 1.5,
            max_step: 0.1,
            max_displacement: 0.075,
            circumscribed: 0.62,
            check_unknown,
            side: crate::planner::SideClearance::NONE,
            side_half_width: 0.325,
            side_margin: 0.05,
        }
    }

    #[test]
    fn rollout_respects_the_acceleration_limits_and_turns_then_goes_straight() {
        let scene = Scene::parse(SCENE, "test.ron").unwrap();
        let grid =
            OccupancyGrid::from_scene(&scene, Vec2::ZERO, OccupancyParams::default()).unwrap();
        let costmap =
            Costmap::from_grid(&grid, CostmapParams::default(), &ChairParams::default()).unwrap();
        let checker = FootprintChecker::new(&costmap, ChairParams::default().half_extents());
        let clear = FootprintClearance::new(ChairParams::default().half_extents(), 0.05);
        let lim = test_limits(true);
        // From rest, target 0.5 m/s straight: 0.5 s ramp (0.125 m) then 1 s at 0.5 m/s.
        let start = Pose2::new(-0.2, -0.3, 0.0);
        let r = rollout(
            &checker,
            &clear,
            &costmap,
            start,
            (0.0, 0.0),
            (0.5, 0.0),
            1.5,
            &lim,
        );
        assert!(!r.collided);
        assert!((r.end.x - (start.x + 0.625)).abs() < 0.005, "{:?}", r.end);
        // Turning in place at 0.6 rad/s for 0.5 s, then stopping the turn: ≈ 0.3 rad less
        // the ramps (0.2 s up, 0.2 s down at 3 rad/s²: −0.06 + 0.06 = 0 net).
        let r = rollout(
            &checker,
            &clear,
            &costmap,
            start,
            (0.0, 0.0),
            (0.0, 0.6),
            0.5,
            &lim,
        );
        assert!((r.end.theta - 0.3).abs() < 0.03, "{:?}", r.end);
        // Driving south into the long box (its north face at y = −0.94) collides once the
        // padded front reaches it, not before.
        let south = Pose2::new(0.1, -0.1, -std::f32::consts::FRAC_PI_2);
        let r = rollout(
            &checker,
            &clear,
            &costmap,
            south,
            (0.0, 0.0),
            (0.8, 0.0),
            1.5,
            &lim,
        );
        assert!(r.collided, "{r:?}");
        assert!(
            r.end.y - 0.525 < -0.9 + 0.01 && r.end.y - 0.525 > -0.95 - 0.08,
            "{:?}",
            r.end
        );
    }

    #[test]
    fn a_scan_point_ahead_of_a_corner_stops_the_rollouts_that_reach_it_and_not_the_others() {
        let lim = test_limits(false);
        let half = ChairParams::default().half_extents();
        let start = Pose2::new(0.0, 0.0, 0.0);
        // 0.2 m ahead of the front-right corner: straight on reaches it, a left turn in
        // place swings the front away from it, and reversing leaves it.
        let post = [Vec2::new(half.x + 0.2, -half.y + 0.05)];
        let hits = |target, turn| hits_points(start, (0.0, 0.0), target, turn, &lim, half, &post);
        assert!(hits((0.5, 0.0), 1.5));
        assert!(!hits((0.0, 0.6), 1.5));
        assert!(!hits((-0.2, 0.0), 1.5));
        // A point the footprint already covers is contact, not a reason to refuse the way out.
        let under = [Vec2::new(half.x - 0.01, 0.0)];
        assert!(!hits_points(
            start,
            (0.0, 0.0),
            (-0.2, 0.0),
            1.5,
            &lim,
            half,
            &under
        ));
        assert!(!hits_points(
            start,
            (0.0, 0.0),
            (0.5, 0.0),
            1.5,
            &lim,
            half,
            &[]
        ));
    }
}
