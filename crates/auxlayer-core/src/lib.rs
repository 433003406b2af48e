//! # auxlayer-core
//!
//! The sans-IO core of auxlayer: what an agent of either layer is, what it sends, when it
//! sends, and how it moves, with no clock, no sockets, no files and no dense matrices.
//! The simulator drives every agent with exactly located event times; a networked node
//! drives one agent (or one layer) with a wall clock and a middleware; the Python package
//! drives the simulator. All of them call the code here, so the rule that decides when an
//! agent sends is the same everywhere.
//!
//! - [`agent`]: [`AgentId`] (1-based wherever a user sees it) and [`Layer`];
//! - [`sample`]: a [`Sample`], what one sender transmits (who, layer, sequence number,
//!   sample time, values);
//! - [`rule`]: [`EventRule`], the paper's triggers (`continuous`, `periodic`, `static`,
//!   `dynamic`) and the per-agent `distributed` rule, evaluated on [`Measures`] of what
//!   one agent or one layer can see; [`Sender`], the sending side's state machine;
//! - [`sparse`]: compressed sparse rows ([`Csr`]), the only matrix type here;
//! - [`law`]: the consensus law of both layers ([`ConsensusLaw`]) as sparse rows, per
//!   agent and for a whole layer, with held inputs updated in O(degree) per sample;
//! - [`number`]: the one way a number is written for a reader (six significant digits,
//!   powers of ten outside `1e-3..1e4`), in terminal output, figures and tables alike;
//! - [`rng`]: the seeded generator (SplitMix64) behind every random choice;
//! - [`transport`]: [`Transport`] (send a sample; receive the samples due by a time) with
//!   in-process delivery and decorators for delay, seeded loss and the FDI attack.
#![warn(missing_docs)]

pub mod agent;
pub mod law;
pub mod number;
pub mod protocol;
pub mod rng;
pub mod rule;
pub mod sample;
pub mod sparse;
pub mod transport;

pub use agent::{AgentId, Layer};
pub use law::ConsensusLaw;
pub use protocol::{Auxiliary, Broadcast, Follower, Plain, Protocol, Received, WMsr};
pub use rule::{Check, EventRule, Measures, RuleKind, Scope, Sender, SIMULTANEOUS};
pub use sample::{Sample, Source};
pub use sparse::Csr;
pub use transport::{Delayed, Fdi, InProcess, Lossy, Transport, TransportStats};
