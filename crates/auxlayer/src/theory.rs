//! The theorems' conditions and bounds, computed for a scenario and set beside what a run
//! observed: the constraints on `c1, c2, c3` `[lyap_deriF]`, `eps` against the attack bound
//! (Assumption 1), the consensus ellipse of Theorem 1 and the MIET bounds of Theorem 2 and
//! of the appendix.

use crate::scenario::{AttackTerm, Scenario, Split, TriggerParams};
use auxlayer_core::number::number;
use serde::Serialize;

/// Where the distributed rule's claim is derived.
pub const DISTRIBUTED_PROOF: &str = "docs/DISTRIBUTED.md";

/// The constants Theorem 1 holds with, for the layer: `(Omega, mu, eps)`. For the
/// layer-wide dynamic rule and the distributed rule with `split = "equal"` they are the
/// file's; with `split = "per-agent"` the agents' conditions sum to the layer's with
/// `N Omega` and `N mu` (and `eps` grows by `(N - 1)` times the constant that carries the
/// attack term). `None` for other triggers.
pub fn layer_constants(sc: &Scenario) -> Option<(f64, f64, Option<f64>)> {
    match &sc.trigger_params {
        TriggerParams::Dynamic {
            omega,
            mu,
            eps,
            attack_term,
            split,
            ..
        } => Some(match split {
            Some(Split::PerAgent) => {
                let n = sc.agents() as f64;
                let carrier = match attack_term {
                    AttackTerm::Physical => *omega,
                    AttackTerm::Auxiliary => *mu,
                };
                (n * omega, n * mu, eps.map(|e| e + (n - 1.0) * carrier))
            }
            _ => (*omega, *mu, *eps),
        }),
        _ => None,
    }
}

/// One condition of the theory, with the numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Condition {
    /// Short name, e.g. `c3 + c1*beta < lmin(Q_x)`.
    pub name: String,
    /// Whether it holds.
    pub holds: bool,
    /// The numbers.
    pub detail: String,
}

fn cond(name: &str, holds: bool, detail: String) -> Condition {
    Condition {
        name: name.to_string(),
        holds,
        detail,
    }
}

/// The attack bound the theory uses: the designer's `attack_bound` when given, otherwise
/// the largest `||d||` observed (when a run is available).
pub fn effective_attack_bound(sc: &Scenario, observed_max_d: Option<f64>) -> Option<f64> {
    match &sc.trigger_params {
        TriggerParams::Static { attack_bound, .. } => Some(*attack_bound),
        TriggerParams::Dynamic {
            attack_bound: Some(d),
            ..
        } => Some(*d),
        _ => observed_max_d,
    }
}

/// The conditions `run` adds to check's, which need the attack's size along a run
/// (Assumption 1 against `attack_bound`, or `eps` against the observed `max ||d||`).
pub fn observed_only(sc: &Scenario) -> Vec<String> {
    let before: Vec<String> = conditions(sc, None).into_iter().map(|c| c.name).collect();
    conditions(sc, Some(0.0))
        .into_iter()
        .map(|c| c.name)
        .filter(|n| !before.contains(n))
        .collect()
}

/// The conditions of the theorems for this scenario. With `observed_max_d` (after a run)
/// the attack assumption is also checked against what the attack really injected.
pub fn conditions(sc: &Scenario, observed_max_d: Option<f64>) -> Vec<Condition> {
    let d = &sc.design;
    let beta = sc.beta;
    let px2 = sc.norms.px * sc.norms.px;
    let mut out = vec![cond(
        "Lemma 1: K^T P_x = P_z G",
        true,
        format!("||K^T P_x - P_z G||_F = {}", number(d.lemma1_residual)),
    )];
    let (c1, c2, c3) = match &sc.trigger_params {
        TriggerParams::Static { c1, c2, c3, .. } | TriggerParams::Dynamic { c1, c2, c3, .. } => {
            (*c1, *c2, *c3)
        }
        _ => return out,
    };
    // With only bounds on lmin (the sparse path's Lanczos iteration not converged), a
    // condition `x < lmin` fails for certain when `x >= upper` and is undecided otherwise.
    let versus = |lhs: f64, k: usize, value: f64, name: &str| -> (bool, String) {
        match d.lmin_bounds {
            None => (
                lhs < value,
                format!("{} vs {name} = {}", number(lhs), number(value)),
            ),
            Some(b) => {
                let (lo, hi) = b[k];
                if lhs < lo {
                    (
                        true,
                        format!("{} vs {name} >= {} (bounds only)", number(lhs), number(lo)),
                    )
                } else if lhs >= hi {
                    (
                        false,
                        format!(
                            "{} vs {name} <= {} (an upper bound: fails for certain)",
                            number(lhs),
                            number(hi)
                        ),
                    )
                } else {
                    (false, format!("could not decide: {} vs {} < {name} <= {} (the Lanczos iteration did not converge within its cap)", number(lhs), number(lo), number(hi)))
                }
            }
        }
    };
    let (h1, t1) = versus(c3 + c1 * beta, 0, d.lmin_qx, "lmin(Q_x)");
    out.push(cond(
        "c3 + c1*beta < lmin(Q_x)",
        h1,
        format!("c3 + c1*beta = {t1}"),
    ));
    let (h2, t2) = versus(c2 * beta, 1, d.lmin_qz, "lmin(Q_z)");
    out.push(cond("c2*beta < lmin(Q_z)", h2, format!("c2*beta = {t2}")));
    let eps = match &sc.trigger_params {
        TriggerParams::Static {
            eps,
            attack_bound,
            omega,
            kappa,
            ..
        } => {
            out.push(cond(
                "kappa in (0, 1)",
                *kappa > 0.0 && *kappa < 1.0,
                format!("kappa = {}", number(*kappa)),
            ));
            out.push(cond(
                "eps > ||P_x||^2 Dbar^2 / c3",
                *omega > 0.0,
                format!(
                    "eps = {} vs ||P_x||^2 Dbar^2 / c3 = {} (Dbar = attack_bound = {})",
                    number(*eps),
                    number(px2 * attack_bound * attack_bound / c3),
                    number(*attack_bound)
                ),
            ));
            Some(*eps)
        }
        TriggerParams::Dynamic {
            attack_bound,
            omega,
            mu,
            attack_term,
            split,
            ..
        } => {
            let n = sc.agents();
            let (omega_l, mu_l, eps_l) = layer_constants(sc).expect("dynamic");
            match split {
                None => {}
                Some(Split::Equal) => out.push(cond(
                    "distributed, split = equal: Theorem 1 with the layer's constants",
                    true,
                    format!(
                        "Omega_i = Omega / N = {}, mu_i = mu / N = {}, eta_i(0) = eta0 / N, nu_i(0) = nu0 / N (N = {n}): the N agents' conditions sum to the layer's, so Theorem 1 holds with Omega = {}, mu = {} ({DISTRIBUTED_PROOF})",
                        number(omega / n as f64),
                        number(mu / n as f64),
                        number(*omega),
                        number(*mu)
                    ),
                )),
                Some(Split::PerAgent) => out.push(cond(
                    "distributed, split = per-agent: Theorem 1 with N Omega and N mu",
                    true,
                    format!(
                        "Omega_i = Omega = {}, mu_i = mu = {} for each of the N = {n} agents: the agents' conditions sum to the layer's with N Omega = {}, N mu = {}, the constants of the conditions on Omega, mu and eps and of Theorem 1's ellipse ({}) ({DISTRIBUTED_PROOF})",
                        number(*omega),
                        number(*mu),
                        number(omega_l),
                        number(mu_l),
                        match ellipse(sc, observed_max_d) {
                            Some((g1, g2)) => format!("g1 = {}, g2 = {}", number(g1), number(g2)),
                            None => "g1, g2 need attack_bound or a run's observed max ||d||".into(),
                        }
                    ),
                )),
            }
            let carrier = match (attack_term, split) {
                (AttackTerm::Physical, Some(Split::PerAgent)) => ("N Omega", omega_l),
                (AttackTerm::Auxiliary, Some(Split::PerAgent)) => ("N mu", mu_l),
                (AttackTerm::Physical, _) => ("Omega", *omega),
                (AttackTerm::Auxiliary, _) => ("mu", *mu),
            };
            out.push(cond(
                &format!("{} > 0", carrier.0),
                carrier.1 > 0.0,
                format!("{} = {}", carrier.0, number(carrier.1)),
            ));
            let eps = &eps_l;
            if let (Some(e), Some(db)) = (eps, attack_bound) {
                out.push(cond(
                    "eps > ||P_x||^2 Dbar^2 / c3",
                    *e > px2 * db * db / c3,
                    format!(
                        "eps = {} vs ||P_x||^2 Dbar^2 / c3 = {} (Dbar = attack_bound = {})",
                        number(*e),
                        number(px2 * db * db / c3),
                        number(*db)
                    ),
                ));
            }
            *eps
        }
        _ => None,
    };
    if let Some(obs) = observed_max_d {
        match effective_attack_bound(sc, None) {
            Some(db) => out.push(cond(
                "Assumption 1: ||d|| <= attack_bound along the run",
                obs <= db,
                format!(
                    "observed max ||d|| = {} vs attack_bound = {}",
                    number(obs),
                    number(db)
                ),
            )),
            None => {
                if let Some(e) = eps {
                    out.push(cond(
                        "eps > ||P_x||^2 max||d||^2 / c3 (observed attack)",
                        e > px2 * obs * obs / c3,
                        format!(
                            "eps = {} vs ||P_x||^2 max||d||^2 / c3 = {} (observed max ||d|| = {}); the eps stated allows ||d|| up to {}",
                            number(e),
                            number(px2 * obs * obs / c3),
                            number(obs),
                            number((e * c3 / px2).sqrt())
                        ),
                    ));
                }
            }
        }
    }
    out
}

/// Semi-axes `(g1, g2)` of the consensus ellipse `||xt||^2/g1^2 + ||z||^2/g2^2 < 1`.
///
/// Dynamic trigger (Theorem 1): `g_i^2 = (Omega + mu + ||P_x||^2 Dbar^2 / c3) / a_i`, which is
/// `(eps + mu) / a_i` in the paper's form; when `eps` is stated beside `Omega`, that `eps`
/// is used. Static trigger (derived from `[lyap_deriF]` with `[event2]`):
/// `g_i^2 = (kappa eps + (1 - kappa) ||P_x||^2 Dbar^2 / c3) / ((1 - kappa) a_i)`.
/// Here `a_1 = lmin(Q_x) - c3 - c1 beta`, `a_2 = lmin(Q_z) - c2 beta`. `None` when a
/// constraint fails or the attack bound is unknown.
pub fn ellipse(sc: &Scenario, observed_max_d: Option<f64>) -> Option<(f64, f64)> {
    let d = &sc.design;
    let beta = sc.beta;
    let px2 = sc.norms.px * sc.norms.px;
    let (total, c1, c2, c3) = match &sc.trigger_params {
        TriggerParams::Dynamic {
            c1,
            c2,
            c3,
            eps,
            attack_bound,
            attack_term,
            ..
        } => {
            // The layer's constants (N Omega, N mu with split = "per-agent").
            let (omega, mu, eps_l) = layer_constants(sc).expect("dynamic");
            let (omega, mu) = (&omega, &mu);
            let eps = &eps.and(eps_l);
            let total = match (eps, attack_bound) {
                (Some(e), None) => match attack_term {
                    AttackTerm::Physical => e + mu,
                    AttackTerm::Auxiliary => e + omega,
                },
                _ => {
                    let db = effective_attack_bound(sc, observed_max_d)?;
                    omega + mu + px2 * db * db / c3
                }
            };
            (total, *c1, *c2, *c3)
        }
        TriggerParams::Static {
            c1,
            c2,
            c3,
            kappa,
            eps,
            attack_bound,
            ..
        } => {
            let total = (kappa * eps + (1.0 - kappa) * px2 * attack_bound * attack_bound / c3)
                / (1.0 - kappa);
            (total, *c1, *c2, *c3)
        }
        _ => return None,
    };
    if d.lmin_bounds.is_some() {
        return None;
    }
    let a1 = d.lmin_qx - c3 - c1 * beta;
    let a2 = d.lmin_qz - c2 * beta;
    if a1 > 0.0 && a2 > 0.0 {
        Some(((total / a1).sqrt(), (total / a2).sqrt()))
    } else {
        None
    }
}

/// Lower bounds on the inter-event times.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct MietBounds {
    /// Physical layer (Theorem 2a; the appendix's bound for the static trigger; `h` for periodic).
    pub physical: Option<f64>,
    /// Auxiliary layer (Theorem 2b; the same as `physical` for coupled triggers).
    pub auxiliary: Option<f64>,
    /// Static trigger: a bound that follows from `||e_x|| <= M_x tau`, `||e_z|| <= M_z tau`
    /// directly, `tau >= 1 / sqrt(M_x^2 / a^2 + M_z^2 / b^2)`. The appendix's formula can
    /// exceed the true minimum when one layer's error grows much faster than the other's.
    pub static_direct: Option<f64>,
}

/// Coefficients `C` with `tau >= C / M` (dynamic trigger), for a report before any run.
/// For the distributed rule they are each agent's, with `Omega_i` and `mu_i`
/// (`tau_x,i >= C_x / M_x,i`, `M_x,i = max |x_i'|`; see [`miet_per_agent`]).
pub fn miet_coefficients(sc: &Scenario) -> Option<(f64, f64)> {
    match &sc.trigger_params {
        TriggerParams::Dynamic {
            c1,
            c2,
            sigma1,
            sigma2,
            omega,
            mu,
            split,
            ..
        } => {
            let share = split.map_or(1.0, |s| s.share(sc.agents()));
            let (omega, mu) = (&(omega * share), &(mu * share));
            let n = &sc.norms;
            let cx = 0.5 * (c2 * omega / (sc.beta * n.pz_g * n.pz_g + sigma1 * c2)).sqrt();
            let cz = 0.5 * (c1 * mu / (sc.beta * n.px_k * n.px_k + sigma2 * c1)).sqrt();
            Some((cx, cz))
        }
        _ => None,
    }
}

/// Per-agent MIET bounds of the distributed rule (Theorem 2 applied to agent `i`'s own
/// condition): agent `i`'s sampling error starts at 0 after each send and grows at most
/// at `M_x,i = max |x_i'|`, and its threshold is at least `alpha_x Omega_i` (`eta_i >= 0`),
/// so `tau_x,i >= (1 / (2 M_x,i)) sqrt(c2 Omega_i / (beta ||P_z G||^2 + sigma1 c2))`; the
/// same for `z_i` with `mu_i`. Takes the per-agent maxima and returns one bound per agent
/// and layer (`None` where the maximum is 0). Empty unless the rule is distributed.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct PerAgentMiet {
    /// `tau_x,i` lower bounds, agent order.
    pub physical: Vec<Option<f64>>,
    /// `tau_z,i` lower bounds, agent order.
    pub auxiliary: Vec<Option<f64>>,
}

/// See [`PerAgentMiet`]: `m_x[i] >= max |x_i'|`, `m_z[i] >= max |z_i'|`.
pub fn miet_per_agent(sc: &Scenario, m_x: &[f64], m_z: &[f64]) -> PerAgentMiet {
    if sc.split().is_none() {
        return PerAgentMiet::default();
    }
    let (cx, cz) = miet_coefficients(sc).expect("distributed is dynamic");
    let bound = |c: f64, m: &f64| (*m > 0.0).then(|| c / m);
    PerAgentMiet {
        physical: m_x.iter().map(|m| bound(cx, m)).collect(),
        auxiliary: m_z.iter().map(|m| bound(cz, m)).collect(),
    }
}

/// The MIET bounds with the derivative bounds `M_x >= ||x'||`, `M_z >= ||z'||` (for the
/// distributed rule, the smallest per-agent bound, since `|x_i'| <= ||x'||`).
pub fn miet(sc: &Scenario, m_x: f64, m_z: f64) -> MietBounds {
    let n = &sc.norms;
    let beta = sc.beta;
    match &sc.trigger_params {
        TriggerParams::Dynamic { .. } => {
            let (cx, cz) = miet_coefficients(sc).expect("dynamic");
            MietBounds {
                physical: (m_x > 0.0).then(|| cx / m_x),
                auxiliary: (m_z > 0.0).then(|| cz / m_z),
                static_direct: None,
            }
        }
        TriggerParams::Static {
            c1,
            c2,
            kappa,
            omega,
            ..
        } => {
            if beta == 0.0 || *omega <= 0.0 {
                return MietBounds::default();
            }
            let a2 = c2 * kappa * omega / (beta * n.pz_g * n.pz_g);
            let b2 = c1 * kappa * omega / (beta * n.px_k * n.px_k);
            let (a, b) = (a2.sqrt(), b2.sqrt());
            let rho = 2.0 * (m_x * a + m_z * b);
            let paper = (rho > 0.0).then(|| (a2 + b2) / rho);
            let direct_den = m_x * m_x / a2 + m_z * m_z / b2;
            MietBounds {
                physical: paper,
                auxiliary: paper,
                static_direct: (direct_den > 0.0).then(|| 1.0 / direct_den.sqrt()),
            }
        }
        TriggerParams::Periodic { h } => MietBounds {
            physical: Some(*h),
            auxiliary: Some(*h),
            static_direct: None,
        },
        TriggerParams::Continuous => MietBounds::default(),
    }
}

/// Edge lists longer than this are left out of the design report (the count stays).
pub const REPORT_EDGES_MAX: usize = 200;

/// Everything `auxlayer check` reports about a validated scenario, before any run.
#[derive(Debug, Clone, Serialize)]
pub struct DesignReport {
    /// Scenario name.
    pub name: String,
    /// Agents per layer.
    pub agents: usize,
    /// Physical edges (1-based), up to [`REPORT_EDGES_MAX`] of them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub edges: Option<Vec<[usize; 2]>>,
    /// Number of physical edges.
    pub edge_count: usize,
    /// Pinned agents (1-based).
    pub pinned: Vec<usize>,
    /// Leader state.
    pub leader: f64,
    /// Inter-layer gain.
    pub beta: f64,
    /// Design kind.
    pub design: crate::design::DesignKind,
    /// Whether the design was built sparse (above [`crate::design::DENSE_MAX`] agents).
    pub sparse: bool,
    /// Largest real part of the eigenvalues of A, H, K, G (all negative: Hurwitz);
    /// `null` where Hurwitz holds by construction and no eigenvalue was computed.
    pub spectral_abscissa: Vec<(String, Option<f64>)>,
    /// Smallest eigenvalue of Q_x.
    pub lmin_qx: f64,
    /// Smallest eigenvalue of Q_z.
    pub lmin_qz: f64,
    /// How each design quantity was obtained, and its accuracy.
    pub methods: Vec<crate::design::Method>,
    /// Diagonal of P_x (up to [`REPORT_EDGES_MAX`] agents).
    pub px_diagonal: Vec<f64>,
    /// Diagonal of P_z (up to [`REPORT_EDGES_MAX`] agents).
    pub pz_diagonal: Vec<f64>,
    /// `D = G 1` (up to [`REPORT_EDGES_MAX`] agents).
    pub d: Vec<f64>,
    /// Matrix norm used.
    pub norm: String,
    /// `||P_x||`, `||P_x K||`, `||P_z G||`.
    pub norms: crate::design::DesignNorms,
    /// The trigger's parameters.
    pub trigger: crate::scenario::TriggerParams,
    /// The distributed rule's per-agent constants `(Omega_i, mu_i)` and initial internal
    /// variables `(eta_i(0), nu_i(0))`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub per_agent: Option<PerAgentConstants>,
    /// Conditions of the theorems (without a run).
    pub conditions: Vec<Condition>,
    /// `(C_x, C_z)` with `tau_x >= C_x / M_x`, `tau_z >= C_z / M_z` (dynamic trigger;
    /// per agent, with `M_x,i = max |x_i'|`, for the distributed one).
    pub miet_coefficients: Option<(f64, f64)>,
    /// Consensus ellipse semi-axes, when the attack bound is known before a run.
    pub ellipse: Option<(f64, f64)>,
    /// Agent dynamics.
    pub dynamics: String,
    /// Hardware effects.
    pub hardware: crate::scenario::Hardware,
}

/// The distributed rule's constants for one agent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PerAgentConstants {
    /// `"equal"` or `"per-agent"`.
    pub split: &'static str,
    /// `Omega_i`.
    pub omega_i: f64,
    /// `mu_i`.
    pub mu_i: f64,
    /// `eta_i(0)`.
    pub eta0_i: f64,
    /// `nu_i(0)`.
    pub nu0_i: f64,
}

/// The design report of a scenario.
pub fn design_report(sc: &Scenario) -> DesignReport {
    let d = &sc.design;
    let small = sc.agents() <= REPORT_EDGES_MAX;
    let per_agent = sc.split().map(|split| {
        let share = split.share(sc.agents());
        let (eta0_i, nu0_i) = sc.internal_initial();
        let (omega, mu) = match &sc.trigger_params {
            TriggerParams::Dynamic { omega, mu, .. } => (*omega, *mu),
            _ => unreachable!("split implies the dynamic parameters"),
        };
        PerAgentConstants {
            split: split.name(),
            omega_i: omega * share,
            mu_i: mu * share,
            eta0_i,
            nu0_i,
        }
    });
    let edge_count = sc.graph.edges().len();
    DesignReport {
        name: sc.name.clone(),
        agents: sc.agents(),
        edges: (edge_count <= REPORT_EDGES_MAX).then(|| sc.graph.edges_one_based()),
        edge_count,
        pinned: d
            .b
            .iter()
            .enumerate()
            .filter(|(_, &v)| v != 0.0)
            .map(|(i, _)| i + 1)
            .collect(),
        leader: sc.leader,
        beta: sc.beta,
        design: d.kind,
        sparse: d.is_sparse(),
        spectral_abscissa: d.spectral_abscissa.clone(),
        lmin_qx: d.lmin_qx,
        lmin_qz: d.lmin_qz,
        methods: d.methods(sc.norm),
        px_diagonal: if small {
            d.sparse.px.clone()
        } else {
            Vec::new()
        },
        pz_diagonal: if small {
            d.sparse.pz.clone()
        } else {
            Vec::new()
        },
        d: if small {
            d.d.iter().copied().collect()
        } else {
            Vec::new()
        },
        norm: sc.norm.name().to_string(),
        norms: sc.norms,
        trigger: sc.trigger_params.clone(),
        per_agent,
        conditions: conditions(sc, None),
        miet_coefficients: miet_coefficients(sc),
        ellipse: ellipse(sc, None),
        dynamics: sc.dynamics.name().to_string(),
        hardware: sc.hardware,
    }
}
