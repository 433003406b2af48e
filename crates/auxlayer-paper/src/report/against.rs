//! The section "Against W-MSR": its table, its claims and its slots on the page.

use super::*;
use crate::against::{continuous_links, Compared, Role, BAND};
use auxlayer::compare::Outcome;
use minijinja::Value;

/// The stem of the section's figure.
pub const FIGURE: &str = "fig8-against-wmsr";

/// What the table writes for the `link_messages` of a protocol whose links are used at
/// every solver step: its count is of steps times links, not of transmissions, and so
/// is not set beside ET-W-MSR's broadcasts (the page's footnote says so); the word of
/// `auxlayer compare`'s table.
pub const CONTINUOUS: &str = auxlayer::compare::CONTINUOUS;

/// A row per protocol and scenario under `compare.csv`'s header with the scenario's name
/// first; `row` gives a row's cells from the scenario, the outcome and its
/// `compare.csv` row.
fn per_scenario(
    compared: &[Compared],
    row: impl Fn(&Compared, &Outcome, &[String]) -> Vec<String>,
) -> Table {
    let mut t = Table::default();
    for c in compared {
        let rows = auxlayer::compare::table(&c.outcomes);
        if t.header.is_empty() {
            t.header = std::iter::once("scenario".to_string())
                .chain(rows[0].iter().cloned())
                .collect();
        }
        for (o, r) in c.outcomes.iter().zip(&rows[1..]) {
            t.row(row(c, o, r));
        }
    }
    t
}

/// Every protocol's outcome on every scenario of the section, for a reader (the page,
/// `against-wmsr.md`): the columns of `compare.csv` after the scenario's name, each
/// number written by [`number`], and `link_messages` [`CONTINUOUS`] for a protocol that
/// uses its links continuously ([`continuous_links`]).
pub fn against_table(compared: &[Compared]) -> Table {
    let opt = |v: Option<f64>| v.map_or(String::new(), number);
    let mut t = per_scenario(compared, |c, o, r| {
        let links = if continuous_links(&c.sc, &o.protocol) {
            CONTINUOUS.to_string()
        } else {
            o.link_messages.to_string()
        };
        vec![
            c.sc.name.clone(),
            o.protocol.clone(),
            number(o.final_error),
            opt(o.mean_error_last_tenth),
            opt(o.settle_time),
            if auxlayer::compare::continuous_events(&c.sc, &o.protocol) {
                CONTINUOUS.to_string()
            } else {
                o.events.to_string()
            },
            links,
            opt(o.trusted_compromised_fraction),
            // The termination, as `compare.csv` writes it (its last column).
            r.last().cloned().unwrap_or_default(),
        ]
    });
    // The word `continuous` says what the CSV's column of link counts does.
    t.header.retain(|h| h != auxlayer::compare::LINK_COUNTS);
    t
}

/// `against-wmsr.csv`: `compare.csv`'s rows for every scenario of the section, after
/// the scenario's name: every digit, and `link_messages` the count (the table for a
/// reader, [`against_table`], writes `continuous` and rounds).
pub fn against_csv_table(compared: &[Compared]) -> Table {
    per_scenario(compared, |c, _, r| {
        std::iter::once(c.sc.name.clone())
            .chain(r.iter().cloned())
            .collect()
    })
}

/// Whether a protocol's tracking error stays within the band to the end.
fn reaches(o: Option<&Outcome>) -> bool {
    o.is_some_and(|o| o.settle_time.is_some() && o.termination.completed())
}

/// `final max_i |x_i - x0| = ...` of a protocol, or why there is none.
fn final_error(c: &Compared, protocol: &str) -> String {
    c.outcome(protocol)
        .map_or(format!("{protocol}: not run"), |o| {
            format!(
                "{protocol}: final {}{}",
                number(o.final_error),
                o.settle_time.map_or(String::new(), |t| format!(
                    " (within {} from t = {} s)",
                    number(BAND),
                    number(t)
                ))
            )
        })
}

/// The robustness of a scenario's graph and W-MSR's condition, in words.
fn condition(c: &Compared) -> String {
    let w = &c.graph.w_msr;
    format!(
        "strongly r-robust w.r.t. the pinned agents with r = {}; W-MSR with f = {} needs r >= {}",
        c.graph.robustness_wrt_pinned.describe(),
        w.f,
        w.needs_with_faults
    )
}

/// The claims of the section, decided from the runs of each scenario by its role.
pub fn against_claims(compared: &[Compared]) -> Vec<Claim> {
    let mut out = Vec::new();
    for c in compared {
        let name = &c.sc.name;
        let f = c.graph.w_msr.f;
        let numbers = ["auxiliary", "none", "w-msr", "et-w-msr"]
            .iter()
            .map(|p| final_error(c, p))
            .collect::<Vec<_>>()
            .join("; ");
        match c.case.role {
            Role::PaperAttack => {
                let fails = c.graph.w_msr.holds_with_faults == Some(false);
                out.push(Claim {
                    paper: false,
                    guaranteed: true,
                    claim: format!("On the paper's graph and attack ({name}), W-MSR with f = {f} does not reach the leader"),
                    holds: !reaches(c.outcome("w-msr")) && fails,
                    detail: format!("{}; {numbers}", condition(c)),
                });
                let (aux, none) = (c.outcome("auxiliary"), c.outcome("none"));
                out.push(Claim {
                    paper: false,
                    guaranteed: true,
                    claim: format!("On the paper's graph and attack ({name}), the auxiliary layer ends closer to the leader than no defence"),
                    holds: matches!((aux, none), (Some(a), Some(n)) if a.final_error < n.final_error),
                    detail: numbers,
                });
            }
            Role::ConditionHolds => {
                out.push(Claim {
                    paper: false,
                    // W-MSR's guarantee needs the graph's condition; without it, reaching
                    // the leader is observed, not guaranteed.
                    guaranteed: c.graph.w_msr.holds_with_faults == Some(true),
                    claim: format!("On {name}, where W-MSR's condition holds, W-MSR with f = {f} reaches the leader"),
                    holds: reaches(c.outcome("w-msr")),
                    detail: format!("{}; {}", condition(c), final_error(c, "w-msr")),
                });
                out.push(Claim {
                    paper: false,
                    guaranteed: true,
                    claim: format!(
                        "On {name}, without defence the followers do not reach the leader"
                    ),
                    holds: c.outcome("none").is_some_and(|o| o.settle_time.is_none()),
                    detail: final_error(c, "none"),
                });
            }
        }
    }
    out
}

/// The followers (1-based) of a list, as words: "3", "4 and 5", "1, 2 and 3".
fn followers(list: &[usize]) -> String {
    let words: Vec<String> = list.iter().map(usize::to_string).collect();
    match words.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
    }
}

/// The follower (1-based) farthest from the leader at the end, and its final state.
fn farthest(o: &Outcome, x0: f64) -> Option<(usize, f64)> {
    o.final_x
        .iter()
        .enumerate()
        .max_by(|a, b| (a.1 - x0).abs().total_cmp(&(b.1 - x0).abs()))
        .map(|(i, &x)| (i + 1, x))
}

/// The range of the followers' final states, as "[lo, hi]".
fn spread_of(o: &Outcome) -> String {
    let (lo, hi) = o
        .final_x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    format!("[{}, {}]", number(lo), number(hi))
}

/// Why W-MSR ends nearer the leader than the auxiliary layer on the paper's graph, told
/// from the runs: present only when it does (its final `max_i |x_i - x0|` below the
/// auxiliary layer's) and neither reaches the leader. The followers that keep their
/// initial states to the end (with at most `f` neighbours, W-MSR may discard all they
/// hear: `auxlayer check`'s list), where each protocol's farthest follower stops, the
/// spread of the final states, and the time W-MSR's followers used an attacked value.
pub fn wmsr_remark(c: &Compared) -> Option<String> {
    if c.case.role != Role::PaperAttack {
        return None;
    }
    let (w, a) = (c.outcome("w-msr")?, c.outcome("auxiliary")?);
    let nearer = w.final_error.total_cmp(&a.final_error).is_lt() && w.final_error.is_finite();
    if !nearer || reaches(Some(w)) || reaches(Some(a)) {
        return None;
    }
    let x0 = c.sc.leader;
    let f = c.graph.w_msr.f;
    let (wk, wx) = farthest(w, x0)?;
    let (ak, ax) = farthest(a, x0)?;
    let mut s = format!(
        "Why W-MSR ends nearer the leader here ({} against the auxiliary layer's {}): neither reaches it",
        number(w.final_error),
        number(a.final_error)
    );
    if let Some(xad) = crate::figures::attack_target(&c.sc) {
        let nearer = |x: f64| (x - xad).abs() < (x - x0).abs();
        if nearer(wx) && nearer(ax) {
            s += &format!(
                ", and under both the farthest follower ends nearer the attacker's target x_ad = {} than the leader",
                number(xad)
            );
        }
    }
    s += ".";
    let kept: Vec<usize> = w
        .final_x
        .iter()
        .zip(&c.sc.initial_x)
        .enumerate()
        .filter(|(_, (x, x_init))| x == x_init)
        .map(|(i, _)| i + 1)
        .collect();
    if !kept.is_empty() {
        let values: Vec<String> = kept
            .iter()
            .map(|&i| number(c.sc.initial_x[i - 1]))
            .collect();
        let few = &c.graph.w_msr.agents_at_most_f_neighbours;
        let one = kept.len() == 1;
        let (they, keep, their) = if one {
            ("it", "keeps", "its")
        } else {
            ("they", "keep", "their")
        };
        s += &format!(
            " Under W-MSR with f = {f}, follower{} {}",
            if one { "" } else { "s" },
            followers(&kept)
        );
        if kept.iter().all(|i| few.contains(i)) {
            s += &format!(
                " {} at most {f} neighbour{}{}, so W-MSR may discard all {they} {}, and {they}",
                if one { "has" } else { "have" },
                if f == 1 { "" } else { "s" },
                if one { "" } else { " each" },
                if one { "hears" } else { "hear" },
            );
        }
        s += &format!(
            " {keep} {their} initial state{} ({}) to the end.",
            if one { "" } else { "s" },
            values.join(", ")
        );
    }
    s += &format!(
        " W-MSR's followers end spread over {}, its farthest, follower {wk}, at {}; the auxiliary layer's (beta = {}) end over {}, its farthest, follower {ak}, at {}.",
        spread_of(w),
        number(wx),
        number(c.sc.file.auxiliary.beta),
        spread_of(a),
        number(ax)
    );
    if let Some(p) = w.trusted_compromised_fraction.filter(|p| *p > 0.0) {
        s += &format!(
            " Some follower used an attacked value during {}% of W-MSR's run: its smaller largest error is where its followers stop, not the attack kept out.",
            number(100.0 * p)
        );
    }
    Some(s)
}

/// The slots of the section.
pub fn against_slots(res: &Results, svgs: &[(String, String)], tables: &Tables) -> Value {
    let svg = svgs
        .iter()
        .find(|(s, _)| s == FIGURE)
        .map_or(String::new(), |(_, v)| svg_only(v).to_string());
    let cases: Vec<Value> = res
        .against
        .iter()
        .map(|c| {
            Value::from_iter([
                ("name", Value::from_safe_string(esc(&c.sc.name))),
                ("path", Value::from_safe_string(esc(c.case.path))),
                (
                    "file",
                    Value::from_safe_string(esc(std::path::Path::new(c.case.path)
                        .file_name()
                        .and_then(|n| n.to_str())
                        .unwrap_or(c.case.path))),
                ),
                ("agents", Value::from(c.sc.agents())),
                (
                    "beta",
                    Value::from_safe_string(format!("{}", c.sc.file.auxiliary.beta)),
                ),
                (
                    "role",
                    Value::from(match c.case.role {
                        Role::PaperAttack => "paper",
                        Role::ConditionHolds => "holds",
                    }),
                ),
                ("condition", Value::from_safe_string(esc(&condition(c)))),
                (
                    "holds",
                    Value::from(c.graph.w_msr.holds_with_faults == Some(true)),
                ),
                (
                    "remark",
                    Value::from_safe_string(wmsr_remark(c).map_or(String::new(), |r| esc(&r))),
                ),
            ])
        })
        .collect();
    let continuous: Vec<&str> = res
        .against
        .first()
        .map(|c| {
            c.outcomes
                .iter()
                .filter(|o| continuous_links(&c.sc, &o.protocol))
                .map(|o| o.protocol.as_str())
                .collect()
        })
        .unwrap_or_default();
    // The scenarios whose auxiliary layer is coupled continuously (`events` continuous).
    let coupled: Vec<&str> = res
        .against
        .iter()
        .filter(|c| auxlayer::compare::continuous_events(&c.sc, "auxiliary"))
        .map(|c| c.sc.name.as_str())
        .collect();
    Value::from_iter([
        ("cases", Value::from(cases)),
        ("coupled", Value::from_safe_string(esc(&coupled.join(", ")))),
        ("continuous", Value::from_safe_string(esc(CONTINUOUS))),
        (
            "continuous_protocols",
            Value::from_safe_string(esc(&continuous.join(", "))),
        ),
        ("band", Value::from_safe_string(format!("{BAND}"))),
        ("figure", Value::from_safe_string(svg)),
        ("table", Value::from_safe_string(tables.against.html())),
    ])
}
