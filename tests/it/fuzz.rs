//! The fuzz harness (issue 17): mutated scenes, models, demonstrations and queries, and
//! arbitrary command-line values, must give a clear error or a usable result — never a panic,
//! a hang or an absurd number.
//!
//! Each property starts from a shipped file (a seed) and applies a few random mutations:
//! numbers replaced by extreme values (±1e300, NaN, 1e-12, UTM-like coordinates, …), bytes
//! flipped, ranges deleted or duplicated, fragments inserted. Whatever the parser accepts is
//! then *used*: a scene is built into a simulation and stepped, a model is queried on the
//! whole input range, a demonstration's samples are read, queries are answered.
//!
//! In the suite each property runs [`DEFAULT_CASES`] cases. The long run (issue 17's
//! acceptance: 10⁶ inputs) is
//!
//! ```text
//! BLENDCHAIR_FUZZ_CASES=250000 cargo test --release --test it -- fuzz:: --test-threads 2
//! ```
//!
//! (four file properties × 250,000 cases); a failure prints the minimal mutation list.

use std::path::Path;
use std::sync::{Arc, LazyLock};
use std::time::{Duration, Instant};

use blendchair::input::UserSpec;
use blendchair::learning::model::ModelFile;
use blendchair::scene::Scene;
use blendchair::sim::{Sim, SimConfig};
use proptest::prelude::*;

/// Cases per property in the suite.
const DEFAULT_CASES: u32 = 400;

/// The longest one case may take (issue 17: no run over 10 s).
const CASE_LIMIT: Duration = Duration::from_secs(10);

fn cases() -> u32 {
    std::env::var("BLENDCHAIR_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(DEFAULT_CASES)
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: cases(),
        // Shrinking a slow case can take long; the first failure is already informative.
        max_shrink_iters: 64,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Values a careless or hostile user puts where a number belongs.
const EXTREMES: [&str; 24] = [
    "0",
    "-0",
    "-1",
    "1e-12",
    "1e-7",
    "0.0001",
    "1e7",
    "1e19",
    "-1e19",
    "1e30",
    "1e300",
    "-1e300",
    "1e-320",
    "3.5e38",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "500000",
    "4649776",
    "100000",
    "18446744073709551616",
    "0.81",
    "1e",
];

/// Fragments inserted into files.
const FRAGMENTS: [&str; 14] = [
    ",", "(", ")", "[", "]", "{", "}", "\"", ":", "\n", "\0", "-", "e9", "\u{feff}",
];

#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the n-th number (mod their count) by an extreme value.
    Number(usize, usize),
    /// Delete `len` bytes at a position (mod the length).
    Delete(usize, usize),
    /// Duplicate `len` bytes at a position.
    Duplicate(usize, usize),
    /// Insert a fragment at a position.
    Insert(usize, usize),
    /// Set a byte.
    Byte(usize, u8),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        12 => (any::<usize>(), 0..EXTREMES.len()).prop_map(|(n, v)| Mutation::Number(n, v)),
        1 => (any::<usize>(), 1usize..40).prop_map(|(a, l)| Mutation::Delete(a, l)),
        1 => (any::<usize>(), 1usize..400).prop_map(|(a, l)| Mutation::Duplicate(a, l)),
        1 => (any::<usize>(), 0..FRAGMENTS.len()).prop_map(|(a, f)| Mutation::Insert(a, f)),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(a, b)| Mutation::Byte(a, b)),
    ]
}

/// Byte ranges of the numbers in `text`.
fn numbers(text: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < text.len() {
        let starts = text[i].is_ascii_digit()
            || (text[i] == b'-' && text.get(i + 1).is_some_and(u8::is_ascii_digit));
        if starts && (i == 0 || !text[i - 1].is_ascii_alphanumeric() && text[i - 1] != b'_') {
            let s = i;
            i += 1;
            while i < text.len()
                && (text[i].is_ascii_digit()
                    || text[i] == b'.'
                    || ((text[i] == b'e' || text[i] == b'E')
                        && text
                            .get(i + 1)
                            .is_some_and(|c| c.is_ascii_digit() || *c == b'-')))
            {
                i += if text[i] == b'e' || text[i] == b'E' {
                    2
                } else {
                    1
                };
            }
            out.push((s, i.min(text.len())));
        } else {
            i += 1;
        }
    }
    out
}

fn mutate(seed: &[u8], mutations: &[Mutation]) -> Vec<u8> {
    let mut t = seed.to_vec();
    for m in mutations {
        let n = t.len().max(1);
        match *m {
            Mutation::Number(k, v) => {
                let nums = numbers(&t);
                if !nums.is_empty() {
                    let (a, b) = nums[k % nums.len()];
                    t.splice(a..b, EXTREMES[v].bytes());
                }
            }
            Mutation::Delete(a, l) => {
                let a = a % n;
                let b = (a + l).min(t.len());
                t.drain(a.min(t.len())..b);
            }
            Mutation::Duplicate(a, l) => {
                let a = a % n;
                let b = (a + l).min(t.len());
                let piece: Vec<u8> = t.get(a..b).unwrap_or_default().to_vec();
                t.splice(b..b, piece);
            }
            Mutation::Insert(a, f) => {
                let a = (a % n).min(t.len());
                t.splice(a..a, FRAGMENTS[f].bytes());
            }
            Mutation::Byte(a, b) => {
                if !t.is_empty() {
                    let a = a % t.len();
                    t[a] = b;
                }
            }
        }
    }
    t
}

fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    proptest::collection::vec(mutation(), 1..4)
}

static SCENES: LazyLock<Vec<Vec<u8>>> = LazyLock::new(|| {
    crate::SHIPPED_SCENES
        .iter()
        .map(|n| std::fs::read(format!("scenes/{n}.ron")).unwrap())
        .collect()
});
static MODEL: LazyLock<Vec<u8>> = LazyLock::new(|| std::fs::read("assets/model.json").unwrap());
static DEMO_CSV: LazyLock<Vec<u8>> = LazyLock::new(|| {
    // The first 60 rows: enough structure, and quick to parse 10⁶ times.
    let text = std::fs::read_to_string("assets/demos/wall_right_01.csv").unwrap();
    text.lines()
        .take(61)
        .collect::<Vec<_>>()
        .join("\n")
        .into_bytes()
});
static DEMO_JSON: LazyLock<Vec<u8>> =
    LazyLock::new(|| std::fs::read("assets/demos/wall_right_01.json").unwrap());

/// A grid over the inputs a controller can meet: the IR range, the camera's, the chair's
/// speeds.
fn query_grid() -> Vec<[f32; 4]> {
    let mut q = Vec::new();
    for d_l in [0.0, 0.1, 0.5, 1.5] {
        for d_f in [0.0, 0.5, 3.0] {
            for d_r in [0.0, 0.1, 1.5] {
                for v in [-0.3, 0.0, 0.6, 1.2] {
                    q.push([d_l, d_f, d_r, v]);
                }
            }
        }
    }
    q
}

fn idle() -> Box<dyn blendchair::input::UserModel> {
    UserSpec::parse("idle", None, None, None)
        .unwrap()
        .build()
        .unwrap()
}

fn check_scene(bytes: &[u8]) -> Result<(), TestCaseError> {
    let t0 = Instant::now();
    let text = String::from_utf8_lossy(bytes);
    if let Ok(scene) = Scene::parse(&text, "fuzz.ron") {
        // What the parser accepts must build and run.
        if let Ok(mut sim) = Sim::new(Arc::new(scene), SimConfig::default(), idle()) {
            for _ in 0..3 {
                sim.step();
            }
            let p = sim.pose();
            prop_assert!(p.x.is_finite() && p.y.is_finite() && p.theta.is_finite());
        }
    }
    prop_assert!(t0.elapsed() < CASE_LIMIT, "a scene took {:?}", t0.elapsed());
    Ok(())
}

fn check_model(bytes: &[u8]) -> Result<(), TestCaseError> {
    let text = String::from_utf8_lossy(bytes);
    if let Ok(file) = ModelFile::parse(&text, "fuzz.json") {
        // What the loader accepts must give the controller usable σ on the whole input range.
        let model = file.to_variance_model(None);
        prop_assert!(model.is_ok(), "a validated model must build: {model:?}");
        let model = model.unwrap();
        for q in query_grid() {
            let s = model.sigma(q);
            prop_assert!(
                s.iter().all(|s| s.is_finite() && *s >= 0.0),
                "an accepted model gives σ = {s:?} at {q:?}"
            );
        }
    }
    Ok(())
}

fn check_demo(dir: &Path, csv: &[u8], json: &[u8]) -> Result<(), TestCaseError> {
    let path = dir.join("fuzz.csv");
    std::fs::write(&path, csv).unwrap();
    std::fs::write(dir.join("fuzz.json"), json).unwrap();
    if let Ok(demo) = blendchair::learning::demo::load_demo(&path) {
        for s in demo.samples() {
            prop_assert!(s.iter().all(|v| v.is_finite()), "{s:?}");
            prop_assert!(
                s[..3].iter().all(|d| *d >= 0.0),
                "a negative distance was accepted: {s:?}"
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_scenes_never_panic(which in 0usize..6, muts in mutations()) {
        check_scene(&mutate(&SCENES[which], &muts))?;
    }

    #[test]
    fn mutated_models_never_panic_or_give_absurd_sigma(muts in mutations()) {
        check_model(&mutate(&MODEL, &muts))?;
    }

    #[test]
    fn mutated_demonstrations_never_panic(muts in mutations(), sidecar in any::<bool>()) {
        let dir = tempfile::tempdir().unwrap();
        let (csv, json) = if sidecar {
            (DEMO_CSV.clone(), mutate(&DEMO_JSON, &muts))
        } else {
            (mutate(&DEMO_CSV, &muts), DEMO_JSON.clone())
        };
        check_demo(dir.path(), &csv, &json)?;
    }

    #[test]
    fn mutated_queries_never_panic(muts in mutations()) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("q.csv");
        let seed = b"d_l,d_f,d_r,v_x\n0.5,2.0,0.5,0.3\n0.12,1.0,0.1,0.6\n";
        std::fs::write(&path, mutate(seed, &muts)).unwrap();
        if let Ok(q) = blendchair::learning::gmr::read_queries(&path) {
            for x in q {
                prop_assert!(x.iter().all(|v| v.is_finite()) && x[..3].iter().all(|d| *d >= 0.0), "{x:?}");
            }
        }
    }

    #[test]
    fn command_line_values_never_panic(s in "\\PC{0,24}", x in any::<f32>()) {
        let _ = blendchair::geom::parse_pose_deg(&s);
        let _ = s.parse::<blendchair::learning::Components>();
        let _ = s.parse::<blendchair::learning::gmr::CovarianceMode>();
        let _ = blendchair::input::AssistAt::parse(Some(&s));
        let _ = UserSpec::parse(&s, None, None, Some(&s));
        let _ = blendchair::blend::BlendMode::parse(&s);
        let ok = blendchair::sim::check_sim_seconds("--seconds", x).is_ok();
        prop_assert_eq!(ok, x > 0.0 && x <= blendchair::sim::MAX_SIM_SECONDS);
        if let Ok(p) = blendchair::geom::parse_pose_deg(&s) {
            prop_assert!(p.x.is_finite() && p.y.is_finite() && p.theta.is_finite(), "{s} → {p:?}");
        }
    }
}

/// Issue 17: queries of 1e300 echoed `inf`, negative distances were accepted.
#[test]
fn absurd_or_negative_queries_are_refused_with_their_row() {
    let dir = tempfile::tempdir().unwrap();
    for (row, what) in [
        ("1e300,1,1,0.3", "d_l"),
        ("0.5,-1,1,0.3", "d_f"),
        ("0.5,1,1,1e9", "v_x"),
    ] {
        let path = dir.path().join("q.csv");
        std::fs::write(&path, format!("d_l,d_f,d_r,v_x\n0.5,1,1,0.3\n{row}\n")).unwrap();
        let e = blendchair::learning::gmr::read_queries(&path).unwrap_err();
        assert_eq!(e.place, "row 2", "{e}");
        assert!(e.message.contains(what), "{e}");
    }
}

/// Reproducers of issue 17's list that need no fuzzing to find.
#[test]
fn invalid_utf8_is_reported_with_its_byte_offset() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.ron");
    std::fs::write(&path, b"(\n  version: 1,\xff\xfe\n)").unwrap();
    let e = Scene::load(&path).unwrap_err();
    assert_eq!(e.place, "byte 15 (line 2, column 14)", "{e}");
}

#[test]
fn the_mutator_finds_numbers_and_applies_each_kind() {
    assert_eq!(
        numbers(b"a: 1.5, b: -2e-3, c3: 4"),
        vec![(3, 6), (11, 16), (22, 23)]
    );
    let t = mutate(b"x: 1.0", &[Mutation::Number(0, 10)]);
    assert_eq!(t, b"x: 1e300");
    assert_eq!(mutate(b"abcdef", &[Mutation::Delete(1, 2)]), b"adef");
    assert_eq!(mutate(b"abc", &[Mutation::Duplicate(0, 2)]), b"ababc");
    assert_eq!(mutate(b"abc", &[Mutation::Insert(1, 0)]), b"a,bc");
    assert_eq!(mutate(b"abc", &[Mutation::Byte(4, b'z')]), b"azc");
}

#[test]
fn invalid_utf8_in_models_demonstrations_and_queries_names_its_byte() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.json");
    std::fs::write(&model, b"{\"format_version\": 2,\xc3\x28 }").unwrap();
    let e = ModelFile::load(&model).unwrap_err();
    assert!(e.place.starts_with("byte 21 (line 1, column 22)"), "{e}");
    let csv = dir.path().join("d.csv");
    std::fs::copy("assets/demos/hallway_00.json", dir.path().join("d.json")).unwrap();
    std::fs::write(&csv, b"t,x\n0.0,\xff\n").unwrap();
    let e = blendchair::learning::demo::load_demo(&csv).unwrap_err();
    assert!(e.place.starts_with("byte 8 (line 2, column 5)"), "{e}");
    std::fs::write(dir.path().join("d.json"), b"{\xfe}").unwrap();
    let e = blendchair::learning::demo::load_demo(&csv).unwrap_err();
    assert!(e.place.starts_with("byte 1"), "{e}");
    let q = dir.path().join("q.csv");
    std::fs::write(&q, b"d_l,d_f,d_r,v_x\n0.5,\x80,1,0.3\n").unwrap();
    let e = blendchair::learning::gmr::read_queries(&q).unwrap_err();
    assert!(e.place.starts_with("byte 20"), "{e}");
}

/// Issue 17: models with means of 1e300 or covariances of 1e200·I loaded and gave σ = inf.
#[test]
fn models_with_absurd_but_finite_numbers_are_refused() {
    let text = std::fs::read_to_string("assets/model.json").unwrap();
    let mut m: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut huge_mean = m.clone();
    huge_mean["means"][0][0] = serde_json::json!(1e300);
    let d = m["covariances"][0].as_array().unwrap().len();
    for i in 0..d {
        m["covariances"][0][i][i] = serde_json::json!(1e200);
    }
    for (what, v) in [("mean", huge_mean), ("covariance", m)] {
        let e = ModelFile::parse(&v.to_string(), "absurd.json").unwrap_err();
        assert!(
            e.message.contains("1e6") || e.message.contains("1000000"),
            "{what}: {e}"
        );
    }
}
