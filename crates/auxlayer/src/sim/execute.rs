//! [`execute`]: the loop that runs a [`Simulator`] to the end and hands every step and
//! event to the observers.

use super::observe::{EventLog, Extremes, Observer, Recorder};
use super::run::Event;
use super::simulator::{EulerSink, Simulator, StepOutcome};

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
        let mut sink = Observers {
            rec,
            log,
            user: &mut **user,
        };
        match sim.layout().n {
            1 => sim.run_euler_fixed::<1, _>(&mut sink),
            2 => sim.run_euler_fixed::<2, _>(&mut sink),
            3 => sim.run_euler_fixed::<3, _>(&mut sink),
            4 => sim.run_euler_fixed::<4, _>(&mut sink),
            5 => sim.run_euler_fixed::<5, _>(&mut sink),
            6 => sim.run_euler_fixed::<6, _>(&mut sink),
            7 => sim.run_euler_fixed::<7, _>(&mut sink),
            _ => sim.run_euler_fixed::<8, _>(&mut sink),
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

/// The observers of [`execute`] as the fixed-size Euler loop reports to them: the calls
/// the general loop makes, in its order.
struct Observers<'o> {
    rec: &'o mut Recorder,
    log: &'o mut EventLog,
    user: &'o mut dyn Observer,
}

impl EulerSink for Observers<'_> {
    fn record_every(&self) -> u64 {
        self.rec.record_every()
    }

    fn event(&mut self, sim: &Simulator, e: &Event) {
        self.rec.event(sim, e);
        self.log.event(e);
        self.user.event(e);
    }

    fn step(&mut self, sim: &Simulator) {
        self.rec.step(sim);
    }

    fn progress(&mut self, t: f64) {
        self.user.progress(t);
    }
}
