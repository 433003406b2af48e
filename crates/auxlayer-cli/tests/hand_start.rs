//! Nodes started by hand as a user starts them: all at once, the listener not first; a
//! peer killed just before the run's end; `net` given `[output] agents`. Binds
//! 127.0.0.1 only; every child is killed if the test fails or runs out of time.
#![cfg(feature = "net")]

use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_auxlayer");
const PAPER: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scenarios/paper-simulation.toml"
);

/// The children, killed and reaped when dropped (a failed assertion, a timeout).
struct Children(Vec<Child>);

impl Drop for Children {
    fn drop(&mut self) {
        for c in &mut self.0 {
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

fn keygen(dir: &Path) {
    let key = Command::new(BIN).arg("keygen").output().unwrap();
    assert!(key.status.success());
    std::fs::write(dir.join("key"), &key.stdout).unwrap();
}

/// `auxlayer node ROLE` with `flag endpoint`, its stderr in `<dir>/<role>.err`.
fn node(dir: &Path, role: &str, flag: &str, endpoint: &str, sets: &[&str]) -> Child {
    let err = std::fs::File::create(dir.join(format!("{role}.err"))).unwrap();
    let mut cmd = Command::new(BIN);
    cmd.args(["node", role, PAPER, flag, endpoint]);
    if role != "attacker" {
        cmd.arg("--key").arg(dir.join("key"));
    }
    for s in sets {
        cmd.args(["--set", s]);
    }
    cmd.arg("--log")
        .arg(dir.join("logs"))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::from(err))
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {BIN} node {role}: {e}"))
}

fn stderr_of(dir: &Path, role: &str) -> String {
    std::fs::read_to_string(dir.join(format!("{role}.err"))).unwrap_or_default()
}

/// Waits (at most `limit`) for a child to exit.
fn exit_of(c: &mut Child, what: &str, limit: u64) -> ExitStatus {
    let t0 = Instant::now();
    loop {
        if let Some(s) = c.try_wait().unwrap() {
            return s;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(limit),
            "{what} still runs after {limit} s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The connecting nodes, started before the listener, used to exit at once ("Unable to
/// connect"); they now say they are retrying, and meet the listener once it is up.
#[test]
fn connecting_nodes_started_before_the_listener_wait_for_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    keygen(d);
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let sets = ["network.time_scale=10", "t_end=20"];
    let mut children = Children(vec![
        node(d, "physical", "--connect", &endpoint, &sets),
        node(d, "attacker", "--connect", &endpoint, &sets),
    ]);
    // Both have found nobody there (and are still running) before the listener starts.
    let retrying = format!("connecting to {endpoint}: not there yet, retrying for up to 30 s");
    for (i, role) in ["physical", "attacker"].iter().enumerate() {
        let t0 = Instant::now();
        while !stderr_of(d, role).contains(&retrying) {
            if let Some(s) = children.0[i].try_wait().unwrap() {
                panic!(
                    "{role} exited ({s}) with no listener:\n{}",
                    stderr_of(d, role)
                );
            }
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "{role} does not say it retries:\n{}",
                stderr_of(d, role)
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    children
        .0
        .push(node(d, "auxiliary", "--listen", &endpoint, &sets));
    for (i, role) in ["physical", "attacker", "auxiliary"].iter().enumerate() {
        let s = exit_of(&mut children.0[i], role, 60);
        assert!(s.success(), "{role}: {s}\n{}", stderr_of(d, role));
    }
    assert!(d.join("logs/physical/final.json").is_file());
    assert!(d.join("logs/auxiliary/final.json").is_file());
}

/// A peer killed in the last two seconds of wall time went unnoticed (the other node
/// exited 0): the node now waits for the peer's "done" before it judges it.
#[test]
fn a_peer_killed_just_before_the_end_is_noticed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    keygen(d);
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    // 60 s of run time in 6 s of wall time; the auxiliary node is killed at t = 55 s,
    // 0.5 s of wall time before the end.
    let sets = ["network.time_scale=10", "t_end=60"];
    let mut children = Children(vec![node(d, "auxiliary", "--listen", &endpoint, &sets)]);
    children
        .0
        .push(node(d, "physical", "--connect", &endpoint, &sets));
    children
        .0
        .push(node(d, "attacker", "--connect", &endpoint, &sets));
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
    while last_t() < 55.0 {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the auxiliary node did not reach t = 55 s: {}",
            stderr_of(d, "auxiliary")
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    children.0[0].kill().unwrap();
    let _ = children.0[0].wait();
    let s = exit_of(&mut children.0[1], "physical", 60);
    let err = stderr_of(d, "physical");
    assert!(!s.success(), "physical exited 0:\n{err}");
    assert!(
        err.contains("the auxiliary node fell silent at t = ") && err.contains("ran alone"),
        "{err}"
    );
}

/// `net` wrote every agent with `[output] agents` set and said nothing.
#[test]
fn net_says_it_records_every_agent() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(BIN)
        .args(["net", PAPER, "--set", "output.agents=[1,2]"])
        .args([
            "--set",
            "network.time_scale=10",
            "--set",
            "t_end=5",
            "--no-plots",
        ])
        .arg("--out")
        .arg(dir.path().join("out"))
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains(
            "note: [output] agents is not used by `net`: a networked run records every agent"
        ),
        "{err}"
    );
}

/// An endpoint nobody ever opens: `watch` retries for 30 s, then ends with an error
/// naming it, exit status 1.
#[test]
fn an_endpoint_never_opened_ends_with_an_error_naming_it() {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let out = Command::new(BIN)
        .args(["watch", "--connect", &endpoint, "--run", "nobody"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!(
            "watch: connecting to {endpoint}: not there yet, retrying for up to 30 s"
        )) && err.contains(&format!("error: nothing answered at {endpoint} for 30 s")),
        "{err}"
    );
}

/// The counters of a merged run: `(sent, delivered, out of order + stale + lost)` of
/// the samples the layer sent.
fn layer_counts(network: &serde_json::Value, layer: &str) -> (u64, u64, u64) {
    let l = &network[layer];
    let u = |v: &serde_json::Value| v.as_u64().unwrap_or_else(|| panic!("{layer}: {l}"));
    (
        u(&l["sent"]),
        u(&l["delivered"]),
        u(&l["out_of_order"]) + u(&l["rejected"]["stale"]) + u(&l["lost"]),
    )
}

/// The data lines of a CSV log.
fn data_lines(path: &Path) -> u64 {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .count() as u64
}

/// The auxiliary node killed with SIGKILL mid-run and started again
/// with `--resume`, then `merge`: the resumed node used to overwrite `stats.json` and
/// `final.json` with its second life alone (the auxiliary layer "sent" fewer samples
/// than the physical node applied, `M_z` of the second life only, `starts` 1, no
/// restart). The killed life now leaves its counters in `checkpoint.json`, the resumed
/// one takes them in: the merged counters add up, the auxiliary layer's `sent` is every
/// sample of its log (both lives), its largest rate covers the first life, and the
/// restart is recorded.
#[test]
fn a_node_killed_and_resumed_by_hand_merges_into_the_whole_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    keygen(d);
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    // 30 s of run time in 7.5 s of wall time; the auxiliary node is killed at t >= 8 s.
    let sets = ["network.time_scale=4", "network.tick_rate=250", "t_end=30"];
    // The physical node is the router, so that a live `watch` stays connected while
    // the auxiliary node is down.
    let mut children = Children(vec![node(d, "auxiliary", "--connect", &endpoint, &sets)]);
    children
        .0
        .push(node(d, "physical", "--listen", &endpoint, &sets));
    children
        .0
        .push(node(d, "attacker", "--connect", &endpoint, &sets));
    children.0.push(
        Command::new(BIN)
            .args(["watch", "--connect", &endpoint, "--duration", "120"])
            .stdin(Stdio::null())
            .stdout(Stdio::from(
                std::fs::File::create(d.join("watch.out")).unwrap(),
            ))
            .stderr(Stdio::from(
                std::fs::File::create(d.join("watch.err")).unwrap(),
            ))
            .spawn()
            .unwrap(),
    );
    let aux = d.join("logs/auxiliary");
    let last_t = || {
        std::fs::read_to_string(aux.join("events.csv"))
            .ok()
            .and_then(|t| {
                t.lines()
                    .last()
                    .and_then(|l| l.split(',').next()?.parse::<f64>().ok())
            })
            .unwrap_or(0.0)
    };
    let t0 = Instant::now();
    while last_t() < 8.0 || !aux.join("checkpoint.json").is_file() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the auxiliary node did not reach t = 8 s: {}",
            stderr_of(d, "auxiliary")
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    children.0[0].kill().unwrap();
    let _ = children.0[0].wait();
    // What the killed life counted as of its last status.
    let checkpoint: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(aux.join("checkpoint.json")).unwrap())
            .unwrap();
    let first_sent = checkpoint["stats"]["sent"].as_u64().unwrap();
    let first_max_rate = checkpoint["final"]["max_rate"].as_f64().unwrap();
    assert!(first_sent > 1 && first_max_rate > 0.0, "{checkpoint}");
    // The same command, with --resume.
    let err = std::fs::File::create(d.join("auxiliary-2.err")).unwrap();
    let mut cmd = Command::new(BIN);
    cmd.args([
        "node",
        "auxiliary",
        PAPER,
        "--connect",
        &endpoint,
        "--resume",
    ])
    .arg("--key")
    .arg(d.join("key"));
    for s in sets {
        cmd.args(["--set", s]);
    }
    children.0[0] = cmd
        .arg("--log")
        .arg(d.join("logs"))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::from(err))
        .spawn()
        .unwrap();
    for (k, who) in ["auxiliary-2", "physical", "attacker", "watch"]
        .iter()
        .enumerate()
    {
        let s = exit_of(&mut children.0[k], who, 60);
        assert!(s.success(), "{who}: {}", stderr_of(d, who));
    }
    assert!(
        !aux.join("checkpoint.json").exists(),
        "the resumed life's end leaves no checkpoint"
    );

    let out = d.join("merged");
    let mut cmd = Command::new(BIN);
    cmd.args(["merge", PAPER, "--no-plots", "--log"])
        .arg(d.join("logs"))
        .arg("--out")
        .arg(&out);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let m = cmd.stdin(Stdio::null()).output().unwrap();
    let stdout = String::from_utf8_lossy(&m.stdout);
    assert!(m.status.success(), "{}", String::from_utf8_lossy(&m.stderr));
    assert!(!stdout.contains("more applied than sent"), "{stdout}");
    // What was sent to the node while it was down is named among the reasons.
    assert!(
        stdout.contains("or while it was down before a restart)"),
        "{stdout}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let network = &summary["network"];
    // Every sample the auxiliary node logged (both lives) was sent; the physical node
    // applied at most those.
    let logged = data_lines(&aux.join("events.csv"));
    let (sent, _, _) = layer_counts(network, "auxiliary");
    assert_eq!(sent, logged, "{}", network["auxiliary"]);
    assert!(
        sent > first_sent,
        "{sent} after {first_sent} in the first life"
    );
    for layer in ["physical", "auxiliary"] {
        let (sent, delivered, other) = layer_counts(network, layer);
        assert!(sent >= delivered + other, "{layer}: {}", network[layer]);
    }
    // The node's own files: its counters summed over both lives, its maxima over both.
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(aux.join("stats.json")).unwrap()).unwrap();
    assert_eq!(stats["sent"].as_u64(), Some(sent));
    assert_eq!(stats["starts"].as_u64(), Some(2));
    let fin: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(aux.join("final.json")).unwrap()).unwrap();
    assert!(fin["max_rate"].as_f64().unwrap() >= first_max_rate, "{fin}");
    let nodes = network["nodes"].as_array().unwrap();
    let starts = nodes
        .iter()
        .find(|n| n["node"] == "auxiliary")
        .map(|n| n["starts"].clone());
    assert_eq!(starts, Some(serde_json::json!(2)), "{nodes:?}");
    // The restart, where the first life's log ended and the second went on.
    let restarts = network["restarts"].as_array().unwrap();
    assert_eq!(restarts.len(), 1, "{restarts:?}");
    let r = &restarts[0];
    assert_eq!(r["node"], "auxiliary");
    let (at, resumed) = (r["at"].as_f64().unwrap(), r["resumed_at"].as_f64().unwrap());
    assert!(0.0 < at && at < resumed && resumed < 30.0, "{r}");
    // `watch` saw the whole run too: the resumed node's last status counts both lives.
    let text = std::fs::read_to_string(d.join("watch.out")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let end = lines
        .iter()
        .position(|l| l.starts_with("final state after"))
        .unwrap_or_else(|| panic!("{text}"));
    let row: Vec<&str> = lines[end..]
        .iter()
        .find(|l| l.starts_with("auxiliary"))
        .unwrap_or_else(|| panic!("{text}"))
        .split_whitespace()
        .collect();
    let events = summary["events"]["auxiliary"]["count"].as_u64().unwrap();
    // The columns: node, t (s), events, ...
    assert_eq!(
        row[2].parse::<u64>(),
        Ok(events),
        "the auxiliary node's {events} events (both lives) in watch's row {row:?}:\n{text}"
    );
}
