//! Per-agent (distributed) events: the batched rule against the exact (global-restart)
//! reference, O(degree) work per event, recording caps, and the per-agent invariants.
use auxlayer::metrics::summarize;
use auxlayer::{simulate, Scenario};
use proptest::prelude::*;

fn ring(n: usize, extra: &[&str]) -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/bench/ring10-distributed.toml");
    let mut ov = vec![
        format!("physical.graph={{kind=\"ring\", agents={n}}}"),
        "t_end=2.0".to_string(),
    ];
    ov.extend(extra.iter().map(|s| s.to_string()));
    Scenario::from_path(&path, &ov).unwrap()
}

/// On small graphs the batched rule (every agent's first crossing in a step, applied in
/// time order, steps no longer than the shortest interval between two sends of one
/// sender) agrees with the exact rule: counts within 1%, final state within 1e-3.
#[test]
fn batched_per_agent_events_agree_with_the_exact_reference() {
    for n in [6, 10] {
        let exact = simulate(&ring(n, &["solver.agent_events=\"exact\""]));
        let batched = simulate(&ring(n, &["solver.agent_events=\"batched\""]));
        assert!(exact.termination.completed() && batched.termination.completed());
        for li in 0..2 {
            let (a, b): (u64, u64) = (
                exact.senders.count[li].iter().sum(),
                batched.senders.count[li].iter().sum(),
            );
            assert!(a > 500, "n = {n}: only {a} events");
            let rel = (a as f64 - b as f64).abs() / a as f64;
            assert!(rel < 0.01, "n = {n}, layer {li}: exact {a}, batched {b}");
        }
        for (x, y) in exact.y_final.iter().zip(&batched.y_final).take(2 * n) {
            assert!((x - y).abs() < 1e-3, "n = {n}: final states {x} vs {y}");
        }
    }
}

/// An event of agent j changes the held inputs of the agents in column j of G (or K): for
/// the mirror design on a ring that is j and its two neighbours, 3 entries, whatever N.
#[test]
fn an_event_costs_the_degree_of_its_agent_not_n() {
    for n in [10, 40] {
        let run = simulate(&ring(n, &["solver.method=\"euler\"", "solver.dt=1e-3"]));
        let events: u64 = run.senders.count.iter().flatten().sum();
        assert!(events > 100);
        assert_eq!(run.stats.held_updates, 3 * events, "n = {n}");
    }
}

/// `[output] agents`, `record_events = false` and `record_dt` bound the trajectory; the
/// byte cap stops recording, not the run.
#[test]
fn recording_caps_are_respected() {
    let sc = ring(
        12,
        &[
            "output.agents=[2, 5]",
            "output.record_events=false",
            "solver.record_dt=0.1",
        ],
    );
    let run = simulate(&sc);
    let tr = &run.trajectory;
    assert_eq!(tr.columns.agents, vec![1, 4]);
    // 0, 0.1, ..., 2.0: 21 grid rows and nothing else.
    assert_eq!(tr.t.len(), 21);
    // x2, x5, z2, z5, eta2, eta5, nu2, nu5.
    assert!(tr.y.iter().all(|r| r.len() == 8));
    let full = run.y_final.clone();
    assert_eq!(tr.y.last().unwrap()[0], full[1]);
    assert_eq!(tr.y.last().unwrap()[1], full[4]);
    let (header, _) = auxlayer::output::trajectory_columns(&sc, &run);
    assert_eq!(
        header,
        ["t", "x2", "x5", "z2", "z5", "eta2", "eta5", "nu2", "nu5", "d_norm"]
    );
    // A cap of 3 rows' worth of bytes: three rows, then recording stops; the run goes on.
    let capped = simulate(&ring(
        12,
        &["output.max_bytes=1500", "solver.record_dt=0.1"],
    ));
    assert!(capped.termination.completed());
    assert!(capped.trajectory.truncated_at.is_some());
    let row_bytes = 20 * (capped.trajectory.y[0].len() as u64 + 2);
    assert!(capped.trajectory.t.len() as u64 * row_bytes <= 1500);
    assert_eq!(capped.t_final, 2.0);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// Every agent's internal variables stay non-negative, and no agent's interval
    /// between two of its own sends falls below its per-agent Theorem 2 bound.
    #[test]
    fn per_agent_invariants(
        n in 4usize..12,
        omega in 0.002f64..0.05,
        beta in 0.2f64..2.0,
        exact in any::<bool>(),
    ) {
        let mode = if exact { "exact" } else { "batched" };
        let sc = ring(n, &[
            &format!("trigger.omega={omega:?}"),
            &format!("trigger.mu={omega:?}"),
            &format!("auxiliary.beta={beta:?}"),
            &format!("solver.agent_events=\"{mode}\""),
            "t_end=1.0",
        ]);
        let run = simulate(&sc);
        prop_assert!(run.termination.completed(), "{}", run.termination.describe());
        prop_assert!(run.observed.min_internal >= 0.0, "min internal {}", run.observed.min_internal);
        let s = summarize(&sc, &run);
        for ev in [&s.events.physical, &s.events.auxiliary] {
            for a in ev.per_agent.as_ref().unwrap() {
                if let (Some(m), Some(b)) = (a.min_interval, a.miet) {
                    prop_assert!(m >= b * (1.0 - 1e-9), "agent {}: {} below its bound {}", a.agent, m, b);
                }
            }
        }
    }
}
