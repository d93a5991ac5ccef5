//! Records the git commit the program is built from (`BLENDCHAIR_GIT_COMMIT`, read by
//! `blendchair::config::provenance::GIT_COMMIT`) so every result names the code that made it.
//! One `git` call, no dependency: a crate such as `vergen` would do this and much more that
//! nothing here needs. Outside a checkout (a packaged source) nothing is set.

use std::process::Command;

fn main() {
    let git = |args: &[&str]| {
        Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    if let Some(commit) = git(&["rev-parse", "HEAD"]).filter(|c| !c.is_empty()) {
        let dirty =
            git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
        let suffix = if dirty { "-dirty" } else { "" };
        println!("cargo:rustc-env=BLENDCHAIR_GIT_COMMIT={commit}{suffix}");
    }
    // Rerun when HEAD moves: HEAD itself (a checkout), the branch it names (a commit) and
    // the index (a staged edit, which also decides `-dirty`: an edit not yet staged is seen
    // at the next commit or `git add`). Worktrees keep these outside `.git/`, so ask git.
    let mut watch = Vec::new();
    if let Some(dir) = git(&["rev-parse", "--git-dir"]) {
        watch.push(format!("{dir}/HEAD"));
        watch.push(format!("{dir}/index"));
    }
    if let (Some(common), Some(branch)) = (
        git(&["rev-parse", "--git-common-dir"]),
        git(&["symbolic-ref", "-q", "HEAD"]),
    ) {
        watch.push(format!("{common}/{branch}"));
        watch.push(format!("{common}/packed-refs"));
    }
    for p in watch {
        if std::path::Path::new(&p).exists() {
            println!("cargo:rerun-if-changed={p}");
        }
    }
    println!("cargo:rerun-if-changed=build.rs");
}
