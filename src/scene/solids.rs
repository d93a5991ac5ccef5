//! The 2.5-D geometry a scene file describes: upright prisms (a convex footprint on the
//! floor plan, extruded between two heights).
//!
//! Walls with doorways become full-height wall pieces either side of each opening, a
//! lintel piece above the opening and, for a closed door, a door leaf. Physics sees the
//! solids that reach into the chair's height band; the depth camera sees all of them; the
//! IR sensors see those that span their mount height.

use glam::Vec2;
use rapier2d::parry::shape::SharedShape;

/// What a solid is, for sensors, rendering and reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SolidKind {
    Wall,
    /// The wall piece above a doorway opening.
    Lintel,
    /// The leaf of a closed door.
    DoorLeaf,
    Obstacle,
}

/// A footprint on the floor plan, in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum Footprint {
    /// A convex polygon, vertices counter-clockwise.
    Polygon(Vec<Vec2>),
    Circle {
        center: Vec2,
        radius: f32,
    },
}

/// An upright prism: a footprint extruded from `z_min` to `z_max` (metres above floor).
#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    pub footprint: Footprint,
    pub z_min: f32,
    pub z_max: f32,
    pub kind: SolidKind,
}

impl Solid {
    /// Whether the solid occupies height `z`.
    pub fn spans_height(&self, z: f32) -> bool {
        self.z_min <= z && z <= self.z_max
    }

    /// Whether the solid overlaps the height band `[lo, hi]`.
    pub fn overlaps_band(&self, lo: f32, hi: f32) -> bool {
        self.z_min < hi && self.z_max > lo
    }

    /// Axis-aligned bounds of the footprint: (min, max).
    pub fn aabb(&self) -> (Vec2, Vec2) {
        match &self.footprint {
            Footprint::Polygon(pts) => pts.iter().fold(
                (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
                |(lo, hi), p| (lo.min(*p), hi.max(*p)),
            ),
            Footprint::Circle { center, radius } => (
                *center - Vec2::splat(*radius),
                *center + Vec2::splat(*radius),
            ),
        }
    }

    /// The footprint as a parry shape and the world position of its local origin (the
    /// polygon's vertex mean, or the circle's centre), for physics and distance queries.
    ///
    /// A validated scene's solids always have one ([`crate::scene::Scene::from_file`]
    /// builds each); a footprint that is degenerate in f32 (fewer than three distinct,
    /// non-collinear vertices) is an error, never a panic.
    pub fn shape(&self) -> Result<(SharedShape, Vec2), String> {
        match &self.footprint {
            Footprint::Polygon(pts) => {
                if pts.is_empty() {
                    return Err("the footprint polygon has no vertices".into());
                }
                let c = pts.iter().copied().sum::<Vec2>() / pts.len() as f32;
                let local: Vec<Vec2> = pts.iter().map(|p| *p - c).collect();
                let shape = SharedShape::convex_polyline(local).ok_or_else(|| {
                    format!(
                        "the footprint {pts:?} collapses in f32 (not a convex polygon with area)"
                    )
                })?;
                Ok((shape, c))
            }
            Footprint::Circle { center, radius } => {
                if radius.is_finite() && *radius > 0.0 && center.is_finite() {
                    Ok((SharedShape::ball(*radius), *center))
                } else {
                    Err(format!(
                        "the circle at {center} with radius {radius} is not a proper circle"
                    ))
                }
            }
        }
    }

    /// Checks, in f64, the footprint as it was built in f32: finite, every polygon edge at
    /// least half of [`crate::scene::MIN_FEATURE_M`] long, every corner turning
    /// counter-clockwise (strictly convex), and that parry can build its shape.
    pub fn check_footprint(&self) -> Result<(), String> {
        if let Footprint::Polygon(pts) = &self.footprint {
            let n = pts.len();
            if n < 3 || pts.iter().any(|p| !p.is_finite()) {
                return Err(format!("the footprint {pts:?} is not a finite polygon"));
            }
            let p64 = |i: usize| {
                let p = pts[i % n];
                (f64::from(p.x), f64::from(p.y))
            };
            let min_edge = crate::scene::MIN_FEATURE_M * 0.5;
            for i in 0..n {
                let (a, b, c) = (p64(i), p64(i + 1), p64(i + 2));
                let (e, f) = ((b.0 - a.0, b.1 - a.1), (c.0 - b.0, c.1 - b.1));
                let len = e.0.hypot(e.1);
                if len.is_nan() || len < min_edge {
                    return Err(format!(
                        "the footprint {pts:?} has an edge of {len:e} m in f32, shorter than MIN_FEATURE_M / 2 = {min_edge} m (it collapses in f32)"
                    ));
                }
                if (e.0 * f.1 - e.1 * f.0).partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                    return Err(format!(
                        "the footprint {pts:?} is not strictly convex counter-clockwise in f32 (it collapses in f32)"
                    ));
                }
            }
        }
        self.shape().map(|_| ())
    }

    /// The interval `(t_in, t_out)` along the 2-D ray `origin + t·dir` (dir unit length,
    /// t ≥ 0) inside the footprint, or `None` if the ray misses it.
    ///
    /// Hand-written rather than parry's `cast_ray` because the depth camera needs both the
    /// entry and the exit of each prism (a ray looking down onto a box top enters the
    /// prism's footprint at one distance and its height band at another); parry reports
    /// only the first hit.
    pub fn ray_interval(&self, origin: Vec2, dir: Vec2) -> Option<(f32, f32)> {
        match &self.footprint {
            Footprint::Polygon(pts) => {
                // Cyrus–Beck clipping against each edge's outward half-plane.
                let (mut t0, mut t1) = (0.0f32, f32::INFINITY);
                let n = pts.len();
                for i in 0..n {
                    let a = pts[i];
                    let b = pts[(i + 1) % n];
                    let e = b - a;
                    let outward = Vec2::new(e.y, -e.x); // CCW polygon: right of the edge is outside.
                    let denom = outward.dot(dir);
                    let num = outward.dot(a - origin);
                    if denom.abs() < 1e-12 {
                        if num < 0.0 {
                            return None; // parallel and outside
                        }
                    } else {
                        let t = num / denom;
                        if denom < 0.0 {
                            t0 = t0.max(t);
                        } else {
                            t1 = t1.min(t);
                        }
                        if t0 > t1 {
                            return None;
                        }
                    }
                }
                Some((t0, t1))
            }
            Footprint::Circle { center, radius } => {
                let oc = origin - *center;
                let b = oc.dot(dir);
                let c = oc.length_squared() - radius * radius;
                let disc = b * b - c;
                if disc < 0.0 {
                    return None;
                }
                let s = disc.sqrt();
                let (t0, t1) = (-b - s, -b + s);
                if t1 < 0.0 {
                    None
                } else {
                    Some((t0.max(0.0), t1))
                }
            }
        }
    }

    /// Distance from a floor-plan point to the footprint (0 inside).
    pub fn distance_to_point(&self, p: Vec2) -> f32 {
        match &self.footprint {
            Footprint::Circle { center, radius } => (p.distance(*center) - radius).max(0.0),
            Footprint::Polygon(pts) => {
                let n = pts.len();
                let mut inside = true;
                let mut best = f32::INFINITY;
                for i in 0..n {
                    let a = pts[i];
                    let b = pts[(i + 1) % n];
                    let e = b - a;
                    if e.perp_dot(p - a) < 0.0 {
                        inside = false;
                    }
                    let t = ((p - a).dot(e) / e.length_squared()).clamp(0.0, 1.0);
                    best = best.min(p.distance(a + e * t));
                }
                if inside { 0.0 } else { best }
            }
        }
    }
}

/// A rectangle around the segment `a`–`b` with the given full thickness, counter-clockwise.
pub fn segment_rectangle(a: Vec2, b: Vec2, thickness: f32) -> Vec<Vec2> {
    let u = (b - a).normalize();
    let n = u.perp() * (thickness * 0.5);
    vec![a - n, b - n, b + n, a + n]
}

/// A rectangle with centre, full size and yaw (radians), counter-clockwise.
pub fn oriented_rectangle(center: Vec2, size: Vec2, yaw: f32) -> Vec<Vec2> {
    let r = Vec2::from_angle(yaw);
    let h = size * 0.5;
    [
        Vec2::new(-h.x, -h.y),
        Vec2::new(h.x, -h.y),
        Vec2::new(h.x, h.y),
        Vec2::new(-h.x, h.y),
    ]
    .into_iter()
    .map(|c| center + r.rotate(c))
    .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_through_box_gives_entry_and_exit() {
        let s = Solid {
            footprint: Footprint::Polygon(oriented_rectangle(
                Vec2::new(2.0, 0.0),
                Vec2::new(1.0, 1.0),
                0.0,
            )),
            z_min: 0.0,
            z_max: 1.0,
            kind: SolidKind::Obstacle,
        };
        let (a, b) = s.ray_interval(Vec2::ZERO, Vec2::X).unwrap();
        assert!((a - 1.5).abs() < 1e-5 && (b - 2.5).abs() < 1e-5);
        assert!(s.ray_interval(Vec2::ZERO, Vec2::Y).is_none());
        assert!((s.distance_to_point(Vec2::ZERO) - 1.5).abs() < 1e-5);
        assert_eq!(s.distance_to_point(Vec2::new(2.0, 0.2)), 0.0);
    }

    #[test]
    fn ray_through_circle() {
        let s = Solid {
            footprint: Footprint::Circle {
                center: Vec2::new(3.0, 0.0),
                radius: 0.5,
            },
            z_min: 0.0,
            z_max: 1.0,
            kind: SolidKind::Obstacle,
        };
        let (a, b) = s.ray_interval(Vec2::ZERO, Vec2::X).unwrap();
        assert!((a - 2.5).abs() < 1e-5 && (b - 3.5).abs() < 1e-5);
    }
}
