//! The equations: the hybrid two-layer system `[system_event_triggered]` with held samples,
//!
//! ```text
//! x'   = A x + beta K zbar + B x0 + d(x, t)     (through the agent dynamics)
//! z'   = H z - beta G xbar + beta D x0
//! eta' = -eta + sigma1 ||x - xbar||^2,  nu' = -nu + sigma2 ||z - zbar||^2
//! ```
//!
//! with one `eta` and one `nu` per layer for the paper's layer-wide rules and one per agent
//! for a per-agent rule (`eta_i' = -eta_i + sigma1 (x_i - xbar_i)^2`). The state vector is
//! laid out by name ([`Layout`]): `[x (N), z (N), eta (1 or N), nu (1 or N), extra]`.
//! The held samples and the input terms they induce live in [`Held`]; the matrices are the
//! agent core's sparse rows ([`auxlayer_core::ConsensusLaw`]), so a per-agent sample
//! changes the held inputs in O(degree).
//!
//! `x'` is the aggregated form of the agent core's [`auxlayer_core::protocol::Auxiliary`]
//! protocol (every link used, plus the held term `beta (K zbar)_i`), for the whole layer
//! at once: the protocol seam's first implementation, computed here as products so that
//! the paper's numbers are those of the matrices.

use crate::attack::{apply_with, Attack, Memory};
use crate::dynamics::AgentDynamics;
use crate::linalg::norm2;
use crate::scenario::Scenario;
use crate::trigger::{EventRule, Layer, Measures, RuleKind};
use auxlayer_core::{ConsensusLaw, Csr};
use std::ops::Range;

/// Where each named part of the state vector lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// Agents per layer.
    pub n: usize,
    /// Internal variables per layer: 1 (layer-wide rule) or `n` (per-agent rule).
    pub internal: usize,
    /// Extra states of the agent dynamics (robots).
    pub extra: usize,
}

impl Layout {
    /// Physical states `x`.
    pub fn x(&self) -> Range<usize> {
        0..self.n
    }
    /// Auxiliary states `z`.
    pub fn z(&self) -> Range<usize> {
        self.n..2 * self.n
    }
    /// Internal variables of the physical side (`eta`).
    pub fn eta(&self) -> Range<usize> {
        2 * self.n..2 * self.n + self.internal
    }
    /// Internal variables of the auxiliary side (`nu`).
    pub fn nu(&self) -> Range<usize> {
        2 * self.n + self.internal..2 * self.n + 2 * self.internal
    }
    /// Extra states.
    pub fn extra(&self) -> Range<usize> {
        2 * self.n + 2 * self.internal..self.dim()
    }
    /// Dimension of the state vector.
    pub fn dim(&self) -> usize {
        2 * self.n + 2 * self.internal + self.extra
    }
    /// The states of `layer`.
    pub fn layer(&self, layer: Layer) -> Range<usize> {
        match layer {
            Layer::Physical => self.x(),
            Layer::Auxiliary => self.z(),
        }
    }
    /// The internal variables of `layer`'s side.
    pub fn internal_of(&self, layer: Layer) -> Range<usize> {
        match layer {
            Layer::Physical => self.eta(),
            Layer::Auxiliary => self.nu(),
        }
    }
}

/// The right-hand side of the hybrid system, borrowed from a [`Scenario`].
#[derive(Debug)]
pub struct System<'a> {
    layout: Layout,
    /// The consensus law (sparse rows of `A`, `H`, `K`, `G`).
    pub law: ConsensusLaw,
    /// `A + M` when the attack is affine, `d = M x + c` (folded into the system).
    a_folded: Csr,
    /// `c` of an affine attack.
    c_attack: Vec<f64>,
    affine_attack: bool,
    single_integrator: bool,
    /// `H` equals `A` (the mirror design) and the attack is not folded: one pass computes
    /// both layers' products.
    pair: bool,
    /// Whether `Work::u` is read after an evaluation (input limits are tracked).
    keep_u: bool,
    x0: f64,
    /// The attack.
    pub attack: &'a dyn Attack,
    /// What the attack remembers of the run (attacks that depend on the past; the
    /// simulator feeds it after each accepted step).
    pub memory: Option<Memory>,
    /// The event rule.
    pub trigger: &'a RuleKind,
    /// The agent dynamics.
    pub dynamics: &'a dyn AgentDynamics,
    continuous: bool,
}

/// Held samples and the constant input terms they induce.
///
/// With a transport delay the sender's last transmitted value (`sent_x`, `sent_z`, which
/// its rule compares with) and the receiver's last delivered value (`xbar`, `zbar`, which
/// enters the dynamics) differ until the message arrives.
#[derive(Debug, Clone)]
pub struct Held {
    /// Last physical sample delivered to the auxiliary layer.
    pub xbar: Vec<f64>,
    /// Last auxiliary sample delivered to the physical layer.
    pub zbar: Vec<f64>,
    /// Last physical sample sent.
    pub sent_x: Vec<f64>,
    /// Last auxiliary sample sent.
    pub sent_z: Vec<f64>,
    /// The physical input held by a sampled controller (zero-order hold), if any.
    pub u_hold: Option<Vec<f64>>,
    /// `beta K zbar + B x0`.
    cx: Vec<f64>,
    /// `-beta G xbar + beta D x0`.
    cz: Vec<f64>,
    /// Time of the last transmission of each layer (layer-wide rules).
    pub last: [f64; 2],
    /// Entries of held inputs changed by per-agent deliveries (work counter).
    pub updates: u64,
}

/// Scratch vectors for one right-hand-side evaluation; `u` holds the commanded input of
/// the last evaluation afterwards.
#[derive(Debug, Clone)]
pub struct Work {
    /// Commanded physical input of the last evaluation (not written when nothing reads
    /// it: single integrators without input limits on a large mirror design, whose
    /// derivative `x'` is that input).
    pub u: Vec<f64>,
    /// The attack of the last evaluation (only when it is not folded into the system).
    pub d: Vec<f64>,
    cx: Vec<f64>,
    cz: Vec<f64>,
    /// `x` and `z` interleaved, for the product with both (`Csr::mul_add_pair`).
    xz: Vec<[f64; 2]>,
}

impl<'a> System<'a> {
    /// The system of a validated scenario.
    pub fn new(sc: &'a Scenario) -> Self {
        let law = sc.law();
        let n = law.n();
        let affine = sc.attack.affine();
        let pair = affine.is_none() && law.h == law.a;
        let (a_folded, c_attack) = match &affine {
            Some((m, c)) => (law.a.add(m), c.clone()),
            None => (law.a.clone(), vec![0.0; n]),
        };
        System {
            layout: Layout {
                n,
                internal: if sc.trigger.is_per_agent() { n } else { 1 },
                extra: sc.dynamics.extra_dim(),
            },
            law,
            a_folded,
            c_attack,
            affine_attack: affine.is_some(),
            pair,
            keep_u: (0..n).any(|i| sc.dynamics.input_limit(i).is_some()),
            single_integrator: sc.dynamics.is_single_integrator(),
            x0: sc.leader,
            attack: sc.attack.as_ref(),
            memory: sc.attack.memory(),
            trigger: &sc.trigger,
            dynamics: sc.dynamics.as_ref(),
            continuous: sc.trigger.is_continuous(),
        }
    }

    /// `d(x, t)` with the run's memory (see [`System::memory`]).
    #[inline]
    pub fn attack_into(&self, t: f64, x: &[f64], d: &mut [f64]) {
        apply_with(self.attack, self.memory.as_ref(), t, x, d);
    }

    /// Where the parts of the state vector live.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Number of agents per layer.
    pub fn agents(&self) -> usize {
        self.layout.n
    }

    /// Dimension of the state vector.
    pub fn dim(&self) -> usize {
        self.layout.dim()
    }

    /// Whether the physical right-hand side is `x' = F x + f` with constant `F` (an affine
    /// attack folded into the system, single integrators, no held controller input).
    pub fn is_affine(&self, held: &Held) -> bool {
        self.affine_attack && self.single_integrator && !self.continuous && held.u_hold.is_none()
    }

    /// `F` of the affine physical right-hand side (see [`System::is_affine`]).
    pub fn folded(&self) -> &Csr {
        &self.a_folded
    }

    /// `(f, h)` of the affine right-hand side `x' = F x + f`, `z' = H z + h` for the
    /// current held samples (see [`System::is_affine`]): `f = beta K zbar + B x0 + c`,
    /// `h = -beta G xbar + beta D x0`.
    pub fn affine_inputs(&self, held: &Held) -> (Vec<f64>, Vec<f64>) {
        let f = held
            .cx
            .iter()
            .zip(&self.c_attack)
            .map(|(c, a)| c + a)
            .collect();
        (f, held.cz.clone())
    }

    /// Scratch space for [`System::rhs`].
    pub fn work(&self) -> Work {
        let n = self.layout.n;
        Work {
            u: vec![0.0; n],
            d: vec![0.0; n],
            xz: Vec::new(),
            cx: vec![0.0; n],
            cz: vec![0.0; n],
        }
    }

    /// The initial state vector; `eta0`, `nu0` are each agent's (or the layer's) initial
    /// internal variables.
    pub fn initial_state(&self, x: &[f64], z: &[f64], eta0: f64, nu0: f64) -> Vec<f64> {
        let l = self.layout;
        let mut y = Vec::with_capacity(l.dim());
        y.extend_from_slice(x);
        y.extend_from_slice(z);
        y.extend(std::iter::repeat_n(eta0, l.internal));
        y.extend(std::iter::repeat_n(nu0, l.internal));
        y.extend(self.dynamics.initial_extra(x));
        y
    }

    /// Held samples after the initial transmission of both layers at `t = 0`.
    pub fn initial_held(&self, y: &[f64]) -> Held {
        let l = self.layout;
        let n = l.n;
        let mut held = Held {
            xbar: y[l.x()].to_vec(),
            zbar: y[l.z()].to_vec(),
            sent_x: y[l.x()].to_vec(),
            sent_z: y[l.z()].to_vec(),
            u_hold: None,
            cx: vec![0.0; n],
            cz: vec![0.0; n],
            last: [0.0; 2],
            updates: 0,
        };
        self.law.held_physical(&held.zbar, &mut held.cx);
        self.law.held_auxiliary(&held.xbar, &mut held.cz);
        held
    }

    /// The sender of `layer` records what it sent: the whole layer (`agent = None`) or
    /// one agent's component.
    pub fn send(&self, layer: Layer, agent: Option<usize>, t: f64, y: &[f64], held: &mut Held) {
        let range = self.layout.layer(layer);
        let sent = match layer {
            Layer::Physical => &mut held.sent_x,
            Layer::Auxiliary => &mut held.sent_z,
        };
        match agent {
            None => sent.copy_from_slice(&y[range]),
            Some(i) => sent[i] = y[range.start + i],
        }
        held.last[layer.index()] = t;
    }

    /// A whole-layer sample of `layer` reaches its receivers, who hold it from now on.
    pub fn deliver(&self, layer: Layer, value: &[f64], held: &mut Held) {
        match layer {
            Layer::Physical => {
                held.xbar.copy_from_slice(value);
                self.law.held_auxiliary(&held.xbar, &mut held.cz);
            }
            Layer::Auxiliary => {
                held.zbar.copy_from_slice(value);
                self.law.held_physical(&held.zbar, &mut held.cx);
            }
        }
    }

    /// Agent `i`'s sample of `layer` reaches its receivers: O(degree of i).
    pub fn deliver_agent(&self, layer: Layer, i: usize, value: f64, held: &mut Held) {
        let touched = match layer {
            Layer::Physical => {
                let old = std::mem::replace(&mut held.xbar[i], value);
                self.law.update_held_auxiliary(i, old, value, &mut held.cz)
            }
            Layer::Auxiliary => {
                let old = std::mem::replace(&mut held.zbar[i], value);
                self.law.update_held_physical(i, old, value, &mut held.cx)
            }
        };
        held.updates += touched as u64;
    }

    /// The consensus law's input `u = A x + beta K zbar + B x0 + d(x, t)` for a measured `x`
    /// (what a sampled controller computes and holds); `z` is the auxiliary layer's current
    /// state, used in place of `zbar` under continuous coupling.
    pub fn commanded_input(
        &self,
        t: f64,
        x: &[f64],
        z: &[f64],
        held: &Held,
        w: &mut Work,
    ) -> Vec<f64> {
        let mut u = vec![0.0; self.layout.n];
        if self.continuous {
            self.law.held_physical(z, &mut u);
        } else {
            u.copy_from_slice(&held.cx);
        }
        self.attack_into(t, x, &mut w.d);
        for (ui, di) in u.iter_mut().zip(&w.d) {
            *ui += di;
        }
        self.law.a.mul_add(1.0, x, &mut u);
        u
    }

    /// Whether [`System::products`] and one pass over the agents give the derivative:
    /// a per-agent rule (one `eta_i`, `nu_i` per agent, at least two agents), single
    /// integrators on a mirror design (`H = A`) without an attack, no input limits
    /// (nothing reads the commanded input), no controller input held.
    pub fn products_then_agents(&self, held: &Held) -> bool {
        let l = self.layout;
        self.pair
            && self.single_integrator
            && !self.keep_u
            && self.attack.is_zero()
            && !self.continuous
            && l.n > 1
            && l.internal == l.n
            && l.extra == 0
            && held.u_hold.is_none()
    }

    /// The `x'` and `z'` parts of the derivative under [`System::products_then_agents`]:
    /// the held inputs plus `A x` and `A z`, the numbers [`System::rhs`] writes there;
    /// the internal rates are left to the caller.
    #[inline]
    pub fn products(&self, y: &[f64], held: &Held, dy: &mut [f64], w: &mut Work) {
        let n = self.layout.n;
        let (dx, drest) = dy.split_at_mut(n);
        self.law.a.mul_pair_onto(
            &y[..n],
            &y[n..2 * n],
            &mut w.xz,
            &held.cx,
            &held.cz,
            dx,
            &mut drest[..n],
        );
    }

    /// Evaluates `dy = f(t, y)` with the held samples.
    #[inline]
    pub fn rhs(&self, t: f64, y: &[f64], held: &Held, dy: &mut [f64], w: &mut Work) {
        self.rhs_for::<RuleKind>(self.trigger, t, y, held, dy, w)
    }

    /// [`System::rhs`] with the rule `trig` (the system's own, possibly as its concrete
    /// type so that it inlines). Small systems get a copy of the body compiled for their
    /// size (loops unrolled).
    #[inline]
    pub fn rhs_for<T: EventRule + ?Sized>(
        &self,
        trig: &T,
        t: f64,
        y: &[f64],
        held: &Held,
        dy: &mut [f64],
        w: &mut Work,
    ) {
        if self.layout.internal > 1 {
            return self.rhs_with::<0, T>(trig, t, y, held, dy, w);
        }
        match self.layout.n {
            1 => self.rhs_with::<1, T>(trig, t, y, held, dy, w),
            2 => self.rhs_with::<2, T>(trig, t, y, held, dy, w),
            3 => self.rhs_with::<3, T>(trig, t, y, held, dy, w),
            4 => self.rhs_with::<4, T>(trig, t, y, held, dy, w),
            5 => self.rhs_with::<5, T>(trig, t, y, held, dy, w),
            6 => self.rhs_with::<6, T>(trig, t, y, held, dy, w),
            7 => self.rhs_with::<7, T>(trig, t, y, held, dy, w),
            8 => self.rhs_with::<8, T>(trig, t, y, held, dy, w),
            _ => self.rhs_with::<0, T>(trig, t, y, held, dy, w),
        }
    }

    /// [`System::rhs`] for a size `N` known at compile time (`0`: any) and the rule
    /// `trig`.
    #[inline(always)]
    pub fn rhs_with<const N: usize, T: EventRule + ?Sized>(
        &self,
        trig: &T,
        t: f64,
        y: &[f64],
        held: &Held,
        dy: &mut [f64],
        w: &mut Work,
    ) {
        let n = if N == 0 { self.layout.n } else { N };
        let m = self.layout.internal;
        let (x, rest) = y.split_at(n);
        let (z, rest) = rest.split_at(n);
        let (eta, rest) = rest.split_at(m);
        let (nu, extra) = rest.split_at(m);
        let (dx, drest) = dy.split_at_mut(n);
        let (dz, drest) = drest.split_at_mut(n);
        let (deta, drest) = drest.split_at_mut(m);
        let (dnu, dextra) = drest.split_at_mut(m);
        let (cx, cz) = if self.continuous {
            self.law.held_physical(z, &mut w.cx);
            self.law.held_auxiliary(x, &mut w.cz);
            (&w.cx[..n], &w.cz[..n])
        } else {
            (&held.cx[..n], &held.cz[..n])
        };
        // Every vector cut to `n` here: for a size known at compile time the loops and
        // copies below are then unrolled, without bounds checks or calls to `memcpy`.
        let c_attack = &self.c_attack[..if self.affine_attack { n } else { 0 }];
        let mut u_in_dx = false;
        let mut u_from_dx = false;
        match &held.u_hold {
            Some(u) => w.u.copy_from_slice(u),
            None if self.affine_attack && self.single_integrator => {
                // `u = x'`: computed in the derivative; `u` (which only the observers
                // read) is copied from it at the end, once those stores are done, so
                // that nothing reads them back while they are still in flight.
                for ((d, c), ca) in dx.iter_mut().zip(cx).zip(c_attack) {
                    *d = c + ca;
                }
                self.a_folded.mul_add_sized::<N>(1.0, x, dx);
                u_in_dx = true;
                u_from_dx = true;
            }
            None if self.affine_attack => {
                let u = &mut w.u[..n];
                for ((u, c), ca) in u.iter_mut().zip(cx).zip(c_attack) {
                    *u = c + ca;
                }
                self.a_folded.mul_add_sized::<N>(1.0, x, u);
            }
            None if N == 0
                && self.pair
                && self.single_integrator
                && !self.keep_u
                && self.attack.is_zero() =>
            {
                // Both layers' products in one pass over A = H (large mirror designs),
                // written onto the held inputs straight into the derivative (`u = x'`
                // for single integrators, and nothing reads `u` without input limits).
                self.law.a.mul_pair_onto(x, z, &mut w.xz, cx, cz, dx, dz);
                u_in_dx = true;
            }
            None if N == 0 && self.pair && held.u_hold.is_none() => {
                // Both layers' products in one pass over A = H (large mirror designs).
                if self.attack.is_zero() {
                    w.u.copy_from_slice(cx);
                } else {
                    self.attack_into(t, x, &mut w.d);
                    for ((u, c), d) in w.u.iter_mut().zip(cx).zip(&w.d) {
                        *u = c + d;
                    }
                }
                dz.copy_from_slice(cz);
                self.law.a.mul_add_pair(x, z, &mut w.xz, &mut w.u, dz);
            }
            None => {
                self.attack_into(t, x, &mut w.d);
                for ((u, c), d) in w.u.iter_mut().zip(cx).zip(&w.d) {
                    *u = c + d;
                }
                self.law.a.mul_add_sized::<N>(1.0, x, &mut w.u);
            }
        }
        if u_in_dx {
        } else if self.single_integrator {
            dx.copy_from_slice(&w.u[..n]);
        } else {
            self.dynamics.apply(&w.u, x, extra, dx, dextra);
        }
        if !(N == 0 && self.pair && held.u_hold.is_none() && !self.affine_attack) {
            dz.copy_from_slice(cz);
            self.law.h.mul_add_sized::<N>(1.0, z, dz);
        }
        if self.continuous {
            for (d, v) in deta.iter_mut().zip(eta) {
                *d = -v;
            }
            for (d, v) in dnu.iter_mut().zip(nu) {
                *d = -v;
            }
        } else if m == 1 {
            let ex2 = dist2_sized::<N>(x, &held.sent_x);
            let ez2 = dist2_sized::<N>(z, &held.sent_z);
            let r = trig.internal_rates(ex2, ez2, eta[0], nu[0]);
            deta[0] = r[0];
            dnu[0] = r[1];
        } else {
            let own = x
                .iter()
                .zip(&held.sent_x[..n])
                .zip(z.iter().zip(&held.sent_z[..n]));
            let internal = eta.iter().zip(nu).zip(deta.iter_mut().zip(dnu.iter_mut()));
            for (((xi, sx), (zi, sz)), ((e, v), (de, dv))) in own.zip(internal) {
                let (ex, ez) = (xi - sx, zi - sz);
                let r = trig.internal_rates(ex * ex, ez * ez, *e, *v);
                *de = r[0];
                *dv = r[1];
            }
        }
        if u_from_dx {
            w.u[..n].copy_from_slice(dx);
        }
    }

    /// What the rule `trig` sees of the whole layers in the state `y` at time `t`.
    #[inline]
    pub fn measures<T: EventRule + ?Sized>(
        &self,
        trig: &T,
        t: f64,
        y: &[f64],
        held: &Held,
    ) -> Measures {
        self.measures_sized::<0, T>(trig, t, y, held)
    }

    /// [`System::measures`] for a size `N` known at compile time (`0`: any).
    #[inline(always)]
    pub fn measures_sized<const N: usize, T: EventRule + ?Sized>(
        &self,
        trig: &T,
        t: f64,
        y: &[f64],
        held: &Held,
    ) -> Measures {
        let dist2 = |a: &[f64], b: &[f64]| {
            if N == 0 {
                dist2_small(a, b)
            } else {
                dist2_sized::<N>(a, b)
            }
        };
        let l = self.layout;
        let (x, z) = (&y[l.x()], &y[l.z()]);
        let (xt2, z2) = if trig.needs_levels() {
            (
                x.iter().map(|v| (v - self.x0) * (v - self.x0)).sum(),
                norm2(z),
            )
        } else {
            (0.0, 0.0)
        };
        Measures {
            t,
            ex2: dist2(x, &held.sent_x),
            ez2: dist2(z, &held.sent_z),
            xt2,
            z2,
            eta: y[l.eta().start],
            nu: y[l.nu().start],
            last: held.last,
        }
    }

    /// What every agent sees in the state `y` at time `t` (per-agent rules), for a pass
    /// over all agents.
    #[inline(always)]
    pub fn agent_view<'y>(&self, t: f64, y: &'y [f64], held: &'y Held) -> AgentView<'y> {
        let l = self.layout;
        let n = l.n;
        AgentView {
            t,
            x: &y[l.x()],
            z: &y[l.z()],
            eta: &y[l.eta().start..l.eta().start + n],
            nu: &y[l.nu().start..l.nu().start + n],
            sent_x: &held.sent_x[..n],
            sent_z: &held.sent_z[..n],
        }
    }

    /// What agent `i` sees (per-agent rules): its own sampling errors and internal
    /// variables; `last` holds the times of its own last sends.
    #[inline(always)]
    pub fn agent_measures(
        &self,
        i: usize,
        t: f64,
        y: &[f64],
        held: &Held,
        last: [f64; 2],
    ) -> Measures {
        let l = self.layout;
        let ex = y[i] - held.sent_x[i];
        let ez = y[l.n + i] - held.sent_z[i];
        Measures {
            t,
            ex2: ex * ex,
            ez2: ez * ez,
            xt2: 0.0,
            z2: 0.0,
            eta: y[l.eta().start + i],
            nu: y[l.nu().start + i],
            last,
        }
    }
}

/// The slices of a state that the agents' own conditions read (see
/// [`System::agent_view`]), all of length N.
#[derive(Debug, Clone, Copy)]
pub struct AgentView<'y> {
    t: f64,
    x: &'y [f64],
    z: &'y [f64],
    eta: &'y [f64],
    nu: &'y [f64],
    sent_x: &'y [f64],
    sent_z: &'y [f64],
}

impl AgentView<'_> {
    /// What agent `i` sees (as [`System::agent_measures`]).
    #[inline(always)]
    pub fn measures(&self, i: usize, last: [f64; 2]) -> Measures {
        let ex = self.x[i] - self.sent_x[i];
        let ez = self.z[i] - self.sent_z[i];
        Measures {
            t: self.t,
            ex2: ex * ex,
            ez2: ez * ez,
            xt2: 0.0,
            z2: 0.0,
            eta: self.eta[i],
            nu: self.nu[i],
            last,
        }
    }
}

/// Squared Euclidean distance for a length known at compile time (`N = 0`: any length).
#[inline(always)]
pub fn dist2_sized<const N: usize>(a: &[f64], b: &[f64]) -> f64 {
    if N == 0 {
        return a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    }
    let a: &[f64; N] = a[..N].try_into().expect("length checked");
    let b: &[f64; N] = b[..N].try_into().expect("length checked");
    let mut s = 0.0;
    for i in 0..N {
        s += (a[i] - b[i]) * (a[i] - b[i]);
    }
    s
}

/// Squared Euclidean distance with an unrolled loop for lengths up to 8.
#[inline]
pub fn dist2_small(a: &[f64], b: &[f64]) -> f64 {
    match a.len() {
        1 => dist2_sized::<1>(a, b),
        2 => dist2_sized::<2>(a, b),
        3 => dist2_sized::<3>(a, b),
        4 => dist2_sized::<4>(a, b),
        5 => dist2_sized::<5>(a, b),
        6 => dist2_sized::<6>(a, b),
        7 => dist2_sized::<7>(a, b),
        8 => dist2_sized::<8>(a, b),
        _ => dist2_sized::<0>(a, b),
    }
}
