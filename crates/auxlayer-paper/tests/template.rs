//! `report.html`'s template: every slot filled renders, and a slot left out is an error
//! (strict undefined), at the top level and inside every section.
#![recursion_limit = "256"]
use auxlayer_paper::report::{environment, render, TEMPLATE};
use serde_json::{json, Value};
use std::collections::BTreeSet;

/// A run of the experiment with every field the template reads.
fn experiment_run(id: &str) -> Value {
    let figure = |name: &str| json!({"title": format!("{id} {name}"), "svg": format!("<svg id=\"{id}-{name}\"></svg>")});
    json!({
        "id": id, "beta": "1", "attack_target": "0.5",
        "plane": figure("plane"), "angles": figure("angles"),
        "t_final": "60", "leader_minus_avg": "+0.0100", "last_tenth": "0.0200",
        "scenario": id, "robot_table": "<table id=\"robots\"></table>",
        "layer_table": "<table id=\"layers\"></table>"
    })
}

/// Every slot of the page. `outside` chooses the branch of Theorem 1's item.
fn slots(outside: &str) -> Value {
    let svg = |stem: &str| format!("<svg id=\"{stem}\"></svg>");
    json!({
        "seconds": "1.00", "runs": "100", "euler_runs": "14", "sim_seconds": "0.50",
        "threads": "2", "origin": "the built-in copy",
        "claims_table": "<table id=\"claims-table\"></table>",
        "svg": {
            "fig1-no-auxiliary-layer": svg("fig1"), "fig3-error": svg("fig3"),
            "fig4-table1": svg("fig4"), "fig5-tradeoff": svg("fig5"),
            "fig6-static-trigger": svg("fig6"), "fig7-integrators": svg("fig7")
        },
        "fig2": [
            {"name": "beta1", "number": "2.1", "beta": "1", "svg": svg("fig2-beta1")},
            {"name": "beta2.5", "number": "2.2", "beta": "2.5", "svg": svg("fig2-beta2.5")},
            {"name": "beta5", "number": "2.3", "beta": "5", "svg": svg("fig2-beta5")}
        ],
        "dt": "10⁻⁵",
        "sweep_points": "61", "sweep_limit": "5.00", "static_kappa": "0.5",
        "table1": "<table id=\"t1\"></table>", "sweep_rows": "61",
        "sweep_table": "<table id=\"sweep\"></table>",
        "static_table": "<table id=\"static-t\"></table>",
        "integrators_table": "<table id=\"integrators-t\"></table>",
        "design_check": "check text", "parameters_table": "<table id=\"parameters-t\"></table>",
        "calibration": {
            "command": "auxlayer calibrate", "evaluations": "1600", "seconds": "100",
            "lmin_qx": "0.30902", "samples": "400", "starts": "2", "loss_text": "Loss: 1e-4",
            "table": "<table id=\"cal\"></table>", "max_rel": "0.65", "max_diff": "1.0e-5",
            "within_one_step": true,
            "omega": "106.7", "scenario_omega": "103.8", "omega_differs": outside.is_empty()
        },
        "shared": {"command": "auxlayer calibrate --mode shared", "loss": "1e0", "max_rel": "60",
                   "table": "<table id=\"shared\"></table>"},
        "x_init": "[1.0000]", "z_init": "[0.0000]", "eta0": "1.0000", "nu0": "2.0000",
        "stated_lmin_qx": "0.48967", "stated_lmin_qz": "0.30900", "lmin_qx": "0.30902",
        "theorem1": {"max_attack": "23.68", "at_consensus": "27.58", "needed_eps": "5000",
                     "eps": "186.39439", "covered": "2.37", "table": "<table id=\"th1\"></table>",
                     "outside": outside, "g1": "100"},
        "steady": {"beta1_mean": "-1.0", "rows": "beta = 1: ..."},
        "experiment": {
            "radii": "0.3, 0.4, 0.5", "leader": "5.78319", "t_end": "60",
            "runs": [experiment_run("paper-robots-no-attack")],
            "radius_error": "1.0e-9", "max_speed": "0.8", "wheel_base_mm": "105",
            "wheel_base": "0.105", "max_turn_rate": "15.24", "turn_limits": "2.667",
            "pinned": "1", "initial": "[0.0000]",
            "wrapped": {"target": "0.5", "below": "5.2832", "finals": "[1.0]", "gaps": "0.1 to 0.2",
                        "leader_minus_avg": "0.100", "wrapped_target_5": "6.78319",
                        "id": "paper-robots-attack-wrapped-target", "wrapped_target": "6.783",
                        "wrapped_gaps": "0.1 to 0.2", "wrapped_finals": "[6.0]"},
            "saturation": {"beta": "10", "saturated": "10 to 20", "attacked_beta": "1",
                           "attacked_saturated": "0 to 0", "worst": "5", "attacked_worst": "1",
                           "min_interval": "0.00100", "events": "5000", "t_end": "60",
                           "attacked_min_interval": "0.01000", "leader_minus_avg": "0.010",
                           "attacked_leader_minus_avg": "0.100"}
        },
        "against": {
            "cases": [
                {"name": "paper-attack", "path": "scenarios/compare/paper-attack.toml",
                 "file": "paper-attack.toml", "agents": 5,
                 "role": "paper", "condition": "r = 1", "holds": false, "beta": "1",
                 "remark": "Why W-MSR ends nearer the leader here"},
                {"name": "ring10", "path": "scenarios/compare/ring10.toml",
                 "file": "ring10.toml", "agents": 10,
                 "role": "holds", "condition": "r = 3", "holds": true, "beta": "1", "remark": ""}
            ],
            "band": "0.05", "figure": "<svg id=\"fig8\"></svg>",
            "continuous": "continuous", "continuous_protocols": "auxiliary, none, w-msr",
            "coupled": "ring10",
            "table": "<table id=\"against-t\"></table>"
        },
        "files_table": "<table id=\"files-t\"></table>",
        "scenarios_dir": "out/paper/scenarios",
        "fig5_key": "Top: the physical layer's events (solid, circles)"
    })
}

fn render_json(v: &Value) -> Result<String, auxlayer_paper::Error> {
    render(&minijinja::Value::from_serialize(v))
}

/// The paths of every leaf of `v` (objects' keys, and the first element of each array).
fn leaves(v: &Value, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                prefix.push(k.clone());
                out.push(prefix.clone());
                leaves(x, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            if let Some(x) = a.first() {
                prefix.push("0".into());
                leaves(x, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

/// `v` without the field at `path`.
fn without(v: &Value, path: &[String]) -> Value {
    let mut v = v.clone();
    let mut at = &mut v;
    for k in &path[..path.len() - 1] {
        at = match at {
            Value::Array(a) => &mut a[k.parse::<usize>().unwrap()],
            other => &mut other[k.as_str()],
        };
    }
    at.as_object_mut()
        .expect("a field of an object")
        .remove(&path[path.len() - 1]);
    v
}

#[test]
fn the_fixture_fills_exactly_the_template_s_slots() {
    let env = environment().unwrap();
    let declared: BTreeSet<String> = env
        .get_template("report.html")
        .unwrap()
        .undeclared_variables(false)
        .into_iter()
        .collect();
    let filled: BTreeSet<String> = slots("").as_object().unwrap().keys().cloned().collect();
    assert_eq!(declared, filled);
}

#[test]
fn every_slot_filled_renders_every_section_with_its_values() {
    for outside in ["beta = 1 (1.3143)", ""] {
        let page = render_json(&slots(outside)).unwrap();
        for id in [
            "claims",
            "figures",
            "table1",
            "tradeoff",
            "static",
            "integrators",
            "design",
            "parameters",
            "calibration",
            "differences",
            "experiment",
            "against-wmsr",
            "files",
        ] {
            assert!(
                page.contains(&format!("<h2 id=\"{id}\">")),
                "section {id} missing"
            );
        }
        // A slot given as plain text is escaped (the library marks the HTML it makes
        // as safe), so the fixture's markup shows up escaped, each in its place.
        for id in [
            "fig1",
            "fig2-beta2.5",
            "fig8",
            "claims-table",
            "against-t",
            "files-t",
        ] {
            assert!(
                page.contains(&format!("id=&quot;{id}&quot;")),
                "{id} missing"
            );
        }
        assert!(!page.contains("<svg"));
        assert!(page.contains("paper-robots-no-attack-plane"));
        assert!(page.ends_with("</html>\n"));
        assert_eq!(page.contains("at beta = 1 (1.3143)"), !outside.is_empty());
    }
}

#[test]
fn a_missing_slot_is_an_error_at_every_level() {
    let variants = [slots("beta = 1 (1.3143)"), slots("")];
    let mut paths = Vec::new();
    leaves(&variants[0], &mut Vec::new(), &mut paths);
    assert!(paths.len() > 100, "{} slots", paths.len());
    for path in &paths {
        // A slot read only on one side of an `if` is missed only on that side.
        let failed = variants.iter().any(|v| {
            render_json(&without(v, path)).is_err_and(|e| {
                let chain = format!("{e} {:?}", std::error::Error::source(&e));
                chain.contains("undefined")
            })
        });
        assert!(failed, "the page renders without {}", path.join("."));
    }
}

#[test]
fn the_template_holds_the_prose() {
    // The page's sentences are in the template, not in the code that fills it.
    for sentence in [
        "The claims, checked: the paper's and this report's own",
        "Where this differs from the paper",
        "What differs from the paper's experiment",
        "Against W-MSR",
        "strongly <code>(2f + 1)</code>-robust",
    ] {
        assert!(TEMPLATE.contains(sentence), "{sentence}");
    }
}

/// The commands a page gives, as `(command, first argument)`: each `<code>auxlayer ...`
/// with a path after it.
fn commands(page: &str) -> Vec<(String, String)> {
    page.split("<code>auxlayer ")
        .skip(1)
        .filter_map(|rest| {
            let code = rest.split("</code>").next()?;
            let mut words = code.split_whitespace();
            let cmd = words.next()?.to_string();
            let arg = words.next()?.to_string();
            Some((cmd, arg))
        })
        .collect()
}

#[test]
fn every_rerun_command_names_a_file_of_the_output_folder() {
    // The fixture's slots are escaped by the template (the library's are marked safe).
    let page = render_json(&slots("")).unwrap().replace("&#x2f;", "/");
    let cmds: Vec<(String, String)> = commands(&page)
        .into_iter()
        .filter(|(c, a)| (c == "run" || c == "compare") && a.ends_with(".toml"))
        .collect();
    // Figures 1, 2 (three), 5, 6, 8 (two scenarios), the robot run and the wrapped target.
    assert!(cmds.len() >= 9, "{cmds:?}");
    for (cmd, arg) in &cmds {
        assert!(
            arg.starts_with("out/paper/scenarios/"),
            "auxlayer {cmd} {arg}: not in the output folder's scenarios/"
        );
    }
    // Figure 8's scenarios by the name they are copied under.
    for file in ["paper-attack.toml", "ring10.toml"] {
        let path = format!("out/paper/scenarios/{file}");
        assert!(
            cmds.iter().any(|(c, a)| c == "compare" && *a == path),
            "no auxlayer compare {path}"
        );
    }
}

#[test]
fn a_calibration_record_with_another_omega_is_named_beside_the_scenarios_one() {
    // The fixture's second variant has a record whose Omega differs.
    let differs = render_json(&slots("")).unwrap();
    assert!(differs.contains("Omega differs."));
    assert!(differs.contains("<code>Omega = 106.7</code>"));
    assert!(differs.contains("computed with the scenarios' <code>Omega = 103.8</code>"));
    let same = render_json(&slots("beta = 1 (1.3143)")).unwrap();
    assert!(!same.contains("Omega differs."));
    assert!(same.contains("the one every figure and table of this page was computed with"));
}

#[test]
fn continuous_link_counts_are_explained_below_the_table() {
    let page = render_json(&slots("")).unwrap();
    let table = page.find("id=&quot;against-t&quot;").unwrap();
    let note = page
        .find("&quot;continuous&quot; under <code>link_messages</code> (auxiliary, none, w-msr)")
        .or_else(|| {
            page.find("\"continuous\" under <code>link_messages</code> (auxiliary, none, w-msr)")
        })
        .expect("the note on continuous link counts");
    assert!(note > table, "the note comes after the table");
    // ... and the one on continuous events, for the scenarios of a continuous coupling.
    assert!(
        page.contains("under <code>events</code> marks the auxiliary layer on ring10:"),
        "the note on continuous events"
    );
}

#[test]
fn the_remark_on_w_msr_is_shown_after_the_table_only_where_there_is_one() {
    let page = render_json(&slots("")).unwrap();
    let table = page.find("id=&quot;against-t&quot;").unwrap();
    let remark = page
        .find("<p id=\"wmsr-nearer-paper-attack\">Why W-MSR ends nearer the leader here</p>")
        .expect("the remark of the paper's graph");
    assert!(remark > table, "the remark comes after the table");
    assert!(
        !page.contains("wmsr-nearer-ring10"),
        "an empty remark is no paragraph"
    );
}
