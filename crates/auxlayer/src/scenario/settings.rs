//! The validated run settings: how to integrate ([`SolverConfig`]), what to record
//! ([`Recording`]) and the hardware effects ([`Hardware`]), each built once from its
//! section.

use super::checks::{non_negative, positive};
use super::defaults;
use super::file::{HardwareFile, OutputFile, SolverFile};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// How to integrate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case")]
pub enum Method {
    /// Dormand-Prince 5(4) with error control, dense output and exact event location.
    Adaptive {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
    },
    /// Forward Euler with a fixed step (the paper's method).
    Euler {
        /// Step, seconds.
        dt: f64,
    },
}

/// Solver settings, validated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SolverConfig {
    /// Integration method.
    pub method: Method,
    /// Recording interval of the trajectory, seconds (events are recorded as well).
    pub record_dt: f64,
    /// The run stops when the total number of transmissions (both layers, the initial
    /// ones excluded) exceeds this.
    pub max_events: usize,
    /// The run stops ("practical Zeno") when two transmissions of one layer are closer
    /// than this, seconds.
    pub min_interval: f64,
    /// The run stops when a state's magnitude exceeds this.
    pub divergence_limit: f64,
    /// Event accuracy (adaptive): a step with an event is refined until the dense
    /// output's estimated error in each trigger function is below `event_rtol` times its
    /// threshold.
    pub event_rtol: f64,
    /// The run stops after this many steps.
    pub max_steps: u64,
    /// The run stops after this much wall-clock time, seconds.
    pub max_wall_s: f64,
    /// The most attack switches or sinusoid periods over the horizon (checked when the
    /// scenario is built).
    pub max_breakpoints: f64,
    /// How a per-agent rule's events are processed in adaptive mode.
    pub agent_events: AgentEvents,
    /// Whether small Euler runs of the common case (layer-wide dynamic rule, affine
    /// right-hand side, no hardware effects, up to 8 agents) use the fixed-size loop,
    /// and Euler runs of a per-agent rule with single integrators on a mirror design
    /// without attack, input limits, sampled controller or checks at controller ticks
    /// one pass over the agents after the products (`solver.kernel = "auto"`); both
    /// compute the same numbers as the general step.
    pub fixed_size_kernel: bool,
}

/// How the adaptive method processes the events of a per-agent rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AgentEvents {
    /// Each event ends the step there and integration restarts (the reference; O(N)
    /// work per event).
    Exact,
    /// The first crossing of every agent in an accepted step is located and the step's
    /// events are applied in time order at its end (O(degree) per event).
    Batched,
}

/// What a run records, validated (`[output]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recording {
    /// Add a trajectory row at every event (besides the `record_dt` grid).
    pub record_events: bool,
    /// The agents (0-based) whose states are recorded; `None`: all.
    pub agents: Option<Vec<usize>>,
    /// Keep the event log (`events.csv`).
    pub events: bool,
    /// Largest trajectory size, bytes (estimated before the run).
    pub max_bytes: u64,
    /// The MCAP recording to write, as given (relative to the output directory unless
    /// absolute); `None`: none.
    pub mcap: Option<std::path::PathBuf>,
}

impl Default for Recording {
    fn default() -> Self {
        Recording {
            record_events: defaults::RECORD_EVENTS,
            agents: None,
            events: defaults::EVENTS,
            max_bytes: defaults::MAX_BYTES,
            mcap: None,
        }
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

pub(super) fn build_hardware(f: &HardwareFile, t_end: f64) -> Result<Hardware> {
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
        f.measurement_noise.unwrap_or(defaults::MEASUREMENT_NOISE),
    )?;
    if noise_std > 0.0 && controller_period.is_none() {
        return Err(Error::invalid(
            "hardware.measurement_noise",
            noise_std,
            "hardware.controller_rate as well: the noise is drawn once per controller cycle",
        ));
    }
    let events_at_ticks = match f.events.as_deref().unwrap_or(defaults::HARDWARE_EVENTS) {
        "continuous" => false,
        "ticks" => {
            if controller_period.is_none() {
                return Err(Error::invalid(
                    "hardware.events",
                    "\"ticks\"",
                    "hardware.controller_rate as well: the rules are checked at the controller's ticks",
                ));
            }
            true
        }
        other => {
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
        noise_seed: f.noise_seed.unwrap_or(defaults::SEED),
        delay: {
            let d = non_negative("hardware.delay", f.delay.unwrap_or(defaults::DELAY))?;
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

pub(super) fn build_output(f: &OutputFile, n: usize) -> Result<Recording> {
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
    let mcap = match &f.mcap {
        None => None,
        Some(p) if p.trim().is_empty() || !p.ends_with(".mcap") || p.ends_with("/.mcap") => {
            return Err(Error::invalid(
                "output.mcap",
                format!("{p:?}"),
                "a file name ending in .mcap (relative to the output directory unless absolute)",
            ))
        }
        Some(p) => Some(std::path::PathBuf::from(p)),
    };
    Ok(Recording {
        record_events: f.record_events.unwrap_or(defaults.record_events),
        agents,
        events: f.events.unwrap_or(defaults.events),
        max_bytes,
        mcap,
    })
}

/// The default of `solver.max_events` for a run with `senders` senders (2 for the
/// layer-wide rules, 2 N for a per-agent rule): [`defaults::MAX_EVENTS_PER_SENDER`] each,
/// at least [`defaults::MAX_EVENTS_FLOOR`].
pub fn default_max_events(senders: usize) -> usize {
    defaults::MAX_EVENTS_FLOOR.max(defaults::MAX_EVENTS_PER_SENDER.saturating_mul(senders))
}

pub(super) fn build_solver(
    f: &SolverFile,
    output_record_dt: Option<f64>,
    t_end: f64,
    n: usize,
    senders: usize,
) -> Result<SolverConfig> {
    let method = match f.method.as_str() {
        "adaptive" => {
            let rtol = positive("solver.rtol", f.rtol.unwrap_or(defaults::RTOL))?;
            let atol = positive("solver.atol", f.atol.unwrap_or(defaults::ATOL))?;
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
            let dt = positive("solver.dt", f.dt.unwrap_or(defaults::DT))?;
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
        (Some(a), Some(b)) => {
            return Err(Error::invalid(
                "output.record_dt",
                format!(
                    "{} and solver.record_dt = {}",
                    crate::number::number(b),
                    crate::number::number(a)
                ),
                "record_dt in one place: [output] or [solver], not both",
            ))
        }
        (None, Some(v)) => ("output.record_dt", v),
        (v, None) => ("solver.record_dt", v.unwrap_or(defaults::RECORD_DT)),
    };
    let record_dt = positive(record_key, record_dt)?;
    if t_end / record_dt > 1e7 {
        return Err(Error::invalid(
            record_key,
            record_dt,
            format!(
                "at most 1e7 recorded rows over t_end = {t_end} (t_end / record_dt = {}): raise {record_key} or shorten t_end",
                crate::number::number(t_end / record_dt)
            ),
        ));
    }
    let max_events = f.max_events.unwrap_or_else(|| default_max_events(senders));
    if max_events == 0 {
        return Err(Error::invalid("solver.max_events", 0, "a positive count"));
    }
    Ok(SolverConfig {
        method,
        record_dt,
        max_events,
        min_interval: non_negative("solver.min_interval", f.min_interval.unwrap_or(defaults::MIN_INTERVAL))?,
        divergence_limit: positive("solver.divergence_limit", f.divergence_limit.unwrap_or(defaults::DIVERGENCE_LIMIT))?,
        event_rtol: {
            let v = positive("solver.event_rtol", f.event_rtol.unwrap_or(defaults::EVENT_RTOL))?;
            if v >= 1.0 {
                return Err(Error::invalid(
                    "solver.event_rtol",
                    v,
                    "a relative accuracy in (0, 1)",
                ));
            }
            v
        },
        max_steps: match f.max_steps.unwrap_or(defaults::MAX_STEPS) {
            0 => return Err(Error::invalid("solver.max_steps", 0, "a positive count")),
            v => v,
        },
        max_wall_s: positive("solver.max_wall_s", f.max_wall_s.unwrap_or(defaults::MAX_WALL_S))?,
        max_breakpoints: positive(
            "solver.max_breakpoints",
            f.max_breakpoints.unwrap_or(defaults::MAX_BREAKPOINTS),
        )?,
        agent_events: match f.agent_events.as_deref().unwrap_or(defaults::AGENT_EVENTS) {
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
        fixed_size_kernel: match f.kernel.as_deref().unwrap_or(defaults::KERNEL) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agent_events_auto_switches_above_the_exact_max() {
        let f = SolverFile::default();
        let at = |n| build_solver(&f, None, 10.0, n, 2).unwrap().agent_events;
        assert_eq!(at(AGENT_EVENTS_EXACT_MAX), AgentEvents::Exact);
        assert_eq!(at(AGENT_EVENTS_EXACT_MAX + 1), AgentEvents::Batched);
        let f = SolverFile {
            agent_events: Some("exact".into()),
            ..SolverFile::default()
        };
        assert_eq!(
            build_solver(&f, None, 10.0, 1000, 2).unwrap().agent_events,
            AgentEvents::Exact
        );
    }

    #[test]
    fn solver_defaults_and_record_dt_in_one_place() {
        let f = SolverFile::default();
        let s = build_solver(&f, None, 10.0, 4, 2).unwrap();
        assert_eq!(
            s.method,
            Method::Adaptive {
                rtol: 1e-10,
                atol: 1e-12
            }
        );
        assert_eq!(s.record_dt, 0.01);
        assert_eq!(
            build_solver(&f, Some(0.5), 10.0, 4, 2).unwrap().record_dt,
            0.5
        );
        let both = SolverFile {
            record_dt: Some(0.1),
            ..SolverFile::default()
        };
        assert!(build_solver(&both, Some(0.5), 10.0, 4, 2).is_err());
    }

    #[test]
    fn max_events_scales_with_the_senders() {
        let f = SolverFile::default();
        let at = |senders| build_solver(&f, None, 10.0, 4, senders).unwrap().max_events;
        assert_eq!(at(2), 1_000_000);
        assert_eq!(at(100), 1_000_000);
        assert_eq!(at(101), 1_010_000);
        // 10^5 agents with a per-agent rule: 2 * 10^5 senders.
        assert_eq!(at(200_000), 2_000_000_000);
        let given = SolverFile {
            max_events: Some(7),
            ..SolverFile::default()
        };
        assert_eq!(
            build_solver(&given, None, 10.0, 4, 200_000)
                .unwrap()
                .max_events,
            7
        );
    }

    #[test]
    fn euler_step_no_longer_than_the_horizon() {
        let f = SolverFile {
            method: "euler".into(),
            dt: Some(2.0),
            ..SolverFile::default()
        };
        assert!(build_solver(&f, None, 1.0, 4, 2).is_err());
        assert_eq!(
            build_solver(&f, None, 2.0, 4, 2).unwrap().method,
            Method::Euler { dt: 2.0 }
        );
    }

    #[test]
    fn output_agents_are_numbered_from_one_and_listed_once() {
        let with = |agents: Vec<usize>| OutputFile {
            agents: Some(agents),
            ..OutputFile::default()
        };
        let r = build_output(&with(vec![3, 1]), 3).unwrap();
        assert_eq!(r.agents, Some(vec![2, 0]));
        assert!(r.record_events && r.events);
        assert!(build_output(&with(vec![1, 1]), 3).is_err());
        assert!(build_output(&with(vec![0]), 3).is_err());
        assert!(build_output(&with(vec![4]), 3).is_err());
        assert!(build_output(&with(vec![]), 3).is_err());
    }

    #[test]
    fn hardware_noise_and_ticks_need_a_controller() {
        let noisy = HardwareFile {
            measurement_noise: Some(0.1),
            ..HardwareFile::default()
        };
        assert!(build_hardware(&noisy, 10.0).is_err());
        let ticks = HardwareFile {
            events: Some("ticks".into()),
            ..HardwareFile::default()
        };
        assert!(build_hardware(&ticks, 10.0).is_err());
        let h = build_hardware(
            &HardwareFile {
                controller_rate: Some(100.0),
                ..noisy
            },
            10.0,
        )
        .unwrap();
        assert_eq!(h.controller_period, Some(0.01));
        assert_eq!(h.noise_std, 0.1);
        let late = HardwareFile {
            delay: Some(10.0),
            ..HardwareFile::default()
        };
        assert!(build_hardware(&late, 10.0).is_err());
    }
}
