//! The perception plugin: the rolling occupancy grid, the inflated costmap and the
//! features d_l, d_f, d_r, fed by the sensing plugin's frames.
//!
//! Phase `Perceive`: [`integrate_ir`] (IR rate) → [`integrate_lidar`] (scanner rate, only
//! with the laser scanner fitted) → [`update_costmap`] (costmap rate: the
//! voxel-filtered [`CostmapFrame`] is fused, with its unfiltered points as the grid's
//! sub-cell detail; old evidence decays, the cells under the chair's footprint are
//! cleared, the costmap is re-inflated, like move_base's local costmap at 5 Hz) →
//! [`compute_features`] (control rate). Left out entirely when
//! [`PerceptionConfig::enabled`] is false.

use bevy_ecs::prelude::*;
use glam::{Vec2, Vec3};

use super::components::*;
use super::plugin::{SimBuilder, SimPlugin};
use super::sensing::{CostmapFrame, LidarScan};
use super::{SimConfig, SimError, SimSystems, every};
use crate::chair::ChairParams;
use crate::perception::costmap::{Costmap, CostmapParams};
use crate::perception::features::{self, FeatureParams};
use crate::perception::occupancy::{IrRay, OccupancyGrid, OccupancyParams};
use crate::sensors::depth::{self, DepthCameraParams};
use crate::sensors::ir::IrReading;
use crate::sensors::lidar::LidarParams;

/// Perception configuration.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PerceptionConfig {
    /// The depth camera at full resolution (the doorway detector's input).
    pub depth: DepthCameraParams,
    /// The costmap's depth frames are rendered at 1/`costmap_decimation` of the full
    /// resolution in each axis (the same field of view), like a driver's decimation filter.
    pub costmap_decimation: u32,
    /// Voxel size of the costmap's cloud, m (move_base feeds a voxel-filtered cloud).
    pub voxel: f32,
    /// Costmap update rate, Hz (move_base's local costmap: 5 Hz).
    pub costmap_hz: f32,
    /// Run the perception systems at all (off: physics and IR only, for pure teleoperation
    /// studies and benchmarks; assistance then refuses to start).
    pub enabled: bool,
    pub occupancy: OccupancyParams,
    pub costmap: CostmapParams,
    pub features: FeatureParams,
    /// A planar laser scanner feeding the grid (off by default and in both presets; BARN's
    /// Jackal carries one).
    pub lidar: LidarParams,
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        // Evidence decays slowly in the world: the Kinect cannot see closer than 0.8 m, so a
        // wall beside a chair that stops or turns in place is known only from memory and
        // the side IR sensors (move_base's obstacle layer keeps marks until rays clear them).
        let occupancy = OccupancyParams {
            decay_half_life: WORLD_DECAY_HALF_LIFE,
            ..OccupancyParams::default()
        };
        Self {
            depth: DepthCameraParams::default(),
            costmap_decimation: 4,
            voxel: 0.05,
            costmap_hz: 5.0,
            enabled: true,
            occupancy,
            costmap: CostmapParams::default(),
            features: FeatureParams::default(),
            lidar: LidarParams::default(),
        }
    }
}

/// Half-life of occupancy evidence in the simulated chair's grid, s.
pub const WORLD_DECAY_HALF_LIFE: f32 = 30.0;

/// The live perception state.
#[derive(Resource)]
pub struct Perception {
    pub grid: OccupancyGrid,
    pub costmap: Costmap,
    /// The latest decimated cloud fed to the grid (world frame).
    pub cloud: Vec<Vec3>,
    /// The same frame's points before the voxel filter (world frame), for the grid's
    /// sub-cell detail (empty when `occupancy.sub_cell_detail` is off).
    pub detail_cloud: Vec<Vec3>,
    pub config: PerceptionConfig,
}

impl Perception {
    /// The grid centred on `center` and its costmap, or why the configuration cannot run.
    pub fn new(
        config: PerceptionConfig,
        chair: &ChairParams,
        center: Vec2,
    ) -> Result<Self, SimError> {
        config
            .depth
            .validate()
            .map_err(|e| SimError::Config(e.to_string()))?;
        config.lidar.validate().map_err(SimError::Config)?;
        let grid = OccupancyGrid::new(config.occupancy, center)
            .map_err(|e| SimError::Config(e.to_string()))?;
        let mut costmap =
            Costmap::new(config.costmap, chair).map_err(|e| SimError::Config(e.to_string()))?;
        costmap.update(&grid);
        Ok(Self {
            grid,
            costmap,
            cloud: Vec::new(),
            detail_cloud: Vec::new(),
            config,
        })
    }
}

/// Adds the grid, the costmap and the features.
pub struct PerceptionPlugin {
    /// Where the grid is first centred (the chair's start).
    pub center: Vec2,
}

impl SimPlugin for PerceptionPlugin {
    fn build(self, sim: &mut SimBuilder) -> Result<(), SimError> {
        let config = sim.config();
        let (chair, p) = (config.chair, config.perception.clone());
        let (ir_hz, control_hz, costmap_hz) =
            (config.ir.rate_hz, config.rates.control_hz, p.costmap_hz);
        let lidar = p.lidar;
        let perception = Perception::new(p, &chair, self.center)?;
        sim.world_mut().init_resource::<MapFocus>();
        sim.insert_resource(perception).add_systems(
            SimSystems::Perceive,
            (
                integrate_ir.run_if(every(ir_hz)),
                update_costmap.run_if(every(costmap_hz)),
                compute_features.run_if(every(control_hz)),
            )
                .chain(),
        );
        if lidar.enabled && lidar.grid {
            sim.add_systems(
                SimSystems::Perceive,
                integrate_lidar
                    .run_if(every(lidar.rate_hz))
                    .after(integrate_ir)
                    .before(update_costmap),
            );
        }
        Ok(())
    }
}

/// Perceive (costmap rate): voxel-filter the sensing plugin's decimated frame, fuse it
/// into the rolling grid, let old evidence decay, and re-inflate the costmap.
pub fn update_costmap(
    mut perception: ResMut<Perception>,
    frame: Res<CostmapFrame>,
    config: Res<SimConfig>,
    focus: Res<MapFocus>,
) {
    let pose = frame.pose;
    let p = &mut *perception;
    let center = p.config.occupancy.window_center(pose.position(), focus.0);
    p.grid.recenter(center);
    // With a hold zone (`OccupancyParams::hold_radius_m`, off by default), what no sensor can
    // re-observe beside the chair is neither forgotten nor erased by rays passing over it.
    let hold = Some((pose.position(), p.config.occupancy.hold_radius_m));
    p.grid.decay_holding(1.0 / p.config.costmap_hz, hold);
    p.cloud.clear();
    if let Some(frame) = &frame.cloud {
        let points = depth::voxel_downsample(frame, p.config.voxel);
        p.cloud
            .extend(points.iter().filter(|q| q.is_finite()).map(|q| {
                let xy = pose.transform_point(Vec2::new(q.x, q.y));
                Vec3::new(xy.x, xy.y, q.z)
            }));
        let origin = pose.transform_point(Vec2::new(
            p.config.depth.mount_x_m,
            p.config.depth.mount_y_m,
        ));
        p.detail_cloud.clear();
        if p.config.occupancy.sub_cell_detail {
            let band = p.config.occupancy.obstacle_min_z..=p.config.occupancy.obstacle_max_z;
            p.detail_cloud.extend(
                frame
                    .valid_points()
                    .filter(|q| band.contains(&q.z))
                    .map(|q| {
                        let xy = pose.transform_point(Vec2::new(q.x, q.y));
                        Vec3::new(xy.x, xy.y, q.z)
                    }),
            );
        }
        let (cloud, detail) = (
            std::mem::take(&mut p.cloud),
            std::mem::take(&mut p.detail_cloud),
        );
        let origin = origin.extend(p.config.depth.mount_z_m);
        let occupancy = &p.config.occupancy;
        let stretches = (occupancy.mark_too_near || occupancy.reaffirm_too_near)
            .then(|| too_near_stretches(frame, pose, occupancy));
        // What the "too near" rays met is reaffirmed before this frame's rays clear.
        if let Some(stretches) = &stretches {
            p.grid.reaffirm_too_near(stretches);
        }
        p.grid.integrate_depth_from(origin, &cloud, &detail, hold);
        (p.cloud, p.detail_cloud) = (cloud, detail);
        if let Some(stretches) = &stretches {
            p.grid.integrate_too_near(stretches);
        }
    }
    p.grid.clear_footprint(pose, config.chair.half_extents());
    p.costmap.update(&p.grid);
}

/// The "too near" rays of a frame taken at `pose`, as world-frame stretches from the
/// camera to each ray's point at the minimum range, for
/// [`crate::perception::OccupancyGrid::integrate_too_near`]: per image column, the one
/// that stays inside the obstacle band and reaches farthest over the floor (the column's
/// rays share an azimuth, so it covers the cells the others would).
fn too_near_stretches(
    frame: &crate::pointcloud::PointCloud,
    pose: crate::geom::Pose2,
    occupancy: &crate::perception::OccupancyParams,
) -> Vec<(Vec3, Vec3)> {
    let cam = &frame.camera;
    let band = occupancy.obstacle_min_z..=occupancy.obstacle_max_z;
    let mut out = Vec::new();
    for u in 0..frame.width {
        let mut best: Option<(f32, Vec3)> = None;
        for v in 0..frame.height {
            if frame.status[frame.index(u, v)] != crate::pointcloud::PixelStatus::TooNear {
                continue;
            }
            let end = cam.origin + cam.ray(u, v) * cam.min_range;
            if !(band.contains(&end.z) && band.contains(&cam.origin.z)) {
                continue;
            }
            let reach = end.truncate().distance_squared(cam.origin.truncate());
            if best.is_none_or(|(r, _)| reach > r) {
                best = Some((reach, end));
            }
        }
        if let Some((_, end)) = best {
            let world = |q: Vec3| pose.transform_point(q.truncate()).extend(q.z);
            out.push((world(cam.origin), world(end)));
        }
    }
    out
}

/// Perceive (IR rate): fuse the IR readings into the grid. Lost samples are skipped; a
/// "too near" reading marks an obstacle at the minimum range and clears nothing.
pub fn integrate_ir(
    mut perception: ResMut<Perception>,
    config: Res<SimConfig>,
    chair: Single<(&ChairPose, &IrReadings), With<Chair>>,
) {
    let (pose, readings) = *chair;
    let p = &config.ir;
    let rays: Vec<IrRay> = readings
        .0
        .iter()
        .enumerate()
        .filter_map(|(i, r)| {
            let (origin, direction) = p.ray(i, pose.0);
            beam_ray(origin, direction, r, p.min_range, p.max_range)
        })
        .collect();
    perception.grid.integrate_ir_at(&rays, p.height);
}

/// The grid's ray of one range beam's reading (IR or laser); `None` for a lost reading.
fn beam_ray(
    mut origin: Vec2,
    direction: Vec2,
    reading: &IrReading,
    min_range: f32,
    max_range: f32,
) -> Option<IrRay> {
    let range = match reading {
        IrReading::Range(x) => Some(*x),
        // Something is nearer than the minimum range, somewhere on the beam's first
        // `min_range`: marked at the minimum range, and nothing before it is cleared (the
        // beam starts there, with range 0). Clearing up to the minimum range erased the face
        // of a jamb 2 cm beside the chair, which the guard and the planner then took for
        // free space (issue 13).
        IrReading::TooNear => {
            origin += direction * min_range;
            Some(0.0)
        }
        IrReading::NoReturn => None,
        IrReading::Invalid => return None,
    };
    Some(IrRay {
        origin,
        direction,
        range,
        max_range,
    })
}

/// Perceive (scanner rate, with [`LidarParams::enabled`]): fuse the laser scan into the grid
/// as the IR beams are fused (a hit marks its cell at the scan's height; "too near" marks
/// the minimum range), clearing what the beams pass only with [`LidarParams::clearing`].
pub fn integrate_lidar(mut perception: ResMut<Perception>, scan: Res<LidarScan>) {
    let p = perception.config.lidar;
    let rays: Vec<IrRay> = scan
        .readings
        .iter()
        .enumerate()
        .filter_map(|(i, r)| {
            let (origin, direction) = p.ray(i, scan.pose);
            beam_ray(origin, direction, r, p.min_range, p.max_range)
        })
        .collect();
    if p.clearing {
        perception.grid.integrate_ir_at(&rays, p.height);
    } else {
        perception.grid.mark_ir_hits_at(&rays, p.height);
    }
}

/// Perceive (control rate): the features d_l, d_f, d_r.
pub fn compute_features(
    perception: Res<Perception>,
    config: Res<SimConfig>,
    mut features: ResMut<SensedFeatures>,
    chair: Single<&ChairPose, With<Chair>>,
) {
    features.0 = features::compute(
        &perception.grid,
        chair.0,
        &config.chair,
        &perception.config.features,
    );
}
