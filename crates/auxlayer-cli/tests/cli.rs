//! The command line as a user meets it: results on stdout, progress, notes, the list of
//! written files and errors (each starting with `error:`) on stderr, for every command;
//! the exit statuses of the README (0, 1, 2, 3); Euler times written as `k * dt`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_auxlayer");

fn paper() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-simulation.toml")
}

fn auxlayer(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("run the binary")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn run_prints_its_results_on_stdout_and_the_files_it_wrote_on_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = auxlayer(&[
        "run",
        paper().to_str().unwrap(),
        "--set",
        "t_end=2.0",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (stdout, stderr) = (text(&o.stdout), text(&o.stderr));
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(stdout.starts_with("paper-simulation (beta = 1"), "{stdout}");
    assert!(stdout.contains("  physical:  ") && stdout.contains("[ ok ] Lemma 1"));
    assert!(!stdout.contains("wrote"), "{stdout}");
    assert!(stderr.contains(&format!("wrote {}", out.join("summary.json").display())));
    assert!(!stderr.contains("physical:"), "{stderr}");
}

/// The numbers a person reads in `run`'s and `check`'s results follow the figures' rule
/// (`auxlayer::number`): no `e` notation, no padded decimals, no quoted matrix entries.
#[test]
fn run_and_check_write_numbers_as_the_figures_do() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("numbers");
    let run = auxlayer(&[
        "run",
        paper().to_str().unwrap(),
        "--set",
        "t_end=2.0",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    let check = auxlayer(&["check", paper().to_str().unwrap()]);
    for o in [&run, &check] {
        let stdout = text(&o.stdout);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        // A digit, `e`, then a sign or a digit: `1.7200e-3`, `0.000e0`.
        let b = stdout.as_bytes();
        let e_notation = b.windows(3).any(|w| {
            w[0].is_ascii_digit() && w[1] == b'e' && (w[2] == b'-' || w[2].is_ascii_digit())
        });
        assert!(!e_notation, "e notation in\n{stdout}");
        for bad in [".000000", "\"1."] {
            assert!(!stdout.contains(bad), "{bad:?} in\n{stdout}");
        }
    }
    let stdout = text(&check.stdout);
    assert!(stdout.contains("  P_x = diag[1, 1, 1, 1, 1]\n"), "{stdout}");
    assert!(
        stdout.contains("  D = G 1 = [-1, 0, 0, 0, 0]\n"),
        "{stdout}"
    );
    assert!(
        stdout.contains("c3 + c1*beta = 0.14 vs lmin(Q_x) = 0.309004"),
        "{stdout}"
    );
    let stdout = text(&run.stdout);
    assert!(stdout.contains("×10⁻⁴ s, auxiliary "), "{stdout}");
}

#[test]
fn run_json_prints_only_json_on_stdout_and_says_where_it_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("json");
    let o = auxlayer(&[
        "run",
        paper().to_str().unwrap(),
        "--set",
        "t_end=2.0",
        "--json",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("stdout is JSON alone");
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["events"], file["events"]);
    assert_eq!(v["bounds"]["attack_bound_source"], "observed");
    assert_eq!(
        text(&o.stderr).trim_end(),
        format!("wrote 4 files to {}", out.display())
    );
}

#[test]
fn check_prints_its_report_on_stdout() {
    let o = auxlayer(&["check", paper().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(stdout.contains("Lemma 1"), "{stdout}");
    let o = auxlayer(&["check", paper().to_str().unwrap(), "--json"]);
    serde_json::from_slice::<serde_json::Value>(&o.stdout).expect("check --json is JSON");
}

/// The paper's graph is not robust enough for W-MSR: `check --strict` counts that when
/// the scenario runs W-MSR, and says the lines are for comparison when it does not.
#[test]
fn check_strict_counts_the_w_msr_conditions_only_for_w_msr() {
    let p = paper();
    let p = p.to_str().unwrap();
    let o = auxlayer(&["check", p, "--strict"]);
    let stdout = text(&o.stdout);
    assert!(stdout.contains("[FAIL] W-MSR"), "{stdout}");
    assert!(stdout.contains("for comparison"), "{stdout}");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    for kind in ["w-msr", "et-w-msr"] {
        let set = format!("protocol.kind=\"{kind}\"");
        let o = auxlayer(&["check", p, "--set", &set, "--strict"]);
        let stdout = text(&o.stdout);
        assert!(
            stdout.contains(&format!("protocol.kind = \"{kind}\" runs W-MSR")),
            "{stdout}"
        );
        assert_eq!(o.status.code(), Some(1), "{kind}: {}", text(&o.stderr));
        // Without --strict the verdict is printed and the status is 0.
        let o = auxlayer(&["check", p, "--set", &set]);
        assert_eq!(o.status.code(), Some(0), "{kind}: {}", text(&o.stderr));
        assert!(
            text(&o.stderr).contains("use --strict"),
            "{}",
            text(&o.stderr)
        );
    }
}

#[test]
fn errors_start_with_error_and_exit_1_on_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "name = \"x\"\nt_end = -1.0\n").unwrap();
    let out = dir.path().join("never");
    let bad_s = bad.to_str().unwrap();
    let out_s = out.to_str().unwrap();
    let paper = paper();
    let mut cases = vec![
        vec!["run", bad_s, "--out", out_s],
        vec!["check", bad_s],
        vec![
            "run",
            paper.to_str().unwrap(),
            "--set",
            "t_end=oops",
            "--out",
            out_s,
        ],
    ];
    if cfg!(feature = "net") {
        cases.push(vec!["net", bad_s, "--out", out_s]);
    }
    for args in cases {
        let o = auxlayer(&args);
        let stderr = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.starts_with("error: "), "{args:?}: {stderr}");
        assert!(o.stdout.is_empty(), "{args:?}: {}", text(&o.stdout));
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    assert!(!out.exists(), "a failed run wrote nothing");
}

/// A solver key of the other method set on the command line is said to have no effect.
#[test]
fn a_solver_key_of_the_other_method_gets_a_note() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("dt");
    let o = auxlayer(&[
        "run",
        paper().to_str().unwrap(),
        "--set",
        "t_end=0.2",
        "--set",
        "solver.dt=1e-3",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("note: --set solver.dt has no effect with solver.method = \"adaptive\""),
        "{stderr}"
    );
}

/// An `--out` that is a file is refused before the run, naming it once.
#[test]
fn an_out_that_is_a_file_is_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("afile");
    std::fs::write(&file, "x").unwrap();
    let o = auxlayer(&[
        "run",
        paper().to_str().unwrap(),
        "--out",
        file.to_str().unwrap(),
    ]);
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("is a file, not a folder"), "{stderr}");
    assert!(
        !stderr.contains("simulat"),
        "refused before the simulation: {stderr}"
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}

#[test]
fn usage_errors_exit_2() {
    for args in [
        vec!["run"],
        vec!["no-such-command"],
        vec!["run", "x.toml", "--no-such-flag"],
        vec!["run", "x.toml", "--set", "t_end"],
        vec!["check", "x.toml", "--set", "=2"],
        // A negative number is a value, refused as one (not taken for a flag).
        vec!["compare", "x.toml", "--band", "-1"],
        vec!["compare", "x.toml", "--band=0"],
        vec!["calibrate", "--t-end", "-1"],
        vec!["calibrate", "--samples", "0"],
        vec!["reproduce", "--sweep-points", "-5"],
        vec![
            "node",
            "physical",
            "x.toml",
            "--agent",
            "-1",
            "--listen",
            "tcp/127.0.0.1:1",
        ],
        vec!["watch", "--connect", "tcp/127.0.0.1:9", "--duration", "-1"],
        // A wrong value of a flag of the network commands is a usage error too.
        vec!["net", "x.toml", "--split", "agent"],
        vec!["node", "physicl", "x.toml", "--listen", "tcp/127.0.0.1:1"],
        vec![
            "node",
            "physical",
            "x.toml",
            "--split",
            "agent",
            "--listen",
            "tcp/127.0.0.1:1",
        ],
        vec!["net", "x.toml", "--restart", "auxilary@5s"],
        vec!["net", "x.toml", "--restart", "auxiliary@soon"],
        vec![
            "net",
            "x.toml",
            "--split",
            "agents",
            "--in-memory",
            "1 fortnight",
        ],
        vec!["net", "x.toml", "--split", "agents", "--in-memory", "-1ms"],
    ] {
        let o = auxlayer(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
        assert!(text(&o.stderr).starts_with("error: "), "{args:?}");
    }
    // Flags that do not go together, found once the scenario is read: usage errors too,
    // with clap's hint.
    let p = paper();
    let p = p.to_str().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    let out = out.to_str().unwrap();
    let single =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/compare/ring10-byzantine.toml");
    let single = single.to_str().unwrap();
    let wmsr = "protocol.kind=\"et-w-msr\"";
    for args in [
        vec!["node", "physical", p],
        vec!["net", p, "--out", out, "--in-memory", "1ms"],
        vec![
            "net",
            p,
            "--out",
            out,
            "--split",
            "agents",
            "--in-memory",
            "1e-4",
            "--restart",
            "physical@2s",
        ],
        vec![
            "net", single, "--set", wmsr, "--out", out, "--split", "layers",
        ],
        vec![
            "net", single, "--set", wmsr, "--out", out, "--mcap", "x.mcap",
        ],
        vec![
            "watch",
            "--connect",
            "tcp/127.0.0.1:9",
            "--foxglove",
            "127.0.0.1:0",
        ],
        vec!["net", p, "--out", out, "--foxglove", "localhost"],
        vec![
            "net",
            p,
            "--out",
            out,
            "--split",
            "agents",
            "--foxglove",
            "127.0.0.1:0",
        ],
    ] {
        if !cfg!(all(feature = "net", feature = "foxglove")) {
            break;
        }
        let o = auxlayer(&args);
        let stderr = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.starts_with("error: "), "{args:?}: {stderr}");
        assert!(
            stderr.ends_with("For more information, try '--help'.\n"),
            "{args:?}: {stderr}"
        );
    }
    assert!(!dir.path().join("never").exists(), "no run started");
}

/// A layer node without the key it needs says so at once, before it says it waits for
/// its peers (and it never waits).
#[test]
#[cfg(feature = "net")]
fn a_node_without_its_key_fails_before_it_waits() {
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(BIN)
        .args([
            "node",
            "physical",
            paper().to_str().unwrap(),
            "--listen",
            "tcp/127.0.0.1:0",
            "--log",
            dir.path().to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            child.kill().unwrap();
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let o = child.wait_with_output().unwrap();
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.starts_with("error: the physical node: [network] authenticate = true needs a key"),
        "{stderr}"
    );
    assert!(!stderr.contains("waiting"), "{stderr}");
}

/// A `--restart` outside the run is refused before any node starts, in the user's terms
/// (the node and the run time), not in a spelling of the flag the user did not type.
#[test]
#[cfg(feature = "net")]
fn a_restart_after_the_horizon_is_refused_with_the_time() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    let o = auxlayer(&[
        "net",
        paper().to_str().unwrap(),
        "--restart",
        "auxiliary@50",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.starts_with(
            "error: --restart of auxiliary at t = 50 s: a restart is at a run time in (0, t_end = 20 s)"
        ),
        "{stderr}"
    );
}

/// A value an override gave is named as the override's, whether the parser or the
/// validation rejects it: the file does not hold it.
#[test]
fn a_bad_value_from_set_is_named_as_the_override_s() {
    for (set, want) in [
        (
            "auxiliary.beta=-1",
            "`auxiliary.beta` = -1: expected a number >= 0 (set on the command line with --set auxiliary.beta=...)",
        ),
        (
            "auxiliary.beta=\"abc\"",
            "(set on the command line with --set auxiliary.beta=...)",
        ),
        (
            "t_end=0",
            "`t_end` = 0: expected a positive number (set on the command line with --set t_end=...)",
        ),
    ] {
        let o = auxlayer(&["check", paper().to_str().unwrap(), "--set", set]);
        let stderr = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{set}: {stderr}");
        assert!(stderr.contains(want), "{set}: {stderr}");
    }
    // A value the file holds gets no such note.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let text_of = std::fs::read_to_string(paper()).unwrap();
    std::fs::write(&bad, text_of.replacen("t_end = 20.0", "t_end = 0.0", 1)).unwrap();
    let o = auxlayer(&["check", bad.to_str().unwrap()]);
    let stderr = text(&o.stderr);
    assert!(
        stderr.contains("`t_end` = 0: expected a positive number"),
        "{stderr}"
    );
    assert!(!stderr.contains("set on the command line"), "{stderr}");
}

#[test]
fn a_run_stopped_by_a_guard_exits_3_with_the_diagnosis_and_writes_its_results() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("stopped");
    let o = auxlayer(&[
        "run",
        paper().to_str().unwrap(),
        "--set",
        "solver.max_steps=100",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("error: the run stopped early: more than solver.max_steps = 100"),
        "{stderr}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["termination"]["kind"], "too-many-steps");
}

#[test]
fn euler_event_times_are_multiples_of_the_step_without_rounding_noise() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("euler");
    let o = auxlayer(&[
        "run",
        paper().to_str().unwrap(),
        "--set",
        "solver={method=\"euler\", dt=1e-5}",
        "--set",
        "t_end=0.5",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let events = std::fs::read_to_string(out.join("events.csv")).unwrap();
    let times: Vec<&str> = events
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert!(times.len() > 10, "{events}");
    for t in &times {
        let decimals = t.split_once('.').map_or(0, |(_, f)| f.len());
        assert!(decimals <= 5, "{t} has more decimals than dt = 1e-5");
        let k = t.parse::<f64>().unwrap() / 1e-5;
        assert!((k - k.round()).abs() < 1e-6, "{t} is not k * dt");
    }
    let trajectory = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    for line in trajectory.lines().skip(1) {
        let t = line.split(',').next().unwrap();
        assert!(t.split_once('.').map_or(0, |(_, f)| f.len()) <= 5, "{t}");
    }
}

#[test]
fn a_long_euler_run_is_announced_with_its_work_and_bounded_by_max_wall_s() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("long");
    let o = auxlayer(&[
        "run",
        paper().to_str().unwrap(),
        "--set",
        "solver={method=\"euler\", dt=1e-8, max_wall_s=0.5}",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.starts_with(
            "note: 2×10⁹ Euler steps (t_end / solver.dt) over 5 agents and 5 edges: roughly"
        ),
        "{stderr}"
    );
    assert!(
        stderr.contains("solver.max_wall_s = 0.5 s bounds it"),
        "{stderr}"
    );
    assert!(stderr.contains("error: the run stopped early"), "{stderr}");
}

#[test]
fn a_set_without_a_value_says_what_it_expects() {
    let o = auxlayer(&["check", paper().to_str().unwrap(), "--set", "t_end"]);
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("'t_end'"), "{stderr}");
    assert!(stderr.contains("expected KEY=VALUE"), "{stderr}");
}

/// With the networked runtime built in, `run` and `check` read `[network]` as `net`
/// does: an unknown key or a bad value is invalid input (exit 1), named with its value
/// and what was expected, as the scenario's own errors are (the key in backticks, and the
/// `--set` that gave it), and nothing is written.
#[test]
#[cfg(feature = "net")]
fn run_and_check_reject_bad_network_keys() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    let paper = paper();
    let cases = [
        (
            "network.bogus=1",
            "`network.bogus` = 1: unknown field `bogus`, expected one of `time_scale`,",
        ),
        (
            "network.loss=2",
            "`network.loss` = 2: expected a probability in [0, 1] (set on the command line with --set network.loss=...)",
        ),
        (
            "network.tick_rate=\"abc\"",
            "`network.tick_rate` = \"abc\": expected a positive number",
        ),
        (
            "network.attack=\"remote\"",
            "`network.attack` = \"remote\": expected \"relay\" or \"local\" (set on the command line with --set network.attack=...)",
        ),
    ];
    for (set, want) in cases {
        for cmd in ["run", "check", "net"] {
            let mut args = vec![cmd, paper.to_str().unwrap(), "--set", set];
            if cmd != "check" {
                args.extend(["--out", out.to_str().unwrap()]);
            }
            let o = auxlayer(&args);
            let stderr = text(&o.stderr);
            assert_eq!(o.status.code(), Some(1), "{args:?}: {stderr}");
            assert!(stderr.starts_with("error: "), "{args:?}: {stderr}");
            assert!(stderr.contains(want), "{args:?}: {stderr}");
        }
    }
    assert!(!out.exists(), "a rejected run wrote nothing");
    // A valid section passes.
    let o = auxlayer(&[
        "check",
        paper.to_str().unwrap(),
        "--set",
        "network.loss=0.3",
        "--set",
        "network.tick_rate=200",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
}

/// A zenoh error (here: an address the machine does not have) reads without zenoh's
/// source files from the build machine's cargo registry.
#[test]
#[cfg(feature = "net")]
fn network_errors_name_no_source_files() {
    let dir = tempfile::tempdir().unwrap();
    let o = auxlayer(&[
        "net",
        paper().to_str().unwrap(),
        "--listen",
        "tcp/192.0.2.1:7447",
        "--quiet",
        "--out",
        dir.path().join("net").to_str().unwrap(),
    ]);
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("opening the router on tcp/192.0.2.1:7447"),
        "{stderr}"
    );
    assert!(!stderr.contains(".cargo/registry"), "{stderr}");
    assert!(!stderr.contains(".rs:"), "{stderr}");
}

/// The `max_bytes` refusal gives the estimate and the limit in one unit beside the
/// byte count the key takes, both by the number rule.
#[test]
fn the_max_bytes_refusal_writes_both_sizes_in_megabytes() {
    let p = paper();
    let o = auxlayer(&[
        "run",
        "--no-plots",
        "--set",
        "output.max_bytes=2000",
        p.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(
        err.contains("more than [output] max_bytes = 2000 bytes (0.002 MB)"),
        "{err}"
    );
    assert!(!err.contains(".0 MB"), "{err}");
    assert!(err.contains("on the solver.record_dt grid alone"), "{err}");
    // Given as output.record_dt, it is named so.
    let o = auxlayer(&[
        "run",
        "--no-plots",
        "--set",
        "output.max_bytes=2000",
        "--set",
        "output.record_dt=0.001",
        p.to_str().unwrap(),
    ]);
    let err = text(&o.stderr);
    assert!(
        err.contains("on the output.record_dt grid alone (every 0.001 s)"),
        "{err}"
    );
}

/// `--help` names every exit status of the README's table.
#[test]
fn help_names_every_exit_status_of_the_readme() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"))
            .unwrap();
    let statuses: Vec<String> = readme
        .lines()
        .skip_while(|l| !l.starts_with("| status | meaning |"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let first = l.split('|').nth(1).unwrap().trim();
            // "SIGPIPE (the shell reports 141)": the number the user sees.
            first
                .split(|c: char| !c.is_ascii_digit())
                .find(|w| !w.is_empty())
                .unwrap_or(first)
                .to_string()
        })
        .collect();
    assert!(statuses.len() >= 6, "{statuses:?}");
    let help = text(&auxlayer(&["--help"]).stdout);
    for s in &statuses {
        assert!(
            help.contains(&format!("; {s} ")) || help.contains(&format!(": {s} ")),
            "--help does not name exit status {s}: {help}"
        );
    }
}

/// Usage errors of the networked commands exit 2, as the README's table says: flags that
/// do not go together (`--split agents` without `--agent`, `--agent` without it; said
/// before a missing key file) and endpoints not of the form `tcp/HOST:PORT` (checked as
/// the command line is read, not left to zenoh's configuration error, exit 1).
#[cfg(feature = "net")]
#[test]
fn networked_usage_errors_exit_2() {
    let ring = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/bench/ring10-distributed.toml")
        .display()
        .to_string();
    let paper = paper().display().to_string();
    let no_key = "no-such-key-file";
    let cases: [(&[&str], &str); 7] = [
        (
            &["node", "physical", &ring, "--split", "agents", "--listen", "tcp/127.0.0.1:7447", "--key", no_key],
            "--split agents needs --agent I (1 to 10)",
        ),
        (
            &["node", "physical", &ring, "--agent", "2", "--listen", "tcp/127.0.0.1:7447", "--key", no_key],
            "--agent needs --split agents",
        ),
        (
            &["node", "physical", &ring, "--split", "agents", "--agent", "11", "--connect", "tcp/127.0.0.1:7447", "--key", no_key],
            "--agent 11: the layer has agents 1 to 10",
        ),
        (
            &["watch", "--connect", "foo"],
            "expected tcp/HOST:PORT, e.g. tcp/127.0.0.1:7447 (PORT a number from 0 to 65535), not \"foo\"",
        ),
        (
            &["net", &paper, "--listen", "tcp/127.0.0.1:17447x"],
            "the port \"17447x\" is no number from 0 to 65535",
        ),
        (
            &["node", "auxiliary", &paper, "--listen", "tcp/0.0.0.0:99999", "--key", no_key],
            "the port \"99999\" is no number from 0 to 65535",
        ),
        (
            &["node", "physical", &paper, "--connect", "aux-pc:7447", "--key", no_key],
            "expected tcp/HOST:PORT",
        ),
    ];
    for (args, want) in cases {
        let o = auxlayer(args);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: no {want:?} in {err}");
        for zenoh in ["Json5Err", "zenoh configuration", "invalid port value"] {
            assert!(!err.contains(zenoh), "{args:?}: {err}");
        }
    }
}
