//! The defaults of the scenario keys that belong to no type of their own, each written
//! once here and read by the parser. The defaults that do belong to a type sit beside it
//! (a `Default` impl, or a constant such as [`crate::graph::MAX_AGENTS`]); every key with
//! a default is listed, with it, in [`super::keys::table`], which
//! `crates/auxlayer/tests/scenario_keys.rs` checks `docs/SCENARIO.md` against.

/// `solver.method`.
pub const METHOD: &str = "adaptive";
/// `solver.rtol`.
pub const RTOL: f64 = 1e-10;
/// `solver.atol`.
pub const ATOL: f64 = 1e-12;
/// `solver.dt`, seconds.
pub const DT: f64 = 1e-5;
/// `solver.record_dt` and `output.record_dt`, seconds.
pub const RECORD_DT: f64 = 0.01;
/// `solver.max_events` per sender (a layer, or an agent under the distributed rule): a
/// run whose senders each send more than this has an event rate worth a look (the paper
/// scenario sends about 1,100 per layer).
pub const MAX_EVENTS_PER_SENDER: usize = 10_000;
/// The smallest default of `solver.max_events`: a fixed count stopped healthy large runs
/// (10^5 agents sending 80 times a second each reach 10^6 transmissions in 0.06 s).
pub const MAX_EVENTS_FLOOR: usize = 1_000_000;
/// `solver.min_interval`, seconds.
pub const MIN_INTERVAL: f64 = 1e-9;
/// `solver.divergence_limit`.
pub const DIVERGENCE_LIMIT: f64 = 1e8;
/// `solver.event_rtol`.
pub const EVENT_RTOL: f64 = 1e-6;
/// `solver.max_steps`.
pub const MAX_STEPS: u64 = 1_000_000_000;
/// `solver.max_wall_s`, seconds.
pub const MAX_WALL_S: f64 = 86_400.0;
/// `solver.max_breakpoints`: a million switches or periods of the attack over the
/// horizon (each costs the adaptive method a restart or a few steps).
pub const MAX_BREAKPOINTS: f64 = 1e6;
/// `solver.agent_events`.
pub const AGENT_EVENTS: &str = "auto";
/// `solver.kernel`.
pub const KERNEL: &str = "auto";

/// `output.record_events`.
pub const RECORD_EVENTS: bool = true;
/// `output.events`.
pub const EVENTS: bool = true;
/// `output.max_bytes`: 1 GiB.
pub const MAX_BYTES: u64 = 1 << 30;

/// `hardware.measurement_noise`.
pub const MEASUREMENT_NOISE: f64 = 0.0;
/// `hardware.delay`, seconds.
pub const DELAY: f64 = 0.0;
/// `hardware.events`.
pub const HARDWARE_EVENTS: &str = "continuous";

/// Every seed a file may leave out: `initial.seed`, `attack.seed`, `hardware.noise_seed`.
pub const SEED: u64 = 0;
/// `attack.offset` (`dos`), seconds.
pub const DOS_OFFSET: f64 = 0.0;

/// [`SEED`], for serde.
pub(crate) fn seed() -> u64 {
    SEED
}

/// `solver.method` ([`METHOD`]), for serde.
pub(crate) fn method() -> String {
    METHOD.into()
}
