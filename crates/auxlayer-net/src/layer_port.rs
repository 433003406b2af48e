//! A layer node (one node per layer) as a [`Port`]: its [`Inbox`] (acceptance of the
//! other layer's samples and of the link bundles), its event and link outboxes with
//! their faults, its logs, its status and the live viewers' feed.

use crate::auth::{Endpoint, LinkKey, MasterKey, Receiver};
use crate::config::{AttackMode, NetworkConfig};
use crate::error::{NetError, Result};
use crate::feed::{FeedBuffer, Layout};
use crate::inbox::{outbox, Inbox, Outbox, Src};
use crate::node::{ticks_until, LayerNode, NodeSettings};
use crate::port::{
    Arrival, Clock, Flow, Headers, Lines, Port, Publication, Put, Role, Schedule, Subscription, To,
    Urgency,
};
use crate::record::{diverged, row, NodeFinal, Status};
use crate::stats::NodeStats;
use crate::tamper::attacked_links;
use crate::wire::{Envelope, Keys, Kind};
use auxlayer::Scenario;
use auxlayer_core::{Layer, Sample, Source, Transport};
use std::sync::Arc;

/// The senders of a layer node: agent numbers on the wire (0: the layer, for a
/// layer-wide rule; 1 to n, one per agent, for a per-agent rule).
pub fn sender_numbers(sc: &Scenario) -> Vec<u32> {
    if sc.trigger.is_per_agent() {
        (1..=sc.agents() as u32).collect()
    } else {
        vec![0]
    }
}

/// Whether the physical node relays its links through the attacker: `[network] attack
/// = "relay"` and links under attack.
pub fn relays(sc: &Scenario, net: &NetworkConfig) -> bool {
    net.attack == AttackMode::Relay && !attacked_links(sc).is_empty()
}

/// A layer node without its I/O.
pub struct LayerPort {
    inbox: Inbox,
    /// The sending counters (the receiving ones are the inbox's, joined at the end).
    stats: NodeStats,
    sc: Arc<Scenario>,
    layer: Layer,
    name: String,
    settings: NodeSettings,
    relay: bool,
    /// One key per sender of this node (the layer, or each agent).
    own_keys: Vec<Option<LinkKey>>,
    events_out: Outbox,
    links_out: Outbox,
    feed: FeedBuffer,
    events_total: u64,
    diverged_at: Option<[f64; 2]>,
    record_every: u64,
    /// The last tick, and how many internal variables the feed's rows carry (both fixed
    /// for the run: not worked out again at every tick).
    ticks: u64,
    feed_internal: usize,
    due: Vec<Sample>,
}

impl LayerPort {
    /// The node of `layer` at `t = 0`; `master` is required when the run authenticates.
    pub fn new(
        sc: Arc<Scenario>,
        layer: Layer,
        net: &NetworkConfig,
        master: Option<&MasterKey>,
        run: &str,
    ) -> Result<Self> {
        let name = layer.name().to_string();
        if net.authenticate && master.is_none() {
            return Err(NetError::Config(format!(
                "the {name} node: [network] authenticate = true needs a key (--key FILE, from `auxlayer keygen`)"
            )));
        }
        let settings = NodeSettings::of(&sc, net);
        let tick = settings.tick;
        let node = LayerNode::new(sc.clone(), layer, settings)?;
        let key = |from: Layer, agent: u32, to: Layer| {
            master
                .filter(|_| net.authenticate)
                .map(|m| m.link_key(run, Endpoint::new(from, agent), Endpoint::new(to, 0)))
        };
        let numbers = sender_numbers(&sc);
        let own_keys = numbers
            .iter()
            .map(|&a| key(layer, a, layer.other()))
            .collect();
        let receivers = numbers
            .iter()
            .map(|&a| Receiver::new(key(layer.other(), a, layer), net.max_age))
            .collect();
        let (me, other) = (layer.name(), layer.other().name());
        let record_every = ((settings.record_dt / tick).round() as u64).max(1);
        let (ticks, feed_internal) = (ticks_until(sc.t_end, tick), Layout::of(&sc).internal);
        Ok(LayerPort {
            inbox: Inbox::new(node, receivers, net.max_age),
            stats: NodeStats {
                node: name.clone(),
                starts: 1,
                ..NodeStats::default()
            },
            relay: relays(&sc, net),
            feed: FeedBuffer::new(&name, Layout::of(&sc), 0, net.time_scale),
            sc,
            layer,
            name,
            settings,
            own_keys,
            events_out: outbox(net, me, other, tick),
            links_out: outbox(net, me, "attacker", tick),
            events_total: 0,
            diverged_at: None,
            record_every,
            ticks,
            feed_internal,
            due: Vec::new(),
        })
    }

    /// The node's state machine.
    pub fn node(&self) -> &LayerNode {
        &self.inbox.node
    }

    /// The node's state machine, to change (external robots' reports).
    pub fn node_mut(&mut self) -> &mut LayerNode {
        &mut self.inbox.node
    }

    fn per_agent(&self) -> bool {
        self.inbox.node.per_agent()
    }

    /// The index of a sample's sender (its publication and key).
    fn sender_index(&self, s: &Sample) -> usize {
        match s.from {
            Source::Agent(a) if self.per_agent() => a.index(),
            _ => 0,
        }
    }

    /// The publication index of the link bundles, and of the feed.
    fn link_pub(&self) -> Option<usize> {
        (self.relay && self.layer == Layer::Physical).then_some(self.own_keys.len())
    }

    fn feed_pub(&self) -> usize {
        self.own_keys.len() + usize::from(self.link_pub().is_some())
    }

    fn seal(&mut self, kind: Kind, s: &Sample, now_ns: u64, key: Option<usize>) -> Vec<u8> {
        let mut env = Envelope::sample(s, now_ns);
        env.kind = kind;
        let bytes = match key.and_then(|k| self.own_keys[k].as_ref()) {
            Some(k) => k.seal(&env),
            None => env.encode(),
        };
        self.stats.bytes += bytes.len() as u64;
        bytes
    }

    /// The `events.csv` line of a sample: `t,seq,v1,...` (layer-wide rule) or
    /// `t,agent,seq,value` (per-agent).
    fn event_line(e: &Sample) -> String {
        let mut head = Vec::new();
        if let Source::Agent(a) = e.from {
            head.push(a.get() as f64);
        }
        head.push(e.seq as f64);
        row(e.t, head.into_iter().chain(e.values.iter().copied()))
    }

    fn extra_n(&self) -> usize {
        match self.layer {
            Layer::Physical => self.sc.dynamics.extra_names().len(),
            Layer::Auxiliary => 0,
        }
    }
}

impl Port for LayerPort {
    type Src = Src;

    fn name(&self) -> &str {
        &self.name
    }

    fn role(&self) -> Role {
        Role::of(self.layer)
    }

    fn subscriptions(&self, keys: &Keys) -> Vec<Subscription<Src>> {
        // With a per-agent rule every agent's samples have their own key
        // (`<layer>/<i>`): the node listens to all of them (`<layer>/*`, which also takes
        // `<layer>/all`).
        let other = self.layer.other();
        let samples = if self.per_agent() {
            keys.layer_all(other)
        } else {
            keys.sample(other, 0)
        };
        let mut subs = vec![Subscription {
            key: samples,
            src: Src::Event,
            remote_only: true,
        }];
        if self.relay && self.layer == Layer::Physical {
            subs.push(Subscription {
                key: keys.relay(0, 0),
                src: Src::Links,
                remote_only: true,
            });
        }
        subs
    }

    fn publications(&self, keys: &Keys) -> Vec<Publication> {
        let mut pubs: Vec<Publication> = sender_numbers(&self.sc)
            .into_iter()
            .map(|a| Publication {
                key: keys.sample(self.layer, a),
                urgency: Urgency::Events,
                must_match: true,
            })
            .collect();
        if self.link_pub().is_some() {
            pubs.push(Publication {
                key: keys.link(0, 0),
                urgency: Urgency::Links,
                must_match: true,
            });
        }
        pubs.push(Publication {
            key: keys.feed(&self.name),
            urgency: Urgency::BestEffort,
            must_match: false,
        });
        pubs
    }

    fn schedule(&self) -> Schedule {
        Schedule {
            tick: self.settings.tick,
            ticks: self.ticks,
            paced: true,
        }
    }

    fn max_pending(&self) -> usize {
        // Before the start a genuine peer sends its initial samples (one per sender)
        // and a few link bundles.
        4 * self.sc.agents() + 64
    }

    fn headers(&self) -> Option<Headers> {
        let n = self.sc.agents();
        let events = if self.per_agent() {
            "t,agent,seq,value".to_string()
        } else {
            let v: Vec<String> = (1..=n).map(|i| format!("v{i}")).collect();
            format!("t,seq,{}", v.join(","))
        };
        let mut h = vec!["t".to_string()];
        h.extend((1..=n).map(|i| format!("s{i}")));
        if self.per_agent() {
            h.extend((1..=n).map(|i| format!("internal{i}")));
        } else {
            h.push("internal".into());
        }
        h.extend((1..=n).map(|i| format!("held{i}")));
        if self.layer == Layer::Physical {
            h.extend(self.sc.dynamics.extra_names().iter().cloned());
        }
        h.push("d_norm".into());
        Some(Headers {
            events,
            samples: h.join(","),
        })
    }

    fn resume(&mut self, now: f64, samples: Option<&[f64]>, events: &[Vec<f64>]) -> Result<u64> {
        // From the last logged state; the virtual (or physical) agents did not move
        // while the node was down. Sequence numbers continue from the log.
        let Some(r) = samples else {
            return Ok(0);
        };
        let n = self.sc.agents();
        let per_agent = self.per_agent();
        let node = &mut self.inbox.node;
        let m = node.internal.len();
        if r.len() < 1 + 2 * n + m {
            return Err(NetError::Format(format!(
                "the {} node cannot resume: its last logged row has {} values, not {}",
                self.name,
                r.len(),
                1 + 2 * n + m
            )));
        }
        let state = r[1..1 + n].to_vec();
        let internal = r[1 + n..1 + n + m].to_vec();
        let held = r[1 + n + m..1 + 2 * n + m].to_vec();
        // Each sender's last logged sample (time, sequence number, value).
        let mut sent: Vec<(f64, u64, Vec<f64>)> = if per_agent {
            (0..n).map(|i| (0.0, 0, vec![state[i]])).collect()
        } else {
            vec![(0.0, 0, state.clone())]
        };
        for e in events {
            if per_agent && e.len() == 4 && e[1] >= 1.0 && (e[1] as usize) <= n {
                sent[e[1] as usize - 1] = (e[0], e[2] as u64, vec![e[3]]);
            } else if !per_agent && e.len() == 2 + n {
                sent[0] = (e[0], e[1] as u64, e[2..].to_vec());
            }
        }
        // The events of the lives before: each sender's samples are numbered from 1 (its
        // initial one is 0), so its last logged number counts them.
        self.events_total = sent.iter().map(|(_, seq, _)| seq).sum();
        let tick = self.settings.tick;
        let first_tick = (now.max(0.0) / tick).ceil() as u64;
        node.resume(first_tick as f64 * tick, &state, &internal, &sent);
        node.restore_held(&held);
        Ok(first_tick)
    }

    fn started(&mut self, clock: Clock) {
        self.feed = FeedBuffer::new(
            &self.name,
            Layout::of(&self.sc),
            clock.start_ns,
            clock.scale,
        );
    }

    fn begin(&mut self, now_ns: u64, out: &mut Vec<Put>, lines: &mut Lines) {
        for init in self.inbox.node.initial_samples() {
            let k = self.sender_index(&init);
            let bytes = self.seal(Kind::Sample, &init, now_ns, Some(k));
            out.push(Put {
                to: To::Pub(k),
                bytes,
            });
            self.stats.sent += 1;
            lines.events.push(Self::event_line(&init));
        }
    }

    fn handle(&mut self, m: Arrival<'_, Src>, _out: &mut Vec<Put>) {
        self.inbox.handle(m.t, m.limit, m.now_ns, m.src, m.bytes);
    }

    fn tick(
        &mut self,
        k: u64,
        tk: f64,
        now_ns: u64,
        out: &mut Vec<Put>,
        lines: &mut Lines,
    ) -> Flow {
        let n = self.sc.agents();
        let ticks = self.ticks;
        let extra_n = self.extra_n();
        let node = &mut self.inbox.node;
        let tout = node.tick(tk);
        if let Some(mag) = diverged(&node.state, self.sc.solver.divergence_limit) {
            self.diverged_at = Some([tk, mag]);
            return Flow::Stop;
        }
        if k % self.record_every == 0 || k == ticks {
            let (dn, _) = node.observe();
            let mut vals: Vec<f64> = node.state.clone();
            vals.extend_from_slice(&node.internal);
            vals.extend_from_slice(&node.held);
            vals.extend_from_slice(&node.extra);
            vals.push(dn);
            // The feed: `t`, the state, the internal variables (if the rule has any),
            // the extra states, `d_norm` (the logged row without the held samples).
            let m = vals.len() - 1 - 2 * n - extra_n;
            let feed_internal = self.feed_internal;
            let mut r = Vec::with_capacity(vals.len() + 1 - n);
            r.push(tk);
            r.extend_from_slice(&vals[..n + feed_internal.min(m)]);
            r.extend_from_slice(&vals[2 * n + m..]);
            self.feed.row(r);
            lines.samples.push(row(tk, vals));
        }
        let link_seq = node.link_seq();
        for e in tout.events {
            self.events_total += 1;
            let agent = match e.from {
                Source::Agent(a) => a.get(),
                Source::Layer => 0,
            };
            self.feed.event(e.t, agent, e.seq);
            lines.events.push(Self::event_line(&e));
            self.stats.sent += 1;
            self.events_out.send(tk, e);
        }
        if let Some(values) = tout.links {
            self.stats.links_sent += 1;
            self.links_out.send(
                tk,
                Sample {
                    from: Source::Layer,
                    layer: Layer::Physical,
                    seq: link_seq,
                    t: tk,
                    values,
                },
            );
        }
        let mut due = std::mem::take(&mut self.due);
        due.clear();
        self.events_out.receive_due(tk, &mut due);
        for s in &due {
            let k = self.sender_index(s);
            let bytes = self.seal(Kind::Sample, s, now_ns, Some(k));
            out.push(Put {
                to: To::Pub(k),
                bytes,
            });
        }
        if let Some(lp) = self.link_pub() {
            due.clear();
            self.links_out.receive_due(tk, &mut due);
            for s in &due {
                let bytes = self.seal(Kind::Link, s, now_ns, None);
                out.push(Put {
                    to: To::Pub(lp),
                    bytes,
                });
            }
        }
        self.due = due;
        Flow::Continue
    }

    fn status(&mut self, tk: f64, done: bool, out: &mut Vec<Put>) -> Status {
        let n = self.sc.agents();
        let got = &self.inbox.stats;
        let mut lat = got.latency_us.clone();
        let l = crate::stats::Latency::of(&mut lat);
        let node = &self.inbox.node;
        let err = (self.layer == Layer::Physical)
            .then(|| (self.sc.leader - node.state.iter().sum::<f64>() / n as f64).abs());
        // The feed before the status: a viewer that stops at the last status has the
        // last rows.
        if let Some(f) = self.feed.take() {
            out.push(Put {
                to: To::Pub(self.feed_pub()),
                bytes: f.encode(),
            });
        }
        Status {
            node: self.name.clone(),
            t: tk,
            t_end: self.sc.t_end,
            events: self.events_total,
            sent: self.stats.sent,
            delivered: got.delivered,
            rejected: got.rejected.total(),
            p50_us: l.p50,
            p99_us: l.p99,
            consensus_error: err,
            tampered: 0,
            done,
            ..Status::default()
        }
    }

    fn stats_mut(&mut self) -> &mut NodeStats {
        &mut self.stats
    }

    fn must_hear(&self) -> bool {
        true
    }

    fn exclusive(&self) -> bool {
        true
    }

    fn peer(&self) -> Option<&str> {
        Some(self.layer.other().name())
    }

    fn checkpoint(&self) -> Option<(NodeStats, NodeFinal)> {
        Some(self.totals(false))
    }

    fn finish(mut self, completed: bool) -> (NodeStats, NodeFinal) {
        self.inbox.node.observe();
        self.totals(completed)
    }
}

impl LayerPort {
    /// The life's counters so far (the sending ones and the inbox's receiving ones, the
    /// faults' losses) and its final figures, had it ended now.
    fn totals(&self, completed: bool) -> (NodeStats, NodeFinal) {
        let mut stats = self.stats.clone();
        stats.lost += self.events_out.stats().lost;
        stats.links_lost += self.links_out.stats().lost;
        stats.absorb(&self.inbox.stats);
        let node = &self.inbox.node;
        let fin = NodeFinal {
            t: node.t,
            completed,
            state: node.state.clone(),
            internal: node.internal.iter().sum(),
            max_rate: node.max_rate,
            max_d_norm: node.max_d_norm,
            min_internal: node.min_internal,
            max_abs_u: node.max_abs_u.clone(),
            diverged: self.diverged_at,
        };
        (stats, fin)
    }
}

#[cfg(test)]
#[path = "layer_port_tests.rs"]
mod tests;
