//! `auxlayer compare`, `run` of a single-layer protocol and the graph part of `check`,
//! end to end, with the claims of the comparison scenarios checked on their numbers.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_auxlayer");

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name)
}

fn rows(path: &Path) -> Vec<csv::StringRecord> {
    csv::Reader::from_path(path)
        .unwrap()
        .records()
        .map(|r| r.unwrap())
        .collect()
}

fn final_error(rows: &[csv::StringRecord], protocol: &str) -> f64 {
    rows.iter().find(|r| &r[0] == protocol).unwrap()[1]
        .parse()
        .unwrap()
}

/// On a graph strongly 3-robust with respect to its pinned agents, with one agent's
/// outgoing values all raised by 25, W-MSR with f = 1 reaches the band around the
/// leader; no defence and the auxiliary layer (a bounded-attack design, here far
/// outside its region) do not.
#[test]
fn w_msr_reaches_the_leader_on_a_robust_graph_with_a_compromised_agent() {
    let out = tempfile::tempdir().unwrap();
    let st = Command::new(BIN)
        .arg("compare")
        .arg(scenario("compare/ring10-compromised.toml"))
        .arg("--out")
        .arg(out.path())
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let r = rows(&out.path().join("compare.csv"));
    assert_eq!(r.len(), 4);
    assert!(final_error(&r, "w-msr") < 0.05);
    assert!(final_error(&r, "et-w-msr") < 0.05);
    assert!(final_error(&r, "none") > 10.0);
    assert!(final_error(&r, "auxiliary") > 10.0);
    // W-MSR never used the compromised values; no defence always did.
    let trusted = |p: &str| -> f64 { r.iter().find(|x| &x[0] == p).unwrap()[7].parse().unwrap() };
    assert_eq!(trusted("w-msr"), 0.0);
    assert_eq!(trusted("none"), 1.0);
    for f in ["compare.md", "compare.png", "compare.svg"] {
        assert!(out.path().join(f).is_file(), "{f}");
    }
}

/// `compare FILE --protocols auxiliary,w-msr,none` on `scenarios/compare/NAME`: the
/// rows of `compare.csv`.
fn compare_three(name: &str) -> Vec<csv::StringRecord> {
    let out = tempfile::tempdir().unwrap();
    let st = Command::new(BIN)
        .arg("compare")
        .arg(scenario(&format!("compare/{name}")))
        .args(["--protocols", "auxiliary,w-msr,none", "--out"])
        .arg(out.path())
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&st.stderr)
    );
    rows(&out.path().join("compare.csv"))
}

fn column(r: &[csv::StringRecord], protocol: &str, k: usize) -> f64 {
    r.iter().find(|x| &x[0] == protocol).unwrap()[k]
        .parse()
        .unwrap()
}

/// The attacks given per link on the same robust graph: W-MSR trims a byzantine agent
/// and a replayed one (its error is that of the honest agents only), no defence follows
/// them; a DoS misleads no one, and the protocols that settle without it still end near
/// the leader.
#[test]
fn the_link_attack_comparisons_say_what_their_files_claim() {
    let r = compare_three("ring10-byzantine.toml");
    assert!(column(&r, "w-msr", 1) < 0.05);
    assert!(column(&r, "none", 1) > 10.0);
    assert!(column(&r, "auxiliary", 1) > 5.0);
    assert_eq!(column(&r, "w-msr", 7), 0.0);
    assert_eq!(column(&r, "none", 7), 1.0);
    let r = compare_three("ring10-replay.toml");
    assert!(column(&r, "w-msr", 1) < 0.05);
    assert!(column(&r, "none", 1) > 0.1);
    assert_eq!(column(&r, "w-msr", 7), 0.0);
    let r = compare_three("ring10-dos.toml");
    assert!(column(&r, "auxiliary", 1) < 0.05);
    assert!(column(&r, "none", 1) < 0.05);
    assert!(column(&r, "w-msr", 1) < 0.1);
    // Half of the time every link between followers is in a window.
    assert!((column(&r, "none", 7) - 0.5).abs() < 0.01);
}

/// On the paper's graph and attack W-MSR with f = 1 does not reach the leader: agents 4
/// and 5 (one neighbour each) keep their initial states.
#[test]
fn w_msr_on_the_papers_graph_freezes_agents_four_and_five() {
    let out = tempfile::tempdir().unwrap();
    let st = Command::new(BIN)
        .args(["run", "--no-plots", "--set", "protocol.kind=\"w-msr\""])
        .arg(scenario("compare/paper-attack.toml"))
        .arg("--out")
        .arg(out.path())
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.path().join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["protocol"]["kind"], "w-msr");
    let x = s["final_state"]["x"].as_array().unwrap();
    assert_eq!(x[3].as_f64(), Some(4.0));
    assert_eq!(x[4].as_f64(), Some(5.0));
    assert!(s["final_state"]["max_abs_error"].as_f64().unwrap() > 1.0);
    let t = rows(&out.path().join("trajectory.csv"));
    assert!(t.len() > 10);
    assert!(String::from_utf8_lossy(&st.stderr).contains("[auxiliary] and [trigger] are not used"));
}

#[test]
fn check_reports_robustness_and_what_w_msr_needs() {
    let st = Command::new(BIN)
        .args(["check", "--json"])
        .arg(scenario("paper-simulation.toml"))
        .output()
        .unwrap();
    let j: serde_json::Value = serde_json::from_slice(&st.stdout).unwrap();
    assert_eq!(j["graph"]["robustness_wrt_pinned"]["upper"], 1);
    assert_eq!(j["graph"]["w_msr"]["holds_without_faults"], false);
    assert_eq!(
        j["graph"]["w_msr"]["agents_at_most_f_neighbours"],
        serde_json::json!([4, 5])
    );
    let st = Command::new(BIN)
        .arg("check")
        .arg(scenario("compare/ring10-compromised.toml"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&st.stdout);
    assert!(
        text.contains("strongly r-robust w.r.t. the pinned agents with r = 3"),
        "{text}"
    );
}

#[test]
fn bad_protocol_input_names_the_key() {
    for (set, key) in [
        ("protocol.f=-1", "protocol.f"),
        ("protocol.kind=\"wmsr\"", "protocol.kind"),
        ("protocol.f=1.5", "protocol.f"),
    ] {
        let st = Command::new(BIN)
            .args(["run", "--set", set])
            .arg(scenario("paper-simulation.toml"))
            .output()
            .unwrap();
        assert_eq!(st.status.code(), Some(1), "{set}");
        assert!(String::from_utf8_lossy(&st.stderr).contains(key), "{set}");
    }
    // A protocol name that is none is a flag value not of its form: a usage error, as
    // `--split foo` or `--band -1`, naming the value and the accepted names.
    for list in ["auxiliary,bogus", "auxiliary,wmsr", ","] {
        let st = Command::new(BIN)
            .args(["compare", "--no-plots", "--protocols", list])
            .arg(scenario("paper-simulation.toml"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&st.stderr);
        assert_eq!(st.status.code(), Some(2), "{list}: {stderr}");
        if list == "," {
            assert!(stderr.contains("--protocols is empty"), "{stderr}");
        } else {
            assert!(stderr.contains(&format!("--protocols {list}:")), "{stderr}");
            let bad = list.split(',').nth(1).unwrap();
            assert!(
                stderr.contains(&format!("{bad:?} is not a protocol")),
                "{stderr}"
            );
            assert!(
                stderr.contains("auxiliary, none, w-msr, et-w-msr"),
                "{stderr}"
            );
        }
    }
    // Hardware effects are modelled for the auxiliary layer only: compare refuses to run
    // a single-layer protocol without them rather than drop them silently.
    let st = Command::new(BIN)
        .args(["compare", "--protocols", "auxiliary,w-msr", "--no-plots"])
        .args(["--set", "hardware.controller_rate=100.0"])
        .arg(scenario("paper-simulation.toml"))
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&st.stderr).contains("hardware"));
}

/// A protocol whose run stopped early says so in the table on stdout, not only in the
/// CSV and on stderr, and the command ends with status 3.
#[test]
fn a_run_that_stopped_early_is_marked_in_the_printed_table() {
    let out = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .arg("compare")
        .arg(scenario("paper-simulation.toml"))
        .args(["--protocols", "auxiliary,none", "--no-plots", "--out"])
        .arg(out.path())
        .args(["--set", "solver.max_events=100"])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    let line = |p: &str| {
        stdout
            .lines()
            .find(|l| l.trim_start().starts_with(p))
            .unwrap_or_else(|| panic!("no row {p}: {stdout}"))
            .to_string()
    };
    assert!(line("auxiliary").ends_with("STOPPED EARLY"), "{stdout}");
    assert!(line("none").ends_with("completed"), "{stdout}");
}

/// `auxlayer net` of W-MSR: one node per physical agent in memory, the outputs of
/// `run` of that protocol (trajectory, summary with `network` and `prediction`, the
/// plot); one node per layer is refused naming the key.
#[cfg(feature = "net")]
#[test]
fn net_runs_w_msr_one_node_per_agent() {
    let out = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .arg("net")
        .arg(scenario("compare/ring10-byzantine.toml"))
        .args(["--set", "protocol.kind=\"w-msr\"", "--set", "t_end=5.0"])
        .args(["--in-memory", "1e-4", "--quiet", "--out"])
        .arg(out.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout.contains("protocol w-msr") && stdout.contains("10 agent nodes"),
        "{stdout}"
    );
    assert!(
        stdout.contains("network attacker: link values relayed"),
        "{stdout}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["protocol"]["kind"], "w-msr");
    assert!(s["network"]["links"]["sent"].as_u64().unwrap() > 0);
    assert!(
        s["prediction"]["differences"]["max_abs_x"]
            .as_f64()
            .unwrap()
            < 0.02
    );
    let traj = rows(&out.path().join("trajectory.csv"));
    assert_eq!(traj.len(), 501);
    assert!(out.path().join("states.png").exists());

    let o = Command::new(BIN)
        .arg("net")
        .arg(scenario("compare/ring10-byzantine.toml"))
        .args([
            "--set",
            "protocol.kind=\"w-msr\"",
            "--split",
            "layers",
            "--out",
        ])
        .arg(out.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("--split layers") && err.contains("protocol.kind"),
        "{err}"
    );
}

/// The printed table and `compare.md` write "continuous" for the link messages of the
/// protocols that use every link at every solver step, as the report does, and say what
/// it means; `compare.csv` keeps the count (solver steps times directed links).
#[test]
fn continuous_link_counts_read_continuous_in_the_printed_table_and_markdown() {
    let out = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .arg("compare")
        .arg(scenario("compare/paper-attack.toml"))
        .args(["--no-plots", "--out"])
        .arg(out.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let csv = rows(&out.path().join("compare.csv"));
    for p in ["auxiliary", "none", "w-msr", "et-w-msr"] {
        let cells: Vec<&str> = stdout
            .lines()
            .find(|l| l.split_whitespace().next() == Some(p))
            .unwrap_or_else(|| panic!("no row {p}: {stdout}"))
            .split_whitespace()
            .collect();
        let row = csv.iter().find(|r| &r[0] == p).unwrap();
        let count: u64 = row[5].parse().unwrap();
        assert!(count > 0, "{p}: the CSV keeps the count");
        let continuous = p != "et-w-msr";
        // ... and says what it counts, in a column of its own.
        let header = csv::Reader::from_path(out.path().join("compare.csv"))
            .unwrap()
            .headers()
            .unwrap()
            .clone();
        assert_eq!(&header[6], "link_messages_count");
        let counts = if continuous {
            "solver steps x directed links"
        } else {
            "values sent"
        };
        assert_eq!(&row[6], counts, "{p}: {row:?}");
        assert_eq!(cells.contains(&"continuous"), continuous, "{p}: {stdout}");
        assert_eq!(
            cells.contains(&count.to_string().as_str()),
            !continuous,
            "{p}: {stdout}"
        );
    }
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("note: \"continuous\" under link_messages (auxiliary, none, w-msr)"),
        "{stderr}"
    );
    let md = std::fs::read_to_string(out.path().join("compare.md")).unwrap();
    assert!(md.contains("| continuous |"), "{md}");
    assert!(
        md.contains("\"continuous\" under link_messages (auxiliary, none, w-msr)"),
        "{md}"
    );
}

/// Without ET-W-MSR among the protocols, neither the note on "continuous" nor
/// `compare.md` sets the counts beside ET-W-MSR's.
#[test]
fn the_continuous_note_names_et_w_msr_only_when_it_is_compared() {
    let out = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .arg("compare")
        .arg(scenario("compare/paper-attack.toml"))
        .args(["--protocols", "auxiliary,w-msr,none", "--no-plots", "--out"])
        .arg(out.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stderr = String::from_utf8_lossy(&o.stderr);
    let note = stderr
        .lines()
        .find(|l| l.starts_with("note: \"continuous\" under link_messages"))
        .unwrap_or_else(|| panic!("no note: {stderr}"));
    assert!(note.contains("(auxiliary, w-msr, none)"), "{note}");
    assert!(!note.contains("ET-W-MSR"), "{note}");
    let md = std::fs::read_to_string(out.path().join("compare.md")).unwrap();
    assert!(md.contains("\"continuous\" under link_messages"), "{md}");
    assert!(!md.contains("ET-W-MSR"), "{md}");
}

/// The numbers `run` prints for a single-layer protocol are written as the tables write
/// them (`auxlayer_plot::number`), the same values as `summary.json`'s.
#[test]
fn run_of_a_single_layer_protocol_prints_numbers_as_the_tables_do() {
    use auxlayer_plot::number;
    let out = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .args(["run", "--no-plots", "--set", "protocol.kind=\"et-w-msr\""])
        .args(["--set", "output.max_bytes=2000"])
        .arg(scenario("compare/paper-attack.toml"))
        .arg("--out")
        .arg(out.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.path().join("summary.json")).unwrap()).unwrap();
    let f = |v: &serde_json::Value| number(v.as_f64().unwrap());
    let want = format!(
        ", smallest interval of one agent {} s",
        f(&s["events"]["physical"]["min_interval"])
    );
    assert!(stdout.contains(&want), "{want:?} in {stdout}");
    let want = format!(
        "  final x_avg = {}, max |x_i - x0| = {}; a follower used an attacked value {} s of {} s",
        f(&s["final_state"]["x_avg"]),
        f(&s["final_state"]["max_abs_error"]),
        f(&s["stats"]["trusted_compromised_s"]),
        number(20.0)
    );
    assert!(stdout.lines().any(|l| l == want), "{want:?} in {stdout}");
    // The warning's time too: what it writes is what the number format writes of it.
    let stderr = String::from_utf8_lossy(&o.stderr);
    let t = stderr
        .split("warning: recording stopped at t = ")
        .nth(1)
        .and_then(|r| r.split(" s:").next())
        .unwrap_or_else(|| panic!("no warning: {stderr}"));
    let v: f64 = t.parse().unwrap();
    assert_eq!(number(v), t, "{stderr}");
}

/// W-MSR with an `f` at least an agent's degree may discard everything that agent hears:
/// `compare` says so, as `check` does, and names the agents; a graph where every agent has
/// more than `f` neighbours gets no such note.
#[test]
fn compare_says_when_w_msr_may_leave_agents_with_nothing() {
    let note = |file: &str, extra: &[&str]| {
        let out = tempfile::tempdir().unwrap();
        let o = Command::new(BIN)
            .arg("compare")
            .arg(scenario(file))
            .args(["--protocols", "w-msr", "--no-plots", "--out"])
            .arg(out.path())
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr)
            .lines()
            .find(|l| l.contains("at most f neighbours"))
            .map(str::to_string)
    };
    let paper = note("compare/paper-attack.toml", &[]).expect("agents 4 and 5");
    assert!(
        paper.contains(
            "with f = 1, agents 4, 5 have at most f neighbours: W-MSR may discard all they receive"
        ),
        "{paper}"
    );
    let all = note(
        "compare/ring10-compromised.toml",
        &["--set", "protocol.f=6"],
    );
    assert!(all.is_some_and(|l| l.contains("every agent has")));
    assert_eq!(note("compare/ring10-compromised.toml", &[]), None);
}

/// The figures of `compare` and of a single-layer protocol's `run` name their units as
/// the other figures do, and their legends' numbers as `number` writes them.
#[test]
fn compare_and_single_protocol_figures_give_units_and_numbers_by_the_rule() {
    use auxlayer_plot::number;
    let out = tempfile::tempdir().unwrap();
    let st = Command::new(BIN)
        .args(["compare", "--protocols", "auxiliary,none"])
        .arg(scenario("compare/paper-attack.toml"))
        .arg("--out")
        .arg(out.path())
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let svg = std::fs::read_to_string(out.path().join("compare.svg")).unwrap();
    assert!(
        svg.contains("max_i |x_i - x0| [-]"),
        "no unit on compare.png's axis"
    );
    // On the paper's attack no error comes near the band: it is left out, and said so.
    assert!(
        svg.contains("below the axis"),
        "no band note in compare.svg"
    );
    assert!(
        !svg.contains(">band 0.05<"),
        "the band drawn in compare.svg"
    );
    let run = out.path().join("run");
    let st = Command::new(BIN)
        .args(["run", "--set", "protocol.kind=\"w-msr\""])
        .arg(scenario("compare/paper-attack.toml"))
        .arg("--out")
        .arg(&run)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let svg = std::fs::read_to_string(run.join("states.svg")).unwrap();
    assert!(
        svg.contains("physical state x_i [-]"),
        "no unit on states.png's axis"
    );
    let leader = format!("\nleader x0 = {}\n", number(7.33861));
    assert!(svg.contains(&leader), "{leader:?} not in states.svg");
}

/// The auxiliary layer under a continuous coupling sends no event-triggered sample: the
/// printed table and `compare.md` write "continuous" under its `events`, with a note;
/// `compare.csv` leaves the cell empty (a program reads no count, not 0).
#[test]
fn a_continuously_coupled_auxiliary_layer_reads_continuous_under_events() {
    let out = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .arg("compare")
        .arg(scenario("compare/ring10-compromised.toml"))
        .args(["--protocols", "auxiliary,w-msr", "--no-plots", "--out"])
        .arg(out.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let header: Vec<&str> = stdout.lines().next().unwrap().split_whitespace().collect();
    let events = header.iter().position(|h| *h == "events").unwrap();
    let row = |p: &str| -> Vec<String> {
        stdout
            .lines()
            .find(|l| l.split_whitespace().next() == Some(p))
            .unwrap_or_else(|| panic!("no row {p}: {stdout}"))
            .split_whitespace()
            .map(String::from)
            .collect()
    };
    // w-msr's settle time is a number, so its row has every cell; its events are 0.
    assert_eq!(row("w-msr")[events], "0", "{stdout}");
    assert!(
        row("auxiliary").contains(&"continuous".to_string()),
        "{stdout}"
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("note: \"continuous\" under events (auxiliary)"),
        "{stderr}"
    );
    let csv = rows(&out.path().join("compare.csv"));
    let aux = csv.iter().find(|r| &r[0] == "auxiliary").unwrap();
    assert_eq!(&aux[4], "", "no count: {aux:?}");
    let md = std::fs::read_to_string(out.path().join("compare.md")).unwrap();
    assert!(
        md.contains("\"continuous\" under events (auxiliary)"),
        "{md}"
    );
    // Under the paper's dynamic trigger its events are counted.
    let paper = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .arg("compare")
        .arg(scenario("compare/paper-attack.toml"))
        .args(["--protocols", "auxiliary", "--no-plots", "--out"])
        .arg(paper.path())
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(!String::from_utf8_lossy(&o.stderr).contains("under events"));
}
