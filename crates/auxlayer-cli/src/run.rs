//! `auxlayer run`.
use crate::cli::RunArgs;
use crate::common::{interrupt_on_ctrl_c, print_summary_and_caveat, write_plots};
use anyhow::{Context, Result};
use auxlayer::metrics::summarize;
use auxlayer::number::number;
use auxlayer::sim::Observer;
use auxlayer::{output, simulate_with, Scenario};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::process::ExitCode;

/// A progress bar over simulated time on stderr, shown once a run has taken a second
/// (hidden when standard error is not a terminal).
pub struct Progress {
    bar: ProgressBar,
    started: std::time::Instant,
    shown: std::cell::Cell<bool>,
}

impl Progress {
    /// A bar for a horizon of `t_end` seconds.
    pub fn new(t_end: f64, label: &str) -> Self {
        let bar = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix} [{bar:40}] t = {msg} s ({elapsed}, about {eta} left)",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar.set_prefix(label.to_string());
        bar.set_message(format!("0 / {t_end}"));
        Progress {
            bar,
            started: std::time::Instant::now(),
            shown: std::cell::Cell::new(false),
        }
    }
}

/// Progress of one simulation.
pub struct RunProgress<'a> {
    p: &'a Progress,
    t_end: f64,
}

impl Observer for RunProgress<'_> {
    fn progress(&mut self, t: f64) {
        let p = self.p;
        if !p.shown.get() && p.started.elapsed().as_secs_f64() >= 1.0 {
            p.shown.set(true);
            p.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        p.bar.set_position((t / self.t_end * 1000.0) as u64);
        p.bar.set_message(format!("{t:.2} / {}", self.t_end));
    }
}

/// Files a run may write besides the ones it always writes: removed first, so that a
/// reused output directory never mixes the plots of an earlier run with this one's data.
const OPTIONAL_OUTPUTS: &[&str] = &[
    "states.png",
    "states.svg",
    "events.png",
    "events.svg",
    "plane.png",
    "plane.svg",
    "angles.png",
    "angles.svg",
    "robots.gif",
    "robots.csv",
];

fn remove_stale_outputs(dir: &std::path::Path) -> Result<()> {
    for name in OPTIONAL_OUTPUTS {
        let p = dir.join(name);
        if p.is_file() {
            std::fs::remove_file(&p)
                .with_context(|| format!("removing the stale {}", p.display()))?;
        }
    }
    Ok(())
}

/// The cost of one Euler step per agent or edge, nanoseconds: a low and a high figure
/// (measured here from 2.7 ns on the paper's 5 agents to 14-16 ns on rings and
/// geometric graphs of 10^5 agents, `BENCHMARKS.md`); used only for the rough estimate
/// below.
const NS_PER_UNIT: (f64, f64) = (3.0, 20.0);

/// A note on the work of a long Euler run, printed before it starts: its steps, its
/// size, and a rough range of its duration, with the keys that bound it. `None` for a
/// run expected under ten seconds (and for adaptive runs, whose steps are not known in
/// advance: their progress bar shows the time left).
pub fn work_note(sc: &Scenario) -> Option<String> {
    let auxlayer::sim::Method::Euler { dt } = sc.solver.method else {
        return None;
    };
    let steps = sc.t_end / dt;
    let units = (sc.agents() + sc.graph.edges().len()) as f64;
    let (lo, hi) = (
        steps * units * NS_PER_UNIT.0 * 1e-9,
        steps * units * NS_PER_UNIT.1 * 1e-9,
    );
    (lo >= 10.0).then(|| {
        format!(
            "note: {steps} Euler steps (t_end / solver.dt) over {} agents and {} edges: roughly {} to {} here; solver.max_wall_s = {} s bounds it, Ctrl-C stops it and writes what was simulated",
            sc.agents(),
            sc.graph.edges().len(),
            duration(lo),
            duration(hi),
            sc.solver.max_wall_s,
            steps = number(steps)
        )
    })
}

/// `s` seconds as text in the largest fitting unit.
fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// Runs `auxlayer run`.
pub fn run(a: &RunArgs) -> Result<ExitCode> {
    let sc = Scenario::from_path(&a.file, &a.overrides.set)?;
    // A file may carry the settings of both methods; one set on the command line for
    // the method not in use is said.
    let (method, other, unused): (&str, &str, &[&str]) = match sc.solver.method {
        auxlayer::scenario::Method::Adaptive { .. } => ("adaptive", "euler", &["solver.dt"]),
        auxlayer::scenario::Method::Euler { .. } => {
            ("euler", "adaptive", &["solver.rtol", "solver.atol"])
        }
    };
    for key in unused {
        let given = a
            .overrides
            .set
            .iter()
            .any(|o| o.split_once('=').is_some_and(|(k, _)| k.trim() == *key));
        if given {
            eprintln!(
                "note: --set {key} has no effect with solver.method = \"{method}\" (add --set solver.method={other})"
            );
        }
    }
    // Refused before the simulation, not after it.
    if a.out.exists() && !a.out.is_dir() {
        anyhow::bail!(
            "--out {}: is a file, not a folder; give a folder for the run's outputs",
            a.out.display()
        );
    }
    #[cfg(feature = "net")]
    if let Some(pid) = auxlayer_net::net::OutLock::holder(&a.out) {
        anyhow::bail!(
            "--out {}: auxlayer net (process {pid}) is writing to this folder; give this run another --out",
            a.out.display()
        );
    }
    crate::check_network(&sc, &a.file, &a.overrides.set).map_err(anyhow::Error::msg)?;
    if !sc.protocol.is_auxiliary() {
        return crate::compare::run_single(a, &sc);
    }
    let estimate = output::estimated_trajectory_bytes(&sc);
    if estimate > sc.output.max_bytes {
        anyhow::bail!(
            "trajectory.csv would take about {} MB on the {} grid alone (every {} s), more than [output] max_bytes = {} bytes ({} MB); record fewer agents ([output] agents = [1, 2, 3]), a coarser grid (record_dt), or raise max_bytes",
            megabytes(estimate),
            // The key the file or an override gave it under.
            if sc.file.output.record_dt.is_some() {
                "output.record_dt"
            } else {
                "solver.record_dt"
            },
            auxlayer::number::number(sc.solver.record_dt),
            sc.output.max_bytes,
            megabytes(sc.output.max_bytes)
        );
    }
    if estimate > 1 << 30 {
        eprintln!(
            "note: trajectory.csv will take about {} GB; [output] agents and record_dt reduce it",
            auxlayer::number::number((estimate as f64 / 1e8).round() / 10.0)
        );
    }
    // Ctrl-C is caught from here on, before the note that says what it does.
    interrupt_on_ctrl_c();
    if let Some(note) = work_note(&sc) {
        eprintln!("{note}");
    }
    let progress = Progress::new(sc.t_end, &sc.name);
    let run = simulate_with(
        &sc,
        &mut RunProgress {
            p: &progress,
            t_end: sc.t_end,
        },
    );
    progress.bar.finish_and_clear();
    let summary = summarize(&sc, &run);
    remove_stale_outputs(&a.out)?;
    let mut files = output::write_run(&a.out, &sc, &run, &summary)
        .with_context(|| format!("writing results to {}", a.out.display()))?;
    if let Some(path) = crate::mcap::target(a.mcap.as_deref(), &sc, &a.out) {
        let events = auxlayer_ros::number_events(&run);
        let clock = auxlayer_ros::LogClock::Epoch;
        files.push(crate::mcap::write(&path, &sc, &run, &events, clock)?);
    }
    if !a.no_plots {
        files.extend(write_plots(&a.out, &sc, &run, &summary)?);
        // Robot scenarios (the paper's experiment) also get the plane view and animation.
        files.extend(auxlayer_paper::robots::write_robot_outputs(
            &sc, &run, &a.out,
        )?);
    } else {
        // The robots' data is not a plot.
        files.extend(auxlayer_paper::robots::write_robot_csv(&sc, &run, &a.out)?);
    }
    if let Some(t) = run.trajectory.truncated_at {
        eprintln!(
            "warning: recording stopped at t = {t}: trajectory.csv reached [output] max_bytes = {} bytes (the run went on; the summary covers all of it); record fewer agents, set [output] record_events = false, or raise max_bytes",
            sc.output.max_bytes,
            t = number(t)
        );
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
        eprintln!("wrote {} files to {}", files.len(), a.out.display());
    } else {
        print_summary_and_caveat(&summary);
        for f in &files {
            eprintln!("  wrote {}", f.display());
        }
    }
    if run.termination.completed() {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!(
            "error: the run stopped early: {}",
            run.termination.describe()
        );
        Ok(ExitCode::from(3))
    }
}

/// A byte count in megabytes by the number rule (`2800`, `1073.74`, `0.002`).
fn megabytes(bytes: u64) -> String {
    auxlayer::number::number(bytes as f64 / 1e6)
}
