//! `auxlayer net` of a single-layer protocol (`[protocol] kind = "none"`, `"w-msr"`,
//! `"et-w-msr"`): one node per physical agent, each applying the protocol to what it
//! hears, the attacker on the links; the outputs of `auxlayer run` of that protocol
//! with `network` and `prediction` in `summary.json`.
use crate::cli::NetArgs;
use crate::common::counter_lines;
use crate::net_common::{net_err, net_options, split_agents, wall_line};
use anyhow::{bail, Result};
use auxlayer::number::{number, signed};
use auxlayer_net::config::NetScenario;
use auxlayer_net::net::{run_net_single, write_single_outputs};
use serde_json::Value;
use std::process::ExitCode;

/// Runs `auxlayer net` on a scenario whose protocol has no auxiliary layer.
pub fn net_single(a: &NetArgs, ns: NetScenario) -> Result<ExitCode> {
    let kind = ns.scenario.protocol.kind.clone();
    if a.split
        .as_deref()
        .is_some_and(|s| !split_agents(s).unwrap_or(false))
    {
        crate::usage!("--split {}: protocol.kind = {kind:?} is a single-layer protocol: each physical agent applies it to what it hears, so it runs one node per agent (--split agents, the default for it)", a.split.as_deref().unwrap_or_default());
    }
    if a.ros2 || ns.network.ros2.is_some() {
        bail!("ROS 2 (--ros2, [network] ros2) is published by the layer nodes of the auxiliary layer's protocol; protocol.kind = {kind:?} runs one node per physical agent");
    }
    if a.mcap.is_some() {
        crate::usage!("--mcap records runs of the auxiliary layer's protocol; protocol.kind = {kind:?} writes trajectory.csv and events.csv");
    }
    #[cfg(feature = "foxglove")]
    if a.foxglove.is_some() {
        crate::usage!("--foxglove serves the layer nodes' feed of the auxiliary layer's protocol; protocol.kind = {kind:?} has none");
    }
    let text = ns.text.clone();
    let sc = auxlayer::Scenario::from_file(ns.scenario.file.clone(), &ns.scenario.name)?;
    let opts = net_options(a, true)?;
    let o = run_net_single(ns, &opts).map_err(net_err)?;
    let mut files = write_single_outputs(&a.out, &sc, &text, &o).map_err(net_err)?;
    if !a.no_plots {
        files.extend(crate::compare::plot_single(&a.out, &sc, &o.run)?);
    }
    let s = &o.summary;
    if a.json {
        println!("{}", serde_json::to_string_pretty(s)?);
    } else {
        let b = &o.base;
        println!(
            "{} (protocol {}, f = {}, {} agent nodes, {}): {}",
            b.name,
            b.protocol.kind,
            b.protocol.f,
            sc.agents(),
            b.method,
            b.diagnosis
        );
        if o.run.events.is_empty() && o.run.per_agent.iter().all(|&c| c == 0) {
            println!("  link messages: {}", b.stats.link_messages);
        } else {
            println!(
                "  broadcasts: {} ({} link messages)",
                b.events.physical.count, b.stats.link_messages
            );
        }
        println!(
            "  final x_avg = {}, max |x_i - x0| = {}; a follower used an attacked value {} s of {} s",
            number(b.final_state.x_avg),
            number(b.final_state.max_abs_error),
            number(b.stats.trusted_compromised_s),
            number(sc.t_end)
        );
        for l in counter_lines(&s["network"]) {
            println!("{l}");
        }
        println!(
            "{}",
            single_prediction_line(
                &s["prediction"],
                b.events.physical.count,
                b.final_state.max_abs_error
            )
        );
        println!("{}", wall_line(o.wall_s, o.startup_s));
        for n in &b.notes {
            eprintln!("note: {n}");
        }
        for f in &files {
            eprintln!("  wrote {}", f.display());
        }
    }
    if let Some(ws) = s["network"]["warnings"].as_array() {
        for w in ws.iter().filter_map(|w| w.as_str()) {
            eprintln!("warning: {w}");
        }
    }
    if o.run.termination.completed() {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("error: {}", o.run.termination.describe());
        Ok(ExitCode::from(3))
    }
}

/// The summary's line on the simulator's prediction of a single-layer run with
/// `broadcasts` broadcasts and a final `max |x_i - x0|` of `max_abs_error`. The
/// differences of `prediction.differences` (networked run minus prediction) carry a
/// sign, so the final `max |x_i - x0|`, an absolute value, is given with its predicted
/// value (the run's less that difference), as the broadcasts are; the signed ones
/// follow under their own heading.
fn single_prediction_line(p: &Value, broadcasts: u64, max_abs_error: f64) -> String {
    let d = &p["differences"];
    let f = |v: &Value| v.as_f64().unwrap_or(f64::NAN);
    format!(
        "  against the simulator (Euler at the {} Hz ticks): broadcasts {} (predicted {}), final max |x_i - x0| {} (predicted {}); run minus simulator: x_avg {}, max |x_i - x_i,sim| {}",
        number(1.0 / f(&p["tick_s"])),
        broadcasts,
        p["simulator"]["events"]["physical"]["count"],
        number(max_abs_error),
        number(max_abs_error - f(&d["max_abs_error"])),
        signed(f(&d["x_avg"])),
        number(f(&d["max_abs_x"])),
    )
}

#[cfg(test)]
mod tests {
    use super::single_prediction_line;
    use serde_json::json;

    /// A negative difference of `max |x_i - x0|` was printed under the absolute value's
    /// own label (`max |x_i - x0| -6.12678×10⁻⁶`): the line gives the run's value and the
    /// predicted one, both absolute values, and no sign after that label.
    #[test]
    fn the_prediction_line_gives_max_abs_error_as_run_and_prediction() {
        let p = json!({
            "tick_s": 1e-3,
            "simulator": {"events": {"physical": {"count": 480}}},
            "differences": {"x_avg": 2.5e-6, "max_abs_x": 1.5e-5, "max_abs_error": -0.25},
        });
        let l = single_prediction_line(&p, 482, 0.5);
        assert!(
            l.contains(
                "broadcasts 482 (predicted 480), final max |x_i - x0| 0.5 (predicted 0.75);"
            ),
            "{l}"
        );
        assert!(
            l.ends_with("run minus simulator: x_avg +2.5×10⁻⁶, max |x_i - x_i,sim| 1.5×10⁻⁵"),
            "{l}"
        );
        assert!(!l.contains("x0| -") && !l.contains("x0| +"), "{l}");
    }
}
