//! One adaptive step (Dormand-Prince 5(4)): the conditions sampled along it, their first
//! roots, and the event accuracy on the true solution.

use super::{Simulator, StepOutcome};
use crate::integrate::{next_step, Dopri5, RootIsolator, DEGREE, ERROR_ORDER};
use crate::sim::run::Termination;
use crate::trigger::{Check, EventRule, SIMULTANEOUS};

impl Simulator<'_> {
    pub(super) fn adaptive_step<const N: usize, R: EventRule>(&mut self, rule: &R) -> StepOutcome {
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
    pub(super) fn conditions_4th_order<const N: usize, R: EventRule>(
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
}
