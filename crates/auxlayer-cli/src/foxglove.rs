//! `--foxglove ADDR` of `net` and `watch`: a live Foxglove WebSocket server
//! (`foxglove.sdk.v1`) with the channels of the MCAP recording (`cdr` messages,
//! `ros2msg` schemas: crate `auxlayer-ros`), fed by the layer nodes' feed
//! (`auxlayer_net::feed`) as it arrives. The feed's callback only hands the bytes to a
//! bounded channel; a thread of its own decodes them and logs the messages, so neither the
//! nodes nor the middleware wait for the server or its clients.
//!
//! The channels exist before the server takes its first client: `net` knows them from
//! the scenario; `watch` learns them from the first feed message and only then starts
//! the server (the port is held from the start). A channel added while a client is
//! connected is advertised to it before the server has recorded that it did, so the
//! client's subscription can come back "unknown channel" and the channel stays silent
//! for it (about one run in eight on a busy 2-core machine); a client that connects after
//! the channels exist is advertised them before its subscriptions are read.

use anyhow::Result;
use auxlayer_net::feed::{Feed, FeedSink, Layout};
use auxlayer_ros::live::{ChannelSpec, LiveChannels, Outgoing, Shape};
use auxlayer_ros::LogClock;
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc;
use std::sync::Arc;
use std::thread::JoinHandle;

/// Feed messages waiting for the server's thread; beyond, they are dropped (and counted).
const QUEUE: usize = 256;

/// `HOST:PORT` (port 0: any free port).
pub fn parse_addr(addr: &str) -> Result<(String, u16)> {
    let expected = "expected HOST:PORT, e.g. 127.0.0.1:8765 (port 0: any free port)";
    let Some((host, port)) = addr.rsplit_once(':') else {
        crate::usage!("--foxglove {addr:?}: {expected}");
    };
    let host = host.trim_start_matches('[').trim_end_matches(']');
    if host.is_empty() {
        crate::usage!("--foxglove {addr:?}: the host is missing; {expected}");
    }
    let Ok(port) = port.parse::<u16>() else {
        crate::usage!("--foxglove {addr:?}: {port:?} is not a port (0 to 65535); {expected}");
    };
    Ok((host.to_string(), port))
}

/// The most messages queued for one client (beyond, the oldest are dropped): a feed
/// message of the layer nodes comes as a burst of a quarter second's rows times the
/// channels, and a client must be able to fall a few bursts behind. About 256 MB of
/// arrays at most, between 1,024 and 65,536 messages; 16,384 while the shape is unknown.
pub fn backlog(shape: Option<&Shape>) -> usize {
    match shape {
        Some(s) => ((256 << 20) / (8 * (s.agents + 8))).clamp(1024, 65_536),
        None => 16_384,
    }
}

/// What the server did, for the command's last lines.
#[derive(Debug, Clone, Copy, Default)]
pub struct Served {
    /// Messages logged to the channels.
    pub messages: u64,
    /// Feed messages dropped: the queue was full, or they did not fit the channels.
    pub dropped: u64,
}

impl Served {
    /// The command's last line on the server. The count is of the messages logged to
    /// the channels, not of what reached a client: the server sends each one to the
    /// clients subscribed to its channel at that moment (one subscribed late, or to
    /// fewer channels, gets fewer; two clients get one copy each).
    pub fn line(&self) -> String {
        format!(
            "foxglove: {} messages logged to the channels (each sent to the clients subscribed to its channel then), {} feed messages dropped",
            self.messages, self.dropped
        )
    }
}

/// A running server (or one that starts with the first feed message) and the thread
/// that feeds it.
pub struct LiveServer {
    tx: mpsc::SyncSender<Option<Vec<u8>>>,
    dropped: Arc<AtomicU64>,
    thread: JoinHandle<Publisher>,
    server: Option<foxglove::WebSocketServerHandle>,
    /// The address it listens on (or will), `ws://HOST:PORT`.
    pub url: String,
}

/// A server to start once the channels are known: where, and the port held till then.
struct Pending {
    host: String,
    port: u16,
    held: std::net::TcpListener,
    url: String,
}

fn serve(
    ctx: &Arc<Context>,
    host: &str,
    port: u16,
    backlog: usize,
) -> Result<foxglove::WebSocketServerHandle> {
    WebSocketServer::new()
        .name(concat!("auxlayer ", env!("CARGO_PKG_VERSION")))
        .message_backlog_size(backlog)
        .bind(host.to_string(), port)
        .context(ctx)
        .start_blocking()
        .map_err(|e| anyhow::anyhow!("--foxglove {host}:{port}: cannot serve there: {e}"))
}

fn channels(ctx: &Arc<Context>, live: &LiveChannels) -> Result<Vec<Arc<RawChannel>>> {
    live.specs()
        .iter()
        .map(|s: &ChannelSpec| {
            ChannelBuilder::new(&s.topic)
                .message_encoding(ChannelSpec::ENCODING)
                .schema(Schema::new(
                    s.message.name,
                    ChannelSpec::SCHEMA_ENCODING,
                    s.message.ros2msg().into_bytes(),
                ))
                .metadata(s.metadata.clone())
                .context(ctx)
                .build_raw()
                .map_err(|e| anyhow::anyhow!("the Foxglove channel {}: {e}", s.topic))
        })
        .collect()
}

fn shape_of(l: &Layout) -> Shape {
    Shape {
        agents: l.agents,
        internal: l.internal,
        extra: l.extra.clone(),
        robots: l.robots,
    }
}

/// The server's thread: advertises the channels (at once when the shape is known, else
/// from the first feed message) and logs every row and event it is handed.
struct Publisher {
    ctx: Arc<Context>,
    live: Option<(LiveChannels, Vec<Arc<RawChannel>>)>,
    out: Vec<Outgoing>,
    messages: u64,
    /// `watch`: the server to start once the channels exist.
    pending: Option<Pending>,
    /// The server it started.
    started: Option<foxglove::WebSocketServerHandle>,
}

impl Publisher {
    fn advertise(&mut self, shape: Shape) -> Result<()> {
        let backlog = backlog(Some(&shape));
        let live = LiveChannels::new(shape);
        let chans = channels(&self.ctx, &live)?;
        self.live = Some((live, chans));
        if let Some(p) = self.pending.take() {
            drop(p.held);
            self.started = Some(serve(&self.ctx, &p.host, p.port, backlog)?);
            eprintln!("foxglove: serving {}", p.url);
        }
        Ok(())
    }

    /// Logs one feed message; false if it does not fit the advertised channels.
    fn take(&mut self, bytes: &[u8]) -> bool {
        let Ok(feed) = Feed::decode(bytes) else {
            return false;
        };
        let Some(layer) = feed.layer().filter(|_| feed.well_formed()) else {
            return false;
        };
        if self.live.is_none() {
            if let Err(e) = self.advertise(shape_of(&feed.layout)) {
                eprintln!("foxglove: {e}");
                return false;
            }
        }
        let Some((live, chans)) = &self.live else {
            return false;
        };
        if *live.shape() != shape_of(&feed.layout) {
            return false;
        }
        let clock = LogClock::Wall {
            start_ns: feed.start_ns,
            time_scale: feed.time_scale,
        };
        self.out.clear();
        let mut events = feed.events.iter().peekable();
        for r in &feed.rows {
            // Events up to the row first, so that messages come in time order.
            while let Some(&e) = events.next_if(|e| e.0 <= r[0]) {
                self.out.extend(live.event(layer, e, clock));
            }
            live.row(layer, r, clock, &mut self.out);
        }
        for &e in events {
            self.out.extend(live.event(layer, e, clock));
        }
        for (ch, log_time, data) in self.out.drain(..) {
            chans[ch].log_with_meta(&data, PartialMetadata::with_log_time(log_time));
            self.messages += 1;
        }
        true
    }
}

impl LiveServer {
    /// Starts the server on `addr` (`HOST:PORT`). With `shape` (`net`), the channels are
    /// advertised and the server serves at once; without (`watch`), the port is held and
    /// the server starts when the first feed message has made the channels (it prints
    /// `foxglove: serving URL` then).
    pub fn start(addr: &str, shape: Option<Shape>) -> Result<Self> {
        let (host, port) = parse_addr(addr)?;
        let ctx = Context::new();
        let mut publisher = Publisher {
            ctx: ctx.clone(),
            live: None,
            out: Vec::new(),
            messages: 0,
            pending: None,
            started: None,
        };
        let (server, url) = match shape {
            Some(s) => {
                let b = backlog(Some(&s));
                publisher.advertise(s)?;
                let server = serve(&ctx, &host, port, b)?;
                let url = format!("ws://{host}:{}", server.port());
                (Some(server), url)
            }
            None => {
                let held = std::net::TcpListener::bind((host.as_str(), port))
                    .map_err(|e| anyhow::anyhow!("--foxglove {addr}: cannot serve there: {e}"))?;
                let port = held.local_addr()?.port();
                let url = format!("ws://{host}:{port}");
                publisher.pending = Some(Pending {
                    host: host.clone(),
                    port,
                    held,
                    url: url.clone(),
                });
                (None, url)
            }
        };
        // `None` ends the thread (a sink may outlive the run inside the middleware).
        let (tx, rx) = mpsc::sync_channel::<Option<Vec<u8>>>(QUEUE);
        let dropped = Arc::new(AtomicU64::new(0));
        let d2 = dropped.clone();
        let thread = std::thread::spawn(move || {
            while let Ok(Some(bytes)) = rx.recv() {
                if !publisher.take(&bytes) {
                    d2.fetch_add(1, Ordering::Relaxed);
                }
            }
            publisher
        });
        Ok(LiveServer {
            tx,
            dropped,
            thread,
            server,
            url,
        })
    }

    /// Where the feed goes: a bounded queue to the server's thread, never waited on.
    pub fn sink(&self) -> FeedSink {
        let tx = self.tx.clone();
        let dropped = self.dropped.clone();
        FeedSink(Arc::new(move |bytes: &[u8]| {
            if tx.try_send(Some(bytes.to_vec())).is_err() {
                dropped.fetch_add(1, Ordering::Relaxed);
            }
        }))
    }

    /// Logs what is still queued, then stops the server (feed messages handed to a sink
    /// afterwards are dropped).
    pub fn finish(self) -> Served {
        let LiveServer {
            tx,
            dropped,
            thread,
            server,
            ..
        } = self;
        let _ = tx.send(None);
        let (messages, started) = match thread.join() {
            Ok(p) => (p.messages, p.started),
            Err(_) => (0, None),
        };
        for s in server.into_iter().chain(started) {
            s.stop().wait_blocking();
        }
        Served {
            messages,
            dropped: dropped.load(Ordering::Relaxed),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The count is of what was logged to the channels, which is the recording's total:
    /// the line says so, and does not call it the messages served to a client.
    #[test]
    fn the_last_line_says_the_count_is_of_messages_logged_to_the_channels() {
        let l = Served {
            messages: 54_733,
            dropped: 2,
        }
        .line();
        assert_eq!(
            l,
            "foxglove: 54733 messages logged to the channels (each sent to the clients subscribed to its channel then), 2 feed messages dropped"
        );
        assert!(!l.contains("served"), "{l}");
    }

    #[test]
    fn addresses_are_host_and_port() {
        assert_eq!(
            parse_addr("127.0.0.1:8765").unwrap(),
            ("127.0.0.1".into(), 8765)
        );
        assert_eq!(parse_addr("[::1]:0").unwrap(), ("::1".into(), 0));
        assert_eq!(
            parse_addr("localhost:9000").unwrap(),
            ("localhost".into(), 9000)
        );
        for bad in ["8765", ":8765", "host:", "host:65536", "host:-1"] {
            assert!(parse_addr(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_backlog_holds_bursts_within_a_memory_bound() {
        let shape = |agents| Shape {
            agents,
            internal: 1,
            extra: vec![],
            robots: false,
        };
        assert_eq!(backlog(Some(&shape(3))), 65_536);
        assert_eq!(backlog(Some(&shape(100_000))), 1024);
        assert_eq!(backlog(None), 16_384);
    }
}
