//! The attacker node of one node per layer: it relays the link bundles with the
//! attack added and tries its luck on the authenticated samples.

use super::files::*;
use super::inbox::*;
use super::session::*;
use crate::node::AttackerCore;
use crate::stats::{NodeStats, Tries};
use crate::wire::{now_ns, Envelope, TAG_LEN};
use std::sync::mpsc;
use std::time::Duration;
use zenoh::Wait;

pub(super) fn attacker_loop(
    spec: &NodeSpec,
    clock: Clock,
    rx: &mpsc::Receiver<(u64, Src, Vec<u8>)>,
    relay_pub: &zenoh::pubsub::Publisher<'_>,
    aux_pub: &zenoh::pubsub::Publisher<'_>,
    status_pub: &zenoh::pubsub::Publisher<'_>,
    stats: &mut NodeStats,
) -> Result<NodeFinal, String> {
    let sc = spec.scenario.clone();
    let mut core = AttackerCore::new(sc.clone());
    let end_ns = clock.ns_at(sc.t_end) + 200_000_000;
    let mut captured = 0u64;
    let mut last_status = std::time::Instant::now();
    let mut rng = auxlayer_core::rng::SplitMix64::new(spec.net.seed ^ 0xA77AC);
    loop {
        let now = now_ns();
        if now >= end_ns {
            break;
        }
        let msg = match rx.recv_timeout(Duration::from_millis(20)) {
            Ok(m) => Some(m),
            Err(mpsc::RecvTimeoutError::Timeout) => None,
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        };
        if let Some((_, src, bytes)) = msg {
            let Ok(mut env) = Envelope::decode(&bytes) else {
                continue;
            };
            match src {
                Src::Links => {
                    if env.values.len() == core.links().len() {
                        core.inject(env.t, &mut env.values);
                        stats.tampered += 1;
                        let out = env.encode();
                        stats.bytes += out.len() as u64;
                        relay_pub.put(out).wait().map_err(zerr("relaying"))?;
                        stats.links_sent += 1;
                    }
                }
                Src::Event => {
                    // On the authenticated auxiliary link the attacker can only try:
                    // every tenth message it replays, modifies, or forges one.
                    captured += 1;
                    if captured % 10 == 0 {
                        let out =
                            attack_try(captured, &bytes, &mut env, &mut stats.tries, &mut rng);
                        aux_pub.put(out).wait().map_err(zerr("trying"))?;
                    }
                }
            }
        }
        if last_status.elapsed() > Duration::from_millis(250) {
            last_status = std::time::Instant::now();
            publish_status(
                status_pub,
                &Status {
                    node: "attacker".into(),
                    t: clock.t(now_ns()).min(sc.t_end),
                    t_end: sc.t_end,
                    sent: stats.links_sent,
                    tampered: stats.tampered,
                    rejected: 0,
                    ..Status::default()
                },
            );
        }
    }
    Ok(NodeFinal {
        t: sc.t_end,
        completed: true,
        ..NodeFinal::default()
    })
}

/// The attacker's try on an authenticated message (the `captured`-th, a multiple of 10):
/// in turn a replay of it as captured, a modification (its first value zeroed in place,
/// the tag kept), or a forgery (the next sequence number, zero values, a random tag).
/// Counts the try in `tries` and returns the bytes to send.
pub(crate) fn attack_try(
    captured: u64,
    bytes: &[u8],
    env: &mut Envelope,
    tries: &mut Tries,
    rng: &mut auxlayer_core::rng::SplitMix64,
) -> Vec<u8> {
    match (captured / 10) % 3 {
        0 => {
            tries.replayed += 1;
            bytes.to_vec()
        }
        1 => {
            tries.modified += 1;
            let mut b = bytes.to_vec();
            let at = b.len() - TAG_LEN - 8 * env.values.len();
            b[at..at + 8].copy_from_slice(&0.0f64.to_le_bytes());
            b
        }
        _ => {
            tries.forged += 1;
            env.seq += 1;
            env.values.iter_mut().for_each(|v| *v = 0.0);
            for b in env.tag.iter_mut() {
                *b = rng.next_u64() as u8;
            }
            env.encode()
        }
    }
}
