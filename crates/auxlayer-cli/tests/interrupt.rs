//! Ctrl-C (SIGINT) during `run`: the run says what the first one does, stops at its next
//! step with exit status 3 and writes what was simulated (README, "Exit status").

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_auxlayer");

#[test]
fn the_first_ctrl_c_says_what_it_does_and_the_run_ends_with_status_3() {
    let out = tempfile::tempdir().unwrap();
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-simulation.toml");
    // An Euler run far too long to end by itself while the test waits.
    let mut child = Command::new(BIN)
        .args(["run", "--no-plots", "--set", "solver.method=euler"])
        .args(["--set", "solver.dt=1e-8", "--set", "solver.record_dt=0.01"])
        .arg(&scenario)
        .arg("--out")
        .arg(out.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let mut err = String::new();
    // Ctrl-C is caught once the note on the Euler steps is printed: then the signal.
    for line in lines.by_ref() {
        let line = line.unwrap();
        err += &line;
        err.push('\n');
        if line.contains("Euler steps") {
            break;
        }
    }
    assert!(err.contains("Euler steps"), "{err}");
    // SAFETY: sends a signal to the child process this test started.
    let sent = unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    assert_eq!(sent, 0);
    for line in lines {
        err += &line.unwrap();
        err.push('\n');
    }
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(3), "{err}");
    assert!(
        err.contains("Ctrl-C: the simulation stops at its next step"),
        "{err}"
    );
    assert!(err.contains("interrupted at t = "), "{err}");
    assert!(out.path().join("summary.json").is_file(), "{err}");
}
