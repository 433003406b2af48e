//! The per-agent ("distributed") dynamic trigger (docs/DISTRIBUTED.md) against the RK4
//! reference of `common/reference.rs` (per-agent `eta_i`, `nu_i`, per-agent conditions, a
//! send updates only the sender's component of the held sample, everyone sends at t = 0
//! uncounted). Ignored until `trigger.kind = "distributed"` exists; the comparison reads
//! the summary's JSON (`events.<layer>.count`, `.min_interval`, `.per_agent` =
//! `[{agent, count, min_interval}]` with 1-based agents, and `final.x`, `final.z`).
//!
//! Tolerances as in `planted_bugs.rs` (simulator at rtol = 1e-10, reference RK4 at
//! h = 1e-4): counts exact, intervals 1e-6, final states 1e-8.

mod common;

use auxlayer::metrics::summarize;
use auxlayer::simulate;
use common::reference::{self, Attack, Side};
use common::*;

const INTERVAL_TOL: f64 = 1e-6;
const STATE_TOL: f64 = 1e-8;

fn distributed(norm: &'static str, split: &'static str, omega: f64, mu: f64) -> TriggerSpec {
    TriggerSpec::Dynamic {
        c1: 0.04,
        c2: 0.04,
        c3: 0.1,
        sigma1: 2.0,
        sigma2: 0.5,
        omega,
        mu,
        eta0: 0.0,
        nu0: 0.0,
        norm,
        split: Some(split),
    }
}

fn close(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => (a - b).abs() <= INTERVAL_TOL,
        _ => false,
    }
}

fn check(what: &str, spec: &Spec) {
    let sc = spec.scenario(&[]);
    let run = simulate(&sc);
    assert!(
        run.termination.completed(),
        "{what}: {}",
        run.termination.describe()
    );
    let json = serde_json::to_value(summarize(&sc, &run)).expect("summary serializes");
    let r = reference::simulate(
        &spec.model(),
        &spec.rule(),
        reference::Options::new(1e-4, spec.t_end),
    );
    let n = spec.x.len();
    for (layer, side) in [("physical", Side::Physical), ("auxiliary", Side::Auxiliary)] {
        let ev = &json["events"][layer];
        let per_agent = r.per_agent(side, n);
        assert_eq!(
            ev["count"].as_u64(),
            Some(r.count(side) as u64),
            "{what}: {layer} count"
        );
        let ref_min = per_agent
            .iter()
            .filter_map(|p| p.1)
            .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.min(v))));
        assert!(
            close(ev["min_interval"].as_f64(), ref_min),
            "{what}: {layer} min_interval {} vs reference {ref_min:?}",
            ev["min_interval"]
        );
        let list = ev["per_agent"]
            .as_array()
            .unwrap_or_else(|| panic!("{what}: events.{layer}.per_agent missing: {ev}"));
        assert_eq!(list.len(), n, "{what}: {layer} per_agent");
        for entry in list {
            let agent = entry["agent"].as_u64().expect("agent") as usize;
            let (count, min) = per_agent[agent - 1];
            assert_eq!(
                entry["count"].as_u64(),
                Some(count as u64),
                "{what}: {layer} agent {agent} count"
            );
            assert!(
                close(entry["min_interval"].as_f64(), min),
                "{what}: {layer} agent {agent} min_interval {} vs reference {min:?}",
                entry["min_interval"]
            );
        }
    }
    let fin = &json["final"];
    for (key, range) in [("x", 0..n), ("z", n..2 * n)] {
        let got: Vec<f64> = fin[key]
            .as_array()
            .expect("final state")
            .iter()
            .map(|v| v.as_f64().expect("number"))
            .collect();
        let d = max_abs_diff(&got, &r.y_final[range]);
        assert!(d <= STATE_TOL, "{what}: final.{key} differs by {d:e}");
    }
    assert!(
        r.events.len() > 3 * n,
        "{what}: only {} reference events",
        r.events.len()
    );
}

/// The reference itself: with a per-agent rule every event names one agent, and the
/// layer counts are the sums of the agents' counts (runs today).
#[test]
fn distributed_reference_is_per_agent() {
    let spec = Spec {
        t_end: 3.0,
        trigger: distributed("frobenius", "equal", 1.0, 0.27775),
        ..Spec::ring(6)
    };
    let r = reference::simulate(
        &spec.model(),
        &spec.rule(),
        reference::Options::new(1e-4, 3.0),
    );
    assert!(r.events.iter().all(|e| e.agent.is_some()));
    for side in [Side::Physical, Side::Auxiliary] {
        let sum: usize = r.per_agent(side, 6).iter().map(|p| p.0).sum();
        assert_eq!(sum, r.count(side));
    }
    // Several agents send (not one agent for the whole layer).
    let senders = r
        .per_agent(Side::Physical, 6)
        .iter()
        .filter(|p| p.0 > 0)
        .count();
    assert!(senders >= 3, "{:?}", r.per_agent(Side::Physical, 6));
    // The comparisons below have enough events to mean something.
    for spec in specs() {
        let r = reference::simulate(
            &spec.model(),
            &spec.rule(),
            reference::Options::new(1e-4, spec.t_end),
        );
        let n = spec.x.len();
        for side in [Side::Physical, Side::Auxiliary] {
            assert!(
                r.count(side) > 2 * n,
                "{:?}: {} events",
                spec.trigger,
                r.count(side)
            );
        }
    }
}

fn specs() -> Vec<Spec> {
    vec![
        Spec {
            t_end: 3.0,
            trigger: distributed("frobenius", "equal", 1.0, 0.27775),
            ..Spec::ring(6)
        },
        Spec {
            t_end: 3.0,
            trigger: distributed("spectral", "per-agent", 0.2, 0.1),
            ..Spec::ring(6)
        },
        Spec {
            t_end: 2.0,
            trigger: distributed("frobenius", "equal", 1.0, 0.27775),
            attack: Attack::Offset { target: -5.0 },
            ..Spec::paper()
        },
        Spec {
            t_end: 2.0,
            trigger: distributed("spectral", "per-agent", 1.0, 0.27775),
            attack: Attack::Offset { target: -5.0 },
            ..Spec::paper()
        },
    ]
}

#[test]

fn distributed_matches_reference_ring_equal_frobenius() {
    check("ring 6, equal, frobenius", &specs()[0]);
}

#[test]

fn distributed_matches_reference_ring_per_agent_spectral() {
    check("ring 6, per-agent, spectral", &specs()[1]);
}

#[test]

fn distributed_matches_reference_paper_graph_equal_frobenius() {
    check("paper graph, equal, frobenius", &specs()[2]);
}

#[test]

fn distributed_matches_reference_paper_graph_per_agent_spectral() {
    check("paper graph, per-agent, spectral", &specs()[3]);
}
