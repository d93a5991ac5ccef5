//! The score: a doorway's confidence from how well each step saw it (weights in
//! [`DetectorParams`]), the order of the doorways found, and the reason given when none is.

use glam::Vec2;

use super::DetectorParams;
use super::gaps::Gap;
use super::result::{Doorway, GapReport, NoDoorway};

/// The observed-fraction term's denominator is at least this (a `min_observed_fraction`
/// of 1 leaves nothing to scale).
const MIN_OBSERVED_SPAN: f32 = 1e-3;

/// Widths in a [`NoDoorway::NoGapOfDoorWidth`] report are rounded to 1 / this metres (cm).
const WIDTH_REPORT_STEPS_PER_M: f32 = 100.0;

/// The confidence of a gap that passed every test, with `points` in its door volume of
/// `limit` at most: a weighted sum of how much of it was seen through, how much wall was
/// seen beside the shorter jamb, how empty the volume is, plus a bonus for a seen lintel,
/// clamped to [0, 1].
pub(super) fn score_confidence(
    cand: &Gap,
    points: usize,
    limit: f32,
    params: &DetectorParams,
) -> f32 {
    let occ = 1.0 - points as f32 / limit.max(1.0);
    let obs = ((cand.observed - params.min_observed_fraction)
        / (1.0 - params.min_observed_fraction).max(MIN_OBSERVED_SPAN))
    .clamp(0.0, 1.0);
    let jamb = (cand.jamb_left_m.min(cand.jamb_right_m) / params.confidence_jamb_m).clamp(0.0, 1.0);
    let lintel = if cand.lintel_seen {
        params.confidence_lintel_bonus
    } else {
        0.0
    };
    (params.confidence_base
        + params.confidence_observed_weight * obs
        + params.confidence_jamb_weight * jamb
        + params.confidence_volume_weight * occ
        + lintel)
        .clamp(0.0, 1.0)
}

/// Tie-break cost of a doorway seen from a camera at `camera` (floor plan): its distance
/// plus the obliquity of the view, radians.
pub(super) fn measure_tie_cost(doorway: &Doorway, camera: Vec2) -> f32 {
    let to = doorway.center - camera;
    let oblique = to
        .normalize_or_zero()
        .dot(doorway.normal)
        .clamp(-1.0, 1.0)
        .acos();
    to.length() + oblique
}

/// Orders the doorways found (with their tie-break costs): highest confidence first,
/// near-ties to the nearest, most frontal one; then keeps each doorway once.
pub(super) fn rank(mut found: Vec<(Doorway, f32)>, params: &DetectorParams) -> Vec<Doorway> {
    let best_conf = found.iter().map(|(d, _)| d.confidence).fold(0.0, f32::max);
    found.sort_by(|a, b| {
        let ta = a.0.confidence >= best_conf - params.confidence_tie;
        let tb = b.0.confidence >= best_conf - params.confidence_tie;
        tb.cmp(&ta).then(if ta && tb {
            a.1.total_cmp(&b.1)
        } else {
            b.0.confidence.total_cmp(&a.0.confidence)
        })
    });
    dedupe(found.into_iter().map(|(d, _)| d).collect(), params)
}

/// The most informative reason among rejected gaps.
pub(super) fn summarise(gaps: &[GapReport], walls: usize, params: &DetectorParams) -> NoDoorway {
    if gaps.is_empty() {
        return NoDoorway::NoGap { walls };
    }
    if let Some(points) = gaps
        .iter()
        .filter_map(|g| match g.rejected {
            Some(NoDoorway::GapOccupied { points }) => Some(points),
            _ => None,
        })
        .max()
    {
        return NoDoorway::GapOccupied { points };
    }
    if gaps
        .iter()
        .any(|g| g.rejected == Some(NoDoorway::JambsTooLow))
    {
        return NoDoorway::JambsTooLow;
    }
    if gaps
        .iter()
        .any(|g| g.rejected == Some(NoDoorway::GapNotObserved))
    {
        return NoDoorway::GapNotObserved;
    }
    let mut widths: Vec<f32> = gaps
        .iter()
        .map(|g| (g.width_m * WIDTH_REPORT_STEPS_PER_M).round() / WIDTH_REPORT_STEPS_PER_M)
        .collect();
    widths.sort_by(f32::total_cmp);
    widths.dedup();
    NoDoorway::NoGapOfDoorWidth {
        min_m: params.min_door_width_m,
        max_m: params.max_door_width_m,
        widths_m: widths,
    }
}

/// The same doorway found on two walls (e.g. two parallel lines of one thick wall) is kept once.
fn dedupe(ds: Vec<Doorway>, params: &DetectorParams) -> Vec<Doorway> {
    let mut out: Vec<Doorway> = Vec::new();
    for d in ds {
        if !out.iter().any(|o| {
            o.center.distance(d.center) < params.duplicate_distance_m
                && o.normal.dot(d.normal) > params.duplicate_cos
        }) {
            out.push(d);
        }
    }
    out
}
