//! The in-memory driver of `--split agents`: every agent node ([`AgentPort`]) and the
//! per-link attacker ([`LinkAttackerPort`]) in one thread, in virtual time, their
//! messages carried on a bus keyed by the same key expressions as on zenoh and delivered
//! a fixed latency after they were sent. The nodes' logic, checks, fault injection and
//! logs are those of a deployment; what is left out is the scheduling of a real machine
//! (every tick runs on time) and the scatter of real latencies. The same scenario gives
//! the same run, bit for bit, on any machine: the driver of tests where timing is not
//! the subject, and `auxlayer net --in-memory`.
//!
//! Order within one tick `t_k`: first every message whose arrival time is at most `t_k`
//! is delivered, in order of arrival (ties in the order they were sent), each applied at
//! its arrival time (an agent integrates to it first); then the agents tick in order
//! (physical 1 to n, then auxiliary 1 to n), and what they send arrives at
//! `t_k + latency`. The attacker relays at once: a relayed value arrives `latency` after
//! the attacker got the original.

use crate::agent::Topology;
use crate::agent_port::{AgentPort, In, LinkAttackerPort, Out};
use crate::auth::MasterKey;
use crate::config::NetworkConfig;
use crate::node::{ticks_until, NodeSettings};
use crate::runtime::{row, Log};
use crate::stats::NodeStats;
use crate::wire::Keys;
use auxlayer::Scenario;
use auxlayer_core::{ConsensusLaw, Layer};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::path::Path;
use std::sync::Arc;

/// Who listens on a key.
#[derive(Debug, Clone, Copy)]
enum Sub {
    /// Agent node `p` (index in the driver's list), for what `In` says.
    Agent(usize, In),
    /// The attacker, on attacked link `k`.
    AttackerLink(usize),
    /// The attacker, capturing an auxiliary sample (never its own tries).
    AttackerSample,
}

/// A message in flight.
struct Flight {
    key: usize,
    bytes: Vec<u8>,
    from_attacker: bool,
}

/// The bus: key expressions by number, their subscribers, and what is in flight.
struct Bus {
    ids: HashMap<String, usize>,
    subs: Vec<Vec<Sub>>,
    /// (arrival in ns of run time, order sent) -> message.
    queue: BinaryHeap<Reverse<(u64, u64, usize)>>,
    flights: Vec<Option<Flight>>,
    sent: u64,
}

impl Bus {
    fn new() -> Self {
        Bus {
            ids: HashMap::new(),
            subs: Vec::new(),
            queue: BinaryHeap::new(),
            flights: Vec::new(),
            sent: 0,
        }
    }

    fn id(&mut self, key: &str) -> usize {
        if let Some(&k) = self.ids.get(key) {
            return k;
        }
        let k = self.subs.len();
        self.ids.insert(key.to_string(), k);
        self.subs.push(Vec::new());
        k
    }

    fn subscribe(&mut self, key: &str, s: Sub) {
        let k = self.id(key);
        self.subs[k].push(s);
    }

    fn put(&mut self, key: usize, bytes: Vec<u8>, arrival: f64, from_attacker: bool) {
        let at = (arrival * 1e9).round() as u64;
        self.queue
            .push(Reverse((at, self.sent, self.flights.len())));
        self.flights.push(Some(Flight {
            key,
            bytes,
            from_attacker,
        }));
        self.sent += 1;
    }

    /// The next message due by run time `t` (with its arrival time), if any.
    fn next_due(&mut self, t: f64) -> Option<(f64, Flight)> {
        let lim = (t * 1e9).round() as u64;
        let Reverse((at, _, f)) = *self.queue.peek()?;
        if at > lim {
            return None;
        }
        self.queue.pop();
        Some((
            at as f64 * 1e-9,
            self.flights[f].take().expect("one delivery"),
        ))
    }
}

/// Runs every agent node (and the attacker, when `attacker`) of the scenario to the end
/// in memory, messages arriving `latency` seconds of run time after they were sent, and
/// writes each node's logs under `log_dir` as the zenoh driver does. Returns each
/// node's counters (agents, then the attacker).
#[allow(clippy::too_many_arguments)]
pub fn run_agents(
    sc: Arc<Scenario>,
    law: Arc<ConsensusLaw>,
    topo: &Topology,
    net: &NetworkConfig,
    keys: &Keys,
    master: &MasterKey,
    log_dir: &Path,
    attacker: bool,
    latency: f64,
) -> Result<Vec<NodeStats>, String> {
    if !(latency.is_finite() && latency >= 0.0) {
        return Err(format!(
            "the in-memory latency must be a non-negative number of seconds, not {latency}"
        ));
    }
    let settings = NodeSettings::of(&sc, net);
    let tick = settings.tick;
    let n = sc.agents();
    // Virtual wall clock: run time over the time scale (the latencies the nodes count).
    let wall_ns = |t: f64| (t / net.time_scale * 1e9).round() as u64;
    let mut bus = Bus::new();
    let mut ports = Vec::with_capacity(2 * n);
    let mut topics: Vec<(usize, Vec<usize>)> = Vec::with_capacity(2 * n);
    let mut logs = Vec::with_capacity(2 * n);
    for layer in Layer::BOTH {
        for i in 0..n {
            let port = AgentPort::new(
                sc.clone(),
                law.clone(),
                topo,
                layer,
                i,
                net,
                Some(master),
                keys.run(),
            )?;
            let p = ports.len();
            for (key, src) in port.subscriptions(keys) {
                bus.subscribe(&key, Sub::Agent(p, src));
            }
            let ev = bus.id(&port.event_topic(keys));
            let links = port.link_topics(keys).iter().map(|k| bus.id(k)).collect();
            topics.push((ev, links));
            let dir = log_dir.join(&port.name);
            std::fs::create_dir_all(&dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
            logs.push((
                Log::open(&dir.join("events.csv"), "t,seq,value", false)?,
                Log::open(&dir.join("samples.csv"), &port.samples_header(), false)?,
            ));
            ports.push(port);
        }
    }
    let mut att = attacker.then(|| LinkAttackerPort::new(sc.clone(), net.seed));
    let mut relays = Vec::new();
    if let Some(a) = &att {
        for (k, key) in a.link_topics(keys).iter().enumerate() {
            bus.subscribe(key, Sub::AttackerLink(k));
        }
        relays = a.relay_topics(keys).iter().map(|k| bus.id(k)).collect();
        for j in 1..=n as u32 {
            bus.subscribe(&keys.sample(Layer::Auxiliary, j), Sub::AttackerSample);
        }
    }
    for (p, port) in ports.iter_mut().enumerate() {
        let (init, o) = port.initial(wall_ns(0.0));
        debug_assert_eq!(o.to, Out::Event);
        bus.put(topics[p].0, o.bytes, latency, false);
        logs[p].0.line(&row(0.0, [0.0, init.values[0]]));
    }
    let ticks = ticks_until(sc.t_end, tick);
    let record_every = ((settings.record_dt / tick).round() as u64).max(1);
    let tick_ns = wall_ns(tick);
    let mut out = Vec::new();
    let mut stopped = false;
    for k in 0..=ticks {
        if stopped {
            break;
        }
        let tk = k as f64 * tick;
        while let Some((arr, f)) = bus.next_due(tk) {
            for s in bus.subs[f.key].clone() {
                match s {
                    Sub::Agent(p, src) => ports[p].handle(arr, tk, wall_ns(arr), src, &f.bytes),
                    Sub::AttackerLink(l) => {
                        if let Some(b) = att.as_mut().and_then(|a| a.handle_link(l, &f.bytes)) {
                            bus.put(relays[l], b, arr + latency, true);
                        }
                    }
                    Sub::AttackerSample if !f.from_attacker => {
                        if let Some(b) = att.as_mut().and_then(|a| a.handle_sample(&f.bytes)) {
                            bus.put(f.key, b, arr + latency, true);
                        }
                    }
                    Sub::AttackerSample => {}
                }
            }
        }
        for (p, port) in ports.iter_mut().enumerate() {
            port.stats.lateness.tick(0, tick_ns);
            out.clear();
            let log = port.tick(tk, wall_ns(tk), &mut out);
            if log.diverged {
                stopped = true;
                continue;
            }
            if k % record_every == 0 || k == ticks {
                let vals = port.record();
                logs[p].1.line(&row(tk, vals));
            }
            if let Some((seq, v)) = log.event {
                logs[p].0.line(&row(tk, [seq as f64, v]));
            }
            for o in out.drain(..) {
                let key = match o.to {
                    Out::Event => topics[p].0,
                    Out::Link(l) => topics[p].1[l],
                };
                bus.put(key, o.bytes, tk + latency, false);
            }
        }
    }
    let mut stats = Vec::with_capacity(2 * n + 1);
    for (port, (mut ev, mut smp)) in ports.into_iter().zip(logs) {
        ev.flush();
        smp.flush();
        let dir = log_dir.join(&port.name);
        let completed = !stopped;
        stats.push(port.finish(&dir, completed, false)?);
    }
    if let Some(a) = att {
        let dir = log_dir.join("attacker");
        std::fs::create_dir_all(&dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        stats.push(a.finish(&dir, sc.t_end)?);
    }
    Ok(stats)
}
