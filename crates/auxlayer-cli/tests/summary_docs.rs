//! Every field that `auxlayer net` writes under `network` and `prediction` in
//! `summary.json` is in docs/NETWORK.md's table ("Every field of `network` and
//! `prediction`"), for the layer nodes on zenoh, one node per agent in memory, and a
//! single-layer protocol in memory. `prediction.simulator` is the predicting run's own
//! summary and is documented with `run`'s.
#![cfg(feature = "net")]

use serde_json::Value;
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_auxlayer");

fn scenario(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// The table's rows: the backticked names of the first column, each with its row.
fn table_rows(doc: &str) -> Vec<(Vec<String>, String)> {
    let start = doc
        .find("**Every field of `network` and `prediction`.**")
        .expect("docs/NETWORK.md has the table of the network fields");
    doc[start..]
        .lines()
        .skip_while(|l| !l.starts_with("| field"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let first = l.split('|').nth(1).unwrap_or("");
            let names = first
                .split('`')
                .skip(1)
                .step_by(2)
                .map(|n| n.trim_end_matches("[]").to_string())
                .collect();
            (names, l.to_string())
        })
        .collect()
}

/// The leaf paths under `v`, arrays of objects written `name[]`.
fn leaves(v: &Value, path: &str, out: &mut Vec<String>) {
    match v {
        Value::Object(m) if !m.is_empty() => {
            for (k, x) in m {
                leaves(x, &format!("{path}.{k}"), out);
            }
        }
        Value::Array(a) if a.first().is_some_and(Value::is_object) => {
            for x in a {
                leaves(x, &format!("{path}[]"), out);
            }
        }
        _ => out.push(path.to_string()),
    }
}

/// The fields of `summary` that the table does not document: a field is documented
/// when a row names a prefix of its path and the row's text holds each remaining part.
fn undocumented(summary: &Value, rows: &[(Vec<String>, String)]) -> Vec<String> {
    let mut paths = Vec::new();
    for top in ["network", "prediction"] {
        if let Some(v) = summary.get(top) {
            leaves(v, top, &mut paths);
        }
    }
    paths.sort();
    paths.dedup();
    paths
        .into_iter()
        .filter(|p| !p.starts_with("prediction.simulator"))
        .filter(|p| {
            let plain = p.replace("[]", "");
            let best = rows
                .iter()
                .flat_map(|(names, row)| names.iter().map(move |n| (n, row)))
                .filter(|(n, _)| plain == **n || plain.starts_with(&format!("{n}.")))
                .max_by_key(|(n, _)| n.len());
            match best {
                None => true,
                Some((n, row)) => plain[n.len()..]
                    .split('.')
                    .filter(|part| !part.is_empty())
                    .any(|part| !row.contains(part)),
            }
        })
        .collect()
}

fn net(dir: &Path, name: &str, args: &[&str]) -> Value {
    let out = dir.join(name);
    let o = Command::new(BIN)
        .arg("net")
        .args(args)
        .args(["--quiet", "--no-plots", "--out", out.to_str().unwrap()])
        .output()
        .expect("run the binary");
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn every_network_field_of_the_summary_is_documented() {
    let doc = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/NETWORK.md"
    ))
    .unwrap();
    let rows = table_rows(&doc);
    assert!(rows.len() > 10, "{rows:?}");
    let dir = tempfile::tempdir().unwrap();
    let ring = scenario("compare/ring10-byzantine.toml");
    let runs = [
        net(
            dir.path(),
            "layers",
            &[
                &scenario("paper-simulation.toml"),
                "--set",
                "t_end=1",
                "--set",
                "network.tick_rate=200",
            ],
        ),
        net(
            dir.path(),
            "agents",
            &[
                &ring,
                "--set",
                "t_end=0.5",
                "--split",
                "agents",
                "--in-memory",
                "1e-4",
            ],
        ),
        net(
            dir.path(),
            "single",
            &[
                &ring,
                "--set",
                "t_end=0.5",
                "--set",
                "protocol.kind=\"et-w-msr\"",
                "--in-memory",
                "1e-4",
            ],
        ),
    ];
    for (name, s) in ["layers", "agents", "single"].iter().zip(&runs) {
        let missing = undocumented(s, &rows);
        assert!(
            missing.is_empty(),
            "{name}: not in docs/NETWORK.md's table: {missing:?}"
        );
    }
    // The check can fail: a field the table does not name is found.
    let mut extra = runs[0].clone();
    extra["network"]["timing"]["no_such_field"] = Value::from(1);
    assert_eq!(
        undocumented(&extra, &rows),
        vec!["network.timing.no_such_field".to_string()]
    );
}
