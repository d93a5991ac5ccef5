//! Leave-one-scene-out cross-validation of the learning forms (`blendchair cv`).
//!
//! **Folds.** One fold per scene of the demonstrations (`meta.scene`): the forms are fitted
//! to the demonstrations of every other scene and scored on the held-out scene's. A form
//! that has only learned the scenes it saw, or the sign of ω, scores badly on a scene it
//! did not see.
//!
//! **Score.** The mean, over the held-out samples, of the conditional predictive log-density
//! of the signed angular speed, ln p(ω | d_l, d_f, d_r, v_x), in nats per sample (higher is
//! better). This is the one quantity every form predicts, whatever its representation:
//!
//! - a signed form: its conditional mixture Σ_k h_k N(ω; m_k, s_k²) (both signed readings
//!   share it: they differ only in how σ is read from the same mixture);
//! - a split form: the Gaussian its reading hands to the blender, N(ξ̂, Σ̂) with Σ̂ from
//!   Eq. 7 (paper) or the law of total variance, projected onto ω = ω_l − ω_r
//!   ([`crate::learning::gmr::Gmr::omega_log_density`] explains why the projection, and not
//!   the 2-D density on the degenerate planes, is the honest score);
//! - the **constant-σ baseline**: ω ~ N(mean, std²) of the training samples' ω;
//! - diagnostics (not candidates): the split GMMs' full conditional mixtures, projected the
//!   same way — what the split fit knows, before a reading reduces it to one Gaussian.
//!
//! **K.** Each form is scored with K = [`CvParams::fixed_k`] (the paper's 3), with every K
//! of [`CvParams::more_ks`] (so that the number of components is chosen like everything
//! else, by held-out likelihood), and with K chosen by BIC on the training folds over
//! [`CvParams::bic`], BIC computed in the form's own space (6-D or 5-D).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::ops::RangeInclusive;

use rayon::prelude::*;

use super::demo::{self, Demo};
use super::form::{FitSpace, Form, Representation, SpreadScale};
use super::gmm::{self, EmParams};
use super::gmr::{CovarianceMode, Gmr};
use super::signed::{self, SignedMixture};
use super::spread;
use super::variance::VarianceModel;
use super::{AUTO_COMPONENTS, LearningError, form_em_params};

/// The fixed K that `blendchair cv` scores besides the paper's 3: enough components to tile
/// the inputs where the spread changes (within one component the conditional variance is
/// constant), up to the top of [`AUTO_COMPONENTS`].
pub const CV_MORE_KS: [usize; 4] = [4, 5, 6, 8];

/// What [`cross_validate`] compares.
#[derive(Debug, Clone, PartialEq)]
pub struct CvParams {
    /// EM settings (the components are set per fit; the floors per form).
    pub em: EmParams,
    /// The fixed K of the "K = 3" candidates (the paper's).
    pub fixed_k: usize,
    /// Further fixed K scored for every form (each its own candidate row), after
    /// [`fixed_k`](Self::fixed_k). Default [`CV_MORE_KS`].
    pub more_ks: Vec<usize>,
    /// Whether to add the "K by BIC" candidates, and the range BIC chooses from.
    pub bic: Option<RangeInclusive<usize>>,
    /// The forms to score. Default: all of them.
    pub forms: Vec<Form>,
    /// Whether to add the diagnostic rows (the split GMMs' full conditional mixtures).
    pub diagnostics: bool,
    /// The spread forms' pooling half-width along the path, m. Default
    /// [`SPREAD_WINDOW_M`](super::spread::SPREAD_WINDOW_M).
    pub spread_window_m: f64,
}

impl Default for CvParams {
    fn default() -> Self {
        Self {
            em: EmParams::default(),
            fixed_k: 3,
            more_ks: CV_MORE_KS.to_vec(),
            bic: Some(AUTO_COMPONENTS),
            forms: Form::ALL.to_vec(),
            diagnostics: true,
            spread_window_m: super::spread::SPREAD_WINDOW_M,
        }
    }
}

/// What a row of the table is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowKind {
    /// A learned form (a candidate for the default).
    Candidate,
    /// The constant-σ baseline.
    Baseline,
    /// A diagnostic: not something the blender could be handed.
    Diagnostic,
}

/// One candidate's scores.
#[derive(Debug, Clone, PartialEq)]
pub struct CvRow {
    /// Name, e.g. `signed, K=3`.
    pub name: String,
    /// The forms this row scores (two signed readings share one row); empty for the baseline.
    pub forms: Vec<Form>,
    /// `K=3`, `BIC` or `-`.
    pub rule: String,
    /// Candidate, baseline or diagnostic.
    pub kind: RowKind,
    /// Mean held-out ln p(ω | x) per sample, one per fold (nats).
    pub scores: Vec<f64>,
    /// K used in each fold (0 for the baseline).
    pub ks: Vec<usize>,
}

impl CvRow {
    /// The mean of the fold scores (every fold weighs the same).
    pub fn mean(&self) -> f64 {
        self.scores.iter().sum::<f64>() / self.scores.len().max(1) as f64
    }
}

/// The result of [`cross_validate`].
#[derive(Debug, Clone, PartialEq)]
pub struct CvTable {
    /// The held-out scene of each fold.
    pub folds: Vec<String>,
    /// Held-out samples per fold.
    pub n_test: Vec<usize>,
    /// One row per candidate, baseline first.
    pub rows: Vec<CvRow>,
}

/// The 6-D fits of one fold for every fixed K, and the BIC choice.
type SplitFits = (Vec<gmm::Gmm>, Option<gmm::Gmm>);

/// The signed fits of one fold for every fixed K, and the BIC choice.
type SignedFits = (Vec<SignedMixture>, Option<SignedMixture>);

/// The fits of one fold, per fit type: one per fixed K (in the order of
/// [`CvParams::ks`]) and the BIC choice.
struct FoldFits {
    /// 6-D fits, without and with the floors.
    split: Option<(Vec<gmm::Gmm>, Option<gmm::Gmm>)>,
    floored: Option<(Vec<gmm::Gmm>, Option<gmm::Gmm>)>,
    /// 5-D fits, one per distinct signed fit of the forms (inputs, mirror images).
    signed: Vec<(FitSpace, SignedFits)>,
    /// 6-D spread fits, one per spread form.
    spread: Vec<((FitSpace, SpreadScale), SplitFits)>,
}

impl CvParams {
    /// Every fixed K scored: [`fixed_k`](Self::fixed_k), then [`more_ks`](Self::more_ks)
    /// (repeats dropped).
    pub fn ks(&self) -> Vec<usize> {
        let mut ks = vec![self.fixed_k];
        for &k in &self.more_ks {
            if !ks.contains(&k) {
                ks.push(k);
            }
        }
        ks
    }
}

/// Fits every K of `fixed` and (if `bic`) every K of the range, keeping the lowest BIC.
fn fit_split(
    samples: &[gmm::Sample],
    em: &EmParams,
    fixed: &[usize],
    bic: &Option<RangeInclusive<usize>>,
) -> Result<(Vec<gmm::Gmm>, Option<gmm::Gmm>), LearningError> {
    let with_k = |k: usize| EmParams {
        components: k,
        ..em.clone()
    };
    let fixed_fit = fixed
        .iter()
        .map(|&k| gmm::fit(samples, &with_k(k)))
        .collect::<Result<Vec<_>, _>>()?;
    let best = match bic {
        Some(range) => Some(gmm::fit_auto_k(samples, range.clone(), em)?.0),
        None => None,
    };
    Ok((fixed_fit, best))
}

fn fit_signed(
    samples: &[signed::SignedSample],
    em: &EmParams,
    fixed: &[usize],
    bic: &Option<RangeInclusive<usize>>,
) -> Result<SignedFits, LearningError> {
    let with_k = |k: usize| EmParams {
        components: k,
        ..em.clone()
    };
    let fixed_fit = fixed
        .iter()
        .map(|&k| Ok(signed::fit_signed(samples, &with_k(k))?.0))
        .collect::<Result<Vec<_>, LearningError>>()?;
    let best = match bic {
        Some(range) => Some(signed::fit_signed_auto_k(samples, range.clone(), em)?.0.0),
        None => None,
    };
    Ok((fixed_fit, best))
}

/// Runs leave-one-scene-out cross-validation of `params.forms` on `demos` (at least two
/// scenes) and returns the table.
pub fn cross_validate(demos: &[Demo], params: &CvParams) -> Result<CvTable, LearningError> {
    let mut scenes: BTreeMap<String, ()> = BTreeMap::new();
    for d in demos {
        scenes.insert(d.meta.scene.clone(), ());
    }
    let folds: Vec<String> = scenes.into_keys().collect();
    if folds.len() < 2 {
        return Err(LearningError::InvalidParameter(format!(
            "leave-one-scene-out cross-validation needs demonstrations of at least two scenes, got {}",
            folds.len()
        )));
    }
    let ks = params.ks();
    if ks.contains(&0) {
        return Err(LearningError::InvalidParameter(
            "the number of components must be at least 1".into(),
        ));
    }
    let wants = |pred: fn(Form) -> bool| params.forms.iter().any(|f| pred(*f));
    let want_split = wants(|f| f.representation() == Representation::Split && !f.floored());
    let want_floored = wants(|f| f.representation() == Representation::Split && f.floored());
    let mut signed_fits: Vec<FitSpace> =
        params.forms.iter().filter_map(|f| f.signed_fit()).collect();
    signed_fits.sort();
    signed_fits.dedup();
    let spread_forms: Vec<Form> = params
        .forms
        .iter()
        .copied()
        .filter(|f| f.spread_fit().is_some())
        .collect();
    let window_ok = params.spread_window_m.is_finite() && params.spread_window_m > 0.0;
    if !spread_forms.is_empty() && !window_ok {
        return Err(LearningError::InvalidParameter(format!(
            "the spread window must be a positive length in m, got {}",
            params.spread_window_m
        )));
    }

    let per_fold: Vec<Result<(Vec<CvRow>, usize), LearningError>> = folds
        .par_iter()
        .map(|held_out| {
            let (test, train): (Vec<Demo>, Vec<Demo>) = demos
                .iter()
                .cloned()
                .partition(|d| &d.meta.scene == held_out);
            let train_s = demo::samples(&train);
            let test_s = demo::samples(&test);
            if train_s.is_empty() || test_s.is_empty() {
                return Err(LearningError::NoSamples);
            }
            let fits = FoldFits {
                split: want_split
                    .then(|| {
                        fit_split(
                            &train_s,
                            &form_em_params(Form::Paper, &params.em),
                            &ks,
                            &params.bic,
                        )
                    })
                    .transpose()?,
                floored: want_floored
                    .then(|| {
                        fit_split(
                            &train_s,
                            &form_em_params(Form::FlooredTotal, &params.em),
                            &ks,
                            &params.bic,
                        )
                    })
                    .transpose()?,
                signed: signed_fits
                    .iter()
                    .map(|&fit| {
                        let s5 = signed::fit_samples(&train_s, fit);
                        let form = params
                            .forms
                            .iter()
                            .copied()
                            .find(|f| f.signed_fit() == Some(fit))
                            .expect("a form of this fit");
                        Ok((
                            fit,
                            fit_signed(&s5, &form_em_params(form, &params.em), &ks, &params.bic)?,
                        ))
                    })
                    .collect::<Result<Vec<_>, LearningError>>()?,
                spread: {
                    let spreads = if spread_forms.is_empty() {
                        Vec::new()
                    } else {
                        spread::spread_samples(&train, params.spread_window_m)
                    };
                    spread_forms
                        .iter()
                        .map(|&form| {
                            let fit = form.spread_fit().expect("a spread form");
                            let scale = form.spread_scale();
                            let s6 = spread::fit_samples(&spreads, fit, scale);
                            Ok((
                                (fit, scale),
                                fit_split(
                                    &s6,
                                    &form_em_params(form, &params.em),
                                    &ks,
                                    &params.bic,
                                )?,
                            ))
                        })
                        .collect::<Result<Vec<_>, LearningError>>()?
                },
            };
            let rows = score_fold(&fits, &train_s, &test_s, params)?;
            Ok((rows, test_s.len()))
        })
        .collect();
    let mut rows: Vec<CvRow> = Vec::new();
    let mut n_test = Vec::new();
    for r in per_fold {
        let (fold_rows, n) = r?;
        n_test.push(n);
        if rows.is_empty() {
            rows = fold_rows;
        } else {
            for (row, f) in rows.iter_mut().zip(fold_rows) {
                row.scores.extend(f.scores);
                row.ks.extend(f.ks);
            }
        }
    }
    Ok(CvTable {
        folds,
        n_test,
        rows,
    })
}

/// Mean ln p(ω | x) of `test` under `density`.
fn mean_score(test: &[gmm::Sample], density: impl Fn([f64; 4], f64) -> f64) -> f64 {
    test.iter()
        .map(|s| density([s[0], s[1], s[2], s[3]], s[4] - s[5]))
        .sum::<f64>()
        / test.len() as f64
}

fn score_fold(
    fits: &FoldFits,
    train: &[gmm::Sample],
    test: &[gmm::Sample],
    params: &CvParams,
) -> Result<Vec<CvRow>, LearningError> {
    let mut rows = Vec::new();
    let row = |name: String, forms: Vec<Form>, rule: &str, kind, score: f64, k: usize| CvRow {
        name,
        forms,
        rule: rule.to_string(),
        kind,
        scores: vec![score],
        ks: vec![k],
    };
    // The baseline: ω ~ N(mean, std²) of the training samples.
    let n = train.len() as f64;
    let mean = train.iter().map(|s| s[4] - s[5]).sum::<f64>() / n;
    let var = train
        .iter()
        .map(|s| (s[4] - s[5] - mean).powi(2))
        .sum::<f64>()
        / n;
    rows.push(row(
        "constant-σ".into(),
        vec![],
        "-",
        RowKind::Baseline,
        mean_score(test, |_, w| signed::log_normal(w, mean, var)),
        0,
    ));
    // (rule, index of the fixed K, or None for the BIC choice).
    let fixed_rules: Vec<String> = params.ks().iter().map(|k| format!("K={k}")).collect();
    let mut rules: Vec<(&str, Option<usize>)> = fixed_rules
        .iter()
        .enumerate()
        .map(|(i, r)| (r.as_str(), Some(i)))
        .collect();
    if params.bic.is_some() {
        rules.push(("BIC", None));
    }
    let fixed_rule = &fixed_rules[0];
    let mut signed_done: Vec<FitSpace> = Vec::new();
    for &form in &params.forms {
        if let Some(fit) = form.signed_fit() {
            if signed_done.contains(&fit) {
                continue;
            }
            signed_done.push(fit);
        }
        for &(rule, fixed) in &rules {
            let (model, forms) = match form.representation() {
                Representation::Split => {
                    let pair = if form.floored() {
                        &fits.floored
                    } else {
                        &fits.split
                    };
                    let (a, b) = pair.as_ref().expect("fitted for this form");
                    let g = match fixed {
                        Some(i) => &a[i],
                        None => b.as_ref().expect("BIC fit"),
                    };
                    (VarianceModel::split(g, form)?, vec![form])
                }
                Representation::Signed => {
                    let fit = form.signed_fit();
                    let (_, (a, b)) = fits
                        .signed
                        .iter()
                        .find(|(f, _)| Some(*f) == fit)
                        .expect("fitted for this form");
                    let m = match fixed {
                        Some(i) => &a[i],
                        None => b.as_ref().expect("BIC fit"),
                    };
                    let forms: Vec<Form> = params
                        .forms
                        .iter()
                        .copied()
                        .filter(|f| f.signed_fit() == fit)
                        .collect();
                    (VarianceModel::signed(m, form)?, forms)
                }
                Representation::Spread => {
                    let fit = form.spread_fit().map(|f| (f, form.spread_scale()));
                    let (_, (a, b)) = fits
                        .spread
                        .iter()
                        .find(|(f, _)| Some(*f) == fit)
                        .expect("fitted for this form");
                    let g = match fixed {
                        Some(i) => &a[i],
                        None => b.as_ref().expect("BIC fit"),
                    };
                    (VarianceModel::spread(g, form)?, vec![form])
                }
            };
            let names: Vec<&str> = forms.iter().map(|f| f.name()).collect();
            rows.push(row(
                format!("{}, {rule}", names.join(" / ")),
                forms,
                rule,
                RowKind::Candidate,
                mean_score(test, |x, w| model.omega_log_density(x, w)),
                model.k(),
            ));
        }
    }
    if params.diagnostics {
        for (label, pair) in [
            ("split mixture (6-D, λ only)", &fits.split),
            ("split mixture (6-D, floored)", &fits.floored),
        ] {
            if let Some((g, _)) = pair {
                let gmr = Gmr::new(&g[0], CovarianceMode::Paper)?;
                rows.push(row(
                    format!("{label}, {fixed_rule}"),
                    vec![],
                    fixed_rule,
                    RowKind::Diagnostic,
                    mean_score(test, |x, w| gmr.omega_log_density(x, w, true)),
                    gmr.k(),
                ));
            }
        }
    }
    Ok(rows)
}

impl CvTable {
    /// The candidate with the highest mean score.
    pub fn winner(&self) -> Option<&CvRow> {
        self.rows
            .iter()
            .filter(|r| r.kind == RowKind::Candidate)
            .max_by(|a, b| a.mean().total_cmp(&b.mean()))
    }

    /// The constant-σ baseline's row.
    pub fn baseline(&self) -> Option<&CvRow> {
        self.rows.iter().find(|r| r.kind == RowKind::Baseline)
    }

    fn kind_name(kind: RowKind) -> &'static str {
        match kind {
            RowKind::Candidate => "candidate",
            RowKind::Baseline => "baseline",
            RowKind::Diagnostic => "diagnostic",
        }
    }

    /// The table as CSV: `candidate,rule,kind,<one column per held-out scene>,mean,k_per_fold`.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("candidate,rule,kind");
        for f in &self.folds {
            let _ = write!(out, ",{f}");
        }
        out.push_str(",mean,k_per_fold\n");
        for r in &self.rows {
            let _ = write!(out, "\"{}\",{},{}", r.name, r.rule, Self::kind_name(r.kind));
            for s in &r.scores {
                let _ = write!(out, ",{s:.4}");
            }
            let ks: Vec<String> = r.ks.iter().map(|k| k.to_string()).collect();
            let _ = writeln!(out, ",{:.4},{}", r.mean(), ks.join(" "));
        }
        out
    }

    /// The table as GitHub markdown.
    pub fn to_markdown(&self) -> String {
        let mut out = String::from("| candidate | kind |");
        for (f, n) in self.folds.iter().zip(&self.n_test) {
            let _ = write!(out, " {f} (n={n}) |");
        }
        out.push_str(" mean | K per fold |\n|---|---|");
        for _ in &self.folds {
            out.push_str("---:|");
        }
        out.push_str("---:|---|\n");
        for r in &self.rows {
            let _ = write!(out, "| {} | {} |", r.name, Self::kind_name(r.kind));
            for s in &r.scores {
                let _ = write!(out, " {s:.3} |");
            }
            let ks: Vec<String> = r.ks.iter().map(|k| k.to_string()).collect();
            let _ = writeln!(out, " **{:.3}** | {} |", r.mean(), ks.join(", "));
        }
        out
    }

    /// The table as aligned text for the terminal.
    pub fn to_text(&self) -> String {
        let width = self
            .rows
            .iter()
            .map(|r| r.name.chars().count())
            .max()
            .unwrap_or(9);
        let mut out = format!("{:width$}  {:>10}", "candidate", "kind");
        for f in &self.folds {
            let _ = write!(out, "  {:>12}", truncate(f, 12));
        }
        let _ = writeln!(out, "  {:>8}  K per fold", "mean");
        for r in &self.rows {
            let pad = width - r.name.chars().count();
            let _ = write!(
                out,
                "{}{}  {:>10}",
                r.name,
                " ".repeat(pad),
                Self::kind_name(r.kind)
            );
            for s in &r.scores {
                let _ = write!(out, "  {s:>12.3}");
            }
            let ks: Vec<String> = r.ks.iter().map(|k| k.to_string()).collect();
            let _ = writeln!(out, "  {:>8.3}  {}", r.mean(), ks.join(","));
        }
        out
    }
}

fn truncate(s: &str, n: usize) -> String {
    s.chars().take(n).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learning::synthetic;

    #[test]
    fn every_candidate_gets_a_finite_score_per_fold() {
        let mut demos = synthetic::demos(6, 60, 5);
        for (i, d) in demos.iter_mut().enumerate() {
            d.meta.scene = format!("scene_{}", i % 3);
        }
        let params = CvParams {
            bic: Some(1..=2),
            more_ks: vec![2, 3],
            ..CvParams::default()
        };
        let t = cross_validate(&demos, &params).unwrap();
        assert_eq!(t.folds.len(), 3);
        // Baseline, 14 rows of forms (4 split; signed and signed-semi share a fit and a row;
        // proximity, mirrored, mirrored-proximity; the 4 linear and 2 log spread forms) × 3
        // rules (K = 3, K = 2 — the repeated 3 is dropped — and BIC), 2 diagnostics.
        assert_eq!(t.rows.len(), 1 + 14 * 3 + 2);
        assert!(
            t.rows
                .iter()
                .any(|r| r.name == "mirrored-proximity-log-spread, K=3")
        );
        assert!(t.rows.iter().any(|r| r.name == "mirrored-proximity, K=3"));
        assert!(t.rows.iter().any(|r| r.name == "mirrored-spread, K=3"));
        assert!(t.rows.iter().any(|r| r.rule == "K=2"));
        for r in &t.rows {
            assert_eq!(r.scores.len(), 3);
            assert!(r.scores.iter().all(|s| s.is_finite()), "{r:?}");
        }
        assert!(t.winner().is_some());
        assert!(t.to_csv().lines().count() == t.rows.len() + 1);
        assert!(t.to_markdown().contains("constant-σ"));
    }

    #[test]
    fn one_scene_is_refused() {
        let demos = synthetic::demos(2, 20, 1);
        assert!(cross_validate(&demos, &CvParams::default()).is_err());
    }
}
