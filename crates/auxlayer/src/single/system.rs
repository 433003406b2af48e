//! The right-hand side of a single-layer protocol: each follower's input from the values
//! it receives on its physical links.
//!
//! # The per-link view of an attack given per agent
//! An attack kind of the scenario (`offset`, `constant`, `sinusoid`, `bounded-random`,
//! `links`) gives the aggregate `d_i` that enters follower `i`'s input
//! (`d_i = sum_j a_ij d_ij`). Under a protocol that looks at each link it is spread
//! evenly over the links into `i`: `d_ij = d_i / sum_j a_ij`, so the receiver gets
//! `r_ij = v_j + d_ij` (`v_j = x_j`, or `xhat_j` under event-triggered broadcasts) on
//! every link, and the sum of what it receives is what the paper's aggregated model
//! adds. A follower with no neighbour gets `d_i` added to its input (no link carries it).
//! The kinds given per link (`links`, `replay`, `dos`, `byzantine`, `ramp`) say what
//! each attacked link carries ([`Attack::received`]): each receiver gets exactly that on
//! its attacked links (`r_ij = v_j + d_ij` for `links` and `ramp`, the held or replayed
//! value, the attacker's value), and `v_j` on the others.
//! A protocol that uses every link ([`Protocol::aggregated`], `kind = "none"`) keeps the
//! aggregated form `u = A x + B x0 + d` (the same numbers summed in another order).

use crate::attack::{apply_with, Attack, Memory, Step};
use crate::dynamics::AgentDynamics;
use auxlayer_core::protocol::{Follower, Protocol, Received, Row, Rows};
use auxlayer_core::sparse::RowExtremes;
use auxlayer_core::Csr;

/// A single-layer system: graph, pins, leader, attack, protocol and dynamics.
#[derive(Debug)]
pub struct SingleSystem<'a> {
    /// Followers.
    pub n: usize,
    /// `A = -(L + B)`: its off-diagonal entries are the link weights `a_ij`.
    pub a: &'a Csr,
    /// Pinning gains `b_i`.
    pub pin: &'a [f64],
    /// Leader state `x0`.
    pub x0: f64,
    /// The attack (aggregate per follower).
    pub attack: &'a dyn Attack,
    /// The protocol.
    pub protocol: &'a dyn Protocol,
    /// The agent dynamics.
    pub dynamics: &'a dyn AgentDynamics,
    /// `sum_j a_ij` per follower.
    pub weight_sum: Vec<f64>,
    /// Whether the aggregated form applies ([`Protocol::aggregated`]: `kind = "none"`).
    pub plain: bool,
    /// Per receiver, the attack's injections on its links `(from, index)` when the
    /// attack is given per link.
    links_into: Option<Vec<Vec<(usize, usize)>>>,
    /// Per follower, whether it is compromised (it never broadcasts, and is left out of
    /// the tracking error).
    pub compromised: Vec<bool>,
}

/// Scratch space of one evaluation.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    /// The attack of the last evaluation.
    pub d: Vec<f64>,
    /// The inputs of the last evaluation.
    pub u: Vec<f64>,
    received: Vec<Received>,
    keep: Vec<bool>,
    /// What the attack remembers of the run (attacks that depend on the past).
    pub memory: Option<Memory>,
    /// The share of the attack each follower receives on every link, and the inputs
    /// of the whole layer from [`Protocol::inputs_from_rows`].
    share: Vec<f64>,
    batch: Vec<f64>,
    extremes: Vec<RowExtremes>,
}

impl<'a> SingleSystem<'a> {
    /// The system over `a`'s graph.
    pub fn new(
        a: &'a Csr,
        pin: &'a [f64],
        x0: f64,
        attack: &'a dyn Attack,
        protocol: &'a dyn Protocol,
        dynamics: &'a dyn AgentDynamics,
    ) -> Self {
        let n = a.n();
        let weight_sum = (0..n)
            .map(|i| a.row(i).filter(|&(j, _)| j != i).map(|(_, w)| w).sum())
            .collect();
        let links_into = attack.link_ends().map(|links| {
            let mut into = vec![Vec::new(); n];
            for (k, &(from, to)) in links.iter().enumerate() {
                into[to].push((from, k));
            }
            into
        });
        let mut compromised = vec![false; n];
        for &j in attack.compromised() {
            compromised[j] = true;
        }
        SingleSystem {
            compromised,
            links_into,
            n,
            a,
            pin,
            x0,
            attack,
            protocol,
            dynamics,
            weight_sum,
            plain: protocol.aggregated(),
        }
    }

    /// Scratch space for [`SingleSystem::rhs`].
    pub fn scratch(&self) -> Scratch {
        Scratch {
            d: vec![0.0; self.n],
            u: vec![0.0; self.n],
            received: Vec::new(),
            keep: Vec::new(),
            memory: self.attack.memory(),
            share: Vec::new(),
            batch: Vec::new(),
            extremes: Vec::new(),
        }
    }

    /// Hands the attack an accepted step of the sent values (attacks that remember).
    pub fn observe(&self, s: &mut Scratch, step: &Step) {
        if let Some(m) = &mut s.memory {
            self.attack.observe(m, step);
        }
    }

    /// `d(x, t)` with the run's memory.
    pub fn attack_into(&self, t: f64, x: &[f64], s: &mut Scratch) {
        apply_with(self.attack, s.memory.as_ref(), t, x, &mut s.d);
    }

    /// `max_i |x_i - x0|` over the followers that are not compromised.
    pub fn tracking_error(&self, x: &[f64]) -> f64 {
        x.iter()
            .zip(&self.compromised)
            .filter(|(_, &c)| !c)
            .map(|(x, _)| (x - self.x0).abs())
            .fold(0.0, f64::max)
    }

    /// What follower `i` receives from each neighbour at `t` when the neighbours'
    /// values are `v` and the attack is `d`.
    fn receive(
        &self,
        t: f64,
        i: usize,
        v: &[f64],
        d: &[f64],
        memory: Option<&Memory>,
        out: &mut Vec<Received>,
    ) {
        out.clear();
        let share = match &self.links_into {
            Some(_) => 0.0,
            None if self.weight_sum[i] > 0.0 => d[i] / self.weight_sum[i],
            None => 0.0,
        };
        for (j, w) in self.a.row(i) {
            if j != i {
                out.push(Received {
                    from: j as u32,
                    weight: w,
                    value: v[j] + share,
                });
            }
        }
        if let Some(into) = &self.links_into {
            for &(from, k) in &into[i] {
                if let Some(r) = out.iter_mut().find(|r| r.from as usize == from) {
                    r.value = self.attack.received(t, k, r.value, memory);
                }
            }
        }
    }

    /// Whether the link `j -> i` carries an attack at `t` (given `d`).
    fn attacked(&self, t: f64, i: usize, j: usize, d: &[f64]) -> bool {
        match &self.links_into {
            Some(into) => into[i]
                .iter()
                .any(|&(from, k)| from == j && self.attack.link_active(t, k)),
            None => d[i] != 0.0,
        }
    }

    /// The inputs `u` for states `y = [x, extra]` at `t`; neighbours are seen at `v`
    /// (`x` itself for a continuous protocol, the last broadcasts otherwise).
    pub fn inputs(&self, t: f64, x: &[f64], v: &[f64], s: &mut Scratch) {
        let n = self.n;
        apply_with(self.attack, s.memory.as_ref(), t, x, &mut s.d);
        if self.plain {
            for i in 0..n {
                s.u[i] = self.pin[i] * self.x0 + s.d[i];
            }
            self.a.mul_add(1.0, x, &mut s.u);
            return;
        }
        let Scratch {
            d,
            u,
            received,
            keep,
            memory,
            share,
            batch,
            extremes,
        } = s;
        // Every row at once where the protocol can (the rows read directly below get the
        // same numbers from it); the rows with attacks of their own are gathered after.
        share.clear();
        share.extend((0..n).map(|i| match &self.links_into {
            None if self.weight_sum[i] > 0.0 => d[i] / self.weight_sum[i],
            _ => 0.0,
        }));
        batch.resize(n, 0.0);
        let layer = Rows {
            a: self.a,
            own: x,
            pins: self.pin,
            leader: self.x0,
            v,
            share,
        };
        let batched = self.protocol.inputs_from_rows(layer, extremes, batch);
        for i in 0..n {
            let me = Follower::single(x[i], self.pin[i], self.x0);
            // Read the row directly when no link into `i` carries an attack of its own
            // (the protocol may offer that path; the same input, without gathering).
            let direct = match &self.links_into {
                None if self.weight_sum[i] > 0.0 => Some(d[i] / self.weight_sum[i]),
                Some(into) if into[i].is_empty() => Some(0.0),
                _ => None,
            };
            let fast = direct.and_then(|share| {
                if batched {
                    return Some(batch[i]);
                }
                let (cols, weights) = self.a.row_parts(i);
                let row = Row {
                    cols,
                    weights,
                    own: i,
                };
                self.protocol.input_from_row(me, row, v, share)
            });
            let mut ui = match fast {
                Some(ui) => ui,
                None => {
                    self.receive(t, i, v, d, memory.as_ref(), received);
                    self.protocol.input(me, received, keep)
                }
            };
            if self.weight_sum[i] == 0.0 {
                ui += d[i];
            }
            u[i] = ui;
        }
    }

    /// `dy = f(t, y)`; `v` as in [`SingleSystem::inputs`] (`None`: `x`).
    pub fn rhs(&self, t: f64, y: &[f64], v: Option<&[f64]>, dy: &mut [f64], s: &mut Scratch) {
        let n = self.n;
        let (x, extra) = y.split_at(n);
        self.inputs(t, x, v.unwrap_or(x), s);
        let (dx, dextra) = dy.split_at_mut(n);
        if self.dynamics.is_single_integrator() {
            dx.copy_from_slice(&s.u);
        } else {
            self.dynamics.apply(&s.u, x, extra, dx, dextra);
        }
    }

    /// Whether some follower uses a compromised value at `t`: one received on a link
    /// that carries a nonzero attack, kept by the protocol.
    pub fn trusts_compromised(&self, t: f64, x: &[f64], v: &[f64], s: &mut Scratch) -> bool {
        apply_with(self.attack, s.memory.as_ref(), t, x, &mut s.d);
        let Scratch {
            d,
            received,
            keep,
            memory,
            ..
        } = s;
        for i in 0..self.n {
            if d[i] == 0.0 && self.links_into.is_none() {
                continue;
            }
            self.receive(t, i, v, d, memory.as_ref(), received);
            keep.clear();
            keep.resize(received.len(), true);
            self.protocol.select(x[i], received, keep);
            if received
                .iter()
                .zip(keep.iter())
                .any(|(r, &k)| k && self.attacked(t, i, r.from as usize, d))
            {
                return true;
            }
        }
        false
    }
}
