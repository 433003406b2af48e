//! What `net` prints beside `run` on the same scenario: the conclusion under the
//! conditions (`not guaranteed: ...`) is the same line. The nodes run in memory.
#![cfg(feature = "net")]

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_auxlayer");
const RING: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scenarios/bench/ring10-distributed.toml"
);

/// The lines of a command's standard output, after checking it succeeded.
fn stdout(args: &[&str], out: &std::path::Path) -> Vec<String> {
    let o = Command::new(BIN)
        .args(args)
        .arg(RING)
        .args(["--set", "t_end=0.5", "--no-plots", "--out"])
        .arg(out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(str::to_string)
        .collect()
}

/// The scenario keeps a failing condition (c3 + c1*beta < lmin(Q_x)): `run` concludes
/// that the bounds are not guaranteed, and `net --split agents` prints the same line.
#[test]
fn net_prints_the_conclusion_run_prints_under_the_conditions() {
    let dir = tempfile::tempdir().unwrap();
    let caveat = |lines: &[String]| -> Vec<String> {
        lines
            .iter()
            .filter(|l| l.trim_start().starts_with("not guaranteed:"))
            .cloned()
            .collect()
    };
    let run = stdout(&["run"], &dir.path().join("run"));
    let want = caveat(&run);
    assert_eq!(
        want,
        ["  not guaranteed: c3 + c1*beta < lmin(Q_x) fails"],
        "{run:#?}"
    );
    let net = stdout(
        &["net", "--split", "agents", "--in-memory", "1ms", "--quiet"],
        &dir.path().join("net"),
    );
    assert_eq!(caveat(&net), want, "{net:#?}");
    // Under the conditions, as `run` has it.
    let at = net.iter().position(|l| l == &want[0]).unwrap();
    assert!(
        net[at - 1].starts_with("  [ ok ]") || net[at - 1].starts_with("  [FAIL]"),
        "{net:#?}"
    );
}
