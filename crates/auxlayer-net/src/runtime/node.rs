//! A node of one node per layer (`auxlayer node`, and the threads of `auxlayer net`):
//! its port (a layer node or the attacker) run by the one driver.

use super::driver::{drive, drive_with, Drive, Rider};
use super::session::*;
use crate::attacker_port::AttackerPort;
use crate::error::Result;
use crate::layer_port::LayerPort;
use crate::port::Role;
use crate::stats::NodeStats;
use std::time::Duration;

/// Runs one node to the end of the run (or to `stop_at`); returns its counters (also
/// written to `<log_dir>/<role>/stats.json`, with those of earlier lives of the node).
pub fn run_node(spec: NodeSpec) -> Result<NodeStats> {
    let sc = spec.scenario.clone();
    fits_in_a_message(&sc, &spec.net)?;
    let attacker = spec.role == Role::Attacker;
    // The attacker knows the wire and nothing else: it relays the physical links and
    // tries forged and replayed messages, with no key.
    let master = if attacker { None } else { spec.master };
    let d = Drive {
        zenoh: spec.zenoh,
        keys: spec.keys.clone(),
        start: spec.start,
        master: master.clone(),
        authenticate: spec.net.authenticate,
        time_scale: spec.net.time_scale,
        t_end: sc.t_end,
        log_dir: spec.log_dir,
        stop_at: spec.stop_at,
        resume: spec.resume,
        match_limit: Duration::from_secs(30),
    };
    match spec.role.layer() {
        None => drive(AttackerPort::new(sc, &spec.net), d),
        Some(layer) => {
            let feed = spec.keys.feed(layer.name());
            let port = LayerPort::new(
                sc.clone(),
                layer,
                &spec.net,
                master.as_ref(),
                spec.keys.run(),
            )?;
            // With `[network] ros2`, the ROS 2 side rides on the node's session.
            drive_with(port, d, |session, dir| {
                crate::ros2::hook_start(
                    session,
                    &spec.net,
                    &sc,
                    Some(layer),
                    feed,
                    dir.to_path_buf(),
                )
            })
        }
    }
}

impl Rider<LayerPort> for crate::ros2::Ros2Side {
    fn before_tick(&mut self, port: &mut LayerPort, tk: f64) -> Result<()> {
        match self.robots.as_mut() {
            Some(r) => r.before_tick(port.node_mut(), tk),
            None => Ok(()),
        }
    }

    fn after_tick(&mut self, port: &mut LayerPort) {
        if let Some(r) = self.robots.as_mut() {
            r.after_tick(port.node());
        }
    }
}
