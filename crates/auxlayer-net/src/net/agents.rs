//! `--split agents`: a node per agent of each layer, on zenoh or in memory.

use super::merge::*;
use super::nodes::*;
use super::options::*;
use super::run::*;
use super::summary::*;
use crate::error::{NetError, Result};
use crate::live::LiveView;
use crate::node::tick_period;
use crate::runtime::zenoh_config;
use crate::stats::{Latency, NodeStats};
use auxlayer_core::Layer;
use serde_json::json;
use std::io::IsTerminal;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use zenoh::Wait;

/// `auxlayer net --split agents`: one node (its own zenoh client session, a thread) per
/// agent of each layer, plus the attacker relaying the attacked physical links; the
/// agents' logs merged as for one node per layer, with the agent in the events and
/// `events.<layer>.per_agent` in the summary.
pub(super) fn run_net_agents(p: Prepared, opts: &NetOptions) -> Result<NetOutcome> {
    let (launched, restart_at) = launch_agents(&p, opts)?;
    let (sc, net, log_dir) = (&p.sc, &p.net, &p.log_dir);
    let n = sc.agents();
    let per_node = &launched.stats;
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
    let (run, events) = merge_agents(sc, log_dir, tick_period(sc, net))?;
    outcome(&p, opts, &stats, run, events, &launched, |network| {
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
    })
}

/// Checks the split and the restarts and runs every agent node (and the attacker) to
/// the end, on zenoh or in memory: their counters, and the restart time of each layer.
pub(super) fn launch_agents(
    p: &Prepared,
    opts: &NetOptions,
) -> Result<(Launched, [Option<f64>; 2])> {
    use crate::agent::{check_split, Topology};
    if opts.feed.is_some() {
        return Err(NetError::Config(
            "the live feed (--foxglove) comes from the layer nodes: it needs --split layers".into(),
        ));
    }
    let Prepared {
        sc,
        net,
        keys,
        master,
        log_dir,
        ..
    } = p;
    check_split(sc)?;
    // A restarted layer: every agent node of it stops at the time and starts again from
    // its own log; the other nodes keep their last held samples meanwhile.
    let mut restart_at: [Option<f64>; 2] = [None, None];
    for (r, t) in &opts.restart {
        match r.layer() {
            Some(l) => restart_at[l.index()] = Some(*t),
            None => {
                return Err(NetError::Config(format!(
                    "--restart of {} at t = {t} s: with --split agents a restart is of a layer (physical or auxiliary: all of its agent nodes), not of the attacker",
                    r.name()
                )))
            }
        }
    }
    if restart_at[1].is_some() && !sc.protocol.is_auxiliary() {
        return Err(NetError::Config(format!(
            "--restart auxiliary: protocol.kind = {:?} has no auxiliary layer (its nodes are the physical agents)",
            sc.protocol.kind
        )));
    }
    let law = Arc::new(sc.law());
    let topo = Arc::new(Topology::of_scenario(sc, &law));
    let launched = match opts.in_memory {
        Some(latency) => {
            if !opts.restart.is_empty() {
                return Err(NetError::Config("--restart needs the networked nodes: the in-memory driver runs every node to the end".into()));
            }
            // Start-up: the command up to the run (reading, checking, keys); the run in
            // memory, building its nodes and running them in virtual time, is after it.
            let ready_at = p.t0.elapsed().as_secs_f64();
            let stats = crate::memory::run_agents(
                sc.clone(),
                law,
                &topo,
                net,
                keys,
                master,
                log_dir,
                p.attacker,
                latency,
            )?;
            Launched {
                stats,
                startup_s: 0.0,
                ready_at,
                baseline: None,
                start: 0,
            }
        }
        None => agents_on_zenoh(p, law, topo, restart_at, opts)?,
    };
    Ok((launched, restart_at))
}

/// `--split agents` on zenoh: a router, one thread and client session per agent node
/// (and the attacker), launched together.
fn agents_on_zenoh(
    p: &Prepared,
    law: Arc<auxlayer_core::ConsensusLaw>,
    topo: Arc<crate::agent::Topology>,
    restart_at: [Option<f64>; 2],
    opts: &NetOptions,
) -> Result<Launched> {
    use crate::split::{run_agent, run_attacker, AgentSpec, AttackerSpec};
    let Prepared {
        sc,
        net,
        keys,
        master,
        log_dir,
        ..
    } = p;
    let n = sc.agents();
    let endpoint = endpoint(opts)?;
    let router = zenoh::open(zenoh_config(
        "router",
        std::slice::from_ref(&endpoint),
        &[],
    )?)
    .wait()
    .map_err(NetError::zenoh(format!("opening the router on {endpoint}")))?;
    let client = || zenoh_config("client", &[], std::slice::from_ref(&endpoint));
    let view = Arc::new(Mutex::new(LiveView::for_agents(sc.agents())));
    let _status_sub = subscribe_view(&router, keys, &view)?;
    let mut jobs = Vec::new();
    for &layer in crate::agent::layers_of(sc) {
        for i in 0..n {
            let (sc, law, topo) = (sc.clone(), law.clone(), topo.clone());
            let (net, keys, master) = (net.clone(), keys.clone(), master.clone());
            let (log_dir, endpoint) = (log_dir.to_path_buf(), endpoint.clone());
            jobs.push(Job {
                name: crate::split::agent_name(layer, i),
                restart: restart_at[layer.index()],
                run: Box::new(move |start, stop_at, resume| {
                    run_agent(AgentSpec {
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
                }),
            });
        }
    }
    if p.attacker {
        let (sc, net, keys) = (sc.clone(), net.clone(), keys.clone());
        let (log_dir, endpoint) = (log_dir.to_path_buf(), endpoint.clone());
        jobs.push(Job {
            name: "attacker".into(),
            restart: None,
            run: Box::new(move |start, _, _| {
                run_attacker(AttackerSpec {
                    scenario: sc.clone(),
                    net: net.clone(),
                    keys: keys.clone(),
                    zenoh: zenoh_config("client", &[], std::slice::from_ref(&endpoint))?,
                    log_dir: log_dir.clone(),
                    start,
                })
            }),
        });
    }
    let launched = launch(
        jobs,
        Launch {
            probe: (client()?, client()?),
            keys,
            sc,
            net,
            view: &view,
            live: opts.live && std::io::stderr().is_terminal(),
            t0: p.t0,
            downtime: opts.downtime.unwrap_or(0.5),
            ready_limit: Duration::from_secs(120),
            stack: 1 << 20,
            start_after: Duration::from_millis(50),
        },
    );
    let _ = router.close().wait();
    launched
}
