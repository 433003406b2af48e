//! The zenoh driver of a layer node: its publishers and subscribers, the tick loop on
//! the wall clock, its log and its status.

use super::attacker::*;
use super::files::*;
use super::inbox::*;
use super::session::*;
use crate::auth::{Endpoint, LinkKey, Receiver};
use crate::feed::{FeedBuffer, Layout};
use crate::node::{ticks_until, LayerNode, NodeSettings};
use crate::stats::NodeStats;
use crate::wire::{now_ns, Envelope, Kind};
use auxlayer::Scenario;
use auxlayer_core::{Layer, Sample, Source, Transport};
use std::path::Path;
use std::sync::mpsc;
use std::sync::Arc;
use std::time::Duration;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

/// The key of the directed link from `(from, agent)` (agent 0: the whole layer) to the
/// other layer's node.
pub(super) fn link_key(spec: &NodeSpec, from: Layer, agent: u32, to: Layer) -> Option<LinkKey> {
    if !spec.net.authenticate {
        return None;
    }
    spec.master.as_ref().map(|m| {
        m.link_key(
            spec.keys.run(),
            Endpoint::new(from, agent),
            Endpoint::new(to, 0),
        )
    })
}

/// The senders of a layer node: agent numbers on the wire (0: the layer, for a
/// layer-wide rule; 1 to n, one per agent, for a per-agent rule).
pub(super) fn sender_numbers(sc: &Scenario) -> Vec<u32> {
    if sc.trigger.is_per_agent() {
        (1..=sc.agents() as u32).collect()
    } else {
        vec![0]
    }
}

/// Runs one node to the end of the run (or to `stop_at`); returns its counters (also
/// written to `<log_dir>/<role>/stats.json`, with those of earlier lives of the node).
pub fn run_node(mut spec: NodeSpec) -> Result<NodeStats, String> {
    let opened = std::time::Instant::now();
    let dir = spec.log_dir.join(spec.role.name());
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    if spec.role == Role::Attacker {
        // The attacker knows the wire and nothing else: it relays the physical links and
        // tries forged and replayed messages, with no key.
        spec.master = None;
    } else if spec.net.authenticate && spec.master.is_none() {
        return Err(format!(
            "the {} node: [network] authenticate = true needs a key (--key FILE, from `auxlayer keygen`)",
            spec.role.name()
        ));
    }
    let session = zenoh::open(spec.zenoh.clone())
        .wait()
        .map_err(zerr("opening the zenoh session"))?;
    // The attacker takes its messages off a channel; a layer node applies them in the
    // subscriber's callback (to its inbox, `slot`).
    let (tx, rx) = mpsc::channel::<(u64, Src, Vec<u8>)>();
    // Before the start a genuine peer sends its initial samples (one per sender) and a
    // few link bundles.
    let max_pending = 4 * spec.scenario.agents() + 64;
    let slot: Shared = Arc::new(std::sync::Mutex::new(Slot::new(max_pending)));
    let mut subs = Vec::new();
    let attacker = spec.role == Role::Attacker;
    let mut subscribe = |key: String, src: fn() -> Src| -> Result<(), String> {
        let tx = tx.clone();
        let slot = slot.clone();
        let s = session
            .declare_subscriber(key.clone())
            .allowed_origin(zenoh::sample::Locality::Remote)
            .callback(move |sample| {
                let arr = now_ns();
                if attacker {
                    let _ = tx.send((arr, src(), sample.payload().to_bytes().into_owned()));
                } else {
                    let bytes = sample.payload().to_bytes();
                    slot.lock().expect("inbox lock").put(arr, src(), &bytes);
                }
            })
            .wait()
            .map_err(zerr("declaring a subscriber"))?;
        subs.push(s);
        Ok(())
    };
    let sc = spec.scenario.clone();
    let relay = spec.role != Role::Attacker
        && spec.net.attack == crate::config::AttackMode::Relay
        && !crate::node::attacked_links(&sc).is_empty();
    fits_in_a_message(&sc, &spec.net)?;
    // With a per-agent rule every agent's samples have their own key (`<layer>/<i>`):
    // the layer nodes and the attacker listen to all of them (`<layer>/*`, which also
    // takes `<layer>/all`).
    let samples_of = |l: Layer| {
        if sc.trigger.is_per_agent() {
            spec.keys.layer_all(l)
        } else {
            spec.keys.sample(l, 0)
        }
    };
    match spec.role {
        Role::Physical => {
            subscribe(samples_of(Layer::Auxiliary), || Src::Event)?;
            if relay {
                subscribe(spec.keys.relay(0, 0), || Src::Links)?;
            }
        }
        Role::Auxiliary => subscribe(samples_of(Layer::Physical), || Src::Event)?,
        Role::Attacker => {
            subscribe(spec.keys.link(0, 0), || Src::Links)?;
            subscribe(samples_of(Layer::Auxiliary), || Src::Event)?;
        }
    }
    drop(tx);
    // Event messages go first (real-time priority); the link bundles, sent at every
    // tick, must not queue in front of them.
    let declare_with = |key: String, priority: Priority| {
        session
            .declare_publisher(key)
            .congestion_control(CongestionControl::Block)
            .priority(priority)
            .express(true)
            .wait()
            .map_err(zerr("declaring a publisher"))
    };
    let declare = |key: String| declare_with(key, Priority::RealTime);
    let status_pub = session
        .declare_publisher(spec.keys.status(spec.role.name()))
        .congestion_control(CongestionControl::Drop)
        .wait()
        .map_err(zerr("declaring the status publisher"))?;
    let feed_pub = session
        .declare_publisher(spec.keys.feed(spec.role.name()))
        .congestion_control(CongestionControl::Drop)
        .wait()
        .map_err(zerr("declaring the feed publisher"))?;
    let mut ros2 = crate::ros2::hook_start(
        &session,
        &spec.net,
        &spec.scenario,
        spec.role.layer(),
        spec.keys.feed(spec.role.name()),
        dir.clone(),
    )?;
    let mut stats = NodeStats {
        node: spec.role.name().into(),
        starts: 1,
        ..NodeStats::default()
    };
    let result = match spec.role {
        Role::Attacker => {
            let relay_pub = declare_with(spec.keys.relay(0, 0), Priority::DataHigh)?;
            let aux_pub = declare(spec.keys.sample(Layer::Auxiliary, 0))?;
            wait_matched(
                &[(&relay_pub, spec.keys.relay(0, 0))],
                Duration::from_secs(30),
            )?;
            stats.startup_s = opened.elapsed().as_secs_f64();
            let (start_ns, _q) = agree_start(&mut spec, &session, stats.startup_s)?;
            let clock = Clock {
                start_ns,
                scale: spec.net.time_scale,
            };
            attacker_loop(
                &spec,
                clock,
                &rx,
                &relay_pub,
                &aux_pub,
                &status_pub,
                &mut stats,
            )
        }
        Role::Physical | Role::Auxiliary => {
            let layer = spec.role.layer().expect("a layer node");
            let mut event_pubs = Vec::new();
            for a in sender_numbers(&sc) {
                let key = spec.keys.sample(layer, a);
                event_pubs.push((declare(key.clone())?, key));
            }
            let link_pub = if relay && layer == Layer::Physical {
                Some(declare_with(spec.keys.link(0, 0), Priority::DataHigh)?)
            } else {
                None
            };
            let mut must: Vec<_> = event_pubs.iter().map(|(p, k)| (p, k.clone())).collect();
            if let Some(l) = &link_pub {
                must.push((l, spec.keys.link(0, 0)));
            }
            wait_matched(&must, Duration::from_secs(30))?;
            stats.startup_s = opened.elapsed().as_secs_f64();
            let (start_ns, _q) = agree_start(&mut spec, &session, stats.startup_s)?;
            let clock = Clock {
                start_ns,
                scale: spec.net.time_scale,
            };
            layer_loop(
                &spec,
                layer,
                clock,
                &slot,
                &event_pubs,
                link_pub.as_ref(),
                (&status_pub, &feed_pub),
                &dir,
                &mut stats,
                ros2.as_mut().and_then(|r| r.robots.as_mut()),
            )
        }
    };
    drop(subs);
    drop(ros2);
    let _ = session.close().wait();
    let mut fin = result?;
    if spec.resume {
        fin.absorb_file(&dir.join("final.json"));
    }
    // Merge with the counters of an earlier life.
    let stats_path = dir.join("stats.json");
    if spec.resume {
        if let Some(prev) = std::fs::read_to_string(&stats_path)
            .ok()
            .and_then(|t| serde_json::from_str::<NodeStats>(&t).ok())
        {
            let startup = stats.startup_s;
            stats.absorb(&prev);
            stats.startup_s = startup;
        }
    }
    std::fs::write(
        &stats_path,
        serde_json::to_string_pretty(&stats).expect("stats serialize"),
    )
    .map_err(|e| format!("cannot write {}: {e}", stats_path.display()))?;
    let fin_path = dir.join("final.json");
    std::fs::write(
        &fin_path,
        serde_json::to_string_pretty(&fin).expect("final serializes"),
    )
    .map_err(|e| format!("cannot write {}: {e}", fin_path.display()))?;
    if let Some(e) = stats.key_mismatch() {
        return Err(e);
    }
    if spec.role != Role::Attacker && !spec.resume && spec.stop_at.is_none() {
        if let Some(e) = stats.heard_nothing() {
            return Err(e);
        }
    }
    Ok(stats)
}

pub(super) fn publish(
    p: &zenoh::pubsub::Publisher<'_>,
    key: Option<&LinkKey>,
    kind: Kind,
    s: &Sample,
    stats: &mut NodeStats,
) -> Result<(), String> {
    let mut env = Envelope::sample(s, now_ns());
    env.kind = kind;
    let bytes = match key {
        Some(k) => k.seal(&env),
        None => env.encode(),
    };
    stats.bytes += bytes.len() as u64;
    p.put(bytes).wait().map_err(zerr("publishing"))?;
    Ok(())
}

#[allow(clippy::too_many_arguments)]
pub(super) fn layer_loop(
    spec: &NodeSpec,
    layer: Layer,
    clock: Clock,
    slot: &Shared,
    event_pubs: &[(zenoh::pubsub::Publisher<'_>, String)],
    link_pub: Option<&zenoh::pubsub::Publisher<'_>>,
    (status_pub, feed_pub): (&zenoh::pubsub::Publisher<'_>, &zenoh::pubsub::Publisher<'_>),
    dir: &Path,
    stats: &mut NodeStats,
    mut robots: Option<&mut crate::ros2_robots::RobotLink>,
) -> Result<NodeFinal, String> {
    let sc = spec.scenario.clone();
    let n = sc.agents();
    let settings = NodeSettings::of(&sc, &spec.net);
    let tick = settings.tick;
    let mut node = LayerNode::new(sc.clone(), layer, settings)?;
    let per_agent = node.per_agent();
    let numbers = sender_numbers(&sc);
    // One key per sender of this node (the layer, or each agent), and one receiver (key,
    // replay window) per sender of the other layer.
    let own_keys: Vec<Option<LinkKey>> = numbers
        .iter()
        .map(|&a| link_key(spec, layer, a, layer.other()))
        .collect();
    let receivers: Vec<Receiver> = numbers
        .iter()
        .map(|&a| Receiver::new(link_key(spec, layer.other(), a, layer), spec.net.max_age))
        .collect();
    // The publisher and key of a sample, by its sender.
    let sender_index = |s: &Sample| match s.from {
        Source::Agent(a) if per_agent => a.index(),
        _ => 0,
    };
    let (me, other) = (layer.name(), layer.other().name());
    let mut events_out = outbox(&spec.net, me, other, tick);
    let mut links_out = outbox(&spec.net, me, "attacker", tick);
    let ticks = ticks_until(sc.t_end, tick);
    let record_every = ((settings.record_dt / tick).round() as u64).max(1);
    let ev_path = dir.join("events.csv");
    let smp_path = dir.join("samples.csv");
    let mut first_tick = 0u64;
    if spec.resume {
        // Resume from the last logged state; the virtual (or physical) agents did not
        // move while the node was down. Sequence numbers continue from the log.
        let now = clock.t(now_ns()).max(0.0);
        if let Some(r) = last_row(&smp_path) {
            let m = node.internal.len();
            let state = r[1..1 + n].to_vec();
            let internal = r[1 + n..1 + n + m].to_vec();
            let held = r[1 + n + m..1 + 2 * n + m].to_vec();
            // Each sender's last logged sample (time, sequence number, value).
            let mut sent: Vec<(f64, u64, Vec<f64>)> = if per_agent {
                (0..n).map(|i| (0.0, 0, vec![state[i]])).collect()
            } else {
                vec![(0.0, 0, state.clone())]
            };
            for e in read_rows(&ev_path) {
                if per_agent && e.len() == 4 && e[1] >= 1.0 && (e[1] as usize) <= n {
                    sent[e[1] as usize - 1] = (e[0], e[2] as u64, vec![e[3]]);
                } else if !per_agent && e.len() == 2 + n {
                    sent[0] = (e[0], e[1] as u64, e[2..].to_vec());
                }
            }
            first_tick = (now / tick).ceil() as u64;
            let t_resume = first_tick as f64 * tick;
            node.resume(t_resume, &state, &internal, &sent);
            node.restore_held(&held);
        }
    }
    let append = spec.resume;
    // A layer-wide rule logs the layer's samples (`t,seq,v1,...`); a per-agent rule
    // each agent's (`t,agent,seq,value`).
    let ev_header = if per_agent {
        "t,agent,seq,value".to_string()
    } else {
        format!(
            "t,seq,{}",
            (1..=n)
                .map(|i| format!("v{i}"))
                .collect::<Vec<_>>()
                .join(",")
        )
    };
    let mut ev_log = Log::open(&ev_path, &ev_header, append)?;
    let log_event = |log: &mut Log, e: &Sample| {
        let mut head = Vec::new();
        if let Source::Agent(a) = e.from {
            head.push(a.get() as f64);
        }
        head.push(e.seq as f64);
        log.line(&row(e.t, head.into_iter().chain(e.values.iter().copied())));
    };
    let extra_names = sc.dynamics.extra_names();
    let extra_n = if layer == Layer::Physical {
        extra_names.len()
    } else {
        0
    };
    let mut header = vec!["t".to_string()];
    header.extend((1..=n).map(|i| format!("s{i}")));
    if per_agent {
        header.extend((1..=n).map(|i| format!("internal{i}")));
    } else {
        header.push("internal".into());
    }
    header.extend((1..=n).map(|i| format!("held{i}")));
    if layer == Layer::Physical {
        header.extend(extra_names.iter().cloned());
    }
    header.push("d_norm".into());
    let mut smp_log = Log::open(&smp_path, &header.join(","), append)?;
    if !spec.resume {
        for init in node.initial_samples() {
            let k = sender_index(&init);
            publish(
                &event_pubs[k].0,
                own_keys[k].as_ref(),
                Kind::Sample,
                &init,
                stats,
            )?;
            stats.sent += 1;
            log_event(&mut ev_log, &init);
        }
        ev_log.flush();
    }
    let mut events_total = 0u64;
    let mut last_status = std::time::Instant::now();
    // The live viewers' feed (`crate::feed`), published with the status.
    let mut feed = FeedBuffer::new(
        spec.role.name(),
        Layout::of(&sc),
        clock.start_ns,
        clock.scale,
    );
    let feed_internal = Layout::of(&sc).internal;
    let mut due = Vec::new();
    let mut completed = true;
    let mut diverged_at = None;
    // From here on the subscribers' callbacks apply what arrives to the node (first what
    // arrived while the start was agreed).
    {
        let mut inbox = Inbox::new(node, receivers, spec.net.max_age, clock);
        inbox.limit = first_tick as f64 * tick;
        let mut g = slot.lock().expect("inbox lock");
        for (arr, src, bytes) in std::mem::take(&mut g.pending) {
            inbox.handle(arr, src, &bytes);
        }
        inbox.stats.dropped_before_start += g.dropped;
        g.inbox = Some(inbox);
    }
    let tick_ns = (tick / clock.scale * 1e9) as u64;
    for k in first_tick..=ticks {
        let tk = k as f64 * tick;
        if spec.stop_at.is_some_and(|s| tk >= s) {
            completed = false;
            break;
        }
        let deadline = clock.ns_at(tk);
        // What arrives until the tick is due is applied meanwhile, in the callbacks.
        wait_until(deadline);
        let late = now_ns().saturating_sub(deadline);
        stats.lateness.tick(late, tick_ns);
        if late > tick_ns {
            stats.late_ticks += 1;
        }
        let mut g = slot.lock().expect("inbox lock");
        let inbox = g.inbox.as_mut().expect("the node's inbox");
        let node = &mut inbox.node;
        if let Some(r) = robots.as_deref_mut() {
            r.before_tick(node, tk)?;
        }
        let out = node.tick(tk);
        if let Some(r) = robots.as_deref_mut() {
            r.after_tick(node);
        }
        if let Some(m) = diverged(&node.state, sc.solver.divergence_limit) {
            diverged_at = Some([tk, m]);
            completed = false;
            drop(g);
            break;
        }
        inbox.limit = tk + tick;
        let record = (k % record_every == 0 || k == ticks).then(|| {
            let (dn, _) = node.observe();
            let mut vals: Vec<f64> = node.state.clone();
            vals.extend_from_slice(&node.internal);
            vals.extend_from_slice(&node.held);
            vals.extend_from_slice(&node.extra);
            vals.push(dn);
            vals
        });
        let link_seq = node.link_seq();
        let status =
            (last_status.elapsed() > Duration::from_millis(250) || k == ticks).then(|| {
                let mut lat = inbox.stats.latency_us.clone();
                let l = crate::stats::Latency::of(&mut lat);
                let err = (layer == Layer::Physical)
                    .then(|| (sc.leader - node.state.iter().sum::<f64>() / n as f64).abs());
                (l, err, inbox.stats.delivered, inbox.stats.rejected.total())
            });
        drop(g);
        if let Some(vals) = record {
            // `t`, the state, the internal variables (if the rule has any), the extra
            // states, `d_norm`: the logged row without the held samples.
            let m = vals.len() - 1 - 2 * n - extra_n;
            let mut r = Vec::with_capacity(vals.len() + 1 - n);
            r.push(tk);
            r.extend_from_slice(&vals[..n + feed_internal.min(m)]);
            r.extend_from_slice(&vals[2 * n + m..]);
            feed.row(r);
            smp_log.line(&row(tk, vals));
        }
        for e in out.events {
            events_total += 1;
            let agent = match e.from {
                Source::Agent(a) => a.get(),
                Source::Layer => 0,
            };
            feed.event(e.t, agent, e.seq);
            log_event(&mut ev_log, &e);
            stats.sent += 1;
            events_out.send(tk, e);
        }
        ev_log.flush();
        if let Some(values) = out.links {
            stats.links_sent += 1;
            links_out.send(
                tk,
                Sample {
                    from: Source::Layer,
                    layer: Layer::Physical,
                    seq: link_seq,
                    t: tk,
                    values,
                },
            );
        }
        due.clear();
        events_out.receive_due(tk, &mut due);
        for s in &due {
            let k = sender_index(s);
            publish(
                &event_pubs[k].0,
                own_keys[k].as_ref(),
                Kind::Sample,
                s,
                stats,
            )?;
        }
        if let Some(lp) = link_pub {
            due.clear();
            links_out.receive_due(tk, &mut due);
            for s in &due {
                publish(lp, None, Kind::Link, s, stats)?;
            }
        }
        if let Some((l, err, delivered, rejected)) = status {
            last_status = std::time::Instant::now();
            // The feed before the status: a viewer that stops at the last status has
            // the last rows.
            if let Some(f) = feed.take() {
                let _ = feed_pub.put(f.encode()).wait();
            }
            publish_status(
                status_pub,
                &Status {
                    node: spec.role.name().into(),
                    t: tk,
                    t_end: sc.t_end,
                    events: events_total,
                    sent: stats.sent,
                    delivered,
                    rejected,
                    p50_us: l.p50,
                    p99_us: l.p99,
                    consensus_error: err,
                    tampered: 0,
                    done: k == ticks,
                    ..Status::default()
                },
            );
        }
    }
    stats.lost += events_out.stats().lost;
    stats.links_lost += links_out.stats().lost;
    ev_log.flush();
    smp_log.flush();
    // The node stops taking messages; its receiving counters join the sending ones.
    let Inbox {
        mut node,
        stats: got,
        ..
    } = slot
        .lock()
        .expect("inbox lock")
        .inbox
        .take()
        .expect("the node's inbox");
    stats.absorb(&got);
    node.observe();
    Ok(NodeFinal {
        t: node.t,
        completed,
        state: node.state.clone(),
        internal: node.internal.iter().sum(),
        max_rate: node.max_rate,
        max_d_norm: node.max_d_norm,
        min_internal: node.min_internal,
        max_abs_u: node.max_abs_u.clone(),
        diverged: diverged_at,
    })
}

/// How long before a deadline [`wait_until`] stops sleeping and yields the processor in
/// a loop instead: an operating-system sleep ends 0.1 to 2 ms late on a shared machine,
/// more than a tick at high tick rates.
pub(super) const SPIN_NS: u64 = 300_000;

/// Waits until the wall-clock `deadline` (ns): sleeps while it is more than [`SPIN_NS`]
/// away, then yields in a loop (other threads run meanwhile; the node wakes within a
/// scheduling quantum of the deadline rather than a sleep's overshoot).
pub(crate) fn wait_until(deadline: u64) {
    loop {
        let now = now_ns();
        if now >= deadline {
            return;
        }
        let left = deadline - now;
        if left > SPIN_NS {
            std::thread::sleep(Duration::from_nanos(left - SPIN_NS));
        } else {
            std::thread::yield_now();
        }
    }
}
