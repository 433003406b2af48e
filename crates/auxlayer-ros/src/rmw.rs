//! rmw_zenoh's wire format, without I/O: what a ROS 2 node on `rmw_zenoh_cpp` puts on
//! zenoh, so that a program outside ROS can publish and subscribe like one
//! (`docs/NETWORK.md`, section "ROS 2 over rmw_zenoh").
//!
//! - A topic's data goes to the key `<domain>/<topic>/<pkg>::msg::dds_::<Type>_/<hash>`
//!   ([`data_key`]): the topic without its leading and trailing `/`, the type's DDS name
//!   ([`dds_type_name`]), and its RIHS01 hash (Jazzy and later) or
//!   `TypeHashNotSupported` (Humble). The payload is the message as CDR.
//! - Every put carries a 33-byte attachment ([`Attachment`]): the publisher's sequence
//!   number (from 1) and the source time in nanoseconds, both `i64` little-endian, then
//!   the 16-byte GID after its length (one byte, 16).
//! - Discovery is by liveliness tokens ([`Token`]):
//!   `@ros2_lv/<domain>/<zid>/<nid>/<id>/<kind>/<enclave>/<namespace>/<node>` and, for a
//!   publisher (`MP`) or subscription (`MS`), `/<topic>/<type>/<hash>/<qos>`, every name
//!   with `/` written `%` ([`mangle`]) and the QoS in rmw_zenoh's compact form ([`Qos`]).
//! - An entity's GID is the XXH3 128-bit hash of its token, low 64 bits first, each
//!   half little-endian ([`gid`]).

use crate::types::MessageType;
use thiserror::Error;

/// The admin space of the liveliness tokens.
pub const ADMIN_SPACE: &str = "@ros2_lv";
/// What a distribution without type hashes (Humble) writes for the hash.
pub const TYPE_HASH_NOT_SUPPORTED: &str = "TypeHashNotSupported";
/// The length of a GID.
pub const GID_LEN: usize = 16;
/// The length of an attachment.
pub const ATTACHMENT_LEN: usize = 8 + 8 + 1 + GID_LEN;

/// What is wrong with a name, a token or an attachment.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum RmwError {
    /// A type name is not `pkg/msg/Type`.
    #[error("the type name {0:?} is not of the form pkg/msg/Type")]
    TypeName(String),
    /// A topic or node name that ROS 2 does not accept.
    #[error("the {what} {name:?} is not a ROS 2 name: {expected}")]
    Name {
        /// `topic`, `namespace` or `node name`.
        what: &'static str,
        /// The name.
        name: String,
        /// What was expected.
        expected: &'static str,
    },
    /// An attachment of the wrong length or layout.
    #[error("an rmw_zenoh attachment: {0}")]
    Attachment(String),
    /// A liveliness token that does not parse.
    #[error("the liveliness token {token:?}: {what}")]
    Token {
        /// The token.
        token: String,
        /// What is wrong.
        what: String,
    },
    /// A compact QoS string that does not parse.
    #[error("the QoS {qos:?}: {what}")]
    Qos {
        /// The string.
        qos: String,
        /// What is wrong.
        what: String,
    },
}

/// The ROS 2 distribution whose format is spoken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Distro {
    /// Jazzy (and later): RIHS01 type hashes.
    #[default]
    Jazzy,
    /// Humble: no type hashes.
    Humble,
}

impl Distro {
    /// From its name, `jazzy` or `humble`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "jazzy" => Some(Distro::Jazzy),
            "humble" => Some(Distro::Humble),
            _ => None,
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Distro::Jazzy => "jazzy",
            Distro::Humble => "humble",
        }
    }

    /// The type hash written in keys and tokens.
    pub fn type_hash(self, t: &MessageType) -> String {
        match self {
            Distro::Jazzy => t.type_hash(),
            Distro::Humble => TYPE_HASH_NOT_SUPPORTED.to_string(),
        }
    }
}

/// The DDS name of a ROS 2 type: `geometry_msgs/msg/Twist` is
/// `geometry_msgs::msg::dds_::Twist_`.
pub fn dds_type_name(ros: &str) -> Result<String, RmwError> {
    let parts: Vec<&str> = ros.split('/').collect();
    match parts.as_slice() {
        [pkg, "msg", ty] if !pkg.is_empty() && !ty.is_empty() => {
            Ok(format!("{pkg}::msg::dds_::{ty}_"))
        }
        _ => Err(RmwError::TypeName(ros.to_string())),
    }
}

/// The ROS 2 name of a DDS type name (the inverse of [`dds_type_name`]).
pub fn ros_type_name(dds: &str) -> Option<String> {
    let (ns, ty) = dds.strip_suffix('_')?.split_once("::dds_::")?;
    let (pkg, kind) = ns.split_once("::")?;
    (!pkg.is_empty() && !kind.is_empty() && !ty.is_empty() && !ty.contains("::"))
        .then(|| format!("{pkg}/{kind}/{ty}"))
}

/// `/` written `%`, as in the tokens.
pub fn mangle(name: &str) -> String {
    name.replace('/', "%")
}

/// `%` read as `/`.
pub fn demangle(name: &str) -> String {
    name.replace('%', "/")
}

/// Checks a ROS 2 name: `what` names it in the error.
fn check_name(what: &'static str, name: &str, absolute: bool) -> Result<(), RmwError> {
    let err = |expected| RmwError::Name {
        what,
        name: name.to_string(),
        expected,
    };
    if absolute && !name.starts_with('/') {
        return Err(err("it must start with /"));
    }
    let body = name.strip_prefix('/').unwrap_or(name);
    if body.is_empty() {
        return if what == "namespace" {
            Ok(())
        } else {
            Err(err("it is empty"))
        };
    }
    for token in body.split('/') {
        let ok = token
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && token.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !ok {
            return Err(err(
                "each part between / must be letters, digits and _, not starting with a digit",
            ));
        }
    }
    Ok(())
}

/// The fully qualified name of `topic` (absolute, `/...`) in `namespace` (`""` or
/// `/ns`): a relative topic goes under the namespace.
pub fn qualified_topic(namespace: &str, topic: &str) -> Result<String, RmwError> {
    check_name("namespace", namespace, !namespace.is_empty())?;
    let ns = namespace.trim_end_matches('/');
    let full = if topic.starts_with('/') {
        topic.to_string()
    } else {
        format!("{ns}/{topic}")
    };
    check_name("topic", &full, true)?;
    Ok(full)
}

/// The key of a topic's data: `<domain>/<topic without the outer />/<dds type>/<hash>`.
pub fn data_key(
    domain: u32,
    topic: &str,
    t: &MessageType,
    distro: Distro,
) -> Result<String, RmwError> {
    check_name("topic", topic, true)?;
    Ok(format!(
        "{domain}/{}/{}/{}",
        topic.trim_matches('/'),
        dds_type_name(t.name)?,
        distro.type_hash(t)
    ))
}

/// A duration of the QoS, `(seconds, nanoseconds)`.
pub type Duration = (u64, u64);

/// rmw's infinite duration.
pub const INFINITE: Duration = (9_223_372_036, 854_775_807);

/// A QoS profile as the tokens carry it (rmw's numeric policy values).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    /// Reliability: 1 reliable, 2 best effort.
    pub reliability: u8,
    /// Durability: 1 transient local, 2 volatile.
    pub durability: u8,
    /// History: 1 keep last, 2 keep all.
    pub history: u8,
    /// History depth.
    pub depth: u64,
    /// Deadline.
    pub deadline: Duration,
    /// Lifespan.
    pub lifespan: Duration,
    /// Liveliness: 1 automatic.
    pub liveliness: u8,
    /// Liveliness lease duration.
    pub lease: Duration,
}

impl Qos {
    /// rmw_zenoh's default profile, which the compact form leaves out: reliable,
    /// transient local, keep last 42, infinite durations, automatic liveliness.
    pub const RMW_ZENOH_DEFAULT: Qos = Qos {
        reliability: 1,
        durability: 1,
        history: 1,
        depth: 42,
        deadline: INFINITE,
        lifespan: INFINITE,
        liveliness: 1,
        lease: INFINITE,
    };

    /// ROS 2's default profile for publishers and subscriptions: reliable, volatile,
    /// keep last 10.
    pub const ROS_DEFAULT: Qos = Qos {
        durability: 2,
        depth: 10,
        ..Qos::RMW_ZENOH_DEFAULT
    };

    /// The compact form: `reliability:durability:history,depth:deadline_s,deadline_ns:
    /// lifespan_s,lifespan_ns:liveliness,lease_s,lease_ns`, each value left empty when
    /// it is rmw_zenoh's default.
    pub fn compact(&self) -> String {
        let d = Qos::RMW_ZENOH_DEFAULT;
        fn v<T: PartialEq + ToString>(x: T, default: T) -> String {
            if x == default {
                String::new()
            } else {
                x.to_string()
            }
        }
        format!(
            "{}:{}:{},{}:{},{}:{},{}:{},{},{}",
            v(self.reliability, d.reliability),
            v(self.durability, d.durability),
            v(self.history, d.history),
            v(self.depth, d.depth),
            v(self.deadline.0, d.deadline.0),
            v(self.deadline.1, d.deadline.1),
            v(self.lifespan.0, d.lifespan.0),
            v(self.lifespan.1, d.lifespan.1),
            v(self.liveliness, d.liveliness),
            v(self.lease.0, d.lease.0),
            v(self.lease.1, d.lease.1),
        )
    }

    /// A profile from its compact form.
    pub fn parse(s: &str) -> Result<Qos, RmwError> {
        let err = |what: String| RmwError::Qos {
            qos: s.to_string(),
            what,
        };
        let parts: Vec<&str> = s.split(':').collect();
        if parts.len() != 6 {
            return Err(err(format!(
                "{} parts separated by ':', expected 6",
                parts.len()
            )));
        }
        let sub = |i: usize, n: usize| -> Result<Vec<&str>, RmwError> {
            let p: Vec<&str> = parts[i].split(',').collect();
            if p.len() == n {
                Ok(p)
            } else {
                Err(err(format!(
                    "part {} has {} values separated by ',', expected {n}",
                    i + 1,
                    p.len()
                )))
            }
        };
        fn num<T: std::str::FromStr>(x: &str, default: T) -> Option<T> {
            if x.is_empty() {
                Some(default)
            } else {
                x.parse().ok()
            }
        }
        let d = Qos::RMW_ZENOH_DEFAULT;
        let bad = |x: &str| err(format!("{x:?} is not a number"));
        let n8 = |x: &str, def: u8| num(x, def).ok_or_else(|| bad(x));
        let n64 = |x: &str, def: u64| num(x, def).ok_or_else(|| bad(x));
        let (h, dl, ls, lv) = (sub(2, 2)?, sub(3, 2)?, sub(4, 2)?, sub(5, 3)?);
        Ok(Qos {
            reliability: n8(parts[0], d.reliability)?,
            durability: n8(parts[1], d.durability)?,
            history: n8(h[0], d.history)?,
            depth: n64(h[1], d.depth)?,
            deadline: (n64(dl[0], d.deadline.0)?, n64(dl[1], d.deadline.1)?),
            lifespan: (n64(ls[0], d.lifespan.0)?, n64(ls[1], d.lifespan.1)?),
            liveliness: n8(lv[0], d.liveliness)?,
            lease: (n64(lv[1], d.lease.0)?, n64(lv[2], d.lease.1)?),
        })
    }
}

/// What an entity is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EntityKind {
    /// A node, `NN`.
    Node,
    /// A publisher, `MP`.
    Publisher,
    /// A subscription, `MS`.
    Subscription,
}

impl EntityKind {
    /// Its two letters in a token.
    pub fn code(self) -> &'static str {
        match self {
            EntityKind::Node => "NN",
            EntityKind::Publisher => "MP",
            EntityKind::Subscription => "MS",
        }
    }

    fn from_code(s: &str) -> Option<Self> {
        match s {
            "NN" => Some(EntityKind::Node),
            "MP" => Some(EntityKind::Publisher),
            "MS" => Some(EntityKind::Subscription),
            _ => None,
        }
    }
}

/// The topic of a publisher or subscription, as its token carries it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// The fully qualified topic, `/...`.
    pub name: String,
    /// The DDS type name, `pkg::msg::dds_::Type_`.
    pub dds_type: String,
    /// `RIHS01_...` or `TypeHashNotSupported`.
    pub type_hash: String,
    /// Its QoS.
    pub qos: Qos,
}

impl TopicInfo {
    /// The topic `name` (fully qualified) of type `t`.
    pub fn new(name: &str, t: &MessageType, distro: Distro, qos: Qos) -> Result<Self, RmwError> {
        check_name("topic", name, true)?;
        Ok(TopicInfo {
            name: name.to_string(),
            dds_type: dds_type_name(t.name)?,
            type_hash: distro.type_hash(t),
            qos,
        })
    }

    /// The ROS 2 type name (`pkg/msg/Type`), as `ros2 topic list -t` shows it.
    pub fn ros_type(&self) -> Option<String> {
        ros_type_name(&self.dds_type)
    }
}

/// A liveliness token: a node, or a publisher or subscription of one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Token {
    /// The domain.
    pub domain: u32,
    /// The zenoh session's id, as zenoh writes it.
    pub zid: String,
    /// The node's id within its session.
    pub nid: u64,
    /// The entity's id within its session (a node's is its `nid`).
    pub id: u64,
    /// What it is.
    pub kind: EntityKind,
    /// The security enclave, `/` by default.
    pub enclave: String,
    /// The node's namespace, `/` when it has none.
    pub namespace: String,
    /// The node's name.
    pub node: String,
    /// The topic of a publisher or subscription.
    pub topic: Option<TopicInfo>,
}

impl Token {
    /// The token of a node.
    pub fn node(
        domain: u32,
        zid: &str,
        nid: u64,
        namespace: &str,
        node: &str,
    ) -> Result<Self, RmwError> {
        check_name("namespace", namespace, !namespace.is_empty())?;
        check_name("node name", node, false)?;
        if node.contains('/') {
            return Err(RmwError::Name {
                what: "node name",
                name: node.to_string(),
                expected: "no / in it",
            });
        }
        if zid.is_empty() || zid.contains('/') {
            return Err(RmwError::Token {
                token: zid.to_string(),
                what: "the session id is empty or holds a /".into(),
            });
        }
        Ok(Token {
            domain,
            zid: zid.to_string(),
            nid,
            id: nid,
            kind: EntityKind::Node,
            enclave: "/".into(),
            namespace: if namespace.is_empty() {
                "/".into()
            } else {
                namespace.trim_end_matches('/').to_string()
            },
            node: node.to_string(),
            topic: None,
        })
    }

    /// The token of a publisher or subscription `id` of this node.
    pub fn endpoint(&self, id: u64, kind: EntityKind, topic: TopicInfo) -> Token {
        Token {
            id,
            kind,
            topic: Some(topic),
            ..self.clone()
        }
    }

    /// The key expression.
    pub fn key(&self) -> String {
        let mut s = format!(
            "{ADMIN_SPACE}/{}/{}/{}/{}/{}/{}/{}/{}",
            self.domain,
            self.zid,
            self.nid,
            self.id,
            self.kind.code(),
            mangle(&self.enclave),
            mangle(&self.namespace),
            mangle(&self.node)
        );
        if let Some(t) = &self.topic {
            s.push_str(&format!(
                "/{}/{}/{}/{}",
                mangle(&t.name),
                mangle(&t.dds_type),
                mangle(&t.type_hash),
                t.qos.compact()
            ));
        }
        s
    }

    /// The entity's GID: the XXH3 128-bit hash of its key.
    pub fn gid(&self) -> [u8; GID_LEN] {
        gid(&self.key())
    }

    /// A token from its key expression.
    pub fn parse(key: &str) -> Result<Token, RmwError> {
        let err = |what: &str| RmwError::Token {
            token: key.to_string(),
            what: what.to_string(),
        };
        let p: Vec<&str> = key.split('/').collect();
        if p.len() < 9 || p.iter().any(|s| s.is_empty()) {
            return Err(err("fewer than 9 parts, or an empty one"));
        }
        if p[0] != ADMIN_SPACE {
            return Err(err("not under @ros2_lv"));
        }
        let num = |s: &str| s.parse::<u64>().map_err(|_| err("an id is not a number"));
        let kind = EntityKind::from_code(p[5]).ok_or_else(|| err("an unknown entity kind"))?;
        let topic = match (kind, p.len()) {
            (EntityKind::Node, 9) => None,
            (EntityKind::Node, _) => return Err(err("a node with topic parts")),
            (_, 13) => Some(TopicInfo {
                name: demangle(p[9]),
                dds_type: demangle(p[10]),
                type_hash: demangle(p[11]),
                qos: Qos::parse(p[12])?,
            }),
            _ => return Err(err("a publisher or subscription needs 13 parts")),
        };
        Ok(Token {
            domain: u32::try_from(num(p[1])?).map_err(|_| err("the domain is too large"))?,
            zid: p[2].to_string(),
            nid: num(p[3])?,
            id: num(p[4])?,
            kind,
            enclave: demangle(p[6]),
            namespace: demangle(p[7]),
            node: demangle(p[8]),
            topic,
        })
    }
}

/// The GID of the entity whose token is `key`: XXH3-128 of the key's bytes, the low 64
/// bits then the high 64 bits, each little-endian.
pub fn gid(key: &str) -> [u8; GID_LEN] {
    let h = twox_hash::XxHash3_128::oneshot(key.as_bytes());
    let mut g = [0u8; GID_LEN];
    g[..8].copy_from_slice(&(h as u64).to_le_bytes());
    g[8..].copy_from_slice(&((h >> 64) as u64).to_le_bytes());
    g
}

/// The attachment of one put.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Attachment {
    /// The publisher's sequence number: 1 for its first message, one more for each.
    pub sequence: i64,
    /// When it was published, nanoseconds since the UNIX epoch.
    pub source_timestamp: i64,
    /// The publisher's GID.
    pub gid: [u8; GID_LEN],
}

impl Attachment {
    /// Its 33 bytes.
    pub fn encode(&self) -> [u8; ATTACHMENT_LEN] {
        let mut b = [0u8; ATTACHMENT_LEN];
        b[..8].copy_from_slice(&self.sequence.to_le_bytes());
        b[8..16].copy_from_slice(&self.source_timestamp.to_le_bytes());
        b[16] = GID_LEN as u8;
        b[17..].copy_from_slice(&self.gid);
        b
    }

    /// An attachment from its bytes.
    pub fn decode(b: &[u8]) -> Result<Self, RmwError> {
        if b.len() != ATTACHMENT_LEN {
            return Err(RmwError::Attachment(format!(
                "{} bytes, expected {ATTACHMENT_LEN}",
                b.len()
            )));
        }
        if b[16] as usize != GID_LEN {
            return Err(RmwError::Attachment(format!(
                "the GID's length is {}, expected {GID_LEN}",
                b[16]
            )));
        }
        let i64_at = |i: usize| i64::from_le_bytes(b[i..i + 8].try_into().expect("8 bytes"));
        Ok(Attachment {
            sequence: i64_at(0),
            source_timestamp: i64_at(8),
            gid: b[17..].try_into().expect("16 bytes"),
        })
    }
}

/// A publisher's state: its key, its GID and its next sequence number.
#[derive(Debug, Clone)]
pub struct PublisherState {
    /// Its liveliness token.
    pub token: Token,
    /// The key of its data.
    pub data_key: String,
    gid: [u8; GID_LEN],
    next: i64,
}

impl PublisherState {
    /// Publisher `id` of the node `node` on `topic`, fully qualified.
    pub fn new(
        node: &Token,
        id: u64,
        topic: &str,
        t: &MessageType,
        distro: Distro,
        qos: Qos,
    ) -> Result<Self, RmwError> {
        let token = node.endpoint(
            id,
            EntityKind::Publisher,
            TopicInfo::new(topic, t, distro, qos)?,
        );
        Ok(PublisherState {
            data_key: data_key(node.domain, topic, t, distro)?,
            gid: token.gid(),
            token,
            next: 1,
        })
    }

    /// The attachment of the next message, published at `now_ns`.
    pub fn next_attachment(&mut self, now_ns: i64) -> Attachment {
        let a = Attachment {
            sequence: self.next,
            source_timestamp: now_ns,
            gid: self.gid,
        };
        self.next += 1;
        a
    }
}

#[cfg(test)]
#[path = "rmw_tests.rs"]
mod tests;
