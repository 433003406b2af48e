//! # auxlayer-net
//!
//! The two layers of auxlayer as networked processes on zenoh: event-triggered messages
//! between the layers, authenticated auxiliary and inter-layer links, an FDI attacker
//! that relays the physical links, seeded faults, node restarts and a live view.
//!
//! - [`wire`]: the message format and the key expressions (`docs/NETWORK.md`);
//! - [`auth`]: HMAC-SHA256 per directed link, the replay window, the staleness bound;
//! - [`config`]: the `[network]` section of a scenario file;
//! - [`node`]: the nodes' state machines over the agent core (sans-IO);
//! - [`agent`]: one agent as a node (`--split agents`), sans-IO;
//! - [`agent_port`]: an agent node's acceptance, sending and logging, sans-IO;
//! - [`split`]: the zenoh driver of the agent nodes and of the per-link attacker;
//! - [`feed`]: a layer node's rows and events for the live viewers (Foxglove);
//! - [`ros2`]: the same as ROS 2 topics over rmw_zenoh (`--ros2`);
//! - [`robots`]: external robots' reports and commands (`--robots external`), sans-IO;
//! - [`probe`]: the bare-zenoh latency baseline measured beside a run;
//! - [`memory`]: the in-memory driver of the agent nodes (virtual time, deterministic).
#![warn(missing_docs)]

pub mod agent;
pub mod agent_port;
pub mod auth;
pub mod config;
pub mod feed;
pub mod live;
pub mod memory;
pub mod net;
pub mod node;
pub mod probe;
pub mod robots;
pub mod ros2;
pub mod ros2_robots;
pub mod runtime;
pub mod split;
pub mod stats;
pub mod wire;
