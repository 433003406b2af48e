//! A flood of made-up status messages through the router of `auxlayer net`
//! (`hub_config`): the router drops what one connection sends on the status keys beyond
//! `STATUS_INGRESS_HZ`, on arrival, and forwards the rest; the same connection's other
//! messages all arrive. The test process is the router, an outsider (a client that
//! puts) and a subscriber (a client, as `watch` is). The bound on what may arrive is
//! computed from the time the router had (from the first put to the arrival of the
//! last message after the flood), so it holds however slow the machine is.

use auxlayer_net::net::free_port;
use auxlayer_net::runtime::{hub_config, zenoh_config, STATUS_INGRESS_HZ};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use zenoh::qos::CongestionControl;
use zenoh::Wait;

fn client(ep: &str) -> zenoh::Session {
    zenoh::open(zenoh_config("client", &[], &[ep.to_string()]).unwrap())
        .wait()
        .unwrap()
}

/// A subscriber on `key` and how many messages it has received.
fn counted(
    session: &zenoh::Session,
    key: &'static str,
) -> (Arc<AtomicUsize>, zenoh::pubsub::Subscriber<()>) {
    let count = Arc::new(AtomicUsize::new(0));
    let c = count.clone();
    let sub = session
        .declare_subscriber(key)
        .callback(move |_| {
            c.fetch_add(1, Ordering::SeqCst);
        })
        .wait()
        .unwrap();
    (count, sub)
}

/// Waits (at most 30 s) until `count` reaches `n`; whether it did.
fn wait_for(count: &AtomicUsize, n: usize) -> bool {
    let t0 = Instant::now();
    while count.load(Ordering::SeqCst) < n {
        if t0.elapsed() > Duration::from_secs(30) {
            return false;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    true
}

#[test]
fn the_router_cuts_a_status_flood_and_passes_the_rest() {
    const FLOOD: usize = 4000;
    const SAMPLES: usize = 200;
    let ep = format!("tcp/127.0.0.1:{}", free_port().unwrap());
    let _router = zenoh::open(hub_config(&ep).unwrap()).wait().unwrap();
    let watcher = client(&ep);
    let (status, _s1) = counted(&watcher, "auxlayer/run/status/**");
    let (samples, _s2) = counted(&watcher, "auxlayer/run/samples/**");
    let outsider = client(&ep);
    // The subscriptions have reached the router once a sample gets through.
    let t0 = Instant::now();
    while samples.load(Ordering::SeqCst) == 0 {
        assert!(t0.elapsed() < Duration::from_secs(30), "no sample arrives");
        outsider
            .put("auxlayer/run/samples/ready", b"r".to_vec())
            .wait()
            .unwrap();
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(50));
    let ready = samples.load(Ordering::SeqCst);

    let flood_start = Instant::now();
    for i in 0..FLOOD {
        outsider
            .put(format!("auxlayer/run/status/fake{i}"), b"{}".to_vec())
            .congestion_control(CongestionControl::Block)
            .wait()
            .unwrap();
    }
    for i in 0..SAMPLES {
        outsider
            .put(format!("auxlayer/run/samples/s{i}"), b"s".to_vec())
            .congestion_control(CongestionControl::Block)
            .wait()
            .unwrap();
    }
    // The samples were put after the flood on the same connection: once they are all
    // in, the router has handled every status message of the flood.
    assert!(
        wait_for(&samples, ready + SAMPLES),
        "only {} of {SAMPLES} samples after the flood arrived",
        samples.load(Ordering::SeqCst) - ready
    );
    let span_s = flood_start.elapsed().as_secs_f64();
    let got = status.load(Ordering::SeqCst);
    let bound = 2 + (STATUS_INGRESS_HZ * span_s).ceil() as usize;
    assert!(
        got <= bound,
        "{got} of {FLOOD} made-up status messages were forwarded in {span_s:.3} s; at most {bound} may be ({STATUS_INGRESS_HZ} a second)"
    );
    assert!(got >= 1, "the first status message of a connection passes");
}
