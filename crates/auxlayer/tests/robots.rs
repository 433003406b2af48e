//! The experiment's robots (MODEL.md §9): three unicycles held on concentric circles. Each
//! robot stays on its circle, the robots reach the leader's angular position without an
//! attack, saturation keeps every applied turn rate within its limit, and a controller
//! sampled at a high rate approaches continuous control.

use auxlayer::scenario::{parse_file, TriggerFile};
use auxlayer::{simulate, Run, Scenario};
use std::path::{Path, PathBuf};

fn scenario_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.toml"))
}

/// A shipped robot scenario with `key=value` overrides, optionally with continuous
/// inter-layer coupling in place of its trigger.
fn robots(name: &str, overrides: &[&str], continuous: bool) -> Scenario {
    let path = scenario_path(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let mut file = parse_file(&text, &path, &ov).unwrap_or_else(|e| panic!("parse {name}: {e}"));
    if continuous {
        file.trigger = TriggerFile::Continuous;
    }
    Scenario::from_file(file, name).unwrap_or_else(|e| panic!("validate {name}: {e}"))
}

fn completed(sc: &Scenario) -> Run {
    let run = simulate(sc);
    assert!(
        run.termination.completed(),
        "{}: {}",
        sc.name,
        run.termination.describe()
    );
    run
}

/// Rows are `[x (n), z (n), eta, nu, px_1, py_1, ..., px_n, py_n]`.
fn position(sc: &Scenario, row: &[f64], i: usize) -> (f64, f64) {
    let off = 2 * sc.agents() + 2;
    (row[off + 2 * i], row[off + 2 * i + 1])
}

/// Largest `| ||p_i|| - r_i |` over the recorded rows.
fn radius_error(sc: &Scenario, run: &Run) -> f64 {
    let radii = &sc.robots.as_ref().expect("robots").radii;
    run.trajectory
        .y
        .iter()
        .flat_map(|row| {
            radii.iter().enumerate().map(move |(i, r)| {
                let (px, py) = position(sc, row, i);
                (px.hypot(py) - r).abs()
            })
        })
        .fold(0.0, f64::max)
}

/// The state `x` at a recorded time (the rows of the recording grid are shared by runs
/// with the same `record_dt`).
fn x_at(sc: &Scenario, run: &Run, t: f64) -> Vec<f64> {
    let tr = &run.trajectory;
    let k =
        tr.t.iter()
            .position(|&s| (s - t).abs() <= 1e-9 * (1.0 + t))
            .unwrap_or_else(|| panic!("no row at t = {t}"));
    tr.y[k][..sc.agents()].to_vec()
}

/// Largest `|x_a - x_b|` over the recording grid of two runs.
fn grid_difference(sc: &Scenario, a: &Run, b: &Run) -> f64 {
    let dt = sc.solver.record_dt;
    let steps = (sc.t_end / dt).round() as usize;
    (0..=steps)
        .map(|k| {
            let t = (k as f64 * dt).min(sc.t_end);
            let (xa, xb) = (x_at(sc, a, t), x_at(sc, b, t));
            xa.iter()
                .zip(&xb)
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

#[test]
fn every_shipped_robot_scenario_validates_with_the_papers_setting() {
    for name in [
        "paper-robots-no-attack",
        "paper-robots-attack",
        "paper-robots-saturation",
    ] {
        let sc = robots(name, &[], false);
        let r = sc.robots.as_ref().expect("unicycle dynamics");
        assert_eq!(r.radii, vec![0.5, 0.9, 1.3], "{name}");
        assert_eq!(sc.agents(), 3, "{name}");
        assert_eq!(
            sc.graph.edges().len(),
            3,
            "{name}: all-to-all graph of three"
        );
        assert!(
            (sc.leader - (std::f64::consts::TAU - 0.5)).abs() < 1e-15,
            "{name}"
        );
    }
    assert_eq!(robots("paper-robots-no-attack", &[], false).beta, 1.0);
    assert_eq!(robots("paper-robots-attack", &[], false).beta, 1.25);
}

#[test]
fn each_robot_stays_on_its_circle() {
    for name in [
        "paper-robots-no-attack",
        "paper-robots-attack",
        "paper-robots-saturation",
    ] {
        let sc = robots(name, &[], false);
        let run = completed(&sc);
        let e = radius_error(&sc, &run);
        eprintln!("{name}: largest radius error {e:.3e} m");
        assert!(e < 1e-6, "{name}: radius error {e:.3e}");
        // And the position is the one of the angular position.
        let last = run.trajectory.y.last().unwrap();
        for (i, r) in sc.robots.as_ref().unwrap().radii.iter().enumerate() {
            let (px, py) = position(&sc, last, i);
            let x = last[i];
            assert!(
                (px - r * x.cos()).abs() < 1e-6 && (py - r * x.sin()).abs() < 1e-6,
                "{name}, robot {i}"
            );
        }
    }
}

#[test]
fn without_attack_the_robots_reach_the_leader() {
    // The paper's trigger: consensus up to the bound of Theorem 1 (small here).
    let sc = robots("paper-robots-no-attack", &[], false);
    let run = completed(&sc);
    let n = sc.agents();
    for (i, x) in run.y_final[..n].iter().enumerate() {
        assert!(
            (x - sc.leader).abs() < 0.02,
            "robot {i}: x = {x}, x0 = {}",
            sc.leader
        );
    }
    // Continuous coupling: exact convergence (rate lambda_min(L + B) of the all-to-all graph).
    let sc = robots("paper-robots-no-attack", &[], true);
    let run = completed(&sc);
    for (i, x) in run.y_final[..n].iter().enumerate() {
        assert!(
            (x - sc.leader).abs() < 1e-5,
            "continuous, robot {i}: x = {x}"
        );
    }
}

#[test]
fn saturation_never_lets_a_turn_rate_exceed_its_limit() {
    for (name, overrides) in [
        ("paper-robots-saturation", &[][..]),
        (
            "paper-robots-saturation",
            &["hardware.controller_rate=20.0"][..],
        ),
        ("paper-robots-no-attack", &[][..]),
    ] {
        let sc = robots(name, overrides, false);
        let run = completed(&sc);
        let limit = &sc.robots.as_ref().unwrap().turn_limit;
        let n = sc.agents();
        let tr = &run.trajectory;
        // Applied rate: |x_i(t_k+1) - x_i(t_k)| <= limit_i (t_k+1 - t_k), up to the
        // integration error of x (absolute, so rows very close in time are fine too). The
        // switching instants of the saturation are not located by the integrator, so the
        // dense output there is accurate to about 1e-7 rad rather than rtol |x|.
        let mut fastest = vec![0.0f64; n];
        for k in 1..tr.t.len() {
            let dt = tr.t[k] - tr.t[k - 1];
            assert!(dt > 0.0);
            for i in 0..n {
                let dx = (tr.y[k][i] - tr.y[k - 1][i]).abs();
                assert!(
                    dx <= limit[i] * dt + 1e-6,
                    "{name} {overrides:?}: robot {i} moved {dx:.3e} rad in {dt:.3e} s, over its limit {} rad/s",
                    limit[i]
                );
                if dt >= 1e-3 {
                    fastest[i] = fastest[i].max(dx / dt);
                }
            }
        }
        // The limit is reached (the commanded rates exceed it) but not passed.
        for i in 0..n {
            assert!(
                fastest[i] <= limit[i] * (1.0 + 1e-4),
                "{name}: robot {i}: {} > {}",
                fastest[i],
                limit[i]
            );
        }
        let robot3 = 2;
        assert!(
            (fastest[robot3] - limit[robot3]).abs() < 1e-4 * limit[robot3],
            "{name}: the outer robot runs at its limit {} at some point (fastest {})",
            limit[robot3],
            fastest[robot3]
        );
        assert!(
            run.observed.max_abs_u[robot3] > limit[robot3],
            "{name}: commanded above the limit"
        );
    }
}

#[test]
fn a_large_beta_keeps_the_actuators_saturated() {
    let sc = robots("paper-robots-saturation", &[], false);
    let run = completed(&sc);
    let limit = &sc.robots.as_ref().unwrap().turn_limit;
    for (i, l) in limit.iter().enumerate() {
        let fraction = run.observed.saturated_time[i] / run.t_final;
        assert!(
            fraction > 0.2,
            "robot {i}: saturated {:.1} % of the time",
            100.0 * fraction
        );
        let u = run.observed.max_abs_u[i];
        assert!(u > 10.0 * l, "robot {i}: largest |u| {u}, limit {l}");
    }
    // The paper's beta = 1.25 saturates only while the robots close the initial gap.
    let sc = robots("paper-robots-attack", &[], false);
    let run = completed(&sc);
    for i in 0..sc.agents() {
        let fraction = run.observed.saturated_time[i] / run.t_final;
        assert!(
            fraction < 0.15,
            "beta = 1.25, robot {i}: saturated {:.1} % of the time",
            100.0 * fraction
        );
    }
}

#[test]
fn the_summary_reports_the_saturation() {
    let sc = robots("paper-robots-saturation", &[], false);
    let run = completed(&sc);
    let summary = auxlayer::metrics::summarize(&sc, &run);
    let r = summary
        .robots
        .as_ref()
        .expect("a robot scenario has a robots summary");
    let limits = &sc.robots.as_ref().unwrap().turn_limit;
    assert_eq!(&r.turn_limit, limits);
    #[allow(clippy::needless_range_loop)] // one index across four per-robot arrays
    for i in 0..3 {
        let f = r.saturated_fraction[i];
        assert!(f > 0.2 && f <= 1.0, "robot {i}: saturated fraction {f}");
        assert!(
            r.max_abs_w[i] > limits[i],
            "robot {i}: largest commanded |w| {}",
            r.max_abs_w[i]
        );
        assert!(
            r.max_abs_v[i] > 0.8,
            "robot {i}: largest commanded |v| {}",
            r.max_abs_v[i]
        );
        assert!(
            r.max_radius_error[i] < 1e-6,
            "robot {i}: radius error {}",
            r.max_radius_error[i]
        );
    }
    // The summary serializes under `robots`; other scenarios leave it out.
    let json = serde_json::to_value(&summary).unwrap();
    assert!(json["robots"]["saturated_fraction"].is_array(), "{json}");
    let plain =
        auxlayer::Scenario::from_path(&scenario_path("paper-simulation"), &["t_end=0.5".into()])
            .unwrap();
    let run = completed(&plain);
    let json = serde_json::to_value(auxlayer::metrics::summarize(&plain, &run)).unwrap();
    assert!(json.get("robots").is_none());

    // Without attack and beta = 1, only the initial gap saturates the inner and outer robots.
    let sc = robots("paper-robots-no-attack", &[], false);
    let run = completed(&sc);
    let r = auxlayer::metrics::summarize(&sc, &run).robots.unwrap();
    assert!(
        r.saturated_fraction.iter().all(|f| *f < 0.15),
        "{:?}",
        r.saturated_fraction
    );
    assert!(
        r.saturated_fraction.iter().any(|f| *f > 0.0),
        "{:?}",
        r.saturated_fraction
    );
}

#[test]
fn sampling_at_a_high_rate_approaches_continuous_control() {
    // Continuous inter-layer coupling, so that only the controller's sampling differs.
    for name in ["paper-robots-no-attack", "paper-robots-attack"] {
        let cont = robots(name, &["t_end=20.0"], true);
        let reference = completed(&cont);
        let mut diffs = Vec::new();
        for rate in [20.0, 1000.0] {
            let rate_set = format!("hardware.controller_rate={rate}");
            let sc = robots(name, &["t_end=20.0", &rate_set], true);
            let run = completed(&sc);
            let along = grid_difference(&sc, &run, &reference);
            let n = sc.agents();
            let last: f64 = run.y_final[..n]
                .iter()
                .zip(&reference.y_final[..n])
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            diffs.push((rate, along, last));
        }
        eprintln!("{name}: (rate, largest difference along the run, final difference) {diffs:?}");
        let (_, along20, last20) = diffs[0];
        let (_, along1000, last1000) = diffs[1];
        assert!(
            along1000 < 5e-3,
            "{name}: 1000 Hz differs by {along1000:.3e} rad along the run"
        );
        assert!(
            last1000 < 1e-3,
            "{name}: 1000 Hz final state differs by {last1000:.3e}"
        );
        assert!(along1000 < along20 / 10.0, "{name}: {diffs:?}");
        assert!(last1000 <= last20, "{name}: {diffs:?}");
    }
    // The paper's trigger: the final state at 1000 Hz stays in the same neighbourhood of x0.
    let sc = robots(
        "paper-robots-no-attack",
        &["hardware.controller_rate=1000.0"],
        false,
    );
    let run = completed(&sc);
    for (i, x) in run.y_final[..sc.agents()].iter().enumerate() {
        assert!((x - sc.leader).abs() < 0.02, "1000 Hz, robot {i}: x = {x}");
    }
}

/// `output.agents = [1, 2]` on the robots panicked in the summary (it read the robots'
/// positions at a fixed offset of the full state): the offset is the recorded rows' own,
/// and the radius errors are those of the full recording.
#[test]
fn a_partial_recording_of_the_robots_summarizes_like_the_full_one() {
    let text = include_str!("../../../scenarios/paper-robots-attack.toml");
    let run_with = |extra: &[&str]| {
        let mut ov: Vec<String> = vec!["t_end=2.0".into()];
        ov.extend(extra.iter().map(|s| s.to_string()));
        let f = auxlayer::scenario::parse_file(text, std::path::Path::new("r.toml"), &ov).unwrap();
        let sc = auxlayer::Scenario::from_file(f, "r").unwrap();
        let run = auxlayer::simulate(&sc);
        auxlayer::metrics::summarize(&sc, &run)
    };
    let full = run_with(&[]);
    let part = run_with(&["output.agents=[1, 2]"]);
    let (a, b) = (full.robots.unwrap(), part.robots.unwrap());
    assert_eq!(a.max_radius_error, b.max_radius_error);
    assert!(a.max_radius_error.iter().all(|e| e.is_finite()));
}
