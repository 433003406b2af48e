//! A seeded fuzz campaign over `[network]`: every key with values of every type and
//! size, alone and in random combinations, through the parser and the checks; then
//! random fault and timing settings through whole in-memory runs of one node per agent
//! (no clock, no sockets: the same inputs give the same run on any machine).
//!
//! Whatever the input: no panic; an error names a `network.` key (or the scenario key
//! it collides with) in a bounded message; an accepted setting gives a run whose ticks
//! can be taken and held (at most `MAX_TICKS`, at most `MAX_WALL_TICK_RATE` per wall
//! second, link delays shorter than the horizon); an in-memory run ends, and one that
//! reports completion has finite states only.
//!
//! `AUXLAYER_FUZZ_CASES` (default 600) and `AUXLAYER_FUZZ_SEED` run a longer or different
//! campaign.

use auxlayer_core::rng::SplitMix64;
use auxlayer_net::config::{
    load_text, NetScenario, KEYS, MAX_TICKS, MAX_WALL_TICK_RATE, ROS2_KEYS,
};
use auxlayer_net::net::{run_net, NetOptions};
use auxlayer_net::node::tick_period;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

const PAPER: &str = include_str!("../../../scenarios/paper-simulation.toml");
const RING: &str = include_str!("../../../scenarios/bench/ring10-distributed.toml");

fn var(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Values of every TOML type, the boundaries and the extremes.
const VALUES: &[&str] = &[
    "0",
    "1",
    "-1",
    "2",
    "5",
    "1000",
    "1e6",
    "1e9",
    "1e300",
    "-1e300",
    "0.0",
    "0.5",
    "1.0",
    "1.5",
    "1e-300",
    "-0.0",
    "nan",
    "inf",
    "-inf",
    "true",
    "false",
    "\"relay\"",
    "\"local\"",
    "\"\"",
    "\"x\"",
    "[]",
    "[1, 2]",
    "{}",
    "{ a = 1 }",
    "[{ from = \"physical\", to = \"auxiliary\", delay = 0.01 }]",
    "[{ from = 1, to = 2, loss = 2.0 }]",
    "[{ from = 0, to = 2 }]",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551616",
];

/// One override: a `[network]` key (or a `network.ros2` one) and a value.
fn override_of(rng: &mut SplitMix64) -> String {
    let pick = |rng: &mut SplitMix64, n: usize| (rng.next_u64() % n as u64) as usize;
    let value = VALUES[pick(rng, VALUES.len())];
    if rng.next_f64() < 0.15 {
        let (k, _) = ROS2_KEYS[pick(rng, ROS2_KEYS.len())];
        format!("network.ros2.{k}={value}")
    } else {
        let (k, _) = KEYS[pick(rng, KEYS.len())];
        format!("network.{k}={value}")
    }
}

/// What holds of one input, whatever it is.
fn check(text: &str, overrides: &[String]) -> Option<NetScenario> {
    let got = catch_unwind(AssertUnwindSafe(|| {
        load_text(text, Path::new("fuzz.toml"), "fuzz", overrides)
    }));
    let got = got.unwrap_or_else(|_| panic!("panicked on {overrides:?}"));
    match got {
        Err(e) => {
            let m = e.to_string();
            assert!(
                m.contains("network") || m.contains("override"),
                "{overrides:?}: the error names no key: {m}"
            );
            assert!(
                m.len() < 4000,
                "{overrides:?}: a message of {} bytes",
                m.len()
            );
            None
        }
        Ok(ns) => {
            let (sc, net) = (&ns.scenario, &ns.network);
            let tick = tick_period(sc, net);
            assert!(tick.is_finite() && tick > 0.0, "{overrides:?}: tick {tick}");
            assert!(
                sc.t_end / tick <= MAX_TICKS,
                "{overrides:?}: {} ticks",
                sc.t_end / tick
            );
            assert!(net.time_scale / tick <= MAX_WALL_TICK_RATE, "{overrides:?}");
            assert!(net.link_every >= 1 && net.max_age > 0.0, "{overrides:?}");
            let mut faults = vec![net.faults()];
            faults.extend(net.links.iter().map(|l| l.faults()));
            for f in faults {
                for p in [f.loss, f.reorder, f.duplicate] {
                    assert!((0.0..=1.0).contains(&p), "{overrides:?}: probability {p}");
                }
                assert!(
                    f.delay >= 0.0 && f.delay < sc.t_end,
                    "{overrides:?}: delay {}",
                    f.delay
                );
                assert!(f.jitter.is_finite() && f.jitter >= 0.0, "{overrides:?}");
            }
            Some(ns)
        }
    }
}

/// Every key with every value alone, then random combinations of two to four.
#[test]
fn network_settings_of_any_key_and_value_are_checked_and_named() {
    let mut accepted = 0;
    for (k, _) in KEYS {
        for v in VALUES {
            accepted += check(PAPER, &[format!("network.{k}={v}")]).is_some() as usize;
        }
    }
    for (k, _) in ROS2_KEYS {
        for v in VALUES {
            accepted += check(PAPER, &[format!("network.ros2.{k}={v}")]).is_some() as usize;
        }
    }
    let cases = var("AUXLAYER_FUZZ_CASES", 600);
    let mut rng = SplitMix64::new(var("AUXLAYER_FUZZ_SEED", 20261224));
    for _ in 0..cases {
        let n = 2 + (rng.next_u64() % 3) as usize;
        let ov: Vec<String> = (0..n).map(|_| override_of(&mut rng)).collect();
        accepted += check(PAPER, &ov).is_some() as usize;
    }
    // Both branches ran.
    assert!(accepted > 50, "only {accepted} inputs accepted");
}

/// Random faults and timing through whole in-memory runs of one node per agent: each
/// run ends, with an error or a termination, and a completed one has finite states.
#[test]
fn in_memory_runs_under_random_faults_end_with_finite_numbers() {
    let cases = var("AUXLAYER_FUZZ_CASES", 600) / 20;
    let mut rng = SplitMix64::new(var("AUXLAYER_FUZZ_SEED", 20261224) ^ 0x5eed);
    let mut completed = 0;
    for case in 0..cases.max(5) {
        let mut u = || rng.next_f64();
        let ov = vec![
            "t_end=0.3".to_string(),
            format!(
                "network.tick_rate={}",
                [200.0, 1000.0, 2500.0][(u() * 3.0) as usize % 3]
            ),
            format!("network.link_every={}", 1 + (u() * 8.0) as u64),
            format!("network.loss={}", u() * 0.6),
            format!("network.delay={}", u() * 0.02),
            format!("network.jitter={}", u() * 0.02),
            format!("network.reorder={}", u() * 0.5),
            format!("network.duplicate={}", u() * 0.5),
            format!("network.max_age={}", 0.001 + u()),
            format!("network.authenticate={}", u() < 0.7),
            format!("network.seed={}", (u() * 1e6) as u64),
        ];
        let Some(ns) = check(RING, &ov) else {
            continue;
        };
        let out = tempfile::tempdir().unwrap();
        let opts = NetOptions {
            out: out.path().to_path_buf(),
            split_agents: true,
            in_memory: Some(1e-4 * (1.0 + 10.0 * u())),
            ..NetOptions::default()
        };
        let got = catch_unwind(AssertUnwindSafe(|| run_net(ns, &opts)))
            .unwrap_or_else(|_| panic!("case {case}: the run panicked on {ov:?}"));
        if let Ok(o) = got {
            if o.run.termination.completed() {
                completed += 1;
                assert!(
                    o.run.y_final.iter().all(|v| v.is_finite()),
                    "case {case}: completed with a non-finite state: {ov:?}"
                );
            }
        }
    }
    assert!(completed >= 1, "no run completed");
}
