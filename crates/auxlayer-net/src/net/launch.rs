//! `auxlayer net`: what every run does before its nodes start and after they end, and
//! one node per layer (the router, a thread and a peer session per node); `agents`
//! has one node per agent.

use super::agents::*;
use super::merge::*;
use super::nodes::*;
use super::options::*;
use super::run::*;
use crate::auth::MasterKey;
use crate::config::NetScenario;
use crate::error::{NetError, Result};
use crate::live::LiveView;
use crate::node::tick_period;
use crate::runtime::{hub_config, node_config, run_node, NodeSpec, Role};
use crate::wire::Keys;
use std::io::IsTerminal;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// Runs every node on loopback and merges their logs (it does not write the outputs;
/// see [`write_outputs`]): one node per layer, or with `--split agents` one per agent.
pub fn run_net(ns: NetScenario, opts: &NetOptions) -> Result<NetOutcome> {
    if !ns.scenario.protocol.is_auxiliary() {
        return Err(NetError::Config(format!(
            "protocol.kind = {:?} is a single-layer protocol: it runs with `run_net_single` (which `auxlayer net` chooses), one node per physical agent",
            ns.scenario.protocol.kind
        )));
    }
    let p = prepare(ns, opts)?;
    if opts.split_agents {
        run_net_agents(p, opts)
    } else {
        run_layers(p, opts)
    }
}

/// What every run does before its nodes start: checks the restarts, makes the key,
/// claims `--out` and clears its logs.
pub(super) fn prepare(ns: NetScenario, opts: &NetOptions) -> Result<Prepared> {
    let t0 = Instant::now();
    for (r, t) in &opts.restart {
        if !(*t > 0.0 && *t < ns.scenario.t_end) {
            return Err(NetError::Config(format!(
                "--restart of {} at t = {t} s: a restart is at a run time in (0, t_end = {} s): the node would not be running then",
                r.name(),
                ns.scenario.t_end
            )));
        }
    }
    let net = ns.network.clone();
    let keys = Keys::new(opts.run.as_deref().unwrap_or(&ns.scenario.name));
    let master = match &opts.key {
        Some(k) => k.clone(),
        None => {
            MasterKey::generate().map_err(|e| NetError::Config(format!("generating a key: {e}")))?
        }
    };
    let attacker = has_attacker(&ns);
    let claim = OutLock::claim(&opts.out)?;
    let log_dir = opts.out.join("nodes");
    if log_dir.exists() {
        std::fs::remove_dir_all(&log_dir).map_err(NetError::io("clear", &log_dir))?;
    }
    let p = Prepared {
        sc: Arc::new(ns.scenario),
        net,
        keys,
        master,
        _claim: claim,
        log_dir,
        attacker,
        text: ns.text,
        t0,
    };
    Ok(p)
}

/// One node per layer: the router, a thread and a peer session per node.
fn run_layers(p: Prepared, opts: &NetOptions) -> Result<NetOutcome> {
    let Prepared {
        sc,
        net,
        keys,
        master,
        log_dir,
        ..
    } = &p;
    crate::runtime::fits_in_a_message(sc, net)?;
    let endpoint = endpoint(opts)?;
    let router = zenoh::open(hub_config(&endpoint)?)
        .wait()
        .map_err(NetError::zenoh(format!("opening the router on {endpoint}")))?;
    let mut roles = vec![Role::Physical, Role::Auxiliary];
    if p.attacker {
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
    let _status_sub = subscribe_view(&router, keys, &view)?;
    let _feed_sub = match &opts.feed {
        Some(sink) => Some(crate::feed::subscribe(&router, keys.feed("*"), sink)?),
        None => None,
    };
    let mut jobs = Vec::new();
    for &role in &roles {
        let (sc, net, keys) = (sc.clone(), net.clone(), keys.clone());
        let (master, log_dir, endpoint) = (master.clone(), log_dir.clone(), endpoint.clone());
        jobs.push(Job {
            name: role.name().into(),
            restart: opts.restart.iter().find(|(r, _)| *r == role).map(|r| r.1),
            run: Box::new(move |start, stop_at, resume| {
                run_node(NodeSpec {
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
            }),
        });
    }
    let launched = launch(
        jobs,
        Launch {
            probe: (node_config(&endpoint)?, node_config(&endpoint)?),
            keys,
            sc,
            net,
            view: &view,
            live: opts.live && std::io::stderr().is_terminal(),
            t0: p.t0,
            downtime: opts.downtime.unwrap_or(0.5),
            ready_limit: Duration::from_secs(60),
            stack: 2 << 20,
            start_after: Duration::from_millis(20),
        },
    );
    let _ = router.close().wait();
    let l = launched?;
    let (run, events) = merge(sc, log_dir, tick_period(sc, net))?;
    outcome(&p, opts, &l.stats, run, events, &l, |_| {})
}
