//! `auxlayer merge` on the node logs `auxlayer net` leaves in `<out>/nodes/` (the same
//! folders hand-run nodes write): the merged run is net's own, logs of another horizon,
//! clock rate or tick rate than the scenario given are refused with the overrides to
//! give, and logs without the attacker's folder are merged with a note.

use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_auxlayer");
const PAPER: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scenarios/paper-simulation.toml"
);
const RUN: [&str; 4] = ["--set", "t_end=2", "--set", "network.time_scale=10"];

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn merge(logs: &Path, out: &Path, overrides: &[&str]) -> std::process::Output {
    Command::new(BIN)
        .args(["merge", PAPER, "--no-plots", "--log"])
        .arg(logs)
        .arg("--out")
        .arg(out)
        .args(overrides)
        .output()
        .unwrap()
}

#[test]
fn merge_gives_net_s_run_and_refuses_logs_of_another_configuration() {
    let dir = tempfile::tempdir().unwrap();
    let net_out = dir.path().join("net");
    let st = Command::new(BIN)
        .args(["net", PAPER, "--no-plots", "--quiet", "--out"])
        .arg(&net_out)
        .args(RUN)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let logs = net_out.join("nodes");

    // With the overrides the nodes ran with: net's events, state and counters.
    let merged = dir.path().join("merged");
    let m = merge(&logs, &merged, &RUN);
    assert!(m.status.success(), "{}", String::from_utf8_lossy(&m.stderr));
    let (a, b) = (summary(&net_out), summary(&merged));
    assert_eq!(a["events"], b["events"]);
    assert_eq!(a["final"], b["final"]);
    assert_eq!(a["termination"], b["termination"]);
    for layer in ["physical", "auxiliary"] {
        for k in ["sent", "delivered", "rejected"] {
            assert_eq!(
                a["network"][layer][k], b["network"][layer][k],
                "{layer}.{k}"
            );
        }
    }

    // Without them: refused, naming what differs and the override to give.
    let m = merge(&logs, &dir.path().join("wrong"), &[]);
    assert_eq!(m.status.code(), Some(1));
    let err = String::from_utf8_lossy(&m.stderr);
    for want in [
        "these logs are of another configuration than the scenario's",
        "ran to t_end = 2 (the scenario here: 20; --set t_end=2)",
        "network.time_scale = 10 (here: 1; --set network.time_scale=10)",
    ] {
        assert!(err.contains(want), "no {want:?} in {err}");
    }
    // Another tick rate than the nodes' (1000 Hz, the default): refused too; it used
    // to be merged silently, the events and timing taken against the wrong ticks.
    let m = merge(
        &logs,
        &dir.path().join("wrong-rate"),
        &[RUN.as_slice(), &["--set", "network.tick_rate=500"]].concat(),
    );
    assert_eq!(m.status.code(), Some(1));
    let err = String::from_utf8_lossy(&m.stderr);
    let want =
        "physical ran at network.tick_rate = 1000 Hz (here: 500 Hz; --set network.tick_rate=1000)";
    assert!(err.contains(want), "no {want:?} in {err}");
    for node in ["physical", "auxiliary"] {
        let start: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(logs.join(node).join("start.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(start["tick_rate"].as_f64(), Some(1000.0), "{node}: {start}");
    }

    // Without the attacker's folder: merged, with a note that its counters are missing.
    let partial = dir.path().join("partial");
    for node in ["physical", "auxiliary"] {
        std::fs::create_dir_all(partial.join(node)).unwrap();
        for f in std::fs::read_dir(logs.join(node)).unwrap() {
            let f = f.unwrap();
            std::fs::copy(f.path(), partial.join(node).join(f.file_name())).unwrap();
        }
    }
    let m = merge(&partial, &dir.path().join("no-attacker"), &RUN);
    let err = String::from_utf8_lossy(&m.stderr);
    assert!(m.status.success(), "{err}");
    assert!(
        err.contains("note: the scenario has an attack but")
            && err.contains("network.attacker (what it relayed and tampered with, its tries) is missing from the summary; the run's outputs are otherwise complete"),
        "{err}"
    );
    // A node killed and never resumed: its checkpoint, no final.json; named.
    let aux = partial.join("auxiliary");
    std::fs::rename(aux.join("final.json"), aux.join("checkpoint.json")).unwrap();
    let m = merge(&partial, &dir.path().join("killed"), &RUN);
    let err = String::from_utf8_lossy(&m.stderr);
    assert_eq!(m.status.code(), Some(1), "{err}");
    assert!(
        err.contains("auxiliary/final.json missing")
            && err.contains("auxiliary has a checkpoint.json and no final.json, so it still runs, or it was killed mid-run and not resumed"),
        "{err}"
    );
    // The folder is the right one: no hint to give another.
    assert!(!err.contains("give the folder"), "{err}");
    // With the attacker's folder, no note on it.
    let m = merge(&logs, &dir.path().join("merged-again"), &RUN);
    assert!(!String::from_utf8_lossy(&m.stderr).contains("note: the scenario has an attack"));

    // Another scenario's logs (the robots: 3 agents): refused, not merged into 5 agents.
    let robots = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper-robots-attack.toml"
    );
    let m = Command::new(BIN)
        .args(["merge", robots, "--no-plots", "--log"])
        .arg(&logs)
        .arg("--out")
        .arg(dir.path().join("other"))
        .args(RUN)
        .output()
        .unwrap();
    assert_eq!(m.status.code(), Some(1));
    let err = String::from_utf8_lossy(&m.stderr);
    assert!(
        err.contains("these logs are of a scenario with 5 agents")
            && err.contains("the scenario here has 3"),
        "{err}"
    );
}
