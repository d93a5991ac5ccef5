//! `manifest.json`: the last file an evaluation writes, so a reader never mixes two runs.
//!
//! `evaluate` removes the output folder's manifest before its first episode and writes a new
//! one, atomically, after every other file: a folder without a manifest is a run that did not
//! finish (killed, or failed midway), whatever else is in it; a folder with one holds exactly
//! the files it lists, from the run it describes. Files of an earlier run that this one did
//! not rewrite (e.g. `frames/` of a run with `--frames`) are not listed.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// The manifest's file name inside the output folder.
pub const MANIFEST_FILE: &str = "manifest.json";

/// The manifest's format version (2: with [`Manifest::provenance`]).
pub const MANIFEST_VERSION: u32 = 2;

/// One file of the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestEntry {
    /// Path relative to the output folder.
    pub path: PathBuf,
    /// Size in bytes when the manifest was written.
    pub bytes: u64,
}

/// What a finished evaluation wrote.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_VERSION`].
    pub version: u32,
    /// The command line that produced the run.
    pub command: Vec<String>,
    /// Episodes run.
    pub episodes: usize,
    /// Wall-clock time of the campaign, s.
    pub wall_seconds: f64,
    /// Every file of the run.
    pub files: Vec<ManifestEntry>,
    /// What produced the run (configuration, inputs' hashes, program, commit, cores); absent
    /// in version 1.
    #[serde(default)]
    pub provenance: Option<crate::config::provenance::Provenance>,
}

/// Marks `dir` as holding an unfinished run: removes its manifest, if any.
pub fn mark_incomplete(dir: &Path) -> std::io::Result<()> {
    match std::fs::remove_file(dir.join(MANIFEST_FILE)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    }
}

/// Writes the manifest for `files` (paths under `dir`) last and atomically.
pub fn write(
    dir: &Path,
    command: Vec<String>,
    episodes: usize,
    wall_seconds: f64,
    files: &[PathBuf],
    provenance: Option<crate::config::provenance::Provenance>,
) -> std::io::Result<Manifest> {
    let mut entries = Vec::with_capacity(files.len());
    for f in files {
        let bytes = std::fs::metadata(f)?.len();
        entries.push(ManifestEntry {
            path: f.strip_prefix(dir).unwrap_or(f).to_path_buf(),
            bytes,
        });
    }
    let m = Manifest {
        version: MANIFEST_VERSION,
        command,
        episodes,
        wall_seconds,
        files: entries,
        provenance,
    };
    let json = serde_json::to_vec_pretty(&m).map_err(std::io::Error::other)?;
    crate::error::write_atomically(&dir.join(MANIFEST_FILE), &json)?;
    Ok(m)
}

/// Reads `dir`'s manifest: `None` when the folder holds no finished run.
pub fn read(dir: &Path) -> Option<Manifest> {
    let text = std::fs::read_to_string(dir.join(MANIFEST_FILE)).ok()?;
    serde_json::from_str(&text).ok()
}
