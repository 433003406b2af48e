//! An independent reference for the event-triggered two-layer system, written from
//! `docs/MODEL.md` alone (it uses no simulator code; matrices, norms and Lyapunov matrices are
//! recomputed here with `nalgebra`):
//!
//! ```text
//! x'   = A x + beta K xbar_z + B x0 + d(x, t)        (MODEL.md §4; zbar held)
//! z'   = H z - beta G xbar + beta D x0               (xbar held)
//! eta' = -eta + sigma1 ||x - xs||^2,  nu' = -nu + sigma2 ||z - zs||^2   (MODEL.md §6)
//! ```
//!
//! `xs`, `zs` are the values a sender last transmitted (its trigger compares with them),
//! `xbar`, `zbar` the values its receivers last got (they enter the dynamics); with a
//! transport delay `tau` a sample sent at `t` is delivered at `t + tau`, otherwise both are
//! the same. Every layer (or agent) transmits at `t = 0` (not counted); a transmission at
//! exactly `t_end` is not counted either (it changes nothing).
//!
//! [`simulate`] integrates with a fixed-step classical Runge-Kutta method (RK4). Steps are
//! cut at deliveries and periodic sampling instants. After each step every trigger function
//! is evaluated at the step's end; where one has become `>= 0` its first root is located by
//! bisection on the length of a single RK4 step from the step's start (RK4 over `[t, t+s]`
//! is a smooth function of `s`), to a few ulps. Conditions whose roots coincide within
//! [`SIMULTANEOUS`] (or which hold at the located state) fire at the same instant.
//!
//! [`euler`] is the paper's forward Euler with the simulator's documented semantics
//! (`y += dt f(t, y)`, conditions checked on the post-step state).

#![allow(dead_code)]

use nalgebra::{DMatrix, DVector};
use std::collections::VecDeque;

/// Two roots closer than this (relative to `1 + t`) are one instant, as in the simulator's
/// documented rule for simultaneous events (ARCHITECTURE.md, "Simultaneous events").
pub const SIMULTANEOUS: f64 = 1e-12;

/// A layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The physical agents.
    Physical,
    /// The virtual agents.
    Auxiliary,
}

/// An FDI attack `d(x, t)` (MODEL.md §2).
#[derive(Debug, Clone, PartialEq)]
pub enum Attack {
    /// `d = 0`.
    None,
    /// The paper's `d = -A x + 1 x_ad - x - B x0`.
    Offset {
        /// `x_ad`.
        target: f64,
    },
    /// A constant vector.
    Constant(Vec<f64>),
    /// Directed links (1-based `from`, `to`): `d_to += bias + amplitude sin(frequency t + phase)`.
    Links(Vec<Link>),
}

/// One attacked link (1-based agents).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    /// Sender.
    pub from: usize,
    /// Receiver.
    pub to: usize,
    /// Constant part.
    pub bias: f64,
    /// Amplitude.
    pub amplitude: f64,
    /// Angular frequency, rad/s.
    pub frequency: f64,
    /// Phase.
    pub phase: f64,
}

/// The two-layer system.
#[derive(Debug, Clone)]
pub struct Model {
    /// Agents per layer.
    pub n: usize,
    /// `A = -(L_x + B)`.
    pub a: DMatrix<f64>,
    /// `H`.
    pub h: DMatrix<f64>,
    /// `K`.
    pub k: DMatrix<f64>,
    /// `G`.
    pub g: DMatrix<f64>,
    /// Pinning vector.
    pub b: DVector<f64>,
    /// `D = G 1`.
    pub d: DVector<f64>,
    /// Inter-layer gain.
    pub beta: f64,
    /// Leader.
    pub x0: f64,
    /// Attack.
    pub attack: Attack,
    /// Initial physical states.
    pub x_init: Vec<f64>,
    /// Initial auxiliary states.
    pub z_init: Vec<f64>,
    // Row-major copies for the hot loop.
    a_rm: Vec<f64>,
    h_rm: Vec<f64>,
    k_rm: Vec<f64>,
    g_rm: Vec<f64>,
}

/// Laplacian of an undirected graph with 1-based edges and unit weights.
pub fn laplacian(n: usize, edges: &[[usize; 2]]) -> DMatrix<f64> {
    let mut l = DMatrix::zeros(n, n);
    for &[i, j] in edges {
        let (i, j) = (i - 1, j - 1);
        l[(i, j)] -= 1.0;
        l[(j, i)] -= 1.0;
        l[(i, i)] += 1.0;
        l[(j, j)] += 1.0;
    }
    l
}

/// The Lyapunov matrix of Zhang et al. (MODEL.md §3): `P = diag(chi_i / zeta_i)`,
/// `zeta = M^-1 1`, `chi = M^-T 1`.
pub fn zhang(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    let one = DVector::from_element(n, 1.0);
    let zeta = m.clone().lu().solve(&one).expect("invertible");
    let chi = m.transpose().lu().solve(&one).expect("invertible");
    DMatrix::from_diagonal(&DVector::from_fn(n, |i, _| chi[i] / zeta[i]))
}

/// Frobenius norm, summed by hand.
pub fn frobenius(m: &DMatrix<f64>) -> f64 {
    m.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// Spectral norm as the square root of the largest eigenvalue of `M^T M` (a symmetric
/// eigenproblem, not the SVD the library uses).
pub fn spectral(m: &DMatrix<f64>) -> f64 {
    (m.transpose() * m)
        .symmetric_eigen()
        .eigenvalues
        .max()
        .sqrt()
}

/// The norm named as in scenario files.
pub fn matrix_norm(name: &str, m: &DMatrix<f64>) -> f64 {
    match name {
        "frobenius" => frobenius(m),
        "spectral" => spectral(m),
        other => panic!("unknown norm {other}"),
    }
}

/// Smallest eigenvalue of a symmetric matrix.
pub fn lmin(m: &DMatrix<f64>) -> f64 {
    m.clone().symmetric_eigen().eigenvalues.min()
}

fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    let n = m.nrows();
    (0..n * n).map(|k| m[(k / n, k % n)]).collect()
}

impl Model {
    /// The mirror design `H = K = G = A` (MODEL.md §3, Remark 2) on a physical graph.
    pub fn mirror(
        edges: &[[usize; 2]],
        pinned: &[usize],
        leader: f64,
        beta: f64,
        x_init: &[f64],
        z_init: &[f64],
    ) -> Self {
        let n = x_init.len();
        let mut b = DVector::zeros(n);
        for &p in pinned {
            b[p - 1] = 1.0;
        }
        let a = -(laplacian(n, edges) + DMatrix::from_diagonal(&b));
        Self::with(
            a.clone(),
            a.clone(),
            a.clone(),
            a,
            b,
            leader,
            beta,
            x_init,
            z_init,
        )
    }

    /// The auxiliary layer's own graph: `H = -(L_z + W)`, `K = H`, `G = P_z^-1 K^T P_x`
    /// (Lemma 1 by construction).
    pub fn graph_design(self, aux_edges: &[[usize; 2]], weights: &[f64]) -> Self {
        let n = self.n;
        let w = DVector::from_row_slice(weights);
        let h = -(laplacian(n, aux_edges) + DMatrix::from_diagonal(&w));
        let px = zhang(&self.a);
        let pz = zhang(&h);
        let pz_inv = DMatrix::from_diagonal(&pz.diagonal().map(|v| 1.0 / v));
        let g = pz_inv * h.transpose() * px;
        let (x, z) = (self.x_init.clone(), self.z_init.clone());
        Self::with(self.a, h.clone(), h, g, self.b, self.x0, self.beta, &x, &z)
            .attacked(self.attack)
    }

    #[allow(clippy::too_many_arguments)]
    fn with(
        a: DMatrix<f64>,
        h: DMatrix<f64>,
        k: DMatrix<f64>,
        g: DMatrix<f64>,
        b: DVector<f64>,
        x0: f64,
        beta: f64,
        x_init: &[f64],
        z_init: &[f64],
    ) -> Self {
        let n = a.nrows();
        let d = &g * DVector::from_element(n, 1.0);
        Model {
            n,
            a_rm: row_major(&a),
            h_rm: row_major(&h),
            k_rm: row_major(&k),
            g_rm: row_major(&g),
            a,
            h,
            k,
            g,
            b,
            d,
            beta,
            x0,
            attack: Attack::None,
            x_init: x_init.to_vec(),
            z_init: z_init.to_vec(),
        }
    }

    /// The same model under `attack`.
    pub fn attacked(mut self, attack: Attack) -> Self {
        self.attack = attack;
        self
    }

    /// `P_x` (Zhang et al. for `A`).
    pub fn px(&self) -> DMatrix<f64> {
        zhang(&self.a)
    }

    /// `P_z` (Zhang et al. for `H`).
    pub fn pz(&self) -> DMatrix<f64> {
        zhang(&self.h)
    }

    /// `lmin(Q_x)`, `Q_x = -(P_x A + A^T P_x)`.
    pub fn lmin_qx(&self) -> f64 {
        let p = self.px();
        lmin(&-(&p * &self.a + self.a.transpose() * &p))
    }

    /// `lmin(Q_z)`, `Q_z = -(P_z H + H^T P_z)`.
    pub fn lmin_qz(&self) -> f64 {
        let p = self.pz();
        lmin(&-(&p * &self.h + self.h.transpose() * &p))
    }

    /// `||P_z G||` in the named norm.
    pub fn pz_g(&self, norm: &str) -> f64 {
        matrix_norm(norm, &(self.pz() * &self.g))
    }

    /// `||P_x K||` in the named norm.
    pub fn px_k(&self, norm: &str) -> f64 {
        matrix_norm(norm, &(self.px() * &self.k))
    }

    /// `||P_x||` in the named norm.
    pub fn px_norm(&self, norm: &str) -> f64 {
        matrix_norm(norm, &self.px())
    }

    /// `d(x, t)` written into `out`.
    pub fn attack_into(&self, t: f64, x: &[f64], out: &mut [f64]) {
        let n = self.n;
        out.fill(0.0);
        match &self.attack {
            Attack::None => {}
            Attack::Offset { target } => {
                for i in 0..n {
                    let ax: f64 = (0..n).map(|j| self.a_rm[i * n + j] * x[j]).sum();
                    out[i] = -ax + target - x[i] - self.b[i] * self.x0;
                }
            }
            Attack::Constant(d) => out.copy_from_slice(d),
            Attack::Links(links) => {
                for l in links {
                    out[l.to - 1] += l.bias + l.amplitude * (l.frequency * t + l.phase).sin();
                }
            }
        }
    }
}

/// A triggering rule with its constants computed from MODEL.md §5 and §6 and docs/DISTRIBUTED.md.
#[derive(Debug, Clone, PartialEq)]
pub enum Rule {
    /// Both layers every `h` seconds.
    Periodic {
        /// Period.
        h: f64,
    },
    /// `[event2]`: `wz ||e_z||^2 + wx ||e_x||^2 >= kappa (ax ||xt||^2 + az ||z||^2 + omega)`.
    Static {
        /// `(beta / c2) ||P_z G||^2`.
        wx: f64,
        /// `(beta / c1) ||P_x K||^2`.
        wz: f64,
        /// `lmin(Q_x) - c3 - c1 beta`.
        ax: f64,
        /// `lmin(Q_z) - c2 beta`.
        az: f64,
        /// kappa.
        kappa: f64,
        /// `eps - ||P_x||^2 Dbar^2 / c3`.
        omega: f64,
    },
    /// `[event_separate]`, one condition per layer; with `per_agent`, one per agent
    /// (docs/DISTRIBUTED.md) with the constants given per agent.
    Dynamic {
        /// `c2 / (beta ||P_z G||^2 + sigma1 c2)`.
        alpha_x: f64,
        /// `c1 / (beta ||P_x K||^2 + sigma2 c1)`.
        alpha_z: f64,
        /// Omega (per agent when `per_agent`).
        omega: f64,
        /// mu (per agent when `per_agent`).
        mu: f64,
        /// sigma1.
        sigma1: f64,
        /// sigma2.
        sigma2: f64,
        /// `eta(0)` (each agent's when `per_agent`).
        eta0: f64,
        /// `nu(0)` (each agent's when `per_agent`).
        nu0: f64,
        /// One condition per agent.
        per_agent: bool,
    },
}

/// Constants of the dynamic trigger from MODEL.md §6.
#[allow(clippy::too_many_arguments)]
pub fn dynamic_rule(
    m: &Model,
    c1: f64,
    c2: f64,
    sigma1: f64,
    sigma2: f64,
    omega: f64,
    mu: f64,
    eta0: f64,
    nu0: f64,
    norm: &str,
) -> Rule {
    let (pzg, pxk) = (m.pz_g(norm), m.px_k(norm));
    Rule::Dynamic {
        alpha_x: c2 / (m.beta * pzg * pzg + sigma1 * c2),
        alpha_z: c1 / (m.beta * pxk * pxk + sigma2 * c1),
        omega,
        mu,
        sigma1,
        sigma2,
        eta0,
        nu0,
        per_agent: false,
    }
}

/// The per-agent rule of docs/DISTRIBUTED.md: `split = "equal"` divides Omega, mu, eta0 and
/// nu0 by N; `"per-agent"` keeps Omega and mu (and divides the initial internal values, as
/// "equal" does; the tests use eta0 = nu0 = 0 there, where the two readings agree).
#[allow(clippy::too_many_arguments)]
pub fn distributed_rule(
    m: &Model,
    c1: f64,
    c2: f64,
    sigma1: f64,
    sigma2: f64,
    omega: f64,
    mu: f64,
    eta0: f64,
    nu0: f64,
    norm: &str,
    split: &str,
) -> Rule {
    let n = m.n as f64;
    let Rule::Dynamic {
        alpha_x, alpha_z, ..
    } = dynamic_rule(m, c1, c2, sigma1, sigma2, omega, mu, eta0, nu0, norm)
    else {
        unreachable!()
    };
    let (omega_i, mu_i) = match split {
        "equal" => (omega / n, mu / n),
        "per-agent" => (omega, mu),
        other => panic!("unknown split {other}"),
    };
    Rule::Dynamic {
        alpha_x,
        alpha_z,
        omega: omega_i,
        mu: mu_i,
        sigma1,
        sigma2,
        eta0: eta0 / n,
        nu0: nu0 / n,
        per_agent: true,
    }
}

/// Constants of the static trigger from MODEL.md §5.
#[allow(clippy::too_many_arguments)]
pub fn static_rule(
    m: &Model,
    c1: f64,
    c2: f64,
    c3: f64,
    kappa: f64,
    eps: f64,
    attack_bound: f64,
    norm: &str,
) -> Rule {
    let (pzg, pxk, px) = (m.pz_g(norm), m.px_k(norm), m.px_norm(norm));
    Rule::Static {
        wx: m.beta / c2 * pzg * pzg,
        wz: m.beta / c1 * pxk * pxk,
        ax: m.lmin_qx() - c3 - c1 * m.beta,
        az: m.lmin_qz() - c2 * m.beta,
        kappa,
        omega: eps - px * px * attack_bound * attack_bound / c3,
    }
}

/// One counted transmission.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Time.
    pub t: f64,
    /// Layer.
    pub side: Side,
    /// Agent (0-based) for per-agent rules.
    pub agent: Option<usize>,
}

/// A reference run.
#[derive(Debug, Clone)]
pub struct Run {
    /// Counted transmissions in time order.
    pub events: Vec<Event>,
    /// Final state `[x, z, internal...]` (`[x, z, eta, nu]` for layer-wide rules).
    pub y_final: Vec<f64>,
}

impl Run {
    /// Transmission times of a layer (all agents).
    pub fn times(&self, side: Side) -> Vec<f64> {
        self.events
            .iter()
            .filter(|e| e.side == side)
            .map(|e| e.t)
            .collect()
    }

    /// Count of a layer.
    pub fn count(&self, side: Side) -> usize {
        self.times(side).len()
    }

    /// Per agent: (count, smallest interval between its consecutive sends, the send at
    /// `t = 0` included).
    pub fn per_agent(&self, side: Side, n: usize) -> Vec<(usize, Option<f64>)> {
        (0..n)
            .map(|i| {
                let times: Vec<f64> = std::iter::once(0.0)
                    .chain(
                        self.events
                            .iter()
                            .filter(|e| e.side == side && e.agent == Some(i))
                            .map(|e| e.t),
                    )
                    .collect();
                let min = times
                    .windows(2)
                    .map(|w| w[1] - w[0])
                    .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.min(v))));
                (times.len() - 1, min)
            })
            .collect()
    }
}

/// Reference settings.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// RK4 step (Euler: the step).
    pub h: f64,
    /// Horizon.
    pub t_end: f64,
    /// Transport delay of every inter-layer message.
    pub delay: f64,
    /// Stop after this many counted events (a guard against runaway cases).
    pub max_events: usize,
}

impl Options {
    /// RK4 step `h` over `[0, t_end]`, no delay.
    pub fn new(h: f64, t_end: f64) -> Self {
        Options {
            h,
            t_end,
            delay: 0.0,
            max_events: 1_000_000,
        }
    }

    /// With a transport delay.
    pub fn delayed(mut self, delay: f64) -> Self {
        self.delay = delay;
        self
    }
}

/// Samples held by senders (`xs`, `zs`) and receivers (`xbar`, `zbar`).
#[derive(Debug, Clone)]
pub struct Held {
    /// Last physical values sent.
    pub xs: Vec<f64>,
    /// Last auxiliary values sent.
    pub zs: Vec<f64>,
    /// Last physical values delivered.
    pub xbar: Vec<f64>,
    /// Last auxiliary values delivered.
    pub zbar: Vec<f64>,
}

/// Number of internal variables per layer.
fn internal_count(rule: &Rule, n: usize) -> usize {
    match rule {
        Rule::Dynamic {
            per_agent: true, ..
        } => n,
        _ => 1,
    }
}

/// The right-hand side with the held samples.
pub fn rhs(m: &Model, rule: &Rule, t: f64, y: &[f64], held: &Held, dy: &mut [f64]) {
    let n = m.n;
    let (x, rest) = y.split_at(n);
    let (z, internal) = rest.split_at(n);
    let mut d = vec![0.0; n];
    m.attack_into(t, x, &mut d);
    for i in 0..n {
        let mut ax = 0.0;
        let mut kz = 0.0;
        let mut hz = 0.0;
        let mut gx = 0.0;
        for j in 0..n {
            ax += m.a_rm[i * n + j] * x[j];
            kz += m.k_rm[i * n + j] * held.zbar[j];
            hz += m.h_rm[i * n + j] * z[j];
            gx += m.g_rm[i * n + j] * held.xbar[j];
        }
        dy[i] = ax + m.beta * kz + m.b[i] * m.x0 + d[i];
        dy[n + i] = hz - m.beta * gx + m.beta * m.d[i] * m.x0;
    }
    let dint = &mut dy[2 * n..];
    match rule {
        Rule::Dynamic {
            sigma1,
            sigma2,
            per_agent,
            ..
        } => {
            if *per_agent {
                for i in 0..n {
                    dint[i] = -internal[i] + sigma1 * (x[i] - held.xs[i]).powi(2);
                    dint[n + i] = -internal[n + i] + sigma2 * (z[i] - held.zs[i]).powi(2);
                }
            } else {
                let ex2: f64 = (0..n).map(|i| (x[i] - held.xs[i]).powi(2)).sum();
                let ez2: f64 = (0..n).map(|i| (z[i] - held.zs[i]).powi(2)).sum();
                dint[0] = -internal[0] + sigma1 * ex2;
                dint[1] = -internal[1] + sigma2 * ez2;
            }
        }
        _ => dint.fill(0.0),
    }
}

/// One classical RK4 step of length `s` from `(t, y)`.
pub fn rk4(m: &Model, rule: &Rule, t: f64, y: &[f64], held: &Held, s: f64) -> Vec<f64> {
    let dim = y.len();
    let mut k1 = vec![0.0; dim];
    let mut k2 = vec![0.0; dim];
    let mut k3 = vec![0.0; dim];
    let mut k4 = vec![0.0; dim];
    let mut yt = vec![0.0; dim];
    rhs(m, rule, t, y, held, &mut k1);
    for i in 0..dim {
        yt[i] = y[i] + 0.5 * s * k1[i];
    }
    rhs(m, rule, t + 0.5 * s, &yt, held, &mut k2);
    for i in 0..dim {
        yt[i] = y[i] + 0.5 * s * k2[i];
    }
    rhs(m, rule, t + 0.5 * s, &yt, held, &mut k3);
    for i in 0..dim {
        yt[i] = y[i] + s * k3[i];
    }
    rhs(m, rule, t + s, &yt, held, &mut k4);
    (0..dim)
        .map(|i| y[i] + s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
        .collect()
}

/// Number of trigger conditions (channels) of a rule.
pub fn channels(rule: &Rule, n: usize) -> usize {
    match rule {
        Rule::Periodic { .. } => 0,
        Rule::Static { .. } => 1,
        Rule::Dynamic {
            per_agent: false, ..
        } => 2,
        Rule::Dynamic {
            per_agent: true, ..
        } => 2 * n,
    }
}

/// `(g, threshold)` of condition `c`; the condition holds when `g >= 0`.
pub fn condition(m: &Model, rule: &Rule, c: usize, y: &[f64], held: &Held) -> (f64, f64) {
    let n = m.n;
    let (x, z) = (&y[..n], &y[n..2 * n]);
    let ex2: f64 = (0..n).map(|i| (x[i] - held.xs[i]).powi(2)).sum();
    let ez2: f64 = (0..n).map(|i| (z[i] - held.zs[i]).powi(2)).sum();
    match rule {
        Rule::Periodic { .. } => unreachable!("periodic sampling is scheduled, not detected"),
        Rule::Static {
            wx,
            wz,
            ax,
            az,
            kappa,
            omega,
        } => {
            let xt2: f64 = x.iter().map(|v| (v - m.x0).powi(2)).sum();
            let z2: f64 = z.iter().map(|v| v * v).sum();
            let thr = kappa * (ax * xt2 + az * z2 + omega);
            (wz * ez2 + wx * ex2 - thr, thr)
        }
        Rule::Dynamic {
            alpha_x,
            alpha_z,
            omega,
            mu,
            per_agent: false,
            ..
        } => {
            let (eta, nu) = (y[2 * n], y[2 * n + 1]);
            if c == 0 {
                let thr = alpha_x * (eta + omega);
                (ex2 - thr, thr)
            } else {
                let thr = alpha_z * (nu + mu);
                (ez2 - thr, thr)
            }
        }
        Rule::Dynamic {
            alpha_x,
            alpha_z,
            omega,
            mu,
            per_agent: true,
            ..
        } => {
            if c < n {
                let thr = alpha_x * (y[2 * n + c] + omega);
                ((x[c] - held.xs[c]).powi(2) - thr, thr)
            } else {
                let i = c - n;
                let thr = alpha_z * (y[3 * n + i] + mu);
                ((z[i] - held.zs[i]).powi(2) - thr, thr)
            }
        }
    }
}

/// The transmissions condition `c` causes: (layer, agent or whole layer).
fn sends(rule: &Rule, n: usize, c: usize) -> Vec<(Side, Option<usize>)> {
    match rule {
        Rule::Periodic { .. } | Rule::Static { .. } => {
            vec![(Side::Physical, None), (Side::Auxiliary, None)]
        }
        Rule::Dynamic {
            per_agent: false, ..
        } => vec![(
            if c == 0 {
                Side::Physical
            } else {
                Side::Auxiliary
            },
            None,
        )],
        Rule::Dynamic {
            per_agent: true, ..
        } => {
            if c < n {
                vec![(Side::Physical, Some(c))]
            } else {
                vec![(Side::Auxiliary, Some(c - n))]
            }
        }
    }
}

type Message = (f64, Side, Option<usize>, Vec<f64>);

fn deliver(held: &mut Held, side: Side, agent: Option<usize>, value: &[f64]) {
    let target = match side {
        Side::Physical => &mut held.xbar,
        Side::Auxiliary => &mut held.zbar,
    };
    match agent {
        Some(i) => target[i] = value[0],
        None => target.copy_from_slice(value),
    }
}

#[allow(clippy::too_many_arguments)]
fn send(
    n: usize,
    y: &[f64],
    t: f64,
    side: Side,
    agent: Option<usize>,
    held: &mut Held,
    pending: &mut VecDeque<Message>,
    delay: f64,
) {
    let (state, sent) = match side {
        Side::Physical => (&y[..n], &mut held.xs),
        Side::Auxiliary => (&y[n..2 * n], &mut held.zs),
    };
    let value: Vec<f64> = match agent {
        Some(i) => {
            sent[i] = state[i];
            vec![state[i]]
        }
        None => {
            sent.copy_from_slice(state);
            state.to_vec()
        }
    };
    if delay > 0.0 {
        pending.push_back((t + delay, side, agent, value));
    } else {
        deliver(held, side, agent, &value);
    }
}

/// The initial state `[x, z, eta(s), nu(s)]`.
pub fn initial_state(m: &Model, rule: &Rule) -> Vec<f64> {
    let n = m.n;
    let ni = internal_count(rule, n);
    let (eta0, nu0) = match rule {
        Rule::Dynamic { eta0, nu0, .. } => (*eta0, *nu0),
        _ => (0.0, 0.0),
    };
    let mut y = m.x_init.clone();
    y.extend_from_slice(&m.z_init);
    y.extend(std::iter::repeat_n(eta0, ni));
    y.extend(std::iter::repeat_n(nu0, ni));
    y
}

/// Everyone transmits at `t = 0` (not counted).
pub fn initial_held(m: &Model) -> Held {
    Held {
        xs: m.x_init.clone(),
        zs: m.z_init.clone(),
        xbar: m.x_init.clone(),
        zbar: m.z_init.clone(),
    }
}

/// The RK4 reference with event location by bisection (see the module docs).
pub fn simulate(m: &Model, rule: &Rule, o: Options) -> Run {
    let n = m.n;
    let nc = channels(rule, n);
    let mut y = initial_state(m, rule);
    let mut held = initial_held(m);
    let mut pending: VecDeque<Message> = VecDeque::new();
    let mut events = Vec::new();
    let mut t = 0.0_f64;
    let mut periodic_k = 1usize;
    let t_end = o.t_end;
    while t < t_end && events.len() < o.max_events {
        let mut stop = (t + o.h).min(t_end);
        if let Some(p) = pending.front() {
            stop = stop.min(p.0);
        }
        let next_periodic = match rule {
            Rule::Periodic { h } => Some(periodic_k as f64 * h),
            _ => None,
        };
        if let Some(p) = next_periodic {
            stop = stop.min(p);
        }
        let s_full = stop - t;
        let y1 = rk4(m, rule, t, &y, &held, s_full);
        // First roots of the conditions that hold at the step's end.
        let mut roots: Vec<(f64, usize)> = Vec::new();
        for c in 0..nc {
            if condition(m, rule, c, &y1, &held).0 < 0.0 {
                continue;
            }
            if condition(m, rule, c, &y, &held).0 >= 0.0 {
                roots.push((0.0, c));
                continue;
            }
            let (mut lo, mut hi) = (0.0_f64, s_full);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                let ym = rk4(m, rule, t, &y, &held, mid);
                if condition(m, rule, c, &ym, &held).0 >= 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            roots.push((hi, c));
        }
        if let Some(&(s_star, _)) = roots.iter().min_by(|a, b| a.0.total_cmp(&b.0)) {
            let t_ev = if s_star == s_full { stop } else { t + s_star };
            let y_ev = if s_star == s_full {
                y1
            } else {
                rk4(m, rule, t, &y, &held, s_star)
            };
            let mut fired: Vec<usize> = (0..nc)
                .filter(|&c| {
                    roots
                        .iter()
                        .any(|&(r, rc)| rc == c && r - s_star <= SIMULTANEOUS * (1.0 + t_ev))
                        || condition(m, rule, c, &y_ev, &held).0 >= 0.0
                })
                .collect();
            fired.dedup();
            t = t_ev;
            y = y_ev;
            if t >= t_end {
                break;
            }
            for c in fired {
                for (side, agent) in sends(rule, n, c) {
                    send(n, &y, t, side, agent, &mut held, &mut pending, o.delay);
                    events.push(Event { t, side, agent });
                }
            }
        } else {
            t = stop;
            y = y1;
            let due = t + 1e-13 * (1.0 + t);
            while pending.front().is_some_and(|p| p.0 <= due) {
                let (_, side, agent, value) = pending.pop_front().expect("front");
                deliver(&mut held, side, agent, &value);
            }
            if next_periodic == Some(stop) {
                periodic_k += 1;
                if t < t_end {
                    for (side, agent) in sends(rule, n, 0) {
                        send(n, &y, t, side, agent, &mut held, &mut pending, o.delay);
                        events.push(Event { t, side, agent });
                    }
                }
            }
        }
    }
    Run { events, y_final: y }
}

/// Slack of the Euler check on the post-step state, as the simulator documents it
/// (ARCHITECTURE.md, "Euler mode": 1e-12 relative to the threshold).
pub const EULER_SLACK: f64 = 1e-12;

/// The paper's forward Euler (no delay): `steps = ceil(t_end / dt)` steps of `dt`, the
/// last one ending at `t_end`; after each step every condition is checked on the
/// post-step state and each that holds transmits at the post-step time. Every event is
/// returned, the one at `t_end` included (`Run::events`; filter it as needed).
pub fn euler(m: &Model, rule: &Rule, dt: f64, t_end: f64) -> Run {
    let n = m.n;
    let nc = channels(rule, n);
    let mut y = initial_state(m, rule);
    let mut held = initial_held(m);
    let mut pending = VecDeque::new();
    let mut events = Vec::new();
    let steps = (t_end / dt - 1e-9).ceil() as usize;
    let mut dy = vec![0.0; y.len()];
    let mut last = 0.0;
    for s in 0..steps {
        let t = s as f64 * dt;
        let t_next = if s + 1 == steps {
            t_end
        } else {
            (s + 1) as f64 * dt
        };
        rhs(m, rule, t, &y, &held, &mut dy);
        for (v, d) in y.iter_mut().zip(&dy) {
            *v += (t_next - t) * d;
        }
        let mut fired = Vec::new();
        match rule {
            Rule::Periodic { h } => {
                // Scheduled by count from the last event, as k h.
                let next = ((last / h).round() + 1.0) * h;
                if t_next - next >= -EULER_SLACK * h {
                    fired.push(0);
                }
            }
            _ => {
                for c in 0..nc {
                    let (g, thr) = condition(m, rule, c, &y, &held);
                    if g >= -EULER_SLACK * thr.abs() {
                        fired.push(c);
                    }
                }
            }
        }
        for c in fired {
            for (side, agent) in sends(rule, n, c) {
                send(n, &y, t_next, side, agent, &mut held, &mut pending, 0.0);
                events.push(Event {
                    t: t_next,
                    side,
                    agent,
                });
            }
            last = t_next;
        }
    }
    Run { events, y_final: y }
}
