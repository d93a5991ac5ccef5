//! A campaign in shards: `evaluate --shard K/N` runs the K-th of N disjoint slices of the
//! campaign's episodes and writes a *partial result* into its folder; `evaluate merge DIR…`
//! checks that the folders are the N shards of one campaign, each once, and rebuilds the
//! campaign's result from their rows ([`Campaign::assemble`]): the same `metrics.csv` and
//! `report.md` an unsharded run writes.
//!
//! **The slices.** Shard K of N holds every N-th episode of
//! [`Campaign::shardable_episodes`] from position K − 1: deterministic (the list is a function
//! of the campaign), disjoint, together complete, and each shard mixes every set, so the
//! shards cost about the same. The judging set depends on what the tuning chose, which no
//! shard knows, so the shards run the judging episodes of *every* candidate setting and the
//! merge keeps those of the chosen ones (episode ids and seeds do not depend on the choice:
//! the kept rows are the rows an unsharded run computes). The price is the judging episodes
//! of the settings not chosen: in the default campaign 336 of 1,752 episodes.
//!
//! **A partial result** is a folder with
//! - `metrics.csv`: the shard's rows, as an unsharded `metrics.csv` holds them;
//! - `traces.json`: the per-tick traces of the shard's episodes that the report's Fig. 5
//!   plots draw (the main matrix's start 0), every number as its `f32` bits (exact, NaN
//!   included);
//! - `shard.json` ([`ShardInfo`]), written last: which shard of how many, the campaign's
//!   fingerprint (flags, configuration, input files' hashes, program and commit, every
//!   episode id), the command line, the ids it ran. A folder without it is an unfinished shard.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::campaign::{Campaign, CampaignResult};
use super::episode::{EpisodeMetrics, Trace};
use crate::error::InputError;
use crate::scene::TaskPhase;

/// The file that marks a finished shard and says what it is.
pub const SHARD_FILE: &str = "shard.json";
/// The shard's traces.
pub const TRACES_FILE: &str = "traces.json";
/// The shard's rows.
pub const METRICS_FILE: &str = "metrics.csv";
/// [`ShardInfo::format`].
pub const SHARD_FORMAT: u32 = 1;

/// `K/N`: the K-th (1-based) of N shards.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct ShardSpec {
    /// K, 1 ≤ K ≤ N.
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

impl ShardSpec {
    /// Parses `K/N` (`--shard`'s value).
    pub fn parse(text: &str) -> Result<Self, InputError> {
        let bad = |why: &str| {
            InputError::value(
                "--shard",
                format!(
                    "expected K/N with 1 ≤ K ≤ N (e.g. 2/8: the second of eight shards), got `{text}`: {why}"
                ),
            )
        };
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| bad("no `/` between K and N"))?;
        let parse = |s: &str, what: &str| {
            s.trim()
                .parse::<usize>()
                .map_err(|_| bad(&format!("{what} is not a whole number")))
        };
        let (index, count) = (parse(k, "K")?, parse(n, "N")?);
        if count == 0 {
            return Err(bad("N must be at least 1"));
        }
        if index == 0 || index > count {
            return Err(bad("K must be between 1 and N"));
        }
        Ok(Self { index, count })
    }
}

impl std::fmt::Display for ShardSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// `shard.json`: what a finished shard is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardInfo {
    /// [`SHARD_FORMAT`].
    pub format: u32,
    /// K.
    pub shard: usize,
    /// N.
    pub of: usize,
    /// The campaign's fingerprint: shards merge only with shards of the same one.
    pub campaign: String,
    /// The command line that ran the shard (the merge re-reads the campaign's flags from it).
    pub command: Vec<String>,
    /// Wall-clock time of the shard's episodes, s.
    pub wall_seconds: f64,
    /// The ids of the episodes it ran, in order.
    pub ids: Vec<String>,
}

impl ShardInfo {
    /// The shard as `K/N`.
    pub fn spec(&self) -> ShardSpec {
        ShardSpec {
            index: self.shard,
            count: self.of,
        }
    }
}

/// A trace as `traces.json` holds it: every number by its bits.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct StoredTrace {
    episode: String,
    t: Vec<u32>,
    user_omega: Vec<u32>,
    exec_omega: Vec<u32>,
    planner_omega: Vec<u32>,
    beta: Vec<u32>,
    phase: Vec<Option<TaskPhase>>,
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn floats(v: &[u32]) -> Vec<f32> {
    v.iter().map(|&b| f32::from_bits(b)).collect()
}

impl StoredTrace {
    fn of(episode: &str, t: &Trace) -> Self {
        Self {
            episode: episode.to_string(),
            t: bits(&t.t),
            user_omega: bits(&t.user_omega),
            exec_omega: bits(&t.exec_omega),
            planner_omega: bits(&t.planner_omega),
            beta: bits(&t.beta),
            phase: t.phase.clone(),
        }
    }

    fn trace(&self) -> Trace {
        Trace {
            t: floats(&self.t),
            user_omega: floats(&self.user_omega),
            exec_omega: floats(&self.exec_omega),
            planner_omega: floats(&self.planner_omega),
            beta: floats(&self.beta),
            phase: self.phase.clone(),
        }
    }
}

/// Marks `dir` as holding no finished shard: removes its `shard.json`, if any (before the
/// first episode runs, as `evaluate` removes its manifest).
pub fn mark_incomplete(dir: &Path) -> std::io::Result<()> {
    match std::fs::remove_file(dir.join(SHARD_FILE)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    }
}

/// Writes a shard's partial result into `dir`: its rows, its traces, then `shard.json`
/// last; each file atomically.
pub fn write_partial(
    dir: &Path,
    info: &ShardInfo,
    rows: &[(EpisodeMetrics, Option<Trace>)],
) -> std::io::Result<Vec<PathBuf>> {
    let metrics: Vec<EpisodeMetrics> = rows.iter().map(|(m, _)| m.clone()).collect();
    let traces: Vec<StoredTrace> = rows
        .iter()
        .filter_map(|(m, t)| t.as_ref().map(|t| StoredTrace::of(&m.episode, t)))
        .collect();
    let files = [
        dir.join(METRICS_FILE),
        dir.join(TRACES_FILE),
        dir.join(SHARD_FILE),
    ];
    super::report::write_metrics(&files[0], &metrics)?;
    let json = serde_json::to_vec(&traces).map_err(std::io::Error::other)?;
    crate::error::write_atomically(&files[1], &json)?;
    let json = serde_json::to_vec_pretty(info).map_err(std::io::Error::other)?;
    crate::error::write_atomically(&files[2], &json)?;
    Ok(files.to_vec())
}

/// Reads `dir/shard.json`: an [`InputError`] naming the file when the folder holds no
/// finished shard.
pub fn read_info(dir: &Path) -> Result<ShardInfo, InputError> {
    let path = dir.join(SHARD_FILE);
    if !path.exists() {
        return Err(InputError::new(
            &path,
            "no shard.json: the folder holds no finished shard (`evaluate --shard K/N --out DIR` writes it last; a shard still running or killed has none)",
        ));
    }
    let text = crate::error::read_text(&path, "shard")?;
    let info: ShardInfo = serde_json::from_str(&text).map_err(|e| {
        InputError::at(
            &path,
            format!("line {}, column {}", e.line(), e.column()),
            format!("not a shard description: {e}"),
        )
    })?;
    if info.format != SHARD_FORMAT {
        return Err(InputError::new(
            &path,
            format!(
                "shard format {} (this blendchair reads {SHARD_FORMAT}): re-run the shard",
                info.format
            ),
        ));
    }
    if info.of == 0 || info.shard == 0 || info.shard > info.of {
        return Err(InputError::new(
            &path,
            format!(
                "shard {}/{} is not a shard (1 ≤ K ≤ N)",
                info.shard, info.of
            ),
        ));
    }
    Ok(info)
}

/// Checks that `shards` (folder, its `shard.json`) are the N shards of one campaign, each
/// once; returns them in shard order. Every refusal names the file it is about.
pub fn check_set(
    mut shards: Vec<(PathBuf, ShardInfo)>,
) -> Result<Vec<(PathBuf, ShardInfo)>, InputError> {
    let Some((first_dir, first)) = shards.first().cloned() else {
        return Err(InputError::value(
            "evaluate merge",
            "no shard folders given",
        ));
    };
    let first_file = first_dir.join(SHARD_FILE);
    for (dir, info) in &shards[1..] {
        let file = dir.join(SHARD_FILE);
        if info.campaign != first.campaign {
            return Err(InputError::new(
                &file,
                format!(
                    "shard {} is of another campaign than {} (shard {}): their flags, seed, configuration, input files or program differ (fingerprints {} and {})",
                    info.spec(),
                    first_file.display(),
                    first.spec(),
                    info.campaign,
                    first.campaign
                ),
            ));
        }
        if info.of != first.of {
            return Err(InputError::new(
                &file,
                format!(
                    "shard {} is one of {} shards, {} one of {}: the shards of one merge must be one split",
                    info.spec(),
                    info.of,
                    first_file.display(),
                    first.of
                ),
            ));
        }
    }
    shards.sort_by_key(|(_, i)| i.shard);
    for pair in shards.windows(2) {
        if pair[0].1.shard == pair[1].1.shard {
            return Err(InputError::new(
                pair[1].0.join(SHARD_FILE),
                format!(
                    "shard {} is given twice (also {})",
                    pair[1].1.spec(),
                    pair[0].0.join(SHARD_FILE).display()
                ),
            ));
        }
    }
    let have: BTreeSet<usize> = shards.iter().map(|(_, i)| i.shard).collect();
    let missing: Vec<String> = (1..=first.of)
        .filter(|k| !have.contains(k))
        .map(|k| format!("{k}/{}", first.of))
        .collect();
    if !missing.is_empty() {
        return Err(InputError::value(
            "evaluate merge",
            format!(
                "shard {} missing: the merge needs all {} shards of the campaign of {} (given: {})",
                missing.join(", "),
                first.of,
                first_file.display(),
                shards
                    .iter()
                    .map(|(d, i)| format!("{} ({})", d.display(), i.spec()))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    Ok(shards)
}

/// Reads one shard's rows and traces, by episode id, checking that they are exactly the
/// episodes shard `info` of `campaign` runs.
fn read_rows(
    dir: &Path,
    info: &ShardInfo,
    campaign: &Campaign,
) -> Result<BTreeMap<String, (EpisodeMetrics, Option<Trace>)>, InputError> {
    let path = dir.join(METRICS_FILE);
    let mut reader = csv::Reader::from_path(&path)
        .map_err(|e| InputError::new(&path, format!("cannot read the shard's rows: {e}")))?;
    let mut rows = BTreeMap::new();
    for (i, r) in reader.deserialize::<EpisodeMetrics>().enumerate() {
        let m = r.map_err(|e| InputError::at(&path, format!("row {}", i + 2), e.to_string()))?;
        let id = m.episode.clone();
        if rows.insert(id.clone(), (m, None)).is_some() {
            return Err(InputError::at(
                &path,
                format!("row {}", i + 2),
                format!("episode {id} is listed twice"),
            ));
        }
    }
    let expected: BTreeSet<String> = campaign
        .shard(info.shard, info.of)
        .into_iter()
        .map(|e| e.id)
        .collect();
    let got: BTreeSet<String> = rows.keys().cloned().collect();
    if got != expected {
        let extra: Vec<&String> = got.difference(&expected).take(3).collect();
        let lacking: Vec<&String> = expected.difference(&got).take(3).collect();
        return Err(InputError::new(
            &path,
            format!(
                "holds {} rows where shard {} of this campaign has {} episodes (not of it: {extra:?}; missing: {lacking:?})",
                got.len(),
                info.spec(),
                expected.len()
            ),
        ));
    }
    let tpath = dir.join(TRACES_FILE);
    let text = crate::error::read_text(&tpath, "traces")?;
    let traces: Vec<StoredTrace> = serde_json::from_str(&text).map_err(|e| {
        InputError::at(
            &tpath,
            format!("line {}, column {}", e.line(), e.column()),
            format!("not a shard's traces: {e}"),
        )
    })?;
    for t in traces {
        let Some(row) = rows.get_mut(&t.episode) else {
            return Err(InputError::new(
                &tpath,
                format!("a trace of episode {}, which has no row", t.episode),
            ));
        };
        row.1 = Some(t.trace());
    }
    Ok(rows)
}

/// The campaign's result from its shards (from [`check_set`]): every row read back, checked
/// against the episodes of its shard, then assembled as an unsharded run would have them.
/// Wall time: the sum of the shards' (the episodes' cost, not the time the merge waited).
pub fn merge(
    campaign: &Campaign,
    shards: &[(PathBuf, ShardInfo)],
) -> Result<CampaignResult, InputError> {
    let mut rows = BTreeMap::new();
    for (dir, info) in shards {
        rows.extend(read_rows(dir, info, campaign)?);
    }
    let mut result = campaign.assemble(&rows).map_err(|missing| {
        InputError::value(
            "evaluate merge",
            format!("no shard holds the row of episode {missing}"),
        )
    })?;
    result.wall_seconds = shards.iter().map(|(_, i)| i.wall_seconds).sum();
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_specs_parse_and_refuse() {
        assert_eq!(
            ShardSpec::parse("2/3").unwrap(),
            ShardSpec { index: 2, count: 3 }
        );
        assert_eq!(ShardSpec::parse("1/1").unwrap().to_string(), "1/1");
        for bad in ["0/3", "4/3", "a/b", "3", "1/0", "", "-1/3", "1/3/4"] {
            let e = ShardSpec::parse(bad).unwrap_err();
            assert_eq!(e.place, "--shard", "{bad}");
            assert!(e.message.contains(&format!("`{bad}`")), "{e}");
        }
    }

    #[test]
    fn traces_keep_every_bit() {
        let t = Trace {
            t: vec![0.0, 0.01],
            user_omega: vec![f32::NAN, -0.0],
            exec_omega: vec![1.5e-39, f32::INFINITY],
            planner_omega: vec![f32::NAN, 0.1],
            beta: vec![0.3, f32::NAN],
            phase: vec![None, Some(TaskPhase::Exit)],
        };
        let json = serde_json::to_string(&StoredTrace::of("x", &t)).unwrap();
        let back: StoredTrace = serde_json::from_str(&json).unwrap();
        let u = back.trace();
        assert_eq!(bits(&u.user_omega), bits(&t.user_omega));
        assert_eq!(bits(&u.exec_omega), bits(&t.exec_omega));
        assert_eq!(bits(&u.beta), bits(&t.beta));
        assert_eq!(u.phase, t.phase);
    }

    /// The monitor branch's columns (failure class, collisions by driver, their detail,
    /// the monitor's ticks) survive being written and read back: the merge re-writes
    /// `metrics.csv` byte for byte.
    #[test]
    fn metrics_rows_with_failures_and_collision_detail_round_trip() {
        use crate::eval::episode::Failure;
        let mut rows = Vec::new();
        for (k, f) in [
            None,
            Some(Failure::NoDoorway),
            Some(Failure::NoPath),
            Some(Failure::Stuck),
            Some(Failure::Collision),
            Some(Failure::Timeout),
        ]
        .into_iter()
        .enumerate()
        {
            let mut m = EpisodeMetrics::empty();
            m.episode = format!("{k:012x}");
            m.monitor = k % 2 == 0;
            m.failure = f;
            m.collisions = k;
            m.collisions_user = k / 2;
            m.collisions_blend = k - k / 2;
            m.collision_detail = if k == 0 {
                String::new()
            } else {
                "1.25 active blend; 3.50 off user, \"quoted\"".into()
            };
            m.monitor_slowed = 7 * k as u32;
            m.monitor_stopped = 3;
            m.min_clearance_m = 0.1 + k as f32 * 1e-7;
            rows.push(m);
        }
        let csv = crate::eval::report::metrics_csv(&rows).unwrap();
        let back: Vec<EpisodeMetrics> = csv::Reader::from_reader(csv.as_slice())
            .deserialize()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(back.len(), rows.len());
        assert_eq!(back[3].failure, Some(Failure::Stuck));
        assert_eq!(back[0].failure, None);
        assert_eq!(crate::eval::report::metrics_csv(&back).unwrap(), csv);
    }
}
