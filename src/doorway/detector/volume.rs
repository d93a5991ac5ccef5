//! Step 4, the door volume: the full-resolution cloud's points inside the box a doorway
//! must leave empty, and the rays that cross the opening, which set the threshold.

use glam::Vec3;

use super::DetectorParams;
use super::frame::{Frame, WallView};
use super::gaps::{Gap, MIN_RAY_NORMAL};
use super::params::tolerance;
use super::result::WallLine;
use crate::pointcloud::PointCloud;

/// Counts the full-resolution cloud's points inside the door volume (floor margin to door
/// height, jambs less a margin, the wall's face to its back face with the range
/// tolerance; the thickness the reveals measured), and the rays that cross the opening. Only the pixels onto which the volume
/// projects are visited.
pub(super) fn door_volume(
    cloud: &PointCloud,
    depth: &[f32],
    frame: &Frame,
    wall: &WallLine,
    gap: &Gap,
    params: &DetectorParams,
) -> (usize, usize) {
    let (w, h) = (cloud.width as usize, cloud.height as usize);
    let view = WallView::new(frame, wall);
    let (n, along, gap0, u_cam) = (view.n, view.along, view.gap0, view.u_cam);
    let o = frame.origin;
    let (ul, ur) = (
        gap.u_left + params.edge_margin_m,
        gap.u_right - params.edge_margin_m,
    );
    if ur <= ul {
        return (0, 0);
    }
    let (zl, zh) = (params.floor_margin_m, params.door_height_m);
    let back = gap.thickness;
    // The pixel box the volume projects into (the whole image if a corner is behind the camera).
    let cam = cloud.camera;
    let inv = frame.rot.transpose();
    let (mut u0, mut u1, mut v0, mut v1) = (
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::INFINITY,
        f32::NEG_INFINITY,
    );
    let mut whole = false;
    for &ua in &[ul, ur] {
        for &dn in &[
            -params.volume_face_margin_m,
            back + params.volume_face_margin_m,
        ] {
            for &z in &[zl, zh] {
                let q = n * (wall.rho + dn) + along * ua;
                let lev = Vec3::new(q.x, q.y, z + frame.floor_z);
                let pc = inv * (lev - cam.origin); // Chair frame, relative to the camera.
                let (sp, cp) = cam.pitch.sin_cos();
                let zc = pc.x * cp + pc.z * sp;
                if zc <= params.min_projection_depth_m {
                    whole = true;
                    continue;
                }
                let right = -pc.y;
                let down = pc.x * sp - pc.z * cp;
                let px = cam.cx + cam.fx * right / zc;
                let py = cam.cy + cam.fy * down / zc;
                u0 = u0.min(px);
                u1 = u1.max(px);
                v0 = v0.min(py);
                v1 = v1.max(py);
            }
        }
    }
    let clampu = |x: f32| (x.max(0.0) as usize).min(w);
    let clampv = |x: f32| (x.max(0.0) as usize).min(h);
    let (cu0, cu1, cv0, cv1) = if whole {
        (0, w, 0, h)
    } else {
        (
            clampu(u0.floor() - 1.0),
            clampu(u1.ceil() + 2.0),
            clampv(v0.floor() - 1.0),
            clampv(v1.ceil() + 2.0),
        )
    };
    let (cu0, cu1) = (cu0.max(frame.cols.start), cu1.min(frame.cols.end));
    let (mut points, mut rays) = (0usize, 0usize);
    if cu0 >= cu1 {
        return (0, 0);
    }
    let cols = &frame.col[cu0..cu1];
    for v in cv0..cv1 {
        let rv = frame.row[v];
        let depths = &depth[v * w + cu0..v * w + cu1];
        for (c, &t) in cols.iter().zip(depths) {
            let r = rv + *c;
            let den = n.dot(r.truncate());
            if den <= MIN_RAY_NORMAL {
                continue;
            }
            // The tests in order of cost, each computed only when the ones before pass
            // (the same arithmetic as all at once).
            let tw = gap0 / den;
            let hc = o.z + tw * r.z;
            if tw < frame.max_range && hc >= zl && hc <= zh {
                let uc = u_cam + tw * along.dot(r.truncate());
                rays += (uc >= ul && uc <= ur) as usize;
            }
            if t.is_finite() {
                let p = o + r * t;
                if p.z >= zl && p.z <= zh {
                    let dn = n.dot(p.truncate()) - wall.rho;
                    let tol = tolerance(params, t);
                    if dn >= -tol && dn <= back + tol {
                        let up = along.dot(p.truncate() - n * wall.rho);
                        points += (up >= ul && up <= ur) as usize;
                    }
                }
            }
        }
    }
    (points, rays)
}

/// Most points the door volume of an open doorway may hold, given the `rays` that cross
/// the opening: `max_volume_points`, or `max_volume_fraction` of the rays if more.
pub(super) fn compute_volume_limit(params: &DetectorParams, rays: usize) -> f32 {
    (params.max_volume_points as f32).max(params.max_volume_fraction * rays as f32)
}
