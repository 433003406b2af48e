//! Event rules: when an agent (or, for the paper's layer-wide rules, a layer) sends.
//!
//! A rule is a pure function of [`Measures`], a handful of numbers the sender can
//! compute from what it sees: its own sampling error, its internal variable, the time of
//! its last send and, for the static rule, the layer-wide consensus error. It returns,
//! per channel (physical, auxiliary), a [`Check`]: `g = lhs - threshold` and the
//! threshold. The sender transmits at the first instant where `g >= 0`
//! ([`Check::fires`], with a relative slack of [`SIMULTANEOUS`] so that a condition due
//! on a grid point is not lost to rounding).
//!
//! Every rule here is at most quadratic in the state and affine in time, which is what
//! lets the simulator isolate the first root of `g` exactly on a step's polynomial dense
//! output. The same functions decide a deployed agent's sends at its controller ticks.

use serde::{Deserialize, Serialize};

/// Relative tolerance under which two conditions count as met at the same instant, and
/// the slack of [`Check::fires`].
pub const SIMULTANEOUS: f64 = 1e-12;

/// What a rule may look at, for one channel owner (an agent, or a layer).
///
/// For a layer-wide rule the squared quantities are sums over the layer; for a
/// per-agent rule they are agent `i`'s own terms (`ex2 = (x_i - xbar_i)^2`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Measures {
    /// Time, seconds.
    pub t: f64,
    /// Squared sampling error of the physical side, `||x - xbar||^2` (xbar: last sent).
    pub ex2: f64,
    /// Squared sampling error of the auxiliary side, `||z - zbar||^2`.
    pub ez2: f64,
    /// Squared consensus error `||x - x0 1||^2` (used by the static rule only).
    pub xt2: f64,
    /// `||z||^2` (used by the static rule only).
    pub z2: f64,
    /// Internal variable of the physical side (`eta`).
    pub eta: f64,
    /// Internal variable of the auxiliary side (`nu`).
    pub nu: f64,
    /// Time of the last send of each side (physical, auxiliary).
    pub last: [f64; 2],
}

/// One condition's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Check {
    /// `lhs - threshold`; the sender transmits when it reaches 0 (`-inf`: never).
    pub g: f64,
    /// The threshold (the scale of the relative event tolerance).
    pub threshold: f64,
}

impl Check {
    /// A condition that never fires.
    pub const NEVER: Check = Check {
        g: f64::NEG_INFINITY,
        threshold: 1.0,
    };

    /// Whether the condition holds (with the relative slack [`SIMULTANEOUS`]).
    #[inline]
    pub fn fires(self) -> bool {
        self.g >= -SIMULTANEOUS * self.threshold.abs()
    }

    /// `|g| / |threshold|`, the relative residual at an event.
    pub fn residual(self) -> f64 {
        self.g.abs() / self.threshold.abs().max(f64::MIN_POSITIVE)
    }
}

/// Who a rule's conditions belong to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scope {
    /// No events: the receivers see the current state (continuous coupling).
    Continuous,
    /// One condition per layer, over the layer's whole state.
    Layer,
    /// One condition for both layers: when it holds, both transmit (static, periodic).
    Coupled,
    /// One condition per agent, over the agent's own state.
    Agent,
}

/// An event rule.
pub trait EventRule: Send + Sync + std::fmt::Debug {
    /// Name as written in scenario files.
    fn name(&self) -> &'static str;
    /// Who the conditions belong to.
    fn scope(&self) -> Scope;
    /// The physical and auxiliary conditions (equal for a coupled rule).
    fn evaluate(&self, m: &Measures) -> [Check; 2];
    /// `(eta', nu')` given `ex2`, `ez2`, `eta`, `nu`: zero for rules without internal
    /// variables.
    #[inline]
    fn internal_rates(&self, _ex2: f64, _ez2: f64, _eta: f64, _nu: f64) -> [f64; 2] {
        [0.0, 0.0]
    }
    /// Whether the rule has internal variables.
    fn has_internal(&self) -> bool {
        false
    }
    /// Whether [`Measures::xt2`] and [`Measures::z2`] are read (callers may skip
    /// computing them otherwise).
    fn needs_levels(&self) -> bool {
        false
    }
}

/// Continuous coupling: no events.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Continuous;

impl EventRule for Continuous {
    fn name(&self) -> &'static str {
        "continuous"
    }
    fn scope(&self) -> Scope {
        Scope::Continuous
    }
    #[inline]
    fn evaluate(&self, _m: &Measures) -> [Check; 2] {
        [Check::NEVER; 2]
    }
}

/// Both layers transmit every `h` seconds: the time-triggered baseline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Periodic {
    /// Period, seconds.
    pub h: f64,
}

impl Periodic {
    /// The `k`-th send time after `last` (scheduled by count, `k h`, so that rounding
    /// does not build up from event to event).
    pub fn next_after(&self, last: f64) -> f64 {
        ((last / self.h).round() + 1.0) * self.h
    }
}

impl EventRule for Periodic {
    fn name(&self) -> &'static str {
        "periodic"
    }
    fn scope(&self) -> Scope {
        Scope::Coupled
    }
    #[inline]
    fn evaluate(&self, m: &Measures) -> [Check; 2] {
        let c = Check {
            g: m.t - self.next_after(m.last[0]),
            threshold: self.h,
        };
        [c, c]
    }
}

/// The state-based rule `[event2]`: one condition for both layers,
/// `wz ||e_z||^2 + wx ||e_x||^2 >= kappa (ax ||xt||^2 + az ||z||^2 + omega)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Static {
    /// `(beta / c2) ||P_z G||^2`.
    pub wx: f64,
    /// `(beta / c1) ||P_x K||^2`.
    pub wz: f64,
    /// `lmin(Q_x) - c3 - c1 beta`.
    pub ax: f64,
    /// `lmin(Q_z) - c2 beta`.
    pub az: f64,
    /// `kappa`.
    pub kappa: f64,
    /// `eps - ||P_x||^2 Dbar^2 / c3`.
    pub omega: f64,
}

impl EventRule for Static {
    fn name(&self) -> &'static str {
        "static"
    }
    fn scope(&self) -> Scope {
        Scope::Coupled
    }
    fn needs_levels(&self) -> bool {
        true
    }
    #[inline]
    fn evaluate(&self, m: &Measures) -> [Check; 2] {
        let thr = self.kappa * (self.ax * m.xt2 + self.az * m.z2 + self.omega);
        let c = Check {
            g: self.wz * m.ez2 + self.wx * m.ex2 - thr,
            threshold: thr,
        };
        [c, c]
    }
}

/// The dynamic rule `[aux_dynamics]`, `[event_separate]`: `||e_x||^2 >= alpha_x (eta + omega)`
/// for the physical side and `||e_z||^2 >= alpha_z (nu + mu)` for the auxiliary side, with
/// `eta' = -eta + sigma1 ||e_x||^2`, `nu' = -nu + sigma2 ||e_z||^2`.
///
/// With [`Scope::Layer`] the norms are over the layer (the paper's rule); with
/// [`Scope::Agent`] ("distributed") agent `i` applies it to its own terms with its own
/// `eta_i`, `nu_i` and its share `omega`, `mu` of the constants (see the scenario's
/// `split`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamic {
    /// `c2 / (beta ||P_z G||^2 + sigma1 c2)`.
    pub alpha_x: f64,
    /// `c1 / (beta ||P_x K||^2 + sigma2 c1)`.
    pub alpha_z: f64,
    /// `Omega` (per agent for the distributed rule).
    pub omega: f64,
    /// `mu` (per agent for the distributed rule).
    pub mu: f64,
    /// `sigma1`.
    pub sigma1: f64,
    /// `sigma2`.
    pub sigma2: f64,
    /// [`Scope::Layer`] or [`Scope::Agent`].
    pub scope: Scope,
}

impl EventRule for Dynamic {
    fn name(&self) -> &'static str {
        if self.scope == Scope::Agent {
            "distributed"
        } else {
            "dynamic"
        }
    }
    fn scope(&self) -> Scope {
        self.scope
    }
    #[inline]
    fn evaluate(&self, m: &Measures) -> [Check; 2] {
        let tx = self.alpha_x * (m.eta + self.omega);
        let tz = self.alpha_z * (m.nu + self.mu);
        [
            Check {
                g: m.ex2 - tx,
                threshold: tx,
            },
            Check {
                g: m.ez2 - tz,
                threshold: tz,
            },
        ]
    }
    #[inline]
    fn internal_rates(&self, ex2: f64, ez2: f64, eta: f64, nu: f64) -> [f64; 2] {
        [-eta + self.sigma1 * ex2, -nu + self.sigma2 * ez2]
    }
    fn has_internal(&self) -> bool {
        true
    }
}

/// Every rule, for static dispatch: the simulator's loops are monomorphised per kind
/// through [`RuleKind::dispatch`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RuleKind {
    /// [`Continuous`].
    Continuous(Continuous),
    /// [`Periodic`].
    Periodic(Periodic),
    /// [`Static`].
    Static(Static),
    /// [`Dynamic`], layer-wide or per agent.
    Dynamic(Dynamic),
}

/// A computation generic over the rule type (see [`RuleKind::dispatch`]).
pub trait WithRule {
    /// The result.
    type Output;
    /// Runs with the concrete rule.
    fn run<R: EventRule + Copy>(self, rule: R) -> Self::Output;
}

impl RuleKind {
    /// Name as written in scenario files.
    pub fn name(&self) -> &'static str {
        self.as_rule().name()
    }

    /// `true` for continuous coupling (no events).
    pub fn is_continuous(&self) -> bool {
        self.as_rule().scope() == Scope::Continuous
    }

    /// `true` when one condition makes both layers transmit together (static, periodic).
    pub fn is_coupled(&self) -> bool {
        self.as_rule().scope() == Scope::Coupled
    }

    /// `true` for a per-agent rule.
    pub fn is_per_agent(&self) -> bool {
        self.as_rule().scope() == Scope::Agent
    }

    /// The dynamic rule's constants, when this is one.
    pub fn as_dynamic(&self) -> Option<&Dynamic> {
        match self {
            RuleKind::Dynamic(d) => Some(d),
            _ => None,
        }
    }

    /// The rule as a trait object.
    pub fn as_rule(&self) -> &dyn EventRule {
        match self {
            RuleKind::Continuous(r) => r,
            RuleKind::Periodic(r) => r,
            RuleKind::Static(r) => r,
            RuleKind::Dynamic(r) => r,
        }
    }

    /// Calls `f` with the concrete rule, so that it inlines in `f`'s loops.
    pub fn dispatch<F: WithRule>(&self, f: F) -> F::Output {
        match *self {
            RuleKind::Continuous(r) => f.run(r),
            RuleKind::Periodic(r) => f.run(r),
            RuleKind::Static(r) => f.run(r),
            RuleKind::Dynamic(r) => f.run(r),
        }
    }
}

impl EventRule for RuleKind {
    fn name(&self) -> &'static str {
        self.as_rule().name()
    }
    fn scope(&self) -> Scope {
        self.as_rule().scope()
    }
    fn evaluate(&self, m: &Measures) -> [Check; 2] {
        self.as_rule().evaluate(m)
    }
    fn internal_rates(&self, ex2: f64, ez2: f64, eta: f64, nu: f64) -> [f64; 2] {
        self.as_rule().internal_rates(ex2, ez2, eta, nu)
    }
    fn has_internal(&self) -> bool {
        self.as_rule().has_internal()
    }
    fn needs_levels(&self) -> bool {
        self.as_rule().needs_levels()
    }
}

/// The sending side of one agent or one layer: what it last sent, when, and its sequence
/// number. Sans-IO: it produces [`Sample`](crate::Sample)s; the caller delivers them.
#[derive(Debug, Clone, PartialEq)]
pub struct Sender {
    layer: crate::Layer,
    from: crate::Source,
    seq: u64,
    last_t: f64,
    sent: Vec<f64>,
}

impl Sender {
    /// A sender whose initial sample (sequence number 0) is `value` at time `t0`.
    pub fn new(layer: crate::Layer, from: crate::Source, t0: f64, value: &[f64]) -> Self {
        Sender {
            layer,
            from,
            seq: 0,
            last_t: t0,
            sent: value.to_vec(),
        }
    }

    /// The initial sample (sequence number 0), as sent at start-up.
    pub fn initial_sample(&self) -> crate::Sample {
        crate::Sample {
            from: self.from,
            layer: self.layer,
            seq: 0,
            t: self.last_t,
            values: self.sent.clone(),
        }
    }

    /// What was last sent (the `xbar` the sender's rule compares with).
    pub fn sent(&self) -> &[f64] {
        &self.sent
    }

    /// Time of the last send.
    pub fn last_t(&self) -> f64 {
        self.last_t
    }

    /// Sequence number of the last send.
    pub fn seq(&self) -> u64 {
        self.seq
    }

    /// `||value - sent||^2`, the squared sampling error.
    pub fn error2(&self, value: &[f64]) -> f64 {
        value
            .iter()
            .zip(&self.sent)
            .map(|(v, s)| (v - s) * (v - s))
            .sum()
    }

    /// Sends `value` taken at `t`.
    pub fn send(&mut self, t: f64, value: &[f64]) -> crate::Sample {
        self.seq += 1;
        self.last_t = t;
        self.sent.copy_from_slice(value);
        crate::Sample {
            from: self.from,
            layer: self.layer,
            seq: self.seq,
            t,
            values: value.to_vec(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{AgentId, Layer, Source};

    #[test]
    fn a_sender_counts_its_sends_and_remembers_the_last() {
        let from = Source::Agent(AgentId::from_index(2));
        let mut s = Sender::new(Layer::Auxiliary, from, 0.5, &[1.0, 2.0]);
        assert_eq!((s.seq(), s.last_t(), s.sent()), (0, 0.5, &[1.0, 2.0][..]));
        let first = s.initial_sample();
        assert_eq!(
            (first.seq, first.t, first.layer),
            (0, 0.5, Layer::Auxiliary)
        );
        assert_eq!(s.error2(&[2.0, 4.0]), 5.0);
        let sample = s.send(1.25, &[3.0, -1.0]);
        assert_eq!((sample.seq, sample.t, sample.from), (1, 1.25, from));
        assert_eq!(sample.values, [3.0, -1.0]);
        s.send(2.0, &[0.0, 0.0]);
        assert_eq!((s.seq(), s.last_t(), s.sent()), (2, 2.0, &[0.0, 0.0][..]));
    }

    #[test]
    fn rule_kind_answers_as_the_rule_it_holds() {
        let st = Static {
            wx: 1.0,
            wz: 2.0,
            ax: 0.1,
            az: 0.2,
            kappa: 0.5,
            omega: 1.0,
        };
        let kinds = [
            (RuleKind::Continuous(Continuous), "continuous", false, false),
            (
                RuleKind::Periodic(Periodic { h: 0.1 }),
                "periodic",
                false,
                false,
            ),
            (RuleKind::Static(st), "static", false, true),
            (
                RuleKind::Dynamic(dynamic(Scope::Layer)),
                "dynamic",
                true,
                false,
            ),
        ];
        for (k, name, internal, levels) in kinds {
            // Through the trait (generic callers), and the inherent method.
            assert_eq!(EventRule::name(&k), name);
            assert_eq!(k.name(), name);
            assert_eq!(EventRule::has_internal(&k), internal, "{name}");
            assert_eq!(EventRule::needs_levels(&k), levels, "{name}");
        }
    }

    #[test]
    fn residual_is_g_relative_to_the_threshold() {
        let c = Check {
            g: -0.5,
            threshold: 2.0,
        };
        assert_eq!(c.residual(), 0.25);
        let c = Check {
            g: 3.0,
            threshold: -4.0,
        };
        assert_eq!(c.residual(), 0.75);
        // A zero threshold does not divide by zero.
        let c = Check {
            g: 1e-300,
            threshold: 0.0,
        };
        assert!(c.residual().is_finite() && c.residual() > 1.0);
        // Firing has the relative slack SIMULTANEOUS, and no more.
        let at = |g: f64| Check { g, threshold: 2.0 }.fires();
        assert!(at(0.0) && at(-SIMULTANEOUS * 2.0) && !at(-SIMULTANEOUS * 2.0 * 1.5));
    }

    fn dynamic(scope: Scope) -> Dynamic {
        Dynamic {
            alpha_x: 0.1,
            alpha_z: 0.2,
            omega: 1.0,
            mu: 2.0,
            sigma1: 1.0,
            sigma2: 3.0,
            scope,
        }
    }

    #[test]
    fn dynamic_thresholds_by_hand() {
        let m = Measures {
            ex2: 1.0,
            ez2: 0.0,
            eta: 0.5,
            nu: 0.25,
            ..Measures::default()
        };
        let [cx, cz] = dynamic(Scope::Layer).evaluate(&m);
        // 0.1 (0.5 + 1) = 0.15; 0.2 (0.25 + 2) = 0.45.
        assert!((cx.threshold - 0.15).abs() < 1e-15 && (cz.threshold - 0.45).abs() < 1e-15);
        assert!((cx.g - 0.85).abs() < 1e-15 && (cz.g + 0.45).abs() < 1e-15);
        assert!(cx.fires() && !cz.fires());
        // eta' = -0.5 + 1 * 2 = 1.5; nu' = -0.25 + 3 * 1 = 2.75.
        assert_eq!(
            dynamic(Scope::Layer).internal_rates(2.0, 1.0, 0.5, 0.25),
            [1.5, 2.75]
        );
        assert_eq!(dynamic(Scope::Agent).name(), "distributed");
    }

    #[test]
    fn static_is_coupled_and_vanishes_on_its_threshold() {
        let r = Static {
            wx: 2.0,
            wz: 3.0,
            ax: 0.1,
            az: 0.2,
            kappa: 0.5,
            omega: 2.0,
        };
        // threshold = 0.5 (0.1 * 4 + 0.2 * 1 + 2) = 1.3; lhs = 3 * 0.1 + 2 * 0.5 = 1.3.
        let m = Measures {
            ex2: 0.5,
            ez2: 0.1,
            xt2: 4.0,
            z2: 1.0,
            ..Measures::default()
        };
        let [a, b] = r.evaluate(&m);
        assert_eq!(a, b);
        assert!((a.threshold - 1.3).abs() < 1e-15);
        assert!(a.g.abs() < 1e-15 && a.fires());
        assert_eq!(r.scope(), Scope::Coupled);
    }

    #[test]
    fn periodic_counts_from_the_grid() {
        let r = Periodic { h: 0.1 };
        // The third send is at 0.3 even when the second was located a rounding error early.
        assert_eq!(r.next_after(0.2 - 1e-17), 0.30000000000000004);
        let m = Measures {
            t: 0.25,
            last: [0.2, 0.2],
            ..Measures::default()
        };
        assert!(!r.evaluate(&m)[0].fires());
    }

    #[test]
    fn a_sender_numbers_its_samples() {
        let mut s = Sender::new(Layer::Physical, Source::Agent(AgentId::new(3)), 0.0, &[1.0]);
        assert_eq!(s.initial_sample().seq, 0);
        assert_eq!(s.error2(&[3.0]), 4.0);
        let sample = s.send(0.5, &[3.0]);
        assert_eq!((sample.seq, sample.t, s.sent()[0]), (1, 0.5, 3.0));
        assert_eq!(s.error2(&[3.0]), 0.0);
    }
}
