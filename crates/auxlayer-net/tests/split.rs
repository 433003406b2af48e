//! `--split agents` on loopback: one node (zenoh session) per agent of each layer. Every
//! test binds 127.0.0.1 only and stops by itself (the runs are bounded by their horizon;
//! the start-up waits have timeouts).

use auxlayer_net::config::load_text;
use auxlayer_net::net::{run_net, NetOptions};
use std::path::Path;
use std::time::Instant;

const RING50: &str = r#"
name = "ring50-split"
t_end = 2.0

[physical]
graph = { kind = "ring", agents = 50 }
pinned = [1]
leader = 1.0
initial = { kind = "uniform", low = -1.0, high = 1.0, seed = 7 }

[auxiliary]
beta = 1.0
design = "mirror"
initial = 0.0

[attack]
kind = "none"

[trigger]
kind = "distributed"
c1 = 0.02
c2 = 0.02
c3 = 0.1
sigma1 = 1.0
sigma2 = 1.0
omega = 0.1
mu = 0.1
norm = "spectral"
split = "per-agent"

[network]
tick_rate = 200
link_every = 5
"#;

#[test]
fn fifty_agents_per_layer_each_its_own_node() {
    let dir = tempfile::tempdir().unwrap();
    let ns = load_text(RING50, Path::new("ring50.toml"), "ring50", &[]).unwrap();
    let t0 = Instant::now();
    let o = run_net(
        ns,
        &NetOptions {
            out: dir.path().to_path_buf(),
            split_agents: true,
            ..NetOptions::default()
        },
    )
    .unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let s = &o.summary;
    eprintln!("wall {wall:.2} s, startup {:.2} s", o.startup_s);
    eprintln!("{}", serde_json::to_string_pretty(&s["network"]).unwrap());
    eprintln!(
        "{}",
        serde_json::to_string_pretty(&s["prediction"]["ticks"]["events"]).unwrap()
    );
    eprintln!(
        "{}",
        serde_json::to_string_pretty(&s["prediction"]["differences"]).unwrap()
    );
    eprintln!(
        "events {} {}",
        s["events"]["physical"]["count"], s["events"]["auxiliary"]["count"]
    );
    assert!(o.run.termination.completed());
}
