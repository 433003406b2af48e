//! A layer node's acceptance through its [`Port`], in memory, without zenoh: every kind
//! of message an outsider or the network can hand the physical node on the auxiliary
//! layer's layer-wide key, and what it counts.
use super::*;
use crate::wire::TAG_LEN;
use std::path::Path;

const PAPER: &str = include_str!("../../../scenarios/paper-simulation.toml");

fn world() -> (Arc<Scenario>, NetworkConfig, MasterKey) {
    let ns = crate::config::load_text(PAPER, Path::new("paper.toml"), "paper", &[]).unwrap();
    assert!(ns.network.authenticate, "the default authenticates");
    (
        Arc::new(ns.scenario),
        ns.network,
        MasterKey::generate().unwrap(),
    )
}

fn port(w: &(Arc<Scenario>, NetworkConfig, MasterKey), layer: Layer) -> LayerPort {
    LayerPort::new(w.0.clone(), layer, &w.1, Some(&w.2), "paper").unwrap()
}

/// Hands `bytes` to `p` as arriving at run time `t` on the auxiliary samples' key.
fn give(p: &mut LayerPort, t: f64, bytes: &[u8]) {
    let mut out = Vec::new();
    p.handle(
        Arrival {
            src: Src::Event,
            key: "auxlayer/paper/auxiliary/all",
            bytes,
            t,
            limit: t,
            now_ns: 5_000,
        },
        &mut out,
    );
    assert!(out.is_empty(), "a layer node answers nothing at once");
}

/// The auxiliary node's sample `seq` at time `t`, sealed with its link key.
fn sealed(w: &(Arc<Scenario>, NetworkConfig, MasterKey), seq: u64, t: f64, v: f64) -> Vec<u8> {
    let s = Sample {
        from: Source::Layer,
        layer: Layer::Auxiliary,
        seq,
        t,
        values: vec![v; w.0.agents()],
    };
    w.2.link_key(
        "paper",
        Endpoint::new(Layer::Auxiliary, 0),
        Endpoint::new(Layer::Physical, 0),
    )
    .seal(&Envelope::sample(&s, 1_000))
}

#[test]
fn the_initial_samples_are_sealed_and_applied_with_their_latency() {
    let w = world();
    let (mut phys, mut aux) = (port(&w, Layer::Physical), port(&w, Layer::Auxiliary));
    let (mut out, mut lines) = (Vec::new(), Lines::default());
    aux.begin(1_000, &mut out, &mut lines);
    assert_eq!(out.len(), 1, "one layer-wide sender");
    assert_eq!(out[0].to, To::Pub(0));
    assert_eq!(lines.events.len(), 1);
    give(&mut phys, 0.0, &out[0].bytes);
    let (stats, _) = phys.finish(true);
    assert_eq!(stats.delivered, 1);
    assert_eq!(stats.latency_us, vec![4.0]);
    assert_eq!(stats.rejected.total(), 0);
}

#[test]
fn forged_modified_replayed_stale_malformed_and_out_of_order_are_counted() {
    let w = world();
    let mut p = port(&w, Layer::Physical);
    let two = sealed(&w, 2, 0.010, 1.0);
    give(&mut p, 0.011, &two);
    // Replayed: the same bytes again.
    give(&mut p, 0.012, &two);
    // Modified: one value byte changed, the tag kept.
    let mut m = sealed(&w, 3, 0.012, 1.0);
    let at = m.len() - TAG_LEN - 8;
    m[at] ^= 1;
    give(&mut p, 0.013, &m);
    // Forged: a made-up tag.
    let mut env = Envelope::decode(&two).unwrap();
    env.seq = 4;
    env.tag = [7; TAG_LEN];
    give(&mut p, 0.014, &env.encode());
    // Stale: genuinely sealed, but sent long before the receiver's clock.
    give(&mut p, 5.0, &sealed(&w, 5, 0.015, 1.0));
    // Malformed: not a message at all.
    give(&mut p, 5.0, &[1, 2, 3]);
    // Out of order: genuine, within the replay window, older than one applied.
    give(&mut p, 5.0, &sealed(&w, 7, 4.999, 1.0));
    give(&mut p, 5.0, &sealed(&w, 6, 4.998, 1.0));
    let (s, _) = p.finish(true);
    let r = &s.rejected;
    assert_eq!(s.delivered, 2, "seq 2 and 7");
    assert_eq!(
        (r.replayed, r.forged, r.stale, r.malformed),
        (1, 2, 1, 1),
        "{r:?}"
    );
    assert_eq!(s.out_of_order, 1);
}

#[test]
fn a_sample_of_the_wrong_shape_is_not_applied() {
    let w = world();
    let mut p = port(&w, Layer::Physical);
    let s = Sample {
        from: Source::Layer,
        layer: Layer::Auxiliary,
        seq: 1,
        t: 0.0,
        values: vec![1.0; w.0.agents() + 1],
    };
    let key = w.2.link_key(
        "paper",
        Endpoint::new(Layer::Auxiliary, 0),
        Endpoint::new(Layer::Physical, 0),
    );
    give(&mut p, 0.0, &key.seal(&Envelope::sample(&s, 0)));
    let (stats, _) = p.finish(true);
    assert_eq!((stats.delivered, stats.rejected.malformed), (0, 1));
}
