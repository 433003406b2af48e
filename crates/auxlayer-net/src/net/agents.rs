//! `--split agents`: a node per agent of each layer, on zenoh or in memory.

use super::merge::*;
use super::nodes::*;
use super::options::*;
use super::summary::*;
use crate::auth::MasterKey;
use crate::config::NetScenario;
use crate::error::{NetError, Result};
use crate::live::LiveView;
use crate::node::tick_period;
use crate::runtime::{zenoh_config, Start};
use crate::stats::{Latency, NodeStats};
use crate::wire::{now_ns, Keys};
use auxlayer_core::Layer;
use serde_json::json;
use std::io::IsTerminal;
use std::path::Path;
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// `auxlayer net --split agents`: one node (its own zenoh client session, a thread) per
/// agent of each layer, plus the attacker relaying the attacked physical links; the
/// agents' logs merged as for one node per layer, with the agent in the events and
/// `events.<layer>.per_agent` in the summary.
pub(super) fn run_net_agents(ns: NetScenario, opts: &NetOptions) -> Result<NetOutcome> {
    use crate::agent::{check_split, Topology};
    if opts.feed.is_some() {
        return Err(NetError::Config(
            "the live feed (--foxglove) comes from the layer nodes: it needs --split layers".into(),
        ));
    }
    let t0 = Instant::now();
    let sc = Arc::new(ns.scenario);
    check_split(&sc)?;
    // A restarted layer: every agent node of it stops at the time and starts again from
    // its own log; the other nodes keep their last held samples meanwhile.
    let mut restart_at: [Option<f64>; 2] = [None, None];
    for (r, t) in &opts.restart {
        match r.layer() {
            Some(l) => restart_at[l.index()] = Some(*t),
            None => {
                return Err(NetError::Config(format!(
                    "--restart {}@{t}s: with --split agents a restart is of a layer (physical or auxiliary: all of its agent nodes), not of the attacker",
                    r.name()
                )))
            }
        }
    }
    let net = ns.network.clone();
    let keys = Keys::new(opts.run.as_deref().unwrap_or(&sc.name));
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
    let law = Arc::new(sc.law());
    let topo = Arc::new(Topology::of(&law));
    let n = sc.agents();
    let ns_check = NetScenario {
        scenario: auxlayer::Scenario::from_file(sc.file.clone(), &sc.name)?,
        network: net.clone(),
        text: ns.text.clone(),
    };
    let attacker = has_attacker(&ns_check);
    let (per_node, startup_s, ready_at, baseline, start) = match opts.in_memory {
        Some(latency) => {
            if !opts.restart.is_empty() {
                return Err(NetError::Config("--restart needs the networked nodes: the in-memory driver runs every node to the end".into()));
            }
            let per_node = crate::memory::run_agents(
                sc.clone(),
                law,
                &topo,
                &net,
                &keys,
                &master,
                &log_dir,
                attacker,
                latency,
            )?;
            (per_node, 0.0, t0.elapsed().as_secs_f64(), None, None)
        }
        None => agents_on_zenoh(AgentsRun {
            sc: &sc,
            law,
            topo,
            net: &net,
            keys: &keys,
            master: &master,
            log_dir: &log_dir,
            attacker,
            restart_at,
            opts,
            t0,
        })?,
    };
    let wall_s = t0.elapsed().as_secs_f64();
    // Per layer, the agents' counters summed: the layer's traffic as with one node.
    let mut stats: Vec<NodeStats> = Vec::new();
    for layer in Layer::BOTH {
        let mut agg = NodeStats {
            node: layer.name().into(),
            ..NodeStats::default()
        };
        for s in per_node
            .iter()
            .filter(|s| s.node.starts_with(&format!("{}-", layer.name())))
        {
            agg.absorb(s);
            agg.startup_s = agg.startup_s.max(s.startup_s);
        }
        agg.starts = if restart_at[layer.index()].is_some() {
            2
        } else {
            1
        };
        stats.push(agg);
    }
    if let Some(a) = per_node.iter().find(|s| s.node == "attacker") {
        stats.push(a.clone());
    }
    let tick = tick_period(&sc, &net);
    let (run, events) = merge_agents(&sc, &log_dir, tick)?;
    let mut base = auxlayer::metrics::summarize(&sc, &run);
    base.method = nodes_method(tick);
    let mut summary = serde_json::to_value(&base).expect("summary serializes");
    let mut network = network_section(&stats, &net, startup_s.max(ready_at), wall_s, tick, opts);
    add_baseline(&mut network, baseline.as_ref());
    let link_lat = |l: &str| {
        let s = stats_of(&stats, l).expect("both layers");
        let mut v = s.link_rtt_us.clone();
        json!({
            "sent": s.links_sent,
            "lost": s.links_lost,
            "delivered": s.links_delivered,
            "out_of_order": s.link_out_of_order,
            "rejected": s.link_rejected,
            "latency_us": Latency::of(&mut v),
        })
    };
    network["links"] = link_lat("physical");
    network["aux_links"] = link_lat("auxiliary");
    network["split"] = json!({
        "mode": "agents",
        "agents_per_layer": n,
        "nodes": per_node.len(),
        "sessions": per_node.len() + 1,
    });
    network["nodes"] = json!(per_node
        .iter()
        .map(|s| json!({"node": s.node, "startup_s": s.startup_s, "sent": s.sent, "links_sent": s.links_sent}))
        .collect::<Vec<_>>());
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
        clock: start.map(|s| (s, net.time_scale)),
    })
}

/// What [`agents_on_zenoh`] needs.
struct AgentsRun<'a> {
    sc: &'a Arc<auxlayer::Scenario>,
    law: Arc<auxlayer_core::ConsensusLaw>,
    topo: Arc<crate::agent::Topology>,
    net: &'a crate::config::NetworkConfig,
    keys: &'a Keys,
    master: &'a MasterKey,
    log_dir: &'a Path,
    attacker: bool,
    restart_at: [Option<f64>; 2],
    opts: &'a NetOptions,
    t0: Instant,
}

/// `--split agents` on zenoh: a router, one thread and client session per agent node
/// (and the attacker), the start agreed, the nodes joined. Returns every node's counters,
/// the slowest node's start-up, the wall time at which all were ready and the start time.
#[allow(clippy::type_complexity)]
fn agents_on_zenoh(
    r: AgentsRun<'_>,
) -> Result<(
    Vec<NodeStats>,
    f64,
    f64,
    Option<crate::probe::Baseline>,
    Option<u64>,
)> {
    use crate::split::{run_agent, run_attacker, AgentSpec, AttackerSpec};
    let AgentsRun {
        sc,
        law,
        topo,
        net,
        keys,
        master,
        log_dir,
        attacker,
        restart_at,
        opts,
        t0,
    } = r;
    let n = sc.agents();
    let endpoint = match &opts.listen {
        Some(e) => e.clone(),
        None => format!("tcp/127.0.0.1:{}", free_port()?),
    };
    let router = zenoh::open(zenoh_config(
        "router",
        std::slice::from_ref(&endpoint),
        &[],
    )?)
    .wait()
    .map_err(NetError::zenoh(format!("opening the router on {endpoint}")))?;
    let (ready_tx, ready_rx) = mpsc::channel();
    let mut start_txs = Vec::new();
    let mut handles = Vec::new();
    let client = || zenoh_config("client", &[], std::slice::from_ref(&endpoint));
    let view = Arc::new(Mutex::new(LiveView::for_agents(sc.agents())));
    let _status_sub = subscribe_view(&router, keys, &view)?;
    let start_ns = Arc::new(Mutex::new(0u64));
    let downtime = opts.downtime.unwrap_or(0.5);
    for layer in Layer::BOTH {
        for i in 0..n {
            let (stx, srx) = mpsc::channel();
            start_txs.push(stx);
            let restart = restart_at[layer.index()];
            let make = {
                let (sc, law, topo) = (sc.clone(), law.clone(), topo.clone());
                let (net, keys, master) = (net.clone(), keys.clone(), master.clone());
                let (log_dir, endpoint) = (log_dir.to_path_buf(), endpoint.clone());
                move |start: Start, stop_at: Option<f64>, resume: bool| -> Result<AgentSpec> {
                    Ok(AgentSpec {
                        layer,
                        agent: i,
                        scenario: sc.clone(),
                        law: law.clone(),
                        topo: topo.clone(),
                        net: net.clone(),
                        keys: keys.clone(),
                        master: Some(master.clone()),
                        zenoh: zenoh_config("client", &[], std::slice::from_ref(&endpoint))?,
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
            let scale = net.time_scale;
            handles.push(
                std::thread::Builder::new()
                    .name(crate::split::agent_name(layer, i))
                    .stack_size(1 << 20)
                    .spawn(move || -> Result<NodeStats> {
                        let stats = run_agent(first)?;
                        if restart.is_none() {
                            return Ok(stats);
                        }
                        std::thread::sleep(Duration::from_secs_f64(downtime / scale));
                        let at = *start_ns.lock().expect("start lock");
                        run_agent(make(Start::At(at), None, true)?)
                    })
                    .map_err(|e| NetError::Config(format!("cannot start a node thread: {e}")))?,
            );
        }
    }
    if attacker {
        let (stx, srx) = mpsc::channel();
        start_txs.push(stx);
        let spec = AttackerSpec {
            scenario: sc.clone(),
            net: net.clone(),
            keys: keys.clone(),
            zenoh: client()?,
            log_dir: log_dir.to_path_buf(),
            start: Start::Handshake {
                ready: ready_tx.clone(),
                start: srx,
            },
        };
        handles.push(std::thread::spawn(move || run_attacker(spec)));
    }
    drop(ready_tx);
    let mut startup_s: f64 = 0.0;
    for _ in 0..start_txs.len() {
        match ready_rx.recv_timeout(Duration::from_secs(120)) {
            Ok((_, s)) => startup_s = startup_s.max(s),
            Err(_) => break,
        }
    }
    let ready_at = t0.elapsed().as_secs_f64();
    let start = now_ns() + 50_000_000;
    *start_ns.lock().expect("start lock") = start;
    for tx in &start_txs {
        let _ = tx.send(start);
    }
    drop(start_txs);
    let probe = start_probe(client()?, client()?, keys, sc, net);
    let live = opts.live && std::io::stderr().is_terminal();
    let results = join_nodes(handles, live.then_some(&*view))?;
    let baseline = probe.and_then(|p| p.finish().ok());
    let _ = router.close().wait();
    let mut per_node = Vec::new();
    for r in results {
        per_node.push(r?);
    }
    Ok((per_node, startup_s, ready_at, baseline, Some(start)))
}
