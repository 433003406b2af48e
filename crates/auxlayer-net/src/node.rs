//! The nodes' state machines, sans-IO: no clock, no sockets. A driver (the zenoh runtime)
//! advances a node to a time, delivers the samples that arrived
//! and calls [`LayerNode::tick`] at every controller tick; the node says what to send.
//!
//! A [`LayerNode`] is one whole layer (one node per layer, the paper's two PCs). It runs
//! the agent core: the scenario's event rule ([`RuleKind`], evaluated on [`Measures`] at
//! every tick), the consensus law ([`ConsensusLaw`]) and a [`Sender`]. Between ticks
//! (and up to each delivery) it integrates its layer with a fixed-step RK4:
//!
//! - physical: `x' = f(u)` with `u = A x + beta K zbar + b x0` (the law's
//!   `physical_inputs`) plus the attack, through the scenario's agent dynamics, and
//!   `eta' = -eta + sigma1 ||x - xbar||^2` (the rule's `internal_rates`);
//! - auxiliary: `z' = H z + cz` (`auxiliary_rates`) and `nu'` likewise.
//!
//! With `[hardware] controller_rate` the physical input is computed at each tick and held
//! (zero-order hold), as the simulator's sampled controller does; otherwise the law is
//! evaluated continuously with the held samples of the other layer.
//!
//! **The attack.** In the model, `d_i = sum_j a_ij d_ij` is what the links `j -> i`
//! carry on top of `x_j`. With the attacker as a relay, the physical node puts the values
//! of the attacked links on the wire at every tick and uses, for each attacked link, the
//! value it got back (held until the next one arrives) in place of `x_j`: its input is
//! `u_i = (A x)_i + cx_i + sum_{attacked j} (r_ij - x_j)`, so the attacker's `d_ij = r_ij -
//! x_j(t_k)` enters exactly as the model's `d`, sampled at the ticks. With
//! `[network] attack = "local"` the node evaluates the scenario's `d(x, t)` itself, as the
//! simulator does.

use crate::error::{NetError, Result};
use crate::tamper::{attacked_links, Link};
use auxlayer::Scenario;
use auxlayer_core::rule::{EventRule, Measures, RuleKind};
use auxlayer_core::{AgentId, ConsensusLaw, Layer, Sample, Sender, Source};
use std::sync::Arc;

/// What a tick produced.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TickOut {
    /// The events: the samples to send to the other layer (at most one for a layer-wide
    /// rule; with a per-agent rule, one per agent whose own condition holds, each of its
    /// agent's value alone).
    pub events: Vec<Sample>,
    /// Physical node with an attacker relay: the values of the attacked links (in the
    /// order of [`attacked_links`]).
    pub links: Option<Vec<f64>>,
    /// A record row is due (the tick is on the recording grid).
    pub record: bool,
}

/// Why a delivered sample was not applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ignored {
    /// Its sequence number is not newer than the one held (reordered, duplicated).
    OutOfOrder,
    /// Wrong shape (values of another layer or size).
    Shape,
    /// A sequence number no genuine sender can have reached yet.
    Ahead,
}

/// One whole layer: the agent core of every agent of it, driven as one node.
#[derive(Debug)]
pub struct LayerNode {
    sc: Arc<Scenario>,
    /// The layer.
    pub layer: Layer,
    law: ConsensusLaw,
    rule: RuleKind,
    n: usize,
    /// Time reached, seconds of run time.
    pub t: f64,
    /// `x` or `z`.
    pub state: Vec<f64>,
    /// Extra states of the agent dynamics (robots), physical only.
    pub extra: Vec<f64>,
    /// `eta` or `nu`: one for a layer-wide rule, one per agent (`eta_i` or `nu_i`) for a
    /// per-agent rule.
    pub internal: Vec<f64>,
    /// The senders: the layer's, or one per agent for a per-agent rule.
    senders: Vec<Sender>,
    /// The rule is per agent: each agent checks its own condition on its own terms.
    per_agent: bool,
    /// The other layer's held sample (`zbar` or `xbar`).
    pub held: Vec<f64>,
    /// Sequence number of the held sample, per sender of the other layer.
    held_seq: Vec<Option<u64>>,
    /// `cx` or `cz`.
    c: Vec<f64>,
    attack_local: bool,
    relay: Vec<Link>,
    /// Values received on the attacked links (NaN until the first arrives).
    relayed: Vec<f64>,
    relayed_seq: Option<u64>,
    link_seq: u64,
    zoh: Option<Vec<f64>>,
    link_every: u64,
    h_max: f64,
    record_every: u64,
    tick_index: u64,
    /// Largest `||state'||` seen at the ticks.
    pub max_rate: f64,
    /// Largest `||d||` seen at the ticks.
    pub max_d_norm: f64,
    /// Smallest internal variable seen.
    pub min_internal: f64,
    /// Largest `|u_i|`, physical only.
    pub max_abs_u: Vec<f64>,
    scratch: Scratch,
}

#[derive(Debug, Clone, Default)]
struct Scratch {
    u: Vec<f64>,
    d: Vec<f64>,
    k: [Vec<f64>; 4],
    y: Vec<f64>,
}

/// Settings of a node that are not in the scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeSettings {
    /// Controller tick period, seconds of run time.
    pub tick: f64,
    /// Recording interval, seconds (rounded to a whole number of ticks).
    pub record_dt: f64,
    /// The physical node evaluates `d(x, t)` itself (no attacker relay).
    pub attack_local: bool,
    /// The attacked links' values go through the attacker every this many ticks.
    pub link_every: u64,
}

impl NodeSettings {
    /// The settings of a scenario and its `[network]` section.
    pub fn of(sc: &Scenario, net: &crate::config::NetworkConfig) -> Self {
        NodeSettings {
            tick: tick_period(sc, net),
            record_dt: net.record_dt.unwrap_or(sc.solver.record_dt),
            attack_local: net.attack == crate::config::AttackMode::Local,
            link_every: net.link_every.max(1),
        }
    }
}

pub use crate::config::tick_period;

/// The number of the tick at `t` (ticks at `k * tick`).
pub fn ticks_until(t_end: f64, tick: f64) -> u64 {
    (t_end / tick + 1e-9).floor() as u64
}

impl LayerNode {
    /// The node of `layer` at `t = 0`, from the scenario's initial states.
    pub fn new(sc: Arc<Scenario>, layer: Layer, s: NodeSettings) -> Result<Self> {
        if !sc.protocol.is_auxiliary() {
            return Err(NetError::Config(format!(
                "protocol.kind = {:?} is a single-layer protocol: each physical agent applies it to what it hears, one node per agent (--split agents --agent I)",
                sc.protocol.kind
            )));
        }
        let rule = sc.trigger;
        if rule.needs_levels() {
            return Err(NetError::Config(format!(
                "trigger.kind = \"{}\" needs both layers' states in one place; a networked run supports \"dynamic\", \"distributed\", \"periodic\" and \"continuous\"",
                rule.name()
            )));
        }
        let law = sc.law();
        let n = sc.agents();
        let (state, held) = match layer {
            Layer::Physical => (sc.initial_x.clone(), sc.initial_z.clone()),
            Layer::Auxiliary => (sc.initial_z.clone(), sc.initial_x.clone()),
        };
        let mut c = vec![0.0; n];
        match layer {
            Layer::Physical => law.held_physical(&held, &mut c),
            Layer::Auxiliary => law.held_auxiliary(&held, &mut c),
        }
        let extra = match layer {
            Layer::Physical => sc.dynamics.initial_extra(&state),
            Layer::Auxiliary => Vec::new(),
        };
        let per_agent = rule.is_per_agent();
        let (eta0, nu0) = if per_agent {
            sc.internal_initial()
        } else {
            (sc.eta0, sc.nu0)
        };
        let w0 = match layer {
            Layer::Physical => eta0,
            Layer::Auxiliary => nu0,
        };
        let internal = vec![w0; if per_agent { n } else { 1 }];
        let attack_local = s.attack_local && layer == Layer::Physical;
        let relay = if layer == Layer::Physical && !s.attack_local {
            attacked_links(&sc)
        } else {
            Vec::new()
        };
        let senders: Vec<Sender> = if per_agent {
            (0..n)
                .map(|i| {
                    Sender::new(
                        layer,
                        Source::Agent(AgentId::from_index(i)),
                        0.0,
                        &state[i..=i],
                    )
                })
                .collect()
        } else {
            vec![Sender::new(layer, Source::Layer, 0.0, &state)]
        };
        let h_max = s.tick / 4.0;
        let record_every = ((s.record_dt / s.tick).round() as u64).max(1);
        Ok(LayerNode {
            layer,
            law,
            rule,
            n,
            t: 0.0,
            held_seq: vec![None; senders.len()],
            senders,
            per_agent,
            c,
            attack_local,
            relayed: vec![f64::NAN; relay.len()],
            relay,
            relayed_seq: None,
            link_seq: 0,
            zoh: None,
            link_every: s.link_every.max(1),
            h_max,
            record_every,
            tick_index: 0,
            max_rate: 0.0,
            max_d_norm: 0.0,
            min_internal: w0,
            max_abs_u: vec![0.0; n],
            scratch: Scratch::default(),
            state,
            extra,
            internal,
            held,
            sc,
        })
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.sc
    }

    /// The senders (what was last sent, the sequence numbers): the layer's, or one per
    /// agent for a per-agent rule.
    pub fn senders(&self) -> &[Sender] {
        &self.senders
    }

    /// Whether the rule is per agent (one sender, condition and internal variable per
    /// agent).
    pub fn per_agent(&self) -> bool {
        self.per_agent
    }

    /// The initial samples (sequence number 0), one per sender.
    pub fn initial_samples(&self) -> Vec<Sample> {
        self.senders.iter().map(Sender::initial_sample).collect()
    }

    /// The attacked links this node relays through the attacker.
    pub fn relay_links(&self) -> &[Link] {
        &self.relay
    }

    /// Resumes a restarted node from a logged state: time, state, internal variables and
    /// each sender's last sample (time, sequence number, value), in the order of
    /// [`LayerNode::senders`].
    pub fn resume(
        &mut self,
        t: f64,
        state: &[f64],
        internal: &[f64],
        sent: &[(f64, u64, Vec<f64>)],
    ) {
        self.t = t;
        self.state.copy_from_slice(state);
        self.internal.copy_from_slice(internal);
        for (s, (lt, seq, v)) in self.senders.iter_mut().zip(sent) {
            let from = s.initial_sample().from;
            *s = Sender::new(self.layer, from, *lt, v);
            // Bring the sender's counter to the logged one.
            while s.seq() < *seq {
                s.send(*lt, v);
            }
        }
        self.tick_index = 0;
    }

    /// The input `u` (and `d`) at `(t, x)`.
    fn input(&self, t: f64, x: &[f64], u: &mut [f64], d: &mut [f64]) {
        d.fill(0.0);
        if let Some(h) = &self.zoh {
            u.copy_from_slice(h);
            return;
        }
        self.law.physical_inputs(x, &self.c, u);
        if self.attack_local {
            self.sc.attack.apply(t, x, d);
        } else {
            for (l, r) in self.relay.iter().zip(&self.relayed) {
                if r.is_finite() {
                    d[l.to] += r - x[l.from];
                }
            }
        }
        for (ui, di) in u.iter_mut().zip(d.iter()) {
            *ui += di;
        }
    }

    /// `dy = f(t, y)` for `y = [state, extra, internal]` (`internal`: one value, or one
    /// per agent for a per-agent rule).
    fn rates(&self, t: f64, y: &[f64], dy: &mut [f64], u: &mut [f64], d: &mut [f64]) {
        let n = self.n;
        let m = self.internal.len();
        let (s, rest) = y.split_at(n);
        let (ds, drest) = dy.split_at_mut(n);
        let (e, w) = rest.split_at(rest.len() - m);
        let (de, dint) = drest.split_at_mut(drest.len() - m);
        match self.layer {
            Layer::Physical => {
                self.input(t, s, u, d);
                self.sc.dynamics.apply(u, s, e, ds, de);
            }
            Layer::Auxiliary => self.law.auxiliary_rates(s, &self.c, ds),
        }
        let li = self.layer.index();
        for (k, (dw, sender)) in dint.iter_mut().zip(&self.senders).enumerate() {
            // A per-agent rule: agent k's own error and internal variable.
            let err2 = if self.per_agent {
                let e = s[k] - sender.sent()[0];
                e * e
            } else {
                sender.error2(s)
            };
            let r = match self.layer {
                Layer::Physical => self.rule.internal_rates(err2, 0.0, w[k], 0.0),
                Layer::Auxiliary => self.rule.internal_rates(0.0, err2, 0.0, w[k]),
            };
            *dw = r[li];
        }
    }

    /// Integrates up to `t` (no-op when `t` is not ahead).
    pub fn advance(&mut self, t: f64) {
        if t <= self.t {
            return;
        }
        let n = self.n;
        let m = self.internal.len();
        let dim = n + self.extra.len() + m;
        let mut sc = std::mem::take(&mut self.scratch);
        sc.u.resize(n, 0.0);
        sc.d.resize(n, 0.0);
        for k in &mut sc.k {
            k.resize(dim, 0.0);
        }
        sc.y.resize(dim, 0.0);
        let mut y: Vec<f64> = Vec::with_capacity(dim);
        y.extend_from_slice(&self.state);
        y.extend_from_slice(&self.extra);
        y.extend_from_slice(&self.internal);
        let steps = ((t - self.t) / self.h_max).ceil().max(1.0) as usize;
        let h = (t - self.t) / steps as f64;
        let mut tt = self.t;
        for _ in 0..steps {
            let [k1, k2, k3, k4] = &mut sc.k;
            self.rates(tt, &y, k1, &mut sc.u, &mut sc.d);
            for i in 0..dim {
                sc.y[i] = y[i] + 0.5 * h * k1[i];
            }
            self.rates(tt + 0.5 * h, &sc.y, k2, &mut sc.u, &mut sc.d);
            for i in 0..dim {
                sc.y[i] = y[i] + 0.5 * h * k2[i];
            }
            self.rates(tt + 0.5 * h, &sc.y, k3, &mut sc.u, &mut sc.d);
            for i in 0..dim {
                sc.y[i] = y[i] + h * k3[i];
            }
            self.rates(tt + h, &sc.y, k4, &mut sc.u, &mut sc.d);
            for i in 0..dim {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            tt += h;
        }
        self.state.copy_from_slice(&y[..n]);
        self.extra.copy_from_slice(&y[n..dim - m]);
        for (w, v) in self.internal.iter_mut().zip(&y[dim - m..]) {
            self.min_internal = self.min_internal.min(*v);
            *w = v.max(0.0);
        }
        self.t = t;
        self.scratch = sc;
    }

    /// `||d||` and `||state'||` now (for the records and the observed maxima).
    pub fn observe(&mut self) -> (f64, f64) {
        let n = self.n;
        let dim = n + self.extra.len() + self.internal.len();
        let mut y = self.state.clone();
        y.extend_from_slice(&self.extra);
        y.extend_from_slice(&self.internal);
        let (mut dy, mut u, mut d) = (vec![0.0; dim], vec![0.0; n], vec![0.0; n]);
        self.rates(self.t, &y, &mut dy, &mut u, &mut d);
        let rate = dy[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
        let dn = d.iter().map(|v| v * v).sum::<f64>().sqrt();
        if self.layer == Layer::Physical {
            for (m, ui) in self.max_abs_u.iter_mut().zip(&u) {
                *m = m.max(ui.abs());
            }
        }
        self.max_rate = self.max_rate.max(rate);
        self.max_d_norm = self.max_d_norm.max(dn);
        (dn, rate)
    }

    /// A controller tick at `t`: integrate to `t`, hold the input (sampled control),
    /// check the event rule and say what to send.
    pub fn tick(&mut self, t: f64) -> TickOut {
        self.advance(t);
        let mut out = TickOut {
            record: self.tick_index % self.record_every == 0,
            ..TickOut::default()
        };
        let links_due = self.tick_index % self.link_every == 0;
        self.tick_index += 1;
        if self.layer == Layer::Physical && self.sc.hardware.controller_period.is_some() {
            self.zoh = None;
            let (mut u, mut d) = (vec![0.0; self.n], vec![0.0; self.n]);
            self.input(t, &self.state, &mut u, &mut d);
            self.zoh = Some(u);
        }
        let li = self.layer.index();
        for k in 0..self.senders.len() {
            let sender = &self.senders[k];
            // Layer-wide: the layer's error and internal variable; per agent: agent k's
            // own (as the simulator's `System::agent_measures`).
            let (err2, value) = if self.per_agent {
                let e = self.state[k] - sender.sent()[0];
                (e * e, &self.state[k..=k])
            } else {
                (sender.error2(&self.state), &self.state[..])
            };
            let mut m = Measures {
                t,
                ..Measures::default()
            };
            m.last[li] = sender.last_t();
            match self.layer {
                Layer::Physical => {
                    m.ex2 = err2;
                    m.eta = self.internal[k];
                }
                Layer::Auxiliary => {
                    m.ez2 = err2;
                    m.nu = self.internal[k];
                }
            }
            let fire = if self.rule.is_continuous() {
                true
            } else {
                t > sender.last_t() && self.rule.evaluate(&m)[li].fires()
            };
            if fire {
                let value = value.to_vec();
                out.events.push(self.senders[k].send(t, &value));
            }
        }
        if !self.relay.is_empty() && links_due {
            self.link_seq += 1;
            out.links = Some(self.relay.iter().map(|l| self.state[l.from]).collect());
        }
        out
    }

    /// Robot `i` (0-based) as its own report has it: angular position `x` (the agent's
    /// state) and position `(px, py)` (its extra states), replacing what the model
    /// integrated (external robots, `crate::robots`).
    pub fn set_robot(&mut self, i: usize, x: f64, (px, py): (f64, f64)) {
        if self.layer != Layer::Physical || 2 * i + 1 >= self.extra.len() {
            return;
        }
        self.state[i] = x;
        self.extra[2 * i] = px;
        self.extra[2 * i + 1] = py;
    }

    /// The turn rate each robot applies now, `x_i' = w_i`: the input held at the last
    /// tick (or the law's input now), saturated by the unicycle (MODEL.md §9).
    pub fn robot_rates(&self) -> Vec<f64> {
        let n = self.n;
        let dim = n + self.extra.len() + self.internal.len();
        let mut y = self.state.clone();
        y.extend_from_slice(&self.extra);
        y.extend_from_slice(&self.internal);
        let (mut dy, mut u, mut d) = (vec![0.0; dim], vec![0.0; n], vec![0.0; n]);
        self.rates(self.t, &y, &mut dy, &mut u, &mut d);
        dy.truncate(n);
        dy
    }

    /// The sequence number of the last link bundle sent (0: none yet).
    pub fn link_seq(&self) -> u64 {
        self.link_seq
    }

    /// A sample of the other layer arrived (call [`LayerNode::advance`] to its arrival
    /// time first). It is applied only when it is newer than the one held.
    pub fn deliver(&mut self, s: &Sample) -> Result<(), Ignored> {
        if s.layer != self.layer.other() {
            return Err(Ignored::Shape);
        }
        // One held sequence number per sender of the other layer: the layer's, or each
        // agent's for a per-agent rule.
        let k = match s.from {
            Source::Layer if !self.per_agent && s.values.len() == self.n => 0,
            Source::Agent(a) if self.per_agent && a.index() < self.n && s.values.len() == 1 => {
                a.index()
            }
            _ => return Err(Ignored::Shape),
        };
        if self.held_seq[k].is_some_and(|h| s.seq <= h) {
            return Err(Ignored::OutOfOrder);
        }
        let mut changed = Vec::new();
        s.apply_to(&mut self.held, &mut changed);
        match self.layer {
            Layer::Physical => self.law.held_physical(&self.held, &mut self.c),
            Layer::Auxiliary => self.law.held_auxiliary(&self.held, &mut self.c),
        }
        self.held_seq[k] = Some(s.seq);
        Ok(())
    }

    /// The attacker's values of the attacked links arrived (bundle number `seq`).
    pub fn deliver_links(&mut self, seq: u64, values: &[f64]) -> Result<(), Ignored> {
        if values.len() != self.relay.len() {
            return Err(Ignored::Shape);
        }
        // The bundles are this node's own, relayed: one numbered beyond those it has
        // sent is made up, and taken it would latch every later genuine one as older.
        if seq > self.link_seq {
            return Err(Ignored::Ahead);
        }
        if self.relayed_seq.is_some_and(|h| seq <= h) {
            return Err(Ignored::OutOfOrder);
        }
        self.relayed.copy_from_slice(values);
        self.relayed_seq = Some(seq);
        Ok(())
    }

    /// The sequence numbers of the held sample, per sender of the other layer.
    pub fn held_seq(&self) -> &[Option<u64>] {
        &self.held_seq
    }

    /// Restores the held sample from a log (a restart): the values, the law's held
    /// inputs from them, and no sequence number (the next sample of each sender is
    /// taken, whatever its number).
    pub fn restore_held(&mut self, held: &[f64]) {
        self.held.copy_from_slice(held);
        match self.layer {
            Layer::Physical => self.law.held_physical(&self.held, &mut self.c),
            Layer::Auxiliary => self.law.held_auxiliary(&self.held, &mut self.c),
        }
        self.forget_held_seq();
    }

    /// Forgets the held samples' sequence numbers (a restarted node takes the next
    /// sample of each sender, whatever its number).
    pub fn forget_held_seq(&mut self) {
        self.held_seq.iter_mut().for_each(|h| *h = None);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::load_text;
    use std::path::Path;

    const PAPER: &str = include_str!("../../../scenarios/paper-simulation.toml");

    fn paper(overrides: &[&str]) -> Arc<Scenario> {
        let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        Arc::new(
            load_text(PAPER, Path::new("p.toml"), "p", &ov)
                .unwrap()
                .scenario,
        )
    }

    /// The physical node's relayed link bundles are its own: one numbered beyond the
    /// bundles it has sent is refused (one message numbered 2^64 - 1 on `relay/all/all`
    /// used to latch the layer: every later genuine bundle counted as older), and the
    /// genuine ones after it are taken.
    #[test]
    fn a_relayed_bundle_numbered_beyond_those_sent_is_refused() {
        let sc = paper(&[]);
        let net = crate::config::NetworkConfig::default();
        let mut node =
            LayerNode::new(sc.clone(), Layer::Physical, NodeSettings::of(&sc, &net)).unwrap();
        let m = node.relay_links().len();
        assert!(m > 0);
        assert_eq!(
            node.deliver_links(u64::MAX, &vec![882.9; m]),
            Err(Ignored::Ahead)
        );
        assert_eq!(node.deliver_links(1, &vec![0.5; m]), Err(Ignored::Ahead));
        let mut k = 0;
        while node.link_seq() == 0 {
            node.tick(k as f64 * 1e-3);
            k += 1;
        }
        assert_eq!(node.deliver_links(1, &vec![0.5; m]), Ok(()));
        assert_eq!(
            node.deliver_links(1, &vec![0.5; m]),
            Err(Ignored::OutOfOrder)
        );
    }
}
