//! The data feed of a layer node: the rows it recorded and the events it sent since its
//! last status, published with the status (about four times a second of wall clock) on
//! `auxlayer/<run>/feed/<node>`. It is what `auxlayer net --foxglove` and `auxlayer watch
//! --foxglove` serve live. A node always sends it: copying a recorded row costs less than
//! writing it to `samples.csv`, which the node does anyway, and a message holds at most
//! [`MAX_VALUES`] values. (Sending it only while a subscriber matches was tried: the
//! middleware's matching status of a subscriber behind the router was not always seen.)
//!
//! A message is a [`Feed`] as postcard (`docs/NETWORK.md`); it is not authenticated
//! (like the status, it is for viewing, never applied to a node).

use crate::error::{NetError, Result};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The most values (row entries and event fields together) one feed message carries:
/// what a node recorded beyond it until its next status is left out and counted
/// ([`Feed::dropped`]).
pub const MAX_VALUES: usize = 1 << 20;

/// What the rows of a run hold, so that a viewer that does not read the scenario (`watch`)
/// can name the values.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Layout {
    /// Agents per layer (every agent is in the rows).
    pub agents: usize,
    /// Internal variables per layer: 0 (a rule without one), 1 (the layer's) or
    /// `agents` (one per agent).
    pub internal: usize,
    /// The names of the dynamics' extra states (physical rows only).
    pub extra: Vec<String>,
    /// A robot scenario: the first `2 agents` extra states are the robots' positions
    /// `(p_x, p_y)` in agent order, and agent `i`'s state is its angular position (its
    /// heading is `auxlayer::robot::Unicycle::heading` of it).
    pub robots: bool,
}

impl Layout {
    /// The layout of a scenario's networked rows.
    pub fn of(sc: &auxlayer::Scenario) -> Self {
        let internal = if !auxlayer::trigger::EventRule::has_internal(&sc.trigger) {
            0
        } else if sc.trigger.is_per_agent() {
            sc.agents()
        } else {
            1
        };
        Layout {
            agents: sc.agents(),
            internal,
            extra: sc.dynamics.extra_names(),
            robots: sc.robots.is_some(),
        }
    }

    /// The length of a row of `layer`'s node: `t`, the state, the internal variables,
    /// (physical) the extra states, `d_norm`.
    pub fn row_len(&self, layer: auxlayer_core::Layer) -> usize {
        let extra = match layer {
            auxlayer_core::Layer::Physical => self.extra.len(),
            auxlayer_core::Layer::Auxiliary => 0,
        };
        2 + self.agents + self.internal + extra
    }
}

/// One feed message of a layer node.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Feed {
    /// `physical` or `auxiliary`.
    pub node: String,
    /// What the rows hold.
    pub layout: Layout,
    /// The run's start, nanoseconds since the UNIX epoch (run time 0).
    pub start_ns: u64,
    /// Seconds of run time per second of wall time.
    pub time_scale: f64,
    /// Recorded rows in time order: `t`, the layer's state, its internal variables,
    /// (physical) the extra states, `d_norm` (see [`Layout::row_len`]).
    pub rows: Vec<Vec<f64>>,
    /// Events sent, in time order: `(t, agent (0: the whole layer), sequence number)`.
    pub events: Vec<(f64, u32, u64)>,
    /// Rows and events left out since the last message ([`MAX_VALUES`]).
    pub dropped: u64,
}

impl Feed {
    /// The message as bytes.
    pub fn encode(&self) -> Vec<u8> {
        postcard::to_allocvec(self).expect("a feed serializes")
    }

    /// A message from bytes.
    pub fn decode(bytes: &[u8]) -> Result<Self> {
        postcard::from_bytes(bytes)
            .map_err(|e| NetError::Format(format!("a malformed feed message: {e}")))
    }

    /// The layer of the node, if it is a layer node's.
    pub fn layer(&self) -> Option<auxlayer_core::Layer> {
        match self.node.as_str() {
            "physical" => Some(auxlayer_core::Layer::Physical),
            "auxiliary" => Some(auxlayer_core::Layer::Auxiliary),
            _ => None,
        }
    }

    /// Whether every row has the length its layout says (a viewer skips a message that
    /// does not).
    pub fn well_formed(&self) -> bool {
        self.layer().is_some_and(|l| {
            let len = self.layout.row_len(l);
            self.rows.iter().all(|r| r.len() == len)
        })
    }
}

/// What a node collects between two feed messages.
#[derive(Debug)]
pub(crate) struct FeedBuffer {
    feed: Feed,
    values: usize,
}

impl FeedBuffer {
    pub(crate) fn new(node: &str, layout: Layout, start_ns: u64, time_scale: f64) -> Self {
        FeedBuffer {
            feed: Feed {
                node: node.into(),
                layout,
                start_ns,
                time_scale,
                ..Feed::default()
            },
            values: 0,
        }
    }

    fn room(&mut self, n: usize) -> bool {
        if self.values + n > MAX_VALUES {
            self.feed.dropped += 1;
            return false;
        }
        self.values += n;
        true
    }

    /// A recorded row.
    pub(crate) fn row(&mut self, row: Vec<f64>) {
        if self.room(row.len()) {
            self.feed.rows.push(row);
        }
    }

    /// An event sent.
    pub(crate) fn event(&mut self, t: f64, agent: u32, seq: u64) {
        if self.room(3) {
            self.feed.events.push((t, agent, seq));
        }
    }

    /// The message to publish, if there is anything in it; the buffer starts again.
    pub(crate) fn take(&mut self) -> Option<Feed> {
        let f = &mut self.feed;
        if f.rows.is_empty() && f.events.is_empty() && f.dropped == 0 {
            return None;
        }
        self.values = 0;
        let out = Feed {
            node: f.node.clone(),
            layout: f.layout.clone(),
            start_ns: f.start_ns,
            time_scale: f.time_scale,
            rows: std::mem::take(&mut f.rows),
            events: std::mem::take(&mut f.events),
            dropped: std::mem::take(&mut f.dropped),
        };
        Some(out)
    }
}

/// Where a launch hands the feed messages it receives (bytes as published): called from
/// the middleware's thread, so it must return at once (hand the bytes to a channel).
#[derive(Clone)]
pub struct FeedSink(pub Arc<FeedFn>);

/// What a [`FeedSink`] calls with each message's bytes.
pub type FeedFn = dyn Fn(&[u8]) + Send + Sync;

impl std::fmt::Debug for FeedSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("FeedSink")
    }
}

/// Subscribes `sink` to the feed messages on `key` (`auxlayer/<run>/feed/*`) through
/// `session`.
pub(crate) fn subscribe(
    session: &zenoh::Session,
    key: String,
    sink: &FeedSink,
) -> Result<zenoh::pubsub::Subscriber<()>> {
    use zenoh::Wait;
    let f = sink.0.clone();
    session
        .declare_subscriber(key)
        .callback(move |s| f(&s.payload().to_bytes()))
        .wait()
        .map_err(|e| NetError::Format(format!("subscribing to the feed: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout() -> Layout {
        Layout {
            agents: 2,
            internal: 1,
            extra: vec![],
            robots: false,
        }
    }

    #[test]
    fn a_buffer_gives_what_came_since_the_last_message() {
        let mut b = FeedBuffer::new("physical", layout(), 7, 2.0);
        assert_eq!(b.take(), None);
        b.row(vec![0.1, 1.0, 2.0, 3.0, 0.5]);
        b.event(0.1, 0, 2);
        let f = b.take().unwrap();
        assert_eq!(f.rows, vec![vec![0.1, 1.0, 2.0, 3.0, 0.5]]);
        assert_eq!(f.events, vec![(0.1, 0, 2)]);
        assert!(f.well_formed());
        assert_eq!(Feed::decode(&f.encode()).unwrap(), f);
        assert_eq!(b.take(), None);
    }

    #[test]
    fn beyond_the_cap_rows_are_counted_not_kept() {
        let mut b = FeedBuffer::new("auxiliary", layout(), 0, 1.0);
        let row = vec![0.0; 1 << 19];
        b.row(row.clone());
        b.row(row.clone());
        b.row(row.clone());
        let f = b.take().unwrap();
        assert_eq!((f.rows.len(), f.dropped), (2, 1));
        assert!(!f.well_formed(), "rows of the wrong length are caught");
    }
}
