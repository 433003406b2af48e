//! Properties over random inputs: Laplacians of random connected graphs, the Lyapunov
//! matrices of Zhang et al. for random pinned sets, and invariants along random runs of the
//! dynamic trigger (internal variables non-negative, MIET bounds respected, events exactly
//! located and in time order).

mod common;

use auxlayer::design::{pinned_system_matrix, zhang_lyapunov};
use auxlayer::graph::{Generator, Graph};
use auxlayer::metrics::summarize;
use auxlayer::simulate;
use auxlayer::trigger::Layer;
use common::*;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

fn generator() -> impl Strategy<Value = Generator> {
    prop_oneof![
        (1usize..12).prop_map(|agents| Generator::Complete { agents }),
        (1usize..12).prop_map(|agents| Generator::Path { agents }),
        (3usize..12).prop_map(|agents| Generator::Ring { agents }),
        (1usize..12).prop_map(|agents| Generator::Star { agents }),
        (1usize..5, 1usize..5).prop_map(|(rows, cols)| Generator::Grid { rows, cols }),
        (2usize..16, 0.1f64..1.0, any::<u64>())
            .prop_map(|(agents, p, seed)| Generator::ErdosRenyi { agents, p, seed }),
        (2usize..16, 0.2f64..1.0, any::<u64>()).prop_map(|(agents, radius, seed)| {
            Generator::RandomGeometric {
                agents,
                radius,
                seed,
                numbering: Default::default(),
            }
        }),
    ]
}

fn connected(spec: &Generator) -> Option<Graph> {
    let g = Graph::generate(spec, "physical.graph").expect("valid generator");
    g.require_connected("physical.graph").ok().map(|_| g)
}

/// A non-empty pinned set (0-based) from random bits.
fn pinned(n: usize, bits: u64) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).filter(|i| bits >> (i % 64) & 1 == 1).collect();
    if p.is_empty() {
        p.push((bits as usize / 7) % n);
    }
    p
}

fn min_eig(m: &DMatrix<f64>) -> f64 {
    m.clone().symmetric_eigen().eigenvalues.min()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn laplacian_rows_sum_to_zero_and_it_is_psd(spec in generator()) {
        let Some(g) = connected(&spec) else { return Err(TestCaseError::reject("disconnected")) };
        let l = g.laplacian();
        let n = g.len();
        prop_assert_eq!(l.nrows(), n);
        for i in 0..n {
            let row: f64 = l.row(i).iter().sum();
            prop_assert!(row.abs() < 1e-12, "row {} sums to {}", i, row);
            // The diagonal is the degree.
            prop_assert_eq!(l[(i, i)], g.neighbours()[i].len() as f64);
        }
        prop_assert!((&l - l.transpose()).norm() == 0.0);
        let eig = l.clone().symmetric_eigen().eigenvalues;
        let mut e: Vec<f64> = eig.iter().copied().collect();
        e.sort_by(|a, b| a.partial_cmp(b).unwrap());
        prop_assert!(e[0] > -1e-9 * (1.0 + e[n - 1]), "negative eigenvalue {}", e[0]);
        // Connected: zero is a simple eigenvalue (algebraic connectivity > 0).
        if n > 1 {
            prop_assert!(e[1] > 1e-9, "connected graph with algebraic connectivity {}", e[1]);
        }
    }

    #[test]
    fn lyapunov_matrix_has_positive_diagonal(spec in generator(), bits in any::<u64>()) {
        let Some(g) = connected(&spec) else { return Err(TestCaseError::reject("disconnected")) };
        let n = g.len();
        let mut b = DVector::zeros(n);
        for i in pinned(n, bits) {
            b[i] = 1.0;
        }
        let a = pinned_system_matrix(&g.laplacian(), &b);
        let p = zhang_lyapunov("A", &a).map_err(|e| TestCaseError::fail(e.to_string()))?;
        for i in 0..n {
            prop_assert!(p[(i, i)] > 0.0, "P_x[{},{}] = {}", i, i, p[(i, i)]);
            for j in 0..n {
                if i != j {
                    prop_assert_eq!(p[(i, j)], 0.0);
                }
            }
        }
        // A is symmetric here, so chi = zeta and P_x = I; Q_x = -2A is positive definite.
        prop_assert!((&p - DMatrix::identity(n, n)).norm() < 1e-9 * n as f64);
        let q = -(&p * &a + a.transpose() * &p);
        prop_assert!(min_eig(&q) > 0.0);
    }

    #[test]
    fn lyapunov_matrix_of_directed_weighted_pinned_graph(spec in generator(), bits in any::<u64>(), seed in any::<u64>()) {
        // Asymmetric positive weights on a connected graph, non-empty pinning: -A is a
        // non-singular M-matrix, so Zhang et al.'s P is positive diagonal and Q positive definite.
        let Some(g) = connected(&spec) else { return Err(TestCaseError::reject("disconnected")) };
        let n = g.len();
        let mut rng = auxlayer::rng::SplitMix64::new(seed);
        let mut l = DMatrix::zeros(n, n);
        for &(i, j) in g.edges() {
            let (wij, wji) = (0.2 + 2.0 * rng.next_f64(), 0.2 + 2.0 * rng.next_f64());
            l[(i, j)] -= wij;
            l[(i, i)] += wij;
            l[(j, i)] -= wji;
            l[(j, j)] += wji;
        }
        let mut b = DVector::zeros(n);
        for i in pinned(n, bits) {
            b[i] = 0.5 + rng.next_f64();
        }
        let a = pinned_system_matrix(&l, &b);
        let p = zhang_lyapunov("A", &a).map_err(|e| TestCaseError::fail(e.to_string()))?;
        for i in 0..n {
            prop_assert!(p[(i, i)] > 0.0 && p[(i, i)].is_finite(), "P_x[{},{}] = {}", i, i, p[(i, i)]);
        }
        let q = -(&p * &a + a.transpose() * &p);
        let lq = min_eig(&q);
        prop_assert!(lq > 0.0, "Q_x has eigenvalue {}", lq);
    }
}

fn list(v: &[f64]) -> String {
    format!(
        "[{}]",
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn dynamic_trigger_run_invariants(
        beta in 0.2f64..3.0,
        x in proptest::collection::vec(-10.0f64..10.0, 5),
        z in proptest::collection::vec(-5.0f64..5.0, 5),
        omega in 0.05f64..5.0,
        mu in 0.05f64..5.0,
        eta0 in 0.0f64..2.0,
        nu0 in 0.0f64..2.0,
        attacked in any::<bool>(),
        t_end in 0.5f64..1.5,
    ) {
        let o = [
            format!("auxiliary.beta={beta:?}"),
            format!("physical.initial={}", list(&x)),
            format!("auxiliary.initial={}", list(&z)),
            format!("trigger.omega={omega:?}"),
            format!("trigger.mu={mu:?}"),
            format!("trigger.eta0={eta0:?}"),
            format!("trigger.nu0={nu0:?}"),
            format!("t_end={t_end:?}"),
            if attacked { "attack.kind=\"offset\"".to_string() } else { "attack={kind=\"none\"}".to_string() },
        ];
        let o: Vec<&str> = o.iter().map(String::as_str).collect();
        let sc = paper(&o);
        let run = simulate(&sc);
        prop_assert!(run.termination.completed(), "{}", run.termination.describe());
        let n = sc.agents();

        // eta and nu never negative.
        for (t, y) in run.trajectory.t.iter().zip(&run.trajectory.y) {
            prop_assert!(y[2 * n] >= 0.0 && y[2 * n + 1] >= 0.0, "t = {}: eta = {}, nu = {}", t, y[2 * n], y[2 * n + 1]);
        }
        prop_assert!(run.observed.min_internal >= 0.0, "min_internal = {}", run.observed.min_internal);

        // Events exactly located (relative residual of the trigger function on the
        // interpolant): ARCHITECTURE.md says about 1e-13 on the paper scenario; over these
        // random scenarios up to 2.2e-12 is seen, so 1e-11 (it was 1e-8).
        // The estimate on the true solution (interpolant residual plus the embedded error
        // of the condition) is held below solver.event_rtol (default 1e-6) by the step
        // control.
        if !run.events.is_empty() {
            prop_assert!(run.stats.max_interpolant_residual < 1e-11, "max_interpolant_residual = {:e}", run.stats.max_interpolant_residual);
            prop_assert!(run.stats.max_event_residual < 1e-6, "max_event_residual = {:e}", run.stats.max_event_residual);
        }

        // Events in time order, inside the horizon; per layer strictly increasing.
        for w in run.events.windows(2) {
            prop_assert!(w[0].t <= w[1].t, "events out of order: {:?} then {:?}", w[0], w[1]);
        }
        for layer in Layer::BOTH {
            let times = auxlayer::metrics::transmission_times(&run, layer);
            for w in times.windows(2) {
                prop_assert!(w[0] < w[1], "{} events not strictly increasing: {} then {}", layer.name(), w[0], w[1]);
            }
        }
        prop_assert!(run.events.iter().all(|e| e.t > 0.0 && e.t <= sc.t_end));

        // Theorem 2: no two events of a layer closer than its MIET bound.
        let s = summarize(&sc, &run);
        for (name, ev, bound) in [
            ("physical", &s.events.physical, s.bounds.miet_physical),
            ("auxiliary", &s.events.auxiliary, s.bounds.miet_auxiliary),
        ] {
            if ev.count > 0 {
                prop_assert!(bound.is_some_and(|b| b > 0.0), "{}: no MIET bound", name);
                prop_assert_eq!(ev.respects_miet, Some(true), "{}: min interval {:?} below the bound {:?}", name, ev.min_interval, bound);
            }
        }
    }
}
