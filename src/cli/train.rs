//! `blendchair train`: fit the GMM of Sec. III-C to a directory of demonstrations and save the
//! model file. The fit happens before anything is written, and the file is replaced
//! atomically, so a failed fit never overwrites an existing model.

use std::path::PathBuf;

use anyhow::Context;
use blendchair::learning::{self, Components, Form, LearningError};

/// Arguments of `blendchair train`.
#[derive(clap::Args, Debug)]
pub struct TrainArgs {
    /// Directory of demonstrations (`NAME.csv` with `NAME.json` sidecars).
    #[arg(long, value_name = "DIR")]
    pub demos: PathBuf,
    /// Model file to write (JSON).
    #[arg(long, value_name = "FILE.json")]
    pub out: PathBuf,
    /// Number of Gaussian components, or `auto` to choose K by BIC (the paper uses 3).
    #[arg(long, value_name = "K|auto", default_value_t = Components::default())]
    pub components: Components,
    /// Seed of the EM initialisation (k-means++).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub seed: u64,
    /// The learning form: paper, total-variance, floored-paper, floored-total, signed,
    /// signed-semi, proximity, mirrored, mirrored-proximity, spread, proximity-spread,
    /// mirrored-spread, mirrored-proximity-spread, mirrored-log-spread,
    /// mirrored-proximity-log-spread (default: the cross-validation winner, see `blendchair
    /// cv`).
    #[arg(long, value_name = "FORM", default_value_t = Form::DEFAULT)]
    pub form: Form,
    /// Also fit demonstrations whose recording did not finish (by default they are skipped
    /// and listed).
    #[arg(long)]
    pub include_incomplete: bool,
}

/// Runs `blendchair train`: loads, fits, saves and prints a short summary.
pub fn run(args: &TrainArgs) -> anyhow::Result<()> {
    let t0 = std::time::Instant::now();
    let all = learning::demo::load_demo_dir_all(&args.demos)?;
    let incomplete: Vec<String> = all.incomplete().map(|d| d.name.clone()).collect();
    let demos = if args.include_incomplete {
        all.demos
    } else {
        // The same refusal as the library's when nothing complete is left.
        learning::demo::load_demo_dir(&args.demos)?
    };
    if !incomplete.is_empty() {
        let what = if args.include_incomplete {
            "included"
        } else {
            "skipped (use --include-incomplete to fit them)"
        };
        eprintln!(
            "{} incomplete demonstration(s) {what}: {}",
            incomplete.len(),
            incomplete.join(", ")
        );
    }
    let params = learning::gmm::EmParams {
        seed: args.seed,
        ..learning::gmm::EmParams::default()
    };
    let trained = learning::train_form_from(&demos, args.form, args.components, &params)
        .map_err(into_anyhow)?;
    trained
        .model
        .save(&args.out)
        .map_err(into_anyhow)
        .with_context(|| format!("saving the model to {}", args.out.display()))?;
    let info = trained.model.training.as_ref();
    let ll = info.map_or(f64::NAN, |t| t.log_likelihood);
    let bic = info.map_or(f64::NAN, |t| t.bic);
    println!(
        "samples:        {} from {} demonstrations",
        trained.n_samples, trained.n_demos
    );
    if trained.bic_scores.len() > 1 {
        let scores: Vec<String> = trained
            .bic_scores
            .iter()
            .map(|(k, b)| format!("K={k}: {b:.1}"))
            .collect();
        println!("BIC by K:       {}", scores.join(", "));
    }
    println!("form:           {}", args.form);
    println!("components:     {}", trained.variance.k());
    println!(
        "log-likelihood: {ll:.3} ({:.4} per sample)",
        ll / trained.n_samples as f64
    );
    println!("BIC:            {bic:.3}");
    if let Some(report) = trained.gmm.fit_report() {
        let state = if report.converged {
            "converged"
        } else {
            "stopped at the iteration limit"
        };
        println!("EM:             {} iterations, {state}", report.iterations);
    }
    println!("model written:  {}", args.out.display());
    // What produced the model: the demonstrations' hashes and the command line.
    let manifest = blendchair::config::provenance::beside(&args.out);
    let mut p = blendchair::config::provenance::Provenance::now(None, None, Some(args.seed))?;
    for d in &demos {
        p.input("demonstration", &d.path)?;
        p.input("demonstration sidecar", &d.path.with_extension("json"))?;
    }
    p.wall_seconds = t0.elapsed().as_secs_f64();
    p.write(&manifest)
        .with_context(|| format!("writing {}", manifest.display()))?;
    println!("provenance:     {}", manifest.display());
    Ok(())
}

/// Keeps an `InputError` at the top of the chain, where the binary looks for it.
fn into_anyhow(e: LearningError) -> anyhow::Error {
    match e {
        LearningError::Input(input) => anyhow::Error::new(input),
        other => anyhow::Error::new(other),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        args: TrainArgs,
    }

    #[test]
    fn the_form_flag_s_help_names_every_form() {
        use clap::CommandFactory;
        let cmd = Cli::command();
        let arg = cmd
            .get_arguments()
            .find(|a| a.get_id() == "form")
            .expect("a --form flag");
        let help = arg.get_help().expect("help text").to_string();
        let help = help.replace("\n", " ");
        for f in Form::ALL {
            // Whole names only: `spread` is in `mirrored-spread` too.
            assert!(
                help.split([' ', ',', '(', ')', ':']).any(|w| w == f.name()),
                "`{f}` is missing from the help: {help}"
            );
        }
    }
}
