//! A Python program that knows only `docs/NETWORK.md` (tests/python/decode.py, with
//! `eclipse-zenoh` from PyPI) subscribes to a run, decodes its messages and checks their
//! tags. Needs the venv of `tests/python/setup-venv.sh` (`target/py-zenoh`, or the
//! interpreter in `AUXLAYER_PYTHON`); without it the test says so and passes, unless
//! `AUXLAYER_REQUIRE_PYTHON` is set (as `scripts/test.sh` and CI do): then it fails.

use auxlayer_net::auth::MasterKey;
use auxlayer_net::config::load_text;
use auxlayer_net::net::{free_port, run_net, NetOptions};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn python() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("AUXLAYER_PYTHON") {
        return Some(PathBuf::from(p));
    }
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/py-zenoh/bin/python");
    venv.is_file().then_some(venv)
}

#[test]
fn python_decodes_the_wire_format_from_the_documentation() {
    let Some(py) = python() else {
        assert!(
            std::env::var("AUXLAYER_REQUIRE_PYTHON").map_or(true, |v| v.is_empty() || v == "0"),
            "AUXLAYER_REQUIRE_PYTHON is set but no Python with eclipse-zenoh was found (run crates/auxlayer-net/tests/python/setup-venv.sh): the wire format cannot be checked"
        );
        eprintln!(
            "skipped: no Python with eclipse-zenoh (run crates/auxlayer-net/tests/python/setup-venv.sh)"
        );
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let key = MasterKey::generate().unwrap();
    let key_file = dir.path().join("key");
    std::fs::write(&key_file, key.to_hex()).unwrap();
    let endpoint = format!("tcp/127.0.0.1:{}", free_port().unwrap());
    let text = include_str!("../../../scenarios/paper-simulation.toml");
    let ns = load_text(
        text,
        Path::new("paper.toml"),
        "paper",
        &["network.time_scale=4".into(), "t_end=12.0".into()],
    )
    .unwrap();
    let opts = NetOptions {
        listen: Some(endpoint.clone()),
        run: Some("pytest".into()),
        key: Some(key),
        out: dir.path().join("out"),
        ..NetOptions::default()
    };
    let run = std::thread::spawn(move || run_net(ns, &opts).unwrap());
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/decode.py");
    // The router comes up within a second; the script retries nothing, so wait for it.
    let t0 = Instant::now();
    while std::net::TcpStream::connect(endpoint.trim_start_matches("tcp/")).is_err() {
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "the router did not come up"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = Command::new(py)
        .arg(&script)
        .arg(&endpoint)
        .arg("pytest")
        .arg("--key")
        .arg(&key_file)
        .args(["--count", "200", "--timeout", "15"])
        .stderr(Stdio::inherit())
        .output()
        .expect("python runs");
    let outcome = run.join().unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    eprintln!("{v}");
    assert!(v["decoded"].as_u64().unwrap() >= 200, "{v}");
    assert_eq!(v["errors"], 0, "{v}");
    assert!(v["verified"].as_u64().unwrap() > 0, "{v}");
    // The only bad tags are the attacker node's tries (forged and modified messages).
    let tries = &outcome.summary["network"]["attacker"]["tries"];
    let bad = tries["forged"].as_u64().unwrap() + tries["modified"].as_u64().unwrap();
    assert!(v["failed"].as_u64().unwrap() <= bad, "{v} {tries}");
    assert!(v["families"]["relay"].as_u64().unwrap() > 0, "{v}");
    let first = &v["first"]["physical/sample"];
    assert_eq!(first["values"].as_array().unwrap().len(), 5, "{v}");
}
