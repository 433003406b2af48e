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
use crate::agent_port::{AgentPort, In};
use crate::attacker_port::{LinkAttackerPort, LinkSrc};
use crate::auth::MasterKey;
use crate::config::NetworkConfig;
use crate::error::{NetError, Result};
use crate::port::{Arrival, Clock, Flow, Lines, Port, To};
use crate::runtime::{write_finals, Log};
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
    names: Vec<String>,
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
            names: Vec::new(),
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
        self.names.push(key.to_string());
        self.subs.push(Vec::new());
        k
    }

    fn key(&self, id: usize) -> &str {
        &self.names[id]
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
/// node's counters (agents, then the attacker). The nodes are run through their
/// [`Port`] implementations, as the zenoh driver runs them.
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
) -> Result<Vec<NodeStats>> {
    if !(latency.is_finite() && latency >= 0.0) {
        return Err(NetError::Config(format!(
            "the in-memory latency must be a non-negative number of seconds, not {latency}"
        )));
    }
    let n = sc.agents();
    // Virtual wall clock: run time over the time scale (the latencies the nodes count).
    let wall_ns = |t: f64| (t / net.time_scale * 1e9).round() as u64;
    let mut bus = Bus::new();
    let mut ports = Vec::with_capacity(2 * n);
    // Each port's publications, as bus keys.
    let mut topics: Vec<Vec<usize>> = Vec::with_capacity(2 * n);
    let mut logs = Vec::with_capacity(2 * n);
    for &layer in crate::agent::layers_of(&sc) {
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
            for s in Port::subscriptions(&port, keys) {
                bus.subscribe(&s.key, Sub::Agent(p, s.src));
            }
            topics.push(
                Port::publications(&port, keys)
                    .iter()
                    .map(|pb| bus.id(&pb.key))
                    .collect(),
            );
            let dir = log_dir.join(port.name());
            std::fs::create_dir_all(&dir).map_err(NetError::io("create", &dir))?;
            let h = port.headers().expect("an agent node logs");
            logs.push((
                Log::open(&dir.join("events.csv"), &h.events, false)?,
                Log::open(&dir.join("samples.csv"), &h.samples, false)?,
            ));
            ports.push(port);
        }
    }
    let mut att = attacker.then(|| LinkAttackerPort::new(sc.clone(), net));
    let mut relays = Vec::new();
    if let Some(a) = &att {
        for s in a.subscriptions(keys) {
            if let LinkSrc::Link(k) = s.src {
                bus.subscribe(&s.key, Sub::AttackerLink(k));
            }
        }
        relays = a
            .publications(keys)
            .iter()
            .map(|p| bus.id(&p.key))
            .collect();
        // The bus matches keys exactly: the attacker's `auxiliary/*` is each agent's key.
        for j in 1..=n as u32 {
            bus.subscribe(&keys.sample(Layer::Auxiliary, j), Sub::AttackerSample);
        }
    }
    let clock = Clock {
        start_ns: 0,
        scale: net.time_scale,
    };
    let mut out = Vec::new();
    let mut lines = Lines::default();
    for (p, port) in ports.iter_mut().enumerate() {
        port.started(clock);
        port.begin(wall_ns(0.0), &mut out, &mut lines);
        write(&mut logs[p], &mut lines);
        for o in out.drain(..) {
            let to = key_of(&mut bus, &topics[p], o.to);
            bus.put(to, o.bytes, latency, false);
        }
    }
    let schedule = ports.first().map(|p| p.schedule());
    let (tick, ticks) = schedule.map_or((1.0, 0), |s| (s.tick, s.ticks));
    let tick_ns = wall_ns(tick);
    let mut stopped = false;
    for k in 0..=ticks {
        if stopped {
            break;
        }
        let tk = k as f64 * tick;
        while let Some((arr, f)) = bus.next_due(tk) {
            let key = bus.key(f.key).to_string();
            for s in bus.subs[f.key].clone() {
                let m = Arrival {
                    src: (),
                    key: &key,
                    bytes: &f.bytes,
                    t: arr,
                    limit: tk,
                    now_ns: wall_ns(arr),
                };
                match s {
                    Sub::Agent(p, src) => ports[p].handle(m.with(src), &mut out),
                    Sub::AttackerLink(l) => {
                        if let Some(a) = att.as_mut() {
                            a.handle(m.with(LinkSrc::Link(l)), &mut out);
                        }
                    }
                    Sub::AttackerSample if !f.from_attacker => {
                        if let Some(a) = att.as_mut() {
                            a.handle(m.with(LinkSrc::Sample), &mut out);
                        }
                    }
                    Sub::AttackerSample => {}
                }
                // What the attacker relays arrives `latency` after it got the original.
                for o in out.drain(..) {
                    let to = match o.to {
                        To::Pub(l) => relays[l],
                        To::Key(k) => bus.id(&k),
                    };
                    bus.put(to, o.bytes, arr + latency, true);
                }
            }
        }
        for (p, port) in ports.iter_mut().enumerate() {
            port.stats_mut().lateness.tick(0, tick_ns);
            let flow = port.tick(k, tk, wall_ns(tk), &mut out, &mut lines);
            write(&mut logs[p], &mut lines);
            if flow == Flow::Stop {
                stopped = true;
                out.clear();
                continue;
            }
            for o in out.drain(..) {
                let to = key_of(&mut bus, &topics[p], o.to);
                bus.put(to, o.bytes, tk + latency, false);
            }
        }
    }
    let mut stats = Vec::with_capacity(2 * n + 1);
    for (port, (mut ev, mut smp)) in ports.into_iter().zip(logs) {
        ev.flush();
        smp.flush();
        let dir = log_dir.join(port.name());
        let (s, fin) = Port::finish(port, !stopped);
        stats.push(write_finals(&dir, s, fin, false)?);
    }
    if let Some(a) = att {
        let dir = log_dir.join("attacker");
        std::fs::create_dir_all(&dir).map_err(NetError::io("create", &dir))?;
        let (s, fin) = a.finish(true);
        stats.push(write_finals(&dir, s, fin, false)?);
    }
    Ok(stats)
}

/// The bus key of a port's message.
fn key_of(bus: &mut Bus, topics: &[usize], to: To) -> usize {
    match to {
        To::Pub(i) => topics[i],
        To::Key(k) => bus.id(&k),
    }
}

fn write(logs: &mut (Log, Log), lines: &mut Lines) {
    for l in lines.events.drain(..) {
        logs.0.line(&l);
    }
    for l in lines.samples.drain(..) {
        logs.1.line(&l);
    }
}
