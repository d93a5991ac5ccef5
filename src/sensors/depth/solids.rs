//! The scene's solids prepared for one frame of the ray caster: footprints relative to the
//! camera, height bands, distances and angular extents, and the exact ray–prism test.

use glam::Vec2;

use crate::scene::Footprint;

/// A solid prepared for one frame: footprint relative to the camera, height band,
/// distances and angular extent.
pub(super) struct Prepared {
    pub(super) shape: Shape,
    pub(super) z_min: f32,
    pub(super) z_max: f32,
    /// 2-D distance from the camera to the footprint (0 if inside).
    pub(super) dmin: f32,
    /// Angular extent (azimuth in the chair's orientation, radians).
    pub(super) az_lo: f32,
    pub(super) az_hi: f32,
    /// The camera is inside or next to the footprint: every column is a candidate.
    pub(super) full: bool,
    /// The ray's elevation slope k = rise per horizontal metre must lie in [k_lo, k_hi] for
    /// the ray to meet the band [z_min, z_max] somewhere between dmin and dmax.
    pub(super) k_lo: f32,
    pub(super) k_hi: f32,
}

pub(super) enum Shape {
    /// A parallelogram as two slabs `lo_k ≤ n_k·p ≤ hi_k` (p relative to the camera).
    Slabs {
        n: [Vec2; 2],
        lo: [f32; 2],
        hi: [f32; 2],
    },
    /// A general convex polygon: outward edge normals and `n·(vertex − camera)`.
    Polygon { normals: Vec<Vec2>, nums: Vec<f32> },
    /// A circle: centre relative to the camera and radius squared.
    Circle { c: Vec2, r2: f32 },
}

impl Prepared {
    pub(super) fn new(
        s: &crate::scene::Solid,
        oz: f32,
        to_cam: impl Fn(Vec2) -> Vec2,
    ) -> Option<Self> {
        if !s.z_min.is_finite() || !s.z_max.is_finite() || s.z_max <= s.z_min {
            return None;
        }
        let (shape, dmin, dmax, az_lo, az_hi, full) = match &s.footprint {
            Footprint::Polygon(pts) => {
                if pts.len() < 3 || pts.iter().any(|p| !p.is_finite()) {
                    return None;
                }
                let rel: Vec<Vec2> = pts.iter().map(|p| to_cam(*p)).collect();
                let dmin = polygon_distance(&rel);
                let dmax = rel.iter().map(|p| p.length()).fold(0.0, f32::max);
                let centroid = rel.iter().copied().sum::<Vec2>() / rel.len() as f32;
                let (az_lo, az_hi, full) = if dmin < 1e-3 || centroid.length() < 1e-6 {
                    (0.0, 0.0, true)
                } else {
                    let ac = centroid.y.atan2(centroid.x);
                    let (mut lo, mut hi) = (0.0f32, 0.0f32);
                    for p in &rel {
                        let d = crate::geom::wrap_angle(p.y.atan2(p.x) - ac);
                        lo = lo.min(d);
                        hi = hi.max(d);
                    }
                    (ac + lo, ac + hi, false)
                };
                (polygon_shape(&rel), dmin, dmax, az_lo, az_hi, full)
            }
            Footprint::Circle { center, radius } => {
                let c = to_cam(*center);
                let d = c.length();
                let dmin = (d - radius).max(0.0);
                let shape = Shape::Circle {
                    c,
                    r2: radius * radius,
                };
                if d <= radius + 1e-3 {
                    (shape, dmin, d + radius, 0.0, 0.0, true)
                } else {
                    let ac = c.y.atan2(c.x);
                    let half = (radius / d).asin();
                    (shape, dmin, d + radius, ac - half, ac + half, false)
                }
            }
        };
        // Extreme slopes of rays that meet the band over [dmin, dmax], with a margin.
        let (bot, top) = (s.z_min - oz, s.z_max - oz);
        let over = |num: f32, d: f32| {
            if d > 1e-6 {
                num / d
            } else if num >= 0.0 {
                f32::INFINITY
            } else {
                f32::NEG_INFINITY
            }
        };
        let k_lo = if bot < 0.0 {
            over(bot, dmin)
        } else {
            over(bot, dmax)
        };
        let k_hi = if top > 0.0 {
            over(top, dmin)
        } else {
            over(top, dmax)
        };
        let margin = 1e-4 * (1.0 + k_lo.abs().min(1e6)).max(1.0 + k_hi.abs().min(1e6));
        Some(Self {
            shape,
            z_min: s.z_min,
            z_max: s.z_max,
            dmin,
            az_lo,
            az_hi,
            full,
            k_lo: k_lo - margin,
            k_hi: k_hi + margin,
        })
    }

    /// The rows [v0, v1) of column `a` whose rays can meet this solid's height band.
    pub(super) fn row_range(&self, a: f32, dx: &[f32], dz: &[f32]) -> (usize, usize) {
        let k = |v: usize| dz[v] / (dx[v] * dx[v] + a * a).sqrt();
        // k falls monotonically with v: find the first row with k ≤ k_hi and the first with k < k_lo.
        let first = |pred: &dyn Fn(f32) -> bool| {
            let (mut lo, mut hi) = (0usize, dx.len());
            while lo < hi {
                let mid = (lo + hi) / 2;
                if pred(k(mid)) {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            lo
        };
        let v0 = first(&|kv| kv <= self.k_hi);
        let v1 = first(&|kv| kv < self.k_lo);
        (v0, v1)
    }

    /// Optical depth at which the ray (rx, −a, rz) from the camera (height `oz`) first
    /// meets the prism, if it does (the scalar test, for shapes other than slabs).
    pub(super) fn hit(&self, rx: f32, a: f32, rz: f32, oz: f32) -> Option<f32> {
        let dh = Vec2::new(rx, -a);
        let (t0, t1) = match &self.shape {
            Shape::Slabs { n, lo, hi } => {
                let mut t0 = 0.0f32;
                let mut t1 = f32::INFINITY;
                for k in 0..2 {
                    let den = n[k].dot(dh);
                    if den.abs() < 1e-12 {
                        if lo[k] > 0.0 || hi[k] < 0.0 {
                            return None;
                        }
                    } else {
                        let (ta, tb) = (lo[k] / den, hi[k] / den);
                        t0 = t0.max(ta.min(tb));
                        t1 = t1.min(ta.max(tb));
                    }
                }
                (t0, t1)
            }
            Shape::Polygon { normals, nums } => {
                let mut t0 = 0.0f32;
                let mut t1 = f32::INFINITY;
                for (nrm, num) in normals.iter().zip(nums) {
                    let den = nrm.dot(dh);
                    if den.abs() < 1e-12 {
                        if *num < 0.0 {
                            return None;
                        }
                    } else {
                        let t = num / den;
                        if den < 0.0 {
                            t0 = t0.max(t);
                        } else {
                            t1 = t1.min(t);
                        }
                    }
                }
                (t0, t1)
            }
            Shape::Circle { c, r2 } => {
                let aa = dh.length_squared();
                let bb = dh.dot(*c);
                let cc = c.length_squared() - r2;
                let disc = bb * bb - aa * cc;
                if disc < 0.0 {
                    return None;
                }
                let sq = disc.sqrt();
                ((bb - sq) / aa, (bb + sq) / aa)
            }
        };
        let t0 = t0.max(0.0);
        if t0 > t1 {
            return None;
        }
        let z0 = oz + t0 * rz;
        if z0 >= self.z_min && z0 <= self.z_max {
            Some(t0)
        } else if z0 > self.z_max {
            // Above the prism at entry: the ray may come down onto its top.
            let t = (self.z_max - oz) / rz;
            (rz < 0.0 && t <= t1).then_some(t)
        } else {
            // Below the prism at entry: the ray may rise into its underside.
            let t = (self.z_min - oz) / rz;
            (rz > 0.0 && t <= t1).then_some(t)
        }
    }
}

/// Distance from the origin to a convex CCW polygon (0 inside).
fn polygon_distance(pts: &[Vec2]) -> f32 {
    let n = pts.len();
    let mut inside = true;
    let mut best = f32::INFINITY;
    for i in 0..n {
        let a = pts[i];
        let e = pts[(i + 1) % n] - a;
        if e.perp_dot(-a) < 0.0 {
            inside = false;
        }
        let t = ((-a).dot(e) / e.length_squared().max(1e-12)).clamp(0.0, 1.0);
        best = best.min((a + e * t).length());
    }
    if inside { 0.0 } else { best }
}

fn polygon_shape(rel: &[Vec2]) -> Shape {
    if rel.len() == 4 {
        let e: Vec<Vec2> = (0..4).map(|i| rel[(i + 1) % 4] - rel[i]).collect();
        let parallel = |x: Vec2, y: Vec2| x.perp_dot(y).abs() <= 1e-5 * x.length() * y.length();
        if parallel(e[0], e[2])
            && parallel(e[1], e[3])
            && e[0].length() > 1e-6
            && e[1].length() > 1e-6
        {
            let n0 = e[0].perp().normalize();
            let n1 = e[1].perp().normalize();
            let (a0, b0) = (n0.dot(rel[0]), n0.dot(rel[2]));
            let (a1, b1) = (n1.dot(rel[1]), n1.dot(rel[3]));
            return Shape::Slabs {
                n: [n0, n1],
                lo: [a0.min(b0), a1.min(b1)],
                hi: [a0.max(b0), a1.max(b1)],
            };
        }
    }
    let n = rel.len();
    let mut normals = Vec::with_capacity(n);
    let mut nums = Vec::with_capacity(n);
    for i in 0..n {
        let a = rel[i];
        let e = rel[(i + 1) % n] - a;
        let outward = Vec2::new(e.y, -e.x);
        normals.push(outward);
        nums.push(outward.dot(a));
    }
    Shape::Polygon { normals, nums }
}
