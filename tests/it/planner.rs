//! The local planner on its own ("planner-only"): through the doorways of the paper's four
//! scenes from many start poses, stopping safely when the doorway is blocked, and bad
//! input.
//!
//! The chair is a plain unicycle integrated at 100 Hz (commands held for the planner's
//! 20 Hz period, the chair's acceleration limits applied). Its costmap is updated at 5 Hz
//! (move_base's local costmap rate) from a grid that is either the scene's ground truth
//! rasterized around the chair (`OccupancyGrid::from_scene`, recentred as it moves) or
//! fused, as the chair goes, from ground-truth depth points and IR rays
//! (`perception::synthetic`). Clearance is measured exactly: parry's distance between the
//! chair's rectangle and each solid that reaches into the chair's height.
//!
//! `PLANNER_MANY=1 cargo test --test it planner_only -- --nocapture` runs a denser sweep
//! (125 starts per scene) and prints a summary per scene.

use blendchair::chair::ChairParams;
use blendchair::geom::{Pose2, wrap_angle};
use blendchair::perception::costmap::{Costmap, CostmapParams};
use blendchair::perception::occupancy::{OccupancyGrid, OccupancyParams};
use blendchair::perception::synthetic::{SyntheticCamera, SyntheticIr};
use blendchair::planner::dwa::{approach, integrate};
use blendchair::planner::{LocalPlanner, PlannerParams, PlannerStatus, SideClearance};
use blendchair::scene::{Obstacle, Scene};
use glam::Vec2;
use rapier2d::parry::query::distance;
use rapier2d::parry::shape::{Cuboid, SharedShape};

const PAPER_SCENES: [&str; 4] = ["open_doorway", "wall_left", "wall_right", "hallway"];
const PHYSICS_RATE: f32 = 100.0;
const COSTMAP_RATE: f32 = 5.0;
/// Rate of the (sensed) grid's depth and IR updates.
const SENSE_RATE: f32 = 10.0;

/// How a run ended.
#[derive(Debug, Clone, Copy)]
struct Outcome {
    status: PlannerStatus,
    pose: Pose2,
    time: f32,
    min_clearance: f32,
    /// Highest speed while the chair's centre was within 0.6 m of the door wall's plane.
    door_speed: f32,
}

struct Clearance {
    shapes: Vec<(SharedShape, Vec2)>,
    chair: Cuboid,
}

impl Clearance {
    fn new(scene: &Scene, chair: &ChairParams) -> Self {
        let shapes = scene
            .solids
            .iter()
            .filter(|s| s.overlaps_band(0.0, chair.height))
            .map(|s| s.shape().expect("a validated scene's solids have shapes"))
            .collect();
        Self {
            shapes,
            chair: Cuboid::new(chair.half_extents()),
        }
    }

    /// Distance from the chair's rectangle at `pose` to the nearest solid (0 on contact).
    fn at(&self, pose: Pose2) -> f32 {
        let iso = rapier2d::math::Pose::new(pose.position(), pose.theta);
        self.shapes
            .iter()
            .map(|(s, c)| {
                distance(
                    &iso,
                    &self.chair,
                    &rapier2d::math::Pose::from_translation(*c),
                    s.as_ref(),
                )
                .map(|d| d.distance)
                .unwrap_or(0.0)
            })
            .fold(f32::INFINITY, f32::min)
    }
}

/// The scene's doorway goal: 1 m past the door's centre along its normal, heading along it.
fn goal_of(scene: &Scene) -> Pose2 {
    let t = scene.truth.expect("the scene names its doorway");
    let g = t.center + t.normal * 1.0;
    Pose2::new(g.x, g.y, t.normal.to_angle())
}

/// How the chair's grid is made.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Grid {
    /// The scene's ground truth around the chair.
    Truth,
    /// Fused from ground-truth depth points and IR rays, with decay.
    Sensed,
}

/// Drives the planner-only chair from `start` toward `goal` for at most `max_time` s.
/// As the simulation's perception does, with the depth camera at a quarter of its
/// resolution: depth, IR, and the cells under the chair cleared (footprint clearing).
fn sense(grid: &mut OccupancyGrid, scene: &Scene, pose: Pose2, chair: &ChairParams) {
    let camera = SyntheticCamera {
        cols: 160,
        rows: 120,
        ..Default::default()
    };
    let ir = SyntheticIr::default();
    grid.integrate_depth(camera.origin(pose), &camera.points(scene, pose));
    grid.integrate_ir(&ir.rays(scene, pose, chair));
    grid.clear_footprint(pose, chair.half_extents());
}

/// What the side IR beams see at `pose`, for the planner's blind rollouts.
fn side_clearance(scene: &Scene, pose: Pose2, chair: &ChairParams) -> SideClearance {
    let mut s = SideClearance::default();
    for r in SyntheticIr::default().rays(scene, pose, chair) {
        let x = pose.inverse_transform_point(r.origin).x;
        if pose.forward().perp_dot(r.direction) > 0.0 {
            s.left.add(x, r.range);
        } else {
            s.right.add(x, r.range);
        }
    }
    s
}

fn simulate(scene: &Scene, start: Pose2, goal: Pose2, max_time: f32, kind: Grid) -> Outcome {
    let chair = ChairParams::default();
    let sense = |grid: &mut OccupancyGrid, pose: Pose2| sense(grid, scene, pose, &chair);
    let side = |pose: Pose2| side_clearance(scene, pose, &chair);
    let mut grid = match kind {
        Grid::Truth => {
            OccupancyGrid::from_scene(scene, start.position(), OccupancyParams::default()).unwrap()
        }
        Grid::Sensed => {
            let mut g = OccupancyGrid::new(OccupancyParams::default(), start.position()).unwrap();
            sense(&mut g, start);
            g
        }
    };
    let mut costmap = Costmap::from_grid(&grid, CostmapParams::default(), &chair).unwrap();
    let params = PlannerParams::default();
    let mut planner = LocalPlanner::new(params, chair);
    let clearance = Clearance::new(scene, &chair);
    let door = scene.truth.expect("the scene names its doorway");
    let dt = 1.0 / PHYSICS_RATE;
    let plan_every = (PHYSICS_RATE / params.control_rate).round() as usize;
    let map_every = (PHYSICS_RATE / COSTMAP_RATE).round() as usize;
    let sense_every = (PHYSICS_RATE / SENSE_RATE).round() as usize;
    let (mut pose, mut vel, mut cmd) = (start, (0.0f32, 0.0f32), (0.0f32, 0.0f32));
    let mut out = Outcome {
        status: PlannerStatus::Driving,
        pose,
        time: 0.0,
        min_clearance: clearance.at(pose),
        door_speed: 0.0,
    };
    let ticks = (max_time * PHYSICS_RATE) as usize;
    for tick in 1..=ticks {
        if kind == Grid::Sensed && tick % sense_every == 0 {
            grid.recenter(pose.position());
            grid.decay(1.0 / SENSE_RATE);
            sense(&mut grid, pose);
        }
        if tick % map_every == 0 {
            if kind == Grid::Truth {
                grid.recenter(pose.position());
                grid.fill_from_scene(scene);
            }
            costmap.update(&grid);
        }
        if tick % plan_every == 0 {
            planner.set_side_clearance(side(pose));
            let o = planner.plan(&costmap, pose, vel, goal);
            cmd = (o.v, o.omega);
            out.status = o.status;
            if o.status == PlannerStatus::GoalReached && vel.0.abs() < 1e-3 && vel.1.abs() < 1e-3 {
                break;
            }
        }
        vel.0 = approach(
            vel.0,
            cmd.0,
            chair.max_linear_accel,
            chair.max_linear_decel,
            dt,
        );
        vel.1 = approach(
            vel.1,
            cmd.1,
            chair.max_angular_accel,
            chair.max_angular_accel,
            dt,
        );
        pose = integrate(pose, vel.0, vel.1, dt);
        out.min_clearance = out.min_clearance.min(clearance.at(pose));
        if (pose.position() - door.center).dot(door.normal).abs() < 0.6 {
            out.door_speed = out.door_speed.max(vel.0.abs());
        }
        out.time = tick as f32 * dt;
    }
    out.pose = pose;
    out
}

/// Start poses 2–3.2 m before the door wall (y = 3): lateral −0.5, 0, +0.5 m, heading
/// −30°, 0°, +30° from the door's normal (18 per scene); a denser 125 with `PLANNER_MANY`.
fn start_poses() -> Vec<Pose2> {
    let (ds, xs, hs): (&[f32], &[f32], &[f32]) = if std::env::var_os("PLANNER_MANY").is_some() {
        (
            &[2.0, 2.3, 2.6, 2.9, 3.2],
            &[-0.5, -0.25, 0.0, 0.25, 0.5],
            &[-30.0, -15.0, 0.0, 15.0, 30.0],
        )
    } else {
        (&[2.0, 3.2], &[-0.5, 0.0, 0.5], &[-30.0, 0.0, 30.0])
    };
    let mut v = Vec::new();
    for &d in ds {
        for &x in xs {
            for &dh in hs {
                v.push(Pose2::new(x, 3.0 - d, (90.0 + dh).to_radians()));
            }
        }
    }
    v
}

/// Runs every start in every paper scene and fails with a list of the runs that did not
/// reach the goal within tolerance, cleanly and safely.
fn sweep(kind: Grid, starts: &[Pose2]) {
    let params = PlannerParams::default();
    let mut failures = Vec::new();
    for name in PAPER_SCENES {
        let scene = Scene::load(format!("scenes/{name}.ron")).unwrap();
        let goal = goal_of(&scene);
        let (mut ok, mut min_clear, mut max_err, mut max_time, mut max_door) =
            (0, f32::INFINITY, 0.0f32, 0.0f32, 0.0f32);
        for &start in starts {
            let o = simulate(&scene, start, goal, 40.0, kind);
            let err = o.pose.position().distance(goal.position());
            let yaw = wrap_angle(o.pose.theta - goal.theta).abs();
            min_clear = min_clear.min(o.min_clearance);
            max_err = max_err.max(err);
            max_time = max_time.max(o.time);
            max_door = max_door.max(o.door_speed);
            let good = o.status == PlannerStatus::GoalReached
                && err <= params.xy_goal_tolerance
                && yaw <= params.yaw_goal_tolerance
                && o.min_clearance >= 0.05
                && o.door_speed <= 0.6;
            if good {
                ok += 1;
            } else {
                failures.push(format!(
                    "{name} from ({:.2}, {:.2}, {:.0}°): {:?} after {:.1} s at ({:.3}, {:.3}, {:.1}°), error {err:.3} m {:.1}°, min clearance {:.3} m, door speed {:.2} m/s",
                    start.x, start.y, start.theta.to_degrees(), o.status, o.time, o.pose.x, o.pose.y, o.pose.theta.to_degrees(), yaw.to_degrees(), o.min_clearance, o.door_speed
                ));
            }
        }
        println!(
            "{kind:?} {name}: {ok}/{} reached, min clearance {min_clear:.3} m, worst goal error {max_err:.3} m, top door speed {max_door:.2} m/s, slowest {max_time:.1} s",
            starts.len()
        );
    }
    assert!(
        failures.is_empty(),
        "{} runs failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn planner_only_passes_every_paper_doorway_from_eighteen_starts() {
    sweep(Grid::Truth, &start_poses());
}

#[test]
fn planner_only_passes_the_doorways_on_a_sensed_decaying_grid() {
    // The widest and the most awkward starts: 0.5 m off the axis, turned 30° away from it.
    let starts = [
        Pose2::new(0.5, 0.4, 120f32.to_radians()),
        Pose2::new(-0.5, 1.0, 60f32.to_radians()),
    ];
    sweep(Grid::Sensed, &starts);
}

/// Runs the blocked scene and checks that the chair stops without touching anything.
fn assert_stops_safely(scene: &Scene, start: Pose2) {
    let goal = goal_of(scene);
    let o = simulate(scene, start, goal, 20.0, Grid::Truth);
    assert!(
        matches!(
            o.status,
            PlannerStatus::NoPath | PlannerStatus::NoFeasibleTrajectory
        ),
        "{}: status {:?} at {:?}",
        scene.name(),
        o.status,
        o.pose
    );
    assert!(
        o.min_clearance > 0.0,
        "{}: touched a solid (clearance {})",
        scene.name(),
        o.min_clearance
    );
    assert!(
        o.pose.position().distance(start.position()) < 2.5,
        "{}: drove to {:?}",
        scene.name(),
        o.pose
    );
}

#[test]
fn a_closed_door_stops_the_chair_with_no_path() {
    let scene = Scene::load("scenes/closed_door.ron").unwrap();
    assert_stops_safely(&scene, scene.start);
    let o = simulate(&scene, scene.start, goal_of(&scene), 1.0, Grid::Truth);
    assert_eq!(o.status, PlannerStatus::NoPath);
}

#[test]
fn an_obstacle_in_the_opening_stops_the_chair() {
    let mut file = Scene::load("scenes/open_doorway.ron").unwrap().file;
    file.obstacles.push(Obstacle::Cylinder {
        center: (0.0, 3.0),
        radius: 0.2,
        height: 1.0,
    });
    let scene = Scene::from_file(file, &ChairParams::default()).unwrap();
    for start in [scene.start, Pose2::new(0.5, 1.0, 60f32.to_radians())] {
        assert_stops_safely(&scene, start);
    }
}

fn open_doorway_setup() -> (Scene, Costmap, LocalPlanner) {
    let scene = Scene::load("scenes/open_doorway.ron").unwrap();
    let chair = ChairParams::default();
    let grid =
        OccupancyGrid::from_scene(&scene, scene.start.position(), OccupancyParams::default())
            .unwrap();
    let costmap = Costmap::from_grid(&grid, CostmapParams::default(), &chair).unwrap();
    (
        scene,
        costmap,
        LocalPlanner::new(PlannerParams::default(), chair),
    )
}

#[test]
fn bad_input_gives_a_stopped_chair_and_a_clear_status() {
    let (scene, costmap, mut planner) = open_doorway_setup();
    let start = scene.start;
    let goal = goal_of(&scene);
    // A goal inside the cabinet at (2.1, 1.2).
    let o = planner.plan(&costmap, start, (0.0, 0.0), Pose2::new(2.1, 1.2, 0.0));
    assert_eq!(
        (o.v, o.omega, o.status),
        (0.0, 0.0, PlannerStatus::InvalidGoal)
    );
    // A goal in the door wall.
    let o = planner.plan(&costmap, start, (0.0, 0.0), Pose2::new(1.0, 3.0, 0.0));
    assert_eq!(o.status, PlannerStatus::InvalidGoal);
    // A goal far off the costmap.
    let o = planner.plan(&costmap, start, (0.0, 0.0), Pose2::new(0.0, 30.0, 0.0));
    assert_eq!(
        (o.v, o.omega, o.status),
        (0.0, 0.0, PlannerStatus::InvalidGoal)
    );
    // A NaN goal.
    let o = planner.plan(&costmap, start, (0.0, 0.0), Pose2::new(f32::NAN, 4.0, 0.0));
    assert_eq!(o.status, PlannerStatus::InvalidGoal);
    // NaN or infinite pose or velocity.
    for (pose, vel) in [
        (Pose2::new(f32::NAN, 0.3, 1.57), (0.0, 0.0)),
        (Pose2::new(0.0, 0.3, f32::INFINITY), (0.0, 0.0)),
        (start, (f32::NAN, 0.0)),
    ] {
        let o = planner.plan(&costmap, pose, vel, goal);
        assert_eq!(
            (o.v, o.omega, o.status),
            (0.0, 0.0, PlannerStatus::InvalidPose)
        );
    }
    // A pose off the costmap.
    let o = planner.plan(&costmap, Pose2::new(10.0, 0.3, 0.0), (0.0, 0.0), goal);
    assert_eq!(o.status, PlannerStatus::InvalidPose);
    // And a good request still drives.
    let o = planner.plan(&costmap, start, (0.0, 0.0), goal);
    assert_eq!(o.status, PlannerStatus::Driving);
    assert!(o.v > 0.0);
}

#[test]
fn the_field_is_cached_between_cycles_and_the_command_stays_in_the_dynamic_window() {
    let (scene, costmap, mut planner) = open_doorway_setup();
    let goal = goal_of(&scene);
    let chair = ChairParams::default();
    let dt = planner.params().control_period();
    let mut vel = (0.3f32, 0.1f32);
    for _ in 0..5 {
        let o = planner.plan(&costmap, scene.start, vel, goal);
        assert_eq!(o.status, PlannerStatus::Driving);
        assert!(
            o.v - vel.0 <= chair.max_linear_accel * dt + 1e-5
                && vel.0 - o.v <= chair.max_linear_decel * dt + 1e-5,
            "v {} from {}",
            o.v,
            vel.0
        );
        assert!((o.omega - vel.1).abs() <= chair.max_angular_accel * dt + 1e-5);
        vel = (o.v, o.omega);
    }
    assert_eq!(planner.field_builds(), 1);
    // The path runs from the chair through the doorway's centre.
    let path = planner.path();
    assert!(path.first().unwrap().distance(scene.start.position()) < 0.1);
    let crossing = path
        .windows(2)
        .find(|w| w[0].y < 3.0 && w[1].y >= 3.0)
        .expect("the path crosses the door wall");
    assert!(
        crossing[1].x.abs() <= 0.1,
        "crosses the door wall at x = {}",
        crossing[1].x
    );
}

#[test]
fn at_the_goal_it_reports_reached_and_turns_in_place_to_the_goal_heading() {
    let (scene, _, mut planner) = open_doorway_setup();
    let chair = ChairParams::default();
    let goal = goal_of(&scene);
    let grid =
        OccupancyGrid::from_scene(&scene, goal.position(), OccupancyParams::default()).unwrap();
    let costmap = Costmap::from_grid(&grid, CostmapParams::default(), &chair).unwrap();
    let o = planner.plan(
        &costmap,
        Pose2::new(goal.x + 0.05, goal.y, goal.theta + 0.05),
        (0.0, 0.0),
        goal,
    );
    assert_eq!(
        (o.v, o.omega, o.status),
        (0.0, 0.0, PlannerStatus::GoalReached)
    );
    // 40° off: within the position tolerance it turns left (counter-clockwise) in place.
    let o = planner.plan(
        &costmap,
        Pose2::new(goal.x, goal.y, goal.theta - 40f32.to_radians()),
        (0.0, 0.0),
        goal,
    );
    assert_eq!(o.status, PlannerStatus::Driving);
    assert!(o.v == 0.0 && o.omega > 0.0, "{o:?}");
    // Driven on, it turns on the spot until it is within the heading tolerance, and stops.
    let dt = planner.params().control_period();
    let (mut pose, mut vel) = (
        Pose2::new(goal.x + 0.04, goal.y, goal.theta - 40f32.to_radians()),
        (0.0f32, 0.0f32),
    );
    let start = pose.position();
    let mut status = PlannerStatus::Driving;
    for _ in 0..200 {
        let o = planner.plan(&costmap, pose, vel, goal);
        status = o.status;
        if status == PlannerStatus::GoalReached && vel.1.abs() < 1e-3 {
            break;
        }
        assert!(
            matches!(
                o.status,
                PlannerStatus::Driving | PlannerStatus::GoalReached
            ),
            "{o:?}"
        );
        vel.1 = approach(
            vel.1,
            o.omega,
            chair.max_angular_accel,
            chair.max_angular_accel,
            dt,
        );
        vel.0 = o.v;
        pose = integrate(pose, vel.0, vel.1, dt);
    }
    assert_eq!(status, PlannerStatus::GoalReached);
    assert!(
        wrap_angle(pose.theta - goal.theta).abs() <= 10f32.to_radians(),
        "{pose:?}"
    );
    assert!(pose.position().distance(start) < 1e-4, "it turned in place");
}

/// The back-up recovery's check ([`LocalPlanner::reverse_is_clear`]): clear over observed
/// floor, refused into a wall, refused where nothing behind the chair was ever observed, and
/// refused before the planner has planned on the costmap at all.
#[test]
fn backing_up_is_clear_only_over_observed_floor_short_of_the_wall() {
    let scene = Scene::load("scenes/open_doorway.ron").unwrap();
    let chair = ChairParams::default();
    // (0, 0.3) facing the door (+y); the approach room's back wall lies along y = −1.
    let start = scene.start;
    let goal = Pose2::new(0.0, 4.0, std::f32::consts::FRAC_PI_2);
    let grid =
        OccupancyGrid::from_scene(&scene, start.position(), OccupancyParams::default()).unwrap();
    let costmap = Costmap::from_grid(&grid, CostmapParams::default(), &chair).unwrap();
    let mut planner = LocalPlanner::new(PlannerParams::default(), chair);
    assert!(!planner.reverse_is_clear(&costmap, start, 0.3));
    assert_eq!(
        planner.plan(&costmap, start, (0.0, 0.0), goal).status,
        PlannerStatus::Driving
    );
    assert!(planner.reverse_is_clear(&costmap, start, 0.3));
    // The rear edge is at y = 0.3 − 0.525 = −0.225, the wall's face about 0.7 m behind it.
    assert!(planner.reverse_is_clear(&costmap, start, 0.5));
    assert!(!planner.reverse_is_clear(&costmap, start, 0.9));
    // A costmap where nothing was observed.
    let blank = OccupancyGrid::new(OccupancyParams::default(), start.position()).unwrap();
    let unseen = Costmap::from_grid(&blank, CostmapParams::default(), &chair).unwrap();
    planner.plan(&unseen, start, (0.0, 0.0), goal);
    assert!(!planner.reverse_is_clear(&unseen, start, 0.3));
    // Only the cells the chair stood on observed (the perception's footprint clearing: a
    // cell whose centre lies under the chair), and the chair 0.2 m further on: backing up
    // onto them is clear — they are judged the same way — and past them it is not. (Stop
    // 43; the check sampled the padded strip's edges before, in cells never cleared.)
    let mut stood = OccupancyGrid::new(OccupancyParams::default(), start.position()).unwrap();
    // Cleared over a second of ticks, as the perception clears where the chair stands.
    for _ in 0..20 {
        stood.clear_footprint(start, chair.half_extents());
    }
    let stood = Costmap::from_grid(&stood, CostmapParams::default(), &chair).unwrap();
    let on = Pose2::new(start.x, start.y + 0.2, start.theta);
    planner.plan(&stood, on, (0.0, 0.0), goal);
    assert!(planner.reverse_is_clear(&stood, on, 0.19));
    assert!(!planner.reverse_is_clear(&stood, on, 0.3));
}

/// The planner scores each target's end before it checks the way there, and skips the
/// targets whose end alone scores worse than the best found (issue 15). That changes no
/// choice: on every shipped scene, from seeded poses and speeds around the door, on the
/// truth grid and on a sensed one with unknown space (blind rollouts), the bounded planner
/// commands exactly what checking every target in order commands.
#[test]
fn bounding_out_targets_by_their_end_changes_no_choice() {
    use rand::{Rng, SeedableRng};
    let chair = ChairParams::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
    let (mut cycles, mut moving, mut bounded_out) = (0, 0, 0);
    let mut statuses = std::collections::BTreeMap::new();
    for name in [
        "open_doorway",
        "wall_left",
        "wall_right",
        "hallway",
        "narrow_gap",
        "closed_door",
    ] {
        let scene = Scene::load(format!("scenes/{name}.ron")).unwrap();
        let goal = scene
            .truth
            .map(|d| {
                Pose2::new(
                    d.center.x + d.normal.x,
                    d.center.y + d.normal.y,
                    d.normal.to_angle(),
                )
            })
            .unwrap_or(Pose2::new(0.0, 4.0, std::f32::consts::FRAC_PI_2));
        for _ in 0..12 {
            let pose = Pose2::new(
                rng.random_range(-0.5..0.5),
                rng.random_range(0.8..2.4),
                rng.random_range(0.9..2.2),
            );
            let vel = (rng.random_range(-0.1..0.6), rng.random_range(-0.6..0.6));
            for sensed in [false, true] {
                let grid = if sensed {
                    let mut g =
                        OccupancyGrid::new(OccupancyParams::default(), pose.position()).unwrap();
                    sense(&mut g, &scene, pose, &chair);
                    g
                } else {
                    OccupancyGrid::from_scene(&scene, pose.position(), OccupancyParams::default())
                        .unwrap()
                };
                let costmap = Costmap::from_grid(&grid, CostmapParams::default(), &chair).unwrap();
                let side = side_clearance(&scene, pose, &chair);
                let mut bounded = LocalPlanner::new(PlannerParams::default(), chair);
                let mut exhaustive = LocalPlanner::new(PlannerParams::default(), chair);
                exhaustive.set_exhaustive(true);
                bounded.set_side_clearance(side);
                exhaustive.set_side_clearance(side);
                let a = bounded.plan(&costmap, pose, vel, goal);
                let b = exhaustive.plan(&costmap, pose, vel, goal);
                assert_eq!(
                    (a.status, a.v.to_bits(), a.omega.to_bits()),
                    (b.status, b.v.to_bits(), b.omega.to_bits()),
                    "{name} at {pose:?}, {vel:?}, sensed {sensed}: {a:?} vs {b:?}"
                );
                cycles += 1;
                moving += usize::from(a.status == PlannerStatus::Driving);
                *statuses.entry(format!("{:?}", a.status)).or_insert(0) += 1;
                bounded_out += bounded.rollouts_skipped();
            }
        }
    }
    // The comparison means something: most cycles drove, and the bound skipped rollouts.
    assert!(
        moving * 2 > cycles,
        "{moving} of {cycles} cycles drove: {statuses:?}"
    );
    assert!(bounded_out > 0);
}
