//! The outputs of a robot scenario: plane view, angles with events, animation and poses.

use auxlayer::{simulate, Scenario};
use auxlayer_paper::robots::{robot_figures_svg, write_robot_outputs, ANIMATION_FRAMES};
use std::path::{Path, PathBuf};

fn scenario(name: &str, overrides: &[&str]) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.toml"));
    let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::from_path(&path, &ov).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn starts_with(path: &Path, magic: &[u8]) -> bool {
    std::fs::read(path)
        .map(|b| b.starts_with(magic))
        .unwrap_or(false)
}

#[test]
fn a_robot_run_writes_every_file() {
    let sc = scenario("paper-robots-attack", &["t_end=8.0"]);
    let run = simulate(&sc);
    assert!(run.termination.completed());
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("robots-out");
    let files = write_robot_outputs(&sc, &run, &out).unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for want in [
        "plane.png",
        "plane.svg",
        "angles.png",
        "angles.svg",
        "robots.gif",
        "robots.csv",
    ] {
        assert!(
            names.iter().any(|n| n == want),
            "{want} missing from {names:?}"
        );
        let f: PathBuf = out.join(want);
        assert!(f.is_file(), "{} was not written", f.display());
        assert!(
            std::fs::metadata(&f).unwrap().len() > 100,
            "{want} is nearly empty"
        );
    }
    assert_eq!(files.len(), 6, "{names:?}");
    assert!(starts_with(&out.join("plane.png"), b"\x89PNG"));
    assert!(starts_with(&out.join("angles.png"), b"\x89PNG"));
    assert!(starts_with(&out.join("robots.gif"), b"GIF89a"));
    for svg in ["plane.svg", "angles.svg"] {
        let text = std::fs::read_to_string(out.join(svg)).unwrap();
        assert!(
            text.contains("<svg") && text.trim_end().ends_with("</svg>"),
            "{svg}"
        );
    }

    // robots.csv: one row per recorded row, positions on the circles, headings wrapped.
    let text = std::fs::read_to_string(out.join("robots.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,px1,py1,heading1,x1,px2,py2,heading2,x2,px3,py3,heading3,x3"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), run.trajectory.t.len());
    let radii = &sc.robots.as_ref().unwrap().radii;
    let tau = std::f64::consts::TAU;
    for row in &rows {
        for (i, r) in radii.iter().enumerate() {
            let (px, py, heading, x) = (
                row[1 + 4 * i],
                row[2 + 4 * i],
                row[3 + 4 * i],
                row[4 + 4 * i],
            );
            assert!((px.hypot(py) - r).abs() < 1e-6, "off the circle: {row:?}");
            assert!(
                (0.0..tau).contains(&heading),
                "heading {heading} not in [0, 2 pi)"
            );
            let expected = (x + std::f64::consts::FRAC_PI_2).rem_euclid(tau);
            let gap = (heading - expected).abs();
            assert!(
                gap.min(tau - gap) < 1e-9,
                "heading {heading} is not x + pi/2 for x = {x}"
            );
        }
    }
    // The angular position is written unwrapped, as the dynamics use it.
    let first = &rows[0];
    assert_eq!((first[4], first[8], first[12]), (0.3, 2.0, 4.0));

    // The animation has about ANIMATION_FRAMES frames (one graphic control block each).
    let gif = std::fs::read(out.join("robots.gif")).unwrap();
    let frames = gif.windows(3).filter(|w| w == b"\x21\xf9\x04").count();
    assert!(
        (ANIMATION_FRAMES * 2 / 3..=ANIMATION_FRAMES).contains(&frames),
        "{frames} frames"
    );
}

#[test]
fn the_report_gets_the_experiment_figures_inline() {
    let sc = scenario("paper-robots-no-attack", &["t_end=5.0"]);
    let run = simulate(&sc);
    let figs = robot_figures_svg(&sc, &run).unwrap();
    assert_eq!(figs.len(), 2);
    for (title, svg) in &figs {
        assert!(!title.is_empty());
        assert!(
            svg.contains("<svg") && svg.trim_end().ends_with("</svg>"),
            "{title}"
        );
    }
}

#[test]
fn scenarios_without_robots_write_nothing() {
    let sc = scenario("paper-simulation", &["t_end=0.5"]);
    let run = simulate(&sc);
    let dir = tempfile::tempdir().unwrap();
    assert!(write_robot_outputs(&sc, &run, dir.path())
        .unwrap()
        .is_empty());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    assert!(robot_figures_svg(&sc, &run).unwrap().is_empty());
}

#[test]
fn robot_figures_keep_legends_and_labels_off_the_data_and_state_angles_in_rad() {
    use auxlayer_paper::robots::robot_figures;
    let sc = scenario("paper-robots-saturation", &[]);
    let run = simulate(&sc);
    let (plane, angles) = robot_figures(&sc, &run).unwrap().unwrap();
    // The plane view: the legend hides no path (robot 3's overshoot included).
    let lay = auxlayer_plot::plane_layout(&plane).unwrap();
    let legend = lay.legend.expect("a legend");
    let hidden: f64 = lay.data.iter().map(|d| legend.covered(d)).sum();
    assert_eq!(hidden, 0.0, "the legend hides {hidden:.0} px of paths");
    // The angles: no text inside a plot area over a stem, a tip or a curve.
    let lay = auxlayer_plot::layout(&angles).unwrap();
    for (k, p) in lay.panels.iter().enumerate() {
        let plot = p.plot.unwrap();
        for t in lay.texts.iter().filter(|t| t.area.overlaps(&plot)) {
            let hit: f64 = p.data.iter().map(|d| t.area.covered(d)).sum();
            assert_eq!(hit, 0.0, "panel {k}: {:?} over the data", t.text);
        }
        if let Some(l) = p.legend {
            assert!(!l.overlaps(&plot), "panel {k}: legend over the plot");
        }
    }
    assert!(
        angles.panels[1..].iter().any(|p| p
            .ref_lines
            .iter()
            .any(|r| r.label.starts_with(auxlayer_paper::figures::BOUND_NAME))),
        "no Theorem 2 bound drawn"
    );
    // The run's states figure: angles in rad, the leader's value rounded.
    let s = auxlayer::metrics::summarize(&sc, &run);
    let figs = auxlayer_paper::figures::run_figures(&sc, &run, &s);
    let states = &figs.iter().find(|(n, _)| *n == "states").unwrap().1;
    for p in &states.panels {
        assert!(p.y_label.ends_with("[rad]"), "{}", p.y_label);
    }
    let leader = states.panels[0]
        .series
        .iter()
        .filter_map(|s| s.label.as_deref())
        .find(|l| l.starts_with("leader x0 = "))
        .unwrap();
    let value = leader["leader x0 = ".len()..].trim_end_matches(" rad");
    assert!(value.len() <= 8, "{leader}");
    assert!(
        (value.parse::<f64>().unwrap() - sc.leader).abs() < 1e-5,
        "{leader}"
    );
}

/// `net` writes the experiment's outputs too, from the merged run: the same files as
/// `run`, and `robots.csv` has one row per row of `trajectory.csv` with the same angular
/// positions.
#[test]
#[cfg(feature = "net")]
fn net_writes_the_robot_outputs_from_the_merged_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("net");
    let file =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-robots-attack.toml");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_auxlayer"))
        .args([
            "net",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--quiet", "--set", "t_end=1.0"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for want in [
        "plane.png",
        "plane.svg",
        "angles.png",
        "angles.svg",
        "robots.gif",
    ] {
        let f = out.join(want);
        assert!(
            std::fs::metadata(&f)
                .map(|m| m.len() > 100)
                .unwrap_or(false),
            "{} missing or nearly empty",
            f.display()
        );
    }
    let read = |name: &str| -> (Vec<String>, Vec<Vec<f64>>) {
        let mut r = csv::Reader::from_path(out.join(name)).unwrap();
        let head = r.headers().unwrap().iter().map(str::to_string).collect();
        let rows = r
            .records()
            .map(|rec| rec.unwrap().iter().map(|v| v.parse().unwrap()).collect())
            .collect();
        (head, rows)
    };
    let (th, trajectory) = read("trajectory.csv");
    let (rh, robots) = read("robots.csv");
    assert_eq!(robots.len(), trajectory.len());
    assert!(!robots.is_empty());
    for i in 1..=3 {
        let a = th.iter().position(|h| *h == format!("x{i}")).unwrap();
        let b = rh.iter().position(|h| *h == format!("x{i}")).unwrap();
        for (t, r) in trajectory.iter().zip(&robots) {
            assert_eq!(t[0], r[0]);
            assert_eq!(t[a], r[b], "x{i} at t = {}", t[0]);
        }
    }
}

/// Each robot's label in the plane view sits near what it names: within a few arrow
/// lengths of its robot's path (or end pose), nearer it than any other robot's path,
/// and over no path (the reviewer's case: "robot 1 (0.5 m)" written across the 0.9 m
/// circle, far from robot 1).
#[test]
fn plane_labels_sit_beside_their_own_robot_and_over_no_path() {
    use auxlayer_paper::robots::robot_figures;
    for name in [
        "paper-robots-attack",
        "paper-robots-no-attack",
        "paper-robots-saturation",
    ] {
        let sc = scenario(name, &[]);
        let run = simulate(&sc);
        let (plane, _) = robot_figures(&sc, &run).unwrap().unwrap();
        let lay = auxlayer_plot::plane_layout(&plane).unwrap();
        // Within 8% of the picture's side (about two of its arrows).
        let near = 0.08 * f64::from(plane.size);
        assert_eq!(
            lay.labels.len(),
            plane.labels.len(),
            "{name}: a label is missing"
        );
        for (b, &i) in lay.labels.iter().zip(&lay.label_of) {
            let text = &plane.labels[i];
            let to = |robot: usize| -> f64 {
                lay.paths
                    .iter()
                    .zip(&lay.path_of)
                    .filter(|(_, &r)| r == robot)
                    .flat_map(|(p, _)| p)
                    .map(|p| b.distance(*p))
                    .fold(f64::INFINITY, f64::min)
            };
            let own = to(i);
            assert!(
                own <= near,
                "{name}: {text:?} is {own:.0} px from its path (at most {near:.0})"
            );
            for j in (0..plane.labels.len()).filter(|&j| j != i) {
                assert!(
                    to(j) > own,
                    "{name}: {text:?} nearer robot {}'s path than its own",
                    j + 1
                );
            }
            let over: f64 = lay.paths.iter().map(|p| b.covered(p)).sum();
            assert_eq!(over, 0.0, "{name}: {text:?} over {over:.0} px of paths");
        }
    }
}

/// `run --no-plots` draws nothing but keeps the robots' data (`robots.csv`), as it keeps
/// the other CSV files.
#[test]
fn no_plots_keeps_the_robots_csv() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-robots-attack.toml");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("np");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_auxlayer"))
        .arg("run")
        .arg(&path)
        .args(["--set", "t_end=2.0", "--no-plots", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("robots.csv")).unwrap();
    assert!(csv.starts_with("t,px1,py1,heading1,x1,"), "{csv:.80}");
    for drawn in ["plane.png", "angles.png", "robots.gif", "states.png"] {
        assert!(!out.join(drawn).exists(), "{drawn} drawn with --no-plots");
    }
}
