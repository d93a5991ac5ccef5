//! What produced a result: the effective configuration, the inputs' content hashes, the
//! program's version and commit, the command line, the seed, the machine's cores and the wall
//! time. Every output folder carries one (`evaluate`'s `manifest.json`, `teach`'s
//! `manifest.json` in the demonstrations folder, `train`'s and `run --log`'s
//! `FILE.manifest.json` beside the file), so two results can be compared with confidence
//! (`blendchair evaluate diff A B`).

use std::io::Read;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::Config;

/// The program that wrote a result.
pub const PROGRAM: &str = concat!("blendchair ", env!("CARGO_PKG_VERSION"));

/// The git commit the program was built from (`build.rs`; with `-dirty` when the checkout
/// had uncommitted changes), or `None` outside a checkout.
pub const GIT_COMMIT: Option<&str> = option_env!("BLENDCHAIR_GIT_COMMIT");

/// One input file a result depends on.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputFile {
    /// What it is: `scene`, `model`, `demonstration`, `replay`.
    pub role: String,
    /// The path as given.
    pub path: PathBuf,
    /// SHA-256 of its bytes, hex.
    pub sha256: String,
}

/// What produced a result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// [`PROGRAM`].
    pub program: String,
    /// [`GIT_COMMIT`].
    pub git_commit: Option<String>,
    /// The command line.
    pub command: Vec<String>,
    /// The run's seed, where it has one.
    pub seed: Option<u64>,
    /// Cores the machine offered (`std::thread::available_parallelism`).
    pub cores: usize,
    /// Wall-clock time of the work, s.
    pub wall_seconds: f64,
    /// The `--config` file, if one was given.
    pub config_file: Option<InputFile>,
    /// The effective configuration (the file over the defaults, flags applied); `None` for
    /// work that runs no simulation (`train`: its settings are its command line).
    pub config: Option<Config>,
    /// Every input file, in the order given.
    pub inputs: Vec<InputFile>,
}

impl Provenance {
    /// Provenance of work done now by this process with `config`; add the inputs with
    /// [`Provenance::input`] and set the wall time when the work is done.
    pub fn now(
        config: Option<&Config>,
        config_file: Option<&Path>,
        seed: Option<u64>,
    ) -> std::io::Result<Self> {
        Ok(Self {
            program: PROGRAM.to_string(),
            git_commit: GIT_COMMIT.map(str::to_string),
            command: std::env::args().collect(),
            seed,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            wall_seconds: 0.0,
            config_file: config_file
                .map(|p| InputFile::hash("config", p))
                .transpose()?,
            config: config.cloned(),
            inputs: Vec::new(),
        })
    }

    /// Adds an input file with its hash.
    pub fn input(&mut self, role: &str, path: &Path) -> std::io::Result<&mut Self> {
        self.inputs.push(InputFile::hash(role, path)?);
        Ok(self)
    }

    /// Writes this provenance as pretty JSON, atomically.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let json = serde_json::to_vec_pretty(self).map_err(std::io::Error::other)?;
        crate::error::write_atomically(path, &json)
    }

    /// What differs between two provenances, as `(what, a, b)`: the configuration field by
    /// field ([`super::differences`]), the inputs by role and path, the program, commit,
    /// seed and command.
    pub fn differences(&self, other: &Self) -> Vec<(String, String, String)> {
        let mut out: Vec<(String, String, String)> = match (&self.config, &other.config) {
            (Some(a), Some(b)) => super::differences(a, b)
                .into_iter()
                .map(|d| (format!("config {}", d.field), d.a, d.b))
                .collect(),
            (None, None) => Vec::new(),
            (a, b) => vec![(
                "config".into(),
                if a.is_some() { "recorded" } else { "(none)" }.into(),
                if b.is_some() { "recorded" } else { "(none)" }.into(),
            )],
        };
        let opt = |s: &Option<String>| s.clone().unwrap_or_else(|| "(none)".into());
        let mut same = |what: &str, a: String, b: String| {
            if a != b {
                out.push((what.to_string(), a, b));
            }
        };
        same("program", self.program.clone(), other.program.clone());
        same("git commit", opt(&self.git_commit), opt(&other.git_commit));
        same(
            "seed",
            format!("{:?}", self.seed),
            format!("{:?}", other.seed),
        );
        let args = |p: &Self| p.command.get(1..).unwrap_or_default().join(" ");
        same("command", args(self), args(other));
        let key = |f: &InputFile| format!("{} {}", f.role, f.path.display());
        let list = |p: &Self| -> Vec<(String, String)> {
            p.inputs
                .iter()
                .chain(&p.config_file)
                .map(|f| (key(f), f.sha256.clone()))
                .collect()
        };
        let (a, b) = (list(self), list(other));
        for (k, h) in &a {
            match b.iter().find(|(kb, _)| kb == k) {
                Some((_, hb)) if hb != h => out.push((format!("input {k}"), short(h), short(hb))),
                None => out.push((format!("input {k}"), short(h), "(absent)".into())),
                _ => {}
            }
        }
        for (k, h) in &b {
            if !a.iter().any(|(ka, _)| ka == k) {
                out.push((format!("input {k}"), "(absent)".into(), short(h)));
            }
        }
        out
    }
}

fn short(hash: &str) -> String {
    format!("sha256 {}…", &hash[..hash.len().min(12)])
}

impl InputFile {
    /// Hashes the file at `path`.
    pub fn hash(role: &str, path: &Path) -> std::io::Result<Self> {
        Ok(Self {
            role: role.to_string(),
            path: path.to_path_buf(),
            sha256: sha256_file(path)?,
        })
    }
}

/// SHA-256 of a file's bytes, hex (streamed: demonstrations and models can be large).
pub fn sha256_file(path: &Path) -> std::io::Result<String> {
    let mut f = std::fs::File::open(path)?;
    let mut h = Sha256::new();
    let mut buf = [0u8; 64 * 1024];
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// The provenance file written beside an output file: `FILE.manifest.json`.
pub fn beside(file: &Path) -> PathBuf {
    let mut name = file.file_name().unwrap_or_default().to_os_string();
    name.push(".manifest.json");
    file.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_known_hash() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("abc");
        std::fs::write(&p, b"abc").unwrap();
        assert_eq!(
            sha256_file(&p).unwrap(),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn differences_name_the_parameter_and_the_input() {
        let dir = tempfile::tempdir().unwrap();
        let (s1, s2) = (dir.path().join("a.ron"), dir.path().join("b.ron"));
        std::fs::write(&s1, "a").unwrap();
        std::fs::write(&s2, "b").unwrap();
        let mut a = Provenance::now(Some(&Config::default()), None, Some(1)).unwrap();
        a.input("scene", &s1).unwrap();
        let mut b = a.clone();
        if let Some(c) = b.config.as_mut() {
            c.assist.blend.distance_gain = 4.0;
        }
        b.inputs[0] = InputFile::hash("scene", &s2).unwrap();
        b.inputs[0].path = s1.clone();
        let d = b.differences(&a);
        assert_eq!(d.len(), 2, "{d:?}");
        assert_eq!(d[0].0, "config assist.blend.distance_gain");
        assert!(d[1].0.starts_with("input scene"));
        assert!(a.differences(&a).is_empty());
    }
}
