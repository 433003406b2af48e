//! `auxlayer net`, `node`, `watch` and `keygen`: the networked runtime (crate
//! `auxlayer-net`) on the command line.
use crate::cli::{MergeArgs, NetArgs, NodeArgs, Overrides, WatchArgs};
use crate::common::{counter_lines, prediction_line};
use crate::net_common::{net_err, net_options, split_agents, wall_line};
use anyhow::{anyhow, bail, Context, Result};
use auxlayer_net::auth::MasterKey;
use auxlayer_net::config;
use auxlayer_net::net::node_timing_warning;
use auxlayer_net::net::{run_net, write_outputs};
use auxlayer_net::runtime::{run_node, zenoh_config, NodeSpec, Role, Start};
use auxlayer_net::wire::Keys;
use std::process::ExitCode;
use std::sync::Arc;

fn load(file: &std::path::Path, o: &Overrides) -> Result<config::NetScenario> {
    config::load(file, &o.set).map_err(net_err)
}

/// `--ros2` and `--robots`: turns `[network] ros2` on (with its defaults where the
/// scenario has none) and chooses the robots.
fn ros2_flags(net: &mut config::NetworkConfig, ros2: bool, robots: Option<&str>) -> Result<()> {
    if ros2 {
        net.ros2.get_or_insert_with(Default::default);
    }
    if let Some(r) = robots {
        let Some(cfg) = net.ros2.as_mut() else {
            bail!("--robots {r} drives robots over ROS 2: add --ros2");
        };
        cfg.robots = r.to_string();
        if cfg.validate().is_err() {
            bail!("--robots {r:?}: expected simulated or external");
        }
    }
    Ok(())
}

/// Runs `auxlayer net`.
pub fn net(a: &NetArgs) -> Result<ExitCode> {
    let mut ns = load(&a.file, &a.overrides)?;
    if !ns.scenario.protocol.is_auxiliary() {
        return crate::net_single::net_single(a, ns);
    }
    ros2_flags(&mut ns.network, a.ros2, None)?;
    if ns
        .network
        .ros2
        .as_ref()
        .is_some_and(|r| r.external_robots())
    {
        bail!("network.ros2.robots = \"external\": `net` simulates its robots; drive external robots with `auxlayer node physical --ros2 --robots external`");
    }
    if ns.scenario.output.agents.is_some() {
        eprintln!("note: [output] agents is not used by `net`: a networked run records every agent (each node logs its own)");
    }
    let text = ns.text.clone();
    let opts = net_options(a, split_agents(a.split.as_deref().unwrap_or("layers"))?)?;
    if opts.split_agents && ns.network.ros2.is_some() {
        bail!("ROS 2 (--ros2, [network] ros2) is published by the layer nodes: it needs --split layers");
    }
    if opts.in_memory.is_some() && !opts.split_agents {
        crate::usage!("--in-memory runs the nodes of --split agents: add --split agents");
    }
    let sc = auxlayer::Scenario::from_file(ns.scenario.file.clone(), &ns.scenario.name)?;
    #[cfg(feature = "foxglove")]
    let mut opts = opts;
    #[cfg(feature = "foxglove")]
    let server = match &a.foxglove {
        Some(_) if opts.split_agents => {
            crate::usage!("--foxglove serves the layer nodes' feed: it needs --split layers")
        }
        Some(addr) => {
            let s = crate::foxglove::LiveServer::start(
                addr,
                Some(auxlayer_ros::live::Shape::of(&ns.scenario)),
            )?;
            eprintln!("foxglove: serving {}", s.url);
            opts.feed = Some(s.sink());
            Some(s)
        }
        None => None,
    };
    let outcome = run_net(ns, &opts);
    #[cfg(feature = "foxglove")]
    if let Some(s) = server {
        opts.feed = None;
        eprintln!("{}", s.finish().line());
        // The server is down: a closed stdout may end the process now (`restore_sigpipe`).
        crate::restore_sigpipe();
    }
    let outcome = outcome.map_err(net_err)?;
    let shown = Shown {
        out: &a.out,
        mcap: a.mcap.as_deref(),
        no_plots: a.no_plots,
        json: a.json,
        wall: true,
    };
    write_and_print(&shown, &sc, &text, &outcome)
}

/// Where and how `net` and `merge` put a merged run.
pub(crate) struct Shown<'a> {
    pub out: &'a std::path::Path,
    pub mcap: Option<&'a std::path::Path>,
    pub no_plots: bool,
    pub json: bool,
    /// Print the wall-time line (a launcher's own time; `merge` has none).
    pub wall: bool,
}

/// Writes a merged run's outputs (those of `run`, with `network` and `prediction` in
/// summary.json, the MCAP recording, the plots) and prints its summary; the exit code:
/// 3 when the run stopped early.
pub(crate) fn write_and_print(
    a: &Shown,
    sc: &auxlayer::Scenario,
    text: &str,
    outcome: &auxlayer_net::net::NetOutcome,
) -> Result<ExitCode> {
    let mut files = write_outputs(a.out, sc, text, outcome).map_err(net_err)?;
    if let Some(path) = crate::mcap::target(a.mcap, sc, a.out) {
        let clock = match outcome.clock {
            Some((start_ns, time_scale)) => auxlayer_ros::LogClock::Wall {
                start_ns,
                time_scale,
            },
            None => auxlayer_ros::LogClock::Epoch,
        };
        files.push(crate::mcap::write(
            &path,
            sc,
            &outcome.run,
            &outcome.events,
            clock,
        )?);
    }
    if !a.no_plots {
        files.extend(crate::common::write_plots(
            a.out,
            sc,
            &outcome.run,
            &outcome.base,
        )?);
        files.extend(auxlayer_paper::robots::write_robot_outputs(
            sc,
            &outcome.run,
            a.out,
        )?);
    } else {
        // The robots' data is not a plot.
        files.extend(auxlayer_paper::robots::write_robot_csv(
            sc,
            &outcome.run,
            a.out,
        )?);
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&outcome.summary)?);
    } else {
        crate::common::print_summary_and_caveat(&outcome.base);
        let s = &outcome.summary;
        for l in counter_lines(&s["network"]) {
            println!("{l}");
        }
        println!(
            "{}",
            prediction_line(&s["prediction"], &outcome.base.trigger)
        );
        if let Some(rs) = s["network"]["restarts"].as_array() {
            for r in rs {
                println!(
                    "  restarted {} at t = {} s (from its log)",
                    r["node"].as_str().unwrap_or("?"),
                    r["at"]
                );
            }
        }
        if a.wall {
            println!("{}", wall_line(outcome.wall_s, outcome.startup_s));
        }
        for f in &files {
            eprintln!("  wrote {}", f.display());
        }
    }
    if let Some(ws) = outcome.summary["network"]["warnings"].as_array() {
        for w in ws.iter().filter_map(|w| w.as_str()) {
            eprintln!("warning: {w}");
        }
    }
    if outcome.run.termination.completed() {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("error: {}", outcome.run.termination.describe());
        Ok(ExitCode::from(3))
    }
}

/// Runs `auxlayer merge`: the outputs of `net` from hand-run nodes' logs.
pub fn merge(a: &MergeArgs) -> Result<ExitCode> {
    let ns = load(&a.file, &a.overrides)?;
    let text = ns.text.clone();
    let sc = auxlayer::Scenario::from_file(ns.scenario.file.clone(), &ns.scenario.name)?;
    let outcome = auxlayer_net::net::merge_logs(&ns, &sc, &a.log).map_err(net_err)?;
    let shown = Shown {
        out: &a.out,
        mcap: a.mcap.as_deref(),
        no_plots: a.no_plots,
        json: a.json,
        wall: false,
    };
    if !a.json {
        // A note: on stderr, so that stdout holds the summary alone.
        eprintln!("merged the node logs in {}", a.log.display());
    }
    // A run with an attack whose attacker's folder is not there: merged all the same.
    let attacker = a.log.join("attacker");
    if auxlayer_net::net::has_attacker(&ns) && !attacker.join("stats.json").is_file() {
        eprintln!(
            "note: the scenario has an attack but {} holds no stats.json: network.attacker (what it relayed and tampered with, its tries) is missing from the summary; the run's outputs are otherwise complete (copy the attacker's folder beside the others to have it)",
            attacker.display()
        );
    }
    write_and_print(&shown, &sc, &text, &outcome)
}

/// Runs `auxlayer node`.
pub fn node(a: &NodeArgs) -> Result<ExitCode> {
    let role = Role::from_name(&a.role).ok_or_else(|| {
        anyhow!(
            "unknown node {:?}: expected physical, auxiliary or attacker",
            a.role
        )
    })?;
    if a.listen.is_empty() && a.connect.is_empty() {
        crate::usage!("give --listen ENDPOINT or --connect ENDPOINT (or both)");
    }
    let mut ns = load(&a.file, &a.overrides)?;
    // Flags that do not go together, before anything about the key.
    let agents = split_agents(&a.split)?;
    let n = ns.scenario.agents();
    match (agents, role.layer(), a.agent) {
        (false, _, Some(_)) => crate::usage!("--agent needs --split agents"),
        (true, Some(_), None) => crate::usage!("--split agents needs --agent I (1 to {n})"),
        (true, Some(_), Some(i)) if !(1..=n).contains(&i) => {
            crate::usage!("--agent {i}: the layer has agents 1 to {n}")
        }
        (true, None, Some(_)) => {
            crate::usage!("the attacker is one node for every attacked link: no --agent")
        }
        (true, None, None) if a.resume => crate::usage!(
            "--resume: the attacker keeps no state to resume; start it again without --resume"
        ),
        _ => {}
    }
    ros2_flags(&mut ns.network, a.ros2, a.robots.as_deref())?;
    // The attacker knows the wire and nothing else: it is never given the key.
    let master = match &a.key {
        Some(p) if role != Role::Attacker => Some(MasterKey::read(p).map_err(net_err)?),
        _ => None,
    };
    // Said before the node waits for its peers, not after.
    if role != Role::Attacker && ns.network.authenticate && master.is_none() {
        bail!(
            "the {} node: [network] authenticate = true needs a key (--key FILE, from `auxlayer keygen`; or set network.authenticate = false)",
            role.name()
        );
    }
    let mode = if a.listen.is_empty() {
        "client"
    } else {
        "router"
    };
    let keys = Keys::new(a.run.as_deref().unwrap_or(&ns.scenario.name));
    if agents {
        if ns.network.ros2.is_some() {
            bail!("ROS 2 (--ros2, [network] ros2) is published by the layer nodes: it needs --split layers");
        }
        return agent_node(a, role, ns, master, keys, mode);
    }
    eprintln!(
        "{}",
        waiting_line(role.name(), waits_for(role, &ns), &a.listen, &a.connect)
    );
    let sc = Arc::new(ns.scenario);
    let net = ns.network.clone();
    let spec = NodeSpec {
        role,
        scenario: sc.clone(),
        net: ns.network,
        keys,
        master,
        zenoh: zenoh_config(mode, &a.listen, &a.connect).map_err(net_err)?,
        log_dir: a.log.clone(),
        start: if role == Role::Physical {
            Start::Serve
        } else {
            Start::Query
        },
        stop_at: None,
        resume: a.resume,
    };
    let external =
        role == Role::Physical && spec.net.ros2.as_ref().is_some_and(|r| r.external_robots());
    let result = run_node(spec);
    if external {
        eprintln!(
            "{}",
            robots_line(&a.log.join(role.name()).join("robots.json"))
        );
    }
    let stats = result.map_err(net_err)?;
    if let Some(w) = node_timing_warning(&stats, &sc, &net) {
        eprintln!("warning: {w}");
    }
    eprintln!(
        "{}; log in {}",
        final_line(role.name(), &stats),
        a.log.join(role.name()).display()
    );
    Ok(ExitCode::SUCCESS)
}

/// A node's last line: what it sent, what was delivered to it and what it rejected; for
/// the attacker, which sends nothing of its own, what it relayed, tampered with and
/// tried.
fn final_line(name: &str, s: &auxlayer_net::stats::NodeStats) -> String {
    if name == "attacker" {
        let t = &s.tries;
        return format!(
            "attacker: link values relayed {}, of them tampered {}; tries on the auxiliary samples {} (replayed {}, modified {}, forged {})",
            s.links_sent,
            s.tampered,
            t.total(),
            t.replayed,
            t.modified,
            t.forged
        );
    }
    let links = if s.links_sent + s.links_delivered > 0 {
        format!(
            "; link messages sent {}, delivered to it {}",
            s.links_sent, s.links_delivered
        )
    } else {
        String::new()
    };
    // Counted where this node stands, in the words of `net`'s counter lines: what it
    // sent, and of what reached it what was delivered (applied) and what it rejected
    // (`net`'s lines, the summary and `watch` count by sending layer instead).
    format!(
        "{name}: sent {}; delivered to it {}, rejected {}{links}",
        s.sent,
        s.delivered,
        s.rejected.total()
    )
}

/// The external robots' line: per robot the reports applied, refused and the commands
/// sent, and the reports from robots the scenario does not have (`robots.json`).
fn robots_line(path: &std::path::Path) -> String {
    let Some(v) = std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
    else {
        return format!("robots: no counts ({} missing)", path.display());
    };
    let col = |k: &str| -> Vec<u64> {
        v[k].as_array()
            .map(|a| a.iter().filter_map(|x| x.as_u64()).collect())
            .unwrap_or_default()
    };
    let (applied, nan, cmds) = (col("applied"), col("not_finite"), col("commands"));
    let per: Vec<String> = (0..applied.len())
        .map(|i| {
            format!(
                "robot {}: {} reports applied, {} not finite, {} commands",
                i + 1,
                applied[i],
                nan.get(i).unwrap_or(&0),
                cmds.get(i).unwrap_or(&0)
            )
        })
        .collect();
    format!(
        "robots: {}; {} reports from robots the scenario does not have",
        per.join("; "),
        v["unknown_robot"].as_u64().unwrap_or(0)
    )
}

/// What a node of one node per layer waits for before the run starts: the physical
/// node for the subscribers of what it sends (then it sets the start time), the others
/// for the physical node and that start time.
fn waits_for(role: Role, ns: &config::NetScenario) -> &'static str {
    match role {
        Role::Physical if auxlayer_net::net::has_attacker(ns) => {
            "the auxiliary node and the attacker (it then sets the start time)"
        }
        Role::Physical => "the auxiliary node (it then sets the start time)",
        Role::Auxiliary => "the physical node and the start time",
        Role::Attacker => "the physical node and the start time",
    }
}

/// The line a node prints on standard error before it waits, e.g. `physical: waiting for
/// the auxiliary node (it then sets the start time), listening on tcp/0.0.0.0:7447`.
pub fn waiting_line(node: &str, what: &str, listen: &[String], connect: &[String]) -> String {
    let mut on = Vec::new();
    if !listen.is_empty() {
        on.push(format!("listening on {}", listen.join(", ")));
    }
    if !connect.is_empty() {
        on.push(format!("connecting to {}", connect.join(", ")));
    }
    format!("{node}: waiting for {what}; {}", on.join(", "))
}

/// `auxlayer node ... --split agents`: one agent (or the per-link attacker) of a
/// deployment; physical agent 1 serves the start time, the others ask for it.
fn agent_node(
    a: &NodeArgs,
    role: Role,
    ns: config::NetScenario,
    master: Option<MasterKey>,
    keys: Keys,
    mode: &str,
) -> Result<ExitCode> {
    use auxlayer_net::split::{run_agent, run_attacker, AgentSpec, AttackerSpec};
    let zenoh = zenoh_config(mode, &a.listen, &a.connect).map_err(net_err)?;
    let sc = Arc::new(ns.scenario);
    let net = ns.network.clone();
    auxlayer_net::agent::check_split(&sc).map_err(net_err)?;
    let who = match (role.layer(), a.agent) {
        (Some(_), Some(i)) => format!("{} agent {i}", role.name()),
        _ => role.name().to_string(),
    };
    let single = !sc.protocol.is_auxiliary();
    let what = match role {
        Role::Physical if a.agent == Some(1) && single => {
            "the nodes of its neighbours (it then sets the start time)"
        }
        Role::Physical if single => "the nodes of its neighbours and the start time",
        Role::Physical if a.agent == Some(1) => {
            "the nodes of its neighbours and of the auxiliary layer (it then sets the start time)"
        }
        Role::Attacker => "the physical agents' nodes and the start time",
        _ => "the nodes of its neighbours and of the other layer, and the start time",
    };
    let waiting = waiting_line(&who, what, &a.listen, &a.connect);
    let stats = match role.layer() {
        None => {
            // Its flags were checked by `node`.
            eprintln!("{waiting}");
            run_attacker(AttackerSpec {
                scenario: sc.clone(),
                net: ns.network,
                keys,
                zenoh,
                log_dir: a.log.clone(),
                start: Start::Query,
            })
        }
        Some(layer) => {
            let n = sc.agents();
            let i = match a.agent {
                Some(i) if (1..=n).contains(&i) => i - 1,
                _ => crate::usage!("--split agents needs --agent I (1 to {n})"),
            };
            let law = Arc::new(sc.law());
            let topo = Arc::new(auxlayer_net::agent::Topology::of_scenario(&sc, &law));
            eprintln!("{waiting}");
            run_agent(AgentSpec {
                layer,
                agent: i,
                start: if role == Role::Physical && i == 0 {
                    Start::Serve
                } else {
                    Start::Query
                },
                scenario: sc.clone(),
                law,
                topo,
                net: ns.network,
                keys,
                master,
                zenoh,
                log_dir: a.log.clone(),
                stop_at: None,
                resume: a.resume,
            })
        }
    }
    .map_err(net_err)?;
    if let Some(w) = node_timing_warning(&stats, &sc, &net) {
        eprintln!("warning: {w}");
    }
    eprintln!(
        "{}; log in {}",
        final_line(&stats.node, &stats),
        a.log.join(&stats.node).display()
    );
    Ok(ExitCode::SUCCESS)
}

/// Runs `auxlayer watch`: subscribes to the nodes' status and prints the live view.
pub fn watch(a: &WatchArgs) -> Result<ExitCode> {
    #[cfg(feature = "foxglove")]
    let server = match &a.foxglove {
        // The feed does not say which run it is of: the server serves one.
        Some(_) if a.run.contains(['*', '$', '?', '#', '/']) => crate::usage!(
            "--foxglove serves one run: give --run NAME (the run's name, not {:?})",
            a.run
        ),
        Some(addr) => {
            let s = crate::foxglove::LiveServer::start(addr, None)?;
            eprintln!(
                "foxglove: will serve {} once the first feed message names the run's channels",
                s.url
            );
            Some(s)
        }
        None => None,
    };
    #[cfg(feature = "foxglove")]
    let feed = server.as_ref().map(|s| s.sink());
    #[cfg(not(feature = "foxglove"))]
    let feed = None;
    // On a terminal the view is redrawn in place (the cursor goes back up over the last
    // one); into a file or a pipe, one line per refresh that changed something, then the
    // final table.
    let tty = std::io::IsTerminal::is_terminal(&std::io::stdout());
    let mut drawn = 0usize;
    let mut logged = String::new();
    let watched = auxlayer_net::live::watch_view(
        &a.connect,
        &a.run,
        a.duration,
        &mut |view, elapsed| {
            use std::io::Write;
            let mut out = std::io::stdout().lock();
            if tty {
                let lines = view.render();
                if drawn > 0 {
                    let _ = write!(out, "\x1b[{drawn}A\x1b[J");
                }
                for l in &lines {
                    let _ = writeln!(out, "{l}");
                }
                drawn = lines.len();
            } else {
                let line = view.log_line(elapsed);
                // The part after the elapsed time: what changed.
                let what = line.split_once(" | ").map_or("", |(_, w)| w).to_string();
                if what != logged {
                    let _ = writeln!(out, "{line}");
                    logged = what;
                }
            }
            let _ = out.flush();
        },
        feed,
    );
    #[cfg(feature = "foxglove")]
    if let Some(s) = server {
        eprintln!("{}", s.finish().line());
        crate::restore_sigpipe();
    }
    let watched = watched.map_err(net_err)?;
    if tty && drawn > 0 {
        print!("\x1b[{drawn}A\x1b[J");
    }
    if !tty {
        println!("{}", watch_ending(&watched));
    }
    for l in watched.view.render() {
        println!("{l}");
    }
    match watched.ending {
        auxlayer_net::live::Ending::RouterGone => {
            eprintln!("error: {}", watch_ending(&watched));
            Ok(ExitCode::from(1))
        }
        _ => {
            if tty {
                eprintln!("{}", watch_ending(&watched));
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// What `watch` says when it ends, and why.
pub fn watch_ending(w: &auxlayer_net::live::Watched) -> String {
    use auxlayer_net::live::{Ending, ROUTER_GONE, SETTLE};
    match w.ending {
        Ending::Done => format!(
            "final state after {:.1} s: every node of both layers said it was done at its horizon, and no status contradicted it (for {:.1} s, or until the router closed)",
            w.elapsed_s,
            SETTLE.as_secs_f64()
        ),
        Ending::Duration => format!(
            "stopped after {:.1} s (--duration): the last state received, not necessarily the run's end",
            w.elapsed_s
        ),
        Ending::RouterGone => format!(
            "the router is gone (none connected for {:.1} s) after {:.1} s, before every layer node said it was done at its horizon: the last state received{}, not the run's final state",
            ROUTER_GONE.as_secs_f64(),
            w.elapsed_s,
            if w.view.is_empty() { " (none)" } else { "" }
        ),
    }
}

/// Runs `auxlayer keygen`.
pub fn keygen() -> Result<ExitCode> {
    let k = MasterKey::generate().context("reading the system's random generator")?;
    println!("{}", k.to_hex());
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn prediction(got: [i64; 2], want: [i64; 2]) -> serde_json::Value {
        let rel = |g: i64, w: i64| {
            if w == 0 {
                serde_json::Value::Null
            } else {
                json!((g - w) as f64 / w as f64)
            }
        };
        json!({
            "tick_s": 1e-3,
            "delay_s": 1e-4,
            "simulator": {"events": {
                "physical": {"count": want[0]},
                "auxiliary": {"count": want[1]},
            }},
            "differences": {
                "events_physical": got[0] - want[0],
                "events_auxiliary": got[1] - want[1],
                "events_physical_rel": rel(got[0], want[0]),
                "events_auxiliary_rel": rel(got[1], want[1]),
                "x_avg": 0.0,
                "max_abs_x": 0.0,
            },
        })
    }

    #[test]
    fn a_condition_rule_is_compared_in_percent() {
        let l = prediction_line(&prediction([203, 98], [200, 100]), "dynamic");
        assert!(l.contains("events +3 / -2 (+1.5% / -2%)"), "{l}");
    }

    #[test]
    fn clock_driven_rules_and_empty_predictions_give_counts_and_why() {
        let l = prediction_line(&prediction([10000, 10000], [0, 0]), "continuous");
        assert!(!l.contains('%') && !l.contains("NaN"), "{l}");
        assert!(
            l.contains("events 10000 / 10000, predicted 0 / 0 (no percentage: the continuous rule sends at every tick"),
            "{l}"
        );
        let l = prediction_line(&prediction([1005, 1005], [201, 201]), "periodic");
        assert!(!l.contains('%'), "{l}");
        assert!(
            l.contains("events 1005 / 1005, predicted 201 / 201 (no percentage: the periodic rule"),
            "{l}"
        );
        let l = prediction_line(&prediction([4, 0], [0, 0]), "dynamic");
        assert!(
            l.contains("predicted 0 / 0 (no percentage: the prediction has no events"),
            "{l}"
        );
    }

    #[test]
    fn a_waiting_node_says_what_it_waits_for_and_where() {
        let l = waiting_line(
            "physical",
            "the auxiliary node (it then sets the start time)",
            &[],
            &["tcp/aux-pc:7447".into()],
        );
        assert_eq!(
            l,
            "physical: waiting for the auxiliary node (it then sets the start time); connecting to tcp/aux-pc:7447"
        );
    }

    #[test]
    fn a_node_s_last_line_counts_what_was_delivered_to_it() {
        let s = auxlayer_net::stats::NodeStats {
            sent: 3,
            delivered: 5,
            links_sent: 2,
            links_delivered: 1,
            ..Default::default()
        };
        assert_eq!(
            final_line("physical", &s),
            "physical: sent 3; delivered to it 5, rejected 0; link messages sent 2, delivered to it 1"
        );
    }

    /// The attacker's count is `tampered` in `summary.json` and `watch`; its closing
    /// line said "of them changed".
    #[test]
    fn the_attacker_s_last_line_says_tampered() {
        let s = auxlayer_net::stats::NodeStats {
            links_sent: 7,
            tampered: 4,
            ..Default::default()
        };
        assert!(final_line("attacker", &s)
            .starts_with("attacker: link values relayed 7, of them tampered 4; tries"));
    }
}
