//! The detector's parameters ([`DetectorParams`], defaults for a Kinect v1 at indoor
//! doorways), their validation, and the range tolerance every step uses.

use serde::{Deserialize, Serialize};

/// Parameters of the detector. Defaults suit a Kinect v1 at indoor doorways.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DetectorParams {
    /// Narrowest clear width that is a doorway, metres (ADA 2010 §404.2.3: 32 in ≈ 0.815 m).
    pub min_door_width_m: f32,
    /// Widest opening that is still a door, metres (a 48 in leaf ≈ 1.22 m).
    pub max_door_width_m: f32,
    /// Measurement allowance on the door width range, metres.
    pub width_tolerance_m: f32,
    /// Top of the door volume and of the band the gap must be clear in, metres (below a
    /// standard 2.03 m lintel, which therefore does not close the gap).
    pub door_height_m: f32,
    /// Wall thickness assumed to place the centre on the wall's centre line (only the
    /// near face is measured), metres (a framed interior wall: 0.12 m).
    pub assumed_wall_thickness_m: f32,
    /// The floor is searched within ± this of the mount's nominal floor height, metres.
    pub ground_search_m: f32,
    /// Distance to the fitted floor plane within which a point is a floor inlier, metres.
    pub ground_inlier_m: f32,
    /// Largest accepted tilt of the fitted floor against the expected one, degrees.
    pub max_ground_tilt_deg: f32,
    /// Fewest floor inliers (in the strided ground sample) for a ground plane.
    pub min_ground_points: usize,
    /// Pixel stride of the ground sample.
    pub ground_stride: u32,
    /// Bottom of the height band of the points that make walls, metres above the floor.
    pub wall_band_min_m: f32,
    /// Top of the wall height band, metres above the floor.
    pub wall_band_max_m: f32,
    /// Pixel stride of the wall (Hough) sample.
    pub wall_stride: u32,
    /// Cell size of the floor-plan grid the Hough transform reads, metres.
    pub grid_cell_m: f32,
    /// Angular step of the Hough accumulator, degrees.
    pub hough_angle_step_deg: f32,
    /// Distance step of the Hough accumulator, metres.
    pub hough_rho_step_m: f32,
    /// Shortest wall (total length of its cells), metres.
    pub min_wall_length_m: f32,
    /// Most walls examined per frame.
    pub max_walls: usize,
    /// Range tolerance of a point against a plane: base + quadratic·z², metres (about
    /// 4σ of the Kinect noise plus half a quantisation step); this is the base.
    pub range_tolerance_base_m: f32,
    /// Quadratic coefficient of the range tolerance, metres per square metre.
    pub range_tolerance_quadratic_per_m: f32,
    /// Points up to this far behind a wall's face belong to the wall (its thickness, the
    /// jambs' reveals, a door leaf), metres.
    pub max_wall_depth_m: f32,
    /// Lowest height at which rays and points take part in the gap scan, metres (above
    /// the floor's noise).
    pub scan_min_height_m: f32,
    /// Bin size along a wall for the gap scan, metres.
    pub scan_bin_m: f32,
    /// Column stride of the gap scan.
    pub scan_stride_u: u32,
    /// Row stride of the gap scan.
    pub scan_stride_v: u32,
    /// Unobserved stretches up to this long between observed bins are sampling gaps and
    /// are filled from their neighbours, metres.
    pub max_fill_m: f32,
    /// Fewest rays for a bin to be classified.
    pub min_bin_rays: u32,
    /// A bin is wall if at least this fraction of its rays returned a wall point.
    pub wall_fraction: f32,
    /// Observed wall needed on each side of a gap, metres; as much of it must lie on the
    /// wall's face plane (bins with more points on the face than behind it), which a side
    /// wall merely crossing the plane does not.
    pub min_jamb_m: f32,
    /// Fraction of a gap that must have been seen through.
    pub min_observed_fraction: f32,
    /// The jambs must have wall points up to this height (or as high as the camera sees
    /// there), metres: low furniture is not a door frame.
    pub min_jamb_height_m: f32,
    /// The door volume starts this far above the floor, metres (floor noise).
    pub floor_margin_m: f32,
    /// The door volume stays this far inside the jambs, metres (reveal points).
    pub edge_margin_m: f32,
    /// The door is open if the door volume holds at most this many points ...
    pub max_volume_points: usize,
    /// ... or at most this fraction of the rays that cross the opening.
    pub max_volume_fraction: f32,
    /// Confidences within this of the best are ties, broken by distance and obliquity.
    pub confidence_tie: f32,
    /// Bin size of the height histogram that finds the floor band, metres.
    pub ground_histogram_bin_m: f32,
    /// Half-width of the band around the histogram's floor height that the first plane fit uses, metres (later fits use `ground_inlier_m`).
    pub ground_initial_band_m: f32,
    /// Least-squares plane fits, each on the inliers of the one before.
    pub ground_fit_iterations: usize,
    /// Hough votes a wall needs per grid cell of `min_wall_length_m` (a wall seen at an angle or with holes fills fewer cells than its length).
    pub hough_votes_per_cell: f32,
    /// Fewest Hough votes for a wall, whatever its length.
    pub min_hough_votes: f32,
    /// Weighted total-least-squares refinements of a Hough line.
    pub wall_refine_passes: usize,
    /// A wall's face must be at least this far from the camera, metres (a plane through the camera is not a wall it looks at).
    pub min_wall_distance_m: f32,
    /// Two walls whose normals' cosine exceeds this ...
    pub wall_merge_cos: f32,
    /// ... and whose distances differ by less than this (metres) are one wall.
    pub wall_merge_rho_m: f32,
    /// A bin is open if at least this fraction of its rays passed beyond the wall.
    pub open_fraction: f32,
    /// Wall points up to this far above `door_height_m` are the lintel's, metres.
    pub lintel_band_m: f32,
    /// A ray without a return counts as open only if the wall is nearer than this fraction of the camera's maximum range.
    pub open_range_fraction: f32,
    /// A point is behind the face (a jamb's reveal) if it lies deeper than this fraction of the range tolerance ...
    pub reveal_tolerance_fraction: f32,
    /// ... with the tolerance capped at this, metres.
    pub reveal_depth_cap_m: f32,
    /// Wall bins from this many ...
    pub trim_window_near_bins: isize,
    /// ... up to (not including) this many bins inside a wall's end give its typical count.
    pub trim_window_far_bins: isize,
    /// Fewest wall bins in that window for the end to be trimmed at all.
    pub min_trim_window_bins: usize,
    /// A wall bin at a wall's end holding less than this fraction of the typical (median) count is a spill of noisy points and is trimmed ...
    pub spill_fraction: f32,
    /// ... up to this many bins.
    pub max_trim_bins: usize,
    /// A jamb's typical face density is the median over the wall bins from this many ...
    pub edge_window_near_bins: usize,
    /// ... up to (not including) this many bins outside the gap.
    pub edge_window_far_bins: usize,
    /// A jamb's edge is searched up to this many bins into the gap.
    pub edge_search_bins: usize,
    /// A jamb's edge is where the face density falls below this fraction of its typical density.
    pub edge_density_fraction: f32,
    /// Reveal points within this many bins of a jamb's edge place it.
    pub reveal_window_bins: usize,
    /// Reveal points needed to place an edge, in multiples of `min_bin_rays`.
    pub reveal_min_rays_factor: u32,
    /// A jamb's top is the highest wall point over at least this many bins beside the gap (at least `min_jamb_m`).
    pub jamb_top_bins: usize,
    /// A jamb need only reach this far below the highest point the camera sees above it, metres.
    pub jamb_top_margin_m: f32,
    /// Lintel points over the gap that make the lintel seen, in multiples of `min_bin_rays`.
    pub lintel_min_rays_factor: u32,
    /// The pixel box of the door volume is projected from this far in front of the wall's face to this far behind its back face, metres.
    pub volume_face_margin_m: f32,
    /// A corner of that box nearer to the camera plane than this (metres) makes the whole image the box.
    pub min_projection_depth_m: f32,
    /// Confidence of a doorway that passed every test, before the terms below.
    pub confidence_base: f32,
    /// Weight of how much of the gap was seen through (0 at `min_observed_fraction`, 1 all).
    pub confidence_observed_weight: f32,
    /// Weight of how much wall was seen beside the shorter jamb (1 at `confidence_jamb_m`).
    pub confidence_jamb_weight: f32,
    /// Wall beside a jamb that earns the whole jamb term, metres.
    pub confidence_jamb_m: f32,
    /// Weight of how empty the door volume is against its threshold.
    pub confidence_volume_weight: f32,
    /// Added when the lintel was seen.
    pub confidence_lintel_bonus: f32,
    /// Doorways whose centres are nearer than this (metres) ...
    pub duplicate_distance_m: f32,
    /// ... and whose normals' cosine exceeds this are one doorway (e.g. found on both lines of a thick wall).
    pub duplicate_cos: f32,
    /// Thinnest wall the reveal depth may measure, metres (below it the measurement is
    /// noise on the face; the generated scenes' walls are 0.10–0.35 m thick).
    pub min_wall_thickness_m: f32,
    /// The accumulator (`DoorwayAccumulator`) sums each wall's tallies over the frames of
    /// the last this many seconds (issue 13: a door seen one jamb at a time while the chair
    /// turns; 3 s is six frames at the 2 Hz re-detection rate, a 90° turn at 0.5 rad/s).
    pub accumulate_window_s: f32,
    /// A wall found in a frame is a tracked wall if their normals' cosine exceeds this ...
    pub accumulate_wall_cos: f32,
    /// ... and their faces lie within this of each other at the camera, metres.
    pub accumulate_wall_rho_m: f32,
    /// Weight of a new sighting in a tracked wall's line (at least; the first sightings are
    /// averaged equally).
    pub accumulate_line_smoothing: f32,
    /// Most walls the accumulator tracks.
    pub accumulate_max_walls: usize,
    /// Re-detect a tracked doorway on a region of interest (issue 15): once the tracker has
    /// held it through `roi_min_detections` consistent detections in a row, the simulation
    /// renders and reads only the image columns around it ([`super::roi_columns`]); any
    /// miss (or a doorway out of view, or too wide a region) goes back to the full frame.
    pub roi_enabled: bool,
    /// The region of interest reaches this far along the wall beyond each jamb of the
    /// tracked doorway (the jambs' wall evidence, its trim and edge windows, the reveals
    /// and a tracking error), metres.
    pub roi_margin_m: f32,
    /// ... and this far in front of and behind the tracked wall's centre line (its faces,
    /// a door leaf, the door volume's face margin), metres.
    pub roi_depth_m: f32,
    /// ... and this many pixels beyond the columns the region projects to on each side.
    pub roi_pad_px: u32,
    /// Consistent detections in a row before the region of interest is used.
    pub roi_min_detections: u32,
    /// A region wider than this fraction of the image is read as the full frame.
    pub roi_max_fraction: f32,
    /// Skip the frame while the tracked doorway is out of the camera's view (issue 15): its
    /// centre outside the horizontal field of view or the range, as when the chair is in or
    /// past it. No column is rendered or read ([`NoDoorway::NoColumnsRead`](super::NoDoorway)),
    /// so the tracker sees a miss and holds the goal, as it did after the full frame's
    /// detection, which cannot see the doorway from there. Off by default: with the collision
    /// monitor and the footprint-clearance planner it took the guarded stress test from 0 to
    /// 3 episodes colliding while blending (the accumulator also loses those frames' wall
    /// evidence); on, it saves about a fifth of an assisted second.
    pub skip_out_of_view: bool,
}

impl Default for DetectorParams {
    fn default() -> Self {
        Self {
            min_door_width_m: 0.81,
            max_door_width_m: 1.22,
            width_tolerance_m: 0.02,
            door_height_m: 2.0,
            assumed_wall_thickness_m: 0.12,
            ground_search_m: 0.3,
            ground_inlier_m: 0.04,
            max_ground_tilt_deg: 8.0,
            min_ground_points: 60,
            ground_stride: 4,
            wall_band_min_m: 0.2,
            wall_band_max_m: 2.0,
            wall_stride: 2,
            grid_cell_m: 0.025,
            hough_angle_step_deg: 1.0,
            hough_rho_step_m: 0.05,
            min_wall_length_m: 0.5,
            max_walls: 8,
            range_tolerance_base_m: 0.04,
            range_tolerance_quadratic_per_m: 0.006,
            max_wall_depth_m: 0.3,
            scan_min_height_m: 0.1,
            scan_bin_m: 0.01,
            scan_stride_u: 1,
            scan_stride_v: 2,
            max_fill_m: 0.05,
            min_bin_rays: 2,
            wall_fraction: 0.3,
            min_jamb_m: 0.05,
            min_observed_fraction: 0.7,
            min_jamb_height_m: 1.0,
            floor_margin_m: 0.1,
            edge_margin_m: 0.04,
            max_volume_points: 10,
            max_volume_fraction: 0.02,
            confidence_tie: 0.05,
            ground_histogram_bin_m: 0.02,
            ground_initial_band_m: 0.06,
            ground_fit_iterations: 4,
            hough_votes_per_cell: 0.7,
            min_hough_votes: 3.0,
            wall_refine_passes: 3,
            min_wall_distance_m: 0.2,
            wall_merge_cos: 0.996,
            wall_merge_rho_m: 0.1,
            open_fraction: 0.6,
            lintel_band_m: 0.6,
            open_range_fraction: 0.98,
            reveal_tolerance_fraction: 0.5,
            reveal_depth_cap_m: 0.05,
            trim_window_near_bins: 5,
            trim_window_far_bins: 15,
            min_trim_window_bins: 5,
            spill_fraction: 0.25,
            max_trim_bins: 4,
            edge_window_near_bins: 4,
            edge_window_far_bins: 15,
            edge_search_bins: 3,
            edge_density_fraction: 0.5,
            reveal_window_bins: 3,
            reveal_min_rays_factor: 4,
            jamb_top_bins: 10,
            jamb_top_margin_m: 0.1,
            lintel_min_rays_factor: 3,
            volume_face_margin_m: 0.2,
            min_projection_depth_m: 0.05,
            confidence_base: 0.2,
            confidence_observed_weight: 0.3,
            confidence_jamb_weight: 0.25,
            confidence_jamb_m: 0.2,
            confidence_volume_weight: 0.25,
            confidence_lintel_bonus: 0.1,
            duplicate_distance_m: 0.3,
            duplicate_cos: 0.9,
            min_wall_thickness_m: 0.05,
            accumulate_window_s: 3.0,
            accumulate_wall_cos: 0.996,
            accumulate_wall_rho_m: 0.1,
            accumulate_line_smoothing: 0.2,
            accumulate_max_walls: 16,
            roi_enabled: true,
            roi_margin_m: 0.35,
            roi_depth_m: 0.3,
            roi_pad_px: 8,
            roi_min_detections: 2,
            roi_max_fraction: 0.85,
            skip_out_of_view: false,
        }
    }
}

impl DetectorParams {
    /// Checks the parameters a user could set; the error names the field.
    pub fn validate(&self) -> Result<(), crate::InputError> {
        let err = |field: &str, msg: String| {
            Err(crate::InputError::value(format!("detector `{field}`"), msg))
        };
        let positive = [
            ("min_door_width_m", self.min_door_width_m),
            ("door_height_m", self.door_height_m),
            ("ground_search_m", self.ground_search_m),
            ("ground_inlier_m", self.ground_inlier_m),
            ("range_tolerance_base_m", self.range_tolerance_base_m),
            ("max_wall_depth_m", self.max_wall_depth_m),
            ("min_wall_length_m", self.min_wall_length_m),
            ("ground_histogram_bin_m", self.ground_histogram_bin_m),
            ("confidence_jamb_m", self.confidence_jamb_m),
            ("min_wall_thickness_m", self.min_wall_thickness_m),
            ("accumulate_window_s", self.accumulate_window_s),
            ("accumulate_wall_rho_m", self.accumulate_wall_rho_m),
            ("roi_margin_m", self.roi_margin_m),
            ("roi_depth_m", self.roi_depth_m),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return err(field, format!("must be a positive number, got {v}"));
            }
        }
        if !(self.max_door_width_m.is_finite() && self.max_door_width_m > self.min_door_width_m) {
            return err(
                "max_door_width_m",
                format!(
                    "must exceed min_door_width_m ({} m), got {}",
                    self.min_door_width_m, self.max_door_width_m
                ),
            );
        }
        for (field, v, lo) in [
            ("grid_cell_m", self.grid_cell_m, MIN_GRID_CELL_M),
            (
                "hough_rho_step_m",
                self.hough_rho_step_m,
                MIN_HOUGH_RHO_STEP_M,
            ),
            ("scan_bin_m", self.scan_bin_m, MIN_SCAN_BIN_M),
            (
                "hough_angle_step_deg",
                self.hough_angle_step_deg,
                MIN_HOUGH_ANGLE_STEP_DEG,
            ),
        ] {
            if !(v.is_finite() && v >= lo && v <= 1.0) {
                return err(field, format!("must lie between {lo} and 1, got {v}"));
            }
        }
        for (field, v) in [
            ("wall_fraction", self.wall_fraction),
            ("min_observed_fraction", self.min_observed_fraction),
            ("max_volume_fraction", self.max_volume_fraction),
            ("open_fraction", self.open_fraction),
            ("spill_fraction", self.spill_fraction),
            ("edge_density_fraction", self.edge_density_fraction),
            ("accumulate_wall_cos", self.accumulate_wall_cos),
            ("accumulate_line_smoothing", self.accumulate_line_smoothing),
            ("roi_max_fraction", self.roi_max_fraction),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return err(field, format!("must be a fraction in [0, 1], got {v}"));
            }
        }
        for (field, v) in [
            ("ground_stride", self.ground_stride),
            ("wall_stride", self.wall_stride),
            ("scan_stride_u", self.scan_stride_u),
            ("scan_stride_v", self.scan_stride_v),
        ] {
            if v == 0 {
                return err(field, "a pixel stride must be at least 1".into());
            }
        }
        Ok(())
    }
}

/// Smallest floor-plan grid cell, metres.
pub(super) const MIN_GRID_CELL_M: f32 = 0.005;

/// Smallest distance step of the Hough accumulator, metres.
pub(super) const MIN_HOUGH_RHO_STEP_M: f32 = 0.005;

/// Smallest angular step of the Hough accumulator, degrees.
pub(super) const MIN_HOUGH_ANGLE_STEP_DEG: f32 = 0.1;

/// Smallest bin of the gap scan, metres.
pub(super) const MIN_SCAN_BIN_M: f32 = 0.001;

/// Farthest reach of the detector's grids, metres (a guard against a cloud whose camera
/// claims an absurd range).
pub(super) const MAX_REACH_M: f32 = 12.0;

/// Range tolerance at optical depth `z`.
pub(super) fn tolerance(params: &DetectorParams, z: f32) -> f32 {
    params.range_tolerance_base_m + params.range_tolerance_quadratic_per_m * z * z
}
