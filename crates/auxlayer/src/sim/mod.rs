//! The simulator: drives an integrator over the hybrid system, locates events, applies
//! transmissions, and stops with a diagnosis on numerical trouble.
//!
//! The pieces, apart (diffsol's split): the *equations* ([`crate::model::System`]: the
//! right-hand side with held samples, state laid out by name in
//! [`crate::model::Layout`]), the *solvers* ([`crate::integrate::Dopri5`] and forward
//! Euler), the *state* (time, state vector, held samples, senders), and a
//! [`Simulator`] whose [`Simulator::step`] advances one step and says why it stopped
//! ([`StepOutcome`]). [`execute`] owns the loop and hands every step and event to
//! observers outside it (`observe.rs`: the recorder, the event log, the extremes, the
//! progress hook); [`simulate`] wires the usual ones. The event rules are the agent
//! core's ([`auxlayer_core::rule`]), called as their concrete types: the stepping code
//! is one generic loop, monomorphised per rule kind.
//!
//! # Event rule
//! Adaptive mode: after every accepted step each condition is sampled at the nine
//! isolation nodes of the step's dense output and its first root is isolated
//! (see [`crate::integrate::RootIsolator`]: no crossing of the interpolated trajectory
//! is missed). With layer-wide rules (and per-agent rules processed `exact`ly) the event
//! time `t*` is the earliest root; a condition whose own root lies within
//! [`SIMULTANEOUS`] seconds of `t*` (relative to `1 + t*`), or whose value at `t*` is
//! within [`SIMULTANEOUS`] of zero relative to its threshold, transmits at the same
//! instant; all transmissions at one instant use the state at `t*`. The rest of the step
//! is discarded and integration restarts at `t*`. With per-agent rules processed
//! `batched`, every agent's first crossing in the step is located and the step's events
//! are applied in time order, each with the state at its own time; the other agents'
//! dynamics see the new samples from the step's end (a lag below one step), so no O(N)
//! work is discarded per event. A coupled rule (static, periodic) makes both layers
//! transmit at every event. A transmission at `t_end` is not counted (it changes
//! nothing).
//!
//! Event accuracy: a step with an event, or with a condition that comes within its
//! estimated error of zero, is accepted only when the embedded error estimate of each
//! such condition (its value on the 5th- minus the 4th-order solution) is below
//! `solver.event_rtol` times its threshold; otherwise the step is retried shorter.
//!
//! Euler mode (the paper's method): `y += dt f(t, y)`; after each step every condition
//! is checked on the post-step state and each one that holds transmits at the post-step
//! time (not after the last step, which ends at `t_end`).
//!
//! Breakpoints (attack switches, delayed deliveries, controller ticks) end a step exactly
//! and restart it with a fresh derivative; breakpoints closer than a few units in the
//! last place to the current time count as reached.

mod agent_pass;
mod execute;
mod lanes;
mod observe;
mod simulator;

pub use execute::execute;
pub use observe::{EventLog, Extremes, Observer, Recorder};
pub use simulator::{Simulator, StepOutcome, INTERRUPT};

mod run;

pub use run::{
    overflow, Columns, Event, Observed, Rows, RowsIter, Run, SenderStats, Stats, Termination,
    Trajectory, EULER_ZENO_STEPS,
};

use crate::scenario::Scenario;

// The validated solver and recording settings, defined with the scenario that builds them.
pub use crate::scenario::{AgentEvents, Method, Recording, SolverConfig};

pub use crate::trigger::SIMULTANEOUS;

/// Simulates a scenario.
pub fn simulate(sc: &Scenario) -> Run {
    simulate_with(sc, &mut ())
}

/// Simulates a scenario, reporting progress (and events) to `observer`.
pub fn simulate_with(sc: &Scenario, observer: &mut dyn Observer) -> Run {
    let start = std::time::Instant::now();
    let mut sim = Simulator::new(sc);
    let mut rec = Recorder::new(sc, &sim);
    let mut log = EventLog::new(sc, &sim);
    let mut ext = Extremes::new(&sim);
    execute(&mut sim, &mut (&mut rec, &mut log, &mut ext, observer));
    let solve_s = start.elapsed().as_secs_f64();
    let (mut stats, termination, t_final, y_final, mut observed) = sim.finish();
    stats.solve_s = solve_s;
    ext.finish(&mut observed);
    rec.finish(&mut observed);
    let (events, senders) = log.finish();
    let termination = match termination {
        Termination::Completed => overflow(&observed, &y_final).unwrap_or(termination),
        other => other,
    };
    Run {
        trajectory: rec.into_trajectory(),
        events,
        senders,
        stats,
        observed,
        termination,
        t_final,
        y_final,
    }
}
