//! The hybrid two-layer system [system_event_triggered] with held samples:
//!
//! ```text
//! x'   = A x + beta K zbar + B x0 + d(x, t)     (through the agent dynamics)
//! z'   = H z - beta G xbar + beta D x0
//! eta' = -eta + sigma1 ||x - xbar||^2,  nu' = -nu + sigma2 ||z - zbar||^2   (dynamic trigger)
//! ```
//!
//! The state vector is `y = [x (N), z (N), eta, nu, extra...]`. The held samples and the
//! constant parts of the right-hand side they induce live in [`Held`], changed only by
//! [`System::transmit`].

use crate::attack::Attack;
use crate::dynamics::AgentDynamics;
use crate::linalg::{dist2_sized, dist2_small, norm2, Dense};
use crate::scenario::Scenario;
use crate::trigger::{EventRule, Layer, Measures, RuleKind};

/// `(F, f, H, h)` of an affine right-hand side `x' = F x + f`, `z' = H z + h`
/// (row-major matrices).
pub type AffineParts<'s> = (&'s [f64], Vec<f64>, &'s [f64], Vec<f64>);

/// The right-hand side of the hybrid system, borrowed from a [`Scenario`].
#[derive(Debug)]
pub struct System<'a> {
    n: usize,
    a: Dense,
    /// `A + M` when the attack is affine, `d = M x + c` (folded into the system).
    a_folded: Dense,
    /// `c` of an affine attack.
    c_attack: Vec<f64>,
    affine_attack: bool,
    single_integrator: bool,
    h: Dense,
    k: Dense,
    g: Dense,
    b: Vec<f64>,
    dvec: Vec<f64>,
    beta: f64,
    x0: f64,
    /// The attack.
    pub attack: &'a dyn Attack,
    /// The event rule.
    pub trigger: &'a RuleKind,
    /// The agent dynamics.
    pub dynamics: &'a dyn AgentDynamics,
    continuous: bool,
}

/// Held samples and the constant input terms they induce.
///
/// With a transport delay the sender's last transmitted value (`sent_x`, `sent_z`, which
/// its trigger compares with) and the receiver's last delivered value (`xbar`, `zbar`,
/// which enters the dynamics) differ until the message arrives.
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
    /// Time of the last transmission of each layer.
    pub last: [f64; 2],
}

/// Scratch vectors for one right-hand-side evaluation; `u` holds the commanded input of
/// the last evaluation afterwards.
#[derive(Debug, Clone)]
pub struct Work {
    /// Commanded physical input of the last evaluation.
    pub u: Vec<f64>,
    /// The attack of the last evaluation (only when it is not folded into the system).
    pub d: Vec<f64>,
    cx: Vec<f64>,
    cz: Vec<f64>,
}

impl<'a> System<'a> {
    /// The system of a validated scenario.
    pub fn new(sc: &'a Scenario) -> Self {
        let d = &sc.design;
        let affine = sc.attack.affine();
        let (a_folded, c_attack) = match &affine {
            Some((m, c)) => (
                Dense::from_csr(&crate::linalg::csr(&d.a).add(m)),
                c.clone(),
            ),
            None => (Dense::from_matrix(&d.a), vec![0.0; d.len()]),
        };
        System {
            n: d.len(),
            a: Dense::from_matrix(&d.a),
            a_folded,
            c_attack,
            affine_attack: affine.is_some(),
            single_integrator: sc.dynamics.is_single_integrator(),
            h: Dense::from_matrix(&d.h),
            k: Dense::from_matrix(&d.k),
            g: Dense::from_matrix(&d.g),
            b: d.b.iter().copied().collect(),
            dvec: d.d.iter().copied().collect(),
            beta: sc.beta,
            x0: sc.leader,
            attack: sc.attack.as_ref(),
            trigger: &sc.trigger,
            dynamics: sc.dynamics.as_ref(),
            continuous: sc.trigger.is_continuous(),
        }
    }

    /// The right-hand side as `x' = F x + f`, `z' = H z + h` (row-major `F`, `H`) for the
    /// current held samples, when it is affine in this way: an affine attack folded into
    /// the system, single integrators, event-triggered links. `None` otherwise.
    pub fn affine_parts(&self, held: &Held) -> Option<AffineParts<'_>> {
        if !(self.affine_attack && self.single_integrator && !self.continuous)
            || held.u_hold.is_some()
        {
            return None;
        }
        let f = held
            .cx
            .iter()
            .zip(&self.c_attack)
            .map(|(c, a)| c + a)
            .collect();
        Some((
            self.a_folded.row_major(),
            f,
            self.h.row_major(),
            held.cz.clone(),
        ))
    }

    /// Number of agents per layer.
    pub fn agents(&self) -> usize {
        self.n
    }

    /// Dimension of the state vector.
    pub fn dim(&self) -> usize {
        2 * self.n + 2 + self.dynamics.extra_dim()
    }

    /// Scratch space for [`System::rhs`].
    pub fn work(&self) -> Work {
        Work {
            u: vec![0.0; self.n],
            d: vec![0.0; self.n],
            cx: vec![0.0; self.n],
            cz: vec![0.0; self.n],
        }
    }

    /// The initial state vector.
    pub fn initial_state(&self, x: &[f64], z: &[f64], eta0: f64, nu0: f64) -> Vec<f64> {
        let mut y = Vec::with_capacity(self.dim());
        y.extend_from_slice(x);
        y.extend_from_slice(z);
        y.push(eta0);
        y.push(nu0);
        y.extend(self.dynamics.initial_extra(x));
        y
    }

    /// Held samples after the initial transmission of both layers at `t = 0`.
    pub fn initial_held(&self, y: &[f64]) -> Held {
        let mut held = Held {
            xbar: y[..self.n].to_vec(),
            zbar: y[self.n..2 * self.n].to_vec(),
            sent_x: y[..self.n].to_vec(),
            sent_z: y[self.n..2 * self.n].to_vec(),
            u_hold: None,
            cx: vec![0.0; self.n],
            cz: vec![0.0; self.n],
            last: [0.0; 2],
        };
        self.refresh(&mut held);
        held
    }

    fn constant_x(&self, zbar: &[f64], cx: &mut [f64]) {
        for (c, b) in cx.iter_mut().zip(&self.b) {
            *c = b * self.x0;
        }
        self.k.mul_add(self.beta, zbar, cx);
    }

    fn constant_z(&self, xbar: &[f64], cz: &mut [f64]) {
        for (c, d) in cz.iter_mut().zip(&self.dvec) {
            *c = self.beta * d * self.x0;
        }
        self.g.mul_add(-self.beta, xbar, cz);
    }

    fn refresh(&self, held: &mut Held) {
        self.constant_x(&held.zbar, &mut held.cx);
        self.constant_z(&held.xbar, &mut held.cz);
    }

    /// A transmission of `layer` at time `t`: the sender records the value it sent.
    /// Call [`System::deliver`] when it reaches the receivers (at once without delay).
    pub fn send(&self, layer: Layer, t: f64, y: &[f64], held: &mut Held) {
        let n = self.n;
        match layer {
            Layer::Physical => held.sent_x.copy_from_slice(&y[..n]),
            Layer::Auxiliary => held.sent_z.copy_from_slice(&y[n..2 * n]),
        }
        held.last[layer.index()] = t;
    }

    /// A sample of `layer` reaches its receivers, who hold it from now on.
    pub fn deliver(&self, layer: Layer, value: &[f64], held: &mut Held) {
        match layer {
            Layer::Physical => {
                held.xbar.copy_from_slice(value);
                self.constant_z(&held.xbar, &mut held.cz);
            }
            Layer::Auxiliary => {
                held.zbar.copy_from_slice(value);
                self.constant_x(&held.zbar, &mut held.cx);
            }
        }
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
        let mut u = vec![0.0; self.n];
        if self.continuous {
            self.constant_x(z, &mut u);
        } else {
            u.copy_from_slice(&held.cx);
        }
        self.attack.apply(t, x, &mut w.d);
        for (ui, di) in u.iter_mut().zip(&w.d) {
            *ui += di;
        }
        self.a.mul_add(1.0, x, &mut u);
        u
    }

    /// Evaluates `dy = f(t, y)` with the held samples.
    #[inline]
    pub fn rhs(&self, t: f64, y: &[f64], held: &Held, dy: &mut [f64], w: &mut Work) {
        self.rhs_for::<RuleKind>(self.trigger, t, y, held, dy, w)
    }

    /// [`System::rhs`] with the trigger `trig` (the system's own, possibly as its concrete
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
        match self.n {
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

    /// [`System::rhs`] for a size `N` known at compile time (`0`: any) and the trigger
    /// `trig` (the system's own, possibly as its concrete type so that it inlines).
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
        let n = if N == 0 { self.n } else { N };
        let (x, rest) = y.split_at(n);
        let (z, rest) = rest.split_at(n);
        let (eta, nu, extra) = (rest[0], rest[1], &rest[2..]);
        let (dx, drest) = dy.split_at_mut(n);
        let (dz, drest) = drest.split_at_mut(n);
        let (dint, dextra) = drest.split_at_mut(2);
        let (cx, cz) = if self.continuous {
            self.constant_x(z, &mut w.cx);
            self.constant_z(x, &mut w.cz);
            (&w.cx, &w.cz)
        } else {
            (&held.cx, &held.cz)
        };
        match &held.u_hold {
            Some(u) => w.u.copy_from_slice(u),
            None if self.affine_attack => {
                for ((u, c), ca) in w.u.iter_mut().zip(cx).zip(&self.c_attack) {
                    *u = c + ca;
                }
                self.a_folded.mul_add_sized::<N>(1.0, x, &mut w.u);
            }
            None => {
                self.attack.apply(t, x, &mut w.d);
                for ((u, c), d) in w.u.iter_mut().zip(cx).zip(&w.d) {
                    *u = c + d;
                }
                self.a.mul_add_sized::<N>(1.0, x, &mut w.u);
            }
        }
        if self.single_integrator {
            dx.copy_from_slice(&w.u);
        } else {
            self.dynamics.apply(&w.u, x, extra, dx, dextra);
        }
        dz.copy_from_slice(cz);
        self.h.mul_add_sized::<N>(1.0, z, dz);
        if self.continuous {
            dint[0] = -eta;
            dint[1] = -nu;
        } else {
            let ex2 = dist2_sized::<N>(x, &held.sent_x);
            let ez2 = dist2_sized::<N>(z, &held.sent_z);
            let r = trig.internal_rates(ex2, ez2, eta, nu);
            dint[0] = r[0];
            dint[1] = r[1];
        }
    }

    /// What the rule `trig` sees of the state `y` at time `t` (layer-wide sums).
    #[inline]
    pub fn measures<T: EventRule + ?Sized>(
        &self,
        trig: &T,
        t: f64,
        y: &[f64],
        held: &Held,
    ) -> Measures {
        let n = self.n;
        let (x, z) = (&y[..n], &y[n..2 * n]);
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
            ex2: dist2_small(x, &held.sent_x),
            ez2: dist2_small(z, &held.sent_z),
            xt2,
            z2,
            eta: y[2 * n],
            nu: y[2 * n + 1],
            last: held.last,
        }
    }
}
