//! Attacks given per directed link whose value may depend on the past: `replay`, `dos`,
//! `byzantine` and `ramp`.
//!
//! Each is defined by what the receiver `i` gets on the link from `j`: `r_ij(t)`. Under
//! a protocol that reads each link it is used as it is; under the aggregated model (the
//! auxiliary layer, and `none`) the attack enters as `d_i = sum_j a_ij (r_ij(t) - x_j(t))`
//! over the attacked links into `i`:
//! - `ramp`: `r_ij = v_j + min(slope t, cap)` (`max` for a negative slope);
//! - `byzantine`: `r_ij = value_ij + slope_ij t` on every link out of a compromised agent;
//! - `dos`: during a window `[t_s, t_e)` the receiver holds what the link carried at
//!   `t_s`, so `r_ij = v_j(t_s)`, outside the windows `r_ij = v_j`;
//! - `replay`: from `start` on, `r_ij = v_j(t')` with `t'` the replayed time in
//!   `[record_from, record_to)`, looping.
//!
//! `v_j` is what `j` sends: its state `x_j`, or its last broadcast under an
//! event-triggered protocol. The values of the past come from a [`Memory`] the simulator
//! feeds after each accepted step ([`Attack::observe`] with a [`Step`]): `dos` keeps the
//! senders' values at the current window's start, `replay` a tape of the senders' dense
//! output over the recorded window (one segment per accepted step).

use super::Attack;

/// Largest replay tape, bytes (refused at validation above it).
pub const MAX_TAPE_BYTES: f64 = 256.0 * 1024.0 * 1024.0;

/// Bytes one sender takes per recorded step on a replay tape.
pub const TAPE_BYTES_PER_STEP: f64 = 40.0;

/// Evaluates dense-output coefficients at `theta` (the form of
/// [`crate::integrate::Dopri5::coefficients`]; `[v, w - v, 0, 0, 0]` is the straight
/// line from `v` to `w`).
fn eval(c: &[f64; 5], theta: f64) -> f64 {
    let t1 = 1.0 - theta;
    c[0] + theta * (c[1] + t1 * (c[2] + theta * (c[3] + t1 * c[4])))
}

/// An accepted step of the senders' values, as the simulator hands it to an attack that
/// remembers: it covers `[t_start, t_end]`, and component `j`'s value at `t` is its
/// coefficients `coeff(j)` evaluated at `theta = (t - t_old) / h_old` (`h_old = 0`:
/// constant).
pub struct Step<'a> {
    /// Start of the step.
    pub t_start: f64,
    /// End of the step (an adaptive step cut at an event ends before `t_old + h_old`).
    pub t_end: f64,
    /// Origin of the coefficients.
    pub t_old: f64,
    /// Length the coefficients are scaled to.
    pub h_old: f64,
    /// The coefficients of sender `j` (an agent, 0-based).
    pub coeff: &'a dyn Fn(usize) -> [f64; 5],
}

impl Step<'_> {
    fn theta(&self, t: f64) -> f64 {
        if self.h_old > 0.0 {
            ((t - self.t_old) / self.h_old).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }
}

/// What an attack that depends on the past remembers during one run, and where the run
/// is: `since` is the end of the last accepted step, the start of the one being taken.
///
/// Steps end on every switch (a breakpoint), so all of a step's evaluations lie in the
/// piece of the attack that holds `since`: at `t >= since` the attack is evaluated in
/// that piece (a stage at the step's end sees the piece's left limit, a step that starts
/// on a switch sees the new piece), at `t < since` (a recorded time of the past) in the
/// piece that holds `t`. A switch within 16 units in the last place after `since` counts
/// as passed, as the simulators count such a breakpoint as reached.
#[derive(Debug, Clone, PartialEq)]
pub struct Memory {
    /// Start of the step being taken.
    pub since: f64,
    /// What the attack keeps.
    pub recall: Recall,
}

impl Memory {
    fn new(recall: Recall) -> Self {
        Memory { since: 0.0, recall }
    }

    /// The time whose piece an evaluation at `t` is in.
    fn piece(&self, t: f64) -> f64 {
        t.min(self.since + 16.0 * f64::EPSILON * self.since.abs().max(1.0))
    }
}

/// What each kind that remembers keeps.
#[derive(Debug, Clone, PartialEq)]
pub enum Recall {
    /// `dos`: the windows whose start values are held (ascending), and the senders'
    /// values then (kept for every window, so that the attack can be evaluated again at
    /// any past time, as the recorder does at the end).
    Hold {
        /// Indices of the windows captured.
        windows: Vec<usize>,
        /// Per captured window, one value per sender.
        values: Vec<f64>,
    },
    /// `replay`: segments `(t_start, t_old, h_old)` of the recorded window, and their
    /// coefficients, `senders` per segment.
    Tape {
        /// Per segment: start, coefficient origin and length.
        segments: Vec<[f64; 3]>,
        /// Per segment and sender, the dense-output coefficients.
        coeffs: Vec<[f64; 5]>,
    },
}

/// The distinct senders of `links` and, per link, the index of its sender among them.
fn senders_of(links: &[(usize, usize)]) -> (Vec<usize>, Vec<usize>) {
    let mut senders: Vec<usize> = links.iter().map(|l| l.0).collect();
    senders.sort_unstable();
    senders.dedup();
    let of = links
        .iter()
        .map(|l| senders.binary_search(&l.0).expect("a sender of the list"))
        .collect();
    (senders, of)
}

/// The first entry of the sorted `times` strictly after `t`.
fn next_after(times: &[f64], t: f64) -> Option<f64> {
    times.get(times.partition_point(|&b| b <= t)).copied()
}

/// `r_ij = v_j + min(slope t, cap)` on the given links (`max` for a negative slope).
#[derive(Debug, Clone)]
pub struct Ramp {
    /// The attacked links `(from, to)`, 0-based.
    pub links: Vec<(usize, usize)>,
    /// Slope, state units per second (nonzero).
    pub slope: f64,
    /// Cap, with the sign of the slope.
    pub cap: f64,
}

impl Ramp {
    /// The injection at `t`.
    pub fn value(&self, t: f64) -> f64 {
        if self.slope > 0.0 {
            (self.slope * t).min(self.cap)
        } else {
            (self.slope * t).max(self.cap)
        }
    }
}

impl Attack for Ramp {
    fn apply(&self, t: f64, _x: &[f64], d: &mut [f64]) {
        d.fill(0.0);
        let v = self.value(t);
        for &(_, i) in &self.links {
            d[i] += v;
        }
    }
    /// The time the ramp reaches its cap: a kink, given as a breakpoint so that a step
    /// ends on it.
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        let at = self.cap / self.slope;
        (at > t).then_some(at)
    }
    fn name(&self) -> &'static str {
        "ramp"
    }
    fn link_ends(&self) -> Option<Vec<(usize, usize)>> {
        Some(self.links.clone())
    }
    fn received(&self, t: f64, _k: usize, sent: f64, _memory: Option<&Memory>) -> f64 {
        sent + self.value(t)
    }
    fn link_active(&self, t: f64, _k: usize) -> bool {
        self.value(t) != 0.0
    }
}

/// Compromised agents that send `value + slope t` on each of their links.
#[derive(Debug, Clone)]
pub struct Byzantine {
    /// The compromised agents, 0-based, ascending.
    pub agents: Vec<usize>,
    /// Every link out of a compromised agent `(from, to)`, 0-based.
    pub links: Vec<(usize, usize)>,
    /// Per link, the value sent at `t = 0`.
    pub value: Vec<f64>,
    /// Per link, its slope, per second.
    pub slope: Vec<f64>,
}

impl Attack for Byzantine {
    fn apply(&self, t: f64, x: &[f64], d: &mut [f64]) {
        d.fill(0.0);
        for (k, &(j, i)) in self.links.iter().enumerate() {
            d[i] += self.value[k] + self.slope[k] * t - x[j];
        }
    }
    fn name(&self) -> &'static str {
        "byzantine"
    }
    fn link_ends(&self) -> Option<Vec<(usize, usize)>> {
        Some(self.links.clone())
    }
    fn received(&self, t: f64, k: usize, _sent: f64, _memory: Option<&Memory>) -> f64 {
        self.value[k] + self.slope[k] * t
    }
    fn link_active(&self, _t: f64, _k: usize) -> bool {
        true
    }
    fn compromised(&self) -> &[usize] {
        &self.agents
    }
}

/// Denial of service: the links deliver nothing during the windows, and each receiver
/// holds what the link carried at the window's start.
#[derive(Debug, Clone)]
pub struct Dos {
    /// The attacked links `(from, to)`, 0-based.
    pub links: Vec<(usize, usize)>,
    /// The windows `[start, end)`, ascending and disjoint.
    pub windows: Vec<(f64, f64)>,
    senders: Vec<usize>,
    sender_of: Vec<usize>,
    /// Every window's start and end, ascending.
    breaks: Vec<f64>,
}

impl Dos {
    /// The attack on `links` over `windows` (ascending, disjoint, each non-empty).
    pub fn new(links: Vec<(usize, usize)>, windows: Vec<(f64, f64)>) -> Self {
        let (senders, sender_of) = senders_of(&links);
        let mut breaks: Vec<f64> = windows.iter().flat_map(|w| [w.0, w.1]).collect();
        breaks.dedup();
        Dos {
            links,
            windows,
            senders,
            sender_of,
            breaks,
        }
    }

    /// The window holding `t`, if any.
    pub fn window(&self, t: f64) -> Option<usize> {
        let k = self.windows.partition_point(|w| w.0 <= t).checked_sub(1)?;
        (t < self.windows[k].1).then_some(k)
    }

    /// The held value of sender `s` at `t`, when `t` is in a window already captured.
    fn held(&self, t: f64, s: usize, memory: Option<&Memory>) -> Option<f64> {
        let m = memory?;
        let Recall::Hold { windows, values } = &m.recall else {
            return None;
        };
        let k = self.window(m.piece(t))?;
        let c = windows.binary_search(&k).ok()?;
        Some(values[c * self.senders.len() + s])
    }
}

impl Attack for Dos {
    /// Without the run's memory nothing is held yet: `d = 0`.
    fn apply(&self, _t: f64, _x: &[f64], d: &mut [f64]) {
        d.fill(0.0);
    }
    fn apply_remembered(&self, t: f64, x: &[f64], memory: &Memory, d: &mut [f64]) {
        d.fill(0.0);
        for (k, &(j, i)) in self.links.iter().enumerate() {
            if let Some(v) = self.held(t, self.sender_of[k], Some(memory)) {
                d[i] += v - x[j];
            }
        }
    }
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        next_after(&self.breaks, t)
    }
    fn name(&self) -> &'static str {
        "dos"
    }
    fn link_ends(&self) -> Option<Vec<(usize, usize)>> {
        Some(self.links.clone())
    }
    fn received(&self, t: f64, k: usize, sent: f64, memory: Option<&Memory>) -> f64 {
        self.held(t, self.sender_of[k], memory).unwrap_or(sent)
    }
    fn link_active(&self, t: f64, _k: usize) -> bool {
        self.window(t).is_some()
    }
    fn delivers(&self, t: f64, _k: usize) -> bool {
        self.window(t).is_none()
    }
    fn memory(&self) -> Option<Memory> {
        Some(Memory::new(Recall::Hold {
            windows: Vec::new(),
            values: Vec::new(),
        }))
    }
    /// Captures the senders' values at the start of the window the step ends in (a
    /// window's start is a breakpoint, so a step ends there).
    fn observe(&self, memory: &mut Memory, step: &Step) {
        memory.since = step.t_end;
        let Recall::Hold { windows, values } = &mut memory.recall else {
            return;
        };
        let Some(k) = self.window(step.t_end) else {
            return;
        };
        if windows.last() == Some(&k) {
            return;
        }
        let theta = step.theta(self.windows[k].0.max(step.t_start));
        values.extend(self.senders.iter().map(|&j| eval(&(step.coeff)(j), theta)));
        windows.push(k);
    }
}

/// Replay: from `start` on, the links carry what they carried during
/// `[record_from, record_to)`, in a loop.
#[derive(Debug, Clone)]
pub struct Replay {
    /// The attacked links `(from, to)`, 0-based.
    pub links: Vec<(usize, usize)>,
    /// Start of the recorded window, seconds.
    pub record_from: f64,
    /// End of the recorded window, seconds (`record_from < record_to <= start`).
    pub record_to: f64,
    /// When the replay starts, seconds.
    pub start: f64,
    senders: Vec<usize>,
    sender_of: Vec<usize>,
    /// The loop's restarts `start + k (record_to - record_from)` up to the horizon.
    wraps: Vec<f64>,
    /// `record_from`, `record_to` and the restarts, ascending.
    breaks: Vec<f64>,
}

impl Replay {
    /// The attack on `links`, replaying `[record_from, record_to)` from `start` on, up to
    /// `t_end`.
    pub fn new(
        links: Vec<(usize, usize)>,
        record_from: f64,
        record_to: f64,
        start: f64,
        t_end: f64,
    ) -> Self {
        let (senders, sender_of) = senders_of(&links);
        let len = record_to - record_from;
        let mut wraps = Vec::new();
        let mut k = 0u64;
        loop {
            let w = start + k as f64 * len;
            if w > t_end && k > 0 {
                break;
            }
            wraps.push(w);
            k += 1;
        }
        let mut breaks = vec![record_from, record_to];
        breaks.extend(&wraps);
        breaks.sort_by(f64::total_cmp);
        breaks.dedup();
        Replay {
            links,
            record_from,
            record_to,
            start,
            senders,
            sender_of,
            wraps,
            breaks,
        }
    }

    /// The number of distinct senders the tape records.
    pub fn senders(&self) -> usize {
        self.senders.len()
    }

    /// The replayed time `t'` at `t` (`None` before `start`).
    pub fn replayed(&self, t: f64) -> Option<f64> {
        self.replayed_in(t, t)
    }

    /// The replayed time at `t` in the loop that holds `piece`.
    fn replayed_in(&self, t: f64, piece: f64) -> Option<f64> {
        let k = self.wraps.partition_point(|&w| w <= piece).checked_sub(1)?;
        let tp = self.record_from + (t - self.wraps[k]);
        Some(tp.min(self.record_to))
    }

    /// Sender `s`'s recorded value at `tp`.
    fn tape(&self, tp: f64, s: usize, memory: Option<&Memory>) -> Option<f64> {
        let Some(Recall::Tape { segments, coeffs }) = memory.map(|m| &m.recall) else {
            return None;
        };
        let k = segments.partition_point(|g| g[0] <= tp).checked_sub(1)?;
        let [_, t_old, h_old] = segments[k];
        let theta = if h_old > 0.0 {
            ((tp - t_old) / h_old).clamp(0.0, 1.0)
        } else {
            0.0
        };
        Some(eval(&coeffs[k * self.senders.len() + s], theta))
    }

    fn replayed_value(&self, t: f64, s: usize, memory: Option<&Memory>) -> Option<f64> {
        let tp = self.replayed_in(t, memory?.piece(t))?;
        self.tape(tp, s, memory)
    }
}

impl Attack for Replay {
    /// Without the run's memory nothing is recorded: `d = 0`.
    fn apply(&self, _t: f64, _x: &[f64], d: &mut [f64]) {
        d.fill(0.0);
    }
    fn apply_remembered(&self, t: f64, x: &[f64], memory: &Memory, d: &mut [f64]) {
        d.fill(0.0);
        let Some(tp) = self.replayed_in(t, memory.piece(t)) else {
            return;
        };
        for (k, &(j, i)) in self.links.iter().enumerate() {
            if let Some(v) = self.tape(tp, self.sender_of[k], Some(memory)) {
                d[i] += v - x[j];
            }
        }
    }
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        next_after(&self.breaks, t)
    }
    fn name(&self) -> &'static str {
        "replay"
    }
    fn link_ends(&self) -> Option<Vec<(usize, usize)>> {
        Some(self.links.clone())
    }
    fn received(&self, t: f64, k: usize, sent: f64, memory: Option<&Memory>) -> f64 {
        self.replayed_value(t, self.sender_of[k], memory)
            .unwrap_or(sent)
    }
    fn link_active(&self, t: f64, _k: usize) -> bool {
        t >= self.start
    }
    fn recorded_window(&self) -> Option<(f64, f64)> {
        Some((self.record_from, self.record_to))
    }
    fn replayed_time(&self, t: f64) -> Option<f64> {
        self.replayed(t)
    }
    fn memory(&self) -> Option<Memory> {
        Some(Memory::new(Recall::Tape {
            segments: Vec::new(),
            coeffs: Vec::new(),
        }))
    }
    /// Appends the step to the tape when it overlaps the recorded window (whose ends are
    /// breakpoints, so the segments tile it exactly).
    fn observe(&self, memory: &mut Memory, step: &Step) {
        memory.since = step.t_end;
        let Recall::Tape { segments, coeffs } = &mut memory.recall else {
            return;
        };
        if step.t_end <= step.t_start
            || step.t_end <= self.record_from
            || step.t_start >= self.record_to
        {
            return;
        }
        segments.push([step.t_start, step.t_old, step.h_old]);
        coeffs.extend(self.senders.iter().map(|&j| (step.coeff)(j)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(v: f64, w: f64) -> [f64; 5] {
        [v, w - v, 0.0, 0.0, 0.0]
    }

    #[test]
    fn a_ramp_grows_then_stays_at_its_cap() {
        let r = Ramp {
            links: vec![(0, 1), (2, 1)],
            slope: 0.5,
            cap: 2.0,
        };
        let mut d = [0.0; 3];
        r.apply(1.0, &[0.0; 3], &mut d);
        assert_eq!(d, [0.0, 1.0, 0.0]);
        r.apply(10.0, &[0.0; 3], &mut d);
        assert_eq!(d, [0.0, 4.0, 0.0]);
        assert_eq!(r.next_breakpoint(1.0), Some(4.0));
        assert_eq!(r.next_breakpoint(4.0), None);
        let down = Ramp {
            links: vec![(0, 1)],
            slope: -1.0,
            cap: -3.0,
        };
        assert_eq!(down.value(2.0), -2.0);
        assert_eq!(down.value(5.0), -3.0);
    }

    #[test]
    fn dos_holds_the_value_at_the_window_start() {
        let dos = Dos::new(vec![(0, 1)], vec![(1.0, 2.0), (3.0, 4.0)]);
        let mut m = dos.memory().unwrap();
        assert_eq!(dos.next_breakpoint(0.0), Some(1.0));
        assert_eq!(dos.next_breakpoint(1.0), Some(2.0));
        assert_eq!(dos.next_breakpoint(4.0), None);
        // Before the capture the link still delivers.
        assert_eq!(dos.received(1.0, 0, 7.0, Some(&m)), 7.0);
        let c = |_: usize| line(5.0, 6.0);
        let step = Step {
            t_start: 0.5,
            t_end: 1.0,
            t_old: 0.5,
            h_old: 0.5,
            coeff: &c,
        };
        dos.observe(&mut m, &step);
        assert_eq!(dos.received(1.5, 0, 7.0, Some(&m)), 6.0);
        // The step from 1 ends on the window's end: its last stage sees the held value.
        assert_eq!(dos.received(2.0, 0, 7.0, Some(&m)), 6.0);
        let mut d = [0.0; 2];
        dos.apply_remembered(1.5, &[9.0, 0.0], &m, &mut d);
        assert_eq!(d, [0.0, 6.0 - 9.0]);
        for (a, b) in [(1.0, 2.0), (2.0, 3.0)] {
            let c = move |_: usize| line(a, b);
            let step = Step {
                t_start: a,
                t_end: b,
                t_old: a,
                h_old: b - a,
                coeff: &c,
            };
            dos.observe(&mut m, &step);
            if a == 1.0 {
                // The step from 2 starts outside the window: the link delivers.
                assert_eq!(dos.received(2.0, 0, 7.0, Some(&m)), 7.0);
            }
        }
        // The second window holds its own start value; the first is kept for the past.
        assert_eq!(dos.received(3.5, 0, 7.0, Some(&m)), 3.0);
        assert_eq!(dos.received(1.5, 0, 7.0, Some(&m)), 6.0);
    }

    #[test]
    fn replay_loops_over_the_recorded_window() {
        let rp = Replay::new(vec![(0, 1)], 1.0, 2.0, 3.0, 10.0);
        assert_eq!(rp.replayed(2.9), None);
        assert_eq!(rp.replayed(3.0), Some(1.0));
        assert_eq!(rp.replayed(4.25), Some(1.25));
        assert_eq!(rp.next_breakpoint(0.0), Some(1.0));
        assert_eq!(rp.next_breakpoint(2.0), Some(3.0));
        assert_eq!(rp.next_breakpoint(3.0), Some(4.0));
        let mut m = rp.memory().unwrap();
        for (a, b) in [
            (0.0, 1.0),
            (1.0, 1.5),
            (1.5, 2.0),
            (2.0, 3.0),
            (3.0, 4.0),
            (4.0, 5.0),
        ] {
            // The sender's value is 10 t, given as straight lines.
            let c = move |_: usize| line(10.0 * a, 10.0 * b);
            let step = Step {
                t_start: a,
                t_end: b,
                t_old: a,
                h_old: b - a,
                coeff: &c,
            };
            rp.observe(&mut m, &step);
        }
        let Recall::Tape { segments, .. } = &m.recall else {
            panic!("a tape")
        };
        assert_eq!(segments.len(), 2);
        assert_eq!(rp.received(2.5, 0, -1.0, Some(&m)), -1.0);
        assert!((rp.received(4.25, 0, -1.0, Some(&m)) - 12.5).abs() < 1e-12);
        assert!((rp.received(5.75, 0, -1.0, Some(&m)) - 17.5).abs() < 1e-12);
    }

    #[test]
    fn byzantine_sends_its_values_whatever_it_holds() {
        let b = Byzantine {
            agents: vec![1],
            links: vec![(1, 0), (1, 2)],
            value: vec![25.0, -25.0],
            slope: vec![0.0, 0.1],
        };
        let mut d = [0.0; 3];
        b.apply(10.0, &[0.0, 4.0, 0.0], &mut d);
        assert_eq!(d, [21.0, 0.0, -25.0 + 1.0 - 4.0]);
        assert_eq!(b.received(10.0, 1, 4.0, None), -24.0);
        assert_eq!(b.compromised(), &[1]);
    }
}
