//! What several commands share: the Ctrl-C handling of a simulation, the printed
//! summary of a run and its plots. Imports no other command's module.

use anyhow::{Context, Result};
use auxlayer::metrics::Summary;
use auxlayer::Scenario;
use auxlayer_paper::figures;

/// The first Ctrl-C stops the simulation cleanly (it ends with `termination =
/// "interrupted"` and what was simulated is written); a second one exits at once.
pub fn interrupt_on_ctrl_c() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| {
            use std::sync::atomic::Ordering;
            if auxlayer::sim::INTERRUPT.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
    });
}

/// Prints the key numbers of a summary for a person (on stdout: results go to stdout,
/// progress, notes, warnings and the list of written files to stderr).
pub fn print_summary(s: &Summary) {
    let ev = |e: &auxlayer::metrics::LayerEvents| match e.min_interval {
        Some(m) => format!("{} events, smallest interval {m:.4e} s", e.count),
        None => format!("{} events", e.count),
    };
    println!(
        "{} (beta = {}, trigger {}, {}): {}",
        s.name, s.beta, s.trigger, s.method, s.diagnosis
    );
    println!("  physical:  {}", ev(&s.events.physical));
    println!("  auxiliary: {}", ev(&s.events.auxiliary));
    let tail = s
        .final_state
        .max_abs_error_last_tenth
        .map_or("n/a (the run stopped before it)".to_string(), |v| {
            format!("{v:.6}")
        });
    println!(
        "  final x_avg = {:.6}, x0 - x_avg = {:.6}, max |x_i - x0| over the last tenth = {tail}",
        s.final_state.x_avg, s.final_state.leader_minus_avg
    );
    if let (Some(bx), Some(bz)) = (s.bounds.miet_physical, s.bounds.miet_auxiliary) {
        match (s.trigger.as_str(), s.bounds.miet_static_direct) {
            ("periodic", _) => println!("  inter-event time: the period, {bx:.4e} s"),
            ("static", Some(direct)) => println!(
                "  MIET bounds (with observed M_x = {:.4}, M_z = {:.4}): direct {direct:.4e} s (sound); the appendix's formula gives {bx:.4e} s (not sound in general)",
                s.bounds.observed_max_dx, s.bounds.observed_max_dz
            ),
            _ => println!(
                "  MIET bounds (Theorem 2, with observed M_x = {:.4}, M_z = {:.4}): physical {bx:.4e} s, auxiliary {bz:.4e} s",
                s.bounds.observed_max_dx, s.bounds.observed_max_dz
            ),
        }
    }
    for c in &s.conditions {
        println!(
            "  [{}] {}: {}",
            if c.holds { " ok " } else { "FAIL" },
            c.name,
            c.detail
        );
    }
}

/// Writes the plots of a run (`states`, and `events` when there are any) as PNG and SVG.
pub fn write_plots(
    dir: &std::path::Path,
    sc: &Scenario,
    run: &auxlayer::Run,
    summary: &Summary,
) -> Result<Vec<std::path::PathBuf>> {
    let mut files = Vec::new();
    for (stem, fig) in figures::run_figures(sc, run, summary) {
        files.extend(
            auxlayer_plot::save(&fig, &dir.join(stem))
                .with_context(|| format!("drawing {stem} in {}", dir.display()))?,
        );
    }
    Ok(files)
}
