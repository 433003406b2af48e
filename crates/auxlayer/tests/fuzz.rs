//! A fuzz target over scenario files: mutated TOML text (lines dropped, duplicated or cut,
//! characters replaced, numbers swapped for extreme values) and `--set` overrides of any
//! known key with values of every type, through parsing, validation, the theorems'
//! conditions, a simulation bounded in wall time and steps, and the summary.
//!
//! Whatever the input: no panic, no hang, no unbounded allocation (the size limits are
//! checked before anything is allocated), an error that is a bounded, non-empty message,
//! and a run that completes only with finite numbers (a non-finite value ends it with a
//! diagnosis instead).
//!
//! The seed and the number of cases are fixed, so CI runs the same inputs each time, in
//! about a minute; `AUXLAYER_FUZZ_CASES` and `AUXLAYER_FUZZ_SEED` run a longer or
//! different campaign, e.g.
//! `AUXLAYER_FUZZ_CASES=20000 AUXLAYER_FUZZ_SEED=$RANDOM cargo test --release -p auxlayer --test fuzz`.

mod common;

use auxlayer::metrics::summarize;
use auxlayer::scenario::parse_file;
use auxlayer::{simulate, theory, Scenario};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Inputs that were accepted and simulated, and all inputs, per test.
static SIMULATED: [AtomicUsize; 3] = [
    AtomicUsize::new(0),
    AtomicUsize::new(0),
    AtomicUsize::new(0),
];
static TRIED: [AtomicUsize; 3] = [
    AtomicUsize::new(0),
    AtomicUsize::new(0),
    AtomicUsize::new(0),
];

/// The scenario files the mutations start from.
fn seeds() -> Vec<String> {
    read(&[
        "paper-simulation.toml",
        "paper-robots-attack.toml",
        "bench/ring10-distributed.toml",
        "paper/beta5.toml",
    ])
}

/// The seeds and the comparisons with attacks given per link (`byzantine`, `dos`,
/// `replay`), for the mutated text: their sections are long lists of links and times
/// tied to the horizon, which most overrides of a key break.
fn text_seeds() -> Vec<String> {
    let mut v = seeds();
    v.extend(read(&[
        "compare/ring10-byzantine.toml",
        "compare/ring10-dos.toml",
        "compare/ring10-replay.toml",
    ]));
    v
}

fn read(files: &[&str]) -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    files
        .iter()
        .map(|f| std::fs::read_to_string(root.join(f)).expect("a shipped scenario"))
        .collect()
}

/// Keys a user may set (every section and most keys of every kind).
const KEYS: &[&str] = &[
    "name",
    "t_end",
    "physical",
    "physical.edges",
    "physical.graph",
    "physical.pinned",
    "physical.leader",
    "physical.initial",
    "auxiliary.beta",
    "auxiliary.design",
    "auxiliary.initial",
    "auxiliary.weights",
    "auxiliary.graph",
    "auxiliary.H",
    "auxiliary.K",
    "auxiliary.G",
    "attack",
    "attack.kind",
    "attack.target",
    "attack.d",
    "attack.amplitude",
    "attack.omega",
    "attack.period",
    "attack.seed",
    "attack.frequency",
    "attack.phase",
    "attack.bound",
    "attack.links",
    "trigger",
    "trigger.kind",
    "trigger.c1",
    "trigger.c2",
    "trigger.c3",
    "trigger.sigma1",
    "trigger.sigma2",
    "trigger.omega",
    "trigger.mu",
    "trigger.eps",
    "trigger.attack_bound",
    "trigger.kappa",
    "trigger.h",
    "trigger.norm",
    "trigger.split",
    "trigger.eta0",
    "trigger.nu0",
    "dynamics",
    "dynamics.kind",
    "dynamics.radii",
    "solver",
    "solver.method",
    "solver.rtol",
    "solver.atol",
    "solver.dt",
    "solver.record_dt",
    "solver.max_events",
    "solver.min_interval",
    "solver.divergence_limit",
    "solver.event_rtol",
    "solver.kernel",
    "solver.agent_events",
    "solver.max_breakpoints",
    "dynamics.max_speed",
    "dynamics.max_turn_rate",
    "hardware.controller_rate",
    "hardware.measurement_noise",
    "hardware.delay",
    "hardware.events",
    "output.agents",
    "output.record_events",
    "output.events",
    "output.max_bytes",
    "physical.max_agents",
    "protocol",
    "protocol.kind",
    "protocol.f",
    "protocol.c0",
    "protocol.c1",
    "protocol.alpha",
];

/// Values of every TOML type, with the extremes that broke earlier versions.
const VALUES: &[&str] = &[
    "0",
    "1",
    "-1",
    "0.5",
    "2.5",
    "1e-300",
    "1e-9",
    "1e154",
    "1e300",
    "-1e300",
    "1e160",
    "nan",
    "inf",
    "-inf",
    "4294967296",
    "9223372036854775807",
    "\"\"",
    "\"x\"",
    "\"dynamic\"",
    "\"static\"",
    "\"periodic\"",
    "\"distributed\"",
    "\"continuous\"",
    "\"sinusoid\"",
    "\"bounded-random\"",
    "\"links\"",
    "[{ from = 1, to = 2, bias = 0.0, amplitude = 1e8, frequency = 1e3, phase = 0.0 }]",
    "\"constant\"",
    "\"w-msr\"",
    "\"et-w-msr\"",
    "\"none\"",
    "\"auxiliary\"",
    "\"ramp\"",
    "\"byzantine\"",
    "\"dos\"",
    "\"replay\"",
    "\"euler\"",
    "\"graph\"",
    "\"explicit\"",
    "\"unicycle\"",
    "\"ticks\"",
    "true",
    "[]",
    "[1, 2]",
    "[1.0, 1e300, 1.0]",
    "[[1, 9]]",
    "[[1, 2], [2, 3]]",
    "[[0, 0, 0], [0, 0, 0], [0, 0, 0]]",
    "{}",
    "{ kind = \"ring\", agents = 7 }",
    "{ kind = \"complete\", agents = 11 }",
    "{ kind = \"star\", agents = 42 }",
    "{ kind = \"ring\", agents = 1000000000 }",
    "{ kind = \"uniform\", low = -1.0, high = 1.0, seed = 3 }",
    "{ kind = \"uniform\", low = 1.0, high = -1.0, seed = 3 }",
];

/// Ordinary values, so that many mutated inputs are valid and reach the simulator.
const SANE: &[&str] = &[
    "0.001", "0.01", "0.04", "0.1", "0.3", "0.5", "1.0", "1.5", "2.0", "3", "5.0", "8",
];

/// A value: mostly an ordinary number, else one of every type and extreme.
fn value() -> impl Strategy<Value = &'static str> {
    prop_oneof![
        3 => (0..SANE.len()).prop_map(|i| SANE[i]),
        2 => (0..VALUES.len()).prop_map(|i| VALUES[i]),
    ]
}

/// Characters a replacement draws from.
const CHARS: &[u8] = b"[]{}=\",.-+e0123456789 \n\r\t#'ax_";

/// One mutation of a scenario's text.
#[derive(Debug, Clone)]
enum Edit {
    DropLine(usize),
    DuplicateLine(usize),
    Cut(usize),
    Replace(usize, u8),
    Number(usize, &'static str),
}

fn apply(text: &str, edit: &Edit) -> String {
    let lines: Vec<&str> = text.split('\n').collect();
    match *edit {
        Edit::DropLine(i) => {
            let i = i % lines.len();
            lines
                .iter()
                .enumerate()
                .filter(|(k, _)| *k != i)
                .map(|(_, l)| *l)
                .collect::<Vec<_>>()
                .join("\n")
        }
        Edit::DuplicateLine(i) => {
            let i = i % lines.len();
            let mut out = lines.clone();
            out.insert(i, lines[i]);
            out.join("\n")
        }
        Edit::Cut(at) => {
            let at = at % (text.len() + 1);
            text.get(..at).unwrap_or(text).to_string()
        }
        Edit::Replace(at, c) => {
            let mut b = text.as_bytes().to_vec();
            let at = at % b.len();
            b[at] = CHARS[c as usize % CHARS.len()];
            String::from_utf8_lossy(&b).into_owned()
        }
        Edit::Number(which, value) => {
            // The `which`-th number of the text becomes an extreme value.
            let starts: Vec<usize> = text
                .char_indices()
                .filter(|&(i, c)| {
                    c.is_ascii_digit()
                        && text[..i]
                            .chars()
                            .last()
                            .is_none_or(|p| !p.is_ascii_alphanumeric() && p != '.' && p != '_')
                })
                .map(|(i, _)| i)
                .collect();
            if starts.is_empty() {
                return text.to_string();
            }
            let s = starts[which % starts.len()];
            let e = text[s..]
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '+'))
                .map_or(text.len(), |k| s + k);
            format!("{}{value}{}", &text[..s], &text[e..])
        }
    }
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        1 => any::<usize>().prop_map(Edit::DropLine),
        1 => any::<usize>().prop_map(Edit::DuplicateLine),
        1 => any::<usize>().prop_map(Edit::Cut),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(a, c)| Edit::Replace(a, c)),
        4 => (any::<usize>(), value()).prop_map(|(a, v)| Edit::Number(a, v)),
    ]
}

/// The longest error message accepted: a message lists the first few of many problems,
/// never all of them.
const MAX_MESSAGE: usize = 4000;

/// Bounds on each simulation so that the campaign's time is bounded: wall time and
/// steps (added after the fuzzed overrides, so they apply whatever those set, unless
/// the fuzzed input replaced `[solver]` by something that is not a table).
const BOUNDS: [&str; 2] = ["solver.max_wall_s=0.5", "solver.max_steps=200000"];

fn check_input(which: usize, text: &str, overrides: &[String]) -> Result<(), TestCaseError> {
    TRIED[which].fetch_add(1, Ordering::Relaxed);
    let mut ov = overrides.to_vec();
    ov.extend(BOUNDS.iter().map(|s| s.to_string()));
    let sc = match parse_file(text, Path::new("fuzz.toml"), &ov)
        .and_then(|f| Scenario::from_file(f, "fuzz"))
    {
        Ok(sc) => sc,
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(!msg.trim().is_empty(), "empty error for {overrides:?}");
            prop_assert!(
                msg.len() <= MAX_MESSAGE,
                "an error of {} bytes for {overrides:?}: {}...",
                msg.len(),
                &msg[..200]
            );
            return Ok(());
        }
    };
    // The theorems' conditions and bounds, as `check` shows them.
    let conditions = theory::conditions(&sc, None);
    prop_assert!(!conditions.is_empty());
    SIMULATED[which].fetch_add(1, Ordering::Relaxed);
    let run = simulate(&sc);
    let summary = summarize(&sc, &run);
    let json = serde_json::to_value(&summary).expect("the summary serializes");
    if run.termination.completed() {
        let finite = |v: &serde_json::Value| v.as_f64().is_some_and(f64::is_finite);
        for key in ["max_norm", "mean_norm"] {
            prop_assert!(
                finite(&json["attack"][key]),
                "attack.{key}: {}",
                json["attack"][key]
            );
        }
        for key in ["observed_max_dx", "observed_max_dz"] {
            prop_assert!(
                finite(&json["bounds"][key]),
                "bounds.{key}: {}",
                json["bounds"][key]
            );
        }
        for v in run.y_final.iter() {
            prop_assert!(v.is_finite(), "a completed run ended with {v}");
        }
        prop_assert!(finite(&json["final"]["x_avg"]));
    } else {
        prop_assert!(!run.termination.describe().is_empty());
    }
    Ok(())
}

/// The dotted keys of a scenario's values (`trigger.c1`, `physical.initial`, ...).
fn dotted_keys(text: &str) -> Vec<String> {
    fn walk(prefix: &str, t: &toml::Table, out: &mut Vec<String>) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(inner) => walk(&key, inner, out),
                _ => out.push(key),
            }
        }
    }
    let mut out = Vec::new();
    walk(
        "",
        &text
            .parse::<toml::Table>()
            .expect("a shipped scenario parses"),
        &mut out,
    );
    out
}

fn config() -> Config {
    let var = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
    Config {
        cases: var("AUXLAYER_FUZZ_CASES").unwrap_or(300) as u32,
        rng_seed: RngSeed::Fixed(var("AUXLAYER_FUZZ_SEED").unwrap_or(20261216)),
        failure_persistence: None,
        ..Config::default()
    }
}

#[test]
fn mutated_scenario_text_never_panics_hangs_or_completes_with_non_finite_numbers() {
    let seeds = text_seeds();
    let n = seeds.len();
    let strategy = (0..n, prop::collection::vec(edit(), 1..3));
    TestRunner::new(config())
        .run(&strategy, |(k, edits)| {
            let text = edits.iter().fold(seeds[k].clone(), |t, e| apply(&t, e));
            check_input(0, &text, &[])
        })
        .unwrap();
    reaches_the_simulator(0);
}

/// A campaign whose inputs are all rejected tests only the parser: at least a fifth of
/// the mutated inputs must be valid scenarios that are simulated.
fn reaches_the_simulator(which: usize) {
    let (s, t) = (
        SIMULATED[which].load(Ordering::Relaxed),
        TRIED[which].load(Ordering::Relaxed),
    );
    eprintln!("{s} of {t} inputs were valid and simulated");
    assert!(5 * s >= t, "only {s} of {t} inputs reached the simulator");
}

#[test]
fn overrides_of_any_key_with_any_value_never_panic_hang_or_complete_with_non_finite_numbers() {
    let seeds = seeds();
    let n = seeds.len();
    // Keys of the seed itself (most overrides then apply), or any known key.
    let own: Vec<Vec<String>> = seeds.iter().map(|t| dotted_keys(t)).collect();
    let set = (any::<usize>(), 0..KEYS.len(), any::<bool>(), value());
    let strategy = (0..n, prop::collection::vec(set, 1..3));
    TestRunner::new(config())
        .run(&strategy, |(k, sets)| {
            let overrides: Vec<String> = sets
                .iter()
                .map(|&(i, j, mine, v)| {
                    let key = if mine {
                        &own[k][i % own[k].len()]
                    } else {
                        KEYS[j]
                    };
                    format!("{key}={v}")
                })
                .collect();
            check_input(1, &seeds[k], &overrides)
        })
        .unwrap();
    reaches_the_simulator(1);
}

/// The scenarios of `scenarios/compare/` (single-layer protocols, attacks on links).
fn protocol_seeds() -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/compare");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("scenarios/compare")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
        .iter()
        .map(|f| std::fs::read_to_string(f).expect("a shipped scenario"))
        .collect()
}

/// As [`check_input`], with the scenario run under each protocol as `compare` runs it:
/// no panic, an error that is a bounded message, and a completed run with a finite
/// tracking error.
fn check_protocols(text: &str, overrides: &[String]) -> Result<(), TestCaseError> {
    TRIED[2].fetch_add(1, Ordering::Relaxed);
    let mut ov = overrides.to_vec();
    ov.extend(BOUNDS.iter().map(|s| s.to_string()));
    let sc = match parse_file(text, Path::new("fuzz.toml"), &ov)
        .and_then(|f| Scenario::from_file(f, "fuzz"))
    {
        Ok(sc) => sc,
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(!msg.trim().is_empty());
            prop_assert!(msg.len() <= MAX_MESSAGE, "an error of {} bytes", msg.len());
            return Ok(());
        }
    };
    SIMULATED[2].fetch_add(1, Ordering::Relaxed);
    for kind in ["none", "w-msr", "et-w-msr"] {
        match auxlayer::compare::run_protocol(&sc, kind, 0.05) {
            Err(e) => prop_assert!(!e.to_string().trim().is_empty()),
            Ok(o) => {
                if o.termination.completed() {
                    prop_assert!(
                        o.final_error.is_finite(),
                        "{kind}: a completed run with final error {}",
                        o.final_error
                    );
                    prop_assert!(
                        o.error.iter().all(|e| e.is_finite()),
                        "{kind}: non-finite error"
                    );
                } else {
                    prop_assert!(!o.termination.describe().is_empty());
                }
            }
        }
    }
    Ok(())
}

#[test]
fn the_protocols_under_any_override_never_panic_hang_or_complete_with_non_finite_numbers() {
    let seeds = protocol_seeds();
    let n = seeds.len();
    let own: Vec<Vec<String>> = seeds.iter().map(|t| dotted_keys(t)).collect();
    let set = (any::<usize>(), 0..KEYS.len(), any::<bool>(), value());
    let strategy = (
        0..n,
        prop::collection::vec(set, 0..3),
        prop::collection::vec(edit(), 0..2),
    );
    let mut cfg = config();
    // Each case runs three protocols: a third of the cases of the other campaigns.
    cfg.cases = (cfg.cases / 3).max(1);
    TestRunner::new(cfg)
        .run(&strategy, |(k, sets, edits)| {
            let text = edits.iter().fold(seeds[k].clone(), |t, e| apply(&t, e));
            let overrides: Vec<String> = sets
                .iter()
                .map(|&(i, j, mine, v)| {
                    let key = if mine {
                        &own[k][i % own[k].len()]
                    } else {
                        KEYS[j]
                    };
                    format!("{key}={v}")
                })
                .collect();
            check_protocols(&text, &overrides)
        })
        .unwrap();
    reaches_the_simulator(2);
}
