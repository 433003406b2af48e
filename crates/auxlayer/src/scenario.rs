//! Scenario files: the raw TOML data ([`ScenarioFile`]) and its validation, once, into a
//! [`Scenario`] that nothing downstream re-validates.
//!
//! Unknown keys are errors. Any key can be overridden before validation with
//! `section.key=value` (the value is TOML: `2.5`, `"euler"`, `[1, 2]`).

use crate::attack::{self, Attack, LinkInjection};
use crate::design::{pinned_system_matrix, DesignNorms, LayerDesign};
use crate::dynamics::{AgentDynamics, SingleIntegrator};
use crate::error::{Error, Result};
use crate::graph::{pinned_vector, Generator, Graph};
use crate::linalg::MatrixNorm;
use crate::robot::{Unicycle, UnicycleFile};
use crate::sim::{Method, SolverConfig};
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
#[serde(deny_unknown_fields)]
pub struct PhysicalFile {
    /// Undirected edges, agents numbered from 1 (or use `graph`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub edges: Option<Vec<[usize; 2]>>,
    /// Number of agents with `edges` (default: the largest agent named).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agents: Option<usize>,
    /// A generated graph in place of `edges`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub graph: Option<Generator>,
    /// Agents that hear the leader (numbered from 1).
    pub pinned: Vec<usize>,
    /// Leader state `x0`.
    pub leader: f64,
    /// Initial physical states, one per agent.
    pub initial: Vec<f64>,
}

/// `[auxiliary]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AuxiliaryFile {
    /// Inter-layer gain `beta >= 0` (0: no auxiliary layer).
    pub beta: f64,
    /// `"mirror"`, `"graph"` or `"explicit"`.
    pub design: String,
    /// Initial auxiliary states (default: zeros).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<Vec<f64>>,
    /// `design = "graph"`: the virtual agents' edges (or `graph`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub edges: Option<Vec<[usize; 2]>>,
    /// `design = "graph"`: a generated graph in place of `edges`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub graph: Option<Generator>,
    /// `design = "graph"`: pinning weights `w_i >= 0`, at least one positive.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<Vec<f64>>,
    /// `design = "explicit"`: `H`, rows.
    #[serde(default, rename = "H", skip_serializing_if = "Option::is_none")]
    pub h: Option<Vec<Vec<f64>>>,
    /// `design = "explicit"`: `K`, rows.
    #[serde(default, rename = "K", skip_serializing_if = "Option::is_none")]
    pub k: Option<Vec<Vec<f64>>>,
    /// `design = "explicit"`: `G`, rows.
    #[serde(default, rename = "G", skip_serializing_if = "Option::is_none")]
    pub g: Option<Vec<Vec<f64>>>,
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

tagged_section!(TriggerFile, ["periodic" => Periodic(PeriodicTrigger), "static" => Static(StaticTrigger), "dynamic" => Dynamic(DynamicTrigger)], ["continuous" => Continuous]);
tagged_section!(DynamicsFile, ["unicycle" => Unicycle(UnicycleFile)], ["single-integrator" => SingleIntegrator]);
tagged_section!(AttackFile, ["offset" => Offset(OffsetAttack), "constant" => Constant(ConstantAttack), "sinusoid" => Sinusoid(SinusoidAttack), "links" => Links(LinksAttack), "bounded-random" => BoundedRandom(BoundedRandomAttack)], ["none" => None]);

/// `[solver]`. Defaults: `method = "adaptive"`, `rtol = 1e-10`, `atol = 1e-12`,
/// `dt = 1e-5` (Euler), `record_dt = 0.01`, `max_events = 1000000`,
/// `min_interval = 1e-9`, `divergence_limit = 1e8`. `rtol`/`atol` apply to the adaptive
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

fn layer_graph(
    edges: &Option<Vec<[usize; 2]>>,
    agents: Option<usize>,
    graph: &Option<Generator>,
    section: &str,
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
            let n = agents.unwrap_or_else(|| e.iter().flatten().copied().max().unwrap_or(0));
            Graph::from_edges(n, e, &format!("{section}.edges"))
        }
        (None, Some(g)) => {
            unused(&format!("{section}.agents"), agents.is_some(), "with `edges`")?;
            Graph::generate(g, &format!("{section}.graph"))
        }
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
        let graph = layer_graph(&p.edges, p.agents, &p.graph, "physical")?;
        graph.require_connected(if p.graph.is_some() {
            "physical.graph"
        } else {
            "physical.edges"
        })?;
        let n = graph.len();
        let b = DVector::from_vec(pinned_vector(n, &p.pinned, "physical.pinned")?);
        let leader = finite("physical.leader", p.leader)?;
        let initial_x = vector("physical.initial", &p.initial, n)?;
        let a = pinned_system_matrix(&graph.laplacian(), &b);

        let aux = &file.auxiliary;
        let beta = non_negative("auxiliary.beta", aux.beta)?;
        let initial_z = match &aux.initial {
            Some(z) => vector("auxiliary.initial", z, n)?,
            None => vec![0.0; n],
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
                LayerDesign::mirror(a.clone(), b.clone())?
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
                let gz = layer_graph(&aux.edges, agents, &aux.graph, "auxiliary")?;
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
                        format!("{w:?}"),
                        "weights >= 0 with at least one positive",
                    ));
                }
                LayerDesign::graph(a.clone(), b.clone(), &gz.laplacian(), &DVector::from_vec(w))?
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
                LayerDesign::explicit(
                    a.clone(),
                    b.clone(),
                    get("H", &aux.h)?,
                    get("K", &aux.k)?,
                    get("G", &aux.g)?,
                )?
            }
            other => {
                return Err(Error::invalid(
                    "auxiliary.design",
                    format!("\"{other}\""),
                    "one of \"mirror\", \"graph\", \"explicit\"",
                ));
            }
        };

        let attack = build_attack(&file.attack, &graph, &a, b.as_slice(), leader)?;
        let (trigger, trigger_params, norm, eta0, nu0) =
            build_trigger(&file.trigger, &design, beta)?;
        let norms = design.norms(norm);
        let solver = build_solver(&file.solver, t_end)?;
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
            output: crate::sim::Recording::default(),
            file,
        })
    }

    /// Number of agents per layer.
    pub fn agents(&self) -> usize {
        self.graph.len()
    }

    /// Each agent's initial internal variables `(eta_i(0), nu_i(0))` under a per-agent
    /// rule.
    pub fn agent_internal0(&self) -> (f64, f64) {
        (self.eta0, self.nu0)
    }

    /// The consensus law of both layers as the agent core sees it (sparse rows).
    pub fn law(&self) -> auxlayer_core::ConsensusLaw {
        let csr = crate::linalg::csr;
        let d = &self.design;
        auxlayer_core::ConsensusLaw::new(
            csr(&d.a),
            csr(&d.h),
            csr(&d.k),
            csr(&d.g),
            d.b.iter().copied().collect(),
            self.beta,
            self.leader,
        )
    }
}

fn build_attack(
    f: &AttackFile,
    graph: &Graph,
    a: &DMatrix<f64>,
    b: &[f64],
    x0: f64,
) -> Result<Box<dyn Attack>> {
    let n = graph.len();
    Ok(match f {
        AttackFile::None => Box::new(attack::NoAttack),
        AttackFile::Offset(OffsetAttack { target }) => Box::new(attack::Offset::new(
            &crate::linalg::csr(a),
            b,
            x0,
            finite("attack.target", *target)?,
        )),
        AttackFile::Constant(ConstantAttack { d }) => Box::new(attack::Constant {
            d: vector("attack.d", d, n)?,
        }),
        AttackFile::Sinusoid(SinusoidAttack {
            amplitude,
            frequency,
            phase,
        }) => Box::new(attack::Sinusoid {
            amplitude: vector("attack.amplitude", amplitude, n)?,
            frequency: vector("attack.frequency", frequency, n)?,
            phase: vector("attack.phase", phase, n)?,
        }),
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
                    bias: finite(&format!("{field}.bias"), l.bias)?,
                    amplitude: finite(&format!("{field}.amplitude"), l.amplitude)?,
                    frequency: finite(&format!("{field}.frequency"), l.frequency)?,
                    phase: finite(&format!("{field}.phase"), l.phase)?,
                });
            }
            Box::new(attack::Links { links: out })
        }
        AttackFile::BoundedRandom(BoundedRandomAttack {
            bound,
            period,
            seed,
        }) => Box::new(attack::BoundedRandom {
            bound: non_negative("attack.bound", *bound)?,
            period: positive("attack.period", *period)?,
            seed: *seed,
        }),
    })
}

type BuiltTrigger = (RuleKind, TriggerParams, MatrixNorm, f64, f64);

fn build_trigger(f: &TriggerFile, design: &LayerDesign, beta: f64) -> Result<BuiltTrigger> {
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
            let dbar = non_negative("trigger.attack_bound", *attack_bound)?;
            let nm = design.norms(*norm);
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
        TriggerFile::Dynamic(DynamicTrigger {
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
        }) => {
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
            let nm = design.norms(*norm);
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
                            format!("a value <= eps = {e}, since {} = eps - ||P_x||^2 Dbar^2 / c3", carrier.0),
                        ));
                    }
                    (v, Some(e), None)
                }
                (None, Some(e), Some(d)) => {
                    let e = positive("trigger.eps", *e)?;
                    let d = non_negative("trigger.attack_bound", *d)?;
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
            let t = trigger::Dynamic {
                alpha_x: c2 / (beta * nm.pz_g * nm.pz_g + sigma1 * c2),
                alpha_z: c1 / (beta * nm.px_k * nm.px_k + sigma2 * c1),
                omega: omega_v,
                mu: mu_v,
                sigma1,
                sigma2,
                scope: Scope::Layer,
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
            };
            (RuleKind::Dynamic(t), p, *norm, eta0, nu0)
        }
    })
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
    Ok(Hardware {
        controller_period,
        events_at_ticks: false,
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

fn build_solver(f: &SolverFile, t_end: f64) -> Result<SolverConfig> {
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
    let record_dt = positive("solver.record_dt", f.record_dt.unwrap_or(0.01))?;
    if t_end / record_dt > 1e7 {
        return Err(Error::invalid(
            "solver.record_dt",
            record_dt,
            format!(
                "at most 1e7 recorded rows over t_end = {t_end} (t_end / record_dt = {:.3e}): raise solver.record_dt or shorten t_end",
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
        event_rtol: 1e-6,
        max_steps: 1_000_000_000,
        max_wall_s: 86_400.0,
        agent_events: crate::sim::AgentEvents::Exact,
    })
}

/// Parses scenario text (from `origin`, for messages) and applies `key=value` overrides.
pub fn parse_file(text: &str, origin: &Path, overrides: &[String]) -> Result<ScenarioFile> {
    let perr = |message: String| Error::Parse {
        path: origin.to_path_buf(),
        message,
    };
    let mut value: toml::Value =
        toml::from_str(text).map_err(|e| perr(format!("not valid TOML: {}", e.message())))?;
    for ov in overrides {
        apply_override(&mut value, ov).map_err(perr)?;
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
            perr(format!("{message}{from_set}"))
        } else {
            perr(format!("`{path}`: {message}{from_set}"))
        }
    })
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
