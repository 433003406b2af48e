//! Loopback figures for BENCHMARKS.md, on the sessions of `auxlayer net` (its router and
//! two node sessions, connected directly, on zenoh's low-latency transport): one-way
//! latency publish-to-apply with authentication (the node's own inbox, in the
//! subscriber's callback) beside a bare zenoh put/recv between the same sessions and,
//! for reference, in the former configuration (two clients through the router, the
//! default transport, a receiving thread); throughput of authenticated messages in both;
//! and `auxlayer net` on the paper scenario at time_scale = 10.
//! `cargo bench -p auxlayer-net --bench wire`

use auxlayer_core::{Layer, Sample, Source};
use auxlayer_net::auth::{Endpoint, LinkKey, MasterKey, Receiver};
use auxlayer_net::config::load_text;
use auxlayer_net::inbox::{Inbox, Src};
use auxlayer_net::net::{free_port, run_net, NetOptions};
use auxlayer_net::node::{LayerNode, NodeSettings};
use auxlayer_net::runtime::{hub_config, node_config, wait_peers, zenoh_config, Clock};
use auxlayer_net::stats::Latency;
use auxlayer_net::wire::{now_ns, Envelope};
use std::path::Path;
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

const PAPER: &str = include_str!("../../../scenarios/paper-simulation.toml");

/// The sessions of `auxlayer net`: its router and two nodes (connected to each other
/// directly once the router has told them about each other).
fn sessions() -> (zenoh::Session, zenoh::Session, zenoh::Session) {
    let ep = format!("tcp/127.0.0.1:{}", free_port().unwrap());
    let router = zenoh::open(hub_config(&ep).unwrap()).wait().unwrap();
    let c = || zenoh::open(node_config(&ep).unwrap()).wait().unwrap();
    let (a, b) = (c(), c());
    assert!(wait_peers(&a, 1, Duration::from_secs(5)));
    assert!(wait_peers(&b, 1, Duration::from_secs(5)));
    (router, a, b)
}

/// For reference, the former configuration: two client sessions through the router,
/// zenoh's default transport (QoS on, batching).
fn through_router() -> (zenoh::Session, zenoh::Session, zenoh::Session) {
    let ep = format!("tcp/127.0.0.1:{}", free_port().unwrap());
    let former = |mode: &str, listen: &[String], connect: &[String]| {
        let mut c = zenoh_config(mode, listen, connect).unwrap();
        c.insert_json5("transport/unicast/lowlatency", "false")
            .unwrap();
        c.insert_json5("transport/unicast/qos/enabled", "true")
            .unwrap();
        zenoh::open(c).wait().unwrap()
    };
    let router = former("router", std::slice::from_ref(&ep), &[]);
    let c = || former("client", &[], std::slice::from_ref(&ep));
    (router, c(), c())
}

fn publisher<'a>(s: &'a zenoh::Session, key: &'a str) -> zenoh::pubsub::Publisher<'a> {
    let p = s
        .declare_publisher(key)
        .congestion_control(CongestionControl::Block)
        .priority(Priority::RealTime)
        .express(true)
        .wait()
        .unwrap();
    while !p.matching_status().wait().unwrap().matching() {
        std::thread::sleep(Duration::from_millis(2));
    }
    p
}

/// Messages per second from `a` to `b`: 200,000 authenticated messages put as fast as
/// the sender can seal and put them, verified in the subscriber's callback.
fn throughput(a: &zenoh::Session, b: &zenoh::Session, key: &LinkKey, name: &str) -> f64 {
    let total = 200_000u64;
    let (done_tx, done_rx) = mpsc::channel::<Instant>();
    let recv = Mutex::new(Receiver::new(Some(key.clone()), 1e9));
    let count = std::sync::atomic::AtomicU64::new(0);
    let _sub = b
        .declare_subscriber(name.to_string())
        .callback(move |s| {
            let ok = recv
                .lock()
                .unwrap()
                .accept(&s.payload().to_bytes(), 0.0)
                .is_ok();
            if ok {
                let c = count.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                if c == total {
                    let _ = done_tx.send(Instant::now());
                }
            }
        })
        .wait()
        .unwrap();
    let p = a
        .declare_publisher(name.to_string())
        .congestion_control(CongestionControl::Block)
        .wait()
        .unwrap();
    while !p.matching_status().wait().unwrap().matching() {
        std::thread::sleep(Duration::from_millis(2));
    }
    let t0 = Instant::now();
    for k in 0..total {
        let s = Sample {
            from: Source::Layer,
            layer: Layer::Auxiliary,
            seq: k + 1,
            t: 0.0,
            values: vec![1.0; 5],
        };
        p.put(key.seal(&Envelope::sample(&s, 0))).wait().unwrap();
    }
    let end = done_rx
        .recv_timeout(Duration::from_secs(60))
        .expect("every message within 60 s");
    total as f64 / end.duration_since(t0).as_secs_f64()
}

fn main() {
    let (_router, a, b) = sessions();
    let n = 5000;
    let gap = Duration::from_micros(200);

    // Reference: bare zenoh, two client sessions through the router, the receiving
    // thread takes the payload off a channel (the former path of a node).
    let (_router0, a0, b0) = through_router();
    let (tx, rx0) = mpsc::channel::<u64>();
    let _sub0 = b0
        .declare_subscriber("bench/bare0")
        .callback(move |_| {
            let _ = tx.send(now_ns());
        })
        .wait()
        .unwrap();
    let p0 = publisher(&a0, "bench/bare0");
    let mut bare0 = Vec::with_capacity(n);

    // Bare zenoh between two nodes of `auxlayer net`, timed in the subscriber's callback.
    let (tx, bare_rx) = mpsc::channel::<u64>();
    let _sub = b
        .declare_subscriber("bench/bare")
        .callback(move |s| {
            let now = now_ns();
            let mut x = [0u8; 8];
            x.copy_from_slice(&s.payload().to_bytes()[..8]);
            let _ = tx.send(now.saturating_sub(u64::from_le_bytes(x)));
        })
        .wait()
        .unwrap();
    let p = publisher(&a, "bench/bare");
    let mut bare = Vec::with_capacity(n);

    // Authenticated event messages, sealed and published as a node does, received,
    // verified (tag, staleness, replay window) and applied to a physical layer node (its
    // plant integrated to the arrival, its held sample, the law's inputs) in the
    // subscriber's callback, by the node's own inbox: the latency is the node's own
    // figure, publish to apply.
    let sc = Arc::new(load_text(PAPER, Path::new("p"), "p", &[]).unwrap().scenario);
    let node = LayerNode::new(
        sc.clone(),
        Layer::Physical,
        NodeSettings::of(&sc, &Default::default()),
    )
    .unwrap();
    let master = MasterKey::generate().unwrap();
    let key = master.link_key(
        "bench",
        Endpoint::new(Layer::Auxiliary, 0),
        Endpoint::new(Layer::Physical, 0),
    );
    let clock = Clock {
        start_ns: now_ns(),
        scale: 1.0,
    };
    let inbox = Inbox::new(node, vec![Receiver::new(Some(key.clone()), 0.5)], 0.5);
    let inbox = Arc::new(Mutex::new(inbox));
    let (tx, rx) = mpsc::channel::<()>();
    let ib = inbox.clone();
    let _sub2 = b
        .declare_subscriber("bench/auth")
        .callback(move |s| {
            let arr = now_ns();
            let bytes = s.payload().to_bytes();
            ib.lock()
                .unwrap()
                .handle(clock.t(arr), f64::INFINITY, now_ns(), Src::Event, &bytes);
            let _ = tx.send(());
        })
        .wait()
        .unwrap();
    let p2 = publisher(&a, "bench/auth");
    // Interleaved, so that all see the same machine.
    for k in 0..n as u64 {
        let sent = now_ns();
        p0.put(sent.to_le_bytes().to_vec()).wait().unwrap();
        let _ = rx0.recv_timeout(Duration::from_secs(5)).unwrap();
        bare0.push(now_ns().saturating_sub(sent) as f64 * 1e-3);
        std::thread::sleep(gap);
        p.put(now_ns().to_le_bytes().to_vec()).wait().unwrap();
        bare.push(bare_rx.recv_timeout(Duration::from_secs(5)).unwrap() as f64 * 1e-3);
        std::thread::sleep(gap);
        let s = Sample {
            from: Source::Layer,
            layer: Layer::Auxiliary,
            seq: k + 1,
            t: clock.t(now_ns()),
            values: vec![0.1 * k as f64; 5],
        };
        let env = Envelope::sample(&s, now_ns());
        p2.put(key.seal(&env)).wait().unwrap();
        rx.recv_timeout(Duration::from_secs(5)).unwrap();
        std::thread::sleep(gap);
    }
    let mut auth = {
        let g = inbox.lock().unwrap();
        assert_eq!(g.stats.delivered, n as u64, "every message applied");
        g.stats.latency_us.clone()
    };
    let (l0, lb, la) = (
        Latency::of(&mut bare0),
        Latency::of(&mut bare),
        Latency::of(&mut auth),
    );
    println!(
        "one-way latency, bare zenoh put/recv, two clients through a router, received on a thread (the former configuration): p50 {:.1} us, p99 {:.1} us, max {:.0} us ({n} messages)",
        l0.p50, l0.p99, l0.max
    );
    println!(
        "one-way latency, bare zenoh put/recv between two nodes of `auxlayer net`, in the callback: p50 {:.1} us, p99 {:.1} us, max {:.0} us",
        lb.p50, lb.p99, lb.max
    );
    println!(
        "one-way latency, authenticated, publish to apply: p50 {:.1} us, p99 {:.1} us, max {:.0} us",
        la.p50, la.p99, la.max
    );

    // Throughput: authenticated messages as fast as the sender can seal and put them;
    // the receiver verifies each one in the subscriber's callback.
    let t = throughput(&a, &b, &key, "bench/throughput");
    println!(
        "throughput, authenticated 5-value messages (99 bytes) between two nodes of `auxlayer net`: {t:.0} messages/s"
    );
    let t = throughput(&a0, &b0, &key, "bench/throughput0");
    println!(
        "throughput, the same through the router in the former configuration: {t:.0} messages/s"
    );

    // `auxlayer net` on the paper scenario at time_scale = 10.
    for _ in 0..3 {
        let dir = std::env::temp_dir().join(format!("auxlayer-bench-{}", std::process::id()));
        let ns = load_text(
            PAPER,
            Path::new("p"),
            "paper",
            &["network.time_scale=10".into()],
        )
        .unwrap();
        let o = run_net(
            ns,
            &NetOptions {
                out: dir.clone(),
                ..NetOptions::default()
            },
        )
        .unwrap();
        println!(
            "auxlayer net, paper scenario (20 s) at time_scale = 10: wall {:.2} s, start-up (sessions open, subscribers matched) {:.3} s, event latency p50 {:.0} / {:.0} us",
            o.wall_s,
            o.startup_s,
            o.summary["network"]["physical"]["latency_us"]["p50"].as_f64().unwrap_or(0.0),
            o.summary["network"]["auxiliary"]["latency_us"]["p50"].as_f64().unwrap_or(0.0),
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
