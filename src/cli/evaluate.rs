//! `blendchair evaluate`: the campaign, its metrics, its report; `--only ID` re-runs one of
//! its episodes and prints its row.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use blendchair::InputError;
use blendchair::blend::BlendMode;
use blendchair::eval::campaign::{C1Study, CurveModel, Episode, EqualSafety};
use blendchair::eval::report::{FigureAt, ReportFigure};
use blendchair::eval::shard::{self, ShardSpec};
use blendchair::eval::{Campaign, CampaignResult, EpisodeMetrics, EpisodeParams, manifest, report};
use blendchair::input::UserSpec;
use blendchair::learning::{Components, demo, gmm, train_form_from};
use blendchair::record::RunLog;
use blendchair::scene::Scene;

#[derive(clap::Args, Debug, Clone)]
#[command(args_conflicts_with_subcommands = true)]
pub struct EvaluateArgs {
    /// `evaluate diff A B`, `evaluate merge DIR…`; without a subcommand, run the campaign.
    #[command(subcommand)]
    pub command: Option<EvaluateCommand>,
    /// Scene files, or directories of them (every `*.ron` inside, sorted; default: the paper's four).
    #[arg(long, num_args = 1.., default_values = ["scenes/open_doorway.ron", "scenes/wall_left.ron", "scenes/wall_right.ron", "scenes/hallway.ron"])]
    pub scenes: Vec<PathBuf>,
    /// Blenders of the main matrix (default: all five).
    #[arg(long, num_args = 1.., default_values = ["variance", "constant", "distance", "user", "planner"])]
    pub blend: Vec<String>,
    /// User models (default: the stress tests, cooperative, tremor, inattentive).
    #[arg(long, num_args = 1.., default_values = ["hard-left@exit", "hard-right@exit", "cooperative", "tremor", "inattentive"])]
    pub users: Vec<String>,
    /// Start poses per scene in the main matrix.
    #[arg(long, default_value_t = 4)]
    pub starts: usize,
    /// Run the main matrix with the safety guard on (default: off, the paper's method; the
    /// claims are always judged guard-off).
    #[arg(long)]
    pub guard: bool,
    /// Run the main matrix with the collision monitor on (default: off, the paper's method;
    /// the claims are always judged without it, and the guarded product line always has it).
    #[arg(long)]
    pub monitor: bool,
    /// Start poses per scene × stress test in the tuning set of the equal-safety comparison
    /// (0: run the main matrix only — no C1, equal-safety or learning-curve studies).
    #[arg(long, default_value_t = 1)]
    pub sweep_starts: usize,
    /// Start poses per scene × stress test in the judging set (disjoint from the tuning
    /// starts and seeds).
    #[arg(long, default_value_t = 2)]
    pub judge_starts: usize,
    /// σ multipliers the tuning tries for the variance and constant-σ blenders (paper: 1, 2, 3).
    #[arg(long, num_args = 1.., default_values_t = [1.0f32, 2.0, 3.0])]
    pub sigma_multipliers: Vec<f32>,
    /// Gains the tuning tries for the distance blender.
    #[arg(long, num_args = 1.., default_values_t = [0.5f32, 1.0, 2.0, 4.0])]
    pub gains: Vec<f32>,
    /// C1: start poses per scene × stress test (the variance blender, guard off).
    #[arg(long, default_value_t = 8)]
    pub c1_starts: usize,
    /// C1: seeds per start.
    #[arg(long, default_value_t = 2)]
    pub c1_seeds: usize,
    /// Start poses per scene × stress test of the guarded product line (0: none).
    #[arg(long, default_value_t = 2)]
    pub product_starts: usize,
    /// Learning curve: demonstrations per scene of the subsets.
    #[arg(long, num_args = 1.., default_values_t = [1usize, 2, 3, 4, 6])]
    pub curve_per_scene: Vec<usize>,
    /// Learning curve: random subsets per size (at 6 per scene the subsets differ in EM's
    /// seed).
    #[arg(long, default_value_t = 5)]
    pub curve_subsets: usize,
    /// Learning curve: the stress users it runs.
    #[arg(long, num_args = 1.., default_values = ["hard-left@exit", "hard-right@exit"])]
    pub curve_users: Vec<String>,
    /// Learning curve: start poses per scene × user.
    #[arg(long, default_value_t = 1)]
    pub curve_starts: usize,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The variance blender's model.
    #[arg(long, default_value = "assets/model.json")]
    pub model: PathBuf,
    /// Read the model as this learning form instead of the file's own `form` (see `run`);
    /// the learning curve trains the same form.
    #[arg(long, value_name = "FORM")]
    pub sigma_form: Option<blendchair::learning::Form>,
    /// Demonstrations: the learning curve's subsets and the constant-σ blender's σ (their
    /// overall angular-speed spread).
    #[arg(long, default_value = "assets/demos")]
    pub demos: PathBuf,
    /// Where the doorway goal comes from: detector or truth.
    #[arg(long, default_value = "detector")]
    pub doorway: String,
    /// Output directory for metrics.csv and report.md.
    #[arg(long, default_value = "out/evaluation")]
    pub out: PathBuf,
    /// Longest episode, s (default: the configuration's `evaluation.timeout`, 40 s).
    #[arg(long)]
    pub timeout: Option<f32>,
    /// Also render image sequences (PNG, 5 frames per second of simulated time) of the first
    /// start of every scene × user with the variance blender, into OUT/frames/; with
    /// `--only ID`, of that episode, into OUT/frames/ID/.
    #[arg(long)]
    pub frames: bool,
    /// Re-run only the episode with this id (`metrics.csv`'s `episode` column; the other
    /// flags must be the campaign's) and print its row as `metrics.csv` has it (after the
    /// header line). Writes nothing else unless `--log` or `--frames` asks.
    #[arg(long, value_name = "ID")]
    pub only: Option<String>,
    /// With `--only`: write the episode's per-tick CSV log here (as `run --log` does).
    #[arg(long, value_name = "PATH", requires = "only")]
    pub log: Option<PathBuf>,
    /// Every episode's parameters; `--guard` and the sweeps' settings override its
    /// `assist` section where they apply.
    #[command(flatten)]
    pub config: super::ConfigArg,
    /// Sweep one parameter of the configuration over the main matrix:
    /// `PATH=V1,V2,…` (e.g. `assist.blend.sigma_multiplier=1,2,3`,
    /// `assist.planner.max_speed=0.5,0.8`, `assist.guard=false,true`); every main episode runs
    /// once per value (set `sweep`, the value in `param`), and the report tabulates them.
    #[arg(long, value_name = "PATH=V1,V2,…")]
    pub sweep: Option<String>,
    /// Run only the K-th of N disjoint slices of the campaign's episodes (1 ≤ K ≤ N; every
    /// N-th episode from the K-th) and write a partial result into `--out` (its rows,
    /// traces and `shard.json`); `evaluate merge` joins the N folders into the campaign's
    /// `metrics.csv` and `report.md`. The other flags must be the same in every shard.
    #[arg(long, value_name = "K/N", conflicts_with = "only")]
    pub shard: Option<String>,
}

/// What `evaluate` does besides running a campaign.
#[derive(clap::Subcommand, Debug, Clone)]
pub enum EvaluateCommand {
    /// Compare two finished evaluations: what differs in their manifests (configuration field
    /// by field, inputs by hash, program, commit, seed, command) beside the metric deltas.
    Diff {
        /// The first evaluation's folder.
        a: PathBuf,
        /// The second's.
        b: PathBuf,
    },
    /// Join the partial results of `evaluate --shard K/N` (all N folders, any order) into
    /// the campaign's `metrics.csv`, `report.md`, plots and manifest, as one unsharded run
    /// writes them. The campaign's flags are read from the shards (its inputs must still
    /// be where they were, unchanged).
    Merge {
        /// The shards' `--out` folders.
        #[arg(required = true, num_args = 1..)]
        shards: Vec<PathBuf>,
        /// Output directory for metrics.csv and report.md.
        #[arg(long)]
        out: PathBuf,
    },
}

/// Renders frames offscreen while episodes run: PNGs every [`FRAME_EVERY_TICKS`] ticks.
#[cfg(feature = "render")]
struct FrameWriter {
    renderer: blendchair::render::OffscreenRenderer,
    size: glam::UVec2,
}

/// Ticks between two frames (at 100 Hz: 5 frames per simulated second).
#[cfg(feature = "render")]
const FRAME_EVERY_TICKS: u64 = 20;

#[cfg(feature = "render")]
impl FrameWriter {
    fn new() -> anyhow::Result<Self> {
        let size = glam::UVec2::new(960, 540);
        Ok(Self {
            renderer: blendchair::render::OffscreenRenderer::new(size.x, size.y)?,
            size,
        })
    }

    /// Runs `episode` of `campaign`, writing its frames `NNNN.png` into `seq`; its row and
    /// log, and the number of frames.
    fn run(
        &mut self,
        campaign: &Campaign,
        episode: &Episode,
        seq: &std::path::Path,
    ) -> anyhow::Result<(EpisodeMetrics, RunLog, usize)> {
        use blendchair::render::{Camera, FrameInput};
        std::fs::create_dir_all(seq).with_context(|| format!("creating {}", seq.display()))?;
        let camera = Camera::fit_scene(&episode.spec.scene, self.size);
        let mut error = None;
        let mut n = 0usize;
        let (m, _, log) = campaign.run_episode(episode, &mut |sim| {
            if error.is_some() || sim.ticks() % FRAME_EVERY_TICKS != 0 {
                return;
            }
            let path = seq.join(format!("{n:04}.png"));
            let result = self
                .renderer
                .render(&camera, &FrameInput::from_sim(sim))
                .map_err(anyhow::Error::from)
                .and_then(|img| img.write_png(&path).map_err(anyhow::Error::from));
            match result {
                Ok(()) => n += 1,
                Err(e) => error = Some(e.context(format!("rendering {}", path.display()))),
            }
        });
        match error {
            Some(e) => Err(e),
            None => Ok((m, log, n)),
        }
    }
}

/// Without the `render` feature there is no offscreen renderer (`main` refuses `--frames`
/// before the campaign runs; this is the same refusal for any other caller).
#[cfg(not(feature = "render"))]
enum FrameWriter {}

#[cfg(not(feature = "render"))]
impl FrameWriter {
    fn new() -> anyhow::Result<Self> {
        Err(super::MissingFeature {
            what: "evaluate --frames",
            feature: "render",
        }
        .into())
    }

    fn run(
        &mut self,
        _campaign: &Campaign,
        _episode: &Episode,
        _seq: &std::path::Path,
    ) -> anyhow::Result<(EpisodeMetrics, RunLog, usize)> {
        match *self {}
    }
}

/// Re-runs the variance blender's first episodes, rendering frames offscreen.
fn write_frames(campaign: &Campaign, dir: &std::path::Path) -> anyhow::Result<usize> {
    let mut frames = FrameWriter::new()?;
    let mut count = 0;
    for episode in campaign.first_episodes(BlendMode::Variance) {
        let seq = dir.join(format!(
            "{}_{}",
            episode.spec.scene.name(),
            episode.spec.user.name().replace('@', "_")
        ));
        count += frames.run(campaign, &episode, &seq)?.2;
    }
    Ok(count)
}

/// The campaign the flags describe (scenes, models and values checked; the learning curve's
/// models trained).
fn campaign(args: &EvaluateArgs) -> anyhow::Result<Campaign> {
    campaign_trained(args, true)
}

/// [`campaign`]; with `train` false the learning curve's models are not trained (the main
/// model stands in): for a caller that runs none of its episodes (`evaluate merge`).
fn campaign_trained(args: &EvaluateArgs, train: bool) -> anyhow::Result<Campaign> {
    let scenes = blendchair::scene::expand_paths(&args.scenes)?
        .iter()
        .map(|p| Scene::load(p).map(Arc::new))
        .collect::<Result<Vec<_>, _>>()?;
    let blends = args
        .blend
        .iter()
        .map(|b| BlendMode::parse(b).map_err(|m| InputError::value("--blend", m)))
        .collect::<Result<Vec<_>, _>>()?;
    let users = args
        .users
        .iter()
        .map(|u| UserSpec::parse(u, Some(Some(0.0)), None, None))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(t) = args.timeout {
        blendchair::sim::check_sim_seconds("--timeout", t)?;
    }
    if args.starts == 0 {
        return Err(InputError::value("--starts", "must be at least 1").into());
    }
    let params = Arc::new(args.config.load()?);
    // The model is checked before any episode runs.
    let mut assist =
        crate::cli::run::assist_config("variance", &args.model, &args.doorway, args.sigma_form)?;
    params.assist.apply(&mut assist);
    let model = assist.model.clone().expect("variance has a model");
    let demos = demo::load_demo_dir(&args.demos)?;
    crate::cli::run::set_constant_sigma(&mut assist, &demos);
    for (name, values) in [
        ("--sigma-multipliers", &args.sigma_multipliers),
        ("--gains", &args.gains),
    ] {
        if let Some(v) = values.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            return Err(
                InputError::value(name, format!("must be positive and finite, got {v}")).into(),
            );
        }
    }
    let studies = args.sweep_starts > 0;
    let learning_curve = if !studies {
        Vec::new()
    } else if train {
        learning_curve(
            &demos,
            model.form(),
            &args.curve_per_scene,
            args.curve_subsets,
            args.seed,
        )?
    } else {
        // The merge runs no learning-curve episode: the main model stands in for each
        // subset's (an episode's id, seed and start do not depend on its model).
        let mut stand_ins = Vec::new();
        for &per_scene in &args.curve_per_scene {
            if per_scene == 0 {
                return Err(
                    InputError::value("--curve-per-scene", "sizes must be at least 1").into(),
                );
            }
            stand_ins.extend((0..args.curve_subsets).map(|subset| CurveModel {
                per_scene,
                subset,
                model: model.clone(),
            }));
        }
        stand_ins
    };
    for u in &args.curve_users {
        UserSpec::parse(u, Some(Some(0.0)), None, None)?;
    }
    let campaign = Campaign {
        scenes,
        blends,
        users,
        starts: args.starts,
        main_guard: args.guard,
        main_monitor: args.monitor,
        seed: args.seed,
        model,
        assist,
        params: EpisodeParams {
            timeout: args.timeout.unwrap_or(params.evaluation.timeout),
            ..params.evaluation
        },
        c1: studies.then_some(C1Study {
            starts: args.c1_starts,
            seeds: args.c1_seeds.max(1),
            product_starts: args.product_starts,
        }),
        equal_safety: studies.then(|| EqualSafety {
            sigma_multipliers: args.sigma_multipliers.clone(),
            gains: args.gains.clone(),
            tune_starts: args.sweep_starts,
            judge_starts: args.judge_starts,
        }),
        learning_curve,
        curve_users: args.curve_users.clone(),
        curve_starts: args.curve_starts,
        config: params.clone(),
        sweep: None,
    };
    let mut campaign = campaign;
    if let Some(spec) = &args.sweep {
        let bad = |m: String| InputError::value("--sweep", m);
        let (path, values) = spec.split_once('=').ok_or_else(|| {
            bad(format!(
                "expected PATH=V1,V2,… (e.g. assist.blend.sigma_multiplier=1,2,3), got `{spec}`"
            ))
        })?;
        let values: Vec<String> = values.split(',').map(str::to_string).collect();
        let sweep = campaign
            .sweep_of(path.trim(), &values)
            .map_err(|(what, m)| bad(format!("{what}: {m}")))?;
        campaign.sweep = Some(sweep);
    }
    if let Some((id, first, second)) = campaign.duplicate_id() {
        return Err(InputError::value(
            "--scenes/--users/--blend",
            format!(
                "two episodes would share the id {id} ({first}; {second}): a scene name, user, blender or value is listed twice; episodes are named by scene name, so two scenes need two names"
            ),
        )
        .into());
    }
    Ok(campaign)
}

/// `--only ID`: runs that one episode, prints its `metrics.csv` row (header, then the row),
/// writes its log and frames if asked; an id not in the campaign is bad input (exit 2).
fn run_only(args: &EvaluateArgs, campaign: &Campaign, id: &str) -> anyhow::Result<()> {
    let Some(episode) = campaign.find_episode(id) else {
        return Err(InputError::value(
            "--only",
            format!(
                "no episode `{id}` in this campaign: an id is the `episode` column of a metrics.csv row, and the other flags (--scenes, --users, --blend, --starts, --seed, the study sizes and values) must be those of the campaign that wrote it"
            ),
        )
        .into());
    };
    eprintln!("episode {}: {}", episode.id, episode.describe());
    let (row, log) = if args.frames {
        let seq = args.out.join("frames").join(&episode.id);
        let (row, log, n) = FrameWriter::new()?.run(campaign, &episode, &seq)?;
        eprintln!("frames: {n} in {}", seq.display());
        (row, log)
    } else {
        let (row, _, log) = campaign.run_episode(&episode, &mut |_| {});
        (row, log)
    };
    if let Some(path) = &args.log {
        log.write_csv(path)
            .with_context(|| format!("writing the log {}", path.display()))?;
        eprintln!("log: {}", path.display());
    }
    let csv = report::metrics_csv(std::slice::from_ref(&row)).context("formatting the row")?;
    use std::io::Write as _;
    std::io::stdout()
        .write_all(&csv)
        .context("printing the row")?;
    Ok(())
}

/// The campaign's own command line (`argv`, the program first), as the report's re-run
/// commands start.
fn rerun_command(argv: &[String]) -> String {
    std::iter::once("blendchair".to_string())
        .chain(argv.iter().skip(1).map(|a| shell_quote(a)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// `a` as a POSIX shell word (quoted when it holds anything but plain characters).
fn shell_quote(a: &str) -> String {
    let plain = !a.is_empty()
        && a.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./@=,:+".contains(c));
    if plain {
        a.to_string()
    } else {
        format!("'{}'", a.replace('\'', "'\\''"))
    }
}

pub fn run(args: &EvaluateArgs) -> anyhow::Result<()> {
    match &args.command {
        Some(EvaluateCommand::Diff { a, b }) => {
            let d = blendchair::eval::diff::diff_results(a, b)?;
            print!("{}", d.render(a, b));
            return Ok(());
        }
        Some(EvaluateCommand::Merge { shards, out }) => return merge(shards, out),
        None => {}
    }
    // A bad `--shard` is refused before the learning curve trains.
    let shard = args.shard.as_deref().map(ShardSpec::parse).transpose()?;
    let campaign = campaign(args)?;
    if let Some(id) = &args.only {
        return run_only(args, &campaign, id);
    }
    // The folder is checked and marked unfinished before the first episode: from here until
    // the manifest (a shard's `shard.json`) is written last, a reader sees no finished run
    // in it.
    prepare_out(&args.out)?;
    if let Some(spec) = shard {
        return run_shard(args, &campaign, spec);
    }
    manifest::mark_incomplete(&args.out)
        .with_context(|| format!("removing the old manifest in {}", args.out.display()))?;
    let bar = progress_bar(campaign.episode_count());
    let result = campaign.run(&|| bar.inc(1));
    bar.finish_and_clear();
    let argv: Vec<String> = std::env::args().collect();
    write_outputs(args, &campaign, &result, &rerun_command(&argv))
}

fn progress_bar(n: usize) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(n as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} episodes, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// Checks that `out` is a folder or does not exist yet, and makes it.
fn prepare_out(out: &Path) -> anyhow::Result<()> {
    if out.exists() && !out.is_dir() {
        return Err(InputError::new(out, "the output must be a folder (or not exist yet)").into());
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    Ok(())
}

/// The campaign's fingerprint: what a shard must share with the others to merge with them
/// (every flag but `--out` and `--shard`, the effective configuration, the input files'
/// hashes, the program and commit, every episode id).
fn fingerprint(args: &EvaluateArgs, campaign: &Campaign) -> anyhow::Result<String> {
    use blendchair::eval::identity::StableHash;
    let mut flags = args.clone();
    flags.out = PathBuf::new();
    flags.shard = None;
    flags.command = None;
    let p = provenance(args, campaign)?;
    let mut h = StableHash::new("campaign")
        .str(&p.program)
        .str(p.git_commit.as_deref().unwrap_or(""))
        .str(&format!("{flags:?}"))
        .str(&serde_json::to_string(&p.config).context("the configuration as JSON")?)
        .str(p.config_file.as_ref().map_or("", |f| f.sha256.as_str()));
    for f in &p.inputs {
        h = h.str(&f.role).str(&f.path.to_string_lossy()).str(&f.sha256);
    }
    for e in campaign.shardable_episodes() {
        h = h.str(&e.id);
    }
    Ok(format!("{:016x}", h.finish()))
}

/// `--shard K/N`: runs the shard's episodes, writes its partial result.
fn run_shard(args: &EvaluateArgs, campaign: &Campaign, spec: ShardSpec) -> anyhow::Result<()> {
    shard::mark_incomplete(&args.out)
        .with_context(|| format!("removing the old shard.json in {}", args.out.display()))?;
    manifest::mark_incomplete(&args.out)
        .with_context(|| format!("removing the old manifest in {}", args.out.display()))?;
    let campaign_id = fingerprint(args, campaign)?;
    let jobs = campaign.shard(spec.index, spec.count);
    let ids: Vec<String> = jobs.iter().map(|e| e.id.clone()).collect();
    let bar = progress_bar(jobs.len());
    let t0 = std::time::Instant::now();
    let rows = campaign.run_episodes(jobs, &|| bar.inc(1));
    bar.finish_and_clear();
    let wall_seconds = t0.elapsed().as_secs_f64();
    let info = shard::ShardInfo {
        format: shard::SHARD_FORMAT,
        shard: spec.index,
        of: spec.count,
        campaign: campaign_id,
        command: std::env::args().collect(),
        wall_seconds,
        ids,
    };
    shard::write_partial(&args.out, &info, &rows)
        .with_context(|| format!("writing the shard's files in {}", args.out.display()))?;
    println!(
        "shard {spec}: {} of {} episodes in {wall_seconds:.1} s; partial result in {} (join the {} shards with `blendchair evaluate merge DIR… --out DIR`)",
        rows.len(),
        campaign.shardable_episodes().len(),
        args.out.display(),
        spec.count
    );
    Ok(())
}

/// `evaluate merge DIR… --out OUT`: checks the shards, rebuilds the campaign from the first
/// one's flags, assembles its result and writes it as an unsharded run does.
fn merge(dirs: &[PathBuf], out: &Path) -> anyhow::Result<()> {
    let infos = dirs
        .iter()
        .map(|d| shard::read_info(d).map(|i| (d.clone(), i)))
        .collect::<Result<Vec<_>, _>>()?;
    let shards = shard::check_set(infos)?;
    let (first_dir, first) = &shards[0];
    let first_file = first_dir.join(shard::SHARD_FILE);
    if let Ok(o) = out.canonicalize() {
        for (d, _) in &shards {
            if d.canonicalize().is_ok_and(|d| d == o) {
                return Err(InputError::value(
                    "--out",
                    format!(
                        "{} is one of the shards: merge into another folder",
                        out.display()
                    ),
                )
                .into());
            }
        }
    }
    let Some(at) = first.command.iter().position(|a| a == "evaluate") else {
        return Err(InputError::new(&first_file, "its command is not an `evaluate`").into());
    };
    #[derive(clap::Parser)]
    struct Flags {
        #[command(flatten)]
        args: EvaluateArgs,
    }
    let argv =
        std::iter::once("evaluate".to_string()).chain(first.command[at + 1..].iter().cloned());
    let mut args = <Flags as clap::Parser>::try_parse_from(argv)
        .map_err(|e| {
            InputError::new(
                &first_file,
                format!("its command's flags do not parse: {e}"),
            )
        })?
        .args;
    args.out = out.to_path_buf();
    args.shard = None;
    let campaign = campaign_trained(&args, false)
        .with_context(|| format!("rebuilding the campaign of {}", first_file.display()))?;
    if fingerprint(&args, &campaign)? != first.campaign {
        return Err(InputError::new(
            &first_file,
            "the campaign its flags describe now differs from the one the shards ran (a scene, the model, a demonstration, the configuration file or the program changed since): re-run the shards",
        )
        .into());
    }
    let result = shard::merge(&campaign, &shards)?;
    prepare_out(out)?;
    manifest::mark_incomplete(out)
        .with_context(|| format!("removing the old manifest in {}", out.display()))?;
    write_outputs(
        &args,
        &campaign,
        &result,
        &rerun_command(&unsharded_command(&first.command, out)),
    )
}

/// A shard's command line as the unsharded run's: without `--shard`, with `--out` (if
/// given) set to `out`.
fn unsharded_command(command: &[String], out: &Path) -> Vec<String> {
    let mut argv = Vec::with_capacity(command.len());
    let mut it = command.iter();
    while let Some(a) = it.next() {
        if a == "--shard" {
            it.next();
        } else if a.starts_with("--shard=") {
        } else if a == "--out" {
            argv.push(a.clone());
            it.next();
            argv.push(out.display().to_string());
        } else if a.starts_with("--out=") {
            argv.push(format!("--out={}", out.display()));
        } else {
            argv.push(a.clone());
        }
    }
    argv
}

/// The provenance of the campaign's result: the parameters as the main matrix ran them
/// (the constant σ from the demonstrations), every input file with its hash.
fn provenance(
    args: &EvaluateArgs,
    campaign: &Campaign,
) -> anyhow::Result<blendchair::config::provenance::Provenance> {
    let mut effective = (*campaign.config).clone();
    effective.assist = blendchair::config::AssistParams::of(&campaign.assist);
    let mut provenance = blendchair::config::provenance::Provenance::now(
        Some(&effective),
        args.config.config.as_deref(),
        Some(args.seed),
    )?;
    for scene in &campaign.scenes {
        provenance.input("scene", &scene.path)?;
    }
    provenance.input("model", &args.model)?;
    for d in &demo::load_demo_dir(&args.demos)? {
        provenance.input("demonstration", &d.path)?;
        provenance.input("demonstration sidecar", &d.path.with_extension("json"))?;
    }
    Ok(provenance)
}

/// Writes a campaign's result into `args.out` (metrics, plots, Fig. 4, report, frames if
/// asked, the manifest last); `rerun` starts the report's re-run commands.
fn write_outputs(
    args: &EvaluateArgs,
    campaign: &Campaign,
    result: &CampaignResult,
    rerun: &str,
) -> anyhow::Result<()> {
    let mut written = Vec::new();
    let metrics = args.out.join("metrics.csv");
    report::write_metrics(&metrics, &report::all_rows(result))
        .with_context(|| format!("writing {}", metrics.display()))?;
    written.push(metrics.clone());
    let plots = args.out.join("plots");
    std::fs::create_dir_all(&plots).with_context(|| format!("creating {}", plots.display()))?;
    let mut n_plots = 0usize;
    let mut figures = Vec::new();
    let rel = |f: &std::path::Path| f.strip_prefix(&args.out).unwrap_or(f).display().to_string();
    for (scene, blend, user, trace) in &result.traces {
        if blend != "variance" || trace.t.is_empty() {
            continue;
        }
        let distance = result
            .traces
            .iter()
            .find(|(s, b, u, _)| s == scene && b == "distance" && u == user)
            .map(|x| &x.3);
        let file = plots.join(format!("{scene}_{}.png", user.replace('@', "_")));
        let who = user.replace('@', " at ");
        let files = blendchair::eval::plot::fig5(
            &file,
            &format!("Fig. 5: {scene}, {who} (variance blender; distance blender for comparison)"),
            trace,
            distance,
        )
        .with_context(|| format!("writing {}", file.display()))?;
        figures.push(ReportFigure::new(
            rel(&file),
            format!("Fig. 5, {scene}, {who}: user and executed ω and β over time, phases shaded"),
            if scene == "wall_right" {
                FigureAt::C3
            } else {
                FigureAt::C4
            },
        ));
        written.extend(files);
        n_plots += 1;
    }
    let series = report::frontier_series(result);
    if !series.is_empty() {
        let file = plots.join("frontier.png");
        let files = blendchair::eval::plot::frontier(
            &file,
            "Equal safety: authority against collisions (tuning set, guard off)",
            &series,
        )
        .with_context(|| format!("writing {}", file.display()))?;
        written.extend(files);
        figures.push(ReportFigure::new(
            rel(&file),
            "Authority against the share of episodes colliding while blending, per setting (tuning set)",
            FigureAt::EqualSafety,
        ));
        n_plots += 1;
    }
    let curve = report::curve_points(result);
    if !curve.is_empty() {
        let file = plots.join("learning_curve.png");
        let files = blendchair::eval::plot::learning_curve(
            &file,
            "C5: the learning curve (variance blender, guard off)",
            &curve,
        )
        .with_context(|| format!("writing {}", file.display()))?;
        written.extend(files);
        figures.push(ReportFigure::new(
            rel(&file),
            "The learning curve: success, authority and colliding share against demonstrations per scene",
            FigureAt::C5,
        ));
        n_plots += 1;
    }
    // Fig. 4 for every scene with a doorway: what the variance blender's model allows where.
    for scene in &campaign.scenes {
        if scene.truth.is_none() {
            continue;
        }
        let dir = args.out.join("fig4").join(scene.name());
        let sigma = |x: [f32; 4]| campaign.model.sigma(x);
        let config = blendchair::eval::fig4::Fig4Config::for_model(
            &args.model,
            campaign.assist.blend.sigma_multiplier,
            args.seed,
        );
        let out = blendchair::eval::fig4::write_fig4(&sigma, scene, &config, &dir)
            .with_context(|| format!("drawing Fig. 4 for {}", scene.name()))?;
        for f in &out.files {
            written.push(f.clone());
        }
        for f in out
            .files
            .iter()
            .filter(|f| f.extension().is_some_and(|e| e == "png"))
        {
            let what = if f.ends_with(blendchair::eval::fig4::WEDGES_FILE) {
                "σ wedges along the planner's path"
            } else {
                "σ_l and σ_r over (d_l, d_r)"
            };
            figures.push(ReportFigure::new(
                rel(f),
                format!("Fig. 4, {}: {what}", scene.name()),
                if scene.name() == "wall_right" {
                    FigureAt::C3
                } else {
                    FigureAt::End
                },
            ));
            n_plots += 1;
        }
    }
    let text = report::render_with_rerun(result, "blendchair evaluation", &figures, rerun);
    let report_path = args.out.join("report.md");
    blendchair::error::write_atomically(&report_path, text.as_bytes())
        .with_context(|| format!("writing {}", report_path.display()))?;
    written.push(report_path.clone());
    if args.frames {
        let dir = args.out.join("frames");
        let n = write_frames(campaign, &dir)?;
        for seq in std::fs::read_dir(&dir)?.flatten() {
            if seq.path().is_dir() {
                for f in std::fs::read_dir(seq.path())?.flatten() {
                    written.push(f.path());
                }
            }
        }
        println!("frames: {n} in {}", dir.display());
    }
    written.sort();
    let mut provenance = provenance(args, campaign)?;
    provenance.wall_seconds = result.wall_seconds;
    manifest::write(
        &args.out,
        std::env::args().collect(),
        result.episodes,
        result.wall_seconds,
        &written,
        Some(provenance),
    )
    .with_context(|| format!("writing the manifest in {}", args.out.display()))?;
    let c = report::claims(result);
    println!(
        "{} episodes in {:.1} s; main matrix: {}",
        result.episodes,
        result.wall_seconds,
        report::WholeEpisode::of(&result.main).line()
    );
    println!(
        "C1 (guard off): {} of {} episodes of `variance` under stress collided while blending",
        c.c1_colliding, c.c1_episodes
    );
    println!(
        "report: {}\nmetrics: {}\nplots: {n_plots} in {}",
        report_path.display(),
        metrics.display(),
        plots.display()
    );
    Ok(())
}

/// The learning curve's models: for each size n, `subsets` random subsets of n
/// demonstrations per scene (drawn by seed; at the full size they differ in EM's seed only),
/// each fitted with K = 3 in the shipped model's learning form. Trained in parallel.
fn learning_curve(
    demos: &[demo::Demo],
    form: blendchair::learning::Form,
    sizes: &[usize],
    subsets: usize,
    seed: u64,
) -> anyhow::Result<Vec<CurveModel>> {
    use rand::SeedableRng;
    use rand::seq::SliceRandom;
    use rayon::prelude::*;
    let mut by_scene = std::collections::BTreeMap::<String, Vec<&demo::Demo>>::new();
    for d in demos {
        by_scene.entry(d.meta.scene.clone()).or_default().push(d);
    }
    let jobs: Vec<(usize, usize)> = sizes
        .iter()
        .flat_map(|&n| (0..subsets).map(move |k| (n, k)))
        .collect();
    jobs.into_par_iter()
        .map(|(n, k)| {
            if n == 0 {
                return Err(
                    InputError::value("--curve-per-scene", "sizes must be at least 1").into(),
                );
            }
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(
                seed ^ ((n as u64) << 40) ^ ((k as u64) << 20) ^ 0xC5,
            );
            let mut subset = Vec::new();
            for list in by_scene.values() {
                let mut list = list.clone();
                list.shuffle(&mut rng);
                subset.extend(list.into_iter().take(n).cloned());
            }
            let trained = train_form_from(
                &subset,
                form,
                Components::Fixed(3),
                &gmm::EmParams {
                    seed: seed.wrapping_add(k as u64),
                    ..gmm::EmParams::default()
                },
            )
            .with_context(|| {
                format!(
                    "training the learning-curve model on {n} demonstrations per scene (subset {k})"
                )
            })?;
            Ok(CurveModel {
                per_scene: n,
                subset: k,
                model: Arc::new(trained.variance),
            })
        })
        .collect()
}
