//! Event-triggering policies for the inter-layer links (MODEL.md §4-§6).
//!
//! The rules themselves live in the sans-IO agent core ([`auxlayer_core::rule`]), so that
//! the simulator, a networked node and the Python package decide sends with the same
//! code; this module re-exports them under the library's names. A rule returns, per
//! layer, `g = lhs - threshold` ([`Check`]); the sender transmits at the first instant
//! where `g >= 0`. Every rule is at most quadratic in the state and affine in time, so
//! along a Runge-Kutta step with polynomial dense output `g` is a polynomial in the step
//! fraction: the simulator isolates its first root exactly (see
//! [`crate::integrate::RootIsolator`]).

pub use auxlayer_core::rule::{
    Check, Continuous, Dynamic, EventRule, Measures, Periodic, RuleKind, Scope, Static, WithRule,
    SIMULTANEOUS,
};
pub use auxlayer_core::{AgentId, Layer};
