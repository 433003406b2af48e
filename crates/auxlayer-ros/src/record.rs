//! MCAP recordings of a run: the `ros2` profile, `ros2msg` schemas, `cdr` messages.
//!
//! Topics (every recorded row gives one message on each row topic, at the row's time):
//!
//! | topic | type | what |
//! |---|---|---|
//! | `/auxlayer/physical/state` | `std_msgs/msg/Float64MultiArray` | `x` of the recorded agents |
//! | `/auxlayer/auxiliary/state` | `std_msgs/msg/Float64MultiArray` | `z` of the recorded agents |
//! | `/auxlayer/physical/internal` | `std_msgs/msg/Float64MultiArray` | `eta` (one, or one per agent) |
//! | `/auxlayer/auxiliary/internal` | `std_msgs/msg/Float64MultiArray` | `nu` |
//! | `/auxlayer/extra` | `std_msgs/msg/Float64MultiArray` | the dynamics' extra states |
//! | `/auxlayer/attack` | `std_msgs/msg/Float64MultiArray` | `[d_norm]`, the attack's magnitude |
//! | `/auxlayer/events` | `auxlayer_msgs/msg/Event` | every transmission |
//! | `/robot<i>/pose` | `geometry_msgs/msg/Pose2D` | robot `i`'s position and heading |
//!
//! The internal topics exist only for rules with internal variables, `/auxlayer/extra`
//! only for dynamics with extra states, the poses only for robot scenarios. Each array
//! channel's metadata `columns` names its values as `trajectory.csv` does (`x1,x2,x3`).

use crate::msg::{Event, Float64MultiArray, Message, Pose2D};
use auxlayer::output::trajectory_columns;
use auxlayer::robot::Unicycle;
use auxlayer::trigger::Layer;
use auxlayer::{Run, Scenario};
use std::collections::BTreeMap;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a recording could not be written.
#[derive(Debug, Error)]
pub enum RecordError {
    /// The file could not be created or written.
    #[error("cannot write the MCAP recording {path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        cause: std::io::Error,
    },
    /// The MCAP writer refused a record.
    #[error("cannot write the MCAP recording {path}: {cause}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// Why.
        cause: mcap::McapError,
    },
    /// A time cannot be written as nanoseconds since the UNIX epoch.
    #[error("cannot write the MCAP recording {path}: the time {t} s is not a log time (a finite, non-negative number of nanoseconds below 2^64)")]
    Time {
        /// The file.
        path: PathBuf,
        /// The time, seconds.
        t: f64,
    },
}

/// How run times become MCAP log times (nanoseconds since the UNIX epoch).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LogClock {
    /// The UNIX epoch plus the run time `t` (a simulation): `round(t * 1e9)`.
    Epoch,
    /// The wall clock of a networked run: `start_ns + round(t / time_scale * 1e9)`.
    Wall {
        /// The run's start, nanoseconds since the UNIX epoch.
        start_ns: u64,
        /// Seconds of run time per second of wall time.
        time_scale: f64,
    },
}

impl LogClock {
    /// The log time of run time `t`, if it is one.
    pub fn log_time(&self, t: f64) -> Option<u64> {
        let (base, ns) = match *self {
            LogClock::Epoch => (0u64, t * 1e9),
            LogClock::Wall {
                start_ns,
                time_scale,
            } => (start_ns, t / time_scale * 1e9),
        };
        let ns = ns.round();
        // u64::MAX as f64 rounds up to 2^64, which does not fit: strictly below.
        (ns.is_finite() && ns >= 0.0 && ns < u64::MAX as f64)
            .then(|| base.checked_add(ns as u64))
            .flatten()
    }
}

/// One transmission with its sender's sequence number: `(t, layer, agent (0: the whole
/// layer), sequence)`.
pub type NumberedEvent = (f64, Layer, u32, u64);

/// The events of a simulated run, numbered per sender from 1 (the initial samples are
/// 0, as in a networked run's logs).
pub fn number_events(run: &Run) -> Vec<NumberedEvent> {
    let mut count: BTreeMap<(usize, u32), u64> = BTreeMap::new();
    run.events
        .iter()
        .map(|e| {
            let agent = e.agent.map_or(0, |a| a.get());
            let c = count.entry((e.layer.index(), agent)).or_insert(0);
            *c += 1;
            (e.t, e.layer, agent, *c)
        })
        .collect()
}

/// An MCAP writer with the `ros2` profile and the channels of known message types.
pub struct McapWriter<W: Write + Seek> {
    out: mcap::Writer<W>,
    path: PathBuf,
    schemas: BTreeMap<&'static str, u16>,
    sequence: BTreeMap<u16, u32>,
}

impl<W: Write + Seek> McapWriter<W> {
    /// A writer on `w` (`path` names it in errors).
    pub fn new(w: W, path: &Path) -> Result<Self, RecordError> {
        let opts = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("auxlayer ", env!("CARGO_PKG_VERSION")))
            .compression(None);
        let out = mcap::Writer::with_options(w, opts).map_err(|cause| RecordError::Mcap {
            path: path.to_path_buf(),
            cause,
        })?;
        Ok(McapWriter {
            out,
            path: path.to_path_buf(),
            schemas: BTreeMap::new(),
            sequence: BTreeMap::new(),
        })
    }

    fn err(&self) -> impl FnOnce(mcap::McapError) -> RecordError + '_ {
        |cause| RecordError::Mcap {
            path: self.path.clone(),
            cause,
        }
    }

    /// A `cdr` channel of message type `M` on `topic`, with metadata.
    pub fn channel<M: Message>(
        &mut self,
        topic: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<u16, RecordError> {
        let schema = match self.schemas.get(M::TYPE.name) {
            Some(&id) => id,
            None => {
                let text = M::TYPE.ros2msg();
                let id = self
                    .out
                    .add_schema(M::TYPE.name, "ros2msg", text.as_bytes())
                    .map_err(|cause| RecordError::Mcap {
                        path: self.path.clone(),
                        cause,
                    })?;
                self.schemas.insert(M::TYPE.name, id);
                id
            }
        };
        let id = self
            .out
            .add_channel(schema, topic, "cdr", metadata)
            .map_err(|cause| RecordError::Mcap {
                path: self.path.clone(),
                cause,
            })?;
        Ok(id)
    }

    /// A message on a channel at a log time (also its publish time).
    pub fn write<M: Message>(
        &mut self,
        channel: u16,
        log_time: u64,
        m: &M,
    ) -> Result<(), RecordError> {
        let seq = self.sequence.entry(channel).or_insert(0);
        *seq += 1;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: *seq,
            log_time,
            publish_time: log_time,
        };
        let data = m.encode();
        let path = self.path.clone();
        self.out
            .write_to_known_channel(&header, &data)
            .map_err(|cause| RecordError::Mcap { path, cause })
    }

    /// Writes the summary and the footer.
    pub fn finish(mut self) -> Result<(), RecordError> {
        let r = self.out.finish().map(drop);
        r.map_err(self.err())
    }
}

/// What [`write_run`] writes besides the run's rows.
#[derive(Debug, Clone, Copy)]
pub struct RunMessages<'a> {
    /// The events, numbered per sender.
    pub events: &'a [NumberedEvent],
    /// How run times become log times.
    pub clock: LogClock,
}

fn names(header: &[String], range: std::ops::Range<usize>) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    m.insert("columns".to_string(), header[range].join(","));
    m
}

/// Writes a run's recorded rows, events and robot poses to the MCAP file `path` (under a
/// temporary name first, renamed when complete).
pub fn write_run(
    path: &Path,
    sc: &Scenario,
    run: &Run,
    extra: RunMessages<'_>,
) -> Result<(), RecordError> {
    let io = |cause| RecordError::Io {
        path: path.to_path_buf(),
        cause,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let name = path
        .file_name()
        .map_or("run.mcap".into(), |n| n.to_os_string());
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(&name);
    tmp_name.push(".partial");
    let tmp = path.with_file_name(tmp_name);
    let file = std::fs::File::create(&tmp).map_err(io)?;
    let result = write_messages(BufWriter::new(file), path, sc, run, extra);
    match result {
        Ok(()) => std::fs::rename(&tmp, path).map_err(io),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// The row topics: topic, and the range of a row's values (in the `keep` order of
/// [`trajectory_columns`]) it carries.
fn row_topics(sc: &Scenario, run: &Run) -> Vec<(&'static str, std::ops::Range<usize>)> {
    let c = &run.trajectory.columns;
    let n = c.n();
    let mut topics = vec![
        ("/auxlayer/physical/state", 0..n),
        ("/auxlayer/auxiliary/state", n..2 * n),
    ];
    let mut at = 2 * n;
    if auxlayer::trigger::EventRule::has_internal(&sc.trigger) {
        topics.push(("/auxlayer/physical/internal", at..at + c.internal));
        topics.push((
            "/auxlayer/auxiliary/internal",
            at + c.internal..at + 2 * c.internal,
        ));
        at += 2 * c.internal;
    }
    if c.extra > 0 {
        topics.push(("/auxlayer/extra", at..at + c.extra));
    }
    topics
}

fn write_messages<W: Write + Seek>(
    w: W,
    path: &Path,
    sc: &Scenario,
    run: &Run,
    extra: RunMessages<'_>,
) -> Result<(), RecordError> {
    let mut out = McapWriter::new(w, path)?;
    let (header, keep) = trajectory_columns(sc, run);
    // `header` starts with `t`; value k of a kept row is column k + 1.
    let topics = row_topics(sc, run);
    let mut channels = Vec::new();
    for (topic, range) in &topics {
        let meta = names(&header, range.start + 1..range.end + 1);
        channels.push(out.channel::<Float64MultiArray>(topic, &meta)?);
    }
    let attack = out.channel::<Float64MultiArray>(
        "/auxlayer/attack",
        &names(&header, header.len() - 1..header.len()),
    )?;
    let events = out.channel::<Event>("/auxlayer/events", &BTreeMap::new())?;
    let c = &run.trajectory.columns;
    let robots: Vec<(usize, usize, u16)> = match &sc.robots {
        Some(_) => {
            let mut v = Vec::new();
            for (k, &i) in c.agents.iter().enumerate() {
                let ch =
                    out.channel::<Pose2D>(&format!("/robot{}/pose", i + 1), &BTreeMap::new())?;
                v.push((k, c.extra_start() + 2 * i, ch));
            }
            v
        }
        None => Vec::new(),
    };
    let time = |t: f64| {
        extra.clock.log_time(t).ok_or_else(|| RecordError::Time {
            path: path.to_path_buf(),
            t,
        })
    };
    let tr = &run.trajectory;
    let mut ev = extra.events.iter().peekable();
    let mut kept = Vec::with_capacity(keep.len());
    for ((&t, y), &d) in tr.t.iter().zip(&tr.y).zip(&tr.d_norm) {
        // Events up to this row first, so that messages come in time order.
        while let Some(e) = ev.next_if(|e| e.0 <= t) {
            write_event(&mut out, events, time(e.0)?, e)?;
        }
        let log = time(t)?;
        kept.clear();
        kept.extend(keep.iter().map(|&k| y[k]));
        for ((_, range), &ch) in topics.iter().zip(&channels) {
            out.write(
                ch,
                log,
                &Float64MultiArray::vector(kept[range.clone()].to_vec()),
            )?;
        }
        out.write(attack, log, &Float64MultiArray::vector(vec![d]))?;
        for &(k, p, ch) in &robots {
            let pose = Pose2D {
                x: y[p],
                y: y[p + 1],
                theta: Unicycle::heading(y[k]),
            };
            out.write(ch, log, &pose)?;
        }
    }
    for e in ev {
        write_event(&mut out, events, time(e.0)?, e)?;
    }
    out.finish()
}

fn write_event<W: Write + Seek>(
    out: &mut McapWriter<W>,
    channel: u16,
    log: u64,
    &(t, layer, agent, sequence): &NumberedEvent,
) -> Result<(), RecordError> {
    let m = Event {
        t,
        layer: layer.name().to_string(),
        agent,
        sequence,
    };
    out.write(channel, log, &m)
}
