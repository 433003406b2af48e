//! What the network commands share: the errors of the networked runtime as the command
//! line shows them, `--split`, and `net`'s options.
use crate::cli::NetArgs;
use anyhow::{anyhow, bail, Result};
use auxlayer_net::auth::MasterKey;
use auxlayer_net::net::{parse_restart, NetOptions};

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

/// `net`'s options from its arguments, with one node per agent or per layer.
pub(crate) fn net_options(a: &NetArgs, split_agents: bool) -> Result<NetOptions> {
    Ok(NetOptions {
        listen: a.listen.clone(),
        run: a.run.clone(),
        key: match &a.key {
            Some(p) => Some(MasterKey::read(p).map_err(net_err)?),
            None => None,
        },
        restart: a
            .restart
            .iter()
            .map(|r| parse_restart(r))
            .collect::<Result<_, _>>()
            .map_err(net_err)?,
        out: a.out.clone(),
        live: !a.quiet && !a.json,
        downtime: None,
        split_agents,
        in_memory: a.in_memory,
        feed: None,
    })
}
