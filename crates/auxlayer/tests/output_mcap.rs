//! `[output] mcap`: the MCAP recording's file name, checked when the scenario is read.

mod common;

use common::*;

#[test]
fn an_mcap_file_is_kept_as_given() {
    let sc = scenario(&paper_text(), &["output.mcap=\"run.mcap\""]);
    assert_eq!(sc.output.mcap, Some("run.mcap".into()));
    let sc = scenario(&paper_text(), &[]);
    assert_eq!(sc.output.mcap, None);
}

#[test]
fn a_name_that_is_not_an_mcap_file_is_rejected() {
    for bad in ["", "run.csv", "results/", "results/.mcap", "  "] {
        let m = rejection(&paper_text(), &[&format!("output.mcap={bad:?}")]);
        assert_eq!(
            m,
            format!("`output.mcap` = {bad:?}: expected a file name ending in .mcap (relative to the output directory unless absolute)")
        );
    }
    let m = rejection(&paper_text(), &["output.mcap=3"]);
    assert!(m.contains("output.mcap"), "{m}");
}
