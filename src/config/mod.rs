//! The parameters file: one RON file for every parameter group of a run, the way Nav2 users
//! keep one parameters file per stack.
//!
//! [`Config`] has one section per concern — rates, chair, IR sensors, contact measurement,
//! perception (depth camera and its noise, occupancy grid, costmap, features), assistance
//! (blender, planner, doorway detector and tracker, safety guard) and the human-like user
//! models. Every section and every field is optional: what a file leaves out keeps the
//! built-in value, *the same value a run without a file uses* (see [`Config::parse`]: a file
//! is a patch over the defaults, at any depth, so `assist: (tracker: (gate_distance_m: 0.5))`
//! changes that one field and keeps the run's 15 s loss timeout).
//!
//! `blendchair config defaults` writes the complete file with each field's documentation
//! (its unit and, where there is one, the paper's value) as comments ([`defaults_text`],
//! drawn from the doc comments by the schema in [`annotate`]); `--config FILE` on `run`,
//! `render`, `drive`, `detect`, `inspect` and `teach` applies a file, and a command-line flag
//! given explicitly overrides the file.
//!
//! # Validation
//! A file is checked like a scene ([`Config::load`]): a RON syntax error, an unknown field
//! or a value of the wrong type is an [`InputError`] naming the file and the line and column;
//! a value out of range or an inconsistent combination (a control rate above the physics
//! rate, an occupancy window smaller than the chair) names the file and the field
//! (`assist.planner.max_speed`) with the expected range. The command exits with code 2.

mod annotate;
pub mod provenance;
pub mod robot;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::assist::guard::GuardParams;
use crate::assist::look::LookParams;
use crate::assist::monitor::MonitorParams;
use crate::assist::progress::StuckParams;
use crate::blend::BlendParams;
use crate::chair::ChairParams;
use crate::doorway::detector::DetectorParams;
use crate::doorway::goal::TrackerParams;
use crate::error::InputError;
use crate::input::gamepad::StickParams;
use crate::input::keyboard::KeyboardParams;
use crate::input::live::LiveParams;
use crate::input::models::HumanParams;
use crate::planner::PlannerParams;
use crate::sensors::ir::IrParams;
use crate::sim::{AssistConfig, PerceptionConfig, Rates, SimConfig};
use crate::teach::TeacherParams;

pub use annotate::{annotated_text, defaults_text};

/// Every parameter of a run, by concern. `Default` is the built-in configuration (what a run
/// without `--config` uses).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// The tick (physics and actuation) and the control rate (input, planner, blending).
    pub rates: Rates,
    /// The chair: footprint, height, speed and acceleration limits.
    pub chair: ChairParams,
    /// The six side IR range sensors (paper Fig. 3b): mounts, range, noise, dropouts.
    pub ir: IrParams,
    /// How contacts and clearance are measured.
    pub contact: ContactParams,
    /// The depth camera (and its noise), the occupancy grid, the costmap and the sensor
    /// features d_l, d_f, d_r.
    pub perception: PerceptionConfig,
    /// Blending, the local planner, the doorway detector and tracker, the safety guard.
    pub assist: AssistParams,
    /// The human-like user models of `run --user` and the evaluation (cooperative, tremor,
    /// inattentive, stress).
    pub users: HumanParams,
    /// Live driving (`drive`): input staleness, keyboard speeds, the gamepad stick.
    pub live: LiveSection,
    /// The scripted teacher of `teach`: speeds, per-side amplitudes, the safety rollout.
    pub teacher: TeacherParams,
    /// The evaluation's episodes (`evaluate`): time limit, the authority's disagreement
    /// threshold.
    pub evaluation: EpisodeParams,
}

/// Live driving's input parameters (`drive`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct LiveSection {
    /// When live input counts as stale (the chair stops) and as moving.
    pub input: LiveParams,
    /// Keyboard driving speeds.
    pub keyboard: KeyboardParams,
    /// The gamepad stick's shaping; `None`: dead zone 0.12, exponent 2 and full deflection at
    /// the chair's speed limits (`StickParams::for_chair`).
    pub stick: Option<StickParams>,
}

/// An evaluation episode's limits and metric definitions (`evaluate`; re-exported as
/// `eval::EpisodeParams`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct EpisodeParams {
    /// Longest an episode may run, s (`evaluate --timeout` overrides it).
    pub timeout: f32,
    /// The user "disagrees" with the planner when |ω_H − ω_P| exceeds this, rad/s; only
    /// those control ticks count toward authority.
    pub disagreement: f32,
}

impl Default for EpisodeParams {
    fn default() -> Self {
        Self {
            timeout: 40.0,
            disagreement: 0.1,
        }
    }
}

/// How contacts and clearance are measured (the physics' measurement settings).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ContactParams {
    /// Contact points closer than this count as touching, m.
    pub contact_tolerance: f32,
    /// Clearance is measured exactly up to this distance, m (beyond: reported as this).
    pub clearance_horizon: f32,
}

impl Default for ContactParams {
    fn default() -> Self {
        let s = SimConfig::default();
        Self {
            contact_tolerance: s.contact_tolerance,
            clearance_horizon: s.clearance_horizon,
        }
    }
}

/// The parameters of assistance (which blender runs, the model and the doorway source are
/// the command line's `--blend`, `--model` and `--doorway`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct AssistParams {
    /// The blenders: σ multiplier (the paper's 3σ), distance gain, constant σ, features.
    pub blend: BlendParams,
    /// The local planner (move_base-style DWA over a Dijkstra field).
    pub planner: PlannerParams,
    /// The doorway detector on the depth cloud (walls, gaps of door width, door volume).
    pub detector: DetectorParams,
    /// Doorway tracking while assistance runs and the goal past the doorway (paper: 1 m).
    pub tracker: TrackerParams,
    /// Whether the safety guard (not in the paper) checks blended commands.
    pub guard: bool,
    /// The guard's rollout.
    pub guard_params: GuardParams,
    /// The bounded look-around when no doorway is in view at the request.
    pub look: LookParams,
    /// Whether the collision monitor (not in the paper) checks every executed command while
    /// assistance is requested.
    pub monitor: bool,
    /// The monitor's projection.
    pub monitor_params: MonitorParams,
    /// When active assistance without progress is stuck (the chair stops).
    pub stuck: StuckParams,
}

impl Default for AssistParams {
    fn default() -> Self {
        Self::of(&AssistConfig::default())
    }
}

impl AssistParams {
    /// The parameters of an assistance configuration.
    pub fn of(a: &AssistConfig) -> Self {
        Self {
            blend: a.blend,
            planner: a.planner,
            detector: a.detector,
            tracker: a.tracker,
            guard: a.guard,
            guard_params: a.guard_params,
            look: a.look,
            monitor: a.monitor,
            monitor_params: a.monitor_params,
            stuck: a.stuck,
        }
    }

    /// Sets these parameters on an assistance configuration (its mode, model and doorway
    /// source are kept).
    pub fn apply(&self, a: &mut AssistConfig) {
        a.blend = self.blend;
        a.planner = self.planner;
        a.detector = self.detector;
        a.tracker = self.tracker;
        a.guard = self.guard;
        a.guard_params = self.guard_params;
        a.look = self.look;
        a.monitor = self.monitor;
        a.monitor_params = self.monitor_params;
        a.stuck = self.stuck;
    }
}

impl Default for Config {
    fn default() -> Self {
        Self::of(&SimConfig::default(), &HumanParams::default())
    }
}

impl Config {
    /// The parameters of a simulation configuration and the user models'.
    pub fn of(s: &SimConfig, users: &HumanParams) -> Self {
        Self {
            rates: s.rates,
            chair: s.chair,
            ir: s.ir.clone(),
            contact: ContactParams {
                contact_tolerance: s.contact_tolerance,
                clearance_horizon: s.clearance_horizon,
            },
            perception: s.perception.clone(),
            assist: AssistParams::of(&s.assist),
            users: *users,
            live: LiveSection::default(),
            teacher: TeacherParams::default(),
            evaluation: EpisodeParams::default(),
        }
    }

    /// Sets these parameters on a simulation configuration; what is not a parameter (seed,
    /// start, log, blender, model, doorway source) is kept.
    pub fn apply(&self, s: &mut SimConfig) {
        s.rates = self.rates;
        s.chair = self.chair;
        s.ir = self.ir.clone();
        s.contact_tolerance = self.contact.contact_tolerance;
        s.clearance_horizon = self.contact.clearance_horizon;
        s.perception = self.perception.clone();
        self.assist.apply(&mut s.assist);
    }

    /// The simulation configuration of these parameters (defaults for everything else).
    pub fn sim_config(&self) -> SimConfig {
        let mut s = SimConfig::default();
        self.apply(&mut s);
        s
    }

    /// The user models' parameters for a run of this configuration.
    pub fn human_params(&self) -> HumanParams {
        self.users.with_run(&self.chair, self.rates.control_hz)
    }

    /// Reads, parses and validates a configuration file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, InputError> {
        Self::load_over(path, &Config::default())
    }

    /// Reads a configuration file laid over `base` (a robot preset, [`robot::Robot`])
    /// instead of the defaults.
    pub fn load_over(path: impl AsRef<Path>, base: &Config) -> Result<Self, InputError> {
        let path = path.as_ref();
        let text = crate::error::read_text(path, "configuration")?;
        Self::parse_over(&text, path, base)
    }

    /// Parses and validates configuration text; `path` is used in error messages.
    ///
    /// The text is read twice. First as a [`Config`] on its own, for the errors a person
    /// needs located (syntax, unknown fields, wrong types: line and column). Then as a
    /// patch: the file's tree is laid over the defaults' at every depth, so a section that
    /// names one field keeps every other field's built-in value — serde's own `default`
    /// would take the *section type's* default instead, which differs from the run's where
    /// the simulation overrides one (the tracker's loss timeout, the world's occupancy
    /// decay).
    pub fn parse(text: &str, path: impl AsRef<Path>) -> Result<Self, InputError> {
        Self::parse_over(text, path, &Config::default())
    }

    /// [`Config::parse`] with the file laid over `base` instead of the defaults.
    pub fn parse_over(
        text: &str,
        path: impl AsRef<Path>,
        base: &Config,
    ) -> Result<Self, InputError> {
        let path = path.as_ref();
        let located = |e: ron::error::SpannedError| {
            InputError::at(
                path,
                format!("line {}, column {}", e.position.line, e.position.col),
                format!(
                    "{} (`blendchair config defaults` writes every field with its documentation)",
                    e.code
                ),
            )
        };
        ron::from_str::<Config>(text).map_err(located)?;
        let given: ron::Value = ron::from_str(text).map_err(located)?;
        let mut tree = serde_json::to_value(base).map_err(|e| {
            InputError::new(path, format!("cannot lay the file over the defaults: {e}"))
        })?;
        let patch = serde_json::to_value(&given)
            .map_err(|e| InputError::new(path, format!("cannot read the file as a tree: {e}")))?;
        merge(&mut tree, patch);
        let config: Config = serde_json::from_value(tree)
            .map_err(|e| InputError::new(path, format!("cannot apply the file: {e}")))?;
        config
            .validate()
            .map_err(|(field, message)| InputError::at(path, field, message))?;
        Ok(config)
    }

    /// This configuration with one field set from text, as `evaluate --sweep PATH=V1,V2,…`
    /// does: `path` is a field path (`assist.blend.sigma_multiplier`) naming a number, a
    /// boolean or an option of a number (`none` clears it); the result is validated. The
    /// error is (what, expected), for the caller to place.
    pub fn with_value(&self, path: &str, value: &str) -> Result<Self, (String, String)> {
        let mut tree = serde_json::to_value(self).map_err(|e| (path.to_string(), e.to_string()))?;
        let mut slot = &mut tree;
        for (i, key) in path.split('.').enumerate() {
            let fields = slot.as_object_mut().ok_or_else(|| {
                (
                    path.to_string(),
                    format!(
                        "`{}` is a value, not a section",
                        path.split('.').take(i).collect::<Vec<_>>().join(".")
                    ),
                )
            })?;
            let known: Vec<String> = fields.keys().cloned().collect();
            slot = fields.get_mut(key).ok_or_else(|| {
                (
                    path.to_string(),
                    format!(
                        "no field `{key}` here; expected one of: {}",
                        known.join(", ")
                    ),
                )
            })?;
        }
        let v = value.trim();
        let new = match &*slot {
            serde_json::Value::Object(_) | serde_json::Value::Array(_) => {
                return Err((
                    path.to_string(),
                    "names a section or a list; a sweep sets a single number or boolean".into(),
                ));
            }
            serde_json::Value::Bool(_) => match v {
                "true" => serde_json::Value::Bool(true),
                "false" => serde_json::Value::Bool(false),
                _ => {
                    return Err((
                        path.to_string(),
                        format!("expected true or false, got `{v}`"),
                    ));
                }
            },
            // A number, or an option of one that is `None` now.
            _ if v.eq_ignore_ascii_case("none") => serde_json::Value::Null,
            n if n.is_u64() || n.is_i64() => match v.parse::<i64>() {
                Ok(i) => serde_json::json!(i),
                _ => {
                    return Err((
                        path.to_string(),
                        format!("expected a whole number, got `{v}`"),
                    ));
                }
            },
            _ => match v.parse::<f64>() {
                Ok(x) if x.is_finite() => serde_json::json!(x),
                _ => {
                    return Err((
                        path.to_string(),
                        format!("expected a finite number, got `{v}`"),
                    ));
                }
            },
        };
        *slot = new;
        let config: Config = serde_json::from_value(tree)
            .map_err(|e| (path.to_string(), format!("`{v}` does not fit: {e}")))?;
        config.validate()?;
        Ok(config)
    }

    /// Checks every value and the combinations that cannot run; the error is (field path,
    /// what was expected).
    pub fn validate(&self) -> Result<(), (String, String)> {
        let at = |section: &str| {
            let section = section.to_string();
            move |m: String| (section.clone(), m)
        };
        let r = self.rates;
        positive(
            "rates",
            &[("physics_hz", r.physics_hz), ("control_hz", r.control_hz)],
        )?;
        if r.control_hz > r.physics_hz {
            return Err((
                "rates.control_hz".into(),
                format!(
                    "must be at most rates.physics_hz ({} Hz): the controller runs on the tick, got {}",
                    r.physics_hz, r.control_hz
                ),
            ));
        }
        if r.physics_hz > MAX_PHYSICS_HZ {
            return Err((
                "rates.physics_hz".into(),
                format!("must be at most {MAX_PHYSICS_HZ} Hz, got {}", r.physics_hz),
            ));
        }
        self.chair.validate().map_err(at("chair"))?;
        self.ir.validate().map_err(at("ir"))?;
        let c = self.contact;
        if !(c.contact_tolerance.is_finite()
            && c.contact_tolerance >= 0.0
            && c.contact_tolerance < 0.1)
        {
            return Err((
                "contact.contact_tolerance".into(),
                format!("must be in [0, 0.1) m, got {}", c.contact_tolerance),
            ));
        }
        if !(c.clearance_horizon.is_finite()
            && c.clearance_horizon > 0.0
            && c.clearance_horizon <= 100.0)
        {
            return Err((
                "contact.clearance_horizon".into(),
                format!("must be in (0, 100] m, got {}", c.clearance_horizon),
            ));
        }
        let p = &self.perception;
        let named =
            |section: &str, e: InputError| (format!("{section}.{}", field_of(&e.place)), e.message);
        p.depth
            .validate()
            .map_err(|e| named("perception.depth", e))?;
        p.occupancy
            .validate()
            .map_err(|e| named("perception.occupancy", e))?;
        p.costmap
            .validate()
            .map_err(|e| named("perception.costmap", e))?;
        p.lidar.validate().map_err(at("perception.lidar"))?;
        if p.costmap_decimation == 0 || p.costmap_decimation > p.depth.width.min(p.depth.height) {
            return Err((
                "perception.costmap_decimation".into(),
                format!(
                    "must be between 1 and the camera's smaller side ({} pixels), got {}",
                    p.depth.width.min(p.depth.height),
                    p.costmap_decimation
                ),
            ));
        }
        positive(
            "perception",
            &[("voxel", p.voxel), ("costmap_hz", p.costmap_hz)],
        )?;
        // The rolling window must hold the chair with room to plan around it: at least the
        // footprint's diagonal on each side of the centre.
        let diagonal = self.chair.half_extents().length() * 2.0;
        if p.occupancy.size < 2.0 * diagonal {
            return Err((
                "perception.occupancy.size".into(),
                format!(
                    "the window ({} m) must be at least twice the chair's diagonal ({diagonal:.2} m) to hold the chair and the space around it",
                    p.occupancy.size
                ),
            ));
        }
        let a = &self.assist;
        a.blend.validate().map_err(|e| {
            (
                format!(
                    "assist.blend.{}",
                    e.parameter.trim_start_matches("BlendParams::")
                ),
                e.message,
            )
        })?;
        a.planner
            .validate()
            .map_err(|e| named("assist.planner", e))?;
        a.detector
            .validate()
            .map_err(|e| named("assist.detector", e))?;
        validate_tracker(&a.tracker)?;
        let g = a.guard_params;
        if !(g.horizon_s.is_finite() && g.horizon_s > 0.0 && g.horizon_s <= 10.0) {
            return Err((
                "assist.guard_params.horizon_s".into(),
                format!("must be in (0, 10] s, got {}", g.horizon_s),
            ));
        }
        if !(g.step_s.is_finite() && g.step_s > 0.0 && g.step_s <= g.horizon_s) {
            return Err((
                "assist.guard_params.step_s".into(),
                format!(
                    "must be in (0, horizon_s = {}] s, got {}",
                    g.horizon_s, g.step_s
                ),
            ));
        }
        non_negative(
            "assist.guard_params",
            &[("padding_m", g.padding_m), ("jamb_depth_m", g.jamb_depth_m)],
        )?;
        positive(
            "assist.guard_params",
            &[("jamb_spacing_m", g.jamb_spacing_m)],
        )?;
        validate_look(&a.look)?;
        validate_monitor(&a.monitor_params, &a.stuck)?;
        self.users
            .validate()
            .map_err(|(f, m)| (format!("users.{f}"), m))?;
        self.teacher.validate().map_err(|e| {
            let field = e.parameter.rsplit("::").next().unwrap_or(&e.parameter);
            (format!("teacher.{field}"), e.message)
        })?;
        let e = self.evaluation;
        if !(e.timeout.is_finite() && e.timeout > 0.0 && e.timeout <= crate::sim::MAX_SIM_SECONDS) {
            return Err((
                "evaluation.timeout".into(),
                format!(
                    "must be in (0, {}] s, got {}",
                    crate::sim::MAX_SIM_SECONDS,
                    e.timeout
                ),
            ));
        }
        if !(e.disagreement.is_finite() && e.disagreement >= 0.0) {
            return Err((
                "evaluation.disagreement".into(),
                format!(
                    "must be zero or a positive rate in rad/s, got {}",
                    e.disagreement
                ),
            ));
        }
        self.validate_live()
    }

    fn validate_live(&self) -> Result<(), (String, String)> {
        let l = &self.live;
        non_negative("live.input", &[("moving_epsilon", l.input.moving_epsilon)])?;
        positive("live.input", &[("stale_after_s", l.input.stale_after_s)])?;
        let k = l.keyboard;
        non_negative(
            "live.keyboard",
            &[
                ("forward_speed", k.forward_speed),
                ("reverse_speed", k.reverse_speed),
                ("turn_rate", k.turn_rate),
            ],
        )?;
        if let Some(s) = &l.stick {
            non_negative(
                "live.stick",
                &[
                    ("max_forward_speed", s.max_forward_speed),
                    ("max_reverse_speed", s.max_reverse_speed),
                    ("max_angular_speed", s.max_angular_speed),
                ],
            )?;
            positive("live.stick", &[("exponent", s.exponent)])?;
            if !(s.dead_zone >= 0.0 && s.dead_zone < 1.0) {
                return Err((
                    "live.stick.dead_zone".into(),
                    format!("must be in [0, 1) of full deflection, got {}", s.dead_zone),
                ));
            }
        }
        Ok(())
    }
}

/// One field that differs between two configurations.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// The field's path, e.g. `assist.blend.sigma_multiplier` (`ir.mounts` for a list).
    pub field: String,
    /// Its value in the first configuration (RON-like text).
    pub a: String,
    /// Its value in the second.
    pub b: String,
}

/// The fields whose values differ between `a` and `b`, sorted by field path (lists compare
/// whole).
pub fn differences(a: &Config, b: &Config) -> Vec<Difference> {
    let (Ok(ta), Ok(tb)) = (serde_json::to_value(a), serde_json::to_value(b)) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    diff_values("", &ta, &tb, &mut out);
    out
}

fn diff_values(
    path: &str,
    a: &serde_json::Value,
    b: &serde_json::Value,
    out: &mut Vec<Difference>,
) {
    match (a, b) {
        (serde_json::Value::Object(ma), serde_json::Value::Object(mb)) => {
            for (k, va) in ma {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                match mb.get(k) {
                    Some(vb) => diff_values(&p, va, vb, out),
                    None => out.push(Difference {
                        field: p,
                        a: text(va),
                        b: "(none)".into(),
                    }),
                }
            }
        }
        _ if a != b => out.push(Difference {
            field: path.to_string(),
            a: text(a),
            b: text(b),
        }),
        _ => {}
    }
}

/// A value as a person reads it: the parameters are f32, so a number that is an f32 is
/// written as the shortest f32 text (`0.1`, not `0.10000000149011612`).
fn text(v: &serde_json::Value) -> String {
    match v.as_f64() {
        Some(x) if v.is_f64() && f64::from(x as f32) == x => format!("{:?}", x as f32),
        _ => v.to_string(),
    }
}

/// The field a section's validator names in its error's place (`planner.max_speed`,
/// ``depth camera `width` ``): the back-quoted name, or what follows the last dot.
fn field_of(place: &str) -> &str {
    let mut quoted = place.split('`');
    match (quoted.next(), quoted.next()) {
        (Some(_), Some(name)) => name,
        _ => place.rsplit('.').next().unwrap_or(place),
    }
}

/// The highest physics rate a configuration may set, Hz (ten times the default 100 Hz; above
/// it an episode's ticks outgrow any campaign).
pub const MAX_PHYSICS_HZ: f32 = 1000.0;

fn validate_monitor(m: &MonitorParams, s: &StuckParams) -> Result<(), (String, String)> {
    positive(
        "assist",
        &[
            ("monitor_params.horizon_s", m.horizon_s),
            ("monitor_params.step_s", m.step_s),
            ("monitor_params.jamb_spacing_m", m.jamb_spacing_m),
            ("stuck.after_s", s.after_s),
            ("stuck.backup_after_s", s.backup_after_s),
            ("stuck.backup_speed", s.backup_speed),
            ("stuck.backup_min_m", s.backup_min_m),
        ],
    )?;
    if m.step_s > m.horizon_s || m.stop_within_s > m.horizon_s {
        return Err((
            "assist.monitor_params".into(),
            format!(
                "needs step_s and stop_within_s at most horizon_s ({} s), got {} and {}",
                m.horizon_s, m.step_s, m.stop_within_s
            ),
        ));
    }
    non_negative(
        "assist",
        &[
            ("monitor_params.stop_within_s", m.stop_within_s),
            ("monitor_params.ir_padding_m", m.ir_padding_m),
            ("monitor_params.ir_wall_half_m", m.ir_wall_half_m),
            (
                "monitor_params.ir_join_max_angle_deg",
                m.ir_join_max_angle_deg,
            ),
            ("monitor_params.ir_join_tolerance_m", m.ir_join_tolerance_m),
            ("monitor_params.scan_padding_m", m.scan_padding_m),
            ("monitor_params.jamb_depth_m", m.jamb_depth_m),
            ("stuck.min_progress_m", s.min_progress_m),
            ("stuck.forward_point_m", s.forward_point_m),
            ("stuck.final_approach_m", s.final_approach_m),
            ("stuck.heading_weight_m", s.heading_weight_m),
            ("stuck.backup_distance_m", s.backup_distance_m),
            (
                "stuck.doorway_backup_distance_m",
                s.doorway_backup_distance_m,
            ),
        ],
    )?;
    for (field, full) in [
        ("backup_distance_m", s.backup_distance_m),
        ("doorway_backup_distance_m", s.doorway_backup_distance_m),
    ] {
        if s.backup_min_m > full {
            return Err((
                "assist.stuck.backup_min_m".into(),
                format!("must be at most {field} ({full} m), got {}", s.backup_min_m),
            ));
        }
    }
    // At most stop_within_s turns the hysteresis off (the monitor takes the larger).
    if !(m.release_within_s >= 0.0 && m.release_within_s <= m.horizon_s) {
        return Err((
            "assist.monitor_params.release_within_s".into(),
            format!(
                "must lie between 0 and horizon_s ({} s), got {}",
                m.horizon_s, m.release_within_s
            ),
        ));
    }
    Ok(())
}

/// The first of `fields` (named under `section`) that is not a positive finite number.
fn positive(section: &str, fields: &[(&str, f32)]) -> Result<(), (String, String)> {
    require(section, fields, |v| v > 0.0, "a positive number")
}

/// The first of `fields` (named under `section`) that is not zero or a positive finite number.
fn non_negative(section: &str, fields: &[(&str, f32)]) -> Result<(), (String, String)> {
    require(section, fields, |v| v >= 0.0, "zero or a positive number")
}

fn require(
    section: &str,
    fields: &[(&str, f32)],
    ok: fn(f32) -> bool,
    want: &str,
) -> Result<(), (String, String)> {
    match fields.iter().find(|(_, v)| !(v.is_finite() && ok(*v))) {
        Some((name, v)) => Err((
            format!("{section}.{name}"),
            format!("must be {want}, got {v}"),
        )),
        None => Ok(()),
    }
}

fn validate_look(l: &LookParams) -> Result<(), (String, String)> {
    if !(l.max_angle_deg.is_finite() && (0.0..=180.0).contains(&l.max_angle_deg)) {
        return Err((
            "assist.look.max_angle_deg".into(),
            format!("must be in [0, 180] degrees, got {}", l.max_angle_deg),
        ));
    }
    positive(
        "assist.look",
        &[
            ("turn_rate_rad_s", l.turn_rate_rad_s),
            ("arrive_tolerance_deg", l.arrive_tolerance_deg),
            ("sweep_sample_deg", l.sweep_sample_deg),
            ("footprint_sample_m", l.footprint_sample_m),
            ("stall_s", l.stall_s),
        ],
    )?;
    if l.max_looks == 0 {
        return Err((
            "assist.look.max_looks".into(),
            "must be at least 1 (the first look-around; `enabled: false` turns them off)".into(),
        ));
    }
    non_negative(
        "assist.look",
        &[
            ("relook_after_m", l.relook_after_m),
            ("slow_down_deg", l.slow_down_deg),
            ("check_ahead_deg", l.check_ahead_deg),
            ("blind_margin_m", l.blind_margin_m),
            ("stall_deg", l.stall_deg),
        ],
    )?;
    let m = &l.map;
    positive(
        "assist.look.map",
        &[
            ("radius_m", m.radius_m),
            ("line_tolerance_m", m.line_tolerance_m),
            ("max_wall_step_m", m.max_wall_step_m),
            ("beyond_m", m.beyond_m),
            ("max_thickness_m", m.max_thickness_m),
            ("max_bearing_deg", m.max_bearing_deg),
        ],
    )?;
    non_negative("assist.look.map", &[("min_wall_m", m.min_wall_m)])?;
    if !(0.0..=1.0).contains(&m.min_free_fraction) {
        return Err((
            "assist.look.map.min_free_fraction".into(),
            format!("must be in [0, 1], got {}", m.min_free_fraction),
        ));
    }
    if m.min_votes < 2 {
        return Err((
            "assist.look.map.min_votes".into(),
            format!(
                "must be at least 2 (cells make a line), got {}",
                m.min_votes
            ),
        ));
    }
    if m.radius_m > 50.0 {
        return Err((
            "assist.look.map.radius_m".into(),
            format!(
                "must be at most 50 m (the grid's window is a few metres), got {}",
                m.radius_m
            ),
        ));
    }
    Ok(())
}

fn validate_tracker(t: &TrackerParams) -> Result<(), (String, String)> {
    positive(
        "assist.tracker",
        &[
            ("redetect_rate_hz", t.redetect_rate_hz),
            ("gate_distance_m", t.gate_distance_m),
            ("gate_angle_deg", t.gate_angle_deg),
            ("lost_timeout_s", t.lost_timeout_s),
        ],
    )?;
    if !(t.smoothing > 0.0 && t.smoothing <= 1.0) {
        return Err((
            "assist.tracker.smoothing".into(),
            format!("must be a weight in (0, 1], got {}", t.smoothing),
        ));
    }
    let g = t.goal;
    if !(g.min_goal_distance_m.is_finite()
        && g.goal_distance_m.is_finite()
        && g.min_goal_distance_m >= 0.0
        && g.min_goal_distance_m <= g.goal_distance_m
        && g.goal_distance_m <= 10.0)
    {
        return Err((
            "assist.tracker.goal".into(),
            format!(
                "needs 0 ≤ min_goal_distance_m ≤ goal_distance_m ≤ 10 m, got {} and {}",
                g.min_goal_distance_m, g.goal_distance_m
            ),
        ));
    }
    if !(g.adapt_step_m.is_finite() && g.adapt_step_m > 0.0) {
        return Err((
            "assist.tracker.goal.adapt_step_m".into(),
            format!("must be a positive distance in m, got {}", g.adapt_step_m),
        ));
    }
    Ok(())
}

/// Lays `patch` over `base`: objects merge key by key at every depth; anything else in the
/// patch replaces the base's value (a list replaces a list whole).
fn merge(base: &mut serde_json::Value, patch: serde_json::Value) {
    match (base, patch) {
        (serde_json::Value::Object(b), serde_json::Value::Object(p)) => {
            for (k, v) in p {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        // `()` (an empty section) reads as unit, which becomes null: keep the section. A null
        // over a number is an option's `None` and replaces it (the arm below).
        (serde_json::Value::Object(_), serde_json::Value::Null) => {}
        (slot, p) => *slot = p,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_the_runs_defaults() {
        let c = Config::default();
        let mut s = SimConfig {
            seed: 7,
            ..SimConfig::default()
        };
        c.apply(&mut s);
        assert_eq!(Config::of(&s, &HumanParams::default()), c);
        assert_eq!(s.seed, 7);
        assert_eq!(
            c.assist.tracker.lost_timeout_s,
            AssistConfig::default().tracker.lost_timeout_s
        );
        assert!(c.validate().is_ok());
    }

    #[test]
    fn a_section_naming_one_field_keeps_the_runs_other_values() {
        let c = Config::parse("(assist: (tracker: (gate_distance_m: 0.5)))", "t.ron").unwrap();
        assert_eq!(c.assist.tracker.gate_distance_m, 0.5);
        // The run's 15 s, not TrackerParams::default()'s 5 s.
        assert_eq!(
            c.assist.tracker.lost_timeout_s,
            AssistConfig::default().tracker.lost_timeout_s
        );
        let c = Config::parse("(perception: (occupancy: (size: 8.0)))", "t.ron").unwrap();
        assert_eq!(c.perception.occupancy.size, 8.0);
        assert_eq!(
            c.perception.occupancy.decay_half_life,
            crate::sim::WORLD_DECAY_HALF_LIFE
        );
    }

    #[test]
    fn differences_name_the_changed_fields() {
        let mut b = Config::default();
        b.assist.blend.sigma_multiplier = 2.0;
        b.perception.occupancy.size = 8.1;
        let d = differences(&Config::default(), &b);
        let fields: Vec<&str> = d.iter().map(|d| d.field.as_str()).collect();
        assert_eq!(
            fields,
            ["assist.blend.sigma_multiplier", "perception.occupancy.size"]
        );
        assert_eq!((d[0].a.as_str(), d[0].b.as_str()), ("3.0", "2.0"));
        assert_eq!(d[1].b, "8.1");
        assert!(differences(&b, &b).is_empty());
    }

    #[test]
    fn one_field_is_set_from_text_and_checked() {
        let c = Config::default();
        let k = c.with_value("assist.blend.sigma_multiplier", "2").unwrap();
        assert_eq!(k.assist.blend.sigma_multiplier, 2.0);
        assert_eq!(differences(&c, &k).len(), 1);
        let r = c
            .with_value("perception.costmap.inscribed_radius", "0.4")
            .unwrap();
        assert_eq!(r.perception.costmap.inscribed_radius, Some(0.4));
        assert_eq!(
            r.with_value("perception.costmap.inscribed_radius", "none")
                .unwrap(),
            c
        );
        let g = c.with_value("assist.guard", "false").unwrap();
        assert!(!g.assist.guard);
        let n = c.with_value("assist.planner.v_samples", "9").unwrap();
        assert_eq!(n.assist.planner.v_samples, 9);
        for (path, value, want) in [
            (
                "assist.blend.sigma_multipler",
                "2",
                "no field `sigma_multipler`",
            ),
            ("assist.blend", "2", "section"),
            ("assist.blend.sigma_multiplier.x", "2", "is a value"),
            ("assist.blend.sigma_multiplier", "two", "finite number"),
            ("assist.blend.sigma_multiplier", "-1", "> 0"),
            ("assist.guard", "1", "true or false"),
            ("assist.planner.v_samples", "2.5", "whole number"),
            ("assist.planner.v_samples", "-3", "does not fit"),
            ("ir.mounts", "1", "list"),
        ] {
            let (_, m) = c.with_value(path, value).unwrap_err();
            assert!(m.contains(want), "{path}={value}: {m}");
        }
    }

    #[test]
    fn the_monitor_s_release_time_lies_within_its_horizon() {
        for bad in ["-0.1", "1.3", "1e9"] {
            let text = format!("(assist: (monitor_params: (release_within_s: {bad})))");
            let e = Config::parse(&text, "t.ron").unwrap_err();
            assert!(
                format!("{e:?}").contains("release_within_s"),
                "{bad}: {e:?}"
            );
        }
        for good in ["0.0", "0.6", "1.2"] {
            let text = format!("(assist: (monitor_params: (release_within_s: {good})))");
            Config::parse(&text, "t.ron").unwrap();
        }
    }

    #[test]
    fn the_monitor_s_ir_wall_fields_are_validated() {
        for field in ["ir_join_max_angle_deg", "ir_join_tolerance_m"] {
            let text = format!("(assist: (monitor_params: ({field}: -1.0)))");
            let e = Config::parse(&text, "t.ron").unwrap_err();
            assert!(format!("{e:?}").contains(field), "{field}: {e:?}");
        }
    }

    #[test]
    fn the_shortest_back_up_is_positive_and_at_most_the_back_up_distance() {
        for bad in ["0.0", "-0.1", "0.31", "1e9"] {
            let text = format!("(assist: (stuck: (backup_min_m: {bad})))");
            let e = Config::parse(&text, "t.ron").unwrap_err();
            assert!(format!("{e:?}").contains("backup_min_m"), "{bad}: {e:?}");
        }
        for good in ["0.05", "0.1", "0.3"] {
            let text = format!("(assist: (stuck: (backup_min_m: {good})))");
            Config::parse(&text, "t.ron").unwrap();
        }
    }

    #[test]
    fn an_empty_file_is_the_defaults() {
        assert_eq!(Config::parse("()", "t.ron").unwrap(), Config::default());
    }

    #[test]
    fn options_and_lists_replace_the_defaults() {
        let c = Config::parse(
            "(perception: (costmap: (inscribed_radius: Some(0.4))), ir: (mounts: [(x: 0.1, y: 0.3, yaw: 1.5)]))",
            "t.ron",
        )
        .unwrap();
        assert_eq!(c.perception.costmap.inscribed_radius, Some(0.4));
        assert_eq!(c.ir.mounts.len(), 1);
    }
}
