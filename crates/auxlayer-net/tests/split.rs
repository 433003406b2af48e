//! `--split agents` on loopback: one node (zenoh session) per agent of each layer. Every
//! test binds 127.0.0.1 only and stops by itself (the runs are bounded by their horizon;
//! the start-up waits have timeouts).

use auxlayer_core::Layer;
use auxlayer_net::config::load_text;
use auxlayer_net::live::watch;
use auxlayer_net::net::{free_port, parse_restart, run_net, NetOptions};
use serde_json::Value;
use std::path::Path;
use std::time::Instant;

const RING50: &str = r#"
name = "ring50-split"
t_end = 2.0

[physical]
graph = { kind = "ring", agents = 50 }
pinned = [1]
leader = 1.0
initial = { kind = "uniform", low = -1.0, high = 1.0, seed = 7 }

[auxiliary]
beta = 1.0
design = "mirror"
initial = 0.0

[attack]
kind = "none"

[trigger]
kind = "distributed"
c1 = 0.02
c2 = 0.02
c3 = 0.1
sigma1 = 1.0
sigma2 = 1.0
omega = 0.1
mu = 0.1
norm = "spectral"
split = "per-agent"

[network]
tick_rate = 200
link_every = 5
"#;

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn u(v: &Value) -> u64 {
    v.as_u64().unwrap_or_else(|| panic!("not a count: {v}"))
}

/// The runs take the machine's cores in turn: wall-clock timing is part of what they test.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Whether the run kept its tick rate (`network.timing.kept`: at most 1% of the ticks
/// more than one tick late). The prediction assumes every tick on time; on a busy
/// machine the nodes fall behind, and then the run must say so (a warning in the
/// summary, printed by `auxlayer net`: checked here) and its numbers are compared with
/// the prediction only where scheduling cannot move them. Either way the test asserts
/// something: the agreement, or the diagnosis.
fn kept(s: &Value) -> bool {
    let t = &s["network"]["timing"];
    let kept = t["kept"]
        .as_bool()
        .unwrap_or_else(|| panic!("no timing.kept: {t}"));
    let late = f(&t["late_fraction"]);
    assert_eq!(kept, late <= 0.01, "{t}");
    assert!(u(&t["ticks"]) > 0, "{t}");
    let warned = s["network"]["warnings"]
        .as_array()
        .expect("network.warnings")
        .iter()
        .any(|w| {
            w.as_str()
                .unwrap_or("")
                .contains("could not keep their tick rate")
        });
    assert_eq!(
        kept, !warned,
        "kept {kept} but warnings {}",
        s["network"]["warnings"]
    );
    if !kept {
        eprintln!("the nodes fell behind their ticks ({t}): the comparison with the prediction is skipped, the warning checked");
    }
    kept
}

/// 50 agents per layer on a ring, the distributed rule, no attack: 100 agent nodes, each
/// with its own zenoh session, plus the router. The run completes; every agent's node
/// wrote its log; the merged events carry the agent and the summary has each agent's
/// count. Event counts: within 5% per layer of the simulator's prediction (the same
/// per-agent rules checked at the same 200 Hz ticks, the measured median latency as the
/// inter-layer delay). What the prediction does not model: the in-layer neighbours'
/// values reach an agent every `link_every` = 5 ticks and after a latency (p50 about
/// 2 ms on two shared cores), where the simulator couples them continuously, and each
/// message's latency scatters around the median; each moves a crossing of an agent's
/// threshold by about a tick. Measured 0.4% (physical) and 2.2% (auxiliary) with both
/// layers' median latency near 2 ms; 5% leaves a margin for a loaded machine. Final state
/// within 0.05 of the prediction (an O(tick) shift of a system whose fastest mode is
/// about 4 /s: O(0.02)). Those figures hold while the ticks are kept and the median
/// latency stays below half a tick (2.5 ms at 200 Hz): on a machine so loaded that it
/// does not (4.4 ms was seen with the whole suite running), the unmodelled lag exceeds
/// what the tolerance was measured for, the comparison is skipped and said so, and the
/// rest is still checked.
#[test]
fn fifty_agents_per_layer_each_its_own_node() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let ns = load_text(RING50, Path::new("ring50.toml"), "ring50", &[]).unwrap();
    let t0 = Instant::now();
    let o = run_net(
        ns,
        &NetOptions {
            out: dir.path().to_path_buf(),
            split_agents: true,
            ..NetOptions::default()
        },
    )
    .unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let s = &o.summary;
    let net = &s["network"];
    eprintln!(
        "wall {wall:.2} s (start-up {:.2} s); events {} / {}, predicted {} / {}; messages: events {} / {}, links {} / {}; latency p50 {} / {} us",
        o.startup_s,
        s["events"]["physical"]["count"],
        s["events"]["auxiliary"]["count"],
        s["prediction"]["simulator"]["events"]["physical"]["count"],
        s["prediction"]["simulator"]["events"]["auxiliary"]["count"],
        net["physical"]["sent"],
        net["auxiliary"]["sent"],
        net["links"]["sent"],
        net["aux_links"]["sent"],
        net["physical"]["latency_us"]["p50"],
        net["auxiliary"]["latency_us"]["p50"],
    );
    assert!(o.run.termination.completed());
    assert!(wall < 60.0, "wall {wall}");
    assert_eq!(u(&net["split"]["nodes"]), 100);
    let kept_ticks = kept(s);
    let p50 = |l: &str| f(&net[l]["latency_us"]["p50"]);
    let half_tick_us = 0.5e6 / 200.0;
    let calm = p50("physical") <= half_tick_us && p50("auxiliary") <= half_tick_us;
    if kept_ticks && !calm {
        eprintln!(
            "median latency {} / {} us above half a tick ({half_tick_us} us): the comparison with the prediction is skipped",
            p50("physical"),
            p50("auxiliary")
        );
    }
    let on_time = kept_ticks && calm;
    // Every agent's node logged its events; the merged events and the summary agree.
    for (layer, lname) in [
        (Layer::Physical, "physical"),
        (Layer::Auxiliary, "auxiliary"),
    ] {
        let per = s["events"][lname]["per_agent"]
            .as_array()
            .expect("per_agent");
        assert_eq!(per.len(), 50);
        for i in 1..=50u32 {
            let node = dir.path().join(format!("nodes/{lname}-{i}"));
            for f in ["events.csv", "samples.csv", "stats.json", "final.json"] {
                assert!(node.join(f).is_file(), "{} missing", node.join(f).display());
            }
            let logged = std::fs::read_to_string(node.join("events.csv"))
                .unwrap()
                .lines()
                .skip(2) // header, initial sample
                .count() as u64;
            let merged = o.events.iter().filter(|e| e.1 == layer && e.2 == i).count() as u64;
            assert_eq!(logged, merged, "{lname}-{i}");
            assert_eq!(u(&per[i as usize - 1]["count"]), logged, "{lname}-{i}");
        }
        let rel = f(&s["prediction"]["differences"][format!("events_{lname}_rel")]);
        if on_time {
            assert!(rel.abs() <= 0.05, "{lname} events differ by {rel}");
        }
        // Nothing forged, malformed or replayed on a clean loopback; nothing stale while
        // the nodes keep their ticks (a node that falls behind reads old messages late).
        let rejected = &net[lname]["rejected"];
        for k in ["forged", "malformed", "replayed"] {
            assert_eq!(u(&rejected[k]), 0, "{lname} {k}");
        }
        if kept_ticks {
            assert_eq!(u(&rejected["stale"]), 0, "{lname} stale");
        }
    }
    assert!(o.events.iter().all(|e| (1..=50).contains(&e.2)));
    let d = &s["prediction"]["differences"];
    if on_time {
        assert!(f(&d["max_abs_x"]) < 0.05, "{d}");
    }
}

/// The paper's offset attack on a ring of 10, injected by the attacker node on each
/// attacked physical link `link/<j>/<i>` -> `relay/<j>/<i>`: the followers end where the
/// simulator says (x_avg about -4.79 at beta = 1 with this design), the attacker's tries
/// on the authenticated per-agent samples are all rejected (each try reaches every agent
/// that uses the sample: three per try on the ring's mirror design; the last ones, sent as
/// the run ends, may find their receivers stopped).
#[test]
fn the_attack_on_single_links_in_flight() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let text = include_str!("../../../scenarios/bench/ring10-distributed.toml");
    // 4 ms of wall time per tick: 20 agent nodes and the attacker on two cores keep
    // their ticks at this rate on an otherwise idle machine (at 1 ms per tick, 16% of
    // the ticks ran late); the in-memory test above checks the same run's numbers.
    let ov = ["t_end=4.0", "network.time_scale=1", "network.tick_rate=250"];
    let ov: Vec<String> = ov.iter().map(|s| s.to_string()).collect();
    let ns = load_text(text, Path::new("ring10.toml"), "ring10", &ov).unwrap();
    let o = run_net(
        ns,
        &NetOptions {
            out: dir.path().to_path_buf(),
            split_agents: true,
            ..NetOptions::default()
        },
    )
    .unwrap();
    assert!(o.run.termination.completed());
    let s = &o.summary;
    let a = &s["network"]["attacker"];
    assert!(u(&a["tampered"]) > 1000, "{a}");
    let x_avg = f(&s["final"]["x_avg"]);
    let sim = f(&s["prediction"]["simulator"]["final"]["x_avg"]);
    eprintln!(
        "x_avg {x_avg} vs simulator {sim}; timing {}",
        s["network"]["timing"]
    );
    let on_time = kept(s);
    if on_time {
        assert!(
            (x_avg - sim).abs() < 0.05,
            "x_avg {x_avg} vs simulator {sim}"
        );
    }
    let tries = u(&a["tries_total"]);
    let rej = &s["network"]["auxiliary"]["rejected"];
    let (tagged, stale) = (u(&rej["forged"]) + u(&rej["replayed"]), u(&rej["stale"]));
    assert!(tries > 0);
    // The last tries may reach receivers that have already stopped at the horizon. A
    // node that falls behind also finds genuine samples stale: then only the tries that
    // failed their tag or replay check are bounded by the tries.
    if on_time {
        let rejected = tagged + stale;
        assert!(
            rejected <= 3 * tries && rejected + 9 >= 3 * tries,
            "{rej} vs {tries} tries"
        );
    } else {
        assert!(tagged <= 3 * tries, "{rej} vs {tries} tries");
    }
}

/// A layer-wide rule needs the whole layer in one place: refused, with the reason.
#[test]
fn a_layer_wide_rule_is_refused() {
    let text = include_str!("../../../scenarios/paper-simulation.toml");
    let ns = load_text(text, Path::new("paper.toml"), "paper", &[]).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let e = run_net(
        ns,
        &NetOptions {
            out: dir.path().to_path_buf(),
            split_agents: true,
            ..NetOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("whole layer in one place"), "{e}");
    assert!(e.contains("distributed"), "{e}");
}

fn ring10(t_end: f64) -> String {
    RING50
        .replace("name = \"ring50-split\"", "name = \"ring10-split\"")
        .replace("t_end = 2.0", &format!("t_end = {t_end}"))
        .replace("agents = 50", "agents = 10")
        .replace("[network]", "[network]\ntime_scale = 2")
}

fn rows(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

/// `--restart auxiliary@1s` with one node per agent: every virtual agent's node stops at
/// 1 s of run time and starts again 0.5 s later from its own log; the physical agents
/// keep their last held samples meanwhile. The run completes; every node's log is intact:
/// the four files, rows in time order, the restarted agents' rows with the downtime's
/// gap and nothing else missing, their sequence numbers continuing (so no receiver
/// rejects their samples or link messages as replayed), and two starts in their stats.
#[test]
fn a_restart_of_a_layer_of_agent_nodes() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let ns = load_text(&ring10(3.0), Path::new("ring10.toml"), "ring10", &[]).unwrap();
    let o = run_net(
        ns,
        &NetOptions {
            out: dir.path().to_path_buf(),
            split_agents: true,
            restart: vec![parse_restart("auxiliary@1s").unwrap()],
            ..NetOptions::default()
        },
    )
    .unwrap();
    assert!(o.run.termination.completed());
    let s = &o.summary;
    for lname in ["physical", "auxiliary"] {
        for i in 1..=10 {
            let node = dir.path().join(format!("nodes/{lname}-{i}"));
            for file in ["events.csv", "samples.csv", "stats.json", "final.json"] {
                assert!(
                    node.join(file).is_file(),
                    "{}/{file} missing",
                    node.display()
                );
            }
            let stats: Value =
                serde_json::from_str(&std::fs::read_to_string(node.join("stats.json")).unwrap())
                    .unwrap();
            let fin: Value =
                serde_json::from_str(&std::fs::read_to_string(node.join("final.json")).unwrap())
                    .unwrap();
            assert_eq!(fin["completed"], true, "{lname}-{i}");
            let restarted = lname == "auxiliary";
            assert_eq!(
                u(&stats["starts"]),
                if restarted { 2 } else { 1 },
                "{lname}-{i}"
            );
            // Rows in time order; the only gap is the downtime, in the restarted layer.
            let smp = rows(&node.join("samples.csv"));
            let gaps: Vec<(f64, f64)> = smp
                .windows(2)
                .filter(|w| w[1][0] - w[0][0] > 0.05)
                .map(|w| (w[0][0], w[1][0]))
                .collect();
            assert!(smp.windows(2).all(|w| w[1][0] > w[0][0]), "{lname}-{i}");
            assert!((smp.last().unwrap()[0] - 3.0).abs() < 1e-9, "{lname}-{i}");
            if restarted {
                assert_eq!(gaps.len(), 1, "{lname}-{i}: {gaps:?}");
                let (a, b) = gaps[0];
                assert!(
                    (0.9..1.0).contains(&a) && (1.4..1.9).contains(&b),
                    "{lname}-{i}: {gaps:?}"
                );
            } else {
                assert!(gaps.is_empty(), "{lname}-{i}: {gaps:?}");
            }
            // Sequence numbers 0, 1, 2, ... across the restart.
            let ev = rows(&node.join("events.csv"));
            for (k, e) in ev.iter().enumerate() {
                assert_eq!(e[1] as usize, k, "{lname}-{i}: event {k}");
            }
            assert!(ev.len() > 5, "{lname}-{i}: {} events", ev.len());
        }
    }
    // Nothing rejected: the restarted agents' samples and link messages continue their
    // numbering; none is stale.
    for l in ["physical", "auxiliary"] {
        let rej = &s["network"][l]["rejected"];
        for k in ["forged", "malformed", "replayed", "stale"] {
            assert_eq!(u(&rej[k]), 0, "{l} {k}: {rej}");
        }
    }
    let rej = &s["network"]["aux_links"]["rejected"];
    for k in ["forged", "malformed", "replayed", "stale"] {
        assert_eq!(u(&rej[k]), 0, "aux links {k}: {rej}");
    }
    assert!(o.run.y_final.iter().all(|v| v.is_finite()));
}

/// The live view with one node per agent: every agent node publishes its status, and
/// `watch` (a subscriber only) shows one row per layer, its agents summed, with the
/// physical layer's `|x0 - x_avg|` from the agents' own states.
#[test]
fn watch_shows_the_layers_of_agent_nodes() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let endpoint = format!("tcp/127.0.0.1:{}", free_port().unwrap());
    let ns = load_text(&ring10(2.0), Path::new("ring10.toml"), "ring10", &[]).unwrap();
    let (ep, run) = (endpoint.clone(), "ring10-split".to_string());
    let watcher = std::thread::spawn(move || {
        let t0 = Instant::now();
        let mut shown = Vec::new();
        // The router opens when the run starts: try until it answers.
        loop {
            match watch(std::slice::from_ref(&ep), &run, Some(20.0), &mut |l| {
                shown.push(l.to_vec())
            }) {
                Ok(last) if !shown.is_empty() => return (last, shown),
                _ if t0.elapsed().as_secs() > 20 => return (Vec::new(), shown),
                _ => std::thread::sleep(std::time::Duration::from_millis(50)),
            }
        }
    });
    let o = run_net(
        ns,
        &NetOptions {
            out: dir.path().to_path_buf(),
            split_agents: true,
            listen: Some(endpoint),
            ..NetOptions::default()
        },
    )
    .unwrap();
    let (last, shown) = watcher.join().unwrap();
    eprintln!("{}", last.join("\n"));
    assert!(o.run.termination.completed());
    assert!(!shown.is_empty(), "watch showed nothing");
    let row = |name: &str| -> Vec<String> {
        last.iter()
            .find(|l| l.starts_with(name))
            .unwrap_or_else(|| panic!("no row {name} in {last:?}"))
            .split_whitespace()
            .map(str::to_string)
            .collect()
    };
    let events = |l: &str| u(&o.summary["events"][l]["count"]);
    for (l, name) in [
        ("physical", "physical (10)"),
        ("auxiliary", "auxiliary (10)"),
    ] {
        let r = row(name);
        // node (two words), t, events, ...: at the end, t = t_end and every event.
        assert_eq!(r[2].parse::<f64>().unwrap(), 2.0, "{r:?}");
        assert_eq!(r[3].parse::<u64>().unwrap(), events(l), "{r:?}");
    }
    let p = row("physical (10)");
    let err: f64 = p.last().unwrap().parse().unwrap();
    let want = (1.0 - f(&o.summary["final"]["x_avg"])).abs();
    // Shown with four decimals.
    assert!((err - want).abs() <= 5e-5 + 1e-12, "{err} vs {want}");
    // No row per agent.
    assert!(!last.iter().any(|l| l.starts_with("physical-")), "{last:?}");
}

/// The in-memory driver: the nodes of `--split agents`, their checks, fault injection and
/// logs, in one thread in virtual time (every tick on time, every message `latency`
/// after it was sent). Where timing is not the subject, this is the networked run's
/// deterministic form.
fn in_memory(
    text: &str,
    overrides: &[&str],
    latency: f64,
) -> (auxlayer_net::net::NetOutcome, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let ns = load_text(text, Path::new("scenario.toml"), "scenario", &ov).unwrap();
    let o = run_net(
        ns,
        &NetOptions {
            out: dir.path().to_path_buf(),
            split_agents: true,
            in_memory: Some(latency),
            ..NetOptions::default()
        },
    )
    .unwrap();
    (o, dir)
}

/// The 50-agent ring in memory, 1 ms of latency: event counts within 5% per layer of the
/// simulator's prediction (the same ticks, the same delay), final state within 0.05 (the
/// tolerances and their reasons as for the networked run above: the in-layer values every
/// `link_every` = 5 ticks are what the prediction does not model), nothing rejected,
/// every tick on time. The run is deterministic: a second run gives the same events and
/// final state, bit for bit.
#[test]
fn fifty_agents_per_layer_in_memory_agree_with_the_prediction() {
    let (o, dir) = in_memory(RING50, &[], 1e-3);
    let s = &o.summary;
    assert!(o.run.termination.completed());
    assert_eq!(u(&s["network"]["split"]["nodes"]), 100);
    assert!(s["network"]["timing"]["kept"].as_bool().unwrap());
    assert_eq!(f(&s["prediction"]["delay_s"]), 1e-3);
    let d = &s["prediction"]["differences"];
    eprintln!("in memory: differences {d}");
    for l in ["physical", "auxiliary"] {
        let rel = f(&d[format!("events_{l}_rel")]);
        assert!(rel.abs() <= 0.05, "{l} events differ by {rel}");
        let rejected = &s["network"][l]["rejected"];
        for k in ["forged", "malformed", "replayed", "stale"] {
            assert_eq!(u(&rejected[k]), 0, "{l} {k}");
        }
        // Nothing lost, nothing out of order on a bus without faults.
        let n = &s["network"][l];
        assert_eq!((u(&n["lost"]), u(&n["out_of_order"])), (0, 0), "{n}");
    }
    assert!(f(&d["max_abs_x"]) < 0.05, "{d}");
    for f in ["events.csv", "samples.csv", "stats.json", "final.json"] {
        assert!(
            dir.path().join("nodes/physical-50").join(f).is_file(),
            "{f}"
        );
    }
    let (again, _dir2) = in_memory(RING50, &[], 1e-3);
    assert_eq!(again.events, o.events);
    assert_eq!(again.run.y_final, o.run.y_final);
}

/// The paper's offset attack on a ring of 10 in memory, injected by the attacker on each
/// attacked link: the followers end where the simulator says (within 0.05, as on the
/// network), near the attack's pull (`x_avg` about -4.8 at beta = 1 with this design),
/// and every try of the attacker on the authenticated samples is rejected: each try
/// reaches the physical agents that use the sample (three on the ring's mirror design),
/// but the tries sent in the last `latency` of the run, still in flight at the end.
#[test]
fn the_attack_on_single_links_in_memory_moves_the_followers_where_the_simulator_says() {
    let text = include_str!("../../../scenarios/bench/ring10-distributed.toml");
    let (o, _dir) = in_memory(text, &["t_end=4.0", "network.tick_rate=500"], 1e-3);
    let s = &o.summary;
    assert!(o.run.termination.completed());
    let a = &s["network"]["attacker"];
    assert!(u(&a["tampered"]) > 1000, "{a}");
    let x_avg = f(&s["final"]["x_avg"]);
    let sim = f(&s["prediction"]["simulator"]["final"]["x_avg"]);
    eprintln!("in memory: x_avg {x_avg}, simulator {sim}");
    assert!(
        (x_avg - sim).abs() < 0.05,
        "x_avg {x_avg} vs simulator {sim}"
    );
    assert!(x_avg < -4.0, "{x_avg}");
    let tries = u(&a["tries_total"]);
    let rej = &s["network"]["auxiliary"]["rejected"];
    let rejected = u(&rej["forged"]) + u(&rej["replayed"]) + u(&rej["stale"]);
    assert!(tries > 10, "{a}");
    assert!(
        rejected <= 3 * tries && rejected + 9 >= 3 * tries,
        "{rej} vs {tries} tries"
    );
    assert_eq!(u(&rej["malformed"]), 0, "{rej}");
}

/// An unbounded value on a link (here the attacker's: a bias of 1e150 on one physical
/// link) drives the receiving agent past `solver.divergence_limit`: the node stops
/// there, the run ends as diverged with its summary and outputs written (it used to end
/// with exit 1, "invalid type: null, expected f64", and no summary).
#[test]
fn an_unbounded_link_value_ends_the_run_as_diverged_with_a_summary() {
    let text = include_str!("../../../scenarios/bench/ring10-distributed.toml");
    let (o, dir) = in_memory(
        text,
        &[
            "t_end=2.0",
            "network.tick_rate=200",
            "attack={kind=\"links\", links=[{from=2, to=3, bias=1e150, amplitude=0.0, frequency=0.0, phase=0.0}]}",
        ],
        1e-3,
    );
    match &o.run.termination {
        auxlayer::sim::Termination::Diverged {
            t,
            magnitude,
            limit,
        } => {
            assert!(*t < 0.1, "{t}");
            assert!(magnitude > limit, "{magnitude} vs {limit}");
        }
        other => panic!("expected a divergence, got {other:?}"),
    }
    let ns = load_text(text, Path::new("ring10.toml"), "ring10", &[]).unwrap();
    let files = auxlayer_net::net::write_outputs(dir.path(), &ns.scenario, "", &o).unwrap();
    assert!(!files.is_empty());
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert!(
        s["diagnosis"].as_str().unwrap().contains("diverged"),
        "{}",
        s["diagnosis"]
    );
}
