//! The theorems' conditions and the consensus ellipse, computed here by hand from the
//! paper's formulas (with the design quantities `lmin(Q_x)`, `lmin(Q_z)`, `||P_x||`
//! that `design.rs`'s tests check against the paper) and compared with `theory.rs`:
//! Theorem 1's constraints at a gain where `c1 beta` and `c1 + beta` differ, the static
//! trigger's ellipse (derived from `[lyap_deriF]` with `[event2]`), and the layer constants
//! of the per-agent split when `eps` is given.

mod common;

use auxlayer::number::number;
use auxlayer::theory::{conditions, ellipse};
use common::*;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

/// The ellipse's semi-axes are `g_i = sqrt(total / a_i)`.
fn assert_semi_axes(g: (f64, f64), total: f64, a: (f64, f64)) {
    for (gi, ai) in [(g.0, a.0), (g.1, a.1)] {
        let want = (total / ai).sqrt();
        assert!(close(gi, want), "{gi} vs {want}");
    }
}

fn detail(sc: &auxlayer::Scenario, name: &str) -> (bool, String) {
    let c = conditions(sc, None)
        .into_iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no condition {name:?}"));
    (c.holds, c.detail)
}

/// `||P_x||^2` of the paper's design (the triggers below do not change it).
fn paper_px2() -> f64 {
    let sc = paper(&[]);
    sc.norms.px * sc.norms.px
}

#[test]
fn theorem_1_constraints_and_ellipse_at_beta_2_5() {
    let sc = paper(&["auxiliary.beta=2.5"]);
    let d = &sc.design;
    assert!((d.lmin_qx - 0.309004).abs() < 1e-6, "{}", d.lmin_qx);
    // c3 + c1 beta = 0.1 + 0.04 * 2.5 = 0.2; c2 beta = 0.1.
    let (holds, text) = detail(&sc, "c3 + c1*beta < lmin(Q_x)");
    assert!(holds);
    assert!(
        text.starts_with("c3 + c1*beta = 0.2 vs lmin(Q_x) = 0.309004"),
        "{text}"
    );
    let (holds, text) = detail(&sc, "c2*beta < lmin(Q_z)");
    assert!(holds);
    assert!(
        text.starts_with("c2*beta = 0.1 vs lmin(Q_z) = 0.309004"),
        "{text}"
    );

    // g_i^2 = (Omega + mu + ||P_x||^2 Dbar^2 / c3) / a_i, a_1 = lmin(Q_x) - c3 - c1 beta,
    // a_2 = lmin(Q_z) - c2 beta; Omega = 1, mu = 0.27775 (the scenario), Dbar = 10.
    let px2 = sc.norms.px * sc.norms.px;
    let total = 1.0 + 0.27775 + px2 * 100.0 / 0.1;
    let (a1, a2) = (d.lmin_qx - 0.2, d.lmin_qz - 0.1);
    let (g1, g2) = ellipse(&sc, Some(10.0)).expect("the constraints hold");
    assert_semi_axes((g1, g2), total, (a1, a2));
    // Past the constraint (c3 + c1 beta >= lmin(Q_x) at beta = 6): no ellipse.
    let sc = paper(&["auxiliary.beta=6.0"]);
    let (holds, text) = detail(&sc, "c3 + c1*beta < lmin(Q_x)");
    assert!(
        !holds && text.starts_with("c3 + c1*beta = 0.34 vs"),
        "{text}"
    );
    assert_eq!(ellipse(&sc, Some(10.0)), None);
}

#[test]
fn static_trigger_conditions_and_ellipse() {
    let px2 = paper_px2();
    let (c3, dbar, kappa) = (0.1, 0.5, 0.25);
    let term = px2 * dbar * dbar / c3;
    let eps = 3.0 * term;
    let trigger = format!(
        "trigger={{kind=\"static\", c1=0.04, c2=0.04, c3={c3}, kappa={kappa}, eps={eps}, attack_bound={dbar}}}"
    );
    let sc = paper(&[&trigger]);
    let (holds, text) = detail(&sc, "kappa in (0, 1)");
    assert!(holds, "{text}");
    let (holds, text) = detail(&sc, "eps > ||P_x||^2 Dbar^2 / c3");
    assert!(holds, "{text}");
    assert!(
        text.contains(&format!("||P_x||^2 Dbar^2 / c3 = {}", number(term))),
        "{text}"
    );
    // g_i^2 = (kappa eps + (1 - kappa) ||P_x||^2 Dbar^2 / c3) / ((1 - kappa) a_i).
    let d = &sc.design;
    let total = (kappa * eps + (1.0 - kappa) * term) / (1.0 - kappa);
    let (a1, a2) = (d.lmin_qx - c3 - 0.04, d.lmin_qz - 0.04);
    let (g1, g2) = ellipse(&sc, None).expect("the constraints hold");
    assert_semi_axes((g1, g2), total, (a1, a2));
}

#[test]
fn per_agent_split_with_eps_uses_the_layer_s_constants() {
    let px2 = paper_px2();
    let (c3, dbar, mu) = (0.1, 0.5, 0.2);
    let term = px2 * dbar * dbar / c3;
    let eps = term + 0.3; // each agent's Omega_i = eps - term = 0.3
    let trigger = format!(
        "trigger={{kind=\"distributed\", c1=0.04, c2=0.04, c3={c3}, sigma1=1.0, sigma2=1.0, eps={eps}, attack_bound={dbar}, mu={mu}, split=\"per-agent\"}}"
    );
    let sc = paper(&[&trigger]);
    let n = 5.0;
    let omega_i = eps - term;
    // The layer's eps: the agents' conditions summed, eps + (N - 1) Omega_i.
    let eps_layer = eps + (n - 1.0) * omega_i;
    let (holds, text) = detail(&sc, "eps > ||P_x||^2 Dbar^2 / c3");
    assert!(holds);
    assert!(
        text.starts_with(&format!(
            "eps = {} vs ||P_x||^2 Dbar^2 / c3 = {}",
            number(eps_layer),
            number(term)
        )),
        "{text}"
    );
    // g_i^2 = (N Omega_i + N mu + ||P_x||^2 Dbar^2 / c3) / a_i.
    let d = &sc.design;
    let total = n * omega_i + n * mu + term;
    let (g1, g2) = ellipse(&sc, None).expect("the constraints hold");
    assert!(close(g1, (total / (d.lmin_qx - 0.14)).sqrt()), "{g1}");
    assert!(close(g2, (total / (d.lmin_qz - 0.04)).sqrt()), "{g2}");
    // The split's condition names the ellipse it says N Omega and N mu give, with its
    // numbers: `run` prints the conditions but not the design report's bounds.
    let (_, text) = detail(
        &sc,
        "distributed, split = per-agent: Theorem 1 with N Omega and N mu",
    );
    assert!(
        text.contains(&format!("(g1 = {}, g2 = {})", number(g1), number(g2))),
        "{text}"
    );
    assert!(!text.contains("below"), "{text}");
}

/// Without `attack_bound` and `eps` the ellipse needs a run; the split's condition says
/// so before one and gives the ellipse of the observed attack after it.
#[test]
fn per_agent_split_names_the_ellipse_only_when_it_is_known() {
    let sc = paper(&[
        "trigger={kind=\"distributed\", c1=0.04, c2=0.04, c3=0.1, sigma1=1.0, sigma2=1.0, omega=0.3, mu=0.2, split=\"per-agent\"}",
    ]);
    let name = "distributed, split = per-agent: Theorem 1 with N Omega and N mu";
    let (_, before) = detail(&sc, name);
    assert!(
        before.contains("g1, g2 need attack_bound or a run's observed max ||d||"),
        "{before}"
    );
    let after = conditions(&sc, Some(2.0))
        .into_iter()
        .find(|c| c.name == name)
        .expect("the split's condition")
        .detail;
    let (g1, g2) = ellipse(&sc, Some(2.0)).expect("the constraints hold");
    assert!(
        after.contains(&format!("(g1 = {}, g2 = {})", number(g1), number(g2))),
        "{after}"
    );
}

#[test]
fn theorem_2_coefficients_and_bounds_of_the_dynamic_trigger() {
    // sigma1 = 2, sigma2 = 0.5 and beta = 2.5, so that no factor is 1.
    let sc = paper(&[
        "auxiliary.beta=2.5",
        "trigger.sigma1=2.0",
        "trigger.sigma2=0.5",
    ]);
    let n = &sc.norms;
    let (c1, c2, omega, mu, beta) = (0.04, 0.04, 1.0, 0.27775, 2.5);
    // C_x = (1/2) sqrt(c2 Omega / (beta ||P_z G||^2 + sigma1 c2)), C_z likewise with c1, mu,
    // ||P_x K|| and sigma2.
    let cx = 0.5 * (c2 * omega / (beta * n.pz_g * n.pz_g + 2.0 * c2)).sqrt();
    let cz = 0.5 * (c1 * mu / (beta * n.px_k * n.px_k + 0.5 * c1)).sqrt();
    let (gx, gz) = auxlayer::theory::miet_coefficients(&sc).expect("dynamic");
    assert!(
        close(gx, cx) && close(gz, cz),
        "({gx}, {gz}) vs ({cx}, {cz})"
    );
    let b = auxlayer::theory::miet(&sc, 3.0, 7.0);
    assert!(close(b.physical.unwrap(), cx / 3.0));
    assert!(close(b.auxiliary.unwrap(), cz / 7.0));
    // No motion, no bound (rather than an infinite one).
    let b = auxlayer::theory::miet(&sc, 0.0, 0.0);
    assert_eq!((b.physical, b.auxiliary), (None, None));
}

#[test]
fn static_trigger_bounds_the_appendix_s_and_the_direct_one() {
    let px2 = paper_px2();
    // c1 != c2 and M_x != M_z, so that swapping any pair shows.
    let (c1, c2, c3, dbar, kappa, beta) = (0.03, 0.05, 0.1, 0.5, 0.25, 2.0);
    let eps = 3.0 * px2 * dbar * dbar / c3;
    let trigger = format!(
        "trigger={{kind=\"static\", c1={c1}, c2={c2}, c3={c3}, kappa={kappa}, eps={eps}, attack_bound={dbar}}}"
    );
    let sc = paper(&[&trigger, &format!("auxiliary.beta={beta}")]);
    let n = &sc.norms;
    let omega = eps - px2 * dbar * dbar / c3;
    let (mx, mz) = (3.0, 7.0);
    // a^2 = c2 kappa Omega / (beta ||P_z G||^2), b^2 = c1 kappa Omega / (beta ||P_x K||^2);
    // the appendix: tau >= (a^2 + b^2) / (2 (M_x a + M_z b)); the direct bound:
    // tau >= 1 / sqrt(M_x^2 / a^2 + M_z^2 / b^2).
    let a2 = c2 * kappa * omega / (beta * n.pz_g * n.pz_g);
    let b2 = c1 * kappa * omega / (beta * n.px_k * n.px_k);
    let appendix = (a2 + b2) / (2.0 * (mx * a2.sqrt() + mz * b2.sqrt()));
    let direct = 1.0 / (mx * mx / a2 + mz * mz / b2).sqrt();
    let b = auxlayer::theory::miet(&sc, mx, mz);
    assert!(
        close(b.physical.unwrap(), appendix),
        "{:?} vs {appendix}",
        b.physical
    );
    assert_eq!(b.auxiliary, b.physical);
    assert!(
        close(b.static_direct.unwrap(), direct),
        "{:?} vs {direct}",
        b.static_direct
    );
    let b = auxlayer::theory::miet(&sc, 0.0, 0.0);
    assert_eq!((b.physical, b.static_direct), (None, None));
}
