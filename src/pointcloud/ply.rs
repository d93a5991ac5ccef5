//! PLY export of a point cloud's valid points (ASCII, chair frame, metres).

use std::path::Path;

use super::PointCloud;
use crate::error::write_atomically;

/// Writes the valid points of `cloud` as an ASCII PLY file (x, y, z in the chair frame,
/// metres), atomically (a temporary file, then a rename).
pub fn write_ply(path: &Path, cloud: &PointCloud) -> std::io::Result<()> {
    use std::fmt::Write as _;
    let n = cloud.valid_count();
    let mut s = String::with_capacity(128 + n * 28);
    s.push_str("ply\nformat ascii 1.0\ncomment blendchair depth camera, chair frame (x forward, y left, z up), metres\n");
    let _ = writeln!(s, "element vertex {n}");
    s.push_str("property float x\nproperty float y\nproperty float z\nend_header\n");
    for p in cloud.valid_points() {
        let _ = writeln!(s, "{:.4} {:.4} {:.4}", p.x, p.y, p.z);
    }
    write_atomically(path, s.as_bytes())
}
