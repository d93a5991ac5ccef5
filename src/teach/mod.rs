//! The scripted teacher: teleoperates the chair through a doorway as a clinician would
//! when recording demonstrations (paper Sec. IV-C).
//!
//! It is an input source like any other ([`UserModel`]) and is not the planner: it follows
//! a smooth hand-made path — from its start, to a point before the door, through the door's
//! centre, to an exit pose — by pure pursuit, at a slow or a moderate speed. On top of that
//! it *deliberately shows the limits* of the acceptable angular-speed range (footnote 4),
//! each side's separately, judged on the true scene geometry (a clinician sees the room):
//!
//! - the left amplitude narrows with the clearance on the left ([`side_clearance`]: straight
//!   out from the footprint's left side, the region of the learning feature d_l), smoothly
//!   from the full amplitude at 1.5 m (the side IR's range) to none at the safety margin,
//!   and the right amplitude likewise with the clearance on the right
//!   ([`TeacherParams::side_amplitude`]);
//! - both narrow with speed, by the lateral-acceleration limit a = a_lat / v;
//! - each is then capped by a rollout: a turn is only shown if holding it for a weave lobe
//!   and then tracking the path again keeps the footprint the margin away from everything
//!   over a look-ahead horizon (the chair can recover);
//! - the weave dwells at the limits ([`TeacherParams::wave`], a smoothed trapezoid): left
//!   excursions hold at `w_track + a_left`, right ones at `w_track − a_right`, so the
//!   demonstrated ω shows where the range ends rather than only passing through it.
//!
//! A wall on one side therefore narrows the range on that side only; tight spaces and higher
//! speeds show a narrower range, open space at low speed a wide one — because of geometry.
//! It never collides (tested). [`campaign`] records a directory of demonstrations with it.

use glam::Vec2;

pub mod campaign;

use crate::chair::ChairParams;
use crate::error::ConfigError;
use crate::geom::{Pose2, sampled_clearance};
use crate::input::pursuit::{PursuitGains, TurnRounding, pure_pursuit};
use crate::input::{UserCommand, UserModel, UserObservation};
use crate::scene::Scene;

pub use campaign::{DemoSummary, TeachCampaign, TeachError, TeachReport};

/// Heading error at which the teacher's slowdown saturates, rad.
const HEADING_ERROR_LIMIT: f32 = 1.0;
/// Floor of the squared distance to the look-ahead point in the teacher's curvature, m².
const MIN_LOOKAHEAD_DISTANCE_SQ: f32 = 1e-4;
/// Below this speed, m/s, the lateral-acceleration limit does not narrow the range (it
/// would divide by almost nothing; the chair's own turn-rate limit applies instead).
const MIN_SPEED_FOR_ACCEL_LIMIT: f32 = 1e-3;

/// The teacher's speed classes (Sec. IV-C: "moderate and slow translational speeds").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TeachSpeed {
    /// [`TeacherParams::slow_speed`].
    Slow,
    /// [`TeacherParams::moderate_speed`].
    Moderate,
}

/// A side of the chair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// +y in the chair frame: turning this way is ω > 0.
    Left,
    /// −y in the chair frame: turning this way is ω < 0.
    Right,
}

/// Teacher parameters.
#[derive(
    Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(default, deny_unknown_fields)]
pub struct TeacherParams {
    /// Cruise speed of the slow class, m/s.
    pub slow_speed: f32,
    /// Cruise speed of the moderate class, m/s.
    pub moderate_speed: f32,
    /// Weave frequency, Hz: one left excursion and one right excursion per period. 0.5 Hz
    /// leaves each transition between the limits a quarter period (0.5 s at the default
    /// dwell), long enough for the chair's 3 rad/s² angular acceleration to follow most of
    /// a full ±1 rad/s swing, and short enough that the heading swings only some 20° off
    /// the path.
    pub weave_hz: f32,
    /// Fraction of each weave period spent holding at the limits, half at the left one and
    /// half at the right one; the rest are raised-cosine transitions (0 gives a plain
    /// sinusoid). Footnote 4: "all that actually is needed is to show the limits of the
    /// range", so the demonstrations dwell there rather than passing through them.
    pub dwell_fraction: f32,
    /// The widest turn shown either way on top of the path's own turn rate, rad/s: the
    /// amplitude in open space at a speed where the lateral-acceleration limit does not
    /// bind. Kept below the chair's 1.2 rad/s so the path's turn still fits on top.
    pub max_amplitude: f32,
    /// Side clearance at and beyond which a side shows its full amplitude, m: the side IR
    /// sensors' longest range (1.5 m), beyond which the chair cannot tell a wall is there,
    /// and so nothing it learns can depend on it.
    pub full_clearance: f32,
    /// Fractions of a side's amplitude tried by the rollout safety cap, largest first: a
    /// side shows the largest fraction for which holding that turn through a weave lobe and
    /// then tracking the path again keeps [`margin`](Self::margin) over
    /// [`horizon`](Self::horizon). The last should be 0 (show nothing that way).
    pub cap_steps: [f32; 8],
    /// Look-ahead for the safety check of a turn, s: at least a weave lobe (half a period,
    /// 1 s at 0.5 Hz), with the rest to start recovering onto the path. Longer horizons make
    /// the fallback (hold the path's turn, a gentler one or none for the whole horizon)
    /// refuse every option in the doorways and corridors of the paper's scenes.
    pub horizon: f32,
    /// Clearance the teacher keeps from everything, m; a side with this clearance or less
    /// shows no turn toward it.
    pub margin: f32,
    /// Spacing along each side of the footprint of the rays that measure the side
    /// clearance, m: an obstacle narrower than this beside the chair can be missed by the
    /// clearance (never by the safety cap, which uses the whole footprint).
    pub side_ray_spacing: f32,
    /// Pure-pursuit look-ahead, m.
    pub lookahead: f32,
    /// Fraction of the cruise speed given up per radian of heading error (saturating at a
    /// radian).
    pub slowdown_per_rad: f32,
    /// Time step of the safety look-ahead's rollout, s.
    pub rollout_step: f32,
    /// Distance before the door plane of the approach waypoint, m.
    pub pre_door: f32,
    /// Top speed of the teacher's crawl, m/s: how fast it goes where no turn it could show
    /// keeps the margin at speed (a clinician edging through a tight spot).
    pub crawl_speed: f32,
    /// The crawl is at most this fraction of the speed it slows from.
    pub crawl_factor: f32,
    /// Largest lateral acceleration v·ω the teacher shows, m/s²: what a clinician finds
    /// comfortable for a seated passenger (ride-comfort studies put it at 0.3–0.5 m/s²).
    /// It scales both sides' amplitudes by min(1, a_lat / (v · max_amplitude)), so the
    /// shown range is narrower at higher speed.
    pub max_lateral_accel: f32,
}

impl Default for TeacherParams {
    fn default() -> Self {
        Self {
            slow_speed: 0.3,
            moderate_speed: 0.6,
            weave_hz: 0.5,
            dwell_fraction: 0.5,
            max_amplitude: 1.0,
            full_clearance: 1.5,
            cap_steps: [1.0, 0.8, 0.6, 0.45, 0.3, 0.2, 0.1, 0.0],
            horizon: 1.2,
            margin: 0.05,
            side_ray_spacing: 0.05,
            lookahead: 0.5,
            slowdown_per_rad: 0.6,
            rollout_step: 0.1,
            pre_door: 1.3,
            crawl_speed: 0.15,
            crawl_factor: 0.5,
            max_lateral_accel: 0.35,
        }
    }
}

impl TeacherParams {
    /// Problems with the parameters, if any: speeds, rates, times, distances and the
    /// amplitude positive and finite, the margin finite and not negative, the full-amplitude
    /// clearance beyond the margin, the horizon at least a weave lobe, the dwell, the
    /// slowdown, the crawl factor and the cap steps fractions (the dwell below 1, the crawl
    /// factor above 0).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive = [
            ("slow_speed", self.slow_speed),
            ("moderate_speed", self.moderate_speed),
            ("weave_hz", self.weave_hz),
            ("max_amplitude", self.max_amplitude),
            ("full_clearance", self.full_clearance),
            ("horizon", self.horizon),
            ("side_ray_spacing", self.side_ray_spacing),
            ("lookahead", self.lookahead),
            ("pre_door", self.pre_door),
            ("crawl_speed", self.crawl_speed),
            ("max_lateral_accel", self.max_lateral_accel),
            ("rollout_step", self.rollout_step),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::new(
                    format!("TeacherParams::{name}"),
                    format!("must be a positive finite number, got {v}"),
                ));
            }
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(ConfigError::new(
                "TeacherParams::margin",
                format!("must be a finite number ≥ 0, got {}", self.margin),
            ));
        }
        if self.full_clearance <= self.margin {
            return Err(ConfigError::new(
                "TeacherParams::full_clearance",
                format!(
                    "must exceed the margin ({}), got {}",
                    self.margin, self.full_clearance
                ),
            ));
        }
        if self.horizon < self.lobe_seconds() {
            return Err(ConfigError::new(
                "TeacherParams::horizon",
                format!(
                    "must be at least a weave lobe (half a period, {} s), got {}",
                    self.lobe_seconds(),
                    self.horizon
                ),
            ));
        }
        if !(0.0..1.0).contains(&self.dwell_fraction) {
            return Err(ConfigError::new(
                "TeacherParams::dwell_fraction",
                format!("must be in [0, 1), got {}", self.dwell_fraction),
            ));
        }
        if !(self.crawl_factor > 0.0 && self.crawl_factor <= 1.0) {
            return Err(ConfigError::new(
                "TeacherParams::crawl_factor",
                format!("must be in (0, 1], got {}", self.crawl_factor),
            ));
        }
        if !(0.0..=1.0).contains(&self.slowdown_per_rad) {
            return Err(ConfigError::new(
                "TeacherParams::slowdown_per_rad",
                format!("must be in [0, 1], got {}", self.slowdown_per_rad),
            ));
        }
        if let Some(&f) = self.cap_steps.iter().find(|f| !(0.0..=1.0).contains(*f)) {
            return Err(ConfigError::new(
                "TeacherParams::cap_steps",
                format!("must all be fractions in [0, 1], got {f}"),
            ));
        }
        Ok(())
    }

    /// How long one weave lobe (the turn one way) lasts, s: half a period.
    pub fn lobe_seconds(&self) -> f32 {
        0.5 / self.weave_hz
    }

    /// The amplitude a side with `clearance` (m, on that side, as [`side_clearance`]
    /// measures it) shows at speed `v` (m/s), before the rollout safety cap, rad/s.
    ///
    /// Zero at or below the margin, the full amplitude at and beyond
    /// [`full_clearance`](Self::full_clearance), and between the cubic ½(3x − x³) of the
    /// clearance's fraction x of the way from the margin to the full clearance: monotone,
    /// joining the full amplitude with zero slope (no kink where the wall stops mattering),
    /// and steepest next to the wall (1.5× the straight line's slope), where every centimetre
    /// of clearance is worth the most turn. A smoothstep, flat at the margin too, showed
    /// less than the demonstrator's resolution in a doorway (0.3 % of the amplitude at
    /// 0.1 m): the demonstrations could not tell a doorway at one speed from one at the
    /// other. Times min(1, a_lat / (|v| · max_amplitude)) for the lateral-acceleration
    /// limit. A non-finite clearance that is not +∞ counts as none.
    pub fn side_amplitude(&self, clearance: f32, v: f32) -> f32 {
        let x = (clearance - self.margin) / (self.full_clearance - self.margin);
        let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
        let shape = 0.5 * x * (3.0 - x * x);
        let widest = if v.abs() > MIN_SPEED_FOR_ACCEL_LIMIT {
            self.max_amplitude.min(self.max_lateral_accel / v.abs())
        } else {
            self.max_amplitude
        };
        widest * shape
    }

    /// The path's own turn `(v, ω)` slowed, along the same curvature, until its lateral
    /// acceleration |v·ω| is at most [`max_lateral_accel`](Self::max_lateral_accel): a
    /// clinician slows down for a tight turn rather than swinging the passenger round it.
    pub fn comfortable_turn(&self, (v, w): (f32, f32)) -> (f32, f32) {
        let a = (v * w).abs();
        if a > self.max_lateral_accel {
            let k = (self.max_lateral_accel / a).sqrt();
            (v * k, w * k)
        } else {
            (v, w)
        }
    }

    /// The weave's shape at time `t` (s) with phase offset `phase` (rad), in [−1, 1]: +1
    /// holds at the left limit, −1 at the right one. A smoothed trapezoid: each period
    /// holds `dwell_fraction / 2` at +1, falls along a half cosine over
    /// `(1 − dwell_fraction) / 2`, holds at −1, and rises back the same way.
    pub fn wave(&self, t: f32, phase: f32) -> f32 {
        let u = (self.weave_hz * t + phase / std::f32::consts::TAU).rem_euclid(1.0);
        let hold = 0.5 * self.dwell_fraction;
        let ramp = 0.5 * (1.0 - self.dwell_fraction);
        let pi = std::f32::consts::PI;
        if u < hold {
            1.0
        } else if u < hold + ramp {
            (pi * (u - hold) / ramp).cos()
        } else if u < 2.0 * hold + ramp {
            -1.0
        } else {
            -(pi * (u - 2.0 * hold - ramp) / ramp).cos()
        }
    }
}

/// What the teacher decided at one control tick (for tests and diagnostics).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TeachTick {
    /// Simulation time, s.
    pub t: f32,
    /// The speed commanded, m/s.
    pub v: f32,
    /// The turn rate commanded, rad/s.
    pub omega: f32,
    /// The path's own turn rate (pure pursuit), rad/s.
    pub w_track: f32,
    /// Clearance on the left, m ([`side_clearance`]; +∞ where nothing is beside the chair).
    pub clearance_left: f32,
    /// Clearance on the right, m.
    pub clearance_right: f32,
    /// The left amplitude shown (after the safety cap), rad/s: left excursions reach
    /// `w_track + amp_left`.
    pub amp_left: f32,
    /// The right amplitude shown, rad/s: right excursions reach `w_track − amp_right`.
    pub amp_right: f32,
    /// The weave's shape, in [−1, 1] ([`TeacherParams::wave`]).
    pub wave: f32,
    /// Whether the weave was dropped for a fallback turn (the weave's turn was unsafe).
    pub fell_back: bool,
}

/// One demonstration to drive: where to exit, how fast.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeachPlan {
    /// Exit pose past the door.
    pub exit: Pose2,
    /// How fast the teacher drives.
    pub speed: TeachSpeed,
    /// Weave phase offset, rad (so demonstrations differ).
    pub phase: f32,
}

/// Candidate exits past a doorway, most natural first: straight through, then turning away
/// to either side. Only those whose footprint is clear by `margin` are returned.
pub fn exit_candidates(scene: &Scene, chair: &ChairParams, margin: f32) -> Vec<Pose2> {
    let Some(d) = scene.truth else {
        return Vec::new();
    };
    let base = d.normal.to_angle();
    let mut out = Vec::new();
    for (dist, lateral, turn) in [
        (1.3f32, 0.0f32, 0.0f32),
        (2.0, 0.6, 0.7),
        (2.0, -0.6, -0.7),
        (1.6, 0.25, 0.3),
        (1.6, -0.25, -0.3),
        (0.86, 1.6, std::f32::consts::FRAC_PI_2),
        (0.86, -1.6, -std::f32::consts::FRAC_PI_2),
    ] {
        let p = d.center + d.normal * dist + d.normal.perp() * lateral;
        let pose = Pose2::new(p.x, p.y, base + turn);
        // Reachable: the straight run from past the door to the exit is clear too.
        let from = d.center + d.normal * dist.min(1.0);
        let heading = if p.distance(from) > 1e-3 {
            (p - from).to_angle()
        } else {
            pose.theta
        };
        let run_clear = (0..=10).all(|k| {
            let q = from + (p - from) * (k as f32 / 10.0);
            footprint_clearance(scene, chair, Pose2::new(q.x, q.y, heading)) > margin
        });
        if run_clear && footprint_clearance(scene, chair, pose) > margin + 0.1 {
            out.push(pose);
        }
    }
    out
}

/// Smallest distance from the footprint's boundary to any solid the chair could hit, m
/// (sampled along the boundary, [`sampled_clearance`]; for the teacher's margin checks and
/// start poses).
pub fn footprint_clearance(scene: &Scene, chair: &ChairParams, pose: Pose2) -> f32 {
    sampled_clearance(&chair.footprint_corners(), pose, |p| {
        scene.nearest_solid_distance(p, 0.0, chair.height)
    })
}

/// Clearance beside one side of the footprint, m: the nearest solid the chair could hit
/// (spanning any height up to the chair's) straight out from that side, within the
/// footprint's length — the side region of the learning feature d_l or d_r (Fig. 1a),
/// measured on the true geometry as a clinician sees it. Rays leave the side every
/// `spacing` metres (at least at both ends); +∞ where every ray misses.
pub fn side_clearance(
    scene: &Scene,
    chair: &ChairParams,
    pose: Pose2,
    side: Side,
    spacing: f32,
) -> f32 {
    let h = chair.half_extents();
    let (y, dir) = match side {
        Side::Left => (h.y, Vec2::Y),
        Side::Right => (-h.y, -Vec2::Y),
    };
    let dir = pose.transform_vector(dir);
    let n = if spacing.is_finite() && spacing > 0.0 {
        ((2.0 * h.x / spacing).ceil() as usize).max(1)
    } else {
        1
    };
    let solids: Vec<_> = scene
        .solids
        .iter()
        .filter(|s| s.overlaps_band(0.0, chair.height))
        .collect();
    let mut best = f32::INFINITY;
    for k in 0..=n {
        let x = -h.x + 2.0 * h.x * (k as f32 / n as f32);
        let origin = pose.transform_point(Vec2::new(x, y));
        for s in &solids {
            if let Some((t_in, _)) = s.ray_interval(origin, dir) {
                best = best.min(t_in);
            }
        }
    }
    best
}

/// The teacher as an input source.
pub struct Teacher {
    params: TeacherParams,
    chair: ChairParams,
    plan: TeachPlan,
    path: Vec<Vec2>,
    done: bool,
    last: Option<TeachTick>,
    /// The chair's executed speed at the current tick, m/s: where the rollouts' speed starts.
    v_now: f32,
    /// The scene's solids the chair could hit within a rollout from the current tick (the
    /// rest are farther than anything the rollouts compare with the margin).
    near: Vec<usize>,
}

impl Teacher {
    /// The teacher for one demonstration with this chair.
    pub fn new(params: TeacherParams, chair: ChairParams, plan: TeachPlan) -> Self {
        Self {
            params,
            chair,
            plan,
            path: Vec::new(),
            done: false,
            last: None,
            v_now: 0.0,
            near: Vec::new(),
        }
    }

    fn speed(&self) -> f32 {
        match self.plan.speed {
            TeachSpeed::Slow => self.params.slow_speed,
            TeachSpeed::Moderate => self.params.moderate_speed,
        }
    }

    /// Whether turning at `omega` for `hold` seconds and then tracking the path again keeps
    /// the margin over the look-ahead horizon (a turn is only shown if the chair can recover
    /// from it).
    fn safe(&self, scene: &Scene, pose: Pose2, v: f32, omega: f32, hold: f32) -> bool {
        self.rollout_clearance(scene, pose, v, omega, hold, self.params.margin)
            >= self.params.margin
    }

    /// The smallest footprint clearance, m, while turning at `omega` for `hold` seconds at
    /// speed `v` and then tracking the path (at the comfortable turn rate) over the
    /// look-ahead horizon; it stops early once below `stop_below`. The speed starts at the
    /// chair's executed speed and reaches `v` within the chair's acceleration and braking
    /// limits (a chair that has slowed down for a tight spot does not leave it at once).
    fn rollout_clearance(
        &self,
        scene: &Scene,
        pose: Pose2,
        v: f32,
        omega: f32,
        hold: f32,
        stop_below: f32,
    ) -> f32 {
        let dt = self.params.rollout_step;
        let steps = (self.params.horizon / dt).ceil() as usize;
        let mut p = pose;
        let mut worst = f32::INFINITY;
        let mut speed = self.v_now;
        for k in 0..steps {
            let dv = v - speed;
            let limit = if dv > 0.0 {
                self.chair.max_linear_accel
            } else {
                self.chair.max_linear_decel
            } * dt;
            speed += dv.clamp(-limit, limit);
            let v = speed;
            let w = if (k as f32) * dt < hold {
                omega
            } else {
                self.params.comfortable_turn((v, self.track(p, v).1)).1
            };
            p = Pose2::new(
                p.x + v * dt * p.theta.cos(),
                p.y + v * dt * p.theta.sin(),
                p.theta + w * dt,
            );
            let corners = self.chair.footprint_corners();
            worst = worst.min(sampled_clearance(&corners, p, |q| {
                self.near
                    .iter()
                    .map(|&i| scene.solids[i].distance_to_point(q))
                    .fold(f32::INFINITY, f32::min)
            }));
            if worst < stop_below {
                break;
            }
        }
        worst
    }

    /// Keeps in [`Teacher::near`] the solids the chair could hit (spanning its height) that lie
    /// within reach of a rollout from `pose`: the fastest rollout's travel over the horizon
    /// plus the footprint's circumscribed radius and the margin.
    fn near_solids(&mut self, scene: &Scene, pose: Pose2) {
        let top = self
            .params
            .slow_speed
            .max(self.params.moderate_speed)
            .max(self.v_now.abs());
        let reach = top * self.params.horizon
            + self.chair.circumscribed_radius()
            + self.params.margin
            + self.params.full_clearance;
        self.near.clear();
        self.near.extend(
            scene
                .solids
                .iter()
                .enumerate()
                .filter(|(_, s)| {
                    s.overlaps_band(0.0, self.chair.height)
                        && s.distance_to_point(pose.position()) <= reach
                })
                .map(|(i, _)| i),
        );
    }

    /// Pure pursuit on the path: (v, ω) toward the look-ahead point.
    fn track(&self, pose: Pose2, cruise: f32) -> (f32, f32) {
        let gains = PursuitGains {
            lookahead: self.params.lookahead,
            cruise,
            slowdown_per_rad: self.params.slowdown_per_rad,
            heading_error_limit: HEADING_ERROR_LIMIT,
            beyond_limit_speed: None,
            min_distance_sq: MIN_LOOKAHEAD_DISTANCE_SQ,
            max_turn_rate: self.chair.max_angular_speed,
            rounding: TurnRounding::SpeedFirst,
        };
        pure_pursuit(&self.path, pose, &gains)
    }

    /// Whether the demonstration has reached its exit.
    pub fn finished(&self) -> bool {
        self.done
    }

    /// What the teacher decided at its latest control tick while driving (`None` before the
    /// first and after it has arrived).
    pub fn last_tick(&self) -> Option<TeachTick> {
        self.last
    }

    /// The amplitude shown toward `side`: [`TeacherParams::side_amplitude`] of that side's
    /// clearance at speed `v`, capped by the rollout safety check (the largest of
    /// [`TeacherParams::cap_steps`] of it whose turn, held a weave lobe on top of `w_track`,
    /// keeps the margin with recovery).
    fn capped_amplitude(
        &self,
        scene: &Scene,
        pose: Pose2,
        v: f32,
        w_track: f32,
        clearance: f32,
        side: Side,
    ) -> f32 {
        let want = self.params.side_amplitude(clearance, v);
        let sign = match side {
            Side::Left => 1.0,
            Side::Right => -1.0,
        };
        let hold = self.params.lobe_seconds();
        self.params
            .cap_steps
            .iter()
            .map(|&f| f * want)
            .find(|&a| a <= 0.0 || self.safe(scene, pose, v, w_track + sign * a, hold))
            .unwrap_or(0.0)
    }
}

impl UserModel for Teacher {
    fn name(&self) -> &str {
        "teacher"
    }

    fn command(&mut self, obs: &UserObservation) -> UserCommand {
        let Some(d) = obs.scene.truth else {
            return UserCommand::drive(0.0, 0.0);
        };
        if self.path.is_empty() {
            let exit = self.plan.exit.position();
            self.path = vec![
                obs.pose.position(),
                d.center - d.normal * self.params.pre_door,
                d.center - d.normal * 0.7,
                d.center + d.normal * d.signed_distance(exit).min(1.0),
                exit,
                exit + self.plan.exit.forward() * 0.5,
            ];
        }
        let pose = obs.pose;
        self.v_now = if obs.velocity.0.is_finite() {
            obs.velocity.0
        } else {
            0.0
        };
        self.near_solids(obs.scene, pose);
        if self.done
            || pose.position().distance(self.plan.exit.position()) < 0.15
            || (pose.position().distance(self.plan.exit.position()) < 0.5
                && (pose.position() - self.plan.exit.position()).dot(self.plan.exit.forward())
                    > 0.0)
        {
            self.done = true;
            self.last = None;
            return UserCommand::drive(0.0, 0.0);
        }
        let (v, w_track) = self.params.comfortable_turn(self.track(pose, self.speed()));
        // Each side's range from that side's clearance and the speed, capped by safety, and
        // shown as a weave that dwells at both limits.
        let spacing = self.params.side_ray_spacing;
        let clearance_left = side_clearance(obs.scene, &self.chair, pose, Side::Left, spacing);
        let clearance_right = side_clearance(obs.scene, &self.chair, pose, Side::Right, spacing);
        let amp_left =
            self.capped_amplitude(obs.scene, pose, v, w_track, clearance_left, Side::Left);
        let amp_right =
            self.capped_amplitude(obs.scene, pose, v, w_track, clearance_right, Side::Right);
        let wave = self.params.wave(obs.t, self.plan.phase);
        let excursion = if wave >= 0.0 {
            amp_left * wave
        } else {
            amp_right * wave
        };
        let hold = self.params.lobe_seconds();
        let mut omega = w_track + excursion;
        let fell_back = !self.safe(obs.scene, pose, v, omega, hold);
        let crawl = (v * self.params.crawl_factor).min(self.params.crawl_speed);
        let mut v_cmd = v;
        if fell_back {
            // Fall back to tracking, then to gentler turns, then to straight ahead, held for
            // the horizon: first at speed, then at a crawl (which lets the tail clear a
            // door jamb before the path's turn swings it), else track at a crawl.
            let fallbacks = [w_track, 0.5 * w_track, 0.0];
            let found = [v, crawl].into_iter().find_map(|speed| {
                fallbacks
                    .into_iter()
                    .find(|&w| self.safe(obs.scene, pose, speed, w, self.params.horizon))
                    .map(|w| (speed, w))
            });
            (v_cmd, omega) = found.unwrap_or((crawl, w_track));
        }
        let v = if v_cmd < v || self.safe(obs.scene, pose, v, omega, 0.0) {
            v_cmd
        } else {
            crawl
        };
        let omega = omega.clamp(-self.chair.max_angular_speed, self.chair.max_angular_speed);
        self.last = Some(TeachTick {
            t: obs.t,
            v,
            omega,
            w_track,
            clearance_left,
            clearance_right,
            amp_left,
            amp_right,
            wave,
            fell_back,
        });
        UserCommand::drive(v, omega)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn side_amplitude_is_zero_at_the_margin_full_at_full_clearance_and_monotone_between() {
        let p = TeacherParams::default();
        assert_eq!(p.side_amplitude(p.margin, 0.3), 0.0);
        assert_eq!(p.side_amplitude(0.0, 0.3), 0.0);
        assert_eq!(p.side_amplitude(f32::NAN, 0.3), 0.0);
        assert_eq!(p.side_amplitude(p.full_clearance, 0.3), p.max_amplitude);
        assert_eq!(p.side_amplitude(f32::INFINITY, 0.3), p.max_amplitude);
        let mut previous = 0.0;
        let n = 100;
        for k in 1..=n {
            let c = p.margin + (p.full_clearance - p.margin) * k as f32 / n as f32;
            let a = p.side_amplitude(c, 0.3);
            assert!(a > previous, "{c}: {a} after {previous}");
            // Continuous: no step bigger than the shape's steepest slope (1.5, at the
            // margin) allows.
            assert!(
                a - previous < 1.5 * p.max_amplitude / n as f32 + 1e-6,
                "{c}"
            );
            previous = a;
        }
    }

    #[test]
    fn side_amplitude_narrows_with_speed_by_the_lateral_acceleration_limit() {
        let p = TeacherParams::default();
        for c in [0.2, 0.5, 1.0, 1.5, 3.0] {
            let (slow, moderate) = (p.side_amplitude(c, 0.3), p.side_amplitude(c, 0.6));
            assert!(moderate < slow, "{c}: {moderate} vs {slow}");
            assert!(0.6 * moderate <= p.max_lateral_accel + 1e-6, "{c}");
            assert_eq!(p.side_amplitude(c, -0.6), moderate);
        }
        // Standing still the chair's own limit applies, not a division by zero.
        assert_eq!(p.side_amplitude(3.0, 0.0), p.max_amplitude);
    }

    #[test]
    fn comfortable_turn_keeps_the_curvature_and_caps_the_lateral_acceleration() {
        let p = TeacherParams::default();
        assert_eq!(p.comfortable_turn((0.3, 0.5)), (0.3, 0.5));
        let (v, w) = p.comfortable_turn((0.6, 1.2));
        assert!((v * w - p.max_lateral_accel).abs() < 1e-5, "{v} {w}");
        assert!((w / v - 2.0).abs() < 1e-5, "{v} {w}");
    }

    #[test]
    fn the_wave_dwells_at_both_limits_for_the_dwell_fraction() {
        let p = TeacherParams::default();
        let n = 10_000;
        let period = 1.0 / p.weave_hz;
        let samples: Vec<f32> = (0..n)
            .map(|k| p.wave(period * k as f32 / n as f32, 0.7))
            .collect();
        assert!(samples.iter().all(|s| (-1.0..=1.0).contains(s)));
        let at = |target: f32| {
            samples
                .iter()
                .filter(|&&s| (s - target).abs() < 1e-6)
                .count() as f32
                / n as f32
        };
        let half = 0.5 * p.dwell_fraction;
        assert!((at(1.0) - half).abs() < 0.01, "{}", at(1.0));
        assert!((at(-1.0) - half).abs() < 0.01, "{}", at(-1.0));
        // Continuous: no jump between neighbouring samples (including across the period).
        for k in 0..n {
            let (a, b) = (samples[k], samples[(k + 1) % n]);
            assert!((a - b).abs() < 0.01, "{k}: {a} → {b}");
        }
        // With no dwell it is the sinusoid the teacher used to weave.
        let sine = TeacherParams {
            dwell_fraction: 0.0,
            ..p
        };
        for k in 0..100 {
            let t = period * k as f32 / 100.0;
            let want = (std::f32::consts::TAU * p.weave_hz * t).cos();
            assert!((sine.wave(t, 0.0) - want).abs() < 1e-4, "{t}");
        }
    }

    #[test]
    fn validate_refuses_what_makes_no_sense() {
        let p = TeacherParams::default();
        assert!(p.validate().is_ok());
        for bad in [
            TeacherParams {
                dwell_fraction: 1.0,
                ..p
            },
            TeacherParams {
                full_clearance: p.margin,
                ..p
            },
            TeacherParams {
                max_amplitude: f32::NAN,
                ..p
            },
            TeacherParams {
                horizon: 0.5 * p.lobe_seconds(),
                ..p
            },
            TeacherParams {
                cap_steps: [1.5, 0.8, 0.6, 0.45, 0.3, 0.2, 0.1, 0.0],
                ..p
            },
            TeacherParams {
                side_ray_spacing: 0.0,
                ..p
            },
            TeacherParams {
                crawl_factor: 0.0,
                ..p
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }

    #[test]
    fn side_clearance_measures_straight_out_from_each_side() {
        let scene = Scene::parse(
            "(version: 1, name: \"t\",
              obstacles: [Box(center: (0.0, 1.0), size: (4.0, 0.5), height: 2.0),
                          Box(center: (3.0, -0.9), size: (0.4, 0.4), height: 2.0)],
              start: (x: 0.0, y: 0.0, theta_deg: 0.0))",
            "t.ron",
        )
        .unwrap();
        let chair = ChairParams::default();
        let pose = Pose2::new(0.0, 0.0, 0.0);
        // The box's near face is at y = 0.75, the chair's left side at 0.325.
        let left = side_clearance(&scene, &chair, pose, Side::Left, 0.05);
        assert!((left - 0.425).abs() < 1e-4, "{left}");
        // The small box on the right is ahead of the footprint, not beside it.
        let right = side_clearance(&scene, &chair, pose, Side::Right, 0.05);
        assert!(right.is_infinite(), "{right}");
        // Facing the other way, the sides swap.
        let turned = Pose2::new(0.0, 0.0, std::f32::consts::PI);
        let right = side_clearance(&scene, &chair, turned, Side::Right, 0.05);
        assert!((right - 0.425).abs() < 1e-4, "{right}");
    }
}
