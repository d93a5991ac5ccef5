//! Every episode's name: its start pose, its seed and its id derive from what the episode
//! *is*, never from where its scene or user stands in the campaign's lists.
//!
//! The rule (also in the README's evaluation section), with `seed` the campaign's `--seed`:
//!
//! - **start pose** k of a scene: drawn by [`super::episode::start_pose_for`] from
//!   [`start_seed`]`(seed, scene, family, k)`. The main, C1 and product sets share one family
//!   of starts (`shared`: the per-scene tables and C1 see the same places); tuning, judging and
//!   the learning curve each have their own (`tune`, `judge`, `curve`). Start k is the same
//!   whatever the number of starts asked for.
//! - **seed** (sensor noise and the user's randomness): [`episode_seed`]`(seed, scene, user,
//!   set, k, replicate)`, where `replicate` is C1's seed index or the learning curve's subset.
//!   The blender and the set's parameter are *not* in it: every blender (and every σ
//!   multiplier or gain) of one (scene, user, start) drives the same episode.
//! - **id**: [`episode_id`] over all of the above plus the blender, the set's parameter and
//!   the guard: 12 hex digits (48 bits; among the default campaign's ~1,400 episodes a
//!   collision has odds of about 10⁻⁸, and `evaluate` refuses a campaign where two ids meet).
//!
//! Scenes are named by their **name** (the RON file's `name`, the `scene` column of
//! `metrics.csv`), not by a hash of their content. A name is readable, it is in every row,
//! so the id is a function of the row's own columns, and it survives edits of the file, so
//! a scene changed for an ablation is driven from the same starts with the same seeds as
//! before. The price: two scenes of one name would share their draws, so a campaign refuses
//! duplicate scene names; and an id re-run after its scene's file was edited re-runs the
//! edited scene.
//!
//! The hash is FNV-1a (64-bit) over a length-prefixed encoding of the fields, finished with
//! SplitMix64's mixer. Both are fixed published algorithms, written out here, so ids and
//! seeds are the same on every Rust version and platform (`std`'s `DefaultHasher` is
//! documented as unstable across releases). FNV-1a alone mixes the last bytes weakly (start
//! 3 and 4 would give near hashes); the finaliser makes every input bit reach every output
//! bit. Nothing here needs a cryptographic hash.

/// FNV-1a's 64-bit offset basis.
const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
/// FNV-1a's 64-bit prime.
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// Hex digits of an episode id (48 of the hash's 64 bits).
pub const EPISODE_ID_HEX_DIGITS: usize = 12;

/// A stable 64-bit hash of a sequence of fields (see the module docs). Each field is written
/// with a type byte and, for strings, its length, so `("ab", "c")` and `("a", "bc")` differ.
#[derive(Debug, Clone, Copy)]
pub struct StableHash(u64);

impl StableHash {
    /// A hash whose first field is `domain` (which quantity it derives: `start`, `seed`, …).
    pub fn new(domain: &str) -> Self {
        Self(FNV_OFFSET).str(domain)
    }

    fn bytes(mut self, b: &[u8]) -> Self {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(FNV_PRIME);
        }
        self
    }

    /// Adds a string field.
    pub fn str(self, s: &str) -> Self {
        self.bytes(b"s")
            .bytes(&(s.len() as u64).to_le_bytes())
            .bytes(s.as_bytes())
    }

    /// Adds an integer field.
    pub fn u64(self, v: u64) -> Self {
        self.bytes(b"u").bytes(&v.to_le_bytes())
    }

    /// Adds an optional number (by its bits; `None` differs from every number).
    pub fn opt_f32(self, v: Option<f32>) -> Self {
        match v {
            Some(x) => self.bytes(b"f").bytes(&x.to_bits().to_le_bytes()),
            None => self.bytes(b"n"),
        }
    }

    /// The hash: the FNV-1a state through SplitMix64's finaliser.
    pub fn finish(self) -> u64 {
        splitmix64_mix(self.0)
    }
}

/// SplitMix64's output mixer (Steele, Lea & Flood 2014): a bijection of u64 with full
/// avalanche.
pub fn splitmix64_mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed start pose `k` of `family` in `scene` is drawn from.
pub fn start_seed(campaign_seed: u64, scene: &str, family: &str, k: usize) -> u64 {
    StableHash::new("start")
        .u64(campaign_seed)
        .str(scene)
        .str(family)
        .u64(k as u64)
        .finish()
}

/// An episode's seed: shared by every blender and parameter of one (scene, user, set, start,
/// replicate).
pub fn episode_seed(
    campaign_seed: u64,
    scene: &str,
    user: &str,
    set: &str,
    k: usize,
    replicate: usize,
) -> u64 {
    StableHash::new("seed")
        .u64(campaign_seed)
        .str(scene)
        .str(user)
        .str(set)
        .u64(k as u64)
        .u64(replicate as u64)
        .finish()
}

/// What names one episode of a campaign (everything its row's identity columns hold).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeKey<'a> {
    /// The campaign's seed.
    pub campaign_seed: u64,
    /// The scene's name.
    pub scene: &'a str,
    /// The user's name.
    pub user: &'a str,
    /// The set's name (`main`, `c1`, …).
    pub set: &'a str,
    /// The set's parameter (σ multiplier, gain, demonstrations per scene).
    pub param: Option<f32>,
    /// C1's seed index, the learning curve's subset; 0 elsewhere.
    pub replicate: usize,
    /// The blender's name.
    pub blend: &'a str,
    /// Whether the safety guard is on.
    pub guard: bool,
    /// The start's index in its family.
    pub start: usize,
}

/// The episode's id: [`EPISODE_ID_HEX_DIGITS`] lowercase hex digits.
pub fn episode_id(k: &EpisodeKey) -> String {
    let h = StableHash::new("episode")
        .u64(k.campaign_seed)
        .str(k.scene)
        .str(k.user)
        .str(k.set)
        .opt_f32(k.param)
        .u64(k.replicate as u64)
        .str(k.blend)
        .u64(u64::from(k.guard))
        .u64(k.start as u64)
        .finish();
    format!(
        "{:0width$x}",
        h >> (64 - 4 * EPISODE_ID_HEX_DIGITS),
        width = EPISODE_ID_HEX_DIGITS
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// FNV-1a's published test vectors, through the finaliser: the hash is the algorithm it
    /// says it is, whatever the Rust version.
    #[test]
    fn fnv1a_matches_its_published_vectors() {
        assert_eq!(StableHash(FNV_OFFSET).0, 0xcbf2_9ce4_8422_2325);
        assert_eq!(StableHash(FNV_OFFSET).bytes(b"a").0, 0xaf63_dc4c_8601_ec8c);
        assert_eq!(
            StableHash(FNV_OFFSET).bytes(b"foobar").0,
            0x8594_4171_f739_67e8
        );
        // SplitMix64's first output from seed 0 is mix(0x9e3779b97f4a7c15).
        assert_eq!(splitmix64_mix(0x9e37_79b9_7f4a_7c15), 0xe220_a839_7b1d_cdaf);
    }

    /// The ids of `metrics.csv` files already written must keep naming the same episodes: a
    /// change of the encoding or the hash fails here.
    #[test]
    fn ids_and_seeds_are_frozen() {
        let key = EpisodeKey {
            campaign_seed: 0,
            scene: "wall_right",
            user: "hard-right@exit",
            set: "c1",
            param: None,
            replicate: 1,
            blend: "variance",
            guard: false,
            start: 3,
        };
        let id = episode_id(&key);
        assert_eq!(id.len(), EPISODE_ID_HEX_DIGITS);
        assert_eq!(id, FROZEN_ID);
        assert_eq!(
            episode_seed(0, "wall_right", "hard-right@exit", "c1", 3, 1),
            FROZEN_SEED
        );
        assert_eq!(start_seed(0, "wall_right", "shared", 3), FROZEN_START_SEED);
    }

    // Computed once by an independent implementation of the same encoding (Python), then
    // frozen.
    const FROZEN_ID: &str = "b91aa3811f0e";
    const FROZEN_SEED: u64 = 17_839_673_248_793_932_601;
    const FROZEN_START_SEED: u64 = 17_202_583_260_091_071_850;

    #[test]
    fn every_field_changes_the_id() {
        let base = EpisodeKey {
            campaign_seed: 0,
            scene: "a",
            user: "cooperative",
            set: "tune",
            param: Some(1.0),
            replicate: 0,
            blend: "variance",
            guard: false,
            start: 0,
        };
        let variants = [
            EpisodeKey {
                campaign_seed: 1,
                ..base
            },
            EpisodeKey { scene: "b", ..base },
            EpisodeKey {
                user: "tremor",
                ..base
            },
            EpisodeKey {
                set: "judge",
                ..base
            },
            EpisodeKey {
                param: Some(2.0),
                ..base
            },
            EpisodeKey {
                param: None,
                ..base
            },
            EpisodeKey {
                replicate: 1,
                ..base
            },
            EpisodeKey {
                blend: "distance",
                ..base
            },
            EpisodeKey {
                guard: true,
                ..base
            },
            EpisodeKey { start: 1, ..base },
        ];
        let mut ids: Vec<String> = variants.iter().map(episode_id).collect();
        ids.push(episode_id(&base));
        let n = ids.len();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), n, "{ids:?}");
        // Length prefixes keep field boundaries: ("ab", "c") ≠ ("a", "bc").
        assert_ne!(
            StableHash::new("x").str("ab").str("c").finish(),
            StableHash::new("x").str("a").str("bc").finish()
        );
    }
}
