//! `auxlayer watch` into a file, beside `auxlayer net` on the paper scenario: a line per
//! update, then the final state, with the numbers of the run's own summary; and `net`'s
//! counter lines, each of which adds up. Binds 127.0.0.1 only; the children are killed
//! if the test fails.
#![cfg(feature = "net")]

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_auxlayer");
const PAPER: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scenarios/paper-simulation.toml"
);

struct Kill(Option<Child>);

impl Drop for Kill {
    fn drop(&mut self) {
        if let Some(c) = &mut self.0 {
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

/// The integers of a `name a + name b + ...` sum: the first integer of each term,
/// negative for a term that says it is an excess.
fn terms(rhs: &str) -> Vec<i64> {
    rhs.split(" + ")
        .map(|t| {
            let v: i64 = t
                .split_whitespace()
                .find_map(|w| w.parse().ok())
                .unwrap_or_else(|| panic!("no number in {t:?}"));
            if t.contains(" more ") {
                -v
            } else {
                v
            }
        })
        .collect()
}

/// Every `N = a + b + ...` clause of a line (clauses end at `;`), as (N, terms).
fn identities(line: &str) -> Vec<(i64, Vec<i64>)> {
    line.split(';')
        .filter_map(|c| c.split_once(" = "))
        .map(|(lhs, rhs)| {
            let n: i64 = lhs.split_whitespace().last().unwrap().parse().unwrap();
            (n, terms(rhs))
        })
        .collect()
}

/// What `watch` (into a file) wrote beside `net FILE ARGS`: its standard output, the
/// run's summary and `net`'s standard output.
fn watch_beside_net(file: &std::path::Path, args: &[&str]) -> (String, serde_json::Value, String) {
    let dir = tempfile::tempdir().unwrap();
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let out = dir.path().join("net");
    let net_out = std::fs::File::create(dir.path().join("net.out")).unwrap();
    let net_err = std::fs::File::create(dir.path().join("net.err")).unwrap();
    let mut net = Kill(Some(
        Command::new(BIN)
            .arg("net")
            .arg(file)
            .args(["--listen", &ep, "--no-plots", "--out"])
            .arg(&out)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::from(net_out))
            .stderr(Stdio::from(net_err))
            .spawn()
            .unwrap(),
    ));
    // The router opens when `net` has set up: try until `watch` connects.
    let t0 = Instant::now();
    let watch = loop {
        let o = Command::new(BIN)
            .args(["watch", "--connect", &ep, "--duration", "120"])
            .stdin(Stdio::null())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        if o.status.success() || !err.contains("connecting to") {
            break o;
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "{err}");
        std::thread::sleep(Duration::from_millis(100));
    };
    let status = net.0.take().unwrap().wait().unwrap();
    let net_text = std::fs::read_to_string(dir.path().join("net.out")).unwrap();
    assert!(
        status.success(),
        "{net_text}{}",
        std::fs::read_to_string(dir.path().join("net.err")).unwrap()
    );
    let text = String::from_utf8(watch.stdout).unwrap();
    assert!(
        watch.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&watch.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (text, summary, net_text)
}

/// The cells of the final table's row starting with `name`, after the line `final
/// state after`.
fn final_row<'a>(text: &'a str, name: &str) -> Vec<&'a str> {
    let lines: Vec<&str> = text.lines().collect();
    let end = lines
        .iter()
        .position(|l| l.starts_with("final state after"))
        .unwrap_or_else(|| panic!("{text}"));
    assert!(lines[end + 1].starts_with("node (sent by)"), "{text}");
    lines[end..]
        .iter()
        .find(|l| l.starts_with(name))
        .unwrap_or_else(|| panic!("no row {name}: {text}"))
        .split_whitespace()
        .collect()
}

/// The sum of a `rejected` object's counters.
fn rejected(n: &serde_json::Value) -> u64 {
    n["rejected"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum()
}

#[test]
fn watch_into_a_file_logs_each_update_and_the_final_state_of_the_summary() {
    let (text, summary, net_text) = watch_beside_net(
        std::path::Path::new(PAPER),
        &["--set", "network.time_scale=2"],
    );
    assert!(
        !text.contains('\u{1b}'),
        "no escape codes into a file: {text:?}"
    );
    let lines: Vec<&str> = text.lines().collect();
    let log: Vec<&&str> = lines.iter().filter(|l| l.starts_with("watch ")).collect();
    assert!(!log.is_empty(), "{text}");
    for l in &log {
        assert!(
            l.contains("physical t ") && l.contains("auxiliary t "),
            "{l}"
        );
    }
    // The final rows are the summary's: t = t_end, the events, and each layer's messages
    // delivered and rejected at the other node (`network.<layer>`).
    let u = |v: &serde_json::Value| v.as_u64().unwrap();
    for layer in ["physical", "auxiliary"] {
        let row = final_row(&text, layer);
        let n = &summary["network"][layer];
        assert_eq!(row[1], "20", "{row:?}");
        assert_eq!(
            row[2],
            summary["events"][layer]["count"].to_string(),
            "{row:?}"
        );
        assert_eq!(
            row[4].parse::<u64>().unwrap(),
            u(&n["delivered"]),
            "{row:?}"
        );
        assert_eq!(row[5].parse::<u64>().unwrap(), rejected(n), "{row:?}");
    }
    // The attacker: its final status (what it tampered with, as its own counters), no
    // latency of its own.
    let row = final_row(&text, "attacker");
    assert_eq!(
        row[2],
        format!("({})", summary["network"]["attacker"]["tampered"]),
        "{row:?}"
    );
    assert_eq!(
        (row[4], row[5], row[6], row[7]),
        ("-", "-", "-", "-"),
        "{row:?}"
    );
    // `net`'s counter lines: every identity adds up, the attacker's among them.
    let counters: Vec<&str> = net_text
        .lines()
        .filter(|l| l.trim_start().starts_with("network "))
        .collect();
    assert!(
        counters.iter().any(|l| l.contains("network attacker")),
        "{net_text}"
    );
    let mut checked = 0;
    for l in &counters {
        for (n, t) in identities(l) {
            assert_eq!(n, t.iter().sum::<i64>(), "{l}");
            checked += 1;
        }
    }
    // physical, auxiliary, links, the attacker's tries and what met them.
    assert!(checked >= 5, "{net_text}");
}

/// A ring of 3 agents per layer, one node per agent, under attack.
const RING3: &str = r#"
name = "ring3"
t_end = 3.0

[physical]
graph = { kind = "ring", agents = 3 }
pinned = [1]
leader = 1.0
initial = [0.0, 0.5, -0.5]

[auxiliary]
beta = 1.0
design = "mirror"
initial = 0.0

[attack]
kind = "offset"
target = -2.0

[trigger]
kind = "distributed"
c1 = 0.02
c2 = 0.02
c3 = 0.1
sigma1 = 1.0
sigma2 = 1.0
omega = 0.01
mu = 0.01

[network]
tick_rate = 200
"#;

/// With one node per agent, the final rows `physical (3)` and `auxiliary (3)` are the
/// summary's `network.<layer>`: each layer's samples as delivered and rejected at the
/// other layer's agents. Before, each row added its own layer's link messages, so the
/// auxiliary row equalled what the physical agents received.
#[test]
fn watch_on_agent_nodes_counts_each_layer_s_samples_as_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("ring3.toml");
    std::fs::write(&file, RING3).unwrap();
    let (text, summary, _) = watch_beside_net(&file, &["--split", "agents"]);
    assert!(!text.contains(")*"), "no mark: {text}");
    for layer in ["physical", "auxiliary"] {
        let row = final_row(&text, &format!("{layer} (3)"));
        let n = &summary["network"][layer];
        // name (2 words), t, events, msg/s, delivered, rejected
        assert_eq!(row[2], "3", "{row:?}");
        assert_eq!(
            row[3],
            summary["events"][layer]["count"].to_string(),
            "{row:?}"
        );
        assert_eq!(
            row[5].parse::<u64>().unwrap(),
            n["delivered"].as_u64().unwrap(),
            "{row:?}"
        );
        assert_eq!(row[6].parse::<u64>().unwrap(), rejected(n), "{row:?}");
    }
}

/// Nodes started by hand with one node per agent, physical agent 1 the router (it
/// listens, the others connect): the other nodes' last statuses reach `watch` through
/// it, so `watch` ends with the run's final state, every row at the horizon. The
/// router used to close at its own horizon, before the others' last statuses came
/// through, and `watch` ended with exit 1 and a row short of the horizon.
#[test]
fn watch_through_an_agent_node_that_is_the_router_sees_the_run_end() {
    let dir = tempfile::tempdir().unwrap();
    // Four agents a layer, as docs/NETWORK.md's layout: nine nodes on the machine.
    let ring4 = RING3
        .replace("name = \"ring3\"", "name = \"ring4\"")
        .replace("agents = 3", "agents = 4")
        .replace("[0.0, 0.5, -0.5]", "[0.0, 0.5, -0.5, 0.25]");
    let file = dir.path().join("ring4.toml");
    std::fs::write(&file, ring4).unwrap();
    let key = Command::new(BIN).arg("keygen").output().unwrap();
    assert!(key.status.success());
    std::fs::write(dir.path().join("key"), &key.stdout).unwrap();
    let port = free_port();
    let ep = format!("tcp/127.0.0.1:{port}");
    let node = |role: &str, agent: Option<usize>, how: &str| {
        let name = format!("{role}{}", agent.map_or(String::new(), |i| i.to_string()));
        let err = std::fs::File::create(dir.path().join(format!("{name}.err"))).unwrap();
        let mut cmd = Command::new(BIN);
        cmd.args(["node", role])
            .arg(&file)
            .args(["--split", "agents", how, &ep, "--log"])
            .arg(dir.path().join("logs"));
        if let Some(i) = agent {
            cmd.args(["--agent", &i.to_string(), "--key"])
                .arg(dir.path().join("key"));
        }
        Kill(Some(
            cmd.stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(Stdio::from(err))
                .spawn()
                .unwrap(),
        ))
    };
    let mut nodes = vec![node("physical", Some(1), "--listen")];
    let t0 = Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(t0.elapsed() < Duration::from_secs(20), "no router on {ep}");
        std::thread::sleep(Duration::from_millis(20));
    }
    for i in 2..=4 {
        nodes.push(node("physical", Some(i), "--connect"));
    }
    for i in 1..=4 {
        nodes.push(node("auxiliary", Some(i), "--connect"));
    }
    nodes.push(node("attacker", None, "--connect"));
    let watch = Command::new(BIN)
        .args(["watch", "--connect", &ep, "--duration", "120"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    for n in &mut nodes {
        let st = n.0.take().unwrap().wait().unwrap();
        assert!(st.success(), "a node failed: see {}", dir.path().display());
    }
    let text = String::from_utf8(watch.stdout).unwrap();
    assert!(
        watch.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&watch.stderr)
    );
    for row in ["physical (4)", "auxiliary (4)", "attacker"] {
        let cells = final_row(&text, row);
        let t = cells[row.split_whitespace().count()];
        assert_eq!(t, "3", "{row}: {cells:?}\n{text}");
    }
}
