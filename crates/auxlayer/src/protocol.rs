//! Which consensus protocol a scenario runs (`[protocol]`), validated once, and the
//! registry of protocols beyond the built-in ones.
//!
//! Every `kind` names a [`Protocol`] of the agent core ([`auxlayer_core::protocol`]),
//! made by one registry: the built-in ones first ([`BUILT_IN`]: `"auxiliary"`, the
//! default, the paper's two layers with their event-triggered links, [`Auxiliary`];
//! `"none"`, `"w-msr"` and `"et-w-msr"`), then those registered from outside this crate
//! ([`register`]), so a protocol written elsewhere runs from a scenario with no change
//! here. A protocol with the auxiliary layer ([`Protocol::auxiliary_layer`]) is run by
//! the two-layer simulator ([`crate::sim`]), which computes its followers' inputs in the
//! aggregated form (so it must say [`Protocol::aggregated`]); any other by
//! [`crate::single`].
//!
//! `[protocol]` may carry the parameters of every protocol (`f`, `c0`, `c1`, `alpha`)
//! whatever its `kind`, so one file serves `auxlayer compare`; their defaults are
//! [`DEFAULT_KIND`], [`DEFAULT_F`] and [`DEFAULT_BROADCAST`].

use crate::error::{Error, Result};
use auxlayer_core::protocol::{Auxiliary, Broadcast, Plain, Protocol, WMsr};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::{Arc, RwLock};

/// `[protocol]` as written.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProtocolFile {
    /// `auxiliary` ([`DEFAULT_KIND`]), `none`, `w-msr`, `et-w-msr` or a registered name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// W-MSR: values discarded on each side ([`DEFAULT_F`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f: Option<i64>,
    /// ET-W-MSR: constant part of the broadcast threshold ([`DEFAULT_BROADCAST`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c0: Option<f64>,
    /// ET-W-MSR: decaying part of the threshold at `t = 0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c1: Option<f64>,
    /// ET-W-MSR: decay rate of the threshold, 1/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
}

impl ProtocolFile {
    /// Whether nothing was written (the section may be left out).
    pub fn is_default(&self) -> bool {
        *self == ProtocolFile::default()
    }
}

/// Default `kind`: the paper's auxiliary layer.
pub const DEFAULT_KIND: &str = "auxiliary";
/// Default `f`.
pub const DEFAULT_F: usize = 1;
/// Default ET-W-MSR threshold: `c0 + c1 exp(-alpha t)`.
pub const DEFAULT_BROADCAST: Broadcast = Broadcast {
    c0: 0.001,
    c1: 0.5,
    alpha: 0.5,
};

/// The validated `[protocol]`: its kind and every protocol's parameters.
#[derive(Debug, Clone)]
pub struct ProtocolSpec {
    /// The protocol the scenario runs.
    pub kind: String,
    /// W-MSR's `f`.
    pub f: usize,
    /// Whether `f` was written (otherwise [`DEFAULT_F`], said in the output).
    pub f_given: bool,
    /// ET-W-MSR's broadcast threshold.
    pub broadcast: Broadcast,
}

impl Default for ProtocolSpec {
    fn default() -> Self {
        ProtocolSpec {
            kind: DEFAULT_KIND.into(),
            f: DEFAULT_F,
            f_given: false,
            broadcast: DEFAULT_BROADCAST,
        }
    }
}

impl ProtocolSpec {
    /// Validates `[protocol]`.
    pub fn from_file(p: &ProtocolFile) -> Result<Self> {
        let kind = p.kind.clone().unwrap_or_else(|| DEFAULT_KIND.into());
        make(&kind, "protocol.kind")?;
        let f = match p.f {
            None => DEFAULT_F,
            Some(f) if f < 0 => {
                return Err(Error::invalid(
                    "protocol.f",
                    f,
                    "a non-negative integer (the values W-MSR discards on each side)",
                ))
            }
            Some(f) => f as usize,
        };
        let d = DEFAULT_BROADCAST;
        let non_negative = |key: &str, v: Option<f64>, default: f64| -> Result<f64> {
            match v {
                None => Ok(default),
                Some(v) if v.is_finite() && v >= 0.0 => Ok(v),
                Some(v) => Err(Error::invalid(
                    format!("protocol.{key}"),
                    v,
                    "a finite number >= 0",
                )),
            }
        };
        let broadcast = Broadcast {
            c0: non_negative("c0", p.c0, d.c0)?,
            c1: non_negative("c1", p.c1, d.c1)?,
            alpha: non_negative("alpha", p.alpha, d.alpha)?,
        };
        if broadcast.c0 == 0.0 {
            return Err(Error::invalid(
                "protocol.c0",
                0,
                "a positive number: with c0 = 0 the threshold decays to zero and the broadcasts accumulate (Zeno)",
            ));
        }
        Ok(ProtocolSpec {
            kind,
            f,
            f_given: p.f.is_some(),
            broadcast,
        })
    }

    /// The same parameters with another kind (for `compare`).
    pub fn with_kind(&self, kind: &str) -> Result<Self> {
        make(kind, "--protocols")?;
        Ok(ProtocolSpec {
            kind: kind.to_string(),
            ..self.clone()
        })
    }

    /// The protocol it names, from the registry (built-in or registered).
    pub fn protocol(&self) -> Result<Arc<dyn Protocol>> {
        Ok(make(&self.kind, "protocol.kind")?(self))
    }

    /// Whether its protocol runs with the auxiliary layer (the paper's two layers).
    pub fn is_auxiliary(&self) -> bool {
        self.protocol().is_ok_and(|p| p.auxiliary_layer())
    }

    /// The single-layer protocol (`None` for one with the auxiliary layer).
    pub fn single(&self) -> Option<Arc<dyn Protocol>> {
        self.protocol().ok().filter(|p| !p.auxiliary_layer())
    }
}

/// Makes a protocol from the validated parameters.
pub type Maker = fn(&ProtocolSpec) -> Arc<dyn Protocol>;

/// The built-in protocols, in the order `compare` lists them: the first part of the
/// registry, which [`register`] cannot change.
const BUILT_IN_MAKERS: [(&str, Maker); 4] = [
    ("auxiliary", |_| Arc::new(Auxiliary)),
    ("none", |_| Arc::new(Plain)),
    ("w-msr", |s| {
        Arc::new(WMsr {
            f: s.f,
            broadcast: None,
        })
    }),
    ("et-w-msr", |s| {
        Arc::new(WMsr {
            f: s.f,
            broadcast: Some(s.broadcast),
        })
    }),
];

/// The built-in protocol names, in the order `compare` lists them.
pub const BUILT_IN: [&str; 4] = [
    BUILT_IN_MAKERS[0].0,
    BUILT_IN_MAKERS[1].0,
    BUILT_IN_MAKERS[2].0,
    BUILT_IN_MAKERS[3].0,
];

fn registry() -> &'static RwLock<BTreeMap<String, Maker>> {
    static REGISTRY: RwLock<BTreeMap<String, Maker>> = RwLock::new(BTreeMap::new());
    &REGISTRY
}

/// The maker of the protocol named `kind` (built-in or registered), checked: a protocol
/// with the auxiliary layer must take the aggregated form, the one the two-layer
/// simulator computes. Errors name `key`.
fn make(kind: &str, key: &str) -> Result<Maker> {
    let Some(maker) = lookup(kind) else {
        return Err(Error::invalid(
            key,
            format!("{kind:?}"),
            format!("one of {}", known_names().join(", ")),
        ));
    };
    let p = maker(&ProtocolSpec::default());
    if p.auxiliary_layer() && !p.aggregated() {
        return Err(Error::invalid(
            key,
            format!("{kind:?}"),
            "a protocol whose followers use every link (Protocol::aggregated) when it runs with the auxiliary layer: the two-layer simulator computes the inputs as A x + beta K zbar + B x0 + d",
        ));
    }
    Ok(maker)
}

/// Registers a single-layer protocol under `name` (`[protocol] kind = "<name>"`); a
/// built-in name cannot be taken.
pub fn register(name: &str, make: Maker) -> Result<()> {
    if BUILT_IN.contains(&name) {
        return Err(Error::invalid(
            "protocol.kind",
            format!("{name:?}"),
            "a name not taken by a built-in protocol",
        ));
    }
    registry()
        .write()
        .unwrap_or_else(|e| e.into_inner())
        .insert(name.to_string(), make);
    Ok(())
}

fn lookup(name: &str) -> Option<Maker> {
    if let Some(&(_, maker)) = BUILT_IN_MAKERS.iter().find(|(n, _)| *n == name) {
        return Some(maker);
    }
    registry()
        .read()
        .unwrap_or_else(|e| e.into_inner())
        .get(name)
        .copied()
}

/// Whether the protocol named `kind` runs with the auxiliary layer (`false` for a name
/// the registry does not know).
pub fn has_auxiliary_layer(kind: &str) -> bool {
    lookup(kind).is_some_and(|make| make(&ProtocolSpec::default()).auxiliary_layer())
}

/// Every name `[protocol] kind` accepts now.
pub fn known_names() -> Vec<String> {
    let mut v: Vec<String> = BUILT_IN.iter().map(|s| s.to_string()).collect();
    v.extend(
        registry()
            .read()
            .unwrap_or_else(|e| e.into_inner())
            .keys()
            .cloned(),
    );
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> Result<ProtocolSpec> {
        ProtocolSpec::from_file(&toml::from_str(text).unwrap())
    }

    #[test]
    fn defaults_are_the_auxiliary_layer_and_f_one() {
        let s = spec("").unwrap();
        assert!(s.is_auxiliary() && s.single().is_none());
        // The default resolves through the registry like every other kind.
        let p = s.protocol().unwrap();
        assert_eq!(p.name(), "auxiliary");
        assert!(p.auxiliary_layer() && p.aggregated());
        for kind in BUILT_IN {
            let p = spec(&format!("kind = \"{kind}\""))
                .unwrap()
                .protocol()
                .unwrap();
            assert_eq!(p.name(), kind);
            assert_eq!(p.auxiliary_layer(), kind == "auxiliary");
        }
        assert_eq!((s.f, s.f_given), (1, false));
        let w = spec("kind = \"w-msr\"\nf = 2").unwrap();
        assert_eq!(w.single().unwrap().name(), "w-msr");
        assert!(w.f_given);
        let e = spec("kind = \"et-w-msr\"").unwrap();
        assert_eq!(e.single().unwrap().broadcast(), Some(DEFAULT_BROADCAST));
    }

    #[test]
    fn bad_parameters_name_their_key() {
        let msg = |t: &str| spec(t).unwrap_err().to_string();
        assert!(msg("f = -1").contains("protocol.f"));
        assert!(msg("kind = \"wmsr\"").contains("protocol.kind"));
        assert!(msg("c1 = -0.5").contains("protocol.c1"));
        assert!(msg("c0 = 0.0").contains("protocol.c0"));
        assert!(msg("alpha = nan").contains("protocol.alpha"));
    }

    #[test]
    fn a_registered_protocol_is_accepted_by_name() {
        fn make(_: &ProtocolSpec) -> Arc<dyn Protocol> {
            Arc::new(Plain)
        }
        assert!(spec("kind = \"unit-test-protocol\"").is_err());
        register("unit-test-protocol", make).unwrap();
        assert!(spec("kind = \"unit-test-protocol\"").is_ok());
        assert!(register("w-msr", make).is_err());
        assert!(register("auxiliary", make).is_err());
    }

    /// A protocol with the auxiliary layer that trims what it receives has no aggregated
    /// form for the two-layer simulator to compute: refused by name.
    #[test]
    fn an_auxiliary_layer_protocol_must_take_the_aggregated_form() {
        #[derive(Debug)]
        struct Trimming;
        impl Protocol for Trimming {
            fn name(&self) -> &str {
                "unit-test-trimming"
            }
            fn auxiliary_layer(&self) -> bool {
                true
            }
        }
        register("unit-test-trimming", |_| Arc::new(Trimming)).unwrap();
        let msg = spec("kind = \"unit-test-trimming\"")
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("protocol.kind") && msg.contains("aggregated"),
            "{msg}"
        );
    }
}
