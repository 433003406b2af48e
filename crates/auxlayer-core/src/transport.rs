//! Transports: how samples travel from a sender to its receivers.
//!
//! A [`Transport`] is told what was sent and when, and is asked which samples are due by
//! a time; it never reads a clock. [`InProcess`] delivers at once (the simulator's
//! default). [`Delayed`], [`Lossy`] and [`Fdi`] are decorators around any transport:
//! a fixed delay plus seeded jitter, seeded loss, and a false-data injection that changes
//! values in flight. The networked runtime wraps its middleware in the same decorators
//! to inject faults on the wire.

use crate::rng::SplitMix64;
use crate::sample::Sample;

/// Counters of what a transport did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TransportStats {
    /// Samples handed to the transport.
    pub sent: u64,
    /// Samples handed out as due.
    pub delivered: u64,
    /// Samples dropped.
    pub lost: u64,
    /// Samples whose values were changed in flight.
    pub tampered: u64,
}

/// Carries samples from senders to receivers.
pub trait Transport {
    /// `sample` was sent at time `now`.
    fn send(&mut self, now: f64, sample: Sample);
    /// The earliest time at which a sample is due, if any is in flight.
    fn next_due(&self) -> Option<f64>;
    /// Moves every sample due at or before `t` to `out`, earliest first (ties in the
    /// order they were sent).
    fn receive_due(&mut self, t: f64, out: &mut Vec<Sample>);
    /// What the transport did so far.
    fn stats(&self) -> TransportStats;
}

/// Delivery at the send time, in the order of due times (FIFO among equal times).
#[derive(Debug, Clone, Default)]
pub struct InProcess {
    queue: std::collections::VecDeque<(f64, Sample)>,
    stats: TransportStats,
}

impl InProcess {
    /// An empty transport.
    pub fn new() -> Self {
        Self::default()
    }

    /// Queues `sample`, due at `due`.
    fn push(&mut self, due: f64, sample: Sample) {
        // Keep the queue sorted by due time; equal times stay in sending order.
        let at = self.queue.partition_point(|(d, _)| *d <= due);
        self.queue.insert(at, (due, sample));
    }
}

impl Transport for InProcess {
    fn send(&mut self, now: f64, sample: Sample) {
        self.stats.sent += 1;
        self.push(now, sample);
    }
    fn next_due(&self) -> Option<f64> {
        self.queue.front().map(|e| e.0)
    }
    fn receive_due(&mut self, t: f64, out: &mut Vec<Sample>) {
        while self.queue.front().is_some_and(|e| e.0 <= t) {
            let (_, s) = self.queue.pop_front().expect("checked");
            self.stats.delivered += 1;
            out.push(s);
        }
    }
    fn stats(&self) -> TransportStats {
        self.stats
    }
}

/// A transport delay: every sample is due `delay` (plus a seeded uniform jitter in
/// `[0, jitter]`) after it was sent.
#[derive(Debug, Clone)]
pub struct Delayed<T> {
    inner: T,
    delay: f64,
    jitter: f64,
    rng: SplitMix64,
}

impl<T: Transport> Delayed<T> {
    /// `delay` seconds (>= 0) plus uniform jitter in `[0, jitter]` drawn from `seed`.
    pub fn new(inner: T, delay: f64, jitter: f64, seed: u64) -> Self {
        Delayed {
            inner,
            delay,
            jitter,
            rng: SplitMix64::new(seed),
        }
    }
}

impl<T: Transport> Transport for Delayed<T> {
    fn send(&mut self, now: f64, sample: Sample) {
        let extra = if self.jitter > 0.0 {
            self.jitter * self.rng.next_f64()
        } else {
            0.0
        };
        self.inner.send(now + self.delay + extra, sample);
    }
    fn next_due(&self) -> Option<f64> {
        self.inner.next_due()
    }
    fn receive_due(&mut self, t: f64, out: &mut Vec<Sample>) {
        self.inner.receive_due(t, out);
    }
    fn stats(&self) -> TransportStats {
        self.inner.stats()
    }
}

/// Seeded loss: each sample is dropped with probability `p`.
#[derive(Debug, Clone)]
pub struct Lossy<T> {
    inner: T,
    p: f64,
    rng: SplitMix64,
    lost: u64,
}

impl<T: Transport> Lossy<T> {
    /// Drops each sample with probability `p` in `[0, 1]`, drawn from `seed`.
    pub fn new(inner: T, p: f64, seed: u64) -> Self {
        Lossy {
            inner,
            p,
            rng: SplitMix64::new(seed),
            lost: 0,
        }
    }
}

impl<T: Transport> Transport for Lossy<T> {
    fn send(&mut self, now: f64, sample: Sample) {
        if self.rng.next_f64() < self.p {
            self.lost += 1;
        } else {
            self.inner.send(now, sample);
        }
    }
    fn next_due(&self) -> Option<f64> {
        self.inner.next_due()
    }
    fn receive_due(&mut self, t: f64, out: &mut Vec<Sample>) {
        self.inner.receive_due(t, out);
    }
    fn stats(&self) -> TransportStats {
        let mut s = self.inner.stats();
        s.sent += self.lost;
        s.lost += self.lost;
        s
    }
}

/// A false-data injection in flight: `inject(t, sample)` may change the sample's values
/// (it returns whether it did) before the inner transport carries it.
pub struct Fdi<T, F> {
    inner: T,
    inject: F,
    tampered: u64,
}

impl<T: Transport, F: FnMut(f64, &mut Sample) -> bool> Fdi<T, F> {
    /// Wraps `inner` with the injection `inject`.
    pub fn new(inner: T, inject: F) -> Self {
        Fdi {
            inner,
            inject,
            tampered: 0,
        }
    }
}

impl<T: Transport, F: FnMut(f64, &mut Sample) -> bool> Transport for Fdi<T, F> {
    fn send(&mut self, now: f64, mut sample: Sample) {
        if (self.inject)(now, &mut sample) {
            self.tampered += 1;
        }
        self.inner.send(now, sample);
    }
    fn next_due(&self) -> Option<f64> {
        self.inner.next_due()
    }
    fn receive_due(&mut self, t: f64, out: &mut Vec<Sample>) {
        self.inner.receive_due(t, out);
    }
    fn stats(&self) -> TransportStats {
        let mut s = self.inner.stats();
        s.tampered += self.tampered;
        s
    }
}

impl<T: std::fmt::Debug, F> std::fmt::Debug for Fdi<T, F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fdi")
            .field("inner", &self.inner)
            .field("tampered", &self.tampered)
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{AgentId, Layer, Source};

    fn sample(seq: u64, v: f64) -> Sample {
        Sample {
            from: Source::Agent(AgentId::new(1)),
            layer: Layer::Physical,
            seq,
            t: 0.0,
            values: vec![v],
        }
    }

    #[test]
    fn in_process_delivers_at_once_in_order() {
        let mut tr = InProcess::new();
        tr.send(1.0, sample(1, 1.0));
        tr.send(1.0, sample(2, 2.0));
        assert_eq!(tr.next_due(), Some(1.0));
        let mut out = Vec::new();
        tr.receive_due(1.0, &mut out);
        assert_eq!(out.iter().map(|s| s.seq).collect::<Vec<_>>(), vec![1, 2]);
        assert_eq!(tr.stats().delivered, 2);
    }

    #[test]
    fn a_delay_holds_samples_back() {
        let mut tr = Delayed::new(InProcess::new(), 0.5, 0.0, 1);
        tr.send(1.0, sample(1, 1.0));
        let mut out = Vec::new();
        tr.receive_due(1.49, &mut out);
        assert!(out.is_empty());
        assert_eq!(tr.next_due(), Some(1.5));
        tr.receive_due(1.5, &mut out);
        assert_eq!(out.len(), 1);
    }

    #[test]
    fn jitter_may_reorder_but_delivery_is_by_due_time() {
        let mut tr = Delayed::new(InProcess::new(), 0.1, 1.0, 3);
        for k in 0..20 {
            tr.send(k as f64 * 0.01, sample(k, 0.0));
        }
        let mut out = Vec::new();
        let mut last = f64::NEG_INFINITY;
        while let Some(due) = tr.next_due() {
            assert!(due >= last);
            last = due;
            tr.receive_due(due, &mut out);
        }
        assert_eq!(out.len(), 20);
    }

    #[test]
    fn loss_is_seeded_and_counted() {
        let run = |seed| {
            let mut tr = Lossy::new(InProcess::new(), 0.3, seed);
            for k in 0..1000 {
                tr.send(0.0, sample(k, 0.0));
            }
            tr.stats()
        };
        let s = run(9);
        assert_eq!(s, run(9));
        assert_eq!(s.sent, 1000);
        assert!((250..350).contains(&s.lost), "lost {}", s.lost);
    }

    #[test]
    fn an_injection_changes_values_in_flight() {
        let mut tr = Fdi::new(InProcess::new(), |_t: f64, s: &mut Sample| {
            s.values[0] += 0.5;
            true
        });
        tr.send(0.0, sample(1, 1.0));
        let mut out = Vec::new();
        tr.receive_due(0.0, &mut out);
        assert_eq!(out[0].values[0], 1.5);
        assert_eq!(tr.stats().tampered, 1);
    }
}

/// Seeded reordering: with probability `p` a sample is held back and handed on right
/// after the next one (or, when no other sample follows, `hold` seconds after it was
/// sent), so that the two arrive swapped.
#[derive(Debug, Clone)]
pub struct Reorder<T> {
    inner: T,
    p: f64,
    hold: f64,
    rng: SplitMix64,
    held: Option<(f64, Sample)>,
    reordered: u64,
}

impl<T: Transport> Reorder<T> {
    /// Holds back each sample with probability `p` in `[0, 1]` (drawn from `seed`), at
    /// most `hold` seconds.
    pub fn new(inner: T, p: f64, hold: f64, seed: u64) -> Self {
        Reorder {
            inner,
            p,
            hold,
            rng: SplitMix64::new(seed),
            held: None,
            reordered: 0,
        }
    }

    /// Samples that were handed on behind a later one.
    pub fn reordered(&self) -> u64 {
        self.reordered
    }

    fn release_if_due(&mut self, t: f64) {
        if self
            .held
            .as_ref()
            .is_some_and(|(at, _)| at + self.hold <= t)
        {
            let (at, s) = self.held.take().expect("checked");
            self.inner.send(at + self.hold, s);
        }
    }
}

impl<T: Transport> Transport for Reorder<T> {
    fn send(&mut self, now: f64, sample: Sample) {
        self.release_if_due(now);
        if let Some((_, late)) = self.held.take() {
            self.inner.send(now, sample);
            self.inner.send(now, late);
            self.reordered += 1;
        } else if self.rng.next_f64() < self.p {
            self.held = Some((now, sample));
        } else {
            self.inner.send(now, sample);
        }
    }
    fn next_due(&self) -> Option<f64> {
        let held = self.held.as_ref().map(|(at, _)| at + self.hold);
        match (self.inner.next_due(), held) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }
    fn receive_due(&mut self, t: f64, out: &mut Vec<Sample>) {
        self.release_if_due(t);
        self.inner.receive_due(t, out);
    }
    fn stats(&self) -> TransportStats {
        let mut s = self.inner.stats();
        s.sent += u64::from(self.held.is_some());
        s
    }
}

/// Seeded duplication: with probability `p` a sample is handed on twice (the copy right
/// after the original). `stats().sent` counts each sample once; `delivered` counts
/// copies.
#[derive(Debug, Clone)]
pub struct Duplicate<T> {
    inner: T,
    p: f64,
    rng: SplitMix64,
    duplicated: u64,
}

impl<T: Transport> Duplicate<T> {
    /// Duplicates each sample with probability `p` in `[0, 1]`, drawn from `seed`.
    pub fn new(inner: T, p: f64, seed: u64) -> Self {
        Duplicate {
            inner,
            p,
            rng: SplitMix64::new(seed),
            duplicated: 0,
        }
    }

    /// Samples sent twice.
    pub fn duplicated(&self) -> u64 {
        self.duplicated
    }
}

impl<T: Transport> Transport for Duplicate<T> {
    fn send(&mut self, now: f64, sample: Sample) {
        if self.rng.next_f64() < self.p {
            self.duplicated += 1;
            self.inner.send(now, sample.clone());
        }
        self.inner.send(now, sample);
    }
    fn next_due(&self) -> Option<f64> {
        self.inner.next_due()
    }
    fn receive_due(&mut self, t: f64, out: &mut Vec<Sample>) {
        self.inner.receive_due(t, out);
    }
    fn stats(&self) -> TransportStats {
        let mut s = self.inner.stats();
        s.sent -= self.duplicated;
        s
    }
}

#[cfg(test)]
mod reorder_duplicate_tests {
    use super::*;
    use crate::{AgentId, Layer, Source};

    fn sample(seq: u64) -> Sample {
        Sample {
            from: Source::Agent(AgentId::new(1)),
            layer: Layer::Auxiliary,
            seq,
            t: seq as f64,
            values: vec![seq as f64],
        }
    }

    #[test]
    fn reorder_swaps_a_held_sample_with_the_next() {
        // p = 1: sample 1 is held, 2 goes first, then 1; 3 is held until `hold` passes.
        let mut tr = Reorder::new(InProcess::new(), 1.0, 0.5, 1);
        tr.send(0.0, sample(1));
        tr.send(0.1, sample(2));
        tr.send(0.2, sample(3));
        let mut out = Vec::new();
        tr.receive_due(0.2, &mut out);
        assert_eq!(out.iter().map(|s| s.seq).collect::<Vec<_>>(), vec![2, 1]);
        assert_eq!(tr.next_due(), Some(0.7));
        tr.receive_due(0.7, &mut out);
        assert_eq!(out.last().unwrap().seq, 3);
        assert_eq!(tr.reordered(), 1);
        assert_eq!(tr.stats().sent, 3);
        // p = 0 changes nothing.
        let mut tr = Reorder::new(InProcess::new(), 0.0, 0.5, 1);
        for k in 0..10 {
            tr.send(0.0, sample(k));
        }
        tr.receive_due(0.0, &mut out);
        assert_eq!(tr.reordered(), 0);
    }

    #[test]
    fn duplicates_are_seeded_and_counted() {
        let run = |seed| {
            let mut tr = Duplicate::new(InProcess::new(), 0.25, seed);
            for k in 0..1000 {
                tr.send(0.0, sample(k));
            }
            let mut out = Vec::new();
            tr.receive_due(0.0, &mut out);
            (tr.duplicated(), tr.stats(), out.len() as u64)
        };
        let (dups, stats, delivered) = run(5);
        assert_eq!(run(5).0, dups);
        assert!((200..300).contains(&dups), "duplicated {dups}");
        assert_eq!(stats.sent, 1000);
        assert_eq!(delivered, 1000 + dups);
    }
}
