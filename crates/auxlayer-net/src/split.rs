//! `--split agents`: the zenoh driver of one agent node (its own session, its own
//! [`AgentNode`]) and of the attacker relaying single physical links.
//!
//! Keys (see `docs/NETWORK.md`): agent `i` of layer `L` puts its event samples on
//! `auxlayer/<run>/<L>/<i>`, the values of its physical links on
//! `auxlayer/<run>/link/<i>/<j>` (auxiliary links: `auxlayer/<run>/auxlink/<i>/<j>`), one
//! message per outgoing link every `[network] link_every` ticks. A physical agent hears
//! an attacked link `j -> i` on `auxlayer/<run>/relay/<j>/<i>` (the attacker's output),
//! every other link on the link key itself.

use crate::agent::{AgentNode, Topology};
use crate::auth::{Endpoint, LinkKey, MasterKey, Receiver, Rejection};
use crate::config::{AttackMode, NetworkConfig};
use crate::node::{attacked_links, ticks_until, AttackerCore, Ignored, NodeSettings};
use crate::runtime::{
    agree, outbox, row, wait_matched, zerr, Clock, Log, NodeFinal, Outbox, Role, Start,
};
use crate::stats::NodeStats;
use crate::wire::{now_ns, Envelope, Keys, Kind};
use auxlayer::Scenario;
use auxlayer_core::{AgentId, ConsensusLaw, Layer, Sample, Source, Transport};
use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

/// The name of agent `i`'s (0-based) node and log directory: `physical-3`.
pub fn agent_name(layer: Layer, i: usize) -> String {
    format!("{}-{}", layer.name(), i + 1)
}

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

enum In {
    /// A partner's event sample (index in the agent's partners).
    Event(usize),
    /// A neighbour's link value (index in the agent's neighbours).
    Link(usize),
}

fn key_of(
    net: &NetworkConfig,
    master: Option<&MasterKey>,
    run: &str,
    from: Endpoint,
    to: Endpoint,
) -> Option<LinkKey> {
    if !net.authenticate {
        return None;
    }
    master.map(|m| m.link_key(run, from, to))
}

/// The key of agent `j`'s event samples to the other layer: the directed link from
/// `(layer, j)` to the other layer (`.../<layer>/<j>/<other>/all`).
pub fn event_key(
    net: &NetworkConfig,
    master: Option<&MasterKey>,
    run: &str,
    layer: Layer,
    j: usize,
) -> Option<LinkKey> {
    key_of(
        net,
        master,
        run,
        Endpoint::new(layer, j as u32 + 1),
        Endpoint::new(layer.other(), 0),
    )
}

fn put(
    p: &zenoh::pubsub::Publisher<'_>,
    key: Option<&LinkKey>,
    env: &Envelope,
    stats: &mut NodeStats,
) -> Result<(), String> {
    let bytes = match key {
        Some(k) => k.seal(env),
        None => env.encode(),
    };
    stats.bytes += bytes.len() as u64;
    p.put(bytes).wait().map_err(zerr("publishing"))
}

fn write_json<T: serde::Serialize>(path: &std::path::Path, v: &T) -> Result<(), String> {
    std::fs::write(path, serde_json::to_string_pretty(v).expect("serializes"))
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Runs one agent node to the end of the run; returns its counters (also in
/// `<log_dir>/<layer>-<i>/stats.json`, with `events.csv`, `samples.csv`, `final.json`).
pub fn run_agent(spec: AgentSpec) -> Result<NodeStats, String> {
    let opened = Instant::now();
    let (layer, i) = (spec.layer, spec.agent);
    let li = layer.index();
    let name = agent_name(layer, i);
    let dir = spec.log_dir.join(&name);
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    if spec.net.authenticate && spec.master.is_none() {
        return Err(
            "[network] authenticate = true needs a key (--key FILE, from `auxlayer keygen`)".into(),
        );
    }
    let sc = spec.scenario.clone();
    let settings = NodeSettings::of(&sc, &spec.net);
    let tick = settings.tick;
    let mut node = AgentNode::new(sc.clone(), spec.law.clone(), &spec.topo, layer, i, settings)?;
    let keys = &spec.keys;
    let run = keys.run().to_string();
    let master = spec.master.as_ref();
    let net = &spec.net;
    let relay = layer == Layer::Physical && net.attack == AttackMode::Relay;
    let attacked: HashSet<(usize, usize)> = if relay {
        attacked_links(&sc).iter().map(|l| (l.from, l.to)).collect()
    } else {
        HashSet::new()
    };
    let session = zenoh::open(spec.zenoh.clone())
        .wait()
        .map_err(zerr("opening the zenoh session"))?;
    let (tx, rx) = mpsc::channel::<(u64, In, Vec<u8>)>();
    let mut subs = Vec::new();
    let mut subscribe = |key: String, src: In| -> Result<(), String> {
        let tx = tx.clone();
        let src = match src {
            In::Event(k) => (0u8, k),
            In::Link(k) => (1u8, k),
        };
        let s = session
            .declare_subscriber(key)
            .allowed_origin(zenoh::sample::Locality::Remote)
            .callback(move |sample| {
                let what = if src.0 == 0 {
                    In::Event(src.1)
                } else {
                    In::Link(src.1)
                };
                let _ = tx.send((now_ns(), what, sample.payload().to_bytes().into_owned()));
            })
            .wait()
            .map_err(zerr("declaring a subscriber"))?;
        subs.push(s);
        Ok(())
    };
    let other = layer.other();
    for (k, &j) in node.partners.iter().enumerate() {
        subscribe(keys.sample(other, j as u32 + 1), In::Event(k))?;
    }
    let (me1, link_kind) = (
        i as u32 + 1,
        match layer {
            Layer::Physical => Kind::Link,
            Layer::Auxiliary => Kind::AuxLink,
        },
    );
    for (k, &j) in node.neighbours.iter().enumerate() {
        let key = match layer {
            Layer::Physical if attacked.contains(&(j, i)) => keys.relay(j as u32 + 1, me1),
            Layer::Physical => keys.link(j as u32 + 1, me1),
            Layer::Auxiliary => keys.auxlink(j as u32 + 1, me1),
        };
        subscribe(key, In::Link(k))?;
    }
    drop(tx);
    // Receivers: one per directed link into this agent (its own replay window).
    let mut partner_rx: Vec<Receiver> = node
        .partners
        .iter()
        .map(|&j| Receiver::new(event_key(net, master, &run, other, j), net.max_age))
        .collect();
    let aux_link_key = |from: usize, to: usize| {
        (layer == Layer::Auxiliary)
            .then(|| {
                key_of(
                    net,
                    master,
                    &run,
                    Endpoint::new(Layer::Auxiliary, from as u32 + 1),
                    Endpoint::new(Layer::Auxiliary, to as u32 + 1),
                )
            })
            .flatten()
    };
    let mut link_rx: Vec<Receiver> = node
        .neighbours
        .iter()
        .map(|&j| Receiver::new(aux_link_key(j, i), net.max_age))
        .collect();
    let own_key = event_key(net, master, &run, layer, i);
    let heard_by = spec.topo.heard_by[li][i].clone();
    let out_keys: Vec<Option<LinkKey>> = heard_by.iter().map(|&j| aux_link_key(i, j)).collect();
    let declare = |key: String, priority: Priority| {
        session
            .declare_publisher(key)
            .congestion_control(CongestionControl::Block)
            .priority(priority)
            .express(true)
            .wait()
            .map_err(zerr("declaring a publisher"))
    };
    let event_key_expr = keys.sample(layer, me1);
    let event_pub = declare(event_key_expr.clone(), Priority::RealTime)?;
    let mut link_pubs = Vec::new();
    for &j in &heard_by {
        let key = match layer {
            Layer::Physical => keys.link(me1, j as u32 + 1),
            Layer::Auxiliary => keys.auxlink(me1, j as u32 + 1),
        };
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
    let mut stats = NodeStats {
        node: name.clone(),
        starts: 1,
        startup_s: opened.elapsed().as_secs_f64(),
        ..NodeStats::default()
    };
    let role = match layer {
        Layer::Physical => Role::Physical,
        Layer::Auxiliary => Role::Auxiliary,
    };
    let (start_ns, _q) = agree(spec.start, role, keys, &session, stats.startup_s)?;
    let clock = Clock {
        start_ns,
        scale: net.time_scale,
    };
    let (me, oth) = (layer.name(), other.name());
    let mut events_out = outbox(net, me, oth, tick);
    let mut links_out: Vec<Outbox> = heard_by
        .iter()
        .map(|&j| outbox(net, &me1.to_string(), &(j + 1).to_string(), tick))
        .collect();
    let ticks = ticks_until(sc.t_end, tick);
    let record_every = ((settings.record_dt / tick).round() as u64).max(1);
    let ev_path = dir.join("events.csv");
    let smp_path = dir.join("samples.csv");
    let mut first_tick = 0u64;
    if spec.resume {
        // Resume from the last logged row (the agent did not move while it was down):
        // state, internal variable, partners' and neighbours' values; the sender from
        // its last logged event.
        let (np, nn) = (node.partners.len(), node.neighbours.len());
        if let Some(r) = crate::runtime::last_row(&smp_path).filter(|r| r.len() == 4 + np + nn) {
            let sent = crate::runtime::read_rows(&ev_path)
                .last()
                .filter(|e| e.len() == 3)
                .map_or((0.0, 0, r[1]), |e| (e[0], e[1] as u64, e[2]));
            let now = clock.t(now_ns()).max(0.0);
            first_tick = (now / tick).ceil() as u64;
            let t_resume = first_tick as f64 * tick;
            node.resume(
                first_tick,
                t_resume,
                r[1],
                r[2],
                sent,
                &r[4..4 + np],
                &r[4 + np..],
            );
        } else {
            return Err(format!(
                "{name}: cannot resume: no usable row in {}",
                smp_path.display()
            ));
        }
    }
    let mut ev_log = Log::open(&ev_path, "t,seq,value", spec.resume)?;
    // samples.csv: the agent's own terms, then what it holds (partners' samples, the
    // neighbours' values), from which a restart resumes.
    let mut smp_header = vec![
        "t".to_string(),
        "state".into(),
        "internal".into(),
        "d".into(),
    ];
    smp_header.extend(node.partners.iter().map(|j| format!("held{}", j + 1)));
    smp_header.extend(node.neighbours.iter().map(|j| format!("heard{}", j + 1)));
    let mut smp_log = Log::open(&smp_path, &smp_header.join(","), spec.resume)?;
    if !spec.resume {
        let init = node.initial_sample();
        put(
            &event_pub,
            own_key.as_ref(),
            &Envelope::sample(&init, now_ns()),
            &mut stats,
        )?;
        stats.sent += 1;
        ev_log.line(&row(0.0, [0.0, init.values[0]]));
    }
    let mut completed = true;
    let mut events_total = node.sender().seq();
    let mut last_status = Instant::now();
    let mut due = Vec::new();
    let mut handle = |node: &mut AgentNode,
                      stats: &mut NodeStats,
                      arr: u64,
                      src: In,
                      bytes: Vec<u8>,
                      limit: f64| {
        let t_arr = clock.t(arr).clamp(node.t, limit.max(node.t));
        match src {
            In::Event(k) => match partner_rx[k].accept(&bytes, t_arr) {
                Err(r) => stats.rejected.count(r),
                Ok(env)
                    if env.kind != Kind::Sample
                        || env.layer != other
                        || env.from as usize != node.partners[k] + 1 =>
                {
                    stats.rejected.count(Rejection::Malformed)
                }
                Ok(env) => {
                    node.advance(t_arr);
                    match node.deliver(&env.to_sample()) {
                        Ok(()) => {
                            stats.delivered += 1;
                            stats
                                .latency_us
                                .push(now_ns().saturating_sub(env.sent_ns) as f64 * 1e-3);
                        }
                        Err(Ignored::OutOfOrder) => stats.out_of_order += 1,
                        Err(Ignored::Shape) => stats.rejected.count(Rejection::Malformed),
                    }
                }
            },
            In::Link(k) => match link_rx[k].accept(&bytes, t_arr) {
                Err(r) => stats.link_rejected.count(r),
                Ok(env)
                    if env.kind != link_kind
                        || env.layer != layer
                        || env.from as usize != node.neighbours[k] + 1
                        || env.to != me1
                        || env.values.len() != 1 =>
                {
                    stats.link_rejected.count(Rejection::Malformed)
                }
                Ok(env) => {
                    node.advance(t_arr);
                    match node.deliver_link(node.neighbours[k], env.seq, env.values[0]) {
                        Ok(()) => {
                            stats.links_delivered += 1;
                            stats
                                .link_rtt_us
                                .push(now_ns().saturating_sub(env.sent_ns) as f64 * 1e-3);
                        }
                        Err(_) => stats.link_out_of_order += 1,
                    }
                }
            },
        }
    };
    for k in first_tick..=ticks {
        let tk = k as f64 * tick;
        if spec.stop_at.is_some_and(|s| tk >= s) {
            completed = false;
            break;
        }
        let deadline = clock.ns_at(tk);
        loop {
            let now = now_ns();
            if now >= deadline {
                while let Ok((arr, src, bytes)) = rx.try_recv() {
                    handle(&mut node, &mut stats, arr, src, bytes, tk);
                }
                if now > deadline + (tick / clock.scale * 1e9) as u64 {
                    stats.late_ticks += 1;
                }
                break;
            }
            match rx.recv_timeout(Duration::from_nanos(deadline - now)) {
                Ok((arr, src, bytes)) => handle(&mut node, &mut stats, arr, src, bytes, tk),
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    std::thread::sleep(Duration::from_nanos(deadline.saturating_sub(now_ns())))
                }
            }
        }
        let out = node.tick(tk);
        if k % record_every == 0 || k == ticks {
            let (d, _) = node.observe();
            let mut vals = vec![node.state, node.internal, d];
            vals.extend(node.partners.iter().map(|&j| node.held(j)));
            vals.extend(node.neighbours.iter().map(|&j| node.heard(j)));
            smp_log.line(&row(tk, vals));
        }
        if let Some(e) = out.event {
            events_total += 1;
            ev_log.line(&row(tk, [e.seq as f64, e.values[0]]));
            stats.sent += 1;
            events_out.send(tk, e);
        }
        if let Some((seq, v)) = out.link {
            for ob in links_out.iter_mut() {
                stats.links_sent += 1;
                ob.send(
                    tk,
                    Sample {
                        from: Source::Agent(AgentId::from_index(i)),
                        layer,
                        seq,
                        t: tk,
                        values: vec![v],
                    },
                );
            }
        }
        due.clear();
        events_out.receive_due(tk, &mut due);
        for s in &due {
            put(
                &event_pub,
                own_key.as_ref(),
                &Envelope::sample(s, now_ns()),
                &mut stats,
            )?;
        }
        for (((ob, (p, _)), key), &j) in links_out
            .iter_mut()
            .zip(&link_pubs)
            .zip(&out_keys)
            .zip(&heard_by)
        {
            due.clear();
            ob.receive_due(tk, &mut due);
            for s in &due {
                let mut env = Envelope::sample(s, now_ns());
                env.kind = link_kind;
                env.to = j as u32 + 1;
                put(p, key.as_ref(), &env, &mut stats)?;
            }
        }
        if last_status.elapsed() > Duration::from_millis(250) || k == ticks {
            last_status = Instant::now();
            let mut lat = stats.latency_us.clone();
            let l = crate::stats::Latency::of(&mut lat);
            crate::runtime::publish_status(
                &status_pub,
                &crate::runtime::Status {
                    node: name.clone(),
                    t: tk,
                    t_end: sc.t_end,
                    events: events_total,
                    sent: stats.sent + stats.links_sent,
                    delivered: stats.delivered + stats.links_delivered,
                    rejected: stats.rejected.total() + stats.link_rejected.total(),
                    p50_us: l.p50,
                    p99_us: l.p99,
                    done: k == ticks,
                    state: Some(node.state),
                    leader: (layer == Layer::Physical).then_some(sc.leader),
                    ..Default::default()
                },
            );
        }
    }
    stats.lost += events_out.stats().lost;
    stats.links_lost += links_out.iter().map(|o| o.stats().lost).sum::<u64>();
    ev_log.flush();
    smp_log.flush();
    node.observe();
    drop(subs);
    let _ = session.close().wait();
    let fin = NodeFinal {
        t: node.t,
        completed,
        state: vec![node.state],
        internal: node.internal,
        max_rate: node.max_rate,
        max_d_norm: node.max_d,
        min_internal: node.min_internal,
        max_abs_u: vec![node.max_abs_u],
    };
    // With the counters of an earlier life of the node (a restart).
    let stats_path = dir.join("stats.json");
    if spec.resume {
        if let Some(prev) = std::fs::read_to_string(&stats_path)
            .ok()
            .and_then(|t| serde_json::from_str::<NodeStats>(&t).ok())
        {
            let startup = stats.startup_s;
            stats.absorb(&prev);
            stats.startup_s = startup;
        }
    }
    write_json(&stats_path, &stats)?;
    write_json(&dir.join("final.json"), &fin)?;
    Ok(stats)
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
    let mut core = AttackerCore::new(sc.clone());
    let links = core.links().to_vec();
    let keys = &spec.keys;
    let session = zenoh::open(spec.zenoh.clone())
        .wait()
        .map_err(zerr("opening the zenoh session"))?;
    // (arrival, link index or usize::MAX for an auxiliary sample, bytes, key)
    let (tx, rx) = mpsc::channel::<(usize, Vec<u8>, String)>();
    let mut subs = Vec::new();
    for (k, l) in links.iter().enumerate() {
        let tx = tx.clone();
        subs.push(
            session
                .declare_subscriber(keys.link(l.from as u32 + 1, l.to as u32 + 1))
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
    for l in &links {
        let key = keys.relay(l.from as u32 + 1, l.to as u32 + 1);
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
    let mut stats = NodeStats {
        node: "attacker".into(),
        starts: 1,
        startup_s: opened.elapsed().as_secs_f64(),
        ..NodeStats::default()
    };
    let (start_ns, _q) = agree(spec.start, Role::Attacker, keys, &session, stats.startup_s)?;
    let clock = Clock {
        start_ns,
        scale: spec.net.time_scale,
    };
    let end_ns = clock.ns_at(sc.t_end) + 200_000_000;
    let mut captured = 0u64;
    let mut rng = auxlayer_core::rng::SplitMix64::new(spec.net.seed ^ 0xA77AC);
    while now_ns() < end_ns {
        let (k, bytes, key) = match rx.recv_timeout(Duration::from_millis(20)) {
            Ok(m) => m,
            Err(mpsc::RecvTimeoutError::Timeout) => continue,
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        };
        let Ok(mut env) = Envelope::decode(&bytes) else {
            continue;
        };
        if k != usize::MAX {
            let l = links[k];
            if env.values.len() != 1 {
                continue;
            }
            if let Some(v) = core.inject_link(env.t, l.from, l.to, env.values[0]) {
                env.values[0] = v;
                stats.tampered += 1;
                let out = env.encode();
                stats.bytes += out.len() as u64;
                pubs[k].0.put(out).wait().map_err(zerr("relaying"))?;
                stats.links_sent += 1;
            }
            continue;
        }
        captured += 1;
        if captured % 10 != 0 {
            continue;
        }
        let out =
            crate::runtime::attack_try(captured, &bytes, &mut env, &mut stats.tries, &mut rng);
        session.put(key, out).wait().map_err(zerr("trying"))?;
    }
    drop(subs);
    let _ = session.close().wait();
    write_json(&dir.join("stats.json"), &stats)?;
    write_json(
        &dir.join("final.json"),
        &NodeFinal {
            t: sc.t_end,
            completed: true,
            ..NodeFinal::default()
        },
    )?;
    Ok(stats)
}
