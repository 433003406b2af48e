//! One agent as a node (`--split agents`), sans-IO: no clock, no sockets. An
//! [`AgentNode`] is physical agent `i` or virtual agent `i` alone. It holds only what a
//! deployed agent would:
//!
//! - its own state (`x_i` or `z_i`) and internal variable (`eta_i` or `nu_i`);
//! - its [`Sender`] (what it last sent to the other layer, the sequence number);
//! - the last values heard from its in-layer neighbours (link messages; for a physical
//!   agent, what came through the attacker on an attacked link), entries `j != i` of
//!   row `i` of `A` (or `H`);
//! - the last samples of its partners in the other layer, the entries of row `i` of `K`
//!   (physical) or `G` (auxiliary), and the held input `cx_i = beta (K zbar)_i + b_i x0`
//!   (or `cz_i = -beta (G xbar)_i + beta D_i x0`) they give.
//!
//! Between ticks (and up to each delivery) it integrates its own state and internal
//! variable with a fixed-step RK4, with the core's [`ConsensusLaw::physical_input`] (or
//! [`ConsensusLaw::auxiliary_rate`]) on row `i` only, its neighbours' values held. At a
//! tick it checks the per-agent rule on [`Measures`] built from its own terms (as
//! `auxlayer::model::System::agent_measures` does: `ex2 = (x_i - xbar_i)^2`, `eta_i`),
//! and puts its own value on its outgoing links every `link_every` ticks.
//!
//! Under a single-layer protocol (`[protocol] kind = "none"`, `"w-msr"`, `"et-w-msr"` or
//! a registered one) a physical agent has no partners and no internal variable: its
//! input is the protocol's ([`Protocol::input`]) on the values last heard from its
//! neighbours, and under an event-triggered protocol it puts its state on its links
//! only when its broadcast condition holds at a tick (never at `t = 0`, the initial
//! state being known), a compromised agent at every link tick (the attacker speaks for
//! it; its sends are not counted as broadcasts). There is no auxiliary layer.
//!
//! The row products read a dense vector of the layer (`view`) in which only row `i`'s
//! entries are ever written: the agent's own value and what its neighbours sent. The
//! other entries stay NaN, so a read outside the row would show in the result.

use crate::error::{NetError, Result};
use crate::node::{Ignored, NodeSettings};
use auxlayer::Scenario;
use auxlayer_core::protocol::{Broadcast, Follower, Protocol, Received};
use auxlayer_core::rule::{EventRule, Measures, RuleKind};
use auxlayer_core::{AgentId, ConsensusLaw, Csr, Layer, Sample, Sender, Source};
use std::sync::Arc;

/// Whether the scenario can run with one node per agent; the reason when not.
pub fn check_split(sc: &Scenario) -> Result<()> {
    let r = sc.trigger;
    if sc.protocol.is_auxiliary()
        && !(r.is_per_agent() || r.is_continuous() || matches!(r, RuleKind::Periodic(_)))
    {
        return Err(NetError::Config(format!(
            "--split agents: trigger.kind = \"{}\" is a layer-wide rule: its condition is over the whole layer's state, which needs the whole layer in one place; with one node per agent use the per-agent rule (trigger.kind = \"distributed\"), \"periodic\" or \"continuous\", or run one node per layer (without --split)",
            r.name()
        )));
    }
    if !sc.dynamics.is_single_integrator() {
        return Err(NetError::Config(format!(
            "--split agents: the agent dynamics \"{}\" are integrated for the whole layer at once; one node per agent supports single integrators only",
            sc.dynamics.name()
        )));
    }
    Ok(())
}

/// The layers that have agent nodes: both, or under a single-layer protocol the
/// physical one alone.
pub fn layers_of(sc: &Scenario) -> &'static [Layer] {
    if sc.protocol.is_auxiliary() {
        &Layer::BOTH
    } else {
        &[Layer::Physical]
    }
}

/// The entries `j != i` of row `i` (nonzero).
fn off_diagonal(m: &Csr, i: usize) -> Vec<usize> {
    m.row(i)
        .filter(|&(j, v)| j != i && v != 0.0)
        .map(|(j, _)| j)
        .collect()
}

/// The nonzero entries of row `i`.
fn nonzero(m: &Csr, i: usize) -> Vec<usize> {
    m.row(i)
        .filter(|&(_, v)| v != 0.0)
        .map(|(j, _)| j)
        .collect()
}

/// Who talks to whom with one node per agent (0-based), shared by every agent of a run.
#[derive(Debug, Clone)]
pub struct Topology {
    /// In-layer neighbours agent `i` listens to: `[layer][i]`.
    pub hears: [Vec<Vec<usize>>; 2],
    /// In-layer agents that listen to agent `i`: `[layer][i]`.
    pub heard_by: [Vec<Vec<usize>>; 2],
    /// Agents of the other layer whose samples agent `i` uses: `[layer][i]` (row `i` of
    /// `K` for a physical agent, of `G` for a virtual one).
    pub partners: [Vec<Vec<usize>>; 2],
    /// Agents of the other layer that use the samples of agent `j`: `[layer][j]`
    /// (column `j` of `K` for a virtual agent `j`, of `G` for a physical one).
    pub used_by: [Vec<Vec<usize>>; 2],
}

impl Topology {
    /// The topology of a scenario's consensus law: both layers, or under a
    /// single-layer protocol the physical links alone.
    pub fn of_scenario(sc: &Scenario, law: &ConsensusLaw) -> Self {
        let mut t = Topology::of(law);
        if !sc.protocol.is_auxiliary() {
            let none = || vec![Vec::new(); law.n()];
            t.hears[1] = none();
            t.heard_by[1] = none();
            t.partners = [none(), none()];
            t.used_by = [none(), none()];
        }
        t
    }

    /// The topology of a consensus law.
    pub fn of(law: &ConsensusLaw) -> Self {
        let n = law.n();
        let at = law.a.transpose();
        let ht = law.h.transpose();
        let (kt, gt) = (law.k.transpose(), law.g.transpose());
        let rows = |m: &Csr, f: fn(&Csr, usize) -> Vec<usize>| (0..n).map(|i| f(m, i)).collect();
        Topology {
            hears: [rows(&law.a, off_diagonal), rows(&law.h, off_diagonal)],
            heard_by: [rows(&at, off_diagonal), rows(&ht, off_diagonal)],
            partners: [rows(&law.k, nonzero), rows(&law.g, nonzero)],
            used_by: [rows(&gt, nonzero), rows(&kt, nonzero)],
        }
    }
}

/// What an agent's tick produced.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AgentTick {
    /// An event: the sample for the other layer.
    pub event: Option<Sample>,
    /// Link values are due: (link sequence number, the agent's own value) for each of its
    /// outgoing in-layer links.
    pub link: Option<(u64, f64)>,
    /// A record row is due.
    pub record: bool,
}

/// What a physical agent runs under a single-layer protocol.
#[derive(Debug)]
struct Single {
    protocol: Arc<dyn Protocol>,
    broadcast: Option<Broadcast>,
    /// `a_ij` per neighbour, in the order of `neighbours`.
    weights: Vec<f64>,
    pin: f64,
    compromised: bool,
    received: Vec<Received>,
    scratch: Vec<bool>,
}

/// One agent of one layer.
#[derive(Debug)]
pub struct AgentNode {
    sc: Arc<Scenario>,
    law: Arc<ConsensusLaw>,
    rule: RuleKind,
    /// The layer.
    pub layer: Layer,
    /// 0-based index.
    pub i: usize,
    /// Time reached, seconds of run time.
    pub t: f64,
    /// `x_i` or `z_i`.
    pub state: f64,
    /// `eta_i` or `nu_i`.
    pub internal: f64,
    sender: Sender,
    /// In-layer neighbours (0-based), in the order of `hears`.
    pub neighbours: Vec<usize>,
    neighbour_seq: Vec<Option<u64>>,
    /// Partners in the other layer (0-based).
    pub partners: Vec<usize>,
    partner_seq: Vec<Option<u64>>,
    view: Vec<f64>,
    held: Vec<f64>,
    c: f64,
    zoh: Option<f64>,
    attack_local: bool,
    single: Option<Single>,
    d_scratch: Vec<f64>,
    link_every: u64,
    link_seq: u64,
    h_max: f64,
    record_every: u64,
    tick_index: u64,
    /// Largest `|state'|` seen at the ticks.
    pub max_rate: f64,
    /// Largest `|d_i|` seen at the ticks (physical).
    pub max_d: f64,
    /// Smallest internal variable seen.
    pub min_internal: f64,
    /// Largest `|u_i|` (physical).
    pub max_abs_u: f64,
}

impl AgentNode {
    /// Agent `i` (0-based) of `layer` at `t = 0`, from the scenario's initial states: its
    /// neighbours' values and its partners' samples are the initial ones until the first
    /// messages arrive (every agent sends its initial sample at start-up).
    pub fn new(
        sc: Arc<Scenario>,
        law: Arc<ConsensusLaw>,
        topo: &Topology,
        layer: Layer,
        i: usize,
        s: NodeSettings,
    ) -> Result<Self> {
        check_split(&sc)?;
        let n = law.n();
        if i >= n {
            return Err(NetError::Config(format!(
                "agent {} does not exist: the layer has {n} agents",
                i + 1
            )));
        }
        let li = layer.index();
        let (own, other) = match layer {
            Layer::Physical => (&sc.initial_x, &sc.initial_z),
            Layer::Auxiliary => (&sc.initial_z, &sc.initial_x),
        };
        let neighbours = topo.hears[li][i].clone();
        let partners = topo.partners[li][i].clone();
        let mut view = vec![f64::NAN; n];
        view[i] = own[i];
        for &j in &neighbours {
            view[j] = own[j];
        }
        let mut held = vec![f64::NAN; n];
        for &j in &partners {
            held[j] = other[j];
        }
        let (eta0, nu0) = if sc.trigger.is_per_agent() {
            sc.internal_initial()
        } else {
            (sc.eta0, sc.nu0)
        };
        let internal = match layer {
            Layer::Physical => eta0,
            Layer::Auxiliary => nu0,
        };
        let sender = Sender::new(layer, Source::Agent(AgentId::from_index(i)), 0.0, &[own[i]]);
        let single = match sc.protocol.single() {
            Some(protocol) if layer == Layer::Physical => Some(Single {
                broadcast: protocol.broadcast(),
                protocol,
                weights: neighbours
                    .iter()
                    .map(|&j| law.a.row(i).find(|&(c, _)| c == j).map_or(0.0, |e| e.1))
                    .collect(),
                pin: law.b[i],
                compromised: sc.attack.compromised().contains(&i),
                received: Vec::with_capacity(neighbours.len()),
                scratch: Vec::with_capacity(neighbours.len()),
            }),
            Some(_) => {
                return Err(NetError::Config(format!(
                "protocol.kind = {:?} has no auxiliary layer: it runs physical agent nodes only",
                sc.protocol.kind
            )))
            }
            None => None,
        };
        let internal = if single.is_some() { 0.0 } else { internal };
        let mut a = AgentNode {
            rule: sc.trigger,
            layer,
            i,
            t: 0.0,
            state: own[i],
            internal,
            sender,
            neighbour_seq: vec![None; neighbours.len()],
            neighbours,
            partner_seq: vec![None; partners.len()],
            partners,
            view,
            held,
            c: 0.0,
            zoh: None,
            attack_local: s.attack_local && layer == Layer::Physical && single.is_none(),
            single,
            d_scratch: Vec::new(),
            link_every: s.link_every.max(1),
            link_seq: 0,
            h_max: s.tick / 4.0,
            record_every: ((s.record_dt / s.tick).round() as u64).max(1),
            tick_index: 0,
            max_rate: 0.0,
            max_d: 0.0,
            min_internal: internal,
            max_abs_u: 0.0,
            sc,
            law,
        };
        a.c = a.held_input();
        Ok(a)
    }

    /// Resumes a restarted agent from its log at tick `first_tick` (time `t`): its state
    /// and internal variable, its sender's last sample (time, sequence number, value),
    /// the partners' held samples and the neighbours' last values (in the order of
    /// [`AgentNode::partners`] and [`AgentNode::neighbours`]). The link messages'
    /// numbers continue from those sent before `first_tick` (one every `link_every`
    /// ticks from tick 0), so that the receivers take them; the next message of each
    /// partner and neighbour is taken, whatever its number.
    #[allow(clippy::too_many_arguments)]
    pub fn resume(
        &mut self,
        first_tick: u64,
        t: f64,
        state: f64,
        internal: f64,
        sent: (f64, u64, f64),
        held: &[f64],
        heard: &[f64],
    ) {
        self.t = t;
        self.state = state;
        self.view[self.i] = state;
        self.internal = internal;
        let from = self.sender.initial_sample().from;
        self.sender = Sender::new(self.layer, from, sent.0, &[sent.2]);
        while self.sender.seq() < sent.1 {
            self.sender.send(sent.0, &[sent.2]);
        }
        for (&j, &v) in self.partners.iter().zip(held) {
            self.held[j] = v;
        }
        for (&j, &v) in self.neighbours.iter().zip(heard) {
            self.view[j] = v;
        }
        self.partner_seq.iter_mut().for_each(|s| *s = None);
        self.neighbour_seq.iter_mut().for_each(|s| *s = None);
        self.c = self.held_input();
        self.zoh = None;
        self.tick_index = first_tick;
        self.link_seq = first_tick.div_ceil(self.link_every);
    }

    /// The sender.
    pub fn sender(&self) -> &Sender {
        &self.sender
    }

    /// The initial sample (sequence number 0).
    pub fn initial_sample(&self) -> Sample {
        self.sender.initial_sample()
    }

    /// The last value heard from in-layer neighbour `j` (0-based).
    pub fn heard(&self, j: usize) -> f64 {
        self.view[j]
    }

    /// The held sample of partner `j` of the other layer (0-based).
    pub fn held(&self, j: usize) -> f64 {
        self.held[j]
    }

    /// The held input `cx_i` or `cz_i` from the partners' samples (row `i` only).
    fn held_input(&self) -> f64 {
        let (i, law) = (self.i, &*self.law);
        match self.layer {
            Layer::Physical => law.beta * law.k.row_dot(i, &self.held) + law.b[i] * law.x0,
            Layer::Auxiliary => {
                -law.beta * law.g.row_dot(i, &self.held) + law.beta * law.d[i] * law.x0
            }
        }
    }

    /// `(u_i, d_i)` with the own state at `s` (attack evaluated locally only with
    /// `[network] attack = "local"`; with the relay it is in the neighbours' values).
    fn input(&mut self, t: f64, s: f64) -> (f64, f64) {
        if let Some(u) = self.zoh {
            return (u, 0.0);
        }
        self.view[self.i] = s;
        if let Some(p) = &mut self.single {
            p.received.clear();
            for (&j, &weight) in self.neighbours.iter().zip(&p.weights) {
                p.received.push(Received {
                    from: j as u32,
                    weight,
                    value: self.view[j],
                });
            }
            let me = Follower::single(s, p.pin, self.law.x0);
            return (p.protocol.input(me, &mut p.received, &mut p.scratch), 0.0);
        }
        let mut u = self.law.physical_input(self.i, &self.view, self.c);
        let mut d = 0.0;
        if self.attack_local {
            // The model's d_i(x, t) on what agent i knows (its own row).
            let n = self.view.len();
            self.d_scratch.resize(n, 0.0);
            let known: Vec<f64> = self
                .view
                .iter()
                .map(|v| if v.is_finite() { *v } else { 0.0 })
                .collect();
            self.sc.attack.apply(t, &known, &mut self.d_scratch);
            d = self.d_scratch[self.i];
            u += d;
        }
        (u, d)
    }

    /// `(state', internal')` at `(t, s, internal)`.
    fn rates(&mut self, t: f64, s: f64, w: f64) -> [f64; 2] {
        let e = s - self.sender.sent()[0];
        match self.layer {
            Layer::Physical if self.single.is_some() => [self.input(t, s).0, 0.0],
            Layer::Physical => {
                let (u, _) = self.input(t, s);
                [u, self.rule.internal_rates(e * e, 0.0, w, 0.0)[0]]
            }
            Layer::Auxiliary => {
                self.view[self.i] = s;
                let r = self.law.auxiliary_rate(self.i, &self.view, self.c);
                [r, self.rule.internal_rates(0.0, e * e, 0.0, w)[1]]
            }
        }
    }

    /// Integrates up to `t` (no-op when `t` is not ahead).
    pub fn advance(&mut self, t: f64) {
        if t <= self.t {
            return;
        }
        let steps = ((t - self.t) / self.h_max).ceil().max(1.0) as usize;
        let h = (t - self.t) / steps as f64;
        let (mut s, mut w, mut tt) = (self.state, self.internal, self.t);
        for _ in 0..steps {
            let k1 = self.rates(tt, s, w);
            let k2 = self.rates(tt + 0.5 * h, s + 0.5 * h * k1[0], w + 0.5 * h * k1[1]);
            let k3 = self.rates(tt + 0.5 * h, s + 0.5 * h * k2[0], w + 0.5 * h * k2[1]);
            let k4 = self.rates(tt + h, s + h * k3[0], w + h * k3[1]);
            s += h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]);
            w += h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]);
            tt += h;
        }
        self.state = s;
        self.view[self.i] = s;
        self.min_internal = self.min_internal.min(w);
        self.internal = w.max(0.0);
        self.t = t;
    }

    /// `(|d_i|, |state'|)` now (records and observed maxima).
    pub fn observe(&mut self) -> (f64, f64) {
        let (t, s, w) = (self.t, self.state, self.internal);
        let r = self.rates(t, s, w)[0];
        let mut d = 0.0;
        if self.layer == Layer::Physical {
            let zoh = self.zoh.take();
            let (u, dl) = self.input(t, s);
            self.zoh = zoh;
            self.max_abs_u = self.max_abs_u.max(u.abs());
            d = dl.abs();
        }
        self.max_rate = self.max_rate.max(r.abs());
        self.max_d = self.max_d.max(d);
        (d, r.abs())
    }

    /// A controller tick at `t`: integrate to `t`, hold the input (sampled control),
    /// check the rule on the agent's own measures and say what to send.
    pub fn tick(&mut self, t: f64) -> AgentTick {
        self.advance(t);
        let mut out = AgentTick {
            record: self.tick_index % self.record_every == 0,
            ..AgentTick::default()
        };
        let links_due = self.tick_index % self.link_every == 0;
        self.tick_index += 1;
        if self.layer == Layer::Physical && self.sc.hardware.controller_period.is_some() {
            self.zoh = None;
            let (u, _) = self.input(t, self.state);
            self.zoh = Some(u);
        }
        if let Some((b, c)) = self.single.as_ref().map(|p| (p.broadcast, p.compromised)) {
            return self.tick_single(t, links_due, b, c, out);
        }
        let fire = if self.rule.is_continuous() {
            true
        } else {
            let m = self.measures(t);
            t > self.sender.last_t() && self.rule.evaluate(&m)[self.layer.index()].fires()
        };
        if fire {
            out.event = Some(self.sender.send(t, &[self.state]));
        }
        if links_due {
            self.link_seq += 1;
            out.link = Some((self.link_seq, self.state));
        }
        out
    }

    /// The end of a tick under a single-layer protocol: a broadcast when the condition
    /// holds (event-triggered; it goes out on the links), the links every `link_every`
    /// ticks otherwise (and for a compromised agent, whose sends the attacker makes).
    fn tick_single(
        &mut self,
        t: f64,
        links_due: bool,
        broadcast: Option<Broadcast>,
        compromised: bool,
        mut out: AgentTick,
    ) -> AgentTick {
        match broadcast {
            Some(b) if !compromised => {
                let xhat = self.sender.sent()[0];
                if t > 0.0 && b.condition(t, self.state, xhat) >= 0.0 {
                    out.event = Some(self.sender.send(t, &[self.state]));
                    self.link_seq += 1;
                    out.link = Some((self.link_seq, self.state));
                }
            }
            _ if links_due => {
                self.link_seq += 1;
                out.link = Some((self.link_seq, self.state));
            }
            _ => {}
        }
        out
    }

    /// Whether the agent runs a single-layer protocol.
    pub fn is_single(&self) -> bool {
        self.single.is_some()
    }

    /// What the rule sees of this agent at `t`: its own sampling error and internal
    /// variable, the time of its own last send.
    pub fn measures(&self, t: f64) -> Measures {
        let e = self.state - self.sender.sent()[0];
        let mut m = Measures {
            t,
            last: [self.sender.last_t(); 2],
            ..Measures::default()
        };
        match self.layer {
            Layer::Physical => {
                m.ex2 = e * e;
                m.eta = self.internal;
            }
            Layer::Auxiliary => {
                m.ez2 = e * e;
                m.nu = self.internal;
            }
        }
        m
    }

    /// A neighbour's value arrived on the link `from -> i` (message number `seq`); call
    /// [`AgentNode::advance`] to its arrival time first. Applied only when newer.
    pub fn deliver_link(&mut self, from: usize, seq: u64, value: f64) -> Result<(), Ignored> {
        let Some(k) = self.neighbours.iter().position(|&j| j == from) else {
            return Err(Ignored::Shape);
        };
        if self.neighbour_seq[k].is_some_and(|h| seq <= h) {
            return Err(Ignored::OutOfOrder);
        }
        self.neighbour_seq[k] = Some(seq);
        self.view[from] = value;
        Ok(())
    }

    /// A sample of a partner in the other layer arrived (advance to its arrival first).
    /// Applied only when newer than the one held from that partner.
    pub fn deliver(&mut self, s: &Sample) -> Result<(), Ignored> {
        if s.layer != self.layer.other() || s.values.len() != 1 {
            return Err(Ignored::Shape);
        }
        let Source::Agent(a) = s.from else {
            return Err(Ignored::Shape);
        };
        let Some(k) = self.partners.iter().position(|&j| j == a.index()) else {
            return Err(Ignored::Shape);
        };
        if self.partner_seq[k].is_some_and(|h| s.seq <= h) {
            return Err(Ignored::OutOfOrder);
        }
        self.partner_seq[k] = Some(s.seq);
        self.held[a.index()] = s.values[0];
        self.c = self.held_input();
        Ok(())
    }
}
