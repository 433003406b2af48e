//! A closed stdout (`auxlayer run f.toml | head -1`) ends every command as it ends other
//! Unix tools, by SIGPIPE, with no panic message; the files written before stay (README,
//! "Output streams and exit status").
#![cfg(unix)]

use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_auxlayer");
const SIGPIPE: i32 = 13;

fn scenario(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(rel)
        .to_str()
        .unwrap()
        .to_string()
}

#[test]
fn a_closed_stdout_ends_each_command_by_sigpipe_without_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let out = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let paper = scenario("paper/beta1.toml");
    let short = ["--set", "t_end=0.5", "--no-plots"];
    let mut cases: Vec<(Vec<String>, Option<String>)> = vec![
        (vec!["check".into(), paper.clone()], None),
        (
            [&["run", &paper, "--out", &out("run")][..], &short[..]]
                .concat()
                .iter()
                .map(|s| s.to_string())
                .collect(),
            Some(out("run")),
        ),
        (
            [
                &["run", &paper, "--json", "--out", &out("json")][..],
                &short[..],
            ]
            .concat()
            .iter()
            .map(|s| s.to_string())
            .collect(),
            Some(out("json")),
        ),
    ];
    if cfg!(feature = "net") {
        let ring = scenario("compare/ring10-byzantine.toml");
        let args = [
            "net",
            &ring,
            "--set",
            "protocol.kind=\"et-w-msr\"",
            "--set",
            "t_end=0.5",
            "--in-memory",
            "1e-4",
            "--no-plots",
            "--quiet",
            "--out",
            &out("net"),
        ];
        cases.push((
            args.iter().map(|s| s.to_string()).collect(),
            Some(out("net")),
        ));
    }
    for (args, written) in cases {
        // The reading end is closed before the command starts: its first write to
        // stdout meets a pipe without a reader.
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let o = Command::new(BIN)
            .args(&args)
            .stdout(writer)
            .stderr(Stdio::piped())
            .output()
            .expect("run the binary");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert_eq!(
            o.status.signal(),
            Some(SIGPIPE),
            "{args:?}: {:?}, {stderr}",
            o.status
        );
        if let Some(d) = written {
            assert!(
                Path::new(&d).join("summary.json").is_file(),
                "{args:?}: summary.json was not written before the summary was printed"
            );
        }
    }
}
