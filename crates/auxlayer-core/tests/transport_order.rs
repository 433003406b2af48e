//! Delivery order of the transports under jitter: a sample is handed out exactly when it
//! is due, whatever was sent before it.

use auxlayer_core::{
    AgentId, Delayed, InProcess, Layer, Sample, Source, Transport, TransportStats,
};
use std::cell::RefCell;
use std::rc::Rc;

/// A transparent transport that records the due time its sender asked for, per sample
/// (sequence number), and passes everything on to `inner`.
struct Recording<T> {
    inner: T,
    due: Rc<RefCell<Vec<(u64, f64)>>>,
}

impl<T: Transport> Transport for Recording<T> {
    fn send(&mut self, now: f64, sample: Sample) {
        self.due.borrow_mut().push((sample.seq, now));
        self.inner.send(now, sample);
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

fn sample(seq: u64, t: f64) -> Sample {
    Sample {
        from: Source::Agent(AgentId::new(1)),
        layer: Layer::Physical,
        seq,
        t,
        values: vec![seq as f64],
    }
}

/// The sequence numbers of `due` with `lo < due <= hi`, by due time (ties in sending
/// order: `due` is in sending order and the sort is stable).
fn due_in(due: &[(u64, f64)], lo: f64, hi: f64) -> Vec<u64> {
    let mut v: Vec<(u64, f64)> = due
        .iter()
        .copied()
        .filter(|&(_, d)| d > lo && d <= hi)
        .collect();
    v.sort_by(|a, b| a.1.total_cmp(&b.1));
    v.into_iter().map(|(s, _)| s).collect()
}

/// Catches a transport queue kept in sending order instead of due-time order (a FIFO): with
/// jitter, a long-delayed sample would hold back every later one that is already due.
/// Sends 300 samples 0.01 s apart with delay 0.05 and jitter 0.5 (seeded), polling at
/// every send and then at a fine grid: each `receive_due(t)` must return exactly the
/// samples due in `(previous t, t]`, earliest first, and `next_due()` must be the
/// earliest due time in flight.
#[test]
fn jittered_samples_are_handed_out_exactly_when_due() {
    let (delay, jitter) = (0.05, 0.5);
    let due = Rc::new(RefCell::new(Vec::new()));
    let mut tr = Delayed::new(
        Recording {
            inner: InProcess::new(),
            due: due.clone(),
        },
        delay,
        jitter,
        11,
    );
    let mut sent_at = Vec::new();
    let mut last_poll = f64::NEG_INFINITY;
    let mut delivered = 0usize;
    let check = |tr: &mut Delayed<Recording<InProcess>>, t: f64, last_poll: &mut f64| {
        let mut out = Vec::new();
        tr.receive_due(t, &mut out);
        let got: Vec<u64> = out.iter().map(|s| s.seq).collect();
        let want = due_in(&due.borrow(), *last_poll, t);
        assert_eq!(got, want, "receive_due({t}) after receive_due({last_poll})");
        let in_flight = due
            .borrow()
            .iter()
            .filter(|&&(_, d)| d > t)
            .map(|&(_, d)| d)
            .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.min(d))));
        assert_eq!(
            tr.next_due(),
            in_flight,
            "next_due() after receive_due({t})"
        );
        *last_poll = t;
        got.len()
    };
    for k in 0..300u64 {
        let now = k as f64 * 0.01;
        tr.send(now, sample(k, now));
        sent_at.push(now);
        delivered += check(&mut tr, now, &mut last_poll);
    }
    let end = 3.0 + delay + jitter + 0.1;
    let mut t = 2.99;
    while t < end {
        t += 0.003;
        delivered += check(&mut tr, t, &mut last_poll);
    }
    assert_eq!(delivered, 300);
    assert_eq!(tr.next_due(), None);
    // The due times are the send times plus the delay and a jitter in [0, jitter] ...
    let due = due.borrow();
    for &(seq, d) in due.iter() {
        let s = sent_at[seq as usize];
        assert!(
            d >= s + delay && d <= s + delay + jitter,
            "sample {seq} sent at {s} due at {d}"
        );
    }
    // ... and they do reorder the samples (or this test would not test the order).
    let inversions = due.windows(2).filter(|w| w[1].1 < w[0].1).count();
    assert!(inversions > 50, "only {inversions} reordered pairs");
}

/// The same for `InProcess` alone, with due times given out of order: each
/// `receive_due(t)` returns exactly the samples due by `t` not handed out before,
/// earliest first (equal due times in sending order).
#[test]
fn in_process_hands_out_by_due_time_not_sending_order() {
    let dues = [5.0, 1.0, 3.0, 1.0, 4.5, 2.0, 3.0, 0.5];
    let mut tr = InProcess::new();
    for (k, &d) in dues.iter().enumerate() {
        tr.send(d, sample(k as u64, 0.0));
    }
    let table: Vec<(u64, f64)> = dues
        .iter()
        .enumerate()
        .map(|(k, &d)| (k as u64, d))
        .collect();
    let mut last = f64::NEG_INFINITY;
    for t in [0.0, 0.5, 1.5, 2.0, 3.0, 4.0, 6.0] {
        let mut out = Vec::new();
        tr.receive_due(t, &mut out);
        let got: Vec<u64> = out.iter().map(|s| s.seq).collect();
        assert_eq!(got, due_in(&table, last, t), "receive_due({t})");
        last = t;
    }
    assert_eq!(tr.stats().delivered, dues.len() as u64);
}
