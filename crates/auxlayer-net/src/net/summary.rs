//! `summary.json`'s `network` and `prediction` sections, and the outputs of a run.

use super::options::*;
use crate::config::load_text;
use crate::error::{NetError, Result};
use crate::stats::{Latency, Lateness, LayerNet, NodeStats, KEPT_LATE_FRACTION};
use auxlayer::number::number;
use auxlayer::sim::{Event, Run};
use auxlayer_core::Layer;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

pub(super) fn stats_of<'a>(stats: &'a [NodeStats], node: &str) -> Option<&'a NodeStats> {
    stats.iter().find(|s| s.node == node)
}

pub(super) fn network_section(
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
        "rejected": p.link_rejected,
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
    out["dropped_before_start"] = json!(stats.iter().map(|s| s.dropped_before_start).sum::<u64>());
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

/// The tick-rate warning of one node (`auxlayer node`, a layer or an agent node) from
/// its own counters: the figures `auxlayer net` prints for its run ([`timing_section`]),
/// worded for the node (a node alone prints no prediction); `None` when the node kept
/// its tick rate, or for the attacker (no deadlines of its own).
pub fn node_timing_warning(
    stats: &NodeStats,
    sc: &auxlayer::Scenario,
    net: &crate::config::NetworkConfig,
) -> Option<String> {
    if stats.node == "attacker" || stats.lateness.kept() {
        return None;
    }
    let tick = crate::config::tick_period(sc, net);
    Some(format!(
        "the {} node could not keep its tick rate: {}; `auxlayer merge` compares the run merged from the nodes' logs with a prediction that assumes every tick on time, so its differences from it will measure this machine's scheduling as well as the network ({})",
        stats.node,
        late_ticks_figures(&stats.lateness, tick, net.time_scale),
        TIMING_ADVICE
    ))
}

/// What to do about ticks that are not kept.
const TIMING_ADVICE: &str =
    "lower network.tick_rate or network.time_scale, or run on fewer busy cores";

/// How late ticks ran, in words: `12 of 5000 ticks (0.24%) started more than one tick
/// (400 us of wall time) late, ...`.
fn late_ticks_figures(l: &Lateness, tick: f64, time_scale: f64) -> String {
    format!(
        "{} of {} ticks ({}%) started more than one tick ({} us of wall time) late, {} more than ten ticks late, the latest by {} ms",
        l.over_one,
        l.ticks,
        number(100.0 * l.late_fraction()),
        number((tick / time_scale * 1e6).round()),
        l.over_ten,
        number(l.max_us.round() / 1e3),
    )
}

/// `network.timing`: how late the layers' nodes ran their ticks (the attacker, which
/// relays what arrives, has no deadlines of its own), whether they kept the tick rate
/// ([`Lateness::kept`]), and the warnings a run that did not must print.
pub(super) fn timing_section(
    stats: &[NodeStats],
    tick: f64,
    time_scale: f64,
) -> (Value, Vec<String>) {
    let mut l = Lateness::default();
    for s in stats.iter().filter(|s| s.node != "attacker") {
        l.add(&s.lateness);
    }
    let tick_wall_us = tick / time_scale * 1e6;
    let kept = l.kept();
    let mut warnings = Vec::new();
    if !kept {
        warnings.push(format!(
            "the nodes could not keep their tick rate: {}; the prediction assumes every tick on time, so the run's differences from it measure this machine's scheduling as well as the network ({TIMING_ADVICE})",
            late_ticks_figures(&l, tick, time_scale),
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

pub(super) fn counts(events: &[Event]) -> [usize; 2] {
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

pub(super) fn rel(a: f64, b: f64) -> f64 {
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
pub(super) fn prediction(
    text: &str,
    sc: &auxlayer::Scenario,
    run: &Run,
    tick: f64,
    median_latency_s: f64,
) -> Result<Value> {
    let n = sc.agents();
    let overrides = prediction_overrides(tick, median_latency_s);
    let predicted = load_text(text, Path::new("scenario.toml"), &sc.name, &overrides)
        .map_err(|e| {
            NetError::Config(format!(
                "the simulator's prediction ({}): {e}",
                overrides.join(" ")
            ))
        })?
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
) -> Result<Vec<PathBuf>> {
    let files = auxlayer::output::write_run(dir, sc, &o.run, &o.base)?;
    let w = |p: PathBuf, s: String| -> Result<PathBuf> {
        std::fs::write(&p, s).map_err(NetError::io("write", &p))?;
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

/// `network.bare_zenoh` (what zenoh alone took between two sessions like the nodes',
/// during the run) and `network.latency_vs_bare` (each layer's event latency p50 and p99
/// over the baseline's p50).
pub(super) fn add_baseline(network: &mut Value, b: Option<&crate::probe::Baseline>) {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The warning wrote `(1.5%)`, `(5000 us ...)` and `the latest by 20.9 ms` with
    /// fixed decimals; its numbers are written as every command writes them, the
    /// lateness rounded to whole microseconds first.
    #[test]
    fn the_tick_rate_warning_writes_numbers_as_the_commands_do() {
        let mut s = NodeStats {
            node: "physical".into(),
            ..Default::default()
        };
        for _ in 0..97 {
            s.lateness.tick(0, 1_000_000);
        }
        for late_ns in [2_000_000, 3_000_000, 20_913_700] {
            s.lateness.tick(late_ns, 1_000_000);
        }
        let (_, w) = timing_section(&[s], 1e-3, 1.0);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("3 of 100 ticks (3%) started more than one tick (1000 us of wall time) late, 1 more than ten ticks late, the latest by 20.914 ms;"),
            "{}",
            w[0]
        );
    }

    /// `auxlayer node` warned of nothing when it fell behind its ticks: one node's
    /// counters give the figures of `auxlayer net`'s warning, and none when it kept the
    /// rate. The node's warning speaks of the node, not of "the prediction", which a
    /// node alone does not print; `net`'s keeps it.
    #[test]
    fn one_node_late_on_its_ticks_gets_the_net_warning_s_figures() {
        let path = std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/paper-simulation.toml"
        ));
        let ns = crate::config::load(path, &[]).expect("loads");
        let tick = crate::config::tick_period(&ns.scenario, &ns.network);
        let tick_ns = (tick / ns.network.time_scale * 1e9) as u64;
        let mut s = NodeStats {
            node: "physical".into(),
            ..Default::default()
        };
        for _ in 0..100 {
            s.lateness.tick(0, tick_ns);
        }
        assert_eq!(node_timing_warning(&s, &ns.scenario, &ns.network), None);
        for _ in 0..50 {
            s.lateness.tick(3 * tick_ns, tick_ns);
        }
        let w = node_timing_warning(&s, &ns.scenario, &ns.network).expect("a warning");
        let (_, net) = timing_section(std::slice::from_ref(&s), tick, ns.network.time_scale);
        let figures = "50 of 150 ticks (33.3333%) started more than one tick (1000 us of wall time) late, 0 more than ten ticks late, the latest by 3 ms";
        assert!(
            w.starts_with(&format!("the physical node could not keep its tick rate: {figures}; `auxlayer merge` compares the run merged from the nodes' logs with a prediction")),
            "{w}"
        );
        assert!(!w.contains("the prediction"), "{w}");
        assert!(
            net[0].starts_with(&format!("the nodes could not keep their tick rate: {figures}; the prediction assumes every tick on time")),
            "{net:?}"
        );
        s.node = "attacker".into();
        assert_eq!(node_timing_warning(&s, &ns.scenario, &ns.network), None);
    }
}
