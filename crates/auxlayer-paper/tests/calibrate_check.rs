//! `auxlayer calibrate` writes the paper's scenarios with the header lines that say what
//! `auxlayer check` says of them (`# check: ...`, and `# check --observed: ...` where a
//! condition needs a run). Written from the shipped scenarios' own parameters, every
//! file's lines are those of the shipped file, which the command line's tests compare
//! with `check` itself (`crates/auxlayer-cli/tests/scenarios.rs`).

use auxlayer::scenario::parse_file;
use auxlayer_paper::calibrate::write_scenarios;
use auxlayer_paper::paper::{params_from_files, BASE_SCENARIO, SHIPPED};
use std::path::Path;

fn check_lines(text: &str) -> Vec<&str> {
    text.lines()
        .take_while(|l| l.starts_with('#'))
        .filter(|l| l.starts_with("# check"))
        .collect()
}

#[test]
fn calibrated_scenarios_say_what_check_says() {
    let file = |text: &str| parse_file(text, Path::new("shipped.toml"), &[]).unwrap();
    let shipped: Vec<(&str, &str)> = SHIPPED
        .iter()
        .copied()
        .filter(|(n, _)| n.ends_with(".toml"))
        .collect();
    let files = [
        file(shipped[0].1),
        file(shipped[1].1),
        file(shipped[2].1),
        file(shipped[3].1),
    ];
    let p = params_from_files(&files).unwrap();
    let base = file(BASE_SCENARIO);
    let dir = std::env::temp_dir().join(format!("auxlayer-calibrate-check-{}", std::process::id()));
    let written = write_scenarios(&dir, &base, &p, "Calibrated in a test.").unwrap();
    assert_eq!(written.len(), 4);
    let mut observed = 0;
    for (name, text) in shipped {
        let got = std::fs::read_to_string(dir.join(name)).unwrap();
        let want = check_lines(text);
        assert!(
            !want.is_empty(),
            "{name}: the shipped file has no check line"
        );
        assert_eq!(check_lines(&got), want, "{name}");
        observed += want
            .iter()
            .filter(|l| l.starts_with("# check --observed"))
            .count();
    }
    assert!(observed >= 1, "no scenario needed --observed");
    std::fs::remove_dir_all(&dir).unwrap();
}
