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

#[test]
fn watch_into_a_file_logs_each_update_and_the_final_state_of_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let out = dir.path().join("net");
    let net_out = std::fs::File::create(dir.path().join("net.out")).unwrap();
    let net_err = std::fs::File::create(dir.path().join("net.err")).unwrap();
    let mut net = Kill(Some(
        Command::new(BIN)
            .args(["net", PAPER, "--listen", &ep, "--no-plots", "--out"])
            .arg(&out)
            .args(["--set", "network.time_scale=2"])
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
    assert!(status.success());
    let text = String::from_utf8(watch.stdout).unwrap();
    assert!(
        watch.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&watch.stderr)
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
    let end = lines
        .iter()
        .position(|l| l.starts_with("final state after"))
        .unwrap_or_else(|| panic!("{text}"));
    assert!(
        end > 0 && lines[end + 1].starts_with("node (sent by)"),
        "{text}"
    );
    // The final rows are the summary's: t = t_end, the events, and each layer's messages
    // delivered and rejected at the other node (`network.<layer>`).
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let u = |v: &serde_json::Value| v.as_u64().unwrap();
    for layer in ["physical", "auxiliary"] {
        let row: Vec<&str> = lines[end..]
            .iter()
            .find(|l| l.starts_with(layer))
            .unwrap()
            .split_whitespace()
            .collect();
        let n = &summary["network"][layer];
        let rejected: u64 = n["rejected"]
            .as_object()
            .unwrap()
            .values()
            .map(|v| v.as_u64().unwrap())
            .sum();
        assert_eq!(row[1], "20.00", "{row:?}");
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
        assert_eq!(row[5].parse::<u64>().unwrap(), rejected, "{row:?}");
    }
    // `net`'s counter lines: every identity adds up, the attacker's among them.
    let net_text = std::fs::read_to_string(dir.path().join("net.out")).unwrap();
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
