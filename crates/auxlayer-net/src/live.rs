//! The live view: what `auxlayer net` shows while it runs and `auxlayer watch` shows of
//! a deployment. It reads only the nodes' status messages (`auxlayer/<run>/status/*`).

use crate::error::{NetError, Result};
use crate::runtime::Status;
use auxlayer::number::number;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// The most nodes a live view keeps by default (`auxlayer watch`, which does not know
/// the deployment's size): status messages of further names are counted, not kept.
pub const MAX_NODES: usize = 20_000;

/// How long (wall time) every layer node must have said it is done at the horizon, with
/// no status contradicting it, before [`watch`] believes the run is done. The nodes put
/// their status every 250 ms of wall time while they run and nothing once done, so a
/// status that still arrives in that time is a node that is not done: a made-up "done"
/// is contradicted within it.
pub const SETTLE: Duration = Duration::from_millis(1500);

/// How long (wall time) [`watch`] goes on without a router before it ends.
pub const ROUTER_GONE: Duration = Duration::from_millis(1000);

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
    /// Status messages ignored: a malformed or unknown node name, a name that is not the
    /// one of its key, a time that is not a finite number from 0 up, or beyond the limit.
    pub ignored: u64,
    /// Status messages that contradict an earlier one of the same node: its time going
    /// back by more than a twentieth of the horizon, another horizon, or any status
    /// after its "done" (someone else publishes under its name).
    pub contradictions: u64,
    /// Since when every layer node says it is done at the horizon, with nothing
    /// contradicting it since.
    done_since: Option<Instant>,
}

impl Default for LiveView {
    fn default() -> Self {
        LiveView {
            nodes: BTreeMap::new(),
            limit: MAX_NODES,
            agents: None,
            ignored: 0,
            contradictions: 0,
            done_since: None,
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

/// `s` with every control character (escape codes among them) replaced by `?`: what
/// the view writes to a terminal of text it did not make itself.
pub fn printable(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_control() { '?' } else { c })
        .collect()
}

/// A number of the view, written as every command writes its numbers
/// (`auxlayer::number::number`: six significant digits, powers of ten outside 1e-3 to
/// 1e4), so that an outsider's status too shows as a number of bounded width.
fn num(v: f64) -> String {
    number(v)
}

/// A count or a rate of the view (messages a second, microseconds): rounded to a whole
/// number, then as [`num`].
fn whole(v: f64) -> String {
    number(v.round())
}

/// The layer of a node name, and whether it is an agent node (`physical-3`).
fn layer_of(name: &str) -> Option<(&str, bool)> {
    match name {
        "physical" | "auxiliary" => Some((name, false)),
        _ => match name.split_once('-') {
            Some((l @ ("physical" | "auxiliary"), _)) => Some((l, true)),
            _ => None,
        },
    }
}

/// Whether a node's status says it ran to its horizon.
fn at_horizon(s: &Status) -> bool {
    s.done && s.t >= s.t_end * (1.0 - 1e-9) - 1e-9
}

/// The messages a node sent of its own, as its row counts them: a layer node's `sent`
/// (its samples), the attacker's (the link values it relayed); an agent node's events,
/// since its `sent` holds its link messages to its neighbours too, which the rows leave
/// out (after its first sample, put at the start, an agent sends one sample per event).
fn own_sent(s: &Status) -> u64 {
    match layer_of(&s.node) {
        Some((_, true)) => s.events,
        _ => s.sent,
    }
}

/// One row of the view.
struct Row {
    name: String,
    s: Status,
    rate: f64,
    /// Whether the row has latencies: not the attacker (it relays the links and measures
    /// none), nor a layer whose messages no receiver has reported on yet.
    latency: bool,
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
        self.update_at(s, Instant::now());
    }

    /// A status arrived at `now`. A node's `msg/s` is what it sent itself (its
    /// [`own_sent`]) between its last two statuses, over the wall time between them:
    /// not what was delivered to it, which is the other layer's messages.
    fn update_at(&mut self, s: Status, now: Instant) {
        let times_ok = s.t.is_finite() && s.t >= 0.0 && s.t_end.is_finite() && s.t_end > 0.0;
        if !valid_node_name(&s.node, self.agents)
            || !times_ok
            || (!self.nodes.contains_key(&s.node) && self.nodes.len() >= self.limit)
        {
            self.ignored += 1;
            return;
        }
        let rate = match self.nodes.get(&s.node) {
            Some((old, at, rate)) => {
                // A restarted node resumes from its log's last row, a little earlier
                // than its last status: only a larger step back contradicts.
                if old.done || s.t < old.t - 0.05 * old.t_end || s.t_end != old.t_end {
                    self.contradictions += 1;
                    self.done_since = None;
                }
                let dt = now.duration_since(*at).as_secs_f64();
                if dt > 0.05 {
                    own_sent(&s).saturating_sub(own_sent(old)) as f64 / dt
                } else {
                    *rate
                }
            }
            None => 0.0,
        };
        let layer_node = layer_of(&s.node).is_some();
        self.nodes.insert(s.node.clone(), (s, now, rate));
        if layer_node {
            if self.layers_at_horizon() {
                self.done_since.get_or_insert(now);
            } else {
                self.done_since = None;
            }
        }
    }

    /// Whether the statuses say the run is over: both layers are seen (as one node each,
    /// or as agents `1..=n` each, the same `n`), and every one of their nodes says it is
    /// done at its horizon. The attacker's status is not needed.
    pub fn layers_at_horizon(&self) -> bool {
        let mut count: BTreeMap<(&str, bool), usize> = BTreeMap::new();
        let mut all = true;
        for (name, (s, _, _)) in &self.nodes {
            if let Some(k) = layer_of(name) {
                *count.entry(k).or_default() += 1;
                all &= at_horizon(s);
            }
        }
        let shape_ok = match (
            count.get(&("physical", false)),
            count.get(&("auxiliary", false)),
            count.get(&("physical", true)),
            count.get(&("auxiliary", true)),
        ) {
            (Some(_), Some(_), None, None) => true,
            (None, None, Some(&p), Some(&a)) => {
                // Agent numbers are checked from 1 when kept: `n` names of a layer that
                // are all at most `n` are 1..=n.
                let top = |layer: &str| {
                    self.nodes
                        .keys()
                        .filter_map(|k| k.strip_prefix(layer)?.strip_prefix('-'))
                        .filter_map(|i| i.parse::<usize>().ok())
                        .max()
                        .unwrap_or(0)
                };
                p == a && top("physical") == p && top("auxiliary") == a
            }
            _ => false,
        };
        all && shape_ok
    }

    /// Whether the run is over as far as the view can tell: [`LiveView::layers_at_horizon`]
    /// has held for `settle` with no status contradicting it.
    pub fn done_for(&self, settle: Duration) -> bool {
        self.done_since.is_some_and(|t| t.elapsed() >= settle)
    }

    /// Whether every layer node said it is done (at any time: see
    /// [`LiveView::layers_at_horizon`] for what [`watch`] believes).
    pub fn all_done(&self) -> bool {
        self.layers_at_horizon()
    }

    /// Whether any status has arrived.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The rows of the view. One per node (`physical`, `auxiliary`, `attacker`); with one
    /// node per agent (`physical-3`), one per layer, its agents summed. Every row counts
    /// the messages its layer sent, as `summary.json`'s `network.<layer>` does: `events`
    /// and `msg/s` the layer's own (`msg/s`: its messages sent per second of wall time
    /// over the last status interval, summed over its agents), `delivered`, `rejected` and the latencies those of
    /// its samples where they arrived (the other layer's node; with agent nodes, the
    /// other layer's agents, each sample counted at every agent that uses it). The link
    /// messages are not in the rows (`summary.json`'s `network.links` and
    /// `network.aux_links`). Agent nodes whose status does not tell the two apart (an
    /// older build) count what the layer's agents received, marked so. `t` is the
    /// slowest agent's, `|x0 - x_avg|` from the physical agents' own states.
    fn rows(&self) -> Vec<Row> {
        let mut out: Vec<Row> = Vec::new();
        let mut agents: BTreeMap<String, Vec<(&Status, f64)>> = BTreeMap::new();
        for (s, _, rate) in self.nodes.values() {
            match layer_of(&s.node) {
                Some((layer, true)) => agents
                    .entry(layer.to_string())
                    .or_default()
                    .push((s, *rate)),
                _ => out.push(Row {
                    name: s.node.clone(),
                    s: s.clone(),
                    rate: *rate,
                    latency: false,
                }),
            }
        }
        // One node per layer: what a layer's messages met is in the other node's status.
        let other = |name: &str| match name {
            "physical" => Some("auxiliary"),
            "auxiliary" => Some("physical"),
            _ => None,
        };
        let received: BTreeMap<String, Status> =
            out.iter().map(|r| (r.name.clone(), r.s.clone())).collect();
        for r in &mut out {
            if let Some(o) = other(&r.name) {
                r.latency = received.contains_key(o);
                let rx = received.get(o).cloned().unwrap_or_default();
                r.s.delivered = rx.delivered;
                r.s.rejected = rx.rejected;
                r.s.p50_us = rx.p50_us;
                r.s.p99_us = rx.p99_us;
            }
        }
        // One node per agent: a layer's samples are met at the other layer's agents (of
        // what those received, all but their own layer's link messages).
        let met = |layer: &str| -> (u64, u64, Vec<f64>, f64) {
            let (mut delivered, mut rejected, mut p50, mut p99) = (0, 0, Vec::new(), 0.0f64);
            for (name, v) in &agents {
                if name == layer {
                    continue;
                }
                for (s, _) in v {
                    let l = s.links.unwrap_or_default();
                    delivered += s.delivered.saturating_sub(l.delivered);
                    rejected += s.rejected.saturating_sub(l.rejected);
                    p50.push(s.p50_us);
                    p99 = p99.max(s.p99_us);
                }
            }
            (delivered, rejected, p50, p99)
        };
        let by_sender = agents.values().flatten().all(|(s, _)| s.links.is_some());
        for (layer, v) in &agents {
            let v = v.clone();
            let layer = layer.clone();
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
                node: format!("{layer} ({})*", v.len()),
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
            let mut agg = agg;
            let mut latency = true;
            if by_sender {
                let (delivered, rejected, mut p50, p99) = met(&layer);
                agg.node = format!("{layer} ({})", v.len());
                agg.delivered = delivered;
                agg.rejected = rejected;
                p50.sort_by(f64::total_cmp);
                latency = !p50.is_empty();
                agg.p50_us = p50.get(p50.len() / 2).copied().unwrap_or(0.0);
                agg.p99_us = p99;
            }
            out.push(Row {
                name: agg.node.clone(),
                s: agg,
                rate: v.iter().map(|(_, r)| r).sum(),
                latency,
            });
        }
        out
    }

    /// The notes under the view: what it ignored and what contradicted itself.
    fn notes(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self
            .nodes
            .iter()
            .any(|(k, (s, _, _))| matches!(layer_of(k), Some((_, true))) && s.links.is_none())
        {
            out.push("(* agent nodes: delivered and rejected count what the layer's agents received, the other layer's samples and their own layer's link messages)".into());
        }
        if self.ignored > 0 {
            out.push(format!(
                "({} status messages ignored: malformed or unknown node names, or more nodes than {})",
                self.ignored, self.limit
            ));
        }
        if self.contradictions > 0 {
            out.push(format!(
                "({} status messages contradicted an earlier one of their node (a time going back, or a status after \"done\"): status messages are not authenticated, someone else publishes under a node's name; the rows may show an outsider's numbers)",
                self.contradictions
            ));
        }
        out
    }

    /// The view as lines of text: a table, one row per node or layer.
    pub fn render(&self) -> Vec<String> {
        let mut out = vec![format!(
            "{:<16} {:>8} {:>7} {:>9} {:>9} {:>8} {:>8} {:>8} {:>10}",
            "node (sent by)",
            "t (s)",
            "events",
            "msg/s",
            "delivered",
            "rejected",
            "p50 us",
            "p99 us",
            "|x0-xavg|"
        )];
        for r in self.rows() {
            let s = &r.s;
            out.push(format!(
                "{:<16} {:>8} {:>7} {:>9} {:>9} {:>8} {:>8} {:>8} {:>10}",
                printable(&r.name),
                num(s.t),
                if r.name == "attacker" {
                    format!("({})", s.tampered)
                } else {
                    s.events.to_string()
                },
                whole(r.rate),
                if r.name == "attacker" {
                    "-".into()
                } else {
                    s.delivered.to_string()
                },
                if r.name == "attacker" {
                    "-".into()
                } else {
                    s.rejected.to_string()
                },
                if r.latency {
                    whole(s.p50_us)
                } else {
                    "-".into()
                },
                if r.latency {
                    whole(s.p99_us)
                } else {
                    "-".into()
                },
                s.consensus_error.map_or("".into(), num),
            ));
        }
        out.extend(self.notes());
        out
    }

    /// The view as one line, for a log (standard output not a terminal): each layer's
    /// `t`, events, and its messages delivered and rejected at the other layer (as in
    /// [`LiveView::render`]), `|x0 - x_avg|`, and the attacker's tampered values.
    pub fn log_line(&self, elapsed_s: f64) -> String {
        let mut parts = vec![format!("watch {elapsed_s:6.1} s")];
        for r in self.rows() {
            let s = &r.s;
            let name = printable(&r.name);
            parts.push(if r.name == "attacker" {
                format!("{name} t {} tampered {}", num(s.t), s.tampered)
            } else {
                format!(
                    "{name} t {}{} events {} delivered {} rejected {}{}",
                    num(s.t),
                    if s.done { " done" } else { "" },
                    s.events,
                    s.delivered,
                    s.rejected,
                    s.consensus_error
                        .map_or(String::new(), |e| format!(" |x0-xavg| {}", num(e)))
                )
            });
        }
        if self.ignored + self.contradictions > 0 {
            parts.push(format!(
                "ignored {} contradicted {}",
                self.ignored, self.contradictions
            ));
        }
        parts.join(" | ")
    }
}

/// Why [`watch`] ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Ending {
    /// Every layer node said it was done at its horizon, and nothing contradicted it for
    /// [`SETTLE`] or until the router went.
    Done,
    /// The `duration` asked for passed first.
    Duration,
    /// No router was connected for [`ROUTER_GONE`], before the run was done: the view
    /// is the last one received, not the run's final state.
    RouterGone,
}

/// What [`watch_view`] saw: the last view and why it ended.
#[derive(Debug)]
pub struct Watched {
    /// The last view.
    pub view: LiveView,
    /// Why the watch ended.
    pub ending: Ending,
    /// Wall time from the connection to the end, seconds.
    pub elapsed_s: f64,
}

/// Subscribes (never publishes) to the status of run `run` (`*`: any) through
/// `connect`, and calls `show` with the view about twice a second, until the run is done
/// (see [`Ending`]), `duration` seconds have passed or the router is gone. Returns the
/// last view.
pub fn watch(
    connect: &[String],
    run: &str,
    duration: Option<f64>,
    show: &mut dyn FnMut(&[String]),
) -> Result<Vec<String>> {
    watch_view(connect, run, duration, &mut |v, _| show(&v.render()), None).map(|w| w.view.render())
}

/// [`watch`], with `show` given the view itself and the seconds since the connection,
/// and with `feed` the layer nodes' feed (`crate::feed`) handed to it as it arrives.
///
/// A "done" is believed only from what the view can check, since status messages are
/// not authenticated: every node of both layers says it is done at its horizon and no
/// status contradicts that for [`SETTLE`] (a running node's next status does). Node
/// names are taken only when they are well formed and equal to the last part of their
/// key. Without a router connected for [`ROUTER_GONE`] the watch ends.
pub fn watch_view(
    connect: &[String],
    run: &str,
    duration: Option<f64>,
    show: &mut dyn FnMut(&LiveView, f64),
    feed: Option<crate::feed::FeedSink>,
) -> Result<Watched> {
    use std::sync::mpsc;
    use zenoh::Wait;
    let cfg = crate::runtime::zenoh_config("client", &[], connect)?;
    let session = crate::runtime::open_session(cfg, "watch")?;
    // `None`: a status whose name is not its key's.
    let (tx, rx) = mpsc::channel::<Option<Status>>();
    let sub = session
        .declare_subscriber(format!("auxlayer/{run}/status/*"))
        .callback(move |s| {
            if let Ok(st) = serde_json::from_slice::<Status>(&s.payload().to_bytes()) {
                let named = s.key_expr().as_str().rsplit('/').next() == Some(st.node.as_str());
                let _ = tx.send(named.then_some(st));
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
    let mut router_seen = Instant::now();
    let ending = loop {
        match rx.recv_timeout(Duration::from_millis(100)) {
            Ok(Some(s)) => view.update(s),
            Ok(None) => view.ignored += 1,
            Err(_) => {}
        }
        if last.elapsed() > Duration::from_millis(500) && !view.is_empty() {
            last = Instant::now();
            show(&view, t0.elapsed().as_secs_f64());
        }
        if view.done_for(SETTLE) {
            break Ending::Done;
        }
        if duration.is_some_and(|d| t0.elapsed().as_secs_f64() > d) {
            break Ending::Duration;
        }
        if session.info().routers_zid().wait().next().is_some()
            || session.info().peers_zid().wait().next().is_some()
        {
            router_seen = Instant::now();
        } else if router_seen.elapsed() >= ROUTER_GONE {
            // What arrived before it went is still shown.
            while let Ok(s) = rx.try_recv() {
                match s {
                    Some(s) => view.update(s),
                    None => view.ignored += 1,
                }
            }
            // `auxlayer net` closes its router as soon as its nodes are done: a router
            // gone after every layer node said so is the run's end.
            break if view.done_since.is_some() {
                Ending::Done
            } else {
                Ending::RouterGone
            };
        }
    };
    drop(sub);
    let _ = session.close().wait();
    Ok(Watched {
        view,
        ending,
        elapsed_s: t0.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
#[path = "live_tests.rs"]
mod tests;
