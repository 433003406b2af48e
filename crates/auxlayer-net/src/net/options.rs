//! The options and the outcome of `auxlayer net`, and the small helpers both launches use.

use crate::auth::MasterKey;
use crate::config::NetScenario;
use crate::runtime::Role;
use auxlayer::sim::Run;
use auxlayer_core::Layer;
use serde_json::Value;
use std::path::PathBuf;

/// An event with its sender: (t, layer, agent (0: all), seq).
pub type SentEvent = (f64, Layer, u32, u64);

/// Options of `auxlayer net`.
#[derive(Debug, Clone, Default)]
pub struct NetOptions {
    /// The router's endpoint (default `tcp/127.0.0.1:<free port>`).
    pub listen: Option<String>,
    /// Run name in the key expressions (default: the scenario's name).
    pub run: Option<String>,
    /// Master key (default: a fresh random one for this run).
    pub key: Option<MasterKey>,
    /// Node restarts: the node stops at the time and starts again from its log.
    pub restart: Vec<(Role, f64)>,
    /// Output directory; the nodes' logs go to `<out>/nodes/`.
    pub out: PathBuf,
    /// Show the live view on standard error (when it is a terminal).
    pub live: bool,
    /// How long a restarted node stays down, seconds of run time (default 0.5).
    pub downtime: Option<f64>,
    /// `--split agents`: one node (zenoh session, thread) per agent of each layer.
    pub split_agents: bool,
    /// With `split_agents`: run every node in memory instead of on zenoh, in virtual
    /// time, each message arriving this many seconds of run time after it was sent
    /// (`crate::memory`): deterministic, every tick on time.
    pub in_memory: Option<f64>,
}

/// What `auxlayer net` produced.
#[derive(Debug)]
pub struct NetOutcome {
    /// The merged run, as the simulator would return it.
    pub run: Run,
    /// `summary.json`: the library's summary plus `network` and `prediction`.
    pub summary: Value,
    /// The library's summary of the merged run.
    pub base: auxlayer::metrics::Summary,
    /// The merged events with their sender: (t, layer, agent (0: all), seq).
    pub events: Vec<SentEvent>,
    /// Wall-clock seconds of the whole command (start-up included).
    pub wall_s: f64,
    /// Wall-clock seconds until every node was matched and ready.
    pub startup_s: f64,
}

/// A free TCP port on 127.0.0.1.
pub fn free_port() -> Result<u16, String> {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .map_err(|e| format!("no free port on 127.0.0.1: {e}"))
}

/// Parses `auxiliary@5s` (or `physical@2.5`, `attacker@1s`).
pub fn parse_restart(s: &str) -> Result<(Role, f64), String> {
    let (node, at) = s
        .split_once('@')
        .ok_or_else(|| format!("--restart {s}: expected NODE@TIME, e.g. auxiliary@5s"))?;
    let role = Role::from_name(node).ok_or_else(|| {
        format!("--restart {s}: the node is physical, auxiliary or attacker, not {node:?}")
    })?;
    let t: f64 = at
        .trim_end_matches('s')
        .parse()
        .map_err(|_| format!("--restart {s}: {at:?} is not a time in seconds"))?;
    if !(t > 0.0 && t.is_finite()) {
        return Err(format!("--restart {s}: the time must be positive"));
    }
    Ok((role, t))
}

/// Whether the run has an attacker node (an attack, applied in flight).
pub fn has_attacker(ns: &NetScenario) -> bool {
    ns.network.attack == crate::config::AttackMode::Relay
        && !crate::node::attacked_links(&ns.scenario).is_empty()
}
