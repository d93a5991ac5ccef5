//! The rolling occupancy grid: a window centred on the chair, fused from the depth
//! camera's (decimated) point cloud and the IR range sensors, in log-odds.
//!
//! Like move_base's local costmap (`rolling_window: true`, 6 m × 6 m at 5 cm) the window's
//! axes are world-aligned and its origin moves in whole cells ([`OccupancyGrid::recenter`]),
//! so cells keep their place on the floor while the chair moves under them.
//!
//! # Cell states
//! Every cell is either **unknown** (never observed, or forgotten after a long time
//! unobserved) or **known** with an occupancy probability in `[0, 1]`. Unknown is a
//! separate state, not "probability 0.5": the costmap turns it into its no-information
//! cost (255) and the features ignore it.
//!
//! # Update rules
//! - Depth points with height `z` in the obstacle band `[obstacle_min_z, obstacle_max_z]`
//!   (0.05 m above the floor up to the chair's height, 1.35 m) *mark* their cell (one hit
//!   per cell per scan, however many points fall in it: the points of one wall column are
//!   not independent evidence). Points below the band (floor) and above it (lintels,
//!   ceilings) never mark.
//! - Every in-band point, and every floor point when `clear_from_floor_points` is set,
//!   *clears* the cells on the straight line from the sensor toward it (Amanatides–Woo
//!   traversal). Rays are traced once per azimuth bin (bins at most one cell wide at the
//!   4 m range), to the bin's farthest point, which crosses the cells its neighbours
//!   would; this keeps a decimated Kinect scan well under a millisecond. A cell both hit
//!   and crossed in the same scan counts as hit (hits win), so a low box seen over by a
//!   ray to the wall behind it stays marked.
//! - **Height-aware clearing** ([`OccupancyParams::height_aware_clearing`], on by default):
//!   a cell with occupied evidence keeps the height of the highest hit it holds (its
//!   *top*); a ray from a sensor of known height ([`OccupancyGrid::integrate_depth_from`],
//!   [`OccupancyGrid::integrate_ir_at`]) that passes over the cell more than
//!   [`OVER_TOP_MARGIN_M`] above that top clears nothing there — it would have hit the
//!   obstacle had the obstacle reached its height, so it says nothing of the column below
//!   it. Without it the camera (1.1 m up, 0.8 m minimum range) erased a 1 m post the moment
//!   the post entered its blind zone: the rays to the clutter behind passed over its top,
//!   and the planner drove the chair into it (BARN, 17 of 100 worlds collided).
//! - An IR ray with a range marks its hit cell and clears before it; an out-of-range ray
//!   (`range: None`) clears up to `ir_clearing_range` (default: its max range), marks
//!   nothing. A cell with occupied evidence is lowered only within
//!   [`OccupancyParams::ir_occupied_clearing_m`] of the ray's hit, and never by a ray
//!   without a return: a thin beam crossing a cell says only that its line is free.
//! - Non-finite points, origins, directions or ranges are counted and dropped: they never
//!   reach the grid.
//! - **Sub-cell detail** ([`OccupancyParams::sub_cell_detail`]): a cell also remembers which
//!   of its 4 × 4 sub-cells ([`DETAIL_SUBCELLS`], 1.25 cm at 5 cm) its hits fell in
//!   ([`OccupancyGrid::detail`]). [`OccupancyGrid::integrate_depth_detailed`] takes them from
//!   the camera's points before the voxel filter (dense: 6 mm apart at 1 m), an IR hit from
//!   the last [`OccupancyParams::ir_hit_depth_m`] of its beam. A cell marked without such
//!   evidence (a voxel centroid alone, an IR reading nearer than the minimum range) is
//!   [`DETAIL_FULL`]: solid throughout, as every cell was before. Detail only adds sub-cells
//!   while the cell is known (a superset is conservative) and is dropped when it is
//!   forgotten. The footprint check (`planner::dwa`) reads it, and so does clearing:
//! - **Clearing through the detail** ([`OccupancyParams::clear_through_detail`], off by
//!   default): a ray clears a cell with occupied evidence and recorded sub-cells only where
//!   it crosses one of those sub-cells; one that crosses the cell only through its free part
//!   (beside a jamb's corner, a post's edge) says nothing of where the hits fell. Without
//!   it, rays passing a jamb's corner on the hallway side erased the corner's cell, and a
//!   guarded stress run (issue 13, `hallway-13-0138`) met the jamb where the map, the
//!   monitor and the guard held nothing. A cell solid throughout is cleared by any ray. It
//!   is off because the collision monitor, on whole cells, then stops the chair at the kept
//!   edges of doors it must pass (see the parameter).
//! - [`OccupancyGrid::decay`] pulls every known cell's log-odds toward 0 (probability 0.5)
//!   with half-life `decay_half_life`, and a cell whose evidence falls below
//!   `forget_log_odds` becomes unknown again. With the defaults (4 s half-life, log-odds
//!   clamped at +3.5) a saturated wall cell stays occupied for about 10 s after it was last
//!   seen, which covers a door jamb leaving the camera's 57° view about 1 m before the door
//!   and the 2–3 s (at 0.3–0.6 m/s) the chair's 1.05 m body needs to pass it; the side IR
//!   sensors refresh the jambs meanwhile.
//! - **The hold zone** ([`OccupancyParams::hold_radius_m`] around the chair's centre, given
//!   by the caller; off by default, see the parameter for what it measured): cells there
//!   neither decay ([`OccupancyGrid::decay_holding`]) nor
//!   are cleared by depth rays ([`OccupancyGrid::integrate_depth_detailed`]); the IR still
//!   mark and clear them, and depth points still mark them. The camera sees nothing nearer
//!   than its minimum range and nothing beside the chair, and its rays pass there at about
//!   its own height, so they say nothing of a low box standing below them. Without the zone,
//!   a chair held against a box for longer than decay keeps an obstacle forgot it, or erased
//!   it with rays to the wall behind, and the guard let a pushing user creep into it.
//!
//! ```
//! use blendchair::perception::occupancy::{CellState, IrRay, OccupancyGrid, OccupancyParams};
//! use glam::{Vec2, Vec3};
//! let mut g = OccupancyGrid::new(OccupancyParams::default(), Vec2::ZERO).unwrap();
//! // A wall 2 m ahead, seen by a column of depth points.
//! let pts: Vec<Vec3> = (0..10).map(|i| Vec3::new(2.0, 0.0, 0.1 * i as f32 + 0.1)).collect();
//! for _ in 0..3 {
//!     g.integrate_depth(Vec2::ZERO, &pts);
//! }
//! assert_eq!(g.state_at(Vec2::new(2.0, 0.0)), Some(CellState::Occupied));
//! assert_eq!(g.state_at(Vec2::new(1.0, 0.0)), Some(CellState::Free));
//! assert_eq!(g.state_at(Vec2::new(-1.0, 1.0)), Some(CellState::Unknown));
//! ```
//!
//! The grid update (fusion) is here; the private modules `params` hold its parameters
//! ([`OccupancyParams`]), `export` the PGM and CSV writers ([`OccupancyGrid::write_pgm`],
//! [`OccupancyGrid::write_csv`]) and `rasterize` the ground-truth grid of a scene
//! ([`OccupancyGrid::from_scene`]).

mod export;
mod params;
mod rasterize;

pub(crate) use export::pgm_bytes;
pub use params::{KEEP_AROUND_CHAIR_M, OccupancyParams};

use glam::{UVec2, Vec2, Vec3};

use super::grid::{GridGeometry, traverse_segment};
use crate::error::InputError;

/// Sub-cells along each side of a cell in [`OccupancyGrid::detail`]: 4 × 4 bits of a `u16`.
pub const DETAIL_SUBCELLS: u32 = 4;
/// The detail of a cell known only to be occupied somewhere (every sub-cell set); a cell's
/// detail 0 (nothing recorded) means the same to its readers.
pub const DETAIL_FULL: u16 = u16::MAX;

/// How far above a cell's top a ray must pass to leave the cell as it is, m
/// ([`OccupancyParams::height_aware_clearing`]): the costmap's 5 cm voxel filter puts a hit
/// up to a voxel below the surface it came from, and the ray's height at the cell is taken
/// at the cell centre's projection onto it.
pub const OVER_TOP_MARGIN_M: f32 = 0.05;

/// Reach buckets per azimuth bin for height-aware clearing (0.25 m each at the camera's 4 m):
/// one ray per bin is traced, to its farthest point, but a cell it crosses counts as passed
/// at the height of the lowest of the bin's rays known to reach past it — those ending in
/// a bucket that starts at or beyond the cell. Without them the traced ray, usually one to
/// the clutter far behind at about the camera's height, stood for the floor rays of the
/// same bearing too and cleared far less: on BARN's 100 worlds the chair timed out in 33
/// runs without them and in 25 with them.
const REACH_BUCKETS: usize = 16;

/// Whether the segment from `a` to `b` (cell units) crosses one of the sub-cells `bits`
/// records of cell `c` (a slab test against each sub-cell's square).
fn segment_crosses_subcells(a: Vec2, b: Vec2, c: UVec2, bits: u16) -> bool {
    let n = DETAIL_SUBCELLS;
    let q = 1.0 / n as f32;
    let d = b - a;
    let mut rest = bits;
    while rest != 0 {
        let k = rest.trailing_zeros();
        rest &= rest - 1;
        let lo = c.as_vec2() + Vec2::new((k % n) as f32, (k / n) as f32) * q;
        let hi = lo + Vec2::splat(q);
        let (mut t0, mut t1) = (0.0f32, 1.0f32);
        let mut inside = true;
        for (p, dd, l, h) in [(a.x, d.x, lo.x, hi.x), (a.y, d.y, lo.y, hi.y)] {
            if dd.abs() < 1e-9 {
                inside &= p >= l && p <= h;
            } else {
                let (s0, s1) = ((l - p) / dd, (h - p) / dd);
                t0 = t0.max(s0.min(s1));
                t1 = t1.min(s0.max(s1));
            }
        }
        if inside && t0 <= t1 {
            return true;
        }
    }
    false
}

/// The bit of the sub-cell holding cell-unit position `u` (`u` inside the cell `c`).
fn detail_bit(u: Vec2, c: UVec2) -> u16 {
    let n = DETAIL_SUBCELLS as f32;
    let sx = (((u.x - c.x as f32) * n) as u32).min(DETAIL_SUBCELLS - 1);
    let sy = (((u.y - c.y as f32) * n) as u32).min(DETAIL_SUBCELLS - 1);
    1 << (sy * DETAIL_SUBCELLS + sx)
}

/// One IR range reading as a ray in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IrRay {
    /// Sensor position on the floor plan (world), metres.
    pub origin: Vec2,
    /// Unit direction of the beam (world).
    pub direction: Vec2,
    /// Measured range, metres; `None` when nothing is within `max_range`.
    pub range: Option<f32>,
    /// The sensor's maximum range, metres (1.5 m for the chair's IR sensors).
    pub max_range: f32,
}

/// What is known about a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CellState {
    /// Never observed (or forgotten).
    Unknown,
    /// Observed, occupancy below the threshold.
    Free,
    /// Observed, occupancy at or above the threshold.
    Occupied,
}

/// Counts from one integration call.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ScanStats {
    /// Cells marked (hit) in this scan.
    pub marked_cells: usize,
    /// Cells cleared (passed through) in this scan.
    pub cleared_cells: usize,
    /// Inputs dropped because they were NaN or infinite (or the origin was).
    pub rejected: usize,
    /// Finite inputs outside the band or the range, which only cleared or did nothing.
    pub ignored: usize,
}

/// The rolling log-odds occupancy grid. See the module documentation.
#[derive(Debug, Clone)]
pub struct OccupancyGrid {
    params: OccupancyParams,
    geom: GridGeometry,
    log_odds: Vec<f32>,
    known: Vec<bool>,
    occupied_log_odds: f32,
    hit_stamp: Vec<u32>,
    clear_stamp: Vec<u32>,
    /// Per cell: the sub-cells its hits fell in (see the module documentation).
    detail: Vec<u16>,
    /// Per cell: the sub-cells this scan's detail points fell in, valid where
    /// `detail_stamp` is the scan's number.
    scan_detail: Vec<u16>,
    detail_stamp: Vec<u32>,
    scratch_detail: Vec<u16>,
    /// Per cell: the height of the highest hit it holds while it has occupied evidence
    /// (log-odds > 0), metres; +∞ where a hit's height was not known (see
    /// [`OccupancyParams::height_aware_clearing`]).
    top: Vec<f32>,
    scratch_top: Vec<f32>,
    /// Per cell: how strongly a "too near" depth ray suspects something stands on it while it
    /// is unknown (see [`Self::integrate_too_near`]); it decays like evidence, and means
    /// nothing once the cell is observed.
    suspect: Vec<f32>,
    scratch_suspect: Vec<f32>,
    /// Per azimuth bin: (scan stamp, farthest squared distance, its end point, the end's
    /// height).
    bins: Vec<(u32, f32, Vec2, f32)>,
    /// Per azimuth bin and reach bucket ([`REACH_BUCKETS`]): the least slope (dz per metre)
    /// of the scan's rays in the bin ending in that bucket (height-aware clearing).
    slopes: Vec<f32>,
    touched: Vec<u32>,
    scratch_log_odds: Vec<f32>,
    scratch_known: Vec<bool>,
    scan: u32,
    revision: u64,
}

impl OccupancyGrid {
    /// An all-unknown grid centred on `center` (world, metres).
    pub fn new(params: OccupancyParams, center: Vec2) -> Result<Self, InputError> {
        params.validate()?;
        let n = params.cells_per_side();
        let geom = GridGeometry::centered(center, UVec2::splat(n), params.resolution);
        let len = geom.len();
        Ok(Self {
            params,
            geom,
            log_odds: vec![0.0; len],
            known: vec![false; len],
            occupied_log_odds: logit(params.occupied_threshold),
            hit_stamp: vec![0; len],
            clear_stamp: vec![0; len],
            detail: vec![0; len],
            scan_detail: vec![0; len],
            detail_stamp: vec![0; len],
            scratch_detail: vec![0; len],
            top: vec![f32::INFINITY; len],
            scratch_top: vec![f32::INFINITY; len],
            suspect: vec![0.0; len],
            scratch_suspect: vec![0.0; len],
            bins: vec![(0, 0.0, Vec2::ZERO, 0.0); azimuth_bins(&params)],
            slopes: vec![f32::INFINITY; azimuth_bins(&params) * REACH_BUCKETS],
            touched: Vec::new(),
            scratch_log_odds: vec![0.0; len],
            scratch_known: vec![false; len],
            scan: 0,
            revision: 1,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &OccupancyParams {
        &self.params
    }

    /// The window's geometry.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geom
    }

    /// A number that changes whenever the grid's contents or placement change.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Moves the window so that it is centred on `center` (snapped to whole cells). Cells
    /// still inside keep their contents; cells that leave are dropped and the cells that
    /// enter are unknown. A non-finite centre is ignored.
    pub fn recenter(&mut self, center: Vec2) {
        if !center.is_finite() {
            return;
        }
        let new_origin = self.geom.origin_for_center(center);
        let shift = new_origin - self.geom.origin_cell;
        if shift == glam::IVec2::ZERO {
            return;
        }
        let (w, h) = (self.geom.size.x as i32, self.geom.size.y as i32);
        let (lo, kn, de, to, su) = (
            &mut self.scratch_log_odds,
            &mut self.scratch_known,
            &mut self.scratch_detail,
            &mut self.scratch_top,
            &mut self.scratch_suspect,
        );
        lo.fill(0.0);
        kn.fill(false);
        de.fill(0);
        to.fill(f32::INFINITY);
        su.fill(0.0);
        if shift.x.abs() < w && shift.y.abs() < h {
            // New cell (x, y) is old cell (x + shift.x, y + shift.y).
            let x0 = 0.max(-shift.x);
            let x1 = w.min(w - shift.x);
            for y in 0.max(-shift.y)..h.min(h - shift.y) {
                let dst = (y * w + x0) as usize;
                let src = ((y + shift.y) * w + x0 + shift.x) as usize;
                let n = (x1 - x0) as usize;
                lo[dst..dst + n].copy_from_slice(&self.log_odds[src..src + n]);
                kn[dst..dst + n].copy_from_slice(&self.known[src..src + n]);
                de[dst..dst + n].copy_from_slice(&self.detail[src..src + n]);
                to[dst..dst + n].copy_from_slice(&self.top[src..src + n]);
                su[dst..dst + n].copy_from_slice(&self.suspect[src..src + n]);
            }
        }
        std::mem::swap(&mut self.log_odds, &mut self.scratch_log_odds);
        std::mem::swap(&mut self.known, &mut self.scratch_known);
        std::mem::swap(&mut self.detail, &mut self.scratch_detail);
        std::mem::swap(&mut self.top, &mut self.scratch_top);
        std::mem::swap(&mut self.suspect, &mut self.scratch_suspect);
        // Stamps now refer to other cells, but they only ever match the current scan's
        // number, and the next scan gets a new one.
        self.geom.origin_cell = new_origin;
        self.revision += 1;
    }

    fn next_scan(&mut self) -> u32 {
        if self.scan == u32::MAX {
            self.hit_stamp.fill(0);
            self.clear_stamp.fill(0);
            self.detail_stamp.fill(0);
            self.bins.iter_mut().for_each(|b| b.0 = 0);
            self.scan = 0;
        }
        self.scan += 1;
        self.scan
    }

    /// Marks cell `i` hit in `scan` at height `z` (+∞ when not known), its detail widened by
    /// `bits` ([`DETAIL_FULL`] when the hit's place in the cell is not known).
    fn mark(&mut self, i: usize, scan: u32, bits: u16, z: f32, stats: &mut ScanStats) {
        self.detail[i] |= if self.params.sub_cell_detail {
            bits
        } else {
            DETAIL_FULL
        };
        // The cell's top: the highest hit since it last had no occupied evidence.
        let fresh = !self.known[i] || self.log_odds[i] <= 0.0;
        self.top[i] = if fresh { z } else { self.top[i].max(z) };
        if self.hit_stamp[i] != scan {
            self.hit_stamp[i] = scan;
            let l = if self.known[i] { self.log_odds[i] } else { 0.0 };
            self.log_odds[i] = (l + self.params.hit_log_odds).min(self.params.max_log_odds);
            self.known[i] = true;
            stats.marked_cells += 1;
        }
    }

    /// Whether cell `i`'s centre lies in the hold zone `(centre, radius)`.
    fn hold_test(&self, hold: Option<(Vec2, f32)>) -> impl Fn(usize) -> bool + use<> {
        let (w, origin, res) = (
            self.geom.size.x as usize,
            self.geom.origin_cell.as_vec2(),
            self.geom.resolution,
        );
        let (centre, r2) = hold
            .filter(|(c, r)| c.is_finite() && *r > 0.0)
            .map_or((Vec2::ZERO, -1.0), |(c, r)| (c, r * r));
        move |i: usize| {
            r2 >= 0.0 && {
                let c =
                    (origin + Vec2::new((i % w) as f32, (i / w) as f32) + Vec2::splat(0.5)) * res;
                c.distance_squared(centre) <= r2
            }
        }
    }

    /// Clears the cells on the segment from `a` to `b` (its last cell too with
    /// `include_last`), leaving the cells `held` says to keep as they are, and those with
    /// occupied evidence that `keep_occupied` says to keep; `height` gives the lowest height
    /// (m) at which the scan's rays passed over a floor-plan point, where known, for
    /// [`OccupancyParams::height_aware_clearing`].
    #[allow(clippy::too_many_arguments)]
    fn clear_along_except(
        &mut self,
        a: Vec2,
        b: Vec2,
        height: Option<&dyn Fn(Vec2) -> f32>,
        include_last: bool,
        scan: u32,
        stats: &mut ScanStats,
        held: impl Fn(usize) -> bool,
        keep_occupied: impl Fn(usize) -> bool,
    ) {
        let miss = self.params.miss_log_odds;
        let lo = self.params.min_log_odds;
        let geom = self.geom;
        let height = height.filter(|_| self.params.height_aware_clearing);
        let (log_odds, known, hit_stamp, clear_stamp, top, detail) = (
            &mut self.log_odds,
            &mut self.known,
            &self.hit_stamp,
            &mut self.clear_stamp,
            &self.top,
            &self.detail,
        );
        let through_detail = self.params.clear_through_detail && self.params.sub_cell_detail;
        let (ua, ub) = (geom.to_cell_units(a), geom.to_cell_units(b));
        // Whether the segment misses every recorded sub-cell of cell `i` (only asked of a
        // cell with occupied evidence).
        let misses_detail = |i: usize| -> bool {
            let bits = detail[i];
            through_detail
                && bits != 0
                && bits != DETAIL_FULL
                && !segment_crosses_subcells(ua, ub, geom.cell(i), bits)
        };
        // Whether the rays passed over what cell `i` holds: their lowest height over its
        // centre above the cell's top by more than the margin.
        let passes_over = |i: usize, top: f32| -> bool {
            height.is_some_and(|h| h(geom.cell_center(geom.cell(i))) > top + OVER_TOP_MARGIN_M)
        };
        traverse_segment(&geom, a, b, include_last, |i| {
            if hit_stamp[i] != scan
                && clear_stamp[i] != scan
                && !held(i)
                && !(known[i]
                    && log_odds[i] > 0.0
                    && (passes_over(i, top[i]) || misses_detail(i) || keep_occupied(i)))
            {
                clear_stamp[i] = scan;
                let l = if known[i] { log_odds[i] } else { 0.0 };
                log_odds[i] = (l + miss).max(lo);
                known[i] = true;
                stats.cleared_cells += 1;
            }
        });
    }

    /// Fuses one depth scan: world-frame points (z = height above the floor, already
    /// voxel-decimated) seen from the sensor at `origin` (world floor-plan position). The
    /// cells it marks are solid throughout ([`DETAIL_FULL`]): see
    /// [`Self::integrate_depth_detailed`].
    pub fn integrate_depth(&mut self, origin: Vec2, points: &[Vec3]) -> ScanStats {
        self.integrate_depth_detailed(origin, points, &[], None)
    }

    /// [`Self::integrate_depth`], with the scan's points before the voxel filter (`detail`,
    /// world frame): a cell the scan marks records the sub-cells its in-band, in-range
    /// `detail` points fell in, or is solid throughout when none did. The scan's rays clear
    /// nothing in the hold zone `hold = (centre, radius)` (the chair and
    /// [`OccupancyParams::hold_radius_m`]; it still marks there): a ray passes there at about
    /// the camera's height, to something beyond its minimum range, and says nothing of a box
    /// standing lower beside the chair — the one the chair is up against, seen over toward the
    /// wall behind it, was otherwise erased.
    pub fn integrate_depth_detailed(
        &mut self,
        origin: Vec2,
        points: &[Vec3],
        detail: &[Vec3],
        hold: Option<(Vec2, f32)>,
    ) -> ScanStats {
        self.integrate_depth_scan(origin, None, points, detail, hold)
    }

    /// [`Self::integrate_depth_detailed`] from a sensor at height `origin.z` above the
    /// floor: each clearing ray knows its height along the way, and does not clear a cell
    /// it passed over — above the highest hit that cell holds (see
    /// [`OccupancyParams::height_aware_clearing`]).
    pub fn integrate_depth_from(
        &mut self,
        origin: Vec3,
        points: &[Vec3],
        detail: &[Vec3],
        hold: Option<(Vec2, f32)>,
    ) -> ScanStats {
        let z = origin.z.is_finite().then_some(origin.z);
        self.integrate_depth_scan(origin.truncate(), z, points, detail, hold)
    }

    fn integrate_depth_scan(
        &mut self,
        origin: Vec2,
        origin_z: Option<f32>,
        points: &[Vec3],
        detail: &[Vec3],
        hold: Option<(Vec2, f32)>,
    ) -> ScanStats {
        let mut stats = ScanStats::default();
        if !origin.is_finite() {
            stats.rejected = points.len();
            return stats;
        }
        let scan = self.next_scan();
        let p = self.params;
        let range2 = p.depth_max_range * p.depth_max_range;
        let in_band = |q: &Vec3| {
            q.is_finite()
                && q.z >= p.obstacle_min_z
                && q.z <= p.obstacle_max_z
                && q.truncate().distance_squared(origin) <= range2
        };
        if p.sub_cell_detail {
            for q in detail.iter().filter(|q| in_band(q)) {
                let u = self.geom.to_cell_units(q.truncate());
                if let Some(c) = self.geom.cell_of(q.truncate()) {
                    let i = self.geom.index(c);
                    if self.detail_stamp[i] != scan {
                        self.detail_stamp[i] = scan;
                        self.scan_detail[i] = 0;
                    }
                    self.scan_detail[i] |= detail_bit(u, c);
                }
            }
        }
        // Marking first, so that clearing in the same scan never erases a hit.
        for q in points {
            if !q.is_finite() {
                stats.rejected += 1;
                continue;
            }
            let xy = q.truncate();
            if q.z < p.obstacle_min_z
                || q.z > p.obstacle_max_z
                || xy.distance_squared(origin) > range2
            {
                stats.ignored += 1;
                continue;
            }
            if let Some(c) = self.geom.cell_of(xy) {
                let i = self.geom.index(c);
                let bits = if self.detail_stamp[i] == scan {
                    self.scan_detail[i]
                } else {
                    DETAIL_FULL
                };
                self.mark(i, scan, bits, q.z, &mut stats);
            }
        }
        // Clearing: one ray per azimuth bin, to the bin's farthest point. Bins are narrow
        // enough (`resolution / depth_max_range` radians at most) that neighbouring rays
        // in a bin would cross the same cells, and the hits of this scan are protected,
        // so this clears what tracing every point would, at a fraction of the cost.
        let bins = self.bins.len();
        let bucket = p.depth_max_range / REACH_BUCKETS as f32;
        for q in points {
            if !q.is_finite() || q.z > p.obstacle_max_z {
                continue;
            }
            if q.z < p.obstacle_min_z && !p.clear_from_floor_points {
                continue;
            }
            let d = q.truncate() - origin;
            let len2 = d.length_squared();
            if len2 < 1e-12 {
                continue;
            }
            let z0 = origin_z.unwrap_or(0.0);
            let (end, len2, z) = if len2 > range2 {
                let f = p.depth_max_range / len2.sqrt();
                (origin + d * f, range2, z0 + (q.z - z0) * f)
            } else {
                (q.truncate(), len2, q.z)
            };
            let b = ((pseudo_angle(d) * 0.25 * bins as f32) as usize).min(bins - 1);
            let slot = &mut self.bins[b];
            if slot.0 != scan {
                *slot = (scan, len2, end, z);
                self.touched.push(b as u32);
                if origin_z.is_some() {
                    self.slopes[b * REACH_BUCKETS..(b + 1) * REACH_BUCKETS].fill(f32::INFINITY);
                }
            } else if len2 > slot.1 {
                slot.1 = len2;
                slot.2 = end;
                slot.3 = z;
            }
            if origin_z.is_some() {
                // The ray's slope, kept per reach bucket (the least in each).
                let len = len2.sqrt();
                let k = ((len / bucket) as usize).min(REACH_BUCKETS - 1);
                let s = &mut self.slopes[b * REACH_BUCKETS + k];
                *s = s.min((z - z0) / len.max(1e-6));
            }
        }
        let touched = std::mem::take(&mut self.touched);
        let held = self.hold_test(hold);
        let mut slopes = std::mem::take(&mut self.slopes);
        for &b in &touched {
            let (_, len2, end, z) = self.bins[b as usize];
            let Some(z0) = origin_z else {
                self.clear_along_except(origin, end, None, true, scan, &mut stats, &held, |_| {
                    false
                });
                continue;
            };
            // The least slope of the bin's rays reaching at least each bucket's start.
            let table = &mut slopes[b as usize * REACH_BUCKETS..(b as usize + 1) * REACH_BUCKETS];
            for k in (0..REACH_BUCKETS - 1).rev() {
                table[k] = table[k].min(table[k + 1]);
            }
            let table: &[f32] = table;
            let len = len2.sqrt();
            let slope = if len > 1e-6 { (z - z0) / len } else { 0.0 };
            // The lowest ray over a point at distance r: the traced one (which reaches every
            // cell it crosses), or any of the bin's rays that reach past r — those of the
            // buckets starting at or beyond it.
            let lowest = |c: Vec2| {
                let r = c.distance(origin);
                let k = (r / bucket).ceil() as usize;
                let s = if k < REACH_BUCKETS {
                    slope.min(table[k])
                } else {
                    slope
                };
                z0 + s * r
            };
            self.clear_along_except(
                origin,
                end,
                Some(&lowest),
                true,
                scan,
                &mut stats,
                &held,
                |_| false,
            );
        }
        self.slopes = slopes;
        self.touched = touched;
        self.touched.clear();
        self.revision += 1;
        stats
    }

    /// Whether the "too near" stretch from `a` to `b` is finite and stays inside the obstacle
    /// band (counted in `stats` as rejected or ignored when not): one that leaves it may have
    /// met the floor, or something too high to hit.
    fn in_band(&self, a: Vec3, b: Vec3, stats: &mut ScanStats) -> bool {
        if !(a.is_finite() && b.is_finite()) {
            stats.rejected += 1;
            return false;
        }
        let (lo, hi) = (self.params.obstacle_min_z, self.params.obstacle_max_z);
        if a.z.min(b.z) < lo || a.z.max(b.z) > hi {
            stats.ignored += 1;
            return false;
        }
        true
    }

    /// Fuses the depth rays that returned "too near": each `(a, b)` is a ray's stretch from
    /// the sensor (`a`, world frame, z above the floor) to its point at the minimum range
    /// (`b`), on which something stands, where exactly not known. A stretch that leaves the
    /// obstacle band (where the floor, or something too high to hit, may be what it met) is
    /// skipped, and so is one that crosses an occupied cell (what it met is in the map
    /// already: a wall beside the chair, seen before or by the IR). The unknown cells under
    /// the others become *suspect* ([`Self::is_suspect`]): still unknown to everything else,
    /// but no sensor may confirm a blind sweep into them (the planner's
    /// [`crate::planner::UnknownSweepParams`]). A suspicion decays as evidence does and ends
    /// when the cell is observed. Nothing is done with
    /// [`OccupancyParams::mark_too_near`] off.
    pub fn integrate_too_near(&mut self, stretches: &[(Vec3, Vec3)]) -> ScanStats {
        let mut stats = ScanStats::default();
        if !self.params.mark_too_near {
            stats.ignored = stretches.len();
            return stats;
        }
        let geom = self.geom;
        let mut cells = Vec::new();
        for &(a, b) in stretches {
            if !self.in_band(a, b, &mut stats) {
                continue;
            }
            cells.clear();
            traverse_segment(&geom, a.truncate(), b.truncate(), true, |i| cells.push(i));
            // An occupied cell on the stretch explains the return: nothing is suspected.
            if cells
                .iter()
                .any(|&i| self.state_index(i) == CellState::Occupied)
            {
                stats.ignored += 1;
                continue;
            }
            for &i in cells.iter().filter(|&&i| !self.known[i]) {
                if self.suspect[i] <= 0.0 {
                    stats.marked_cells += 1;
                }
                self.suspect[i] = self.params.hit_log_odds;
            }
        }
        self.revision += 1;
        stats
    }

    /// Reaffirms what the depth rays that returned "too near" met
    /// ([`OccupancyParams::reaffirm_too_near`]; nothing with it off): for each stretch `(a, b)`
    /// (as [`Self::integrate_too_near`] takes them) that stays in the obstacle band, the first
    /// occupied cell along it whose recorded sub-cells it crosses (any part of a cell solid
    /// throughout) counts as hit in a scan of its own — its height and sub-cells unchanged.
    /// The return says something stands on that stretch, and the occupied cell nearest the
    /// sensor is what the map says it is; without this, an obstacle inside the camera's
    /// minimum range is seen by no ray, while rays to the floor past its sides, crossing the
    /// free part of its cells, erase it cell by cell.
    pub fn reaffirm_too_near(&mut self, stretches: &[(Vec3, Vec3)]) -> ScanStats {
        let mut stats = ScanStats::default();
        if !self.params.reaffirm_too_near {
            stats.ignored = stretches.len();
            return stats;
        }
        let geom = self.geom;
        let scan = self.next_scan();
        let mut first = Vec::new();
        for &(a, b) in stretches {
            if !self.in_band(a, b, &mut stats) {
                continue;
            }
            let (ua, ub) = (
                geom.to_cell_units(a.truncate()),
                geom.to_cell_units(b.truncate()),
            );
            let mut found = None;
            traverse_segment(&geom, a.truncate(), b.truncate(), true, |i| {
                // A cell whose recorded hits the stretch misses (it crosses the cell's free
                // part, beside a wall's staircase of cells) does not explain the return.
                let bits = self.detail[i];
                if found.is_none()
                    && self.state_index(i) == CellState::Occupied
                    && (bits == 0
                        || bits == DETAIL_FULL
                        || segment_crosses_subcells(ua, ub, geom.cell(i), bits))
                {
                    found = Some(i);
                }
            });
            match found {
                Some(i) => first.push(i),
                None => stats.ignored += 1,
            }
        }
        for i in first {
            let top = self.top[i];
            self.mark(i, scan, 0, top, &mut stats);
        }
        self.revision += 1;
        stats
    }

    /// Whether cell `c` is unknown and suspected ([`Self::integrate_too_near`]).
    pub fn is_suspect(&self, c: UVec2) -> bool {
        self.suspect_index(self.geom.index(c))
    }

    fn suspect_index(&self, i: usize) -> bool {
        !self.known[i] && self.suspect[i] > 0.0
    }

    /// [`Self::is_suspect`] of the cell holding `p`; `None` off the window.
    pub fn is_suspect_at(&self, p: Vec2) -> Option<bool> {
        self.geom.cell_of(p).map(|c| self.is_suspect(c))
    }

    /// Fuses one set of IR readings (at a height not known: their hits can be cleared by
    /// any ray, and they clear whatever they pass).
    pub fn integrate_ir(&mut self, rays: &[IrRay]) -> ScanStats {
        self.integrate_ir_scan(rays, None, true)
    }

    /// [`Self::integrate_ir`] for beams level at `height` above the floor (m): their hits
    /// hold that height as the cell's top, and they pass over nothing lower (see
    /// [`OccupancyParams::height_aware_clearing`]).
    pub fn integrate_ir_at(&mut self, rays: &[IrRay], height: f32) -> ScanStats {
        self.integrate_ir_scan(rays, height.is_finite().then_some(height), true)
    }

    /// [`Self::integrate_ir_at`] without clearing: each beam marks its hit and clears
    /// nothing it passes (a laser scan, [`crate::sensors::lidar::LidarParams::clearing`]).
    pub fn mark_ir_hits_at(&mut self, rays: &[IrRay], height: f32) -> ScanStats {
        self.integrate_ir_scan(rays, height.is_finite().then_some(height), false)
    }

    fn integrate_ir_scan(
        &mut self,
        rays: &[IrRay],
        height: Option<f32>,
        clearing: bool,
    ) -> ScanStats {
        let mut stats = ScanStats::default();
        let scan = self.next_scan();
        let valid = |r: &IrRay| -> Option<(Vec2, Vec2)> {
            let ok = r.origin.is_finite()
                && r.direction.is_finite()
                && r.max_range.is_finite()
                && r.max_range > 0.0
                && r.range.is_none_or(|x| x.is_finite() && x >= 0.0);
            let dir = r.direction.try_normalize()?;
            ok.then_some((r.origin, dir))
        };
        for r in rays {
            let Some((o, dir)) = valid(r) else {
                stats.rejected += 1;
                continue;
            };
            match r.range {
                Some(range) if range <= r.max_range => {
                    let hit = o + dir * range;
                    if let Some(c) = self.geom.cell_of(hit) {
                        let i = self.geom.index(c);
                        let bits = self.ir_detail(o, dir, range, c);
                        self.mark(i, scan, bits, height.unwrap_or(f32::INFINITY), &mut stats);
                    }
                }
                _ => stats.ignored += 1,
            }
        }
        let level_at = |_: Vec2| height.unwrap_or(0.0);
        let level: Option<&dyn Fn(Vec2) -> f32> = height.map(|_| &level_at as &dyn Fn(Vec2) -> f32);
        let occupied_reach = self.params.ir_occupied_clearing_m;
        let geom = self.geom;
        for r in rays.iter().filter(|_| clearing) {
            let Some((o, dir)) = valid(r) else { continue };
            match r.range {
                Some(range) if range <= r.max_range => {
                    let hit = o + dir * range;
                    // A cell with occupied evidence is lowered only near the hit.
                    let keep = |i: usize| {
                        occupied_reach.is_some_and(|d| {
                            geom.cell_center(geom.cell(i)).distance_squared(hit) > d * d
                        })
                    };
                    let end = o + dir * range;
                    self.clear_along_except(o, end, level, false, scan, &mut stats, |_| false, keep)
                }
                _ => {
                    let reach = self
                        .params
                        .ir_clearing_range
                        .unwrap_or(r.max_range)
                        .min(r.max_range);
                    // Without a return, a cell with occupied evidence is not lowered at all.
                    let keep = |_: usize| occupied_reach.is_some();
                    let end = o + dir * reach;
                    self.clear_along_except(o, end, level, true, scan, &mut stats, |_| false, keep);
                }
            }
        }
        self.revision += 1;
        stats
    }

    /// The sub-cells of cell `c` on the last [`OccupancyParams::ir_hit_depth_m`] of an IR
    /// beam from `o` along `dir` that hit at `range`; [`DETAIL_FULL`] for a reading at range
    /// 0 (something nearer than the minimum range, somewhere on the beam's first stretch).
    fn ir_detail(&self, o: Vec2, dir: Vec2, range: f32, c: UVec2) -> u16 {
        if range <= 0.0 {
            return DETAIL_FULL;
        }
        let depth = self.params.ir_hit_depth_m.min(range);
        // Samples an eighth of a cell apart, so no sub-cell the stretch crosses is skipped.
        let step = self.geom.resolution / (2.0 * DETAIL_SUBCELLS as f32);
        let n = (depth / step).ceil() as usize;
        let mut bits = 0;
        for k in 0..=n {
            let q = o + dir * (range - depth * k as f32 / n.max(1) as f32);
            if self.geom.cell_of(q) == Some(c) {
                bits |= detail_bit(self.geom.to_cell_units(q), c);
            }
        }
        bits
    }

    /// Footprint clearing (Nav2's obstacle layer, `footprint_clearing_enabled`): every cell
    /// whose centre lies inside the chair's rectangle (`half_extents` about `pose`, world)
    /// gets one miss — the chair stands there, so nothing else does. Without it the cells
    /// under the chair, which the camera (0.8 m minimum range) never sees, would stay
    /// unknown and every move would count as entering unseen space. A non-finite pose
    /// does nothing.
    pub fn clear_footprint(&mut self, pose: crate::geom::Pose2, half_extents: Vec2) -> ScanStats {
        let mut stats = ScanStats::default();
        if !(pose.is_finite() && half_extents.is_finite()) {
            stats.rejected += 1;
            return stats;
        }
        let scan = self.next_scan();
        let r = half_extents.length();
        let g = self.geom;
        let (lo, hi) = (
            g.to_cell_units(pose.position() - Vec2::splat(r)),
            g.to_cell_units(pose.position() + Vec2::splat(r)),
        );
        let (x0, y0) = (lo.x.floor().max(0.0) as u32, lo.y.floor().max(0.0) as u32);
        let (x1, y1) = (
            (hi.x.ceil().max(0.0) as u32).min(g.size.x),
            (hi.y.ceil().max(0.0) as u32).min(g.size.y),
        );
        let (miss, min) = (self.params.miss_log_odds, self.params.min_log_odds);
        for y in y0..y1 {
            for x in x0..x1 {
                let c = UVec2::new(x, y);
                let local = pose.inverse_transform_point(g.cell_center(c));
                if local.x.abs() <= half_extents.x && local.y.abs() <= half_extents.y {
                    let i = g.index(c);
                    if self.clear_stamp[i] != scan {
                        self.clear_stamp[i] = scan;
                        let l = if self.known[i] { self.log_odds[i] } else { 0.0 };
                        self.log_odds[i] = (l + miss).max(min);
                        self.known[i] = true;
                        stats.cleared_cells += 1;
                    }
                }
            }
        }
        self.revision += 1;
        stats
    }

    /// Lets `dt` seconds of time pull unobserved evidence toward unknown (see the module
    /// documentation). Non-positive or non-finite `dt` does nothing.
    pub fn decay(&mut self, dt: f32) {
        self.decay_holding(dt, None);
    }

    /// [`Self::decay`], except for the cells whose centre lies within the hold zone
    /// `hold = (centre, radius)` (the chair and [`OccupancyParams::hold_radius_m`]): they keep
    /// their evidence. Nothing can re-observe them — the camera sees nothing nearer than its
    /// minimum range, the IR only along six beams (which still mark and clear as they pass)
    /// — and the chair is beside them: a box the chair stood against for longer than decay
    /// keeps an obstacle (about 10 s) was otherwise forgotten, and the guard let the chair
    /// creep into it.
    pub fn decay_holding(&mut self, dt: f32, hold: Option<(Vec2, f32)>) {
        if !(dt.is_finite() && dt > 0.0) {
            return;
        }
        let factor = 0.5f32.powf(dt / self.params.decay_half_life);
        let forget = self.params.forget_log_odds;
        let held = self.hold_test(hold);
        for (i, ((l, k), d)) in self
            .log_odds
            .iter_mut()
            .zip(self.known.iter_mut())
            .zip(self.detail.iter_mut())
            .enumerate()
        {
            if *k && !held(i) {
                *l *= factor;
                if l.abs() < forget {
                    *l = 0.0;
                    *k = false;
                    *d = 0;
                }
            }
        }
        // A suspicion ends once its cell is observed (so none comes back if the cell is
        // forgotten again) and otherwise fades as evidence does.
        for (s, &k) in self.suspect.iter_mut().zip(&self.known) {
            if *s > 0.0 {
                *s = if k || *s * factor < forget {
                    0.0
                } else {
                    *s * factor
                };
            }
        }
        self.revision += 1;
    }

    /// Marks every cell unknown.
    pub fn clear(&mut self) {
        self.log_odds.fill(0.0);
        self.known.fill(false);
        self.detail.fill(0);
        self.suspect.fill(0.0);
        self.revision += 1;
    }

    /// Per cell (row-major, like [`Self::raw`]): the sub-cells its hits fell in, bit
    /// `sy · 4 + sx` for sub-cell (sx, sy) counted from the cell's low corner; 0 or
    /// [`DETAIL_FULL`] where it is not known where in the cell the obstacle is.
    pub fn detail(&self) -> &[u16] {
        &self.detail
    }

    /// The state of a cell.
    pub fn state(&self, c: UVec2) -> CellState {
        let i = self.geom.index(c);
        self.state_index(i)
    }

    fn state_index(&self, i: usize) -> CellState {
        if !self.known[i] {
            CellState::Unknown
        } else if self.log_odds[i] >= self.occupied_log_odds {
            CellState::Occupied
        } else {
            CellState::Free
        }
    }

    /// The state of the cell under a world point, or `None` off the window.
    pub fn state_at(&self, p: Vec2) -> Option<CellState> {
        self.geom.cell_of(p).map(|c| self.state(c))
    }

    /// Whether a cell is known and occupied.
    pub fn occupied(&self, c: UVec2) -> bool {
        self.state(c) == CellState::Occupied
    }

    /// Whether the cell at a storage index is known and occupied.
    pub fn occupied_index(&self, i: usize) -> bool {
        self.known[i] && self.log_odds[i] >= self.occupied_log_odds
    }

    /// Occupancy probability of a known cell in `[0, 1]`; `None` for an unknown cell.
    pub fn occupancy(&self, c: UVec2) -> Option<f32> {
        let i = self.geom.index(c);
        self.known[i].then(|| sigmoid(self.log_odds[i]))
    }

    /// Occupancy probability under a world point; `None` off the window or unknown.
    pub fn occupancy_at(&self, p: Vec2) -> Option<f32> {
        self.geom.cell_of(p).and_then(|c| self.occupancy(c))
    }

    /// The raw storage, row-major from the southern row: (log-odds, known flags). A cell's
    /// log-odds is meaningful only where its known flag is set.
    pub fn raw(&self) -> (&[f32], &[bool]) {
        (&self.log_odds, &self.known)
    }

    /// Per cell (row-major, like [`Self::raw`]): whether it is unknown and suspected
    /// ([`Self::is_suspect`]).
    pub fn suspects(&self) -> impl Iterator<Item = bool> + '_ {
        (0..self.suspect.len()).map(|i| self.suspect_index(i))
    }

    /// The log-odds of a cell (0 for unknown cells).
    pub fn log_odds(&self, c: UVec2) -> f32 {
        self.log_odds[self.geom.index(c)]
    }

    /// Every cell with its state and occupancy (`None` when unknown), row by row from the
    /// southern row.
    pub fn cells(&self) -> impl Iterator<Item = (UVec2, CellState, Option<f32>)> + '_ {
        (0..self.geom.len()).map(|i| {
            let c = self.geom.cell(i);
            (
                c,
                self.state_index(i),
                self.known[i].then(|| sigmoid(self.log_odds[i])),
            )
        })
    }

    /// The occupied cells.
    pub fn occupied_cells(&self) -> impl Iterator<Item = UVec2> + '_ {
        (0..self.geom.len())
            .filter(|&i| self.occupied_index(i))
            .map(|i| self.geom.cell(i))
    }

    /// World centres of the occupied cells.
    pub fn occupied_points(&self) -> impl Iterator<Item = Vec2> + '_ {
        self.occupied_cells().map(|c| self.geom.cell_center(c))
    }

    /// Counts of (unknown, free, occupied) cells.
    pub fn counts(&self) -> (usize, usize, usize) {
        let mut n = (0, 0, 0);
        for i in 0..self.geom.len() {
            match self.state_index(i) {
                CellState::Unknown => n.0 += 1,
                CellState::Free => n.1 += 1,
                CellState::Occupied => n.2 += 1,
            }
        }
        n
    }
}

/// Number of azimuth bins for depth clearing: the widest bin spans at most one cell at
/// the depth range (see [`pseudo_angle`] for the factor 2).
fn azimuth_bins(p: &OccupancyParams) -> usize {
    let width = (p.resolution / p.depth_max_range).min(0.05);
    ((8.0 / width).ceil() as usize).clamp(64, 1 << 16)
}

/// A cheap monotonic stand-in for the angle of `d`, in `[0, 4)` ("diamond angle"): one
/// unit per quadrant; a step of Δ in it spans between Δ and 2Δ radians.
fn pseudo_angle(d: Vec2) -> f32 {
    let t = d.y / (d.x.abs() + d.y.abs());
    let a = if d.x >= 0.0 { t } else { 2.0 - t };
    (if a < 0.0 { a + 4.0 } else { a }).clamp(0.0, 3.999_999)
}

/// Logistic function: log-odds to probability.
pub fn sigmoid(l: f32) -> f32 {
    1.0 / (1.0 + (-l).exp())
}

/// Probability to log-odds.
pub fn logit(p: f32) -> f32 {
    (p / (1.0 - p)).ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_odds_helpers_invert() {
        for p in [0.1f32, 0.5, 0.65, 0.97] {
            assert!((sigmoid(logit(p)) - p).abs() < 1e-5);
        }
    }
}
