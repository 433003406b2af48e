//! After an accepted adaptive step: the transmissions (at the earliest root, or batched
//! per agent) and the restart.

use super::{Simulator, StepOutcome};
use crate::integrate::DEGREE;
use crate::trigger::{Check, EventRule, Layer, SIMULTANEOUS};

impl Simulator<'_> {
    /// After an accepted step: transmissions and the new state.
    pub(super) fn advance<const N: usize, R: EventRule>(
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
    pub(super) fn restart<const N: usize, R: EventRule>(&mut self, rule: &R) {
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
