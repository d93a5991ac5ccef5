//! The ray caster: one depth frame of the 2.5-D scene, every pixel's ray exact, with the
//! noise and quantisation of [`super::noise`] applied in one row-major pass.

use std::ops::Range;

use glam::{Vec2, Vec3};
use rand::Rng;

use super::DepthCameraParams;
use super::noise::gaussian_table;
use super::solids::{Prepared, Shape};
use crate::geom::Pose2;
use crate::pointcloud::{NAN_POINT, PixelStatus, PointCloud};
use crate::scene::Scene;

/// Renders one depth frame of `scene` seen from a chair at `chair_pose` (world frame).
///
/// `params` should have passed [`DepthCameraParams::validate`]; a zero-size image gives an
/// empty cloud and a non-finite pose an all-`Dropout` one. The noise is a pure function of
/// one `u64` drawn from `rng` and the pixel index, so a frame is reproducible from the
/// state of `rng`.
pub fn capture(
    scene: &Scene,
    chair_pose: Pose2,
    params: &DepthCameraParams,
    rng: &mut impl Rng,
) -> PointCloud {
    let mut cloud = PointCloud::dropout(&params.camera_model());
    capture_into(scene, chair_pose, params, rng, &mut cloud);
    cloud
}

/// [`capture`] into an existing cloud, reusing its buffers (no allocation once sized).
///
/// How: every pixel's 3-D ray is exact. The floor's depth depends only on the image row.
/// The solids a pixel can hit are gathered per image column from their angular extent
/// seen from the camera (a pitched camera's rays in one column do not share one azimuth,
/// so each column takes the azimuth span of its top and bottom rows), sorted by distance.
/// For each candidate, the rows whose elevation can reach its height band at its distance
/// are found by bisection (elevation falls monotonically down a column while
/// |pitch| + vfov/2 < 90°), a candidate that cannot be nearer than what those rows already
/// hit is skipped, and the rest are swept in a branch-free loop: the 2-D entry/exit of the
/// ray's horizontal projection through the footprint (two slabs for rectangles), then the
/// side face at the entry if the ray's height is inside the solid's band there, else its
/// top or underside inside the interval. Noise, quantisation and range checks follow in
/// one row-major pass.
pub fn capture_into(
    scene: &Scene,
    chair_pose: Pose2,
    params: &DepthCameraParams,
    rng: &mut impl Rng,
    cloud: &mut PointCloud,
) {
    capture_columns_into(scene, chair_pose, params, rng, cloud, 0..params.width);
}

/// [`capture_into`] for a range of image columns only (a region of interest): the columns
/// of `columns`, widened to whole blocks of [`COLUMN_BLOCK`] columns, are rendered exactly
/// as a full frame renders them (the same rays, the same noise, the same draw from `rng`),
/// every other pixel is `Dropout`. Returns the columns rendered.
pub fn capture_columns_into(
    scene: &Scene,
    chair_pose: Pose2,
    params: &DepthCameraParams,
    rng: &mut impl Rng,
    cloud: &mut PointCloud,
    columns: Range<u32>,
) -> Range<u32> {
    let rendered = block_columns(columns, params.width);
    let (c0, c1) = (rendered.start as usize, rendered.end as usize);
    let cam = params.camera_model();
    let (w, h) = (params.width as usize, params.height as usize);
    let n = w * h;
    cloud.width = params.width;
    cloud.height = params.height;
    cloud.camera = cam;
    cloud.points.resize(n, NAN_POINT);
    cloud.status.resize(n, PixelStatus::Dropout);
    let seed = rng.next_u64();
    if n == 0 {
        return rendered;
    }
    if !chair_pose.is_finite()
        || !cam.fx.is_finite()
        || !cam.fy.is_finite()
        || !cam.origin.is_finite()
    {
        cloud.points.fill(NAN_POINT);
        cloud.status.fill(PixelStatus::Dropout);
        return rendered;
    }
    if c0 > 0 || c1 < w {
        for v in 0..h {
            for range in [v * w..v * w + c0, v * w + c1..(v + 1) * w] {
                cloud.points[range.clone()].fill(NAN_POINT);
                cloud.status[range].fill(PixelStatus::Dropout);
            }
        }
    }

    let (sp, cp) = cam.pitch.sin_cos();
    let oz = cam.origin.z;
    // Per-row constants: the ray of pixel (u, v) is (dx[v], −a[u], dz[v]) in the chair frame.
    let mut dx = Vec::with_capacity(h);
    let mut dz = Vec::with_capacity(h);
    let mut inv_dz = Vec::with_capacity(h);
    let mut floor_t = Vec::with_capacity(h);
    for v in 0..h {
        let b = (v as f32 + 0.5 - cam.cy) / cam.fy;
        let rx = cp + b * sp;
        let rz = sp - b * cp;
        dx.push(rx);
        dz.push(rz);
        inv_dz.push(1.0 / rz);
        floor_t.push(if rz < 0.0 { -oz / rz } else { f32::INFINITY });
    }
    let a_col: Vec<f32> = (0..w).map(|u| (u as f32 + 0.5 - cam.cx) / cam.fx).collect();
    let (dx_lo, dx_hi) = (dx[0].min(dx[h - 1]), dx[0].max(dx[h - 1]));

    // Solids relative to the camera, in the chair's orientation, nearest first.
    let cam_world = chair_pose.transform_point(cam.origin.truncate());
    let inv_rot = Vec2::from_angle(-chair_pose.theta);
    let to_cam = |p: Vec2| inv_rot.rotate(p - cam_world);
    let mut solids: Vec<Prepared> = scene
        .solids
        .iter()
        .filter_map(|s| Prepared::new(s, oz, to_cam))
        .collect();
    solids.sort_by(|a, b| a.dmin.total_cmp(&b.dmin));

    let noise = params.noise;
    let quant = params.quantisation;
    // Depth is focal·baseline/disparity; in disparity steps, qks / steps.
    let qks = quant.focal_px * quant.baseline_m / quant.step_px;
    let table = gaussian_table();
    let (min_r, max_r) = (cam.min_range, cam.max_range);
    let origin = cam.origin;

    // Columns are done in blocks: depths first (column by column), then points row by row
    // within the block, so that the output is written in contiguous runs.
    let mut block = vec![0.0f32; COLUMN_BLOCK * h];
    let mut tz = [f32::INFINITY; COLUMN_BLOCK];
    let mut g = [0.0f32; COLUMN_BLOCK];
    for u0 in (c0..c1).step_by(COLUMN_BLOCK) {
        let bw = COLUMN_BLOCK.min(w - u0);
        for j in 0..bw {
            let a = a_col[u0 + j];
            let col = &mut block[j * h..(j + 1) * h];
            // The azimuths of this column's rays span those of its top and bottom rows.
            let az0 = (-a).atan2(dx_lo);
            let az1 = (-a).atan2(dx_hi);
            let (az_lo, az_hi) = (
                az0.min(az1) - AZIMUTH_MARGIN_RAD,
                az0.max(az1) + AZIMUTH_MARGIN_RAD,
            );
            let hmax = (dx_hi * dx_hi + a * a).sqrt();
            col.copy_from_slice(&floor_t);
            for s in &solids {
                if !(s.full || (s.az_hi >= az_lo && s.az_lo <= az_hi)) {
                    continue;
                }
                let (v0, v1) = s.row_range(a, &dx, &dz);
                if v0 >= v1 {
                    continue;
                }
                let t_lb = s.dmin / hmax;
                if col[v0..v1].iter().all(|&b| b <= t_lb) {
                    continue; // Everything these rows could see of it is hidden.
                }
                let rows = v0..v1;
                match &s.shape {
                    Shape::Slabs { n, lo, hi } => sweep_slabs(
                        *n,
                        *lo,
                        *hi,
                        s.z_min - oz,
                        s.z_max - oz,
                        a,
                        &dx[rows.clone()],
                        &dz[rows.clone()],
                        &inv_dz[rows.clone()],
                        &mut col[rows],
                    ),
                    _ => {
                        for v in rows {
                            if let Some(t) = s.hit(dx[v], a, dz[v], oz) {
                                col[v] = col[v].min(t);
                            }
                        }
                    }
                }
            }
        }
        let cols = &block[..bw * h];
        let ac = &a_col[u0..u0 + bw];
        for v in 0..h {
            let (rx, rz) = (dx[v], dz[v]);
            let row = v * w + u0;
            let pts = &mut cloud.points[row..row + bw];
            let st = &mut cloud.status[row..row + bw];
            // Depths of this row's run, noise and quantisation as straight-line loops over
            // a fixed-size block (which the compiler vectorises), then status and points.
            for (t, c) in tz.iter_mut().zip(cols.chunks_exact(h)) {
                *t = c[v];
            }
            let mut zz = tz;
            if noise.enabled {
                // One hash gives the noise of two neighbouring pixels (k and k + 1, k
                // even): with the run starting on an even pixel, pair by pair.
                if row % 2 == 0 {
                    let first = (row / 2) as u64;
                    for (p, gp) in g.chunks_exact_mut(2).take(bw.div_ceil(2)).enumerate() {
                        let (g0, g1) = table.sample2(seed, first + p as u64);
                        gp[0] = g0;
                        gp[1] = g1;
                    }
                } else {
                    let mut pair = (0.0f32, 0.0f32);
                    for (j, gj) in g.iter_mut().enumerate().take(bw) {
                        let k = row + j;
                        if j == 0 || k % 2 == 0 {
                            pair = table.sample2(seed, (k / 2) as u64);
                        }
                        *gj = if k % 2 == 0 { pair.0 } else { pair.1 };
                    }
                }
                for j in 0..COLUMN_BLOCK {
                    zz[j] = tz[j] + noise.sigma(tz[j]) * g[j];
                }
            }
            if quant.enabled {
                for z in zz.iter_mut() {
                    // Round the disparity to whole steps: adding and subtracting 1.5·2²³
                    // rounds to an integer without a library call (infinity gives 0
                    // steps, i.e. infinity again).
                    let r = qks / *z;
                    let r = if r > 0.0 { r } else { 0.0 };
                    let r = if r < MAX_DISPARITY_STEPS {
                        r
                    } else {
                        MAX_DISPARITY_STEPS
                    };
                    let steps = (r + ROUNDING_BIAS) - ROUNDING_BIAS;
                    *z = qks / steps;
                }
            }
            for ((((p, s), &a), &t), &z) in
                pts.iter_mut().zip(st.iter_mut()).zip(ac).zip(&tz).zip(&zz)
            {
                let status = if t == f32::INFINITY {
                    PixelStatus::NoReturn
                } else if z < min_r {
                    PixelStatus::TooNear
                } else if z > max_r {
                    PixelStatus::TooFar
                } else {
                    PixelStatus::Valid
                };
                *s = status;
                *p = if status == PixelStatus::Valid {
                    origin + Vec3::new(rx, -a, rz) * z
                } else {
                    NAN_POINT
                };
            }
        }
    }
    rendered
}

/// Columns rendered together before their points are written (output locality).
pub const COLUMN_BLOCK: usize = 32;

/// `columns` widened to whole blocks of [`COLUMN_BLOCK`] columns, within `0..width`.
pub fn block_columns(columns: Range<u32>, width: u32) -> Range<u32> {
    let b = COLUMN_BLOCK as u32;
    let end = columns.end.min(width);
    let start = (columns.start.min(end) / b) * b;
    start..end.div_ceil(b).saturating_mul(b).min(width)
}

/// Margin on a column's azimuth span, radians, so that a solid exactly at its edge stays a
/// candidate despite rounding.
const AZIMUTH_MARGIN_RAD: f32 = 1e-4;

/// Clamp on a depth in disparity steps before rounding (far below 2²², where adding
/// [`ROUNDING_BIAS`] stops rounding to whole steps).
const MAX_DISPARITY_STEPS: f32 = 4_000_000.0;

/// 1.5·2²³: adding and subtracting it rounds an `f32` below 2²² to the nearest integer.
const ROUNDING_BIAS: f32 = 12_582_912.0;

/// Branch-free sweep of one parallelogram (two slabs) over a run of rows of one column.
/// Heights are relative to the camera; `col` holds the nearest depth so far per row.
#[allow(clippy::too_many_arguments)]
fn sweep_slabs(
    n: [Vec2; 2],
    lo: [f32; 2],
    hi: [f32; 2],
    zbot: f32,
    ztop: f32,
    a: f32,
    dx: &[f32],
    dz: &[f32],
    inv_dz: &[f32],
    col: &mut [f32],
) {
    #[inline(always)]
    fn mn(x: f32, y: f32) -> f32 {
        if x < y { x } else { y }
    }
    #[inline(always)]
    fn mx(x: f32, y: f32) -> f32 {
        if x > y { x } else { y }
    }
    // den_k = n_k · (rx, −a) = n_k.x·rx + c_k.
    let (n0, c0, n1, c1) = (n[0].x, -n[0].y * a, n[1].x, -n[1].y * a);
    let (lo0, hi0, lo1, hi1) = (lo[0], hi[0], lo[1], hi[1]);
    let m = col.len().min(dx.len()).min(dz.len()).min(inv_dz.len());
    let (dx, dz, inv_dz, col) = (&dx[..m], &dz[..m], &inv_dz[..m], &mut col[..m]);
    for i in 0..m {
        let (rx, rz, irz) = (dx[i], dz[i], inv_dz[i]);
        let i0 = 1.0 / (n0 * rx + c0);
        let (ta, tb) = (lo0 * i0, hi0 * i0);
        let i1 = 1.0 / (n1 * rx + c1);
        let (tc, td) = (lo1 * i1, hi1 * i1);
        let t0 = mx(mx(mn(ta, tb), mn(tc, td)), 0.0);
        let t1 = mn(mx(ta, tb), mx(tc, td));
        let z0 = t0 * rz;
        let th = if z0 > ztop {
            ztop * irz
        } else if z0 < zbot {
            zbot * irz
        } else {
            t0
        };
        let hit = if th >= t0 && th <= t1 {
            th
        } else {
            f32::INFINITY
        };
        col[i] = mn(col[i], hit);
    }
}
