//! `auxlayer reproduce`: the arguments, the progress bar and the printed lines around
//! `auxlayer_paper::reproduce`.
use crate::cli::ReproduceArgs;
use anyhow::Result;
use auxlayer::number::number;
use auxlayer_paper::reproduce::{self as paper_run, Options};
use indicatif::{ProgressBar, ProgressStyle};
use std::process::ExitCode;
use std::time::Instant;

/// A progress bar on stderr.
struct Bar(ProgressBar);

impl auxlayer_paper::Progress for Bar {
    fn begin(&self, total: u64) {
        self.0.set_length(total);
    }
    fn message(&self, what: &str) {
        self.0.set_message(what.to_string());
    }
    fn advance(&self, steps: u64) {
        self.0.inc(steps);
    }
}

/// Runs `auxlayer reproduce`.
pub fn reproduce(a: &ReproduceArgs) -> Result<ExitCode> {
    let started = Instant::now();
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template("reproduce [{bar:40}] {pos}/{len} {msg} ({elapsed})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let opts = Options {
        out: a.out.clone(),
        sweep_points: a.sweep_points,
        scenarios: a.scenarios.clone(),
    };
    let bar = Bar(bar);
    let done = paper_run::reproduce(&opts, &bar);
    bar.0.finish_and_clear();
    let r = done?;
    for line in &r.overview {
        println!("{line}");
    }
    let failed = r.stopped_early();
    for d in &failed {
        eprintln!(
            "warning: run {} stopped early: {}",
            d.job.id,
            d.run.termination.describe()
        );
    }
    eprintln!(
        "wrote {}: {} figures (PNG and SVG), Table I and the other tables (CSV, Markdown), report.html, design-check.txt, scenarios/ ({} files), runs/ ({} run folders), experiment/ ({} folders: {} robot scenarios with plots and an animation, {} with numbers only)",
        a.out.display(),
        r.figures,
        r.scenario_files,
        r.run_folders,
        r.experiment_folders + r.numbers_only,
        r.experiment_folders,
        r.numbers_only
    );
    // The page states the time up to its own writing; the terminal gives that figure
    // too, beside the whole command's.
    eprintln!(
        "reproduce took {} s, of which {} s the runs, tables and figures (the time report.html states; {} runs simulated in {} s on {} threads) and the rest writing report.html",
        number(started.elapsed().as_secs_f64()),
        number(r.seconds),
        r.results.done.len(),
        number(r.results.sim_seconds),
        rayon::current_num_threads()
    );
    println!("{}", r.verdict);
    Ok(if failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(3)
    })
}
