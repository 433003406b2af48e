//! Tests of an agent node's acceptance without zenoh (`AgentPort`).

mod support {
    use super::super::*;
    use std::path::Path;

    pub const RING4: &str = r#"
name = "ring4"
t_end = 1.0
[physical]
graph = { kind = "ring", agents = 4 }
pinned = [1]
leader = 1.0
initial = [0.1, 0.2, 0.3, 0.4]
[auxiliary]
beta = 1.0
design = "mirror"
initial = 0.0
[attack]
kind = "none"
[trigger]
kind = "distributed"
c1 = 0.02
c2 = 0.02
c3 = 0.1
sigma1 = 1.0
sigma2 = 1.0
omega = 0.1
mu = 0.1
norm = "spectral"
split = "per-agent"
"#;

    pub struct World {
        pub sc: Arc<Scenario>,
        pub law: Arc<ConsensusLaw>,
        pub topo: Topology,
        pub net: NetworkConfig,
        pub master: MasterKey,
    }

    pub fn world() -> World {
        let ns = crate::config::load_text(RING4, Path::new("ring4.toml"), "ring4", &[]).unwrap();
        assert!(ns.network.authenticate, "the default authenticates");
        let sc = Arc::new(ns.scenario);
        let law = Arc::new(sc.law());
        World {
            topo: Topology::of(&law),
            sc,
            law,
            net: ns.network,
            master: MasterKey::from_bytes([7; 32]),
        }
    }

    pub fn port(w: &World, layer: Layer, i: usize) -> AgentPort {
        AgentPort::new(
            w.sc.clone(),
            w.law.clone(),
            &w.topo,
            layer,
            i,
            &w.net,
            Some(&w.master),
            "ring4",
        )
        .unwrap()
    }
}

mod acceptance {
    //! The acceptance of an agent node, in memory, without zenoh: every kind of message
    //! an outsider or the network can hand it, and what it counts.
    use super::super::*;
    use super::support::*;
    use crate::wire::TAG_LEN;

    /// Physical agent 1 and its first auxiliary partner, with the index of that partner
    /// in agent 1's subscriptions.
    fn pair(w: &World) -> (AgentPort, AgentPort, usize) {
        let p = port(w, Layer::Physical, 0);
        let j = p.node.partners[0];
        (p, port(w, Layer::Auxiliary, j), 0)
    }

    fn seal(w: &World, from: Layer, j: usize, env: &Envelope) -> Vec<u8> {
        event_key(&w.net, Some(&w.master), "ring4", from, j)
            .unwrap()
            .seal(env)
    }

    #[test]
    fn a_genuine_sample_is_applied_and_its_latency_counted() {
        let w = world();
        let (mut p, mut a, k) = pair(&w);
        let (_, o) = a.initial(1_000);
        assert_eq!(o.to, Out::Event);
        p.accept(0.0, 0.0, 3_000, In::Event(k), &o.bytes);
        assert_eq!(p.stats.delivered, 1);
        assert_eq!(p.stats.latency_us, vec![2.0]);
        assert_eq!(p.stats.rejected.total(), 0);
    }

    #[test]
    fn forged_modified_replayed_stale_and_malformed_are_rejected_and_counted() {
        let w = world();
        let (mut p, mut a, k) = pair(&w);
        let j = p.node.partners[0];
        let (_, o) = a.initial(0);
        p.accept(0.0, 0.0, 0, In::Event(k), &o.bytes);
        // Replayed: the same bytes again.
        p.accept(0.0, 0.0, 0, In::Event(k), &o.bytes);
        assert_eq!(p.stats.rejected.replayed, 1);
        // Modified: one value byte changed, the tag kept.
        let mut m = o.bytes.clone();
        let at = m.len() - TAG_LEN - 8;
        m[at] ^= 1;
        p.accept(0.0, 0.0, 0, In::Event(k), &m);
        // Forged: a new message with a made-up tag.
        let mut env = Envelope::decode(&o.bytes).unwrap();
        env.seq = 5;
        env.tag = [9; TAG_LEN];
        p.accept(0.0, 0.0, 0, In::Event(k), &env.encode());
        assert_eq!(p.stats.rejected.forged, 2);
        // Stale: genuinely sealed, but sent long before the receiver's clock.
        let mut old = Envelope::decode(&o.bytes).unwrap();
        old.seq = 6;
        old.t = -10.0;
        p.accept(
            0.5,
            0.5,
            0,
            In::Event(k),
            &seal(&w, Layer::Auxiliary, j, &old),
        );
        assert_eq!(p.stats.rejected.stale, 1);
        // Malformed: not a message at all; and a sealed message of the wrong kind.
        p.accept(0.5, 0.5, 0, In::Event(k), &[1, 2, 3]);
        let mut wrong = Envelope::decode(&o.bytes).unwrap();
        wrong.seq = 7;
        wrong.t = 0.5;
        wrong.kind = Kind::Link;
        p.accept(
            0.5,
            0.5,
            0,
            In::Event(k),
            &seal(&w, Layer::Auxiliary, j, &wrong),
        );
        assert_eq!(p.stats.rejected.malformed, 2);
        // None of them moved what the agent holds, and the genuine one was applied once.
        assert_eq!(p.stats.delivered, 1);
        assert_eq!(p.node.held(j), 0.0);
    }

    #[test]
    fn an_older_sample_after_a_newer_one_is_ignored_as_out_of_order() {
        let w = world();
        let (mut p, _a, k) = pair(&w);
        let j = p.node.partners[0];
        let sample = |seq: u64, v: f64| {
            seal(
                &w,
                Layer::Auxiliary,
                j,
                &Envelope::sample(
                    &Sample {
                        from: Source::Agent(AgentId::from_index(j)),
                        layer: Layer::Auxiliary,
                        seq,
                        t: 0.1 * seq as f64,
                        values: vec![v],
                    },
                    0,
                ),
            )
        };
        p.accept(0.3, 0.3, 0, In::Event(k), &sample(3, 0.75));
        p.accept(0.3, 0.3, 0, In::Event(k), &sample(2, 0.5));
        assert_eq!((p.stats.delivered, p.stats.out_of_order), (1, 1));
        assert_eq!(p.node.held(j), 0.75);
    }

    #[test]
    fn a_message_is_applied_at_its_arrival_within_the_tick() {
        let w = world();
        let (mut p, mut a, k) = pair(&w);
        let (_, o) = a.initial(0);
        // Arrived "after" the tick due next: applied at that tick, not later.
        p.accept(0.7, 0.25, 0, In::Event(k), &o.bytes);
        assert_eq!(p.node.t, 0.25);
        // Arrived before the node's own time: applied now, not in the past.
        let (_, o2) = port(&w, Layer::Auxiliary, p.node.partners[0]).initial(0);
        p.accept(0.1, 0.5, 0, In::Event(k), &o2.bytes);
        assert_eq!(p.node.t, 0.25);
    }

    #[test]
    fn an_auxiliary_link_checks_its_own_key_and_sender() {
        let w = world();
        let mut z = port(&w, Layer::Auxiliary, 0);
        let from = z.node.neighbours[0];
        let mut src = port(&w, Layer::Auxiliary, from);
        // The neighbour's link messages at its first tick.
        let mut out = Vec::new();
        src.step(0.0, 0, &mut out);
        let to_z = src.heard_by.iter().position(|&h| h == 0).unwrap();
        let msg = out
            .iter()
            .find(|o| o.to == Out::Link(to_z))
            .expect("a link value at tick 0");
        z.accept(0.0, 0.0, 0, In::Link(0), &msg.bytes);
        assert_eq!(z.stats.links_delivered, 1);
        z.accept(0.0, 0.0, 0, In::Link(0), &msg.bytes);
        assert_eq!(z.stats.link_rejected.replayed, 1);
        // The same bytes on another neighbour's subscription: that link's key rejects it.
        if z.node.neighbours.len() > 1 {
            z.accept(0.0, 0.0, 0, In::Link(1), &msg.bytes);
            assert_eq!(z.stats.link_rejected.forged, 1);
        }
    }
}

mod latch {
    //! One made-up link message must not latch a receiver.
    use super::super::*;
    use super::support::*;

    /// Physical agent 1's unauthenticated link from a neighbour: a message numbered
    /// 2^64 - 1 is refused as ahead of every genuine sender and counted; the genuine
    /// messages after it are still applied (taken, it made every later one look older).
    #[test]
    fn a_link_message_numbered_far_ahead_is_refused_and_counted() {
        let w = world();
        let mut p = port(&w, Layer::Physical, 0);
        let j = p.node.neighbours[0];
        let msg = |seq: u64, v: f64, t: f64| {
            let mut env = Envelope::sample(
                &Sample {
                    from: Source::Agent(AgentId::from_index(j)),
                    layer: Layer::Physical,
                    seq,
                    t,
                    values: vec![v],
                },
                0,
            );
            env.kind = Kind::Link;
            env.to = 1;
            env.encode()
        };
        p.accept(0.1, 0.1, 0, In::Link(0), &msg(u64::MAX, 882.9, 0.1));
        assert_eq!(p.stats.link_rejected.ahead, 1);
        p.accept(0.1, 0.1, 0, In::Link(0), &msg(1, 0.25, 0.1));
        assert_eq!(p.stats.links_delivered, 1);
        assert_eq!(p.node.heard(j), 0.25);
        // A value that is not a number is malformed.
        p.accept(0.1, 0.1, 0, In::Link(0), &msg(2, f64::NAN, 0.1));
        assert_eq!(p.stats.link_rejected.malformed, 1);
    }
}
