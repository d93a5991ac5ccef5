//! The campaign's files: `metrics.csv` (one row per episode of every set) and `report.md`:
//! the rules the claims are judged by, stated first; then C1–C5, each with n, its 95 %
//! bootstrap interval and its verdict from unguarded runs; the equal-safety tuning and
//! judging; the learning curve; the per scene × blender × user tables. Each figure is linked
//! where the claim it shows is stated ([`FigureAt`]), its PNG shown and its SVG linked.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use super::campaign::{CampaignResult, STRESS_USERS, Set};
use super::episode::{EpisodeMetrics, Failure};
use super::stats::{Interval, diff_ci, mean_ci, proportion_ci};
use crate::blend::BlendMode;

/// Mean and standard deviation (population) of the finite values; `None` if there are none.
pub fn mean_std(v: impl IntoIterator<Item = f32>) -> Option<(f32, f32, usize)> {
    let v: Vec<f32> = v.into_iter().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    let n = v.len() as f32;
    let m = v.iter().sum::<f32>() / n;
    let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f32>() / n).sqrt();
    Some((m, s, v.len()))
}

fn fmt_ms(x: Option<(f32, f32, usize)>) -> String {
    match x {
        Some((m, s, _)) => format!("{m:.2} ± {s:.2}"),
        None => "–".into(),
    }
}

/// Writes `metrics.csv` atomically.
pub fn write_metrics(path: &Path, rows: &[EpisodeMetrics]) -> std::io::Result<()> {
    crate::error::write_atomically(path, &metrics_csv(rows)?)
}

/// `rows` as `metrics.csv` holds them: the header line, then one line per row (what
/// `evaluate --only ID` prints, byte for byte).
pub fn metrics_csv(rows: &[EpisodeMetrics]) -> std::io::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(std::io::Error::other)?;
    }
    w.into_inner()
        .map_err(|e| std::io::Error::other(e.to_string()))
}

/// Every row of a campaign: the main matrix, then the other sets (the `set` column tells
/// them apart).
pub fn all_rows(r: &CampaignResult) -> Vec<EpisodeMetrics> {
    r.main
        .iter()
        .cloned()
        .chain(r.studies.iter().map(|row| row.metrics.clone()))
        .collect()
}

/// Whether a user is one of the stress tests.
pub fn is_stress(user: &str) -> bool {
    STRESS_USERS.contains(&user) || user.starts_with("hard-")
}

fn param_name(b: BlendMode) -> &'static str {
    if b == BlendMode::Distance {
        "gain"
    } else {
        "σ multiplier"
    }
}

/// Seed of the report's bootstrap intervals (fixed: the same results give the same report).
pub const REPORT_SEED: u64 = 0x00B0_0757;

/// The users whose extra "authority" is tremor or inattention passed through: reported
/// apart, never pooled into a verdict.
pub const IMPAIRED_USERS: [&str; 2] = ["tremor", "inattentive"];

fn is_impaired(user: &str) -> bool {
    IMPAIRED_USERS.iter().any(|u| user.starts_with(u))
}

/// At 6 demonstrations per scene (the paper's amount), the share of learning-curve episodes
/// that must reach the goal without collision for C5 to hold.
pub const C5_MIN_SUCCESS: f64 = 0.9;

/// The demonstrations per scene C5 is judged at (paper Sec. IV-C: 6 per door configuration).
pub const C5_PER_SCENE: usize = 6;

/// A verdict with the numbers behind it.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// `Some(true)`: holds; `Some(false)`: does not hold; `None`: no data.
    pub holds: Option<bool>,
    /// The decisive interval (a rate, a mean or a difference), if any.
    pub interval: Option<Interval>,
}

/// The report's claims, as numbers (also used by tests). Every verdict is from runs with the
/// safety guard off.
#[derive(Debug, Clone, Default)]
pub struct Claims {
    /// C1: episodes of `variance` under stress (guard off), and those colliding while
    /// blending.
    pub c1_episodes: usize,
    pub c1_colliding: usize,
    /// C1: collisions while blending (starts of contact).
    pub c1_collisions: usize,
    /// C1 context: all collisions in those episodes, and episodes without a doorway.
    pub c1_collisions_total: usize,
    pub c1_no_doorway: usize,
    /// C1: the colliding-episode rate with its interval.
    pub c1_rate: Option<Interval>,
    /// The guarded product line: episodes and collisions while blending.
    pub product_episodes: usize,
    pub product_collisions: usize,
    /// C2 at equal safety (judging set): authority of variance − distance, and of variance −
    /// constant-σ.
    pub c2_diff: Option<Interval>,
    pub c2_vs_constant: Option<Interval>,
    /// C3: exit authority in wall_right away from the wall − toward it (C1 set).
    pub c3_diff: Option<Interval>,
    /// C4: approach authority distance − variance (judging set).
    pub c4_diff: Option<Interval>,
    /// C5: at [`C5_PER_SCENE`], episodes, colliding episodes and success rate.
    pub c5_episodes: usize,
    pub c5_colliding: usize,
    pub c5_success: Option<Interval>,
}

fn authority_of<'a>(
    rows: impl IntoIterator<Item = &'a EpisodeMetrics>,
    f: impl Fn(&EpisodeMetrics) -> Option<f32>,
) -> Vec<f64> {
    rows.into_iter()
        .filter_map(|m| f(m).map(f64::from))
        .collect()
}

/// The paper's claims measured in a campaign's results.
pub fn claims(r: &CampaignResult) -> Claims {
    let c1: Vec<&EpisodeMetrics> = r.rows(|s| *s == Set::C1).map(|row| &row.metrics).collect();
    let product: Vec<&EpisodeMetrics> = r
        .rows(|s| *s == Set::Product)
        .map(|row| &row.metrics)
        .collect();
    let judge = |blend: BlendMode| -> Vec<&EpisodeMetrics> {
        r.rows(move |s| matches!(s, Set::Judge(b, _) if *b == blend))
            .map(|row| &row.metrics)
            .collect()
    };
    let (jv, jd, jc) = (
        judge(BlendMode::Variance),
        judge(BlendMode::Distance),
        judge(BlendMode::Constant),
    );
    let wall_right = |user: &str| {
        authority_of(
            c1.iter()
                .copied()
                .filter(|m| m.scene == "wall_right" && m.user == user),
            |m| m.authority_exit,
        )
    };
    let curve: Vec<&EpisodeMetrics> = r
        .rows(|s| matches!(s, Set::Curve(n, _) if *n == C5_PER_SCENE))
        .map(|row| &row.metrics)
        .collect();
    let seed = REPORT_SEED;
    Claims {
        c1_episodes: c1.len(),
        c1_colliding: c1.iter().filter(|m| m.collisions_assisted > 0).count(),
        c1_collisions: c1.iter().map(|m| m.collisions_assisted).sum(),
        c1_collisions_total: c1.iter().map(|m| m.collisions).sum(),
        c1_no_doorway: c1.iter().filter(|m| !m.doorway_found).count(),
        c1_rate: proportion_ci(c1.iter().map(|m| m.collisions_assisted > 0), seed),
        product_episodes: product.len(),
        product_collisions: product.iter().map(|m| m.collisions_assisted).sum(),
        c2_diff: diff_ci(
            authority_of(jv.iter().copied(), |m| m.authority),
            authority_of(jd.iter().copied(), |m| m.authority),
            seed + 2,
        ),
        c2_vs_constant: diff_ci(
            authority_of(jv.iter().copied(), |m| m.authority),
            authority_of(jc.iter().copied(), |m| m.authority),
            seed + 3,
        ),
        c3_diff: diff_ci(
            wall_right("hard-left@exit"),
            wall_right("hard-right@exit"),
            seed + 4,
        ),
        c4_diff: diff_ci(
            authority_of(jd.iter().copied(), |m| m.authority_approach),
            authority_of(jv.iter().copied(), |m| m.authority_approach),
            seed + 5,
        ),
        c5_episodes: curve.len(),
        c5_colliding: curve.iter().filter(|m| m.collisions_assisted > 0).count(),
        c5_success: proportion_ci(curve.iter().map(|m| m.success), seed + 6),
    }
}

impl Claims {
    /// C1's verdict: no episode collides while blending.
    pub fn c1(&self) -> Verdict {
        Verdict {
            holds: (self.c1_episodes > 0).then_some(self.c1_colliding == 0),
            interval: self.c1_rate,
        }
    }

    /// C2's verdict: the interval of variance − distance authority lies above 0.
    pub fn c2(&self) -> Verdict {
        above_zero(self.c2_diff)
    }

    /// C3's verdict: the interval of away − toward exit authority lies above 0.
    pub fn c3(&self) -> Verdict {
        above_zero(self.c3_diff)
    }

    /// C4's verdict: the interval of distance − variance approach authority lies above 0.
    pub fn c4(&self) -> Verdict {
        above_zero(self.c4_diff)
    }

    /// C5's verdict: at [`C5_PER_SCENE`] no collision while blending and a success rate of
    /// at least [`C5_MIN_SUCCESS`].
    pub fn c5(&self) -> Verdict {
        Verdict {
            holds: self
                .c5_success
                .map(|s| self.c5_colliding == 0 && s.estimate >= C5_MIN_SUCCESS),
            interval: self.c5_success,
        }
    }
}

fn above_zero(i: Option<Interval>) -> Verdict {
    Verdict {
        holds: i.map(|i| i.above(0.0)),
        interval: i,
    }
}

fn verdict(v: &Verdict) -> &'static str {
    match v.holds {
        Some(true) => "**holds**",
        Some(false) => "**does not hold**",
        None => "**not measurable** (no data)",
    }
}

fn show(i: Option<Interval>) -> String {
    i.map_or("–".into(), |i| i.show(3))
}

fn colliding_line(episodes: usize, colliding: usize, rate: Option<Interval>) -> String {
    let mut s = format!("{colliding} of {episodes} episodes collided while blending");
    if let Some(r) = rate {
        let _ = write!(s, ", rate {}", r.show_percent());
        if colliding == 0 {
            let _ = write!(
                s,
                "; 95 % upper bound on the rate {:.1} % (rule of three)",
                100.0 * Interval::rule_of_three(episodes)
            );
        }
    }
    s
}

/// One group's summary line: episodes, colliding while blending, authority with interval.
fn group_line(ms: &[&EpisodeMetrics], seed: u64) -> String {
    let colliding = ms.iter().filter(|m| m.collisions_assisted > 0).count();
    format!(
        "{} episodes, {} colliding while blending, {} colliding in all, success {}, authority {}",
        ms.len(),
        colliding,
        ms.iter().filter(|m| m.collisions > 0).count(),
        proportion_ci(ms.iter().map(|m| m.success), seed)
            .map_or("–".into(), |i| i.show_percent()),
        show(mean_ci(
            authority_of(ms.iter().copied(), |m| m.authority),
            seed + 1
        )),
    )
}

/// Whole-episode safety over a set of rows (issue 13, item 5): every collision counts,
/// whoever drove.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WholeEpisode {
    pub episodes: usize,
    /// Episodes with at least one collision anywhere in them.
    pub colliding: usize,
    pub collisions: usize,
    /// Collisions while blending (assistance active), the paper's count.
    pub while_blending: usize,
    /// Collisions by driver.
    pub by_user: usize,
    pub by_planner: usize,
    pub by_blend: usize,
    pub successes: usize,
    /// Control ticks the collision monitor slowed / stopped the chair.
    pub monitor_slowed: u64,
    pub monitor_stopped: u64,
}

impl WholeEpisode {
    /// The counts over `rows` (rows that failed to run are left out).
    pub fn of<'a>(rows: impl IntoIterator<Item = &'a EpisodeMetrics>) -> Self {
        let mut w = Self::default();
        for m in rows.into_iter().filter(|m| m.error.is_empty()) {
            w.episodes += 1;
            w.colliding += usize::from(m.collisions > 0);
            w.collisions += m.collisions;
            w.while_blending += m.collisions_assisted;
            w.by_user += m.collisions_user;
            w.by_planner += m.collisions_planner;
            w.by_blend += m.collisions_blend;
            w.successes += usize::from(m.success);
            w.monitor_slowed += u64::from(m.monitor_slowed);
            w.monitor_stopped += u64::from(m.monitor_stopped);
        }
        w
    }

    /// One line: colliding episodes and collisions over whole episodes, with "while
    /// blending" and the drivers beside them.
    pub fn line(&self) -> String {
        format!(
            "{} of {} episodes collided ({} collisions over whole episodes: user {}, planner {}, blend {}; {} while blending); {} succeeded",
            self.colliding,
            self.episodes,
            self.collisions,
            self.by_user,
            self.by_planner,
            self.by_blend,
            self.while_blending,
            self.successes
        )
    }
}

/// The scene family of a generated scene's name (`corridor-2024-0003` → `corridor`); a
/// shipped scene is its own family.
pub fn scene_family(name: &str) -> &str {
    let mut parts = name.rsplitn(3, '-');
    match (parts.next(), parts.next(), parts.next()) {
        (Some(i), Some(seed), Some(family))
            if i.chars().all(|c| c.is_ascii_digit())
                && seed.chars().all(|c| c.is_ascii_digit()) =>
        {
            family
        }
        _ => name,
    }
}

/// The main matrix's outcomes per scene family and blender: episodes, successes,
/// whole-episode colliding episodes and collisions, and every failure by class.
fn failure_table(main: &[EpisodeMetrics]) -> String {
    const CLASSES: [Failure; 5] = [
        Failure::NoDoorway,
        Failure::NoPath,
        Failure::Stuck,
        Failure::Timeout,
        Failure::Collision,
    ];
    let mut groups: BTreeMap<(&str, &str), Vec<&EpisodeMetrics>> = BTreeMap::new();
    for m in main.iter().filter(|m| m.error.is_empty()) {
        groups
            .entry((scene_family(&m.scene), m.blend.as_str()))
            .or_default()
            .push(m);
    }
    let mut s = String::from(
        "| family | blend | n | success | colliding episodes | collisions | no doorway | no path | stuck | timeout | reached with a collision | monitor slowed / stopped (ticks) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for ((family, blend), ms) in &groups {
        let w = WholeEpisode::of(ms.iter().copied());
        let count = |f: Failure| ms.iter().filter(|m| m.failure == Some(f)).count();
        let _ = writeln!(
            s,
            "| {family} | {blend} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} / {} |",
            w.episodes,
            w.successes,
            w.colliding,
            w.collisions,
            count(CLASSES[0]),
            count(CLASSES[1]),
            count(CLASSES[2]),
            count(CLASSES[3]),
            count(CLASSES[4]),
            w.monitor_slowed,
            w.monitor_stopped,
        );
    }
    s
}

/// Where the report links a figure: beside the claim the figure shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FigureAt {
    /// The equal-safety comparison (C2): the frontier.
    EqualSafety,
    /// C3, the swing back to the planner at `wall_right`'s exit: Fig. 4 (σ narrow toward
    /// the wall) and that scene's Fig. 5 time series.
    C3,
    /// C4, approach authority: the other scenes' Fig. 5 time series.
    C4,
    /// C5, few demonstrations suffice: the learning curve.
    C5,
    /// After the claims and tables.
    End,
}

/// A figure of the report: its PNG (report-relative; the SVG beside it has the same name
/// with extension `svg`), its caption and where it is linked.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportFigure {
    /// The PNG, relative to the report.
    pub path: String,
    /// The caption.
    pub caption: String,
    /// Where it is linked.
    pub at: FigureAt,
}

impl ReportFigure {
    /// A figure at `at`.
    pub fn new(path: impl Into<String>, caption: impl Into<String>, at: FigureAt) -> Self {
        Self {
            path: path.into(),
            caption: caption.into(),
            at,
        }
    }

    /// The SVG beside the PNG, relative to the report.
    pub fn svg(&self) -> String {
        match self.path.strip_suffix(".png") {
            Some(stem) => format!("{stem}.svg"),
            None => format!("{}.svg", self.path),
        }
    }
}

/// Writes the figures linked at `at`, each on its own line after `prefix` (e.g. "  - ").
fn link_figures(s: &mut String, figures: &[ReportFigure], at: FigureAt, prefix: &str) {
    for f in figures.iter().filter(|f| f.at == at) {
        let _ = writeln!(
            s,
            "{prefix}![{}]({}) ([SVG]({}))",
            f.caption,
            f.path,
            f.svg()
        );
    }
}

/// Renders `report.md` without figures.
pub fn render(r: &CampaignResult, title: &str) -> String {
    render_with_figures(r, title, &[])
}

/// [`render`] with figures, each linked where its claim is stated.
pub fn render_with_figures(r: &CampaignResult, title: &str, figures: &[ReportFigure]) -> String {
    render_with_rerun(r, title, figures, DEFAULT_RERUN)
}

/// The command a failing episode is re-run with when the caller does not say
/// ([`render_with_rerun`]): right for a campaign run with the default flags.
pub const DEFAULT_RERUN: &str = "blendchair evaluate";

/// At most this many failing episodes are listed by id in the report (the rest are in
/// `metrics.csv`: its rows with `collisions_assisted` > 0 or an `error`).
pub const FAILING_LISTED: usize = 50;

/// Whether an episode counts as failing in the report's list: it failed to run, or it
/// collided while blending (what every safety verdict counts).
pub fn is_failing(m: &EpisodeMetrics) -> bool {
    !m.error.is_empty() || m.collisions_assisted > 0
}

/// [`render_with_figures`], naming the command that re-runs one of the campaign's episodes
/// (`rerun` followed by `--only ID`: the campaign's own command line).
pub fn render_with_rerun(
    r: &CampaignResult,
    title: &str,
    figures: &[ReportFigure],
    rerun: &str,
) -> String {
    let mut s = String::new();
    let c = claims(r);
    let _ = writeln!(s, "# {title}\n");
    let _ = writeln!(
        s,
        "{} episodes in {:.1} s of wall time ({:.2} s per episode per core on this machine).\n",
        r.episodes,
        r.wall_seconds,
        r.wall_seconds * rayon::current_num_threads() as f64 / r.episodes.max(1) as f64
    );
    let failed: Vec<&EpisodeMetrics> = r
        .main
        .iter()
        .chain(r.studies.iter().map(|row| &row.metrics))
        .filter(|m| !m.error.is_empty())
        .collect();
    if !failed.is_empty() {
        let _ = writeln!(
            s,
            "**{} episodes failed to run** (the campaign went on):\n",
            failed.len()
        );
        for m in failed.iter().take(20) {
            let _ = writeln!(
                s,
                "- `{}` {} / {} / {} / start {}: {}",
                m.episode, m.scene, m.blend, m.user, m.start, m.error
            );
        }
        let _ = writeln!(s);
    }
    let main_monitor = r.main.iter().any(|m| m.monitor);
    let _ = writeln!(
        s,
        "## Safety over whole episodes\n\nEvery collision counts, whoever drove (the user alone when assistance has no doorway, the planner, or the blend); \"while blending\" (the paper's count) is beside it.\n\n- Main matrix ({}, {}): {}.\n- All sets: {}.\n",
        if r.main_guard {
            "guard on"
        } else {
            "guard off"
        },
        if main_monitor {
            "collision monitor on"
        } else {
            "collision monitor off"
        },
        WholeEpisode::of(&r.main).line(),
        WholeEpisode::of(
            r.main
                .iter()
                .chain(r.studies.iter().map(|row| &row.metrics))
        )
        .line(),
    );
    let _ = writeln!(
        s,
        "### Outcomes and failures per scene family (main matrix)\n\n{}",
        failure_table(&r.main)
    );
    let _ = writeln!(
        s,
        "## How the claims are judged (stated before the numbers)\n"
    );
    let _ = writeln!(
        s,
        "- Every verdict comes from runs with the **safety guard off**: the paper's method alone. The guarded product is reported on its own line and is never a verdict.\n\
         - Intervals are 95 % percentile-bootstrap intervals over episodes ({} resamples, fixed seed). A count of zero also gets the rule-of-three upper bound 3/n.\n\
         - Authority is |ω_exec − ω_P| / |ω_H − ω_P| over control ticks where the user disagrees with the planner by more than 0.1 rad/s: 1 means the user's angular speed is executed, 0 the planner's.\n\
         - **C1** (the variance blender is safe under stress): holds if none of the C1 episodes — all six timed stress tests × every scene × every start × every seed — collides while blending.\n\
         - **Equal safety**: each blender's parameter (variance and constant-σ: the σ multiplier; distance: the gain) is chosen on *tuning* starts by one rule — the highest mean authority among settings with no episode colliding while blending (if every setting collided: the fewest colliding episodes) — and the comparison is made on *disjoint judging* starts and seeds.\n\
         - **C2** (variance gives more authority than distance): holds if the interval of the mean-authority difference variance − distance on the judging set lies above 0. Constant-σ is the ablation that asks whether learning matters: variance − constant-σ is reported beside it.\n\
         - **C3** (at the exit of `wall_right`, a hard right toward the wall swings control back to the planner): holds if the interval of the exit-authority difference (hard left, away) − (hard right, toward) on the C1 episodes of `wall_right` lies above 0.\n\
         - **C4** (in the approach, distance gives more authority than variance — the paper's stated limitation): holds if the interval of the approach-authority difference distance − variance on the judging set lies above 0.\n\
         - **C5** (relatively few demonstrations suffice): holds if models trained on {C5_PER_SCENE} demonstrations per scene (every subset) never collide while blending and reach the goal without collision in at least {:.0} % of the learning-curve episodes.\n\
         - Cooperative and stress users are judged; **tremor and inattentive users are reported apart** (for them more authority means more tremor or inattention passed through).\n",
        crate::eval::stats::BOOTSTRAP_RESAMPLES,
        100.0 * C5_MIN_SUCCESS
    );
    let _ = writeln!(s, "## The paper's claims, measured\n");
    let v1 = c.c1();
    let _ = writeln!(
        s,
        "- **C1** — `variance` (guard off) under the six stress tests: {} → {}. In all {} collisions ({} while blending) in those episodes; in {} of them the detector never found the doorway and the user drove alone.",
        colliding_line(c.c1_episodes, c.c1_colliding, c.c1_rate),
        verdict(&v1),
        c.c1_collisions_total,
        c.c1_collisions,
        c.c1_no_doorway
    );
    if c.product_episodes > 0 {
        let _ = writeln!(
            s,
            "  - *The guarded product* (safety guard on, same stress tests, not a verdict): {} collisions while blending in {} episodes.",
            c.product_collisions, c.product_episodes
        );
    }
    if !r.chosen.is_empty() {
        let chosen: Vec<String> = r
            .chosen
            .iter()
            .map(|(b, p)| format!("`{}` {} = {p}", b.name(), param_name(*b)))
            .collect();
        let _ = writeln!(
            s,
            "- **Equal safety** — settings chosen on the tuning starts: {}.",
            chosen.join(", ")
        );
        for blend in [
            BlendMode::Variance,
            BlendMode::Constant,
            BlendMode::Distance,
        ] {
            let ms: Vec<&EpisodeMetrics> = r
                .rows(|st| matches!(st, Set::Judge(b, _) if *b == blend))
                .map(|row| &row.metrics)
                .collect();
            if !ms.is_empty() {
                let _ = writeln!(
                    s,
                    "  - judging set, `{}`: {}.",
                    blend.name(),
                    group_line(&ms, REPORT_SEED + 10)
                );
            }
        }
    }
    let _ = writeln!(
        s,
        "- **C2** — authority variance − distance at equal safety (judging set, stress users): {} → {}. Variance − constant-σ: {}.",
        show(c.c2_diff),
        verdict(&c.c2()),
        show(c.c2_vs_constant)
    );
    link_figures(&mut s, figures, FigureAt::EqualSafety, "  - ");
    let main_tag = if r.main_guard {
        "guard on"
    } else {
        "guard off"
    };
    for (label, impaired) in [
        ("cooperative and stress users", false),
        ("tremor and inattentive users (reported apart)", true),
    ] {
        let mut parts = Vec::new();
        for blend in ["variance", "constant", "distance"] {
            let a = mean_ci(
                authority_of(
                    r.main.iter().filter(|m| {
                        m.blend == blend && is_impaired(&m.user) == impaired && m.error.is_empty()
                    }),
                    |m| m.authority,
                ),
                REPORT_SEED + 20,
            );
            if a.is_some() {
                parts.push(format!("`{blend}` {}", show(a)));
            }
        }
        if !parts.is_empty() {
            let _ = writeln!(
                s,
                "  - main matrix ({main_tag}), {label}: authority {}.",
                parts.join(", ")
            );
        }
    }
    let _ = writeln!(
        s,
        "- **C3** — exit authority in `wall_right`, away from the wall − toward it (C1 episodes): {} → {}.",
        show(c.c3_diff),
        verdict(&c.c3())
    );
    link_figures(&mut s, figures, FigureAt::C3, "  - ");
    let _ = writeln!(
        s,
        "- **C4** — approach authority distance − variance at equal safety (judging set): {} → {}.",
        show(c.c4_diff),
        verdict(&c.c4())
    );
    link_figures(&mut s, figures, FigureAt::C4, "  - ");
    let _ = writeln!(
        s,
        "- **C5** — at {C5_PER_SCENE} demonstrations per scene: {}, success {} → {}. The whole curve is in the table below.\n",
        colliding_line(c.c5_episodes, c.c5_colliding, None),
        c.c5_success.map_or("–".into(), |i| i.show_percent()),
        verdict(&c.c5())
    );
    link_figures(&mut s, figures, FigureAt::C5, "");
    if figures.iter().any(|f| f.at == FigureAt::C5) {
        let _ = writeln!(s);
    }
    let mut curve: BTreeMap<usize, (Vec<&EpisodeMetrics>, std::collections::BTreeSet<usize>)> =
        BTreeMap::new();
    for row in r.rows(|st| matches!(st, Set::Curve(..))) {
        if let Set::Curve(n, subset) = row.set {
            let e = curve.entry(n).or_default();
            e.0.push(&row.metrics);
            e.1.insert(subset);
        }
    }
    if !curve.is_empty() {
        let _ = writeln!(
            s,
            "### C5: the learning curve (variance blender, guard off)\n\n| demos per scene | subsets | episodes | colliding while blending | success | authority |\n|---|---|---|---|---|---|"
        );
        for (n, (ms, subsets)) in &curve {
            let _ = writeln!(
                s,
                "| {n} | {} | {} | {} | {} | {} |",
                subsets.len(),
                ms.len(),
                ms.iter().filter(|m| m.collisions_assisted > 0).count(),
                proportion_ci(ms.iter().map(|m| m.success), REPORT_SEED + 30)
                    .map_or("–".into(), |i| i.show_percent()),
                show(mean_ci(
                    authority_of(ms.iter().copied(), |m| m.authority),
                    REPORT_SEED + 31
                )),
            );
        }
        let _ = writeln!(s);
    }
    let mut tune: BTreeMap<(&'static str, u32), (f32, Vec<&EpisodeMetrics>)> = BTreeMap::new();
    for row in r.rows(|st| matches!(st, Set::Tune(..))) {
        if let Set::Tune(b, p) = row.set {
            tune.entry((b.name(), p.to_bits()))
                .or_insert((p, Vec::new()))
                .1
                .push(&row.metrics);
        }
    }
    if !tune.is_empty() {
        let _ = writeln!(
            s,
            "### Tuning set: authority against safety (guard off, stress users)\n\n| blender | parameter | episodes | colliding while blending | authority | min clearance (m) |\n|---|---|---|---|---|---|"
        );
        let mut keys: Vec<_> = tune.values().collect();
        keys.sort_by(|a, b| a.1[0].blend.cmp(&b.1[0].blend).then(a.0.total_cmp(&b.0)));
        for (p, ms) in keys {
            let blend = BlendMode::parse(&ms[0].blend).unwrap_or(BlendMode::Variance);
            let _ = writeln!(
                s,
                "| {} | {} = {p} | {} | {} | {} | {} |",
                ms[0].blend,
                param_name(blend),
                ms.len(),
                ms.iter().filter(|m| m.collisions_assisted > 0).count(),
                show(mean_ci(
                    authority_of(ms.iter().copied(), |m| m.authority),
                    REPORT_SEED + 40
                )),
                fmt_ms(mean_std(ms.iter().map(|m| m.min_clearance_m)))
            );
        }
        let _ = writeln!(s);
    }
    if let Some((path, values)) = &r.sweep {
        let _ = writeln!(
            s,
            "### Sweep: `{path}` over the main matrix ({})\n\nEvery main episode once per value (the same starts and seeds for every value).\n\n| blender | {path} | episodes | colliding while blending | success | authority | min clearance (m) |\n|---|---|---|---|---|---|---|",
            if r.main_guard {
                "safety guard on"
            } else {
                "safety guard off"
            }
        );
        let mut blends: Vec<String> = Vec::new();
        for row in r.rows(|st| matches!(st, Set::Sweep(_))) {
            if !blends.contains(&row.metrics.blend) {
                blends.push(row.metrics.blend.clone());
            }
        }
        for blend in &blends {
            for (p, text) in values {
                let ms: Vec<&EpisodeMetrics> = r
                    .rows(|st| matches!(st, Set::Sweep(v) if v.to_bits() == p.to_bits()))
                    .map(|row| &row.metrics)
                    .filter(|m| &m.blend == blend)
                    .collect();
                let _ = writeln!(
                    s,
                    "| {blend} | {text} | {} | {} | {} | {} | {} |",
                    ms.len(),
                    ms.iter().filter(|m| m.collisions_assisted > 0).count(),
                    proportion_ci(ms.iter().map(|m| m.success), REPORT_SEED + 50)
                        .map_or("–".into(), |i| i.show_percent()),
                    show(mean_ci(
                        authority_of(ms.iter().copied(), |m| m.authority),
                        REPORT_SEED + 51
                    )),
                    fmt_ms(mean_std(ms.iter().map(|m| m.min_clearance_m)))
                );
            }
        }
        let _ = writeln!(s);
    }
    link_figures(&mut s, figures, FigureAt::End, "");
    if figures.iter().any(|f| f.at == FigureAt::End) {
        let _ = writeln!(s);
    }
    write_failing(&mut s, r, rerun);
    let _ = writeln!(
        s,
        "## Per scene × blender × user (main matrix, {})\n\nMean ± std over start poses.\n\n| scene | blend | user | n | success | collisions | min clearance (m) | time (s) | mean β | authority | approach | entry | exit |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        if r.main_guard {
            "safety guard on"
        } else {
            "safety guard off: the paper's method"
        }
    );
    let mut groups: BTreeMap<(String, String, String), Vec<&EpisodeMetrics>> = BTreeMap::new();
    for m in &r.main {
        groups
            .entry((m.scene.clone(), m.blend.clone(), m.user.clone()))
            .or_default()
            .push(m);
    }
    for ((scene, blend, user), ms) in &groups {
        let ok: Vec<&&EpisodeMetrics> = ms.iter().filter(|m| m.error.is_empty()).collect();
        let _ = writeln!(
            s,
            "| {scene} | {blend} | {user} | {} | {}/{} | {} | {} | {} | {} | {} | {} | {} | {} |",
            ms.len(),
            ok.iter().filter(|m| m.success).count(),
            ms.len(),
            ok.iter().map(|m| m.collisions).sum::<usize>(),
            fmt_ms(mean_std(ok.iter().map(|m| m.min_clearance_m))),
            fmt_ms(mean_std(ok.iter().map(|m| m.time_s))),
            fmt_ms(mean_std(ok.iter().map(|m| m.mean_beta))),
            fmt_ms(mean_std(ok.iter().filter_map(|m| m.authority))),
            fmt_ms(mean_std(ok.iter().filter_map(|m| m.authority_approach))),
            fmt_ms(mean_std(ok.iter().filter_map(|m| m.authority_entry))),
            fmt_ms(mean_std(ok.iter().filter_map(|m| m.authority_exit))),
        );
    }
    s
}

/// The "Failing episodes" section: every failing episode ([`is_failing`]) by id, with the
/// command that re-runs it (up to [`FAILING_LISTED`]).
fn write_failing(s: &mut String, r: &CampaignResult, rerun: &str) {
    let failing: Vec<&EpisodeMetrics> = r
        .main
        .iter()
        .chain(r.studies.iter().map(|row| &row.metrics))
        .filter(|m| is_failing(m))
        .collect();
    let _ = writeln!(
        s,
        "## Failing episodes
"
    );
    if failing.is_empty() {
        let _ = writeln!(
            s,
            "None: no episode failed to run or collided while blending.\n"
        );
        return;
    }
    let _ = writeln!(
        s,
        "{} episodes failed to run or collided while blending. Each is re-run alone, printing its row of `metrics.csv`, by the command beside it (add `--log FILE` for its per-tick log, `--frames` for its images).\n",
        failing.len()
    );
    for m in failing.iter().take(FAILING_LISTED) {
        let param = m.param.map_or(String::new(), |p| format!(" {p}"));
        let why = if m.error.is_empty() {
            format!("{} collisions while blending", m.collisions_assisted)
        } else {
            format!("failed to run: {}", m.error)
        };
        let _ = writeln!(
            s,
            "- `{}` {}{param} / {} / {} / {} / start {}{}: {why} — `{rerun} --only {}`",
            m.episode,
            m.set,
            m.scene,
            m.blend,
            m.user,
            m.start,
            if m.guard { " (guard on)" } else { "" },
            m.episode
        );
    }
    if failing.len() > FAILING_LISTED {
        let _ = writeln!(
            s,
            "- … and {} more (in `metrics.csv`).",
            failing.len() - FAILING_LISTED
        );
    }
    let _ = writeln!(s);
}

/// The frontier plot's data from the tuning set: per blender (variance, constant-σ,
/// distance), the colliding-while-blending rate and mean authority of every setting.
pub fn frontier_series(r: &CampaignResult) -> Vec<super::plot::FrontierSeries> {
    let mut out = Vec::new();
    for (blend, color) in [
        (BlendMode::Variance, [30u8, 30, 30]),
        (BlendMode::Constant, [200, 90, 30]),
        (BlendMode::Distance, [30, 160, 70]),
    ] {
        let mut by: BTreeMap<u32, (f32, Vec<&EpisodeMetrics>)> = BTreeMap::new();
        for row in r.rows(|st| matches!(st, Set::Tune(b, _) if *b == blend)) {
            if let Set::Tune(_, p) = row.set {
                by.entry(p.to_bits())
                    .or_insert((p, Vec::new()))
                    .1
                    .push(&row.metrics);
            }
        }
        let points: Vec<(f32, f32, f32)> = by
            .values()
            .filter_map(|(p, ms)| {
                let rate = ms.iter().filter(|m| m.collisions_assisted > 0).count() as f32
                    / ms.len() as f32;
                let (a, _, _) = mean_std(ms.iter().filter_map(|m| m.authority))?;
                Some((rate, a, *p))
            })
            .collect();
        if !points.is_empty() {
            out.push(super::plot::FrontierSeries {
                name: blend.name().to_string(),
                color,
                points,
            });
        }
    }
    out
}

/// The learning curve's figure data: per number of demonstrations per scene, the success
/// share and mean authority with their intervals (the seeds of the report's table) and the
/// share colliding while blending. Empty when the curve was not run.
pub fn curve_points(r: &CampaignResult) -> Vec<super::plot::CurvePoint> {
    let mut curve: BTreeMap<usize, Vec<&EpisodeMetrics>> = BTreeMap::new();
    for row in r.rows(|st| matches!(st, Set::Curve(..))) {
        if let Set::Curve(n, _) = row.set {
            curve.entry(n).or_default().push(&row.metrics);
        }
    }
    let triple = |i: Interval| (i.estimate as f32, i.lo as f32, i.hi as f32);
    curve
        .into_iter()
        .map(|(demos, ms)| super::plot::CurvePoint {
            demos,
            success: proportion_ci(ms.iter().map(|m| m.success), REPORT_SEED + 30).map(triple),
            authority: mean_ci(
                authority_of(ms.iter().copied(), |m| m.authority),
                REPORT_SEED + 31,
            )
            .map(triple),
            colliding: ms.iter().filter(|m| m.collisions_assisted > 0).count() as f32
                / ms.len().max(1) as f32,
        })
        .collect()
}
