//! The simulator of single-layer protocols (`[protocol] kind = "none"`, `"w-msr"`,
//! `"et-w-msr"` or a registered one): one state per follower, the protocol of the agent
//! core ([`auxlayer_core::protocol`]) computing each input from the values received on
//! the physical links ([`system`]: the per-link view of an attack given per agent).
//!
//! # Events and discontinuities
//! - A change of W-MSR's trimmed set is a kink of the right-hand side, which stays
//!   continuous in the received values: the adaptive method's error control shortens
//!   the steps there; nothing is located.
//! - A broadcast (event-triggered W-MSR) is a jump of what the receivers hold. Adaptive
//!   mode: after each accepted step each agent's condition
//!   `|x_j - xhat_j| - (c0 + c1 exp(-alpha t))` is sampled on the step's dense output at
//!   `theta = k/16`, `k = 1..16`; the first sign change is bisected to machine precision;
//!   the earliest crossing `t*` ends the step (the rest is discarded), every agent whose
//!   condition at `t*` is within [`crate::sim::SIMULTANEOUS`] of zero relative to its
//!   threshold broadcasts too, all with the state at `t*`, and integration restarts with
//!   a fresh derivative. Euler mode: the conditions are checked on the post-step state
//!   after each step (never at `t = 0`, not after the last step), and every agent whose
//!   condition holds broadcasts at the post-step time.
//! - An attack's switching (its breakpoints) ends a step exactly and restarts it with a
//!   fresh derivative, in both modes' sense: Euler steps are shortened to end there.
//!
//! Every guard of the two-layer simulator applies: non-finite states, the divergence
//! limit, `max_steps`, `max_events`, `max_wall_s`, and (Euler) an agent broadcasting at
//! [`crate::sim::EULER_ZENO_STEPS`] consecutive steps.

pub mod output;
mod run;
pub mod system;

pub use output::{write_single, SingleSummary};
pub use run::simulate_single;

use crate::sim::{Rows, Termination};
use serde::Serialize;

/// The result of a single-layer run.
#[derive(Debug, Clone)]
pub struct SingleRun {
    /// The protocol's name.
    pub protocol: String,
    /// Record times.
    pub t: Vec<f64>,
    /// Rows `[x_1..x_N, extra...]` (the recorded agents' states, then any extra states).
    pub rows: Rows,
    /// The recorded agents, 0-based.
    pub agents: Vec<usize>,
    /// `max_i |x_i - x0|` over every follower that is not compromised, at each record
    /// time.
    pub tracking: Vec<f64>,
    /// `||d||` at each record time.
    pub d_norm: Vec<f64>,
    /// Broadcasts after the initial ones (event-triggered protocols): time and agent.
    pub events: Vec<(f64, usize)>,
    /// Broadcasts per agent.
    pub per_agent: Vec<u64>,
    /// Smallest interval between two broadcasts of each agent (`inf`: fewer than two).
    pub min_interval: Vec<f64>,
    /// Integration counters.
    pub stats: SingleStats,
    /// Why the run ended.
    pub termination: Termination,
    /// Time reached.
    pub t_final: f64,
    /// Final state `[x, extra]`.
    pub y_final: Vec<f64>,
    /// When recording stopped because the trajectory would exceed `[output] max_bytes`.
    pub truncated_at: Option<f64>,
    /// The compromised followers, 0-based (left out of the tracking errors).
    pub compromised: Vec<usize>,
}

/// Counters of a single-layer run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SingleStats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps (adaptive).
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Values sent on the physical links: for a continuous protocol every directed link
    /// at every accepted step; for an event-triggered one each broadcast times the
    /// sender's degree (the initial broadcast included).
    pub link_messages: u64,
    /// Time during which some follower used a value received on an attacked link,
    /// seconds (measured at the start of each accepted step, held over the step).
    pub trusted_compromised_s: f64,
    /// Wall time of the simulation alone, seconds.
    pub solve_s: f64,
}

impl SingleRun {
    /// Total broadcasts after the initial ones.
    pub fn broadcasts(&self) -> u64 {
        self.per_agent.iter().sum()
    }

    /// The final tracking error `max_i |x_i - x0|` over the followers that are not
    /// compromised.
    pub fn final_error(&self, x0: f64, n: usize) -> f64 {
        self.y_final[..n]
            .iter()
            .enumerate()
            .filter(|(i, _)| !self.compromised.contains(i))
            .map(|(_, x)| (x - x0).abs())
            .fold(0.0, f64::max)
    }
}
