//! The one zenoh driver of every node: it opens the session, declares what the node's
//! [`Port`] subscribes to and publishes on, waits for its subscribers, agrees on the
//! start, and then runs the port on the wall clock: messages are handed to the port as
//! they arrive, on the zenoh thread that read them (no hand-over to another thread: that
//! wake-up was a large part of the latency), the ticks come on the run's clock, and
//! what the port hands back is published. At the end it writes the node's counters and
//! final figures (with those of an earlier life after a restart).

use super::files::*;
use super::lives::*;
use super::session::*;
use crate::auth::MasterKey;
use crate::error::{NetError, Result};
use crate::port::{Arrival, Clock, Flow, Lines, Port, Put, To, Urgency};
use crate::stats::NodeStats;
use crate::wire::{now_ns, Keys};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

/// How a driver runs a port: where, with whom, from when.
pub struct Drive {
    /// The zenoh session's configuration.
    pub zenoh: zenoh::Config,
    /// The run's key expressions.
    pub keys: Keys,
    /// How the start time is agreed.
    pub start: Start,
    /// The master key, with which the start time is checked (and served).
    pub master: Option<MasterKey>,
    /// Whether the start time must carry the master key's tag.
    pub authenticate: bool,
    /// `[network] time_scale`.
    pub time_scale: f64,
    /// The run's length, run seconds.
    pub t_end: f64,
    /// The run's log folder; the node writes into `<log_dir>/<name>/`.
    pub log_dir: PathBuf,
    /// Stop (as if the process died) at this run time.
    pub stop_at: Option<f64>,
    /// Resume from the node's own logs (a restart).
    pub resume: bool,
    /// How long to wait for the subscribers of the node's first messages.
    pub match_limit: Duration,
}

/// How long a peer's status may be silent at the end of a run (wall seconds) before the
/// peer counts as gone: it publishes one about four times a second while it runs.
pub(crate) const PEER_SILENT_S: f64 = 2.0;

/// When the peer's status was last heard.
#[derive(Debug, Clone, Default)]
struct PeerSeen {
    /// Wall time, ns (0: never).
    at_ns: u64,
    /// The message (JSON [`crate::record::Status`]), parsed at the end.
    last: Vec<u8>,
}

/// How long a node that is the router stays up after its last status (wall time): the
/// other nodes' last statuses, spaced by `STATUS_SPACING` after their last tick, and the
/// attacker's, which relays 0.2 s more, pass through it meanwhile.
pub(crate) const ROUTER_LINGER: Duration = Duration::from_millis(1000);

/// Whether a session of configuration `c` is a zenoh router (it listens for the run).
pub(crate) fn is_router(c: &zenoh::Config) -> bool {
    c.get_json("mode")
        .is_ok_and(|m| m.trim_matches('"') == "router")
}

/// The largest message a node takes (one batch of zenoh's low-latency transport).
pub(crate) const MAX_MESSAGE: usize = 65_535;

/// The most bytes a node keeps of what arrives before its start.
pub(crate) const PENDING_BYTES: usize = 16 << 20;

/// What arrives before the start (while the start is agreed): a queue that the node
/// takes first once it runs. It is bounded (anyone can publish on the node's keys before
/// the run starts: 800 messages of 1 MB were all kept): at most `max` messages and
/// [`PENDING_BYTES`] bytes, none larger than one zenoh batch; the rest is dropped and
/// counted.
pub(crate) struct Pending<S> {
    pub(crate) queue: Vec<(u64, S, String, Vec<u8>)>,
    max: usize,
    bytes: usize,
    /// Messages dropped.
    pub(crate) dropped: u64,
}

impl<S> Pending<S> {
    pub(crate) fn new(max: usize) -> Self {
        Pending {
            queue: Vec::new(),
            max,
            bytes: 0,
            dropped: 0,
        }
    }

    pub(crate) fn put(&mut self, arr: u64, src: S, key: &str, bytes: &[u8]) {
        if bytes.len() > MAX_MESSAGE
            || self.queue.len() >= self.max
            || self.bytes + bytes.len() > PENDING_BYTES
        {
            self.dropped += 1;
        } else {
            self.bytes += bytes.len();
            self.queue.push((arr, src, key.to_string(), bytes.to_vec()));
        }
    }
}

/// The port and what the subscribers' callbacks share with the tick loop.
struct State<P: Port> {
    port: Option<P>,
    /// Set at the start: from then on messages go to the port.
    clock: Option<Clock>,
    /// The run time a message is applied at, at most (the tick due next).
    limit: f64,
    pending: Pending<P::Src>,
    /// What the port answered to messages, for the loop to publish.
    out: Vec<Put>,
    /// Set once the run is over: what arrives later is not the port's (its last status
    /// and its `stats.json` count the same messages).
    closed: bool,
}

struct Shared<P: Port> {
    state: Mutex<State<P>>,
    /// Wakes the loop when the port has something to publish.
    wake: Condvar,
    /// Set with `wake`: the spinning loop reads it without taking the lock.
    has_out: std::sync::atomic::AtomicBool,
}

impl<P: Port> Shared<P> {
    fn lock(&self) -> std::sync::MutexGuard<'_, State<P>> {
        // A callback that panicked holding the lock leaves the port as it was: the run
        // goes on with it rather than every other thread panicking too.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn arrive(&self, arr: u64, src: P::Src, key: &str, bytes: &[u8]) {
        let mut g = self.lock();
        let s = &mut *g;
        if s.closed {
            return;
        }
        match (s.clock, s.port.as_mut()) {
            (Some(clock), Some(port)) => {
                let m = Arrival {
                    src,
                    key,
                    bytes,
                    t: clock.t(arr),
                    limit: s.limit,
                    now_ns: now_ns(),
                };
                port.handle(m, &mut s.out);
                if !s.out.is_empty() {
                    self.has_out
                        .store(true, std::sync::atomic::Ordering::Release);
                    self.wake.notify_one();
                }
            }
            (None, _) => s.pending.put(arr, src, key, bytes),
            (Some(_), None) => {}
        }
    }
}

/// The node's publishers, by [`To::Pub`] index, and its session for [`To::Key`].
struct Outlets<'a> {
    session: &'a zenoh::Session,
    pubs: Vec<zenoh::pubsub::Publisher<'a>>,
}

impl Outlets<'_> {
    fn put(&self, p: Put) -> Result<()> {
        match p.to {
            To::Pub(i) => self.pubs[i]
                .put(p.bytes)
                .wait()
                .map_err(NetError::zenoh("publishing")),
            To::Key(k) => self
                .session
                .put(k, p.bytes)
                .wait()
                .map_err(NetError::zenoh("publishing")),
        }
    }

    fn put_all(&self, out: &mut Vec<Put>) -> Result<()> {
        for p in out.drain(..) {
            self.put(p)?;
        }
        Ok(())
    }
}

/// Writes a port's log lines.
struct Logs {
    events: Log,
    samples: Log,
}

impl Logs {
    fn write(&mut self, lines: &mut Lines) {
        for l in lines.events.drain(..) {
            self.events.line(&l);
        }
        for l in lines.samples.drain(..) {
            self.samples.line(&l);
        }
        self.events.flush();
    }
}

/// Something that rides on a node's session beside its port (the ROS 2 side of a layer
/// node): started once the node's publishers exist, before the start is agreed; told
/// before and after every tick, with the port; dropped before the session closes.
pub trait Rider<P>: Send {
    /// Before tick `tk` (external robots: their reports into the node).
    fn before_tick(&mut self, port: &mut P, tk: f64) -> Result<()>;
    /// After it (external robots: the commands out).
    fn after_tick(&mut self, port: &mut P);
}

/// No rider.
pub struct Alone;

impl<P> Rider<P> for Alone {
    fn before_tick(&mut self, _: &mut P, _: f64) -> Result<()> {
        Ok(())
    }
    fn after_tick(&mut self, _: &mut P) {}
}

/// Runs `port` to the end of the run (or to `stop_at`); returns its counters, also
/// written to `<log_dir>/<name>/stats.json` with its final figures in `final.json`
/// (both taking in an earlier life after a restart).
pub fn drive<P: Port>(port: P, d: Drive) -> Result<NodeStats> {
    drive_with(port, d, |_, _| Ok(None::<Alone>))
}

/// [`drive`] with a rider, made by `rider` from the node's session and its log folder.
pub fn drive_with<P: Port, R: Rider<P>>(
    port: P,
    d: Drive,
    rider: impl FnOnce(&zenoh::Session, &Path) -> Result<Option<R>>,
) -> Result<NodeStats> {
    let opened = Instant::now();
    let name = port.name().to_string();
    let role = port.role();
    let dir = d.log_dir.join(&name);
    std::fs::create_dir_all(&dir).map_err(NetError::io("create", &dir))?;
    let router = is_router(&d.zenoh);
    let session = super::session::open_session(d.zenoh, &name)?;
    // One node of each name per run: a second deployment with the same run name on the
    // same network would read the first one's messages (and it, this one's).
    let alive = d.keys.alive(&name);
    let exclusive = port.exclusive();
    if exclusive && !d.resume {
        let replies = session
            .liveliness()
            .get(alive.clone())
            .timeout(Duration::from_millis(500))
            .wait()
            .map_err(NetError::zenoh("asking who is alive"))?;
        if replies.recv().is_ok() {
            return Err(NetError::Meeting(format!(
                "another {name} node of run \"{}\" is already on this network ({alive}): two deployments with one run name read each other's messages; give each its own --run, or stop the other",
                d.keys.run()
            )));
        }
    }
    let _alive = if exclusive {
        Some(
            session
                .liveliness()
                .declare_token(alive)
                .wait()
                .map_err(NetError::zenoh("declaring the node's liveliness"))?,
        )
    } else {
        None
    };
    // The folder is this node's now (of a node that claims its name, a second one was
    // refused above).
    if d.resume {
        close_killed_life(&dir)?;
    } else {
        first_life(&dir)?;
    }
    let subscriptions = port.subscriptions(&d.keys);
    let publications = port.publications(&d.keys);
    let schedule = port.schedule();
    let headers = port.headers();
    let must_hear = port.must_hear();
    let peer = port.peer().map(str::to_string);
    let shared = Arc::new(Shared {
        state: Mutex::new(State {
            pending: Pending::new(port.max_pending()),
            port: Some(port),
            clock: None,
            limit: 0.0,
            out: Vec::new(),
            closed: false,
        }),
        wake: Condvar::new(),
        has_out: std::sync::atomic::AtomicBool::new(false),
    });
    let mut subs = Vec::new();
    for s in subscriptions {
        let sh = shared.clone();
        let src = s.src;
        let origin = if s.remote_only {
            zenoh::sample::Locality::Remote
        } else {
            zenoh::sample::Locality::Any
        };
        subs.push(
            session
                .declare_subscriber(s.key)
                .allowed_origin(origin)
                .callback(move |sample| {
                    let arr = now_ns();
                    let bytes = sample.payload().to_bytes();
                    sh.arrive(arr, src, sample.key_expr().as_str(), &bytes);
                })
                .wait()
                .map_err(NetError::zenoh("declaring a subscriber"))?,
        );
    }
    // The peer's status: when it was last heard, and its last message. The callback
    // shares the zenoh threads with the node's samples and anyone can put on the key:
    // it only keeps the bytes (parsed once, at the end).
    let peer_seen = Arc::new(Mutex::new(PeerSeen::default()));
    let mut peer_sub = None;
    if let Some(peer) = &peer {
        let seen = peer_seen.clone();
        peer_sub = Some(
            session
                .declare_subscriber(d.keys.status(peer))
                .allowed_origin(zenoh::sample::Locality::Remote)
                .callback(move |sample| {
                    let bytes = sample.payload().to_bytes();
                    let mut s = seen.lock().unwrap_or_else(|e| e.into_inner());
                    s.at_ns = now_ns();
                    s.last.clear();
                    s.last.extend_from_slice(&bytes);
                })
                .wait()
                .map_err(NetError::zenoh("declaring a subscriber"))?,
        );
    }
    let mut pubs = Vec::new();
    let mut must = Vec::new();
    for p in &publications {
        let b = session.declare_publisher(p.key.clone());
        let b = match p.urgency {
            Urgency::Events => b
                .congestion_control(CongestionControl::Block)
                .priority(Priority::RealTime)
                .express(true),
            Urgency::Links => b
                .congestion_control(CongestionControl::Block)
                .priority(Priority::DataHigh)
                .express(true),
            Urgency::BestEffort => b.congestion_control(CongestionControl::Drop),
        };
        pubs.push(b.wait().map_err(NetError::zenoh("declaring a publisher"))?);
    }
    let mut rider = rider(&session, &dir)?;
    for (i, p) in publications.iter().enumerate() {
        if p.must_match {
            must.push((&pubs[i], p.key.clone()));
        }
    }
    wait_matched(&must, d.match_limit)?;
    drop(must);
    let status_pub = session
        .declare_publisher(d.keys.status(&name))
        .congestion_control(CongestionControl::Drop)
        .wait()
        .map_err(NetError::zenoh("declaring the status publisher"))?;
    let outlets = Outlets {
        session: &session,
        pubs,
    };
    let startup_s = opened.elapsed().as_secs_f64();
    shared
        .lock()
        .port
        .as_mut()
        .expect("the port")
        .stats_mut()
        .startup_s = startup_s;
    let auth = StartAuth {
        master: d.master.as_ref(),
        required: d.authenticate && d.master.is_some(),
        wall_s: d.t_end / d.time_scale,
    };
    // A resumed node keeps the run's clock: the start it agreed on in its first life.
    let start_path = dir.join("start.json");
    let start = match (d.start, d.resume) {
        (Start::Serve, true) => Start::ServeFrom(saved_start(&start_path, d.t_end / d.time_scale)?),
        (Start::Query, true) => Start::At(saved_start(&start_path, d.t_end / d.time_scale)?),
        (s, _) => s,
    };
    let earlier = StartFile::read(&dir).filter(|_| d.resume);
    let (start_ns, _queryable) = agree(start, role, &d.keys, &session, startup_s, auth)?;
    // With the run's horizon, clock rate and tick rate, so that `auxlayer merge` can tell
    // the logs of another configuration; and the node's resumptions.
    let mut start_file = StartFile {
        start_ns,
        t_end: d.t_end,
        time_scale: d.time_scale,
        tick_rate: schedule.paced.then(|| 1.0 / schedule.tick),
        restarts: earlier.map(|e| e.restarts).unwrap_or_default(),
    };
    write_json(&start_path, &start_file)?;
    let clock = Clock {
        start_ns,
        scale: d.time_scale,
    };
    shared
        .lock()
        .port
        .as_mut()
        .expect("the port")
        .started(clock);
    let tick = schedule.tick;
    let mut first_tick = 0u64;
    let mut out = Vec::new();
    let mut lines = Lines::default();
    let mut logs = match &headers {
        Some(h) => {
            if d.resume {
                let samples = last_row(&dir.join("samples.csv"));
                let events = read_rows(&dir.join("events.csv"));
                let now = clock.t(now_ns());
                first_tick = shared.lock().port.as_mut().expect("the port").resume(
                    now,
                    samples.as_deref(),
                    &events,
                )?;
                let resumed_at = first_tick as f64 * tick;
                start_file.restarts.push(Resumption {
                    at: samples
                        .as_ref()
                        .and_then(|r| r.first().copied())
                        .unwrap_or(resumed_at),
                    resumed_at,
                });
                write_json(&start_path, &start_file)?;
            }
            Some(Logs {
                events: Log::open(&dir.join("events.csv"), &h.events, d.resume)?,
                samples: Log::open(&dir.join("samples.csv"), &h.samples, d.resume)?,
            })
        }
        None => None,
    };
    if !d.resume {
        shared
            .lock()
            .port
            .as_mut()
            .expect("the port")
            .begin(now_ns(), &mut out, &mut lines);
        if let Some(l) = logs.as_mut() {
            l.write(&mut lines);
        }
        outlets.put_all(&mut out)?;
    }
    // From here on the callbacks hand what arrives to the port (first what arrived
    // while the start was agreed).
    {
        let mut g = shared.lock();
        let s = &mut *g;
        s.clock = Some(clock);
        s.limit = first_tick as f64 * tick;
        let port = s.port.as_mut().expect("the port");
        for (arr, src, key, bytes) in std::mem::take(&mut s.pending.queue) {
            let m = Arrival {
                src,
                key: &key,
                bytes: &bytes,
                t: clock.t(arr),
                limit: s.limit,
                now_ns: now_ns(),
            };
            port.handle(m, &mut s.out);
        }
        port.stats_mut().dropped_before_start += s.pending.dropped;
        out.append(&mut s.out);
    }
    outlets.put_all(&mut out)?;
    let checkpoints = if d.resume {
        Checkpoints::start(&dir).after_earlier_lives(&dir)
    } else {
        Checkpoints::start(&dir)
    };
    let result = run_ticks(
        &shared,
        &outlets,
        &status_pub,
        &mut logs,
        &mut rider,
        &checkpoints,
        clock,
        schedule,
        first_tick,
        d.stop_at,
    );
    let earlier = checkpoints.earlier().cloned();
    checkpoints.stop();
    if let Some(l) = logs.as_mut() {
        l.events.flush();
        l.samples.flush();
    }
    // A callback under way finishes first (it holds the lock); any later one drops what
    // it got.
    shared.lock().closed = true;
    drop(subs);
    // The last status ("done") once nothing more arrives: it counts what arrived after
    // the last tick too, so that a live view's final rows are the node's `stats.json`.
    if let Ok((true, last_status)) = &result {
        let mut out = Vec::new();
        let st = shared.lock().port.as_mut().expect("the port").status(
            schedule.ticks as f64 * schedule.tick,
            true,
            &mut out,
        );
        outlets.put_all(&mut out)?;
        // The router takes at most STATUS_INGRESS_HZ status messages a second from a
        // connection: the last one, said right after a periodic one, waits its turn
        // instead of being dropped.
        if let Some(wait) = super::session::STATUS_SPACING.checked_sub(last_status.elapsed()) {
            std::thread::sleep(wait);
        }
        publish_status(&status_pub, &whole_run(st, earlier.as_ref()));
    }
    // A node that is the run's router (`auxlayer node ... --listen`) carries the other
    // nodes' messages to `watch`: it stays up a little after its own last status, so
    // that theirs, put at the same horizon or a little later, still get through
    // (docs/NETWORK.md, "When `watch` ends").
    if router && result.as_ref().is_ok_and(|r| r.0) {
        std::thread::sleep(ROUTER_LINGER);
    }
    // A peer killed in the last PEER_SILENT_S of the run was heard too recently to count
    // as gone: the node waits, at most until the peer has been silent that long, for
    // the peer's last status ("done"), and only then judges it (below).
    if peer.is_some() && d.stop_at.is_none() && result.as_ref().is_ok_and(|r| r.0) {
        wait_peer_done(&peer_seen);
    }
    drop(peer_sub);
    // The rider (ROS 2) after the last status: that status carries the feed's last rows,
    // which the rider publishes.
    drop(rider);
    drop(outlets);
    let _ = session.close().wait();
    let completed = result?.0;
    let port = shared.lock().port.take().expect("the port");
    let (stats, fin) = port.finish(completed);
    let stats = write_finals(&dir, stats, fin, d.resume)?;
    if let Some(e) = stats.key_mismatch() {
        return Err(e);
    }
    if must_hear && !d.resume && d.stop_at.is_none() {
        if let Some(e) = stats.heard_nothing() {
            return Err(e);
        }
    }
    if let (Some(peer), true, None) = (&peer, completed, d.stop_at) {
        let s = std::mem::take(&mut *peer_seen.lock().unwrap_or_else(|e| e.into_inner()));
        let silent_s = now_ns().saturating_sub(s.at_ns) as f64 * 1e-9;
        let last = serde_json::from_slice::<crate::record::Status>(&s.last).ok();
        let done = last.as_ref().is_some_and(|st| st.done);
        let t = last.as_ref().map_or(f64::NAN, |st| st.t);
        if s.at_ns > 0 && !done && silent_s > PEER_SILENT_S {
            return Err(NetError::Untrusted {
                node: name,
                reason: format!(
                    "the {peer} node fell silent at t = {t:.3} s (its last status came {silent_s:.1} s of wall time before this node ended, and it never said it was done): it stopped, was killed or lost its connection, and from then on this node ran alone"
                ),
            });
        }
    }
    Ok(stats)
}

/// Waits until the peer's last status says it is done, or the peer has been silent for
/// [`PEER_SILENT_S`] of wall time, or was never heard.
fn wait_peer_done(seen: &Mutex<PeerSeen>) {
    loop {
        {
            let s = seen.lock().unwrap_or_else(|e| e.into_inner());
            let silent_s = now_ns().saturating_sub(s.at_ns) as f64 * 1e-9;
            let done =
                serde_json::from_slice::<crate::record::Status>(&s.last).is_ok_and(|st| st.done);
            if s.at_ns == 0 || done || silent_s > PEER_SILENT_S {
                return;
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The tick loop; returns whether the node completed the run, and when it put its last
/// status. The last tick puts none: the caller puts the final one ("done") once the
/// subscriptions are closed.
#[allow(clippy::too_many_arguments)]
fn run_ticks<P: Port, R: Rider<P>>(
    shared: &Shared<P>,
    outlets: &Outlets<'_>,
    status_pub: &zenoh::pubsub::Publisher<'_>,
    logs: &mut Option<Logs>,
    rider: &mut Option<R>,
    checkpoints: &Checkpoints,
    clock: Clock,
    schedule: crate::port::Schedule,
    first_tick: u64,
    stop_at: Option<f64>,
) -> Result<(bool, Instant)> {
    let tick = schedule.tick;
    let tick_ns = (tick / clock.scale * 1e9) as u64;
    let mut out = Vec::new();
    let mut lines = Lines::default();
    let mut last_status = Instant::now();
    for k in first_tick..=schedule.ticks {
        let tk = k as f64 * tick;
        if stop_at.is_some_and(|s| tk >= s) {
            return Ok((false, last_status));
        }
        let deadline = clock.ns_at(tk);
        wait_until(shared, outlets, deadline)?;
        let done = k == schedule.ticks;
        let mut g = shared.lock();
        let s = &mut *g;
        let port = s.port.as_mut().expect("the port");
        if schedule.paced {
            let late = now_ns().saturating_sub(deadline);
            let stats = port.stats_mut();
            stats.lateness.tick(late, tick_ns);
            if late > tick_ns {
                stats.late_ticks += 1;
            }
        }
        if let Some(r) = rider.as_mut() {
            if let Err(e) = r.before_tick(port, tk) {
                drop(g);
                return Err(e);
            }
        }
        let flow = port.tick(k, tk, now_ns(), &mut out, &mut lines);
        if let Some(r) = rider.as_mut() {
            r.after_tick(port);
        }
        s.limit = tk + tick;
        let status = (flow == Flow::Continue
            && !done
            && (last_status.elapsed() > Duration::from_millis(250) || port.status_due(tk)))
        .then(|| port.status(tk, false, &mut out));
        // With each status, what the life has counted (a node killed mid-run leaves it
        // for its resumption).
        let checkpoint = status.as_ref().and_then(|_| port.checkpoint());
        out.append(&mut s.out);
        drop(g);
        if let Some(l) = logs.as_mut() {
            l.write(&mut lines);
            // With each status the rows too: a node killed then resumes from a row at
            // most a status interval old.
            if status.is_some() {
                l.samples.flush();
            }
        }
        if flow == Flow::Stop {
            return Ok((false, last_status));
        }
        outlets.put_all(&mut out)?;
        checkpoints.put(checkpoint);
        if let Some(st) = status {
            // The router takes at most STATUS_INGRESS_HZ status messages a second
            // from a connection: the last one, said right after a periodic one,
            // waits its turn instead of being dropped.
            if let Some(wait) = super::session::STATUS_SPACING.checked_sub(last_status.elapsed()) {
                std::thread::sleep(wait);
            }
            last_status = Instant::now();
            publish_status(status_pub, &whole_run(st, checkpoints.earlier()));
        }
    }
    Ok((true, last_status))
}

/// How long before a deadline [`wait_until`] stops sleeping and yields the processor in
/// a loop instead: an operating-system sleep ends 0.1 to 2 ms late on a shared machine,
/// more than a tick at high tick rates.
pub(crate) const SPIN_NS: u64 = 300_000;

/// Waits until the wall-clock `deadline` (ns), publishing what the port answers to the
/// messages that arrive meanwhile: sleeps (woken by such an answer) while the deadline
/// is more than [`SPIN_NS`] away, then yields in a loop (the node wakes within a
/// scheduling quantum of the deadline rather than a sleep's overshoot).
fn wait_until<P: Port>(shared: &Shared<P>, outlets: &Outlets<'_>, deadline: u64) -> Result<()> {
    use std::sync::atomic::Ordering;
    let mut out = Vec::new();
    loop {
        if shared.has_out.swap(false, Ordering::Acquire) {
            std::mem::swap(&mut out, &mut shared.lock().out);
            outlets.put_all(&mut out)?;
        }
        let now = now_ns();
        if now >= deadline {
            return Ok(());
        }
        let left = deadline - now;
        if left > SPIN_NS {
            // Under the lock, so that an answer handed over meanwhile is not missed.
            let g = shared.lock();
            if !shared.has_out.load(Ordering::Acquire) {
                let _ = shared
                    .wake
                    .wait_timeout(g, Duration::from_nanos(left - SPIN_NS));
            }
        } else {
            // Spinning: the flag alone, not the lock the subscribers' callbacks take.
            std::thread::yield_now();
        }
    }
}
