//! What a sender transmits.

use crate::agent::{AgentId, Layer};
use serde::{Deserialize, Serialize};

/// Who sent a sample: one agent, or a whole layer (the paper's layer-wide rules send the
/// layer's state vector at once).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Source {
    /// One agent; the sample carries that agent's value.
    Agent(AgentId),
    /// A whole layer; the sample carries one value per agent.
    Layer,
}

impl Source {
    /// The agent, for a per-agent sample.
    pub fn agent(self) -> Option<AgentId> {
        match self {
            Source::Agent(a) => Some(a),
            Source::Layer => None,
        }
    }
}

/// One transmission: the sender, its layer, its sequence number (1, 2, ... per sender;
/// the initial sample at `t = 0` is number 0), the time the value was taken, and the
/// value(s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// The sender.
    pub from: Source,
    /// The sender's layer.
    pub layer: Layer,
    /// Sequence number of this sender.
    pub seq: u64,
    /// When the value was taken, seconds of the run's clock.
    pub t: f64,
    /// One value (per-agent sample) or one per agent (layer-wide sample).
    pub values: Vec<f64>,
}

impl Sample {
    /// Writes this sample into `held` (the receiver's copy of the sender layer's state):
    /// one component for a per-agent sample, all of them for a layer-wide one. Returns
    /// the indices written and their previous values, through `changed`.
    pub fn apply_to(&self, held: &mut [f64], changed: &mut Vec<(usize, f64)>) {
        changed.clear();
        match self.from {
            Source::Agent(a) => {
                let i = a.index();
                changed.push((i, held[i]));
                held[i] = self.values[0];
            }
            Source::Layer => {
                for (i, (h, v)) in held.iter_mut().zip(&self.values).enumerate() {
                    changed.push((i, *h));
                    *h = *v;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_per_agent_sample_changes_one_component() {
        let s = Sample {
            from: Source::Agent(AgentId::new(2)),
            layer: Layer::Physical,
            seq: 3,
            t: 0.5,
            values: vec![9.0],
        };
        let mut held = vec![1.0, 2.0, 3.0];
        let mut changed = Vec::new();
        s.apply_to(&mut held, &mut changed);
        assert_eq!(held, vec![1.0, 9.0, 3.0]);
        assert_eq!(changed, vec![(1, 2.0)]);
    }

    #[test]
    fn a_layer_sample_changes_all() {
        let s = Sample {
            from: Source::Layer,
            layer: Layer::Auxiliary,
            seq: 1,
            t: 0.5,
            values: vec![7.0, 8.0],
        };
        let mut held = vec![1.0, 2.0];
        let mut changed = Vec::new();
        s.apply_to(&mut held, &mut changed);
        assert_eq!(held, vec![7.0, 8.0]);
        assert_eq!(changed.len(), 2);
    }
}
