//! Blending formulas against hand-computed values; every branch of Eq. 3.

use blendchair::blend::{BlendInputs, BlendMode, BlendParams, beta, blend, select_sigma};
use blendchair::chair::Twist;

fn inputs(user: Twist, planner: Twist) -> BlendInputs {
    BlendInputs {
        user,
        planner,
        sigma_l: 0.2,
        sigma_r: 0.05,
        nearest_obstacle: 0.8,
        speed: 0.5,
        max_speed: 1.0,
    }
}

#[test]
fn eq3_picks_sigma_by_the_planners_turn_then_the_users() {
    assert_eq!(
        select_sigma(-0.1, 0.5, 1.0, 2.0),
        Some(2.0),
        "planner right → σ_r"
    );
    assert_eq!(
        select_sigma(0.1, -0.5, 1.0, 2.0),
        Some(1.0),
        "planner left → σ_l"
    );
    assert_eq!(
        select_sigma(0.0, -0.5, 1.0, 2.0),
        Some(2.0),
        "planner straight, user right → σ_r"
    );
    assert_eq!(
        select_sigma(0.0, 0.5, 1.0, 2.0),
        Some(1.0),
        "planner straight, user left → σ_l"
    );
    assert_eq!(
        select_sigma(0.0, 0.0, 1.0, 2.0),
        None,
        "both straight → no σ needed"
    );
}

#[test]
fn eq2_edge_cases() {
    assert_eq!(beta(0.0, 0.0), 1.0, "Δω = 0 → user");
    assert_eq!(beta(0.3, 0.0), 0.0, "σ = 0 → planner");
    assert_eq!(beta(0.3, f32::NAN), 0.0, "bad σ → planner (safe side)");
    assert!((beta(0.3, 0.6) - (-0.5f32).exp()).abs() < 1e-7);
}

#[test]
fn variance_blend_by_hand() {
    // Planner turns right (ω_P = −0.2) → σ_r = 0.05 → σᵗ = 0.15; Δω = |0.4 − (−0.2)| = 0.6.
    let o = blend(
        BlendMode::Variance,
        &inputs(Twist::new(0.8, 0.4), Twist::new(0.4, -0.2)),
        &BlendParams::default(),
    );
    let b = (-0.6f32 / 0.15).exp();
    assert!((o.beta - b).abs() < 1e-7);
    assert!((o.sigma_t - 0.15).abs() < 1e-7);
    assert!((o.command.omega - ((1.0 - b) * -0.2 + b * 0.4)).abs() < 1e-6);
    assert!(
        (o.command.v - 0.6).abs() < 1e-6,
        "v is the mean of v_P and v_H"
    );
    // The σ multiplier is a parameter.
    let o1 = blend(
        BlendMode::Variance,
        &inputs(Twist::new(0.8, 0.4), Twist::new(0.4, -0.2)),
        &BlendParams {
            sigma_multiplier: 1.0,
            ..BlendParams::default()
        },
    );
    assert!((o1.beta - (-0.6f32 / 0.05).exp()).abs() < 1e-7);
    // Agreement gives the user full authority.
    let same = blend(
        BlendMode::Variance,
        &inputs(Twist::new(0.5, 0.3), Twist::new(0.5, 0.3)),
        &BlendParams::default(),
    );
    assert_eq!(same.beta, 1.0);
}

#[test]
fn distance_blend_by_hand() {
    // σᵗ = gain · d · v / v_max = 2 · 0.8 · 0.5 = 0.8; Δω = 1.0.
    let p = BlendParams {
        distance_gain: 2.0,
        ..BlendParams::default()
    };
    let o = blend(
        BlendMode::Distance,
        &inputs(Twist::new(0.5, 1.0), Twist::new(0.5, 0.0)),
        &p,
    );
    assert!((o.sigma_t - 0.8).abs() < 1e-6);
    assert!((o.beta - (-1.0f32 / 0.8).exp()).abs() < 1e-6);
    // Standing still: no flexibility.
    let still = BlendInputs {
        speed: 0.0,
        ..inputs(Twist::new(0.5, 1.0), Twist::new(0.5, 0.0))
    };
    assert_eq!(blend(BlendMode::Distance, &still, &p).beta, 0.0);
}

#[test]
fn user_and_planner_only() {
    let x = inputs(Twist::new(0.5, 1.0), Twist::new(0.3, -0.2));
    assert_eq!(
        blend(BlendMode::User, &x, &BlendParams::default()).command,
        Twist::new(0.5, 1.0)
    );
    assert_eq!(
        blend(BlendMode::Planner, &x, &BlendParams::default()).command,
        Twist::new(0.3, -0.2)
    );
    assert!(
        BlendMode::parse("nope")
            .unwrap_err()
            .contains("variance, distance, constant, user, planner")
    );
}

#[test]
fn constant_blend_uses_one_sigma_on_both_sides_whatever_the_model_says() {
    let p = BlendParams {
        constant_sigma: 0.25,
        ..BlendParams::default()
    };
    // The model's σ (0.2 left, 0.05 right) is ignored: both turns get 3 · 0.25.
    for planner in [Twist::new(0.5, 0.3), Twist::new(0.5, -0.3)] {
        let out = blend(
            BlendMode::Constant,
            &inputs(Twist::new(0.5, 0.0), planner),
            &p,
        );
        assert!((out.sigma_t - 0.75).abs() < 1e-6, "{out:?}");
        let beta = (-0.3f32 / 0.75).exp();
        assert!((out.beta - beta).abs() < 1e-6);
        assert!((out.command.omega - (1.0 - beta) * planner.omega).abs() < 1e-6);
    }
    // The variance blender with the same inputs tells the sides apart.
    let l = blend(
        BlendMode::Variance,
        &inputs(Twist::ZERO, Twist::new(0.5, 0.3)),
        &p,
    );
    let r = blend(
        BlendMode::Variance,
        &inputs(Twist::ZERO, Twist::new(0.5, -0.3)),
        &p,
    );
    assert!(l.sigma_t > r.sigma_t);
    assert_eq!(BlendMode::parse("constant"), Ok(BlendMode::Constant));
}

#[test]
fn blend_params_refuse_non_positive_sigma() {
    assert!(BlendParams::default().validate().is_ok());
    for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        let p = BlendParams {
            constant_sigma: bad,
            ..BlendParams::default()
        };
        assert!(p.validate().is_err(), "{bad}");
    }
}

/// The documented default of the constant-σ blender is what it says: the spread of ω over the
/// shipped demonstrations.
#[test]
fn default_constant_sigma_is_the_shipped_demonstrations_spread() {
    let demos = blendchair::learning::demo::load_demo_dir("assets/demos").unwrap();
    let spread =
        blendchair::eval::stats::omega_spread(&blendchair::learning::demo::samples(&demos))
            .unwrap();
    assert!(
        (f64::from(blendchair::blend::DEFAULT_CONSTANT_SIGMA) - spread).abs() < 0.005,
        "the shipped demonstrations' ω spread is {spread:.4}"
    );
}
