//! What several commands share: the Ctrl-C handling of a simulation, the printed
//! summary of a run and its plots, and the network summary's lines (`net` of either kind
//! of protocol). Imports no other command's module.

use anyhow::{Context, Result};
use auxlayer::metrics::Summary;
use auxlayer::number::{number, signed};
use auxlayer::Scenario;
use auxlayer_paper::calibrate::percent;
use auxlayer_paper::figures;

/// The first Ctrl-C stops the simulation cleanly (it ends with `termination =
/// "interrupted"` and what was simulated is written); a second one exits at once.
pub fn interrupt_on_ctrl_c() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| {
            use std::sync::atomic::Ordering;
            if auxlayer::sim::INTERRUPT.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            // (The handler runs on a thread of its own: printing here is safe.) Said
            // also when the simulation is over and the files are being written, where
            // the first Ctrl-C changes nothing.
            eprintln!(
                "\nCtrl-C: the simulation stops at its next step and what was simulated is written (if it is already being written, that finishes); press Ctrl-C again to exit at once, leaving the file being written as a hidden .partial"
            );
        });
    });
}

/// Prints the key numbers of a summary for a person (on stdout: results go to stdout,
/// progress, notes, warnings and the list of written files to stderr).
pub fn print_summary(s: &Summary) {
    let ev = |e: &auxlayer::metrics::LayerEvents| match e.min_interval {
        Some(m) => format!("{} events, smallest interval {} s", e.count, number(m)),
        None => format!("{} events", e.count),
    };
    println!(
        "{} (beta = {}, trigger {}, {}): {}",
        s.name, s.beta, s.trigger, s.method, s.diagnosis
    );
    println!("  physical:  {}", ev(&s.events.physical));
    println!("  auxiliary: {}", ev(&s.events.auxiliary));
    let tail = s
        .final_state
        .max_abs_error_last_tenth
        .map_or("n/a (the run stopped before it)".to_string(), number);
    println!(
        "  final x_avg = {}, x0 - x_avg = {}, max |x_i - x0| over the last tenth = {tail}",
        number(s.final_state.x_avg),
        number(s.final_state.leader_minus_avg)
    );
    if let (Some(bx), Some(bz)) = (s.bounds.miet_physical, s.bounds.miet_auxiliary) {
        match (s.trigger.as_str(), s.bounds.miet_static_direct) {
            ("periodic", _) => println!("  inter-event time: the period, {} s", number(bx)),
            ("static", Some(direct)) => println!(
                "  MIET bounds (with observed M_x = {}, M_z = {}): direct {} s (sound); the appendix's formula gives {} s (not sound in general)",
                number(s.bounds.observed_max_dx),
                number(s.bounds.observed_max_dz),
                number(direct),
                number(bx)
            ),
            _ => println!(
                "  MIET bounds (Theorem 2, with observed M_x = {}, M_z = {}): physical {} s, auxiliary {} s",
                number(s.bounds.observed_max_dx),
                number(s.bounds.observed_max_dz),
                number(bx),
                number(bz)
            ),
        }
    }
    for c in &s.conditions {
        println!(
            "  [{}] {}: {}",
            if c.holds { " ok " } else { "FAIL" },
            c.name,
            c.detail
        );
    }
}

/// The conclusion `run` prints under the conditions when one fails (`not guaranteed:
/// ... fails`, `auxlayer_paper::figures::bound_caveat`), indented as the summary's lines;
/// `None` when every condition holds.
pub fn caveat_line(s: &Summary) -> Option<String> {
    auxlayer_paper::figures::bound_caveat(s).map(|c| format!("  {c}"))
}

/// [`print_summary`] and then [`caveat_line`]: the summary `run`, `net` and `merge`
/// print.
pub fn print_summary_and_caveat(s: &Summary) {
    print_summary(s);
    if let Some(c) = caveat_line(s) {
        println!("{c}");
    }
}

/// Writes the plots of a run (`states`, and `events` when there are any) as PNG and SVG.
pub fn write_plots(
    dir: &std::path::Path,
    sc: &Scenario,
    run: &auxlayer::Run,
    summary: &Summary,
) -> Result<Vec<std::path::PathBuf>> {
    let mut files = Vec::new();
    for (stem, fig) in figures::run_figures(sc, run, summary) {
        files.extend(
            auxlayer_plot::save(&fig, &dir.join(stem))
                .with_context(|| format!("drawing {stem} in {}", dir.display()))?,
        );
    }
    Ok(files)
}

/// The summary's lines on the messages (`network`): each layer's samples, the link
/// messages and the attacker, every line an identity that adds up (`sent N = delivered
/// a + out of order b + stale c + lost d + not applied by the end e`) or, with one node
/// per agent, where one sample goes to several receivers, a line that says what is
/// counted where and why it is no identity (what was in flight at the end).
pub fn counter_lines(n: &serde_json::Value) -> Vec<String> {
    let u = |v: &serde_json::Value| v.as_u64().unwrap_or(0);
    let i = |v: &serde_json::Value| v.as_u64().unwrap_or(0) as i64;
    let per_agent = n["split"]["mode"].as_str() == Some("agents");
    // A node that restarted was down a while: what was sent to it then was never applied.
    let restarted = n["restarts"].as_array().is_some_and(|r| !r.is_empty());
    let rest = |r: i64| {
        if r >= 0 {
            format!(
                "not applied by the end {r} (in flight, or sent after the receiver stopped{})",
                if restarted {
                    ", or while it was down before a restart"
                } else {
                    ""
                }
            )
        } else {
            format!("{} more applied than sent (copies)", -r)
        }
    };
    let mut out = Vec::new();
    for layer in ["physical", "auxiliary"] {
        let l = &n[layer];
        if l.is_null() {
            continue;
        }
        let rj = &l["rejected"];
        let lat = format!(
            "latency p50 {:.0} us, p99 {:.0} us",
            l["latency_us"]["p50"].as_f64().unwrap_or(0.0),
            l["latency_us"]["p99"].as_f64().unwrap_or(0.0)
        );
        // Forged, replayed, malformed and ahead are messages the layer did not send (the
        // attacker's tries; a replay may also be a copy of the duplicate fault).
        let foreign = format!(
            "rejected besides, not sent by the layer: forged {}, replayed {}, malformed {}, ahead {}",
            u(&rj["forged"]),
            u(&rj["replayed"]),
            u(&rj["malformed"]),
            u(&rj["ahead"])
        );
        if per_agent {
            out.push(format!(
                "  network {layer} (event samples, each agent's first at the start; each goes to every agent that uses it, and what arrives is counted at each receiving agent): sent {}; received, not an identity with sent (each sample is counted at each of its receivers; sent times those receivers exceeds these counts by what was in flight at the end or sent after a receiver stopped): delivered {}, out of order {}, stale {}; lost {}; {foreign}; {lat}",
                u(&l["sent"]), u(&l["delivered"]), u(&l["out_of_order"]), u(&rj["stale"]), u(&l["lost"])
            ));
        } else {
            let r = i(&l["sent"])
                - i(&l["delivered"])
                - i(&l["out_of_order"])
                - i(&rj["stale"])
                - i(&l["lost"]);
            out.push(format!(
                "  network {layer} (its samples: one at the start, then one per event): sent {} = delivered {} + out of order {} + stale {} + lost {} + {}; {foreign}; {lat}",
                u(&l["sent"]), u(&l["delivered"]), u(&l["out_of_order"]), u(&rj["stale"]), u(&l["lost"]), rest(r)
            ));
        }
    }
    // One node per layer sends its link bundles round the attacker; one node per agent
    // sends a message on every directed link, and only the attacked links' go through
    // the attacker (its `relayed` count), the others straight to their receiver.
    let physical_links = if per_agent {
        "link messages of the physical layer, one per directed link and link period; only those of the attacked links go through the attacker (its line's relayed count)"
    } else {
        "link messages of the physical layer, through the attacker"
    };
    for (key, what) in [
        ("links", physical_links),
        ("aux_links", "link messages of the auxiliary layer"),
    ] {
        let l = &n[key];
        if l.is_null() {
            continue;
        }
        let rj = &l["rejected"];
        let rejected: i64 = ["forged", "replayed", "malformed", "ahead", "stale"]
            .iter()
            .map(|k| i(&rj[*k]))
            .sum();
        let r =
            i(&l["sent"]) - i(&l["delivered"]) - i(&l["out_of_order"]) - rejected - i(&l["lost"]);
        out.push(format!(
            "  network {key} ({what}): sent {} = delivered {} + out of order {} + rejected {} + lost {} + {}",
            u(&l["sent"]),
            u(&l["delivered"]),
            u(&l["out_of_order"]),
            rejected,
            u(&l["lost"]),
            rest(r)
        ));
    }
    let a = &n["attacker"];
    if !a.is_null() && n["auxiliary"].is_null() {
        // A single-layer protocol: no auxiliary samples to try on.
        out.push(format!(
            "  network attacker: link values relayed {}, of them tampered {}",
            u(&a["relayed"]),
            u(&a["tampered"])
        ));
    } else if !a.is_null() {
        let t = &a["tries"];
        let rj = &n["auxiliary"]["rejected"];
        let tries = format!(
            "tries on the auxiliary samples {} = replayed {} + modified {} + forged {}",
            u(&a["tries_total"]),
            u(&t["replayed"]),
            u(&t["modified"]),
            u(&t["forged"])
        );
        let met = if per_agent {
            "rejected at each agent that uses the sample (the auxiliary line's forged and replayed: each try times the agents that use its sample, less what was in flight at the end or sent after a receiver stopped)"
                .to_string()
        } else {
            let r = i(&a["tries_total"]) - i(&rj["forged"]) - i(&rj["replayed"]);
            format!(
                "tries {} = rejected at the physical node as forged {} (the modified and the forged) + as replayed {} + {}",
                u(&a["tries_total"]),
                u(&rj["forged"]),
                u(&rj["replayed"]),
                if r >= 0 {
                    format!("not arrived by the end {r}")
                } else {
                    format!("{} more rejected than tried (copies of the duplicate fault)", -r)
                }
            )
        };
        out.push(format!(
            "  network attacker: link values relayed {}, of them tampered {}; {tries}; {met}",
            u(&a["relayed"]),
            u(&a["tampered"])
        ));
    }
    out
}

/// The summary's line on the simulator's prediction. The event counts are compared in
/// percent only where that means something: not when the prediction has no events, and
/// not for the rules whose sends are set by the clock rather than by a condition
/// (`continuous` sends at every tick, `periodic` every period, under `--split agents`
/// once per agent); then the line gives both counts and says why. The percentages are
/// written as the report writes relative differences (`calibrate::percent`: `0%`,
/// `+0.497512%`), the delay in whole microseconds as the latencies.
pub fn prediction_line(p: &serde_json::Value, trigger: &str) -> String {
    let d = &p["differences"];
    let diff = |l: &str| d[format!("events_{l}")].as_i64().unwrap_or(0);
    let want = |l: &str| p["simulator"]["events"][l]["count"].as_i64().unwrap_or(0);
    let layers = ["physical", "auxiliary"];
    let why = match trigger {
        "continuous" => Some(
            "the continuous rule sends at every tick, and the simulator's continuous coupling has no events"
                .to_string(),
        ),
        "periodic" => Some(
            "the periodic rule's sends are set by its period (under --split agents each agent sends its own), not by a condition"
                .to_string(),
        ),
        _ if layers.iter().any(|l| want(l) == 0) => {
            Some("the prediction has no events to compare with".to_string())
        }
        _ => None,
    };
    let events = match why {
        None => format!(
            "events {:+} / {:+} ({} / {})",
            diff("physical"),
            diff("auxiliary"),
            percent(Some(d["events_physical_rel"].as_f64().unwrap_or(f64::NAN))),
            percent(Some(d["events_auxiliary_rel"].as_f64().unwrap_or(f64::NAN))),
        ),
        Some(why) => format!(
            "events {} / {}, predicted {} / {} (no percentage: {why})",
            want("physical") + diff("physical"),
            want("auxiliary") + diff("auxiliary"),
            want("physical"),
            want("auxiliary"),
        ),
    };
    format!(
        "  against the simulator's prediction (rules at the {} Hz ticks, delay {} us): {events}, x_avg {}, max |x_i - x_i,sim| {}",
        number(1.0 / p["tick_s"].as_f64().unwrap_or(f64::NAN)),
        number((p["delay_s"].as_f64().unwrap_or(0.0) * 1e6).round()),
        signed(d["x_avg"].as_f64().unwrap_or(f64::NAN)),
        number(d["max_abs_x"].as_f64().unwrap_or(f64::NAN)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// A `prediction` section at 1000 Hz ticks: the delay, the predicted counts of both
    /// layers, the run's differences from them and `x_avg`, `max_abs_x`.
    fn prediction(delay_s: f64, want: [i64; 2], diff: [i64; 2], x: [f64; 2]) -> serde_json::Value {
        json!({
            "tick_s": 1e-3,
            "delay_s": delay_s,
            "simulator": {"events": {"physical": {"count": want[0]}, "auxiliary": {"count": want[1]}}},
            "differences": {
                "events_physical": diff[0], "events_auxiliary": diff[1],
                "events_physical_rel": diff[0] as f64 / want[0] as f64,
                "events_auxiliary_rel": diff[1] as f64 / want[1] as f64,
                "x_avg": x[0], "max_abs_x": x[1],
            },
        })
    }

    /// Differences far below the old four decimals stay visible, with their sign, and the
    /// delay is written in the latencies' unit.
    #[test]
    fn the_prediction_line_writes_small_differences_as_numbers() {
        let p = prediction(1.83e-4, [200, 100], [3, -2], [-2.4e-5, 5.19e-5]);
        let l = prediction_line(&p, "dynamic");
        assert!(
            l.contains("rules at the 1000 Hz ticks, delay 183 us"),
            "{l}"
        );
        assert!(l.contains("events +3 / -2 (+1.5% / -2%)"), "{l}");
        assert!(
            l.ends_with("x_avg -2.4×10⁻⁵, max |x_i - x_i,sim| 5.19×10⁻⁵"),
            "{l}"
        );
    }

    /// The delay was `197.912 us` where the latencies are whole microseconds, and the
    /// percentages kept one decimal (`+0.5%`) where the report writes `+0.497512%`.
    #[test]
    fn the_prediction_line_rounds_the_delay_and_writes_percent_as_the_report() {
        let p = prediction(1.979_12e-4, [201, 100], [1, 0], [0.0, 0.0]);
        let l = prediction_line(&p, "dynamic");
        assert!(l.contains("delay 198 us)"), "{l}");
        assert!(l.contains("events +1 / +0 (+0.497512% / 0%)"), "{l}");
    }

    /// With one node per agent a sample is counted at each of its receivers, so the
    /// layer line is no identity: it says so and what the gap is, and holds no ` = `
    /// that a reader (or a test) would add up; the attacker's count is `tampered`, as
    /// in `summary.json` and `watch`.
    #[test]
    fn per_agent_counter_lines_say_they_are_no_identity_and_name_tampered() {
        let n = json!({
            "split": {"mode": "agents"},
            "auxiliary": {
                "sent": 3805, "delivered": 11401, "out_of_order": 0, "lost": 0,
                "rejected": {"forged": 759, "replayed": 0, "malformed": 0, "ahead": 0, "stale": 0},
                "latency_us": {"p50": 1000.4, "p99": 2000.0},
            },
            "attacker": {
                "relayed": 4001, "tampered": 4001, "tries_total": 254,
                "tries": {"replayed": 0, "modified": 127, "forged": 127},
            },
        });
        let lines = counter_lines(&n);
        let aux = lines
            .iter()
            .find(|l| l.contains("network auxiliary"))
            .unwrap();
        assert!(
            aux.contains("sent 3805; received, not an identity with sent"),
            "{aux}"
        );
        assert!(
            aux.contains("in flight at the end or sent after a receiver stopped"),
            "{aux}"
        );
        assert!(!aux.contains(" = "), "{aux}");
        let att = lines
            .iter()
            .find(|l| l.contains("network attacker"))
            .unwrap();
        assert!(
            att.starts_with("  network attacker: link values relayed 4001, of them tampered 4001;"),
            "{att}"
        );
        assert!(att.contains("less what was in flight at the end"), "{att}");
        assert!(!lines.iter().any(|l| l.contains("changed")), "{lines:?}");
    }

    /// The link line counts every directed link's messages; with one node per agent only
    /// the attacked links' go through the attacker (48,060 sent against 4,806 relayed),
    /// so the label says so; with one node per layer every bundle goes round it.
    #[test]
    fn the_link_line_says_which_link_messages_go_through_the_attacker() {
        let links = json!({
            "sent": 48060, "delivered": 48000, "out_of_order": 0, "lost": 0,
            "rejected": {"forged": 0, "replayed": 0, "malformed": 0, "ahead": 0, "stale": 0},
        });
        let attacker = json!({"relayed": 4806, "tampered": 4806});
        let line = |n: &serde_json::Value| {
            counter_lines(n)
                .into_iter()
                .find(|l| l.starts_with("  network links"))
                .unwrap()
        };
        let agents =
            line(&json!({"split": {"mode": "agents"}, "links": links, "attacker": attacker}));
        assert!(
            agents.starts_with("  network links (link messages of the physical layer, one per directed link and link period; only those of the attacked links go through the attacker (its line's relayed count)): sent 48060 ="),
            "{agents}"
        );
        let layers = line(&json!({"links": links, "attacker": attacker}));
        assert!(
            layers.starts_with("  network links (link messages of the physical layer, through the attacker): sent 48060 ="),
            "{layers}"
        );
    }
}
