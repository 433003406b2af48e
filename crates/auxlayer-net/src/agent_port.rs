//! One agent node of `--split agents` without its I/O: what it listens to, how it
//! accepts what arrives (decode, tag, staleness, replay window, shape, each rejection
//! counted), what it publishes at a tick (its event samples and link values, through the
//! seeded fault injection, sealed with the link keys) and what it logs. It never reads a
//! clock and owns no socket: the zenoh driver (`crate::split`) and the in-memory
//! driver ([`crate::memory`]) both run it, so a deterministic run in memory exercises
//! the same acceptance and sending code as a deployment.

use crate::agent::{AgentNode, Topology};
use crate::auth::{Endpoint, LinkKey, MasterKey, Receiver, Rejection};
use crate::config::{AttackMode, NetworkConfig};
use crate::error::{NetError, Result};
use crate::inbox::{outbox, Outbox};
use crate::node::{ticks_until, Ignored, NodeSettings};
use crate::port::{
    Arrival, Flow, Headers, Lines, Port, Publication, Put, Role, Schedule, Subscription, To,
    Urgency,
};
use crate::record::{diverged, row, NodeFinal, Status};
use crate::stats::NodeStats;
use crate::tamper::attacked_links;
use crate::wire::{Envelope, Keys, Kind};
use auxlayer::Scenario;
use auxlayer_core::{AgentId, ConsensusLaw, Layer, Sample, Source, Transport};
use std::collections::HashSet;
use std::sync::Arc;

/// What a subscription of an agent node carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum In {
    /// A partner's event sample (index in the agent's partners).
    Event(usize),
    /// A neighbour's link value (index in the agent's neighbours).
    Link(usize),
}

/// Which of the node's publishers a message goes out on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Out {
    /// The agent's event samples (`auxlayer/<run>/<layer>/<i>`).
    Event,
    /// The link to the `k`-th agent that hears this one ([`AgentPort::link_topics`]).
    Link(usize),
}

/// A message to publish.
#[derive(Debug, Clone, PartialEq)]
pub struct Outgoing {
    /// The publisher.
    pub to: Out,
    /// The encoded (and, on an authenticated link, sealed) message.
    pub bytes: Vec<u8>,
}

/// What a tick of the node logs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TickLog {
    /// An event: (sequence number, value sent), for `events.csv`.
    pub event: Option<(u64, f64)>,
    /// The agent's state left `solver.divergence_limit`: the node stops here.
    pub diverged: bool,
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

/// The name of agent `i`'s (0-based) node and log directory: `physical-3`.
pub fn agent_name(layer: Layer, i: usize) -> String {
    format!("{}-{}", layer.name(), i + 1)
}

/// Writes `v` as pretty JSON to `path`.
/// One agent node's state, checks and outboxes.
pub struct AgentPort {
    /// The agent.
    pub node: AgentNode,
    /// Its name and log directory: `physical-3`.
    pub name: String,
    /// Counters (sending and receiving), written to `stats.json`.
    pub stats: NodeStats,
    /// Event samples sent, the initial one included.
    pub events_total: u64,
    layer: Layer,
    me1: u32,
    link_kind: Kind,
    relay: bool,
    attacked: HashSet<(usize, usize)>,
    partner_rx: Vec<Receiver>,
    link_rx: Vec<Receiver>,
    own_key: Option<LinkKey>,
    heard_by: Vec<usize>,
    out_keys: Vec<Option<LinkKey>>,
    events_out: Outbox,
    links_out: Vec<Outbox>,
    due: Vec<Sample>,
    link_period: f64,
    divergence_limit: f64,
    diverged: Option<[f64; 2]>,
    tick: f64,
    ticks: u64,
    record_every: u64,
    t_end: f64,
    leader: f64,
    sent: Vec<Outgoing>,
}

impl AgentPort {
    /// Agent `i` (0-based) of `layer` at `t = 0`; `master` is required when the run
    /// authenticates.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        sc: Arc<Scenario>,
        law: Arc<ConsensusLaw>,
        topo: &Topology,
        layer: Layer,
        i: usize,
        net: &NetworkConfig,
        master: Option<&MasterKey>,
        run: &str,
    ) -> Result<Self> {
        if net.authenticate && master.is_none() {
            return Err(NetError::Config(
                "[network] authenticate = true needs a key (--key FILE, from `auxlayer keygen`)"
                    .into(),
            ));
        }
        let settings = NodeSettings::of(&sc, net);
        let tick = settings.tick;
        let link_every = settings.link_every;
        let sc_limit = sc.solver.divergence_limit;
        let (t_end, leader) = (sc.t_end, sc.leader);
        let ticks = ticks_until(t_end, tick);
        let record_every = ((settings.record_dt / tick).round() as u64).max(1);
        let relay = layer == Layer::Physical && net.attack == AttackMode::Relay;
        let attacked = if relay {
            attacked_links(&sc).iter().map(|l| (l.from, l.to)).collect()
        } else {
            HashSet::new()
        };
        let node = AgentNode::new(sc, law, topo, layer, i, settings)?;
        let other = layer.other();
        let partner_rx = node
            .partners
            .iter()
            .map(|&j| Receiver::new(event_key(net, master, run, other, j), net.max_age))
            .collect();
        let aux_link_key = |from: usize, to: usize| {
            (layer == Layer::Auxiliary)
                .then(|| {
                    key_of(
                        net,
                        master,
                        run,
                        Endpoint::new(Layer::Auxiliary, from as u32 + 1),
                        Endpoint::new(Layer::Auxiliary, to as u32 + 1),
                    )
                })
                .flatten()
        };
        let link_rx = node
            .neighbours
            .iter()
            .map(|&j| Receiver::new(aux_link_key(j, i), net.max_age))
            .collect();
        let heard_by = topo.heard_by[layer.index()][i].clone();
        let out_keys = heard_by.iter().map(|&j| aux_link_key(i, j)).collect();
        let me1 = i as u32 + 1;
        let links_out = heard_by
            .iter()
            .map(|&j| outbox(net, &me1.to_string(), &(j + 1).to_string(), tick))
            .collect();
        Ok(AgentPort {
            name: agent_name(layer, i),
            stats: NodeStats {
                node: agent_name(layer, i),
                starts: 1,
                ..NodeStats::default()
            },
            events_total: node.sender().seq(),
            own_key: event_key(net, master, run, layer, i),
            node,
            layer,
            me1,
            link_kind: match layer {
                Layer::Physical => Kind::Link,
                Layer::Auxiliary => Kind::AuxLink,
            },
            relay,
            attacked,
            partner_rx,
            link_rx,
            heard_by,
            out_keys,
            events_out: outbox(net, layer.name(), other.name(), tick),
            links_out,
            due: Vec::new(),
            link_period: link_every as f64 * tick,
            divergence_limit: sc_limit,
            diverged: None,
            tick,
            ticks,
            record_every,
            t_end,
            leader,
            sent: Vec::new(),
        })
    }

    /// The key expressions the node subscribes to, with what each carries: its partners'
    /// samples, and its neighbours' values (a physical link under attack through the
    /// attacker's relay key).
    pub fn subscriptions(&self, keys: &Keys) -> Vec<(String, In)> {
        let other = self.layer.other();
        let i = self.node.i;
        let mut subs: Vec<(String, In)> = self
            .node
            .partners
            .iter()
            .enumerate()
            .map(|(k, &j)| (keys.sample(other, j as u32 + 1), In::Event(k)))
            .collect();
        for (k, &j) in self.node.neighbours.iter().enumerate() {
            let key = match self.layer {
                Layer::Physical if self.relay && self.attacked.contains(&(j, i)) => {
                    keys.relay(j as u32 + 1, self.me1)
                }
                Layer::Physical => keys.link(j as u32 + 1, self.me1),
                Layer::Auxiliary => keys.auxlink(j as u32 + 1, self.me1),
            };
            subs.push((key, In::Link(k)));
        }
        subs
    }

    /// The key expression of the node's event samples ([`Out::Event`]).
    pub fn event_topic(&self, keys: &Keys) -> String {
        keys.sample(self.layer, self.me1)
    }

    /// The key expressions of its outgoing links, in the order of [`Out::Link`].
    pub fn link_topics(&self, keys: &Keys) -> Vec<String> {
        self.heard_by
            .iter()
            .map(|&j| match self.layer {
                Layer::Physical => keys.link(self.me1, j as u32 + 1),
                Layer::Auxiliary => keys.auxlink(self.me1, j as u32 + 1),
            })
            .collect()
    }

    fn seal(&mut self, key: Option<&LinkKey>, env: &Envelope) -> Vec<u8> {
        let bytes = match key {
            Some(k) => k.seal(env),
            None => env.encode(),
        };
        self.stats.bytes += bytes.len() as u64;
        bytes
    }

    /// The initial sample (sequence number 0), sealed, stamped with `now_ns`; counted.
    pub fn initial(&mut self, now_ns: u64) -> (Sample, Outgoing) {
        let init = self.node.initial_sample();
        let key = self.own_key.clone();
        let bytes = self.seal(key.as_ref(), &Envelope::sample(&init, now_ns));
        self.stats.sent += 1;
        (
            init,
            Outgoing {
                to: Out::Event,
                bytes,
            },
        )
    }

    /// Checks and applies a message that arrived at run time `t_arr` (applied at most at
    /// `limit`, the tick due next, and never before the node's own time), handled at
    /// wall time `now_ns` (its latency, from the sender's stamp).
    pub fn accept(&mut self, t_arr: f64, limit: f64, now_ns: u64, src: In, bytes: &[u8]) {
        let t_raw = t_arr;
        let max_link = self.max_link_seq(t_raw);
        let node = &mut self.node;
        let stats = &mut self.stats;
        let t_arr = t_arr.clamp(node.t, limit.max(node.t));
        let other = self.layer.other();
        match src {
            In::Event(k) => match self.partner_rx[k].accept(bytes, t_arr) {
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
                                .push(now_ns.saturating_sub(env.sent_ns) as f64 / 1e3);
                        }
                        Err(Ignored::OutOfOrder) => stats.out_of_order += 1,
                        Err(Ignored::Shape | Ignored::Ahead) => {
                            stats.rejected.count(Rejection::Malformed)
                        }
                    }
                }
            },
            In::Link(k) => match self.link_rx[k].accept(bytes, t_arr) {
                Err(r) => stats.link_rejected.count(r),
                Ok(env)
                    if env.kind != self.link_kind
                        || env.layer != self.layer
                        || env.from as usize != node.neighbours[k] + 1
                        || env.to != self.me1
                        || env.values.len() != 1
                        || !env.values[0].is_finite() =>
                {
                    stats.link_rejected.count(Rejection::Malformed)
                }
                // A neighbour sends one link message every `link_every` ticks from tick
                // 0 (numbers 1, 2, ...): by run time `t` (the arrival, unclamped: a node
                // behind its ticks must not refuse a sender that is on time) none has
                // sent more than `t / (link_every tick) + 1`. One numbered beyond would
                // make every later genuine message look older: refused.
                Ok(env) if env.seq > max_link => stats.link_rejected.count(Rejection::Ahead),
                Ok(env) => {
                    node.advance(t_arr);
                    match node.deliver_link(node.neighbours[k], env.seq, env.values[0]) {
                        Ok(()) => {
                            stats.links_delivered += 1;
                            stats
                                .link_rtt_us
                                .push(now_ns.saturating_sub(env.sent_ns) as f64 / 1e3);
                        }
                        Err(_) => stats.link_out_of_order += 1,
                    }
                }
            },
        }
    }

    /// The largest link-message number a genuine neighbour can have sent by run time
    /// `t`: one every `link_every` ticks from tick 0, with one of slack.
    fn max_link_seq(&self, t: f64) -> u64 {
        let period = self.link_period.max(f64::MIN_POSITIVE);
        (t.max(0.0) / period).floor() as u64 + 2
    }

    /// The controller tick at run time `tk` (wall time `now_ns`): the node's own tick,
    /// then what is due to go out through the fault injection, sealed, into `out`.
    pub fn step(&mut self, tk: f64, now_ns: u64, out: &mut Vec<Outgoing>) -> TickLog {
        let t = self.node.tick(tk);
        let mut log = TickLog::default();
        if let Some(m) = diverged(&[self.node.state], self.divergence_limit) {
            self.diverged = Some([tk, m]);
            log.diverged = true;
            return log;
        }
        if let Some(e) = t.event {
            self.events_total += 1;
            log.event = Some((e.seq, e.values[0]));
            // A broadcast of a single-layer protocol goes out on the links alone.
            if !self.node.is_single() {
                self.stats.sent += 1;
                self.events_out.send(tk, e);
            }
        }
        if let Some((seq, v)) = t.link {
            let from = Source::Agent(AgentId::from_index(self.node.i));
            for ob in self.links_out.iter_mut() {
                self.stats.links_sent += 1;
                ob.send(
                    tk,
                    Sample {
                        from,
                        layer: self.layer,
                        seq,
                        t: tk,
                        values: vec![v],
                    },
                );
            }
        }
        let mut due = std::mem::take(&mut self.due);
        due.clear();
        self.events_out.receive_due(tk, &mut due);
        let key = self.own_key.clone();
        for s in &due {
            let bytes = self.seal(key.as_ref(), &Envelope::sample(s, now_ns));
            out.push(Outgoing {
                to: Out::Event,
                bytes,
            });
        }
        for k in 0..self.links_out.len() {
            due.clear();
            self.links_out[k].receive_due(tk, &mut due);
            let key = self.out_keys[k].clone();
            let to = self.heard_by[k] as u32 + 1;
            for s in &due {
                let mut env = Envelope::sample(s, now_ns);
                env.kind = self.link_kind;
                env.to = to;
                let bytes = self.seal(key.as_ref(), &env);
                out.push(Outgoing {
                    to: Out::Link(k),
                    bytes,
                });
            }
        }
        self.due = due;
        log
    }

    /// The header of the node's `samples.csv`: the agent's own terms, then what it holds
    /// (partners' samples, the neighbours' values), from which a restart resumes.
    pub fn samples_header(&self) -> String {
        let mut h = vec![
            "t".to_string(),
            "state".into(),
            "internal".into(),
            "d".into(),
        ];
        h.extend(self.node.partners.iter().map(|j| format!("held{}", j + 1)));
        h.extend(
            self.node
                .neighbours
                .iter()
                .map(|j| format!("heard{}", j + 1)),
        );
        h.join(",")
    }

    /// A row of `samples.csv` (after the time).
    pub fn record(&mut self) -> Vec<f64> {
        let node = &mut self.node;
        let (d, _) = node.observe();
        let mut vals = vec![node.state, node.internal, d];
        vals.extend(node.partners.iter().map(|&j| node.held(j)));
        vals.extend(node.neighbours.iter().map(|&j| node.heard(j)));
        vals
    }

    /// Resumes at the first tick at or after run time `now` (a restart) from its logs:
    /// the last row of `samples.csv` and the last event of `events.csv`. Returns that
    /// first tick.
    pub fn resume_rows(
        &mut self,
        now: f64,
        samples: Option<&[f64]>,
        events: &[Vec<f64>],
    ) -> Result<u64> {
        let (np, nn) = (self.node.partners.len(), self.node.neighbours.len());
        let Some(r) = samples.filter(|r| r.len() == 4 + np + nn) else {
            return Err(NetError::Format(format!(
                "{}: cannot resume: no usable row in its samples.csv",
                self.name
            )));
        };
        let sent = events
            .last()
            .filter(|e| e.len() == 3)
            .map_or((0.0, 0, r[1]), |e| (e[0], e[1] as u64, e[2]));
        let tick = self.tick;
        let first_tick = (now.max(0.0) / tick).ceil() as u64;
        let t_resume = first_tick as f64 * tick;
        self.node.resume(
            first_tick,
            t_resume,
            r[1],
            r[2],
            sent,
            &r[4..4 + np],
            &r[4 + np..],
        );
        self.events_total = self.node.sender().seq();
        Ok(first_tick)
    }

    /// The end of the node's life: what was lost in its outboxes joins its counters;
    /// its counters and final figures.
    pub fn end(mut self, completed: bool) -> (NodeStats, NodeFinal) {
        self.stats.lost += self.events_out.stats().lost;
        self.stats.links_lost += self.links_out.iter().map(|o| o.stats().lost).sum::<u64>();
        let node = &mut self.node;
        node.observe();
        let fin = NodeFinal {
            t: node.t,
            completed,
            state: vec![node.state],
            internal: node.internal,
            max_rate: node.max_rate,
            max_d_norm: node.max_d,
            min_internal: node.min_internal,
            max_abs_u: vec![node.max_abs_u],
            diverged: self.diverged,
        };
        (self.stats, fin)
    }
}

impl Port for AgentPort {
    type Src = In;

    fn name(&self) -> &str {
        &self.name
    }

    fn role(&self) -> Role {
        Role::of(self.layer)
    }

    fn subscriptions(&self, keys: &Keys) -> Vec<Subscription<In>> {
        AgentPort::subscriptions(self, keys)
            .into_iter()
            .map(|(key, src)| Subscription {
                key,
                src,
                remote_only: true,
            })
            .collect()
    }

    /// The event samples first ([`Out::Event`]), then the links in [`Out::Link`]'s
    /// order.
    fn publications(&self, keys: &Keys) -> Vec<Publication> {
        // Under a single-layer protocol no other layer hears the events: the key is
        // kept (the publishers' order stays) but waits for nobody.
        let mut pubs = vec![Publication {
            key: self.event_topic(keys),
            urgency: Urgency::Events,
            must_match: !self.node.is_single(),
        }];
        pubs.extend(self.link_topics(keys).into_iter().map(|key| Publication {
            key,
            urgency: Urgency::Links,
            must_match: true,
        }));
        pubs
    }

    fn schedule(&self) -> Schedule {
        Schedule {
            tick: self.tick,
            ticks: self.ticks,
            paced: true,
        }
    }

    fn max_pending(&self) -> usize {
        // Before the start: each partner's initial sample and a few link messages of
        // each neighbour.
        4 * (self.node.partners.len() + self.node.neighbours.len()) + 64
    }

    fn headers(&self) -> Option<Headers> {
        Some(Headers {
            events: "t,seq,value".into(),
            samples: self.samples_header(),
        })
    }

    fn resume(&mut self, now: f64, samples: Option<&[f64]>, events: &[Vec<f64>]) -> Result<u64> {
        self.resume_rows(now, samples, events)
    }

    fn begin(&mut self, now_ns: u64, out: &mut Vec<Put>, lines: &mut Lines) {
        if self.node.is_single() {
            // The initial state is known to every neighbour: nothing is sent.
            let init = self.node.initial_sample();
            lines.events.push(row(0.0, [0.0, init.values[0]]));
            return;
        }
        let (init, o) = self.initial(now_ns);
        out.push(put(o));
        lines.events.push(row(0.0, [0.0, init.values[0]]));
    }

    fn handle(&mut self, m: Arrival<'_, In>, _out: &mut Vec<Put>) {
        self.accept(m.t, m.limit, m.now_ns, m.src, m.bytes);
    }

    fn tick(
        &mut self,
        k: u64,
        tk: f64,
        now_ns: u64,
        out: &mut Vec<Put>,
        lines: &mut Lines,
    ) -> Flow {
        let mut sent = std::mem::take(&mut self.sent);
        sent.clear();
        let log = self.step(tk, now_ns, &mut sent);
        if log.diverged {
            self.sent = sent;
            return Flow::Stop;
        }
        if k % self.record_every == 0 || k == self.ticks {
            let vals = self.record();
            lines.samples.push(row(tk, vals));
        }
        if let Some((seq, v)) = log.event {
            lines.events.push(row(tk, [seq as f64, v]));
        }
        out.extend(sent.drain(..).map(put));
        self.sent = sent;
        Flow::Continue
    }

    fn status(&mut self, tk: f64, done: bool, _out: &mut Vec<Put>) -> Status {
        let stats = &self.stats;
        let mut lat = stats.latency_us.clone();
        let l = crate::stats::Latency::of(&mut lat);
        Status {
            node: self.name.clone(),
            t: tk,
            t_end: self.t_end,
            events: self.events_total,
            sent: stats.sent + stats.links_sent,
            delivered: stats.delivered + stats.links_delivered,
            rejected: stats.rejected.total() + stats.link_rejected.total(),
            p50_us: l.p50,
            p99_us: l.p99,
            done,
            state: Some(self.node.state),
            leader: (self.layer == Layer::Physical).then_some(self.leader),
            links: Some(crate::record::LinkCounts {
                delivered: stats.links_delivered,
                rejected: stats.link_rejected.total(),
            }),
            ..Default::default()
        }
    }

    fn stats_mut(&mut self) -> &mut NodeStats {
        &mut self.stats
    }

    fn finish(self, completed: bool) -> (NodeStats, NodeFinal) {
        self.end(completed)
    }
}

/// An agent node's message as the driver publishes it.
fn put(o: Outgoing) -> Put {
    Put {
        to: match o.to {
            Out::Event => To::Pub(0),
            Out::Link(k) => To::Pub(1 + k),
        },
        bytes: o.bytes,
    }
}

#[cfg(test)]
#[path = "agent_port_tests.rs"]
mod tests;
