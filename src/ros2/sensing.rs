//! A real chair's range sensing → the features d_l, d_f, d_r
//! ([`crate::perception::features::compute_from_points`]), and the simulator's depth cloud
//! → sensor_msgs/PointCloud2.
//!
//! Both inputs are taken in the chair's frame (`base_link`: x forward, y left, z up from the
//! floor): a LaserScan's beams from the scanner at the chair's centre, a PointCloud2 with
//! `x`, `y`, `z` FLOAT32 fields, of which only the points in the obstacle height band
//! ([`HeightBand`], the occupancy grid's: above the floor, below the chair with its user)
//! count. There is no tf lookup: a message in another frame is refused ([`SensingError`])
//! rather than read in the wrong place.

use glam::{Vec2, Vec3};

use super::msg::{Header, LaserScan, PointCloud2, PointField, Time};

/// Which points of a cloud are obstacles: `min_z < z ≤ max_z`, metres above the floor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeightBand {
    pub min_z: f32,
    pub max_z: f32,
}

impl Default for HeightBand {
    /// The occupancy grid's band ([`crate::perception::occupancy::OccupancyParams`]).
    fn default() -> Self {
        let o = crate::perception::occupancy::OccupancyParams::default();
        Self {
            min_z: o.obstacle_min_z,
            max_z: o.obstacle_max_z,
        }
    }
}

/// A sensing message that cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensingError {
    /// The message is in another frame than the chair's.
    #[error("frame `{got}` is not the chair's frame `{want}` (no tf lookup: publish in it)")]
    Frame { got: String, want: String },
    /// The cloud lacks FLOAT32 `x`, `y` or `z`, or its sizes do not add up.
    #[error("unreadable PointCloud2: {0}")]
    Cloud(String),
}

fn check_frame(h: &Header, frame: &str) -> Result<(), SensingError> {
    // An empty frame_id is taken as the chair's (many drivers leave it unset in tests).
    if h.frame_id.is_empty() || h.frame_id == frame {
        Ok(())
    } else {
        Err(SensingError::Frame {
            got: h.frame_id.clone(),
            want: frame.to_string(),
        })
    }
}

/// The scan's returns as points in the chair frame: beams with a range in
/// `[range_min, range_max]` (others: no return, skipped).
pub fn scan_points(scan: &LaserScan, frame: &str) -> Result<Vec<Vec2>, SensingError> {
    check_frame(&scan.header, frame)?;
    Ok(scan
        .ranges
        .iter()
        .enumerate()
        .filter(|(_, r)| r.is_finite() && **r >= scan.range_min && **r <= scan.range_max)
        .map(|(i, &r)| {
            let a = scan.angle_min + i as f32 * scan.angle_increment;
            Vec2::new(r * a.cos(), r * a.sin())
        })
        .collect())
}

/// The cloud's points in the band, projected on the floor, in the chair frame.
pub fn cloud_points(
    cloud: &PointCloud2,
    frame: &str,
    band: HeightBand,
) -> Result<Vec<Vec2>, SensingError> {
    check_frame(&cloud.header, frame)?;
    Ok(xyz_points(cloud)?
        .filter(|p| p.z > band.min_z && p.z <= band.max_z)
        .map(|p| p.truncate())
        .collect())
}

/// The cloud's `x`, `y`, `z` (FLOAT32 fields, either byte order), point by point in row-major
/// order (`width × height` points; rows `row_step` bytes apart when it is at least a row of
/// points long, as the message defines it), whatever the frame. NaN and infinities are
/// passed through.
pub fn xyz_points(cloud: &PointCloud2) -> Result<impl Iterator<Item = Vec3> + '_, SensingError> {
    let field = |name: &str| {
        cloud
            .fields
            .iter()
            .find(|f| f.name == name && f.datatype == PointField::FLOAT32)
            .map(|f| f.offset as usize)
            .ok_or_else(|| SensingError::Cloud(format!("no FLOAT32 field `{name}`")))
    };
    let (ox, oy, oz) = (field("x")?, field("y")?, field("z")?);
    let step = cloud.point_step as usize;
    let (w, h) = (cloud.width as usize, cloud.height as usize);
    let row_len = w.checked_mul(step);
    let row = match row_len {
        Some(r) if cloud.row_step as usize >= r && h > 1 => cloud.row_step as usize,
        Some(r) => r,
        None => usize::MAX,
    };
    // The bytes the last point ends at: (h − 1) rows, then a row of points.
    let need = match (h.checked_sub(1), row_len) {
        (None, _) => Some(0),
        (Some(rows), Some(r)) => rows.checked_mul(row).and_then(|b| b.checked_add(r)),
        (Some(_), None) => None,
    };
    let n = w.saturating_mul(h);
    match need {
        Some(need) if step >= 12 && ox.max(oy).max(oz) + 4 <= step && cloud.data.len() >= need => {}
        _ => {
            return Err(SensingError::Cloud(format!(
                "{w}×{h} points of {step} bytes (rows of {} bytes) do not fit the data's {} bytes",
                cloud.row_step,
                cloud.data.len()
            )));
        }
    }
    let read = move |b: &[u8], o: usize| {
        let a = [b[o], b[o + 1], b[o + 2], b[o + 3]];
        if cloud.is_bigendian {
            f32::from_be_bytes(a)
        } else {
            f32::from_le_bytes(a)
        }
    };
    Ok((0..n).map(move |i| {
        let at = (i / w) * row + (i % w) * step;
        let p = &cloud.data[at..at + step];
        Vec3::new(read(p, ox), read(p, oy), read(p, oz))
    }))
}

/// An unordered little-endian x, y, z FLOAT32 cloud (16-byte points, as PCL writes them).
pub fn cloud_message(points: &[Vec3], stamp: Time, frame: &str) -> PointCloud2 {
    xyz_message(
        points.iter().copied(),
        1,
        points.len() as u32,
        true,
        stamp,
        frame,
    )
}

/// `height` rows of `width` points as a little-endian x, y, z FLOAT32 cloud in 16-byte
/// points (as PCL writes them); `is_dense` says that no point is NaN.
pub fn xyz_message(
    points: impl Iterator<Item = Vec3>,
    height: u32,
    width: u32,
    is_dense: bool,
    stamp: Time,
    frame: &str,
) -> PointCloud2 {
    const STEP: u32 = 16;
    let mut data = Vec::with_capacity((height * width * STEP) as usize);
    for p in points {
        for v in [p.x, p.y, p.z, 0.0] {
            data.extend_from_slice(&v.to_le_bytes());
        }
    }
    let field = |name: &str, offset| PointField {
        name: name.into(),
        offset,
        datatype: PointField::FLOAT32,
        count: 1,
    };
    PointCloud2 {
        header: Header::new(stamp, frame),
        height,
        width,
        fields: vec![field("x", 0), field("y", 4), field("z", 8)],
        is_bigendian: false,
        point_step: STEP,
        row_step: STEP * width,
        data,
        is_dense,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chair::ChairParams;
    use crate::perception::features::{FeatureParams, compute_from_points};

    #[test]
    fn a_cloud_round_trips_and_only_the_band_counts() {
        let pts = [
            Vec3::new(1.0, 0.0, 0.5),
            Vec3::new(2.0, 1.0, 0.0),  // floor
            Vec3::new(0.0, -1.0, 3.0), // above the chair
            Vec3::new(0.0, 0.9, 1.0),
        ];
        let c = cloud_message(&pts, Time::default(), "base_link");
        let got = cloud_points(&c, "base_link", HeightBand::default()).unwrap();
        assert_eq!(got, vec![Vec2::new(1.0, 0.0), Vec2::new(0.0, 0.9)]);
        assert!(matches!(
            cloud_points(&c, "laser", HeightBand::default()),
            Err(SensingError::Frame { .. })
        ));
        let mut bad = c.clone();
        bad.data.truncate(20);
        assert!(matches!(
            cloud_points(&bad, "base_link", HeightBand::default()),
            Err(SensingError::Cloud(_))
        ));
    }

    #[test]
    fn rows_are_row_step_apart_and_big_endian_clouds_read() {
        // 2 × 2 points of 12 bytes, each row padded to 32 bytes, big-endian.
        let pts = [
            [1.0f32, 2.0, 3.0],
            [4.0, 5.0, 6.0],
            [7.0, 8.0, 9.0],
            [10.0, 11.0, 12.0],
        ];
        let mut data = Vec::new();
        for row in pts.chunks(2) {
            for p in row {
                for v in p {
                    data.extend_from_slice(&v.to_be_bytes());
                }
            }
            data.extend_from_slice(&[0xff; 8]);
        }
        let mut c = cloud_message(&[], Time::default(), "base_link");
        (c.width, c.height, c.point_step, c.row_step) = (2, 2, 12, 32);
        c.is_bigendian = true;
        c.data = data;
        let got: Vec<Vec3> = xyz_points(&c).unwrap().collect();
        assert_eq!(got, pts.map(Vec3::from_array).to_vec());
        // The last row needs only its points, not its padding.
        c.data.truncate(32 + 24);
        assert_eq!(xyz_points(&c).unwrap().count(), 4);
        c.data.pop();
        assert!(xyz_points(&c).is_err());
    }

    #[test]
    fn a_scan_of_a_wall_on_the_left_gives_d_l() {
        // A wall 1 m to the left (y = 1) seen by beams from −90° to +90°.
        let n = 181;
        let inc = std::f32::consts::PI / (n - 1) as f32;
        let ranges = (0..n)
            .map(|i| {
                let a = -std::f32::consts::FRAC_PI_2 + i as f32 * inc;
                if a.sin() > 0.05 {
                    1.0 / a.sin()
                } else {
                    f32::INFINITY
                }
            })
            .collect();
        let scan = LaserScan {
            angle_min: -std::f32::consts::FRAC_PI_2,
            angle_max: std::f32::consts::FRAC_PI_2,
            angle_increment: inc,
            range_min: 0.05,
            range_max: 10.0,
            ranges,
            ..LaserScan::default()
        };
        let chair = ChairParams::default();
        let f = compute_from_points(
            scan_points(&scan, "base_link").unwrap(),
            &chair,
            &FeatureParams::default(),
        );
        assert!((f.d_l - (1.0 - chair.width / 2.0)).abs() < 1e-4, "{f:?}");
        assert_eq!((f.d_f, f.d_r), (3.0, 3.0));
    }
}
