//! Pinned results of the paper scenario: event counts and smallest inter-event times
//! (6 significant digits) per layer for the dynamic trigger at beta = 1, 2.5, 5, for the
//! static trigger, and the exact event count of the periodic trigger.

mod common;

use auxlayer::metrics::{summarize, LayerEvents};
use auxlayer::simulate;
use common::*;
use serde::Serialize;

#[derive(Serialize)]
struct LayerPin {
    count: usize,
    min_interval: Option<f64>,
}

#[derive(Serialize)]
struct Pin {
    beta: f64,
    t_final: f64,
    termination: String,
    physical: LayerPin,
    auxiliary: LayerPin,
}

fn pin_layer(e: &LayerEvents) -> LayerPin {
    LayerPin {
        count: e.count,
        min_interval: e.min_interval.map(|v| sig(v, 6)),
    }
}

fn pins(trigger: &str, betas: &[&str]) -> Vec<Pin> {
    betas
        .iter()
        .map(|beta| {
            let b = format!("auxiliary.beta={beta}");
            let mut o = vec![b.as_str()];
            if !trigger.is_empty() {
                o.push(trigger);
            }
            let sc = paper(&o);
            let run = simulate(&sc);
            assert!(
                run.termination.completed(),
                "beta = {beta}: {}",
                run.termination.describe()
            );
            let s = summarize(&sc, &run);
            Pin {
                beta: sc.beta,
                t_final: s.t_final,
                termination: s.diagnosis,
                physical: pin_layer(&s.events.physical),
                auxiliary: pin_layer(&s.events.auxiliary),
            }
        })
        .collect()
}

#[test]
fn paper_dynamic_trigger_event_statistics() {
    let p = pins("", &["1.0", "2.5", "5.0"]);
    // MODEL.md §8: more events and smaller minimum inter-event times as beta grows.
    for w in p.windows(2) {
        for (a, b) in [
            (&w[0].physical, &w[1].physical),
            (&w[0].auxiliary, &w[1].auxiliary),
        ] {
            assert!(b.count > a.count, "event count does not grow with beta");
            assert!(
                b.min_interval < a.min_interval,
                "minimum interval does not shrink with beta"
            );
        }
    }
    insta::assert_json_snapshot!("paper_dynamic_adaptive", p);
}

const STATIC: &str =
    "trigger={kind=\"static\", c1=0.04, c2=0.04, c3=0.1, kappa=0.5, eps=1.0, attack_bound=0.0}";

#[test]
fn paper_static_trigger_event_statistics() {
    let p = pins(STATIC, &["1.0", "2.5"]);
    for pin in &p {
        // One condition for both layers: they transmit together.
        assert_eq!(pin.physical.count, pin.auxiliary.count);
        assert_eq!(pin.physical.min_interval, pin.auxiliary.min_interval);
        assert!(pin.physical.count > 0);
    }
    insta::assert_json_snapshot!("paper_static_adaptive", p);
}

fn periodic_summary(t_end: &str) -> auxlayer::metrics::Summary {
    let t = format!("t_end={t_end}");
    let sc = paper(&["trigger={kind=\"periodic\", h=0.05}", &t]);
    let run = simulate(&sc);
    assert!(
        run.termination.completed(),
        "{}",
        run.termination.describe()
    );
    summarize(&sc, &run)
}

const H: f64 = 0.05;

fn assert_periodic_counts(t_end: &str, expected: usize) {
    let s = periodic_summary(t_end);
    for (name, e) in [
        ("physical", &s.events.physical),
        ("auxiliary", &s.events.auxiliary),
    ] {
        assert_eq!(
            e.count, expected,
            "{name}: periodic h = {H} over t_end = {t_end}"
        );
        let (lo, hi) = (e.min_interval.unwrap(), e.max_interval.unwrap());
        assert!(
            (lo - H).abs() < 1e-12 && (hi - H).abs() < 1e-12,
            "{name}: intervals in [{lo:e}, {hi:e}], not h"
        );
    }
}

#[test]
fn periodic_trigger_transmits_floor_t_end_over_h_times() {
    // t_end not a multiple of h: floor(20.02 / 0.05) = 400.
    assert_periodic_counts("20.02", 400);
}

#[test]
fn periodic_trigger_does_not_count_the_event_due_at_t_end() {
    // t_end = 20 is a multiple of h: the 400th transmission would fall on t_end itself,
    // where it changes nothing, so it is not counted: 399.
    assert_periodic_counts("20.0", 399);
}

#[test]
fn periodic_trigger_reports_no_miet_violation() {
    // The MIET bound of the periodic trigger is h itself; intervals equal to h up to
    // rounding must not be reported as a violation.
    let s = periodic_summary("20.02");
    for (name, e) in [
        ("physical", &s.events.physical),
        ("auxiliary", &s.events.auxiliary),
    ] {
        assert_eq!(s.bounds.miet_physical, Some(H));
        assert_eq!(
            e.respects_miet,
            Some(true),
            "{name}: smallest interval {:.17} reported below the period h = {H}",
            e.min_interval.unwrap()
        );
    }
}
