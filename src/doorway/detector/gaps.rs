//! Step 3, the gaps: every pixel's ray is followed to a wall's face plane and tallied in
//! bins along the wall (wall, open, blocked); the bins are classified, short unobserved
//! stretches filled, noisy wall ends trimmed, and the runs of non-wall bins with wall on
//! both sides become gaps, their jambs' edges placed by the face density or the reveals.
//!
//! A ray whose point lies behind the face (a jamb's reveal, a door leaf set back in the
//! wall) passed the face plane where it crossed it: it counts as open there as well as wall
//! where its point is. Seen at a grazing angle, most of an opening's rays end on the far
//! jamb's reveal; without this their crossings would be unobserved and the gap not seen
//! through. The deepest reveal point measures the wall's thickness, which places the
//! doorway's centre on the wall's centre line.
//!
//! A ray that came back "too near" is blocked where the face lies beyond the camera's
//! minimum range, but solid (wall evidence, like a wall point) where the face itself lies
//! inside it: close before a door, the wall beside the near jamb is seen only that way.
//!
//! The tally of one wall is a plain sum ([`BinTally::add`]), so the accumulator
//! (`accumulate`) can add the tallies of several frames in world-aligned bins and find the
//! gaps in the sum ([`gaps_in`]).

use std::ops::Range;

use super::DetectorParams;
use super::frame::{Frame, WallView};
use super::params::{MIN_SCAN_BIN_M, tolerance};
use super::result::WallLine;
use crate::pointcloud::{PixelStatus, PointCloud};

/// A ray this nearly parallel to the wall's face (its component along the normal, per
/// unit optical depth) never reaches it.
pub(super) const MIN_RAY_NORMAL: f32 = 1e-4;

/// A gap along a wall: its jambs, how much of it was seen through, and its support.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Gap {
    /// Along-wall positions of the jambs (relative to the wall's foot point n·rho), metres.
    pub(super) u_left: f32,
    /// Along-wall position of the right jamb, metres.
    pub(super) u_right: f32,
    /// Width between the jambs, metres.
    pub(super) width: f32,
    /// Fraction of the gap's bins seen open.
    pub(super) observed: f32,
    /// Observed wall beside the left jamb, metres.
    pub(super) jamb_left_m: f32,
    /// Observed wall beside the right jamb, metres.
    pub(super) jamb_right_m: f32,
    /// Whether both jambs reach door-frame height (or as high as the camera sees).
    pub(super) jambs_tall: bool,
    /// Whether the lintel above the gap was seen.
    pub(super) lintel_seen: bool,
    /// The wall's thickness: the deepest reveal point behind the face at either jamb, or
    /// [`DetectorParams::assumed_wall_thickness_m`] where no reveal was seen, metres.
    pub(super) thickness: f32,
    /// Wall points in the gap's bins inside the edge margins (the strided door volume).
    pub(super) inner_points: u32,
    /// Rays crossing the face plane in those bins, in the door's height band.
    pub(super) inner_rays: u32,
}

/// What a bin along the wall is.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum BinClass {
    Unknown,
    Wall,
    Open,
}

/// What the rays of one bin along the wall saw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct BinTally {
    /// Wall points in the height band (on the face or up to `max_wall_depth_m` behind it).
    wall: u32,
    /// Of those, points on the face itself (within the range tolerance), for the jambs' edges.
    face: u32,
    /// Of those, points behind the face (a jamb's reveal, seen through the gap) ...
    behind: u32,
    /// ... and the sum of their along-wall positions, metres.
    behind_u: f32,
    /// Rays that passed beyond the face in the band (a point behind it, or no return).
    open: u32,
    /// Rays stopped in front of the face in the band.
    block: u32,
    /// Rays that returned "too near" where the face itself is nearer than the camera's
    /// minimum range: what stopped them is the face or something in front of it, so the
    /// bin is solid, not open (see [`count_too_near`]).
    near: u32,
    /// Highest evidence of the wall's height, metres above the floor: its highest point,
    /// or the least height the object a `near` ray met must reach.
    top: f32,
    /// Wall points just above the door height (a lintel).
    lintel: u32,
    /// Rays whose crossing of the face plane lies in this bin, in the height band (the
    /// rays that cross an opening here, whatever they hit).
    cross: u32,
    /// Deepest point behind the face among the `behind` points, metres.
    behind_max: f32,
}

impl BinTally {
    pub(super) const EMPTY: BinTally = BinTally {
        wall: 0,
        face: 0,
        behind: 0,
        behind_u: 0.0,
        open: 0,
        block: 0,
        near: 0,
        top: f32::NEG_INFINITY,
        lintel: 0,
        cross: 0,
        behind_max: f32::NEG_INFINITY,
    };

    /// Rays that reached the bin at all.
    fn total(&self) -> u32 {
        self.solid() + self.open + self.block
    }

    /// Evidence of something solid at the face: wall points and `near` rays.
    fn solid(&self) -> u32 {
        self.wall + self.near
    }

    /// Whether the bin's solid evidence lies on the face plane rather than behind it: more
    /// face points and "too near" rays than points behind the face. The wall beside a
    /// door's jamb is face; a wall that only *crosses* the face plane (a side wall meeting
    /// it, seen along the line) puts most of its points behind the face, as does the far
    /// side of a round obstacle the line grazes. Without this test the stretch between a
    /// pillar's face and a side wall read as a doorway (issue 13: `clutter-19-0308`,
    /// `clutter-19-0052`: a cylinder 0.27 m in radius beside the room's wall, the chair
    /// sent to a goal in the room it stood in). A jamb's reveal bins are behind, but they
    /// are one or two bins at the edge.
    fn on_face(&self) -> bool {
        self.face + self.near > self.behind
    }

    /// Adds another observation of the same bin (another frame's).
    pub(super) fn add(&mut self, o: &BinTally) {
        self.wall += o.wall;
        self.face += o.face;
        self.behind += o.behind;
        self.behind_u += o.behind_u;
        self.open += o.open;
        self.block += o.block;
        self.near += o.near;
        self.top = self.top.max(o.top);
        self.lintel += o.lintel;
        self.cross += o.cross;
        self.behind_max = self.behind_max.max(o.behind_max);
    }
}

/// The bins along one wall: their size, count and the along-wall position of bin 0.
#[derive(Clone, Copy, Debug)]
pub(super) struct Bins {
    /// Bin size, metres.
    pub(super) size: f32,
    /// Number of bins.
    pub(super) count: usize,
    /// Along-wall position of the start of bin 0, metres.
    pub(super) base: f32,
}

impl Bins {
    /// The bin of along-wall position `u`, if inside.
    fn locate(&self, u: f32) -> Option<usize> {
        let b = (u - self.base) / self.size;
        if b >= 0.0 && b < self.count as f32 {
            Some(b as usize)
        } else {
            None
        }
    }
}

/// Follows the pixels' rays to a wall's face and finds the gaps along it.
pub(super) fn scan_wall(
    cloud: &PointCloud,
    depth: &[f32],
    frame: &Frame,
    wall: &WallLine,
    params: &DetectorParams,
) -> Vec<Gap> {
    match tally_wall(cloud, depth, frame, wall, 0.0, params) {
        Some((tally, bins)) => gaps_in(&tally, &bins, frame, wall, params),
        None => Vec::new(),
    }
}

/// The tally of every (strided) pixel's ray against `wall`'s face, in bins whose edges lie
/// on multiples of the bin size in the coordinate `u + offset` (u along the wall from its
/// foot point): bins of different frames then line up when `offset` moves each frame's
/// along-wall positions into one world coordinate. `None` when the camera is not in front
/// of the wall.
pub(super) fn tally_wall(
    cloud: &PointCloud,
    depth: &[f32],
    frame: &Frame,
    wall: &WallLine,
    offset: f32,
    params: &DetectorParams,
) -> Option<(Vec<BinTally>, Bins)> {
    let view = WallView::new(frame, wall);
    if view.gap0 <= 0.0 {
        return None;
    }
    let size = params.scan_bin_m.max(MIN_SCAN_BIN_M);
    let reach = frame.reach();
    let first = ((view.u_cam - reach + offset) / size).floor();
    let bins = Bins {
        size,
        count: ((2.0 * reach / size).ceil() as usize + 1).max(1),
        base: first * size - offset,
    };
    let tally = tally_rays(cloud, depth, frame, &view, &bins, params);
    Some((tally, bins))
}

/// The gaps in a tally of `wall` (one frame's, or the sum of several in the same bins).
pub(super) fn gaps_in(
    tally: &[BinTally],
    bins: &Bins,
    frame: &Frame,
    wall: &WallLine,
    params: &DetectorParams,
) -> Vec<Gap> {
    let view = WallView::new(frame, wall);
    let mut class = classify_bins(tally, params);
    fill_unobserved(&mut class, tally, bins, params);
    trim_spills(&mut class, tally, params);
    find_gaps(&class, tally, frame, wall, &view, bins, params)
}

/// Tallies what every (strided) pixel's ray saw where it meets the wall's face.
fn tally_rays(
    cloud: &PointCloud,
    depth: &[f32],
    frame: &Frame,
    view: &WallView,
    bins: &Bins,
    params: &DetectorParams,
) -> Vec<BinTally> {
    let (w, h) = (cloud.width as usize, cloud.height as usize);
    let (n, along, gap0, u_cam) = (view.n, view.along, view.gap0, view.u_cam);
    let o = frame.origin;
    let mut tally = vec![BinTally::EMPTY; bins.count];
    let (band_lo, band_hi) = (params.scan_min_height_m, params.door_height_m);
    let range_limit = frame.max_range * params.open_range_fraction;
    // Per-row and per-column parts of the ray along the normal and along the wall.
    let nrow: Vec<f32> = frame.row.iter().map(|r| n.dot(r.truncate())).collect();
    let ncol: Vec<f32> = frame.col.iter().map(|r| n.dot(r.truncate())).collect();
    let arow: Vec<f32> = frame.row.iter().map(|r| along.dot(r.truncate())).collect();
    let acol: Vec<f32> = frame.col.iter().map(|r| along.dot(r.truncate())).collect();
    let su = params.scan_stride_u.max(1) as usize;
    let sv = params.scan_stride_v.max(1) as usize;
    for v in (0..h).step_by(sv) {
        let rz = frame.row[v].z; // Column parts have no z.
        for u in frame.columns(su) {
            let den = nrow[v] + ncol[u];
            if den <= MIN_RAY_NORMAL {
                continue;
            }
            let tw = gap0 / den;
            if tw > frame.max_range {
                continue;
            }
            let ar = arow[v] + acol[u];
            let hc = o.z + tw * rz;
            let in_band = hc >= band_lo && hc <= band_hi;
            // The bin where the ray crosses the face plane, if in the band.
            let crossing = if in_band {
                bins.locate(u_cam + tw * ar)
            } else {
                None
            };
            if let Some(b) = crossing {
                tally[b].cross += 1;
            }
            let i = v * w + u;
            let t = depth[i];
            if t.is_finite() {
                let delta = (t - tw) * den;
                if delta < -tolerance(params, t) {
                    if let Some(b) = crossing {
                        tally[b].block += 1;
                    }
                } else if delta <= params.max_wall_depth_m {
                    // Behind the face (as a reveal point is): the ray passed the face
                    // plane where it crossed it (see the module docs).
                    let behind = delta
                        > params.reveal_tolerance_fraction
                            * tolerance(params, t).min(params.reveal_depth_cap_m);
                    if behind && let Some(b) = crossing {
                        tally[b].open += 1;
                    }
                    let hp = o.z + t * rz;
                    if let Some(b) = bins.locate(u_cam + t * ar) {
                        let bin = &mut tally[b];
                        if hp >= band_lo && hp <= band_hi {
                            bin.wall += 1;
                            let tol = tolerance(params, t);
                            bin.face += (delta <= tol) as u32;
                            if behind {
                                bin.behind += 1;
                                bin.behind_u += u_cam + t * ar;
                                bin.behind_max = bin.behind_max.max(delta);
                            }
                            bin.top = bin.top.max(hp);
                        } else if hp > band_hi && hp < band_hi + params.lintel_band_m {
                            bin.lintel += 1;
                        }
                    }
                } else if let Some(b) = crossing {
                    tally[b].open += 1;
                }
            } else {
                match cloud.status[i] {
                    PixelStatus::TooFar | PixelStatus::NoReturn if tw < range_limit => {
                        if let Some(b) = crossing {
                            tally[b].open += 1;
                        }
                    }
                    PixelStatus::TooNear => {
                        if let Some(b) = crossing {
                            count_too_near(&mut tally[b], tw, hc, frame, params);
                        }
                    }
                    _ => {}
                }
            }
        }
    }
    tally
}

/// Counts a ray that returned "too near" (nearer than the camera's minimum range) and
/// crossed the face plane at optical depth `tw` and height `hc`, in the crossing's bin.
///
/// Where the face lies beyond the minimum range, something stood in front of it: the ray
/// is blocked. Where the face itself is nearer than the minimum range (within the range
/// tolerance), the return is what a ray meeting the face gives: the bin is solid, wall or
/// something just in front of it, and not open. Without this a wall beside the near jamb
/// of a door the chair stands close to (the camera sits 0.35 m ahead of the chair's
/// centre, its minimum range is 0.8 m) is never wall, the gap runs on into it and is
/// rejected as too wide (issue 13: `room-13-0352`, a 1.03 m door read as 1.46–1.50 m).
///
/// How tall is what it met: the ray runs from the camera's height `o.z` to `hc`, so
/// whatever stopped it before the face reaches at least the lower of the two. That is the
/// height evidence the jamb test reads, so a low box near the chair makes no tall jamb.
fn count_too_near(bin: &mut BinTally, tw: f32, hc: f32, frame: &Frame, params: &DetectorParams) {
    if tw < frame.min_range + tolerance(params, frame.min_range) {
        bin.near += 1;
        bin.top = bin.top.max(hc.min(frame.origin.z));
    } else {
        bin.block += 1;
    }
}

/// Classifies every bin from its tally: wall, open, or unknown (too few rays, or mixed).
fn classify_bins(tally: &[BinTally], params: &DetectorParams) -> Vec<BinClass> {
    tally
        .iter()
        .map(|t| {
            let total = t.total();
            if total < params.min_bin_rays {
                BinClass::Unknown
            } else if t.solid() as f32 >= params.wall_fraction * total as f32 {
                BinClass::Wall
            } else if t.open as f32 >= params.open_fraction * total as f32 {
                BinClass::Open
            } else {
                BinClass::Unknown
            }
        })
        .collect()
}

/// Fills short unobserved stretches (sampling gaps) from their neighbours. Between a wall
/// and an open bin the stretch is open: it is either a sampling gap (an error of under one
/// pixel spacing) or the part of the face plane hidden behind a jamb's reveal, whose edge
/// is the wall's.
fn fill_unobserved(
    class: &mut [BinClass],
    tally: &[BinTally],
    bins: &Bins,
    params: &DetectorParams,
) {
    let nb = bins.count;
    let observed: Vec<bool> = tally.iter().map(|t| t.total() > 0).collect();
    let max_fill = (params.max_fill_m / bins.size).round() as usize;
    let mut b = 0;
    while b < nb {
        if observed[b] {
            b += 1;
            continue;
        }
        let start = b;
        while b < nb && !observed[b] {
            b += 1;
        }
        if start == 0 || b >= nb || b - start > max_fill {
            continue;
        }
        let (l, r) = (class[start - 1], class[b]);
        let fill = match (l, r) {
            (BinClass::Wall, BinClass::Wall) => BinClass::Wall,
            (BinClass::Open, BinClass::Open)
            | (BinClass::Wall, BinClass::Open)
            | (BinClass::Open, BinClass::Wall) => BinClass::Open,
            _ => continue,
        };
        class[start..b].fill(fill);
    }
}

/// Trims the wall bins at every end of a wall that hold only a spill of noisy points (a
/// small fraction of the wall's typical count nearby).
fn trim_spills(class: &mut [BinClass], tally: &[BinTally], params: &DetectorParams) {
    for b in 1..class.len() {
        if class[b - 1] == BinClass::Wall && class[b] != BinClass::Wall {
            trim_wall_end(class, tally, b - 1, -1, params);
        } else if class[b - 1] != BinClass::Wall && class[b] == BinClass::Wall {
            trim_wall_end(class, tally, b, 1, params);
        }
    }
}

/// Trims one wall end: `edge` is the outermost wall bin, the wall continues in direction
/// `dir`.
fn trim_wall_end(
    class: &mut [BinClass],
    tally: &[BinTally],
    edge: usize,
    dir: isize,
    params: &DetectorParams,
) {
    let nb = class.len();
    let typical: Vec<u32> = (params.trim_window_near_bins..params.trim_window_far_bins)
        .filter_map(|k| {
            let j = edge as isize + dir * k;
            (j >= 0 && (j as usize) < nb && class[j as usize] == BinClass::Wall)
                .then(|| tally[j as usize].solid())
        })
        .collect();
    if typical.len() < params.min_trim_window_bins {
        return;
    }
    let mut t = typical.clone();
    t.sort_unstable();
    let limit = t[t.len() / 2] as f32 * params.spill_fraction;
    let mut e = edge as isize;
    for _ in 0..params.max_trim_bins {
        if e < 0
            || e as usize >= nb
            || class[e as usize] != BinClass::Wall
            || tally[e as usize].solid() as f32 >= limit
        {
            break;
        }
        class[e as usize] = BinClass::Unknown;
        e += dir;
    }
}

/// The gaps: maximal runs of non-wall bins with enough wall on both sides.
fn find_gaps(
    class: &[BinClass],
    tally: &[BinTally],
    frame: &Frame,
    wall: &WallLine,
    view: &WallView,
    bins: &Bins,
    params: &DetectorParams,
) -> Vec<Gap> {
    let nb = bins.count;
    let (bin, base) = (bins.size, bins.base);
    let min_jamb = ((params.min_jamb_m / bin).round() as usize).max(1);
    let mut gaps = Vec::new();
    let mut b = 0;
    while b < nb {
        if class[b] != BinClass::Wall {
            b += 1;
            continue;
        }
        // b is a wall bin; find the next non-wall run.
        while b < nb && class[b] == BinClass::Wall {
            b += 1;
        }
        let start = b;
        while b < nb && class[b] != BinClass::Wall {
            b += 1;
        }
        if b >= nb || start == 0 {
            break;
        }
        let end = b; // First wall bin after the run.
        let run = end - start;
        if run == 0 {
            continue;
        }
        // Observed wall extent on each side, and how much of it lies on the face plane.
        let left = (0..start).rev().take_while(|&k| class[k] == BinClass::Wall);
        let right = (end..nb).take_while(|&k| class[k] == BinClass::Wall);
        let (left_jamb, right_jamb) = (left.clone().count(), right.clone().count());
        if left_jamb < min_jamb || right_jamb < min_jamb {
            continue;
        }
        if left.filter(|&k| tally[k].on_face()).count() < min_jamb
            || right.filter(|&k| tally[k].on_face()).count() < min_jamb
        {
            // The "wall" beside the gap is something that runs away behind the face plane
            // (see [`BinTally::on_face`]), not the wall going on beside a door.
            continue;
        }
        let open = class[start..end]
            .iter()
            .filter(|c| **c == BinClass::Open)
            .count();
        let (el, er) = place_jamb_edges(class, tally, start..end, params);
        // Where a jamb's reveal is seen, its points lie exactly at the edge: use their mean.
        let u_left = locate_reveal(tally, el, params).unwrap_or(base + el as f32 * bin);
        let u_right = locate_reveal(tally, er, params).unwrap_or(base + er as f32 * bin);
        // The jambs' tops: as high as the camera sees at their distance, or door-frame height.
        let k = min_jamb.max(params.jamb_top_bins);
        let lt = find_highest_point(tally, start.saturating_sub(k)..start);
        let rt = find_highest_point(tally, end..(end + k).min(nb));
        let (n, along) = (view.n, view.along);
        let (o, oh) = (frame.origin, frame.origin.truncate());
        let seen_top = |u_rel: f32| {
            let p = n * wall.rho + along * u_rel;
            o.z + frame.top_slope * (p - oh).length() - params.jamb_top_margin_m
        };
        let need_l = params.min_jamb_height_m.min(seen_top(u_left));
        let need_r = params.min_jamb_height_m.min(seen_top(u_right));
        let lintel_seen = tally[start..end].iter().map(|t| t.lintel).sum::<u32>()
            >= params.min_bin_rays * params.lintel_min_rays_factor;
        let thickness = [el, er]
            .into_iter()
            .filter_map(|e| measure_reveal_depth(tally, e, params))
            .fold(None, |a: Option<f32>, d| Some(a.map_or(d, |a| a.max(d))))
            .map(|d| d.clamp(params.min_wall_thickness_m, params.max_wall_depth_m))
            .unwrap_or(params.assumed_wall_thickness_m);
        let (inner_points, inner_rays) = tally_inner(tally, bins, u_left, u_right, params);
        gaps.push(Gap {
            u_left,
            u_right,
            width: u_right - u_left,
            observed: open as f32 / run as f32,
            jamb_left_m: left_jamb as f32 * bin,
            jamb_right_m: right_jamb as f32 * bin,
            jambs_tall: lt >= need_l && rt >= need_r,
            lintel_seen,
            thickness,
            inner_points,
            inner_rays,
        });
    }
    gaps
}

/// The jambs' edges (bin indices) of the gap `run` at a fraction of the face's typical
/// density (unbiased for a bin the face only partly covers; reveal points behind the face
/// do not move it); the run's own ends where a side has no face density.
fn place_jamb_edges(
    class: &[BinClass],
    tally: &[BinTally],
    run: Range<usize>,
    params: &DetectorParams,
) -> (usize, usize) {
    let nb = class.len();
    let (start, end) = (run.start, run.end);
    let (near, far, search) = (
        params.edge_window_near_bins,
        params.edge_window_far_bins,
        params.edge_search_bins,
    );
    let typical = |range: Range<usize>| {
        let mut c: Vec<u32> = range
            .filter(|&k| class[k] == BinClass::Wall)
            .map(|k| tally[k].face)
            .collect();
        c.sort_unstable();
        c.get(c.len() / 2).copied().unwrap_or(0) as f32
    };
    let half_l = params.edge_density_fraction
        * typical(start.saturating_sub(far)..start.saturating_sub(near));
    let mut el = start.saturating_sub(near);
    while el < start + search && el < end && tally[el].face as f32 >= half_l {
        el += 1;
    }
    let half_r = params.edge_density_fraction * typical((end + near).min(nb)..(end + far).min(nb));
    let mut er = (end + near).min(nb);
    while er > end.saturating_sub(search) && er > el && tally[er - 1].face as f32 >= half_r {
        er -= 1;
    }
    if half_l > 0.0 && half_r > 0.0 && er > el {
        (el, er)
    } else {
        (start, end)
    }
}

/// The mean along-wall position of the reveal points near bin `centre`, if there are
/// enough of them.
fn locate_reveal(tally: &[BinTally], centre: usize, params: &DetectorParams) -> Option<f32> {
    let range = centre.saturating_sub(params.reveal_window_bins)
        ..(centre + params.reveal_window_bins).min(tally.len());
    let n: u32 = tally[range.clone()].iter().map(|t| t.behind).sum();
    let sum: f32 = tally[range].iter().map(|t| t.behind_u).sum();
    (n >= params.reveal_min_rays_factor * params.min_bin_rays).then(|| sum / n as f32)
}

/// How deep behind the face the reveal near bin `centre` reaches (its deepest point), if
/// there are enough reveal points to place it, metres.
fn measure_reveal_depth(tally: &[BinTally], centre: usize, params: &DetectorParams) -> Option<f32> {
    let range = centre.saturating_sub(params.reveal_window_bins)
        ..(centre + params.reveal_window_bins).min(tally.len());
    let n: u32 = tally[range.clone()].iter().map(|t| t.behind).sum();
    (n >= params.reveal_min_rays_factor * params.min_bin_rays).then(|| {
        tally[range]
            .iter()
            .map(|t| t.behind_max)
            .fold(f32::NEG_INFINITY, f32::max)
    })
}

/// Wall points and crossing rays in the bins between `u_left` and `u_right`, less the
/// edge margin on each side (the door volume as the strided scan sees it).
fn tally_inner(
    tally: &[BinTally],
    bins: &Bins,
    u_left: f32,
    u_right: f32,
    params: &DetectorParams,
) -> (u32, u32) {
    let (ul, ur) = (
        u_left + params.edge_margin_m,
        u_right - params.edge_margin_m,
    );
    if ur <= ul {
        return (0, 0);
    }
    let lo = ((ul - bins.base) / bins.size).ceil().max(0.0) as usize;
    let hi = (((ur - bins.base) / bins.size).floor().max(0.0) as usize).min(tally.len());
    tally
        .get(lo..hi.max(lo))
        .unwrap_or(&[])
        .iter()
        .fold((0, 0), |(p, r), t| (p + t.wall, r + t.cross))
}

/// The highest wall point over the bins `range`, metres above the floor.
fn find_highest_point(tally: &[BinTally], range: Range<usize>) -> f32 {
    range
        .map(|k| tally[k].top)
        .fold(f32::NEG_INFINITY, f32::max)
}
