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

/// Prefix of the temporary files [`write_atomically`] leaves beside a target while it writes
/// (`.NAME.blendchair-XXXXXX.tmp`); a leftover from a killed process is removed the next time
/// the same target is written.
pub const TEMP_PREFIX: &str = ".blendchair-";

/// Where an output may go: a path that does not exist yet, a regular file, or a symlink to
/// either (which is written *through*: the link stays, its target is replaced atomically).
/// Anything else — a directory, a device such as `/dev/full` or `/dev/null`, a FIFO, a
/// socket — is refused with an [`InputError`] (exit code 2), so an output never replaces a
/// device node with a regular file. Returns the path to replace (the symlink's target).
pub fn output_target(path: &Path) -> Result<PathBuf, InputError> {
    let mut target = path.to_path_buf();
    // Follow a chain of symlinks (bounded, like the kernel's own limit of 40).
    for _ in 0..40 {
        match std::fs::symlink_metadata(&target) {
            Err(_) => return Ok(target),
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&target).map_err(|e| {
                    InputError::new(path, format!("cannot read the symbolic link: {e}"))
                })?;
                target = match target.parent() {
                    Some(dir) if link.is_relative() => dir.join(link),
                    _ => link,
                };
            }
            Ok(m) if m.is_file() => return Ok(target),
            Ok(m) => {
                let kind = if m.is_dir() {
                    "a directory"
                } else {
                    "not a regular file (a device, FIFO or socket)"
                };
                return Err(InputError::new(
                    path,
                    format!("cannot write an output here: the path is {kind}; give a file path"),
                ));
            }
        }
    }
    Err(InputError::new(path, "too many levels of symbolic links"))
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, then a rename, so an
/// existing file is never left half-written or lost when something fails midway. The
/// temporary file is removed on every error path (`tempfile` deletes it on drop), and a
/// leftover of a killed earlier write to the same target is removed first. `path` must pass
/// [`output_target`]; a refusal is an `io::Error` of kind `InvalidInput` wrapping the
/// [`InputError`] (see [`input_error_in`]).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let target = output_target(path)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))?;
    let dir = target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let prefix = format!(".{name}{TEMP_PREFIX}");
    remove_leftovers(dir, &prefix);
    // `tempfile` gives a unique name and removes the file if anything below fails.
    let mut tmp = tempfile::Builder::new()
        .prefix(&prefix)
        .suffix(".tmp")
        .tempfile_in(dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    tmp.persist(&target).map_err(|e| e.error)?;
    Ok(())
}

/// Removes `DIR/PREFIX*.tmp` files older than a minute: what a killed write left behind (a
/// younger one may be another process's write in progress).
fn remove_leftovers(dir: &Path, prefix: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let name = name.to_string_lossy();
        if !(name.starts_with(prefix) && name.ends_with(".tmp")) {
            continue;
        }
        let old = e
            .metadata()
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age > std::time::Duration::from_secs(60));
        if old {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// The [`InputError`] inside an error (directly, or wrapped in an `io::Error` as
/// [`write_atomically`] wraps its refusals), if any.
pub fn input_error_in<'a>(e: &'a (dyn std::error::Error + 'static)) -> Option<&'a InputError> {
    e.downcast_ref::<InputError>().or_else(|| {
        e.downcast_ref::<std::io::Error>()
            .and_then(|io| io.get_ref())
            .and_then(|inner| inner.downcast_ref::<InputError>())
    })
}

/// Reads a text file a user gave (`what` names its kind in messages, e.g. "scene"). Invalid
/// UTF-8 is reported with its byte offset, line and column, not just "not UTF-8".
pub fn read_text(path: &Path, what: &str) -> Result<String, InputError> {
    let bytes = std::fs::read(path)
        .map_err(|e| InputError::new(path, format!("cannot read {what} file: {e}")))?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let before = &e.as_bytes()[..at];
        let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
        let col = 1 + at
            - before
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(0, |i| i + 1);
        InputError::at(
            path,
            format!("byte {at} (line {line}, column {col})"),
            format!("the {what} file is not valid UTF-8 text"),
        )
    })
}
