//! Authentication: HMAC-SHA256 tags with one key per directed link, derived from a master
//! key; a per-sender replay window (RFC 6479) and a staleness bound on the sample time.

use crate::error::{NetError, Result};
use crate::wire::{Envelope, TAG_LEN};
use auxlayer_core::Layer;
use hmac::{Hmac, Mac};
use sha2::Sha256;
use std::path::Path;

type HmacSha256 = Hmac<Sha256>;

/// A 32-byte master key (written by `auxlayer keygen` as 64 hex digits).
#[derive(Clone, PartialEq, Eq)]
pub struct MasterKey([u8; 32]);

impl std::fmt::Debug for MasterKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("MasterKey(..)")
    }
}

/// One end of a directed link: a layer and an agent (0: the whole layer).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Endpoint {
    /// The layer.
    pub layer: Layer,
    /// 1-based agent, 0 for the layer.
    pub agent: u32,
}

impl Endpoint {
    /// `layer`/`agent`.
    pub fn new(layer: Layer, agent: u32) -> Self {
        Endpoint { layer, agent }
    }
}

impl MasterKey {
    /// A fresh random key (from the operating system's generator).
    pub fn generate() -> std::io::Result<Self> {
        use std::io::Read;
        let mut k = [0u8; 32];
        std::fs::File::open("/dev/urandom")?.read_exact(&mut k)?;
        Ok(MasterKey(k))
    }

    /// A key from its bytes.
    pub fn from_bytes(k: [u8; 32]) -> Self {
        MasterKey(k)
    }

    /// 64 lower-case hex digits.
    pub fn to_hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Parses 64 hex digits (surrounding white space ignored).
    pub fn from_hex(s: &str) -> Result<Self> {
        let s = s.trim();
        if s.len() != 64 || !s.bytes().all(|c| c.is_ascii_hexdigit()) {
            return Err(NetError::Config(format!(
                "a key is 64 hex digits (as `auxlayer keygen` writes); got {} characters",
                s.len()
            )));
        }
        let mut k = [0u8; 32];
        for (i, b) in k.iter_mut().enumerate() {
            *b = u8::from_str_radix(&s[2 * i..2 * i + 2], 16).expect("checked hex");
        }
        Ok(MasterKey(k))
    }

    /// Reads a key file.
    pub fn read(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).map_err(NetError::io("read the key file", path))?;
        Self::from_hex(&text).map_err(|e| NetError::Config(format!("{}: {e}", path.display())))
    }

    /// The key of the directed link `from -> to` of run `run`:
    /// `HMAC-SHA256(master, "auxlayer/1/<run>/<from layer>/<from agent>/<to layer>/<to agent>")`
    /// (agent 0 written as `all`).
    pub fn link_key(&self, run: &str, from: Endpoint, to: Endpoint) -> LinkKey {
        let chunk = |a: u32| {
            if a == 0 {
                "all".to_string()
            } else {
                a.to_string()
            }
        };
        let label = format!(
            "auxlayer/1/{run}/{}/{}/{}/{}",
            from.layer.name(),
            chunk(from.agent),
            to.layer.name(),
            chunk(to.agent)
        );
        let mut mac = HmacSha256::new_from_slice(&self.0).expect("any key length");
        mac.update(label.as_bytes());
        LinkKey(mac.finalize().into_bytes().into())
    }
}

impl MasterKey {
    /// The key of a run's start time (the physical node's answer on
    /// `auxlayer/<run>/start`): `HMAC-SHA256(master, "auxlayer/1/<run>/start")`.
    pub fn start_key(&self, run: &str) -> LinkKey {
        let mut mac = HmacSha256::new_from_slice(&self.0).expect("any key length");
        mac.update(format!("auxlayer/1/{run}/start").as_bytes());
        LinkKey(mac.finalize().into_bytes().into())
    }
}

/// The key of one directed link.
#[derive(Clone, PartialEq, Eq)]
pub struct LinkKey([u8; 32]);

impl std::fmt::Debug for LinkKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("LinkKey(..)")
    }
}

impl LinkKey {
    fn mac(&self, body: &[u8]) -> HmacSha256 {
        let mut mac = HmacSha256::new_from_slice(&self.0).expect("any key length");
        mac.update(body);
        mac
    }

    /// Encodes `env` with its tag: HMAC-SHA256 over every byte before the tag.
    pub fn seal(&self, env: &Envelope) -> Vec<u8> {
        let mut bytes = env.encode();
        let body = bytes.len() - TAG_LEN;
        let tag = self.mac(&bytes[..body]).finalize().into_bytes();
        bytes[body..].copy_from_slice(&tag);
        bytes
    }

    /// `body` followed by its tag: HMAC-SHA256 over `body`.
    pub fn seal_bytes(&self, body: &[u8]) -> Vec<u8> {
        let mut out = body.to_vec();
        out.extend_from_slice(&self.mac(body).finalize().into_bytes());
        out
    }

    /// Whether the tag at the end of `bytes` is right (constant-time comparison).
    pub fn verify(&self, bytes: &[u8]) -> bool {
        if bytes.len() < TAG_LEN {
            return false;
        }
        let body = bytes.len() - TAG_LEN;
        self.mac(&bytes[..body])
            .verify_slice(&bytes[body..])
            .is_ok()
    }
}

/// Blocks of 64 bits in the replay bitmap.
const BLOCKS: usize = 16;
/// Sequence numbers accepted behind the highest seen (RFC 6479: the bitmap minus one block).
pub const REPLAY_WINDOW: u64 = ((BLOCKS - 1) * 64) as u64;

/// An anti-replay window in the style of RFC 6479: a ring of bit blocks; advancing the
/// window clears whole blocks, so the cost per message is O(1).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReplayWindow {
    top: u64,
    bits: [u64; BLOCKS],
    any: bool,
}

impl Default for ReplayWindow {
    fn default() -> Self {
        ReplayWindow {
            top: 0,
            bits: [0; BLOCKS],
            any: false,
        }
    }
}

/// What the replay window says of a sequence number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Replay {
    /// Not seen before, within the window (now marked as seen).
    Fresh,
    /// Seen before.
    Duplicate,
    /// Older than the window.
    TooOld,
}

impl ReplayWindow {
    /// Checks `seq` and marks it seen when fresh. Call only after the tag verified, so
    /// that a forged message cannot advance the window.
    pub fn check_and_update(&mut self, seq: u64) -> Replay {
        if self.any && seq + REPLAY_WINDOW < self.top {
            return Replay::TooOld;
        }
        if !self.any || seq > self.top {
            let (old_block, new_block) = (self.top / 64, seq / 64);
            if !self.any || new_block - old_block >= BLOCKS as u64 {
                self.bits = [0; BLOCKS];
            } else {
                for b in old_block + 1..=new_block {
                    self.bits[(b % BLOCKS as u64) as usize] = 0;
                }
            }
            self.top = seq;
            self.any = true;
        }
        let block = ((seq / 64) % BLOCKS as u64) as usize;
        let bit = 1u64 << (seq % 64);
        if self.bits[block] & bit != 0 {
            return Replay::Duplicate;
        }
        self.bits[block] |= bit;
        Replay::Fresh
    }

    /// The highest sequence number seen.
    pub fn top(&self) -> Option<u64> {
        self.any.then_some(self.top)
    }
}

/// Why a message was dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rejection {
    /// Not a message of this format or version.
    Malformed,
    /// The tag does not verify (forged or modified).
    Forged,
    /// Its sequence number was seen before or is behind the window.
    Replayed,
    /// Its sample time is older than the staleness bound.
    Stale,
    /// Its sequence number is ahead of what any genuine sender can have reached by
    /// then: taken, it would make every later genuine message look older (a latch).
    Ahead,
}

/// Counters of rejected messages.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Rejected {
    /// Undecodable.
    pub malformed: u64,
    /// Bad tag.
    pub forged: u64,
    /// Replayed.
    pub replayed: u64,
    /// Stale.
    pub stale: u64,
    /// Ahead of every genuine sender ([`Rejection::Ahead`]).
    #[serde(default)]
    pub ahead: u64,
}

impl Rejected {
    /// Counts one rejection.
    pub fn count(&mut self, r: Rejection) {
        match r {
            Rejection::Malformed => self.malformed += 1,
            Rejection::Forged => self.forged += 1,
            Rejection::Replayed => self.replayed += 1,
            Rejection::Stale => self.stale += 1,
            Rejection::Ahead => self.ahead += 1,
        }
    }

    /// All of them.
    pub fn total(&self) -> u64 {
        self.malformed + self.forged + self.replayed + self.stale + self.ahead
    }

    /// Adds another's counts.
    pub fn add(&mut self, o: &Rejected) {
        self.malformed += o.malformed;
        self.forged += o.forged;
        self.replayed += o.replayed;
        self.stale += o.stale;
        self.ahead += o.ahead;
    }
}

/// The receiving side of one authenticated directed link: its key, its replay window and
/// the staleness bound.
#[derive(Debug, Clone)]
pub struct Receiver {
    key: Option<LinkKey>,
    window: ReplayWindow,
    max_age: f64,
}

impl Receiver {
    /// `key: None` accepts any tag and keeps no replay window (`authenticate = false`,
    /// and the physical links); `max_age`: seconds of run time a message may be behind
    /// the receiver's clock.
    pub fn new(key: Option<LinkKey>, max_age: f64) -> Self {
        Receiver {
            key,
            window: ReplayWindow::default(),
            max_age,
        }
    }

    /// Decodes and checks `bytes` received at run time `now`: the tag first, then the
    /// staleness bound, then the replay window (so that neither a forged nor a stale
    /// message moves the window).
    pub fn accept(&mut self, bytes: &[u8], now: f64) -> Result<Envelope, Rejection> {
        let env = Envelope::decode(bytes).map_err(|_| Rejection::Malformed)?;
        if let Some(k) = &self.key {
            if !k.verify(bytes) {
                return Err(Rejection::Forged);
            }
            if !env.t.is_finite() || env.t < now - self.max_age {
                return Err(Rejection::Stale);
            }
            if self.window.check_and_update(env.seq) != Replay::Fresh {
                return Err(Rejection::Replayed);
            }
        }
        Ok(env)
    }

    /// Forgets the replay window (never needed by a sender that keeps counting).
    pub fn authenticated(&self) -> bool {
        self.key.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::{Kind, VERSION};

    fn env(seq: u64, t: f64) -> Envelope {
        Envelope {
            version: VERSION,
            kind: Kind::Sample,
            layer: Layer::Auxiliary,
            from: 0,
            to: 0,
            seq,
            t,
            sent_ns: 0,
            values: vec![0.5; 5],
            tag: [0; TAG_LEN],
        }
    }

    fn keys() -> (LinkKey, LinkKey) {
        let m = MasterKey::from_bytes([7; 32]);
        let a = Endpoint::new(Layer::Auxiliary, 0);
        let p = Endpoint::new(Layer::Physical, 0);
        (m.link_key("r", a, p), m.link_key("r", p, a))
    }

    #[test]
    fn hex_round_trip_and_errors() {
        let k = MasterKey::generate().unwrap();
        assert_eq!(
            MasterKey::from_hex(&format!("{}\n", k.to_hex())).unwrap(),
            k
        );
        assert!(MasterKey::from_hex("abc").is_err());
        assert!(MasterKey::from_hex(&"g".repeat(64)).is_err());
    }

    #[test]
    fn directed_links_have_their_own_keys() {
        let (ap, pa) = keys();
        assert_ne!(ap, pa);
        let m = MasterKey::from_bytes([7; 32]);
        let other_run = m.link_key(
            "s",
            Endpoint::new(Layer::Auxiliary, 0),
            Endpoint::new(Layer::Physical, 0),
        );
        assert_ne!(ap, other_run);
        let sealed = ap.seal(&env(1, 0.0));
        assert!(ap.verify(&sealed));
        assert!(!pa.verify(&sealed));
    }

    #[test]
    fn every_modified_byte_breaks_the_tag() {
        let (ap, _) = keys();
        let sealed = ap.seal(&env(3, 1.0));
        for i in 0..sealed.len() {
            let mut b = sealed.clone();
            b[i] ^= 0x01;
            assert!(!ap.verify(&b), "byte {i}");
        }
    }

    #[test]
    fn receiver_rejects_forged_replayed_and_stale() {
        let (ap, pa) = keys();
        let mut r = Receiver::new(Some(ap.clone()), 0.5);
        assert!(r.accept(&ap.seal(&env(0, 0.0)), 0.0).is_ok());
        assert!(r.accept(&ap.seal(&env(1, 1.0)), 1.0).is_ok());
        assert_eq!(
            r.accept(&ap.seal(&env(1, 1.0)), 1.0),
            Err(Rejection::Replayed)
        );
        assert_eq!(
            r.accept(&pa.seal(&env(2, 1.0)), 1.0),
            Err(Rejection::Forged)
        );
        assert_eq!(r.accept(&env(2, 1.0).encode(), 1.0), Err(Rejection::Forged));
        assert_eq!(r.accept(&ap.seal(&env(2, 0.2)), 1.0), Err(Rejection::Stale));
        // The stale message did not use up its sequence number.
        assert!(r.accept(&ap.seal(&env(2, 0.9)), 1.0).is_ok());
        assert_eq!(r.accept(&[9, 9], 1.0), Err(Rejection::Malformed));
        // Without a key, anything decodable passes.
        let mut open = Receiver::new(None, 0.5);
        assert!(open.accept(&env(1, 1.0).encode(), 1.0).is_ok());
        assert!(open.accept(&env(1, -5.0).encode(), 1.0).is_ok());
    }

    #[test]
    fn replay_window_out_of_order_within_the_window() {
        let mut w = ReplayWindow::default();
        assert_eq!(w.check_and_update(5), Replay::Fresh);
        assert_eq!(w.check_and_update(3), Replay::Fresh);
        assert_eq!(w.check_and_update(3), Replay::Duplicate);
        assert_eq!(w.check_and_update(5), Replay::Duplicate);
        assert_eq!(w.check_and_update(2000), Replay::Fresh);
        assert_eq!(w.check_and_update(2000 - REPLAY_WINDOW), Replay::Fresh);
        assert_eq!(w.check_and_update(2000 - REPLAY_WINDOW - 1), Replay::TooOld);
        assert_eq!(w.check_and_update(3), Replay::TooOld);
        // Advancing by less than the ring clears only the blocks passed over.
        assert_eq!(w.check_and_update(2100), Replay::Fresh);
        assert_eq!(w.check_and_update(1999), Replay::Fresh);
        assert_eq!(w.check_and_update(2000), Replay::Duplicate);
        assert_eq!(w.top(), Some(2100));
    }

    #[test]
    fn replay_window_against_a_set() {
        // Every accept/reject decision equals the one of an exact set with the same window.
        let mut w = ReplayWindow::default();
        let mut seen = std::collections::HashSet::new();
        let mut top = 0u64;
        let mut rng = auxlayer_core::rng::SplitMix64::new(4);
        for k in 0..20_000u64 {
            let seq = (k + (rng.next_u64() % 1500)).saturating_sub(700);
            let expect = if !seen.is_empty() && seq + REPLAY_WINDOW < top {
                Replay::TooOld
            } else if seen.contains(&seq) {
                Replay::Duplicate
            } else {
                Replay::Fresh
            };
            assert_eq!(w.check_and_update(seq), expect, "seq {seq} top {top}");
            if expect == Replay::Fresh {
                seen.insert(seq);
                top = top.max(seq);
            }
        }
    }
}
