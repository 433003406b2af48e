//! A protocol registered in a test file runs through the Python module's library layer
//! (`auxlayer_py::library`, what `auxlayer.Scenario.run` calls) with nothing else
//! changed: each follower goes straight to the leader's value, `u_i = x0 - x_i`, so
//! `x_i(t) = x0 + (x_i(0) - x0) e^{-t}`.

use auxlayer::protocol::register;
use auxlayer_core::protocol::{Follower, Protocol, Received};
use auxlayer_py::library::Source;
use std::path::Path;
use std::sync::Arc;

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

#[test]
fn a_protocol_registered_in_a_test_runs_from_python() {
    register("to-the-leader", |_| Arc::new(ToTheLeader)).unwrap();
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/compare/ring10-byzantine.toml");
    let source = Source::from_path(&path)
        .unwrap()
        .with_overrides(&["protocol.kind=\"to-the-leader\"".into(), "t_end=3.0".into()]);
    let loaded = source.load().unwrap_or_else(|e| panic!("{e:?}"));
    let run = loaded.run();
    let summary: serde_json::Value = serde_json::from_str(&run.summary_json).unwrap();
    assert_eq!(summary["protocol"]["kind"], "to-the-leader");
    assert_eq!(summary["termination"]["kind"], "completed");
    let width = run.columns.len();
    assert_eq!(run.columns[1], "x1");
    let last = &run.trajectory[(run.rows - 1) * width..run.rows * width];
    assert!((last[0] - 3.0).abs() < 1e-12);
    let initial = [1.0, -2.0, 3.0, 0.5, 4.0, -1.0, 2.5, 6.0, 0.0, 1.5];
    for (i, x0i) in initial.iter().enumerate() {
        let exact = 2.0 + (x0i - 2.0) * (-3.0f64).exp();
        assert!(
            (last[1 + i] - exact).abs() < 1e-7,
            "agent {}: {} vs {exact}",
            i + 1,
            last[1 + i]
        );
    }
}
