//! What `trajectory.csv` and `summary.json` hold, per trigger kind: the columns of the
//! recorded agents, the internal variables only for rules that have them (none for
//! static, periodic and continuous), the robots' extra states, and the trigger's name.
//! Each recorded value is compared with the state vector it came from, read through
//! the simulator's named [`Layout`], so an offset error in the row layout fails here.

mod common;

use auxlayer::metrics::summarize;
use auxlayer::model::Layout;
use auxlayer::output::trajectory_columns;
use auxlayer::simulate;
use common::*;
use std::path::Path;

/// The layout of a run's full state vector.
fn layout(sc: &auxlayer::Scenario) -> Layout {
    let n = sc.agents();
    Layout {
        n,
        internal: if sc.trigger.is_per_agent() { n } else { 1 },
        extra: sc.dynamics.extra_dim(),
    }
}

/// The last recorded row, as `trajectory.csv` writes it (the kept entries).
fn last_row(run: &auxlayer::Run, keep: &[usize]) -> Vec<f64> {
    let y = run.trajectory.y.last().expect("a recorded row");
    keep.iter().map(|&k| y[k]).collect()
}

#[test]
fn per_agent_rule_records_each_chosen_agent_s_states_and_internal_variables() {
    let sc = paper(&[
        "trigger.kind=\"distributed\"",
        "t_end=2.0",
        "output.agents=[2, 5]",
    ]);
    let run = simulate(&sc);
    assert!(run.termination.completed());
    let (header, keep) = trajectory_columns(&sc, &run);
    assert_eq!(
        header,
        ["t", "x2", "x5", "z2", "z5", "eta2", "eta5", "nu2", "nu5", "d_norm"]
    );
    let l = layout(&sc);
    let y = &run.y_final;
    let want = [
        y[l.x().start + 1],
        y[l.x().start + 4],
        y[l.z().start + 1],
        y[l.z().start + 4],
        y[l.eta().start + 1],
        y[l.eta().start + 4],
        y[l.nu().start + 1],
        y[l.nu().start + 4],
    ];
    assert_eq!(last_row(&run, &keep), want);
    // The offsets of a recorded row, for callers that read rows directly.
    let c = &run.trajectory.columns;
    let row = run.trajectory.y.last().unwrap();
    assert_eq!(
        (c.n(), c.internal, c.eta(), c.nu(), c.extra_start()),
        (2, 2, 4, 6, 8)
    );
    assert_eq!(row[c.eta()..c.nu()], want[4..6]);
    assert_eq!(row[c.nu()..c.extra_start()], want[6..8]);
    // The internal variables are not all equal (they would be if a column were repeated).
    assert!(want[4] != want[5] && want[6] != want[7], "{want:?}");
    let s = summarize(&sc, &run);
    assert_eq!(s.trigger, "distributed");
    // Each agent's Theorem 2 bound, from its own largest rate |x_i'| (|z_i'|): present,
    // positive, and below the intervals of its own sends.
    for layer in [&s.events.physical, &s.events.auxiliary] {
        let agents = layer.per_agent.as_ref().expect("per-agent counts");
        assert_eq!(agents.len(), 5);
        for a in agents {
            let miet = a
                .miet
                .unwrap_or_else(|| panic!("agent {}: no bound", a.agent));
            assert!(miet > 0.0 && miet.is_finite(), "agent {}: {miet}", a.agent);
            if let Some(m) = a.min_interval {
                assert!(
                    miet <= m,
                    "agent {}: bound {miet} above interval {m}",
                    a.agent
                );
            }
        }
    }
}

#[test]
fn layer_wide_rule_records_eta_and_nu_once() {
    let sc = paper(&["t_end=2.0"]);
    let run = simulate(&sc);
    let (header, keep) = trajectory_columns(&sc, &run);
    let names: Vec<String> = (1..=5)
        .map(|i| format!("x{i}"))
        .chain((1..=5).map(|i| format!("z{i}")))
        .collect();
    assert_eq!(header[1..11], names[..]);
    assert_eq!(header[11..], ["eta", "nu", "d_norm"]);
    let l = layout(&sc);
    let row = last_row(&run, &keep);
    assert_eq!(row[..10], run.y_final[..10]);
    assert_eq!(row[10], run.y_final[l.eta().start]);
    assert_eq!(row[11], run.y_final[l.nu().start]);
    let c = &run.trajectory.columns;
    let y = run.trajectory.y.last().unwrap();
    assert_eq!((c.eta(), c.nu(), c.extra_start()), (10, 11, 12));
    assert_eq!((y[c.eta()], y[c.nu()]), (row[10], row[11]));
    assert!(row[10] > 0.0 && row[11] > 0.0 && row[10] != row[11]);
}

#[test]
fn rules_without_internal_variables_have_no_eta_or_nu_columns() {
    // Static (the paper's appendix set-up), periodic and continuous coupling.
    let cases: [(&str, &[&str]); 3] = [
        (
            "static",
            &[
                "trigger={kind=\"static\", c1=0.04, c2=0.04, c3=0.1, kappa=0.5, eps=1.0, attack_bound=0.0}",
            ],
        ),
        ("periodic", &["trigger={kind=\"periodic\", h=0.01}"]),
        ("continuous", &["trigger={kind=\"continuous\"}"]),
    ];
    for (kind, overrides) in cases {
        let mut o = overrides.to_vec();
        o.push("t_end=1.0");
        let sc = paper(&o);
        let run = simulate(&sc);
        assert!(run.termination.completed(), "{kind}");
        let (header, keep) = trajectory_columns(&sc, &run);
        assert_eq!(header.len(), 12, "{kind}: {header:?}");
        assert!(
            !header
                .iter()
                .any(|h| h.starts_with("eta") || h.starts_with("nu")),
            "{kind}: {header:?}"
        );
        assert_eq!(keep, (0..10).collect::<Vec<_>>(), "{kind}");
        assert_eq!(summarize(&sc, &run).trigger, kind);
    }
}

#[test]
fn robot_rows_hold_the_extra_states_after_the_internal_variables() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-robots-attack.toml");
    let sc = auxlayer::Scenario::from_path(&path, &ov(&["t_end=1.0"])).expect("robot scenario");
    let run = simulate(&sc);
    assert!(run.termination.completed());
    let (header, keep) = trajectory_columns(&sc, &run);
    let l = layout(&sc);
    assert!(l.extra > 0);
    let n = l.n;
    let names = sc.dynamics.extra_names();
    assert_eq!(header[1 + 2 * n..3 + 2 * n], ["eta", "nu"]);
    assert_eq!(header[3 + 2 * n..3 + 2 * n + l.extra], names[..]);
    assert_eq!(header[3 + 2 * n], "px1");
    let row = last_row(&run, &keep);
    assert_eq!(row.len(), 2 * n + 2 + l.extra);
    assert_eq!(
        row[2 * n..2 * n + 2],
        run.y_final[l.eta().start..l.nu().end]
    );
    assert_eq!(row[2 * n + 2..], run.y_final[l.extra()]);
}

/// Rows on the `record_dt` grid: interpolated from the dense output (adaptive), every
/// `record_dt / dt` steps (Euler); the final state last.
#[test]
fn rows_are_recorded_on_the_record_dt_grid_by_both_methods() {
    for method in [
        "solver={method=\"adaptive\", record_dt=0.1}",
        "solver={method=\"euler\", dt=1e-3, record_dt=0.1}",
    ] {
        let sc = paper(&[method, "t_end=2.0", "output.record_events=false"]);
        let run = simulate(&sc);
        assert!(run.termination.completed());
        let t = &run.trajectory.t;
        assert_eq!(t.len(), 21, "{method}: {t:?}");
        for (k, t) in t.iter().enumerate() {
            assert!(
                (t - 0.1 * k as f64).abs() < 1e-9,
                "{method}: row {k} at {t}"
            );
        }
        let last = run.trajectory.y.last().unwrap();
        assert_eq!(last[..10], run.y_final[..10], "{method}");
    }
    // Euler records at steps: every round(record_dt / dt) = round(10.5) = 11 steps when
    // record_dt is not a multiple of dt, at the step's own time (never between steps).
    let sc = paper(&[
        "solver={method=\"euler\", dt=1e-3, record_dt=0.0105}",
        "t_end=0.1",
        "output.record_events=false",
    ]);
    let run = simulate(&sc);
    let t = &run.trajectory.t;
    let want: Vec<f64> = (0..=9)
        .map(|k| (11 * k) as f64 * 1e-3)
        .chain([0.1])
        .collect();
    assert_eq!(t.len(), want.len(), "{t:?}");
    for (a, b) in t.iter().zip(&want) {
        assert!((a - b).abs() < 1e-12, "{t:?}");
    }
}
