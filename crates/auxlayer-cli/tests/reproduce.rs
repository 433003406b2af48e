//! `auxlayer reproduce` end to end: every file is written, the paper's qualitative claims
//! hold in what it wrote, the experiment's robot scenarios are run and drawn, and
//! report.html renders in headless Chromium with all figures.
//!
//! The reproduction runs once per test binary (about 3.5 s in a release build, over a
//! minute in a debug build: `cargo test --release` is the intended way).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const BIN: &str = env!("CARGO_BIN_EXE_auxlayer");

const FIGURES: [&str; 10] = [
    "fig1-no-auxiliary-layer",
    "fig2-beta1",
    "fig2-beta2.5",
    "fig2-beta5",
    "fig3-error",
    "fig4-table1",
    "fig5-tradeoff",
    "fig6-static-trigger",
    "fig7-integrators",
    "fig8-against-wmsr",
];

/// The robot scenarios of the experiment (their folders under `experiment/`).
const EXPERIMENT: [&str; 3] = [
    "paper-robots-no-attack",
    "paper-robots-attack",
    "paper-robots-saturation",
];

/// The figures of each robot scenario in the report (`experiment-<scenario>-<figure>`).
const EXPERIMENT_FIGURES: [&str; 2] = ["plane", "angles"];

/// Runs `reproduce` once into a fresh folder under the target directory; returns the
/// folder, what the command wrote on stderr and what it wrote on stdout.
fn reproduced() -> &'static (PathBuf, String, String) {
    static OUT: OnceLock<(PathBuf, String, String)> = OnceLock::new();
    OUT.get_or_init(|| {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("reproduce-test");
        let _ = std::fs::remove_dir_all(&dir);
        let out = Command::new(BIN)
            .args(["reproduce", "--out"])
            .arg(&dir)
            .output()
            .expect("run the binary");
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(out.status.success(), "reproduce failed: {stderr}");
        assert!(
            stderr.contains("reproduce took"),
            "no total time printed: {stderr}"
        );
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        (dir, stderr, stdout)
    })
}

fn output() -> &'static Path {
    &reproduced().0
}

fn json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn summary(run: &str) -> Value {
    json(&output().join("runs").join(run).join("summary.json"))
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// A CSV file as header and rows (cells unquoted).
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header = r
        .headers()
        .expect("header")
        .iter()
        .map(String::from)
        .collect();
    let rows = r
        .records()
        .map(|rec| rec.expect("row").iter().map(String::from).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name:?} in {header:?}"))
}

fn decreasing(v: &[f64]) -> bool {
    v.windows(2).all(|w| w[1] < w[0])
}

fn increasing(v: &[f64]) -> bool {
    v.windows(2).all(|w| w[1] > w[0])
}

#[test]
fn reproduce_writes_every_file_and_the_paper_claims_hold() {
    let out = output();
    let mut expected: Vec<String> = FIGURES
        .iter()
        .flat_map(|f| [format!("{f}.png"), format!("{f}.svg")])
        .collect();
    for f in [
        "table1.csv",
        "table1.md",
        "sweep.csv",
        "static.csv",
        "static.md",
        "integrators.csv",
        "integrators.md",
        "steady-state.csv",
        "claims.csv",
        "against-wmsr.csv",
        "against-wmsr.md",
        "design-check.txt",
        "experiment.csv",
        "report.html",
    ] {
        expected.push(f.into());
    }
    for e in EXPERIMENT {
        expected.push(format!("scenarios/{e}.toml"));
        for f in [
            "plane.png",
            "plane.svg",
            "angles.png",
            "angles.svg",
            "robots.gif",
            "robots.csv",
            "trajectory.csv",
            "events.csv",
            "summary.json",
            "scenario.toml",
        ] {
            expected.push(format!("experiment/{e}/{f}"));
        }
    }
    expected.push("experiment/paper-robots-attack-wrapped-target/summary.json".into());
    for s in [
        "beta0",
        "beta1",
        "beta2.5",
        "beta5",
        "static-beta1",
        "static-beta2.5",
        "static-beta5",
        "sweep",
    ] {
        expected.push(format!("scenarios/{s}.toml"));
    }
    for run in [
        "beta0",
        "beta1",
        "beta2.5",
        "beta5",
        "static-beta1",
        "static-beta2.5",
        "static-beta5",
    ] {
        for m in ["euler", "adaptive"] {
            for f in [
                "trajectory.csv",
                "events.csv",
                "summary.json",
                "scenario.toml",
            ] {
                expected.push(format!("runs/{run}-{m}/{f}"));
            }
        }
    }
    for f in &expected {
        let p = out.join(f);
        let len = std::fs::metadata(&p)
            .unwrap_or_else(|_| panic!("missing {f}"))
            .len();
        assert!(len > 0, "{f} is empty");
    }
    let png = std::fs::read(out.join("fig1-no-auxiliary-layer.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    for e in EXPERIMENT {
        let dir = out.join("experiment").join(e);
        for f in ["plane.png", "angles.png"] {
            let png = std::fs::read(dir.join(f)).unwrap();
            assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{e}/{f}");
        }
        let gif = std::fs::read(dir.join("robots.gif")).unwrap();
        assert_eq!(&gif[..6], b"GIF89a", "{e}/robots.gif");
        // The copy in scenarios/ is the shipped file with a header.
        let shipped = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{e}.toml")),
        )
        .unwrap();
        let copy = std::fs::read_to_string(out.join(format!("scenarios/{e}.toml"))).unwrap();
        assert!(
            copy.ends_with(&shipped),
            "scenarios/{e}.toml is not the shipped file"
        );
    }

    // Without the auxiliary layer every agent goes to x_ad = -5 (both integrators).
    for m in ["euler", "adaptive"] {
        let s = summary(&format!("beta0-{m}"));
        for x in s["final"]["x"].as_array().unwrap() {
            assert!((num(x) + 5.0).abs() < 1e-3, "{m}: x = {x}, expected -5");
        }
        assert_eq!(s["termination"]["kind"], "completed");
    }

    // |x0 - x_avg| falls and the event counts rise as beta grows (the paper's runs).
    let runs: Vec<Value> = ["beta0", "beta1", "beta2.5", "beta5"]
        .iter()
        .map(|b| summary(&format!("{b}-euler")))
        .collect();
    let err: Vec<f64> = runs
        .iter()
        .map(|s| num(&s["final"]["leader_minus_avg"]).abs())
        .collect();
    assert!(
        decreasing(&err),
        "|x0 - x_avg| at beta = 0, 1, 2.5, 5: {err:?}"
    );
    for layer in ["physical", "auxiliary"] {
        let counts: Vec<f64> = runs[1..]
            .iter()
            .map(|s| num(&s["events"][layer]["count"]))
            .collect();
        assert!(
            increasing(&counts),
            "{layer} events at beta = 1, 2.5, 5: {counts:?}"
        );
        let mins: Vec<f64> = runs[1..]
            .iter()
            .map(|s| num(&s["events"][layer]["min_interval"]))
            .collect();
        assert!(decreasing(&mins), "{layer} smallest interval: {mins:?}");
    }

    // Table I: the smallest inter-event time falls as beta grows, next to the paper's.
    let (h, rows) = csv(&out.join("table1.csv"));
    assert_eq!(rows.len(), 6);
    let (layer, beta, paper, ours) = (
        column(&h, "layer"),
        column(&h, "beta"),
        column(&h, "paper smallest inter-event time [s]"),
        column(&h, "ours, Euler dt = 1e-5 [s]"),
    );
    for l in ["physical", "auxiliary"] {
        let r: Vec<&Vec<String>> = rows.iter().filter(|r| r[layer] == l).collect();
        let betas: Vec<f64> = r.iter().map(|r| r[beta].parse().unwrap()).collect();
        assert_eq!(betas, [1.0, 2.5, 5.0]);
        let ours: Vec<f64> = r.iter().map(|r| r[ours].parse().unwrap()).collect();
        let paper: Vec<f64> = r.iter().map(|r| r[paper].parse().unwrap()).collect();
        assert!(decreasing(&ours), "{l}: {ours:?}");
        for (o, p) in ours.iter().zip(&paper) {
            assert!(
                (o / p - 1.0).abs() < 0.05,
                "{l}: ours {o} against the paper's {p}"
            );
        }
    }
    // The relative difference is a number, in percent, for a program.
    let rel = column(&h, "relative difference [%]");
    for r in &rows {
        let v: f64 = r[rel]
            .parse()
            .unwrap_or_else(|e| panic!("{:?}: {e}", r[rel]));
        let (o, p): (f64, f64) = (r[ours].parse().unwrap(), r[paper].parse().unwrap());
        assert!(
            (v - 100.0 * (o / p - 1.0)).abs() < 1e-3,
            "{v} against {o} / {p}"
        );
    }
    let md = std::fs::read_to_string(out.join("table1.md")).unwrap();
    for v in [
        "0.01243", "0.00449", "0.00201", "0.00566", "0.00301", "0.00155",
    ] {
        assert!(md.contains(v), "table1.md lacks the paper's {v}");
    }

    // The trade-off sweep: at least 50 values in [0, 6]; error falls, events rise.
    let (h, rows) = csv(&out.join("sweep.csv"));
    assert!(rows.len() >= 50, "{} sweep points", rows.len());
    // Its yes / no columns are booleans a program reads (empty at beta = 0, no link).
    let (done, holds) = (column(&h, "completed"), column(&h, "constraints_hold"));
    assert!(rows.iter().all(|r| r[done] == "true"), "{rows:?}");
    assert!(rows
        .iter()
        .all(|r| ["true", "false", ""].contains(&r[holds].as_str())));
    assert!(rows.iter().any(|r| r[holds] == "false") && rows[0][holds].is_empty());
    let get = |name: &str| -> Vec<f64> {
        let c = column(&h, name);
        rows.iter().map(|r| r[c].parse().unwrap()).collect()
    };
    let betas = get("beta");
    assert_eq!(betas[0], 0.0);
    assert!((betas[betas.len() - 1] - 6.0).abs() < 1e-9);
    let tail = get("tail_mean_abs_x0_minus_x_avg");
    assert!(
        tail[tail.len() - 1] < 0.25 * tail[0],
        "error at beta = 6 vs 0: {tail:?}"
    );
    assert!(
        decreasing(&tail),
        "mean |x0 - x_avg| over the sweep: {tail:?}"
    );
    for name in ["events_physical", "events_auxiliary"] {
        let ev = get(name);
        // Rising overall (allowing small non-monotone wiggles from the event dynamics).
        let rising = ev[1..].windows(2).filter(|w| w[1] >= w[0]).count();
        assert!(
            rising as f64 >= 0.9 * (ev.len() - 2) as f64,
            "{name}: {ev:?}"
        );
        assert!(ev[ev.len() - 1] > 10.0 * ev[1], "{name}: {ev:?}");
    }

    // The experiment: without attack the robots reach x0; under attack they do not (the
    // target read on the real line) but come within a rad of x0 with the wrapped target;
    // a large beta saturates the inputs far more; the robots stay on their circles.
    let exp = |e: &str| json(&out.join("experiment").join(e).join("summary.json"));
    let (none, attack, sat, wrapped) = (
        exp("paper-robots-no-attack"),
        exp("paper-robots-attack"),
        exp("paper-robots-saturation"),
        exp("paper-robots-attack-wrapped-target"),
    );
    for s in [&none, &attack, &sat, &wrapped] {
        assert_eq!(s["termination"]["kind"], "completed", "{}", s["name"]);
        for e in s["robots"]["max_radius_error"].as_array().unwrap() {
            assert!(num(e) < 1e-6, "{}: radius error {e}", s["name"]);
        }
    }
    assert!(num(&none["final"]["max_abs_error_last_tenth"]) < 0.05);
    assert!(num(&attack["final"]["leader_minus_avg"]) > 2.0);
    assert!(num(&wrapped["final"]["leader_minus_avg"]).abs() < 1.0);
    let mean_sat = |s: &Value| {
        let v = s["robots"]["saturated_fraction"].as_array().unwrap();
        v.iter().map(num).sum::<f64>() / v.len() as f64
    };
    assert!(
        mean_sat(&sat) > 4.0 * mean_sat(&attack),
        "saturation at beta = 8: {}, at 1.25: {}",
        mean_sat(&sat),
        mean_sat(&attack)
    );
    let (h, rows) = csv(&out.join("experiment.csv"));
    assert_eq!(rows.len(), 12, "three robots in each of four runs");
    let sc = column(&h, "scenario");
    for e in EXPERIMENT {
        assert_eq!(rows.iter().filter(|r| r[sc] == e).count(), 3, "{e}");
    }

    // The static trigger and the integrator comparison cover every scenario.
    let (_, st) = csv(&out.join("static.csv"));
    assert_eq!(st.len(), 6);
    static_csv_holds_the_static_trigger_s_numbers(out);
    claims_csv_has_each_claim_s_verdict(out);
    // Every CSV's columns have names of their own (pandas would rename a repeated one).
    for f in std::fs::read_dir(out).unwrap() {
        let p = f.unwrap().path();
        if p.extension().is_some_and(|e| e == "csv") {
            let (h, _) = csv(&p);
            let mut seen = std::collections::BTreeSet::new();
            for name in &h {
                assert!(seen.insert(name), "{}: column {name:?} twice", p.display());
            }
        }
    }
    // One row per scenario and integrator, each cell one value a program can read.
    let (ih, it) = csv(&out.join("integrators.csv"));
    assert_eq!(it.len(), 14);
    assert_eq!(ih[1], "integrator");
    for row in &it {
        for cell in &row[2..] {
            assert!(
                cell.is_empty() || cell.parse::<f64>().is_ok(),
                "integrators.csv cell {cell:?} in {row:?} is not one number"
            );
        }
    }
    assert_eq!(it.iter().filter(|r| r[1] == "Euler").count(), 7, "{it:?}");

    // The design check shows the condition the paper's example fails.
    let dc = std::fs::read_to_string(out.join("design-check.txt")).unwrap();
    assert!(
        dc.contains("[FAIL] eps > ||P_x||^2 max||d||^2 / c3 (observed attack)"),
        "{dc}"
    );
    // The sweep's file is named for the sweep (it reruns any beta), not its last point.
    let sweep = std::fs::read_to_string(out.join("scenarios/sweep.toml")).unwrap();
    assert!(sweep.contains("\nname = \"sweep\"\n"), "{sweep}");
    // Each figure's scenario reruns alone.
    let rerun = out.join("rerun-beta1");
    let st = Command::new(BIN)
        .args(["run", "--no-plots", "-o"])
        .arg(&rerun)
        .arg(out.join("scenarios/beta1.toml"))
        .args(["--set", "solver.method=adaptive"])
        .status()
        .unwrap();
    assert!(st.success());
    let again = json(&rerun.join("summary.json"));
    let first = summary("beta1-adaptive");
    assert_eq!(again["events"], first["events"]);
}

#[test]
fn report_renders_in_headless_chromium_with_every_figure() {
    let chromium = Path::new("/usr/bin/chromium");
    if !chromium.exists() {
        // CI sets AUXLAYER_REQUIRE_BROWSER=1: there a missing browser is a failure, not a
        // silent pass.
        assert!(
            std::env::var("AUXLAYER_REQUIRE_BROWSER").map_or(true, |v| v.is_empty() || v == "0"),
            "AUXLAYER_REQUIRE_BROWSER is set but /usr/bin/chromium is absent (apt-get install -y chromium): report.html cannot be checked"
        );
        eprintln!("SKIPPED: /usr/bin/chromium is absent (apt-get install -y chromium); report.html was not rendered (set AUXLAYER_REQUIRE_BROWSER=1 to make this a failure)");
        return;
    }
    let out = output();
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    // Self-contained: nothing fetched (the SVG namespace URI is only a name).
    for pat in [
        "src=\"http",
        "href=\"http",
        "<link",
        "<script",
        "@import",
        "url(http",
    ] {
        assert!(
            !html.contains(pat),
            "the page must not reach the network: {pat}"
        );
    }
    let url = format!(
        "file://{}",
        out.join("report.html").canonicalize().unwrap().display()
    );
    let browse = |extra: &[&str]| {
        let profile = tempfile::tempdir().unwrap();
        let o = Command::new(chromium)
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
            ])
            .arg(format!("--user-data-dir={}", profile.path().display()))
            .args(extra)
            .arg(&url)
            .output()
            .expect("run chromium");
        assert!(
            o.status.success(),
            "chromium failed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        o
    };
    let dom = String::from_utf8(browse(&["--dump-dom"]).stdout).unwrap();
    assert_prose_has_no_raw_tags(&dom);
    // The claims table: a verdict never says more than the numbers beside it.
    let claims = &dom[dom.find("id=\"claims\"").expect("a claims section")..];
    let claims = &claims[..claims.find("</table>").expect("a claims table")];
    for row in claims.split("<tr>").skip(2) {
        if row.contains("not guaranteed: ") {
            assert!(
                !row.contains("<td class=\"ok\">yes</td>"),
                "a claim marked as holding beside numbers that say not guaranteed: {row}"
            );
        }
    }
    // Printed, a figure is never split across pages.
    assert!(
        html.contains("figure{margin:1.5em 0;break-inside:avoid"),
        "no break-inside rule for figures"
    );
    assert!(
        dom.contains("Where this differs from the paper"),
        "the page did not load"
    );
    assert!(
        dom.contains("<h2 id=\"experiment\">The experiment, in simulation</h2>"),
        "no experiment section"
    );
    assert!(dom.contains("What differs from the paper's experiment"));
    assert!(
        dom.contains("<h2 id=\"against-wmsr\">Against W-MSR</h2>"),
        "no section Against W-MSR"
    );
    let experiment: Vec<String> = EXPERIMENT
        .iter()
        .flat_map(|e| EXPERIMENT_FIGURES.map(|f| format!("experiment-{e}-{f}")))
        .collect();
    for e in EXPERIMENT {
        let link = format!("href=\"experiment/{e}/robots.gif\"");
        assert!(dom.contains(&link), "no link {link}");
    }
    for f in FIGURES
        .iter()
        .copied()
        .chain(experiment.iter().map(String::as_str))
    {
        let start = dom
            .find(&format!("<figure id=\"{f}\""))
            .unwrap_or_else(|| panic!("figure {f} is not in the DOM"));
        let end = start + dom[start..].find("</figure>").expect("closed figure");
        let fig = &dom[start..end];
        assert!(fig.contains("<svg"), "figure {f} has no svg");
        assert!(
            fig.matches("<polyline").count() + fig.matches("<circle").count() > 10,
            "figure {f} is empty"
        );
    }
    assert_eq!(
        dom.matches("<svg").count(),
        FIGURES.len() + EXPERIMENT.len() * EXPERIMENT_FIGURES.len()
    );
    let shot = out.join("report-screenshot.png");
    let _ = std::fs::remove_file(&shot);
    browse(&[
        &format!("--screenshot={}", shot.display()),
        "--window-size=1300,2400",
    ]);
    let png = std::fs::read(&shot).expect("a screenshot");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(
        png.len() > 50_000,
        "the screenshot is nearly blank ({} bytes)",
        png.len()
    );
}

/// The page's prose (outside figures, code and preformatted blocks) names no equation by
/// a raw tag the reader cannot resolve ("[event_separate]", "(SPEC)").
fn assert_prose_has_no_raw_tags(dom: &str) {
    let mut prose = String::new();
    let mut rest = dom;
    // Cut out <svg>, <code> and <pre> elements.
    while !rest.is_empty() {
        let next = ["<svg", "<code", "<pre"]
            .iter()
            .filter_map(|t| rest.find(t).map(|i| (i, *t)))
            .min();
        match next {
            Some((i, t)) => {
                prose.push_str(&rest[..i]);
                let close = format!("</{}>", &t[1..]);
                rest = rest[i..]
                    .find(&close)
                    .map_or("", |j| &rest[i + j + close.len()..]);
            }
            None => {
                prose.push_str(rest);
                rest = "";
            }
        }
    }
    assert!(!prose.contains("SPEC"), "SPEC in the page");
    let b = prose.as_bytes();
    for (i, _) in prose.match_indices('[') {
        let tag: String = prose[i + 1..]
            .chars()
            .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
            .collect();
        let end = i + 1 + tag.len();
        // Units in brackets ("[rad]", "[deg]") are words the reader knows, not tags.
        let unit = matches!(tag.as_str(), "rad" | "deg");
        if tag.len() >= 3 && !unit && b.get(end) == Some(&b']') {
            let from = prose[..i]
                .char_indices()
                .rev()
                .nth(60)
                .map_or(0, |(k, _)| k);
            panic!("raw tag [{tag}] in: ...{}...", &prose[from..end + 1]);
        }
    }
}

/// The claims, in the order `claims.csv` lists them, with the verdict each must have:
/// all hold (the paper's and those of the section "Against W-MSR") except the two theorems, whose assumption on `eps` the paper's example
/// violates (Theorem 1's ellipse fails, Theorem 2's bounds are respected but not
/// guaranteed).
const CLAIMS: [(&str, &str); 16] = [
    (
        "Without the auxiliary layer every agent goes to x_ad = -5",
        "yes",
    ),
    (
        "|x0 - x_avg| becomes smaller as beta grows (beta = 0, 1, 2.5, 5)",
        "yes",
    ),
    ("|x0 - x_avg| falls with beta over the sweep", "yes"),
    (
        "More physical events as beta grows (beta = 1, 2.5, 5)",
        "yes",
    ),
    (
        "The smallest physical inter-event time falls as beta grows",
        "yes",
    ),
    ("More physical events as beta grows over the sweep", "yes"),
    (
        "More auxiliary events as beta grows (beta = 1, 2.5, 5)",
        "yes",
    ),
    (
        "The smallest auxiliary inter-event time falls as beta grows",
        "yes",
    ),
    ("More auxiliary events as beta grows over the sweep", "yes"),
    ("More oscillation as beta grows (beta = 1, 2.5, 5)", "yes"),
    // Observed, but its bounds rest on the assumption on eps, which fails.
    (
        "Theorem 2: no two events of a layer closer than its MIET bound",
        "not guaranteed",
    ),
    ("Theorem 1: the states end inside the ellipse", "no"),
    // Against W-MSR: on the paper's graph W-MSR's condition fails; on the ring it holds.
    (
        "On the paper's graph and attack (paper-attack), W-MSR with f = 1 does not reach the leader",
        "yes",
    ),
    (
        "On the paper's graph and attack (paper-attack), the auxiliary layer ends closer to the leader than no defence",
        "yes",
    ),
    (
        "On ring10-byzantine, where W-MSR's condition holds, W-MSR with f = 1 reaches the leader",
        "yes",
    ),
    (
        "On ring10-byzantine, without defence the followers do not reach the leader",
        "yes",
    ),
];

/// Each claim of `claims.csv` has the verdict it must have, so a claim turning to "no"
/// (or Theorem 1 turning to "yes", which would mean the assumption check broke) fails.
fn claims_csv_has_each_claim_s_verdict(out: &Path) {
    let (h, rows) = csv(&out.join("claims.csv"));
    assert_eq!(h, ["claim", "holds", "detail", "claimed by"]);
    assert_eq!(rows.len(), CLAIMS.len(), "{rows:?}");
    for (k, (row, (claim, verdict))) in rows.iter().zip(CLAIMS).enumerate() {
        assert!(row[0].starts_with(claim), "{:?} is not {claim:?}", row[0]);
        // The paper's twelve, then the four of the section "Against W-MSR", which the
        // paper does not make.
        let by = if k < 12 { "the paper" } else { "this report" };
        assert_eq!(row[3], by, "{claim}");
        assert_eq!(row[1], verdict, "{claim}: {}", row[2]);
        assert!(!row[2].is_empty(), "{claim} has no numbers");
    }
    // Theorem 2's numbers: smallest interval >= bound at each beta, and the bounds marked
    // as not guaranteed (the eps condition fails).
    let t2 = &rows[10][2];
    for pair in t2.split(';').filter(|p| p.contains(">=")) {
        for cmp in pair.split(',') {
            let Some((a, b)) = cmp.split_once(">=") else {
                continue;
            };
            let num = |s: &str| -> f64 {
                let s = s.rsplit(':').next().unwrap().trim();
                s.parse().unwrap_or_else(|_| panic!("{s:?} in {t2}"))
            };
            assert!(num(a) >= num(b), "{cmp}");
        }
    }
    assert!(t2.contains("not guaranteed"), "{t2}");
    // Each reason is said once, with the gains it applies to, not once per gain.
    let reasons: Vec<&str> = t2.split("not guaranteed: ").skip(1).collect();
    for (i, r) in reasons.iter().enumerate() {
        let r = r.split("; beta =").next().unwrap();
        assert!(
            reasons[i + 1..].iter().all(|o| !o.starts_with(r)),
            "{r:?} repeated in {t2}"
        );
    }
    // No verdict says more than its own numbers: "yes" never beside "not guaranteed".
    for row in &rows {
        if row[2].contains("not guaranteed") {
            assert_ne!(row[1], "yes", "{}: {}", row[0], row[2]);
        }
    }
}

/// `static.csv`: for each beta a dynamic and a static row; the static trigger fires both
/// layers at once; every bound is respected; the bounds are marked not guaranteed (the
/// attack exceeds the bound the static trigger assumes).
fn static_csv_holds_the_static_trigger_s_numbers(out: &Path) {
    let (h, rows) = csv(&out.join("static.csv"));
    let col = |name: &str| column(&h, name);
    let (beta, trigger, ep, ea) = (
        col("beta"),
        col("trigger"),
        col("events physical"),
        col("events auxiliary"),
    );
    let (mp, direct, guaranteed) = (
        col("smallest interval physical [s]"),
        col("MIET bound, direct (static) [s]"),
        col("bounds guaranteed"),
    );
    let respected: Vec<usize> = h
        .iter()
        .enumerate()
        .filter(|(_, n)| n.starts_with("respected ("))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(respected.len(), 2, "{h:?}");
    let f = |r: &Vec<String>, c: usize| -> f64 {
        r[c].parse()
            .unwrap_or_else(|_| panic!("{:?} in column {}", r[c], h[c]))
    };
    // A cell holds one number: Theorem 2's two bounds (dynamic rows) and the appendix's
    // one (static rows) each in its own column, empty where a row has no such bound.
    let (t2x, t2z, app) = (
        col("MIET bound, Theorem 2, physical (dynamic) [s]"),
        col("MIET bound, Theorem 2, auxiliary (dynamic) [s]"),
        col("MIET bound, appendix (static) [s]"),
    );
    for r in &rows {
        for (c, cell) in r.iter().enumerate() {
            if h[c].ends_with("[s]") {
                assert!(
                    cell.is_empty() || cell.parse::<f64>().is_ok(),
                    "{:?} in column {}",
                    cell,
                    h[c]
                );
            }
        }
        let dynamic = r[trigger] == "dynamic";
        for (c, has) in [
            (t2x, dynamic),
            (t2z, dynamic),
            (app, !dynamic),
            (direct, !dynamic),
        ] {
            assert_eq!(
                !r[c].is_empty(),
                has,
                "{:?} in column {} ({})",
                r[c],
                h[c],
                r[trigger]
            );
        }
    }
    for (k, b) in ["1", "2.5", "5"].iter().enumerate() {
        let (dy, st) = (&rows[2 * k], &rows[2 * k + 1]);
        assert!(f(dy, mp) >= f(dy, t2x), "beta = {b}: Theorem 2, physical");
        assert!(f(st, mp) >= f(st, app), "beta = {b}: appendix bound");
        assert_eq!((dy[beta].as_str(), dy[trigger].as_str()), (*b, "dynamic"));
        assert_eq!((st[beta].as_str(), st[trigger].as_str()), (*b, "static"));
        assert_eq!(
            st[ep], st[ea],
            "beta = {b}: static fires both layers at once"
        );
        assert!(f(st, ep) > f(dy, ep), "beta = {b}: static has more events");
        assert!(f(st, mp) >= f(st, direct), "beta = {b}: direct bound");
        assert!(f(st, mp) > 0.0 && f(dy, mp) > 0.0);
        // (A column of yes / no alone: booleans for a program.)
        assert_eq!(st[respected[0]], "true", "beta = {b}");
        assert_eq!(st[respected[1]], "true", "beta = {b}");
        assert_eq!(dy[respected[0]], "true", "beta = {b}");
        for r in [dy, st] {
            assert!(r[guaranteed].starts_with("no ("), "{:?}", r[guaranteed]);
        }
    }
    // Table I's bounds are not guaranteed either: the example violates eps's assumption.
    let (h, rows) = csv(&out.join("table1.csv"));
    let g = column(&h, "bound guaranteed");
    for r in &rows {
        assert!(r[g].starts_with("no (eps >"), "{:?}", r[g]);
    }
    let dc = std::fs::read_to_string(out.join("design-check.txt")).unwrap();
    assert!(dc.contains("=> the MIET bounds of this run are not guaranteed: eps >"));
}

#[test]
fn reproduce_ends_with_a_verdict_that_explains_the_theorem_1_failure() {
    let (_, stderr, stdout) = reproduced();
    // Results go to stdout, progress and the list of written files to stderr.
    assert!(
        stdout.starts_with("Table I (smallest inter-event time"),
        "{stdout}"
    );
    assert!(
        !stderr.contains("Table I (smallest") && !stderr.contains("verdict:"),
        "{stderr}"
    );
    let last = stdout.lines().last().unwrap_or_default();
    assert!(
        last.starts_with("verdict: 14 of 16 claims hold (10 of the paper's 12, 4 of this report's own 4), Theorem 2 is observed but not guaranteed (a condition it rests on fails); the [FAIL] on Theorem 1 is expected: the paper's own example violates the theorem's assumption"),
        "{last}"
    );
    verdict_sets_each_run_s_coverage_beside_its_own_attack(last, output());
}

/// The terminal and report.html give one time for the same run: the page the time up to
/// its own writing, the terminal that same figure beside the whole command's.
#[test]
fn the_terminal_and_the_page_give_the_same_time() {
    let (out, stderr, _) = reproduced();
    let line = stderr
        .lines()
        .find(|l| l.starts_with("reproduce took "))
        .unwrap_or_else(|| panic!("{stderr}"));
    let between = |text: &str, before: &str, after: &str| -> String {
        let rest = &text[text
            .find(before)
            .unwrap_or_else(|| panic!("{before:?} in {text}"))
            + before.len()..];
        rest[..rest.find(after).unwrap()].to_string()
    };
    let whole: f64 = between(line, "reproduce took ", " s").parse().unwrap();
    let part = between(line, "of which ", " s the runs, tables and figures");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let page = between(&html, "whose runs, tables and figures took ", " s before");
    assert_eq!(part, page, "{line}");
    assert!(whole >= part.parse::<f64>().unwrap(), "{line}");
}

/// The verdict's `||d||` that `eps` covers and the `||d||` the attack reached are those
/// of one run each, at the beta it names: as `design-check.txt` gives them for the same
/// run (the condition `eps > ||P_x||^2 max||d||^2 / c3 (observed attack)`, computed by
/// the theory on its own), never the largest coverage of one run beside the largest
/// attack of another.
fn verdict_sets_each_run_s_coverage_beside_its_own_attack(verdict: &str, out: &Path) {
    let dc = std::fs::read_to_string(out.join("design-check.txt")).unwrap();
    let after = |text: &str, key: &str| -> String {
        let rest = &text[text
            .find(key)
            .unwrap_or_else(|| panic!("{key:?} in {text}"))
            + key.len()..];
        rest.split([')', ';', ' ', '\n'])
            .next()
            .unwrap()
            .to_string()
    };
    let mut checked = 0;
    for (run, beta) in [
        ("beta1-euler", "1"),
        ("beta2.5-euler", "2.5"),
        ("beta5-euler", "5"),
    ] {
        let block = &dc[dc
            .find(&format!("==== {run} "))
            .unwrap_or_else(|| panic!("{run} in {dc}"))..];
        let block = &block[..block[1..].find("==== ").map_or(block.len(), |k| k + 1)];
        let line = block
            .lines()
            .find(|l| l.contains("[FAIL] eps > ||P_x||^2 max||d||^2 / c3 (observed attack)"))
            .unwrap_or_else(|| panic!("no failed eps condition for {run}: {block}"));
        let reached = after(line, "(observed max ||d|| = ");
        let covered = after(line, "the eps stated allows ||d|| up to ");
        let eps = after(line, "eps = ");
        assert_eq!(
            reached,
            auxlayer::number::number(num(&summary(run)["attack"]["max_norm"])),
            "{line}"
        );
        let pair = format!("{covered} at beta = {beta}, where ");
        let at = verdict
            .find(&pair)
            .unwrap_or_else(|| panic!("{pair:?} (from {run}: {line}) not in {verdict}"));
        let reach = after(&verdict[at + pair.len()..], "reaches ");
        assert_eq!(reach, reached, "{run}: {verdict}");
        assert!(
            verdict.contains(&format!("eps = {eps} covers")),
            "{eps}: {verdict}"
        );
        checked += 1;
    }
    assert_eq!(checked, 3);
}

/// Counts the significant digits of each number of a text (a run of digits and at most
/// one point); returns those with more than `max`.
fn long_numbers(text: &str, max: usize) -> Vec<String> {
    let mut out = Vec::new();
    let mut token = String::new();
    for c in text.chars().chain(std::iter::once(' ')) {
        if c.is_ascii_digit() || (c == '.' && !token.is_empty() && !token.contains('.')) {
            token.push(c);
            continue;
        }
        let t = token.trim_end_matches('.');
        let digits: String = t.chars().filter(char::is_ascii_digit).collect();
        let digits = digits.trim_start_matches('0');
        let digits = if t.contains('.') {
            digits
        } else {
            digits.trim_end_matches('0')
        };
        if digits.len() > max {
            out.push(t.to_string());
        }
        token.clear();
    }
    out
}

/// Every number of `design-check.txt` and of the report's text is written by
/// `auxlayer::number`: six significant digits at most (the scenario's calibrated values
/// too: `c1 = 0.007425239920978466` read beside six-digit numbers), no e notation, and
/// a quantity reads the same wherever it is written (`eps`, the observed max ||d||).
#[test]
fn the_design_checks_and_the_page_write_every_number_by_one_rule() {
    let out = output();
    let dc = std::fs::read_to_string(out.join("design-check.txt")).unwrap();
    let long = long_numbers(&dc, 6);
    assert!(long.is_empty(), "{long:?}");
    assert!(!has_e_notation(&dc), "{dc}");
    assert!(
        dc.contains(", eps = 186.394") && !dc.contains("186.39439"),
        "{dc}"
    );
    let d = auxlayer::number::number(num(&summary("beta5-euler")["attack"]["max_norm"]));
    assert!(
        dc.contains(&format!("after the run (observed max ||d|| = {d}, ")),
        "{dc}"
    );
    assert!(dc.contains(&format!("observed max ||d|| = {d});")), "{dc}");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    // The page's text, its tags and inline figures aside.
    let mut text = String::new();
    let mut depth = 0;
    for c in html.chars() {
        match c {
            '<' => depth += 1,
            '>' => {
                depth -= 1;
                text.push(' ');
            }
            _ if depth == 0 => text.push(c),
            _ => {}
        }
    }
    let body = &text[text.find("Purohit and Jain").unwrap_or(0)..];
    let body = &body[..body.find("<svg").unwrap_or(body.len())];
    assert!(!has_e_notation(body), "{}", {
        let b = body.as_bytes();
        let i = (1..b.len() - 2)
            .find(|&i| {
                b[i] == b'e'
                    && b[i - 1].is_ascii_digit()
                    && (b[i + 1] == b'-' || b[i + 1].is_ascii_digit())
            })
            .unwrap_or(0);
        body[i.saturating_sub(80)..(i + 40).min(body.len())].to_string()
    });
    // 186.39439 and 7.33861 are the paper's, quoted as it gives them; the commands'
    // seeds and counts are integers.
    let long: Vec<String> = long_numbers(body, 6)
        .into_iter()
        .filter(|t| t != "186.39439")
        .collect();
    assert!(long.is_empty(), "{long:?}");
}

/// Counts the subfolders of `dir`.
fn folders(dir: &Path) -> usize {
    std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter(|e| e.as_ref().unwrap().file_type().unwrap().is_dir())
        .count()
}

#[test]
fn closing_line_counts_the_experiment_folders_right() {
    let (out, stderr, _) = reproduced();
    let line = stderr
        .lines()
        .find(|l| l.starts_with("wrote "))
        .unwrap_or_else(|| panic!("no closing line: {stderr}"));
    let after = |key: &str| -> usize {
        let rest = &line[line.find(key).unwrap_or_else(|| panic!("{key} in {line}")) + key.len()..];
        rest.split(|c: char| !c.is_ascii_digit())
            .next()
            .unwrap()
            .parse()
            .unwrap_or_else(|_| panic!("{key} in {line}"))
    };
    assert_eq!(
        after("experiment/ ("),
        folders(&out.join("experiment")),
        "{line}"
    );
    assert_eq!(after("runs/ ("), folders(&out.join("runs")), "{line}");
    let files = std::fs::read_dir(out.join("scenarios")).unwrap().count();
    assert_eq!(after("scenarios/ ("), files, "{line}");
    assert_eq!(after(": "), FIGURES.len(), "{line}");
    assert!(line.contains("3 robot scenarios with plots and an animation, 1 with numbers only"));
}

#[test]
fn report_figures_fit_the_page_and_the_design_checks_wrap() {
    let html = std::fs::read_to_string(output().join("report.html")).unwrap();
    assert!(!html.contains("class=\"pair\""), "no two-column layout");
    assert!(
        html.contains("white-space:pre-wrap"),
        "the design checks wrap"
    );
    assert!(!html.contains("pre{background:#f7f7f7;padding:.8em;overflow-x:auto"));
    // The report's losses read as calibrate prints them.
    let shipped = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper/calibration.json"),
    )
    .unwrap();
    let cal: auxlayer_paper::calibrate::Calibration = serde_json::from_str(&shipped).unwrap();
    assert!(html.contains(&auxlayer_paper::calibrate::loss_text(&cal)));
    assert!(html.contains("not guaranteed"));
}

#[test]
fn bad_arguments_fail_with_a_message() {
    let o = Command::new(BIN)
        .args(["reproduce", "--sweep-points", "2", "--out"])
        .arg(std::env::temp_dir().join("auxlayer-never-written"))
        .output()
        .unwrap();
    // A flag's value not of its form: a usage error (status 2), as the README says.
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains(
            "invalid value '2' for '--sweep-points <SWEEP_POINTS>': expected a whole number >= 3"
        ),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");

    let missing = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .args(["reproduce", "--scenarios"])
        .arg(missing.path())
        .arg("--out")
        .arg(missing.path().join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("reading the paper scenario") && e.contains("beta0.toml"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
}

#[test]
fn calibrate_is_seeded_shows_progress_and_writes_a_valid_scenario_set() {
    let dir = tempfile::tempdir().unwrap();
    let run = |sub: &str| {
        let o = Command::new(BIN)
            .args([
                "calibrate",
                "--samples",
                "3",
                "--refine",
                "0",
                "--starts",
                "1",
                "--t-end",
                "1",
                "--seed",
                "7",
                "--out",
            ])
            .arg(dir.path().join(sub))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{stderr}");
        // Progress without a terminal: a line per phase.
        for phase in [
            "calibrate: random search over 3 candidates",
            "calibrate: Nelder-Mead from the best 1",
            "calibrate: confirming 1 finalists with Euler",
        ] {
            assert!(stderr.contains(phase), "no {phase:?} in {stderr}");
        }
        // The losses in the report's precision.
        let path = dir.path().join(sub).join("calibration.json");
        let cal: auxlayer_paper::calibrate::Calibration =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            stdout.contains(&auxlayer_paper::calibrate::loss_text(&cal)),
            "{stdout}"
        );
        calibrate_writes_numbers_as_the_report_does(&stdout, &cal);
        // The progress counts the runs the summary line names: the evaluations and the
        // Euler confirmations, and ends at its total.
        let runs = cal.evaluations + cal.starts;
        assert!(
            stderr.contains(&format!("{runs}/{runs} runs")),
            "{runs} runs: {stderr}"
        );
        assert!(
            stdout.contains(&format!(
                "{} evaluations, then {} confirmed with Euler",
                cal.evaluations, cal.starts
            )),
            "{stdout}"
        );
        json(&path)
    };
    let (a, b) = (run("a"), run("b"));
    assert_eq!(
        a["params"], b["params"],
        "the same seed gives the same result"
    );
    assert_eq!(a["euler"], b["euler"]);
    // The written set is what `reproduce --scenarios` reads.
    for f in ["beta0.toml", "beta1.toml", "beta2.5.toml", "beta5.toml"] {
        let o = Command::new(BIN)
            .args(["check", "--strict"])
            .arg(dir.path().join("a").join(f))
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{f}: {}",
            String::from_utf8_lossy(&o.stdout)
        );
    }
}

/// `calibrate`'s lines write each number as the report does (`auxlayer::number`): its
/// relative differences as the report's Table I (`0%`, `+0.497512%`, never `+0.00%`),
/// its losses and constants with six significant digits at most.
fn calibrate_writes_numbers_as_the_report_does(
    stdout: &str,
    cal: &auxlayer_paper::calibrate::Calibration,
) {
    use auxlayer::number::number;
    for l in cal.table1() {
        let rel = |ours: Option<f64>| {
            ours.map_or("-".to_string(), |v| {
                let r = v / l.paper - 1.0;
                if r.abs() < 1e-9 {
                    "0%".into()
                } else if r > 0.0 {
                    format!("+{}%", number(100.0 * r))
                } else {
                    format!("{}%", number(100.0 * r))
                }
            })
        };
        let cells = [
            l.layer.to_string(),
            format!("{}", l.beta),
            number(l.paper),
            l.adaptive.map_or("-".into(), number),
            rel(l.adaptive),
            l.euler.map_or("-".into(), number),
            rel(l.euler),
        ];
        assert!(
            stdout.lines().any(|line| {
                line.split_whitespace().collect::<Vec<_>>()
                    == cells.iter().map(String::as_str).collect::<Vec<_>>()
            }),
            "no line {cells:?} in {stdout}"
        );
    }
    // The table's columns line up: every cell after the layer ends where the header's
    // does (in characters; a superscript is one).
    let ends = |line: &str| -> Vec<usize> {
        let chars: Vec<char> = line.chars().collect();
        (0..chars.len())
            .filter(|&i| chars[i] != ' ' && chars.get(i + 1).is_none_or(|c| *c == ' '))
            .map(|i| i + 1)
            .collect()
    };
    let table: Vec<&str> = stdout
        .lines()
        .skip_while(|l| !l.starts_with("layer "))
        .take(7)
        .collect();
    assert_eq!(table.len(), 7, "{stdout}");
    for line in &table[1..] {
        assert_eq!(
            ends(line)[1..],
            ends(table[0])[1..],
            "{line:?} under {:?}",
            table[0]
        );
    }
    assert!(!stdout.contains(".00%"), "{stdout}");
    assert!(!has_e_notation(stdout), "{stdout}");
    let long = long_numbers(stdout, 6);
    assert!(long.is_empty(), "{long:?} in {stdout}");
    assert!(
        stdout.contains(&format!("c1 = [{}, ", number(cal.params.c1[0]))),
        "{stdout}"
    );
}

/// The simulations of `reproduce`, in process (for the figure models).
fn results() -> &'static auxlayer_paper::reproduce::Results {
    use auxlayer_paper::reproduce::{self, Results};
    use rayon::prelude::*;
    static RES: OnceLock<Results> = OnceLock::new();
    RES.get_or_init(|| {
        let set = reproduce::load_paper_set(None).unwrap();
        let mut jobs = reproduce::jobs(&set, 61).unwrap();
        jobs.extend(reproduce::experiment_jobs().unwrap());
        let done: Vec<_> = jobs
            .into_par_iter()
            .map(|j| reproduce::execute(j).unwrap())
            .collect();
        Results {
            set,
            done,
            sweep_points: 61,
            sim_seconds: 0.0,
            against: auxlayer_paper::against::run().unwrap(),
        }
    })
}

/// Every panel's data spans at least `min` of each axis (in the axis' own scale).
fn assert_fills(name: &str, fig: &auxlayer_plot::Figure, min: f64) {
    for (k, b) in auxlayer_plot::bounds(fig).iter().enumerate() {
        let (fx, fy) = b.fill();
        assert!(
            fx >= min && fy >= min,
            "{name}, panel {k} ({:?}): the data spans {:.0}% of x and {:.0}% of y ({b:?})",
            fig.panels[k].title,
            100.0 * fx,
            100.0 * fy
        );
    }
}

#[test]
fn every_figure_s_data_fills_most_of_its_plot_area() {
    use auxlayer_plot::{Legend, Style};
    let figs = auxlayer_paper::report::figures(results()).unwrap();
    assert_eq!(figs.len(), FIGURES.len());
    for (stem, fig) in &figs {
        assert!(FIGURES.contains(&stem.as_str()), "{stem}");
        assert_fills(stem, fig, 0.7);
        // No equation labels like "[event2]" in titles.
        for t in
            std::iter::once(&fig.title).chain(fig.panels.iter().filter_map(|p| p.title.as_ref()))
        {
            assert!(!t.contains("[event"), "{stem}: {t}");
        }
    }
    let fig = |stem: &str| &figs.iter().find(|(s, _)| s == stem).unwrap().1;
    // States plots (Figs 1-2): y limits from the data (a small margin only), the legend
    // beside the plot.
    for stem in [
        "fig1-no-auxiliary-layer",
        "fig2-beta1",
        "fig2-beta2.5",
        "fig2-beta5",
    ] {
        let f = fig(stem);
        let b = auxlayer_plot::bounds(f);
        let states = if stem.starts_with("fig1") { 1 } else { 2 };
        for (k, (bk, p)) in b.iter().zip(&f.panels).take(states).enumerate() {
            assert!(bk.fill().1 > 0.85, "{stem} panel {k}: {bk:?}");
            assert_eq!(p.legend, Legend::Right, "{stem} panel {k}");
        }
    }
    // Fig 6: each static curve differs from its dynamic twin in style and marker, and
    // every legend is off the data.
    let f6 = fig("fig6-static-trigger");
    for p in &f6.panels {
        assert_eq!(p.legend, Legend::Right);
    }
    let err = &f6.panels[0].series;
    for pair in err.chunks(2) {
        assert_eq!(pair[0].color, pair[1].color);
        assert!(pair[0].style != pair[1].style || pair[0].marker != pair[1].marker);
        assert!(pair[1].marker.is_some(), "static curve without markers");
    }
    // Fig 5 (bottom): the three coinciding curves carry three different markers, and a
    // panel shows their differences.
    let f5 = fig("fig5-tradeoff");
    let markers: Vec<_> = f5.panels[1].series.iter().map(|s| s.marker).collect();
    assert_eq!(markers.len(), 3);
    assert!(markers.iter().all(Option::is_some));
    assert!(markers[0] != markers[1] && markers[1] != markers[2] && markers[0] != markers[2]);
    assert_eq!(f5.panels.len(), 3, "a panel of the differences");
    // Fig 4: markers on the three measured betas.
    let f4 = fig("fig4-table1");
    for s in f4.panels[0].series.iter() {
        assert!(
            s.style == Style::Markers || s.marker.is_some(),
            "{:?} has no markers",
            s.label
        );
        assert_eq!(s.x, [1.0, 2.5, 5.0]);
    }
    // Fig 7: a logarithmic axis over many decades.
    let f7 = auxlayer_plot::bounds(fig("fig7-integrators"));
    assert!(f7[0].log_y && f7[0].y_axis.1 / f7[0].y_axis.0 > 1e9);
}

#[test]
fn run_event_plot_is_logarithmic_with_the_theorem_2_bound_drawn() {
    use auxlayer::{simulate, Scenario};
    use auxlayer_plot::Legend;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for (file, guaranteed) in [
        ("scenarios/paper-simulation.toml", true),
        ("scenarios/paper/beta1.toml", false),
    ] {
        let sc = Scenario::from_path(
            &root.join(file),
            &["solver.method=\"adaptive\"".to_string()],
        )
        .unwrap();
        let run = simulate(&sc);
        let s = auxlayer::metrics::summarize(&sc, &run);
        let figs = auxlayer_paper::figures::run_figures(&sc, &run, &s);
        let (_, states) = figs.iter().find(|(n, _)| *n == "states").unwrap();
        assert_fills(file, states, 0.7);
        for p in &states.panels {
            assert_eq!(p.legend, Legend::Right);
            assert!(p.y_range.is_none(), "{file}: y limits come from the data");
        }
        let (_, events) = figs.iter().find(|(n, _)| *n == "events").unwrap();
        assert_fills(file, events, 0.7);
        assert_eq!(events.panels.len(), 2);
        for p in &events.panels {
            assert!(p.log_y, "{file}: inter-event times on a log axis");
            let bound = p
                .ref_lines
                .iter()
                .find(|r| r.horizontal && r.label.starts_with("Theorem 2 bound"))
                .unwrap_or_else(|| panic!("{file}: no Theorem 2 bound drawn"));
            assert!(bound.value > 0.0);
            assert_eq!(
                bound.label.ends_with("(not guaranteed)"),
                !guaranteed,
                "{file}: {}",
                bound.label
            );
        }
    }
}

/// Whether `t` holds a number in the e notation of a computer ("1e-2", "4.629e-3").
fn has_e_notation(t: &str) -> bool {
    let b = t.as_bytes();
    (1..b.len().saturating_sub(1)).any(|i| {
        b[i] == b'e'
            && b[i - 1].is_ascii_digit()
            && (b[i + 1].is_ascii_digit()
                || (b[i + 1] == b'-' && b.get(i + 2).is_some_and(u8::is_ascii_digit)))
    })
}

#[test]
fn report_figures_keep_captions_legends_and_labels_in_their_place() {
    let figs = auxlayer_paper::report::figures(results()).unwrap();
    for (stem, fig) in &figs {
        let lay = auxlayer_plot::layout(fig).unwrap();
        for (k, p) in lay.panels.iter().enumerate() {
            let plot = p.plot.unwrap();
            // A caption below another panel reads as this panel's: nothing over it, and
            // the text above it at least twice as far as its own plot.
            if let (Some(title), true) = (p.title, k > 0) {
                let text = fig.panels[k].title.as_deref().unwrap();
                let over: Vec<&str> = lay
                    .texts
                    .iter()
                    .filter(|t| t.area.overlaps(&title) && t.text != text)
                    .map(|t| t.text.as_str())
                    .collect();
                assert!(
                    over.is_empty(),
                    "{stem} panel {k}: {over:?} over its caption"
                );
                let above = lay
                    .texts
                    .iter()
                    .filter(|t| {
                        t.area.bottom <= title.top + 0.5
                            && t.area.right > title.left
                            && t.area.left < title.right
                    })
                    .map(|t| t.area.bottom)
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!(
                    title.top - above >= 2.0 * (plot.top - title.bottom),
                    "{stem} panel {k}: the caption {text:?} sits nearer the tick labels above than its plot"
                );
            }
            // No legend over data, no label over a stem or a curve.
            if let Some(l) = p.legend {
                let hidden: f64 = p.data.iter().map(|d| l.covered(d)).sum();
                assert_eq!(hidden, 0.0, "{stem} panel {k}: the legend hides data");
            }
            for t in lay.texts.iter().filter(|t| t.area.overlaps(&plot)) {
                let hit: f64 = p.data.iter().map(|d| t.area.covered(d)).sum();
                assert_eq!(hit, 0.0, "{stem} panel {k}: {:?} over the data", t.text);
            }
            // Stems stand apart; where they would merge only their tips are drawn.
            let mut xs: Vec<f64> = p.stems.iter().map(|s| s[0].0).collect();
            xs.sort_by(f64::total_cmp);
            assert!(
                xs.windows(2).all(|w| w[1] - w[0] >= 3.0),
                "{stem} panel {k}: stems merge into an area"
            );
        }
        // Powers of ten, not "1e-2", on the axes; one notation for the seconds of a title.
        for t in &lay.texts {
            let tick = t.text.len() < 12;
            assert!(
                !(tick && has_e_notation(&t.text)),
                "{stem}: tick label {:?}",
                t.text
            );
        }
        for title in fig.panels.iter().filter_map(|p| p.title.as_deref()) {
            let secs: Vec<&str> = title
                .split(' ')
                .collect::<Vec<_>>()
                .windows(2)
                .filter(|w| w[1].starts_with('s') && w[0].starts_with(|c: char| c.is_ascii_digit()))
                .map(|w| w[0])
                .collect();
            let e = secs.iter().filter(|v| v.contains('e')).count();
            assert!(
                e == 0 || e == secs.len(),
                "{stem}: mixed formats in {title:?}"
            );
        }
    }
    let fig = |stem: &str| &figs.iter().find(|(s, _)| s == stem).unwrap().1;
    // Fig. 5: every panel names beta.
    let f5 = auxlayer_plot::layout(fig("fig5-tradeoff")).unwrap();
    let named = f5
        .texts
        .iter()
        .filter(|t| t.text == "inter-layer gain beta [-]")
        .count();
    assert_eq!(named, 3, "each panel of Fig. 5 names its x axis");
    // Fig. 6: in the difference panel each curve is drawn over the wider ones (a wider
    // one deeper), while the legend keeps the gains' order of the panels above.
    let f6 = fig("fig6-static-trigger");
    let gap = &f6.panels[1].series;
    let labels: Vec<_> = gap.iter().map(|s| s.label.as_deref()).collect();
    assert_eq!(
        labels,
        [Some("beta = 1"), Some("beta = 2.5"), Some("beta = 5")]
    );
    for a in gap {
        for b in gap {
            let (sa, sb) = (
                auxlayer_paper::report::spread(&a.y),
                auxlayer_paper::report::spread(&b.y),
            );
            if sa > sb {
                assert!(a.depth > b.depth, "{:?} under {:?}", a.label, b.label);
            }
        }
    }
    // Its cumulative counts read their totals up to the horizon, not to the last event.
    let t_end = *f6.panels[0].series[0].x.last().unwrap();
    for s in &f6.panels[2].series {
        assert_eq!(s.x.last(), Some(&t_end), "{:?} stops early", s.label);
    }
    // Fig. 8: where two protocols' curves could coincide, the first of each pair is drawn
    // wide under the other's dashes (auxiliary under none, W-MSR under ET-W-MSR).
    let f8 = fig("fig8-against-wmsr");
    for p in &f8.panels {
        let w: Vec<u32> = p.series.iter().take(4).map(|s| s.width).collect();
        assert!(w[0] > w[1] && w[2] > w[3], "{w:?}");
    }
}

#[test]
fn distributed_event_plot_draws_the_intervals_its_title_names() {
    use auxlayer::{simulate, Scenario};
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let sc = Scenario::from_path(
        &root.join("scenarios/bench/ring10-distributed.toml"),
        &["t_end=2.0".to_string()],
    )
    .unwrap();
    let run = simulate(&sc);
    let s = auxlayer::metrics::summarize(&sc, &run);
    let figs = auxlayer_paper::figures::run_figures(&sc, &run, &s);
    let (_, events) = figs.iter().find(|(n, _)| *n == "events").unwrap();
    assert_eq!(events.panels.len(), 2);
    for (p, ev) in events
        .panels
        .iter()
        .zip([&s.events.physical, &s.events.auxiliary])
    {
        let drawn = p.series[0].y.iter().copied().fold(f64::INFINITY, f64::min);
        let min = ev.min_interval.unwrap();
        // The smallest stem is the smallest interval the title gives, which is each
        // agent's own (the summary's min_interval).
        assert_eq!(drawn, min, "{:?}", p.title);
        let title = p.title.as_deref().unwrap();
        assert!(
            title.contains(&format!(
                "smallest interval between two sends of one agent {}",
                auxlayer_paper::figures::seconds(min)
            )),
            "{title}"
        );
        assert_eq!(p.series[0].y.len(), ev.count, "one stem per transmission");
    }
}

/// Every "Figure 2" of `text` followed by its gain's number (`2.1`, ...), none bare.
fn figure_2_always_numbered(text: &str) -> bool {
    text.match_indices("Figure 2")
        .chain(text.match_indices("Figures 2"))
        .all(|(i, m)| {
            let rest = &text.as_bytes()[i + m.len()..];
            rest.first() == Some(&b'.') && rest.get(1).is_some_and(u8::is_ascii_digit)
        })
}

/// The figures of the three gains have numbers of their own, the ones the page's
/// captions give them; nowhere is one of them a bare "Figure 2".
#[test]
fn each_gain_s_figure_has_its_own_number_on_the_figure_and_the_page() {
    use auxlayer_paper::report::beta_figure;
    let figs = auxlayer_paper::report::figures(results()).unwrap();
    let page = std::fs::read_to_string(output().join("report.html")).unwrap();
    let mut numbers = Vec::new();
    for (k, b) in auxlayer_paper::paper::BETAS.iter().enumerate() {
        let stem = FIGURES[1 + k];
        let fig = &figs.iter().find(|(s, _)| s == stem).unwrap().1;
        let (n, b) = (beta_figure(k), auxlayer_plot::number(*b));
        assert!(
            fig.title.starts_with(&format!("Figure {n}. beta = {b}:")),
            "{stem}: {}",
            fig.title
        );
        assert!(
            page.contains(&format!("<figcaption>Figure {n}, beta = {b} (")),
            "{stem}: no caption numbered {n}"
        );
        numbers.push(n);
    }
    numbers.sort();
    numbers.dedup();
    assert_eq!(numbers.len(), 3, "{numbers:?}");
    assert!(
        figure_2_always_numbered(&page),
        "a bare Figure 2 in report.html"
    );
    let scenario = std::fs::read_to_string(output().join("scenarios/beta2.5.toml")).unwrap();
    assert!(figure_2_always_numbered(&scenario), "{scenario}");
    assert!(!figure_2_always_numbered("Figure 2, beta = 1"));
}

/// Figure 7's title and its caption on the page write Euler's step one way, the
/// number format of every figure.
#[test]
fn figure_7_s_title_and_caption_write_the_step_alike() {
    let dt = auxlayer_plot::number(auxlayer_paper::paper::DT);
    let figs = auxlayer_paper::report::figures(results()).unwrap();
    let f7 = &figs
        .iter()
        .find(|(s, _)| s == "fig7-integrators")
        .unwrap()
        .1;
    assert!(f7.title.contains(&format!("(dt = {dt})")), "{}", f7.title);
    let page = std::fs::read_to_string(output().join("report.html")).unwrap();
    let caption = page
        .split("<figure id=\"fig7-integrators\">")
        .nth(1)
        .and_then(|f| f.split("<figcaption>").nth(1))
        .and_then(|c| c.split("</figcaption>").next())
        .expect("Figure 7's caption");
    assert!(
        caption.contains(&format!("<code>dt = {dt}</code>")),
        "{caption}"
    );
    assert!(!has_e_notation(caption), "{caption}");
}

/// Figure 3's line at zero, and the zero of Figure 6's differences, say what they are.
#[test]
fn the_zero_lines_of_figures_3_and_6_are_named() {
    use auxlayer_paper::report::{NO_DIFFERENCE, ZERO_ERROR};
    let figs = auxlayer_paper::report::figures(results()).unwrap();
    for (stem, panel, name) in [
        ("fig3-error", 0, ZERO_ERROR),
        ("fig6-static-trigger", 1, NO_DIFFERENCE),
    ] {
        let fig = &figs.iter().find(|(s, _)| s == stem).unwrap().1;
        let lay = auxlayer_plot::layout(fig).unwrap();
        let p = &lay.panels[panel];
        assert_eq!(p.ref_styles.len(), 1, "{stem}: the zero line is drawn");
        assert_eq!(p.unnamed_refs, 0, "{stem}: a line without a name");
        assert!(lay.texts.iter().any(|t| t.text == name), "{stem}: {name:?}");
    }
}

/// `steady-state.csv` holds one value a cell: a column `x*_i` per agent, whose mean is
/// the table's mean of x*.
#[test]
fn the_steady_state_csv_has_a_column_per_agent() {
    let (header, rows) = csv(&output().join("steady-state.csv"));
    let cols: Vec<usize> = (1..=5)
        .map(|i| column(&header, &format!("x*_{i}")))
        .collect();
    assert!(!header.iter().any(|h| h == "x*"), "{header:?}");
    let mean = column(&header, "mean of x* (continuous coupling)");
    assert_eq!(rows.len(), 4, "{rows:?}");
    for r in &rows {
        let xs: Vec<f64> = cols.iter().map(|&c| r[c].parse().unwrap()).collect();
        let m: f64 = r[mean].parse().unwrap();
        let got = xs.iter().sum::<f64>() / 5.0;
        assert!((got - m).abs() <= 1e-5 * m.abs().max(1.0), "{r:?}");
    }
}

/// A Nelder-Mead budget too small for its first simplex refines nothing: refused, naming
/// what it takes; a search that stops before its budget counts the runs it made.
#[test]
fn calibrate_refuses_a_refine_budget_that_refines_nothing() {
    let out = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .args([
            "calibrate",
            "--samples",
            "2",
            "--refine",
            "10",
            "--starts",
            "1",
        ])
        .args(["--t-end", "2", "--out"])
        .arg(out.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--refine 10: Nelder-Mead's first simplex takes 19 evaluations")
            && err.contains("give 0 (the random search alone) or more than 19"),
        "{err}"
    );
}
