//! `blendchair cv`: leave-one-scene-out cross-validation of the learning forms on a directory
//! of demonstrations (see `blendchair::learning::cv` for the folds and the score). Prints the
//! table — one row per candidate, one column per held-out scene, and the mean — and can
//! write it as CSV and as markdown.

use std::path::PathBuf;

use anyhow::Context;
use blendchair::error::write_atomically;
use blendchair::learning::cv::{CvParams, cross_validate};
use blendchair::learning::{Form, LearningError, demo, gmm};

/// Arguments of `blendchair cv`.
#[derive(clap::Args, Debug)]
pub struct CvArgs {
    /// Directory of demonstrations (`NAME.csv` with `NAME.json` sidecars), of at least two
    /// scenes.
    #[arg(long, value_name = "DIR", default_value = "assets/demos")]
    pub demos: PathBuf,
    /// Write the table as CSV here.
    #[arg(long, value_name = "FILE.csv")]
    pub csv: Option<PathBuf>,
    /// Write the table as markdown here.
    #[arg(long, value_name = "FILE.md")]
    pub markdown: Option<PathBuf>,
    /// Seed of the EM initialisation (k-means++), the same for every fit.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub seed: u64,
    /// Leave out the candidates whose K is chosen by BIC (faster).
    #[arg(long)]
    pub no_bic: bool,
    /// Score only these learning forms (comma-separated names, e.g. `signed,spread`);
    /// default every form.
    #[arg(long, value_name = "F,F", value_delimiter = ',')]
    pub forms: Vec<Form>,
    /// The spread forms' pooling half-width along the path, m (default
    /// `learning::spread::SPREAD_WINDOW_M`).
    #[arg(long, value_name = "M", value_parser = positive_length)]
    pub spread_window: Option<f64>,
}

/// A positive, finite length in m.
fn positive_length(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("expected a positive length in m, got `{s}`")),
    }
}

/// Runs `blendchair cv`.
pub fn run(args: &CvArgs) -> anyhow::Result<()> {
    let demos = demo::load_demo_dir(&args.demos)?;
    let mut params = CvParams {
        em: gmm::EmParams {
            seed: args.seed,
            ..gmm::EmParams::default()
        },
        ..CvParams::default()
    };
    if args.no_bic {
        params.bic = None;
    }
    if !args.forms.is_empty() {
        params.forms = args.forms.clone();
    }
    if let Some(w) = args.spread_window {
        params.spread_window_m = w;
    }
    let table = cross_validate(&demos, &params).map_err(|e| match e {
        LearningError::Input(input) => anyhow::Error::new(input),
        other => anyhow::Error::new(other),
    })?;
    println!(
        "leave-one-scene-out cross-validation on {} demonstrations: mean held-out ln p(ω | d_l, d_f, d_r, v_x), nats per sample (higher is better)\n",
        demos.len()
    );
    print!("{}", table.to_text());
    if let (Some(w), Some(b)) = (table.winner(), table.baseline()) {
        println!(
            "\nwinner: {} ({:.3} nats/sample; constant σ {:.3})",
            w.name,
            w.mean(),
            b.mean()
        );
    }
    if let Some(path) = &args.csv {
        write_atomically(path, table.to_csv().as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))?;
        println!("CSV:      {}", path.display());
    }
    if let Some(path) = &args.markdown {
        write_atomically(path, table.to_markdown().as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))?;
        println!("markdown: {}", path.display());
    }
    Ok(())
}
