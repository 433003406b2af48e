//! Validation of the attack kinds given per link that may depend on the past: `replay`,
//! `dos`, `byzantine` and `ramp` (the attacks themselves are in [`crate::attack::link`]).

use super::checks::{finite, non_negative, positive, square_finite, unused};
use super::defaults;
use super::file::{ByzantineAttack, DosAttack, LinkEnds, RampAttack, Receivers, ReplayAttack};
use super::settings::{Method, SolverConfig};
use crate::attack::link::{MAX_TAPE_BYTES, TAPE_BYTES_PER_STEP};
use crate::attack::{Attack, Byzantine, Dos, Ramp, Replay};
use crate::error::{Error, Result};
use crate::graph::Graph;
use crate::number::number;
use crate::rng::hash_uniform;

/// Most senders a replay tape records.
pub const MAX_REPLAY_SENDERS: usize = 4096;

/// The links of `field`, 0-based: each along an edge, at least one.
fn links(field: &str, list: &[LinkEnds], graph: &Graph) -> Result<Vec<(usize, usize)>> {
    let n = graph.len();
    if list.is_empty() {
        return Err(Error::invalid(
            field,
            "[]",
            "at least one link like { from = 1, to = 2 }",
        ));
    }
    let mut out = Vec::with_capacity(list.len());
    for (k, l) in list.iter().enumerate() {
        let key = format!("{field}[{k}]");
        for agent in [l.from, l.to] {
            if agent == 0 || agent > n {
                return Err(Error::AgentOutOfRange {
                    field: key,
                    agent,
                    n,
                });
            }
        }
        if l.from == l.to || !graph.has_edge(l.from - 1, l.to - 1) {
            return Err(Error::invalid(
                key,
                format!("{} -> {}", l.from, l.to),
                "a link along an edge of the physical graph (an attack rides on a communication link)",
            ));
        }
        out.push((l.from - 1, l.to - 1));
    }
    Ok(out)
}

/// Every directed link of the graph, ordered by receiver then sender.
fn every_link(graph: &Graph) -> Vec<(usize, usize)> {
    let mut v: Vec<(usize, usize)> = graph
        .edges()
        .iter()
        .flat_map(|&(a, b)| [(a, b), (b, a)])
        .collect();
    v.sort_by_key(|&(from, to)| (to, from));
    v
}

/// Refuses more than `limit` attack switches over the horizon.
fn switches(key: &str, value: f64, count: f64, t_end: f64, limit: f64) -> Result<()> {
    if count > limit {
        return Err(Error::invalid(
            key,
            number(value),
            format!(
                "at most solver.max_breakpoints = {} attack switches over t_end = {} (this gives {}): a longer period, a shorter horizon, or a larger solver.max_breakpoints",
                number(limit),
                number(t_end),
                number(count)
            ),
        ));
    }
    Ok(())
}

/// `kind = "ramp"`.
pub(super) fn ramp(f: &RampAttack, graph: &Graph) -> Result<Box<dyn Attack>> {
    let slope = square_finite("attack.slope", f.slope)?;
    if slope == 0.0 {
        return Err(Error::invalid(
            "attack.slope",
            "0",
            "a nonzero slope, per second",
        ));
    }
    let cap = square_finite("attack.cap", f.cap)?;
    if cap == 0.0 || cap.signum() != slope.signum() {
        return Err(Error::invalid(
            "attack.cap",
            cap,
            format!("a nonzero cap with the sign of the slope ({slope})"),
        ));
    }
    Ok(Box::new(Ramp {
        links: links("attack.links", &f.links, graph)?,
        slope,
        cap,
    }))
}

/// `kind = "byzantine"`.
pub(super) fn byzantine(f: &ByzantineAttack, graph: &Graph) -> Result<Box<dyn Attack>> {
    let n = graph.len();
    if f.agents.is_empty() {
        return Err(Error::invalid(
            "attack.agents",
            "[]",
            "at least one entry like { agent = 6, to = \"all\", value = 25.0 }",
        ));
    }
    let adj = graph.neighbours();
    // Per compromised agent (0-based), per neighbour: (value, slope) of the last entry.
    let mut sent: std::collections::BTreeMap<usize, Vec<Option<(f64, f64)>>> = Default::default();
    for (k, e) in f.agents.iter().enumerate() {
        let key = format!("attack.agents[{k}]");
        if e.agent == 0 {
            return Err(Error::invalid(
                format!("{key}.agent"),
                0,
                format!("a follower 1..={n}: agent 0 is the leader, whose link is trusted"),
            ));
        }
        if e.agent > n {
            return Err(Error::AgentOutOfRange {
                field: format!("{key}.agent"),
                agent: e.agent,
                n,
            });
        }
        let j = e.agent - 1;
        let value = square_finite(&format!("{key}.value"), e.value)?;
        let slope = square_finite(&format!("{key}.slope"), e.slope)?;
        let receivers: Vec<usize> = match &e.to {
            Receivers::Word(w) if w == "all" => adj[j].clone(),
            Receivers::Word(w) => {
                return Err(Error::invalid(
                    format!("{key}.to"),
                    format!("\"{w}\""),
                    "\"all\" or a list of the agent's neighbours, e.g. [5]",
                ))
            }
            Receivers::List(list) => {
                if list.is_empty() {
                    return Err(Error::invalid(
                        format!("{key}.to"),
                        "[]",
                        "\"all\" or a non-empty list of the agent's neighbours",
                    ));
                }
                let mut v = Vec::with_capacity(list.len());
                for &i in list {
                    if i == 0 || i > n {
                        return Err(Error::AgentOutOfRange {
                            field: format!("{key}.to"),
                            agent: i,
                            n,
                        });
                    }
                    if !adj[j].contains(&(i - 1)) {
                        return Err(Error::invalid(
                            format!("{key}.to"),
                            format!("{} -> {i}", e.agent),
                            "a link along an edge of the physical graph (a neighbour of the compromised agent)",
                        ));
                    }
                    v.push(i - 1);
                }
                v
            }
        };
        let slots = sent.entry(j).or_insert_with(|| vec![None; adj[j].len()]);
        for i in receivers {
            let pos = adj[j].iter().position(|&a| a == i).expect("a neighbour");
            slots[pos] = Some((value, slope));
        }
    }
    let mut out = Byzantine {
        agents: sent.keys().copied().collect(),
        links: Vec::new(),
        value: Vec::new(),
        slope: Vec::new(),
    };
    for (&j, slots) in &sent {
        for (pos, slot) in slots.iter().enumerate() {
            let i = adj[j][pos];
            let Some((value, slope)) = *slot else {
                return Err(Error::invalid(
                    "attack.agents",
                    format!("nothing for the link {} -> {}", j + 1, i + 1),
                    "an entry for every neighbour of a compromised agent (to = \"all\" covers them; a later entry for the same receiver wins)",
                ));
            };
            out.links.push((j, i));
            out.value.push(value);
            out.slope.push(slope);
        }
    }
    Ok(Box::new(out))
}

/// `kind = "dos"`: the windows over `[0, t_end)`.
pub(super) fn dos(
    f: &DosAttack,
    graph: &Graph,
    t_end: f64,
    solver: &SolverConfig,
) -> Result<Box<dyn Attack>> {
    let period = positive("attack.period", f.period)?;
    let frames = t_end / period;
    switches(
        "attack.period",
        period,
        2.0 * frames,
        t_end,
        solver.max_breakpoints,
    )?;
    let links = match &f.links {
        Some(list) => links("attack.links", list, graph)?,
        None => every_link(graph),
    };
    let mut windows = Vec::new();
    match f.max_fraction {
        Some(fraction) => {
            unused(
                "attack.duration",
                f.duration.is_some(),
                "for periodic windows (without max_fraction)",
            )?;
            unused(
                "attack.offset",
                f.offset.is_some(),
                "for periodic windows (without max_fraction)",
            )?;
            let fraction = non_negative("attack.max_fraction", fraction)?;
            if fraction > 1.0 {
                return Err(Error::invalid(
                    "attack.max_fraction",
                    fraction,
                    "a fraction of the time in [0, 1]",
                ));
            }
            let seed = f.seed.unwrap_or(defaults::SEED);
            let mut k = 0u64;
            while (k as f64) * period < t_end {
                let frame = k as f64 * period;
                let length = fraction * period * hash_uniform(seed, k, 0);
                let start = frame + (period - length) * hash_uniform(seed, k, 1);
                if length > 0.0 && start + length > start {
                    windows.push((start, start + length));
                }
                k += 1;
            }
        }
        None => {
            unused(
                "attack.seed",
                f.seed.is_some(),
                "for random windows (with max_fraction)",
            )?;
            let duration = f.duration.ok_or_else(|| {
                Error::invalid(
                    "attack.duration",
                    "(missing)",
                    "the length of each window, seconds (or max_fraction for random windows)",
                )
            })?;
            let duration = positive("attack.duration", duration)?;
            if duration > period {
                return Err(Error::invalid(
                    "attack.duration",
                    duration,
                    format!("a window no longer than the period ({period} s)"),
                ));
            }
            let offset = non_negative("attack.offset", f.offset.unwrap_or(defaults::DOS_OFFSET))?;
            let offset = finite("attack.offset", offset)?;
            let mut k = 0u64;
            loop {
                let start = offset + k as f64 * period;
                if start >= t_end {
                    break;
                }
                windows.push((start, start + duration));
                k += 1;
            }
        }
    }
    Ok(Box::new(Dos::new(links, windows)))
}

/// `kind = "replay"`.
pub(super) fn replay(
    f: &ReplayAttack,
    graph: &Graph,
    t_end: f64,
    solver: &SolverConfig,
) -> Result<Box<dyn Attack>> {
    let from = non_negative("attack.record_from", f.record_from)?;
    let to = finite("attack.record_to", f.record_to)?;
    if to <= from {
        return Err(Error::invalid(
            "attack.record_to",
            to,
            format!("a time after record_from = {from}: the recorded window is empty"),
        ));
    }
    let start = finite("attack.start", f.start)?;
    if start < to {
        return Err(Error::invalid(
            "attack.start",
            start,
            format!("a time at or after record_to = {to}: the window is replayed once recorded"),
        ));
    }
    if start >= t_end {
        return Err(Error::invalid(
            "attack.start",
            start,
            format!("a time before t_end = {t_end}"),
        ));
    }
    let len = to - from;
    switches(
        "attack.record_to",
        to,
        (t_end - start) / len,
        t_end,
        solver.max_breakpoints,
    )?;
    let links = links("attack.links", &f.links, graph)?;
    let rp = Replay::new(links, from, to, start, t_end);
    if rp.senders() > MAX_REPLAY_SENDERS {
        return Err(Error::invalid(
            "attack.links",
            format!("{} senders", rp.senders()),
            format!("at most {MAX_REPLAY_SENDERS} distinct senders: the replay tape records each one's values over the recorded window"),
        ));
    }
    if let Method::Euler { dt } = solver.method {
        let bytes = (len / dt + 2.0) * rp.senders() as f64 * TAPE_BYTES_PER_STEP;
        if bytes > MAX_TAPE_BYTES {
            return Err(Error::invalid(
                "attack.record_to",
                to,
                format!(
                    "a recorded window whose tape fits in {} MiB ({} senders x {} steps of dt = {} x {TAPE_BYTES_PER_STEP} bytes = {} bytes): a shorter window, fewer links or a larger dt",
                    MAX_TAPE_BYTES / 1048576.0,
                    rp.senders(),
                    number(len / dt),
                    number(dt),
                    number(bytes)
                ),
            ));
        }
    }
    Ok(Box::new(rp))
}
