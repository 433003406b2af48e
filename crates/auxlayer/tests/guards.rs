//! Numerical trouble stops a run with a diagnosis that names the solver key to change:
//! divergence, runaway event rates and practical Zeno behaviour.

mod common;

use auxlayer::sim::{Termination, EULER_ZENO_STEPS};
use auxlayer::simulate;
use auxlayer::trigger::Layer;
use common::*;

const EULER: &str = "solver={method=\"euler\", dt=1e-5}";

#[test]
fn huge_constant_attack_diverges_past_the_limit() {
    for method in [
        "solver.method=\"adaptive\"",
        "solver={method=\"euler\", dt=1e-3}",
    ] {
        let sc = paper(&[
            method,
            "attack={kind=\"constant\", d=[1e6, 0.0, 0.0, 0.0, 0.0]}",
            "solver.divergence_limit=1e3",
        ]);
        let run = simulate(&sc);
        match run.termination {
            Termination::Diverged {
                t,
                magnitude,
                limit,
            } => {
                assert_eq!(limit, 1e3);
                assert!(magnitude > limit, "{magnitude}");
                assert!(t > 0.0 && t < 0.01, "{method}: diverged at t = {t}");
                assert!(run.t_final <= t);
            }
            ref other => panic!("{method}: expected divergence, got {other:?}"),
        }
        let d = run.termination.describe();
        assert!(d.contains("solver.divergence_limit = 1000"), "{d}");
        assert!(d.starts_with("diverged at t = "), "{d}");
    }
}

#[test]
fn slow_periodic_sampling_of_a_stable_design_diverges() {
    // Lemma 1 makes the continuously coupled system stable, and validation accepts it; sampled
    // every 0.5 s with beta = 5 it is unstable and must stop at the default limit 1e8.
    let cont = paper(&[
        "trigger={kind=\"continuous\"}",
        "auxiliary.beta=5.0",
        "attack={kind=\"none\"}",
    ]);
    assert!(simulate(&cont).termination.completed());
    let sc = paper(&[
        "trigger={kind=\"periodic\", h=0.5}",
        "auxiliary.beta=5.0",
        "attack={kind=\"none\"}",
    ]);
    let run = simulate(&sc);
    match run.termination {
        Termination::Diverged {
            t,
            magnitude,
            limit,
        } => {
            assert_eq!(limit, 1e8);
            assert!(magnitude > 1e8 && t < sc.t_end);
        }
        ref other => panic!("expected divergence, got {other:?}"),
    }
    assert!(run
        .termination
        .describe()
        .contains("solver.divergence_limit"));
    assert!(!run.termination.completed());
}

#[test]
fn max_events_stops_the_run() {
    for method in ["solver.method=\"adaptive\"", EULER] {
        let sc = paper(&[method, "solver.max_events=10"]);
        let run = simulate(&sc);
        match run.termination {
            Termination::TooManyEvents {
                t,
                limit,
                senders,
                busiest,
            } => {
                assert_eq!(limit, 10);
                // The layer-wide rule: one sender per layer; the busiest sent most.
                assert_eq!(senders, 2);
                let count = |l| run.events.iter().filter(|e| e.layer == l).count() as u64;
                let most = count(busiest.0);
                assert_eq!(busiest.1, None);
                assert!(most >= count(busiest.0.other()), "{busiest:?}");
                // Its count includes the initial sample.
                assert_eq!(busiest.2, most, "{busiest:?}");
                // Stops at the first transmission beyond the limit.
                assert_eq!(run.events.len(), 11, "{method}");
                assert_eq!(run.events.last().unwrap().t, t);
                assert_eq!(run.t_final, t);
            }
            ref other => panic!("{method}: expected TooManyEvents, got {other:?}"),
        }
        let d = run.termination.describe();
        assert!(d.contains("solver.max_events = 10"), "{d}");
    }
}

#[test]
fn min_interval_above_natural_intervals_is_practical_zeno() {
    // The paper scenario's smallest auxiliary interval is ~1.2e-3 s, its first auxiliary
    // transmission ~1.17e-3 s after t = 0: a floor of 0.01 s stops the run there.
    for method in ["solver.method=\"adaptive\"", EULER] {
        let sc = paper(&[method, "solver.min_interval=0.01"]);
        let run = simulate(&sc);
        match run.termination {
            Termination::Zeno {
                t,
                layer,
                interval,
                floor,
                ..
            } => {
                assert_eq!(floor, 0.01);
                assert!(interval < floor, "{interval}");
                let last = run.events.last().unwrap();
                assert_eq!((last.t, last.layer), (t, layer));
                assert_eq!(layer, Layer::Auxiliary, "{method}");
                let times = auxlayer::metrics::transmission_times(&run, layer);
                assert_eq!(interval, times[times.len() - 1] - times[times.len() - 2]);
            }
            ref other => panic!("{method}: expected Zeno, got {other:?}"),
        }
        let d = run.termination.describe();
        assert!(
            d.contains("s apart, below solver.min_interval = 0.01 s"),
            "{d}"
        );
        assert!(d.contains("auxiliary"), "{d}");
    }
}

#[test]
fn euler_zeno_at_every_step_names_the_step_size() {
    // Euler with dt = 1e-2 at beta = 5: the physical layer transmits at every step, which
    // the simulator calls practical Zeno at the step size after EULER_ZENO_STEPS steps.
    // The diagnosis must say so (the key to change is solver.dt), not claim an interval
    // below solver.min_interval.
    let sc = paper(&["auxiliary.beta=5.0", "solver={method=\"euler\", dt=1e-2}"]);
    let run = simulate(&sc);
    let Termination::EveryStep { t, layer, dt, .. } = run.termination else {
        panic!("expected EveryStep, got {:?}", run.termination)
    };
    assert_eq!(layer, Layer::Physical);
    assert_eq!(dt, 1e-2);
    assert!((t - EULER_ZENO_STEPS as f64 * 1e-2).abs() < 1e-9, "t = {t}");
    let d = run.termination.describe();
    assert!(
        d.contains("solver.dt"),
        "the diagnosis does not name solver.dt: {d}"
    );
    assert!(
        !d.contains("below solver.min_interval"),
        "the diagnosis must not blame min_interval: {d}"
    );
}

#[test]
fn completed_runs_describe_themselves() {
    let sc = paper(&["t_end=1.0"]);
    let run = simulate(&sc);
    assert_eq!(run.termination, Termination::Completed);
    assert_eq!(run.termination.describe(), "completed");
    assert_eq!(run.t_final, 1.0);
}

/// `solver.max_steps` and `solver.max_wall_s` stop the adaptive step, the general Euler
/// step and the fixed-size Euler loop alike (the last once ignored both: a run at
/// `dt = 1e-8` went on for a minute past `max_wall_s = 2`).
#[test]
fn max_steps_and_max_wall_s_stop_every_loop() {
    let loops = [
        "solver.method=\"adaptive\"",
        "solver={method=\"euler\", dt=1e-5, kernel=\"general\"}",
        "solver={method=\"euler\", dt=1e-5, kernel=\"auto\"}",
    ];
    for method in loops {
        let run = simulate(&paper(&[method, "solver.max_steps=1000"]));
        match run.termination {
            Termination::TooManySteps { t, limit } => {
                assert_eq!(limit, 1000, "{method}");
                assert_eq!(run.stats.steps, 1000, "{method}");
                assert_eq!(run.t_final, t, "{method}");
                assert!(t > 0.0 && t < 20.0, "{method}: {t}");
                if method.contains("euler") {
                    assert!((t - 1000.0 * 1e-5).abs() < 1e-12, "{method}: {t}");
                }
            }
            ref other => panic!("{method}: expected TooManySteps, got {other:?}"),
        }
        let d = run.termination.describe();
        assert!(d.contains("solver.max_steps = 1000"), "{d}");

        // The clock is read every 1024 steps: a limit of a nanosecond stops at the first.
        let run = simulate(&paper(&[method, "solver.max_wall_s=1e-9"]));
        match run.termination {
            Termination::WallTime { t, .. } => {
                assert_eq!(run.stats.steps, 1024, "{method}");
                assert_eq!(run.t_final, t, "{method}");
            }
            ref other => panic!("{method}: expected WallTime, got {other:?}"),
        }
        assert!(run.termination.describe().contains("solver.max_wall_s"));
    }
}

/// The robots under an offset attack of target 1e154: every state stays finite (the
/// inputs saturate), but the attack's norm overflows (three components near 1e154
/// square to more than f64::MAX). The run said "completed" with exit 0 and wrote
/// infinities and nulls; now it ends as an overflow that names the figure.
#[test]
fn an_overflowing_figure_ends_the_run_with_a_diagnosis() {
    let text = include_str!("../../../scenarios/paper-robots-attack.toml");
    let file = auxlayer::scenario::parse_file(
        text,
        std::path::Path::new("robots.toml"),
        &["attack.target=1e154".to_string(), "t_end=1.0".to_string()],
    )
    .unwrap();
    let sc = auxlayer::Scenario::from_file(file, "robots").unwrap();
    let run = simulate(&sc);
    assert!(
        run.y_final.iter().all(|v| v.is_finite()),
        "{:?}",
        run.y_final
    );
    match &run.termination {
        Termination::Overflow { what, value } => {
            assert!(what.contains("||d||"), "{what}");
            assert!(!value.is_finite());
        }
        other => panic!("expected an overflow, got {other:?}"),
    }
    assert!(!run.termination.completed());
    let d = run.termination.describe();
    assert!(d.contains("overflowed double precision"), "{d}");
    // The same attack at a size double precision can square completes.
    let file = auxlayer::scenario::parse_file(
        text,
        std::path::Path::new("robots.toml"),
        &["attack.target=1e6".to_string(), "t_end=1.0".to_string()],
    )
    .unwrap();
    let sc = auxlayer::Scenario::from_file(file, "robots").unwrap();
    assert!(simulate(&sc).termination.completed());
}
