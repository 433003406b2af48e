//! What a node reports, as plain data: its final figures (`final.json`), its live
//! status, the divergence check that stops it, and the text of a log row.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// A node's final state (`final.json`). JSON has no NaN or infinity (they are written
/// as `null`); such a value reads back as NaN.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct NodeFinal {
    /// Time reached.
    pub t: f64,
    /// Completed the horizon.
    pub completed: bool,
    /// `x` or `z` (empty for the attacker).
    #[serde(deserialize_with = "vec_or_nan")]
    pub state: Vec<f64>,
    /// `eta` or `nu` (a layer node with a per-agent rule: the sum of its agents' `eta_i`).
    #[serde(deserialize_with = "f64_or_nan")]
    pub internal: f64,
    /// Largest `||state'||` at the ticks.
    #[serde(deserialize_with = "f64_or_nan")]
    pub max_rate: f64,
    /// Largest `||d||` at the ticks.
    #[serde(deserialize_with = "f64_or_nan")]
    pub max_d_norm: f64,
    /// Smallest internal variable.
    #[serde(deserialize_with = "f64_or_nan")]
    pub min_internal: f64,
    /// Largest `|u_i|`.
    #[serde(deserialize_with = "vec_or_nan")]
    pub max_abs_u: Vec<f64>,
    /// The node stopped because a state left `solver.divergence_limit` (or stopped
    /// being a number): `[t, largest magnitude]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diverged: Option<[f64; 2]>,
}

fn f64_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

fn vec_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    Ok(Vec::<Option<f64>>::deserialize(d)?
        .into_iter()
        .map(|v| v.unwrap_or(f64::NAN))
        .collect())
}

/// The largest magnitude of `state` when it exceeds `limit` or is not a number: the
/// node stops there (an unbounded value injected on a link, say), as the simulator
/// stops a diverging run.
pub fn diverged(state: &[f64], limit: f64) -> Option<f64> {
    let m = state
        .iter()
        .map(|v| {
            if v.is_finite() {
                v.abs()
            } else {
                f64::INFINITY
            }
        })
        .fold(0.0, f64::max);
    (m > limit).then_some(m)
}

impl NodeFinal {
    /// Takes in the figures of an earlier life of the same node (a restart): the run's
    /// maxima and minima cover the whole run, not only the time since the restart.
    pub fn absorb_earlier(&mut self, prev: &NodeFinal) {
        self.max_rate = self.max_rate.max(prev.max_rate);
        self.max_d_norm = self.max_d_norm.max(prev.max_d_norm);
        self.min_internal = self.min_internal.min(prev.min_internal);
        if self.max_abs_u.len() == prev.max_abs_u.len() {
            for (m, p) in self.max_abs_u.iter_mut().zip(&prev.max_abs_u) {
                *m = m.max(*p);
            }
        }
    }

    /// Reads `final.json` of a node's earlier life and takes it in, if there is one.
    pub(crate) fn absorb_file(&mut self, path: &Path) {
        if let Some(prev) = std::fs::read_to_string(path)
            .ok()
            .and_then(|t| serde_json::from_str::<NodeFinal>(&t).ok())
        {
            self.absorb_earlier(&prev);
        }
    }
}

/// Live status a node publishes on `auxlayer/<run>/status/<node>` (JSON), about four
/// times a second of wall clock.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Status {
    /// Node.
    pub node: String,
    /// Run time reached.
    pub t: f64,
    /// Horizon.
    pub t_end: f64,
    /// Events sent so far.
    pub events: u64,
    /// Messages published.
    pub sent: u64,
    /// Messages applied.
    pub delivered: u64,
    /// Messages rejected.
    pub rejected: u64,
    /// Latency of the applied event messages, p50 / p99, microseconds.
    pub p50_us: f64,
    /// p99.
    pub p99_us: f64,
    /// `|x0 - x_avg|` (physical node).
    pub consensus_error: Option<f64>,
    /// Attacker: values changed in flight.
    pub tampered: u64,
    /// Done.
    pub done: bool,
    /// An agent node (`--split agents`): its own state `x_i` or `z_i` (the live view
    /// averages the physical agents' to show the layer's `|x0 - x_avg|`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state: Option<f64>,
    /// A physical agent node: the leader's `x0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leader: Option<f64>,
    /// An agent node: of `delivered` and `rejected`, the link messages of its own layer
    /// (the rest are the other layer's samples), so that a view can count each message
    /// under the layer that sent it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub links: Option<LinkCounts>,
}

/// An agent node's link messages received from its own layer's neighbours.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LinkCounts {
    /// Applied.
    pub delivered: u64,
    /// Rejected.
    pub rejected: u64,
}

/// A log row: `t` and the values, comma-separated.
pub fn row(t: f64, vals: impl IntoIterator<Item = f64>) -> String {
    let mut s = format!("{t}");
    for v in vals {
        s.push(',');
        s.push_str(&format!("{v}"));
    }
    s
}
