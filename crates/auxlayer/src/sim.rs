//! The simulator: drives the integrator over the hybrid system, locates events, applies
//! transmissions, records the trajectory and stops with a diagnosis on numerical trouble.
//!
//! # Event rule
//! Adaptive mode: after every accepted step the trigger functions are sampled at the nine
//! isolation nodes of the step's dense output, and the first root of each layer's function
//! is isolated exactly (see [`crate::integrate::RootIsolator`]). The event time `t*` is the
//! earliest root over the layers; the state at `t*` is the dense output there. A layer
//! whose own root lies within [`SIMULTANEOUS`] seconds of `t*` (relative to `1 + t*`), or
//! whose trigger function at `t*` is within [`SIMULTANEOUS`] of zero relative to its
//! threshold, transmits at the same instant; all transmissions at one instant use the
//! state at `t*` (the held samples of one layer do not enter the other layer's trigger, so
//! the order does not matter). The rest of the step is discarded and integration restarts
//! at `t*` with the new held samples. A coupled trigger (static, periodic) makes both
//! layers transmit at every event.
//!
//! Euler mode (the paper's method): `y += dt f(t, y)`; after each step every condition is
//! checked on the post-step state and each layer whose condition holds transmits at the
//! post-step time.

use crate::integrate::{initial_step, next_step, Dopri5, RootIsolator, DEGREE};
use crate::linalg::norm2;
use crate::model::{Held, System};
use crate::rng::SplitMix64;
use crate::scenario::Scenario;
use crate::trigger::{EventRule, Layer, Measures, RuleKind};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

thread_local! {
    /// Whether the fixed-size Euler loop may be used (tests switch it off to compare).
    static FAST_PATH: std::cell::Cell<bool> = const { std::cell::Cell::new(true) };
}

/// Relative tolerance under which two layers' events count as simultaneous.
pub const SIMULTANEOUS: f64 = 1e-12;

/// How to integrate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case")]
pub enum Method {
    /// Dormand-Prince 5(4) with error control, dense output and exact event location.
    Adaptive {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
    },
    /// Forward Euler with a fixed step (the paper's method).
    Euler {
        /// Step, seconds.
        dt: f64,
    },
}

/// Solver settings, validated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SolverConfig {
    /// Integration method.
    pub method: Method,
    /// Recording interval of the trajectory, seconds (events are recorded as well).
    pub record_dt: f64,
    /// The run stops when the total number of transmissions (both layers, the initial
    /// ones excluded) exceeds this.
    pub max_events: usize,
    /// The run stops ("practical Zeno") when two transmissions of one layer are closer
    /// than this, seconds.
    pub min_interval: f64,
    /// The run stops when a state's magnitude exceeds this.
    pub divergence_limit: f64,
    /// Event accuracy (adaptive): a step with an event is refined until the dense
    /// output's estimated error in each trigger function is below `event_rtol` times its
    /// threshold.
    pub event_rtol: f64,
    /// The run stops after this many steps.
    pub max_steps: u64,
    /// The run stops after this much wall-clock time, seconds.
    pub max_wall_s: f64,
    /// How a per-agent rule's events are processed in adaptive mode.
    pub agent_events: AgentEvents,
}

/// How the adaptive method processes the events of a per-agent rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AgentEvents {
    /// Each event ends the step there and integration restarts (the reference; O(N)
    /// work per event).
    Exact,
    /// The first crossing of every agent in an accepted step is located and the step's
    /// events are applied in time order at its end (O(degree) per event).
    Batched,
}

/// What a run records, validated (`[output]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recording {
    /// Add a trajectory row at every event (besides the `record_dt` grid).
    pub record_events: bool,
    /// The agents (0-based) whose states are recorded; `None`: all.
    pub agents: Option<Vec<usize>>,
    /// Keep the event log (`events.csv`).
    pub events: bool,
    /// Largest trajectory size, bytes (estimated before the run).
    pub max_bytes: u64,
}

impl Default for Recording {
    fn default() -> Self {
        Recording {
            record_events: true,
            agents: None,
            events: true,
            max_bytes: 1 << 30,
        }
    }
}

/// One transmission.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Event {
    /// Time, seconds.
    pub t: f64,
    /// The layer that transmitted.
    pub layer: Layer,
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
    },
    /// Two transmissions of one layer closer than the floor.
    Zeno {
        /// Time.
        t: f64,
        /// The layer.
        layer: Layer,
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
        /// The step.
        dt: f64,
    },
    /// The adaptive step size fell below what floating point can resolve.
    StepSizeTooSmall {
        /// Time.
        t: f64,
        /// Step size.
        h: f64,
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
                "a state became NaN or infinite after t = {t:.6}; the system is numerically unstable (check gains, attack and step size)"
            ),
            Termination::Diverged { t, magnitude, limit } => format!(
                "diverged at t = {t:.6}: |state| = {magnitude:.3e} exceeds solver.divergence_limit = {limit:.1e}"
            ),
            Termination::TooManyEvents { t, limit } => format!(
                "more than solver.max_events = {limit} transmissions by t = {t:.6}; the event rate is running away (raise max_events if this is expected)"
            ),
            Termination::Zeno { t, layer, interval, floor } => format!(
                "practical Zeno at t = {t:.9}: two {} transmissions {interval:.3e} s apart, below solver.min_interval = {floor:.1e} s",
                layer.name()
            ),
            Termination::EveryStep { t, layer, dt } => format!(
                "practical Zeno at the step size at t = {t:.6}: the {} layer transmitted at {EULER_ZENO_STEPS} consecutive Euler steps (solver.dt = {dt:e}); its inter-event times are below the step: reduce solver.dt (or beta)",
                layer.name()
            ),
            Termination::StepSizeTooSmall { t, h } => format!(
                "step size {h:.3e} too small at t = {t:.9}; the right-hand side is too stiff or discontinuous for the tolerances"
            ),
        }
    }
}

/// Recorded samples: one row per record time and per event.
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    /// Times.
    pub t: Vec<f64>,
    /// State rows `[x, z, eta, nu, extra]`.
    pub y: Vec<Vec<f64>>,
    /// `||d||` at each row.
    pub d_norm: Vec<f64>,
}

impl Trajectory {
    fn push(&mut self, t: f64, y: &[f64], d_norm: f64) {
        if self.t.last() == Some(&t) {
            return;
        }
        self.t.push(t);
        self.y.push(y.to_vec());
        self.d_norm.push(d_norm);
    }
}

/// Counters of the integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Stats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps (adaptive).
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
    /// Largest `|g| / threshold` at a located event (adaptive mode).
    pub max_event_residual: f64,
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
}

/// The result of a simulation.
#[derive(Debug, Clone)]
pub struct Run {
    /// Recorded samples.
    pub trajectory: Trajectory,
    /// All transmissions after the initial one, in time order.
    pub events: Vec<Event>,
    /// Integration counters.
    pub stats: Stats,
    /// Observed maxima.
    pub observed: Observed,
    /// Why the run ended.
    pub termination: Termination,
    /// Time reached.
    pub t_final: f64,
    /// Final state.
    pub y_final: Vec<f64>,
}

/// Hooks called while a simulation runs (progress bars, live plots).
pub trait Observer {
    /// Called now and then with the current time.
    fn progress(&mut self, _t: f64) {}
}

impl Observer for () {}

/// Simulates a scenario.
pub fn simulate(sc: &Scenario) -> Run {
    simulate_with(sc, &mut ())
}

/// Simulates a scenario, reporting progress to `observer`.
pub fn simulate_with(sc: &Scenario, observer: &mut dyn Observer) -> Run {
    let mut d = Driver::new(sc);
    match sc.solver.method {
        Method::Adaptive { rtol, atol } => d.adaptive(rtol, atol, observer),
        Method::Euler { dt } => d.euler(dt, observer),
    }
    d.finish()
}

struct Driver<'a> {
    sc: &'a Scenario,
    sys: System<'a>,
    y: Vec<f64>,
    held: Held,
    t: f64,
    traj: Trajectory,
    events: Vec<Event>,
    stats: Stats,
    observed: Observed,
    termination: Termination,
    next_record: usize,
    consecutive: [usize; 2],
    /// Messages in flight: delivery time, layer, value.
    pending: VecDeque<(f64, Layer, Vec<f64>)>,
    /// Index of the next controller cycle (sampled control).
    next_tick: usize,
    /// `max ||x'||^2`, `max ||z'||^2`.
    max_d2: [f64; 2],
    /// Input limit of each agent's dynamics, when any.
    limits: Option<Vec<f64>>,
    /// Scratch for the attack at recorded rows.
    dbuf: Vec<f64>,
}

impl<'a> Driver<'a> {
    fn new(sc: &'a Scenario) -> Self {
        let sys = System::new(sc);
        let y = sys.initial_state(&sc.initial_x, &sc.initial_z, sc.eta0, sc.nu0);
        let held = sys.initial_held(&y);
        let n = sys.agents();
        Driver {
            sc,
            sys,
            y,
            held,
            t: 0.0,
            traj: Trajectory::default(),
            events: Vec::new(),
            stats: Stats::default(),
            observed: Observed {
                min_internal: sc.eta0.min(sc.nu0),
                max_abs_u: vec![0.0; n],
                saturated_time: vec![0.0; n],
                ..Observed::default()
            },
            termination: Termination::Completed,
            next_record: 0,
            consecutive: [0; 2],
            pending: VecDeque::new(),
            next_tick: 0,
            max_d2: [0.0; 2],
            dbuf: Vec::new(),
            limits: (0..n)
                .map(|i| sc.dynamics.input_limit(i))
                .collect::<Option<Vec<f64>>>(),
        }
    }

    /// The next time at which the right-hand side changes for a reason other than an
    /// event: an attack discontinuity, a message delivery or a controller cycle.
    fn next_breakpoint(&self) -> Option<f64> {
        let mut next = self.sys.attack.next_breakpoint(self.t);
        let mut take = |c: f64| next = Some(next.map_or(c, |b: f64| b.min(c)));
        if let Some(&(td, _, _)) = self.pending.front() {
            take(td);
        }
        if let Some(period) = self.sc.hardware.controller_period {
            take(self.next_tick as f64 * period);
        }
        next
    }

    /// Applies what is due at time `t`: deliveries and a controller cycle.
    fn process_breakpoints(&mut self, t: f64, work: &mut crate::model::Work) {
        let due = t + 1e-12 * (1.0 + t.abs());
        while self.pending.front().is_some_and(|p| p.0 <= due) {
            let (_, layer, value) = self.pending.pop_front().expect("front exists");
            self.sys.deliver(layer, &value, &mut self.held);
        }
        if let Some(period) = self.sc.hardware.controller_period {
            if self.next_tick as f64 * period <= due {
                let n = self.sys.agents();
                let hw = &self.sc.hardware;
                let mut xm = self.y[..n].to_vec();
                if hw.noise_std > 0.0 {
                    let mut rng = SplitMix64::new(
                        hw.noise_seed ^ (self.next_tick as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
                    );
                    for v in &mut xm {
                        *v += hw.noise_std * rng.next_normal();
                    }
                }
                self.held.u_hold = None;
                let u = self
                    .sys
                    .commanded_input(t, &xm, &self.y[n..2 * n], &self.held, work);
                self.held.u_hold = Some(u);
                // The next cycle strictly after t.
                while self.next_tick as f64 * period <= due {
                    self.next_tick += 1;
                }
            }
        }
    }

    #[inline]
    fn observe_input(&mut self, u: &[f64], h: f64) {
        for (m, ui) in self.observed.max_abs_u.iter_mut().zip(u) {
            *m = m.max(ui.abs());
        }
        if let Some(limits) = &self.limits {
            for ((s, ui), l) in self.observed.saturated_time.iter_mut().zip(u).zip(limits) {
                if ui.abs() > *l {
                    *s += h;
                }
            }
        }
    }

    fn finish(mut self) -> Run {
        self.observed.max_dx = self.max_d2[0].sqrt();
        self.observed.max_dz = self.max_d2[1].sqrt();
        Run {
            trajectory: self.traj,
            events: self.events,
            stats: self.stats,
            observed: self.observed,
            termination: self.termination,
            t_final: self.t,
            y_final: self.y,
        }
    }

    fn record_time(&self, k: usize) -> f64 {
        (k as f64 * self.sc.solver.record_dt).min(self.sc.t_end)
    }

    /// `||d||` at a recorded row; the largest one is the run's observed attack size.
    fn d_norm(&mut self, t: f64, y: &[f64]) -> f64 {
        let n = self.sys.agents();
        let mut d = std::mem::take(&mut self.dbuf);
        d.resize(n, 0.0);
        self.sys.attack.apply(t, &y[..n], &mut d);
        let v = norm2(&d).sqrt();
        self.dbuf = d;
        self.observed.max_d_norm = self.observed.max_d_norm.max(v);
        v
    }

    /// Tracks `max ||x'||^2` and `max ||z'||^2` (square roots taken at the end).
    #[inline]
    fn observe_derivative(&mut self, dy: &[f64]) {
        let n = self.sys.agents();
        self.max_d2[0] = self.max_d2[0].max(norm2(&dy[..n]));
        self.max_d2[1] = self.max_d2[1].max(norm2(&dy[n..2 * n]));
    }

    /// Checks the state; sets the termination and returns false on trouble.
    fn healthy(&mut self, t: f64, y: &[f64]) -> bool {
        let n = self.sys.agents();
        let limit = self.sc.solver.divergence_limit;
        let sum: f64 = norm2(y);
        if sum <= limit * limit {
            // Finite, and no entry can exceed the limit.
            self.observed.min_internal = self.observed.min_internal.min(y[2 * n]).min(y[2 * n + 1]);
            return true;
        }
        if y.iter().any(|v| !v.is_finite()) {
            self.termination = Termination::NonFinite { t: self.t };
            return false;
        }
        let magnitude = y.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if magnitude > limit {
            self.termination = Termination::Diverged {
                t,
                magnitude,
                limit,
            };
            return false;
        }
        self.observed.min_internal = self.observed.min_internal.min(y[2 * n]).min(y[2 * n + 1]);
        true
    }

    /// Applies a transmission; returns false when a guard stops the run.
    fn transmit(&mut self, layer: Layer, t: f64, y: &[f64], step_dt: Option<f64>) -> bool {
        let interval = t - self.held.last[layer.index()];
        self.sys.send(layer, t, y, &mut self.held);
        let n = self.sys.agents();
        let value = match layer {
            Layer::Physical => &y[..n],
            Layer::Auxiliary => &y[n..2 * n],
        };
        let delay = self.sc.hardware.delay;
        if delay > 0.0 {
            self.pending.push_back((t + delay, layer, value.to_vec()));
        } else {
            self.sys.deliver(layer, value, &mut self.held);
        }
        self.events.push(Event { t, layer });
        let floor = self.sc.solver.min_interval;
        if self.events.len() > self.sc.solver.max_events {
            self.termination = Termination::TooManyEvents {
                t,
                limit: self.sc.solver.max_events,
            };
            return false;
        }
        let i = layer.index();
        let every_step = step_dt.is_some_and(|dt| interval <= 1.5 * dt);
        self.consecutive[i] = if every_step {
            self.consecutive[i] + 1
        } else {
            0
        };
        if self.consecutive[i] >= EULER_ZENO_STEPS {
            self.termination = Termination::EveryStep {
                t,
                layer,
                dt: step_dt.unwrap_or(interval),
            };
            return false;
        }
        if interval < floor {
            self.termination = Termination::Zeno {
                t,
                layer,
                interval,
                floor,
            };
            return false;
        }
        true
    }

    fn adaptive(&mut self, rtol: f64, atol: f64, observer: &mut dyn Observer) {
        // The dynamic trigger runs as its concrete type (inlined); others through the trait.
        let trig: &'a RuleKind = self.sys.trigger;
        match trig.as_dynamic() {
            Some(d) => self.adaptive_with(d, rtol, atol, observer),
            None => self.adaptive_with(trig, rtol, atol, observer),
        }
    }

    fn adaptive_with<T: EventRule + ?Sized>(
        &mut self,
        trig: &T,
        rtol: f64,
        atol: f64,
        observer: &mut dyn Observer,
    ) {
        let dim = self.sys.dim();
        let n = self.sys.agents();
        let t_end = self.sc.t_end;
        let iso = RootIsolator::new();
        let mut st = Dopri5::new(dim);
        let mut work = self.sys.work();
        let coupled = self.sys.trigger.is_coupled();
        let continuous = self.sys.trigger.is_continuous();
        let channels = if continuous {
            0
        } else if coupled {
            1
        } else {
            2
        };
        let mut nodes_y = vec![vec![0.0; 2 * n + 2]; DEGREE + 1];
        let mut yev = vec![0.0; dim];
        let mut yrec = vec![0.0; dim];

        let y0 = self.y.clone();
        let d0 = self.d_norm(0.0, &y0);
        self.traj.push(0.0, &y0, d0);
        self.next_record = 1;
        self.process_breakpoints(0.0, &mut work);
        self.sys
            .rhs(0.0, &self.y, &self.held, &mut st.k[0], &mut work);
        self.stats.rhs_evals += 1;
        self.observe_derivative(&st.k[0]);
        let mut h = initial_step(&self.y, &st.k[0], rtol, atol, t_end);
        let mut breakpoint = self.next_breakpoint();
        let mut last_progress = 0usize;
        let mut g_start: Option<[f64; 2]> = None;

        while self.t < t_end {
            let stop = breakpoint.map_or(t_end, |b| b.min(t_end));
            let to_stop = stop - self.t;
            let hit_stop = h >= to_stop * (1.0 - 1e-12);
            let h_try = if hit_stop { to_stop } else { h };
            if h_try < 1e-14 * self.t.abs().max(1.0) {
                self.termination = Termination::StepSizeTooSmall {
                    t: self.t,
                    h: h_try,
                };
                return;
            }
            let (sys, held, t, y) = (&self.sys, &self.held, self.t, &self.y);
            let err = st.attempt(
                &mut |tt: f64, yy: &[f64], dy: &mut [f64]| {
                    sys.rhs_for(trig, tt, yy, held, dy, &mut work)
                },
                t,
                y,
                h_try,
                rtol,
                atol,
            );
            self.stats.rhs_evals += 6;
            if !err.is_finite() || err > 1.0 {
                self.stats.rejected += 1;
                if !err.is_finite() && h_try < 1e-10 {
                    self.termination = Termination::NonFinite { t: self.t };
                    return;
                }
                h = if err.is_finite() {
                    next_step(h_try, err)
                } else {
                    0.1 * h_try
                };
                continue;
            }
            let t_new = if hit_stop { stop } else { self.t + h_try };
            if !self.healthy(t_new, &st.ynew) {
                return;
            }
            st.accept(self.t, &self.y, h_try);
            self.stats.steps += 1;
            h = next_step(h_try, err);

            // Event location on the dense output.
            let mut theta_star = f64::INFINITY;
            let mut roots = [f64::INFINITY; 2];
            if channels > 0 {
                let mut samples = [[0.0; DEGREE + 1]; 2];
                for (j, &th) in iso.nodes().iter().enumerate() {
                    if j == 0 {
                        if let Some(g0) = g_start {
                            // The trigger at the step's start: the previous step's end.
                            samples[0][0] = g0[0];
                            samples[1][0] = g0[1];
                            continue;
                        }
                    }
                    // The end nodes are the step's own end points.
                    let yj: &[f64] = if j == 0 {
                        &self.y
                    } else if j == DEGREE {
                        &st.ynew
                    } else {
                        st.dense(th, &mut nodes_y[j]);
                        &nodes_y[j]
                    };
                    let tt = self.t + th * h_try;
                    let c = trig.evaluate(&self.sys.measures(trig, tt, yj, &self.held));
                    let g = [c[0].g, c[1].g];
                    samples[0][j] = g[0];
                    samples[1][j] = g[1];
                }
                for c in 0..channels {
                    if let Some(r) = iso.first_root(&samples[c]) {
                        roots[c] = r;
                        theta_star = theta_star.min(r);
                    }
                }
                // Valid at the next step's start unless an event changes the samples
                // (deliveries and controller cycles do not enter the triggers).
                g_start = Some([samples[0][DEGREE], samples[1][DEGREE]]);
            }

            if theta_star.is_finite() {
                let t_ev = if theta_star >= 1.0 {
                    t_new
                } else {
                    self.t + theta_star * h_try
                };
                st.dense(theta_star, &mut yev);
                self.record_until(&st, t_ev, &mut yrec);
                let c = trig.evaluate(&self.sys.measures(trig, t_ev, &yev, &self.held));
                let (g, thr) = ([c[0].g, c[1].g], [c[0].threshold, c[1].threshold]);
                let mut fire = [false; 2];
                for c in 0..channels {
                    let close_root = roots[c].is_finite()
                        && (roots[c] - theta_star) * h_try <= SIMULTANEOUS * (1.0 + t_ev);
                    let at_threshold = g[c] >= -SIMULTANEOUS * thr[c].abs();
                    fire[c] = close_root || at_threshold;
                    if fire[c] {
                        let residual = g[c].abs() / thr[c].abs().max(f64::MIN_POSITIVE);
                        self.stats.max_event_residual = self.stats.max_event_residual.max(residual);
                    }
                }
                if coupled {
                    fire = [true, true];
                }
                let dn = self.d_norm(t_ev, &yev);
                self.traj.push(t_ev, &yev, dn);
                g_start = None;
                self.observe_input(&work.u, t_ev - self.t);
                self.t = t_ev;
                self.y.copy_from_slice(&yev);
                for layer in Layer::BOTH {
                    if fire[layer.index()] && !self.transmit(layer, t_ev, &yev, None) {
                        return;
                    }
                }
                self.sys
                    .rhs(self.t, &self.y, &self.held, &mut st.k[0], &mut work);
                self.stats.rhs_evals += 1;
                breakpoint = self.next_breakpoint();
            } else {
                self.observe_input(&work.u, h_try);
                self.record_until(&st, t_new, &mut yrec);
                self.t = t_new;
                self.y.copy_from_slice(&st.ynew);
                if hit_stop && Some(stop) == breakpoint {
                    // The right-hand side changes here: restart from a fresh derivative.
                    self.process_breakpoints(self.t, &mut work);
                    self.sys
                        .rhs(self.t, &self.y, &self.held, &mut st.k[0], &mut work);
                    self.stats.rhs_evals += 1;
                    breakpoint = self.next_breakpoint();
                } else {
                    st.fsal();
                }
            }
            self.observe_derivative(&st.k[0]);
            let p = (self.t / t_end * 200.0) as usize;
            if p != last_progress {
                last_progress = p;
                observer.progress(self.t);
            }
        }
        let y = self.y.clone();
        let dn = self.d_norm(self.t, &y);
        self.traj.push(self.t, &y, dn);
    }

    /// Records the grid points in `(t_old, until]` of the last accepted step.
    fn record_until(&mut self, st: &Dopri5, until: f64, buf: &mut [f64]) {
        loop {
            let tr = self.record_time(self.next_record);
            if tr > until
                || self.next_record as f64 * self.sc.solver.record_dt > self.sc.t_end + 1e-12
            {
                break;
            }
            let theta = ((tr - st.t_old) / st.h_old).clamp(0.0, 1.0);
            st.dense(theta, buf);
            let dn = self.d_norm(tr, buf);
            self.traj.push(tr, buf, dn);
            self.next_record += 1;
        }
    }

    fn euler(&mut self, dt: f64, observer: &mut dyn Observer) {
        // The dynamic trigger runs as its concrete type (inlined); others through the trait.
        let trig: &'a RuleKind = self.sys.trigger;
        let hw = &self.sc.hardware;
        let plain = hw.controller_period.is_none() && hw.delay == 0.0 && self.limits.is_none();
        let affine = self.sys.affine_parts(&self.held).is_some();
        match trig.as_dynamic() {
            Some(d) if plain && affine && FAST_PATH.with(|f| f.get()) => match self.sys.agents() {
                1 => self.euler_fast::<1>(d, dt, observer),
                2 => self.euler_fast::<2>(d, dt, observer),
                3 => self.euler_fast::<3>(d, dt, observer),
                4 => self.euler_fast::<4>(d, dt, observer),
                5 => self.euler_fast::<5>(d, dt, observer),
                6 => self.euler_fast::<6>(d, dt, observer),
                7 => self.euler_fast::<7>(d, dt, observer),
                8 => self.euler_fast::<8>(d, dt, observer),
                _ => self.euler_with(d, dt, observer),
            },
            Some(d) => self.euler_with(d, dt, observer),
            None => self.euler_with(trig, dt, observer),
        }
    }

    /// The paper's Euler loop on fixed-size arrays, for the common case: a dynamic trigger,
    /// an affine right-hand side ([`System::affine_parts`]), no hardware effects. It
    /// computes exactly what the general loop computes (the same formulas, in the same
    /// order), with the state kept in registers.
    fn euler_fast<const N: usize>(
        &mut self,
        trig: &crate::trigger::Dynamic,
        dt: f64,
        observer: &mut dyn Observer,
    ) {
        let t_end = self.sc.t_end;
        let steps = (t_end / dt - 1e-9).ceil() as usize;
        let record_every = ((self.sc.solver.record_dt / dt).round() as usize).max(1);
        let limit2 = self.sc.solver.divergence_limit * self.sc.solver.divergence_limit;
        let mat = |m: &[f64]| -> [[f64; N]; N] {
            let mut out = [[0.0; N]; N];
            for (i, row) in out.iter_mut().enumerate() {
                row.copy_from_slice(&m[i * N..(i + 1) * N]);
            }
            out
        };
        let arr = |v: &[f64]| -> [f64; N] { v[..N].try_into().expect("N entries") };
        let (fm, f, hm, hv) = self
            .sys
            .affine_parts(&self.held)
            .expect("checked by the caller");
        let (fm, hm) = (mat(fm), mat(hm));
        let (mut fv, mut hv) = (arr(&f), arr(&hv));
        let (mut sx, mut sz) = (arr(&self.held.sent_x), arr(&self.held.sent_z));
        let mut x = arr(&self.y[..N]);
        let mut z = arr(&self.y[N..2 * N]);
        let (mut eta, mut nu) = (self.y[2 * N], self.y[2 * N + 1]);
        let d0 = self.d_norm(0.0, &self.y.clone());
        self.traj.push(0.0, &self.y.clone(), d0);
        let progress_every = (steps / 200).max(1);
        let (mut to_record, mut to_progress) = (record_every, progress_every);
        let mut yrow = self.y.clone();
        let (mut mx2, mut mz2, mut min_int) =
            (self.max_d2[0], self.max_d2[1], self.observed.min_internal);
        let mut done = steps;
        for s in 0..steps {
            let t = s as f64 * dt;
            let t_next = if s + 1 == steps {
                t_end
            } else {
                (s + 1) as f64 * dt
            };
            let h = t_next - t;
            // The right-hand side (System::rhs with an affine attack and single integrators).
            let (mut dx, mut dz) = ([0.0; N], [0.0; N]);
            let (mut ex2, mut ez2) = (0.0, 0.0);
            for i in 0..N {
                let (mut a, mut b) = (0.0, 0.0);
                for j in 0..N {
                    a += fm[i][j] * x[j];
                    b += hm[i][j] * z[j];
                }
                dx[i] = fv[i] + a;
                dz[i] = hv[i] + b;
                ex2 += (x[i] - sx[i]) * (x[i] - sx[i]);
                ez2 += (z[i] - sz[i]) * (z[i] - sz[i]);
            }
            let [deta, dnu] = trig.internal_rates(ex2, ez2, eta, nu);
            // One pass: the derivative's size, the update and the state's size.
            let (mut dx2, mut dz2, mut y2) = (0.0, 0.0, 0.0);
            for i in 0..N {
                dx2 += dx[i] * dx[i];
                dz2 += dz[i] * dz[i];
                x[i] += h * dx[i];
                z[i] += h * dz[i];
                y2 += x[i] * x[i] + z[i] * z[i];
            }
            eta += h * deta;
            nu += h * dnu;
            y2 += eta * eta + nu * nu;
            mx2 = mx2.max(dx2);
            mz2 = mz2.max(dz2);
            let write_row = |row: &mut Vec<f64>| {
                row[..N].copy_from_slice(&x);
                row[N..2 * N].copy_from_slice(&z);
                row[2 * N] = eta;
                row[2 * N + 1] = nu;
            };
            if y2 <= limit2 {
                min_int = min_int.min(eta).min(nu);
            } else {
                write_row(&mut yrow);
                self.t = t_next;
                if !self.healthy(t_next, &yrow) {
                    done = s + 1;
                    break;
                }
            }
            // The triggers on the post-step state.
            let (mut ex2, mut ez2) = (0.0, 0.0);
            for i in 0..N {
                ex2 += (x[i] - sx[i]) * (x[i] - sx[i]);
                ez2 += (z[i] - sz[i]) * (z[i] - sz[i]);
            }
            let sig = Measures {
                t: t_next,
                ex2,
                ez2,
                xt2: 0.0,
                z2: 0.0,
                eta,
                nu,
                last: self.held.last,
            };
            let c = trig.evaluate(&sig);
            let (g, thr) = ([c[0].g, c[1].g], [c[0].threshold, c[1].threshold]);
            let fire = [
                g[0] >= -SIMULTANEOUS * thr[0].abs(),
                g[1] >= -SIMULTANEOUS * thr[1].abs(),
            ];
            let mut ok = true;
            if fire[0] || fire[1] {
                write_row(&mut yrow);
                self.t = t_next;
                let dn = self.d_norm(t_next, &yrow);
                self.traj.push(t_next, &yrow, dn);
                for layer in Layer::BOTH {
                    if ok && fire[layer.index()] {
                        ok = self.transmit(layer, t_next, &yrow, Some(dt));
                    }
                }
                let (_, f, _, hnew) = self.sys.affine_parts(&self.held).expect("still affine");
                fv = arr(&f);
                hv = arr(&hnew);
                sx = arr(&self.held.sent_x);
                sz = arr(&self.held.sent_z);
            }
            to_record -= 1;
            if to_record == 0 || s + 1 == steps {
                to_record = record_every;
                write_row(&mut yrow);
                let dn = self.d_norm(t_next, &yrow);
                self.traj.push(t_next, &yrow, dn);
            }
            if !ok {
                done = s + 1;
                break;
            }
            to_progress -= 1;
            if to_progress == 0 {
                to_progress = progress_every;
                observer.progress(t_next);
            }
        }
        self.y[..N].copy_from_slice(&x);
        self.y[N..2 * N].copy_from_slice(&z);
        self.y[2 * N] = eta;
        self.y[2 * N + 1] = nu;
        self.t = if done == steps {
            t_end
        } else {
            done as f64 * dt
        };
        self.stats.steps += done;
        self.stats.rhs_evals += done;
        self.max_d2 = [mx2, mz2];
        self.observed.min_internal = min_int;
    }

    fn euler_with<T: EventRule + ?Sized>(
        &mut self,
        trig: &T,
        dt: f64,
        observer: &mut dyn Observer,
    ) {
        // Small systems get a copy of the loop compiled for their size (loops unrolled).
        match self.sys.agents() {
            1 => self.euler_sized::<1, T>(trig, dt, observer),
            2 => self.euler_sized::<2, T>(trig, dt, observer),
            3 => self.euler_sized::<3, T>(trig, dt, observer),
            4 => self.euler_sized::<4, T>(trig, dt, observer),
            5 => self.euler_sized::<5, T>(trig, dt, observer),
            6 => self.euler_sized::<6, T>(trig, dt, observer),
            7 => self.euler_sized::<7, T>(trig, dt, observer),
            8 => self.euler_sized::<8, T>(trig, dt, observer),
            _ => self.euler_sized::<0, T>(trig, dt, observer),
        }
    }

    fn euler_sized<const N: usize, T: EventRule + ?Sized>(
        &mut self,
        trig: &T,
        dt: f64,
        observer: &mut dyn Observer,
    ) {
        let dim = self.sys.dim();
        let n = if N == 0 { self.sys.agents() } else { N };
        let t_end = self.sc.t_end;
        let steps = (t_end / dt - 1e-9).ceil() as usize;
        let record_every = ((self.sc.solver.record_dt / dt).round() as usize).max(1);
        let mut dy = vec![0.0; dim];
        let mut work = self.sys.work();
        let coupled = self.sys.trigger.is_coupled();
        let continuous = self.sys.trigger.is_continuous();
        let track_inputs = self.limits.is_some();
        let limit2 = self.sc.solver.divergence_limit * self.sc.solver.divergence_limit;
        let y0 = self.y.clone();
        let d0 = self.d_norm(0.0, &y0);
        self.traj.push(0.0, &y0, d0);
        let progress_every = (steps / 200).max(1);
        let (mut to_record, mut to_progress) = (record_every, progress_every);
        let mut next_break = self.next_breakpoint();
        for s in 0..steps {
            let t = s as f64 * dt;
            let t_next = if s + 1 == steps {
                t_end
            } else {
                (s + 1) as f64 * dt
            };
            let h = t_next - t;
            if next_break.is_some_and(|b| b <= t + 0.5 * dt) {
                self.process_breakpoints(t + 0.5 * dt, &mut work);
                next_break = self.next_breakpoint();
            }
            self.sys
                .rhs_with::<N, T>(trig, t, &self.y, &self.held, &mut dy, &mut work);
            if track_inputs {
                self.observe_input(&work.u, h);
            }
            // One pass: the derivative's size, the Euler update and the state's size.
            let (mut dx2, mut dz2, mut y2) = (0.0, 0.0, 0.0);
            let (yx, yrest) = self.y.split_at_mut(n);
            let (yz, yrest) = yrest.split_at_mut(n);
            for (v, d) in yx.iter_mut().zip(&dy[..n]) {
                dx2 += d * d;
                *v += h * d;
                y2 += *v * *v;
            }
            for (v, d) in yz.iter_mut().zip(&dy[n..2 * n]) {
                dz2 += d * d;
                *v += h * d;
                y2 += *v * *v;
            }
            for (v, d) in yrest.iter_mut().zip(&dy[2 * n..]) {
                *v += h * d;
                y2 += *v * *v;
            }
            self.max_d2[0] = self.max_d2[0].max(dx2);
            self.max_d2[1] = self.max_d2[1].max(dz2);
            self.stats.steps += 1;
            self.stats.rhs_evals += 1;
            self.t = t_next;
            let y = std::mem::take(&mut self.y);
            let healthy = if y2 <= limit2 {
                let o = &mut self.observed;
                o.min_internal = o.min_internal.min(y[2 * n]).min(y[2 * n + 1]);
                true
            } else {
                self.healthy(t_next, &y)
            };
            if !healthy {
                self.y = y;
                return;
            }
            let mut ok = true;
            if !continuous {
                let c = trig.evaluate(&self.sys.measures(trig, t_next, &y, &self.held));
                let (g, thr) = ([c[0].g, c[1].g], [c[0].threshold, c[1].threshold]);
                let on = |c: usize| g[c] >= -SIMULTANEOUS * thr[c].abs();
                let fire = if coupled { [on(0); 2] } else { [on(0), on(1)] };
                if fire[0] || fire[1] {
                    let dn = self.d_norm(t_next, &y);
                    self.traj.push(t_next, &y, dn);
                    for layer in Layer::BOTH {
                        if ok && fire[layer.index()] {
                            ok = self.transmit(layer, t_next, &y, Some(dt));
                        }
                    }
                }
            }
            to_record -= 1;
            if to_record == 0 || s + 1 == steps {
                to_record = record_every;
                let dn = self.d_norm(t_next, &y);
                self.traj.push(t_next, &y, dn);
            }
            self.y = y;
            if !ok {
                return;
            }
            to_progress -= 1;
            if to_progress == 0 {
                to_progress = progress_every;
                observer.progress(t_next);
            }
        }
    }
}

/// In Euler mode, a layer that transmits at this many consecutive steps is in practical
/// Zeno at the step size.
pub const EULER_ZENO_STEPS: usize = 100;

#[cfg(test)]
mod tests {
    use super::*;

    fn paper(overrides: &[&str]) -> Scenario {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios/paper-simulation.toml");
        let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        Scenario::from_path(&path, &ov).unwrap()
    }

    /// The fixed-size Euler loop computes exactly what the general loop computes.
    #[test]
    fn fast_euler_loop_equals_the_general_loop() {
        for beta in ["1.0", "2.5"] {
            let sc = paper(&[
                "solver.method=\"euler\"",
                "solver.dt=1e-4",
                "t_end=3.0",
                &format!("auxiliary.beta={beta}"),
            ]);
            let fast = simulate(&sc);
            FAST_PATH.with(|f| f.set(false));
            let general = simulate(&sc);
            FAST_PATH.with(|f| f.set(true));
            assert_eq!(fast.events, general.events, "beta {beta}");
            assert_eq!(fast.y_final, general.y_final, "beta {beta}");
            assert_eq!(fast.trajectory.t, general.trajectory.t);
            assert_eq!(fast.trajectory.y, general.trajectory.y);
            assert_eq!(fast.observed.max_dx, general.observed.max_dx);
            assert_eq!(fast.observed.max_dz, general.observed.max_dz);
            assert_eq!(fast.stats.steps, general.stats.steps);
            assert!(!fast.events.is_empty());
        }
    }
}
