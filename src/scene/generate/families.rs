//! The families' layouts and the ranges they draw from.
//!
//! Everything is built in the layout frame (see `layout.rs`): the target door's centre at
//! the origin, its wall along x (centre line y = 0), the chair on the −y side, the door's
//! normal +y. "Half width" below is from the door's centre to a side wall's centre line.
//! Ranges are closed intervals `(lo, hi)`, drawn uniformly and rounded to millimetres.

use glam::Vec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::layout::{Layout, Opening, door_wall, geometry, mm, wall};
use super::{Family, START_CLEARANCE_M, pose_clearance};
use crate::chair::ChairParams;
use crate::geom::Pose2;
use crate::scene::{Footprint, Obstacle, Scene, Solid, SolidKind, Wall, oriented_rectangle};

/// Clear width of a target doorway (and of a closed door), m: from the ADA minimum (0.815 m)
/// to a wide 48" door.
pub const DOOR_WIDTH_M: (f32, f32) = (0.81, 1.22);

/// Thickness of the door wall, m: a thin partition to a thick masonry wall.
pub const WALL_THICKNESS_M: (f32, f32) = (0.10, 0.35);

/// Thickness of every other wall of a scene (one draw per scene), m.
pub const OTHER_WALL_THICKNESS_M: (f32, f32) = (0.10, 0.20);

/// Wall between an opening's edge and the face of a room's side wall, at least, m.
pub const MIN_JAMB_M: f32 = 0.2;

/// Width of the approach room (side wall to side wall, centre lines), m.
pub const APPROACH_WIDTH_M: (f32, f32) = (4.4, 7.0);

/// Half width of the approach room on either side of the door, at least, m: holds every
/// start ([`START_LATERAL_M`] plus the chair's half diagonal plus [`START_CLEARANCE_M`]
/// plus half a wall).
pub const APPROACH_MIN_HALF_M: f32 = 2.0;

/// How far the door's centre is from the middle of the approach room's door wall, at
/// least, m (up to what [`APPROACH_MIN_HALF_M`] leaves); either side.
pub const OFF_CENTRE_MIN_M: f32 = 0.1;

/// Depth of the approach room (door wall to back wall, centre lines), m: deeper than the
/// farthest start plus the chair's half diagonal, clearance and half a wall.
pub const APPROACH_DEPTH_M: (f32, f32) = (5.0, 6.5);

/// Half width of the room beyond the door on either side of it, m.
pub const BEYOND_HALF_M: (f32, f32) = (1.5, 3.5);

/// Depth of the room beyond the door, m.
pub const BEYOND_DEPTH_M: (f32, f32) = (3.0, 5.0);

/// How far before the door plane the chair starts (along the door's normal), m.
pub const START_DEPTH_M: (f32, f32) = (1.5, 4.0);

/// How far beside the door's centre the chair starts (along the wall), at most, m.
pub const START_LATERAL_M: f32 = 1.0;

/// The start heading's deviation from facing the door (the bearing from the start to the
/// door's centre), at most, degrees.
pub const START_YAW_DEG: f32 = 45.0;

/// Start poses drawn before a layout is given up (a pose is redrawn when the chair would
/// not keep [`START_CLEARANCE_M`], or, with several doors, would not face the target).
pub const MAX_START_TRIES: usize = 2_000;

/// Extra clearance a drawn start keeps so rounding to millimetres cannot take it below
/// [`START_CLEARANCE_M`], m.
pub const ROUNDING_SLACK_M: f32 = 0.01;

/// Clear width of the `corridor` family's corridor, m.
pub const CORRIDOR_WIDTH_M: (f32, f32) = (1.2, 2.0);

/// How far along the corridor the chair starts from the door's centre, m.
pub const CORRIDOR_START_M: (f32, f32) = (1.5, 4.0);

/// How far from the corridor's centre line the chair starts, at most, m.
pub const CORRIDOR_LATERAL_M: f32 = 0.15;

/// The corridor start heading's deviation from the corridor's axis (toward the door), at
/// most, degrees: a 1.05 m chair turned further does not fit a 1.2 m corridor with
/// [`START_CLEARANCE_M`].
pub const CORRIDOR_YAW_DEG: f32 = 10.0;

/// Corridor behind the start (start to the end wall's centre line), m.
pub const CORRIDOR_BEHIND_M: (f32, f32) = (1.0, 2.5);

/// Corridor past the door (the door's centre to the far end wall's centre line), m.
pub const CORRIDOR_AHEAD_M: (f32, f32) = (1.5, 4.0);

/// Clear width of the `hallway` family's hallway beyond the door, m.
pub const HALLWAY_WIDTH_M: (f32, f32) = (1.2, 2.0);

/// How far the hallway runs on either side of the door (to its end walls' centre lines), m.
pub const HALLWAY_HALF_LENGTH_M: (f32, f32) = (2.0, 5.0);

/// Doors in the `multi-door` family's wall (inclusive).
pub const MULTI_DOORS: (usize, usize) = (2, 3);

/// Wall between neighbouring openings in the `multi-door` wall, m.
pub const MULTI_PIER_M: (f32, f32) = (0.8, 2.0);

/// Room added beyond what the `multi-door` wall's outer openings need, either side, m.
pub const MULTI_ROOM_EXTRA_M: (f32, f32) = (0.0, 1.0);

/// The start heading's ray must cross the `multi-door` target's opening at least this far
/// inside its jambs, m ("the chair faces the target").
pub const FACING_MARGIN_M: f32 = 0.05;

/// Obstacles before the door in the `clutter` family (inclusive; the table may add one).
pub const CLUTTER_BEFORE: (usize, usize) = (1, 4);

/// Obstacles after the door in the `clutter` family (inclusive; the table may add one).
pub const CLUTTER_AFTER: (usize, usize) = (1, 3);

/// Side of a clutter box (each of its two sides), m.
pub const BOX_SIDE_M: (f32, f32) = (0.3, 0.8);

/// Height of a clutter box, m: from a footstool (seen by the IR sensors at 0.3 m, barely)
/// to a cabinet.
pub const BOX_HEIGHT_M: (f32, f32) = (0.3, 1.2);

/// Radius of a clutter cylinder (a bin, a plant pot, a column), m.
pub const CYLINDER_RADIUS_M: (f32, f32) = (0.1, 0.3);

/// Height of a clutter cylinder, m.
pub const CYLINDER_HEIGHT_M: (f32, f32) = (0.5, 1.8);

/// Depth of the table-sized obstacle, m (one per `clutter` scene, before or after the
/// door, aligned with the walls; a 2.5-D scene models it as a solid block).
pub const TABLE_DEPTH_M: f32 = 0.8;

/// Length of the table, m.
pub const TABLE_LENGTH_M: (f32, f32) = (1.2, 1.6);

/// Height of the table, m.
pub const TABLE_HEIGHT_M: (f32, f32) = (0.72, 0.76);

/// Clearance kept free of obstacles around the lane the chair drives (start → a point
/// [`LANE_APPROACH_M`] before the door → the door → [`LANE_BEYOND_M`] past it), beyond the
/// chair's circumscribed radius, m: the chair can turn in place anywhere on the lane.
pub const LANE_MARGIN_M: f32 = 0.2;

/// Length of the lane's straight run up to the door along its normal, m.
pub const LANE_APPROACH_M: f32 = 1.2;

/// Length of the lane past the door, m.
pub const LANE_BEYOND_M: f32 = 2.0;

/// Spacing of the points the lane is checked at, m.
pub const LANE_STEP_M: f32 = 0.05;

/// Gap between clutter obstacles (bounding circles) and from them to wall faces, m.
pub const CLUTTER_GAP_M: f32 = 0.05;

/// Positions tried for one clutter obstacle before it is left out.
pub const MAX_PLACE_TRIES: usize = 60;

/// Clear width of the `narrow-gap` family's gap, m: below the narrowest doorway (the ADA
/// 0.815 m, the detector's `min_door_width_m`). The chair is 0.65 m wide, so gaps below that
/// block it outright; wider ones leave it at most 6.5 cm a side, too tight to count as a door.
pub const NARROW_GAP_M: (f32, f32) = (0.50, 0.78);

fn draw(rng: &mut ChaCha8Rng, (lo, hi): (f32, f32)) -> f32 {
    mm(rng.random_range(lo..=hi))
}

fn symmetric(rng: &mut ChaCha8Rng, max: f32) -> f32 {
    rng.random_range(-max..=max)
}

/// The layout of one attempt at a scene of `family`.
pub(super) fn build(
    family: Family,
    rng: &mut ChaCha8Rng,
    chair: &ChairParams,
) -> Result<Layout, String> {
    match family {
        Family::Room => room(rng, chair, Door::Open, false),
        Family::Clutter => room(rng, chair, Door::Open, true),
        Family::ClosedDoor => room(rng, chair, Door::Closed, false),
        Family::NarrowGap => room(rng, chair, Door::Gap, false),
        Family::NoOpening => room(rng, chair, Door::None, false),
        Family::Corridor => corridor(rng, chair),
        Family::Hallway => hallway(rng, chair),
        Family::MultiDoor => multi_door(rng, chair),
    }
}

/// What the room layout's door wall has at the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Door {
    Open,
    Closed,
    Gap,
    None,
}

/// The approach room: x from −`left` to `right`, y from −`depth` to the door wall.
struct Approach {
    left: f32,
    right: f32,
    depth: f32,
}

impl Approach {
    /// A room with the door off-centre in its wall.
    fn draw(rng: &mut ChaCha8Rng) -> Self {
        let width = draw(rng, APPROACH_WIDTH_M);
        let max_off = width * 0.5 - APPROACH_MIN_HALF_M;
        let off = draw(rng, (OFF_CENTRE_MIN_M, max_off.max(OFF_CENTRE_MIN_M)));
        let off = if rng.random_bool(0.5) { off } else { -off };
        Approach {
            left: width * 0.5 + off,
            right: width * 0.5 - off,
            depth: draw(rng, APPROACH_DEPTH_M),
        }
    }

    /// Back wall and side walls (the door wall is the family's).
    fn walls(&self, t: f32) -> Vec<Wall> {
        let (l, r, d) = (-self.left, self.right, -self.depth);
        vec![
            wall((l, d), (r, d), t),
            wall((l, d), (l, 0.0), t),
            wall((r, d), (r, 0.0), t),
        ]
    }
}

/// The room beyond the door: side walls at −`left` and `right`, far wall at `depth`.
fn beyond_room(left: f32, right: f32, depth: f32, t: f32) -> Vec<Wall> {
    vec![
        wall((-left, 0.0), (-left, depth), t),
        wall((right, 0.0), (right, depth), t),
        wall((-left, depth), (right, depth), t),
    ]
}

fn clear(geometry: &Scene, chair: &ChairParams, pose: Pose2) -> bool {
    pose_clearance(geometry, chair, pose) >= START_CLEARANCE_M + ROUNDING_SLACK_M
}

/// A start before the door: [`START_DEPTH_M`] before its plane, within
/// ±[`START_LATERAL_M`] beside it, heading within ±[`START_YAW_DEG`] of its centre; clear,
/// and `accept`ed.
fn sample_start(
    rng: &mut ChaCha8Rng,
    geometry: &Scene,
    chair: &ChairParams,
    accept: impl Fn(Pose2) -> bool,
) -> Result<Pose2, String> {
    for _ in 0..MAX_START_TRIES {
        let depth = draw(rng, START_DEPTH_M);
        let lateral = mm(symmetric(rng, START_LATERAL_M));
        let yaw = symmetric(rng, START_YAW_DEG).to_radians();
        let p = Vec2::new(lateral, -depth);
        let pose = Pose2::new(p.x, p.y, (-p).to_angle() + yaw);
        if clear(geometry, chair, pose) && accept(pose) {
            return Ok(pose);
        }
    }
    Err(format!(
        "no clear start in {MAX_START_TRIES} tries (MAX_START_TRIES)"
    ))
}

/// Room – door – room (and its clutter and negative variants).
fn room(
    rng: &mut ChaCha8Rng,
    chair: &ChairParams,
    door: Door,
    with_clutter: bool,
) -> Result<Layout, String> {
    let t = draw(rng, WALL_THICKNESS_M);
    let to = draw(rng, OTHER_WALL_THICKNESS_M);
    let width = match door {
        Door::Open | Door::Closed => Some(draw(rng, DOOR_WIDTH_M)),
        Door::Gap => Some(draw(rng, NARROW_GAP_M)),
        Door::None => None,
    };
    let a = Approach::draw(rng);
    // The room beyond is no wider than the approach room on either side, so the door wall
    // is the approach room's and the door stays off its centre.
    let (l2, r2, d2) = (
        draw(rng, BEYOND_HALF_M).min(a.left),
        draw(rng, BEYOND_HALF_M).min(a.right),
        draw(rng, BEYOND_DEPTH_M),
    );
    let openings: Vec<Opening> = width
        .map(|w| Opening {
            id: if door == Door::Gap { "gap" } else { "door" }.into(),
            center_x: 0.0,
            width: w,
            closed: door == Door::Closed,
        })
        .into_iter()
        .collect();
    let mut walls = a.walls(to);
    walls.push(door_wall(-a.left, a.right, t, &openings));
    walls.extend(beyond_room(l2, r2, d2, to));
    let start = sample_start(rng, &geometry(&walls, &[], chair)?, chair, |_| true)?;
    let obstacles = if with_clutter {
        clutter(rng, chair, &a, (l2, r2, d2), (t, to), start)?
    } else {
        Vec::new()
    };
    let what = match (door, width) {
        (Door::Open, Some(w)) => format!("a {w:.3} m door"),
        (Door::Closed, Some(w)) => format!("a closed {w:.3} m door"),
        (Door::Gap, Some(w)) => format!("a {w:.3} m gap, too narrow for the chair"),
        _ => "no opening".to_string(),
    };
    let off = (a.left - a.right) * 0.5;
    Ok(Layout {
        description: format!(
            "{}: {what} in a {t:.3} m wall, {off:+.2} m off the centre of the approach room{}.",
            if with_clutter { "clutter" } else { "room" },
            if with_clutter {
                format!(", {} obstacles", obstacles.len())
            } else {
                String::new()
            }
        ),
        walls,
        obstacles,
        start,
        target: (door == Door::Open).then(|| "door".to_string()),
        mirror: false,
        door_width: width,
        wall_thickness: t,
        passage_width: None,
        doors: usize::from(width.is_some()),
    })
}

/// The chair in a corridor; the door in the corridor's side wall.
fn corridor(rng: &mut ChaCha8Rng, chair: &ChairParams) -> Result<Layout, String> {
    let t = draw(rng, WALL_THICKNESS_M);
    let to = draw(rng, OTHER_WALL_THICKNESS_M);
    let w = draw(rng, DOOR_WIDTH_M);
    let wc = draw(rng, CORRIDOR_WIDTH_M);
    let s = draw(rng, CORRIDOR_START_M);
    let x_a = -(s + draw(rng, CORRIDOR_BEHIND_M));
    let x_b = draw(rng, CORRIDOR_AHEAD_M);
    let (l2, r2, d2) = (
        draw(rng, BEYOND_HALF_M),
        draw(rng, BEYOND_HALF_M),
        draw(rng, BEYOND_DEPTH_M),
    );
    let y_o = mm(-(t * 0.5 + wc + to * 0.5));
    let door = Opening {
        id: "door".into(),
        center_x: 0.0,
        width: w,
        closed: false,
    };
    let mut walls = vec![
        door_wall(x_a.min(-l2), x_b.max(r2), t, &[door]),
        wall((x_a, y_o), (x_b, y_o), to),
        wall((x_a, y_o), (x_a, 0.0), to),
        wall((x_b, y_o), (x_b, 0.0), to),
    ];
    walls.extend(beyond_room(l2, r2, d2, to));
    let geom = geometry(&walls, &[], chair)?;
    let centre_y = -(t * 0.5 + wc * 0.5);
    let mut start = None;
    for _ in 0..MAX_START_TRIES {
        let lateral = symmetric(rng, CORRIDOR_LATERAL_M);
        let yaw = symmetric(rng, CORRIDOR_YAW_DEG).to_radians();
        let pose = Pose2::new(-s, mm(centre_y + lateral), yaw);
        if clear(&geom, chair, pose) {
            start = Some(pose);
            break;
        }
    }
    let start = start.ok_or("no clear start in the corridor")?;
    let mirror = rng.random_bool(0.5);
    Ok(Layout {
        description: format!(
            "corridor: a {wc:.3} m corridor, a {w:.3} m door in its {} wall ({t:.3} m) {s:.2} m ahead.",
            if mirror { "right" } else { "left" }
        ),
        walls,
        obstacles: Vec::new(),
        start,
        target: Some("door".into()),
        mirror,
        door_width: Some(w),
        wall_thickness: t,
        passage_width: Some(wc),
        doors: 1,
    })
}

/// An approach room, the door, and a hallway across beyond it.
fn hallway(rng: &mut ChaCha8Rng, chair: &ChairParams) -> Result<Layout, String> {
    let t = draw(rng, WALL_THICKNESS_M);
    let to = draw(rng, OTHER_WALL_THICKNESS_M);
    let w = draw(rng, DOOR_WIDTH_M);
    let a = Approach::draw(rng);
    let wh = draw(rng, HALLWAY_WIDTH_M);
    let (lh, rh) = (
        draw(rng, HALLWAY_HALF_LENGTH_M),
        draw(rng, HALLWAY_HALF_LENGTH_M),
    );
    let y_f = mm(t * 0.5 + wh + to * 0.5);
    let door = Opening {
        id: "door".into(),
        center_x: 0.0,
        width: w,
        closed: false,
    };
    let mut walls = a.walls(to);
    walls.push(door_wall(-a.left.max(lh), a.right.max(rh), t, &[door]));
    walls.push(wall((-lh, y_f), (rh, y_f), to));
    walls.push(wall((-lh, 0.0), (-lh, y_f), to));
    walls.push(wall((rh, 0.0), (rh, y_f), to));
    let start = sample_start(rng, &geometry(&walls, &[], chair)?, chair, |_| true)?;
    Ok(Layout {
        description: format!(
            "hallway: a {w:.3} m door in a {t:.3} m wall into a {wh:.3} m hallway across."
        ),
        walls,
        obstacles: Vec::new(),
        start,
        target: Some("door".into()),
        mirror: false,
        door_width: Some(w),
        wall_thickness: t,
        passage_width: Some(wh),
        doors: 1,
    })
}

/// Two or three doors in one wall; the chair faces the target.
fn multi_door(rng: &mut ChaCha8Rng, chair: &ChairParams) -> Result<Layout, String> {
    let t = draw(rng, WALL_THICKNESS_M);
    let to = draw(rng, OTHER_WALL_THICKNESS_M);
    let n = rng.random_range(MULTI_DOORS.0..=MULTI_DOORS.1);
    let k = rng.random_range(0..n);
    let widths: Vec<f32> = (0..n).map(|_| draw(rng, DOOR_WIDTH_M)).collect();
    let mut centres = vec![0.0f32];
    for i in 1..n {
        let pier = draw(rng, MULTI_PIER_M);
        centres.push(mm(centres[i - 1]
            + widths[i - 1] * 0.5
            + pier
            + widths[i] * 0.5));
    }
    let shift = centres[k];
    for c in &mut centres {
        *c = mm(*c - shift);
    }
    let lo = centres[0] - widths[0] * 0.5;
    let hi = centres[n - 1] + widths[n - 1] * 0.5;
    let need_l = -lo + MIN_JAMB_M + to * 0.5;
    let need_r = hi + MIN_JAMB_M + to * 0.5;
    let l1 = mm(need_l.max(APPROACH_MIN_HALF_M) + draw(rng, MULTI_ROOM_EXTRA_M));
    let r1 = mm(need_r.max(APPROACH_MIN_HALF_M) + draw(rng, MULTI_ROOM_EXTRA_M));
    let a = Approach {
        left: l1,
        right: r1,
        depth: draw(rng, APPROACH_DEPTH_M),
    };
    let l2 = mm(need_l.max(BEYOND_HALF_M.0) + draw(rng, MULTI_ROOM_EXTRA_M));
    let r2 = mm(need_r.max(BEYOND_HALF_M.0) + draw(rng, MULTI_ROOM_EXTRA_M));
    let d2 = draw(rng, BEYOND_DEPTH_M);
    let openings: Vec<Opening> = (0..n)
        .map(|i| Opening {
            id: format!("door-{}", i + 1),
            center_x: centres[i],
            width: widths[i],
            closed: false,
        })
        .collect();
    let mut walls = a.walls(to);
    walls.push(door_wall(-l1.max(l2), r1.max(r2), t, &openings));
    walls.extend(beyond_room(l2, r2, d2, to));
    let half = widths[k] * 0.5 - FACING_MARGIN_M;
    let start = sample_start(rng, &geometry(&walls, &[], chair)?, chair, |pose| {
        facing(pose, half)
    })?;
    Ok(Layout {
        description: format!(
            "multi-door: {n} doors in a {t:.3} m wall; the target, door-{}, is the one the chair faces.",
            k + 1
        ),
        walls,
        obstacles: Vec::new(),
        start,
        target: Some(format!("door-{}", k + 1)),
        mirror: false,
        door_width: Some(widths[k]),
        wall_thickness: t,
        passage_width: None,
        doors: n,
    })
}

/// Whether the heading ray from `pose` (before the wall, in the layout frame) crosses the
/// wall's centre line within `half` of the origin.
pub(super) fn facing(pose: Pose2, half: f32) -> bool {
    let f = pose.forward();
    if f.y <= 1e-3 {
        return false;
    }
    let x = pose.x + f.x * (-pose.y / f.y);
    x.abs() <= half
}

/// Points every [`LANE_STEP_M`] along the lane from `start` through the door.
fn lane_points(start: Vec2) -> Vec<Vec2> {
    let corners = [
        start,
        Vec2::new(0.0, -LANE_APPROACH_M),
        Vec2::new(0.0, 0.0),
        Vec2::new(0.0, LANE_BEYOND_M),
    ];
    let mut pts = Vec::new();
    for seg in corners.windows(2) {
        let n = ((seg[0].distance(seg[1]) / LANE_STEP_M).ceil() as usize).max(1);
        pts.extend((0..n).map(|i| seg[0].lerp(seg[1], i as f32 / n as f32)));
    }
    pts.push(corners[3]);
    pts
}

/// A rectangle `(x_lo, x_hi, y_lo, y_hi)` obstacles are placed in.
type Region = (f32, f32, f32, f32);

/// Boxes, cylinders and a table before and after the door, clear of the chair's lane.
fn clutter(
    rng: &mut ChaCha8Rng,
    chair: &ChairParams,
    a: &Approach,
    (l2, r2, d2): (f32, f32, f32),
    (t, to): (f32, f32),
    start: Pose2,
) -> Result<Vec<Obstacle>, String> {
    let before: Region = (
        -a.left + to * 0.5,
        a.right - to * 0.5,
        -a.depth + to * 0.5,
        -t * 0.5,
    );
    let after: Region = (-l2 + to * 0.5, r2 - to * 0.5, t * 0.5, d2 - to * 0.5);
    let lane = lane_points(start.position());
    let lane_radius = chair.circumscribed_radius() + LANE_MARGIN_M;
    // (obstacle, centre, bounding radius, before the door)
    let mut placed: Vec<(Obstacle, Vec2, f32, bool)> = Vec::new();
    let table_before = rng.random_bool(0.5);
    let n_before = rng.random_range(CLUTTER_BEFORE.0..=CLUTTER_BEFORE.1);
    let n_after = rng.random_range(CLUTTER_AFTER.0..=CLUTTER_AFTER.1);
    let jobs = std::iter::once((true, table_before))
        .chain(std::iter::repeat_n((false, true), n_before))
        .chain(std::iter::repeat_n((false, false), n_after));
    for (table, is_before) in jobs {
        let region = if is_before { before } else { after };
        for _ in 0..MAX_PLACE_TRIES {
            let (shape, radius) = draw_obstacle(rng, table);
            let margin = radius + CLUTTER_GAP_M;
            let (x0, x1, y0, y1) = (
                region.0 + margin,
                region.1 - margin,
                region.2 + margin,
                region.3 - margin,
            );
            if x0 >= x1 || y0 >= y1 {
                continue;
            }
            let c = Vec2::new(mm(rng.random_range(x0..=x1)), mm(rng.random_range(y0..=y1)));
            let obstacle = shape(c);
            let solid = obstacle_solid(&obstacle);
            let off_lane = lane
                .iter()
                .all(|&p| solid.distance_to_point(p) >= lane_radius);
            let apart = placed
                .iter()
                .all(|(_, c2, r2, _)| c.distance(*c2) >= radius + r2 + CLUTTER_GAP_M);
            if off_lane && apart {
                placed.push((obstacle, c, radius, is_before));
                break;
            }
        }
        if table && placed.is_empty() {
            return Err("clutter: no place for the table".into());
        }
    }
    let (nb, na) = placed.iter().fold(
        (0, 0),
        |(b, a), p| {
            if p.3 { (b + 1, a) } else { (b, a + 1) }
        },
    );
    if nb == 0 || na == 0 {
        return Err(format!(
            "clutter: {nb} obstacles before and {na} after the door (at least one each)"
        ));
    }
    Ok(placed.into_iter().map(|p| p.0).collect())
}

/// An obstacle placed by its centre, and its bounding radius.
type Shape = Box<dyn Fn(Vec2) -> Obstacle>;

fn draw_obstacle(rng: &mut ChaCha8Rng, table: bool) -> (Shape, f32) {
    if table {
        let size = (draw(rng, TABLE_LENGTH_M), TABLE_DEPTH_M);
        let yaw = if rng.random_bool(0.5) { 0.0 } else { 90.0 };
        let height = draw(rng, TABLE_HEIGHT_M);
        let radius = (size.0 * 0.5).hypot(size.1 * 0.5);
        let f = move |c: Vec2| Obstacle::Box {
            center: (c.x, c.y),
            size,
            yaw_deg: yaw,
            height,
        };
        (Box::new(f), radius)
    } else if rng.random_bool(0.5) {
        let size = (draw(rng, BOX_SIDE_M), draw(rng, BOX_SIDE_M));
        let yaw = (rng.random_range(0.0f32..180.0) * 100.0).round() / 100.0;
        let height = draw(rng, BOX_HEIGHT_M);
        let radius = (size.0 * 0.5).hypot(size.1 * 0.5);
        let f = move |c: Vec2| Obstacle::Box {
            center: (c.x, c.y),
            size,
            yaw_deg: yaw,
            height,
        };
        (Box::new(f), radius)
    } else {
        let radius = draw(rng, CYLINDER_RADIUS_M);
        let height = draw(rng, CYLINDER_HEIGHT_M);
        let f = move |c: Vec2| Obstacle::Cylinder {
            center: (c.x, c.y),
            radius,
            height,
        };
        (Box::new(f), radius)
    }
}

fn obstacle_solid(o: &Obstacle) -> Solid {
    let (footprint, height) = match *o {
        Obstacle::Box {
            center,
            size,
            yaw_deg,
            height,
        } => (
            Footprint::Polygon(oriented_rectangle(
                Vec2::new(center.0, center.1),
                Vec2::new(size.0, size.1),
                yaw_deg.to_radians(),
            )),
            height,
        ),
        Obstacle::Cylinder {
            center,
            radius,
            height,
        } => (
            Footprint::Circle {
                center: Vec2::new(center.0, center.1),
                radius,
            },
            height,
        ),
    };
    Solid {
        footprint,
        z_min: 0.0,
        z_max: height,
        kind: SolidKind::Obstacle,
    }
}
