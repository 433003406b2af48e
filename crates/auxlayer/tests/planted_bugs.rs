//! Tests that pin the numbers a plausible bug in the core would change, each against an
//! independent source: the RK4 reference of `common/reference.rs` (written from docs/MODEL.md,
//! no simulator code), a hand computation or a closed form. Named after what they protect.
//!
//! Tolerances against the RK4 reference: the simulator runs at rtol = 1e-10,
//! atol = 1e-12 and the reference with RK4 at h = 1e-4 (local error ~ (5 h)^5 / 120, about
//! 3e-20 per step for the paper's fastest eigenvalue near -5.4). On the paper scenario over
//! 5 s (about 1,500 events) the final states agree to about 1e-10 and the reference does
//! not move when its step is halved. Event times agree to about 3e-9 typically and 4e-8 at
//! the worst event (a nearly grazing crossing, where a 1e-10 state difference moves the
//! root by the inverse slope of `g`). So event times are compared at 1e-6 and the final
//! state `[x, z, eta, nu]` at 1e-8 (25x and 100x margins). Every bug below moves them by
//! 1e-4 or more.

mod common;

use auxlayer::integrate::{Dopri5, RootIsolator};
use auxlayer::linalg::MatrixNorm;
use auxlayer::trigger::Layer;
use auxlayer::{simulate, theory};
use common::reference::{self, Attack, Side};
use common::*;

/// Event-time tolerance against the reference (see the module docs).
const TIME_TOL: f64 = 1e-6;
/// Final-state tolerance against the reference (see the module docs).
const STATE_TOL: f64 = 1e-8;
/// RK4 step of the reference.
const H: f64 = 1e-4;

fn dynamic(c1: f64, c2: f64, sigma1: f64, sigma2: f64) -> TriggerSpec {
    dynamic_with(c1, c2, sigma1, sigma2, 1.0, 0.27775, "frobenius")
}

fn dynamic_with(
    c1: f64,
    c2: f64,
    sigma1: f64,
    sigma2: f64,
    omega: f64,
    mu: f64,
    norm: &'static str,
) -> TriggerSpec {
    TriggerSpec::Dynamic {
        c1,
        c2,
        c3: 0.1,
        sigma1,
        sigma2,
        omega,
        mu,
        eta0: 0.0,
        nu0: 0.0,
        norm,
        split: None,
    }
}

/// `eta' = -eta + sigma1 ||e_x||^2` with sigma1 != 1 (every other scenario has sigma1 = 1).
#[test]
fn eta_rate_carries_sigma1() {
    let spec = Spec {
        t_end: 5.0,
        trigger: dynamic(0.04, 0.04, 2.5, 0.5),
        ..Spec::paper()
    };
    assert_matches_reference(
        "sigma1 = 2.5, sigma2 = 0.5",
        &spec,
        H,
        0.0,
        TIME_TOL,
        STATE_TOL,
    );
}

/// `alpha_x = c2 / (beta ||P_z G||^2 + sigma1 c2)` with c1 != c2.
#[test]
fn dynamic_alpha_x_uses_c2() {
    let spec = Spec {
        t_end: 5.0,
        trigger: dynamic(0.02, 0.08, 1.0, 1.0),
        ..Spec::paper()
    };
    assert_matches_reference("c1 = 0.02, c2 = 0.08", &spec, H, 0.0, TIME_TOL, STATE_TOL);
    // And the same with the spectral norm, whose ||A||_2 the reference takes from the
    // eigenvalues of A^T A.
    let spec = Spec {
        trigger: dynamic_with(0.02, 0.08, 1.0, 1.0, 1.0, 0.27775, "spectral"),
        ..spec
    };
    assert_matches_reference("spectral, c1 != c2", &spec, H, 0.0, TIME_TOL, STATE_TOL);
}

fn static_trigger(norm: &'static str) -> TriggerSpec {
    TriggerSpec::Static {
        c1: 0.02,
        c2: 0.08,
        c3: 0.1,
        kappa: 0.5,
        eps: 1.0,
        attack_bound: 0.0,
        norm,
    }
}

/// `[event2]`: `wx = (beta/c2) ||P_z G||^2` weighs `||e_x||^2`, `wz = (beta/c1) ||P_x K||^2`
/// weighs `||e_z||^2`; with c1 != c2 and a design of the auxiliary layer's own graph.
#[test]
fn static_trigger_weights_match_spec_on_graph_design() {
    let spec = Spec {
        t_end: 5.0,
        aux_graph: Some((
            vec![[1, 2], [2, 3], [3, 4], [4, 5], [1, 5]],
            vec![0.5, 0.0, 0.0, 1.0, 0.0],
        )),
        trigger: static_trigger("frobenius"),
        ..Spec::paper()
    };
    let (run, _) =
        assert_matches_reference("static, graph design", &spec, H, 0.0, TIME_TOL, STATE_TOL);
    assert!(run.events.len() > 50, "{} events", run.events.len());
}

/// Forward Euler against the reference's own Euler (MODEL.md's formulas, the simulator's
/// documented step rule): the same post-step event times and the same final state up to
/// rounding. Rounding: ~1e-16 relative per operation over 2e4 steps of a contracting
/// system with |state| < 10 stays below 1e-12 (observed about 1e-14). Events at t_end are
/// left out here (the event at `t_end` has its own test in event_semantics.rs). Runs the fixed-size loop (dynamic
/// trigger) and the general loop (static trigger).
#[test]
fn euler_takes_every_step_like_the_reference_euler() {
    let dt = 1e-4;
    for trigger in [dynamic(0.04, 0.04, 1.0, 1.0), static_trigger("frobenius")] {
        let spec = Spec {
            t_end: 2.0,
            attack: Attack::Constant(vec![0.5, -1.0, 2.0, 0.0, 0.3]),
            trigger: trigger.clone(),
            ..Spec::paper()
        }
        .with_solver(&format!("method = \"euler\"\ndt = {dt:?}\n"));
        let sc = spec.scenario(&[]);
        let run = simulate(&sc);
        assert!(
            run.termination.completed(),
            "{}",
            run.termination.describe()
        );
        assert_eq!(run.stats.steps, 20_000, "{trigger:?}");
        let r = reference::euler(&spec.model(), &spec.rule(), dt, spec.t_end);
        let before_end = |t: f64| t < spec.t_end - 0.5 * dt;
        for (layer, side) in [
            (Layer::Physical, Side::Physical),
            (Layer::Auxiliary, Side::Auxiliary),
        ] {
            let ts: Vec<f64> = layer_times(&run, layer)
                .into_iter()
                .filter(|t| before_end(*t))
                .collect();
            let tr: Vec<f64> = r
                .times(side)
                .into_iter()
                .filter(|t| before_end(*t))
                .collect();
            assert_eq!(ts.len(), tr.len(), "{trigger:?}: {} events", layer.name());
            assert!(!ts.is_empty(), "{trigger:?}");
            let d = max_abs_diff(&ts, &tr);
            assert!(
                d <= 1e-12,
                "{trigger:?}: {} event times differ by {d:e}",
                layer.name()
            );
        }
        let d = max_abs_diff(&run.y_final[..12], &r.y_final[..12]);
        assert!(d <= 1e-12, "{trigger:?}: final state differs by {d:e}");
    }
}

/// Theorem 1 (MODEL.md §6): `g1 = sqrt((eps + mu) / (lmin(Q_x) - c3 - c1 beta))`,
/// `g2 = sqrt((eps + mu) / (lmin(Q_z) - c2 beta))`, by hand for the paper scenario with the
/// paper's eps. With the mirror design and a symmetric A, `P_x = P_z = I` and
/// `Q_x = Q_z = -2 A`, whose smallest eigenvalue is 0.30900 (MODEL.md §8).
#[test]
fn ellipse_semi_axes_by_hand() {
    let (eps, mu, c1, c2, c3, beta) = (186.39439, 0.27775, 0.04, 0.04, 0.1, 1.0);
    let sc = paper(&["trigger.eps=186.39439"]);
    let a = -(reference::laplacian(5, &[[1, 2], [1, 3], [1, 5], [2, 3], [3, 4]])
        + nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&[
            1., 0., 0., 0., 0.,
        ])));
    let lq = reference::lmin(&(-2.0 * a));
    assert!((lq - 0.30900).abs() < 5e-6, "lmin(Q) = {lq}");
    let g1 = ((eps + mu) / (lq - c3 - c1 * beta)).sqrt();
    let g2 = ((eps + mu) / (lq - c2 * beta)).sqrt();
    let (e1, e2) = theory::ellipse(&sc, None).expect("the constraints hold");
    // Both sides are a few floating-point operations on the same inputs (the eigenvalue
    // agrees to ~1e-15): 1e-12 relative.
    assert!((e1 - g1).abs() <= 1e-12 * g1, "g1 = {e1}, by hand {g1}");
    assert!((e2 - g2).abs() <= 1e-12 * g2, "g2 = {e2}, by hand {g2}");
    // Spelled out: g1 = sqrt(186.67214 / 0.16900) = 33.235...
    assert!((g1 - 33.2350).abs() < 1e-3, "{g1}");
}

/// A transport delay (hardware.delay) moves the events and, when long enough, changes
/// their counts; the adaptive run matches the delay-aware reference: samples are delivered
/// `delay` after they are sent, the trigger compares with the value sent, the dynamics use
/// the value delivered. Over 5 s the reference's counts are 558/916 without delay; 558/916
/// with 0.37 ms (event times move by up to 2e-2 s) and 560/925 with 10 ms.
#[test]
fn transport_delay_matches_delay_aware_reference() {
    let base = Spec {
        t_end: 5.0,
        ..Spec::paper()
    };
    let undelayed = reference::simulate(
        &base.model(),
        &base.rule(),
        reference::Options::new(H, base.t_end),
    );
    for delay in [0.00037, 0.01] {
        let spec = Spec {
            hardware: format!("delay = {delay:?}\n"),
            ..base.clone()
        };
        let (_, r) = assert_matches_reference(
            &format!("delay {delay}"),
            &spec,
            H,
            delay,
            TIME_TOL,
            STATE_TOL,
        );
        let (a, b) = (r.times(Side::Physical), undelayed.times(Side::Physical));
        let moved = a.len() != b.len() || max_abs_diff(&a, &b) > 1e3 * TIME_TOL;
        assert!(moved, "delay {delay}: the delay should move the events");
    }
}

/// The spectral norm of the paper's symmetric A is its largest |eigenvalue| (computed here
/// from a symmetric eigendecomposition, not the SVD), and the scenario's norms use it.
#[test]
fn spectral_norm_is_the_largest_eigenvalue_magnitude() {
    let sc = paper(&["trigger.norm=\"spectral\""]);
    let a = sc.design.a.clone();
    let eig = a.clone().symmetric_eigen().eigenvalues;
    let expect = eig.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    // Two decompositions of a 5x5 matrix with entries <= 4: agree to ~1e-14.
    let got = MatrixNorm::Spectral.of(&a);
    assert!((got - expect).abs() <= 1e-12 * expect, "{got} vs {expect}");
    // It is well below the Frobenius norm sqrt(41) = 6.40 here: the bug of computing the
    // Frobenius norm would show.
    assert!(expect < 5.5 && (MatrixNorm::Frobenius.of(&a) - 41f64.sqrt()).abs() < 1e-12);
    // P_x = P_z = I for the mirror design: ||P_x K|| = ||P_z G|| = ||A||_2, ||P_x|| = 1.
    assert!(
        (sc.norms.px_k - expect).abs() <= 1e-12 * expect,
        "{:?}",
        sc.norms
    );
    assert!(
        (sc.norms.pz_g - expect).abs() <= 1e-12 * expect,
        "{:?}",
        sc.norms
    );
    assert!((sc.norms.px - 1.0).abs() <= 1e-12, "{:?}", sc.norms);
}

/// Both layers' conditions cross at the same instant: with beta = 0 the layers decouple,
/// and with `x(0) = x0 1 + z(0)`, equal sigmas and no attack, `x - x0 1` and `z` follow the
/// same ODE, so `g_x = g_z` when `Omega = mu`. Here `mu = Omega (1 + 3e-12)`: the two
/// conditions differ by 3e-12 of the threshold (what rounding in a less symmetric system
/// does), so at the physical root the auxiliary `g` is about -3e-12 of its threshold
/// (outside the 1e-12 "at threshold" slack) while its own root lies about 1e-13 s later
/// (`g' / threshold` is of order 100 per second: events come every ~7 ms), inside the
/// 1e-12 (1 + t) "close root" window. Every event must be one transmission of both layers
/// at one instant (bitwise the same time), with the reference's count; `max_events`
/// bounds the run.
#[test]
fn simultaneous_conditions_transmit_together() {
    let x0 = 7.33861;
    let z = vec![1.0, -2.0, 3.0, -1.0, 2.0];
    let spec = Spec {
        t_end: 10.0,
        beta: 0.0,
        x: z.iter().map(|v| x0 + v).collect(),
        z: z.clone(),
        attack: Attack::None,
        trigger: dynamic_with(
            0.04,
            0.04,
            1.0,
            1.0,
            0.01,
            0.01 * (1.0 + 3e-12),
            "frobenius",
        ),
        ..Spec::paper()
    }
    .with_solver("method = \"adaptive\"\nrtol = 1e-10\natol = 1e-12\nmax_events = 2000\n");
    let sc = spec.scenario(&[]);
    let run = simulate(&sc);
    assert!(
        run.termination.completed(),
        "{}",
        run.termination.describe()
    );
    let (tx, tz) = (
        layer_times(&run, Layer::Physical),
        layer_times(&run, Layer::Auxiliary),
    );
    assert_eq!(tx, tz, "both layers must transmit at the same instants");
    let r = reference::simulate(
        &spec.model(),
        &spec.rule(),
        reference::Options::new(H, spec.t_end),
    );
    assert_eq!(r.times(Side::Physical), r.times(Side::Auxiliary));
    assert_eq!(tx.len(), r.count(Side::Physical), "simulator {tx:?}");
    assert!(tx.len() >= 5, "{} events", tx.len());
    let d = max_abs_diff(&tx, &r.times(Side::Physical));
    assert!(d <= TIME_TOL, "event times differ by {d:e}");
}

fn sampled(iso: &RootIsolator, p: &dyn Fn(f64) -> f64) -> [f64; 9] {
    let mut s = [0.0; 9];
    for (v, &th) in s.iter_mut().zip(iso.nodes()) {
        *v = p(th);
    }
    s
}

/// A polynomial positive only strictly between two sampling nodes: every sample is
/// negative, only the Bernstein convex-hull test sees the crossing.
#[test]
fn root_isolator_finds_a_bump_between_nodes() {
    let iso = RootIsolator::new();
    let nodes = iso.nodes();
    assert!(
        nodes.iter().all(|&t| !(0.55..=0.65).contains(&t)),
        "a node falls in (0.55, 0.65): {nodes:?}"
    );
    // Degree 8, positive exactly on (0.55, 0.65).
    let p = |t: f64| -(t - 0.55) * (t - 0.65) * (1.0 + t.powi(6));
    let s = sampled(&iso, &p);
    assert!(s.iter().all(|&v| v < 0.0), "{s:?}");
    let r = iso.first_root(&s).expect("the bump must be found");
    // Newton on the Bernstein form converges to a few ulps.
    assert!((r - 0.55).abs() < 1e-12, "{r}");
    // A shallow bump: -(t - 0.6)^2 + 1e-4 is positive on (0.59, 0.61), peak 1e-4.
    let q = |t: f64| 1e-4 - (t - 0.6) * (t - 0.6);
    let r = iso
        .first_root(&sampled(&iso, &q))
        .expect("the shallow bump must be found");
    assert!((r - 0.59).abs() < 1e-12, "{r}");
}

/// The order of the dense output, measured: one Dormand-Prince step of h and of h/2 on
/// problems with known solutions; the interpolation error at interior points is
/// O(h^5) (continuous extension of order 4), so halving h divides it by about 32.
#[test]
fn dense_output_order_is_measured_from_two_step_sizes() {
    type Problem = (fn(f64, &[f64], &mut [f64]), fn(f64) -> f64);
    let problems: [Problem; 2] = [
        (|_, y, dy| dy[0] = y[0], f64::exp),
        (|t, y, dy| dy[0] = -2.0 * t * y[0], |t| (-t * t).exp()),
    ];
    for (k, (f, exact)) in problems.iter().enumerate() {
        let err = |h: f64| {
            let mut s = Dopri5::new(1);
            let y = [1.0];
            let mut f = *f;
            f(0.0, &y, &mut s.k[0]);
            s.attempt(&mut f, 0.0, &y, h, 1.0, 1.0);
            s.accept(0.0, &y, h);
            let mut out = [0.0];
            [0.2, 0.4, 0.5, 0.7]
                .iter()
                .map(|&th| {
                    s.dense(th, &mut out);
                    (out[0] - exact(th * h)).abs()
                })
                .fold(0.0, f64::max)
        };
        let (e1, e2) = (err(0.1), err(0.05));
        let order = (e1 / e2).log2();
        // Local interpolation error O(h^5): the measured exponent is at least 5 up to
        // higher-order terms (h = 0.1 and 0.05: y' = y gives 4.9; y' = -2 t y gives 6.0, its
        // h^5 term being small). An error in a dense-output coefficient drops it to 4 or below.
        assert!(
            order > 4.6,
            "problem {k}: errors {e1:e}, {e2:e}, order {order}"
        );
        if k == 0 {
            assert!(order < 5.5, "y' = y: errors {e1:e}, {e2:e}, order {order}");
        }
    }
}

/// ARCHITECTURE.md states the residual `|g| / threshold` of the root on the interpolant
/// is about 1e-13 on the paper scenario (1e-12 allows a factor of ten), and that the
/// estimate on the true solution stays below `solver.event_rtol` (default 1e-6).
#[test]
fn event_residual_on_the_paper_scenario_is_as_documented() {
    let (_, run, _) = run_paper(&[]);
    assert!(!run.events.is_empty());
    assert!(
        run.stats.max_interpolant_residual <= 1e-12,
        "max_interpolant_residual = {:e}",
        run.stats.max_interpolant_residual
    );
    assert!(
        run.stats.max_event_residual <= 1e-6,
        "max_event_residual = {:e}",
        run.stats.max_event_residual
    );
}
