//! `auxlayer check`.
use crate::cli::CheckArgs;
use anyhow::Result;
use auxlayer::robustness::{graph_report, GraphReport};
use auxlayer::theory::{design_report, DesignReport};
use auxlayer::Scenario;
use auxlayer_paper::check_text::{format_graph, format_report};
use serde::Serialize;
use std::process::ExitCode;

#[derive(Serialize)]
struct CheckJson<'a> {
    #[serde(flatten)]
    report: &'a DesignReport,
    graph: &'a GraphReport,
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
    let report = design_report(&sc);
    let graph = graph_report(&sc);
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&CheckJson {
                report: &report,
                graph: &graph,
            })?
        );
    } else {
        print!("{}", format_report(&report));
        print!("{}", format_graph(&graph));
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
