//! `auxlayer calibrate`: the arguments, the progress and the printed lines around
//! `auxlayer_paper::calibrate`.
use crate::cli::{CalibrateArgs, CalibrationMode};
use anyhow::Result;
use auxlayer_paper::calibrate::{self as search, calibration_lines, Mode, Options};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::process::ExitCode;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Progress of `calibrate`: a bar on a terminal, otherwise a line per phase and about
/// every tenth of the runs (evaluations and Euler confirmations), on stderr.
struct Progress {
    bar: ProgressBar,
    lines: bool,
    total: AtomicU64,
    done: AtomicU64,
    started: Instant,
}

impl Progress {
    fn new() -> Self {
        let lines = !std::io::stderr().is_terminal();
        let bar = if lines {
            ProgressBar::hidden()
        } else {
            let bar = ProgressBar::new(0);
            bar.set_style(
                ProgressStyle::with_template(
                    "calibrate [{bar:40}] {pos}/{len} runs ({elapsed}, about {eta} left) {msg}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            bar
        };
        Progress {
            bar,
            lines,
            total: AtomicU64::new(0),
            done: AtomicU64::new(0),
            started: Instant::now(),
        }
    }
}

impl auxlayer_paper::Progress for Progress {
    fn begin(&self, total: u64) {
        self.total.store(total, Ordering::Relaxed);
        self.bar.set_length(total);
    }

    fn message(&self, what: &str) {
        let total = self.total.load(Ordering::Relaxed);
        if self.lines {
            eprintln!(
                "calibrate: {what} ({}/{} runs, {:.0} s)",
                self.done.load(Ordering::Relaxed).min(total),
                total,
                self.started.elapsed().as_secs_f64()
            );
        }
        self.bar.set_message(what.to_string());
    }

    fn advance(&self, k: u64) {
        let total = self.total.load(Ordering::Relaxed);
        let before = self.done.fetch_add(k, Ordering::Relaxed);
        self.bar.inc(k);
        let step = (total / 10).max(1);
        // About every tenth, and the last.
        let last = before < total && before + k >= total;
        if self.lines && ((before + k) / step > before / step || last) {
            eprintln!(
                "calibrate: {}/{} runs ({:.0} s)",
                (before + k).min(total),
                total,
                self.started.elapsed().as_secs_f64()
            );
        }
    }
}

/// Runs `auxlayer calibrate`.
pub fn calibrate(a: &CalibrateArgs) -> Result<ExitCode> {
    let opts = Options {
        out: a.out.clone(),
        samples: a.samples,
        seed: a.seed,
        mode: match a.mode {
            CalibrationMode::Shared => Mode::Shared,
            CalibrationMode::PerBeta => Mode::PerBeta,
        },
        refine: a.refine,
        starts: a.starts,
        t_end: a.t_end,
        scenarios: a.scenarios.clone(),
    };
    let progress = Progress::new();
    let found = search::calibrate(&opts, &progress);
    progress.bar.finish_and_clear();
    let found = found?;
    for f in &found.files {
        eprintln!("wrote {}", f.display());
    }
    for line in calibration_lines(&found.calibration) {
        println!("{line}");
    }
    Ok(ExitCode::SUCCESS)
}
