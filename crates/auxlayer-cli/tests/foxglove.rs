//! `--foxglove HOST:PORT` of `net` and `watch` as a user meets its errors: an address
//! that is not `HOST:PORT`, a port in use, `--split agents`; each an `error:` line naming
//! the flag and the value, exit status 1, before any run starts. (A client receiving the
//! live channels is python/tests/test_foxglove.py.)
#![cfg(feature = "foxglove")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_auxlayer");

fn paper() -> String {
    let p: PathBuf =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-simulation.toml");
    p.to_str().unwrap().to_string()
}

fn auxlayer(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("run the binary")
}

/// Refused as a usage error (exit 2: the flags or a flag's form) or as a failure of
/// the address itself (exit 1: a port in use).
fn refused_with(o: &Output, code: i32, says: &[&str]) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "{stderr}");
    assert!(stderr.starts_with("error: --foxglove "), "{stderr}");
    for s in says {
        assert!(stderr.contains(s), "{s:?} in {stderr}");
    }
}

fn refused(o: &Output, says: &[&str]) {
    refused_with(o, 2, says)
}

#[test]
fn an_address_that_is_not_host_port_is_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("net");
    for (addr, says) in [
        ("nonsense", "expected HOST:PORT"),
        ("127.0.0.1:99999", "\"99999\" is not a port"),
        (":8765", "the host is missing"),
    ] {
        let o = auxlayer(&[
            "net",
            &paper(),
            "--out",
            out.to_str().unwrap(),
            "--foxglove",
            addr,
        ]);
        refused(&o, &[&format!("{addr:?}"), says]);
        assert!(!out.exists(), "no run started for {addr}");
    }
    let o = auxlayer(&[
        "watch",
        "--connect",
        "tcp/127.0.0.1:9",
        "--run",
        "r",
        "--foxglove",
        "localhost",
    ]);
    refused(&o, &["\"localhost\"", "expected HOST:PORT"]);
}

#[test]
fn watch_serves_one_named_run() {
    let o = auxlayer(&[
        "watch",
        "--connect",
        "tcp/127.0.0.1:9",
        "--foxglove",
        "127.0.0.1:0",
    ]);
    refused(&o, &["serves one run: give --run NAME", "\"*\""]);
}

#[test]
fn a_port_in_use_is_refused_before_the_run() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("net");
    let o = auxlayer(&[
        "net",
        &paper(),
        "--out",
        out.to_str().unwrap(),
        "--foxglove",
        &addr,
    ]);
    refused_with(&o, 1, &[&addr, "cannot serve there", "in use"]);
    assert!(!out.exists());
    let o = auxlayer(&[
        "watch",
        "--connect",
        "tcp/127.0.0.1:9",
        "--run",
        "r",
        "--foxglove",
        &addr,
    ]);
    refused_with(&o, 1, &[&addr, "in use"]);
}

#[test]
fn agent_nodes_send_no_feed_so_the_server_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let o = auxlayer(&[
        "net",
        &paper(),
        "--out",
        dir.path().join("net").to_str().unwrap(),
        "--split",
        "agents",
        "--foxglove",
        "127.0.0.1:0",
    ]);
    refused(&o, &["needs --split layers"]);
}
