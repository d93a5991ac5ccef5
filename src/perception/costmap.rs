//! The inflated costmap, with Nav2 / ROS costmap_2d semantics, computed from the
//! occupancy grid over the same window.
//!
//! Each cell holds a `u8` cost:
//! - [`LETHAL`] (254): the cell is occupied (probability ≥ `lethal_threshold`).
//! - [`INSCRIBED`] (253): a lethal cell lies within the chair's inscribed radius of the
//!   cell's centre, so the chair's centre there certainly collides.
//! - `252·exp(−cost_scaling_factor·(d − inscribed_radius))` (truncated, as costmap_2d
//!   does) for a nearest lethal cell at distance `d` with `inscribed_radius < d ≤
//!   inflation_radius`; 0 (free) beyond.
//! - [`NO_INFORMATION`] (255): the cell is unknown and no lethal cell lies within the
//!   inscribed radius (costmap_2d's rule: unknown cells are only overwritten by inscribed
//!   or lethal cost).
//!
//! Distances are between cell centres, from an exact Euclidean distance transform
//! (Felzenszwalb & Huttenlocher 2012, two separable passes of the 1-D lower envelope), so
//! the costs follow the formula exactly at every cell, and the update is O(cells).
//!
//! **How the planner treats unknown cells.** Unknown space is not lethal: the footprint
//! check only rejects lethal cells, and the path search crosses unknown (255) cells at a
//! penalty (`PlannerParams::unknown_penalty`) — as move_base's local costmap does with
//! `track_unknown_space: false`. Behind the chair, where the camera has never looked, and
//! beyond the window, everything is unknown; refusing to cross it would leave the chair
//! unable to plan toward a goal seen through a doorway. A *rollout* whose swept footprint
//! enters unknown cells, though, is admitted only at creep speed while the side IR confirm
//! it (`PlannerParams::unknown_sweep`, issue 13).

use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use glam::{UVec2, Vec2};
use serde::{Deserialize, Serialize};

use super::grid::GridGeometry;
use super::occupancy::{OccupancyGrid, logit, pgm_bytes};
use crate::chair::ChairParams;
use crate::error::{InputError, write_atomically};

/// Cost of an occupied cell.
pub const LETHAL: u8 = 254;
/// Cost of a cell within the inscribed radius of an occupied cell.
pub const INSCRIBED: u8 = 253;
/// Cost of an unknown cell.
pub const NO_INFORMATION: u8 = 255;
/// Cost of a free cell beyond the inflation radius.
pub const FREE: u8 = 0;

/// Parameters of the inflation layer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct CostmapParams {
    /// Distance from an obstacle out to which cost is inflated, metres. Nav2's default is
    /// 0.55 m; its tuning guide recommends spreading cost across the free space so the
    /// planner keeps a robot centred in aisles and doorways. 1.0 m makes a funnel in front
    /// of a doorway that leads the chair into it straight.
    pub inflation_radius: f32,
    /// Exponential decay rate of the inflated cost beyond the inscribed radius, 1/m
    /// (Nav2's default 10 is for robots in wide aisles; 3.0 pairs with the wide radius).
    pub cost_scaling_factor: f32,
    /// Occupancy probability at or above which a known cell is lethal.
    pub lethal_threshold: f32,
    /// Inscribed radius in metres; `None` takes the chair's
    /// ([`ChairParams::inscribed_radius`], 0.325 m).
    pub inscribed_radius: Option<f32>,
}

impl Default for CostmapParams {
    fn default() -> Self {
        Self {
            inflation_radius: 1.0,
            cost_scaling_factor: 3.0,
            lethal_threshold: 0.65,
            inscribed_radius: None,
        }
    }
}

impl CostmapParams {
    /// Checks the parameters; the error names the field (`costmap.<field>`).
    pub fn validate(&self) -> Result<(), InputError> {
        let bad =
            |field: &str, msg: String| Err(InputError::value(format!("costmap.{field}"), msg));
        if !(self.inflation_radius.is_finite() && self.inflation_radius >= 0.0) {
            return bad(
                "inflation_radius",
                format!(
                    "must be zero or positive metres, got {}",
                    self.inflation_radius
                ),
            );
        }
        if !(self.cost_scaling_factor.is_finite() && self.cost_scaling_factor >= 0.0) {
            return bad(
                "cost_scaling_factor",
                format!("must be zero or positive, got {}", self.cost_scaling_factor),
            );
        }
        if !(self.lethal_threshold > 0.5 && self.lethal_threshold < 1.0) {
            return bad(
                "lethal_threshold",
                format!(
                    "must be a probability in (0.5, 1), got {}",
                    self.lethal_threshold
                ),
            );
        }
        if let Some(r) = self.inscribed_radius
            && !(r.is_finite() && r >= 0.0)
        {
            return bad(
                "inscribed_radius",
                format!("must be zero or positive metres, got {r}"),
            );
        }
        Ok(())
    }
}

static NEXT_REVISION: AtomicU64 = AtomicU64::new(1);

/// The inflated costmap. See the module documentation.
#[derive(Debug, Clone)]
pub struct Costmap {
    params: CostmapParams,
    inscribed_radius: f32,
    geom: GridGeometry,
    costs: Vec<u8>,
    /// The grid's sub-cell detail of every cell ([`OccupancyGrid::detail`]), for the
    /// footprint check of lethal cells.
    detail: Vec<u16>,
    /// The grid's suspect cells ([`OccupancyGrid::is_suspect`]): unknown (cost
    /// `NO_INFORMATION`), and no sensor may confirm a blind sweep into them.
    suspect: Vec<bool>,
    /// Squared distance to the nearest lethal cell centre, in cells².
    dist2: Vec<f32>,
    /// Its square root, cells: the planner's footprint clearance reads it a few hundred
    /// thousand times per costmap revision ([`crate::planner::dwa::FootprintClearance`]).
    dist: Vec<f32>,
    /// Cost by squared cell distance, for distances up to the inflation radius.
    lut: Vec<u8>,
    scratch_f: Vec<f32>,
    scratch_v: Vec<usize>,
    scratch_z: Vec<f32>,
    revision: u64,
}

impl Costmap {
    /// An empty (all unknown) costmap; call [`Self::update`] to fill it.
    pub fn new(params: CostmapParams, chair: &ChairParams) -> Result<Self, InputError> {
        params.validate()?;
        let inscribed_radius = params
            .inscribed_radius
            .unwrap_or_else(|| chair.inscribed_radius());
        if !(inscribed_radius.is_finite() && inscribed_radius >= 0.0) {
            return Err(InputError::value(
                "costmap.inscribed_radius",
                format!("the chair's inscribed radius {inscribed_radius} is not usable"),
            ));
        }
        let geom = GridGeometry {
            origin_cell: glam::IVec2::ZERO,
            size: UVec2::ZERO,
            resolution: 1.0,
        };
        Ok(Self {
            params,
            inscribed_radius,
            geom,
            costs: Vec::new(),
            detail: Vec::new(),
            suspect: Vec::new(),
            dist2: Vec::new(),
            dist: Vec::new(),
            lut: Vec::new(),
            scratch_f: Vec::new(),
            scratch_v: Vec::new(),
            scratch_z: Vec::new(),
            revision: 0,
        })
    }

    /// A costmap computed from a grid in one call.
    pub fn from_grid(
        grid: &OccupancyGrid,
        params: CostmapParams,
        chair: &ChairParams,
    ) -> Result<Self, InputError> {
        let mut c = Self::new(params, chair)?;
        c.update(grid);
        Ok(c)
    }

    /// The cost the inflation formula gives a cell whose nearest lethal cell centre is `d`
    /// metres away.
    pub fn inflation_cost(&self, d: f32) -> u8 {
        inflation_cost(d, self.inscribed_radius, &self.params)
    }

    /// Recomputes every cost from the grid (and takes over the grid's window placement).
    pub fn update(&mut self, grid: &OccupancyGrid) {
        let g = *grid.geometry();
        // Only a change of size or resolution needs new storage and a new table; a moved
        // window (recentring) does not.
        if g.size != self.geom.size || g.resolution != self.geom.resolution || self.lut.is_empty() {
            let n = g.len();
            self.costs = vec![NO_INFORMATION; n];
            self.dist2 = vec![f32::INFINITY; n];
            let r_cells = self.params.inflation_radius / g.resolution;
            let max_d2 = (r_cells * r_cells).floor() as usize;
            self.lut = (0..=max_d2)
                .map(|d2| {
                    inflation_cost(
                        (d2 as f32).sqrt() * g.resolution,
                        self.inscribed_radius,
                        &self.params,
                    )
                })
                .collect();
        }
        self.geom = g;
        let (w, h) = (g.size.x as usize, g.size.y as usize);
        // Lethal seeds: known cells at or above the threshold (compared in log-odds).
        let lethal_l = logit(self.params.lethal_threshold);
        let (log_odds, known) = grid.raw();
        self.detail.clear();
        self.detail.extend_from_slice(grid.detail());
        // Only a grid that takes too-near rays has suspect cells; otherwise the list stays
        // empty and costs nothing per update.
        self.suspect.clear();
        if grid.params().mark_too_near {
            self.suspect.extend(grid.suspects());
        }
        for i in 0..w * h {
            let lethal = known[i] && log_odds[i] >= lethal_l;
            self.dist2[i] = if lethal { 0.0 } else { f32::INFINITY };
        }
        // Exact squared Euclidean distance transform: columns, then rows.
        let m = w.max(h);
        self.scratch_f.resize(m, 0.0);
        self.scratch_v.resize(m, 0);
        self.scratch_z.resize(m + 1, 0.0);
        let mut col = vec![0.0f32; h];
        for x in 0..w {
            for (y, c) in col.iter_mut().enumerate() {
                *c = self.dist2[y * w + x];
            }
            edt_1d(
                &mut col,
                &mut self.scratch_f,
                &mut self.scratch_v,
                &mut self.scratch_z,
            );
            for (y, c) in col.iter().enumerate() {
                self.dist2[y * w + x] = *c;
            }
        }
        for y in 0..h {
            let row = &mut self.dist2[y * w..(y + 1) * w];
            edt_1d(
                row,
                &mut self.scratch_f,
                &mut self.scratch_v,
                &mut self.scratch_z,
            );
        }
        for (i, (&d2, cost)) in self.dist2.iter().zip(self.costs.iter_mut()).enumerate() {
            let inflated = if d2 == 0.0 {
                LETHAL
            } else if d2.is_finite() && (d2 as usize) < self.lut.len() {
                self.lut[d2 as usize]
            } else {
                FREE
            };
            *cost = if known[i] || inflated >= INSCRIBED {
                inflated
            } else {
                NO_INFORMATION
            };
        }
        self.dist.clear();
        self.dist.extend(self.dist2.iter().map(|d2| d2.sqrt()));
        self.revision = NEXT_REVISION.fetch_add(1, Ordering::Relaxed);
    }

    /// The parameters.
    pub fn params(&self) -> &CostmapParams {
        &self.params
    }

    /// The inscribed radius in use, metres.
    pub fn inscribed_radius(&self) -> f32 {
        self.inscribed_radius
    }

    /// The window (the grid's, as of the last update).
    pub fn geometry(&self) -> &GridGeometry {
        &self.geom
    }

    /// A value unique to each update of any costmap in this process (0 before the first
    /// update), for caches keyed on the costmap's contents.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// The cost of a cell.
    pub fn cost(&self, c: UVec2) -> u8 {
        self.costs[self.geom.index(c)]
    }

    /// The cost under a world point, or `None` off the window.
    pub fn cost_at(&self, p: Vec2) -> Option<u8> {
        self.geom.cell_of(p).map(|c| self.cost(c))
    }

    /// All costs, row-major from the southern row.
    pub fn costs(&self) -> &[u8] {
        &self.costs
    }

    /// The grid's sub-cell detail of every cell, row-major like [`Self::costs`]
    /// ([`OccupancyGrid::detail`]: which sub-cells of a lethal cell were seen occupied; 0 or
    /// [`super::occupancy::DETAIL_FULL`] for all of it).
    pub fn detail(&self) -> &[u16] {
        &self.detail
    }

    /// Per cell (row-major): whether the grid suspects it ([`OccupancyGrid::is_suspect`]);
    /// empty before the first update.
    pub fn suspect(&self) -> &[bool] {
        &self.suspect
    }

    /// Distance from a cell's centre to the nearest lethal cell's centre, metres
    /// (infinity when the window has none).
    pub fn distance_to_lethal(&self, c: UVec2) -> f32 {
        self.dist2[self.geom.index(c)].sqrt() * self.geom.resolution
    }

    /// Squared distances from each cell centre to the nearest lethal cell centre, in
    /// cells² (exact integers; infinity without lethal cells), row-major.
    pub fn distances_squared(&self) -> &[f32] {
        &self.dist2
    }

    /// Distances from each cell centre to the nearest lethal cell centre, in cells (the
    /// square roots of [`Self::distances_squared`]), row-major.
    pub fn distances(&self) -> &[f32] {
        &self.dist
    }

    /// [`Self::distance_to_lethal`] by storage index.
    pub fn distance_to_lethal_index(&self, i: usize) -> f32 {
        self.dist2[i].sqrt() * self.geom.resolution
    }

    /// The costmap as an 8-bit binary PGM image for people (north up): `254 − cost` for
    /// known costs (white free, black lethal), 205 for no information. Written atomically;
    /// use [`Self::write_csv`] for exact values.
    pub fn write_pgm(&self, path: &Path) -> std::io::Result<()> {
        let pixels: Vec<u8> = self
            .costs
            .iter()
            .map(|&c| if c == NO_INFORMATION { 205 } else { 254 - c })
            .collect();
        write_atomically(path, &pgm_bytes(self.geom.size, &pixels))
    }

    /// The costmap as CSV, one row per cell: `ix,iy,x,y,cost`. Written atomically.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        use std::fmt::Write;
        let mut s = String::from("ix,iy,x,y,cost\n");
        for (i, &c) in self.costs.iter().enumerate() {
            let cell = self.geom.cell(i);
            let p = self.geom.cell_center(cell);
            let _ = writeln!(s, "{},{},{:.3},{:.3},{c}", cell.x, cell.y, p.x, p.y);
        }
        write_atomically(path, s.as_bytes())
    }
}

/// costmap_2d's inflation formula for a nearest lethal cell at distance `d` metres.
pub fn inflation_cost(d: f32, inscribed_radius: f32, params: &CostmapParams) -> u8 {
    if d <= 0.0 {
        LETHAL
    } else if d <= inscribed_radius {
        INSCRIBED
    } else if d <= params.inflation_radius {
        let factor = (-params.cost_scaling_factor * (d - inscribed_radius)).exp();
        ((INSCRIBED - 1) as f32 * factor) as u8
    } else {
        FREE
    }
}

/// The exact squared Euclidean distance (cells², centre to centre) from every cell of a
/// `w × h` row-major grid to the nearest cell `i` with `seed(i)`; infinity everywhere when
/// there is none. The same two separable passes as [`Costmap::update`]'s lethal distances.
pub(crate) fn squared_distance_transform(
    w: usize,
    h: usize,
    seed: impl Fn(usize) -> bool,
) -> Vec<f32> {
    let mut d2: Vec<f32> = (0..w * h)
        .map(|i| if seed(i) { 0.0 } else { f32::INFINITY })
        .collect();
    let m = w.max(h);
    let (mut g, mut v, mut z) = (vec![0.0f32; m], vec![0usize; m], vec![0.0f32; m + 1]);
    let mut col = vec![0.0f32; h];
    for x in 0..w {
        for (y, c) in col.iter_mut().enumerate() {
            *c = d2[y * w + x];
        }
        edt_1d(&mut col, &mut g, &mut v, &mut z);
        for (y, c) in col.iter().enumerate() {
            d2[y * w + x] = *c;
        }
    }
    for y in 0..h {
        edt_1d(&mut d2[y * w..(y + 1) * w], &mut g, &mut v, &mut z);
    }
    d2
}

/// In-place 1-D squared distance transform of sampled function `f` (0 at seeds, infinity
/// elsewhere, or the result of a previous pass): `f[q] ← min_p (q − p)² + f[p]`.
fn edt_1d(f: &mut [f32], g: &mut [f32], v: &mut [usize], z: &mut [f32]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    g[..n].copy_from_slice(f);
    // The lower envelope of the parabolas rooted at the finite samples; infinite samples
    // never contribute, so they are skipped (and a line with none stays as it is).
    let Some(first) = (0..n).find(|&i| g[i].is_finite()) else {
        return;
    };
    let mut k = 0usize;
    v[0] = first;
    z[0] = f32::NEG_INFINITY;
    z[1] = f32::INFINITY;
    let intersect = |g: &[f32], q: usize, p: usize| {
        let (qf, pf) = (q as f32, p as f32);
        ((g[q] + qf * qf) - (g[p] + pf * pf)) / (2.0 * (qf - pf))
    };
    for q in first + 1..n {
        if !g[q].is_finite() {
            continue;
        }
        let mut s = intersect(g, q, v[k]);
        while s <= z[k] {
            k -= 1;
            s = intersect(g, q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f32::INFINITY;
    }
    let mut k = 0usize;
    for (q, out) in f.iter_mut().enumerate() {
        let qf = q as f32;
        while z[k + 1] < qf {
            k += 1;
        }
        let p = v[k] as f32;
        *out = (qf - p) * (qf - p) + g[v[k]];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edt_1d_matches_brute_force() {
        let inf = f32::INFINITY;
        let mut f = vec![inf, inf, 0.0, inf, inf, inf, 4.0, inf, 0.0, inf];
        let orig = f.clone();
        let n = f.len();
        let (mut g, mut v, mut z) = (vec![0.0; n], vec![0; n], vec![0.0; n + 1]);
        edt_1d(&mut f, &mut g, &mut v, &mut z);
        for (q, &got) in f.iter().enumerate() {
            let best = (0..n)
                .map(|p| (q as f32 - p as f32).powi(2) + orig[p])
                .fold(inf, f32::min);
            assert_eq!(got, best, "at {q}");
        }
    }

    #[test]
    fn formula_has_the_nav2_shape() {
        let p = CostmapParams::default();
        assert_eq!(inflation_cost(0.0, 0.325, &p), LETHAL);
        assert_eq!(inflation_cost(0.3, 0.325, &p), INSCRIBED);
        assert_eq!(inflation_cost(0.325 + 1e-4, 0.325, &p), 251);
        assert_eq!(inflation_cost(1.01, 0.325, &p), FREE);
        let d = 0.6f32;
        assert_eq!(
            inflation_cost(d, 0.325, &p),
            (252.0 * (-3.0 * (d - 0.325)).exp()) as u8
        );
    }
}
