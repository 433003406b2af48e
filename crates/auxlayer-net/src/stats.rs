//! What the network did: counters per sending layer, latency percentiles.

use crate::auth::Rejected;
use crate::error::NetError;
use serde::{Deserialize, Serialize};

/// Latency percentiles, microseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Latency {
    /// Median.
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest.
    pub max: f64,
}

impl Latency {
    /// Percentiles of `us` (sorted in place); zeros when empty.
    pub fn of(us: &mut [f64]) -> Self {
        if us.is_empty() {
            return Latency::default();
        }
        us.sort_by(|a, b| a.total_cmp(b));
        let q = |p: f64| us[((us.len() - 1) as f64 * p).round() as usize];
        Latency {
            p50: q(0.5),
            p99: q(0.99),
            max: us[us.len() - 1],
        }
    }
}

/// What happened to the messages one layer sent (`network.<layer>` in `summary.json`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LayerNet {
    /// Messages sent (the initial sample and the events; a restarted node's too),
    /// including those the fault injection then dropped.
    pub sent: u64,
    /// Messages applied by the receiver.
    pub delivered: u64,
    /// Dropped by the fault injection (`[network] loss`).
    pub lost: u64,
    /// Not applied because a newer sample was held (reordered, duplicated, late).
    pub out_of_order: u64,
    /// Dropped by the receiver's checks.
    pub rejected: Rejected,
    /// Publish to apply, microseconds of wall clock.
    pub latency_us: Latency,
    /// Bytes published.
    pub bytes: u64,
}

/// Counters a node keeps, written to its `stats.json`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct NodeStats {
    /// Node name.
    pub node: String,
    /// Messages this node published, per kind: events (with the initial sample).
    pub sent: u64,
    /// Bytes published.
    pub bytes: u64,
    /// Dropped by the fault injection before publication.
    pub lost: u64,
    /// Received messages applied.
    pub delivered: u64,
    /// Received messages ignored as older than the one held.
    pub out_of_order: u64,
    /// Received messages rejected.
    pub rejected: Rejected,
    /// Latencies of applied event messages, microseconds.
    pub latency_us: Vec<f64>,
    /// Link bundles published (physical) or relayed (attacker).
    pub links_sent: u64,
    /// Link bundles dropped by the fault injection (physical).
    pub links_lost: u64,
    /// Link bundles applied (physical).
    pub links_delivered: u64,
    /// Round trip of the link bundles through the attacker, microseconds (physical).
    pub link_rtt_us: Vec<f64>,
    /// Attacker: messages whose values it changed in flight.
    pub tampered: u64,
    /// Attacker: tries on authenticated links.
    pub tries: Tries,
    /// Wall-clock seconds from the node's start to its sessions matched.
    pub startup_s: f64,
    /// Ticks processed later than their wall-clock time by more than one tick.
    pub late_ticks: u64,
    /// How late the node's ticks ran (every tick, wall clock).
    #[serde(default)]
    pub lateness: Lateness,
    /// Times the node (re)started.
    pub starts: u64,
    /// In-layer link messages rejected by this node's checks (`--split agents`: the
    /// auxiliary links are authenticated).
    #[serde(default)]
    pub link_rejected: Rejected,
    /// In-layer link messages ignored as older than the value held (`--split agents`).
    #[serde(default)]
    pub link_out_of_order: u64,
    /// Messages that arrived before the node's start and were dropped: beyond the
    /// bounded queue of a layer node (see `runtime::Slot`).
    #[serde(default)]
    pub dropped_before_start: u64,
}

/// How late a node's ticks ran against their deadlines (wall clock), counted over
/// every tick: the figures that say whether a run kept its tick rate.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Lateness {
    /// Ticks run.
    pub ticks: u64,
    /// Ticks that started more than a tenth of a tick after their deadline.
    pub over_tenth: u64,
    /// Ticks that started more than one tick after their deadline (`late_ticks`).
    pub over_one: u64,
    /// Ticks that started more than ten ticks after their deadline.
    pub over_ten: u64,
    /// The sum of every tick's lateness, microseconds (0 for a tick on time).
    pub sum_us: f64,
    /// The largest lateness, microseconds.
    pub max_us: f64,
}

impl Lateness {
    /// Counts one tick that started `late_ns` after its deadline (0: on time), with
    /// ticks `tick_ns` apart.
    pub fn tick(&mut self, late_ns: u64, tick_ns: u64) {
        self.ticks += 1;
        let (late, tick) = (late_ns as f64, tick_ns.max(1) as f64);
        self.over_tenth += u64::from(late > 0.1 * tick);
        self.over_one += u64::from(late > tick);
        self.over_ten += u64::from(late > 10.0 * tick);
        self.sum_us += late / 1e3;
        self.max_us = self.max_us.max(late / 1e3);
    }

    /// Adds another node's (or an earlier life's) counts.
    pub fn add(&mut self, o: &Lateness) {
        self.ticks += o.ticks;
        self.over_tenth += o.over_tenth;
        self.over_one += o.over_one;
        self.over_ten += o.over_ten;
        self.sum_us += o.sum_us;
        self.max_us = self.max_us.max(o.max_us);
    }

    /// The fraction of ticks more than one tick late.
    pub fn late_fraction(&self) -> f64 {
        if self.ticks == 0 {
            0.0
        } else {
            self.over_one as f64 / self.ticks as f64
        }
    }

    /// Whether the ticks were kept: at most [`KEPT_LATE_FRACTION`] of them more than one
    /// tick late.
    pub fn kept(&self) -> bool {
        self.late_fraction() <= KEPT_LATE_FRACTION
    }
}

/// A run keeps its tick rate when at most this fraction of its ticks start more than
/// one tick late. The prediction of a networked run assumes every tick on time; beyond
/// this, the differences from it measure the machine's scheduling as much as the network.
pub const KEPT_LATE_FRACTION: f64 = 0.01;

#[cfg(test)]
mod tests {
    use super::*;

    /// A node with the wrong key rejected every message as forged and its run ended
    /// with exit 0; it is an error now, and genuine traffic beside an outsider's forged
    /// messages is not.
    #[test]
    fn a_node_that_applied_nothing_but_rejected_forged_messages_has_the_wrong_key() {
        let mut s = NodeStats {
            node: "physical".into(),
            ..NodeStats::default()
        };
        assert!(s.key_mismatch().is_none());
        s.rejected.forged = 120;
        let e = s.key_mismatch().unwrap().to_string();
        assert!(e.contains("master key") && e.contains("120 forged"), "{e}");
        s.delivered = 3;
        assert!(s.key_mismatch().is_none());
    }

    /// A node that applied nothing of the other layer and rejected nothing heard
    /// nothing of it; one message applied, or one rejected, is not that.
    #[test]
    fn a_node_that_applied_and_rejected_nothing_heard_nothing() {
        let mut s = NodeStats {
            node: "physical".into(),
            ..NodeStats::default()
        };
        assert!(s
            .heard_nothing()
            .unwrap()
            .to_string()
            .contains("no message of the other layer"));
        s.rejected.forged = 1;
        assert!(s.heard_nothing().is_none());
        s.rejected.forged = 0;
        s.delivered = 1;
        assert!(s.heard_nothing().is_none());
    }

    #[test]
    fn lateness_counts_by_threshold_and_merges() {
        let mut a = Lateness::default();
        // Ticks 1 ms apart: on time, 0.05 ms, 0.2 ms, 1.5 ms, 12 ms late.
        for late_us in [0u64, 50, 200, 1_500, 12_000] {
            a.tick(late_us * 1_000, 1_000_000);
        }
        assert_eq!(
            (a.ticks, a.over_tenth, a.over_one, a.over_ten),
            (5, 3, 2, 1)
        );
        assert_eq!(a.max_us, 12_000.0);
        assert!((a.sum_us - 13_750.0).abs() < 1e-9);
        assert!((a.late_fraction() - 0.4).abs() < 1e-12);
        assert!(!a.kept());
        let mut b = Lateness::default();
        for _ in 0..995 {
            b.tick(0, 1_000_000);
        }
        b.add(&a);
        // 2 late of 1000: above 1%? No: 0.2%.
        assert_eq!(b.ticks, 1000);
        assert!(b.kept());
        assert_eq!(Lateness::default().late_fraction(), 0.0);
    }
}

/// The attacker's tries on authenticated links.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Tries {
    /// New messages with a made-up tag.
    pub forged: u64,
    /// Captured messages with changed values.
    pub modified: u64,
    /// Captured messages sent again.
    pub replayed: u64,
}

impl Tries {
    /// All of them.
    pub fn total(&self) -> u64 {
        self.forged + self.modified + self.replayed
    }
}

impl NodeStats {
    /// When every message from the other layer failed its tag and none was applied: the
    /// nodes do not share the master key (a deployment started with two key files).
    /// Such a node has run on its initial held samples only, and its run means nothing.
    pub fn key_mismatch(&self) -> Option<NetError> {
        (self.delivered == 0 && self.rejected.forged > 0).then(|| NetError::Untrusted {
            node: self.node.clone(),
            reason: format!(
                "every message of the other layer failed its tag ({} forged, none applied): the nodes do not share the master key (give every node the same --key file)",
                self.rejected.forged
            ),
        })
    }

    /// When a node that ran the whole run (one life, no restart) applied no message of
    /// the other layer and rejected none: it heard nothing of the other layer at all
    /// (the other node never started, or joined another router or run name, or never
    /// got the start time). Such a run is the node alone on its initial held samples.
    pub fn heard_nothing(&self) -> Option<NetError> {
        let r = &self.rejected;
        let rejected = r.malformed + r.forged + r.replayed + r.stale + r.ahead;
        (self.delivered == 0 && rejected == 0 && self.out_of_order == 0).then(|| {
            NetError::Untrusted {
                node: self.node.clone(),
                reason: "no message of the other layer arrived during the whole run: it ran alone on its initial held samples (is the other node running, on the same router, with the same run name and --key?)".into(),
            }
        })
    }

    /// Adds the counters of an earlier life of the same node (a restart).
    pub fn absorb(&mut self, o: &NodeStats) {
        self.sent += o.sent;
        self.bytes += o.bytes;
        self.lost += o.lost;
        self.delivered += o.delivered;
        self.out_of_order += o.out_of_order;
        self.rejected.add(&o.rejected);
        self.latency_us.extend(&o.latency_us);
        self.links_sent += o.links_sent;
        self.links_delivered += o.links_delivered;
        self.links_lost += o.links_lost;
        self.link_rtt_us.extend(&o.link_rtt_us);
        self.tampered += o.tampered;
        self.tries.forged += o.tries.forged;
        self.tries.modified += o.tries.modified;
        self.tries.replayed += o.tries.replayed;
        self.late_ticks += o.late_ticks;
        self.lateness.add(&o.lateness);
        self.starts += o.starts;
        self.link_rejected.add(&o.link_rejected);
        self.link_out_of_order += o.link_out_of_order;
        self.dropped_before_start += o.dropped_before_start;
    }
}
