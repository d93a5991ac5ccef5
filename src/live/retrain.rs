//! Retraining the variance model in the background while a person drives (issue 14): the
//! clinician's loop of record → keep → feel the new model, without leaving the window.
//!
//! A [`Retrainer`] holds the demonstrations the model is fitted to — the base set (the shipped
//! demonstrations unless told otherwise) and those kept in this session — and the model
//! versions fitted so far. [`Retrainer::kept`] adds a kept demonstration and fits a new
//! version on a worker thread (`std::thread`: one job at a time, so the window's thread never
//! waits on EM; at the lowest priority and on one core, so the window keeps its frame rate);
//! [`Retrainer::poll`] hands the finished version over once, and the session swaps it into
//! the running simulation. [`Retrainer::revert`] takes the last kept demonstration out again
//! and goes back to the version before it. A fit that fails keeps the current version and
//! says why.
//!
//! Each version carries its **held-out score**: the leave-one-scene-out cross-validated
//! ln p(ω | d_l, d_f, d_r, v_x) of its form and K on its demonstrations
//! ([`crate::learning::cv`], nats per sample; `None` with fewer than two scenes), so the HUD
//! can say whether the last demonstration helped (the score went up) or not.
//!
//! Every version is written to the model file (if one is named) through
//! [`ModelFile::save`], which writes a temporary file and renames it: the file on disk is
//! always a whole, valid model.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{self, Receiver, TryRecvError};
use std::thread::JoinHandle;
use std::time::Duration;

use crate::learning::cv::{CvParams, cross_validate};
use crate::learning::demo::{self, Demo};
use crate::learning::gmm::EmParams;
use crate::learning::model::ModelFile;
use crate::learning::{Components, Form, VarianceModel, train_form_from};

/// How a session retrains.
#[derive(Debug, Clone)]
pub struct RetrainOptions {
    /// The demonstrations every version is fitted to besides the session's (default: the
    /// shipped ones; empty to fit the session's alone).
    pub base: Vec<Demo>,
    /// The learning form (default: [`Form::DEFAULT`]).
    pub form: Form,
    /// Components K (the paper's 3).
    pub components: usize,
    /// EM settings (seed, restarts, tolerance).
    pub em: EmParams,
    /// Where each version is written (atomically); `None` keeps versions in memory only.
    pub model_out: Option<PathBuf>,
    /// The starting model's file, written back to `model_out` when the session undoes its
    /// way back to it.
    pub initial_file: Option<ModelFile>,
}

impl Default for RetrainOptions {
    fn default() -> Self {
        Self {
            base: Vec::new(),
            form: Form::DEFAULT,
            components: 3,
            em: EmParams::default(),
            model_out: None,
            initial_file: None,
        }
    }
}

/// One fitted model.
#[derive(Debug, Clone)]
pub struct ModelVersion {
    /// 1 for the model the session started with, then one more per fit.
    pub version: u32,
    /// The model the blender queries.
    pub model: Arc<VarianceModel>,
    /// Demonstrations per scene it was fitted to (empty for the starting model, whose
    /// demonstrations the session does not know).
    pub demos_per_scene: BTreeMap<String, usize>,
    /// Its cross-validated held-out score (nats per sample), if it has one.
    pub held_out: Option<f64>,
    /// How many of the session's kept demonstrations it was fitted to (0 for the start).
    pub n_kept: usize,
    /// Its model file (`None` for a starting model not read from a file).
    pub file: Option<ModelFile>,
}

/// What [`Retrainer::poll`] reports.
#[derive(Debug, Clone)]
pub enum RetrainEvent {
    /// A new version is ready: swap it in.
    Ready {
        /// The new version.
        version: Box<ModelVersion>,
        /// The held-out score of the version it replaces, for comparison.
        previous_held_out: Option<f64>,
    },
    /// The fit failed: the current version stays.
    Failed(String),
}

/// A fit running on the worker thread, of the first `n_kept` kept demonstrations.
struct Job {
    n_kept: usize,
    handle: JoinHandle<()>,
    rx: Receiver<Result<ModelVersion, String>>,
}

/// The demonstrations, the model versions and the background fit of a live session.
///
/// Invariant: version i (after the first) was fitted to the base set and the first
/// `n_kept` kept demonstrations, `n_kept` growing with i; a running job fits all of them.
pub struct Retrainer {
    options: RetrainOptions,
    /// Demonstrations kept in this session, in order.
    kept: Vec<Demo>,
    /// Every version so far; the last is current.
    versions: Vec<ModelVersion>,
    job: Option<Job>,
}

impl Retrainer {
    /// A retrainer whose version 1 is `initial` (the model the session starts with), with
    /// its model file if it was read from one (written back to `model_out` on a revert to
    /// it).
    pub fn new(
        initial: Arc<VarianceModel>,
        initial_file: Option<ModelFile>,
        options: RetrainOptions,
    ) -> Self {
        let first = ModelVersion {
            version: 1,
            model: initial,
            demos_per_scene: BTreeMap::new(),
            held_out: None,
            n_kept: 0,
            file: initial_file,
        };
        Self {
            options,
            kept: Vec::new(),
            versions: vec![first],
            job: None,
        }
    }

    /// The model version in use.
    pub fn current(&self) -> &ModelVersion {
        self.versions.last().expect("version 1 is never removed")
    }

    /// The held-out score of the version before the current one.
    pub fn previous_held_out(&self) -> Option<f64> {
        let n = self.versions.len();
        (n >= 2).then(|| self.versions[n - 2].held_out).flatten()
    }

    /// Whether a fit is running.
    pub fn busy(&self) -> bool {
        self.job.is_some()
    }

    /// Demonstrations kept in this session.
    pub fn kept_demos(&self) -> &[Demo] {
        &self.kept
    }

    /// Demonstrations per scene of the next fit (base and kept).
    pub fn demos_per_scene(&self) -> BTreeMap<String, usize> {
        count_scenes(self.options.base.iter().chain(&self.kept))
    }

    /// Adds the kept demonstration at `path` (read and validated as `train` reads it) and
    /// starts a fit (superseding one that runs). Returns the status line.
    pub fn kept(&mut self, path: &Path) -> String {
        match demo::load_demo(path) {
            Ok(d) => {
                self.kept.push(d);
                self.start();
                format!(
                    "retraining on {} demonstrations …",
                    self.options.base.len() + self.kept.len()
                )
            }
            Err(e) => format!("kept, but not trained on: {e}"),
        }
    }

    /// Takes the last kept demonstration out of the training set and goes back to the
    /// version fitted before it (a running fit is dropped); that version's model file is
    /// written again. Returns the demonstration taken out and the version now current, or
    /// `None` when nothing was kept.
    pub fn revert(&mut self) -> Option<(Demo, ModelVersion)> {
        let demo = self.kept.pop()?;
        self.job = None;
        while self.versions.len() > 1 && self.current().n_kept > self.kept.len() {
            self.versions.pop();
        }
        if self.current().n_kept < self.kept.len() {
            // The version of the remaining set never finished (a fit failed or was dropped).
            self.start();
        }
        let current = self.current().clone();
        if let (Some(path), Some(file)) = (&self.options.model_out, &current.file) {
            let _ = file.save(path);
        }
        Some((demo, current))
    }

    /// Hands over a finished fit once (non-blocking).
    pub fn poll(&mut self) -> Option<RetrainEvent> {
        let job = self.job.as_ref()?;
        let result = match job.rx.try_recv() {
            Ok(r) => r,
            Err(TryRecvError::Empty) => return None,
            Err(TryRecvError::Disconnected) => Err("the fit stopped without a result".into()),
        };
        self.finish_job(result)
    }

    /// [`Retrainer::poll`], waiting up to `timeout` for the fit (tests and scripts).
    pub fn wait(&mut self, timeout: Duration) -> Option<RetrainEvent> {
        let job = self.job.as_ref()?;
        let result = match job.rx.recv_timeout(timeout) {
            Ok(r) => r,
            Err(mpsc::RecvTimeoutError::Timeout) => return None,
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                Err("the fit stopped without a result".into())
            }
        };
        self.finish_job(result)
    }

    fn finish_job(&mut self, result: Result<ModelVersion, String>) -> Option<RetrainEvent> {
        let job = self.job.take()?;
        let _ = job.handle.join();
        if job.n_kept != self.kept.len() {
            // Superseded: the kept set changed under this fit.
            self.start();
            return None;
        }
        Some(match result {
            Ok(mut version) => {
                let previous_held_out = self.current().held_out;
                version.version = self.current().version + 1;
                if let (Some(path), Some(file)) = (&self.options.model_out, &version.file)
                    && let Err(e) = file.save(path)
                {
                    return Some(RetrainEvent::Failed(format!(
                        "fitted, but cannot write {}: {e}; the model is unchanged",
                        path.display()
                    )));
                }
                self.versions.push(version.clone());
                RetrainEvent::Ready {
                    version: Box::new(version),
                    previous_held_out,
                }
            }
            Err(e) => RetrainEvent::Failed(e),
        })
    }

    /// Starts a fit of base + kept on the worker thread; a running one is dropped (its
    /// thread finishes on its own and its result is never read).
    fn start(&mut self) {
        let demos: Vec<Demo> = self
            .options
            .base
            .iter()
            .chain(&self.kept)
            .cloned()
            .collect();
        let n_kept = self.kept.len();
        let (form, k, em) = (
            self.options.form,
            self.options.components,
            self.options.em.clone(),
        );
        let (tx, rx) = mpsc::channel();
        let handle = std::thread::spawn(move || {
            let _ = tx.send(fit_in_background(|| {
                fit_version(&demos, form, k, &em).map(|mut v| {
                    v.n_kept = n_kept;
                    v
                })
            }));
        });
        self.job = Some(Job { n_kept, handle, rx });
    }
}

fn count_scenes<'a>(demos: impl Iterator<Item = &'a Demo>) -> BTreeMap<String, usize> {
    let mut m = BTreeMap::new();
    for d in demos {
        *m.entry(d.meta.scene.clone()).or_insert(0) += 1;
    }
    m
}

/// Runs `fit` as a background job that never takes the window's frames: at the lowest
/// scheduling priority the OS grants (on Linux the `SCHED_IDLE` policy, which any normal
/// thread that wakes preempts at once; elsewhere the lowest priority of a normal thread,
/// through the maintained `thread-priority` crate) and on one thread of its own (a one-thread
/// rayon pool, so the held-out score's cross-validation does not spread over every core). On
/// the 2-core machine the window's frames fell from 59.4 to 52.7 per second while retrains ran
/// on the global pool at normal priority (issue 14). With assistance on, the window held
/// 59.2–59.7 fps while retraining under `SCHED_IDLE` and 59.1–59.4 at niceness 19 (a few runs
/// each; 59.8 with no retrain). A policy the OS refuses falls back to the lowest priority,
/// and that to normal priority; a pool that cannot be built runs it on this thread.
fn fit_in_background<T: Send>(fit: impl FnOnce() -> T + Send) -> T {
    lower_this_thread();
    match rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .thread_name(|_| "retrain-fit".into())
        .build()
    {
        Ok(pool) => pool.install(fit),
        Err(_) => fit(),
    }
}

/// Puts the calling thread (and the threads it then starts, which inherit it) at the lowest
/// priority: `SCHED_IDLE` on Linux, else the lowest normal priority.
fn lower_this_thread() {
    use thread_priority::{ThreadPriority, set_current_thread_priority};
    #[cfg(target_os = "linux")]
    {
        use thread_priority::{
            NormalThreadSchedulePolicy, ThreadSchedulePolicy, set_thread_priority_and_policy,
            thread_native_id,
        };
        if set_thread_priority_and_policy(
            thread_native_id(),
            ThreadPriority::Min,
            ThreadSchedulePolicy::Normal(NormalThreadSchedulePolicy::Idle),
        )
        .is_ok()
        {
            return;
        }
    }
    let _ = set_current_thread_priority(ThreadPriority::Min);
}

/// Fits one version (number set by the caller) and scores it held-out.
fn fit_version(
    demos: &[Demo],
    form: Form,
    k: usize,
    em: &EmParams,
) -> Result<ModelVersion, String> {
    let trained = train_form_from(demos, form, Components::Fixed(k), em)
        .map_err(|e| format!("retraining failed, the model is unchanged: {e}"))?;
    let params = CvParams {
        em: em.clone(),
        fixed_k: k,
        more_ks: vec![],
        bic: None,
        forms: vec![form],
        diagnostics: false,
        ..CvParams::default()
    };
    let held_out = cross_validate(demos, &params)
        .ok()
        .and_then(|t| t.winner().map(|w| w.mean()));
    Ok(ModelVersion {
        version: 0,
        model: Arc::new(trained.variance),
        demos_per_scene: count_scenes(demos.iter()),
        held_out,
        n_kept: 0,
        file: Some(trained.model),
    })
}

/// The HUD's model line: version, demonstrations per scene, and the held-out trend.
pub fn model_line(current: &ModelVersion, previous_held_out: Option<f64>, busy: bool) -> String {
    let scenes: Vec<String> = current
        .demos_per_scene
        .iter()
        .map(|(s, n)| format!("{s} {n}"))
        .collect();
    let mut line = format!("MODEL v{}", current.version);
    if !scenes.is_empty() {
        line.push_str(&format!("  demos: {}", scenes.join(", ")));
    }
    match (previous_held_out, current.held_out) {
        (Some(a), Some(b)) => {
            let trend = if b > a {
                "up"
            } else if b < a {
                "down"
            } else {
                "same"
            };
            line.push_str(&format!("  held-out {a:.3} → {b:.3} ({trend})"));
        }
        (None, Some(b)) => line.push_str(&format!("  held-out {b:.3}")),
        _ => {}
    }
    if busy {
        line.push_str("  retraining…");
    }
    line
}
