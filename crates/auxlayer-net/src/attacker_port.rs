//! The attackers as [`Port`]s: the attacker of one node per layer ([`AttackerPort`]:
//! it relays the link bundles with the attack added) and of `--split agents`
//! ([`LinkAttackerPort`]: it relays single links); both try their luck on the
//! authenticated auxiliary samples (replayed, modified, forged, in turn).

use crate::config::NetworkConfig;
use crate::error::Result;
use crate::inbox::Src;
use crate::port::{
    Arrival, Flow, Headers, Lines, Port, Publication, Put, Role, Schedule, Subscription, To,
    Urgency,
};
use crate::record::{NodeFinal, Status};
use crate::stats::{NodeStats, Tries};
use crate::tamper::AttackerCore;
use crate::wire::{Envelope, Keys, Kind, TAG_LEN};
use auxlayer::Scenario;
use auxlayer_core::Layer;
use std::sync::Arc;

/// The attacker's wake-ups, wall seconds: it has no controller, it only answers what
/// arrives and publishes its status.
const WAKE_S: f64 = 0.02;

/// How long after the end of the run an attacker stays, wall seconds (the last
/// messages in flight).
const LINGER_S: f64 = 0.2;

fn attacker_schedule(t_end: f64, scale: f64) -> Schedule {
    let tick = WAKE_S * scale;
    Schedule {
        tick,
        ticks: ((t_end + LINGER_S * scale) / tick).ceil() as u64,
        paced: false,
    }
}

/// Which captured auxiliary samples count: well-formed samples of the auxiliary layer,
/// each sender's numbered beyond the last one seen. A flood of garbage, copies or
/// replays (anyone can put on the keys) neither counts nor makes the attacker try more.
#[derive(Debug, Default)]
struct Captures {
    last: std::collections::HashMap<u32, u64>,
    /// Samples counted.
    n: u64,
}

impl Captures {
    /// Counts `env` if it is a fresh auxiliary sample; its number when it is.
    fn take(&mut self, env: &Envelope) -> Option<u64> {
        if env.kind != Kind::Sample || env.layer != Layer::Auxiliary {
            return None;
        }
        match self.last.get(&env.from) {
            Some(&s) if env.seq <= s => return None,
            _ => {}
        }
        self.last.insert(env.from, env.seq);
        self.n += 1;
        Some(self.n)
    }
}

fn attacker_stats() -> NodeStats {
    NodeStats {
        node: "attacker".into(),
        starts: 1,
        ..NodeStats::default()
    }
}

/// Whether `tk` is the attacker's first tick at the horizon, where it puts its status
/// besides the periodic ones: it relays for [`LINGER_S`] more, but a router that is a
/// layer node (nodes started by hand) closes at the horizon, and `auxlayer watch` would
/// keep the attacker's status of up to a quarter of a second before it.
fn at_horizon(tk: f64, t_end: f64, tick: f64) -> bool {
    tk >= t_end - 0.5 * tick && tk < t_end + 0.5 * tick
}

/// An attacker's live status: what it relayed and tampered with.
fn attacker_status(tk: f64, t_end: f64, stats: &NodeStats, done: bool) -> Status {
    Status {
        node: "attacker".into(),
        t: tk.min(t_end),
        t_end,
        sent: stats.links_sent,
        tampered: stats.tampered,
        done,
        ..Status::default()
    }
}

fn attacker_final(t_end: f64, completed: bool) -> NodeFinal {
    NodeFinal {
        t: t_end,
        completed,
        ..NodeFinal::default()
    }
}

/// The attacker of one node per layer: it takes the physical node's link bundles on
/// `link/all/all`, adds the attack and puts them on `relay/all/all`; every tenth
/// auxiliary sample it captures it tries on `auxiliary/all`.
pub struct AttackerPort {
    core: AttackerCore,
    sc: Arc<Scenario>,
    scale: f64,
    captured: Captures,
    rng: auxlayer_core::rng::SplitMix64,
    stats: NodeStats,
}

impl AttackerPort {
    /// The attacker of the scenario's attacked links.
    pub fn new(sc: Arc<Scenario>, net: &NetworkConfig) -> Self {
        AttackerPort {
            core: AttackerCore::new(sc.clone()),
            sc,
            scale: net.time_scale,
            captured: Captures::default(),
            rng: auxlayer_core::rng::SplitMix64::new(net.seed ^ 0xA77AC),
            stats: attacker_stats(),
        }
    }
}

impl Port for AttackerPort {
    type Src = Src;

    fn name(&self) -> &str {
        "attacker"
    }

    fn exclusive(&self) -> bool {
        true
    }

    fn role(&self) -> Role {
        Role::Attacker
    }

    fn subscriptions(&self, keys: &Keys) -> Vec<Subscription<Src>> {
        let samples = if self.sc.trigger.is_per_agent() {
            keys.layer_all(Layer::Auxiliary)
        } else {
            keys.sample(Layer::Auxiliary, 0)
        };
        vec![
            Subscription {
                key: keys.link(0, 0),
                src: Src::Links,
                remote_only: true,
            },
            Subscription {
                key: samples,
                src: Src::Event,
                remote_only: true,
            },
        ]
    }

    fn publications(&self, keys: &Keys) -> Vec<Publication> {
        vec![
            Publication {
                key: keys.relay(0, 0),
                urgency: Urgency::Links,
                must_match: true,
            },
            Publication {
                key: keys.sample(Layer::Auxiliary, 0),
                urgency: Urgency::Events,
                must_match: false,
            },
        ]
    }

    fn schedule(&self) -> Schedule {
        attacker_schedule(self.sc.t_end, self.scale)
    }

    fn max_pending(&self) -> usize {
        4 * self.sc.agents() + 64
    }

    fn headers(&self) -> Option<Headers> {
        None
    }

    fn resume(&mut self, _now: f64, _s: Option<&[f64]>, _e: &[Vec<f64>]) -> Result<u64> {
        Ok(0)
    }

    fn begin(&mut self, _now_ns: u64, _out: &mut Vec<Put>, _lines: &mut Lines) {}

    fn handle(&mut self, m: Arrival<'_, Src>, out: &mut Vec<Put>) {
        let Ok(mut env) = Envelope::decode(m.bytes) else {
            return;
        };
        match m.src {
            Src::Links => {
                // Nothing is relayed while the links deliver nothing (`dos`): the
                // physical node holds the last bundle it got.
                if env.values.len() == self.core.links().len()
                    && self.core.inject(env.t, &mut env.values)
                {
                    self.stats.tampered += 1;
                    let bytes = env.encode();
                    self.stats.bytes += bytes.len() as u64;
                    self.stats.links_sent += 1;
                    out.push(Put {
                        to: To::Pub(0),
                        bytes,
                    });
                }
            }
            Src::Event => {
                // On the authenticated auxiliary link the attacker can only try: every
                // tenth message it replays, modifies, or forges one.
                let Some(captured) = self.captured.take(&env) else {
                    return;
                };
                if captured % 10 == 0 {
                    let bytes = attack_try(
                        captured,
                        m.bytes,
                        &mut env,
                        &mut self.stats.tries,
                        &mut self.rng,
                    );
                    out.push(Put {
                        to: To::Pub(1),
                        bytes,
                    });
                }
            }
        }
    }

    fn tick(&mut self, _k: u64, _tk: f64, _now: u64, _o: &mut Vec<Put>, _l: &mut Lines) -> Flow {
        Flow::Continue
    }

    fn status(&mut self, tk: f64, done: bool, _out: &mut Vec<Put>) -> Status {
        attacker_status(tk, self.sc.t_end, &self.stats, done)
    }

    fn status_due(&self, tk: f64) -> bool {
        at_horizon(tk, self.sc.t_end, self.schedule().tick)
    }

    fn stats_mut(&mut self) -> &mut NodeStats {
        &mut self.stats
    }

    fn checkpoint(&self) -> Option<(NodeStats, NodeFinal)> {
        Some((self.stats.clone(), attacker_final(self.sc.t_end, false)))
    }

    fn finish(self, completed: bool) -> (NodeStats, NodeFinal) {
        (self.stats, attacker_final(self.sc.t_end, completed))
    }
}

/// What a subscription of the per-link attacker carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkSrc {
    /// The values of attacked link `k` (in [`LinkAttackerPort::link_topics`]' order).
    Link(usize),
    /// An auxiliary agent's samples.
    Sample,
}

/// The attacker of `--split agents` without its I/O: on every attacked physical link
/// `j -> i` it takes what `j` sends on `link/<j>/<i>`, adds `d_ij` and hands the result
/// to `relay/<j>/<i>`; on the authenticated auxiliary samples it can only try: every
/// tenth one it captures it replays, modifies or forges, in turn.
pub struct LinkAttackerPort {
    core: AttackerCore,
    sc: Arc<Scenario>,
    scale: f64,
    links: Vec<crate::tamper::Link>,
    captured: Captures,
    rng: auxlayer_core::rng::SplitMix64,
    /// Its counters (`tampered`, `tries`, relayed as `links_sent`, bytes).
    pub stats: NodeStats,
}

impl LinkAttackerPort {
    /// The attacker of the scenario's attacked links; `seed` is `[network] seed`.
    pub fn new(sc: Arc<Scenario>, net: &NetworkConfig) -> Self {
        let seed = net.seed;
        let core = AttackerCore::new(sc.clone());
        LinkAttackerPort {
            sc,
            scale: net.time_scale,
            links: core.links().to_vec(),
            core,
            captured: Captures::default(),
            rng: auxlayer_core::rng::SplitMix64::new(seed ^ 0xA77AC),
            stats: attacker_stats(),
        }
    }

    /// The links it listens on (`link/<j>/<i>`), by link index.
    pub fn link_topics(&self, keys: &Keys) -> Vec<String> {
        self.links
            .iter()
            .map(|l| keys.link(l.from as u32 + 1, l.to as u32 + 1))
            .collect()
    }

    /// Where it relays each link (`relay/<j>/<i>`), by link index.
    pub fn relay_topics(&self, keys: &Keys) -> Vec<String> {
        self.links
            .iter()
            .map(|l| keys.relay(l.from as u32 + 1, l.to as u32 + 1))
            .collect()
    }

    /// A message on attacked link `k`: the tampered message to relay, if it is one.
    pub fn handle_link(&mut self, k: usize, bytes: &[u8]) -> Option<Vec<u8>> {
        let mut env = Envelope::decode(bytes).ok()?;
        let l = *self.links.get(k)?;
        if env.values.len() != 1 {
            return None;
        }
        let v = self.core.inject_link(env.t, l.from, l.to, env.values[0])?;
        env.values[0] = v;
        self.stats.tampered += 1;
        let out = env.encode();
        self.stats.bytes += out.len() as u64;
        self.stats.links_sent += 1;
        Some(out)
    }

    /// An auxiliary sample it captured: its try, to put on the same key, every tenth
    /// fresh one.
    pub fn handle_sample(&mut self, bytes: &[u8]) -> Option<Vec<u8>> {
        let mut env = Envelope::decode(bytes).ok()?;
        let captured = self.captured.take(&env)?;
        if captured % 10 != 0 {
            return None;
        }
        Some(attack_try(
            captured,
            bytes,
            &mut env,
            &mut self.stats.tries,
            &mut self.rng,
        ))
    }
}

impl Port for LinkAttackerPort {
    type Src = LinkSrc;

    fn name(&self) -> &str {
        "attacker"
    }

    fn role(&self) -> Role {
        Role::Attacker
    }

    fn subscriptions(&self, keys: &Keys) -> Vec<Subscription<LinkSrc>> {
        let mut subs: Vec<Subscription<LinkSrc>> = self
            .link_topics(keys)
            .into_iter()
            .enumerate()
            .map(|(k, key)| Subscription {
                key,
                src: LinkSrc::Link(k),
                remote_only: false,
            })
            .collect();
        subs.push(Subscription {
            key: keys.layer_all(Layer::Auxiliary),
            src: LinkSrc::Sample,
            remote_only: true,
        });
        subs
    }

    fn publications(&self, keys: &Keys) -> Vec<Publication> {
        self.relay_topics(keys)
            .into_iter()
            .map(|key| Publication {
                key,
                urgency: Urgency::Links,
                must_match: true,
            })
            .collect()
    }

    fn schedule(&self) -> Schedule {
        attacker_schedule(self.sc.t_end, self.scale)
    }

    fn max_pending(&self) -> usize {
        4 * self.links.len() + 4 * self.sc.agents() + 64
    }

    fn headers(&self) -> Option<Headers> {
        None
    }

    fn resume(&mut self, _now: f64, _s: Option<&[f64]>, _e: &[Vec<f64>]) -> Result<u64> {
        Ok(0)
    }

    fn begin(&mut self, _now_ns: u64, _out: &mut Vec<Put>, _lines: &mut Lines) {}

    fn handle(&mut self, m: Arrival<'_, LinkSrc>, out: &mut Vec<Put>) {
        match m.src {
            LinkSrc::Link(k) => {
                if let Some(bytes) = self.handle_link(k, m.bytes) {
                    out.push(Put {
                        to: To::Pub(k),
                        bytes,
                    });
                }
            }
            LinkSrc::Sample => {
                if let Some(bytes) = self.handle_sample(m.bytes) {
                    out.push(Put {
                        to: To::Key(m.key.to_string()),
                        bytes,
                    });
                }
            }
        }
    }

    fn tick(&mut self, _k: u64, _tk: f64, _now: u64, _o: &mut Vec<Put>, _l: &mut Lines) -> Flow {
        Flow::Continue
    }

    fn status(&mut self, tk: f64, done: bool, _out: &mut Vec<Put>) -> Status {
        attacker_status(tk, self.sc.t_end, &self.stats, done)
    }

    fn status_due(&self, tk: f64) -> bool {
        at_horizon(tk, self.sc.t_end, self.schedule().tick)
    }

    fn stats_mut(&mut self) -> &mut NodeStats {
        &mut self.stats
    }

    fn finish(self, completed: bool) -> (NodeStats, NodeFinal) {
        (self.stats, attacker_final(self.sc.t_end, completed))
    }
}

/// The attacker's try on an authenticated message (the `captured`-th, a multiple of 10):
/// in turn a replay of it as captured, a modification (its first value zeroed in place,
/// the tag kept), or a forgery (the next sequence number, zero values, a random tag).
/// Counts the try in `tries` and returns the bytes to send.
pub fn attack_try(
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
            // The first value zeroed, or set to 1 when it is zero already (an initial
            // sample): a modification that changed nothing would be a replay.
            let at = b.len() - TAG_LEN - 8 * env.values.len();
            let v = if env.values.first() == Some(&0.0) {
                1.0f64
            } else {
                0.0
            };
            b[at..at + 8].copy_from_slice(&v.to_le_bytes());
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

#[cfg(test)]
mod tests {
    use super::*;
    use auxlayer_core::{Sample, Source};

    fn sample(from: u32, seq: u64) -> Vec<u8> {
        let s = Sample {
            from: if from == 0 {
                Source::Layer
            } else {
                Source::Agent(auxlayer_core::AgentId::from_index(from as usize - 1))
            },
            layer: Layer::Auxiliary,
            seq,
            t: 0.0,
            values: vec![1.0],
        };
        Envelope::sample(&s, 0).encode()
    }

    /// A flood of copies and garbage used to inflate the attacker's tries (142 became
    /// 27,059): only fresh auxiliary samples count, each sender's numbers rising.
    #[test]
    fn only_fresh_auxiliary_samples_count_towards_the_tries() {
        let mut c = Captures::default();
        let one = Envelope::decode(&sample(3, 5)).unwrap();
        assert_eq!(c.take(&one), Some(1));
        for _ in 0..1000 {
            assert_eq!(c.take(&one), None, "a copy");
        }
        let older = Envelope::decode(&sample(3, 4)).unwrap();
        assert_eq!(c.take(&older), None, "older than one seen");
        let mut physical = Envelope::decode(&sample(3, 9)).unwrap();
        physical.layer = Layer::Physical;
        assert_eq!(c.take(&physical), None, "not of the auxiliary layer");
        let other = Envelope::decode(&sample(4, 0)).unwrap();
        assert_eq!(c.take(&other), Some(2), "another sender's own numbers");
        // Through the per-link attacker: twenty fresh samples give two tries, whatever
        // else arrives.
        let sc = crate::config::load_text(
            include_str!("../../../scenarios/paper-simulation.toml"),
            std::path::Path::new("p.toml"),
            "p",
            &[],
        )
        .unwrap();
        let mut a = LinkAttackerPort::new(Arc::new(sc.scenario), &sc.network);
        let mut tries = 0;
        for seq in 1..=20 {
            tries += usize::from(a.handle_sample(&sample(1, seq)).is_some());
            for _ in 0..50 {
                tries += usize::from(a.handle_sample(&sample(1, seq)).is_some());
                tries += usize::from(a.handle_sample(&[0xff; 40]).is_some());
            }
        }
        assert_eq!(tries, 2);
        assert_eq!(a.stats.tries.total(), 2);
    }

    /// A `--split agents` run counted 720 replays at its 3 receivers of 239 replay tries
    /// (717): the modify try that zeroed an initial sample's value, already 0, sent the
    /// message unchanged, a replay under a good tag. A modified message differs from the
    /// captured one whatever its value, and its tag no longer verifies.
    #[test]
    fn a_modified_try_always_changes_the_message() {
        let mut rng = auxlayer_core::rng::SplitMix64::new(1);
        for value in [0.0, 1.0, -3.5] {
            let s = Sample {
                from: Source::Agent(auxlayer_core::AgentId::from_index(0)),
                layer: Layer::Auxiliary,
                seq: 0,
                t: 0.0,
                values: vec![value],
            };
            let bytes = Envelope::sample(&s, 0).encode();
            let mut env = Envelope::decode(&bytes).unwrap();
            let mut tries = Tries::default();
            // Captured number 10: the first try, a modification.
            let out = attack_try(10, &bytes, &mut env, &mut tries, &mut rng);
            assert_eq!(tries.modified, 1);
            assert_ne!(out, bytes, "value {value}");
            assert_eq!(out.len(), bytes.len());
        }
    }

    /// Nodes started by hand: the router is the physical node, gone at the horizon, so
    /// `watch` kept the attacker's status of t = 19.76 against its closing line. It puts
    /// one at its first tick at the horizon as well.
    #[test]
    fn the_attacker_puts_its_status_at_the_horizon() {
        let s = attacker_schedule(20.0, 1.0);
        let due: Vec<u64> = (0..=s.ticks)
            .filter(|&k| at_horizon(k as f64 * s.tick, 20.0, s.tick))
            .collect();
        assert_eq!(due.len(), 1, "{due:?}");
        assert!((due[0] as f64 * s.tick - 20.0).abs() < 1e-9);
    }
}
