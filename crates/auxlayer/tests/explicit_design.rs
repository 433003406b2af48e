//! `design = "explicit"` with non-symmetric `K` and `G` under the per-agent
//! (`distributed`) rule, checked against an independent replay of the run's events.

mod common;

use auxlayer::simulate;
use auxlayer::trigger::Layer;
use common::*;

const N: usize = 3;
/// `A = -(L_x + B)` of the path 1 - 2 - 3 with agent 1 pinned.
const A: [[f64; N]; N] = [[-2.0, 1.0, 0.0], [1.0, -2.0, 1.0], [0.0, 1.0, -1.0]];
/// Upper triangular: Hurwitz, invertible, and far from its transpose.
const K: [[f64; N]; N] = [[-2.0, 1.0, 0.5], [0.0, -2.0, 1.0], [0.0, 0.0, -1.0]];
const B: [f64; N] = [1.0, 0.0, 0.0];
const BETA: f64 = 1.0;
const X0: f64 = 1.2;
const X_INIT: [f64; N] = [0.0, 2.0, -1.0];
const T_END: f64 = 6.0;

/// `G = P_z^-1 K^T P_x` (Lemma 1; `H = A`, so `P_z = P_x`, Zhang's construction):
/// lower triangular, similar to `K^T`, so Hurwitz and far from its own transpose.
fn g() -> M {
    let a = nalgebra::DMatrix::from_fn(N, N, |i, j| A[i][j]);
    let k = nalgebra::DMatrix::from_fn(N, N, |i, j| K[i][j]);
    let p = common::reference::zhang(&a);
    let p_inv = nalgebra::DMatrix::from_diagonal(&p.diagonal().map(|v| 1.0 / v));
    let g = p_inv * k.transpose() * p;
    std::array::from_fn(|i| std::array::from_fn(|j| g[(i, j)]))
}

fn rows(m: &[[f64; N]; N]) -> String {
    format!("{:?}", m.iter().map(|r| r.to_vec()).collect::<Vec<_>>())
}

fn text() -> String {
    format!(
        r#"name = "explicit-nonsymmetric"
t_end = {T_END:?}

[physical]
edges = [[1, 2], [2, 3]]
pinned = [1]
leader = {X0:?}
initial = {x:?}

[auxiliary]
beta = {BETA:?}
initial = [0.0, 0.0, 0.0]
design = "explicit"
H = {a}
K = {k}
G = {g}

[attack]
kind = "none"

[trigger]
kind = "distributed"
c1 = 0.04
c2 = 0.04
c3 = 0.1
sigma1 = 1.0
sigma2 = 1.0
omega = 1.0
mu = 0.27775
eta0 = 0.0
nu0 = 0.0
norm = "frobenius"
split = "equal"

[solver]
method = "adaptive"
rtol = 1e-10
atol = 1e-12
"#,
        x = X_INIT.to_vec(),
        a = rows(&A),
        k = rows(&K),
        g = rows(&g()),
    )
}

/// `[x', z']` with the held samples, dense, written from the law of MODEL.md §4:
/// `x' = A x + beta K zbar + b x0`, `z' = H z - beta G xbar + beta (G 1) x0` (`H = A`).
type M = [[f64; N]; N];

fn rate(g: &M, y: &[f64; 2 * N], xbar: &[f64; N], zbar: &[f64; N]) -> [f64; 2 * N] {
    let mut dy = [0.0; 2 * N];
    for i in 0..N {
        let mut d_i = 0.0;
        for j in 0..N {
            dy[i] += A[i][j] * y[j] + BETA * K[i][j] * zbar[j];
            dy[N + i] += A[i][j] * y[N + j] - BETA * g[i][j] * xbar[j];
            d_i += g[i][j];
        }
        dy[i] += B[i] * X0;
        dy[N + i] += BETA * d_i * X0;
    }
    dy
}

fn rk4(g: &M, y: &mut [f64; 2 * N], s: f64, xbar: &[f64; N], zbar: &[f64; N]) {
    let add = |y: &[f64; 2 * N], k: &[f64; 2 * N], c: f64| {
        let mut o = *y;
        for (o, k) in o.iter_mut().zip(k) {
            *o += c * k;
        }
        o
    };
    let k1 = rate(g, y, xbar, zbar);
    let k2 = rate(g, &add(y, &k1, 0.5 * s), xbar, zbar);
    let k3 = rate(g, &add(y, &k2, 0.5 * s), xbar, zbar);
    let k4 = rate(g, &add(y, &k3, s), xbar, zbar);
    for i in 0..2 * N {
        y[i] += s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// Catches a per-agent held-input update that reads row `j` of `K` (or `G`) instead of
/// column `j`. The simulator's run is replayed with RK4 (step <= 1e-4): between its
/// recorded events the law with dense `K zbar` and `G xbar`; at each event the sending
/// agent's current value becomes the held one. The final `x` and `z` must agree to 1e-8
/// (they agree to about 1e-10; a row read for the column moves them by about 0.8).
#[test]
fn distributed_rule_with_non_symmetric_explicit_k_matches_a_dense_replay() {
    let sc = scenario(&text(), &[]);
    let run = simulate(&sc);
    assert!(
        run.termination.completed(),
        "{}",
        run.termination.describe()
    );
    let per_layer = |l: Layer| run.events.iter().filter(|e| e.layer == l).count();
    assert!(
        per_layer(Layer::Physical) >= 10 && per_layer(Layer::Auxiliary) >= 10,
        "too few events to test the held inputs: {} physical, {} auxiliary",
        per_layer(Layer::Physical),
        per_layer(Layer::Auxiliary)
    );
    let mut y = [0.0; 2 * N];
    y[..N].copy_from_slice(&X_INIT);
    let mut xbar = X_INIT;
    let mut zbar = [0.0; N];
    let mut t = 0.0;
    let h: f64 = 1e-4;
    let g = g();
    let advance = |y: &mut [f64; 2 * N], t: &mut f64, to: f64, xbar: &[f64; N], zbar: &[f64; N]| {
        while *t < to {
            let s = h.min(to - *t);
            rk4(&g, y, s, xbar, zbar);
            *t = if s == to - *t { to } else { *t + s };
        }
    };
    for e in &run.events {
        let i = e
            .agent
            .expect("the distributed rule sends per agent")
            .index();
        advance(&mut y, &mut t, e.t, &xbar, &zbar);
        match e.layer {
            Layer::Physical => xbar[i] = y[i],
            Layer::Auxiliary => zbar[i] = y[N + i],
        }
    }
    advance(&mut y, &mut t, T_END, &xbar, &zbar);
    let d = max_abs_diff(&run.y_final[..2 * N], &y);
    assert!(
        d < 1e-8,
        "final [x, z] differ by {d:e}: simulator {:?}, dense replay {:?}",
        &run.y_final[..2 * N],
        y
    );
}
