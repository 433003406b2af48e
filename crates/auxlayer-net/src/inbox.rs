//! The receiving side of a layer node (its acceptance of every message, sans-IO) and
//! the sending side's fault injection.

use crate::auth::{Receiver, Rejection};
use crate::config::NetworkConfig;
use crate::node::{Ignored, LayerNode};
use crate::stats::NodeStats;
use crate::wire::{Envelope, Kind};
use auxlayer_core::transport::{Duplicate, Reorder};
use auxlayer_core::{Delayed, InProcess, Lossy};

/// What a subscription of a node carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Src {
    /// Event messages (samples of the other layer).
    Event,
    /// Link bundles (through the attacker).
    Links,
}

/// The receiving side of a layer node: the node's state and the checks of every sender
/// into it. A driver applies each message to it as it arrives.
pub struct Inbox {
    /// The node.
    pub node: LayerNode,
    /// One receiver (key, replay window, staleness) per sender of the other layer: the
    /// layer's, or each agent's with a per-agent rule.
    pub receivers: Vec<Receiver>,
    /// The link bundles' (unauthenticated) receiver.
    pub link_receiver: Receiver,
    /// The receiving counters (delivered, rejected, out of order, latencies).
    pub stats: NodeStats,
}

impl Inbox {
    /// A node's inbox with its senders' receivers.
    pub fn new(node: LayerNode, receivers: Vec<Receiver>, max_age: f64) -> Self {
        Inbox {
            node,
            receivers,
            link_receiver: Receiver::new(None, max_age),
            stats: NodeStats::default(),
        }
    }

    /// Checks and applies a message that arrived at run time `t_arr` (applied at most at
    /// `limit`, the tick due next, and never before the node's own time), handled at
    /// wall time `now_ns`: its tag, staleness, replay window and sequence number; then
    /// the node is integrated to the arrival time and takes the sample (counted in
    /// `stats`, with its latency, publish to apply).
    pub fn handle(&mut self, t_arr: f64, limit: f64, now_ns: u64, src: Src, bytes: &[u8]) {
        let node = &mut self.node;
        let stats = &mut self.stats;
        let layer = node.layer;
        let per_agent = node.per_agent();
        let t_arr = t_arr.clamp(node.t, limit.max(node.t));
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
                                .push(now_ns.saturating_sub(env.sent_ns) as f64 / 1e3);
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
                                    .push(now_ns.saturating_sub(env.sent_ns) as f64 / 1e3);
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
