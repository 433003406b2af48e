//! Every shipped scenario says in its header what `auxlayer check` says of it: a line
//! `# check: the theorems' conditions hold` or `# check: fails NAME; NAME`, and, where
//! check lists conditions it cannot decide without a run, a line `# check --observed:
//! ...` with what `check --observed` (which simulates, as `run` does) says. And `check
//! --strict --observed` agrees with `run` on the conditions a run fails.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_auxlayer");

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenarios(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            scenarios(&p, out);
        } else if p.extension().is_some_and(|x| x == "toml") {
            out.push(p);
        }
    }
}

/// `check --json` (with `extra` arguments): the names of the failed conditions, and
/// those it lists as not checked (on standard error).
fn check(file: &Path, extra: &[&str]) -> (Vec<String>, Vec<String>) {
    let o = Command::new(BIN)
        .arg("check")
        .arg(file)
        .arg("--json")
        .args(extra)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}: {}",
        file.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let failed = v["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| !c["holds"].as_bool().unwrap())
        .map(|c| c["name"].as_str().unwrap().to_string())
        .collect();
    let err = String::from_utf8_lossy(&o.stderr);
    let unchecked = err
        .lines()
        .find_map(|l| l.strip_prefix("note: not checked here: "))
        .map(|l| {
            l.split(": these conditions")
                .next()
                .unwrap()
                .split("; ")
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default();
    (failed, unchecked)
}

fn verdict(failed: &[String]) -> String {
    if failed.is_empty() {
        "the theorems' conditions hold".into()
    } else {
        format!("fails {}", failed.join("; "))
    }
}

/// The header's line that starts with `prefix` (the comment lines before the first key).
fn header_line(text: &str, prefix: &str) -> Option<String> {
    text.lines()
        .take_while(|l| l.starts_with('#'))
        .find_map(|l| l.strip_prefix(prefix))
        .map(str::to_string)
}

#[test]
fn every_shipped_scenario_says_what_check_says() {
    let mut files = Vec::new();
    scenarios(&root().join("scenarios"), &mut files);
    files.sort();
    assert!(files.len() >= 20, "{files:?}");
    let mut observed = 0;
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let (failed, unchecked) = check(f, &[]);
        let said = header_line(&text, "# check: ")
            .unwrap_or_else(|| panic!("{}: no `# check:` line in the header", f.display()));
        assert_eq!(said, verdict(&failed), "{}", f.display());
        let said_observed = header_line(&text, "# check --observed: ");
        if unchecked.is_empty() {
            assert!(
                said_observed.is_none(),
                "{}: check lists nothing it cannot decide",
                f.display()
            );
        } else {
            let said = said_observed.unwrap_or_else(|| {
                panic!(
                    "{}: check does not decide {unchecked:?}: the header needs a `# check --observed:` line",
                    f.display()
                )
            });
            let (failed, rest) = check(f, &["--observed"]);
            assert!(rest.is_empty(), "{}: {rest:?}", f.display());
            assert_eq!(said, verdict(&failed), "{}", f.display());
            observed += 1;
        }
    }
    assert!(observed >= 1);
}

/// `check --strict` passed the paper's beta = 1 design while `run` reported a failed
/// condition on the observed attack. `check` now says it did not check it, and `check
/// --strict --observed` fails on the same conditions as `run`.
#[test]
fn check_strict_observed_agrees_with_run() {
    let file = root().join("scenarios/paper/beta1.toml");
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .arg("run")
        .arg(&file)
        .args(["--no-plots", "--json", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success());
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let run_failed: Vec<&str> = s["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| !c["holds"].as_bool().unwrap())
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert!(!run_failed.is_empty(), "the case this test is about");
    let (failed, _) = check(&file, &["--observed"]);
    assert_eq!(failed, run_failed);
    let strict = |extra: &[&str]| {
        let o = Command::new(BIN)
            .arg("check")
            .arg(&file)
            .arg("--strict")
            .args(extra)
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).to_string(),
        )
    };
    let (code, out) = strict(&[]);
    assert_eq!(code, Some(0));
    assert!(out.contains("not checked here: eps"), "{out}");
    assert!(out.contains("check --observed"), "{out}");
    let (code, out) = strict(&["--observed"]);
    assert_eq!(code, Some(1), "{out}");
    assert!(!out.contains("not checked here"), "{out}");
}
