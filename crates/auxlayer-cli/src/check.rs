//! `auxlayer check`.
use crate::cli::CheckArgs;
use anyhow::Result;
use auxlayer::robustness::{graph_report, GraphReport};
use auxlayer::theory::{self, design_report, DesignReport};
use auxlayer::Scenario;
use auxlayer_paper::check_text::{format_graph, format_report};
use serde::Serialize;
use std::process::ExitCode;

#[derive(Serialize)]
struct CheckJson<'a> {
    #[serde(flatten)]
    report: &'a DesignReport,
    graph: &'a GraphReport,
    /// With `--observed`: the largest `||d||` of the run the observed conditions used.
    #[serde(skip_serializing_if = "Option::is_none")]
    observed_max_d_norm: Option<f64>,
}

/// The note on what `check` did not check without `--observed`.
pub fn not_checked_note(names: &[String]) -> String {
    format!(
        "not checked here: {}: these conditions need the attack's size along a run; `auxlayer run` checks them against the run's max ||d|| (and may fail where check passes), `check --observed` simulates the scenario (no files written) and checks them too, and --strict then counts them",
        names.join("; ")
    )
}

/// Runs `auxlayer check`.
pub fn check(a: &CheckArgs) -> Result<ExitCode> {
    let sc = match Scenario::from_path(&a.file, &a.overrides.set) {
        Ok(sc) => sc,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(1));
        }
    };
    if let Err(e) = crate::check_network(&sc, &a.file) {
        eprintln!("error: {e}");
        return Ok(ExitCode::from(1));
    }
    if !sc.file.implied.is_empty() {
        let sections: Vec<String> = sc.file.implied.iter().map(|s| format!("[{s}]")).collect();
        eprintln!(
            "note: {} not given (protocol.kind = {:?} does not use them): the design report below is of the placeholders beta = 1, design = \"mirror\", trigger continuous",
            sections.join(" and "),
            sc.protocol.kind
        );
    }
    let mut report = design_report(&sc);
    let graph = graph_report(&sc);
    let unchecked = theory::observed_only(&sc);
    let mut observed = None;
    if a.observed && !unchecked.is_empty() {
        crate::common::interrupt_on_ctrl_c();
        let run = auxlayer::simulate(&sc);
        if !run.termination.completed() {
            eprintln!(
                "note: the run for --observed stopped early ({}): max ||d|| is of what was simulated",
                run.termination.describe()
            );
        }
        let d = run.observed.max_d_norm;
        report.conditions = theory::conditions(&sc, Some(d));
        observed = Some(d);
    }
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&CheckJson {
                report: &report,
                graph: &graph,
                observed_max_d_norm: observed,
            })?
        );
    } else {
        print!("{}", format_report(&report));
        print!("{}", format_graph(&graph));
        if let Some(d) = observed {
            println!("observed: max ||d|| = {d:.6} along the run (as `auxlayer run` takes it)");
        }
    }
    if observed.is_none() && !unchecked.is_empty() {
        let note = not_checked_note(&unchecked);
        if a.json {
            eprintln!("note: {note}");
        } else {
            println!("{note}");
        }
    }
    let failed = report.conditions.iter().filter(|c| !c.holds).count();
    if failed > 0 {
        eprintln!(
            "{failed} theorem condition(s) fail{}",
            if a.strict {
                ""
            } else {
                " (use --strict to exit 1 on them)"
            }
        );
        if a.strict {
            return Ok(ExitCode::from(1));
        }
    }
    Ok(ExitCode::SUCCESS)
}
