//! Depth noise of the camera: the axial noise model of Nguyen, Izadi & Lovell (2012), the
//! Kinect's disparity quantisation, and the order-independent Gaussian samples the ray
//! caster draws them from.

use serde::{Deserialize, Serialize};

/// Axial (along the optical axis) depth noise of a Kinect v1, after Nguyen, Izadi & Lovell,
/// "Modeling Kinect sensor noise for improved 3D reconstruction and tracking" (3DIMPVT 2012):
/// σ_z(z) = base + quadratic·(z − offset)².
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct AxialNoise {
    /// Whether noise is added at all (tests of exact geometry switch it off).
    pub enabled: bool,
    /// Constant part of σ_z, metres (Nguyen et al.: 1.2 mm).
    pub sigma_base_m: f32,
    /// Quadratic coefficient of σ_z, metres per square metre (Nguyen et al.: 1.9 mm/m²).
    pub sigma_quadratic_per_m: f32,
    /// Depth at which the quadratic term vanishes, metres (Nguyen et al.: 0.4 m).
    pub sigma_offset_m: f32,
}

impl Default for AxialNoise {
    fn default() -> Self {
        Self {
            enabled: true,
            sigma_base_m: 0.0012,
            sigma_quadratic_per_m: 0.0019,
            sigma_offset_m: 0.4,
        }
    }
}

impl AxialNoise {
    /// The standard deviation σ_z of the depth noise at optical depth `z` (metres), whether
    /// or not noise is enabled.
    #[inline]
    pub fn sigma(&self, z: f32) -> f32 {
        let d = z - self.sigma_offset_m;
        self.sigma_base_m + self.sigma_quadratic_per_m * d * d
    }
}

/// Depth quantisation of a structured-light camera: the Kinect measures disparity in steps
/// of 1/8 pixel, so depth comes in steps that grow with the square of the depth,
/// Δz = step·z²/(focal·baseline) (Khoshelham & Elberink 2012: about 2.9 mm at 1 m and
/// 4.6 cm at 4 m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DisparityQuantisation {
    /// Whether depth is quantised at all.
    pub enabled: bool,
    /// Focal length of the IR camera in its native 640-pixel image, pixels (Kinect v1: 580).
    pub focal_px: f32,
    /// Baseline between the IR projector and the IR camera, metres (Kinect v1: 7.5 cm).
    pub baseline_m: f32,
    /// Disparity step, pixels (Kinect v1: 1/8 pixel).
    pub step_px: f32,
}

impl Default for DisparityQuantisation {
    fn default() -> Self {
        Self {
            enabled: true,
            focal_px: 580.0,
            baseline_m: 0.075,
            step_px: 0.125,
        }
    }
}

impl DisparityQuantisation {
    /// Size of one depth step at depth `z`, metres.
    pub fn step_at(&self, z: f32) -> f32 {
        self.step_px * z * z / (self.focal_px * self.baseline_m)
    }

    /// Depth `z` rounded to the nearest representable disparity (infinite when the
    /// disparity rounds to zero).
    pub fn quantise(&self, z: f32) -> f32 {
        let k = self.focal_px * self.baseline_m;
        let d = ((k / z) / self.step_px).round() * self.step_px;
        if d > 0.0 { k / d } else { f32::INFINITY }
    }
}

/// Standard normal samples as a pure function of (seed, index): a SplitMix64 hash of the
/// pair picks a point on a piecewise-linear inverse normal CDF with [`GAUSS_CELLS`] cells
/// (exact quantiles at the cell edges, so the distribution is the normal one truncated at
/// about ±3.9σ). Four times faster than a Ziggurat draw and order-independent.
pub(super) struct GaussianTable {
    /// The quantiles at the cell edges (a fixed-size array: a 12-bit cell index and the
    /// next one are always in bounds, so the lookups carry no checks).
    q: Box<[f32; GAUSS_CELLS + 1]>,
}

/// Cells of the tabulated inverse normal CDF.
const GAUSS_CELLS: usize = 4096;

pub(super) fn gaussian_table() -> &'static GaussianTable {
    static TABLE: std::sync::OnceLock<GaussianTable> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let n = GAUSS_CELLS;
        let mut q: Vec<f32> = (0..=n)
            .map(|j| inverse_normal_cdf(j as f64 / n as f64) as f32)
            .collect();
        // The two open tail cells end at the quantiles of a quarter cell.
        q[0] = inverse_normal_cdf(0.25 / n as f64) as f32;
        q[n] = -q[0];
        let q = q
            .into_boxed_slice()
            .try_into()
            .expect("GAUSS_CELLS + 1 quantiles");
        GaussianTable { q }
    })
}

impl GaussianTable {
    /// One standard normal sample for (seed, index).
    #[cfg(test)]
    fn sample(&self, seed: u64, i: u64) -> f32 {
        self.sample2(seed, i).0
    }

    /// Two independent standard normal samples for (seed, index), from one 64-bit hash:
    /// each half gives a 12-bit cell and a 20-bit position inside it.
    #[inline]
    pub(super) fn sample2(&self, seed: u64, i: u64) -> (f32, f32) {
        let hsh = splitmix64(seed ^ i.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let pick = |x: u32| {
            let cell = (x >> 20) as usize; // 12 bits: 0..4096
            let frac = (x & 0xF_FFFF) as f32 * (1.0 / 1_048_576.0);
            let (a, b) = (self.q[cell], self.q[cell + 1]);
            a + (b - a) * frac
        };
        (pick((hsh >> 32) as u32), pick(hsh as u32))
    }
}

fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Inverse of the standard normal CDF (Acklam's rational approximation, relative error
/// below 1.2e-9); ±infinity at 0 and 1.
fn inverse_normal_cdf(p: f64) -> f64 {
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383_577_518_672_69e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let plow = 0.02425;
    if p < plow {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - plow {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -inverse_normal_cdf(1.0 - p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_table_has_unit_variance() {
        let t = gaussian_table();
        let n = 200_000u64;
        let (mut s1, mut s2, mut max) = (0.0f64, 0.0f64, 0.0f32);
        for i in 0..n {
            let x = t.sample(42, i);
            s1 += x as f64;
            s2 += (x * x) as f64;
            max = max.max(x.abs());
        }
        let mean = s1 / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "variance {var}");
        assert!(max > 3.0 && max < 3.95, "max {max}");
        assert!((inverse_normal_cdf(0.975) - 1.959964).abs() < 1e-5);
    }

    #[test]
    fn quantisation_is_idempotent_and_close() {
        let q = DisparityQuantisation::default();
        for z in [0.9f32, 1.7, 2.5, 3.9] {
            let a = q.quantise(z);
            assert!((a - z).abs() <= 0.5 * q.step_at(z) * 1.05, "{z} -> {a}");
            assert!((q.quantise(a) - a).abs() < 1e-4);
        }
    }
}
