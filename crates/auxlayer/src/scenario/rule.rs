//! The event rule a `[trigger]` section gives, its thresholds computed from the design's
//! norms.

use super::checks::{finite, non_negative, positive, square_finite};
use super::trigger::{
    AttackTerm, DynamicTrigger, PeriodicTrigger, Split, StaticTrigger, TriggerFile, TriggerParams,
};
use crate::design::{DesignNorms, LayerDesign};
use crate::error::{Error, Result};
use crate::linalg::MatrixNorm;
use crate::number::number;
use crate::trigger::{self, RuleKind, Scope};

pub(super) type BuiltTrigger = (RuleKind, TriggerParams, MatrixNorm, f64, f64);

/// The scenario key a design's norms come from (for messages about non-finite norms).
fn design_key(design: &str, which: &str) -> String {
    match design {
        "graph" => "auxiliary.weights".to_string(),
        "explicit" => format!("auxiliary.{which}"),
        _ => "physical.edges".to_string(),
    }
}

/// The design's norms in `norm`, each with a finite square (the thresholds use squares).
fn finite_norms(design: &LayerDesign, norm: MatrixNorm, design_name: &str) -> Result<DesignNorms> {
    let nm = design.try_norms(norm)?;
    for (name, which, v) in [
        ("||P_x||", "K", nm.px),
        ("||P_x K||", "K", nm.px_k),
        ("||P_z G||", "G", nm.pz_g),
    ] {
        if !(v * v).is_finite() {
            return Err(Error::invalid(
                design_key(design_name, which),
                "(the design it gives)",
                format!(
                    "a design whose {} norm {name} has a finite square (it is {}): the trigger thresholds divide by it",
                    norm.name(),
                    number(v)
                ),
            ));
        }
    }
    for (name, v) in [("lmin(Q_x)", design.lmin_qx), ("lmin(Q_z)", design.lmin_qz)] {
        if !v.is_finite() {
            return Err(Error::invalid(
                design_key(design_name, "H"),
                "(the design it gives)",
                format!("a design with a finite {name} (it is {v})"),
            ));
        }
    }
    Ok(nm)
}

pub(super) fn build_trigger(
    f: &TriggerFile,
    design: &LayerDesign,
    beta: f64,
    design_name: &str,
) -> Result<BuiltTrigger> {
    Ok(match f {
        TriggerFile::Continuous => (
            RuleKind::Continuous(trigger::Continuous),
            TriggerParams::Continuous,
            MatrixNorm::Frobenius,
            0.0,
            0.0,
        ),
        TriggerFile::Periodic(PeriodicTrigger { h }) => {
            let h = positive("trigger.h", *h)?;
            (
                RuleKind::Periodic(trigger::Periodic { h }),
                TriggerParams::Periodic { h },
                MatrixNorm::Frobenius,
                0.0,
                0.0,
            )
        }
        TriggerFile::Static(StaticTrigger {
            c1,
            c2,
            c3,
            kappa,
            eps,
            attack_bound,
            norm,
        }) => {
            let (c1, c2, c3) = (
                positive("trigger.c1", *c1)?,
                positive("trigger.c2", *c2)?,
                positive("trigger.c3", *c3)?,
            );
            let kappa = finite("trigger.kappa", *kappa)?;
            if !(kappa > 0.0 && kappa < 1.0) {
                return Err(Error::invalid("trigger.kappa", kappa, "a number in (0, 1)"));
            }
            let eps = positive("trigger.eps", *eps)?;
            let dbar = square_finite(
                "trigger.attack_bound",
                non_negative("trigger.attack_bound", *attack_bound)?,
            )?;
            let nm = finite_norms(design, *norm, design_name)?;
            if let Some([(_, hx), (_, hz)]) = design.lmin_bounds {
                return Err(Error::Undecided {
                    what: "lmin(Q_x), lmin(Q_z), which the static trigger's threshold uses".into(),
                    detail: format!("the Lanczos iteration did not converge within its cap (only 0 < lmin(Q_x) <= {}, 0 < lmin(Q_z) <= {} are known); use the dynamic or distributed trigger, whose thresholds do not use them", number(hx), number(hz)),
                });
            }
            let attack_term = nm.px * nm.px * dbar * dbar / c3;
            let omega = eps - attack_term;
            if !(omega > 0.0) {
                return Err(Error::invalid(
                    "trigger.eps",
                    eps,
                    format!(
                        "eps > ||P_x||^2 Dbar^2 / c3 = {} (with attack_bound = {}, c3 = {}); otherwise the threshold is not positive and the trigger fires continuously",
                        number(attack_term),
                        number(dbar),
                        number(c3)
                    ),
                ));
            }
            let t = trigger::Static {
                wx: beta / c2 * nm.pz_g * nm.pz_g,
                wz: beta / c1 * nm.px_k * nm.px_k,
                ax: design.lmin_qx - c3 - c1 * beta,
                az: design.lmin_qz - c2 * beta,
                kappa,
                omega,
            };
            let p = TriggerParams::Static {
                c1,
                c2,
                c3,
                kappa,
                eps,
                attack_bound: dbar,
                omega,
            };
            (RuleKind::Static(t), p, *norm, 0.0, 0.0)
        }
        TriggerFile::Dynamic(d) => dynamic_rule(d, None, design, beta, design_name)?,
        TriggerFile::Distributed(d) => {
            dynamic_rule(&d.layer_keys(), Some(d.split), design, beta, design_name)?
        }
    })
}

/// The dynamic rule of one layer (`split = None`) or of every agent (`Some(split)`).
fn dynamic_rule(
    f: &DynamicTrigger,
    split: Option<Split>,
    design: &LayerDesign,
    beta: f64,
    design_name: &str,
) -> Result<BuiltTrigger> {
    let DynamicTrigger {
        c1,
        c2,
        c3,
        sigma1,
        sigma2,
        omega,
        mu,
        eps,
        attack_bound,
        attack_term,
        eta0,
        nu0,
        norm,
    } = f;
    let (c1, c2, c3) = (
        positive("trigger.c1", *c1)?,
        positive("trigger.c2", *c2)?,
        positive("trigger.c3", *c3)?,
    );
    let (sigma1, sigma2) = (
        positive("trigger.sigma1", *sigma1)?,
        positive("trigger.sigma2", *sigma2)?,
    );
    let eta0 = non_negative("trigger.eta0", *eta0)?;
    let nu0 = non_negative("trigger.nu0", *nu0)?;
    let nm = finite_norms(design, *norm, design_name)?;
    // The constant that carries the attack term: from eps and attack_bound, or given.
    let (carrier, free) = match attack_term {
        AttackTerm::Physical => (("omega", *omega), ("mu", *mu)),
        AttackTerm::Auxiliary => (("mu", *mu), ("omega", *omega)),
    };
    let free_value = positive(
        &format!("trigger.{}", free.0),
        free.1.ok_or_else(|| {
            Error::invalid(
                format!("trigger.{}", free.0),
                "(missing)",
                "a positive number",
            )
        })?,
    )?;
    let (carrier_value, eps_v, dbar_v) = match (carrier.1, eps, attack_bound) {
        (Some(v), None, None) => (positive(&format!("trigger.{}", carrier.0), v)?, None, None),
        (Some(v), Some(e), None) => {
            // eps stated beside the constant (as the paper does): used for the
            // ellipse and checked against the observed attack, not for the threshold.
            let v = positive(&format!("trigger.{}", carrier.0), v)?;
            let e = positive("trigger.eps", *e)?;
            if v > e {
                return Err(Error::invalid(
                    format!("trigger.{}", carrier.0),
                    v,
                    format!(
                        "a value <= eps = {e}, since {} = eps - ||P_x||^2 Dbar^2 / c3",
                        carrier.0
                    ),
                ));
            }
            (v, Some(e), None)
        }
        (None, Some(e), Some(d)) => {
            let e = positive("trigger.eps", *e)?;
            let d = square_finite(
                "trigger.attack_bound",
                non_negative("trigger.attack_bound", *d)?,
            )?;
            let v = e - nm.px * nm.px * d * d / c3;
            if !(v > 0.0) {
                return Err(Error::invalid(
                    "trigger.eps",
                    e,
                    format!(
                        "eps > ||P_x||^2 Dbar^2 / c3 = {} (with attack_bound = {}, c3 = {}), so that {} = eps - ||P_x||^2 Dbar^2 / c3 > 0",
                        number(nm.px * nm.px * d * d / c3),
                        number(d),
                        number(c3),
                        carrier.0
                    ),
                ));
            }
            (v, Some(e), Some(d))
        }
        (None, None, None) => {
            return Err(Error::invalid(
                format!("trigger.{}", carrier.0),
                "(missing)",
                format!("either `{}` or both `eps` and `attack_bound`", carrier.0),
            ))
        }
        _ => {
            return Err(Error::invalid(
                format!("trigger.{}", carrier.0),
                "(given together with attack_bound, or attack_bound/eps alone)",
                format!("`{c}` alone, `{c}` with `eps` (stated for the bounds), or both `eps` and `attack_bound` in place of `{c}`", c = carrier.0),
            ))
        }
    };
    let (omega_v, mu_v) = match attack_term {
        AttackTerm::Physical => (carrier_value, free_value),
        AttackTerm::Auxiliary => (free_value, carrier_value),
    };
    let share = split.map_or(1.0, |s| s.share(design.len()));
    let t = trigger::Dynamic {
        alpha_x: c2 / (beta * nm.pz_g * nm.pz_g + sigma1 * c2),
        alpha_z: c1 / (beta * nm.px_k * nm.px_k + sigma2 * c1),
        omega: omega_v * share,
        mu: mu_v * share,
        sigma1,
        sigma2,
        scope: if split.is_some() {
            Scope::Agent
        } else {
            Scope::Layer
        },
    };
    let p = TriggerParams::Dynamic {
        c1,
        c2,
        c3,
        sigma1,
        sigma2,
        omega: omega_v,
        mu: mu_v,
        eps: eps_v,
        attack_bound: dbar_v,
        attack_term: *attack_term,
        split,
    };
    Ok((RuleKind::Dynamic(t), p, *norm, eta0, nu0))
}
