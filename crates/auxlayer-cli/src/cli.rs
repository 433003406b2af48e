//! Command-line arguments.
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// Resilient consensus under false-data-injection attacks, with an auxiliary layer of
/// virtual agents and event-triggered communication between the layers.
///
/// Exit status: 0 success; 1 invalid input or a hard design failure (or, with
/// `check --strict`, a failed condition); 2 a command-line usage error (flags that do
/// not go together included); 3 a run stopped early by a numerical guard or by Ctrl-C
/// during `run`'s simulation (its partial results are still written); 130 Ctrl-C
/// anywhere else; 141 (SIGPIPE, as the shell reports it) stdout closed while the
/// command still wrote to it, e.g. by `| head` (the files written stay).
#[derive(Debug, Parser)]
#[command(name = "auxlayer", version, about, long_about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate a scenario file; write trajectory.csv, events.csv, summary.json and plots.
    Run(RunArgs),
    /// Check a scenario's design against the paper's conditions; simulates only with --observed.
    Check(CheckArgs),
    /// Reproduce the paper's simulation section: figures, Table I and report.html.
    Reproduce(ReproduceArgs),
    /// Run one scenario under several consensus protocols (auxiliary layer, W-MSR, ET-W-MSR,
    /// no defence) and write compare.csv, compare.md and compare.png.
    Compare(CompareArgs),
    /// Search c1, c2, c3, Omega and the initial states that bring Table I closest to the paper.
    Calibrate(CalibrateArgs),
    /// Run the layers as networked nodes on loopback (zenoh), with the attacker in flight.
    #[cfg(feature = "net")]
    Net(NetArgs),
    /// Run one node of a networked deployment (physical, auxiliary or attacker).
    #[cfg(feature = "net")]
    Node(NodeArgs),
    /// Watch a networked run live (a subscriber only).
    #[cfg(feature = "net")]
    Watch(WatchArgs),
    /// Merge the logs of nodes started by hand (`auxlayer node`) into the outputs of
    /// `net`: trajectory.csv, events.csv, summary.json (with `network` and
    /// `prediction`) and plots.
    #[cfg(feature = "net")]
    Merge(MergeArgs),
    /// Write a fresh master key for authenticated links (64 hex digits) to standard output.
    #[cfg(feature = "net")]
    Keygen,
}

/// Overrides shared by the commands that read a scenario.
#[derive(Debug, Args, Clone, Default)]
pub struct Overrides {
    /// Override a scenario key before validation, e.g. `--set auxiliary.beta=2.5`,
    /// `--set solver.method='"euler"'` or `--set physical.initial=[0,0,0,0,0]`
    /// (values are TOML; a bare word is taken as a string). Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = key_value)]
    pub set: Vec<String>,
}

/// A `--set` argument has a key, `=` and a value (a usage error otherwise, exit 2).
fn key_value(s: &str) -> Result<String, String> {
    match s.split_once('=') {
        Some((k, _)) if !k.trim().is_empty() => Ok(s.to_string()),
        _ if s.trim().is_empty() || s.trim() == "=" || s.trim_start().starts_with('=') => {
            Err("expected KEY=VALUE, e.g. --set auxiliary.beta=2.5".to_string())
        }
        _ => Err(format!(
            "expected KEY=VALUE: --set {}=VALUE (e.g. --set auxiliary.beta=2.5)",
            s.trim()
        )),
    }
}

/// A latency in seconds: a plain number, or one with the unit `s`, `ms`, `us` or `ns`.
fn latency_arg(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let (number, scale) = [("ns", 1e-9), ("us", 1e-6), ("ms", 1e-3), ("s", 1.0)]
        .iter()
        .find_map(|(unit, scale)| t.strip_suffix(unit).map(|n| (n, *scale)))
        .unwrap_or((t, 1.0));
    let v: f64 = number.trim().parse().map_err(|_| {
        format!("expected a latency in seconds (0.001) or with a unit (1ms, 500us), not {s:?}")
    })?;
    let v = v * scale;
    if !(v >= 0.0 && v.is_finite()) {
        return Err(format!(
            "the latency must be a non-negative, finite number of seconds, not {s:?}"
        ));
    }
    Ok(v)
}

/// A positive, finite number (seconds, a band): a usage error otherwise (exit 2).
fn positive_arg(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        Ok(_) => Err(format!("expected a positive number, not {s}")),
        Err(_) => Err(format!("expected a positive number, not {s:?}")),
    }
}

/// A whole number of at least `N`: a usage error otherwise (exit 2), negative numbers
/// included (they are values, not flags).
fn at_least<const N: usize>(s: &str) -> Result<usize, String> {
    match s.trim().parse::<i128>() {
        Ok(v) if v >= N as i128 && v <= usize::MAX as i128 => Ok(v as usize),
        Ok(_) => Err(format!("expected a whole number >= {N}, not {s}")),
        Err(_) => Err(format!("expected a whole number >= {N}, not {s:?}")),
    }
}

/// `auxlayer run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario file (TOML).
    pub file: PathBuf,
    /// Output directory.
    #[arg(long, short, default_value = "results")]
    pub out: PathBuf,
    /// Print the summary as JSON on standard output.
    #[arg(long)]
    pub json: bool,
    /// Do not draw plots (CSV and JSON only).
    #[arg(long)]
    pub no_plots: bool,
    /// Also write the run as an MCAP recording of ROS 2 messages (for Foxglove,
    /// Lichtblick, PlotJuggler, Rerun); overrides `[output] mcap`.
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
    /// Scenario overrides.
    #[command(flatten)]
    pub overrides: Overrides,
}

/// `auxlayer compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The scenario file (TOML); its `[protocol]` parameters (f, c0, c1, alpha) are used
    /// by every protocol that has them.
    pub file: PathBuf,
    /// Comma-separated protocols: auxiliary, none, w-msr, et-w-msr or a registered one
    /// (default: the four built-in ones).
    #[arg(long, value_name = "LIST")]
    pub protocols: Option<String>,
    /// Output directory.
    #[arg(long, short, default_value = "results/compare")]
    pub out: PathBuf,
    /// The band of the settling time: the first time from which max_i |x_i - x0| stays
    /// within it.
    #[arg(long, default_value_t = auxlayer::compare::DEFAULT_BAND, allow_negative_numbers = true, value_parser = positive_arg)]
    pub band: f64,
    /// Print the table as JSON on standard output.
    #[arg(long)]
    pub json: bool,
    /// Do not draw compare.png / compare.svg.
    #[arg(long)]
    pub no_plots: bool,
    /// Scenario overrides.
    #[command(flatten)]
    pub overrides: Overrides,
}

/// `auxlayer check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The scenario file (TOML).
    pub file: PathBuf,
    /// Also exit 1 when a theorem condition fails (not only on a hard failure). Without
    /// --observed only the conditions on the design: those on the attack's size along a
    /// run (Assumption 1, or eps against the observed max ||d||), which `run` also
    /// checks, are listed as not checked. The W-MSR graph conditions count when the
    /// scenario runs W-MSR (`protocol.kind` = `w-msr` or `et-w-msr`; the one with
    /// faults only when it attacks); for other protocols they are for comparison.
    #[arg(long)]
    pub strict: bool,
    /// Simulate the scenario (no files written) and check the conditions on the
    /// observed attack too, as `run` does: `check --strict --observed` fails where `run`
    /// reports a failed condition.
    #[arg(long)]
    pub observed: bool,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Scenario overrides.
    #[command(flatten)]
    pub overrides: Overrides,
}

/// `auxlayer reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output directory.
    #[arg(long, short, default_value = "out/paper")]
    pub out: PathBuf,
    /// Number of beta values in the trade-off sweep over [0, 6]: at least 3 (beta = 0 and
    /// two above it, which the claims on the trend with beta compare).
    #[arg(long, default_value_t = 61, allow_negative_numbers = true, value_parser = at_least::<{ auxlayer_paper::reproduce::MIN_SWEEP_POINTS }>)]
    pub sweep_points: usize,
    /// A folder with the paper scenarios (beta0.toml, beta1.toml, beta2.5.toml,
    /// beta5.toml and optionally calibration.json) in place of the built-in copies of
    /// scenarios/paper/.
    #[arg(long, value_name = "DIR")]
    pub scenarios: Option<PathBuf>,
}

/// `auxlayer calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Where to write the best set (beta0.toml, beta1.toml, beta2.5.toml, beta5.toml) and
    /// calibration.json (the command, the parameters and the six numbers reached).
    #[arg(long, short, default_value = "out/calibration")]
    pub out: PathBuf,
    /// Candidates evaluated in the random search.
    #[arg(long, default_value_t = 400, allow_negative_numbers = true, value_parser = at_least::<1>)]
    pub samples: usize,
    /// Seed of the search.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// One set of c1, c2, c3 for the three gains of Table I, or one set per gain.
    #[arg(long, value_enum, default_value_t = CalibrationMode::PerBeta)]
    pub mode: CalibrationMode,
    /// Nelder-Mead evaluations from each of the best random candidates, at most (it stops
    /// once its simplex has shrunk): 0 for none, else more than the values calibrated
    /// (its first simplex takes one per value: 19 with --mode per-beta).
    #[arg(long, default_value_t = 600, allow_negative_numbers = true, value_parser = at_least::<0>)]
    pub refine: usize,
    /// How many of the best random candidates are refined.
    #[arg(long, default_value_t = 2, allow_negative_numbers = true, value_parser = at_least::<1>)]
    pub starts: usize,
    /// Horizon of the runs, seconds (the paper does not give it).
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true, value_parser = positive_arg)]
    pub t_end: f64,
    /// Also write the best set as the paper scenarios into this folder
    /// (e.g. scenarios/paper, which `reproduce` uses).
    #[arg(long, value_name = "DIR")]
    pub scenarios: Option<PathBuf>,
}

/// Whether the constants c1, c2, c3 are shared by the gains of Table I.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CalibrationMode {
    /// One set for beta = 1, 2.5 and 5 (it must satisfy the constraints at beta = 5).
    Shared,
    /// A set per gain, each within that gain's constraints.
    PerBeta,
}

/// `auxlayer net` (with the cargo feature `net`).
#[derive(Debug, Args)]
pub struct NetArgs {
    /// The scenario file (TOML, with an optional `[network]` section).
    pub file: PathBuf,
    /// Output directory (the nodes' own logs go to `<out>/nodes/`).
    #[arg(long, short, default_value = "results/net")]
    pub out: PathBuf,
    /// The router's endpoint, e.g. `tcp/127.0.0.1:7447` (default: a free port on
    /// 127.0.0.1), so that others (`watch`, a script) can join the run.
    #[arg(long, value_name = "ENDPOINT", value_parser = endpoint_arg)]
    pub listen: Option<String>,
    /// Run name in the key expressions (default: the scenario's name).
    #[arg(long)]
    pub run: Option<String>,
    /// Master key file (from `auxlayer keygen`); default: a fresh key for this run.
    #[arg(long, value_name = "FILE")]
    pub key: Option<PathBuf>,
    /// Stop a node at a run time and start it again from its log, e.g. `auxiliary@5s`.
    /// Repeatable. With `--split agents`, `physical` or `auxiliary`: every agent node of
    /// that layer.
    #[arg(long, value_name = "NODE@TIME", value_parser = restart_arg)]
    pub restart: Vec<String>,
    /// Print the summary as JSON on standard output.
    #[arg(long)]
    pub json: bool,
    /// Do not draw plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Also write the merged run as an MCAP recording of ROS 2 messages, stamped with
    /// the wall clock of the run; overrides `[output] mcap`.
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
    /// No live view.
    #[arg(long)]
    pub quiet: bool,
    /// `layers` (default): one node per layer; `agents`: one node (zenoh session) per
    /// agent of each layer, exchanging link messages (rules each agent can check alone:
    /// `distributed`, `periodic` and `continuous`). A single-layer protocol
    /// (`protocol.kind` = `none`, `w-msr`, `et-w-msr`) always runs one node per
    /// physical agent, each applying the protocol to what it hears.
    #[arg(long, value_name = "layers|agents", value_parser = ["layers", "agents"])]
    pub split: Option<String>,
    /// With `--split agents`, or with a single-layer protocol (which runs one node per
    /// agent already): run every node in memory instead of on zenoh, in virtual
    /// time, each message arriving LATENCY seconds of run time after it was sent. The
    /// nodes' checks, faults and logs are those of the networked run; no clock, no
    /// scheduling: the same result on any machine (a dry run of a deployment).
    /// LATENCY is in seconds (`0.001`) or with a unit (`1ms`, `500us`, `0.002s`).
    #[arg(long, value_name = "LATENCY", value_parser = latency_arg, allow_hyphen_values = true)]
    pub in_memory: Option<f64>,
    /// A live Foxglove WebSocket server on HOST:PORT (port 0: any free port; the
    /// address is printed on standard error): the channels of the MCAP recording, as
    /// the layer nodes send them (Foxglove, Lichtblick, PlotJuggler; docs/VIEWING.md).
    #[cfg(feature = "foxglove")]
    #[arg(long, value_name = "HOST:PORT")]
    pub foxglove: Option<String>,
    /// The layer nodes also publish the run as ROS 2 topics over rmw_zenoh, on the
    /// router of `--listen` (`[network] ros2`, default domain 0; docs/NETWORK.md).
    #[arg(long)]
    pub ros2: bool,
    /// Scenario overrides (`network.*` keys too).
    #[command(flatten)]
    pub overrides: Overrides,
}

/// `auxlayer node`.
#[derive(Debug, Args)]
pub struct NodeArgs {
    /// Which node: physical, auxiliary or attacker.
    #[arg(value_parser = ["physical", "auxiliary", "attacker"])]
    pub role: String,
    /// The scenario file.
    pub file: PathBuf,
    /// Endpoints to listen on (this node is then a zenoh router), e.g. `tcp/0.0.0.0:7447`.
    #[arg(long, value_name = "ENDPOINT", value_parser = endpoint_arg)]
    pub listen: Vec<String>,
    /// Endpoints to connect to, e.g. `tcp/aux-pc:7447`.
    #[arg(long, value_name = "ENDPOINT", value_parser = endpoint_arg)]
    pub connect: Vec<String>,
    /// Master key file (needed by the physical and auxiliary nodes when `[network]
    /// authenticate = true`, the default; the attacker has none and ignores it).
    #[arg(long, value_name = "FILE")]
    pub key: Option<PathBuf>,
    /// Run name in the key expressions (default: the scenario's name).
    #[arg(long)]
    pub run: Option<String>,
    /// Where the node writes its log (`<dir>/<node>/`).
    #[arg(long, default_value = "results/nodes")]
    pub log: PathBuf,
    /// Resume from the node's own log (after a crash).
    #[arg(long)]
    pub resume: bool,
    /// `agents`: this node is one agent (`--agent I`) of its layer, or the per-link
    /// attacker; `layers` (default): the whole layer.
    #[arg(long, value_name = "layers|agents", default_value = "layers", value_parser = ["layers", "agents"])]
    pub split: String,
    /// With `--split agents`: the agent, 1-based.
    #[arg(long, value_name = "I", allow_negative_numbers = true, value_parser = at_least::<1>)]
    pub agent: Option<usize>,
    /// The node also publishes its part of the run as ROS 2 topics over rmw_zenoh, on
    /// this node's session (`[network] ros2`, default domain 0; docs/NETWORK.md).
    #[arg(long)]
    pub ros2: bool,
    /// With `--ros2`, the physical node of a robot scenario: `external` drives robots
    /// on ROS 2 (their poses in, `cmd_vel` out) instead of simulating them
    /// (`[network] ros2.robots`).
    #[arg(long, value_name = "simulated|external")]
    pub robots: Option<String>,
    /// Scenario overrides.
    #[command(flatten)]
    pub overrides: Overrides,
}

/// `auxlayer merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The scenario file the nodes ran (with the same `--set` overrides).
    pub file: PathBuf,
    /// The folder that holds the nodes' folders `physical/`, `auxiliary/` and, if the
    /// run had one, `attacker/`: the nodes' `--log` (copy them side by side when the
    /// nodes ran on different machines).
    #[arg(long, default_value = "results/nodes")]
    pub log: PathBuf,
    /// Output directory.
    #[arg(long, short, default_value = "results/merged")]
    pub out: PathBuf,
    /// Print the summary as JSON on standard output.
    #[arg(long)]
    pub json: bool,
    /// Do not draw plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Also write the merged run as an MCAP recording of ROS 2 messages, stamped with
    /// the wall clock of the run (the start the nodes agreed on); overrides `[output]
    /// mcap`.
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
    /// Scenario overrides (`network.*` keys too): those the nodes ran with.
    #[command(flatten)]
    pub overrides: Overrides,
}

/// `auxlayer watch`.
#[derive(Debug, Args)]
pub struct WatchArgs {
    /// Endpoint of a node or router of the run, e.g. `tcp/127.0.0.1:7447`.
    #[arg(long, value_name = "ENDPOINT", required = true, value_parser = endpoint_arg)]
    pub connect: Vec<String>,
    /// The run's name.
    #[arg(long, default_value = "*")]
    pub run: String,
    /// Stop after this many seconds (default: when every node says it is done).
    #[arg(long, allow_negative_numbers = true, value_parser = positive_arg)]
    pub duration: Option<f64>,
    /// A live Foxglove WebSocket server on HOST:PORT (port 0: any free port; the
    /// address is printed on standard error): the channels of the MCAP recording, as
    /// the layer nodes send them; the server starts when the first feed message has
    /// named them (Foxglove, Lichtblick, PlotJuggler; docs/VIEWING.md).
    #[cfg(feature = "foxglove")]
    #[arg(long, value_name = "HOST:PORT")]
    pub foxglove: Option<String>,
}

/// A zenoh endpoint of the form `tcp/HOST:PORT` (`--listen`, `--connect`), checked as
/// the command line reads it: a usage error otherwise (exit 2), saying the form, rather
/// than zenoh's own error when the session opens.
fn endpoint_arg(s: &str) -> Result<String, String> {
    let form = "expected tcp/HOST:PORT, e.g. tcp/127.0.0.1:7447 (PORT a number from 0 to 65535)";
    let Some(rest) = s.strip_prefix("tcp/") else {
        return Err(format!("{form}, not {s:?}"));
    };
    let Some((host, port)) = rest.rsplit_once(':') else {
        return Err(format!("{form}, not {s:?}: no :PORT"));
    };
    let bracketed = host.starts_with('[') && host.ends_with(']') && host.len() > 2;
    if host.is_empty()
        || host.chars().any(|c| c.is_whitespace() || c.is_control())
        || (host.contains(':') && !bracketed)
        || host.contains(['/', '?', '#', '@'])
    {
        return Err(format!("{form}, not {s:?}: the host {host:?} is no host name or address (an IPv6 address goes in brackets, tcp/[::1]:7447)"));
    }
    if port.is_empty() || !port.bytes().all(|b| b.is_ascii_digit()) || port.parse::<u16>().is_err()
    {
        return Err(format!(
            "{form}, not {s:?}: the port {port:?} is no number from 0 to 65535"
        ));
    }
    Ok(s.to_string())
}

/// `--restart NODE@TIME`, checked as the command line reads it (a wrong one is a usage
/// error, exit status 2), by the networked runtime's own parser.
fn restart_arg(s: &str) -> Result<String, String> {
    #[cfg(feature = "net")]
    {
        auxlayer_net::net::parse_restart(s)
            .map(|_| s.to_string())
            .map_err(|e| e.to_string())
    }
    #[cfg(not(feature = "net"))]
    {
        Ok(s.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::{endpoint_arg, latency_arg};

    #[test]
    fn an_endpoint_is_tcp_host_port() {
        for good in [
            "tcp/127.0.0.1:7447",
            "tcp/aux-pc:0",
            "tcp/[::1]:65535",
            "tcp/0.0.0.0:7447",
        ] {
            assert_eq!(endpoint_arg(good).as_deref(), Ok(good));
        }
        for (bad, says) in [
            ("foo", "not \"foo\""),
            ("tcp/127.0.0.1:17447x", "the port \"17447x\""),
            ("tcp/127.0.0.1:65536", "the port \"65536\""),
            ("tcp/127.0.0.1", "no :PORT"),
            ("tcp/:7447", "the host \"\""),
            ("tcp/::1:7447", "in brackets"),
            ("udp/127.0.0.1:7447", "expected tcp/HOST:PORT"),
            ("tcp/127.0.0.1:-1", "the port \"-1\""),
        ] {
            let e = endpoint_arg(bad).unwrap_err();
            assert!(
                e.contains(says) && e.contains("tcp/HOST:PORT"),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn a_latency_takes_seconds_or_a_unit() {
        assert_eq!(latency_arg("0.001"), Ok(0.001));
        assert_eq!(latency_arg("1ms"), Ok(1e-3));
        assert_eq!(latency_arg("500us"), Ok(500.0 * 1e-6));
        assert_eq!(latency_arg("0.002s"), Ok(0.002));
        assert_eq!(latency_arg("0"), Ok(0.0));
        let e = latency_arg("1 fortnight").unwrap_err();
        assert!(e.contains("1ms") && e.contains("\"1 fortnight\""), "{e}");
        for bad in ["-1ms", "nan", "inf", "1e400"] {
            assert!(latency_arg(bad).is_err(), "{bad}");
        }
    }
}
