//! The bare-zenoh baseline of a networked run: while the nodes run, two sessions of the
//! same kind as the nodes' (configured alike, on the same router) exchange timestamped
//! messages of a sample's size on a key of their own, with the nodes' QoS, and nothing
//! else. Their one-way latency is what zenoh itself takes on this machine at that moment;
//! the summary sets the nodes' event latency beside it as a ratio, a figure that does
//! not move with the machine's speed as an absolute time does.

use crate::error::{NetError, Result};
use crate::stats::Latency;
use crate::wire::now_ns;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

/// The probe's key expression, outside the run's `auxlayer/<run>/**` (a subscriber to the
/// run's messages never sees it): `auxlayer-probe/<run>`.
pub fn key(run: &str) -> String {
    format!("auxlayer-probe/{run}")
}

/// The size of a probe message: a layer-wide sample of a few agents with its tag.
const PROBE_BYTES: usize = 120;

/// A probe running beside the nodes.
pub struct BareProbe {
    stop: Arc<AtomicBool>,
    handle: std::thread::JoinHandle<Result<Vec<f64>>>,
}

/// Starts the probe: sessions `a` and `b` (the nodes' configuration, for the run's
/// router), a message from `a` to `b` on `key` every `period` of wall time, at most
/// `max` of them, until [`BareProbe::finish`].
pub fn start(
    a: zenoh::Config,
    b: zenoh::Config,
    key: String,
    period: Duration,
    max: usize,
) -> Result<BareProbe> {
    let open = |c: zenoh::Config| {
        zenoh::open(c)
            .wait()
            .map_err(|e| NetError::Config(format!("opening a probe session: {e}")))
    };
    let (sa, sb) = (open(a)?, open(b)?);
    let got = Arc::new(Mutex::new(Vec::with_capacity(max)));
    let sub = {
        let got = got.clone();
        sb.declare_subscriber(key.clone())
            .callback(move |s| {
                let now = now_ns();
                let p = s.payload().to_bytes();
                if p.len() >= 8 {
                    let sent = u64::from_le_bytes(p[..8].try_into().expect("8 bytes"));
                    got.lock()
                        .expect("probe lock")
                        .push(now.saturating_sub(sent) as f64 / 1e3);
                }
            })
            .wait()
            .map_err(|e| NetError::Config(format!("declaring the probe subscriber: {e}")))?
    };
    let publisher = sa
        .declare_publisher(key)
        .congestion_control(CongestionControl::Block)
        .priority(Priority::RealTime)
        .express(true)
        .wait()
        .map_err(|e| NetError::Config(format!("declaring the probe publisher: {e}")))?;
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let handle = std::thread::spawn(move || -> Result<Vec<f64>> {
        // Until the subscriber is matched, nothing would arrive.
        let t0 = std::time::Instant::now();
        while !publisher
            .matching_status()
            .wait()
            .map(|m| m.matching())
            .unwrap_or(false)
        {
            if t0.elapsed() > Duration::from_secs(10) || stop2.load(Ordering::Relaxed) {
                break;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        let mut msg = vec![0u8; PROBE_BYTES];
        let mut sent = 0;
        while sent < max && !stop2.load(Ordering::Relaxed) {
            msg[..8].copy_from_slice(&now_ns().to_le_bytes());
            publisher
                .put(msg.clone())
                .wait()
                .map_err(|e| NetError::Config(format!("probe put: {e}")))?;
            sent += 1;
            std::thread::sleep(period);
        }
        // The last messages' arrival.
        std::thread::sleep(Duration::from_millis(20));
        drop(sub);
        let _ = sa.close().wait();
        let _ = sb.close().wait();
        let v = std::mem::take(&mut *got.lock().expect("probe lock"));
        Ok(v)
    });
    Ok(BareProbe { stop, handle })
}

/// What the probe measured.
#[derive(Debug, Clone, Copy)]
pub struct Baseline {
    /// Messages that arrived.
    pub messages: usize,
    /// Their one-way latency, microseconds of wall time.
    pub latency_us: Latency,
}

impl BareProbe {
    /// Stops the probe and returns its latencies.
    pub fn finish(self) -> Result<Baseline> {
        self.stop.store(true, Ordering::Relaxed);
        let mut v = self
            .handle
            .join()
            .map_err(|_| NetError::Panicked("the probe thread".into()))??;
        Ok(Baseline {
            messages: v.len(),
            latency_us: Latency::of(&mut v),
        })
    }
}
