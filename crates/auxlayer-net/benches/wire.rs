//! Loopback figures for BENCHMARKS.md: one-way latency publish-to-apply with
//! authentication beside a bare zenoh put/recv, throughput of authenticated messages
//! between two sessions, and `auxlayer net` on the paper scenario at time_scale = 10.
//! `cargo bench -p auxlayer-net --bench wire`

use auxlayer_core::{Layer, Sample, Source};
use auxlayer_net::auth::{Endpoint, MasterKey, Receiver};
use auxlayer_net::config::load_text;
use auxlayer_net::net::{free_port, run_net, NetOptions};
use auxlayer_net::node::{LayerNode, NodeSettings};
use auxlayer_net::runtime::zenoh_config;
use auxlayer_net::stats::Latency;
use auxlayer_net::wire::{now_ns, Envelope};
use std::path::Path;
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

const PAPER: &str = include_str!("../../../scenarios/paper-simulation.toml");

fn sessions() -> (zenoh::Session, zenoh::Session, zenoh::Session) {
    let ep = format!("tcp/127.0.0.1:{}", free_port().unwrap());
    let router = zenoh::open(zenoh_config("router", std::slice::from_ref(&ep), &[]).unwrap())
        .wait()
        .unwrap();
    let c = || {
        zenoh::open(zenoh_config("client", &[], std::slice::from_ref(&ep)).unwrap())
            .wait()
            .unwrap()
    };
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

fn main() {
    let (_router, a, b) = sessions();
    let n = 5000;
    let gap = Duration::from_micros(200);

    // Bare zenoh: put raw bytes, the receiving thread takes them off a channel.
    let (tx, rx) = mpsc::channel::<(u64, Vec<u8>)>();
    let _sub = b
        .declare_subscriber("bench/bare")
        .callback(move |s| {
            let _ = tx.send((now_ns(), s.payload().to_bytes().into_owned()));
        })
        .wait()
        .unwrap();
    let p = publisher(&a, "bench/bare");
    let bare_rx = rx;
    let mut bare = Vec::with_capacity(n);

    // Authenticated event messages, published, received, verified (tag, staleness,
    // replay window) and applied to a layer node (its held sample and the law's inputs).
    let sc = Arc::new(load_text(PAPER, Path::new("p"), "p", &[]).unwrap().scenario);
    let mut node = LayerNode::new(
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
    let mut recv = Receiver::new(Some(key.clone()), 0.5);
    let (tx, rx) = mpsc::channel::<Vec<u8>>();
    let _sub2 = b
        .declare_subscriber("bench/auth")
        .callback(move |s| {
            let _ = tx.send(s.payload().to_bytes().into_owned());
        })
        .wait()
        .unwrap();
    let p2 = publisher(&a, "bench/auth");
    let mut auth = Vec::with_capacity(n);
    // Interleaved, so that both see the same machine.
    for k in 0..n as u64 {
        let sent = now_ns();
        p.put(sent.to_le_bytes().to_vec()).wait().unwrap();
        let _ = bare_rx.recv_timeout(Duration::from_secs(5)).unwrap();
        bare.push(now_ns().saturating_sub(sent) as f64 * 1e-3);
        std::thread::sleep(gap);
        let s = Sample {
            from: Source::Layer,
            layer: Layer::Auxiliary,
            seq: k + 1,
            t: 0.0,
            values: vec![0.1 * k as f64; 5],
        };
        let env = Envelope::sample(&s, now_ns());
        p2.put(key.seal(&env)).wait().unwrap();
        let bytes = rx.recv_timeout(Duration::from_secs(5)).unwrap();
        let got = recv.accept(&bytes, 0.0).unwrap();
        node.deliver(&got.to_sample()).unwrap();
        auth.push(now_ns().saturating_sub(got.sent_ns) as f64 * 1e-3);
        std::thread::sleep(gap);
    }
    let (lb, la) = (Latency::of(&mut bare), Latency::of(&mut auth));
    println!(
        "one-way latency, bare zenoh put/recv: p50 {:.1} us, p99 {:.1} us, max {:.0} us ({n} messages)",
        lb.p50, lb.p99, lb.max
    );
    println!(
        "one-way latency, authenticated, publish to apply: p50 {:.1} us, p99 {:.1} us, max {:.0} us",
        la.p50, la.p99, la.max
    );

    // Throughput: authenticated messages as fast as the sender can seal and put them;
    // the receiver verifies each one in the subscriber's callback.
    let total = 200_000u64;
    let (done_tx, done_rx) = mpsc::channel::<Instant>();
    let key_rx = key.clone();
    let recv2 = std::sync::Mutex::new(Receiver::new(Some(key_rx), 1e9));
    let count = std::sync::atomic::AtomicU64::new(0);
    let _sub3 = b
        .declare_subscriber("bench/throughput")
        .callback(move |s| {
            let ok = recv2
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
    let p3 = a
        .declare_publisher("bench/throughput")
        .congestion_control(CongestionControl::Block)
        .wait()
        .unwrap();
    while !p3.matching_status().wait().unwrap().matching() {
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
        p3.put(key.seal(&Envelope::sample(&s, 0))).wait().unwrap();
    }
    match done_rx.recv_timeout(Duration::from_secs(60)) {
        Ok(end) => {
            let secs = end.duration_since(t0).as_secs_f64();
            println!(
                "throughput, authenticated 5-value messages (99 bytes) between two sessions: {:.0} messages/s ({total} in {secs:.2} s)",
                total as f64 / secs
            );
        }
        Err(_) => println!("throughput: not every message arrived within 60 s"),
    }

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
