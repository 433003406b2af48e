//! False-data-injection attacks. An attack is a function of time and the physical state:
//! `d(x, t)`, the aggregate effect on each agent of the values injected on its incoming
//! links. The networked runtime evaluates the same functions. The attacks given per link
//! whose value may depend on the past (`replay`, `dos`, `byzantine`, `ramp`) are in
//! [`link`]: they also say what each link carries ([`Attack::received`]), and those that
//! remember read a [`Memory`] the simulator feeds.

pub mod link;

pub use link::{Byzantine, Dos, Memory, Ramp, Recall, Replay, Step};

use crate::rng::hash_uniform;
use auxlayer_core::Csr;

/// An attack signal `d(x, t)`.
pub trait Attack: Send + Sync + std::fmt::Debug {
    /// Writes `d(x, t)` into `d` (length N).
    fn apply(&self, t: f64, x: &[f64], d: &mut [f64]);
    /// The first time strictly after `t` where `d` jumps in time (the integrator stops
    /// there); `None` for attacks continuous in time.
    fn next_breakpoint(&self, _t: f64) -> Option<f64> {
        None
    }
    /// Name as written in scenario files.
    fn name(&self) -> &'static str;
    /// The injections per directed link, when the attack is given per link (protocols
    /// that look at each link then see them as given instead of an even share of `d_i`).
    fn per_link(&self) -> Option<&[LinkInjection]> {
        None
    }
    /// `Some((M, c))` when `d(x, t) = M x + c` for all `t` (the simulator then folds the
    /// attack into the system matrix); `None` otherwise.
    fn affine(&self) -> Option<(Csr, Vec<f64>)> {
        None
    }
    /// Whether `d = 0` always (the simulator then skips it).
    fn is_zero(&self) -> bool {
        false
    }
    /// The attacked directed links `(from, to)`, 0-based, when the attack is given per
    /// link: link `k` of the list carries [`Attack::received`]`(t, k, ..)`, the others
    /// what their sender sends.
    fn link_ends(&self) -> Option<Vec<(usize, usize)>> {
        None
    }
    /// What the receiver gets on link `k` of [`Attack::link_ends`] at `t` when its sender
    /// sends `sent`.
    fn received(&self, _t: f64, _k: usize, sent: f64, _memory: Option<&Memory>) -> f64 {
        sent
    }
    /// Whether link `k` of [`Attack::link_ends`] carries an altered value at `t`.
    fn link_active(&self, _t: f64, _k: usize) -> bool {
        false
    }
    /// The compromised agents, 0-based (left out of every tracking error; they never
    /// broadcast under an event-triggered protocol: the attacker sends for them).
    fn compromised(&self) -> &[usize] {
        &[]
    }
    /// Whether link `k` of [`Attack::link_ends`] delivers anything at `t` (`dos`: not
    /// during a window; the receiver then holds the last value it got). A networked
    /// attacker drops what the link carries while this is `false`.
    fn delivers(&self, _t: f64, _k: usize) -> bool {
        true
    }
    /// For an attack that replays recorded values (`replay`): the recorded window
    /// `[from, to)`. A networked attacker records what the links carry during it.
    fn recorded_window(&self) -> Option<(f64, f64)> {
        None
    }
    /// For `replay`: the time in the recorded window whose values are replayed at `t`,
    /// `None` before the replay starts.
    fn replayed_time(&self, _t: f64) -> Option<f64> {
        None
    }
    /// A fresh memory for one run, for an attack whose value depends on the past.
    fn memory(&self) -> Option<Memory> {
        None
    }
    /// Takes what the attack remembers of an accepted step of the senders' values.
    fn observe(&self, _memory: &mut Memory, _step: &Step) {}
    /// `d(x, t)` given the run's memory.
    fn apply_remembered(&self, t: f64, x: &[f64], _memory: &Memory, d: &mut [f64]) {
        self.apply(t, x, d);
    }
}

/// `d(x, t)` from the run's memory when there is one.
pub fn apply_with(attack: &dyn Attack, memory: Option<&Memory>, t: f64, x: &[f64], d: &mut [f64]) {
    match memory {
        Some(m) => attack.apply_remembered(t, x, m, d),
        None => attack.apply(t, x, d),
    }
}

/// No attack: `d = 0`.
#[derive(Debug, Clone, Default)]
pub struct NoAttack;

impl Attack for NoAttack {
    fn apply(&self, _t: f64, _x: &[f64], d: &mut [f64]) {
        d.fill(0.0);
    }
    fn name(&self) -> &'static str {
        "none"
    }
    fn is_zero(&self) -> bool {
        true
    }
}

/// The paper's attack: `d = -A x + 1 x_ad - x - B x0`, which cancels the consensus law so
/// that `x_i' = x_ad - x_i` without the auxiliary layer.
#[derive(Debug, Clone)]
pub struct Offset {
    /// `-A = L_x + B`.
    minus_a: Csr,
    b: Vec<f64>,
    x0: f64,
    /// The attacker's target `x_ad`.
    pub target: f64,
}

impl Offset {
    /// The offset attack for the system matrix `A`, pinning `b`, leader `x0` and target.
    pub fn new(a: &Csr, b: &[f64], x0: f64, target: f64) -> Self {
        Offset {
            minus_a: a.scaled(-1.0),
            b: b.to_vec(),
            x0,
            target,
        }
    }
}

impl Attack for Offset {
    fn apply(&self, _t: f64, x: &[f64], d: &mut [f64]) {
        debug_assert!(x.len() >= d.len() && self.b.len() == d.len());
        for ((d, x), b) in d.iter_mut().zip(x).zip(&self.b) {
            *d = self.target - x - b * self.x0;
        }
        self.minus_a.mul_add(1.0, x, d);
    }
    fn name(&self) -> &'static str {
        "offset"
    }
    fn affine(&self) -> Option<(Csr, Vec<f64>)> {
        let n = self.b.len();
        let m = self.minus_a.add(&Csr::diagonal(&vec![-1.0; n]));
        let c = self.b.iter().map(|bi| self.target - bi * self.x0).collect();
        Some((m, c))
    }
}

/// A constant vector `d`.
#[derive(Debug, Clone)]
pub struct Constant {
    /// The injected vector.
    pub d: Vec<f64>,
}

impl Attack for Constant {
    fn apply(&self, _t: f64, _x: &[f64], d: &mut [f64]) {
        d.copy_from_slice(&self.d);
    }
    fn name(&self) -> &'static str {
        "constant"
    }
    fn affine(&self) -> Option<(Csr, Vec<f64>)> {
        let n = self.d.len();
        Some((Csr::from_triplets(n, &[]), self.d.clone()))
    }
}

/// `d_i = amplitude_i sin(frequency_i t + phase_i)` (frequency in rad/s).
#[derive(Debug, Clone)]
pub struct Sinusoid {
    /// Per-agent amplitude.
    pub amplitude: Vec<f64>,
    /// Per-agent angular frequency, rad/s.
    pub frequency: Vec<f64>,
    /// Per-agent phase, rad.
    pub phase: Vec<f64>,
}

impl Attack for Sinusoid {
    fn apply(&self, t: f64, _x: &[f64], d: &mut [f64]) {
        for (i, di) in d.iter_mut().enumerate() {
            *di = self.amplitude[i] * (self.frequency[i] * t + self.phase[i]).sin();
        }
    }
    fn name(&self) -> &'static str {
        "sinusoid"
    }
}

/// A value injected on one directed link `from -> to` (0-based):
/// `d_ij(t) = bias + amplitude sin(frequency t + phase)`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkInjection {
    /// Sender j.
    pub from: usize,
    /// Receiver i.
    pub to: usize,
    /// Constant part.
    pub bias: f64,
    /// Sinusoid amplitude.
    pub amplitude: f64,
    /// Sinusoid angular frequency, rad/s.
    pub frequency: f64,
    /// Sinusoid phase, rad.
    pub phase: f64,
}

impl LinkInjection {
    /// `d_ij(t)`.
    pub fn at(&self, t: f64) -> f64 {
        self.bias + self.amplitude * (self.frequency * t + self.phase).sin()
    }
}

/// Attacks on individual directed links, aggregated as `d_i = sum_j a_ij d_ij` (unit weights).
#[derive(Debug, Clone)]
pub struct Links {
    /// The attacked links (each a physical edge, validated).
    pub links: Vec<LinkInjection>,
}

impl Attack for Links {
    fn apply(&self, t: f64, _x: &[f64], d: &mut [f64]) {
        d.fill(0.0);
        for l in &self.links {
            d[l.to] += l.bias + l.amplitude * (l.frequency * t + l.phase).sin();
        }
    }
    fn name(&self) -> &'static str {
        "links"
    }
    fn per_link(&self) -> Option<&[LinkInjection]> {
        Some(&self.links)
    }
    fn link_ends(&self) -> Option<Vec<(usize, usize)>> {
        Some(self.links.iter().map(|l| (l.from, l.to)).collect())
    }
    fn received(&self, t: f64, k: usize, sent: f64, _memory: Option<&Memory>) -> f64 {
        sent + self.links[k].at(t)
    }
    fn link_active(&self, t: f64, k: usize) -> bool {
        self.links[k].at(t) != 0.0
    }
}

/// A seeded random signal, constant on intervals `[k T, (k+1) T)`, with `||d|| <= bound`.
/// It is a pure function of time: the value on interval k is a hash of `(seed, k)`.
#[derive(Debug, Clone)]
pub struct BoundedRandom {
    /// Bound on `||d||`.
    pub bound: f64,
    /// Switching period T, seconds.
    pub period: f64,
    /// Seed.
    pub seed: u64,
}

impl Attack for BoundedRandom {
    fn apply(&self, t: f64, _x: &[f64], d: &mut [f64]) {
        let k = (t / self.period).floor().max(0.0) as u64;
        let mut norm2 = 0.0;
        for (i, di) in d.iter_mut().enumerate() {
            *di = 2.0 * hash_uniform(self.seed, k, i as u64 + 1) - 1.0;
            norm2 += *di * *di;
        }
        let radius = self.bound * hash_uniform(self.seed, k, 0);
        let scale = if norm2 > 0.0 {
            radius / norm2.sqrt()
        } else {
            0.0
        };
        d.iter_mut().for_each(|di| *di *= scale);
    }
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        let k = (t / self.period).floor() + 1.0;
        let mut next = k * self.period;
        if next <= t {
            next += self.period;
        }
        Some(next)
    }
    fn name(&self) -> &'static str {
        "bounded-random"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::pinned_system_matrix;
    use crate::graph::Graph;
    use nalgebra::DVector;

    #[test]
    fn offset_cancels_the_consensus_law() {
        let g = Graph::from_edges(5, &[[1, 2], [1, 3], [1, 5], [2, 3], [3, 4]], "e").unwrap();
        let b = [1., 0., 0., 0., 0.];
        let a = pinned_system_matrix(&g.laplacian(), &DVector::from_row_slice(&b));
        let x0 = 7.33861;
        let att = Offset::new(&crate::linalg::csr(&a), &b, x0, -5.0);
        let x = [1.0, -2.0, 3.5, 0.0, 9.0];
        let mut d = [0.0; 5];
        att.apply(0.0, &x, &mut d);
        let xv = DVector::from_row_slice(&x);
        let dx = &a * &xv + DVector::from_row_slice(&b) * x0 + DVector::from_row_slice(&d);
        for i in 0..5 {
            assert!((dx[i] - (-5.0 - x[i])).abs() < 1e-12);
        }
    }

    #[test]
    fn bounded_random_respects_bound_and_is_piecewise_constant() {
        let att = BoundedRandom {
            bound: 2.0,
            period: 0.5,
            seed: 11,
        };
        let mut d = [0.0; 4];
        let mut e = [0.0; 4];
        for k in 0..200 {
            let t = k as f64 * 0.05;
            att.apply(t, &[0.0; 4], &mut d);
            assert!(d.iter().map(|v| v * v).sum::<f64>().sqrt() <= 2.0 + 1e-12);
        }
        att.apply(0.51, &[0.0; 4], &mut d);
        att.apply(0.99, &[0.0; 4], &mut e);
        assert_eq!(d, e);
        assert_eq!(att.next_breakpoint(0.51), Some(1.0));
        assert_eq!(att.next_breakpoint(1.0), Some(1.5));
    }

    #[test]
    fn links_aggregate_at_the_receiver() {
        let att = Links {
            links: vec![
                LinkInjection {
                    from: 0,
                    to: 1,
                    bias: 0.5,
                    amplitude: 0.0,
                    frequency: 0.0,
                    phase: 0.0,
                },
                LinkInjection {
                    from: 2,
                    to: 1,
                    bias: 0.25,
                    amplitude: 1.0,
                    frequency: 1.0,
                    phase: 0.0,
                },
            ],
        };
        let mut d = [0.0; 3];
        att.apply(std::f64::consts::FRAC_PI_2, &[0.0; 3], &mut d);
        assert_eq!(d, [0.0, 1.75, 0.0]);
    }
}
