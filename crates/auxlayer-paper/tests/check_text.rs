//! The text of `auxlayer check`: the bounds of both theorems are marked not guaranteed
//! when a condition they rest on fails, and only then.

use auxlayer::scenario::parse_file;
use auxlayer::theory::{conditions, design_report};
use auxlayer::Scenario;
use auxlayer_paper::check_text::format_report;
use auxlayer_paper::paper::SHIPPED;
use std::path::Path;

fn bounds_lines(text: &str) -> Vec<&str> {
    text.lines()
        .skip_while(|l| *l != "bounds:")
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .collect()
}

#[test]
fn the_bounds_say_not_guaranteed_when_a_condition_fails() {
    let (_, text) = SHIPPED
        .iter()
        .copied()
        .find(|(n, _)| n.ends_with("beta1.toml"))
        .expect("the shipped beta = 1 scenario");
    let file = parse_file(text, Path::new("beta1.toml"), &[]).unwrap();
    let sc = Scenario::from_file(file, "beta1").unwrap();
    let mut report = design_report(&sc);

    // As `check` without a run: every condition it checks holds, nothing is marked.
    assert!(report.conditions.iter().all(|c| c.holds));
    let text = format_report(&report);
    let lines = bounds_lines(&text);
    assert_eq!(lines.len(), 2, "{lines:?}");
    for l in &lines {
        assert!(!l.contains("not guaranteed"), "{l}");
    }

    // As `check --observed`: the attack the run reaches is beyond what eps covers.
    report.conditions = conditions(&sc, Some(18.0));
    let failed: Vec<&str> = report
        .conditions
        .iter()
        .filter(|c| !c.holds)
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(failed.len(), 1, "{failed:?}");
    assert!(failed[0].starts_with("eps >"), "{failed:?}");
    let text = format_report(&report);
    let lines = bounds_lines(&text);
    assert!(lines[0].starts_with("  Theorem 2:"), "{lines:?}");
    assert!(
        lines[1].starts_with("  Theorem 1: the states enter"),
        "{lines:?}"
    );
    for l in &lines {
        assert!(
            l.ends_with(&format!("(not guaranteed: {} fails)", failed[0])),
            "{l}"
        );
    }
}

/// A periodic rule's MIET is its period and a continuous coupling has none, both known
/// before any run: `check` says so instead of sending the user to `run`.
#[test]
fn periodic_and_continuous_rules_have_their_miet_line() {
    let (_, text) = SHIPPED
        .iter()
        .copied()
        .find(|(n, _)| n.ends_with("beta1.toml"))
        .expect("the shipped beta = 1 scenario");
    for (trigger, want) in [
        (
            r#"trigger={kind="periodic", h=0.01}"#,
            "  MIET: the period, h = 0.01 s",
        ),
        (
            r#"trigger={kind="continuous"}"#,
            "  MIET: none (a continuous coupling",
        ),
    ] {
        let file = parse_file(text, Path::new("beta1.toml"), &[trigger.to_string()]).unwrap();
        let sc = Scenario::from_file(file, "beta1").unwrap();
        let out = format_report(&design_report(&sc));
        assert!(out.contains(want), "{trigger}: {out}");
        assert!(!out.contains("see `auxlayer run`"), "{trigger}: {out}");
    }
}
