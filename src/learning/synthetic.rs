//! Synthetic demonstrations for tests, benchmarks and examples — not a teacher.
//!
//! Each synthetic demonstration drives straight from open space towards a doorway: the
//! features shrink from about 2.5 m to [`TIGHT_DISTANCE`] while the chair keeps its speed
//! class (slow or moderate, alternating). The angular speed is drawn around zero with a
//! spread that follows the paper's expectation (Sec. III-A) — narrower in tight spaces and at
//! higher speed:
//!
//! σ_ω(d, v) = [`OPEN_SIGMA`] · (0.2 + 0.8·openness(d)) · (1 − 0.8·v / 0.7),
//!
//! with openness(d) = clamp((min(d_l, d_r) − 0.45) / 2, 0, 1). Learning from these samples
//! must therefore give a GMR σ that is smaller near the door and at moderate speed.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::demo::{Demo, DemoMeta, DemoRow, DemoSource, SpeedClass};
use crate::geom::Pose2;

/// Spread of ω in open space at zero speed, rad/s.
pub const OPEN_SIGMA: f64 = 0.5;

/// The side distance at the doorway, m.
pub const TIGHT_DISTANCE: f64 = 0.45;

/// Speed of slow demonstrations, m/s.
pub const SLOW_SPEED: f64 = 0.25;

/// Speed of moderate demonstrations, m/s.
pub const MODERATE_SPEED: f64 = 0.6;

/// Tick of the synthetic recordings, s.
pub const DT: f64 = 0.1;

/// The spread of the synthetic angular speed at side distance `d_side` and speed `v`.
pub fn omega_sigma(d_side: f64, v: f64) -> f64 {
    let openness = ((d_side - TIGHT_DISTANCE) / 2.0).clamp(0.0, 1.0);
    OPEN_SIGMA * (0.2 + 0.8 * openness) * (1.0 - 0.8 * v / 0.7)
}

/// `n_demos` synthetic demonstrations of `rows` rows each, from `seed`. Even-numbered ones
/// are slow, odd-numbered ones moderate.
pub fn demos(n_demos: usize, rows: usize, seed: u64) -> Vec<Demo> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let unit = Normal::new(0.0, 1.0).expect("a unit normal is valid");
    (0..n_demos)
        .map(|i| {
            let (class, speed) = if i % 2 == 0 {
                (SpeedClass::Slow, SLOW_SPEED)
            } else {
                (SpeedClass::Moderate, MODERATE_SPEED)
            };
            let mut meta = DemoMeta::new(
                "synthetic",
                Pose2::new(0.0, 0.3, std::f32::consts::FRAC_PI_2),
                class,
                DemoSource::Teacher,
            );
            meta.seed = Some(seed);
            meta.notes = format!("synthetic demonstration {i}");
            let offset: f64 = rng.random_range(-0.2..0.2);
            let rows = (0..rows)
                .map(|r| {
                    let s = r as f64 / (rows.max(2) - 1) as f64;
                    let mut g = || unit.sample(&mut rng);
                    let open = 2.0 * (1.0 - s);
                    let d_l = TIGHT_DISTANCE + open + offset + 0.05 * g();
                    let d_r = TIGHT_DISTANCE + open - offset + 0.05 * g();
                    let d_f = 0.5 + 2.5 * (1.0 - s) + 0.05 * g();
                    let v = speed + 0.03 * g();
                    let omega = omega_sigma(d_l.min(d_r), v) * g();
                    let pose = Pose2::new(0.0, (0.3 + 3.0 * s) as f32, std::f32::consts::FRAC_PI_2);
                    let features = [d_l, d_f, d_r].map(|d| d.max(0.05) as f32);
                    DemoRow::from_state(
                        r as f64 * DT,
                        pose,
                        [speed as f32, omega as f32],
                        [v as f32, omega as f32],
                        features,
                    )
                })
                .collect();
            Demo {
                name: format!("synthetic_{i:02}"),
                path: format!("synthetic_{i:02}.csv").into(),
                meta,
                rows,
            }
        })
        .collect()
}
