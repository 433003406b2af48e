//! What a single-layer run writes: `trajectory.csv` (`t`, the recorded agents' `x_i`,
//! any extra states, `tracking_error = max_i |x_i - x0|`, `d_norm`), `events.csv`
//! (`t, agent` of each broadcast, event-triggered protocols), `summary.json`
//! ([`SingleSummary`]) and `scenario.toml`.

use super::SingleRun;
use crate::error::{Error, Result};
use crate::number::number;
use crate::output::{csv_err, io, TimeText};
use crate::scenario::{Method, Scenario};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The summary of a single-layer run (`summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct SingleSummary {
    /// Scenario name.
    pub name: String,
    /// The protocol.
    pub protocol: ProtocolInfo,
    /// Integration method, in words.
    pub method: String,
    /// Why the run ended (`kind`, and its figures).
    pub termination: crate::sim::Termination,
    /// The termination in words.
    pub diagnosis: String,
    /// Time reached.
    pub t_final: f64,
    /// The leader's state.
    pub leader: f64,
    /// Final states and errors.
    pub final_state: FinalState,
    /// Broadcasts (event-triggered protocols).
    pub events: SingleEvents,
    /// Counters.
    pub stats: super::SingleStats,
    /// What was not used of the scenario.
    pub notes: Vec<String>,
}

/// The protocol of a run.
#[derive(Debug, Clone, Serialize)]
pub struct ProtocolInfo {
    /// Its name.
    pub kind: String,
    /// W-MSR's `f`.
    pub f: usize,
    /// Whether `f` was written (else the default 1).
    pub f_given: bool,
}

/// Final states.
#[derive(Debug, Clone, Serialize)]
pub struct FinalState {
    /// `x_i` at `t_final`.
    pub x: Vec<f64>,
    /// Their mean.
    pub x_avg: f64,
    /// `max_i |x_i - x0|` at `t_final`.
    pub max_abs_error: f64,
    /// Mean over the records of the last tenth of the horizon of `max_i |x_i - x0|`.
    pub mean_error_last_tenth: Option<f64>,
}

/// Broadcasts per agent (the physical layer's, as the distributed rule counts them).
#[derive(Debug, Clone, Serialize)]
pub struct SingleEvents {
    /// The physical layer's broadcasts.
    pub physical: AgentCounts,
}

/// Counts per agent.
#[derive(Debug, Clone, Serialize)]
pub struct AgentCounts {
    /// Total after the initial broadcast.
    pub count: u64,
    /// Per agent, in order.
    pub per_agent: Vec<u64>,
    /// Smallest interval between two broadcasts of one agent (`None`: none broadcast).
    pub min_interval: Option<f64>,
}

/// The mean of the tracking error over the records at `t >= 0.9 t_end`.
pub fn mean_last_tenth(t: &[f64], error: &[f64], t_end: f64) -> Option<f64> {
    let tail: Vec<f64> = t
        .iter()
        .zip(error)
        .filter(|(t, _)| **t >= 0.9 * t_end)
        .map(|(_, e)| *e)
        .collect();
    (!tail.is_empty()).then(|| tail.iter().sum::<f64>() / tail.len() as f64)
}

impl SingleSummary {
    /// The summary of `run` of `sc`.
    pub fn of(sc: &Scenario, run: &SingleRun) -> Self {
        let n = sc.agents();
        let x = run.y_final[..n].to_vec();
        let method = match sc.solver.method {
            Method::Euler { dt } => format!("euler, dt = {}", number(dt)),
            Method::Adaptive { rtol, atol } => {
                format!("adaptive, rtol = {}, atol = {}", number(rtol), number(atol))
            }
        };
        let min = run
            .min_interval
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        SingleSummary {
            name: sc.name.clone(),
            protocol: ProtocolInfo {
                kind: run.protocol.clone(),
                f: sc.protocol.f,
                f_given: sc.protocol.f_given,
            },
            method,
            termination: run.termination.clone(),
            diagnosis: run.termination.describe(),
            t_final: run.t_final,
            leader: sc.leader,
            final_state: FinalState {
                x_avg: x.iter().sum::<f64>() / n as f64,
                max_abs_error: run.final_error(sc.leader, n),
                mean_error_last_tenth: mean_last_tenth(&run.t, &run.tracking, sc.t_end),
                x,
            },
            events: SingleEvents {
                physical: AgentCounts {
                    count: run.broadcasts(),
                    per_agent: run.per_agent.clone(),
                    min_interval: min.is_finite().then_some(min),
                },
            },
            stats: run.stats,
            notes: notes(sc, &run.protocol),
        }
    }
}

/// What the scenario gives that `protocol` does not use.
pub fn notes(sc: &Scenario, protocol: &str) -> Vec<String> {
    let given: Vec<&str> = ["auxiliary", "trigger"]
        .into_iter()
        .filter(|s| !sc.file.implied.iter().any(|i| i == s))
        .collect();
    let mut v = Vec::new();
    if !given.is_empty() {
        let sections: Vec<String> = given.iter().map(|s| format!("[{s}]")).collect();
        v.push(format!(
            "{} {} not used by protocol {protocol:?} (one layer, no virtual agents)",
            sections.join(" and "),
            if given.len() > 1 { "are" } else { "is" }
        ));
    }
    if protocol.contains("w-msr") && !sc.protocol.f_given {
        v.push("protocol.f not given: W-MSR uses f = 1".into());
    }
    v
}

/// Writes the files of a single-layer run into `dir`.
pub fn write_single(
    dir: &Path,
    sc: &Scenario,
    run: &SingleRun,
    summary: &SingleSummary,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let time = TimeText::of(sc);
    let path = dir.join("trajectory.csv");
    let mut w = csv::Writer::from_path(&path).map_err(csv_err(&path))?;
    let mut header = vec!["t".to_string()];
    header.extend(run.agents.iter().map(|i| format!("x{}", i + 1)));
    header.extend(sc.dynamics.extra_names());
    header.extend(["tracking_error".to_string(), "d_norm".to_string()]);
    w.write_record(&header).map_err(csv_err(&path))?;
    for (k, t) in run.t.iter().enumerate() {
        let mut rec = vec![time.format(*t)];
        rec.extend(run.rows[k].iter().map(|v| format!("{v}")));
        rec.push(format!("{}", run.tracking[k]));
        rec.push(format!("{}", run.d_norm[k]));
        w.write_record(&rec).map_err(csv_err(&path))?;
    }
    w.flush().map_err(io(&path))?;
    let mut files = vec![path];
    let events = dir.join("events.csv");
    if sc.output.events && sc.protocol.single().and_then(|p| p.broadcast()).is_some() {
        let mut w = csv::Writer::from_path(&events).map_err(csv_err(&events))?;
        w.write_record(["t", "layer", "agent"])
            .map_err(csv_err(&events))?;
        for (t, j) in &run.events {
            w.write_record([time.format(*t), "physical".into(), (j + 1).to_string()])
                .map_err(csv_err(&events))?;
        }
        w.flush().map_err(io(&events))?;
        files.push(events);
    } else if events.exists() {
        std::fs::remove_file(&events).map_err(io(&events))?;
    }
    let sum = dir.join("summary.json");
    let json = serde_json::to_string_pretty(summary).expect("summary serializes");
    std::fs::write(&sum, json + "\n").map_err(io(&sum))?;
    files.push(sum);
    let scen = dir.join("scenario.toml");
    let text = toml::to_string(&sc.file).map_err(|e| Error::Io {
        path: scen.clone(),
        cause: std::io::Error::other(e.to_string()),
    })?;
    std::fs::write(&scen, text).map_err(io(&scen))?;
    files.push(scen);
    Ok(files)
}
