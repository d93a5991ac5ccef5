//! Scripted users: deterministic input sources for tests, demos and evaluation.
//!
//! | name | does |
//! |---|---|
//! | `idle` | leaves the stick centred (asks for assistance at t = 0 by default) |
//! | `straight` | drives straight ahead at the cruise speed |
//! | `hard-left` / `hard-right` | cruise speed with the stick hard left / right (the paper's stress test) |
//! | `waypoints` | follows a polyline (by default through the scene's target doorway) with pure pursuit |
//! | `replay` | replays the user commands of a logged run (`run --log` CSV) |
//!
//! | `cooperative`, `tremor`, `inattentive` | seeded human-like models (see [`super::models`]) |
//! | `hard-left@T`, `hard-right@T` | the stress test during phase T (approach, entry, exit, always), cooperative otherwise |
//!
//! Each can ask for assistance from a given time on (`--assist-at`).

use std::path::{Path, PathBuf};

use glam::Vec2;

use super::models::{HumanParams, HumanStyle, HumanUser, StressTiming};
use super::pursuit::{doorway_path, follow_path};
use super::{UserCommand, UserModel, UserObservation};
use crate::chair::ChairParams;
use crate::error::InputError;

/// The scripted users' names, as the CLI accepts them.
pub const USER_NAMES: [&str; 9] = [
    "idle",
    "straight",
    "hard-left",
    "hard-right",
    "waypoints",
    "replay",
    "cooperative",
    "tremor",
    "inattentive",
];

pub use super::pursuit::{CRUISE_SPEED, HARD_TURN_RATE, LOOKAHEAD};

/// The control rate of the default run, Hz: what [`UserSpec::build`] assumes the sources
/// are called at. The same value as `sim::Rates::default().control_hz` (a test holds them
/// equal; `input` cannot name `sim`, which depends on it). Runs use [`UserSpec::build_for`].
pub const DEFAULT_CONTROL_HZ: f32 = 20.0;

/// Which scripted behaviour.
#[derive(Debug, Clone, PartialEq)]
pub enum UserKind {
    Idle,
    Straight,
    HardLeft,
    HardRight,
    /// Follow these points (world frame); empty = through the scene's target doorway.
    Waypoints(Vec<Vec2>),
    /// Replay the user columns of a run log.
    Replay(PathBuf),
    /// A seeded human-like model (`cooperative`, `tremor`, `inattentive`, or a stress test
    /// with its timing, e.g. `hard-left@exit`).
    Human(HumanStyle),
}

/// A scripted user and when it asks for assistance.
#[derive(Debug, Clone, PartialEq)]
pub struct UserSpec {
    /// Which behaviour.
    pub kind: UserKind,
    /// From this time on the assistance button is held; `None` = never.
    pub assist_at: Option<f32>,
    /// Seed of the human-like models' randomness.
    pub seed: u64,
}

impl UserSpec {
    /// Parses a CLI user name. `idle` asks for assistance at t = 0 unless told otherwise;
    /// the others drive alone unless `assist_at` is given.
    pub fn parse(
        name: &str,
        assist_at: Option<Option<f32>>,
        replay: Option<&Path>,
        waypoints: Option<&str>,
    ) -> Result<Self, InputError> {
        let (base, timing) = match name.split_once('@') {
            Some((b, t)) => (
                b,
                Some(StressTiming::parse(t).map_err(|m| InputError::value("--user", m))?),
            ),
            None => (name, None),
        };
        if timing.is_some() && !matches!(base, "hard-left" | "hard-right") {
            return Err(InputError::value(
                "--user",
                format!(
                    "`{name}`: only hard-left and hard-right take a stress timing (@approach, @entry, @exit, @always)"
                ),
            ));
        }
        let kind = match base {
            "idle" => UserKind::Idle,
            "straight" => UserKind::Straight,
            "hard-left" if timing.is_none() => UserKind::HardLeft,
            "hard-right" if timing.is_none() => UserKind::HardRight,
            "hard-left" => UserKind::Human(HumanStyle::Stress {
                side: 1.0,
                timing: timing.unwrap_or(StressTiming::Always),
            }),
            "hard-right" => UserKind::Human(HumanStyle::Stress {
                side: -1.0,
                timing: timing.unwrap_or(StressTiming::Always),
            }),
            "cooperative" => UserKind::Human(HumanStyle::Cooperative),
            "tremor" => UserKind::Human(HumanStyle::Tremor),
            "inattentive" => UserKind::Human(HumanStyle::Inattentive),
            "waypoints" => UserKind::Waypoints(match waypoints {
                None => Vec::new(),
                Some(s) => parse_polyline(s).map_err(|m| InputError::value("--waypoints", m))?,
            }),
            "replay" => UserKind::Replay(
                replay
                    .ok_or_else(|| {
                        InputError::value(
                            "--user replay",
                            "needs --replay FILE.csv (a log written by `run --log`)",
                        )
                    })?
                    .to_path_buf(),
            ),
            other => {
                return Err(InputError::value(
                    "--user",
                    format!(
                        "unknown user `{other}`; valid users are: {} (hard-left and hard-right also take a stress timing: @approach, @entry, @exit, @always)",
                        USER_NAMES.join(", ")
                    ),
                ));
            }
        };
        let default_assist = matches!(
            kind,
            UserKind::Idle | UserKind::Human(HumanStyle::Inattentive)
        )
        .then_some(0.0);
        Ok(Self {
            kind,
            assist_at: assist_at.unwrap_or(default_assist),
            seed: 0,
        })
    }

    /// The same user with another seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The user's name as the CLI spells it.
    pub fn name(&self) -> String {
        match &self.kind {
            UserKind::Idle => "idle".into(),
            UserKind::Straight => "straight".into(),
            UserKind::HardLeft => "hard-left".into(),
            UserKind::HardRight => "hard-right".into(),
            UserKind::Waypoints(_) => "waypoints".into(),
            UserKind::Replay(_) => "replay".into(),
            UserKind::Human(HumanStyle::Cooperative) => "cooperative".into(),
            UserKind::Human(HumanStyle::Tremor) => "tremor".into(),
            UserKind::Human(HumanStyle::Inattentive) => "inattentive".into(),
            UserKind::Human(HumanStyle::Stress { side, timing }) => format!(
                "{}@{}",
                if *side > 0.0 {
                    "hard-left"
                } else {
                    "hard-right"
                },
                timing.name()
            ),
        }
    }

    /// Builds the input source for a default run (`ChairParams::default()`, called at
    /// [`DEFAULT_CONTROL_HZ`]). Replay logs are read (and validated) here.
    pub fn build(&self) -> Result<Box<dyn UserModel>, InputError> {
        self.build_for(&ChairParams::default(), DEFAULT_CONTROL_HZ)
    }

    /// Builds the input source for a run with this chair whose sources are called at
    /// `control_hz` (the run's `SimConfig::chair` and `rates.control_hz`). Replay logs are
    /// read (and validated) here.
    pub fn build_for(
        &self,
        chair: &ChairParams,
        control_hz: f32,
    ) -> Result<Box<dyn UserModel>, InputError> {
        self.build_with(chair, control_hz, &HumanParams::default())
    }

    /// [`UserSpec::build_for`] with the human-like models' parameters `human` (their
    /// run-derived fields are set from `chair` and `control_hz`).
    pub fn build_with(
        &self,
        chair: &ChairParams,
        control_hz: f32,
        human: &HumanParams,
    ) -> Result<Box<dyn UserModel>, InputError> {
        Ok(match &self.kind {
            UserKind::Replay(path) => Box::new(Replay::load(path)?),
            UserKind::Human(style) => Box::new(HumanUser::new(
                self.name(),
                *style,
                human.with_run(chair, control_hz),
                self.assist_at,
                self.seed,
            )),
            kind => Box::new(ScriptedUser {
                kind: kind.clone(),
                assist_at: self.assist_at,
                path: Vec::new(),
            }),
        })
    }
}

fn parse_polyline(s: &str) -> Result<Vec<Vec2>, String> {
    let points: Vec<Vec2> = s
        .split(';')
        .filter(|p| !p.trim().is_empty())
        .map(|p| {
            let xy: Vec<f32> = p
                .split(',')
                .map(|t| t.trim().parse::<f32>())
                .collect::<Result<_, _>>()
                .map_err(|_| format!("`{p}` is not x,y"))?;
            match xy[..] {
                [x, y]
                    if x.is_finite()
                        && y.is_finite()
                        && x.abs() <= crate::scene::MAX_EXTENT_M as f32
                        && y.abs() <= crate::scene::MAX_EXTENT_M as f32 =>
                {
                    Ok(Vec2::new(x, y))
                }
                _ => Err(format!(
                    "`{p}` is not x,y within ±{} m (scene::MAX_EXTENT_M)",
                    crate::scene::MAX_EXTENT_M
                )),
            }
        })
        .collect::<Result<_, _>>()?;
    if points.is_empty() {
        return Err("expected at least one point `x,y` (points separated by `;`)".into());
    }
    Ok(points)
}

/// The scripted users other than replay.
pub struct ScriptedUser {
    /// Which behaviour.
    pub kind: UserKind,
    /// From this time on the assistance button is held; `None` = never.
    pub assist_at: Option<f32>,
    path: Vec<Vec2>,
}

impl UserModel for ScriptedUser {
    fn name(&self) -> &str {
        match self.kind {
            UserKind::Idle => "idle",
            UserKind::Straight => "straight",
            UserKind::HardLeft => "hard-left",
            UserKind::HardRight => "hard-right",
            UserKind::Waypoints(_) => "waypoints",
            UserKind::Replay(_) | UserKind::Human(_) => "replay",
        }
    }

    fn command(&mut self, obs: &UserObservation) -> UserCommand {
        let (v, omega) = match &self.kind {
            UserKind::Idle | UserKind::Replay(_) | UserKind::Human(_) => (0.0, 0.0),
            UserKind::Straight => (CRUISE_SPEED, 0.0),
            UserKind::HardLeft => (CRUISE_SPEED, HARD_TURN_RATE),
            UserKind::HardRight => (CRUISE_SPEED, -HARD_TURN_RATE),
            UserKind::Waypoints(points) => {
                if self.path.is_empty() {
                    self.path = if points.is_empty() {
                        doorway_path(obs)
                    } else {
                        points.clone()
                    };
                }
                follow_path(&self.path, obs)
            }
        };
        UserCommand {
            v,
            omega,
            assist: self.assist_at.is_some_and(|t| obs.t >= t),
            connected: true,
        }
    }
}

/// Replays the user columns (`t`, `user_v`, `user_omega`, `user_assist`) of a run log.
pub struct Replay {
    rows: Vec<(f32, UserCommand)>,
    next: usize,
}

impl Replay {
    /// Reads a log written by `run --log`.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let mut rdr = csv::Reader::from_path(path)
            .map_err(|e| InputError::new(path, format!("cannot read replay log: {e}")))?;
        let headers = rdr
            .headers()
            .map_err(|e| InputError::new(path, format!("cannot read the header: {e}")))?
            .clone();
        let col = |name: &str| {
            headers.iter().position(|h| h == name).ok_or_else(|| {
                InputError::at(
                    path,
                    "header",
                    format!(
                        "missing column `{name}` (expected a log written by `blendchair run --log`)"
                    ),
                )
            })
        };
        let (ct, cv, cw, ca) = (
            col("t")?,
            col("user_v")?,
            col("user_omega")?,
            col("user_assist")?,
        );
        let mut rows = Vec::new();
        for (i, rec) in rdr.records().enumerate() {
            let row = i + 2;
            let rec =
                rec.map_err(|e| InputError::at(path, format!("line {row}"), e.to_string()))?;
            let num = |c: usize, name: &str| -> Result<f32, InputError> {
                let s = rec.get(c).unwrap_or("");
                s.trim()
                    .parse::<f32>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        InputError::at(
                            path,
                            format!("line {row}, column {name}"),
                            format!("expected a finite number, got `{s}`"),
                        )
                    })
            };
            let assist = matches!(rec.get(ca).map(str::trim), Some("true" | "1"));
            rows.push((
                num(ct, "t")?,
                UserCommand {
                    v: num(cv, "user_v")?,
                    omega: num(cw, "user_omega")?,
                    assist,
                    connected: true,
                },
            ));
        }
        if rows.is_empty() {
            return Err(InputError::new(path, "the replay log has no rows"));
        }
        Ok(Self { rows, next: 0 })
    }
}

impl Replay {
    /// Replays `rows` of (time from the start, command), in time order: at each control tick
    /// the latest command whose time has come; 0.1 s after the last one, a stop. `None`
    /// without rows.
    pub fn from_commands(rows: Vec<(f32, UserCommand)>) -> Option<Self> {
        (!rows.is_empty()).then_some(Self { rows, next: 0 })
    }

    /// The time of the last command, s.
    pub fn duration(&self) -> f32 {
        self.rows.last().map_or(0.0, |r| r.0)
    }
}

impl UserModel for Replay {
    fn name(&self) -> &str {
        "replay"
    }

    fn command(&mut self, obs: &UserObservation) -> UserCommand {
        while self.next + 1 < self.rows.len() && self.rows[self.next + 1].0 <= obs.t + 1e-4 {
            self.next += 1;
        }
        if obs.t > self.rows.last().map(|r| r.0).unwrap_or(0.0) + 0.1 {
            return UserCommand {
                connected: true,
                ..Default::default()
            };
        }
        self.rows[self.next].1
    }
}
