//! The fixed-size Euler loop (`solver.kernel = "auto"`, up to 8 agents, the layer-wide
//! dynamic rule, an affine right-hand side) and the sink it reports to.

use super::Simulator;
use crate::sim::run::Event;
use crate::trigger::{EventRule, Layer, RuleKind};

/// Where the fixed-size Euler loop reports (the shape of rapier's `EventHandler`): what the
/// general loop of [`execute`](crate::sim::execute) hands to its observers, at the same
/// points and in the same order. `execute` passes the recorder, the event log and the
/// user's observer behind it.
pub(in crate::sim) trait EulerSink {
    /// Every how many steps a row is due ([`EulerSink::step`] is called at those steps,
    /// at the last one and at a stop).
    fn record_every(&self) -> u64;
    /// A transmission, in time order.
    fn event(&mut self, sim: &Simulator, e: &Event);
    /// After a step at which a row is due, with the state in place.
    fn step(&mut self, sim: &Simulator);
    /// Now and then (at most 200 times a run), with the current time.
    fn progress(&mut self, t: f64);
}

impl Simulator<'_> {
    /// Whether the fixed-size Euler loop applies: Euler, the layer-wide dynamic rule, an
    /// affine right-hand side (an affine attack on single integrators), no hardware
    /// effects, up to 8 agents, `solver.kernel = "auto"`.
    pub(in crate::sim) fn fixed_euler_applies(&self) -> bool {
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
    /// same formulas in the same order as [`Simulator::step`], so the same numbers; it
    /// reports to `sink` where the general loop calls the observers. BENCHMARKS.md has the
    /// measurement that keeps it (the general step is about twice as slow at N = 5).
    ///
    /// Like the whole workspace on x86-64 (`.cargo/config.toml`), it is compiled for AVX2.
    /// (Measured when the workspace was built for the baseline instruction set, a copy of
    /// this loop alone compiled for AVX2 ran 10% slower: 50 ms against 45 ms at dt = 1e-5.)
    pub(in crate::sim) fn run_euler_fixed<const N: usize, S: EulerSink>(&mut self, sink: &mut S) {
        let RuleKind::Dynamic(rule) = self.rule else {
            unreachable!("checked by fixed_euler_applies")
        };
        let dt = self.dt;
        let steps = self.steps_total;
        let record_every = sink.record_every();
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
            // cannot stop the run (`within_limits` reads the clock only at multiples of
            // 1024 steps and counts to `max_steps`; Ctrl-C, which it checks at every
            // step, is checked here too). Each is computed as below; it is kept when its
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
            while kept < plain && !super::INTERRUPT.load(std::sync::atomic::Ordering::Relaxed) {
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
                        sink.event(self, e);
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
                sink.step(self);
            }
            if !ok {
                break;
            }
            to_progress -= 1;
            if to_progress == 0 {
                to_progress = progress_every;
                sink.progress(t_next);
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
