//! What the network commands share: the errors of the networked runtime as the command
//! line shows them, and `--split`.
use anyhow::{anyhow, bail, Result};

pub(crate) fn split_agents(s: &str) -> Result<bool> {
    match s {
        "agents" => Ok(true),
        "layers" => Ok(false),
        other => bail!("--split {other:?}: expected \"agents\" or \"layers\""),
    }
}

/// An error of the networked runtime, without the source locations zenoh puts in its
/// messages.
pub(crate) fn net_err(e: auxlayer_net::NetError) -> anyhow::Error {
    anyhow!(auxlayer_net::runtime::without_source_paths(&e.to_string()))
}
