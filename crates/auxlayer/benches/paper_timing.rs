//! Times the paper scenario (N = 5, T = 20, dynamic trigger, beta = 1) in adaptive mode
//! (rtol 1e-10) and in the paper's Euler mode (dt = 1e-5, 2 million steps), in-process.
//!
//! `cargo bench -p auxlayer --bench paper_timing` prints a table;
//! `cargo bench -p auxlayer --bench paper_timing -- --json` prints one JSON line, which
//! `benches/compare.sh` reads to set the numbers beside the SciPy and NumPy baselines.
//!
//! Each mode runs back to back for at least 1.5 s (and at least 7 runs), and the reported
//! time is the window's mean (its length over the number of runs, each run's result
//! checked and dropped inside it, as a caller would): one measurement over
//! a window as long as one run of the SciPy baseline, which takes about 1.5 s. This
//! machine slows down by a quarter in bursts of a few hundred milliseconds, so a window of
//! 75 ms (51 adaptive runs, the earlier protocol) could fall wholly inside one. The median
//! and the extremes of the single runs are printed beside it.
use auxlayer::metrics::summarize;
use auxlayer::{simulate, Scenario};
use std::path::Path;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

struct Timing {
    seconds: f64,
    median: f64,
    min: f64,
    max: f64,
    physical: usize,
    auxiliary: usize,
    runs: usize,
}

/// Runs back to back for at least this long (and at least [`MIN_RUNS`] runs).
const WINDOW_S: f64 = 1.5;
const MIN_RUNS: usize = 7;

fn time(path: &Path, overrides: &[String]) -> Timing {
    let sc = Scenario::from_path(path, overrides).expect("paper scenario is valid");
    // Warm-up run, also the one whose events are reported.
    let run = simulate(&sc);
    assert!(
        run.termination.completed(),
        "{}",
        run.termination.describe()
    );
    let s = summarize(&sc, &run);
    let mut times = Vec::new();
    let window = Instant::now();
    while times.len() < MIN_RUNS || window.elapsed().as_secs_f64() < WINDOW_S {
        let t = Instant::now();
        let r = simulate(&sc);
        times.push(t.elapsed().as_secs_f64());
        assert_eq!(r.events.len(), run.events.len());
    }
    let runs = times.len();
    Timing {
        seconds: window.elapsed().as_secs_f64() / runs as f64,
        min: times.iter().copied().fold(f64::INFINITY, f64::min),
        max: times.iter().copied().fold(0.0, f64::max),
        median: median(times),
        physical: s.events.physical.count,
        auxiliary: s.events.auxiliary.count,
        runs,
    }
}

fn main() {
    let json = std::env::args().any(|a| a == "--json");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-simulation.toml");
    let adaptive = time(&path, &[]);
    let euler = time(
        &path,
        &["solver.method=\"euler\"".into(), "solver.dt=1e-5".into()],
    );
    if json {
        println!(
            "{{\"adaptive\": {{\"seconds\": {}, \"physical_events\": {}, \"auxiliary_events\": {}}}, \"euler\": {{\"seconds\": {}, \"physical_events\": {}, \"auxiliary_events\": {}}}}}",
            adaptive.seconds, adaptive.physical, adaptive.auxiliary, euler.seconds, euler.physical, euler.auxiliary
        );
    } else {
        println!("paper scenario, N = 5, T = 20, dynamic trigger, beta = 1 (mean over a window of >= {WINDOW_S} s; median, min .. max of the runs)");
        for (name, t) in [
            ("adaptive rtol 1e-10", &adaptive),
            ("euler dt 1e-5", &euler),
        ] {
            println!(
                "{name:>20}: {:>10.3} ms (median {:.3}, {:.3} .. {:.3}), {} runs, events {} / {}",
                t.seconds * 1e3,
                t.median * 1e3,
                t.min * 1e3,
                t.max * 1e3,
                t.runs,
                t.physical,
                t.auxiliary
            );
        }
    }
}
