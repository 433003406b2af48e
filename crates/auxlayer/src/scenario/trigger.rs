//! `[trigger]`: the section of each kind as written, and the validated parameters the
//! theory keeps.

use super::tagged::tagged_section;
use crate::linalg::MatrixNorm;
use serde::{Deserialize, Serialize};

/// Which layer's condition absorbs the attack term (the remark after `[event_separate]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AttackTerm {
    /// `Omega = eps - ||P_x||^2 Dbar^2 / c3`, `mu > 0` free (the paper's main form).
    #[default]
    Physical,
    /// `Omega > 0` free, `mu = eps - ||P_x||^2 Dbar^2 / c3` (the swapped variant).
    Auxiliary,
}

/// `[trigger]`, selected by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum TriggerFile {
    /// No events: continuous inter-layer coupling.
    Continuous,
    /// Both layers transmit every `h` seconds.
    Periodic(PeriodicTrigger),
    /// The state-based trigger `[event2]`.
    Static(StaticTrigger),
    /// The dynamic trigger `[event_separate]`.
    Dynamic(DynamicTrigger),
    /// The dynamic trigger applied by every agent to its own state, each agent with its
    /// own condition and internal variable (docs/DISTRIBUTED.md): the keys of `dynamic`
    /// and `split`.
    Distributed(DistributedTrigger),
}

/// `kind = "periodic"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeriodicTrigger {
    /// Period, seconds.
    pub h: f64,
}

/// `kind = "static"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StaticTrigger {
    /// `c1 > 0`.
    pub c1: f64,
    /// `c2 > 0`.
    pub c2: f64,
    /// `c3 > 0`.
    pub c3: f64,
    /// `kappa` in (0, 1).
    pub kappa: f64,
    /// `eps`.
    pub eps: f64,
    /// `Dbar`, the designer's bound on `||d||`.
    pub attack_bound: f64,
    /// Matrix norm (default frobenius).
    #[serde(default)]
    pub norm: MatrixNorm,
}

/// `kind = "dynamic"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicTrigger {
    /// `c1 > 0`.
    pub c1: f64,
    /// `c2 > 0`.
    pub c2: f64,
    /// `c3 > 0`.
    pub c3: f64,
    /// `sigma1 > 0`.
    pub sigma1: f64,
    /// `sigma2 > 0`.
    pub sigma2: f64,
    /// `Omega > 0` given directly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega: Option<f64>,
    /// `mu > 0` given directly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<f64>,
    /// `eps`, with `attack_bound`, in place of the constant that carries the attack term.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eps: Option<f64>,
    /// `Dbar`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attack_bound: Option<f64>,
    /// Which condition carries the attack term (default physical).
    #[serde(default)]
    pub attack_term: AttackTerm,
    /// `eta(0) >= 0`.
    #[serde(default)]
    pub eta0: f64,
    /// `nu(0) >= 0`.
    #[serde(default)]
    pub nu0: f64,
    /// Matrix norm (default frobenius).
    #[serde(default)]
    pub norm: MatrixNorm,
}

/// How the distributed trigger shares the layer's constants among the agents.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Split {
    /// `Omega_i = Omega / N`, `mu_i = mu / N`, `eta_i(0) = eta0 / N`, `nu_i(0) = nu0 / N`:
    /// summing the agents' conditions gives the layer's, so Theorem 1 holds with the
    /// same constants (docs/DISTRIBUTED.md).
    #[default]
    Equal,
    /// `Omega_i = Omega`, `mu_i = mu`, `eta_i(0) = eta0`, `nu_i(0) = nu0`: Theorem 1 holds
    /// with `N Omega` and `N mu`.
    PerAgent,
}

impl Split {
    /// Name as written in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Split::Equal => "equal",
            Split::PerAgent => "per-agent",
        }
    }

    /// The factor `f` with `Omega_i = f Omega` (and the same for `mu`, `eta0`, `nu0`).
    pub fn share(self, n: usize) -> f64 {
        match self {
            Split::Equal => 1.0 / n as f64,
            Split::PerAgent => 1.0,
        }
    }
}

/// `kind = "distributed"`: the keys of [`DynamicTrigger`] and `split`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistributedTrigger {
    /// `c1 > 0`.
    pub c1: f64,
    /// `c2 > 0`.
    pub c2: f64,
    /// `c3 > 0`.
    pub c3: f64,
    /// `sigma1 > 0`.
    pub sigma1: f64,
    /// `sigma2 > 0`.
    pub sigma2: f64,
    /// `Omega > 0` given directly (the layer's constant; see `split`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega: Option<f64>,
    /// `mu > 0` given directly (the layer's constant; see `split`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<f64>,
    /// `eps`, with `attack_bound`, in place of the constant that carries the attack term.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eps: Option<f64>,
    /// `Dbar`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attack_bound: Option<f64>,
    /// Which condition carries the attack term (default physical).
    #[serde(default)]
    pub attack_term: AttackTerm,
    /// The layer's `eta(0) >= 0` (shared as `split` says).
    #[serde(default)]
    pub eta0: f64,
    /// The layer's `nu(0) >= 0` (shared as `split` says).
    #[serde(default)]
    pub nu0: f64,
    /// Matrix norm (default frobenius).
    #[serde(default)]
    pub norm: MatrixNorm,
    /// `"equal"` (default) or `"per-agent"`.
    #[serde(default)]
    pub split: Split,
}

impl DistributedTrigger {
    /// The layer-wide keys (everything but `split`).
    pub fn layer_keys(&self) -> DynamicTrigger {
        DynamicTrigger {
            c1: self.c1,
            c2: self.c2,
            c3: self.c3,
            sigma1: self.sigma1,
            sigma2: self.sigma2,
            omega: self.omega,
            mu: self.mu,
            eps: self.eps,
            attack_bound: self.attack_bound,
            attack_term: self.attack_term,
            eta0: self.eta0,
            nu0: self.nu0,
            norm: self.norm,
        }
    }
}

tagged_section!(TriggerFile, ["periodic" => Periodic(PeriodicTrigger), "static" => Static(StaticTrigger), "dynamic" => Dynamic(DynamicTrigger), "distributed" => Distributed(DistributedTrigger)], ["continuous" => Continuous]);

/// The validated trigger parameters, kept for the theory (bounds and conditions).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum TriggerParams {
    /// Continuous coupling.
    Continuous,
    /// Periodic sampling.
    Periodic {
        /// Period.
        h: f64,
    },
    /// State-based trigger.
    Static {
        /// c1.
        c1: f64,
        /// c2.
        c2: f64,
        /// c3.
        c3: f64,
        /// kappa.
        kappa: f64,
        /// eps.
        eps: f64,
        /// Dbar.
        attack_bound: f64,
        /// `eps - ||P_x||^2 Dbar^2 / c3`.
        omega: f64,
    },
    /// Dynamic trigger.
    Dynamic {
        /// c1.
        c1: f64,
        /// c2.
        c2: f64,
        /// c3.
        c3: f64,
        /// sigma1.
        sigma1: f64,
        /// sigma2.
        sigma2: f64,
        /// Omega in use.
        omega: f64,
        /// mu in use.
        mu: f64,
        /// eps, when given.
        eps: Option<f64>,
        /// Dbar, when given.
        attack_bound: Option<f64>,
        /// Which condition carries the attack term.
        attack_term: AttackTerm,
        /// `Some` for the distributed (per-agent) rule: how the constants are shared.
        /// `omega`, `mu` above are then the layer's constants.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        split: Option<Split>,
    },
}
