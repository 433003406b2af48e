//! # auxlayer
//!
//! Resilient leader-follower consensus of multi-agent systems under false-data-injection
//! attacks, with an auxiliary layer of virtual agents and event-triggered communication
//! between the layers (Purohit and Jain, "On Event-Triggered Resilient Consensus Using
//! Auxiliary Layer").
//!
//! The pieces, each small and separate:
//! - the model: [`graph`], [`design`], [`attack`], [`dynamics`], assembled in [`model`];
//! - the trigger policies: [`trigger`] (pure functions of state and parameters);
//! - the integrators: [`integrate`] (Dormand-Prince 5(4) with dense output and exact
//!   root isolation) and the forward Euler of the paper, driven by [`sim`];
//! - the scenario format and its one-time validation: [`scenario`];
//! - the theory beside the observation: [`theory`] and [`metrics`].
#![warn(missing_docs)]
// `!(v > 0.0)` is how the validation rejects NaN along with non-positive values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod attack;
pub mod design;
pub mod dynamics;
pub mod error;
pub mod graph;
pub mod integrate;
pub mod linalg;
pub mod metrics;
pub mod model;
pub mod output;
pub use auxlayer_core::rng;
pub mod robot;
pub mod scenario;
pub mod sim;
pub mod theory;
pub mod trigger;

pub use error::{Error, Result};
pub use scenario::{Scenario, ScenarioFile};
pub use sim::{simulate, simulate_with, Run};
