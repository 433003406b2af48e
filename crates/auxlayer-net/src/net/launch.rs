//! One node per layer: the router, a thread and a peer session per node, the start
//! agreed, the nodes joined, the live view and the bare-zenoh probe beside them.

use super::agents::*;
use super::merge::*;
use super::nodes::*;
use super::options::*;
use super::summary::*;
use crate::auth::MasterKey;
use crate::config::NetScenario;
use crate::error::{NetError, Result};
use crate::live::LiveView;
use crate::node::tick_period;
use crate::runtime::{hub_config, node_config, run_node, NodeSpec, Role, Start};
use crate::stats::NodeStats;
use crate::wire::{now_ns, Keys};
use std::io::IsTerminal;
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// Runs every node on loopback and merges their logs (it does not write the outputs;
/// see [`write_outputs`]).
pub fn run_net(ns: NetScenario, opts: &NetOptions) -> Result<NetOutcome> {
    for (r, t) in &opts.restart {
        if !(*t > 0.0 && *t < ns.scenario.t_end) {
            return Err(NetError::Config(format!(
                "--restart {}@{t}s: a restart is at a run time in (0, t_end = {} s): the node would not be running then",
                r.name(),
                ns.scenario.t_end
            )));
        }
    }
    if opts.split_agents {
        return run_net_agents(ns, opts);
    }
    let t0 = Instant::now();
    crate::runtime::fits_in_a_message(&ns.scenario, &ns.network)?;
    let sc = Arc::new(ns.scenario);
    let net = ns.network.clone();
    let keys = Keys::new(opts.run.as_deref().unwrap_or(&sc.name));
    let endpoint = match &opts.listen {
        Some(e) => e.clone(),
        None => format!("tcp/127.0.0.1:{}", free_port()?),
    };
    let router = zenoh::open(hub_config(&endpoint)?)
        .wait()
        .map_err(NetError::zenoh(format!("opening the router on {endpoint}")))?;
    let master = match &opts.key {
        Some(k) => k.clone(),
        None => {
            MasterKey::generate().map_err(|e| NetError::Config(format!("generating a key: {e}")))?
        }
    };
    let _claim = OutLock::claim(&opts.out)?;
    let log_dir = opts.out.join("nodes");
    if log_dir.exists() {
        std::fs::remove_dir_all(&log_dir).map_err(NetError::io("clear", &log_dir))?;
    }
    let mut roles = vec![Role::Physical, Role::Auxiliary];
    let ns_check = NetScenario {
        scenario: auxlayer::Scenario::from_file(sc.file.clone(), &sc.name)?,
        network: net.clone(),
        text: ns.text.clone(),
    };
    if has_attacker(&ns_check) {
        roles.push(Role::Attacker);
    }
    for (r, _) in &opts.restart {
        if !roles.contains(r) {
            return Err(NetError::Config(format!(
                "--restart {}: this run has no {} node",
                r.name(),
                r.name()
            )));
        }
    }
    // Live view, fed by the status messages through the router's own session.
    let view = Arc::new(Mutex::new(LiveView::for_agents(sc.agents())));
    let _status_sub = subscribe_view(&router, &keys, &view)?;
    let _feed_sub = match &opts.feed {
        Some(sink) => Some(crate::feed::subscribe(&router, keys.feed("*"), sink)?),
        None => None,
    };
    let (ready_tx, ready_rx) = mpsc::channel();
    let mut start_txs = Vec::new();
    let start_ns = Arc::new(Mutex::new(0u64));
    let mut handles = Vec::new();
    for &role in &roles {
        let (stx, srx) = mpsc::channel();
        start_txs.push(stx);
        let restart = opts.restart.iter().find(|(r, _)| *r == role).map(|r| r.1);
        let make = {
            let sc = sc.clone();
            let net = net.clone();
            let keys = keys.clone();
            let master = master.clone();
            let log_dir = log_dir.clone();
            let endpoint = endpoint.clone();
            move |start: Start, stop_at: Option<f64>, resume: bool| -> Result<NodeSpec> {
                Ok(NodeSpec {
                    role,
                    scenario: sc.clone(),
                    net: net.clone(),
                    keys: keys.clone(),
                    // The attacker holds no key: it knows only the wire.
                    master: (role != Role::Attacker).then(|| master.clone()),
                    zenoh: node_config(&endpoint)?,
                    log_dir: log_dir.clone(),
                    start,
                    stop_at,
                    resume,
                })
            }
        };
        let first = make(
            Start::Handshake {
                ready: ready_tx.clone(),
                start: srx,
            },
            restart,
            false,
        )?;
        let start_ns = start_ns.clone();
        let downtime = opts.downtime.unwrap_or(0.5);
        let scale = net.time_scale;
        handles.push(std::thread::spawn(move || -> Result<NodeStats> {
            let stats = run_node(first)?;
            if restart.is_none() {
                return Ok(stats);
            }
            std::thread::sleep(Duration::from_secs_f64(downtime / scale));
            let at = *start_ns.lock().expect("start lock");
            run_node(make(Start::At(at), None, true)?)
        }));
    }
    drop(ready_tx);
    let mut startup_s: f64 = 0.0;
    for _ in &roles {
        match ready_rx.recv_timeout(Duration::from_secs(60)) {
            Ok((_, s)) => startup_s = startup_s.max(s),
            Err(_) => break,
        }
    }
    let ready_at = t0.elapsed().as_secs_f64();
    let start = now_ns() + 20_000_000;
    *start_ns.lock().expect("start lock") = start;
    for tx in &start_txs {
        let _ = tx.send(start);
    }
    let probe = start_probe(
        node_config(&endpoint)?,
        node_config(&endpoint)?,
        &keys,
        &sc,
        &net,
    );
    let live = opts.live && std::io::stderr().is_terminal();
    let results = join_nodes(handles, live.then_some(&*view))?;
    let baseline = probe.and_then(|p| p.finish().ok());
    let _ = router.close().wait();
    let mut stats = Vec::new();
    for r in results {
        stats.push(r?);
    }
    let wall_s = t0.elapsed().as_secs_f64();
    let (run, events) = merge(&sc, &log_dir, tick_period(&sc, &net))?;
    let mut base = auxlayer::metrics::summarize(&sc, &run);
    base.method = nodes_method(tick_period(&sc, &net));
    let mut summary = serde_json::to_value(&base).expect("summary serializes");
    let mut network = network_section(
        &stats,
        &net,
        startup_s.max(ready_at),
        wall_s,
        tick_period(&sc, &net),
        opts,
    );
    add_baseline(&mut network, baseline.as_ref());
    let median_latency_s = median_latency_s(&stats, net.time_scale);
    let prediction = prediction(
        &ns.text,
        &sc,
        &run,
        tick_period(&sc, &net),
        median_latency_s,
    )?;
    summary["network"] = network;
    summary["prediction"] = prediction;
    Ok(NetOutcome {
        run,
        summary,
        base,
        events,
        wall_s,
        startup_s: ready_at,
        clock: Some((start, net.time_scale)),
    })
}
