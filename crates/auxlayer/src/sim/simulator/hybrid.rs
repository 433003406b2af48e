//! The hybrid part of a step: breakpoints (attack switches, deliveries, controller
//! ticks), the guards, the conditions and the transmissions that change the held samples.

use super::Simulator;
use crate::linalg::norm2;
use crate::rng::SplitMix64;
use crate::sim::lanes::LANES;
use crate::sim::run::{Event, Termination, EULER_ZENO_STEPS};
use crate::trigger::{AgentId, EventRule, Layer};
use auxlayer_core::{Sample, Source};

impl Simulator<'_> {
    /// The next time at which the right-hand side changes for a reason other than an
    /// event: an attack discontinuity, a message delivery or a controller cycle.
    pub(super) fn next_breakpoint(&self) -> Option<f64> {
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
    pub(super) fn process_breakpoints(&mut self, t: f64) {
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
    pub(super) fn healthy(&mut self, t: f64, y: &[f64]) -> bool {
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
    pub(super) fn observe_internal(&mut self, y: &[f64]) {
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
    pub(super) fn observe_derivative(&mut self, dy: &[f64]) {
        let l = self.layout;
        self.max_d2[0] = self.max_d2[0].max(norm2(&dy[l.x()]));
        self.max_d2[1] = self.max_d2[1].max(norm2(&dy[l.z()]));
    }

    #[inline]
    pub(super) fn observe_input(&mut self, h: f64) {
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
    pub(super) fn transmit(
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
    pub(super) fn at_end(&self, t: f64) -> bool {
        t >= self.t_end - 1e-12 * (1.0 + self.t_end)
    }
}
