//! A node's lives: the files one life leaves for the next (`stats.json`, `final.json`,
//! `start.json`, and while it runs `checkpoint.json`), so that a node resumed after a
//! restart, or after its process was killed, reports the whole run (docs/NETWORK.md,
//! "Restart").

use super::files::*;
use crate::error::{NetError, Result};
use crate::record::{NodeFinal, Status};
use crate::stats::NodeStats;
use crate::wire::now_ns;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::mpsc::{sync_channel, SyncSender};

/// The file a running life saves its counters and figures in, now and then.
pub(crate) const CHECKPOINT: &str = "checkpoint.json";

/// What a running life has counted so far (`checkpoint.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct Checkpoint {
    /// Its counters.
    pub stats: NodeStats,
    /// Its figures, had it ended then (`completed` false).
    #[serde(rename = "final")]
    pub fin: NodeFinal,
}

/// Saves a running life's checkpoints on a thread of its own (the tick loop does not
/// wait for the disk): each one replaces the last whole (written aside, then renamed),
/// and one that comes while the last is still being written is skipped.
pub(crate) struct Checkpoints {
    tx: Option<SyncSender<Checkpoint>>,
    writer: Option<std::thread::JoinHandle<()>>,
    /// The counters of the lives before this one (a resumed node's `stats.json`), which
    /// its live statuses add to its own: `watch` shows the whole run, as `merge` does.
    earlier: Option<NodeStats>,
}

impl Checkpoints {
    /// The writer of `<dir>/checkpoint.json`.
    pub(crate) fn start(dir: &Path) -> Self {
        let (tx, rx) = sync_channel::<Checkpoint>(1);
        let path = dir.join(CHECKPOINT);
        let aside = dir.join(format!("{CHECKPOINT}.part"));
        let writer = std::thread::Builder::new()
            .name("checkpoint".into())
            .spawn(move || {
                for c in rx {
                    if write_json(&aside, &c).is_ok() {
                        let _ = std::fs::rename(&aside, &path);
                    }
                }
            })
            .ok();
        Checkpoints {
            tx: writer.is_some().then_some(tx),
            writer,
            earlier: None,
        }
    }

    /// A resumed life: the earlier lives' counters, from `<dir>/stats.json` (after
    /// [`close_killed_life`]).
    pub(crate) fn after_earlier_lives(mut self, dir: &Path) -> Self {
        self.earlier = read_json_file::<NodeStats>(&dir.join("stats.json"));
        self
    }

    /// The counters of the lives before this one.
    pub(crate) fn earlier(&self) -> Option<&NodeStats> {
        self.earlier.as_ref()
    }
}

/// A live status of the whole run: this life's counts and those of the lives before it
/// (`earlier`). (Events the port counts on itself, from the logged sequence numbers.)
pub(crate) fn whole_run(mut st: Status, earlier: Option<&NodeStats>) -> Status {
    if let Some(e) = earlier {
        st.sent += e.sent;
        st.delivered += e.delivered;
        st.rejected += e.rejected.total();
        st.tampered += e.tampered;
    }
    st
}

impl Checkpoints {
    /// Saves `c` unless the last one is still being written.
    pub(crate) fn put(&self, c: Option<(NodeStats, NodeFinal)>) {
        if let (Some(tx), Some((stats, fin))) = (&self.tx, c) {
            let _ = tx.try_send(Checkpoint { stats, fin });
        }
    }

    /// Waits for the checkpoint being written: none comes after.
    pub(crate) fn stop(mut self) {
        drop(self.tx.take());
        if let Some(w) = self.writer.take() {
            let _ = w.join();
        }
    }
}

/// A node's first life starts on a folder of its own: the counters and figures an
/// earlier run left there are not this run's (a later `--resume` would take them in).
pub(crate) fn first_life(dir: &Path) -> Result<()> {
    for f in ["stats.json", "final.json", CHECKPOINT] {
        let p = dir.join(f);
        if p.is_file() {
            std::fs::remove_file(&p).map_err(NetError::io("remove", &p))?;
        }
    }
    Ok(())
}

/// Before a resumed life: an earlier life that was killed left its counters only in
/// `checkpoint.json` (as of its last status); they join those of the lives before it in
/// `stats.json` and `final.json`, as if it had ended. Its `sent` is counted again from
/// `events.csv`, where every sample the node sent is a line written before it was
/// published: the samples it sent after its last checkpoint count too, so that the
/// receiver never applied more than was sent.
pub(crate) fn close_killed_life(dir: &Path) -> Result<()> {
    let path = dir.join(CHECKPOINT);
    let Some(Checkpoint { mut stats, mut fin }) = read_json_file::<Checkpoint>(&path) else {
        return Ok(());
    };
    absorb_earlier_lives(dir, &mut stats, &mut fin);
    let events = dir.join("events.csv");
    if events.is_file() {
        trim_partial_line(&events)?;
        stats.sent = stats.sent.max(read_rows(&events).len() as u64);
    }
    write_json(&dir.join("stats.json"), &stats)?;
    write_json(&dir.join("final.json"), &fin)?;
    std::fs::remove_file(&path).map_err(NetError::io("remove", &path))
}

/// Takes the counters and figures of the node's earlier lives (`stats.json`,
/// `final.json` in `dir`) into a life's own: counters summed, maxima over all; the
/// start-up time stays this life's.
fn absorb_earlier_lives(dir: &Path, stats: &mut NodeStats, fin: &mut NodeFinal) {
    if let Some(prev) = read_json_file::<NodeStats>(&dir.join("stats.json")) {
        let startup = stats.startup_s;
        stats.absorb(&prev);
        stats.startup_s = startup;
    }
    fin.absorb_file(&dir.join("final.json"));
}

/// Writes `stats.json` and `final.json` into `dir`, taking in those of an earlier life
/// of the node when `resume` (the run's maxima and counters cover the whole run); the
/// life's checkpoint is then of no more use.
pub(crate) fn write_finals(
    dir: &Path,
    mut stats: NodeStats,
    mut fin: NodeFinal,
    resume: bool,
) -> Result<NodeStats> {
    let stats_path = dir.join("stats.json");
    let fin_path = dir.join("final.json");
    if resume {
        absorb_earlier_lives(dir, &mut stats, &mut fin);
    }
    write_json(&stats_path, &stats)?;
    write_json(&fin_path, &fin)?;
    let checkpoint = dir.join(CHECKPOINT);
    if checkpoint.is_file() {
        std::fs::remove_file(&checkpoint).map_err(NetError::io("remove", &checkpoint))?;
    }
    Ok(stats)
}

/// A resumption of the node, as `start.json` lists them (`restarts`): where its log of
/// the earlier life ended (`at`, run time of its last row) and when it went on
/// (`resumed_at`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Resumption {
    /// Run time of the earlier life's last logged row.
    pub at: f64,
    /// Run time of the resumed life's first tick.
    pub resumed_at: f64,
}

/// What a node saves in `start.json`: the agreed start, the run's horizon and clock
/// rate and tick rate (with which `auxlayer merge` tells the logs of another
/// configuration), and the node's resumptions.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct StartFile {
    /// The start, ns since the UNIX epoch.
    pub start_ns: u64,
    /// The horizon, run seconds.
    pub t_end: f64,
    /// `[network] time_scale`.
    pub time_scale: f64,
    /// Ticks per second of run time (`[network] tick_rate`, or `[hardware]
    /// controller_rate`); absent in the logs of older builds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tick_rate: Option<f64>,
    /// Every resumption of the node in this run, in order.
    #[serde(default)]
    pub restarts: Vec<Resumption>,
}

impl StartFile {
    /// The node's `start.json` in `dir`, if it has one.
    pub fn read(dir: &Path) -> Option<StartFile> {
        read_json_file(&dir.join("start.json"))
    }
}

/// The start time a node saved in its first life (`start.json`), for its resumption:
/// refused when missing, or when the run it started would be over (`wall_s` of wall time
/// and a second), a log of another run.
pub(crate) fn saved_start(path: &Path, wall_s: f64) -> Result<u64> {
    let ns = read_json_file::<serde_json::Value>(path)
        .and_then(|v| v["start_ns"].as_u64())
        .ok_or_else(|| {
            NetError::Format(format!(
                "--resume: {} holds no start time: the node has no first life in this log folder to resume",
                path.display()
            ))
        })?;
    let ago = now_ns().saturating_sub(ns) as f64 * 1e-9;
    if ago > wall_s + 1.0 {
        return Err(NetError::Config(format!(
            "--resume: the run logged in {} started {ago:.1} s ago and lasted {wall_s:.1} s of wall time: it is over (start a new run without --resume, or clear the log folder)",
            path.parent().map_or(path, |p| p).display()
        )));
    }
    Ok(ns)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(sent: u64, delivered: u64, latency: &[f64]) -> NodeStats {
        NodeStats {
            node: "auxiliary".into(),
            sent,
            delivered,
            latency_us: latency.to_vec(),
            starts: 1,
            ..NodeStats::default()
        }
    }

    fn fin(max_rate: f64) -> NodeFinal {
        NodeFinal {
            max_rate,
            ..NodeFinal::default()
        }
    }

    /// A life killed after an earlier one ended (its counters in `stats.json`) and after
    /// its own last checkpoint (two more samples in `events.csv`, the last half
    /// written): its counters join the earlier life's, its `sent` is every whole line
    /// of `events.csv`, its maxima count, and the half line is cut.
    #[test]
    fn a_killed_life_s_checkpoint_joins_the_earlier_lives() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        write_json(&d.join("stats.json"), &stats(3, 10, &[5.0])).unwrap();
        write_json(&d.join("final.json"), &fin(14.0)).unwrap();
        let c = Checkpoint {
            stats: stats(2, 7, &[6.0, 7.0]),
            fin: fin(2.0),
        };
        write_json(&d.join(CHECKPOINT), &c).unwrap();
        // Three samples of the first life, two logged by the killed one before its
        // checkpoint and two after it; then half a line.
        let mut ev = String::from("t,seq,v1\n");
        for k in 0..7 {
            ev.push_str(&format!("{k}.5,{k},1\n"));
        }
        ev.push_str("7.5,7");
        std::fs::write(d.join("events.csv"), &ev).unwrap();
        close_killed_life(d).unwrap();
        assert!(!d.join(CHECKPOINT).exists());
        let s: NodeStats = read_json_file(&d.join("stats.json")).unwrap();
        assert_eq!((s.sent, s.delivered, s.starts), (7, 17, 2));
        assert_eq!(s.latency_us.len(), 3);
        let f: NodeFinal = read_json_file(&d.join("final.json")).unwrap();
        assert_eq!(f.max_rate, 14.0);
        assert!(std::fs::read_to_string(d.join("events.csv"))
            .unwrap()
            .ends_with("6.5,6,1\n"));
        // Without a checkpoint (the earlier life ended), nothing changes.
        close_killed_life(d).unwrap();
        let again: NodeStats = read_json_file(&d.join("stats.json")).unwrap();
        assert_eq!(again, s);
    }

    /// A first life does not inherit an earlier run's counters in its folder.
    #[test]
    fn a_first_life_clears_an_earlier_run_s_counters() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        for f in ["stats.json", "final.json", CHECKPOINT, "events.csv"] {
            std::fs::write(d.join(f), "{}").unwrap();
        }
        first_life(d).unwrap();
        for f in ["stats.json", "final.json", CHECKPOINT] {
            assert!(!d.join(f).exists(), "{f}");
        }
        assert!(
            d.join("events.csv").exists(),
            "the logs are truncated when opened"
        );
    }
}
