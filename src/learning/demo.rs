//! The demonstration format: one CSV file per demonstration plus a JSON sidecar.
//!
//! # Format (version 1)
//!
//! A demonstration `NAME` is two files side by side:
//!
//! - `NAME.csv`: a header line, then one row per recorded control tick, with exactly these
//!   columns (extra columns are ignored when loading, so later versions may add some):
//!
//!   | column      | unit  | meaning                                                        |
//!   |-------------|-------|----------------------------------------------------------------|
//!   | `t`         | s     | time since the start of the recording                          |
//!   | `x`, `y`    | m     | chair position in the world frame (x east, y north)            |
//!   | `theta`     | rad   | chair heading, counter-clockwise from the world x axis         |
//!   | `v_cmd`     | m/s   | translational speed commanded by the teacher                   |
//!   | `omega_cmd` | rad/s | angular speed commanded by the teacher (positive = left)       |
//!   | `v`         | m/s   | executed translational speed (after acceleration limits)       |
//!   | `omega`     | rad/s | executed angular speed                                         |
//!   | `d_l`       | m     | sensor feature: nearest obstacle in the left region (Fig. 1)   |
//!   | `d_f`       | m     | sensor feature: nearest obstacle in the front region           |
//!   | `d_r`       | m     | sensor feature: nearest obstacle in the right region           |
//!   | `v_x`       | m/s   | learning input: translational speed (the executed `v`)         |
//!   | `omega_l`   | rad/s | learning output: counter-clockwise speed, max(`omega`, 0)      |
//!   | `omega_r`   | rad/s | learning output: clockwise speed, max(−`omega`, 0)             |
//!
//!   The 6-D learning sample of Sec. III-A is the last six columns,
//!   `d_l,d_f,d_r,v_x,omega_l,omega_r`. Every value must be a finite number, and `omega_l`,
//!   `omega_r` are never negative. The file reads directly with pandas
//!   (`pd.read_csv("NAME.csv")`) or MATLAB (`readtable`).
//!
//! - `NAME.json`: the metadata ([`DemoMeta`]), for example
//!
//!   ```json
//!   {
//!     "format_version": 1,
//!     "scene": "wall_right",
//!     "start": { "x": 0.0, "y": 0.3, "theta": 1.5708 },
//!     "exit": { "x": 1.2, "y": 4.5, "theta": 0.6 },
//!     "speed_class": "moderate",
//!     "seed": 17,
//!     "source": "teacher",
//!     "notes": "exits to the left, turning as sharply as the wall allows"
//!   }
//!   ```
//!
//!   `scene` is the scene's name (its file stem); poses are in metres and radians; `exit` and
//!   `seed` may be absent (`null`); `speed_class` is `"slow"`, `"moderate"` or `"mixed"`;
//!   `source` is `"teacher"` (the scripted teacher) or `"human"`. A person's demonstration
//!   also names its input `device` (`"keyboard"`, `"gamepad"` or `"mixed"`); sidecars without
//!   the field (the teacher's, and older ones) load with none.
//!
//! # Recording
//!
//! [`DemoWriter`] writes the sidecar (atomically) and the header when it is created, then
//! appends and flushes one row per [`DemoWriter::push`], so a recording that is interrupted —
//! even by a crash — keeps every row that was driven.
//!
//! # Loading
//!
//! [`load_demo`] reads one demonstration and [`load_demo_dir`] every `*.csv` in a directory
//! (sorted by name); [`samples`] concatenates their 6-D samples. A bad file is refused with
//! an [`InputError`] naming the file and the place (row, line and column), and so is a
//! demonstration whose sidecar is missing.

use std::fs::File;
use std::io;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{InputError, write_atomically};
use crate::geom::Pose2;

use super::table::read_numeric_csv;

/// The version of the demonstration format this code writes and reads.
pub const DEMO_FORMAT_VERSION: u32 = 1;

/// The CSV columns of a demonstration, in the order they are written.
pub const DEMO_COLUMNS: [&str; 14] = [
    "t",
    "x",
    "y",
    "theta",
    "v_cmd",
    "omega_cmd",
    "v",
    "omega",
    "d_l",
    "d_f",
    "d_r",
    "v_x",
    "omega_l",
    "omega_r",
];

/// The speed at which a demonstration was driven (Sec. IV-C: slow and moderate speeds).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SpeedClass {
    /// Slow driving throughout.
    Slow,
    /// Moderate speed throughout.
    Moderate,
    /// Both, in one demonstration.
    Mixed,
}

/// Who drove a demonstration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DemoSource {
    /// The scripted teacher (`blendchair teach`).
    Teacher,
    /// A person at the joystick, gamepad or keyboard.
    Human,
}

impl SpeedClass {
    /// The name the sidecar and the HUD use (`slow`, `moderate`, `mixed`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Slow => "slow",
            Self::Moderate => "moderate",
            Self::Mixed => "mixed",
        }
    }
}

/// The input device a person drove a demonstration with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InputDevice {
    /// The keyboard alone.
    Keyboard,
    /// A gamepad alone.
    Gamepad,
    /// Both, each for part of the demonstration.
    Mixed,
}

impl InputDevice {
    /// The device after `self` drove part of a demonstration and `other` another part.
    pub fn and(self, other: Self) -> Self {
        if self == other { self } else { Self::Mixed }
    }
}

/// The sidecar metadata of a demonstration (`NAME.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemoMeta {
    /// Format version; [`DEMO_FORMAT_VERSION`] when written by this code.
    pub format_version: u32,
    /// The scene's name (the scene file's stem, e.g. `wall_right`).
    pub scene: String,
    /// Initial pose of the chair.
    pub start: Pose2,
    /// The exit pose: for the scripted teacher the pose it aimed to exit at; for a person
    /// (`drive --record`) the pose the chair was at when the recording stopped — the
    /// demonstrations of the protocol (Sec. IV-C) differ in how they exit, and the scene's
    /// doorway goal is the same for all of them, so the reached pose is the one worth keeping.
    #[serde(default)]
    pub exit: Option<Pose2>,
    /// The speed class the demonstration was driven at.
    pub speed_class: SpeedClass,
    /// The random seed that produced it, for scripted demonstrations.
    #[serde(default)]
    pub seed: Option<u64>,
    /// Teacher or human.
    pub source: DemoSource,
    /// The device a person drove with (`keyboard`, `gamepad` or `mixed`); absent for the
    /// scripted teacher and in sidecars written before the field existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub device: Option<InputDevice>,
    /// Free-form notes.
    #[serde(default)]
    pub notes: String,
    /// Whether the recording finished cleanly. [`DemoWriter::create`] writes `false` and
    /// [`DemoWriter::finish`] rewrites it as `true` last, so a demonstration whose recording
    /// was killed or failed stays marked incomplete and [`load_demo_dir`] skips it. Sidecars
    /// written before the flag existed have no such field and count as complete.
    #[serde(default = "legacy_complete")]
    pub complete: bool,
}

/// A sidecar without the `complete` field predates it: its recording finished.
fn legacy_complete() -> bool {
    true
}

impl DemoMeta {
    /// Metadata for a demonstration in `scene` from `start`, with no exit, seed or notes.
    pub fn new(
        scene: impl Into<String>,
        start: Pose2,
        speed_class: SpeedClass,
        source: DemoSource,
    ) -> Self {
        Self {
            format_version: DEMO_FORMAT_VERSION,
            scene: scene.into(),
            start,
            exit: None,
            speed_class,
            seed: None,
            source,
            device: None,
            notes: String::new(),
            complete: false,
        }
    }
}

/// One recorded tick: time, pose, commanded and executed speeds, features and the learning
/// sample. Field names are the CSV column names.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DemoRow {
    /// Time since the start of the recording, s.
    pub t: f64,
    /// Position east, m.
    pub x: f32,
    /// Position north, m.
    pub y: f32,
    /// Heading, rad (counter-clockwise from east).
    pub theta: f32,
    /// Commanded translational speed, m/s.
    pub v_cmd: f32,
    /// Commanded angular speed, rad/s (positive = left).
    pub omega_cmd: f32,
    /// Executed translational speed, m/s.
    pub v: f32,
    /// Executed angular speed, rad/s.
    pub omega: f32,
    /// Left feature, m.
    pub d_l: f32,
    /// Front feature, m.
    pub d_f: f32,
    /// Right feature, m.
    pub d_r: f32,
    /// Learning input: translational speed, m/s.
    pub v_x: f32,
    /// Learning output: counter-clockwise angular speed max(ω, 0), rad/s.
    pub omega_l: f32,
    /// Learning output: clockwise angular speed max(−ω, 0), rad/s.
    pub omega_r: f32,
}

impl DemoRow {
    /// A row from the simulation state: `command` and `executed` are (v, ω) pairs and
    /// `features` is (d_l, d_f, d_r). The learning sample is derived from the *executed*
    /// speeds: v_x = v, ω_l = max(ω, 0), ω_r = max(−ω, 0) (Sec. III-A).
    pub fn from_state(
        t: f64,
        pose: Pose2,
        command: [f32; 2],
        executed: [f32; 2],
        features: [f32; 3],
    ) -> Self {
        let [v, omega] = executed;
        Self {
            t,
            x: pose.x,
            y: pose.y,
            theta: pose.theta,
            v_cmd: command[0],
            omega_cmd: command[1],
            v,
            omega,
            d_l: features[0],
            d_f: features[1],
            d_r: features[2],
            v_x: v,
            omega_l: positive_part(omega),
            omega_r: positive_part(-omega),
        }
    }

    /// The 6-D learning sample (d_l, d_f, d_r, v_x, ω_l, ω_r).
    pub fn sample(&self) -> [f64; 6] {
        [
            self.d_l,
            self.d_f,
            self.d_r,
            self.v_x,
            self.omega_l,
            self.omega_r,
        ]
        .map(f64::from)
    }

    /// The pose of the chair.
    pub fn pose(&self) -> Pose2 {
        Pose2::new(self.x, self.y, self.theta)
    }

    fn from_values(v: &[f64]) -> Self {
        let f = |i: usize| v[i] as f32;
        Self {
            t: v[0],
            x: f(1),
            y: f(2),
            theta: f(3),
            v_cmd: f(4),
            omega_cmd: f(5),
            v: f(6),
            omega: f(7),
            d_l: f(8),
            d_f: f(9),
            d_r: f(10),
            v_x: f(11),
            omega_l: f(12),
            omega_r: f(13),
        }
    }
}

/// A loaded demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct Demo {
    /// The demonstration's name: the CSV file's stem.
    pub name: String,
    /// The CSV file it was loaded from.
    pub path: PathBuf,
    /// The sidecar metadata.
    pub meta: DemoMeta,
    /// The recorded rows, in time order.
    pub rows: Vec<DemoRow>,
}

impl Demo {
    /// The 6-D learning samples of every row.
    pub fn samples(&self) -> impl Iterator<Item = [f64; 6]> + '_ {
        self.rows.iter().map(DemoRow::sample)
    }
}

/// The sidecar path of a demonstration CSV: the same name with the extension `json`.
pub fn sidecar_path(csv_path: &Path) -> PathBuf {
    csv_path.with_extension("json")
}

/// Writes a demonstration incrementally: the sidecar and the header at creation, then one
/// flushed row per [`push`](DemoWriter::push).
#[derive(Debug)]
pub struct DemoWriter {
    writer: csv::Writer<File>,
    path: PathBuf,
    rows: usize,
    meta: DemoMeta,
}

impl DemoWriter {
    /// Creates (or truncates) the CSV at `path`, writes `meta` atomically to the sidecar beside
    /// it, and writes and flushes the header line. Missing parent directories are created.
    pub fn create(path: impl AsRef<Path>, meta: &DemoMeta) -> io::Result<Self> {
        let path = path.as_ref().to_path_buf();
        let meta = DemoMeta {
            complete: false,
            ..meta.clone()
        };
        let json = serde_json::to_vec_pretty(&meta).map_err(io::Error::other)?;
        write_atomically(&sidecar_path(&path), &json)?;
        crate::error::output_target(&path)
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))?;
        let file = File::create(&path)?;
        let mut writer = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(file);
        writer.write_record(DEMO_COLUMNS)?;
        writer.flush()?;
        Ok(Self {
            writer,
            path,
            rows: 0,
            meta,
        })
    }

    /// Appends one row and flushes it to the file, so it survives an interruption.
    pub fn push(&mut self, row: &DemoRow) -> io::Result<()> {
        self.writer.serialize(row).map_err(io::Error::other)?;
        self.writer.flush()?;
        self.rows += 1;
        Ok(())
    }

    /// Number of rows written so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The CSV file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The metadata [`DemoWriter::finish`] writes to the sidecar (change what is known only
    /// at the end, such as the exit pose).
    pub fn meta_mut(&mut self) -> &mut DemoMeta {
        &mut self.meta
    }

    /// Flushes and syncs the file to disk, then marks the demonstration complete in its
    /// sidecar (atomically, last); returns the number of rows written.
    pub fn finish(mut self) -> io::Result<usize> {
        self.writer.flush()?;
        self.writer.get_ref().sync_all()?;
        self.meta.complete = true;
        let json = serde_json::to_vec_pretty(&self.meta).map_err(io::Error::other)?;
        write_atomically(&sidecar_path(&self.path), &json)?;
        Ok(self.rows)
    }
}

/// Writes a whole demonstration at once (sidecar and CSV).
pub fn write_demo(path: impl AsRef<Path>, meta: &DemoMeta, rows: &[DemoRow]) -> io::Result<()> {
    let mut writer = DemoWriter::create(path, meta)?;
    for row in rows {
        writer.push(row)?;
    }
    writer.finish().map(|_| ())
}

/// Loads one demonstration: `path` is the CSV; its sidecar must lie beside it.
pub fn load_demo(path: impl AsRef<Path>) -> Result<Demo, InputError> {
    let path = path.as_ref();
    let meta = load_meta(path)?;
    let table = read_numeric_csv(path, &DEMO_COLUMNS, "demonstration")?;
    let mut rows = Vec::with_capacity(table.rows.len());
    for (i, values) in table.rows.iter().enumerate() {
        for (c, &v) in values.iter().enumerate() {
            // The time column stays f64; every other column is stored as f32 and must fit.
            if c > 0 && !(v as f32).is_finite() {
                return Err(InputError::at(
                    path,
                    format!("row {}, column {}", i + 1, DEMO_COLUMNS[c]),
                    format!("{v} is out of range"),
                ));
            }
        }
        for c in [12, 13] {
            if values[c] < 0.0 {
                return Err(InputError::at(
                    path,
                    format!("row {}, column {}", i + 1, DEMO_COLUMNS[c]),
                    format!(
                        "{} is negative; {} is an angular speed magnitude (max(±omega, 0))",
                        values[c], DEMO_COLUMNS[c]
                    ),
                ));
            }
        }
        let row = DemoRow::from_values(values);
        let [d_l, d_f, d_r, v_x, w_l, w_r] = row.sample();
        let problem = super::input_problem([d_l, d_f, d_r, v_x]).or_else(|| {
            (w_l.max(w_r) > super::MAX_INPUT_SPEED).then(|| {
                format!(
                    "an angular speed of {} rad/s is beyond ±{} (learning::MAX_INPUT_SPEED)",
                    w_l.max(w_r),
                    super::MAX_INPUT_SPEED
                )
            })
        });
        if let Some(problem) = problem {
            return Err(InputError::at(path, format!("row {}", i + 1), problem));
        }
        rows.push(row);
    }
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(Demo {
        name,
        path: path.to_path_buf(),
        meta,
        rows,
    })
}

/// Reads and checks the sidecar of the demonstration CSV at `csv_path` (the CSV itself is
/// not read).
pub fn load_meta(csv_path: &Path) -> Result<DemoMeta, InputError> {
    let side = sidecar_path(csv_path);
    let text = match std::fs::metadata(&side) {
        Ok(_) => crate::error::read_text(&side, "demonstration sidecar")?,
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return Err(InputError::new(
                csv_path,
                format!(
                    "the metadata sidecar {} is missing (every demonstration NAME.csv needs NAME.json beside it)",
                    side.display()
                ),
            ));
        }
        Err(e) => {
            return Err(InputError::new(
                &side,
                format!("cannot read the demonstration sidecar: {e}"),
            ));
        }
    };
    let meta: DemoMeta = serde_json::from_str(&text).map_err(|e| {
        InputError::at(
            &side,
            format!("line {}, column {}", e.line(), e.column()),
            e.to_string(),
        )
    })?;
    if meta.format_version == 0 || meta.format_version > DEMO_FORMAT_VERSION {
        return Err(InputError::at(
            &side,
            "format_version",
            format!(
                "version {} is not supported (this build reads version {DEMO_FORMAT_VERSION})",
                meta.format_version
            ),
        ));
    }
    Ok(meta)
}

/// Loads every complete `*.csv` demonstration in `dir`, sorted by file name; incomplete ones
/// (see [`DemoMeta::complete`]) are skipped. Hidden files (names starting with `.`) are
/// skipped. A directory without complete demonstrations is an error.
pub fn load_demo_dir(dir: impl AsRef<Path>) -> Result<Vec<Demo>, InputError> {
    let dir = dir.as_ref();
    let loaded = load_demo_dir_all(dir)?;
    let n = loaded.demos.len();
    let complete: Vec<Demo> = loaded
        .demos
        .into_iter()
        .filter(|d| d.meta.complete)
        .collect();
    if complete.is_empty() {
        return Err(InputError::new(
            dir,
            format!(
                "none of the {n} demonstrations here is complete (their recordings were interrupted); `train --include-incomplete` uses them anyway"
            ),
        ));
    }
    Ok(complete)
}

/// What [`load_demo_dir_all`] found.
#[derive(Debug, Clone)]
pub struct DemoDir {
    /// Every demonstration, complete or not, sorted by file name.
    pub demos: Vec<Demo>,
}

impl DemoDir {
    /// The demonstrations whose recording did not finish.
    pub fn incomplete(&self) -> impl Iterator<Item = &Demo> {
        self.demos.iter().filter(|d| !d.meta.complete)
    }
}

/// Loads every `*.csv` demonstration in `dir`, complete or not (for `train
/// --include-incomplete`, and to list what [`load_demo_dir`] skips).
pub fn load_demo_dir_all(dir: impl AsRef<Path>) -> Result<DemoDir, InputError> {
    let dir = dir.as_ref();
    let entries = std::fs::read_dir(dir).map_err(|e| {
        InputError::new(dir, format!("cannot read the demonstration directory: {e}"))
    })?;
    let mut paths = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| {
            InputError::new(dir, format!("cannot read the demonstration directory: {e}"))
        })?;
        let path = entry.path();
        let hidden = path
            .file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with('.'));
        if !hidden
            && path.is_file()
            && path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
        {
            paths.push(path);
        }
    }
    if paths.is_empty() {
        return Err(InputError::new(
            dir,
            "no demonstrations (*.csv with *.json sidecars) in this directory",
        ));
    }
    paths.sort();
    Ok(DemoDir {
        demos: paths.iter().map(load_demo).collect::<Result<_, _>>()?,
    })
}

/// The 6-D learning samples of all `demos`, concatenated in order.
pub fn samples(demos: &[Demo]) -> Vec<[f64; 6]> {
    demos.iter().flat_map(Demo::samples).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_state_splits_omega_into_left_and_right() {
        let left = DemoRow::from_state(
            0.0,
            Pose2::default(),
            [0.5, 0.4],
            [0.4, 0.3],
            [1.0, 2.0, 3.0],
        );
        assert_eq!(
            left.sample(),
            [1.0, 2.0, 3.0, f64::from(0.4f32), f64::from(0.3f32), 0.0]
        );
        let right = DemoRow::from_state(
            0.0,
            Pose2::default(),
            [0.5, -0.4],
            [0.4, -0.25],
            [1.0, 2.0, 3.0],
        );
        assert_eq!((right.omega_l, right.omega_r), (0.0, 0.25));
    }

    #[test]
    fn meta_serialises_with_lowercase_enums() {
        let meta = DemoMeta::new(
            "hallway",
            Pose2::new(0.0, 0.3, 1.5),
            SpeedClass::Moderate,
            DemoSource::Teacher,
        );
        let json = serde_json::to_string(&meta).unwrap();
        assert!(
            json.contains("\"speed_class\":\"moderate\"")
                && json.contains("\"source\":\"teacher\""),
            "{json}"
        );
        assert_eq!(serde_json::from_str::<DemoMeta>(&json).unwrap(), meta);
    }
}

/// max(x, 0) with a definite +0.0 for x = ±0 (`f32::max` may return either zero, and which
/// one it returns changed with the compiler's inlining, so demonstration files differed
/// in `-0` between builds).
fn positive_part(x: f32) -> f32 {
    if x > 0.0 { x } else { 0.0 }
}

#[cfg(test)]
mod sign_tests {
    use super::positive_part;

    #[test]
    fn the_positive_part_of_either_zero_is_plus_zero() {
        for x in [0.0f32, -0.0] {
            assert!(positive_part(x).is_sign_positive());
            assert!(positive_part(-x).is_sign_positive());
        }
        assert_eq!((positive_part(0.3), positive_part(-0.3)), (0.3, 0.0));
    }
}
