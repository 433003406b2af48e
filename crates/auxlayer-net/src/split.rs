//! `--split agents`: one agent node (its own session, its own [`AgentPort`]) and the
//! attacker relaying single physical links ([`LinkAttackerPort`]), each run by the one
//! driver (`crate::runtime::drive`).
//!
//! Keys (see `docs/NETWORK.md`): agent `i` of layer `L` puts its event samples on
//! `auxlayer/<run>/<L>/<i>`, the values of its physical links on
//! `auxlayer/<run>/link/<i>/<j>` (auxiliary links: `auxlayer/<run>/auxlink/<i>/<j>`), one
//! message per outgoing link every `[network] link_every` ticks. A physical agent hears
//! an attacked link `j -> i` on `auxlayer/<run>/relay/<j>/<i>` (the attacker's output),
//! every other link on the link key itself.

use crate::agent::Topology;
pub use crate::agent_port::{agent_name, event_key, AgentPort};
pub use crate::attacker_port::LinkAttackerPort;
use crate::auth::MasterKey;
use crate::config::NetworkConfig;
use crate::error::Result;
use crate::runtime::{drive, Drive, Start};
use crate::stats::NodeStats;
use crate::wire::Keys;
use auxlayer::Scenario;
use auxlayer_core::{ConsensusLaw, Layer};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

/// Everything an agent node needs.
pub struct AgentSpec {
    /// The layer.
    pub layer: Layer,
    /// The agent, 0-based.
    pub agent: usize,
    /// The scenario.
    pub scenario: Arc<Scenario>,
    /// The consensus law (shared read-only by the agents of one process).
    pub law: Arc<ConsensusLaw>,
    /// Who talks to whom.
    pub topo: Arc<Topology>,
    /// `[network]`.
    pub net: NetworkConfig,
    /// The run's key expressions.
    pub keys: Keys,
    /// The master key (required when `authenticate`).
    pub master: Option<MasterKey>,
    /// The zenoh session's configuration.
    pub zenoh: zenoh::Config,
    /// Where the node writes its log (`<dir>/<layer>-<i>/`).
    pub log_dir: PathBuf,
    /// How the start time is agreed.
    pub start: Start,
    /// Stop (as if the process died) at this run time.
    pub stop_at: Option<f64>,
    /// Resume from the agent's own log (a restart).
    pub resume: bool,
}

/// Runs one agent node to the end of the run; returns its counters (also in
/// `<log_dir>/<layer>-<i>/stats.json`, with `events.csv`, `samples.csv`, `final.json`).
/// The node's logic is an [`AgentPort`], run by the one driver.
pub fn run_agent(spec: AgentSpec) -> Result<NodeStats> {
    let port = AgentPort::new(
        spec.scenario.clone(),
        spec.law.clone(),
        &spec.topo,
        spec.layer,
        spec.agent,
        &spec.net,
        spec.master.as_ref(),
        spec.keys.run(),
    )?;
    let d = Drive {
        zenoh: spec.zenoh,
        keys: spec.keys,
        start: spec.start,
        master: spec.master,
        authenticate: spec.net.authenticate,
        time_scale: spec.net.time_scale,
        t_end: spec.scenario.t_end,
        log_dir: spec.log_dir,
        stop_at: spec.stop_at,
        resume: spec.resume,
        match_limit: Duration::from_secs(60),
    };
    drive(port, d)
}

/// Everything the per-link attacker needs.
pub struct AttackerSpec {
    /// The scenario.
    pub scenario: Arc<Scenario>,
    /// `[network]`.
    pub net: NetworkConfig,
    /// The run's key expressions.
    pub keys: Keys,
    /// The zenoh session's configuration.
    pub zenoh: zenoh::Config,
    /// Where it writes `attacker/stats.json`.
    pub log_dir: PathBuf,
    /// How the start time is agreed.
    pub start: Start,
}

/// The attacker of `--split agents`: it listens on `link/<j>/<i>` of every attacked
/// link, adds `d_ij` (for `attack.kind = "links"` the link's own signal; otherwise the
/// model's `d_i` split over agent i's attacked links, the `x` it needs read off the links)
/// and puts the result on `relay/<j>/<i>`. On the authenticated auxiliary samples it can
/// only try: every tenth one it captures it replays, modifies or forges, in turn.
pub fn run_attacker(spec: AttackerSpec) -> Result<NodeStats> {
    let port = LinkAttackerPort::new(spec.scenario.clone(), &spec.net);
    // The attacker has no key: it takes the start time as it comes.
    let d = Drive {
        zenoh: spec.zenoh,
        keys: spec.keys,
        start: spec.start,
        master: None,
        authenticate: false,
        time_scale: spec.net.time_scale,
        t_end: spec.scenario.t_end,
        log_dir: spec.log_dir,
        stop_at: None,
        resume: false,
        match_limit: Duration::from_secs(60),
    };
    drive(port, d)
}
