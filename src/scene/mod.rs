//! Scenes: the RON file format, its validation, and the 2.5-D solids it describes.
//!
//! A scene is loaded once ([`Scene::load`]) and then shared read-only by physics, sensors,
//! rendering and evaluation. Loading validates everything a user could get wrong and
//! reports it as an [`InputError`] naming the file, the place and what was expected.
//!
//! ```
//! use blendchair::scene::Scene;
//! let scene = Scene::load("scenes/open_doorway.ron").unwrap();
//! let truth = scene.truth.unwrap();
//! assert!(truth.width > 0.8 && truth.width < 0.92);
//! ```

pub mod format;
pub mod gazebo;
pub mod generate;
pub mod solids;

use std::path::{Path, PathBuf};

use glam::Vec2;

use crate::chair::ChairParams;
use crate::error::InputError;
use crate::geom::Pose2;
pub use format::*;
pub use solids::*;

/// Thickness of a closed door leaf, metres.
pub const DOOR_LEAF_THICKNESS: f32 = 0.045;

/// The smallest size a scene may give anything that becomes a footprint, metres: a wall's
/// or box's thickness, a cylinder's radius, a doorway's width and lintel, a wall's length.
///
/// Scenes are validated in f64 but built in f32; within [`MAX_EXTENT_M`] f32 numbers are
/// spaced at most 61 µm apart (2⁻¹⁴ m below 1024 m), so a feature of 1 mm spans at least 16
/// of those steps and its footprint cannot collapse into a line or a point.
pub const MIN_FEATURE_M: f64 = 0.001;

/// The largest |x| or |y| of any point of a scene (wall ends and faces, obstacle corners and
/// rims, the start position), and the largest height, metres.
///
/// 1 km is far more than any indoor scene needs and keeps f32's spacing (at most 61 µm,
/// see [`MIN_FEATURE_M`]) far below the smallest feature. Scenes in georeferenced
/// coordinates (UTM eastings of 500 000 m, where f32 steps are 3 cm to 0.5 m) are refused
/// and must be re-centred near the origin.
pub const MAX_EXTENT_M: f64 = 1_000.0;

/// The most walls a scene may have. Every solid becomes a rapier collider and is tested by
/// every depth ray; 100 000 walls took a minute and 23 GB in rapier's broad phase.
pub const MAX_WALLS: usize = 10_000;

/// The most free-standing obstacles a scene may have (for the same reason as [`MAX_WALLS`]).
pub const MAX_OBSTACLES: usize = 10_000;

/// The most doorways a scene may have in all its walls together; each adds up to three
/// solids (the wall piece after it, a lintel and a door leaf).
pub const MAX_DOORWAYS: usize = 1_000;

/// The most solids (wall pieces, lintels, door leaves and obstacles) a scene may build:
/// the budget physics, the sensors and rendering are sized for.
pub const MAX_SOLIDS: usize = 10_000;

/// The ground-truth doorway of a scene, derived from its geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoorwayTruth {
    /// Centre of the opening on the floor, on the wall's centre line.
    pub center: Vec2,
    /// Unit normal of the wall pointing away from the chair's start side (the direction
    /// of travel through the door).
    pub normal: Vec2,
    /// Clear width, metres.
    pub width: f32,
    /// Lintel height, metres.
    pub lintel: f32,
    /// Thickness of the wall the doorway is in.
    pub wall_thickness: f32,
    /// Whether a door leaf closes it.
    pub closed: bool,
}

/// A validated scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Where it was loaded from (empty for scenes built in code).
    pub path: PathBuf,
    pub file: SceneFile,
    pub solids: Vec<Solid>,
    pub start: Pose2,
    pub truth: Option<DoorwayTruth>,
    /// Every doorway opening in the scene (open or closed), in wall order.
    pub doorways: Vec<DoorwayTruth>,
    /// What importing it left out or changed (a Gazebo world, [`gazebo`]); empty for RON.
    pub import_warnings: Vec<String>,
}

impl Scene {
    /// Reads, parses and validates a scene file: RON, or a Gazebo world (`.world`, `.sdf`,
    /// imported by [`gazebo::load_world`] with the start at the origin facing +x; the import's
    /// warnings are in [`Scene::import_warnings`]).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, InputError> {
        let path = path.as_ref();
        if gazebo::is_gazebo_world(path) {
            let start = StartPose {
                x: 0.0,
                y: 0.0,
                theta_deg: 0.0,
            };
            return Self::from_import(
                gazebo::load_world(path, start)?,
                path,
                &ChairParams::default(),
            );
        }
        let text = crate::error::read_text(path, "scene")?;
        Self::parse(&text, path)
    }

    /// Parses and validates scene text; `path` is used in error messages.
    pub fn parse(text: &str, path: impl AsRef<Path>) -> Result<Self, InputError> {
        let path = path.as_ref();
        let file: SceneFile = ron::from_str(text).map_err(|e| {
            InputError::at(
                path,
                format!("line {}, column {}", e.position.line, e.position.col),
                format!("{} (see scenes/README.md for the format)", e.code),
            )
        })?;
        let mut scene = Self::from_file(file, &ChairParams::default())
            .map_err(|(place, msg)| InputError::at(path, place, msg))?;
        scene.path = path.to_path_buf();
        Ok(scene)
    }

    /// Validates an imported Gazebo world against a chair (`path` names it in errors).
    pub fn from_import(
        import: gazebo::GazeboImport,
        path: &Path,
        chair: &ChairParams,
    ) -> Result<Self, InputError> {
        let mut scene = Self::from_file(import.file, chair)
            .map_err(|(place, msg)| InputError::at(path, format!("imported {place}"), msg))?;
        scene.path = path.to_path_buf();
        scene.import_warnings = import.report.warnings();
        Ok(scene)
    }

    /// Validates a parsed scene file against a chair; errors are (place, message).
    ///
    /// Besides what a person can get wrong (sizes, overlaps, ids), this checks in f64 what
    /// will be built in f32: every point within [`MAX_EXTENT_M`], every size at least
    /// [`MIN_FEATURE_M`], at most [`MAX_WALLS`], [`MAX_OBSTACLES`], [`MAX_DOORWAYS`] and
    /// [`MAX_SOLIDS`], and every built footprint a non-degenerate convex polygon.
    pub fn from_file(file: SceneFile, chair: &ChairParams) -> Result<Self, (String, String)> {
        if file.version != SCENE_FORMAT_VERSION {
            return Err((
                "version".into(),
                format!(
                    "scene format version {} is not supported; expected {SCENE_FORMAT_VERSION}",
                    file.version
                ),
            ));
        }
        check_counts(&file)?;
        let mut solids = Vec::new();
        // Where each solid comes from, for error messages.
        let mut origins: Vec<String> = Vec::new();
        let mut doorways = Vec::new();
        let mut ids: Vec<(&str, DoorwayTruth)> = Vec::new();
        let mut seen_ids: std::collections::HashSet<&str> = std::collections::HashSet::new();
        let start = file.start.pose();
        if !start.is_finite() {
            return Err(("start".into(), "start pose must be finite numbers".into()));
        }
        within_extent("start", "(x, y)", &[file.start.x, file.start.y], 0.0)?;
        for (wi, w) in file.walls.iter().enumerate() {
            let place = format!("walls[{wi}]");
            let a = v2(w.from);
            let b = v2(w.to);
            finite(
                &place,
                &[w.from.0, w.from.1, w.to.0, w.to.1, w.thickness, w.height],
            )?;
            within_extent(&place, "from", &[w.from.0, w.from.1], 0.0)?;
            within_extent(&place, "to", &[w.to.0, w.to.1], 0.0)?;
            let len64 = (f64::from(w.to.0) - f64::from(w.from.0))
                .hypot(f64::from(w.to.1) - f64::from(w.from.1));
            let len = a.distance(b);
            if len < 1e-3 || len64 < MIN_FEATURE_M {
                return Err((
                    place,
                    format!(
                        "wall `from` and `to` must be different points (at least MIN_FEATURE_M = {MIN_FEATURE_M} m apart)"
                    ),
                ));
            }
            positive(&place, "thickness", w.thickness)?;
            positive(&place, "height", w.height)?;
            at_least_feature(&place, "thickness", w.thickness)?;
            at_most_extent(&place, "height", w.height)?;
            let half_t = f64::from(w.thickness) * 0.5;
            within_extent(&place, "from ± thickness", &[w.from.0, w.from.1], half_t)?;
            within_extent(&place, "to ± thickness", &[w.to.0, w.to.1], half_t)?;
            let u = (b - a) / len;
            let mut openings: Vec<(f32, f32)> = Vec::new();
            for (di, d) in w.doorways.iter().enumerate() {
                let dp = format!("{place}.doorways[{di}] `{}`", d.id);
                finite(&dp, &[d.offset, d.width, d.lintel])?;
                positive(&dp, "width", d.width)?;
                positive(&dp, "lintel", d.lintel)?;
                at_least_feature(&dp, "width", d.width)?;
                at_least_feature(&dp, "lintel", d.lintel)?;
                let (lo, hi) = (d.offset - d.width * 0.5, d.offset + d.width * 0.5);
                if lo < 0.0 || hi > len {
                    return Err((
                        dp,
                        format!(
                            "the opening [{lo:.3}, {hi:.3}] m does not fit in the wall of length {len:.3} m (doorway wider than its wall or offset off the wall)"
                        ),
                    ));
                }
                if d.lintel > w.height {
                    return Err((
                        dp,
                        format!(
                            "lintel {} m is higher than the wall ({} m)",
                            d.lintel, w.height
                        ),
                    ));
                }
                openings.push((lo, hi));
            }
            // Overlapping openings, sorted by their start: if any two overlap, two
            // neighbours in this order do (O(n log n) rather than all pairs).
            let mut order: Vec<usize> = (0..openings.len()).collect();
            order.sort_by(|&x, &y| openings[x].0.total_cmp(&openings[y].0));
            for pair in order.windows(2) {
                let (first, second) = (pair[0].min(pair[1]), pair[0].max(pair[1]));
                let ((l, h), (lo, hi)) = (openings[first], openings[second]);
                if lo < h && hi > l {
                    return Err((
                        format!("{place}.doorways[{second}] `{}`", w.doorways[second].id),
                        format!("overlaps another doorway in the same wall (doorways[{first}])"),
                    ));
                }
            }
            for (di, d) in w.doorways.iter().enumerate() {
                let dp = format!("{place}.doorways[{di}] `{}`", d.id);
                let (lo, hi) = openings[di];
                let center = a + u * d.offset;
                let mut normal = u.perp();
                if normal.dot(start.position() - center) > 0.0 {
                    normal = -normal;
                }
                let truth = DoorwayTruth {
                    center,
                    normal,
                    width: d.width,
                    lintel: d.lintel,
                    wall_thickness: w.thickness,
                    closed: d.closed,
                };
                if !seen_ids.insert(&d.id) {
                    return Err((dp, format!("doorway id `{}` is used twice", d.id)));
                }
                ids.push((&d.id, truth));
                doorways.push(truth);
                if d.lintel < w.height {
                    solids.push(Solid {
                        footprint: Footprint::Polygon(segment_rectangle(
                            a + u * lo,
                            a + u * hi,
                            w.thickness,
                        )),
                        z_min: d.lintel,
                        z_max: w.height,
                        kind: SolidKind::Lintel,
                    });
                    origins.push(format!("{dp} (its lintel)"));
                }
                if d.closed {
                    solids.push(Solid {
                        footprint: Footprint::Polygon(segment_rectangle(
                            a + u * lo,
                            a + u * hi,
                            DOOR_LEAF_THICKNESS.min(w.thickness),
                        )),
                        z_min: 0.0,
                        z_max: d.lintel,
                        kind: SolidKind::DoorLeaf,
                    });
                    origins.push(format!("{dp} (its door leaf)"));
                }
            }
            openings.sort_by(|x, y| x.0.total_cmp(&y.0));
            let mut s = 0.0;
            for &(lo, hi) in openings.iter().chain(std::iter::once(&(len, len))) {
                if lo - s > 1e-3 {
                    solids.push(Solid {
                        footprint: Footprint::Polygon(segment_rectangle(
                            a + u * s,
                            a + u * lo,
                            w.thickness,
                        )),
                        z_min: 0.0,
                        z_max: w.height,
                        kind: SolidKind::Wall,
                    });
                    origins.push(place.clone());
                }
                s = hi;
            }
        }
        for (oi, o) in file.obstacles.iter().enumerate() {
            let place = format!("obstacles[{oi}]");
            match *o {
                Obstacle::Box {
                    center,
                    size,
                    yaw_deg,
                    height,
                } => {
                    finite(
                        &place,
                        &[center.0, center.1, size.0, size.1, yaw_deg, height],
                    )?;
                    positive(&place, "size.0", size.0)?;
                    positive(&place, "size.1", size.1)?;
                    positive(&place, "height", height)?;
                    at_least_feature(&place, "size.0", size.0)?;
                    at_least_feature(&place, "size.1", size.1)?;
                    at_most_extent(&place, "height", height)?;
                    let half_diagonal = (f64::from(size.0) * 0.5).hypot(f64::from(size.1) * 0.5);
                    within_extent(
                        &place,
                        "center ± size",
                        &[center.0, center.1],
                        half_diagonal,
                    )?;
                    solids.push(Solid {
                        footprint: Footprint::Polygon(oriented_rectangle(
                            v2(center),
                            v2(size),
                            yaw_deg.to_radians(),
                        )),
                        z_min: 0.0,
                        z_max: height,
                        kind: SolidKind::Obstacle,
                    });
                    origins.push(place);
                }
                Obstacle::Cylinder {
                    center,
                    radius,
                    height,
                } => {
                    finite(&place, &[center.0, center.1, radius, height])?;
                    positive(&place, "radius", radius)?;
                    positive(&place, "height", height)?;
                    at_least_feature(&place, "radius", radius)?;
                    at_most_extent(&place, "height", height)?;
                    within_extent(
                        &place,
                        "center ± radius",
                        &[center.0, center.1],
                        f64::from(radius),
                    )?;
                    solids.push(Solid {
                        footprint: Footprint::Circle {
                            center: v2(center),
                            radius,
                        },
                        z_min: 0.0,
                        z_max: height,
                        kind: SolidKind::Obstacle,
                    });
                    origins.push(place);
                }
            }
        }
        if solids.len() > MAX_SOLIDS {
            return Err((
                "walls, obstacles".into(),
                format!(
                    "the scene builds {} solids (wall pieces, lintels, door leaves, obstacles); at most MAX_SOLIDS = {MAX_SOLIDS} are allowed",
                    solids.len()
                ),
            ));
        }
        // What was built in f32 must still be a proper convex footprint.
        for (s, origin) in solids.iter().zip(&origins) {
            if let Err(why) = s.check_footprint() {
                return Err((origin.clone(), why));
            }
        }
        // The chair must start clear of everything it could hit.
        let chair_shape = rapier2d::parry::shape::Cuboid::new(chair.half_extents());
        let chair_pose = rapier2d::math::Pose::new(start.position(), start.theta);
        for (s, origin) in solids
            .iter()
            .zip(&origins)
            .filter(|(s, _)| s.overlaps_band(0.0, chair.height))
        {
            let (shape, c) = s.shape().map_err(|why| (origin.clone(), why))?;
            let d = rapier2d::parry::query::distance(
                &chair_pose,
                &chair_shape,
                &rapier2d::math::Pose::from_translation(c),
                shape.as_ref(),
            )
            .map(|d| d.distance)
            .unwrap_or(1.0);
            if d <= 0.0 {
                let (lo, hi) = s.aabb();
                return Err((
                    "start".into(),
                    format!(
                        "the chair's start pose overlaps a {:?} spanning ({:.2}, {:.2})–({:.2}, {:.2})",
                        s.kind, lo.x, lo.y, hi.x, hi.y
                    ),
                ));
            }
        }
        let truth = match &file.target_doorway {
            None => None,
            Some(id) => Some(
                ids.iter()
                    .find(|(i, _)| i == id)
                    .map(|(_, t)| *t)
                    .ok_or_else(|| {
                        let known: Vec<&str> = ids.iter().map(|(i, _)| *i).collect();
                        (
                            "target_doorway".to_string(),
                            format!("no doorway has id `{id}`; the scene's doorways are {known:?}"),
                        )
                    })?,
            ),
        };
        Ok(Scene {
            path: PathBuf::new(),
            file,
            solids,
            start,
            truth,
            doorways,
            import_warnings: Vec::new(),
        })
    }

    /// The scene's name.
    pub fn name(&self) -> &str {
        &self.file.name
    }

    /// Bounds of all solids' footprints: (min, max).
    pub fn bounds(&self) -> (Vec2, Vec2) {
        self.solids.iter().map(Solid::aabb).fold(
            (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
            |(lo, hi), (a, b)| (lo.min(a), hi.max(b)),
        )
    }

    /// Distance on the floor plan from `p` to the nearest solid that spans height band
    /// `[lo, hi]`, or infinity if there is none.
    pub fn nearest_solid_distance(&self, p: Vec2, lo: f32, hi: f32) -> f32 {
        self.solids
            .iter()
            .filter(|s| s.overlaps_band(lo, hi))
            .map(|s| s.distance_to_point(p))
            .fold(f32::INFINITY, f32::min)
    }
}

/// Expands scene arguments: a directory becomes every `*.ron` file directly in it, sorted
/// by name; a file (or anything else, which [`Scene::load`] then reports) stays as given.
/// Arguments keep their order. A directory that cannot be read or holds no `*.ron` file is
/// an [`InputError`].
pub fn expand_paths(paths: &[PathBuf]) -> Result<Vec<PathBuf>, InputError> {
    let mut out = Vec::new();
    for p in paths {
        if !p.is_dir() {
            out.push(p.clone());
            continue;
        }
        let entries = std::fs::read_dir(p)
            .map_err(|e| InputError::new(p, format!("cannot read the scene directory: {e}")))?;
        let mut found = Vec::new();
        for entry in entries {
            let entry = entry
                .map_err(|e| InputError::new(p, format!("cannot read the scene directory: {e}")))?;
            let path = entry.path();
            if path.is_file() && path.extension().is_some_and(|x| x == "ron") {
                found.push(path);
            }
        }
        if found.is_empty() {
            return Err(InputError::new(
                p,
                "the directory holds no scene files (*.ron)",
            ));
        }
        found.sort();
        out.extend(found);
    }
    Ok(out)
}

fn check_counts(file: &SceneFile) -> Result<(), (String, String)> {
    let too_many = |what: &str, n: usize, max: usize, name: &str| {
        (
            what.to_string(),
            format!("the scene has {n} {what}; at most {name} = {max} are allowed"),
        )
    };
    if file.walls.len() > MAX_WALLS {
        return Err(too_many("walls", file.walls.len(), MAX_WALLS, "MAX_WALLS"));
    }
    if file.obstacles.len() > MAX_OBSTACLES {
        return Err(too_many(
            "obstacles",
            file.obstacles.len(),
            MAX_OBSTACLES,
            "MAX_OBSTACLES",
        ));
    }
    let doorways: usize = file.walls.iter().map(|w| w.doorways.len()).sum();
    if doorways > MAX_DOORWAYS {
        return Err(too_many("doorways", doorways, MAX_DOORWAYS, "MAX_DOORWAYS"));
    }
    Ok(())
}

/// Every coordinate in `vals`, widened by `margin` (in f64), within ±[`MAX_EXTENT_M`].
fn within_extent(
    place: &str,
    what: &str,
    vals: &[f32],
    margin: f64,
) -> Result<(), (String, String)> {
    match vals
        .iter()
        .map(|&v| f64::from(v).abs() + margin)
        .find(|r| r.is_nan() || *r > MAX_EXTENT_M)
    {
        None => Ok(()),
        Some(r) => Err((
            place.to_string(),
            format!(
                "`{what}` reaches {r:e} m from the origin, beyond the scene extent ±MAX_EXTENT_M = ±{MAX_EXTENT_M} m (f32 cannot hold the geometry there; move the scene near the origin)"
            ),
        )),
    }
}

/// A size at least [`MIN_FEATURE_M`] (checked in f64).
fn at_least_feature(place: &str, what: &str, v: f32) -> Result<(), (String, String)> {
    if f64::from(v) >= MIN_FEATURE_M {
        Ok(())
    } else {
        Err((
            place.to_string(),
            format!(
                "`{what}` is {v:e} m, below the smallest feature MIN_FEATURE_M = {MIN_FEATURE_M} m (it would collapse in f32)"
            ),
        ))
    }
}

/// A height at most [`MAX_EXTENT_M`].
fn at_most_extent(place: &str, what: &str, v: f32) -> Result<(), (String, String)> {
    if f64::from(v) <= MAX_EXTENT_M {
        Ok(())
    } else {
        Err((
            place.to_string(),
            format!("`{what}` is {v:e} m, above MAX_EXTENT_M = {MAX_EXTENT_M} m"),
        ))
    }
}

fn finite(place: &str, vals: &[f32]) -> Result<(), (String, String)> {
    if vals.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err((
            place.to_string(),
            "all numbers must be finite (no NaN or inf)".into(),
        ))
    }
}

fn positive(place: &str, what: &str, v: f32) -> Result<(), (String, String)> {
    if v > 0.0 {
        Ok(())
    } else {
        Err((
            place.to_string(),
            format!("`{what}` must be positive, got {v}"),
        ))
    }
}

/// The phases of a doorway traversal (paper Fig. 5): approaching the door, in it, leaving it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TaskPhase {
    Approach,
    Entry,
    Exit,
}

impl TaskPhase {
    pub const ALL: [TaskPhase; 3] = [TaskPhase::Approach, TaskPhase::Entry, TaskPhase::Exit];

    pub fn name(self) -> &'static str {
        match self {
            TaskPhase::Approach => "approach",
            TaskPhase::Entry => "entry",
            TaskPhase::Exit => "exit",
        }
    }
}

/// How far before the door plane (beyond the chair's half length) the entry phase starts, m.
pub const ENTRY_LEAD: f32 = 0.3;

impl DoorwayTruth {
    /// Signed distance of a point past the door plane along the normal (negative before it).
    pub fn signed_distance(&self, p: Vec2) -> f32 {
        (p - self.center).dot(self.normal)
    }

    /// The traversal phase of a chair (centre `p`, footprint length `length`): approach
    /// until its front is within [`ENTRY_LEAD`] of the wall's near face, entry while any
    /// part of it is in the wall's thickness, exit once its rear has left the far face.
    pub fn phase(&self, p: Vec2, length: f32) -> TaskPhase {
        let s = self.signed_distance(p);
        let half_wall = self.wall_thickness * 0.5;
        if s + length * 0.5 < -half_wall - ENTRY_LEAD {
            TaskPhase::Approach
        } else if s - length * 0.5 < half_wall {
            TaskPhase::Entry
        } else {
            TaskPhase::Exit
        }
    }
}
