//! The zenoh driver of a node: sessions, publishers and subscribers, the wall clock
//! (scaled by `[network] time_scale`, from a shared start time), the tick loop, the
//! faults, the node's log and its live status.
//!
//! The folder: `session` (zenoh configurations, matching, the start, the clock), `inbox`
//! (a layer node's receiving side, the outbox's faults), `layer` (the layer node's tick
//! loop), `attacker` (the attacker of one node per layer), `files` (logs, final figures,
//! status).

mod attacker;
mod files;
mod inbox;
mod layer;
mod session;
#[cfg(test)]
mod tests;

pub(crate) use attacker::attack_try;
pub use files::{diverged, NodeFinal, Status};
pub(crate) use files::{last_row, publish_status, read_rows, row, Log};
pub(crate) use inbox::{outbox, Outbox};
pub use inbox::{Inbox, Src};
pub use layer::run_node;
pub(crate) use session::{agree, wait_matched, zerr, zerr_owned};
pub use session::{check_start, without_source_paths, StartAuth, MAX_START_AHEAD_S};
pub use session::{
    fits_in_a_message, hub_config, node_config, wait_peers, zenoh_config, Clock, NodeSpec, Role,
    Start, MAX_VALUES,
};
