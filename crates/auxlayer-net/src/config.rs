//! The `[network]` section of a scenario file, and reading a scenario that has one.
//!
//! The library's scenario parser rejects unknown sections, so [`load`] removes
//! `[network]` from the TOML (after applying the `--set` overrides, which may name
//! `network.*` keys) and hands the rest to `auxlayer::scenario::parse_file`.

use crate::error::{NetError, Result};
use auxlayer::number::number;
use auxlayer::scenario::{apply_override, parse_file};
use auxlayer::Scenario;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Faults of one directed link or of all links.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Faults {
    /// Probability that a message is lost.
    #[serde(default)]
    pub loss: f64,
    /// Fixed delay, seconds of run time.
    #[serde(default)]
    pub delay: f64,
    /// Extra uniform delay in `[0, jitter]`, seconds of run time.
    #[serde(default)]
    pub jitter: f64,
    /// Probability that a message is held back behind the next one.
    #[serde(default)]
    pub reorder: f64,
    /// Probability that a message is sent twice.
    #[serde(default)]
    pub duplicate: f64,
}

impl Faults {
    /// Whether any fault is on.
    pub fn any(&self) -> bool {
        *self != Faults::default()
    }
}

/// Faults of one directed link, `from -> to`: agents 1-based, or the layer names
/// `"physical"`/`"auxiliary"` for the inter-layer links of one node per layer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkFaults {
    /// Sender: a layer name, or a physical agent's number (physical links).
    pub from: toml::Value,
    /// Receiver.
    pub to: toml::Value,
    /// Probability of loss.
    #[serde(default)]
    pub loss: f64,
    /// Delay, seconds of run time.
    #[serde(default)]
    pub delay: f64,
    /// Jitter, seconds of run time.
    #[serde(default)]
    pub jitter: f64,
    /// Probability of reordering.
    #[serde(default)]
    pub reorder: f64,
    /// Probability of duplication.
    #[serde(default)]
    pub duplicate: f64,
}

impl LinkFaults {
    /// The link's faults.
    pub fn faults(&self) -> Faults {
        Faults {
            loss: self.loss,
            delay: self.delay,
            jitter: self.jitter,
            reorder: self.reorder,
            duplicate: self.duplicate,
        }
    }
}

/// Where the attack `d` is applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum AttackMode {
    /// By the attacker node, in flight on the physical links (default).
    #[default]
    Relay,
    /// By the physical node itself, `d(x, t)` of the model (no attacker node).
    Local,
}

/// `[network]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkConfig {
    /// Wall-clock speed-up: 10 runs ten times faster than real time (default 1).
    #[serde(default = "one")]
    pub time_scale: f64,
    /// Controller ticks per second of run time when `[hardware] controller_rate` is not
    /// set (default 1000); event rules are checked at every tick.
    #[serde(default = "default_tick_rate")]
    pub tick_rate: f64,
    /// Authenticate the auxiliary layer's and the inter-layer messages (default true).
    #[serde(default = "yes")]
    pub authenticate: bool,
    /// Largest age of a message's sample time on arrival, seconds of run time
    /// (default 0.5); older ones are dropped as stale.
    #[serde(default = "default_max_age")]
    pub max_age: f64,
    /// With the attacker relay, the physical node puts the attacked links' values on the
    /// wire every this many ticks (default 5; the values received are held between).
    #[serde(default = "default_link_every")]
    pub link_every: u64,
    /// Where the attack is applied (default "relay": the attacker node).
    #[serde(default)]
    pub attack: AttackMode,
    /// Recording interval of the nodes' logs, seconds of run time (default: the
    /// scenario's `solver.record_dt`).
    #[serde(default)]
    pub record_dt: Option<f64>,
    /// Probability that a message on any link is lost.
    #[serde(default)]
    pub loss: f64,
    /// Delay of every message, seconds of run time.
    #[serde(default)]
    pub delay: f64,
    /// Extra uniform delay in `[0, jitter]`, seconds of run time.
    #[serde(default)]
    pub jitter: f64,
    /// Probability that a message is held back behind the next one.
    #[serde(default)]
    pub reorder: f64,
    /// Probability that a message is sent twice.
    #[serde(default)]
    pub duplicate: f64,
    /// Seed of the faults.
    #[serde(default)]
    pub seed: u64,
    /// Faults of single links (replace the global ones on that link).
    #[serde(default)]
    pub links: Vec<LinkFaults>,
    /// ROS 2 over rmw_zenoh (`--ros2` turns it on with the defaults).
    #[serde(default)]
    pub ros2: Option<Ros2Config>,
    /// With external robots: the longest a robot may go without a pose report, seconds
    /// of wall time (default 1).
    #[serde(default = "one")]
    pub robot_timeout: f64,
}

/// `[network] ros2 = { ... }`: the ROS 2 graph the layer nodes join
/// (`docs/NETWORK.md`, "ROS 2 over rmw_zenoh").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ros2Config {
    /// The ROS domain (`ROS_DOMAIN_ID`), default 0.
    #[serde(default)]
    pub domain: u32,
    /// The nodes' namespace: `""` (none, the default) or `/name`.
    #[serde(default)]
    pub namespace: String,
    /// `"jazzy"` (RIHS01 type hashes, the default) or `"humble"` (none).
    #[serde(default = "jazzy")]
    pub distro: String,
    /// `"simulated"` (the default: the physical node integrates the robots) or
    /// `"external"` (robots on ROS 2 report their poses and take `cmd_vel`).
    #[serde(default = "simulated")]
    pub robots: String,
    /// The external robots' pose reports: `"pose2d"` (`geometry_msgs/msg/Pose2D` on
    /// `/robot<i>/pose`, the default) or `"odometry"` (`nav_msgs/msg/Odometry` on
    /// `/robot<i>/odom`).
    #[serde(default = "pose2d")]
    pub pose: String,
}

fn jazzy() -> String {
    "jazzy".into()
}
fn simulated() -> String {
    "simulated".into()
}
fn pose2d() -> String {
    "pose2d".into()
}

impl Default for Ros2Config {
    fn default() -> Self {
        toml::from_str("").expect("defaults")
    }
}

/// The keys of `network.ros2`, each with what it expects.
pub const ROS2_KEYS: &[(&str, &str)] = &[
    ("domain", "a whole number from 0 to 232 (the ROS domain)"),
    ("namespace", "\"\" or an absolute ROS name such as \"/lab\""),
    ("distro", "\"jazzy\" or \"humble\""),
    ("robots", "\"simulated\" or \"external\""),
    ("pose", "\"pose2d\" or \"odometry\""),
];

impl Ros2Config {
    /// Checks the values; the message names the key.
    pub fn validate(&self) -> Result<()> {
        let what = |k: &str| ROS2_KEYS.iter().find(|(n, _)| *n == k).map_or("", |r| r.1);
        if self.domain > 232 {
            return Err(NetError::Config(format!(
                "`network.ros2.domain` = {}: expected {}",
                self.domain,
                what("domain")
            )));
        }
        if !self.namespace.is_empty() {
            if let Err(e) = auxlayer_ros::rmw::qualified_topic(&self.namespace, "x") {
                return Err(NetError::Config(format!(
                    "`network.ros2.namespace` = {:?}: expected {} ({e})",
                    self.namespace,
                    what("namespace")
                )));
            }
        }
        for (k, v, ok) in [
            ("distro", &self.distro, ["jazzy", "humble"]),
            ("robots", &self.robots, ["simulated", "external"]),
            ("pose", &self.pose, ["pose2d", "odometry"]),
        ] {
            if !ok.contains(&v.as_str()) {
                return Err(NetError::Config(format!(
                    "`network.ros2.{k}` = {v:?}: expected {}",
                    what(k)
                )));
            }
        }
        Ok(())
    }

    /// The distribution whose format is spoken.
    pub fn distro(&self) -> auxlayer_ros::rmw::Distro {
        auxlayer_ros::rmw::Distro::parse(&self.distro).unwrap_or_default()
    }

    /// Whether the robots are external.
    pub fn external_robots(&self) -> bool {
        self.robots == "external"
    }
}

fn one() -> f64 {
    1.0
}
fn yes() -> bool {
    true
}
fn default_tick_rate() -> f64 {
    1000.0
}
fn default_link_every() -> u64 {
    5
}
fn default_max_age() -> f64 {
    0.5
}

impl Default for NetworkConfig {
    fn default() -> Self {
        toml::from_str("").expect("defaults")
    }
}

impl NetworkConfig {
    /// The faults of every link without its own entry.
    pub fn faults(&self) -> Faults {
        Faults {
            loss: self.loss,
            delay: self.delay,
            jitter: self.jitter,
            reorder: self.reorder,
            duplicate: self.duplicate,
        }
    }

    /// Checks the values; the message names the key.
    pub fn validate(&self) -> Result<()> {
        let pos = |k: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(NetError::Config(format!(
                    "`network.{k}` = {v}: expected a positive number"
                )))
            }
        };
        pos("time_scale", self.time_scale)?;
        pos("tick_rate", self.tick_rate)?;
        pos("max_age", self.max_age)?;
        if let Some(r) = self.record_dt {
            pos("record_dt", r)?;
        }
        if self.link_every == 0 {
            return Err(NetError::Config(
                "`network.link_every` = 0: expected a whole number of ticks >= 1".into(),
            ));
        }
        let check = |prefix: &str, f: &Faults| -> Result<()> {
            for (k, v) in [
                ("loss", f.loss),
                ("reorder", f.reorder),
                ("duplicate", f.duplicate),
            ] {
                if !(0.0..=1.0).contains(&v) {
                    return Err(NetError::Config(format!(
                        "`{prefix}{k}` = {v}: expected a probability in [0, 1]"
                    )));
                }
            }
            for (k, v) in [("delay", f.delay), ("jitter", f.jitter)] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(NetError::Config(format!(
                        "`{prefix}{k}` = {v}: expected seconds >= 0"
                    )));
                }
            }
            Ok(())
        };
        pos("robot_timeout", self.robot_timeout)?;
        if let Some(r) = &self.ros2 {
            r.validate()?;
        }
        check("network.", &self.faults())?;
        for (i, l) in self.links.iter().enumerate() {
            check(&format!("network.links[{i}]."), &l.faults())?;
            for (k, v) in [("from", &l.from), ("to", &l.to)] {
                let ok = match v {
                    toml::Value::Integer(a) => *a >= 1,
                    toml::Value::String(s) => s == "physical" || s == "auxiliary",
                    _ => false,
                };
                if !ok {
                    return Err(NetError::Config(format!(
                        "`network.links[{i}].{k}` = {v}: expected an agent number (>= 1) or \"physical\" / \"auxiliary\""
                    )));
                }
            }
        }
        Ok(())
    }

    /// The faults of the directed link `from -> to` (names as in [`LinkFaults`]).
    pub fn faults_of(&self, from: &str, to: &str) -> Faults {
        let name = |v: &toml::Value| match v {
            toml::Value::Integer(a) => a.to_string(),
            toml::Value::String(s) => s.clone(),
            other => other.to_string(),
        };
        self.links
            .iter()
            .find(|l| name(&l.from) == from && name(&l.to) == to)
            .map_or(self.faults(), LinkFaults::faults)
    }

    /// The seed of the directed link `from -> to`'s faults.
    pub fn seed_of(&self, from: &str, to: &str) -> u64 {
        let mut h = self.seed ^ 0x005E_ED0F_FA17;
        for b in from.bytes().chain([b'>']).chain(to.bytes()) {
            h = (h ^ b as u64).wrapping_mul(0x0100_0000_01B3);
        }
        h
    }
}

/// The keys of `[network]`, each with what it expects (`docs/SCENARIO.md` lists them).
pub const KEYS: &[(&str, &str)] = &[
    ("time_scale", "a positive number (the wall-clock speed-up)"),
    (
        "tick_rate",
        "a positive number (controller ticks per second of run time)",
    ),
    ("authenticate", "true or false"),
    ("max_age", "a positive number of seconds"),
    ("link_every", "a whole number of ticks >= 1"),
    ("attack", "\"relay\" or \"local\""),
    ("record_dt", "a positive number of seconds"),
    ("loss", "a probability in [0, 1]"),
    ("delay", "seconds >= 0"),
    ("jitter", "seconds >= 0"),
    ("reorder", "a probability in [0, 1]"),
    ("duplicate", "a probability in [0, 1]"),
    ("seed", "a whole number >= 0"),
    (
        "links",
        "a list of tables { from, to, loss, delay, jitter, reorder, duplicate }",
    ),
    (
        "ros2",
        "a table { domain, namespace, distro, robots, pose }",
    ),
    ("robot_timeout", "a positive number of seconds"),
];

/// An unknown key of the section `section` as the scenario's own sections word it
/// (`` `solver.rtoll` = 1: unknown field `rtoll`, expected one of ...; a misspelling of
/// `rtol`? ``).
fn unknown_field(section: &str, k: &str, val: &toml::Value, keys: &[(&str, &str)]) -> NetError {
    let names = key_list(keys);
    let hint = auxlayer::scenario::misspelling_of(k, keys.iter().map(|(k, _)| *k))
        .map_or(String::new(), |m| format!("; a misspelling of `{m}`?"));
    NetError::Config(format!(
        "`{section}.{k}` = {val}: unknown field `{k}`, expected one of {names}{hint}"
    ))
}

/// The keys of a section, `` `a`, `b` ``.
fn key_list(keys: &[(&str, &str)]) -> String {
    let names: Vec<String> = keys.iter().map(|(k, _)| format!("`{k}`")).collect();
    names.join(", ")
}

/// Checks the keys of `network.ros2` one at a time, so that a message names the key.
fn check_ros2_keys(v: &toml::Value) -> Result<()> {
    let table = v.as_table().ok_or_else(|| {
        NetError::Config(format!(
            "`network.ros2` = {v}: expected a table of the keys {}",
            key_list(ROS2_KEYS)
        ))
    })?;
    for (k, val) in table {
        let Some((_, expected)) = ROS2_KEYS.iter().find(|(name, _)| name == k) else {
            return Err(unknown_field("network.ros2", k, val, ROS2_KEYS));
        };
        let one: toml::Value = toml::Value::Table([(k.clone(), val.clone())].into_iter().collect());
        if one.try_into::<Ros2Config>().is_err() {
            return Err(NetError::Config(format!(
                "`network.ros2.{k}` = {val}: expected {expected}"
            )));
        }
    }
    Ok(())
}

/// The message of `e` with the note that names the override when a `--set` of
/// `overrides` set a key the message names (`` `network.loss` = 2: ...``), as the
/// scenario's own errors have it.
pub fn set_noted(e: NetError, overrides: &[String]) -> String {
    let m = e.to_string();
    let note = auxlayer::scenario::set_note_in(&m, overrides);
    format!("{m}{note}")
}

/// Reads and checks a scenario's `[network]` section (`None`: the defaults). Every
/// message names the key (`network.<key>`), the value and what was expected.
pub fn parse_network(net: Option<&toml::Value>) -> Result<NetworkConfig> {
    let Some(v) = net else {
        return Ok(NetworkConfig::default());
    };
    let table = v.as_table().ok_or_else(|| {
        NetError::Config(format!(
            "`network` = {v}: expected a table of the keys {}",
            key_list(KEYS)
        ))
    })?;
    for (k, val) in table {
        let Some((_, expected)) = KEYS.iter().find(|(name, _)| name == k) else {
            return Err(unknown_field("network", k, val, KEYS));
        };
        if k == "ros2" {
            check_ros2_keys(val)?;
        }
        // Each key alone, so that a wrong type is reported with its key.
        let one: toml::Value = toml::Value::Table([(k.clone(), val.clone())].into_iter().collect());
        if let Err(e) = one.try_into::<NetworkConfig>() {
            let detail = if k == "links" {
                format!(" ({})", e.message())
            } else {
                String::new()
            };
            return Err(NetError::Config(format!(
                "`network.{k}` = {val}: expected {expected}{detail}"
            )));
        }
    }
    let network: NetworkConfig = v
        .clone()
        .try_into()
        .map_err(|e: toml::de::Error| NetError::Config(format!("[network]: {}", e.message())))?;
    network.validate()?;
    Ok(network)
}

/// A scenario with its network settings.
#[derive(Debug)]
pub struct NetScenario {
    /// The validated scenario (without `[network]`).
    pub scenario: Scenario,
    /// `[network]`.
    pub network: NetworkConfig,
    /// The scenario file as TOML after the overrides, `[network]` included (what the
    /// nodes of a run read).
    pub text: String,
}

/// Reads a scenario file with an optional `[network]` section. `overrides` may name
/// `network.*` keys as well as the library's.
pub fn load(path: &Path, overrides: &[String]) -> Result<NetScenario> {
    let text = std::fs::read_to_string(path).map_err(NetError::io("read", &path))?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    load_text(&text, path, &stem, overrides)
}

/// [`load`] for a text already read (`origin` names it in messages).
pub fn load_text(
    text: &str,
    origin: &Path,
    default_name: &str,
    overrides: &[String],
) -> Result<NetScenario> {
    let mut value: toml::Value = toml::from_str(text).map_err(|e| {
        NetError::Config(format!(
            "{}: not valid TOML: {}",
            origin.display(),
            e.message()
        ))
    })?;
    for ov in overrides {
        apply_override(&mut value, ov)
            .map_err(|e| NetError::Config(format!("{}: {e}", origin.display())))?;
    }
    let table = value.as_table_mut().expect("a TOML document is a table");
    let net = table.remove("network");
    let network = parse_network(net.as_ref()).map_err(|e| {
        NetError::Config(format!("{}: {}", origin.display(), set_noted(e, overrides)))
    })?;
    let rest = toml::to_string(&value).expect("a TOML value serializes");
    let file = parse_file(&rest, origin, &[])?;
    let scenario =
        Scenario::from_file(file, default_name).map_err(|e| e.in_file(origin, overrides))?;
    if scenario.attack.memory().is_some() && network.attack == AttackMode::Local {
        return Err(NetError::Config(format!(
            "{}: `attack.kind` = \"{}\" with `network.attack` = \"local\": expected `network.attack` = \"relay\" (this attack acts on what the links carried in the past, which only an attacker on the links sees: the nodes cannot evaluate it on their own)",
            origin.display(),
            scenario.attack.name()
        )));
    }
    check_timing(&scenario, &network).map_err(|e| {
        NetError::Config(format!("{}: {}", origin.display(), set_noted(e, overrides)))
    })?;
    if let Some(v) = net {
        table_insert(&mut value, v);
    }
    let text = toml::to_string(&value).expect("a TOML value serializes");
    Ok(NetScenario {
        scenario,
        network,
        text,
    })
}

/// The controller tick period, seconds of run time: `[hardware] controller_rate`'s when
/// the scenario sets one, else `1 / [network] tick_rate`.
pub fn tick_period(sc: &Scenario, net: &NetworkConfig) -> f64 {
    sc.hardware.controller_period.unwrap_or(1.0 / net.tick_rate)
}

/// Most controller ticks a run may take (at 1000 Hz, about 11.6 days of run time).
pub const MAX_TICKS: f64 = 1e9;

/// Most ticks per second of wall time (`tick_rate x time_scale`): a tick shorter than a
/// microsecond of wall clock cannot be held by a sleeping loop.
pub const MAX_WALL_TICK_RATE: f64 = 1e6;

/// Checks that the run's ticks can be taken and held: at most [`MAX_TICKS`] over the
/// horizon, at most [`MAX_WALL_TICK_RATE`] per second of wall time, and a delay on the
/// links shorter than the horizon (or nothing would ever arrive).
pub fn check_timing(sc: &Scenario, net: &NetworkConfig) -> Result<()> {
    let tick = tick_period(sc, net);
    let rate = 1.0 / tick;
    let key = if sc.hardware.controller_period.is_some() {
        "hardware.controller_rate"
    } else {
        "network.tick_rate"
    };
    let ticks = sc.t_end / tick;
    if ticks.is_nan() || ticks > MAX_TICKS {
        return Err(NetError::Config(format!(
            "`{key}` = {}: expected at most {} ticks per second for t_end = {} s (the run would take {} ticks, more than {})",
            number(rate),
            number(MAX_TICKS / sc.t_end),
            sc.t_end,
            number(ticks),
            number(MAX_TICKS)
        )));
    }
    let wall = rate * net.time_scale;
    if wall.is_nan() || wall > MAX_WALL_TICK_RATE {
        return Err(NetError::Config(format!(
            "`network.time_scale` = {} with `{key}` = {}: expected at most {} ticks per second of wall time (here {}: a tick shorter than a microsecond of wall clock cannot be held); lower the time scale to at most {}",
            net.time_scale,
            number(rate),
            number(MAX_WALL_TICK_RATE),
            number(wall),
            number(MAX_WALL_TICK_RATE / rate)
        )));
    }
    let mut delays = vec![("network.delay".to_string(), net.delay)];
    for (i, l) in net.links.iter().enumerate() {
        delays.push((format!("network.links[{i}].delay"), l.delay));
    }
    for (key, delay) in delays {
        if delay >= sc.t_end {
            return Err(NetError::Config(format!(
                "`{key}` = {delay}: expected a delay shorter than t_end = {} s: no message would ever arrive",
                sc.t_end
            )));
        }
    }
    Ok(())
}

fn table_insert(value: &mut toml::Value, net: toml::Value) {
    value
        .as_table_mut()
        .expect("a table")
        .insert("network".into(), net);
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER: &str = include_str!("../../../scenarios/paper-simulation.toml");

    #[test]
    fn a_scenario_without_network_has_the_defaults() {
        let s = load_text(PAPER, Path::new("p.toml"), "p", &[]).unwrap();
        assert_eq!(s.network, NetworkConfig::default());
        assert_eq!(s.network.time_scale, 1.0);
        assert!(s.network.authenticate);
        assert_eq!(s.scenario.name, "paper-simulation");
    }

    /// The attacks on the links' past run with the attacker on the links (the default),
    /// and are refused, naming both keys, when the nodes would evaluate them alone.
    #[test]
    fn attacks_that_read_the_past_need_the_attacker_on_the_links() {
        for attack in [
            "attack={kind=\"dos\", period=2.0, duration=1.0}",
            "attack={kind=\"replay\", links=[{from=1, to=2}], record_from=0.0, record_to=1.0, start=2.0}",
        ] {
            assert!(load_text(PAPER, Path::new("p.toml"), "p", &[attack.into()]).is_ok());
            let local = [attack.into(), "network.attack=\"local\"".into()];
            let e = load_text(PAPER, Path::new("p.toml"), "p", &local).unwrap_err().to_string();
            assert!(e.contains("`attack.kind`") && e.contains("`network.attack` = \"relay\""), "{e}");
        }
        let ramp = "attack={kind=\"ramp\", links=[{from=1, to=2}], slope=1.0, cap=2.0}";
        assert!(load_text(PAPER, Path::new("p.toml"), "p", &[ramp.into()]).is_ok());
    }

    #[test]
    fn network_keys_and_overrides() {
        let text = format!(
            "{PAPER}\n[network]\ntime_scale = 10.0\nloss = 0.3\nlinks = [{{ from = \"physical\", to = \"auxiliary\", delay = 0.05 }}]\n"
        );
        let s = load_text(
            &text,
            Path::new("p.toml"),
            "p",
            &["network.seed=4".into(), "auxiliary.beta=2.5".into()],
        )
        .unwrap();
        assert_eq!(s.network.time_scale, 10.0);
        assert_eq!(s.network.seed, 4);
        assert_eq!(s.scenario.beta, 2.5);
        assert_eq!(s.network.faults_of("physical", "auxiliary").delay, 0.05);
        assert_eq!(s.network.faults_of("physical", "auxiliary").loss, 0.0);
        assert_eq!(s.network.faults_of("auxiliary", "physical").loss, 0.3);
        assert!(s.text.contains("[network]"));
    }

    #[test]
    fn bad_network_keys_are_named() {
        let bad = |extra: &str| {
            load_text(
                &format!("{PAPER}\n[network]\n{extra}\n"),
                Path::new("p.toml"),
                "p",
                &[],
            )
            .unwrap_err()
            .to_string()
        };
        assert!(bad("loss = 1.5").contains("network.loss"));
        assert!(bad("time_scale = 0.0").contains("network.time_scale"));
        assert!(bad("speed = 2").contains("speed"));
        assert!(bad("links = [{ from = 0, to = 2 }]").contains("network.links[0].from"));
        assert!(bad("link_every = 0").contains("`network.link_every` = 0"));
    }

    #[test]
    fn a_wrong_type_names_the_key_the_value_and_what_was_expected() {
        let bad = |extra: &str| {
            load_text(
                PAPER,
                Path::new("p.toml"),
                "p",
                &[format!("network.{extra}")],
            )
            .unwrap_err()
            .to_string()
        };
        let e = bad("tick_rate=\"abc\"");
        assert!(
            e.contains("`network.tick_rate` = \"abc\": expected a positive number"),
            "{e}"
        );
        let e = bad("attack=\"remote\"");
        assert!(
            e.contains("`network.attack` = \"remote\": expected \"relay\" or \"local\""),
            "{e}"
        );
        let e = bad("bogus=1");
        assert!(
            e.contains("`network.bogus` = 1: unknown field `bogus`, expected one of `time_scale`,"),
            "{e}"
        );
        let e = bad("links=[{from=1,to=2,speed=3}]");
        assert!(
            e.contains("`network.links` = ") && e.contains("speed"),
            "{e}"
        );
    }

    #[test]
    fn ros2_keys_are_checked_one_by_one_naming_the_key() {
        let with = |extra: &str| {
            load_text(
                PAPER,
                Path::new("p.toml"),
                "p",
                &[format!("network.{extra}")],
            )
        };
        let ok = with("ros2={domain=3,namespace=\"/lab\",distro=\"humble\"}").unwrap();
        let r = ok.network.ros2.unwrap();
        assert_eq!((r.domain, r.namespace.as_str()), (3, "/lab"));
        assert_eq!(r.distro(), auxlayer_ros::rmw::Distro::Humble);
        assert!(!r.external_robots());
        assert_eq!(ok.network.robot_timeout, 1.0);
        let none = with("seed=1").unwrap();
        assert_eq!(none.network.ros2, None, "off unless asked for");
        for (extra, want) in [
            (
                "ros2={distro=\"iron\"}",
                "`network.ros2.distro` = \"iron\": expected \"jazzy\" or \"humble\"",
            ),
            (
                "ros2={domain=\"x\"}",
                "`network.ros2.domain` = \"x\": expected a whole number",
            ),
            (
                "ros2={domain=300}",
                "`network.ros2.domain` = 300: expected a whole number from 0 to 232",
            ),
            (
                "ros2={namespace=\"lab\"}",
                "`network.ros2.namespace` = \"lab\": expected",
            ),
            (
                "ros2={robots=\"real\"}",
                "`network.ros2.robots` = \"real\": expected \"simulated\" or \"external\"",
            ),
            (
                "ros2={pose=\"odom\"}",
                "`network.ros2.pose` = \"odom\": expected \"pose2d\" or \"odometry\"",
            ),
            (
                "ros2={zz=1}",
                "`network.ros2.zz` = 1: unknown field `zz`, expected one of `domain`",
            ),
            ("ros2=5", "`network.ros2` = 5: expected a table"),
            (
                "robot_timeout=0",
                "`network.robot_timeout` = 0: expected a positive number",
            ),
        ] {
            let e = with(extra).unwrap_err().to_string();
            assert!(e.contains(want), "{extra}: {e}");
        }
    }
}
