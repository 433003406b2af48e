//! Pins of the networked runtime's documented behaviour that need no zenoh: the wire
//! version check, the link-key derivation of `docs/NETWORK.md`, and the global faults
//! of `[network]`.

use auxlayer_core::Layer;
use auxlayer_net::auth::{Endpoint, MasterKey};
use auxlayer_net::config::{load_text, Faults};
use auxlayer_net::wire::{DecodeError, Envelope, Kind, TAG_LEN, VERSION};
use hmac::{Hmac, Mac};
use sha2::Sha256;
use std::path::Path;

const NETWORK_MD: &str = include_str!("../../../docs/NETWORK.md");
const PAPER: &str = include_str!("../../../scenarios/paper-simulation.toml");

fn envelope() -> Envelope {
    Envelope {
        version: VERSION,
        kind: Kind::Sample,
        layer: Layer::Physical,
        from: 2,
        to: 0,
        seq: 17,
        t: 0.25,
        sent_ns: 123_456,
        values: vec![0.5],
        tag: [0; TAG_LEN],
    }
}

/// Catches a version check that accepts older (or newer) encodings: only `VERSION`
/// decodes; `VERSION - 1`, `VERSION + 1`, 0 and 255 are refused as
/// `DecodeError::Version`, however well-formed the rest is.
#[test]
fn only_this_wire_version_decodes() {
    let good = envelope().encode();
    assert_eq!(Envelope::decode(&good), Ok(envelope()));
    let mut others = vec![VERSION.wrapping_sub(1), VERSION.wrapping_add(1), 0, u8::MAX];
    others.retain(|&v| v != VERSION);
    for v in others {
        let mut b = good.clone();
        b[0] = v;
        assert_eq!(
            Envelope::decode(&b),
            Err(DecodeError::Version(v)),
            "version {v} (this build speaks {VERSION})"
        );
    }
}

/// The label template of a link key as `docs/NETWORK.md` writes it:
/// `HMAC-SHA256(master, "<template>")`.
fn documented_label_template() -> &'static str {
    let open = "HMAC-SHA256(master, \"";
    let start = NETWORK_MD
        .find(open)
        .expect("docs/NETWORK.md documents the link key as HMAC-SHA256(master, \"...\")")
        + open.len();
    let len = NETWORK_MD[start..]
        .find('"')
        .expect("the label's closing quote");
    &NETWORK_MD[start..start + len]
}

/// One endpoint as the documentation names it: layer name, agent number or `all`.
type Named = (&'static str, &'static str);

fn documented_label(run: &str, from: Named, to: Named) -> String {
    let t = documented_label_template();
    for p in [
        "<run>",
        "<from layer>",
        "<from agent>",
        "<to layer>",
        "<to agent>",
    ] {
        assert!(t.contains(p), "the documented label {t:?} lacks {p}");
    }
    let label = t
        .replace("<run>", run)
        .replace("<from layer>", from.0)
        .replace("<from agent>", from.1)
        .replace("<to layer>", to.0)
        .replace("<to agent>", to.1);
    assert!(
        !label.contains('<') && !label.contains('>'),
        "unfilled placeholder in {label:?}"
    );
    label
}

fn hmac(key: &[u8], data: &[u8]) -> [u8; 32] {
    let mut mac = Hmac::<Sha256>::new_from_slice(key).unwrap();
    mac.update(data);
    mac.finalize().into_bytes().into()
}

fn endpoint(n: Named) -> Endpoint {
    let layer = match n.0 {
        "physical" => Layer::Physical,
        "auxiliary" => Layer::Auxiliary,
        other => panic!("no layer {other}"),
    };
    Endpoint::new(
        layer,
        if n.1 == "all" {
            0
        } else {
            n.1.parse().unwrap()
        },
    )
}

/// Catches a link-key derivation that differs from `docs/NETWORK.md` (e.g. `from` and
/// `to` swapped in the label): the key is recomputed here as
/// `HMAC-SHA256(master, label)` with the label filled in from the documentation's own
/// template, and the tag `link_key(..).seal` puts on a message must be
/// `HMAC-SHA256(that key, the bytes before the tag)`. The two directions of a link must
/// have different keys.
#[test]
fn link_keys_follow_the_documented_derivation() {
    // The documentation's example is its template filled in.
    let example = documented_label(
        "paper-simulation",
        ("auxiliary", "all"),
        ("physical", "all"),
    );
    assert!(
        NETWORK_MD.contains(&format!("`{example}`")),
        "docs/NETWORK.md's example label is not {example:?}"
    );
    let master_bytes: [u8; 32] = std::array::from_fn(|i| (i as u8).wrapping_mul(37) ^ 0x5A);
    let master = MasterKey::from_bytes(master_bytes);
    let run = "pin-run";
    let links: [(Named, Named); 4] = [
        (("physical", "2"), ("auxiliary", "all")),
        (("auxiliary", "all"), ("physical", "all")),
        (("auxiliary", "3"), ("auxiliary", "1")),
        (("physical", "all"), ("auxiliary", "5")),
    ];
    let env = envelope();
    for (from, to) in links {
        let label = documented_label(run, from, to);
        let key = hmac(&master_bytes, label.as_bytes());
        let sealed = master
            .link_key(run, endpoint(from), endpoint(to))
            .seal(&env);
        let body = sealed.len() - TAG_LEN;
        assert_eq!(
            sealed[body..],
            hmac(&key, &sealed[..body]),
            "the tag on {from:?} -> {to:?} is not made with the key of label {label:?}"
        );
        let reverse = master.link_key(run, endpoint(to), endpoint(from));
        assert_ne!(
            master.link_key(run, endpoint(from), endpoint(to)),
            reverse,
            "{from:?} -> {to:?} and back share a key"
        );
        assert!(
            !reverse.verify(&sealed),
            "{to:?} -> {from:?} verifies {from:?} -> {to:?}"
        );
    }
}

/// Catches a `[network]` fault key dropped from the global faults (e.g. `jitter`, which
/// nothing else set): every global fault reaches `faults_of` on links without their own
/// entry, and a link's entry replaces all of them.
#[test]
fn global_network_faults_reach_every_link() {
    let text = format!(
        "{PAPER}\n[network]\nloss = 0.1\ndelay = 0.02\njitter = 0.2\nreorder = 0.05\nduplicate = 0.03\nlinks = [{{ from = 1, to = 2, delay = 0.5 }}]\n"
    );
    let ns = load_text(&text, Path::new("p.toml"), "p", &[]).unwrap();
    let global = Faults {
        loss: 0.1,
        delay: 0.02,
        jitter: 0.2,
        reorder: 0.05,
        duplicate: 0.03,
    };
    for (from, to) in [
        ("physical", "auxiliary"),
        ("auxiliary", "physical"),
        ("physical", "attacker"),
        ("2", "1"),
    ] {
        assert_eq!(ns.network.faults_of(from, to), global, "{from} -> {to}");
    }
    assert_eq!(
        ns.network.faults_of("1", "2"),
        Faults {
            delay: 0.5,
            ..Faults::default()
        }
    );
    // The same through an override.
    let ns = load_text(
        PAPER,
        Path::new("p.toml"),
        "p",
        &["network.jitter=0.3".into()],
    )
    .unwrap();
    assert_eq!(ns.network.faults_of("physical", "auxiliary").jitter, 0.3);
}

/// `docs/SCENARIO.md`'s `[network]` rows are the parser's keys: every key of
/// `config::KEYS` has a row and every row is a key, and the same for the keys of one
/// entry of `network.links` (taken from the parser's message for an unknown one).
#[test]
fn the_scenario_key_table_lists_every_network_key() {
    use auxlayer_net::config::{parse_network, KEYS};
    use std::collections::BTreeSet;
    let doc = include_str!("../../../docs/SCENARIO.md");
    let rows: BTreeSet<String> = doc
        .lines()
        .filter_map(|l| l.strip_prefix("| `network."))
        .filter_map(|l| l.split('`').next())
        .map(str::to_string)
        .collect();
    let mut keys: BTreeSet<String> = KEYS.iter().map(|(k, _)| k.to_string()).collect();
    let probe: toml::Value =
        toml::from_str("links = [{ from = \"physical\", to = \"auxiliary\", zz_not_a_key = 1 }]")
            .unwrap();
    let e = parse_network(Some(&probe))
        .expect_err("an unknown key in a link")
        .to_string();
    let at = e
        .find("expected one of")
        .expect("the link's keys are listed");
    let link_keys: Vec<&str> = e[at..].split('`').skip(1).step_by(2).collect();
    assert!(link_keys.contains(&"loss"), "{e}");
    keys.extend(link_keys.iter().map(|k| format!("links[].{k}")));
    // `network.ros2`'s keys, from the parser's message for an unknown one.
    let probe: toml::Value = toml::from_str("ros2 = { zz_not_a_key = 1 }").unwrap();
    let e = parse_network(Some(&probe))
        .expect_err("an unknown key in ros2")
        .to_string();
    let at = e.find("expected one of").expect("the ros2 keys are listed");
    let ros2_keys: Vec<&str> = e[at..].split('`').skip(1).step_by(2).collect();
    assert!(ros2_keys.contains(&"domain"), "{e}");
    keys.extend(ros2_keys.iter().map(|k| format!("ros2.{k}")));
    assert_eq!(
        rows, keys,
        "docs/SCENARIO.md's [network] rows against the parser's keys"
    );
}

/// `docs/SCENARIO.md`'s default column for `[network]` (and for one entry of
/// `network.links`) is the parser's: each default cell is what `NetworkConfig`'s
/// `Default` (the parser's fallbacks, written once in `config.rs`) holds for that key.
/// `record_dt` has no value of its own (it falls back on the scenario's).
#[test]
fn the_scenario_key_table_gives_the_parsers_network_defaults() {
    use auxlayer_net::config::{parse_network, NetworkConfig};
    let doc = include_str!("../../../docs/SCENARIO.md");
    let config = toml::Value::try_from(NetworkConfig::default()).expect("serializable");
    let probe: toml::Value =
        toml::from_str("links = [{ from = \"physical\", to = \"auxiliary\" }]").unwrap();
    let with_link = toml::Value::try_from(parse_network(Some(&probe)).expect("a valid link"))
        .expect("serializable");
    let link = &with_link["links"][0];
    // `ros2` is absent by default; its keys' defaults are those of an empty table.
    let probe: toml::Value = toml::from_str("ros2 = {}").unwrap();
    let with_ros2 = toml::Value::try_from(parse_network(Some(&probe)).expect("an empty ros2"))
        .expect("serializable");
    let ros2 = &with_ros2["ros2"];
    let says = |cell: &str, v: &toml::Value| match v {
        toml::Value::String(s) => cell == format!("`\"{s}\"`"),
        toml::Value::Boolean(b) => cell == b.to_string(),
        toml::Value::Integer(i) => cell.replace(',', "").parse::<f64>() == Ok(*i as f64),
        toml::Value::Float(x) => cell.replace(',', "").parse::<f64>() == Ok(*x),
        toml::Value::Array(a) => a.is_empty() && cell == "`[]`",
        _ => false,
    };
    let mut checked = 0;
    let mut wrong = Vec::new();
    for line in doc.lines() {
        let Some(rest) = line.strip_prefix("| `network.") else {
            continue;
        };
        let key = rest.split('`').next().unwrap_or("");
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let cell = cells[5];
        if cell == "required" {
            continue;
        }
        let value = match (key.strip_prefix("links[]."), key.strip_prefix("ros2.")) {
            (Some(k), _) => link.get(k),
            (_, Some(k)) => ros2.get(k),
            _ => config.get(key),
        };
        match value {
            None if key == "record_dt" && cell == "`solver.record_dt`" => {}
            None if key == "ros2" && cell == "none" => checked += 1,
            None => wrong.push(format!("network.{key}: documented {cell:?}, no default")),
            Some(v) if !says(cell, v) => wrong.push(format!(
                "network.{key}: documented {cell:?}, the parser's {v}"
            )),
            Some(_) => checked += 1,
        }
    }
    assert!(checked >= 15, "only {checked} network defaults found");
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
