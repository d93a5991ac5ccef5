//! Arbitration: which command drives the chair this control tick.
//!
//! - No active plan (assistance off, no doorway, goal reached): the user drives, or the
//!   chair stops when the user's device is unusable.
//! - A plan whose planner stopped (no path, no feasible trajectory, bad goal or pose): the
//!   chair stops (β = 0).
//! - An active, driving plan and no usable user command: the planner alone (β = 0).
//! - A manoeuvre of the assistance's own (the look-around's turn in place, the back-up
//!   before "stuck"): the planner alone (β = 0). Its safety check is made for the
//!   manoeuvre alone (a turn where the chair stands, a straight reverse); a blend would add
//!   the user's forward speed to a motion that was checked without it. Blending the
//!   back-up with a user pushing forward turned the reverse into an approach: in unguarded
//!   stress runs it was the last command before most contacts.
//! - Otherwise the chosen blender (`crate::blend`), with σ from the learned model for the
//!   variance blender (and the one constant σ for the constant-σ ablation).
//!
//! The safety guard ([`super::guard`]) is applied afterwards by the caller.

use crate::blend::{BlendInputs, BlendMode, BlendOutput, BlendParams, blend};
use crate::chair::Twist;
use crate::learning::VarianceModel;
use crate::perception::features::Features;
use crate::planner::{PlanOutput, PlannerStatus};

/// Who drives the chair at a control tick (what a collision is attributed to).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Driver {
    /// The user's command alone (assistance off, no doorway, goal reached, the `user`
    /// blender), or a stop for an unusable device.
    #[default]
    User,
    /// The planner's command alone (the `planner` blender, no usable user command, a
    /// stopped planner, the look-around's turn, a back-up, the guard's override, a stuck
    /// stop).
    Planner,
    /// A blend of the two.
    Blend,
}

impl Driver {
    /// The name in logs and metrics (`user`, `planner`, `blend`).
    pub fn name(self) -> &'static str {
        match self {
            Driver::User => "user",
            Driver::Planner => "planner",
            Driver::Blend => "blend",
        }
    }
}

/// Everything arbitration reads.
#[derive(Debug, Clone, Copy)]
pub struct ArbiterInputs<'a> {
    /// The user's command, `None` when the device is disconnected or its command unusable.
    pub user: Option<Twist>,
    /// The planner's latest output while assistance is active, else `None`.
    pub plan: Option<PlanOutput>,
    /// `plan` is a manoeuvre the user's command may not mix into (the look-around's turn in
    /// place, checked for a chair turning where it stands; the back-up, checked as a
    /// straight reverse): it drives alone.
    pub manoeuvre: bool,
    pub mode: BlendMode,
    pub params: &'a BlendParams,
    /// The learned model (the variance blender's σ); ignored by the other blenders.
    pub model: Option<&'a VarianceModel>,
    pub features: Features,
    /// The chair's executed forward speed, m/s.
    pub speed: f32,
    /// The chair's top forward speed, m/s.
    pub max_speed: f32,
}

/// The arbitration's result: the blend (command, β, σᵗ, Δω), GMR's (σ_l, σ_r) when it was
/// queried this tick, and the planner's command when a blend between user and planner ran
/// (what the safety guard falls back to).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arbitration {
    pub blend: BlendOutput,
    pub sigma: Option<(f32, f32)>,
    pub planner: Option<Twist>,
    /// Who drives.
    pub driver: Driver,
}

/// Decides the drive command (see the module docs for the rules).
pub fn arbitrate(x: &ArbiterInputs) -> Arbitration {
    let Some(plan) = x.plan else {
        let command = x.user.unwrap_or(Twist::ZERO);
        return Arbitration {
            blend: BlendOutput {
                command,
                beta: 1.0,
                sigma_t: f32::INFINITY,
                delta_omega: 0.0,
            },
            sigma: None,
            planner: None,
            driver: Driver::User,
        };
    };
    if plan.status != PlannerStatus::Driving {
        return Arbitration {
            blend: BlendOutput {
                command: Twist::ZERO,
                beta: 0.0,
                sigma_t: 0.0,
                delta_omega: 0.0,
            },
            sigma: None,
            planner: None,
            driver: Driver::Planner,
        };
    }
    let planner = Twist::new(plan.v, plan.omega);
    let user = x.user.filter(|_| !x.manoeuvre);
    let Some(user) = user else {
        return Arbitration {
            blend: BlendOutput {
                command: planner,
                beta: 0.0,
                sigma_t: 0.0,
                delta_omega: 0.0,
            },
            sigma: None,
            planner: None,
            driver: Driver::Planner,
        };
    };
    let f = x.features;
    let sigma = match (x.model, x.mode) {
        (Some(m), BlendMode::Variance) => {
            let [l, r] = m.sigma([f.d_l, f.d_f, f.d_r, x.speed]);
            (l, r)
        }
        (_, BlendMode::Constant) => (x.params.constant_sigma, x.params.constant_sigma),
        _ => (0.0, 0.0),
    };
    let inputs = BlendInputs {
        user,
        planner,
        sigma_l: sigma.0,
        sigma_r: sigma.1,
        nearest_obstacle: f.d_l.min(f.d_f).min(f.d_r),
        speed: x.speed,
        max_speed: x.max_speed,
    };
    Arbitration {
        blend: blend(x.mode, &inputs, x.params),
        sigma: Some(sigma),
        planner: Some(planner),
        driver: match x.mode {
            BlendMode::Planner => Driver::Planner,
            BlendMode::User => Driver::User,
            _ => Driver::Blend,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(user: Option<Twist>, plan: Option<PlanOutput>) -> ArbiterInputs<'static> {
        static PARAMS: std::sync::LazyLock<BlendParams> =
            std::sync::LazyLock::new(BlendParams::default);
        ArbiterInputs {
            user,
            plan,
            manoeuvre: false,
            mode: BlendMode::Distance,
            params: &PARAMS,
            model: None,
            features: Features {
                d_l: 0.5,
                d_f: 2.0,
                d_r: 0.5,
            },
            speed: 0.4,
            max_speed: 1.0,
        }
    }

    fn plan(status: PlannerStatus) -> PlanOutput {
        PlanOutput {
            v: 0.5,
            omega: -0.2,
            status,
        }
    }

    #[test]
    fn without_a_plan_the_user_drives_or_the_chair_stops() {
        let u = Twist::new(0.3, 0.1);
        let a = arbitrate(&inputs(Some(u), None));
        assert_eq!((a.blend.command, a.blend.beta), (u, 1.0));
        assert_eq!(arbitrate(&inputs(None, None)).blend.command, Twist::ZERO);
    }

    #[test]
    fn a_stopped_planner_stops_the_chair_whatever_the_user_does() {
        for s in [
            PlannerStatus::NoPath,
            PlannerStatus::NoFeasibleTrajectory,
            PlannerStatus::InvalidGoal,
            PlannerStatus::InvalidPose,
            PlannerStatus::GoalReached,
        ] {
            let a = arbitrate(&inputs(Some(Twist::new(1.0, 0.0)), Some(plan(s))));
            assert_eq!((a.blend.command, a.blend.beta), (Twist::ZERO, 0.0), "{s:?}");
        }
    }

    #[test]
    fn a_lost_user_leaves_the_planner_alone_and_a_present_one_is_blended() {
        let p = plan(PlannerStatus::Driving);
        let a = arbitrate(&inputs(None, Some(p)));
        assert_eq!(
            (a.blend.command, a.blend.beta),
            (Twist::new(0.5, -0.2), 0.0)
        );
        let b = arbitrate(&inputs(Some(Twist::new(0.5, 0.4)), Some(p)));
        assert_eq!(b.planner, Some(Twist::new(0.5, -0.2)));
        assert!(b.blend.beta > 0.0 && b.blend.beta < 1.0, "{b:?}");
        assert_eq!(b.sigma, Some((0.0, 0.0)));
    }

    #[test]
    fn a_manoeuvre_drives_alone_whatever_the_user_does_in_every_blender() {
        let p = PlanOutput {
            v: 0.0,
            omega: 0.5,
            status: PlannerStatus::Driving,
        };
        for mode in [
            BlendMode::Distance,
            BlendMode::Variance,
            BlendMode::Constant,
            BlendMode::User,
            BlendMode::Planner,
        ] {
            let mut x = inputs(Some(Twist::new(1.0, -0.3)), Some(p));
            x.mode = mode;
            x.manoeuvre = true;
            let a = arbitrate(&x);
            assert_eq!(a.blend.command, Twist::new(0.0, 0.5), "{mode:?}");
            assert_eq!((a.blend.beta, a.driver), (0.0, Driver::Planner), "{mode:?}");
        }
    }
}
