//! The layers over zenoh on loopback, end to end. Every test binds 127.0.0.1 only and
//! stops by itself (the runs are bounded by their horizon; waits have timeouts).

use auxlayer_core::Layer;
use auxlayer_net::auth::MasterKey;
use auxlayer_net::config::{load_text, NetScenario};
use auxlayer_net::net::{free_port, parse_restart, run_net, NetOptions, NetOutcome};
use auxlayer_net::wire::{Envelope, Keys, TAG_LEN};
use serde_json::Value;
use std::path::Path;
use std::time::{Duration, Instant};
use zenoh::Wait;

const PAPER: &str = include_str!("../../../scenarios/paper-simulation.toml");

fn scenario(overrides: &[&str]) -> NetScenario {
    let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    load_text(PAPER, Path::new("paper-simulation.toml"), "paper", &ov).unwrap()
}

/// The runs take the machine's cores in turn: wall-clock timing is part of what they test.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

fn run(overrides: &[&str], opts: NetOptions) -> NetOutcome {
    run_net(scenario(overrides), &opts).unwrap()
}

fn opts(out: &Path) -> NetOptions {
    NetOptions {
        out: out.to_path_buf(),
        ..NetOptions::default()
    }
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[allow(dead_code)]
fn show(v: &Value) -> String {
    serde_json::to_string_pretty(v).unwrap()
}

fn u(v: &Value) -> u64 {
    v.as_u64().unwrap_or_else(|| panic!("not a count: {v}"))
}

/// Whether the run kept its tick rate (`network.timing.kept`: at most 1% of the ticks
/// more than one tick late). The prediction assumes every tick on time; on a busy
/// machine the nodes fall behind, and then the run must say so (a warning in the
/// summary, printed by `auxlayer net`: checked here) and its numbers are compared with
/// the prediction only where scheduling cannot move them. Either way the test asserts
/// something: the agreement, or the diagnosis.
/// How many of the attacker's `tries` may still be on their way when the physical node
/// stops, so that it neither rejects nor applies them: those made in the last window of
/// the largest auxiliary latency plus the largest lateness of a tick (each measured in
/// this run), at the attacker's mean rate over the run's wall time, and one more. On
/// time (a few ms) this is 1 or 2; a busy machine's lag of 30 ms makes it a few.
fn tries_in_flight(s: &Value, tries: u64) -> u64 {
    let n = &s["network"];
    let wall_s = f(&s["t_end"]) / f(&n["time_scale"]);
    let window_s =
        (f(&n["auxiliary"]["latency_us"]["max"]) + f(&n["timing"]["max_late_us"])) * 1e-6;
    1 + (tries as f64 / wall_s * window_s).ceil() as u64
}

fn kept(s: &Value) -> bool {
    let t = &s["network"]["timing"];
    let kept = t["kept"]
        .as_bool()
        .unwrap_or_else(|| panic!("no timing.kept: {t}"));
    assert_eq!(kept, f(&t["late_fraction"]) <= 0.01, "{t}");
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
        "kept {kept}, warnings {}",
        s["network"]["warnings"]
    );
    if !kept {
        eprintln!("the nodes fell behind their ticks ({t}): the comparison with the prediction is skipped, the warning checked");
    }
    kept
}

/// The paper scenario over the network agrees with the simulator's prediction: the same
/// scenario run by `auxlayer::simulate` with the nodes' tick rate (1 kHz), the rules
/// checked at the ticks only and the measured median latency as the inter-layer delay.
/// Event counts within 5% per layer. Final state within 0.05 of the prediction. The
/// tolerance: what the prediction does not model is O(tick) in time: the attack reaches
/// the physical node through the relay every `link_every` = 5 ticks (5 ms) and after a
/// latency, instead of continuously; each message's latency scatters around the median
/// (p99 up to a few ms on a loaded machine) and a sample that arrives between ticks is
/// applied at its arrival. Each of these perturbs the input by O(|d'| * 5 ms) on a system
/// whose fastest mode is about 5 /s and whose attack (offset, |d| < 13) moves at most as
/// fast as `x`, which shifts the state by O(5 * 5e-3 * 1) = O(0.025) at worst, and far
/// less at the end of the run when `x` has settled: 0.05 is twice that bound.
#[test]
fn paper_scenario_over_the_network_agrees_with_the_prediction() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let o = run(&["network.time_scale=10"], opts(dir.path()));
    assert!(o.run.termination.completed());
    let s = &o.summary;
    let d = &s["prediction"]["differences"];
    eprintln!(
        "events {} / {}, predicted {} / {} (delay {} s); differences {d}",
        s["events"]["physical"]["count"],
        s["events"]["auxiliary"]["count"],
        s["prediction"]["simulator"]["events"]["physical"]["count"],
        s["prediction"]["simulator"]["events"]["auxiliary"]["count"],
        s["prediction"]["delay_s"],
    );
    if kept(s) {
        for l in ["physical", "auxiliary"] {
            let rel = f(&d[format!("events_{l}_rel")]);
            assert!(
                rel.abs() <= 0.05,
                "{l} events differ by {rel} from the tick-checked prediction"
            );
        }
        assert!(f(&d["x_avg"]).abs() < 0.05, "{d}");
        assert!(f(&d["max_abs_x"]) < 0.05, "{d}");
        let x_avg = f(&s["final"]["x_avg"]);
        assert!((x_avg + 3.27).abs() < 0.05, "x_avg {x_avg}");
    }
    // Every message was delivered, none rejected but the attacker's tries.
    for l in ["physical", "auxiliary"] {
        let n = &s["network"][l];
        all_delivered(&o, l);
        assert!(u(&n["bytes"]) > 0 && f(&n["latency_us"]["p50"]) > 0.0);
    }
    let tries = u(&s["network"]["attacker"]["tries_total"]);
    let rej = &s["network"]["auxiliary"]["rejected"];
    assert!(tries > 0);
    assert_eq!(
        u(&rej["forged"]) + u(&rej["replayed"]) + u(&rej["stale"]),
        tries,
        "{rej}"
    );
    assert!(u(&s["network"]["attacker"]["tampered"]) > 100);
    assert!(f(&s["network"]["startup_s"]) < 1.0);
    let sc = scenario(&[]).scenario;
    auxlayer_net::net::write_outputs(dir.path(), &sc, "", &o).unwrap();
    assert!(dir.path().join("trajectory.csv").is_file());
    let ev = std::fs::read_to_string(dir.path().join("events.csv")).unwrap();
    assert!(ev.starts_with("t,layer,agent,seq\n"));
    // A layer-wide sample has no agent: the column is empty, as in `auxlayer run`.
    let rows: Vec<Vec<&str>> = ev.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), o.events.len());
    assert!(
        rows.iter().all(|r| r.len() == 4 && r[2].is_empty()),
        "{ev:.200}"
    );
}

/// The attacker node's injection: without the auxiliary layer the followers go to
/// `x_ad = -5`; with a larger gain they end nearer `x0` (about 1.17 at beta = 2.5).
#[test]
fn the_attack_in_flight_moves_the_followers_where_the_simulator_says() {
    let _serial = serial();
    // beta = 2.5 at half the speed: its high gain is sensitive to a loaded machine's
    // stalls (a late relay holds an old attack value).
    for (beta, t_end, scale, want) in [("0.0", "10.0", "10", -5.0), ("2.5", "20.0", "5", 1.175)] {
        let dir = tempfile::tempdir().unwrap();
        let o = run(
            &[
                &format!("auxiliary.beta={beta}"),
                &format!("t_end={t_end}"),
                &format!("network.time_scale={scale}"),
            ],
            opts(dir.path()),
        );
        let sim = &o.summary["prediction"]["simulator"]["final"]["x_avg"];
        let x_avg = f(&o.summary["final"]["x_avg"]);
        let delay = &o.summary["prediction"]["delay_s"];
        if !kept(&o.summary) {
            continue;
        }
        assert!(
            (x_avg - f(sim)).abs() < 0.05,
            "beta {beta}: {x_avg} vs {sim} (delay {delay})"
        );
        assert!((x_avg - want).abs() < 0.05, "beta {beta}: {x_avg}");
    }
}

/// Every message `layer` sent was applied or ignored as older, but for those still in
/// flight when the receiver reached the end: at most the messages sent in the last
/// `window` of run time, where `window` is the largest latency this run measured plus
/// the largest lateness of a tick (both wall time, times the time scale) plus a tick,
/// and two for the initial samples. A busy machine widens the window; it never loses a
/// message on loopback TCP.
fn all_delivered(o: &NetOutcome, layer: &str) {
    let s = &o.summary;
    let n = &s["network"][layer];
    let (got, sent) = (u(&n["delivered"]) + u(&n["out_of_order"]), u(&n["sent"]));
    let scale = f(&s["network"]["time_scale"]);
    let late = f(&s["network"]["timing"]["max_late_us"]);
    let window = (f(&n["latency_us"]["max"]) + late) * 1e-6 * scale + f(&s["network"]["tick_s"]);
    let t_end = o.run.t_final;
    let l = if layer == "physical" {
        Layer::Physical
    } else {
        Layer::Auxiliary
    };
    let in_flight = o
        .events
        .iter()
        .filter(|e| e.1 == l && e.0 > t_end - window)
        .count() as u64;
    assert!(
        got <= sent && got + 2 + in_flight >= sent,
        "{n}: {in_flight} sent in the last {window} s"
    );
}

/// Waits until `f` holds, at most `limit`.
fn wait_for(limit: Duration, mut f: impl FnMut() -> bool) -> bool {
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    false
}

/// Runs the scenario with `net --listen` on a fixed port and, from a session of its own
/// that speaks only the wire format, sends forged, modified and replayed auxiliary
/// messages. Returns the outcome and the number of each sent. The run lasts 5 s of wall
/// time (10 s at time scale 2), so that all of them reach the physical node before it
/// stops even when the intruder joins late on a busy machine (it needs 20 captured
/// samples, about 0.3 s of run time, and then sends at once); the test checks that the
/// run was still going when the last was sent.
fn run_with_intruder(authenticate: bool) -> (NetOutcome, [u64; 3]) {
    let dir = tempfile::tempdir().unwrap();
    let endpoint = format!("tcp/127.0.0.1:{}", free_port().unwrap());
    let ns = scenario(&[
        "network.time_scale=2",
        "t_end=10.0",
        "network.attack=local",
        &format!("network.authenticate={authenticate}"),
    ]);
    let o = NetOptions {
        listen: Some(endpoint.clone()),
        run: Some("intruded".into()),
        out: dir.path().to_path_buf(),
        ..NetOptions::default()
    };
    let handle = std::thread::spawn(move || run_net(ns, &o).unwrap());
    let cfg = auxlayer_net::runtime::zenoh_config("client", &[], std::slice::from_ref(&endpoint))
        .unwrap();
    let mut session = None;
    assert!(wait_for(Duration::from_secs(20), || {
        session = zenoh::open(cfg.clone()).wait().ok();
        session.is_some()
    }));
    let session = session.unwrap();
    let key = Keys::new("intruded").sample(Layer::Auxiliary, 0);
    let (tx, rx) = std::sync::mpsc::channel::<Vec<u8>>();
    let _sub = session
        .declare_subscriber(key.clone())
        .callback(move |s| {
            let _ = tx.send(s.payload().to_bytes().into_owned());
        })
        .wait()
        .unwrap();
    // Blocking, so that a full queue on a busy machine waits instead of dropping.
    let publisher = session
        .declare_publisher(key)
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .wait()
        .unwrap();
    let mut captured = Vec::new();
    let t0 = Instant::now();
    while captured.len() < 20 && t0.elapsed() < Duration::from_secs(20) {
        if let Ok(b) = rx.recv_timeout(Duration::from_millis(100)) {
            captured.push(b);
        }
    }
    assert!(captured.len() >= 20, "no auxiliary traffic");
    let mut sent = [0u64; 3];
    for (k, b) in captured.iter().enumerate().skip(10) {
        let env = Envelope::decode(b).unwrap();
        // Forged: a new message, a made-up tag, a sequence number ahead of the sender's.
        let mut forged = env.clone();
        forged.seq = env.seq + 1_000_000 + k as u64;
        forged.values.iter_mut().for_each(|v| *v = 50.0);
        forged.tag = [k as u8; TAG_LEN];
        publisher.put(forged.encode()).wait().unwrap();
        sent[0] += 1;
        // Modified: the captured bytes with one value changed, the tag kept.
        let mut modified = b.clone();
        let at = modified.len() - TAG_LEN - 8;
        modified[at..at + 8].copy_from_slice(&50.0f64.to_le_bytes());
        publisher.put(modified).wait().unwrap();
        sent[1] += 1;
        // Replayed: the captured bytes as they were.
        publisher.put(b.clone()).wait().unwrap();
        sent[2] += 1;
    }
    assert!(
        !handle.is_finished(),
        "the run ended before the intruder had sent its messages: they cannot all be counted"
    );
    // The session stays open until the run ends: closed at once, it could drop what it
    // had not yet written to the socket (half the messages, once, on a busy machine).
    let outcome = handle.join().unwrap();
    drop(publisher);
    let _ = session.close().wait();
    (outcome, sent)
}

#[test]
fn forged_modified_and_replayed_messages_are_rejected_and_counted() {
    let _serial = serial();
    let (o, [forged, modified, replayed]) = run_with_intruder(true);
    let s = &o.summary;
    let rej = &s["network"]["auxiliary"]["rejected"];
    // 100% rejected: a bad tag for the forged and modified ones; the replayed ones either
    // by the window (already seen) or as stale.
    assert_eq!(u(&rej["forged"]), forged + modified, "{rej}");
    assert_eq!(u(&rej["replayed"]) + u(&rej["stale"]), replayed, "{rej}");
    // None applied: every genuine message and nothing else.
    all_delivered(&o, "auxiliary");
    let x_avg = f(&s["final"]["x_avg"]);
    let want = f(&s["prediction"]["simulator"]["final"]["x_avg"]);
    if kept(s) {
        assert!((x_avg - want).abs() < 0.05, "{x_avg} vs {want}");
    }

    // Without authentication the same messages get through and change the states.
    let (open, _) = run_with_intruder(false);
    let s = &open.summary;
    let rej = &s["network"]["auxiliary"]["rejected"];
    assert_eq!(
        u(&rej["forged"]) + u(&rej["replayed"]) + u(&rej["stale"]),
        0,
        "{rej}"
    );
    let aux = &s["network"]["auxiliary"];
    // (Signed: the intruder's copies count as out of order too, so out_of_order may
    // exceed what the physical node sent.)
    assert!(
        u(&aux["delivered"]) as i64 > u(&aux["sent"]) as i64 - u(&aux["out_of_order"]) as i64,
        "{aux}"
    );
    let x_open = f(&s["final"]["x_avg"]);
    assert!(
        (x_open - want).abs() > 1.0,
        "the forged samples changed nothing: {x_open}"
    );
}

/// 30% loss and 50 ms delay on every link, and the auxiliary node restarted at 5 s: the
/// run completes, the consensus error is reported and every node's log is intact.
#[test]
fn loss_delay_and_a_restart_complete_with_the_logs_intact() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let mut o = opts(dir.path());
    o.restart = vec![parse_restart("auxiliary@5s").unwrap()];
    let out = run(
        &[
            "network.time_scale=10",
            "t_end=10.0",
            "network.loss=0.3",
            "network.delay=0.05",
            "network.seed=3",
        ],
        o,
    );
    assert!(out.run.termination.completed());
    let s = &out.summary;
    assert!(f(&s["final"]["leader_minus_avg"]).is_finite());
    for l in ["physical", "auxiliary"] {
        let n = &s["network"][l];
        let (sent, lost) = (u(&n["sent"]), u(&n["lost"]));
        assert!(lost > sent / 5 && lost < sent / 2, "{l}: {n}");
    }
    let nodes = s["network"]["nodes"].as_array().unwrap();
    let aux = nodes.iter().find(|n| n["node"] == "auxiliary").unwrap();
    assert_eq!(u(&aux["starts"]), 2);
    // The auxiliary log has rows before the stop and after the restart, in time order.
    let text = std::fs::read_to_string(dir.path().join("nodes/auxiliary/samples.csv")).unwrap();
    let t: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(t.windows(2).all(|w| w[1] > w[0]));
    assert!(t.iter().any(|&v| v < 5.0) && t.iter().any(|&v| v > 5.5));
    assert!(*t.last().unwrap() >= 10.0 - 1e-9);
    let gap = t.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    assert!(gap > 0.3, "no downtime seen: largest gap {gap}");
    for node in ["physical", "auxiliary", "attacker"] {
        assert!(dir
            .path()
            .join(format!("nodes/{node}/stats.json"))
            .is_file());
    }
    // Sequence numbers kept growing across the restart.
    let ev = std::fs::read_to_string(dir.path().join("nodes/auxiliary/events.csv")).unwrap();
    let seqs: Vec<f64> = ev
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(seqs.windows(2).all(|w| w[1] > w[0]));
}

#[test]
fn a_key_file_round_trips() {
    let k = MasterKey::generate().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("key");
    std::fs::write(&p, format!("{}\n", k.to_hex())).unwrap();
    assert_eq!(MasterKey::read(&p).unwrap(), k);
}

const RING6: &str = r#"
name = "ring6-distributed"
t_end = 4.0

[physical]
graph = { kind = "ring", agents = 6 }
pinned = [1]
leader = 1.0
initial = { kind = "uniform", low = -1.0, high = 1.0, seed = 7 }

[auxiliary]
beta = 1.0
design = "mirror"
initial = 0.0

[attack]
kind = "offset"
target = -5.0

[trigger]
kind = "distributed"
c1 = 0.02
c2 = 0.02
c3 = 0.1
sigma1 = 1.0
sigma2 = 1.0
omega = 0.01
mu = 0.01
norm = "spectral"
split = "per-agent"

[network]
time_scale = 2
"#;

/// A per-agent rule with one node per layer: each layer node evaluates every agent's own
/// condition (its own error, its own `eta_i` or `nu_i`), sends that agent's value alone
/// on `<layer>/<i>`, and the receiver updates only that component of its held sample,
/// as the simulator does. Compared with the simulator's tick-checked prediction (1 kHz
/// ticks, the measured median latency as the delay). Tolerances: per layer, events
/// within 5% (as for the paper scenario: the attack reaches the physical node every 5
/// ticks through the relay and each latency scatters around the median, which moves a
/// threshold crossing by about a tick); per agent, within 10% or 5 events, whichever is
/// larger (an agent sends about a thousand times in 4 s, so one crossing moved by a tick
/// out of a train of them is a few events). Final state within 0.05 (the O(tick)
/// argument of the paper scenario's test). The attacker's tries on the per-agent
/// auxiliary samples are all rejected.
#[test]
fn a_per_agent_rule_in_layer_nodes_agrees_with_the_prediction() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let ns = load_text(RING6, Path::new("ring6.toml"), "ring6", &[]).unwrap();
    let o = run_net(ns, &opts(dir.path())).unwrap();
    assert!(o.run.termination.completed());
    let s = &o.summary;
    let d = &s["prediction"]["differences"];
    eprintln!(
        "events {} / {}, predicted {} / {}; differences {d}",
        s["events"]["physical"]["count"],
        s["events"]["auxiliary"]["count"],
        s["prediction"]["simulator"]["events"]["physical"]["count"],
        s["prediction"]["simulator"]["events"]["auxiliary"]["count"],
    );
    let on_time = kept(s);
    for (layer, l) in [
        (Layer::Physical, "physical"),
        (Layer::Auxiliary, "auxiliary"),
    ] {
        let rel = f(&d[format!("events_{l}_rel")]);
        assert!(!on_time || rel.abs() <= 0.05, "{l} events differ by {rel}");
        let per = s["events"][l]["per_agent"].as_array().expect("per_agent");
        let diffs = d["per_agent"][l].as_array().expect("per-agent differences");
        assert_eq!((per.len(), diffs.len()), (6, 6));
        for i in 0..6 {
            let got = u(&per[i]["count"]) as f64;
            let diff = diffs[i].as_i64().unwrap() as f64;
            let want = got - diff;
            assert!(want > 20.0, "{l} agent {}: {want} predicted events", i + 1);
            assert!(
                !on_time || diff.abs() <= (0.1 * want).max(5.0),
                "{l} agent {}: {got} events, predicted {want}",
                i + 1
            );
            // The merged events carry the agent; the node's log has them too.
            let merged = o
                .events
                .iter()
                .filter(|e| e.1 == layer && e.2 == i as u32 + 1)
                .count() as f64;
            assert_eq!(merged, got, "{l} agent {}", i + 1);
        }
        // Each message carries one agent's value.
        assert_eq!(u(&s["network"][l]["sent"]), u(&s["events"][l]["count"]) + 6);
    }
    assert!(o.events.iter().all(|e| (1..=6).contains(&e.2)));
    assert!(!on_time || f(&d["max_abs_x"]) < 0.05, "{d}");
    // Every try that reached the physical node was rejected; the last ones, sent on the
    // last auxiliary samples, may find the physical node stopped (the attacker listens
    // 0.2 s longer than the run).
    let tries = u(&s["network"]["attacker"]["tries_total"]);
    let rej = &s["network"]["auxiliary"]["rejected"];
    let rejected = u(&rej["forged"]) + u(&rej["replayed"]) + u(&rej["stale"]);
    assert!(tries > 100, "{tries} tries");
    let in_flight = tries_in_flight(s, tries);
    assert!(
        rejected <= tries && rejected + in_flight >= tries,
        "{tries} tries, {rej}, at most {in_flight} in flight at the end"
    );
    assert_eq!(u(&rej["malformed"]), 0, "{rej}");
    let log = std::fs::read_to_string(dir.path().join("nodes/physical/events.csv")).unwrap();
    assert!(log.starts_with("t,agent,seq,value\n"), "{log:.60}");
}

/// A restart of the auxiliary layer node with a per-agent rule: it resumes every agent's
/// sender from its log (each agent's sequence numbers continue: 0, 1, 2, ... per agent
/// across the restart) and its internal variables; the physical node rejects none of the
/// restarted node's samples (no replay, no stale) and applies them all after the restart.
#[test]
fn a_restart_with_a_per_agent_rule_resumes_every_agent() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let ns = load_text(RING6, Path::new("ring6.toml"), "ring6", &[]).unwrap();
    let mut o = opts(dir.path());
    o.restart = vec![parse_restart("auxiliary@2s").unwrap()];
    let out = run_net(ns, &o).unwrap();
    assert!(out.run.termination.completed());
    let s = &out.summary;
    let text = std::fs::read_to_string(dir.path().join("nodes/auxiliary/events.csv")).unwrap();
    let mut next = [0u64; 6];
    let mut after = 0;
    for l in text.lines().skip(1) {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        let (t, agent, seq) = (v[0], v[1] as usize, v[2] as u64);
        assert!((1..=6).contains(&agent), "{l}");
        assert_eq!(seq, next[agent - 1], "agent {agent}: {l}");
        next[agent - 1] += 1;
        if t > 2.5 {
            after += 1;
        }
    }
    assert!(after > 100, "{after} events after the restart");
    let smp = std::fs::read_to_string(dir.path().join("nodes/auxiliary/samples.csv")).unwrap();
    assert!(
        smp.starts_with("t,s1,s2,s3,s4,s5,s6,internal1,"),
        "{smp:.80}"
    );
    let t: Vec<f64> = smp
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(t.windows(2).all(|w| w[1] > w[0]));
    let gap = t.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    assert!(gap > 0.3 && gap < 1.0, "downtime {gap}");
    // The physical node applied every auxiliary sample sent (but the last ones, which
    // may arrive after it stopped, as in every run: see `all_delivered`) and rejected
    // none but the attacker's tries.
    let n = &s["network"]["auxiliary"];
    all_delivered(&out, "auxiliary");
    // While the restarted node's sessions find their direct path again, a message may
    // overtake one sent before it through the router: counted, and none while the
    // ticks are kept.
    if kept(s) {
        assert_eq!(u(&n["out_of_order"]), 0, "{n}");
    }
    let rej = &n["rejected"];
    let rejected = u(&rej["forged"]) + u(&rej["replayed"]) + u(&rej["stale"]);
    let tries = u(&s["network"]["attacker"]["tries_total"]);
    let in_flight = tries_in_flight(s, tries);
    assert!(
        rejected <= tries && rejected + in_flight >= tries,
        "{tries} tries, {rej}, at most {in_flight} in flight at the end"
    );
}

/// A run whose nodes restart reports figures of the whole run, not of the time since the
/// restart: the derivative maxima `M_x`, `M_z` (behind the MIET bounds), the attack's
/// largest norm (behind the ellipse `g1`, `g2`) equal the prediction's (the same scenario
/// in the simulator, no restart) within 10%, and the MIET bounds are respected as they
/// are there. The maxima fall in the first second, before either restart (at 4 s and
/// 5 s); taken after the restart, `M_z` was 1.98 against 14.1. What the 10% covers: the
/// nodes measure the rates at their ticks and the prediction at the same tick rate, so
/// only the latencies' scatter moves them (measured within 2%).
#[test]
fn a_restarted_run_reports_the_extremes_of_the_whole_run() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let mut o = opts(dir.path());
    o.restart = vec![
        parse_restart("physical@4s").unwrap(),
        parse_restart("auxiliary@5s").unwrap(),
    ];
    let out = run(&["network.time_scale=10", "t_end=10.0"], o);
    assert!(out.run.termination.completed());
    let s = &out.summary;
    let p = &s["prediction"]["simulator"];
    let close = |what: &str, a: &Value, b: &Value| {
        let (a, b) = (f(a), f(b));
        assert!(
            (a - b).abs() <= 0.1 * b.abs(),
            "{what}: {a} after restarts, {b} predicted"
        );
    };
    close(
        "M_x",
        &s["bounds"]["observed_max_dx"],
        &p["bounds"]["observed_max_dx"],
    );
    close(
        "M_z",
        &s["bounds"]["observed_max_dz"],
        &p["bounds"]["observed_max_dz"],
    );
    close(
        "max ||d||",
        &s["attack"]["max_norm"],
        &p["attack"]["max_norm"],
    );
    close("g1", &s["bounds"]["g1"], &p["bounds"]["g1"]);
    close("g2", &s["bounds"]["g2"], &p["bounds"]["g2"]);
    for l in ["physical", "auxiliary"] {
        close(
            &format!("{l} MIET bound"),
            &s["bounds"][format!("miet_{l}")],
            &p["bounds"][format!("miet_{l}")],
        );
        assert_eq!(
            s["events"][l]["respects_miet"], p["events"][l]["respects_miet"],
            "{l}: {}",
            s["events"][l]
        );
    }
    let nodes = s["network"]["nodes"].as_array().unwrap();
    for n in ["physical", "auxiliary"] {
        let node = nodes.iter().find(|x| x["node"] == n).unwrap();
        assert_eq!(u(&node["starts"]), 2, "{n}");
    }
}

/// A restart at or after the horizon was accepted and did nothing: it is refused before
/// any node starts, naming the flag, the time and the horizon.
#[test]
fn a_restart_outside_the_run_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (at, split) in [("auxiliary@50s", false), ("physical@20s", true)] {
        let mut o = opts(dir.path());
        o.restart = vec![parse_restart(at).unwrap()];
        o.split_agents = split;
        let Err(e) = run_net(scenario(&[]), &o) else {
            panic!("{at} was not refused");
        };
        let e = e.to_string();
        assert!(e.contains("--restart") && e.contains("t_end = 20"), "{e}");
    }
}
