//! Observers: what watches a run from outside the stepping code. The recorder samples
//! the trajectory (on its grid, at events if asked, for the chosen agents), the event
//! log keeps the transmissions and per-sender statistics, the extremes track per-agent
//! rates, and a user's [`Observer`] gets progress and events (a progress bar, a live
//! plot, a network bridge, a Python callback).

use super::run::{Columns, Event, Observed, Rows, SenderStats, Trajectory};
use super::simulator::Simulator;
use crate::linalg::norm2;
use crate::scenario::Scenario;
use crate::trigger::Layer;

/// Hooks called while a simulation runs.
pub trait Observer {
    /// Called now and then (at most 200 times a run) with the current time.
    fn progress(&mut self, _t: f64) {}
    /// Called for every transmission, in time order.
    fn event(&mut self, _e: &Event) {}
}

impl Observer for () {}

/// Samples the trajectory: the `record_dt` grid, a row per event (unless
/// `record_events = false`), the recorded agents only.
#[derive(Debug)]
pub struct Recorder {
    traj: Trajectory,
    record_dt: f64,
    t_end: f64,
    next_record: usize,
    record_every: u64,
    record_events: bool,
    full: Vec<f64>,
    dbuf: Vec<f64>,
    max_d_norm: f64,
    max_bytes: u64,
    bytes: u64,
    leader: f64,
    /// The agents the tracking error counts (all but the compromised ones), 0-based.
    honest: Vec<usize>,
}

impl Recorder {
    /// A recorder for the scenario's `[output]` choices.
    pub fn new(sc: &Scenario, sim: &Simulator) -> Self {
        let l = sim.layout();
        let agents: Vec<usize> = match &sc.output.agents {
            Some(a) => a.clone(),
            None => (0..l.n).collect(),
        };
        let all = agents.len() == l.n && agents.iter().enumerate().all(|(k, &i)| k == i);
        let record_every = match sc.solver.method {
            crate::scenario::Method::Euler { dt } => {
                ((sc.solver.record_dt / dt).round() as u64).max(1)
            }
            crate::scenario::Method::Adaptive { .. } => 1,
        };
        let columns = Columns {
            internal: if l.internal == 1 { 1 } else { agents.len() },
            agents,
            extra: l.extra,
            all,
        };
        Recorder {
            traj: Trajectory {
                y: Rows::with_width(columns.extra_start() + columns.extra),
                columns,
                ..Trajectory::default()
            },
            record_dt: sc.solver.record_dt,
            t_end: sc.t_end,
            next_record: 1,
            record_every,
            record_events: sc.output.record_events,
            full: vec![0.0; l.dim()],
            dbuf: vec![0.0; l.n],
            max_d_norm: 0.0,
            max_bytes: sc.output.max_bytes,
            bytes: 0,
            leader: sc.leader,
            honest: (0..l.n)
                .filter(|i| !sc.attack.compromised().contains(i))
                .collect(),
        }
    }

    fn push(&mut self, sim: &Simulator, t: f64) {
        if self.traj.t.last() == Some(&t) || self.traj.truncated_at.is_some() {
            return;
        }
        // About 20 bytes a number in trajectory.csv.
        let row_bytes = 20 * (self.traj.columns.extra_start() + self.traj.columns.extra + 2) as u64;
        if self.bytes + row_bytes > self.max_bytes {
            self.traj.truncated_at = Some(t);
            return;
        }
        self.bytes += row_bytes;
        let l = sim.layout();
        let c = &self.traj.columns;
        let sys = sim.system();
        if c.all {
            // The row is the whole state: written in place, its attack's size taken at
            // the end ([`Recorder::end`]).
            self.traj.y.push_with(|row| sim.state_at(t, row));
            self.traj.t.push(t);
            return;
        } else {
            let full = &mut self.full;
            sim.state_at(t, full);
            self.traj.y.push_with(|row| {
                let (xz, rest) = row.split_at_mut(2 * c.n());
                let (xs, zs) = xz.split_at_mut(c.n());
                for ((x, z), &i) in xs.iter_mut().zip(zs.iter_mut()).zip(&c.agents) {
                    *x = full[i];
                    *z = full[l.n + i];
                }
                let (internal, extra) = rest.split_at_mut(2 * c.internal);
                if l.internal == 1 {
                    internal[0] = full[l.eta().start];
                    internal[1] = full[l.nu().start];
                } else {
                    let (eta, nu) = internal.split_at_mut(c.internal);
                    for ((e, v), &i) in eta.iter_mut().zip(nu.iter_mut()).zip(&c.agents) {
                        *e = full[l.eta().start + i];
                        *v = full[l.nu().start + i];
                    }
                }
                extra.copy_from_slice(&full[l.extra()]);
            });
            sys.attack_into(t, &full[l.x()], &mut self.dbuf);
            // What the summary and the figures take over every agent, whichever are
            // recorded.
            let x = &full[l.x()];
            self.traj.x_avg.push(x.iter().sum::<f64>() / l.n as f64);
            let leader = self.leader;
            self.traj.tracking.push(
                self.honest
                    .iter()
                    .map(|&i| (x[i] - leader).abs())
                    .fold(0.0, f64::max),
            );
        }
        let dn = norm2(&self.dbuf).sqrt();
        self.max_d_norm = self.max_d_norm.max(dn);
        self.traj.t.push(t);
        self.traj.d_norm.push(dn);
    }

    fn record_time(&self, k: usize) -> f64 {
        (k as f64 * self.record_dt).min(self.t_end)
    }

    /// Records the grid points up to `until` (adaptive: from the last step's dense
    /// output).
    fn grid_until(&mut self, sim: &Simulator, until: f64) {
        loop {
            let tr = self.record_time(self.next_record);
            if tr > until || self.next_record as f64 * self.record_dt > self.t_end + 1e-12 {
                break;
            }
            self.push(sim, tr);
            self.next_record += 1;
        }
    }

    /// Euler: a grid row every this many steps.
    pub fn record_every(&self) -> u64 {
        self.record_every
    }

    /// The initial row.
    pub fn start(&mut self, sim: &Simulator) {
        self.push(sim, 0.0);
    }

    /// A transmission (the state at its time is the step's).
    pub fn event(&mut self, sim: &Simulator, e: &Event) {
        if sim.is_euler() {
            if self.record_events {
                self.push(sim, e.t);
            }
            return;
        }
        self.grid_until(sim, e.t);
        if self.record_events {
            self.push(sim, e.t);
        }
    }

    /// After a step.
    pub fn step(&mut self, sim: &Simulator) {
        if sim.is_euler() {
            let k = sim.step_index();
            if k.is_multiple_of(self.record_every) || sim.t() >= self.t_end {
                self.push(sim, sim.t());
            }
        } else {
            self.grid_until(sim, sim.t());
        }
    }

    /// At the end: the final row, and the attack's size in the rows that hold whole
    /// states (taken here in one pass over the rows, which do not depend on each other,
    /// rather than one at a time between steps). Required before
    /// [`Recorder::into_trajectory`].
    pub fn end(&mut self, sim: &Simulator) {
        self.push(sim, sim.t());
        if self.traj.columns.all {
            let (x, sys) = (sim.layout().x(), sim.system());
            let first = self.traj.d_norm.len();
            for (k, &t) in self.traj.t.iter().enumerate().skip(first) {
                let row = self.traj.y.get(k).expect("a row per time");
                sys.attack_into(t, &row[x.clone()], &mut self.dbuf);
                let dn = norm2(&self.dbuf).sqrt();
                self.max_d_norm = self.max_d_norm.max(dn);
                self.traj.d_norm.push(dn);
            }
        }
    }

    /// Moves the observed attack size into `observed`.
    pub fn finish(&self, observed: &mut Observed) {
        observed.max_d_norm = self.max_d_norm;
    }

    /// The recorded trajectory.
    pub fn into_trajectory(self) -> Trajectory {
        debug_assert_eq!(
            self.traj.d_norm.len(),
            self.traj.t.len(),
            "Recorder::end completes the rows"
        );
        self.traj
    }
}

/// The transmissions and per-sender statistics.
#[derive(Debug)]
pub struct EventLog {
    keep: bool,
    per_agent: bool,
    events: Vec<Event>,
    last: [Vec<f64>; 2],
    stats: SenderStats,
}

impl EventLog {
    /// A log; the events themselves are kept unless `[output] events = false`.
    pub fn new(sc: &Scenario, sim: &Simulator) -> Self {
        let senders = if sim.per_agent() { sim.layout().n } else { 1 };
        EventLog {
            keep: sc.output.events,
            per_agent: sim.per_agent(),
            events: Vec::new(),
            last: [vec![0.0; senders], vec![0.0; senders]],
            stats: SenderStats {
                count: [vec![0; senders], vec![0; senders]],
                min_interval: [vec![f64::INFINITY; senders], vec![f64::INFINITY; senders]],
            },
        }
    }

    /// A transmission.
    pub fn event(&mut self, e: &Event) {
        let li = e.layer.index();
        let s = if self.per_agent {
            e.agent.map_or(0, |a| a.index())
        } else {
            0
        };
        self.stats.count[li][s] += 1;
        let iv = e.t - self.last[li][s];
        let m = &mut self.stats.min_interval[li][s];
        *m = m.min(iv);
        self.last[li][s] = e.t;
        if self.keep {
            self.events.push(*e);
        }
    }

    /// The events and the statistics.
    pub fn finish(self) -> (Vec<Event>, SenderStats) {
        (self.events, self.stats)
    }
}

/// Per-agent rates `max |x_i'|`, `max |z_i'|` (per-agent rules: the Theorem 2 bound per
/// agent needs them).
#[derive(Debug)]
pub struct Extremes {
    on: bool,
    max_rate: [Vec<f64>; 2],
}

impl Extremes {
    /// Extremes for the simulation's rule.
    pub fn new(sim: &Simulator) -> Self {
        let n = if sim.per_agent() { sim.layout().n } else { 0 };
        Extremes {
            on: sim.per_agent(),
            max_rate: [vec![0.0; n], vec![0.0; n]],
        }
    }

    /// After a step: the derivative at a step's start.
    #[inline]
    pub fn step(&mut self, sim: &Simulator) {
        if !self.on {
            return;
        }
        let l = sim.layout();
        let dy = sim.derivative();
        for layer in Layer::BOTH {
            let r = l.layer(layer);
            for (m, d) in self.max_rate[layer.index()].iter_mut().zip(&dy[r]) {
                *m = m.max(d.abs());
            }
        }
    }

    /// Moves the per-agent rates into `observed`.
    pub fn finish(self, observed: &mut Observed) {
        observed.max_rate = self.max_rate;
    }
}
