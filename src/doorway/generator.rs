//! Seeded random doorway scenes, and scenes without a doorway, for tests and evaluation.
//!
//! Each scene is built as [`SceneFile`] structs and validated by [`Scene::from_file`], so
//! it is exactly what a user could write in RON. A doorway scene has a door wall with one
//! opening of random width in the door range, walls of random length either side,
//! sometimes walls after the door (a wall running on beside a jamb, or a corridor's far
//! wall) and side walls of the approach room, and some clutter. The chair starts at a
//! random distance and off-axis angle, aimed roughly at the door. The whole layout is
//! rotated and moved at random in the world. The same seed gives the same scene.
//!
//! [`doorway_in_view`] says whether the ground-truth doorway is inside the camera's range
//! and field of view and not hidden by clutter, which is the condition under which a
//! detection can be asked for.

use glam::Vec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::chair::ChairParams;
use crate::geom::Pose2;
use crate::scene::{
    Doorway as DoorwayFile, DoorwayTruth, Obstacle, SCENE_FORMAT_VERSION, Scene, SceneFile,
    SolidKind, StartPose, Wall,
};
use crate::sensors::depth::DepthCameraParams;

/// Ranges the generator draws from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenParams {
    /// Clear width of generated doorways, metres (default: the ADA door range 0.81–1.22 m).
    pub width_m: (f32, f32),
    /// Distance from the camera to the doorway's centre, metres.
    pub distance_m: (f32, f32),
    /// Largest angle between the doorway's normal and the line from the door to the
    /// camera, degrees (the issue's ±25° off-axis).
    pub max_off_axis_deg: f32,
    /// Largest aiming error of the chair's heading away from the door's centre, degrees.
    pub max_aim_error_deg: f32,
    /// Wall thickness, metres.
    pub wall_thickness_m: (f32, f32),
    /// Length of the door wall on each side of the opening, metres.
    pub wall_side_m: (f32, f32),
    /// Most clutter obstacles (boxes and cylinders up to 0.9 m high).
    pub max_clutter: usize,
    /// Probability of a wall after the door (beside a jamb, or a corridor's far wall).
    pub p_wall_after: f64,
    /// Probability of side walls of the approach room.
    pub p_side_walls: f64,
    /// The camera (its mount places the chair so the camera is at the drawn distance).
    pub camera: DepthCameraParams,
}

impl Default for GenParams {
    fn default() -> Self {
        Self {
            width_m: (0.81, 1.22),
            distance_m: (1.0, 4.0),
            max_off_axis_deg: 25.0,
            max_aim_error_deg: 10.0,
            wall_thickness_m: (0.10, 0.15),
            wall_side_m: (0.8, 3.0),
            max_clutter: 3,
            p_wall_after: 0.5,
            p_side_walls: 0.5,
            camera: DepthCameraParams::default(),
        }
    }
}

/// What kind of scene was generated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SceneKind {
    /// An open doorway of door width.
    Doorway,
    /// The same wall with its door shut.
    ClosedDoor,
    /// An opening too narrow for a wheelchair (0.3–0.7 m).
    NarrowGap,
    /// An opening wider than any door (1.5–2.5 m).
    WideGap,
    /// A wall without an opening.
    PlainWall,
    /// Two walls meeting in a corner.
    Corner,
}

/// A generated scene: the scene (its start pose is where the chair is), what it is, and
/// the truth about its doorway or opening.
#[derive(Debug, Clone)]
pub struct GeneratedScene {
    pub scene: Scene,
    pub kind: SceneKind,
    pub seed: u64,
    /// The opening in the door wall (open or closed, of any width), if there is one.
    pub opening: Option<DoorwayTruth>,
}

impl GeneratedScene {
    /// The chair's pose (the scene's start).
    pub fn pose(&self) -> Pose2 {
        self.scene.start
    }
}

/// A random scene with an open doorway of door width.
pub fn doorway_scene(seed: u64, params: &GenParams) -> GeneratedScene {
    generate(seed, SceneKind::Doorway, params)
}

/// A random scene without a doorway: a closed door, a too-narrow or too-wide opening, a
/// plain wall or a corner (the kind drawn from the seed), with the same clutter and walls.
pub fn scene_without_doorway(seed: u64, params: &GenParams) -> GeneratedScene {
    let kinds = [
        SceneKind::ClosedDoor,
        SceneKind::NarrowGap,
        SceneKind::WideGap,
        SceneKind::PlainWall,
        SceneKind::Corner,
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_F00D);
    let kind = kinds[rng.random_range(0..kinds.len())];
    generate(seed, kind, params)
}

/// Builds a scene of `kind` from `seed`. Layouts that fail validation (clutter on the
/// chair) are redrawn from the same generator, so this always returns a valid scene.
pub fn generate(seed: u64, kind: SceneKind, params: &GenParams) -> GeneratedScene {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let chair = ChairParams::default();
    for _attempt in 0..100 {
        let file = layout(&mut rng, kind, params, seed);
        if let Ok(scene) = Scene::from_file(file, &chair) {
            let opening = scene.doorways.first().copied();
            return GeneratedScene {
                scene,
                kind,
                seed,
                opening,
            };
        }
    }
    // Without clutter a layout always validates (the chair stands in an empty approach).
    let mut p = *params;
    p.max_clutter = 0;
    let file = layout(&mut rng, kind, &p, seed);
    let scene = Scene::from_file(file, &chair).expect("an uncluttered generated layout is valid");
    let opening = scene.doorways.first().copied();
    GeneratedScene {
        scene,
        kind,
        seed,
        opening,
    }
}

fn uniform(rng: &mut ChaCha8Rng, r: (f32, f32)) -> f32 {
    if r.1 > r.0 {
        rng.random_range(r.0..r.1)
    } else {
        r.0
    }
}

/// One layout in the door's own frame (wall along x at y = 0, the chair on the y < 0
/// side, the opening centred at x = 0), then rotated and moved into the world.
fn layout(rng: &mut ChaCha8Rng, kind: SceneKind, params: &GenParams, seed: u64) -> SceneFile {
    let thickness = uniform(rng, params.wall_thickness_m);
    let width = match kind {
        SceneKind::Doorway | SceneKind::ClosedDoor => uniform(rng, params.width_m),
        SceneKind::NarrowGap => rng.random_range(0.3..0.7),
        SceneKind::WideGap => rng.random_range(1.5..2.5),
        SceneKind::PlainWall | SceneKind::Corner => 0.0,
    };
    let left = uniform(rng, params.wall_side_m);
    let right = uniform(rng, params.wall_side_m);
    let d = uniform(rng, params.distance_m);
    let off = rng
        .random_range(-params.max_off_axis_deg..=params.max_off_axis_deg)
        .to_radians();
    let aim = rng
        .random_range(-params.max_aim_error_deg..=params.max_aim_error_deg)
        .to_radians();
    let yaw = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
    let shift = Vec2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
    let to_world = |p: Vec2| shift + Vec2::from_angle(yaw).rotate(p);
    let wp = |p: Vec2| {
        let q = to_world(p);
        (q.x, q.y)
    };

    let mut walls = Vec::new();
    let (x0, x1) = (-width * 0.5 - left, width * 0.5 + right);
    let mut door_wall = Wall {
        from: wp(Vec2::new(x0, 0.0)),
        to: wp(Vec2::new(x1, 0.0)),
        thickness,
        height: 2.4,
        doorways: Vec::new(),
    };
    if width > 0.0 {
        door_wall.doorways.push(DoorwayFile {
            id: "door".into(),
            offset: left + width * 0.5,
            width,
            lintel: 2.03,
            closed: kind == SceneKind::ClosedDoor,
        });
    }
    walls.push(door_wall);
    if kind == SceneKind::Corner {
        // A second wall meeting the first at one end, coming towards the chair.
        let (end, sign) = if rng.random_bool(0.5) {
            (x0, 1.0)
        } else {
            (x1, -1.0)
        };
        let along = Vec2::new(sign * 0.3, -1.0).normalize();
        walls.push(Wall {
            from: wp(Vec2::new(end, 0.0)),
            to: wp(Vec2::new(end, 0.0) + along * 3.5),
            thickness,
            height: 2.4,
            doorways: Vec::new(),
        });
    }
    if width > 0.0 && rng.random_bool(params.p_wall_after) {
        if rng.random_bool(0.5) {
            // A wall running on beside one jamb, past the door (paper's wall-left/right).
            let side = if rng.random_bool(0.5) { -1.0 } else { 1.0 };
            let x = side * (width * 0.5 + rng.random_range(0.25..1.0));
            walls.push(Wall {
                from: wp(Vec2::new(x, thickness * 0.5 + 0.06)),
                to: wp(Vec2::new(x, 3.0)),
                thickness: 0.12,
                height: 2.4,
                doorways: Vec::new(),
            });
        } else {
            // A corridor's far wall (paper's hallway).
            let y = rng.random_range(1.2..2.5);
            walls.push(Wall {
                from: wp(Vec2::new(-4.0, y)),
                to: wp(Vec2::new(4.0, y)),
                thickness: 0.12,
                height: 2.4,
                doorways: Vec::new(),
            });
        }
    }
    // The chair: the camera at distance d from the door's centre, off-axis by `off`,
    // aimed at the centre with an error.
    let cam = Vec2::new(d * off.sin(), -d * off.cos());
    let heading = (-cam).y.atan2((-cam).x) + aim;
    let chair = cam - Vec2::from_angle(heading) * params.camera.mount_x_m;
    if rng.random_bool(params.p_side_walls) {
        // Side walls of the approach room, meeting the door wall at its ends (no gap at
        // the corners).
        let back = chair.y.min(-0.5) - 1.5;
        for x in [x0, x1] {
            walls.push(Wall {
                from: wp(Vec2::new(x, 0.0)),
                to: wp(Vec2::new(x, back)),
                thickness: 0.12,
                height: 2.4,
                doorways: Vec::new(),
            });
        }
    }
    let mut obstacles = Vec::new();
    for _ in 0..rng.random_range(0..=params.max_clutter) {
        // Anywhere on the approach side (not closer than 0.8 m to the chair), or beyond the door.
        let beyond = rng.random_bool(0.3);
        let c = if beyond {
            Vec2::new(rng.random_range(-3.0..3.0), rng.random_range(0.6..3.0))
        } else {
            Vec2::new(
                rng.random_range(-3.0..3.0),
                rng.random_range((chair.y - 1.0).min(-0.6)..-0.4),
            )
        };
        // Not on the chair, and not in or just in front of the opening.
        if c.distance(chair) < 0.8 || (c.x.abs() < width * 0.5 + 0.4 && c.y > -0.9 && c.y < 0.6) {
            continue;
        }
        let height = rng.random_range(0.3..0.9);
        let ob = if rng.random_bool(0.6) {
            let size = (rng.random_range(0.2..0.7), rng.random_range(0.2..0.7));
            Obstacle::Box {
                center: wp(c),
                size,
                yaw_deg: (rng.random_range(0.0..90.0f32) + yaw.to_degrees()),
                height,
            }
        } else {
            Obstacle::Cylinder {
                center: wp(c),
                radius: rng.random_range(0.1..0.3),
                height,
            }
        };
        obstacles.push(ob);
    }
    let start = to_world(chair);
    SceneFile {
        version: SCENE_FORMAT_VERSION,
        name: format!("gen_{kind:?}_{seed}").to_lowercase(),
        description: format!("Generated {kind:?} scene, seed {seed}."),
        walls,
        obstacles,
        start: StartPose {
            x: start.x,
            y: start.y,
            theta_deg: (heading + yaw).to_degrees(),
        },
        target_doorway: (width > 0.0).then(|| "door".to_string()),
    }
}

/// Whether an opening (`truth`) can be detected from `pose` with `camera`: both jambs, with
/// some wall beyond each, inside the image and within the usable range at some height of
/// the jambs, and no clutter between the camera and the opening.
pub fn doorway_in_view(
    scene: &Scene,
    truth: &DoorwayTruth,
    pose: Pose2,
    camera: &DepthCameraParams,
) -> bool {
    let cam = camera.camera_model();
    let n = truth.normal;
    let along = n.perp();
    let face = truth.center - n * (truth.wall_thickness * 0.5);
    let half = truth.width * 0.5;
    let margin_px = 4.0;
    // Project a world point (x, y, z) into the image: (u, v, optical depth).
    let project = |p: Vec2, z: f32| {
        let local = pose.inverse_transform_point(p);
        let rel = glam::Vec3::new(local.x, local.y, z) - cam.origin;
        let (sp, cp) = cam.pitch.sin_cos();
        let zc = rel.x * cp + rel.z * sp;
        let right = -rel.y;
        let down = rel.x * sp - rel.z * cp;
        (
            cam.cx + cam.fx * right / zc.max(1e-6),
            cam.cy + cam.fy * down / zc.max(1e-6),
            zc,
        )
    };
    let in_image = |(u, v, z): (f32, f32, f32)| {
        z > 0.0
            && u >= margin_px
            && u <= cam.width as f32 - margin_px
            && v >= margin_px
            && v <= cam.height as f32 - margin_px
    };
    let in_range = |z: f32| z >= cam.min_range + 0.05 && z <= cam.max_range - 0.1;
    let jamb_ok = |s: f32| {
        // The jamb's corner and 15 cm of wall beyond it, at one common height.
        [0.5f32, 0.8, 1.1, 1.4].iter().any(|&z| {
            let corner = face + along * (s * half);
            let beyond = face + along * (s * (half + 0.15));
            let (a, b) = (project(corner, z), project(beyond, z));
            in_image(a) && in_image(b) && in_range(a.2) && in_range(b.2)
        })
    };
    if !(jamb_ok(-1.0) && jamb_ok(1.0)) {
        return false;
    }
    // Clutter between the camera and the opening hides it.
    let eye = pose.transform_point(cam.origin.truncate());
    for k in 0..=17 {
        let target_z = if k % 2 == 0 { 1.0 } else { 0.5 };
        let target = face + along * (-half - 0.1 + (2.0 * half + 0.2) * (k / 2) as f32 / 8.0);
        let to = target - eye;
        let dist = to.length();
        let dir = to / dist.max(1e-6);
        for s in scene
            .solids
            .iter()
            .filter(|s| s.kind == SolidKind::Obstacle)
        {
            if let Some((t_in, _)) = s.ray_interval(eye, dir)
                && t_in < dist
            {
                // The sight line to the target passes lower than the obstacle's top there.
                let z_at = cam.origin.z + (target_z - cam.origin.z) * t_in / dist.max(1e-6);
                if z_at <= s.z_max + 0.05 {
                    return false;
                }
            }
        }
    }
    true
}
