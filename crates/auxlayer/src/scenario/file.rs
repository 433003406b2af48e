//! The scenario file as written ([`ScenarioFile`]) and its sections other than the
//! layers' and the trigger's: output, dynamics, hardware, attack and solver.

use super::defaults;
use super::layers::{AuxiliaryFile, PhysicalFile};
use super::tagged::tagged_section;
use super::trigger::TriggerFile;
use crate::protocol::ProtocolFile;
use crate::robot::UnicycleFile;
use serde::{Deserialize, Serialize};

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
    /// The auxiliary layer (required for the auxiliary layer only).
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
    /// The consensus protocol (default: the paper's auxiliary layer).
    #[serde(default, skip_serializing_if = "ProtocolFile::is_default")]
    pub protocol: ProtocolFile,
    /// Settings of the networked runtime, kept as written (it validates its own keys).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub network: Option<toml::Table>,
    /// The sections (`auxiliary`, `trigger`) the file did not give, filled because a
    /// single-layer protocol does not use them (see [`super::parse_file`]); the
    /// auxiliary layer refuses to run on them.
    #[serde(skip)]
    pub implied: Vec<String>,
}

/// `[output]`: what a run records. Defaults: `record_events = true`, every agent,
/// `events = true`, `max_bytes = 1073741824` (1 GiB), no `mcap` recording; `record_dt`
/// may be given here instead of in `[solver]` (not in both).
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
    /// Also write the run as an MCAP recording (ROS 2 messages) to this file, relative
    /// to the output directory unless absolute.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mcap: Option<String>,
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
    pub(crate) fn is_default(&self) -> bool {
        *self == HardwareFile::default()
    }
}

tagged_section!(DynamicsFile, ["unicycle" => Unicycle(UnicycleFile)], ["single-integrator" => SingleIntegrator]);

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
    /// Links replaying what they carried during a recorded window.
    Replay(ReplayAttack),
    /// Links delivering nothing during attack windows (the receivers hold).
    Dos(DosAttack),
    /// Compromised agents sending the attacker's values.
    Byzantine(ByzantineAttack),
    /// A ramp `min(slope t, cap)` on links.
    Ramp(RampAttack),
}

/// A directed link `from -> to` (agents from 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkEnds {
    /// Sender j (from 1).
    pub from: usize,
    /// Receiver i (from 1).
    pub to: usize,
}

/// `kind = "replay"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReplayAttack {
    /// The attacked links.
    pub links: Vec<LinkEnds>,
    /// Start of the recorded window, seconds.
    pub record_from: f64,
    /// End of the recorded window, seconds.
    pub record_to: f64,
    /// When the replay starts, seconds (`>= record_to`).
    pub start: f64,
}

/// `kind = "dos"`: periodic windows (`duration`, `offset`) or seeded random ones
/// (`max_fraction`, `seed`), one per `period`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DosAttack {
    /// The attacked links (default: every directed link of the physical graph).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub links: Option<Vec<LinkEnds>>,
    /// Period of the windows (periodic), or length of the frames each holding one
    /// random window, seconds.
    pub period: f64,
    /// Length of each window, seconds (periodic).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// Start of the first window, seconds (periodic; default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<f64>,
    /// Largest fraction of each frame under attack (random windows), in [0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_fraction: Option<f64>,
    /// Seed of the random windows (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
}

/// `kind = "byzantine"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ByzantineAttack {
    /// What each compromised agent sends to whom (a later entry for the same receiver
    /// wins).
    pub agents: Vec<ByzantineEntry>,
}

/// One entry of `kind = "byzantine"`: `agent` sends `value + slope t` to `to`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ByzantineEntry {
    /// The compromised agent (from 1).
    pub agent: usize,
    /// `"all"` (every neighbour) or a list of neighbours (from 1).
    pub to: Receivers,
    /// The value sent at `t = 0`.
    pub value: f64,
    /// Its rate of change, per second (default 0).
    #[serde(default)]
    pub slope: f64,
}

/// The receivers of a byzantine entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Receivers {
    /// `"all"`.
    Word(String),
    /// Agents from 1.
    List(Vec<usize>),
}

/// `kind = "ramp"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RampAttack {
    /// The attacked links.
    pub links: Vec<LinkEnds>,
    /// Slope, state units per second (nonzero).
    pub slope: f64,
    /// Cap, state units (nonzero, with the sign of the slope).
    pub cap: f64,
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
    #[serde(default = "defaults::seed")]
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

tagged_section!(AttackFile, ["offset" => Offset(OffsetAttack), "constant" => Constant(ConstantAttack), "sinusoid" => Sinusoid(SinusoidAttack), "links" => Links(LinksAttack), "bounded-random" => BoundedRandom(BoundedRandomAttack), "replay" => Replay(ReplayAttack), "dos" => Dos(DosAttack), "byzantine" => Byzantine(ByzantineAttack), "ramp" => Ramp(RampAttack)], ["none" => None]);

/// `[solver]`, its defaults in [`super::defaults`]. `rtol`/`atol` apply to the adaptive
/// method and `dt` to Euler; a file may keep both, so that `--set solver.method=euler`
/// switches methods without editing it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverFile {
    /// `"adaptive"` or `"euler"`.
    #[serde(default = "defaults::method")]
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
    /// The most attack features over the horizon the integrator is asked to resolve:
    /// switches of a piecewise-constant attack (`t_end / period`) and periods of a
    /// sinusoid (`|frequency| t_end / 2 pi`). Refused at start above it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_breakpoints: Option<f64>,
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

impl Default for SolverFile {
    fn default() -> Self {
        SolverFile {
            method: defaults::method(),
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
            max_breakpoints: None,
            agent_events: None,
            kernel: None,
        }
    }
}
