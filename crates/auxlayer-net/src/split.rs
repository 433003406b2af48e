//! `--split agents`: the zenoh driver of one agent node (its own session, its own
//! [`AgentNode`]) and of the attacker relaying single physical links.
//!
//! Keys (see `docs/NETWORK.md`): agent `i` of layer `L` puts its event samples on
//! `auxlayer/<run>/<L>/<i>`, the values of its physical links on
//! `auxlayer/<run>/link/<i>/<j>` (auxiliary links: `auxlayer/<run>/auxlink/<i>/<j>`), one
//! message per outgoing link every `[network] link_every` ticks. A physical agent hears
//! an attacked link `j -> i` on `auxlayer/<run>/relay/<j>/<i>` (the attacker's output),
//! every other link on the link key itself.

use crate::agent::Topology;
pub use crate::agent_port::{agent_name, event_key};
use crate::agent_port::{AgentPort, In, LinkAttackerPort, Out, Outgoing};
use crate::auth::MasterKey;
use crate::config::NetworkConfig;
use crate::node::{ticks_until, NodeSettings};
use crate::runtime::{agree, row, wait_matched, zerr, Clock, Log, Role, Start, StartAuth};
use crate::stats::NodeStats;
use crate::wire::{now_ns, Keys};
use auxlayer::Scenario;
use auxlayer_core::{ConsensusLaw, Layer};
use std::path::PathBuf;
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

/// Everything an agent node needs.
pub struct AgentSpec {
    /// The layer.
    pub layer: Layer,
    /// The agent, 0-based.
    pub agent: usize,
    /// The scenario.
    pub scenario: Arc<Scenario>,
    /// The consensus law (shared read-only by the agents of one process).
    pub law: Arc<ConsensusLaw>,
    /// Who talks to whom.
    pub topo: Arc<Topology>,
    /// `[network]`.
    pub net: NetworkConfig,
    /// The run's key expressions.
    pub keys: Keys,
    /// The master key (required when `authenticate`).
    pub master: Option<MasterKey>,
    /// The zenoh session's configuration.
    pub zenoh: zenoh::Config,
    /// Where the node writes its log (`<dir>/<layer>-<i>/`).
    pub log_dir: PathBuf,
    /// How the start time is agreed.
    pub start: Start,
    /// Stop (as if the process died) at this run time.
    pub stop_at: Option<f64>,
    /// Resume from the agent's own log (a restart).
    pub resume: bool,
}

/// Runs one agent node to the end of the run; returns its counters (also in
/// `<log_dir>/<layer>-<i>/stats.json`, with `events.csv`, `samples.csv`, `final.json`).
/// The node's logic is an [`AgentPort`]; this driver gives it a zenoh session, the wall
/// clock and the log files.
pub fn run_agent(spec: AgentSpec) -> Result<NodeStats, String> {
    let opened = Instant::now();
    let (layer, i) = (spec.layer, spec.agent);
    let name = agent_name(layer, i);
    let dir = spec.log_dir.join(&name);
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let sc = spec.scenario.clone();
    let net = &spec.net;
    let keys = &spec.keys;
    let mut port = AgentPort::new(
        sc.clone(),
        spec.law.clone(),
        &spec.topo,
        layer,
        i,
        net,
        spec.master.as_ref(),
        keys.run(),
    )?;
    let tick = NodeSettings::of(&sc, net).tick;
    let session = zenoh::open(spec.zenoh.clone())
        .wait()
        .map_err(zerr("opening the zenoh session"))?;
    let (tx, rx) = mpsc::channel::<(u64, In, Vec<u8>)>();
    let mut subs = Vec::new();
    for (key, src) in port.subscriptions(keys) {
        let tx = tx.clone();
        let s = session
            .declare_subscriber(key)
            .allowed_origin(zenoh::sample::Locality::Remote)
            .callback(move |sample| {
                let _ = tx.send((now_ns(), src, sample.payload().to_bytes().into_owned()));
            })
            .wait()
            .map_err(zerr("declaring a subscriber"))?;
        subs.push(s);
    }
    drop(tx);
    let declare = |key: String, priority: Priority| {
        session
            .declare_publisher(key)
            .congestion_control(CongestionControl::Block)
            .priority(priority)
            .express(true)
            .wait()
            .map_err(zerr("declaring a publisher"))
    };
    let event_key_expr = port.event_topic(keys);
    let event_pub = declare(event_key_expr.clone(), Priority::RealTime)?;
    let mut link_pubs = Vec::new();
    for key in port.link_topics(keys) {
        link_pubs.push((declare(key.clone(), Priority::DataHigh)?, key));
    }
    let mut must = vec![(&event_pub, event_key_expr)];
    for (p, k) in &link_pubs {
        must.push((p, k.clone()));
    }
    wait_matched(&must, Duration::from_secs(60))?;
    let status_pub = session
        .declare_publisher(keys.status(&name))
        .congestion_control(CongestionControl::Drop)
        .wait()
        .map_err(zerr("declaring the status publisher"))?;
    port.stats.startup_s = opened.elapsed().as_secs_f64();
    let role = match layer {
        Layer::Physical => Role::Physical,
        Layer::Auxiliary => Role::Auxiliary,
    };
    let auth = StartAuth {
        master: spec.master.as_ref(),
        required: net.authenticate && spec.master.is_some(),
        wall_s: sc.t_end / net.time_scale,
    };
    let (start_ns, _q) = agree(spec.start, role, keys, &session, port.stats.startup_s, auth)?;
    let clock = Clock {
        start_ns,
        scale: net.time_scale,
    };
    let publish = |o: &Outgoing| -> Result<(), String> {
        let p = match o.to {
            Out::Event => &event_pub,
            Out::Link(k) => &link_pubs[k].0,
        };
        p.put(o.bytes.clone()).wait().map_err(zerr("publishing"))
    };
    let ticks = ticks_until(sc.t_end, tick);
    let record_every = ((NodeSettings::of(&sc, net).record_dt / tick).round() as u64).max(1);
    let mut first_tick = 0u64;
    if spec.resume {
        // Resume from the last logged row (the agent did not move while it was down).
        first_tick = port.resume_from(&dir, clock.t(now_ns()), tick)?;
    }
    let mut ev_log = Log::open(&dir.join("events.csv"), "t,seq,value", spec.resume)?;
    let mut smp_log = Log::open(
        &dir.join("samples.csv"),
        &port.samples_header(),
        spec.resume,
    )?;
    if !spec.resume {
        let (init, o) = port.initial(now_ns());
        publish(&o)?;
        ev_log.line(&row(0.0, [0.0, init.values[0]]));
    }
    let mut completed = true;
    let mut last_status = Instant::now();
    let mut outgoing = Vec::new();
    let tick_ns = (tick / clock.scale * 1e9) as u64;
    for k in first_tick..=ticks {
        let tk = k as f64 * tick;
        if spec.stop_at.is_some_and(|s| tk >= s) {
            completed = false;
            break;
        }
        // What arrives until the tick is due is applied at its arrival time.
        let deadline = clock.ns_at(tk);
        loop {
            let now = now_ns();
            if now >= deadline {
                while let Ok((arr, src, bytes)) = rx.try_recv() {
                    port.handle(clock.t(arr), tk, now_ns(), src, &bytes);
                }
                port.stats.lateness.tick(now - deadline, tick_ns);
                if now > deadline + tick_ns {
                    port.stats.late_ticks += 1;
                }
                break;
            }
            match rx.recv_timeout(Duration::from_nanos(deadline - now)) {
                Ok((arr, src, bytes)) => port.handle(clock.t(arr), tk, now_ns(), src, &bytes),
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    std::thread::sleep(Duration::from_nanos(deadline.saturating_sub(now_ns())))
                }
            }
        }
        outgoing.clear();
        let log = port.tick(tk, now_ns(), &mut outgoing);
        if log.diverged {
            completed = false;
            break;
        }
        if k % record_every == 0 || k == ticks {
            let vals = port.record();
            smp_log.line(&row(tk, vals));
        }
        if let Some((seq, v)) = log.event {
            ev_log.line(&row(tk, [seq as f64, v]));
        }
        for o in &outgoing {
            publish(o)?;
        }
        if last_status.elapsed() > Duration::from_millis(250) || k == ticks {
            last_status = Instant::now();
            let stats = &port.stats;
            let mut lat = stats.latency_us.clone();
            let l = crate::stats::Latency::of(&mut lat);
            crate::runtime::publish_status(
                &status_pub,
                &crate::runtime::Status {
                    node: name.clone(),
                    t: tk,
                    t_end: sc.t_end,
                    events: port.events_total,
                    sent: stats.sent + stats.links_sent,
                    delivered: stats.delivered + stats.links_delivered,
                    rejected: stats.rejected.total() + stats.link_rejected.total(),
                    p50_us: l.p50,
                    p99_us: l.p99,
                    done: k == ticks,
                    state: Some(port.node.state),
                    leader: (layer == Layer::Physical).then_some(sc.leader),
                    ..Default::default()
                },
            );
        }
    }
    ev_log.flush();
    smp_log.flush();
    drop(subs);
    let _ = session.close().wait();
    let stats = port.finish(&dir, completed, spec.resume)?;
    match stats.key_mismatch() {
        Some(e) => Err(e),
        None => Ok(stats),
    }
}

/// Everything the per-link attacker needs.
pub struct AttackerSpec {
    /// The scenario.
    pub scenario: Arc<Scenario>,
    /// `[network]`.
    pub net: NetworkConfig,
    /// The run's key expressions.
    pub keys: Keys,
    /// The zenoh session's configuration.
    pub zenoh: zenoh::Config,
    /// Where it writes `attacker/stats.json`.
    pub log_dir: PathBuf,
    /// How the start time is agreed.
    pub start: Start,
}

/// The attacker of `--split agents`: it listens on `link/<j>/<i>` of every attacked
/// link, adds `d_ij` (for `attack.kind = "links"` the link's own signal; otherwise the
/// model's `d_i` split over agent i's attacked links, the `x` it needs read off the links)
/// and puts the result on `relay/<j>/<i>`. On the authenticated auxiliary samples it can
/// only try: every tenth one it captures it replays, modifies or forges, in turn.
pub fn run_attacker(spec: AttackerSpec) -> Result<NodeStats, String> {
    let opened = Instant::now();
    let dir = spec.log_dir.join("attacker");
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let sc = spec.scenario.clone();
    let mut port = LinkAttackerPort::new(sc.clone(), spec.net.seed);
    let keys = &spec.keys;
    let session = zenoh::open(spec.zenoh.clone())
        .wait()
        .map_err(zerr("opening the zenoh session"))?;
    // (link index or usize::MAX for an auxiliary sample, bytes, key)
    let (tx, rx) = mpsc::channel::<(usize, Vec<u8>, String)>();
    let mut subs = Vec::new();
    for (k, key) in port.link_topics(keys).into_iter().enumerate() {
        let tx = tx.clone();
        subs.push(
            session
                .declare_subscriber(key)
                .callback(move |s| {
                    let _ = tx.send((k, s.payload().to_bytes().into_owned(), String::new()));
                })
                .wait()
                .map_err(zerr("declaring a subscriber"))?,
        );
    }
    {
        let tx = tx.clone();
        subs.push(
            session
                .declare_subscriber(keys.layer_all(Layer::Auxiliary))
                .allowed_origin(zenoh::sample::Locality::Remote)
                .callback(move |s| {
                    let _ = tx.send((
                        usize::MAX,
                        s.payload().to_bytes().into_owned(),
                        s.key_expr().as_str().to_string(),
                    ));
                })
                .wait()
                .map_err(zerr("declaring a subscriber"))?,
        );
    }
    drop(tx);
    let mut pubs = Vec::new();
    for key in port.relay_topics(keys) {
        let p = session
            .declare_publisher(key.clone())
            .congestion_control(CongestionControl::Block)
            .priority(Priority::DataHigh)
            .express(true)
            .wait()
            .map_err(zerr("declaring a publisher"))?;
        pubs.push((p, key));
    }
    let must: Vec<_> = pubs.iter().map(|(p, k)| (p, k.clone())).collect();
    wait_matched(&must, Duration::from_secs(60))?;
    port.stats.startup_s = opened.elapsed().as_secs_f64();
    // The attacker has no key: it takes the start time as it comes.
    let auth = StartAuth {
        master: None,
        required: false,
        wall_s: sc.t_end / spec.net.time_scale,
    };
    let (start_ns, _q) = agree(
        spec.start,
        Role::Attacker,
        keys,
        &session,
        port.stats.startup_s,
        auth,
    )?;
    let clock = Clock {
        start_ns,
        scale: spec.net.time_scale,
    };
    let end_ns = clock.ns_at(sc.t_end) + 200_000_000;
    while now_ns() < end_ns {
        let (k, bytes, key) = match rx.recv_timeout(Duration::from_millis(20)) {
            Ok(m) => m,
            Err(mpsc::RecvTimeoutError::Timeout) => continue,
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        };
        if k != usize::MAX {
            if let Some(out) = port.handle_link(k, &bytes) {
                pubs[k].0.put(out).wait().map_err(zerr("relaying"))?;
            }
        } else if let Some(out) = port.handle_sample(&bytes) {
            session.put(key, out).wait().map_err(zerr("trying"))?;
        }
    }
    drop(subs);
    let _ = session.close().wait();
    port.finish(&dir, sc.t_end)
}
