//! `blendchair gmr`: query a model file with a CSV of inputs (d_l, d_f, d_r, v_x) and write the
//! conditional means and standard deviations of (ω_l, ω_r) (Eqs. 4–7), as the model's
//! learning form reads them (or as `--sigma-form`).

use std::path::PathBuf;

use anyhow::Context;
use blendchair::learning::{self, gmr};

/// Arguments of `blendchair gmr`.
#[derive(clap::Args, Debug)]
pub struct GmrArgs {
    /// Model file written by `blendchair train`.
    #[arg(long, value_name = "FILE.json")]
    pub model: PathBuf,
    /// Queries: a CSV with the columns d_l,d_f,d_r,v_x (other columns are ignored).
    #[arg(long, value_name = "Q.csv")]
    pub queries: PathBuf,
    /// Output CSV: the query columns plus mean_l,mean_r,sigma_l,sigma_r.
    #[arg(long, value_name = "S.csv")]
    pub out: PathBuf,
    /// Read the model as this learning form instead of the file's own `form`: a split file
    /// as `paper` (Eq. 7) or `total-variance` (adds the spread of the component means), a
    /// `signed` file as `signed` or `signed-semi` (the proximity and mirrored forms read only
    /// as themselves). `--covariance` is the old name.
    #[arg(long, alias = "covariance", value_name = "FORM")]
    pub sigma_form: Option<learning::Form>,
}

/// Runs `blendchair gmr`.
pub fn run(args: &GmrArgs) -> anyhow::Result<()> {
    let regression = learning::load_model(&args.model, args.sigma_form)?;
    let queries = gmr::read_queries(&args.queries)?;
    let outputs = regression.query_batch(&queries);
    gmr::write_results(&args.out, &queries, &outputs)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    println!(
        "{} queries answered by a {regression}: {}",
        queries.len(),
        args.out.display()
    );
    Ok(())
}
