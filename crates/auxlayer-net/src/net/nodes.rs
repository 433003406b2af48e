//! What both launches do with their node threads: join them while the live view
//! redraws, subscribe the view to the nodes' status, run the bare-zenoh probe beside
//! them, and take the median latency the prediction uses.

use crate::error::{NetError, Result};
use crate::live::LiveView;
use crate::runtime::Status;
use crate::stats::{Latency, NodeStats};
use crate::wire::Keys;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use zenoh::Wait;

/// The median one-way latency of the layers' messages (the attacker's relay left out),
/// in run time: the delay the simulator's prediction uses.
pub(super) fn median_latency_s(stats: &[NodeStats], time_scale: f64) -> f64 {
    let mut all: Vec<f64> = stats
        .iter()
        .filter(|s| s.node != "attacker")
        .flat_map(|s| s.latency_us.iter().copied())
        .collect();
    Latency::of(&mut all).p50 * 1e-6 * time_scale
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
