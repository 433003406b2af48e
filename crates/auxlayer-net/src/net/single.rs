//! A single-layer protocol on the network (`[protocol] kind = "none"`, `"w-msr"`,
//! `"et-w-msr"` or a registered one): one node per physical agent, each computing its
//! input by the protocol from what it hears on its links (`crate::agent`), the attacker
//! on the links (`crate::tamper`), on zenoh or in memory. The agents' logs are merged
//! into the simulator's [`SingleRun`], and the summary is the simulator's
//! ([`SingleSummary`]) with `network` and `prediction`.

use super::agents::launch_agents;
use super::launch::prepare;
use super::merge::{read_csv, read_json, termination_of};
use super::nodes::Launched;
use super::options::*;
use super::summary::{nodes_method, rel, stats_of};
use crate::config::NetScenario;
use crate::error::{NetError, Result};
use crate::node::tick_period;
use crate::runtime::NodeFinal;
use crate::stats::{Latency, NodeStats};
use auxlayer::single::{simulate_single, write_single, SingleRun, SingleStats, SingleSummary};
use auxlayer::Scenario;
use auxlayer_core::protocol::Received;
use auxlayer_core::Layer;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// What `auxlayer net` produced for a single-layer protocol.
#[derive(Debug)]
pub struct SingleNetOutcome {
    /// The merged run, as the simulator of single-layer protocols would return it.
    pub run: SingleRun,
    /// `summary.json`: the simulator's summary plus `network` and `prediction`.
    pub summary: Value,
    /// The simulator's summary of the merged run.
    pub base: SingleSummary,
    /// Wall-clock seconds of the whole command (start-up included).
    pub wall_s: f64,
    /// Wall-clock seconds until every node was matched and ready.
    pub startup_s: f64,
}

/// Runs a single-layer protocol with one node per physical agent (the only split it
/// has: each agent applies the protocol to what it hears) and merges their logs.
pub fn run_net_single(ns: NetScenario, opts: &NetOptions) -> Result<SingleNetOutcome> {
    let Some(protocol) = ns.scenario.protocol.single() else {
        return Err(NetError::Config(format!(
            "protocol.kind = {:?} runs with the auxiliary layer: use `run_net`",
            ns.scenario.protocol.kind
        )));
    };
    if ns.network.attack == crate::config::AttackMode::Local
        && !crate::tamper::attacked_links(&ns.scenario).is_empty()
    {
        return Err(NetError::Config(format!(
            "`network.attack` = \"local\" with `protocol.kind` = {:?}: expected \"relay\" (the protocol reads each link, so the attack must be on the links: the attacker node puts it there)",
            ns.scenario.protocol.kind
        )));
    }
    if opts.feed.is_some() {
        return Err(NetError::Config(
            "the live feed (--foxglove) comes from the layer nodes of the auxiliary layer's protocol".into(),
        ));
    }
    let p = prepare(ns, opts)?;
    let (launched, _) = launch_agents(&p, opts)?;
    let (sc, net) = (&p.sc, &p.net);
    let tick = tick_period(sc, net);
    let mut run = merge_single(sc, &p.log_dir, tick)?;
    run.protocol = protocol.name().to_string();
    let per_node = &launched.stats;
    run.stats.link_messages = per_node
        .iter()
        .filter(|s| s.node != "attacker")
        .map(|s| s.links_sent)
        .sum();
    let mut base = SingleSummary::of(sc, &run);
    base.method = nodes_method(tick);
    let wall_s = p.t0.elapsed().as_secs_f64();
    let mut summary = serde_json::to_value(&base).expect("summary serializes");
    summary["network"] = network(per_node, &launched, net, tick, wall_s, opts);
    summary["prediction"] = prediction(&p.text, sc, &run, tick)?;
    Ok(SingleNetOutcome {
        run,
        summary,
        base,
        wall_s,
        startup_s: launched.ready_at,
    })
}

/// `network`: the physical agents' link messages (summed), the attacker's counters,
/// the ticks' timing, the nodes.
fn network(
    per_node: &[NodeStats],
    l: &Launched,
    net: &crate::config::NetworkConfig,
    tick: f64,
    wall_s: f64,
    opts: &NetOptions,
) -> Value {
    let mut agg = NodeStats {
        node: Layer::Physical.name().into(),
        ..NodeStats::default()
    };
    for s in per_node.iter().filter(|s| s.node != "attacker") {
        agg.absorb(s);
        agg.startup_s = agg.startup_s.max(s.startup_s);
    }
    let mut stats = vec![agg];
    if let Some(a) = stats_of(per_node, "attacker") {
        stats.push(a.clone());
    }
    let mut out = super::summary::network_section(
        &stats,
        net,
        l.startup_s.max(l.ready_at),
        wall_s,
        tick,
        opts,
    );
    let obj = out.as_object_mut().expect("an object");
    obj.remove("physical");
    obj.remove("auxiliary");
    let p = &stats[0];
    let mut lat = p.link_rtt_us.clone();
    out["links"] = json!({
        "sent": p.links_sent,
        "lost": p.links_lost,
        "delivered": p.links_delivered,
        "out_of_order": p.link_out_of_order,
        "rejected": p.link_rejected,
        "latency_us": Latency::of(&mut lat),
    });
    out["split"] = json!({
        "mode": "agents",
        "agents_per_layer": per_node.iter().filter(|s| s.node != "attacker").count(),
        "nodes": per_node.len(),
        "sessions": per_node.len() + 1,
        "layers": ["physical"],
    });
    out["nodes"] = json!(per_node
        .iter()
        .map(|s| json!({"node": s.node, "startup_s": s.startup_s, "links_sent": s.links_sent}))
        .collect::<Vec<_>>());
    out
}

/// The simulator's settings for the prediction of a single-layer protocol on the
/// network: Euler steps of the nodes' tick, so that a broadcast condition is checked
/// where the nodes check it, after each tick (never at `t = 0`).
pub fn single_prediction_overrides(tick: f64) -> Vec<String> {
    vec![
        "solver.method=\"euler\"".to_string(),
        format!("solver.dt={tick:e}"),
    ]
}

/// `prediction`: the simulator of single-layer protocols on the same scenario with the
/// nodes' tick semantics ([`single_prediction_overrides`]), and the networked run's
/// differences from it.
fn prediction(text: &str, sc: &Scenario, run: &SingleRun, tick: f64) -> Result<Value> {
    let overrides = single_prediction_overrides(tick);
    let predicted =
        crate::config::load_text(text, Path::new("scenario.toml"), &sc.name, &overrides)
            .map_err(|e| {
                NetError::Config(format!(
                    "the simulator's prediction ({}): {e}",
                    overrides.join(" ")
                ))
            })?
            .scenario;
    let protocol = predicted
        .protocol
        .single()
        .expect("a single-layer protocol");
    let sim = simulate_single(&predicted, protocol.as_ref());
    let n = sc.agents();
    let sim_summary = SingleSummary::of(&predicted, &sim);
    let avg = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let (x_net, x_sim) = (&run.y_final[..n], &sim.y_final[..n]);
    let max_abs_x = x_net
        .iter()
        .zip(x_sim)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max);
    let (got, want) = (run.broadcasts(), sim.broadcasts());
    Ok(json!({
        "note": "the simulator of single-layer protocols on the same scenario with Euler steps of the nodes' tick (broadcast conditions checked after each step, as the nodes check them at their ticks); the nodes integrate with RK4 between their ticks, send their link values every network.link_every ticks (event-triggered: at the ticks their condition holds) and their messages take the network's latency; differences = networked run minus prediction",
        "overrides": overrides,
        "tick_s": tick,
        "simulator": serde_json::to_value(&sim_summary).expect("serializes"),
        "differences": {
            "broadcasts": got as i64 - want as i64,
            "broadcasts_rel": rel(got as f64, want as f64),
            "per_agent": run.per_agent.iter().zip(&sim.per_agent).map(|(a, b)| *a as i64 - *b as i64).collect::<Vec<_>>(),
            "x_avg": avg(x_net) - avg(x_sim),
            "max_abs_x": max_abs_x,
            "max_abs_error": run.final_error(sc.leader, n) - sim.final_error(sc.leader, n),
        },
    }))
}

/// Merges the physical agents' logs (`<log_dir>/physical-<i>/`) into a [`SingleRun`]:
/// rows joined on the tick (every agent records on the same grid), broadcasts with
/// their agent, per-agent counts and smallest intervals.
///
/// From the values each follower held of its neighbours (its log's `heard` columns)
/// and the states those neighbours had at the same tick:
/// - `d_norm`: `||d||` with `d_i = sum_j (r_ij - x_j)` over the attacked links into `i`
///   (what the links added to the senders' states; under an event-triggered protocol
///   it includes the sender's own sampling error `xhat_j - x_j`);
/// - `trusted_compromised_s`: the time during which some follower that is not
///   compromised kept (by the protocol's own selection) a value received on a link the
///   attack altered then, counted on the recording grid.
pub fn merge_single(sc: &Scenario, log_dir: &Path, tick: f64) -> Result<SingleRun> {
    use crate::split::agent_name;
    let n = sc.agents();
    let law = sc.law();
    let topo = crate::agent::Topology::of_scenario(sc, &law);
    let protocol = sc.protocol.single().expect("a single-layer protocol");
    let mut rows = Vec::with_capacity(n);
    let mut fins: Vec<NodeFinal> = Vec::with_capacity(n);
    let mut events = Vec::new();
    let mut per_agent = vec![0u64; n];
    let mut min_interval = vec![f64::INFINITY; n];
    for i in 0..n {
        let dir = log_dir.join(agent_name(Layer::Physical, i));
        rows.push(read_csv(&dir.join("samples.csv"))?);
        fins.push(read_json(&dir.join("final.json"))?);
        let mut last = f64::NAN;
        for e in read_csv(&dir.join("events.csv"))? {
            if e[1] > 0.0 {
                events.push((e[0], i));
                per_agent[i] += 1;
                if last.is_finite() {
                    min_interval[i] = min_interval[i].min(e[0] - last);
                }
                last = e[0];
            }
        }
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    // The attacked links into each follower: (sender, index in the attack's own links
    // when it gives them, for `link_active`).
    let ends = sc.attack.link_ends();
    let mut attacked_into: Vec<Vec<(usize, Option<usize>)>> = vec![Vec::new(); n];
    for l in crate::tamper::attacked_links(sc) {
        let k = ends
            .as_ref()
            .and_then(|e| e.iter().rposition(|&(f, t)| f == l.from && t == l.to));
        attacked_into[l.to].push((l.from, k));
    }
    let mut compromised = vec![false; n];
    for &j in sc.attack.compromised() {
        compromised[j] = true;
    }
    let idx = |t: f64| (t / tick).round() as i64;
    let grid: Vec<f64> = rows
        .first()
        .map_or(Vec::new(), |r| r.iter().map(|r| r[0]).collect());
    let mut ptr = vec![0usize; n];
    let mut run = SingleRun {
        protocol: protocol.name().to_string(),
        t: Vec::with_capacity(grid.len()),
        rows: auxlayer::sim::Rows::with_width(n),
        agents: (0..n).collect(),
        tracking: Vec::with_capacity(grid.len()),
        d_norm: Vec::with_capacity(grid.len()),
        events,
        per_agent,
        min_interval,
        stats: SingleStats::default(),
        termination: auxlayer::sim::Termination::Completed,
        t_final: 0.0,
        y_final: Vec::new(),
        truncated_at: None,
        compromised: sc.attack.compromised().to_vec(),
    };
    let (mut x, mut heard) = (vec![0.0; n], vec![Vec::new(); n]);
    let (mut d_agg, mut received, mut keep) = (vec![0.0; n], Vec::new(), Vec::new());
    let mut last_t = 0.0;
    for &t in &grid {
        let k = idx(t);
        for i in 0..n {
            let r = &rows[i];
            let p = &mut ptr[i];
            while *p + 1 < r.len() && idx(r[*p + 1][0]) <= k {
                *p += 1;
            }
            // t, state, internal, d, then the neighbours' values heard.
            match r.get(*p).filter(|r| idx(r[0]) <= k) {
                Some(r) => {
                    x[i] = r[1];
                    heard[i] = r[4..].to_vec();
                }
                None => {
                    x[i] = sc.initial_x[i];
                    heard[i] = topo.hears[0][i].iter().map(|&j| sc.initial_x[j]).collect();
                }
            }
        }
        if ends.is_none() {
            sc.attack.apply(t, &x, &mut d_agg);
        }
        let (mut d2, mut trusted) = (0.0, false);
        for i in 0..n {
            let nb = &topo.hears[0][i];
            let r_of = |j: usize| {
                nb.iter()
                    .position(|&m| m == j)
                    .and_then(|c| heard[i].get(c))
            };
            let di: f64 = attacked_into[i]
                .iter()
                .filter_map(|&(j, _)| r_of(j).map(|r| r - x[j]))
                .sum();
            d2 += di * di;
            if compromised[i] || trusted || attacked_into[i].is_empty() {
                continue;
            }
            received.clear();
            for (c, &j) in nb.iter().enumerate() {
                let weight = law.a.row(i).find(|&(col, _)| col == j).map_or(0.0, |e| e.1);
                received.push(Received {
                    from: j as u32,
                    weight,
                    value: heard[i].get(c).copied().unwrap_or(f64::NAN),
                });
            }
            keep.clear();
            keep.resize(received.len(), true);
            protocol.select(x[i], &mut received, &mut keep);
            trusted = received.iter().zip(&keep).any(|(r, &kept)| {
                kept && attacked_into[i].iter().any(|&(j, k)| {
                    j == r.from as usize
                        && match k {
                            Some(k) => sc.attack.link_active(t, k),
                            None => d_agg[i] != 0.0,
                        }
                })
            });
        }
        if trusted {
            run.stats.trusted_compromised_s += t - last_t;
        }
        last_t = t;
        run.t.push(t);
        run.rows.push(&x);
        run.tracking.push(
            x.iter()
                .zip(&compromised)
                .filter(|(_, &c)| !c)
                .map(|(v, _)| (v - sc.leader).abs())
                .fold(0.0, f64::max),
        );
        run.d_norm.push(d2.sqrt());
    }
    run.stats.steps = (run.t.last().copied().unwrap_or(0.0) / tick).round() as u64;
    let completed = fins.iter().all(|f| f.completed);
    run.t_final = run.t.last().copied().unwrap_or(0.0);
    run.y_final = x;
    run.termination = termination_of(sc, fins.iter(), completed, run.t_final);
    Ok(run)
}

/// Writes the outputs of `auxlayer run` of a single-layer protocol (trajectory,
/// broadcasts, summary with `network` and `prediction`, effective scenario with
/// `[network]`) into `dir`.
pub fn write_single_outputs(
    dir: &Path,
    sc: &Scenario,
    text: &str,
    o: &SingleNetOutcome,
) -> Result<Vec<PathBuf>> {
    let files = write_single(dir, sc, &o.run, &o.base)?;
    let w = |p: PathBuf, s: String| -> Result<PathBuf> {
        std::fs::write(&p, s).map_err(NetError::io("write", &p))?;
        Ok(p)
    };
    w(
        dir.join("summary.json"),
        serde_json::to_string_pretty(&o.summary).expect("serializes") + "\n",
    )?;
    w(dir.join("scenario.toml"), text.to_string())?;
    Ok(files)
}
