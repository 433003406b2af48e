//! The channels of a run as a live server advertises them, and the messages of a row:
//! the topics, types, encodings and column names of the MCAP recording ([`crate::record`];
//! every agent, as a networked run records them), from the shape of the rows alone, so
//! that a viewer that never reads the scenario can serve them.

use crate::msg::{Event, Float64MultiArray, Message, Pose2D};
use crate::record::LogClock;
use crate::types::MessageType;
use auxlayer::robot::Unicycle;
use auxlayer::trigger::Layer;
use std::collections::BTreeMap;

/// What a run's rows hold.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Shape {
    /// Agents per layer.
    pub agents: usize,
    /// Internal variables per layer: 0 (a rule without one), 1 or `agents`.
    pub internal: usize,
    /// The names of the dynamics' extra states.
    pub extra: Vec<String>,
    /// A robot scenario: the first `2 agents` extra states are the positions.
    pub robots: bool,
}

impl Shape {
    /// The shape of a scenario's rows with every agent.
    pub fn of(sc: &auxlayer::Scenario) -> Self {
        let internal = if !auxlayer::trigger::EventRule::has_internal(&sc.trigger) {
            0
        } else if sc.trigger.is_per_agent() {
            sc.agents()
        } else {
            1
        };
        Shape {
            agents: sc.agents(),
            internal,
            extra: sc.dynamics.extra_names(),
            robots: sc.robots.is_some(),
        }
    }

    /// The length of a row of `layer`: `t`, the state, the internal variables, (physical)
    /// the extra states, `d_norm`.
    pub fn row_len(&self, layer: Layer) -> usize {
        let extra = match layer {
            Layer::Physical => self.extra.len(),
            Layer::Auxiliary => 0,
        };
        2 + self.agents + self.internal + extra
    }
}

/// One channel: topic, message type, `cdr` messages, metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSpec {
    /// The topic.
    pub topic: String,
    /// The message type (its name and `ros2msg` schema).
    pub message: MessageType,
    /// `columns` for the arrays (as in `trajectory.csv`), empty otherwise.
    pub metadata: BTreeMap<String, String>,
}

impl ChannelSpec {
    /// The message encoding, always `cdr`.
    pub const ENCODING: &'static str = "cdr";
    /// The schema encoding, always `ros2msg`.
    pub const SCHEMA_ENCODING: &'static str = "ros2msg";
}

/// A message for channel `.0` (an index into [`LiveChannels::specs`]) at log time `.1`.
pub type Outgoing = (usize, u64, Vec<u8>);

/// The channels of a run and where each row value goes.
#[derive(Debug, Clone)]
pub struct LiveChannels {
    shape: Shape,
    specs: Vec<ChannelSpec>,
    state: [usize; 2],
    internal: Option<[usize; 2]>,
    extra: Option<usize>,
    attack: usize,
    events: usize,
    robots: Option<usize>,
}

fn spec(topic: &str, message: MessageType, columns: Option<Vec<String>>) -> ChannelSpec {
    let mut metadata = BTreeMap::new();
    if let Some(c) = columns {
        metadata.insert("columns".to_string(), c.join(","));
    }
    ChannelSpec {
        topic: topic.to_string(),
        message,
        metadata,
    }
}

impl LiveChannels {
    /// The channels of rows of `shape`, in the recording's order: the states, the
    /// internal variables, the extra states, the attack, the events, the poses.
    pub fn new(shape: Shape) -> Self {
        let n = shape.agents;
        let names = |p: &str| (1..=n).map(|i| format!("{p}{i}")).collect::<Vec<_>>();
        let array = Float64MultiArray::TYPE;
        let mut specs = vec![
            spec("/auxlayer/physical/state", array, Some(names("x"))),
            spec("/auxlayer/auxiliary/state", array, Some(names("z"))),
        ];
        let internal = (shape.internal > 0).then(|| {
            let (eta, nu) = if shape.internal == 1 {
                (vec!["eta".to_string()], vec!["nu".to_string()])
            } else {
                (names("eta"), names("nu"))
            };
            specs.push(spec("/auxlayer/physical/internal", array, Some(eta)));
            specs.push(spec("/auxlayer/auxiliary/internal", array, Some(nu)));
            [specs.len() - 2, specs.len() - 1]
        });
        let extra = (!shape.extra.is_empty()).then(|| {
            specs.push(spec("/auxlayer/extra", array, Some(shape.extra.clone())));
            specs.len() - 1
        });
        specs.push(spec(
            "/auxlayer/attack",
            array,
            Some(vec!["d_norm".to_string()]),
        ));
        let attack = specs.len() - 1;
        specs.push(spec("/auxlayer/events", Event::TYPE, None));
        let events = specs.len() - 1;
        let robots = (shape.robots && shape.extra.len() >= 2 * n).then(|| {
            for i in 1..=n {
                specs.push(spec(&format!("/robot{i}/pose"), Pose2D::TYPE, None));
            }
            events + 1
        });
        LiveChannels {
            shape,
            specs,
            state: [0, 1],
            internal,
            extra,
            attack,
            events,
            robots,
        }
    }

    /// The shape the channels were made for.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// The channels, in order.
    pub fn specs(&self) -> &[ChannelSpec] {
        &self.specs
    }

    /// The channels that the rows and events of `layer` go to (indices into
    /// [`LiveChannels::specs`], in order): what that layer's node publishes.
    pub fn of_layer(&self, layer: Layer) -> Vec<usize> {
        let l = layer.index();
        let mut out = vec![self.state[l]];
        out.extend(self.internal.map(|ch| ch[l]));
        if layer == Layer::Physical {
            out.extend(self.extra);
            out.push(self.attack);
        }
        out.push(self.events);
        if layer == Layer::Physical {
            if let Some(first) = self.robots {
                out.extend(first..first + self.shape.agents);
            }
        }
        out.sort_unstable();
        out
    }

    /// The messages of one row of `layer` (see [`Shape::row_len`]); none when the row
    /// does not have that length or its time is not a log time.
    pub fn row(&self, layer: Layer, row: &[f64], clock: LogClock, out: &mut Vec<Outgoing>) {
        if row.len() != self.shape.row_len(layer) {
            return;
        }
        let Some(log) = clock.log_time(row[0]) else {
            return;
        };
        let (n, m) = (self.shape.agents, self.shape.internal);
        let l = layer.index();
        let array = |v: &[f64]| Float64MultiArray::vector(v.to_vec()).encode();
        let state = &row[1..1 + n];
        out.push((self.state[l], log, array(state)));
        if let Some(ch) = self.internal {
            out.push((ch[l], log, array(&row[1 + n..1 + n + m])));
        }
        if layer == Layer::Auxiliary {
            return;
        }
        let extra = &row[1 + n + m..row.len() - 1];
        if let Some(ch) = self.extra {
            out.push((ch, log, array(extra)));
        }
        out.push((self.attack, log, array(&row[row.len() - 1..])));
        if let Some(first) = self.robots {
            for i in 0..n {
                let pose = Pose2D {
                    x: extra[2 * i],
                    y: extra[2 * i + 1],
                    theta: Unicycle::heading(state[i]),
                };
                out.push((first + i, log, pose.encode()));
            }
        }
    }

    /// The message of one event `(t, agent (0: the whole layer), sequence number)` of
    /// `layer`; none when its time is not a log time.
    pub fn event(
        &self,
        layer: Layer,
        (t, agent, sequence): (f64, u32, u64),
        clock: LogClock,
    ) -> Option<Outgoing> {
        let log = clock.log_time(t)?;
        let m = Event {
            t,
            layer: layer.name().to_string(),
            agent,
            sequence,
        };
        Some((self.events, log, m.encode()))
    }
}
