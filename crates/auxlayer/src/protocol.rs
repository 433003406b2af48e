//! Which consensus protocol a scenario runs (`[protocol]`), validated once, and the
//! registry of protocols beyond the built-in ones.
//!
//! `kind = "auxiliary"` (the default) is the paper's two layers with their event-triggered
//! links; `"none"`, `"w-msr"` and `"et-w-msr"` are single-layer protocols of the agent
//! core ([`auxlayer_core::protocol`]), run by [`crate::single`]. Any other name is looked up
//! in the registry ([`register`]), so a protocol written outside this crate runs from a
//! scenario with no change here.
//!
//! `[protocol]` may carry the parameters of every protocol (`f`, `c0`, `c1`, `alpha`)
//! whatever its `kind`, so one file serves `auxlayer compare`; defaults: `f = 1`,
//! `c0 = 0.001`, `c1 = 0.5`, `alpha = 0.5`.

use crate::error::{Error, Result};
use auxlayer_core::protocol::{Broadcast, Plain, Protocol, WMsr};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::{Arc, RwLock};

/// `[protocol]` as written.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProtocolFile {
    /// `auxiliary` (default), `none`, `w-msr`, `et-w-msr` or a registered name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// W-MSR: values discarded on each side (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f: Option<i64>,
    /// ET-W-MSR: constant part of the broadcast threshold (default 0.001).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c0: Option<f64>,
    /// ET-W-MSR: decaying part of the threshold at `t = 0` (default 0.5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c1: Option<f64>,
    /// ET-W-MSR: decay rate of the threshold, 1/s (default 0.5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
}

impl ProtocolFile {
    /// Whether nothing was written (the section may be left out).
    pub fn is_default(&self) -> bool {
        *self == ProtocolFile::default()
    }
}

/// Default `f`.
pub const DEFAULT_F: usize = 1;
/// Default ET-W-MSR threshold: `c0 + c1 exp(-alpha t)`.
pub const DEFAULT_BROADCAST: Broadcast = Broadcast {
    c0: 0.001,
    c1: 0.5,
    alpha: 0.5,
};

/// The built-in protocol names, in the order `compare` lists them.
pub const BUILT_IN: [&str; 4] = ["auxiliary", "none", "w-msr", "et-w-msr"];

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
            kind: "auxiliary".into(),
            f: DEFAULT_F,
            f_given: false,
            broadcast: DEFAULT_BROADCAST,
        }
    }
}

impl ProtocolSpec {
    /// Validates `[protocol]`.
    pub fn from_file(p: &ProtocolFile) -> Result<Self> {
        let kind = p.kind.clone().unwrap_or_else(|| "auxiliary".into());
        if !BUILT_IN.contains(&kind.as_str()) && !registered(&kind) {
            return Err(Error::invalid(
                "protocol.kind",
                format!("{kind:?}"),
                format!("one of {}", known_names().join(", ")),
            ));
        }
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
        if !BUILT_IN.contains(&kind) && !registered(kind) {
            return Err(Error::invalid(
                "--protocols",
                format!("{kind:?}"),
                format!("one of {}", known_names().join(", ")),
            ));
        }
        Ok(ProtocolSpec {
            kind: kind.to_string(),
            ..self.clone()
        })
    }

    /// Whether it is the paper's auxiliary layer.
    pub fn is_auxiliary(&self) -> bool {
        self.kind == "auxiliary"
    }

    /// The single-layer protocol (`None` for the auxiliary layer).
    pub fn single(&self) -> Option<Arc<dyn Protocol>> {
        match self.kind.as_str() {
            "auxiliary" => None,
            "none" => Some(Arc::new(Plain)),
            "w-msr" => Some(Arc::new(WMsr {
                f: self.f,
                broadcast: None,
            })),
            "et-w-msr" => Some(Arc::new(WMsr {
                f: self.f,
                broadcast: Some(self.broadcast),
            })),
            other => lookup(other).map(|make| make(self)),
        }
    }
}

/// Makes a registered protocol from the validated parameters.
pub type Maker = fn(&ProtocolSpec) -> Arc<dyn Protocol>;

fn registry() -> &'static RwLock<BTreeMap<String, Maker>> {
    static REGISTRY: RwLock<BTreeMap<String, Maker>> = RwLock::new(BTreeMap::new());
    &REGISTRY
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

fn registered(name: &str) -> bool {
    lookup(name).is_some()
}

fn lookup(name: &str) -> Option<Maker> {
    registry()
        .read()
        .unwrap_or_else(|e| e.into_inner())
        .get(name)
        .copied()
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
    }
}
