//! The live view: what `auxlayer net` shows while it runs and `auxlayer watch` shows of
//! a deployment. It reads only the nodes' status messages (`auxlayer/<run>/status/*`).

use crate::error::{NetError, Result};
use crate::runtime::Status;
use std::collections::BTreeMap;
use std::time::Instant;

/// The most nodes a live view keeps by default (`auxlayer watch`, which does not know
/// the deployment's size): status messages of further names are counted, not kept.
pub const MAX_NODES: usize = 20_000;

/// The latest status of every node, and the message rates. Status messages are not
/// authenticated: the view keeps only well-formed node names (`physical`, `auxiliary`,
/// `attacker`, `physical-<i>`, `auxiliary-<i>` with `i` from 1 to the limit's agents), at
/// most [`LiveView::limit`] of them, and counts what it ignored, so that an outsider
/// can neither grow it without bound nor write to the terminal through a name.
#[derive(Debug)]
pub struct LiveView {
    nodes: BTreeMap<String, (Status, Instant, f64)>,
    limit: usize,
    agents: Option<usize>,
    /// Status messages ignored: a malformed or unknown node name, or beyond the limit.
    pub ignored: u64,
}

impl Default for LiveView {
    fn default() -> Self {
        LiveView {
            nodes: BTreeMap::new(),
            limit: MAX_NODES,
            agents: None,
            ignored: 0,
        }
    }
}

/// Whether `name` is a node name the view shows (agent numbers up to `agents` when it
/// is known).
pub fn valid_node_name(name: &str, agents: Option<usize>) -> bool {
    match name {
        "physical" | "auxiliary" | "attacker" => true,
        _ => match name.split_once('-') {
            Some(("physical" | "auxiliary", i)) => {
                i.len() <= 9
                    && !i.starts_with('0')
                    && i.bytes().all(|b| b.is_ascii_digit())
                    && i.parse::<usize>()
                        .is_ok_and(|i| i >= 1 && agents.map_or(true, |n| i <= n))
            }
            _ => false,
        },
    }
}

impl LiveView {
    /// The view of a run whose size is known: `agents` per layer (at most `2 agents + 3`
    /// nodes are kept).
    pub fn for_agents(agents: usize) -> Self {
        LiveView {
            limit: 2 * agents + 3,
            agents: Some(agents),
            ..LiveView::default()
        }
    }

    /// The most nodes kept.
    pub fn limit(&self) -> usize {
        self.limit
    }

    /// A status arrived.
    pub fn update(&mut self, s: Status) {
        if !valid_node_name(&s.node, self.agents)
            || (!self.nodes.contains_key(&s.node) && self.nodes.len() >= self.limit)
        {
            self.ignored += 1;
            return;
        }
        let now = Instant::now();
        let rate = match self.nodes.get(&s.node) {
            Some((old, at, rate)) => {
                let dt = now.duration_since(*at).as_secs_f64();
                if dt > 0.05 {
                    (s.sent.saturating_sub(old.sent) + s.delivered.saturating_sub(old.delivered))
                        as f64
                        / dt
                } else {
                    *rate
                }
            }
            None => 0.0,
        };
        self.nodes.insert(s.node.clone(), (s, now, rate));
    }

    /// Whether every layer node said it is done.
    pub fn all_done(&self) -> bool {
        !self.nodes.is_empty()
            && self
                .nodes
                .values()
                .filter(|(s, _, _)| s.node != "attacker")
                .all(|(s, _, _)| s.done)
    }

    /// Whether any status has arrived.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The rows of the view: one per node; with one node per agent (`physical-3`), one
    /// per layer, its agents summed: events, messages/s, delivered and rejected summed,
    /// `t` the slowest agent's, latency p50 the median of the agents' p50 and p99 the
    /// largest p99, `|x0 - x_avg|` from the physical agents' own states.
    fn rows(&self) -> Vec<(Status, f64)> {
        let mut out: Vec<(Status, f64)> = Vec::new();
        let mut agents: BTreeMap<String, Vec<(&Status, f64)>> = BTreeMap::new();
        for (s, _, rate) in self.nodes.values() {
            match s.node.split_once('-') {
                Some((layer, i))
                    if (layer == "physical" || layer == "auxiliary")
                        && i.parse::<u32>().is_ok() =>
                {
                    agents
                        .entry(layer.to_string())
                        .or_default()
                        .push((s, *rate));
                }
                _ => out.push((s.clone(), *rate)),
            }
        }
        for (layer, v) in agents {
            let mut p50: Vec<f64> = v.iter().map(|(s, _)| s.p50_us).collect();
            p50.sort_by(f64::total_cmp);
            let states: Vec<f64> = v.iter().filter_map(|(s, _)| s.state).collect();
            let leader = v.iter().find_map(|(s, _)| s.leader);
            let err = match (leader, states.is_empty()) {
                (Some(x0), false) => {
                    Some((x0 - states.iter().sum::<f64>() / states.len() as f64).abs())
                }
                _ => None,
            };
            let agg = Status {
                node: format!("{layer} ({})", v.len()),
                t: v.iter().map(|(s, _)| s.t).fold(f64::INFINITY, f64::min),
                t_end: v[0].0.t_end,
                events: v.iter().map(|(s, _)| s.events).sum(),
                sent: v.iter().map(|(s, _)| s.sent).sum(),
                delivered: v.iter().map(|(s, _)| s.delivered).sum(),
                rejected: v.iter().map(|(s, _)| s.rejected).sum(),
                p50_us: p50[p50.len() / 2],
                p99_us: v.iter().map(|(s, _)| s.p99_us).fold(0.0, f64::max),
                consensus_error: err,
                done: v.iter().all(|(s, _)| s.done),
                ..Status::default()
            };
            out.push((agg, v.iter().map(|(_, r)| r).sum()));
        }
        out
    }

    /// The view as lines of text.
    pub fn render(&self) -> Vec<String> {
        let mut out = vec![format!(
            "{:<16} {:>8} {:>7} {:>9} {:>9} {:>8} {:>8} {:>8} {:>10}",
            "node",
            "t (s)",
            "events",
            "msg/s",
            "delivered",
            "rejected",
            "p50 us",
            "p99 us",
            "|x0-xavg|"
        )];
        for (s, rate) in self.rows() {
            out.push(format!(
                "{:<16} {:>8.2} {:>7} {:>9.0} {:>9} {:>8} {:>8.0} {:>8.0} {:>10}",
                s.node,
                s.t,
                if s.node == "attacker" {
                    format!("({})", s.tampered)
                } else {
                    s.events.to_string()
                },
                rate,
                s.delivered,
                s.rejected,
                s.p50_us,
                s.p99_us,
                s.consensus_error.map_or("".into(), |e| format!("{e:.4}")),
            ));
        }
        if self.ignored > 0 {
            out.push(format!(
                "({} status messages ignored: malformed or unknown node names, or more nodes than {})",
                self.ignored, self.limit
            ));
        }
        out
    }
}

/// Subscribes (never publishes) to the status of run `run` (`*`: any) through
/// `connect`, and calls `show` with the view about twice a second, until every layer
/// node is done or `duration` seconds have passed. Returns the last view.
pub fn watch(
    connect: &[String],
    run: &str,
    duration: Option<f64>,
    show: &mut dyn FnMut(&[String]),
) -> Result<Vec<String>> {
    watch_feed(connect, run, duration, show, None)
}

/// [`watch`], and with `feed` the layer nodes' feed (`crate::feed`) handed to it as it
/// arrives.
pub fn watch_feed(
    connect: &[String],
    run: &str,
    duration: Option<f64>,
    show: &mut dyn FnMut(&[String]),
    feed: Option<crate::feed::FeedSink>,
) -> Result<Vec<String>> {
    use std::sync::mpsc;
    use std::time::Duration;
    use zenoh::Wait;
    let cfg = crate::runtime::zenoh_config("client", &[], connect)?;
    let session = zenoh::open(cfg)
        .wait()
        .map_err(NetError::zenoh(format!("connecting to {connect:?}")))?;
    let (tx, rx) = mpsc::channel::<Status>();
    let sub = session
        .declare_subscriber(format!("auxlayer/{run}/status/*"))
        .callback(move |s| {
            if let Ok(st) = serde_json::from_slice::<Status>(&s.payload().to_bytes()) {
                let _ = tx.send(st);
            }
        })
        .wait()
        .map_err(|e| NetError::Config(format!("subscribing: {e}")))?;
    let _feed_sub = match &feed {
        Some(sink) => Some(crate::feed::subscribe(
            &session,
            format!("auxlayer/{run}/feed/*"),
            sink,
        )?),
        None => None,
    };
    let t0 = Instant::now();
    let mut view = LiveView::default();
    let mut last = Instant::now();
    loop {
        if let Ok(s) = rx.recv_timeout(Duration::from_millis(100)) {
            view.update(s);
        }
        if last.elapsed() > Duration::from_millis(500) && !view.is_empty() {
            last = Instant::now();
            show(&view.render());
        }
        if view.all_done() || duration.is_some_and(|d| t0.elapsed().as_secs_f64() > d) {
            break;
        }
    }
    drop(sub);
    let _ = session.close().wait();
    Ok(view.render())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status(node: &str) -> Status {
        Status {
            node: node.into(),
            ..Status::default()
        }
    }

    /// 300,000 made-up names grew `net`'s view from 16 to 196 MB; a name with escape
    /// codes reached the terminal raw. Both are ignored and counted now.
    #[test]
    fn made_up_node_names_are_ignored_and_counted() {
        let mut v = LiveView::for_agents(3);
        for n in [
            "physical",
            "auxiliary",
            "attacker",
            "physical-1",
            "auxiliary-3",
        ] {
            v.update(status(n));
        }
        for n in [
            "physical-4",
            "physical-0",
            "physical-01",
            "\x1b[2Jphysical",
            "physical-1\x1b[31m",
            "router",
            "",
        ] {
            v.update(status(n));
        }
        assert_eq!(v.nodes.len(), 5);
        assert_eq!(v.ignored, 7);
        for i in 0..300_000 {
            v.update(status(&format!("physical-{i}")));
        }
        assert_eq!(
            v.nodes.len(),
            2 * 3 + 3 - 2,
            "within the limit of {}",
            v.limit()
        );
        assert!(v.nodes.len() <= v.limit());
        assert!(v
            .render()
            .last()
            .unwrap()
            .contains("status messages ignored"));
        // Without a known size: valid names up to MAX_NODES.
        let mut w = LiveView::default();
        for i in 1..=(MAX_NODES + 10) {
            w.update(status(&format!("auxiliary-{i}")));
        }
        assert_eq!(w.nodes.len(), MAX_NODES);
        assert_eq!(w.ignored, 10);
    }
}
