//! Scenario text: TOML parsing with messages that point at the line, `key=value`
//! overrides (`--set`), and every missing required key reported at once.

use super::file::ScenarioFile;
use super::layers::INITIAL_FORMS;
use super::tagged::{clean_message, FIELD_MARK};
use crate::error::{Error, Result};
use std::path::Path;

/// A TOML syntax error with its line, column and the offending line of the file.
fn toml_error(text: &str, e: &toml::de::Error) -> String {
    let reason = e.message().trim();
    let reason = if reason.is_empty() {
        "invalid syntax"
    } else {
        reason
    };
    match e.span() {
        Some(span) => {
            let start = span.start.min(text.len());
            let line_no = text[..start].matches('\n').count() + 1;
            let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
            let col = text[line_start..start].chars().count() + 1;
            let line = text[line_start..].lines().next().unwrap_or("");
            format!("not valid TOML at line {line_no}, column {col}: {reason}\n  {line_no} | {line}\n  {}^", " ".repeat(line_no.to_string().len() + 3 + col.saturating_sub(1)))
        }
        None => format!("not valid TOML: {reason}"),
    }
}

/// The note that names the override (`--set KEY=...`) when a key it set is one that
/// `message` names between backticks (a dotted key such as `solver.dt`; a key inside it
/// or a section around it counts), or an empty text.
pub fn set_note_in(message: &str, overrides: &[String]) -> String {
    message
        .split('`')
        .skip(1)
        .step_by(2)
        .map(|key| set_note(key, overrides))
        .find(|note| !note.is_empty())
        .unwrap_or_default()
}

/// The note of [`set_note_in`] for the key at `path`.
pub fn set_note(path: &str, overrides: &[String]) -> String {
    overrides
        .iter()
        .filter_map(|o| o.split_once('=').map(|(k, _)| k.trim()))
        .find(|k| {
            !path.is_empty()
                && (path == *k
                    || path.starts_with(&format!("{k}."))
                    || path.starts_with(&format!("{k}["))
                    || k.starts_with(&format!("{path}.")))
        })
        .map(|k| format!(" (set on the command line with --set {k}=...)"))
        .unwrap_or_default()
}

/// Parses scenario text (from `origin`, for messages) and applies `key=value` overrides.
pub fn parse_file(text: &str, origin: &Path, overrides: &[String]) -> Result<ScenarioFile> {
    let perr = |message: String| Error::Parse {
        path: origin.to_path_buf(),
        message,
    };
    // Old Mac line endings (CR alone) would leave the parser without a line to point at.
    let text: std::borrow::Cow<str> = if text.contains('\r') && !text.contains('\n') {
        text.replace('\r', "\n").into()
    } else {
        text.into()
    };
    let mut value: toml::Value = toml::from_str(&text).map_err(|e| perr(toml_error(&text, &e)))?;
    // Overrides that change a section's `kind`: an error in that section says so, since
    // the keys written for the old kind may no longer apply.
    let mut kind_notes: Vec<(String, String)> = Vec::new();
    for (i, ov) in overrides.iter().enumerate() {
        let before = value.clone();
        apply_override(&mut value, ov).map_err(|e| perr(e.to_string()))?;
        replace_other_graph_form(&mut value, ov, &overrides[..i]);
        if let Some((key, _)) = ov.split_once('=') {
            let section = key.trim().strip_suffix(".kind").unwrap_or(key.trim());
            let kind_of = |v: &toml::Value| {
                v.get(section)
                    .and_then(|t| t.get("kind"))
                    .and_then(|k| k.as_str())
                    .map(str::to_string)
            };
            if let (Some(old), Some(new)) = (kind_of(&before), kind_of(&value)) {
                if old != new {
                    let keys: Vec<String> = value
                        .get(section)
                        .and_then(|t| t.as_table())
                        .map(|t| t.keys().filter(|k| *k != "kind").cloned().collect())
                        .unwrap_or_default();
                    kind_notes.push((
                        section.to_string(),
                        format!(
                            " (note: --set {} changed {section}.kind from \"{old}\" to \"{new}\"; the section still holds the keys written for \"{old}\": {}; give the section whole, e.g. --set '{section}={{kind=\"{new}\", ...}}')",
                            key.trim(),
                            if keys.is_empty() { "none".to_string() } else { keys.join(", ") }
                        ),
                    ));
                }
            }
        }
    }
    let with_note = |message: String| {
        let mut message = message;
        for (section, note) in &kind_notes {
            // An error in the new kind itself (an unknown kind) is not about the keys
            // left from the old one.
            if message.contains(&format!("`{section}.kind`")) {
                continue;
            }
            if message.contains(&format!("{section}."))
                || message.contains(&format!("[{section}]"))
                || message.contains(&format!("`{section}`"))
            {
                message.push_str(note);
            }
        }
        message
    };
    let implied = imply_unused_layers(&mut value);
    if let Some(message) = missing_keys(&value) {
        return Err(perr(with_note(message)));
    }
    let de = value.clone();
    let mut file = serde_path_to_error::deserialize::<_, ScenarioFile>(de).map_err(|e| {
        let mut path = e.path().to_string();
        let mut message = clean_message(&e.into_inner().to_string());
        // A section selected by `kind` reports the key inside it between two marks.
        let parts: Vec<&str> = message.split(FIELD_MARK).collect();
        if parts.len() == 3 {
            let inner = parts[1];
            if !inner.is_empty() && inner != "." {
                path = if path == "." || path.is_empty() {
                    inner.to_string()
                } else {
                    format!("{path}.{inner}")
                };
            }
            message = format!("{}{}", parts[0], parts[2]);
        }
        let from_set = set_note(&path, overrides);
        if path == "." || path.is_empty() {
            perr(with_note(format!("{message}{from_set}")))
        } else if message.starts_with("unknown field `") {
            // The value written and, for a near miss, the key it may have meant.
            let given = value_at(&value, &path).map_or(String::new(), |v| format!(" = {v}"));
            let hint = misspelling_hint(&message);
            perr(with_note(format!(
                "`{path}`{given}: {message}{hint}{from_set}"
            )))
        } else {
            perr(with_note(format!("`{path}`: {message}{from_set}")))
        }
    })?;
    file.implied = implied;
    Ok(file)
}

/// A layer's graph is given one way, by `edges` or by a `graph` generator: an override
/// of one replaces the other where the file (not an earlier override) gave it, so that
/// `--set 'physical.graph={kind="ring", agents=10}'` works on a file with `edges`.
fn replace_other_graph_form(root: &mut toml::Value, ov: &str, earlier: &[String]) {
    let Some((key, _)) = ov.split_once('=') else {
        return;
    };
    let key = key.trim();
    for layer in ["physical", "auxiliary"] {
        for (set, other) in [("graph", "edges"), ("edges", "graph")] {
            let set_key = format!("{layer}.{set}");
            if key != set_key && !key.starts_with(&format!("{set_key}.")) {
                continue;
            }
            let other_key = format!("{layer}.{other}");
            let earlier_set_other = earlier.iter().any(|o| {
                o.split_once('=').is_some_and(|(k, _)| {
                    let k = k.trim();
                    k == other_key || k.starts_with(&format!("{other_key}.")) || k == layer
                })
            });
            if !earlier_set_other {
                if let Some(t) = root.get_mut(layer).and_then(toml::Value::as_table_mut) {
                    t.remove(other);
                }
            }
        }
    }
}

/// `[auxiliary]` and `[trigger]` are required for the auxiliary layer only: with a
/// single-layer `protocol.kind` a missing one is filled with the least section that
/// validates (`beta = 1, design = "mirror"`; `kind = "continuous"`), which nothing of
/// that protocol reads. Returns the sections filled so (the run notes them, and the
/// auxiliary layer refuses to run on them).
fn imply_unused_layers(root: &mut toml::Value) -> Vec<String> {
    let single = root
        .get("protocol")
        .and_then(|p| p.get("kind"))
        .and_then(toml::Value::as_str)
        .is_some_and(|k| !crate::protocol::has_auxiliary_layer(k));
    let Some(table) = root.as_table_mut().filter(|_| single) else {
        return Vec::new();
    };
    let mut implied = Vec::new();
    for (section, body) in [
        ("auxiliary", "beta = 1.0\ndesign = \"mirror\""),
        ("trigger", "kind = \"continuous\""),
    ] {
        if !table.contains_key(section) {
            let t: toml::Table = toml::from_str(body).expect("a valid section");
            table.insert(section.to_string(), toml::Value::Table(t));
            implied.push(section.to_string());
        }
    }
    implied
}

/// What each required key expects, per section (the keys serde would report one at a time).
fn required_keys(section: &str, kind: Option<&str>) -> &'static [(&'static str, &'static str)] {
    const C: (&str, &str) = ("c1", "a positive number");
    const C2: (&str, &str) = ("c2", "a positive number");
    const C3: (&str, &str) = ("c3", "a positive number");
    match (section, kind) {
        ("", _) => &[
            ("t_end", "the horizon, seconds: a positive number"),
            ("physical", "the section [physical]"),
            ("auxiliary", "the section [auxiliary]"),
            ("trigger", "the section [trigger]"),
        ],
        ("physical", _) => &[
            (
                "pinned",
                "the agents that hear the leader, numbered from 1, e.g. [1]",
            ),
            ("leader", "the leader state x0: a number"),
        ],
        ("auxiliary", _) => &[
            ("beta", "the inter-layer gain beta >= 0"),
            ("design", "\"mirror\", \"graph\" or \"explicit\""),
        ],
        ("trigger", None) => &[(
            "kind",
            "one of \"continuous\", \"periodic\", \"static\", \"dynamic\", \"distributed\"",
        )],
        ("trigger", Some("periodic")) => &[("h", "the period, seconds: a positive number")],
        ("trigger", Some("static")) => &[
            C,
            C2,
            C3,
            ("kappa", "a number in (0, 1)"),
            ("eps", "a positive number > ||P_x||^2 Dbar^2 / c3"),
            (
                "attack_bound",
                "Dbar, the designer's bound on ||d||: a number >= 0",
            ),
        ],
        ("trigger", Some("dynamic" | "distributed")) => &[
            C,
            C2,
            C3,
            ("sigma1", "a positive number"),
            ("sigma2", "a positive number"),
        ],
        ("attack", Some("offset")) => &[("target", "the attacker's target x_ad: a number")],
        ("attack", Some("constant")) => &[("d", "one value per agent")],
        ("attack", Some("sinusoid")) => &[
            ("amplitude", "one value per agent"),
            ("frequency", "one value per agent, rad/s"),
            ("phase", "one value per agent, rad"),
        ],
        ("attack", Some("links")) => &[("links", "a list like [{ from = 1, to = 2, bias = 0.5 }]")],
        ("attack", Some("bounded-random")) => &[
            ("bound", "the bound on ||d||: a number >= 0"),
            ("period", "the switching period, seconds: a positive number"),
        ],
        ("attack", Some("replay")) => &[
            ("links", "a list like [{ from = 1, to = 2 }]"),
            ("record_from", "start of the recorded window, seconds"),
            ("record_to", "end of the recorded window, seconds"),
            (
                "start",
                "when the replay starts, seconds: at or after record_to",
            ),
        ],
        ("attack", Some("dos")) => &[("period", "the windows' period, seconds: a positive number")],
        ("attack", Some("byzantine")) => &[(
            "agents",
            "a list like [{ agent = 6, to = \"all\", value = 25.0 }]",
        )],
        ("attack", Some("ramp")) => &[
            ("links", "a list like [{ from = 1, to = 2 }]"),
            ("slope", "the ramp's slope, per second: a nonzero number"),
            (
                "cap",
                "the ramp's cap: a nonzero number with the sign of the slope",
            ),
        ],
        ("dynamics", Some("unicycle")) => &[("radii", "one circle radius per robot, m")],
        _ => &[],
    }
}

/// How many agents the raw `[physical]` table gives, when it says.
fn raw_agent_count(physical: &toml::Table) -> Option<i64> {
    let int = |v: Option<&toml::Value>| v.and_then(toml::Value::as_integer);
    if let Some(n) = int(physical.get("agents")) {
        return Some(n);
    }
    if let Some(toml::Value::Table(g)) = physical.get("graph") {
        return int(g.get("agents")).or_else(|| Some(int(g.get("rows"))? * int(g.get("cols"))?));
    }
    if let Some(toml::Value::Array(e)) = physical.get("edges") {
        return e
            .iter()
            .filter_map(toml::Value::as_array)
            .flatten()
            .filter_map(toml::Value::as_integer)
            .max();
    }
    None
}

/// The number of one-character insertions, deletions and substitutions from `a` to `b`.
/// The value at a dotted `path` (`solver.rtoll`, `attack.links[0].bias`) of a scenario.
fn value_at<'a>(root: &'a toml::Value, path: &str) -> Option<&'a toml::Value> {
    let mut v = root;
    for part in path.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((n, rest)) => (n, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (part, None),
        };
        v = v.get(name)?;
        if let Some(i) = index {
            v = v.get(i)?;
        }
    }
    Some(v)
}

/// `; a misspelling of `rtol`?` when an unknown field's message lists a known key that
/// is a near miss of it ([`misspelling_of`]), else empty.
fn misspelling_hint(message: &str) -> String {
    let mut names = message.split('`').skip(1).step_by(2);
    let Some(field) = names.next() else {
        return String::new();
    };
    misspelling_of(field, names).map_or(String::new(), |k| format!("; a misspelling of `{k}`?"))
}

/// The known key that `given` is a near miss of, if any: within two edits for keys of
/// five or more characters, one for shorter ones (`h` is no misspelling of `c1`), and
/// never a key that shares no character with it. The nearest wins (of equals, the first
/// in alphabetical order).
pub fn misspelling_of<'a>(
    given: &str,
    known: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let len = given.chars().count();
    known
        .into_iter()
        .filter(|k| *k != given && k.chars().any(|c| given.contains(c)))
        .map(|k| (edit_distance(given, k), k))
        .filter(|&(d, k)| {
            d <= if len.min(k.chars().count()) >= 5 {
                2
            } else {
                1
            }
        })
        .min()
        .map(|(_, k)| k)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let up = row[j + 1];
            row[j + 1] = (up + 1).min(row[j] + 1).min(diag + usize::from(ca != cb));
            diag = up;
        }
    }
    row[b.len()]
}

/// Every missing required key of every section, at once, with what each expects; a
/// missing section says so and what it needs. `None` when nothing required is missing.
fn missing_keys(root: &toml::Value) -> Option<String> {
    let root = root.as_table()?;
    let mut parts: Vec<String> = Vec::new();
    let list = |missing: &[(String, String)]| {
        missing
            .iter()
            .map(|(k, what)| format!("missing field `{k}` ({what})"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut top: Vec<(String, String)> = Vec::new();
    for (key, what) in required_keys("", None) {
        if root.contains_key(*key) {
            continue;
        }
        if ["physical", "auxiliary", "trigger"].contains(key) {
            let needs: Vec<String> = required_keys(key, None)
                .iter()
                .map(|(k, w)| format!("`{k}` ({w})"))
                .chain((*key == "physical").then(|| {
                    format!("`edges` or `graph` (the graph), `initial` ({INITIAL_FORMS})")
                }))
                .collect();
            parts.push(format!(
                "section `[{key}]` is missing: it needs {}",
                needs.join(", ")
            ));
        } else {
            top.push((key.to_string(), what.to_string()));
        }
    }
    if !top.is_empty() {
        parts.insert(0, list(&top));
    }
    for section in ["physical", "auxiliary", "trigger", "attack", "dynamics"] {
        let Some(toml::Value::Table(t)) = root.get(section) else {
            continue;
        };
        let kind = t.get("kind").and_then(toml::Value::as_str);
        if matches!(section, "attack" | "dynamics") && kind.is_none() {
            continue;
        }
        let mut missing: Vec<(String, String)> = required_keys(section, kind)
            .iter()
            .filter(|(k, _)| !t.contains_key(*k))
            .map(|(k, w)| (k.to_string(), w.to_string()))
            .collect();
        if section == "trigger" && kind.is_none() && t.is_empty() {
            missing.clear();
        }
        if section == "physical" {
            if !t.contains_key("initial") {
                let how_many = match raw_agent_count(t) {
                    Some(n) => format!("{n} values, one per agent: "),
                    None => "one value per agent: ".to_string(),
                };
                missing.push(("initial".into(), format!("{how_many}{INITIAL_FORMS}")));
            }
            if !missing.is_empty() && !t.contains_key("edges") && !t.contains_key("graph") {
                missing.push((
                    "edges".into(),
                    "an edge list like [[1, 2], [2, 3]], or `graph`, a generator like { kind = \"ring\", agents = 8 }".into(),
                ));
            }
        }
        // A key written but not known here, near a missing one, is likely its misspelling.
        let accepted = accepted_keys(section, kind).unwrap_or_default();
        let known: Vec<String> = super::keys::table()
            .iter()
            .filter_map(|k| k.key.strip_prefix(&format!("{section}.")))
            .map(|k| k.split(['.', '[']).next().unwrap_or(k).to_string())
            .chain(
                required_keys(section, kind)
                    .iter()
                    .map(|(k, _)| k.to_string()),
            )
            .chain(["kind".to_string()])
            .chain(accepted)
            .collect();
        for (k, what) in &mut missing {
            if let Some(typo) = t
                .keys()
                .find(|p| !known.contains(p) && misspelling_of(p, [k.as_str()]).is_some())
            {
                what.push_str(&format!(
                    "; `{section}.{typo}` is given, not a key here: a misspelling of `{k}`?"
                ));
            }
        }
        if !missing.is_empty() {
            parts.push(format!("`{section}`: {}", list(&missing)));
        }
    }
    (!parts.is_empty()).then(|| parts.join("; "))
}

/// The keys `[section]` of `kind` accepts, as its deserializer lists them when it meets
/// a key it does not know (`None` when the section has no such list).
fn accepted_keys(section: &str, kind: Option<&str>) -> Option<Vec<String>> {
    use super::file::{AttackFile, DynamicsFile, HardwareFile, OutputFile, SolverFile};
    const PROBE: &str = "__not_a_key__";
    let mut t = toml::Table::new();
    if let Some(k) = kind {
        t.insert("kind".into(), k.into());
    }
    t.insert(PROBE.into(), toml::Value::Integer(0));
    let v = toml::Value::Table(t);
    fn message<T: serde::de::DeserializeOwned>(v: toml::Value) -> Option<String> {
        v.try_into::<T>().err().map(|e| e.to_string())
    }
    let m = match section {
        "trigger" => message::<super::trigger::TriggerFile>(v),
        "attack" => message::<AttackFile>(v),
        "dynamics" => message::<DynamicsFile>(v),
        "physical" => message::<super::layers::PhysicalFile>(v),
        "auxiliary" => message::<super::layers::AuxiliaryFile>(v),
        "solver" => message::<SolverFile>(v),
        "hardware" => message::<HardwareFile>(v),
        "output" => message::<OutputFile>(v),
        _ => None,
    }?;
    let (_, expected) = m.split_once(&format!("`{PROBE}`"))?;
    let names: Vec<String> = expected
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect();
    (!names.is_empty()).then_some(names)
}

/// Applies one `dotted.key=value` override to a TOML table.
pub fn apply_override(root: &mut toml::Value, ov: &str) -> Result<()> {
    let fail = |problem: String| Error::Override {
        given: ov.to_string(),
        problem,
    };
    let (key, raw) = ov
        .split_once('=')
        .ok_or_else(|| fail("expected KEY=VALUE, e.g. auxiliary.beta=2.5".into()))?;
    let key = key.trim();
    let raw = raw.trim();
    if raw.is_empty() {
        return Err(fail(format!(
            "the value is missing after `{key}=`; write one, e.g. auxiliary.beta=2.5 (numbers as 2.5, lists as [1, 2], strings as '\"text\"')"
        )));
    }
    let parsed: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").expect("the key was just written"),
        // A number TOML refuses because it overflows double precision (1e400) is no word.
        Err(_) if raw.parse::<f64>().is_ok_and(f64::is_infinite) => {
            return Err(fail(format!(
                "the value `{raw}` is beyond the range of a double-precision number (magnitudes up to about 1.8e308)"
            )))
        }
        // A bare word (euler, mirror, ring) is taken as a string; anything else must be TOML.
        Err(_) if !raw.is_empty() && raw.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c)) => {
            toml::Value::String(raw.to_string())
        }
        Err(e) => {
            return Err(fail(format!(
                "the value `{raw}` is not valid TOML ({}); write numbers as 2.5, lists as [1, 2], strings as '\"text\"'",
                e.message().trim()
            )))
        }
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(fail(format!("the key `{key}` has an empty part")));
    }
    let mut cur = root;
    for part in &parts[..parts.len() - 1] {
        let table = cur
            .as_table_mut()
            .ok_or_else(|| fail(format!("`{part}` is inside a value that is not a table")))?;
        cur = table
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    }
    let table = cur
        .as_table_mut()
        .ok_or_else(|| fail(format!("the parent of `{key}` is not a table")))?;
    table.insert(parts[parts.len() - 1].to_string(), parsed);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn empty() -> toml::Value {
        toml::Value::Table(toml::Table::new())
    }

    #[test]
    fn a_known_key_beside_a_missing_one_is_not_called_its_misspelling() {
        let with = |extra: &str| {
            let text = format!(
                "[trigger]\nkind = \"dynamic\"\nc2 = 0.02\nc3 = 0.05\nsigma1 = 1.0\nsigma2 = 1.0\nmu = 0.5\n{extra}"
            );
            missing_keys(&toml::from_str(&text).unwrap()).unwrap_or_default()
        };
        let m = with("");
        assert!(m.contains("`trigger`: missing field `c1`"), "{m}");
        assert!(!m.contains("misspelling"), "{m}");
        let m = with("cl = 0.04\n");
        assert!(
            m.contains("`trigger.cl` is given, not a key here: a misspelling of `c1`?"),
            "{m}"
        );
    }

    #[test]
    fn override_makes_the_tables_on_its_path() {
        let mut v = empty();
        apply_override(&mut v, "a.b.c = 2.5").unwrap();
        assert_eq!(v["a"]["b"]["c"], toml::Value::Float(2.5));
        apply_override(&mut v, "a.list=[1, 2]").unwrap();
        assert_eq!(
            v["a"]["list"],
            toml::Value::Array(vec![toml::Value::Integer(1), toml::Value::Integer(2)])
        );
    }

    #[test]
    fn override_takes_a_bare_word_as_a_string() {
        let mut v = empty();
        apply_override(&mut v, "solver.method=euler").unwrap();
        assert_eq!(v["solver"]["method"].as_str(), Some("euler"));
        apply_override(&mut v, "solver.method='adaptive'").unwrap();
        assert_eq!(v["solver"]["method"].as_str(), Some("adaptive"));
    }

    #[test]
    fn override_errors() {
        let mut v = empty();
        let e = apply_override(&mut v, "solver.method")
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected KEY=VALUE"), "{e}");
        let e = apply_override(&mut v, "a..b=1").unwrap_err().to_string();
        assert!(e.contains("empty part"), "{e}");
        let e = apply_override(&mut v, "a=1 2").unwrap_err().to_string();
        assert!(e.contains("is not valid TOML"), "{e}");
        // A number beyond double precision is no bare word.
        let e = apply_override(&mut v, "physical.leader=1e400")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`1e400` is beyond the range of a double-precision number"),
            "{e}"
        );
        apply_override(&mut v, "t=3").unwrap();
        let e = apply_override(&mut v, "t.x=1").unwrap_err().to_string();
        assert!(e.contains("the parent of `t.x` is not a table"), "{e}");
    }

    #[test]
    fn agent_count_from_the_raw_section() {
        let t = |s: &str| toml::from_str::<toml::Table>(s).unwrap();
        assert_eq!(raw_agent_count(&t("agents = 7\nedges = [[1, 9]]")), Some(7));
        assert_eq!(
            raw_agent_count(&t("graph = { kind = \"grid\", rows = 3, cols = 4 }")),
            Some(12)
        );
        assert_eq!(raw_agent_count(&t("edges = [[1, 2], [2, 5]]")), Some(5));
        assert_eq!(raw_agent_count(&t("leader = 1.0")), None);
    }

    #[test]
    fn missing_keys_reports_every_section_at_once() {
        let m = missing_keys(&empty()).unwrap();
        assert!(m.starts_with("missing field `t_end`"), "{m}");
        for section in ["physical", "auxiliary", "trigger"] {
            assert!(
                m.contains(&format!("section `[{section}]` is missing")),
                "{m}"
            );
        }
        let v: toml::Value = toml::from_str(
            "t_end = 1.0\n[physical]\nedges = [[1, 2]]\npinned = [1]\nleader = 0.0\n\
             initial = 0.5\n[auxiliary]\nbeta = 1.0\ndesign = \"mirror\"\n\
             [trigger]\nkind = \"periodic\"\n",
        )
        .unwrap();
        let m = missing_keys(&v).unwrap();
        assert!(m.starts_with("`trigger`: missing field `h`"), "{m}");
    }

    /// A required key missing beside an unknown one a letter or two away names both;
    /// a known key near it (`c2` beside a missing `c1`) is not taken for a misspelling.
    #[test]
    fn a_missing_key_names_its_likely_misspelling() {
        let v: toml::Value = toml::from_str(
            "t_end = 1.0\n[physical]\nedges = [[1, 2]]\npinned = [1]\nleader = 0.0\n\
             initial = 0.5\n[auxiliary]\nbta = 1.0\ndesign = \"mirror\"\n\
             [trigger]\nkind = \"static\"\nc2 = 1.0\n",
        )
        .unwrap();
        let m = missing_keys(&v).unwrap();
        assert!(
            m.contains("missing field `beta`") && m.contains("`auxiliary.bta` is given"),
            "{m}"
        );
        assert!(
            m.contains("missing field `c1`") && !m.contains("`trigger.c2` is given"),
            "{m}"
        );
        assert_eq!(
            (edit_distance("bta", "beta"), edit_distance("c1", "c2")),
            (1, 1)
        );
        assert_eq!(edit_distance("", "abc"), 3);
    }

    const SMALL: &str = "t_end = 1.0\n[physical]\nedges = [[1, 2]]\npinned = [1]\n\
        leader = 0.0\ninitial = [0.0, 1.0]\n[auxiliary]\nbeta = 1.0\ndesign = \"mirror\"\n\
        [trigger]\nkind = \"dynamic\"\nc1 = 1.0\nc2 = 1.0\nc3 = 1.0\nsigma1 = 1.0\n\
        sigma2 = 1.0\nomega = 1.0\nmu = 1.0\n";

    #[test]
    fn parse_applies_overrides_before_reading() {
        let f = parse_file(SMALL, Path::new("s.toml"), &["t_end=2.5".into()]).unwrap();
        assert_eq!(f.t_end, 2.5);
        assert_eq!(f.physical.initial, [0.0, 1.0]);
    }

    #[test]
    fn parse_error_names_the_override_at_fault() {
        let e = parse_file(SMALL, Path::new("s.toml"), &["t_end=\"x\"".into()]).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("`t_end`: "), "{m}");
        assert!(
            m.contains("(set on the command line with --set t_end=...)"),
            "{m}"
        );
    }

    #[test]
    fn parse_error_notes_a_changed_kind() {
        let e = parse_file(
            SMALL,
            Path::new("s.toml"),
            &["trigger.kind=periodic".into()],
        )
        .unwrap_err();
        let m = e.to_string();
        assert!(m.contains("missing field `h`"), "{m}");
        assert!(
            m.contains("changed trigger.kind from \"dynamic\" to \"periodic\""),
            "{m}"
        );
    }

    #[test]
    fn syntax_error_points_at_its_line() {
        let e = parse_file("t_end = 1.0\nleader = ?\n", Path::new("s.toml"), &[]).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("not valid TOML at line 2, column"), "{m}");
        assert!(m.contains("  2 | leader = ?"), "{m}");
    }
}
