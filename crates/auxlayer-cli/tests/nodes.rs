//! A deployment by hand: `auxlayer node physical`, `auxlayer node auxiliary` (listening on
//! 127.0.0.1) and `auxlayer node attacker` (without the key) as three processes of the
//! binary, on the paper scenario. Binds 127.0.0.1 only; every child is killed if the test
//! fails or runs out of time.
#![cfg(feature = "net")]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_auxlayer");
const PAPER: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scenarios/paper-simulation.toml"
);

/// The children, killed and reaped when dropped (a failed assertion, a timeout).
struct Children(Vec<(String, Child)>);

impl Drop for Children {
    fn drop(&mut self) {
        for (_, c) in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A fresh master key in `<dir>/<name>`.
fn keygen(dir: &Path, name: &str) {
    let key = Command::new(BIN).arg("keygen").output().unwrap();
    assert!(key.status.success());
    std::fs::write(dir.join(name), &key.stdout).unwrap();
}

/// Waits (at most 20 s) until something listens on 127.0.0.1:`port`.
fn wait_listening(port: u16) {
    let t0 = Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "nothing listens on 127.0.0.1:{port} after 20 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn node(dir: &Path, role: &str, endpoint: (&str, &str)) -> Child {
    let out = std::fs::File::create(dir.join(format!("{role}.out"))).unwrap();
    let err = std::fs::File::create(dir.join(format!("{role}.err"))).unwrap();
    let mut cmd = Command::new(BIN);
    cmd.args(["node", role, PAPER, endpoint.0, endpoint.1]);
    // The attacker knows the wire and nothing else: it runs without the key.
    if role != "attacker" {
        cmd.arg("--key").arg(dir.join("key"));
    }
    cmd.arg("--log")
        .arg(dir.join("logs"))
        .args(["--set", "network.time_scale=10"])
        .stdin(Stdio::null())
        .stdout(Stdio::from(out))
        .stderr(Stdio::from(err))
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {BIN} node {role}: {e}"))
}

/// Events in a node's log (the header and the initial sample left out).
fn events(log: &Path) -> usize {
    let text = std::fs::read_to_string(log).unwrap_or_else(|e| panic!("{}: {e}", log.display()));
    text.lines()
        .skip(2)
        .filter(|l| !l.trim().is_empty())
        .count()
}

fn latencies(stats: &Path) -> Vec<f64> {
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(stats).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", stats.display()));
    v["latency_us"]
        .as_array()
        .expect("latency_us")
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The three nodes finish, each with its log, and, when they kept their tick rate,
/// their event counts are within 5% of the simulator's prediction for them (the scenario with the nodes' 1 kHz ticks, rules
/// checked at the ticks, and the measured median latency as the delay: the comparison
/// `auxlayer net` makes, with the same tolerance, see the paper scenario's test in
/// `crates/auxlayer-net/tests/net.rs`). The attacker's tries on the auxiliary samples that
/// reach the physical node are rejected by it.
#[test]
fn three_node_processes_by_hand() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    keygen(d, "key");
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let mut children = Children(Vec::new());
    children.0.push((
        "auxiliary".into(),
        node(d, "auxiliary", ("--listen", &endpoint)),
    ));
    // The others connect once the auxiliary node listens.
    wait_listening(port);
    children.0.push((
        "physical".into(),
        node(d, "physical", ("--connect", &endpoint)),
    ));
    children.0.push((
        "attacker".into(),
        node(d, "attacker", ("--connect", &endpoint)),
    ));
    // 20 s of run time at time_scale 10: 2 s, plus the start-up; 60 s is a stall.
    let t0 = Instant::now();
    let mut done: Vec<Option<std::process::ExitStatus>> = vec![None; 3];
    while done.iter().any(Option::is_none) {
        for (k, (_, c)) in children.0.iter_mut().enumerate() {
            if done[k].is_none() {
                done[k] = c.try_wait().unwrap();
            }
        }
        if t0.elapsed() > Duration::from_secs(60) {
            let stderr: Vec<String> = ["auxiliary", "physical", "attacker"]
                .iter()
                .map(|r| std::fs::read_to_string(d.join(format!("{r}.err"))).unwrap_or_default())
                .collect();
            panic!("the nodes did not finish in 60 s: {done:?}; stderr: {stderr:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    for ((role, _), status) in children.0.iter().zip(&done) {
        let err = std::fs::read_to_string(d.join(format!("{role}.err"))).unwrap();
        assert!(status.unwrap().success(), "{role}: {status:?}\n{err}");
        // Each node said what it waited for, and where, before the run.
        let first = err.lines().next().unwrap_or_default();
        let (what, on) = match role.as_str() {
            "physical" => (
                "the auxiliary node and the attacker (it then sets the start time)",
                format!("connecting to {endpoint}"),
            ),
            "auxiliary" => (
                "the physical node and the start time",
                format!("listening on {endpoint}"),
            ),
            _ => (
                "the physical node and the start time",
                format!("connecting to {endpoint}"),
            ),
        };
        assert_eq!(first, format!("{role}: waiting for {what}; {on}"), "{err}");
    }
    let logs: PathBuf = d.join("logs");
    for role in ["physical", "auxiliary", "attacker"] {
        assert!(logs.join(role).join("stats.json").is_file(), "{role} stats");
        assert!(logs.join(role).join("final.json").is_file(), "{role} final");
    }
    let got = [
        events(&logs.join("physical/events.csv")),
        events(&logs.join("auxiliary/events.csv")),
    ];
    // The prediction: the same overrides as `auxlayer net`'s.
    let mut lat: Vec<f64> = latencies(&logs.join("physical/stats.json"));
    lat.extend(latencies(&logs.join("auxiliary/stats.json")));
    lat.sort_by(f64::total_cmp);
    assert!(!lat.is_empty());
    let median_s = lat[lat.len() / 2] * 1e-6 * 10.0;
    let text = std::fs::read_to_string(PAPER).unwrap();
    let ov = auxlayer_net::net::prediction_overrides(1e-3, median_s);
    let sc = auxlayer_net::config::load_text(&text, Path::new(PAPER), "paper", &ov)
        .unwrap()
        .scenario;
    let sim = auxlayer::simulate(&sc);
    let want = auxlayer_core_counts(&sim);
    eprintln!("events {got:?}, predicted {want:?} (delay {median_s:e} s)");
    // The prediction assumes every tick on time: as `auxlayer net` does (its
    // `network.timing.kept`), the counts are compared only when the layer nodes kept
    // their tick rate (at most 1% of the ticks more than one tick late); a busy machine
    // that could not is told apart, not taken for a wrong count.
    let (late, ticks) = ["physical", "auxiliary"].iter().fold((0, 0), |(l, t), r| {
        let v: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(logs.join(r).join("stats.json")).unwrap(),
        )
        .unwrap();
        let n = |k: &str| {
            v["lateness"][k]
                .as_u64()
                .unwrap_or_else(|| panic!("{r}: lateness.{k}"))
        };
        (l + n("over_one"), t + n("ticks"))
    });
    assert!(ticks > 0);
    let late_fraction = late as f64 / ticks as f64;
    if late_fraction > 0.01 {
        eprintln!(
            "the nodes fell behind their ticks ({late} of {ticks} more than a tick late): the comparison with the prediction is skipped"
        );
    }
    for k in (0..2).filter(|_| late_fraction <= 0.01) {
        let rel = (got[k] as f64 - want[k] as f64) / want[k] as f64;
        assert!(
            rel.abs() <= 0.05,
            "layer {k}: {} events, predicted {}",
            got[k],
            want[k]
        );
    }
    // The attacker's tries reached the physical node and were rejected.
    let p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(logs.join("physical/stats.json")).unwrap())
            .unwrap();
    let a: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(logs.join("attacker/stats.json")).unwrap())
            .unwrap();
    let tries: u64 = ["forged", "modified", "replayed"]
        .iter()
        .map(|k| a["tries"][k].as_u64().unwrap())
        .sum();
    let rej = &p["rejected"];
    let n = |v: &serde_json::Value, k: &str| v[k].as_u64().unwrap();
    assert!(tries > 10, "{a}");
    // What holds whatever the scheduling: only the attacker makes bad tags and replays
    // (authenticated links, no duplicating fault), so the physical node's rejections of
    // those kinds are at most the attacker's tries of them, and some were rejected. How
    // many tries arrive before the physical node stops depends on the machine's load
    // (a try sent after its last tick is never seen), so no lower bound is set on that.
    let bad_tags = n(rej, "forged");
    assert!(
        bad_tags <= n(&a["tries"], "forged") + n(&a["tries"], "modified"),
        "{rej} against the tries {a}"
    );
    assert!(
        n(rej, "replayed") <= n(&a["tries"], "replayed"),
        "{rej} against {a}"
    );
    assert!(
        bad_tags + n(rej, "replayed") >= 1,
        "no try was rejected: {rej}, {a}"
    );
    // The attacker's last line says what it did, as its stats.json counts it.
    let err = std::fs::read_to_string(d.join("attacker.err")).unwrap();
    let last = err
        .lines()
        .rev()
        .find(|l| l.starts_with("attacker:"))
        .unwrap();
    let said = format!(
        "attacker: link values relayed {}, of them tampered {}; tries on the auxiliary samples {tries} (",
        n(&a, "links_sent"),
        n(&a, "tampered")
    );
    assert!(
        last.starts_with(&said),
        "{last}\nexpected it to start with {said}"
    );

    // `auxlayer merge` turns the three folders into the outputs of `net`: the events
    // are the nodes' own, the counters their stats.json's by sending layer.
    let merged = d.join("merged");
    let m = Command::new(BIN)
        .args(["merge", PAPER, "--no-plots", "--log"])
        .arg(&logs)
        .arg("--out")
        .arg(&merged)
        .args(["--set", "network.time_scale=10"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&m.stdout);
    assert!(
        m.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&m.stderr)
    );
    assert!(
        text.contains("against the simulator's prediction"),
        "{text}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(merged.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(
        s["events"]["physical"]["count"].as_u64(),
        Some(got[0] as u64),
        "{}",
        s["events"]
    );
    assert_eq!(
        s["events"]["auxiliary"]["count"].as_u64(),
        Some(got[1] as u64)
    );
    let aux: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(logs.join("auxiliary/stats.json")).unwrap())
            .unwrap();
    let net = &s["network"];
    assert_eq!(net["physical"]["sent"], p["sent"], "{net}");
    assert_eq!(net["physical"]["delivered"], aux["delivered"], "{net}");
    assert_eq!(net["auxiliary"]["sent"], aux["sent"], "{net}");
    assert_eq!(net["auxiliary"]["delivered"], p["delivered"], "{net}");
    assert_eq!(net["attacker"]["tampered"], a["tampered"], "{net}");
    assert_eq!(
        net["attacker"]["tries_total"].as_u64(),
        Some(tries),
        "{net}"
    );
    let rows = std::fs::read_to_string(merged.join("trajectory.csv"))
        .unwrap()
        .lines()
        .count();
    assert!(rows > 100, "{rows} rows");
    assert!(merged.join("events.csv").is_file());
}

fn auxlayer_core_counts(run: &auxlayer::sim::Run) -> [usize; 2] {
    let c = |i: usize| run.events.iter().filter(|e| e.layer.index() == i).count();
    [c(0), c(1)]
}

/// Two nodes started with different key files: the auxiliary node refuses every start
/// time the physical node offers and ends with an error naming the key within seconds
/// (not a hang), and the physical node, which then hears nothing of the other layer,
/// ends with an error too instead of a run alone with exit 0.
#[test]
fn nodes_with_different_keys_both_end_with_an_error_that_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    keygen(d, "key");
    keygen(d, "key2");
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let start = |role: &str, flag: &str, key: &str| {
        let out = std::fs::File::create(d.join(format!("{role}.out"))).unwrap();
        let err = std::fs::File::create(d.join(format!("{role}.err"))).unwrap();
        let mut cmd = Command::new(BIN);
        cmd.args(["node", role, PAPER, flag, &endpoint]);
        if !key.is_empty() {
            cmd.arg("--key").arg(d.join(key));
        }
        cmd.arg("--log")
            .arg(d.join("logs"))
            .args(["--set", "network.time_scale=10"])
            .stdin(Stdio::null())
            .stdout(Stdio::from(out))
            .stderr(Stdio::from(err))
            .spawn()
            .unwrap()
    };
    let mut children = Children(vec![(
        "auxiliary".into(),
        start("auxiliary", "--listen", "key"),
    )]);
    wait_listening(port);
    children
        .0
        .push(("physical".into(), start("physical", "--connect", "key2")));
    children
        .0
        .push(("attacker".into(), start("attacker", "--connect", "")));
    let t0 = Instant::now();
    let mut done: Vec<Option<std::process::ExitStatus>> = vec![None; 2];
    while done.iter().any(Option::is_none) {
        for (k, (_, c)) in children.0.iter_mut().take(2).enumerate() {
            if done[k].is_none() {
                done[k] = c.try_wait().unwrap();
            }
        }
        assert!(
            t0.elapsed() < Duration::from_secs(50),
            "still running after 50 s: {done:?}; auxiliary: {}",
            std::fs::read_to_string(d.join("auxiliary.err")).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let err = |role: &str| std::fs::read_to_string(d.join(format!("{role}.err"))).unwrap();
    assert!(
        !done[0].unwrap().success(),
        "auxiliary: {}",
        err("auxiliary")
    );
    assert!(
        err("auxiliary").contains("another master key"),
        "{}",
        err("auxiliary")
    );
    assert!(!done[1].unwrap().success(), "physical: {}", err("physical"));
    assert!(
        err("physical").contains("no message of the other layer"),
        "{}",
        err("physical")
    );
}

/// A node killed in the middle of a run (`kill -9`: no goodbye) used to leave the other
/// layer's node running alone to the end with exit 0 and no warning. Now the survivor
/// ends with an error naming the node that fell silent and when; its logs are written.
#[test]
fn a_node_killed_mid_run_leaves_the_other_ending_with_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    keygen(d, "key");
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let start = |role: &str, flag: &str| {
        let out = std::fs::File::create(d.join(format!("{role}.out"))).unwrap();
        let err = std::fs::File::create(d.join(format!("{role}.err"))).unwrap();
        let mut cmd = Command::new(BIN);
        cmd.args(["node", role, PAPER, flag, &endpoint]);
        if role != "attacker" {
            cmd.arg("--key").arg(d.join("key"));
        }
        cmd.arg("--log")
            .arg(d.join("logs"))
            .args(["--set", "network.time_scale=10", "--set", "t_end=60"])
            .stdin(Stdio::null())
            .stdout(Stdio::from(out))
            .stderr(Stdio::from(err))
            .spawn()
            .unwrap()
    };
    let mut children = Children(vec![("auxiliary".into(), start("auxiliary", "--listen"))]);
    wait_listening(port);
    children
        .0
        .push(("physical".into(), start("physical", "--connect")));
    children
        .0
        .push(("attacker".into(), start("attacker", "--connect")));
    // Kill the auxiliary node once it has run 10 s of the 60 (1 s of wall time).
    let log = d.join("logs/auxiliary/samples.csv");
    let last_t = || {
        std::fs::read_to_string(&log)
            .ok()
            .and_then(|t| {
                t.lines()
                    .last()
                    .and_then(|l| l.split(',').next()?.parse::<f64>().ok())
            })
            .unwrap_or(0.0)
    };
    let t0 = Instant::now();
    while last_t() < 10.0 {
        assert!(
            t0.elapsed() < Duration::from_secs(40),
            "the auxiliary node did not reach t = 10 s: {}",
            std::fs::read_to_string(d.join("auxiliary.err")).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    children.0[0].1.kill().unwrap();
    let _ = children.0[0].1.wait();
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = children.0[1].1.try_wait().unwrap() {
            break s;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(40),
            "the physical node still runs 40 s after the auxiliary node was killed"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    let err = std::fs::read_to_string(d.join("physical.err")).unwrap();
    assert!(!status.success(), "physical exited 0:\n{err}");
    assert!(
        err.contains("the auxiliary node fell silent at t = ") && err.contains("ran alone"),
        "{err}"
    );
    assert!(d.join("logs/physical/final.json").is_file());
}

/// `auxlayer node physical --resume` used to restart the run's clock (its log went from
/// t = 7.06 back to 0.0). It now keeps the start of its first life: its rows after the
/// restart go on from where the run is, the run completes, and every node exits 0.
#[test]
fn a_resumed_physical_node_keeps_the_run_clock() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    keygen(d, "key");
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let start = |role: &str, flag: &str, extra: &[&str], life: &str| {
        let out = std::fs::File::create(d.join(format!("{role}{life}.out"))).unwrap();
        let err = std::fs::File::create(d.join(format!("{role}{life}.err"))).unwrap();
        let mut cmd = Command::new(BIN);
        cmd.args(["node", role, PAPER, flag, &endpoint]);
        if role != "attacker" {
            cmd.arg("--key").arg(d.join("key"));
        }
        cmd.arg("--log")
            .arg(d.join("logs"))
            .args(["--set", "network.time_scale=10", "--set", "t_end=60"])
            .args(extra)
            .stdin(Stdio::null())
            .stdout(Stdio::from(out))
            .stderr(Stdio::from(err))
            .spawn()
            .unwrap()
    };
    let mut children = Children(vec![(
        "auxiliary".into(),
        start("auxiliary", "--listen", &[], ""),
    )]);
    wait_listening(port);
    children
        .0
        .push(("physical".into(), start("physical", "--connect", &[], "")));
    children
        .0
        .push(("attacker".into(), start("attacker", "--connect", &[], "")));
    let log = d.join("logs/physical/samples.csv");
    let times = || -> Vec<f64> {
        std::fs::read_to_string(&log)
            .unwrap_or_default()
            .lines()
            .skip(1)
            .filter_map(|l| l.split(',').next()?.parse().ok())
            .collect()
    };
    let t0 = Instant::now();
    while times().last().copied().unwrap_or(0.0) < 10.0 {
        assert!(
            t0.elapsed() < Duration::from_secs(40),
            "the physical node did not reach t = 10 s"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    children.0[1].1.kill().unwrap();
    let _ = children.0[1].1.wait();
    let killed_at = times().last().copied().unwrap();
    children.0[1].1 = start("physical", "--connect", &["--resume"], "-2");
    let t0 = Instant::now();
    let mut done: Vec<Option<std::process::ExitStatus>> = vec![None; 3];
    while done.iter().any(Option::is_none) {
        for (k, (_, c)) in children.0.iter_mut().enumerate() {
            if done[k].is_none() {
                done[k] = c.try_wait().unwrap();
            }
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "still running: {done:?}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let err = |f: &str| std::fs::read_to_string(d.join(f)).unwrap_or_default();
    for (k, f) in ["auxiliary.err", "physical-2.err", "attacker.err"]
        .iter()
        .enumerate()
    {
        assert!(done[k].unwrap().success(), "{f}: {}", err(f));
    }
    // The rows go on in time across the restart, up to the horizon.
    let t = times();
    let after: Vec<f64> = t.iter().copied().skip_while(|&x| x <= killed_at).collect();
    assert!(!after.is_empty(), "no row after the restart");
    assert!(
        t.windows(2).all(|w| w[1] > w[0]),
        "the log's time goes back: {:?}",
        t.windows(2).find(|w| w[1] <= w[0])
    );
    assert!(after[0] > killed_at, "{} after {killed_at}", after[0]);
    assert!(
        (t.last().unwrap() - 60.0).abs() < 1e-9,
        "ends at {:?}",
        t.last()
    );
}

/// Two deployments with one run name on one network read each other's link values and
/// samples. A second node of a name already running in the run is refused at once,
/// naming the run; the first deployment runs on undisturbed.
#[test]
fn a_second_node_of_the_same_name_in_one_run_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    keygen(d, "key");
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let mut children = Children(vec![(
        "auxiliary".into(),
        node(d, "auxiliary", ("--listen", &endpoint)),
    )]);
    wait_listening(port);
    // A second auxiliary node of the same run, with its own log folder.
    let out = Command::new(BIN)
        .args(["node", "auxiliary", PAPER, "--connect", &endpoint])
        .arg("--key")
        .arg(d.join("key"))
        .arg("--log")
        .arg(d.join("logs2"))
        .args(["--set", "network.time_scale=10"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the second node ran: {err}");
    assert!(
        err.contains(
            "another auxiliary node of run \"paper-simulation\" is already on this network"
        ),
        "{err}"
    );
    // The first deployment is complete and runs to the end.
    children.0.push((
        "physical".into(),
        node(d, "physical", ("--connect", &endpoint)),
    ));
    children.0.push((
        "attacker".into(),
        node(d, "attacker", ("--connect", &endpoint)),
    ));
    let t0 = Instant::now();
    for (role, c) in &mut children.0 {
        loop {
            if let Some(s) = c.try_wait().unwrap() {
                let e = std::fs::read_to_string(d.join(format!("{role}.err"))).unwrap();
                assert!(s.success(), "{role}: {e}");
                break;
            }
            assert!(t0.elapsed() < Duration::from_secs(60), "{role} still runs");
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

/// `merge` on a folder without the nodes' logs says which files it looked for.
#[test]
fn merge_names_the_logs_it_misses() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(BIN)
        .args(["merge", PAPER, "--no-plots", "--log"])
        .arg(dir.path())
        .arg("--out")
        .arg(dir.path().join("merged"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(
            "not the logs of a layer node pair: physical/samples.csv, physical/events.csv"
        ),
        "{err}"
    );
    assert!(err.contains("their --log"), "{err}");
    assert!(!dir.path().join("merged").exists());
}
