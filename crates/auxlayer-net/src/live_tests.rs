//! Tests of the live view's rows, notes and names, without zenoh.

use super::*;

fn status(node: &str) -> Status {
    Status {
        node: node.into(),
        t_end: 20.0,
        ..Status::default()
    }
}

/// The cells of the rendered line that starts with `name`.
fn cells_of(lines: &[String], name: &str) -> Vec<String> {
    lines
        .iter()
        .find(|l| l.starts_with(name))
        .unwrap_or_else(|| panic!("no row {name:?} in {lines:?}"))
        .split_whitespace()
        .map(str::to_string)
        .collect()
}

fn at(node: &str, t: f64, done: bool) -> Status {
    Status {
        node: node.into(),
        t,
        t_end: 20.0,
        done,
        ..Status::default()
    }
}

/// The attacker's status alone said "every layer node is done" (there were none):
/// `watch` ended at once, showing the attacker only.
#[test]
fn the_attackers_status_alone_is_not_a_finished_run() {
    let mut v = LiveView::default();
    v.update(at("attacker", 1.2, false));
    assert!(!v.layers_at_horizon());
    v.update(at("physical", 20.0, true));
    assert!(!v.layers_at_horizon(), "the auxiliary layer is not seen");
    v.update(at("auxiliary", 20.0, true));
    assert!(v.layers_at_horizon());
    // One node per agent: both layers, the same agents 1..=n, all at the horizon.
    let mut w = LiveView::default();
    for i in 1..=3 {
        w.update(at(&format!("physical-{i}"), 20.0, true));
    }
    w.update(at("auxiliary-1", 20.0, true));
    w.update(at("auxiliary-3", 20.0, true));
    assert!(!w.layers_at_horizon(), "auxiliary-2 is not seen");
    w.update(at("auxiliary-2", 20.0, true));
    assert!(w.layers_at_horizon());
    // "done" before the horizon is no end.
    let mut x = LiveView::default();
    x.update(at("physical", 4.0, true));
    x.update(at("auxiliary", 20.0, true));
    assert!(!x.layers_at_horizon());
}

/// A made-up "done" at the horizon, then the running nodes' own statuses: the view
/// no longer believes it, and counts the contradiction.
#[test]
fn a_made_up_done_is_contradicted_by_the_next_genuine_status() {
    let mut v = LiveView::default();
    v.update(at("physical", 4.0, false));
    v.update(at("auxiliary", 4.0, false));
    v.update(at("physical", 20.0, true));
    v.update(at("auxiliary", 20.0, true));
    assert!(v.layers_at_horizon() && v.done_since.is_some());
    v.update(at("physical", 4.25, false));
    assert!(!v.layers_at_horizon());
    assert!(v.done_since.is_none());
    assert!(!v.done_for(Duration::ZERO));
    assert_eq!(v.contradictions, 1);
    assert!(v.render().iter().any(|l| l.contains("not authenticated")));
    // Non-finite or negative times are ignored, not shown.
    v.update(at("auxiliary", f64::NAN, true));
    v.update(at("auxiliary", -1.0, true));
    assert_eq!(v.ignored, 2);
}

/// Each layer's row counts its own messages, as the summary's `network.<layer>`: the
/// delivered, rejected and latencies of the physical row are those measured at the
/// auxiliary node (and the other way round); before, each row showed what its own
/// node received, so the numbers looked swapped.
#[test]
fn rows_count_what_each_layer_sent() {
    let mut v = LiveView::default();
    v.update(Status {
        delivered: 1442,
        rejected: 145,
        p50_us: 181.0,
        events: 555,
        ..at("physical", 20.0, true)
    });
    v.update(Status {
        delivered: 556,
        rejected: 0,
        p50_us: 89.0,
        events: 1451,
        ..at("auxiliary", 20.0, true)
    });
    let lines = v.render();
    let row = |name: &str| cells_of(&lines, name);
    assert_eq!(lines[0].split_whitespace().next(), Some("node"));
    assert!(lines[0].contains("(sent by)"), "{lines:?}");
    let (p, a) = (row("physical"), row("auxiliary"));
    // name, t, events, msg/s, delivered, rejected, p50
    assert_eq!(
        (p[2].as_str(), p[4].as_str(), p[5].as_str(), p[6].as_str()),
        ("555", "556", "0", "89")
    );
    assert_eq!(
        (a[2].as_str(), a[4].as_str(), a[5].as_str(), a[6].as_str()),
        ("1451", "1442", "145", "181")
    );
    let log = v.log_line(3.0);
    assert!(
        log.contains("physical t 20 done events 555 delivered 556 rejected 0"),
        "{log}"
    );
    assert!(!log.contains('\n'));
}

/// With one node per agent each layer's row counts its own samples where they
/// arrived, at the other layer's agents, as `summary.json`'s `network.<layer>` does:
/// a 3-agent ring whose auxiliary agents sent 1942 samples (each reaching the 3
/// physical agents) and whose physical agents sent 1198. Before, each row added its
/// own layer's link messages (321 per agent here), so that the auxiliary row showed
/// 5826 + 963 = 6789, the same as what the physical agents received.
#[test]
fn agent_rows_count_each_layer_s_samples_at_the_other_layer() {
    use crate::record::LinkCounts;
    let mut v = LiveView::for_agents(3);
    let agent = |name: &str, delivered, rejected, links: (u64, u64)| Status {
        delivered,
        rejected,
        p50_us: 100.0,
        links: Some(LinkCounts {
            delivered: links.0,
            rejected: links.1,
        }),
        ..at(name, 20.0, true)
    };
    for i in 1..=3 {
        // Physical agent i: the 1942 auxiliary samples (2 of them rejected at
        // agent 1), its 321 physical link messages (1 rejected).
        let r = if i == 1 { 2 } else { 0 };
        v.update(agent(
            &format!("physical-{i}"),
            1942 - r + 321,
            r + 1,
            (321, 1),
        ));
        // Auxiliary agent i: the 1198 physical samples, its 321 auxiliary links.
        v.update(agent(&format!("auxiliary-{i}"), 1198 + 321, 0, (321, 0)));
    }
    let rows = v.rows();
    let names: Vec<&str> = rows.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, ["auxiliary (3)", "physical (3)"], "no mark");
    let row = |name: &str| rows.iter().find(|r| r.name == name).unwrap().s.clone();
    let (p, a) = (row("physical (3)"), row("auxiliary (3)"));
    assert_eq!((p.delivered, p.rejected), (3 * 1198, 0));
    assert_eq!((a.delivered, a.rejected), (3 * 1942 - 2, 2));
    assert!(v.notes().is_empty(), "{:?}", v.notes());
    // Statuses that do not tell links apart (an older build): marked, with the note.
    let mut old = LiveView::for_agents(1);
    old.update(at("physical-1", 20.0, true));
    old.update(at("auxiliary-1", 20.0, true));
    let lines = old.render();
    assert!(
        lines.iter().any(|l| l.starts_with("physical (1)*")),
        "{lines:?}"
    );
    assert!(
        lines.iter().any(|l| l.starts_with("(* agent nodes")),
        "{lines:?}"
    );
}

/// The attacker measures no latency: its cells are `-`, not `0`; the view's numbers
/// are written as every command writes them (`|x0-xavg| 1.23457`, not `1.2346`).
#[test]
fn the_view_writes_numbers_as_the_commands_do_and_no_latency_for_the_attacker() {
    let mut v = LiveView::default();
    v.update(Status {
        tampered: 4001,
        ..at("attacker", 20.0, true)
    });
    v.update(Status {
        p50_us: 89.4,
        p99_us: 12_345.0,
        ..at("auxiliary", 19.765, false)
    });
    v.update(Status {
        consensus_error: Some(1.234_567),
        ..at("physical", 20.0, true)
    });
    let lines = v.render();
    let cells = |name: &str| cells_of(&lines, name);
    let (att, phys) = (cells("attacker"), cells("physical"));
    assert_eq!(
        (att[2].as_str(), att[6].as_str(), att[7].as_str()),
        ("(4001)", "-", "-")
    );
    assert_eq!(
        (phys[1].as_str(), phys[6].as_str(), phys[7].as_str()),
        ("20", "89", "1.2345×10⁴")
    );
    assert_eq!(phys[8], "1.23457");
    assert_eq!(cells("auxiliary")[1], "19.765");
    let log = v.log_line(1.0);
    assert!(log.contains("|x0-xavg| 1.23457"), "{log}");
    assert!(log.contains("auxiliary t 19.765 events"), "{log}");
}

#[test]
fn control_characters_never_reach_the_terminal() {
    assert_eq!(printable("phys\x1b[2Jical\u{9b}\n"), "phys?[2Jical??");
    assert_eq!(num(1e300), "10³⁰⁰");
    assert_eq!(num(f64::INFINITY), "inf");
    assert_eq!(whole(f64::NAN), "NaN");
    assert_eq!(num(1.234_567), "1.23457");
}

/// 300,000 made-up names grew `net`'s view from 16 to 196 MB; a name with escape
/// codes reached the terminal raw. Both are ignored and counted now.
#[test]
fn made_up_node_names_are_ignored_and_counted() {
    let mut v = LiveView::for_agents(3);
    for n in [
        "physical",
        "auxiliary",
        "attacker",
        "physical-1",
        "auxiliary-3",
    ] {
        v.update(status(n));
    }
    for n in [
        "physical-4",
        "physical-0",
        "physical-01",
        "\x1b[2Jphysical",
        "physical-1\x1b[31m",
        "router",
        "",
    ] {
        v.update(status(n));
    }
    assert_eq!(v.nodes.len(), 5);
    assert_eq!(v.ignored, 7);
    for i in 0..300_000 {
        v.update(status(&format!("physical-{i}")));
    }
    assert_eq!(
        v.nodes.len(),
        2 * 3 + 3 - 2,
        "within the limit of {}",
        v.limit()
    );
    assert!(v.nodes.len() <= v.limit());
    assert!(v
        .render()
        .last()
        .unwrap()
        .contains("status messages ignored"));
    // Without a known size: valid names up to MAX_NODES.
    let mut w = LiveView::default();
    for i in 1..=(MAX_NODES + 10) {
        w.update(status(&format!("auxiliary-{i}")));
    }
    assert_eq!(w.nodes.len(), MAX_NODES);
    assert_eq!(w.ignored, 10);
}

/// `msg/s` was a node's own sends plus what was delivered to it, so that in a
/// two-layer run both rows showed the same number (117 and 117). It is the layer's own
/// messages sent per second over the last status interval; the attacker's row has no
/// `delivered` or `rejected` of its own (`-`).
#[test]
fn msg_per_second_is_what_the_layer_sent_itself() {
    let t0 = Instant::now();
    let later = t0 + Duration::from_secs(2);
    let mut v = LiveView::default();
    let node = |name: &str, sent, delivered, events| Status {
        sent,
        delivered,
        events,
        ..at(name, 1.0, false)
    };
    v.update_at(node("physical", 10, 20, 9), t0);
    v.update_at(node("auxiliary", 20, 10, 19), t0);
    v.update_at(node("attacker", 100, 0, 0), t0);
    // In 2 s the physical node sent 40 and received 200; the auxiliary one the other
    // way round; the attacker relayed 300.
    v.update_at(node("physical", 50, 220, 49), later);
    v.update_at(node("auxiliary", 220, 50, 219), later);
    v.update_at(
        Status {
            tampered: 7,
            ..node("attacker", 400, 0, 0)
        },
        later,
    );
    let lines = v.render();
    let cells = |name: &str| cells_of(&lines, name);
    assert_eq!(cells("physical")[3], "20", "{lines:?}");
    assert_eq!(cells("auxiliary")[3], "100", "{lines:?}");
    let att = cells("attacker");
    assert_eq!(
        (att[3].as_str(), att[4].as_str(), att[5].as_str()),
        ("150", "-", "-"),
        "{lines:?}"
    );
    // Agent nodes: their `sent` holds their link messages too; a layer's row counts
    // its samples, one per event, summed over its agents.
    let mut w = LiveView::for_agents(2);
    for i in 1..=2 {
        w.update_at(node(&format!("physical-{i}"), 100, 0, 10), t0);
        w.update_at(node(&format!("physical-{i}"), 500, 0, 30), later);
    }
    assert_eq!(
        w.rows().iter().map(|r| r.rate).collect::<Vec<_>>(),
        [20.0],
        "(20 + 20) events in 2 s"
    );
}
