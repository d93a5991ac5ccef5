//! Accumulation over frames (issue 13): the detector of one frame, with each wall's gap
//! evidence summed over the frames of the last [`DetectorParams::accumulate_window_s`].
//!
//! A door seen one jamb at a time while the chair turns, or one whose opening a single
//! frame sees only in part, is found in the sum. Per frame:
//! 1. ground, levelled frame and walls as in [`super::detect`];
//! 2. every wall found is moved to the world frame (by the chair's pose) and matched to a
//!    tracked wall (normals within [`DetectorParams::accumulate_wall_cos`], faces within
//!    [`DetectorParams::accumulate_wall_rho_m`] at the camera), whose line it refines; an
//!    unmatched wall starts a new track;
//! 3. the rays of the frame are tallied against each tracked wall seen in it, in bins
//!    aligned to an along-wall coordinate fixed on the wall (an anchor on the line), so the
//!    bins of every frame line up; tallies older than the window are dropped;
//! 4. the sum of a wall's tallies goes through the same gap steps as one frame's (classify,
//!    fill, trim, jambs, reveals, thickness) and each gap through the same tests (door
//!    width, seen through, jambs tall, door volume: the current frame's full-resolution
//!    volume and the accumulated strided one, so an occupied opening is rejected whether or
//!    not it is in this frame's view).
//!
//! The paper's checks are unchanged; only their evidence spans frames. The doorways are
//! reported in the current chair frame, like [`super::detect`]'s.

use std::collections::VecDeque;
use std::ops::Range;

use glam::Vec2;

use super::gaps::{self, BinTally, Bins};
use super::{
    DetectionResult, DetectorParams, Doorway, Prepared, WallLine, conclude, examine_gap, prepare,
    walls,
};
use crate::geom::Pose2;
use crate::pointcloud::PointCloud;

/// One frame's tally of a tracked wall: its time, the world index of its first bin.
#[derive(Debug, Clone)]
struct FrameTally {
    t: f64,
    first: i64,
    tally: Vec<BinTally>,
}

/// A wall tracked in the world frame.
#[derive(Debug, Clone)]
struct TrackedWall {
    /// Unit normal (world), pointing away from the side it was seen from.
    normal: Vec2,
    /// A point on the face (world); along-wall positions are measured from it.
    anchor: Vec2,
    /// Sightings so far.
    seen: u32,
    /// When it was last found in a frame, s.
    last_seen: f64,
    frames: VecDeque<FrameTally>,
}

impl TrackedWall {
    /// The wall's line in the frame of a chair at `pose`.
    fn to_chair(&self, pose: Pose2) -> WallLine {
        let n = Vec2::from_angle(-pose.theta).rotate(self.normal);
        WallLine {
            normal: n,
            rho: self.normal.dot(self.anchor - pose.position()),
            length_m: 0.0,
        }
    }

    /// The offset from chair-frame along-wall positions (from the foot point) to this
    /// wall's own (from its anchor).
    fn offset(&self, pose: Pose2) -> f32 {
        self.normal.perp().dot(pose.position() - self.anchor)
    }

    /// Folds a sighting (world normal and a point on the face) into the line.
    fn refine(&mut self, normal: Vec2, point: Vec2, params: &DetectorParams) {
        self.seen += 1;
        let a = (1.0 / self.seen as f32).max(params.accumulate_line_smoothing);
        self.normal = (self.normal + a * (normal - self.normal)).normalize_or(self.normal);
        // Keep the anchor on the refined line: move it along the normal only.
        let d = self.normal.dot(point - self.anchor);
        self.anchor += self.normal * (a * d);
    }
}

/// The detector with evidence accumulated over frames. See the module docs.
#[derive(Debug, Clone, Default)]
pub struct DoorwayAccumulator {
    walls: Vec<TrackedWall>,
}

impl DoorwayAccumulator {
    /// An accumulator with no evidence.
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets all evidence.
    pub fn reset(&mut self) {
        self.walls.clear();
    }

    /// Walls tracked now.
    pub fn tracked_walls(&self) -> usize {
        self.walls.len()
    }

    /// Detects doorways in `cloud` (chair frame), taken at time `t` (s) by a chair at
    /// `pose` (world), with the evidence of the earlier frames in the window. The doorways
    /// are in the chair frame, as [`super::detect`]'s.
    pub fn detect(
        &mut self,
        cloud: &PointCloud,
        pose: Pose2,
        t: f64,
        params: &DetectorParams,
    ) -> DetectionResult {
        self.detect_columns(cloud, pose, t, params, 0..cloud.width as usize)
    }

    /// [`Self::detect`] on the image columns `cols` only (a region of interest around a
    /// tracked doorway: the pixels outside are not read, so a cloud rendered only there,
    /// [`crate::sensors::depth::capture_columns_into`], gives the same result as a full one).
    /// Walls outside the columns are not seen in this frame; their evidence of earlier
    /// frames stays in the window. An empty `cols` reads nothing and reports
    /// [`super::NoDoorway::NoColumnsRead`] (the window's old evidence is still dropped).
    pub fn detect_columns(
        &mut self,
        cloud: &PointCloud,
        pose: Pose2,
        t: f64,
        params: &DetectorParams,
        cols: Range<usize>,
    ) -> DetectionResult {
        let window = params.accumulate_window_s as f64;
        // Old evidence goes first, whatever this frame holds.
        for w in &mut self.walls {
            while w.frames.front().is_some_and(|f| t - f.t > window) {
                w.frames.pop_front();
            }
        }
        self.walls.retain(|w| t - w.last_seen <= window);
        if !pose.is_finite() {
            return DetectionResult::none(super::NoDoorway::EmptyCloud);
        }
        if cols.start >= cols.end.min(cloud.width as usize) && !cloud.points.is_empty() {
            return DetectionResult::none(super::NoDoorway::NoColumnsRead);
        }
        let Prepared {
            depth,
            ground,
            frame,
        } = match prepare(cloud, params, cols) {
            Ok(p) => p,
            Err(reason) => return DetectionResult::none(reason),
        };
        let seen = walls::find_walls(cloud, &depth, &frame, params);
        // Match every wall of this frame to a tracked one (or start one).
        let mut in_view: Vec<usize> = Vec::new();
        for wall in &seen {
            let normal = pose.transform_vector(wall.normal);
            let point = pose.transform_point(wall.normal * wall.rho);
            let matched = self.walls.iter().position(|w| {
                let line = w.to_chair(pose);
                line.normal.dot(wall.normal) > params.accumulate_wall_cos
                    && (line.rho - wall.rho).abs() < params.accumulate_wall_rho_m
            });
            let k = match matched {
                Some(k) => {
                    self.walls[k].refine(normal, point, params);
                    k
                }
                None => {
                    if self.walls.len() >= params.accumulate_max_walls.max(1) {
                        // Drop the wall seen least recently.
                        if let Some(oldest) = (0..self.walls.len())
                            .filter(|i| !in_view.contains(i))
                            .min_by(|&a, &b| {
                                self.walls[a].last_seen.total_cmp(&self.walls[b].last_seen)
                            })
                        {
                            self.walls.remove(oldest);
                            for i in &mut in_view {
                                if *i > oldest {
                                    *i -= 1;
                                }
                            }
                        } else {
                            continue;
                        }
                    }
                    self.walls.push(TrackedWall {
                        normal,
                        anchor: point,
                        seen: 1,
                        last_seen: t,
                        frames: VecDeque::new(),
                    });
                    self.walls.len() - 1
                }
            };
            self.walls[k].last_seen = t;
            if !in_view.contains(&k) {
                in_view.push(k);
            }
        }
        // Tally this frame against each tracked wall in view; find gaps in the sums.
        let size = params.scan_bin_m.max(super::params::MIN_SCAN_BIN_M);
        let mut lines = Vec::new();
        let mut reports = Vec::new();
        let mut found: Vec<(Doorway, f32)> = Vec::new();
        for &k in &in_view {
            let w = &mut self.walls[k];
            let line = w.to_chair(pose);
            let offset = w.offset(pose);
            let Some((tally, bins)) =
                gaps::tally_wall(cloud, &depth, &frame, &line, offset, params)
            else {
                continue;
            };
            let first = ((bins.base + offset) / size).round() as i64;
            w.frames.push_back(FrameTally { t, first, tally });
            let (sum, start) = sum_frames(&w.frames);
            let bins = Bins {
                size,
                count: sum.len(),
                base: start as f32 * size - offset,
            };
            let line = WallLine {
                length_m: seen
                    .iter()
                    .filter(|s| s.normal.dot(line.normal) > params.accumulate_wall_cos)
                    .map(|s| s.length_m)
                    .fold(0.0, f32::max),
                ..line
            };
            let wi = lines.len();
            for cand in gaps::gaps_in(&sum, &bins, &frame, &line, params) {
                let (report, doorway) =
                    examine_gap(cloud, &depth, &frame, wi, &line, &cand, params);
                found.extend(doorway);
                reports.push(report);
            }
            lines.push(line);
        }
        conclude(found, reports, lines, ground, params)
    }
}

/// The sum of a wall's frame tallies over the union of their bins, and the world index of
/// its first bin.
fn sum_frames(frames: &VecDeque<FrameTally>) -> (Vec<BinTally>, i64) {
    let start = frames.iter().map(|f| f.first).min().unwrap_or(0);
    let end = frames
        .iter()
        .map(|f| f.first + f.tally.len() as i64)
        .max()
        .unwrap_or(start);
    let mut sum = vec![BinTally::EMPTY; (end - start).max(0) as usize];
    for f in frames {
        let o = (f.first - start) as usize;
        for (s, b) in sum[o..o + f.tally.len()].iter_mut().zip(&f.tally) {
            s.add(b);
        }
    }
    (sum, start)
}
