//! `blendchair evaluate diff A B`: what differs between two finished evaluations — their
//! provenance (configuration field by field, inputs by hash, program, commit, seed, command)
//! beside the change of each headline metric per set and blender.

use std::collections::BTreeMap;
use std::path::Path;

use crate::config::provenance::Provenance;
use crate::error::InputError;

use super::manifest::{self, MANIFEST_FILE};

/// A headline metric of a group of rows: its name and the column it averages.
const METRICS: &[(&str, &str)] = &[
    ("success", "success"),
    ("collision-free", "collisions"),
    ("authority", "authority"),
    ("time (s)", "time_s"),
    ("min clearance (m)", "min_clearance_m"),
];

/// The means of one group of rows (a set and a blender).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GroupSummary {
    /// Rows in the group.
    pub episodes: usize,
    /// Each of [`METRICS`]' means (`None` where no row has a value).
    pub means: Vec<Option<f64>>,
}

/// The difference of two evaluations.
#[derive(Debug, Clone, PartialEq)]
pub struct ResultDiff {
    /// What differs in their provenance: (what, in A, in B).
    pub provenance: Vec<(String, String, String)>,
    /// Per (set, blender): A's and B's summaries (`None`: the group is in one only).
    pub groups: BTreeMap<(String, String), (Option<GroupSummary>, Option<GroupSummary>)>,
}

/// Reads two evaluation folders and compares them. A folder without a manifest (an
/// unfinished run, or not an evaluation) or without provenance (written before it was
/// recorded) is an [`InputError`].
pub fn diff_results(a: &Path, b: &Path) -> Result<ResultDiff, InputError> {
    let (pa, pb) = (provenance(a)?, provenance(b)?);
    let (ga, gb) = (summaries(a)?, summaries(b)?);
    let mut groups: BTreeMap<_, (Option<GroupSummary>, Option<GroupSummary>)> = BTreeMap::new();
    for (k, s) in ga {
        groups.entry(k).or_default().0 = Some(s);
    }
    for (k, s) in gb {
        groups.entry(k).or_default().1 = Some(s);
    }
    Ok(ResultDiff {
        provenance: pa.differences(&pb),
        groups,
    })
}

fn provenance(dir: &Path) -> Result<Provenance, InputError> {
    let m = manifest::read_checked(dir)?;
    m.provenance.ok_or_else(|| {
        InputError::new(
            dir.join(MANIFEST_FILE),
            "the manifest records no provenance (written by an older blendchair); re-run the evaluation",
        )
    })
}

fn summaries(dir: &Path) -> Result<BTreeMap<(String, String), GroupSummary>, InputError> {
    let path = dir.join("metrics.csv");
    let bad = |place: String, e: String| InputError::at(&path, place, e);
    let mut r = csv::Reader::from_path(&path).map_err(|e| InputError::new(&path, e.to_string()))?;
    let headers = r
        .headers()
        .map_err(|e| bad("header".into(), e.to_string()))?
        .clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let (set, blend) = match (col("set"), col("blend")) {
        (Some(s), Some(b)) => (s, b),
        _ => {
            return Err(bad(
                "header".into(),
                "expected the columns `set` and `blend`".into(),
            ));
        }
    };
    let cols: Vec<Option<usize>> = METRICS.iter().map(|(_, c)| col(c)).collect();
    // Per group: rows, and per metric (sum, count of rows with a value).
    type Sums = (usize, Vec<(f64, usize)>);
    let mut sums: BTreeMap<(String, String), Sums> = BTreeMap::new();
    for (i, row) in r.records().enumerate() {
        let row = row.map_err(|e| bad(format!("row {}", i + 2), e.to_string()))?;
        let key = (row[set].to_string(), row[blend].to_string());
        let entry = sums
            .entry(key)
            .or_insert_with(|| (0, vec![(0.0, 0); METRICS.len()]));
        entry.0 += 1;
        for (m, c) in cols.iter().enumerate() {
            let Some(c) = c else { continue };
            let cell = &row[*c];
            let v = match (METRICS[m].1, cell) {
                (_, "") => None,
                (_, "true") => Some(1.0),
                (_, "false") => Some(0.0),
                // A row is collision-free when it has no collision.
                ("collisions", n) => n.parse::<f64>().ok().map(|n| f64::from(u8::from(n == 0.0))),
                (_, n) => n.parse::<f64>().ok(),
            };
            if let Some(v) = v.filter(|v| v.is_finite()) {
                entry.1[m].0 += v;
                entry.1[m].1 += 1;
            }
        }
    }
    Ok(sums
        .into_iter()
        .map(|(k, (n, s))| {
            let means = s
                .into_iter()
                .map(|(sum, count)| (count > 0).then(|| sum / count as f64))
                .collect();
            (k, GroupSummary { episodes: n, means })
        })
        .collect())
}

impl ResultDiff {
    /// The comparison as Markdown-like text: provenance first, then one table row per
    /// group and metric whose value changed.
    pub fn render(&self, a: &Path, b: &Path) -> String {
        let mut out = format!("A = {}\nB = {}\n\n", a.display(), b.display());
        if self.provenance.is_empty() {
            out.push_str(
                "Provenance: identical (configuration, inputs, program, seed, command).\n",
            );
        } else {
            out.push_str("Provenance differs:\n");
            for (what, va, vb) in &self.provenance {
                out.push_str(&format!("  {what}: {va} → {vb}\n"));
            }
        }
        out.push_str("\nMetrics (mean per set and blender; only what changed):\n");
        out.push_str("  set | blend | metric | A | B | B − A\n");
        let mut changed = 0;
        for ((set, blend), (ga, gb)) in &self.groups {
            let (Some(ga), Some(gb)) = (ga, gb) else {
                let which = if ga.is_some() { "A" } else { "B" };
                out.push_str(&format!("  {set} | {blend} | (only in {which}) | | |\n"));
                changed += 1;
                continue;
            };
            if ga.episodes != gb.episodes {
                out.push_str(&format!(
                    "  {set} | {blend} | episodes | {} | {} | {:+}\n",
                    ga.episodes,
                    gb.episodes,
                    gb.episodes as i64 - ga.episodes as i64
                ));
                changed += 1;
            }
            for (m, (name, _)) in METRICS.iter().enumerate() {
                let (va, vb) = (ga.means[m], gb.means[m]);
                if va == vb {
                    continue;
                }
                changed += 1;
                let f = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.3}"));
                let d = va
                    .zip(vb)
                    .map_or("–".to_string(), |(x, y)| format!("{:+.3}", y - x));
                out.push_str(&format!(
                    "  {set} | {blend} | {name} | {} | {} | {d}\n",
                    f(va),
                    f(vb)
                ));
            }
        }
        if changed == 0 {
            out.push_str("  (no metric changed)\n");
        }
        out
    }
}
