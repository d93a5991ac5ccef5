//! What one frame shows: a [`FrameInput`] snapshot copied out of a running simulation (or
//! built from a scene and a pose alone). Pure data, no GPU: the renderers only read it.

use std::sync::Arc;

use glam::Vec2;

use crate::chair::{ChairParams, Twist};
use crate::geom::Pose2;
use crate::input::UserCommand;
use crate::perception::grid::GridGeometry;
use crate::perception::occupancy::CellState;
use crate::scene::Scene;
use crate::sensors::ir::IrReading;
use crate::sim::{AssistState, Sim};

/// One IR ray as drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IrRaySample {
    /// The sensor's position, world frame, m.
    pub origin: Vec2,
    /// The ray's unit direction, world frame.
    pub direction: Vec2,
    /// What the sensor read.
    pub reading: IrReading,
    /// The sensor's maximum range, m (a miss is drawn this long).
    pub max_range: f32,
}

/// The occupancy grid's cells as drawn.
#[derive(Debug, Clone)]
pub struct GridLayer {
    /// The grid's placement and resolution.
    pub geometry: GridGeometry,
    /// Row by row from the southern row (the grid's index order).
    pub cells: Vec<CellState>,
}

/// The costmap's cells as drawn.
#[derive(Debug, Clone)]
pub struct CostLayer {
    /// The costmap's placement and resolution.
    pub geometry: GridGeometry,
    /// Cell costs (Nav2 scale), in the grid's index order.
    pub costs: Vec<u8>,
}

/// The HUD's values.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Hud {
    /// The blender (`variance`, `distance`, `user`, `planner`).
    pub mode: String,
    /// What assistance is doing.
    pub assist: String,
    /// The user's share of control, β ∈ [0, 1].
    pub beta: f32,
    /// The selected σ_t (∞ when the user drives alone).
    pub sigma_t: f32,
    /// The executed speeds.
    pub velocity: Twist,
    /// Simulation time, s.
    pub time: f32,
    /// A demonstration is being recorded.
    pub recording: bool,
    /// Rows recorded so far.
    pub recorded_rows: usize,
    /// Extra status lines (input device, prompts), shown under the values.
    pub lines: Vec<String>,
}

/// Everything one frame shows, copied out of the world.
#[derive(Debug, Clone)]
pub struct FrameInput {
    /// The scene.
    pub scene: Arc<Scene>,
    /// The chair's footprint and limits.
    pub chair: ChairParams,
    /// The chair's pose.
    pub pose: Pose2,
    /// The IR rays.
    pub ir: Vec<IrRaySample>,
    /// Depth points projected to the floor, world frame.
    pub cloud: Vec<Vec2>,
    /// The occupancy grid, when sensed.
    pub grid: Option<GridLayer>,
    /// The costmap, when sensed.
    pub costmap: Option<CostLayer>,
    /// The assistance goal, when there is one.
    pub goal: Option<Pose2>,
    /// The user's command, when there is an input source to show.
    pub user: Option<UserCommand>,
    /// The blended drive command.
    pub drive: Option<Twist>,
    /// (σ_l, σ_r) while the variance blender runs; `None` hides the wedge.
    pub sigma: Option<(f32, f32)>,
    /// The blender's σ multiplier (the paper's 3): the wedge is m·σ wide.
    pub sigma_multiplier: f32,
    /// The planner's command while assistance runs; `None` hides its ray.
    pub planner: Option<Twist>,
    /// The HUD's values.
    pub hud: Hud,
}

impl FrameInput {
    /// A frame of a scene with the chair at `pose` and nothing sensed.
    pub fn from_scene(scene: Arc<Scene>, chair: ChairParams, pose: Pose2) -> Self {
        Self {
            scene,
            chair,
            pose,
            ir: Vec::new(),
            cloud: Vec::new(),
            grid: None,
            costmap: None,
            goal: None,
            user: None,
            drive: None,
            sigma: None,
            sigma_multiplier: 1.0,
            planner: None,
            hud: Hud {
                mode: "none".into(),
                assist: "off".into(),
                beta: 1.0,
                sigma_t: f32::INFINITY,
                ..Hud::default()
            },
        }
    }

    /// A frame of a running simulation (reads only).
    pub fn from_sim(sim: &Sim) -> Self {
        let config = sim.config();
        let pose = sim.pose();
        let mut f = Self::from_scene(sim.scene(), config.chair, pose);
        f.ir = sim
            .ir_readings()
            .into_iter()
            .enumerate()
            .filter(|(i, _)| *i < config.ir.mounts.len())
            .map(|(i, reading)| {
                let (origin, direction) = config.ir.ray(i, pose);
                IrRaySample {
                    origin,
                    direction,
                    reading,
                    max_range: config.ir.max_range,
                }
            })
            .collect();
        if let Some(p) = sim.perception() {
            f.cloud = p.cloud.iter().map(|q| Vec2::new(q.x, q.y)).collect();
            f.grid = Some(GridLayer {
                geometry: *p.grid.geometry(),
                cells: p.grid.cells().map(|(_, s, _)| s).collect(),
            });
            f.costmap = Some(CostLayer {
                geometry: *p.costmap.geometry(),
                costs: p.costmap.costs().to_vec(),
            });
        }
        let a = sim.assistance();
        f.goal = a.goal;
        f.user = Some(sim.user_command());
        f.drive = Some(sim.drive_command());
        let variance = matches!(
            a.config.mode,
            crate::blend::BlendMode::Variance | crate::blend::BlendMode::Constant
        );
        f.sigma = (variance && a.state == AssistState::Active).then_some(a.sigma);
        f.sigma_multiplier = a.config.blend.sigma_multiplier;
        f.planner = a
            .plan
            .filter(|_| a.state == AssistState::Active)
            .map(|p| Twist::new(p.v, p.omega));
        let rec = sim.recording();
        f.hud = Hud {
            mode: a.config.mode.name().into(),
            assist: assist_name(a.state).into(),
            beta: a.blend.beta,
            sigma_t: a.blend.sigma_t,
            velocity: sim.velocity(),
            time: sim.time(),
            recording: rec.is_some(),
            recorded_rows: rec.unwrap_or(0),
            lines: Vec::new(),
        };
        f
    }
}

/// The HUD's word for an assistance state.
pub fn assist_name(s: AssistState) -> &'static str {
    match s {
        AssistState::Off => "off",
        AssistState::NoDoorway => "no doorway",
        AssistState::Looking => "looking around",
        AssistState::Active => "active",
        AssistState::Reached => "reached",
        AssistState::Stuck => "stuck",
    }
}
