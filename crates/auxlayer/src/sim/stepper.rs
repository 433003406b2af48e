//! [`Simulator`]: the state of a run and one step at a time; [`execute`]: the loop.

use super::observe::{EventLog, Extremes, Observer, Recorder};
use super::{AgentEvents, Event, Method, Observed, Stats, Termination, EULER_ZENO_STEPS};
use crate::integrate::{initial_step, next_step, Dopri5, RootIsolator, DEGREE, ERROR_ORDER};
use crate::linalg::norm2;
use crate::model::{Held, Layout, System, Work};
use crate::rng::SplitMix64;
use crate::scenario::Scenario;
use crate::trigger::{AgentId, Check, EventRule, Layer, RuleKind, SIMULTANEOUS};
use auxlayer_core::{Delayed, InProcess, Sample, Source, Transport};
use std::sync::atomic::{AtomicBool, Ordering};

/// Set to stop every running simulation at its next check (a SIGINT handler sets it);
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
/// senders. Drive it with [`Simulator::step`] (or [`execute`]).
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
        let out = match self.rule {
            RuleKind::Dynamic(r) => self.step_with(&r),
            RuleKind::Static(r) => self.step_with(&r),
            RuleKind::Periodic(r) => self.step_with(&r),
            RuleKind::Continuous(r) => self.step_with(&r),
        };
        if out == StepOutcome::Stopped {
            self.done = true;
        }
        out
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
        if steps.is_multiple_of(1024) && steps > 0 {
            if INTERRUPT.load(Ordering::Relaxed) {
                self.termination = Termination::Interrupted { t: self.t };
                return false;
            }
            if self.started.elapsed().as_secs_f64() > self.sc.solver.max_wall_s {
                self.termination = Termination::WallTime {
                    t: self.t,
                    limit: self.sc.solver.max_wall_s,
                };
                return false;
            }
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

    // ----- breakpoints, guards, transmissions ---------------------------------------

    /// The next time at which the right-hand side changes for a reason other than an
    /// event: an attack discontinuity, a message delivery or a controller cycle.
    fn next_breakpoint(&self) -> Option<f64> {
        // Breakpoints a few ulps ahead count as reached (they would leave a step of
        // rounding size): look past them.
        let probe = self.t + 8.0 * f64::EPSILON * self.t.abs().max(1.0);
        let mut next: Option<f64> = self.sys.attack.next_breakpoint(probe);
        let mut take = |b: f64| next = Some(next.map_or(b, |n: f64| n.min(b)));
        if let Some(due) = self.transport.next_due() {
            take(due);
        }
        if let Some(period) = self.sc.hardware.controller_period {
            take(self.next_tick as f64 * period);
        }
        next
    }

    /// Applies what is due at time `t`: deliveries and a controller cycle (and, with
    /// rules checked at ticks, the rules).
    fn process_breakpoints(&mut self, t: f64) {
        let due = t + 1e-12 * (1.0 + t.abs());
        self.deliver_due(due);
        if let Some(period) = self.sc.hardware.controller_period {
            if self.next_tick as f64 * period <= due {
                let l = self.layout;
                let hw = &self.sc.hardware;
                let mut xm = self.y[l.x()].to_vec();
                if hw.noise_std > 0.0 {
                    let mut rng = SplitMix64::new(
                        hw.noise_seed ^ (self.next_tick as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
                    );
                    for v in &mut xm {
                        *v += hw.noise_std * rng.next_normal();
                    }
                }
                self.held.u_hold = None;
                let u =
                    self.sys
                        .commanded_input(t, &xm, &self.y[l.z()], &self.held, &mut self.work);
                self.held.u_hold = Some(u);
                // The next cycle strictly after t.
                while self.next_tick as f64 * period <= due {
                    self.next_tick += 1;
                }
                if self.check_at_ticks && t > 0.0 && t < self.t_end - 1e-12 * (1.0 + self.t_end) {
                    self.check_all(t);
                }
            }
        }
    }

    fn deliver_due(&mut self, due: f64) {
        let mut inbox = std::mem::take(&mut self.inbox);
        inbox.clear();
        self.transport.receive_due(due, &mut inbox);
        for s in &inbox {
            match s.from {
                Source::Layer => self.sys.deliver(s.layer, &s.values, &mut self.held),
                Source::Agent(a) => {
                    self.sys
                        .deliver_agent(s.layer, a.index(), s.values[0], &mut self.held)
                }
            }
        }
        self.inbox = inbox;
    }

    /// Checks every condition on the current state and transmits where one holds (rules
    /// checked at controller ticks).
    fn check_all(&mut self, t: f64) {
        let y = std::mem::take(&mut self.y);
        let fire = self.conditions_at(t, &y);
        for (layer, agent) in fire {
            if !self.transmit(layer, agent, t, &y, None) {
                break;
            }
        }
        self.y = y;
    }

    /// The senders whose condition holds in state `y` at `t`.
    fn conditions_at(&self, t: f64, y: &[f64]) -> Vec<(Layer, Option<usize>)> {
        let mut out = Vec::new();
        if self.continuous {
            return out;
        }
        if self.per_agent {
            for i in 0..self.layout.n {
                let last = [self.last_send[0][i], self.last_send[1][i]];
                let m = self.sys.agent_measures(i, t, y, &self.held, last);
                let c = self.rule.evaluate(&m);
                for layer in Layer::BOTH {
                    if c[layer.index()].fires() {
                        out.push((layer, Some(i)));
                    }
                }
            }
        } else {
            let c = self
                .rule
                .evaluate(&self.sys.measures(&self.rule, t, y, &self.held));
            let fire = if self.coupled {
                [c[0].fires(); 2]
            } else {
                [c[0].fires(), c[1].fires()]
            };
            for layer in Layer::BOTH {
                if fire[layer.index()] {
                    out.push((layer, None));
                }
            }
        }
        out
    }

    /// Checks the state; sets the termination and returns false on trouble.
    fn healthy(&mut self, t: f64, y: &[f64]) -> bool {
        let limit = self.sc.solver.divergence_limit;
        let sum: f64 = norm2(y);
        if sum <= limit * limit {
            self.observe_internal(y);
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
        self.observe_internal(y);
        true
    }

    #[inline]
    fn observe_internal(&mut self, y: &[f64]) {
        let l = self.layout;
        let o = &mut self.observed;
        if l.internal == 1 {
            o.min_internal = o.min_internal.min(y[l.eta().start]).min(y[l.nu().start]);
        } else {
            // Per lane, then across the lanes: a minimum does not depend on the order.
            let vals = &y[l.eta().start..l.nu().end];
            let mut lanes = [o.min_internal; LANES];
            let mut chunks = vals.chunks_exact(LANES);
            for c in &mut chunks {
                for k in 0..LANES {
                    lanes[k] = lanes[k].min(c[k]);
                }
            }
            for v in chunks.remainder() {
                lanes[0] = lanes[0].min(*v);
            }
            o.min_internal = lanes.iter().copied().fold(o.min_internal, f64::min);
        }
    }

    /// Tracks `max ||x'||^2` and `max ||z'||^2` (square roots taken at the end).
    #[inline]
    fn observe_derivative(&mut self, dy: &[f64]) {
        let l = self.layout;
        self.max_d2[0] = self.max_d2[0].max(norm2(&dy[l.x()]));
        self.max_d2[1] = self.max_d2[1].max(norm2(&dy[l.z()]));
    }

    #[inline]
    fn observe_input(&mut self, h: f64) {
        let u = &self.work.u;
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

    /// A transmission of `layer` (one agent, or the whole layer) at `t` with the state
    /// `y`; returns false when a guard stops the run.
    fn transmit(
        &mut self,
        layer: Layer,
        agent: Option<usize>,
        t: f64,
        y: &[f64],
        step_dt: Option<f64>,
    ) -> bool {
        let li = layer.index();
        let s = agent.unwrap_or(0);
        let interval = t - self.last_send[li][s];
        self.step_min_interval = self.step_min_interval.min(interval);
        self.last_send[li][s] = t;
        self.seq[li][s] += 1;
        self.sys.send(layer, agent, t, y, &mut self.held);
        let range = self.layout.layer(layer);
        if self.sc.hardware.delay == 0.0 {
            // In-process delivery at once, without a copy of the sample.
            match agent {
                None => self.sys.deliver(layer, &y[range], &mut self.held),
                Some(i) => self
                    .sys
                    .deliver_agent(layer, i, y[range.start + i], &mut self.held),
            }
        } else {
            let (from, values) = match agent {
                None => (Source::Layer, y[range].to_vec()),
                Some(i) => (
                    Source::Agent(AgentId::from_index(i)),
                    vec![y[range.start + i]],
                ),
            };
            self.transport.send(
                t,
                Sample {
                    from,
                    layer,
                    seq: self.seq[li][s],
                    t,
                    values,
                },
            );
        }
        let agent_id = agent.map(AgentId::from_index);
        self.step_events.push(Event {
            t,
            layer,
            agent: agent_id,
        });
        self.events_total += 1;
        if self.events_total > self.sc.solver.max_events {
            let mut busiest = (Layer::Physical, None, 0u64);
            for l in [Layer::Physical, Layer::Auxiliary] {
                for (k, &c) in self.seq[l.index()].iter().enumerate() {
                    if c > busiest.2 {
                        let a = (self.seq[l.index()].len() > 1).then(|| AgentId::from_index(k));
                        busiest = (l, a, c);
                    }
                }
            }
            self.termination = Termination::TooManyEvents {
                t,
                limit: self.sc.solver.max_events,
                senders: self.seq[0].len() + self.seq[1].len(),
                busiest,
            };
            return false;
        }
        let every_step = step_dt.is_some_and(|dt| interval <= 1.5 * dt);
        let c = &mut self.consecutive[li][s];
        *c = if every_step { *c + 1 } else { 0 };
        if *c as usize >= EULER_ZENO_STEPS {
            self.termination = Termination::EveryStep {
                t,
                layer,
                agent: agent_id,
                dt: step_dt.unwrap_or(interval),
            };
            return false;
        }
        let floor = self.sc.solver.min_interval;
        if interval < floor {
            self.termination = Termination::Zeno {
                t,
                layer,
                agent: agent_id,
                interval,
                floor,
            };
            return false;
        }
        true
    }

    /// Whether `t` is the horizon (a transmission there is not counted).
    #[inline]
    fn at_end(&self, t: f64) -> bool {
        t >= self.t_end - 1e-12 * (1.0 + self.t_end)
    }

    // ----- Euler ----------------------------------------------------------------------

    #[inline(always)]
    fn euler_step<const N: usize, R: EventRule>(&mut self, rule: &R) -> StepOutcome {
        let s = self.step_index;
        let dt = self.dt;
        let t = s as f64 * dt;
        let last = s + 1 == self.steps_total;
        let t_next = if last {
            self.t_end
        } else {
            (s + 1) as f64 * dt
        };
        let h = t_next - t;
        let mut outcome = StepOutcome::Advanced;
        if self.next_break.is_some_and(|b| b <= t + 0.5 * dt) {
            self.process_breakpoints(t + 0.5 * dt);
            self.next_break = self.next_breakpoint();
            outcome = StepOutcome::Breakpoint;
        }
        let l = self.layout;
        let n = l.n;
        // Per-agent rules on large designs: the products, then one pass over the agents
        // for their internal rates, updates and conditions (`agent_pass`); the agents
        // that fire are in `firing`, acted on below once the state is known healthy.
        let fused = N == 0
            && self.per_agent
            && self.sc.solver.fixed_size_kernel
            && !self.continuous
            && !self.check_at_ticks
            && self.limits.is_none()
            && self.sys.products_then_agents(&self.held);
        let mut firing = std::mem::take(&mut self.firing);
        firing.clear();
        if fused {
            self.sys
                .products(&self.y, &self.held, &mut self.dy, &mut self.work);
        } else {
            self.sys
                .rhs_with::<N, R>(rule, t, &self.y, &self.held, &mut self.dy, &mut self.work);
        }
        if self.limits.is_some() {
            self.observe_input(h);
        }
        // One pass: the derivative's size, the Euler update and the state's size.
        let (dx2, dz2, y2, min_internal) = if fused {
            let (yx, rest) = self.y.split_at_mut(n);
            let (yz, rest) = rest.split_at_mut(n);
            let (yeta, ynu) = rest.split_at_mut(n);
            let (dx, rest) = self.dy.split_at_mut(n);
            let (dz, rest) = rest.split_at_mut(n);
            let (deta, dnu) = rest.split_at_mut(n);
            let agents = super::agent_pass::Agents {
                x: yx,
                z: yz,
                eta: yeta,
                nu: &mut ynu[..n],
                dx,
                dz,
                deta,
                dnu: &mut dnu[..n],
                sent_x: &self.held.sent_x[..n],
                sent_z: &self.held.sent_z[..n],
                last_x: &self.last_send[0][..n],
                last_z: &self.last_send[1][..n],
            };
            let s = super::agent_pass::euler_agents(rule, t_next, h, agents, &mut firing);
            (s.dx2, s.dz2, s.y2, Some(s.min_internal))
        } else if N == 0 {
            let s = euler_update_lanes(&mut self.y, &self.dy, n, l.internal, h);
            (s.dx2, s.dz2, s.y2, Some(s.min_internal))
        } else {
            let (dx2, dz2, y2) = euler_update_in_order(&mut self.y, &self.dy, n, h);
            (dx2, dz2, y2, None)
        };
        self.max_d2[0] = self.max_d2[0].max(dx2);
        self.max_d2[1] = self.max_d2[1].max(dz2);
        self.stats.steps += 1;
        self.stats.rhs_evals += 1;
        self.step_index += 1;
        self.t = t_next;
        let y = std::mem::take(&mut self.y);
        let limit = self.sc.solver.divergence_limit;
        let healthy = if y2 <= limit * limit {
            match min_internal {
                Some(v) => self.observed.min_internal = self.observed.min_internal.min(v),
                None => self.observe_internal(&y),
            }
            true
        } else {
            self.healthy(t_next, &y)
        };
        if !healthy {
            self.y = y;
            self.firing = firing;
            return StepOutcome::Stopped;
        }
        let mut ok = true;
        // The conditions on the post-step state (not at t_end: a send there changes
        // nothing).
        if !self.continuous && !self.check_at_ticks && !last {
            if self.per_agent {
                // Which agents fire, from what each sees before any of this step's sends
                // (a send changes only the sender's own sample and its neighbours'
                // inputs, never another agent's measures), then the sends in agent
                // order, physical before auxiliary.
                if !fused {
                    let view = self.sys.agent_view(t_next, &y, &self.held);
                    let (ls_x, ls_z) = (&self.last_send[0][..n], &self.last_send[1][..n]);
                    for (i, (&lx, &lz)) in ls_x.iter().zip(ls_z).enumerate() {
                        let c = rule.evaluate(&view.measures(i, [lx, lz]));
                        let (fx, fz) = (c[0].fires(), c[1].fires());
                        if fx || fz {
                            firing.push((i as u32, fx, fz));
                        }
                    }
                }
                for &(i, fx, fz) in &firing {
                    let i = i as usize;
                    if ok && fx {
                        ok = self.transmit(Layer::Physical, Some(i), t_next, &y, Some(dt));
                    }
                    if ok && fz {
                        ok = self.transmit(Layer::Auxiliary, Some(i), t_next, &y, Some(dt));
                    }
                }
            } else {
                let c = rule.evaluate(&self.sys.measures(rule, t_next, &y, &self.held));
                let fire = if self.coupled {
                    [c[0].fires(); 2]
                } else {
                    [c[0].fires(), c[1].fires()]
                };
                for layer in Layer::BOTH {
                    if ok && fire[layer.index()] {
                        ok = self.transmit(layer, None, t_next, &y, Some(dt));
                    }
                }
            }
            if !self.step_events.is_empty() {
                // A transmission may have queued a delivery: it is the next breakpoint.
                self.next_break = self.next_breakpoint();
                outcome = StepOutcome::Events;
            }
        }
        self.y = y;
        self.firing = firing;
        if !ok {
            return StepOutcome::Stopped;
        }
        if last {
            self.done = true;
        }
        outcome
    }

    // ----- adaptive -------------------------------------------------------------------

    fn adaptive_step<const N: usize, R: EventRule>(&mut self, rule: &R) -> StepOutcome {
        let channels = if self.continuous || self.check_at_ticks {
            0
        } else if self.per_agent {
            2 * self.layout.n
        } else if self.coupled {
            1
        } else {
            2
        };
        let mut refinements = 0;
        loop {
            let stop = self.next_break.map_or(self.t_end, |b| b.min(self.t_end));
            // A breakpoint a few ulps ahead counts as reached.
            let ulps = 8.0 * f64::EPSILON * self.t.abs().max(1.0);
            if stop < self.t_end && stop - self.t <= ulps {
                self.process_breakpoints(stop.max(self.t));
                self.restart::<N, R>(rule);
                return StepOutcome::Breakpoint;
            }
            let to_stop = stop - self.t;
            let hit_stop = self.h >= to_stop * (1.0 - 1e-12);
            let h_try = if hit_stop { to_stop } else { self.h };
            if h_try < 1e-14 * self.t.abs().max(1.0) {
                self.termination = Termination::StepSizeTooSmall {
                    t: self.t,
                    h: h_try,
                };
                return StepOutcome::Stopped;
            }
            let (sys, held, t, y, work) = (&self.sys, &self.held, self.t, &self.y, &mut self.work);
            let err = self.st.attempt(
                &mut |tt: f64, yy: &[f64], dy: &mut [f64]| {
                    sys.rhs_with::<N, R>(rule, tt, yy, held, dy, work)
                },
                t,
                y,
                h_try,
                self.rtol,
                self.atol,
            );
            self.stats.rhs_evals += 6;
            if !err.is_finite() || err > 1.0 {
                self.stats.rejected += 1;
                if !err.is_finite() && h_try < 1e-10 {
                    self.termination = Termination::NonFinite { t: self.t };
                    return StepOutcome::Stopped;
                }
                self.h = if err.is_finite() {
                    next_step(h_try, err)
                } else {
                    0.1 * h_try
                };
                continue;
            }
            let t_new = if hit_stop { stop } else { self.t + h_try };
            let ynew = std::mem::take(&mut self.st.ynew);
            let healthy = self.healthy(t_new, &ynew);
            self.st.ynew = ynew;
            if !healthy {
                return StepOutcome::Stopped;
            }
            self.st.accept(self.t, &self.y, h_try);
            self.g4 = None;
            self.at_root = None;
            if channels > 0 {
                self.sample_conditions::<N, R>(rule, channels, h_try);
                // Event accuracy: every condition's local error, and the interpolation
                // error at the step's first root, below event_rtol of its threshold.
                let fac = match (
                    self.event_accuracy::<N, R>(rule, channels),
                    self.interpolation_accuracy::<N, R>(rule, channels, h_try),
                ) {
                    (Some(a), Some(b)) => Some(a.min(b)),
                    (a, b) => a.or(b),
                };
                if let Some(fac) = fac {
                    if refinements < 40 && h_try > 1e-9 * (1.0 + self.t.abs()) {
                        refinements += 1;
                        self.stats.rejected += 1;
                        self.stats.refined += 1;
                        self.h = h_try * fac;
                        continue;
                    }
                }
            }
            self.stats.steps += 1;
            self.h = next_step(h_try, err);
            return self.advance::<N, R>(
                rule,
                channels,
                h_try,
                t_new,
                hit_stop && Some(stop) == self.next_break,
            );
        }
    }

    /// Samples every condition at the isolation nodes of the accepted step and isolates
    /// each one's first root (`self.roots`, `INFINITY` when none).
    fn sample_conditions<const N: usize, R: EventRule>(
        &mut self,
        rule: &R,
        channels: usize,
        h: f64,
    ) {
        let n = self.layout.n;
        let nodes = *self.iso.nodes();
        // The states at the interior nodes, all at once (`nodes_y`, a row per node).
        let dim = self.layout.dim();
        let inner: &[f64; DEGREE - 1] = nodes[1..DEGREE].try_into().expect("DEGREE - 1 nodes");
        self.st.dense_nodes(inner, &mut self.nodes_y[dim..], dim);
        for (j, &th) in nodes.iter().enumerate() {
            if j == 0 && self.g_start_valid {
                for c in 0..channels {
                    self.samples[c][0] = self.g_start[c];
                }
                continue;
            }
            let yj: &[f64] = if j == 0 {
                &self.y
            } else if j == DEGREE {
                &self.st.ynew
            } else {
                &self.nodes_y[j * dim..(j + 1) * dim]
            };
            let tt = self.t + th * h;
            if self.per_agent {
                for i in 0..n {
                    let last = [self.last_send[0][i], self.last_send[1][i]];
                    let c = rule.evaluate(&self.sys.agent_measures(i, tt, yj, &self.held, last));
                    self.samples[i][j] = c[0].g;
                    self.samples[n + i][j] = c[1].g;
                }
            } else {
                let c = rule.evaluate(&self.sys.measures_sized::<N, R>(rule, tt, yj, &self.held));
                for (k, ck) in c.iter().enumerate().take(channels) {
                    self.samples[k][j] = ck.g;
                }
            }
        }
        if self.batched {
            for c in 0..channels {
                self.roots[c] = self
                    .iso
                    .first_root(&self.samples[c])
                    .unwrap_or(f64::INFINITY);
            }
            return;
        }
        // Only the earliest root matters (and those within the simultaneity tolerance of
        // it): screen every condition by a lower bound of its first root, and locate in
        // the order of the bounds until no other can come first.
        // The Bernstein coefficients are taken once per condition, for the bound and the
        // location.
        // A lone candidate is located without its bound (it would only order it).
        self.candidates.clear();
        for c in 0..channels {
            self.roots[c] = f64::INFINITY;
            self.bern[c] = self.iso.bernstein(&self.samples[c]);
            if RootIsolator::may_cross(&self.bern[c]) {
                self.candidates.push((0.0, c));
            }
        }
        if self.candidates.len() > 1 {
            for (lb, c) in self.candidates.iter_mut() {
                *lb = RootIsolator::lower_bound_of(&self.bern[*c]).unwrap_or(0.0);
            }
            self.candidates
                .sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        }
        let tol = SIMULTANEOUS * (1.0 + self.t.abs() + h) / h;
        let mut best = f64::INFINITY;
        for k in 0..self.candidates.len() {
            let (lb, c) = self.candidates[k];
            if lb > best + tol {
                break;
            }
            if let Some(r) = self.iso.first_root_of(&self.samples[c], &self.bern[c]) {
                self.roots[c] = r;
                best = best.min(r);
            }
        }
    }

    /// The conditions' values on the 4th-order solution at the step's end, and their
    /// thresholds: `(g4, threshold)` per channel.
    fn conditions_4th_order<const N: usize, R: EventRule>(
        &mut self,
        rule: &R,
        channel: usize,
    ) -> Check {
        let t_new = self.st.t_old + self.st.h_old;
        let n = self.layout.n;
        if self.per_agent {
            let (i, layer) = (channel % n, channel / n);
            let l = self.layout;
            let y4 = |k: usize| self.st.ynew[k] - self.st.err[k];
            let (x, z) = (y4(i), y4(l.n + i));
            let (eta, nu) = (y4(l.eta().start + i), y4(l.nu().start + i));
            let m = crate::trigger::Measures {
                t: t_new,
                ex2: (x - self.held.sent_x[i]).powi(2),
                ez2: (z - self.held.sent_z[i]).powi(2),
                eta,
                nu,
                last: [self.last_send[0][i], self.last_send[1][i]],
                ..Default::default()
            };
            rule.evaluate(&m)[layer]
        } else {
            // Both layers' conditions come from one state: taken once per step.
            if let Some(g4) = self.g4 {
                return g4[channel];
            }
            for (b, (yn, e)) in self
                .y4
                .iter_mut()
                .zip(self.st.ynew.iter().zip(&self.st.err))
            {
                *b = yn - e;
            }
            let g4 = rule.evaluate(
                &self
                    .sys
                    .measures_sized::<N, R>(rule, t_new, &self.y4, &self.held),
            );
            self.g4 = Some(g4);
            g4[channel]
        }
    }

    /// `Some(factor)` when a condition's local error over the step (its value on the
    /// 5th- minus the 4th-order solution) exceeds `event_rtol` times its threshold: the
    /// step is retried `factor` times shorter. Every condition is checked on every step,
    /// so that the conditions are as accurate between events as at them.
    fn event_accuracy<const N: usize, R: EventRule>(
        &mut self,
        rule: &R,
        channels: usize,
    ) -> Option<f64> {
        let rtol = self.sc.solver.event_rtol;
        let mut fac: Option<f64> = None;
        for c in 0..channels {
            let g4 = self.conditions_4th_order::<N, R>(rule, c);
            let dg = (self.samples[c][DEGREE] - g4.g).abs();
            let allowed = rtol * g4.threshold.abs();
            if dg > allowed {
                let f = (0.9 * (allowed / dg).powf(1.0 / ERROR_ORDER)).clamp(0.2, 0.9);
                fac = Some(fac.map_or(f, |g: f64| g.min(f)));
            }
        }
        fac
    }

    /// `Some(factor)` when, at the step's earliest root, the condition computed on the
    /// dense output and on the cubic Hermite interpolant of the step's end points differ
    /// by more than `event_rtol` times its threshold (an estimate of the interpolation
    /// error, conservative: the Hermite interpolant is one order less accurate).
    fn interpolation_accuracy<const N: usize, R: EventRule>(
        &mut self,
        rule: &R,
        channels: usize,
        h: f64,
    ) -> Option<f64> {
        let mut first = (f64::INFINITY, usize::MAX);
        for c in 0..channels {
            if self.roots[c] < first.0 {
                first = (self.roots[c], c);
            }
        }
        let (theta, c) = first;
        if !(theta > 0.0 && theta < 1.0) {
            return None;
        }
        let t_ev = self.t + theta * h;
        // Cubic Hermite basis.
        let (t2, t3) = (theta * theta, theta * theta * theta);
        let (h00, h10, h01, h11) = (
            2.0 * t3 - 3.0 * t2 + 1.0,
            t3 - 2.0 * t2 + theta,
            -2.0 * t3 + 3.0 * t2,
            t3 - t2,
        );
        let hermite = |st: &Dopri5, y0: &[f64], k: usize| {
            h00 * y0[k] + h10 * h * st.k[0][k] + h01 * st.ynew[k] + h11 * h * st.k[6][k]
        };
        let n = self.layout.n;
        let (gd, gh) = if self.per_agent {
            let (i, li) = (c % n, c / n);
            let l = self.layout;
            let idx = [i, l.n + i, l.eta().start + i, l.nu().start + i];
            let dense = idx.map(|k| self.st.dense_component(theta, k));
            let herm = idx.map(|k| hermite(&self.st, &self.y, k));
            let last = [self.last_send[0][i], self.last_send[1][i]];
            let m = |v: &[f64]| crate::trigger::Measures {
                t: t_ev,
                ex2: (v[0] - self.held.sent_x[i]).powi(2),
                ez2: (v[1] - self.held.sent_z[i]).powi(2),
                eta: v[2],
                nu: v[3],
                last,
                ..Default::default()
            };
            (rule.evaluate(&m(&dense))[li], rule.evaluate(&m(&herm))[li])
        } else {
            self.st.dense(theta, &mut self.ybuf);
            // As `hermite` for every component, over slices cut to one length (no
            // bounds checks; the same operations in the same order).
            let d = self.y4.len();
            let (y0, k0, yn, k6) = (
                &self.y[..d],
                &self.st.k[0][..d],
                &self.st.ynew[..d],
                &self.st.k[6][..d],
            );
            let (h10h, h11h) = (h10 * h, h11 * h);
            for ((((o, y0), k0), yn), k6) in self.y4.iter_mut().zip(y0).zip(k0).zip(yn).zip(k6) {
                *o = h00 * y0 + h10h * k0 + h01 * yn + h11h * k6;
            }
            let at_root = rule.evaluate(
                &self
                    .sys
                    .measures_sized::<N, R>(rule, t_ev, &self.ybuf, &self.held),
            );
            self.at_root = Some((theta, at_root));
            (
                at_root[c],
                rule.evaluate(
                    &self
                        .sys
                        .measures_sized::<N, R>(rule, t_ev, &self.y4, &self.held),
                )[c],
            )
        };
        let dg = (gd.g - gh.g).abs();
        let allowed = self.sc.solver.event_rtol * gd.threshold.abs();
        (dg > allowed).then(|| (0.9 * (allowed / dg).powf(0.25)).clamp(0.2, 0.9))
    }

    /// After an accepted step: transmissions and the new state.
    fn advance<const N: usize, R: EventRule>(
        &mut self,
        rule: &R,
        channels: usize,
        h: f64,
        t_new: f64,
        on_breakpoint: bool,
    ) -> StepOutcome {
        let mut theta_star = f64::INFINITY;
        for c in 0..channels {
            theta_star = theta_star.min(self.roots[c]);
        }
        let t_star = if theta_star >= 1.0 {
            t_new
        } else {
            self.t + theta_star * h
        };
        if theta_star.is_finite() && !self.at_end(t_star) {
            if self.batched {
                return self.advance_batched::<N, R>(rule, channels, h, t_new);
            }
            return self.advance_to_event::<N, R>(rule, channels, theta_star, t_star, h);
        }
        self.observe_input(h);
        self.t = t_new;
        std::mem::swap(&mut self.y, &mut self.st.ynew);
        // The conditions at the step's end are the next step's first samples.
        for c in 0..channels {
            self.g_start[c] = self.samples[c][DEGREE];
        }
        self.g_start_valid = channels > 0;
        if on_breakpoint {
            // The right-hand side changes here: restart from a fresh derivative.
            self.process_breakpoints(self.t);
            self.restart::<N, R>(rule);
            return StepOutcome::Breakpoint;
        }
        self.st.fsal();
        let k0 = std::mem::take(&mut self.st.k[0]);
        self.observe_derivative(&k0);
        self.st.k[0] = k0;
        StepOutcome::Advanced
    }

    /// The exact rule: the step ends at the earliest root; every condition that holds
    /// there (or whose own root is within [`SIMULTANEOUS`]) transmits.
    fn advance_to_event<const N: usize, R: EventRule>(
        &mut self,
        rule: &R,
        channels: usize,
        theta_star: f64,
        t_ev: f64,
        h: f64,
    ) -> StepOutcome {
        let theta_ev = theta_star.min(1.0);
        // The interpolation check may have left the state and the conditions here.
        let at_root = self
            .at_root
            .take()
            .and_then(|(th, c)| (th == theta_ev).then_some(c));
        let mut yev = std::mem::take(&mut self.ybuf);
        if at_root.is_none() {
            self.st.dense(theta_ev, &mut yev);
        }
        let n = self.layout.n;
        let mut fire = std::mem::take(&mut self.fire);
        fire.clear();
        let close = |r: f64| r.is_finite() && (r - theta_star) * h <= SIMULTANEOUS * (1.0 + t_ev);
        let mut residual = 0.0_f64;
        if self.per_agent {
            for i in 0..n {
                let last = [self.last_send[0][i], self.last_send[1][i]];
                let c = rule.evaluate(&self.sys.agent_measures(i, t_ev, &yev, &self.held, last));
                for layer in Layer::BOTH {
                    let k = layer.index() * n + i;
                    if close(self.roots[k]) || c[layer.index()].fires() {
                        residual =
                            residual.max(self.honest_residual::<N, R>(rule, k, c[layer.index()]));
                        fire.push((layer, Some(i)));
                    }
                }
            }
        } else {
            let c = at_root.unwrap_or_else(|| {
                rule.evaluate(
                    &self
                        .sys
                        .measures_sized::<N, R>(rule, t_ev, &yev, &self.held),
                )
            });
            let mut f = [false; 2];
            for k in 0..channels {
                f[k] = close(self.roots[k]) || c[k].fires();
                if f[k] {
                    residual = residual.max(self.honest_residual::<N, R>(rule, k, c[k]));
                }
            }
            if self.coupled {
                f = [true, true];
            }
            for layer in Layer::BOTH {
                if f[layer.index()] {
                    fire.push((layer, None));
                }
            }
        }
        self.stats.max_event_residual = self.stats.max_event_residual.max(residual);
        self.g_start_valid = false;
        self.observe_input(t_ev - self.t);
        self.t = t_ev;
        self.y.copy_from_slice(&yev);
        self.ybuf = yev;
        let y = std::mem::take(&mut self.y);
        let mut ok = true;
        for &(layer, agent) in &fire {
            if ok {
                ok = self.transmit(layer, agent, t_ev, &y, None);
            }
        }
        self.fire = fire;
        self.y = y;
        if !ok {
            return StepOutcome::Stopped;
        }
        self.restart::<N, R>(rule);
        StepOutcome::Events
    }

    /// `|g| / threshold` at an event on the interpolant plus the embedded error estimate
    /// of `g` (the honest residual on the true solution).
    fn honest_residual<const N: usize, R: EventRule>(
        &mut self,
        rule: &R,
        channel: usize,
        at_event: Check,
    ) -> f64 {
        let g4 = self.conditions_4th_order::<N, R>(rule, channel);
        let dg = (self.samples[channel][DEGREE] - g4.g).abs();
        self.stats.max_interpolant_residual =
            self.stats.max_interpolant_residual.max(at_event.residual());
        (at_event.g.abs() + dg) / at_event.threshold.abs().max(f64::MIN_POSITIVE)
    }

    /// The batched rule: every agent's first crossing in the step, in time order, each
    /// with the state at its own time; the step is kept whole.
    fn advance_batched<const N: usize, R: EventRule>(
        &mut self,
        rule: &R,
        channels: usize,
        h: f64,
        t_new: f64,
    ) -> StepOutcome {
        let n = self.layout.n;
        let mut list: Vec<(f64, usize)> = (0..channels)
            .filter(|&c| self.roots[c].is_finite())
            .map(|c| (self.roots[c], c))
            .collect();
        list.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        self.observe_input(h);
        let t0 = self.t;
        let mut ok = true;
        let mut residual = 0.0_f64;
        self.step_min_interval = f64::INFINITY;
        // The state at each event: only the sender's components are needed.
        let mut y = std::mem::take(&mut self.y);
        for (theta, c) in list {
            let t_ev = if theta >= 1.0 { t_new } else { t0 + theta * h };
            if self.at_end(t_ev) || !ok {
                continue;
            }
            let (i, li) = (c % n, c / n);
            let layer = Layer::BOTH[li];
            let l = self.layout;
            let th = theta.min(1.0);
            let comp = l.layer(layer).start + i;
            y[comp] = self.st.dense_component(th, comp);
            let int = l.internal_of(layer).start + i;
            y[int] = self.st.dense_component(th, int);
            let last = [self.last_send[0][i], self.last_send[1][i]];
            let chk = rule.evaluate(&self.sys.agent_measures(i, t_ev, &y, &self.held, last))[li];
            residual = residual.max(self.honest_residual::<N, R>(rule, c, chk));
            ok = self.transmit(layer, Some(i), t_ev, &y, None);
        }
        self.stats.max_event_residual = self.stats.max_event_residual.max(residual);
        // Each sender sends at most once a step: the next step is no longer than the
        // shortest interval between two sends of one sender seen here.
        if self.step_min_interval.is_finite() && self.step_min_interval > 0.0 {
            self.h = self.h.min(self.step_min_interval);
        }
        y.copy_from_slice(&self.st.ynew);
        self.y = y;
        self.t = t_new;
        self.g_start_valid = false;
        if !ok {
            return StepOutcome::Stopped;
        }
        if self.next_break.is_some_and(|b| b <= t_new) {
            self.process_breakpoints(self.t);
        }
        self.restart::<N, R>(rule);
        StepOutcome::Events
    }

    /// A fresh derivative after the right-hand side changed, and the next breakpoint (for
    /// the adaptive step's size and rule, known at compile time).
    fn restart<const N: usize, R: EventRule>(&mut self, rule: &R) {
        self.sys.rhs_with::<N, R>(
            rule,
            self.t,
            &self.y,
            &self.held,
            &mut self.st.k[0],
            &mut self.work,
        );
        self.stats.rhs_evals += 1;
        self.g_start_valid = false;
        self.next_break = self.next_breakpoint();
        let k0 = std::mem::take(&mut self.st.k[0]);
        self.observe_derivative(&k0);
        self.st.k[0] = k0;
    }
}

/// Runs `sim` to the end, handing every step and event to the recorder, the event log,
/// the extremes and `user` (progress at most 200 times a run, every event).
pub fn execute(
    sim: &mut Simulator,
    obs: &mut (
        &mut Recorder,
        &mut EventLog,
        &mut Extremes,
        &mut dyn Observer,
    ),
) {
    let (rec, log, ext, user) = obs;
    rec.start(sim);
    ext.step(sim);
    if sim.fixed_euler_applies() {
        match sim.layout.n {
            1 => sim.run_euler_fixed::<1>(rec, log, *user),
            2 => sim.run_euler_fixed::<2>(rec, log, *user),
            3 => sim.run_euler_fixed::<3>(rec, log, *user),
            4 => sim.run_euler_fixed::<4>(rec, log, *user),
            5 => sim.run_euler_fixed::<5>(rec, log, *user),
            6 => sim.run_euler_fixed::<6>(rec, log, *user),
            7 => sim.run_euler_fixed::<7>(rec, log, *user),
            _ => sim.run_euler_fixed::<8>(rec, log, *user),
        }
        rec.end(sim);
        return;
    }
    let t_end = sim.scenario().t_end;
    let mut last_progress = 0usize;
    loop {
        let outcome = sim.step();
        // Transmissions come with any outcome (at controller ticks with a breakpoint).
        for e in sim.step_events() {
            rec.event(sim, e);
            log.event(e);
            user.event(e);
        }
        if matches!(outcome, StepOutcome::Finished | StepOutcome::Stopped) {
            break;
        }
        rec.step(sim);
        ext.step(sim);
        let p = (sim.t() / t_end * 200.0) as usize;
        if p != last_progress {
            last_progress = p;
            user.progress(sim.t());
        }
    }
    rec.end(sim);
}

// ----- the fixed-size Euler loop ------------------------------------------------------

impl Simulator<'_> {
    /// Whether the fixed-size Euler loop applies: Euler, the layer-wide dynamic rule, an
    /// affine right-hand side (an affine attack on single integrators), no hardware
    /// effects, up to 8 agents, `solver.kernel = "auto"`.
    fn fixed_euler_applies(&self) -> bool {
        let hw = &self.sc.hardware;
        self.dt > 0.0
            && self.sc.solver.fixed_size_kernel
            && matches!(self.rule, RuleKind::Dynamic(d) if d.scope == crate::trigger::Scope::Layer)
            && self.layout.n <= 8
            && self.layout.internal == 1
            && self.layout.extra == 0
            && self.sys.is_affine(&self.held)
            && hw.controller_period.is_none()
            && hw.delay == 0.0
            && self.limits.is_none()
            && self.step_index == 0
    }

    /// The paper's Euler loop on fixed-size arrays (the state kept in registers): the
    /// same formulas in the same order as [`Simulator::step`], so the same numbers; the
    /// observers are called where the general loop calls them. BENCHMARKS.md has the
    /// measurement that keeps it (the general step is about twice as slow at N = 5).
    ///
    /// (Compiled for AVX2 as well, this loop ran 10% slower: 50 ms against 45 ms at
    /// dt = 1e-5, so it stays on the baseline instruction set.)
    fn run_euler_fixed<const N: usize>(
        &mut self,
        rec: &mut Recorder,
        log: &mut EventLog,
        user: &mut dyn Observer,
    ) {
        let RuleKind::Dynamic(rule) = self.rule else {
            unreachable!("checked by fixed_euler_applies")
        };
        let dt = self.dt;
        let steps = self.steps_total;
        let record_every = rec.record_every();
        let limit2 = self.sc.solver.divergence_limit * self.sc.solver.divergence_limit;
        let mat = |m: &auxlayer_core::Csr| -> [[f64; N]; N] {
            let d = m.to_row_major();
            let mut out = [[0.0; N]; N];
            for (i, row) in out.iter_mut().enumerate() {
                row.copy_from_slice(&d[i * N..(i + 1) * N]);
            }
            out
        };
        // Agent i's physical and auxiliary numbers side by side, `[x_i, z_i]`: the two
        // layers' formulas are the same, so each operation below works on both lanes of
        // a pair at once (one vector instruction) and each lane computes exactly what
        // the general step computes for its layer, in the same order.
        let pairs = |a: &[f64], b: &[f64]| -> [[f64; 2]; N] {
            let mut out = [[0.0; 2]; N];
            for (i, p) in out.iter_mut().enumerate() {
                *p = [a[i], b[i]];
            }
            out
        };
        // `m[j][i] = [F_ij, H_ij]`: column j of both matrices, row by row.
        let (fm, hm) = (mat(self.sys.folded()), mat(&self.sys.law.h));
        let mut m = [[[0.0; 2]; N]; N];
        for (j, col) in m.iter_mut().enumerate() {
            for (i, p) in col.iter_mut().enumerate() {
                *p = [fm[i][j], hm[i][j]];
            }
        }
        let (f, h) = self.sys.affine_inputs(&self.held);
        let mut inputs = pairs(&f, &h);
        let mut sent = pairs(&self.held.sent_x, &self.held.sent_z);
        let l = self.layout;
        let mut w = pairs(&self.y[l.x()], &self.y[l.z()]);
        let mut q = [self.y[l.eta().start], self.y[l.nu().start]];
        let write = |y: &mut [f64], w: &[[f64; 2]; N], q: [f64; 2]| {
            for (i, p) in w.iter().enumerate() {
                y[i] = p[0];
                y[N + i] = p[1];
            }
            y[2 * N] = q[0];
            y[2 * N + 1] = q[1];
        };
        // `sum_i (w_i - s_i)^2` per lane, in index order: `[||e_x||^2, ||e_z||^2]`.
        let errors = |w: &[[f64; 2]; N], s: &[[f64; 2]; N]| -> [f64; 2] {
            let mut e2 = [0.0; 2];
            for i in 0..N {
                for k in 0..2 {
                    e2[k] += (w[i][k] - s[i][k]) * (w[i][k] - s[i][k]);
                }
            }
            e2
        };
        // The derivative `[x_i', z_i']`, the products column by column: every row's sum
        // still runs over j in ascending order (the same numbers), with the rows of both
        // matrices as the lanes of vector operations.
        let derivative = |w: &[[f64; 2]; N], inputs: &[[f64; 2]; N]| -> [[f64; 2]; N] {
            let mut d = [[0.0; 2]; N];
            for j in 0..N {
                let wj = w[j];
                for i in 0..N {
                    for k in 0..2 {
                        d[i][k] += m[j][i][k] * wj[k];
                    }
                }
            }
            for i in 0..N {
                for k in 0..2 {
                    d[i][k] += inputs[i][k];
                }
            }
            d
        };
        // The Euler update of `w` by `hh d`, with `[||x'||^2, ||z'||^2]`.
        let update = |w: &mut [[f64; 2]; N], d: &[[f64; 2]; N], hh: f64| -> [f64; 2] {
            let mut d2 = [0.0; 2];
            for i in 0..N {
                for k in 0..2 {
                    d2[k] += d[i][k] * d[i][k];
                    w[i][k] += hh * d[i][k];
                }
            }
            d2
        };
        // `||y||^2` of the state `w`, `(eta, nu)`.
        let norm2 = |w: &[[f64; 2]; N], eta: f64, nu: f64| -> f64 {
            let mut y2 = 0.0;
            for p in w {
                y2 += p[0] * p[0] + p[1] * p[1];
            }
            y2 + (eta * eta + nu * nu)
        };
        let progress_every = (steps / 200).max(1);
        let (mut mx2, mut mz2) = (self.max_d2[0], self.max_d2[1]);
        let mut min_int = self.observed.min_internal;
        let (mut to_record, mut to_progress) = (record_every, progress_every);
        let mut carried: Option<[f64; 2]> = None;
        // A bound on `||y||` (see the divergence guard below); infinite: not yet taken.
        let mut bound = f64::INFINITY;
        let limit_margin = self.sc.solver.divergence_limit * (1.0 - 1e-6);
        // The step's start time `s dt`, the previous step's end, and `s + 1` as a float
        // (exact below 2^53): no conversion from an integer per step.
        let (mut t, mut s_next) = (0.0 * dt, 1.0_f64);
        let mut s = 0;
        while s < steps {
            // The same guards as the general step: max_steps, Ctrl-C, max_wall_s.
            if !self.within_limits() {
                break;
            }
            // Plain steps first: steps that are not the last, at which no row is recorded
            // and no progress reported, and at whose start (after this one) the guards
            // cannot stop the run (`within_limits` acts only at multiples of 1024 steps
            // and at `max_steps`). Each is computed as below; it is kept when its
            // conditions do not fire and its state needs no divergence check, otherwise
            // it is dropped and taken again by the full step after the loop (the same
            // numbers). The loop calls nothing, so the state stays in registers.
            let done = self.stats.steps as u64;
            let guard = (done / 1024 + 1) * 1024;
            let guard = guard.min(self.sc.solver.max_steps.max(done + 1));
            let plain = (guard - done)
                .min(steps - 1 - s)
                .min(to_record - 1)
                .min(to_progress - 1);
            let mut kept = 0;
            while kept < plain {
                let t_next = s_next * dt;
                let hh = t_next - t;
                let d = derivative(&w, &inputs);
                let e2 = carried.unwrap_or_else(|| errors(&w, &sent));
                let [deta, dnu] = rule.internal_rates(e2[0], e2[1], q[0], q[1]);
                let mut wn = w;
                let [dx2, dz2] = update(&mut wn, &d, hh);
                let qn = [q[0] + hh * deta, q[1] + hh * dnu];
                let [eta, nu] = qn;
                let mut bn = bound + hh * (dx2 + dz2 + deta * deta + dnu * dnu).sqrt();
                if bn > limit_margin {
                    let y2 = norm2(&wn, eta, nu);
                    if !(y2 <= limit2) {
                        break;
                    }
                    bn = y2.sqrt();
                }
                let e2n = errors(&wn, &sent);
                let c = rule.evaluate(&crate::trigger::Measures {
                    t: t_next,
                    ex2: e2n[0],
                    ez2: e2n[1],
                    eta,
                    nu,
                    last: self.held.last,
                    ..Default::default()
                });
                if c[0].fires() || c[1].fires() {
                    break;
                }
                // Kept: what the full step does for a step without transmissions.
                if dx2 > mx2 {
                    mx2 = dx2;
                }
                if dz2 > mz2 {
                    mz2 = dz2;
                }
                if eta < min_int {
                    min_int = eta;
                }
                if nu < min_int {
                    min_int = nu;
                }
                (w, q, bound, carried, t) = (wn, qn, bn, Some(e2n), t_next);
                s_next += 1.0;
                kept += 1;
            }
            if kept > 0 {
                s += kept;
                self.stats.steps += kept as usize;
                self.stats.rhs_evals += kept as usize;
                self.step_index = s;
                self.t = t;
                to_record -= kept;
                to_progress -= kept;
                if kept == plain {
                    continue;
                }
            }
            let last = s + 1 == steps;
            let t_next = if last { self.t_end } else { s_next * dt };
            s_next += 1.0;
            let hh = t_next - t;
            let d = derivative(&w, &inputs);
            // The sampling errors of this state: those of the last step's conditions
            // when nothing was sent since (the same sums of the same numbers).
            let e2 = carried.take().unwrap_or_else(|| errors(&w, &sent));
            let [deta, dnu] = rule.internal_rates(e2[0], e2[1], q[0], q[1]);
            let [dx2, dz2] = update(&mut w, &d, hh);
            q[0] += hh * deta;
            q[1] += hh * dnu;
            let [eta, nu] = q;
            // The divergence guard `||y||^2 <= limit^2`, with the sum of squares taken
            // only when a bound on `||y||` could exceed the limit: the step moves `y` by
            // `hh ||y'||`, so `||y_new|| <= ||y|| + hh ||y'||`. The bound keeps a margin
            // of 1e-6 for rounding, far above what 10^9 steps can build up, and is reset
            // to the exact norm whenever that is taken; a NaN or an infinity in `y'`
            // makes the bound NaN or infinite and so takes the sum.
            bound += hh * (dx2 + dz2 + deta * deta + dnu * dnu).sqrt();
            let y2 = if bound <= limit_margin {
                0.0
            } else {
                let y2 = norm2(&w, eta, nu);
                bound = y2.sqrt();
                y2
            };
            // As `f64::max` and `f64::min` (a NaN never replaces the running value, which
            // is never NaN itself), in a compare instead of a NaN-aware select.
            if dx2 > mx2 {
                mx2 = dx2;
            }
            if dz2 > mz2 {
                mz2 = dz2;
            }
            self.stats.steps += 1;
            self.stats.rhs_evals += 1;
            self.step_index = s + 1;
            self.t = t_next;
            t = t_next;
            if y2 <= limit2 {
                if eta < min_int {
                    min_int = eta;
                }
                if nu < min_int {
                    min_int = nu;
                }
            } else {
                let mut y = std::mem::take(&mut self.y);
                write(&mut y, &w, q);
                let ok = self.healthy(t_next, &y);
                self.y = y;
                if !ok {
                    break;
                }
            }
            let mut ok = true;
            if !last {
                let e2 = errors(&w, &sent);
                let c = rule.evaluate(&crate::trigger::Measures {
                    t: t_next,
                    ex2: e2[0],
                    ez2: e2[1],
                    eta,
                    nu,
                    last: self.held.last,
                    ..Default::default()
                });
                carried = Some(e2);
                if c[0].fires() || c[1].fires() {
                    carried = None;
                    self.step_events.clear();
                    let mut y = std::mem::take(&mut self.y);
                    write(&mut y, &w, q);
                    for layer in Layer::BOTH {
                        if ok && c[layer.index()].fires() {
                            ok = self.transmit(layer, None, t_next, &y, Some(dt));
                        }
                    }
                    self.y = y;
                    for e in &self.step_events {
                        rec.event(self, e);
                        log.event(e);
                        user.event(e);
                    }
                    let (f, h) = self.sys.affine_inputs(&self.held);
                    inputs = pairs(&f, &h);
                    sent = pairs(&self.held.sent_x, &self.held.sent_z);
                }
            }
            to_record -= 1;
            if to_record == 0 || last || !ok {
                to_record = record_every;
                let mut y = std::mem::take(&mut self.y);
                write(&mut y, &w, q);
                self.y = y;
                rec.step(self);
            }
            if !ok {
                break;
            }
            to_progress -= 1;
            if to_progress == 0 {
                to_progress = progress_every;
                user.progress(t_next);
            }
            s += 1;
        }
        let mut y = std::mem::take(&mut self.y);
        write(&mut y, &w, q);
        self.y = y;
        self.max_d2 = [mx2, mz2];
        self.observed.min_internal = min_int;
        self.done = true;
    }
}

/// The Euler update `y += h dy` with `(||dx||^2, ||dz||^2, ||y||^2)` of the new state, each
/// sum taken in index order (the fixed-size paths: bit-identical to the code they replace).
#[inline(always)]
fn euler_update_in_order(y: &mut [f64], dy: &[f64], n: usize, h: f64) -> (f64, f64, f64) {
    let (mut dx2, mut dz2, mut y2) = (0.0, 0.0, 0.0);
    let (yx, yrest) = y.split_at_mut(n);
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
    (dx2, dz2, y2)
}

/// Partial sums per lane in [`euler_update_lanes`].
pub(super) const LANES: usize = 8;

/// What [`euler_update_lanes`] returns besides the new state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct UpdateSums {
    pub dx2: f64,
    pub dz2: f64,
    pub y2: f64,
    /// The smallest internal variable of the new state (`+inf` with none).
    pub min_internal: f64,
}

/// [`euler_update_in_order`] for any size, each sum split over [`LANES`] partial sums
/// (the lanes of one vector register) that are added at the end: the update runs at the
/// speed of memory instead of waiting for each addition of one long sum. The sums differ
/// from the in-order ones only by rounding; they serve as the divergence guard and the
/// largest derivative (`M_x`, `M_z`). The same pass takes the smallest of the `2 m`
/// internal variables that follow `x` and `z` (a minimum does not depend on the order).
///
/// On x86-64 with AVX2 the same code runs compiled for AVX2's wider registers (the same
/// operations in the same order, without fused multiply-adds: the same numbers).
#[inline]
fn euler_update_lanes(y: &mut [f64], dy: &[f64], n: usize, m: usize, h: f64) -> UpdateSums {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2 (checked above).
        return unsafe { euler_update_lanes_avx2(y, dy, n, m, h) };
    }
    euler_update_lanes_portable(y, dy, n, m, h)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn euler_update_lanes_avx2(
    y: &mut [f64],
    dy: &[f64],
    n: usize,
    m: usize,
    h: f64,
) -> UpdateSums {
    euler_update_lanes_portable(y, dy, n, m, h)
}

#[inline(always)]
fn euler_update_lanes_portable(
    y: &mut [f64],
    dy: &[f64],
    n: usize,
    m: usize,
    h: f64,
) -> UpdateSums {
    #[inline(always)]
    fn pass(
        y: &mut [f64],
        dy: &[f64],
        h: f64,
        d2: &mut [f64; LANES],
        y2: &mut [f64; LANES],
        min: Option<&mut [f64; LANES]>,
    ) {
        let mut yc = y.chunks_exact_mut(LANES);
        let mut dc = dy.chunks_exact(LANES);
        let mut none = [0.0; LANES];
        let (track, mn) = match min {
            Some(m) => (true, m),
            None => (false, &mut none),
        };
        for (vs, ds) in (&mut yc).zip(&mut dc) {
            for l in 0..LANES {
                d2[l] += ds[l] * ds[l];
                vs[l] += h * ds[l];
                y2[l] += vs[l] * vs[l];
                if track && vs[l] < mn[l] {
                    mn[l] = vs[l];
                }
            }
        }
        for (v, d) in yc.into_remainder().iter_mut().zip(dc.remainder()) {
            d2[0] += d * d;
            *v += h * d;
            y2[0] += *v * *v;
            if track && *v < mn[0] {
                mn[0] = *v;
            }
        }
    }
    let (mut dx2, mut dz2, mut rest2, mut y2) =
        ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
    let mut min = [f64::INFINITY; LANES];
    let (yx, yrest) = y.split_at_mut(n);
    let (yz, yrest) = yrest.split_at_mut(n);
    let (yint, yextra) = yrest.split_at_mut(2 * m);
    pass(yx, &dy[..n], h, &mut dx2, &mut y2, None);
    pass(yz, &dy[n..2 * n], h, &mut dz2, &mut y2, None);
    pass(
        yint,
        &dy[2 * n..2 * n + 2 * m],
        h,
        &mut rest2,
        &mut y2,
        Some(&mut min),
    );
    pass(yextra, &dy[2 * n + 2 * m..], h, &mut rest2, &mut y2, None);
    let sum = |a: [f64; LANES]| a.iter().sum::<f64>();
    UpdateSums {
        dx2: sum(dx2),
        dz2: sum(dz2),
        y2: sum(y2),
        min_internal: min.iter().copied().fold(f64::INFINITY, f64::min),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_update_by_lanes_moves_the_state_as_in_order_and_sums_to_rounding() {
        for n in [1, 7, 8, 9, 100, 1003] {
            let len = 4 * n + 3;
            let y0: Vec<f64> = (0..len)
                .map(|k| ((k * 37 % 101) as f64 - 50.0) * 0.1)
                .collect();
            let dy: Vec<f64> = (0..len)
                .map(|k| ((k * 53 % 89) as f64 - 44.0) * 0.3)
                .collect();
            let (mut a, mut b) = (y0.clone(), y0);
            let s = euler_update_lanes(&mut a, &dy, n, n, 1e-3);
            let r = euler_update_in_order(&mut b, &dy, n, 1e-3);
            assert_eq!(a, b, "n = {n}");
            let min = b[2 * n..4 * n]
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
            assert_eq!(s.min_internal, min, "n = {n}");
            let s = (s.dx2, s.dz2, s.y2);
            for (u, v) in [(s.0, r.0), (s.1, r.1), (s.2, r.2)] {
                assert!((u - v).abs() <= 1e-13 * v.abs(), "n = {n}: {u} vs {v}");
            }
            // Not a stale or partial sum: the squares of the new state.
            let direct: f64 = b.iter().map(|v| v * v).sum();
            assert!((s.2 - direct).abs() <= 1e-13 * direct);
        }
    }
}
