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

/// Whether the scenario runs a W-MSR protocol, whose graph conditions then count.
fn runs_w_msr(sc: &Scenario) -> bool {
    matches!(sc.protocol.kind.as_str(), "w-msr" | "et-w-msr")
}

/// The W-MSR graph conditions that fail and count for this scenario: none unless it
/// runs W-MSR; then the fault-free one, and the one with faults when the scenario
/// attacks.
fn w_msr_failures(sc: &Scenario, g: &GraphReport) -> Vec<&'static str> {
    if !runs_w_msr(sc) {
        return Vec::new();
    }
    let mut failed = Vec::new();
    if g.w_msr.holds_without_faults == Some(false) {
        failed.push("without faults");
    }
    if !sc.attack.is_zero() && g.w_msr.holds_with_faults == Some(false) {
        failed.push("with faults");
    }
    failed
}

/// What the W-MSR lines of the graph report mean for this scenario's verdict, when any
/// of them fails.
fn w_msr_verdict_line(sc: &Scenario, g: &GraphReport, strict: bool) -> Option<String> {
    let any_fails =
        g.w_msr.holds_without_faults == Some(false) || g.w_msr.holds_with_faults == Some(false);
    if !any_fails {
        return None;
    }
    if !runs_w_msr(sc) {
        return Some(format!(
            "  (protocol.kind = {:?}: the W-MSR lines are for comparison (`auxlayer compare`); they do not count toward the verdict)",
            sc.protocol.kind
        ));
    }
    let counted = w_msr_failures(sc, g);
    Some(if counted.is_empty() {
        "  (the scenario attacks no agent: the W-MSR condition with faults does not count)".into()
    } else {
        format!(
            "  protocol.kind = {:?} runs W-MSR: the condition{} {} count{}{}",
            sc.protocol.kind,
            if counted.len() > 1 { "s" } else { "" },
            counted.join(" and "),
            if counted.len() > 1 { "" } else { "s" },
            if strict {
                " (--strict: exit 1)"
            } else {
                " (use --strict to exit 1 on it)"
            }
        )
    })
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
    if let Err(e) = crate::check_network(&sc, &a.file, &a.overrides.set) {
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
        if let Some(line) = w_msr_verdict_line(&sc, &graph, a.strict) {
            println!("{line}");
        }
        if let Some(d) = observed {
            println!(
                "observed: max ||d|| = {} along the run (as `auxlayer run` takes it)",
                auxlayer::number::number(d)
            );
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
    let failed =
        report.conditions.iter().filter(|c| !c.holds).count() + w_msr_failures(&sc, &graph).len();
    if failed > 0 {
        eprintln!(
            "{failed} condition(s) fail{}",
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
