//! The claims of the section "Against W-MSR" are decided from the runs: they hold on the
//! shipped scenarios, and change when the numbers they read change.
use auxlayer_paper::against::{self, Compared, Role, CASES};
use auxlayer_paper::report::{against_claims, against_csv_table, against_table};
use std::sync::OnceLock;

fn runs() -> &'static [Compared] {
    static RUNS: OnceLock<Vec<Compared>> = OnceLock::new();
    RUNS.get_or_init(|| against::run().unwrap())
}

fn verdicts(c: &[Compared]) -> Vec<&'static str> {
    against_claims(c).iter().map(|c| c.verdict()).collect()
}

/// A copy of the runs (outcomes and graph reports), with `f` applied to the case of `role`.
fn changed(role: Role, f: impl Fn(&mut Compared)) -> Vec<Compared> {
    CASES
        .iter()
        .map(|case| {
            let mut c = against::run_case(*case).unwrap();
            if case.role == role {
                f(&mut c);
            }
            c
        })
        .collect()
}

fn outcome<'a>(c: &'a mut Compared, p: &str) -> &'a mut auxlayer::compare::Outcome {
    c.outcomes.iter_mut().find(|o| o.protocol == p).unwrap()
}

#[test]
fn the_section_runs_one_scenario_of_each_role_with_every_protocol() {
    let r = runs();
    assert_eq!(r.len(), CASES.len());
    assert!(r.iter().any(|c| c.case.role == Role::PaperAttack));
    assert!(r.iter().any(|c| c.case.role == Role::ConditionHolds));
    for c in r {
        let names: Vec<&str> = c.outcomes.iter().map(|o| o.protocol.as_str()).collect();
        assert_eq!(names, ["auxiliary", "none", "w-msr", "et-w-msr"]);
    }
    // The table has a row per protocol and scenario, after a header of compare.csv's
    // columns with the scenario's name first.
    let t = against_table(r);
    assert_eq!(t.header[0], "scenario");
    assert_eq!(t.header[1], "protocol");
    assert_eq!(t.rows.len(), 4 * CASES.len());
    // The CSV's cells are the outcomes' own values, for a program: every digit, the
    // link count where the table for a reader writes "continuous".
    let c = against_csv_table(r);
    // The CSV has one column more: what each link count counts, which the table for
    // a reader says with the word "continuous".
    let mut said = c.header.clone();
    said.retain(|h| h != "link_messages_count");
    assert_eq!(said, t.header);
    assert_eq!(said.len() + 1, c.header.len());
    let (fe, lm) = (
        c.header.iter().position(|h| h == "final_error").unwrap(),
        c.header.iter().position(|h| h == "link_messages").unwrap(),
    );
    let outcomes = r.iter().flat_map(|c| &c.outcomes);
    for (row, o) in c.rows.iter().zip(outcomes) {
        assert_eq!(row[fe].parse::<f64>().unwrap(), o.final_error, "{row:?}");
        assert_eq!(row[lm].parse::<u64>().unwrap(), o.link_messages, "{row:?}");
    }
    assert!(t.rows.iter().any(|r| r[lm] == "continuous"));
}

#[test]
fn on_the_shipped_scenarios_every_claim_of_the_section_holds() {
    let r = runs();
    // W-MSR's condition, as `auxlayer check` computes it: it fails on the paper's graph
    // and holds on the ring.
    for c in r {
        let holds = c.graph.w_msr.holds_with_faults;
        match c.case.role {
            Role::PaperAttack => assert_eq!(holds, Some(false), "{}", c.sc.name),
            Role::ConditionHolds => assert_eq!(holds, Some(true), "{}", c.sc.name),
        }
    }
    let claims = against_claims(r);
    assert_eq!(claims.len(), 4);
    for c in &claims {
        assert_eq!(c.verdict(), "yes", "{}: {}", c.claim, c.detail);
    }
}

#[test]
fn w_msr_reaching_the_leader_on_the_paper_s_graph_fails_its_claim() {
    let c = changed(Role::PaperAttack, |c| {
        let o = outcome(c, "w-msr");
        o.settle_time = Some(1.0);
    });
    assert_eq!(verdicts(&c), ["no", "yes", "yes", "yes"]);
}

#[test]
fn the_auxiliary_layer_no_closer_than_no_defence_fails_its_claim() {
    let c = changed(Role::PaperAttack, |c| {
        let none = outcome(c, "none").final_error;
        outcome(c, "auxiliary").final_error = none;
    });
    assert_eq!(verdicts(&c), ["yes", "no", "yes", "yes"]);
}

#[test]
fn w_msr_ending_outside_the_band_on_the_ring_fails_its_claim() {
    let c = changed(Role::ConditionHolds, |c| {
        outcome(c, "w-msr").settle_time = None;
    });
    assert_eq!(verdicts(&c), ["yes", "yes", "no", "yes"]);
}

#[test]
fn w_msr_on_a_graph_without_its_condition_is_not_guaranteed() {
    let c = changed(Role::ConditionHolds, |c| {
        c.graph.w_msr.holds_with_faults = Some(false);
    });
    assert_eq!(verdicts(&c), ["yes", "yes", "not guaranteed", "yes"]);
}

#[test]
fn no_defence_reaching_the_leader_on_the_ring_fails_its_claim() {
    let c = changed(Role::ConditionHolds, |c| {
        outcome(c, "none").settle_time = Some(3.0);
    });
    assert_eq!(verdicts(&c), ["yes", "yes", "yes", "no"]);
}

fn paper_case(c: &[Compared]) -> &Compared {
    c.iter().find(|c| c.case.role == Role::PaperAttack).unwrap()
}

/// On the paper's graph W-MSR ends nearer the leader than the auxiliary layer at
/// beta = 1, and the report says why, from the runs: its numbers are the outcomes'.
#[test]
fn why_w_msr_ends_nearer_the_leader_is_told_where_it_does() {
    use auxlayer_paper::report::wmsr_remark;
    use auxlayer_plot::number;
    let r = runs();
    let c = paper_case(r);
    let (w, a) = (c.outcome("w-msr").unwrap(), c.outcome("auxiliary").unwrap());
    assert!(w.final_error < a.final_error);
    let remark = wmsr_remark(c).expect("a remark where W-MSR ends nearer");
    for n in [w.final_error, a.final_error] {
        assert!(remark.contains(&number(n)), "{remark}");
    }
    // The followers that never moved under W-MSR are named with their states.
    let kept: Vec<usize> = (0..c.sc.agents())
        .filter(|&i| w.final_x[i] == c.sc.initial_x[i])
        .collect();
    assert!(!kept.is_empty());
    for i in kept {
        assert!(
            remark.contains(&number(c.sc.initial_x[i])),
            "follower {}: {remark}",
            i + 1
        );
    }
    assert!(remark.contains("neither reaches it"), "{remark}");
    // The ring, where W-MSR reaches the leader, has none.
    let ring = r
        .iter()
        .find(|c| c.case.role == Role::ConditionHolds)
        .unwrap();
    assert_eq!(wmsr_remark(ring), None);
}

#[test]
fn the_remark_on_w_msr_goes_when_it_no_longer_ends_nearer() {
    use auxlayer_paper::report::wmsr_remark;
    let c = changed(Role::PaperAttack, |c| {
        let aux = outcome(c, "auxiliary").final_error;
        outcome(c, "w-msr").final_error = aux;
    });
    assert_eq!(wmsr_remark(paper_case(&c)), None);
    // Nor when one of them reaches the leader.
    let c = changed(Role::PaperAttack, |c| {
        outcome(c, "auxiliary").settle_time = Some(5.0);
    });
    assert_eq!(wmsr_remark(paper_case(&c)), None);
}

#[test]
fn the_remark_on_w_msr_follows_the_numbers_it_reads() {
    use auxlayer_paper::report::wmsr_remark;
    // Follower 5 moves after all: only follower 4 is said to keep its initial state,
    // and the spread of the final states is the new one.
    let c = changed(Role::PaperAttack, |c| {
        outcome(c, "w-msr").final_x[4] = 4.5;
    });
    let remark = wmsr_remark(paper_case(&c)).unwrap();
    assert!(
        remark.contains("follower 4 has at most 1 neighbour"),
        "{remark}"
    );
    assert!(remark.contains("keeps its initial state (4)"), "{remark}");
    assert!(remark.contains(", 4.5]"), "{remark}");
    // No follower used an attacked value: the remark does not say one did.
    let c = changed(Role::PaperAttack, |c| {
        outcome(c, "w-msr").trusted_compromised_fraction = Some(0.0);
    });
    let remark = wmsr_remark(paper_case(&c)).unwrap();
    assert!(!remark.contains("attacked value"), "{remark}");
}
