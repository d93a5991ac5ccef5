//! The campaign's files: `metrics.csv` (one row per episode) and `report.md` (tables per
//! scene × blender × user with spreads over starts, the claims C1–C5, the sweeps).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use super::campaign::{CampaignResult, STRESS_USERS};
use super::episode::EpisodeMetrics;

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
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(std::io::Error::other)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| std::io::Error::other(e.to_string()))?;
    crate::error::write_atomically(path, &bytes)
}

fn is_stress(user: &str) -> bool {
    STRESS_USERS.contains(&user) || user.starts_with("hard-")
}

/// The report's claims, as numbers (also used by tests).
#[derive(Debug, Clone, Default)]
pub struct Claims {
    /// C1: collisions of `variance` under stress while it was blending, and episodes.
    pub c1_collisions: usize,
    pub c1_episodes: usize,
    /// C1 context: all collisions in those episodes (also while no doorway was found), and
    /// episodes where the detector never found the doorway.
    pub c1_collisions_total: usize,
    pub c1_no_doorway: usize,
    /// C2: authority (overall, exit) of variance and distance, over all users that disagree.
    pub c2_variance: Option<(f32, f32, usize)>,
    pub c2_distance: Option<(f32, f32, usize)>,
    pub c2_variance_exit: Option<(f32, f32, usize)>,
    pub c2_distance_exit: Option<(f32, f32, usize)>,
    /// C3: exit authority of variance in wall_right, hard right (toward the wall) vs hard left.
    pub c3_toward_wall: Option<(f32, f32, usize)>,
    pub c3_away: Option<(f32, f32, usize)>,
    /// C4: approach authority of distance vs variance.
    pub c4_distance: Option<(f32, f32, usize)>,
    pub c4_variance: Option<(f32, f32, usize)>,
}

/// The paper's claims measured in a campaign's results.
pub fn claims(r: &CampaignResult) -> Claims {
    let rows = &r.main;
    let sel = |blend: &str, f: &dyn Fn(&EpisodeMetrics) -> Option<f32>| {
        mean_std(
            rows.iter()
                .filter(|m| m.blend == blend && m.error.is_empty())
                .filter_map(f),
        )
    };
    let var_stress: Vec<&EpisodeMetrics> = rows
        .iter()
        .filter(|m| m.blend == "variance" && is_stress(&m.user))
        .collect();
    let wall_right = |user: &str| {
        mean_std(
            rows.iter()
                .filter(|m| m.blend == "variance" && m.scene == "wall_right" && m.user == user)
                .filter_map(|m| m.authority_exit),
        )
    };
    Claims {
        c1_collisions: var_stress.iter().map(|m| m.collisions_assisted).sum(),
        c1_episodes: var_stress.len(),
        c1_collisions_total: var_stress.iter().map(|m| m.collisions).sum(),
        c1_no_doorway: var_stress.iter().filter(|m| !m.doorway_found).count(),
        c2_variance: sel("variance", &|m| m.authority),
        c2_distance: sel("distance", &|m| m.authority),
        c2_variance_exit: sel("variance", &|m| m.authority_exit),
        c2_distance_exit: sel("distance", &|m| m.authority_exit),
        c3_toward_wall: wall_right("hard-right@exit"),
        c3_away: wall_right("hard-left@exit"),
        c4_distance: sel("distance", &|m| m.authority_approach),
        c4_variance: sel("variance", &|m| m.authority_approach),
    }
}

fn verdict(holds: Option<bool>) -> &'static str {
    match holds {
        Some(true) => "**holds**",
        Some(false) => "**does not hold**",
        None => "**not measurable** (no data)",
    }
}

/// Renders `report.md`.
pub fn render(r: &CampaignResult, title: &str) -> String {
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
    let failed: Vec<&EpisodeMetrics> = r.main.iter().filter(|m| !m.error.is_empty()).collect();
    if !failed.is_empty() {
        let _ = writeln!(
            s,
            "**{} episodes failed to run** (the campaign went on):\n",
            failed.len()
        );
        for m in failed.iter().take(20) {
            let _ = writeln!(
                s,
                "- {} / {} / {} / start {}: {}",
                m.scene, m.blend, m.user, m.start, m.error
            );
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "## The paper's claims, measured\n");
    let _ = writeln!(
        s,
        "Values are mean ± standard deviation over episodes (n in brackets). Authority is |ω_exec − ω_P| / |ω_H − ω_P| over control ticks where the user disagrees with the planner by more than 0.1 rad/s: 1 means the user's angular speed is executed, 0 the planner's.\n"
    );
    let n = |x: Option<(f32, f32, usize)>| x.map(|v| v.2).unwrap_or(0);
    let _ = writeln!(
        s,
        "- **C1** — under stress (hard-left, hard-right), `variance` never collides: {} collisions while blending in {} episodes → {} (with the safety guard, as shipped). In all, {} collisions in those episodes; in {} of them the detector never found the doorway and the user drove alone.",
        c.c1_collisions,
        c.c1_episodes,
        verdict((c.c1_episodes > 0).then_some(c.c1_collisions == 0)),
        c.c1_collisions_total,
        c.c1_no_doorway
    );
    for blend in ["variance", "distance"] {
        let ms: Vec<&EpisodeMetrics> = r.unguarded.iter().filter(|m| m.blend == blend).collect();
        if !ms.is_empty() {
            let coll = ms.iter().map(|m| m.collisions_assisted).sum::<usize>();
            let eps = ms.iter().filter(|m| m.collisions_assisted > 0).count();
            let _ = writeln!(
                s,
                "  - without the guard (the paper's method alone), `{blend}` under the six timed stress tests: {coll} collisions, {eps} of {} episodes colliding, authority {}.",
                ms.len(),
                fmt_ms(mean_std(ms.iter().filter_map(|m| m.authority)))
            );
        }
    }
    let gt = |a: Option<(f32, f32, usize)>, b: Option<(f32, f32, usize)>| {
        a.zip(b).map(|(a, b)| a.0 > b.0)
    };
    let _ = writeln!(
        s,
        "- **C2** — `variance` gives more authority than `distance`: overall {} [{}] vs {} [{}] → {}; at the exit {} [{}] vs {} [{}] → {}.",
        fmt_ms(c.c2_variance),
        n(c.c2_variance),
        fmt_ms(c.c2_distance),
        n(c.c2_distance),
        verdict(gt(c.c2_variance, c.c2_distance)),
        fmt_ms(c.c2_variance_exit),
        n(c.c2_variance_exit),
        fmt_ms(c.c2_distance_exit),
        n(c.c2_distance_exit),
        verdict(gt(c.c2_variance_exit, c.c2_distance_exit))
    );
    let _ = writeln!(
        s,
        "- **C3** — at the exit of `wall_right`, a hard right toward the wall swings control back to the planner: exit authority toward the wall {} [{}] vs away from it {} [{}] → {}.",
        fmt_ms(c.c3_toward_wall),
        n(c.c3_toward_wall),
        fmt_ms(c.c3_away),
        n(c.c3_away),
        verdict(gt(c.c3_away, c.c3_toward_wall))
    );
    let _ = writeln!(
        s,
        "- **C4** — in the approach, `distance` gives more authority than `variance` (the paper's reported limitation): {} [{}] vs {} [{}] → {}.",
        fmt_ms(c.c4_distance),
        n(c.c4_distance),
        fmt_ms(c.c4_variance),
        n(c.c4_variance),
        verdict(gt(c.c4_distance, c.c4_variance))
    );
    // C5: learning curve.
    let _ = writeln!(
        s,
        "- **C5** — learning curve (variance blender, stress users): see the table below.\n"
    );
    let curve: BTreeMap<usize, Vec<&EpisodeMetrics>> =
        r.learning_curve
            .iter()
            .fold(BTreeMap::new(), |mut acc, (k, m)| {
                acc.entry(*k).or_insert_with(Vec::new).push(m);
                acc
            });
    if !curve.is_empty() {
        let _ = writeln!(
            s,
            "| demos per scene | episodes | collisions | success | authority | min clearance (m) |\n|---|---|---|---|---|---|"
        );
        for (k, ms) in &curve {
            let _ = writeln!(
                s,
                "| {k} | {} | {} | {:.0}% | {} | {} |",
                ms.len(),
                ms.iter().map(|m| m.collisions_assisted).sum::<usize>(),
                100.0 * ms.iter().filter(|m| m.success).count() as f32 / ms.len() as f32,
                fmt_ms(mean_std(ms.iter().filter_map(|m| m.authority))),
                fmt_ms(mean_std(ms.iter().map(|m| m.min_clearance_m)))
            );
        }
        let _ = writeln!(s);
    }
    for (name, sweep, unit) in [
        (
            "Distance blender: gain sweep under stress",
            &r.gain_sweep,
            "gain",
        ),
        (
            "Variance blender: σ multiplier sweep under stress (paper: σ, 2σ, 3σ)",
            &r.sigma_sweep,
            "k",
        ),
    ] {
        if sweep.is_empty() {
            continue;
        }
        let mut by: BTreeMap<String, Vec<&EpisodeMetrics>> = BTreeMap::new();
        for (g, m) in sweep {
            by.entry(format!("{g:08.3}")).or_default().push(m);
        }
        let _ = writeln!(
            s,
            "## {name}\n\nAuthority against collisions (while blending), with the safety guard off: compare the blenders at equal safety.\n\n| {unit} | episodes | collisions | colliding episodes | authority | min clearance (m) |\n|---|---|---|---|---|---|"
        );
        for (g, ms) in &by {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                g.trim_start_matches('0'),
                ms.len(),
                ms.iter().map(|m| m.collisions_assisted).sum::<usize>(),
                ms.iter().filter(|m| m.collisions_assisted > 0).count(),
                fmt_ms(mean_std(ms.iter().filter_map(|m| m.authority))),
                fmt_ms(mean_std(ms.iter().map(|m| m.min_clearance_m)))
            );
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(
        s,
        "## Per scene × blender × user\n\nMean ± std over start poses.\n\n| scene | blend | user | n | success | collisions | min clearance (m) | time (s) | mean β | authority | approach | entry | exit |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|"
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
