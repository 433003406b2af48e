//! Regression tests of the event semantics: Euler with a transport
//! delay, short attack periods, the event at `t_end`, and event accuracy on the true
//! solution at loose tolerances. Each compares with an independent source: the RK4
//! reference of `common/reference.rs`, the adaptive method, or a count by hand.

mod common;

use auxlayer::trigger::Layer;
use auxlayer::{simulate, Run};
use common::reference::{self, Attack, Link, Side};
use common::*;

fn counts(run: &Run) -> (usize, usize) {
    (
        layer_times(run, Layer::Physical).len(),
        layer_times(run, Layer::Auxiliary).len(),
    )
}

/// With `hardware.delay` Euler must converge to the adaptive result.
/// At dt = 1e-6 Euler's event times are within a few dt of the exact ones, so over 5 s
/// (about 550/900 events) the counts agree within 1%; the adaptive run itself agrees
/// with the delay-aware RK4 reference (counts exactly, times 1e-6, state 1e-8: the
/// tolerances of `planted_bugs.rs`, where they are derived).
#[test]
fn euler_with_delay_converges_to_adaptive() {
    let delay = 0.00037;
    let spec = Spec {
        t_end: 5.0,
        hardware: format!("delay = {delay:?}\n"),
        ..Spec::paper()
    };
    let (adaptive, r) =
        assert_matches_reference("adaptive with delay", &spec, 1e-4, delay, 1e-6, 1e-8);
    let euler = simulate(&spec.scenario(&["solver.method=\"euler\"", "solver.dt=1e-6"]));
    assert!(
        euler.termination.completed(),
        "{}",
        euler.termination.describe()
    );
    let (ea, eb) = counts(&euler);
    let (aa, ab) = counts(&adaptive);
    assert_eq!(
        (aa, ab),
        (r.count(Side::Physical), r.count(Side::Auxiliary))
    );
    for (layer, e, a) in [("physical", ea, aa), ("auxiliary", eb, ab)] {
        let rel = (e as f64 - a as f64).abs() / a as f64;
        assert!(
            rel <= 0.01,
            "{layer}: Euler dt = 1e-6 gives {e} events, adaptive {a} ({:.1}% apart)",
            100.0 * rel
        );
    }
}

/// The adaptive method completes on piecewise-constant random attacks
/// with short switching periods (each switch is a breakpoint).
#[test]
fn bounded_random_short_period_completes() {
    for period in ["0.001", "0.01", "0.003", "0.0013"] {
        let attack =
            format!("attack={{kind=\"bounded-random\", bound=2.0, period={period}, seed=1}}");
        let sc = paper(&[&attack]);
        let run = simulate(&sc);
        assert!(
            run.termination.completed(),
            "period {period}: {}",
            run.termination.describe()
        );
        assert_eq!(run.t_final, sc.t_end, "period {period}");
    }
}

/// A transmission at exactly `t_end` changes nothing and is not
/// counted. Periodic, h = 0.1, t_end = 1: events at 0.1, ..., 0.9, i.e. 9 per layer (by
/// hand; the reference agrees), for the adaptive method and Euler.
#[test]
fn periodic_event_at_t_end_not_counted() {
    let spec = Spec {
        t_end: 1.0,
        trigger: TriggerSpec::Periodic { h: 0.1 },
        ..Spec::paper()
    };
    let r = reference::simulate(
        &spec.model(),
        &spec.rule(),
        reference::Options::new(1e-3, 1.0),
    );
    assert_eq!((r.count(Side::Physical), r.count(Side::Auxiliary)), (9, 9));
    for solver in [
        "solver={method=\"adaptive\"}",
        "solver={method=\"euler\", dt=1e-3}",
    ] {
        let run = simulate(&spec.scenario(&[solver]));
        assert!(
            run.termination.completed(),
            "{solver}: {}",
            run.termination.describe()
        );
        assert_eq!(counts(&run), (9, 9), "{solver}: events at {:?}", run.events);
        assert!(
            run.events.iter().all(|e| e.t < 1.0),
            "{solver}: {:?}",
            run.events.last()
        );
    }
}

/// A transmission at exactly `t_end`, for the state-based triggers: take the k-th physical event of a
/// long Euler run (a grid point), rerun with `t_end` set to it. Euler's steps up to there
/// are the same, so the event falls exactly on `t_end` and must not be counted: the
/// layer's count is k - 1.
#[test]
fn state_trigger_event_at_t_end_not_counted() {
    let static_trigger = TriggerSpec::Static {
        c1: 0.02,
        c2: 0.08,
        c3: 0.1,
        kappa: 0.5,
        eps: 1.0,
        attack_bound: 0.0,
        norm: "frobenius",
    };
    for trigger in [Spec::paper().trigger, static_trigger] {
        let spec = Spec {
            t_end: 2.0,
            trigger: trigger.clone(),
            ..Spec::paper()
        }
        .with_solver("method = \"euler\"\ndt = 1e-4\n");
        let long = simulate(&spec.scenario(&[]));
        let times = layer_times(&long, Layer::Physical);
        let k = 10;
        assert!(times.len() > k, "{trigger:?}");
        let t_k = times[k - 1];
        let short = simulate(&spec.scenario(&[&format!("t_end={t_k:?}")]));
        assert!(
            short.termination.completed(),
            "{}",
            short.termination.describe()
        );
        assert_eq!(
            layer_times(&short, Layer::Physical).len(),
            k - 1,
            "{trigger:?}: t_end = {t_k}, events at {:?}",
            &short.events[short.events.len().saturating_sub(3)..]
        );
        assert!(short.events.iter().all(|e| e.t < t_k), "{trigger:?}");
    }
}

/// At loose state tolerances the reported events must still be exact on
/// the true solution. Five agents, fast sinusoidal link attacks (1,000 to 2,300 rad/s).
///
/// How the true `g` is obtained (a "shadow" pass): for each interval between two
/// consecutive reported event instants, start from the simulator's reported state at the
/// first instant (its trajectory row there) with the held samples the simulator holds
/// after it (each layer's reported state at its last event), and integrate the true ODE
/// with the reference's RK4 at 1e-6 s (omega h <= 2.3e-3, local error ~ (omega h)^5 / 120
/// ~ 5e-16 of the oscillation, far below 1e-3 of any threshold) exactly to the next
/// reported instant. There, `|g| / threshold` of each layer that reported an event must be
/// <= 1e-3, and at every RK4 point inside the interval (and at its end for the layers that
/// did not fire) `g / threshold` must be <= 1e-3: no true crossing is missed.
#[test]
fn event_accuracy_at_loose_tolerance() {
    let link = |from, to, bias, amplitude, frequency, phase| Link {
        from,
        to,
        bias,
        amplitude,
        frequency,
        phase,
    };
    let spec = Spec {
        t_end: 1.0,
        attack: Attack::Links(vec![
            link(1, 2, 0.0, 20.0, 1000.0, 0.0),
            link(3, 4, 0.0, 15.0, 2300.0, 0.5),
            link(5, 1, 0.0, 10.0, 1700.0, 1.0),
            link(2, 3, 0.5, 12.0, 1300.0, 0.0),
        ]),
        ..Spec::paper()
    };
    // rtol = 1e-10 checks the shadow pass itself: there the reported events are exact to
    // about 6e-7 of the threshold (observed), so a limit of 1e-5 would expose an error in
    // the shadow's reconstruction of held samples or states.
    let mut report = Vec::new();
    let mut ok = true;
    for (rtol, limit) in [(1e-4, 1e-3), (1e-6, 1e-3), (1e-10, 1e-5)] {
        let sc = spec.scenario(&[&format!("solver.rtol={rtol:?}"), "solver.atol=1e-9"]);
        let run = simulate(&sc);
        assert!(
            run.termination.completed(),
            "{}",
            run.termination.describe()
        );
        assert!(
            run.events.len() > 20,
            "rtol {rtol}: {} events",
            run.events.len()
        );
        let (at_events, between) = shadow(&spec, &run, 1e-6);
        ok &= at_events <= limit && between <= limit;
        report.push(format!(
            "rtol {rtol:e}: {} events, max |g|/thr at events {at_events:.3e}, max g/thr between events {between:.3e} (limit {limit:e})",
            run.events.len()
        ));
    }
    assert!(
        ok,
        "true trigger functions off their thresholds:\n{}",
        report.join("\n")
    );
}

/// The shadow pass of [`event_accuracy_at_loose_tolerance`]: returns the largest
/// `|g| / threshold` of the firing layers at the reported events and the largest
/// `g / threshold` elsewhere.
fn shadow(spec: &Spec, run: &Run, h: f64) -> (f64, f64) {
    let m = spec.model();
    let rule = spec.rule();
    let n = m.n;
    let row_at = |t: f64| -> Vec<f64> {
        let k = run
            .trajectory
            .t
            .iter()
            .rposition(|&r| r == t)
            .unwrap_or_else(|| panic!("no trajectory row at the event time {t}"));
        run.trajectory.y[k][..2 * n + 2].to_vec()
    };
    // Distinct event instants with the layers firing there.
    let mut instants: Vec<(f64, [bool; 2])> = Vec::new();
    for e in &run.events {
        let i = e.layer.index();
        match instants.last_mut() {
            Some((t, f)) if *t == e.t => f[i] = true,
            _ => {
                let mut f = [false; 2];
                f[i] = true;
                instants.push((e.t, f));
            }
        }
    }
    let mut held = reference::initial_held(&m);
    let mut y = reference::initial_state(&m, &rule);
    let mut t0 = 0.0;
    let (mut at_events, mut between) = (0.0_f64, f64::NEG_INFINITY);
    let ends: Vec<(f64, [bool; 2])> = instants
        .iter()
        .copied()
        .chain(std::iter::once((spec.t_end, [false; 2])))
        .collect();
    for (t1, fired) in ends {
        let steps = ((t1 - t0) / h).ceil().max(1.0) as usize;
        let dt = (t1 - t0) / steps as f64;
        let mut ys = y.clone();
        for s in 0..steps {
            ys = reference::rk4(&m, &rule, t0 + s as f64 * dt, &ys, &held, dt);
            for (c, &fires) in fired.iter().enumerate() {
                let (g, thr) = reference::condition(&m, &rule, c, &ys, &held);
                if s + 1 == steps && fires {
                    at_events = at_events.max(g.abs() / thr);
                } else {
                    between = between.max(g / thr);
                }
            }
        }
        if t1 >= spec.t_end {
            break;
        }
        // Continue from the simulator's reported state, with its new held samples.
        y = row_at(t1);
        if fired[0] {
            held.xs.copy_from_slice(&y[..n]);
            held.xbar.copy_from_slice(&y[..n]);
        }
        if fired[1] {
            held.zs.copy_from_slice(&y[n..2 * n]);
            held.zbar.copy_from_slice(&y[n..2 * n]);
        }
        t0 = t1;
    }
    (at_events, between)
}

/// Euler against adaptive with `hardware.delay`, with a sampled controller and measurement noise: the controller
/// holds its input between ticks (200 Hz), with seeded noise on the measured x, and the
/// rules are monitored continuously. Both methods integrate the same piecewise ODE, so
/// Euler's counts converge to the adaptive ones as dt shrinks: the gap at dt = 1e-6 is
/// within 1% and smaller than at dt = 1e-4.
#[test]
fn euler_with_controller_rate_and_noise_converges_to_adaptive() {
    let spec = Spec {
        t_end: 3.0,
        hardware: "controller_rate = 200.0\nmeasurement_noise = 0.01\nnoise_seed = 3\n".into(),
        ..Spec::paper()
    };
    let adaptive = simulate(&spec.scenario(&[]));
    assert!(adaptive.termination.completed());
    let (aa, ab) = counts(&adaptive);
    assert!(aa > 50 && ab > 50, "{aa} / {ab} events");
    let gap = |dt: &str| {
        let e = simulate(&spec.scenario(&["solver.method=\"euler\"", &format!("solver.dt={dt}")]));
        assert!(e.termination.completed(), "{}", e.termination.describe());
        let (ea, eb) = counts(&e);
        ((ea as f64 - aa as f64).abs() / aa as f64).max((eb as f64 - ab as f64).abs() / ab as f64)
    };
    let (coarse, fine) = (gap("1e-4"), gap("1e-6"));
    eprintln!("adaptive {aa} / {ab}; gap at 1e-4 {coarse:e}, at 1e-6 {fine:e}");
    assert!(
        fine <= 0.01,
        "dt = 1e-6: counts {:.2}% from adaptive",
        100.0 * fine
    );
    assert!(
        fine <= coarse,
        "no convergence: {coarse:e} at 1e-4, {fine:e} at 1e-6"
    );
}

/// `[hardware] events = "ticks"`: rules checked only at the controller's ticks (sampled
/// event-triggered control). Every transmission is at a tick, a layer sends at most once
/// per tick, and as the rate grows the counts approach those of continuous monitoring
/// (at 10 kHz within 3%; at 100 Hz a tick sees a condition only after it has held for
/// up to a period, so far fewer events).
#[test]
fn rules_checked_at_ticks_send_only_at_ticks_and_converge_to_continuous_monitoring() {
    let counts = |rate: f64, events: &str| {
        let (_, run, s) = run_paper(&[
            &format!("hardware.controller_rate={rate}"),
            &format!("hardware.events=\"{events}\""),
        ]);
        (run, s.events.physical.count, s.events.auxiliary.count)
    };
    for rate in [100.0, 10_000.0] {
        let (run, px, pz) = counts(rate, "ticks");
        assert!(px > 0 && pz > 0);
        let period = 1.0 / rate;
        let mut seen = std::collections::HashSet::new();
        for e in &run.events {
            let k = (e.t / period).round();
            assert!(
                (e.t - k * period).abs() < 1e-9,
                "{rate} Hz: event at {}",
                e.t
            );
            assert!(
                seen.insert((k as u64, e.layer)),
                "{rate} Hz: two sends at one tick"
            );
        }
        let (_, cx, cz) = counts(rate, "continuous");
        let rel = |a: usize, b: usize| (a as f64 - b as f64).abs() / b as f64;
        if rate >= 10_000.0 {
            assert!(
                rel(px, cx) < 0.03 && rel(pz, cz) < 0.03,
                "{px}/{pz} vs {cx}/{cz}"
            );
        } else {
            assert!(px < cx && pz < cz, "{px}/{pz} vs {cx}/{cz}");
        }
    }
}

/// At the paper's tolerances (rtol = 1e-10) the dense output is already accurate at every
/// event far below `event_rtol`: no step is retried for event accuracy, and the honest
/// residual stays below `event_rtol`. (An overestimating accuracy check would retry
/// steps here for nothing.)
#[test]
fn tight_tolerances_need_no_retries_for_event_accuracy() {
    let (_, run, s) = run_paper(&[]);
    assert_eq!(s.stats.refined, 0, "{:?}", s.stats);
    assert!(run.stats.max_event_residual < 1e-6, "{:?}", run.stats);
    assert!(run.stats.max_event_residual > 0.0, "{:?}", run.stats);
}
