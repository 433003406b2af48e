//! The options and the outcome of `auxlayer net`, and the small helpers both launches use.

use crate::auth::MasterKey;
use crate::config::NetScenario;
use crate::error::{NetError, Result};
use crate::runtime::Role;
use auxlayer::sim::Run;
use auxlayer_core::Layer;
use serde_json::Value;
use std::path::{Path, PathBuf};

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
    /// Where the layer nodes' feed goes (`crate::feed`: their rows and events, live),
    /// for a viewer; one node per layer only.
    pub feed: Option<crate::feed::FeedSink>,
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
    /// The wall clock of the run: its start (ns since the UNIX epoch) and
    /// `[network] time_scale`; `None` for the in-memory driver, which has no clock.
    pub clock: Option<(u64, f64)>,
}

/// A free TCP port on 127.0.0.1.
pub fn free_port() -> Result<u16> {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .map_err(|e| NetError::Config(format!("no free port on 127.0.0.1: {e}")))
}

/// Parses `auxiliary@5s` (or `physical@2.5`, `attacker@1s`).
pub fn parse_restart(s: &str) -> Result<(Role, f64)> {
    let (node, at) = s.split_once('@').ok_or_else(|| {
        NetError::Config(format!(
            "--restart {s}: expected NODE@TIME, e.g. auxiliary@5s"
        ))
    })?;
    let role = Role::from_name(node).ok_or_else(|| {
        NetError::Config(format!(
            "--restart {s}: the node is physical, auxiliary or attacker, not {node:?}"
        ))
    })?;
    let t: f64 = at
        .trim_end_matches('s')
        .parse()
        .map_err(|_| NetError::Config(format!("--restart {s}: {at:?} is not a time in seconds")))?;
    if !(t > 0.0 && t.is_finite()) {
        return Err(NetError::Config(format!(
            "--restart {s}: the time must be positive"
        )));
    }
    Ok((role, t))
}

/// Whether the run has an attacker node (an attack, applied in flight).
pub fn has_attacker(ns: &NetScenario) -> bool {
    ns.network.attack == crate::config::AttackMode::Relay
        && !crate::tamper::attacked_links(&ns.scenario).is_empty()
}

/// A claim on an output directory for the length of one `auxlayer net`: two runs with
/// the same `--out` merged each other's node logs into one "completed" summary. The
/// claim is the file `<out>/.auxlayer-net.lock` holding the process id, created only if
/// absent and removed when the claim is dropped. A claim left by a process that no
/// longer runs (killed) is taken over.
#[derive(Debug)]
pub struct OutLock {
    path: PathBuf,
}

impl OutLock {
    /// The process of a running `auxlayer net` that holds `out`, if one does (for other
    /// commands, which must not write into a folder a run is writing).
    pub fn holder(out: &Path) -> Option<String> {
        let pid = std::fs::read_to_string(out.join(".auxlayer-net.lock")).ok()?;
        let pid = pid.trim().to_string();
        (!pid.is_empty()
            && pid != std::process::id().to_string()
            && Path::new(&format!("/proc/{pid}")).exists())
        .then_some(pid)
    }

    /// Claims `out` (creating it), or says which process holds it.
    pub fn claim(out: &Path) -> Result<Self> {
        std::fs::create_dir_all(out).map_err(NetError::io("create", &out))?;
        let path = out.join(".auxlayer-net.lock");
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    use std::io::Write;
                    let _ = write!(f, "{}", std::process::id());
                    return Ok(OutLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let pid = std::fs::read_to_string(&path).unwrap_or_default();
                    let pid = pid.trim();
                    let alive = !pid.is_empty()
                        && (pid == std::process::id().to_string()
                            || Path::new(&format!("/proc/{pid}")).exists()
                            || !Path::new("/proc/self").exists());
                    if alive {
                        return Err(NetError::Config(format!(
                            "another auxlayer net (process {pid}) is writing to {}: give this run another --out (or, if no such run is going, remove {})",
                            out.display(),
                            path.display()
                        )));
                    }
                    // Left by a process that has ended: take it over.
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => {
                    return Err(NetError::Config(format!(
                        "cannot create {}: {e}",
                        path.display()
                    )))
                }
            }
        }
        Err(NetError::Config(format!("cannot claim {}", path.display())))
    }
}

impl Drop for OutLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}
