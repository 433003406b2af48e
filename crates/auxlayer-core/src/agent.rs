//! Agent identities and layers.

use serde::{Deserialize, Serialize};
use std::fmt;

/// One of the two layers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Layer {
    /// The physical agents; their events send `x` to the auxiliary layer.
    Physical,
    /// The virtual agents; their events send `z` to the physical layer.
    Auxiliary,
}

impl Layer {
    /// Both layers, physical first.
    pub const BOTH: [Layer; 2] = [Layer::Physical, Layer::Auxiliary];

    /// Index 0 (physical) or 1 (auxiliary).
    pub fn index(self) -> usize {
        match self {
            Layer::Physical => 0,
            Layer::Auxiliary => 1,
        }
    }

    /// Lower-case name, as in files and key expressions.
    pub fn name(self) -> &'static str {
        match self {
            Layer::Physical => "physical",
            Layer::Auxiliary => "auxiliary",
        }
    }

    /// The other layer.
    pub fn other(self) -> Layer {
        match self {
            Layer::Physical => Layer::Auxiliary,
            Layer::Auxiliary => Layer::Physical,
        }
    }

    /// The layer named `name` (`"physical"` or `"auxiliary"`).
    pub fn from_name(name: &str) -> Option<Layer> {
        match name {
            "physical" => Some(Layer::Physical),
            "auxiliary" => Some(Layer::Auxiliary),
            _ => None,
        }
    }
}

impl fmt::Display for Layer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An agent of a layer, 1-based as every file, message and printout shows it. Agent `i`
/// of the physical layer and agent `i` of the auxiliary layer are partners (the virtual
/// agent of follower `i`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct AgentId(u32);

impl AgentId {
    /// The agent numbered `one_based` (>= 1).
    ///
    /// # Panics
    /// When `one_based` is 0 (validated inputs never are).
    pub fn new(one_based: u32) -> Self {
        assert!(one_based >= 1, "agents are numbered from 1");
        AgentId(one_based)
    }

    /// The agent at 0-based index `i` of a state vector.
    pub fn from_index(i: usize) -> Self {
        AgentId(u32::try_from(i + 1).expect("fewer than 2^32 agents"))
    }

    /// The 0-based index into state vectors.
    pub fn index(self) -> usize {
        self.0 as usize - 1
    }

    /// The 1-based number.
    pub fn get(self) -> u32 {
        self.0
    }
}

impl fmt::Display for AgentId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agent_ids_are_one_based() {
        let a = AgentId::from_index(0);
        assert_eq!(a.get(), 1);
        assert_eq!(a.index(), 0);
        assert_eq!(a.to_string(), "1");
        assert_eq!(AgentId::new(7).index(), 6);
    }

    #[test]
    fn layers_name_and_swap() {
        assert_eq!(Layer::from_name("auxiliary"), Some(Layer::Auxiliary));
        assert_eq!(Layer::Physical.other(), Layer::Auxiliary);
        assert_eq!(Layer::from_name("x"), None);
    }
}
