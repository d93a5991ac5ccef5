//! Issue 15 item 3: `evaluate --shard K/N` and `evaluate merge` give the unsharded campaign's
//! files; the merge refuses shards of another campaign, a missing or a duplicated shard, and
//! `--shard` refuses what is not `K/N` with 1 ≤ K ≤ N (exit code 2, naming the file or flag).

use std::path::Path;

use crate::cli::blendchair;

/// A small campaign with every set, two candidate settings per blender (so the shards run
/// judging episodes the merge must drop) and a one-demonstration learning curve.
const SMALL: [&str; 37] = [
    "--scenes",
    "scenes/wall_right.ron",
    "--blend",
    "variance",
    "distance",
    "--users",
    "cooperative",
    "--starts",
    "1",
    "--sweep-starts",
    "1",
    "--judge-starts",
    "1",
    "--sigma-multipliers",
    "1",
    "2",
    "--gains",
    "1",
    "2",
    "--c1-starts",
    "1",
    "--c1-seeds",
    "1",
    "--product-starts",
    "0",
    "--curve-per-scene",
    "1",
    "--curve-subsets",
    "1",
    "--curve-users",
    "hard-left@exit",
    "--curve-starts",
    "1",
    "--doorway",
    "truth",
    "--timeout",
    "4",
];

fn evaluate(extra: &[&str]) -> (i32, String, String) {
    let mut args = vec!["evaluate"];
    args.extend(SMALL);
    args.extend_from_slice(extra);
    blendchair(&args)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The report without its wall-time line (the third: "N episodes in T s of wall time …").
fn report_without_wall_time(dir: &Path) -> String {
    let text = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[2].contains("s of wall time"), "{}", lines[2]);
    lines
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != 2)
        .map(|(_, l)| *l)
        .collect::<Vec<_>>()
        .join("\n")
}

fn plots(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir.join("plots"))
        .unwrap()
        .flatten()
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn a_three_way_sharded_campaign_merges_into_the_unsharded_one() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("evaluation");
    // Unsharded, then moved aside: the merge writes into the same folder, so even the
    // report's re-run commands (which name `--out`) must be the same.
    let (code, _, err) = evaluate(&["--seed", "5", "--out", s(&out)]);
    assert_eq!(code, 0, "{err}");
    let whole = dir.path().join("whole");
    std::fs::rename(&out, &whole).unwrap();
    let shards: Vec<_> = (1..=3)
        .map(|k| dir.path().join(format!("shard{k}")))
        .collect();
    for (k, d) in shards.iter().enumerate() {
        let spec = format!("{}/3", k + 1);
        let (code, stdout, err) = evaluate(&["--seed", "5", "--shard", &spec, "--out", s(d)]);
        assert_eq!(code, 0, "{spec}: {err}");
        assert!(stdout.contains(&format!("shard {spec}")), "{stdout}");
        assert!(d.join("shard.json").is_file() && d.join("traces.json").is_file());
    }
    // The shards are disjoint and together hold every episode, judging at every candidate
    // setting included: more rows than the campaign keeps.
    let ids = |d: &Path| -> Vec<String> {
        csv::Reader::from_path(d.join("metrics.csv"))
            .unwrap()
            .records()
            .map(|r| r.unwrap()[0].to_string())
            .collect()
    };
    let mut all: Vec<String> = shards.iter().flat_map(|d| ids(d)).collect();
    let n_shard_rows = all.len();
    all.sort();
    all.dedup();
    assert_eq!(all.len(), n_shard_rows, "the shards overlap");
    let whole_ids = ids(&whole);
    assert!(n_shard_rows > whole_ids.len(), "{n_shard_rows}");
    assert!(whole_ids.iter().all(|id| all.contains(id)));
    // Merged, the shards given in any order.
    let (code, stdout, err) = blendchair(&[
        "evaluate",
        "merge",
        s(&shards[2]),
        s(&shards[0]),
        s(&shards[1]),
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("report:"), "{stdout}");
    assert_eq!(
        std::fs::read(out.join("metrics.csv")).unwrap(),
        std::fs::read(whole.join("metrics.csv")).unwrap(),
        "metrics.csv differs from the unsharded run's"
    );
    assert_eq!(
        report_without_wall_time(&out),
        report_without_wall_time(&whole)
    );
    // The Fig. 5 plots come from the shards' traces: the same images.
    let (p, q) = (plots(&out), plots(&whole));
    assert!(!p.is_empty());
    assert_eq!(p, q, "the plots differ");
    assert!(blendchair::eval::manifest::read(&out).is_some());

    // A missing shard.
    let (code, _, err) = blendchair(&[
        "evaluate",
        "merge",
        s(&shards[0]),
        s(&shards[1]),
        "--out",
        s(&dir.path().join("m1")),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("3/3") && err.contains("missing"), "{err}");
    // A duplicated one.
    let (code, _, err) = blendchair(&[
        "evaluate",
        "merge",
        s(&shards[0]),
        s(&shards[1]),
        s(&shards[1]),
        s(&shards[2]),
        "--out",
        s(&dir.path().join("m2")),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("given twice") && err.contains(s(&shards[1].join("shard.json"))),
        "{err}"
    );
    // A shard of another campaign (another seed) among them.
    let other = dir.path().join("other2");
    let (code, _, err) = blendchair(&[
        "evaluate",
        "--scenes",
        "scenes/wall_right.ron",
        "--blend",
        "distance",
        "--users",
        "cooperative",
        "--starts",
        "1",
        "--sweep-starts",
        "0",
        "--doorway",
        "truth",
        "--timeout",
        "2",
        "--seed",
        "6",
        "--shard",
        "2/3",
        "--out",
        s(&other),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = blendchair(&[
        "evaluate",
        "merge",
        s(&shards[0]),
        s(&other),
        s(&shards[2]),
        "--out",
        s(&dir.path().join("m3")),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("another campaign") && err.contains(s(&other.join("shard.json"))),
        "{err}"
    );
    // An unfinished shard (no shard.json).
    let unfinished = dir.path().join("unfinished");
    std::fs::create_dir_all(&unfinished).unwrap();
    let (code, _, err) = blendchair(&[
        "evaluate",
        "merge",
        s(&shards[0]),
        s(&unfinished),
        "--out",
        s(&dir.path().join("m4")),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(s(&unfinished.join("shard.json"))), "{err}");
    // Rows that are not the shard's (a row removed by hand).
    let metrics = shards[1].join("metrics.csv");
    let text = std::fs::read_to_string(&metrics).unwrap();
    let kept: Vec<&str> = text.lines().take(text.lines().count() - 1).collect();
    std::fs::write(&metrics, kept.join("\n") + "\n").unwrap();
    let (code, _, err) = blendchair(&[
        "evaluate",
        "merge",
        s(&shards[0]),
        s(&shards[1]),
        s(&shards[2]),
        "--out",
        s(&dir.path().join("m5")),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(s(&metrics)) && err.contains("missing"),
        "{err}"
    );
}

#[test]
fn bad_shard_values_are_refused_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for bad in ["0/3", "4/3", "a/b", "3", "1/0"] {
        let (code, stdout, err) = evaluate(&["--shard", bad, "--out", s(&out)]);
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(stdout.is_empty(), "{stdout}");
        assert!(
            err.contains("--shard") && err.contains(&format!("`{bad}`")),
            "{bad}: {err}"
        );
        assert!(!out.exists(), "{bad}: refused before the output was made");
    }
    // `--shard` and `--only` do not go together.
    let (code, _, err) = evaluate(&["--shard", "1/2", "--only", "0123456789ab"]);
    assert_eq!(code, 2, "{err}");
}
