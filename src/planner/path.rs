//! The grid path to the goal: a cost-weighted Dijkstra "navigation function" over the
//! local costmap, computed from the goal outward (a wavefront), and the path that descends
//! it from the chair.
//!
//! A step between neighbouring cells (8-connected) costs its length times
//! `1 + cost_weight · cost / 252`, averaged over its two cells, so the path keeps to the
//! middle of free space and enters a doorway along its centre line, where the inflated
//! cost is lowest. Lethal and inscribed cells are impassable (the chair's centre cannot be
//! there); unknown cells cost `1 + unknown_penalty` per metre. A goal beyond the window is
//! reached through the window's edge: each passable edge cell is seeded with its straight
//! line distance to the goal at the unknown-space rate, as if the space beyond were
//! unknown. A goal on the window whose final approach line leaves it (a side door past the
//! window's edge) is reached through the edge the same way, to where the line leaves
//! ([`NavField::compute_near`]).
//!
//! A final approach line along the goal heading is seeded as well (see
//! [`FieldParams::approach_length`]), so the path arrives along the goal heading.
//!
//! The field only depends on the costmap and the goal, so the planner caches it between
//! cycles and recomputes it only when either changes (the costmap updates at 5 Hz, the
//! planner runs at 20 Hz).

use std::cmp::Reverse;

use glam::{IVec2, UVec2, Vec2};

use crate::geom::Pose2;
use crate::perception::costmap::{Costmap, INSCRIBED, LETHAL, NO_INFORMATION};
use crate::perception::grid::GridGeometry;

/// Why a field could not be built for a goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldError {
    /// The goal's cell is lethal or inscribed: the chair's centre cannot be there.
    GoalInObstacle,
    /// The goal is off the window and no edge cell is passable.
    NoEntry,
}

/// How the field is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldParams {
    /// Weight of the inflated cost in a step's cost (see the module documentation).
    pub cost_weight: f32,
    /// Extra per-metre cost of unknown cells and of the space beyond the window.
    pub unknown_penalty: f32,
    /// Length of the final approach line, metres: the segment running back from the
    /// goal against the goal heading is seeded with cost-to-go `approach_rate` per metre
    /// along it, so paths join it and arrive along the goal heading. For the doorway goal
    /// (1 m past the door along its normal) the line runs through the door's centre and
    /// out in front of it: the chair lines up with the opening before its front enters.
    pub approach_length: f32,
    /// Cost-to-go per metre along the approach line. At the free-space rate (1.0) the line
    /// is exempt from the inflated cost that makes the rest of a doorway expensive, so
    /// paths join it early rather than cutting in at the door.
    pub approach_rate: f32,
}

/// The per-metre traversal factor of a cell's cost, `None` when impassable.
pub fn step_factor(cost: u8, cost_weight: f32, unknown_penalty: f32) -> Option<f32> {
    match cost {
        NO_INFORMATION => Some(1.0 + unknown_penalty),
        LETHAL | INSCRIBED => None,
        c => Some(1.0 + cost_weight * c as f32 / (INSCRIBED - 1) as f32),
    }
}

/// The cells on the edge of a window of `size` cells, each once: the bottom and top rows,
/// then the left and right columns between them.
fn edge_cells(size: UVec2) -> impl Iterator<Item = UVec2> {
    let (w, h) = (size.x, size.y);
    let rows = (0..w).flat_map(move |x| {
        std::iter::once(UVec2::new(x, 0)).chain((h > 1).then_some(UVec2::new(x, h - 1)))
    });
    let columns = (1..h.saturating_sub(1)).flat_map(move |y| {
        std::iter::once(UVec2::new(0, y)).chain((w > 1).then_some(UVec2::new(w - 1, y)))
    });
    rows.chain(columns)
}

/// Cost-to-go to the goal over the window, in cost-weighted metres.
#[derive(Debug, Clone)]
pub struct NavField {
    geom: GridGeometry,
    values: Vec<f32>,
    goal: Vec2,
    goal_inside: bool,
}

impl NavField {
    /// Runs Dijkstra from the goal over the whole window, the final approach line seeded
    /// too (see [`FieldParams::approach_length`]).
    pub fn compute(costmap: &Costmap, goal: Pose2, fp: &FieldParams) -> Result<Self, FieldError> {
        Self::compute_near(costmap, goal, fp, None)
    }

    /// [`Self::compute`], stopping early once every cell whose cost-to-go is within
    /// `margin` of the chair's own is final (`near = Some((chair, margin))`); cells beyond
    /// stay infinite. A planner whose rollouts reach `r` metres needs a margin of about
    /// `r` times the highest step factor. If the chair's cell is impassable the whole
    /// window is computed.
    ///
    /// **A doorway whose way in lies off the window** (issue 13, `corridor-19-0137`): when
    /// the goal is on the window but its final approach line leaves it — the goal in the
    /// unknown room beyond a side door whose opening lies past the window's edge — the way
    /// in is beyond the window, which is unknown space. Every passable edge cell is then
    /// also offered the approach line's value where it leaves the window plus the
    /// unknown-space rate for the straight line to there, as a goal beyond the window is
    /// reached (where that could lower the chair's value: the way from an edge cell to the
    /// chair costs at least its length), and the field is run again. Without it the only way
    /// to such a goal ran through unknown cells on the window — behind the chair, through the
    /// corridor's unobserved wall — and the chair, which cannot follow it, stood until
    /// "stuck". An approach line that stays on the window (the door in view, open or
    /// blocked) is unchanged: nothing reaches the goal but through the door.
    pub fn compute_near(
        costmap: &Costmap,
        goal: Pose2,
        fp: &FieldParams,
        near: Option<(Vec2, f32)>,
    ) -> Result<Self, FieldError> {
        let (first, exit) = Self::compute_seeded(costmap, goal, fp, near, &[])?;
        let Some((exit, at_exit)) = exit else {
            return Ok(first);
        };
        let geom = first.geom;
        let costs = costmap.costs();
        let rate = 1.0 + fp.unknown_penalty;
        let chair = near.map(|(p, _)| (p, first.value_at(p)));
        let mut extra: Vec<(u32, f32)> = Vec::new();
        for c in edge_cells(geom.size) {
            let i = geom.index(c);
            if step_factor(costs[i], fp.cost_weight, fp.unknown_penalty).is_none() {
                continue;
            }
            let pa = geom.cell_center(c);
            let u = at_exit + rate * pa.distance(exit);
            // Only where it could lower the chair's value, and by more than a cell's step
            // (so rounding never re-runs the field).
            let bound = chair.map_or(f32::INFINITY, |(p, v)| v - pa.distance(p));
            if u < bound && u + geom.resolution < first.values[i] {
                extra.push((i as u32, u));
            }
        }
        if extra.is_empty() {
            return Ok(first);
        }
        Ok(Self::compute_seeded(costmap, goal, fp, near, &extra)?.0)
    }

    /// The field from the goal, with the edge cells `extra` (index, cost-to-go) seeded too
    /// when the goal is on the window ([`Self::compute_near`] without the way in from
    /// beyond the window), and where the goal's approach line left the window while still
    /// passable, with the line's cost-to-go there (`None` for a goal off the window or a
    /// line that ends, or is blocked, on it).
    fn compute_seeded(
        costmap: &Costmap,
        goal: Pose2,
        fp: &FieldParams,
        near: Option<(Vec2, f32)>,
        extra: &[(u32, f32)],
    ) -> Result<(Self, Option<(Vec2, f32)>), FieldError> {
        let (cost_weight, unknown_penalty) = (fp.cost_weight, fp.unknown_penalty);
        let goal_pose = goal;
        let goal = goal.position();
        let geom = *costmap.geometry();
        let n = geom.len();
        let costs = costmap.costs();
        let lut: Vec<f32> = (0..=255u8)
            .map(|c| step_factor(c, cost_weight, unknown_penalty).unwrap_or(f32::INFINITY))
            .collect();
        let factors: Vec<f32> = costs.iter().map(|&c| lut[c as usize]).collect();
        let mut values = vec![f32::INFINITY; n];
        let mut heap: Vec<(Reverse<u32>, u32)> = Vec::new();
        let goal_cell = geom.cell_of(goal);
        let (w, h) = (geom.size.x as i32, geom.size.y as i32);
        let mut exit = None;
        match goal_cell {
            Some(c) => {
                let i = geom.index(c);
                if !factors[i].is_finite() {
                    return Err(FieldError::GoalInObstacle);
                }
                values[i] = goal.distance(geom.cell_center(c)) * factors[i];
                heap.push((Reverse(values[i].to_bits()), i as u32));
                // The final approach line, back from the goal against its heading, as far
                // as it stays passable and on the window.
                let back = -goal_pose.forward();
                let step = geom.resolution * 0.5;
                let n = (fp.approach_length / step).floor() as usize;
                for k in 1..=n {
                    let s = k as f32 * step;
                    let q = goal + back * s;
                    let Some(c) = geom.cell_of(q) else {
                        exit = Some((q, values[i] + s * fp.approach_rate));
                        break;
                    };
                    let j = geom.index(c);
                    if !factors[j].is_finite() {
                        break;
                    }
                    let v = values[i] + s * fp.approach_rate;
                    if v < values[j] {
                        values[j] = v;
                        heap.push((Reverse(v.to_bits()), j as u32));
                    }
                }
                // The way in from beyond the window ([`Self::compute_near`]).
                for &(i, v) in extra {
                    let i = i as usize;
                    if v < values[i] {
                        values[i] = v;
                        heap.push((Reverse(v.to_bits()), i as u32));
                    }
                }
            }
            None => {
                // Every passable edge cell, seeded with its straight-line distance to the
                // goal at the unknown-space rate: the space beyond the window is unknown.
                let outside = 1.0 + unknown_penalty;
                for c in edge_cells(geom.size) {
                    let i = geom.index(c);
                    if factors[i].is_finite() {
                        let v = goal.distance(geom.cell_center(c)) * outside;
                        if v < values[i] {
                            values[i] = v;
                            heap.push((Reverse(v.to_bits()), i as u32));
                        }
                    }
                }
                if heap.is_empty() {
                    return Err(FieldError::NoEntry);
                }
            }
        }
        // Dijkstra on a copy padded with one impassable cell all round, so the neighbour
        // loop needs no bounds checks, with a bucket queue (Dial's algorithm): every step
        // costs at least one bucket width (a straight step of length `res` at factor ≥ 1),
        // so the cells of the current bucket are final and their order does not matter;
        // the result is exactly Dijkstra's, in linear time.
        let (pw, ph) = (w as usize + 2, h as usize + 2);
        let pad = |i: usize| (i / w as usize + 1) * pw + i % w as usize + 1;
        let mut pf = vec![f32::INFINITY; pw * ph];
        let mut pv = vec![f32::INFINITY; pw * ph];
        for i in 0..n {
            pf[pad(i)] = factors[i];
        }
        let res = geom.resolution;
        let delta = res * 0.999;
        let max_factor = lut
            .iter()
            .copied()
            .filter(|f| f.is_finite())
            .fold(1.0f32, f32::max);
        // A power of two, so a slot is a mask away.
        let ring_len = (((std::f32::consts::SQRT_2 * res * max_factor / delta).ceil() as usize)
            + 2)
        .next_power_of_two();
        let mask = ring_len - 1;
        let mut ring: Vec<Vec<u32>> = vec![Vec::new(); ring_len];
        let mut seeds: Vec<(f32, usize)> = heap
            .into_iter()
            .map(|(Reverse(bits), i)| (f32::from_bits(bits), pad(i as usize)))
            .collect();
        seeds.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut next_seed = 0usize;
        let mut queued = 0usize;
        let mut done = vec![false; pw * ph];
        let half_diag = 0.5 * std::f32::consts::SQRT_2 * res;
        let half_res = 0.5 * res;
        let pwi = pw as isize;
        let straight = [1isize, -1, pwi, -pwi];
        // Diagonal offsets with the two straight neighbours they pass between.
        let diagonal = [
            (pwi + 1, 1isize, pwi),
            (pwi - 1, -1, pwi),
            (-pwi + 1, 1, -pwi),
            (-pwi - 1, -1, -pwi),
        ];
        let inv_delta = 1.0 / delta;
        let bucket_of = |v: f32| (v * inv_delta) as usize;
        let mut k = seeds.first().map_or(0, |s| bucket_of(s.0));
        let chair = near.and_then(|(p, m)| geom.cell_of(p).map(|c| (pad(geom.index(c)), m)));
        let mut stop_after = usize::MAX;
        loop {
            if k > stop_after {
                break;
            }
            if let Some((ci, margin)) = chair
                && stop_after == usize::MAX
                && done[ci]
            {
                stop_after = bucket_of(pv[ci] + margin);
            }
            // Bring in the seeds that fall in the ring's reach.
            while next_seed < seeds.len() && bucket_of(seeds[next_seed].0) < k + ring_len - 1 {
                let (v, i) = seeds[next_seed];
                if v < pv[i] {
                    pv[i] = v;
                    ring[bucket_of(v) & mask].push(i as u32);
                    queued += 1;
                }
                next_seed += 1;
            }
            if queued == 0 {
                if next_seed >= seeds.len() {
                    break;
                }
                k = bucket_of(seeds[next_seed].0);
                continue;
            }
            let mut bucket = std::mem::take(&mut ring[k & mask]);
            queued -= bucket.len();
            for &i in &bucket {
                let i = i as usize;
                let v = pv[i];
                if done[i] || bucket_of(v) != k {
                    continue;
                }
                done[i] = true;
                let fi = pf[i];
                for off in straight {
                    let j = (i as isize + off) as usize;
                    let nv = v + half_res * (fi + pf[j]);
                    if nv < pv[j] {
                        pv[j] = nv;
                        ring[bucket_of(nv) & mask].push(j as u32);
                        queued += 1;
                    }
                }
                for (off, a, b) in diagonal {
                    let j = (i as isize + off) as usize;
                    let fj = pf[j];
                    // No diagonal steps between two impassable cells (corner cutting).
                    if !fj.is_finite()
                        || !(pf[(i as isize + a) as usize].is_finite()
                            || pf[(i as isize + b) as usize].is_finite())
                    {
                        continue;
                    }
                    let nv = v + half_diag * (fi + fj);
                    if nv < pv[j] {
                        pv[j] = nv;
                        ring[bucket_of(nv) & mask].push(j as u32);
                        queued += 1;
                    }
                }
            }
            bucket.clear();
            // Reuse the allocation unless something was pushed into this slot meanwhile
            // (impossible: every step leaves the current bucket).
            if ring[k & mask].is_empty() {
                ring[k & mask] = bucket;
            }
            k += 1;
        }
        for (i, out) in values.iter_mut().enumerate() {
            *out = pv[pad(i)];
        }
        let field = Self {
            geom,
            values,
            goal,
            goal_inside: goal_cell.is_some(),
        };
        Ok((field, exit))
    }

    /// The window the field covers.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geom
    }

    /// The goal it leads to.
    pub fn goal(&self) -> Vec2 {
        self.goal
    }

    /// Whether the goal lies inside the window.
    pub fn goal_inside(&self) -> bool {
        self.goal_inside
    }

    /// Cost-to-go of a cell (infinity when impassable or cut off from the goal).
    pub fn value(&self, c: UVec2) -> f32 {
        self.values[self.geom.index(c)]
    }

    /// Cost-to-go at a world point, bilinearly interpolated between the surrounding cell
    /// centres that have a value (infinity off the window or where none has).
    pub fn value_at(&self, p: Vec2) -> f32 {
        let u = self.geom.to_cell_units(p) - Vec2::splat(0.5);
        if !u.is_finite() {
            return f32::INFINITY;
        }
        let base = u.floor();
        let f = u - base;
        let (bx, by) = (base.x as i32, base.y as i32);
        let mut acc = 0.0;
        let mut wsum = 0.0;
        for (dx, dy, wgt) in [
            (0, 0, (1.0 - f.x) * (1.0 - f.y)),
            (1, 0, f.x * (1.0 - f.y)),
            (0, 1, (1.0 - f.x) * f.y),
            (1, 1, f.x * f.y),
        ] {
            if let Some(c) = self.geom.local(IVec2::new(bx + dx, by + dy)) {
                let v = self.values[self.geom.index(c)];
                if v.is_finite() && wgt > 0.0 {
                    acc += v * wgt;
                    wsum += wgt;
                }
            }
        }
        if wsum > 1e-6 {
            acc / wsum
        } else {
            f32::INFINITY
        }
    }

    /// The path from `p` to the goal by steepest descent over the cells (8-connected), as
    /// world points: the cell centres, then the goal. If `p`'s own cell is impassable the
    /// path starts at the best passable cell within `search_cells`. `None` when no cell
    /// near `p` reaches the goal.
    pub fn path_from(&self, p: Vec2, search_cells: i32) -> Option<Vec<Vec2>> {
        let start = self.geom.global_cell(p)? - self.geom.origin_cell;
        let mut best: Option<(f32, UVec2)> = self
            .geom
            .local(start)
            .filter(|&c| self.value(c).is_finite())
            .map(|c| (self.value(c), c));
        if best.is_none() {
            for dy in -search_cells..=search_cells {
                for dx in -search_cells..=search_cells {
                    if let Some(c) = self.geom.local(start + IVec2::new(dx, dy)) {
                        // The nearest passable cell; the lower cost-to-go among equals.
                        let v = self.value(c);
                        let key = (dx * dx + dy * dy) as f32 + 1e-6 * v;
                        if v.is_finite() && best.is_none_or(|(b, _)| key < b) {
                            best = Some((key, c));
                        }
                    }
                }
            }
        }
        let (_, mut c) = best?;
        let mut path = vec![self.geom.cell_center(c)];
        let limit = self.geom.len();
        for _ in 0..limit {
            let v = self.value(c);
            let mut next: Option<(f32, UVec2)> = None;
            for (dx, dy) in [
                (1, 0),
                (-1, 0),
                (0, 1),
                (0, -1),
                (1, 1),
                (1, -1),
                (-1, 1),
                (-1, -1),
            ] {
                if let Some(nc) = self.geom.local(c.as_ivec2() + IVec2::new(dx, dy)) {
                    let nv = self.value(nc);
                    if nv < v && next.is_none_or(|(b, _)| nv < b) {
                        next = Some((nv, nc));
                    }
                }
            }
            match next {
                Some((_, nc)) => {
                    c = nc;
                    path.push(self.geom.cell_center(c));
                }
                None => break,
            }
        }
        path.push(self.goal);
        Some(path)
    }
}

/// Distance from `p` to a polyline (infinity for an empty one).
pub fn polyline_distance(p: Vec2, line: &[Vec2]) -> f32 {
    match line {
        [] => f32::INFINITY,
        [a] => p.distance(*a),
        _ => line
            .windows(2)
            .map(|s| segment_distance2(p, s[0], s[1]))
            .fold(f32::INFINITY, f32::min)
            .sqrt(),
    }
}

/// Squared distance from `p` to the segment from `a` to `b`.
#[inline]
fn segment_distance2(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let e = b - a;
    let l2 = e.length_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(e) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance_squared(a + e * t)
}

/// Segments per chunk of a [`Polyline`].
const CHUNK_SEGMENTS: usize = 8;

/// Slack on a chunk's distance bound, metres: far above the rounding of a segment's
/// distance in `f32` for coordinates of a few tens of metres, so that a chunk is skipped
/// only where none of its segments can be nearer than the best found.
const CHUNK_BOUND_SLACK_M: f32 = 1e-3;

/// A polyline prepared for many distance queries (the planner asks two per rollout target):
/// its segments in chunks, each with a bounding circle, so that a query skips the chunks
/// that cannot hold a nearer segment. [`Self::distance`] is bit-identical to
/// [`polyline_distance`] — the same per-segment arithmetic and the minimum of the same
/// values (a skipped chunk's segments all lie farther than the minimum found); a hand-rolled
/// bounding-volume list rather than a spatial-index crate, because one chunked pass over
/// ~50 segments is all a query needs.
#[derive(Debug, Clone, Default)]
pub struct Polyline {
    points: Vec<Vec2>,
    /// Per chunk: the first segment's index, the circle's centre and radius.
    chunks: Vec<(usize, Vec2, f32)>,
}

impl Polyline {
    /// Prepares `points` (a single point or none is allowed).
    pub fn new(points: Vec<Vec2>) -> Self {
        let segments = points.len().saturating_sub(1);
        let chunks = (0..segments)
            .step_by(CHUNK_SEGMENTS)
            .map(|first| {
                let pts = &points[first..=(first + CHUNK_SEGMENTS).min(segments)];
                let (c, r) = crate::geom::bounding_circle(pts);
                (first, c, r)
            })
            .collect();
        Self { points, chunks }
    }

    /// The points.
    pub fn points(&self) -> &[Vec2] {
        &self.points
    }

    /// Distance from `p` to the polyline, exactly [`polyline_distance`]`(p, self.points())`.
    pub fn distance(&self, p: Vec2) -> f32 {
        self.distance_visiting(p).0
    }

    /// [`Self::distance`] and the number of segments it measured.
    fn distance_visiting(&self, p: Vec2) -> (f32, usize) {
        let line = &self.points;
        if line.len() < 2 || !p.is_finite() {
            return (polyline_distance(p, line), line.len().saturating_sub(1));
        }
        let segments = line.len() - 1;
        let (mut best, mut visited) = (f32::INFINITY, 0);
        for &(first, c, r) in &self.chunks {
            let bound = p.distance(c) - r - CHUNK_BOUND_SLACK_M;
            if bound > 0.0 && bound * bound > best {
                continue;
            }
            let last = (first + CHUNK_SEGMENTS).min(segments);
            visited += last - first;
            for i in first..last {
                best = best.min(segment_distance2(p, line[i], line[i + 1]));
            }
        }
        (best.sqrt(), visited)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chair::ChairParams;
    use crate::perception::costmap::CostmapParams;
    use crate::perception::occupancy::{OccupancyGrid, OccupancyParams};
    use crate::scene::Scene;

    fn costmap(ron: &str) -> Costmap {
        let scene = Scene::parse(ron, "test.ron").unwrap();
        let grid =
            OccupancyGrid::from_scene(&scene, Vec2::ZERO, OccupancyParams::default()).unwrap();
        Costmap::from_grid(&grid, CostmapParams::default(), &ChairParams::default()).unwrap()
    }

    const FREE: FieldParams = FieldParams {
        cost_weight: 3.0,
        unknown_penalty: 0.5,
        approach_length: 0.0,
        approach_rate: 1.0,
    };

    #[test]
    fn in_free_space_the_field_is_the_octile_distance_and_the_path_is_straight() {
        let cm = costmap(
            r#"(version: 1, name: "t", walls: [], start: (x: 0.0, y: 0.0, theta_deg: 0.0))"#,
        );
        let goal = Pose2::new(1.025, 0.525, 0.0);
        let f = NavField::compute(&cm, goal, &FREE).unwrap();
        for p in [
            Vec2::new(-1.475, 0.525),
            Vec2::new(-0.975, -1.475),
            Vec2::new(1.025, 2.525),
        ] {
            let d = (p - goal.position()).abs() / 0.05;
            let octile = (d.max_element() - d.min_element()
                + std::f32::consts::SQRT_2 * d.min_element())
                * 0.05;
            assert!(
                (f.value_at(p) - octile).abs() < 1e-3,
                "at {p}: {} vs {octile}",
                f.value_at(p)
            );
        }
        let path = f.path_from(Vec2::new(-1.475, 0.525), 3).unwrap();
        assert!(path.iter().all(|q| (q.y - 0.525).abs() < 1e-4), "{path:?}");
        assert_eq!(*path.last().unwrap(), goal.position());
        assert!((polyline_distance(Vec2::new(0.0, 1.0), &path) - 0.475).abs() < 1e-4);
    }

    #[test]
    fn walls_cut_the_field_and_a_goal_in_an_obstacle_is_refused() {
        // A closed room around the goal: nothing outside reaches it.
        let cm = costmap(
            r#"(version: 1, name: "t", walls: [
            (from: (0.0, 0.0), to: (1.5, 0.0)), (from: (1.5, 0.0), to: (1.5, 1.5)),
            (from: (1.5, 1.5), to: (0.0, 1.5)), (from: (0.0, 1.5), to: (0.0, 0.0))],
            start: (x: -1.0, y: -1.0, theta_deg: 0.0))"#,
        );
        let f = NavField::compute(&cm, Pose2::new(0.75, 0.75, 0.0), &FREE).unwrap();
        assert!(f.value_at(Vec2::new(0.75, 0.5)).is_finite());
        assert!(f.value_at(Vec2::new(-1.0, -1.0)).is_infinite());
        assert!(f.path_from(Vec2::new(-1.0, -1.0), 3).is_none());
        assert_eq!(
            NavField::compute(&cm, Pose2::new(1.5, 0.75, 0.0), &FREE).unwrap_err(),
            FieldError::GoalInObstacle
        );
        // A goal beyond the window is reached through its edge.
        let f = NavField::compute(&cm, Pose2::new(-5.0, -1.0, 0.0), &FREE).unwrap();
        let v = f.value_at(Vec2::new(-1.0, -1.0));
        // 1.975 m of free space to the window's west edge cell (x = −2.975), then 2.025 m
        // of "unknown" beyond at 1.5 per metre.
        assert!((v - (1.975 + 2.025 * 1.5)).abs() < 0.02, "{v}");
    }

    #[test]
    fn the_edge_cells_are_every_cell_on_the_window_s_edge_once() {
        for (w, h) in [(1u32, 1u32), (1, 4), (4, 1), (2, 2), (5, 3), (120, 120)] {
            let cells: Vec<UVec2> = edge_cells(UVec2::new(w, h)).collect();
            let mut unique = cells.clone();
            unique.sort_by_key(|c| (c.y, c.x));
            unique.dedup();
            assert_eq!(unique.len(), cells.len(), "{w}×{h}: a cell twice");
            let on_edge = |c: &UVec2| c.x == 0 || c.y == 0 || c.x == w - 1 || c.y == h - 1;
            assert!(cells.iter().all(|c| c.x < w && c.y < h && on_edge(c)));
            assert_eq!(
                cells.len() as u32,
                w * h - w.saturating_sub(2) * h.saturating_sub(2)
            );
        }
    }

    #[test]
    fn a_goal_whose_approach_line_leaves_the_window_is_reached_beyond_its_edge() {
        // A wall across the whole window (and past it) between the chair and the goal. The
        // goal faces west, 1.45 m from the window's east edge: its 2 m approach line, back
        // east, leaves the window — the way in is beyond it.
        let cm = costmap(
            r#"(version: 1, name: "t", walls: [(from: (-6.0, 0.5), to: (6.0, 0.5))],
            start: (x: 0.0, y: -1.5, theta_deg: 0.0))"#,
        );
        let goal = Pose2::new(1.525, 1.525, std::f32::consts::PI);
        let chair = Vec2::new(0.025, -1.475);
        let with = |approach_length: f32| FieldParams {
            approach_length,
            ..FREE
        };
        // An approach line that ends on the window: no way from the chair.
        let short = NavField::compute_near(&cm, goal, &with(1.0), None).unwrap();
        assert!(short.value_at(chair).is_infinite());
        for near in [None, Some((chair, 3.0))] {
            let f = NavField::compute_near(&cm, goal, &with(2.0), near).unwrap();
            let v = f.value_at(chair);
            // To the east edge (2.95 m), along the outside to where the line leaves (at 1.5
            // per metre, past the wall's inflation), and back along the line (1.45 m at 1).
            let least = 2.95 + 1.5 * 0.5 + 1.45;
            assert!(v.is_finite() && v > least, "{near:?}: {v}");
            assert!(v < 2.0 * 2.95 + 1.5 * 4.0 + 1.5, "{near:?}: {v}");
            // The path leads out to an edge, not through the wall. (Its last point is the
            // goal itself.)
            let path = f.path_from(chair, 3).unwrap();
            assert!(path.iter().any(|q| q.x > 2.9), "{path:?}");
            let cells = &path[..path.len() - 1];
            assert!(
                cells.iter().all(|q| q.y < 0.3),
                "through the wall: {path:?}"
            );
        }
        // The same goal with its line blocked on the window (a box in the doorway, as it
        // were): no way in from beyond.
        let blocked = costmap(
            r#"(version: 1, name: "t", walls: [(from: (-6.0, 0.5), to: (6.0, 0.5)),
            (from: (2.5, 0.5), to: (2.5, 2.9))],
            start: (x: 0.0, y: -1.5, theta_deg: 0.0))"#,
        );
        let f = NavField::compute_near(&blocked, goal, &with(2.0), None).unwrap();
        assert!(f.value_at(chair).is_infinite());
    }

    #[test]
    fn a_prepared_polyline_gives_the_plain_distance_bit_for_bit() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for n in [0usize, 1, 2, 3, 8, 9, 17, 50, 61] {
            // A wandering path of grid-like steps, as the field's paths are.
            let mut q = Vec2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
            let points: Vec<Vec2> = (0..n)
                .map(|_| {
                    q += Vec2::new(rng.random_range(-0.07..0.07), rng.random_range(0.0..0.07));
                    q
                })
                .collect();
            let line = Polyline::new(points.clone());
            let mut skipped = 0;
            for _ in 0..400 {
                let p = q + Vec2::new(rng.random_range(-4.0..4.0), rng.random_range(-6.0..2.0));
                let (a, b) = (line.distance(p), polyline_distance(p, &points));
                assert_eq!(a.to_bits(), b.to_bits(), "n = {n}, p = {p}");
                // Points on and next to the path too.
                if let Some(&v) = points.get(n / 2) {
                    let p = v + Vec2::new(rng.random_range(-0.02..0.02), 0.0);
                    let (a, b) = (line.distance(p), polyline_distance(p, &points));
                    assert_eq!(a.to_bits(), b.to_bits(), "n = {n}, p = {p}");
                }
                skipped += n.saturating_sub(1) - line.distance_visiting(p).1;
            }
            // Most queries near one end of a long path skip the chunks at the other.
            assert!(
                n < 50 || skipped > 400 * CHUNK_SEGMENTS,
                "n = {n}: {skipped} skipped"
            );
        }
        assert!(Polyline::new(vec![]).distance(Vec2::ZERO).is_infinite());
    }

    #[test]
    fn the_approach_line_pulls_the_path_onto_the_goal_heading() {
        let cm = costmap(
            r#"(version: 1, name: "t", walls: [(from: (-3.0, 1.0), to: (3.0, 1.0), doorways: [(id: "d", offset: 3.0, width: 0.9)])],
            start: (x: 0.0, y: 0.0, theta_deg: 90.0))"#,
        );
        let goal = Pose2::new(0.0, 2.0, std::f32::consts::FRAC_PI_2);
        let with = NavField::compute(
            &cm,
            goal,
            &FieldParams {
                approach_length: 2.0,
                ..FREE
            },
        )
        .unwrap();
        // From 0.6 m off the door's axis, the path is on the axis 0.3 m before the wall.
        let path = with.path_from(Vec2::new(0.6, -0.5), 3).unwrap();
        let at = path.iter().find(|q| q.y >= 0.64).unwrap();
        assert!(at.x.abs() <= 0.05, "{at}");
    }
}
