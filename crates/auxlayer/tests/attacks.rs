//! Every attack kind runs end to end, and the largest `||d||` in the summary agrees with
//! what the attack can inject.

mod common;

use common::*;
use nalgebra::DVector;

#[test]
fn no_attack_injects_nothing() {
    let (_, run, s) = run_paper(&["attack={kind=\"none\"}"]);
    assert_eq!(s.attack.kind, "none");
    assert_eq!(s.attack.max_norm, 0.0);
    assert_eq!(s.attack.mean_norm, 0.0);
    assert!(run.trajectory.d_norm.iter().all(|&d| d == 0.0));
}

#[test]
fn offset_attack_norm_matches_its_formula_along_the_trajectory() {
    // d = -A x + 1 x_ad - x - B x0, recomputed from the recorded states.
    let (sc, run, s) = run_paper(&["t_end=5.0"]);
    assert_eq!(s.attack.kind, "offset");
    let n = sc.agents();
    let a = &sc.design.a;
    let b = &sc.design.b;
    let mut largest: f64 = 0.0;
    for (y, &dn) in run.trajectory.y.iter().zip(&run.trajectory.d_norm) {
        let x = DVector::from_column_slice(&y[..n]);
        let d = -(a * &x) + DVector::from_element(n, -5.0) - &x - b * sc.leader;
        assert!(
            (d.norm() - dn).abs() <= 1e-9 * (1.0 + dn),
            "recorded ||d|| = {dn}, formula {}",
            d.norm()
        );
        largest = largest.max(d.norm());
    }
    // The summary's maximum is over the right-hand-side evaluations: at least what was
    // recorded at t = 0 (the initial state is evaluated) and close to the recorded maximum.
    assert!(s.attack.max_norm >= run.trajectory.d_norm[0] - 1e-12);
    assert!(
        (s.attack.max_norm - largest).abs() <= 0.05 * largest,
        "summary {} vs recorded {largest}",
        s.attack.max_norm
    );
}

/// `||d||` of the paper's attack for a known state, by hand: over a horizon of 1e-9 s the
/// state is `x(0) = [1, 2, 3, 4, 5]` (it moves by at most max||x'|| 1e-9 < 1e-7), where
/// `A x = [6, 0, -2, -1, -4]`, so `d = -A x + x_ad 1 - x - B x0`
/// `= [-6, 0, 2, 1, 4] + [-6, -7, -8, -9, -10] - [7.33861, 0, 0, 0, 0]`
/// `= [-19.33861, -7, -6, -8, -6]`.
#[test]
fn offset_attack_norm_at_a_known_state_is_hand_computed() {
    let (_, _, s) = run_paper(&["t_end=1e-9"]);
    let expect = norm(&[-19.33861, -7.0, -6.0, -8.0, -6.0]);
    // ||d|| changes at most ||A + I|| ||x'|| t_end < 6 * 30 * 1e-9 over the run.
    assert!(
        (s.attack.max_norm - expect).abs() < 1e-6,
        "max ||d|| = {}, by hand {expect}",
        s.attack.max_norm
    );
}

#[test]
fn constant_attack_norm_is_exactly_its_norm() {
    let d = [0.5, -1.0, 2.0, 0.0, 0.3];
    let (_, run, s) = run_paper(&["attack={kind=\"constant\", d=[0.5, -1.0, 2.0, 0.0, 0.3]}"]);
    assert_eq!(s.attack.kind, "constant");
    let expect = norm(&d);
    assert!(
        (s.attack.max_norm - expect).abs() < 1e-14,
        "{} vs {expect}",
        s.attack.max_norm
    );
    // The mean sums thousands of equal rows: equal up to summation rounding.
    assert!(
        (s.attack.mean_norm - expect).abs() < 1e-12 * expect,
        "{} vs {expect}",
        s.attack.mean_norm
    );
    assert!(run
        .trajectory
        .d_norm
        .iter()
        .all(|&v| (v - expect).abs() < 1e-14));
}

#[test]
fn bounded_random_attack_stays_within_its_bound() {
    for (method, bound) in [
        ("solver.method=\"adaptive\"", 2.0),
        ("solver={method=\"euler\", dt=1e-4}", 0.5),
    ] {
        let a = format!("attack={{kind=\"bounded-random\", bound={bound:?}, period=0.25, seed=7}}");
        let (_, run, s) = run_paper(&[method, &a, "t_end=5.0"]);
        assert_eq!(s.attack.kind, "bounded-random");
        assert!(
            s.attack.max_norm <= bound + 1e-12,
            "{method}: max ||d|| = {} > {bound}",
            s.attack.max_norm
        );
        assert!(
            s.attack.max_norm > 0.5 * bound,
            "{method}: max ||d|| = {} hardly uses the bound",
            s.attack.max_norm
        );
        assert!(run.trajectory.d_norm.iter().all(|&v| v <= bound + 1e-12));
        // Piecewise constant over periods of 0.25 s: the recorded norm takes few values.
        let mut values: Vec<f64> = run.trajectory.d_norm.clone();
        values.sort_by(|a, b| a.partial_cmp(b).unwrap());
        values.dedup();
        assert!(
            values.len() <= 21,
            "{method}: {} distinct norms over 20 periods",
            values.len()
        );
    }
}

#[test]
fn bounded_random_attack_is_seeded() {
    let a1 = "attack={kind=\"bounded-random\", bound=1.0, period=0.5, seed=3}";
    let a2 = "attack={kind=\"bounded-random\", bound=1.0, period=0.5, seed=4}";
    let (_, r1, _) = run_paper(&[a1, "t_end=3.0"]);
    let (_, r1b, _) = run_paper(&[a1, "t_end=3.0"]);
    let (_, r2, _) = run_paper(&[a2, "t_end=3.0"]);
    assert_eq!(r1.y_final, r1b.y_final);
    assert_ne!(r1.y_final, r2.y_final);
}

#[test]
fn sinusoid_attack_stays_within_its_amplitude() {
    // Equal frequencies and phases: ||d(t)|| = ||amplitude|| |sin(2 t)|, which peaks at t = pi/4 + k pi/2.
    let amp = [1.0, -2.0, 0.5, 0.0, 1.5];
    let (_, run, s) = run_paper(&[
        "attack={kind=\"sinusoid\", amplitude=[1.0, -2.0, 0.5, 0.0, 1.5], frequency=[2.0, 2.0, 2.0, 2.0, 2.0], phase=[0.0, 0.0, 0.0, 0.0, 0.0]}",
        "t_end=5.0",
        "solver.record_dt=0.001",
    ]);
    assert_eq!(s.attack.kind, "sinusoid");
    let bound = norm(&amp);
    assert!(
        s.attack.max_norm <= bound + 1e-12,
        "max ||d|| = {} > ||amplitude|| = {bound}",
        s.attack.max_norm
    );
    assert!(
        s.attack.max_norm > 0.99 * bound,
        "max ||d|| = {} never approaches ||amplitude|| = {bound}",
        s.attack.max_norm
    );
    for (t, &dn) in run.trajectory.t.iter().zip(&run.trajectory.d_norm) {
        assert!(
            (dn - bound * (2.0 * t).sin().abs()).abs() < 1e-12,
            "t = {t}: ||d|| = {dn}"
        );
    }
}

#[test]
fn link_attacks_aggregate_at_the_receiver() {
    // 1 -> 2 (0.5) and 3 -> 2 (0.25) add up at agent 2; 2 -> 1 (-1) lands on agent 1, not 2.
    let links = "attack={kind=\"links\", links=[{from=1, to=2, bias=0.5}, {from=3, to=2, bias=0.25}, {from=2, to=1, bias=-1.0}]}";
    let (_, run, s) = run_paper(&[links, "t_end=5.0"]);
    assert_eq!(s.attack.kind, "links");
    let d = [-1.0, 0.75, 0.0, 0.0, 0.0];
    assert!(
        (s.attack.max_norm - norm(&d)).abs() < 1e-14,
        "{} vs {}",
        s.attack.max_norm,
        norm(&d)
    );
    // The same run as the aggregated constant attack.
    let (_, same, _) = run_paper(&[
        "attack={kind=\"constant\", d=[-1.0, 0.75, 0.0, 0.0, 0.0]}",
        "t_end=5.0",
    ]);
    assert!(max_abs_diff(&run.y_final, &same.y_final) < 1e-12);
    assert_eq!(run.events.len(), same.events.len());
}

#[test]
fn sinusoidal_link_attack_is_bounded_by_its_amplitudes() {
    let links = "attack={kind=\"links\", links=[{from=1, to=3, amplitude=2.0, frequency=3.0}, {from=4, to=3, bias=1.0, amplitude=1.0, frequency=3.0, phase=1.0}]}";
    let (_, run, s) = run_paper(&[links, "t_end=5.0", "solver.record_dt=0.001"]);
    // |d_3| <= 2 + 1 + 1.
    assert!(s.attack.max_norm <= 4.0 + 1e-12, "{}", s.attack.max_norm);
    for (t, &dn) in run.trajectory.t.iter().zip(&run.trajectory.d_norm) {
        let expect = (2.0 * (3.0 * t).sin() + 1.0 + (3.0 * t + 1.0).sin()).abs();
        assert!(
            (dn - expect).abs() < 1e-12,
            "t = {t}: ||d|| = {dn}, expected {expect}"
        );
    }
}
