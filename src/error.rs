//! The library's two kinds of mistakes, and atomic writes.
//!
//! Every loader (scene, demonstration, model, configuration) reports a bad file as an
//! [`InputError`]: the file, the place inside it (line and column, row and column name,
//! JSON path…) and what was expected. A parameter set wrong in code (a default or a
//! built-in table out of range) is a [`ConfigError`]: a bug. The binary maps an
//! `InputError` anywhere in an error chain to [`InputError::EXIT_CODE`] (2) and everything
//! else, a `ConfigError` included, to [`ConfigError::EXIT_CODE`] (1), so scripts can tell
//! "your input is wrong" from "we broke".

use std::fmt;
use std::path::{Path, PathBuf};

/// A user-supplied file (or value) that is malformed or describes something impossible.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct InputError {
    /// The file the problem is in; empty for values given on the command line.
    pub path: PathBuf,
    /// Where in the file, e.g. `line 3, column 7` or `row 12, column d_l`; may be empty.
    pub place: String,
    /// What is wrong and what was expected, as a full sentence fragment.
    pub message: String,
}

impl InputError {
    /// The exit code of a command that fails on bad input (like clap's usage errors).
    pub const EXIT_CODE: u8 = 2;

    /// A problem with a whole file (no finer place known).
    pub fn new(path: impl AsRef<Path>, message: impl Into<String>) -> Self {
        Self {
            path: path.as_ref().to_path_buf(),
            place: String::new(),
            message: message.into(),
        }
    }

    /// A problem at a place inside a file.
    pub fn at(
        path: impl AsRef<Path>,
        place: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self {
            path: path.as_ref().to_path_buf(),
            place: place.into(),
            message: message.into(),
        }
    }

    /// A problem with a command-line value (no file).
    pub fn value(what: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            path: PathBuf::new(),
            place: what.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.path.as_os_str().is_empty(), self.place.is_empty()) {
            (false, false) => write!(
                f,
                "{}: {}: {}",
                self.path.display(),
                self.place,
                self.message
            ),
            (false, true) => write!(f, "{}: {}", self.path.display(), self.message),
            (true, false) => write!(f, "{}: {}", self.place, self.message),
            (true, true) => write!(f, "{}", self.message),
        }
    }
}

/// A parameter mistake in code, not in anything a user gave: a bug.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid parameter `{parameter}` (a bug, not your input): {message}")]
pub struct ConfigError {
    /// The parameter, e.g. `TeacherParams::horizon`.
    pub parameter: String,
    /// What is wrong with its value.
    pub message: String,
}

impl ConfigError {
    /// The exit code of a command that fails on a bug (any failure that is not bad input).
    pub const EXIT_CODE: u8 = 1;

    /// A mistake in `parameter`.
    pub fn new(parameter: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            parameter: parameter.into(),
            message: message.into(),
        }
    }
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, then a rename, so an
/// existing file is never left half-written or lost when something fails midway.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
