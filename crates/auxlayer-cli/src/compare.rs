//! `auxlayer compare`, and `auxlayer run` of a single-layer protocol.
use crate::cli::{CompareArgs, RunArgs};
use anyhow::{Context, Result};
use auxlayer::compare::{
    compare as run_all, continuous_links, default_kinds, table, Outcome, CONTINUOUS, LINK_COUNTS,
};
use auxlayer::single::{simulate_single, write_single, SingleRun, SingleSummary};
use auxlayer::Scenario;
use auxlayer_paper::against::{band_note, error_panel};
use auxlayer_paper::figures::{state_unit, unit_suffix, TIME};
use auxlayer_plot::{number, Figure, Legend, Panel, Series};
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
                        ", smallest interval of one agent {} s",
                        number(m)
                    ))
            );
        }
        println!(
            "  final x_avg = {}, max |x_i - x0| = {}; a follower used an attacked value {} s of {} s",
            number(s.final_state.x_avg),
            number(s.final_state.max_abs_error),
            number(s.stats.trusted_compromised_s),
            number(sc.t_end)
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
            "warning: recording stopped at t = {} s: trajectory.csv reached [output] max_bytes = {} bytes (the run went on)",
            number(t),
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
    let unit = state_unit(sc);
    let mut panel = Panel::new(format!("physical state x_i [{unit}]")).legend(Legend::Right);
    for (c, &i) in run.agents.iter().enumerate().take(12) {
        let y: Vec<f64> = run.rows.iter().map(|r| r[c]).collect();
        panel = panel.series(Series::line(format!("x{}", i + 1), run.t.clone(), y).color(c));
    }
    let panel = panel.hline(
        sc.leader,
        format!("leader x0 = {}{}", number(sc.leader), unit_suffix(unit)),
    );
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
    let y_label = format!("max_i |x_i - x0| [{}]", state_unit(sc));
    let mut panel = error_panel(&y_label, outcomes, band);
    // A band no error comes near is left out of the panel; its title says so.
    if let Some(note) = band_note(outcomes, band) {
        panel = panel.title(note);
    }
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
        Ok(v) if !cell.is_empty() => number(v),
        _ => cell.to_string(),
    }
}

/// The table's rows as a reader sees them (the printed table, `compare.md`): every
/// number in the figures' format, and `link_messages` [`CONTINUOUS`] for a protocol
/// whose links are used at every solver step, as the report writes it (the CSV keeps
/// the count, solver steps times directed links).
fn shown_rows(sc: &Scenario, rows: &[Vec<String>], outcomes: &[Outcome]) -> Vec<Vec<String>> {
    let links = rows[0].iter().position(|h| h == "link_messages");
    let events = rows[0].iter().position(|h| h == "events");
    let counts = rows[0].iter().position(|h| h == LINK_COUNTS);
    rows.iter()
        .enumerate()
        .map(|(k, r)| {
            let mut r: Vec<String> = r.iter().map(|c| shown_number(c)).collect();
            if let Some(o) = k.checked_sub(1).and_then(|i| outcomes.get(i)) {
                for (col, continuous) in [
                    (links, continuous_links(sc, &o.protocol)),
                    (
                        events,
                        auxlayer::compare::continuous_events(sc, &o.protocol),
                    ),
                ] {
                    if let (Some(j), true) = (col, continuous) {
                        r[j] = CONTINUOUS.to_string();
                    }
                }
            }
            // The word `continuous` says it for a reader.
            if let Some(j) = counts {
                r.remove(j);
            }
            r
        })
        .collect()
}

/// The protocols whose `link_messages` read [`CONTINUOUS`].
fn continuous_protocols(sc: &Scenario, outcomes: &[Outcome]) -> Vec<String> {
    outcomes
        .iter()
        .filter(|o| continuous_links(sc, &o.protocol))
        .map(|o| o.protocol.clone())
        .collect()
}

/// Whether ET-W-MSR is among the protocols compared (the notes on the link messages
/// set the others beside its count only then).
fn has_et_w_msr(outcomes: &[Outcome]) -> bool {
    outcomes.iter().any(|o| o.protocol == "et-w-msr")
}

/// What the word [`CONTINUOUS`] under `link_messages` means, for the protocols `names`;
/// `et_w_msr`: ET-W-MSR is compared too, and the note says why its count is another
/// kind of number.
fn continuous_note(names: &[String], et_w_msr: bool) -> String {
    format!(
        "\"{CONTINUOUS}\" under link_messages ({}): these protocols use every physical link at every solver step, so their count (compare.csv: solver steps times directed links) is set by the integrator's step, not by the protocol{}",
        names.join(", "),
        if et_w_msr {
            ", and is not comparable with ET-W-MSR's, one value per broadcast and neighbour"
        } else {
            ": it is no count of transmissions"
        }
    )
}

/// What the word [`CONTINUOUS`] under `events` means, when the auxiliary layer is among
/// the protocols and its layers are coupled continuously.
fn continuous_events_note(sc: &Scenario, outcomes: &[Outcome]) -> Option<String> {
    outcomes
        .iter()
        .any(|o| auxlayer::compare::continuous_events(sc, &o.protocol))
        .then(|| format!("\"{CONTINUOUS}\" under events (auxiliary): [trigger] kind = \"continuous\" couples the layers at every solver step, so there is no event-triggered transmission to count (compare.csv: an empty cell)"))
}

fn markdown(sc: &Scenario, shown: &[Vec<String>], outcomes: &[Outcome], band: f64) -> String {
    let continuous = continuous_protocols(sc, outcomes);
    let mut s = format!(
        "# {}: protocols compared\n\nSame graph, attack, initial state, horizon ({} s) and solver. \
`final_error` and `mean_error_last_tenth`: `max_i |x_i - x0|`; `settle_time`: from when it stays within {}. \
`events`: event-triggered transmissions; `link_messages`: values sent between neighbours{}{}. \
W-MSR's f = {}{}.\n\n",
        sc.name,
        number(sc.t_end),
        number(band),
        if has_et_w_msr(outcomes) {
            " (ET-W-MSR: one per broadcast and neighbour)"
        } else {
            ""
        },
        if continuous.is_empty() {
            String::new()
        } else {
            format!("; {}", continuous_note(&continuous, has_et_w_msr(outcomes)))
        } + &continuous_events_note(sc, outcomes).map_or(String::new(), |n| format!("; {n}")),
        sc.protocol.f,
        if sc.protocol.f_given { "" } else { " (not given: the default)" }
    );
    for (k, r) in shown.iter().enumerate() {
        let cells: Vec<String> = r.iter().map(|c| c.replace('|', "\\|")).collect();
        s += &format!("| {} |\n", cells.join(" | "));
        if k == 0 {
            s += &format!("|{}\n", "---|".repeat(r.len()));
        }
    }
    s
}

/// Runs `auxlayer compare`.
/// The note on the agents W-MSR may leave with nothing to use: those with at most `f`
/// neighbours (as `auxlayer check` reports them), or `None`.
fn few_neighbours_note(sc: &Scenario) -> Option<String> {
    let f = sc.protocol.f;
    let agents = auxlayer::robustness::agents_at_most_neighbours(&sc.graph, f);
    let who = match agents.len() {
        0 => return None,
        n if n == sc.agents() => "every agent has".to_string(),
        1 => format!("agent {} has", agents[0]),
        n => {
            let shown: Vec<String> = agents.iter().take(20).map(|a| a.to_string()).collect();
            let more = if n > 20 { ", ..." } else { "" };
            format!("agents {}{more} have", shown.join(", "))
        }
    };
    let (they, them) = if agents.len() == 1 {
        ("it receives", "it at its initial state")
    } else {
        ("they receive", "them at their initial states")
    };
    Some(format!(
        "with f = {f}, {who} at most f neighbours: W-MSR may discard all {they} (the leader's link aside) and keep {them}; `auxlayer check` gives the graph's robustness"
    ))
}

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
        crate::usage!("--protocols is empty: expected a list such as auxiliary,w-msr,none");
    }
    // A name no protocol has is a flag value not of its form: a usage error (exit 2),
    // said before any protocol runs.
    let known = auxlayer::protocol::known_names();
    if let Some(k) = kinds.iter().find(|k| !known.contains(k)) {
        crate::usage!(
            "--protocols {}: {k:?} is not a protocol: expected a comma-separated list of {}",
            a.protocols.as_deref().unwrap_or_default(),
            known.join(", ")
        );
    }
    let outcomes = run_all(&sc, &kinds, a.band)?;
    let rows = table(&outcomes);
    let shown = shown_rows(&sc, &rows, &outcomes);
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let csv_path = a.out.join("compare.csv");
    let mut w = csv::Writer::from_path(&csv_path)
        .with_context(|| format!("writing {}", csv_path.display()))?;
    for r in &rows {
        w.write_record(r)?;
    }
    w.flush()?;
    let md = a.out.join("compare.md");
    std::fs::write(&md, markdown(&sc, &shown, &outcomes, a.band))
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
        let shown: Vec<Vec<String>> = shown
            .into_iter()
            .enumerate()
            .map(|(k, mut r)| {
                if let Some(last) = r.last_mut() {
                    if k > 0 && last != "completed" {
                        *last = "STOPPED EARLY".into();
                    }
                }
                r
            })
            .collect();
        // Widths in characters: a power of ten's superscripts are several bytes each.
        let widths: Vec<usize> = (0..shown[0].len())
            .map(|c| {
                shown
                    .iter()
                    .map(|r| r[c].chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        for r in &shown {
            let cells: Vec<String> = r
                .iter()
                .zip(&widths)
                .map(|(c, w)| format!("{c:>w$}"))
                .collect();
            println!("{}", cells.join("  "));
        }
        let continuous = continuous_protocols(&sc, &outcomes);
        if !continuous.is_empty() {
            eprintln!(
                "note: {}",
                continuous_note(&continuous, has_et_w_msr(&outcomes))
            );
        }
        if let Some(n) = continuous_events_note(&sc, &outcomes) {
            eprintln!("note: {n}");
        }
        if kinds.iter().any(|k| k.contains("w-msr")) {
            if !sc.protocol.f_given {
                eprintln!("note: protocol.f not given: W-MSR uses f = 1");
            }
            if let Some(n) = few_neighbours_note(&sc) {
                eprintln!("note: {n}");
            }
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
