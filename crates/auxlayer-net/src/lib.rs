//! # auxlayer-net
//!
//! The two layers of auxlayer as networked processes on zenoh: event-triggered messages
//! between the layers, authenticated auxiliary and inter-layer links, an FDI attacker
//! that relays the physical links, seeded faults, node restarts and a live view.
//!
//! Without I/O (no clock, socket or file):
//! - [`wire`]: the message format and the key expressions (`docs/NETWORK.md`);
//! - [`auth`]: HMAC-SHA256 per directed link, the replay window, the staleness bound;
//! - [`config`]: the `[network]` section of a scenario file;
//! - [`error`]: [`NetError`], what goes wrong;
//! - [`record`]: what a node reports (final figures, status);
//! - [`stats`]: a node's counters, the tick-lateness counters;
//! - [`node`]: the layer nodes' state machines over the agent core;
//! - [`tamper`]: the attacker's computation: the links it intercepts, what it puts on them;
//! - [`agent`]: one agent as a node (`--split agents`);
//! - [`port`]: what every node is to a driver, the [`port::Port`] trait;
//! - [`inbox`]: a layer node's acceptance of what arrives, the outboxes' faults;
//! - [`layer_port`], [`agent_port`], [`attacker_port`]: the nodes as ports;
//! - [`feed`]: a layer node's rows and events for the live viewers (Foxglove);
//! - [`robots`]: external robots' reports and commands (`--robots external`).
//!
//! Drivers and runs:
//! - [`runtime`]: the one zenoh driver of every port, sessions, the start, log files;
//! - [`split`]: an agent node and the per-link attacker on zenoh (`--split agents`);
//! - [`memory`]: the in-memory driver of the agent nodes (virtual time, deterministic);
//! - [`ros2`], [`ros2_robots`]: a layer node's feed as ROS 2 topics over rmw_zenoh
//!   (`--ros2`), and the external robots' zenoh side;
//! - [`net`]: `auxlayer net`, every node of a run on loopback, merged into a run;
//! - [`probe`]: the bare-zenoh latency baseline measured beside a run;
//! - [`live`]: the live view of `watch` and `net`.
#![warn(missing_docs)]

pub mod agent;
pub mod agent_port;
pub mod attacker_port;
pub mod auth;
pub mod config;
pub mod error;
pub mod feed;
pub mod inbox;
pub mod layer_port;
pub mod live;
pub mod memory;
pub mod net;
pub mod node;
pub mod port;
pub mod probe;
pub mod record;
pub mod robots;
pub mod ros2;
pub mod ros2_robots;
pub mod runtime;
pub mod split;
pub mod stats;
pub mod tamper;
pub mod wire;

pub use error::NetError;
