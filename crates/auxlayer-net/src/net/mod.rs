//! `auxlayer net`: every node of a run on loopback in one command. An in-process zenoh
//! router listens on `tcp/127.0.0.1:<free port>` (or `--listen`); each node is a thread
//! with its own session: with one node per layer a peer that the router introduces to
//! the other nodes (they then connect to each other directly), with `--split agents` a
//! client of the router. The nodes agree on a start time, run, and write their logs;
//! then the logs are merged into the outputs of `auxlayer run`, with `network` and
//! `prediction` in `summary.json`.
//!
//! The folder: [`options`](self) (what `auxlayer net` takes and returns), `run` (what
//! every run does before and after its nodes), `nodes` (the node threads: one start
//! time, restarts, the live view, the probe), `launch` ([`run_net`], and one node per
//! layer), `agents` (one node per agent, on zenoh or in memory), `merge` (the nodes'
//! logs into a run), `logs` (hand-run nodes' logs into the outcome of `net`), `summary` (`network`, `prediction`, the outputs), `single` (a
//! single-layer protocol: one node per physical agent, merged into its run).

mod agents;
mod launch;
mod logs;
mod merge;
mod nodes;
mod options;
mod run;
mod single;
mod summary;
#[cfg(test)]
mod tests;

pub use launch::run_net;
pub use logs::merge_logs;
pub use merge::{merge, merge_agents};
pub use options::{
    free_port, has_attacker, parse_restart, NetOptions, NetOutcome, OutLock, SentEvent,
};
pub use single::{
    merge_single, run_net_single, single_prediction_overrides, write_single_outputs,
    SingleNetOutcome,
};
pub use summary::{node_timing_warning, nodes_method, prediction_overrides, write_outputs};
