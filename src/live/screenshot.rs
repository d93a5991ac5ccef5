//! Screenshots of the live window: a frame as a PNG under a name that is never reused.
//!
//! The session only asks for one ([`LiveSession::take_screenshot_request`]); the front end,
//! which has the GPU, renders the frame it shows and hands the image back
//! ([`LiveSession::save_screenshot`]), which writes `DIR/<scene>_<NNN>.png` with the first
//! free number. The write is atomic and never overwrites: the PNG goes to a temporary file
//! beside its target, which is then linked to the name only if that name is still free
//! (otherwise the next number is tried), so two sessions writing into one folder cannot
//! replace each other's pictures.
//!
//! [`LiveSession::take_screenshot_request`]: super::LiveSession::take_screenshot_request
//! [`LiveSession::save_screenshot`]: super::LiveSession::save_screenshot

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use crate::render::RgbaImage;

/// Where screenshots go unless told otherwise (`drive --screenshots DIR`).
pub const DEFAULT_SCREENSHOT_DIR: &str = "screenshots";

/// Writes `image` as `dir/<stem>_<NNN>.png` with the first number (from 001) whose name is
/// free, creating `dir` if needed; returns the path written. Nothing existing is replaced.
pub fn save_new_png(dir: &Path, stem: &str, image: &RgbaImage) -> io::Result<PathBuf> {
    let bytes = image.png_bytes().map_err(io::Error::other)?;
    std::fs::create_dir_all(dir)?;
    let mut tmp = tempfile::Builder::new()
        .prefix(&format!(".{stem}"))
        .suffix(".png.tmp")
        .tempfile_in(dir)?;
    tmp.write_all(&bytes)?;
    tmp.as_file().sync_all()?;
    for n in 1..=99_999u32 {
        let target = dir.join(format!("{stem}_{n:03}.png"));
        if target.exists() {
            continue;
        }
        match tmp.persist_noclobber(&target) {
            Ok(_) => return Ok(target),
            Err(e) if e.error.kind() == io::ErrorKind::AlreadyExists => tmp = e.file,
            Err(e) => return Err(e.error),
        }
    }
    Err(io::Error::other(format!(
        "no free screenshot name {stem}_NNN.png left in {}",
        dir.display()
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_numbered_and_never_reused() {
        let dir = tempfile::tempdir().unwrap();
        let img = |v: u8| RgbaImage {
            width: 2,
            height: 1,
            pixels: vec![v; 8],
        };
        let a = save_new_png(dir.path(), "hallway", &img(1)).unwrap();
        let b = save_new_png(dir.path(), "hallway", &img(2)).unwrap();
        assert_eq!(a.file_name().unwrap(), "hallway_001.png");
        assert_eq!(b.file_name().unwrap(), "hallway_002.png");
        assert_eq!(std::fs::read(&a).unwrap(), img(1).png_bytes().unwrap());
        // A gap is filled, and nothing temporary is left behind.
        std::fs::remove_file(&a).unwrap();
        let c = save_new_png(dir.path(), "hallway", &img(3)).unwrap();
        assert_eq!(c, a);
        assert_eq!(std::fs::read(&b).unwrap(), img(2).png_bytes().unwrap());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }
}
