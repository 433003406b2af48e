//! The summary of a run: event statistics per layer, the final state, the theory's bounds
//! beside what was observed, and the conditions (the contract of `summary.json`).

use crate::scenario::Scenario;
use crate::sim::{Method, Run, Stats, Termination};
use crate::theory::{self, Condition, MietBounds};
use crate::trigger::Layer;
use serde::Serialize;

/// Event statistics of one layer. Intervals are between consecutive transmissions,
/// the initial one at `t = 0` included; the count excludes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LayerEvents {
    /// Transmissions after `t = 0`.
    pub count: usize,
    /// Smallest inter-event time.
    pub min_interval: Option<f64>,
    /// Mean inter-event time.
    pub mean_interval: Option<f64>,
    /// Largest inter-event time.
    pub max_interval: Option<f64>,
    /// Whether every interval is at least the MIET bound (`None` without a bound).
    pub respects_miet: Option<bool>,
    /// Per-agent rules: each agent's count, smallest interval between two of its own
    /// transmissions, and its Theorem 2 bound with `M_i = max |x_i'|` (or `|z_i'|`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub per_agent: Option<Vec<AgentEvents>>,
}

/// One agent's transmissions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentEvents {
    /// The agent, 1-based.
    pub agent: usize,
    /// Transmissions after the initial one.
    pub count: u64,
    /// Smallest interval between two consecutive transmissions of this agent, seconds.
    pub min_interval: Option<f64>,
    /// The per-agent Theorem 2 bound, seconds.
    pub miet: Option<f64>,
}

/// Both layers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EventsSummary {
    /// Physical layer.
    pub physical: LayerEvents,
    /// Auxiliary layer.
    pub auxiliary: LayerEvents,
}

/// The state at the end.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FinalState {
    /// Physical states.
    pub x: Vec<f64>,
    /// Auxiliary states.
    pub z: Vec<f64>,
    /// Mean physical state.
    pub x_avg: f64,
    /// `x0 - x_avg`.
    pub leader_minus_avg: f64,
    /// Largest `|x_i - x0|` over the last tenth of the horizon (`None` when the run
    /// stopped before reaching it).
    pub max_abs_error_last_tenth: Option<f64>,
    /// `||xt||^2 / g1^2 + ||z||^2 / g2^2` at the end (< 1 inside the consensus ellipse;
    /// `None` for a run that did not complete).
    pub ellipse_value: Option<f64>,
}

/// Bounds of the theory with the observed derivative maxima.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoundsSummary {
    /// MIET bound of the physical layer.
    pub miet_physical: Option<f64>,
    /// MIET bound of the auxiliary layer.
    pub miet_auxiliary: Option<f64>,
    /// Static trigger: the direct bound (see [`MietBounds::static_direct`]).
    pub miet_static_direct: Option<f64>,
    /// Observed `M_x = max ||x'||`.
    pub observed_max_dx: f64,
    /// Observed `M_z = max ||z'||`.
    pub observed_max_dz: f64,
    /// Consensus ellipse semi-axis for `||xt||`.
    pub g1: Option<f64>,
    /// Consensus ellipse semi-axis for `||z||`.
    pub g2: Option<f64>,
    /// The bound on `||d||` that `g1`, `g2` and the conditions use: the trigger's
    /// `attack_bound` when the scenario gives one, else the largest `||d||` observed.
    pub attack_bound: Option<f64>,
    /// Where `attack_bound` comes from: `"given"` (the scenario) or `"observed"` (the
    /// largest `||d(t)||` of this run).
    pub attack_bound_source: Option<&'static str>,
}

/// The attack along the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AttackSummary {
    /// Kind.
    pub kind: String,
    /// Largest `||d||`.
    pub max_norm: f64,
    /// Mean `||d||` over the recorded rows.
    pub mean_norm: f64,
}

/// The robots of a unicycle scenario along the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotSummary {
    /// Circle radii, m.
    pub radii: Vec<f64>,
    /// Effective turn-rate limit of each robot, rad/s.
    pub turn_limit: Vec<f64>,
    /// Fraction of the run each robot's commanded input exceeded its limit.
    pub saturated_fraction: Vec<f64>,
    /// Largest commanded `|w|` (before saturation), rad/s.
    pub max_abs_w: Vec<f64>,
    /// Largest commanded `|v| = r |w|` (before saturation), m/s.
    pub max_abs_v: Vec<f64>,
    /// Largest `| ||p_i|| - r_i |` over the recorded rows, m.
    pub max_radius_error: Vec<f64>,
}

/// The summary of a run (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub name: String,
    /// Horizon.
    pub t_end: f64,
    /// Time reached.
    pub t_final: f64,
    /// Inter-layer gain.
    pub beta: f64,
    /// Trigger kind.
    pub trigger: String,
    /// Integration method.
    pub method: String,
    /// Why the run ended.
    pub termination: Termination,
    /// The termination in words.
    pub diagnosis: String,
    /// Events.
    pub events: EventsSummary,
    /// Final state.
    #[serde(rename = "final")]
    pub final_state: FinalState,
    /// Bounds.
    pub bounds: BoundsSummary,
    /// Conditions of the theorems.
    pub conditions: Vec<Condition>,
    /// The attack.
    pub attack: AttackSummary,
    /// Integration counters.
    pub stats: Stats,
    /// Robots (unicycle dynamics only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robots: Option<RobotSummary>,
    /// Hardware effects in force (only when any is on).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hardware: Option<crate::scenario::Hardware>,
}

fn robot_summary(sc: &Scenario, run: &Run) -> Option<RobotSummary> {
    let r = sc.robots.as_ref()?;
    let n = sc.agents();
    // The robots' planar positions are the extra states, which every row holds whole,
    // after the recorded agents' states and internal variables (`output.agents` may
    // record fewer agents; the distributed rule has one internal variable per agent).
    let base = run.trajectory.columns.extra_start();
    let t = run.t_final.max(f64::MIN_POSITIVE);
    let max_radius_error = (0..n)
        .map(|i| {
            run.trajectory
                .y
                .iter()
                .filter_map(|y| Some((*y.get(base + 2 * i)?, *y.get(base + 2 * i + 1)?)))
                .map(|(px, py)| (px.hypot(py) - r.radii[i]).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    Some(RobotSummary {
        radii: r.radii.clone(),
        turn_limit: r.turn_limit.clone(),
        saturated_fraction: run.observed.saturated_time.iter().map(|s| s / t).collect(),
        max_abs_w: run.observed.max_abs_u.clone(),
        max_abs_v: run
            .observed
            .max_abs_u
            .iter()
            .zip(&r.radii)
            .map(|(u, r)| u * r)
            .collect(),
        max_radius_error,
    })
}

/// `x_avg = mean_i x_i` at each recorded row, over every agent whichever `[output]
/// agents` records.
pub fn x_avg(sc: &Scenario, run: &Run) -> Vec<f64> {
    let tr = &run.trajectory;
    if !tr.columns.all {
        return tr.x_avg.clone();
    }
    let n = sc.agents();
    tr.y.iter()
        .map(|y| y[..n].iter().sum::<f64>() / n as f64)
        .collect()
}

/// The tracking error `max_i |x_i - x0|` at each recorded row, over every agent but the
/// compromised ones (docs/MODEL.md), whichever `[output] agents` records: what
/// `max_abs_error_last_tenth` and `compare` take, as the single-layer protocols do.
pub fn tracking_error(sc: &Scenario, run: &Run) -> Vec<f64> {
    let tr = &run.trajectory;
    if !tr.columns.all {
        return tr.tracking.clone();
    }
    let compromised = sc.attack.compromised();
    tr.y.iter()
        .map(|y| {
            y[..sc.agents()]
                .iter()
                .enumerate()
                .filter(|(i, _)| !compromised.contains(i))
                .map(|(_, v)| (v - sc.leader).abs())
                .fold(0.0, f64::max)
        })
        .collect()
}

/// Times of each layer's transmissions, `t = 0` first.
pub fn transmission_times(run: &Run, layer: Layer) -> Vec<f64> {
    std::iter::once(0.0)
        .chain(run.events.iter().filter(|e| e.layer == layer).map(|e| e.t))
        .collect()
}

fn layer_events(sc: &Scenario, run: &Run, layer: Layer, bound: Option<f64>) -> LayerEvents {
    if sc.trigger.is_per_agent() {
        return agent_events(sc, run, layer);
    }
    let times = transmission_times(run, layer);
    let iv: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    let (min, mean, max) = if iv.is_empty() {
        (None, None, None)
    } else {
        (
            Some(iv.iter().copied().fold(f64::INFINITY, f64::min)),
            Some(iv.iter().sum::<f64>() / iv.len() as f64),
            Some(iv.iter().copied().fold(0.0, f64::max)),
        )
    };
    let count = if run.events.is_empty() {
        run.senders.count[layer.index()].iter().sum::<u64>() as usize
    } else {
        iv.len()
    };
    let min = min.or_else(|| {
        let m = run.senders.min_interval[layer.index()]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        m.is_finite().then_some(m)
    });
    LayerEvents {
        count,
        min_interval: min,
        mean_interval: mean,
        max_interval: max,
        respects_miet: respects(bound, min),
        per_agent: None,
    }
}

// Relative slack for rounding in the event times (periodic: m == h up to ulps).
fn respects(bound: Option<f64>, min: Option<f64>) -> Option<bool> {
    match (bound, min) {
        (Some(b), Some(m)) => Some(m >= b * (1.0 - 1e-9)),
        _ => None,
    }
}

/// Per-agent rules: sums and minima over the agents, and each agent's own numbers. The
/// per-agent bound is Theorem 2's with agent `i`'s own constants: `tau_x,i >= sqrt(alpha_x
/// Omega_i) / (2 M_x,i)` (and `sqrt(alpha_z mu_i) / (2 M_z,i)`), since agent i's
/// condition is `e_i^2 >= alpha_x (eta_i + Omega_i)` with `eta_i >= 0` and
/// `|d e_i / dt| = |x_i'| <= M_x,i`.
fn agent_events(sc: &Scenario, run: &Run, layer: Layer) -> LayerEvents {
    let li = layer.index();
    let counts = &run.senders.count[li];
    let mins = &run.senders.min_interval[li];
    let coef = sc.trigger.as_dynamic().map(|d| match layer {
        Layer::Physical => (d.alpha_x * d.omega).sqrt(),
        Layer::Auxiliary => (d.alpha_z * d.mu).sqrt(),
    });
    let rates = &run.observed.max_rate[li];
    let per: Vec<AgentEvents> = counts
        .iter()
        .zip(mins)
        .enumerate()
        .map(|(i, (&count, &m))| AgentEvents {
            agent: i + 1,
            count,
            min_interval: m.is_finite().then_some(m),
            miet: match (coef, rates.get(i)) {
                (Some(c), Some(&r)) if r > 0.0 => Some(c / (2.0 * r)),
                _ => None,
            },
        })
        .collect();
    let total: u64 = counts.iter().sum();
    let min = mins.iter().copied().fold(f64::INFINITY, f64::min);
    let respects_miet = if per.iter().all(|a| a.miet.is_some()) && total > 0 {
        Some(per.iter().all(|a| match (a.miet, a.min_interval) {
            (Some(b), Some(m)) => m >= b * (1.0 - 1e-9),
            _ => true,
        }))
    } else {
        None
    };
    let span = run.t_final;
    LayerEvents {
        count: total as usize,
        min_interval: min.is_finite().then_some(min),
        // Over all agents' sends: N t_final / count (it counts the time after each agent's
        // last send as well, so it is at most a little high).
        mean_interval: (total > 0).then(|| span * counts.len() as f64 / total as f64),
        max_interval: None,
        respects_miet,
        per_agent: Some(per),
    }
}

/// Builds the summary of `run` for its scenario.
pub fn summarize(sc: &Scenario, run: &Run) -> Summary {
    let n = sc.agents();
    let x = run.y_final[..n].to_vec();
    let z = run.y_final[n..2 * n].to_vec();
    let x_avg = x.iter().sum::<f64>() / n as f64;
    let tail_start = 0.9 * sc.t_end;
    let reached_tail = run.t_final >= tail_start;
    let max_abs_error_last_tenth = reached_tail.then(|| {
        run.trajectory
            .t
            .iter()
            .zip(tracking_error(sc, run))
            .filter(|(t, _)| **t >= tail_start)
            .map(|(_, e)| e)
            .fold(0.0, f64::max)
    });
    let obs = &run.observed;
    let ellipse = theory::ellipse(sc, Some(obs.max_d_norm));
    let ellipse_value = ellipse
        .filter(|_| run.termination.completed())
        .map(|(g1, g2)| {
            let xt2: f64 = x.iter().map(|v| (v - sc.leader).powi(2)).sum();
            let z2: f64 = z.iter().map(|v| v * v).sum();
            xt2 / (g1 * g1) + z2 / (g2 * g2)
        });
    let miet: MietBounds = theory::miet(sc, obs.max_dx, obs.max_dz);
    let mean_norm = if run.trajectory.d_norm.is_empty() {
        0.0
    } else {
        run.trajectory.d_norm.iter().sum::<f64>() / run.trajectory.d_norm.len() as f64
    };
    Summary {
        name: sc.name.clone(),
        t_end: sc.t_end,
        t_final: run.t_final,
        beta: sc.beta,
        trigger: sc.trigger.name().to_string(),
        method: match sc.solver.method {
            Method::Adaptive { .. } => "adaptive".into(),
            Method::Euler { .. } => "euler".into(),
        },
        termination: run.termination.clone(),
        diagnosis: run.termination.describe(),
        events: EventsSummary {
            physical: layer_events(sc, run, Layer::Physical, miet.physical),
            auxiliary: layer_events(sc, run, Layer::Auxiliary, miet.auxiliary),
        },
        final_state: FinalState {
            x,
            z,
            x_avg,
            leader_minus_avg: sc.leader - x_avg,
            max_abs_error_last_tenth,
            ellipse_value,
        },
        bounds: BoundsSummary {
            miet_physical: miet.physical,
            miet_auxiliary: miet.auxiliary,
            miet_static_direct: miet.static_direct,
            observed_max_dx: obs.max_dx,
            observed_max_dz: obs.max_dz,
            g1: ellipse.map(|e| e.0),
            g2: ellipse.map(|e| e.1),
            attack_bound: theory::effective_attack_bound(sc, Some(obs.max_d_norm)),
            attack_bound_source: theory::effective_attack_bound(sc, Some(obs.max_d_norm)).map(
                |_| match theory::effective_attack_bound(sc, None) {
                    Some(_) => "given",
                    None => "observed",
                },
            ),
        },
        conditions: theory::conditions(sc, Some(obs.max_d_norm)),
        attack: AttackSummary {
            kind: sc.attack.name().to_string(),
            max_norm: obs.max_d_norm,
            mean_norm,
        },
        stats: run.stats,
        robots: robot_summary(sc, run),
        hardware: (sc.hardware != crate::scenario::Hardware::default()).then_some(sc.hardware),
    }
}
