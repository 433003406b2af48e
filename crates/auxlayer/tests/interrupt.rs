//! Ctrl-C ([`auxlayer::sim::INTERRUPT`]) stops a run within one step, whatever the
//! method, the kernel and the size: the general step, the fixed-size Euler loop and the
//! per-agent rule, and a run shorter than the clock's check interval. One test, because
//! the flag is shared by every simulation of the process.

mod common;

use auxlayer::sim::{Event, Observer, Simulator, StepOutcome, Termination, INTERRUPT};
use auxlayer::{simulate, simulate_with, Scenario};
use common::*;
use std::sync::atomic::Ordering;

/// Raises the flag at the first transmission at or after `after`, and remembers its time.
struct RaiseAt {
    after: f64,
    raised: Option<f64>,
}

impl Observer for RaiseAt {
    fn event(&mut self, e: &Event) {
        if self.raised.is_none() && e.t >= self.after {
            self.raised = Some(e.t);
            INTERRUPT.store(true, Ordering::SeqCst);
        }
    }
}

fn ring_per_agent() -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/bench/ring10-distributed.toml");
    Scenario::from_path(&path, &ov(&["t_end=2.0"])).unwrap()
}

/// Steps `sc` past `after`, raises the flag, and requires the very next step to stop the
/// run as interrupted at the time reached.
fn stops_at_the_next_step(what: &str, sc: &Scenario, after: f64) {
    INTERRUPT.store(false, Ordering::SeqCst);
    let mut sim = Simulator::new(sc);
    while sim.t() < after {
        let out = sim.step();
        assert!(
            !matches!(out, StepOutcome::Finished | StepOutcome::Stopped),
            "{what}: ended at t = {} before the flag was raised",
            sim.t()
        );
    }
    let t = sim.t();
    INTERRUPT.store(true, Ordering::SeqCst);
    assert_eq!(
        sim.step(),
        StepOutcome::Stopped,
        "{what}: ran on at t = {t}"
    );
    assert_eq!(sim.t(), t, "{what}");
    let (_, termination, ..) = sim.finish();
    assert_eq!(termination, Termination::Interrupted { t }, "{what}");
}

#[test]
fn ctrl_c_stops_a_run_within_one_step() {
    let euler = "solver={method=\"euler\", dt=1e-5}";
    stops_at_the_next_step("adaptive", &paper(&[]), 0.37);
    stops_at_the_next_step(
        "general Euler",
        &paper(&[euler, "solver.kernel=\"general\""]),
        0.0237,
    );
    stops_at_the_next_step("per-agent", &ring_per_agent(), 0.61);

    // The fixed-size Euler loop runs inside `execute`: the flag is raised by an observer
    // at a transmission, and the run ends at most one step later.
    INTERRUPT.store(false, Ordering::SeqCst);
    let sc = paper(&[euler]);
    let mut obs = RaiseAt {
        after: 0.5,
        raised: None,
    };
    let run = simulate_with(&sc, &mut obs);
    let raised = obs.raised.expect("a transmission after t = 0.5");
    match run.termination {
        Termination::Interrupted { t } => {
            assert!(
                t >= raised && t <= raised + 1e-5 * (1.0 + 1e-9),
                "flag raised at t = {raised}, stopped at t = {t}"
            );
            assert_eq!(run.t_final, t);
        }
        ref other => panic!("fixed Euler loop: expected an interruption, got {other:?}"),
    }

    // A run of 1000 steps, raised before it starts: it does not run at all.
    INTERRUPT.store(true, Ordering::SeqCst);
    let run = simulate(&paper(&["solver={method=\"euler\", dt=1e-3}", "t_end=1.0"]));
    INTERRUPT.store(false, Ordering::SeqCst);
    assert_eq!(run.termination, Termination::Interrupted { t: 0.0 });
}
