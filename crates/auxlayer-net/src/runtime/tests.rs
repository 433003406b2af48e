//! The fault injection of a link's outbox.
use super::driver::{Pending, MAX_MESSAGE, PENDING_BYTES};
use crate::config::NetworkConfig;
use crate::inbox::*;
use auxlayer_core::AgentId;
use auxlayer_core::{Layer, Sample, Source, Transport};

/// Catches `[network] jitter` dropped on its way to a link's fault injection (every
/// sample then takes exactly `delay`): the outbox of a link without its own entry
/// holds each sample back between `delay` and `delay + jitter`, by amounts that vary
/// over most of that range.
#[test]
fn global_jitter_varies_the_outbox_delay() {
    let (delay, jitter): (f64, f64) = (0.05, 0.2);
    let net: NetworkConfig = toml::from_str(&format!(
        "delay = {delay}\njitter = {jitter}\nseed = 3\nlinks = [{{ from = 1, to = 2, loss = 0.5 }}]"
    ))
    .unwrap();
    let mut out = outbox(&net, "physical", "auxiliary", 1e-3);
    let count = 200u64;
    for seq in 0..count {
        out.send(
            0.0,
            Sample {
                from: Source::Agent(AgentId::new(1)),
                layer: Layer::Physical,
                seq,
                t: 0.0,
                values: vec![0.0],
            },
        );
    }
    // Poll on a grid of 1 ms: the delay of a sample is the first poll that returns it.
    let step: f64 = 1e-3;
    let mut delays = Vec::new();
    let mut got = Vec::new();
    for k in 0..=((delay + jitter) / step).ceil() as usize + 2 {
        let t = k as f64 * step;
        out.receive_due(t, &mut got);
        delays.extend(std::iter::repeat_n(t, got.len()));
        got.clear();
    }
    assert_eq!(delays.len() as u64, count, "every sample delivered");
    let (lo, hi) = delays
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &d| {
            (lo.min(d), hi.max(d))
        });
    assert!(
        lo >= delay - 1e-12,
        "a sample came after {lo} < delay {delay}"
    );
    assert!(
        hi <= delay + jitter + step + 1e-12,
        "a sample came after {hi} > delay + jitter"
    );
    assert!(
        hi - lo > 0.75 * jitter,
        "delays only span [{lo}, {hi}] with jitter {jitter}"
    );
    let distinct = {
        let mut d: Vec<u64> = delays.iter().map(|d| (d / step).round() as u64).collect();
        d.dedup();
        d.len()
    };
    assert!(distinct > 50, "only {distinct} distinct delays");
}

/// What arrives before a layer node starts is queued, but bounded: 800 messages of 1 MB
/// used to be kept (820 MB); now too large, too many or too much is dropped and counted.
#[test]
fn the_queue_before_the_start_is_bounded_and_counts_what_it_drops() {
    let mut slot = Pending::new(10);
    slot.put(0, Src::Event, "k", &vec![0u8; MAX_MESSAGE + 1]);
    assert_eq!((slot.queue.len(), slot.dropped), (0, 1));
    for _ in 0..800 {
        slot.put(0, Src::Event, "k", &[1u8; 100]);
    }
    assert_eq!(slot.queue.len(), 10);
    assert_eq!(slot.dropped, 791);
    let mut big = Pending::new(1_000_000);
    for _ in 0..800 {
        big.put(0, Src::Links, "k", &vec![2u8; MAX_MESSAGE]);
    }
    let kept: usize = big.queue.iter().map(|p| p.3.len()).sum();
    assert!(kept <= PENDING_BYTES, "{kept}");
    assert_eq!(big.queue.len() as u64 + big.dropped, 800);
    assert!(big.dropped > 500);
}

/// Catches zenoh's source locations (files of the cargo registry on the build machine)
/// left in a message: the message keeps its words and loses the paths.
#[test]
fn zenoh_source_locations_are_removed() {
    use crate::error::without_source_paths;
    let zenoh = "Can not create a new TCP listener bound to tcp/1.2.3.4:7447: [1.2.3.4:7447: Cannot assign requested address (os error 99) at /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/zenoh-link-commons-1.10.2/src/tcp.rs:61.] at /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/zenoh-link-tcp-1.10.2/src/unicast.rs:338.";
    assert_eq!(
        without_source_paths(zenoh),
        "Can not create a new TCP listener bound to tcp/1.2.3.4:7447: [1.2.3.4:7447: Cannot assign requested address (os error 99)]"
    );
    let plain = "no answer at the start key: is the physical node running?";
    assert_eq!(without_source_paths(plain), plain);
}

/// The start time a node takes from a query: tagged by the run's start key when the run
/// authenticates, and bounded in time whatever the key (an outsider answering first
/// cannot make a node wait for hours or start a run that is already over).
#[test]
fn a_start_time_is_checked_before_it_is_taken() {
    use super::session::{check_start, StartAuth, MAX_START_AHEAD_S};
    use crate::auth::MasterKey;
    let master = MasterKey::from_bytes([7; 32]);
    let other = MasterKey::from_bytes([8; 32]);
    let now: u64 = 1_000_000_000_000;
    let start = now + 300_000_000;
    let auth = StartAuth {
        master: Some(&master),
        required: true,
        wall_s: 10.0,
    };
    let good = master.start_key("r").seal_bytes(&start.to_le_bytes());
    assert_eq!(check_start(&good, "r", now, &auth).ok(), Some(start));
    // The tag binds the run's name and the key.
    assert!(check_start(&good, "s", now, &auth)
        .unwrap_err()
        .to_string()
        .contains("tag"));
    let forged = other.start_key("r").seal_bytes(&start.to_le_bytes());
    assert!(check_start(&forged, "r", now, &auth)
        .unwrap_err()
        .to_string()
        .contains("tag"));
    let mut flipped = good.clone();
    flipped[0] ^= 1;
    assert!(check_start(&flipped, "r", now, &auth).is_err());
    // An untagged answer is refused when the run authenticates, taken when it does not.
    let bare = start.to_le_bytes();
    assert!(check_start(&bare, "r", now, &auth)
        .unwrap_err()
        .to_string()
        .contains("no tag"));
    let open = StartAuth {
        master: None,
        required: false,
        wall_s: 10.0,
    };
    assert_eq!(check_start(&bare, "r", now, &open).ok(), Some(start));
    assert!(check_start(&[0; 5], "r", now, &open)
        .unwrap_err()
        .to_string()
        .contains("5 bytes"));
    // Bounded in time: not more than MAX_START_AHEAD_S ahead, not after the run's end.
    let far = now + ((MAX_START_AHEAD_S + 1.0) * 1e9) as u64;
    assert!(check_start(&far.to_le_bytes(), "r", now, &open)
        .unwrap_err()
        .to_string()
        .contains("ahead"));
    let near = now + ((MAX_START_AHEAD_S - 1.0) * 1e9) as u64;
    assert!(check_start(&near.to_le_bytes(), "r", now, &open).is_ok());
    let over = now - 12_000_000_000;
    assert!(check_start(&over.to_le_bytes(), "r", now, &open)
        .unwrap_err()
        .to_string()
        .contains("over"));
    let late = now - 5_000_000_000;
    assert!(check_start(&late.to_le_bytes(), "r", now, &open).is_ok());
}

/// Only a session that listens for the run (`auxlayer node ... --listen`, a zenoh
/// router) stays up after its last status; the nodes that connect to it close at once.
#[test]
fn only_a_router_session_lingers() {
    use super::driver::is_router;
    use super::session::zenoh_config;
    let listen = ["tcp/127.0.0.1:0".to_string()];
    assert!(is_router(&zenoh_config("router", &listen, &[]).unwrap()));
    assert!(!is_router(&zenoh_config("client", &[], &listen).unwrap()));
    assert!(!is_router(&zenoh_config("peer", &listen, &[]).unwrap()));
}
