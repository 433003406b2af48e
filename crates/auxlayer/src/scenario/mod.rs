//! Scenario files: the raw TOML data ([`ScenarioFile`]) and its validation, once, into a
//! [`Scenario`] that nothing downstream re-validates.
//!
//! Unknown keys are errors. Any key can be overridden before validation with
//! `section.key=value` (the value is TOML: `2.5`, `"euler"`, `[1, 2]`).

use crate::attack::{self, Attack, LinkInjection};
use crate::design::{pinned_system_matrix, DesignNorms, LayerDesign, DENSE_MAX};
use crate::dynamics::{AgentDynamics, SingleIntegrator};
use crate::error::{Error, Result};
use crate::graph::{pinned_vector, Generator, Graph, Limits};
use crate::linalg::MatrixNorm;
use crate::robot::{Unicycle, UnicycleFile};
use crate::sim::{AgentEvents, Method, Recording, SolverConfig};
use crate::trigger::{self, RuleKind, Scope};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A scenario file as written (the contract: keys may be added, never renamed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Name used in outputs; defaults to the file's stem.
    #[serde(default)]
    pub name: Option<String>,
    /// Horizon, seconds.
    pub t_end: f64,
    /// The physical layer.
    pub physical: PhysicalFile,
    /// The auxiliary layer.
    pub auxiliary: AuxiliaryFile,
    /// The attack (default: none).
    #[serde(default)]
    pub attack: AttackFile,
    /// The inter-layer trigger.
    pub trigger: TriggerFile,
    /// Solver settings (defaults documented on [`SolverFile`]).
    #[serde(default)]
    pub solver: SolverFile,
    /// Agent dynamics (default: single integrators, the paper's model).
    #[serde(default, skip_serializing_if = "DynamicsFile::is_default")]
    pub dynamics: DynamicsFile,
    /// Hardware effects, each off by default.
    #[serde(default, skip_serializing_if = "HardwareFile::is_default")]
    pub hardware: HardwareFile,
    /// What a run records (defaults documented on [`OutputFile`]).
    #[serde(default, skip_serializing_if = "OutputFile::is_default")]
    pub output: OutputFile,
    /// Settings of the networked runtime, kept as written (it validates its own keys).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub network: Option<toml::Table>,
}

/// `[output]`: what a run records. Defaults: `record_events = true`, every agent,
/// `events = true`, `max_bytes = 1073741824` (1 GiB); `record_dt` may be given here
/// instead of in `[solver]` (not in both).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputFile {
    /// Add a trajectory row at every event (besides the `record_dt` grid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub record_events: Option<bool>,
    /// The agents whose states are recorded (numbered from 1; default: all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agents: Option<Vec<usize>>,
    /// Write `events.csv`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub events: Option<bool>,
    /// Largest trajectory size, bytes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_bytes: Option<u64>,
    /// Recording interval, seconds (as `solver.record_dt`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub record_dt: Option<f64>,
}

impl OutputFile {
    fn is_default(&self) -> bool {
        *self == OutputFile::default()
    }
}

/// `[dynamics]`, selected by `kind`.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum DynamicsFile {
    /// `x_i' = u_i`.
    #[default]
    SingleIntegrator,
    /// Robots on circles (see [`crate::robot`]).
    Unicycle(UnicycleFile),
}

impl DynamicsFile {
    fn is_default(&self) -> bool {
        *self == DynamicsFile::SingleIntegrator
    }
}

/// `[hardware]`: what a real implementation adds. Every effect is off by default.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HardwareFile {
    /// The physical layer's controller runs at this rate, Hz: it measures `x`, computes
    /// the input and holds it until the next cycle (zero-order hold).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_rate: Option<f64>,
    /// Standard deviation of the noise on each measured `x_i` (same unit as `x`), seeded;
    /// needs `controller_rate`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measurement_noise: Option<f64>,
    /// Seed of the measurement noise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_seed: Option<u64>,
    /// Transport delay of every inter-layer message, seconds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay: Option<f64>,
    /// `"continuous"` (default: the rules are monitored continuously, as in the paper's
    /// analysis) or `"ticks"` (checked at the controller's ticks only; needs
    /// `controller_rate`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub events: Option<String>,
}

impl HardwareFile {
    fn is_default(&self) -> bool {
        *self == HardwareFile::default()
    }
}

/// Validated hardware effects.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Hardware {
    /// Controller period, seconds (`None`: continuous control).
    pub controller_period: Option<f64>,
    /// Measurement noise standard deviation.
    pub noise_std: f64,
    /// Noise seed.
    pub noise_seed: u64,
    /// Inter-layer transport delay, seconds.
    pub delay: f64,
    /// Rules checked only at controller ticks (sampled event-triggered control, as a
    /// deployed controller does), instead of continuously.
    pub events_at_ticks: bool,
}

/// `[physical]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PhysicalRaw", into = "PhysicalRaw")]
pub struct PhysicalFile {
    /// Undirected edges, agents numbered from 1 (or use `graph`).
    pub edges: Option<Vec<[usize; 2]>>,
    /// Number of agents with `edges` (default: the largest agent named).
    pub agents: Option<usize>,
    /// A generated graph in place of `edges`.
    pub graph: Option<Generator>,
    /// Agents that hear the leader (numbered from 1).
    pub pinned: Vec<usize>,
    /// Leader state `x0`.
    pub leader: f64,
    /// Initial physical states as a list, one per agent (empty when `initial_rule` is
    /// given: the file wrote a scalar or a generator).
    pub initial: Vec<f64>,
    /// `initial` written as one number for every agent or as a seeded generator.
    pub initial_rule: Option<InitialRule>,
    /// Most agents a scenario may have (default [`crate::graph::MAX_AGENTS`]).
    pub max_agents: Option<usize>,
    /// Most edges a generated graph may have (default [`crate::graph::MAX_EDGES`]).
    pub max_edges: Option<usize>,
}

/// `[physical]` as written (the key `initial` takes a list, a number or a generator).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PhysicalRaw {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    edges: Option<Vec<[usize; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    agents: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    graph: Option<Generator>,
    pinned: Vec<usize>,
    leader: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    initial: Option<toml::Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_agents: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_edges: Option<usize>,
}

/// `initial` written as something other than a list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitialRule {
    /// The same value for every agent.
    Scalar(f64),
    /// `x_i = low + (high - low) u_i`, `u_i` the `i`-th draw of SplitMix64(seed) (agent order).
    Uniform {
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
        /// Seed.
        seed: u64,
    },
}

const INITIAL_FORMS: &str = "a list with one value per agent, one number for every agent, or { kind = \"uniform\", low, high, seed }";

/// Reads `initial` as written: a list (returned as values), a number or a generator.
fn read_initial(v: toml::Value) -> std::result::Result<(Vec<f64>, Option<InitialRule>), String> {
    let num = |v: &toml::Value| match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    let err = |path: &str, m: String| format!("{FIELD_MARK}{path}{FIELD_MARK}{m}");
    match v {
        toml::Value::Array(a) => {
            let mut out = Vec::with_capacity(a.len());
            for (i, x) in a.iter().enumerate() {
                out.push(num(x).ok_or_else(|| {
                    err(
                        &format!("initial[{i}]"),
                        format!("invalid type: {} `{x}`, expected a number", x.type_str()),
                    )
                })?);
            }
            Ok((out, None))
        }
        toml::Value::Float(_) | toml::Value::Integer(_) => Ok((
            Vec::new(),
            Some(InitialRule::Scalar(num(&v).expect("a number"))),
        )),
        toml::Value::Table(mut t) => {
            match t.remove("kind") {
                Some(toml::Value::String(k)) if k == "uniform" => {}
                Some(other) => {
                    return Err(err(
                        "initial.kind",
                        format!("unknown kind {other}: expected \"uniform\""),
                    ))
                }
                None => {
                    return Err(err(
                        "initial",
                        format!("a table needs kind = \"uniform\": expected {INITIAL_FORMS}"),
                    ))
                }
            }
            let mut missing = Vec::new();
            let mut get = |key: &str| match t.remove(key) {
                Some(x) => num(&x).ok_or_else(|| {
                    err(
                        &format!("initial.{key}"),
                        format!("invalid type: {} `{x}`, expected a number", x.type_str()),
                    )
                }),
                None => {
                    missing.push(key.to_string());
                    Ok(0.0)
                }
            };
            let low = get("low")?;
            let high = get("high")?;
            let seed = match t.remove("seed") {
                None => 0,
                Some(toml::Value::Integer(i)) if i >= 0 => i as u64,
                Some(x) => {
                    return Err(err(
                        "initial.seed",
                        format!("`{x}`: expected a non-negative integer"),
                    ))
                }
            };
            if !missing.is_empty() {
                let list: Vec<String> = missing.iter().map(|k| format!("`{k}`")).collect();
                return Err(err(
                    "initial",
                    format!(
                        "missing {} {} of the uniform generator (the range of the initial states)",
                        if missing.len() == 1 {
                            "field"
                        } else {
                            "fields"
                        },
                        list.join(", ")
                    ),
                ));
            }
            if let Some(k) = t.keys().next() {
                return Err(err(
                    &format!("initial.{k}"),
                    "unknown field: the uniform generator takes `low`, `high` and `seed`"
                        .to_string(),
                ));
            }
            Ok((Vec::new(), Some(InitialRule::Uniform { low, high, seed })))
        }
        other => Err(err(
            "initial",
            format!(
                "invalid type: {} `{other}`, expected {INITIAL_FORMS}",
                other.type_str()
            ),
        )),
    }
}

fn write_initial(list: Vec<f64>, rule: Option<InitialRule>) -> toml::Value {
    match rule {
        None => toml::Value::Array(list.into_iter().map(toml::Value::Float).collect()),
        Some(InitialRule::Scalar(v)) => toml::Value::Float(v),
        Some(InitialRule::Uniform { low, high, seed }) => {
            let mut t = toml::Table::new();
            t.insert("kind".into(), toml::Value::String("uniform".into()));
            t.insert("low".into(), toml::Value::Float(low));
            t.insert("high".into(), toml::Value::Float(high));
            t.insert(
                "seed".into(),
                toml::Value::Integer(seed.min(i64::MAX as u64) as i64),
            );
            toml::Value::Table(t)
        }
    }
}

impl TryFrom<PhysicalRaw> for PhysicalFile {
    type Error = String;
    fn try_from(r: PhysicalRaw) -> std::result::Result<Self, String> {
        let (initial, initial_rule) = match r.initial {
            Some(v) => read_initial(v)?,
            None => (Vec::new(), None),
        };
        Ok(PhysicalFile {
            edges: r.edges,
            agents: r.agents,
            graph: r.graph,
            pinned: r.pinned,
            leader: r.leader,
            initial,
            initial_rule,
            max_agents: r.max_agents,
            max_edges: r.max_edges,
        })
    }
}

impl From<PhysicalFile> for PhysicalRaw {
    fn from(f: PhysicalFile) -> Self {
        let initial = (!f.initial.is_empty() || f.initial_rule.is_some())
            .then(|| write_initial(f.initial, f.initial_rule));
        PhysicalRaw {
            edges: f.edges,
            agents: f.agents,
            graph: f.graph,
            pinned: f.pinned,
            leader: f.leader,
            initial,
            max_agents: f.max_agents,
            max_edges: f.max_edges,
        }
    }
}

/// `[auxiliary]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "AuxiliaryRaw", into = "AuxiliaryRaw")]
pub struct AuxiliaryFile {
    /// Inter-layer gain `beta >= 0` (0: no auxiliary layer).
    pub beta: f64,
    /// `"mirror"`, `"graph"` or `"explicit"`.
    pub design: String,
    /// Initial auxiliary states as a list (default: zeros; `None` also when
    /// `initial_rule` is given).
    pub initial: Option<Vec<f64>>,
    /// `initial` written as one number for every agent or as a seeded generator.
    pub initial_rule: Option<InitialRule>,
    /// `design = "graph"`: the virtual agents' edges (or `graph`).
    pub edges: Option<Vec<[usize; 2]>>,
    /// `design = "graph"`: a generated graph in place of `edges`.
    pub graph: Option<Generator>,
    /// `design = "graph"`: pinning weights `w_i >= 0`, at least one positive.
    pub weights: Option<Vec<f64>>,
    /// `design = "explicit"`: `H`, rows.
    pub h: Option<Vec<Vec<f64>>>,
    /// `design = "explicit"`: `K`, rows.
    pub k: Option<Vec<Vec<f64>>>,
    /// `design = "explicit"`: `G`, rows.
    pub g: Option<Vec<Vec<f64>>>,
}

/// `[auxiliary]` as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct AuxiliaryRaw {
    beta: f64,
    design: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    initial: Option<toml::Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    edges: Option<Vec<[usize; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    graph: Option<Generator>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    weights: Option<Vec<f64>>,
    #[serde(default, rename = "H", skip_serializing_if = "Option::is_none")]
    h: Option<Vec<Vec<f64>>>,
    #[serde(default, rename = "K", skip_serializing_if = "Option::is_none")]
    k: Option<Vec<Vec<f64>>>,
    #[serde(default, rename = "G", skip_serializing_if = "Option::is_none")]
    g: Option<Vec<Vec<f64>>>,
}

impl TryFrom<AuxiliaryRaw> for AuxiliaryFile {
    type Error = String;
    fn try_from(r: AuxiliaryRaw) -> std::result::Result<Self, String> {
        let (initial, initial_rule) = match r.initial {
            Some(v) => {
                let (list, rule) = read_initial(v)?;
                (rule.is_none().then_some(list), rule)
            }
            None => (None, None),
        };
        Ok(AuxiliaryFile {
            beta: r.beta,
            design: r.design,
            initial,
            initial_rule,
            edges: r.edges,
            graph: r.graph,
            weights: r.weights,
            h: r.h,
            k: r.k,
            g: r.g,
        })
    }
}

impl From<AuxiliaryFile> for AuxiliaryRaw {
    fn from(f: AuxiliaryFile) -> Self {
        let initial = match (f.initial, f.initial_rule) {
            (None, None) => None,
            (list, rule) => Some(write_initial(list.unwrap_or_default(), rule)),
        };
        AuxiliaryRaw {
            beta: f.beta,
            design: f.design,
            initial,
            edges: f.edges,
            graph: f.graph,
            weights: f.weights,
            h: f.h,
            k: f.k,
            g: f.g,
        }
    }
}

/// `[attack]`, selected by `kind`.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum AttackFile {
    /// No attack.
    #[default]
    None,
    /// The paper's attack with target `x_ad`.
    Offset(OffsetAttack),
    /// A constant vector.
    Constant(ConstantAttack),
    /// Per-agent sinusoids.
    Sinusoid(SinusoidAttack),
    /// Directed links `from -> to`.
    Links(LinksAttack),
    /// Seeded piecewise-constant random signal with `||d|| <= bound`.
    BoundedRandom(BoundedRandomAttack),
}

/// `kind = "offset"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OffsetAttack {
    /// `x_ad`.
    pub target: f64,
}

/// `kind = "constant"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstantAttack {
    /// One value per agent.
    pub d: Vec<f64>,
}

/// `kind = "sinusoid"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SinusoidAttack {
    /// Amplitudes.
    pub amplitude: Vec<f64>,
    /// Angular frequencies, rad/s.
    pub frequency: Vec<f64>,
    /// Phases, rad.
    pub phase: Vec<f64>,
}

/// `kind = "links"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinksAttack {
    /// The attacked links.
    pub links: Vec<LinkFile>,
}

/// `kind = "bounded-random"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundedRandomAttack {
    /// Bound on `||d||`.
    pub bound: f64,
    /// Switching period, seconds.
    pub period: f64,
    /// Seed.
    #[serde(default)]
    pub seed: u64,
}

/// One attacked link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkFile {
    /// Sender j (from 1).
    pub from: usize,
    /// Receiver i (from 1).
    pub to: usize,
    /// Constant injection.
    #[serde(default)]
    pub bias: f64,
    /// Sinusoid amplitude.
    #[serde(default)]
    pub amplitude: f64,
    /// Sinusoid angular frequency, rad/s.
    #[serde(default)]
    pub frequency: f64,
    /// Sinusoid phase, rad.
    #[serde(default)]
    pub phase: f64,
}

/// Which layer's condition absorbs the attack term (the remark after [event_separate]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AttackTerm {
    /// `Omega = eps - ||P_x||^2 Dbar^2 / c3`, `mu > 0` free (the paper's main form).
    #[default]
    Physical,
    /// `Omega > 0` free, `mu = eps - ||P_x||^2 Dbar^2 / c3` (the swapped variant).
    Auxiliary,
}

/// `[trigger]`, selected by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum TriggerFile {
    /// No events: continuous inter-layer coupling.
    Continuous,
    /// Both layers transmit every `h` seconds.
    Periodic(PeriodicTrigger),
    /// The state-based trigger [event2].
    Static(StaticTrigger),
    /// The dynamic trigger [event_separate].
    Dynamic(DynamicTrigger),
    /// The dynamic trigger applied by every agent to its own state (issue 7): the keys
    /// of `dynamic` and `split`.
    Distributed(DistributedTrigger),
}

/// `kind = "periodic"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeriodicTrigger {
    /// Period, seconds.
    pub h: f64,
}

/// `kind = "static"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StaticTrigger {
    /// `c1 > 0`.
    pub c1: f64,
    /// `c2 > 0`.
    pub c2: f64,
    /// `c3 > 0`.
    pub c3: f64,
    /// `kappa` in (0, 1).
    pub kappa: f64,
    /// `eps`.
    pub eps: f64,
    /// `Dbar`, the designer's bound on `||d||`.
    pub attack_bound: f64,
    /// Matrix norm (default frobenius).
    #[serde(default)]
    pub norm: MatrixNorm,
}

/// `kind = "dynamic"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicTrigger {
    /// `c1 > 0`.
    pub c1: f64,
    /// `c2 > 0`.
    pub c2: f64,
    /// `c3 > 0`.
    pub c3: f64,
    /// `sigma1 > 0`.
    pub sigma1: f64,
    /// `sigma2 > 0`.
    pub sigma2: f64,
    /// `Omega > 0` given directly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega: Option<f64>,
    /// `mu > 0` given directly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<f64>,
    /// `eps`, with `attack_bound`, in place of the constant that carries the attack term.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eps: Option<f64>,
    /// `Dbar`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attack_bound: Option<f64>,
    /// Which condition carries the attack term (default physical).
    #[serde(default)]
    pub attack_term: AttackTerm,
    /// `eta(0) >= 0`.
    #[serde(default)]
    pub eta0: f64,
    /// `nu(0) >= 0`.
    #[serde(default)]
    pub nu0: f64,
    /// Matrix norm (default frobenius).
    #[serde(default)]
    pub norm: MatrixNorm,
}

/// How the distributed trigger shares the layer's constants among the agents.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Split {
    /// `Omega_i = Omega / N`, `mu_i = mu / N`, `eta_i(0) = eta0 / N`, `nu_i(0) = nu0 / N`:
    /// summing the agents' conditions gives the layer's, so Theorem 1 holds with the
    /// same constants (docs/DISTRIBUTED.md).
    #[default]
    Equal,
    /// `Omega_i = Omega`, `mu_i = mu`, `eta_i(0) = eta0`, `nu_i(0) = nu0`: Theorem 1 holds
    /// with `N Omega` and `N mu`.
    PerAgent,
}

impl Split {
    /// Name as written in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Split::Equal => "equal",
            Split::PerAgent => "per-agent",
        }
    }

    /// The factor `f` with `Omega_i = f Omega` (and the same for `mu`, `eta0`, `nu0`).
    pub fn share(self, n: usize) -> f64 {
        match self {
            Split::Equal => 1.0 / n as f64,
            Split::PerAgent => 1.0,
        }
    }
}

/// `kind = "distributed"`: the keys of [`DynamicTrigger`] and `split`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistributedTrigger {
    /// `c1 > 0`.
    pub c1: f64,
    /// `c2 > 0`.
    pub c2: f64,
    /// `c3 > 0`.
    pub c3: f64,
    /// `sigma1 > 0`.
    pub sigma1: f64,
    /// `sigma2 > 0`.
    pub sigma2: f64,
    /// `Omega > 0` given directly (the layer's constant; see `split`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega: Option<f64>,
    /// `mu > 0` given directly (the layer's constant; see `split`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<f64>,
    /// `eps`, with `attack_bound`, in place of the constant that carries the attack term.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eps: Option<f64>,
    /// `Dbar`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attack_bound: Option<f64>,
    /// Which condition carries the attack term (default physical).
    #[serde(default)]
    pub attack_term: AttackTerm,
    /// The layer's `eta(0) >= 0` (shared as `split` says).
    #[serde(default)]
    pub eta0: f64,
    /// The layer's `nu(0) >= 0` (shared as `split` says).
    #[serde(default)]
    pub nu0: f64,
    /// Matrix norm (default frobenius).
    #[serde(default)]
    pub norm: MatrixNorm,
    /// `"equal"` (default) or `"per-agent"`.
    #[serde(default)]
    pub split: Split,
}

impl DistributedTrigger {
    /// The layer-wide keys (everything but `split`).
    pub fn layer_keys(&self) -> DynamicTrigger {
        DynamicTrigger {
            c1: self.c1,
            c2: self.c2,
            c3: self.c3,
            sigma1: self.sigma1,
            sigma2: self.sigma2,
            omega: self.omega,
            mu: self.mu,
            eps: self.eps,
            attack_bound: self.attack_bound,
            attack_term: self.attack_term,
            eta0: self.eta0,
            nu0: self.nu0,
            norm: self.norm,
        }
    }
}

/// Deserializes a section selected by `kind` so that errors name the field inside it.
macro_rules! tagged_section {
    ($enum:ident, [$($name:literal => $variant:ident($ty:ty)),* $(,)?], [$($unit:literal => $uvariant:ident),* $(,)?]) => {
        impl<'de> Deserialize<'de> for $enum {
            fn deserialize<D: serde::Deserializer<'de>>(de: D) -> std::result::Result<Self, D::Error> {
                use serde::de::Error as _;
                let mut table = toml::Table::deserialize(de)?;
                let names: &[&str] = &[$($unit,)* $($name,)*];
                let expected = names.iter().map(|n| format!("\"{n}\"")).collect::<Vec<_>>().join(", ");
                let kind = match table.remove("kind") {
                    Some(toml::Value::String(k)) => k,
                    Some(other) => return Err(D::Error::custom(format!("{FIELD_MARK}kind{FIELD_MARK}{other}: expected one of {expected}"))),
                    None => return Err(D::Error::custom(format!("missing `kind`: expected one of {expected}"))),
                };
                match kind.as_str() {
                    $($unit => match table.keys().next() {
                        Some(k) => Err(D::Error::custom(format!("{FIELD_MARK}{k}{FIELD_MARK}unknown field: kind = \"{}\" takes no other keys", $unit))),
                        None => Ok($enum::$uvariant),
                    },)*
                    $($name => serde_path_to_error::deserialize::<_, $ty>(toml::Value::Table(table))
                        .map($enum::$variant)
                        .map_err(|e| D::Error::custom(nested_error(e))),)*
                    other => Err(D::Error::custom(format!("{FIELD_MARK}kind{FIELD_MARK}unknown kind \"{other}\": expected one of {expected}"))),
                }
            }
        }
    };
}

/// Separates a nested key path from its message inside a custom serde error.
const FIELD_MARK: char = '\u{1f}';

fn nested_error(e: serde_path_to_error::Error<toml::de::Error>) -> String {
    let path = e.path().to_string();
    format!(
        "{FIELD_MARK}{path}{FIELD_MARK}{}",
        clean_message(&e.into_inner().to_string())
    )
}

/// The first line of a TOML deserializer message (it appends "in `key`" lines of its own).
fn clean_message(m: &str) -> String {
    m.lines().next().unwrap_or("").trim().to_string()
}

tagged_section!(TriggerFile, ["periodic" => Periodic(PeriodicTrigger), "static" => Static(StaticTrigger), "dynamic" => Dynamic(DynamicTrigger), "distributed" => Distributed(DistributedTrigger)], ["continuous" => Continuous]);
tagged_section!(DynamicsFile, ["unicycle" => Unicycle(UnicycleFile)], ["single-integrator" => SingleIntegrator]);
tagged_section!(AttackFile, ["offset" => Offset(OffsetAttack), "constant" => Constant(ConstantAttack), "sinusoid" => Sinusoid(SinusoidAttack), "links" => Links(LinksAttack), "bounded-random" => BoundedRandom(BoundedRandomAttack)], ["none" => None]);

/// `[solver]`. Defaults: `method = "adaptive"`, `rtol = 1e-10`, `atol = 1e-12`,
/// `dt = 1e-5` (Euler), `record_dt = 0.01`, `max_events = 1000000`,
/// `min_interval = 1e-9`, `divergence_limit = 1e8`, `event_rtol = 1e-6`,
/// `max_steps = 1e9`, `max_wall_s = 86400`, `agent_events = "auto"`. `rtol`/`atol` apply to the adaptive
/// method and `dt` to Euler; a file may keep both, so that `--set solver.method=euler`
/// switches methods without editing it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverFile {
    /// `"adaptive"` or `"euler"`.
    #[serde(default = "default_method")]
    pub method: String,
    /// Relative tolerance (adaptive).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rtol: Option<f64>,
    /// Absolute tolerance (adaptive).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub atol: Option<f64>,
    /// Step (Euler).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Recording interval, seconds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub record_dt: Option<f64>,
    /// Stop when the transmissions exceed this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_events: Option<usize>,
    /// Practical-Zeno floor on inter-event times, seconds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_interval: Option<f64>,
    /// Stop when a state's magnitude exceeds this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub divergence_limit: Option<f64>,
    /// Event accuracy relative to the threshold (adaptive), in (0, 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub event_rtol: Option<f64>,
    /// Stop after this many steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steps: Option<u64>,
    /// Stop after this much wall-clock time, seconds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_wall_s: Option<f64>,
    /// Per-agent events in adaptive mode: `"exact"`, `"batched"` or `"auto"` (default:
    /// exact up to 64 agents, batched above).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agent_events: Option<String>,
    /// `"auto"` (default): small Euler runs of the common case use the fixed-size loop,
    /// and Euler runs of a per-agent rule on a mirror design one pass over the agents
    /// after the products; `"general"`: always the general step (the same numbers,
    /// slower; for checking and profiling).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kernel: Option<String>,
}

fn default_method() -> String {
    "adaptive".into()
}

impl Default for SolverFile {
    fn default() -> Self {
        SolverFile {
            method: default_method(),
            rtol: None,
            atol: None,
            dt: None,
            record_dt: None,
            max_events: None,
            min_interval: None,
            divergence_limit: None,
            event_rtol: None,
            max_steps: None,
            max_wall_s: None,
            agent_events: None,
            kernel: None,
        }
    }
}

/// The validated trigger parameters, kept for the theory (bounds and conditions).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum TriggerParams {
    /// Continuous coupling.
    Continuous,
    /// Periodic sampling.
    Periodic {
        /// Period.
        h: f64,
    },
    /// State-based trigger.
    Static {
        /// c1.
        c1: f64,
        /// c2.
        c2: f64,
        /// c3.
        c3: f64,
        /// kappa.
        kappa: f64,
        /// eps.
        eps: f64,
        /// Dbar.
        attack_bound: f64,
        /// `eps - ||P_x||^2 Dbar^2 / c3`.
        omega: f64,
    },
    /// Dynamic trigger.
    Dynamic {
        /// c1.
        c1: f64,
        /// c2.
        c2: f64,
        /// c3.
        c3: f64,
        /// sigma1.
        sigma1: f64,
        /// sigma2.
        sigma2: f64,
        /// Omega in use.
        omega: f64,
        /// mu in use.
        mu: f64,
        /// eps, when given.
        eps: Option<f64>,
        /// Dbar, when given.
        attack_bound: Option<f64>,
        /// Which condition carries the attack term.
        attack_term: AttackTerm,
        /// `Some` for the distributed (per-agent) rule: how the constants are shared.
        /// `omega`, `mu` above are then the layer's constants.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        split: Option<Split>,
    },
}

/// A validated scenario: everything the simulator and the theory need.
#[derive(Debug)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Horizon, seconds.
    pub t_end: f64,
    /// Physical graph.
    pub graph: Graph,
    /// Leader state `x0`.
    pub leader: f64,
    /// Inter-layer gain.
    pub beta: f64,
    /// The design.
    pub design: LayerDesign,
    /// Initial physical states.
    pub initial_x: Vec<f64>,
    /// Initial auxiliary states.
    pub initial_z: Vec<f64>,
    /// `eta(0)`.
    pub eta0: f64,
    /// `nu(0)`.
    pub nu0: f64,
    /// The attack.
    pub attack: Box<dyn Attack>,
    /// The trigger policy.
    pub trigger: RuleKind,
    /// The trigger's parameters.
    pub trigger_params: TriggerParams,
    /// Matrix norm of the thresholds.
    pub norm: MatrixNorm,
    /// The design's norms in that norm.
    pub norms: DesignNorms,
    /// Agent dynamics.
    pub dynamics: Box<dyn AgentDynamics>,
    /// The robots, when the dynamics are unicycles.
    pub robots: Option<Unicycle>,
    /// Hardware effects.
    pub hardware: Hardware,
    /// Solver settings.
    pub solver: SolverConfig,
    /// What the run records (`[output]`).
    pub output: crate::sim::Recording,
    /// `[network]` as written, for the networked runtime (which validates its keys).
    pub network: Option<toml::Table>,
    /// The file it came from (after overrides).
    pub file: ScenarioFile,
}

fn finite(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Error::invalid(field, v, "a finite number"))
    }
}

fn positive(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::invalid(field, v, "a positive number"))
    }
}

fn non_negative(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(Error::invalid(field, v, "a number >= 0"))
    }
}

fn vector(field: &str, v: &[f64], n: usize) -> Result<Vec<f64>> {
    if v.len() != n {
        return Err(Error::invalid(
            field,
            format!("{v:?}"),
            format!("{n} values, one per agent (got {})", v.len()),
        ));
    }
    for (i, &x) in v.iter().enumerate() {
        finite(&format!("{field}[{i}] (agent {})", i + 1), x)?;
    }
    Ok(v.to_vec())
}

fn matrix(field: &str, rows: &[Vec<f64>], n: usize) -> Result<DMatrix<f64>> {
    if rows.len() != n || rows.iter().any(|r| r.len() != n) {
        let shape = format!(
            "{} rows of lengths {:?}",
            rows.len(),
            rows.iter().map(Vec::len).collect::<Vec<_>>()
        );
        return Err(Error::invalid(
            field,
            shape,
            format!("a {n} x {n} matrix (a list of {n} rows)"),
        ));
    }
    let mut m = DMatrix::zeros(n, n);
    for (i, r) in rows.iter().enumerate() {
        for (j, &v) in r.iter().enumerate() {
            m[(i, j)] = finite(
                &format!("{field}[{i}][{j}] (row {}, column {})", i + 1, j + 1),
                v,
            )?;
        }
    }
    Ok(m)
}

fn unused(field: &str, present: bool, when: &str) -> Result<()> {
    if present {
        Err(Error::invalid(
            field,
            "(given)",
            format!("only used {when}; remove it"),
        ))
    } else {
        Ok(())
    }
}

/// The physical layer's agents as the file gives them, checked against the size limit
/// before anything of that size is allocated, and against the number of initial values.
fn layer_graph(
    edges: &Option<Vec<[usize; 2]>>,
    agents: Option<usize>,
    graph: &Option<Generator>,
    section: &str,
    limits: &Limits,
    initial_len: Option<usize>,
) -> Result<Graph> {
    match (edges, graph) {
        (Some(_), Some(_)) => Err(Error::invalid(
            format!("{section}.graph"),
            "(given with edges)",
            "either `edges` or `graph`, not both",
        )),
        (None, None) => Err(Error::invalid(
            format!("{section}.edges"),
            "(missing)",
            "an edge list like [[1, 2], [2, 3]] or a generator like graph = { kind = \"ring\", agents = 8 }",
        )),
        (Some(e), None) => {
            let field = format!("{section}.edges");
            if let Some(n) = agents {
                limits.check_agents(&format!("{section}.agents"), n)?;
            }
            // The largest agent named, and the first edge that names it.
            let widest = e.iter().max_by_key(|[a, b]| (*a).max(*b)).copied();
            if let Some([a, b]) = widest {
                let named = a.max(b);
                // (With `agents` given and smaller, the edge is out of range instead.)
                let within_agents = match agents {
                    Some(n) => named <= n,
                    None => true,
                };
                if named > limits.max_agents && within_agents {
                    return Err(Error::invalid(
                        &field,
                        format!("[{a}, {b}]"),
                        format!(
                            "agents numbered at most {}, the limit `physical.max_agents` (edge [{a}, {b}] names agent {named}; raise the limit to allow more agents)",
                            limits.max_agents
                        ),
                    ));
                }
                if let (None, Some(m)) = (agents, initial_len) {
                    if named > m && m > 0 {
                        return Err(Error::EdgeBeyondAgents {
                            field,
                            a,
                            b,
                            agent: named,
                            n: m,
                            initial: format!("{section}.initial"),
                            agents_key: format!("{section}.agents"),
                        });
                    }
                }
            }
            let n = agents.unwrap_or_else(|| e.iter().flatten().copied().max().unwrap_or(0));
            Graph::from_edges(n, e, &field)
        }
        (None, Some(g)) => {
            unused(&format!("{section}.agents"), agents.is_some(), "with `edges`")?;
            Graph::generate_within(g, &format!("{section}.graph"), limits)
        }
    }
}

/// The initial states of one layer: a list (`list`), one number for every agent, or the
/// uniform generator. `missing` describes what to say when there is none.
fn initial_values(
    field: &str,
    list: Option<&[f64]>,
    rule: Option<&InitialRule>,
    n: usize,
) -> Result<Vec<f64>> {
    match (rule, list) {
        (Some(InitialRule::Scalar(v)), _) => Ok(vec![finite(field, *v)?; n]),
        (Some(InitialRule::Uniform { low, high, seed }), _) => {
            let low = finite(&format!("{field}.low"), *low)?;
            let high = finite(&format!("{field}.high"), *high)?;
            if !(low <= high) || !(high - low).is_finite() {
                return Err(Error::invalid(
                    format!("{field}.high"),
                    high,
                    format!("a number >= low = {low} (with a finite high - low)"),
                ));
            }
            let mut rng = crate::rng::SplitMix64::new(*seed);
            Ok((0..n)
                .map(|_| low + (high - low) * rng.next_f64())
                .collect())
        }
        (None, Some(v)) if !v.is_empty() => vector(field, v, n),
        (None, _) => Err(Error::invalid(
            field,
            "(missing)",
            format!("{n} values, one per agent: {INITIAL_FORMS}"),
        )),
    }
}

/// Fails unless `v^2` is finite: the theory squares every attack value and bound.
fn square_finite(field: &str, v: f64) -> Result<f64> {
    let v = finite(field, v)?;
    if (v * v).is_finite() {
        Ok(v)
    } else {
        Err(Error::invalid(
            field,
            format!("{v:e}"),
            "a number whose square is finite (|value| < 1.3e154): the bounds use its square",
        ))
    }
}

/// Fails unless the vector's squared norm is finite (computed without overflow).
fn norm_square_finite(field: &str, v: &[f64]) -> Result<()> {
    let norm = crate::linalg::scaled_norm(v);
    if (norm * norm).is_finite() {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            format!("a vector of norm {norm:.3e}"),
            "values whose norm squared is finite (||v|| < 1.3e154): the bounds and ||d|| use it",
        ))
    }
}

impl Scenario {
    /// Reads, overrides and validates a scenario file.
    pub fn from_path(path: &Path, overrides: &[String]) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Parse {
            path: path.to_path_buf(),
            message: format!("cannot read: {e}"),
        })?;
        let file = parse_file(&text, path, overrides)?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Self::from_file(file, &stem)
    }

    /// Validates parsed data; `default_name` is used when the file has no `name`.
    pub fn from_file(file: ScenarioFile, default_name: &str) -> Result<Self> {
        let name = file
            .name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        let t_end = positive("t_end", file.t_end)?;
        let p = &file.physical;
        let limits = Limits {
            max_agents: match p.max_agents {
                Some(0) => {
                    return Err(Error::invalid("physical.max_agents", 0, "a positive count"))
                }
                Some(m) => m,
                None => crate::graph::MAX_AGENTS,
            },
            max_edges: match p.max_edges {
                Some(0) => return Err(Error::invalid("physical.max_edges", 0, "a positive count")),
                Some(m) => m,
                None => crate::graph::MAX_EDGES,
            },
        };
        let initial_len = (p.initial_rule.is_none()).then_some(p.initial.len());
        let graph = layer_graph(
            &p.edges,
            p.agents,
            &p.graph,
            "physical",
            &limits,
            initial_len,
        )?;
        graph.require_connected(if p.graph.is_some() {
            "physical.graph"
        } else {
            "physical.edges"
        })?;
        let n = graph.len();
        let b_vec = pinned_vector(n, &p.pinned, "physical.pinned")?;
        let leader = square_finite("physical.leader", p.leader)?;
        let initial_x = initial_values(
            "physical.initial",
            Some(&p.initial),
            p.initial_rule.as_ref(),
            n,
        )?;
        let sparse = n > DENSE_MAX;
        let (a_dense, a_csr) = if sparse {
            (None, graph.pinned_laplacian_csr(&b_vec).scaled(-1.0))
        } else {
            let a = pinned_system_matrix(&graph.laplacian(), &DVector::from_vec(b_vec.clone()));
            let c = crate::linalg::csr(&a);
            (Some(a), c)
        };
        let b = DVector::from_vec(b_vec.clone());

        let aux = &file.auxiliary;
        let beta = square_finite("auxiliary.beta", non_negative("auxiliary.beta", aux.beta)?)?;
        let initial_z = match (&aux.initial, &aux.initial_rule) {
            (None, None) => vec![0.0; n],
            (list, rule) => initial_values(
                "auxiliary.initial",
                list.as_deref().or(Some(&[])),
                rule.as_ref(),
                n,
            )?,
        };
        let design = match aux.design.as_str() {
            "mirror" => {
                for (k, present, design) in [
                    ("edges", aux.edges.is_some(), "graph"),
                    ("graph", aux.graph.is_some(), "graph"),
                    ("weights", aux.weights.is_some(), "graph"),
                    ("H", aux.h.is_some(), "explicit"),
                    ("K", aux.k.is_some(), "explicit"),
                    ("G", aux.g.is_some(), "explicit"),
                ] {
                    unused(
                        &format!("auxiliary.{k}"),
                        present,
                        &format!("with design = \"{design}\""),
                    )?;
                }
                match &a_dense {
                    Some(a) => LayerDesign::mirror(a.clone(), b.clone())?,
                    None => LayerDesign::mirror_sparse(a_csr.clone(), b_vec.clone())?,
                }
            }
            "graph" => {
                for (k, present) in [
                    ("H", aux.h.is_some()),
                    ("K", aux.k.is_some()),
                    ("G", aux.g.is_some()),
                ] {
                    unused(
                        &format!("auxiliary.{k}"),
                        present,
                        "with design = \"explicit\"",
                    )?;
                }
                let agents = if aux.graph.is_some() { None } else { Some(n) };
                let gz = layer_graph(&aux.edges, agents, &aux.graph, "auxiliary", &limits, None)?;
                if gz.len() != n {
                    return Err(Error::invalid(
                        "auxiliary.graph",
                        gz.len(),
                        format!("{n} virtual agents, one per physical agent"),
                    ));
                }
                gz.require_connected(if aux.graph.is_some() {
                    "auxiliary.graph"
                } else {
                    "auxiliary.edges"
                })?;
                let w = aux.weights.as_ref().ok_or_else(|| {
                    Error::invalid(
                        "auxiliary.weights",
                        "(missing)",
                        format!("{n} pinning weights w_i >= 0 with design = \"graph\""),
                    )
                })?;
                let w = vector("auxiliary.weights", w, n)?;
                if w.iter().any(|&v| v < 0.0) || w.iter().all(|&v| v == 0.0) {
                    return Err(Error::invalid(
                        "auxiliary.weights",
                        if n <= 20 {
                            format!("{w:?}")
                        } else {
                            "(a list)".to_string()
                        },
                        "weights >= 0 with at least one positive",
                    ));
                }
                norm_square_finite("auxiliary.weights", &w)?;
                match &a_dense {
                    Some(a) => LayerDesign::graph(
                        a.clone(),
                        b.clone(),
                        &gz.laplacian(),
                        &DVector::from_vec(w),
                    )?,
                    None => LayerDesign::graph_sparse(
                        a_csr.clone(),
                        b_vec.clone(),
                        gz.pinned_laplacian_csr(&w).scaled(-1.0),
                    )?,
                }
            }
            "explicit" => {
                for (k, present) in [
                    ("edges", aux.edges.is_some()),
                    ("graph", aux.graph.is_some()),
                    ("weights", aux.weights.is_some()),
                ] {
                    unused(
                        &format!("auxiliary.{k}"),
                        present,
                        "with design = \"graph\"",
                    )?;
                }
                let get = |key: &str, m: &Option<Vec<Vec<f64>>>| -> Result<DMatrix<f64>> {
                    let rows = m.as_ref().ok_or_else(|| {
                        Error::invalid(
                            format!("auxiliary.{key}"),
                            "(missing)",
                            format!("a {n} x {n} matrix with design = \"explicit\""),
                        )
                    })?;
                    matrix(&format!("auxiliary.{key}"), rows, n)
                };
                let (h, k, g) = (get("H", &aux.h)?, get("K", &aux.k)?, get("G", &aux.g)?);
                let a = match &a_dense {
                    Some(a) => a.clone(),
                    None => pinned_system_matrix(&graph.laplacian(), &b),
                };
                LayerDesign::explicit(a, b.clone(), h, k, g)?
            }
            other => {
                return Err(Error::invalid(
                    "auxiliary.design",
                    format!("\"{other}\""),
                    "one of \"mirror\", \"graph\", \"explicit\"",
                ));
            }
        };
        drop(a_dense);

        let attack = build_attack(&file.attack, &graph, &design.sparse.a, &b_vec, leader)?;
        let (trigger, trigger_params, norm, eta0, nu0) =
            build_trigger(&file.trigger, &design, beta, &aux.design)?;
        let norms = design.try_norms(norm)?;
        let solver = build_solver(&file.solver, file.output.record_dt, t_end, n)?;
        let output = build_output(&file.output, n)?;
        let robots = match &file.dynamics {
            DynamicsFile::SingleIntegrator => None,
            DynamicsFile::Unicycle(u) => Some(build_unicycle(u, n)?),
        };
        let dynamics: Box<dyn AgentDynamics> = match &robots {
            None => Box::new(SingleIntegrator),
            Some(r) => Box::new(r.clone()),
        };
        let hardware = build_hardware(&file.hardware, t_end)?;
        Ok(Scenario {
            name,
            t_end,
            graph,
            leader,
            beta,
            design,
            initial_x,
            initial_z,
            eta0,
            nu0,
            attack,
            trigger,
            trigger_params,
            norm,
            norms,
            dynamics,
            robots,
            hardware,
            solver,
            output,
            network: file.network.clone(),
            file,
        })
    }

    /// Number of agents per layer.
    pub fn agents(&self) -> usize {
        self.graph.len()
    }

    /// The distributed trigger's split, when the trigger is distributed.
    pub fn split(&self) -> Option<Split> {
        match &self.trigger_params {
            TriggerParams::Dynamic { split, .. } => *split,
            _ => None,
        }
    }

    /// Initial internal variables `(eta, nu)` of one channel owner: the layer's `(eta0,
    /// nu0)` for a layer-wide rule; each agent's for the distributed rule (`eta0 / N`,
    /// `nu0 / N` with `split = "equal"`, `eta0`, `nu0` with `"per-agent"`).
    pub fn internal_initial(&self) -> (f64, f64) {
        match self.split() {
            Some(split) => {
                let f = split.share(self.agents());
                (self.eta0 * f, self.nu0 * f)
            }
            None => (self.eta0, self.nu0),
        }
    }

    /// The consensus law of both layers as the agent core sees it (sparse rows, at every
    /// size: no dense matrix is made).
    pub fn law(&self) -> auxlayer_core::ConsensusLaw {
        let d = &self.design.sparse;
        auxlayer_core::ConsensusLaw::new(
            d.a.clone(),
            d.h.clone(),
            d.k.clone(),
            d.g.clone(),
            self.design.b.iter().copied().collect(),
            self.beta,
            self.leader,
        )
    }
}

fn build_attack(
    f: &AttackFile,
    graph: &Graph,
    a: &auxlayer_core::Csr,
    b: &[f64],
    x0: f64,
) -> Result<Box<dyn Attack>> {
    let n = graph.len();
    Ok(match f {
        AttackFile::None => Box::new(attack::NoAttack),
        AttackFile::Offset(OffsetAttack { target }) => Box::new(attack::Offset::new(
            a,
            b,
            x0,
            square_finite("attack.target", *target)?,
        )),
        AttackFile::Constant(ConstantAttack { d }) => {
            let d = vector("attack.d", d, n)?;
            norm_square_finite("attack.d", &d)?;
            Box::new(attack::Constant { d })
        }
        AttackFile::Sinusoid(SinusoidAttack {
            amplitude,
            frequency,
            phase,
        }) => {
            let amplitude = vector("attack.amplitude", amplitude, n)?;
            norm_square_finite("attack.amplitude", &amplitude)?;
            Box::new(attack::Sinusoid {
                amplitude,
                frequency: vector("attack.frequency", frequency, n)?,
                phase: vector("attack.phase", phase, n)?,
            })
        }
        AttackFile::Links(LinksAttack { links }) => {
            let mut out = Vec::with_capacity(links.len());
            for (k, l) in links.iter().enumerate() {
                let field = format!("attack.links[{k}]");
                for agent in [l.from, l.to] {
                    if agent == 0 || agent > n {
                        return Err(Error::AgentOutOfRange { field, agent, n });
                    }
                }
                if !graph.has_edge(l.from - 1, l.to - 1) || l.from == l.to {
                    return Err(Error::invalid(
                        field,
                        format!("{} -> {}", l.from, l.to),
                        "a link along an edge of the physical graph (an attack rides on a communication link)",
                    ));
                }
                out.push(LinkInjection {
                    from: l.from - 1,
                    to: l.to - 1,
                    bias: square_finite(&format!("{field}.bias"), l.bias)?,
                    amplitude: square_finite(&format!("{field}.amplitude"), l.amplitude)?,
                    frequency: finite(&format!("{field}.frequency"), l.frequency)?,
                    phase: finite(&format!("{field}.phase"), l.phase)?,
                });
            }
            let sizes: Vec<f64> = out
                .iter()
                .map(|l| l.bias.abs() + l.amplitude.abs())
                .collect();
            norm_square_finite("attack.links", &sizes)?;
            Box::new(attack::Links { links: out })
        }
        AttackFile::BoundedRandom(BoundedRandomAttack {
            bound,
            period,
            seed,
        }) => Box::new(attack::BoundedRandom {
            bound: square_finite("attack.bound", non_negative("attack.bound", *bound)?)?,
            period: positive("attack.period", *period)?,
            seed: *seed,
        }),
    })
}

type BuiltTrigger = (RuleKind, TriggerParams, MatrixNorm, f64, f64);

/// The scenario key a design's norms come from (for messages about non-finite norms).
fn design_key(design: &str, which: &str) -> String {
    match design {
        "graph" => "auxiliary.weights".to_string(),
        "explicit" => format!("auxiliary.{which}"),
        _ => "physical.edges".to_string(),
    }
}

/// The design's norms in `norm`, each with a finite square (the thresholds use squares).
fn finite_norms(design: &LayerDesign, norm: MatrixNorm, design_name: &str) -> Result<DesignNorms> {
    let nm = design.try_norms(norm)?;
    for (name, which, v) in [
        ("||P_x||", "K", nm.px),
        ("||P_x K||", "K", nm.px_k),
        ("||P_z G||", "G", nm.pz_g),
    ] {
        if !(v * v).is_finite() {
            return Err(Error::invalid(
                design_key(design_name, which),
                "(the design it gives)",
                format!(
                    "a design whose {} norm {name} has a finite square (it is {v:.3e}): the trigger thresholds divide by it",
                    norm.name()
                ),
            ));
        }
    }
    for (name, v) in [("lmin(Q_x)", design.lmin_qx), ("lmin(Q_z)", design.lmin_qz)] {
        if !v.is_finite() {
            return Err(Error::invalid(
                design_key(design_name, "H"),
                "(the design it gives)",
                format!("a design with a finite {name} (it is {v})"),
            ));
        }
    }
    Ok(nm)
}

fn build_trigger(
    f: &TriggerFile,
    design: &LayerDesign,
    beta: f64,
    design_name: &str,
) -> Result<BuiltTrigger> {
    Ok(match f {
        TriggerFile::Continuous => (
            RuleKind::Continuous(trigger::Continuous),
            TriggerParams::Continuous,
            MatrixNorm::Frobenius,
            0.0,
            0.0,
        ),
        TriggerFile::Periodic(PeriodicTrigger { h }) => {
            let h = positive("trigger.h", *h)?;
            (
                RuleKind::Periodic(trigger::Periodic { h }),
                TriggerParams::Periodic { h },
                MatrixNorm::Frobenius,
                0.0,
                0.0,
            )
        }
        TriggerFile::Static(StaticTrigger {
            c1,
            c2,
            c3,
            kappa,
            eps,
            attack_bound,
            norm,
        }) => {
            let (c1, c2, c3) = (
                positive("trigger.c1", *c1)?,
                positive("trigger.c2", *c2)?,
                positive("trigger.c3", *c3)?,
            );
            let kappa = finite("trigger.kappa", *kappa)?;
            if !(kappa > 0.0 && kappa < 1.0) {
                return Err(Error::invalid("trigger.kappa", kappa, "a number in (0, 1)"));
            }
            let eps = positive("trigger.eps", *eps)?;
            let dbar = square_finite(
                "trigger.attack_bound",
                non_negative("trigger.attack_bound", *attack_bound)?,
            )?;
            let nm = finite_norms(design, *norm, design_name)?;
            if let Some([(_, hx), (_, hz)]) = design.lmin_bounds {
                return Err(Error::Undecided {
                    what: "lmin(Q_x), lmin(Q_z), which the static trigger's threshold uses".into(),
                    detail: format!("the Lanczos iteration did not converge within its cap (only 0 < lmin(Q_x) <= {hx:.6e}, 0 < lmin(Q_z) <= {hz:.6e} are known); use the dynamic or distributed trigger, whose thresholds do not use them"),
                });
            }
            let attack_term = nm.px * nm.px * dbar * dbar / c3;
            let omega = eps - attack_term;
            if !(omega > 0.0) {
                return Err(Error::invalid(
                    "trigger.eps",
                    eps,
                    format!(
                        "eps > ||P_x||^2 Dbar^2 / c3 = {attack_term:.6} (with attack_bound = {dbar}, c3 = {c3}); otherwise the threshold is not positive and the trigger fires continuously"
                    ),
                ));
            }
            let t = trigger::Static {
                wx: beta / c2 * nm.pz_g * nm.pz_g,
                wz: beta / c1 * nm.px_k * nm.px_k,
                ax: design.lmin_qx - c3 - c1 * beta,
                az: design.lmin_qz - c2 * beta,
                kappa,
                omega,
            };
            let p = TriggerParams::Static {
                c1,
                c2,
                c3,
                kappa,
                eps,
                attack_bound: dbar,
                omega,
            };
            (RuleKind::Static(t), p, *norm, 0.0, 0.0)
        }
        TriggerFile::Dynamic(d) => dynamic_rule(d, None, design, beta, design_name)?,
        TriggerFile::Distributed(d) => {
            dynamic_rule(&d.layer_keys(), Some(d.split), design, beta, design_name)?
        }
    })
}

/// The dynamic rule of one layer (`split = None`) or of every agent (`Some(split)`).
fn dynamic_rule(
    f: &DynamicTrigger,
    split: Option<Split>,
    design: &LayerDesign,
    beta: f64,
    design_name: &str,
) -> Result<BuiltTrigger> {
    let DynamicTrigger {
        c1,
        c2,
        c3,
        sigma1,
        sigma2,
        omega,
        mu,
        eps,
        attack_bound,
        attack_term,
        eta0,
        nu0,
        norm,
    } = f;
    let (c1, c2, c3) = (
        positive("trigger.c1", *c1)?,
        positive("trigger.c2", *c2)?,
        positive("trigger.c3", *c3)?,
    );
    let (sigma1, sigma2) = (
        positive("trigger.sigma1", *sigma1)?,
        positive("trigger.sigma2", *sigma2)?,
    );
    let eta0 = non_negative("trigger.eta0", *eta0)?;
    let nu0 = non_negative("trigger.nu0", *nu0)?;
    let nm = finite_norms(design, *norm, design_name)?;
    // The constant that carries the attack term: from eps and attack_bound, or given.
    let (carrier, free) = match attack_term {
        AttackTerm::Physical => (("omega", *omega), ("mu", *mu)),
        AttackTerm::Auxiliary => (("mu", *mu), ("omega", *omega)),
    };
    let free_value = positive(
        &format!("trigger.{}", free.0),
        free.1.ok_or_else(|| {
            Error::invalid(
                format!("trigger.{}", free.0),
                "(missing)",
                "a positive number",
            )
        })?,
    )?;
    let (carrier_value, eps_v, dbar_v) = match (carrier.1, eps, attack_bound) {
        (Some(v), None, None) => (positive(&format!("trigger.{}", carrier.0), v)?, None, None),
        (Some(v), Some(e), None) => {
            // eps stated beside the constant (as the paper does): used for the
            // ellipse and checked against the observed attack, not for the threshold.
            let v = positive(&format!("trigger.{}", carrier.0), v)?;
            let e = positive("trigger.eps", *e)?;
            if v > e {
                return Err(Error::invalid(
                    format!("trigger.{}", carrier.0),
                    v,
                    format!(
                        "a value <= eps = {e}, since {} = eps - ||P_x||^2 Dbar^2 / c3",
                        carrier.0
                    ),
                ));
            }
            (v, Some(e), None)
        }
        (None, Some(e), Some(d)) => {
            let e = positive("trigger.eps", *e)?;
            let d = square_finite(
                "trigger.attack_bound",
                non_negative("trigger.attack_bound", *d)?,
            )?;
            let v = e - nm.px * nm.px * d * d / c3;
            if !(v > 0.0) {
                return Err(Error::invalid(
                    "trigger.eps",
                    e,
                    format!(
                        "eps > ||P_x||^2 Dbar^2 / c3 = {:.6} (with attack_bound = {d}, c3 = {c3}), so that {} = eps - ||P_x||^2 Dbar^2 / c3 > 0",
                        nm.px * nm.px * d * d / c3,
                        carrier.0
                    ),
                ));
            }
            (v, Some(e), Some(d))
        }
        (None, None, None) => {
            return Err(Error::invalid(
                format!("trigger.{}", carrier.0),
                "(missing)",
                format!("either `{}` or both `eps` and `attack_bound`", carrier.0),
            ))
        }
        _ => {
            return Err(Error::invalid(
                format!("trigger.{}", carrier.0),
                "(given together with attack_bound, or attack_bound/eps alone)",
                format!("`{c}` alone, `{c}` with `eps` (stated for the bounds), or both `eps` and `attack_bound` in place of `{c}`", c = carrier.0),
            ))
        }
    };
    let (omega_v, mu_v) = match attack_term {
        AttackTerm::Physical => (carrier_value, free_value),
        AttackTerm::Auxiliary => (free_value, carrier_value),
    };
    let share = split.map_or(1.0, |s| s.share(design.len()));
    let t = trigger::Dynamic {
        alpha_x: c2 / (beta * nm.pz_g * nm.pz_g + sigma1 * c2),
        alpha_z: c1 / (beta * nm.px_k * nm.px_k + sigma2 * c1),
        omega: omega_v * share,
        mu: mu_v * share,
        sigma1,
        sigma2,
        scope: if split.is_some() {
            Scope::Agent
        } else {
            Scope::Layer
        },
    };
    let p = TriggerParams::Dynamic {
        c1,
        c2,
        c3,
        sigma1,
        sigma2,
        omega: omega_v,
        mu: mu_v,
        eps: eps_v,
        attack_bound: dbar_v,
        attack_term: *attack_term,
        split,
    };
    Ok((RuleKind::Dynamic(t), p, *norm, eta0, nu0))
}

fn build_unicycle(f: &UnicycleFile, n: usize) -> Result<Unicycle> {
    let radii = vector("dynamics.radii", &f.radii, n)?;
    for (i, &r) in radii.iter().enumerate() {
        positive(&format!("dynamics.radii[{i}] (robot {})", i + 1), r)?;
    }
    let max_speed = positive("dynamics.max_speed", f.max_speed)?;
    let max_turn_rate = positive("dynamics.max_turn_rate", f.max_turn_rate)?;
    let wheels = match (f.wheel_base, f.max_wheel_speed) {
        (None, None) => None,
        (Some(b), Some(w)) => Some((
            positive("dynamics.wheel_base", b)?,
            positive("dynamics.max_wheel_speed", w)?,
        )),
        (Some(_), None) => {
            return Err(Error::invalid(
                "dynamics.max_wheel_speed",
                "(missing)",
                "a wheel-speed limit, m/s, with wheel_base",
            ))
        }
        (None, Some(_)) => {
            return Err(Error::invalid(
                "dynamics.wheel_base",
                "(missing)",
                "the distance between the wheels, m, with max_wheel_speed",
            ))
        }
    };
    Ok(Unicycle::new(radii, max_speed, max_turn_rate, wheels))
}

fn build_hardware(f: &HardwareFile, t_end: f64) -> Result<Hardware> {
    let controller_period = match f.controller_rate {
        None => None,
        Some(rate) => {
            let rate = positive("hardware.controller_rate", rate)?;
            if t_end * rate > 1e8 {
                return Err(Error::invalid(
                    "hardware.controller_rate",
                    rate,
                    "at most 1e8 controller cycles over t_end",
                ));
            }
            Some(1.0 / rate)
        }
    };
    let noise_std = non_negative(
        "hardware.measurement_noise",
        f.measurement_noise.unwrap_or(0.0),
    )?;
    if noise_std > 0.0 && controller_period.is_none() {
        return Err(Error::invalid(
            "hardware.measurement_noise",
            noise_std,
            "hardware.controller_rate as well: the noise is drawn once per controller cycle",
        ));
    }
    let events_at_ticks = match f.events.as_deref() {
        None | Some("continuous") => false,
        Some("ticks") => {
            if controller_period.is_none() {
                return Err(Error::invalid(
                    "hardware.events",
                    "\"ticks\"",
                    "hardware.controller_rate as well: the rules are checked at the controller's ticks",
                ));
            }
            true
        }
        Some(other) => {
            return Err(Error::invalid(
                "hardware.events",
                format!("\"{other}\""),
                "\"continuous\" (the rules are monitored continuously) or \"ticks\" (checked at the controller's ticks)",
            ))
        }
    };
    Ok(Hardware {
        controller_period,
        events_at_ticks,
        noise_std,
        noise_seed: f.noise_seed.unwrap_or(0),
        delay: {
            let d = non_negative("hardware.delay", f.delay.unwrap_or(0.0))?;
            if d >= t_end {
                return Err(Error::invalid(
                    "hardware.delay",
                    d,
                    format!("a delay shorter than t_end = {t_end}: no message would ever arrive"),
                ));
            }
            d
        },
    })
}

/// Agents up to which `agent_events = "auto"` processes per-agent events exactly.
pub const AGENT_EVENTS_EXACT_MAX: usize = 64;

fn build_output(f: &OutputFile, n: usize) -> Result<Recording> {
    let defaults = Recording::default();
    let agents = match &f.agents {
        None => None,
        Some(list) => {
            if list.is_empty() {
                return Err(Error::invalid(
                    "output.agents",
                    "[]",
                    "at least one agent (numbered from 1), or no key to record every agent",
                ));
            }
            let mut seen = vec![false; n];
            let mut out = Vec::with_capacity(list.len());
            for &a in list {
                if a == 0 || a > n {
                    return Err(Error::AgentOutOfRange {
                        field: "output.agents".into(),
                        agent: a,
                        n,
                    });
                }
                if seen[a - 1] {
                    return Err(Error::invalid("output.agents", a, "each agent listed once"));
                }
                seen[a - 1] = true;
                out.push(a - 1);
            }
            Some(out)
        }
    };
    let max_bytes = f.max_bytes.unwrap_or(defaults.max_bytes);
    if max_bytes == 0 {
        return Err(Error::invalid(
            "output.max_bytes",
            0,
            "a positive size in bytes",
        ));
    }
    Ok(Recording {
        record_events: f.record_events.unwrap_or(defaults.record_events),
        agents,
        events: f.events.unwrap_or(defaults.events),
        max_bytes,
    })
}

fn build_solver(
    f: &SolverFile,
    output_record_dt: Option<f64>,
    t_end: f64,
    n: usize,
) -> Result<SolverConfig> {
    let method = match f.method.as_str() {
        "adaptive" => {
            let rtol = positive("solver.rtol", f.rtol.unwrap_or(1e-10))?;
            let atol = positive("solver.atol", f.atol.unwrap_or(1e-12))?;
            if rtol < 1e-14 {
                return Err(Error::invalid(
                    "solver.rtol",
                    rtol,
                    "rtol >= 1e-14 (below that, rounding dominates)",
                ));
            }
            Method::Adaptive { rtol, atol }
        }
        "euler" => {
            let dt = positive("solver.dt", f.dt.unwrap_or(1e-5))?;
            if dt > t_end {
                return Err(Error::invalid(
                    "solver.dt",
                    dt,
                    format!("a step no longer than t_end = {t_end}"),
                ));
            }
            if t_end / dt > 1e10 {
                return Err(Error::invalid(
                    "solver.dt",
                    dt,
                    "at most 1e10 steps over t_end",
                ));
            }
            Method::Euler { dt }
        }
        other => {
            return Err(Error::invalid(
                "solver.method",
                format!("\"{other}\""),
                "\"adaptive\" or \"euler\"",
            ))
        }
    };
    let (record_key, record_dt) = match (f.record_dt, output_record_dt) {
        (Some(_), Some(_)) => {
            return Err(Error::invalid(
                "output.record_dt",
                "(given with solver.record_dt)",
                "record_dt in one place: [output] or [solver], not both",
            ))
        }
        (None, Some(v)) => ("output.record_dt", v),
        (v, None) => ("solver.record_dt", v.unwrap_or(0.01)),
    };
    let record_dt = positive(record_key, record_dt)?;
    if t_end / record_dt > 1e7 {
        return Err(Error::invalid(
            record_key,
            record_dt,
            format!(
                "at most 1e7 recorded rows over t_end = {t_end} (t_end / record_dt = {:.3e}): raise {record_key} or shorten t_end",
                t_end / record_dt
            ),
        ));
    }
    let max_events = f.max_events.unwrap_or(1_000_000);
    if max_events == 0 {
        return Err(Error::invalid("solver.max_events", 0, "a positive count"));
    }
    Ok(SolverConfig {
        method,
        record_dt,
        max_events,
        min_interval: non_negative("solver.min_interval", f.min_interval.unwrap_or(1e-9))?,
        divergence_limit: positive("solver.divergence_limit", f.divergence_limit.unwrap_or(1e8))?,
        event_rtol: {
            let v = positive("solver.event_rtol", f.event_rtol.unwrap_or(1e-6))?;
            if v >= 1.0 {
                return Err(Error::invalid(
                    "solver.event_rtol",
                    v,
                    "a relative accuracy in (0, 1)",
                ));
            }
            v
        },
        max_steps: match f.max_steps.unwrap_or(1_000_000_000) {
            0 => return Err(Error::invalid("solver.max_steps", 0, "a positive count")),
            v => v,
        },
        max_wall_s: positive("solver.max_wall_s", f.max_wall_s.unwrap_or(86_400.0))?,
        agent_events: match f.agent_events.as_deref().unwrap_or("auto") {
            "exact" => AgentEvents::Exact,
            "batched" => AgentEvents::Batched,
            "auto" if n <= AGENT_EVENTS_EXACT_MAX => AgentEvents::Exact,
            "auto" => AgentEvents::Batched,
            other => {
                return Err(Error::invalid(
                    "solver.agent_events",
                    format!("\"{other}\""),
                    format!("\"exact\", \"batched\" or \"auto\" (exact up to {AGENT_EVENTS_EXACT_MAX} agents, batched above)"),
                ))
            }
        },
        fixed_size_kernel: match f.kernel.as_deref().unwrap_or("auto") {
            "auto" => true,
            "general" => false,
            other => {
                return Err(Error::invalid(
                    "solver.kernel",
                    format!("\"{other}\""),
                    "\"auto\" (the fixed-size Euler loop where it applies) or \"general\"",
                ))
            }
        },
    })
}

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
    for ov in overrides {
        let before = value.clone();
        apply_override(&mut value, ov).map_err(perr)?;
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
            if message.contains(&format!("{section}."))
                || message.contains(&format!("[{section}]"))
                || message.contains(&format!("`{section}`"))
            {
                message.push_str(note);
            }
        }
        message
    };
    if let Some(message) = missing_keys(&value) {
        return Err(perr(with_note(message)));
    }
    let de = value;
    serde_path_to_error::deserialize::<_, ScenarioFile>(de).map_err(|e| {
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
        // Name the override when the key it set is the one at fault.
        let from_set = overrides
            .iter()
            .filter_map(|o| o.split_once('=').map(|(k, _)| k.trim()))
            .find(|k| {
                !path.is_empty()
                    && (path == *k
                        || path.starts_with(&format!("{k}."))
                        || k.starts_with(&format!("{path}.")))
            })
            .map(|k| format!(" (set on the command line with --set {k}=...)"))
            .unwrap_or_default();
        if path == "." || path.is_empty() {
            perr(with_note(format!("{message}{from_set}")))
        } else {
            perr(with_note(format!("`{path}`: {message}{from_set}")))
        }
    })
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
        if !missing.is_empty() {
            parts.push(format!("`{section}`: {}", list(&missing)));
        }
    }
    (!parts.is_empty()).then(|| parts.join("; "))
}

/// Applies one `dotted.key=value` override to a TOML table.
pub fn apply_override(root: &mut toml::Value, ov: &str) -> std::result::Result<(), String> {
    let (key, raw) = ov
        .split_once('=')
        .ok_or_else(|| format!("override `{ov}`: expected KEY=VALUE, e.g. auxiliary.beta=2.5"))?;
    let key = key.trim();
    let raw = raw.trim();
    let parsed: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").expect("the key was just written"),
        // A bare word (euler, mirror, ring) is taken as a string; anything else must be TOML.
        Err(_) if !raw.is_empty() && raw.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c)) => {
            toml::Value::String(raw.to_string())
        }
        Err(e) => {
            return Err(format!(
                "override `{ov}`: the value `{raw}` is not valid TOML ({}); write numbers as 2.5, lists as [1, 2], strings as '\"text\"'",
                e.message().trim()
            ))
        }
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!(
            "override `{ov}`: the key `{key}` has an empty part"
        ));
    }
    let mut cur = root;
    for part in &parts[..parts.len() - 1] {
        let table = cur.as_table_mut().ok_or_else(|| {
            format!("override `{ov}`: `{part}` is inside a value that is not a table")
        })?;
        cur = table
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    }
    let table = cur
        .as_table_mut()
        .ok_or_else(|| format!("override `{ov}`: the parent of `{key}` is not a table"))?;
    table.insert(parts[parts.len() - 1].to_string(), parsed);
    Ok(())
}
