//! The campaign: the episode matrix, the sweeps and the learning curve, run in parallel.

use std::sync::Arc;

use rayon::prelude::*;

use super::episode::{EpisodeMetrics, EpisodeParams, EpisodeSpec, run_episode, start_poses_for};
use crate::blend::{BlendMode, BlendParams};
use crate::chair::ChairParams;
use crate::input::UserSpec;
use crate::learning::VarianceModel;
use crate::scene::Scene;
use crate::sim::AssistConfig;

/// The stress-test users of the sweeps and the learning curve (paper Fig. 5: a hard turn
/// during the approach, the entry or the exit).
pub const STRESS_USERS: [&str; 6] = [
    "hard-left@approach",
    "hard-right@approach",
    "hard-left@entry",
    "hard-right@entry",
    "hard-left@exit",
    "hard-right@exit",
];

/// What to run.
#[derive(Clone)]
pub struct Campaign {
    /// The scenes.
    pub scenes: Vec<Arc<Scene>>,
    /// The blenders of the main matrix.
    pub blends: Vec<BlendMode>,
    /// The users of the main matrix.
    pub users: Vec<UserSpec>,
    /// Start poses per scene in the main matrix.
    pub starts: usize,
    /// The campaign's seed (start poses and episode seeds derive from it).
    pub seed: u64,
    /// The variance blender's model.
    pub model: Arc<VarianceModel>,
    /// The base assistance configuration (blend mode is set per episode).
    pub assist: AssistConfig,
    /// Episode limits and metric definitions.
    pub params: EpisodeParams,
    /// Distance-blender gains to sweep under stress.
    pub gain_sweep: Vec<f32>,
    /// σ multipliers to sweep under stress (the paper: 1, 2, 3).
    pub sigma_sweep: Vec<f32>,
    /// Models trained on 1, 2, 4, 6 demonstrations per scene: (n, model).
    pub learning_curve: Vec<(usize, Arc<VarianceModel>)>,
    /// Starts per configuration in the sweeps and the learning curve.
    pub sweep_starts: usize,
    /// The chair every episode drives (and its start poses are chosen for).
    pub chair: ChairParams,
}

/// Everything a campaign measured.
pub struct CampaignResult {
    /// The main matrix's rows.
    pub main: Vec<EpisodeMetrics>,
    /// (gain, row) for the distance blender under stress.
    pub gain_sweep: Vec<(f32, EpisodeMetrics)>,
    /// (multiplier, row) for the variance blender under stress.
    pub sigma_sweep: Vec<(f32, EpisodeMetrics)>,
    /// (demos per scene, row) for the variance blender under stress.
    pub learning_curve: Vec<(usize, EpisodeMetrics)>,
    /// The paper's blenders alone (safety guard off) under stress.
    pub unguarded: Vec<EpisodeMetrics>,
    /// Traces for the Fig. 5-style plots: (scene, blend, user, trace) of start 0.
    pub traces: Vec<(String, String, String, super::episode::Trace)>,
    /// Wall-clock time of the whole campaign, s.
    pub wall_seconds: f64,
    /// Episodes run.
    pub episodes: usize,
}

/// One job of the campaign.
struct Job {
    spec: EpisodeSpec,
    tag: Tag,
    keep_trace: bool,
}

#[derive(Clone, Copy)]
enum Tag {
    Main,
    Gain(f32),
    Sigma(f32),
    Curve(usize),
    Unguarded,
}

impl Campaign {
    fn jobs(&self) -> Vec<Job> {
        let mut jobs = Vec::new();
        let stress: Vec<UserSpec> = STRESS_USERS
            .iter()
            .map(|u| UserSpec::parse(u, Some(Some(0.0)), None, None).expect("known users"))
            .collect();
        for (si, scene) in self.scenes.iter().enumerate() {
            let starts = start_poses_for(
                scene,
                &self.chair,
                self.starts.max(self.sweep_starts),
                self.seed.wrapping_add(si as u64),
            );
            let seed_of = |k: usize, ui: usize| {
                self.seed
                    .wrapping_mul(1_000_003)
                    .wrapping_add((si * 10_000 + ui * 100 + k) as u64)
            };
            let base =
                |blend: BlendMode, user: &UserSpec, k: usize, ui: usize, assist: AssistConfig| {
                    EpisodeSpec {
                        scene: scene.clone(),
                        start_index: k,
                        start: starts[k],
                        blend,
                        user: user.clone(),
                        seed: seed_of(k, ui),
                        assist,
                        chair: self.chair,
                    }
                };
            for &blend in &self.blends {
                for (ui, user) in self.users.iter().enumerate() {
                    for k in 0..self.starts {
                        jobs.push(Job {
                            spec: base(blend, user, k, ui, self.assist.clone()),
                            tag: Tag::Main,
                            keep_trace: k == 0,
                        });
                    }
                }
            }
            for (ui, user) in stress.iter().enumerate() {
                for k in 0..self.sweep_starts {
                    // The sweeps measure the paper's blenders alone: the safety guard is off.
                    let bare = AssistConfig {
                        guard: false,
                        ..self.assist.clone()
                    };
                    for blend in [BlendMode::Variance, BlendMode::Distance] {
                        jobs.push(Job {
                            spec: base(blend, user, k, ui, bare.clone()),
                            tag: Tag::Unguarded,
                            keep_trace: false,
                        });
                    }
                    for &g in &self.gain_sweep {
                        let assist = AssistConfig {
                            blend: BlendParams {
                                distance_gain: g,
                                ..self.assist.blend
                            },
                            ..bare.clone()
                        };
                        jobs.push(Job {
                            spec: base(BlendMode::Distance, user, k, ui, assist),
                            tag: Tag::Gain(g),
                            keep_trace: false,
                        });
                    }
                    for &s in &self.sigma_sweep {
                        let assist = AssistConfig {
                            blend: BlendParams {
                                sigma_multiplier: s,
                                ..self.assist.blend
                            },
                            ..bare.clone()
                        };
                        jobs.push(Job {
                            spec: base(BlendMode::Variance, user, k, ui, assist),
                            tag: Tag::Sigma(s),
                            keep_trace: false,
                        });
                    }
                    for (n, model) in &self.learning_curve {
                        let assist = AssistConfig {
                            model: Some(model.clone()),
                            ..bare.clone()
                        };
                        jobs.push(Job {
                            spec: base(BlendMode::Variance, user, k, ui, assist),
                            tag: Tag::Curve(*n),
                            keep_trace: false,
                        });
                    }
                }
            }
        }
        jobs
    }

    /// The main matrix's start-0 episodes of one blender (for image sequences).
    pub fn first_episodes(&self, blend: BlendMode) -> Vec<EpisodeSpec> {
        let mut jobs = self.jobs();
        jobs.retain(|j| matches!(j.tag, Tag::Main) && j.keep_trace && j.spec.blend == blend);
        jobs.into_iter()
            .map(|mut j| {
                if j.spec.blend == BlendMode::Variance && j.spec.assist.model.is_none() {
                    j.spec.assist.model = Some(self.model.clone());
                }
                j.spec
            })
            .collect()
    }

    /// Number of episodes the campaign will run.
    pub fn episode_count(&self) -> usize {
        self.jobs().len()
    }

    /// Runs everything; `progress` is called after each episode (from worker threads).
    pub fn run(&self, progress: &(dyn Fn() + Sync)) -> CampaignResult {
        let t0 = std::time::Instant::now();
        let mut jobs = self.jobs();
        for j in &mut jobs {
            if j.spec.blend == BlendMode::Variance && j.spec.assist.model.is_none() {
                j.spec.assist.model = Some(self.model.clone());
            }
        }
        let results: Vec<(
            Tag,
            bool,
            EpisodeSpec,
            EpisodeMetrics,
            super::episode::Trace,
        )> = jobs
            .into_par_iter()
            .map(|j| {
                let (m, trace) = run_episode(&j.spec, &self.params);
                progress();
                (
                    j.tag,
                    j.keep_trace,
                    j.spec,
                    m,
                    if j.keep_trace {
                        trace
                    } else {
                        Default::default()
                    },
                )
            })
            .collect();
        let episodes = results.len();
        let mut out = CampaignResult {
            main: Vec::new(),
            gain_sweep: Vec::new(),
            sigma_sweep: Vec::new(),
            learning_curve: Vec::new(),
            unguarded: Vec::new(),
            traces: Vec::new(),
            wall_seconds: 0.0,
            episodes,
        };
        for (tag, keep, spec, m, trace) in results {
            match tag {
                Tag::Main => {
                    if keep {
                        out.traces
                            .push((m.scene.clone(), m.blend.clone(), m.user.clone(), trace));
                    }
                    let _ = spec;
                    out.main.push(m);
                }
                Tag::Gain(g) => out.gain_sweep.push((g, m)),
                Tag::Sigma(s) => out.sigma_sweep.push((s, m)),
                Tag::Curve(n) => out.learning_curve.push((n, m)),
                Tag::Unguarded => out.unguarded.push(m),
            }
        }
        out.wall_seconds = t0.elapsed().as_secs_f64();
        out
    }
}
