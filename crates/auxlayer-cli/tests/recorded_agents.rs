//! Recording some of the agents (`[output] agents`): every figure draws the recorded
//! agents under their own numbers, the robots' outputs hold the recorded robots, and the
//! summary's and `compare`'s numbers are those of every agent, whichever are recorded.

use auxlayer::metrics::summarize;
use auxlayer::{simulate, Run, Scenario};
use auxlayer_paper::figures::run_figures;
use auxlayer_paper::robots::{robot_figures, write_robot_outputs};
use auxlayer_plot::Figure;
use std::path::Path;

fn scenario(name: &str, overrides: &[&str]) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.toml"));
    let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::from_path(&path, &ov).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The labels and values of the series of panel `k` of the figure `stem`.
fn series(figs: &[(&str, Figure)], stem: &str, k: usize) -> Vec<(String, Vec<f64>)> {
    let fig = &figs.iter().find(|(n, _)| *n == stem).expect(stem).1;
    fig.panels[k]
        .series
        .iter()
        .map(|s| (s.label.clone().unwrap_or_default(), s.y.clone()))
        .collect()
}

/// The series named `label` of a panel.
fn named<'a>(s: &'a [(String, Vec<f64>)], label: &str) -> &'a [f64] {
    &s.iter()
        .find(|(l, _)| l == label)
        .unwrap_or_else(|| panic!("no series {label} in {:?}", labels(s)))
        .1
}

fn labels(s: &[(String, Vec<f64>)]) -> Vec<&str> {
    s.iter().map(|(l, _)| l.as_str()).collect()
}

/// The run of `name` recording every agent and the one recording `agents` (1-based).
fn both(name: &str, overrides: &[&str], agents: &str) -> (Scenario, Run, Scenario, Run) {
    let all = scenario(name, overrides);
    let set = format!("output.agents={agents}");
    let mut ov = overrides.to_vec();
    ov.push(&set);
    let some = scenario(name, &ov);
    let (ra, rs) = (simulate(&all), simulate(&some));
    assert_eq!(
        ra.trajectory.t, rs.trajectory.t,
        "{name}: the same record times"
    );
    (all, ra, some, rs)
}

fn figures_draw_the_recorded_agents(name: &str, overrides: &[&str], agents: &[usize]) {
    let list = format!(
        "[{}]",
        agents
            .iter()
            .map(|a| a.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let (sa, ra, ss, rs) = both(name, overrides, &list);
    let fa = run_figures(&sa, &ra, &summarize(&sa, &ra));
    let fs = run_figures(&ss, &rs, &summarize(&ss, &rs));
    let stems = |f: &[(&str, Figure)]| f.iter().map(|(n, _)| n.to_string()).collect::<Vec<_>>();
    assert_eq!(stems(&fs), stems(&fa), "{name}: the same figures");
    for (k, layer) in ["x", "z"].into_iter().enumerate() {
        let (all, some) = (series(&fa, "states", k), series(&fs, "states", k));
        let want: Vec<String> = agents.iter().map(|i| format!("{layer}{i}")).collect();
        let got: Vec<&str> = labels(&some)
            .into_iter()
            .filter(|l| l.starts_with(layer) && l[1..].parse::<usize>().is_ok())
            .collect();
        assert_eq!(got, want, "{name}: the {layer} series");
        // Each series is its agent's own state.
        for w in &want {
            assert_eq!(named(&some, w), named(&all, w), "{name}: {w}");
        }
    }
    // x_avg is every agent's mean, and the legend says so.
    let (all, some) = (series(&fa, "states", 0), series(&fs, "states", 0));
    let avg = format!("x_avg (mean of all {} agents)", sa.agents());
    assert_eq!(named(&some, &avg), named(&all, "x_avg"), "{name}: x_avg");
}

#[test]
fn the_states_figure_draws_the_recorded_agents_under_their_numbers() {
    figures_draw_the_recorded_agents("paper-simulation", &["t_end=2.0"], &[2, 4]);
    // Byzantine agents (compromised) and no events.
    figures_draw_the_recorded_agents("compare/ring10-byzantine", &["t_end=2.0"], &[2, 7]);
    figures_draw_the_recorded_agents("bench/ring10-distributed", &["t_end=1.0"], &[1, 3, 10]);
}

#[test]
fn the_summary_and_compare_take_every_agent_whichever_are_recorded() {
    let (sa, ra, ss, rs) = both("paper-simulation", &["t_end=4.0"], "[1, 2]");
    let (a, s) = (summarize(&sa, &ra), summarize(&ss, &rs));
    let tail = a.final_state.max_abs_error_last_tenth.expect("reached");
    assert_eq!(s.final_state.max_abs_error_last_tenth, Some(tail));
    assert_eq!(
        auxlayer::metrics::tracking_error(&ss, &rs),
        auxlayer::metrics::tracking_error(&sa, &ra)
    );
    let band = auxlayer::compare::DEFAULT_BAND;
    let kinds = ["auxiliary".to_string(), "w-msr".to_string()];
    let ca = auxlayer::compare::compare(&sa, &kinds, band).unwrap();
    let cs = auxlayer::compare::compare(&ss, &kinds, band).unwrap();
    for (a, s) in ca.iter().zip(&cs) {
        assert_eq!(a.final_error, s.final_error, "{}", a.protocol);
        assert_eq!(
            a.mean_error_last_tenth, s.mean_error_last_tenth,
            "{}",
            a.protocol
        );
        assert_eq!(a.settle_time, s.settle_time, "{}", a.protocol);
        assert_eq!(a.error, s.error, "{}", a.protocol);
    }
    // The auxiliary row's error at the end is its final error, as the others'.
    let aux = &cs[0];
    assert_eq!(aux.error.last().copied(), Some(aux.final_error));
}

#[test]
fn the_robots_outputs_hold_the_recorded_robots() {
    let (sa, ra, ss, rs) = both("paper-robots-attack", &["t_end=2.0"], "[2, 3]");
    let dir = tempfile::tempdir().unwrap();
    let (da, ds) = (dir.path().join("all"), dir.path().join("some"));
    write_robot_outputs(&sa, &ra, &da).unwrap();
    let files = write_robot_outputs(&ss, &rs, &ds).unwrap();
    assert_eq!(files.len(), 6, "{files:?}");
    let read = |d: &Path| {
        let mut r = csv::Reader::from_path(d.join("robots.csv")).unwrap();
        let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
        let rows: Vec<Vec<String>> = r
            .records()
            .map(|x| x.unwrap().iter().map(String::from).collect())
            .collect();
        (h, rows)
    };
    let (ha, rows_a) = read(&da);
    let (hs, rows_s) = read(&ds);
    let want: Vec<String> = std::iter::once("t".to_string())
        .chain([2, 3].iter().flat_map(|i| {
            ["px", "py", "heading", "x"]
                .iter()
                .map(move |c| format!("{c}{i}"))
        }))
        .collect();
    assert_eq!(hs, want);
    // The recorded robots' columns are those of the run recording every robot.
    for (ra, rs) in rows_a.iter().zip(&rows_s) {
        for (k, name) in hs.iter().enumerate() {
            let j = ha.iter().position(|h| h == name).unwrap();
            assert_eq!(rs[k], ra[j], "{name}");
        }
    }
    let (plane, angles) = robot_figures(&ss, &rs).unwrap().unwrap();
    let r = &ss.robots.as_ref().unwrap().radii;
    assert_eq!(plane.circles, vec![r[1], r[2]]);
    assert!(
        plane.labels[0].starts_with("robot 2 ("),
        "{:?}",
        plane.labels
    );
    assert!(
        plane.labels[1].starts_with("robot 3 ("),
        "{:?}",
        plane.labels
    );
    let shown: Vec<&str> = angles.panels[0]
        .series
        .iter()
        .filter_map(|s| s.label.as_deref())
        .collect();
    assert_eq!(
        shown, plane.labels,
        "the angles figure names the same robots"
    );
    // Each robot keeps its look (colour and dash) in the plane view and the angles
    // figure whichever robots are recorded, as in the run recording all of them.
    let (plane_all, angles_all) = robot_figures(&sa, &ra).unwrap().unwrap();
    let looks = auxlayer_plot::plane_layout(&plane).unwrap().looks;
    let looks_all = auxlayer_plot::plane_layout(&plane_all).unwrap().looks;
    assert_eq!(looks, looks_all[1..3], "robots 2 and 3");
    let drawn = |f: &Figure| -> Vec<(Option<usize>, auxlayer_plot::Style)> {
        f.panels[0]
            .series
            .iter()
            .map(|s| (s.color, s.style))
            .collect()
    };
    assert_eq!(drawn(&angles)[..2], drawn(&angles_all)[1..3]);
    // The states figure of a robot run draws them too.
    let figs = run_figures(&ss, &rs, &summarize(&ss, &rs));
    let x = series(&figs, "states", 0);
    assert_eq!(&labels(&x)[..2], &["x2", "x3"]);
    // The summary's radius errors are every robot's, whichever are recorded.
    assert_eq!(
        summarize(&ss, &rs).robots.unwrap().max_radius_error,
        summarize(&sa, &ra).robots.unwrap().max_radius_error
    );
}

/// `auxlayer run` with some agents recorded prints the summary and draws every plot.
#[test]
fn run_draws_its_plots_with_some_agents_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for (file, agents) in [
        ("scenarios/paper-simulation.toml", "[1, 2]"),
        ("scenarios/paper-robots-attack.toml", "[2, 3]"),
    ] {
        let out = dir
            .path()
            .join(agents.len().to_string() + file.len().to_string().as_str());
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_auxlayer"))
            .current_dir(&root)
            .args(["run", file, "--set", "t_end=2.0", "--set"])
            .arg(format!("output.agents={agents}"))
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{file}: {err}");
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(stdout.contains("over the last tenth"), "{file}: {stdout}");
        for f in ["states.png", "events.png", "trajectory.csv", "summary.json"] {
            assert!(out.join(f).is_file(), "{file}: no {f}");
        }
        if file.contains("robots") {
            for f in ["plane.png", "angles.png", "robots.gif", "robots.csv"] {
                assert!(out.join(f).is_file(), "{file}: no {f}");
            }
        }
    }
}
