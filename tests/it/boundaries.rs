//! Issue 11: the layers the compiler does not check, checked by reading the source.
//!
//! 1. The algorithm folders (geometry, scene, chair, sensors, perception, doorway, planner,
//!    blend, learning, and a point-cloud module if there is one) name none of `bevy_ecs`,
//!    `wgpu`, `winit`, `gilrs`: they are plain functions and types.
//! 2. Outside the front ends (`src/render/`, the live window `src/live/window.rs`,
//!    `src/cli/`, `src/main.rs`, and the gilrs bridge in `src/input/gamepad.rs`) nothing
//!    names `wgpu`, `winit` or `gilrs`.
//! 3. The graph of top-level modules (`crate::X` paths, and `super::` paths resolved to
//!    their top-level module) has no cycle.
//! 4. Only `src/ros2/` names `ros2_client` or `rustdds`, and no library module depends on
//!    `crate::ros2` (issue 20: the core knows nothing of ROS).
//!
//! What counts as naming: an identifier token in code. Comments (doc comments included) and
//! string and character literals are skipped, so prose that explains what a module does
//! *not* depend on is allowed; every `use`, path, attribute or macro that names the crate is
//! caught. A failure names the file and line.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The crates a front end may use and the simulation core may not.
const FRONT_END_CRATES: [&str; 3] = ["wgpu", "winit", "gilrs"];
/// The ECS: the simulation's, not the algorithms'.
const ECS_CRATE: &str = "bevy_ecs";
/// The algorithm modules (a file `src/X.rs` or a folder `src/X/`).
const ALGORITHM_MODULES: [&str; 12] = [
    "geom",
    "assist",
    "record",
    "scene",
    "chair",
    "sensors",
    "perception",
    "doorway",
    "planner",
    "blend",
    "learning",
    "pointcloud",
];
/// The front ends, relative to `src/`: a folder (ending in `/`) or a file.
const FRONT_ENDS: [&str; 5] = [
    "render/",
    "live/window.rs",
    "cli/",
    "main.rs",
    "input/gamepad.rs",
];

/// One token of Rust source with its line.
#[derive(Debug, Clone, PartialEq)]
struct Token {
    text: String,
    line: usize,
}

/// The identifiers and punctuation of Rust source, with comments and literals removed.
/// Good enough for paths: `::` is one token, everything else is one character.
fn tokens(src: &str) -> Vec<Token> {
    let c: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let (mut i, mut line) = (0, 1);
    let push = |out: &mut Vec<Token>, text: String, line| out.push(Token { text, line });
    while i < c.len() {
        let ch = c[i];
        let next = c.get(i + 1).copied();
        if ch == '\n' {
            line += 1;
            i += 1;
        } else if ch.is_whitespace() {
            i += 1;
        } else if ch == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && next == Some('*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    if c[i] == '\n' {
                        line += 1;
                    }
                    i += 1;
                }
            }
        } else if ch == 'r' && (next == Some('"') || (next == Some('#') && raw_string_at(&c, i))) {
            // A raw string r"…", r#"…"#.
            i += 1;
            let mut hashes = 0;
            while c[i] == '#' {
                hashes += 1;
                i += 1;
            }
            i += 1;
            loop {
                if i >= c.len() {
                    break;
                }
                if c[i] == '"' && (0..hashes).all(|k| c.get(i + 1 + k) == Some(&'#')) {
                    i += 1 + hashes;
                    break;
                }
                if c[i] == '\n' {
                    line += 1;
                }
                i += 1;
            }
        } else if ch == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    i += 1;
                }
                if i < c.len() && c[i] == '\n' {
                    line += 1;
                }
                i += 1;
            }
            i += 1;
        } else if ch == '\'' {
            // A character literal ('x', '\n', '\u{..}'), or a lifetime ('a).
            if next == Some('\\') {
                // Past the backslash and the escaped character, then to the closing quote.
                i += 3;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
            } else if c.get(i + 2) == Some(&'\'') {
                i += 3;
            } else {
                i += 1;
            }
        } else if ch.is_alphanumeric() || ch == '_' {
            let start = i;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            push(&mut out, c[start..i].iter().collect(), line);
        } else if ch == ':' && next == Some(':') {
            push(&mut out, "::".into(), line);
            i += 2;
        } else {
            push(&mut out, ch.to_string(), line);
            i += 1;
        }
    }
    out
}

/// Whether `r#` at `i` opens a raw string (`r#"`), not a raw identifier (`r#type`).
fn raw_string_at(c: &[char], i: usize) -> bool {
    let mut j = i + 1;
    while c.get(j) == Some(&'#') {
        j += 1;
    }
    c.get(j) == Some(&'"')
}

/// `src/` of this crate.
fn src_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every `.rs` file under `dir` (or `dir` itself when it is a file), sorted.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if dir.is_file() {
        out.push(dir.to_path_buf());
    } else if dir.is_dir() {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                out.extend(rust_files(&p));
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    out
}

/// The files of top-level module `name`: `src/name.rs` and everything under `src/name/`.
fn module_files(name: &str) -> Vec<PathBuf> {
    let src = src_dir();
    let mut files = rust_files(&src.join(format!("{name}.rs")));
    files.extend(rust_files(&src.join(name)));
    files
}

/// `path` relative to `src/`, with forward slashes.
fn relative(path: &Path) -> String {
    path.strip_prefix(src_dir())
        .unwrap()
        .to_string_lossy()
        .replace('\\', "/")
}

/// `file:line: names `crate`` for each mention of one of `crates` in `path`'s code.
fn mentions(path: &Path, crates: &[&str]) -> Vec<String> {
    let src = std::fs::read_to_string(path).unwrap();
    tokens(&src)
        .into_iter()
        .filter(|t| crates.contains(&t.text.as_str()))
        .map(|t| format!("src/{}:{}: names `{}`", relative(path), t.line, t.text))
        .collect()
}

/// Fails with every offending place, one a line.
fn assert_no_mentions(found: Vec<String>, rule: &str) {
    assert!(found.is_empty(), "{rule}:\n{}", found.join("\n"));
}

#[test]
fn algorithms_name_no_ecs_gpu_window_or_gamepad() {
    let mut crates = FRONT_END_CRATES.to_vec();
    crates.push(ECS_CRATE);
    let mut seen = 0;
    let mut found = Vec::new();
    for m in ALGORITHM_MODULES {
        for f in module_files(m) {
            seen += 1;
            found.extend(mentions(&f, &crates));
        }
    }
    assert!(
        seen > 20,
        "the algorithm folders were not found ({seen} files)"
    );
    assert_no_mentions(
        found,
        "the algorithm folders must not depend on bevy_ecs, wgpu, winit or gilrs",
    );
}

#[test]
fn only_front_ends_name_gpu_window_or_gamepad() {
    let mut found = Vec::new();
    let files = rust_files(&src_dir());
    for f in &files {
        let rel = relative(f);
        let front_end = FRONT_ENDS.iter().any(|fe| {
            if fe.ends_with('/') {
                rel.starts_with(fe)
            } else {
                rel == *fe
            }
        });
        if !front_end {
            found.extend(mentions(f, &FRONT_END_CRATES));
        }
    }
    assert!(files.len() > 50, "src/ was not found");
    assert_no_mentions(
        found,
        "only the front ends (src/render/, src/live/window.rs, src/cli/, src/main.rs, the gilrs bridge in src/input/gamepad.rs) may name wgpu, winit or gilrs",
    );
}

#[test]
fn the_checks_see_code_not_comments_or_strings() {
    let src = "//! wgpu\n/* winit /* nested */ gilrs */ let s = \"wgpu\"; let r = r#\"winit\"#;\nlet c = '\"'; let q = '\\''; fn f<'a>(x: &'a u8) {}\nuse bevy_ecs::prelude::*;";
    let names: Vec<_> = tokens(src)
        .into_iter()
        .filter(|t| t.text == "bevy_ecs" || FRONT_END_CRATES.contains(&t.text.as_str()))
        .collect();
    assert_eq!(
        names,
        [Token {
            text: "bevy_ecs".into(),
            line: 4
        }]
    );
}

/// An edge of the module graph: where `from` names `to`.
type Edges = BTreeMap<(String, String), Vec<String>>;

/// The top-level modules: `src/X.rs` and `src/X/` (not `lib.rs` or `main.rs`).
fn top_level_modules() -> BTreeSet<String> {
    std::fs::read_dir(src_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter_map(|p| {
            let name = p.file_stem()?.to_string_lossy().into_owned();
            let module = p.is_dir() || p.extension().is_some_and(|x| x == "rs");
            (module && name != "lib" && name != "main").then_some(name)
        })
        .collect()
}

/// The module path of a file: `src/a/b.rs` → [a, b]; `src/a/mod.rs` → [a].
fn file_module_path(rel: &str) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .trim_end_matches(".rs")
        .split('/')
        .map(String::from)
        .collect();
    if parts.last().is_some_and(|p| p == "mod") {
        parts.pop();
    }
    parts
}

/// The top-level modules a file's code names, with the line: `crate::X…`, `crate::{X, …}`,
/// and `super::` paths climbing out of the file's (inline) modules.
fn module_references(rel: &str, src: &str, known: &BTreeSet<String>) -> Vec<(String, usize)> {
    let t = tokens(src);
    let base = file_module_path(rel);
    let mut out = Vec::new();
    // Inline `mod name {` blocks: the brace depth each one closes at.
    let mut inline: Vec<usize> = Vec::new();
    let mut depth = 0usize;
    let mut i = 0;
    while i < t.len() {
        let text = t[i].text.as_str();
        match text {
            "{" => depth += 1,
            "}" => {
                depth = depth.saturating_sub(1);
                if inline.last() == Some(&depth) {
                    inline.pop();
                }
            }
            "mod" if t.get(i + 2).is_some_and(|x| x.text == "{") => inline.push(depth),
            _ => {}
        }
        let previous_is_path = i > 0 && t[i - 1].text == "::";
        if (text == "crate" || text == "super")
            && !previous_is_path
            && t.get(i + 1).is_some_and(|x| x.text == "::")
        {
            // Climb: the module the path starts from, as a path from the crate root.
            let mut here: Vec<String> = base.clone();
            here.extend((0..inline.len()).map(|k| format!("<inline {k}>")));
            let mut j = i;
            if text == "crate" {
                here.clear();
                j += 2;
            } else {
                while t.get(j).is_some_and(|x| x.text == "super")
                    && t.get(j + 1).is_some_and(|x| x.text == "::")
                {
                    here.pop();
                    j += 2;
                }
            }
            let line = t[i].line;
            if let Some(top) = here.first() {
                out.push((top.clone(), line));
            } else if t.get(j).is_some_and(|x| x.text == "{") {
                // A group at the crate root: the first name of each entry.
                let mut k = j + 1;
                let mut level = 1;
                let mut first = true;
                while k < t.len() && level > 0 {
                    match t[k].text.as_str() {
                        "{" => level += 1,
                        "}" => level -= 1,
                        "," if level == 1 => first = true,
                        name if first && level == 1 => {
                            out.push((name.to_string(), t[k].line));
                            first = false;
                        }
                        _ => {}
                    }
                    k += 1;
                }
            } else if let Some(x) = t.get(j) {
                out.push((x.text.clone(), line));
            }
        }
        i += 1;
    }
    out.retain(|(m, _)| known.contains(m));
    out
}

/// The module graph: an edge X → Y where a file of X names top-level module Y.
fn module_graph() -> Edges {
    let known = top_level_modules();
    let mut edges = Edges::new();
    for f in rust_files(&src_dir()) {
        let rel = relative(&f);
        let from = file_module_path(&rel)[0].clone();
        if !known.contains(&from) {
            continue;
        }
        let src = std::fs::read_to_string(&f).unwrap();
        for (to, line) in module_references(&rel, &src, &known) {
            if to != from {
                edges
                    .entry((from.clone(), to))
                    .or_default()
                    .push(format!("src/{rel}:{line}"));
            }
        }
    }
    edges
}

/// The cycles of the graph: for each module on one, the shortest cycle through it (each
/// cycle once), as the modules in order, back to the first.
fn cycles(edges: &Edges) -> Vec<Vec<String>> {
    let mut next: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for (a, b) in edges.keys() {
        next.entry(a).or_default().push(b);
    }
    let reaches = |from: &str, to: &str| -> Option<Vec<String>> {
        // Breadth-first: the shortest path from → … → to.
        let mut parent: BTreeMap<&str, &str> = BTreeMap::new();
        let mut queue = std::collections::VecDeque::from([from]);
        while let Some(n) = queue.pop_front() {
            for &m in next.get(n).map(Vec::as_slice).unwrap_or(&[]) {
                if m == to {
                    let mut path = vec![to.to_string(), n.to_string()];
                    let mut k = n;
                    while k != from {
                        k = parent[k];
                        path.push(k.to_string());
                    }
                    path.reverse();
                    return Some(path);
                }
                if m != from && !parent.contains_key(m) {
                    parent.insert(m, n);
                    queue.push_back(m);
                }
            }
        }
        None
    };
    let mut out: Vec<Vec<String>> = Vec::new();
    for &n in next.keys() {
        if let Some(cycle) = reaches(n, n) {
            // The same cycle found from another of its modules is not repeated.
            let mut ring = cycle[1..].to_vec();
            let start = (0..ring.len()).min_by_key(|&k| &ring[k]).unwrap_or(0);
            ring.rotate_left(start);
            ring.push(ring[0].clone());
            if !out.contains(&ring) {
                out.push(ring);
            }
        }
    }
    out
}

#[test]
fn the_cycle_finder_finds_cycles() {
    let mut e = Edges::new();
    for (a, b) in [("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")] {
        e.insert((a.into(), b.into()), vec![]);
    }
    assert_eq!(cycles(&e), [["a", "b", "c", "a"]]);
    e.remove(&("c".into(), "a".into()));
    assert!(cycles(&e).is_empty());
    let known: BTreeSet<String> = ["sim", "input", "scene", "blend"].map(String::from).into();
    let src = "use crate::{input::X, scene};\nuse super::super::sim::Y;\nmod tests { use super::super::scene::Z; use crate::input; }";
    let refs = module_references("blend/a/b.rs", src, &known);
    assert_eq!(
        refs,
        [
            ("input".into(), 1),
            ("scene".into(), 1),
            ("blend".into(), 2),
            ("blend".into(), 3),
            ("input".into(), 3)
        ]
    );
    let refs = module_references("blend/mod.rs", "use super::sim::Y;", &known);
    assert_eq!(refs, [("sim".into(), 1)]);
}

#[test]
fn top_level_modules_have_no_cycle() {
    let edges = module_graph();
    let found = cycles(&edges);
    let report: Vec<String> = found
        .iter()
        .map(|c| {
            let hops: Vec<String> = c
                .windows(2)
                .map(|w| {
                    let at = &edges[&(w[0].clone(), w[1].clone())];
                    format!("  {} → {} ({})", w[0], w[1], at.join(", "))
                })
                .collect();
            format!("{}\n{}", c.join(" → "), hops.join("\n"))
        })
        .collect();
    assert!(found.is_empty(), "module cycles:\n{}", report.join("\n"));
}

#[test]
fn only_src_ros2_names_ros2_client_and_the_core_knows_nothing_of_ros() {
    // Issue 20: the ROS 2 front end is `src/ros2/` (and its command in `src/cli/`); the
    // simulation core and the algorithms do not depend on it.
    let mut found = Vec::new();
    let files = rust_files(&src_dir());
    for f in &files {
        let rel = relative(f);
        if !rel.starts_with("ros2/") {
            found.extend(mentions(f, &["ros2_client", "rustdds"]));
        }
    }
    assert_no_mentions(found, "only src/ros2/ may name ros2_client or rustdds");
    let users: Vec<String> = module_graph()
        .into_iter()
        .filter(|((_, to), _)| to == "ros2")
        .flat_map(|(_, places)| places)
        .collect();
    assert!(
        users.is_empty(),
        "no library module may depend on crate::ros2 (only the binary's cli):\n{}",
        users.join("\n")
    );
    assert!(
        top_level_modules().contains("ros2"),
        "src/ros2/ was not found"
    );
}
