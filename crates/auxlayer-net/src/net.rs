//! `auxlayer net`: every node of a run on loopback in one command. An in-process zenoh
//! router listens on `tcp/127.0.0.1:<free port>` (or `--listen`); each node is a thread
//! with its own session: with one node per layer a peer that the router introduces to
//! the other nodes (they then connect to each other directly), with `--split agents` a
//! client of the router. The nodes agree on a start time, run, and write their logs;
//! then the logs are merged into the outputs of `auxlayer run`, with `network` and
//! `prediction` in `summary.json`.

use crate::auth::MasterKey;
use crate::config::{load_text, NetScenario};
use crate::live::LiveView;
use crate::node::tick_period;
use crate::runtime::{
    hub_config, node_config, run_node, zenoh_config, NodeFinal, NodeSpec, Role, Start, Status,
};
use crate::stats::{Latency, Lateness, LayerNet, NodeStats, KEPT_LATE_FRACTION};
use crate::wire::{now_ns, Keys};
use auxlayer::sim::{Event, Observed, Run, Stats, Termination, Trajectory};
use auxlayer_core::Layer;
use serde_json::{json, Value};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::Wait;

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

/// Runs every node on loopback and merges their logs (it does not write the outputs;
/// see [`write_outputs`]).
pub fn run_net(ns: NetScenario, opts: &NetOptions) -> Result<NetOutcome, String> {
    if opts.split_agents {
        return run_net_agents(ns, opts);
    }
    let t0 = Instant::now();
    crate::runtime::fits_in_a_message(&ns.scenario, &ns.network)?;
    let sc = Arc::new(ns.scenario);
    let net = ns.network.clone();
    let keys = Keys::new(opts.run.as_deref().unwrap_or(&sc.name));
    let endpoint = match &opts.listen {
        Some(e) => e.clone(),
        None => format!("tcp/127.0.0.1:{}", free_port()?),
    };
    let router = zenoh::open(hub_config(&endpoint)?)
        .wait()
        .map_err(crate::runtime::zerr_owned(format!(
            "opening the router on {endpoint}"
        )))?;
    let master = match &opts.key {
        Some(k) => k.clone(),
        None => MasterKey::generate().map_err(|e| format!("generating a key: {e}"))?,
    };
    let log_dir = opts.out.join("nodes");
    if log_dir.exists() {
        std::fs::remove_dir_all(&log_dir)
            .map_err(|e| format!("cannot clear {}: {e}", log_dir.display()))?;
    }
    let mut roles = vec![Role::Physical, Role::Auxiliary];
    let ns_check = NetScenario {
        scenario: auxlayer::Scenario::from_file(sc.file.clone(), &sc.name)
            .map_err(|e| e.to_string())?,
        network: net.clone(),
        text: ns.text.clone(),
    };
    if has_attacker(&ns_check) {
        roles.push(Role::Attacker);
    }
    for (r, _) in &opts.restart {
        if !roles.contains(r) {
            return Err(format!(
                "--restart {}: this run has no {} node",
                r.name(),
                r.name()
            ));
        }
    }
    // Live view, fed by the status messages through the router's own session.
    let view = Arc::new(Mutex::new(LiveView::default()));
    let _status_sub = subscribe_view(&router, &keys, &view)?;
    let (ready_tx, ready_rx) = mpsc::channel();
    let mut start_txs = Vec::new();
    let start_ns = Arc::new(Mutex::new(0u64));
    let mut handles = Vec::new();
    for &role in &roles {
        let (stx, srx) = mpsc::channel();
        start_txs.push(stx);
        let restart = opts.restart.iter().find(|(r, _)| *r == role).map(|r| r.1);
        let make = {
            let sc = sc.clone();
            let net = net.clone();
            let keys = keys.clone();
            let master = master.clone();
            let log_dir = log_dir.clone();
            let endpoint = endpoint.clone();
            move |start: Start, stop_at: Option<f64>, resume: bool| -> Result<NodeSpec, String> {
                Ok(NodeSpec {
                    role,
                    scenario: sc.clone(),
                    net: net.clone(),
                    keys: keys.clone(),
                    // The attacker holds no key: it knows only the wire.
                    master: (role != Role::Attacker).then(|| master.clone()),
                    zenoh: node_config(&endpoint)?,
                    log_dir: log_dir.clone(),
                    start,
                    stop_at,
                    resume,
                })
            }
        };
        let first = make(
            Start::Handshake {
                ready: ready_tx.clone(),
                start: srx,
            },
            restart,
            false,
        )?;
        let start_ns = start_ns.clone();
        let downtime = opts.downtime.unwrap_or(0.5);
        let scale = net.time_scale;
        handles.push(std::thread::spawn(move || -> Result<NodeStats, String> {
            let stats = run_node(first)?;
            if restart.is_none() {
                return Ok(stats);
            }
            std::thread::sleep(Duration::from_secs_f64(downtime / scale));
            let at = *start_ns.lock().expect("start lock");
            run_node(make(Start::At(at), None, true)?)
        }));
    }
    drop(ready_tx);
    let mut startup_s: f64 = 0.0;
    for _ in &roles {
        match ready_rx.recv_timeout(Duration::from_secs(60)) {
            Ok((_, s)) => startup_s = startup_s.max(s),
            Err(_) => break,
        }
    }
    let ready_at = t0.elapsed().as_secs_f64();
    let start = now_ns() + 20_000_000;
    *start_ns.lock().expect("start lock") = start;
    for tx in &start_txs {
        let _ = tx.send(start);
    }
    let probe = start_probe(
        node_config(&endpoint)?,
        node_config(&endpoint)?,
        &keys,
        &sc,
        &net,
    );
    let live = opts.live && std::io::stderr().is_terminal();
    let results = join_nodes(handles, live.then_some(&*view))?;
    let baseline = probe.and_then(|p| p.finish().ok());
    let _ = router.close().wait();
    let mut stats = Vec::new();
    for r in results {
        stats.push(r?);
    }
    let wall_s = t0.elapsed().as_secs_f64();
    let (run, events) = merge(&sc, &log_dir, tick_period(&sc, &net))?;
    let mut base = auxlayer::metrics::summarize(&sc, &run);
    base.method = nodes_method(tick_period(&sc, &net));
    let mut summary = serde_json::to_value(&base).expect("summary serializes");
    let mut network = network_section(
        &stats,
        &net,
        startup_s.max(ready_at),
        wall_s,
        tick_period(&sc, &net),
        opts,
    );
    add_baseline(&mut network, baseline.as_ref());
    let median_latency_s = median_latency_s(&stats, net.time_scale);
    let prediction = prediction(
        &ns.text,
        &sc,
        &run,
        tick_period(&sc, &net),
        median_latency_s,
    )?;
    summary["network"] = network;
    summary["prediction"] = prediction;
    Ok(NetOutcome {
        run,
        summary,
        base,
        events,
        wall_s,
        startup_s: ready_at,
    })
}

/// The median one-way latency of the layers' messages (the attacker's relay left out),
/// in run time: the delay the simulator's prediction uses.
fn median_latency_s(stats: &[NodeStats], time_scale: f64) -> f64 {
    let mut all: Vec<f64> = stats
        .iter()
        .filter(|s| s.node != "attacker")
        .flat_map(|s| s.latency_us.iter().copied())
        .collect();
    Latency::of(&mut all).p50 * 1e-6 * time_scale
}

/// Joins the node threads; meanwhile, with `view`, redraws the live view on standard
/// error ten times a second.
fn join_nodes<T>(
    handles: Vec<std::thread::JoinHandle<T>>,
    view: Option<&Mutex<LiveView>>,
) -> Result<Vec<T>, String> {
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
        results.push(h.join().map_err(|_| "a node thread panicked".to_string())?);
    }
    Ok(results)
}

/// Subscribes the live view to the run's status messages through `session`.
fn subscribe_view(
    session: &zenoh::Session,
    keys: &Keys,
    view: &Arc<Mutex<LiveView>>,
) -> Result<zenoh::pubsub::Subscriber<()>, String> {
    let v2 = view.clone();
    session
        .declare_subscriber(keys.status("*"))
        .callback(move |s| {
            if let Ok(st) = serde_json::from_slice::<Status>(&s.payload().to_bytes()) {
                v2.lock().expect("view lock").update(st);
            }
        })
        .wait()
        .map_err(|e| format!("subscribing to the status: {e}"))
}

fn read_csv(path: &Path) -> Result<Vec<Vec<f64>>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    Ok(text
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .filter_map(|l| {
            l.split(',')
                .map(|v| v.parse().ok())
                .collect::<Option<Vec<f64>>>()
        })
        .collect())
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Merges the nodes' logs in `log_dir` into a [`Run`] (rows joined on the tick; a node
/// that was down holds its last row) and the list of events with their senders.
pub fn merge(
    sc: &auxlayer::Scenario,
    log_dir: &Path,
    tick: f64,
) -> Result<(Run, Vec<SentEvent>), String> {
    let n = sc.agents();
    let p_rows = read_csv(&log_dir.join("physical/samples.csv"))?;
    let a_rows = read_csv(&log_dir.join("auxiliary/samples.csv"))?;
    let pf: NodeFinal = read_json(&log_dir.join("physical/final.json"))?;
    let af: NodeFinal = read_json(&log_dir.join("auxiliary/final.json"))?;
    let idx = |t: f64| (t / tick).round() as i64;
    // A per-agent rule: each agent's internal variable, events and counts.
    let per_agent = sc.trigger.is_per_agent();
    let m = if per_agent { n } else { 1 };
    let nu0 = if per_agent {
        sc.internal_initial().1
    } else {
        sc.nu0
    };
    let mut traj = Trajectory {
        columns: auxlayer::sim::Columns {
            agents: (0..n).collect(),
            internal: m,
            extra: sc.dynamics.extra_dim(),
            all: true,
        },
        ..Trajectory::default()
    };
    let mut ai = 0usize;
    for r in &p_rows {
        let k = idx(r[0]);
        while ai + 1 < a_rows.len() && idx(a_rows[ai + 1][0]) <= k {
            ai += 1;
        }
        let a = a_rows.get(ai).filter(|a| idx(a[0]) <= k);
        let mut y = r[1..1 + n].to_vec();
        match a {
            Some(a) => y.extend_from_slice(&a[1..1 + n]),
            None => y.extend_from_slice(&sc.initial_z),
        }
        y.extend_from_slice(&r[1 + n..1 + n + m]);
        match a {
            Some(a) => y.extend_from_slice(&a[1 + n..1 + n + m]),
            None => y.extend(std::iter::repeat(nu0).take(m)),
        }
        y.extend_from_slice(&r[1 + 2 * n + m..r.len() - 1]);
        if traj.t.last().is_some_and(|t| *t >= r[0]) {
            continue;
        }
        traj.t.push(r[0]);
        traj.y.push(&y);
        traj.d_norm.push(r[r.len() - 1]);
    }
    let mut events = Vec::new();
    for layer in Layer::BOTH {
        for e in read_csv(&log_dir.join(format!("{}/events.csv", layer.name())))? {
            // Layer-wide: `t,seq,v...`; per agent: `t,agent,seq,value`.
            let (agent, seq) = if per_agent {
                (e[1] as u32, e[2])
            } else {
                (0, e[1])
            };
            if seq > 0.0 {
                events.push((e[0], layer, agent, seq as u64));
            }
        }
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    // Per sender (the layer, or each agent): count and smallest interval.
    let mut count: [Vec<u64>; 2] = [vec![0; m], vec![0; m]];
    let mut min_interval: [Vec<f64>; 2] = [vec![f64::INFINITY; m], vec![f64::INFINITY; m]];
    let mut last_t: [Vec<f64>; 2] = [vec![0.0; m], vec![0.0; m]];
    for e in &events {
        let (l, k) = (e.1.index(), (e.2 as usize).saturating_sub(1));
        if k < m {
            count[l][k] += 1;
            min_interval[l][k] = min_interval[l][k].min(e.0 - last_t[l][k]);
            last_t[l][k] = e.0;
        }
    }
    let completed = pf.completed && af.completed;
    let t_final = traj.t.last().copied().unwrap_or(0.0);
    let y_final = traj.y.last().map(<[f64]>::to_vec).unwrap_or_default();
    let run = Run {
        trajectory: traj,
        events: events
            .iter()
            .map(|e| Event {
                t: e.0,
                layer: e.1,
                agent: (e.2 > 0).then(|| auxlayer_core::AgentId::new(e.2)),
            })
            .collect(),
        senders: auxlayer::sim::SenderStats {
            count,
            min_interval,
        },
        stats: Stats::default(),
        observed: Observed {
            max_dx: pf.max_rate,
            max_dz: af.max_rate,
            max_d_norm: pf.max_d_norm,
            min_internal: pf.min_internal.min(af.min_internal),
            max_abs_u: if pf.max_abs_u.len() == n {
                pf.max_abs_u.clone()
            } else {
                vec![0.0; n]
            },
            saturated_time: vec![0.0; n],
            max_rate: Default::default(),
        },
        termination: termination_of(sc, [&pf, &af], completed, t_final),
        t_final,
        y_final,
    };
    Ok((run, events))
}

/// The termination of a merged run from its nodes' finals: a node that stopped on a
/// diverging state makes the run diverged there; one that stopped otherwise, stopped.
fn termination_of<'a>(
    sc: &auxlayer::Scenario,
    finals: impl IntoIterator<Item = &'a NodeFinal>,
    completed: bool,
    t_final: f64,
) -> Termination {
    let first = finals
        .into_iter()
        .filter_map(|f| f.diverged)
        .min_by(|a, b| a[0].total_cmp(&b[0]));
    match first {
        Some([t, magnitude]) => Termination::Diverged {
            t,
            magnitude,
            limit: sc.solver.divergence_limit,
        },
        None if completed => Termination::Completed,
        None => Termination::NodeStopped { t: t_final },
    }
}

fn stats_of<'a>(stats: &'a [NodeStats], node: &str) -> Option<&'a NodeStats> {
    stats.iter().find(|s| s.node == node)
}

fn network_section(
    stats: &[NodeStats],
    net: &crate::config::NetworkConfig,
    startup_s: f64,
    wall_s: f64,
    tick: f64,
    opts: &NetOptions,
) -> Value {
    let empty = NodeStats::default();
    let mut layers = serde_json::Map::new();
    for layer in Layer::BOTH {
        let tx = stats_of(stats, layer.name()).unwrap_or(&empty);
        let rx = stats_of(stats, layer.other().name()).unwrap_or(&empty);
        let mut lat = rx.latency_us.clone();
        let l = LayerNet {
            sent: tx.sent,
            delivered: rx.delivered,
            lost: tx.lost,
            out_of_order: rx.out_of_order,
            rejected: rx.rejected,
            latency_us: Latency::of(&mut lat),
            bytes: tx.bytes,
        };
        layers.insert(
            layer.name().into(),
            serde_json::to_value(l).expect("serializes"),
        );
    }
    let p = stats_of(stats, "physical").unwrap_or(&empty);
    let mut rtt = p.link_rtt_us.clone();
    let mut out = Value::Object(layers);
    out["links"] = json!({
        "sent": p.links_sent,
        "lost": p.links_lost,
        "delivered": p.links_delivered,
        "round_trip_us": Latency::of(&mut rtt),
    });
    if let Some(a) = stats_of(stats, "attacker") {
        out["attacker"] = json!({
            "tampered": a.tampered,
            "relayed": a.links_sent,
            "tries": a.tries,
            "tries_total": a.tries.total(),
        });
    }
    out["time_scale"] = json!(net.time_scale);
    out["tick_s"] = json!(tick);
    out["authenticate"] = json!(net.authenticate);
    out["startup_s"] = json!(startup_s);
    out["wall_s"] = json!(wall_s);
    out["late_ticks"] = json!(stats.iter().map(|s| s.late_ticks).sum::<u64>());
    let (timing, warnings) = timing_section(stats, tick, net.time_scale);
    out["timing"] = timing;
    out["warnings"] = json!(warnings);
    out["restarts"] = json!(opts
        .restart
        .iter()
        .map(|(r, t)| json!({"node": r.name(), "at": t}))
        .collect::<Vec<_>>());
    out["nodes"] = json!(stats
        .iter()
        .map(|s| json!({"node": s.node, "starts": s.starts, "startup_s": s.startup_s}))
        .collect::<Vec<_>>());
    out
}

/// `network.timing`: how late the layers' nodes ran their ticks (the attacker, which
/// relays what arrives, has no deadlines of its own), whether they kept the tick rate
/// ([`Lateness::kept`]), and the warnings a run that did not must print.
fn timing_section(stats: &[NodeStats], tick: f64, time_scale: f64) -> (Value, Vec<String>) {
    let mut l = Lateness::default();
    for s in stats.iter().filter(|s| s.node != "attacker") {
        l.add(&s.lateness);
    }
    let tick_wall_us = tick / time_scale * 1e6;
    let kept = l.kept();
    let mut warnings = Vec::new();
    if !kept {
        warnings.push(format!(
            "the nodes could not keep their tick rate: {} of {} ticks ({:.1}%) started more than one tick ({:.0} us of wall time) late, {} more than ten ticks late, the latest by {:.1} ms; the prediction assumes every tick on time, so the run's differences from it measure this machine's scheduling as well as the network (lower network.tick_rate or network.time_scale, or run on fewer busy cores)",
            l.over_one,
            l.ticks,
            100.0 * l.late_fraction(),
            tick_wall_us,
            l.over_ten,
            l.max_us * 1e-3,
        ));
    }
    let mean = if l.ticks == 0 {
        0.0
    } else {
        l.sum_us / l.ticks as f64
    };
    let v = json!({
        "ticks": l.ticks,
        "tick_wall_us": tick_wall_us,
        "late_ticks": l.over_one,
        "late_fraction": l.late_fraction(),
        "late_by_a_tenth": l.over_tenth,
        "late_by_ten_ticks": l.over_ten,
        "mean_late_us": mean,
        "max_late_us": l.max_us,
        "kept": kept,
        "kept_means": format!("at most {}% of the ticks more than one tick late", KEPT_LATE_FRACTION * 100.0),
    });
    (v, warnings)
}

fn counts(events: &[Event]) -> [usize; 2] {
    let c = |l| events.iter().filter(|e| e.layer == l).count();
    [c(Layer::Physical), c(Layer::Auxiliary)]
}

/// How the nodes integrated (the summary's `method`): not the scenario's solver, which
/// only the prediction uses, but a fixed-step RK4 between the controller ticks.
pub fn nodes_method(tick: f64) -> String {
    let hz = 1.0 / tick;
    let hz = if (hz - hz.round()).abs() < 1e-6 * hz.max(1.0) {
        format!("{:.0}", hz.round())
    } else {
        format!("{hz:.3}")
    };
    format!("rk4 between ticks at {hz} Hz")
}

fn rel(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        if a == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    } else {
        (a - b) / b
    }
}

/// The simulator's settings for the prediction of a networked run: the scenario with
/// `[hardware] controller_rate` = the nodes' tick rate, `events = "ticks"` (rules checked
/// at the controller's ticks only, as the nodes check them) and `delay` = the measured
/// median one-way latency in run time (replacing the scenario's own: the nodes' messages
/// take the network's delay, nothing else).
pub fn prediction_overrides(tick: f64, median_latency_s: f64) -> Vec<String> {
    vec![
        format!("hardware.controller_rate={:e}", 1.0 / tick),
        "hardware.events=\"ticks\"".to_string(),
        format!("hardware.delay={:e}", median_latency_s.max(0.0)),
    ]
}

/// `prediction`: the simulator's run (`auxlayer::simulate`) of the same scenario with
/// the nodes' tick semantics ([`prediction_overrides`]), its summary, and the
/// differences of the networked run from it in event counts (per layer, and per agent
/// for a per-agent rule) and final state.
fn prediction(
    text: &str,
    sc: &auxlayer::Scenario,
    run: &Run,
    tick: f64,
    median_latency_s: f64,
) -> Result<Value, String> {
    let n = sc.agents();
    let overrides = prediction_overrides(tick, median_latency_s);
    let predicted = load_text(text, Path::new("scenario.toml"), &sc.name, &overrides)
        .map_err(|e| format!("the simulator's prediction ({}): {e}", overrides.join(" ")))?
        .scenario;
    let sim = auxlayer::simulate(&predicted);
    let sim_summary = auxlayer::metrics::summarize(&predicted, &sim);
    let got = counts(&run.events);
    let want = counts(&sim.events);
    let x_net = &run.y_final[..n.min(run.y_final.len())];
    let x_sim = &sim.y_final[..n.min(sim.y_final.len())];
    let avg = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let maxdiff = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max)
    };
    let mut differences = json!({
        "events_physical": got[0] as i64 - want[0] as i64,
        "events_auxiliary": got[1] as i64 - want[1] as i64,
        "events_physical_rel": rel(got[0] as f64, want[0] as f64),
        "events_auxiliary_rel": rel(got[1] as f64, want[1] as f64),
        "x_avg": avg(x_net) - avg(x_sim),
        "max_abs_x": maxdiff(x_net, x_sim),
    });
    if sc.trigger.is_per_agent() {
        let per = |l: Layer| -> Vec<i64> {
            let (a, b) = (&run.senders.count[l.index()], &sim.senders.count[l.index()]);
            a.iter()
                .zip(b)
                .map(|(p, q)| *p as i64 - *q as i64)
                .collect()
        };
        differences["per_agent"] = json!({
            "physical": per(Layer::Physical),
            "auxiliary": per(Layer::Auxiliary),
        });
    }
    Ok(json!({
        "note": "the simulator (auxlayer::simulate) on the same scenario with [hardware] controller_rate = the nodes' tick rate, events = \"ticks\" (rules checked at the controller's ticks only) and delay = the measured median one-way latency in run time; differences = networked run minus prediction",
        "overrides": overrides,
        "delay_s": median_latency_s,
        "tick_s": tick,
        "simulator": serde_json::to_value(&sim_summary).expect("serializes"),
        "differences": differences,
    }))
}

/// Writes the outputs of `auxlayer run` (trajectory, events with sender, summary with
/// `network` and `prediction`, effective scenario with `[network]`) into `dir`.
pub fn write_outputs(
    dir: &Path,
    sc: &auxlayer::Scenario,
    text: &str,
    o: &NetOutcome,
) -> Result<Vec<PathBuf>, String> {
    let files = auxlayer::output::write_run(dir, sc, &o.run, &o.base).map_err(|e| e.to_string())?;
    let w = |p: PathBuf, s: String| -> Result<PathBuf, String> {
        std::fs::write(&p, s).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
        Ok(p)
    };
    let mut ev = String::from("t,layer,agent,seq\n");
    for (t, l, a, s) in &o.events {
        // A layer-wide event has no agent: empty, as in `auxlayer run`'s events.csv
        // (the wire's key expression says `all`).
        let agent = if *a == 0 {
            String::new()
        } else {
            a.to_string()
        };
        ev.push_str(&format!("{t},{},{agent},{s}\n", l.name()));
    }
    w(dir.join("events.csv"), ev)?;
    w(
        dir.join("summary.json"),
        serde_json::to_string_pretty(&o.summary).expect("serializes") + "\n",
    )?;
    w(dir.join("scenario.toml"), text.to_string())?;
    Ok(files)
}

/// `auxlayer net --split agents`: one node (its own zenoh client session, a thread) per
/// agent of each layer, plus the attacker relaying the attacked physical links; the
/// agents' logs merged as for one node per layer, with the agent in the events and
/// `events.<layer>.per_agent` in the summary.
fn run_net_agents(ns: NetScenario, opts: &NetOptions) -> Result<NetOutcome, String> {
    use crate::agent::{check_split, Topology};
    let t0 = Instant::now();
    let sc = Arc::new(ns.scenario);
    check_split(&sc)?;
    // A restarted layer: every agent node of it stops at the time and starts again from
    // its own log; the other nodes keep their last held samples meanwhile.
    let mut restart_at: [Option<f64>; 2] = [None, None];
    for (r, t) in &opts.restart {
        match r.layer() {
            Some(l) => restart_at[l.index()] = Some(*t),
            None => {
                return Err(format!(
                    "--restart {}@{t}s: with --split agents a restart is of a layer (physical or auxiliary: all of its agent nodes), not of the attacker",
                    r.name()
                ))
            }
        }
    }
    let net = ns.network.clone();
    let keys = Keys::new(opts.run.as_deref().unwrap_or(&sc.name));
    let master = match &opts.key {
        Some(k) => k.clone(),
        None => MasterKey::generate().map_err(|e| format!("generating a key: {e}"))?,
    };
    let log_dir = opts.out.join("nodes");
    if log_dir.exists() {
        std::fs::remove_dir_all(&log_dir)
            .map_err(|e| format!("cannot clear {}: {e}", log_dir.display()))?;
    }
    let law = Arc::new(sc.law());
    let topo = Arc::new(Topology::of(&law));
    let n = sc.agents();
    let ns_check = NetScenario {
        scenario: auxlayer::Scenario::from_file(sc.file.clone(), &sc.name)
            .map_err(|e| e.to_string())?,
        network: net.clone(),
        text: ns.text.clone(),
    };
    let attacker = has_attacker(&ns_check);
    let (per_node, startup_s, ready_at, baseline) = match opts.in_memory {
        Some(latency) => {
            if !opts.restart.is_empty() {
                return Err("--restart needs the networked nodes: the in-memory driver runs every node to the end".into());
            }
            let per_node = crate::memory::run_agents(
                sc.clone(),
                law,
                &topo,
                &net,
                &keys,
                &master,
                &log_dir,
                attacker,
                latency,
            )?;
            (per_node, 0.0, t0.elapsed().as_secs_f64(), None)
        }
        None => agents_on_zenoh(AgentsRun {
            sc: &sc,
            law,
            topo,
            net: &net,
            keys: &keys,
            master: &master,
            log_dir: &log_dir,
            attacker,
            restart_at,
            opts,
            t0,
        })?,
    };
    let wall_s = t0.elapsed().as_secs_f64();
    // Per layer, the agents' counters summed: the layer's traffic as with one node.
    let mut stats: Vec<NodeStats> = Vec::new();
    for layer in Layer::BOTH {
        let mut agg = NodeStats {
            node: layer.name().into(),
            ..NodeStats::default()
        };
        for s in per_node
            .iter()
            .filter(|s| s.node.starts_with(&format!("{}-", layer.name())))
        {
            agg.absorb(s);
            agg.startup_s = agg.startup_s.max(s.startup_s);
        }
        agg.starts = if restart_at[layer.index()].is_some() {
            2
        } else {
            1
        };
        stats.push(agg);
    }
    if let Some(a) = per_node.iter().find(|s| s.node == "attacker") {
        stats.push(a.clone());
    }
    let tick = tick_period(&sc, &net);
    let (run, events) = merge_agents(&sc, &log_dir, tick)?;
    let mut base = auxlayer::metrics::summarize(&sc, &run);
    base.method = nodes_method(tick);
    let mut summary = serde_json::to_value(&base).expect("summary serializes");
    let mut network = network_section(&stats, &net, startup_s.max(ready_at), wall_s, tick, opts);
    add_baseline(&mut network, baseline.as_ref());
    let link_lat = |l: &str| {
        let s = stats_of(&stats, l).expect("both layers");
        let mut v = s.link_rtt_us.clone();
        json!({
            "sent": s.links_sent,
            "lost": s.links_lost,
            "delivered": s.links_delivered,
            "out_of_order": s.link_out_of_order,
            "rejected": s.link_rejected,
            "latency_us": Latency::of(&mut v),
        })
    };
    network["links"] = link_lat("physical");
    network["aux_links"] = link_lat("auxiliary");
    network["split"] = json!({
        "mode": "agents",
        "agents_per_layer": n,
        "nodes": per_node.len(),
        "sessions": per_node.len() + 1,
    });
    network["nodes"] = json!(per_node
        .iter()
        .map(|s| json!({"node": s.node, "startup_s": s.startup_s, "sent": s.sent, "links_sent": s.links_sent}))
        .collect::<Vec<_>>());
    let median_latency_s = median_latency_s(&stats, net.time_scale);
    let prediction = prediction(
        &ns.text,
        &sc,
        &run,
        tick_period(&sc, &net),
        median_latency_s,
    )?;
    summary["network"] = network;
    summary["prediction"] = prediction;
    Ok(NetOutcome {
        run,
        summary,
        base,
        events,
        wall_s,
        startup_s: ready_at,
    })
}

/// What [`agents_on_zenoh`] needs.
struct AgentsRun<'a> {
    sc: &'a Arc<auxlayer::Scenario>,
    law: Arc<auxlayer_core::ConsensusLaw>,
    topo: Arc<crate::agent::Topology>,
    net: &'a crate::config::NetworkConfig,
    keys: &'a Keys,
    master: &'a MasterKey,
    log_dir: &'a Path,
    attacker: bool,
    restart_at: [Option<f64>; 2],
    opts: &'a NetOptions,
    t0: Instant,
}

/// `--split agents` on zenoh: a router, one thread and client session per agent node
/// (and the attacker), the start agreed, the nodes joined. Returns every node's counters,
/// the slowest node's start-up and the wall time at which all were ready.
#[allow(clippy::type_complexity)]
fn agents_on_zenoh(
    r: AgentsRun<'_>,
) -> Result<(Vec<NodeStats>, f64, f64, Option<crate::probe::Baseline>), String> {
    use crate::split::{run_agent, run_attacker, AgentSpec, AttackerSpec};
    let AgentsRun {
        sc,
        law,
        topo,
        net,
        keys,
        master,
        log_dir,
        attacker,
        restart_at,
        opts,
        t0,
    } = r;
    let n = sc.agents();
    let endpoint = match &opts.listen {
        Some(e) => e.clone(),
        None => format!("tcp/127.0.0.1:{}", free_port()?),
    };
    let router = zenoh::open(zenoh_config(
        "router",
        std::slice::from_ref(&endpoint),
        &[],
    )?)
    .wait()
    .map_err(crate::runtime::zerr_owned(format!(
        "opening the router on {endpoint}"
    )))?;
    let (ready_tx, ready_rx) = mpsc::channel();
    let mut start_txs = Vec::new();
    let mut handles = Vec::new();
    let client = || zenoh_config("client", &[], std::slice::from_ref(&endpoint));
    let view = Arc::new(Mutex::new(LiveView::default()));
    let _status_sub = subscribe_view(&router, keys, &view)?;
    let start_ns = Arc::new(Mutex::new(0u64));
    let downtime = opts.downtime.unwrap_or(0.5);
    for layer in Layer::BOTH {
        for i in 0..n {
            let (stx, srx) = mpsc::channel();
            start_txs.push(stx);
            let restart = restart_at[layer.index()];
            let make = {
                let (sc, law, topo) = (sc.clone(), law.clone(), topo.clone());
                let (net, keys, master) = (net.clone(), keys.clone(), master.clone());
                let (log_dir, endpoint) = (log_dir.to_path_buf(), endpoint.clone());
                move |start: Start,
                      stop_at: Option<f64>,
                      resume: bool|
                      -> Result<AgentSpec, String> {
                    Ok(AgentSpec {
                        layer,
                        agent: i,
                        scenario: sc.clone(),
                        law: law.clone(),
                        topo: topo.clone(),
                        net: net.clone(),
                        keys: keys.clone(),
                        master: Some(master.clone()),
                        zenoh: zenoh_config("client", &[], std::slice::from_ref(&endpoint))?,
                        log_dir: log_dir.clone(),
                        start,
                        stop_at,
                        resume,
                    })
                }
            };
            let first = make(
                Start::Handshake {
                    ready: ready_tx.clone(),
                    start: srx,
                },
                restart,
                false,
            )?;
            let start_ns = start_ns.clone();
            let scale = net.time_scale;
            handles.push(
                std::thread::Builder::new()
                    .name(crate::split::agent_name(layer, i))
                    .stack_size(1 << 20)
                    .spawn(move || -> Result<NodeStats, String> {
                        let stats = run_agent(first)?;
                        if restart.is_none() {
                            return Ok(stats);
                        }
                        std::thread::sleep(Duration::from_secs_f64(downtime / scale));
                        let at = *start_ns.lock().expect("start lock");
                        run_agent(make(Start::At(at), None, true)?)
                    })
                    .map_err(|e| format!("cannot start a node thread: {e}"))?,
            );
        }
    }
    if attacker {
        let (stx, srx) = mpsc::channel();
        start_txs.push(stx);
        let spec = AttackerSpec {
            scenario: sc.clone(),
            net: net.clone(),
            keys: keys.clone(),
            zenoh: client()?,
            log_dir: log_dir.to_path_buf(),
            start: Start::Handshake {
                ready: ready_tx.clone(),
                start: srx,
            },
        };
        handles.push(std::thread::spawn(move || run_attacker(spec)));
    }
    drop(ready_tx);
    let mut startup_s: f64 = 0.0;
    for _ in 0..start_txs.len() {
        match ready_rx.recv_timeout(Duration::from_secs(120)) {
            Ok((_, s)) => startup_s = startup_s.max(s),
            Err(_) => break,
        }
    }
    let ready_at = t0.elapsed().as_secs_f64();
    let start = now_ns() + 50_000_000;
    *start_ns.lock().expect("start lock") = start;
    for tx in &start_txs {
        let _ = tx.send(start);
    }
    drop(start_txs);
    let probe = start_probe(client()?, client()?, keys, sc, net);
    let live = opts.live && std::io::stderr().is_terminal();
    let results = join_nodes(handles, live.then_some(&*view))?;
    let baseline = probe.and_then(|p| p.finish().ok());
    let _ = router.close().wait();
    let mut per_node = Vec::new();
    for r in results {
        per_node.push(r?);
    }
    Ok((per_node, startup_s, ready_at, baseline))
}

/// Starts the bare-zenoh probe beside the nodes (`crate::probe`): a message every 5 ms
/// of wall time for the run's duration, at most 4,000; `None` if its sessions could not
/// open (the summary then has no baseline).
fn start_probe(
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

/// `network.bare_zenoh` (what zenoh alone took between two sessions like the nodes',
/// during the run) and `network.latency_vs_bare` (each layer's event latency p50 and p99
/// over the baseline's p50).
fn add_baseline(network: &mut Value, b: Option<&crate::probe::Baseline>) {
    let Some(b) = b.filter(|b| b.messages > 0 && b.latency_us.p50 > 0.0) else {
        network["bare_zenoh"] = Value::Null;
        network["latency_vs_bare"] = Value::Null;
        return;
    };
    network["bare_zenoh"] = json!({
        "messages": b.messages,
        "latency_us": b.latency_us,
        "what": "one-way latency of timestamped messages between two extra sessions configured like the nodes', on the same router, during the run",
    });
    let ratio = |l: &str, q: &str| {
        network[l]["latency_us"][q]
            .as_f64()
            .map(|v| v / b.latency_us.p50)
    };
    network["latency_vs_bare"] = json!({
        "physical": { "p50": ratio("physical", "p50"), "p99": ratio("physical", "p99") },
        "auxiliary": { "p50": ratio("auxiliary", "p50"), "p99": ratio("auxiliary", "p99") },
        "note": "each layer's event latency percentiles over the bare-zenoh median",
    });
}

/// Merges the agent nodes' logs of `--split agents` (`<log_dir>/<layer>-<i>/`) into a
/// [`Run`]: rows joined on the tick (every agent records on the same grid), events with
/// their agent, per-agent counts and smallest intervals. `max ||x'||` and `max ||d||`
/// are bounded above by the agents' own maxima (`sqrt(sum_i max |x_i'|^2)`): no node sees
/// the whole layer at one instant.
pub fn merge_agents(
    sc: &auxlayer::Scenario,
    log_dir: &Path,
    tick: f64,
) -> Result<(Run, Vec<SentEvent>), String> {
    use crate::split::agent_name;
    use auxlayer_core::AgentId;
    let n = sc.agents();
    let mut rows: [Vec<Vec<Vec<f64>>>; 2] = [Vec::new(), Vec::new()];
    let mut fins: [Vec<NodeFinal>; 2] = [Vec::new(), Vec::new()];
    let mut events = Vec::new();
    let mut count: [Vec<u64>; 2] = [vec![0; n], vec![0; n]];
    let mut min_interval: [Vec<f64>; 2] = [vec![f64::INFINITY; n], vec![f64::INFINITY; n]];
    for layer in Layer::BOTH {
        let li = layer.index();
        for i in 0..n {
            let dir = log_dir.join(agent_name(layer, i));
            rows[li].push(read_csv(&dir.join("samples.csv"))?);
            fins[li].push(read_json(&dir.join("final.json"))?);
            let mut last = 0.0;
            for e in read_csv(&dir.join("events.csv"))? {
                if e[1] > 0.0 {
                    events.push((e[0], layer, i as u32 + 1, e[1] as u64));
                    count[li][i] += 1;
                    min_interval[li][i] = min_interval[li][i].min(e[0] - last);
                    last = e[0];
                }
            }
        }
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let idx = |t: f64| (t / tick).round() as i64;
    let (eta0, nu0) = if sc.trigger.is_per_agent() {
        sc.internal_initial()
    } else {
        (sc.eta0, sc.nu0)
    };
    let mut traj = Trajectory {
        columns: auxlayer::sim::Columns {
            agents: (0..n).collect(),
            internal: n,
            extra: 0,
            all: true,
        },
        ..Trajectory::default()
    };
    let mut ptr = [vec![0usize; n], vec![0usize; n]];
    let grid: Vec<f64> = rows[0]
        .first()
        .map_or(Vec::new(), |r| r.iter().map(|r| r[0]).collect());
    for &t in &grid {
        let k = idx(t);
        let mut y = vec![0.0; 4 * n];
        let mut d2 = 0.0;
        for layer in Layer::BOTH {
            let li = layer.index();
            let init = match layer {
                Layer::Physical => (&sc.initial_x, eta0),
                Layer::Auxiliary => (&sc.initial_z, nu0),
            };
            for i in 0..n {
                let r = &rows[li][i];
                let p = &mut ptr[li][i];
                while *p + 1 < r.len() && idx(r[*p + 1][0]) <= k {
                    *p += 1;
                }
                let (s, w, d) = match r.get(*p).filter(|r| idx(r[0]) <= k) {
                    Some(r) => (r[1], r[2], r[3]),
                    None => (init.0[i], init.1, 0.0),
                };
                y[li * n + i] = s;
                y[2 * n + li * n + i] = w;
                if layer == Layer::Physical {
                    d2 += d * d;
                }
            }
        }
        traj.t.push(t);
        traj.y.push(&y);
        traj.d_norm.push(d2.sqrt());
    }
    let completed = fins.iter().flatten().all(|f| f.completed);
    let t_final = traj.t.last().copied().unwrap_or(0.0);
    let y_final = traj.y.last().map(<[f64]>::to_vec).unwrap_or_default();
    let rss = |v: &[NodeFinal], f: fn(&NodeFinal) -> f64| {
        v.iter().map(|x| f(x) * f(x)).sum::<f64>().sqrt()
    };
    let run = Run {
        trajectory: traj,
        events: events
            .iter()
            .map(|e| Event {
                t: e.0,
                layer: e.1,
                agent: Some(AgentId::new(e.2)),
            })
            .collect(),
        senders: auxlayer::sim::SenderStats {
            count,
            min_interval,
        },
        stats: Stats::default(),
        observed: Observed {
            max_dx: rss(&fins[0], |f| f.max_rate),
            max_dz: rss(&fins[1], |f| f.max_rate),
            max_d_norm: rss(&fins[0], |f| f.max_d_norm),
            min_internal: fins
                .iter()
                .flatten()
                .map(|f| f.min_internal)
                .fold(f64::INFINITY, f64::min),
            max_abs_u: fins[0]
                .iter()
                .map(|f| f.max_abs_u.first().copied().unwrap_or(0.0))
                .collect(),
            saturated_time: vec![0.0; n],
            max_rate: [
                fins[0].iter().map(|f| f.max_rate).collect(),
                fins[1].iter().map(|f| f.max_rate).collect(),
            ],
        },
        termination: termination_of(sc, fins.iter().flatten(), completed, t_final),
        t_final,
        y_final,
    };
    Ok((run, events))
}

#[cfg(test)]
mod latency_tests {
    use super::*;

    fn node(name: &str, latency_us: &[f64]) -> NodeStats {
        NodeStats {
            node: name.into(),
            latency_us: latency_us.to_vec(),
            ..NodeStats::default()
        }
    }

    /// Catches the prediction's delay left in wall time (`time_scale` not applied): the
    /// median one-way latency of the layers' messages (the attacker's left out), in
    /// seconds of run time, is the wall median times `time_scale`, and it is the
    /// `hardware.delay` the prediction runs with.
    #[test]
    fn the_prediction_delay_is_the_wall_median_in_run_time() {
        let stats = [
            node("physical", &[400.0, 100.0, 900.0]),
            node("auxiliary", &[300.0, 700.0]),
            node("attacker", &[1e6, 2e6, 3e6, 4e6, 5e6, 6e6]),
        ];
        // The layers' five latencies sorted: 100, 300, 400, 700, 900 us; the median 400 us.
        let wall_median_s = 400e-6;
        for time_scale in [1.0, 10.0, 0.5] {
            let got = median_latency_s(&stats, time_scale);
            let want = wall_median_s * time_scale;
            assert!(
                (got - want).abs() <= 1e-15,
                "time_scale {time_scale}: delay {got} s of run time, expected {want}"
            );
            let delay = prediction_overrides(1e-3, got)
                .into_iter()
                .find_map(|o| o.strip_prefix("hardware.delay=").map(str::to_string))
                .expect("a hardware.delay override");
            let delay: f64 = delay.parse().unwrap();
            assert!((delay - want).abs() <= 1e-15, "hardware.delay={delay}");
        }
    }
}
