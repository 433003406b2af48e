//! Every call this crate makes into the `auxlayer` library (and `auxlayer-paper`'s `reproduce`),
//! in one place. The rest of the crate sees only the owned, plain types below, so a
//! change of the library's API is adapted here alone.
//!
//! Library items used: `scenario::parse_file`, `Scenario::from_file`, `Scenario::{name,
//! agents, dynamics.extra_names, file}`, `simulate`, `Run::{trajectory, events}`,
//! `metrics::summarize`, `theory::design_report`, `output::trajectory_header`, `Error`
//! and its variants; from `auxlayer-paper`, `reproduce::reproduce` with `reproduce::Options`
//! and `Silent` (no progress is shown).

use auxlayer::scenario::{parse_file, Scenario, ScenarioFile};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// What went wrong, sorted into the Python exceptions it becomes; `message` is the
/// library's own (what the CLI prints).
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// A scenario key is missing, unknown or has a bad value.
    Scenario {
        /// The message.
        message: String,
        /// The dotted scenario key, where known.
        key: Option<String>,
        /// The offending value, where known.
        value: Option<String>,
        /// What the key accepts, where known.
        expected: Option<String>,
    },
    /// The design fails a hard requirement (a matrix not Hurwitz, singular, not positive,
    /// Lemma 1).
    Design {
        /// The message.
        message: String,
    },
    /// A file could not be read or written.
    Io {
        /// The message.
        message: String,
    },
    /// Anything else (the CLI's `reproduce`).
    Other {
        /// The message.
        message: String,
    },
}

/// A library message as Python says it: the library names an override as the command
/// line writes it (`--set KEY=...`); from Python it is a key of the overrides.
fn in_python_terms(message: &str) -> String {
    const SET: &str = " (set on the command line with --set ";
    let mut m = message.to_string();
    if let Some(i) = m.find(SET) {
        let rest = &m[i + SET.len()..];
        if let Some(end) = rest.find("=...)") {
            let key = rest[..end].to_string();
            m.replace_range(
                i..i + SET.len() + end + "=...)".len(),
                &format!(" (set in the overrides as \"{key}\")"),
            );
        }
    }
    m.replace("(note: --set ", "(note: the override ").replace(
        "give the section whole, e.g. --set '",
        "give the section whole in the overrides, e.g. '",
    )
}

/// The text of the leading `` `key`: `` of a message and the rest, if it starts so.
fn leading_key(message: &str) -> Option<(String, String)> {
    let rest = message.strip_prefix('`')?;
    let (key, tail) = rest.split_once('`')?;
    // `` `key` = value: what was expected`` (an unknown key gives its value).
    let tail = match tail.strip_prefix(" = ") {
        Some(r) => r.split_once(": ").map_or(r, |(_, t)| t),
        None => tail,
    };
    let tail = tail.strip_prefix(':').unwrap_or(tail).trim_start();
    Some((key.to_string(), tail.to_string()))
}

/// What a parser message says was expected, without what was found: `one of `beta`,
/// ...` of "unknown field `betta`, expected one of `beta`, ...", `a number` of "invalid
/// type: string "abc", expected a number"; a message of another form is kept whole.
fn expectation(message: &str) -> String {
    let found_first = [
        "unknown field ",
        "unknown kind ",
        "invalid type: ",
        "unknown variant ",
        "invalid value: ",
    ];
    if found_first.iter().any(|p| message.starts_with(p)) {
        for sep in [", expected ", ": expected "] {
            if let Some(i) = message.find(sep) {
                return message[i + sep.len()..].to_string();
            }
        }
    }
    message
        .strip_prefix("expected ")
        .unwrap_or(message)
        .to_string()
}

/// Sorts a library error; `overrides` name the value of a key set by an override.
fn failure(e: auxlayer::Error, overrides: &[String]) -> Failure {
    use auxlayer::Error as E;
    let message = in_python_terms(&e.to_string());
    let scenario = |key: &str, value: String, expected: &str| Failure::Scenario {
        message: message.clone(),
        key: Some(key.to_string()),
        value: Some(value),
        expected: Some(expected.to_string()),
    };
    // The message names the file (`Error::InFile`); the kind of failure is the inner
    // error's.
    match e.without_file() {
        E::Invalid {
            field,
            value,
            expected,
        } => scenario(field, value.clone(), expected),
        E::SelfLoop { field, agent } => scenario(
            field,
            format!("[{agent}, {agent}]"),
            "edges between two different agents",
        ),
        E::DuplicateEdge { field, a, b } => {
            scenario(field, format!("[{a}, {b}]"), "every undirected edge once")
        }
        E::AgentOutOfRange { field, agent, n } => scenario(
            field,
            agent.to_string(),
            &format!("an agent numbered 1..={n}"),
        ),
        E::Disconnected {
            field,
            unreachable,
            count,
        } => scenario(
            field,
            format!("{count} unreachable, the first {unreachable:?}"),
            "a connected graph",
        ),
        E::EdgeBeyondAgents { field, a, b, .. } => scenario(
            field,
            format!("[{a}, {b}]"),
            "edges between existing agents",
        ),
        E::NoPinned { field } => scenario(
            field,
            "[]".into(),
            "at least one agent that hears the leader",
        ),
        E::NotHurwitz { .. }
        | E::Singular { .. }
        | E::Lemma1 { .. }
        | E::NotPositive { .. }
        | E::Undecided { .. } => Failure::Design { message },
        E::Parse { message: inner, .. } => {
            // What was expected, in Python's terms and without the note on where the
            // key was set (the message keeps it).
            let expected_of = |rest: &str| {
                let r = in_python_terms(rest);
                let r = match r.find(" (set in the overrides as ") {
                    Some(i) => r[..i].to_string(),
                    None => r,
                };
                expectation(&r)
            };
            let (key, expected) = match leading_key(inner) {
                Some((k, rest)) => (Some(k), Some(expected_of(&rest))),
                None => (None, None),
            };
            // The value of the key when an override set it (or set its section).
            let value = key.as_ref().and_then(|k| {
                overrides.iter().rev().find_map(|o| {
                    let (ok, ov) = o.split_once('=')?;
                    let ok = ok.trim();
                    (ok == k
                        || k.starts_with(&format!("{ok}."))
                        || ok.starts_with(&format!("{k}.")))
                    .then(|| ov.trim().to_string())
                })
            });
            Failure::Scenario {
                message,
                key,
                value,
                expected,
            }
        }
        E::Io { .. } => Failure::Io { message },
        // Variants added later are reported with their message.
        #[allow(unreachable_patterns)]
        _ => Failure::Other { message },
    }
}

/// Where a scenario comes from: its text, a path for messages, the name used when the
/// file has none, and the `key=value` overrides (TOML values, as the CLI's `--set`).
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    /// The scenario text (TOML).
    pub text: String,
    /// The path named in messages.
    pub origin: PathBuf,
    /// The name when the file has no `name`.
    pub default_name: String,
    /// Overrides, applied in order.
    pub overrides: Vec<String>,
}

impl Source {
    /// Reads a scenario file (named after its stem, as `auxlayer run` does).
    pub fn from_path(path: &Path) -> Result<Source, Failure> {
        // The library's message for a file it cannot read (as `Scenario::from_path`),
        // raised as an I/O error rather than a scenario error.
        let text = std::fs::read_to_string(path).map_err(|e| Failure::Io {
            message: auxlayer::Error::Parse {
                path: path.to_path_buf(),
                message: format!("cannot read: {e}"),
            }
            .to_string(),
        })?;
        let default_name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Ok(Source {
            text,
            origin: path.to_path_buf(),
            default_name,
            overrides: Vec::new(),
        })
    }

    /// The same source with more overrides after its own.
    pub fn with_overrides(&self, more: &[String]) -> Source {
        let mut s = self.clone();
        s.overrides.extend(more.iter().cloned());
        s
    }

    fn file(&self) -> Result<ScenarioFile, Failure> {
        parse_file(&self.text, &self.origin, &self.overrides)
            .map_err(|e| failure(e, &self.overrides))
    }

    /// Parses, overrides and validates (what `auxlayer run` does before simulating).
    pub fn load(&self) -> Result<Loaded, Failure> {
        let file = self.file()?;
        let sc = Scenario::from_file(file, &self.default_name)
            .map_err(|e| failure(e.in_file(&self.origin, &self.overrides), &self.overrides))?;
        Ok(Loaded { sc })
    }
}

/// Converts a JSON object (a scenario as nested tables) into scenario TOML text.
pub fn toml_from_json(json: &str) -> Result<String, Failure> {
    let bad = |message: String| Failure::Scenario {
        message,
        key: None,
        value: None,
        expected: None,
    };
    let value: toml::Value = serde_json::from_str(json)
        .map_err(|e| bad(format!("the scenario is not a table of TOML values: {e}")))?;
    toml::to_string(&value).map_err(|e| bad(format!("the scenario cannot be written as TOML: {e}")))
}

/// A validated scenario.
#[derive(Debug)]
pub struct Loaded {
    sc: Scenario,
}

/// What one run gives back, as plain data.
#[derive(Debug, Clone, PartialEq)]
pub struct RunData {
    /// `summary.json`'s content.
    pub summary_json: String,
    /// Column names of the trajectory (`t, x1..xN, z1..zN, eta, nu, [extra], d_norm`).
    pub columns: Vec<String>,
    /// Recorded rows.
    pub rows: usize,
    /// The trajectory, row-major, `rows x columns.len()`.
    pub trajectory: Vec<f64>,
    /// Event times.
    pub event_t: Vec<f64>,
    /// Event layers (`physical`, `auxiliary`).
    pub event_layer: Vec<&'static str>,
    /// Event agents (1-based; 0 for a layer-wide rule).
    pub event_agent: Vec<u32>,
    /// Wall time of the simulation alone, seconds.
    pub solve_s: f64,
    /// The mean of every agent's state `x_avg` at each row (every agent, also when only
    /// some are recorded; `auxlayer::metrics::x_avg`); empty for a single-layer run.
    pub x_avg: Vec<f64>,
}

impl Loaded {
    /// The scenario's name.
    pub fn name(&self) -> &str {
        &self.sc.name
    }

    /// Agents per layer.
    pub fn agents(&self) -> usize {
        self.sc.agents()
    }

    /// The effective scenario (after overrides) as TOML, with its name written in, so
    /// that it loads alone into the same scenario.
    pub fn to_toml(&self) -> String {
        let mut f = self.sc.file.clone();
        f.name = Some(self.sc.name.clone());
        toml::to_string(&f).expect("a scenario file serializes")
    }

    /// `auxlayer check --json`'s content.
    pub fn check_json(&self) -> String {
        let report = auxlayer::theory::design_report(&self.sc);
        let mut v = serde_json::to_value(&report).expect("the design report serializes");
        let graph = auxlayer::robustness::graph_report(&self.sc);
        v["graph"] = serde_json::to_value(&graph).expect("the graph report serializes");
        v.to_string()
    }

    /// Simulates and summarizes (a single-layer protocol as `auxlayer run` writes it:
    /// columns `t, x1..xN, [extra], tracking_error, d_norm`).
    pub fn run(&self) -> RunData {
        self.run_kept().0
    }

    /// Simulates; returns the run's data and the run itself (for [`Loaded::write_mcap`]).
    pub fn run_kept(&self) -> (RunData, KeptRun) {
        let sc = &self.sc;
        if let Some(p) = sc.protocol.single() {
            return (single_run(sc, p.as_ref()), KeptRun(None));
        }
        let run = auxlayer::simulate(sc);
        let solve_s = run.stats.solve_s;
        let summary = auxlayer::metrics::summarize(sc, &run);
        let (columns, keep) = auxlayer::output::trajectory_columns(sc, &run);
        let tr = &run.trajectory;
        let width = columns.len();
        let mut trajectory = Vec::with_capacity(tr.t.len() * width);
        for ((t, y), d) in tr.t.iter().zip(&tr.y).zip(&tr.d_norm) {
            trajectory.push(*t);
            trajectory.extend(keep.iter().map(|&k| y[k]));
            trajectory.push(*d);
        }
        debug_assert_eq!(trajectory.len(), tr.t.len() * width);
        let data = RunData {
            summary_json: serde_json::to_string(&summary).expect("the summary serializes"),
            columns,
            rows: tr.t.len(),
            trajectory,
            event_t: run.events.iter().map(|e| e.t).collect(),
            event_layer: run.events.iter().map(|e| e.layer.name()).collect(),
            event_agent: run
                .events
                .iter()
                .map(|e| e.agent.map_or(0, |a| a.get()))
                .collect(),
            solve_s,
            x_avg: auxlayer::metrics::x_avg(sc, &run),
        };
        (data, KeptRun(Some(run)))
    }

    /// Writes a run of this scenario as an MCAP recording (the topics of `auxlayer run
    /// --mcap`, log times the UNIX epoch plus the run time).
    pub fn write_mcap(&self, kept: &KeptRun, path: &Path) -> Result<(), Failure> {
        let Some(run) = &kept.0 else {
            return Err(Failure::Other {
                message: format!(
                    "MCAP recordings are written for the auxiliary layer's runs; protocol.kind = \"{}\" has none yet",
                    self.sc.protocol.kind
                ),
            });
        };
        let events = auxlayer_ros::number_events(run);
        let extra = auxlayer_ros::RunMessages {
            events: &events,
            clock: auxlayer_ros::LogClock::Epoch,
        };
        auxlayer_ros::write_run(path, &self.sc, run, extra).map_err(|e| match e {
            auxlayer_ros::RecordError::Io { .. } => Failure::Io {
                message: e.to_string(),
            },
            _ => Failure::Other {
                message: e.to_string(),
            },
        })
    }
}

fn single_run(sc: &Scenario, p: &dyn auxlayer_core::protocol::Protocol) -> RunData {
    let run = auxlayer::single::simulate_single(sc, p);
    let summary = auxlayer::single::SingleSummary::of(sc, &run);
    let mut columns = vec!["t".to_string()];
    columns.extend(run.agents.iter().map(|i| format!("x{}", i + 1)));
    columns.extend(sc.dynamics.extra_names());
    columns.extend(["tracking_error".to_string(), "d_norm".to_string()]);
    let mut trajectory = Vec::with_capacity(run.t.len() * columns.len());
    for (k, t) in run.t.iter().enumerate() {
        trajectory.push(*t);
        trajectory.extend_from_slice(&run.rows[k]);
        trajectory.push(run.tracking[k]);
        trajectory.push(run.d_norm[k]);
    }
    RunData {
        summary_json: serde_json::to_string(&summary).expect("the summary serializes"),
        columns,
        rows: run.t.len(),
        trajectory,
        event_t: run.events.iter().map(|e| e.0).collect(),
        event_layer: run.events.iter().map(|_| "physical").collect(),
        event_agent: run.events.iter().map(|e| e.1 as u32 + 1).collect(),
        solve_s: run.stats.solve_s,
        x_avg: Vec::new(),
    }
}

/// `auxlayer compare`'s table of `base` under each protocol of `kinds`: JSON text, a
/// list of one object per protocol.
pub fn compare(base: &Source, kinds: &[String], band: f64) -> Result<String, Failure> {
    let loaded = base.load()?;
    let out = auxlayer::compare::compare(&loaded.sc, kinds, band)
        .map_err(|e| failure(e, &base.overrides))?;
    Ok(serde_json::to_string(&out).expect("the comparison serializes"))
}

/// A simulated run, kept for writing it out later (`None`: a single-layer protocol's
/// run, which has no MCAP recording yet).
#[derive(Debug)]
pub struct KeptRun(Option<auxlayer::Run>);

/// Runs `base` with each set of extra overrides, in parallel on rayon's pool; returns
/// each run's `summary.json` content in the order of `sets`.
pub fn sweep(base: &Source, sets: &[Vec<String>]) -> Result<Vec<String>, Failure> {
    sets.par_iter()
        .map(|set| {
            let sc = base.with_overrides(set).load()?;
            let run = auxlayer::simulate(&sc.sc);
            let summary = auxlayer::metrics::summarize(&sc.sc, &run);
            Ok(serde_json::to_string(&summary).expect("the summary serializes"))
        })
        .collect()
}

/// How `reproduce` ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reproduced {
    /// Every run completed.
    Completed,
    /// Some run stopped early (the CLI's exit status 3); everything was still written.
    SomeStoppedEarly,
}

/// `auxlayer reproduce --out OUT --sweep-points N [--scenarios DIR]`.
pub fn reproduce(
    out: &Path,
    sweep_points: usize,
    scenarios: Option<&Path>,
) -> Result<Reproduced, Failure> {
    let opts = auxlayer_paper::reproduce::Options {
        out: out.to_path_buf(),
        sweep_points,
        scenarios: scenarios.map(Path::to_path_buf),
    };
    match auxlayer_paper::reproduce::reproduce(&opts, &auxlayer_paper::Silent) {
        Ok(r) if r.stopped_early().is_empty() => Ok(Reproduced::Completed),
        Ok(_) => Ok(Reproduced::SomeStoppedEarly),
        Err(e) => Err(Failure::Other {
            message: error_chain(&e),
        }),
    }
}

/// An error and its sources, `outer: inner: ...` (what the CLI prints after `error:`).
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut source = e.source();
    while let Some(inner) = source {
        s.push_str(": ");
        s.push_str(&inner.to_string());
        source = inner.source();
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Source {
        Source::from_path(Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/paper-simulation.toml"
        )))
        .unwrap()
    }

    #[test]
    fn an_invalid_value_names_its_key_value_and_expectation() {
        let err = paper()
            .with_overrides(&["trigger.c1=-1.0".into()])
            .load()
            .unwrap_err();
        match err {
            Failure::Scenario {
                key,
                value,
                expected,
                message,
            } => {
                assert_eq!(key.as_deref(), Some("trigger.c1"));
                assert_eq!(value.as_deref(), Some("-1"));
                assert!(expected.is_some());
                // The message names the file, then the key, as the CLI's does, and the
                // override that gave the value, in Python's terms.
                assert!(
                    message.ends_with(
                        ".toml: `trigger.c1` = -1: expected a positive number (set in the overrides as \"trigger.c1\")"
                    ),
                    "{message}"
                );
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn an_unknown_key_set_by_an_override_names_it() {
        let err = paper()
            .with_overrides(&["auxiliary.betta=2.0".into()])
            .load()
            .unwrap_err();
        match err {
            Failure::Scenario {
                key,
                value,
                message,
                expected,
            } => {
                let expected = expected.unwrap();
                assert!(expected.starts_with("one of `beta`, "), "{expected}");
                assert!(expected.ends_with("a misspelling of `beta`?"), "{expected}");
                assert!(
                    !expected.contains("--set") && !expected.contains("command line"),
                    "{expected}"
                );
                assert!(!expected.contains("set in the overrides"), "{expected}");
                assert_eq!(key.as_deref(), Some("auxiliary.betta"));
                assert_eq!(value.as_deref(), Some("2.0"));
                // In Python's terms: a key of the overrides, not a command-line flag.
                assert!(
                    message.contains("(set in the overrides as \"auxiliary.betta\")"),
                    "{message}"
                );
                assert!(!message.contains("--set") && !message.contains("command line"));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn expected_is_what_the_key_takes_without_what_was_found() {
        for (ov, key, expected) in [
            ("trigger.c1=\"abc\"", "trigger.c1", "a number"),
            (
                "solver.method=\"rk9\"",
                "solver.method",
                "\"adaptive\" or \"euler\"",
            ),
            ("trigger.c1=-1.0", "trigger.c1", "a positive number"),
        ] {
            match paper().with_overrides(&[ov.into()]).load().unwrap_err() {
                Failure::Scenario {
                    key: k,
                    expected: e,
                    ..
                } => {
                    assert_eq!(k.as_deref(), Some(key), "{ov}");
                    assert_eq!(e.as_deref(), Some(expected), "{ov}");
                }
                other => panic!("{ov}: {other:?}"),
            }
        }
    }

    #[test]
    fn the_trajectory_is_rows_by_columns() {
        let sc = paper()
            .with_overrides(&["t_end=1.0".into()])
            .load()
            .unwrap();
        let r = sc.run();
        assert_eq!(r.trajectory.len(), r.rows * r.columns.len());
        assert_eq!(r.columns.first().map(String::as_str), Some("t"));
        assert_eq!(r.columns.last().map(String::as_str), Some("d_norm"));
        assert_eq!(r.event_t.len(), r.event_layer.len());
    }

    #[test]
    fn the_effective_toml_loads_into_the_same_scenario() {
        let sc = paper()
            .with_overrides(&["auxiliary.beta=2.5".into(), "t_end=1.0".into()])
            .load()
            .unwrap();
        let text = sc.to_toml();
        let again = Source {
            text,
            origin: "effective.toml".into(),
            default_name: "other".into(),
            overrides: vec![],
        }
        .load()
        .unwrap();
        assert_eq!(again.name(), sc.name());
        // Everything but the wall times.
        let strip = |json: String| {
            let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
            if let Some(stats) = v.get_mut("stats").and_then(|s| s.as_object_mut()) {
                stats.remove("solve_s");
            }
            v
        };
        assert_eq!(
            strip(again.run().summary_json),
            strip(sc.run().summary_json)
        );
    }
}
