//! The stepping loops of a single-layer run: Euler and Dormand-Prince with located
//! broadcasts (the rules are in the module documentation of [`super`]).

use super::system::{Scratch, SingleSystem};
use super::{SingleRun, SingleStats};
use crate::attack::Step;
use crate::integrate::{initial_step, next_step, Dopri5};
use crate::scenario::{Method, Scenario};
use crate::sim::{Rows, Termination, EULER_ZENO_STEPS, SIMULTANEOUS};
use crate::trigger::{AgentId, Layer};
use auxlayer_core::protocol::{Broadcast, Protocol};
use std::time::Instant;

/// Bytes a recorded number takes in `trajectory.csv`, for the `[output] max_bytes`
/// estimate.
const BYTES_PER_NUMBER: u64 = 20;

/// Sampling nodes per step for the broadcast conditions (adaptive).
const NODES: usize = 16;

/// Runs `sc` under the single-layer `protocol` (the scenario's graph, pins, leader,
/// attack, initial states, dynamics, horizon and solver; its `[auxiliary]` and
/// `[trigger]` are not used).
pub fn simulate_single(sc: &Scenario, protocol: &dyn Protocol) -> SingleRun {
    let start = Instant::now();
    let law = sc.law();
    let sys = SingleSystem::new(
        &law.a,
        &law.b,
        sc.leader,
        sc.attack.as_ref(),
        protocol,
        sc.dynamics.as_ref(),
    );
    let mut run = Runner::new(sc, &sys, protocol.broadcast());
    let termination = match sc.solver.method {
        Method::Euler { dt } => run.euler(dt),
        Method::Adaptive { rtol, atol } => run.adaptive(rtol, atol),
    };
    let mut stats = run.stats;
    stats.solve_s = start.elapsed().as_secs_f64();
    let y_final = run.y.clone();
    if !matches!(termination, Termination::Completed) || run.rec.t.last() != Some(&run.t) {
        let t = run.t;
        run.record(t);
    }
    SingleRun {
        protocol: protocol.name().to_string(),
        t: run.rec.t,
        rows: run.rec.rows,
        agents: run.rec.agents,
        tracking: run.rec.tracking,
        d_norm: run.rec.d_norm,
        events: run.events,
        per_agent: run.per_agent,
        min_interval: run.min_interval,
        stats,
        termination,
        t_final: run.t,
        y_final,
        truncated_at: run.rec.truncated_at,
        compromised: sc.attack.compromised().to_vec(),
    }
}

struct Recorder {
    agents: Vec<usize>,
    t: Vec<f64>,
    rows: Rows,
    tracking: Vec<f64>,
    d_norm: Vec<f64>,
    max_rows: usize,
    truncated_at: Option<f64>,
    next: f64,
    k: u64,
    dt: f64,
}

struct Runner<'s, 'a> {
    sc: &'s Scenario,
    sys: &'s SingleSystem<'a>,
    broadcast: Option<Broadcast>,
    n: usize,
    t: f64,
    y: Vec<f64>,
    /// The last broadcast of each agent (event-triggered protocols).
    xhat: Vec<f64>,
    last_event: Vec<f64>,
    consecutive: Vec<usize>,
    events: Vec<(f64, usize)>,
    per_agent: Vec<u64>,
    min_interval: Vec<f64>,
    degree: Vec<u64>,
    directed_links: u64,
    stats: SingleStats,
    s: Scratch,
    rec: Recorder,
    wall: Instant,
}

impl<'s, 'a> Runner<'s, 'a> {
    fn new(sc: &'s Scenario, sys: &'s SingleSystem<'a>, broadcast: Option<Broadcast>) -> Self {
        let n = sys.n;
        let mut y = sc.initial_x.clone();
        y.extend(sc.dynamics.initial_extra(&sc.initial_x));
        let agents: Vec<usize> = sc.output.agents.clone().unwrap_or_else(|| (0..n).collect());
        let width = (agents.len() + y.len() - n + 3) as u64;
        let max_rows = (sc.output.max_bytes / (BYTES_PER_NUMBER * width)).max(2) as usize;
        let degree: Vec<u64> = (0..n)
            .map(|i| sys.a.row(i).filter(|&(j, _)| j != i).count() as u64)
            .collect();
        let directed_links = degree.iter().sum();
        let mut stats = SingleStats::default();
        if broadcast.is_some() {
            stats.link_messages = directed_links;
        }
        let mut r = Runner {
            sc,
            sys,
            broadcast,
            n,
            t: 0.0,
            xhat: y[..n].to_vec(),
            y,
            last_event: vec![0.0; n],
            consecutive: vec![0; n],
            events: Vec::new(),
            per_agent: vec![0; n],
            min_interval: vec![f64::INFINITY; n],
            degree,
            directed_links,
            stats,
            s: sys.scratch(),
            rec: Recorder {
                agents,
                t: Vec::new(),
                rows: Rows::default(),
                tracking: Vec::new(),
                d_norm: Vec::new(),
                max_rows,
                truncated_at: None,
                next: 0.0,
                k: 0,
                dt: sc.solver.record_dt,
            },
            wall: Instant::now(),
        };
        let x = r.y[..n].to_vec();
        let c = |j: usize| [x[j], 0.0, 0.0, 0.0, 0.0];
        r.sys.observe(
            &mut r.s,
            &Step {
                t_start: 0.0,
                t_end: 0.0,
                t_old: 0.0,
                h_old: 0.0,
                coeff: &c,
            },
        );
        r.record(0.0);
        r
    }

    /// Hands the attack the step `[t_start, t_end]` of the sent values: the held broadcasts
    /// under an event-triggered protocol, else the states (`dense`: the adaptive step's
    /// coefficients; `None`: the straight line from `y0`).
    fn observe(&mut self, t_start: f64, t_end: f64, y0: &[f64], dense: Option<&Dopri5>) {
        if self.s.memory.is_none() {
            return;
        }
        let (y, xhat) = (&self.y, &self.xhat);
        let event_triggered = self.broadcast.is_some();
        let c = |j: usize| {
            if event_triggered {
                [xhat[j], 0.0, 0.0, 0.0, 0.0]
            } else if let Some(dp) = dense {
                dp.coefficients(j)
            } else {
                [y0[j], y[j] - y0[j], 0.0, 0.0, 0.0]
            }
        };
        let (t_old, h_old) = match dense {
            Some(dp) if !event_triggered => (dp.t_old, dp.h_old),
            _ => (t_start, t_end - t_start),
        };
        let step = Step {
            t_start,
            t_end,
            t_old,
            h_old,
            coeff: &c,
        };
        self.sys.observe(&mut self.s, &step);
    }

    fn record_state(&mut self, t: f64, y: &[f64]) {
        let rec = &mut self.rec;
        if rec.t.len() >= rec.max_rows {
            rec.truncated_at.get_or_insert(t);
            return;
        }
        let n = self.n;
        let x0 = self.sc.leader;
        rec.t.push(t);
        let mut row = Vec::with_capacity(rec.agents.len() + y.len() - n);
        row.extend(rec.agents.iter().map(|&i| y[i]));
        row.extend_from_slice(&y[n..]);
        rec.rows.push(&row);
        rec.tracking
            .push(if self.sys.compromised.iter().any(|&c| c) {
                self.sys.tracking_error(&y[..n])
            } else {
                y[..n].iter().map(|x| (x - x0).abs()).fold(0.0, f64::max)
            });
        self.sys.attack_into(t, &y[..n], &mut self.s);
        rec.d_norm
            .push(self.s.d.iter().map(|d| d * d).sum::<f64>().sqrt());
    }

    fn record(&mut self, t: f64) {
        let y = std::mem::take(&mut self.y);
        self.record_state(t, &y);
        self.y = y;
    }

    fn advance_grid(&mut self) {
        self.rec.k += 1;
        self.rec.next = self.rec.k as f64 * self.rec.dt;
    }

    /// The checks after each accepted step; `Some` ends the run.
    fn guard(&self) -> Option<Termination> {
        let x = &self.y;
        if x.iter().any(|v| !v.is_finite()) {
            return Some(Termination::NonFinite { t: self.t });
        }
        let m = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let solver = &self.sc.solver;
        if m > solver.divergence_limit {
            return Some(Termination::Diverged {
                t: self.t,
                magnitude: m,
                limit: solver.divergence_limit,
            });
        }
        if self.stats.steps > solver.max_steps {
            return Some(Termination::TooManySteps {
                t: self.t,
                limit: solver.max_steps,
            });
        }
        if self.wall.elapsed().as_secs_f64() > solver.max_wall_s {
            return Some(Termination::WallTime {
                t: self.t,
                limit: solver.max_wall_s,
            });
        }
        None
    }

    /// Agent `j` broadcasts at `t`: `Some` ends the run (too many events, Zeno).
    fn fire(&mut self, j: usize, t: f64, value: f64) -> Option<Termination> {
        self.xhat[j] = value;
        // From the initial broadcast at t = 0 on: every interval counts.
        let interval = t - self.last_event[j];
        self.min_interval[j] = self.min_interval[j].min(interval);
        self.last_event[j] = t;
        self.per_agent[j] += 1;
        self.stats.link_messages += self.degree[j];
        if self.sc.output.events {
            self.events.push((t, j));
        }
        let total: u64 = self.per_agent.iter().sum();
        let agent = Some(AgentId::new(j as u32 + 1));
        if total > self.sc.solver.max_events as u64 {
            let (busiest, count) = self
                .per_agent
                .iter()
                .enumerate()
                .max_by_key(|(_, &c)| c)
                .map(|(k, &c)| (k, c))
                .unwrap_or((j, 0));
            return Some(Termination::TooManyEvents {
                t,
                limit: self.sc.solver.max_events,
                senders: self.n,
                busiest: (
                    Layer::Physical,
                    Some(AgentId::new(busiest as u32 + 1)),
                    count,
                ),
            });
        }
        if matches!(self.sc.solver.method, Method::Adaptive { .. })
            && interval < self.sc.solver.min_interval
        {
            return Some(Termination::Zeno {
                t,
                layer: Layer::Physical,
                agent,
                interval,
                floor: self.sc.solver.min_interval,
            });
        }
        None
    }

    fn trusted(&mut self, h: f64) {
        if self.sys.attack.is_zero() {
            return;
        }
        let n = self.n;
        let v = if self.broadcast.is_some() {
            &self.xhat
        } else {
            &self.y[..n]
        };
        if self
            .sys
            .trusts_compromised(self.t, &self.y[..n], v, &mut self.s)
        {
            self.stats.trusted_compromised_s += h;
        }
    }

    fn step_end(&self, h: f64) -> (f64, bool) {
        let t_end = self.sc.t_end;
        let mut end = (self.t + h).min(t_end);
        let mut breakpoint = false;
        if let Some(bp) = self.sys.attack.next_breakpoint(self.t) {
            if bp > self.t && bp < end {
                end = bp;
                breakpoint = true;
            }
        }
        (end, breakpoint)
    }

    fn euler(&mut self, dt: f64) -> Termination {
        let n = self.n;
        let t_end = self.sc.t_end;
        let mut dy = vec![0.0; self.y.len()];
        let tol = 1e-9 * dt;
        self.advance_grid();
        while self.t < t_end - tol {
            let (end, _) = self.step_end(dt);
            let end = if t_end - end < tol { t_end } else { end };
            let h = end - self.t;
            self.trusted(h);
            let v = self.broadcast.is_some().then_some(&self.xhat[..]);
            self.sys.rhs(self.t, &self.y, v, &mut dy, &mut self.s);
            self.stats.rhs_evals += 1;
            let (t_start, y0) = match self.s.memory {
                Some(_) => (self.t, self.y[..n].to_vec()),
                None => (self.t, Vec::new()),
            };
            for (y, d) in self.y.iter_mut().zip(&dy) {
                *y += h * d;
            }
            self.t = end;
            self.observe(t_start, end, &y0, None);
            self.stats.steps += 1;
            if self.broadcast.is_none() {
                self.stats.link_messages += self.directed_links;
            }
            if let Some(stop) = self.guard() {
                return stop;
            }
            if let Some(b) = self.broadcast {
                if self.t < t_end {
                    for j in 0..n {
                        if self.sys.compromised[j] {
                            continue;
                        }
                        if b.condition(self.t, self.y[j], self.xhat[j]) >= 0.0 {
                            let value = self.y[j];
                            if let Some(stop) = self.fire(j, self.t, value) {
                                return stop;
                            }
                            self.consecutive[j] += 1;
                            if self.consecutive[j] >= EULER_ZENO_STEPS {
                                return Termination::EveryStep {
                                    t: self.t,
                                    layer: Layer::Physical,
                                    agent: Some(AgentId::new(j as u32 + 1)),
                                    dt,
                                };
                            }
                        } else {
                            self.consecutive[j] = 0;
                        }
                    }
                }
            }
            if self.t >= self.rec.next - tol {
                let t = self.t;
                self.record(t);
                while self.rec.next <= self.t + tol {
                    self.advance_grid();
                }
            }
        }
        Termination::Completed
    }

    fn derivative(&mut self, dp: &mut Dopri5) {
        let v = self.broadcast.is_some().then_some(&self.xhat[..]);
        self.sys.rhs(self.t, &self.y, v, &mut dp.k[0], &mut self.s);
        self.stats.rhs_evals += 1;
    }

    fn adaptive(&mut self, rtol: f64, atol: f64) -> Termination {
        let n = self.n;
        let dim = self.y.len();
        let t_end = self.sc.t_end;
        let mut dp = Dopri5::new(dim);
        self.derivative(&mut dp);
        let mut h = initial_step(&self.y, &dp.k[0], rtol, atol, t_end);
        let mut dense = vec![0.0; dim];
        self.advance_grid();
        while self.t < t_end {
            let (end, breakpoint) = self.step_end(h);
            let h_try = end - self.t;
            if h_try <= 4.0 * f64::EPSILON * self.t.abs().max(1.0) {
                if end >= t_end || breakpoint {
                    let (t_start, y0) = (self.t, self.y[..n].to_vec());
                    self.t = end;
                    self.observe(t_start, end, &y0, None);
                    self.derivative(&mut dp);
                    continue;
                }
                return Termination::StepSizeTooSmall {
                    t: self.t,
                    h: h_try,
                };
            }
            let err = {
                let sys = self.sys;
                let xhat = &self.xhat;
                let s = &mut self.s;
                let v = self.broadcast.is_some().then_some(&xhat[..]);
                let mut f = |t: f64, y: &[f64], dy: &mut [f64]| sys.rhs(t, y, v, dy, s);
                dp.attempt(&mut f, self.t, &self.y, h_try, rtol, atol)
            };
            self.stats.rhs_evals += 6;
            if err.is_nan() || err > 1.0 {
                self.stats.rejected += 1;
                h = if err.is_finite() {
                    next_step(h_try, err)
                } else {
                    0.2 * h_try
                };
                continue;
            }
            dp.accept(self.t, &self.y, h_try);
            self.stats.steps += 1;
            // The first broadcast inside the step, if any.
            let crossing = self
                .broadcast
                .and_then(|b| first_crossing(&dp, b, &self.xhat, &self.sys.compromised));
            let (t_stop, theta) = match crossing {
                Some(theta) => (self.t + theta * h_try, theta),
                None => (end, 1.0),
            };
            self.trusted(t_stop - self.t);
            if self.broadcast.is_none() {
                self.stats.link_messages += self.directed_links;
            }
            // The attack's memory takes the step before the records inside it are taken.
            self.observe(self.t, t_stop, &[], Some(&dp));
            // Record the grid times the step covers.
            while self.rec.next <= t_stop && self.rec.next < t_end {
                let th = (self.rec.next - self.t) / h_try;
                dp.dense(th.clamp(0.0, 1.0), &mut dense);
                let tn = self.rec.next;
                self.record_state(tn, &dense);
                self.advance_grid();
            }
            if theta < 1.0 {
                dp.dense(theta, &mut dense);
                self.y.copy_from_slice(&dense);
            } else {
                self.y.copy_from_slice(&dp.ynew);
            }
            self.t = if theta < 1.0 { t_stop } else { end };
            if let Some(stop) = self.guard() {
                return stop;
            }
            let mut fresh = breakpoint;
            if let (Some(b), true) = (self.broadcast, self.t < t_end) {
                for j in 0..n {
                    if self.sys.compromised[j] {
                        continue;
                    }
                    let thr = b.threshold(self.t);
                    if b.condition(self.t, self.y[j], self.xhat[j]) >= -SIMULTANEOUS * thr {
                        let value = self.y[j];
                        if let Some(stop) = self.fire(j, self.t, value) {
                            return stop;
                        }
                        fresh = true;
                    }
                }
            }
            if self.t >= t_end {
                break;
            }
            if fresh {
                self.derivative(&mut dp);
            } else {
                dp.fsal();
            }
            h = next_step(h_try, err);
        }
        Termination::Completed
    }
}

/// The earliest `theta` in `(0, 1]` of the step where some agent's broadcast condition
/// holds on the dense output: sampled at [`NODES`] points, the first sign change
/// bisected; the returned `theta` is on the side where the condition holds.
fn first_crossing(dp: &Dopri5, b: Broadcast, xhat: &[f64], skip: &[bool]) -> Option<f64> {
    let (t0, h) = (dp.t_old, dp.h_old);
    let g =
        |theta: f64, j: usize| b.condition(t0 + theta * h, dp.dense_component(theta, j), xhat[j]);
    let mut best: Option<f64> = None;
    for j in (0..skip.len()).filter(|&j| !skip[j]) {
        let limit = best.unwrap_or(1.0);
        let mut lo = 0.0;
        for k in 1..=NODES {
            let hi = (k as f64 / NODES as f64).min(limit);
            if g(hi, j) >= 0.0 {
                let (mut a, mut c) = (lo, hi);
                for _ in 0..80 {
                    let m = 0.5 * (a + c);
                    if m <= a || m >= c {
                        break;
                    }
                    if g(m, j) >= 0.0 {
                        c = m;
                    } else {
                        a = m;
                    }
                }
                best = Some(best.map_or(c, |b| b.min(c)));
                break;
            }
            if hi >= limit {
                break;
            }
            lo = hi;
        }
    }
    best
}
