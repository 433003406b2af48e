//! [`Simulator`]: the state of a run and one step at a time, dispatched by rule and size.
//! Its parts, one concern a file: `hybrid` (breakpoints, deliveries, guards, conditions,
//! transmissions), `euler` (one Euler step), `adaptive` (one adaptive step, the conditions
//! along it and the event accuracy), `advance` (after an accepted step: the events and
//! the restart), `fixed` (the fixed-size Euler loop and the sink it reports to).

mod adaptive;
mod advance;
mod euler;
mod fixed;
mod hybrid;

pub(in crate::sim) use fixed::EulerSink;

use crate::integrate::{initial_step, Dopri5, RootIsolator, DEGREE};
use crate::model::{Held, Layout, System, Work};
use crate::scenario::Scenario;
use crate::scenario::{AgentEvents, Method};
use crate::sim::run::{Event, Observed, Stats, Termination};
use crate::trigger::{Check, EventRule, Layer, RuleKind};
use auxlayer_core::{Delayed, InProcess, Sample, Transport};
use std::sync::atomic::{AtomicBool, Ordering};

/// Set to stop every running simulation before its next step (a SIGINT handler sets it);
/// the run ends with [`Termination::Interrupted`] and keeps what it simulated.
pub static INTERRUPT: AtomicBool = AtomicBool::new(false);

/// Why [`Simulator::step`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepOutcome {
    /// An internal step: the state advanced, nothing was sent.
    Advanced,
    /// The step ended with transmissions ([`Simulator::step_events`]).
    Events,
    /// The step ended on a breakpoint (an attack switch, a delivery, a controller tick),
    /// which was applied.
    Breakpoint,
    /// `t_end` was reached; nothing more to do.
    Finished,
    /// A guard stopped the run ([`Simulator::termination`]).
    Stopped,
}

/// A simulation in progress: the equations, the solver state, the held samples and the
/// senders. Drive it with [`Simulator::step`] (or [`execute`](crate::sim::execute)).
pub struct Simulator<'a> {
    sc: &'a Scenario,
    sys: System<'a>,
    layout: Layout,
    rule: RuleKind,
    per_agent: bool,
    coupled: bool,
    continuous: bool,
    batched: bool,
    check_at_ticks: bool,
    t: f64,
    t_end: f64,
    y: Vec<f64>,
    held: Held,
    work: Work,
    transport: Box<dyn Transport + Send>,
    inbox: Vec<Sample>,
    next_tick: usize,
    next_break: Option<f64>,
    /// Per sender: time of the last transmission and its sequence number.
    last_send: [Vec<f64>; 2],
    seq: [Vec<u64>; 2],
    consecutive: [Vec<u32>; 2],
    /// The agents that fire at an Euler step (scratch).
    firing: Vec<(u32, bool, bool)>,
    /// The senders that fire at a located event (scratch).
    fire: Vec<(Layer, Option<usize>)>,
    events_total: usize,
    step_events: Vec<Event>,
    // Adaptive.
    st: Dopri5,
    h: f64,
    rtol: f64,
    atol: f64,
    iso: RootIsolator,
    g_start: Vec<f64>,
    g_start_valid: bool,
    nodes_y: Vec<f64>,
    samples: Vec<[f64; DEGREE + 1]>,
    /// The samples' Bernstein coefficients (scratch).
    bern: Vec<[f64; DEGREE + 1]>,
    roots: Vec<f64>,
    candidates: Vec<(f64, usize)>,
    /// Smallest interval between two sends of one sender in the last step.
    step_min_interval: f64,
    ybuf: Vec<f64>,
    y4: Vec<f64>,
    /// The layer-wide conditions on the 4th-order solution of the current step (taken
    /// once per accepted step by [`Simulator::conditions_4th_order`]).
    g4: Option<[Check; 2]>,
    /// The layer-wide conditions at the step's earliest root, `(theta, checks)`, with
    /// `ybuf` holding the dense output there (taken for the interpolation check and
    /// reused for the event).
    at_root: Option<(f64, [Check; 2])>,
    // Euler.
    dt: f64,
    step_index: u64,
    steps_total: u64,
    dy: Vec<f64>,
    // Bookkeeping.
    stats: Stats,
    termination: Termination,
    observed: Observed,
    max_d2: [f64; 2],
    limits: Option<Vec<f64>>,
    started: std::time::Instant,
    done: bool,
}

impl<'a> Simulator<'a> {
    /// A simulation of `sc` at `t = 0`, after the initial transmission of every sender.
    pub fn new(sc: &'a Scenario) -> Self {
        let sys = System::new(sc);
        let layout = sys.layout();
        let n = layout.n;
        let per_agent = sc.trigger.is_per_agent();
        let (eta0, nu0) = if per_agent {
            sc.internal_initial()
        } else {
            (sc.eta0, sc.nu0)
        };
        let y = sys.initial_state(&sc.initial_x, &sc.initial_z, eta0, nu0);
        let held = sys.initial_held(&y);
        let senders = if per_agent { n } else { 1 };
        let transport: Box<dyn Transport + Send> = if sc.hardware.delay > 0.0 {
            Box::new(Delayed::new(InProcess::new(), sc.hardware.delay, 0.0, 0))
        } else {
            Box::new(InProcess::new())
        };
        let (dt, steps_total, rtol, atol) = match sc.solver.method {
            Method::Euler { dt } => (dt, (sc.t_end / dt - 1e-9).ceil() as u64, 0.0, 0.0),
            Method::Adaptive { rtol, atol } => (0.0, 0, rtol, atol),
        };
        let channels = 2 * senders;
        let dim = layout.dim();
        let mut sim = Simulator {
            sc,
            work: sys.work(),
            rule: sc.trigger,
            per_agent,
            coupled: sc.trigger.is_coupled(),
            continuous: sc.trigger.is_continuous(),
            batched: per_agent && sc.solver.agent_events == AgentEvents::Batched,
            check_at_ticks: sc.hardware.events_at_ticks && sc.hardware.controller_period.is_some(),
            t: 0.0,
            t_end: sc.t_end,
            y,
            held,
            transport,
            inbox: Vec::new(),
            next_tick: 0,
            next_break: None,
            last_send: [vec![0.0; senders], vec![0.0; senders]],
            seq: [vec![0; senders], vec![0; senders]],
            consecutive: [vec![0; senders], vec![0; senders]],
            firing: Vec::new(),
            fire: Vec::new(),
            events_total: 0,
            step_events: Vec::new(),
            st: Dopri5::new(if dt > 0.0 { 1 } else { dim }),
            h: 0.0,
            rtol,
            atol,
            iso: RootIsolator::new(),
            g_start: vec![0.0; channels],
            g_start_valid: false,
            nodes_y: Vec::new(),
            samples: vec![[0.0; DEGREE + 1]; channels],
            bern: vec![[0.0; DEGREE + 1]; channels],
            roots: vec![f64::INFINITY; channels],
            candidates: Vec::with_capacity(channels),
            step_min_interval: f64::INFINITY,
            ybuf: vec![0.0; dim],
            y4: vec![0.0; dim],
            g4: None,
            at_root: None,
            dt,
            step_index: 0,
            steps_total,
            dy: vec![0.0; dim],
            stats: Stats::default(),
            termination: Termination::Completed,
            observed: Observed {
                min_internal: eta0.min(nu0),
                max_abs_u: vec![0.0; n],
                saturated_time: vec![0.0; n],
                ..Observed::default()
            },
            max_d2: [0.0; 2],
            limits: (0..n)
                .map(|i| sc.dynamics.input_limit(i))
                .collect::<Option<Vec<f64>>>(),
            started: std::time::Instant::now(),
            done: false,
            layout,
            sys,
        };
        if sim.sys.memory.is_some() {
            let x = sim.y[sim.layout.x()].to_vec();
            sim.observe_attack(0.0, &x);
        }
        sim.process_breakpoints(0.0);
        if dt == 0.0 {
            sim.nodes_y = vec![0.0; dim * (DEGREE + 1)];
            let (sys, held) = (&sim.sys, &sim.held);
            sys.rhs(0.0, &sim.y, held, &mut sim.st.k[0], &mut sim.work);
            sim.stats.rhs_evals += 1;
            let k0 = std::mem::take(&mut sim.st.k[0]);
            sim.observe_derivative(&k0);
            sim.st.k[0] = k0;
            sim.h = initial_step(&sim.y, &sim.st.k[0], rtol, atol, sc.t_end);
        }
        sim.next_break = sim.next_breakpoint();
        sim
    }

    /// The scenario.
    pub fn scenario(&self) -> &'a Scenario {
        self.sc
    }

    /// The equations.
    pub fn system(&self) -> &System<'a> {
        &self.sys
    }

    /// Where the named parts of the state live.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Current time.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Current state.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// Held samples.
    pub fn held(&self) -> &Held {
        &self.held
    }

    /// Whether the rule is per agent.
    pub fn per_agent(&self) -> bool {
        self.per_agent
    }

    /// The derivative at the start of the next step (adaptive) or of the last step
    /// (Euler).
    pub fn derivative(&self) -> &[f64] {
        if self.dt > 0.0 {
            &self.dy
        } else {
            &self.st.k[0]
        }
    }

    /// The transmissions of the last step, in time order.
    pub fn step_events(&self) -> &[Event] {
        &self.step_events
    }

    /// Why the run stopped (or [`Termination::Completed`] while it runs).
    pub fn termination(&self) -> &Termination {
        &self.termination
    }

    /// The Euler step index reached.
    pub fn step_index(&self) -> u64 {
        self.step_index
    }

    /// Whether the method is the fixed-step Euler.
    pub fn is_euler(&self) -> bool {
        self.dt > 0.0
    }

    /// Writes the state at time `t` (within the last step) into `out`: the dense output
    /// of the last adaptive step, or the current state.
    pub fn state_at(&self, t: f64, out: &mut [f64]) {
        if self.dt > 0.0 || t >= self.t || self.st.h_old == 0.0 {
            out.copy_from_slice(&self.y);
        } else {
            let theta = ((t - self.st.t_old) / self.st.h_old).clamp(0.0, 1.0);
            self.st.dense(theta, out);
        }
    }

    /// Component `i` of the state at time `t` (see [`Simulator::state_at`]).
    pub fn component_at(&self, t: f64, i: usize) -> f64 {
        if self.dt > 0.0 || t >= self.t || self.st.h_old == 0.0 {
            self.y[i]
        } else {
            let theta = ((t - self.st.t_old) / self.st.h_old).clamp(0.0, 1.0);
            self.st.dense_component(theta, i)
        }
    }

    /// Ends the run: counters, termination, final time and state, observed maxima.
    pub fn finish(mut self) -> (Stats, Termination, f64, Vec<f64>, Observed) {
        self.observed.max_dx = self.max_d2[0].sqrt();
        self.observed.max_dz = self.max_d2[1].sqrt();
        self.stats.held_updates = self.held.updates;
        (self.stats, self.termination, self.t, self.y, self.observed)
    }

    /// Advances one step (an accepted adaptive step, or one Euler step) and says why it
    /// stopped.
    pub fn step(&mut self) -> StepOutcome {
        if self.done {
            return StepOutcome::Finished;
        }
        self.step_events.clear();
        if self.t >= self.t_end {
            self.done = true;
            return StepOutcome::Finished;
        }
        if !self.within_limits() {
            self.done = true;
            return StepOutcome::Stopped;
        }
        let before = self
            .sys
            .memory
            .is_some()
            .then(|| (self.t, self.y[self.layout.x()].to_vec()));
        let out = match self.rule {
            RuleKind::Dynamic(r) => self.step_with(&r),
            RuleKind::Static(r) => self.step_with(&r),
            RuleKind::Periodic(r) => self.step_with(&r),
            RuleKind::Continuous(r) => self.step_with(&r),
        };
        if let Some((t0, x0)) = before {
            if self.t > t0 {
                self.observe_attack(t0, &x0);
            }
        }
        if out == StepOutcome::Stopped {
            self.done = true;
        }
        out
    }

    /// Hands an attack that remembers the step `[t_start, t]` of the physical states:
    /// the adaptive step's dense output, or the straight line from `x_start` (Euler, and
    /// the zero-length step at the start).
    fn observe_attack(&mut self, t_start: f64, x_start: &[f64]) {
        let Some(mut memory) = self.sys.memory.take() else {
            return;
        };
        let (x, st) = (&self.y[self.layout.x()], &self.st);
        let dense = self.dt == 0.0 && self.t > t_start;
        let c = |j: usize| {
            if dense {
                st.coefficients(j)
            } else {
                [x_start[j], x[j] - x_start[j], 0.0, 0.0, 0.0]
            }
        };
        let (t_old, h_old) = if dense {
            (st.t_old, st.h_old)
        } else {
            (t_start, self.t - t_start)
        };
        let step = crate::attack::Step {
            t_start,
            t_end: self.t,
            t_old,
            h_old,
            coeff: &c,
        };
        self.sys.attack.observe(&mut memory, &step);
        self.sys.memory = Some(memory);
    }

    fn within_limits(&mut self) -> bool {
        let steps = self.stats.steps as u64;
        if steps >= self.sc.solver.max_steps {
            self.termination = Termination::TooManySteps {
                t: self.t,
                limit: self.sc.solver.max_steps,
            };
            return false;
        }
        // Ctrl-C at every step (one relaxed load), so a stop takes effect within one
        // step however long a step takes; the clock only every 1024 steps.
        if INTERRUPT.load(Ordering::Relaxed) {
            self.termination = Termination::Interrupted { t: self.t };
            return false;
        }
        if steps.is_multiple_of(1024)
            && steps > 0
            && self.started.elapsed().as_secs_f64() > self.sc.solver.max_wall_s
        {
            self.termination = Termination::WallTime {
                t: self.t,
                limit: self.sc.solver.max_wall_s,
            };
            return false;
        }
        true
    }

    #[inline]
    fn step_with<R: EventRule>(&mut self, rule: &R) -> StepOutcome {
        // Up to 8 agents with a layer-wide rule: a copy compiled for the size (`0`: any).
        let n = if self.layout.internal > 1 {
            0
        } else {
            self.layout.n
        };
        match n {
            1 => self.step_sized::<1, R>(rule),
            2 => self.step_sized::<2, R>(rule),
            3 => self.step_sized::<3, R>(rule),
            4 => self.step_sized::<4, R>(rule),
            5 => self.step_sized::<5, R>(rule),
            6 => self.step_sized::<6, R>(rule),
            7 => self.step_sized::<7, R>(rule),
            8 => self.step_sized::<8, R>(rule),
            _ => self.step_sized::<0, R>(rule),
        }
    }

    #[inline(always)]
    fn step_sized<const N: usize, R: EventRule>(&mut self, rule: &R) -> StepOutcome {
        if self.dt > 0.0 {
            self.euler_step::<N, R>(rule)
        } else {
            self.adaptive_step::<N, R>(rule)
        }
    }
}
