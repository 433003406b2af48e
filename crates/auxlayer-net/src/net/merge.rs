//! The nodes' logs merged into a [`Run`]: rows joined on the tick, events with their
//! sender, the termination from the nodes' finals.

use super::options::*;
use crate::error::{NetError, Result};
use crate::runtime::NodeFinal;
use auxlayer::sim::{Event, Observed, Run, Stats, Termination, Trajectory};
use auxlayer_core::Layer;
use std::path::Path;

pub(super) fn read_csv(path: &Path) -> Result<Vec<Vec<f64>>> {
    let text = std::fs::read_to_string(path).map_err(NetError::io("read", &path))?;
    Ok(text
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .filter_map(|l| {
            l.split(',')
                .map(|v| v.parse().ok())
                .collect::<Option<Vec<f64>>>()
        })
        .collect())
}

pub(super) fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(NetError::io("read", &path))?;
    serde_json::from_str(&text).map_err(|e| NetError::Format(format!("{}: {e}", path.display())))
}

/// Merges the nodes' logs in `log_dir` into a [`Run`] (rows joined on the tick; a node
/// that was down holds its last row) and the list of events with their senders.
pub fn merge(sc: &auxlayer::Scenario, log_dir: &Path, tick: f64) -> Result<(Run, Vec<SentEvent>)> {
    let n = sc.agents();
    let p_rows = read_csv(&log_dir.join("physical/samples.csv"))?;
    let a_rows = read_csv(&log_dir.join("auxiliary/samples.csv"))?;
    let pf: NodeFinal = read_json(&log_dir.join("physical/final.json"))?;
    let af: NodeFinal = read_json(&log_dir.join("auxiliary/final.json"))?;
    let idx = |t: f64| (t / tick).round() as i64;
    // A per-agent rule: each agent's internal variable, events and counts.
    let per_agent = sc.trigger.is_per_agent();
    let m = if per_agent { n } else { 1 };
    let nu0 = if per_agent {
        sc.internal_initial().1
    } else {
        sc.nu0
    };
    let mut traj = Trajectory {
        columns: auxlayer::sim::Columns {
            agents: (0..n).collect(),
            internal: m,
            extra: sc.dynamics.extra_dim(),
            all: true,
        },
        ..Trajectory::default()
    };
    let mut ai = 0usize;
    for r in &p_rows {
        let k = idx(r[0]);
        while ai + 1 < a_rows.len() && idx(a_rows[ai + 1][0]) <= k {
            ai += 1;
        }
        let a = a_rows.get(ai).filter(|a| idx(a[0]) <= k);
        let mut y = r[1..1 + n].to_vec();
        match a {
            Some(a) => y.extend_from_slice(&a[1..1 + n]),
            None => y.extend_from_slice(&sc.initial_z),
        }
        y.extend_from_slice(&r[1 + n..1 + n + m]);
        match a {
            Some(a) => y.extend_from_slice(&a[1 + n..1 + n + m]),
            None => y.extend(std::iter::repeat(nu0).take(m)),
        }
        y.extend_from_slice(&r[1 + 2 * n + m..r.len() - 1]);
        if traj.t.last().is_some_and(|t| *t >= r[0]) {
            continue;
        }
        traj.t.push(r[0]);
        traj.y.push(&y);
        traj.d_norm.push(r[r.len() - 1]);
    }
    let mut events = Vec::new();
    for layer in Layer::BOTH {
        for e in read_csv(&log_dir.join(format!("{}/events.csv", layer.name())))? {
            // Layer-wide: `t,seq,v...`; per agent: `t,agent,seq,value`.
            let (agent, seq) = if per_agent {
                (e[1] as u32, e[2])
            } else {
                (0, e[1])
            };
            if seq > 0.0 {
                events.push((e[0], layer, agent, seq as u64));
            }
        }
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    // Per sender (the layer, or each agent): count and smallest interval.
    let mut count: [Vec<u64>; 2] = [vec![0; m], vec![0; m]];
    let mut min_interval: [Vec<f64>; 2] = [vec![f64::INFINITY; m], vec![f64::INFINITY; m]];
    let mut last_t: [Vec<f64>; 2] = [vec![0.0; m], vec![0.0; m]];
    for e in &events {
        let (l, k) = (e.1.index(), (e.2 as usize).saturating_sub(1));
        if k < m {
            count[l][k] += 1;
            min_interval[l][k] = min_interval[l][k].min(e.0 - last_t[l][k]);
            last_t[l][k] = e.0;
        }
    }
    let completed = pf.completed && af.completed;
    let t_final = traj.t.last().copied().unwrap_or(0.0);
    let y_final = traj.y.last().map(<[f64]>::to_vec).unwrap_or_default();
    let run = Run {
        trajectory: traj,
        events: events
            .iter()
            .map(|e| Event {
                t: e.0,
                layer: e.1,
                agent: (e.2 > 0).then(|| auxlayer_core::AgentId::new(e.2)),
            })
            .collect(),
        senders: auxlayer::sim::SenderStats {
            count,
            min_interval,
        },
        stats: Stats::default(),
        observed: Observed {
            max_dx: pf.max_rate,
            max_dz: af.max_rate,
            max_d_norm: pf.max_d_norm,
            min_internal: pf.min_internal.min(af.min_internal),
            max_abs_u: if pf.max_abs_u.len() == n {
                pf.max_abs_u.clone()
            } else {
                vec![0.0; n]
            },
            saturated_time: vec![0.0; n],
            max_rate: Default::default(),
        },
        termination: termination_of(sc, [&pf, &af], completed, t_final),
        t_final,
        y_final,
    };
    Ok((run, events))
}

/// The termination of a merged run from its nodes' finals: a node that stopped on a
/// diverging state makes the run diverged there; one that stopped otherwise, stopped.
pub(super) fn termination_of<'a>(
    sc: &auxlayer::Scenario,
    finals: impl IntoIterator<Item = &'a NodeFinal>,
    completed: bool,
    t_final: f64,
) -> Termination {
    let first = finals
        .into_iter()
        .filter_map(|f| f.diverged)
        .min_by(|a, b| a[0].total_cmp(&b[0]));
    match first {
        Some([t, magnitude]) => Termination::Diverged {
            t,
            magnitude,
            limit: sc.solver.divergence_limit,
        },
        None if completed => Termination::Completed,
        None => Termination::NodeStopped { t: t_final },
    }
}

/// Merges the agent nodes' logs of `--split agents` (`<log_dir>/<layer>-<i>/`) into a
/// [`Run`]: rows joined on the tick (every agent records on the same grid), events with
/// their agent, per-agent counts and smallest intervals. `max ||x'||` and `max ||d||`
/// are bounded above by the agents' own maxima (`sqrt(sum_i max |x_i'|^2)`): no node sees
/// the whole layer at one instant.
pub fn merge_agents(
    sc: &auxlayer::Scenario,
    log_dir: &Path,
    tick: f64,
) -> Result<(Run, Vec<SentEvent>)> {
    use crate::split::agent_name;
    use auxlayer_core::AgentId;
    let n = sc.agents();
    let mut rows: [Vec<Vec<Vec<f64>>>; 2] = [Vec::new(), Vec::new()];
    let mut fins: [Vec<NodeFinal>; 2] = [Vec::new(), Vec::new()];
    let mut events = Vec::new();
    let mut count: [Vec<u64>; 2] = [vec![0; n], vec![0; n]];
    let mut min_interval: [Vec<f64>; 2] = [vec![f64::INFINITY; n], vec![f64::INFINITY; n]];
    for layer in Layer::BOTH {
        let li = layer.index();
        for i in 0..n {
            let dir = log_dir.join(agent_name(layer, i));
            rows[li].push(read_csv(&dir.join("samples.csv"))?);
            fins[li].push(read_json(&dir.join("final.json"))?);
            let mut last = 0.0;
            for e in read_csv(&dir.join("events.csv"))? {
                if e[1] > 0.0 {
                    events.push((e[0], layer, i as u32 + 1, e[1] as u64));
                    count[li][i] += 1;
                    min_interval[li][i] = min_interval[li][i].min(e[0] - last);
                    last = e[0];
                }
            }
        }
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let idx = |t: f64| (t / tick).round() as i64;
    let (eta0, nu0) = if sc.trigger.is_per_agent() {
        sc.internal_initial()
    } else {
        (sc.eta0, sc.nu0)
    };
    let mut traj = Trajectory {
        columns: auxlayer::sim::Columns {
            agents: (0..n).collect(),
            internal: n,
            extra: 0,
            all: true,
        },
        ..Trajectory::default()
    };
    let mut ptr = [vec![0usize; n], vec![0usize; n]];
    let grid: Vec<f64> = rows[0]
        .first()
        .map_or(Vec::new(), |r| r.iter().map(|r| r[0]).collect());
    for &t in &grid {
        let k = idx(t);
        let mut y = vec![0.0; 4 * n];
        let mut d2 = 0.0;
        for layer in Layer::BOTH {
            let li = layer.index();
            let init = match layer {
                Layer::Physical => (&sc.initial_x, eta0),
                Layer::Auxiliary => (&sc.initial_z, nu0),
            };
            for i in 0..n {
                let r = &rows[li][i];
                let p = &mut ptr[li][i];
                while *p + 1 < r.len() && idx(r[*p + 1][0]) <= k {
                    *p += 1;
                }
                let (s, w, d) = match r.get(*p).filter(|r| idx(r[0]) <= k) {
                    Some(r) => (r[1], r[2], r[3]),
                    None => (init.0[i], init.1, 0.0),
                };
                y[li * n + i] = s;
                y[2 * n + li * n + i] = w;
                if layer == Layer::Physical {
                    d2 += d * d;
                }
            }
        }
        traj.t.push(t);
        traj.y.push(&y);
        traj.d_norm.push(d2.sqrt());
    }
    let completed = fins.iter().flatten().all(|f| f.completed);
    let t_final = traj.t.last().copied().unwrap_or(0.0);
    let y_final = traj.y.last().map(<[f64]>::to_vec).unwrap_or_default();
    let rss = |v: &[NodeFinal], f: fn(&NodeFinal) -> f64| {
        v.iter().map(|x| f(x) * f(x)).sum::<f64>().sqrt()
    };
    let run = Run {
        trajectory: traj,
        events: events
            .iter()
            .map(|e| Event {
                t: e.0,
                layer: e.1,
                agent: Some(AgentId::new(e.2)),
            })
            .collect(),
        senders: auxlayer::sim::SenderStats {
            count,
            min_interval,
        },
        stats: Stats::default(),
        observed: Observed {
            max_dx: rss(&fins[0], |f| f.max_rate),
            max_dz: rss(&fins[1], |f| f.max_rate),
            max_d_norm: rss(&fins[0], |f| f.max_d_norm),
            min_internal: fins
                .iter()
                .flatten()
                .map(|f| f.min_internal)
                .fold(f64::INFINITY, f64::min),
            max_abs_u: fins[0]
                .iter()
                .map(|f| f.max_abs_u.first().copied().unwrap_or(0.0))
                .collect(),
            saturated_time: vec![0.0; n],
            max_rate: [
                fins[0].iter().map(|f| f.max_rate).collect(),
                fins[1].iter().map(|f| f.max_rate).collect(),
            ],
        },
        termination: termination_of(sc, fins.iter().flatten(), completed, t_final),
        t_final,
        y_final,
    };
    Ok((run, events))
}
