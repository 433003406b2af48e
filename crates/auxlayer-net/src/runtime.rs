//! The zenoh driver of a node: sessions, publishers and subscribers, the wall clock
//! (scaled by `[network] time_scale`, from a shared start time), the tick loop, the
//! faults, the node's log and its live status.

use crate::auth::{Endpoint, LinkKey, MasterKey, Receiver, Rejection};
use crate::config::NetworkConfig;
use crate::node::{ticks_until, AttackerCore, Ignored, LayerNode, NodeSettings};
use crate::stats::{NodeStats, Tries};
use crate::wire::{now_ns, Envelope, Keys, Kind, TAG_LEN};
use auxlayer::Scenario;
use auxlayer_core::transport::{Duplicate, Reorder};
use auxlayer_core::{Delayed, InProcess, Layer, Lossy, Sample, Source, Transport};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::sync::Arc;
use std::time::Duration;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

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

    /// The layer of a layer node.
    pub fn layer(self) -> Option<Layer> {
        match self {
            Role::Physical => Some(Layer::Physical),
            Role::Auxiliary => Some(Layer::Auxiliary),
            Role::Attacker => None,
        }
    }
}

/// A zenoh configuration: mode, endpoints to listen on and to connect to, multicast
/// scouting off (nothing leaves the endpoints named), gossip off.
pub fn zenoh_config(
    mode: &str,
    listen: &[String],
    connect: &[String],
) -> Result<zenoh::Config, String> {
    let mut c = zenoh::Config::default();
    let set = |c: &mut zenoh::Config, k: &str, v: String| {
        c.insert_json5(k, &v)
            .map_err(|e| format!("zenoh configuration {k} = {v}: {e}"))
    };
    set(&mut c, "mode", format!("\"{mode}\""))?;
    set(&mut c, "scouting/multicast/enabled", "false".into())?;
    set(&mut c, "scouting/gossip/enabled", "false".into())?;
    // Without multicast scouting there is nothing to wait for at open (a router waited
    // 500 ms, a peer up to 500 ms).
    set(&mut c, "scouting/delay", "0".into())?;
    // zenoh's low-latency unicast transport: a put is written to the socket by the
    // thread that puts it (no hand-over to a transmission thread, no batching). It
    // needs QoS off (priorities are then not used) and is negotiated: a session whose
    // peer does not ask for it (e.g. a zenoh program with the default configuration)
    // gets the default transport.
    set(&mut c, "transport/unicast/lowlatency", "true".into())?;
    set(&mut c, "transport/unicast/qos/enabled", "false".into())?;
    let list = |v: &[String]| {
        format!(
            "[{}]",
            v.iter()
                .map(|e| format!("\"{e}\""))
                .collect::<Vec<_>>()
                .join(",")
        )
    };
    set(&mut c, "listen/endpoints", list(listen))?;
    set(&mut c, "connect/endpoints", list(connect))?;
    Ok(c)
}

/// The in-process router of `auxlayer net` (one node per layer): listens on `listen`,
/// and tells the nodes connected to it about each other (gossip, over these unicast
/// sessions only: multicast scouting stays off), so that they connect to each other.
pub fn hub_config(listen: &str) -> Result<zenoh::Config, String> {
    let mut c = zenoh_config("router", &[listen.to_string()], &[])?;
    gossip(&mut c)?;
    Ok(c)
}

/// A node of `auxlayer net` (one node per layer): a peer that connects to the router at
/// `hub`, listens on a free loopback port, and connects directly to every other node it
/// hears of from the router. A message between two nodes then takes one TCP hop, not two
/// through the router (the router still serves the live view and `auxlayer watch`).
pub fn node_config(hub: &str) -> Result<zenoh::Config, String> {
    let mut c = zenoh_config("peer", &["tcp/127.0.0.1:0".to_string()], &[hub.to_string()])?;
    gossip(&mut c)?;
    Ok(c)
}

fn gossip(c: &mut zenoh::Config) -> Result<(), String> {
    for (k, v) in [
        ("scouting/gossip/enabled", "true"),
        ("scouting/gossip/multihop", "false"),
        (
            "scouting/gossip/autoconnect",
            "{ router: [], peer: [\"router\", \"peer\"] }",
        ),
        // Of two peers, one connects to the other (not both at once).
        (
            "scouting/gossip/autoconnect_strategy",
            "{ peer: { to_router: \"always\", to_peer: \"greater-zid\" } }",
        ),
    ] {
        c.insert_json5(k, v)
            .map_err(|e| format!("zenoh configuration {k} = {v}: {e}"))?;
    }
    Ok(())
}

/// Waits (at most `limit`) until `session` is connected to `peers` other peers.
pub fn wait_peers(session: &zenoh::Session, peers: usize, limit: Duration) -> bool {
    let t0 = std::time::Instant::now();
    loop {
        if session.info().peers_zid().wait().count() >= peers {
            return true;
        }
        if t0.elapsed() > limit {
            return false;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// The most values one message may carry: a layer-wide sample has one per agent, a link
/// bundle one per attacked link; with the envelope and zenoh's headers the message must
/// fit in one batch of the low-latency transport (65,535 bytes), which does not
/// fragment.
pub const MAX_VALUES: usize = 8000;

/// Whether every message of the run fits in one zenoh message (see [`MAX_VALUES`]).
pub fn fits_in_a_message(sc: &Scenario, net: &NetworkConfig) -> Result<(), String> {
    let samples = if sc.trigger.is_per_agent() {
        1
    } else {
        sc.agents()
    };
    let largest = if net.attack == crate::config::AttackMode::Relay {
        samples.max(crate::node::attacked_links(sc).len())
    } else {
        samples
    };
    if largest > MAX_VALUES {
        return Err(format!(
            "a message of this run carries up to {largest} values; one zenoh message (64 KiB, not fragmented by the low-latency transport) holds at most {MAX_VALUES}"
        ));
    }
    Ok(())
}

/// How a node learns the shared start time.
pub enum Start {
    /// Known (a restarted node in `auxlayer net`).
    At(u64),
    /// Says it is ready on `ready` and waits for the start time on `start` (`net`).
    Handshake {
        /// Ready, with the seconds it took to open and match.
        ready: mpsc::Sender<(Role, f64)>,
        /// The start time, ns since the UNIX epoch.
        start: mpsc::Receiver<u64>,
    },
    /// Chooses it once its publishers are matched and answers queries for it (the
    /// physical node of a deployment started by hand).
    Serve,
    /// Asks for it until answered (the other nodes started by hand).
    Query,
}

/// Everything a node needs.
pub struct NodeSpec {
    /// Which node.
    pub role: Role,
    /// The scenario.
    pub scenario: Arc<Scenario>,
    /// `[network]`.
    pub net: NetworkConfig,
    /// The run's key expressions.
    pub keys: Keys,
    /// The master key (required when `authenticate`).
    pub master: Option<MasterKey>,
    /// The zenoh session's configuration.
    pub zenoh: zenoh::Config,
    /// Where the node writes its log (`<dir>/<role>/`).
    pub log_dir: PathBuf,
    /// How the start time is agreed.
    pub start: Start,
    /// Stop (as if the process died) at this run time.
    pub stop_at: Option<f64>,
    /// Resume from the node's own log (a restart).
    pub resume: bool,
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

/// A node's final state (`final.json`). JSON has no NaN or infinity (they are written
/// as `null`); such a value reads back as NaN.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct NodeFinal {
    /// Time reached.
    pub t: f64,
    /// Completed the horizon.
    pub completed: bool,
    /// `x` or `z` (empty for the attacker).
    #[serde(deserialize_with = "vec_or_nan")]
    pub state: Vec<f64>,
    /// `eta` or `nu` (a layer node with a per-agent rule: the sum of its agents' `eta_i`).
    #[serde(deserialize_with = "f64_or_nan")]
    pub internal: f64,
    /// Largest `||state'||` at the ticks.
    #[serde(deserialize_with = "f64_or_nan")]
    pub max_rate: f64,
    /// Largest `||d||` at the ticks.
    #[serde(deserialize_with = "f64_or_nan")]
    pub max_d_norm: f64,
    /// Smallest internal variable.
    #[serde(deserialize_with = "f64_or_nan")]
    pub min_internal: f64,
    /// Largest `|u_i|`.
    #[serde(deserialize_with = "vec_or_nan")]
    pub max_abs_u: Vec<f64>,
    /// The node stopped because a state left `solver.divergence_limit` (or stopped
    /// being a number): `[t, largest magnitude]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diverged: Option<[f64; 2]>,
}

fn f64_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

fn vec_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    Ok(Vec::<Option<f64>>::deserialize(d)?
        .into_iter()
        .map(|v| v.unwrap_or(f64::NAN))
        .collect())
}

/// The largest magnitude of `state` when it exceeds `limit` or is not a number: the
/// node stops there (an unbounded value injected on a link, say), as the simulator
/// stops a diverging run.
pub fn diverged(state: &[f64], limit: f64) -> Option<f64> {
    let m = state
        .iter()
        .map(|v| {
            if v.is_finite() {
                v.abs()
            } else {
                f64::INFINITY
            }
        })
        .fold(0.0, f64::max);
    (m > limit).then_some(m)
}

impl NodeFinal {
    /// Takes in the figures of an earlier life of the same node (a restart): the run's
    /// maxima and minima cover the whole run, not only the time since the restart.
    pub fn absorb_earlier(&mut self, prev: &NodeFinal) {
        self.max_rate = self.max_rate.max(prev.max_rate);
        self.max_d_norm = self.max_d_norm.max(prev.max_d_norm);
        self.min_internal = self.min_internal.min(prev.min_internal);
        if self.max_abs_u.len() == prev.max_abs_u.len() {
            for (m, p) in self.max_abs_u.iter_mut().zip(&prev.max_abs_u) {
                *m = m.max(*p);
            }
        }
    }

    /// Reads `final.json` of a node's earlier life and takes it in, if there is one.
    pub(crate) fn absorb_file(&mut self, path: &Path) {
        if let Some(prev) = std::fs::read_to_string(path)
            .ok()
            .and_then(|t| serde_json::from_str::<NodeFinal>(&t).ok())
        {
            self.absorb_earlier(&prev);
        }
    }
}

/// Live status a node publishes on `auxlayer/<run>/status/<node>` (JSON), about four
/// times a second of wall clock.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Status {
    /// Node.
    pub node: String,
    /// Run time reached.
    pub t: f64,
    /// Horizon.
    pub t_end: f64,
    /// Events sent so far.
    pub events: u64,
    /// Messages published.
    pub sent: u64,
    /// Messages applied.
    pub delivered: u64,
    /// Messages rejected.
    pub rejected: u64,
    /// Latency of the applied event messages, p50 / p99, microseconds.
    pub p50_us: f64,
    /// p99.
    pub p99_us: f64,
    /// `|x0 - x_avg|` (physical node).
    pub consensus_error: Option<f64>,
    /// Attacker: values changed in flight.
    pub tampered: u64,
    /// Done.
    pub done: bool,
    /// An agent node (`--split agents`): its own state `x_i` or `z_i` (the live view
    /// averages the physical agents' to show the layer's `|x0 - x_avg|`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state: Option<f64>,
    /// A physical agent node: the leader's `x0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leader: Option<f64>,
}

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
/// runs; before (while the start is agreed), a queue that the node applies first.
#[derive(Default)]
pub(crate) struct Slot {
    pending: Vec<(u64, Src, Vec<u8>)>,
    inbox: Option<Inbox>,
}

impl Slot {
    fn put(&mut self, arr: u64, src: Src, bytes: &[u8]) {
        match &mut self.inbox {
            Some(i) => i.handle(arr, src, bytes),
            None => self.pending.push((arr, src, bytes.to_vec())),
        }
    }
}

type Shared = Arc<std::sync::Mutex<Slot>>;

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

/// The key of the directed link from `(from, agent)` (agent 0: the whole layer) to the
/// other layer's node.
fn link_key(spec: &NodeSpec, from: Layer, agent: u32, to: Layer) -> Option<LinkKey> {
    if !spec.net.authenticate {
        return None;
    }
    spec.master.as_ref().map(|m| {
        m.link_key(
            spec.keys.run(),
            Endpoint::new(from, agent),
            Endpoint::new(to, 0),
        )
    })
}

/// The senders of a layer node: agent numbers on the wire (0: the layer, for a
/// layer-wide rule; 1 to n, one per agent, for a per-agent rule).
fn sender_numbers(sc: &Scenario) -> Vec<u32> {
    if sc.trigger.is_per_agent() {
        (1..=sc.agents() as u32).collect()
    } else {
        vec![0]
    }
}

pub(crate) fn zerr(what: &str) -> impl Fn(zenoh::Error) -> String + '_ {
    move |e| format!("{what}: {}", without_source_paths(&e.to_string()))
}

/// [`zerr`] with an owned description.
pub(crate) fn zerr_owned(what: String) -> impl Fn(zenoh::Error) -> String {
    move |e| format!("{what}: {}", without_source_paths(&e.to_string()))
}

/// A message without the source locations zenoh appends to its errors (` at
/// /home/u/.cargo/registry/src/.../tcp.rs:61.`): they name files of the build machine,
/// not anything the user can act on.
pub fn without_source_paths(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(i) = rest.find(" at ") {
        let after = &rest[i + 4..];
        let end = after
            .find(|c: char| c.is_whitespace() || c == ']' || c == ')')
            .unwrap_or(after.len());
        let token = &after[..end];
        let located = token
            .trim_end_matches('.')
            .rsplit_once(':')
            .is_some_and(|(file, line)| {
                file.ends_with(".rs")
                    && !line.is_empty()
                    && line.bytes().all(|b| b.is_ascii_digit())
            });
        if located || token.contains(".cargo/registry") {
            out.push_str(&rest[..i]);
            rest = &after[end..];
        } else {
            out.push_str(&rest[..i + 4]);
            rest = after;
        }
    }
    out.push_str(rest);
    out
}

/// Appends CSV lines to a node's log file.
pub(crate) struct Log {
    file: std::io::BufWriter<std::fs::File>,
}

impl Log {
    pub(crate) fn open(path: &Path, header: &str, append: bool) -> Result<Self, String> {
        let exists = path.is_file();
        let f = std::fs::OpenOptions::new()
            .create(true)
            .append(append)
            .write(true)
            .truncate(!append)
            .open(path)
            .map_err(|e| format!("cannot open {}: {e}", path.display()))?;
        let mut log = Log {
            file: std::io::BufWriter::new(f),
        };
        if !(append && exists) {
            log.line(header);
        }
        Ok(log)
    }
    pub(crate) fn line(&mut self, s: &str) {
        let _ = writeln!(self.file, "{s}");
    }
    pub(crate) fn flush(&mut self) {
        let _ = self.file.flush();
    }
}

pub(crate) fn row(t: f64, vals: impl IntoIterator<Item = f64>) -> String {
    let mut s = format!("{t}");
    for v in vals {
        s.push(',');
        s.push_str(&format!("{v}"));
    }
    s
}

/// The data lines of a CSV log, as numbers (lines that do not parse are skipped).
pub(crate) fn read_rows(path: &Path) -> Vec<Vec<f64>> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Vec::new();
    };
    text.lines()
        .skip(1)
        .filter_map(|l| l.split(',').map(|v| v.parse().ok()).collect())
        .collect()
}

/// The last data line of a CSV log, as numbers.
pub(crate) fn last_row(path: &Path) -> Option<Vec<f64>> {
    let text = std::fs::read_to_string(path).ok()?;
    let line = text
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .last()?;
    line.split(',').map(|v| v.parse().ok()).collect()
}

/// Waits until every publisher has a matching subscriber (so that the initial samples
/// are not lost), at most `limit`.
pub(crate) fn wait_matched(
    pubs: &[(&zenoh::pubsub::Publisher<'_>, String)],
    limit: Duration,
) -> Result<(), String> {
    let t0 = std::time::Instant::now();
    for (p, key) in pubs {
        loop {
            let m = p
                .matching_status()
                .wait()
                .map_err(zerr("matching status"))?;
            if m.matching() {
                break;
            }
            if t0.elapsed() > limit {
                return Err(format!(
                    "no subscriber for {key} after {:.0} s: is the node that receives it running and connected?",
                    limit.as_secs_f64()
                ));
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }
    Ok(())
}

fn agree_start(
    spec: &mut NodeSpec,
    session: &zenoh::Session,
    startup: f64,
) -> Result<(u64, Option<zenoh::query::Queryable<()>>), String> {
    let start = std::mem::replace(&mut spec.start, Start::Query);
    agree(start, spec.role, &spec.keys, session, startup)
}

/// Agrees on the shared start time as `start` says (see [`Start`]).
pub(crate) fn agree(
    start: Start,
    role: Role,
    keys: &Keys,
    session: &zenoh::Session,
    startup: f64,
) -> Result<(u64, Option<zenoh::query::Queryable<()>>), String> {
    match start {
        Start::At(ns) => Ok((ns, None)),
        Start::Handshake { ready, start } => {
            ready
                .send((role, startup))
                .map_err(|_| "the run was abandoned".to_string())?;
            let ns = start
                .recv()
                .map_err(|_| "the run was abandoned before it started".to_string())?;
            Ok((ns, None))
        }
        Start::Serve => {
            let ns = now_ns() + 300_000_000;
            let key = keys.start();
            let q = session
                .declare_queryable(key.clone())
                .callback(move |query| {
                    let _ = query
                        .reply(query.key_expr().clone(), ns.to_le_bytes().to_vec())
                        .wait();
                })
                .wait()
                .map_err(zerr("declaring the start queryable"))?;
            Ok((ns, Some(q)))
        }
        Start::Query => {
            let key = keys.start();
            let t0 = std::time::Instant::now();
            loop {
                let replies = session
                    .get(key.clone())
                    .timeout(Duration::from_millis(500))
                    .wait()
                    .map_err(zerr("asking for the start time"))?;
                while let Ok(r) = replies.recv() {
                    if let Ok(s) = r.result() {
                        let b = s.payload().to_bytes();
                        if b.len() == 8 {
                            let mut a = [0u8; 8];
                            a.copy_from_slice(&b);
                            return Ok((u64::from_le_bytes(a), None));
                        }
                    }
                }
                if t0.elapsed() > Duration::from_secs(60) {
                    return Err(format!(
                        "no answer on {key} after 60 s: is the physical node running?"
                    ));
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        }
    }
}

/// Runs one node to the end of the run (or to `stop_at`); returns its counters (also
/// written to `<log_dir>/<role>/stats.json`, with those of earlier lives of the node).
pub fn run_node(mut spec: NodeSpec) -> Result<NodeStats, String> {
    let opened = std::time::Instant::now();
    let dir = spec.log_dir.join(spec.role.name());
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    if spec.role == Role::Attacker {
        // The attacker knows the wire and nothing else: it relays the physical links and
        // tries forged and replayed messages, with no key.
        spec.master = None;
    } else if spec.net.authenticate && spec.master.is_none() {
        return Err(format!(
            "the {} node: [network] authenticate = true needs a key (--key FILE, from `auxlayer keygen`)",
            spec.role.name()
        ));
    }
    let session = zenoh::open(spec.zenoh.clone())
        .wait()
        .map_err(zerr("opening the zenoh session"))?;
    // The attacker takes its messages off a channel; a layer node applies them in the
    // subscriber's callback (to its inbox, `slot`).
    let (tx, rx) = mpsc::channel::<(u64, Src, Vec<u8>)>();
    let slot: Shared = Arc::default();
    let mut subs = Vec::new();
    let attacker = spec.role == Role::Attacker;
    let mut subscribe = |key: String, src: fn() -> Src| -> Result<(), String> {
        let tx = tx.clone();
        let slot = slot.clone();
        let s = session
            .declare_subscriber(key.clone())
            .allowed_origin(zenoh::sample::Locality::Remote)
            .callback(move |sample| {
                let arr = now_ns();
                if attacker {
                    let _ = tx.send((arr, src(), sample.payload().to_bytes().into_owned()));
                } else {
                    let bytes = sample.payload().to_bytes();
                    slot.lock().expect("inbox lock").put(arr, src(), &bytes);
                }
            })
            .wait()
            .map_err(zerr("declaring a subscriber"))?;
        subs.push(s);
        Ok(())
    };
    let sc = spec.scenario.clone();
    let relay = spec.role != Role::Attacker
        && spec.net.attack == crate::config::AttackMode::Relay
        && !crate::node::attacked_links(&sc).is_empty();
    fits_in_a_message(&sc, &spec.net)?;
    // With a per-agent rule every agent's samples have their own key (`<layer>/<i>`):
    // the layer nodes and the attacker listen to all of them (`<layer>/*`, which also
    // takes `<layer>/all`).
    let samples_of = |l: Layer| {
        if sc.trigger.is_per_agent() {
            spec.keys.layer_all(l)
        } else {
            spec.keys.sample(l, 0)
        }
    };
    match spec.role {
        Role::Physical => {
            subscribe(samples_of(Layer::Auxiliary), || Src::Event)?;
            if relay {
                subscribe(spec.keys.relay(0, 0), || Src::Links)?;
            }
        }
        Role::Auxiliary => subscribe(samples_of(Layer::Physical), || Src::Event)?,
        Role::Attacker => {
            subscribe(spec.keys.link(0, 0), || Src::Links)?;
            subscribe(samples_of(Layer::Auxiliary), || Src::Event)?;
        }
    }
    drop(tx);
    // Event messages go first (real-time priority); the link bundles, sent at every
    // tick, must not queue in front of them.
    let declare_with = |key: String, priority: Priority| {
        session
            .declare_publisher(key)
            .congestion_control(CongestionControl::Block)
            .priority(priority)
            .express(true)
            .wait()
            .map_err(zerr("declaring a publisher"))
    };
    let declare = |key: String| declare_with(key, Priority::RealTime);
    let status_pub = session
        .declare_publisher(spec.keys.status(spec.role.name()))
        .congestion_control(CongestionControl::Drop)
        .wait()
        .map_err(zerr("declaring the status publisher"))?;
    let mut stats = NodeStats {
        node: spec.role.name().into(),
        starts: 1,
        ..NodeStats::default()
    };
    let result = match spec.role {
        Role::Attacker => {
            let relay_pub = declare_with(spec.keys.relay(0, 0), Priority::DataHigh)?;
            let aux_pub = declare(spec.keys.sample(Layer::Auxiliary, 0))?;
            wait_matched(
                &[(&relay_pub, spec.keys.relay(0, 0))],
                Duration::from_secs(30),
            )?;
            stats.startup_s = opened.elapsed().as_secs_f64();
            let (start_ns, _q) = agree_start(&mut spec, &session, stats.startup_s)?;
            let clock = Clock {
                start_ns,
                scale: spec.net.time_scale,
            };
            attacker_loop(
                &spec,
                clock,
                &rx,
                &relay_pub,
                &aux_pub,
                &status_pub,
                &mut stats,
            )
        }
        Role::Physical | Role::Auxiliary => {
            let layer = spec.role.layer().expect("a layer node");
            let mut event_pubs = Vec::new();
            for a in sender_numbers(&sc) {
                let key = spec.keys.sample(layer, a);
                event_pubs.push((declare(key.clone())?, key));
            }
            let link_pub = if relay && layer == Layer::Physical {
                Some(declare_with(spec.keys.link(0, 0), Priority::DataHigh)?)
            } else {
                None
            };
            let mut must: Vec<_> = event_pubs.iter().map(|(p, k)| (p, k.clone())).collect();
            if let Some(l) = &link_pub {
                must.push((l, spec.keys.link(0, 0)));
            }
            wait_matched(&must, Duration::from_secs(30))?;
            stats.startup_s = opened.elapsed().as_secs_f64();
            let (start_ns, _q) = agree_start(&mut spec, &session, stats.startup_s)?;
            let clock = Clock {
                start_ns,
                scale: spec.net.time_scale,
            };
            layer_loop(
                &spec,
                layer,
                clock,
                &slot,
                &event_pubs,
                link_pub.as_ref(),
                &status_pub,
                &dir,
                &mut stats,
            )
        }
    };
    drop(subs);
    let _ = session.close().wait();
    let mut fin = result?;
    if spec.resume {
        fin.absorb_file(&dir.join("final.json"));
    }
    // Merge with the counters of an earlier life.
    let stats_path = dir.join("stats.json");
    if spec.resume {
        if let Some(prev) = std::fs::read_to_string(&stats_path)
            .ok()
            .and_then(|t| serde_json::from_str::<NodeStats>(&t).ok())
        {
            let startup = stats.startup_s;
            stats.absorb(&prev);
            stats.startup_s = startup;
        }
    }
    std::fs::write(
        &stats_path,
        serde_json::to_string_pretty(&stats).expect("stats serialize"),
    )
    .map_err(|e| format!("cannot write {}: {e}", stats_path.display()))?;
    let fin_path = dir.join("final.json");
    std::fs::write(
        &fin_path,
        serde_json::to_string_pretty(&fin).expect("final serializes"),
    )
    .map_err(|e| format!("cannot write {}: {e}", fin_path.display()))?;
    Ok(stats)
}

fn publish(
    p: &zenoh::pubsub::Publisher<'_>,
    key: Option<&LinkKey>,
    kind: Kind,
    s: &Sample,
    stats: &mut NodeStats,
) -> Result<(), String> {
    let mut env = Envelope::sample(s, now_ns());
    env.kind = kind;
    let bytes = match key {
        Some(k) => k.seal(&env),
        None => env.encode(),
    };
    stats.bytes += bytes.len() as u64;
    p.put(bytes).wait().map_err(zerr("publishing"))?;
    Ok(())
}

pub(crate) fn publish_status(p: &zenoh::pubsub::Publisher<'_>, s: &Status) {
    let _ = p
        .put(serde_json::to_vec(s).expect("status serializes"))
        .wait();
}

#[allow(clippy::too_many_arguments)]
fn layer_loop(
    spec: &NodeSpec,
    layer: Layer,
    clock: Clock,
    slot: &Shared,
    event_pubs: &[(zenoh::pubsub::Publisher<'_>, String)],
    link_pub: Option<&zenoh::pubsub::Publisher<'_>>,
    status_pub: &zenoh::pubsub::Publisher<'_>,
    dir: &Path,
    stats: &mut NodeStats,
) -> Result<NodeFinal, String> {
    let sc = spec.scenario.clone();
    let n = sc.agents();
    let settings = NodeSettings::of(&sc, &spec.net);
    let tick = settings.tick;
    let mut node = LayerNode::new(sc.clone(), layer, settings)?;
    let per_agent = node.per_agent();
    let numbers = sender_numbers(&sc);
    // One key per sender of this node (the layer, or each agent), and one receiver (key,
    // replay window) per sender of the other layer.
    let own_keys: Vec<Option<LinkKey>> = numbers
        .iter()
        .map(|&a| link_key(spec, layer, a, layer.other()))
        .collect();
    let receivers: Vec<Receiver> = numbers
        .iter()
        .map(|&a| Receiver::new(link_key(spec, layer.other(), a, layer), spec.net.max_age))
        .collect();
    // The publisher and key of a sample, by its sender.
    let sender_index = |s: &Sample| match s.from {
        Source::Agent(a) if per_agent => a.index(),
        _ => 0,
    };
    let (me, other) = (layer.name(), layer.other().name());
    let mut events_out = outbox(&spec.net, me, other, tick);
    let mut links_out = outbox(&spec.net, me, "attacker", tick);
    let ticks = ticks_until(sc.t_end, tick);
    let record_every = ((settings.record_dt / tick).round() as u64).max(1);
    let ev_path = dir.join("events.csv");
    let smp_path = dir.join("samples.csv");
    let mut first_tick = 0u64;
    if spec.resume {
        // Resume from the last logged state; the virtual (or physical) agents did not
        // move while the node was down. Sequence numbers continue from the log.
        let now = clock.t(now_ns()).max(0.0);
        if let Some(r) = last_row(&smp_path) {
            let m = node.internal.len();
            let state = r[1..1 + n].to_vec();
            let internal = r[1 + n..1 + n + m].to_vec();
            let held = r[1 + n + m..1 + 2 * n + m].to_vec();
            // Each sender's last logged sample (time, sequence number, value).
            let mut sent: Vec<(f64, u64, Vec<f64>)> = if per_agent {
                (0..n).map(|i| (0.0, 0, vec![state[i]])).collect()
            } else {
                vec![(0.0, 0, state.clone())]
            };
            for e in read_rows(&ev_path) {
                if per_agent && e.len() == 4 && e[1] >= 1.0 && (e[1] as usize) <= n {
                    sent[e[1] as usize - 1] = (e[0], e[2] as u64, vec![e[3]]);
                } else if !per_agent && e.len() == 2 + n {
                    sent[0] = (e[0], e[1] as u64, e[2..].to_vec());
                }
            }
            first_tick = (now / tick).ceil() as u64;
            let t_resume = first_tick as f64 * tick;
            node.resume(t_resume, &state, &internal, &sent);
            node.restore_held(&held);
        }
    }
    let append = spec.resume;
    // A layer-wide rule logs the layer's samples (`t,seq,v1,...`); a per-agent rule
    // each agent's (`t,agent,seq,value`).
    let ev_header = if per_agent {
        "t,agent,seq,value".to_string()
    } else {
        format!(
            "t,seq,{}",
            (1..=n)
                .map(|i| format!("v{i}"))
                .collect::<Vec<_>>()
                .join(",")
        )
    };
    let mut ev_log = Log::open(&ev_path, &ev_header, append)?;
    let log_event = |log: &mut Log, e: &Sample| {
        let mut head = Vec::new();
        if let Source::Agent(a) = e.from {
            head.push(a.get() as f64);
        }
        head.push(e.seq as f64);
        log.line(&row(e.t, head.into_iter().chain(e.values.iter().copied())));
    };
    let extra_names = sc.dynamics.extra_names();
    let extra_n = if layer == Layer::Physical {
        extra_names.len()
    } else {
        0
    };
    let mut header = vec!["t".to_string()];
    header.extend((1..=n).map(|i| format!("s{i}")));
    if per_agent {
        header.extend((1..=n).map(|i| format!("internal{i}")));
    } else {
        header.push("internal".into());
    }
    header.extend((1..=n).map(|i| format!("held{i}")));
    if layer == Layer::Physical {
        header.extend(extra_names.iter().cloned());
    }
    header.push("d_norm".into());
    let mut smp_log = Log::open(&smp_path, &header.join(","), append)?;
    let _ = extra_n;
    if !spec.resume {
        for init in node.initial_samples() {
            let k = sender_index(&init);
            publish(
                &event_pubs[k].0,
                own_keys[k].as_ref(),
                Kind::Sample,
                &init,
                stats,
            )?;
            stats.sent += 1;
            log_event(&mut ev_log, &init);
        }
        ev_log.flush();
    }
    let mut events_total = 0u64;
    let mut last_status = std::time::Instant::now();
    let mut due = Vec::new();
    let mut completed = true;
    let mut diverged_at = None;
    // From here on the subscribers' callbacks apply what arrives to the node (first what
    // arrived while the start was agreed).
    {
        let mut inbox = Inbox::new(node, receivers, spec.net.max_age, clock);
        inbox.limit = first_tick as f64 * tick;
        let mut g = slot.lock().expect("inbox lock");
        for (arr, src, bytes) in std::mem::take(&mut g.pending) {
            inbox.handle(arr, src, &bytes);
        }
        g.inbox = Some(inbox);
    }
    let tick_ns = (tick / clock.scale * 1e9) as u64;
    for k in first_tick..=ticks {
        let tk = k as f64 * tick;
        if spec.stop_at.is_some_and(|s| tk >= s) {
            completed = false;
            break;
        }
        let deadline = clock.ns_at(tk);
        // What arrives until the tick is due is applied meanwhile, in the callbacks.
        wait_until(deadline);
        let late = now_ns().saturating_sub(deadline);
        stats.lateness.tick(late, tick_ns);
        if late > tick_ns {
            stats.late_ticks += 1;
        }
        let mut g = slot.lock().expect("inbox lock");
        let inbox = g.inbox.as_mut().expect("the node's inbox");
        let node = &mut inbox.node;
        let out = node.tick(tk);
        if let Some(m) = diverged(&node.state, sc.solver.divergence_limit) {
            diverged_at = Some([tk, m]);
            completed = false;
            drop(g);
            break;
        }
        inbox.limit = tk + tick;
        let record = (k % record_every == 0 || k == ticks).then(|| {
            let (dn, _) = node.observe();
            let mut vals: Vec<f64> = node.state.clone();
            vals.extend_from_slice(&node.internal);
            vals.extend_from_slice(&node.held);
            vals.extend_from_slice(&node.extra);
            vals.push(dn);
            vals
        });
        let link_seq = node.link_seq();
        let status =
            (last_status.elapsed() > Duration::from_millis(250) || k == ticks).then(|| {
                let mut lat = inbox.stats.latency_us.clone();
                let l = crate::stats::Latency::of(&mut lat);
                let err = (layer == Layer::Physical)
                    .then(|| (sc.leader - node.state.iter().sum::<f64>() / n as f64).abs());
                (l, err, inbox.stats.delivered, inbox.stats.rejected.total())
            });
        drop(g);
        if let Some(vals) = record {
            smp_log.line(&row(tk, vals));
        }
        for e in out.events {
            events_total += 1;
            log_event(&mut ev_log, &e);
            stats.sent += 1;
            events_out.send(tk, e);
        }
        ev_log.flush();
        if let Some(values) = out.links {
            stats.links_sent += 1;
            links_out.send(
                tk,
                Sample {
                    from: Source::Layer,
                    layer: Layer::Physical,
                    seq: link_seq,
                    t: tk,
                    values,
                },
            );
        }
        due.clear();
        events_out.receive_due(tk, &mut due);
        for s in &due {
            let k = sender_index(s);
            publish(
                &event_pubs[k].0,
                own_keys[k].as_ref(),
                Kind::Sample,
                s,
                stats,
            )?;
        }
        if let Some(lp) = link_pub {
            due.clear();
            links_out.receive_due(tk, &mut due);
            for s in &due {
                publish(lp, None, Kind::Link, s, stats)?;
            }
        }
        if let Some((l, err, delivered, rejected)) = status {
            last_status = std::time::Instant::now();
            publish_status(
                status_pub,
                &Status {
                    node: spec.role.name().into(),
                    t: tk,
                    t_end: sc.t_end,
                    events: events_total,
                    sent: stats.sent,
                    delivered,
                    rejected,
                    p50_us: l.p50,
                    p99_us: l.p99,
                    consensus_error: err,
                    tampered: 0,
                    done: k == ticks,
                    ..Status::default()
                },
            );
        }
    }
    stats.lost += events_out.stats().lost;
    stats.links_lost += links_out.stats().lost;
    ev_log.flush();
    smp_log.flush();
    // The node stops taking messages; its receiving counters join the sending ones.
    let Inbox {
        mut node,
        stats: got,
        ..
    } = slot
        .lock()
        .expect("inbox lock")
        .inbox
        .take()
        .expect("the node's inbox");
    stats.absorb(&got);
    node.observe();
    Ok(NodeFinal {
        t: node.t,
        completed,
        state: node.state.clone(),
        internal: node.internal.iter().sum(),
        max_rate: node.max_rate,
        max_d_norm: node.max_d_norm,
        min_internal: node.min_internal,
        max_abs_u: node.max_abs_u.clone(),
        diverged: diverged_at,
    })
}

/// How long before a deadline [`wait_until`] stops sleeping and yields the processor in
/// a loop instead: an operating-system sleep ends 0.1 to 2 ms late on a shared machine,
/// more than a tick at high tick rates.
const SPIN_NS: u64 = 300_000;

/// Waits until the wall-clock `deadline` (ns): sleeps while it is more than [`SPIN_NS`]
/// away, then yields in a loop (other threads run meanwhile; the node wakes within a
/// scheduling quantum of the deadline rather than a sleep's overshoot).
pub(crate) fn wait_until(deadline: u64) {
    loop {
        let now = now_ns();
        if now >= deadline {
            return;
        }
        let left = deadline - now;
        if left > SPIN_NS {
            std::thread::sleep(Duration::from_nanos(left - SPIN_NS));
        } else {
            std::thread::yield_now();
        }
    }
}

fn attacker_loop(
    spec: &NodeSpec,
    clock: Clock,
    rx: &mpsc::Receiver<(u64, Src, Vec<u8>)>,
    relay_pub: &zenoh::pubsub::Publisher<'_>,
    aux_pub: &zenoh::pubsub::Publisher<'_>,
    status_pub: &zenoh::pubsub::Publisher<'_>,
    stats: &mut NodeStats,
) -> Result<NodeFinal, String> {
    let sc = spec.scenario.clone();
    let mut core = AttackerCore::new(sc.clone());
    let end_ns = clock.ns_at(sc.t_end) + 200_000_000;
    let mut captured = 0u64;
    let mut last_status = std::time::Instant::now();
    let mut rng = auxlayer_core::rng::SplitMix64::new(spec.net.seed ^ 0xA77AC);
    loop {
        let now = now_ns();
        if now >= end_ns {
            break;
        }
        let msg = match rx.recv_timeout(Duration::from_millis(20)) {
            Ok(m) => Some(m),
            Err(mpsc::RecvTimeoutError::Timeout) => None,
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        };
        if let Some((_, src, bytes)) = msg {
            let Ok(mut env) = Envelope::decode(&bytes) else {
                continue;
            };
            match src {
                Src::Links => {
                    if env.values.len() == core.links().len() {
                        core.inject(env.t, &mut env.values);
                        stats.tampered += 1;
                        let out = env.encode();
                        stats.bytes += out.len() as u64;
                        relay_pub.put(out).wait().map_err(zerr("relaying"))?;
                        stats.links_sent += 1;
                    }
                }
                Src::Event => {
                    // On the authenticated auxiliary link the attacker can only try:
                    // every tenth message it replays, modifies, or forges one.
                    captured += 1;
                    if captured % 10 == 0 {
                        let out =
                            attack_try(captured, &bytes, &mut env, &mut stats.tries, &mut rng);
                        aux_pub.put(out).wait().map_err(zerr("trying"))?;
                    }
                }
            }
        }
        if last_status.elapsed() > Duration::from_millis(250) {
            last_status = std::time::Instant::now();
            publish_status(
                status_pub,
                &Status {
                    node: "attacker".into(),
                    t: clock.t(now_ns()).min(sc.t_end),
                    t_end: sc.t_end,
                    sent: stats.links_sent,
                    tampered: stats.tampered,
                    rejected: 0,
                    ..Status::default()
                },
            );
        }
    }
    Ok(NodeFinal {
        t: sc.t_end,
        completed: true,
        ..NodeFinal::default()
    })
}

/// The attacker's try on an authenticated message (the `captured`-th, a multiple of 10):
/// in turn a replay of it as captured, a modification (its first value zeroed in place,
/// the tag kept), or a forgery (the next sequence number, zero values, a random tag).
/// Counts the try in `tries` and returns the bytes to send.
pub(crate) fn attack_try(
    captured: u64,
    bytes: &[u8],
    env: &mut Envelope,
    tries: &mut Tries,
    rng: &mut auxlayer_core::rng::SplitMix64,
) -> Vec<u8> {
    match (captured / 10) % 3 {
        0 => {
            tries.replayed += 1;
            bytes.to_vec()
        }
        1 => {
            tries.modified += 1;
            let mut b = bytes.to_vec();
            let at = b.len() - TAG_LEN - 8 * env.values.len();
            b[at..at + 8].copy_from_slice(&0.0f64.to_le_bytes());
            b
        }
        _ => {
            tries.forged += 1;
            env.seq += 1;
            env.values.iter_mut().for_each(|v| *v = 0.0);
            for b in env.tag.iter_mut() {
                *b = rng.next_u64() as u8;
            }
            env.encode()
        }
    }
}

#[cfg(test)]
mod outbox_tests {
    use super::*;
    use auxlayer_core::AgentId;

    /// Catches `[network] jitter` dropped on its way to a link's fault injection (every
    /// sample then takes exactly `delay`): the outbox of a link without its own entry
    /// holds each sample back between `delay` and `delay + jitter`, by amounts that vary
    /// over most of that range.
    #[test]
    fn global_jitter_varies_the_outbox_delay() {
        let (delay, jitter): (f64, f64) = (0.05, 0.2);
        let net: NetworkConfig = toml::from_str(&format!(
            "delay = {delay}\njitter = {jitter}\nseed = 3\nlinks = [{{ from = 1, to = 2, loss = 0.5 }}]"
        ))
        .unwrap();
        let mut out = outbox(&net, "physical", "auxiliary", 1e-3);
        let count = 200u64;
        for seq in 0..count {
            out.send(
                0.0,
                Sample {
                    from: Source::Agent(AgentId::new(1)),
                    layer: Layer::Physical,
                    seq,
                    t: 0.0,
                    values: vec![0.0],
                },
            );
        }
        // Poll on a grid of 1 ms: the delay of a sample is the first poll that returns it.
        let step: f64 = 1e-3;
        let mut delays = Vec::new();
        let mut got = Vec::new();
        for k in 0..=((delay + jitter) / step).ceil() as usize + 2 {
            let t = k as f64 * step;
            out.receive_due(t, &mut got);
            delays.extend(std::iter::repeat_n(t, got.len()));
            got.clear();
        }
        assert_eq!(delays.len() as u64, count, "every sample delivered");
        let (lo, hi) = delays
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &d| {
                (lo.min(d), hi.max(d))
            });
        assert!(
            lo >= delay - 1e-12,
            "a sample came after {lo} < delay {delay}"
        );
        assert!(
            hi <= delay + jitter + step + 1e-12,
            "a sample came after {hi} > delay + jitter"
        );
        assert!(
            hi - lo > 0.75 * jitter,
            "delays only span [{lo}, {hi}] with jitter {jitter}"
        );
        let distinct = {
            let mut d: Vec<u64> = delays.iter().map(|d| (d / step).round() as u64).collect();
            d.dedup();
            d.len()
        };
        assert!(distinct > 50, "only {distinct} distinct delays");
    }
}

#[cfg(test)]
mod message_tests {
    use super::without_source_paths;

    /// Catches zenoh's source locations (files of the cargo registry on the build
    /// machine) left in a message: the message keeps its words and loses the paths.
    #[test]
    fn zenoh_source_locations_are_removed() {
        let zenoh = "Can not create a new TCP listener bound to tcp/1.2.3.4:7447: [1.2.3.4:7447: Cannot assign requested address (os error 99) at /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/zenoh-link-commons-1.10.2/src/tcp.rs:61.] at /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/zenoh-link-tcp-1.10.2/src/unicast.rs:338.";
        assert_eq!(
            without_source_paths(zenoh),
            "Can not create a new TCP listener bound to tcp/1.2.3.4:7447: [1.2.3.4:7447: Cannot assign requested address (os error 99)]"
        );
        let plain = "no answer at the start key: is the physical node running?";
        assert_eq!(without_source_paths(plain), plain);
    }
}
