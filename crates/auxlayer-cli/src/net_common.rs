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

/// `net`'s options from its arguments, with one node per agent or per layer. Flags that
/// do not go together are a usage error (status 2).
pub(crate) fn net_options(a: &NetArgs, split_agents: bool) -> Result<NetOptions> {
    if a.in_memory.is_some() && !a.restart.is_empty() {
        crate::usage!(
            "--restart {} needs the networked nodes: the in-memory driver (--in-memory) runs every node to the end; drop one of the two flags",
            a.restart[0]
        );
    }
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

/// `net`'s last line on standard output: the run's wall time and its start-up, written
/// by `number` (`wall time 10.33 s (start-up 0.0123 s)`, a start-up under 5 us as `0 s`),
/// where `{:.2}` gave `0.00 s` for a start-up of milliseconds.
pub fn wall_line(wall_s: f64, startup_s: f64) -> String {
    // To whole microseconds first, as the latencies.
    let s = |v: f64| auxlayer::number::number((v * 1e6).round() / 1e6);
    format!("  wall time {} s (start-up {} s)", s(wall_s), s(startup_s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wall_time_line_writes_numbers_as_the_other_lines() {
        assert_eq!(
            wall_line(10.334_567_89, 0.012_345_678),
            "  wall time 10.3346 s (start-up 0.012346 s)"
        );
        assert_eq!(wall_line(0.27, 1e-7), "  wall time 0.27 s (start-up 0 s)");
    }
}
