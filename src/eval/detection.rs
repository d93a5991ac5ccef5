//! The detection survey (issue 13's acceptance: "detection ≥ 95 % of doors within 4 m whose
//! centre is ≤ 45° off the heading at the request; 0 goals on the negatives"): each scene is
//! run in the full simulation with the button held from the first tick, the detector as
//! the goal source, the planner alone driving and a user who gives no command, until a goal
//! is found or [`SurveyParams::seconds`] pass. A goal counts as the scene's door when the
//! tracked doorway's centre lies within [`SurveyParams::match_distance_m`] of the target's.
//!
//! Everything the chair does before the goal (the look-around included) is part of what is
//! measured; nothing after it is.

use std::sync::Arc;

use serde::Serialize;

use crate::blend::BlendMode;
use crate::geom::wrap_angle;
use crate::input::UserSpec;
use crate::scene::Scene;
use crate::sim::{AssistConfig, AssistState, DoorwaySource, Sim, SimConfig, SimError};

/// How a scene is surveyed. Each is a named parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurveyParams {
    /// Longest the button is held waiting for a goal, s (a ±60° look-around at the
    /// look-around's turn rate, with the detector's 2 Hz re-detections, takes under 10 s).
    pub seconds: f32,
    /// A goal is the target's when its doorway's centre lies within this of the target's
    /// centre, m (the tracker's gate).
    pub match_distance_m: f32,
    /// The acceptance counts targets within this of the chair at the request, m (issue 13).
    pub scope_distance_m: f32,
    /// ... whose centre lies within this of the chair's heading, degrees (issue 13).
    pub scope_bearing_deg: f32,
}

impl Default for SurveyParams {
    fn default() -> Self {
        Self {
            seconds: 12.0,
            match_distance_m: 0.4,
            scope_distance_m: 4.0,
            scope_bearing_deg: 45.0,
        }
    }
}

/// What the survey saw in one scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DetectionCase {
    /// The scene's name.
    pub scene: String,
    /// Whether the scene has an open target doorway.
    pub has_target: bool,
    /// Distance from the chair's start to the target's centre, m.
    pub target_distance_m: Option<f32>,
    /// Bearing of the target's centre off the start heading, degrees (absolute).
    pub target_bearing_deg: Option<f32>,
    /// Whether the target is in the acceptance's scope (distance and bearing).
    pub in_scope: bool,
    /// When the first goal was given, s.
    pub goal_at_s: Option<f32>,
    /// Whether that goal is the target's (see [`SurveyParams::match_distance_m`]).
    pub goal_is_target: bool,
    /// The goal's doorway centre's distance from the target's, m.
    pub centre_error_m: Option<f32>,
    /// Whether the chair looked around before the goal (or before giving up).
    pub looked: bool,
    /// The reason assistance gave when no goal came.
    pub reason: Option<String>,
}

/// Surveys one scene (see the module docs) with `config`'s detector, tracker and perception
/// (its blender, goal source and user are replaced).
pub fn survey_scene(
    scene: Arc<Scene>,
    config: &SimConfig,
    params: &SurveyParams,
) -> Result<DetectionCase, SimError> {
    let truth = scene.truth.filter(|t| !t.closed);
    let start = config.start.unwrap_or(scene.start);
    let camera_rel = truth.map(|t| {
        let rel = t.center - start.position();
        (
            rel.length(),
            wrap_angle(rel.to_angle() - start.theta).to_degrees().abs(),
        )
    });
    let in_scope = camera_rel
        .is_some_and(|(d, b)| d <= params.scope_distance_m && b <= params.scope_bearing_deg);
    let config = SimConfig {
        assist: AssistConfig {
            mode: BlendMode::Planner,
            doorway_source: DoorwaySource::Detector,
            ..config.assist.clone()
        },
        ..config.clone()
    };
    let idle = UserSpec::parse("idle", None, None, None)
        .and_then(|s| s.build())
        .map_err(|e| SimError::Config(e.to_string()))?;
    let name = scene.name().to_string();
    let mut sim = Sim::new(scene, config, idle)?;
    let mut looked = false;
    let mut goal_at = None;
    while sim.time() < params.seconds {
        sim.step();
        let a = sim.assistance();
        looked |= a.state == AssistState::Looking;
        if a.goal.is_some() {
            goal_at = Some(sim.time());
            break;
        }
    }
    let a = sim.assistance();
    let centre_error = goal_at
        .and(a.last_doorway)
        .zip(truth)
        .map(|(d, t)| d.center.distance(t.center));
    Ok(DetectionCase {
        scene: name,
        has_target: truth.is_some(),
        target_distance_m: camera_rel.map(|c| c.0),
        target_bearing_deg: camera_rel.map(|c| c.1),
        in_scope,
        goal_at_s: goal_at,
        goal_is_target: centre_error.is_some_and(|e| e <= params.match_distance_m),
        centre_error_m: centre_error,
        looked,
        reason: goal_at
            .is_none()
            .then(|| a.reason.map(|r| r.to_string()))
            .flatten(),
    })
}

/// The survey's figures for one group of scenes (a family, or all).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct DetectionTally {
    /// Scenes.
    pub scenes: usize,
    /// Scenes with a target in scope ...
    pub in_scope: usize,
    /// ... of which the target was found.
    pub in_scope_found: usize,
    /// Scenes with a target (in scope or not) whose target was found.
    pub found: usize,
    /// Scenes with a target.
    pub with_target: usize,
    /// Goals that were not the target's (on a positive scene: another doorway or a wrong one).
    pub wrong_goals: usize,
    /// Goals on scenes without a target (must be 0).
    pub negative_goals: usize,
    /// Negative scenes.
    pub negatives: usize,
}

impl DetectionTally {
    /// Adds one case.
    pub fn add(&mut self, c: &DetectionCase) {
        self.scenes += 1;
        if c.has_target {
            self.with_target += 1;
            self.found += c.goal_is_target as usize;
            self.wrong_goals += (c.goal_at_s.is_some() && !c.goal_is_target) as usize;
            if c.in_scope {
                self.in_scope += 1;
                self.in_scope_found += c.goal_is_target as usize;
            }
        } else {
            self.negatives += 1;
            self.negative_goals += c.goal_at_s.is_some() as usize;
        }
    }

    /// The in-scope detection rate (1 when nothing is in scope).
    pub fn in_scope_rate(&self) -> f32 {
        if self.in_scope == 0 {
            1.0
        } else {
            self.in_scope_found as f32 / self.in_scope as f32
        }
    }
}
