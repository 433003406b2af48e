//! Every key of a scenario file that has a default, with it ([`table`]), built from the
//! one place each default is written: the constants of [`super::defaults`], the
//! constants beside a type (graph limits, robot limits, protocol parameters) and the
//! `Default` impls of the sections' types. `crates/auxlayer/tests/scenario_keys.rs`
//! checks the default column of `docs/SCENARIO.md` against it.
//!
//! `[network]` is the networked runtime's (`auxlayer_net::config`), with its own defaults
//! and test.

use super::defaults::*;
use super::file::{AttackFile, DynamicsFile};
use super::trigger::{AttackTerm, Split};
use crate::graph::{Numbering, MAX_AGENTS, MAX_EDGES};
use crate::linalg::MatrixNorm;
use crate::protocol::{DEFAULT_BROADCAST, DEFAULT_F, DEFAULT_KIND};
use crate::robot::{DEFAULT_MAX_SPEED, DEFAULT_MAX_TURN_RATE};
use serde::Serialize;
use toml::Value;

/// What a key takes when a file leaves it out.
#[derive(Debug, Clone, PartialEq)]
pub enum Fallback {
    /// This value.
    Value(Value),
    /// No one value: a rule (it depends on the rest of the file) or the absence of the
    /// setting, in the words of `docs/SCENARIO.md`.
    Rule(String),
}

/// One key with a default.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyDefault {
    /// The key's path as `docs/SCENARIO.md` writes it (`solver.rtol`, `graph.numbering`,
    /// `attack.links[].bias`).
    pub key: &'static str,
    /// What it takes when left out.
    pub default: Fallback,
}

fn value(key: &'static str, v: impl Into<Value>) -> KeyDefault {
    KeyDefault {
        key,
        default: Fallback::Value(v.into()),
    }
}

fn rule(key: &'static str, words: impl Into<String>) -> KeyDefault {
    KeyDefault {
        key,
        default: Fallback::Rule(words.into()),
    }
}

/// A type's default as written in a file (a name, or a section's `kind`).
fn written<T: Serialize + Default>() -> Value {
    match Value::try_from(T::default()) {
        Ok(Value::Table(t)) => t.get("kind").cloned().unwrap_or(Value::Table(t)),
        Ok(v) => v,
        Err(e) => Value::String(format!("(not serializable: {e})")),
    }
}

fn int(v: impl TryInto<i64>) -> Value {
    Value::Integer(v.try_into().unwrap_or(i64::MAX))
}

/// `n` with thousands separated by commas, as the page writes counts.
pub fn thousands(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (k, c) in s.chars().enumerate() {
        if k > 0 && (s.len() - k).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// Every key that has a default, with it.
pub fn table() -> Vec<KeyDefault> {
    vec![
        rule("name", "the file's stem"),
        rule(
            "attack",
            format!("`kind = \"{}\"`", string(&written::<AttackFile>())),
        ),
        rule("solver", METHOD),
        rule("output", "everything recorded"),
        rule(
            "dynamics",
            format!("`kind = \"{}\"`", string(&written::<DynamicsFile>())),
        ),
        rule("hardware", "every effect off"),
        rule("protocol", format!("`kind = \"{DEFAULT_KIND}\"`")),
        rule("network", "none"),
        // [physical]
        rule("physical.agents", "the largest agent in `edges`"),
        rule("physical.graph", "none"),
        value("physical.max_agents", int(MAX_AGENTS)),
        value("physical.max_edges", int(MAX_EDGES)),
        // [auxiliary]
        rule("auxiliary.initial", "zeros"),
        rule("auxiliary.edges", "none"),
        rule("auxiliary.graph", "none"),
        // generators and initial rules
        value("graph.numbering", written::<Numbering>()),
        value("initial.seed", int(SEED)),
        // [trigger]
        value("trigger.attack_term", written::<AttackTerm>()),
        value("trigger.eta0", f64::default()),
        value("trigger.nu0", f64::default()),
        value("trigger.norm", written::<MatrixNorm>()),
        value("trigger.split", written::<Split>()),
        // [attack]
        value("attack.kind", written::<AttackFile>()),
        value("attack.offset", DOS_OFFSET),
        rule("attack.max_fraction", "none: periodic windows"),
        value("attack.seed", int(SEED)),
        value("attack.agents[].slope", f64::default()),
        value("attack.links[].bias", f64::default()),
        value("attack.links[].amplitude", f64::default()),
        value("attack.links[].frequency", f64::default()),
        value("attack.links[].phase", f64::default()),
        // [protocol]
        value("protocol.kind", DEFAULT_KIND),
        value("protocol.f", int(DEFAULT_F)),
        value("protocol.c0", DEFAULT_BROADCAST.c0),
        value("protocol.c1", DEFAULT_BROADCAST.c1),
        value("protocol.alpha", DEFAULT_BROADCAST.alpha),
        // [solver]
        value("solver.method", METHOD),
        value("solver.rtol", RTOL),
        value("solver.atol", ATOL),
        value("solver.dt", DT),
        value("solver.record_dt", RECORD_DT),
        rule(
            "solver.max_events",
            format!(
                "{} per sender, at least {}",
                thousands(MAX_EVENTS_PER_SENDER),
                thousands(MAX_EVENTS_FLOOR)
            ),
        ),
        value("solver.min_interval", MIN_INTERVAL),
        value("solver.divergence_limit", DIVERGENCE_LIMIT),
        value("solver.event_rtol", EVENT_RTOL),
        value("solver.max_steps", int(MAX_STEPS)),
        value("solver.max_wall_s", MAX_WALL_S),
        value("solver.max_breakpoints", MAX_BREAKPOINTS),
        value("solver.agent_events", AGENT_EVENTS),
        value("solver.kernel", KERNEL),
        // [output]
        value("output.record_events", RECORD_EVENTS),
        rule("output.agents", "all"),
        value("output.events", EVENTS),
        value("output.max_bytes", int(MAX_BYTES)),
        value("output.record_dt", RECORD_DT),
        rule("output.mcap", "none"),
        // [dynamics]
        value("dynamics.kind", written::<DynamicsFile>()),
        value("dynamics.max_speed", DEFAULT_MAX_SPEED),
        value("dynamics.max_turn_rate", DEFAULT_MAX_TURN_RATE),
        rule("dynamics.wheel_base", "none"),
        rule("dynamics.max_wheel_speed", "none"),
        // [hardware]
        rule("hardware.controller_rate", "none (continuous)"),
        value("hardware.measurement_noise", MEASUREMENT_NOISE),
        value("hardware.noise_seed", int(SEED)),
        value("hardware.delay", DELAY),
        value("hardware.events", HARDWARE_EVENTS),
    ]
}

fn string(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_written_with_thousands_separated() {
        assert_eq!(thousands(0), "0");
        assert_eq!(thousands(999), "999");
        assert_eq!(thousands(10_000), "10,000");
        assert_eq!(thousands(1_000_000), "1,000,000");
    }

    #[test]
    fn the_types_defaults_are_read_as_written_in_a_file() {
        let t = table();
        let get = |k: &str| t.iter().find(|d| d.key == k).unwrap().default.clone();
        assert_eq!(get("attack.kind"), Fallback::Value("none".into()));
        assert_eq!(
            get("dynamics.kind"),
            Fallback::Value("single-integrator".into())
        );
        assert_eq!(get("trigger.norm"), Fallback::Value("frobenius".into()));
        assert_eq!(get("graph.numbering"), Fallback::Value("draw".into()));
        // Each key once.
        let mut keys: Vec<&str> = t.iter().map(|d| d.key).collect();
        keys.sort_unstable();
        let n = keys.len();
        keys.dedup();
        assert_eq!(keys.len(), n);
    }
}
