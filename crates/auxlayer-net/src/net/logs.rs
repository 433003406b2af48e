//! The outcome of a deployment whose nodes were started by hand (`auxlayer node`), from
//! the folders they leave side by side (`physical/`, `auxiliary/`, `attacker/`): what
//! `auxlayer merge` writes. The same merge, counters and prediction as `auxlayer net`,
//! without what only a launcher knows (its wall time, the bare-zenoh baseline); the
//! restarts are those the nodes' `start.json` list (a node resumed with `--resume`).

use super::merge::*;
use super::options::*;
use super::summary::*;
use crate::config::NetScenario;
use crate::error::{NetError, Result};
use crate::node::tick_period;
use crate::stats::NodeStats;
use std::path::Path;

/// The nodes whose folders a deployment of one node per layer leaves; the attacker's is
/// there when the run had one.
const NODES: [&str; 3] = ["physical", "auxiliary", "attacker"];

/// Merges the logs of hand-run layer nodes in `log_dir` (each node's `--log`) of the
/// scenario `ns` (validated as `sc`) into the outcome `auxlayer net` gives: the run, its events, and `summary.json` with `network`
/// (the nodes' counters; `wall_s` is the nodes' run time in wall seconds, `startup_s`
/// the slowest node's start-up) and `prediction`.
pub fn merge_logs(ns: &NetScenario, sc: &auxlayer::Scenario, log_dir: &Path) -> Result<NetOutcome> {
    if !ns.scenario.protocol.is_auxiliary() {
        return Err(NetError::Config(format!(
            "protocol.kind = {:?}: merging hand-run nodes is for the auxiliary layer's nodes (physical, auxiliary, attacker); a single-layer protocol's nodes are run by `auxlayer net`",
            ns.scenario.protocol.kind
        )));
    }
    let missing: Vec<String> = ["physical", "auxiliary"]
        .iter()
        .flat_map(|n| {
            ["samples.csv", "events.csv", "stats.json", "final.json"].map(|f| format!("{n}/{f}"))
        })
        .filter(|f| !log_dir.join(f).is_file())
        .collect();
    if !missing.is_empty() {
        let agents = log_dir.join("physical-1").is_dir();
        // A node killed mid-run and not resumed leaves its checkpoint, no final.json.
        let killed: Vec<&str> = ["physical", "auxiliary"]
            .into_iter()
            .filter(|n| {
                let dir = log_dir.join(n);
                !dir.join("final.json").is_file() && dir.join("checkpoint.json").is_file()
            })
            .collect();
        // The right folder, with a node that never ended: say that alone.
        if !killed.is_empty() {
            return Err(NetError::Config(format!(
                "{}: {} missing: {} has a checkpoint.json and no final.json, so it still runs, or it was killed mid-run and not resumed; resume it with `auxlayer node ... --resume` while the run lasts, or run again (merge takes a run whose nodes all ended)",
                log_dir.display(),
                missing.join(", "),
                killed.join(" and ")
            )));
        }
        return Err(NetError::Config(format!(
            "{}: not the logs of a layer node pair: {} missing{}",
            log_dir.display(),
            missing.join(", "),
            if agents {
                " (these are the logs of one node per agent, which `auxlayer net --split agents` merges itself)"
            } else {
                " (give the folder that holds the nodes' physical/ and auxiliary/, their --log)"
            }
        )));
    }
    let net = &ns.network;
    let tick = tick_period(sc, net);
    same_configuration(log_dir, sc, net)?;
    same_agents(log_dir, sc.agents())?;
    let (run, events) = merge(sc, log_dir, tick)?;
    let stats: Vec<NodeStats> = NODES
        .iter()
        .map(|n| log_dir.join(n).join("stats.json"))
        .filter(|p| p.is_file())
        .map(|p| read_json(&p))
        .collect::<Result<_>>()?;
    let start_ns = read_json::<serde_json::Value>(&log_dir.join("physical/start.json"))
        .ok()
        .and_then(|v| v["start_ns"].as_u64());
    let startup_s = stats.iter().map(|s| s.startup_s).fold(0.0, f64::max);
    let wall_s = run.trajectory.t.last().copied().unwrap_or(0.0) / net.time_scale;
    let mut base = auxlayer::metrics::summarize(sc, &run);
    base.method = nodes_method(tick);
    let mut summary = serde_json::to_value(&base).expect("summary serializes");
    let mut network = network_section(&stats, net, startup_s, wall_s, tick, &NetOptions::default());
    network["restarts"] = restarts(log_dir);
    network["merged_from"] = serde_json::json!(log_dir.display().to_string());
    let median = super::nodes::median_latency_s(&stats, net.time_scale);
    summary["network"] = network;
    summary["prediction"] = prediction(&ns.text, sc, &run, tick, median)?;
    Ok(NetOutcome {
        run,
        summary,
        base,
        events,
        wall_s,
        startup_s,
        clock: start_ns.map(|s| (s, net.time_scale)),
    })
}

/// The nodes' resumptions (`--resume`), as their `start.json` list them, in run time:
/// `network.restarts` (`node`, `at`: where the earlier life's log ended, `resumed_at`).
fn restarts(log_dir: &Path) -> serde_json::Value {
    let mut all: Vec<(&str, crate::runtime::Resumption)> = NODES
        .iter()
        .filter_map(|n| Some((*n, crate::runtime::StartFile::read(&log_dir.join(n))?)))
        .flat_map(|(n, f)| f.restarts.into_iter().map(move |r| (n, r)))
        .collect();
    all.sort_by(|a, b| a.1.at.total_cmp(&b.1.at));
    serde_json::json!(all
        .iter()
        .map(|(n, r)| serde_json::json!({"node": n, "at": r.at, "resumed_at": r.resumed_at}))
        .collect::<Vec<_>>())
}

/// Refuses logs of another configuration than the scenario's (merged, they would give a
/// cut-short run called completed, or timing and events measured against the wrong
/// clock): the horizon, the clock rate and the tick rate the nodes saved in `start.json`.
fn same_configuration(
    log_dir: &Path,
    sc: &auxlayer::Scenario,
    net: &crate::config::NetworkConfig,
) -> Result<()> {
    let (t_end, time_scale) = (sc.t_end, net.time_scale);
    let tick_rate = 1.0 / tick_period(sc, net);
    // The tick rate is the scenario's `[hardware] controller_rate` when it has one.
    let rate_key = if sc.hardware.controller_period.is_some() {
        "hardware.controller_rate"
    } else {
        "network.tick_rate"
    };
    let differ = |a: f64, b: f64| (a - b).abs() > 1e-9 * a.abs().max(b.abs());
    let n = auxlayer::number::number;
    let mut wrong = Vec::new();
    for node in ["physical", "auxiliary"] {
        let Ok(v) = read_json::<serde_json::Value>(&log_dir.join(node).join("start.json")) else {
            continue;
        };
        if let Some(r) = v["tick_rate"].as_f64().filter(|r| differ(*r, tick_rate)) {
            wrong.push(format!(
                "{node} ran at {rate_key} = {} Hz (here: {} Hz; --set {rate_key}={})",
                n(r),
                n(tick_rate),
                r
            ));
        }
        if let Some(t) = v["t_end"].as_f64().filter(|t| differ(*t, t_end)) {
            wrong.push(format!(
                "{node} ran to t_end = {} (the scenario here: {}; --set t_end={})",
                n(t),
                n(t_end),
                t
            ));
        }
        if let Some(k) = v["time_scale"].as_f64().filter(|k| differ(*k, time_scale)) {
            wrong.push(format!(
                "{node} ran at network.time_scale = {} (here: {}; --set network.time_scale={})",
                n(k),
                n(time_scale),
                k
            ));
        }
    }
    if wrong.is_empty() {
        return Ok(());
    }
    wrong.dedup();
    Err(NetError::Config(format!(
        "{}: these logs are of another configuration than the scenario's: {}; merge with the scenario and the overrides the nodes ran with",
        log_dir.display(),
        wrong.join("; ")
    )))
}

/// Refuses logs of a scenario with another number of agents (a physical node's
/// `samples.csv` has a state column `s<i>` per agent): merged, their columns would be
/// taken for other agents' states.
fn same_agents(log_dir: &Path, agents: usize) -> Result<()> {
    let samples = log_dir.join("physical/samples.csv");
    let text = std::fs::read_to_string(&samples).map_err(NetError::io("read", &samples))?;
    let header = text.lines().next().unwrap_or("");
    let logged = header
        .split(',')
        .filter(|c| {
            c.strip_prefix('s')
                .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
        })
        .count();
    if logged == agents {
        return Ok(());
    }
    Err(NetError::Config(format!(
        "{}: these logs are of a scenario with {logged} agents (physical/samples.csv's columns s1..s{logged}), the scenario here has {agents}: merge with the scenario the nodes ran",
        log_dir.display()
    )))
}
