//! Simulates one scenario once (default: the paper scenario, adaptive) and prints the
//! event counts: a fixed workload for instruction counting (`valgrind --tool=callgrind`),
//! which is repeatable where wall time on a shared machine is not.
//!
//! `cargo run --release -p auxlayer --example paper_once -- [SCENARIO] [key=value ...]`
fn main() {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .unwrap_or_else(|| "scenarios/paper-simulation.toml".to_string());
    let overrides: Vec<String> = args.collect();
    let sc = auxlayer::Scenario::from_path(std::path::Path::new(&path), &overrides)
        .unwrap_or_else(|e| panic!("{e}"));
    // `REPEAT=k` simulates k times (for a sampling profiler).
    let repeat: usize = std::env::var("REPEAT")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let mut run = auxlayer::simulate(&sc);
    for _ in 1..repeat {
        run = auxlayer::simulate(&sc);
    }
    let s = auxlayer::metrics::summarize(&sc, &run);
    println!(
        "{} / {} events, {} steps",
        s.events.physical.count, s.events.auxiliary.count, run.stats.steps
    );
}
