//! The EM inner loop: one pass over the data that computes the log-likelihood and
//! accumulates the M-step statistics, vectorised across samples.
//!
//! The centred samples are stored in blocks of [`LANES`] samples, dimension by dimension,
//! so every operation of the E-step runs on all lanes of a block at once and the compiler
//! turns it into SIMD instructions. The exponential is a polynomial that vectorises (libm's
//! does not), and the logarithm is taken of a running product of the samples' normalisers,
//! once every few hundred samples. Every lane is computed with the same operations in the
//! same order, and the lane sums are reduced in a fixed order, so the result does not depend
//! on the SIMD width. Where the CPU has fused multiply-add (x86-64 with AVX2 or AVX-512 and
//! FMA, chosen at run time; every aarch64 CPU) the kernel uses it, which is faster and rounds
//! less; CPUs without it compute a·b + c in two roundings. A fit is therefore reproducible
//! bit for bit on every CPU of the same kind, and differs between the two kinds only in the
//! last digits.

// Indexed loops over the lanes are the point of this module: they are what vectorises.
#![allow(clippy::needless_range_loop)]

use super::em::Acc;
use super::mixture::Prepared;
use super::{DIM, Sample, TRI};

/// Samples per block.
pub(super) const LANES: usize = 8;

type Lane = [f64; LANES];

/// How the kernel computes a·b + c: fused (one rounding) or as a product then a sum.
trait MulAdd {
    fn mul_add(a: f64, b: f64, c: f64) -> f64;
}

/// a·b + c with one rounding: only where the CPU has an FMA instruction.
struct Fused;

impl MulAdd for Fused {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}

/// a·b + c with two roundings.
#[allow(dead_code)]
struct Separate;

impl MulAdd for Separate {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

/// Centred samples in blocks of [`LANES`], padded with weight-0 copies of the last sample.
pub(super) struct Blocks {
    x: Vec<[Lane; DIM]>,
    weight: Vec<Lane>,
}

impl Blocks {
    pub(super) fn new(data: &[Sample]) -> Self {
        let n = data.len();
        let nb = n.div_ceil(LANES);
        let mut x = vec![[[0.0; LANES]; DIM]; nb];
        let mut weight = vec![[0.0; LANES]; nb];
        for b in 0..nb {
            for l in 0..LANES {
                let i = b * LANES + l;
                let (sample, w) = if i < n {
                    (&data[i], 1.0)
                } else {
                    (&data[n - 1], 0.0)
                };
                for j in 0..DIM {
                    x[b][j][l] = sample[j];
                }
                weight[b][l] = w;
            }
        }
        Self { x, weight }
    }
}

/// Per-lane M-step statistics of one component.
#[derive(Clone)]
pub(super) struct LaneAcc {
    weight: Lane,
    first: [Lane; DIM],
    second: [Lane; TRI],
}

impl LaneAcc {
    pub(super) const ZERO: LaneAcc = LaneAcc {
        weight: [0.0; LANES],
        first: [[0.0; LANES]; DIM],
        second: [[0.0; LANES]; TRI],
    };

    /// The statistics summed over lanes, in lane order.
    fn reduce(&self) -> Acc {
        let sum = |v: &Lane| v.iter().fold(0.0, |a, b| a + b);
        Acc {
            weight: sum(&self.weight),
            first: self.first.each_ref().map(sum),
            second: self.second.each_ref().map(sum),
        }
    }
}

/// Scratch space of one component for a pair of blocks: the log-densities, then the
/// responsibilities.
#[derive(Clone)]
pub(super) struct Scratch {
    lp: [Lane; 2],
}

impl Scratch {
    pub(super) const ZERO: Scratch = Scratch {
        lp: [[0.0; LANES]; 2],
    };
}

/// Below this exponent a responsibility is taken as exactly 0 (e^−460 ≈ 1e-200). Keeping
/// responsibilities far from the subnormal range keeps every product in the M-step sums
/// normal: subnormal arithmetic is many times slower on x86 CPUs, and such terms cannot
/// change a sum of numbers of order 1 anyway.
const EXP_CUTOFF: f64 = -460.0;

/// e^x for x ≤ 0 in every lane, to about 1e-15 relative; 0 below [`EXP_CUTOFF`]. Range
/// reduction x = k·ln 2 + r with |r| ≤ ½ ln 2, then a degree-13 Taylor polynomial
/// (truncation error below 1e-17) and a scale by 2^k built from the exponent bits. Each
/// step is a separate loop over the lanes, so it vectorises.
#[inline(always)]
fn exp_nonpositive<M: MulAdd>(x: &Lane) -> Lane {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // 1.5·2⁵²: adding it rounds to an integer held in the low mantissa bits.
    const SHIFTER: f64 = 6_755_399_441_055_744.0;
    const C: [f64; 14] = [
        1.0,
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let mut xc = [0.0; LANES];
    let mut t = [0.0; LANES];
    let mut r = [0.0; LANES];
    for l in 0..LANES {
        xc[l] = if x[l] < EXP_CUTOFF { EXP_CUTOFF } else { x[l] };
        t[l] = M::mul_add(xc[l], LOG2E, SHIFTER);
        let k = t[l] - SHIFTER;
        r[l] = M::mul_add(-k, LN2_LO, M::mul_add(-k, LN2_HI, xc[l]));
    }
    let mut p = [C[13]; LANES];
    for c in C[..13].iter().rev() {
        for l in 0..LANES {
            p[l] = M::mul_add(p[l], r[l], *c);
        }
    }
    let mut out = [0.0; LANES];
    for l in 0..LANES {
        let k = t[l].to_bits().wrapping_sub(SHIFTER.to_bits());
        let scale = f64::from_bits(k.wrapping_add(1023) << 52);
        out[l] = if x[l] < EXP_CUTOFF { 0.0 } else { p[l] * scale };
    }
    out
}

/// One E-step pass: returns the total log-likelihood under `prepared` and fills `acc` (one per
/// component, reset first) with the statistics around each component's mean.
pub(super) fn e_step(
    blocks: &Blocks,
    prepared: &[Prepared],
    acc: &mut [LaneAcc],
    scratch: &mut [Scratch],
) -> (f64, Vec<Acc>) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        if has!("avx512f") && has!("fma") {
            // SAFETY: the CPU supports AVX-512F and FMA, checked just above.
            return unsafe { e_step_avx512(blocks, prepared, acc, scratch) };
        }
        if has!("avx2") && has!("fma") {
            // SAFETY: the CPU supports AVX2 and FMA, checked just above.
            return unsafe { e_step_avx2(blocks, prepared, acc, scratch) };
        }
        e_step_impl::<Separate>(blocks, prepared, acc, scratch)
    }
    #[cfg(target_arch = "aarch64")]
    {
        e_step_impl::<Fused>(blocks, prepared, acc, scratch)
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    {
        e_step_impl::<Separate>(blocks, prepared, acc, scratch)
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
fn e_step_avx512(
    blocks: &Blocks,
    prepared: &[Prepared],
    acc: &mut [LaneAcc],
    scratch: &mut [Scratch],
) -> (f64, Vec<Acc>) {
    e_step_impl::<Fused>(blocks, prepared, acc, scratch)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn e_step_avx2(
    blocks: &Blocks,
    prepared: &[Prepared],
    acc: &mut [LaneAcc],
    scratch: &mut [Scratch],
) -> (f64, Vec<Acc>) {
    e_step_impl::<Fused>(blocks, prepared, acc, scratch)
}

#[inline(always)]
fn e_step_impl<M: MulAdd>(
    blocks: &Blocks,
    prepared: &[Prepared],
    acc: &mut [LaneAcc],
    scratch: &mut [Scratch],
) -> (f64, Vec<Acc>) {
    acc.iter_mut().for_each(|a| *a = LaneAcc::ZERO);
    let mut total = 0.0;
    let mut product = 1.0f64;
    // Blocks go in pairs: the E-step of each, then one pass over the accumulators that adds
    // both (in block order, so the sums are the same as one block at a time), which halves
    // the loads and stores of the accumulators.
    let nb = blocks.x.len();
    let mut b = 0;
    while b < nb {
        let pair = (nb - b).min(2);
        for h in 0..pair {
            let x = &blocks.x[b + h];
            let weight = &blocks.weight[b + h];
            let mut max = [f64::NEG_INFINITY; LANES];
            for (c, s) in prepared.iter().zip(scratch.iter_mut()) {
                let m = mahalanobis::<M>(c, x);
                let lp = &mut s.lp[h];
                for l in 0..LANES {
                    lp[l] = M::mul_add(-0.5, m[l], c.log_weight);
                    max[l] = if lp[l] > max[l] { lp[l] } else { max[l] };
                }
            }
            let mut sum = [0.0; LANES];
            for s in scratch.iter_mut() {
                let mut shifted = [0.0; LANES];
                for l in 0..LANES {
                    shifted[l] = s.lp[h][l] - max[l];
                }
                s.lp[h] = exp_nonpositive::<M>(&shifted);
                for l in 0..LANES {
                    sum[l] += s.lp[h][l];
                }
            }
            // ln Σ_k exp(lp − max) is taken of a running product of the sums (each lies in
            // [1, K]), flushed into `total` before it could overflow: one logarithm for many
            // samples.
            let mut max_sum = 0.0;
            let mut inv = [0.0; LANES];
            for l in 0..LANES {
                let valid = weight[l] > 0.0;
                product *= if valid { sum[l] } else { 1.0 };
                if product > 1e250 {
                    total += product.ln();
                    product = 1.0;
                }
                max_sum += if valid { max[l] } else { 0.0 };
                inv[l] = weight[l] / sum[l];
            }
            total += max_sum;
            // The responsibilities (0 in padding lanes).
            for s in scratch.iter_mut() {
                for l in 0..LANES {
                    s.lp[h][l] *= inv[l];
                }
            }
        }
        for (s, a) in scratch.iter().zip(acc.iter_mut()) {
            // A component with no responsibility anywhere in the pair adds exact zeros:
            // skipping it changes nothing. (Common in real demonstrations, where consecutive
            // samples turn the same way and lie on the same plane ω_l = 0 or ω_r = 0.)
            let zero = |r: &Lane| r.iter().all(|&v| v == 0.0);
            if pair == 2 {
                if !(zero(&s.lp[0]) && zero(&s.lp[1])) {
                    accumulate_pair::<M>(a, &s.lp[0], &blocks.x[b], &s.lp[1], &blocks.x[b + 1]);
                }
            } else if !zero(&s.lp[0]) {
                accumulate::<M>(a, &s.lp[0], &blocks.x[b]);
            }
        }
        b += pair;
    }
    total += product.ln();
    (total, acc.iter().map(LaneAcc::reduce).collect())
}

/// ‖L⁻¹(x − μ)‖² for every lane, computed as L⁻¹x − L⁻¹μ row by row of the packed
/// triangle. The rows are spelled out so that every loop has a constant trip count.
#[inline(always)]
fn mahalanobis<M: MulAdd>(c: &Prepared, x: &[Lane; DIM]) -> Lane {
    let mut m = [0.0; LANES];
    macro_rules! row {
        ($r:expr, $start:expr) => {{
            let mut z = [-c.offset[$r]; LANES];
            for col in 0..=$r {
                let coeff = c.linv[$start + col];
                for l in 0..LANES {
                    z[l] = M::mul_add(coeff, x[col][l], z[l]);
                }
            }
            for l in 0..LANES {
                m[l] = M::mul_add(z[l], z[l], m[l]);
            }
        }};
    }
    row!(0, 0);
    row!(1, 1);
    row!(2, 3);
    row!(3, 6);
    row!(4, 10);
    row!(5, 15);
    m
}

/// Adds one block's statistics to `a`: Σ r, Σ r x and Σ r x xᵀ (packed), for the
/// responsibilities `r`. A separate function, so that the compiler knows `a` and `x` do not
/// overlap and vectorises the lane loops.
#[inline(always)]
fn accumulate<M: MulAdd>(a: &mut LaneAcc, r: &Lane, x: &[Lane; DIM]) {
    let mut rx = [[0.0; LANES]; DIM];
    for l in 0..LANES {
        a.weight[l] += r[l];
    }
    for i in 0..DIM {
        for l in 0..LANES {
            rx[i][l] = r[l] * x[i][l];
            a.first[i][l] += rx[i][l];
        }
    }
    macro_rules! second_row {
        ($i:expr, $start:expr) => {
            for j in 0..=$i {
                for l in 0..LANES {
                    a.second[$start + j][l] =
                        M::mul_add(rx[$i][l], x[j][l], a.second[$start + j][l]);
                }
            }
        };
    }
    second_row!(0, 0);
    second_row!(1, 1);
    second_row!(2, 3);
    second_row!(3, 6);
    second_row!(4, 10);
    second_row!(5, 15);
}

/// [`accumulate`] for two blocks, block `x0` first: the same sums with each accumulator
/// loaded and stored once.
#[inline(always)]
fn accumulate_pair<M: MulAdd>(
    a: &mut LaneAcc,
    r0: &Lane,
    x0: &[Lane; DIM],
    r1: &Lane,
    x1: &[Lane; DIM],
) {
    let mut rx0 = [[0.0; LANES]; DIM];
    let mut rx1 = [[0.0; LANES]; DIM];
    for l in 0..LANES {
        a.weight[l] = (a.weight[l] + r0[l]) + r1[l];
    }
    for i in 0..DIM {
        for l in 0..LANES {
            rx0[i][l] = r0[l] * x0[i][l];
            rx1[i][l] = r1[l] * x1[i][l];
            a.first[i][l] = (a.first[i][l] + rx0[i][l]) + rx1[i][l];
        }
    }
    macro_rules! second_row {
        ($i:expr, $start:expr) => {
            for j in 0..=$i {
                for l in 0..LANES {
                    let once = M::mul_add(rx0[$i][l], x0[j][l], a.second[$start + j][l]);
                    a.second[$start + j][l] = M::mul_add(rx1[$i][l], x1[j][l], once);
                }
            }
        };
    }
    second_row!(0, 0);
    second_row!(1, 1);
    second_row!(2, 3);
    second_row!(3, 6);
    second_row!(4, 10);
    second_row!(5, 15);
}

/// Assigns every sample to the nearest of `centres` in the metric Σ_j w_j (x_j − c_j)²
/// (ties go to the lower index); returns whether any assignment changed.
pub(super) fn assign_nearest(
    blocks: &Blocks,
    centres: &[Sample],
    w: &Sample,
    assign: &mut [usize],
) -> bool {
    let mut changed = false;
    for (b, x) in blocks.x.iter().enumerate() {
        let mut best = [0usize; LANES];
        let mut best_d = [f64::INFINITY; LANES];
        for (k, c) in centres.iter().enumerate() {
            let mut d = [0.0; LANES];
            for j in 0..DIM {
                for l in 0..LANES {
                    let e = x[j][l] - c[j];
                    d[l] += w[j] * e * e;
                }
            }
            for l in 0..LANES {
                if d[l] < best_d[l] {
                    best_d[l] = d[l];
                    best[l] = k;
                }
            }
        }
        for (l, &nearest) in best.iter().enumerate() {
            if let Some(a) = assign.get_mut(b * LANES + l) {
                changed |= *a != nearest;
                *a = nearest;
            }
        }
    }
    changed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomial_exp_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..=46_000 {
            let x = -(i as f64) * 0.01;
            let b = x.exp();
            for a in [
                exp_nonpositive::<Separate>(&[x; LANES])[3],
                exp_nonpositive::<Fused>(&[x; LANES])[3],
            ] {
                if b > 1e-300 {
                    worst = worst.max(((a - b) / b).abs());
                }
            }
        }
        assert!(worst < 4e-15, "worst relative error {worst}");
        let special = exp_nonpositive::<Separate>(&[
            0.0,
            -800.0,
            f64::NEG_INFINITY,
            -1.0,
            -460.5,
            -459.0,
            -0.5,
            -1e-300,
        ]);
        assert_eq!(special[..3], [1.0, 0.0, 0.0]);
        assert!((special[3] - (-1f64).exp()).abs() < 1e-16);
        assert_eq!(special[4], 0.0);
        assert!(special[5] > 1e-200 && special[7] == 1.0);
    }
}
