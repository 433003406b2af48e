//! The receiving side of a layer node and the sending side's fault injection.

use super::session::*;
use crate::auth::{Receiver, Rejection};
use crate::config::NetworkConfig;
use crate::node::{Ignored, LayerNode};
use crate::stats::NodeStats;
use crate::wire::{now_ns, Envelope, Kind};
use auxlayer_core::transport::{Duplicate, Reorder};
use auxlayer_core::{Delayed, InProcess, Lossy};
use std::sync::Arc;

/// What a subscription of a node carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Src {
    /// Event messages (samples of the other layer).
    Event,
    /// Link bundles (through the attacker).
    Links,
}

/// The receiving side of a layer node: the node's state and the checks of every sender
/// into it. The subscribers' callbacks apply each message to it as it arrives, on the
/// zenoh thread that read it off the socket (no hand-over to another thread: that
/// wake-up was a large part of the latency); the tick loop locks it for its ticks.
pub struct Inbox {
    /// The node.
    pub node: LayerNode,
    /// One receiver (key, replay window, staleness) per sender of the other layer: the
    /// layer's, or each agent's with a per-agent rule.
    pub receivers: Vec<Receiver>,
    /// The link bundles' (unauthenticated) receiver.
    pub link_receiver: Receiver,
    /// The run's clock.
    pub clock: Clock,
    /// A message is applied at its arrival time, at most at this run time (the tick due
    /// next, before which the node does not move on).
    pub limit: f64,
    /// The receiving counters (delivered, rejected, out of order, latencies).
    pub stats: NodeStats,
}

impl Inbox {
    /// A node's inbox with its senders' receivers.
    pub fn new(node: LayerNode, receivers: Vec<Receiver>, max_age: f64, clock: Clock) -> Self {
        Inbox {
            limit: node.t,
            node,
            receivers,
            link_receiver: Receiver::new(None, max_age),
            clock,
            stats: NodeStats::default(),
        }
    }

    /// Checks and applies a message that arrived at wall time `arr` (ns): its tag,
    /// staleness, replay window and sequence number; then the node is integrated to the
    /// arrival time and takes the sample (counted in `stats`, with its latency, publish
    /// to apply).
    pub fn handle(&mut self, arr: u64, src: Src, bytes: &[u8]) {
        let node = &mut self.node;
        let stats = &mut self.stats;
        let layer = node.layer;
        let per_agent = node.per_agent();
        let t_arr = self.clock.t(arr).clamp(node.t, self.limit.max(node.t));
        match src {
            Src::Event => match Envelope::decode(bytes)
                .ok()
                .and_then(|e| {
                    // The sender's receiver: the layer's, or agent `from`'s.
                    let k = if per_agent {
                        (e.from as usize).checked_sub(1)?
                    } else {
                        0
                    };
                    self.receivers.get_mut(k)
                })
                .ok_or(Rejection::Malformed)
                .and_then(|r| r.accept(bytes, t_arr))
            {
                Err(r) => stats.rejected.count(r),
                Ok(env) if env.kind != Kind::Sample || env.layer != layer.other() => {
                    stats.rejected.count(Rejection::Malformed)
                }
                Ok(env) => {
                    node.advance(t_arr);
                    match node.deliver(&env.to_sample()) {
                        Ok(()) => {
                            stats.delivered += 1;
                            stats
                                .latency_us
                                .push(now_ns().saturating_sub(env.sent_ns) as f64 * 1e-3);
                        }
                        Err(Ignored::OutOfOrder) => stats.out_of_order += 1,
                        Err(Ignored::Shape | Ignored::Ahead) => {
                            stats.rejected.count(Rejection::Malformed)
                        }
                    }
                }
            },
            Src::Links => {
                let mut r = self.link_receiver.clone();
                match r.accept(bytes, t_arr) {
                    Err(e) => stats.link_rejected.count(e),
                    Ok(env)
                        if env.kind != Kind::Link || !env.values.iter().all(|v| v.is_finite()) =>
                    {
                        stats.link_rejected.count(Rejection::Malformed)
                    }
                    Ok(env) => {
                        node.advance(t_arr);
                        match node.deliver_links(env.seq, &env.values) {
                            Ok(()) => {
                                stats.links_delivered += 1;
                                stats
                                    .link_rtt_us
                                    .push(now_ns().saturating_sub(env.sent_ns) as f64 * 1e-3);
                            }
                            Err(Ignored::OutOfOrder) => stats.link_out_of_order += 1,
                            Err(Ignored::Ahead) => stats.link_rejected.count(Rejection::Ahead),
                            Err(Ignored::Shape) => stats.link_rejected.count(Rejection::Malformed),
                        }
                    }
                }
            }
        }
    }
}

/// Where a layer node's subscribers put what they receive: its inbox once the node
/// runs; before (while the start is agreed), a queue that the node applies first. The
/// queue is bounded (anyone can publish on the node's keys before the run starts: 800
/// messages of 1 MB were all kept): at most `max_pending` messages and
/// [`PENDING_BYTES`] bytes, none larger than one zenoh batch; the rest is dropped and
/// counted.
#[derive(Default)]
pub(crate) struct Slot {
    pub(super) pending: Vec<(u64, Src, Vec<u8>)>,
    pub(super) inbox: Option<Inbox>,
    pub(super) max_pending: usize,
    pending_bytes: usize,
    /// Messages dropped before the start.
    pub(super) dropped: u64,
}

/// The most bytes a layer node keeps of what arrives before its start.
pub(crate) const PENDING_BYTES: usize = 16 << 20;

/// The largest message a node takes (one batch of zenoh's low-latency transport).
pub(crate) const MAX_MESSAGE: usize = 65_535;

impl Slot {
    /// An empty slot that keeps at most `max_pending` messages before the start (what
    /// the genuine senders send before it: their initial samples and a few bundles).
    pub(super) fn new(max_pending: usize) -> Self {
        Slot {
            max_pending,
            ..Slot::default()
        }
    }

    pub(super) fn put(&mut self, arr: u64, src: Src, bytes: &[u8]) {
        match &mut self.inbox {
            Some(i) => i.handle(arr, src, bytes),
            None if bytes.len() > MAX_MESSAGE
                || self.pending.len() >= self.max_pending
                || self.pending_bytes + bytes.len() > PENDING_BYTES =>
            {
                self.dropped += 1
            }
            None => {
                self.pending_bytes += bytes.len();
                self.pending.push((arr, src, bytes.to_vec()))
            }
        }
    }
}

pub(super) type Shared = Arc<std::sync::Mutex<Slot>>;

pub(crate) type Outbox = Lossy<Delayed<Reorder<Duplicate<InProcess>>>>;

pub(crate) fn outbox(net: &NetworkConfig, from: &str, to: &str, tick: f64) -> Outbox {
    let f = net.faults_of(from, to);
    let seed = net.seed_of(from, to);
    Lossy::new(
        Delayed::new(
            Reorder::new(
                Duplicate::new(InProcess::new(), f.duplicate, seed ^ 1),
                f.reorder,
                (5.0 * tick).max(f.delay),
                seed ^ 2,
            ),
            f.delay,
            f.jitter,
            seed ^ 3,
        ),
        f.loss,
        seed ^ 4,
    )
}
