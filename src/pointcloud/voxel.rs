//! The voxel-grid filter that decimates a cloud before it feeds the occupancy grid.
//!
//! The table from voxel keys to running sums is hand-rolled (open addressing with linear
//! probing over packed 63-bit keys): `std`'s `HashMap` and maintained crates such as
//! `hashbrown` or `ahash` maps are general-purpose tables that cost several times more per
//! lookup here, and the output order must not depend on a hasher's seed (it is sorted by key
//! anyway, so any table would do for correctness, only not as fast).

use glam::Vec3;

use super::{PixelStatus, PointCloud};

/// A voxel-grid filter (like PCL's `VoxelGrid`, which move_base's costmap feeds use): the
/// valid points are binned into cubes of side `voxel_m` and each occupied cube gives the
/// centroid of its points. Output is sorted by voxel (deterministic). A `voxel_m` that is
/// not a positive finite number returns all valid points unchanged.
pub fn voxel_downsample(cloud: &PointCloud, voxel_m: f32) -> Vec<Vec3> {
    if !(voxel_m.is_finite() && voxel_m > 0.0) {
        return cloud.valid_points().collect();
    }
    let inv = 1.0 / voxel_m;
    const BIAS: i32 = 1 << 20;
    const CHUNK: usize = 64;
    let limit = BIAS as f32;
    let mut map = VoxelTable::new();
    // Neighbouring pixels mostly fall in the same voxel: accumulate runs before hashing.
    let (mut run_key, mut run_sum, mut run_n) = (u64::MAX, Vec3::ZERO, 0u32);
    let mut keys = [u64::MAX; CHUNK];
    for (pc, sc) in cloud.points.chunks(CHUNK).zip(cloud.status.chunks(CHUNK)) {
        // Keys first, in a straight-line loop; an invalid or absurd point gets u64::MAX.
        for ((k, p), s) in keys.iter_mut().zip(pc).zip(sc) {
            let q = *p * inv;
            let ok = *s == PixelStatus::Valid
                && q.x.abs() < limit
                && q.y.abs() < limit
                && q.z.abs() < limit;
            // Floor without a library call or a saturating cast (`floor` is a libm call on
            // baseline x86-64): adding 1.5·2²³ rounds to an integer, one is taken off where
            // that rounded up, and the same addition leaves floor + 2²² in the low mantissa
            // bits, from which the biased index follows. NaN is masked by `ok`.
            const M: f32 = 12_582_912.0;
            let fl = |x: f32| {
                let r = (x + M) - M;
                let f = if r > x { r - 1.0 } else { r };
                (((f + M).to_bits() & 0x7F_FFFF) as i32 - (1 << 22) + BIAS) as u64 & 0x1F_FFFF
            };
            let key = (fl(q.x) << 42) | (fl(q.y) << 21) | fl(q.z);
            *k = if ok { key } else { u64::MAX };
        }
        for (&key, p) in keys.iter().zip(pc) {
            if key == u64::MAX {
                continue;
            }
            if key == run_key {
                run_sum += *p;
                run_n += 1;
            } else {
                if run_n > 0 {
                    map.add(run_key, run_sum, run_n);
                }
                (run_key, run_sum, run_n) = (key, *p, 1);
            }
        }
    }
    if run_n > 0 {
        map.add(run_key, run_sum, run_n);
    }
    let centroid = |k: usize| {
        let (s, c) = map.sums[k];
        s / c as f32
    };
    match key_order(&map.keys) {
        Some(order) => order.iter().map(|&k| centroid(k as usize)).collect(),
        None => {
            let mut cells: Vec<(u64, Vec3)> = (0..map.keys.len())
                .map(|k| (map.keys[k], centroid(k)))
                .collect();
            cells.sort_unstable_by_key(|c| c.0);
            cells.into_iter().map(|c| c.1).collect()
        }
    }
}

/// The indices of `keys` (distinct packed voxel keys) in increasing key order, by a radix
/// sort of compact keys: each 21-bit coordinate less its minimum, packed in as few bits as
/// the cloud's extent needs (the order of the packed keys is that of the keys, so the
/// result is the sort's). `None` when the extent needs more than 32 bits or there are
/// too few keys for the radix passes to pay.
fn key_order(keys: &[u64]) -> Option<Vec<u32>> {
    const FIELD: u64 = 0x1F_FFFF;
    const DIGIT: u32 = 11;
    if keys.len() < 256 || keys.len() > u32::MAX as usize {
        return None;
    }
    let parts = |k: u64| [k >> 42, (k >> 21) & FIELD, k & FIELD];
    let (mut lo, mut hi) = ([FIELD; 3], [0u64; 3]);
    for &k in keys {
        for (i, c) in parts(k).into_iter().enumerate() {
            lo[i] = lo[i].min(c);
            hi[i] = hi[i].max(c);
        }
    }
    let bits: Vec<u32> = (0..3)
        .map(|i| 64 - (hi[i] - lo[i]).leading_zeros())
        .collect();
    let total = bits.iter().sum::<u32>();
    if total > 32 {
        return None;
    }
    let (sy, sx) = (bits[2], bits[1] + bits[2]);
    let mut cur: Vec<(u32, u32)> = keys
        .iter()
        .enumerate()
        .map(|(i, &k)| {
            let [x, y, z] = parts(k);
            let c = ((x - lo[0]) << sx) | ((y - lo[1]) << sy) | (z - lo[2]);
            (c as u32, i as u32)
        })
        .collect();
    let mut next = vec![(0u32, 0u32); cur.len()];
    let mut shift = 0;
    while shift < total {
        let mut count = [0u32; 1 << DIGIT];
        let digit = |c: u32| ((c >> shift) & ((1 << DIGIT) - 1)) as usize;
        for e in &cur {
            count[digit(e.0)] += 1;
        }
        let mut at = 0u32;
        for c in count.iter_mut() {
            (*c, at) = (at, at + *c);
        }
        for &e in &cur {
            let d = digit(e.0);
            next[count[d] as usize] = e;
            count[d] += 1;
        }
        std::mem::swap(&mut cur, &mut next);
        shift += DIGIT;
    }
    Some(cur.into_iter().map(|e| e.1).collect())
}

/// An open-addressing (linear probing) table from packed voxel keys to running sums: a
/// few nanoseconds a lookup where a general `HashMap` takes several times that.
struct VoxelTable {
    /// Slot → index into `keys`/`sums` plus one (0: empty).
    slots: Vec<u32>,
    keys: Vec<u64>,
    sums: Vec<(Vec3, u32)>,
}

/// Slots of a new [`VoxelTable`] (a power of two; it doubles when half full).
const INITIAL_SLOTS: usize = 1 << 14;

impl VoxelTable {
    fn new() -> Self {
        Self {
            slots: vec![0; INITIAL_SLOTS],
            keys: Vec::new(),
            sums: Vec::new(),
        }
    }

    fn slot(&self, key: u64) -> usize {
        let z = (key ^ (key >> 29)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        ((z ^ (z >> 32)) as usize) & (self.slots.len() - 1)
    }

    fn add(&mut self, key: u64, sum: Vec3, n: u32) {
        let mask = self.slots.len() - 1;
        let mut i = self.slot(key);
        loop {
            let e = self.slots[i];
            if e == 0 {
                self.slots[i] = self.keys.len() as u32 + 1;
                self.keys.push(key);
                self.sums.push((sum, n));
                if self.keys.len() * 2 > self.slots.len() {
                    self.grow();
                }
                return;
            }
            let k = (e - 1) as usize;
            if self.keys[k] == key {
                self.sums[k].0 += sum;
                self.sums[k].1 += n;
                return;
            }
            i = (i + 1) & mask;
        }
    }

    fn grow(&mut self) {
        self.slots = vec![0; self.slots.len() * 2];
        let mask = self.slots.len() - 1;
        for (k, &key) in self.keys.iter().enumerate() {
            let mut i = self.slot(key);
            while self.slots[i] != 0 {
                i = (i + 1) & mask;
            }
            self.slots[i] = k as u32 + 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The radix order is the sort's, for clouds around the origin (negative coordinates
    /// included) and for extents that need the fallback.
    #[test]
    fn key_order_is_the_sorted_order() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
        let pack = |x: i32, y: i32, z: i32| {
            let f = |c: i32| ((c + (1 << 20)) as u64) & 0x1F_FFFF;
            (f(x) << 42) | (f(y) << 21) | f(z)
        };
        // (keys, coordinates in -extent..=extent, whether the packed keys fit 32 bits)
        for (n, extent, fits) in [
            (300, 8, true),
            (5000, 100, true),
            (20000, 500, true),
            (3000, 1000, false),
            (3000, 400_000, false),
        ] {
            let mut keys: Vec<u64> = (0..n)
                .map(|_| {
                    let mut c = || rng.random_range(-extent..=extent);
                    pack(c(), c(), c())
                })
                .collect();
            keys.sort_unstable();
            keys.dedup();
            // A shuffled order, as the table's insertion order is.
            for i in (1..keys.len()).rev() {
                keys.swap(i, rng.random_range(0..=i));
            }
            let mut sorted: Vec<u32> = (0..keys.len() as u32).collect();
            sorted.sort_unstable_by_key(|&i| keys[i as usize]);
            match key_order(&keys) {
                Some(order) => {
                    assert!(fits, "extent {extent}");
                    assert_eq!(order, sorted, "extent {extent}");
                }
                None => assert!(!fits, "extent {extent} fell back"),
            }
        }
        assert!(
            key_order(&[3, 1, 2]).is_none(),
            "too few keys for the radix passes"
        );
    }
}
