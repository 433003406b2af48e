//! One scenario under several protocols: the same graph, attack, initial state, horizon
//! and solver, run in parallel, and the figures a comparison needs.
//!
//! How messages are counted: `events` are the event-triggered transmissions (the
//! auxiliary layer's inter-layer samples of both layers, or ET-W-MSR's broadcasts);
//! `link_messages` are the values sent between neighbours on the physical links: for a
//! link used continuously (the auxiliary layer's physical layer, `none`, `w-msr`) one
//! per directed link and accepted step, for ET-W-MSR one per broadcast and neighbour.
//! The count of a continuous link is solver steps times directed links, set by the
//! integrator's step and not by the protocol: `compare.csv` keeps it, and what a reader
//! sees (the printed table, `compare.md`, the report) writes [`CONTINUOUS`] instead
//! ([`continuous_links`]).

use crate::error::Result;
use crate::protocol::BUILT_IN;
use crate::scenario::Scenario;
use crate::sim::Termination;
use crate::single::output::mean_last_tenth;
use crate::single::simulate_single;
use serde::Serialize;

/// The default band of [`Outcome::settle_time`].
pub const DEFAULT_BAND: f64 = 0.05;

/// What a reader's table writes for the `link_messages` of a protocol whose physical
/// links are used at every solver step ([`continuous_links`]): its count is of steps
/// times links, not of transmissions, and is not set beside ET-W-MSR's broadcasts.
pub const CONTINUOUS: &str = "continuous";

/// `compare.csv`'s column that says what its `link_messages` count.
pub const LINK_COUNTS: &str = "link_messages_count";

/// [`LINK_COUNTS`] of a protocol whose links are used at every solver step.
pub const STEPS_TIMES_LINKS: &str = "solver steps x directed links";

/// [`LINK_COUNTS`] of a protocol that sends values on its links when it broadcasts.
pub const VALUES_SENT: &str = "values sent";

/// Whether `protocol` uses its physical links at every step of the solver (the auxiliary
/// layer's physical layer, `none`, `w-msr`), so that its `link_messages` count solver
/// steps times links, not transmissions; ET-W-MSR's count its broadcasts.
pub fn continuous_links(sc: &Scenario, protocol: &str) -> bool {
    sc.protocol
        .with_kind(protocol)
        .ok()
        .and_then(|s| s.single())
        .is_none_or(|p| p.broadcast().is_none())
}

/// Whether `protocol` couples its layers continuously (the auxiliary layer under
/// `[trigger] kind = "continuous"`): its `events` are 0 because the layers exchange their
/// states at every solver step, not because they do not communicate; a reader's table
/// writes [`CONTINUOUS`] for them.
pub fn continuous_events(sc: &Scenario, protocol: &str) -> bool {
    protocol == "auxiliary"
        && matches!(
            sc.trigger_params,
            crate::scenario::TriggerParams::Continuous
        )
}

/// One protocol's run, in the figures of a comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    /// The protocol.
    pub protocol: String,
    /// `max_i |x_i - x0|` at the end of the run.
    pub final_error: f64,
    /// Its mean over the records of the last tenth of the horizon.
    pub mean_error_last_tenth: Option<f64>,
    /// The first record time from which the tracking error stays within the band to the
    /// end (`None`: it ends outside).
    pub settle_time: Option<f64>,
    /// Event-triggered transmissions.
    pub events: u64,
    /// Values sent on the physical links (see the module documentation).
    pub link_messages: u64,
    /// Whether [`Outcome::link_messages`] counts solver steps times directed links, for a
    /// protocol that uses its links at every step ([`continuous_links`]), rather than
    /// values sent.
    pub links_every_step: bool,
    /// Whether the layers are coupled at every solver step ([`continuous_events`]), so
    /// that [`Outcome::events`] (0) counts nothing: `compare.csv` leaves that cell empty.
    pub coupled_every_step: bool,
    /// Fraction of the horizon during which some follower used an attacked value
    /// (`None` for the auxiliary layer, which trims nothing).
    pub trusted_compromised_fraction: Option<f64>,
    /// Why the run ended.
    pub termination: Termination,
    /// Every follower's final state `x_i`, 0-based (compromised ones included).
    #[serde(skip)]
    pub final_x: Vec<f64>,
    /// Record times.
    #[serde(skip)]
    pub t: Vec<f64>,
    /// The tracking error at each record time.
    #[serde(skip)]
    pub error: Vec<f64>,
}

/// The time from which `error` stays within `band` to the end.
pub fn settle_time(t: &[f64], error: &[f64], band: f64) -> Option<f64> {
    match error.iter().rposition(|e| e.is_nan() || *e > band) {
        None => t.first().copied(),
        Some(k) if k + 1 < t.len() => Some(t[k + 1]),
        Some(_) => None,
    }
}

/// Runs `sc` under the protocol `kind` (its other sections unchanged; the validated
/// scenario is used as it is: the protocol's kind changes nothing else in it).
pub fn run_protocol(sc: &Scenario, kind: &str, band: f64) -> Result<Outcome> {
    let spec = sc.protocol.with_kind(kind)?;
    let single = spec.single();
    if single.is_some() && !sc.file.hardware.is_default() {
        return Err(crate::Error::invalid(
            "hardware",
            "(given)",
            format!("no [hardware] effects with protocol {kind:?}: they are modelled for the auxiliary layer only"),
        ));
    }
    if single.is_none() && !sc.file.implied.is_empty() {
        let missing: Vec<String> = sc.file.implied.iter().map(|s| format!("[{s}]")).collect();
        return Err(crate::Error::invalid(
            sc.file.implied[0].as_str(),
            "(missing)",
            format!(
                "the section{} {} for protocol \"auxiliary\" (the file gives a single-layer protocol.kind, which does not need {}); add {} or leave \"auxiliary\" out of the protocols compared",
                if missing.len() > 1 { "s" } else { "" },
                missing.join(" and "),
                if missing.len() > 1 { "them" } else { "it" },
                if missing.len() > 1 { "them" } else { "it" },
            ),
        ));
    }
    let n = sc.agents();
    let x0 = sc.leader;
    Ok(match single {
        None => {
            let run = crate::simulate(sc);
            let compromised = sc.attack.compromised();
            // Every agent's error, whichever `[output] agents` records, as the
            // single-layer protocols' rows.
            let error = crate::metrics::tracking_error(sc, &run);
            let t = run.trajectory.t.clone();
            let directed: u64 = 2 * sc.graph.edges().len() as u64;
            Outcome {
                protocol: kind.to_string(),
                final_error: run.y_final[..n]
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| !compromised.contains(i))
                    .map(|(_, x)| (x - x0).abs())
                    .fold(0.0, f64::max),
                mean_error_last_tenth: mean_last_tenth(&t, &error, sc.t_end),
                settle_time: settle_time(&t, &error, band),
                events: run.senders.count.iter().flatten().sum(),
                link_messages: run.stats.steps as u64 * directed,
                links_every_step: continuous_links(sc, kind),
                coupled_every_step: continuous_events(sc, kind),
                trusted_compromised_fraction: None,
                termination: run.termination,
                final_x: run.y_final[..n].to_vec(),
                t,
                error,
            }
        }
        Some(p) => {
            let run = simulate_single(sc, p.as_ref());
            Outcome {
                protocol: kind.to_string(),
                final_error: run.final_error(x0, n),
                mean_error_last_tenth: mean_last_tenth(&run.t, &run.tracking, sc.t_end),
                settle_time: settle_time(&run.t, &run.tracking, band),
                events: run.broadcasts(),
                link_messages: run.stats.link_messages,
                links_every_step: continuous_links(sc, kind),
                coupled_every_step: continuous_events(sc, kind),
                trusted_compromised_fraction: Some(run.stats.trusted_compromised_s / sc.t_end),
                termination: run.termination,
                final_x: run.y_final[..n].to_vec(),
                t: run.t,
                error: run.tracking,
            }
        }
    })
}

/// Runs `sc` under each protocol of `kinds`, in parallel (one thread each), in order.
pub fn compare(sc: &Scenario, kinds: &[String], band: f64) -> Result<Vec<Outcome>> {
    for k in kinds {
        sc.protocol.with_kind(k)?;
    }
    std::thread::scope(|s| {
        let handles: Vec<_> = kinds
            .iter()
            .map(|k| s.spawn(move || run_protocol(sc, k, band)))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a protocol's run panicked"))
            .collect()
    })
}

/// The protocols `compare` runs when none are named.
pub fn default_kinds() -> Vec<String> {
    BUILT_IN.iter().map(|s| s.to_string()).collect()
}

/// `compare.csv`'s rows (and `compare.md`'s table): header, then one row per protocol.
/// Each number is written with every digit, in the shortest form that reads back as the
/// same `f64` (`0.18589081234567`, `1e-7`); a table for a reader rounds them.
/// [`LINK_COUNTS`] says what each row's `link_messages` counts ([`STEPS_TIMES_LINKS`]
/// or [`VALUES_SENT`]); a table for a reader writes [`CONTINUOUS`] instead.
pub fn table(outcomes: &[Outcome]) -> Vec<Vec<String>> {
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:?}"));
    let mut rows = vec![[
        "protocol",
        "final_error",
        "mean_error_last_tenth",
        "settle_time",
        "events",
        "link_messages",
        LINK_COUNTS,
        "trusted_compromised_fraction",
        "termination",
    ]
    .map(String::from)
    .to_vec()];
    for o in outcomes {
        rows.push(vec![
            o.protocol.clone(),
            format!("{:?}", o.final_error),
            opt(o.mean_error_last_tenth),
            opt(o.settle_time),
            // No count where the layers are coupled at every step (a program reads NaN,
            // not "sent nothing").
            if o.coupled_every_step {
                String::new()
            } else {
                o.events.to_string()
            },
            o.link_messages.to_string(),
            if o.links_every_step {
                STEPS_TIMES_LINKS
            } else {
                VALUES_SENT
            }
            .to_string(),
            o.trusted_compromised_fraction
                .map_or(String::new(), |v| format!("{v:?}")),
            match &o.termination {
                Termination::Completed => "completed".into(),
                t => t.describe(),
            },
        ]);
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settle_time_is_where_the_error_enters_the_band_for_good() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(
            settle_time(&t, &[1.0, 0.01, 0.5, 0.01, 0.0], 0.05),
            Some(3.0)
        );
        assert_eq!(settle_time(&t, &[0.0; 5], 0.05), Some(0.0));
        assert_eq!(settle_time(&t, &[0.0, 0.0, 0.0, 0.0, 1.0], 0.05), None);
        assert_eq!(
            settle_time(&t, &[0.0, f64::NAN, 0.0, 0.0, 0.0], 0.05),
            Some(2.0)
        );
    }

    #[test]
    fn the_csv_rows_keep_every_digit_of_each_number() {
        let o = Outcome {
            protocol: "wmsr".into(),
            final_error: 0.18589081234567891,
            mean_error_last_tenth: Some(1.25e-7),
            settle_time: None,
            events: 3,
            link_messages: 40,
            links_every_step: false,
            coupled_every_step: false,
            trusted_compromised_fraction: Some(0.5),
            termination: Termination::Completed,
            final_x: vec![],
            t: vec![],
            error: vec![],
        };
        let rows = table(std::slice::from_ref(&o));
        let r = &rows[1];
        assert_eq!(r[1].parse::<f64>().unwrap(), o.final_error, "{r:?}");
        assert_eq!(r[2].parse::<f64>().unwrap(), 1.25e-7, "{r:?}");
        assert_eq!(r[3], "", "{r:?}");
        assert_eq!(&r[4..7], ["3", "40", VALUES_SENT], "{r:?}");
    }
}
