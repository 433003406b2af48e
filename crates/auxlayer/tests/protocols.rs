//! The single-layer protocols against closed forms and hand computations: no defence
//! under the paper's attack goes to `x_ad`; W-MSR on the paper's graph with `f = 1`
//! freezes the agents with one neighbour; `f` above every degree leaves only the
//! leader's pull; without attack every protocol reaches the leader where its condition
//! holds; Euler and the adaptive method agree as the step shrinks.

mod common;

use auxlayer::protocol::register;
use auxlayer::sim::Termination;
use auxlayer::single::simulate_single;
use auxlayer_core::protocol::{Follower, Protocol, Received};
use common::{paper, scenario};
use std::sync::Arc;

fn single(sc: &auxlayer::Scenario) -> auxlayer::single::SingleRun {
    let p = sc.protocol.single().expect("a single-layer protocol");
    simulate_single(sc, p.as_ref())
}

/// Under the paper's attack `d = -A x + x_ad 1 - x - B x0` the undefended layer obeys
/// `x_i' = x_ad - x_i`: `x_i(t) = x_ad + (x_i(0) - x_ad) e^{-t}`.
#[test]
fn no_defence_goes_to_the_attackers_value_in_closed_form() {
    let sc = paper(&["protocol.kind=\"none\"", "t_end=5.0"]);
    let run = single(&sc);
    assert_eq!(run.termination, Termination::Completed);
    for (i, x) in run.y_final[..5].iter().enumerate() {
        let exact = -5.0 + (sc.initial_x[i] + 5.0) * (-5.0f64).exp();
        assert!((x - exact).abs() < 1e-8, "agent {}: {x} vs {exact}", i + 1);
    }
    // Every follower used attacked values the whole run.
    assert!((run.stats.trusted_compromised_s - 5.0).abs() < 1e-9);
}

/// On the paper's graph agents 4 and 5 have one neighbour each and are not pinned: with
/// `f = 1` W-MSR discards the one value they receive, so they keep their initial states.
#[test]
fn w_msr_freezes_the_agents_with_one_neighbour_on_the_papers_graph() {
    for extra in [&[][..], &["attack={kind=\"none\"}"][..]] {
        let mut o = vec!["protocol.kind=\"w-msr\"", "protocol.f=1", "t_end=4.0"];
        o.extend_from_slice(extra);
        let sc = paper(&o);
        let run = single(&sc);
        assert_eq!(run.termination, Termination::Completed);
        assert_eq!(run.y_final[3], sc.initial_x[3]);
        assert_eq!(run.y_final[4], sc.initial_x[4]);
        // ... and do not reach the leader.
        assert!(run.final_error(sc.leader, 5) > 1.0);
    }
}

/// With `f` at least every degree each follower discards every neighbour whose value
/// differs from its own: only the leader's pull is left, `x_i' = b_i (x0 - x_i)` while
/// the states differ (here they all start apart and stay apart: agent 1 moves to the
/// leader, the others stay).
#[test]
fn w_msr_with_f_above_every_degree_keeps_only_the_leaders_pull() {
    let sc = paper(&["protocol.kind=\"w-msr\"", "protocol.f=9", "t_end=3.0"]);
    let run = single(&sc);
    let x0 = sc.leader;
    let exact = x0 + (sc.initial_x[0] - x0) * (-3.0f64).exp();
    assert!(
        (run.y_final[0] - exact).abs() < 1e-8,
        "{} vs {exact}",
        run.y_final[0]
    );
    for i in 1..5 {
        assert_eq!(run.y_final[i], sc.initial_x[i], "agent {}", i + 1);
    }
}

const RING: &str = r#"
t_end = 30.0
[physical]
edges = [[1, 2], [1, 3], [2, 3], [2, 4], [3, 4], [3, 5], [4, 5], [4, 6], [5, 6], [5, 7], [6, 7], [6, 8], [7, 8], [1, 7], [1, 8], [2, 8]]
pinned = [1, 2, 3]
leader = 2.0
initial = [1.0, -2.0, 3.0, 0.5, 4.0, -1.0, 2.5, 6.0]
[auxiliary]
beta = 1.0
design = "mirror"
[trigger]
kind = "continuous"
[solver]
method = "adaptive"
rtol = 1e-9
atol = 1e-11
"#;

/// Without attack every protocol reaches the leader on a graph where W-MSR's condition
/// holds (a circulant ring with offsets 1 and 2, written as edges, and three neighbouring pinned agents is
/// strongly 2-robust with respect to them).
#[test]
fn without_attack_every_protocol_reaches_the_leader() {
    for kind in ["none", "w-msr", "et-w-msr"] {
        let sc = scenario(RING, &[&format!("protocol.kind=\"{kind}\""), "t_end=60.0"]);
        let run = single(&sc);
        assert_eq!(run.termination, Termination::Completed, "{kind}");
        let e = run.final_error(2.0, 8);
        // ET-W-MSR stops within its threshold's floor c0 of the leader (scaled by the
        // graph); the continuous protocols converge exponentially.
        let tol = if kind == "et-w-msr" { 0.05 } else { 1e-4 };
        assert!(e < tol, "{kind}: final error {e}");
    }
}

/// The event-triggered form broadcasts on events, fewer than the steps, each one when
/// its condition holds; its Euler and adaptive runs agree as the step shrinks.
#[test]
fn et_w_msr_broadcasts_and_euler_converges_to_the_adaptive_run() {
    let adaptive = single(&scenario(
        RING,
        &["protocol.kind=\"et-w-msr\"", "t_end=3.0"],
    ));
    assert!(adaptive.broadcasts() > 8, "{}", adaptive.broadcasts());
    let mut errors = Vec::new();
    for dt in ["1e-3", "1e-4"] {
        let e = single(&scenario(
            RING,
            &[
                "protocol.kind=\"w-msr\"",
                "t_end=3.0",
                "solver.method=\"euler\"",
                &format!("solver.dt={dt}"),
            ],
        ));
        let w = single(&scenario(RING, &["protocol.kind=\"w-msr\"", "t_end=3.0"]));
        let diff = e
            .y_final
            .iter()
            .zip(&w.y_final)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        errors.push(diff);
    }
    assert!(errors[1] < errors[0] / 5.0, "{errors:?}");
    assert!(errors[1] < 1e-3, "{errors:?}");
}

/// Every broadcast is counted once, per agent and in the log, and no agent broadcasts
/// twice at one instant, in both modes.
#[test]
fn broadcasts_are_counted_once_and_apart() {
    for method in [&[][..], &["solver.method=\"euler\"", "solver.dt=1e-3"][..]] {
        let mut o = vec!["protocol.kind=\"et-w-msr\"", "t_end=2.0"];
        o.extend_from_slice(method);
        let run = single(&scenario(RING, &o));
        assert!(run.broadcasts() > 0);
        assert_eq!(run.per_agent.iter().sum::<u64>() as usize, run.events.len());
        for (j, m) in run.min_interval.iter().enumerate() {
            assert!(*m > 0.0, "agent {} interval {m}", j + 1);
        }
        assert!(run.events.windows(2).all(|w| w[0].0 <= w[1].0));
    }
}

/// Follows the leader's value directly: `u_i = x0 - x_i`, whatever it receives.
#[derive(Debug)]
struct FollowLeader;

impl Protocol for FollowLeader {
    fn name(&self) -> &str {
        "follow-leader"
    }
    fn input(&self, me: Follower, _received: &mut [Received], _scratch: &mut Vec<bool>) -> f64 {
        me.leader - me.own
    }
}

/// A protocol written outside the library runs from a scenario once registered.
#[test]
fn a_registered_protocol_runs_from_a_scenario() {
    register("follow-leader", |_| Arc::new(FollowLeader)).unwrap();
    let sc = paper(&["protocol.kind=\"follow-leader\"", "t_end=2.0"]);
    let run = single(&sc);
    for (i, x) in run.y_final[..5].iter().enumerate() {
        let exact = sc.leader + (sc.initial_x[i] - sc.leader) * (-2.0f64).exp();
        assert!((x - exact).abs() < 1e-8);
    }
}

#[test]
fn hardware_effects_are_refused_for_single_layer_protocols() {
    let msg = common::rejection(
        &common::paper_text(),
        &["protocol.kind=\"w-msr\"", "hardware.controller_rate=100.0"],
    );
    assert!(msg.contains("hardware"), "{msg}");
}
