//! ROS 2 over rmw_zenoh for the layer nodes (`--ros2`, `[network] ros2`): a node also
//! publishes what its feed carries (`crate::feed`: its recorded rows and sent events)
//! as ROS 2 topics, on its own zenoh session, in rmw_zenoh's format
//! (`auxlayer_ros::rmw`): a node token, a publisher token and a data key per channel,
//! and a 33-byte attachment on every put. The channels and their CDR bytes are those of
//! the MCAP recording and of the live Foxglove server (`auxlayer_ros::live`), the
//! topics under `[network] ros2.namespace` (`docs/NETWORK.md`).
//!
//! The node's own feed message is taken by a subscriber of this session (local only),
//! which hands the bytes to a bounded queue; a thread of its own encodes and puts them,
//! so neither the tick loop nor the middleware waits for the ROS 2 side. The source
//! timestamp of a message is the wall time its row stands for (the run's start plus
//! its run time over the time scale), so that a ROS 2 subscriber sees the run's own
//! clock, not the feed's quarter-second bursts.

use crate::config::Ros2Config;
use crate::error::{NetError, Result};
use crate::feed::{Feed, Layout};
use auxlayer_core::Layer;
use auxlayer_ros::live::{LiveChannels, Outgoing, Shape};
use auxlayer_ros::rmw::{PublisherState, Qos, Token};
use auxlayer_ros::LogClock;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc;
use std::sync::Arc;
use std::thread::JoinHandle;
use zenoh::qos::CongestionControl;
use zenoh::Wait;

/// Feed messages waiting for the thread; beyond, they are dropped (and counted).
const QUEUE: usize = 64;

/// How long the physical node with external robots waits for every robot's first
/// report before it goes on to agree the start, seconds of wall time.
pub const FIRST_REPORTS_S: u64 = 30;

/// The ROS 2 node name of a layer node.
pub fn node_name(layer: Layer) -> String {
    format!("auxlayer_{}", layer.name())
}

/// The shape of the rows of a feed layout.
pub fn shape_of(l: &Layout) -> Shape {
    Shape {
        agents: l.agents,
        internal: l.internal,
        extra: l.extra.clone(),
        robots: l.robots,
    }
}

/// One ROS 2 publisher: its zenoh publisher, its token and its rmw state.
struct Ros2Pub {
    zenoh: zenoh::pubsub::Publisher<'static>,
    state: PublisherState,
    _token: zenoh::liveliness::LivelinessToken,
}

/// What the ROS 2 side of a node did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Ros2Counts {
    /// Messages put.
    pub messages: u64,
    /// Feed messages dropped (the queue was full, or they did not decode).
    pub dropped: u64,
}

/// The ROS 2 side of a layer node; dropping it publishes what is still queued and
/// withdraws the tokens.
pub struct Ros2Side {
    tx: mpsc::SyncSender<Option<Vec<u8>>>,
    thread: Option<JoinHandle<u64>>,
    dropped: Arc<AtomicU64>,
    _sub: zenoh::pubsub::Subscriber<()>,
    /// The liveliness token of the node.
    pub node_token: String,
    /// External robots (the physical node with `network.ros2.robots = "external"`).
    pub robots: Option<crate::ros2_robots::RobotLink>,
    /// Where `robots.json` goes.
    log_dir: Option<std::path::PathBuf>,
}

/// The publishers of `layer`'s channels, declared on `session` with their tokens.
fn declare(
    session: &zenoh::Session,
    cfg: &Ros2Config,
    node: &Token,
    live: &LiveChannels,
    layer: Layer,
) -> Result<Vec<Option<Ros2Pub>>> {
    let mut pubs: Vec<Option<Ros2Pub>> = live.specs().iter().map(|_| None).collect();
    // With external robots the poses are the robots' own topics: the node reads them.
    let own = live
        .of_layer(layer)
        .into_iter()
        .filter(|&ch| !(cfg.external_robots() && live.specs()[ch].topic.starts_with("/robot")));
    for (id, ch) in own.enumerate() {
        let spec = &live.specs()[ch];
        let topic = auxlayer_ros::rmw::qualified_topic(&cfg.namespace, &spec.topic[1..])
            .map_err(|e| NetError::Config(format!("ROS 2: {e}")))?;
        let state = PublisherState::new(
            node,
            id as u64 + 1,
            &topic,
            &spec.message,
            cfg.distro(),
            Qos::ROS_DEFAULT,
        )
        .map_err(|e| NetError::Config(format!("ROS 2: {e}")))?;
        let zenoh = session
            .declare_publisher(state.data_key.clone())
            // Blocking only this side's own thread, never the tick loop: a subscriber
            // that falls behind loses nothing.
            .congestion_control(CongestionControl::Block)
            .wait()
            .map_err(NetError::zenoh("declaring a publisher"))?;
        let token = session
            .liveliness()
            .declare_token(state.token.key())
            .wait()
            .map_err(NetError::zenoh("declaring a publisher's liveliness token"))?;
        pubs[ch] = Some(Ros2Pub {
            zenoh,
            state,
            _token: token,
        });
    }
    Ok(pubs)
}

/// The messages of one feed message, in time order (events up to a row before it).
pub fn messages_of(live: &LiveChannels, feed: &Feed, layer: Layer, out: &mut Vec<Outgoing>) {
    let clock = LogClock::Wall {
        start_ns: feed.start_ns,
        time_scale: feed.time_scale,
    };
    let mut events = feed.events.iter().peekable();
    for r in &feed.rows {
        while let Some(&e) = events.next_if(|e| e.0 <= r[0]) {
            out.extend(live.event(layer, e, clock));
        }
        live.row(layer, r, clock, out);
    }
    for &e in events {
        out.extend(live.event(layer, e, clock));
    }
}

/// Starts the ROS 2 side of the node of `layer` of `sc` on `session`, publishing what
/// the node puts on its feed key `feed_key`.
pub fn start(
    session: &zenoh::Session,
    cfg: &Ros2Config,
    sc: &auxlayer::Scenario,
    layer: Layer,
    feed_key: String,
    robot_timeout: f64,
) -> Result<Ros2Side> {
    let zid = session.zid().to_string();
    let node = Token::node(cfg.domain, &zid, 0, &cfg.namespace, &node_name(layer))
        .map_err(|e| NetError::Config(format!("ROS 2: {e}")))?;
    let node_token = session
        .liveliness()
        .declare_token(node.key())
        .wait()
        .map_err(NetError::zenoh("declaring the node's liveliness token"))?;
    let live = LiveChannels::new(shape_of(&Layout::of(sc)));
    let mut pubs = declare(session, cfg, &node, &live, layer)?;
    let robots = if cfg.external_robots() && layer == Layer::Physical {
        let first_id = pubs.iter().flatten().count() as u64 + 1;
        let link =
            crate::ros2_robots::RobotLink::start(session, cfg, sc, &node, first_id, robot_timeout)?;
        // The first reports fix the robots' start: the run does not begin without them.
        link.wait_first_reports(std::time::Duration::from_secs(FIRST_REPORTS_S))?;
        Some(link)
    } else {
        None
    };
    let (tx, rx) = mpsc::sync_channel::<Option<Vec<u8>>>(QUEUE);
    let dropped = Arc::new(AtomicU64::new(0));
    let d2 = dropped.clone();
    let thread = std::thread::spawn(move || {
        let _node_token = node_token;
        let mut out = Vec::new();
        let mut messages = 0;
        while let Ok(Some(bytes)) = rx.recv() {
            let Some(feed) = Feed::decode(&bytes)
                .ok()
                .filter(|f| f.well_formed() && f.layer() == Some(layer))
            else {
                d2.fetch_add(1, Ordering::Relaxed);
                continue;
            };
            if shape_of(&feed.layout) != *live.shape() {
                d2.fetch_add(1, Ordering::Relaxed);
                continue;
            }
            out.clear();
            messages_of(&live, &feed, layer, &mut out);
            for (ch, log_ns, data) in out.drain(..) {
                let Some(p) = pubs[ch].as_mut() else { continue };
                let a = p.state.next_attachment(log_ns.min(i64::MAX as u64) as i64);
                if p.zenoh
                    .put(data)
                    .attachment(a.encode().to_vec())
                    .wait()
                    .is_ok()
                {
                    messages += 1;
                }
            }
        }
        messages
    });
    let tx2 = tx.clone();
    let d3 = dropped.clone();
    let sub = session
        .declare_subscriber(feed_key)
        .allowed_origin(zenoh::sample::Locality::SessionLocal)
        .callback(move |s| {
            if tx2
                .try_send(Some(s.payload().to_bytes().into_owned()))
                .is_err()
            {
                d3.fetch_add(1, Ordering::Relaxed);
            }
        })
        .wait()
        .map_err(NetError::zenoh("subscribing to the node's feed"))?;
    Ok(Ros2Side {
        tx,
        thread: Some(thread),
        dropped,
        _sub: sub,
        node_token: node.key(),
        robots,
        log_dir: None,
    })
}

/// The ROS 2 side of a node, when `[network] ros2` is set and it is a layer node
/// (`layer`; the attacker speaks no ROS 2): publishing what it puts on `feed_key`, with
/// `robots.json` (external robots) in `log_dir`.
pub fn hook_start(
    session: &zenoh::Session,
    net: &crate::config::NetworkConfig,
    sc: &auxlayer::Scenario,
    layer: Option<Layer>,
    feed_key: String,
    log_dir: std::path::PathBuf,
) -> Result<Option<Ros2Side>> {
    match (&net.ros2, layer) {
        (Some(cfg), Some(layer)) => {
            let mut side = start(session, cfg, sc, layer, feed_key, net.robot_timeout)?;
            side.log_dir = Some(log_dir);
            Ok(Some(side))
        }
        _ => Ok(None),
    }
}

impl Ros2Side {
    /// Publishes what is still queued, withdraws the tokens and says what was done.
    pub fn finish(mut self) -> Ros2Counts {
        self.stop()
    }

    fn stop(&mut self) -> Ros2Counts {
        let _ = self.tx.send(None);
        let messages = self.thread.take().map_or(0, |t| t.join().unwrap_or(0));
        if let (Some(r), Some(dir)) = (&self.robots, &self.log_dir) {
            // What the robots reported and were sent (`auxlayer node` prints it).
            let _ = std::fs::write(
                dir.join("robots.json"),
                serde_json::to_string_pretty(&r.counts()).expect("counts serialize"),
            );
        }
        Ros2Counts {
            messages,
            dropped: self.dropped.load(Ordering::Relaxed),
        }
    }
}

impl Drop for Ros2Side {
    fn drop(&mut self) {
        if self.thread.is_some() {
            self.stop();
        }
    }
}
