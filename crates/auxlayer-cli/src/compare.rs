//! `auxlayer compare`, and `auxlayer run` of a single-layer protocol.
use crate::cli::{CompareArgs, RunArgs};
use anyhow::{Context, Result};
use auxlayer::compare::{compare as run_all, default_kinds, table, Outcome};
use auxlayer::single::{simulate_single, write_single, SingleRun, SingleSummary};
use auxlayer::Scenario;
use auxlayer_paper::against::error_panel;
use auxlayer_paper::figures::TIME;
use auxlayer_plot::{Figure, Legend, Panel, Series};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `auxlayer run` of a scenario whose `[protocol] kind` is a single-layer protocol.
pub fn run_single(a: &RunArgs, sc: &Scenario) -> Result<ExitCode> {
    let p = sc.protocol.single().expect("a single-layer protocol");
    crate::common::interrupt_on_ctrl_c();
    let run = simulate_single(sc, p.as_ref());
    let summary = SingleSummary::of(sc, &run);
    let mut files = write_single(&a.out, sc, &run, &summary)
        .with_context(|| format!("writing results to {}", a.out.display()))?;
    if !a.no_plots {
        files.extend(plot_single(&a.out, sc, &run)?);
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        let s = &summary;
        println!(
            "{} (protocol {}, f = {}, {}): {}",
            s.name, s.protocol.kind, s.protocol.f, s.method, s.diagnosis
        );
        if p.broadcast().is_some() {
            println!(
                "  broadcasts: {}{}",
                s.events.physical.count,
                s.events
                    .physical
                    .min_interval
                    .map_or(String::new(), |m| format!(
                        ", smallest interval of one agent {m:.4e} s"
                    ))
            );
        }
        println!(
            "  final x_avg = {:.6}, max |x_i - x0| = {:.6e}; a follower used an attacked value {:.3} s of {} s",
            s.final_state.x_avg, s.final_state.max_abs_error, s.stats.trusted_compromised_s, sc.t_end
        );
        for n in &s.notes {
            eprintln!("note: {n}");
        }
    }
    for f in &files {
        eprintln!("  wrote {}", f.display());
    }
    if let Some(t) = run.truncated_at {
        eprintln!(
            "warning: recording stopped at t = {t:.6}: trajectory.csv reached [output] max_bytes = {} bytes (the run went on)",
            sc.output.max_bytes
        );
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

pub(crate) fn plot_single(dir: &Path, sc: &Scenario, run: &SingleRun) -> Result<Vec<PathBuf>> {
    let k = run.agents.len();
    let mut panel = Panel::new("x_i").legend(Legend::Right);
    for (c, &i) in run.agents.iter().enumerate().take(12) {
        let y: Vec<f64> = run.rows.iter().map(|r| r[c]).collect();
        panel = panel.series(Series::line(format!("x{}", i + 1), run.t.clone(), y).color(c));
    }
    let panel = panel.hline(sc.leader, format!("x0 = {:.4}", sc.leader));
    let title = format!(
        "{}: protocol {}{} ({} agents{})",
        sc.name,
        run.protocol,
        if run.protocol.contains("w-msr") {
            format!(", f = {}", sc.protocol.f)
        } else {
            String::new()
        },
        sc.agents(),
        if k > 12 { ", 12 drawn" } else { "" }
    );
    let fig = Figure::new(title, TIME).panel(panel);
    auxlayer_plot::save(&fig, &dir.join("states"))
        .with_context(|| format!("drawing states in {}", dir.display()))
}

fn plot_compare(
    dir: &Path,
    sc: &Scenario,
    outcomes: &[Outcome],
    band: f64,
) -> Result<Vec<PathBuf>> {
    let panel = error_panel("max_i |x_i - x0|", outcomes, band);
    let fig = Figure::new(
        format!("{}: tracking error under each protocol", sc.name),
        TIME,
    )
    .panel(panel);
    auxlayer_plot::save(&fig, &dir.join("compare"))
        .with_context(|| format!("drawing compare in {}", dir.display()))
}

/// A cell as a reader sees it: a number in the figures' and tables' format
/// (`auxlayer_plot::number`), anything else as it is. The CSV keeps every digit.
fn shown_number(cell: &str) -> String {
    match cell.parse::<f64>() {
        Ok(v) if !cell.is_empty() => auxlayer_plot::number(v),
        _ => cell.to_string(),
    }
}

fn markdown(sc: &Scenario, rows: &[Vec<String>], band: f64) -> String {
    let mut s = format!(
        "# {}: protocols compared\n\nSame graph, attack, initial state, horizon ({} s) and solver. \
`final_error` and `mean_error_last_tenth`: `max_i |x_i - x0|`; `settle_time`: from when it stays within {band}. \
`events`: event-triggered transmissions; `link_messages`: values sent between neighbours \
(continuous links: one per directed link and step; ET-W-MSR: one per broadcast and neighbour). \
W-MSR's f = {}{}.\n\n",
        sc.name,
        sc.t_end,
        sc.protocol.f,
        if sc.protocol.f_given { "" } else { " (not given: the default)" }
    );
    for (k, r) in rows.iter().enumerate() {
        let cells: Vec<String> = r
            .iter()
            .map(|c| shown_number(c).replace('|', "\\|"))
            .collect();
        s += &format!("| {} |\n", cells.join(" | "));
        if k == 0 {
            s += &format!("|{}\n", "---|".repeat(r.len()));
        }
    }
    s
}

/// Runs `auxlayer compare`.
pub fn compare(a: &CompareArgs) -> Result<ExitCode> {
    let sc = Scenario::from_path(&a.file, &a.overrides.set)?;
    if !(a.band.is_finite() && a.band > 0.0) {
        anyhow::bail!("--band {}: expected a positive number", a.band);
    }
    let kinds = match &a.protocols {
        Some(list) => list
            .split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect(),
        None => default_kinds(),
    };
    if kinds.is_empty() {
        anyhow::bail!("--protocols is empty: expected a list such as auxiliary,w-msr,none");
    }
    let outcomes = run_all(&sc, &kinds, a.band)?;
    let rows = table(&outcomes);
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let csv_path = a.out.join("compare.csv");
    let mut w = csv::Writer::from_path(&csv_path)
        .with_context(|| format!("writing {}", csv_path.display()))?;
    for r in &rows {
        w.write_record(r)?;
    }
    w.flush()?;
    let md = a.out.join("compare.md");
    std::fs::write(&md, markdown(&sc, &rows, a.band))
        .with_context(|| format!("writing {}", md.display()))?;
    let mut files = vec![csv_path, md];
    if !a.no_plots {
        files.extend(plot_compare(&a.out, &sc, &outcomes, a.band)?);
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&outcomes)?);
    } else {
        // The termination column in a word (its reason follows on stderr), so that a
        // run that stopped early is not read as a result.
        let shown: Vec<Vec<String>> = rows
            .iter()
            .enumerate()
            .map(|(k, r)| {
                let mut r: Vec<String> = r.iter().map(|c| shown_number(c)).collect();
                if let Some(last) = r.last_mut() {
                    if k > 0 && last != "completed" {
                        *last = "STOPPED EARLY".into();
                    }
                }
                r
            })
            .collect();
        let widths: Vec<usize> = (0..shown[0].len())
            .map(|c| shown.iter().map(|r| r[c].len()).max().unwrap_or(0))
            .collect();
        for r in &shown {
            let cells: Vec<String> = r
                .iter()
                .zip(&widths)
                .map(|(c, w)| format!("{c:>w$}"))
                .collect();
            println!("{}", cells.join("  "));
        }
        if !sc.protocol.f_given && kinds.iter().any(|k| k.contains("w-msr")) {
            eprintln!("note: protocol.f not given: W-MSR uses f = 1");
        }
    }
    for f in &files {
        eprintln!("  wrote {}", f.display());
    }
    let stopped: Vec<&Outcome> = outcomes
        .iter()
        .filter(|o| !o.termination.completed())
        .collect();
    for o in &stopped {
        eprintln!(
            "error: protocol {} stopped early: {}",
            o.protocol,
            o.termination.describe()
        );
    }
    Ok(if stopped.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(3)
    })
}
