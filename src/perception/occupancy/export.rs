//! Export of the occupancy grid for people and scripts: an 8-bit PGM image and a CSV table
//! of its cells (both written atomically), and the PGM encoding the costmap shares.

use std::path::Path;

use glam::UVec2;

use super::{CellState, OccupancyGrid, sigmoid};
use crate::error::write_atomically;

impl OccupancyGrid {
    /// The grid as an 8-bit binary PGM image for people (north up): known cells are
    /// `254 − round(254·p)` (white free, black occupied), unknown cells 205 (map_server's
    /// grey). Written atomically.
    pub fn write_pgm(&self, path: &Path) -> std::io::Result<()> {
        let pixels: Vec<u8> = (0..self.geom.len())
            .map(|i| {
                if self.known[i] {
                    254 - (sigmoid(self.log_odds[i]) * 254.0).round() as u8
                } else {
                    205
                }
            })
            .collect();
        write_atomically(path, &pgm_bytes(self.geom.size, &pixels))
    }

    /// The grid as CSV, one row per cell: `ix,iy,x,y,state,occupancy` (cell indices,
    /// cell-centre world coordinates in metres, `unknown|free|occupied`, probability or
    /// empty when unknown). Written atomically.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        use std::fmt::Write;
        let mut s = String::from("ix,iy,x,y,state,occupancy\n");
        for (c, state, p) in self.cells() {
            let w = self.geom.cell_center(c);
            let st = match state {
                CellState::Unknown => "unknown",
                CellState::Free => "free",
                CellState::Occupied => "occupied",
            };
            let _ = write!(s, "{},{},{:.3},{:.3},{st},", c.x, c.y, w.x, w.y);
            if let Some(p) = p {
                let _ = write!(s, "{p:.4}");
            }
            s.push('\n');
        }
        write_atomically(path, s.as_bytes())
    }
}

/// A binary PGM (P5) image from row-major cells with row 0 the southern row: the image is
/// written north-up.
pub(crate) fn pgm_bytes(size: UVec2, pixels: &[u8]) -> Vec<u8> {
    let mut out = format!("P5\n{} {}\n255\n", size.x, size.y).into_bytes();
    let w = size.x as usize;
    for row in (0..size.y as usize).rev() {
        out.extend_from_slice(&pixels[row * w..(row + 1) * w]);
    }
    out
}
