//! What a simulation gives back: its events, its termination, the recorded trajectory,
//! the counters and the observed extremes, and the check that a completed run's figures
//! are finite. Plain data: the simulator's pieces import it, it imports none of them.

use crate::trigger::{AgentId, Layer};
use auxlayer_core::number::number;
use serde::Serialize;

/// One transmission.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Event {
    /// Time, seconds.
    pub t: f64,
    /// The layer that transmitted.
    pub layer: Layer,
    /// The agent that transmitted (per-agent rules); `None` for a layer-wide sample.
    pub agent: Option<AgentId>,
}

/// Why a run ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Termination {
    /// Reached `t_end`.
    Completed,
    /// A state became NaN or infinite.
    NonFinite {
        /// Time of the last good state.
        t: f64,
    },
    /// A state's magnitude exceeded the divergence limit.
    Diverged {
        /// Time.
        t: f64,
        /// Largest magnitude.
        magnitude: f64,
        /// The limit.
        limit: f64,
    },
    /// More transmissions than `max_events`.
    TooManyEvents {
        /// Time.
        t: f64,
        /// The limit.
        limit: usize,
        /// How many senders there are (2 for the layer-wide rules, 2 N per agent).
        senders: usize,
        /// The sender that sent most: its layer, its agent (a per-agent rule) and its
        /// count.
        busiest: (Layer, Option<AgentId>, u64),
    },
    /// Two transmissions of one layer closer than the floor.
    Zeno {
        /// Time.
        t: f64,
        /// The layer.
        layer: Layer,
        /// The agent (per-agent rules).
        agent: Option<AgentId>,
        /// The interval observed.
        interval: f64,
        /// The floor.
        floor: f64,
    },
    /// In Euler mode, a layer transmitted at [`EULER_ZENO_STEPS`] consecutive steps.
    EveryStep {
        /// Time.
        t: f64,
        /// The layer.
        layer: Layer,
        /// The agent (per-agent rules).
        agent: Option<AgentId>,
        /// The step.
        dt: f64,
    },
    /// A networked run: a node stopped before the horizon (it was stopped, crashed or
    /// lost its peers); the merged run ends where that node's log ends.
    NodeStopped {
        /// Where the node's log ends, seconds of run time.
        t: f64,
    },
    /// The run reached its horizon with finite states, but a figure computed from them
    /// is not a number (an attack too large for double precision to square, say): no
    /// output of it can be trusted.
    Overflow {
        /// Which figure.
        what: &'static str,
        /// Its value (infinite or NaN).
        value: f64,
    },
    /// The adaptive step size fell below what floating point can resolve.
    StepSizeTooSmall {
        /// Time.
        t: f64,
        /// Step size.
        h: f64,
    },
    /// More steps than `solver.max_steps`.
    TooManySteps {
        /// Time.
        t: f64,
        /// The limit.
        limit: u64,
    },
    /// The run took longer than `solver.max_wall_s`.
    WallTime {
        /// Simulated time reached.
        t: f64,
        /// The limit, seconds.
        limit: f64,
    },
    /// Stopped on request (an interrupt).
    Interrupted {
        /// Simulated time reached.
        t: f64,
    },
}

impl Termination {
    /// Whether the run reached its horizon.
    pub fn completed(&self) -> bool {
        matches!(self, Termination::Completed)
    }

    /// A one-line diagnosis.
    pub fn describe(&self) -> String {
        match self {
            Termination::Completed => "completed".into(),
            Termination::NonFinite { t } => format!(
                "a state became NaN or infinite after t = {t}; the system is numerically unstable (check gains, attack and step size)",
                t = number(*t)
            ),
            Termination::Diverged { t, magnitude, limit } => format!(
                "diverged at t = {}: |state| = {} exceeds solver.divergence_limit = {}",
                number(*t),
                number(*magnitude),
                number(*limit)
            ),
            Termination::TooManyEvents { t, limit, senders, busiest: (layer, agent, count) } => {
                let mean = *limit as f64 / (*senders).max(1) as f64;
                format!(
                    "more than solver.max_events = {limit} transmissions by t = {} from {senders} senders ({} each on average, {} per sender per second); the busiest, the {} layer{}, sent {count} ({} per second, one every {} s on average){}; raise solver.max_events if this rate is expected",
                    number(*t),
                    number(mean),
                    number(mean / t.max(f64::MIN_POSITIVE)),
                    layer.name(),
                    agent.map_or(String::new(), |a| format!("'s agent {a}")),
                    number(*count as f64 / t.max(f64::MIN_POSITIVE)),
                    number(t / (*count).max(1) as f64),
                    if *count as f64 > 4.0 * mean.max(1.0) {
                        " — far above the others: that sender's rule is running away"
                    } else {
                        " — the senders share the load: the whole run sends at this rate, not one runaway sender"
                    },
                )
            }
            Termination::Zeno { t, layer, agent, interval, floor } => {
                // Six digits can round an interval just under the floor onto it;
                // then both are written with every digit, so "below" reads true.
                let (gap, least) = match (number(*interval), number(*floor)) {
                    (g, f) if g == f => (format!("{interval:?}"), format!("{floor:?}")),
                    pair => pair,
                };
                format!(
                    "practical Zeno at t = {}: two {} transmissions{} {gap} s apart, below solver.min_interval = {least} s",
                    number(*t),
                    layer.name(),
                    agent.map_or(String::new(), |a| format!(" of agent {a}")),
                )
            }
            Termination::EveryStep { t, layer, agent, dt } => format!(
                "practical Zeno at the step size at t = {}: the {} layer{} transmitted at {EULER_ZENO_STEPS} consecutive Euler steps (solver.dt = {}); its inter-event times are below the step: reduce solver.dt (or beta)",
                number(*t),
                layer.name(),
                agent.map_or(String::new(), |a| format!(" (agent {a})")),
                number(*dt)
            ),
            Termination::NodeStopped { t } => format!(
                "a networked node stopped at t = {t} before the horizon (stopped, crashed or cut off from its peers): the merged run ends there; see the nodes' logs",
                t = number(*t)
            ),
            Termination::Overflow { what, value } => format!(
                "{what} is {value} although every state stayed finite: a number of the run overflowed double precision (an attack or gain near 1e154 squares to infinity); make the scenario's magnitudes smaller"
            ),
            Termination::StepSizeTooSmall { t, h } => format!(
                "step size {} too small at t = {}; the right-hand side is too stiff or discontinuous for the tolerances",
                number(*h),
                number(*t)
            ),
            Termination::TooManySteps { t, limit } => format!(
                "more than solver.max_steps = {limit} steps by t = {t}; raise solver.max_steps, or loosen solver.rtol / solver.atol (adaptive) or take a larger solver.dt (euler)",
                t = number(*t)
            ),
            Termination::WallTime { t, limit } => format!(
                "stopped after solver.max_wall_s = {limit} s of wall time at t = {t}; raise solver.max_wall_s or shorten t_end",
                t = number(*t)
            ),
            Termination::Interrupted { t } => format!("interrupted at t = {}", number(*t)),
        }
    }
}

/// In Euler mode, a sender that transmits at this many consecutive steps is in practical
/// Zeno at the step size.
pub const EULER_ZENO_STEPS: usize = 100;

/// Recorded samples: one row per record time (and per event, unless switched off).
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    /// Times.
    pub t: Vec<f64>,
    /// State rows, laid out as [`Trajectory::columns`] says.
    pub y: Rows,
    /// `||d||` at each row.
    pub d_norm: Vec<f64>,
    /// What the rows hold.
    pub columns: Columns,
    /// When the rows hold some of the agents only (`[output] agents`): at each row, the
    /// mean `x_avg` of every agent's `x_i`. Empty when the rows are whole states (take it
    /// from them: [`crate::metrics::x_avg`]).
    pub x_avg: Vec<f64>,
    /// When the rows hold some of the agents only: at each row, the tracking error
    /// `max_i |x_i - x0|` over every agent but the compromised ones (docs/MODEL.md).
    /// Empty when the rows are whole states ([`crate::metrics::tracking_error`]).
    pub tracking: Vec<f64>,
    /// When recording stopped because `trajectory.csv` would exceed `[output]
    /// max_bytes` (the run itself went on).
    pub truncated_at: Option<f64>,
}

/// Rows of equal length stored one after the other in one vector (no allocation per
/// row). Indexing gives a row as a slice; iteration goes over the rows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Rows {
    data: Vec<f64>,
    width: usize,
    len: usize,
}

impl Rows {
    /// No rows yet, each of `width` numbers.
    pub fn with_width(width: usize) -> Self {
        Rows {
            width,
            ..Rows::default()
        }
    }

    /// Numbers per row (set by the first row pushed).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Appends a row.
    ///
    /// # Panics
    ///
    /// When `row` is not as long as the rows before it.
    pub fn push(&mut self, row: &[f64]) {
        if self.len == 0 {
            self.width = row.len();
        }
        assert_eq!(row.len(), self.width, "a row of {} numbers", self.width);
        self.data.extend_from_slice(row);
        self.len += 1;
    }

    /// Appends a row written by `fill` into a slice of [`Rows::width`] numbers (zeros
    /// on entry).
    pub fn push_with(&mut self, fill: impl FnOnce(&mut [f64])) {
        let start = self.data.len();
        self.data.resize(start + self.width, 0.0);
        fill(&mut self.data[start..]);
        self.len += 1;
    }

    /// Row `k`, if there is one.
    pub fn get(&self, k: usize) -> Option<&[f64]> {
        (k < self.len).then(|| &self.data[k * self.width..(k + 1) * self.width])
    }

    /// The last row.
    pub fn last(&self) -> Option<&[f64]> {
        self.len.checked_sub(1).and_then(|k| self.get(k))
    }

    /// The rows in order.
    pub fn iter(&self) -> RowsIter<'_> {
        RowsIter {
            rows: self,
            front: 0,
            back: self.len,
        }
    }

    /// Every number, row after row.
    pub fn as_flat(&self) -> &[f64] {
        &self.data
    }
}

impl std::ops::Index<usize> for Rows {
    type Output = [f64];
    fn index(&self, k: usize) -> &[f64] {
        self.get(k)
            .unwrap_or_else(|| panic!("row {k} of {} rows", self.len))
    }
}

impl<'a> IntoIterator for &'a Rows {
    type Item = &'a [f64];
    type IntoIter = RowsIter<'a>;
    fn into_iter(self) -> RowsIter<'a> {
        self.iter()
    }
}

/// The rows of a [`Rows`], in order.
#[derive(Debug, Clone)]
pub struct RowsIter<'a> {
    rows: &'a Rows,
    front: usize,
    back: usize,
}

impl<'a> Iterator for RowsIter<'a> {
    type Item = &'a [f64];
    fn next(&mut self) -> Option<&'a [f64]> {
        if self.front >= self.back {
            return None;
        }
        self.front += 1;
        self.rows.get(self.front - 1)
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.back - self.front;
        (n, Some(n))
    }
}

impl DoubleEndedIterator for RowsIter<'_> {
    fn next_back(&mut self) -> Option<Self::Item> {
        if self.front >= self.back {
            return None;
        }
        self.back -= 1;
        self.rows.get(self.back)
    }
}

impl ExactSizeIterator for RowsIter<'_> {}

/// The layout of recorded rows: `x` and `z` of the recorded agents, the internal
/// variables (one per layer, or one per recorded agent), then the extra states.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Columns {
    /// Recorded agents, 0-based.
    pub agents: Vec<usize>,
    /// Internal variables per layer in a row (1, or one per recorded agent).
    pub internal: usize,
    /// Extra states per row (all of them).
    pub extra: usize,
    /// Whether every agent is recorded (the row is the whole state vector).
    pub all: bool,
}

impl Columns {
    /// Number of recorded agents.
    pub fn n(&self) -> usize {
        self.agents.len()
    }
    /// Offset of the `eta` values in a row.
    pub fn eta(&self) -> usize {
        2 * self.n()
    }
    /// Offset of the `nu` values in a row.
    pub fn nu(&self) -> usize {
        2 * self.n() + self.internal
    }
    /// Offset of the extra states in a row.
    pub fn extra_start(&self) -> usize {
        2 * self.n() + 2 * self.internal
    }
}

/// Counters of the integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Stats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps (adaptive), including those refined for event accuracy.
    pub rejected: usize,
    /// Steps retried shorter for event accuracy (adaptive).
    pub refined: usize,
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
    /// Largest estimated `|g| / threshold` on the true solution at a located event
    /// (adaptive): the interpolant's residual plus the embedded error estimate of `g`.
    pub max_event_residual: f64,
    /// Largest `|g| / threshold` on the dense output at a located event (how exactly the
    /// root of the interpolated condition was found).
    pub max_interpolant_residual: f64,
    /// Entries of the held inputs changed by per-agent deliveries (O(degree) per event).
    pub held_updates: u64,
    /// Wall time of the simulation alone (no parsing, no output), seconds.
    pub solve_s: f64,
}

/// Maxima observed along the run.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Observed {
    /// `max ||x'||`.
    pub max_dx: f64,
    /// `max ||z'||`.
    pub max_dz: f64,
    /// `max ||d||`.
    pub max_d_norm: f64,
    /// Smallest `eta` and `nu` seen.
    pub min_internal: f64,
    /// Largest `|u_i|` commanded, per agent.
    pub max_abs_u: Vec<f64>,
    /// Time each agent's commanded input exceeded its dynamics' limit, seconds.
    pub saturated_time: Vec<f64>,
    /// Per-agent rules: `max |x_i'|` and `max |z_i'|` per agent (empty otherwise).
    pub max_rate: [Vec<f64>; 2],
}

/// Transmissions per sender: counts and smallest intervals, kept even when the event log
/// itself is switched off.
#[derive(Debug, Clone, Default)]
pub struct SenderStats {
    /// Transmissions (after the initial one) per sender, `[layer][agent]` (one sender
    /// per layer for layer-wide rules).
    pub count: [Vec<u64>; 2],
    /// Smallest interval between two consecutive transmissions of the same sender.
    pub min_interval: [Vec<f64>; 2],
}

/// The result of a simulation.
#[derive(Debug, Clone)]
pub struct Run {
    /// Recorded samples.
    pub trajectory: Trajectory,
    /// All transmissions after the initial ones, in time order (empty when
    /// `[output] events = false`).
    pub events: Vec<Event>,
    /// Per-sender counts and smallest intervals.
    pub senders: SenderStats,
    /// Integration counters.
    pub stats: Stats,
    /// Observed maxima.
    pub observed: Observed,
    /// Why the run ended.
    pub termination: Termination,
    /// Time reached.
    pub t_final: f64,
    /// Final state (the whole state vector, laid out as [`crate::model::Layout`]).
    pub y_final: Vec<f64>,
}

/// The first figure of a completed run that is not a finite number, as a termination:
/// a run whose states stayed finite can still overflow in what is computed from them.
pub fn overflow(observed: &Observed, y_final: &[f64]) -> Option<Termination> {
    let scalars = [
        ("the largest ||x'|| (M_x)", observed.max_dx),
        ("the largest ||z'|| (M_z)", observed.max_dz),
        ("the attack's largest norm ||d||", observed.max_d_norm),
        ("the smallest internal variable", observed.min_internal),
    ];
    let lists = [
        ("the final state", y_final),
        ("the largest |u_i|", &observed.max_abs_u[..]),
        ("the largest |x_i'|", &observed.max_rate[0][..]),
        ("the largest |z_i'|", &observed.max_rate[1][..]),
    ];
    scalars
        .into_iter()
        .find(|(_, v)| !v.is_finite())
        .or_else(|| {
            lists
                .into_iter()
                .find_map(|(what, v)| v.iter().find(|x| !x.is_finite()).map(|&x| (what, x)))
        })
        .map(|(what, value)| Termination::Overflow { what, value })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_events_guard_writes_its_mean_by_the_number_rule() {
        let t = Termination::TooManyEvents {
            t: 0.5,
            limit: 5,
            senders: 2,
            busiest: (Layer::Auxiliary, None, 4),
        };
        let text = t.describe();
        assert!(
            text.contains("from 2 senders (2.5 each on average"),
            "{text}"
        );
    }

    #[test]
    fn zeno_diagnosis_shows_why_an_interval_is_below_its_floor() {
        let near = Termination::Zeno {
            t: 2.0e-9,
            layer: Layer::Physical,
            agent: None,
            interval: 0.99999999e-9,
            floor: 1e-9,
        };
        let text = near.describe();
        assert!(text.contains("at t = 2×10⁻⁹:"), "{text}");
        assert!(
            text.contains("9.9999999e-10 s apart, below solver.min_interval = 1e-9 s"),
            "{text}"
        );
        let far = Termination::Zeno {
            t: 1.5,
            layer: Layer::Physical,
            agent: None,
            interval: 1e-12,
            floor: 1e-9,
        };
        let text = far.describe();
        assert!(
            text.contains("10⁻¹² s apart, below solver.min_interval = 10⁻⁹ s"),
            "{text}"
        );
    }
}
