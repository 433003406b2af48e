//! The zenoh side of every node: sessions, publishers and subscribers, the wall clock
//! (scaled by `[network] time_scale`, from a shared start time), the tick loop, the log
//! files and the live status. One driver ([`drive`]) runs every node's [`Port`]
//! (`crate::port`): a layer node, an agent node, either attacker.
//!
//! The folder: `session` (zenoh configurations, matching, the start), `driver` (the
//! one driver), `node` (a node of one node per layer), `files` (log files, status), `lives` (what one life of a node leaves
//! for the next).
//!
//! [`Port`]: crate::port::Port

mod driver;
mod files;
mod lives;
mod node;
mod session;
#[cfg(test)]
mod tests;

pub use crate::error::without_source_paths;
pub use crate::port::{Clock, Role};
pub use crate::record::{diverged, NodeFinal, Status};
pub use driver::{drive, Drive};
pub(crate) use files::Log;
pub(crate) use lives::write_finals;
pub use lives::{Resumption, StartFile};
pub use node::run_node;
pub use session::{check_start, StartAuth, MAX_START_AHEAD_S};
pub use session::{
    fits_in_a_message, hub_config, node_config, open_session, wait_peers, zenoh_config, NodeSpec,
    Start, CONNECT_RETRY_S, MAX_VALUES, STATUS_INGRESS_HZ, STATUS_SPACING,
};
