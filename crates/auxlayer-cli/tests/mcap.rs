//! `--mcap FILE` and `[output] mcap` on the command line: where the recording goes, what
//! it holds (one message per recorded row and topic, one per event), and its log times.

use auxlayer_ros::msg::{Event, Message};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_auxlayer");

fn robots() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-robots-attack.toml")
}

fn auxlayer(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("the binary runs")
}

/// Per topic, the log times and the raw messages.
fn topics(path: &Path) -> BTreeMap<String, Vec<(u64, Vec<u8>)>> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut out: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        out.entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, m.data.to_vec()));
    }
    out
}

/// The first column of a CSV file's rows, as numbers.
fn times(csv: &Path) -> Vec<f64> {
    let mut r = csv::Reader::from_path(csv).unwrap();
    r.records()
        .map(|row| row.unwrap()[0].parse().unwrap())
        .collect()
}

#[test]
fn the_flag_wins_over_the_key_and_the_key_is_relative_to_the_output_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let (sc, out_s) = (robots(), out.to_str().unwrap().to_string());
    let key = "output.mcap=\"rec/key.mcap\"";
    let base = [
        sc.to_str().unwrap(),
        "--out",
        &out_s,
        "--no-plots",
        "--set",
        "t_end=3.0",
    ];
    let o = auxlayer(&[&["run"], &base[..], &["--set", key]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let by_key = out.join("rec/key.mcap");
    let t = times(&out.join("trajectory.csv"));
    let got = topics(&by_key);
    assert_eq!(got["/auxlayer/physical/state"].len(), t.len());
    let want: Vec<u64> = t.iter().map(|t| (t * 1e9).round() as u64).collect();
    let logs: Vec<u64> = got["/robot2/pose"].iter().map(|m| m.0).collect();
    assert_eq!(logs, want);
    std::fs::remove_file(&by_key).unwrap();
    let flag = dir.path().join("flag.mcap");
    let o = auxlayer(
        &[
            &["run"],
            &base[..],
            &["--set", key, "--mcap", flag.to_str().unwrap()],
        ]
        .concat(),
    );
    assert!(o.status.success());
    assert!(flag.is_file());
    assert!(!by_key.exists(), "--mcap replaces [output] mcap");
}

#[test]
fn a_bad_key_is_invalid_input() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    let o = auxlayer(&[
        "run",
        robots().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--set",
        "output.mcap=\"run.csv\"",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("`output.mcap` = \"run.csv\": expected a file name ending in .mcap"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn an_unwritable_recording_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, "").unwrap();
    let target = blocker.join("run.mcap");
    let o = auxlayer(&[
        "run",
        robots().to_str().unwrap(),
        "--out",
        dir.path().join("out").to_str().unwrap(),
        "--no-plots",
        "--set",
        "t_end=1.0",
        "--mcap",
        target.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.starts_with("error: writing the MCAP recording"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"));
}

/// A networked run: the merged rows and the events with their sequence numbers, stamped
/// with the wall clock (the run's start plus its run time).
#[test]
#[cfg(feature = "net")]
fn net_records_the_merged_run_on_the_wall_clock() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("net");
    let path = dir.path().join("net.mcap");
    let before = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    let o = auxlayer(&[
        "net",
        robots().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-plots",
        "--set",
        "t_end=1.0",
        "--mcap",
        path.to_str().unwrap(),
    ]);
    let after = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let got = topics(&path);
    let t = times(&out.join("trajectory.csv"));
    let rows = &got["/auxlayer/physical/state"];
    assert_eq!(rows.len(), t.len());
    // One start for every row: log time minus run time is the same to within rounding.
    let start = rows[0].0 - (t[0] * 1e9).round() as u64;
    assert!(
        before <= start && start <= after,
        "{before} <= {start} <= {after}"
    );
    for (k, (log, _)) in rows.iter().enumerate() {
        assert_eq!(*log, start + (t[k] * 1e9).round() as u64, "row {k}");
    }
    let mut r = csv::Reader::from_path(out.join("events.csv")).unwrap();
    let events: Vec<csv::StringRecord> = r.records().map(|e| e.unwrap()).collect();
    let msgs = &got["/auxlayer/events"];
    assert_eq!(msgs.len(), events.len());
    assert!(!events.is_empty());
    for (e, (_, data)) in events.iter().zip(msgs) {
        let m = Event::decode(data).unwrap();
        assert_eq!(m.t, e[0].parse::<f64>().unwrap());
        assert_eq!(m.layer, &e[1]);
        assert_eq!(m.agent, e[2].parse::<u32>().unwrap_or(0));
        assert_eq!(m.sequence, e[3].parse::<u64>().unwrap());
    }
}
