//! What both launches do with their node threads: start them with one start time
//! (and restart them), join them while the live view redraws, subscribe the view to the
//! nodes' status, run the bare-zenoh probe beside them, and take the median latency the
//! prediction uses.

use crate::error::{NetError, Result};
use crate::live::LiveView;
use crate::runtime::{Start, Status};
use crate::stats::{Latency, NodeStats};
use crate::wire::{now_ns, Keys};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// The median one-way latency of the layers' messages (the attacker's relay left out),
/// in run time: the delay the simulator's prediction uses.
pub(super) fn median_latency_s(stats: &[NodeStats], time_scale: f64) -> f64 {
    let mut all: Vec<f64> = stats
        .iter()
        .filter(|s| s.node != "attacker")
        .flat_map(|s| s.latency_us.iter().copied())
        .collect();
    Latency::of(&mut all).p50 / 1e6 * time_scale
}

/// Joins the node threads; meanwhile, with `view`, redraws the live view on standard
/// error ten times a second.
pub(super) fn join_nodes<T>(
    handles: Vec<std::thread::JoinHandle<T>>,
    view: Option<&Mutex<LiveView>>,
) -> Result<Vec<T>> {
    let mut results = Vec::new();
    let mut shown = 0usize;
    for h in handles {
        while !h.is_finished() {
            std::thread::sleep(Duration::from_millis(100));
            if let Some(view) = view {
                let lines = view.lock().expect("view lock").render();
                let mut err = std::io::stderr();
                use std::io::Write;
                if shown > 0 {
                    let _ = write!(err, "\x1b[{shown}A");
                }
                for l in &lines {
                    let _ = writeln!(err, "\x1b[2K{l}");
                }
                shown = lines.len();
            }
        }
        results.push(
            h.join()
                .map_err(|_| NetError::Panicked("a node thread".into()))?,
        );
    }
    Ok(results)
}

/// Subscribes the live view to the run's status messages through `session`.
pub(super) fn subscribe_view(
    session: &zenoh::Session,
    keys: &Keys,
    view: &Arc<Mutex<LiveView>>,
) -> Result<zenoh::pubsub::Subscriber<()>> {
    let v2 = view.clone();
    session
        .declare_subscriber(keys.status("*"))
        .callback(move |s| {
            if let Ok(st) = serde_json::from_slice::<Status>(&s.payload().to_bytes()) {
                v2.lock().expect("view lock").update(st);
            }
        })
        .wait()
        .map_err(|e| NetError::Config(format!("subscribing to the status: {e}")))
}

/// Starts the bare-zenoh probe beside the nodes (`crate::probe`): a message every 5 ms
/// of wall time for the run's duration, at most 4,000; `None` if its sessions could not
/// open (the summary then has no baseline).
pub(super) fn start_probe(
    a: zenoh::Config,
    b: zenoh::Config,
    keys: &Keys,
    sc: &auxlayer::Scenario,
    net: &crate::config::NetworkConfig,
) -> Option<crate::probe::BareProbe> {
    let wall = sc.t_end / net.time_scale;
    let max = ((wall / 5e-3).ceil() as usize).clamp(1, 4000);
    crate::probe::start(
        a,
        b,
        crate::probe::key(keys.run()),
        Duration::from_millis(5),
        max,
    )
    .ok()
}

/// One node thread of a run: its first life agrees on the start with the others
/// (`Start::Handshake`); with `restart` it stops at that run time, stays down
/// `--downtime`, and starts again from its logs (`Start::At`, resume).
pub(super) struct Job {
    /// The thread's name (the node's).
    pub name: String,
    /// The run time it restarts at.
    pub restart: Option<f64>,
    /// Runs one life: (how it starts, where it stops, whether it resumes).
    pub run: Box<dyn Fn(Start, Option<f64>, bool) -> Result<NodeStats> + Send>,
}

/// What both launches share while their nodes run.
pub(super) struct Launch<'a> {
    /// The sessions of the bare-zenoh probe.
    pub probe: (zenoh::Config, zenoh::Config),
    /// The run's keys.
    pub keys: &'a Keys,
    /// The scenario.
    pub sc: &'a auxlayer::Scenario,
    /// `[network]`.
    pub net: &'a crate::config::NetworkConfig,
    /// The live view, fed by the nodes' status, drawn when `live`.
    pub view: &'a Mutex<LiveView>,
    /// Draw it.
    pub live: bool,
    /// When the command started.
    pub t0: Instant,
    /// How long a restarted node stays down, run seconds.
    pub downtime: f64,
    /// How long to wait for every node to be ready.
    pub ready_limit: Duration,
    /// How far after the last node was ready the run starts.
    pub start_after: Duration,
    /// Each node thread's stack, bytes.
    pub stack: usize,
}

/// What the nodes of a launch gave back.
pub(super) struct Launched {
    /// Every node's counters, in the jobs' order.
    pub stats: Vec<NodeStats>,
    /// The slowest node's start-up, seconds.
    pub startup_s: f64,
    /// Wall seconds from the command's start until every node was ready.
    pub ready_at: f64,
    /// The bare-zenoh baseline.
    pub baseline: Option<crate::probe::Baseline>,
    /// The start time, ns since the UNIX epoch.
    pub start: u64,
}

/// Runs `jobs`, one thread each: waits until all are ready, gives them one start time,
/// runs the probe beside them, and joins them while the live view redraws.
pub(super) fn launch(jobs: Vec<Job>, l: Launch<'_>) -> Result<Launched> {
    let (ready_tx, ready_rx) = mpsc::channel();
    let mut start_txs = Vec::new();
    let start_ns = Arc::new(Mutex::new(0u64));
    let mut handles = Vec::new();
    let scale = l.net.time_scale;
    for job in jobs {
        let (stx, srx) = mpsc::channel();
        start_txs.push(stx);
        let first = Start::Handshake {
            ready: ready_tx.clone(),
            start: srx,
        };
        let start_ns = start_ns.clone();
        let downtime = l.downtime;
        handles.push(
            std::thread::Builder::new()
                .name(job.name.clone())
                .stack_size(l.stack)
                .spawn(move || -> Result<NodeStats> {
                    let stats = (job.run)(first, job.restart, false)?;
                    if job.restart.is_none() {
                        return Ok(stats);
                    }
                    std::thread::sleep(Duration::from_secs_f64(downtime / scale));
                    let at = *start_ns.lock().expect("start lock");
                    (job.run)(Start::At(at), None, true)
                })
                .map_err(|e| NetError::Abandoned(format!("cannot start a node thread: {e}")))?,
        );
    }
    drop(ready_tx);
    let mut startup_s: f64 = 0.0;
    for _ in 0..start_txs.len() {
        match ready_rx.recv_timeout(l.ready_limit) {
            Ok((_, s)) => startup_s = startup_s.max(s),
            Err(_) => break,
        }
    }
    let ready_at = l.t0.elapsed().as_secs_f64();
    let start = now_ns() + l.start_after.as_nanos() as u64;
    *start_ns.lock().expect("start lock") = start;
    for tx in &start_txs {
        let _ = tx.send(start);
    }
    drop(start_txs);
    let probe = start_probe(l.probe.0, l.probe.1, l.keys, l.sc, l.net);
    let results = join_nodes(handles, l.live.then_some(l.view))?;
    let baseline = probe.and_then(|p| p.finish().ok());
    let mut stats = Vec::new();
    for r in results {
        stats.push(r?);
    }
    Ok(Launched {
        stats,
        startup_s,
        ready_at,
        baseline,
        start,
    })
}
