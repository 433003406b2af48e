//! What every run of `auxlayer net` does before its nodes start ([`Prepared`]) and
//! after they end ([`outcome`]), whichever the split.

use super::nodes::*;
use super::options::*;
use super::summary::*;
use crate::auth::MasterKey;
use crate::config::NetworkConfig;
use crate::error::Result;
use crate::node::tick_period;
use crate::stats::NodeStats;
use crate::wire::Keys;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

/// What every run needs before its nodes start: the scenario, `[network]`, the keys,
/// the master key, the claimed output directory and a clean log folder.
pub(super) struct Prepared {
    pub sc: Arc<auxlayer::Scenario>,
    pub net: NetworkConfig,
    pub keys: Keys,
    pub master: MasterKey,
    pub _claim: OutLock,
    pub log_dir: PathBuf,
    /// The run has an attacker node.
    pub attacker: bool,
    /// The scenario file as TOML after the overrides (for the prediction).
    pub text: String,
    pub t0: Instant,
}

/// The outcome of a run from its nodes' counters and merged logs: the library's
/// summary with `network` (its counters, timing, the baseline; `extra` adds to it) and
/// the simulator's `prediction`.
pub(super) fn outcome(
    p: &Prepared,
    opts: &NetOptions,
    stats: &[NodeStats],
    run: auxlayer::sim::Run,
    events: Vec<SentEvent>,
    l: &Launched,
    extra: impl FnOnce(&mut serde_json::Value),
) -> Result<NetOutcome> {
    let (sc, net) = (&p.sc, &p.net);
    let wall_s = p.t0.elapsed().as_secs_f64();
    let tick = tick_period(sc, net);
    let mut base = auxlayer::metrics::summarize(sc, &run);
    base.method = nodes_method(tick);
    let mut summary = serde_json::to_value(&base).expect("summary serializes");
    let mut network = network_section(stats, net, l.startup_s.max(l.ready_at), wall_s, tick, opts);
    add_baseline(&mut network, l.baseline.as_ref());
    extra(&mut network);
    let median_latency_s = median_latency_s(stats, net.time_scale);
    let prediction = prediction(&p.text, sc, &run, tick, median_latency_s)?;
    summary["network"] = network;
    summary["prediction"] = prediction;
    Ok(NetOutcome {
        run,
        summary,
        base,
        events,
        wall_s,
        startup_s: l.ready_at,
        clock: (l.start != 0).then_some((l.start, net.time_scale)),
    })
}

/// The router's endpoint: `--listen`, or a free port on loopback.
pub(super) fn endpoint(opts: &NetOptions) -> Result<String> {
    Ok(match &opts.listen {
        Some(e) => e.clone(),
        None => format!("tcp/127.0.0.1:{}", free_port()?),
    })
}
