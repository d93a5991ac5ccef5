//! `manifest.json`: the last file an evaluation writes, so a reader never mixes two runs.
//!
//! `evaluate` removes the output folder's manifest before its first episode and writes a new
//! one, atomically, after every other file: a folder without a manifest is a run that did not
//! finish (killed, or failed midway), whatever else is in it; a folder with one holds exactly
//! the files it lists, from the run it describes. Files of an earlier run that this one did
//! not rewrite (e.g. `frames/` of a run with `--frames`) are not listed.

use std::path::{Path, PathBuf};

use crate::error::InputError;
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

/// Reads `dir`'s manifest: `None` when the folder holds no finished run (or a manifest that
/// cannot be read; [`read_checked`] says why).
pub fn read(dir: &Path) -> Option<Manifest> {
    read_checked(dir).ok()
}

/// Reads `dir`'s manifest, or says why it cannot: no manifest (an unfinished run, or not an
/// evaluation folder), or one that does not parse — with serde's line and column, and for
/// an unknown field the likely cause (written by a newer blendchair: the recorded
/// configuration rejects fields it does not know, so that no setting is silently dropped).
pub fn read_checked(dir: &Path) -> Result<Manifest, InputError> {
    let path = dir.join(MANIFEST_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        let why = if e.kind() == std::io::ErrorKind::NotFound {
            "no manifest: the folder holds no finished evaluation".to_string()
        } else {
            format!("cannot read the manifest: {e}")
        };
        InputError::new(&path, why)
    })?;
    serde_json::from_str(&text).map_err(|e| {
        let full = e.to_string();
        let place = format!(" at line {} column {}", e.line(), e.column());
        let what = full.strip_suffix(&place).unwrap_or(&full);
        let hint = if what.contains("unknown field") {
            " (written by a newer blendchair? this one does not know that field)"
        } else {
            ""
        };
        InputError::at(
            &path,
            format!("line {}, column {}", e.line(), e.column()),
            format!("not a manifest this blendchair can read: {what}{hint}"),
        )
    })
}
