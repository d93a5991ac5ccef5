//! The campaign: the episode sets that judge the paper's claims, run in parallel.
//!
//! A campaign is up to six sets of episodes, each with its own seeds (and, but for main, C1
//! and product, its own start poses) so that no two sets share an episode. Every start pose,
//! seed and episode id derives from what the episode is — scene name, user, set, start index,
//! campaign seed — never from list positions ([`super::identity`]): a scene's episodes are the
//! same whatever else the campaign holds, and `evaluate --only ID` re-runs any one of them.
//!
//! - **main** — scenes × blenders × users × starts, with the guard and the collision
//!   monitor as configured ([`Campaign::main_guard`], [`Campaign::main_monitor`]; off by
//!   default: the paper's method). The per-scene tables,
//!   C2 and C4 for the non-stress users, and the Fig. 5 traces.
//! - **C1** ([`C1Study`]) — the variance blender alone (guard off) under all six timed stress
//!   tests × scenes × starts × seeds: the safety claim. Also the data of C3.
//! - **product** — the same stress tests with the safety guard and the collision monitor on
//!   (the shipped product): a separate line of the report, never a verdict.
//! - **tuning** and **judging** ([`EqualSafety`]) — each blender's parameter (variance and
//!   constant-σ: the σ multiplier; distance: the gain) swept under stress on tuning starts;
//!   the setting chosen by the rule of [`choose_setting`]; the chosen settings then run on
//!   disjoint judging starts and seeds, where variance, constant-σ and distance are compared
//!   at equal safety.
//! - **learning curve** ([`CurveModel`]) — models trained on subsets of the demonstrations,
//!   under stress: C5.
//!
//! Tuning must finish before judging starts, so [`Campaign::run`] runs in two rayon passes.
//! A sharded campaign ([`super::shard`]) cannot wait for the tuning: its shards also run the
//! judging episodes of every candidate setting, and [`Campaign::assemble`] keeps the chosen.

use std::collections::BTreeMap;
use std::sync::Arc;

use rayon::prelude::*;

use super::episode::{
    EpisodeMetrics, EpisodeParams, EpisodeSpec, run_episode, run_episode_logged, start_pose_for,
};
use super::identity;
use crate::blend::{BlendMode, BlendParams};
use crate::geom::Pose2;
use crate::input::UserSpec;
use crate::learning::VarianceModel;
use crate::record::RunLog;
use crate::scene::Scene;
use crate::sim::AssistConfig;

/// The stress-test users of C1, the equal-safety comparison and the learning curve (paper
/// Fig. 5: a hard turn during the approach, the entry or the exit).
pub const STRESS_USERS: [&str; 6] = [
    "hard-left@approach",
    "hard-right@approach",
    "hard-left@entry",
    "hard-right@entry",
    "hard-left@exit",
    "hard-right@exit",
];

/// C1: the variance blender alone under stress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct C1Study {
    /// Start poses per scene (the issue: at least 8).
    pub starts: usize,
    /// Seeds per start (at least 2).
    pub seeds: usize,
    /// Start poses per scene of the guarded product line (one seed); 0: no product line.
    pub product_starts: usize,
}

/// The equal-safety comparison of variance, constant-σ and distance.
#[derive(Debug, Clone, PartialEq)]
pub struct EqualSafety {
    /// σ multipliers tried for the variance and constant-σ blenders.
    pub sigma_multipliers: Vec<f32>,
    /// Gains tried for the distance blender.
    pub gains: Vec<f32>,
    /// Start poses per scene of the tuning set.
    pub tune_starts: usize,
    /// Start poses per scene of the judging set (disjoint from the tuning ones).
    pub judge_starts: usize,
}

/// One model of the learning curve.
#[derive(Clone)]
pub struct CurveModel {
    /// Demonstrations per scene it was trained on.
    pub per_scene: usize,
    /// Which random subset (0-based).
    pub subset: usize,
    /// The model.
    pub model: Arc<VarianceModel>,
}

/// What to run.
#[derive(Clone)]
pub struct Campaign {
    /// The scenes (their names must differ: episodes are named by scene name; see
    /// [`Campaign::duplicate_id`]).
    pub scenes: Vec<Arc<Scene>>,
    /// The blenders of the main matrix.
    pub blends: Vec<BlendMode>,
    /// The users of the main matrix.
    pub users: Vec<UserSpec>,
    /// Start poses per scene in the main matrix.
    pub starts: usize,
    /// Whether the main matrix runs with the safety guard.
    pub main_guard: bool,
    /// Whether the main matrix runs with the collision monitor (the studies that judge the
    /// paper's claims never do; the guarded product line always does).
    pub main_monitor: bool,
    /// The campaign's seed (start poses, episode seeds and ids derive from it).
    pub seed: u64,
    /// The variance blender's model.
    pub model: Arc<VarianceModel>,
    /// The base assistance configuration (blend mode and guard are set per episode).
    pub assist: AssistConfig,
    /// Episode limits and metric definitions.
    pub params: EpisodeParams,
    /// C1 and the guarded product line; `None`: not run.
    pub c1: Option<C1Study>,
    /// The equal-safety comparison; `None`: not run.
    pub equal_safety: Option<EqualSafety>,
    /// The learning curve's models; empty: not run.
    pub learning_curve: Vec<CurveModel>,
    /// The stress users the learning curve runs.
    pub curve_users: Vec<String>,
    /// Start poses per scene of the learning curve.
    pub curve_starts: usize,
    /// Every episode's parameters besides assistance (`blendchair::config`): the chair (its
    /// start poses are chosen for it), rates, sensors, perception, the user models.
    pub config: Arc<crate::config::Config>,
    /// A sweep of one parameter over the main matrix (`evaluate --sweep`); `None`: none. Build
    /// it with [`Campaign::sweep_of`].
    pub sweep: Option<Sweep>,
}

/// One parameter swept over the main matrix: every main episode (same starts, and seeds
/// shared across the values, so the values are compared on the same episodes) once per value.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The field's path in the configuration (`assist.blend.sigma_multiplier`).
    pub path: String,
    /// The values, in the order given.
    pub values: Vec<SweepValue>,
}

/// One value of a [`Sweep`].
#[derive(Debug, Clone)]
pub struct SweepValue {
    /// As given (`2`, `true`, `none`).
    pub text: String,
    /// As `metrics.csv`'s `param` (booleans 0/1; `none` NaN).
    pub param: f32,
    /// The main matrix's effective configuration with this value set.
    pub config: Arc<crate::config::Config>,
}

/// Which set an episode belongs to, with its parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Set {
    Main,
    C1,
    Product,
    /// Tuning: blender and its parameter (σ multiplier or gain).
    Tune(BlendMode, f32),
    /// Judging at the chosen parameter.
    Judge(BlendMode, f32),
    /// Learning curve: demonstrations per scene, subset.
    Curve(usize, usize),
    /// A parameter sweep over the main matrix at this value (see [`Sweep`]).
    Sweep(f32),
}

impl Set {
    /// The set's name in `metrics.csv`.
    pub fn name(&self) -> &'static str {
        match self {
            Set::Main => "main",
            Set::C1 => "c1",
            Set::Product => "product",
            Set::Tune(..) => "tune",
            Set::Judge(..) => "judge",
            Set::Curve(..) => "curve",
            Set::Sweep(..) => "sweep",
        }
    }

    /// The set's parameter in `metrics.csv` (see [`EpisodeMetrics::param`]).
    pub fn param(&self) -> Option<f32> {
        match self {
            Set::Tune(_, p) | Set::Judge(_, p) | Set::Sweep(p) => Some(*p),
            Set::Curve(n, _) => Some(*n as f32),
            _ => None,
        }
    }

    /// The family of start poses the set draws from (see [`super::identity`]).
    pub fn start_family(&self) -> &'static str {
        match self {
            Set::Main | Set::C1 | Set::Product | Set::Sweep(_) => START_FAMILY_SHARED,
            other => other.name(),
        }
    }
}

/// The start family the main matrix, C1 and the product line share.
pub const START_FAMILY_SHARED: &str = "shared";

/// One episode's row with the set it belongs to.
#[derive(Debug, Clone)]
pub struct Row {
    pub set: Set,
    pub metrics: EpisodeMetrics,
}

/// Everything a campaign measured.
pub struct CampaignResult {
    /// The main matrix's rows.
    pub main: Vec<EpisodeMetrics>,
    /// Every other set's rows.
    pub studies: Vec<Row>,
    /// The settings the tuning chose per blender (variance, constant, distance).
    pub chosen: Vec<(BlendMode, f32)>,
    /// Whether the main matrix ran with the safety guard.
    pub main_guard: bool,
    /// Traces for the Fig. 5-style plots: (scene, blend, user, trace) of start 0.
    pub traces: Vec<(String, String, String, super::episode::Trace)>,
    /// Wall-clock time of the whole campaign, s.
    pub wall_seconds: f64,
    /// Episodes run.
    pub episodes: usize,
    /// The swept parameter's path and its values' text (`evaluate --sweep`), if any.
    pub sweep: Option<(String, Vec<(f32, String)>)>,
}

impl CampaignResult {
    /// The rows of the sets `keep` accepts.
    pub fn rows<'a>(
        &'a self,
        keep: impl Fn(&Set) -> bool + 'a,
    ) -> impl Iterator<Item = &'a Row> + 'a {
        self.studies.iter().filter(move |r| keep(&r.set))
    }
}

/// One episode of a campaign: its id, its set and what runs.
#[derive(Clone)]
pub struct Episode {
    /// The id (`metrics.csv`'s `episode` column; see [`super::identity`]).
    pub id: String,
    /// The set it belongs to.
    pub set: Set,
    /// What runs.
    pub spec: EpisodeSpec,
    /// Whether the campaign keeps its trace (the main matrix's start 0, for the plots).
    keep_trace: bool,
}

impl Episode {
    /// Writes the episode's id and set into its row.
    fn label(&self, m: &mut EpisodeMetrics) {
        m.episode = self.id.clone();
        m.set = self.set.name().to_string();
        m.param = self.set.param();
    }

    /// The episode in words: set, parameter, scene, blender, user, start, seed.
    pub fn describe(&self) -> String {
        let param = self.set.param().map_or(String::new(), |p| format!(" {p}"));
        format!(
            "{}{param} / {} / {} / {} / start {} / seed {}",
            self.set.name(),
            self.spec.scene.name(),
            self.spec.blend.name(),
            self.spec.user.name(),
            self.spec.start_index,
            self.spec.seed
        )
    }
}

/// The equal-safety rule: among a blender's settings, the one with the highest mean
/// authority among those with no episode colliding while blending on the tuning set; when
/// every setting collided, the one with the fewest colliding episodes (ties: higher
/// authority). `rows` are (setting, metrics) of one blender; `None` when empty.
pub fn choose_setting<'a>(
    rows: impl IntoIterator<Item = (f32, &'a EpisodeMetrics)>,
) -> Option<f32> {
    let mut by: BTreeMap<u32, (f32, usize, f64, usize)> = BTreeMap::new();
    for (s, m) in rows {
        let e = by.entry(s.to_bits()).or_insert((s, 0, 0.0, 0));
        e.1 += usize::from(m.collisions_assisted > 0);
        if let Some(a) = m.authority {
            e.2 += f64::from(a);
            e.3 += 1;
        }
    }
    by.values()
        .map(|&(s, colliding, sum, n)| (s, colliding, if n > 0 { sum / n as f64 } else { 0.0 }))
        .min_by(|a, b| a.1.cmp(&b.1).then(b.2.total_cmp(&a.2)))
        .map(|(s, _, _)| s)
}

fn with_param(blend: BlendMode, p: f32, base: &BlendParams) -> BlendParams {
    match blend {
        BlendMode::Distance => BlendParams {
            distance_gain: p,
            ..*base
        },
        _ => BlendParams {
            sigma_multiplier: p,
            ..*base
        },
    }
}

impl Campaign {
    fn stress(&self) -> Vec<UserSpec> {
        STRESS_USERS
            .iter()
            .map(|u| UserSpec::parse(u, Some(Some(0.0)), None, None).expect("known users"))
            .collect()
    }

    /// Start poses per scene of each start family (see [`super::identity`]): main, C1 and
    /// the product line share theirs (the per-scene tables and C1 see the same places);
    /// tuning, judging and the learning curve each draw their own.
    fn start_families(&self) -> [(&'static str, usize); 4] {
        let c1 = self.c1.map_or(0, |c| c.starts.max(c.product_starts));
        let (tune, judge) = self
            .equal_safety
            .as_ref()
            .map_or((0, 0), |e| (e.tune_starts, e.judge_starts));
        let curve = if self.learning_curve.is_empty() {
            0
        } else {
            self.curve_starts
        };
        [
            (Set::Main.start_family(), self.starts.max(c1)),
            (Set::Tune(BlendMode::Variance, 0.0).start_family(), tune),
            (Set::Judge(BlendMode::Variance, 0.0).start_family(), judge),
            (Set::Curve(0, 0).start_family(), curve),
        ]
    }

    /// The campaign's episodes: the first pass (every set but judging) when `chosen` is
    /// `None`, else the judging set at the `chosen` settings. Every start pose, seed and id
    /// derives from what the episode is (see [`super::identity`]), never from the position of
    /// its scene or user in the lists.
    fn jobs(&self, chosen: Option<&[(BlendMode, f32)]>) -> Vec<Episode> {
        let mut jobs = Vec::new();
        let stress = self.stress();
        let unguarded = AssistConfig {
            guard: false,
            monitor: false,
            ..self.assist.clone()
        };
        let families = self.start_families();
        for scene in &self.scenes {
            let name = scene.name();
            let starts: BTreeMap<&str, Vec<Pose2>> = families
                .iter()
                .map(|&(family, n)| {
                    let poses = (0..n)
                        .map(|k| {
                            let seed = identity::start_seed(self.seed, name, family, k);
                            start_pose_for(scene, &self.config.chair, seed)
                        })
                        .collect();
                    (family, poses)
                })
                .collect();
            // The configuration of the next pushed episode when it is not the campaign's (a
            // sweep's value); a cell, because `push` holds `jobs` while the sweep sets it.
            let sweep_config = std::cell::RefCell::new(None::<Arc<crate::config::Config>>);
            let mut push = |set: Set,
                            blend: BlendMode,
                            user: &UserSpec,
                            k: usize,
                            replicate: usize,
                            assist: AssistConfig,
                            keep_trace: bool| {
                let user_name = user.name();
                let seed =
                    identity::episode_seed(self.seed, name, &user_name, set.name(), k, replicate);
                let id = identity::episode_id(&identity::EpisodeKey {
                    campaign_seed: self.seed,
                    scene: name,
                    user: &user_name,
                    set: set.name(),
                    param: set.param(),
                    replicate,
                    blend: blend.name(),
                    guard: assist.guard,
                    start: k,
                });
                let assist = if blend == BlendMode::Variance && assist.model.is_none() {
                    AssistConfig {
                        model: Some(self.model.clone()),
                        ..assist
                    }
                } else {
                    assist
                };
                jobs.push(Episode {
                    id,
                    spec: EpisodeSpec {
                        scene: scene.clone(),
                        start_index: k,
                        start: starts[set.start_family()][k],
                        blend,
                        user: user.clone(),
                        seed,
                        assist,
                        config: sweep_config
                            .borrow()
                            .clone()
                            .unwrap_or_else(|| self.config.clone()),
                    },
                    set,
                    keep_trace,
                });
            };
            if chosen.is_none() {
                let main = AssistConfig {
                    guard: self.main_guard,
                    monitor: self.main_monitor,
                    ..self.assist.clone()
                };
                for &blend in &self.blends {
                    for user in &self.users {
                        for k in 0..self.starts {
                            push(Set::Main, blend, user, k, 0, main.clone(), k == 0);
                        }
                    }
                }
                if let Some(c1) = self.c1 {
                    for user in &stress {
                        for k in 0..c1.starts {
                            for rep in 0..c1.seeds {
                                let assist = unguarded.clone();
                                push(Set::C1, BlendMode::Variance, user, k, rep, assist, false);
                            }
                        }
                        for k in 0..c1.product_starts {
                            let assist = self.assist.clone();
                            push(Set::Product, BlendMode::Variance, user, k, 0, assist, false);
                        }
                    }
                }
                if let Some(eq) = &self.equal_safety {
                    for user in &stress {
                        for k in 0..eq.tune_starts {
                            for (blend, values) in [
                                (BlendMode::Variance, &eq.sigma_multipliers),
                                (BlendMode::Constant, &eq.sigma_multipliers),
                                (BlendMode::Distance, &eq.gains),
                            ] {
                                for &p in values {
                                    let assist = AssistConfig {
                                        blend: with_param(blend, p, &self.assist.blend),
                                        ..unguarded.clone()
                                    };
                                    push(Set::Tune(blend, p), blend, user, k, 0, assist, false);
                                }
                            }
                        }
                    }
                }
                let curve_users: Vec<UserSpec> = self
                    .curve_users
                    .iter()
                    .map(|u| UserSpec::parse(u, Some(Some(0.0)), None, None).expect("known users"))
                    .collect();
                for cm in &self.learning_curve {
                    for user in &curve_users {
                        for k in 0..self.curve_starts {
                            let assist = AssistConfig {
                                model: Some(cm.model.clone()),
                                ..unguarded.clone()
                            };
                            let set = Set::Curve(cm.per_scene, cm.subset);
                            let blend = BlendMode::Variance;
                            push(set, blend, user, k, cm.subset, assist, false);
                        }
                    }
                }
                if let Some(sw) = &self.sweep {
                    for v in &sw.values {
                        let mut assist = main.clone();
                        v.config.assist.apply(&mut assist);
                        for &blend in &self.blends {
                            for user in &self.users {
                                for k in 0..self.starts {
                                    let set = Set::Sweep(v.param);
                                    *sweep_config.borrow_mut() = Some(v.config.clone());
                                    push(set, blend, user, k, 0, assist.clone(), false);
                                }
                            }
                        }
                    }
                    *sweep_config.borrow_mut() = None;
                }
            } else if let (Some(chosen), Some(eq)) = (chosen, &self.equal_safety) {
                for user in &stress {
                    for k in 0..eq.judge_starts {
                        for &(blend, p) in chosen {
                            let assist = AssistConfig {
                                blend: with_param(blend, p, &self.assist.blend),
                                ..unguarded.clone()
                            };
                            push(Set::Judge(blend, p), blend, user, k, 0, assist, false);
                        }
                    }
                }
            }
        }
        jobs
    }

    /// A sweep of the configuration field `path` over `values` (text, as on the command
    /// line), each applied to the main matrix's effective configuration: the campaign's
    /// configuration with its assistance parameters (the guard and monitor as the main matrix runs). The
    /// error is (what, expected) for the caller to place; a value listed twice is refused.
    pub fn sweep_of(&self, path: &str, values: &[String]) -> Result<Sweep, (String, String)> {
        let mut base = (*self.config).clone();
        base.assist = crate::config::AssistParams::of(&AssistConfig {
            guard: self.main_guard,
            monitor: self.main_monitor,
            ..self.assist.clone()
        });
        let mut out = Vec::new();
        for text in values {
            let config = base.with_value(path, text)?;
            let t = text.trim();
            let param = match t {
                "true" => 1.0,
                "false" => 0.0,
                _ if t.eq_ignore_ascii_case("none") => f32::NAN,
                _ => t.parse::<f64>().map_or(f32::NAN, |x| x as f32),
            };
            if out
                .iter()
                .any(|v: &SweepValue| v.param.to_bits() == param.to_bits())
            {
                return Err((path.to_string(), format!("the value `{t}` is listed twice")));
            }
            out.push(SweepValue {
                text: t.to_string(),
                param,
                config: Arc::new(config),
            });
        }
        if out.is_empty() {
            return Err((path.to_string(), "expected at least one value".into()));
        }
        Ok(Sweep {
            path: path.to_string(),
            values: out,
        })
    }

    /// The episodes of the first pass: every set but judging, whose settings the tuning
    /// chooses (see [`Campaign::find_episode`] for any episode by id).
    pub fn episodes(&self) -> Vec<Episode> {
        self.jobs(None)
    }

    /// The judging episodes at every setting the tuning may choose (each blender at each
    /// value of its sweep): the ids a judging row can have, whichever setting was chosen.
    pub fn judging_candidates(&self) -> Vec<Episode> {
        let Some(eq) = &self.equal_safety else {
            return Vec::new();
        };
        let mut every = Vec::new();
        for (blend, values) in [
            (BlendMode::Variance, &eq.sigma_multipliers),
            (BlendMode::Constant, &eq.sigma_multipliers),
            (BlendMode::Distance, &eq.gains),
        ] {
            every.extend(values.iter().map(|&p| (blend, p)));
        }
        self.jobs(Some(&every))
    }

    /// The episode with this id (a `metrics.csv` row's `episode`), in any set: judging rows
    /// are found at every setting the tuning may have chosen, so no tuning runs. `None`: not
    /// an episode of this campaign.
    pub fn find_episode(&self, id: &str) -> Option<Episode> {
        let id = id.trim().to_ascii_lowercase();
        self.episodes()
            .into_iter()
            .chain(self.judging_candidates())
            .find(|e| e.id == id)
    }

    /// Two episodes of the campaign with one id (a scene, user or value listed twice, or two
    /// scenes of one name), if any: `(id, what the first is, what the second is)`.
    pub fn duplicate_id(&self) -> Option<(String, String, String)> {
        let mut seen: BTreeMap<String, String> = BTreeMap::new();
        for e in self.episodes().into_iter().chain(self.judging_candidates()) {
            let what = e.describe();
            if let Some(first) = seen.insert(e.id.clone(), what.clone()) {
                return Some((e.id, first, what));
            }
        }
        None
    }

    /// Runs one episode as the campaign runs it (its row labelled with its id and set),
    /// calling `observe` after every tick; also returns its per-tick log.
    pub fn run_episode(
        &self,
        e: &Episode,
        observe: &mut dyn FnMut(&crate::sim::Sim),
    ) -> (EpisodeMetrics, super::episode::Trace, RunLog) {
        let (mut m, trace, log) = run_episode_logged(&e.spec, &self.params, observe);
        e.label(&mut m);
        (m, trace, log)
    }

    /// The main matrix's start-0 episodes of one blender (for image sequences).
    pub fn first_episodes(&self, blend: BlendMode) -> Vec<Episode> {
        let mut jobs = self.jobs(None);
        jobs.retain(|j| j.set == Set::Main && j.keep_trace && j.spec.blend == blend);
        jobs
    }

    /// Number of episodes the campaign will run (judging included).
    pub fn episode_count(&self) -> usize {
        let judge = self.equal_safety.as_ref().map_or(0, |eq| {
            3 * STRESS_USERS.len() * eq.judge_starts * self.scenes.len()
        });
        self.jobs(None).len() + judge
    }

    fn run_jobs(&self, jobs: Vec<Episode>, progress: &(dyn Fn() + Sync)) -> Vec<JobResult> {
        jobs.into_par_iter()
            .map(|j| {
                let (mut m, trace) = run_episode(&j.spec, &self.params);
                j.label(&mut m);
                progress();
                let trace = if j.keep_trace {
                    trace
                } else {
                    Default::default()
                };
                (j.set, j.keep_trace, m, trace)
            })
            .collect()
    }

    /// Runs everything; `progress` is called after each episode (from worker threads).
    pub fn run(&self, progress: &(dyn Fn() + Sync)) -> CampaignResult {
        let t0 = std::time::Instant::now();
        let mut results = self.run_jobs(self.jobs(None), progress);
        let chosen = self.choose(&results);
        if self.equal_safety.is_some() {
            results.extend(self.run_jobs(self.jobs(Some(&chosen)), progress));
        }
        let mut out = self.result_of(results, chosen);
        out.wall_seconds = t0.elapsed().as_secs_f64();
        out
    }

    /// The settings the tuning chooses per blender (variance, constant, distance) from the
    /// first pass's results; empty without the equal-safety comparison.
    fn choose(&self, results: &[JobResult]) -> Vec<(BlendMode, f32)> {
        let mut chosen = Vec::new();
        if self.equal_safety.is_none() {
            return chosen;
        }
        for blend in [
            BlendMode::Variance,
            BlendMode::Constant,
            BlendMode::Distance,
        ] {
            let rows = results.iter().filter_map(|(set, _, m, _)| match set {
                Set::Tune(b, p) if *b == blend => Some((*p, m)),
                _ => None,
            });
            if let Some(p) = choose_setting(rows) {
                chosen.push((blend, p));
            }
        }
        chosen
    }

    /// The campaign's result from its episodes' results, in the order they were listed
    /// (wall time zero: the caller sets it).
    fn result_of(&self, results: Vec<JobResult>, chosen: Vec<(BlendMode, f32)>) -> CampaignResult {
        let mut out = CampaignResult {
            main: Vec::new(),
            studies: Vec::new(),
            chosen,
            main_guard: self.main_guard,
            traces: Vec::new(),
            wall_seconds: 0.0,
            episodes: results.len(),
            sweep: self.sweep.as_ref().map(|s| {
                let values = s.values.iter().map(|v| (v.param, v.text.clone())).collect();
                (s.path.clone(), values)
            }),
        };
        for (set, keep, m, trace) in results {
            if set == Set::Main {
                if keep {
                    out.traces
                        .push((m.scene.clone(), m.blend.clone(), m.user.clone(), trace));
                }
                out.main.push(m);
            } else {
                out.studies.push(Row { set, metrics: m });
            }
        }
        out
    }

    /// Every episode a shard may run (see [`super::shard`]): the first pass, then judging at
    /// every setting the tuning may choose (the choice needs every tuning row, which no one
    /// shard has; the merge keeps the judging rows of the chosen settings).
    pub fn shardable_episodes(&self) -> Vec<Episode> {
        let mut all = self.episodes();
        all.extend(self.judging_candidates());
        all
    }

    /// Shard `index` (1-based) of `count`: every `count`-th episode of
    /// [`Campaign::shardable_episodes`] from position `index − 1`, so the shards are
    /// disjoint, together hold every episode, and each mixes every set (similar costs).
    pub fn shard(&self, index: usize, count: usize) -> Vec<Episode> {
        let count = count.max(1);
        self.shardable_episodes()
            .into_iter()
            .enumerate()
            .filter(|(i, _)| i % count + 1 == index)
            .map(|(_, e)| e)
            .collect()
    }

    /// Runs `jobs` in parallel as the campaign runs them: each row labelled with its id and
    /// set, with its trace where the campaign keeps one (the main matrix's start 0).
    pub fn run_episodes(
        &self,
        jobs: Vec<Episode>,
        progress: &(dyn Fn() + Sync),
    ) -> Vec<(EpisodeMetrics, Option<super::episode::Trace>)> {
        self.run_jobs(jobs, progress)
            .into_iter()
            .map(|(_, keep, m, trace)| (m, keep.then_some(trace)))
            .collect()
    }

    /// The campaign's result from rows run elsewhere (the shards' `metrics.csv`), by episode
    /// id, with the traces of the episodes that keep one: the same result [`Campaign::run`]
    /// gives, the same rows in the same order (judging at the settings the tuning rows
    /// choose; rows of the other candidate settings are not used). `Err(episode)`: the
    /// episode (its id and what it is) has no row. Wall time zero: the caller sets it.
    pub fn assemble(
        &self,
        rows: &BTreeMap<String, (EpisodeMetrics, Option<super::episode::Trace>)>,
    ) -> Result<CampaignResult, String> {
        let take = |jobs: Vec<Episode>| -> Result<Vec<JobResult>, String> {
            jobs.into_iter()
                .map(|j| {
                    let (m, trace) = rows
                        .get(&j.id)
                        .ok_or_else(|| format!("{} ({})", j.id, j.describe()))?;
                    let trace = match (j.keep_trace, trace) {
                        (true, Some(t)) => t.clone(),
                        (true, None) => {
                            return Err(format!("{} ({}): its trace", j.id, j.describe()));
                        }
                        (false, _) => Default::default(),
                    };
                    Ok((j.set, j.keep_trace, m.clone(), trace))
                })
                .collect()
        };
        let mut results = take(self.jobs(None))?;
        let chosen = self.choose(&results);
        if self.equal_safety.is_some() {
            results.extend(take(self.jobs(Some(&chosen)))?);
        }
        Ok(self.result_of(results, chosen))
    }
}

/// One episode's result as [`Campaign::run`] collects it: its set, whether its trace is
/// kept, its row, its trace (empty unless kept).
type JobResult = (Set, bool, EpisodeMetrics, super::episode::Trace);

#[cfg(test)]
mod tests {
    use super::*;

    fn row(collisions: usize, authority: f32) -> EpisodeMetrics {
        EpisodeMetrics {
            collisions_assisted: collisions,
            authority: Some(authority),
            ..EpisodeMetrics::empty()
        }
    }

    #[test]
    fn the_rule_prefers_safe_settings_then_authority() {
        let rows = [
            (1.0, row(0, 0.2)),
            (2.0, row(0, 0.5)),
            (3.0, row(1, 0.9)),
            (3.0, row(0, 0.9)),
        ];
        assert_eq!(choose_setting(rows.iter().map(|(p, m)| (*p, m))), Some(2.0));
        let unsafe_rows = [(1.0, row(2, 0.2)), (2.0, row(1, 0.1)), (3.0, row(1, 0.4))];
        assert_eq!(
            choose_setting(unsafe_rows.iter().map(|(p, m)| (*p, m))),
            Some(3.0)
        );
        assert_eq!(choose_setting(std::iter::empty()), None);
    }
}
