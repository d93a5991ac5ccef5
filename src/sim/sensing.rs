//! The sensing plugin: the six side IR sensors and the front depth camera.
//!
//! Phase `Sense`: [`sense_ir`] at the IR rate; with perception on, the depth camera's
//! frames as resources — [`capture_costmap_frame`] renders the decimated frame the
//! costmap reads (costmap rate) into [`CostmapFrame`], then [`capture_detector_frame`]
//! renders the full-resolution frame into [`DetectorFrame`] on the control ticks where the
//! doorway detector will run. `Perceive` and `Detect` read these and capture nothing. The
//! two captures draw from one noise stream, always in this order. With a laser scanner
//! fitted ([`crate::sensors::lidar`], off by default), [`sense_lidar`] takes a scan into
//! [`LidarScan`] at its rate, from a noise stream of its own.

use std::ops::Range;

use bevy_ecs::prelude::*;

use super::assist::{AssistConfig, AssistStatus, DoorwaySource, DoorwayTrack, detector_due};
use super::components::*;
use super::plugin::{SimBuilder, SimPlugin};
use super::{Physics, SimClock, SimConfig, SimError, SimSystems, every};
use crate::blend::BlendMode;
use crate::doorway::TrackStatus;
use crate::geom::Pose2;
use crate::input::UserCommand;
use crate::sensors::depth::{self, DepthCameraParams, PointCloud};
use crate::sensors::ir::{self, IrReading};
use crate::sensors::lidar;
use rand::RngCore;

/// The depth camera at its two resolutions.
#[derive(Resource, Debug, Clone)]
pub struct DepthCameras {
    /// Full resolution: the doorway detector's frames.
    pub full: DepthCameraParams,
    /// Decimated (the same field of view): the costmap's frames.
    pub costmap: DepthCameraParams,
}

/// The latest decimated depth frame for the costmap, `None` during a depth dropout.
#[derive(Resource, Debug, Default)]
pub struct CostmapFrame {
    pub cloud: Option<PointCloud>,
    /// The chair's pose when it was captured.
    pub pose: Pose2,
}

/// A full-resolution depth frame for the doorway detector, present only on the ticks
/// where the detector runs (it takes the frame).
#[derive(Resource, Debug, Default)]
pub struct DetectorFrame {
    pub cloud: Option<PointCloud>,
    /// The image columns rendered and to be read: all of them, or the region of interest
    /// around a tracked doorway ([`crate::doorway::roi_columns`]).
    pub columns: Range<u32>,
    /// A used frame whose buffers the next one is rendered into (the detector hands it
    /// back), so that a full-resolution frame allocates nothing once sized.
    pub spare: Option<PointCloud>,
}

/// The latest laser scan ([`crate::sensors::lidar`]), with the pose it was taken at;
/// present only with the scanner fitted.
#[derive(Resource, Debug, Default)]
pub struct LidarScan {
    /// One reading per beam, beam 0 first.
    pub readings: Vec<IrReading>,
    pub pose: Pose2,
    /// The world-frame points the beams hit ([`lidar::LidarParams::hit_points`]), computed
    /// once per scan for the planner and the collision monitor.
    pub points: Vec<glam::Vec2>,
}

/// The laser scanner's noise stream (derived from the run's seed; a stream of its own, so
/// fitting the scanner changes no other sensor's draws).
#[derive(Resource)]
pub struct LidarRng(pub rand_chacha::ChaCha8Rng);

/// Adds the IR sensors and, with perception on, the depth camera (and the laser scanner
/// where one is fitted).
pub struct SensingPlugin;

impl SimPlugin for SensingPlugin {
    fn build(self, sim: &mut SimBuilder) -> Result<(), SimError> {
        let config = sim.config().clone();
        sim.insert_resource(SensorFaults::default())
            .add_systems(SimSystems::Sense, sense_ir.run_if(every(config.ir.rate_hz)));
        if !config.perception.enabled {
            return Ok(());
        }
        let p = &config.perception;
        let d = p.costmap_decimation.max(1);
        let cameras = DepthCameras {
            full: p.depth,
            costmap: DepthCameraParams {
                width: (p.depth.width / d).max(1),
                height: (p.depth.height / d).max(1),
                ..p.depth
            },
        };
        if p.lidar.enabled {
            use rand::SeedableRng;
            let seed = config.seed.wrapping_mul(0x9E37_79B9).wrapping_add(3);
            sim.insert_resource(LidarScan::default())
                .insert_resource(LidarRng(rand_chacha::ChaCha8Rng::seed_from_u64(seed)))
                .add_systems(
                    SimSystems::Sense,
                    sense_lidar.run_if(every(p.lidar.rate_hz)),
                );
        }
        sim.insert_resource(cameras)
            .insert_resource(CostmapFrame::default())
            .add_systems(
                SimSystems::Sense,
                capture_costmap_frame.run_if(every(p.costmap_hz)),
            );
        let detects = config.assist.mode != BlendMode::User
            && config.assist.doorway_source == DoorwaySource::Detector;
        if detects {
            sim.insert_resource(DetectorFrame::default()).add_systems(
                SimSystems::Sense,
                capture_detector_frame
                    .run_if(every(config.rates.control_hz))
                    .after(capture_costmap_frame),
            );
        }
        Ok(())
    }
}

/// Sense: samples the six IR sensors by ray casts against the solids spanning their height.
pub fn sense_ir(
    physics: Res<Physics>,
    config: Res<SimConfig>,
    scene: Res<SceneRes>,
    clock: Res<SimClock>,
    faults: Res<SensorFaults>,
    mut rng: ResMut<IrRng>,
    chair: Single<(&ChairPose, &mut IrReadings), With<Chair>>,
) {
    let (pose, mut readings) = chair.into_inner();
    let p = &config.ir;
    let dropped = SensorFaults::in_window(&faults.ir_dropout, clock.time());
    let keep = |i: usize| scene.0.solids[i].spans_height(p.height);
    for (i, r) in readings.0.iter_mut().enumerate() {
        if dropped {
            *r = IrReading::Invalid;
            continue;
        }
        let (origin, dir) = p.ray(i, pose.0);
        let truth = physics.cast_ray(origin, dir, p.max_range * 1.2, &keep);
        *r = ir::measure(truth, p, &mut rng.0);
    }
}

/// Sense (scanner rate): one laser scan by ray casts against the solids spanning the scan
/// plane's height.
pub fn sense_lidar(
    physics: Res<Physics>,
    config: Res<SimConfig>,
    scene: Res<SceneRes>,
    mut rng: ResMut<LidarRng>,
    mut scan: ResMut<LidarScan>,
    chair: Single<&ChairPose, With<Chair>>,
) {
    let p = &config.perception.lidar;
    let pose = chair.0;
    let keep = |i: usize| scene.0.solids[i].spans_height(p.height);
    let n = p.beams as usize;
    scan.pose = pose;
    scan.readings.clear();
    scan.readings.extend((0..n).map(|i| {
        let (origin, dir) = p.ray(i, pose);
        let truth = physics.cast_ray(origin, dir, p.max_range * 1.2, &keep);
        lidar::measure(truth, p, &mut rng.0)
    }));
    scan.points = p.hit_points(&scan.readings, pose);
}

/// Sense (costmap rate): the decimated depth frame, unless the camera is dropped out.
pub fn capture_costmap_frame(
    cameras: Res<DepthCameras>,
    scene: Res<SceneRes>,
    clock: Res<SimClock>,
    faults: Res<SensorFaults>,
    mut rng: ResMut<DepthRng>,
    mut frame: ResMut<CostmapFrame>,
    chair: Single<&ChairPose, With<Chair>>,
) {
    let pose = chair.0;
    frame.pose = pose;
    frame.cloud = (!SensorFaults::in_window(&faults.depth_dropout, clock.time()))
        .then(|| depth::capture(&scene.0, pose, &cameras.costmap, &mut rng.0));
}

/// Sense (control rate): the full-resolution frame, on the ticks where the detector runs
/// ([`detector_due`]); during a dropout, a frame of invalid pixels. While a doorway is
/// tracked ([`DetectorParams::roi_min_detections`](crate::doorway::DetectorParams)
/// consistent detections in a row), only the columns of its region of interest are
/// rendered, and while it is out of the camera's view none is
/// ([`DetectorParams::skip_out_of_view`](crate::doorway::DetectorParams)); the noise stream
/// advances by one draw either way.
#[allow(clippy::too_many_arguments)]
pub fn capture_detector_frame(
    cameras: Res<DepthCameras>,
    scene: Res<SceneRes>,
    clock: Res<SimClock>,
    faults: Res<SensorFaults>,
    cmd: Res<UserCommand>,
    status: Res<AssistStatus>,
    track: Res<DoorwayTrack>,
    config: Res<AssistConfig>,
    mut rng: ResMut<DepthRng>,
    mut frame: ResMut<DetectorFrame>,
    chair: Single<&ChairPose, With<Chair>>,
) {
    let t = clock.time();
    if let Some(unread) = frame.cloud.take() {
        frame.spare = Some(unread);
    }
    if !detector_due(&cmd, &config, &status, &track, t) {
        return;
    }
    let camera = cameras.full.camera_model();
    let full = 0..camera.width;
    // Every pixel is written below: rendered, or a dropout outside the rendered columns;
    // where nothing is rendered, the reused frame is reset to dropouts.
    let mut cloud = frame
        .spare
        .take()
        .unwrap_or_else(|| PointCloud::dropout(&camera));
    let p = &config.detector;
    let tracker = &track.tracker;
    frame.columns = if SensorFaults::in_window(&faults.depth_dropout, t) {
        cloud.reset_to_dropout(&camera);
        full
    } else if p.skip_out_of_view
        && tracker
            .doorway()
            .is_some_and(|d| !in_camera_view(&cameras.full, chair.0, d.center))
    {
        // Nothing of the tracked doorway can be seen from here: no column is rendered or
        // read (the detector reports `NoColumnsRead`, the tracker a miss). The noise
        // stream takes its draw as a rendered frame would.
        rng.0.next_u64();
        cloud.reset_to_dropout(&camera);
        0..0
    } else {
        let roi = tracker
            .doorway()
            .filter(|_| {
                p.roi_enabled
                    && tracker.status() == TrackStatus::Tracking
                    && tracker.consecutive() >= p.roi_min_detections
            })
            .and_then(|d| crate::doorway::roi_columns(&camera, chair.0, &d, p));
        depth::capture_columns_into(
            &scene.0,
            chair.0,
            &cameras.full,
            &mut rng.0,
            &mut cloud,
            roi.unwrap_or(full),
        )
    };
    frame.cloud = Some(cloud);
}

/// Whether the detector could see a tracked doorway from a chair pose: both its jambs, each
/// with `margin` of the wall beside it (the wall the detector needs there), inside the depth
/// camera's horizontal field of view and range ([`in_camera_view`]). The assistance holds
/// the goal of a doorway it lost while this is false: a door whose centre is in view but
/// whose jambs are not (the chair 0.8 m before it, backing up out of a side door it met at
/// an angle) cannot be re-detected, and dropping its goal there left the chair without one
/// (issue 13: `corridor-19-0129`, `corridor-19-0209`, lost 15 s after the last detection,
/// during the second back-up).
pub(crate) fn doorway_in_camera_view(
    cam: &DepthCameraParams,
    pose: Pose2,
    doorway: &crate::doorway::Doorway,
    margin: f32,
) -> bool {
    let along = doorway.normal.normalize_or_zero().perp();
    let half = 0.5 * doorway.width + margin;
    [1.0, -1.0]
        .iter()
        .all(|s| in_camera_view(cam, pose, doorway.center + along * (s * half)))
}

/// Whether a world point is inside the depth camera's horizontal field of view and range
/// from a chair pose: the test by which the assistance holds a tracked doorway's goal while
/// it is out of view, and by which the detector's frame is skipped then (one test for both).
pub(crate) fn in_camera_view(cam: &DepthCameraParams, pose: Pose2, p: glam::Vec2) -> bool {
    let origin = pose.transform_point(glam::Vec2::new(cam.mount_x_m, cam.mount_y_m));
    let local = Pose2::new(origin.x, origin.y, pose.theta).inverse_transform_point(p);
    let bearing = local.y.atan2(local.x).abs();
    local.x > cam.min_range_m
        && local.length() < cam.max_range_m
        && bearing < (cam.hfov_deg * 0.5).to_radians()
}

#[cfg(test)]
mod tests {
    use glam::Vec2;

    use super::*;
    use crate::doorway::Doorway;

    #[test]
    fn a_doorway_is_in_view_only_with_both_jambs_and_the_wall_beside_them() {
        let cam = DepthCameraParams::default();
        let chair = Pose2::new(0.0, 0.0, 0.0);
        let ahead = |x: f32, y: f32| Doorway {
            center: Vec2::new(cam.mount_x_m + x, y),
            normal: Vec2::X,
            width: 0.9,
            confidence: 1.0,
        };
        // 3 m before the camera: whole.
        assert!(doorway_in_camera_view(&cam, chair, &ahead(3.0, 0.0), 0.05));
        // 0.85 m before it: the centre in view, the jambs outside the 57° view.
        let near = ahead(0.85, 0.0);
        assert!(in_camera_view(&cam, chair, near.center));
        assert!(!doorway_in_camera_view(&cam, chair, &near, 0.05));
        // 1.2 m before it the jambs are in view, but not the wall beside the left one when
        // the door is 0.25 m off the axis.
        assert!(doorway_in_camera_view(&cam, chair, &ahead(1.2, 0.0), 0.05));
        assert!(!doorway_in_camera_view(
            &cam,
            chair,
            &ahead(1.2, 0.25),
            0.05
        ));
        // Beside the chair, or beyond the range: no.
        assert!(!doorway_in_camera_view(
            &cam,
            chair,
            &ahead(-0.3, 2.0),
            0.05
        ));
        assert!(!doorway_in_camera_view(
            &cam,
            chair,
            &ahead(cam.max_range_m, 0.0),
            0.05
        ));
    }
}
