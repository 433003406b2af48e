//! What every node is without its I/O: the [`Port`] a driver runs (the zenoh driver in
//! `runtime`, the in-memory driver in `memory`), with what the node subscribes to and
//! publishes, its tick schedule, its log lines and its status.
//!
//! A driver feeds a port the messages that arrive ([`Port::handle`], as they arrive,
//! with their arrival time), ticks it on its schedule ([`Port::tick`]), and publishes
//! what the port hands back ([`Put`]); the port never reads a clock, a socket or a file.
//! The layer nodes ([`crate::layer_port::LayerPort`]), the agent nodes
//! ([`crate::agent_port::AgentPort`]) and both attackers
//! ([`crate::attacker_port`]) are ports, and one driver runs them all.

use crate::error::Result;
use crate::record::{NodeFinal, Status};
use crate::stats::NodeStats;
use crate::wire::Keys;
use auxlayer_core::Layer;
use serde::{Deserialize, Serialize};

/// Which node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// The physical layer (the plant and its controller).
    Physical,
    /// The auxiliary layer (the virtual agents).
    Auxiliary,
    /// The attacker (a relay on the physical links).
    Attacker,
}

impl Role {
    /// Name as on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Role::Physical => "physical",
            Role::Auxiliary => "auxiliary",
            Role::Attacker => "attacker",
        }
    }

    /// The role named `s`.
    pub fn from_name(s: &str) -> Option<Role> {
        match s {
            "physical" => Some(Role::Physical),
            "auxiliary" => Some(Role::Auxiliary),
            "attacker" => Some(Role::Attacker),
            _ => None,
        }
    }

    /// The node of `layer`.
    pub fn of(layer: Layer) -> Role {
        match layer {
            Layer::Physical => Role::Physical,
            Layer::Auxiliary => Role::Auxiliary,
        }
    }

    /// The layer of a layer node.
    pub fn layer(self) -> Option<Layer> {
        match self {
            Role::Physical => Some(Layer::Physical),
            Role::Auxiliary => Some(Layer::Auxiliary),
            Role::Attacker => None,
        }
    }
}

/// The clock of a run: `t = (wall - start) * time_scale`.
#[derive(Debug, Clone, Copy)]
pub struct Clock {
    /// Start, ns since the UNIX epoch.
    pub start_ns: u64,
    /// Speed-up.
    pub scale: f64,
}

impl Clock {
    /// Run time at wall time `ns`.
    pub fn t(&self, ns: u64) -> f64 {
        (ns as f64 - self.start_ns as f64) * 1e-9 * self.scale
    }
    /// Wall time of run time `t`.
    pub fn ns_at(&self, t: f64) -> u64 {
        (self.start_ns as f64 + t / self.scale * 1e9) as u64
    }
}

/// A key a node subscribes to, and what the messages on it carry (`src`, handed back
/// with every message).
#[derive(Debug, Clone)]
pub struct Subscription<S> {
    /// The key expression.
    pub key: String,
    /// What it carries.
    pub src: S,
    /// Only messages of other sessions (a node never hears its own puts).
    pub remote_only: bool,
}

/// How urgent a publication is: event messages go first, link values must not queue in
/// front of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Urgency {
    /// Event messages (real-time priority).
    Events,
    /// Link values and relays (high data priority).
    Links,
    /// Best effort, dropped when the network is congested (the live feed).
    BestEffort,
}

/// A key a node publishes on.
#[derive(Debug, Clone)]
pub struct Publication {
    /// The key expression.
    pub key: String,
    /// Its priority and congestion control.
    pub urgency: Urgency,
    /// The node does not start until something subscribes to it (its first messages
    /// must not be lost).
    pub must_match: bool,
}

/// Where a message goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum To {
    /// The port's publication of this index (in [`Port::publications`]).
    Pub(usize),
    /// A key of its own (the attacker's try goes where the captured message came from).
    Key(String),
}

/// A message to publish.
#[derive(Debug, Clone)]
pub struct Put {
    /// Where.
    pub to: To,
    /// The bytes on the wire.
    pub bytes: Vec<u8>,
}

/// A message as it arrived.
#[derive(Debug, Clone, Copy)]
pub struct Arrival<'a, S> {
    /// What its subscription carries.
    pub src: S,
    /// The key it arrived on.
    pub key: &'a str,
    /// Its bytes.
    pub bytes: &'a [u8],
    /// Run time of its arrival.
    pub t: f64,
    /// The run time a message is applied at, at most: the tick due next (the node does
    /// not move past it before the tick).
    pub limit: f64,
    /// Wall time it is handled at, ns since the UNIX epoch (its latency, from the
    /// sender's stamp).
    pub now_ns: u64,
}

impl<'a, S> Arrival<'a, S> {
    /// The same arrival for a subscription carrying `src`.
    pub fn with<T>(self, src: T) -> Arrival<'a, T> {
        Arrival {
            src,
            key: self.key,
            bytes: self.bytes,
            t: self.t,
            limit: self.limit,
            now_ns: self.now_ns,
        }
    }
}

/// Lines for the node's two logs, `events.csv` and `samples.csv`.
#[derive(Debug, Clone, Default)]
pub struct Lines {
    /// Lines of `events.csv`.
    pub events: Vec<String>,
    /// Lines of `samples.csv`.
    pub samples: Vec<String>,
}

/// The headers of the node's two logs.
#[derive(Debug, Clone)]
pub struct Headers {
    /// `events.csv`.
    pub events: String,
    /// `samples.csv`.
    pub samples: String,
}

/// When a port is ticked: ticks `0..=ticks` at run times `k * tick`.
#[derive(Debug, Clone, Copy)]
pub struct Schedule {
    /// The tick period, run seconds.
    pub tick: f64,
    /// The last tick.
    pub ticks: u64,
    /// The ticks are the node's controller (their lateness is measured and counted);
    /// otherwise they only wake the node (an attacker, to publish its status).
    pub paced: bool,
}

/// Whether a node goes on after a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// On to the next tick.
    Continue,
    /// The node stops here (a diverging state); the run is incomplete.
    Stop,
}

/// A node without its I/O.
pub trait Port: Send + 'static {
    /// What a subscription carries.
    type Src: Copy + Send + Sync + 'static;

    /// The node's name (its log folder and status key): `physical`, `auxiliary-3`,
    /// `attacker`.
    fn name(&self) -> &str;

    /// Which node it is, for the start agreement.
    fn role(&self) -> Role;

    /// What it subscribes to.
    fn subscriptions(&self, keys: &Keys) -> Vec<Subscription<Self::Src>>;

    /// What it publishes on; [`To::Pub`] indexes this list.
    fn publications(&self, keys: &Keys) -> Vec<Publication>;

    /// Its ticks.
    fn schedule(&self) -> Schedule;

    /// How many messages it keeps of what arrives before its start (what genuine
    /// senders send before it: initial samples, a few link messages).
    fn max_pending(&self) -> usize;

    /// Its logs' headers; `None`: it writes no logs (the attackers).
    fn headers(&self) -> Option<Headers>;

    /// Resumes a restarted node at the first tick at or after run time `now`, from
    /// its logs' data rows (`samples`: the last one; `events`: all). Returns that tick.
    fn resume(&mut self, now: f64, samples: Option<&[f64]>, events: &[Vec<f64>]) -> Result<u64>;

    /// The run's clock, once the start is agreed (before [`Port::resume`] and
    /// [`Port::begin`]).
    fn started(&mut self, _clock: Clock) {}

    /// The start of a node's first life, at wall time `now_ns`: its initial messages.
    fn begin(&mut self, now_ns: u64, out: &mut Vec<Put>, lines: &mut Lines);

    /// A message that arrived; what it sends in answer right away (a relay) goes to
    /// `out`.
    fn handle(&mut self, m: Arrival<'_, Self::Src>, out: &mut Vec<Put>);

    /// Tick `k` at run time `tk` (wall time `now_ns`): what to send and to log.
    fn tick(&mut self, k: u64, tk: f64, now_ns: u64, out: &mut Vec<Put>, lines: &mut Lines)
        -> Flow;

    /// Its live status at run time `tk`; `done` on the last tick. A message to publish
    /// before the status (the live viewers' feed) goes to `out`.
    fn status(&mut self, tk: f64, done: bool, out: &mut Vec<Put>) -> Status;

    /// Whether the status at run time `tk` is put whatever the time since the last one
    /// (besides the last tick's, which always is).
    fn status_due(&self, _tk: f64) -> bool {
        false
    }

    /// Its counters, for the driver's own (start-up time, tick lateness).
    fn stats_mut(&mut self) -> &mut NodeStats;

    /// A node that ran the whole run must have heard the other layer (a layer node).
    fn must_hear(&self) -> bool {
        false
    }

    /// Only one node of this name may run in a run: the driver refuses to start a second
    /// one (a liveliness token per node). The nodes of one node per layer claim their
    /// names; the many agent nodes of `--split agents` do not (hundreds of tokens slowed
    /// their sessions' matching on a loaded machine).
    fn exclusive(&self) -> bool {
        false
    }

    /// The node whose status this one watches (the other layer's node): a peer that
    /// falls silent before its end and does not come back ends this node's run with an
    /// error, not with a run that was this node alone.
    fn peer(&self) -> Option<&str> {
        None
    }

    /// The life's counters and final figures so far, while it runs: what the driver
    /// saves now and then (`checkpoint.json`), so that a node killed mid-run leaves
    /// them for its resumption. `None`: the port saves none.
    fn checkpoint(&self) -> Option<(NodeStats, NodeFinal)> {
        None
    }

    /// The end of this life: its counters and its final figures.
    fn finish(self, completed: bool) -> (NodeStats, NodeFinal);
}
