//! `watch` against an outsider on the router: a made-up status "done" while the run is
//! at t = 4, a name that is not its key's, and a lone fake node whose router goes away.
//! The test process is the router and the outsider (a zenoh session that listens on
//! 127.0.0.1 and publishes status messages); `live::watch_view` runs beside it. Nothing
//! here depends on how fast the machine is: the outsider's messages are sent before or
//! after the watch's decisions are checked, and the only bound is a generous time limit
//! beyond which the watch counts as never ending.

use auxlayer_net::live::{watch_view, Ending, Watched};
use auxlayer_net::net::free_port;
use auxlayer_net::runtime::{zenoh_config, Status};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use zenoh::Wait;

fn status(node: &str, t: f64, done: bool) -> Vec<u8> {
    serde_json::to_vec(&Status {
        node: node.into(),
        t,
        t_end: 20.0,
        events: (t * 10.0) as u64,
        done,
        ..Status::default()
    })
    .unwrap()
}

/// A router on a free port of 127.0.0.1, and its endpoint.
fn router() -> (zenoh::Session, String) {
    let ep = format!("tcp/127.0.0.1:{}", free_port().unwrap());
    let cfg = zenoh_config("router", std::slice::from_ref(&ep), &[]).unwrap();
    (zenoh::open(cfg).wait().unwrap(), ep)
}

/// Runs `watch_view` on `ep` in a thread (at most `limit` seconds) and returns its
/// handle, and how many views it has been shown so far.
fn watcher(ep: String, limit: f64) -> (std::thread::JoinHandle<Watched>, Arc<AtomicUsize>) {
    let shown = Arc::new(AtomicUsize::new(0));
    let n = shown.clone();
    let h = std::thread::spawn(move || {
        watch_view(
            std::slice::from_ref(&ep),
            "run",
            Some(limit),
            &mut |_, _| {
                n.fetch_add(1, Ordering::SeqCst);
            },
            None,
        )
        .unwrap()
    });
    (h, shown)
}

/// Calls `each` every 250 ms until the watch has shown a view (it is then connected
/// and subscribed), at most 60 s.
fn until_shown(shown: &AtomicUsize, mut each: impl FnMut()) {
    let t0 = Instant::now();
    while shown.load(Ordering::SeqCst) == 0 {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the watch never showed a view"
        );
        each();
        std::thread::sleep(Duration::from_millis(250));
    }
}

fn put(s: &zenoh::Session, node_key: &str, payload: Vec<u8>) {
    s.put(format!("auxlayer/run/status/{node_key}"), payload)
        .wait()
        .unwrap();
}

/// The run's nodes at t = 4 publish their status every 250 ms; an outsider publishes
/// both layers "done at t = 20" in between. Before, `watch` exited at once showing
/// `t = 20`. Now the next genuine status contradicts the "done"; the watch goes on, and
/// when the router goes it says so (not a final state).
#[test]
fn a_made_up_done_does_not_end_the_watch() {
    let (r, ep) = router();
    let (h, shown) = watcher(ep, 60.0);
    let mut t = 4.0;
    // Until the watch has subscribed: genuine statuses only.
    until_shown(&shown, || {
        put(&r, "physical", status("physical", t, false));
        put(&r, "auxiliary", status("auxiliary", t, false));
        t += 0.01;
    });
    // The fake "done", then the genuine statuses go on for a while.
    put(&r, "physical", status("physical", 20.0, true));
    put(&r, "auxiliary", status("auxiliary", 20.0, true));
    for _ in 0..12 {
        std::thread::sleep(Duration::from_millis(250));
        put(&r, "physical", status("physical", t, false));
        put(&r, "auxiliary", status("auxiliary", t, false));
        t += 0.01;
    }
    assert!(!h.is_finished(), "the watch ended on the made-up done");
    r.close().wait().unwrap();
    let w = h.join().unwrap();
    assert_eq!(w.ending, Ending::RouterGone);
    assert!(w.view.contradictions >= 1, "{}", w.view.contradictions);
    let lines = w.view.render();
    let physical = lines.iter().find(|l| l.starts_with("physical")).unwrap();
    let shown_t: f64 = physical.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!(shown_t < 5.0, "{physical}");
    assert!(
        lines.iter().any(|l| l.contains("not authenticated")),
        "{lines:?}"
    );
}

/// A lone fake node (a status of a node that is not done), then the router goes: the
/// watch ends with `RouterGone` instead of waiting for the rest of the run (before, it
/// ran until its duration).
#[test]
fn the_watch_ends_when_the_router_is_gone() {
    let (r, ep) = router();
    let (h, shown) = watcher(ep, 120.0);
    until_shown(&shown, || {
        put(&r, "physical", status("physical", 1.0, false))
    });
    r.close().wait().unwrap();
    drop(r);
    let gone = Instant::now();
    let w = h.join().unwrap();
    assert_eq!(w.ending, Ending::RouterGone);
    // A bound, not a timing: the duration asked was 120 s.
    assert!(gone.elapsed() < Duration::from_secs(60));
}

/// A status whose node name is not the last part of its key (`status/physical` saying
/// it is `auxiliary`), or whose name carries escape codes, is ignored and counted.
#[test]
fn a_status_under_another_nodes_key_is_ignored() {
    let (r, ep) = router();
    let (h, shown) = watcher(ep, 60.0);
    // The view is shown once it holds a node: the attacker's.
    until_shown(&shown, || {
        put(&r, "physical", status("auxiliary", 1.0, false));
        put(&r, "x", status("\u{1b}[2Jphysical", 1.0, false));
        put(&r, "attacker", status("attacker", 1.0, false));
    });
    r.close().wait().unwrap();
    let w = h.join().unwrap();
    assert!(w.view.ignored >= 2, "{}", w.view.ignored);
    let lines = w.view.render();
    assert!(lines.iter().all(|l| !l.contains('\u{1b}')), "{lines:?}");
    assert!(
        !lines.iter().any(|l| l.starts_with("auxiliary")),
        "{lines:?}"
    );
    // The attacker alone is no finished run.
    assert_eq!(w.ending, Ending::RouterGone);
}
