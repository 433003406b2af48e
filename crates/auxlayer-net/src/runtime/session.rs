//! Sessions and the start: the zenoh configurations of the nodes and the router, the
//! checks that sessions are matched, the agreement on a start time, the run's clock.

use crate::auth::MasterKey;
use crate::config::NetworkConfig;
use crate::error::{without_source_paths, NetError, Result};
use crate::port::Role;
use crate::wire::{now_ns, Keys};
use auxlayer::Scenario;
use std::path::PathBuf;
use std::sync::mpsc;
use std::sync::Arc;
use std::time::Duration;
use zenoh::Wait;

/// A zenoh configuration: mode, endpoints to listen on and to connect to, multicast
/// scouting off (nothing leaves the endpoints named), gossip off.
pub fn zenoh_config(mode: &str, listen: &[String], connect: &[String]) -> Result<zenoh::Config> {
    let mut c = zenoh::Config::default();
    let set = |c: &mut zenoh::Config, k: &str, v: String| {
        c.insert_json5(k, &v).map_err(|e| {
            NetError::Config(format!(
                "zenoh configuration {k} = {v}: {}",
                without_source_paths(&e.to_string())
            ))
        })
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

/// How long a node started by hand (`auxlayer node ... --connect`, `auxlayer watch`)
/// keeps trying to reach the endpoint it connects to, seconds: as long as a node waits
/// for its peers once connected (the subscribers of its first messages), so that nodes
/// started all at once, the listener among them, meet whatever the order.
pub const CONNECT_RETRY_S: u64 = 30;

/// Opens a zenoh session of configuration `c`. A client (`auxlayer node ... --connect`
/// without `--listen`, `auxlayer watch`) whose endpoint is not there yet says so on
/// stderr, as `who`, and keeps trying for [`CONNECT_RETRY_S`] (zenoh's `connect/retry`);
/// then it fails naming the endpoint. Any other session opens as zenoh opens it.
pub fn open_session(c: zenoh::Config, who: &str) -> Result<zenoh::Session> {
    let client = c
        .get_json("mode")
        .is_ok_and(|m| m.trim_matches('"') == "client");
    let endpoints = c
        .get_json("connect/endpoints")
        .unwrap_or_default()
        .trim_matches(['[', ']'])
        .replace('"', "");
    if !client || endpoints.is_empty() {
        return zenoh::open(c)
            .wait()
            .map_err(NetError::zenoh("opening the zenoh session"));
    }
    let set = |c: &mut zenoh::Config, k: &str, v: String| {
        c.insert_json5(k, &v).map_err(|e| {
            NetError::Config(format!(
                "zenoh configuration {k} = {v}: {}",
                without_source_paths(&e.to_string())
            ))
        })
    };
    // One try first (zenoh's default for a client): most often the endpoint is there.
    let mut once = c.clone();
    set(&mut once, "connect/timeout_ms", "0".into())?;
    set(&mut once, "connect/exit_on_failure", "true".into())?;
    if let Ok(s) = zenoh::open(once).wait() {
        return Ok(s);
    }
    eprintln!(
        "{who}: connecting to {endpoints}: not there yet, retrying for up to {CONNECT_RETRY_S} s"
    );
    let mut c = c;
    set(
        &mut c,
        "connect/timeout_ms",
        (CONNECT_RETRY_S * 1000).to_string(),
    )?;
    set(&mut c, "connect/exit_on_failure", "true".into())?;
    set(
        &mut c,
        "connect/retry",
        "{ period_init_ms: 100, period_max_ms: 1000, period_increase_factor: 2 }".into(),
    )?;
    zenoh::open(c).wait().map_err(|e| {
        NetError::Meeting(format!(
            "nothing answered at {endpoints} for {CONNECT_RETRY_S} s ({}): is the node that listens there (--listen) running, and is this its endpoint?",
            without_source_paths(&e.to_string())
        ))
    })
}

/// The in-process router of `auxlayer net` (one node per layer): listens on `listen`,
/// and tells the nodes connected to it about each other (gossip, over these unicast
/// sessions only: multicast scouting stays off), so that they connect to each other.
pub fn hub_config(listen: &str) -> Result<zenoh::Config> {
    let mut c = zenoh_config("router", &[listen.to_string()], &[])?;
    gossip(&mut c)?;
    let rule = format!(
        "[{{ id: \"status\", flows: [\"ingress\"], messages: [\"put\"], rules: [{{ key_expr: \"auxlayer/*/status/**\", freq: {STATUS_INGRESS_HZ} }}] }}]"
    );
    c.insert_json5("downsampling", &rule).map_err(|e| {
        NetError::Config(format!(
            "zenoh configuration downsampling = {rule}: {}",
            without_source_paths(&e.to_string())
        ))
    })?;
    Ok(c)
}

/// The most status messages per second the router takes from one connection (every
/// `auxlayer/<run>/status/**` key together); the rest it drops on arrival, before
/// routing them. A node puts its own status about four times a second, so this passes
/// every genuine one and cuts a flood from an outsider's connection to this rate: the
/// router then spends little on the flood and forwards none of it to the live view or
/// to `watch`. A node spaces its last status ("done") at least [`STATUS_SPACING`]
/// after the one before, so that the limit never drops it.
pub const STATUS_INGRESS_HZ: f64 = 40.0;

/// The least wall time between two status messages of a node (see
/// [`STATUS_INGRESS_HZ`]), with a margin of a quarter for the clocks' scheduling.
pub const STATUS_SPACING: std::time::Duration =
    std::time::Duration::from_micros((1.25e6 / STATUS_INGRESS_HZ) as u64);

/// A node of `auxlayer net` (one node per layer): a peer that connects to the router at
/// `hub`, listens on a free loopback port, and connects directly to every other node it
/// hears of from the router. A message between two nodes then takes one TCP hop, not two
/// through the router (the router still serves the live view and `auxlayer watch`).
pub fn node_config(hub: &str) -> Result<zenoh::Config> {
    let mut c = zenoh_config("peer", &["tcp/127.0.0.1:0".to_string()], &[hub.to_string()])?;
    gossip(&mut c)?;
    Ok(c)
}

pub(super) fn gossip(c: &mut zenoh::Config) -> Result<()> {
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
        c.insert_json5(k, v).map_err(|e| {
            NetError::Config(format!(
                "zenoh configuration {k} = {v}: {}",
                without_source_paths(&e.to_string())
            ))
        })?;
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
pub fn fits_in_a_message(sc: &Scenario, net: &NetworkConfig) -> Result<()> {
    let samples = if sc.trigger.is_per_agent() {
        1
    } else {
        sc.agents()
    };
    let largest = if net.attack == crate::config::AttackMode::Relay {
        samples.max(crate::tamper::attacked_links(sc).len())
    } else {
        samples
    };
    if largest > MAX_VALUES {
        return Err(NetError::Config(format!(
            "a message of this run carries up to {largest} values; one zenoh message (64 KiB, not fragmented by the low-latency transport) holds at most {MAX_VALUES}"
        )));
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
    /// Answers queries for a start time chosen before (a physical node resumed from its
    /// log: the run's clock goes on).
    ServeFrom(u64),
    /// Asks for it until answered (the other nodes started by hand).
    Query,
}

/// Waits until every publisher has a matching subscriber (so that the initial samples
/// are not lost), at most `limit`.
pub(crate) fn wait_matched(
    pubs: &[(&zenoh::pubsub::Publisher<'_>, String)],
    limit: Duration,
) -> Result<()> {
    let t0 = std::time::Instant::now();
    for (p, key) in pubs {
        loop {
            let m = p
                .matching_status()
                .wait()
                .map_err(NetError::zenoh("matching status"))?;
            if m.matching() {
                break;
            }
            if t0.elapsed() > limit {
                return Err(NetError::Meeting(format!(
                    "no subscriber for {key} after {:.0} s: is the node that receives it running and connected?",
                    limit.as_secs_f64()
                )));
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }
    Ok(())
}

/// How a node checks the start time it is given by a query.
#[derive(Debug, Clone, Copy)]
pub struct StartAuth<'a> {
    /// The master key: the answer must carry the tag of the run's start key
    /// ([`MasterKey::start_key`]) when `required`, and the physical node tags its answer
    /// with it.
    pub master: Option<&'a MasterKey>,
    /// Whether the answer must be tagged (`[network] authenticate` and a key).
    pub required: bool,
    /// The run's length in wall time, seconds: a start so far in the past that the run
    /// would be over is refused.
    pub wall_s: f64,
}

/// How long a node asking for the start time keeps going when every answer it gets is
/// refused, seconds.
pub const START_REFUSED_S: u64 = 10;

/// The farthest in the future a start time may lie: the physical node chooses one 0.3 s
/// ahead of its clock, the clocks of a deployment agree within seconds.
pub const MAX_START_AHEAD_S: f64 = 60.0;

/// Checks an answer to the start query at wall time `now` (ns): its tag when required,
/// and a start time neither more than [`MAX_START_AHEAD_S`] ahead nor so far behind that
/// the run would be over (an outsider's answer hung a node, or raced it to a wrong state).
pub fn check_start(b: &[u8], run: &str, now: u64, auth: &StartAuth<'_>) -> Result<u64> {
    let refuse = |why: String| Err(NetError::Meeting(why));
    let ns = match (b.len(), auth.master) {
        (40, Some(m)) if m.start_key(run).verify(b) => &b[..8],
        (40, Some(_)) => return refuse("its tag does not verify (another key, or forged)".into()),
        (8, _) if !auth.required => b,
        (8, _) => return refuse("it carries no tag and this run authenticates".into()),
        (40, None) => &b[..8],
        (n, _) => return refuse(format!("{n} bytes, not a start time")),
    };
    let ns = u64::from_le_bytes(ns.try_into().expect("8 bytes"));
    let ahead = (ns as f64 - now as f64) * 1e-9;
    if ahead > MAX_START_AHEAD_S {
        return refuse(format!(
            "a start {ahead:.1} s ahead of this node's clock (at most {MAX_START_AHEAD_S} s)"
        ));
    }
    if -ahead > auth.wall_s + 1.0 {
        return refuse(format!(
            "a start {:.1} s in the past: the run ({:.1} s of wall time) would be over",
            -ahead, auth.wall_s
        ));
    }
    Ok(ns)
}

/// Agrees on the shared start time as `start` says (see [`Start`]).
pub(crate) fn agree(
    start: Start,
    role: Role,
    keys: &Keys,
    session: &zenoh::Session,
    startup: f64,
    auth: StartAuth<'_>,
) -> Result<(u64, Option<zenoh::query::Queryable<()>>)> {
    match start {
        Start::At(ns) => Ok((ns, None)),
        Start::Handshake { ready, start } => {
            ready
                .send((role, startup))
                .map_err(|_| NetError::Abandoned("the run was abandoned".into()))?;
            let ns = start.recv().map_err(|_| {
                NetError::Abandoned("the run was abandoned before it started".into())
            })?;
            Ok((ns, None))
        }
        Start::Serve | Start::ServeFrom(_) => {
            let ns = match start {
                Start::ServeFrom(ns) => ns,
                _ => now_ns() + 300_000_000,
            };
            let key = keys.start();
            let answer = match auth.master {
                Some(m) => m.start_key(keys.run()).seal_bytes(&ns.to_le_bytes()),
                None => ns.to_le_bytes().to_vec(),
            };
            let q = session
                .declare_queryable(key.clone())
                .callback(move |query| {
                    let _ = query.reply(query.key_expr().clone(), answer.clone()).wait();
                })
                .wait()
                .map_err(NetError::zenoh("declaring the start queryable"))?;
            Ok((ns, Some(q)))
        }
        Start::Query => {
            let key = keys.start();
            let t0 = std::time::Instant::now();
            let mut refused = 0u64;
            loop {
                let replies = session
                    .get(key.clone())
                    .timeout(Duration::from_millis(500))
                    .wait()
                    .map_err(NetError::zenoh("asking for the start time"))?;
                while let Ok(r) = replies.recv() {
                    if let Ok(s) = r.result() {
                        match check_start(&s.payload().to_bytes(), keys.run(), now_ns(), &auth) {
                            Ok(ns) => return Ok((ns, None)),
                            Err(e) => {
                                refused += 1;
                                if refused == 1 {
                                    eprintln!("{}: refused an answer on {key}: {e}", role.name());
                                }
                            }
                        }
                    }
                }
                // Answers came, and every one was refused: after a while that is the
                // physical node answering with another key, not an outsider racing it.
                if refused > 0 && t0.elapsed() > Duration::from_secs(START_REFUSED_S) {
                    return Err(NetError::Meeting(format!(
                        "every answer on {key} for {START_REFUSED_S} s was refused ({refused} answers; the first: see above): the physical node answers with another master key (give every node the same --key file), or only an outsider answers"
                    )));
                }
                if t0.elapsed() > Duration::from_secs(60) {
                    return Err(NetError::Meeting(format!(
                        "no answer on {key} after 60 s: is the physical node running?"
                    )));
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        }
    }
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
