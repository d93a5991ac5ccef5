//! Scene rasterisation: a fully known grid from a scene's ground truth, the cells a perfect
//! sensor would mark, for tests and benchmarks.

use glam::{UVec2, Vec2};

use super::{OccupancyGrid, OccupancyParams};
use crate::error::InputError;
use crate::scene::{Footprint, Scene, Solid};

impl OccupancyGrid {
    /// Test and benchmark helper: a fully known grid centred on `center` with the scene's
    /// solids that reach into the obstacle band rasterized as occupied (every cell whose
    /// square overlaps a solid's footprint, the cells a perfect sensor would mark) and
    /// everything else free.
    pub fn from_scene(
        scene: &Scene,
        center: Vec2,
        params: OccupancyParams,
    ) -> Result<Self, InputError> {
        let mut g = Self::new(params, center)?;
        g.fill_from_scene(scene);
        Ok(g)
    }

    /// Overwrites the whole window with the scene's ground truth (see [`Self::from_scene`]).
    pub fn fill_from_scene(&mut self, scene: &Scene) {
        let (lo_l, hi_l) = (self.params.min_log_odds, self.params.max_log_odds);
        self.log_odds.fill(lo_l);
        self.known.fill(true);
        let (band_lo, band_hi) = (self.params.obstacle_min_z, self.params.obstacle_max_z);
        for solid in scene
            .solids
            .iter()
            .filter(|s| s.overlaps_band(band_lo, band_hi))
        {
            let (lo, hi) = solid.aabb();
            let (Some(a), Some(b)) = (self.geom.global_cell(lo), self.geom.global_cell(hi)) else {
                continue;
            };
            let a = (a - self.geom.origin_cell).max(glam::IVec2::ZERO);
            let b = (b - self.geom.origin_cell).min(self.geom.size.as_ivec2() - 1);
            for iy in a.y..=b.y {
                for ix in a.x..=b.x {
                    let c = UVec2::new(ix as u32, iy as u32);
                    let center = self.geom.cell_center(c);
                    if square_overlaps_solid(center, self.geom.resolution * 0.5, solid) {
                        let i = self.geom.index(c);
                        self.log_odds[i] = hi_l;
                    }
                }
            }
        }
        self.revision += 1;
    }
}

/// Whether the axis-aligned square with centre `c` and half side `h` overlaps the solid's
/// footprint with positive area (touching along an edge does not count).
fn square_overlaps_solid(c: Vec2, h: f32, solid: &Solid) -> bool {
    const EPS: f32 = 1e-5;
    match &solid.footprint {
        Footprint::Circle { center, radius } => {
            let q = center.clamp(c - Vec2::splat(h), c + Vec2::splat(h));
            q.distance(*center) < radius - EPS
        }
        Footprint::Polygon(pts) => {
            // Separating axes: the square's two axes, then each polygon edge normal.
            let (lo, hi) = solid.aabb();
            if lo.x >= c.x + h - EPS
                || hi.x <= c.x - h + EPS
                || lo.y >= c.y + h - EPS
                || hi.y <= c.y - h + EPS
            {
                return false;
            }
            let n = pts.len();
            for i in 0..n {
                let a = pts[i];
                let e = pts[(i + 1) % n] - a;
                let len = e.length();
                if len < 1e-9 {
                    continue;
                }
                let outward = Vec2::new(e.y, -e.x) / len;
                // The square's lowest projection on the outward normal, against the edge's.
                let sq_min = outward.dot(c) - h * (outward.x.abs() + outward.y.abs());
                if sq_min >= outward.dot(a) - EPS {
                    return false;
                }
            }
            true
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_overlap_is_exact_at_edges() {
        let s = Solid {
            footprint: Footprint::Polygon(crate::scene::oriented_rectangle(
                Vec2::ZERO,
                Vec2::new(1.0, 1.0),
                0.0,
            )),
            z_min: 0.0,
            z_max: 1.0,
            kind: crate::scene::SolidKind::Obstacle,
        };
        // A square that only touches the edge x = 0.5 does not overlap.
        assert!(!square_overlaps_solid(Vec2::new(0.55, 0.0), 0.05, &s));
        assert!(square_overlaps_solid(Vec2::new(0.54, 0.0), 0.05, &s));
        // A rotated square (diamond) near a corner.
        let d = Solid {
            footprint: Footprint::Polygon(crate::scene::oriented_rectangle(
                Vec2::ZERO,
                Vec2::new(1.0, 1.0),
                std::f32::consts::FRAC_PI_4,
            )),
            ..s.clone()
        };
        // The diamond's right vertex is at x = 0.707; a square at x = 0.78 ± 0.05 misses it.
        assert!(!square_overlaps_solid(Vec2::new(0.78, 0.0), 0.05, &d));
        assert!(square_overlaps_solid(Vec2::new(0.74, 0.0), 0.05, &d));
        // Off-diagonal near the diamond's edge: separated by the edge normal only.
        assert!(!square_overlaps_solid(Vec2::new(0.45, 0.45), 0.05, &d));
    }
}
