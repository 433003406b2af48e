//! One step of forward Euler, the paper's method, with its conditions on the post-step state.

use super::{Simulator, StepOutcome};
use crate::sim::lanes::{euler_update_in_order, euler_update_lanes};
use crate::trigger::{EventRule, Layer};

impl Simulator<'_> {
    #[inline(always)]
    pub(super) fn euler_step<const N: usize, R: EventRule>(&mut self, rule: &R) -> StepOutcome {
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
            let agents = crate::sim::agent_pass::Agents {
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
            let s = crate::sim::agent_pass::euler_agents(rule, t_next, h, agents, &mut firing);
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
}
