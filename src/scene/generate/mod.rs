//! Generated scenes: deterministic, valid-by-construction doorway layouts for measuring the
//! system on geometry it was not built around.
//!
//! The six shipped scenes share one geometry (door wall along y = 3, opening at x = 0, the
//! chair 2.7 m before it, facing it). [`generate`] builds scenes from eight [`Family`]s at
//! any rotation and position: five with a target doorway (the scene's ground truth, open
//! and passable) and three negatives without one (a closed door, a gap too narrow for the
//! chair, a wall with no opening). Every number that shapes a scene is a named constant
//! below or in the family builders, and every scene is checked before it is returned:
//!
//! * its RON text parses and validates with [`Scene::parse`] (so `Scene::load` accepts the
//!   file written from it);
//! * the chair's start footprint keeps [`START_CLEARANCE_M`] from every solid it could hit
//!   ([`start_clearance`]);
//! * a positive scene's target doorway is open and a chair-sized probe driven straight
//!   through its centre along its normal keeps [`PROBE_MARGIN_M`] from everything
//!   ([`doorway_probe_clearance`]); a negative scene has no target doorway.
//!
//! A scene is a pure function of (family, seed, index): the same triple gives the same
//! bytes, on any machine (ChaCha8, numbers rounded to millimetres and hundredths of a degree
//! before they are written).
//!
//! ```
//! use blendchair::scene::generate::{Family, generate};
//! let g = generate(Family::Room, 7, 0).unwrap();
//! let scene = blendchair::scene::Scene::parse(&g.text, "room.ron").unwrap();
//! assert!(scene.truth.is_some());
//! assert_eq!(g.text, generate(Family::Room, 7, 0).unwrap().text);
//! ```

mod families;
mod layout;

use std::fmt;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::{DoorwayTruth, Scene, SceneFile};
use crate::chair::ChairParams;
use crate::error::InputError;
use crate::geom::{Pose2, sampled_clearance};

pub use families::*;

/// Clearance the chair's start footprint keeps from every solid in its height band, m
/// (the evaluation's own start poses keep the same).
pub const START_CLEARANCE_M: f32 = 0.15;

/// Clearance a chair-sized probe keeps from everything while it is driven straight through
/// a positive scene's target doorway, m. The narrowest door (0.81 m) leaves the 0.65 m chair
/// 0.08 m each side.
pub const PROBE_MARGIN_M: f32 = 0.05;

/// How far past the wall's faces the probe's footprint reaches at either end of its drive
/// (the chair is wholly before the near face at the start and wholly past the far face at
/// the end), m.
pub const PROBE_OVERHANG_M: f32 = 0.05;

/// Spacing of the probe's poses along the doorway normal, m.
pub const PROBE_STEP_M: f32 = 0.05;

/// Layouts tried for one scene before giving up (each attempt redraws every number; in
/// practice the first or second attempt succeeds).
pub const MAX_ATTEMPTS: usize = 64;

/// The most scenes one `scenes generate` call may write.
pub const MAX_COUNT: usize = 100_000;

/// A family of generated scenes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Family {
    /// Room – door – room: an approach room, a door off-centre in its wall, a room beyond.
    Room,
    /// The chair in a corridor, the door in one of its side walls: a ~90° turn into it.
    Corridor,
    /// An approach room, the door, and a hallway running across beyond it.
    Hallway,
    /// Two or three doors in one wall; the target is the one the chair faces.
    MultiDoor,
    /// Room – door – room with boxes, cylinders and a table before and after the door,
    /// never on the straight lane from the start through the door.
    Clutter,
    /// Negative: the room layout with the door shut.
    ClosedDoor,
    /// Negative: the room layout with a gap too narrow for the chair.
    NarrowGap,
    /// Negative: the room layout with no opening at all.
    NoOpening,
}

impl Family {
    /// Every family, in the order `--family all` cycles through them.
    pub const ALL: [Family; 8] = [
        Family::Room,
        Family::Corridor,
        Family::Hallway,
        Family::MultiDoor,
        Family::Clutter,
        Family::ClosedDoor,
        Family::NarrowGap,
        Family::NoOpening,
    ];

    /// The family's name on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Family::Room => "room",
            Family::Corridor => "corridor",
            Family::Hallway => "hallway",
            Family::MultiDoor => "multi-door",
            Family::Clutter => "clutter",
            Family::ClosedDoor => "closed-door",
            Family::NarrowGap => "narrow-gap",
            Family::NoOpening => "no-opening",
        }
    }

    /// Whether its scenes have a target doorway (false for the negatives).
    pub fn has_target(self) -> bool {
        !matches!(
            self,
            Family::ClosedDoor | Family::NarrowGap | Family::NoOpening
        )
    }

    /// A stable number for seeding (independent of the enum's layout).
    fn code(self) -> u64 {
        match self {
            Family::Room => 1,
            Family::Corridor => 2,
            Family::Hallway => 3,
            Family::MultiDoor => 4,
            Family::Clutter => 5,
            Family::ClosedDoor => 6,
            Family::NarrowGap => 7,
            Family::NoOpening => 8,
        }
    }
}

impl fmt::Display for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which families a set draws from: one, or all of them in turn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FamilyChoice {
    /// Every scene from this family.
    One(Family),
    /// Scene `i` from `Family::ALL[i % 8]`.
    All,
}

impl FamilyChoice {
    /// Parses `--family`: a family's name or `all`.
    pub fn parse(s: &str) -> Result<Self, InputError> {
        if s == "all" {
            return Ok(FamilyChoice::All);
        }
        Family::ALL
            .iter()
            .find(|f| f.name() == s)
            .map(|&f| FamilyChoice::One(f))
            .ok_or_else(|| {
                let names: Vec<&str> = Family::ALL.iter().map(|f| f.name()).collect();
                InputError::value(
                    "--family",
                    format!(
                        "unknown family `{s}`; expected `all` or one of {}",
                        names.join(", ")
                    ),
                )
            })
    }

    /// The family of the set's scene number `index`.
    pub fn family_for(self, index: usize) -> Family {
        match self {
            FamilyChoice::One(f) => f,
            FamilyChoice::All => Family::ALL[index % Family::ALL.len()],
        }
    }
}

/// What a generated scene is, as one row of the set's `index.csv`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneInfo {
    /// The file name the set writes it to (`NAME.ron`).
    pub file: String,
    /// The scene's name.
    pub name: String,
    /// Its family.
    pub family: String,
    /// The set's seed.
    pub seed: u64,
    /// Its number in the set.
    pub index: usize,
    /// The target doorway's id; empty for negatives.
    pub target: String,
    /// Clear width of the target (or, in a negative, of the closed door or gap), m; empty
    /// where there is no opening.
    pub door_width_m: Option<f32>,
    /// Thickness of the wall the door is in, m.
    pub wall_thickness_m: f32,
    /// Clear width of the corridor (`corridor`) or hallway (`hallway`), m.
    pub passage_width_m: Option<f32>,
    /// Openings in the door wall.
    pub doors: usize,
    /// Free-standing obstacles.
    pub obstacles: usize,
    /// The start pose in the world frame, m and degrees.
    pub start_x: f32,
    /// See `start_x`.
    pub start_y: f32,
    /// See `start_x`.
    pub start_theta_deg: f32,
    /// How far the start is before the door plane, along the door's normal, m.
    pub start_depth_m: f32,
    /// How far the start is beside the door's centre, along the wall (left of the normal
    /// positive), m.
    pub start_lateral_m: f32,
    /// The start heading relative to the bearing from the start to the door's centre
    /// (counter-clockwise positive), degrees.
    pub start_yaw_deg: f32,
    /// The start heading relative to the door's normal (the turn the chair has to make),
    /// degrees.
    pub start_turn_deg: f32,
    /// Rotation of the whole layout, degrees.
    pub rotation_deg: f32,
    /// Whether the layout was mirrored before it was rotated.
    pub mirrored: bool,
}

/// One generated scene.
#[derive(Debug, Clone)]
pub struct Generated {
    /// The scene as written (RON, with a comment header); [`Scene::parse`] accepts it.
    pub text: String,
    /// The scene file the text describes.
    pub file: SceneFile,
    /// Its row of `index.csv`.
    pub info: SceneInfo,
}

/// A scene that could not be generated: a bug in the family's constants, not user input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "no valid `{family}` layout for seed {seed}, index {index} in {MAX_ATTEMPTS} attempts (a bug in the generator's constants): {last}"
)]
pub struct GenerateError {
    /// The family.
    pub family: Family,
    /// The seed.
    pub seed: u64,
    /// The scene's number.
    pub index: usize,
    /// Why the last attempt was rejected.
    pub last: String,
}

/// The scene's name: `FAMILY-SEED-INDEX` (index zero-padded to four digits).
pub fn scene_name(family: Family, seed: u64, index: usize) -> String {
    format!("{}-{seed}-{index:04}", family.name())
}

/// The random stream of one scene: ChaCha8 keyed by (seed, family, index), so scenes are
/// independent of each other and of how many a set has.
fn rng_for(family: Family, seed: u64, index: usize) -> ChaCha8Rng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    key[8..16].copy_from_slice(&family.code().to_le_bytes());
    key[16..24].copy_from_slice(&(index as u64).to_le_bytes());
    key[24..].copy_from_slice(b"bchrgen1");
    ChaCha8Rng::from_seed(key)
}

/// Generates scene number `index` of `family` for `seed`, checked as described in the
/// module docs.
pub fn generate(family: Family, seed: u64, index: usize) -> Result<Generated, GenerateError> {
    let chair = ChairParams::default();
    let mut rng = rng_for(family, seed, index);
    let name = scene_name(family, seed, index);
    let mut last = String::new();
    for _ in 0..MAX_ATTEMPTS {
        let built = families::build(family, &mut rng, &chair)
            .and_then(|layout| layout.place(&mut rng).finish(family, seed, index, &name));
        match built.and_then(|g| verify(&g, family, &chair).map(|()| g)) {
            Ok(g) => return Ok(g),
            Err(why) => last = why,
        }
    }
    Err(GenerateError {
        family,
        seed,
        index,
        last,
    })
}

/// Generates a set of `count` scenes: scene `i` is `generate(choice.family_for(i), seed, i)`.
pub fn generate_set(
    choice: FamilyChoice,
    count: usize,
    seed: u64,
) -> Result<Vec<Generated>, GenerateError> {
    (0..count)
        .map(|i| generate(choice.family_for(i), seed, i))
        .collect()
}

/// The set's `index.csv`: a header and one [`SceneInfo`] row per scene.
pub fn index_csv(infos: &[SceneInfo]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for info in infos {
        w.serialize(info)?;
    }
    w.into_inner()
        .map_err(|e| csv::Error::from(std::io::Error::other(e.to_string())))
}

/// Smallest distance from the chair's footprint at the scene's start to any solid in the
/// chair's height band (sampled along the footprint's boundary), m.
pub fn start_clearance(scene: &Scene, chair: &ChairParams) -> f32 {
    pose_clearance(scene, chair, scene.start)
}

/// The chair's clearance at `pose`: the smaller of the sampled boundary clearance (what the
/// evaluation's start poses and the teacher use) and the exact footprint-to-solid distance
/// (parry, as the scene's own start check), so a solid wholly inside the footprint counts.
fn pose_clearance(scene: &Scene, chair: &ChairParams, pose: Pose2) -> f32 {
    let sampled = sampled_clearance(&chair.footprint_corners(), pose, |p| {
        scene.nearest_solid_distance(p, 0.0, chair.height)
    });
    sampled.min(exact_clearance(scene, chair, pose))
}

/// Exact distance from the chair's footprint at `pose` to the nearest solid in its height
/// band (0 when they overlap), m.
fn exact_clearance(scene: &Scene, chair: &ChairParams, pose: Pose2) -> f32 {
    use rapier2d::parry::{query, shape::Cuboid};
    let footprint = Cuboid::new(chair.half_extents());
    let at = rapier2d::math::Pose::new(pose.position(), pose.theta);
    scene
        .solids
        .iter()
        .filter(|s| s.overlaps_band(0.0, chair.height))
        .filter_map(|s| {
            let (shape, c) = s.shape().ok()?;
            let there = rapier2d::math::Pose::from_translation(c);
            query::distance(&at, &footprint, &there, shape.as_ref())
                .ok()
                .map(|d| d.distance)
        })
        .fold(f32::INFINITY, f32::min)
        .max(0.0)
}

/// The smallest clearance of a chair-sized probe driven straight through `door`: heading
/// along its normal, centred on its centre line, from wholly before the wall's near face to
/// wholly past its far face ([`PROBE_OVERHANG_M`]) in steps of [`PROBE_STEP_M`], m.
/// Zero when anything (a door leaf, a jamb of a gap narrower than the chair) blocks it.
pub fn doorway_probe_clearance(scene: &Scene, door: &DoorwayTruth, chair: &ChairParams) -> f32 {
    let reach = door.wall_thickness * 0.5 + chair.length * 0.5 + PROBE_OVERHANG_M;
    let steps = ((2.0 * reach) / PROBE_STEP_M).ceil() as usize;
    let heading = door.normal.to_angle();
    (0..=steps)
        .map(|k| {
            let s = -reach + 2.0 * reach * (k as f32 / steps as f32);
            let p = door.center + door.normal * s;
            pose_clearance(scene, chair, Pose2::new(p.x, p.y, heading))
        })
        .fold(f32::INFINITY, f32::min)
}

/// The checks every generated scene passes (module docs); errors say which failed.
fn verify(g: &Generated, family: Family, chair: &ChairParams) -> Result<(), String> {
    let scene = Scene::parse(&g.text, format!("{}.ron", g.info.name))
        .map_err(|e| format!("does not load: {e}"))?;
    if scene.file != g.file {
        return Err("the written text does not read back as the scene built".into());
    }
    let c = start_clearance(&scene, chair);
    if c < START_CLEARANCE_M {
        return Err(format!("start clearance {c:.3} m below START_CLEARANCE_M"));
    }
    match (family.has_target(), scene.truth) {
        (true, Some(t)) => {
            if t.closed {
                return Err("the target doorway is closed".into());
            }
            let p = doorway_probe_clearance(&scene, &t, chair);
            if p < PROBE_MARGIN_M {
                return Err(format!(
                    "probe through the target keeps {p:.3} m, below PROBE_MARGIN_M"
                ));
            }
            Ok(())
        }
        (false, None) => Ok(()),
        (true, None) => Err("a positive scene without a target doorway".into()),
        (false, Some(_)) => Err("a negative scene with a target doorway".into()),
    }
}
