//! With continuous inter-layer coupling (`trigger.kind = "continuous"`) the two-layer system
//! is linear (affine), so its equilibrium is the solution of a linear system built from the
//! design matrices. The simulated end state must agree with it.
//!
//! `x' = A x + beta K z + B x0 + d(x)`, `z' = H z - beta G x + beta D x0`, with
//! `d(x) = Ad x + d0`: `Ad = -A - I`, `d0 = x_ad 1 - B x0` for the offset attack, `Ad = 0`,
//! `d0 = d` for a constant attack.

mod common;

use auxlayer::{simulate, Scenario};
use common::*;
use nalgebra::{DMatrix, DVector};

const TOL: f64 = 1e-6;

enum Affine {
    None,
    Offset(f64),
    Constant(Vec<f64>),
}

/// The Jacobian `J` and constant `c` of `y' = J y + c`, `y = [x, z]`, from the scenario's design.
fn linear_system(sc: &Scenario, attack: &Affine) -> (DMatrix<f64>, DVector<f64>) {
    let d = &sc.design;
    let n = sc.agents();
    let beta = sc.beta;
    let x0 = sc.leader;
    let ones = DVector::from_element(n, 1.0);
    let (ad, d0) = match attack {
        Affine::None => (DMatrix::zeros(n, n), DVector::zeros(n)),
        Affine::Offset(x_ad) => (-&d.a - DMatrix::identity(n, n), &ones * *x_ad - &d.b * x0),
        Affine::Constant(v) => (DMatrix::zeros(n, n), DVector::from_column_slice(v)),
    };
    let mut j = DMatrix::zeros(2 * n, 2 * n);
    j.view_mut((0, 0), (n, n)).copy_from(&(&d.a + ad));
    j.view_mut((0, n), (n, n)).copy_from(&(&d.k * beta));
    j.view_mut((n, 0), (n, n)).copy_from(&(&d.g * -beta));
    j.view_mut((n, n), (n, n)).copy_from(&d.h);
    let mut c = DVector::zeros(2 * n);
    c.rows_mut(0, n).copy_from(&(&d.b * x0 + d0));
    c.rows_mut(n, n).copy_from(&(&d.d * (beta * x0)));
    (j, c)
}

/// Solves for the equilibrium and checks that the horizon is long enough for the slowest
/// mode to have decayed below the tolerance.
fn equilibrium(sc: &Scenario, attack: &Affine) -> Vec<f64> {
    let (j, c) = linear_system(sc, attack);
    let abscissa = j
        .complex_eigenvalues()
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        abscissa < 0.0,
        "the linear system is not stable: spectral abscissa {abscissa}"
    );
    assert!(
        100.0 * (abscissa * sc.t_end).exp() < 1e-3 * TOL,
        "t_end = {} is too short for the slowest mode (rate {abscissa})",
        sc.t_end
    );
    let y = j.lu().solve(&(-c)).expect("J is invertible");
    y.iter().copied().collect()
}

fn end_state(sc: &Scenario) -> Vec<f64> {
    let run = simulate(sc);
    assert!(
        run.termination.completed(),
        "{}",
        run.termination.describe()
    );
    assert!(run.events.is_empty(), "continuous coupling has no events");
    assert_eq!(run.t_final, sc.t_end);
    run.y_final[..2 * sc.agents()].to_vec()
}

fn check(sc: &Scenario, attack: Affine) -> Vec<f64> {
    let expect = equilibrium(sc, &attack);
    let got = end_state(sc);
    let err = max_abs_diff(&got, &expect);
    assert!(
        err < TOL,
        "end state {got:?}\nequilibrium {expect:?}\nerror {err:e}"
    );
    expect
}

const CONTINUOUS: &[&str] = &["trigger={kind=\"continuous\"}", "solver.record_dt=1.0"];

fn paper_continuous(extra: &[&str]) -> Scenario {
    let mut o: Vec<&str> = CONTINUOUS.to_vec();
    o.extend_from_slice(extra);
    paper(&o)
}

/// A graph design on the paper's physical layer: `G = P_z^-1 K^T P_x` differs from `A`.
fn graph_design_text(attack: &str, beta: f64) -> String {
    format!(
        r#"t_end = 200.0
{PAPER_PHYSICAL}
[auxiliary]
beta = {beta}
design = "graph"
edges = [[1, 2], [2, 3], [3, 4], [4, 5], [5, 1], [1, 3]]
weights = [0.5, 0.0, 0.0, 1.5, 0.0]
initial = [1.0, -1.0, 0.5, 2.0, -3.0]
{attack}
[trigger]
kind = "continuous"
[solver]
record_dt = 1.0
"#
    )
}

#[test]
fn lemma1_no_attack_converges_to_leader_mirror_design() {
    for beta in ["1.0", "2.5"] {
        let b = format!("auxiliary.beta={beta}");
        let sc = paper_continuous(&[
            "attack={kind=\"none\"}",
            "t_end=200.0",
            "auxiliary.initial=[1.0, -2.0, 0.5, 3.0, -1.0]",
            &b,
        ]);
        let y = check(&sc, Affine::None);
        // Lemma 1: the equilibrium is x = x0 1, z = 0.
        let n = sc.agents();
        assert!(max_abs_diff(&y[..n], &vec![sc.leader; n]) < 1e-12, "{y:?}");
        assert!(max_abs_diff(&y[n..], &vec![0.0; n]) < 1e-12, "{y:?}");
    }
}

#[test]
fn lemma1_no_attack_converges_to_leader_graph_design() {
    let sc = scenario(&graph_design_text("", 1.5), &[]);
    assert!(
        max_abs_diff(sc.design.g.as_slice(), sc.design.a.as_slice()) > 1e-3,
        "G should differ from A here"
    );
    let y = check(&sc, Affine::None);
    let n = sc.agents();
    assert!(max_abs_diff(&y[..n], &vec![sc.leader; n]) < 1e-12, "{y:?}");
    assert!(max_abs_diff(&y[n..], &vec![0.0; n]) < 1e-12, "{y:?}");
}

#[test]
fn offset_attack_equilibrium_mirror_design() {
    let mut previous_gap = f64::INFINITY;
    for beta in ["1.0", "2.5", "5.0"] {
        let b = format!("auxiliary.beta={beta}");
        let sc = paper_continuous(&["t_end=200.0", &b]);
        let y = check(&sc, Affine::Offset(-5.0));
        // MODEL.md §8: x0 - x_avg shrinks as beta grows.
        let n = sc.agents();
        let gap = (sc.leader - y[..n].iter().sum::<f64>() / n as f64).abs();
        assert!(
            gap < previous_gap,
            "beta = {beta}: |x0 - x_avg| = {gap} did not shrink from {previous_gap}"
        );
        previous_gap = gap;
    }
}

#[test]
fn offset_attack_equilibrium_graph_design() {
    let sc = scenario(
        &graph_design_text("[attack]\nkind = \"offset\"\ntarget = -5.0\n", 2.0),
        &[],
    );
    check(&sc, Affine::Offset(-5.0));
}

#[test]
fn constant_attack_equilibrium() {
    let d = vec![0.5, -1.0, 2.0, 0.0, 0.3];
    let sc = paper_continuous(&[
        "t_end=200.0",
        "auxiliary.beta=2.0",
        "attack={kind=\"constant\", d=[0.5, -1.0, 2.0, 0.0, 0.3]}",
    ]);
    check(&sc, Affine::Constant(d.clone()));
    let sc = scenario(
        &graph_design_text(
            "[attack]\nkind = \"constant\"\nd = [0.5, -1.0, 2.0, 0.0, 0.3]\n",
            1.0,
        ),
        &[],
    );
    check(&sc, Affine::Constant(d));
}

#[test]
fn without_auxiliary_layer_offset_attack_drives_every_agent_to_target() {
    // MODEL.md §8: beta = 0, x_i' = x_ad - x_i, so every agent converges to x_ad = -5; z decays by H.
    for trigger in ["trigger={kind=\"continuous\"}", "trigger.kind=\"dynamic\""] {
        let sc = paper(&[
            trigger,
            "auxiliary.beta=0.0",
            "t_end=200.0",
            "solver.record_dt=1.0",
            "auxiliary.initial=[1.0, 2.0, -1.0, 0.0, 3.0]",
        ]);
        let run = simulate(&sc);
        assert!(
            run.termination.completed(),
            "{trigger}: {}",
            run.termination.describe()
        );
        let n = sc.agents();
        let err = max_abs_diff(&run.y_final[..n], &[-5.0; 5]);
        assert!(err < TOL, "{trigger}: x = {:?}", &run.y_final[..n]);
        assert!(
            norm(&run.y_final[n..2 * n]) < TOL,
            "{trigger}: z = {:?}",
            &run.y_final[n..2 * n]
        );
        // The closed form holds for the beta = 0 system as well.
        if trigger.contains("continuous") {
            check(&sc, Affine::Offset(-5.0));
        }
    }
}
