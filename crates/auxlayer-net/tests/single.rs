//! Single-layer protocols on the network: one node per physical agent, each applying the
//! protocol to what it hears. Most runs use the in-memory driver (virtual time, every
//! message arriving 0.1 ms of run time after it was sent): deterministic, so the
//! comparisons with the simulator measure the nodes, not the machine's scheduling. One
//! run goes over zenoh on loopback and asserts only what holds whatever the scheduling.

use auxlayer::protocol::register;
use auxlayer_core::protocol::{Follower, Protocol, Received};
use auxlayer_net::config::{load_text, NetScenario};
use auxlayer_net::net::{run_net, run_net_single, NetOptions, SingleNetOutcome};
use serde_json::Value;
use std::path::Path;
use std::sync::Arc;

fn compare(file: &str, overrides: &[&str]) -> NetScenario {
    let path = format!(
        "{}/../../scenarios/compare/{file}",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    load_text(&text, Path::new(&path), "c", &ov).unwrap()
}

fn in_memory(ns: NetScenario) -> (SingleNetOutcome, tempfile::TempDir) {
    let out = tempfile::tempdir().unwrap();
    let opts = NetOptions {
        out: out.path().to_path_buf(),
        split_agents: true,
        in_memory: Some(1e-4),
        ..NetOptions::default()
    };
    (run_net_single(ns, &opts).unwrap(), out)
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn max_abs_x(o: &SingleNetOutcome) -> f64 {
    f(&o.summary["prediction"]["differences"]["max_abs_x"])
}

/// The networked run against the simulator's prediction (Euler steps of the tick) at
/// two link periods, 5 ticks and 1: the nodes use their neighbours' values up to a link
/// period (plus the 0.01 ms latency) old, a delay the prediction does not have, so the
/// final states must move towards the prediction as the link period shrinks, at first
/// order (measured: by 4.7 to 5.7 times for a period 5 times shorter); and both stay
/// under 1% of the leader's value (2), where the attacks reach 25.
fn converges_as_the_link_period_shrinks(file: &str, kind: &str) -> SingleNetOutcome {
    let run = |link_every: &str| {
        let out = tempfile::tempdir().unwrap();
        let opts = NetOptions {
            out: out.path().to_path_buf(),
            split_agents: true,
            in_memory: Some(1e-5),
            ..NetOptions::default()
        };
        let ns = compare(file, &[kind, link_every]);
        run_net_single(ns, &opts).unwrap()
    };
    let (coarse, fine) = (run("network.link_every=5"), run("network.link_every=1"));
    assert!(coarse.run.termination.completed() && fine.run.termination.completed());
    let (d5, d1) = (max_abs_x(&coarse), max_abs_x(&fine));
    assert!(d1 < d5 / 2.5, "{file}: {d1} at 1 tick against {d5} at 5");
    assert!(d5 < 0.02, "{file}: {d5}");
    fine
}

/// W-MSR with f = 1 on a graph strongly 3-robust with respect to its pinned agents
/// trims the Byzantine agent on the network as in the simulator: the followers reach
/// the leader and never keep an attacked value; without defence they follow the
/// attacker's values the whole run.
#[test]
fn w_msr_trims_the_byzantine_agent_on_the_network_as_the_simulator_does() {
    let o =
        converges_as_the_link_period_shrinks("ring10-byzantine.toml", "protocol.kind=\"w-msr\"");
    assert!(o.run.final_error(2.0, 10) < 1e-2);
    assert_eq!(o.run.stats.trusted_compromised_s, 0.0);
    assert!(o.run.stats.link_messages > 0);
    assert_eq!(o.summary["protocol"]["kind"], "w-msr");

    let (none, _dir) = in_memory(compare(
        "ring10-byzantine.toml",
        &["protocol.kind=\"none\""],
    ));
    assert!(none.run.final_error(2.0, 10) > 5.0);
    let trusted = none.run.stats.trusted_compromised_s;
    assert!((trusted - 20.0).abs() < 0.02, "{trusted}");
}

/// Event-triggered W-MSR: each agent puts its state on its links only when its
/// condition holds at a tick; the broadcasts agree with the prediction (Euler steps of
/// the tick, the conditions checked where the nodes check them) agent by agent up to
/// the integration's difference (RK4 between the nodes' ticks, Euler in the
/// prediction): measured 273 against 276.
#[test]
fn event_triggered_w_msr_broadcasts_as_predicted() {
    let (o, _dir) = in_memory(compare(
        "ring10-byzantine.toml",
        &["protocol.kind=\"et-w-msr\""],
    ));
    assert!(o.run.termination.completed());
    let p = &o.summary["prediction"];
    let want = p["simulator"]["events"]["physical"]["count"]
        .as_u64()
        .unwrap();
    let got = o.run.broadcasts();
    assert!(want > 100, "{want}");
    let rel = (got as f64 - want as f64).abs() / want as f64;
    assert!(rel < 0.05, "{got} broadcasts against {want} predicted");
    // The compromised agent 6 never broadcasts (the attacker sends for it).
    assert_eq!(o.run.per_agent[5], 0);
    // Far fewer link messages than one per link period.
    let continuous = (20.0 / 5e-3) as u64 * 60;
    assert!(
        o.run.stats.link_messages < continuous / 5,
        "{}",
        o.run.stats.link_messages
    );
    assert!(f(&p["differences"]["max_abs_x"]) < 1e-2);
}

/// DoS and replay act on the links in flight: W-MSR on the network converges to the
/// simulator's run as the link period shrinks, and so does the undefended layer, which
/// the replay keeps off the leader.
#[test]
fn dos_and_replay_run_on_the_network_as_in_the_simulator() {
    for file in ["ring10-dos.toml", "ring10-replay.toml"] {
        converges_as_the_link_period_shrinks(file, "protocol.kind=\"w-msr\"");
    }
    let o = converges_as_the_link_period_shrinks("ring10-replay.toml", "protocol.kind=\"none\"");
    assert!(
        o.run.final_error(2.0, 10) > 0.1,
        "{}",
        o.run.final_error(2.0, 10)
    );
}

/// A protocol a user writes: each follower goes straight to the leader's value,
/// `u_i = x0 - x_i`, whatever it hears.
#[derive(Debug)]
struct ToTheLeader;

impl Protocol for ToTheLeader {
    fn name(&self) -> &str {
        "to-the-leader"
    }
    fn input(&self, me: Follower, _r: &mut [Received], _s: &mut Vec<bool>) -> f64 {
        me.leader - me.own
    }
}

/// A protocol registered in a test file runs on the network with nothing else changed:
/// every follower obeys `x_i' = x0 - x_i`, so `x_i(t) = x0 + (x_i(0) - x0) e^{-t}`; the
/// nodes integrate with RK4 at a quarter tick, far below the tolerance.
#[test]
fn a_protocol_registered_in_a_test_runs_on_the_network() {
    register("to-the-leader", |_| Arc::new(ToTheLeader)).unwrap();
    let ns = compare(
        "ring10-byzantine.toml",
        &["protocol.kind=\"to-the-leader\"", "t_end=3.0"],
    );
    let x0: Vec<f64> = ns.scenario.initial_x.clone();
    let (o, _dir) = in_memory(ns);
    assert!(o.run.termination.completed());
    for (i, x) in o.run.y_final.iter().enumerate() {
        let exact = 2.0 + (x0[i] - 2.0) * (-3.0f64).exp();
        assert!((x - exact).abs() < 1e-9, "agent {}: {x} vs {exact}", i + 1);
    }
}

/// The layer nodes refuse a single-layer protocol, naming the key, and `run_net_single`
/// an auxiliary one.
#[test]
fn each_entry_refuses_the_other_kind_of_protocol() {
    let out = tempfile::tempdir().unwrap();
    let opts = NetOptions {
        out: out.path().to_path_buf(),
        ..NetOptions::default()
    };
    let e = run_net(
        compare("ring10-dos.toml", &["protocol.kind=\"w-msr\""]),
        &opts,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("protocol.kind") && e.contains("single-layer"),
        "{e}"
    );
    let e = run_net_single(compare("ring10-dos.toml", &[]), &opts)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("protocol.kind") && e.contains("auxiliary"),
        "{e}"
    );
    let local = ["protocol.kind=\"w-msr\"", "network.attack=\"local\""];
    let e = run_net_single(compare("ring10-byzantine.toml", &local), &opts)
        .unwrap_err()
        .to_string();
    assert!(e.contains("network.attack") && e.contains("relay"), "{e}");
}

/// Over zenoh on loopback, what holds whatever the scheduling: the run completes, every
/// link message is accounted for, the attacker relays only the compromised agent's
/// links, and W-MSR keeps the followers far closer to the leader than the attacker's
/// values (25 and -25) would put them.
#[test]
fn w_msr_over_zenoh_completes_and_accounts_for_every_link_message() {
    let ns = compare(
        "ring10-byzantine.toml",
        &["protocol.kind=\"w-msr\"", "t_end=4.0"],
    );
    let out = tempfile::tempdir().unwrap();
    let opts = NetOptions {
        out: out.path().to_path_buf(),
        split_agents: true,
        ..NetOptions::default()
    };
    let o = run_net_single(ns, &opts).unwrap();
    assert!(o.run.termination.completed(), "{:?}", o.run.termination);
    let l = &o.summary["network"]["links"];
    let n = |v: &Value| v.as_u64().unwrap();
    assert!(n(&l["sent"]) >= n(&l["delivered"]) + n(&l["out_of_order"]) + n(&l["lost"]));
    assert_eq!(n(&l["lost"]), 0);
    let a = &o.summary["network"]["attacker"];
    assert!(n(&a["relayed"]) > 0 && n(&a["relayed"]) == n(&a["tampered"]));
    assert!(
        o.run.final_error(2.0, 10) < 1.0,
        "{}",
        o.run.final_error(2.0, 10)
    );
    assert!(o.summary["network"]["auxiliary"].is_null());
}
