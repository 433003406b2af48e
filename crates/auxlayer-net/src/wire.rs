//! The wire format (documented for other implementations in `docs/NETWORK.md`).
//!
//! Every message is one [`Envelope`], encoded with postcard: fields in declaration order,
//! unsigned integers as LEB128 varints (except `version`, one raw byte), `f64` as 8
//! little-endian bytes, a list as a varint length and its elements, the tag as 32 raw
//! bytes at the very end. The HMAC-SHA256 tag covers every byte before it.

use auxlayer_core::{AgentId, Layer, Sample, Source};
use serde::{Deserialize, Serialize};

/// The encoding's version; a receiver drops any other.
pub const VERSION: u8 = 1;

/// Length of the tag, bytes (HMAC-SHA256).
pub const TAG_LEN: usize = 32;

/// What a message carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Kind {
    /// An event message between the layers (or the initial sample at `t = 0`).
    Sample,
    /// Values on physical-layer links (`from -> to`), sent at every controller tick.
    Link,
    /// Values on auxiliary-layer links (`--split agents` only), at every tick.
    AuxLink,
}

/// One message on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// [`VERSION`].
    pub version: u8,
    /// What it carries.
    pub kind: Kind,
    /// The sender's layer.
    pub layer: Layer,
    /// Sending agent, 1-based; 0 for a whole layer.
    pub from: u32,
    /// Receiving agent for link messages, 1-based; 0 for a whole layer.
    pub to: u32,
    /// Sequence number of this sender on this key (0: the initial sample).
    pub seq: u64,
    /// When the value was taken, seconds of the run's clock.
    pub t: f64,
    /// Wall clock at publication, nanoseconds since the UNIX epoch (latency only).
    pub sent_ns: u64,
    /// The values.
    pub values: Vec<f64>,
    /// HMAC-SHA256 over every byte before it (zeros when unauthenticated).
    pub tag: [u8; TAG_LEN],
}

/// Why bytes were not a message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// Not a postcard envelope.
    #[error("malformed message: {0}")]
    Malformed(String),
    /// Another version of the format.
    #[error("unsupported wire version {0} (this build speaks {VERSION})")]
    Version(u8),
}

impl Envelope {
    /// An event message for a core [`Sample`].
    pub fn sample(s: &Sample, sent_ns: u64) -> Self {
        Envelope {
            version: VERSION,
            kind: Kind::Sample,
            layer: s.layer,
            from: s.from.agent().map_or(0, AgentId::get),
            to: 0,
            seq: s.seq,
            t: s.t,
            sent_ns,
            values: s.values.clone(),
            tag: [0; TAG_LEN],
        }
    }

    /// The core [`Sample`] it carries.
    pub fn to_sample(&self) -> Sample {
        Sample {
            from: if self.from == 0 {
                Source::Layer
            } else {
                Source::Agent(AgentId::new(self.from))
            },
            layer: self.layer,
            seq: self.seq,
            t: self.t,
            values: self.values.clone(),
        }
    }

    /// Postcard bytes (the tag as it is).
    pub fn encode(&self) -> Vec<u8> {
        postcard::to_stdvec(self).expect("an envelope always serializes")
    }

    /// Decodes and checks the version.
    pub fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        if let Some(&v) = bytes.first() {
            if v != VERSION {
                return Err(DecodeError::Version(v));
            }
        }
        let (env, rest): (Envelope, &[u8]) =
            postcard::take_from_bytes(bytes).map_err(|e| DecodeError::Malformed(e.to_string()))?;
        if !rest.is_empty() {
            return Err(DecodeError::Malformed(format!(
                "{} trailing bytes",
                rest.len()
            )));
        }
        Ok(env)
    }
}

/// Wall clock now, nanoseconds since the UNIX epoch.
pub fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// Key expressions of a run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Keys {
    run: String,
}

impl Keys {
    /// The keys of run `run` (a single chunk: no `/`, `*`, `$`, `?` or `#`).
    pub fn new(run: &str) -> Self {
        let run: String = run
            .chars()
            .map(|c| if "/*$?# ".contains(c) { '-' } else { c })
            .collect();
        Keys { run }
    }

    /// The run's name as it appears in keys.
    pub fn run(&self) -> &str {
        &self.run
    }

    /// `auxlayer/<run>/<layer>/<agent|all>`: event messages of a sender.
    pub fn sample(&self, layer: Layer, agent: u32) -> String {
        format!(
            "auxlayer/{}/{}/{}",
            self.run,
            layer.name(),
            agent_chunk(agent)
        )
    }

    /// `auxlayer/<run>/<layer>/*`: every sender of a layer.
    pub fn layer_all(&self, layer: Layer) -> String {
        format!("auxlayer/{}/{}/*", self.run, layer.name())
    }

    /// `auxlayer/<run>/link/<from|all>/<to|all>`: what a physical sender puts on a link.
    pub fn link(&self, from: u32, to: u32) -> String {
        format!(
            "auxlayer/{}/link/{}/{}",
            self.run,
            agent_chunk(from),
            agent_chunk(to)
        )
    }

    /// `auxlayer/<run>/relay/<from|all>/<to|all>`: what the receiver of a relayed link
    /// hears (the attacker's output).
    pub fn relay(&self, from: u32, to: u32) -> String {
        format!(
            "auxlayer/{}/relay/{}/{}",
            self.run,
            agent_chunk(from),
            agent_chunk(to)
        )
    }

    /// `auxlayer/<run>/auxlink/<from>/<to>`: auxiliary-layer links (`--split agents`).
    pub fn auxlink(&self, from: u32, to: u32) -> String {
        format!("auxlayer/{}/auxlink/{from}/{to}", self.run)
    }

    /// `auxlayer/<run>/start`: the queryable that answers the shared start time.
    pub fn start(&self) -> String {
        format!("auxlayer/{}/start", self.run)
    }

    /// `auxlayer/<run>/status/<node>`: live statistics of a node (JSON), for `watch`.
    pub fn status(&self, node: &str) -> String {
        format!("auxlayer/{}/status/{node}", self.run)
    }

    /// `auxlayer/<run>/alive/<node>`: a node's liveliness token while it runs (a second
    /// node of the same name in the same run is refused).
    pub fn alive(&self, node: &str) -> String {
        format!("auxlayer/{}/alive/{node}", self.run)
    }

    /// `auxlayer/<run>/feed/<node>`: a layer node's recorded rows and sent events
    /// (postcard, `crate::feed`), for the live viewers.
    pub fn feed(&self, node: &str) -> String {
        format!("auxlayer/{}/feed/{node}", self.run)
    }

    /// `auxlayer/<run>/**`.
    pub fn everything(&self) -> String {
        format!("auxlayer/{}/**", self.run)
    }
}

fn agent_chunk(a: u32) -> String {
    if a == 0 {
        "all".into()
    } else {
        a.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env() -> Envelope {
        Envelope {
            version: VERSION,
            kind: Kind::Sample,
            layer: Layer::Auxiliary,
            from: 0,
            to: 0,
            seq: 300,
            t: 1.5,
            sent_ns: 7,
            values: vec![1.0, -2.0],
            tag: [0xAB; TAG_LEN],
        }
    }

    #[test]
    fn round_trip() {
        let e = env();
        assert_eq!(Envelope::decode(&e.encode()).unwrap(), e);
    }

    #[test]
    fn the_layout_is_the_documented_one() {
        // version, kind, layer, from, to, seq (300 = 0xAC 0x02), t, sent_ns, len, values, tag.
        let b = env().encode();
        let mut want = vec![1u8, 0, 1, 0, 0, 0xAC, 0x02];
        want.extend(1.5f64.to_le_bytes());
        want.push(7);
        want.push(2);
        want.extend(1.0f64.to_le_bytes());
        want.extend((-2.0f64).to_le_bytes());
        want.extend([0xAB; TAG_LEN]);
        assert_eq!(b, want);
    }

    #[test]
    fn other_versions_and_garbage_are_refused() {
        let mut b = env().encode();
        b[0] = 2;
        assert_eq!(Envelope::decode(&b), Err(DecodeError::Version(2)));
        assert!(Envelope::decode(&[1, 0, 1]).is_err());
        let mut b = env().encode();
        b.push(0);
        assert!(Envelope::decode(&b).is_err());
    }

    #[test]
    fn keys() {
        let k = Keys::new("paper simulation");
        assert_eq!(
            k.sample(Layer::Physical, 0),
            "auxlayer/paper-simulation/physical/all"
        );
        assert_eq!(k.link(2, 3), "auxlayer/paper-simulation/link/2/3");
        assert_eq!(k.relay(0, 0), "auxlayer/paper-simulation/relay/all/all");
    }
}
