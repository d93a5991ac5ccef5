//! Outputs (issue 17): only regular files are written; a directory, FIFO or device at the
//! output path is refused with exit code 2 and left as it was; a symlink is written through;
//! temporary files do not outlive a write.

use std::path::Path;
use std::process::Command;

use blendchair::error::{TEMP_PREFIX, output_target, write_atomically};

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().unwrap().success();
    assert!(ok, "mkfifo {}", path.display());
}

fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(TEMP_PREFIX))
        .collect()
}

#[test]
fn a_directory_or_fifo_at_the_output_path_is_refused_and_kept() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    let err = write_atomically(&sub, b"x").unwrap_err();
    assert_eq!(err.kind(), std::io::ErrorKind::InvalidInput);
    assert!(err.to_string().contains("directory"), "{err}");
    assert!(sub.is_dir());
    let fifo = dir.path().join("pipe");
    mkfifo(&fifo);
    let err = write_atomically(&fifo, b"x").unwrap_err();
    assert!(blendchair::error::input_error_in(&err).is_some(), "{err}");
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo(),
        "the FIFO is still a FIFO"
    );
    assert!(output_target(Path::new("/dev/null")).is_err());
    assert!(leftovers(dir.path()).is_empty());
}

#[test]
fn a_symlink_is_written_through_and_stays_a_link() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("real.json");
    std::fs::write(&real, b"old").unwrap();
    let link = dir.path().join("link.json");
    std::os::unix::fs::symlink("real.json", &link).unwrap();
    write_atomically(&link, b"new").unwrap();
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(std::fs::read(&real).unwrap(), b"new");
    // A link to a FIFO is refused like the FIFO.
    let fifo = dir.path().join("pipe");
    mkfifo(&fifo);
    let to_fifo = dir.path().join("to_fifo");
    std::os::unix::fs::symlink(&fifo, &to_fifo).unwrap();
    assert!(write_atomically(&to_fifo, b"x").is_err());
    // A dangling link creates its target.
    let dangling = dir.path().join("dangling");
    std::os::unix::fs::symlink("made.txt", &dangling).unwrap();
    write_atomically(&dangling, b"made").unwrap();
    assert_eq!(std::fs::read(dir.path().join("made.txt")).unwrap(), b"made");
}

#[test]
fn a_killed_writes_leftover_is_removed_by_the_next_write_and_a_fresh_one_is_not() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("model.json");
    let stale = dir
        .path()
        .join(format!(".model.json{TEMP_PREFIX}abc123.tmp"));
    std::fs::write(&stale, b"half").unwrap();
    let old = std::time::SystemTime::now() - std::time::Duration::from_secs(3600);
    std::fs::File::options()
        .write(true)
        .open(&stale)
        .unwrap()
        .set_modified(old)
        .unwrap();
    let fresh = dir
        .path()
        .join(format!(".model.json{TEMP_PREFIX}def456.tmp"));
    std::fs::write(&fresh, b"in progress").unwrap();
    write_atomically(&target, b"{}").unwrap();
    assert!(!stale.exists(), "the stale temporary file was removed");
    assert!(fresh.exists(), "a young one may be another writer's");
    assert_eq!(std::fs::read(&target).unwrap(), b"{}");
}

#[test]
fn train_refuses_a_fifo_as_its_output_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("model.json");
    mkfifo(&fifo);
    let out = Command::new(env!("CARGO_BIN_EXE_blendchair"))
        .args(["train", "--demos", "assets/demos", "--out"])
        .arg(&fifo)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("not a regular file"), "{err}");
}
