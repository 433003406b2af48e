//! `docs/SCENARIO.md` lists every key of a scenario file: every key the parser accepts is
//! in its table, and every key in its table is accepted; and its default column is the
//! code's table of defaults (`auxlayer::scenario::keys::table`).
//!
//! The keys the parser accepts are taken from the parser itself: an unknown key in a
//! section is an error that lists the keys the section takes, and an unknown `kind` one
//! that lists the kinds. Each section (and each kind of a section selected by `kind`) is
//! probed with a minimal body and one unknown key.

mod common;

use auxlayer::scenario::keys::{table as default_table, Fallback};
use auxlayer::scenario::parse_file;
use common::paper_text;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

const BOGUS: &str = "zz_not_a_key";

/// The backticked words of `s`.
fn backticked(s: &str) -> Vec<String> {
    s.split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// The paper scenario as a TOML table.
fn paper() -> toml::Table {
    paper_text().parse().expect("the paper scenario is TOML")
}

/// The parser's message for `root`.
fn message(root: &toml::Table) -> String {
    let text = toml::to_string(root).expect("serializable");
    match parse_file(&text, Path::new("probe.toml"), &[]) {
        Ok(_) => String::new(),
        Err(e) => e.to_string(),
    }
}

/// The keys a table takes, from the message for an unknown key put in it by `put`.
fn keys_of(put: impl Fn(&mut toml::Table, toml::Table)) -> BTreeSet<String> {
    keys_with(&toml::Table::new(), put)
}

/// As [`keys_of`], with `body` the table's other keys.
fn keys_with(body: &toml::Table, put: impl Fn(&mut toml::Table, toml::Table)) -> BTreeSet<String> {
    let mut root = paper();
    let mut t = body.clone();
    t.insert(BOGUS.into(), toml::Value::Integer(1));
    put(&mut root, t);
    let m = message(&root);
    let at = m
        .find("unknown field")
        .unwrap_or_else(|| panic!("no unknown-field error for {body:?}: {m:?}"));
    let rest = &m[at..];
    if rest.contains("takes no other keys") {
        return BTreeSet::new();
    }
    backticked(rest)
        .into_iter()
        .filter(|k| k != BOGUS && !k.contains('.'))
        .collect()
}

/// The kinds a section takes, from the message for an unknown kind put by `put`.
fn kinds_of(put: impl Fn(&mut toml::Table, toml::Table)) -> BTreeSet<String> {
    let mut root = paper();
    let mut t = toml::Table::new();
    t.insert("kind".into(), toml::Value::String("zz-not-a-kind".into()));
    put(&mut root, t);
    let m = message(&root);
    let words: BTreeSet<String> = m
        .split('"')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .chain(backticked(&m))
        .filter(|w| w != "zz-not-a-kind" && !w.contains('.') && !w.contains(' '))
        .collect();
    assert!(!words.is_empty(), "no kinds listed: {m:?}");
    words
}

/// A TOML table from inline text.
fn table(text: &str) -> toml::Table {
    text.parse()
        .unwrap_or_else(|e| panic!("probe {text:?}: {e}"))
}

fn set(section: &'static str) -> impl Fn(&mut toml::Table, toml::Table) {
    move |root, t| {
        root.insert(section.into(), toml::Value::Table(t));
    }
}

fn set_in(section: &'static str, key: &'static str) -> impl Fn(&mut toml::Table, toml::Table) {
    move |root, t| {
        let s = root
            .get_mut(section)
            .and_then(toml::Value::as_table_mut)
            .expect("section");
        if key == "graph" {
            s.remove("edges");
        }
        s.insert(key.into(), toml::Value::Table(t));
    }
}

/// Every key the parser accepts, as `(path, kind)`: the path is dotted from the file's
/// root (a generator's keys under `graph.`, an initial-state rule's under `initial.`, a
/// link's under `attack.links[].`), and the kind is the `kind` the key belongs to (empty
/// when the key does not depend on one).
fn accepted() -> BTreeSet<(String, String)> {
    let mut out = BTreeSet::new();
    let mut out_kinds = BTreeSet::new();
    let mut add = |prefix: &str, kind: &str, keys: BTreeSet<String>| {
        for k in keys {
            if k == "kind" && !kind.is_empty() {
                continue;
            }
            let path = if prefix.is_empty() {
                k
            } else {
                format!("{prefix}.{k}")
            };
            out.insert((path, kind.to_string()));
        }
    };
    add("", "", keys_of(|root, t| root.extend(t)));
    for s in [
        "physical",
        "auxiliary",
        "solver",
        "output",
        "hardware",
        "protocol",
    ] {
        let base = paper()
            .get(s)
            .and_then(toml::Value::as_table)
            .cloned()
            .unwrap_or_default();
        add(s, "", keys_with(&base, set(s)));
    }

    // Sections selected by `kind`: every kind the parser knows must have a probe here.
    let probes: BTreeMap<(&str, &str), &str> = [
        (("trigger", "continuous"), ""),
        (("trigger", "periodic"), "h = 0.1"),
        (
            ("trigger", "static"),
            "c1 = 1.0\nc2 = 1.0\nc3 = 1.0\nkappa = 0.5\neps = 1.0\nattack_bound = 1.0",
        ),
        (
            ("trigger", "dynamic"),
            "c1 = 1.0\nc2 = 1.0\nc3 = 1.0\nsigma1 = 1.0\nsigma2 = 1.0",
        ),
        (
            ("trigger", "distributed"),
            "c1 = 1.0\nc2 = 1.0\nc3 = 1.0\nsigma1 = 1.0\nsigma2 = 1.0",
        ),
        (("attack", "none"), ""),
        (("attack", "offset"), "target = 1.0"),
        (("attack", "constant"), "d = [0.0]"),
        (
            ("attack", "sinusoid"),
            "amplitude = [0.0]\nfrequency = [0.0]\nphase = [0.0]",
        ),
        (("attack", "links"), "links = []"),
        (("attack", "bounded-random"), "bound = 1.0\nperiod = 1.0"),
        (("attack", "ramp"), "links = []\nslope = 1.0\ncap = 1.0"),
        (("attack", "byzantine"), "agents = []"),
        (("attack", "dos"), "period = 1.0"),
        (
            ("attack", "replay"),
            "links = []\nrecord_from = 0.0\nrecord_to = 1.0\nstart = 1.0",
        ),
        (("dynamics", "single-integrator"), ""),
        (("dynamics", "unicycle"), "radii = [1.0]"),
        (("graph", "complete"), "agents = 5"),
        (("graph", "path"), "agents = 5"),
        (("graph", "ring"), "agents = 5"),
        (("graph", "star"), "agents = 5"),
        (("graph", "grid"), "rows = 2\ncols = 2"),
        (("graph", "erdos-renyi"), "agents = 5\np = 0.5"),
        (("graph", "random-geometric"), "agents = 5\nradius = 0.5"),
        (("initial", "uniform"), "low = 0.0\nhigh = 1.0"),
    ]
    .into_iter()
    .collect();
    type Put = Box<dyn Fn(&mut toml::Table, toml::Table)>;
    let places: [(&str, Put); 6] = [
        ("trigger", Box::new(set("trigger"))),
        ("attack", Box::new(set("attack"))),
        ("dynamics", Box::new(set("dynamics"))),
        ("graph", Box::new(set_in("physical", "graph"))),
        ("graph", Box::new(set_in("auxiliary", "graph"))),
        ("initial", Box::new(set_in("physical", "initial"))),
    ];
    for (prefix, put) in &places {
        let kinds = kinds_of(put);
        for kind in &kinds {
            out_kinds.insert((format!("{prefix}.kind"), kind.clone()));
            let body = probes.get(&(*prefix, kind.as_str())).unwrap_or_else(|| {
                panic!("{prefix}: kind {kind:?} has no probe in this test (and perhaps no row in docs/SCENARIO.md)")
            });
            let mut t = table(body);
            t.insert("kind".into(), toml::Value::String(kind.clone()));
            add(prefix, kind, keys_with(&t, put));
        }
    }
    add(
        "attack.links[]",
        "",
        keys_of(|root, link| {
            let mut t = table("kind = \"links\"");
            t.insert(
                "links".into(),
                toml::Value::Array(vec![
                    toml::Value::Table(table("from = 1\nto = 2")).tap_extend(link)
                ]),
            );
            root.insert("attack".into(), toml::Value::Table(t));
        }),
    );
    add(
        "attack.agents[]",
        "",
        keys_of(|root, entry| {
            let mut t = table("kind = \"byzantine\"");
            t.insert(
                "agents".into(),
                toml::Value::Array(vec![toml::Value::Table(table(
                    "agent = 1\nto = \"all\"\nvalue = 1.0",
                ))
                .tap_extend(entry)]),
            );
            root.insert("attack".into(), toml::Value::Table(t));
        }),
    );
    out.extend(out_kinds);
    out
}

/// Extends a TOML table value with `extra`.
trait TapExtend {
    fn tap_extend(self, extra: toml::Table) -> Self;
}

impl TapExtend for toml::Value {
    fn tap_extend(mut self, extra: toml::Table) -> Self {
        if let toml::Value::Table(t) = &mut self {
            t.extend(extra);
        }
        self
    }
}

/// The rows of the key tables of `docs/SCENARIO.md`, as `(path, kind)`: the first cell
/// is the backticked path, the second the backticked kinds it belongs to (one row per
/// kind; none when it does not depend on one).
fn documented() -> BTreeSet<(String, String)> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/SCENARIO.md");
    let text = std::fs::read_to_string(&path).expect("docs/SCENARIO.md exists");
    let mut out = BTreeSet::new();
    for line in text.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 4 || !cells[1].starts_with('`') {
            continue;
        }
        let key = backticked(cells[1]);
        let kinds = backticked(cells[2]);
        assert_eq!(key.len(), 1, "one key per row: {line}");
        // `[network]` is the networked runtime's: its own test checks those rows.
        if key[0].starts_with("network.") {
            continue;
        }
        if kinds.is_empty() {
            out.insert((key[0].clone(), String::new()));
        }
        for k in kinds {
            out.insert((key[0].clone(), k));
        }
    }
    out
}

#[test]
fn every_accepted_key_is_documented_and_every_documented_key_is_accepted() {
    let accepted = accepted();
    let documented = documented();
    // Sanity: the probes found the keys a reader knows are there.
    for known in [
        ("t_end", ""),
        ("physical.pinned", ""),
        ("trigger.sigma1", "dynamic"),
        ("attack.target", "offset"),
        ("graph.radius", "random-geometric"),
        ("attack.links[].bias", ""),
    ] {
        assert!(
            accepted.contains(&(known.0.to_string(), known.1.to_string())),
            "the probes missed {known:?}"
        );
    }
    let undocumented: Vec<_> = accepted.difference(&documented).collect();
    let unknown: Vec<_> = documented.difference(&accepted).collect();
    assert!(
        undocumented.is_empty() && unknown.is_empty(),
        "docs/SCENARIO.md is out of date.\naccepted but not documented: {undocumented:?}\ndocumented but not accepted: {unknown:?}"
    );
}

/// The rows of `docs/SCENARIO.md` as `(key, default)`, `[network]` left to its own test.
fn documented_defaults() -> Vec<(String, String)> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/SCENARIO.md");
    let text = std::fs::read_to_string(&path).expect("docs/SCENARIO.md exists");
    let mut out = Vec::new();
    for line in text.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 7 || !cells[1].starts_with('`') {
            continue;
        }
        let key = backticked(cells[1]).remove(0);
        if !key.starts_with("network.") {
            out.push((key, cells[5].to_string()));
        }
    }
    out
}

/// Whether the page's default cell says `default`: a rule word for word, a name as
/// `"name"` in backticks, a flag as `true` or `false`, a number as written (commas
/// between thousands, a remark in parentheses after it), to the digits written.
fn says(cell: &str, default: &Fallback) -> bool {
    match default {
        Fallback::Rule(words) => cell == words,
        Fallback::Value(toml::Value::String(s)) => cell == format!("`\"{s}\"`"),
        Fallback::Value(toml::Value::Boolean(b)) => cell == b.to_string(),
        Fallback::Value(v) => {
            let want = match v {
                toml::Value::Integer(i) => *i as f64,
                toml::Value::Float(x) => *x,
                _ => return false,
            };
            let written = cell.split(" (").next().unwrap_or("").replace(',', "");
            let Ok(got) = written.parse::<f64>() else {
                return false;
            };
            match written.split_once('.') {
                Some((_, decimals)) if !written.contains('e') => {
                    format!("{want:.*}", decimals.len()) == written
                }
                _ => got == want,
            }
        }
    }
}

/// The default column of `docs/SCENARIO.md` is the code's: every key the page gives a
/// default is in the code's table with that default, and every key in the table has its
/// row. A key whose default starts with "required" has none.
#[test]
fn every_documented_default_is_the_one_the_parser_uses() {
    let table = default_table();
    let rows = documented_defaults();
    let mut wrong = Vec::new();
    for (key, cell) in &rows {
        let entry = table.iter().find(|d| d.key == key);
        match entry {
            None if cell.starts_with("required") => {}
            None => wrong.push(format!(
                "{key}: documented default {cell:?}, none in the code's table"
            )),
            Some(d) if cell.starts_with("required") => wrong.push(format!(
                "{key}: documented as {cell:?}, the code's table gives {:?}",
                d.default
            )),
            Some(d) if !says(cell, &d.default) => wrong.push(format!(
                "{key}: documented {cell:?}, the code's default is {:?}",
                d.default
            )),
            Some(_) => {}
        }
    }
    for d in &table {
        if !rows.iter().any(|(k, _)| k == d.key) {
            wrong.push(format!(
                "{}: a default in the code's table, no row in docs/SCENARIO.md",
                d.key
            ));
        }
    }
    assert!(
        wrong.is_empty(),
        "docs/SCENARIO.md's defaults are out of date:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn a_default_is_read_to_the_digits_written() {
    let v = |x: f64| Fallback::Value(toml::Value::Float(x));
    assert!(says("15.24", &v(2.0 * 0.8 / 0.105)));
    assert!(!says("15.23", &v(2.0 * 0.8 / 0.105)));
    assert!(says("1e-10", &v(1e-10)));
    assert!(!says("1e-10", &v(1e-9)));
    assert!(says(
        "2,000,000",
        &Fallback::Value(toml::Value::Integer(2_000_000))
    ));
    assert!(says(
        "1 (said in the output)",
        &Fallback::Value(toml::Value::Integer(1))
    ));
    assert!(!says("0.001", &v(0.01)));
    assert!(says("`\"auto\"`", &Fallback::Value("auto".into())));
    assert!(!says("auto", &Fallback::Value("auto".into())));
}
